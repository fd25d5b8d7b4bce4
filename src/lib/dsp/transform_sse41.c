/* transform_sse41.c - SSE4.1 kernels of the transform (4 x int32 lanes),
 * bit for bit those of the C reference (transform.c), for processors
 * without AVX2.  The arithmetic and its exactness arguments are those of
 * transform_avx2.c, on 128-bit vectors:
 *
 * Synthesis: rows whose six weights are multiples of 6 give exactly
 *     floor((24 + sum w v) / 48) = floor((4 + sum (w/6) v) / 8),
 * and with |v| <= TF_VMAX32 = 2^26 and sum |w/6| <= 16 that sum fits in
 * int32 lanes.  The other rows, and any call whose clamp is above
 * TF_VMAX32, go to the reference.
 * Coordinate change: the products l v need 64 bits (|l| < 2^24 in Q24),
 * formed with _mm_mul_epi32 on even and odd lanes; along rows (a
 * recurrence along the row) blocks of 4 rows are transposed so that the
 * rows become lanes.
 * Encoder analysis: the C reference (no SIMD version here). */
#include "dsp.h"
#include "dsp_simd.h"
#include "quant.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

#define SSE41 __attribute__((target("sse4.1")))
#define INLINE_SSE41 __attribute__((target("sse4.1"), always_inline)) static inline

SSE41 static inline __m128i clamp4(__m128i v, __m128i lo, __m128i hi) {
    return _mm_min_epi32(_mm_max_epi32(v, lo), hi);
}

static inline __m128i load4i(const int32_t *p) { return _mm_loadu_si128((const __m128i *)p); }
static inline void store4i(int32_t *p, __m128i v) { _mm_storeu_si128((__m128i *)p, v); }

/* ---- synthesis along lanes ----------------------------------------------- */

/* Row i = 2j + odd of the interior rule along lanes (dsp_interior_rows),
 * with shifts and adds instead of multiplications. */
SRSW_NO_COVERAGE SSE41
static void synth_lanes_interior(const int32_t *c, const int32_t *e, int32_t *xo, size_t lanes, uint32_t j,
                                 int odd, int32_t vmax) {
    const __m128i four = _mm_set1_epi32(4), hi = _mm_set1_epi32(vmax), lo = _mm_set1_epi32(-vmax);
    const dsp_interior r = dsp_interior_rows(c, e, lanes, j);
    size_t k = 0;
    for (; k + 4 <= lanes; k += 4) {
        __m128i v;
        if (!odd) {
            __m128i m = load4i(r.em1 + k);
            v = _mm_add_epi32(_mm_add_epi32(four, _mm_slli_epi32(_mm_add_epi32(load4i(r.c0 + k), load4i(r.c1 + k)), 2)),
                              _mm_add_epi32(_mm_add_epi32(load4i(r.em2 + k), load4i(r.e0 + k)),
                                            _mm_add_epi32(_mm_slli_epi32(m, 2), _mm_slli_epi32(m, 1))));
        } else {
            __m128i m = load4i(r.c1 + k);
            v = _mm_sub_epi32(_mm_add_epi32(_mm_add_epi32(four, _mm_add_epi32(load4i(r.c0 + k), load4i(r.c2 + k))),
                                            _mm_add_epi32(_mm_slli_epi32(m, 2), _mm_slli_epi32(m, 1))),
                              _mm_slli_epi32(_mm_add_epi32(load4i(r.em1 + k), load4i(r.e0 + k)), 2));
        }
        store4i(xo + k, clamp4(_mm_srai_epi32(v, 3), lo, hi));
    }
    dsp_interior_tail(&r, k, lanes, odd, xo, vmax);
}

SRSW_NO_COVERAGE SSE41
static void synth_lanes_sse41(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, size_t lanes,
                              uint32_t i0, uint32_t i1,
                              int32_t vmax) {
    if (vmax > TF_VMAX32) {
        dsp_synth_lanes_ref(t, c, e, x, lanes, i0, i1, vmax);
        return;
    }
    const __m128i four = _mm_set1_epi32(4), hi = _mm_set1_epi32(vmax), lo = _mm_set1_epi32(-vmax);
    for (uint32_t i = i0; i < i1; i++) {
        int32_t *xo = x + (size_t)(i - i0) * lanes;
        if (i >= 2 * t->int_lo && i < 2 * t->int_hi) {
            synth_lanes_interior(c, e, xo, lanes, i >> 1, i & 1, vmax);
            continue;
        }
        dsp_taps6 tp;
        if (!dsp_taps6_get(t, i, c, e, lanes, &tp)) {
            tf_synth_rows(t, i, i + 1, c, e, xo, lanes, (ptrdiff_t)lanes, (ptrdiff_t)lanes, 0, vmax);
            continue;
        }
        __m128i W[6];
        for (int k = 0; k < 6; k++) W[k] = _mm_set1_epi32(tp.w[k]);
        size_t j = 0;
        for (; j + 4 <= lanes; j += 4) {
            __m128i acc = four;
            for (int k = 0; k < 6; k++)
                if (tp.w[k]) acc = _mm_add_epi32(acc, _mm_mullo_epi32(W[k], load4i(tp.s[k] + j)));
            store4i(xo + j, clamp4(_mm_srai_epi32(acc, 3), lo, hi));
        }
        dsp_taps6_tail(&tp, j, lanes, xo, vmax);
    }
}

/* ---- synthesis of one line -------------------------------------------------- */

/* Rows 2j, 2j+1 of the interior rule, 4 values of j at once:
 *   x[2j]   = (4 + 4 c[j] + 4 c[j+1] + e[j-2] + 6 e[j-1] + e[j]) >> 3
 *   x[2j+1] = (4 + c[j] + 6 c[j+1] + c[j+2] - 4 e[j-1] - 4 e[j]) >> 3 */
SRSW_NO_COVERAGE SSE41
static void synth_row_sse41(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, int32_t vmax) {
    if (vmax > TF_VMAX32 || t->int_hi < t->int_lo + 4) {
        tf_synth(t, c, e, x, 1, 1, 1, 1, vmax);
        return;
    }
    const __m128i four = _mm_set1_epi32(4), hi = _mm_set1_epi32(vmax), lo = _mm_set1_epi32(-vmax);
    uint32_t j = t->int_lo;
    tf_synth_rows1(t, 0, 2 * j, c, e, x, vmax);
    /* the last block ends at int_hi, overlapping the one before it (same
     * values again) rather than leaving up to 3 j to the reference */
    for (uint32_t jn = j; j < t->int_hi; j = jn) {
        jn = j + 4;
        if (jn > t->int_hi) { j = t->int_hi - 4; jn = t->int_hi; }
        __m128i c0 = load4i(c + j), c1 = load4i(c + j + 1), c2 = load4i(c + j + 2);
        __m128i em2 = load4i(e + j - 2), em1 = load4i(e + j - 1), e0 = load4i(e + j);
        __m128i six_em1 = _mm_add_epi32(_mm_slli_epi32(em1, 2), _mm_slli_epi32(em1, 1));
        __m128i six_c1 = _mm_add_epi32(_mm_slli_epi32(c1, 2), _mm_slli_epi32(c1, 1));
        __m128i ev = _mm_add_epi32(_mm_add_epi32(four, _mm_slli_epi32(_mm_add_epi32(c0, c1), 2)),
                                   _mm_add_epi32(_mm_add_epi32(em2, e0), six_em1));
        __m128i od = _mm_sub_epi32(_mm_add_epi32(_mm_add_epi32(four, six_c1), _mm_add_epi32(c0, c2)),
                                   _mm_slli_epi32(_mm_add_epi32(em1, e0), 2));
        ev = clamp4(_mm_srai_epi32(ev, 3), lo, hi);
        od = clamp4(_mm_srai_epi32(od, 3), lo, hi);
        store4i(x + 2 * j, _mm_unpacklo_epi32(ev, od));
        store4i(x + 2 * j + 4, _mm_unpackhi_epi32(ev, od));
    }
    tf_synth_rows1(t, 2 * t->int_hi, t->m, c, e, x, vmax);
}

/* ---- coordinate change ---------------------------------------------------------- */

/* round((l1 r1 + l2 r2) / 2^24) for 4 lanes, to 32 bits as the reference's
 * int32 conversion: bits 24..55 of each 64-bit sum (|l| < 2^24, so for any
 * int32 r the sum fits in 57 bits).  Even lanes shift right by 24, odd
 * lanes left by 8. */
SSE41 static inline __m128i lift4(__m128i r1, __m128i r2, __m128i L1, __m128i L2) {
    const __m128i half = _mm_set1_epi64x((int64_t)1 << (TF_FB - 1));
    __m128i pe = _mm_add_epi64(_mm_mul_epi32(r1, L1), _mm_mul_epi32(r2, L2));
    __m128i po = _mm_add_epi64(_mm_mul_epi32(_mm_srli_epi64(r1, 32), L1), _mm_mul_epi32(_mm_srli_epi64(r2, 32), L2));
    pe = _mm_srli_epi64(_mm_add_epi64(pe, half), TF_FB);
    po = _mm_slli_epi64(_mm_add_epi64(po, half), 32 - TF_FB);
    return _mm_blend_epi16(pe, po, 0xCC);
}

/* decoder: r - lift, clamped (|r| <= 2^26 and |lift| < 2^27: no overflow) */
SSE41 static inline __m128i ortho4(__m128i r, __m128i r1, __m128i r2, __m128i L1, __m128i L2, __m128i lo,
                                   __m128i hi) {
    return clamp4(_mm_sub_epi32(r, lift4(r1, r2, L1, L2)), lo, hi);
}

SRSW_NO_COVERAGE SSE41
static void from_ortho_lanes_sse41(const tf_ldl *f, int32_t *v, size_t lanes, int32_t vmax) {
    if (vmax > TF_VMAX32) { tf_from_ortho(f, v, lanes, (ptrdiff_t)lanes, vmax); return; }
    const __m128i hi = _mm_set1_epi32(vmax), lo = _mm_set1_epi32(-vmax);
    uint32_t n = f->n;
    for (uint32_t jj = n; jj-- > 0;) {
        dsp_lift_row lr;
        if (!dsp_lift_row_get(f, jj, v, lanes, &lr)) continue;
        const __m128i L1 = _mm_set1_epi32((int32_t)lr.l1), L2 = _mm_set1_epi32((int32_t)lr.l2);
        size_t k = 0;
        for (; k + 4 <= lanes; k += 4)
            store4i(lr.r + k, ortho4(load4i(lr.r + k), load4i(lr.r1 + k), load4i(lr.r2 + k), L1, L2, lo, hi));
        dsp_from_ortho_tail(&lr, k, lanes, vmax);
    }
}

SSE41 static inline void transpose4(__m128i r[4]) {
    __m128i t0 = _mm_unpacklo_epi32(r[0], r[1]), t1 = _mm_unpackhi_epi32(r[0], r[1]);
    __m128i t2 = _mm_unpacklo_epi32(r[2], r[3]), t3 = _mm_unpackhi_epi32(r[2], r[3]);
    r[0] = _mm_unpacklo_epi64(t0, t2);
    r[1] = _mm_unpackhi_epi64(t0, t2);
    r[2] = _mm_unpacklo_epi64(t1, t3);
    r[3] = _mm_unpackhi_epi64(t1, t3);
}

/* 4 rows of n values (stride apart) <-> n rows of 4 lanes in tmp, the
 * rows of tmp ls values apart (4, or 8 for two blocks side by side). */
SRSW_NO_COVERAGE SSE41
static void rows_to_lanes_ls(const int32_t *v, size_t stride, uint32_t n, int32_t *tmp, size_t ls) {
    uint32_t k = 0;
    for (; k + 4 <= n; k += 4) {
        __m128i r[4];
        for (int i = 0; i < 4; i++) r[i] = load4i(v + (size_t)i * stride + k);
        transpose4(r);
        for (int i = 0; i < 4; i++) store4i(tmp + (size_t)(k + i) * ls, r[i]);
    }
    for (; k < n; k++)
        for (int i = 0; i < 4; i++) tmp[(size_t)k * ls + i] = v[(size_t)i * stride + k];
}

SRSW_NO_COVERAGE SSE41
static void lanes_to_rows_ls(const int32_t *tmp, uint32_t n, int32_t *v, size_t stride, size_t ls) {
    uint32_t k = 0;
    for (; k + 4 <= n; k += 4) {
        __m128i r[4];
        for (int i = 0; i < 4; i++) r[i] = load4i(tmp + (size_t)(k + i) * ls);
        transpose4(r);
        for (int i = 0; i < 4; i++) store4i(v + (size_t)i * stride + k, r[i]);
    }
    for (; k < n; k++)
        for (int i = 0; i < 4; i++) v[(size_t)i * stride + k] = tmp[(size_t)k * ls + i];
}

/* The back-substitution of nb blocks of 4 lanes (tmp, block b at
 * tmp + b * 4 n): each step needs the two results before it, so they stay in
 * registers, and nb independent blocks hide the latency of that chain. */
INLINE_SSE41 void from_ortho_blocks(const tf_ldl *f, int32_t *tmp, const int nb, int32_t vmax) {
    const __m128i hi = _mm_set1_epi32(vmax), lo = _mm_set1_epi32(-vmax);
    const uint32_t n = f->n;
    __m128i r1[4], r2[4];
    for (int b = 0; b < nb; b++) r1[b] = r2[b] = load4i(tmp + b * 4 * (size_t)n + (size_t)(n - 1) * 4);
    for (uint32_t jj = n - 1; jj-- > 0;) {
        int64_t l1 = f->l1[jj], l2 = jj + 2 < n ? f->l2[jj] : 0;
        const __m128i L1 = _mm_set1_epi32((int32_t)l1), L2 = _mm_set1_epi32((int32_t)l2);
        for (int b = 0; b < nb; b++) {
            int32_t *r = tmp + b * 4 * (size_t)n + (size_t)jj * 4;
            __m128i v = load4i(r);
            if (l1 || l2) {
                v = ortho4(v, r1[b], r2[b], L1, L2, lo, hi);
                store4i(r, v);
            }
            r2[b] = r1[b];
            r1[b] = v;
        }
    }
}

/* nb blocks of 4 rows from v (stride apart) through tmp (block b at
 * tmp + b * 4 n) and back. */
INLINE_SSE41 void from_ortho_rows_nb(const tf_ldl *f, int32_t *v, size_t stride, int32_t vmax, int32_t *tmp,
                                     const int nb) {
    const size_t n = f->n;
    for (int b = 0; b < nb; b++) rows_to_lanes_ls(v + (size_t)(4 * b) * stride, stride, f->n, tmp + 4 * b * n, 4);
    from_ortho_blocks(f, tmp, nb, vmax);
    for (int b = 0; b < nb; b++) lanes_to_rows_ls(tmp + 4 * b * n, f->n, v + (size_t)(4 * b) * stride, stride, 4);
}

/* Rows in blocks of 16, 8, then 4, transposed into lanes (tmp: 16 n values). */
SRSW_NO_COVERAGE SSE41
static void from_ortho_rows_sse41(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t vmax,
                                  int32_t *tmp) {
    uint32_t y = 0;
    if (vmax <= TF_VMAX32 && f->n >= 2) {
        for (; y + 16 <= rows; y += 16) from_ortho_rows_nb(f, v + (size_t)y * stride, stride, vmax, tmp, 4);
        for (; y + 8 <= rows; y += 8) from_ortho_rows_nb(f, v + (size_t)y * stride, stride, vmax, tmp, 2);
        for (; y + 4 <= rows; y += 4) from_ortho_rows_nb(f, v + (size_t)y * stride, stride, vmax, tmp, 1);
    }
    for (; y < rows; y++) tf_from_ortho(f, v + (size_t)y * stride, 1, 1, vmax);
}

/* Encoder: r + lift along lanes, rows in increasing order (tf_to_ortho). */
SRSW_NO_COVERAGE SSE41
static void to_ortho_lanes_sse41(const tf_ldl *f, int32_t *v, size_t lanes) {
    uint32_t n = f->n;
    for (uint32_t jj = 0; jj < n; jj++) {
        dsp_lift_row lr;
        if (!dsp_lift_row_get(f, jj, v, lanes, &lr)) continue;
        const __m128i L1 = _mm_set1_epi32((int32_t)lr.l1), L2 = _mm_set1_epi32((int32_t)lr.l2);
        size_t k = 0;
        for (; k + 4 <= lanes; k += 4)
            store4i(lr.r + k, _mm_add_epi32(load4i(lr.r + k), lift4(load4i(lr.r1 + k), load4i(lr.r2 + k), L1, L2)));
        dsp_to_ortho_tail(&lr, k, lanes);
    }
}

/* Rows in blocks of 8 (two blocks of 4 side by side: rows of 8 lanes in
 * tmp, 8 n values), then 4. */
SRSW_NO_COVERAGE SSE41
static void to_ortho_rows_sse41(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t *tmp) {
    uint32_t y = 0;
    for (; y + 8 <= rows; y += 8) {
        for (int b = 0; b < 2; b++) rows_to_lanes_ls(v + (size_t)(y + 4 * b) * stride, stride, f->n, tmp + 4 * b, 8);
        to_ortho_lanes_sse41(f, tmp, 8);
        for (int b = 0; b < 2; b++) lanes_to_rows_ls(tmp + 4 * b, f->n, v + (size_t)(y + 4 * b) * stride, stride, 8);
    }
    for (; y + 4 <= rows; y += 4) {
        rows_to_lanes_ls(v + (size_t)y * stride, stride, f->n, tmp, 4);
        to_ortho_lanes_sse41(f, tmp, 4);
        lanes_to_rows_ls(tmp, f->n, v + (size_t)y * stride, stride, 4);
    }
    for (; y < rows; y++) tf_to_ortho(f, v + (size_t)y * stride, 1, 1);
}

/* ---- dequantization ------------------------------------------------------------- */

/* |c| = ((64 |q| + rho) s + 2^13) >> 14, clamped to vmax, sign of q.  With
 * |q| <= 2^20 and s < 2^32 the product fits in 64 bits and needs no
 * saturation test (the reference's saturation at INT32_MAX / 4 lies above
 * vmax); blocks with larger values (corrupt data only) take the reference
 * formula.  SSE4.1 has no 64-bit compare: a result whose high 32 bits are
 * not zero is above vmax, otherwise its low 32 bits are compared unsigned.
 * Zeros need no test (the sign of 0 gives 0); skipping blocks of 4 zeros
 * cost more in mispredictions than it saved on sparse bands. */
SRSW_NO_COVERAGE SSE41
static void dequant_sse41(const int32_t *q, size_t n, uint64_t step, int rho, int32_t vmax, int32_t *out) {
    if (vmax > TF_VMAX32 || step >= ((uint64_t)1 << 32)) {
        srsw_dsp_c.dequant(q, n, step, rho, vmax, out);
        return;
    }
    const __m128i zero = _mm_setzero_si128(), lim = _mm_set1_epi32(1 << 20);
    const __m128i RHO = _mm_set1_epi32(rho), S = _mm_set1_epi64x((int64_t)step);
    const __m128i half = _mm_set1_epi64x(1 << 13), VM = _mm_set1_epi32(vmax);
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        __m128i v = load4i(q + i);
        __m128i a = _mm_abs_epi32(v);
        __m128i big = _mm_or_si128(_mm_cmpgt_epi32(a, lim), _mm_cmpgt_epi32(zero, a));
        if (!_mm_testz_si128(big, big)) {
            dsp_dequant_ref(q, i, i + 4, step, rho, vmax, out);
            continue;
        }
        __m128i m = _mm_max_epi32(_mm_add_epi32(_mm_slli_epi32(a, 6), RHO), zero);
        __m128i pe = _mm_srli_epi64(_mm_add_epi64(_mm_mul_epu32(m, S), half), 14);
        __m128i po = _mm_srli_epi64(_mm_add_epi64(_mm_mul_epu32(_mm_srli_epi64(m, 32), S), half), 14);
        __m128i low = _mm_blend_epi16(pe, _mm_slli_epi64(po, 32), 0xCC);
        __m128i high = _mm_blend_epi16(_mm_srli_epi64(pe, 32), po, 0xCC);
        __m128i mag = _mm_blendv_epi8(VM, _mm_min_epu32(low, VM), _mm_cmpeq_epi32(high, zero));
        store4i(out + i, _mm_sign_epi32(mag, v));
    }
    dsp_dequant_ref(q, i, n, step, rho, vmax, out);
}

/* ---- output samples ------------------------------------------------------------ */

/* RGB, 8 bits: YCoCg-R inverse and clamp on 4 pixels, packed as 4-byte
 * pixels, then compacted to 3 bytes per pixel.  Each block is stored as 16
 * bytes of which 12 count: a block needs 2 more pixels after its 4, so
 * that the 4 extra bytes land on pixels still to come. */
SRSW_NO_COVERAGE SSE41
static size_t store_rgb8(const int32_t *const p[4], size_t n, uint8_t *out) {
    const __m128i zero = _mm_setzero_si128(), top = _mm_set1_epi32(255);
    const __m128i pick = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
    size_t i = 0;
    for (; i + 6 <= n; i += 4) {
        __m128i y = load4i(p[0] + i), co = load4i(p[1] + i), cg = load4i(p[2] + i);
        __m128i t = _mm_sub_epi32(y, _mm_srai_epi32(cg, 1));
        __m128i g = _mm_add_epi32(cg, t);
        __m128i b = _mm_sub_epi32(t, _mm_srai_epi32(co, 1));
        __m128i r = _mm_add_epi32(b, co);
        r = clamp4(r, zero, top);
        g = clamp4(g, zero, top);
        b = clamp4(b, zero, top);
        __m128i px = _mm_or_si128(r, _mm_or_si128(_mm_slli_epi32(g, 8), _mm_slli_epi32(b, 16)));
        _mm_storeu_si128((__m128i *)(out + 3 * i), _mm_shuffle_epi8(px, pick));
    }
    return i;
}

/* One channel, 8 bits: 16 pixels at a time; the two saturating packs
 * (int32 to int16, int16 to uint8) are exactly the clamp to 0..255. */
SRSW_NO_COVERAGE SSE41
static size_t store_gray8(const int32_t *src, size_t n, uint8_t *out) {
    size_t i = 0;
    for (; i + 16 <= n; i += 16) {
        __m128i a = _mm_packs_epi32(load4i(src + i), load4i(src + i + 4));
        __m128i b = _mm_packs_epi32(load4i(src + i + 8), load4i(src + i + 12));
        _mm_storeu_si128((__m128i *)(out + i), _mm_packus_epi16(a, b));
    }
    return i;
}

SRSW_NO_COVERAGE SSE41
static void store_row_sse41(const int32_t *const p[4], size_t n, uint32_t C, int colour, int32_t maxv,
                            uint8_t *out) {
    size_t done = 0;
    if (maxv == 255 && colour && C == 3) done = store_rgb8(p, n, out);
    else if (maxv == 255 && C == 1) done = store_gray8(p[0], n, out);
    dsp_store_row_rest(p, done, n, C, colour, maxv, out);
}

/* ---- the table ------------------------------------------------------------------ */

/* The encoder's analysis is the reference's (tf_analyze_lanes; rows one at
 * a time through it). */
static void analyze_rows_ref(const tf_line *t, const int32_t *x, ptrdiff_t xs, uint32_t rows, int32_t *c,
                             ptrdiff_t cs, int32_t *e, ptrdiff_t es, double *work, int32_t *tmp) {
    srsw_dsp_c.analyze_rows(t, x, xs, rows, c, cs, e, es, work, tmp);
}

static const srsw_dsp dsp_sse41 = {"sse41", synth_lanes_sse41, synth_row_sse41, from_ortho_lanes_sse41,
                                   from_ortho_rows_sse41, dequant_sse41, tf_analyze_lanes, analyze_rows_ref,
                                   to_ortho_lanes_sse41, to_ortho_rows_sse41, store_row_sse41};

const srsw_dsp *srsw_dsp_sse41(void) {
    __builtin_cpu_init();
    return __builtin_cpu_supports("sse4.1") ? &dsp_sse41 : NULL;
}
#endif
