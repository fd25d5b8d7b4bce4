/* quant.h - step sizes, dead-zone quantization and dequantization.
 *
 * A step is stored as a 16-bit code: exponent v >> 11 (0..30), mantissa
 * v & 2047; s = ((2048 + mantissa) << exponent) >> 11 is the step in
 * 1/65536 sample units.  Dequantization (normative), for q != 0:
 *   |c| = ((64 |q| + rho) * s + 2^13) >> 14     (coefficient, TF_FRAC bits)
 * with rho the reconstruction offset in 1/64 of a step. */
#ifndef SRSW_QUANT_H
#define SRSW_QUANT_H

#include <stdint.h>
#include "common.h"

#define Q_MAX_EXP 30
#define Q_MAX_MAG ((1 << 25) - 1)

static inline int q_code_valid(uint16_t v) { return (v >> 11) <= Q_MAX_EXP; }
static inline uint64_t q_code_step(uint16_t v) {
    return ((uint64_t)(2048 + (v & 2047)) << (v >> 11)) >> 11;
}
/* Smallest code whose step is >= `step` (1/65536 units), clamped. */
uint16_t q_step_code(double step);

static inline int32_t q_dequant(int32_t q, uint64_t s, int rho) {
    if (q == 0) return 0;
    int64_t a = iabs32(q);
    int64_t m = 64 * a + rho;
    if (m < 0) m = 0;
    /* saturate instead of overflowing: such values only come from
     * corrupt data */
    const int64_t vmax = INT32_MAX / 4;
    if (s != 0 && (uint64_t)m > ((uint64_t)vmax << 14) / s) return q < 0 ? (int32_t)-vmax : (int32_t)vmax;
    int64_t v = (int64_t)(((uint64_t)m * s + (1u << 13)) >> 14);
    if (v > vmax) v = vmax;
    return q < 0 ? (int32_t)-v : (int32_t)v;
}

/* Dead-zone quantizer: |q| = floor(|c| / step + theta), theta in 1/64. */
static inline int32_t q_quant(int32_t c, uint64_t s, int theta64) {
    int64_t a = iabs32(c);
    int64_t num = a * (256 * 64) + (int64_t)theta64 * (int64_t)s;
    int64_t q = num / (64 * (int64_t)s);
    if (q > Q_MAX_MAG) q = Q_MAX_MAG;
    return c < 0 ? (int32_t)-q : (int32_t)q;
}

#endif
