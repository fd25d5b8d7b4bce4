/* signal_decode.c - the decoder of 1-D signals and curves: one pass over
 * the chunks of a buffer (any prefix of a file), then piece by piece the
 * segments each piece has, reconstructed at the level asked for. */
#include <stdlib.h>
#include "signal_core.h"

int srsw_file_kind(const uint8_t *data, size_t size) {
    if (!data && size) return SRSW_EINVAL;
    if (size < RSW_SIG_LEN) return SRSW_ETRUNCATED;
    if (memcmp(data, rsw_signature, RSW_SIG_LEN)) return SRSW_ESIGNATURE;
    if (size < RSW_SIG_LEN + 8) return SRSW_ETRUNCATED;
    const uint8_t *c = data + RSW_SIG_LEN;
    if (!chunk_is(c + 4, "HEAD")) return SRSW_ECORRUPT;
    uint32_t n = rd32(c);
    if (n > SIG_HEAD_MAX) return SRSW_ECORRUPT;
    if (size - RSW_SIG_LEN - 8 < (size_t)n + 4) return SRSW_ETRUNCATED;
    if (srsw_crc32(srsw_crc32(0, c + 4, 4), c + 8, n) != rd32(c + 8 + n)) return SRSW_ECRC;
    return header_kind(c + 8, n);
}

/* Output memory: the caller's allocator directly (freed with srsw_free),
 * counted against the limit. */
static void *out_alloc(srsw_mem *m, size_t bytes) {
    if (!mem_charge(m, bytes)) return NULL;
    void *p = m->have_hooks ? m->hooks.alloc(m->hooks.opaque, bytes ? bytes : 1) : malloc(bytes ? bytes : 1);
    if (!p) mem_uncharge(m, bytes);
    return p;
}

typedef struct seg_ref { const uint8_t *p; uint32_t len; uint8_t ok; } seg_ref;

typedef struct dec_state {
    srsw_mem *mem;
    sig_header h;
    int have_head, complete;
    uint32_t levl_seen;
    seg_ref *segs;           /* [s * pieces + k] */
    uint32_t *crcs;          /* table CRCs, for the digest */
    srsw_metadata *meta;
    size_t nmeta;
    int want_meta;
} dec_state;

static int keep_meta(dec_state *ds, const uint8_t *p, uint32_t n) {
    srsw_metadata m;
    int rc = meta_chunk_parse(p, n, &m, ds->mem, (uint64_t)1 << 26);
    if (rc) return rc == SRSW_ENOMEM ? rc : SRSW_OK;   /* a bad item is dropped, as a bad CRC */
    srsw_metadata *nm = out_alloc(ds->mem, (ds->nmeta + 1) * sizeof *nm);
    uint8_t *data = out_alloc(ds->mem, m.size);
    if (!nm || !data) {
        if (nm) { mem_uncharge(ds->mem, (ds->nmeta + 1) * sizeof *nm); srsw_free(&ds->mem->hooks, nm); }
        if (data) { mem_uncharge(ds->mem, m.size); srsw_free(&ds->mem->hooks, data); }
        mem_free(ds->mem, (void *)m.data);
        return SRSW_ENOMEM;
    }
    if (ds->nmeta) memcpy(nm, ds->meta, ds->nmeta * sizeof *nm);
    srsw_free(ds->mem->have_hooks ? &ds->mem->hooks : NULL, ds->meta);
    memcpy(data, m.data, m.size);
    mem_free(ds->mem, (void *)m.data);
    m.data = data;
    nm[ds->nmeta++] = m;
    ds->meta = nm;
    return SRSW_OK;
}

/* One LEVL chunk, complete or cut at `avail` bytes of its data: the tile
 * segments fully present with a good CRC are kept. */
static int take_levl(dec_state *ds, const uint8_t *d, uint32_t n, size_t avail) {
    sig_header *h = &ds->h;
    const uint32_t P = h->pieces;
    if (ds->levl_seen >= h->nsegments || n < 5 + 8 * (uint64_t)P) return SRSW_ECORRUPT;
    if (avail < 5) return SRSW_ETRUNCATED;
    if (d[0] != ds->levl_seen || rd32(d + 1) != h->stream_id) return SRSW_ECORRUPT;
    const uint32_t s = ds->levl_seen;
    if (avail < 5 + 8 * (size_t)P) return SRSW_ETRUNCATED;
    uint64_t sum = 5 + 8 * (uint64_t)P;
    for (uint32_t k = 0; k < P; k++) sum += rd32(d + 5 + 8 * (size_t)k);
    if (sum != n) return SRSW_ECORRUPT;
    size_t off = 5 + 8 * (size_t)P;
    for (uint32_t k = 0; k < P; k++) {
        uint32_t len = rd32(d + 5 + 8 * (size_t)k), crc = rd32(d + 9 + 8 * (size_t)k);
        ds->crcs[(size_t)s * P + k] = crc;
        if (off + len > avail) return SRSW_ETRUNCATED;
        if (srsw_crc32(0, d + off, len) != crc) return SRSW_ECRC;
        seg_ref *r = &ds->segs[(size_t)s * P + k];
        r->p = d + off; r->len = len; r->ok = 1;
        off += len;
    }
    ds->levl_seen++;
    return SRSW_OK;
}

static int take_head(dec_state *ds, const uint8_t *d, uint32_t n, const srsw_decode_options *opt) {
    int rc = sig_header_parse(&ds->h, d, n, ds->mem, opt->max_tiles, opt->max_pixels);
    if (rc) return rc;
    if (opt->max_levels && ds->h.levels > opt->max_levels) return SRSW_ELIMIT;
    ds->segs = mem_alloc_array(ds->mem, (size_t)ds->h.nsegments * ds->h.pieces, sizeof *ds->segs);
    ds->crcs = mem_alloc_array(ds->mem, (size_t)ds->h.nsegments * ds->h.pieces, sizeof *ds->crcs);
    if (!ds->segs || !ds->crcs) return SRSW_ENOMEM;
    ds->have_head = 1;
    return SRSW_OK;
}

static int check_digest(const dec_state *ds) {
    uint32_t c = 0;
    for (size_t i = 0; i < (size_t)ds->h.nsegments * ds->h.pieces; i++) {
        uint8_t b[4];
        wr32(b, ds->crcs[i]);
        c = srsw_crc32(c, b, 4);
    }
    return c == ds->h.stream_id ? SRSW_OK : SRSW_ECORRUPT;
}

/* Walk the chunks.  Returns SRSW_OK at a valid IEND, else the first error
 * (SRSW_ETRUNCATED when the bytes end); what was kept before stays. */
static int read_chunks(dec_state *ds, const uint8_t *data, size_t size, const srsw_decode_options *opt) {
    if (size < RSW_SIG_LEN) return SRSW_ETRUNCATED;
    if (memcmp(data, rsw_signature, RSW_SIG_LEN)) return SRSW_ESIGNATURE;
    size_t pos = RSW_SIG_LEN;
    for (;;) {
        if (size - pos < 8) return SRSW_ETRUNCATED;
        uint32_t n = rd32(data + pos);
        const uint8_t *type = data + pos + 4, *d = data + pos + 8;
        if (n > RSW_MAX_CHUNK || !chunk_type_valid(type)) return SRSW_ECORRUPT;
        if (!ds->have_head && !chunk_is(type, "HEAD")) return SRSW_ECORRUPT;
        if (chunk_is(type, "HEAD") && n > SIG_HEAD_MAX) return SRSW_ECORRUPT;   /* any HEAD, as images */
        if (chunk_is(type, "IEND") && n != 0) return SRSW_ECORRUPT;
        if (!chunk_is(type, "HEAD") && !chunk_is(type, "LEVL") && !chunk_is(type, "IEND") && chunk_critical(type))
            return SRSW_EUNSUPPORTED;
        size_t avail = size - pos - 8;
        if (chunk_is(type, "LEVL")) {
            int rc = take_levl(ds, d, n, avail < n ? avail : n);
            if (rc) return rc;
        }
        if (avail < (size_t)n + 4) return SRSW_ETRUNCATED;
        int crc_ok = srsw_crc32(srsw_crc32(0, type, 4), d, n) == rd32(d + n);
        if (!crc_ok && chunk_critical(type)) return SRSW_ECRC;
        pos += 12 + (size_t)n;
        if (chunk_is(type, "HEAD")) {
            if (ds->have_head) return SRSW_ECORRUPT;   /* a second one: after its CRC (§2.4) */
            int rc = take_head(ds, d, n, opt);
            if (rc) return rc;
        } else if (chunk_is(type, "IEND")) {
            if (ds->levl_seen != ds->h.nsegments) return SRSW_ECORRUPT;
            int rc = check_digest(ds);
            if (!rc) ds->complete = 1;
            return rc;
        } else if (crc_ok && chunk_is(type, "meta") && ds->want_meta) {
            int rc = keep_meta(ds, d, n);
            if (rc) return rc;
        }
    }
}

/* Segments piece k has, in order. */
static uint32_t piece_segments(const dec_state *ds, uint32_t k) {
    uint32_t s = 0;
    while (s < ds->h.nsegments && ds->segs[(size_t)s * ds->h.pieces + k].ok) s++;
    return s;
}

/* A predictive file's pieces (level 0): a piece whose segment is missing
 * or does not decode is zeros, as a pyramid piece without segments. */
static int render_pred(dec_state *ds, int32_t *out, int *render_rc) {
    const sig_header *h = &ds->h;
    sig_pred_work w;
    int rc = sig_pred_work_init(&w, h, ds->mem);
    for (uint32_t k = 0; k < h->pieces && !rc; k++) {
        const uint32_t len = h->piece_start[k + 1] - h->piece_start[k];
        int32_t *dst = out + (size_t)h->piece_start[k] * h->channels;
        const seg_ref *r = &ds->segs[k];
        int drc = r->ok ? sig_pred_decode(h, r->p, r->len, len, dst, &w) : SRSW_ETRUNCATED;
        if (drc == SRSW_ECORRUPT) *render_rc = drc;
        else if (drc == SRSW_ENOMEM) rc = drc;
        if (drc) memset(dst, 0, (size_t)len * h->channels * sizeof *dst);
    }
    sig_pred_work_free(&w, ds->mem);
    return rc;
}

/* Every piece at `level` into out; *render_rc gets SRSW_ECORRUPT when a
 * segment does not decode (that piece then uses the segments before it). */
static int render(dec_state *ds, uint32_t level, srsw_signal *out, int *render_rc) {
    sig_header *h = &ds->h;
    const uint32_t C = h->channels;
    uint64_t total = 0;
    uint32_t longest = 0;
    for (uint32_t k = 0; k < h->pieces; k++) {
        uint32_t len = h->piece_start[k + 1] - h->piece_start[k];
        total += sd_axis_len((int)h->rule, h->closed, len, level);
        if (len > longest) longest = len;
    }
    out->channels = C; out->length = (uint32_t)total; out->bit_depth = h->bit_depth;
    out->pieces = h->kind == SRSW_KIND_CURVE ? h->pieces : 0;
    out->samples = out_alloc(ds->mem, (size_t)total * C * sizeof(int32_t));
    if (!out->samples) return SRSW_ENOMEM;
    if (out->pieces) {
        out->piece_start = out_alloc(ds->mem, (size_t)h->pieces * sizeof(uint32_t));
        if (!out->piece_start) return SRSW_ENOMEM;
    }
    if (sig_predictive(h)) {
        for (uint32_t k = 0; k < out->pieces; k++) out->piece_start[k] = h->piece_start[k];
        return render_pred(ds, out->samples, render_rc);
    }
    sd_cache lines;
    sd_cache_init(&lines, ds->mem, 0);
    bc_work wk;
    bc_work_init(&wk, ds->mem);
    int64_t *work = mem_alloc_array(ds->mem, SIG_WORK_LINES * ((size_t)longest + 2), sizeof *work);
    int rc = work ? SRSW_OK : SRSW_ENOMEM;
    uint32_t at = 0;
    for (uint32_t k = 0; k < h->pieces && !rc; k++) {
        sig_piece p;
        uint32_t len = h->piece_start[k + 1] - h->piece_start[k];
        if (out->pieces) out->piece_start[k] = at;
        rc = sig_piece_alloc(&p, h, len, ds->mem);
        if (rc) break;
        uint32_t nsegs = piece_segments(ds, k);
        /* a render at level K needs no detail of levels 1..K, nor the residual */
        uint32_t need = level == 0 ? h->nsegments : h->levels + 1 - level;
        if (nsegs > need) nsegs = need;
        for (uint32_t s = 0; s < nsegs && !rc; s++) {
            const seg_ref *r = &ds->segs[(size_t)s * h->pieces + k];
            int drc = sig_seg_decode(h, &p, s, r->p, r->len, &wk);
            if (drc == SRSW_ECORRUPT) { *render_rc = drc; nsegs = s; break; }
            rc = drc;
        }
        int32_t *dst = out->samples + (size_t)at * C;
        uint32_t olen = p.axis[level];
        if (!rc && nsegs) rc = sig_reconstruct(h, &p, &lines, level, nsegs, dst, work);
        else if (!rc) memset(dst, 0, (size_t)olen * C * sizeof *dst);
        at += olen;
        sig_piece_free(&p, ds->mem);
    }
    mem_free(ds->mem, work);
    bc_work_free(&wk);
    sd_cache_free(&lines);
    return rc;
}

static void fill_info(const dec_state *ds, srsw_signal_info *info) {
    const sig_header *h = &ds->h;
    memset(info, 0, sizeof *info);
    info->kind = (int)h->kind; info->rule = (int)h->rule; info->closed = h->closed;
    info->quality = h->quality ? (int)h->quality : -1;
    info->channels = h->channels; info->length = h->length; info->bit_depth = h->bit_depth;
    info->levels = h->levels; info->tile_length = h->tile_length; info->pieces = h->pieces;
    info->max_error = h->max_error;
    info->block_length = sig_predictive(h) ? h->block_length : 0;
    info->coords = h->coords;
    info->segments = h->nsegments;
    uint32_t done = h->nsegments;
    for (uint32_t k = 0; k < h->pieces; k++) { uint32_t s = piece_segments(ds, k); if (s < done) done = s; }
    info->segments_complete = done;
    info->complete = ds->complete;
    for (uint32_t k = 0; k <= SRSW_MAX_SEGMENTS; k++) info->level_bound[k] = -1;
    for (uint32_t k = 0; k < h->nbounds; k++) info->level_bound[k + 1] = h->bounds[k];
}

void srsw_signal_free(const srsw_allocator *alloc, srsw_signal *sig, srsw_metadata *meta, size_t meta_count) {
    if (sig) {
        srsw_free(alloc, sig->samples);
        srsw_free(alloc, sig->piece_start);
        memset(sig, 0, sizeof *sig);
    }
    for (size_t i = 0; meta && i < meta_count; i++) srsw_free(alloc, (void *)meta[i].data);
    srsw_free(alloc, meta);
}

int srsw_signal_decode(const uint8_t *data, size_t size, uint32_t level, const srsw_decode_options *opt,
                       const srsw_allocator *alloc, srsw_signal *out, srsw_signal_info *info, srsw_metadata **meta,
                       size_t *meta_count) {
    if (!out || (!data && size) || !mem_hooks_valid(alloc)) return SRSW_EINVAL;
    memset(out, 0, sizeof *out);
    if (meta) *meta = NULL;
    if (meta_count) *meta_count = 0;
    srsw_decode_options dflt;
    srsw_decode_options_default(&dflt);
    if (!opt) opt = &dflt;
    for (int i = 0; i < 8; i++) if (opt->reserved[i]) return SRSW_EINVAL;
    srsw_mem mem;
    mem_init(&mem, alloc, opt->max_memory);
    dec_state ds;
    memset(&ds, 0, sizeof ds);
    ds.mem = &mem;
    ds.want_meta = meta != NULL;
    int rc = read_chunks(&ds, data, size, opt);
    int render_rc = SRSW_OK;
    /* damage after the HEAD leaves what came before it */
    int usable = ds.have_head && (rc == SRSW_OK || rc == SRSW_ETRUNCATED || rc == SRSW_ECRC || rc == SRSW_ECORRUPT);
    if (usable && level > ds.h.levels) { usable = 0; rc = SRSW_EINVAL; }
    if (usable) {
        int rrc = render(&ds, level, out, &render_rc);
        if (rrc) { rc = rrc; srsw_signal_free(alloc, out, NULL, 0); }
        else if (!rc) rc = render_rc;
    }
    if (info && ds.have_head) fill_info(&ds, info);
    else if (info) memset(info, 0, sizeof *info);
    if (meta && meta_count && ds.nmeta) { *meta = ds.meta; *meta_count = ds.nmeta; }
    else srsw_signal_free(alloc, NULL, ds.meta, ds.nmeta);
    mem_free(&mem, ds.segs);
    mem_free(&mem, ds.crcs);
    sig_header_free(&ds.h, &mem);
    return rc;
}
