/* transform_avx2.c - AVX2 kernels of the transform, bit for bit those of
 * the C reference (transform.c).
 *
 * Synthesis: a row of 48 P and 48 Q whose six weights are multiples of 6
 * (all but a few rows at each end of a line) gives exactly
 *     floor((24 + sum w v) / 48) = floor((4 + sum (w/6) v) / 8),
 * and with |v| <= TF_VMAX32 = 2^26 and sum |w/6| <= 16 that sum fits in
 * int32 lanes.  The other rows, and any call whose clamp is above
 * TF_VMAX32 (format version 1, depths above 12), go to the reference.
 * Coordinate change: the products l v need 64 bits (|l| < 2^24 in Q24), so
 * they are formed with _mm256_mul_epi32 on even and odd lanes; along rows
 * (a recurrence along the row) blocks of 8 rows are transposed so that the
 * rows become lanes. */
#include "dsp.h"
#include "dsp_simd.h"
#include "quant.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>

#define AVX2 __attribute__((target("avx2")))
#define INLINE_AVX2 __attribute__((target("avx2"), always_inline)) static inline

AVX2 static inline __m256i clamp8(__m256i v, __m256i lo, __m256i hi) {
    return _mm256_min_epi32(_mm256_max_epi32(v, lo), hi);
}

/* ---- synthesis along lanes ----------------------------------------------- */

/* Row i = 2j + odd of the interior rule along lanes (dsp_interior_rows),
 * with shifts and adds instead of multiplications, as synth_row_avx2. */
SRSW_NO_COVERAGE AVX2
static void synth_lanes_interior(const int32_t *c, const int32_t *e, int32_t *xo, size_t lanes, uint32_t j,
                                 int odd, int32_t vmax) {
    const __m256i four = _mm256_set1_epi32(4), hi = _mm256_set1_epi32(vmax), lo = _mm256_set1_epi32(-vmax);
    const dsp_interior r = dsp_interior_rows(c, e, lanes, j);
#define LD(p) _mm256_loadu_si256((const __m256i *)((p) + k))
    size_t k = 0;
    for (; k + 8 <= lanes; k += 8) {
        __m256i v;
        if (!odd) {
            __m256i m = LD(r.em1);
            v = _mm256_add_epi32(_mm256_add_epi32(four, _mm256_slli_epi32(_mm256_add_epi32(LD(r.c0), LD(r.c1)), 2)),
                                 _mm256_add_epi32(_mm256_add_epi32(LD(r.em2), LD(r.e0)),
                                                  _mm256_add_epi32(_mm256_slli_epi32(m, 2), _mm256_slli_epi32(m, 1))));
        } else {
            __m256i m = LD(r.c1);
            v = _mm256_sub_epi32(_mm256_add_epi32(_mm256_add_epi32(four, _mm256_add_epi32(LD(r.c0), LD(r.c2))),
                                                  _mm256_add_epi32(_mm256_slli_epi32(m, 2), _mm256_slli_epi32(m, 1))),
                                 _mm256_slli_epi32(_mm256_add_epi32(LD(r.em1), LD(r.e0)), 2));
        }
        _mm256_storeu_si256((__m256i *)(xo + k), clamp8(_mm256_srai_epi32(v, 3), lo, hi));
    }
#undef LD
    dsp_interior_tail(&r, k, lanes, odd, xo, vmax);
}

SRSW_NO_COVERAGE AVX2
static void synth_lanes_avx2(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, size_t lanes,
                             uint32_t i0, uint32_t i1,
                             int32_t vmax) {
    if (vmax > TF_VMAX32) {
        dsp_synth_lanes_ref(t, c, e, x, lanes, i0, i1, vmax);
        return;
    }
    const __m256i four = _mm256_set1_epi32(4), hi = _mm256_set1_epi32(vmax), lo = _mm256_set1_epi32(-vmax);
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
        __m256i W[6];
        for (int k = 0; k < 6; k++) W[k] = _mm256_set1_epi32(tp.w[k]);
        size_t j = 0;
        for (; j + 8 <= lanes; j += 8) {
            __m256i acc = four;
            for (int k = 0; k < 6; k++)
                if (tp.w[k]) acc = _mm256_add_epi32(acc, _mm256_mullo_epi32(W[k], _mm256_loadu_si256((const __m256i *)(tp.s[k] + j))));
            _mm256_storeu_si256((__m256i *)(xo + j), clamp8(_mm256_srai_epi32(acc, 3), lo, hi));
        }
        dsp_taps6_tail(&tp, j, lanes, xo, vmax);
    }
}

/* ---- synthesis of one line -------------------------------------------------- */

/* Rows 2j, 2j+1 of the interior rule, 8 values of j at once:
 *   x[2j]   = (4 + 4 c[j] + 4 c[j+1] + e[j-2] + 6 e[j-1] + e[j]) >> 3
 *   x[2j+1] = (4 + c[j] + 6 c[j+1] + c[j+2] - 4 e[j-1] - 4 e[j]) >> 3 */
SRSW_NO_COVERAGE AVX2
static void synth_row_avx2(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, int32_t vmax) {
    if (vmax > TF_VMAX32 || t->int_hi < t->int_lo + 8) {
        tf_synth(t, c, e, x, 1, 1, 1, 1, vmax);
        return;
    }
    const __m256i four = _mm256_set1_epi32(4), hi = _mm256_set1_epi32(vmax), lo = _mm256_set1_epi32(-vmax);
    uint32_t j = t->int_lo;
    tf_synth_rows1(t, 0, 2 * j, c, e, x, vmax);
    /* the last block ends at int_hi, overlapping the one before it (same
     * values again) rather than leaving up to 7 j to the reference */
    for (uint32_t jn = j; j < t->int_hi; j = jn) {
        jn = j + 8;
        if (jn > t->int_hi) { j = t->int_hi - 8; jn = t->int_hi; }
        __m256i c0 = _mm256_loadu_si256((const __m256i *)(c + j));
        __m256i c1 = _mm256_loadu_si256((const __m256i *)(c + j + 1));
        __m256i c2 = _mm256_loadu_si256((const __m256i *)(c + j + 2));
        __m256i em2 = _mm256_loadu_si256((const __m256i *)(e + j - 2));
        __m256i em1 = _mm256_loadu_si256((const __m256i *)(e + j - 1));
        __m256i e0 = _mm256_loadu_si256((const __m256i *)(e + j));
        __m256i six_em1 = _mm256_add_epi32(_mm256_slli_epi32(em1, 2), _mm256_slli_epi32(em1, 1));
        __m256i six_c1 = _mm256_add_epi32(_mm256_slli_epi32(c1, 2), _mm256_slli_epi32(c1, 1));
        __m256i ev = _mm256_add_epi32(_mm256_add_epi32(four, _mm256_slli_epi32(_mm256_add_epi32(c0, c1), 2)),
                                      _mm256_add_epi32(_mm256_add_epi32(em2, e0), six_em1));
        __m256i od = _mm256_sub_epi32(_mm256_add_epi32(_mm256_add_epi32(four, six_c1), _mm256_add_epi32(c0, c2)),
                                      _mm256_slli_epi32(_mm256_add_epi32(em1, e0), 2));
        ev = clamp8(_mm256_srai_epi32(ev, 3), lo, hi);
        od = clamp8(_mm256_srai_epi32(od, 3), lo, hi);
        __m256i a = _mm256_unpacklo_epi32(ev, od), b = _mm256_unpackhi_epi32(ev, od);
        _mm256_storeu_si256((__m256i *)(x + 2 * j), _mm256_permute2x128_si256(a, b, 0x20));
        _mm256_storeu_si256((__m256i *)(x + 2 * j + 8), _mm256_permute2x128_si256(a, b, 0x31));
    }
    tf_synth_rows1(t, 2 * t->int_hi, t->m, c, e, x, vmax);
}

/* ---- coordinate change ---------------------------------------------------------- */

/* round((l1 r1 + l2 r2) / 2^24) for 8 lanes.  The sum fits in 52 bits; a
 * logical shift of it keeps the right low 32 bits. */
AVX2 static inline __m256i lift8(__m256i r1, __m256i r2, __m256i L1, __m256i L2) {
    const __m256i half = _mm256_set1_epi64x((int64_t)1 << (TF_FB - 1));
    __m256i pe = _mm256_add_epi64(_mm256_mul_epi32(r1, L1), _mm256_mul_epi32(r2, L2));
    __m256i po = _mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(r1, 32), L1),
                                  _mm256_mul_epi32(_mm256_srli_epi64(r2, 32), L2));
    pe = _mm256_srli_epi64(_mm256_add_epi64(pe, half), TF_FB);
    po = _mm256_slli_epi64(_mm256_srli_epi64(_mm256_add_epi64(po, half), TF_FB), 32);
    return _mm256_blend_epi32(pe, po, 0xAA);
}

/* decoder: r - lift, clamped */
AVX2 static inline __m256i ortho8(__m256i r, __m256i r1, __m256i r2, __m256i L1, __m256i L2, __m256i lo,
                                  __m256i hi) {
    return clamp8(_mm256_sub_epi32(r, lift8(r1, r2, L1, L2)), lo, hi);
}

SRSW_NO_COVERAGE AVX2
static void from_ortho_lanes_avx2(const tf_ldl *f, int32_t *v, size_t lanes, int32_t vmax) {
    if (vmax > TF_VMAX32) { tf_from_ortho(f, v, lanes, (ptrdiff_t)lanes, vmax); return; }
    const __m256i hi = _mm256_set1_epi32(vmax), lo = _mm256_set1_epi32(-vmax);
    uint32_t n = f->n;
    for (uint32_t jj = n; jj-- > 0;) {
        dsp_lift_row lr;
        if (!dsp_lift_row_get(f, jj, v, lanes, &lr)) continue;
        const __m256i L1 = _mm256_set1_epi32((int32_t)lr.l1), L2 = _mm256_set1_epi32((int32_t)lr.l2);
        size_t k = 0;
        for (; k + 8 <= lanes; k += 8) {
            __m256i a = _mm256_loadu_si256((const __m256i *)(lr.r + k));
            __m256i a1 = _mm256_loadu_si256((const __m256i *)(lr.r1 + k));
            __m256i a2 = _mm256_loadu_si256((const __m256i *)(lr.r2 + k));
            _mm256_storeu_si256((__m256i *)(lr.r + k), ortho8(a, a1, a2, L1, L2, lo, hi));
        }
        dsp_from_ortho_tail(&lr, k, lanes, vmax);
    }
}

AVX2 static inline void transpose8(__m256i r[8]) {
    __m256i t[8], u[8];
    for (int i = 0; i < 4; i++) {
        t[2 * i] = _mm256_unpacklo_epi32(r[2 * i], r[2 * i + 1]);
        t[2 * i + 1] = _mm256_unpackhi_epi32(r[2 * i], r[2 * i + 1]);
    }
    for (int i = 0; i < 2; i++) {
        u[4 * i] = _mm256_unpacklo_epi64(t[4 * i], t[4 * i + 2]);
        u[4 * i + 1] = _mm256_unpackhi_epi64(t[4 * i], t[4 * i + 2]);
        u[4 * i + 2] = _mm256_unpacklo_epi64(t[4 * i + 1], t[4 * i + 3]);
        u[4 * i + 3] = _mm256_unpackhi_epi64(t[4 * i + 1], t[4 * i + 3]);
    }
    for (int i = 0; i < 4; i++) {
        r[i] = _mm256_permute2x128_si256(u[i], u[i + 4], 0x20);
        r[i + 4] = _mm256_permute2x128_si256(u[i], u[i + 4], 0x31);
    }
}

/* 8 rows of n values (stride apart) <-> n rows of 8 lanes in tmp, the
 * rows of tmp ls values apart (8, or 16 for two blocks side by side). */
SRSW_NO_COVERAGE AVX2
static void rows_to_lanes_ls(const int32_t *v, size_t stride, uint32_t n, int32_t *tmp, size_t ls) {
    uint32_t k = 0;
    for (; k + 8 <= n; k += 8) {
        __m256i r[8];
        for (int i = 0; i < 8; i++) r[i] = _mm256_loadu_si256((const __m256i *)(v + (size_t)i * stride + k));
        transpose8(r);
        for (int i = 0; i < 8; i++) _mm256_storeu_si256((__m256i *)(tmp + (size_t)(k + i) * ls), r[i]);
    }
    for (; k < n; k++)
        for (int i = 0; i < 8; i++) tmp[(size_t)k * ls + i] = v[(size_t)i * stride + k];
}

SRSW_NO_COVERAGE AVX2
static void lanes_to_rows_ls(const int32_t *tmp, uint32_t n, int32_t *v, size_t stride, size_t ls) {
    uint32_t k = 0;
    for (; k + 8 <= n; k += 8) {
        __m256i r[8];
        for (int i = 0; i < 8; i++) r[i] = _mm256_loadu_si256((const __m256i *)(tmp + (size_t)(k + i) * ls));
        transpose8(r);
        for (int i = 0; i < 8; i++) _mm256_storeu_si256((__m256i *)(v + (size_t)i * stride + k), r[i]);
    }
    for (; k < n; k++)
        for (int i = 0; i < 8; i++) v[(size_t)i * stride + k] = tmp[(size_t)k * ls + i];
}

AVX2 static void rows_to_lanes(const int32_t *v, size_t stride, uint32_t n, int32_t *tmp) {
    rows_to_lanes_ls(v, stride, n, tmp, 8);
}

AVX2 static void lanes_to_rows(const int32_t *tmp, uint32_t n, int32_t *v, size_t stride) {
    lanes_to_rows_ls(tmp, n, v, stride, 8);
}

/* The back-substitution of nb blocks of 8 lanes (tmp, block b at
 * tmp + b * 8 n): each step needs the two results before it, so they stay in
 * registers, and nb independent blocks hide the latency of that chain. */
INLINE_AVX2 void from_ortho_blocks(const tf_ldl *f, int32_t *tmp, const int nb, int32_t vmax) {
    const __m256i hi = _mm256_set1_epi32(vmax), lo = _mm256_set1_epi32(-vmax);
    const uint32_t n = f->n;
    __m256i r1[2], r2[2];
    for (int b = 0; b < nb; b++) r1[b] = r2[b] = _mm256_loadu_si256((const __m256i *)(tmp + b * 8 * (size_t)n + (size_t)(n - 1) * 8));
    for (uint32_t jj = n - 1; jj-- > 0;) {
        int64_t l1 = f->l1[jj], l2 = jj + 2 < n ? f->l2[jj] : 0;
        const __m256i L1 = _mm256_set1_epi32((int32_t)l1), L2 = _mm256_set1_epi32((int32_t)l2);
        for (int b = 0; b < nb; b++) {
            int32_t *r = tmp + b * 8 * (size_t)n + (size_t)jj * 8;
            __m256i v = _mm256_loadu_si256((const __m256i *)r);
            if (l1 || l2) {
                v = ortho8(v, r1[b], r2[b], L1, L2, lo, hi);
                _mm256_storeu_si256((__m256i *)r, v);
            }
            r2[b] = r1[b];
            r1[b] = v;
        }
    }
}

/* Rows in blocks of 16 (then 8), transposed into lanes (tmp: 16 n values). */
SRSW_NO_COVERAGE AVX2
static void from_ortho_rows_avx2(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t vmax,
                                 int32_t *tmp) {
    uint32_t y = 0;
    const size_t n = f->n;
    if (vmax <= TF_VMAX32 && n >= 2) {
        for (; y + 16 <= rows; y += 16) {
            rows_to_lanes(v + (size_t)y * stride, stride, f->n, tmp);
            rows_to_lanes(v + (size_t)(y + 8) * stride, stride, f->n, tmp + 8 * n);
            from_ortho_blocks(f, tmp, 2, vmax);
            lanes_to_rows(tmp, f->n, v + (size_t)y * stride, stride);
            lanes_to_rows(tmp + 8 * n, f->n, v + (size_t)(y + 8) * stride, stride);
        }
        for (; y + 8 <= rows; y += 8) {
            rows_to_lanes(v + (size_t)y * stride, stride, f->n, tmp);
            from_ortho_blocks(f, tmp, 1, vmax);
            lanes_to_rows(tmp, f->n, v + (size_t)y * stride, stride);
        }
    }
    for (; y < rows; y++) tf_from_ortho(f, v + (size_t)y * stride, 1, 1, vmax);
}

/* Encoder: r + lift along lanes, rows in increasing order (tf_to_ortho). */
SRSW_NO_COVERAGE AVX2
static void to_ortho_lanes_avx2(const tf_ldl *f, int32_t *v, size_t lanes) {
    uint32_t n = f->n;
    for (uint32_t jj = 0; jj < n; jj++) {
        dsp_lift_row lr;
        if (!dsp_lift_row_get(f, jj, v, lanes, &lr)) continue;
        const __m256i L1 = _mm256_set1_epi32((int32_t)lr.l1), L2 = _mm256_set1_epi32((int32_t)lr.l2);
        size_t k = 0;
        for (; k + 8 <= lanes; k += 8) {
            __m256i a1 = _mm256_loadu_si256((const __m256i *)(lr.r1 + k));
            __m256i a2 = _mm256_loadu_si256((const __m256i *)(lr.r2 + k));
            __m256i a = _mm256_loadu_si256((const __m256i *)(lr.r + k));
            _mm256_storeu_si256((__m256i *)(lr.r + k), _mm256_add_epi32(a, lift8(a1, a2, L1, L2)));
        }
        dsp_to_ortho_tail(&lr, k, lanes);
    }
}

SRSW_NO_COVERAGE AVX2
static void to_ortho_rows_avx2(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t *tmp) {
    uint32_t y = 0;
    for (; y + 8 <= rows; y += 8) {
        rows_to_lanes(v + (size_t)y * stride, stride, f->n, tmp);
        to_ortho_lanes_avx2(f, tmp, 8);
        lanes_to_rows(tmp, f->n, v + (size_t)y * stride, stride);
    }
    for (; y < rows; y++) tf_to_ortho(f, v + (size_t)y * stride, 1, 1);
}

/* ---- analysis (encoder), single precision, 8 lanes ------------------------- */

/* The analysis of tf_analyze_lanes for nv groups of 8 lanes (nv = 1, 2 or
 * 4: independent groups hide the latency of the solves' recurrences, four
 * of them fully), work g[j * 8 nv + k]: the same operations in the same
 * order, each sum over increasing rows from zero. */

INLINE_AVX2 __m256 load8f(const int32_t *p) { return _mm256_cvtepi32_ps(_mm256_loadu_si256((const __m256i *)p)); }

/* floor(v * k + 0.5), as in the reference */
INLINE_AVX2 __m256 round8(__m256 v, float k) {
    return _mm256_floor_ps(_mm256_add_ps(_mm256_mul_ps(v, _mm256_set1_ps(k)), _mm256_set1_ps(0.5f)));
}

/* The solve of ldl_solve_lanes for nv groups of 8 lanes (g[j * 8 nv + k]),
 * each step's two predecessors kept in registers: the forward pass stores
 * z[j] / d[j] and carries z[j]; the backward pass hands each final value
 * to out(j, v) (rounded by the caller) instead of storing it.  The same
 * operations in the same order as the reference. */
#define LDL_SOLVE_NV(f, g, nv, OUT)                                                                           \
    do {                                                                                                      \
        const size_t W_ = 8 * (size_t)(nv);                                                                    \
        const uint32_t n_ = (f)->n;                                                                           \
        __m256 p1[4], p2[4];                                                                                  \
        for (int v = 0; v < (nv); v++) {                                                                      \
            p1[v] = _mm256_loadu_ps((g) + 8 * v);                                                             \
            _mm256_storeu_ps((g) + 8 * v, _mm256_mul_ps(p1[v], _mm256_set1_ps((float)(f)->invdf[0])));       \
            p2[v] = p1[v];                                                                                    \
        }                                                                                                     \
        for (uint32_t j = 1; j < n_; j++) {                                                                   \
            __m256 a = _mm256_set1_ps((float)(f)->l1f[j - 1]);                                                \
            __m256 b = _mm256_set1_ps(j >= 2 ? (float)(f)->l2f[j - 2] : 0.0f);                               \
            __m256 d = _mm256_set1_ps((float)(f)->invdf[j]);                                                  \
            for (int v = 0; v < (nv); v++) {                                                                  \
                float *r = (g) + W_ * j + 8 * v;                                                              \
                __m256 x = _mm256_sub_ps(_mm256_loadu_ps(r), _mm256_mul_ps(a, p1[v]));                        \
                if (j >= 2) x = _mm256_sub_ps(x, _mm256_mul_ps(b, p2[v]));                                    \
                _mm256_storeu_ps(r, _mm256_mul_ps(x, d));                                                     \
                p2[v] = p1[v];                                                                                \
                p1[v] = x;                                                                                    \
            }                                                                                                 \
        }                                                                                                     \
        for (int v = 0; v < (nv); v++) {                                                                      \
            p1[v] = _mm256_loadu_ps((g) + W_ * (n_ - 1) + 8 * v);                                             \
            p2[v] = p1[v];                                                                                    \
            OUT(n_ - 1, v, p1[v]);                                                                            \
        }                                                                                                     \
        for (uint32_t j = n_ - 1; j-- > 0;) {                                                                 \
            __m256 a = _mm256_set1_ps((float)(f)->l1f[j]);                                                    \
            __m256 b = _mm256_set1_ps(j + 2 < n_ ? (float)(f)->l2f[j] : 0.0f);                               \
            for (int v = 0; v < (nv); v++) {                                                                  \
                __m256 x = _mm256_sub_ps(_mm256_loadu_ps((g) + W_ * j + 8 * v), _mm256_mul_ps(a, p1[v]));     \
                if (j + 2 < n_) x = _mm256_sub_ps(x, _mm256_mul_ps(b, p2[v]));                                \
                p2[v] = p1[v];                                                                                \
                p1[v] = x;                                                                                    \
                OUT(j, v, x);                                                                                 \
            }                                                                                                 \
        }                                                                                                     \
    } while (0)

/* out[8 v + k] = sum over the column's rows r, in increasing order from
 * zero, of w[r] x[r][8 v + k], for the nv groups; x int32 (xs apart) or
 * float (xs apart) */
INLINE_AVX2 void col_sums_i32(const tf_col *col, const int32_t *x, ptrdiff_t xs, float *out, const int nv) {
    __m256 acc[4];
    for (int v = 0; v < nv; v++) acc[v] = _mm256_setzero_ps();
    for (int r = 0; r < col->cnt; r++) {
        if (!col->w[r]) continue;
        const __m256 w = _mm256_set1_ps((float)col->w[r]);
        const int32_t *xr = x + (col->row + r) * xs;
        for (int v = 0; v < nv; v++) acc[v] = _mm256_add_ps(acc[v], _mm256_mul_ps(w, load8f(xr + 8 * v)));
    }
    for (int v = 0; v < nv; v++) _mm256_storeu_ps(out + 8 * v, acc[v]);
}

INLINE_AVX2 void col_sums_f32(const tf_col *col, const float *x, size_t xs, float *out, const int nv) {
    __m256 acc[4];
    for (int v = 0; v < nv; v++) acc[v] = _mm256_setzero_ps();
    for (int r = 0; r < col->cnt; r++) {
        if (!col->w[r]) continue;
        const __m256 w = _mm256_set1_ps((float)col->w[r]);
        const float *xr = x + (size_t)(col->row + r) * xs;
        for (int v = 0; v < nv; v++) acc[v] = _mm256_add_ps(acc[v], _mm256_mul_ps(w, _mm256_loadu_ps(xr + 8 * v)));
    }
    for (int v = 0; v < nv; v++) _mm256_storeu_ps(out + 8 * v, acc[v]);
}

/* work: g (n rows), h (e rows), res (m rows), each of 8 nv lanes */
INLINE_AVX2 void analyze_nv(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                            ptrdiff_t es, float *g, const int nv) {
    const size_t W = 8 * (size_t)nv;
    float *h = g + W * t->n, *res = h + W * t->e;
    /* g = (48 P)^T x, column by column */
    for (uint32_t j = 0; j < t->n; j++) col_sums_i32(&t->p48t[j], x, xs, g + W * j, nv);
    /* g = 48 C, rounded to C as each value is final */
#define OUT_C(j, v, val)                                                                         \
    do {                                                                                        \
        __m256 r_ = round8(val, TF_AN_INV48);                                                   \
        _mm256_storeu_si256((__m256i *)(c + (ptrdiff_t)(j) * cs + 8 * (v)), _mm256_cvttps_epi32(r_)); \
        _mm256_storeu_ps(g + W * (j) + 8 * (v), r_);                                            \
    } while (0)
    LDL_SOLVE_NV(&t->fp, g, nv, OUT_C);
#undef OUT_C
    /* res = 48 x - (48 P) C, row by row */
    const __m256 k48 = _mm256_set1_ps(48.0f);
    for (uint32_t i = 0; i < t->m; i++) {
        const tf_row *p = &t->p48[i];
        for (int v = 0; v < nv; v++) {
            __m256 r = _mm256_mul_ps(k48, load8f(x + i * xs + 8 * v));
            for (int k = 0; k < 3; k++)
                if (p->w[k])
                    r = _mm256_sub_ps(r, _mm256_mul_ps(_mm256_set1_ps((float)p->w[k]),
                                                       _mm256_loadu_ps(g + W * (size_t)(p->col + k) + 8 * v)));
            _mm256_storeu_ps(res + W * i + 8 * v, r);
        }
    }
    /* h = (48 Q)^T res, column by column */
    for (uint32_t j = 0; j < t->e; j++) col_sums_f32(&t->q48t[j], res, W, h + W * j, nv);
    /* h = 2304 E, rounded to E */
#define OUT_E(j, v, val) \
    _mm256_storeu_si256((__m256i *)(e + (ptrdiff_t)(j) * es + 8 * (v)), _mm256_cvttps_epi32(round8(val, TF_AN_INV2304)))
    LDL_SOLVE_NV(&t->fq, h, nv, OUT_E);
#undef OUT_E
}

SRSW_NO_COVERAGE AVX2
static void analyze32(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                      ptrdiff_t es, float *g) {
    analyze_nv(t, x, xs, c, cs, e, es, g, 4);
}

SRSW_NO_COVERAGE AVX2
static void analyze16(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                      ptrdiff_t es, float *g) {
    analyze_nv(t, x, xs, c, cs, e, es, g, 2);
}

SRSW_NO_COVERAGE AVX2
static void analyze8(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                     ptrdiff_t es, float *g) {
    analyze_nv(t, x, xs, c, cs, e, es, g, 1);
}

/* Groups of 32, 16 and 8 lanes, the rest through the reference (lanes are
 * independent, so the results are the same).  work holds (m + n + e) * 32
 * floats (dsp.h: (m + n + e) * 16 doubles). */
SRSW_NO_COVERAGE AVX2
static void analyze_lanes_avx2(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs,
                               int32_t *e, ptrdiff_t es, size_t lanes, double *work) {
    float *g = (float *)(void *)work;
    size_t j = 0;
    for (; j + 32 <= lanes; j += 32) analyze32(t, x + j, xs, c + j, cs, e + j, es, g);
    for (; j + 16 <= lanes; j += 16) analyze16(t, x + j, xs, c + j, cs, e + j, es, g);
    for (; j + 8 <= lanes; j += 8) analyze8(t, x + j, xs, c + j, cs, e + j, es, g);
    if (j < lanes) tf_analyze_lanes(t, x + j, xs, c + j, cs, e + j, es, lanes - j, work);
}

/* Rows: blocks of 16, then 8, transposed into lanes (tmp: (m + n + e) * 16
 * values). */
SRSW_NO_COVERAGE AVX2
static void analyze_rows_avx2(const tf_line *t, const int32_t *x, ptrdiff_t xs, uint32_t rows, int32_t *c,
                              ptrdiff_t cs, int32_t *e, ptrdiff_t es, double *work, int32_t *tmp) {
    int32_t *tx = tmp, *tc = tmp + 16 * (size_t)t->m, *te = tc + 16 * (size_t)t->n;
    uint32_t y = 0;
    for (; y + 16 <= rows; y += 16) {
        for (int b = 0; b < 2; b++) rows_to_lanes_ls(x + (y + 8 * b) * xs, (size_t)xs, t->m, tx + 8 * b, 16);
        analyze_lanes_avx2(t, tx, 16, tc, 16, te, 16, 16, work);
        for (int b = 0; b < 2; b++) {
            lanes_to_rows_ls(tc + 8 * b, t->n, c + (y + 8 * b) * cs, (size_t)cs, 16);
            lanes_to_rows_ls(te + 8 * b, t->e, e + (y + 8 * b) * es, (size_t)es, 16);
        }
    }
    for (; y + 8 <= rows; y += 8) {
        rows_to_lanes(x + y * xs, (size_t)xs, t->m, tx);
        analyze_lanes_avx2(t, tx, 8, tc, 8, te, 8, 8, work);
        lanes_to_rows(tc, t->n, c + y * cs, (size_t)cs);
        lanes_to_rows(te, t->e, e + y * es, (size_t)es);
    }
    for (; y < rows; y++) tf_analyze_lanes(t, x + y * xs, 1, c + y * cs, 1, e + y * es, 1, 1, work);
}

/* ---- dequantization ------------------------------------------------------------- */

/* |c| = ((64 |q| + rho) s + 2^13) >> 14, clamped to vmax, sign of q.  With
 * |q| <= 2^20 the product fits in 64 bits and needs no saturation test
 * (the reference's saturation at INT32_MAX / 4 lies above vmax); blocks
 * with larger values (corrupt data only) take the reference formula. */
SRSW_NO_COVERAGE AVX2
static void dequant_avx2(const int32_t *q, size_t n, uint64_t step, int rho, int32_t vmax, int32_t *out) {
    if (vmax > TF_VMAX32 || step >= ((uint64_t)1 << 32)) {
        srsw_dsp_c.dequant(q, n, step, rho, vmax, out);
        return;
    }
    const __m256i zero = _mm256_setzero_si256(), lim = _mm256_set1_epi32(1 << 20);
    const __m256i RHO = _mm256_set1_epi32(rho), S = _mm256_set1_epi64x((int64_t)step);
    const __m256i half = _mm256_set1_epi64x(1 << 13), VM = _mm256_set1_epi64x(vmax);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        __m256i v = _mm256_loadu_si256((const __m256i *)(q + i));
        __m256i a = _mm256_abs_epi32(v);
        __m256i big = _mm256_or_si256(_mm256_cmpgt_epi32(a, lim), _mm256_cmpgt_epi32(zero, a));
        if (!_mm256_testz_si256(big, big)) {
            dsp_dequant_ref(q, i, i + 8, step, rho, vmax, out);
            continue;
        }
        __m256i m = _mm256_max_epi32(_mm256_add_epi32(_mm256_slli_epi32(a, 6), RHO), zero);
        __m256i pe = _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epu32(m, S), half), 14);
        __m256i po = _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(m, 32), S), half), 14);
        pe = _mm256_blendv_epi8(pe, VM, _mm256_cmpgt_epi64(pe, VM));
        po = _mm256_blendv_epi8(po, VM, _mm256_cmpgt_epi64(po, VM));
        __m256i mag = _mm256_blend_epi32(pe, _mm256_slli_epi64(po, 32), 0xAA);
        _mm256_storeu_si256((__m256i *)(out + i), _mm256_sign_epi32(mag, v));
    }
    dsp_dequant_ref(q, i, n, step, rho, vmax, out);
}

/* ---- output samples ------------------------------------------------------------ */

/* RGB, 8 bits: YCoCg-R inverse and clamp on 8 pixels, packed as 4-byte
 * pixels, then compacted to 3 bytes per pixel within each 128-bit half.
 * Each half is stored as 16 bytes of which 12 count: blocks stop 8 pixels
 * before the end of the row so that the 4 extra bytes land on pixels
 * still to come. */
SRSW_NO_COVERAGE AVX2
static size_t store_rgb8(const int32_t *const p[4], size_t n, uint8_t *out) {
    const __m256i zero = _mm256_setzero_si256(), top = _mm256_set1_epi32(255);
    const __m128i pick = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
    size_t i = 0;
    for (; i + 16 <= n; i += 8) {
        __m256i y = _mm256_loadu_si256((const __m256i *)(p[0] + i));
        __m256i co = _mm256_loadu_si256((const __m256i *)(p[1] + i));
        __m256i cg = _mm256_loadu_si256((const __m256i *)(p[2] + i));
        __m256i t = _mm256_sub_epi32(y, _mm256_srai_epi32(cg, 1));
        __m256i g = _mm256_add_epi32(cg, t);
        __m256i b = _mm256_sub_epi32(t, _mm256_srai_epi32(co, 1));
        __m256i r = _mm256_add_epi32(b, co);
        r = _mm256_min_epi32(_mm256_max_epi32(r, zero), top);
        g = _mm256_min_epi32(_mm256_max_epi32(g, zero), top);
        b = _mm256_min_epi32(_mm256_max_epi32(b, zero), top);
        __m256i px = _mm256_or_si256(r, _mm256_or_si256(_mm256_slli_epi32(g, 8), _mm256_slli_epi32(b, 16)));
        __m128i lo = _mm_shuffle_epi8(_mm256_castsi256_si128(px), pick);
        __m128i hi = _mm_shuffle_epi8(_mm256_extracti128_si256(px, 1), pick);
        _mm_storeu_si128((__m128i *)(out + 3 * i), lo);
        _mm_storeu_si128((__m128i *)(out + 3 * i + 12), hi);
    }
    return i;
}

/* One channel, 8 bits: clamp and narrow 16 pixels at a time. */
SRSW_NO_COVERAGE AVX2
static size_t store_gray8(const int32_t *src, size_t n, uint8_t *out) {
    const __m256i zero = _mm256_setzero_si256(), top = _mm256_set1_epi32(255);
    size_t i = 0;
    for (; i + 16 <= n; i += 16) {
        __m256i a = _mm256_min_epi32(_mm256_max_epi32(_mm256_loadu_si256((const __m256i *)(src + i)), zero), top);
        __m256i b = _mm256_min_epi32(_mm256_max_epi32(_mm256_loadu_si256((const __m256i *)(src + i + 8)), zero), top);
        __m256i w = _mm256_permute4x64_epi64(_mm256_packus_epi32(a, b), 0xD8);   /* 16 x u16 in order */
        __m128i v = _mm_packus_epi16(_mm256_castsi256_si128(w), _mm256_extracti128_si256(w, 1));
        _mm_storeu_si128((__m128i *)(out + i), v);
    }
    return i;
}

SRSW_NO_COVERAGE AVX2
static void store_row_avx2(const int32_t *const p[4], size_t n, uint32_t C, int colour, int32_t maxv,
                           uint8_t *out) {
    size_t done = 0;
    if (maxv == 255 && colour && C == 3) done = store_rgb8(p, n, out);
    else if (maxv == 255 && C == 1) done = store_gray8(p[0], n, out);
    dsp_store_row_rest(p, done, n, C, colour, maxv, out);
}

static const srsw_dsp dsp_avx2 = {"avx2", synth_lanes_avx2, synth_row_avx2, from_ortho_lanes_avx2,
                                  from_ortho_rows_avx2, dequant_avx2, analyze_lanes_avx2, analyze_rows_avx2,
                                  to_ortho_lanes_avx2, to_ortho_rows_avx2, store_row_avx2};

const srsw_dsp *srsw_dsp_avx2(void) {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") ? &dsp_avx2 : NULL;
}
#endif
