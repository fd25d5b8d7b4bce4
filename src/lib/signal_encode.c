/* signal_encode.c - the encoder of 1-D signals and curves: pieces ->
 * pyramid of the chosen rule -> quantized bands -> LEVL chunks, coarse to
 * fine over all pieces.  Bounded files get the image path's residual: the
 * encoder reconstructs every piece with the decoder's arithmetic, codes
 * x - rec quantized with step 2D + 1, records the measured bound after
 * every segment, and finally decodes the whole file to check it. */
#include <math.h>
#include <stdlib.h>
#include "signal_core.h"
#include "quant.h"

void srsw_signal_options_default(srsw_signal_options *o) {
    memset(o, 0, sizeof *o);
    o->kind = SRSW_KIND_SIGNAL;
    o->rule = SRSW_RULE_CUBIC;
    o->quality = 75;
    o->max_error = -1;
}

int sig_check_input(const srsw_signal *s, const srsw_signal_options *o) {
    for (int i = 0; i < 2; i++) if (o->reserved[i]) return SRSW_EINVAL;
    if (o->coords < SRSW_SIGNAL_COORDS_AUTO || o->coords > SRSW_SIGNAL_COORDS_ORTHO) return SRSW_EINVAL;
    if (o->method < SRSW_METHOD_AUTO || o->method > SRSW_METHOD_PREDICT) return SRSW_EINVAL;
    if (o->kind != SRSW_KIND_SIGNAL && o->kind != SRSW_KIND_CURVE) return SRSW_EINVAL;
    if (!sd_rule_valid(o->rule, o->closed)) return SRSW_EINVAL;
    if (o->max_error < -1 || o->max_error > SRSW_SIGNAL_MAX_ERROR) return SRSW_EINVAL;
    if (o->max_error < 0 && (o->quality < 1 || o->quality > 100)) return SRSW_EINVAL;
    if (o->levels > MAX_LEVELS) return SRSW_EINVAL;
    if (o->tile_length && o->tile_length < SRSW_SIGNAL_MIN_TILE) return SRSW_EINVAL;
    if (!s || !s->samples || s->length == 0 || s->channels < 1 || s->channels > SRSW_SIGNAL_MAX_CHANNELS) return SRSW_EINVAL;
    if (s->bit_depth < SRSW_SIGNAL_MIN_DEPTH || s->bit_depth > SRSW_SIGNAL_MAX_DEPTH) return SRSW_EINVAL;
    if (o->coords == SRSW_SIGNAL_COORDS_ORTHO && s->bit_depth > SD_ORTHO_MAX_DEPTH) return SRSW_EINVAL;
    if (o->kind == SRSW_KIND_SIGNAL && s->pieces > 1) return SRSW_EINVAL;
    if (s->pieces > SRSW_SIGNAL_MAX_PIECES || (s->pieces > 1 && !s->piece_start)) return SRSW_EINVAL;
    if (s->pieces > 1) {
        if (s->piece_start[0] != 0) return SRSW_EINVAL;
        for (uint32_t k = 1; k < s->pieces; k++)
            if (s->piece_start[k] <= s->piece_start[k - 1] || s->piece_start[k] >= s->length) return SRSW_EINVAL;
    }
    const int64_t lo = -((int64_t)1 << (s->bit_depth - 1)), hi = ((int64_t)1 << (s->bit_depth - 1)) - 1;
    for (size_t i = 0; i < (size_t)s->length * s->channels; i++)
        if (s->samples[i] < lo || s->samples[i] > hi) return SRSW_EINVAL;
    return SRSW_OK;
}

static uint32_t piece_len(const sig_header *h, uint32_t k) { return h->piece_start[k + 1] - h->piece_start[k]; }

/* Levels: as asked, or until the longest piece stops splitting. */
static uint32_t auto_levels(const sig_header *h) {
    uint32_t longest = 0, L = 0;
    for (uint32_t k = 0; k < h->pieces; k++) if (piece_len(h, k) > longest) longest = piece_len(h, k);
    while (L < MAX_LEVELS && sd_detail_len((int)h->rule, h->closed, sd_axis_len((int)h->rule, h->closed, longest, L)))
        L++;
    return L;
}

/* ---- steps ------------------------------------------------------------------ */

/* L2 norm of the level-0 signal made by one unit coefficient in the middle
 * of band `l` (0: the coarse band) of a piece of p's geometry, through the
 * decoder's synthesis, so that steps can give every band the same
 * distortion per coefficient. */
static double synthesis_norm(const sig_header *h, const sig_piece *p, sd_cache *lines, uint32_t l, int64_t *w) {
    const uint32_t L = h->levels, len = p->len + 2;
    int64_t *cur = w, *next = w + len, *det = w + 2 * (size_t)len, *acc = w + 3 * (size_t)len;
    const int64_t amp = (int64_t)1 << 24;
    uint32_t n0 = l == 0 ? p->axis[L] : p->dlen[l];
    if (!n0) return 1.0;
    memset(cur, 0, len * sizeof *cur);
    if (l == 0) cur[n0 / 2] = amp;
    for (uint32_t k = L; k >= 1; k--) {
        if (!p->dlen[k]) continue;
        const sd_line *t = sd_cache_get(lines, (int)h->rule, h->closed, sd_fit_len((int)h->rule, h->closed, p->axis[k - 1]));
        if (!t) return 1.0;
        memset(det, 0, p->dlen[k] * sizeof *det);
        if (k == l) det[n0 / 2] = amp;
        if (k == l && h->coords) sd_from_ortho(&t->fq, det, acc);
        sd_synth(t, cur, det, next);
        int64_t *s = cur; cur = next; next = s;
    }
    double ss = 0;
    for (uint32_t i = 0; i < p->len; i++) ss += (double)cur[i] * (double)cur[i];
    double nrm = sqrt(ss) / (double)amp;
    return nrm > 1e-3 ? nrm : 1e-3;
}

/* Step codes for base step delta (sample units): each band's step is
 * delta over its synthesis norm.  Above 24 bits a step is at least
 * 2^(depth - 23) samples, so that every index (|coefficient| < 2^(depth+1))
 * stays below the band coder's 2^25. */
static int make_steps(sig_header *h, sd_cache *lines, double delta, srsw_mem *mem) {
    uint32_t longest = 0, k0 = 0;
    for (uint32_t k = 0; k < h->pieces; k++) if (piece_len(h, k) > longest) { longest = piece_len(h, k); k0 = k; }
    sig_piece p;
    int rc = sig_piece_alloc(&p, h, piece_len(h, k0), mem);
    int64_t *w = rc ? NULL : mem_alloc_array(mem, SIG_WORK_LINES * ((size_t)p.len + 2), sizeof *w);
    if (!rc && !w) rc = SRSW_ENOMEM;
    for (uint32_t l = 0; l <= h->levels && !rc; l++) {
        double s = delta / synthesis_norm(h, &p, lines, l, w);
        if (h->bit_depth > 24 && s < ldexp(1.0, (int)h->bit_depth - 23)) s = ldexp(1.0, (int)h->bit_depth - 23);
        h->step[l] = q_step_code(s * 65536.0);
    }
    mem_free(mem, w);
    sig_piece_free(&p, mem);
    return rc;
}

/* Dead-zone quantizer of a value in 2^-SD_FRAC units (encoder only). */
static int32_t quantize(int64_t v, uint16_t code, double theta) {
    double a = fabs((double)v) * 256.0 / (double)q_code_step(code);
    double q = floor(a + theta);
    if (q > Q_MAX_MAG) q = Q_MAX_MAG;
    return v < 0 ? -(int32_t)q : (int32_t)q;
}

/* ---- one encode ---------------------------------------------------------------- */

typedef struct seg_bytes { uint8_t *p; uint32_t len, crc; } seg_bytes;

typedef struct enc_state {
    const srsw_signal *sig;
    sig_header h;
    srsw_mem *mem;
    sd_cache lines;
    bc_work wk;
    seg_bytes *segs;          /* [s * pieces + k] */
    int32_t *rec;             /* one piece, interleaved */
    int64_t *x, *a, *b, *work64;
    double *dwork;
    double theta;
    sig_pred_opts popts;
} enc_state;

/* Analysis of channel c of piece k into p (quantized). */
static int analyze_channel(enc_state *es, sig_piece *p, uint32_t k, uint32_t c) {
    const sig_header *h = &es->h;
    const uint32_t C = h->channels, start = h->piece_start[k];
    int64_t *cur = es->a, *next = es->b;
    for (uint32_t i = 0; i < p->len; i++) cur[i] = (int64_t)es->sig->samples[(size_t)(start + i) * C + c] * (1 << SD_FRAC);
    for (uint32_t l = 1; l <= h->levels; l++) {
        if (!p->dlen[l]) continue;
        uint32_t m0 = p->axis[l - 1], m = sd_fit_len((int)h->rule, h->closed, m0);
        if (m > m0) cur[m - 1] = cur[m0 - 1];   /* repeat the last value */
        const sd_line *t = sd_cache_get(&es->lines, (int)h->rule, h->closed, m);
        if (!t) return SRSW_ENOMEM;
        sd_analyze(t, cur, next, es->work64, es->dwork);
        if (h->coords) sd_to_ortho(&t->fq, es->work64, es->work64 + p->len + 2);
        for (uint32_t i = 0; i < p->dlen[l]; i++) p->det[c][l][i] = quantize(es->work64[i], h->step[l], es->theta);
        int64_t *s = cur; cur = next; next = s;
    }
    for (uint32_t i = 0; i < p->axis[h->levels]; i++) p->ll[c][i] = quantize(cur[i], h->step[0], es->theta);
    return SRSW_OK;
}

static int32_t piece_error(const enc_state *es, uint32_t len, uint32_t k) {
    const uint32_t C = es->h.channels;
    const int32_t *src = es->sig->samples + (size_t)es->h.piece_start[k] * C;
    int64_t m = 0;
    for (size_t i = 0; i < (size_t)len * C; i++) {
        int64_t d = llabs((int64_t)src[i] - es->rec[i]);
        if (d > m) m = d;
    }
    return m > INT32_MAX ? INT32_MAX : (int32_t)m;
}

/* Segment s of piece k from the coder e (rc: how coding went); frees e. */
static int keep_segment(enc_state *es, uint32_t k, uint32_t s, rc_enc *e, int rc) {
    if (!rc && e->len > RSW_MAX_CHUNK) rc = SRSW_ELIMIT;
    seg_bytes *sb = &es->segs[(size_t)s * es->h.pieces + k];
    if (!rc) {
        sb->p = mem_alloc_scratch(es->mem, e->len ? e->len : 1);
        if (!sb->p) rc = SRSW_ENOMEM;
        else { memcpy(sb->p, e->buf, e->len); sb->len = (uint32_t)e->len; sb->crc = srsw_crc32(0, e->buf, e->len); }
    }
    rc_enc_free(e);
    return rc;
}

static int code_segment(enc_state *es, sig_piece *p, uint32_t k, uint32_t s) {
    rc_enc e;
    rc_enc_init(&e, es->mem);
    return keep_segment(es, k, s, &e, sig_seg_encode(&es->h, p, s, &e, &es->wk, es->mem));
}

/* Bounded files: residual against the decoder's reconstruction, and the
 * bound after every segment count (bounds[] holds the maxima so far). */
static int bounded_piece(enc_state *es, sig_piece *p, uint32_t k) {
    sig_header *h = &es->h;
    const uint32_t C = h->channels, L = h->levels;
    const int32_t *src = es->sig->samples + (size_t)h->piece_start[k] * C;
    const int64_t D = h->max_error, step = 2 * D + 1;
    for (uint32_t n = 1; n <= L + 1; n++) {
        int rc = sig_reconstruct(h, p, &es->lines, 0, n, es->rec, es->work64);
        if (rc) return rc;
        int32_t e = piece_error(es, p->len, k);
        if (e > h->bounds[n - 1]) h->bounds[n - 1] = e;
    }
    for (uint32_t c = 0; c < C; c++)
        for (uint32_t i = 0; i < p->len; i++) {
            int64_t r = (int64_t)src[(size_t)i * C + c] - es->rec[(size_t)i * C + c];
            int64_t q = (llabs(r) + D) / step;
            if (q > Q_MAX_MAG) return SRSW_ELIMIT;
            p->resid[c][i] = (int32_t)(r < 0 ? -q : q);
        }
    int rc = sig_reconstruct(h, p, &es->lines, 0, L + 2, es->rec, es->work64);
    if (rc) return rc;
    int32_t e = piece_error(es, p->len, k);
    if (e > h->bounds[L + 1]) h->bounds[L + 1] = e;
    return SRSW_OK;
}

static int encode_piece(enc_state *es, uint32_t k) {
    sig_piece p;
    int rc = sig_piece_alloc(&p, &es->h, piece_len(&es->h, k), es->mem);
    for (uint32_t c = 0; c < es->h.channels && !rc; c++) rc = analyze_channel(es, &p, k, c);
    if (!rc && sig_residual(&es->h)) rc = bounded_piece(es, &p, k);
    for (uint32_t s = 0; s < es->h.nsegments && !rc; s++) rc = code_segment(es, &p, k, s);
    sig_piece_free(&p, es->mem);
    return rc;
}

/* A predictive piece: one segment, and its error as the bound. */
static int encode_piece_pred(enc_state *es, uint32_t k) {
    rc_enc e;
    rc_enc_init(&e, es->mem);
    const uint32_t len = piece_len(&es->h, k);
    const int32_t *src = es->sig->samples + (size_t)es->h.piece_start[k] * es->h.channels;
    int rc = sig_pred_encode(&es->h, src, len, es->rec, &e, &es->popts, es->mem);
    if (!rc) {
        int32_t err = piece_error(es, len, k);
        if (err > es->h.bounds[0]) es->h.bounds[0] = err;
    }
    return keep_segment(es, k, 0, &e, rc);
}

/* The file: signature, HEAD, meta, LEVL(0..nsegments-1), IEND. */
static int write_file(enc_state *es, const srsw_metadata *meta, size_t nmeta, obuf *o) {
    sig_header *h = &es->h;
    uint32_t digest = 0;
    for (size_t i = 0; i < (size_t)h->nsegments * h->pieces; i++) {
        uint8_t b[4];
        wr32(b, es->segs[i].crc);
        digest = srsw_crc32(digest, b, 4);
    }
    h->stream_id = digest;
    int rc = obuf_put(o, rsw_signature, RSW_SIG_LEN);
    uint8_t *head = rc ? NULL : mem_alloc(es->mem, sig_header_size(h));
    if (!rc && !head) rc = SRSW_ENOMEM;
    if (!rc) { sig_header_write(h, head); rc = obuf_chunk(o, "HEAD", head, sig_header_size(h)); }
    mem_free(es->mem, head);
    for (size_t i = 0; i < nmeta && !rc; i++) rc = meta_chunk_write(o, &meta[i], es->mem);
    for (uint32_t s = 0; s < h->nsegments && !rc; s++) {
        uint64_t len = 5 + 8 * (uint64_t)h->pieces;
        for (uint32_t k = 0; k < h->pieces; k++) len += es->segs[(size_t)s * h->pieces + k].len;
        if (len > RSW_MAX_CHUNK) { rc = SRSW_ELIMIT; break; }
        uint8_t *d = mem_alloc_scratch(es->mem, (size_t)len);
        if (!d) { rc = SRSW_ENOMEM; break; }
        d[0] = (uint8_t)s;
        wr32(d + 1, h->stream_id);
        uint8_t *t = d + 5, *q = d + 5 + 8 * (size_t)h->pieces;
        for (uint32_t k = 0; k < h->pieces; k++) {
            const seg_bytes *sb = &es->segs[(size_t)s * h->pieces + k];
            wr32(t, sb->len); wr32(t + 4, sb->crc); t += 8;
            memcpy(q, sb->p, sb->len); q += sb->len;
        }
        rc = obuf_chunk(o, "LEVL", d, (size_t)len);
        mem_free(es->mem, d);
    }
    if (!rc) rc = obuf_chunk(o, "IEND", NULL, 0);
    return rc ? rc : o->failed ? SRSW_ENOMEM : SRSW_OK;
}

static void enc_free(enc_state *es) {
    if (es->segs)
        for (size_t i = 0; i < (size_t)es->h.nsegments * es->h.pieces; i++) mem_free(es->mem, es->segs[i].p);
    mem_free(es->mem, es->segs);
    mem_free(es->mem, es->rec); mem_free(es->mem, es->x); mem_free(es->mem, es->a); mem_free(es->mem, es->b);
    mem_free(es->mem, es->work64); mem_free(es->mem, es->dwork);
    bc_work_free(&es->wk);
    sd_cache_free(&es->lines);
    sig_header_free(&es->h, es->mem);
}

/* How one encode is made: the pyramid with base step delta, or (block >
 * 0) prediction in blocks of that many samples. */
typedef struct enc_plan { double delta; uint32_t block; int coords; } enc_plan;

static int build_header(sig_header *h, const srsw_signal *s, const srsw_signal_options *o, const enc_plan *pl,
                        srsw_mem *mem) {
    memset(h, 0, sizeof *h);
    h->version = SRSW_FORMAT_VERSION;
    h->kind = (uint32_t)o->kind;
    h->length = s->length; h->channels = s->channels; h->bit_depth = s->bit_depth;
    h->rule = (uint32_t)o->rule; h->closed = o->closed;
    h->flags = (o->closed ? SIG_FLAG_CLOSED : 0) | (o->max_error >= 0 ? SIG_FLAG_RESIDUAL : 0);
    h->max_error = o->max_error;
    h->quality = o->max_error >= 0 ? 0 : (uint32_t)o->quality;
    if (h->kind == SRSW_KIND_SIGNAL) {
        h->tile_length = o->tile_length ? o->tile_length : SIG_DEFAULT_TILE;
        h->pieces = (uint32_t)(((uint64_t)h->length + h->tile_length - 1) / h->tile_length);
        int rc = sig_pieces_from_tiles(h, mem);
        if (rc) return rc;
    } else {
        h->pieces = s->pieces ? s->pieces : 1;
        h->piece_start = mem_alloc_array(mem, (size_t)h->pieces + 1, sizeof *h->piece_start);
        if (!h->piece_start) return SRSW_ENOMEM;
        for (uint32_t k = 0; k < h->pieces; k++) h->piece_start[k] = s->pieces > 1 ? s->piece_start[k] : 0;
        h->piece_start[h->pieces] = h->length;
    }
    if (pl->block) {
        h->flags |= SIG_FLAG_PREDICT;
        h->block_length = pl->block;
        h->levels = 0;
    } else {
        h->levels = o->levels ? o->levels : auto_levels(h);
        h->coords = (uint32_t)pl->coords;
    }
    h->nsegments = sig_nsegments(h);
    h->nbounds = sig_residual(h) ? h->nsegments : 0;
    return SRSW_OK;
}

static int encode_once(const srsw_signal *s, const srsw_signal_options *o, const srsw_metadata *meta, size_t nmeta,
                       srsw_mem *mem, const srsw_allocator *alloc, const enc_plan *pl, obuf *out, int32_t *bound) {
    enc_state es;
    memset(&es, 0, sizeof es);
    es.sig = s; es.mem = mem;
    es.theta = o->max_error >= 0 ? 0.5 : 0.375;
    sd_cache_init(&es.lines, mem, 1);
    bc_work_init(&es.wk, mem);
    es.popts = (sig_pred_opts){SIG_PRED_MAX_ORDER, 7, {7, 9, 11, 13}, 3};
    int rc = build_header(&es.h, s, o, pl, mem);
    if (!rc && !pl->block) rc = make_steps(&es.h, &es.lines, pl->delta, mem);
    uint32_t longest = 0;
    for (uint32_t k = 0; !rc && k < es.h.pieces; k++) if (piece_len(&es.h, k) > longest) longest = piece_len(&es.h, k);
    size_t L2 = (size_t)longest + 2;
    if (!rc) {
        es.segs = mem_alloc_array(mem, (size_t)es.h.nsegments * es.h.pieces, sizeof *es.segs);
        es.rec = mem_alloc_array(mem, L2 * s->channels, sizeof *es.rec);
        es.a = mem_alloc_array(mem, L2, sizeof *es.a);
        es.b = mem_alloc_array(mem, L2, sizeof *es.b);
        es.work64 = mem_alloc_array(mem, SIG_WORK_LINES * L2, sizeof *es.work64);
        es.dwork = mem_alloc_array(mem, 3 * L2, sizeof *es.dwork);
        if (!es.segs || !es.rec || !es.a || !es.b || !es.work64 || !es.dwork) rc = SRSW_ENOMEM;
    }
    for (uint32_t k = 0; k < es.h.pieces && !rc; k++) rc = pl->block ? encode_piece_pred(&es, k) : encode_piece(&es, k);
    if (!rc) { obuf_init(out, alloc); rc = write_file(&es, meta, nmeta, out); if (rc) obuf_release(out); }
    if (!rc) *bound = sig_residual(&es.h) ? es.h.bounds[es.h.nsegments - 1] : -1;
    if (!rc && sig_residual(&es.h) && *bound > es.h.max_error) { obuf_release(out); rc = SRSW_EBOUND; }
    enc_free(&es);
    return rc;
}

/* Decode what was written and check every sample against the bound. */
static int verify_bound(const srsw_signal *s, const uint8_t *data, size_t n, int32_t D, const srsw_allocator *alloc) {
    srsw_decode_options dopt;
    srsw_decode_options_default(&dopt);
    dopt.max_memory = 0; dopt.max_pixels = 0; dopt.max_tiles = 0;
    srsw_signal back;
    int rc = srsw_signal_decode(data, n, 0, &dopt, alloc, &back, NULL, NULL, NULL);
    if (rc) { srsw_signal_free(alloc, &back, NULL, 0); return rc == SRSW_ENOMEM ? rc : SRSW_EBOUND; }
    if (back.length != s->length || back.channels != s->channels) rc = SRSW_EBOUND;
    for (size_t i = 0; !rc && i < (size_t)s->length * s->channels; i++)
        if (llabs((int64_t)back.samples[i] - s->samples[i]) > D) rc = SRSW_EBOUND;
    srsw_signal_free(alloc, &back, NULL, 0);
    return rc;
}

/* Base step (sample units) of a lossy file: doubling every 8 quality
 * points, 0.5 at 100; in units of 2^(depth - 16) for depths above 16. */
static double lossy_delta(const srsw_signal *s, int quality) {
    double unit = s->bit_depth > 16 ? ldexp(1.0, (int)s->bit_depth - 16) : 1.0;
    return 0.5 * pow(2.0, (100 - quality) / 8.0) * unit;
}

/* Bounded files try a few base steps and keep the smallest file: the
 * image path's 1.2 (2D + 1) times 1, 2, 4 (3, 6, 12 for lossless). */
static double bounded_delta(int32_t D, int k) {
    static const double mul[3] = {1.0, 2.0, 4.0};
    return (D == 0 ? 3.0 : 1.2 * (2.0 * D + 1.0)) * mul[k];
}

/* The coordinates to try (HEAD values, spec 17.5): as asked; auto tries
 * orthonormal ones (where the depth allows) and, for bounded files, the
 * paper's too. */
static int coords_to_try(const srsw_signal *s, const srsw_signal_options *o, int *list) {
    if (o->coords == SRSW_SIGNAL_COORDS_PAPER || s->bit_depth > SD_ORTHO_MAX_DEPTH) { list[0] = 0; return 1; }
    list[0] = 1;
    if (o->coords == SRSW_SIGNAL_COORDS_ORTHO || o->max_error < 0) return 1;
    list[1] = 0;
    return 2;
}

/* The encodes a bounded file tries, the smallest kept: three base steps
 * of the pyramid in each coordinates to try, prediction with blocks of
 * 2^10 .. 2^16 samples (within a tile; a short signal also as one block). */
#define MAX_PLANS (3 * 2 + 8)
static int bounded_plans(const srsw_signal *s, const srsw_signal_options *o, enc_plan *pl) {
    int n = 0, coords[2], nc = coords_to_try(s, o, coords);
    if (o->method != SRSW_METHOD_PREDICT)
        for (int c = 0; c < nc; c++)
            for (int k = 0; k < 3; k++) pl[n++] = (enc_plan){bounded_delta(o->max_error, k), 0, coords[c]};
    if (o->method == SRSW_METHOD_SUBDIV) return n;
    uint32_t cap = o->kind == SRSW_KIND_CURVE ? SIG_PRED_MAX_BLOCK : o->tile_length ? o->tile_length : SIG_DEFAULT_TILE;
    if (s->length < cap) cap = s->length;
    if (cap < SRSW_SIGNAL_MIN_TILE) cap = SRSW_SIGNAL_MIN_TILE;
    for (uint32_t b = 1024; b <= SIG_PRED_MAX_BLOCK; b *= 2) {
        pl[n++] = (enc_plan){0, b < cap ? b : cap, 0};
        if (b >= cap) break;
    }
    return n;
}

int srsw_signal_encode(const srsw_signal *s, const srsw_signal_options *opt, const srsw_metadata *meta,
                       size_t meta_count, const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                       int32_t *certified_bound) {
    if (!out || !out_size || !opt || !mem_hooks_valid(alloc) || (meta_count && !meta)) return SRSW_EINVAL;
    *out = NULL; *out_size = 0;
    int rc = sig_check_input(s, opt);
    if (rc) return rc;
    srsw_mem mem;
    mem_init(&mem, alloc, 0);
    obuf best;
    memset(&best, 0, sizeof best);
    int32_t bound = -1;
    if (opt->max_error < 0) {
        int coords[2];
        coords_to_try(s, opt, coords);
        enc_plan pl = {lossy_delta(s, opt->quality), 0, coords[0]};
        rc = encode_once(s, opt, meta, meta_count, &mem, alloc, &pl, &best, &bound);
    } else {
        enc_plan plans[MAX_PLANS];
        int n = bounded_plans(s, opt, plans);
        for (int k = 0; k < n; k++) {
            obuf trial;
            int32_t b;
            int trc = encode_once(s, opt, meta, meta_count, &mem, alloc, &plans[k], &trial, &b);
            if (trc) { rc = trc; break; }
            if (!best.p || trial.len < best.len) { obuf_release(&best); best = trial; bound = b; }
            else obuf_release(&trial);
        }
        if (!rc) rc = verify_bound(s, best.p, best.len, opt->max_error, alloc);
    }
    if (rc) { obuf_release(&best); return rc; }
    *out = best.p; *out_size = best.len;
    if (certified_bound) *certified_bound = bound;
    return SRSW_OK;
}
