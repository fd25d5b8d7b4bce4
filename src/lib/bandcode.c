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

/* A value known to be nonzero: sign, magnitude. */
static void enc_nonzero(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v);

static void enc_value(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v) {
    rc_enc_bit(e, &c->zero[cls][n.zctx], v != 0);
    if (v) enc_nonzero(e, c, cls, n, v);
}

static void enc_nonzero(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v) {
    rc_enc_bit(e, &c->sign[cls][n.sctx], v < 0);
    uint32_t a = (uint32_t)iabs32(v);
    rc_enc_bit(e, &c->gt1[cls][n.zctx], a > 1);
    if (a == 1) return;
    rc_enc_bit(e, &c->gt2[cls][n.zctx], a > 2);
    if (a == 2) return;
    uint32_t r = a - 3 + 1;            /* >= 1; Exp-Golomb of r */
    int k = 31 - __builtin_clz(r);
    for (int i = 0; i < k; i++) rc_enc_bit(e, &c->eg[cls][n.egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1);
    if (k < BC_MAXK) rc_enc_bit(e, &c->eg[cls][n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1], 0);
    if (k > 0) {
        rc_enc_bit(e, &c->mant[cls][k], (r >> (k - 1)) & 1);
        if (k > 1) rc_enc_bypass(e, r & ((1u << (k - 1)) - 1), k - 1);
    }
}

/* A value known to be nonzero: sign, magnitude. */
static int32_t dec_nonzero(rc_dec *d, bc_ctx *c, int cls, nbhd n);

static int dec_value(rc_dec *d, bc_ctx *c, int cls, nbhd n, int32_t *out) {
    *out = rc_dec_bit(d, &c->zero[cls][n.zctx]) ? dec_nonzero(d, c, cls, n) : 0;
    return 0;
}

static int32_t dec_nonzero(rc_dec *d, bc_ctx *c, int cls, nbhd n) {
    int neg = rc_dec_bit(d, &c->sign[cls][n.sctx]);
    uint32_t a = 1;
    if (rc_dec_bit(d, &c->gt1[cls][n.zctx])) {
        a = 2;
        if (rc_dec_bit(d, &c->gt2[cls][n.zctx])) {
            int k = 0;
            while (k < BC_MAXK && rc_dec_bit(d, &c->eg[cls][n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1])) k++;
            uint32_t r = 1;
            if (k > 0) {
                r = (r << 1) | (uint32_t)rc_dec_bit(d, &c->mant[cls][k]);
                if (k > 1) r = (r << (k - 1)) | rc_dec_bypass(d, k - 1);
            }
            a = r - 1 + 3;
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
    uint32_t q = ((uint32_t)p->fast + p->slow) >> 1;
    q = q < 64 ? 64 : q > 65536 - 64 ? 65536 - 64 : q;
    return tab[(bit ? 65536 - q : q) >> 4];
}

static double value_cost(const bc_ctx *c, int cls, nbhd n, int32_t v, const float *tab) {
    double b = bit_cost(&c->zero[cls][n.zctx], v != 0, tab);
    if (!v) return b;
    b += bit_cost(&c->sign[cls][n.sctx], v < 0, tab);
    uint32_t a = (uint32_t)iabs32(v);
    b += bit_cost(&c->gt1[cls][n.zctx], a > 1, tab);
    if (a == 1) return b;
    b += bit_cost(&c->gt2[cls][n.zctx], a > 2, tab);
    if (a == 2) return b;
    uint32_t r = a - 2;
    int k = 31 - __builtin_clz(r);
    for (int i = 0; i < k; i++) b += bit_cost(&c->eg[cls][n.egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1, tab);
    if (k < BC_MAXK) b += bit_cost(&c->eg[cls][n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1], 0, tab);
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
 * form.  The contexts are read from a padded plane of values clipped to
 * +-15, so that neighbours need no bounds tests. */

/* The clipped plane: rows of w + 4 (2 zero columns each side), 2 zero rows
 * on top; (x, y) of the band is at plane[(y + 2) * S + x + 2]. */
typedef struct bc2_plane { int8_t *p; size_t S; } bc2_plane;

static int bc2_plane_make(bc_work *wk, uint32_t w, uint32_t h, bc2_plane *pl) {
    pl->S = (size_t)w + 4;
    size_t n = pl->S * ((size_t)h + 2);
    pl->p = mem_reuse_get(wk->mem, &wk->plane, n);
    if (!pl->p) return SRSW_ENOMEM;
    memset(pl->p, 0, 2 * pl->S);
    return SRSW_OK;
}

/* Row y of the plane, its pads cleared; returns the position of x = 0. */
static inline int8_t *bc2_row(bc2_plane *pl, uint32_t y, uint32_t w) {
    int8_t *r = pl->p + ((size_t)y + 2) * pl->S;
    r[0] = r[1] = 0;
    r[w + 2] = r[w + 3] = 0;
    return r + 2;
}

static inline uint32_t abs8(int8_t v) { return (uint32_t)(v < 0 ? -v : v); }
static inline int sgn8(int8_t v) { return (v > 0) - (v < 0); }

/* Parent buckets at the child's resolution, rows of (w >> 1) + 2, so that
 * the bucket of child (x, y) is pmap[min(y >> 1, ph - 1)][x >> 1]. */
typedef struct bc2_parent { const uint8_t *p; size_t S; uint32_t ph; } bc2_parent;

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
    uint8_t *m = mem_reuse_get(wk->mem, &wk->pmap, pp->S * par->h + 3 * mw);
    if (!m) return SRSW_ENOMEM;
    /* three rolling rows of magnitudes: above, this one, below */
    uint8_t *rows[3] = {m + pp->S * par->h, m + pp->S * par->h + mw, m + pp->S * par->h + 2 * mw};
    parent_mags(par, -1, rows[0]);
    parent_mags(par, 0, rows[1]);
    for (uint32_t py = 0; py < par->h; py++) {
        parent_mags(par, (int64_t)py + 1, rows[2]);
        /* left, centre, right neighbours of column x are cl[x], c[x], cr[x] */
        const uint8_t *u = rows[0] + 1, *cl = rows[1], *c = rows[1] + 1, *cr = rows[1] + 2, *d = rows[2] + 1;
        uint8_t *out = m + (size_t)py * pp->S;
        for (size_t x = 0; x < pw; x++) {
            uint32_t p = 2u * c[x] + cl[x] + cr[x] + u[x] + d[x];
            out[x] = (uint8_t)(p == 0 ? 0 : p <= 3 ? 1 : 2);
        }
        /* past the parent's last column: the bucket of its last column */
        memset(out + pw, out[pw - 1], pp->S > pw ? pp->S - pw : 0);
        uint8_t *t = rows[0]; rows[0] = rows[1]; rows[1] = rows[2]; rows[2] = t;
    }
    pp->p = m;
    return SRSW_OK;
}

/* The buffers of one band, for encoder and decoder alike. */
static int bc2_band_begin(bc_work *wk, const bc_parent *parent, uint32_t w, uint32_t h, bc2_plane *pl,
                          bc2_parent *pp) {
    int rc = bc2_plane_make(wk, w, h, pl);
    return rc ? rc : bc2_parent_make(wk, parent, w, pp);
}

/* Does the group at x take the group decision (x = 0 mod 8, in the band,
 * every causal neighbour zero)? */
static inline int bc2_group_here(const int8_t *row, size_t S, uint32_t x, uint32_t w);

static inline const uint8_t *bc2_parent_row(const bc2_parent *pp, uint32_t y) {
    if (!pp->p) return NULL;
    uint32_t py = y >> 1;
    return pp->p + (size_t)(py < pp->ph ? py : pp->ph - 1) * pp->S;
}

/* Context of the value at c (its plane position), parent bucket pb. */
/* Neighbourhood sum s (0..120) -> bucket, without the test of zbucket. */
static const uint8_t zb_tab[121] = {
    0, 1, 2, 3, 4, 5, 5, 6, 6, 6, 7, 7, 7, 7, 7, 8, 8, 8, 8, 8, 8, 8, 8, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9,
    9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9};
/* Bucket of the neighbourhood sum of the value at plane position c: all the
 * zero decision needs, with the parent bucket. */
static inline int bc2_zbucket(const int8_t *c, size_t S, int side) {
    const ptrdiff_t s1 = (ptrdiff_t)S;
    uint32_t s = 2 * abs8(c[-1]) + 2 * abs8(c[-s1]) + abs8(c[-s1 - 1]) + abs8(c[-s1 + 1]) + abs8(c[-2]) +
                 abs8(c[-2 * s1]);
    if (!(side & BC2_WIDE)) return zb_tab[s];
    /* wide: half steps of log2 s, 0..20 for s <= 8 * 127 */
    if (s == 0) return 0;
    int k = 31 - __builtin_clz(s);
    return 1 + 2 * k + (128 * s >= (181u << k));
}

/* Plane value of v: clipped to +-15, or +-127 in a wide band. */
static inline int8_t bc2_clip(int32_t v, int side) {
    int32_t m = side & BC2_WIDE ? 127 : 15;
    return (int8_t)(v > m ? m : v < -m ? -m : v);
}

/* What the other bands say about a position ("side"), packed in an int:
 * bits 0-1 the parent bucket pb (0..2); bits 2-3 the luma bucket lb, the
 * co-located luma value's magnitude clipped to 2 (chroma bands of YCoCg
 * files; else 0); bits 4-5 the luma sign + 2 (1..3; 0: no luma band); bit
 * 6 (BC2_WIDE, the band's `wide`) the contexts of large values. */
typedef struct bc2_sides {
    const uint8_t *prow;   /* parent buckets of the row (bc2_parent_row), or NULL */
    const int32_t *lrow;   /* the luma band's row, or NULL */
    int wide;              /* BC2_WIDE or 0 */
} bc2_sides;

static inline int bc2_side(const bc2_sides *sd, uint32_t x) {
    int side = (sd->prow ? sd->prow[x >> 1] : 0) | sd->wide;
    if (sd->lrow) {
        int32_t v = sd->lrow[x];
        uint32_t a = (uint32_t)iabs32(v);
        side |= (a > 2 ? 2 : (int)a) << 2 | ((v > 0) - (v < 0) + 2) << 4;
    }
    return side;
}

/* The zero, gt1 and gt2 context from the zero bucket and the side. */
static inline int bc2_zctx(int zb, int side) {
    return (side & BC2_WIDE ? zb : zb * 3 + (side & 3)) + 30 * ((side >> 2) & 3);
}

/* The full context (v1's values, with the luma of the side) from that
 * bucket. */
static inline nbhd bc2_nbhd(const int8_t *c, size_t S, int zb, int side) {
    nbhd r;
    r.zctx = bc2_zctx(zb, side);
    r.egctx = side & BC2_WIDE ? zb / 5 : (zb + (side & 3)) / 3;
    if (r.egctx >= BC_EGCTX) r.egctx = BC_EGCTX - 1;
    r.sctx = 3 * (sgn8(c[-1]) + 1) + (sgn8(c[-(ptrdiff_t)S]) + 1);
    if ((side >> 4) & 3) r.sctx += 9 * (((side >> 4) & 3) - 1);
    return r;
}

static inline nbhd bc2_context(const int8_t *c, size_t S, int side) {
    return bc2_nbhd(c, S, bc2_zbucket(c, S, side), side);
}

/* Decoder: one value at plane position pos, the zero decision first with
 * only the context it needs; sign and magnitude contexts for a nonzero one
 * (bc2_dec_one, below). */

static inline uint64_t ld64(const int8_t *p) { uint64_t v; memcpy(&v, p, 8); return v; }
static inline uint16_t ld16(const int8_t *p) { uint16_t v; memcpy(&v, p, 2); return v; }

/* May the group at c (x = 0 mod 8, x + 8 <= w) take the group decision? */
static inline int bc2_quiet(const int8_t *c, size_t S) {
    const int8_t *n = c - S, *nn = c - 2 * S;
    return (ld16(c - 2) | ld64(n - 1) | ld16(n + 7) | ld64(nn)) == 0;
}

static inline int bc2_group_here(const int8_t *row, size_t S, uint32_t x, uint32_t w) {
    return (x & (BC_GROUP - 1)) == 0 && x + BC_GROUP <= w && bc2_quiet(row + x, S);
}

/* Context of a group decision: OR of the parent buckets of its positions. */
static inline int bc2_group_ctx(const uint8_t *prow, uint32_t x) {
    if (!prow) return 0;
    const uint8_t *p = prow + (x >> 1);
    return p[0] | p[1] | p[2] | p[3];
}



__attribute__((always_inline)) static inline void bc2_dec_one(rc_dec *d, bc_ctx *c, int cls, int8_t *pos, size_t S,
                                                              int side, int32_t *out) {
    int zb = bc2_zbucket(pos, S, side);
    if (!rc_dec_bit(d, &c->zero[cls][bc2_zctx(zb, side)])) { *out = 0; *pos = 0; return; }
    *out = dec_nonzero(d, c, cls, bc2_nbhd(pos, S, zb, side));
    *pos = bc2_clip(*out, side);
}

/* The tree of a group's first nonzero position: node 1, then 2 + b2, then
 * 4 + 2 b2 + b1; the position is 4 b2 + 2 b1 + b0. */
static inline uint32_t bc2_dec_first(rc_dec *d, rc_prob *tree) {
    uint32_t node = 1;
    for (int i = 0; i < 3; i++) node = 2 * node + (uint32_t)rc_dec_bit(d, &tree[node]);
    return node - BC_GROUP;
}

/* A group that is not all zero, at x of the row (plane row `row`, output
 * `out`). */
static void bc2_dec_group(rc_dec *d, bc_ctx *c, int cls, int8_t *row, size_t S, const bc2_sides *sd, uint32_t x,
                          int32_t *out) {
    uint32_t k = bc2_dec_first(d, c->first[cls]), end = x + BC_GROUP;
    memset(out + x, 0, k * sizeof *out);
    memset(row + x, 0, k);
    x += k;
    int side = bc2_side(sd, x);
    out[x] = dec_nonzero(d, c, cls, bc2_context(row + x, S, side));
    row[x] = bc2_clip(out[x], side);
    for (x++; x < end; x++) bc2_dec_one(d, c, cls, row + x, S, bc2_side(sd, x), &out[x]);
}

int bc2_decode_band(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, bc_work *wk) {
    bc2_plane pl;
    bc2_parent pp;
    int rc = bc2_band_begin(wk, parent, w, h, &pl, &pp);
    if (rc) return rc;
    const int wide = parent && parent->wide ? BC2_WIDE : 0;
    for (uint32_t y = 0; y < h; y++) {
        int8_t *row = bc2_row(&pl, y, w);
        const uint8_t *prow = bc2_parent_row(&pp, y);
        const int32_t *lrow = parent && parent->luma ? parent->luma + (size_t)y * w : NULL;
        const bc2_sides sd = {prow, lrow, wide};
        int32_t *out = q + (size_t)y * w;
        for (uint32_t x = 0; x < w;) {
            if (bc2_group_here(row, pl.S, x, w)) {
                if (rc_dec_bit(d, &c->group[cls][bc2_group_ctx(sd.prow, x)])) {
                    bc2_dec_group(d, c, cls, row, pl.S, &sd, x, out);
                } else {
                    memset(out + x, 0, BC_GROUP * sizeof *out);
                    memset(row + x, 0, BC_GROUP);
                }
                x += BC_GROUP;
                continue;
            }
            bc2_dec_one(d, c, cls, row + x, pl.S, bc2_side(&sd, x), &out[x]);
            x++;
        }
        if (rc_dec_overrun(d)) return SRSW_ECORRUPT;
    }
    return SRSW_OK;
}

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

static int32_t rdo_pick(const bc_ctx *c, int cls, nbhd n, int32_t v, const bc_rdo *rdo) {
    uint32_t m = (uint32_t)iabs32(v);
    if (m < rdo->zero_below) return 0;
    const double off = rdo->off;
    double a = (double)m * rdo->inv_unit;
    int32_t k = (int32_t)(a + rdo->theta);
    if (k > Q_MAX_MAG) k = Q_MAX_MAG;
    int32_t best = k;
    if (k > 0) {
        double best_j = 1e300;
        for (int32_t cand = k; cand >= k - 1 && cand >= 0; cand--) {
            double r = cand ? cand + off : 0.0, dd = (a - r) * (a - r);
            double j = dd + rdo->lambda * value_cost(c, cls, n, cand, rdo->cost);
            if (j < best_j) { best_j = j; best = cand; }
        }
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

/* The values a quiet group at x (input in[0..7], plane pos) would be
 * coded with: each picked as bc2_enc_one would, with the probabilities as
 * they are now, into v[]; returns the position of the first nonzero one,
 * or BC_GROUP when there is none.  With rdo, *j_code gets the
 * rate-distortion cost (squared steps + lambda bits) of coding them and
 * *j_zero that of zeroing the group.  The plane row is left as it was. */
static uint32_t group_plan(const bc_ctx *c, int cls, const int32_t *in, int8_t *pos, size_t S, const bc2_sides *sd,
                           uint32_t x, int gctx, const bc_rdo *rdo, int32_t v[BC_GROUP], double *j_code,
                           double *j_zero) {
    int8_t saved[BC_GROUP];
    memcpy(saved, pos, BC_GROUP);
    uint32_t first = BC_GROUP;
    double jc = 0, jz = 0;
    for (uint32_t k = 0; k < BC_GROUP; k++) {
        int side = bc2_side(sd, x + k);
        nbhd n = bc2_context(pos + k, S, side);
        v[k] = rdo ? rdo_pick(c, cls, n, in[k], rdo) : in[k];
        if (v[k] && first == BC_GROUP) first = k;
        if (rdo) {
            double a = fabs((double)in[k]) * rdo->inv_unit, r = v[k] ? (double)iabs32(v[k]) + rdo->off : 0.0;
            jz += a * a;
            /* values before the first nonzero one are implied by its position,
             * and it needs no zero decision */
            if (first <= k) {
                double bits = value_cost(c, cls, n, v[k], rdo->cost);
                if (first == k) bits -= bit_cost(&c->zero[cls][n.zctx], 1, rdo->cost);
                jc += (a - r) * (a - r) + rdo->lambda * bits;
            } else {
                jc += a * a;   /* a zero before the first nonzero value: no bits, its error */
            }
        }
        pos[k] = bc2_clip(v[k], side);
    }
    memcpy(pos, saved, BC_GROUP);
    if (rdo) {
        jz += rdo->lambda * bit_cost(&c->group[cls][gctx], 0, rdo->cost);
        jc += rdo->lambda * bit_cost(&c->group[cls][gctx], 1, rdo->cost);
        if (first < BC_GROUP) jc += rdo->lambda * first_cost(c->first[cls], first, rdo->cost);
        *j_code = jc;
        *j_zero = jz;
    }
    return first;
}

static void bc2_enc_one(rc_enc *e, bc_ctx *c, int cls, int32_t *v, int8_t *pos, size_t S, int side,
                        const bc_rdo *rdo) {
    nbhd n = bc2_context(pos, S, side);
    if (rdo) *v = rdo_pick(c, cls, n, *v, rdo);
    enc_value(e, c, cls, n, *v);
    *pos = bc2_clip(*v, side);
}

/* A quiet group at x: its decision, and (bc2_dec_group) its values. */
static void bc2_enc_group(rc_enc *e, bc_ctx *c, int cls, int32_t *in, int8_t *row, size_t S, const bc2_sides *sd,
                          uint32_t x, const bc_rdo *rdo) {
    int gctx = bc2_group_ctx(sd->prow, x);
    int32_t v[BC_GROUP];
    double j_code = 0, j_zero = 0;
    uint32_t first = BC_GROUP;
    int any = 0;
    for (uint32_t k = x; k < x + BC_GROUP; k++) any |= rdo ? rdo_deadzone(in[k], rdo) != 0 : in[k] != 0;
    if (any) first = group_plan(c, cls, in + x, row + x, S, sd, x, gctx, rdo, v, &j_code, &j_zero);
    if (first < BC_GROUP && rdo && j_code >= j_zero) first = BC_GROUP;
    rc_enc_bit(e, &c->group[cls][gctx], first < BC_GROUP);
    if (first == BC_GROUP) {
        memset(in + x, 0, BC_GROUP * sizeof *in);
        memset(row + x, 0, BC_GROUP);
        return;
    }
    bc2_enc_first(e, c->first[cls], first);
    uint32_t end = x + BC_GROUP;
    memset(in + x, 0, first * sizeof *in);
    memset(row + x, 0, first);
    x += first;
    in[x] = v[first];
    int side = bc2_side(sd, x);
    enc_nonzero(e, c, cls, bc2_context(row + x, S, side), in[x]);
    row[x] = bc2_clip(in[x], side);
    for (x++; x < end; x++) bc2_enc_one(e, c, cls, &in[x], row + x, S, bc2_side(sd, x), rdo);
}

int bc2_encode_band(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, const bc_rdo *rdo_in, bc_work *wk) {
    bc_rdo derived;
    const bc_rdo *rdo = NULL;
    if (rdo_in) { derived = rdo_derive(rdo_in); rdo = &derived; }
    bc2_plane pl;
    bc2_parent pp;
    int rc = bc2_band_begin(wk, parent, w, h, &pl, &pp);
    if (rc) return rc;
    const int wide = parent && parent->wide ? BC2_WIDE : 0;
    for (uint32_t y = 0; y < h; y++) {
        int8_t *row = bc2_row(&pl, y, w);
        const uint8_t *prow = bc2_parent_row(&pp, y);
        const int32_t *lrow = parent && parent->luma ? parent->luma + (size_t)y * w : NULL;
        const bc2_sides sd = {prow, lrow, wide};
        int32_t *in = q + (size_t)y * w;
        for (uint32_t x = 0; x < w;) {
            if (bc2_group_here(row, pl.S, x, w)) {
                bc2_enc_group(e, c, cls, in, row, pl.S, &sd, x, rdo);
                x += BC_GROUP;
                continue;
            }
            bc2_enc_one(e, c, cls, &in[x], row + x, pl.S, bc2_side(&sd, x), rdo);
            x++;
        }
    }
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
