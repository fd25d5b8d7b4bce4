/* dsp_simd.h - the plain C pieces that the SIMD tables (transform_avx2.c,
 * transform_sse41.c) share: which rows a kernel reads and with what
 * weights, and the scalar ends of their loops, in the reference's
 * arithmetic.  Private to src/lib/dsp. */
#ifndef SRSW_DSP_SIMD_H
#define SRSW_DSP_SIMD_H

#include "dsp.h"
#include "quant.h"

/* Row i of a synthesis along lanes whose six weights (48 P, 48 Q) are all
 * multiples of 6: the rows of `lanes` values it reads (as in the reference,
 * a zero weight past the band reads column 0) and the weights / 6, with
 * which x = (4 + sum w s) >> 3 exactly.  0 when a weight is not (the row
 * goes to the reference). */
typedef struct dsp_taps6 {
    const int32_t *s[6];
    int32_t w[6];
} dsp_taps6;

static inline int dsp_taps6_get(const tf_line *t, uint32_t i, const int32_t *c, const int32_t *e, size_t lanes,
                                dsp_taps6 *tp) {
    const tf_row *p = &t->p48[i], *q = &t->q48[i];
    for (int k = 0; k < 3; k++)
        if (p->w[k] % 6 || q->w[k] % 6) return 0;
    tp->s[0] = c + (size_t)p->col * lanes;
    tp->s[1] = p->w[1] ? tp->s[0] + lanes : tp->s[0];
    tp->s[2] = p->w[2] ? tp->s[0] + 2 * lanes : tp->s[0];
    tp->s[3] = e + (size_t)q->col * lanes;
    tp->s[4] = q->w[1] ? tp->s[3] + lanes : tp->s[3];
    tp->s[5] = q->w[2] ? tp->s[3] + 2 * lanes : tp->s[3];
    for (int k = 0; k < 3; k++) {
        tp->w[k] = p->w[k] / 6;
        tp->w[3 + k] = q->w[k] / 6;
    }
    return 1;
}

/* Lanes j .. lanes - 1 of that row, one at a time (int32: the caller's
 * clamp is at most TF_VMAX32). */
static inline void dsp_taps6_tail(const dsp_taps6 *tp, size_t j, size_t lanes, int32_t *xo, int32_t vmax) {
    for (; j < lanes; j++) {
        int32_t acc = 4;
        for (int k = 0; k < 6; k++) acc += tp->w[k] * tp->s[k][j];
        xo[j] = clamp_i32(acc >> 3, -vmax, vmax);
    }
}

/* The rows of the interior rule along lanes (find_interior) that a
 * vector loop reads for row 2j + odd: c[j], c[j+1], c[j+2], e[j-2],
 * e[j-1], e[j] (row r of the lanes at r * lanes); and lanes k .. lanes - 1
 * of it one at a time:
 *   x[2j]   = (4 + 4 c[j] + 4 c[j+1] + e[j-2] + 6 e[j-1] + e[j]) >> 3
 *   x[2j+1] = (4 + c[j] + 6 c[j+1] + c[j+2] - 4 e[j-1] - 4 e[j]) >> 3 */
typedef struct dsp_interior { const int32_t *c0, *c1, *c2, *em2, *em1, *e0; } dsp_interior;
static inline dsp_interior dsp_interior_rows(const int32_t *c, const int32_t *e, size_t lanes, uint32_t j) {
    dsp_interior r;
    r.c0 = c + (size_t)j * lanes; r.c1 = r.c0 + lanes; r.c2 = r.c1 + lanes;
    r.em2 = e + (size_t)(j - 2) * lanes; r.em1 = r.em2 + lanes; r.e0 = r.em1 + lanes;
    return r;
}
static inline void dsp_interior_tail(const dsp_interior *r, size_t k, size_t lanes, int odd, int32_t *xo,
                                     int32_t vmax) {
    for (; k < lanes; k++) {
        int32_t v = odd ? 4 + r->c0[k] + 6 * r->c1[k] + r->c2[k] - 4 * (r->em1[k] + r->e0[k])
                        : 4 + 4 * (r->c0[k] + r->c1[k]) + r->em2[k] + 6 * r->em1[k] + r->e0[k];
        xo[k] = clamp_i32(v >> 3, -vmax, vmax);
    }
}

/* Row jj of a coordinate change along lanes (tf_to_ortho, tf_from_ortho):
 * r changes by round((l1 r1 + l2 r2) / 2^24).  0 when both factors are 0
 * (the row stays). */
typedef struct dsp_lift_row {
    int64_t l1, l2;
    int32_t *r;
    const int32_t *r1, *r2;
} dsp_lift_row;

static inline int dsp_lift_row_get(const tf_ldl *f, uint32_t jj, int32_t *v, size_t lanes, dsp_lift_row *lr) {
    const uint32_t n = f->n;
    lr->l1 = jj + 1 < n ? f->l1[jj] : 0;
    lr->l2 = jj + 2 < n ? f->l2[jj] : 0;
    if (!lr->l1 && !lr->l2) return 0;
    lr->r = v + (size_t)jj * lanes;
    lr->r1 = lr->r + lanes;
    lr->r2 = jj + 2 < n ? lr->r + 2 * lanes : lr->r1;
    return 1;
}

static inline int64_t dsp_lift_at(const dsp_lift_row *lr, size_t k) {
    return fx_round_shift(lr->l1 * lr->r1[k] + lr->l2 * lr->r2[k], TF_FB);
}

/* Lanes k .. lanes - 1 of the decoder's step (r - lift, clamped) and of the
 * encoder's (r + lift). */
static inline void dsp_from_ortho_tail(const dsp_lift_row *lr, size_t k, size_t lanes, int32_t vmax) {
    for (; k < lanes; k++) lr->r[k] = clamp_i32((int64_t)lr->r[k] - dsp_lift_at(lr, k), -vmax, vmax);
}

static inline void dsp_to_ortho_tail(const dsp_lift_row *lr, size_t k, size_t lanes) {
    for (; k < lanes; k++) lr->r[k] += (int32_t)dsp_lift_at(lr, k);
}

/* Values i0 .. i1 - 1 of a dequantization, by the reference's formula. */
static inline void dsp_dequant_ref(const int32_t *q, size_t i0, size_t i1, uint64_t step, int rho, int32_t vmax,
                                   int32_t *out) {
    for (size_t i = i0; i < i1; i++) out[i] = clamp_i32(q_dequant(q[i], step, rho), -vmax, vmax);
}

/* Pixels done .. n - 1 of a store_row, through the reference. */
static inline void dsp_store_row_rest(const int32_t *const p[4], size_t done, size_t n, uint32_t C, int colour,
                                      int32_t maxv, uint8_t *out) {
    if (done >= n) return;
    const int32_t *rest[4] = {p[0] + done, C > 1 ? p[1] + done : NULL, C > 2 ? p[2] + done : NULL,
                              C > 3 ? p[3] + done : NULL};
    srsw_dsp_c.store_row(rest, n - done, C, colour, maxv, out + done * C * (maxv < 256 ? 1 : 2));
}

#endif
