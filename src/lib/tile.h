/* tile.h - one tile of one plane: the pyramid of levels and bands, its
 * quantization (encoder) and its reconstruction at any level from whatever
 * segments have arrived (decoder).
 *
 * Levels are numbered 1 (finest) .. L (coarsest).  Level l splits the
 * level-(l-1) coarse signal (level 0 = the tile) into LL and three detail
 * bands: HL (detail horizontally, coarse vertically), LH (coarse
 * horizontally, detail vertically) and HH.  A direction shorter than the
 * rule's shortest split (TF_MIN_LEN for the cubic rule) does not split, and
 * bands of zero size are empty.
 *
 * The rule (the HEAD's filter: SD_CUBIC, SD_CHAIKIN or SD_FABER, open) is
 * the image's; the cubic one runs on the dsp kernels, the others on the
 * 1-D lines of subdiv.h (tile_rule.c), one line at a time. */
#ifndef SRSW_TILE_H
#define SRSW_TILE_H

#include "transform.h"
#include "quant.h"
#include "dsp/dsp.h"

#define MAX_LEVELS SRSW_MAX_LEVELS
#define MAX_PLANES SRSW_MAX_CHANNELS

enum { BAND_HL = 0, BAND_LH = 1, BAND_HH = 2 };

/* Is `rule` one an image may use? */
static inline int tile_rule_valid(int rule) { return rule >= SD_CUBIC && rule <= SD_FABER; }
/* Length of the coarse signal after `l` levels of a direction of length m. */
uint32_t tile_axis_len(int rule, uint32_t m, uint32_t l);
/* Size of band o of level l (1..L) of a w x h tile. */
void tile_band_size(int rule, uint32_t w, uint32_t h, uint32_t l, int o, uint32_t *bw, uint32_t *bh);
/* Number of coefficients of one plane of a w x h tile with L levels: all
 * of them, or those of LL and of the levels above `keep_from` (a render at
 * level K needs no band of levels 1..K). */
uint64_t tile_coef_count(int rule, uint32_t w, uint32_t h, uint32_t levels);
uint64_t tile_coef_count_above(int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t keep_from);

/* Quantized coefficients of one tile plane, in one allocation. */
typedef struct tile_plane {
    int rule;
    uint32_t w, h, levels;
    int32_t *ll;                        /* tile_axis_len(w,L) x tile_axis_len(h,L) */
    int32_t *band[MAX_LEVELS + 1][3];   /* [l][o], l = 1..L */
    int32_t *storage;
} tile_plane;

int tile_plane_alloc(tile_plane *tp, int rule, uint32_t w, uint32_t h, uint32_t levels, srsw_mem *mem);
void tile_plane_free(tile_plane *tp, srsw_mem *mem);
/* Lay LL and the bands of levels above `keep_from`, coarse to fine, out in
 * caller storage of tile_coef_count_above(w, h, levels, keep_from) values
 * (the others stay NULL; the storage is not owned). */
void tile_plane_layout(tile_plane *tp, int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t keep_from,
                       int32_t *storage);

/* Work buffers of one worker, reused from tile to tile. */
/* TS_LAST, TS_ROWS: the LL of each plane's last level and a strip of
 * each plane's rows (tile_reconstruct_into) */
enum { TS_A, TS_LO, TS_HI, TS_BANDS, TS_X, TS_PLANES, TS_SAMPLES, TS_WORK, TS_LAST, TS_ROWS, TS_COUNT };
typedef struct tile_scratch {
    srsw_mem *mem;
    const srsw_dsp *dsp;
    mem_reuse buf[TS_COUNT];
    /* seconds spent by its owner in the decoder's stages (tile_reconstruct*) */
    double t_transform, t_output;
} tile_scratch;
/* With the best kernels of this processor; set s->dsp to choose others. */
static inline void tile_scratch_init(tile_scratch *s, srsw_mem *mem) {
    memset(s, 0, sizeof *s);
    s->mem = mem;
    s->dsp = srsw_dsp_get(SRSW_CPU_AUTO);
}
void tile_scratch_free(tile_scratch *s);
/* Grow s to what rendering a w x h tile of `levels` levels at `level`
 * needs (tile_inverse; tile_reconstruct_into's strips of nplanes planes;
 * with resid, tile_reconstruct's planes for a residual), so that a worker
 * can be given all its memory before it starts. */
int tile_scratch_reserve(tile_scratch *s, int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t level,
                         uint32_t nplanes, int resid);
/* Rows of a strip of the last level's synthesis (tile_inverse_rows). */
enum { TILE_STRIP = 16 };
/* What the synthesis of a plane's last level reads (tile_inverse_begin),
 * so that it can be made a strip of rows at a time, and the strips of
 * several planes in step. */
typedef struct tile_last {
    const tf_line *lx, *ly;   /* lx always; ly NULL: no split along y */
    const int32_t *a;         /* the level's LL (nw x mh rows of tf_coarse_len(mw)) */
    int32_t *band[3];         /* its bands, in B-spline coordinates */
    uint32_t mw, mh;          /* the output's size */
    int32_t vmax;
    int zero;                 /* the plane is zero: rows of zeros */
} tile_last;
/* Bytes of tile_inverse's arrays TS_A, TS_LO, TS_HI and TS_BANDS for a
 * cubic w x h tile of `levels` levels synthesized down to `level`: each
 * the largest over the levels it is used at. */
typedef struct tile_room { size_t a, lo, hi, bands; } tile_room;
void tile_cubic_room(uint32_t w, uint32_t h, uint32_t levels, uint32_t level, tile_room *r);

/* Step codes of one plane: detail[l][o] for l = 1..L, and the LL step. */
typedef struct plane_steps { uint16_t detail[MAX_LEVELS + 1][3]; uint16_t ll; } plane_steps;

/* defer: leave the detail bands unquantized (TF_FRAC coefficients) for a
 * rate-distortion optimised quantizer in the coding stage. */
/* vmax: the decoder's clamp (TF_VMAX or TF_VMAX32, see transform.h). */
typedef struct tile_quant { int coords; int rho; int theta64; int defer; int32_t vmax; } tile_quant;

/* Encoder: forward transform of `samples` (w x h integers) and quantization
 * into tp.  Returns 0 or SRSW_ENOMEM. */
int tile_forward(tf_cache *tc, const int32_t *samples, const plane_steps *st, const tile_quant *tq,
                 tile_plane *tp, tile_scratch *scr);

/* Decoder (normative): reconstruct the level-`level` signal of the tile
 * plane using detail levels > `level` for which have_level[l] is set (others
 * count as zero), rounded to integer samples, into out
 * (tile_axis_len(w,level) x tile_axis_len(h,level)).  out may be tp's own
 * storage (when it is that large): it is written after the last read of
 * tp, and the decoder reconstructs planes over their coefficients. */
int tile_inverse(tf_cache *tc, const tile_plane *tp, const plane_steps *st,
                 const tile_quant *tq, uint32_t level, const uint8_t *have_level,
                 int32_t *out, tile_scratch *scr);
/* Can the plane's synthesis at `level` end in strips: a cubic plane whose
 * last level splits along x. */
int tile_last_ok(const tile_plane *tp, uint32_t level);
/* tile_inverse up to the last level (tile_last_ok): the levels before it
 * into a (room.a of tile_cubic_room), the last level's bands over the
 * plane's own coefficients, which this consumes. */
int tile_inverse_begin(tf_cache *tc, const tile_plane *tp, const plane_steps *st, const tile_quant *tq,
                       uint32_t level, const uint8_t *have_level, int32_t *a, tile_scratch *scr, tile_last *last);
/* Rows y0 .. y1 - 1 (at most TILE_STRIP) of the last level as samples,
 * into out (rows of mw); lo, hi, row: the scratch's TS_LO, TS_HI, TS_X. */
void tile_inverse_rows(const srsw_dsp *dsp, const tile_last *t, uint32_t y0, uint32_t y1, int32_t *lo,
                       int32_t *hi, int32_t *row, int32_t *out);

/* 1-D L2 norm of the pixel-domain synthesis of a unit coefficient of
 * kind 0 (coarse, B-spline coordinates), 1 (coarse, orthonormal when
 * coords) or 2 (detail) at level l: encoder statistics for the step
 * weights.  Returns 0 and sets *norm, or SRSW_ENOMEM. */
int tile_synthesis_norm(tf_cache *tc, int rule, uint32_t l, int kind, int coords, double *norm);

/* The other rules' transforms (tile_rule.c), called by tile_forward and
 * tile_inverse with their arguments. */
int tile_forward_rule(tf_cache *tc, const int32_t *samples, const plane_steps *st, const tile_quant *tq,
                      tile_plane *tp, tile_scratch *scr);
int tile_inverse_rule(tf_cache *tc, const tile_plane *tp, const plane_steps *st, const tile_quant *tq,
                      uint32_t level, const uint8_t *have_level, int32_t *out, tile_scratch *scr);
int tile_synthesis_norm_rule(tf_cache *tc, int rule, uint32_t l, int kind, int coords, double *norm);
/* Shared by both transforms: band o of level l quantized in place with
 * its step (unless tq->defer), and dequantized (normative) into dst, or
 * zero when the level is missing; the latter returns the band's size. */
void tile_band_quantize(int32_t *band, size_t n, uint16_t code, const tile_quant *tq);
size_t tile_band_dequant(const tile_plane *tp, const plane_steps *st, const tile_quant *tq, uint32_t l, int o,
                         int have, const srsw_dsp *dsp, int32_t *dst, uint32_t *bw, uint32_t *bh);
/* Are LL / the three bands of level l (1..L) all zero? */
int tile_ll_zero(const tile_plane *tp);
int tile_level_zero(const tile_plane *tp, uint32_t l);
/* fx_round_shift(v, TF_FRAC) of n values (to integer samples). */
void tile_samples_from_fixed(const int32_t *restrict v, size_t n, int32_t *restrict out);
/* Scratch of a tile_inverse at `level`: bytes of each of its large arrays
 * and of one line. */
void tile_inverse_sizes(int rule, uint32_t w, uint32_t h, uint32_t level, size_t *big, size_t *line);
/* Scratch bytes of tile_inverse_rule beyond tile_inverse's (TS_WORK). */
size_t tile_rule_line_bytes(int rule, uint32_t w, uint32_t h, uint32_t level);

#endif
