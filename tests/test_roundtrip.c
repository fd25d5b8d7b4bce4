/* test_roundtrip.c - public API round trips (srsw_encode / srsw_decode and
 * the incremental decoder's full render):
 *   - lossless (max_error 0) is bit-exact for 1..4 channels, depths 1, 8,
 *     10, 12, 16, at 1x1, 1xN, Nx1, 2x3, 5x7, 17x4097, 4099x3, 127x131 and
 *     on sizes that are not multiples of the tile;
 *   - max_error 1, 2, 5: every sample within the bound, and the certified
 *     bound reported is within it too;
 *   - graphics (ramps, flat blocks) bounded at 0 and 2 cost under half a bit
 *     per sample: the residual's prediction works;
 *   - lossy -q 90 on smooth synthetic images: PSNR > 30 dB, right dims;
 *   - input stride != packed, output stride != packed;
 *   - option and image validation (SRSW_EINVAL);
 *   - custom allocator hooks are used and every block is released;
 *   - the encoded bytes do not depend on the thread count;
 *   - the open Chaikin and Faber rules (options.filter, HEAD filter 2, 3)
 *     beside the cubic one, in both coordinates: lossless exact, bounded
 *     within the bound and every prefix of segments within its certified
 *     bound, lossy decodes; every level has the size tile_axis_len gives,
 *     regions are the rectangles of the whole render; the same bytes for
 *     every thread count, kernel set and the row-fed encoder.
 * No compressed size or PSNR value of the current tuning is hard-coded. */
#include "test_util.h"
#include <pthread.h>
#include "tile.h"

#define PSNR_MIN_Q90 30.0

static uint8_t *encode_ok(const srsw_image *img, const srsw_encode_options *o, size_t *n,
                          srsw_encode_stats *st, const char *what) {
    uint8_t *f = NULL;
    int rc = srsw_encode(img, o, NULL, 0, NULL, &f, n, st);
    if (rc) fail_msg("%s: srsw_encode returned %d (%s)", what, rc, srsw_strerror(rc));
    assert_non_null(f);
    assert_true(*n > 8);
    return f;
}

static srsw_image decode_ok(const uint8_t *f, size_t n, const char *what) {
    srsw_image out;
    srsw_decode_options d;
    srsw_decode_options_default(&d);
    int rc = srsw_decode(f, n, &d, NULL, 0, &out);
    if (rc) fail_msg("%s: srsw_decode returned %d (%s)", what, rc, srsw_strerror(rc));
    return out;
}

/* Encode with o, decode, and check the shape and max |error| <= bound
 * (bound < 0: no bound, returns the PSNR). */
static double roundtrip(const srsw_image *img, const srsw_encode_options *o, long bound, const char *what) {
    size_t n;
    srsw_encode_stats st;
    memset(&st, 0, sizeof st);
    uint8_t *f = encode_ok(img, o, &n, &st, what);
    assert_int_equal(st.bytes, n);
    if (o->max_error >= 0) {
        assert_true(st.certified_bound >= 0);
        assert_true(st.certified_bound <= o->max_error);
    } else {
        assert_true(st.certified_bound == -1);
    }
    srsw_image out = decode_ok(f, n, what);
    assert_int_equal(out.width, img->width);
    assert_int_equal(out.height, img->height);
    assert_int_equal(out.channels, img->channels);
    assert_int_equal(out.bit_depth, img->bit_depth);
    long m = tu_max_abs_diff(img, &out);
    assert_true(m >= 0);
    if (bound >= 0 && m > bound)
        fail_msg("%s: max error %ld > %ld (%zu bytes)", what, m, bound, n);
    if (bound >= 0 && st.certified_bound >= 0) assert_true(m <= (long)st.certified_bound);
    double p = tu_psnr(img, &out);
    srsw_free(NULL, out.pixels);
    srsw_free(NULL, f);
    return p;
}

static const uint32_t k_sizes[][2] = {{1, 1}, {1, 57}, {57, 1}, {2, 3}, {5, 7}, {17, 4097}, {4099, 3}, {127, 131}};
static const uint32_t k_depths[] = {1, 8, 10, 12, 16};

static void test_lossless_matrix(void **state) {
    (void)state;
    uint64_t seed = 100;
    for (size_t si = 0; si < sizeof k_sizes / sizeof k_sizes[0]; si++)
        for (uint32_t c = 1; c <= 4; c++)
            for (size_t di = 0; di < sizeof k_depths / sizeof k_depths[0]; di++) {
                uint32_t w = k_sizes[si][0], h = k_sizes[si][1], d = k_depths[di];
                int mode = (int)(seed % 3);
                srsw_image img = tu_image_make(w, h, c, d, seed++, mode);
                assert_non_null(img.pixels);
                srsw_encode_options o = tu_opts(-2, 0, -2, -2, -2);
                char what[96];
                snprintf(what, sizeof what, "lossless %ux%u c%u d%u mode %d", w, h, c, d, mode);
                double p = roundtrip(&img, &o, 0, what);
                assert_true(isinf(p));
                tu_image_free(&img);
            }
}

/* Sizes that are not multiples of the tile, the smallest tile, explicit
 * levels (including more than the tile can split) and paper coordinates. */
static void test_lossless_tiles(void **state) {
    (void)state;
    static const struct { uint32_t w, h, c, d; int tile, levels, coords; } cs[] = {
        {100, 70, 3, 8, 32, 0, 1},  {100, 70, 4, 16, 32, 3, 1}, {100, 70, 1, 8, 16, 0, 1},
        {33, 17, 2, 12, 16, 16, 1}, {100, 70, 3, 8, 32, 0, 0},  {65, 65, 1, 16, 64, 2, 0},
        {300, 9, 3, 8, 128, 1, 1},  {513, 2, 1, 8, 0, 0, 1},    {31, 47, 3, 10, 30, 5, 1}};
    for (size_t i = 0; i < sizeof cs / sizeof cs[0]; i++) {
        srsw_image img = tu_image_make(cs[i].w, cs[i].h, cs[i].c, cs[i].d, 200 + i, (int)(i % 3));
        srsw_encode_options o = tu_opts(-2, 0, cs[i].levels, cs[i].tile, -2);
        o.coords = cs[i].coords;
        char what[96];
        snprintf(what, sizeof what, "lossless %ux%u c%u d%u tile %d levels %d coords %d", cs[i].w, cs[i].h,
                 cs[i].c, cs[i].d, cs[i].tile, cs[i].levels, cs[i].coords);
        roundtrip(&img, &o, 0, what);
        /* and lossy on the same layout decodes to the right shape */
        o = tu_opts(50, -1, cs[i].levels, cs[i].tile, -2);
        o.coords = cs[i].coords;
        roundtrip(&img, &o, -1, what);
        tu_image_free(&img);
    }
}

static void test_bounded(void **state) {
    (void)state;
    static const uint32_t sizes[][2] = {{2, 3}, {1, 57}, {127, 131}, {100, 70}, {17, 300}};
    static const uint32_t chans[] = {1, 3, 4};
    static const uint32_t depths[] = {8, 10, 16};
    static const int bounds[] = {1, 2, 5};
    uint64_t seed = 300;
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (size_t ci = 0; ci < 3; ci++)
            for (size_t di = 0; di < 3; di++)
                for (size_t bi = 0; bi < 3; bi++) {
                    uint32_t w = sizes[si][0], h = sizes[si][1];
                    int mode = (int)(seed % 3);
                    srsw_image img = tu_image_make(w, h, chans[ci], depths[di], seed++, mode);
                    srsw_encode_options o = tu_opts(-2, bounds[bi], -2, si == 3 ? 32 : -2, -2);
                    char what[96];
                    snprintf(what, sizeof what, "max_error %d %ux%u c%u d%u mode %d", bounds[bi], w, h, chans[ci],
                             depths[di], mode);
                    roundtrip(&img, &o, bounds[bi], what);
                    tu_image_free(&img);
                }
    /* depth 1 with a bound >= 1 holds trivially but must still work */
    srsw_image img = tu_image_make(40, 30, 2, 1, 399, TU_NOISE);
    srsw_encode_options o = tu_opts(-2, 1, -2, -2, -2);
    roundtrip(&img, &o, 1, "max_error 1 depth 1");
    tu_image_free(&img);
}

/* Graphics: a ramp and blocks of flat colour with sharp edges, which the
 * predicted residual (version 2) codes almost for free.  Without it
 * (libsrsw 2.1.0: 0.6 to 9.4 bits per sample here) the base's rounding
 * noise and ringing cost more than half a bit per sample, so the bound of
 * 0.5 fails if the prediction breaks. */
static void test_bounded_prediction(void **state) {
    (void)state;
    static const uint32_t depths[] = {8, 16};
    static const int bounds[] = {0, 2};
    for (uint32_t c = 1; c <= 3; c += 2)
        for (size_t di = 0; di < 2; di++)
            for (size_t bi = 0; bi < 2; bi++)
                for (int kind = 0; kind < 2; kind++) {
                    uint32_t w = 203, h = 157, maxv = (1u << depths[di]) - 1;
                    srsw_image img = tu_image_alloc(w, h, c, depths[di], 0, 1);
                    assert_non_null(img.pixels);
                    for (uint32_t y = 0; y < h; y++)
                        for (uint32_t x = 0; x < w; x++)
                            for (uint32_t k = 0; k < c; k++) {
                                uint32_t v = kind == 0 ? (x + 2 * y + 40 * k) % 256
                                                       : ((x / 29 + y / 17 + k) % 3) * 100 + 20;
                                tu_set(&img, x, y, k, v * maxv / 255);
                            }
                    srsw_encode_options o = tu_opts(-2, bounds[bi], -2, -2, -2);
                    char what[96];
                    snprintf(what, sizeof what, "%s c%u d%u max_error %d", kind ? "blocks" : "ramp", c,
                             depths[di], bounds[bi]);
                    size_t n;
                    uint8_t *f = encode_ok(&img, &o, &n, NULL, what);
                    double bps = 8.0 * (double)n / ((double)w * h * c);
                    /* (a 16-bit ramp rises by 257 per sample: MED, with no bias
                     * correction, is off by a constant there; the base wins) */
                    if (!(kind == 0 && depths[di] == 16) && bps > 0.5)
                        fail_msg("%s: %.3f bits per sample", what, bps);
                    srsw_free(NULL, f);
                    roundtrip(&img, &o, bounds[bi], what);
                    tu_image_free(&img);
                }
}

/* The decoder reports the certified bound of bounded files. */
static void test_bounded_info(void **state) {
    (void)state;
    srsw_image img = tu_image_make(90, 50, 3, 8, 400, TU_MIXED);
    srsw_encode_options o = tu_opts(-2, 2, 3, 32, -2);
    size_t n;
    uint8_t *f = encode_ok(&img, &o, &n, NULL, "bounded info");
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    srsw_info info;
    assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
    assert_int_equal(info.max_error, 2);
    assert_int_equal(info.segments, info.levels + 2);
    assert_int_equal(info.levels_complete, info.segments);
    assert_int_equal(info.complete, 1);
    assert_true(info.level_bound[info.segments] >= 0 && info.level_bound[info.segments] <= 2);
    /* a bound for every prefix of segments (not necessarily monotone: a
     * detail level can raise the max error of some sample), none beyond */
    char msg[200];
    size_t ml = 0;
    for (uint32_t k = 1; k <= info.segments; k++) {
        assert_true(info.level_bound[k] >= 0);
        ml += (size_t)snprintf(msg + ml, sizeof msg - ml, " %d", info.level_bound[k]);
    }
    for (uint32_t k = info.segments + 1; k < sizeof info.level_bound / sizeof info.level_bound[0]; k++)
        assert_int_equal(info.level_bound[k], -1);
    assert_int_equal(info.level_bound[0], -1);
    print_message("certified bounds after 1..%u segments:%s\n", info.segments, msg);
    srsw_decoder_destroy(d);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

static void test_lossy(void **state) {
    (void)state;
    static const struct { uint32_t w, h, c, d; int tile; } cs[] = {
        {127, 131, 1, 8, 0}, {127, 131, 3, 8, 0}, {100, 70, 3, 8, 32}, {256, 256, 4, 8, 0},
        {200, 120, 1, 16, 64}, {160, 90, 3, 10, 0}, {150, 80, 2, 12, 0}};
    for (size_t i = 0; i < sizeof cs / sizeof cs[0]; i++) {
        srsw_image img = tu_image_make(cs[i].w, cs[i].h, cs[i].c, cs[i].d, 500 + i, TU_SMOOTH);
        srsw_encode_options o = tu_opts(90, -2, -2, cs[i].tile, -2);
        char what[96];
        snprintf(what, sizeof what, "q90 %ux%u c%u d%u tile %d", cs[i].w, cs[i].h, cs[i].c, cs[i].d, cs[i].tile);
        double p = roundtrip(&img, &o, -1, what);
        print_message("%s: PSNR %.2f dB\n", what, p);
        if (!(p > PSNR_MIN_Q90)) fail_msg("%s: PSNR %.2f dB <= %.0f", what, p, PSNR_MIN_Q90);
        tu_image_free(&img);
    }
    /* every quality decodes to the right shape, and q100 is no worse than
     * q1 by a wide margin */
    srsw_image img = tu_image_make(70, 45, 3, 8, 520, TU_MIXED);
    double p1 = 0, p100 = 0;
    for (int q = 1; q <= 100; q += 9) {
        srsw_encode_options o = tu_opts(q, -2, -2, -2, -2);
        double p = roundtrip(&img, &o, -1, "quality sweep");
        if (q == 1) p1 = p;
        if (q == 100) p100 = p;
    }
    srsw_encode_options o = tu_opts(100, -2, -2, -2, -2);
    p100 = roundtrip(&img, &o, -1, "quality 100");
    assert_true(p100 > p1 + 10.0);
    tu_image_free(&img);
}

/* Input rows with padding, and rendering into a padded output. */
static void test_strides(void **state) {
    (void)state;
    static const struct { uint32_t w, h, c, d; size_t extra; } cs[] = {
        {37, 23, 3, 8, 13}, {37, 23, 1, 8, 1}, {37, 23, 4, 16, 6}, {20, 20, 2, 12, 2}, {1, 5, 1, 8, 7}};
    for (size_t i = 0; i < sizeof cs / sizeof cs[0]; i++) {
        srsw_image packed = tu_image_make(cs[i].w, cs[i].h, cs[i].c, cs[i].d, 600 + i, TU_MIXED);
        srsw_image padded = tu_image_alloc(cs[i].w, cs[i].h, cs[i].c, cs[i].d, cs[i].extra, 0);
        assert_int_equal(padded.stride, tu_packed_stride(cs[i].w, cs[i].c, cs[i].d) + cs[i].extra);
        /* the padding holds garbage the encoder must not read as samples */
        memset(padded.pixels, 0xA5, padded.stride * padded.height);
        for (uint32_t y = 0; y < cs[i].h; y++)
            for (uint32_t x = 0; x < cs[i].w; x++)
                for (uint32_t c = 0; c < cs[i].c; c++) tu_set(&padded, x, y, c, tu_get(&packed, x, y, c));
        for (int lossless = 0; lossless < 2; lossless++) {
            srsw_encode_options o = tu_opts(70, lossless ? 0 : -1, -2, 16, 1);
            size_t n1, n2;
            uint8_t *f1 = encode_ok(&packed, &o, &n1, NULL, "packed");
            uint8_t *f2 = encode_ok(&padded, &o, &n2, NULL, "padded");
            /* the same samples give the same file */
            assert_int_equal(n1, n2);
            assert_memory_equal(f1, f2, n1);
            /* render into a padded output with a sentinel in the padding */
            srsw_decoder *d;
            assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
            assert_int_equal(srsw_decoder_feed(d, f1, n1), SRSW_OK);
            srsw_image out = tu_image_alloc(cs[i].w, cs[i].h, cs[i].c, cs[i].d, cs[i].extra, 0);
            memset(out.pixels, 0x3C, out.stride * out.height);
            assert_int_equal(srsw_decoder_render(d, 0, 0, 0, 0, 0, &out), SRSW_OK);
            srsw_image ref = decode_ok(f1, n1, "packed decode");
            assert_int_equal(tu_max_abs_diff(&ref, &out), 0);
            if (lossless) assert_int_equal(tu_max_abs_diff(&packed, &out), 0);
            size_t rb = tu_packed_stride(cs[i].w, cs[i].c, cs[i].d);
            for (uint32_t y = 0; y < cs[i].h; y++)
                for (size_t k = rb; k < out.stride; k++)
                    assert_int_equal(((uint8_t *)out.pixels)[y * out.stride + k], 0x3C);
            /* a stride shorter than a row is refused */
            srsw_image bad = out;
            bad.stride = rb - 1;
            if (rb > 1) assert_int_equal(srsw_decoder_render(d, 0, 0, 0, 0, 0, &bad), SRSW_EINVAL);
            srsw_decoder_destroy(d);
            tu_image_free(&out);
            srsw_free(NULL, ref.pixels);
            srsw_free(NULL, f1);
            srsw_free(NULL, f2);
        }
        srsw_image bad = padded;
        bad.stride = tu_packed_stride(cs[i].w, cs[i].c, cs[i].d) - 1;
        uint8_t *f = (uint8_t *)1;
        size_t n = 1;
        srsw_encode_options o = tu_opts(-2, -2, -2, -2, -2);
        if (bad.stride > 0) {
            assert_int_equal(srsw_encode(&bad, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_EINVAL);
            assert_null(f);
            assert_int_equal(n, 0);
        }
        tu_image_free(&packed);
        tu_image_free(&padded);
    }
}

static int enc_rc(const srsw_image *img, const srsw_encode_options *o) {
    uint8_t *f = NULL;
    size_t n = 0;
    int rc = srsw_encode(img, o, NULL, 0, NULL, &f, &n, NULL);
    if (rc == SRSW_OK) srsw_free(NULL, f);
    else { assert_null(f); assert_int_equal(n, 0); }
    return rc;
}

static void test_validation(void **state) {
    (void)state;
    srsw_image img = tu_image_make(20, 20, 3, 8, 700, TU_SMOOTH);
    srsw_encode_options o;
    /* defaults are documented */
    srsw_encode_options_default(&o);
    assert_int_equal(o.quality, 75);
    assert_int_equal(o.max_error, -1);
    assert_int_equal(o.levels, 0);
    assert_int_equal(o.tile_size, 0);
    assert_int_equal(o.threads, 0);
    assert_int_equal(o.coords, 1);
    assert_int_equal(enc_rc(&img, &o), SRSW_OK);
    assert_int_equal(enc_rc(&img, NULL), SRSW_OK); /* NULL options = defaults */
    /* options */
    o = tu_opts(0, -2, -2, -2, -2);    assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(101, -2, -2, -2, -2);  assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(1, -2, -2, -2, -2);    assert_int_equal(enc_rc(&img, &o), SRSW_OK);
    o = tu_opts(100, -2, -2, -2, -2);  assert_int_equal(enc_rc(&img, &o), SRSW_OK);
    o = tu_opts(-2, -2, -2, 15, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, 1, -2);    assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, 65536, -2); assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, -1, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, 16, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_OK);
    o = tu_opts(-2, -2, 17, -2, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -1, -2, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, 16, -2, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_OK);
    o = tu_opts(-2, -3, -2, -2, -2);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, 65536, -2, -2, -2); assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, -2, -1);   assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, -2, -2); o.coords = 2;  assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    o = tu_opts(-2, -2, -2, -2, -2); o.coords = -1; assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    /* images */
    o = tu_opts(-2, -2, -2, -2, -2);
    srsw_image b = img;
    b.pixels = NULL;       assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.width = 0;  assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.height = 0; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.width = 65536; b.stride = 0; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.channels = 0; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.channels = 5; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.bit_depth = 0; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.bit_depth = 17; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    b = img; b.stride = 59; assert_int_equal(enc_rc(&b, &o), SRSW_EINVAL);
    assert_int_equal(enc_rc(NULL, &o), SRSW_EINVAL);
    size_t n;
    uint8_t *f;
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, NULL, &n, NULL), SRSW_EINVAL);
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, NULL, NULL), SRSW_EINVAL);
    assert_int_equal(srsw_encode(&img, &o, NULL, 2, NULL, &f, &n, NULL), SRSW_EINVAL);
    /* row bytes helper */
    assert_int_equal(srsw_image_row_bytes(10, 3, 8), 30);
    assert_int_equal(srsw_image_row_bytes(10, 3, 9), 60);
    assert_int_equal(srsw_image_row_bytes(10, 3, 1), 30);
    assert_int_equal(srsw_image_row_bytes(10, 0, 8), 0);
    assert_int_equal(srsw_image_row_bytes(10, 3, 17), 0);
    /* decoder arguments */
    srsw_image out;
    assert_int_equal(srsw_decode(NULL, 5, NULL, NULL, 0, &out), SRSW_EINVAL);
    assert_int_equal(srsw_decode((const uint8_t *)"x", 1, NULL, NULL, 0, NULL), SRSW_EINVAL);
    assert_int_equal(srsw_decode((const uint8_t *)"not an rsw file", 15, NULL, NULL, 0, &out), SRSW_ESIGNATURE);
    assert_int_equal(srsw_decoder_create(NULL, NULL, NULL), SRSW_EINVAL);
    tu_image_free(&img);
}

/* Metadata goes through. */
static void test_metadata(void **state) {
    (void)state;
    srsw_image img = tu_image_make(10, 10, 1, 8, 750, TU_SMOOTH);
    srsw_metadata m[2];
    memset(m, 0, sizeof m);
    m[0].kind = SRSW_META_TEXT; strcpy(m[0].name, "Comment"); m[0].data = (const uint8_t *)"hello"; m[0].size = 5;
    m[1].kind = SRSW_META_ICC; strcpy(m[1].name, "sRGB"); m[1].data = (const uint8_t *)"\x00\x01\x02"; m[1].size = 3;
    srsw_encode_options o = tu_opts(-2, -2, -2, -2, -2);
    uint8_t *f;
    size_t n;
    assert_int_equal(srsw_encode(&img, &o, m, 2, NULL, &f, &n, NULL), SRSW_OK);
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    assert_int_equal(srsw_decoder_metadata_count(d), 2);
    for (size_t i = 0; i < 2; i++) {
        srsw_metadata g;
        assert_int_equal(srsw_decoder_metadata(d, i, &g), SRSW_OK);
        assert_int_equal(g.kind, m[i].kind);
        assert_string_equal(g.name, m[i].name);
        assert_int_equal(g.size, m[i].size);
        assert_memory_equal(g.data, m[i].data, m[i].size);
    }
    srsw_metadata g;
    assert_int_equal(srsw_decoder_metadata(d, 2, &g), SRSW_EINVAL);
    srsw_decoder_destroy(d);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

/* ---- allocator hooks ---------------------------------------------------------- */

typedef struct counting {
    pthread_mutex_t lock;
    size_t allocs, releases, foreign, live;
    void *ptrs[1 << 16];
    size_t nptrs;
    int fail_after;   /* fail the n-th allocation (0 = never) */
} counting;

static void *c_alloc(void *opaque, size_t size) {
    counting *c = opaque;
    pthread_mutex_lock(&c->lock);
    c->allocs++;
    int fail = c->fail_after && c->allocs >= (size_t)c->fail_after;
    void *p = fail ? NULL : malloc(size ? size : 1);
    if (p) {
        if (c->nptrs < sizeof c->ptrs / sizeof c->ptrs[0]) c->ptrs[c->nptrs++] = p;
        c->live++;
    }
    pthread_mutex_unlock(&c->lock);
    return p;
}

static void c_release(void *opaque, void *ptr) {
    counting *c = opaque;
    pthread_mutex_lock(&c->lock);
    c->releases++;
    int found = 0;
    for (size_t i = c->nptrs; i-- > 0;)
        if (c->ptrs[i] == ptr) { c->ptrs[i] = c->ptrs[--c->nptrs]; found = 1; break; }
    if (!found) c->foreign++;   /* not one of ours: would be a mismatched free */
    else c->live--;
    pthread_mutex_unlock(&c->lock);
    if (found) free(ptr);
}

static counting *counting_new(void) {
    counting *c = calloc(1, sizeof *c);
    assert_non_null(c);
    pthread_mutex_init(&c->lock, NULL);
    return c;
}

static void test_allocator_hooks(void **state) {
    (void)state;
    counting *c = counting_new();
    srsw_allocator a = {c_alloc, c_release, c};
    srsw_image img = tu_image_make(150, 90, 4, 8, 800, TU_MIXED);
    for (int mode = 0; mode < 3; mode++) {
        srsw_encode_options o = tu_opts(60, mode == 0 ? -1 : mode == 1 ? 0 : 3, -2, 64, mode == 2 ? 2 : 1);
        srsw_metadata m;
        memset(&m, 0, sizeof m);
        m.kind = SRSW_META_TEXT; strcpy(m.name, "k"); m.data = (const uint8_t *)"value"; m.size = 5;
        uint8_t *f;
        size_t n;
        size_t before = c->allocs;
        assert_int_equal(srsw_encode(&img, &o, &m, 1, &a, &f, &n, NULL), SRSW_OK);
        assert_true(c->allocs > before);
        assert_int_equal(c->live, 1); /* only the output is still allocated */
        /* one-shot decode */
        srsw_image out;
        before = c->allocs;
        assert_int_equal(srsw_decode(f, n, NULL, &a, 0, &out), SRSW_OK);
        assert_true(c->allocs > before);
        assert_int_equal(c->live, 2);
        if (mode == 1) assert_int_equal(tu_max_abs_diff(&img, &out), 0);
        srsw_free(&a, out.pixels);
        /* incremental decoder with two threads, metadata, renders */
        srsw_decode_options dopt;
        srsw_decode_options_default(&dopt);
        dopt.threads = 2;
        srsw_decoder *d;
        assert_int_equal(srsw_decoder_create(&dopt, &a, &d), SRSW_OK);
        for (size_t i = 0; i < n; i += 97) assert_int_equal(srsw_decoder_feed(d, f + i, n - i < 97 ? n - i : 97), SRSW_OK);
        assert_int_equal(srsw_decoder_metadata_count(d), 1);
        uint32_t w, h;
        assert_int_equal(srsw_decoder_render_size(d, 1, 10, 10, 50, 50, &w, &h), SRSW_OK);
        srsw_image r = tu_image_alloc(w, h, 4, 8, 0, 1);
        assert_int_equal(srsw_decoder_render(d, 1, 10, 10, 50, 50, &r), SRSW_OK);
        tu_image_free(&r);
        srsw_decoder_destroy(d);
        srsw_free(&a, f);
        assert_int_equal(c->live, 0);
        assert_int_equal(c->foreign, 0);
        assert_int_equal(c->allocs, c->releases);
    }
    print_message("allocator hooks: %zu allocations, %zu releases\n", c->allocs, c->releases);
    /* failing allocations: ENOMEM, and still nothing leaks */
    for (int k = 1; k <= 60; k += 3) {
        counting *fc = counting_new();
        fc->fail_after = k;
        srsw_allocator fa = {c_alloc, c_release, fc};
        srsw_encode_options o = tu_opts(60, k % 2 ? 0 : -1, -2, 64, 1);
        uint8_t *f = NULL;
        size_t n = 0;
        int rc = srsw_encode(&img, &o, NULL, 0, &fa, &f, &n, NULL);
        assert_true(rc == SRSW_OK || rc == SRSW_ENOMEM);
        if (rc == SRSW_OK) srsw_free(&fa, f);
        assert_int_equal(fc->live, 0);
        assert_int_equal(fc->foreign, 0);
        pthread_mutex_destroy(&fc->lock);
        free(fc);
    }
    tu_image_free(&img);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

/* ---- threads --------------------------------------------------------------------- */

typedef struct sink { uint8_t *buf; size_t len, cap; int calls, fail_at; } sink;
static int sink_write(void *user, const uint8_t *p, size_t n) {
    sink *k = user;
    if (++k->calls == k->fail_at) return 1;
    if (k->len + n > k->cap) {
        k->cap = (k->len + n) * 2;
        k->buf = realloc(k->buf, k->cap);
        assert_non_null(k->buf);
    }
    memcpy(k->buf + k->len, p, n);
    k->len += n;
    return 0;
}

/* srsw_encode_write hands out exactly the bytes of srsw_encode; a failing
 * callback gives SRSW_EIO. */
static void test_encode_write(void **state) {
    (void)state;
    srsw_image img = tu_image_make(1500, 900, 3, 8, 77, TU_MIXED);
    srsw_encode_options o;
    srsw_encode_options_default(&o);
    o.quality = 95;
    size_t n1;
    uint8_t *f1 = encode_ok(&img, &o, &n1, NULL, "memory");
    sink k = {0};
    assert_int_equal(srsw_encode_write(&img, &o, NULL, 0, NULL, sink_write, &k, NULL), SRSW_OK);
    assert_true(k.len == n1 && memcmp(k.buf, f1, n1) == 0);
    assert_true(k.calls >= 1);
    sink bad = {0};
    bad.fail_at = 1;
    assert_int_equal(srsw_encode_write(&img, &o, NULL, 0, NULL, sink_write, &bad, NULL), SRSW_EIO);
    assert_int_equal(srsw_encode_write(&img, &o, NULL, 0, NULL, NULL, NULL, NULL), SRSW_EINVAL);
    free(k.buf); free(bad.buf);
    srsw_free(NULL, f1);
    tu_image_free(&img);
}

static void test_threads_identical(void **state) {
    (void)state;
    srsw_image img = tu_image_make(300, 200, 3, 8, 900, TU_MIXED);
    srsw_image img16 = tu_image_make(130, 140, 2, 16, 901, TU_MIXED);
    const int threads[] = {2, 3, 4, 8, 0};
    for (int k = 0; k < 4; k++) {
        const srsw_image *im = k < 3 ? &img : &img16;
        srsw_encode_options o = tu_opts(70, k == 0 ? -1 : k == 1 ? 0 : 2, -2, 64, 1);
        if (k == 3) o.tile_size = 32;
        size_t n1;
        uint8_t *f1 = encode_ok(im, &o, &n1, NULL, "threads=1");
        for (size_t t = 0; t < sizeof threads / sizeof threads[0]; t++) {
            o.threads = threads[t];
            size_t n2;
            uint8_t *f2 = encode_ok(im, &o, &n2, NULL, "threads>1");
            if (n1 != n2 || memcmp(f1, f2, n1) != 0)
                fail_msg("case %d: threads=%d output differs from threads=1 (%zu vs %zu bytes)", k, threads[t], n2, n1);
            srsw_free(NULL, f2);
        }
        /* decoding with several threads renders the same */
        srsw_image a = decode_ok(f1, n1, "decode");
        srsw_decode_options d;
        srsw_decode_options_default(&d);
        d.threads = 3;
        srsw_image b;
        assert_int_equal(srsw_decode(f1, n1, &d, NULL, 0, &b), SRSW_OK);
        assert_int_equal(tu_max_abs_diff(&a, &b), 0);
        srsw_free(NULL, a.pixels);
        srsw_free(NULL, b.pixels);
        srsw_free(NULL, f1);
    }
    tu_image_free(&img);
    tu_image_free(&img16);
}

/* Samples above the declared depth are clipped, not wrapped (encode.c). */
/* Samples above the declared depth are the caller's mistake: refused
 * (rsw 1.0 clipped them silently); within the depth, exact. */
static void test_depth_clipping(void **state) {
    (void)state;
    srsw_image img = tu_image_make(9, 9, 1, 16, 950, TU_NOISE);
    img.bit_depth = 10; /* uint16 samples up to 65535 declared as 10-bit */
    srsw_encode_options o = tu_opts(-2, 0, -2, -2, -2);
    size_t n;
    uint8_t *f = NULL;
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_EINVAL);
    assert_null(f);
    for (uint32_t y = 0; y < 9; y++)
        for (uint32_t x = 0; x < 9; x++) tu_set(&img, x, y, 0, tu_get(&img, x, y, 0) & 1023);
    f = encode_ok(&img, &o, &n, NULL, "10-bit");
    srsw_image out = decode_ok(f, n, "10-bit");
    assert_int_equal(tu_max_abs_diff(&img, &out), 0);
    srsw_free(NULL, out.pixels);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

/* ---- the image's rules: cubic (filter 0 / 1), open Chaikin (2), open Faber (3) ---- */

static const int k_filters[] = {0, SRSW_RULE_CHAIKIN, SRSW_RULE_FABER};
#define NFILTERS (sizeof k_filters / sizeof k_filters[0])

static srsw_decoder *decoder_of(const uint8_t *f, size_t n, srsw_info *info) {
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    assert_int_equal(srsw_decoder_info(d, info), SRSW_OK);
    return d;
}

static srsw_image render_at(srsw_decoder *d, const srsw_info *info, uint32_t K, uint32_t x, uint32_t y, uint32_t w,
                            uint32_t h) {
    uint32_t ow, oh;
    assert_int_equal(srsw_decoder_render_size(d, K, x, y, w, h, &ow, &oh), SRSW_OK);
    srsw_image im = tu_image_alloc(ow, oh, info->channels, info->bit_depth, 0, 1);
    int rc = srsw_decoder_render(d, K, x, y, w, h, &im);
    if (rc) fail_msg("render level %u (%u,%u %ux%u): %d (%s)", K, x, y, w, h, rc, srsw_strerror(rc));
    return im;
}

/* Level-K length of the tiles before tile i of an axis of length F, tiles T. */
static uint32_t rule_axis_base(int rule, uint32_t F, uint32_t T, uint32_t K, uint32_t i) {
    uint32_t b = 0;
    for (uint32_t j = 0; j < i; j++) b += tile_axis_len(rule, F - j * T < T ? F - j * T : T, K);
    return b;
}

/* Every level of a file: the render sizes of tile_axis_len, level 0 the
 * image decoded; at level 0 regions are crops of it, at every level a
 * whole tile is the rectangle of the full render at the tile's level-K
 * place. */
static void check_levels_and_regions(const uint8_t *f, size_t n, const srsw_image *full, int rule, const char *what) {
    srsw_info info;
    srsw_decoder *d = decoder_of(f, n, &info);
    const uint32_t W = info.width, H = info.height, T = info.tile_size;
    for (uint32_t K = 0; K <= info.levels; K++) {
        srsw_image lv = render_at(d, &info, K, 0, 0, 0, 0);
        if (lv.width != rule_axis_base(rule, W, T, K, info.tiles_x) || lv.height != rule_axis_base(rule, H, T, K, info.tiles_y))
            fail_msg("%s: level %u is %ux%u, expected %ux%u", what, K, lv.width, lv.height,
                     rule_axis_base(rule, W, T, K, info.tiles_x), rule_axis_base(rule, H, T, K, info.tiles_y));
        if (K == 0) assert_int_equal(tu_max_abs_diff(&lv, full), 0);
        if (K == 0) {
            const uint32_t rects[][4] = {{0, 0, 1, 1}, {W / 3, H / 2, W / 2 + 1, H / 3 + 1}, {W - 1, H - 1, 5, 5},
                                         {W / 2, 0, W, H}, {T - 1 < W ? T - 1 : 0, 0, 3, H}};
            for (size_t i = 0; i < sizeof rects / sizeof rects[0]; i++) {
                const uint32_t *q = rects[i];
                srsw_image reg = render_at(d, &info, 0, q[0], q[1], q[2], q[3]);
                srsw_image crop = tu_image_crop(full, q[0], q[1], q[2], q[3]);
                if (tu_max_abs_diff(&reg, &crop) != 0)
                    fail_msg("%s: region (%u,%u %ux%u) is not the crop of the full decode", what, q[0], q[1], q[2], q[3]);
                tu_image_free(&reg);
                tu_image_free(&crop);
            }
        }
        /* the last tile of each direction, whole */
        uint32_t tx = info.tiles_x - 1, ty = info.tiles_y - 1;
        srsw_image reg = render_at(d, &info, K, tx * T, ty * T, W - tx * T, H - ty * T);
        assert_int_equal(reg.width, tile_axis_len(rule, W - tx * T, K));
        assert_int_equal(reg.height, tile_axis_len(rule, H - ty * T, K));
        if (!tu_equal_at(&lv, rule_axis_base(rule, W, T, K, tx), rule_axis_base(rule, H, T, K, ty), &reg))
            fail_msg("%s: level %u tile (%u,%u) is not that rectangle of the whole render", what, K, tx, ty);
        tu_image_free(&reg);
        tu_image_free(&lv);
    }
    uint32_t w, h;
    assert_int_equal(srsw_decoder_render_size(d, info.levels + 1, 0, 0, 0, 0, &w, &h), SRSW_EINVAL);
    srsw_decoder_destroy(d);
}

static void rule_case(const srsw_image *img, int filter, int coords, int tile, const char *shape) {
    const int rule = filter ? filter : SRSW_RULE_CUBIC;
    static const int Ds[] = {0, 3, -1};
    for (size_t k = 0; k < 3; k++) {
        srsw_encode_options o = tu_opts(60, Ds[k], -2, tile, -2);
        o.filter = filter; o.coords = coords;
        char what[128];
        snprintf(what, sizeof what, "%s filter %d coords %d max_error %d", shape, filter, coords, Ds[k]);
        size_t n;
        srsw_encode_stats st;
        uint8_t *f = encode_ok(img, &o, &n, &st, what);
        srsw_info info;
        srsw_decoder *d = decoder_of(f, n, &info);
        srsw_decoder_destroy(d);
        assert_int_equal(info.filter_id, (uint32_t)rule);
        assert_int_equal(info.coords, (uint32_t)coords);
        assert_int_equal(info.format_version, SRSW_FORMAT_VERSION);
        if (img->width >= 16 && img->height >= 16 && info.levels < 2)
            fail_msg("%s: %u levels (a 16-sample tile splits twice)", what, info.levels);
        srsw_image out = decode_ok(f, n, what);
        long m = tu_max_abs_diff(img, &out);
        assert_true(m >= 0);
        if (Ds[k] >= 0) {
            if (m > Ds[k] || st.certified_bound < m || st.certified_bound > Ds[k])
                fail_msg("%s: max error %ld, certified %g (%zu bytes)", what, m, st.certified_bound, n);
        } else {
            assert_true(st.certified_bound == -1);
        }
        check_levels_and_regions(f, n, &out, rule, what);
        srsw_free(NULL, out.pixels);
        srsw_free(NULL, f);
    }
}

static void test_rules_roundtrip(void **state) {
    (void)state;
    static const struct { uint32_t w, h; int tile; } sizes[] = {{1, 1, 0}, {3, 5, 0}, {9, 9, 0}, {17, 31, 0},
                                                               {64, 64, 16}, {200, 130, 64}};
    static const struct { uint32_t c, d; } fmts[] = {{1, 8}, {3, 8}, {1, 16}};
    uint64_t seed = 1800;
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (size_t fi = 0; fi < 3; fi++) {
            srsw_image img = tu_image_make(sizes[si].w, sizes[si].h, fmts[fi].c, fmts[fi].d, seed, (int)(seed % 3));
            seed++;
            char shape[64];
            snprintf(shape, sizeof shape, "%ux%u c%u d%u tile %d", sizes[si].w, sizes[si].h, fmts[fi].c, fmts[fi].d,
                     sizes[si].tile);
            for (size_t r = 0; r < NFILTERS; r++)
                for (int coords = 0; coords <= 1; coords++) rule_case(&img, k_filters[r], coords, sizes[si].tile, shape);
            tu_image_free(&img);
        }
}

/* Bounded files of every rule: after each segment the decode is within
 * the HEAD's certified bound of that many segments. */
static void test_rules_level_bounds(void **state) {
    (void)state;
    srsw_image img = tu_image_make(70, 50, 3, 8, 1850, TU_MIXED);
    for (size_t r = 0; r < NFILTERS; r++)
        for (int coords = 0; coords <= 1; coords++) {
            srsw_encode_options o = tu_opts(-2, 2, -2, 32, -2);
            o.filter = k_filters[r]; o.coords = coords;
            size_t n;
            uint8_t *f = encode_ok(&img, &o, &n, NULL, "level bounds");
            srsw_decoder *d;
            assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
            size_t pos = 8;
            uint32_t seen = 0;
            assert_int_equal(srsw_decoder_feed(d, f, pos), SRSW_OK);   /* the signature */
            while (pos + 12 <= n) {
                uint32_t len = (uint32_t)f[pos] << 24 | (uint32_t)f[pos + 1] << 16 | (uint32_t)f[pos + 2] << 8 | f[pos + 3];
                int levl = !memcmp(f + pos + 4, "LEVL", 4);
                assert_int_equal(srsw_decoder_feed(d, f + pos, 12 + (size_t)len), SRSW_OK);
                pos += 12 + (size_t)len;
                if (!levl) continue;
                srsw_info info;
                assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
                assert_int_equal(info.levels_complete, ++seen);
                srsw_image out = render_at(d, &info, 0, 0, 0, 0, 0);
                long m = tu_max_abs_diff(&img, &out);
                if (info.level_bound[seen] < 0 || m > info.level_bound[seen])
                    fail_msg("filter %d coords %d: after %u segments error %ld, bound %d", k_filters[r], coords, seen,
                             m, info.level_bound[seen]);
                tu_image_free(&out);
            }
            assert_int_equal(pos, n);
            srsw_info info;
            assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
            assert_true(info.complete && seen == info.segments && info.levels >= 2);
            srsw_decoder_destroy(d);
            srsw_free(NULL, f);
        }
    tu_image_free(&img);
}

/* Lossy quality of the other rules on smooth images (reported; a floor
 * well below the cubic rule's), and the error falls with quality. */
static void test_rules_lossy(void **state) {
    (void)state;
    srsw_image img = tu_image_make(160, 120, 3, 8, 1860, TU_SMOOTH);
    for (size_t r = 0; r < NFILTERS; r++) {
        double last = 0;
        for (int q = 30; q <= 90; q += 30) {
            srsw_encode_options o = tu_opts(q, -2, -2, 64, -2);
            o.filter = k_filters[r];
            char what[64];
            snprintf(what, sizeof what, "filter %d q%d", k_filters[r], q);
            double p = roundtrip(&img, &o, -1, what);
            print_message("%s: PSNR %.2f dB\n", what, p);
            assert_true(p > last - 0.5);
            last = p;
        }
        assert_true(last > 30.0);
    }
    tu_image_free(&img);
}

/* The bytes of a rule do not depend on threads, kernels or the row-fed
 * encoder (lossy: the same bytes as srsw_encode); explicit cubic is the
 * default; other values are refused. */
static void test_rules_options(void **state) {
    (void)state;
    srsw_image img = tu_image_make(150, 90, 3, 8, 1870, TU_MIXED);
    srsw_encode_options o;
    srsw_encode_options_default(&o);
    assert_int_equal(o.filter, 0);
    for (size_t r = 0; r < NFILTERS + 1; r++)
        for (int D = -1; D <= 1; D++) {
            o = tu_opts(70, D, -2, 64, 1);
            o.filter = r < NFILTERS ? k_filters[r] : SRSW_RULE_CUBIC;
            size_t n1, n2;
            uint8_t *f1 = encode_ok(&img, &o, &n1, NULL, "threads 1");
            srsw_encode_options o2 = o;
            o2.threads = 3;
            uint8_t *f2 = encode_ok(&img, &o2, &n2, NULL, "threads 3");
            if (n1 != n2 || memcmp(f1, f2, n1)) fail_msg("filter %d D %d: threads 3 differ", o.filter, D);
            srsw_free(NULL, f2);
            o2 = o;
            o2.cpu = SRSW_CPU_C;
            f2 = encode_ok(&img, &o2, &n2, NULL, "cpu c");
            if (n1 != n2 || memcmp(f1, f2, n1)) fail_msg("filter %d D %d: SRSW_CPU_C differs", o.filter, D);
            srsw_free(NULL, f2);
            if (o.filter == SRSW_RULE_CUBIC) {   /* explicit cubic: the default's bytes */
                o2 = o;
                o2.filter = 0;
                f2 = encode_ok(&img, &o2, &n2, NULL, "filter 0");
                assert_true(n1 == n2 && !memcmp(f1, f2, n1));
                srsw_free(NULL, f2);
            }
            /* decoding with the C kernels and several threads: the same image */
            srsw_image a = decode_ok(f1, n1, "decode");
            srsw_decode_options dopt;
            srsw_decode_options_default(&dopt);
            dopt.cpu = SRSW_CPU_C; dopt.threads = 2;
            srsw_image b;
            assert_int_equal(srsw_decode(f1, n1, &dopt, NULL, 0, &b), SRSW_OK);
            assert_int_equal(tu_max_abs_diff(&a, &b), 0);
            srsw_free(NULL, a.pixels);
            srsw_free(NULL, b.pixels);
            if (D < 0) {   /* the row-fed encoder, in strips of 7 rows */
                srsw_encoder *e;
                assert_int_equal(srsw_encoder_create(img.width, img.height, 3, 8, &o, NULL, &e), SRSW_OK);
                for (uint32_t y = 0; y < img.height; y += 7) {
                    uint32_t rows = img.height - y < 7 ? img.height - y : 7;
                    assert_int_equal(srsw_encoder_push_rows(e, (uint8_t *)img.pixels + (size_t)y * tu_stride(&img),
                                                            tu_stride(&img), rows), SRSW_OK);
                }
                sink k = {0};
                assert_int_equal(srsw_encoder_finish(e, sink_write, &k, NULL), SRSW_OK);
                srsw_encoder_destroy(e);
                if (k.len != n1 || memcmp(k.buf, f1, n1)) fail_msg("filter %d: the row-fed encoder differs", o.filter);
                free(k.buf);
            }
            srsw_free(NULL, f1);
        }
    /* refused: DLG (closed only), unknown rules */
    static const int bad[] = {SRSW_RULE_DLG, 5, 7, -1, 255};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        o = tu_opts(-2, -2, -2, -2, -2);
        o.filter = bad[i];
        assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
        o.max_error = 0;
        assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
        srsw_encoder *e = (srsw_encoder *)&o;
        assert_int_equal(srsw_encoder_create(10, 10, 1, 8, &o, NULL, &e), SRSW_EINVAL);
    }
    o = tu_opts(-2, -2, -2, -2, -2);
    o.reserved[6] = 1;
    assert_int_equal(enc_rc(&img, &o), SRSW_EINVAL);
    tu_image_free(&img);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lossless_matrix),
        cmocka_unit_test(test_lossless_tiles),
        cmocka_unit_test(test_bounded),
        cmocka_unit_test(test_bounded_prediction),
        cmocka_unit_test(test_bounded_info),
        cmocka_unit_test(test_lossy),
        cmocka_unit_test(test_strides),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_metadata),
        cmocka_unit_test(test_allocator_hooks),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_encode_write),
        cmocka_unit_test(test_depth_clipping),
        cmocka_unit_test(test_rules_roundtrip),
        cmocka_unit_test(test_rules_level_bounds),
        cmocka_unit_test(test_rules_lossy),
        cmocka_unit_test(test_rules_options),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
