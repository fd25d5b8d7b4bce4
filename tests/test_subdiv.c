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
 *   - sizes: sd_fit_len has the rule's parity, n + e = fitted length. */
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

int main(void) {
    mem_init(&g_mem, NULL, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_every_rule_and_length),
        cmocka_unit_test(test_pyramid_exact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
