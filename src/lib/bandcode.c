/* bandcode.c - coefficient context modelling (normative for decoding). */
#include <math.h>
#include "bandcode.h"
#include "quant.h"

void bc_ctx_init(bc_ctx *c) { rc_prob_init((rc_prob *)c, sizeof *c / sizeof(rc_prob)); }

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

static void enc_value(rc_enc *e, bc_ctx *c, int cls, nbhd n, int32_t v) {
    rc_enc_bit(e, &c->zero[cls][n.zctx], v != 0);
    if (!v) return;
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

static int dec_value(rc_dec *d, bc_ctx *c, int cls, nbhd n, int32_t *out) {
    if (!rc_dec_bit(d, &c->zero[cls][n.zctx])) { *out = 0; return 0; }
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
    *out = neg ? -(int32_t)a : (int32_t)a;
    return 0;
}

/* ---- encoder-side rate estimates ---------------------------------------- */

/* Cost in bits of coding `bit` with probability state p (no update). */
static inline double bit_cost(const rc_prob *p, int bit) {
    double p0 = (((uint32_t)p->fast + p->slow) >> 1) / 65536.0;
    if (p0 < 64 / 65536.0) p0 = 64 / 65536.0;
    if (p0 > 1 - 64 / 65536.0) p0 = 1 - 64 / 65536.0;
    return -log2(bit ? 1 - p0 : p0);
}

static double value_cost(const bc_ctx *c, int cls, nbhd n, int32_t v) {
    double b = bit_cost(&c->zero[cls][n.zctx], v != 0);
    if (!v) return b;
    b += bit_cost(&c->sign[cls][n.sctx], v < 0);
    uint32_t a = (uint32_t)iabs32(v);
    b += bit_cost(&c->gt1[cls][n.zctx], a > 1);
    if (a == 1) return b;
    b += bit_cost(&c->gt2[cls][n.zctx], a > 2);
    if (a == 2) return b;
    uint32_t r = a - 2;
    int k = 31 - __builtin_clz(r);
    for (int i = 0; i < k; i++) b += bit_cost(&c->eg[cls][n.egctx][i < BC_EGLEN ? i : BC_EGLEN - 1], 1);
    if (k < BC_MAXK) b += bit_cost(&c->eg[cls][n.egctx][k < BC_EGLEN ? k : BC_EGLEN - 1], 0);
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
                    double j = d + rdo->lambda * value_cost(c, cls, n, cand);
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

void bc_encode_ll(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w, uint32_t h,
                  int32_t *res) {
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            res[(size_t)y * w + x] = q[(size_t)y * w + x] - med(q, w, x, y);
    bc_encode_band(e, c, cls, res, w, h, NULL);
}

/* All residuals are decoded first (their contexts are other residuals),
 * then turned into values in raster order, where MED only reads positions
 * that are already values. */
int bc_decode_ll(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h) {
    int rc = bc_decode_band(d, c, cls, q, w, h, NULL);
    if (rc) return rc;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            int64_t v = (int64_t)q[(size_t)y * w + x] + med(q, w, x, y);
            if (v > INT32_MAX / 2 || v < -(INT32_MAX / 2)) return SRSW_ECORRUPT;
            q[(size_t)y * w + x] = (int32_t)v;
        }
    return SRSW_OK;
}
