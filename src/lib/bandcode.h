/* bandcode.h - context modelling of one band of quantized coefficients on
 * top of the binary range coder.  A band is coded in raster order; each
 * value is a zero flag, a sign, "greater than 1", "greater than 2" and an
 * adaptive Exp-Golomb remainder, with contexts from the causal neighbours
 * (W, N, NW, NE, WW, NN) and, for detail bands, from the "parent" band
 * (the same orientation one level coarser). */
#ifndef SRSW_BANDCODE_H
#define SRSW_BANDCODE_H

#include "entropy.h"

enum { BC_CLASSES = 10, BC_ZCTX = 90, BC_EGCTX = 5, BC_EGLEN = 16, BC_MAXK = 26, BC_GROUP = 8 };

/* Context classes: detail orientation 0..2 (+3 for the Co and Cg planes;
 * alpha shares the classes of Y), LL of Y/alpha 6, of Co/Cg 7, residual of
 * channel 0 8, of the other channels 9. */
typedef struct bc_class {
    rc_prob zero[BC_ZCTX];   /* version 1 and luma planes use 0..29 */
    rc_prob gt1[BC_ZCTX];
    rc_prob gt2[BC_ZCTX];
    rc_prob sign[27];        /* 0..8 without a luma band */
    rc_prob eg[BC_EGCTX][BC_EGLEN];
    rc_prob mant[BC_MAXK + 1];
    rc_prob group[4];   /* version 2: "this group of 8 is not all zero" */
    rc_prob first[8];   /* version 2: where its first nonzero value is
                           (a binary tree of 3 decisions, nodes 1..7) */
    rc_prob row[2];     /* version 2: "this quiet row is not all zero", by
                           whether the luma row holds a nonzero value */
} bc_class;
/* A class's contexts side by side, so that the coder of a band reaches all
 * of them from one base. */
typedef struct bc_ctx { bc_class k[BC_CLASSES]; } bc_ctx;

/* Fresh contexts for a segment of a file of format `version`. */
void bc_ctx_init(bc_ctx *c, int version);

/* The plane read by the parent context: the value at (y >> shift,
 * x >> shift), clipped to its size, and its four neighbours (the parent
 * band is complete, so this sees "future" positions too).  NULL data means
 * no parent.  (In version 1, co-located luma and sibling-band contexts
 * were tried and lost 2-5 %: more contexts adapted more slowly.  With
 * version 2's counted adaptation the luma value at the same position pays:
 * about -0.9 % BD-rate on the photos, PSNR over RGB.) */
typedef struct bc_parent {
    const int32_t *data; uint32_t w, h; int shift;
    /* version 2, chroma bands of YCoCg files: the luma plane's band of the
     * same level and orientation (w x h like the band coded), else NULL */
    const int32_t *luma;
    /* version 2, residual bands of images: contexts for large values (plane
     * values clipped to +-127, neighbourhood sums in half steps of log2) */
    int wide;
} bc_parent;


void bc_encode_band(rc_enc *e, bc_ctx *c, int cls, const int32_t *q,
                    uint32_t w, uint32_t h, const bc_parent *parent);
/* Encoder: quantize (coefficients with TF_FRAC bits, step s in 1/65536
 * sample units) and code in one pass.  Each value is the cheaper of the
 * dead-zone index and the one below it in D + lambda * R, with R from the
 * coder's current probabilities and D in squared steps.  q is overwritten
 * with the chosen indices. */
/* cost: the table of bc_cost_table, made once per encoder. */
typedef struct bc_rdo {
    uint64_t step; int theta64; int rho; double lambda; const float *cost;
    /* derived by the coder from the above (callers leave them zero) */
    double inv_unit, off, theta;  /* 256 / step, rho / 64, theta64 / 64 */
    uint32_t zero_below;          /* |v| below it: dead-zone index 0 */
} bc_rdo;
enum { BC_COST_TAB = 4096 };
/* Bits of a decision whose probability is (16 i + 8) / 65536, i < 4096. */
void bc_cost_table(float tab[BC_COST_TAB]);
void bc_encode_band_rdo(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                        const bc_parent *parent, const bc_rdo *rdo);

/* Returns 0, or SRSW_ECORRUPT when the coded data ran out (an Exp-Golomb
 * prefix longer than BC_MAXK stops at BC_MAXK, so values stay bounded). */
int bc_decode_band(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w,
                   uint32_t h, const bc_parent *parent);

/* The coarsest band is coded as residuals of the MED predictor. */
void bc_encode_ll(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w,
                  uint32_t h, int32_t *scratch /* w*h */);
int bc_decode_ll(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h);

/* ---- format version 2 ---------------------------------------------------- */

/* Buffers of the version-2 coder, reused from band to band. */
/* ctx: the context set of the segment being coded (33 KiB: reused rather
 * than allocated for every tile segment). */
typedef struct bc_work { srsw_mem *mem; mem_reuse plane, pmap, ctx; } bc_work;
static inline void bc_work_init(bc_work *wk, srsw_mem *mem) { memset(wk, 0, sizeof *wk); wk->mem = mem; }
void bc_work_free(bc_work *wk);
/* wk's context set, fresh for a segment of format `version` (NULL: out of
 * memory); it stays wk's. */
bc_ctx *bc_work_ctx(bc_work *wk, int version);

/* Version 2 of bc_encode_band / bc_encode_band_rdo (rdo NULL: q holds the
 * values) and bc_decode_band: the same values with zero groups (see
 * bandcode.c).  0, SRSW_ENOMEM, or (decoder) SRSW_ECORRUPT. */
int bc2_encode_band(rc_enc *e, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, const bc_rdo *rdo, bc_work *wk);
int bc2_decode_band(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h,
                    const bc_parent *parent, bc_work *wk);
int bc2_encode_ll(rc_enc *e, bc_ctx *c, int cls, const int32_t *q, uint32_t w, uint32_t h, int32_t *scratch,
                  bc_work *wk);
int bc2_decode_ll(rc_dec *d, bc_ctx *c, int cls, int32_t *q, uint32_t w, uint32_t h, bc_work *wk);

#endif
