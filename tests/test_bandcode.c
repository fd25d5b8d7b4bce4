/* test_bandcode.c - the coefficient context coder (bandcode.c), in both
 * format versions (every test runs twice: version 1, then version 2 with
 * its zero groups): round trips
 * of bc_encode_band / bc_decode_band and bc_encode_ll / bc_decode_ll on
 * random, Laplacian-like and sparse bands, with and without parents, with
 * magnitudes up to Q_MAX_MAG, on 1x1, 1xN and Nx1 bands, several bands in
 * one stream; truncated and corrupted data give SRSW_ECORRUPT or some
 * values, never a read out of bounds (ASan) or a crash. */
#include "test_util.h"
#include "bandcode.h"
#include "quant.h"

static srsw_mem g_mem;
static int g_v2;          /* the version-2 coder */
static bc_work g_wk;
static int setup(void **state) { (void)state; mem_init(&g_mem, NULL, 0); bc_work_init(&g_wk, &g_mem); return 0; }
static int setup_v2(void **state) { g_v2 = 1; return setup(state); }
static int teardown(void **state) { (void)state; bc_work_free(&g_wk); return 0; }

/* A band to code: values, size, class, optional parent. */
typedef struct band {
    int32_t *q;
    uint32_t w, h;
    int cls;
    int ll;            /* coded with bc_encode_ll */
    bc_parent par;
    int has_par;
} band;

enum { K_UNIFORM, K_LAPLACE, K_SPARSE, K_HUGE, K_CONST, K_SMOOTH };

static void fill(tu_rng *r, int32_t *q, size_t n, int kind, double scale) {
    for (size_t i = 0; i < n; i++) {
        int64_t v = 0;
        switch (kind) {
        case K_UNIFORM: v = tu_range(r, -(int64_t)scale, (int64_t)scale); break;
        case K_LAPLACE: v = (int64_t)llround(tu_laplace(r, scale)); break;
        case K_SPARSE: v = tu_below(r, 50) == 0 ? (int64_t)llround(tu_laplace(r, scale)) : 0; break;
        case K_HUGE: {
            /* mostly extreme magnitudes, including exactly +-Q_MAX_MAG */
            uint32_t c = tu_below(r, 4);
            v = c == 0 ? Q_MAX_MAG : c == 1 ? -Q_MAX_MAG : tu_range(r, -Q_MAX_MAG, Q_MAX_MAG);
            break;
        }
        case K_CONST: v = (int64_t)scale; break;
        case K_SMOOTH: v = (int64_t)(scale * sin(0.05 * (double)i)) + tu_range(r, -2, 2); break;
        }
        if (v > Q_MAX_MAG) v = Q_MAX_MAG;
        if (v < -Q_MAX_MAG) v = -Q_MAX_MAG;
        q[i] = (int32_t)v;
    }
}

/* Encode the bands into one stream (one context set, as a segment does);
 * returns an exact-size malloc'd copy. */
static uint8_t *encode_bands(band *b, size_t nb, size_t *len) {
    rc_enc e;
    rc_enc_init(&e, &g_mem);
    bc_ctx *ctx = malloc(sizeof *ctx);
    assert_non_null(ctx);
    bc_ctx_init(ctx, g_v2 ? 2 : 1);
    for (size_t i = 0; i < nb; i++) {
        if (b[i].ll) {
            int32_t *scr = malloc(((size_t)b[i].w * b[i].h + 1) * sizeof *scr);
            assert_non_null(scr);
            if (g_v2) assert_int_equal(bc2_encode_ll(&e, ctx, b[i].cls, b[i].q, b[i].w, b[i].h, scr, &g_wk), SRSW_OK);
            else bc_encode_ll(&e, ctx, b[i].cls, b[i].q, b[i].w, b[i].h, scr);
            free(scr);
        } else if (g_v2) {
            /* the encoder may rewrite q (rdo): code a copy */
            size_t n = (size_t)b[i].w * b[i].h;
            int32_t *cp = malloc((n ? n : 1) * sizeof *cp);
            assert_non_null(cp);
            memcpy(cp, b[i].q, n * sizeof *cp);
            assert_int_equal(bc2_encode_band(&e, ctx, b[i].cls, cp, b[i].w, b[i].h, b[i].has_par ? &b[i].par : NULL,
                                             NULL, &g_wk), SRSW_OK);
            assert_memory_equal(cp, b[i].q, n * sizeof *cp);
            free(cp);
        } else {
            bc_encode_band(&e, ctx, b[i].cls, b[i].q, b[i].w, b[i].h, b[i].has_par ? &b[i].par : NULL);
        }
    }
    rc_enc_finish(&e);
    assert_false(e.failed);
    *len = e.len;
    uint8_t *out = malloc(e.len ? e.len : 1);
    assert_non_null(out);
    if (e.len) memcpy(out, e.buf, e.len);
    rc_enc_free(&e);
    free(ctx);
    return out;
}

/* Decode into fresh arrays; returns the first error (0 if none) and, in
 * *match, whether every band came back equal. */
static int decode_bands(const band *b, size_t nb, const uint8_t *buf, size_t len, int *match) {
    rc_dec d;
    rc_dec_init(&d, buf, len);
    bc_ctx *ctx = malloc(sizeof *ctx);
    assert_non_null(ctx);
    bc_ctx_init(ctx, g_v2 ? 2 : 1);
    int rc = 0;
    *match = 1;
    for (size_t i = 0; i < nb && !rc; i++) {
        size_t n = (size_t)b[i].w * b[i].h;
        /* exact size, poisoned: the decoder must write every value */
        int32_t *q = malloc((n ? n : 1) * sizeof *q);
        assert_non_null(q);
        for (size_t k = 0; k < n; k++) q[k] = 0x5A5A5A5A;
        const bc_parent *par = b[i].has_par ? &b[i].par : NULL;
        if (g_v2) rc = b[i].ll ? bc2_decode_ll(&d, ctx, b[i].cls, q, b[i].w, b[i].h, &g_wk)
                               : bc2_decode_band(&d, ctx, b[i].cls, q, b[i].w, b[i].h, par, &g_wk);
        else if (b[i].ll) rc = bc_decode_ll(&d, ctx, b[i].cls, q, b[i].w, b[i].h);
        else rc = bc_decode_band(&d, ctx, b[i].cls, q, b[i].w, b[i].h, par);
        if (!rc && memcmp(q, b[i].q, n * sizeof *q) != 0) *match = 0;
        if (rc) *match = 0;
        free(q);
    }
    assert_true(rc_dec_pos(&d) <= len);
    free(ctx);
    return rc;
}

static void roundtrip(band *b, size_t nb, const char *what) {
    size_t len;
    uint8_t *buf = encode_bands(b, nb, &len);
    int match;
    int rc = decode_bands(b, nb, buf, len, &match);
    if (rc) fail_msg("%s: decode returned %d (%s)", what, rc, srsw_strerror(rc));
    if (!match) fail_msg("%s: values differ after the round trip", what);
    free(buf);
}

static band make_band(uint32_t w, uint32_t h, int cls) {
    band b;
    memset(&b, 0, sizeof b);
    b.w = w; b.h = h; b.cls = cls;
    b.q = malloc(((size_t)w * h + 1) * sizeof *b.q);
    assert_non_null(b.q);
    return b;
}

static void test_band_kinds(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 20);
    static const uint32_t sizes[][2] = {{1, 1}, {1, 2}, {2, 1}, {1, 37}, {53, 1}, {2, 3}, {5, 7}, {31, 17}, {64, 64}, {129, 7}};
    static const struct { int kind; double scale; } kinds[] = {
        {K_UNIFORM, 1}, {K_UNIFORM, 3}, {K_UNIFORM, 40}, {K_UNIFORM, 100000}, {K_LAPLACE, 0.3},
        {K_LAPLACE, 2}, {K_LAPLACE, 30}, {K_LAPLACE, 3000}, {K_SPARSE, 5}, {K_HUGE, 0},
        {K_CONST, 0}, {K_CONST, -7}, {K_SMOOTH, 500}};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (size_t ki = 0; ki < sizeof kinds / sizeof kinds[0]; ki++)
            for (int cls = 0; cls < BC_CLASSES; cls += 3) {
                band b = make_band(sizes[si][0], sizes[si][1], cls);
                fill(&r, b.q, (size_t)b.w * b.h, kinds[ki].kind, kinds[ki].scale);
                char what[96];
                snprintf(what, sizeof what, "band %ux%u kind %d scale %g cls %d", b.w, b.h, kinds[ki].kind,
                         kinds[ki].scale, cls);
                roundtrip(&b, 1, what);
                free(b.q);
            }
}

/* Every magnitude 0..Q_MAX_MAG class boundary (Exp-Golomb lengths 0..24). */
static void test_magnitude_boundaries(void **state) {
    (void)state;
    band b = make_band(200, 1, 1);
    size_t n = 0;
    for (int k = 0; k <= 24; k++) {
        int64_t base = ((int64_t)1 << k) + 2; /* r = a - 2 has k + 1 bits */
        for (int64_t d = -1; d <= 1 && n + 2 <= 200; d++) {
            int64_t a = base + d;
            if (a < 0 || a > Q_MAX_MAG) continue;
            b.q[n++] = (int32_t)a;
            b.q[n++] = (int32_t)-a;
        }
    }
    b.q[n++] = Q_MAX_MAG;
    b.q[n++] = -Q_MAX_MAG;
    b.q[n++] = 0;
    b.w = (uint32_t)n;
    roundtrip(&b, 1, "magnitude boundaries");
    free(b.q);
}

static void test_parents(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 21);
    static const uint32_t sizes[][2] = {{1, 1}, {1, 40}, {40, 1}, {7, 5}, {33, 20}, {64, 64}};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        uint32_t w = sizes[si][0], h = sizes[si][1];
        /* parent of the right size, a too-small one (clipped) and a 1x1 */
        uint32_t pw[3] = {(w + 1) / 2, w / 3 + 1, 1}, ph[3] = {(h + 1) / 2, h / 3 + 1, 1};
        for (int pk = 0; pk < 3; pk++) {
            int32_t *pd = malloc((size_t)pw[pk] * ph[pk] * sizeof *pd);
            assert_non_null(pd);
            fill(&r, pd, (size_t)pw[pk] * ph[pk], K_LAPLACE, 4);
            band b = make_band(w, h, 2);
            /* child correlated with the parent */
            for (uint32_t y = 0; y < h; y++)
                for (uint32_t x = 0; x < w; x++) {
                    uint32_t py = y >> 1 < ph[pk] ? y >> 1 : ph[pk] - 1, px = x >> 1 < pw[pk] ? x >> 1 : pw[pk] - 1;
                    int32_t p = pd[(size_t)py * pw[pk] + px];
                    b.q[(size_t)y * w + x] = p ? (int32_t)llround(tu_laplace(&r, 3)) : (tu_below(&r, 8) ? 0 : 1);
                }
            b.has_par = 1;
            b.par.data = pd; b.par.w = pw[pk]; b.par.h = ph[pk]; b.par.shift = 1;
            roundtrip(&b, 1, "band with parent");
            /* a parent with NULL data means "no parent" */
            b.par.data = NULL;
            roundtrip(&b, 1, "band with NULL parent data");
            free(b.q);
            free(pd);
        }
    }
}

/* Version 2's row decisions (a quiet row whose parent buckets are all zero
 * says first whether it holds a nonzero value): bands of zero rows and
 * sparse rows, at widths around the group size, with no parent, with a
 * parent whose rows are zero or not, with a luma band whose rows are zero
 * or not, and wide; in one stream, so that the row contexts carry over
 * from band to band.  (Version 1 runs the same round trips.) */
static void test_zero_rows(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 25);
    static const uint32_t widths[] = {7, 8, 9, 15, 16, 17, 40, 100};
    enum { H = 24, SIDES = 4 };
    for (size_t wi = 0; wi < sizeof widths / sizeof widths[0]; wi++) {
        uint32_t w = widths[wi], pw = (w + 1) / 2, ph = H / 2;
        band b[SIDES];
        int32_t *pd = malloc((size_t)pw * ph * sizeof *pd), *luma = malloc((size_t)w * H * sizeof *luma);
        assert_non_null(pd);
        assert_non_null(luma);
        /* parent and luma: every other row (pair of rows) all zero */
        for (uint32_t y = 0; y < ph; y++)
            for (uint32_t x = 0; x < pw; x++) pd[(size_t)y * pw + x] = (y & 1) && tu_below(&r, 3) == 0 ? 1 : 0;
        for (uint32_t y = 0; y < H; y++)
            for (uint32_t x = 0; x < w; x++) luma[(size_t)y * w + x] = (y % 3 == 0) && tu_below(&r, 4) == 0 ? -2 : 0;
        for (int sd = 0; sd < SIDES; sd++) {
            b[sd] = make_band(w, H, sd == 3 ? 8 : 1 + sd);
            for (uint32_t y = 0; y < H; y++) {
                int busy = tu_below(&r, 4) == 0;
                for (uint32_t x = 0; x < w; x++)
                    b[sd].q[(size_t)y * w + x] = busy && tu_below(&r, 5) == 0 ? (int32_t)tu_range(&r, -9, 9) : 0;
                if (busy) b[sd].q[(size_t)y * w + tu_below(&r, w)] = 3;
            }
            b[sd].has_par = sd > 0;
            if (sd == 1) { b[sd].par.data = pd; b[sd].par.w = pw; b[sd].par.h = ph; b[sd].par.shift = 1; }
            if (sd == 2 && g_v2) b[sd].par.luma = luma;
            if (sd == 3 && g_v2) { b[sd].par.wide = 1; b[sd].par.luma = luma; }
        }
        char what[64];
        snprintf(what, sizeof what, "zero rows, width %u", w);
        roundtrip(b, SIDES, what);
        for (int sd = 0; sd < SIDES; sd++) free(b[sd].q);
        free(pd);
        free(luma);
    }
}

static void test_ll(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 22);
    static const uint32_t sizes[][2] = {{1, 1}, {1, 9}, {9, 1}, {2, 3}, {7, 7}, {33, 18}, {131, 67}};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (int kind = 0; kind < 4; kind++) {
            band b = make_band(sizes[si][0], sizes[si][1], 6 + (kind & 1));
            b.ll = 1;
            size_t n = (size_t)b.w * b.h;
            if (kind == 0) fill(&r, b.q, n, K_SMOOTH, 2000);
            else if (kind == 1) fill(&r, b.q, n, K_UNIFORM, 1000);
            else if (kind == 2) fill(&r, b.q, n, K_CONST, 123456);
            else {
                /* large values whose MED residuals stay within Q_MAX_MAG */
                for (size_t i = 0; i < n; i++) b.q[i] = (int32_t)tu_range(&r, -(Q_MAX_MAG / 2), Q_MAX_MAG / 2);
            }
            char what[64];
            snprintf(what, sizeof what, "LL %ux%u kind %d", b.w, b.h, kind);
            roundtrip(&b, 1, what);
            free(b.q);
        }
}

/* A whole segment's worth: LL of three planes, then detail bands with
 * parents, through one context set and one stream. */
static void test_multi_band_stream(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 23);
    band b[12];
    size_t nb = 0;
    for (int p = 0; p < 3; p++) {
        b[nb] = make_band(9, 6, 6 + (p > 0));
        b[nb].ll = 1;
        fill(&r, b[nb].q, 54, K_SMOOTH, 300);
        nb++;
    }
    int32_t *par = malloc(9 * 6 * sizeof *par);
    assert_non_null(par);
    fill(&r, par, 54, K_LAPLACE, 2);
    for (int p = 0; p < 3; p++)
        for (int o = 0; o < 3; o++) {
            b[nb] = make_band(o == 1 ? 17 : 15, o == 0 ? 12 : 11, o + 3 * (p > 0));
            fill(&r, b[nb].q, (size_t)b[nb].w * b[nb].h, K_LAPLACE, 1.5);
            if (p == 0) { b[nb].has_par = 1; b[nb].par.data = par; b[nb].par.w = 9; b[nb].par.h = 6; b[nb].par.shift = 1; }
            /* version 2: chroma bands read the luma band of their orientation */
            if (p > 0 && g_v2) { b[nb].has_par = 1; b[nb].par.luma = b[nb - 3 * (size_t)p].q; }
            nb++;
        }
    roundtrip(b, nb, "multi-band stream");
    for (size_t i = 0; i < nb; i++) free(b[i].q);
    free(par);
}

/* Truncated and corrupted streams: ECORRUPT or values, within bounds. */
static void test_truncated_and_corrupt(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 24);
    band b[3];
    b[0] = make_band(20, 15, 6); b[0].ll = 1; fill(&r, b[0].q, 300, K_SMOOTH, 100);
    b[1] = make_band(31, 17, 0); fill(&r, b[1].q, 31 * 17, K_LAPLACE, 5);
    b[2] = make_band(1, 50, 8); fill(&r, b[2].q, 50, K_HUGE, 0);
    size_t len;
    uint8_t *full = encode_bands(b, 3, &len);
    assert_true(len > 40);
    int ecorrupt_seen = 0;
    for (size_t cut = 0; cut < len; cut++) {
        uint8_t *part = malloc(cut ? cut : 1);
        assert_non_null(part);
        memcpy(part, full, cut);
        int match;
        int rc = decode_bands(b, 3, part, cut, &match);
        assert_true(rc == 0 || rc == SRSW_ECORRUPT);
        if (rc == SRSW_ECORRUPT) ecorrupt_seen++;
        free(part);
    }
    /* heavily truncated data is detected (missing bytes read as zeros,
     * and the decoder notices it ran out) */
    assert_true(ecorrupt_seen > 0);
    {
        int match;
        assert_int_equal(decode_bands(b, 3, full, len / 4, &match), SRSW_ECORRUPT);
    }
    /* flipped bytes and pure garbage */
    for (int rep = 0; rep < 300; rep++) {
        uint8_t *c = malloc(len);
        assert_non_null(c);
        memcpy(c, full, len);
        if (rep < 200) c[tu_below(&r, (uint32_t)len)] ^= (uint8_t)(1u << tu_below(&r, 8));
        else for (size_t i = 0; i < len; i++) c[i] = (uint8_t)tu_u32(&r);
        int match;
        int rc = decode_bands(b, 3, c, len, &match);
        assert_true(rc == 0 || rc == SRSW_ECORRUPT);
        free(c);
    }
    /* all-0xFF data asks for the longest codes everywhere */
    uint8_t ff[64];
    memset(ff, 0xFF, sizeof ff);
    int match;
    int rc = decode_bands(b, 3, ff, sizeof ff, &match);
    assert_true(rc == 0 || rc == SRSW_ECORRUPT);
    for (int i = 0; i < 3; i++) free(b[i].q);
    free(full);
    bc_work_free(&g_wk);   /* the coder's reused buffers are all that may remain */
    assert_int_equal(g_mem.in_use, 0);
}

/* Version 2's quantizing encoder: the decoder gets exactly the values it
 * chose, on sparse bands where zero groups abound and on dense ones, for
 * widths around the group size. */
static void test_v2_rdo(void **state) {
    (void)state;
    if (!g_v2) return;
    tu_rng r;
    tu_seed(&r, 77);
    const uint32_t ws[] = {1, 7, 8, 9, 15, 16, 17, 33, 64, 100};
    for (size_t wi = 0; wi < sizeof ws / sizeof ws[0]; wi++)
        for (int dense = 0; dense < 2; dense++) {
            uint32_t w = ws[wi], h = 1 + tu_below(&r, 40);
            size_t n = (size_t)w * h;
            int32_t *coef = malloc(n * sizeof *coef), *back = malloc(n * sizeof *back);
            assert_true(coef && back);
            for (size_t i = 0; i < n; i++)
                coef[i] = (dense || tu_below(&r, 12) == 0) ? (int32_t)llround(tu_laplace(&r, 3000.0)) : (int32_t)tu_range(&r, -300, 300);
            static float cost[BC_COST_TAB];
            bc_cost_table(cost);
            bc_rdo q = {.step = q_code_step(12 << 11), .theta64 = 32, .rho = 4, .lambda = 0.13, .cost = cost};
            rc_enc e;
            rc_enc_init(&e, &g_mem);
            bc_ctx *ctx = malloc(sizeof *ctx);
            assert_non_null(ctx);
            bc_ctx_init(ctx, g_v2 ? 2 : 1);
            assert_int_equal(bc2_encode_band(&e, ctx, 0, coef, w, h, NULL, &q, &g_wk), SRSW_OK);
            rc_enc_finish(&e);
            rc_dec d;
            rc_dec_init(&d, e.buf, e.len);
            bc_ctx_init(ctx, g_v2 ? 2 : 1);
            assert_int_equal(bc2_decode_band(&d, ctx, 0, back, w, h, NULL, &g_wk), SRSW_OK);
            assert_memory_equal(coef, back, n * sizeof *coef);
            rc_enc_free(&e);
            free(ctx); free(coef); free(back);
        }
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_v2_rdo),
        cmocka_unit_test(test_band_kinds),
        cmocka_unit_test(test_magnitude_boundaries),
        cmocka_unit_test(test_parents),
        cmocka_unit_test(test_zero_rows),
        cmocka_unit_test(test_ll),
        cmocka_unit_test(test_multi_band_stream),
        cmocka_unit_test(test_truncated_and_corrupt),
    };
    int failed = cmocka_run_group_tests_name("bandcode version 1", tests, setup, teardown);
    return failed + cmocka_run_group_tests_name("bandcode version 2", tests, setup_v2, teardown);
}
