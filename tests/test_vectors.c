/* test_vectors.c - the conformance vectors of spec/vectors/.
 *
 * Every line of spec/vectors/SHA256SUMS names a vector file, a pyramid
 * level, a region (x,y,w,h or -), a prefix length (or - for the whole
 * file), the expected output size, channels, depth and the SHA-256 of the
 * decoded samples, hashed as spec/vectors/README.md defines: packed
 * interleaved samples, rows top to bottom, 1 byte per sample for depths up
 * to 8, otherwise 2 bytes little-endian.
 *
 * For each line the vector is decoded
 *   - with srsw_decode (full-size, whole-image lines only; prefixes must
 *     give SRSW_ETRUNCATED, and trailing bytes after IEND must be ignored),
 *   - with the incremental decoder fed one byte at a time, rendered at the
 *     line's level and region,
 * and both hashes must match.
 *
 * Every line of spec/vectors/ERRORS names a file that must fail, the error
 * code, the chunk (index and file offset, as srsw_decoder_error reports
 * them), the offset of the byte whose arrival reveals the error, and the
 * SHA-256 and size of the full-size image rendered from what the decoder
 * kept.  Each is checked with srsw_decode (no image without
 * allow_truncated; with it, the kept image and the same error) and with the
 * incremental decoder fed one byte at a time (every byte before `at` is
 * accepted, byte `at` fails, the error record names the chunk, and a render
 * gives the kept image).
 *
 * Signal and curve files (HEAD kind 1 and 2) are decoded with
 * srsw_signal_decode instead, at the line's level (their width is the
 * samples per channel, height 1; the hash is of the samples in order,
 * channels interleaved, each in two's complement, ceil(depth / 8) bytes
 * little-endian): whole files give SRSW_OK, also with trailing bytes,
 * prefixes SRSW_ETRUNCATED with the signal of what they hold; an error
 * line gives its error with the kept signal, the prefix of `at` bytes
 * SRSW_ETRUNCATED with the same signal, that of at + 1 bytes the error
 * (there is no incremental signal decoder, and no error record naming the
 * chunk: refdec.py checks those).
 *
 * A missing SHA256SUMS, ERRORS or vector file fails; so does a .rsw file in
 * the directory that neither lists.  RSW_VECTORS=dir overrides the
 * directory. */
#include "test_util.h"
#include "sha256.h"

#define MAX_LINES 256

typedef struct vec_line {
    char sha[65];
    char file[128];
    uint32_t level;
    int has_region;
    uint32_t rx, ry, rw, rh;
    int has_bytes;
    size_t bytes;
    uint32_t w, h, c, d;
    char name[256];
} vec_line;

/* One line of ERRORS. */
typedef struct err_line {
    char sha[65];
    char file[128];
    int code;
    uint32_t chunk;
    uint64_t offset, at;
    uint32_t w, h, c, d;
    char name[256];
} err_line;

static char g_dir[1024];
static vec_line g_lines[MAX_LINES];
static size_t g_nlines;
static int g_sums_ok;
static err_line g_errs[MAX_LINES];
static size_t g_nerrs;
static int g_errs_ok;

static int find_dir(void) {
    const char *env = getenv("RSW_VECTORS");
    if (env && *env) { snprintf(g_dir, sizeof g_dir, "%s", env); return tu_is_dir(g_dir); }
    static const char *cands[] = {"spec/vectors", "../spec/vectors", "../../spec/vectors"};
    for (size_t i = 0; i < sizeof cands / sizeof cands[0]; i++)
        if (tu_is_dir(cands[i])) { snprintf(g_dir, sizeof g_dir, "%s", cands[i]); return 1; }
    snprintf(g_dir, sizeof g_dir, "spec/vectors");
    return 0;
}

static uint8_t *read_file(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 65536, len = 0, k;
    uint8_t *b = malloc(cap);
    while (b && (k = fread(b + len, 1, cap - len, f)) > 0) {
        len += k;
        if (len == cap) {
            uint8_t *nb = realloc(b, cap * 2);
            if (!nb) { free(b); b = NULL; break; }
            b = nb; cap *= 2;
        }
    }
    fclose(f);
    *n = len;
    return b;
}

static int parse_sums(void) {
    char path[1200];
    snprintf(path, sizeof path, "%s/SHA256SUMS", g_dir);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    char line[1024];
    int ok = 1;
    while (fgets(line, sizeof line, f)) {
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == 0) continue;
        if (g_nlines == MAX_LINES) { ok = 0; break; }
        vec_line *v = &g_lines[g_nlines];
        char file[128], region[64], bytes[32];
        unsigned lev, w, h, c, d;
        if (sscanf(p, "%64s %127s %u %63s %31s %u %u %u %u", v->sha, file, &lev, region, bytes, &w, &h,
                   &c, &d) != 9 || strlen(v->sha) != 64) {
            ok = 0;
            continue;
        }
        memcpy(v->file, file, sizeof file);
        v->level = lev; v->w = w; v->h = h; v->c = c; v->d = d;
        v->has_region = strcmp(region, "-") != 0;
        if (v->has_region && sscanf(region, "%u,%u,%u,%u", &v->rx, &v->ry, &v->rw, &v->rh) != 4) { ok = 0; continue; }
        v->has_bytes = strcmp(bytes, "-") != 0;
        if (v->has_bytes) v->bytes = (size_t)strtoull(bytes, NULL, 10);
        snprintf(v->name, sizeof v->name, "%s level=%u region=%s bytes=%s", file, lev, region, bytes);
        g_nlines++;
    }
    fclose(f);
    return ok;
}

static int error_code(const char *name) {
    static const struct { const char *n; int c; } tab[] = {
        {"SRSW_ELIMIT", SRSW_ELIMIT}, {"SRSW_ESIGNATURE", SRSW_ESIGNATURE}, {"SRSW_EVERSION", SRSW_EVERSION},
        {"SRSW_ECORRUPT", SRSW_ECORRUPT}, {"SRSW_ECRC", SRSW_ECRC}, {"SRSW_EUNSUPPORTED", SRSW_EUNSUPPORTED}};
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++)
        if (!strcmp(name, tab[i].n)) return tab[i].c;
    return 0;
}

static int parse_errors(void) {
    char path[1200];
    snprintf(path, sizeof path, "%s/ERRORS", g_dir);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    char line[1024];
    int ok = 1;
    while (fgets(line, sizeof line, f)) {
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (*p == '#' || *p == '\n' || *p == 0) continue;
        if (g_nerrs == MAX_LINES) { ok = 0; break; }
        err_line *v = &g_errs[g_nerrs];
        char file[128], code[32];
        unsigned chunk, w, h, c, d;
        unsigned long long off, at;
        if (sscanf(p, "%64s %127s %31s %u %llu %llu %u %u %u %u", v->sha, file, code, &chunk, &off, &at, &w, &h,
                   &c, &d) != 10 || strlen(v->sha) != 64 || !(v->code = error_code(code))) {
            ok = 0;
            continue;
        }
        memcpy(v->file, file, sizeof file);
        v->chunk = chunk; v->offset = off; v->at = at;
        v->w = w; v->h = h; v->c = c; v->d = d;
        snprintf(v->name, sizeof v->name, "%s error=%s chunk=%u at=%llu", file, code, chunk, at);
        g_nerrs++;
    }
    fclose(f);
    return ok;
}

/* Hash of the samples as defined in spec/vectors/README.md. */
static void hash_image(const srsw_image *im, char hex[65]) {
    sha256_ctx c;
    sha256_init(&c);
    for (uint32_t y = 0; y < im->height; y++)
        for (uint32_t x = 0; x < im->width; x++)
            for (uint32_t ch = 0; ch < im->channels; ch++) {
                uint32_t v = tu_get(im, x, y, ch);
                uint8_t b[2] = {(uint8_t)(v & 255), (uint8_t)(v >> 8)};
                sha256_update(&c, b, im->bit_depth > 8 ? 2 : 1);
            }
    uint8_t dig[32];
    sha256_final(&c, dig);
    sha256_hex(dig, hex);
}

/* Hash of a signal's samples (spec/vectors/README.md). */
static void hash_signal(const srsw_signal *s, char hex[65]) {
    sha256_ctx c;
    sha256_init(&c);
    const unsigned nb = (s->bit_depth + 7) / 8;
    for (size_t i = 0; i < (size_t)s->length * s->channels; i++) {
        uint32_t v = (uint32_t)s->samples[i];
        uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
        sha256_update(&c, b, nb);
    }
    uint8_t dig[32];
    sha256_final(&c, dig);
    sha256_hex(dig, hex);
}

static int is_signal_file(const uint8_t *data, size_t n) {
    int k = srsw_file_kind(data, n);
    return k == SRSW_KIND_SIGNAL || k == SRSW_KIND_CURVE;
}

/* srsw_signal_decode of the first n bytes at `level` must return want, a
 * signal of the given shape and hash. */
static void check_signal(const char *file, const uint8_t *data, size_t n, uint32_t level, int want,
                         const char *sha, uint32_t w, uint32_t c, uint32_t d) {
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    srsw_signal sig;
    srsw_signal_info info;
    int rc = srsw_signal_decode(data, n, level, &opt, NULL, &sig, &info, NULL, NULL);
    if (rc != want) fail_msg("%s: %zu bytes, level %u: %s, expected %s", file, n, level, srsw_strerror(rc),
                             srsw_strerror(want));
    assert_non_null(sig.samples);
    assert_int_equal(sig.length, w);
    assert_int_equal(sig.channels, c);
    assert_int_equal(sig.bit_depth, d);
    assert_int_equal(info.complete, want == SRSW_OK);
    char hex[65];
    hash_signal(&sig, hex);
    assert_string_equal(hex, sha);
    srsw_signal_free(NULL, &sig, NULL, 0);
}

static void test_sha256_selftest(void **state) {
    (void)state;
    char hex[65];
    uint8_t d[32];
    sha256_ctx c;
    sha256_init(&c);
    sha256_update(&c, "abc", 3);
    sha256_final(&c, d);
    sha256_hex(d, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    sha256_init(&c);
    const char *m = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    for (size_t i = 0; m[i]; i++) sha256_update(&c, m + i, 1);
    sha256_final(&c, d);
    sha256_hex(d, hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

static void test_sums_present(void **state) {
    (void)state;
    if (!g_sums_ok) fail_msg("cannot read or parse %s/SHA256SUMS", g_dir);
    if (!g_errs_ok) fail_msg("cannot read or parse %s/ERRORS", g_dir);
    /* at least 6 distinct vectors, each with a full-size whole-file line */
    size_t nfull = 0;
    for (size_t i = 0; i < g_nlines; i++)
        if (!g_lines[i].level && !g_lines[i].has_region && !g_lines[i].has_bytes) nfull++;
    assert_true(nfull >= 6);
    /* every .rsw file of the directory is listed */
    tu_paths ps = tu_find_files(g_dir, ".rsw");
    assert_true(ps.n >= 6);
    for (size_t i = 0; i < ps.n; i++) {
        const char *base = strrchr(ps.p[i], '/');
        base = base ? base + 1 : ps.p[i];
        int listed = 0;
        for (size_t k = 0; k < g_nlines && !listed; k++) listed = strcmp(g_lines[k].file, base) == 0;
        for (size_t k = 0; k < g_nerrs && !listed; k++) listed = strcmp(g_errs[k].file, base) == 0;
        if (!listed) fail_msg("%s is listed in neither SHA256SUMS nor ERRORS", ps.p[i]);
    }
    tu_paths_free(&ps);
}

static void test_vector(void **state) {
    const vec_line *v = *state;
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", g_dir, v->file);
    size_t size = 0;
    uint8_t *data = read_file(path, &size);
    if (!data) fail_msg("vector %s is missing", path);
    size_t n = size;
    if (v->has_bytes) {
        assert_true(v->bytes < size);
        n = v->bytes;
    }
    char hex[65];
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    opt.threads = 1;

    if (is_signal_file(data, size)) {
        assert_false(v->has_region);
        assert_int_equal(v->h, 1);
        check_signal(v->file, data, n, v->level, v->has_bytes ? SRSW_ETRUNCATED : SRSW_OK, v->sha, v->w, v->c, v->d);
        if (!v->has_bytes) {
            /* bytes after IEND are ignored */
            uint8_t *more = malloc(size + 16);
            assert_non_null(more);
            memcpy(more, data, size);
            memset(more + size, 0xA5, 16);
            check_signal(v->file, more, size + 16, v->level, SRSW_OK, v->sha, v->w, v->c, v->d);
            free(more);
        }
        /* the image decoder refuses it: at HEAD, or at the HEAD's chunk
         * header when it is longer than an image HEAD may be */
        srsw_image im;
        uint32_t head_len = (uint32_t)data[8] << 24 | (uint32_t)data[9] << 16 | (uint32_t)data[10] << 8 | data[11];
        assert_int_equal(srsw_decode(data, size, &opt, NULL, 1, &im), head_len > 512 ? SRSW_ECORRUPT : SRSW_EUNSUPPORTED);
        assert_null(im.pixels);
        free(data);
        return;
    }

    /* one-shot decoder: full-size whole-image lines */
    if (v->level == 0 && !v->has_region) {
        srsw_image im;
        int rc = srsw_decode(data, n, &opt, NULL, 1, &im);
        assert_int_equal(rc, v->has_bytes ? SRSW_ETRUNCATED : SRSW_OK);
        assert_int_equal(im.width, v->w);
        assert_int_equal(im.height, v->h);
        assert_int_equal(im.channels, v->c);
        assert_int_equal(im.bit_depth, v->d);
        hash_image(&im, hex);
        assert_string_equal(hex, v->sha);
        srsw_free(NULL, im.pixels);
        if (v->has_bytes) {
            /* not allowed to be truncated: an error and no image */
            rc = srsw_decode(data, n, &opt, NULL, 0, &im);
            assert_int_equal(rc, SRSW_ETRUNCATED);
            assert_null(im.pixels);
        } else {
            /* bytes after IEND are ignored */
            uint8_t *more = malloc(size + 16);
            assert_non_null(more);
            memcpy(more, data, size);
            memset(more + size, 0xA5, 16);
            rc = srsw_decode(more, size + 16, &opt, NULL, 0, &im);
            assert_int_equal(rc, SRSW_OK);
            hash_image(&im, hex);
            assert_string_equal(hex, v->sha);
            srsw_free(NULL, im.pixels);
            free(more);
        }
    }

    /* incremental decoder, one byte at a time */
    srsw_decoder *dec = NULL;
    assert_int_equal(srsw_decoder_create(&opt, NULL, &dec), SRSW_OK);
    for (size_t i = 0; i < n; i++) {
        int rc = srsw_decoder_feed(dec, data + i, 1);
        if (rc) fail_msg("%s: feed of byte %zu failed: %s", v->file, i, srsw_strerror(rc));
    }
    srsw_info info;
    assert_int_equal(srsw_decoder_info(dec, &info), SRSW_OK);
    assert_int_equal(info.complete, v->has_bytes ? 0 : 1);
    assert_int_equal(info.channels, v->c);
    assert_int_equal(info.bit_depth, v->d);
    if (!v->has_bytes) assert_int_equal(info.levels_complete, info.segments);
    uint32_t ow = 0, oh = 0;
    uint32_t rx = v->has_region ? v->rx : 0, ry = v->has_region ? v->ry : 0;
    uint32_t rw = v->has_region ? v->rw : 0, rh = v->has_region ? v->rh : 0;
    assert_int_equal(srsw_decoder_render_size(dec, v->level, rx, ry, rw, rh, &ow, &oh), SRSW_OK);
    assert_int_equal(ow, v->w);
    assert_int_equal(oh, v->h);
    srsw_image out = tu_image_alloc(ow, oh, v->c, v->d, 0, 1);
    assert_non_null(out.pixels);
    assert_int_equal(srsw_decoder_render(dec, v->level, rx, ry, rw, rh, &out), SRSW_OK);
    hash_image(&out, hex);
    assert_string_equal(hex, v->sha);
    tu_image_free(&out);
    srsw_decoder_destroy(dec);
    free(data);
}

static void test_error_vector(void **state) {
    const err_line *v = *state;
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", g_dir, v->file);
    size_t size = 0;
    uint8_t *data = read_file(path, &size);
    if (!data) fail_msg("vector %s is missing", path);
    assert_true(v->at < size);
    char hex[65];
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    opt.threads = 1;

    if (is_signal_file(data, size)) {
        /* the error with the signal kept; a truncated file up to byte at */
        assert_int_equal(v->h, 1);
        check_signal(v->file, data, size, 0, v->code, v->sha, v->w, v->c, v->d);
        check_signal(v->file, data, v->at, 0, SRSW_ETRUNCATED, v->sha, v->w, v->c, v->d);
        check_signal(v->file, data, v->at + 1, 0, v->code, v->sha, v->w, v->c, v->d);
        free(data);
        return;
    }

    /* one-shot: the error and no image; with allow_truncated the kept image */
    srsw_image im;
    assert_int_equal(srsw_decode(data, size, &opt, NULL, 0, &im), v->code);
    assert_null(im.pixels);
    assert_int_equal(srsw_decode(data, size, &opt, NULL, 1, &im), v->code);
    assert_non_null(im.pixels);
    assert_int_equal(im.width, v->w);
    assert_int_equal(im.height, v->h);
    assert_int_equal(im.channels, v->c);
    assert_int_equal(im.bit_depth, v->d);
    hash_image(&im, hex);
    assert_string_equal(hex, v->sha);
    srsw_free(NULL, im.pixels);

    /* incremental, one byte at a time: byte `at` fails */
    srsw_decoder *dec = NULL;
    assert_int_equal(srsw_decoder_create(&opt, NULL, &dec), SRSW_OK);
    for (size_t i = 0; i < v->at; i++) {
        int rc = srsw_decoder_feed(dec, data + i, 1);
        if (rc) fail_msg("%s: feed of byte %zu failed early: %s", v->file, i, srsw_strerror(rc));
    }
    assert_int_equal(srsw_decoder_feed(dec, data + v->at, 1), v->code);
    if (v->at + 1 < size) assert_int_equal(srsw_decoder_feed(dec, data + v->at + 1, size - v->at - 1), v->code);
    srsw_error_info e;
    assert_int_equal(srsw_decoder_error(dec, &e), SRSW_OK);
    assert_int_equal(e.code, v->code);
    assert_int_equal(e.chunk_index, v->chunk);
    assert_int_equal(e.offset, v->offset);
    srsw_info info;
    assert_int_equal(srsw_decoder_info(dec, &info), SRSW_OK);
    assert_int_equal(info.complete, 0);
    uint32_t ow = 0, oh = 0;
    assert_int_equal(srsw_decoder_render_size(dec, 0, 0, 0, 0, 0, &ow, &oh), SRSW_OK);
    assert_int_equal(ow, v->w);
    assert_int_equal(oh, v->h);
    srsw_image out = tu_image_alloc(ow, oh, v->c, v->d, 0, 1);
    assert_non_null(out.pixels);
    assert_int_equal(srsw_decoder_render(dec, 0, 0, 0, 0, 0, &out), SRSW_OK);
    hash_image(&out, hex);
    assert_string_equal(hex, v->sha);
    tu_image_free(&out);
    srsw_decoder_destroy(dec);
    free(data);
}

int main(void) {
    tu_filter_from_env();
    find_dir();
    g_sums_ok = parse_sums();
    g_errs_ok = parse_errors();
    static struct CMUnitTest tests[2 * MAX_LINES + 2];
    size_t nt = 0;
    tests[nt++] = (struct CMUnitTest)cmocka_unit_test(test_sha256_selftest);
    tests[nt++] = (struct CMUnitTest)cmocka_unit_test(test_sums_present);
    for (size_t i = 0; i < g_nlines; i++) {
        struct CMUnitTest t = {g_lines[i].name, test_vector, NULL, NULL, &g_lines[i]};
        tests[nt++] = t;
    }
    for (size_t i = 0; i < g_nerrs; i++) {
        struct CMUnitTest t = {g_errs[i].name, test_error_vector, NULL, NULL, &g_errs[i]};
        tests[nt++] = t;
    }
    return _cmocka_run_group_tests("vectors", tests, nt, NULL, NULL);
}
