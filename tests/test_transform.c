/* test_transform.c - the fixed-point reverse cubic B-spline subdivision
 * (transform.c) and the 2-D tile pyramid built on it (tile.c).
 *
 * 1-D, for every odd m in 9..301 and a few large ones:
 *   - (48Q)^T (48P) == 0 exactly, from the tf_row tables;
 *   - ||P||_inf == ||Q||_inf == 1: every row sum of |48P| and |48Q| is <= 48
 *     and some row reaches 48; every row of 48P sums to 48 (affine);
 *   - tf_analyze's coarse output C is the least-squares solution of P C = x
 *     (checked against a double-precision banded Cholesky solve of the
 *     normal equations) within LS_TOL_8 / LS_TOL_16 units of 2^-TF_FRAC,
 *     and its detail output E solves Q E = x - P C within the same;
 *   - analyze -> to_ortho -> from_ortho -> synth gives x back within
 *     RT_TOL_8 / RT_TOL_16 units of 2^-TF_FRAC; to_ortho/from_ortho are exact inverses on
 *     random int32 data;
 *   - L D L^T of the Q24 factors reproduces (48P)^T(48P)/2304 and
 *     (48Q)^T(48Q)/2304 within LDL_TOL, and D > 0.
 * 2-D: tile_forward with steps of one coefficient LSB or less, then
 * tile_inverse at level 0, gives back the integer samples exactly. */
#include "test_util.h"
#include "transform.h"
#include "tile.h"
#include "quant.h"

/* Measured worst cases (see the print_message lines) and the tolerances
 * asserted, in units of 2^-TF_FRAC sample (1/256): */
/* |C_lib - C_ls| and |E_lib - E_ls(x - P C_lib)|: 2 LSB plus 2^-21 of full
 * scale (the Q24 factors limit the relative precision): 2.03 for 8-bit
 * data (measured 0.52 / 0.58), 10 for 16-bit data (measured 7.9 / 6.9) */
#define LS_TOL_8 (2.0 + 65536.0 / 2097152.0)
#define LS_TOL_16 (2.0 + 16777216.0 / 2097152.0)
/* |synth(analyze(x)) - x|: 1 LSB for 8-bit data (measured 1); for 16-bit
 * data 1 + 2^-21 of full scale = 9 (measured 5) */
#define RT_TOL_8 1
#define RT_TOL_16 9
#define LDL_TOL 1e-6   /* |L D L^T - G/2304| (measured < 1e-7) */

static int rt_tol(int kind) { return kind == 1 ? RT_TOL_16 : RT_TOL_8; }
static double ls_tol(int kind) { return kind == 1 ? LS_TOL_16 : LS_TOL_8; }

static srsw_mem g_mem;

static int setup(void **state) { (void)state; mem_init(&g_mem, NULL, 0); return 0; }
static int teardown(void **state) {
    (void)state;
    assert_int_equal(g_mem.in_use, 0); /* every table freed */
    return 0;
}

/* the lengths tested */
static size_t lengths(uint32_t *out) {
    size_t n = 0;
    for (uint32_t m = 9; m <= 301; m += 2) out[n++] = m;
    static const uint32_t big[] = {511, 513, 1023, 1025, 1999, 2049, 4097};
    for (size_t i = 0; i < sizeof big / sizeof big[0]; i++) out[n++] = big[i];
    return n;
}
#define MAX_LENGTHS 200

static int32_t row_w(const tf_row *r, uint32_t col) {
    if ((int64_t)col < r->col || (int64_t)col > r->col + 2) return 0;
    return r->w[col - (uint32_t)r->col];
}

/* ---- matrix tables ---------------------------------------------------------- */

static void test_tables_shape(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        assert_int_equal(t.m, m);
        assert_int_equal(t.n, (m + 3) / 2);
        assert_int_equal(t.e, (m - 3) / 2);
        assert_int_equal(t.n, tf_coarse_len(m));
        assert_int_equal(t.e, tf_detail_len(m));
        for (uint32_t i = 0; i < m; i++) {
            for (int which = 0; which < 2; which++) {
                const tf_row *r = which ? &t.q48[i] : &t.p48[i];
                uint32_t ncols = which ? t.e : t.n;
                assert_true(r->col >= 0);
                for (int a = 0; a < 3; a++)
                    if (r->w[a]) assert_true((uint32_t)r->col + (uint32_t)a < ncols);
                assert_true(r->w[0] != 0); /* runs start at their first nonzero */
            }
        }
        tf_line_free(&t, &g_mem);
    }
    /* even and short lengths are refused */
    tf_line t;
    assert_int_equal(tf_line_build(&t, 7, &g_mem), SRSW_EINVAL);
    assert_int_equal(tf_line_build(&t, 10, &g_mem), SRSW_EINVAL);
    assert_int_equal(tf_line_build(&t, 1, &g_mem), SRSW_EINVAL);
}

/* Known entries of eq. 18 and eq. 25 (x48) near the start and inside. */
static void test_tables_values(void **state) {
    (void)state;
    tf_line t;
    assert_int_equal(tf_line_build(&t, 21, &g_mem), SRSW_OK);
    static const int32_t p_top[5][6] = {
        {48, 0, 0, 0, 0, 0}, {24, 24, 0, 0, 0, 0}, {0, 36, 12, 0, 0, 0},
        {0, 9, 33, 6, 0, 0}, {0, 0, 24, 24, 0, 0}};
    for (uint32_t i = 0; i < 5; i++)
        for (uint32_t j = 0; j < 6; j++) {
            assert_int_equal(row_w(&t.p48[i], j), p_top[i][j]);
            /* mirror symmetry of the open rule */
            assert_int_equal(row_w(&t.p48[t.m - 1 - i], t.n - 1 - j), p_top[i][j]);
        }
    /* interior odd row: 1/8 3/4 1/8 */
    assert_int_equal(row_w(&t.p48[9], 4), 6);
    assert_int_equal(row_w(&t.p48[9], 5), 36);
    assert_int_equal(row_w(&t.p48[9], 6), 6);
    /* Q: end column (-1/2, 1, -3/4, 1/3, -1/12), interior (1/8,-1/2,3/4,-1/2,1/8) */
    static const int32_t qend[5] = {-24, 48, -36, 16, -4}, qmid[5] = {6, -24, 36, -24, 6};
    for (uint32_t i = 0; i < 5; i++) {
        assert_int_equal(row_w(&t.q48[i], 0), qend[i]);
        assert_int_equal(row_w(&t.q48[t.m - 1 - i], t.e - 1), qend[i]);
        assert_int_equal(row_w(&t.q48[4 + i], 2), qmid[i]);
    }
    tf_line_free(&t, &g_mem);
}

static void test_q_orthogonal_to_p(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    enum { LO = -6, HI = 8, WIN = HI - LO + 1 };
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        /* (48Q)^T (48P) accumulated in a band around the diagonal; a
         * product outside the band is a failure in itself */
        int64_t *acc = calloc((size_t)t.e * WIN, sizeof *acc);
        assert_non_null(acc);
        for (uint32_t i = 0; i < m; i++) {
            const tf_row *p = &t.p48[i], *q = &t.q48[i];
            for (int a = 0; a < 3; a++) {
                if (!q->w[a]) continue;
                int64_t qc = q->col + a;
                for (int b = 0; b < 3; b++) {
                    if (!p->w[b]) continue;
                    int64_t off = p->col + b - qc;
                    assert_true(off >= LO && off <= HI);
                    acc[qc * WIN + (off - LO)] += (int64_t)q->w[a] * p->w[b];
                }
            }
        }
        for (size_t i = 0; i < (size_t)t.e * WIN; i++)
            if (acc[i] != 0) fail_msg("m=%u: (48Q)^T(48P)[%zu][%+ld] = %ld", m, i / WIN, (long)(i % WIN) + LO, (long)acc[i]);
        free(acc);
        tf_line_free(&t, &g_mem);
    }
}

static void test_inf_norms_and_affine(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        int32_t pmax = 0, qmax = 0;
        for (uint32_t i = 0; i < m; i++) {
            int32_t ps = 0, pa = 0, qa = 0;
            for (int a = 0; a < 3; a++) {
                ps += t.p48[i].w[a];
                pa += abs(t.p48[i].w[a]);
                qa += abs(t.q48[i].w[a]);
            }
            if (ps != 48) fail_msg("m=%u row %u of 48P sums to %d", m, i, ps);
            assert_true(pa <= 48);
            if (qa > 48) fail_msg("m=%u row %u of |48Q| sums to %d", m, i, qa);
            if (pa > pmax) pmax = pa;
            if (qa > qmax) qmax = qa;
            /* the detail columns sum to zero (Q annihilates constants, as
             * Q^T P = 0 with P 1 = 1 implies for the total) */
        }
        assert_int_equal(pmax, 48);
        assert_int_equal(qmax, 48);
        /* Q^T 1 = 0: each column of Q sums to zero */
        int64_t *cs = calloc(t.e, sizeof *cs);
        assert_non_null(cs);
        for (uint32_t i = 0; i < m; i++)
            for (int a = 0; a < 3; a++) if (t.q48[i].w[a]) cs[t.q48[i].col + a] += t.q48[i].w[a];
        for (uint32_t j = 0; j < t.e; j++) assert_int_equal(cs[j], 0);
        free(cs);
        tf_line_free(&t, &g_mem);
    }
}

/* ---- double-precision reference ------------------------------------------------ */

/* Gram matrix (M/48)^T (M/48) of a row table, as 3 diagonals (double). */
static void gram_d(const tf_row *rows, uint32_t m, uint32_t ncols, double *g0, double *g1, double *g2) {
    memset(g0, 0, ncols * sizeof *g0); memset(g1, 0, ncols * sizeof *g1); memset(g2, 0, ncols * sizeof *g2);
    for (uint32_t r = 0; r < m; r++)
        for (int a = 0; a < 3; a++)
            for (int b = a; b < 3; b++) {
                double v = (double)rows[r].w[a] * rows[r].w[b] / 2304.0;
                if (v == 0) continue;
                uint32_t c = (uint32_t)rows[r].col + (uint32_t)a;
                if (b == a) g0[c] += v; else if (b == a + 1) g1[c] += v; else g2[c] += v;
            }
}

/* Solve the SPD pentadiagonal system (g0, g1, g2) z = rhs in place by a
 * banded Cholesky factorization in double. */
static void band_solve_d(uint32_t n, const double *g0, const double *g1, const double *g2, double *z) {
    /* R upper triangular with bandwidth 2: G = R^T R */
    double *r0 = malloc(n * sizeof *r0), *r1 = malloc(n * sizeof *r1), *r2 = malloc(n * sizeof *r2);
    assert_true(r0 && r1 && r2);
    for (uint32_t i = 0; i < n; i++) {
        double d = g0[i];
        if (i >= 1) d -= r1[i - 1] * r1[i - 1];
        if (i >= 2) d -= r2[i - 2] * r2[i - 2];
        assert_true(d > 0);
        r0[i] = sqrt(d);
        double a1 = i + 1 < n ? g1[i] : 0;
        if (i >= 1 && i + 1 < n) a1 -= r1[i - 1] * r2[i - 1];
        r1[i] = i + 1 < n ? a1 / r0[i] : 0;
        r2[i] = i + 2 < n ? g2[i] / r0[i] : 0;
    }
    /* R^T y = b */
    for (uint32_t i = 0; i < n; i++) {
        double s = z[i];
        if (i >= 1) s -= r1[i - 1] * z[i - 1];
        if (i >= 2) s -= r2[i - 2] * z[i - 2];
        z[i] = s / r0[i];
    }
    /* R x = y */
    for (uint32_t i = n; i-- > 0;) {
        double s = z[i];
        if (i + 1 < n) s -= r1[i] * z[i + 1];
        if (i + 2 < n) s -= r2[i] * z[i + 2];
        z[i] = s / r0[i];
    }
    free(r0); free(r1); free(r2);
}

/* z = (M/48)^T v */
static void mt_times(const tf_row *rows, uint32_t m, uint32_t ncols, const double *v, double *z) {
    memset(z, 0, ncols * sizeof *z);
    for (uint32_t r = 0; r < m; r++)
        for (int a = 0; a < 3; a++)
            if (rows[r].w[a]) z[rows[r].col + a] += rows[r].w[a] / 48.0 * v[r];
}

static void fill_signal(tu_rng *r, int32_t *x, uint32_t m, int kind) {
    /* kind 0: 8-bit noise, 1: 16-bit noise, 2: smooth 8-bit, 3: steps */
    double f = 0.01 + 0.2 * tu_unif(r), ph = 6.28 * tu_unif(r);
    int32_t lvl = 0;
    for (uint32_t i = 0; i < m; i++) {
        int64_t s;
        if (kind == 0) s = tu_below(r, 256);
        else if (kind == 1) s = tu_below(r, 65536);
        else if (kind == 2) s = (int64_t)(127.5 + 120 * sin(f * i + ph));
        else { if (tu_below(r, 7) == 0) lvl = (int32_t)tu_below(r, 256); s = lvl; }
        x[i] = (int32_t)(s << TF_FRAC);
    }
}

static void test_least_squares(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    tu_rng r;
    tu_seed(&r, 1);
    double worst_c[4] = {0}, worst_e[4] = {0};
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        int32_t *x = malloc(m * sizeof *x), *c = malloc(t.n * sizeof *c), *e = malloc(t.e * sizeof *e);
        double *scr = malloc(2 * (size_t)m * sizeof *scr);
        double *xd = malloc(m * sizeof *xd), *z = malloc(m * sizeof *z);
        double *g0 = malloc(m * sizeof *g0), *g1 = malloc(m * sizeof *g1), *g2 = malloc(m * sizeof *g2);
        double *h0 = malloc(m * sizeof *h0), *h1 = malloc(m * sizeof *h1), *h2 = malloc(m * sizeof *h2);
        assert_true(x && c && e && scr && xd && z && g0 && g1 && g2 && h0 && h1 && h2);
        gram_d(t.p48, m, t.n, g0, g1, g2);
        gram_d(t.q48, m, t.e, h0, h1, h2);
        for (int kind = 0; kind < 4; kind++) {
            fill_signal(&r, x, m, kind);
            tf_analyze(&t, x, c, e, scr);
            for (uint32_t i = 0; i < m; i++) xd[i] = x[i];
            mt_times(t.p48, m, t.n, xd, z);
            band_solve_d(t.n, g0, g1, g2, z);
            for (uint32_t j = 0; j < t.n; j++) {
                double d = fabs(c[j] - z[j]);
                if (d > worst_c[kind]) worst_c[kind] = d;
                if (d > ls_tol(kind)) fail_msg("m=%u kind %d: C[%u] = %d, least squares %.3f", m, kind, j, c[j], z[j]);
            }
            /* E against the exact solution of Q^T Q E = Q^T (x - P C_lib) */
            for (uint32_t i = 0; i < m; i++) {
                double s = x[i];
                for (int a = 0; a < 3; a++) s -= t.p48[i].w[a] / 48.0 * (t.p48[i].w[a] ? c[t.p48[i].col + a] : 0);
                xd[i] = s;
            }
            mt_times(t.q48, m, t.e, xd, z);
            band_solve_d(t.e, h0, h1, h2, z);
            for (uint32_t j = 0; j < t.e; j++) {
                double d = fabs(e[j] - z[j]);
                if (d > worst_e[kind]) worst_e[kind] = d;
                if (d > ls_tol(kind)) fail_msg("m=%u kind %d: E[%u] = %d, least squares %.3f", m, kind, j, e[j], z[j]);
            }
        }
        free(x); free(c); free(e); free(scr); free(xd); free(z);
        free(g0); free(g1); free(g2); free(h0); free(h1); free(h2);
        tf_line_free(&t, &g_mem);
    }
    static const char *names[4] = {"8-bit noise", "16-bit noise", "8-bit smooth", "8-bit steps"};
    for (int kind = 0; kind < 4; kind++)
        print_message("least squares, %-12s: worst |C - C_ls| = %.3f, |E - E_ls| = %.3f (units of 2^-%d sample; tolerance %.1f)\n",
                      names[kind], worst_c[kind], worst_e[kind], TF_FRAC, ls_tol(kind));
}

static void test_reconstruction_1d(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    tu_rng r;
    tu_seed(&r, 2);
    int32_t worst[4] = {0};
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        int32_t *x = malloc(m * sizeof *x), *y = malloc(m * sizeof *y);
        int32_t *c = malloc(t.n * sizeof *c), *e = malloc(t.e * sizeof *e);
        double *scr = malloc(2 * (size_t)m * sizeof *scr);
        assert_true(x && y && c && e && scr);
        for (int kind = 0; kind < 4; kind++)
            for (int coords = 0; coords < 2; coords++) {
                fill_signal(&r, x, m, kind);
                tf_analyze(&t, x, c, e, scr);
                if (coords) {
                    tf_to_ortho(&t.fp, c, 1, 1);
                    tf_to_ortho(&t.fq, e, 1, 1);
                    tf_from_ortho(&t.fq, e, 1, 1, TF_VMAX);
                    tf_from_ortho(&t.fp, c, 1, 1, TF_VMAX);
                }
                tf_synth(&t, c, e, y, 1, 1, 1, 1, TF_VMAX);
                for (uint32_t i = 0; i < m; i++) {
                    int32_t d = abs(y[i] - x[i]);
                    if (d > worst[kind]) worst[kind] = d;
                    if (d > rt_tol(kind)) fail_msg("m=%u kind %d: x[%u] = %d came back as %d", m, kind, i, x[i], y[i]);
                    /* rounded to integer samples it is exact */
                    assert_int_equal((y[i] + (1 << (TF_FRAC - 1))) >> TF_FRAC, x[i] >> TF_FRAC);
                }
            }
        free(x); free(y); free(c); free(e); free(scr);
        tf_line_free(&t, &g_mem);
    }
    static const char *names[4] = {"8-bit noise", "16-bit noise", "8-bit smooth", "8-bit steps"};
    for (int kind = 0; kind < 4; kind++)
        print_message("1-D round trip, %-12s: worst |synth(analyze(x)) - x| = %d (units of 2^-%d sample; tolerance %d)\n",
                      names[kind], worst[kind], TF_FRAC, rt_tol(kind));
}

/* Several lanes at once (the 2-D layout) give the same as one at a time. */
static void test_synth_lanes(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 3);
    const uint32_t m = 37, lanes = 5;
    tf_line t;
    assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
    int32_t c[32 * 5], e[32 * 5], x[37 * 5], c1[32], e1[32], x1[37];
    for (uint32_t i = 0; i < t.n * lanes; i++) c[i] = (int32_t)tu_range(&r, -100000, 100000);
    for (uint32_t i = 0; i < t.e * lanes; i++) e[i] = (int32_t)tu_range(&r, -100000, 100000);
    tf_synth(&t, c, e, x, lanes, lanes, lanes, lanes, TF_VMAX);
    for (uint32_t j = 0; j < lanes; j++) {
        for (uint32_t i = 0; i < t.n; i++) c1[i] = c[i * lanes + j];
        for (uint32_t i = 0; i < t.e; i++) e1[i] = e[i * lanes + j];
        tf_synth(&t, c1, e1, x1, 1, 1, 1, 1, TF_VMAX);
        for (uint32_t i = 0; i < m; i++) assert_int_equal(x1[i], x[i * lanes + j]);
    }
    /* and the lifting in lanes is bit-exact against single lanes too */
    int32_t v[32 * 5];
    memcpy(v, c, sizeof v);
    tf_to_ortho(&t.fp, v, lanes, lanes);
    for (uint32_t j = 0; j < lanes; j++) {
        for (uint32_t i = 0; i < t.n; i++) c1[i] = c[i * lanes + j];
        tf_to_ortho(&t.fp, c1, 1, 1);
        for (uint32_t i = 0; i < t.n; i++) assert_int_equal(c1[i], v[i * lanes + j]);
    }
    tf_line_free(&t, &g_mem);
}

static void test_ortho_exact_inverse(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    tu_rng r;
    tu_seed(&r, 4);
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        uint32_t lanes = 3;
        for (int which = 0; which < 2; which++) {
            const tf_ldl *f = which ? &t.fq : &t.fp;
            size_t n = (size_t)f->n * lanes;
            int32_t *v = malloc(n * sizeof *v), *w = malloc(n * sizeof *w);
            assert_true(v && w);
            /* |v| < 2^29 keeps v + L^T v inside int32 (|l1| + |l2| < 1) */
            for (size_t i = 0; i < n; i++) v[i] = (int32_t)tu_range(&r, -(1 << 29), (1 << 29));
            memcpy(w, v, n * sizeof *v);
            tf_to_ortho(f, w, lanes, (ptrdiff_t)lanes);
            int changed = memcmp(v, w, n * sizeof *v) != 0;
            assert_true(changed);
            tf_from_ortho(f, w, lanes, (ptrdiff_t)lanes, TF_VMAX);
            assert_memory_equal(v, w, n * sizeof *v);
            /* the other order too */
            tf_from_ortho(f, w, lanes, (ptrdiff_t)lanes, TF_VMAX);
            tf_to_ortho(f, w, lanes, (ptrdiff_t)lanes);
            assert_memory_equal(v, w, n * sizeof *v);
            free(v); free(w);
        }
        tf_line_free(&t, &g_mem);
    }
}

static void test_ldl_factors(void **state) {
    (void)state;
    uint32_t ms[MAX_LENGTHS];
    size_t nm = lengths(ms);
    double worst = 0, lmax = 0;
    const double one = (double)(1 << TF_FB);
    for (size_t k = 0; k < nm; k++) {
        uint32_t m = ms[k];
        tf_line t;
        assert_int_equal(tf_line_build(&t, m, &g_mem), SRSW_OK);
        for (int which = 0; which < 2; which++) {
            const tf_ldl *f = which ? &t.fq : &t.fp;
            uint32_t n = f->n;
            assert_int_equal(n, which ? t.e : t.n);
            double *g0 = malloc(n * sizeof *g0), *g1 = malloc(n * sizeof *g1), *g2 = malloc(n * sizeof *g2);
            assert_true(g0 && g1 && g2);
            gram_d(which ? t.q48 : t.p48, m, n, g0, g1, g2);
            for (uint32_t i = 0; i < n; i++) {
                assert_true(f->d[i] > 0);
                double d_i = f->d[i] / one;
                double l1m = i >= 1 ? f->l1[i - 1] / one : 0, l2m = i >= 2 ? f->l2[i - 2] / one : 0;
                double dm1 = i >= 1 ? f->d[i - 1] / one : 0, dm2 = i >= 2 ? f->d[i - 2] / one : 0;
                /* (L D L^T)[i][i] */
                double a0 = d_i + l1m * l1m * dm1 + l2m * l2m * dm2;
                double dd = fabs(a0 - g0[i]);
                if (i + 1 < n) {
                    /* (L D L^T)[i+1][i] = l1[i] d[i] + l2[i-1] l1[i-1] d[i-1] */
                    double l1i = f->l1[i] / one;
                    double l2im1 = i >= 1 ? f->l2[i - 1] / one : 0;
                    double a1 = l1i * d_i + l2im1 * l1m * dm1;
                    if (fabs(a1 - g1[i]) > dd) dd = fabs(a1 - g1[i]);
                    if (fabs(l1i) > lmax) lmax = fabs(l1i);
                }
                if (i + 2 < n) {
                    double l2i = f->l2[i] / one;
                    double a2 = l2i * d_i;
                    if (fabs(a2 - g2[i]) > dd) dd = fabs(a2 - g2[i]);
                    if (fabs(l2i) > lmax) lmax = fabs(l2i);
                }
                if (dd > worst) worst = dd;
                if (dd > LDL_TOL) fail_msg("m=%u %s row %u: L D L^T off by %g", m, which ? "Q" : "P", i, dd);
            }
            free(g0); free(g1); free(g2);
        }
        tf_line_free(&t, &g_mem);
    }
    assert_true(lmax < 1.0);
    print_message("LDL^T: worst |L D L^T - G/2304| = %.3g (tolerance %.0g), max |l| = %.4f\n", worst, LDL_TOL, lmax);
}

static void test_cache(void **state) {
    (void)state;
    uint64_t before = g_mem.in_use;
    tf_cache tc;
    tf_cache_init(&tc, &g_mem);
    const tf_line *a = tf_cache_get(&tc, 33), *b = tf_cache_get(&tc, 35), *a2 = tf_cache_get(&tc, 33);
    assert_non_null(a);
    assert_non_null(b);
    assert_ptr_equal(a, a2);
    assert_int_equal(a->m, 33);
    assert_int_equal(b->m, 35);
    /* more than 64 distinct lengths still work (oldest evicted) */
    for (uint32_t m = 9; m < 9 + 2 * 70; m += 2) {
        const tf_line *t = tf_cache_get(&tc, m);
        assert_non_null(t);
        assert_int_equal(t->m, m);
    }
    assert_true(tc.count <= 64);
    tf_cache_free(&tc);
    assert_int_equal(g_mem.in_use, before);
}

/* ---- 2-D ------------------------------------------------------------------------ */

static uint32_t max_useful_levels(uint32_t w, uint32_t h) {
    uint32_t l = 0;
    while (l < MAX_LEVELS && (tf_splits(tile_axis_len(SD_CUBIC, w, l)) || tf_splits(tile_axis_len(SD_CUBIC, h, l)))) l++;
    return l;
}

static void tile_exact_case(tf_cache *tc, tu_rng *r, uint32_t w, uint32_t h, uint32_t depth,
                            uint32_t levels, int coords, uint16_t code, int smooth) {
    size_t area = (size_t)w * h;
    int32_t *s = malloc(area * sizeof *s), *out = malloc(area * sizeof *out);
    assert_true(s && out);
    int32_t maxv = (int32_t)((1u << depth) - 1);
    for (size_t i = 0; i < area; i++) {
        if (smooth) s[i] = (int32_t)((i % w) * (uint32_t)maxv / (w > 1 ? w - 1 : 1));
        else s[i] = (int32_t)tu_below(r, (uint32_t)maxv + 1);
        /* extremes too (noise tiles) */
        if (!smooth && i == 0) s[i] = maxv;
        if (!smooth && i == area - 1 && area > 1) s[i] = 0;
    }
    plane_steps st;
    memset(&st, 0, sizeof st);
    for (uint32_t l = 0; l <= MAX_LEVELS; l++)
        for (int o = 0; o < 3; o++) st.detail[l][o] = code;
    st.ll = code;
    tile_quant tq;
    memset(&tq, 0, sizeof tq);
    tq.coords = coords; tq.rho = 0; tq.theta64 = 32; tq.vmax = TF_VMAX;
    tile_plane tp;
    tile_scratch scr;
    tile_scratch_init(&scr, &g_mem);
    assert_int_equal(tile_plane_alloc(&tp, SD_CUBIC, w, h, levels, &g_mem), SRSW_OK);
    assert_int_equal(tile_forward(tc, s, &st, &tq, &tp, &scr), SRSW_OK);
    /* nothing saturated: the test's premise */
    uint64_t n = tile_coef_count(SD_CUBIC, w, h, levels);
    for (uint64_t i = 0; i < n; i++)
        if (abs(tp.storage[i]) >= Q_MAX_MAG)
            fail_msg("%ux%u depth %u L%u coords %d code %#x smooth %d: coefficient %lu saturated (%d)", w, h,
                     depth, levels, coords, code, smooth, (unsigned long)i, tp.storage[i]);
    uint8_t have[MAX_LEVELS + 1];
    memset(have, 1, sizeof have);
    assert_int_equal(tile_inverse(tc, &tp, &st, &tq, 0, have, out, &scr), SRSW_OK);
    tile_scratch_free(&scr);
    for (size_t i = 0; i < area; i++)
        if (out[i] != s[i])
            fail_msg("%ux%u depth %u L%u coords %d code %#x: sample %zu = %d came back as %d", w, h, depth,
                     levels, coords, code, i, s[i], out[i]);
    tile_plane_free(&tp, &g_mem);
    free(s); free(out);
}

/* Step codes: q_code_step(0) = 1, i.e. 2^-16 sample = 1/256 of a coefficient
 * LSB; q_code_step(8 << 11) = 256 = one coefficient LSB.  Both dequantize
 * exactly (|q| s / 256 is an integer number of LSBs).  But q saturates at
 * Q_MAX_MAG = 2^25 - 1 (asserted not to happen, the test's premise):
 *   - code 0 multiplies coefficients by 256, which saturates on 8-bit
 *     worst-case content (binary 0/255 noise gives detail coefficients up to
 *     2x full scale, 2 * 255 * 2^16 > 2^25) and on any 16-bit content; so
 *     code 0 is used on smooth 8-bit tiles only;
 *   - code 8 << 11 saturates on 16-bit noise: the least-squares coarse band
 *     of noise overshoots the sample range (seen > 2x full scale at level 3
 *     of a 17x33 tile), so 16-bit noise uses code 10 << 11 (4 LSB = 1/64
 *     sample), which is not exact per coefficient but still gives the
 *     integer samples back exactly. */
static void test_tile_exact(void **state) {
    (void)state;
    assert_int_equal(q_code_step(0), 1);
    assert_int_equal(q_code_step(8 << 11), 256);
    static const uint32_t sz[][2] = {{1, 1}, {1, 9}, {9, 1}, {2, 3}, {5, 7}, {17, 33}, {64, 64},
                                     {100, 37}, {9, 9}, {10, 10}, {16, 17}, {33, 8}};
    tf_cache tc;
    tf_cache_init(&tc, &g_mem);
    tu_rng r;
    tu_seed(&r, 5);
    for (size_t i = 0; i < sizeof sz / sizeof sz[0]; i++) {
        uint32_t w = sz[i][0], h = sz[i][1];
        uint32_t lmax = max_useful_levels(w, h);
        uint32_t lv[3] = {lmax, lmax > 1 ? 1 : lmax, lmax + 2}; /* all, one, more than useful */
        for (int li = 0; li < 3; li++)
            for (int coords = 0; coords < 2; coords++)
                for (int smooth = 0; smooth < 2; smooth++) {
                    if (smooth) tile_exact_case(&tc, &r, w, h, 8, lv[li], coords, 0, smooth);
                    tile_exact_case(&tc, &r, w, h, 8, lv[li], coords, 8 << 11, smooth);
                    tile_exact_case(&tc, &r, w, h, 16, lv[li], coords, smooth ? 8 << 11 : 10 << 11, smooth);
                }
    }
    tf_cache_free(&tc);
}

/* Lower levels of the inverse: the level-K output has the level-K size, and
 * with no detail levels present the output is the coarse signal (equal to
 * the sample for a constant tile). */
static void test_tile_levels_constant(void **state) {
    (void)state;
    tf_cache tc;
    tf_cache_init(&tc, &g_mem);
    tile_scratch scr;
    tile_scratch_init(&scr, &g_mem);
    const uint32_t w = 100, h = 37, L = 4;
    int32_t *s = malloc(w * h * sizeof *s), *out = malloc(w * h * sizeof *out);
    assert_true(s && out);
    for (uint32_t i = 0; i < w * h; i++) s[i] = 200;
    plane_steps st;
    memset(&st, 0, sizeof st);
    tile_quant tq;
    memset(&tq, 0, sizeof tq);
    tq.coords = 1; tq.theta64 = 32; tq.vmax = TF_VMAX;
    tile_plane tp;
    assert_int_equal(tile_plane_alloc(&tp, SD_CUBIC, w, h, L, &g_mem), SRSW_OK);
    assert_int_equal(tile_forward(&tc, s, &st, &tq, &tp, &scr), SRSW_OK);
    uint8_t have[MAX_LEVELS + 1];
    for (int with = 0; with < 2; with++) {
        memset(have, with, sizeof have);
        for (uint32_t k = 0; k <= L; k++) {
            assert_int_equal(tile_inverse(&tc, &tp, &st, &tq, k, have, out, &scr), SRSW_OK);
            uint32_t ow = tile_axis_len(SD_CUBIC, w, k), oh = tile_axis_len(SD_CUBIC, h, k);
            for (uint32_t i = 0; i < ow * oh; i++) assert_int_equal(out[i], 200);
        }
    }
    /* detail bands of a constant are zero */
    for (uint32_t l = 1; l <= L; l++)
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(SD_CUBIC, w, h, l, o, &bw, &bh);
            for (uint32_t i = 0; i < bw * bh; i++) assert_int_equal(tp.band[l][o][i], 0);
        }
    tile_plane_free(&tp, &g_mem);
    tile_scratch_free(&scr);
    tf_cache_free(&tc);
    free(s); free(out);
}

static void test_tile_sizes(void **state) {
    (void)state;
    /* axis lengths: odd m -> (m+3)/2, even m -> (m+4)/2, short stays */
    assert_int_equal(tile_axis_len(SD_CUBIC, 9, 1), 6);
    assert_int_equal(tile_axis_len(SD_CUBIC, 10, 1), 7);
    assert_int_equal(tile_axis_len(SD_CUBIC, 8, 1), 8);
    assert_int_equal(tile_axis_len(SD_CUBIC, 512, 1), 258);
    assert_int_equal(tile_axis_len(SD_CUBIC, 512, 2), 131);
    /* coefficient count covers the tile, with the even-length overhead */
    for (uint32_t w = 1; w < 80; w += 3)
        for (uint32_t h = 1; h < 80; h += 5)
            for (uint32_t L = 0; L <= 5; L++) {
                uint64_t n = tile_coef_count(SD_CUBIC, w, h, L);
                assert_true(n >= (uint64_t)w * h);
                uint64_t sum = (uint64_t)tile_axis_len(SD_CUBIC, w, L) * tile_axis_len(SD_CUBIC, h, L);
                for (uint32_t l = 1; l <= L; l++)
                    for (int o = 0; o < 3; o++) {
                        uint32_t bw, bh;
                        tile_band_size(SD_CUBIC, w, h, l, o, &bw, &bh);
                        sum += (uint64_t)bw * bh;
                        assert_true((bw == 0) == (bh == 0));
                    }
                assert_int_equal(n, sum);
            }
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tables_shape),
        cmocka_unit_test(test_tables_values),
        cmocka_unit_test(test_q_orthogonal_to_p),
        cmocka_unit_test(test_inf_norms_and_affine),
        cmocka_unit_test(test_least_squares),
        cmocka_unit_test(test_reconstruction_1d),
        cmocka_unit_test(test_synth_lanes),
        cmocka_unit_test(test_ortho_exact_inverse),
        cmocka_unit_test(test_ldl_factors),
        cmocka_unit_test(test_cache),
        cmocka_unit_test(test_tile_sizes),
        cmocka_unit_test(test_tile_exact),
        cmocka_unit_test(test_tile_levels_constant),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
