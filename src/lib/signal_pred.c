/* signal_pred.c - the predictive coding of 1-D signals (HEAD flag bit 2,
 * spec section 17.6).  A piece is cut into blocks; per block and channel
 * the stream holds a linear predictor (order, shift, integer coefficients,
 * and for channels after the first whether it predicts its difference to
 * channel 0), then the prediction errors quantized with step 2D + 1 (1 for
 * lossless files), coded with adaptive binary decisions whose contexts come
 * from the running mean of recent error magnitudes.  The decoder's
 * arithmetic here is normative and integer only; the encoder's choice of
 * predictors (Levinson-Durbin in double precision) is not. */
#include <math.h>
#include <stdlib.h>
#include "signal_core.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- the shared model (normative) ------------------------------------------ */

static int bitlen64(uint64_t v) { return v ? 64 - __builtin_clzll(v) : 0; }

/* Context of a magnitude from the running sum a (about 16 times the mean
 * of recent magnitudes): octaves, the first four values exact (half
 * octaves measured no better: more contexts to learn). */
static uint32_t mag_class(uint64_t a) {
    if (a < 4) return (uint32_t)a;
    return (uint32_t)bitlen64(a) + 1;   /* 4 .. 40: sum < 2^39 */
}

void sig_pred_ctx_init(sig_pred_ctx *x) {
    rc_prob_init(&x->mag[0][0][0], sizeof x->mag / sizeof(rc_prob), 2);
    rc_prob_init(&x->mant[0][0][0], sizeof x->mant / sizeof(rc_prob), 2);
    rc_prob_init(&x->sign[0][0], sizeof x->sign / sizeof(rc_prob), 2);
    rc_prob_init(&x->cmag[0][0], sizeof x->cmag / sizeof(rc_prob), 2);
    rc_prob_init(&x->mode, 1, 2);
}

/* Where the encoder's decisions go: the range coder, or (e = NULL) a
 * count of their cost in bits with the same probability updates, so that
 * the predictor search measures what the coder would spend. */
typedef struct sink { rc_enc *e; double bits; const float *cost; } sink;

#define COST_TAB 4097   /* cost[i] = -log2(i / 4096): a probability in 1/4096 */

static void cost_tab_init(float *cost) {
    cost[0] = 12;
    for (int i = 1; i < COST_TAB; i++) cost[i] = (float)-log2(i / 4096.0);
}

static inline void put_bit(sink *k, rc_prob *p, int bit) {
    if (k->e) { rc_enc_bit(k->e, p, bit); return; }
    uint32_t p0 = prob0(p);
    k->bits += k->cost[(bit ? 65536 - p0 : p0) >> 4];
    prob_update(p, bit);
}

static inline void put_bypass(sink *k, uint32_t v, int nb) {
    if (k->e) rc_enc_bypass(k->e, v, nb);
    else k->bits += nb;
}

/* A magnitude m: its bit length b as a unary code of up to emax decisions
 * ("b > t" for t = 0, 1, ...; none after b = emax), then the b - 1 bits
 * below its leading one, the first two adaptive (mant, when given: a
 * binary tree per length), the rest bypass. */
static void put_mag(sink *e, rc_prob *un, rc_prob (*mant)[3], uint64_t m, int emax) {
    int b = bitlen64(m);
    for (int t = 0; t < emax; t++) {
        put_bit(e, &un[t], b > t);
        if (b <= t) break;
    }
    int rest = b - 1, node = 1;
    for (; mant && rest > 0 && node < 4; rest--) {
        int bit = (int)((m >> (rest - 1)) & 1);
        put_bit(e, &mant[b][node - 1], bit);
        node = 2 * node + bit;
    }
    for (; rest > 0; rest -= rest > 16 ? 16 : rest) {
        int nb = rest > 16 ? 16 : rest;
        put_bypass(e, (uint32_t)((m >> (rest - nb)) & ((1u << nb) - 1)), nb);
    }
}

static uint64_t get_mag(rc_dec *d, rc_prob *un, rc_prob (*mant)[3], int emax) {
    int b = 0;
    while (b < emax && rc_dec_bit(d, &un[b])) b++;
    if (b == 0) return 0;
    uint64_t m = 1;
    int rest = b - 1, node = 1;
    for (; mant && rest > 0 && node < 4; rest--) {
        int bit = rc_dec_bit(d, &mant[b][node - 1]);
        m = 2 * m + (uint64_t)bit;
        node = 2 * node + bit;
    }
    for (; rest > 0; rest -= rest > 16 ? 16 : rest) {
        int nb = rest > 16 ? 16 : rest;
        m = (m << nb) | rc_dec_bypass(d, nb);
    }
    return m;
}

/* Block header of one channel: mode (channels after the first), order
 * (6 bypass bits), then shift (5 bypass bits) and the coefficients. */
static void put_params(sink *e, sig_pred_ctx *x, const sig_pred_params *bp, uint32_t c) {
    if (c) put_bit(e, &x->mode, (int)bp->mode);
    put_bypass(e, bp->order, 6);
    if (!bp->order) return;
    put_bypass(e, bp->shift, 5);
    for (uint32_t j = 0; j < bp->order; j++) {
        int32_t q = bp->coef[j];
        put_mag(e, x->cmag[j < 4 ? j : 4], NULL, (uint64_t)(q < 0 ? -(int64_t)q : q), SIG_PRED_CEMAX);
        if (q) put_bypass(e, q < 0, 1);
    }
}

static int get_params(rc_dec *d, sig_pred_ctx *x, sig_pred_params *bp, uint32_t c) {
    bp->mode = c ? (uint32_t)rc_dec_bit(d, &x->mode) : 0;
    bp->order = rc_dec_bypass(d, 6);
    bp->shift = 0;
    if (bp->order > SIG_PRED_MAX_ORDER) return SRSW_ECORRUPT;
    if (!bp->order) return SRSW_OK;
    bp->shift = rc_dec_bypass(d, 5);
    for (uint32_t j = 0; j < bp->order; j++) {
        int32_t m = (int32_t)get_mag(d, x->cmag[j < 4 ? j : 4], NULL, SIG_PRED_CEMAX);
        bp->coef[j] = m && rc_dec_bypass(d, 1) ? -m : m;
    }
    return SRSW_OK;
}

/* The prediction of the sample at piece position pos from the history
 * hp[-1], hp[-2], ... (values in the block's domain), clamped to it. */
static int64_t predict(const int64_t *hp, uint32_t pos, const sig_pred_params *bp, int64_t dlo, int64_t dhi) {
    int64_t p = 0;
    if (pos < bp->order) {
        p = pos ? hp[-1] : 0;
    } else {
        int64_t s = 0;
        for (uint32_t j = 0; j < bp->order; j++) s += (int64_t)bp->coef[j] * hp[-1 - (int64_t)j];
        p = fx_floor_shift(s, (int)bp->shift);
    }
    return p < dlo ? dlo : p > dhi ? dhi : p;
}

/* The running block of one channel: domain range, history, and where the
 * samples go.  hist[0 .. order) holds the order values before the block. */
typedef struct pred_run {
    const sig_header *h;
    const sig_pred_params *bp;
    int32_t *out;              /* the piece, interleaved */
    uint32_t c, start, n;      /* channel, first sample, count */
    int64_t lo, hi, dlo, dhi, step;
    int64_t *hist;
} pred_run;

static int64_t dom_base(const pred_run *r, uint32_t pos) {
    return r->bp->mode ? r->out[(size_t)pos * r->h->channels] : 0;
}

static void run_setup(pred_run *r, const sig_header *h, const sig_pred_params *bp, int32_t *out, uint32_t c,
                      uint32_t start, uint32_t n, int64_t *hist) {
    r->h = h; r->bp = bp; r->out = out; r->c = c; r->start = start; r->n = n; r->hist = hist;
    r->lo = sig_sample_min(h); r->hi = sig_sample_max(h);
    r->dlo = bp->mode ? r->lo - r->hi : r->lo;
    r->dhi = bp->mode ? r->hi - r->lo : r->hi;
    r->step = 2 * (int64_t)h->max_error + 1;
    for (uint32_t j = 1; j <= bp->order; j++) {
        int64_t v = 0;
        if (start >= j) v = r->out[(size_t)(start - j) * h->channels + c] - dom_base(r, start - j);
        hist[bp->order - j] = v;
    }
}

/* Sample i of the block from its prediction and quantized error q: the
 * output sample and the history value it leaves. */
static void run_put(pred_run *r, uint32_t i, int64_t pred, int64_t q) {
    const uint32_t pos = r->start + i;
    int64_t v = pred + q * r->step;
    v = v < r->dlo ? r->dlo : v > r->dhi ? r->dhi : v;
    int64_t base = dom_base(r, pos);
    int64_t s = base + v;
    s = s < r->lo ? r->lo : s > r->hi ? r->hi : s;
    r->out[(size_t)pos * r->h->channels + r->c] = (int32_t)s;
    r->hist[r->bp->order + i] = s - base;
}

/* Largest magnitude a quantized error may have: |q| step <= 2^34. */
static uint64_t mag_limit(int64_t step) { return ((uint64_t)1 << 34) / (uint64_t)step; }

static void state_update(sig_pred_chan *st, uint64_t m, int neg) {
    st->sum = st->sum - (st->sum >> 4) + m;
    st->last = m == 0 ? 0 : neg ? 2 : 1;
}

/* Decode one piece's segment into out (len samples x channels). */
int sig_pred_decode(const sig_header *h, const uint8_t *data, size_t n, uint32_t len, int32_t *out,
                    sig_pred_work *w) {
    rc_dec d;
    rc_dec_init(&d, data, n);
    sig_pred_ctx_init(w->ctx);
    memset(w->chan, 0, sizeof w->chan);
    sig_pred_params bp;
    for (uint32_t b0 = 0; b0 < len; b0 += h->block_length) {
        uint32_t bl = len - b0 < h->block_length ? len - b0 : h->block_length;
        for (uint32_t c = 0; c < h->channels; c++) {
            int rc = get_params(&d, w->ctx, &bp, c);
            if (rc) return rc;
            pred_run r;
            run_setup(&r, h, &bp, out, c, b0, bl, w->hist);
            const uint64_t lim = mag_limit(r.step);
            const int cls = c != 0;
            sig_pred_chan *st = &w->chan[c];
            for (uint32_t i = 0; i < bl; i++) {
                int64_t pred = predict(w->hist + bp.order + i, b0 + i, &bp, r.dlo, r.dhi);
                uint64_t m = get_mag(&d, w->ctx->mag[cls][mag_class(st->sum)], w->ctx->mant[cls], SIG_PRED_EMAX);
                if (m > lim) return SRSW_ECORRUPT;
                int neg = m && rc_dec_bit(&d, &w->ctx->sign[cls][st->last]);
                state_update(st, m, neg);
                run_put(&r, i, pred, neg ? -(int64_t)m : (int64_t)m);
            }
            if (rc_dec_overrun(&d)) return SRSW_ECORRUPT;
        }
    }
    return SRSW_OK;
}

int sig_pred_work_init(sig_pred_work *w, const sig_header *h, srsw_mem *mem) {
    memset(w, 0, sizeof *w);
    w->ctx = mem_alloc(mem, sizeof *w->ctx);
    w->hist = mem_alloc_array(mem, (size_t)h->block_length + SIG_PRED_MAX_ORDER, sizeof *w->hist);
    if (!w->ctx || !w->hist) { sig_pred_work_free(w, mem); return SRSW_ENOMEM; }
    return SRSW_OK;
}

void sig_pred_work_free(sig_pred_work *w, srsw_mem *mem) {
    mem_free(mem, w->ctx); mem_free(mem, w->hist);
    w->ctx = NULL; w->hist = NULL;
}

/* ---- encoder ------------------------------------------------------------------ */

/* Rounded quantization of a prediction error e with step 2D + 1: the
 * reconstruction pred + q step is within D of the sample. */
static int64_t quant_err(int64_t e, int64_t D, int64_t step) {
    int64_t q = ((e < 0 ? -e : e) + D) / step;
    return e < 0 ? -q : q;
}

/* Bits of a block of quantized errors, estimated per run of 16 as a
 * geometric law of their mean magnitude plus a sign per nonzero value. */
static double est_bits(const int64_t *q, uint32_t n) {
    double bits = 0;
    for (uint32_t i = 0; i < n; i += 16) {
        uint32_t k = n - i < 16 ? n - i : 16;
        double s = 0, nz = 0;
        for (uint32_t j = 0; j < k; j++) { double a = fabs((double)q[i + j]); s += a; nz += a > 0; }
        double m = s / k;
        if (m > 0) bits += k * ((m + 1) * log2(m + 1) - m * log2(m)) + nz;
    }
    return bits;
}

/* Quantize, predict and reconstruct one block of channel c with bp (the
 * decoder's arithmetic), leaving the quantized errors in q. */
static void enc_run(const sig_header *h, const sig_pred_params *bp, const int32_t *src, int32_t *out, uint32_t c,
                    uint32_t start, uint32_t n, int64_t *hist, int64_t *q) {
    pred_run r;
    run_setup(&r, h, bp, out, c, start, n, hist);
    const int64_t D = h->max_error;
    for (uint32_t i = 0; i < n; i++) {
        const uint32_t pos = start + i;
        int64_t pred = predict(hist + bp->order + i, pos, bp, r.dlo, r.dhi);
        int64_t x = (int64_t)src[(size_t)pos * h->channels + c] - dom_base(&r, pos);
        q[i] = quant_err(x - pred, D, r.step);
        run_put(&r, i, pred, q[i]);
    }
}

static double params_bits(const sig_pred_params *bp) {
    double b = 6 + (bp->order ? 5 : 0);
    for (uint32_t j = 0; j < bp->order; j++) b += 2 + 1.3 * bitlen64((uint64_t)llabs(bp->coef[j]));
    return b;
}

/* LPC of order 1..maxo of y[0..n) with a window (Levinson-Durbin on the
 * autocorrelation): lpc[o - 1][j] for o = 1..*got (*got < maxo when the
 * recursion stops early). */
static void lpc_levinson(const double *y, uint32_t n, uint32_t maxo, int window, double noise, double *wy,
                         double lpc[][SIG_PRED_MAX_ORDER], uint32_t *got) {
    double wsum = 0;
    for (uint32_t i = 0; i < n; i++) {
        double t = n > 1 ? (2.0 * i - (n - 1)) / (double)(n - 1) : 0;   /* -1 .. 1 */
        double wgt = 1.0;
        if (window == 1) wgt = 1 - t * t;                                 /* Welch */
        else if (window == 2) {                                            /* Tukey(0.5) */
            double a = fabs(t);
            wgt = a < 0.5 ? 1.0 : 0.5 * (1 + cos(M_PI * (a - 0.5) / 0.5));
        }
        wy[i] = y[i] * wgt;
        wsum += wgt * wgt;
    }
    double R[SIG_PRED_MAX_ORDER + 1];
    for (uint32_t k = 0; k <= maxo; k++) {
        double s = 0;
        for (uint32_t i = k; i < n; i++) s += wy[i] * wy[i - k];
        R[k] = s;
    }
    *got = 0;
    if (R[0] <= 0) return;
    /* a touch of white noise keeps the recursion stable; in bounded files
     * the history the decoder predicts from carries the quantization
     * noise (about uniform over a step): assuming it gives the predictor
     * for noisy inputs (Wiener) rather than for the clean signal */
    R[0] = R[0] * (1.0 + 1e-9) + noise * wsum;
    double a[SIG_PRED_MAX_ORDER + 1] = {0}, tmp[SIG_PRED_MAX_ORDER + 1], err = R[0];
    for (uint32_t o = 1; o <= maxo; o++) {
        double acc = R[o];
        for (uint32_t j = 1; j < o; j++) acc -= a[j] * R[o - j];
        double k = acc / err;
        if (!(fabs(k) < 1.0)) break;
        memcpy(tmp, a, sizeof tmp);
        a[o] = k;
        for (uint32_t j = 1; j < o; j++) a[j] = tmp[j] - k * tmp[o - j];
        err *= 1 - k * k;
        for (uint32_t j = 0; j < o; j++) lpc[o - 1][j] = a[j + 1];
        *got = o;
    }
}

/* Integer coefficients of precision `prec` bits (sign included), the
 * rounding error of each carried into the next. */
static void quantize_lpc(const double *a, uint32_t o, int prec, sig_pred_params *bp) {
    double mx = 0;
    for (uint32_t j = 0; j < o; j++) if (fabs(a[j]) > mx) mx = fabs(a[j]);
    int lg = mx > 0 ? (int)floor(log2(mx)) + 1 : 0;
    int shift = prec - 1 - lg;
    if (shift > 31) shift = 31;
    if (shift < 0) shift = 0;
    double lim = ldexp(1.0, SIG_PRED_CEMAX) - 1, carry = 0;
    bp->order = o; bp->shift = (uint32_t)shift;
    for (uint32_t j = 0; j < o; j++) {
        double v = a[j] * ldexp(1.0, shift) + carry;
        double r = floor(v + 0.5);
        if (r > lim) r = lim;
        if (r < -lim) r = -lim;
        carry = v - r;
        bp->coef[j] = (int32_t)r;
    }
}

/* Solve A a = b (o x o, symmetric positive definite) by Cholesky in
 * place; 0 when A is not positive definite. */
static int solve_spd(double *A, double *b, uint32_t o) {
    for (uint32_t i = 0; i < o; i++) {
        for (uint32_t j = 0; j <= i; j++) {
            double v = A[i * o + j];
            for (uint32_t k = 0; k < j; k++) v -= A[i * o + k] * A[j * o + k];
            if (i == j) { if (!(v > 0)) return 0; A[i * o + i] = sqrt(v); }
            else A[i * o + j] = v / A[j * o + j];
        }
    }
    for (uint32_t i = 0; i < o; i++) {
        double v = b[i];
        for (uint32_t k = 0; k < i; k++) v -= A[i * o + k] * b[k];
        b[i] = v / A[i * o + i];
    }
    for (uint32_t i = o; i-- > 0;) {
        double v = b[i];
        for (uint32_t k = i + 1; k < o; k++) v -= A[k * o + i] * b[k];
        b[i] = v / A[i * o + i];
    }
    return 1;
}

/* Least squares coefficients of order o predicting the block's targets
 * y[i] from the decoder's history of the last run (hist: the o values
 * before the block, then the block's outputs), i.e. the predictor fitted
 * to the noisy history a bounded decoder really has. */
static int refit(const double *y, const int64_t *hist, uint32_t n, uint32_t o, double *a) {
    double A[SIG_PRED_MAX_ORDER * SIG_PRED_MAX_ORDER] = {0}, b[SIG_PRED_MAX_ORDER] = {0};
    for (uint32_t i = 0; i < n; i++) {
        const int64_t *hp = hist + o + i;
        for (uint32_t j = 0; j < o; j++) {
            double vj = (double)hp[-1 - (int64_t)j];
            b[j] += vj * y[i];
            for (uint32_t k = 0; k <= j; k++) A[j * o + k] += vj * (double)hp[-1 - (int64_t)k];
        }
    }
    for (uint32_t j = 0; j < o; j++) {
        for (uint32_t k = 0; k < j; k++) A[k * o + j] = A[j * o + k];
        A[j * o + j] = A[j * o + j] * (1 + 1e-9) + 1e-9;
    }
    if (!solve_spd(A, b, o)) return 0;
    memcpy(a, b, o * sizeof *a);
    return 1;
}

static void code_block(sink *e, sig_pred_ctx *x, sig_pred_chan *st, const sig_pred_params *bp, uint32_t c,
                       const int64_t *q, uint32_t n) {
    put_params(e, x, bp, c);
    const int cls = c != 0;
    for (uint32_t i = 0; i < n; i++) {
        uint64_t m = (uint64_t)(q[i] < 0 ? -q[i] : q[i]);
        put_mag(e, x->mag[cls][mag_class(st->sum)], x->mant[cls], m, SIG_PRED_EMAX);
        if (m) put_bit(e, &x->sign[cls][st->last], q[i] < 0);
        state_update(st, m, q[i] < 0);
    }
}

/* Encoder scratch for the predictor search of a block. */
#define PRED_FINALISTS 4

typedef struct pred_search {
    double *y, *wy;
    int64_t *q;
    double (*lpc)[SIG_PRED_MAX_ORDER];
    /* the candidates of the fewest estimated bits, best first */
    sig_pred_params fin[PRED_FINALISTS];
    double fin_bits[PRED_FINALISTS];
    int nfin;
    sig_pred_ctx *ctx, *trial;   /* the coder's contexts; a copy to measure on */
    float *cost;
} pred_search;

/* Try bp on block [start, start + n) of channel c; keep it in *best when
 * its estimated bits are the fewest so far. */
static void try_params(const sig_header *h, const sig_pred_params *bp, const int32_t *src, int32_t *out,
                       uint32_t c, uint32_t start, uint32_t n, int64_t *hist, pred_search *ps) {
    enc_run(h, bp, src, out, c, start, n, hist, ps->q);
    double b = est_bits(ps->q, n) + params_bits(bp);
    int k = ps->nfin < PRED_FINALISTS ? ps->nfin++ : PRED_FINALISTS;
    if (k == PRED_FINALISTS && b >= ps->fin_bits[k - 1]) return;
    if (k == PRED_FINALISTS) k--;
    for (; k > 0 && ps->fin_bits[k - 1] > b; k--) { ps->fin[k] = ps->fin[k - 1]; ps->fin_bits[k] = ps->fin_bits[k - 1]; }
    ps->fin[k] = *bp; ps->fin_bits[k] = b;
}

/* The finalist the coder spends the fewest bits on, from its present
 * contexts (measured on a copy). */
static double measure(const sig_header *h, const sig_pred_params *bp, const int32_t *src, int32_t *out, uint32_t c,
                      uint32_t start, uint32_t n, int64_t *hist, pred_search *ps, const sig_pred_chan *st) {
    enc_run(h, bp, src, out, c, start, n, hist, ps->q);
    memcpy(ps->trial, ps->ctx, sizeof *ps->trial);
    sig_pred_chan s2 = *st;
    sink k = {NULL, 0, ps->cost};
    code_block(&k, ps->trial, &s2, bp, c, ps->q, n);
    return k.bits;
}

static const uint32_t cand_orders[] = {1, 2, 3, 4, 6, 8, 10, 12, 16, 20, 24, 28, 32, 40, 48, 56, 63};

/* The predictor of one block of channel c in one mode. */
static void search_mode(const sig_header *h, uint32_t mode, const int32_t *src, int32_t *out, uint32_t c,
                        uint32_t start, uint32_t n, int64_t *hist, pred_search *ps, const sig_pred_opts *po) {
    sig_pred_params bp;
    memset(&bp, 0, sizeof bp);
    bp.mode = mode;
    try_params(h, &bp, src, out, c, start, n, hist, ps);   /* order 0 */
    for (uint32_t i = 0; i < n; i++) {
        const size_t at = (size_t)(start + i) * h->channels;
        ps->y[i] = (double)src[at + c] - (mode ? (double)out[at] : 0.0);
    }
    uint32_t maxo = po->max_order < n / 4 ? po->max_order : n / 4;
    const double step = 2.0 * h->max_error + 1, nvar = (step * step - 1) / 12;
    for (int win = 0; win < 3 * (1 + (h->max_error > 0)); win++) {
        if (!(po->windows & (1 << (win % 3)))) continue;
        uint32_t got = 0;
        if (maxo) lpc_levinson(ps->y, n, maxo, win % 3, win >= 3 ? nvar : 0, ps->wy, ps->lpc, &got);
        for (size_t k = 0; k < sizeof cand_orders / sizeof cand_orders[0] && cand_orders[k] <= got; k++)
            for (int pi = 0; pi < 4; pi++) {
                if (!po->precs[pi]) continue;
                quantize_lpc(ps->lpc[cand_orders[k] - 1], cand_orders[k], po->precs[pi], &bp);
                bp.mode = mode;
                try_params(h, &bp, src, out, c, start, n, hist, ps);
            }
    }
}

/* Encode one piece (samples src, len x channels) into e; out gets the
 * decoder's reconstruction. */
int sig_pred_encode(const sig_header *h, const int32_t *src, uint32_t len, int32_t *out, rc_enc *e,
                    const sig_pred_opts *po, srsw_mem *mem) {
    sig_pred_work w;
    int rc = sig_pred_work_init(&w, h, mem);
    if (rc) return rc;
    pred_search ps;
    const size_t B = h->block_length;
    ps.y = mem_alloc_array(mem, B, sizeof *ps.y);
    ps.wy = mem_alloc_array(mem, B, sizeof *ps.wy);
    ps.q = mem_alloc_array(mem, B, sizeof *ps.q);
    ps.lpc = mem_alloc_array(mem, SIG_PRED_MAX_ORDER, sizeof *ps.lpc);
    ps.trial = mem_alloc(mem, sizeof *ps.trial);
    ps.cost = mem_alloc_array(mem, COST_TAB, sizeof *ps.cost);
    ps.ctx = w.ctx;
    if (!ps.y || !ps.wy || !ps.q || !ps.lpc || !ps.trial || !ps.cost) rc = SRSW_ENOMEM;
    sig_pred_ctx_init(w.ctx);
    if (!rc) cost_tab_init(ps.cost);
    sink sk = {e, 0, NULL};
    for (uint32_t b0 = 0; b0 < len && !rc; b0 += h->block_length) {
        uint32_t bl = len - b0 < h->block_length ? len - b0 : h->block_length;
        for (uint32_t c = 0; c < h->channels; c++) {
            ps.nfin = 0;
            search_mode(h, 0, src, out, c, b0, bl, w.hist, &ps, po);
            if (c) search_mode(h, 1, src, out, c, b0, bl, w.hist, &ps, po);
            sig_pred_params best = ps.fin[0];
            double best_bits = INFINITY;
            for (int f = 0; f < ps.nfin; f++) {
                double b = measure(h, &ps.fin[f], src, out, c, b0, bl, w.hist, &ps, &w.chan[c]);
                if (b < best_bits) { best_bits = b; best = ps.fin[f]; }
            }
            for (int it = 0; it < po->refits && best.order && bl > 4 * best.order; it++) {
                enc_run(h, &best, src, out, c, b0, bl, w.hist, ps.q);
                for (uint32_t i = 0; i < bl; i++) {
                    const size_t at = (size_t)(b0 + i) * h->channels;
                    ps.y[i] = (double)src[at + c] - (best.mode ? (double)out[at] : 0.0);
                }
                double a[SIG_PRED_MAX_ORDER];
                if (!refit(ps.y, w.hist, bl, best.order, a)) break;
                sig_pred_params cand = best;
                int better = 0;
                for (int pi = 0; pi < 4; pi++) {
                    if (!po->precs[pi]) continue;
                    quantize_lpc(a, best.order, po->precs[pi], &cand);
                    cand.mode = best.mode;
                    double b = measure(h, &cand, src, out, c, b0, bl, w.hist, &ps, &w.chan[c]);
                    if (b < best_bits) { best_bits = b; best = cand; better = 1; }
                }
                if (!better) break;
            }
            enc_run(h, &best, src, out, c, b0, bl, w.hist, ps.q);
            code_block(&sk, w.ctx, &w.chan[c], &best, c, ps.q, bl);
        }
    }
    mem_free(mem, ps.y); mem_free(mem, ps.wy); mem_free(mem, ps.q); mem_free(mem, ps.lpc); mem_free(mem, ps.trial); mem_free(mem, ps.cost);
    sig_pred_work_free(&w, mem);
    if (!rc) rc_enc_finish(e);
    return rc ? rc : e->failed ? SRSW_ENOMEM : SRSW_OK;
}
