/* test_rows.c - the encoder fed by rows (srsw_encoder_*, srsw_encode_rows).
 *
 * The row encoder holds one tile row of samples: whatever the rows pushed
 * at a time, or pulled by callback, its files must be the bytes
 * srsw_encode gives (lossy files always; bounded files when the image has
 * one tile row, where both choose the base step on the same tiles), and
 * bounded files must hold their bound on every sample.  A failing callback
 * stops the encode with SRSW_EIO and nothing is written; bad calls are
 * refused; every allocation of the row path may fail and then gives
 * SRSW_ENOMEM or the undisturbed bytes; the memory it holds is one strip
 * and the coded bytes, not the image. */
#include "test_util.h"

/* ---- helpers ----------------------------------------------------------------- */

typedef struct outbuf { uint8_t *p; size_t n, cap; int calls, fail_at; } outbuf;

static int out_write(void *user, const uint8_t *data, size_t size) {
    outbuf *o = user;
    if (++o->calls == o->fail_at) return 1;
    if (o->n + size > o->cap) {
        o->cap = (o->n + size) * 2;
        o->p = realloc(o->p, o->cap);
        assert_non_null(o->p);
    }
    memcpy(o->p + o->n, data, size);
    o->n += size;
    return 0;
}

static uint8_t *whole_encode(const srsw_image *im, const srsw_encode_options *o, size_t *n) {
    uint8_t *f;
    assert_int_equal(srsw_encode(im, o, NULL, 0, NULL, &f, n, NULL), SRSW_OK);
    return f;
}

/* Push im in pieces of `step` rows (0: a pseudo-random number each time). */
static int push_encode(const srsw_image *im, const srsw_encode_options *o, uint32_t step, const srsw_allocator *a,
                       outbuf *out) {
    srsw_encoder *e;
    int rc = srsw_encoder_create(im->width, im->height, im->channels, im->bit_depth, o, a, &e);
    if (rc) return rc;
    tu_rng r;
    tu_seed(&r, 7);
    for (uint32_t y = 0; y < im->height && !rc;) {
        uint32_t k = step ? step : 1 + tu_below(&r, 40);
        if (k > im->height - y) k = im->height - y;
        rc = srsw_encoder_push_rows(e, (const uint8_t *)im->pixels + (size_t)y * tu_stride(im), im->stride, k);
        y += k;
    }
    if (!rc) rc = srsw_encoder_finish(e, out_write, out, NULL);
    srsw_encoder_destroy(e);
    return rc;
}

typedef struct pull { const srsw_image *im; uint32_t next, calls, fail_at, tile; } pull;

static int pull_rows(void *user, uint32_t y, uint32_t rows, uint8_t *px, size_t stride) {
    pull *p = user;
    assert_int_equal(y, p->next);
    /* one tile row at a time, fewer at the bottom */
    assert_int_equal(rows, p->im->height - y < p->tile ? p->im->height - y : p->tile);
    if (++p->calls == p->fail_at) return 1;
    size_t rb = srsw_image_row_bytes(p->im->width, p->im->channels, p->im->bit_depth);
    for (uint32_t i = 0; i < rows; i++)
        memcpy(px + (size_t)i * stride, (const uint8_t *)p->im->pixels + (size_t)(y + i) * tu_stride(p->im), rb);
    p->next = y + rows;
    return 0;
}

static void assert_same_file(const uint8_t *a, size_t na, const outbuf *b, const char *what) {
    if (na != b->n || memcmp(a, b->p, na) != 0) fail_msg("%s: %zu bytes, srsw_encode gave %zu", what, b->n, na);
}

static void *alloc_unused(void *opaque, size_t n) { (void)opaque; (void)n; return NULL; }

/* ---- same bytes ---------------------------------------------------------------- */

static void test_rows_same_bytes(void **state) {
    (void)state;
    const struct { uint32_t w, h, c, depth; int tile, max_error, stride_pad; } cases[] = {
        {300, 200, 3, 8, 64, -1, 0}, {97, 131, 1, 12, 32, -1, 5}, {80, 45, 4, 8, 0, -1, 0},
        {40, 300, 2, 16, 16, -1, 3}, {333, 50, 3, 8, 64, 2, 0}, {200, 20, 1, 16, 32, 0, 1},
        {120, 90, 4, 10, 128, 1, 0}};
    const uint32_t steps[] = {1, 3, 16, 64, 1000, 0};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        srsw_image im = tu_image_make(cases[k].w, cases[k].h, cases[k].c, cases[k].depth, 30 + k, TU_MIXED);
        if (cases[k].stride_pad) {  /* rows further apart than packed */
            srsw_image wide = tu_image_alloc(im.width, im.height, im.channels, im.bit_depth,
                                             (size_t)cases[k].stride_pad * 2, 0);
            for (uint32_t y = 0; y < im.height; y++)
                memcpy((uint8_t *)wide.pixels + y * tu_stride(&wide), (uint8_t *)im.pixels + y * tu_stride(&im),
                       tu_stride(&im));
            tu_image_free(&im);
            im = wide;
        }
        for (int threads = 1; threads <= 2; threads++) {
            srsw_encode_options o = tu_opts(70, cases[k].max_error, -2, cases[k].tile, threads);
            size_t nref;
            uint8_t *ref = whole_encode(&im, &o, &nref);
            for (size_t s = 0; s < sizeof steps / sizeof steps[0]; s++) {
                outbuf out = {0};
                assert_int_equal(push_encode(&im, &o, steps[s], NULL, &out), SRSW_OK);
                char what[120];
                snprintf(what, sizeof what, "case %zu, %d threads, pushed %u rows at a time", k, threads, steps[s]);
                assert_same_file(ref, nref, &out, what);
                free(out.p);
            }
            uint32_t T = cases[k].tile ? (uint32_t)cases[k].tile : 1024;
            pull p = {&im, 0, 0, 0, T};
            outbuf out = {0};
            assert_int_equal(srsw_encode_rows(im.width, im.height, im.channels, im.bit_depth, pull_rows, &p, &o,
                                              NULL, 0, NULL, out_write, &out, NULL), SRSW_OK);
            assert_int_equal(p.next, im.height);
            assert_same_file(ref, nref, &out, "pulled by tile rows");
            free(out.p);
            srsw_free(NULL, ref);
        }
        tu_image_free(&im);
    }
}

/* Bounded files of several tile rows: the base step comes from the first
 * tile row's trials, the bound holds on every sample and is certified. */
static void test_rows_bounded_many_tile_rows(void **state) {
    (void)state;
    for (int D = 0; D <= 3; D += 3) {
        srsw_image im = tu_image_make(150, 170, 3, 8, 91 + D, TU_MIXED);
        srsw_encode_options o = tu_opts(75, D, -2, 32, 2);
        outbuf out = {0};
        assert_int_equal(push_encode(&im, &o, 0, NULL, &out), SRSW_OK);
        srsw_image dec;
        assert_int_equal(srsw_decode(out.p, out.n, NULL, NULL, 0, &dec), SRSW_OK);
        assert_true(tu_max_abs_diff(&im, &dec) <= D);
        srsw_decoder *d;
        assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
        assert_int_equal(srsw_decoder_feed(d, out.p, out.n), SRSW_OK);
        srsw_info info;
        assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
        assert_true(info.max_error >= 0 && info.max_error <= D);
        assert_true(info.level_bound[info.segments] <= D);
        srsw_decoder_destroy(d);
        srsw_free(NULL, dec.pixels);
        free(out.p);
        tu_image_free(&im);
    }
}

/* Metadata may come after the rows, and is in the file. */
static void test_rows_metadata_late(void **state) {
    (void)state;
    srsw_image im = tu_image_make(64, 40, 3, 8, 3, TU_SMOOTH);
    srsw_metadata m;
    memset(&m, 0, sizeof m);
    m.kind = SRSW_META_TEXT;
    strcpy(m.name, "Comment");
    m.data = (const uint8_t *)"after the image data";
    m.size = strlen((const char *)m.data);
    srsw_encode_options o = tu_opts(75, -1, -2, 32, 1);
    size_t nref;
    uint8_t *ref;
    assert_int_equal(srsw_encode(&im, &o, &m, 1, NULL, &ref, &nref, NULL), SRSW_OK);
    srsw_encoder *e;
    assert_int_equal(srsw_encoder_create(64, 40, 3, 8, &o, NULL, &e), SRSW_OK);
    assert_int_equal(srsw_encoder_push_rows(e, im.pixels, 0, 40), SRSW_OK);
    assert_int_equal(srsw_encoder_add_metadata(e, &m), SRSW_OK);
    outbuf out = {0};
    srsw_encode_stats st;
    assert_int_equal(srsw_encoder_finish(e, out_write, &out, &st), SRSW_OK);
    assert_same_file(ref, nref, &out, "metadata after the rows");
    assert_int_equal(st.bytes, out.n);
    assert_true(st.certified_bound < 0);
    /* a finished encoder takes nothing more */
    assert_int_equal(srsw_encoder_finish(e, out_write, &out, NULL), SRSW_EINVAL);
    srsw_encoder_destroy(e);
    free(out.p);
    srsw_free(NULL, ref);
    tu_image_free(&im);
}

/* ---- errors ---------------------------------------------------------------------- */

static void test_rows_callback_errors(void **state) {
    (void)state;
    srsw_image im = tu_image_make(90, 70, 3, 8, 4, TU_MIXED);
    for (int D = -1; D <= 1; D += 2) {
        srsw_encode_options o = tu_opts(75, D, -2, 32, 2);
        /* a read that fails at its 1st, 2nd, 3rd call: EIO, nothing written */
        for (uint32_t at = 1; at <= 3; at++) {
            pull p = {&im, 0, 0, at, 32};
            outbuf out = {0};
            assert_int_equal(srsw_encode_rows(90, 70, 3, 8, pull_rows, &p, &o, NULL, 0, NULL, out_write, &out, NULL),
                             SRSW_EIO);
            assert_int_equal(out.calls, 0);
        }
        /* a write that fails: EIO */
        outbuf out = {0};
        out.fail_at = 1;
        assert_int_equal(push_encode(&im, &o, 10, NULL, &out), SRSW_EIO);
        free(out.p);
    }
    tu_image_free(&im);
    /* a file of several pieces whose second write fails */
    im = tu_image_make(300, 300, 3, 8, 4, TU_MIXED);
    srsw_encode_options o = tu_opts(75, 0, -2, 64, 2);
    outbuf out = {0};
    out.fail_at = 2;
    assert_int_equal(push_encode(&im, &o, 10, NULL, &out), SRSW_EIO);
    assert_int_equal(out.calls, 2);
    free(out.p);
    tu_image_free(&im);
}

static void test_rows_bad_calls(void **state) {
    (void)state;
    srsw_encoder *e;
    srsw_encode_options o = tu_opts(75, -1, -2, 32, 1);
    assert_int_equal(srsw_encoder_create(0, 10, 3, 8, &o, NULL, &e), SRSW_EINVAL);
    assert_int_equal(srsw_encoder_create(10, 10, 5, 8, &o, NULL, &e), SRSW_EINVAL);
    assert_int_equal(srsw_encoder_create(10, 10, 3, 17, &o, NULL, &e), SRSW_EINVAL);
    assert_int_equal(srsw_encoder_create(10, 10, 3, 8, &o, NULL, NULL), SRSW_EINVAL);
    o.quality = 0;
    assert_int_equal(srsw_encoder_create(10, 10, 3, 8, &o, NULL, &e), SRSW_EINVAL);
    o.quality = 75;
    srsw_allocator half = {alloc_unused, NULL, NULL};
    assert_int_equal(srsw_encoder_create(10, 10, 3, 8, &o, &half, &e), SRSW_EINVAL);
    assert_int_equal(srsw_encode_rows(10, 10, 3, 8, NULL, NULL, &o, NULL, 0, NULL, out_write, NULL, NULL),
                     SRSW_EINVAL);

    uint16_t rows[2 * 10 * 3];
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) rows[i] = 1000;
    assert_int_equal(srsw_encoder_create(10, 3, 3, 10, &o, NULL, &e), SRSW_OK);
    assert_int_equal(srsw_encoder_push_rows(e, rows, 0, 2), SRSW_OK);
    assert_int_equal(srsw_encoder_push_rows(e, rows, 0, 2), SRSW_EINVAL);  /* past the last row */
    assert_int_equal(srsw_encoder_push_rows(e, rows, 10, 1), SRSW_EINVAL); /* stride below a row */
    outbuf out = {0};
    assert_int_equal(srsw_encoder_finish(e, out_write, &out, NULL), SRSW_EINVAL);  /* a row missing */
    /* an error sticks, and nothing was written */
    assert_int_equal(srsw_encoder_push_rows(e, rows, 0, 1), SRSW_EINVAL);
    assert_int_equal(out.calls, 0);
    srsw_encoder_destroy(e);

    rows[7] = 1024;  /* above 10 bits */
    assert_int_equal(srsw_encoder_create(10, 3, 3, 10, &o, NULL, &e), SRSW_OK);
    assert_int_equal(srsw_encoder_push_rows(e, rows, 0, 2), SRSW_EINVAL);
    assert_int_equal(srsw_encoder_finish(e, out_write, &out, NULL), SRSW_EINVAL);
    srsw_encoder_destroy(e);
    srsw_encoder_destroy(NULL);
    srsw_metadata bad;
    memset(&bad, 0, sizeof bad);
    bad.size = 3;
    assert_int_equal(srsw_encoder_create(10, 3, 3, 8, &o, NULL, &e), SRSW_OK);
    assert_int_equal(srsw_encoder_add_metadata(e, &bad), SRSW_EINVAL);
    srsw_encoder_destroy(e);
}

/* ---- allocations ---------------------------------------------------------------- */


/* Every allocation of a row encode may fail: SRSW_ENOMEM and nothing
 * written, or the undisturbed bytes. */
static void test_rows_allocation_failures(void **state) {
    (void)state;
    srsw_image im = tu_image_make(70, 50, 3, 8, 21, TU_MIXED);
    for (int mode = 0; mode < 2; mode++) {
        srsw_encode_options o = tu_opts(75, mode ? 1 : -1, -2, 32, 1);
        size_t nref;
        uint8_t *ref = whole_encode(&im, &o, &nref);
        unsigned long total = 0;
        for (unsigned long k = 1;; k++) {
            tu_failing f;
            memset(&f, 0, sizeof f);
            f.fail_at = k;
            srsw_allocator a = {tu_fail_alloc, tu_fail_release, &f};
            outbuf out = {0};
            int rc = push_encode(&im, &o, 7, &a, &out);
            if (rc == SRSW_OK) assert_same_file(ref, nref, &out, "an allocation failed");
            else if (rc != SRSW_ENOMEM) fail_msg("mode %d: allocation %lu failed: %s", mode, k, srsw_strerror(rc));
            else assert_int_equal(out.calls, 0);
            free(out.p);
            assert_int_equal(f.c.live, 0);
            if (f.n < k) { total = k - 1; break; }
        }
        print_message("row encode %s: each of its %lu allocations failed in turn\n", mode ? "max_error 1" : "q75",
                      total);
        srsw_free(NULL, ref);
    }
    tu_image_free(&im);
}

/* What a row encode holds: a strip of one tile row and the coded bytes,
 * far below the image (which srsw_encode's caller holds whole). */
static void test_rows_memory(void **state) {
    (void)state;
    srsw_image im = tu_image_make(1024, 2048, 3, 8, 5, TU_SMOOTH);
    srsw_encode_options o = tu_opts(75, -1, -2, 128, 1);
    tu_failing f;
    memset(&f, 0, sizeof f);
    srsw_allocator a = {tu_fail_alloc, tu_fail_release, &f};
    outbuf out = {0};
    assert_int_equal(push_encode(&im, &o, 16, &a, &out), SRSW_OK);
    size_t raw = (size_t)1024 * 2048 * 3;
    print_message("1024x2048 RGB, tile 128, rows: encoder peak %.2f MiB (image %.2f MiB, file %.2f MiB)\n",
                  f.c.peak / 1048576.0, raw / 1048576.0, out.n / 1048576.0);
    /* strip 1024 x 128 x 3 (1/16 of the image), one tile's working set
     * (~1.2 MiB), the coded bytes: a third of the image at most */
    assert_true(f.c.peak < out.n + raw / 3);
    free(out.p);
    tu_image_free(&im);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rows_same_bytes),
        cmocka_unit_test(test_rows_bounded_many_tile_rows),
        cmocka_unit_test(test_rows_metadata_late),
        cmocka_unit_test(test_rows_callback_errors),
        cmocka_unit_test(test_rows_bad_calls),
        cmocka_unit_test(test_rows_allocation_failures),
        cmocka_unit_test(test_rows_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
