/* signal_core.c - signal HEAD, pieces, segment coding and reconstruction
 * of the 1-D path (see signal_core.h). */
#include "signal_core.h"
#include "quant.h"

/* ---- HEAD ------------------------------------------------------------------ */
/* The fixed part has the image HEAD's offsets (kind at 26), with these
 * meanings: 1 length, 5 pieces, 9 channels, 10 bit depth, 11 colour (0),
 * 12 rule, 13 coords (1: details in orthonormal coordinates), 14 tile length (signals; 0 for curves), 18
 * levels, 19 quality, 20 rho, 21 flags, 22 max_error, 28 stream id.  Then
 * L + 1 step codes (level 1 .. L, then the coarse band), nbounds, bounds,
 * and for curves the starts of pieces 1 .. pieces-1. */

static int has_piece_table(const sig_header *h) { return h->kind == SRSW_KIND_CURVE; }

/* Predictive files have no steps: a u32 block length in their place. */
static size_t steps_size(const sig_header *h) { return sig_predictive(h) ? 4 : 2 * ((size_t)h->levels + 1); }

size_t sig_header_size(const sig_header *h) {
    return SIG_HEAD_FIXED + steps_size(h) + 1 + 4 * (size_t)h->nbounds +
           (has_piece_table(h) ? 4 * ((size_t)h->pieces - 1) : 0);
}

void sig_header_write(const sig_header *h, uint8_t *o) {
    memset(o, 0, SIG_HEAD_FIXED);
    o[0] = (uint8_t)h->version;
    wr32(o + 1, h->length); wr32(o + 5, h->pieces);
    o[9] = (uint8_t)h->channels; o[10] = (uint8_t)h->bit_depth;
    o[12] = (uint8_t)h->rule; o[13] = (uint8_t)h->coords;
    wr32(o + 14, h->tile_length);
    o[18] = (uint8_t)h->levels; o[19] = (uint8_t)h->quality;
    o[20] = (uint8_t)(int8_t)h->rho; o[21] = (uint8_t)h->flags;
    wr32(o + 22, (uint32_t)h->max_error);
    o[HEAD_KIND_OFFSET] = (uint8_t)h->kind;
    o[HEAD_REVISION_OFFSET] = head_revision(h->version);
    wr32(o + 28, h->stream_id);
    uint8_t *p = o + SIG_HEAD_FIXED;
    if (sig_predictive(h)) {
        wr32(p, h->block_length); p += 4;
    } else {
        for (uint32_t l = 1; l <= h->levels; l++) { wr16(p, h->step[l]); p += 2; }
        wr16(p, h->step[0]); p += 2;
    }
    *p++ = (uint8_t)h->nbounds;
    for (uint32_t i = 0; i < h->nbounds; i++) { wr32(p, (uint32_t)h->bounds[i]); p += 4; }
    if (has_piece_table(h))
        for (uint32_t k = 1; k < h->pieces; k++) { wr32(p, h->piece_start[k]); p += 4; }
}

void sig_header_free(sig_header *h, srsw_mem *mem) { mem_free(mem, h->piece_start); h->piece_start = NULL; }

int sig_pieces_from_tiles(sig_header *h, srsw_mem *mem) {
    h->piece_start = mem_alloc_array(mem, (size_t)h->pieces + 1, sizeof *h->piece_start);
    if (!h->piece_start) return SRSW_ENOMEM;
    for (uint32_t k = 0; k < h->pieces; k++) h->piece_start[k] = k * h->tile_length;
    h->piece_start[h->pieces] = h->length;
    return SRSW_OK;
}

/* Field checks in the order of the spec (section 17.2). */
static int check_fields(const sig_header *h) {
    if (h->length == 0 || h->pieces == 0 || h->pieces > h->length) return SRSW_ECORRUPT;
    if (h->channels < 1 || h->channels > SRSW_SIGNAL_MAX_CHANNELS) return SRSW_ECORRUPT;
    if (h->bit_depth < SRSW_SIGNAL_MIN_DEPTH || h->bit_depth > SRSW_SIGNAL_MAX_DEPTH) return SRSW_ECORRUPT;
    if (!sd_rule_valid((int)h->rule, h->closed)) return h->rule > SD_RULE_MAX ? SRSW_EUNSUPPORTED : SRSW_ECORRUPT;
    if (h->levels > MAX_LEVELS || h->quality > 100) return SRSW_ECORRUPT;
    if (h->flags & ~(SIG_FLAG_RESIDUAL | SIG_FLAG_CLOSED | SIG_FLAG_PREDICT)) return SRSW_ECORRUPT;
    /* orthonormal coordinates: a pyramid of data of at most 24 bits */
    if (h->coords > 1 || (h->coords && (sig_predictive(h) || h->bit_depth > SD_ORTHO_MAX_DEPTH))) return SRSW_ECORRUPT;
    /* predictive: bounded, no pyramid, blocks of 16 .. 65536 (and within a
     * signal's tiles) */
    if (sig_predictive(h) && (h->levels != 0 || !sig_residual(h) || h->block_length < SRSW_SIGNAL_MIN_TILE ||
                              h->block_length > SIG_PRED_MAX_BLOCK ||
                              (h->kind == SRSW_KIND_SIGNAL && h->block_length > h->tile_length)))
        return SRSW_ECORRUPT;
    if (sig_residual(h) ? h->max_error < 0 || h->max_error > SRSW_SIGNAL_MAX_ERROR : h->max_error != -1)
        return SRSW_ECORRUPT;
    if (h->kind == SRSW_KIND_SIGNAL) {
        if (h->tile_length < SRSW_SIGNAL_MIN_TILE) return SRSW_ECORRUPT;
        if (h->pieces != (uint32_t)(((uint64_t)h->length + h->tile_length - 1) / h->tile_length)) return SRSW_ECORRUPT;
    } else if (h->tile_length != 0 || h->pieces > SRSW_SIGNAL_MAX_PIECES) {
        return SRSW_ECORRUPT;
    }
    if (h->nbounds != 0 && h->nbounds != h->nsegments) return SRSW_ECORRUPT;
    for (uint32_t i = 0; i < h->nbounds; i++)
        if (h->bounds[i] < 0) return SRSW_ECORRUPT;   /* 32-bit data: a coarse bound may pass 2^30 */
    for (uint32_t l = 0; l <= h->levels && !sig_predictive(h); l++)
        if (!q_code_valid(h->step[l])) return SRSW_ECORRUPT;
    return SRSW_OK;
}

int sig_header_parse(sig_header *h, const uint8_t *o, size_t n, srsw_mem *mem, uint64_t limit_pieces,
                     uint64_t limit_samples) {
    memset(h, 0, sizeof *h);
    int kind = header_kind(o, n);
    if (kind < 0) return kind;
    if (kind == SRSW_KIND_IMAGE) return SRSW_EUNSUPPORTED;
    h->kind = (uint32_t)kind;
    h->version = o[0];
    h->length = rd32(o + 1); h->pieces = rd32(o + 5);
    h->channels = o[9]; h->bit_depth = o[10];
    if (o[11]) return SRSW_ECORRUPT;   /* colour: none yet */
    h->rule = o[12]; h->coords = o[13];
    h->tile_length = rd32(o + 14);
    h->levels = o[18]; h->quality = o[19];
    h->rho = (int8_t)o[20]; h->flags = o[21];
    h->max_error = (int32_t)rd32(o + 22);
    h->stream_id = rd32(o + 28);
    h->closed = (h->flags & SIG_FLAG_CLOSED) != 0;
    if (h->levels > MAX_LEVELS) return SRSW_ECORRUPT;
    h->nsegments = sig_nsegments(h);
    size_t need = SIG_HEAD_FIXED + steps_size(h) + 1;
    if (n < need) return SRSW_ECORRUPT;
    const uint8_t *p = o + SIG_HEAD_FIXED;
    if (sig_predictive(h)) {
        h->block_length = rd32(p); p += 4;
    } else {
        for (uint32_t l = 1; l <= h->levels; l++) { h->step[l] = rd16(p); p += 2; }
        h->step[0] = rd16(p); p += 2;
    }
    h->nbounds = *p++;
    if (h->nbounds > MAX_LEVELS + 2) return SRSW_ECORRUPT;
    for (uint32_t i = 0; i < h->nbounds && (size_t)(p - o) + 4 <= n; i++) { h->bounds[i] = (int32_t)rd32(p); p += 4; }
    int rc = check_fields(h);
    if (rc) return rc;
    if (n != sig_header_size(h)) return SRSW_ECORRUPT;
    if ((limit_pieces && h->pieces > limit_pieces) ||
        (limit_samples && (uint64_t)h->length * h->channels > limit_samples))
        return SRSW_ELIMIT;
    if (h->kind == SRSW_KIND_SIGNAL) return sig_pieces_from_tiles(h, mem);
    h->piece_start = mem_alloc_array(mem, (size_t)h->pieces + 1, sizeof *h->piece_start);
    if (!h->piece_start) return SRSW_ENOMEM;
    h->piece_start[h->pieces] = h->length;
    for (uint32_t k = 1; k < h->pieces; k++, p += 4) {
        h->piece_start[k] = rd32(p);
        if (h->piece_start[k] <= h->piece_start[k - 1] || h->piece_start[k] >= h->length) {
            sig_header_free(h, mem);
            return SRSW_ECORRUPT;
        }
    }
    return SRSW_OK;
}

int64_t sig_sample_min(const sig_header *h) { return -((int64_t)1 << (h->bit_depth - 1)); }
int64_t sig_sample_max(const sig_header *h) { return ((int64_t)1 << (h->bit_depth - 1)) - 1; }

/* ---- pieces ------------------------------------------------------------------ */

int sig_piece_alloc(sig_piece *p, const sig_header *h, uint32_t len, srsw_mem *mem) {
    memset(p, 0, sizeof *p);
    p->len = len; p->levels = h->levels; p->channels = h->channels;
    p->axis[0] = len;
    uint64_t per = 0;
    for (uint32_t l = 1; l <= h->levels; l++) {
        p->dlen[l] = sd_detail_len((int)h->rule, h->closed, p->axis[l - 1]);
        p->axis[l] = sd_coarse_len((int)h->rule, h->closed, p->axis[l - 1]);
        per += p->dlen[l];
    }
    per += p->axis[h->levels] + (sig_residual(h) ? len : 0);
    p->storage = mem_alloc_array(mem, (size_t)(per * h->channels), sizeof(int32_t));
    if (!p->storage) return SRSW_ENOMEM;
    int32_t *q = p->storage;
    for (uint32_t c = 0; c < h->channels; c++) {
        p->ll[c] = q; q += p->axis[h->levels];
        for (uint32_t l = 1; l <= h->levels; l++) { p->det[c][l] = q; q += p->dlen[l]; }
        if (sig_residual(h)) { p->resid[c] = q; q += len; }
    }
    return SRSW_OK;
}

void sig_piece_free(sig_piece *p, srsw_mem *mem) { mem_free(mem, p->storage); p->storage = NULL; }

int64_t sig_dequant(int32_t q, uint16_t code, int rho) {
    if (q == 0) return 0;
    int64_t m = 64 * (int64_t)(q < 0 ? -(int64_t)q : q) + rho;
    if (m < 0) m = 0;
    /* m < 2^33 and s < 2^31 (exponent <= 30): the product fits in u64 */
    int64_t v = (int64_t)(((uint64_t)m * q_code_step(code) + (1u << 13)) >> 14);
    if (v > SD_VMAX) v = SD_VMAX;
    return q < 0 ? -v : v;
}

/* ---- segments ------------------------------------------------------------------ */

static int detail_class(uint32_t c) { return c == 0 ? SIG_CLS_DETAIL : SIG_CLS_DETAIL_OTHER; }

static void detail_parent(const sig_piece *p, uint32_t c, uint32_t l, bc_parent *par) {
    memset(par, 0, sizeof *par);
    if (l >= p->levels || !p->dlen[l + 1]) return;
    par->data = p->det[c][l + 1]; par->w = p->dlen[l + 1]; par->h = 1; par->shift = 1;
}

int sig_seg_encode(const sig_header *h, sig_piece *p, uint32_t s, rc_enc *e, bc_work *wk, srsw_mem *mem) {
    bc_ctx *ctx = bc_work_ctx(wk, 2);  /* signal files exist from format version 2 on */
    int rc = ctx ? SRSW_OK : SRSW_ENOMEM;
    for (uint32_t c = 0; c < h->channels && !rc; c++) {
        if (s == 0) {
            int32_t *scr = mem_alloc_scratch(mem, (size_t)p->axis[h->levels] * sizeof(int32_t) + 4);
            rc = scr ? bc2_encode_ll(e, ctx, SIG_CLS_LL, p->ll[c], p->axis[h->levels], 1, scr, wk) : SRSW_ENOMEM;
            mem_free(mem, scr);
        } else if (s <= h->levels) {
            uint32_t l = h->levels + 1 - s;
            bc_parent par;
            detail_parent(p, c, l, &par);
            if (p->dlen[l]) rc = bc2_encode_band(e, ctx, detail_class(c), p->det[c][l], p->dlen[l], 1, &par, NULL, wk);
        } else {
            rc = bc2_encode_band(e, ctx, c == 0 ? SIG_CLS_RESID0 : SIG_CLS_RESID, p->resid[c], p->len, 1, NULL, NULL, wk);
        }
    }
    if (!rc) rc_enc_finish(e);
    return rc ? rc : e->failed ? SRSW_ENOMEM : SRSW_OK;
}

int sig_seg_decode(const sig_header *h, sig_piece *p, uint32_t s, const uint8_t *data, size_t n, bc_work *wk) {
    if (s != p->segs_done || s >= h->nsegments) return SRSW_ECORRUPT;
    bc_ctx *ctx = bc_work_ctx(wk, 2);
    if (!ctx) return SRSW_ENOMEM;
    rc_dec d;
    rc_dec_init(&d, data, n);
    int rc = SRSW_OK, coded = 0;   /* a segment of no value is never checked (§8.4): any length */
    for (uint32_t c = 0; c < h->channels && !rc; c++) {
        coded |= s == 0 || s > h->levels || p->dlen[h->levels + 1 - s] > 0;
        if (s == 0) {
            rc = bc2_decode_ll(&d, ctx, SIG_CLS_LL, p->ll[c], p->axis[h->levels], 1, wk);
        } else if (s <= h->levels) {
            uint32_t l = h->levels + 1 - s;
            bc_parent par;
            detail_parent(p, c, l, &par);
            if (p->dlen[l]) rc = bc2_decode_band(&d, ctx, detail_class(c), p->det[c][l], p->dlen[l], 1, &par, wk);
        } else {
            rc = bc2_decode_band(&d, ctx, c == 0 ? SIG_CLS_RESID0 : SIG_CLS_RESID, p->resid[c], p->len, 1, NULL, wk);
        }
    }
    if (!rc && coded && rc_dec_overrun(&d)) rc = SRSW_ECORRUPT;
    if (!rc) p->segs_done = s + 1;
    return rc;
}

/* ---- reconstruction (normative) ---------------------------------------------- */

/* Channel c's values after `level` splits into *result (cur or next:
 * the two buffers alternate, one synthesis per level that split). */
static int reconstruct_channel(const sig_header *h, const sig_piece *p, sd_cache *lines, uint32_t c,
                               uint32_t level, uint32_t nsegs, int64_t *cur, int64_t *next, int64_t *det,
                               int64_t *acc, const int64_t **result) {
    const uint32_t L = h->levels;
    for (uint32_t i = 0; i < p->axis[L]; i++) cur[i] = sig_dequant(p->ll[c][i], h->step[0], h->rho);
    for (uint32_t l = L; l > level; l--) {
        if (!p->dlen[l]) continue;   /* the line did not split */
        uint32_t m = sd_fit_len((int)h->rule, h->closed, p->axis[l - 1]);
        const sd_line *t = sd_cache_get(lines, (int)h->rule, h->closed, m);
        if (!t) return SRSW_ENOMEM;
        int have = nsegs > L + 1 - l;
        for (uint32_t k = 0; k < p->dlen[l]; k++) det[k] = have ? sig_dequant(p->det[c][l][k], h->step[l], h->rho) : 0;
        if (h->coords && have) sd_from_ortho(&t->fq, det, acc);
        sd_synth(t, cur, det, next);
        int64_t *sw = cur; cur = next; next = sw;
    }
    *result = cur;
    return SRSW_OK;
}

int sig_reconstruct(const sig_header *h, const sig_piece *p, sd_cache *lines, uint32_t level, uint32_t nsegs,
                    int32_t *out, int64_t *work) {
    const uint32_t len = p->len + 2;
    const uint32_t C = h->channels;
    if (level > h->levels || nsegs == 0) return SRSW_EINVAL;
    const int64_t lo = sig_sample_min(h), hi = sig_sample_max(h);
    const int with_resid = level == 0 && sig_residual(h) && nsegs == h->nsegments;
    const int64_t rstep = 2 * (int64_t)h->max_error + 1;
    for (uint32_t c = 0; c < C; c++) {
        int64_t *a = work, *b = work + len, *det = work + 2 * (size_t)len, *acc = work + 3 * (size_t)len;
        const int64_t *x;
        int rc = reconstruct_channel(h, p, lines, c, level, nsegs, a, b, det, acc, &x);
        if (rc) return rc;
        for (uint32_t i = 0; i < p->axis[level]; i++) {
            int64_t v = fx_floor_shift(x[i] + (1 << (SD_FRAC - 1)), SD_FRAC);
            if (v < lo) v = lo; else if (v > hi) v = hi;
            if (with_resid) {
                v += rstep * p->resid[c][i];
                if (v < lo) v = lo; else if (v > hi) v = hi;
            }
            out[(size_t)i * C + c] = (int32_t)v;
        }
    }
    return SRSW_OK;
}
