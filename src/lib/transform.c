/* transform.c - fixed-point reverse cubic B-spline subdivision: matrix
 * tables, LDL^T factors in integer arithmetic, analysis and synthesis. */
#include <math.h>
#include "transform.h"

/* ---- matrix tables ---------------------------------------------------- */

static void row_add(tf_row *r, int32_t col, int32_t w) {
    if (r->w[0] == 0 && r->w[1] == 0 && r->w[2] == 0) { r->col = col; r->w[0] = w; return; }
    if (col < r->col) {
        int32_t sh = r->col - col;
        for (int k = 2; k >= 0; k--) r->w[k] = k - sh >= 0 ? r->w[k - sh] : 0;
        r->col = col;
    }
    r->w[col - r->col] += w;
}

/* 48 P for the open cubic B-spline rule (eq. 18), m = 2n - 3 >= 9. */
static void build_p(tf_row *rows, uint32_t m, uint32_t n) {
    static const int32_t top[4][4] = { /* col, weights (x48) */
        {0, 48, 0, 0}, {0, 24, 24, 0}, {1, 36, 12, 0}, {1, 9, 33, 6}};
    for (uint32_t r = 4; r + 4 < m; r++) {
        uint32_t j = r / 2;
        if (r % 2 == 0) { row_add(&rows[r], (int32_t)j, 24); row_add(&rows[r], (int32_t)j + 1, 24); }
        else { row_add(&rows[r], (int32_t)j, 6); row_add(&rows[r], (int32_t)j + 1, 36); row_add(&rows[r], (int32_t)j + 2, 6); }
    }
    for (int t = 0; t < 4; t++)
        for (int k = 0; k < 3; k++) {
            int32_t w = top[t][1 + k];
            if (!w) continue;
            row_add(&rows[t], top[t][0] + k, w);
            row_add(&rows[m - 1 - t], (int32_t)n - 1 - (top[t][0] + k), w);
        }
}

/* 48 Q of eq. 25: the end columns (-1/2, 1, -3/4, 1/3, -1/12), the
 * interior ones (1/8, -1/2, 3/4, -1/2, 1/8) shifted by two rows. */
static void build_q(tf_row *rows, uint32_t m, uint32_t e) {
    static const int32_t endc[5] = {-24, 48, -36, 16, -4};
    static const int32_t mid[5] = {6, -24, 36, -24, 6};
    for (int i = 0; i < 5; i++) row_add(&rows[i], 0, endc[i]);
    for (uint32_t k = 1; k + 1 < e; k++)
        for (int i = 0; i < 5; i++) row_add(&rows[2 * k + i], (int32_t)k, mid[i]);
    for (int i = 0; i < 5; i++) row_add(&rows[m - 1 - i], (int32_t)e - 1, endc[i]);
}

/* Band Gram matrix G = (48 M)^T (48 M) as three diagonals g0, g1, g2. */
SRSW_NO_COVERAGE
static void gram(const tf_row *rows, uint32_t m, int64_t *g0, int64_t *g1, int64_t *g2) {
    for (uint32_t r = 0; r < m; r++)
        for (int a = 0; a < 3; a++) {
            if (!rows[r].w[a]) continue;
            uint32_t ca = (uint32_t)(rows[r].col + a);
            for (int b = a; b < 3; b++) {
                int64_t v = (int64_t)rows[r].w[a] * rows[r].w[b];
                if (b == a) g0[ca] += v; else if (b == a + 1) g1[ca] += v; else g2[ca] += v;
            }
        }
}

static inline int64_t fmul(int64_t a, int64_t b) { return fx_floor_shift(a * b, TF_FB); }
static inline int64_t fdiv(int64_t a, int64_t b) { return fx_floor_div(a * ((int64_t)1 << TF_FB), b); }

/* LDL^T of the pentadiagonal SPD matrix G / 2304 in TF_FB fixed point.
 * Normative: the decoder's back-substitution uses exactly these numbers. */
static void ldl(tf_ldl *f, const int64_t *g0, const int64_t *g1, const int64_t *g2) {
    uint32_t n = f->n;
    for (uint32_t i = 0; i < n; i++) {
        int64_t a0 = fx_floor_div(g0[i] * ((int64_t)1 << TF_FB), 2304);
        int64_t d = a0;
        if (i >= 1) d -= fmul(fmul(f->l1[i - 1], f->l1[i - 1]), f->d[i - 1]);
        if (i >= 2) d -= fmul(fmul(f->l2[i - 2], f->l2[i - 2]), f->d[i - 2]);
        f->d[i] = d;
        if (i + 1 < n) {
            int64_t a1 = fx_floor_div(g1[i] * ((int64_t)1 << TF_FB), 2304);
            if (i >= 1) a1 -= fmul(fmul(f->l2[i - 1], f->l1[i - 1]), f->d[i - 1]);
            f->l1[i] = fdiv(a1, d);
        }
        if (i + 2 < n) f->l2[i] = fdiv(fx_floor_div(g2[i] * ((int64_t)1 << TF_FB), 2304), d);
        f->inv[i] = (((int64_t)1 << 46) + d / 2) / d;
    }
}

/* The same factorization in double precision, of G / 2304. */
static void ldl_double(tf_ldl *f, const int64_t *g0, const int64_t *g1, const int64_t *g2) {
    double *l1 = f->l1f, *l2 = f->l2f;
    double dm1 = 0, dm2 = 0;
    for (uint32_t i = 0; i < f->n; i++) {
        double d = g0[i] / 2304.0;
        if (i >= 1) d -= l1[i - 1] * l1[i - 1] * dm1;
        if (i >= 2) d -= l2[i - 2] * l2[i - 2] * dm2;
        if (i + 1 < f->n) {
            double a1 = g1[i] / 2304.0;
            if (i >= 1) a1 -= l2[i - 1] * l1[i - 1] * dm1;
            l1[i] = a1 / d;
        } else {
            l1[i] = 0;
        }
        l2[i] = i + 2 < f->n ? (g2[i] / 2304.0) / d : 0;
        f->invdf[i] = 1.0 / d;
        dm2 = dm1; dm1 = d;
    }
}

static int ldl_alloc(tf_ldl *f, uint32_t n, srsw_mem *mem) {
    f->n = n;
    f->l1f = mem_alloc_array(mem, n, sizeof(double));
    f->l2f = mem_alloc_array(mem, n, sizeof(double));
    f->invdf = mem_alloc_array(mem, n, sizeof(double));
    if (!f->l1f || !f->l2f || !f->invdf) return 0;
    f->l1 = mem_alloc_array(mem, n, sizeof(int64_t));
    f->l2 = mem_alloc_array(mem, n, sizeof(int64_t));
    f->d = mem_alloc_array(mem, n, sizeof(int64_t));
    f->inv = mem_alloc_array(mem, n, sizeof(int64_t));
    return f->l1 && f->l2 && f->d && f->inv;
}

static void ldl_free(tf_ldl *f, srsw_mem *mem) {
    mem_free(mem, f->l1); mem_free(mem, f->l2); mem_free(mem, f->d); mem_free(mem, f->inv);
    mem_free(mem, f->l1f); mem_free(mem, f->l2f); mem_free(mem, f->invdf);
    f->l1 = f->l2 = f->d = f->inv = NULL;
    f->l1f = f->l2f = f->invdf = NULL;
}

static int row_is(const tf_row *r, int32_t col, int32_t w0, int32_t w1, int32_t w2) {
    return r->col == col && r->w[0] == w0 && r->w[1] == w1 && r->w[2] == w2;
}

/* The run of j where rows 2j and 2j+1 are the interior rule of eq. 18 and
 * 25 (P: 1/2 1/2 and 1/8 3/4 1/8; Q: 1/8 3/4 1/8 and -1/2 -1/2), so that
 * kernels can compute them as a filter along the line. */
static void find_interior(tf_line *t) {
    t->int_lo = t->int_hi = 0;
    uint32_t best = 0;
    for (uint32_t j = 0; 2 * j + 1 < t->m;) {
        uint32_t k = j;
        while (2 * k + 1 < t->m && k >= 2 && row_is(&t->p48[2 * k], (int32_t)k, 24, 24, 0) &&
               row_is(&t->q48[2 * k], (int32_t)k - 2, 6, 36, 6) && row_is(&t->p48[2 * k + 1], (int32_t)k, 6, 36, 6) &&
               row_is(&t->q48[2 * k + 1], (int32_t)k - 1, -24, -24, 0))
            k++;
        if (k - j > best) { best = k - j; t->int_lo = j; t->int_hi = k; }
        j = k > j ? k : j + 1;
    }
}

/* The columns of a matrix given by rows; 0 when one is longer than
 * TF_COL_MAX (not so for the rules built here). */
static int build_cols(const tf_row *rows, uint32_t m, uint32_t ncols, tf_col *cols) {
    for (uint32_t j = 0; j < ncols; j++) { cols[j].row = -1; cols[j].cnt = 0; }
    for (uint32_t i = 0; i < m; i++)
        for (int k = 0; k < 3; k++) {
            if (!rows[i].w[k]) continue;
            tf_col *c = &cols[rows[i].col + k];
            if (c->row < 0) c->row = (int32_t)i;
            c->cnt = (int32_t)i - c->row + 1;
            if (c->cnt > TF_COL_MAX) return 0;
        }
    for (uint32_t j = 0; j < ncols; j++) {
        memset(cols[j].w, 0, sizeof cols[j].w);
        if (cols[j].row < 0) cols[j].row = 0;
    }
    for (uint32_t i = 0; i < m; i++)
        for (int k = 0; k < 3; k++)
            if (rows[i].w[k]) cols[rows[i].col + k].w[(int32_t)i - cols[rows[i].col + k].row] = rows[i].w[k];
    return 1;
}

int tf_line_build(tf_line *t, uint32_t m, srsw_mem *mem) {
    memset(t, 0, sizeof *t);
    if (m < TF_MIN_LEN || m % 2 == 0) return SRSW_EINVAL;
    t->m = m; t->n = (m + 3) / 2; t->e = (m - 3) / 2;
    t->p48 = mem_alloc_array(mem, m, sizeof(tf_row));
    t->q48 = mem_alloc_array(mem, m, sizeof(tf_row));
    int64_t *g = mem_alloc_array(mem, 3 * (size_t)t->n, sizeof(int64_t));
    t->p48t = mem_alloc_array(mem, t->n, sizeof(tf_col));
    t->q48t = mem_alloc_array(mem, t->e, sizeof(tf_col));
    int ok = t->p48 && t->q48 && t->p48t && t->q48t && g && ldl_alloc(&t->fp, t->n, mem) && ldl_alloc(&t->fq, t->e, mem);
    if (ok) {
        build_p(t->p48, m, t->n);
        build_q(t->q48, m, t->e);
        ok = build_cols(t->p48, m, t->n, t->p48t) && build_cols(t->q48, m, t->e, t->q48t);
    }
    if (ok) {
        gram(t->p48, m, g, g + t->n, g + 2 * t->n);
        ldl(&t->fp, g, g + t->n, g + 2 * t->n);
        ldl_double(&t->fp, g, g + t->n, g + 2 * t->n);
        memset(g, 0, 3 * (size_t)t->n * sizeof(int64_t));
        gram(t->q48, m, g, g + t->n, g + 2 * t->n);
        ldl(&t->fq, g, g + t->n, g + 2 * t->n);
        ldl_double(&t->fq, g, g + t->n, g + 2 * t->n);
        find_interior(t);
    }
    mem_free(mem, g);
    if (!ok) { tf_line_free(t, mem); return SRSW_ENOMEM; }
    return SRSW_OK;
}

void tf_line_free(tf_line *t, srsw_mem *mem) {
    mem_free(mem, t->p48); mem_free(mem, t->q48);
    mem_free(mem, t->p48t); mem_free(mem, t->q48t);
    ldl_free(&t->fp, mem); ldl_free(&t->fq, mem);
    t->p48 = t->q48 = NULL;
    t->p48t = t->q48t = NULL;
}

void tf_cache_init(tf_cache *c, srsw_mem *mem) {
    memset(c, 0, sizeof *c);
    c->mem = mem;
    sd_cache_init(&c->rules, mem, 1);
}

void tf_cache_free(tf_cache *c) {
    for (uint32_t i = 0; i < c->count; i++) { tf_line_free(c->lines[i], c->mem); mem_free(c->mem, c->lines[i]); }
    c->count = 0;
    sd_cache_free(&c->rules);
}

const tf_line *tf_cache_get(tf_cache *c, uint32_t m) {
    for (uint32_t i = 0; i < c->count; i++)
        if (c->lines[i]->m == m) {
            /* most recently used last, so that an eviction never frees the
             * line a caller got just before (a tile's x line while it gets
             * its y line) */
            tf_line *t = c->lines[i];
            memmove(c->lines + i, c->lines + i + 1, (c->count - 1 - i) * sizeof c->lines[0]);
            c->lines[c->count - 1] = t;
            return t;
        }
    /* Tiles have at most two distinct sizes per axis and each level halves
     * them, so 64 entries are rarely exhausted (the encoder's step norms
     * add lines of their own); evict the least recently used if they are. */
    if (c->count == 64) {
        tf_line_free(c->lines[0], c->mem); mem_free(c->mem, c->lines[0]);
        memmove(c->lines, c->lines + 1, 63 * sizeof c->lines[0]);
        c->count--;
    }
    tf_line *t = mem_alloc(c->mem, sizeof *t);
    if (!t) return NULL;
    if (tf_line_build(t, m, c->mem) != SRSW_OK) { mem_free(c->mem, t); return NULL; }
    c->lines[c->count++] = t;
    return t;
}

/* ---- synthesis (normative) ------------------------------------------ */

/* floor(s / 48) for |s| < 2^46: shift the numerator positive so that the
 * division truncates like a floor, then shift back. */
#define SYN_BIAS ((int64_t)48 << 40)
static inline int32_t div48_floor(int64_t s, int32_t vmax) {
    int64_t v = (int64_t)((uint64_t)(s + SYN_BIAS) / 48u) - ((int64_t)1 << 40);
    return clamp_i32(v, -vmax, vmax);  /* reached only by corrupt data */
}

SRSW_NO_COVERAGE
void tf_synth(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x,
              size_t lanes, ptrdiff_t cstep, ptrdiff_t estep, ptrdiff_t xstep, int32_t vmax) {
    tf_synth_rows(t, 0, t->m, c, e, x, lanes, cstep, estep, xstep, vmax);
}

/* Rows i0 .. i1 - 1 of the synthesis; inline so that the single-lane
 * wrapper below is compiled for lanes = 1. */
static inline __attribute__((always_inline)) void synth_rows(const tf_line *t, uint32_t i0, uint32_t i1,
                                                             const int32_t *c, const int32_t *e, int32_t *x,
                                                             size_t lanes, ptrdiff_t cstep, ptrdiff_t estep,
                                                             ptrdiff_t xstep, int32_t vmax) {
    for (uint32_t i = i0; i < i1; i++) {
        const tf_row *p = &t->p48[i], *q = &t->q48[i];
        /* Rows have at most three nonzeros in consecutive columns; a column
         * past the band has weight zero and is pointed at column 0 of the
         * row's run instead, so that it is never read out of bounds. */
        const int32_t *c0 = c + p->col * cstep;
        const int32_t *c1 = p->w[1] ? c0 + cstep : c0, *c2 = p->w[2] ? c0 + 2 * cstep : c0;
        const int32_t *e0 = e + q->col * estep;
        const int32_t *e1 = q->w[1] ? e0 + estep : e0, *e2 = q->w[2] ? e0 + 2 * estep : e0;
        const int64_t pw0 = p->w[0], pw1 = p->w[1], pw2 = p->w[2];
        const int64_t qw0 = q->w[0], qw1 = q->w[1], qw2 = q->w[2];
        int32_t *xo = x + (ptrdiff_t)i * xstep;
        for (size_t j = 0; j < lanes; j++) {
            int64_t s = 24 + pw0 * c0[j] + pw1 * c1[j] + pw2 * c2[j] + qw0 * e0[j] + qw1 * e1[j] + qw2 * e2[j];
            xo[j] = div48_floor(s, vmax);
        }
    }
}

SRSW_NO_COVERAGE
void tf_synth_rows(const tf_line *t, uint32_t i0, uint32_t i1, const int32_t *c, const int32_t *e, int32_t *x,
                   size_t lanes, ptrdiff_t cstep, ptrdiff_t estep, ptrdiff_t xstep, int32_t vmax) {
    synth_rows(t, i0, i1, c, e, x, lanes, cstep, estep, xstep, vmax);
}

/* The kernels' end rows of a line (a dozen per line, each on its own:
 * without the loop over lanes, a row is a few multiplications). */
SRSW_NO_COVERAGE
void tf_synth_rows1(const tf_line *t, uint32_t i0, uint32_t i1, const int32_t *c, const int32_t *e, int32_t *x,
                    int32_t vmax) {
    synth_rows(t, i0, i1, c, e, x, 1, 1, 1, 1, vmax);
}

SRSW_NO_COVERAGE
void tf_from_ortho(const tf_ldl *f, int32_t *v, size_t lanes, ptrdiff_t step, int32_t vmax) {
    uint32_t n = f->n;
    for (uint32_t jj = n; jj-- > 0;) {
        int64_t l1 = jj + 1 < n ? f->l1[jj] : 0, l2 = jj + 2 < n ? f->l2[jj] : 0;
        if (!l1 && !l2) continue;
        int32_t *r = v + (ptrdiff_t)jj * step;
        const int32_t *r1 = r + step, *r2 = jj + 2 < n ? r + 2 * step : r1;
        /* clamped: only corrupt data comes near the limits */
        for (size_t k = 0; k < lanes; k++)
            r[k] = clamp_i32((int64_t)r[k] - fx_round_shift(l1 * r1[k] + l2 * r2[k], TF_FB), -vmax, vmax);
    }
}

SRSW_NO_COVERAGE
void tf_to_ortho(const tf_ldl *f, int32_t *v, size_t lanes, ptrdiff_t step) {
    uint32_t n = f->n;
    for (uint32_t jj = 0; jj < n; jj++) {
        int64_t l1 = jj + 1 < n ? f->l1[jj] : 0, l2 = jj + 2 < n ? f->l2[jj] : 0;
        if (!l1 && !l2) continue;
        int32_t *r = v + (ptrdiff_t)jj * step;
        const int32_t *r1 = r + step, *r2 = jj + 2 < n ? r + 2 * step : r1;
        for (size_t k = 0; k < lanes; k++)
            r[k] += (int32_t)fx_round_shift(l1 * r1[k] + l2 * r2[k], TF_FB);
    }
}

/* ---- analysis (encoder only; any close approximation would do) ------- */

void tf_analyze(const tf_line *t, const int32_t *x, int32_t *c, int32_t *e, double *scratch) {
    tf_analyze_lanes(t, x, 1, c, 1, e, 1, 1, scratch);
}

/* ---- analysis in single precision (encoder; reference of the kernels) ---- */

/* The encoder's analysis is in single precision: it only has to be a good
 * least-squares fit (the decoder's arithmetic is the integer synthesis),
 * and floats give the SIMD kernels twice the lanes of doubles.  Sums of
 * products are no longer exact, so their order is fixed: every sum below
 * adds its terms in increasing row order, starting from zero, as the
 * kernels of dsp/ do, and every variant gives these bits.  The relative
 * error (2^-24 of the values) is far below the quantizer's steps; lossless
 * and bounded files correct the base with a residual whatever it is. */
/* Solve (L D L^T) z = g in place for `lanes` parallel right-hand sides
 * (element j of lane k at g[j * lanes + k]). */
SRSW_NO_COVERAGE
static void ldl_solve_lanes(const tf_ldl *f, float *g, size_t lanes) {
    uint32_t n = f->n;
    for (uint32_t j = 1; j < n; j++) {
        float *r = g + (size_t)j * lanes;
        const float *r1 = r - lanes, *r2 = r - 2 * lanes;
        float a = (float)f->l1f[j - 1], b = j >= 2 ? (float)f->l2f[j - 2] : 0.0f;
        for (size_t k = 0; k < lanes; k++) {
            r[k] = r[k] - a * r1[k];
            if (j >= 2) r[k] = r[k] - b * r2[k];
        }
    }
    for (uint32_t j = 0; j < n; j++) {
        float d = (float)f->invdf[j];
        for (size_t k = 0; k < lanes; k++) g[(size_t)j * lanes + k] *= d;
    }
    for (uint32_t j = n - 1; j-- > 0;) {
        float *r = g + (size_t)j * lanes;
        const float *r1 = r + lanes, *r2 = r + 2 * lanes;
        float a = (float)f->l1f[j], b = j + 2 < n ? (float)f->l2f[j] : 0.0f;
        for (size_t k = 0; k < lanes; k++) {
            r[k] = r[k] - a * r1[k];
            if (j + 2 < n) r[k] = r[k] - b * r2[k];
        }
    }
}

static inline int32_t round_half_up(float v) { return (int32_t)floorf(v + 0.5f); }

SRSW_NO_COVERAGE
void tf_analyze_lanes(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                      ptrdiff_t es, size_t lanes, double *work) {
    float *g = (float *)(void *)work, *h = g + (size_t)t->n * lanes;
    memset(g, 0, ((size_t)t->n + t->e) * lanes * sizeof *g);
    /* g = (48 P)^T x */
    for (uint32_t i = 0; i < t->m; i++) {
        const tf_row *p = &t->p48[i];
        for (int k = 0; k < 3; k++) {
            if (!p->w[k]) continue;
            float w = (float)p->w[k], *gr = g + (size_t)(p->col + k) * lanes;
            for (size_t j = 0; j < lanes; j++) gr[j] += w * (float)x[i * xs + (ptrdiff_t)j];
        }
    }
    ldl_solve_lanes(&t->fp, g, lanes);   /* g = 48 C */
    for (uint32_t i = 0; i < t->n; i++)
        for (size_t j = 0; j < lanes; j++) {
            int32_t v = round_half_up(g[(size_t)i * lanes + j] * TF_AN_INV48);
            c[i * cs + (ptrdiff_t)j] = v;
            g[(size_t)i * lanes + j] = (float)v;
        }
    /* h = (48 Q)^T (48 x - (48 P) C) */
    for (uint32_t i = 0; i < t->m; i++) {
        const tf_row *p = &t->p48[i], *q = &t->q48[i];
        for (size_t j = 0; j < lanes; j++) {
            float r = 48.0f * (float)x[i * xs + (ptrdiff_t)j];
            for (int k = 0; k < 3; k++)
                if (p->w[k]) r -= (float)p->w[k] * g[(size_t)(p->col + k) * lanes + j];
            for (int k = 0; k < 3; k++)
                if (q->w[k]) h[(size_t)(q->col + k) * lanes + j] += (float)q->w[k] * r;
        }
    }
    ldl_solve_lanes(&t->fq, h, lanes);   /* h = 2304 E */
    for (uint32_t i = 0; i < t->e; i++)
        for (size_t j = 0; j < lanes; j++) e[i * es + (ptrdiff_t)j] = round_half_up(h[(size_t)i * lanes + j] * TF_AN_INV2304);
}
