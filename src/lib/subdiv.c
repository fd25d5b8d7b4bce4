/* subdiv.c - the rules of subdiv.h: sizes, P and Q tables, the envelope
 * LDL^T of the normal equations, synthesis and analysis of one line. */
#include <math.h>
#include "subdiv.h"
#include "transform.h"

/* ---- sizes ------------------------------------------------------------------ */

int sd_rule_valid(int rule, int closed) {
    if (rule < SD_CUBIC || rule > SD_RULE_MAX || (closed != 0 && closed != 1)) return 0;
    return !(rule == SD_DLG && !closed);   /* the paper gives DLG as a periodic rule only */
}

uint32_t sd_min_len(int rule, int closed) {
    if (rule == SD_CUBIC) return closed ? 8 : TF_MIN_LEN;
    if (rule == SD_DLG) return 8;
    return rule == SD_FABER && !closed ? 5 : 6;
}

/* Fine lengths are odd for the open cubic (2n - 3) and Faber (2n - 1)
 * rules, even (2n) for the others. */
static int wants_odd(int rule, int closed) { return !closed && (rule == SD_CUBIC || rule == SD_FABER); }

uint32_t sd_fit_len(int rule, int closed, uint32_t m) {
    return (uint32_t)((m & 1u) == (uint32_t)wants_odd(rule, closed) ? m : m + 1);
}

static int splits(int rule, int closed, uint32_t m) { return m >= sd_min_len(rule, closed); }

uint32_t sd_coarse_len(int rule, int closed, uint32_t m) {
    if (!splits(rule, closed, m)) return m;
    uint32_t f = sd_fit_len(rule, closed, m);
    if (closed) return f / 2;
    return rule == SD_CUBIC ? (f + 3) / 2 : rule == SD_FABER ? (f + 1) / 2 : f / 2;
}

uint32_t sd_detail_len(int rule, int closed, uint32_t m) {
    return splits(rule, closed, m) ? sd_fit_len(rule, closed, m) - sd_coarse_len(rule, closed, m) : 0;
}

uint32_t sd_axis_len(int rule, int closed, uint32_t m, uint32_t levels) {
    for (uint32_t l = 0; l < levels; l++) m = sd_coarse_len(rule, closed, m);
    return m;
}

/* ---- tables ------------------------------------------------------------------- */

static void row_put(int32_t *cols, int32_t *ws, uint8_t *cnt, int32_t col, int32_t w) {
    for (uint8_t i = 0; i < *cnt; i++)
        if (cols[i] == col) { ws[i] += w; return; }
    if (*cnt < SD_MAX_W) { cols[*cnt] = col; ws[*cnt] = w; (*cnt)++; }
}

/* Add column `col` of den*P (q = 0) or den*Q (q = 1): weights w[0..len-1]
 * at rows start, start+1, ...; wrapped modulo m for closed rules, cut at the
 * ends for open ones. */
static void put_column(sd_line *t, int q, int32_t col, int64_t start, const int32_t *w, int len) {
    for (int i = 0; i < len; i++) {
        if (!w[i]) continue;
        int64_t r = start + i;
        if (t->closed) r = ((r % t->m) + t->m) % t->m;
        else if (r < 0 || r >= t->m) continue;
        sd_row *row = &t->rows[r];
        if (q) row_put(row->qc, row->qw, &row->nq, col, w[i]);
        else row_put(row->pc, row->pw, &row->np, col, w[i]);
    }
}

/* The open cubic rule: the tables of transform.c (eq. 18, 25), already x48. */
static int build_cubic_open(sd_line *t, srsw_mem *mem) {
    tf_line tl;
    int rc = tf_line_build(&tl, t->m, mem);
    if (rc) return rc;
    for (uint32_t r = 0; r < t->m; r++)
        for (int k = 0; k < 3; k++) {
            sd_row *row = &t->rows[r];
            if (tl.p48[r].w[k]) row_put(row->pc, row->pw, &row->np, tl.p48[r].col + k, tl.p48[r].w[k]);
            if (tl.q48[r].w[k]) row_put(row->qc, row->qw, &row->nq, tl.q48[r].col + k, tl.q48[r].w[k]);
        }
    tf_line_free(&tl, mem);
    return SRSW_OK;
}

/* Standard column of each rule: den*P column j starts at row 2j + p_off,
 * den*Q column k at 2k + q_off (section 6: Q's column is P's reversed with
 * alternating signs, shifted to overlap every P column in an even number
 * of rows). */
typedef struct rule_cols { int32_t den; int p_off, q_off, plen, qlen; int32_t pw[7], qw[7]; } rule_cols;

static const rule_cols *standard_cols(int rule, int closed) {
    static const rule_cols cubic = {8, -4, -3, 5, 5, {1, 4, 6, 4, 1}, {1, -4, 6, -4, 1}};
    static const rule_cols chaikin_c = {3, -2, -2, 4, 4, {1, 2, 2, 1}, {1, -2, 2, -1}};
    static const rule_cols chaikin_o = {3, -1, -1, 4, 4, {1, 2, 2, 1}, {1, -2, 2, -1}};
    static const rule_cols faber = {2, -1, 0, 3, 3, {1, 2, 1}, {1, -2, 1}};
    static const rule_cols dlg = {80, -5, -4, 7, 7, {-5, 0, 45, 80, 45, 0, -5}, {-4, 0, 36, -64, 36, 0, -4}};
    switch (rule) {
    case SD_CUBIC: return &cubic;
    case SD_CHAIKIN: return closed ? &chaikin_c : &chaikin_o;
    case SD_FABER: return &faber;
    default: return &dlg;
    }
}

static void build_columns(sd_line *t) {
    const rule_cols *rc = standard_cols(t->rule, t->closed);
    t->den = rc->den;
    /* open Chaikin (eq. 34, 36): end columns of their own */
    static const int32_t ch_p0[3] = {3, 2, 1}, ch_pn[3] = {1, 2, 3}, ch_q[3] = {1, -2, 1};
    int chaikin_open = t->rule == SD_CHAIKIN && !t->closed;
    for (uint32_t j = 0; j < t->n; j++) {
        if (chaikin_open && j == 0) put_column(t, 0, 0, 0, ch_p0, 3);
        else if (chaikin_open && j == t->n - 1) put_column(t, 0, (int32_t)j, (int64_t)t->m - 3, ch_pn, 3);
        else put_column(t, 0, (int32_t)j, 2 * (int64_t)j + rc->p_off, rc->pw, rc->plen);
    }
    for (uint32_t k = 0; k < t->e; k++) {
        if (chaikin_open && k == 0) put_column(t, 1, 0, 0, ch_q, 3);
        else if (chaikin_open && k == t->e - 1) put_column(t, 1, (int32_t)k, (int64_t)t->m - 3, ch_q, 3);
        else put_column(t, 1, (int32_t)k, 2 * (int64_t)k + rc->q_off, rc->qw, rc->qlen);
    }
}

/* ---- envelope LDL^T ------------------------------------------------------------ */

static void ldl_free(sd_ldl *f, srsw_mem *mem) {
    mem_free(mem, f->first); mem_free(mem, f->off); mem_free(mem, f->l); mem_free(mem, f->d);
    mem_free(mem, f->li);
    memset(f, 0, sizeof *f);
}

/* The envelope of the Gram matrix of den*P (q = 0) or den*Q (q = 1):
 * first[i] is the smallest column that shares a row with column i. */
static int ldl_structure(sd_ldl *f, const sd_line *t, int q, srsw_mem *mem) {
    uint32_t n = q ? t->e : t->n;
    memset(f, 0, sizeof *f);
    f->n = n;
    f->first = mem_alloc_array(mem, n ? n : 1, sizeof *f->first);
    f->off = mem_alloc_array(mem, (size_t)n + 1, sizeof *f->off);
    if (!f->first || !f->off) return SRSW_ENOMEM;
    for (uint32_t i = 0; i < n; i++) f->first[i] = i;
    for (uint32_t r = 0; r < t->m; r++) {
        const sd_row *row = &t->rows[r];
        int cnt = q ? row->nq : row->np;
        const int32_t *cols = q ? row->qc : row->pc;
        for (int a = 0; a < cnt; a++)
            for (int b = 0; b < cnt; b++) {
                uint32_t i = (uint32_t)cols[a], j = (uint32_t)cols[b];
                if (j < f->first[i]) f->first[i] = j;
            }
    }
    for (uint32_t i = 0; i < n; i++) f->off[i + 1] = f->off[i] + (i - f->first[i]);
    return SRSW_OK;
}

/* The exact integer Gram matrix: strict lower part in the envelope layout
 * (g), diagonal gd. */
static void gram_int(const sd_ldl *f, const sd_line *t, int q, int64_t *g, int64_t *gd) {
    for (uint32_t r = 0; r < t->m; r++) {
        const sd_row *row = &t->rows[r];
        int cnt = q ? row->nq : row->np;
        const int32_t *cols = q ? row->qc : row->pc, *ws = q ? row->qw : row->pw;
        for (int a = 0; a < cnt; a++)
            for (int b = 0; b < cnt; b++) {
                uint32_t i = (uint32_t)cols[a], j = (uint32_t)cols[b];
                int64_t v = (int64_t)ws[a] * ws[b];
                if (i == j) gd[i] += v;
                else if (j < i) g[f->off[i] + (j - f->first[i])] += v;
            }
    }
}

/* Double factor (encoder) of the Gram matrix in place (l = g, d = gd). */
static void factor_double(sd_ldl *f) {
    for (uint32_t i = 0; i < f->n; i++) {
        double *li = f->l + f->off[i];
        for (uint32_t j = f->first[i]; j < i; j++) {
            const double *lj = f->l + f->off[j];
            uint32_t k0 = f->first[i] > f->first[j] ? f->first[i] : f->first[j];
            double s = li[j - f->first[i]];
            for (uint32_t k = k0; k < j; k++) s -= li[k - f->first[i]] * f->d[k] * lj[k - f->first[j]];
            li[j - f->first[i]] = s / f->d[j];
        }
        double d = f->d[i];
        for (uint32_t k = f->first[i]; k < i; k++) d -= li[k - f->first[i]] * li[k - f->first[i]] * f->d[k];
        f->d[i] = d;
    }
}

static inline int64_t sfmul(int64_t a, int64_t b) { return fx_floor_shift(a * b, SD_FB); }

/* Integer factor (normative, spec 17.4) of the Gram matrix over den^2:
 * entries a = floor(G 2^SD_FB / den^2), then the envelope LDL^T with every
 * product and quotient floored; a pivot below 1 counts as 1.  g is
 * overwritten by the factor's entries, gd by the pivots. */
static void factor_int(sd_ldl *f, int64_t *g, int64_t *gd, int32_t den) {
    const int64_t den2 = (int64_t)den * den;
    for (size_t i = 0; i < f->off[f->n]; i++) g[i] = fx_floor_div(g[i] * ((int64_t)1 << SD_FB), den2);
    for (uint32_t i = 0; i < f->n; i++) gd[i] = fx_floor_div(gd[i] * ((int64_t)1 << SD_FB), den2);
    for (uint32_t i = 0; i < f->n; i++) {
        int64_t *li = g + f->off[i];
        for (uint32_t j = f->first[i]; j < i; j++) {
            const int64_t *lj = g + f->off[j];
            uint32_t k0 = f->first[i] > f->first[j] ? f->first[i] : f->first[j];
            int64_t s = li[j - f->first[i]];
            for (uint32_t k = k0; k < j; k++) s -= sfmul(sfmul(li[k - f->first[i]], lj[k - f->first[j]]), gd[k]);
            li[j - f->first[i]] = fx_floor_div(s * ((int64_t)1 << SD_FB), gd[j]);
        }
        int64_t d = gd[i];
        for (uint32_t k = f->first[i]; k < i; k++) d -= sfmul(sfmul(li[k - f->first[i]], li[k - f->first[i]]), gd[k]);
        gd[i] = d < 1 ? 1 : d;
    }
}

/* The integer factor of den*P (q = 0) or den*Q (q = 1), and the double
 * one when `dbl`. */
static int ldl_build(sd_ldl *f, const sd_line *t, int q, int dbl, srsw_mem *mem) {
    int rc = ldl_structure(f, t, q, mem);
    const size_t nl = f->off[f->n] ? f->off[f->n] : 1, nd = f->n ? f->n : 1;
    int64_t *g = rc ? NULL : mem_alloc_array(mem, nl, sizeof *g);
    int64_t *gd = g ? mem_alloc_array(mem, nd, sizeof *gd) : NULL;
    if (!rc && !gd) rc = SRSW_ENOMEM;
    if (!rc) {
        memset(g, 0, nl * sizeof *g);
        memset(gd, 0, nd * sizeof *gd);
        gram_int(f, t, q, g, gd);
    }
    if (!rc && dbl) {
        f->l = mem_alloc_array(mem, nl, sizeof *f->l);
        f->d = mem_alloc_array(mem, nd, sizeof *f->d);
        if (!f->l || !f->d) rc = SRSW_ENOMEM;
        for (size_t i = 0; !rc && i < f->off[f->n]; i++) f->l[i] = (double)g[i];
        for (uint32_t i = 0; !rc && i < f->n; i++) f->d[i] = (double)gd[i];
        if (!rc) factor_double(f);
    }
    if (!rc) {
        factor_int(f, g, gd, t->den);
        f->li = g;
        g = NULL;
    }
    mem_free(mem, g);
    mem_free(mem, gd);
    if (rc) ldl_free(f, mem);
    return rc;
}

/* z = (L D L^T)^{-1} z in place. */
static void ldl_solve(const sd_ldl *f, double *z) {
    for (uint32_t i = 0; i < f->n; i++) {
        const double *li = f->l + f->off[i];
        double s = z[i];
        for (uint32_t k = f->first[i]; k < i; k++) s -= li[k - f->first[i]] * z[k];
        z[i] = s;
    }
    for (uint32_t i = 0; i < f->n; i++) z[i] /= f->d[i];
    for (uint32_t i = f->n; i-- > 0;) {
        const double *li = f->l + f->off[i];
        for (uint32_t k = f->first[i]; k < i; k++) z[k] -= li[k - f->first[i]] * z[i];
    }
}

/* ---- lines ------------------------------------------------------------------- */

int sd_line_build(sd_line *t, int rule, int closed, uint32_t m, int factors, srsw_mem *mem) {
    memset(t, 0, sizeof *t);
    if (!sd_rule_valid(rule, closed) || m < sd_min_len(rule, closed) || sd_fit_len(rule, closed, m) != m)
        return SRSW_EINVAL;
    t->rule = rule; t->closed = closed; t->m = m;
    t->n = sd_coarse_len(rule, closed, m);
    t->e = m - t->n;
    t->rows = mem_alloc_array(mem, m, sizeof *t->rows);
    if (!t->rows) return SRSW_ENOMEM;
    int rc = SRSW_OK;
    if (rule == SD_CUBIC && !closed) { t->den = 48; rc = build_cubic_open(t, mem); }
    else build_columns(t);
    if (!rc) rc = ldl_build(&t->fp, t, 0, factors, mem);
    if (!rc) rc = ldl_build(&t->fq, t, 1, factors, mem);
    if (rc) sd_line_free(t, mem);
    return rc;
}

void sd_line_free(sd_line *t, srsw_mem *mem) {
    mem_free(mem, t->rows);
    ldl_free(&t->fp, mem);
    ldl_free(&t->fq, mem);
    t->rows = NULL;
}

static inline int64_t clamp_v(int64_t v) { return v < -SD_VMAX ? -SD_VMAX : v > SD_VMAX ? SD_VMAX : v; }

SRSW_NO_COVERAGE
void sd_synth(const sd_line *t, const int64_t *c, const int64_t *e, int64_t *x) {
    const int64_t half = t->den / 2;
    for (uint32_t i = 0; i < t->m; i++) {
        const sd_row *r = &t->rows[i];
        int64_t s = half;
        for (int k = 0; k < r->np; k++) s += (int64_t)r->pw[k] * c[r->pc[k]];
        if (e)
            for (int k = 0; k < r->nq; k++) s += (int64_t)r->qw[k] * e[r->qc[k]];
        x[i] = clamp_v(fx_floor_div(s, t->den));
    }
}

static inline int64_t round_half_up64(double v) { return (int64_t)floor(v + 0.5); }

SRSW_NO_COVERAGE
void sd_analyze(const sd_line *t, const int64_t *x, int64_t *c, int64_t *e, double *work) {
    double *g = work, *h = work + t->n, *r = work + t->n + t->e;
    const double den = t->den;
    memset(work, 0, ((size_t)t->m + t->n + t->e) * sizeof *work);
    /* g = den (den P)^T x: then (den P)^T (den P) C = g */
    for (uint32_t i = 0; i < t->m; i++) {
        const sd_row *row = &t->rows[i];
        for (int k = 0; k < row->np; k++) g[row->pc[k]] += den * row->pw[k] * (double)x[i];
    }
    ldl_solve(&t->fp, g);
    for (uint32_t j = 0; j < t->n; j++) c[j] = round_half_up64(g[j]);
    /* r = den x - (den P) C, h = (den Q)^T r: then (den Q)^T (den Q) E = h */
    for (uint32_t i = 0; i < t->m; i++) {
        const sd_row *row = &t->rows[i];
        double v = den * (double)x[i];
        for (int k = 0; k < row->np; k++) v -= (double)row->pw[k] * (double)c[row->pc[k]];
        r[i] = v;
        for (int k = 0; k < row->nq; k++) h[row->qc[k]] += row->qw[k] * v;
    }
    ldl_solve(&t->fq, h);
    for (uint32_t k = 0; k < t->e; k++) e[k] = round_half_up64(h[k]);
}

static inline int64_t clamp_o(int64_t v) { return v < -SD_OVMAX ? -SD_OVMAX : v > SD_OVMAX ? SD_OVMAX : v; }
static inline int64_t round_fb(int64_t a) { return fx_floor_shift(a + ((int64_t)1 << (SD_FB - 1)), SD_FB); }

/* acc[k] = sum over rows i > k of L[i][k] v[i], all v as given. */
void sd_to_ortho(const sd_ldl *f, int64_t *v, int64_t *acc) {
    memset(acc, 0, f->n * sizeof *acc);
    for (uint32_t i = 0; i < f->n; i++) {
        const int64_t *li = f->li + f->off[i], vi = clamp_o(v[i]);
        for (uint32_t k = f->first[i]; k < i; k++) acc[k] += li[k - f->first[i]] * vi;
    }
    for (uint32_t k = 0; k < f->n; k++) v[k] = clamp_o(v[k]) + round_fb(acc[k]);
}

/* From the last entry down: v[i] is final once every row below has added
 * its L[r][i] v[r] to acc[i]. */
void sd_from_ortho(const sd_ldl *f, int64_t *v, int64_t *acc) {
    memset(acc, 0, f->n * sizeof *acc);
    for (uint32_t i = f->n; i-- > 0;) {
        const int64_t *li = f->li + f->off[i];
        const int64_t vi = clamp_o(clamp_o(v[i]) - round_fb(acc[i]));
        v[i] = vi;
        for (uint32_t k = f->first[i]; k < i; k++) acc[k] += li[k - f->first[i]] * vi;
    }
}

/* ---- cache ------------------------------------------------------------------ */

void sd_cache_init(sd_cache *c, srsw_mem *mem, int factors) {
    memset(c, 0, sizeof *c);
    c->mem = mem;
    c->factors = factors;
}

void sd_cache_free(sd_cache *c) {
    for (uint32_t i = 0; i < c->count; i++) { sd_line_free(c->line[i], c->mem); mem_free(c->mem, c->line[i]); }
    c->count = 0;
}

const sd_line *sd_cache_get(sd_cache *c, int rule, int closed, uint32_t m) {
    for (uint32_t i = 0; i < c->count; i++)
        if (c->line[i]->m == m && c->line[i]->rule == rule && c->line[i]->closed == closed) {
            /* most recently used last: the eviction below never frees a
             * line its caller still holds from the previous call (a tile
             * holds its x line while it gets its y line) */
            sd_line *t = c->line[i];
            memmove(c->line + i, c->line + i + 1, (c->count - 1 - i) * sizeof c->line[0]);
            c->line[c->count - 1] = t;
            return t;
        }
    /* pieces have at most a few lengths (tiles and the last one; contours
     * differ), so evicting the least recently used is rare */
    if (c->count == 64) {
        sd_line_free(c->line[0], c->mem); mem_free(c->mem, c->line[0]);
        memmove(c->line, c->line + 1, 63 * sizeof c->line[0]);
        c->count--;
    }
    sd_line *t = mem_alloc(c->mem, sizeof *t);
    if (!t) return NULL;
    if (sd_line_build(t, rule, closed, m, c->factors, c->mem)) { mem_free(c->mem, t); return NULL; }
    c->line[c->count++] = t;
    return t;
}

