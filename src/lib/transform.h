/* transform.h - the reverse cubic B-spline subdivision (Samavati & Bartels,
 * open endpoint-interpolating rule, eq. 18 and 25), in integer arithmetic.
 *
 * One 1-D level maps an odd length m >= 9 to n = (m+3)/2 coarse values C
 * (least-squares solution of P C = x) and e = (m-3)/2 details E (solution
 * of Q E = x - P C); synthesis is x = P C + Q E.  Samples and coefficients
 * are int32 with TF_FRAC fractional bits.  Even lengths repeat their last
 * sample first; lengths below TF_MIN_LEN do not split.
 *
 * Coordinates: the "paper" coordinates are C and E themselves (E with
 * ||Q||_inf = 1).  The "orthonormal" coordinates are c'' = L_P^T C and
 * e'' = L_Q^T E, with P^T P = L_P D_P L_P^T and Q^T Q = L_Q D_Q L_Q^T; up
 * to the diagonal D^{1/2} (folded into the step sizes) they make the
 * synthesis an isometry.  The change is an exact integer lifting: the
 * decoder's back-substitution undoes the encoder's multiplication bit for
 * bit. */
#ifndef SRSW_TRANSFORM_H
#define SRSW_TRANSFORM_H

#include <stddef.h>
#include <stdint.h>
#include "common.h"
#include "subdiv.h"

#define TF_FRAC 8     /* fractional bits of samples and coefficients */
#define TF_FB 24      /* fractional bits of the LDL^T factor entries */
#define TF_MIN_LEN 9  /* shortest length that splits */
/* Decoder values are clamped to +-vmax: TF_VMAX for format version 1 and
 * for depths above 12; TF_VMAX32 from version 2 on for depths up to 12, so
 * that kernels can compute in int32 lanes (sums of up to 16 such values
 * fit).  Valid files never reach either (12-bit data stays below 2^23,
 * 16-bit below 2^27): the clamps only keep corrupt data from overflowing,
 * and make its decoding the same on every path. */
#define TF_VMAX (1 << 30)
#define TF_VMAX32 (1 << 26)

static inline int tf_splits(uint32_t m) { return m >= TF_MIN_LEN; }
static inline uint32_t tf_ext_len(uint32_t m) { return m | 1u; }
static inline uint32_t tf_coarse_len(uint32_t m) { return tf_splits(m) ? (tf_ext_len(m) + 3) / 2 : m; }
static inline uint32_t tf_detail_len(uint32_t m) { return tf_splits(m) ? (tf_ext_len(m) - 3) / 2 : 0; }

/* One nonzero run of a matrix row: up to 3 consecutive columns. */
typedef struct tf_row { int32_t col; int32_t w[3]; } tf_row;

/* A column of a matrix: its nonzero rows lie in row .. row + cnt - 1
 * (cnt <= TF_COL_MAX), weights w (zeros allowed). */
#define TF_COL_MAX 8
typedef struct tf_col { int32_t row, cnt; int32_t w[TF_COL_MAX]; } tf_col;

/* Banded unit lower factor L (sub-diagonals l1[j] = L[j+1][j],
 * l2[j] = L[j+2][j]) and diagonal d, all with TF_FB fractional bits. */
/* inv[j] = round(2^46 / d[j]) serves the encoder's solve only. */
/* l1f, l2f, invdf: the same factorization in double precision, computed
 * from the Gram matrix directly, for the encoder's analysis. */
typedef struct tf_ldl { int64_t *l1, *l2, *d, *inv; double *l1f, *l2f, *invdf; uint32_t n; } tf_ldl;

/* Everything one odd length needs.  Built once per length and shared. */
typedef struct tf_line {
    uint32_t m, n, e;        /* m odd >= 9 */
    tf_row *p48, *q48;       /* m rows of 48 P and 48 Q */
    tf_col *p48t, *q48t;     /* their n and e columns (the encoder's analysis) */
    uint32_t int_lo, int_hi; /* rows 2j, 2j+1 for j in [int_lo, int_hi) follow the interior rule */
    tf_ldl fp, fq;           /* factors of P^T P (n) and Q^T Q (e) */
} tf_line;

/* Cache of tf_line by length, and of the lines of the image's other
 * rules (subdiv.h, with the analysis factors); owned by one encoder or
 * decoder worker. */
typedef struct tf_cache {
    srsw_mem *mem;
    tf_line *lines[64];
    uint32_t count;
    sd_cache rules;
} tf_cache;

void tf_cache_init(tf_cache *c, srsw_mem *mem);
void tf_cache_free(tf_cache *c);
/* Tables for odd length m >= 9, or NULL when out of memory. */
const tf_line *tf_cache_get(tf_cache *c, uint32_t m);

int tf_line_build(tf_line *t, uint32_t m, srsw_mem *mem);
void tf_line_free(tf_line *t, srsw_mem *mem);

/* Synthesis of `lanes` parallel lines: element k of lane j is at
 * base[k*step + j].  x gets t->m values per lane. */
void tf_synth(const tf_line *t, const int32_t *c, const int32_t *e,
              int32_t *x, size_t lanes, ptrdiff_t cstep, ptrdiff_t estep,
              ptrdiff_t xstep, int32_t vmax);
/* The same for output rows i0 .. i1-1 only (x still points at row 0). */
void tf_synth_rows(const tf_line *t, uint32_t i0, uint32_t i1, const int32_t *c, const int32_t *e, int32_t *x,
                   size_t lanes, ptrdiff_t cstep, ptrdiff_t estep, ptrdiff_t xstep, int32_t vmax);
/* tf_synth_rows of one line (lanes and steps 1). */
void tf_synth_rows1(const tf_line *t, uint32_t i0, uint32_t i1, const int32_t *c, const int32_t *e, int32_t *x,
                    int32_t vmax);
/* Analysis of one contiguous line of t->m values (encoder): the one-lane
 * case of tf_analyze_lanes. */
void tf_analyze(const tf_line *t, const int32_t *x, int32_t *c, int32_t *e, double *scratch /* m */);
/* Analysis of `lanes` parallel lines, element i of lane j at x[i*xs + j]
 * (c, e likewise), in single precision (transform.c says why): C rounds
 * the least-squares solution of P C = x, E that of Q E = x - P C (with the
 * rounded C).  work: (t->n + t->e) * lanes floats (the type says double:
 * callers size it in doubles, twice what it needs).  The reference of the
 * dsp kernels. */
#define TF_AN_INV48 (1.0f / 48.0f)
#define TF_AN_INV2304 (1.0f / 2304.0f)
void tf_analyze_lanes(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                      ptrdiff_t es, size_t lanes, double *work);
/* Coordinate change for lanes: to_ortho multiplies by L^T (encoder),
 * from_ortho back-substitutes (decoder); exact inverses of each other. */
void tf_to_ortho(const tf_ldl *f, int32_t *v, size_t lanes, ptrdiff_t step);
void tf_from_ortho(const tf_ldl *f, int32_t *v, size_t lanes, ptrdiff_t step, int32_t vmax);

#endif
