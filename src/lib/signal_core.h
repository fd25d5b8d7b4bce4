/* signal_core.h - what the encoder and the decoder of 1-D signals and
 * curves share (normative parts marked): the signal HEAD, the pieces, one
 * piece's quantized coefficients, the coding of its segments and its
 * reconstruction.  The container (chunks, CRCs, meta, stream digest) is
 * the image format's (container.c).
 *
 * Segments of a piece, as for an image tile: 0 the coarse band of every
 * channel, 1..L the details of level L + 1 - s of every channel (coarse to
 * fine), L + 1 (bounded files) the quantized residual of every channel. */
#ifndef SRSW_SIGNAL_CORE_H
#define SRSW_SIGNAL_CORE_H

#include "container.h"
#include "subdiv.h"
#include "bandcode.h"

#define SIG_FLAG_RESIDUAL 1u
#define SIG_FLAG_CLOSED 2u
#define SIG_FLAG_PREDICT 4u   /* predictive coding (signal_pred.c), no pyramid */
#define SIG_HEAD_FIXED 32
#define SIG_HEAD_MAX (SIG_HEAD_FIXED + 2 * (MAX_LEVELS + 1) + 1 + 4 * (MAX_LEVELS + 2) + 4 * SRSW_SIGNAL_MAX_PIECES)
#define SIG_DEFAULT_TILE 65536u
/* Context classes of the band coder (bandcode.h): details, coarse band,
 * residual of channel 0 / of the others. */
enum { SIG_CLS_DETAIL = 0, SIG_CLS_DETAIL_OTHER = 3, SIG_CLS_LL = 6, SIG_CLS_RESID0 = 8, SIG_CLS_RESID = 9 };

typedef struct sig_header {
    uint32_t version, kind, length, pieces, channels, bit_depth, rule, coords, tile_length, levels, quality, flags;
    int rho;
    int32_t max_error;
    uint32_t stream_id;
    uint16_t step[MAX_LEVELS + 1];     /* [0] coarse band, [l] details of level l */
    uint32_t nbounds;
    int32_t bounds[MAX_LEVELS + 2];
    uint32_t *piece_start;             /* pieces + 1 entries, the last = length */
    uint32_t block_length;             /* predictive files: samples per block */
    /* derived */
    int closed;
    uint32_t nsegments;
} sig_header;

static inline int sig_residual(const sig_header *h) { return (h->flags & SIG_FLAG_RESIDUAL) != 0; }
static inline int sig_predictive(const sig_header *h) { return (h->flags & SIG_FLAG_PREDICT) != 0; }
/* Segments per piece: coarse band, L detail levels, the residual; a
 * predictive file has one. */
static inline uint32_t sig_nsegments(const sig_header *h) {
    return sig_predictive(h) ? 1 : h->levels + 1 + (uint32_t)sig_residual(h);
}
size_t sig_header_size(const sig_header *h);
void sig_header_write(const sig_header *h, uint8_t *out);
/* Parse and validate (after header_kind said 1 or 2); allocates
 * piece_start from mem.  limit_pieces / limit_samples: 0 = none. */
int sig_header_parse(sig_header *h, const uint8_t *p, size_t n, srsw_mem *mem, uint64_t limit_pieces,
                     uint64_t limit_samples);
/* The piece table of a signal cut into tiles (allocated). */
int sig_pieces_from_tiles(sig_header *h, srsw_mem *mem);
void sig_header_free(sig_header *h, srsw_mem *mem);
int64_t sig_sample_min(const sig_header *h);
int64_t sig_sample_max(const sig_header *h);


/* One piece of `len` samples: lengths of the pyramid and the quantized
 * values of every channel, in one allocation. */
typedef struct sig_piece {
    uint32_t len, levels, channels;
    uint32_t axis[MAX_LEVELS + 1];   /* coarse length after l splits */
    uint32_t dlen[MAX_LEVELS + 1];   /* details of level l (1..L) */
    int32_t *ll[SRSW_SIGNAL_MAX_CHANNELS];
    int32_t *det[SRSW_SIGNAL_MAX_CHANNELS][MAX_LEVELS + 1];
    int32_t *resid[SRSW_SIGNAL_MAX_CHANNELS];
    int32_t *storage;
    uint32_t segs_done;
} sig_piece;

int sig_piece_alloc(sig_piece *p, const sig_header *h, uint32_t len, srsw_mem *mem);
void sig_piece_free(sig_piece *p, srsw_mem *mem);

/* Dequantization (normative): q != 0 gives sign(q) * (((64|q| + rho) s +
 * 2^13) >> 14), s = q_code_step(code), in units of 2^-SD_FRAC. */
int64_t sig_dequant(int32_t q, uint16_t code, int rho);

int sig_seg_encode(const sig_header *h, sig_piece *p, uint32_t s, rc_enc *e, bc_work *wk, srsw_mem *mem);
int sig_seg_decode(const sig_header *h, sig_piece *p, uint32_t s, const uint8_t *data, size_t n, bc_work *wk);

/* The piece after `level` splits from its first nsegs segments, as final
 * samples (interleaved, channels x p->axis[level]).  work: SIG_WORK_LINES
 * * (len + 2) int64 values. */
#define SIG_WORK_LINES 4
int sig_reconstruct(const sig_header *h, const sig_piece *p, sd_cache *lines, uint32_t level, uint32_t nsegs,
                    int32_t *out, int64_t *work);

/* ---- predictive coding (signal_pred.c; spec 17.6) ---- */
#define SIG_PRED_MAX_ORDER 63
#define SIG_PRED_MAX_BLOCK 65536u
#define SIG_PRED_EMAX 35    /* bit length of a quantized error: |q| step <= 2^34 */
#define SIG_PRED_CEMAX 16   /* bit length of a coefficient */
#define SIG_PRED_NK 41      /* magnitude classes */

typedef struct sig_pred_params {
    uint32_t mode;    /* 1: the difference to channel 0's output */
    uint32_t order, shift;
    int32_t coef[SIG_PRED_MAX_ORDER];
} sig_pred_params;

typedef struct sig_pred_ctx {
    rc_prob mag[2][SIG_PRED_NK][SIG_PRED_EMAX];   /* [channel 0 / others][class][t] */
    rc_prob mant[2][SIG_PRED_EMAX + 1][3];
    rc_prob sign[2][3];
    rc_prob cmag[5][SIG_PRED_CEMAX];
    rc_prob mode;
} sig_pred_ctx;

/* Per channel: the running magnitude sum and the last error's sign. */
typedef struct sig_pred_chan { uint64_t sum; uint32_t last; } sig_pred_chan;

typedef struct sig_pred_work {
    sig_pred_ctx *ctx;
    int64_t *hist;    /* block_length + SIG_PRED_MAX_ORDER */
    sig_pred_chan chan[SRSW_SIGNAL_MAX_CHANNELS];
} sig_pred_work;

/* Encoder search: largest order, windows (bit 0 rectangular, 1 Welch,
 * 2 Tukey 0.5), coefficient precisions to try (0 = none). */
typedef struct sig_pred_opts { uint32_t max_order; int windows; int precs[4]; int refits; } sig_pred_opts;

void sig_pred_ctx_init(sig_pred_ctx *x);
int sig_pred_work_init(sig_pred_work *w, const sig_header *h, srsw_mem *mem);
void sig_pred_work_free(sig_pred_work *w, srsw_mem *mem);
int sig_pred_decode(const sig_header *h, const uint8_t *data, size_t n, uint32_t len, int32_t *out,
                    sig_pred_work *w);
int sig_pred_encode(const sig_header *h, const int32_t *src, uint32_t len, int32_t *out, rc_enc *e,
                    const sig_pred_opts *po, srsw_mem *mem);

/* The arguments of srsw_signal_encode: SRSW_OK or SRSW_EINVAL. */
int sig_check_input(const srsw_signal *s, const srsw_signal_options *o);

#endif
