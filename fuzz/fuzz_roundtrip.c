/* fuzz_roundtrip.c - encode a small image described by the input, decode
 * it, and check what the format promises.
 *
 * Input: 9 parameter bytes, then pixel bytes (cycled when short; none
 * means all zero).
 *   b0  width  = 1 + b0 % 64; bits 6-7 the rule (options.filter): 0 the
 *       default (cubic), 1 open Chaikin, 2 open Faber, 3 cubic asked by
 *       name (SRSW_RULE_CUBIC: the default's bytes)
 *   b1  height = 1 + b1 % 64
 *   b2  bits 0-1 channels - 1; bit 2 coords (0 paper, 1 ortho);
 *       bit 3 threads (1 or 2); bits 4-5 pixel source (0 the bytes,
 *       1 smooth synthetic, 2 flat with a few dots, 3 PRNG noise; 1-3
 *       seeded from the bytes); bit 6 samples may exceed the bit depth
 *       (the encoder must then refuse the image with SRSW_EINVAL);
 *       bit 7 rows padded (stride > packed)
 *   b3  bit depth: b3 % 20 in 0..3 -> 8, 4..7 -> 16, else 1 + b3 % 16
 *   b4  quality = 1 + b4 % 100
 *   b5  max_error = b5 % 10 - 1   (-1 lossy, 0 lossless, 1..8 bounded)
 *   b6  levels = b6 % 7   (0 = automatic)
 *   b7  tile size = 16 + b7 % 49
 *   b8  bit 0: check the certified bound of every prefix of segments
 *       (bounded files); bit 1: encode again with the other thread count
 *       and compare the bytes; bit 2: check truncated decodes; bit 3: the
 *       encoder's full base-step search for bounded files (otherwise
 *       SRSW_EFFORT_FAST: a third of the work, so more inputs per second)
 *
 * Checked (abort() on failure): srsw_encode succeeds; the decoded image has
 * the source's width, height, channels and depth (and the HEAD the rule
 * and coordinates asked); max_error 0 decodes
 * bit-exact, max_error D within D on every sample, and the measured error
 * equals the encoder's certified bound; with b8 bit 0 every level boundary
 * of the progressive file decodes within info.level_bound[k]; renders at
 * every pyramid level succeed; the encoding does not depend on the thread
 * count; a truncated file gives SRSW_ETRUNCATED (with or without image as
 * asked). */
#include "fuzz_common.h"

typedef struct chunk_pos { uint64_t end; int levl; } chunk_pos;
typedef struct chunk_list { chunk_pos c[64]; int n; } chunk_list;

static void on_chunk(void *user, const char type[4], uint64_t offset, uint32_t length, int crc_ok) {
    chunk_list *l = user;
    FUZZ_CHECK(crc_ok == 1);
    if (l->n < 64) {
        l->c[l->n].end = offset + 12 + length;
        l->c[l->n].levl = memcmp(type, "LEVL", 4) == 0;
        l->n++;
    }
}

static uint32_t get_sample(const srsw_image *img, uint32_t x, uint32_t y, uint32_t c) {
    const uint8_t *row = (const uint8_t *)img->pixels + (size_t)y * img->stride;
    size_t i = (size_t)x * img->channels + c;
    return img->bit_depth > 8 ? ((const uint16_t *)(const void *)row)[i] : row[i];
}

/* max |expected - decoded| over the image; expected clips to the depth */
FUZZ_NO_COVERAGE
static uint32_t max_error(const srsw_image *src, const srsw_image *dec) {
    uint32_t maxv = (1u << src->bit_depth) - 1, m = 0;
    for (uint32_t y = 0; y < src->height; y++)
        for (uint32_t x = 0; x < src->width; x++)
            for (uint32_t c = 0; c < src->channels; c++) {
                uint32_t a = get_sample(src, x, y, c), b = get_sample(dec, x, y, c);
                if (a > maxv) a = maxv;
                uint32_t d = a > b ? a - b : b - a;
                if (d > m) m = d;
            }
    return m;
}

/* Does a sample exceed the declared bit depth? */
FUZZ_NO_COVERAGE
static int over_depth(const srsw_image *img) {
    uint32_t maxv = (1u << img->bit_depth) - 1;
    for (uint32_t y = 0; y < img->height; y++)
        for (uint32_t x = 0; x < img->width; x++)
            for (uint32_t c = 0; c < img->channels; c++)
                if (get_sample(img, x, y, c) > maxv) return 1;
    return 0;
}

FUZZ_NO_COVERAGE
static void fill_pixels(srsw_image *img, uint32_t mode, int over, const uint8_t *p, size_t n) {
    uint32_t maxv = (1u << img->bit_depth) - 1;
    uint32_t mask = over ? (img->bit_depth > 8 ? 0xFFFFu : 0xFFu) : maxv;
    fuzz_rng rng;
    uint32_t seed = 0;
    for (size_t i = 0; i < n && i < 16; i++) seed = seed * 131 + p[i];
    fuzz_rng_seed(&rng, seed);
    uint32_t fx = fuzz_rng_next(&rng) % 7 + 1, fy = fuzz_rng_next(&rng) % 7 + 1;
    size_t k = 0;
    for (uint32_t y = 0; y < img->height; y++)
        for (uint32_t x = 0; x < img->width; x++)
            for (uint32_t c = 0; c < img->channels; c++) {
                uint32_t v;
                switch (mode) {
                case 0:
                    if (!n) v = 0;
                    else if (img->bit_depth > 8) { v = (uint32_t)p[k % n] << 8 | p[(k + 1) % n]; k += 2; }
                    else v = p[k++ % n];
                    break;
                case 1: /* smooth: a sum of slow ramps plus a little noise */
                    v = (uint32_t)((uint64_t)maxv * ((x * fx + y * fy + c * 17) % 128) / 127);
                    v += fuzz_rng_next(&rng) % 3;
                    break;
                case 2:
                    v = (fuzz_rng_next(&rng) % 61 == 0) ? fuzz_rng_next(&rng) : maxv / 3;
                    break;
                default:
                    v = fuzz_rng_next(&rng);
                    break;
                }
                v &= mask;
                uint8_t *row = (uint8_t *)img->pixels + (size_t)y * img->stride;
                size_t i = (size_t)x * img->channels + c;
                if (img->bit_depth > 8) ((uint16_t *)(void *)row)[i] = (uint16_t)v;
                else row[i] = (uint8_t)v;
            }
}

static void fail_rc(const char *what, int rc) {
    fprintf(stderr, "fuzz_roundtrip: %s failed: %d (%s)\n", what, rc, srsw_strerror(rc));
    abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 9) return 0;
    srsw_image src;
    memset(&src, 0, sizeof src);
    src.width = 1 + data[0] % 64;
    src.height = 1 + data[1] % 64;
    src.channels = 1 + (data[2] & 3);
    uint32_t d3 = data[3] % 20;
    src.bit_depth = d3 < 4 ? 8 : d3 < 8 ? 16 : 1 + data[3] % 16;
    size_t row = srsw_image_row_bytes(src.width, src.channels, src.bit_depth);
    src.stride = row + ((data[2] & 0x80) ? (src.bit_depth > 8 ? 6 : 3) : 0);
    src.pixels = malloc(src.stride * src.height);
    FUZZ_CHECK(src.pixels != NULL);
    memset(src.pixels, 0xEE, src.stride * src.height);
    fill_pixels(&src, (data[2] >> 4) & 3, (data[2] >> 6) & 1, data + 9, size - 9);

    srsw_encode_options eo;
    srsw_encode_options_default(&eo);
    eo.quality = 1 + data[4] % 100;
    eo.max_error = data[5] % 10 - 1;
    eo.levels = data[6] % 7;
    eo.tile_size = 16 + data[7] % 49;
    eo.coords = (data[2] >> 2) & 1;
    eo.threads = 1 + ((data[2] >> 3) & 1);
    eo.effort = (data[8] & 8) ? 0 : SRSW_EFFORT_FAST;
    /* the two spare bits of b0 (seeds of fuzz/make_seeds.sh have them 0) */
    static const int filters[4] = {0, SRSW_RULE_CHAIKIN, SRSW_RULE_FABER, SRSW_RULE_CUBIC};
    eo.filter = filters[data[0] >> 6];
    uint8_t flags = data[8];

    uint8_t *enc = NULL;
    size_t enc_size = 0;
    srsw_encode_stats stats;
    int rc = srsw_encode(&src, &eo, NULL, 0, NULL, &enc, &enc_size, &stats);
    if (over_depth(&src)) {
        FUZZ_CHECK(rc == SRSW_EINVAL && enc == NULL);
        free(src.pixels);
        return 0;
    }
    if (rc) fail_rc("srsw_encode", rc);
    FUZZ_CHECK(enc && enc_size > 8 && stats.bytes == enc_size);

    if (flags & 2) {
        /* the bytes do not depend on the number of threads */
        srsw_encode_options eo2 = eo;
        eo2.threads = eo.threads == 1 ? 2 : 1;
        uint8_t *enc2 = NULL;
        size_t enc2_size = 0;
        rc = srsw_encode(&src, &eo2, NULL, 0, NULL, &enc2, &enc2_size, NULL);
        if (rc) fail_rc("srsw_encode (other thread count)", rc);
        FUZZ_CHECK(enc2_size == enc_size && memcmp(enc, enc2, enc_size) == 0);
        srsw_free(NULL, enc2);
    }

    srsw_decode_options dopt;
    srsw_decode_options_default(&dopt);
    dopt.threads = eo.threads;
    srsw_image dec;
    rc = srsw_decode(enc, enc_size, &dopt, NULL, 0, &dec);
    if (rc) fail_rc("srsw_decode", rc);
    FUZZ_CHECK(dec.width == src.width && dec.height == src.height);
    FUZZ_CHECK(dec.channels == src.channels && dec.bit_depth == src.bit_depth);
    uint32_t err = max_error(&src, &dec);
    if (eo.max_error >= 0) {
        if (err > (uint32_t)eo.max_error || (double)err != stats.certified_bound) {
            fprintf(stderr, "fuzz_roundtrip: %ux%u c%u d%u max_error %d levels %d tile %d: measured %u, "
                    "certified %g\n", src.width, src.height, src.channels, src.bit_depth, eo.max_error,
                    eo.levels, eo.tile_size, err, stats.certified_bound);
            abort();
        }
    } else {
        FUZZ_CHECK(stats.certified_bound == -1);
    }
    srsw_free(NULL, dec.pixels);

    /* incremental decode: chunk by chunk, renders at every level */
    chunk_list cl;
    memset(&cl, 0, sizeof cl);
    FUZZ_CHECK(srsw_list_chunks(enc, enc_size, on_chunk, &cl) == SRSW_OK);
    FUZZ_CHECK(cl.n >= 3 && cl.n < 64);
    srsw_decoder *d = NULL;
    FUZZ_CHECK(srsw_decoder_create(&dopt, NULL, &d) == SRSW_OK);
    uint64_t pos = 0;
    uint32_t nlevl = 0;
    for (int i = 0; i < cl.n; i++) {
        rc = srsw_decoder_feed(d, enc + pos, (size_t)(cl.c[i].end - pos));
        if (rc) fail_rc("srsw_decoder_feed", rc);
        pos = cl.c[i].end;
        srsw_info in;
        rc = srsw_decoder_info(d, &in);
        if (rc) fail_rc("srsw_decoder_info", rc);
        FUZZ_CHECK(in.width == src.width && in.height == src.height && in.channels == src.channels &&
                   in.bit_depth == src.bit_depth && in.tile_size == (uint32_t)eo.tile_size);
        FUZZ_CHECK(in.max_error == eo.max_error);
        FUZZ_CHECK(in.filter_id == (uint32_t)(eo.filter ? eo.filter : SRSW_RULE_CUBIC));
        FUZZ_CHECK(in.coords == (uint32_t)eo.coords);
        /* the encoder may use fewer levels than asked (no useless ones) */
        FUZZ_CHECK(in.levels <= (eo.levels ? (uint32_t)eo.levels : 16u));
        if (!cl.c[i].levl) continue;
        nlevl++;
        FUZZ_CHECK(in.levels_complete == nlevl);
        FUZZ_CHECK(in.complete == 0);
        int check_bound = (flags & 1) && eo.max_error >= 0;
        int check_levels = (flags & 1) || nlevl == in.segments;
        if (!check_bound && !check_levels) continue;
        for (uint32_t lv = 0; lv <= in.levels; lv++) {
            if (lv > 0 && !check_levels) break;
            uint32_t ow, oh;
            FUZZ_CHECK(srsw_decoder_render_size(d, lv, 0, 0, 0, 0, &ow, &oh) == SRSW_OK);
            srsw_image out;
            memset(&out, 0, sizeof out);
            out.width = ow; out.height = oh; out.channels = in.channels; out.bit_depth = in.bit_depth;
            out.stride = srsw_image_row_bytes(ow, in.channels, in.bit_depth);
            out.pixels = malloc(out.stride * oh);
            FUZZ_CHECK(out.pixels != NULL);
            rc = srsw_decoder_render(d, lv, 0, 0, 0, 0, &out);
            if (rc) fail_rc("srsw_decoder_render", rc);
            fuzz_check_range(&out);
            if (lv == 0) {
                FUZZ_CHECK(ow == src.width && oh == src.height);
                if (check_bound) {
                    int32_t b = in.level_bound[nlevl];
                    uint32_t e = max_error(&src, &out);
                    if (b < 0 || e > (uint32_t)b) {
                        fprintf(stderr, "fuzz_roundtrip: after %u segments: measured %u, level_bound %d\n",
                                nlevl, e, b);
                        abort();
                    }
                }
            }
            free(out.pixels);
        }
    }
    srsw_info in;
    FUZZ_CHECK(srsw_decoder_info(d, &in) == SRSW_OK && in.complete && nlevl == in.segments);
    srsw_decoder_destroy(d);

    if (flags & 4) {
        /* a strict prefix decodes only when allowed, and says it was cut */
        size_t cut = (size_t)(cl.c[0].end + (enc_size - cl.c[0].end) * (flags >> 3) / 32);
        if (cut >= enc_size) cut = enc_size - 1;
        rc = srsw_decode(enc, cut, &dopt, NULL, 0, &dec);
        FUZZ_CHECK(rc == SRSW_ETRUNCATED && dec.pixels == NULL);
        rc = srsw_decode(enc, cut, &dopt, NULL, 1, &dec);
        FUZZ_CHECK(rc == SRSW_ETRUNCATED && dec.pixels != NULL && dec.width == src.width &&
                   dec.height == src.height);
        srsw_free(NULL, dec.pixels);
    }

    srsw_free(NULL, enc);
    free(src.pixels);
    return 0;
}
