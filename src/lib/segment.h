/* segment.h - what one tile holds, how one segment of it is coded, and how
 * a tile is reconstructed (normative).
 *
 * Segment s of a tile: s = 0 the LL band of every plane; s = 1..L the
 * detail bands of level L + 1 - s (coarse to fine) of every plane; s = L+1
 * (error-bounded files) the quantized residual of every channel. */
#ifndef SRSW_SEGMENT_H
#define SRSW_SEGMENT_H

#include "container.h"
#include "bandcode.h"

typedef struct tile_state {
    uint32_t x0, y0, w, h;
    tile_plane plane[MAX_PLANES];
    int32_t *resid;       /* channels x w x h quantized residual, or NULL: as
                             coded, so d = e - prediction where resid_pred has
                             the channel's bit (version 2) */
    uint32_t resid_pred;  /* bit c: channel c's residual is predicted (resid_row) */
    uint32_t resid_bias;  /* bit c: ... with MED's bias corrected */
    int bound;            /* storage belongs to a worker (tile_state_bind) */
    uint32_t segs_done;   /* segments 0..segs_done-1 are present */
} tile_state;

/* Geometry of tile t, and its coefficient storage unless mem is NULL (the
 * decoder allocates a tile's storage when its first segment arrives, so
 * that a short file cannot make it allocate a large image). */
int tile_state_init(tile_state *ts, const rsw_header *h, uint32_t t, srsw_mem *mem);
int tile_state_alloc(tile_state *ts, const rsw_header *h, srsw_mem *mem);
void tile_state_free(tile_state *ts, srsw_mem *mem);
/* Values of coefficient storage (all planes) and of residual a tile of w x h
 * needs; the decoder binds a tile to a worker's buffers of that size. */
uint64_t tile_state_coef_need(const rsw_header *h, uint32_t w, uint32_t ht, uint32_t level);
uint64_t tile_state_resid_need(const rsw_header *h, uint32_t w, uint32_t ht);
/* Tile t on a worker's buffers, for a render at `level` (bands of levels
 * 1..level have no storage: their segments must not be decoded). */
void tile_state_bind(tile_state *ts, const rsw_header *h, uint32_t t, uint32_t level, int32_t *coef,
                     int32_t *resid);

/* Residual of an error-bounded file.  Unpredicted (version 1, and version 2
 * without the channel's flag): final = clamp(base + (2D + 1) e).  Predicted
 * (version 2 with the flag): the prediction P is the MED (LOCO-I) of the
 * final samples W, N, NW, or the base sample where the base was at least as
 * close as MED to the final samples at W and N; the coded value is
 * q = units(src - P) and final = clamp(P + (2D + 1) q).  So the base is a
 * predictor among two: a coarse or empty base leaves JPEG-LS-like
 * predictive coding, a fine one is used where it predicts well. */
enum { RESID_REGION_MAX = 1023 };
typedef struct resid_line {
    uint32_t w, C, c; int32_t D, maxv;
    int bias;                          /* MED's bias is corrected (JPEG-LS C[Q]) */
    /* set by resid_line_prepare: */
    int32_t t[3];                      /* JPEG-LS's gradient thresholds */
    int32_t region_max;                /* region[d + region_max] for |d| <= region_max (0: no table) */
    int8_t region[2 * RESID_REGION_MAX + 1];
    uint64_t div_mul; int div_shift;   /* the encoder's division by 2D + 1 */
} resid_line;
/* A line of w samples of channel c of C, max error D, samples 0..maxv,
 * ready for resid_row.  The encoder's division by 2D + 1 is a
 * multiplication and a shift, exact for dividends below 2^20 (every |src -
 * P| + D of samples below 2^17 with D < 2^17): floor(a / d) = (a M) >> (20
 * + l), l = ceil(log2 d), M = ceil(2^(20 + l) / d) (Granlund-Montgomery),
 * a product below 2^41. */
void resid_line_prepare(resid_line *ln, uint32_t w, uint32_t C, uint32_t c, int32_t D, int32_t maxv, int bias);
/* v in residual units: sign(v) floor((|v| + D) / (2D + 1)), by ln's
 * divider (resid_line_prepare) when the dividend allows it. */
static inline int32_t resid_units(const resid_line *ln, int64_t v) {
    uint64_t a = (uint64_t)(v < 0 ? -v : v) + (uint64_t)ln->D;
    uint64_t q = a < (1u << 20) ? (a * ln->div_mul) >> ln->div_shift : a / (2 * (uint64_t)ln->D + 1);
    return (int32_t)(v < 0 ? -(int64_t)q : (int64_t)q);
}
/* Row y of channel ln->c (rows C-interleaved, w samples): base its base
 * samples, up the final samples of row y - 1 (NULL for y = 0), fin gets
 * the final samples (may be base itself).  src NULL: q holds the coded
 * values (decoder); else q gets them from the source row src.  rows: 4 w
 * values of state kept between the rows of the channel. */
enum { RESID_BIAS_CTX = 365, RESID_BIAS_STATE = 3 * RESID_BIAS_CTX };
void resid_row(const resid_line *ln, uint32_t y, const int32_t *base, const int32_t *up, int32_t *fin, int32_t *q,
               const int32_t *src, int32_t *rows, int32_t *bias);

/* Encoder's quantization choices for detail segments. */
typedef struct seg_rdo { int theta64; double lambda; const float *cost; } seg_rdo;

/* Encode segment s of the tile into e (contexts start afresh).  With rdo,
 * the detail bands hold unquantized coefficients and are quantized here,
 * rate-distortion optimised; the chosen values replace them in ts. */
int seg_encode(const rsw_header *h, tile_state *ts, uint32_t s, const seg_rdo *rdo, rc_enc *e,
               srsw_mem *mem);
/* Decode segment s from its bytes; on success ts->segs_done = s + 1.  wk:
 * the band coder's buffers to reuse, or NULL. */
int seg_decode(const rsw_header *h, tile_state *ts, uint32_t s, const uint8_t *data,
               size_t n, srsw_mem *mem, bc_work *wk);

/* Reconstruct the tile at pyramid level `level` from its first `nsegs`
 * segments (nsegs <= ts->segs_done) into out: channels interleaved, final
 * sample values (clamped to the bit depth), ow x oh samples where
 * ow = tile_axis_len(w, level), oh = tile_axis_len(h, level).  The residual
 * applies only at level 0. */
/* The samples (channels interleaved) of a tile that nothing has reached. */
void tile_empty_pixel(const rsw_header *h, int32_t px[MAX_PLANES]);

int tile_reconstruct(const rsw_header *h, const tile_state *ts, tf_cache *tc,
                     uint32_t level, uint32_t nsegs, int32_t *out, tile_scratch *scr);
/* The same result for 1 <= nsegs without the residual, written straight
 * into an image: rows y0..y1-1, columns x0..x1-1 of the tile's level-K
 * samples at (ox, oy) of o (o->channels and bit_depth those of the file).
 * It uses up the tile's coefficients (each plane is reconstructed over its
 * own, so that a worker needs no plane buffer): decode the segments again
 * before another reconstruction. */
int tile_reconstruct_into(const rsw_header *h, const tile_state *ts, tf_cache *tc, uint32_t level, uint32_t nsegs,
                          tile_scratch *scr, srsw_image *o, uint32_t x0, uint32_t x1, uint32_t y0, uint32_t y1,
                          uint32_t ox, uint32_t oy);

#endif
