/* test_subdiv.c - every rule of subdiv.c (open and closed), on every fine
 * length from its minimum to 160 and a few long ones:
 *   - (den Q)^T (den P) = 0 exactly, from the sd_row tables;
 *   - ||Q||_inf = 1: every row sum of |den Q| <= den and some row reaches it;
 *     every row of den P sums to den (affine), so ||P||_inf >= 1;
 *   - the coarse output C is the least-squares solution of P C = x: the
 *     normal-equation residual (den P)^T (den x - (den P) C) is within what
 *     rounding C to an integer can leave (||(den P)^T (den P)||_inf / 2);
 *   - unquantized analysis then synthesis gives x back within 2 units of
 *     2^-SD_FRAC, and over all levels the integer samples exactly;
 *   - sizes: sd_fit_len has the rule's parity, n + e = fitted length;
 *   - the integer LDL^T factors of P^T P and Q^T Q (every length to 300,
 *     4097, one open and one closed rule at 65536): |L| < 1 in Q(SD_FB),
 *     within 1e-4 of the double factor, pivots >= 1, columns short enough
 *     for subdiv.h's overflow argument; sd_from_ortho undoes sd_to_ortho
 *     exactly up to 2^34 and stays within +-SD_OVMAX on any input; the
 *     coordinates carry the synthesis' energy (sum d_i e''_i^2). */
#include "test_util.h"
#include "subdiv.h"

static srsw_mem g_mem;

typedef struct rule_case { int rule, closed; const char *name; } rule_case;
static const rule_case k_rules[] = {
    {SD_CUBIC, 0, "cubic open"}, {SD_CUBIC, 1, "cubic closed"}, {SD_CHAIKIN, 0, "chaikin open"},
    {SD_CHAIKIN, 1, "chaikin closed"}, {SD_FABER, 0, "faber open"}, {SD_FABER, 1, "faber closed"},
    {SD_DLG, 1, "dlg closed"},
};
#define NRULES (sizeof k_rules / sizeof k_rules[0])

static void check_tables(const sd_line *t) {
    /* Q^T P densely up to 4097 rows (the long lines repeat the same columns) */
    int dense = t->m <= 4097;
    int64_t *qtp = calloc(dense ? (size_t)t->n * t->e + 1 : 1, sizeof *qtp);
    assert_non_null(qtp);
    int64_t qmax = 0;
    for (uint32_t i = 0; i < t->m; i++) {
        const sd_row *r = &t->rows[i];
        int64_t psum = 0, qabs = 0;
        for (int a = 0; a < r->np; a++) {
            assert_true(r->pc[a] >= 0 && (uint32_t)r->pc[a] < t->n);
            psum += r->pw[a];
            for (int b = 0; b < r->nq && dense; b++) qtp[(size_t)r->pc[a] * t->e + (uint32_t)r->qc[b]] += (int64_t)r->pw[a] * r->qw[b];
        }
        for (int b = 0; b < r->nq; b++) {
            assert_true(r->qc[b] >= 0 && (uint32_t)r->qc[b] < t->e);
            qabs += r->qw[b] < 0 ? -r->qw[b] : r->qw[b];
        }
        assert_int_equal(psum, t->den);
        assert_true(qabs <= t->den);
        if (qabs > qmax) qmax = qabs;
    }
    assert_int_equal(qmax, t->den);
    for (size_t i = 0; dense && i < (size_t)t->n * t->e; i++) assert_int_equal(qtp[i], 0);
    free(qtp);
}

/* ||(den P)^T (den x - (den P) C)||_inf against half the row sum of
 * |(den P)^T (den P)|. */
static void check_least_squares(const sd_line *t, const int64_t *x, const int64_t *c) {
    double *g = calloc(t->n, sizeof *g), *rowabs = calloc(t->n, sizeof *rowabs);
    assert_true(g && rowabs);
    for (uint32_t i = 0; i < t->m; i++) {
        const sd_row *r = &t->rows[i];
        double v = (double)t->den * (double)x[i];
        for (int a = 0; a < r->np; a++) v -= (double)r->pw[a] * (double)c[r->pc[a]];
        for (int a = 0; a < r->np; a++) {
            g[r->pc[a]] += r->pw[a] * v;
            for (int b = 0; b < r->np; b++) rowabs[r->pc[a]] += fabs((double)r->pw[a] * r->pw[b]);
        }
    }
    for (uint32_t j = 0; j < t->n; j++) assert_true(fabs(g[j]) <= 0.5 * rowabs[j] + 1e-6);
    free(g); free(rowabs);
}

static void one_line(const rule_case *rc, uint32_t m, tu_rng *rng) {
    sd_line t;
    assert_int_equal(sd_line_build(&t, rc->rule, rc->closed, m, 1, &g_mem), SRSW_OK);
    assert_int_equal(t.n + t.e, m);
    assert_int_equal(t.n, sd_coarse_len(rc->rule, rc->closed, m));
    check_tables(&t);
    int64_t *x = malloc(m * sizeof *x), *y = malloc(m * sizeof *y);
    int64_t *c = malloc(t.n * sizeof *c), *e = malloc((t.e + 1) * sizeof *e);
    double *work = malloc(((size_t)m + t.n + t.e) * sizeof *work);
    assert_true(x && y && c && e && work);
    for (int trial = 0; trial < 3; trial++) {
        int64_t amp = trial == 0 ? 255 : trial == 1 ? 65535 : ((int64_t)1 << 31) - 1;
        int64_t v = 0;
        for (uint32_t i = 0; i < m; i++) {   /* a random walk: smooth parts and jumps */
            v += tu_range(rng, -amp / 8, amp / 8);
            v = v > amp ? amp : v < -amp ? -amp : v;
            x[i] = (v) * (1 << SD_FRAC);
        }
        sd_analyze(&t, x, c, e, work);
        check_least_squares(&t, x, c);
        sd_synth(&t, c, e, y);
        for (uint32_t i = 0; i < m; i++) assert_true(llabs(y[i] - x[i]) <= 2);
    }
    free(x); free(y); free(c); free(e); free(work);
    sd_line_free(&t, &g_mem);
}

static void test_every_rule_and_length(void **state) {
    (void)state;
    tu_rng rng;
    tu_seed(&rng, 16);
    for (size_t r = 0; r < NRULES; r++) {
        const rule_case *rc = &k_rules[r];
        for (uint32_t m = sd_min_len(rc->rule, rc->closed); m <= 160; m++) {
            uint32_t f = sd_fit_len(rc->rule, rc->closed, m);
            assert_true(f == m || f == m + 1);
            if (f != m) continue;
            one_line(rc, m, &rng);
        }
        one_line(rc, sd_fit_len(rc->rule, rc->closed, 4097), &rng);
        one_line(rc, sd_fit_len(rc->rule, rc->closed, 65536), &rng);
    }
    assert_int_equal(g_mem.in_use, 0);
}

/* All levels down and up again, unquantized, on lengths of every parity:
 * the integer samples come back exactly. */
static void test_pyramid_exact(void **state) {
    (void)state;
    tu_rng rng;
    tu_seed(&rng, 1616);
    for (size_t r = 0; r < NRULES; r++) {
        const rule_case *rc = &k_rules[r];
        for (uint32_t len = 1; len < 400; len += 1 + len / 7) {
            int64_t *lv[17];
            uint32_t lens[17], nl = 0;
            int64_t *x = malloc((len + 1) * sizeof *x);
            assert_non_null(x);
            for (uint32_t i = 0; i < len; i++) x[i] = tu_range(&rng, -32768, 32767) * (1 << SD_FRAC);
            lv[0] = x; lens[0] = len;
            int64_t *dets[17];
            while (nl < 16 && lens[nl] >= sd_min_len(rc->rule, rc->closed)) {
                uint32_t m = sd_fit_len(rc->rule, rc->closed, lens[nl]);
                sd_line t;
                assert_int_equal(sd_line_build(&t, rc->rule, rc->closed, m, 1, &g_mem), SRSW_OK);
                int64_t *in = malloc((m + 1) * sizeof *in);
                memcpy(in, lv[nl], lens[nl] * sizeof *in);
                if (m > lens[nl]) in[m - 1] = in[m - 2];
                int64_t *c = malloc((t.n + 1) * sizeof *c);
                dets[nl] = malloc((t.e + 1) * sizeof *c);
                double *work = malloc(((size_t)m + t.n + t.e) * sizeof *work);
                sd_analyze(&t, in, c, dets[nl], work);
                free(work); free(in);
                sd_line_free(&t, &g_mem);
                lv[nl + 1] = c; lens[nl + 1] = t.n;
                nl++;
            }
            for (uint32_t l = nl; l-- > 0;) {
                uint32_t m = sd_fit_len(rc->rule, rc->closed, lens[l]);
                sd_line t;
                assert_int_equal(sd_line_build(&t, rc->rule, rc->closed, m, 0, &g_mem), SRSW_OK);
                int64_t *y = malloc(m * sizeof *y);
                sd_synth(&t, lv[l + 1], dets[l], y);
                sd_line_free(&t, &g_mem);
                for (uint32_t i = 0; i < lens[l]; i++) {
                    int64_t s = (y[i] + (1 << (SD_FRAC - 1))) >> SD_FRAC;
                    if (l == 0) assert_int_equal(s, x[i] >> SD_FRAC);
                    else assert_true(llabs(y[i] - lv[l][i]) <= 4);
                }
                free(y);
                free(dets[l]); free(lv[l + 1]);
            }
            free(x);
        }
    }
    assert_int_equal(g_mem.in_use, 0);
}

static void test_sizes(void **state) {
    (void)state;
    assert_false(sd_rule_valid(SD_DLG, 0));
    assert_false(sd_rule_valid(0, 0));
    assert_false(sd_rule_valid(5, 1));
    assert_int_equal(sd_coarse_len(SD_CUBIC, 0, 9), 6);
    assert_int_equal(sd_coarse_len(SD_CUBIC, 0, 10), 7);   /* 11 -> 7 */
    assert_int_equal(sd_coarse_len(SD_CUBIC, 0, 8), 8);    /* below the minimum */
    assert_int_equal(sd_coarse_len(SD_FABER, 0, 9), 5);
    assert_int_equal(sd_coarse_len(SD_CHAIKIN, 1, 9), 5);  /* 10 -> 5 */
    assert_int_equal(sd_detail_len(SD_DLG, 1, 16), 8);
    sd_line t;
    assert_int_equal(sd_line_build(&t, SD_CUBIC, 0, 10, 0, &g_mem), SRSW_EINVAL);
    assert_int_equal(sd_line_build(&t, SD_DLG, 1, 6, 0, &g_mem), SRSW_EINVAL);
    assert_int_equal(sd_line_build(&t, SD_DLG, 0, 16, 0, &g_mem), SRSW_EINVAL);
}

/* ---- the integer factor and the coordinate change (spec 17.5) ---------------- */

typedef struct ortho_stats { double max_l, max_dl, min_pivot; uint32_t max_col; } ortho_stats;

/* One factor: every entry in Q(SD_FB) below 1 in magnitude and close to
 * the double factor's, the double pivots (of the Gram matrix of den*P or
 * den*Q, i.e. den^2 times those of P^T P, Q^T Q) at least 1 in Q(SD_FB)
 * (the integer factor's clamp to 1 never needed), and no column of L with
 * more than 2 SD_MAX_W + 2 entries (the bound of subdiv.h's overflow
 * argument). */
static void check_factor(const sd_ldl *f, int32_t den, int with_double, ortho_stats *st, const char *what,
                         uint32_t m) {
    uint32_t *col = calloc(f->n + 1, sizeof *col);
    assert_non_null(col);
    const double den2 = (double)den * den, one = ldexp(1.0, SD_FB);
    for (uint32_t i = 0; i < f->n; i++) {
        assert_true(f->first[i] <= i);
        assert_int_equal(f->off[i + 1] - f->off[i], i - f->first[i]);
        for (uint32_t k = f->first[i]; k < i; k++) {
            int64_t li = f->li[f->off[i] + (k - f->first[i])];
            if (llabs(li) >= ((int64_t)1 << SD_FB))
                fail_msg("%s m %u: L[%u][%u] = %lld / 2^%d, not below 1", what, m, i, k, (long long)li, SD_FB);
            col[k]++;
            double a = fabs((double)li / one);
            if (a > st->max_l) st->max_l = a;
            if (with_double) {
                double d = fabs((double)li / one - f->l[f->off[i] + (k - f->first[i])]);
                if (d > st->max_dl) st->max_dl = d;
                if (d >= 1e-4)
                    fail_msg("%s m %u: L[%u][%u] integer %.9f, double %.9f", what, m, i, k, (double)li / one,
                             f->l[f->off[i] + (k - f->first[i])]);
            }
        }
        if (with_double) {
            double piv = f->d[i] / den2 * one;   /* the pivot in Q(SD_FB) */
            if (piv < st->min_pivot) st->min_pivot = piv;
            if (piv < 1) fail_msg("%s m %u: pivot %u is %g / 2^%d, below 1", what, m, i, piv, SD_FB);
        }
    }
    for (uint32_t k = 0; k < f->n; k++) {
        if (col[k] > st->max_col) st->max_col = col[k];
        if (col[k] > 2 * SD_MAX_W + 2) fail_msg("%s m %u: column %u of L has %u entries", what, m, k, col[k]);
    }
    free(col);
}

/* sd_from_ortho undoes sd_to_ortho exactly for values of up to 2^34; any
 * input (extremes, corrupt data) leaves both within +-SD_OVMAX after
 * from_ortho. */
static void check_lifting(const sd_ldl *f, tu_rng *rng, const char *what, uint32_t m) {
    if (!f->n) return;
    int64_t *v = malloc(f->n * sizeof *v), *w = malloc(f->n * sizeof *w), *acc = malloc(f->n * sizeof *acc);
    assert_true(v && w && acc);
    const int64_t big = (int64_t)1 << 34;
    for (int trial = 0; trial < 8; trial++) {
        for (uint32_t i = 0; i < f->n; i++) {
            switch (trial) {
            case 0: v[i] = tu_range(rng, -big, big); break;
            case 1: v[i] = tu_range(rng, -255, 255); break;
            case 2: v[i] = i % 2 ? big : -big; break;
            case 3: v[i] = big; break;
            case 4: v[i] = -big; break;
            default: v[i] = tu_range(rng, -(big >> (3 * trial)), big >> (3 * trial)); break;
            }
        }
        memcpy(w, v, f->n * sizeof *w);
        sd_to_ortho(f, w, acc);
        sd_from_ortho(f, w, acc);
        for (uint32_t i = 0; i < f->n; i++)
            if (w[i] != v[i])
                fail_msg("%s m %u trial %d: value %u %lld came back as %lld", what, m, trial, i, (long long)v[i],
                         (long long)w[i]);
    }
    /* extremes: +-2^36 (all, alternating, random signs) and beyond it */
    for (int trial = 0; trial < 5; trial++) {
        for (uint32_t i = 0; i < f->n; i++) {
            int64_t e = SD_OVMAX;
            v[i] = trial == 0 ? e : trial == 1 ? -e : trial == 2 ? (i % 2 ? e : -e)
                 : trial == 3 ? (tu_below(rng, 2) ? e : -e) : tu_range(rng, -(e << 4), e << 4);
        }
        memcpy(w, v, f->n * sizeof *w);
        sd_to_ortho(f, w, acc);
        sd_from_ortho(f, w, acc);
        for (uint32_t i = 0; i < f->n; i++) assert_true(llabs(w[i]) <= SD_OVMAX);
        /* and from_ortho alone, as a decoder does on any data */
        memcpy(w, v, f->n * sizeof *w);
        sd_from_ortho(f, w, acc);
        for (uint32_t i = 0; i < f->n; i++) assert_true(llabs(w[i]) <= SD_OVMAX);
    }
    free(v); free(w); free(acc);
}

static void ortho_line(const rule_case *rc, uint32_t m, int factors, tu_rng *rng, ortho_stats *st) {
    sd_line t;
    assert_int_equal(sd_line_build(&t, rc->rule, rc->closed, m, factors, &g_mem), SRSW_OK);
    assert_int_equal(t.fp.n, t.n);
    assert_int_equal(t.fq.n, t.e);
    assert_non_null(t.fp.li);
    assert_non_null(t.fq.li);
    if (!factors) { assert_null(t.fq.l); assert_null(t.fq.d); }
    check_factor(&t.fp, t.den, factors, st, rc->name, m);
    check_factor(&t.fq, t.den, factors, st, rc->name, m);
    check_lifting(&t.fq, rng, rc->name, m);
    check_lifting(&t.fp, rng, rc->name, m);
    sd_line_free(&t, &g_mem);
}

/* Every rule and every fitted length from the minimum to 300, 4097, and
 * 65537 / 65536 for one open and one closed rule; the integer factor
 * without the double one (as the decoder builds it) is the same. */
static void test_integer_factor(void **state) {
    (void)state;
    tu_rng rng;
    tu_seed(&rng, 1720);
    for (size_t r = 0; r < NRULES; r++) {
        const rule_case *rc = &k_rules[r];
        ortho_stats st = {0, 0, INFINITY, 0};
        for (uint32_t m = sd_min_len(rc->rule, rc->closed); m <= 300; m++) {
            if (sd_fit_len(rc->rule, rc->closed, m) != m) continue;
            ortho_line(rc, m, 1, &rng, &st);
        }
        ortho_line(rc, sd_fit_len(rc->rule, rc->closed, 4097), 1, &rng, &st);
        ortho_line(rc, sd_fit_len(rc->rule, rc->closed, 4097), 0, &rng, &st);
        if ((rc->rule == SD_FABER && !rc->closed) || (rc->rule == SD_DLG && rc->closed))
            ortho_line(rc, sd_fit_len(rc->rule, rc->closed, 65536), 1, &rng, &st);
        print_message("%-14s max |L| %.6f, max |L_int - L| %.2e, min pivot %.0f / 2^%d, column <= %u\n", rc->name,
                      st.max_l, st.max_dl, st.min_pivot, SD_FB, st.max_col);
    }
    /* the integer factor does not depend on whether the double one is built */
    for (size_t r = 0; r < NRULES; r++) {
        uint32_t m = sd_fit_len(k_rules[r].rule, k_rules[r].closed, 77);
        sd_line a, b;
        assert_int_equal(sd_line_build(&a, k_rules[r].rule, k_rules[r].closed, m, 1, &g_mem), SRSW_OK);
        assert_int_equal(sd_line_build(&b, k_rules[r].rule, k_rules[r].closed, m, 0, &g_mem), SRSW_OK);
        assert_memory_equal(a.fq.li, b.fq.li, a.fq.off[a.fq.n] * sizeof *a.fq.li);
        assert_memory_equal(a.fp.li, b.fp.li, a.fp.off[a.fp.n] * sizeof *a.fp.li);
        sd_line_free(&a, &g_mem);
        sd_line_free(&b, &g_mem);
    }
    assert_int_equal(g_mem.in_use, 0);
}

/* Coding in orthonormal coordinates: e'' = L^T E changes sum d_i e''_i^2 =
 * E^T Q^T Q E = ||Q E||^2 only by the rounding of the factor: the
 * synthesis of a detail vector has the norm its coordinates say. */
static void test_ortho_energy(void **state) {
    (void)state;
    tu_rng rng;
    tu_seed(&rng, 1721);
    for (size_t r = 0; r < NRULES; r++) {
        const rule_case *rc = &k_rules[r];
        for (uint32_t m0 = sd_min_len(rc->rule, rc->closed); m0 <= 200; m0 += 13) {
            uint32_t m = sd_fit_len(rc->rule, rc->closed, m0);
            sd_line t;
            assert_int_equal(sd_line_build(&t, rc->rule, rc->closed, m, 1, &g_mem), SRSW_OK);
            int64_t *e = calloc(t.e, sizeof *e), *acc = calloc(t.e, sizeof *acc), *x = calloc(m, sizeof *x);
            int64_t *c = calloc(t.n, sizeof *c);
            assert_true(e && acc && x && c);
            for (uint32_t k = 0; k < t.e; k++) e[k] = tu_range(&rng, -(1 << 20), 1 << 20);
            double lhs = 0;
            for (uint32_t k = 0; k < t.e; k++) lhs += t.fq.d[k] / ((double)t.den * t.den) * (double)e[k] * (double)e[k];
            sd_from_ortho(&t.fq, e, acc);
            sd_synth(&t, c, e, x);
            double rhs = 0;
            for (uint32_t i = 0; i < m; i++) rhs += (double)x[i] * (double)x[i];
            assert_true(fabs(sqrt(lhs) - sqrt(rhs)) <= 1e-3 * sqrt(lhs) + 2 * sqrt((double)m));
            free(e); free(acc); free(x); free(c);
            sd_line_free(&t, &g_mem);
        }
    }
    assert_int_equal(g_mem.in_use, 0);
}

int main(void) {
    mem_init(&g_mem, NULL, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_every_rule_and_length),
        cmocka_unit_test(test_pyramid_exact),
        cmocka_unit_test(test_integer_factor),
        cmocka_unit_test(test_ortho_energy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
