/* bandcode.c - coefficient context modelling (normative for decoding). */
#include <math.h>
#include "bandcode.h"
#include "quant.h"

void bc_ctx_init(bc_ctx *c, int version) { rc_prob_init((rc_prob *)c, sizeof *c / sizeof(rc_prob), version); }

static inline uint32_t mag_clip(int32_t v) { uint32_t a = (uint32_t)iabs32(v); return a > 15 ? 15 : a; }

/* Bucket of the weighted neighbourhood magnitude s (0..10*15). */
static inline int zbucket(uint32_t s) {
    static const uint8_t tab[24] = {0, 1, 2, 3, 4, 5, 5, 6, 6, 6, 7, 7, 7, 7, 7,
                                    8, 8, 8, 8, 8, 8, 8, 8, 9};
    return s < 24 ? tab[s] : 9;
}

typedef struct nbhd { int zctx, egctx, sctx; } nbhd;

/* Context of position (x, y) from already coded values of the band q. */
static inline nbhd context(const int32_t *q, uint32_t w, uint32_t x, uint32_t y,
                           const bc_parent *par) {
    const int32_t *row = q + (size_t)y * w;
    int32_t W = x > 0 ? row[x - 1] : 0, WW = x > 1 ? row[x - 2] : 0;
    int32_t N = 0, NW = 0, NE = 0, NN = 0;
    if (y > 0) {
        const int32_t *up = row - w;
        N = up[x]; NW = x > 0 ? up[x - 1] : 0; NE = x + 1 < w ? up[x + 1] : 0;
        if (y > 1) NN = up[(ptrdiff_t)x - (ptrdiff_t)w];
    }
    uint32_t p = 0;
    if (par && par->data) {
        uint32_t py = y >> par->shift, px = x >> par->shift;
        if (py >= par->h) py = par->h - 1;
        if (px >= par->w) px = par->w - 1;
        const int32_t *pr = par->data + (size_t)py * par->w;
        p = 2 * mag_clip(pr[px]);
        if (px > 0) p += mag_clip(pr[px - 1]);
        if (px + 1 < par->w) p += mag_clip(pr[px + 1]);
        if (py > 0) p += mag_clip(pr[(ptrdiff_t)px - (ptrdiff_t)par->w]);
        if (py + 1 < par->h) p += mag_clip(pr[px + par->w]);
    }
    uint32_t s = 2 * mag_clip(W) + 2 * mag_clip(N) + mag_clip(NW) + mag_clip(NE) +
                 mag_clip(WW) + mag_clip(NN);
    int zb = zbucket(s);
    int pb = p == 0 ? 0 : p <= 3 ? 1 : 2;
    nbhd r;
    r.zctx = zb * 3 + pb;
    r.egctx = (zb + pb) / 3; if (r.egctx >= BC_EGCTX) r.egctx = BC_EGCTX - 1;
    r.sctx = 3 * ((W > 0) - (W < 0) + 1) + ((N > 0) - (N < 0) + 1);
    return r;
}

/* A value known to be nonzero: sign, magnitude (inline, as the decoder's
 * dec_nonzero; the Exp-Golomb remainder of values of 3 and more out of
 * line). */
RC_INLINE void enc_nonzero(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v);

RC_INLINE void enc_value(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v) {
    rc_enc_bit(e, &c->k[cls].zero[n.zctx], v != 0);
    if (v) enc_nonzero(e, c, cls, n, v);
}

/* The magnitude a >= 3 of a value after its gt2 decision. */
static __attribute__((noinline)) void enc_magnitude_eg(rc_enc *e, bc_class *k, int egctx, uint32_t a) {
    uint32_t r = a - 3 + 1;            /* >= 1; Exp-Golomb of r */
    int len = 31 - __builtin_clz(r);
    for (int i = 0; i < len; i++) rc_enc_bit(e, &k->eg[egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1);
    if (len < BC_MAXK) rc_enc_bit(e, &k->eg[egctx][len < BC_EGLEN ? len : BC_EGLEN - 1], 0);
    if (len > 0) {
        rc_enc_bit(e, &k->mant[len], (r >> (len - 1)) & 1);
        if (len > 1) rc_enc_bypass(e, r & ((1u << (len - 1)) - 1), len - 1);
    }
}

RC_INLINE void enc_nonzero(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v) {
    rc_enc_bit(e, &c->k[cls].sign[n.sctx], v < 0);
    uint32_t a = (uint32_t)iabs32(v);
    rc_enc_bit(e, &c->k[cls].gt1[n.zctx], a > 1);
    if (a == 1) return;
    rc_enc_bit(e, &c->k[cls].gt2[n.zctx], a > 2);
    if (a == 2) return;
    rc_enc t = *e;   /* out of line on a copy: e's address is not taken */
    enc_magnitude_eg(&t, &c->k[cls], n.egctx, a);
    rc_enc_take(e, &t);
}

/* A value known to be nonzero: sign, magnitude.  Inline, with the
 * coder's state in the caller's registers; the Exp-Golomb remainder of
 * values of 3 and more is out of line, on a copy of the
 * state, so that the caller's state never has its address taken. */
static inline __attribute__((always_inline)) int32_t dec_nonzero(rc_dec *d, bc_ctx *c, int cls, nbhd n);

static int dec_value(rc_dec *d, bc_ctx *c, int cls, nbhd n, int32_t *out) {
    *out = rc_dec_bit(d, &c->k[cls].zero[n.zctx]) ? dec_nonzero(d, c, cls, n) : 0;
    return 0;
}

/* The magnitude a >= 3 of a value after its gt2 decision. */
static __attribute__((noinline)) uint32_t dec_magnitude_eg(rc_dec *d, bc_class *k, int egctx) {
    int e = 0;
    while (e < BC_MAXK && rc_dec_bit(d, &k->eg[egctx][e < BC_EGLEN ? e : BC_EGLEN - 1])) e++;
    uint32_t r = 1;
    if (e > 0) {
        r = (r << 1) | (uint32_t)rc_dec_bit(d, &k->mant[e]);
        if (e > 1) r = (r << (e - 1)) | rc_dec_bypass(d, e - 1);
    }
    return r - 1 + 3;
}

static inline __attribute__((always_inline)) int32_t dec_nonzero(rc_dec *d, bc_ctx *c, int cls, nbhd n) {
    int neg = rc_dec_bit(d, &c->k[cls].sign[n.sctx]);
    uint32_t a = 1;
    if (rc_dec_bit(d, &c->k[cls].gt1[n.zctx])) {
        a = 2;
        if (rc_dec_bit(d, &c->k[cls].gt2[n.zctx])) {
            rc_dec t = *d;
            a = dec_magnitude_eg(&t, &c->k[cls], n.egctx);
            *d = t;
        }
    }
    return neg ? -(int32_t)a : (int32_t)a;
}

/* ---- encoder-side rate estimates ---------------------------------------- */

/* log2(q) for an integer q in 1 .. 65536: the exponent from the leading
 * bit, and for the mantissa m in [1, 2) ln m = 2 atanh(s), s = (m-1)/(m+1)
 * < 1/3, by four terms of its series (error below 1e-5 bit: far finer than
 * the rate-distortion choices need, and much cheaper than log2()). */
static inline double log2_u16(uint32_t q) {
    int ex = 31 - __builtin_clz(q);
    double m = (double)q / (double)(1u << ex);
    double s = (m - 1.0) / (m + 1.0), s2 = s * s;
    double ln = 2.0 * s * (1.0 + s2 * (1.0 / 3 + s2 * (1.0 / 5 + s2 * (1.0 / 7))));
    return ex + ln * 1.4426950408889634;
}

void bc_cost_table(float tab[BC_COST_TAB]) {
    for (uint32_t i = 0; i < BC_COST_TAB; i++) tab[i] = (float)(16.0 - log2_u16(16 * i + 8));
}

/* Cost in bits of coding `bit` with probability state p (no update), from
 * the table of bc_cost_table (probabilities in steps of 16/65536). */
static inline double bit_cost(const rc_prob *p, int bit, const float *tab) {
    uint32_t q = prob0(p);
    return tab[(bit ? 65536 - q : q) >> 4];
}

static double value_cost(const bc_ctx *c, int cls, nbhd n, int32_t v, const float *tab) {
    double b = bit_cost(&c->k[cls].zero[n.zctx], v != 0, tab);
    if (!v) return b;
    b += bit_cost(&c->k[cls].sign[n.sctx], v < 0, tab);
    uint32_t a = (uint32_t)iabs32(v);
    b += bit_cost(&c->k[cls].gt1[n.zctx], a > 1, tab);
    if (a == 1) return b;
    b += bit_cost(&c->k[cls].gt2[n.zctx], a > 2, tab);
    if (a == 2) return b;
    uint32_t r = a - 2;
    int k = 31 - __builtin_clz(r);
    for (int i = 0; i < k; i++) b += bit_cost(&c->k[cls].eg[n.egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1, tab);
    if (k < BC_MAXK) b += bit_cost(&c->k[cls].eg[n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1], 0, tab);
    return b + (k > 0 ? k : 0);
}

void bc_encode_band_rdo(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                        const bc_parent *parent, const bc_rdo *rdo) {
    const double unit = (double)rdo->step / 256.0;   /* step in TF_FRAC units */
    const double off = rdo->rho / 64.0, theta = rdo->theta64 / 64.0;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            int32_t *v = &q[(size_t)y * w + x];
            nbhd n = context(q, w, x, y, parent);
            double a = fabs((double)*v) / unit;
            int32_t k = (int32_t)(a + theta);
            if (k > Q_MAX_MAG) k = Q_MAX_MAG;
            int32_t best = k;
            if (k > 0) {
                double best_j = 1e300;
                for (int32_t cand = k; cand >= k - 1 && cand >= 0; cand--) {
                    double r = cand ? cand + off : 0.0, d = (a - r) * (a - r);
                    double j = d + rdo->lambda * value_cost(c, cls, n, cand, rdo->cost);
                    if (j < best_j) { best_j = j; best = cand; }
                }
            }
            *v = *v < 0 ? -best : best;
            enc_value(e, c, cls, n, *v);
        }
}

void bc_encode_band(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w,
                    uint32_t h, const bc_parent *parent) {
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            enc_value(e, c, cls, context(q, w, x, y, parent), q[(size_t)y * w + x]);
}

int bc_decode_band(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                   const bc_parent *parent) {
    for (uint32_t y = 0; y < h; y++) {
        for (uint32_t x = 0; x < w; x++)
            dec_value(d, c, cls, context(q, w, x, y, parent), &q[(size_t)y * w + x]);
        if (rc_dec_overrun(d)) return SRSW_ECORRUPT;
    }
    return SRSW_OK;
}

/* MED (LOCO-I) predictor from the reconstructed W, N, NW. */
static inline int32_t med(const int32_t *q, uint32_t w, uint32_t x, uint32_t y) {
    if (y == 0) return x > 0 ? q[x - 1] : 0;
    const int32_t *row = q + (size_t)y * w;
    int32_t N = row[(ptrdiff_t)x - (ptrdiff_t)w];
    if (x == 0) return N;
    int32_t W = row[x - 1], NW = row[(ptrdiff_t)x - 1 - (ptrdiff_t)w];
    int32_t mx = W > N ? W : N, mn = W > N ? N : W;
    if (NW >= mx) return mn;
    if (NW <= mn) return mx;
    return W + N - NW;
}

static void ll_predict(const int32_t *q, uint32_t w, uint32_t h, int32_t *res);

void bc_encode_ll(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w, uint32_t h,
                  int32_t *res) {
    ll_predict(q, w, h, res);
    bc_encode_band(e, c, cls, res, w, h, NULL);
}

/* All residuals are decoded first (their contexts are other residuals),
 * then turned into values in raster order, where MED only reads positions
 * that are already values. */
static int ll_unpredict(int32_t *q, uint32_t w, uint32_t h);

int bc_decode_ll(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h) {
    int rc = bc_decode_band(d, c, cls, q, w, h, NULL);
    return rc ? rc : ll_unpredict(q, w, h);
}

int bc2_decode_ll(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h, bc_work *wk) {
    int rc = bc2_decode_band(d, c, cls, q, w, h, NULL, wk);
    return rc ? rc : ll_unpredict(q, w, h);
}

static void ll_predict(const int32_t *q, uint32_t w, uint32_t h, int32_t *res) {
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            res[(size_t)y * w + x] = q[(size_t)y * w + x] - med(q, w, x, y);
}

int bc2_encode_ll(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w, uint32_t h, int32_t *res,
                  bc_work *wk) {
    ll_predict(q, w, h, res);
    return bc2_encode_band(e, c, cls, res, w, h, NULL, NULL, wk);
}

static int ll_unpredict(int32_t *q, uint32_t w, uint32_t h) {
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            int64_t v = (int64_t)q[(size_t)y * w + x] + med(q, w, x, y);
            if (v > INT32_MAX / 2 || v < -(INT32_MAX / 2)) return SRSW_ECORRUPT;
            q[(size_t)y * w + x] = (int32_t)v;
        }
    return SRSW_OK;
}

/* ---- format version 2: padded planes and zero groups ----------------------
 *
 * The same values, binarization and contexts as above, with one addition:
 * at a position x = 0 mod BC_GROUP of a row, where the group x .. x+7 lies
 * in the band and every causal neighbour that the eight positions' contexts
 * would read is zero ("quiet": W, WW, and the rows above over x-1 .. x+8
 * and x .. x+7), one decision says whether the whole group is zero (its
 * context: the OR of the eight positions' parent buckets, 0..3).  If it
 * is, the eight values are zero and cost nothing more; if not, the
 * position k of its first nonzero value follows (three decisions, most
 * significant bit first, on the nodes of a binary tree), then that value's
 * sign and magnitude (it needs no zero decision), then the values after it
 * one by one as usual.  At about 1 bit per sample most of a fine
 * band is such groups: one decision instead of eight, and no context to
 * form.
 *
 * How it is computed (not normative: any order giving the same contexts
 * will do).  Each position's neighbourhood sum is A + 2|W| + |WW|, with
 * the "above" sum A = 2|N| + |NW| + |NE| + |NN| (values clipped to +-15,
 * +-127 in a wide band) and |W|, |WW| carried in registers along the row.
 * The above sums are not gathered: a nonzero value adds its share to the
 * sums of the two rows below it when it is coded (three rolling rows of
 * sums), so that zeros, most of a band, cost nothing there.  A group is
 * quiet when W, WW and its eight above sums are zero.  The signs of W and N
 * come from two rolling rows of clipped values.  The loops are compiled
 * once for each kind of band (parent or not, luma or not, wide or not), so
 * that the per-position work has no tests of the band's kind. */

/* The band's rolling rows, reused from band to band. */
typedef struct bc2_plane {
    uint16_t *sums;   /* 3 rows of SS = w + BC_GROUP + 2: above sums, x = 0 at index 1 */
    int8_t *vals;     /* 2 rows of S = w + 4: clipped values, x = 0 at index 2 */
    size_t S, SS;
} bc2_plane;

static int bc2_plane_make(bc_work *wk, uint32_t w, bc2_plane *pl) {
    pl->S = (size_t)w + 4;
    pl->SS = (size_t)w + BC_GROUP + 2;
    size_t sums = 3 * pl->SS * sizeof(uint16_t), vals = 2 * pl->S;
    /* the sums first, so that they stay aligned */
    uint8_t *m = mem_reuse_get(wk->mem, &wk->plane, sums + vals);
    if (!m) return SRSW_ENOMEM;
    memset(m, 0, sums + vals);
    pl->sums = (uint16_t *)(void *)m;
    pl->vals = (int8_t *)(m + sums);
    return SRSW_OK;
}

static inline uint32_t abs8(int8_t v) { return (uint32_t)(v < 0 ? -v : v); }
static inline int sgn8(int8_t v) { return (v > 0) - (v < 0); }

/* The rows of one row of the band. */
typedef struct bc2_rows {
    int8_t *cur;            /* row y's values, x = 0 at cur[0] (cur[-2], cur[-1], cur[w], cur[w+1] zero) */
    const int8_t *up;       /* row y - 1's (zeros above the band) */
    const uint16_t *above;  /* above sums of row y */
    uint16_t *next, *next2; /* sums of rows y + 1 and y + 2 (index -1 .. w valid) */
} bc2_rows;

/* Row y: its values cleared, the sums of row y + 2 cleared. */
static bc2_rows bc2_row(bc2_plane *pl, uint32_t y) {
    bc2_rows r;
    r.cur = pl->vals + 2 + (size_t)(y & 1) * pl->S;
    r.up = pl->vals + 2 + (size_t)(~y & 1) * pl->S;
    memset(r.cur - 2, 0, pl->S);
    uint16_t *s0 = pl->sums + 1;
    r.above = s0 + (size_t)(y % 3) * pl->SS;
    r.next = s0 + (size_t)((y + 1) % 3) * pl->SS;
    r.next2 = s0 + (size_t)((y + 2) % 3) * pl->SS;
    memset(r.next2 - 1, 0, pl->SS * sizeof *r.next2);
    return r;
}

/* A value of clipped magnitude m at x: its share of the sums below. */
static inline void bc2_spread(const bc2_rows *r, uint32_t x, uint32_t m) {
    r->next[(ptrdiff_t)x - 1] = (uint16_t)(r->next[(ptrdiff_t)x - 1] + m);
    r->next[x] = (uint16_t)(r->next[x] + 2 * m);
    r->next[x + 1] = (uint16_t)(r->next[x + 1] + m);
    r->next2[x] = (uint16_t)(r->next2[x] + m);
}

/* Parent buckets at the child's resolution, rows of (w >> 1) + 2, so that
 * the bucket of child (x, y) is pmap[min(y >> 1, ph - 1)][x >> 1]. */
typedef struct bc2_parent {
    const uint8_t *p;
    size_t S;
    uint32_t ph;
    const uint8_t *row_any;  /* [py]: does a child row of parent row py read a nonzero bucket? */
} bc2_parent;

/* Clipped magnitudes of a parent row into m[1 .. pw], zeros at m[0] and
 * m[pw + 1] (or all zeros for a row outside the band). */
SRSW_NO_COVERAGE
static void parent_mags(const bc_parent *par, int64_t py, uint8_t *m) {
    memset(m, 0, (size_t)par->w + 2);
    if (py < 0 || py >= par->h) return;
    /* w held locally: stores to m (bytes) could alias *par */
    const uint32_t w = par->w;
    const int32_t *r = par->data + (size_t)py * w;
    for (uint32_t x = 0; x < w; x++) m[x + 1] = (uint8_t)mag_clip(r[x]);
}

/* The buckets of a parent row from the magnitudes of its neighbours:
 * sums of at most 6 * 15 in bytes, so that the loop runs 16 or 32
 * positions a step (out overlaps none of the rows it reads; those are
 * only read, so cl, c and cr may share one). */
SRSW_NO_COVERAGE
static void parent_buckets(uint8_t *restrict out, const uint8_t *restrict u, const uint8_t *restrict cl,
                           const uint8_t *restrict c, const uint8_t *restrict cr, const uint8_t *restrict d,
                           size_t n) {
    for (size_t x = 0; x < n; x++) {
        uint8_t p = (uint8_t)(2 * c[x] + cl[x] + cr[x] + u[x] + d[x]);
        out[x] = (uint8_t)((p != 0) + (p > 3));
    }
}

SRSW_NO_COVERAGE
static int bc2_parent_make(bc_work *wk, const bc_parent *par, uint32_t w, bc2_parent *pp) {
    pp->p = NULL;
    if (!par || !par->data) return SRSW_OK;
    size_t pw = par->w, mw = pw + 2;
    /* a direction that stopped splitting leaves the parent as wide as the
     * child: rows hold all of it */
    pp->S = ((size_t)w >> 1) + 2 + BC_GROUP;
    if (pp->S < pw) pp->S = pw;
    pp->ph = par->h;
    uint8_t *m = mem_reuse_get(wk->mem, &wk->pmap, pp->S * par->h + 3 * mw + par->h);
    if (!m) return SRSW_ENOMEM;
    /* three rolling rows of magnitudes: above, this one, below */
    uint8_t *rows[3] = {m + pp->S * par->h, m + pp->S * par->h + mw, m + pp->S * par->h + 2 * mw};
    uint8_t *row_any = m + pp->S * par->h + 3 * mw;
    /* the parent columns a child row reads: x >> 1 for x < w, clipped */
    size_t used = ((size_t)(w ? w - 1 : 0) >> 1) + 1;
    if (used > pw) used = pw;
    parent_mags(par, -1, rows[0]);
    parent_mags(par, 0, rows[1]);
    for (uint32_t py = 0; py < par->h; py++) {
        parent_mags(par, (int64_t)py + 1, rows[2]);
        /* left, centre, right neighbours of column x are cl[x], c[x], cr[x] */
        const uint8_t *u = rows[0] + 1, *cl = rows[1], *c = rows[1] + 1, *cr = rows[1] + 2, *d = rows[2] + 1;
        uint8_t *out = m + (size_t)py * pp->S;
        parent_buckets(out, u, cl, c, cr, d, pw);
        uint8_t any = 0;
        for (size_t x = 0; x < used; x++) any |= out[x];
        row_any[py] = any != 0;
        /* past the parent's last column: the bucket of its last column */
        memset(out + pw, out[pw - 1], pp->S > pw ? pp->S - pw : 0);
        uint8_t *t = rows[0]; rows[0] = rows[1]; rows[1] = rows[2]; rows[2] = t;
    }
    pp->p = m;
    pp->row_any = row_any;
    return SRSW_OK;
}

/* The buffers of one band, for encoder and decoder alike. */
static int bc2_band_begin(bc_work *wk, const bc_parent *parent, uint32_t w, bc2_plane *pl, bc2_parent *pp) {
    int rc = bc2_plane_make(wk, w, pl);
    return rc ? rc : bc2_parent_make(wk, parent, w, pp);
}

/* The parent row of child row y, clipped to the parent. */
static inline uint32_t bc2_parent_y(const bc2_parent *pp, uint32_t y) {
    uint32_t py = y >> 1;
    return py < pp->ph ? py : pp->ph - 1;
}

static inline const uint8_t *bc2_parent_row(const bc2_parent *pp, uint32_t y) {
    return pp->p ? pp->p + (size_t)bc2_parent_y(pp, y) * pp->S : NULL;
}

/* Neighbourhood sum s (0..120) -> bucket. */
static const uint8_t zb_tab[121] = {
    0, 1, 2, 3, 4, 5, 5, 6, 6, 6, 7, 7, 7, 7, 7, 8, 8, 8, 8, 8, 8, 8, 8, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9};
/* Bucket of the neighbourhood sum s = above + 2|W| + |WW|: all the zero
 * decision needs, with the side. */
static inline int bc2_zbucket(uint32_t s, int wide) {
    if (!wide) return zb_tab[s];
    /* wide: half steps of log2 s, 0..20 for s <= 8 * 127 */
    if (s == 0) return 0;
    int k = 31 - __builtin_clz(s);
    return 1 + 2 * k + (128 * s >= (181u << k));
}

/* Plane value of v: clipped to +-15, or +-127 in a wide band. */
static inline int8_t bc2_clip(int32_t v, int wide) {
    int32_t m = wide ? 127 : 15;
    return (int8_t)(v > m ? m : v < -m ? -m : v);
}

/* What the other bands say about a position ("side"), packed in an int:
 * bits 0-1 the parent bucket pb (0..2); bits 2-3 the luma bucket lb, the
 * co-located luma value's magnitude clipped to 2 (chroma bands of YCoCg
 * files; else 0); bits 4-5 the luma sign + 2 (1..3; 0: no luma band). */
typedef struct bc2_sides {
    const uint8_t *prow;   /* parent buckets of the row (bc2_parent_row), or NULL */
    const int32_t *lrow;   /* the luma band's row, or NULL */
    int parent_any;        /* does the row have a nonzero parent bucket? */
} bc2_sides;

/* The kind of a band: which sides it has, and whether it takes the
 * contexts of large values (BK_WIDE).  A constant in the loops, so that
 * what a kind has not is not computed. */
enum { BK_PARENT = 1, BK_LUMA = 2, BK_WIDE = 4, BK_KINDS = 8 };

static inline int bc2_side(const bc2_sides *sd, uint32_t x, int kind) {
    int side = kind & BK_PARENT ? sd->prow[x >> 1] : 0;
    if (kind & BK_LUMA) {
        int32_t v = sd->lrow[x];
        uint32_t a = (uint32_t)iabs32(v);
        side |= (a > 2 ? 2 : (int)a) << 2 | ((v > 0) - (v < 0) + 2) << 4;
    }
    return side;
}

/* The zero, gt1 and gt2 context from the zero bucket and the side. */
static inline int bc2_zctx(int zb, int side, int kind) {
    return (kind & BK_WIDE ? zb : zb * 3 + (side & 3)) + (kind & BK_LUMA ? 30 * ((side >> 2) & 3) : 0);
}

/* The full context (v1's values, with the luma of the side) of the value
 * at x of the row, from its zero bucket. */
static inline nbhd bc2_nbhd(const bc2_rows *r, uint32_t x, int zb, int side, int kind) {
    nbhd n;
    n.zctx = bc2_zctx(zb, side, kind);
    n.egctx = kind & BK_WIDE ? zb / 5 : (zb + (side & 3)) / 3;
    if (n.egctx >= BC_EGCTX) n.egctx = BC_EGCTX - 1;
    n.sctx = 3 * (sgn8(r->cur[(ptrdiff_t)x - 1]) + 1) + (sgn8(r->up[x]) + 1);
    if (kind & BK_LUMA) n.sctx += 9 * (((side >> 4) & 3) - 1);
    return n;
}

/* The neighbourhood sum at x, with |W| and |WW| carried along the row. */
static inline uint32_t bc2_sum(const bc2_rows *r, uint32_t x, uint32_t mw, uint32_t mww) {
    return r->above[x] + 2 * mw + mww;
}

static inline uint64_t ld64(const void *p) { uint64_t v; memcpy(&v, p, 8); return v; }

/* Does the group at x (x = 0 mod 8, x + 8 <= w) take the group decision:
 * are W, WW and the rows above zero? */
static inline int bc2_group_quiet(const bc2_rows *r, uint32_t x, uint32_t mw, uint32_t mww) {
    return (mw | mww) == 0 && (ld64(r->above + x) | ld64(r->above + x + 4)) == 0;
}

/* Context of a group decision: OR of the parent buckets of its positions. */
static inline int bc2_group_ctx(const bc2_sides *sd, uint32_t x, int kind) {
    if (!(kind & BK_PARENT)) return 0;
    const uint8_t *p = sd->prow + (x >> 1);
    return p[0] | p[1] | p[2] | p[3];
}

/* Is row y quiet: are rows y - 1 and y - 2 all zero?  Each nonzero value
 * of those rows adds to the above sum of its own column, so they are all
 * zero exactly when every above sum of the row is. */
static inline int bc2_row_quiet(const bc2_rows *r, uint32_t w) {
    uint32_t x = 0;
    for (; x + 16 <= w; x += 16)
        if (ld64(r->above + x) | ld64(r->above + x + 4) | ld64(r->above + x + 8) | ld64(r->above + x + 12))
            return 0;
    uint32_t any = 0;
    for (; x < w; x++) any |= r->above[x];
    return any == 0;
}

/* The row decision of row y (version 2): a row at least a group wide,
 * quiet, and whose parent buckets are all zero, says first whether it holds
 * a nonzero value (a row that the parent gives reason to hold some codes
 * its groups straight away: a row decision there cost more than it saved).
 * Returns its context (1 when the luma band's row holds a nonzero value,
 * else 0), or -1 for a row without one. */
static inline int bc2_row_flag(const bc2_rows *r, const bc2_sides *sd, uint32_t w, int kind) {
    if (w < BC_GROUP || ((kind & BK_PARENT) && sd->parent_any) || !bc2_row_quiet(r, w)) return -1;
    return (kind & BK_LUMA) && !i32_all_zero(sd->lrow, w);
}

/* The sides of row y of a band of that kind. */
static inline bc2_sides bc2_row_sides(const bc2_parent *pp, const bc_parent *parent, uint32_t y, uint32_t w,
                                      int kind) {
    bc2_sides sd = {kind & BK_PARENT ? bc2_parent_row(pp, y) : NULL,
                    kind & BK_LUMA ? parent->luma + (size_t)y * w : NULL,
                    kind & BK_PARENT ? pp->row_any[bc2_parent_y(pp, y)] : 0};
    return sd;
}

static int bc2_kind(const bc_parent *parent, const bc2_parent *pp) {
    return (pp->p ? BK_PARENT : 0) | (parent && parent->luma ? BK_LUMA : 0) |
           (parent && parent->wide ? BK_WIDE : 0);
}

/* ---- decoder ---- */

/* The tree of a group's first nonzero position: node 1, then 2 + b2, then
 * 4 + 2 b2 + b1; the position is 4 b2 + 2 b1 + b0. */
static inline uint32_t bc2_dec_first(rc_dec *d, rc_prob *tree) {
    uint32_t node = 1;
    for (int i = 0; i < 3; i++) node = 2 * node + (uint32_t)rc_dec_bit(d, &tree[node]);
    return node - BC_GROUP;
}

#define BC2_INLINE __attribute__((always_inline)) static inline

/* A nonzero value v at x of the row: its plane value and share of the sums;
 * returns its clipped magnitude (|W| of the next position). */
BC2_INLINE uint32_t bc2_put(const bc2_rows *r, uint32_t x, int32_t v, int kind) {
    int8_t p = bc2_clip(v, kind & BK_WIDE);
    uint32_t m = abs8(p);
    r->cur[x] = p;
    bc2_spread(r, x, m);
    return m;
}

/* The value at x (out[x] is 0 before), its zero decision first with only
 * the context it needs; *mw, *mww: |W| and |WW| of the next position. */
BC2_INLINE void bc2_dec_one(rc_dec *d, bc_ctx *c, int cls, const bc2_rows *r, const bc2_sides *sd, uint32_t x,
                            int32_t *out, uint32_t *mw, uint32_t *mww, int kind) {
    int side = bc2_side(sd, x, kind);
    int zb = bc2_zbucket(bc2_sum(r, x, *mw, *mww), kind & BK_WIDE);
    *mww = *mw;
    *mw = 0;
    if (rc_dec_bit(d, &c->k[cls].zero[bc2_zctx(zb, side, kind)])) {
        out[x] = dec_nonzero(d, c, cls, bc2_nbhd(r, x, zb, side, kind));
        *mw = bc2_put(r, x, out[x], kind);
    }
}

/* A group that is not all zero, at x of the row (output `out`, zeros). */
BC2_INLINE void bc2_dec_group(rc_dec *d, bc_ctx *c, int cls, const bc2_rows *r, const bc2_sides *sd, uint32_t x,
                              int32_t *out, uint32_t *mw, uint32_t *mww, int kind) {
    uint32_t end = x + BC_GROUP;
    x += bc2_dec_first(d, c->k[cls].first);
    /* W and WW are zero: the group was quiet and its values before x are 0 */
    int side = bc2_side(sd, x, kind);
    int zb = bc2_zbucket(r->above[x], kind & BK_WIDE);
    out[x] = dec_nonzero(d, c, cls, bc2_nbhd(r, x, zb, side, kind));
    *mww = 0;
    *mw = bc2_put(r, x, out[x], kind);
    for (x++; x < end; x++) bc2_dec_one(d, c, cls, r, sd, x, out, mw, mww, kind);
}

BC2_INLINE int bc2_decode_rows(rc_dec *dp, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                               const bc_parent *parent, bc2_plane *pl, const bc2_parent *pp, int kind) {
    /* The coder's state in a local whose address does not leave this
     * function, so that it stays in registers: through dp, every store to
     * the band or to the rows of int8 values (which may alias anything)
     * would reload it from memory. */
    rc_dec dl = *dp, *d = &dl;
    int rc = SRSW_OK;
    for (uint32_t y = 0; y < h; y++) {
        const bc2_rows r = bc2_row(pl, y);
        const bc2_sides sd = bc2_row_sides(pp, parent, y, w, kind);
        int32_t *out = q + (size_t)y * w;
        /* zeros are not written one by one */
        memset(out, 0, (size_t)w * sizeof *out);
        /* a row with a row decision: all zero, or coded as any other */
        int rctx = bc2_row_flag(&r, &sd, w, kind);
        if (rctx >= 0 && !rc_dec_bit(d, &c->k[cls].row[rctx])) {
            if (rc_dec_overrun(d)) { rc = SRSW_ECORRUPT; break; }
            continue;
        }
        uint32_t mw = 0, mww = 0, x = 0;
        /* group by group (every x = 0 mod 8 is a group's start), then the
         * last w mod 8 one by one */
        for (; x + BC_GROUP <= w; x += BC_GROUP) {
            if (bc2_group_quiet(&r, x, mw, mww)) {
                if (rc_dec_bit(d, &c->k[cls].group[bc2_group_ctx(&sd, x, kind)]))
                    bc2_dec_group(d, c, cls, &r, &sd, x, out, &mw, &mww, kind);
                continue;
            }
            for (uint32_t k = x; k < x + BC_GROUP; k++) bc2_dec_one(d, c, cls, &r, &sd, k, out, &mw, &mww, kind);
        }
        for (; x < w; x++) bc2_dec_one(d, c, cls, &r, &sd, x, out, &mw, &mww, kind);
        if (rc_dec_overrun(d)) { rc = SRSW_ECORRUPT; break; }
    }
    *dp = dl;
    return rc;
}

/* One copy of the loops for each kind of band. */
#define BC2_DEC_KIND(k)                                                                                       \
    static int bc2_decode_k##k(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,            \
                               const bc_parent *parent, bc2_plane *pl, const bc2_parent *pp) {               \
        return bc2_decode_rows(d, c, cls, q, w, h, parent, pl, pp, k);                                      \
    }
BC2_DEC_KIND(0) BC2_DEC_KIND(1) BC2_DEC_KIND(2) BC2_DEC_KIND(3)
BC2_DEC_KIND(4) BC2_DEC_KIND(5) BC2_DEC_KIND(6) BC2_DEC_KIND(7)

int bc2_decode_band(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, bc_work *wk) {
    typedef int (*rows_fn)(rc_dec *, bc_ctx *, int, int32_t *, uint32_t, uint32_t, const bc_parent *, bc2_plane *,
                           const bc2_parent *);
    static const rows_fn by_kind[BK_KINDS] = {bc2_decode_k0, bc2_decode_k1, bc2_decode_k2, bc2_decode_k3,
                                              bc2_decode_k4, bc2_decode_k5, bc2_decode_k6, bc2_decode_k7};
    bc2_plane pl;
    bc2_parent pp;
    int rc = bc2_band_begin(wk, parent, w, &pl, &pp);
    if (rc) return rc;
    return by_kind[bc2_kind(parent, &pp)](d, c, cls, q, w, h, parent, &pl, &pp);
}

/* ---- encoder ---- */

/* Encoder.  rdo NULL: q holds the values.  Otherwise q holds coefficients,
 * quantized here as in bc_encode_band_rdo, and a quiet group is zero when
 * every one of its dead-zone indices is. */
/* The derived fields of rdo (bandcode.h).  zero_below is taken a little
 * short of (1 - theta) step so that rounding cannot put a value below it at
 * index 1. */
static bc_rdo rdo_derive(const bc_rdo *rdo) {
    bc_rdo r = *rdo;
    double unit = (double)r.step / 256.0;   /* step in TF_FRAC units */
    r.inv_unit = 1.0 / unit;
    r.off = r.rho / 64.0;
    r.theta = r.theta64 / 64.0;
    double z = floor((1.0 - r.theta) * unit * (1.0 - 1e-9));
    r.zero_below = z <= 0 ? 0 : z >= 2147483647.0 ? 2147483647u : (uint32_t)z;
    return r;
}

/* The Exp-Golomb part of value_cost for a magnitude a >= 3, added to b
 * term by term as value_cost adds it. */
static inline double eg_cost(const bc_ctx *c, int cls, nbhd n, uint32_t a, double b, const float *tab) {
    uint32_t r = a - 2;
    int k = 31 - __builtin_clz(r);
    for (int i = 0; i < k; i++) b += bit_cost(&c->k[cls].eg[n.egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1, tab);
    if (k < BC_MAXK) b += bit_cost(&c->k[cls].eg[n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1], 0, tab);
    return b + (k > 0 ? k : 0);
}

/* value_cost of the magnitudes k and k - 1 (k >= 1), their common
 * decisions costed once: the same sums in the same order, so the same
 * doubles. */
static void pair_cost(const bc_ctx *c, int cls, nbhd n, uint32_t k, int neg, const float *tab, double *ck,
                      double *ck1) {
    const rc_prob *z = &c->k[cls].zero[n.zctx], *g1 = &c->k[cls].gt1[n.zctx], *g2 = &c->k[cls].gt2[n.zctx];
    double base = bit_cost(z, 1, tab) + bit_cost(&c->k[cls].sign[n.sctx], neg, tab);
    if (k == 1) {
        *ck = base + bit_cost(g1, 0, tab);
        *ck1 = bit_cost(z, 0, tab);
        return;
    }
    double big = base + bit_cost(g1, 1, tab);
    if (k == 2) {
        *ck = big + bit_cost(g2, 0, tab);
        *ck1 = base + bit_cost(g1, 0, tab);
        return;
    }
    double big3 = big + bit_cost(g2, 1, tab);
    *ck = eg_cost(c, cls, n, k, big3, tab);
    *ck1 = k == 3 ? big + bit_cost(g2, 0, tab) : eg_cost(c, cls, n, k - 1, big3, tab);
}

/* The cheaper of the dead-zone index k and k - 1 in D + lambda R (the
 * rates with the value's sign: it matters to k = 1 against 0). */
static int32_t rdo_pick(const bc_ctx *c, int cls, nbhd n, int32_t v, const bc_rdo *rdo) {
    uint32_t m = (uint32_t)iabs32(v);
    if (m < rdo->zero_below) return 0;
    const double off = rdo->off;
    double a = (double)m * rdo->inv_unit;
    int32_t k = (int32_t)(a + rdo->theta);
    if (k > Q_MAX_MAG) k = Q_MAX_MAG;
    int32_t best = k;
    if (k > 0) {
        double ck, ck1;
        pair_cost(c, cls, n, (uint32_t)k, v < 0, rdo->cost, &ck, &ck1);
        double r = k + off, r1 = k - 1 ? (k - 1) + off : 0.0;
        double jk = (a - r) * (a - r) + rdo->lambda * ck, j1 = (a - r1) * (a - r1) + rdo->lambda * ck1;
        if (j1 < jk) best = k - 1;
    }
    return v < 0 ? -best : best;
}

static int32_t rdo_deadzone(int32_t v, const bc_rdo *rdo) {
    uint32_t m = (uint32_t)iabs32(v);
    return m < rdo->zero_below ? 0 : (int32_t)((double)m * rdo->inv_unit + rdo->theta);
}

static void bc2_enc_first(rc_enc *e, rc_prob *tree, uint32_t k) {
    uint32_t node = 1;
    for (int i = 2; i >= 0; i--) {
        int bit = (int)(k >> i) & 1;
        rc_enc_bit(e, &tree[node], bit);
        node = 2 * node + (uint32_t)bit;
    }
}

static double first_cost(const rc_prob *tree, uint32_t k, const float *tab) {
    double b = 0;
    uint32_t node = 1;
    for (int i = 2; i >= 0; i--) {
        int bit = (int)(k >> i) & 1;
        b += bit_cost(&tree[node], bit, tab);
        node = 2 * node + (uint32_t)bit;
    }
    return b;
}

/* The full context of the value at x (|W| = mw, |WW| = mww). */
static inline nbhd bc2_context(const bc2_rows *r, const bc2_sides *sd, uint32_t x, uint32_t mw, uint32_t mww,
                               int kind) {
    int side = bc2_side(sd, x, kind);
    return bc2_nbhd(r, x, bc2_zbucket(bc2_sum(r, x, mw, mww), kind & BK_WIDE), side, kind);
}

/* The values a quiet group at x (input in[0..7]) would be coded with: each
 * picked as bc2_enc_one would, with the probabilities as they are now,
 * into v[]; returns the position of the first nonzero one, or BC_GROUP
 * when there is none.  With rdo, *j_code gets the rate-distortion cost
 * (squared steps + lambda bits) of coding them and *j_zero that of zeroing
 * the group.  The plane row is left as it was. */
static uint32_t group_plan(const bc_ctx *c, int cls, const int32_t *in, const bc2_rows *r, const bc2_sides *sd,
                           uint32_t x, int gctx, const bc_rdo *rdo, int32_t v[BC_GROUP], double *j_code,
                           double *j_zero, int kind) {
    int8_t saved[BC_GROUP];
    memcpy(saved, r->cur + x, BC_GROUP);
    uint32_t first = BC_GROUP, mw = 0, mww = 0;
    double jc = 0, jz = 0;
    for (uint32_t k = 0; k < BC_GROUP; k++) {
        nbhd n = bc2_context(r, sd, x + k, mw, mww, kind);
        v[k] = rdo ? rdo_pick(c, cls, n, in[k], rdo) : in[k];
        if (v[k] && first == BC_GROUP) first = k;
        if (rdo) {
            double a = fabs((double)in[k]) * rdo->inv_unit, rv = v[k] ? (double)iabs32(v[k]) + rdo->off : 0.0;
            jz += a * a;
            /* values before the first nonzero one are implied by its position,
             * and it needs no zero decision */
            if (first <= k) {
                double bits = value_cost(c, cls, n, v[k], rdo->cost);
                if (first == k) bits -= bit_cost(&c->k[cls].zero[n.zctx], 1, rdo->cost);
                jc += (a - rv) * (a - rv) + rdo->lambda * bits;
            } else {
                jc += a * a;   /* a zero before the first nonzero value: no bits, its error */
            }
        }
        int8_t p = bc2_clip(v[k], kind & BK_WIDE);
        r->cur[x + k] = p;
        mww = mw;
        mw = abs8(p);
    }
    memcpy(r->cur + x, saved, BC_GROUP);
    if (rdo) {
        jz += rdo->lambda * bit_cost(&c->k[cls].group[gctx], 0, rdo->cost);
        jc += rdo->lambda * bit_cost(&c->k[cls].group[gctx], 1, rdo->cost);
        if (first < BC_GROUP) jc += rdo->lambda * first_cost(c->k[cls].first, first, rdo->cost);
        *j_code = jc;
        *j_zero = jz;
    }
    return first;
}

/* Would the quiet row `in` (w >= 8) be coded with a nonzero value?  Its
 * groups are quiet as long as the ones before them are zero: the first
 * group that bc2_enc_group would not zero says yes, and so does a
 * nonzero value among the last w mod 8 (their contexts those of a row of
 * zeros), with the probabilities as they are now. */
static int quiet_row_nonzero(const bc_ctx *c, int cls, const int32_t *in, const bc2_rows *r, const bc2_sides *sd,
                             uint32_t w, const bc_rdo *rdo, int kind) {
    if (!rdo) return !i32_all_zero(in, w);
    uint32_t x = 0;
    for (; x + BC_GROUP <= w; x += BC_GROUP) {
        int any = 0;
        for (uint32_t k = x; k < x + BC_GROUP; k++) any |= rdo_deadzone(in[k], rdo) != 0;
        if (!any) continue;
        int32_t v[BC_GROUP];
        double j_code = 0, j_zero = 0;
        uint32_t first = group_plan(c, cls, in + x, r, sd, x, bc2_group_ctx(sd, x, kind), rdo, v, &j_code,
                                    &j_zero, kind);
        if (first < BC_GROUP && j_code < j_zero) return 1;
    }
    for (; x < w; x++)
        if (rdo_pick(c, cls, bc2_context(r, sd, x, 0, 0, kind), in[x], rdo)) return 1;
    return 0;
}

BC2_INLINE void bc2_enc_one(rc_enc *e, bc_ctx *c, int cls, int32_t *v, const bc2_rows *r, const bc2_sides *sd,
                               uint32_t x, uint32_t *mw, uint32_t *mww, const bc_rdo *rdo, int kind) {
    nbhd n = bc2_context(r, sd, x, *mw, *mww, kind);
    if (rdo) *v = rdo_pick(c, cls, n, *v, rdo);
    enc_value(e, c, cls, n, *v);
    *mww = *mw;
    *mw = *v ? bc2_put(r, x, *v, kind) : 0;
}

/* A quiet group at x: its decision, and (bc2_dec_group) its values. */
BC2_INLINE void bc2_enc_group(rc_enc *e, bc_ctx *c, int cls, int32_t *in, const bc2_rows *r, const bc2_sides *sd,
                          uint32_t x, uint32_t *mw, uint32_t *mww, const bc_rdo *rdo, int kind) {
    int gctx = bc2_group_ctx(sd, x, kind);
    int32_t v[BC_GROUP];
    double j_code = 0, j_zero = 0;
    uint32_t first = BC_GROUP;
    int any = 0;
    for (uint32_t k = x; k < x + BC_GROUP; k++) any |= rdo ? rdo_deadzone(in[k], rdo) != 0 : in[k] != 0;
    if (any) first = group_plan(c, cls, in + x, r, sd, x, gctx, rdo, v, &j_code, &j_zero, kind);
    if (first < BC_GROUP && rdo && j_code >= j_zero) first = BC_GROUP;
    rc_enc_bit(e, &c->k[cls].group[gctx], first < BC_GROUP);
    /* the row's plane values start as zeros */
    if (first == BC_GROUP) {
        memset(in + x, 0, BC_GROUP * sizeof *in);
        return;
    }
    bc2_enc_first(e, c->k[cls].first, first);
    uint32_t end = x + BC_GROUP;
    memset(in + x, 0, first * sizeof *in);
    x += first;
    in[x] = v[first];
    enc_nonzero(e, c, cls, bc2_context(r, sd, x, 0, 0, kind), in[x]);
    *mww = 0;
    *mw = bc2_put(r, x, in[x], kind);
    for (x++; x < end; x++) bc2_enc_one(e, c, cls, &in[x], r, sd, x, mw, mww, rdo, kind);
}

BC2_INLINE void bc2_encode_rows(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                                const bc_parent *parent, const bc_rdo *rdo, bc2_plane *pl, const bc2_parent *pp,
                                int kind) {
    for (uint32_t y = 0; y < h; y++) {
        const bc2_rows r = bc2_row(pl, y);
        const bc2_sides sd = bc2_row_sides(pp, parent, y, w, kind);
        int32_t *in = q + (size_t)y * w;
        /* a row with a row decision: 0 when none of its groups would be
         * coded nonzero (the decoder then skips it) */
        int rctx = bc2_row_flag(&r, &sd, w, kind);
        if (rctx >= 0) {
            int any = quiet_row_nonzero(c, cls, in, &r, &sd, w, rdo, kind);
            rc_enc_bit(e, &c->k[cls].row[rctx], any);
            if (!any) {
                memset(in, 0, (size_t)w * sizeof *in);
                continue;
            }
        }
        uint32_t mw = 0, mww = 0, x = 0;
        /* as bc2_decode_rows: group by group, then the last w mod 8 */
        for (; x + BC_GROUP <= w; x += BC_GROUP) {
            if (bc2_group_quiet(&r, x, mw, mww)) {
                bc2_enc_group(e, c, cls, in, &r, &sd, x, &mw, &mww, rdo, kind);
                continue;
            }
            for (uint32_t k = x; k < x + BC_GROUP; k++) bc2_enc_one(e, c, cls, &in[k], &r, &sd, k, &mw, &mww, rdo, kind);
        }
        for (; x < w; x++) bc2_enc_one(e, c, cls, &in[x], &r, &sd, x, &mw, &mww, rdo, kind);
    }
}

/* One copy of the loops for each kind of band, as for the decoder. */
#define BC2_ENC_KIND(k)                                                                                       \
    static void bc2_encode_k##k(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,           \
                                const bc_parent *parent, const bc_rdo *rdo, bc2_plane *pl,                   \
                                const bc2_parent *pp) {                                                       \
        bc2_encode_rows(e, c, cls, q, w, h, parent, rdo, pl, pp, k);                                        \
    }
BC2_ENC_KIND(0) BC2_ENC_KIND(1) BC2_ENC_KIND(2) BC2_ENC_KIND(3)
BC2_ENC_KIND(4) BC2_ENC_KIND(5) BC2_ENC_KIND(6) BC2_ENC_KIND(7)

int bc2_encode_band(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, const bc_rdo *rdo_in, bc_work *wk) {
    typedef void (*rows_fn)(rc_enc *, bc_ctx *, int, int32_t *, uint32_t, uint32_t, const bc_parent *,
                            const bc_rdo *, bc2_plane *, const bc2_parent *);
    static const rows_fn by_kind[BK_KINDS] = {bc2_encode_k0, bc2_encode_k1, bc2_encode_k2, bc2_encode_k3,
                                              bc2_encode_k4, bc2_encode_k5, bc2_encode_k6, bc2_encode_k7};
    bc_rdo derived;
    const bc_rdo *rdo = NULL;
    if (rdo_in) { derived = rdo_derive(rdo_in); rdo = &derived; }
    bc2_plane pl;
    bc2_parent pp;
    int rc = bc2_band_begin(wk, parent, w, &pl, &pp);
    if (rc) return rc;
    /* the coder's state in a local, as in bc2_decode_rows */
    rc_enc local = *e;
    by_kind[bc2_kind(parent, &pp)](&local, c, cls, q, w, h, parent, rdo, &pl, &pp);
    rc_enc_take(e, &local);
    return SRSW_OK;
}

bc_ctx *bc_work_ctx(bc_work *wk, int version) {
    bc_ctx *c = mem_reuse_get(wk->mem, &wk->ctx, sizeof *c);
    if (c) bc_ctx_init(c, version);
    return c;
}

void bc_work_free(bc_work *wk) {
    mem_reuse_free(wk->mem, &wk->plane);
    mem_reuse_free(wk->mem, &wk->pmap);
    mem_reuse_free(wk->mem, &wk->ctx);
}
