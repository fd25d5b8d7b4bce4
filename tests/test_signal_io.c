/* test_signal_io.c - WAV and CSV signals and CSV curves (src/cli/signal_io.h):
 * byte-identical round trips of the corpus and of synthetic files, every
 * error path of the readers, and that a failed write leaves nothing. */
#define _XOPEN_SOURCE 700 /* mkdtemp */
#include "test_util.h"

#include <unistd.h>

#include "cli_util.h"
#include "image_io.h"
#include "signal_io.h"

/* ---- scratch directory, warnings ------------------------------------------ */

static char dir[256];

static int make_dir(void **state)
{
    (void)state;
    return tu_scratch_make(dir, sizeof dir, "test_signal_io");
}

static int remove_dir(void **state)
{
    (void)state;
    return tu_scratch_remove(dir);
}

static const char *path_in(const char *name)
{
    static char p[320];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return p;
}

static int dir_entries(void)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

static int warnings;
static char last_warning[512];

static void count_warning(const char *msg)
{
    warnings++;
    snprintf(last_warning, sizeof last_warning, "%s", msg);
}

static int setup(void **state)
{
    (void)state;
    warnings = 0;
    last_warning[0] = '\0';
    return 0;
}

/* ---- a WAV builder, independent of wav_io.c --------------------------------- */

typedef struct wbuf {
    uint8_t *b;
    size_t n;
} wbuf;

static wbuf wb_new(void)
{
    wbuf w = {malloc(1 << 21), 0};
    assert_non_null(w.b);
    return w;
}

static void wb_bytes(wbuf *w, const void *p, size_t n)
{
    assert_true(w->n + n <= (1u << 21));
    memcpy(w->b + w->n, p, n);
    w->n += n;
}

static void wb_le(wbuf *w, uint64_t v, int nbytes)
{
    for (int i = 0; i < nbytes; i++)
        w->b[w->n++] = (uint8_t)(v >> (8 * i));
}

static void wb_put32_at(wbuf *w, size_t at, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        w->b[at + i] = (uint8_t)(v >> (8 * i));
}

/* Start a chunk; returns where its size goes (patched by wb_end). */
static size_t wb_begin(wbuf *w, const char *id)
{
    wb_bytes(w, id, 4);
    wb_le(w, 0, 4);
    return w->n - 4;
}

static void wb_end(wbuf *w, size_t at)
{
    uint32_t size = (uint32_t)(w->n - at - 4);
    wb_put32_at(w, at, size);
    if (size & 1)
        w->b[w->n++] = 0;
}

static size_t wb_riff(wbuf *w)
{
    size_t at = wb_begin(w, "RIFF");
    wb_bytes(w, "WAVE", 4);
    return at;
}

static void wb_riff_end(wbuf *w, size_t at) { wb_put32_at(w, at, (uint32_t)(w->n - 8)); }

/* A PCM (or, ext set, WAVE_FORMAT_EXTENSIBLE) fmt chunk. */
static void wb_fmt(wbuf *w, uint32_t tag, uint32_t ch, uint32_t rate,
                   uint32_t bits, int ext)
{
    static const uint8_t tail[14] = {0, 0, 0, 0, 0x10, 0, 0x80, 0, 0, 0xAA,
                                     0, 0x38, 0x9B, 0x71};
    size_t at = wb_begin(w, "fmt ");
    wb_le(w, ext ? 0xFFFE : tag, 2);
    wb_le(w, ch, 2);
    wb_le(w, rate, 4);
    wb_le(w, (uint64_t)rate * ch * bits / 8, 4);
    wb_le(w, ch * bits / 8, 2);
    wb_le(w, bits, 2);
    if (ext) {
        wb_le(w, 22, 2);
        wb_le(w, bits, 2);
        wb_le(w, (1u << ch) - 1, 4);
        wb_le(w, tag, 2);
        wb_bytes(w, tail, sizeof tail);
    }
    wb_end(w, at);
}

/* ---- helpers ------------------------------------------------------------------ */

static uint8_t *slurp(const char *path, size_t *n)
{
    char err[512];
    uint8_t *d;
    assert_int_equal(cli_read_file(path, SIZE_MAX, &d, n, err, sizeof err), 0);
    return d;
}

/* encode(read(data)) == data. */
static void assert_csv_roundtrip(const uint8_t *d, size_t n, io_signal *s)
{
    char err[512];
    uint8_t *out;
    size_t on;
    if (io_read_csv_mem(d, n, "t.csv", s, err, sizeof err))
        fail_msg("%s", err);
    if (io_encode_csv(s, "t.csv", &out, &on, err, sizeof err))
        fail_msg("%s", err);
    if (on != n || memcmp(out, d, n) != 0)
        fail_msg("CSV round trip differs: %zu -> %zu bytes:\n%.*s", n, on,
                 (int)(on > 300 ? 300 : on), (const char *)out);
    free(out);
}

static void assert_wav_roundtrip(const uint8_t *d, size_t n, io_signal *s)
{
    char err[512];
    uint8_t *out;
    size_t on;
    if (io_read_wav_mem(d, n, "t.wav", s, err, sizeof err))
        fail_msg("%s", err);
    if (io_encode_wav(s, "t.wav", &out, &on, err, sizeof err))
        fail_msg("%s", err);
    assert_int_equal(on, n);
    assert_memory_equal(out, d, n);
    free(out);
}

static const char *corpus_or_skip(void)
{
    const char *c = tu_corpus_dir();
    if (!c) {
        print_message("corpus absent (../shared/corpus): skipped\n");
        skip();
    }
    return c;
}

static tu_paths corpus_files(const char *sub, const char *suffix)
{
    char p[4200];
    tu_paths ps;
    snprintf(p, sizeof p, "%s/%s", corpus_or_skip(), sub);
    ps = tu_find_files(p, suffix);
    if (ps.n == 0) {
        print_message("no %s files in %s: skipped\n", suffix, p);
        skip();
    }
    return ps;
}

/* ---- corpus ------------------------------------------------------------------- */

static void test_corpus_wav(void **state)
{
    tu_paths ps = corpus_files("signal", ".wav");
    (void)state;
    for (size_t i = 0; i < ps.n; i++) {
        size_t n;
        uint8_t *d = slurp(ps.p[i], &n);
        io_signal s;
        assert_wav_roundtrip(d, n, &s);
        assert_int_equal(s.channels, 1);
        assert_int_equal(s.ch[0].pcm_bits, 16);
        assert_int_equal(s.wav.sample_rate, 48000);
        assert_int_equal(s.length, (n - 44) / 2);
        assert_int_equal(warnings, 0);
        io_signal_free(&s);
        free(d);
    }
    tu_paths_free(&ps);
}

/* What each corpus series must read as: a check that the grid is right,
 * not only that the bytes come back. */
static void check_series(const char *path, const io_signal *s)
{
    if (strstr(path, "co2_weekly")) {
        assert_int_equal(s->channels, 1);
        assert_int_equal(s->length, 2284);
        assert_int_equal(s->ch[0].decimals, 1);
        assert_int_equal(s->ch[0].samples[0], 3161); /* 316.1 */
        assert_int_equal(s->csv.columns[0].channel, IO_CSV_TEXT);
        assert_string_equal(s->csv.columns[0].text, "1958-03-29");
    } else if (strstr(path, "elnino")) {
        assert_int_equal(s->length, 732);
        assert_int_equal(s->ch[0].decimals, 2);
        assert_int_equal(s->ch[0].fmt.style, IO_CSV_FIXED);
        assert_int_equal(s->ch[0].samples[1], 2420); /* 24.20 */
    } else if (strstr(path, "sunspots")) {
        assert_int_equal(s->channels, 2);
        assert_int_equal(s->length, 309);
        assert_int_equal(s->ch[0].samples[0], 17000); /* 1700.0 */
        assert_int_equal(s->ch[1].samples[0], 50);
    }
}

static void test_corpus_csv(void **state)
{
    tu_paths ps = corpus_files("signal", ".csv");
    (void)state;
    for (size_t i = 0; i < ps.n; i++) {
        size_t n;
        uint8_t *d = slurp(ps.p[i], &n);
        io_signal s;
        assert_csv_roundtrip(d, n, &s);
        check_series(ps.p[i], &s);
        io_signal_free(&s);
        free(d);
    }
    tu_paths_free(&ps);
}

/* Contours counted from the text, independently of csv_io.c. */
static uint32_t count_contours(const uint8_t *d, size_t n)
{
    uint32_t k = 0;
    const char *p = (const char *)d, *end = p + n, *prev = NULL;
    size_t prev_len = 0;
    for (const char *l = p; l < end;) {
        const char *nl = memchr(l, '\n', (size_t)(end - l));
        const char *c = nl ? nl : end, *comma = c;
        while (comma > l && comma[-1] != ',')
            comma--;
        if (*l != '#' && comma > l && strncmp(l, "x,", 2) != 0 &&
            (!prev || (size_t)(c - comma) != prev_len ||
             memcmp(prev, comma, prev_len) != 0)) {
            k++;
            prev = comma;
            prev_len = (size_t)(c - comma);
        }
        l = c + 1;
    }
    return k;
}

static void test_corpus_curves(void **state)
{
    tu_paths ps = corpus_files("curve", ".csv");
    char err[512];
    (void)state;
    for (size_t i = 0; i < ps.n; i++) {
        size_t n, on;
        uint8_t *d = slurp(ps.p[i], &n), *out;
        io_signal s;
        if (io_read_curve_mem(d, n, ps.p[i], &s, err, sizeof err))
            fail_msg("%s", err);
        assert_int_equal(s.curve_dims, 2);
        assert_int_equal(s.channels, 2);
        assert_int_equal(s.ch[0].decimals, 3);
        if (strstr(ps.p[i], "glyph_g"))
            assert_int_equal(s.contour_count, count_contours(d, n));
        if (strstr(ps.p[i], "horse"))
            assert_int_equal(s.contour_count, 1);
        assert_int_equal(s.contour_start[0], 0);
        for (uint32_t k = 1; k < s.contour_count; k++)
            assert_true(s.contour_start[k] > s.contour_start[k - 1]);
        assert_int_equal(io_encode_csv(&s, "t.csv", &out, &on, err, sizeof err), 0);
        assert_int_equal(on, n);
        assert_memory_equal(out, d, n);
        free(out);
        io_signal_free(&s);
        free(d);
    }
    tu_paths_free(&ps);
}

/* ---- synthetic WAVs ------------------------------------------------------------ */

static int64_t random_sample(tu_rng *r, uint32_t bits, uint32_t i)
{
    int64_t lo = bits == 8 ? 0 : -((int64_t)1 << (bits - 1));
    int64_t hi = bits == 8 ? 255 : -lo - 1;
    return i == 0 ? lo : i == 1 ? hi : tu_range(r, lo, hi);
}

/* A WAV of every depth and 1..8 channels, plain and EXTENSIBLE, with an
 * odd frame count (an odd data size is padded for 8-bit). */
static void test_wav_synthetic(void **state)
{
    static const uint32_t depths[4] = {8, 16, 24, 32};
    tu_rng rng;
    (void)state;
    tu_seed(&rng, 16);
    for (int ext = 0; ext < 2; ext++)
        for (int di = 0; di < 4; di++)
            for (uint32_t ch = 1; ch <= 8; ch++) {
                uint32_t bits = depths[di], frames = 101 + ch;
                int64_t want[8][120];
                wbuf w = wb_new();
                size_t riff = wb_riff(&w), data;
                io_signal s;
                wb_fmt(&w, 1, ch, 44100 + ch, bits, ext);
                data = wb_begin(&w, "data");
                for (uint32_t i = 0; i < frames; i++)
                    for (uint32_t c = 0; c < ch; c++) {
                        want[c][i] = random_sample(&rng, bits, i);
                        wb_le(&w, (uint64_t)want[c][i], (int)bits / 8);
                    }
                wb_end(&w, data);
                wb_riff_end(&w, riff);
                assert_wav_roundtrip(w.b, w.n, &s);
                assert_int_equal(s.channels, ch);
                assert_int_equal(s.length, frames);
                assert_int_equal(s.wav.sample_rate, 44100 + ch);
                assert_int_equal(s.wav.format_tag, ext ? 0xFFFE : 1);
                for (uint32_t c = 0; c < ch; c++) {
                    assert_int_equal(s.ch[c].pcm_bits, bits);
                    assert_int_equal(s.ch[c].pcm_unsigned, bits == 8);
                    assert_memory_equal(s.ch[c].samples, want[c],
                                        frames * sizeof(int64_t));
                }
                io_signal_free(&s);
                free(w.b);
            }
}

/* LIST with an odd size (padded), a chunk after data, bytes after the
 * RIFF form: all written back in place. */
static void test_wav_chunks_kept(void **state)
{
    wbuf w = wb_new();
    size_t riff = wb_riff(&w), at;
    io_signal s;
    (void)state;
    at = wb_begin(&w, "LIST");
    wb_bytes(&w, "INFOINAM\x05\0\0\0abcd\0", 17);
    wb_end(&w, at);
    wb_fmt(&w, 1, 2, 8000, 16, 0);
    at = wb_begin(&w, "data");
    wb_le(&w, 0x1234fffe, 4);
    wb_end(&w, at);
    at = wb_begin(&w, "cue ");
    wb_le(&w, 0, 4);
    wb_end(&w, at);
    wb_riff_end(&w, riff);
    wb_bytes(&w, "TAG-trailer", 11);
    assert_wav_roundtrip(w.b, w.n, &s);
    assert_int_equal(s.wav.chunk_count, 4);
    assert_memory_equal(s.wav.chunks[0].id, "LIST", 4);
    assert_int_equal(s.wav.chunks[0].size, 17);
    assert_memory_equal(s.wav.chunks[3].id, "cue ", 4);
    assert_int_equal(s.wav.trailer_size, 11);
    assert_int_equal(s.ch[0].samples[0], -2);
    assert_int_equal(s.ch[1].samples[0], 0x1234);
    io_signal_free(&s);
    free(w.b);
}

/* Streamed: sizes 0xFFFFFFFF or past the end are clamped, with a warning,
 * to whole frames; the rewritten file has the right sizes. */
static void test_wav_streamed(void **state)
{
    char err[512];
    for (int variant = 0; variant < 2; variant++) {
        wbuf w = wb_new();
        size_t riff = wb_riff(&w), at, on;
        uint8_t *out;
        io_signal s, t;
        (void)state;
        wb_fmt(&w, 1, 1, 8000, 16, 0);
        at = wb_begin(&w, "data");
        for (int i = 0; i < 10; i++)
            wb_le(&w, (uint64_t)(i * 100), 2);
        wb_le(&w, 7, 1); /* half a frame */
        wb_put32_at(&w, at, variant ? 0xFFFFFFFFu : 1000);
        wb_put32_at(&w, riff, variant ? 0xFFFFFFFFu : 2000);
        warnings = 0;
        assert_int_equal(io_read_wav_mem(w.b, w.n, "t.wav", &s, err, sizeof err), 0);
        assert_int_equal(warnings, 1);
        assert_non_null(strstr(last_warning, "10 frames"));
        assert_int_equal(s.length, 10);
        assert_int_equal(s.ch[0].samples[9], 900);
        assert_int_equal(io_encode_wav(&s, "t.wav", &out, &on, err, sizeof err), 0);
        assert_int_equal(on, 44 + 20);
        assert_int_equal(io_read_wav_mem(out, on, "t.wav", &t, err, sizeof err), 0);
        assert_int_equal(warnings, 1);
        assert_int_equal(t.length, 10);
        io_signal_free(&s);
        io_signal_free(&t);
        free(out);
        free(w.b);
    }
}

/* ---- malformed WAVs --------------------------------------------------------------- */

typedef enum {
    W_SHORT, W_NOT_RIFF, W_NOT_WAVE, W_RF64, W_RIFF_SMALL, W_FMT_SIZE,
    W_ADPCM, W_FLOAT, W_EXT_FLOAT, W_EXT_SHORT, W_ZERO_CH, W_MANY_CH, W_BITS12,
    W_ALIGN, W_RATE0, W_DATA_FIRST, W_TWO_FMT, W_TWO_DATA, W_NO_DATA, W_NO_FMT,
    W_FMT_CUT, W_ABSURD_LIST, W_CUT_HEADER, W_PARTIAL_FRAME, W_COUNT
} wav_case;

static const char *const wav_expect[W_COUNT] = {
    "truncated RIFF header", "not a RIFF file", "not WAVE", "RF64",
    "RIFF size 0 is too small", "fmt chunk of 14 bytes", "MS ADPCM",
    "floating-point", "floating-point", "EXTENSIBLE fmt chunk of 18 bytes",
    "0 channels", "65 channels", "12 bits per sample", "block align 3",
    "sample rate 0", "data chunk comes before the fmt chunk",
    "a second fmt chunk", "a second data chunk", "no data chunk",
    "no fmt chunk", "truncated 'fmt ' chunk", "truncated 'LIST' chunk",
    "truncated chunk header", "not a whole number of 4-byte frames"};

static void wb_data(wbuf *w, size_t bytes)
{
    size_t at = wb_begin(w, "data");
    for (size_t i = 0; i < bytes; i++)
        wb_le(w, i, 1);
    wb_end(w, at);
}

/* A raw fmt chunk: tag, channels, rate, align, bits (+ cbSize 0 when
 * size18 is set: too short for EXTENSIBLE). */
static void wb_fmt_raw(wbuf *w, uint32_t tag, uint32_t ch, uint32_t rate,
                       uint32_t align, uint32_t bits, int size18)
{
    size_t at = wb_begin(w, "fmt ");
    wb_le(w, tag, 2);
    wb_le(w, ch, 2);
    wb_le(w, rate, 4);
    wb_le(w, rate * align, 4);
    wb_le(w, align, 2);
    wb_le(w, bits, 2);
    if (size18)
        wb_le(w, 0, 2);
    wb_end(w, at);
}

static void build_bad_wav(wbuf *w, wav_case k)
{
    size_t riff;
    if (k == W_SHORT || k == W_NOT_RIFF || k == W_RF64) {
        if (k == W_SHORT)
            wb_bytes(w, "RIFF\4\0\0\0", 8);
        else if (k == W_NOT_RIFF)
            wb_bytes(w, "RIFX\4\0\0\0WAVE", 12);
        else
            wb_bytes(w, "RF64", 4);
        return;
    }
    riff = wb_riff(w);
    if (k == W_NOT_WAVE)
        memcpy(w->b + 8, "AVI ", 4);
    if (k == W_DATA_FIRST)
        wb_data(w, 4);
    if (k == W_NO_FMT) {
        size_t at = wb_begin(w, "LIST");
        wb_bytes(w, "INFO", 4);
        wb_end(w, at);
    }
    if (k == W_FMT_SIZE) {
        size_t at = wb_begin(w, "fmt ");
        wb_le(w, 0x00010001, 4); /* PCM, 1 channel */
        wb_le(w, 8000, 4);
        wb_le(w, 16000, 4);
        wb_le(w, 2, 2);
        wb_end(w, at);
    } else if (k == W_EXT_FLOAT) {
        wb_fmt(w, 3, 2, 8000, 32, 1);
    } else if (k != W_NO_FMT && k != W_FMT_CUT) {
        uint32_t tag = k == W_ADPCM ? 2 : k == W_FLOAT ? 3
                     : k == W_EXT_SHORT ? 0xFFFE : 1;
        uint32_t ch = k == W_ZERO_CH ? 0 : k == W_MANY_CH ? 65 : 2;
        uint32_t align = k == W_ALIGN ? 3 : k == W_MANY_CH ? 130 : 4;
        wb_fmt_raw(w, tag, ch, k == W_RATE0 ? 0 : 8000, align,
                   k == W_BITS12 ? 12 : 16, k == W_EXT_SHORT);
    }
    if (k == W_TWO_FMT)
        wb_fmt(w, 1, 2, 8000, 16, 0);
    if (k == W_ABSURD_LIST) {
        wb_begin(w, "LIST");
        wb_put32_at(w, w->n - 4, 0xFFFFFFF0u);
        wb_le(w, 0, 8);
    }
    if (k == W_FMT_CUT) {
        wb_begin(w, "fmt ");
        wb_put32_at(w, w->n - 4, 16);
        wb_le(w, 0x00010001, 4);
        wb_le(w, 8000, 4);
    } else if (k == W_CUT_HEADER) {
        wb_bytes(w, "LIS", 3);
    } else if (k != W_NO_DATA && k != W_DATA_FIRST && k != W_NO_FMT) {
        wb_data(w, k == W_PARTIAL_FRAME ? 6 : 8);
    }
    if (k == W_TWO_DATA)
        wb_data(w, 4);
    wb_riff_end(w, riff);
    if (k == W_RIFF_SMALL)
        wb_put32_at(w, riff, 0);
}

static void test_wav_errors(void **state)
{
    char err[512];
    (void)state;
    for (int k = 0; k < W_COUNT; k++) {
        wbuf w = wb_new();
        io_signal s;
        build_bad_wav(&w, (wav_case)k);
        err[0] = '\0';
        if (io_read_wav_mem(w.b, w.n, "t.wav", &s, err, sizeof err) != -1)
            fail_msg("case %d (%s) was accepted", k, wav_expect[k]);
        if (!strstr(err, wav_expect[k]) || strncmp(err, "t.wav: ", 7) != 0)
            fail_msg("case %d: expected '%s', got '%s'", k, wav_expect[k], err);
        assert_int_equal(s.channels, 0);
        assert_null(s.ch[0].samples);
        free(w.b);
    }
}

/* ---- writing WAV ------------------------------------------------------------------ */

static void make_signal(io_signal *s, uint32_t channels, uint32_t length,
                        uint32_t bits)
{
    char err[512];
    io_signal_init(s);
    assert_int_equal(io_signal_alloc(s, channels, length, "t", err, sizeof err), 0);
    for (uint32_t c = 0; c < channels; c++) {
        s->ch[c].pcm_bits = bits;
        s->ch[c].pcm_unsigned = bits == 8;
        for (uint32_t i = 0; i < length; i++)
            s->ch[c].samples[i] = (int64_t)(i * 7 + c) % 200 - (bits == 8 ? 0 : 100);
    }
    assert_int_equal(io_wav_info_init(&s->wav, 22050, channels, bits), 0);
}

static void expect_wav_error(const io_signal *s, const char *want)
{
    char err[512] = "";
    uint8_t *out = (uint8_t *)"x";
    size_t on = 1;
    assert_int_equal(io_encode_wav(s, "o.wav", &out, &on, err, sizeof err), -1);
    assert_null(out);
    if (!strstr(err, want))
        fail_msg("expected '%s', got '%s'", want, err);
}

static void test_wav_write_errors(void **state)
{
    io_signal s;
    (void)state;
    make_signal(&s, 2, 10, 16);
    s.ch[1].samples[3] = 32768;
    expect_wav_error(&s, "channel 1 sample 3 is 32768, outside 16-bit PCM");
    s.ch[1].samples[3] = 0;
    s.ch[1].pcm_bits = 24;
    expect_wav_error(&s, "channel 1 is 24-bit");
    s.ch[1].pcm_bits = 16;
    s.ch[0].decimals = 1;
    expect_wav_error(&s, "decimals");
    s.ch[0].decimals = 0;
    s.wav.format_tag = 0;
    expect_wav_error(&s, "no WAV format");
    io_signal_free(&s);
    make_signal(&s, 1, 4, 8);
    s.ch[0].samples[0] = -1; /* 8-bit is unsigned */
    expect_wav_error(&s, "outside 8-bit PCM");
    io_signal_free(&s);
}

/* A signal made in memory, written as WAV then CSV and read back. */
static void test_new_signal_roundtrip(void **state)
{
    char err[512];
    io_signal s, w, c;
    uint8_t *out;
    size_t on;
    (void)state;
    make_signal(&s, 3, 50, 24);
    s.ch[2].samples[7] = -8388608;
    assert_int_equal(io_encode_wav(&s, "o.wav", &out, &on, err, sizeof err), 0);
    assert_int_equal(on, 44 + 50 * 9);
    assert_int_equal(io_read_wav_mem(out, on, "o.wav", &w, err, sizeof err), 0);
    free(out);
    assert_int_equal(io_encode_csv(&w, "o.csv", &out, &on, err, sizeof err), 0);
    assert_true(on > 14 && memcmp(out, "ch1,ch2,ch3\n-100,-99,-98\n", 25) == 0);
    assert_int_equal(io_read_csv_mem(out, on, "o.csv", &c, err, sizeof err), 0);
    free(out);
    for (uint32_t k = 0; k < 3; k++)
        assert_memory_equal(c.ch[k].samples, s.ch[k].samples, 50 * sizeof(int64_t));
    io_signal_free(&s);
    io_signal_free(&w);
    io_signal_free(&c);
}

/* ---- CSV ------------------------------------------------------------------------- */

typedef struct csv_case {
    const char *text;
    uint32_t channels, decimals, style;
    int64_t first; /* channel 0, row 0 */
} csv_case;

static const csv_case csv_ok[] = {
    {"a,b\n1,2\n-3,4\n", 2, 0, IO_CSV_FIXED, 1},
    {"v\n317.0\n316.1\n2.25\n", 1, 2, IO_CSV_TRIMMED, 31700},
    {"v\n317\n316.1\n", 1, 1, IO_CSV_TRIMMED, 3170},
    {"v\n1.50\n2.5\n", 1, 2, IO_CSV_PER_CELL, 150},
    {"t\n-0.0\n1.5\n-2.0\n", 1, 1, IO_CSV_PER_CELL, 0},
    {"t\n+1.5\n-2.0\n+0.0\n", 1, 1, IO_CSV_FIXED, 15},
    {"t\n+1\n2\n", 1, 0, IO_CSV_PER_CELL, 1},
    {"a;b\r\n1;2,5\r\n3;4,5\r\n", 1, 0, IO_CSV_FIXED, 1},
    {"a\tb\n1\t-2\n", 2, 0, IO_CSV_FIXED, 1},
    {"a\n1\n2", 1, 0, IO_CSV_FIXED, 1},
    {"\xEF\xBB\xBF" "a\n1\n", 1, 0, IO_CSV_FIXED, 1},
    {"name,v\n\"x, y\",1\n\"q\"\"\",2\n", 1, 0, IO_CSV_FIXED, 1},
    {"# hi\n#\na\n0.5\n", 1, 1, IO_CSV_FIXED, 5},
    {"v\n9223372036854775807\n-9223372036854775807\n", 1, 0, IO_CSV_FIXED, INT64_MAX},
    {"v\n0.000000000000000001\n-0.999999999999999999\n", 1, 18, IO_CSV_FIXED, 1},
    {"id,v\n007,1\n008,2\n", 1, 0, IO_CSV_FIXED, 1},
    {",v\nx,1\n,2\n", 1, 0, IO_CSV_FIXED, 1},
    {"date,co2\n1958-03-29,316.1\n1958-04-05,317.3\n", 1, 1, IO_CSV_FIXED, 3161},
};

static void test_csv_formats(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof csv_ok / sizeof csv_ok[0]; i++) {
        const csv_case *k = &csv_ok[i];
        io_signal s;
        assert_csv_roundtrip((const uint8_t *)k->text, strlen(k->text), &s);
        if (s.channels != k->channels || s.ch[0].decimals != k->decimals ||
            s.ch[0].fmt.style != k->style || s.ch[0].samples[0] != k->first)
            fail_msg("case %zu: %u channels, %u decimals, style %u, first %lld",
                     i, s.channels, s.ch[0].decimals, s.ch[0].fmt.style,
                     (long long)s.ch[0].samples[0]);
        io_signal_free(&s);
    }
}

typedef struct csv_bad {
    const char *text;
    size_t len; /* 0: strlen */
    const char *expect;
} csv_bad;

static const csv_bad csv_errors[] = {
    {"", 0, "t.csv: empty file"},
    {"# a\n", 0, "no header row (only '#' comments)"},
    {"1,2\n3,4\n", 0, "no header row: line 1 holds numbers"},
    {"a,b\n", 0, "no data rows"},
    {"d,co2\nx,1.5\ny,1.6\nz,NaN\n", 0, "line 4 (data row 3), column 2 (co2): not a number of the form -123.45: 'NaN'"},
    {"a,b\n1,2\n3,\n", 0, "line 3 (data row 2), column 2 (b): an empty cell"},
    {"a,b\n1,2\n3\n", 0, "line 3 has 1 fields, the header 2 (ragged row)"},
    {"a,b\n1,2,3\n", 0, "line 2 has more than 2 fields"},
    {"a\r\n1\n", 0, "line 2 ends in LF, the lines before it in CR LF"},
    {"a\n1\r2\n", 0, "line 2 holds a carriage return"},
    {"a\n1\0\n", 5, "line 2 holds a NUL byte"},
    {"a,b\n\"x,1\n", 0, "line 2: a quote is not closed"},
    {"a,b\n\"x\"y,1\n", 0, "line 2: a quote is not closed, or text follows"},
    {"a\n1\n# c\n2\n", 0, "line 3: '#' comment lines are only allowed before the header"},
    {"v\n1\n1.0000000000000000001\n", 0, "line 3 (data row 2), column 1 (v): more than 18 decimals"},
    {"v\n1\n99999999999999999999\n", 0, "too large for 64 bits in '99999999999999999999'"},
    {"v\n9223372036854775807\n0.5\n", 0, "line 2 (data row 1), column 1 (v): a number too large for 64 bits on the column's grid"},
    {"v\n1\n007\n", 0, "line 3 (data row 2), column 1 (v): a leading zero"},
    {"v\n1\n1e5\n", 0, "not a number of the form -123.45: '1e5'"},
    {"v\n1\n.5\n", 0, "not a number of the form -123.45: '.5'"},
    {"a\nx\n", 0, "no numeric column"},
    {"\na\n1\n", 0, "line 1 is empty"},
};

static void test_csv_errors(void **state)
{
    char err[512];
    (void)state;
    for (size_t i = 0; i < sizeof csv_errors / sizeof csv_errors[0]; i++) {
        const csv_bad *k = &csv_errors[i];
        size_t n = k->len ? k->len : strlen(k->text);
        io_signal s;
        err[0] = '\0';
        if (io_read_csv_mem((const uint8_t *)k->text, n, "t.csv", &s, err,
                            sizeof err) != -1)
            fail_msg("case %zu accepted", i);
        if (!strstr(err, k->expect) || strncmp(err, "t.csv: ", 7) != 0)
            fail_msg("case %zu: expected '%s', got '%s'", i, k->expect, err);
        assert_int_equal(s.channels, 0);
        assert_null(s.csv.columns);
    }
}

/* 65 numeric columns: one more than a signal holds. */
static void test_csv_too_many_channels(void **state)
{
    char text[1024], err[512];
    size_t n = 0;
    io_signal s;
    (void)state;
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 65; c++)
            n += (size_t)snprintf(text + n, sizeof text - n, r ? "%d%c" : "c%d%c",
                                  c, c == 64 ? '\n' : ',');
    assert_int_equal(io_read_csv_mem((uint8_t *)text, n, "t.csv", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "65 numeric columns (at most 64 channels)"));
}

static void test_csv_write_errors(void **state)
{
    static const char text[] = "name,v\nx,1.5\ny,-2.5\n";
    char err[512];
    io_signal s;
    uint8_t *out;
    size_t on;
    (void)state;
    assert_csv_roundtrip((const uint8_t *)text, strlen(text), &s);
    s.csv.columns[0].text[0] = ','; /* a cell holding the separator */
    assert_int_equal(io_encode_csv(&s, "o.csv", &out, &on, err, sizeof err), -1);
    assert_non_null(strstr(err, "CSV column 1 is invalid"));
    s.csv.columns[0].text[0] = 'x';
    s.csv.columns[1].channel = IO_CSV_TEXT; /* channel 0 in no column */
    assert_int_equal(io_encode_csv(&s, "o.csv", &out, &on, err, sizeof err), -1);
    assert_non_null(strstr(err, "CSV column 2 is invalid"));
    s.csv.columns[1].channel = 0;
    assert_int_equal(io_encode_csv(&s, "o.csv", &out, &on, err, sizeof err), 0);
    assert_int_equal(on, strlen(text));
    free(out);
    io_signal_free(&s);
}

/* ---- curves ----------------------------------------------------------------------- */

static void test_curve_layout(void **state)
{
    static const char text[] = "id,z,y,x,contour,w\na,3,2,1.5,5,9\nb,3,2,1,6,9\n"
                               "c,3,2,1,6,9\n";
    char err[512];
    io_signal s;
    uint8_t *out;
    size_t on;
    (void)state;
    assert_int_equal(io_read_curve_mem((const uint8_t *)text, strlen(text), "t.csv",
                                       &s, err, sizeof err), 0);
    assert_int_equal(s.curve_dims, 3);
    assert_int_equal(s.channels, 4); /* x, y, z, w */
    assert_int_equal(s.ch[0].samples[0], 15);
    assert_int_equal(s.ch[1].samples[0], 2);
    assert_int_equal(s.ch[2].samples[0], 3);
    assert_int_equal(s.ch[3].samples[0], 9);
    assert_int_equal(s.contour_count, 2);
    assert_int_equal(s.contour_start[1], 1);
    assert_int_equal(s.contour_base, 5);
    assert_int_equal(io_encode_csv(&s, "o.csv", &out, &on, err, sizeof err), 0);
    assert_int_equal(on, strlen(text));
    assert_memory_equal(out, text, on);
    free(out);
    io_signal_free(&s);
}

static void test_curve_errors(void **state)
{
    static const char *const cases[][2] = {
        {"x,v\n1,2\n", "no 'y' column: a curve needs numeric x and y"},
        {"x,y,contour\n1,2,0\n1,2,2\n", "line 3: contour 2 follows contour 0"},
        {"x,y,contour\n1,2,1\n1,2,0\n", "line 3: contour 0 follows contour 1"},
        {"x,y,contour\n1,2,0.5\n", "plain integers"},
        {"x,y,X\n1,2,3\n", "two 'x' columns"},
        {"x,y\na,2\n", "the 'x' column does not hold numbers"},
    };
    char err[512];
    (void)state;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        io_signal s;
        err[0] = '\0';
        assert_int_equal(io_read_curve_mem((const uint8_t *)cases[i][0],
                                           strlen(cases[i][0]), "t.csv", &s,
                                           err, sizeof err), -1);
        if (!strstr(err, cases[i][1]))
            fail_msg("case %zu: expected '%s', got '%s'", i, cases[i][1], err);
        assert_int_equal(s.channels, 0);
    }
}

/* ---- files -------------------------------------------------------------------------- */

static void put_file(const char *path, const void *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(d, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static void test_paths_and_failed_writes(void **state)
{
    static const char csv[] = "t,v\nA,1\n";
    char err[512], out_path[400];
    io_signal s, w;
    struct stat st;
    int before;
    (void)state;
    put_file(path_in("in.csv"), csv, strlen(csv));
    assert_int_equal(io_read_signal_path(path_in("in.csv"), &s, err, sizeof err), 0);
    assert_int_equal(s.format, IO_SIG_CSV);
    assert_int_equal(io_signal_format_for_path("a.WAV", &s), IO_SIG_WAV);
    assert_int_equal(io_signal_format_for_path("-", &s), IO_SIG_CSV);
    /* a missing directory: an error, and nothing anywhere */
    snprintf(out_path, sizeof out_path, "%s/missing/o.csv", dir);
    before = dir_entries();
    assert_int_equal(io_write_signal(out_path, &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "missing/o.csv"));
    assert_int_not_equal(stat(out_path, &st), 0);
    /* a signal a WAV cannot hold: no file, no temporary */
    assert_int_equal(io_write_signal(path_in("o.wav"), &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "no WAV format"));
    assert_int_equal(dir_entries(), before);
    /* and a good write of the same signal */
    s.ch[0].pcm_bits = 8;
    s.ch[0].pcm_unsigned = 1;
    assert_int_equal(io_wav_info_init(&s.wav, 8000, 1, 8), 0);
    assert_int_equal(io_write_signal(path_in("o.wav"), &s, err, sizeof err), 0);
    assert_int_equal(io_read_signal_path(path_in("o.wav"), &w, err, sizeof err), 0);
    assert_int_equal(w.format, IO_SIG_WAV);
    assert_int_equal(w.ch[0].samples[0], 1);
    io_signal_free(&w);
    assert_int_equal(io_read_signal_path(path_in("none.wav"), &w, err, sizeof err), -1);
    io_signal_free(&s);
    io_signal_free(&w);
}

static void test_alloc_limits(void **state)
{
    char err[512];
    io_signal s;
    (void)state;
    io_signal_init(&s);
    assert_int_equal(io_signal_alloc(&s, 0, 10, "t", err, sizeof err), -1);
    assert_non_null(strstr(err, "0 channels"));
    assert_int_equal(io_signal_alloc(&s, 65, 10, "t", err, sizeof err), -1);
    assert_int_equal(io_signal_alloc(&s, 64, 0, "t", err, sizeof err), 0);
    assert_int_equal(s.length, 0);
    assert_non_null(s.ch[63].samples);
    io_signal_free(&s);
    assert_int_equal(io_wav_info_init(&s.wav, 0, 1, 16), -1);
    assert_int_equal(io_wav_info_init(&s.wav, 8000, 1, 12), -1);
    assert_int_equal(io_wav_info_init(&s.wav, 0xFFFFFFFFu, 64, 32), -1);
}

int main(void)
{
    tu_filter_from_env();
    io_set_warning_handler(count_warning);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_corpus_wav, setup),
        cmocka_unit_test_setup(test_corpus_csv, setup),
        cmocka_unit_test_setup(test_corpus_curves, setup),
        cmocka_unit_test_setup(test_wav_synthetic, setup),
        cmocka_unit_test_setup(test_wav_chunks_kept, setup),
        cmocka_unit_test_setup(test_wav_streamed, setup),
        cmocka_unit_test_setup(test_wav_errors, setup),
        cmocka_unit_test_setup(test_wav_write_errors, setup),
        cmocka_unit_test_setup(test_new_signal_roundtrip, setup),
        cmocka_unit_test_setup(test_csv_formats, setup),
        cmocka_unit_test_setup(test_csv_errors, setup),
        cmocka_unit_test_setup(test_csv_too_many_channels, setup),
        cmocka_unit_test_setup(test_csv_write_errors, setup),
        cmocka_unit_test_setup(test_curve_layout, setup),
        cmocka_unit_test_setup(test_curve_errors, setup),
        cmocka_unit_test_setup(test_paths_and_failed_writes, setup),
        cmocka_unit_test_setup(test_alloc_limits, setup),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
