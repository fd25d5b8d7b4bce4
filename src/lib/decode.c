/* decode.c - the incremental decoder: bytes in, best image out.
 *
 * Feeding is a state machine over the chunk stream that keeps the coded
 * tile segments (checked against their CRC-32 as they complete) and
 * nothing decoded.  Rendering reconstructs the tiles it touches from their
 * segments on per-worker buffers, so memory is the compressed bytes plus a
 * working set per thread, and a thumbnail or a region decodes only what it
 * needs.  Every allocation goes through one accounting context (d->mem)
 * whose limit is max_memory.  srsw_decode() is this same path fed in one
 * piece, with the caller's buffer borrowed instead of copied. */
#include <stdio.h>
#include <stdlib.h>
#include "segment.h"
#include "parallel.h"

#define META_MAX_BYTES (64u << 20)
#define META_MAX_COUNT 256
#define MAX_SEGMENTS (MAX_LEVELS + 2)

enum { ST_SIG, ST_CHDR, ST_BODY, ST_CRC, ST_DONE, ST_FAILED };
enum { LV_INDEX, LV_TABLE, LV_DATA };

/* One LEVL chunk: segment s of every tile, back to back. */
typedef struct levl_store {
    const uint8_t *data;   /* the tile segments (owned, or the caller's buffer) */
    uint8_t *owned;        /* == data when copied */
    size_t fill, cap;      /* bytes of tile data received; capacity of owned */
    size_t total;          /* bytes of tile data the index announces */
    size_t stored;         /* of them, those of the tiles kept (all, unless keep_region) */
    uint8_t *table;        /* 8 bytes per tile: length, CRC-32 */
    uint64_t *end;         /* end of each tile's segment in the chunk's tile data */
    uint64_t *at;          /* where each kept tile's segment starts in data
                              (srsw_decoder_keep_region), NULL: at end[t - 1] */
    uint64_t got;          /* bytes of tile data received (== fill unless some are dropped) */
    uint32_t crc_run;      /* CRC so far of the tile being received (keep_region) */
    uint32_t tiles_ok;     /* leading tiles whose segment is in and checked */
    uint32_t chunk_index;  /* where the chunk is, for error reports */
    uint64_t chunk_off;
} levl_store;

/* An undecodable segment: its error, tile and segment. */
typedef struct fail_note { int rc; uint32_t tile, seg; } fail_note;

/* What one worker keeps between tiles and between renders. */
typedef struct render_worker {
    tf_cache tc;
    tile_scratch scr;
    mem_reuse coef, resid, samples;
    mem_reuse seg;          /* a segment read again (srsw_decoder_set_tile_reader) */
    bc_work bcw;
    double t_entropy;       /* seconds in seg_decode (its scr has the others) */
    /* the first undecodable segment this worker met in the current render,
     * one record per slot: render_rows has two tile rows out at a time,
     * each job writes its own slot (render_job.slot), so that one row's
     * record is read while the worker is at the next row's tiles */
    fail_note fail[2];
} render_worker;

struct srsw_decoder {
    srsw_mem mem;
    srsw_decode_options opt;
    int state, err;
    srsw_error_info errinfo;
    int borrow;             /* fed bytes outlive the decoder (srsw_decode) */
    uint64_t pos;           /* file offset of the next byte fed */
    uint64_t chunk_off;     /* file offset of the current chunk */
    uint32_t chunk_index;
    uint8_t small[8];
    size_t small_len;
    /* current chunk */
    uint32_t clen, cpos, crc;
    uint8_t ctype[4];
    uint8_t *cbuf;          /* whole payload for HEAD/meta; NULL when streamed */
    int skip;               /* ancillary chunk streamed without keeping it */
    /* LEVL chunks */
    int lv_state;
    uint32_t lv_fill, lv_hdr_len;
    uint8_t lv_hdr[8];
    levl_store levl[MAX_SEGMENTS];
    uint32_t nlevl;         /* LEVL chunks begun */
    /* file state */
    int have_head, complete;
    rsw_header h;
    uint32_t ntiles;
    srsw_metadata *meta;
    size_t nmeta;
    render_worker *workers[SRSW_MAX_THREADS];
    srsw_decode_times times_freed;   /* of workers freed so far */
    srsw_pool *pool;        /* render threads, started at the first render */
    int pool_made;
    /* srsw_decoder_keep_region: the region, and per tile whether it is kept */
    int keep_set;
    uint32_t keep_x, keep_y, keep_w, keep_h;
    uint8_t *keep;
    /* srsw_decoder_set_tile_reader: tiles not kept are read again */
    srsw_read_at_fn read_at;
    void *read_user;
};

void srsw_decode_options_default(srsw_decode_options *o) {
    memset(o, 0, sizeof *o);
    o->max_pixels = (uint64_t)1 << 28;
    o->max_memory = (uint64_t)4 << 30;
    o->max_tiles = 1u << 20;  /* at HEAD a tile costs nothing; its index entries come with the bytes */
    o->max_levels = MAX_LEVELS;
    o->threads = 0;
}

int srsw_decoder_create(const srsw_decode_options *opt, const srsw_allocator *alloc, srsw_decoder **out) {
    if (!out) return SRSW_EINVAL;
    *out = NULL;
    if (!mem_hooks_valid(alloc)) return SRSW_EINVAL;
    srsw_decode_options o;
    if (opt) o = *opt; else srsw_decode_options_default(&o);
    for (int i = 0; i < 8; i++) if (o.reserved[i]) return SRSW_EINVAL;
    srsw_mem m;
    mem_init(&m, alloc, o.max_memory);
    srsw_decoder *d = mem_alloc(&m, sizeof *d);
    if (!d) return SRSW_ENOMEM;
    d->mem = m;
    d->opt = o;
    if (d->opt.max_levels > MAX_LEVELS) d->opt.max_levels = MAX_LEVELS;
    if (d->opt.cpu != SRSW_CPU_AUTO && d->opt.cpu != SRSW_CPU_C) { mem_free(&m, d); return SRSW_EINVAL; }
    d->state = ST_SIG;
    d->errinfo.tile = d->errinfo.segment = -1;
    *out = d;
    return SRSW_OK;
}

/* A worker's stage times added to *t. */
static void worker_times(const render_worker *w, srsw_decode_times *t) {
    t->entropy += w->t_entropy;
    t->transform += w->scr.t_transform;
    t->output += w->scr.t_output;
}

static void worker_free(srsw_decoder *d, render_worker *w) {
    worker_times(w, &d->times_freed);
    tf_cache_free(&w->tc);
    tile_scratch_free(&w->scr);
    mem_reuse_free(&d->mem, &w->coef);
    mem_reuse_free(&d->mem, &w->resid);
    mem_reuse_free(&d->mem, &w->samples);
    mem_reuse_free(&d->mem, &w->seg);
    bc_work_free(&w->bcw);
    mem_free(&d->mem, w);
}

void srsw_decoder_destroy(srsw_decoder *d) {
    if (!d) return;
    for (uint32_t s = 0; s < MAX_SEGMENTS; s++) {
        mem_free(&d->mem, d->levl[s].owned);
        mem_free(&d->mem, d->levl[s].table);
        mem_free(&d->mem, d->levl[s].end);
        mem_free(&d->mem, d->levl[s].at);
    }
    mem_free(&d->mem, d->keep);
    srsw_pool_destroy(d->pool);
    for (int i = 0; i < SRSW_MAX_THREADS; i++) if (d->workers[i]) worker_free(d, d->workers[i]);
    for (size_t i = 0; i < d->nmeta; i++) mem_free(&d->mem, (void *)(uintptr_t)d->meta[i].data);
    mem_free(&d->mem, d->meta);
    mem_free(&d->mem, d->cbuf);
    srsw_mem m = d->mem;
    mem_free(&m, d);
}

/* ---- errors ------------------------------------------------------------------ */

static void error_note(srsw_error_info *e, int code, const uint8_t *chunk, uint32_t index, uint64_t offset,
                       int32_t tile, int32_t seg) {
    e->code = code;
    memset(e->chunk, 0, sizeof e->chunk);
    if (chunk) memcpy(e->chunk, chunk, 4);
    e->chunk_index = index;
    e->offset = offset;
    e->tile = tile;
    e->segment = seg;
    int n = chunk ? snprintf(e->message, sizeof e->message, "%s (chunk %u) at offset %llu", e->chunk,
                             (unsigned)index, (unsigned long long)offset)
                  : snprintf(e->message, sizeof e->message, "at offset %llu", (unsigned long long)offset);
    if (n < 0) n = 0;
    if (tile >= 0 && (size_t)n < sizeof e->message)
        n += snprintf(e->message + n, sizeof e->message - (size_t)n, ", tile %d, segment %d", (int)tile, (int)seg);
    if (n >= 0 && (size_t)n < sizeof e->message)
        snprintf(e->message + n, sizeof e->message - (size_t)n, ": %s", srsw_strerror(code));
}

/* A feed error: the decoder stops, and keeps what it had before. */
static int fail(srsw_decoder *d, int err, int32_t tile) {
    int in_chunk = d->state != ST_SIG;   /* a bad signature is about no chunk */
    d->state = ST_FAILED;
    d->err = err;
    error_note(&d->errinfo, err, in_chunk ? d->ctype : NULL, d->chunk_index, in_chunk ? d->chunk_off : d->pos,
               tile, tile >= 0 ? (int32_t)d->nlevl - 1 : -1);
    return err;
}

int srsw_decoder_times(const srsw_decoder *dec, srsw_decode_times *times) {
    if (!dec || !times) return SRSW_EINVAL;
    *times = dec->times_freed;
    for (int i = 0; i < SRSW_MAX_THREADS; i++)
        if (dec->workers[i]) worker_times(dec->workers[i], times);
    memset(times->reserved, 0, sizeof times->reserved);
    return SRSW_OK;
}

int srsw_decoder_error(const srsw_decoder *d, srsw_error_info *info) {
    if (!d || !info) return SRSW_EINVAL;
    *info = d->errinfo;
    return SRSW_OK;
}

/* ---- chunk handlers ------------------------------------------------------- */

static int on_head(srsw_decoder *d, const uint8_t *p, size_t n) {
    if (d->have_head) return SRSW_ECORRUPT;
    int rc = header_parse(&d->h, p, n);
    if (rc) return rc;
    const rsw_header *h = &d->h;
    /* a limit of 0 means none, for every limit */
    const srsw_decode_options *o = &d->opt;
    if (o->max_pixels && (uint64_t)h->width * h->height > o->max_pixels) return SRSW_ELIMIT;
    if (o->max_tiles && (uint64_t)h->tiles_x * h->tiles_y > o->max_tiles) return SRSW_ELIMIT;
    if (o->max_levels && h->levels > o->max_levels) return SRSW_ELIMIT;
    /* Nothing is allocated for the tiles here: their index entries and
     * segments come with the bytes of the LEVL chunks, and their
     * reconstruction with a render. */
    d->ntiles = h->tiles_x * h->tiles_y;
    d->have_head = 1;
    return SRSW_OK;
}

static int on_meta(srsw_decoder *d, const uint8_t *p, size_t n) {
    if (d->nmeta >= META_MAX_COUNT) return SRSW_OK; /* ancillary: dropped */
    srsw_metadata m;
    int rc = meta_chunk_parse(p, n, &m, &d->mem, META_MAX_BYTES);
    /* a broken or oversized ancillary chunk is skipped */
    if (rc == SRSW_ECORRUPT || rc == SRSW_ELIMIT) return SRSW_OK;
    if (rc) return rc;
    srsw_metadata *nm = mem_alloc_array(&d->mem, d->nmeta + 1, sizeof *nm);
    if (!nm) { mem_free(&d->mem, (void *)(uintptr_t)m.data); return SRSW_ENOMEM; }
    if (d->nmeta) memcpy(nm, d->meta, d->nmeta * sizeof *nm);
    nm[d->nmeta++] = m;
    mem_free(&d->mem, d->meta);
    d->meta = nm;
    return SRSW_OK;
}

/* Called when a chunk header has been read. */
static int chunk_begin(srsw_decoder *d) {
    d->clen = rd32(d->small);
    memcpy(d->ctype, d->small + 4, 4);
    if (!chunk_type_valid(d->ctype) || d->clen > RSW_MAX_CHUNK) return SRSW_ECORRUPT;
    d->crc = srsw_crc32(0, d->ctype, 4);
    d->cpos = 0;
    d->skip = 0;
    if (!d->have_head && !chunk_is(d->ctype, "HEAD")) return SRSW_ECORRUPT;
    if (chunk_is(d->ctype, "HEAD")) {
        if (d->clen > HEADER_MAX_BYTES) return SRSW_ECORRUPT;
    } else if (chunk_is(d->ctype, "LEVL")) {
        if (d->nlevl >= d->h.nsegments) return SRSW_ECORRUPT;
        d->lv_hdr_len = levl_header_size(&d->h);
        if ((uint64_t)d->clen < d->lv_hdr_len + 8 * (uint64_t)d->ntiles) return SRSW_ECORRUPT;
        d->lv_state = LV_INDEX;
        d->lv_fill = 0;
        d->levl[d->nlevl].chunk_index = d->chunk_index;
        d->levl[d->nlevl].chunk_off = d->chunk_off;
        d->nlevl++;
        return SRSW_OK;
    } else if (chunk_is(d->ctype, "IEND")) {
        if (d->clen != 0) return SRSW_ECORRUPT;
    } else if (chunk_is(d->ctype, "meta")) {
        if (d->clen > META_MAX_BYTES) { d->skip = 1; return SRSW_OK; }
    } else if (chunk_critical(d->ctype)) {
        return SRSW_EUNSUPPORTED;
    } else {
        d->skip = 1;
        return SRSW_OK;
    }
    d->cbuf = mem_alloc(&d->mem, d->clen ? d->clen : 1);
    return d->cbuf ? SRSW_OK : SRSW_ENOMEM;
}

/* Which tiles srsw_decoder_keep_region keeps (once, with the header);
 * with a tile reader and no region, none. */
static int keep_tiles(srsw_decoder *d) {
    if (d->keep) return SRSW_OK;
    const rsw_header *h = &d->h;
    d->keep = mem_alloc_array(&d->mem, d->ntiles, 1);
    if (!d->keep) return SRSW_ENOMEM;
    if (!d->keep_set || d->keep_x >= h->width || d->keep_y >= h->height) return SRSW_OK;   /* none */
    uint32_t T = h->tile_size;
    uint32_t x1 = d->keep_w > h->width - d->keep_x ? h->width : d->keep_x + d->keep_w;
    uint32_t y1 = d->keep_h > h->height - d->keep_y ? h->height : d->keep_y + d->keep_h;
    for (uint32_t ty = d->keep_y / T; ty <= (y1 - 1) / T; ty++)
        for (uint32_t tx = d->keep_x / T; tx <= (x1 - 1) / T; tx++) d->keep[ty * h->tiles_x + tx] = 1;
    return SRSW_OK;
}

/* The index of the current LEVL chunk is complete: lay out where each
 * tile's segment ends. */
static int levl_index_done(srsw_decoder *d, levl_store *lv) {
    uint32_t nt = d->ntiles;
    lv->end = mem_alloc_array(&d->mem, nt, sizeof *lv->end);
    if (!lv->end) return SRSW_ENOMEM;
    uint64_t pos = 0;
    for (uint32_t t = 0; t < nt; t++) { pos += rd32(lv->table + 8 * (size_t)t); lv->end[t] = pos; }
    if (pos + d->lv_hdr_len + 8 * (uint64_t)nt != d->clen) return SRSW_ECORRUPT;
    lv->total = lv->stored = (size_t)pos;
    if (d->keep_set || d->read_at) {
        int rc = keep_tiles(d);
        if (rc) return rc;
        lv->at = mem_alloc_array(&d->mem, nt, sizeof *lv->at);
        if (!lv->at) return SRSW_ENOMEM;
        lv->stored = 0;
        for (uint32_t t = 0; t < nt; t++)
            if (d->keep[t]) lv->stored += (size_t)(lv->end[t] - (t ? lv->end[t - 1] : 0));
    }
    return SRSW_OK;
}

/* Check the CRC of every tile segment that is now complete.  On a
 * mismatch, *bad_tile says which. */
static int levl_check_tiles(srsw_decoder *d, levl_store *lv, int32_t *bad_tile) {
    while (lv->tiles_ok < d->ntiles && lv->end[lv->tiles_ok] <= lv->fill) {
        uint32_t t = lv->tiles_ok;
        uint64_t start = t ? lv->end[t - 1] : 0;
        if (srsw_crc32(0, lv->data + start, (size_t)(lv->end[t] - start)) != rd32(lv->table + 8 * (size_t)t + 4)) {
            *bad_tile = (int32_t)t;
            return SRSW_ECRC;
        }
        lv->tiles_ok++;
    }
    return SRSW_OK;
}

/* Tile data bytes: borrowed when the whole of it is in one piece of a
 * buffer that outlives the decoder, else copied into a buffer that grows
 * with the bytes that arrive (not with the length the index claims: a short
 * file cannot make the decoder allocate a large one). */
static int levl_store_bytes(srsw_decoder *d, levl_store *lv, const uint8_t *p, size_t n) {
    if (lv->fill + n > lv->cap) {
        size_t cap = lv->cap ? 2 * lv->cap : 65536;
        if (cap < lv->fill + n) cap = lv->fill + n;
        if (cap > lv->stored) cap = lv->stored;
        uint8_t *nb = mem_alloc_scratch(&d->mem, cap);
        if (!nb) return SRSW_ENOMEM;
        if (lv->fill) memcpy(nb, lv->data, lv->fill);
        mem_free(&d->mem, lv->owned);
        lv->owned = nb;
        lv->data = nb;
        lv->cap = cap;
    }
    memcpy(lv->owned + lv->fill, p, n);
    lv->fill += n;
    return SRSW_OK;
}

static int levl_data(srsw_decoder *d, levl_store *lv, const uint8_t *p, size_t n) {
    if (d->borrow && lv->fill == 0 && n == lv->total) {
        lv->data = p;
        lv->fill = n;
    } else {
        int rc = levl_store_bytes(d, lv, p, n);
        if (rc) return rc;
    }
    lv->got = lv->fill;
    return SRSW_OK;
}

/* Tile data bytes when only some tiles are kept: each tile's CRC is taken
 * as its bytes stream past, and only the kept tiles' bytes are stored, one
 * after the other (lv->at says where). */
static int levl_data_kept(srsw_decoder *d, levl_store *lv, const uint8_t *p, size_t n, int32_t *bad_tile) {
    for (;;) {
        /* tiles whose bytes are all in (zero-length ones too) */
        while (lv->tiles_ok < d->ntiles && lv->end[lv->tiles_ok] == lv->got) {
            uint32_t t = lv->tiles_ok;
            if (lv->crc_run != rd32(lv->table + 8 * (size_t)t + 4)) { *bad_tile = (int32_t)t; return SRSW_ECRC; }
            lv->crc_run = 0;
            lv->tiles_ok++;
            if (lv->tiles_ok < d->ntiles) lv->at[lv->tiles_ok] = lv->fill;
        }
        if (n == 0 || lv->tiles_ok == d->ntiles) return SRSW_OK;
        uint32_t t = lv->tiles_ok;
        size_t k = lv->end[t] - lv->got < n ? (size_t)(lv->end[t] - lv->got) : n;
        lv->crc_run = srsw_crc32(lv->crc_run, p, k);
        if (d->keep[t]) {
            int rc = levl_store_bytes(d, lv, p, k);
            if (rc) return rc;
        }
        lv->got += k; p += k; n -= k;
    }
}

/* LEVL payload bytes, consumed as they come. */
static int levl_bytes(srsw_decoder *d, const uint8_t *p, size_t n, int32_t *bad_tile) {
    uint32_t nt = d->ntiles;
    levl_store *lv = &d->levl[d->nlevl - 1];
    while (n > 0 || d->lv_state == LV_DATA) {
        if (d->lv_state == LV_INDEX) {
            size_t k = d->lv_hdr_len - d->lv_fill < n ? d->lv_hdr_len - d->lv_fill : n;
            memcpy(d->lv_hdr + d->lv_fill, p, k);
            d->lv_fill += (uint32_t)k; p += k; n -= k;
            if (d->lv_fill < d->lv_hdr_len) break;
            int rc = levl_header_check(&d->h, d->lv_hdr, d->nlevl - 1);
            if (rc) return rc;
            lv->table = mem_alloc_array(&d->mem, nt, 8);
            if (!lv->table) return SRSW_ENOMEM;
            d->lv_state = LV_TABLE; d->lv_fill = 0;
        } else if (d->lv_state == LV_TABLE) {
            size_t want = 8 * (size_t)nt - d->lv_fill, k = n < want ? n : want;
            memcpy(lv->table + d->lv_fill, p, k);
            d->lv_fill += (uint32_t)k; p += k; n -= k;
            if (d->lv_fill < 8 * (size_t)nt) break;
            int rc = levl_index_done(d, lv);
            if (rc) return rc;
            d->lv_state = LV_DATA;
        } else {
            size_t k = lv->total - lv->got < n ? (size_t)(lv->total - lv->got) : n;
            int rc;
            if (lv->at) {
                rc = levl_data_kept(d, lv, p, k, bad_tile);
            } else {
                rc = k ? levl_data(d, lv, p, k) : SRSW_OK;
                if (!rc) rc = levl_check_tiles(d, lv, bad_tile);
            }
            p += k; n -= k;
            if (rc || n == 0) return rc;
            return SRSW_ECORRUPT;   /* more bytes than the index announced */
        }
    }
    return SRSW_OK;
}

/* CRC-32 over the CRCs of every tile segment, in file order: what the
 * header's stream id must be. */
static uint32_t stream_digest(const srsw_decoder *d) {
    uint32_t c = 0;
    for (uint32_t s = 0; s < d->nlevl; s++)
        for (uint32_t t = 0; t < d->ntiles; t++) c = srsw_crc32(c, d->levl[s].table + 8 * (size_t)t + 4, 4);
    return c;
}

static int chunk_end(srsw_decoder *d) {
    if (d->crc != rd32(d->small)) {
        /* like PNG: a damaged ancillary chunk is dropped, a critical one fails */
        if (chunk_critical(d->ctype)) return SRSW_ECRC;
        mem_free(&d->mem, d->cbuf);
        d->cbuf = NULL;
        return SRSW_OK;
    }
    int rc = SRSW_OK;
    if (chunk_is(d->ctype, "HEAD")) rc = on_head(d, d->cbuf, d->clen);
    else if (chunk_is(d->ctype, "meta") && !d->skip) rc = on_meta(d, d->cbuf, d->clen);
    else if (chunk_is(d->ctype, "LEVL")) {
        const levl_store *lv = &d->levl[d->nlevl - 1];
        if (d->lv_state != LV_DATA || lv->tiles_ok != d->ntiles) return SRSW_ECORRUPT;
    } else if (chunk_is(d->ctype, "IEND")) {
        if (d->nlevl != d->h.nsegments) return SRSW_ECORRUPT;
        if (header_has_stream_id(&d->h) && stream_digest(d) != d->h.stream_id) return SRSW_ECORRUPT;
        d->complete = 1;
    }
    mem_free(&d->mem, d->cbuf);
    d->cbuf = NULL;
    return rc;
}

/* Signature, chunk header or CRC bytes into d->small. */
static int feed_small(srsw_decoder *d, const uint8_t **p, size_t *n) {
    size_t need = d->state == ST_CRC ? 4 : 8;
    size_t k = need - d->small_len < *n ? need - d->small_len : *n;
    memcpy(d->small + d->small_len, *p, k);
    d->small_len += k; *p += k; *n -= k; d->pos += k;
    if (d->small_len < need) return SRSW_OK;
    d->small_len = 0;
    if (d->state == ST_SIG) {
        if (memcmp(d->small, rsw_signature, RSW_SIG_LEN)) return SRSW_ESIGNATURE;
        d->state = ST_CHDR;
        return SRSW_OK;
    }
    if (d->state == ST_CHDR) {
        d->chunk_off = d->pos - 8;
        int rc = chunk_begin(d);
        d->state = ST_BODY;
        if (!rc && d->clen == 0) d->state = ST_CRC;
        return rc;
    }
    int rc = chunk_end(d);
    d->state = d->complete ? ST_DONE : ST_CHDR;
    if (!rc) d->chunk_index++;
    return rc;
}

int srsw_decoder_feed(srsw_decoder *d, const uint8_t *p, size_t n) {
    if (!d || (!p && n)) return SRSW_EINVAL;
    if (d->state == ST_FAILED) return d->err;
    while (n > 0 && d->state != ST_DONE) {
        int rc = SRSW_OK;
        int32_t bad_tile = -1;
        if (d->state != ST_BODY) {
            rc = feed_small(d, &p, &n);
        } else {
            size_t want = d->clen - d->cpos, k = n < want ? n : want;
            d->crc = srsw_crc32(d->crc, p, k);
            if (chunk_is(d->ctype, "LEVL")) rc = levl_bytes(d, p, k, &bad_tile);
            else if (!d->skip) memcpy(d->cbuf + d->cpos, p, k);
            d->cpos += (uint32_t)k; p += k; n -= k; d->pos += k;
            if (d->cpos == d->clen) d->state = ST_CRC;
        }
        if (rc) return fail(d, rc, bad_tile);
    }
    return SRSW_OK;
}

int srsw_decoder_set_tile_reader(srsw_decoder *d, srsw_read_at_fn read_at, void *user) {
    if (!d || d->nlevl > 0) return SRSW_EINVAL;
    d->read_at = read_at;
    d->read_user = user;
    return SRSW_OK;
}

int srsw_decoder_keep_region(srsw_decoder *d, uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
    if (!d || (w == 0) != (h == 0) || d->nlevl > 0) return SRSW_EINVAL;
    d->keep_set = w != 0;
    d->keep_x = x; d->keep_y = y; d->keep_w = w; d->keep_h = h;
    return SRSW_OK;
}

/* ---- progress and info ------------------------------------------------------- */

/* Segments of tile t that are in and checked. */
static uint32_t tile_segments(const srsw_decoder *d, uint32_t t) {
    if (d->keep && !d->keep[t] && !d->read_at) return 0;   /* dropped by srsw_decoder_keep_region */
    uint32_t s = 0;
    while (s < d->nlevl && d->levl[s].tiles_ok > t) s++;
    return s;
}

static uint32_t segments_complete(const srsw_decoder *d) {
    uint32_t s = 0;
    while (s < d->nlevl && d->levl[s].tiles_ok == d->ntiles) s++;
    return s;
}

int srsw_decoder_info(const srsw_decoder *d, srsw_info *info) {
    if (!d || !info) return SRSW_EINVAL;
    memset(info, 0, sizeof *info);
    if (!d->have_head) return d->state == ST_FAILED ? d->err : SRSW_ENEEDMORE;
    const rsw_header *h = &d->h;
    info->width = h->width; info->height = h->height;
    info->channels = h->channels; info->bit_depth = h->bit_depth;
    info->format_version = h->version;
    info->colour_transform = h->colour;
    info->tile_size = h->tile_size;
    info->levels = h->levels;
    info->segments = h->nsegments;
    info->filter_id = h->filter;
    info->coords = h->coords;
    info->tiles_x = h->tiles_x; info->tiles_y = h->tiles_y;
    info->quality = h->quality ? (int32_t)h->quality : -1;
    info->max_error = h->max_error;
    uint32_t done = segments_complete(d);
    info->levels_complete = done;
    if (done < d->nlevl) info->tiles_complete_next = d->levl[done].tiles_ok;
    info->complete = d->complete;
    for (uint32_t k = 0; k <= SRSW_MAX_SEGMENTS; k++) info->level_bound[k] = -1;
    for (uint32_t k = 1; k <= h->nbounds; k++) info->level_bound[k] = h->bounds[k - 1];
    return SRSW_OK;
}

size_t srsw_decoder_metadata_count(const srsw_decoder *d) { return d ? d->nmeta : 0; }

int srsw_decoder_metadata(const srsw_decoder *d, size_t i, srsw_metadata *out) {
    if (!d || !out || i >= d->nmeta) return SRSW_EINVAL;
    *out = d->meta[i];
    return SRSW_OK;
}

/* ---- rendering geometry ------------------------------------------------------ */

/* One axis of a region at a level: the tiles it touches and, per tile, the
 * part of the tile's level-K line it covers. */
typedef struct axis_span { uint32_t t0, t1; uint32_t total; } axis_span;

static uint32_t tile_len(uint32_t full, uint32_t T, uint32_t i) {
    uint32_t x0 = i * T;
    return full - x0 < T ? full - x0 : T;
}

/* Level-K part [lo, hi) of tile i covered by the full-size range [a, b). */
static void axis_tile_part(int rule, uint32_t full, uint32_t T, uint32_t K, uint32_t a, uint32_t b, uint32_t i,
                           uint32_t *lo, uint32_t *hi) {
    uint32_t m = tile_len(full, T, i), n = tile_axis_len(rule, m, K);
    uint32_t x0 = i * T;
    uint32_t la = a > x0 ? a - x0 : 0, lb = b - x0 < m ? b - x0 : m;
    *lo = (uint32_t)(((uint64_t)la * n) / m);
    *hi = (uint32_t)(((uint64_t)lb * n + m - 1) / m);
    if (*hi <= *lo) *hi = *lo + 1;
    if (*hi > n) { *hi = n; if (*lo >= n) *lo = n - 1; }
}

static int axis_region(int rule, uint32_t full, uint32_t T, uint32_t K, uint32_t a, uint32_t len, uint32_t *ra,
                       uint32_t *rb, axis_span *sp) {
    if (len == 0) { a = 0; len = full; }
    if (a >= full) return SRSW_EINVAL;
    uint32_t b = len > full - a ? full : a + len;
    *ra = a; *rb = b;
    sp->t0 = a / T; sp->t1 = (b - 1) / T;
    sp->total = 0;
    for (uint32_t i = sp->t0; i <= sp->t1; i++) {
        uint32_t lo, hi;
        axis_tile_part(rule, full, T, K, a, b, i, &lo, &hi);
        sp->total += hi - lo;
    }
    return SRSW_OK;
}

int srsw_decoder_render_size(const srsw_decoder *d, uint32_t level, uint32_t x, uint32_t y, uint32_t w,
                             uint32_t h, uint32_t *ow, uint32_t *oh) {
    if (!d || !ow || !oh) return SRSW_EINVAL;
    if (!d->have_head) return d->state == ST_FAILED ? d->err : SRSW_ENEEDMORE;
    if (level > d->h.levels) return SRSW_EINVAL;
    if ((w == 0) != (h == 0)) return SRSW_EINVAL;
    uint32_t a, b;
    axis_span sx, sy;
    int rc = axis_region((int)d->h.filter, d->h.width, d->h.tile_size, level, x, w, &a, &b, &sx);
    if (!rc) rc = axis_region((int)d->h.filter, d->h.height, d->h.tile_size, level, y, h, &a, &b, &sy);
    if (rc) return rc;
    *ow = sx.total; *oh = sy.total;
    return SRSW_OK;
}

/* A render: the region's geometry, where each touched tile column and row
 * lands in the output, and the output (the caller's image, or a strip). */
typedef struct render_job {
    srsw_decoder *d;
    uint32_t level, ax, bx, ay, by;
    axis_span sx, sy;
    uint32_t *xoff, *yoff;  /* output offset of each touched tile column/row */
    uint32_t row0;          /* first tile row of this pass (index into yoff) */
    uint32_t out_y0;        /* output row that out's first row holds */
    srsw_image *out;
    int slot;               /* the workers' fail record it writes (render_worker.fail) */
    const uint32_t *order;  /* one-row passes: the order of the row's tile
                               columns (tile_order), or NULL for 0, 1, ... */
} render_job;

static int job_init(srsw_decoder *d, render_job *j, uint32_t level, uint32_t x, uint32_t y, uint32_t w,
                    uint32_t h) {
    memset(j, 0, sizeof *j);
    j->d = d; j->level = level;
    axis_region((int)d->h.filter, d->h.width, d->h.tile_size, level, x, w, &j->ax, &j->bx, &j->sx);
    axis_region((int)d->h.filter, d->h.height, d->h.tile_size, level, y, h, &j->ay, &j->by, &j->sy);
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1, nrows = j->sy.t1 - j->sy.t0 + 1;
    j->xoff = mem_alloc_array(&d->mem, ncols, sizeof *j->xoff);
    j->yoff = mem_alloc_array(&d->mem, nrows + 1, sizeof *j->yoff);
    if (!j->xoff || !j->yoff) return SRSW_ENOMEM;
    uint32_t acc = 0, lo, hi;
    for (uint32_t i = 0; i < ncols; i++) {
        j->xoff[i] = acc;
        axis_tile_part((int)d->h.filter, d->h.width, d->h.tile_size, level, j->ax, j->bx, j->sx.t0 + i, &lo, &hi);
        acc += hi - lo;
    }
    acc = 0;
    for (uint32_t i = 0; i < nrows; i++) {
        j->yoff[i] = acc;
        axis_tile_part((int)d->h.filter, d->h.height, d->h.tile_size, level, j->ay, j->by, j->sy.t0 + i, &lo, &hi);
        acc += hi - lo;
    }
    j->yoff[nrows] = acc;
    return SRSW_OK;
}

static void job_free(render_job *j) {
    mem_free(&j->d->mem, j->xoff);
    mem_free(&j->d->mem, j->yoff);
}

/* ---- rendering one tile ------------------------------------------------------- */

/* Rows y0..y1-1, columns x0..x1-1 of a tile's level-K samples (tw per row,
 * channels interleaved) into the output at (ox, oy). */
SRSW_NO_COVERAGE
static void store_rows(srsw_image *o, const int32_t *buf, uint32_t tw, uint32_t x0, uint32_t x1, uint32_t y0,
                       uint32_t y1, uint32_t ox, uint32_t oy) {
    uint32_t C = o->channels;
    size_t stride = o->stride ? o->stride : srsw_image_row_bytes(o->width, C, o->bit_depth);
    size_t n = (size_t)(x1 - x0) * C;
    for (uint32_t y = y0; y < y1; y++) {
        uint8_t *row = (uint8_t *)o->pixels + (size_t)(oy + y - y0) * stride;
        size_t base = (size_t)ox * C;
        const int32_t *src = buf + ((size_t)y * tw + x0) * C;
        if (o->bit_depth > 8) {
            uint8_t *r16 = row + 2 * base;  /* caller buffers need no alignment */
            for (size_t i = 0; i < n; i++) { uint16_t u = (uint16_t)src[i]; memcpy(r16 + 2 * i, &u, 2); }
        } else {
            uint8_t *r8 = row + base;
            for (size_t i = 0; i < n; i++) r8[i] = (uint8_t)src[i];
        }
    }
}

/* A tile that no segment has reached: one constant pixel, written without
 * reconstructing anything (a header alone can claim many such tiles). */
static void store_empty(srsw_image *o, const rsw_header *h, uint32_t x0, uint32_t x1, uint32_t y0, uint32_t y1,
                        uint32_t ox, uint32_t oy) {
    int32_t px[MAX_PLANES];
    tile_empty_pixel(h, px);
    uint32_t C = o->channels;
    size_t bps = o->bit_depth > 8 ? 2 : 1, pix = C * bps, n = (size_t)(x1 - x0) * pix;
    size_t stride = o->stride ? o->stride : srsw_image_row_bytes(o->width, C, o->bit_depth);
    uint8_t *first = (uint8_t *)o->pixels + (size_t)oy * stride + (size_t)ox * pix;
    for (uint32_t c = 0; c < C; c++) {
        if (bps == 2) { uint16_t u = (uint16_t)px[c]; memcpy(first + 2 * c, &u, 2); }
        else first[c] = (uint8_t)px[c];
    }
    for (size_t done = pix; done < n;) {   /* doubling copies */
        size_t k = done < n - done ? done : n - done;
        memcpy(first + done, first, k);
        done += k;
    }
    for (uint32_t y = 1; y < y1 - y0; y++) memcpy(first + (size_t)y * stride, first, n);
}

/* Segments a render at `level` uses: LL and the details of levels above it,
 * and at level 0 the residual too. */
static uint32_t segments_for_level(const rsw_header *h, uint32_t level) {
    return level == 0 ? h->nsegments : h->levels + 1 - level;
}

/* Entropy-decode the first nsegs segments of tile t into ts; returns how
 * many decoded (a damaged one stops it and is noted for the worker). */
/* Segment s of tile t, kept or read again: *p, or SRSW_EIO when the
 * reader fails or gives other bytes than those checked when fed. */
static int segment_bytes(srsw_decoder *d, render_worker *w, uint32_t s, uint32_t t, const uint8_t **p, size_t *n) {
    const levl_store *lv = &d->levl[s];
    uint64_t start = t ? lv->end[t - 1] : 0;
    *n = (size_t)(lv->end[t] - start);
    if (!lv->at || d->keep[t]) {
        *p = lv->data + (lv->at ? lv->at[t] : start);
        return SRSW_OK;
    }
    uint8_t *buf = mem_reuse_get(&d->mem, &w->seg, *n ? *n : 1);
    if (!buf) return SRSW_ENOMEM;
    /* the chunk's tile data starts after its header, LEVL index and table */
    uint64_t off = lv->chunk_off + 8 + levl_header_size(&d->h) + 8 * (uint64_t)d->ntiles + start;
    if (*n && d->read_at(d->read_user, off, buf, *n)) return SRSW_EIO;
    if (srsw_crc32(0, buf, *n) != rd32(lv->table + 8 * (size_t)t + 4)) return SRSW_EIO;
    *p = buf;
    return SRSW_OK;
}

static int decode_segments(srsw_decoder *d, render_worker *w, fail_note *fail, tile_state *ts, uint32_t t,
                           uint32_t nsegs, uint32_t *decoded) {
    uint32_t s = 0;
    for (; s < nsegs; s++) {
        const uint8_t *p;
        size_t n;
        int rc = segment_bytes(d, w, s, t, &p, &n);
        if (rc) return rc;
        double t0 = clock_seconds();
        rc = seg_decode(&d->h, ts, s, p, n, &d->mem, &w->bcw);
        w->t_entropy += clock_seconds() - t0;
        if (rc == SRSW_ENOMEM) return rc;
        if (rc) {
            if (!fail->rc || t < fail->tile) *fail = (fail_note){rc, t, s};
            break;
        }
    }
    *decoded = s;
    return SRSW_OK;
}

static int render_tile(void *arg, uint32_t k, int worker) {
    render_job *j = arg;
    srsw_decoder *d = j->d;
    const rsw_header *h = &d->h;
    render_worker *w = d->workers[worker];
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1;
    uint32_t tx = j->sx.t0 + (j->order ? j->order[k % ncols] : k % ncols), ty = j->sy.t0 + j->row0 + k / ncols;
    uint32_t t = ty * h->tiles_x + tx;
    uint32_t x0, x1, y0, y1;
    axis_tile_part((int)h->filter, h->width, h->tile_size, j->level, j->ax, j->bx, tx, &x0, &x1);
    axis_tile_part((int)h->filter, h->height, h->tile_size, j->level, j->ay, j->by, ty, &y0, &y1);
    uint32_t ox = j->xoff[tx - j->sx.t0], oy = j->yoff[ty - j->sy.t0] - j->out_y0;
    uint32_t want = segments_for_level(h, j->level), have = tile_segments(d, t);
    uint32_t nsegs = want < have ? want : have;
    tile_state ts;
    tile_state_bind(&ts, h, t, j->level, w->coef.p, w->resid.p);
    int rc = nsegs ? decode_segments(d, w, &w->fail[j->slot], &ts, t, nsegs, &nsegs) : SRSW_OK;
    if (rc) return rc;
    if (nsegs == 0) {
        store_empty(j->out, h, x0, x1, y0, y1, ox, oy);
        return SRSW_OK;
    }
    if (j->level > 0 || nsegs <= h->levels + 1)
        return tile_reconstruct_into(h, &ts, &w->tc, j->level, nsegs, &w->scr, j->out, x0, x1, y0, y1, ox, oy);
    /* with the residual of a bounded file */
    uint32_t tw = tile_axis_len((int)h->filter, ts.w, j->level), th = tile_axis_len((int)h->filter, ts.h, j->level);
    int32_t *buf = mem_reuse_get(&d->mem, &w->samples, (size_t)tw * th * h->channels * sizeof *buf);
    if (!buf) return SRSW_ENOMEM;
    rc = tile_reconstruct(h, &ts, &w->tc, j->level, nsegs, buf, &w->scr);
    if (!rc) store_rows(j->out, buf, tw, x0, x1, y0, y1, ox, oy);
    return rc;
}

/* ---- workers ---------------------------------------------------------------- */

/* Worker i with buffers for the largest tile of a render at `level`. */
static int worker_ready(srsw_decoder *d, int i, uint32_t level) {
    const rsw_header *h = &d->h;
    if (!d->workers[i]) {
        render_worker *w = mem_alloc(&d->mem, sizeof *w);
        if (!w) return SRSW_ENOMEM;
        tf_cache_init(&w->tc, &d->mem);
        tile_scratch_init(&w->scr, &d->mem);
        w->scr.dsp = srsw_dsp_get(d->opt.cpu);
        bc_work_init(&w->bcw, &d->mem);
        d->workers[i] = w;
    }
    render_worker *w = d->workers[i];
    /* the largest of the (at most four) tile shapes: coefficient counts
     * are not monotonic in the tile's size once a direction stops splitting */
    uint64_t coef = 0, resid = 0;
    uint32_t ws[2], hs[2];
    header_tile_shapes(h, ws, hs);
    uint64_t samples = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) {
            uint64_t c = tile_state_coef_need(h, ws[a], hs[b], level) * sizeof(int32_t);
            uint64_t r = level == 0 ? tile_state_resid_need(h, ws[a], hs[b]) * sizeof(int32_t) : 0;
            uint64_t sm = (uint64_t)tile_axis_len((int)h->filter, ws[a], level) * tile_axis_len((int)h->filter, hs[b], level) * h->channels * 4;
            if (c > coef) coef = c;
            if (r > resid) resid = r;
            if (sm > samples) samples = sm;
            /* everything a tile of this shape needs, before any tile runs:
             * planes are reconstructed over their own coefficients
             * (tile_reconstruct_into), and need a buffer of their own only
             * to add a residual */
            int rc = tile_scratch_reserve(&w->scr, (int)h->filter, ws[a], hs[b], h->levels, level, h->nplanes,
                                          r != 0);
            if (rc) return rc;
        }
    if (coef > SIZE_MAX || resid > SIZE_MAX || samples > SIZE_MAX) return SRSW_ELIMIT;
    if (!mem_reuse_get(&d->mem, &w->coef, (size_t)coef)) return SRSW_ENOMEM;
    if (resid && !mem_reuse_get(&d->mem, &w->resid, (size_t)resid)) return SRSW_ENOMEM;
    /* the interleaved samples are needed only to add a residual */
    if (resid && !mem_reuse_get(&d->mem, &w->samples, (size_t)samples)) return SRSW_ENOMEM;
    return SRSW_OK;
}

/* Bytes of a worker's coefficient buffer for a render at `level`. */
static uint64_t worker_coef_bytes(const srsw_decoder *d, uint32_t level) {
    uint32_t ws[2], hs[2];
    header_tile_shapes(&d->h, ws, hs);
    uint64_t coef = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) {
            uint64_t c = tile_state_coef_need(&d->h, ws[a], hs[b], level) * sizeof(int32_t);
            if (c > coef) coef = c;
        }
    return coef;
}

/* As many workers as threads allow and memory holds (at least one): the
 * result does not depend on how many.  A region whose output is smaller
 * than one worker's coefficients (a 1024 x 1024 crop of an image of 1024
 * tiles: 3 MiB of output, 42 MiB of working set a worker) takes one: a
 * second would double the memory for a render that is quick anyway. */
static int workers_ready(srsw_decoder *d, uint32_t jobs, uint32_t level, uint64_t region_bytes, int *count) {
    int nw = srsw_worker_count(d->opt.threads, jobs);
    if (region_bytes && region_bytes < worker_coef_bytes(d, level)) nw = 1;
    /* the threads start with the first render that has work for two: an
     * image of one tile never starts any */
    if (nw > 1 && !d->pool_made) {
        int rc = srsw_pool_create(&d->pool, srsw_worker_count(d->opt.threads, SRSW_MAX_THREADS), 0, &d->mem);
        if (rc) return rc;
        d->pool_made = 1;
    }
    if (nw > srsw_pool_size(d->pool)) nw = srsw_pool_size(d->pool);
    for (int i = 0; i < nw; i++) {
        int rc = worker_ready(d, i, level);
        if (rc == SRSW_ENOMEM && i > 0) {
            /* what it got goes back to the workers that run */
            worker_free(d, d->workers[i]);
            d->workers[i] = NULL;
            nw = i;
            break;
        }
        if (rc) return rc;
    }
    for (int i = 0; i < nw; i++) memset(d->workers[i]->fail, 0, sizeof d->workers[i]->fail);
    *count = nw;
    return SRSW_OK;
}

/* After a pass: a damaged segment (the lowest tile's, whatever the thread
 * count) becomes the decoder's error record, and the pass's result.  The
 * records of `slot` are read: those of the passes that wrote it, all
 * finished (render_rows asks after each tile row, and stops asking at the
 * first damage, so the lowest damaged tile is the first row's lowest). */
static int workers_verdict(srsw_decoder *d, int nw, int slot) {
    const fail_note *worst = NULL;
    for (int i = 0; i < nw; i++) {
        const fail_note *f = &d->workers[i]->fail[slot];
        if (f->rc && (!worst || f->tile < worst->tile)) worst = f;
    }
    if (!worst) return SRSW_OK;
    if (!d->errinfo.code) {
        const levl_store *lv = &d->levl[worst->seg];
        error_note(&d->errinfo, worst->rc, (const uint8_t *)"LEVL", lv->chunk_index, lv->chunk_off,
                   (int32_t)worst->tile, (int32_t)worst->seg);
    }
    return worst->rc;
}

/* Tiles of tile rows row0 .. row0 + nrows - 1 of the job.  Workers hold
 * their big buffers from the start, but small ones (line tables, contexts)
 * come as tiles need them: if those do not fit beside the other workers,
 * the pass runs again on one worker, with their memory given back (the
 * output is the same, tiles are simply written again). */
/* The end of a pass of nrows tile rows that ran with rc on *nw workers. */
static int pass_retry(render_job *j, uint32_t nrows, int *nw, int rc) {
    srsw_decoder *d = j->d;
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1;
    if (rc == SRSW_ENOMEM && *nw > 1) {
        for (int i = 1; i < *nw; i++) { worker_free(d, d->workers[i]); d->workers[i] = NULL; }
        *nw = 1;
        d->workers[0]->fail[j->slot] = (fail_note){0, 0, 0};
        rc = srsw_pool_run(d->pool, 1, ncols * nrows, render_tile, j);
    }
    return rc;
}

static int render_pass(render_job *j, uint32_t row0, uint32_t nrows, int *nw) {
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1;
    j->row0 = row0;
    return pass_retry(j, nrows, nw, srsw_pool_run(j->d->pool, *nw, ncols * nrows, render_tile, j));
}

/* Output bytes of a region render (0 for the whole image). */
static uint64_t region_output_bytes(const srsw_decoder *d, uint32_t w, uint32_t ow, uint32_t oh) {
    return w ? (uint64_t)ow * oh * d->h.channels * (d->h.bit_depth > 8 ? 2 : 1) : 0;
}

int srsw_decoder_render(srsw_decoder *d, uint32_t level, uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                        srsw_image *out) {
    uint32_t ow, oh;
    int rc = srsw_decoder_render_size(d, level, x, y, w, h, &ow, &oh);
    if (rc) return rc;
    if (!out || !out->pixels || out->width != ow || out->height != oh || out->channels != d->h.channels ||
        out->bit_depth != d->h.bit_depth)
        return SRSW_EINVAL;
    size_t rb = srsw_image_row_bytes(ow, out->channels, out->bit_depth);
    if (out->stride && out->stride < rb) return SRSW_EINVAL;
    render_job j;
    rc = job_init(d, &j, level, x, y, w, h);
    uint32_t ncols = j.sx.t1 - j.sx.t0 + 1, nrows = j.sy.t1 - j.sy.t0 + 1;
    int nw = 1;
    if (!rc) rc = workers_ready(d, ncols * nrows, level, region_output_bytes(d, w, ow, oh), &nw);
    if (!rc) {
        j.out = out;
        rc = render_pass(&j, 0, nrows, &nw);
        if (!rc) rc = workers_verdict(d, nw, 0);
    }
    job_free(&j);
    return rc;
}

/* Rows of strip `st` (output rows y0 ..) to fn, max_rows at a time. */
static int strip_out(const srsw_image *st, uint32_t y0, uint32_t max_rows, srsw_rows_fn fn, void *user) {
    for (uint32_t done = 0; done < st->height;) {
        uint32_t k = max_rows && max_rows < st->height - done ? max_rows : st->height - done;
        if (fn(user, y0 + done, k, (const uint8_t *)st->pixels + (size_t)done * st->stride, st->stride))
            return SRSW_EIO;
        done += k;
    }
    return SRSW_OK;
}

/* A tile row of a render_rows job on its way: its own copy of the job (the
 * row, its strip and the strip's first output row differ from row to row),
 * so that the next row can be on the pool's threads while this one's last
 * tiles finish: a barrier at every tile row left a thread idle. */
typedef struct row_pass {
    render_job job;
    int async;   /* started on the pool (else rendered when waited for) */
} row_pass;

/* The tile columns of tile row r, dearest first (tiles_dearest_first) by
 * the coded bytes of the segments rendered (decoding them is most of a
 * tile's time), into order[]. */
static void tile_order(const render_job *j, uint32_t r, tile_cost *tmp, uint32_t *order) {
    const srsw_decoder *d = j->d;
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1, ty = j->sy.t0 + r;
    uint32_t want = segments_for_level(&d->h, j->level);
    for (uint32_t c = 0; c < ncols; c++) {
        uint32_t t = ty * d->h.tiles_x + j->sx.t0 + c, have = tile_segments(d, t);
        uint64_t bytes = 0;
        for (uint32_t s = 0; s < want && s < have; s++)
            bytes += d->levl[s].end[t] - (t ? d->levl[s].end[t - 1] : 0);
        tmp[c] = (tile_cost){bytes, c};
    }
    tiles_dearest_first(tmp, ncols, order);
}

static void row_start(const render_job *j, row_pass *rp, uint32_t r, srsw_image *st, int nw,
                      tile_cost *tmp, uint32_t *order) {
    rp->job = *j;
    if (order) {
        tile_order(j, r, tmp, order);
        rp->job.order = order;
    }
    rp->job.out = st;
    rp->job.out_y0 = j->yoff[r];
    rp->job.row0 = r;
    rp->job.slot = (int)(r & 1);
    st->height = j->yoff[r + 1] - j->yoff[r];
    rp->async = srsw_pool_start(j->d->pool, nw, j->sx.t1 - j->sx.t0 + 1, render_tile, &rp->job);
}

/* Row rp rendered.  Out of memory on several workers: the row runs again
 * on one (pass_retry), with the pool idle first: a next row already
 * started is waited for, and rendered again when its turn comes. */
static int row_wait(row_pass *rp, row_pass *next, int *nw) {
    render_job *j = &rp->job;
    srsw_pool *pool = j->d->pool;
    int rc = rp->async ? srsw_pool_finish(pool) : srsw_pool_run(pool, *nw, j->sx.t1 - j->sx.t0 + 1, render_tile, j);
    rp->async = 0;
    if (rc != SRSW_ENOMEM || *nw == 1) return rc;
    if (next && next->async) {
        srsw_pool_finish(pool);
        next->async = 0;
    }
    return pass_retry(j, 1, nw, rc);
}

/* Tile row r's order of its ncols tiles: one of the two halves of order
 * (rows alternate, so the next row's is made while this one renders), or
 * NULL without threads. */
static uint32_t *row_order(uint32_t *order, uint32_t ncols, uint32_t r) {
    return order ? order + (r & 1) * (size_t)ncols : NULL;
}

int srsw_decoder_render_rows(srsw_decoder *d, uint32_t level, uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                             uint32_t max_rows, srsw_rows_fn fn, void *user) {
    uint32_t ow, oh;
    int rc = srsw_decoder_render_size(d, level, x, y, w, h, &ow, &oh);
    if (rc) return rc;
    if (!fn) return SRSW_EINVAL;
    render_job j;
    rc = job_init(d, &j, level, x, y, w, h);
    uint32_t ncols = j.sx.t1 - j.sx.t0 + 1, nrows = j.sy.t1 - j.sy.t0 + 1;
    int nw = 1;
    if (!rc) rc = workers_ready(d, ncols, level, region_output_bytes(d, w, ow, oh), &nw);
    /* a strip holds the tallest tile row; with threads a second one lets
     * the workers render the next tile row while fn takes this one (when
     * max_memory has room for it) */
    uint32_t tall = 0;
    for (uint32_t r = 0; r < nrows && !rc; r++)
        if (j.yoff[r + 1] - j.yoff[r] > tall) tall = j.yoff[r + 1] - j.yoff[r];
    srsw_image strip[2] = {{ow, tall, d->h.channels, d->h.bit_depth, 0, NULL},
                           {ow, tall, d->h.channels, d->h.bit_depth, 0, NULL}};
    strip[0].stride = strip[1].stride = srsw_image_row_bytes(ow, d->h.channels, d->h.bit_depth);
    size_t bytes = 0;
    if (!rc && !size_mul(strip[0].stride, tall, &bytes)) rc = SRSW_ELIMIT;
    if (!rc) {
        strip[0].pixels = mem_alloc_scratch(&d->mem, bytes ? bytes : 1);
        if (!strip[0].pixels) rc = SRSW_ENOMEM;
    }
    if (!rc && nw > 1 && nrows > 1) strip[1].pixels = mem_alloc_scratch(&d->mem, bytes ? bytes : 1);
    /* with two strips, row r + 1 starts on the threads before row r is
     * waited for, and renders while fn takes row r */
    int damaged = SRSW_OK, two = strip[1].pixels != NULL;
    row_pass rows[2];
    memset(rows, 0, sizeof rows);
    /* with threads, each row's tiles dearest first: one order per row out */
    tile_cost *cost = NULL;
    uint32_t *order = NULL;
    if (!rc && nw > 1) {
        cost = mem_alloc_array(&d->mem, ncols, sizeof *cost);
        order = mem_alloc_array(&d->mem, 2 * (size_t)ncols, sizeof *order);
        if (!cost || !order) rc = SRSW_ENOMEM;
    }
    if (!rc) row_start(&j, &rows[0], 0, &strip[0], nw, cost, row_order(order, ncols, 0));
    for (uint32_t r = 0; r < nrows && !rc; r++) {
        row_pass *now = &rows[r & 1], *next = r + 1 < nrows ? &rows[(r + 1) & 1] : NULL;
        if (next && two) row_start(&j, next, r + 1, &strip[(r + 1) & 1], nw, cost, row_order(order, ncols, r + 1));
        rc = row_wait(now, two ? next : NULL, &nw);
        if (!rc && !damaged) damaged = workers_verdict(d, nw, now->job.slot);
        if (!rc) rc = strip_out(now->job.out, j.yoff[r], max_rows, fn, user);
        if (!rc && next && !two) row_start(&j, next, r + 1, &strip[0], nw, cost, row_order(order, ncols, r + 1));
    }
    /* a row still on the threads when this one failed */
    for (int i = 0; i < 2; i++)
        if (rows[i].async) srsw_pool_finish(d->pool);
    mem_free(&d->mem, strip[0].pixels);
    mem_free(&d->mem, strip[1].pixels);
    mem_free(&d->mem, cost);
    mem_free(&d->mem, order);
    job_free(&j);
    return rc ? rc : damaged;
}

/* ---- one shot ------------------------------------------------------------------ */

/* The whole image of a decoder whose feeding has ended, into a new buffer
 * that counts towards max_memory. */
static int render_whole(srsw_decoder *d, srsw_image *img) {
    uint32_t w = 0, h = 0;
    int rc = srsw_decoder_render_size(d, 0, 0, 0, 0, 0, &w, &h);
    if (rc) return rc;
    img->width = w; img->height = h;
    img->channels = d->h.channels; img->bit_depth = d->h.bit_depth;
    img->stride = srsw_image_row_bytes(w, img->channels, img->bit_depth);
    size_t bytes;
    if (!size_mul(img->stride, h, &bytes)) return SRSW_ELIMIT;
    if (!mem_fits(&d->mem, bytes)) return SRSW_ENOMEM;
    img->pixels = d->mem.have_hooks ? d->mem.hooks.alloc(d->mem.hooks.opaque, bytes) : malloc(bytes);
    if (!img->pixels) return SRSW_ENOMEM;
    /* the output's bytes stay reserved while the workers allocate */
    if (d->mem.limit) d->mem.limit = d->mem.limit - bytes > 0 ? d->mem.limit - bytes : 1;
    return srsw_decoder_render(d, 0, 0, 0, 0, 0, img);
}

int srsw_decode(const uint8_t *data, size_t size, const srsw_decode_options *opt,
                const srsw_allocator *alloc, int allow_truncated, srsw_image *img) {
    if (!img || (!data && size)) return SRSW_EINVAL;
    memset(img, 0, sizeof *img);
    srsw_decoder *d;
    int rc = srsw_decoder_create(opt, alloc, &d);
    if (rc) return rc;
    d->borrow = 1;   /* data outlives d: tile segments are not copied */
    int feed_rc = srsw_decoder_feed(d, data, size);
    if (!feed_rc && !d->complete) feed_rc = SRSW_ETRUNCATED;
    rc = feed_rc;
    if (d->have_head && (!feed_rc || allow_truncated)) {
        int render_rc = render_whole(d, img);
        /* an undecodable segment is damage like a bad CRC: the image
         * stands for a partial one; anything else is a failure */
        rc = render_rc && render_rc != SRSW_ECORRUPT ? render_rc : feed_rc ? feed_rc : render_rc;
        if (rc && (!allow_truncated || (render_rc && render_rc != SRSW_ECORRUPT))) {
            srsw_free(alloc, img->pixels);
            memset(img, 0, sizeof *img);
        }
    }
    srsw_decoder_destroy(d);
    return rc;
}

/* ---- chunk listing ---------------------------------------------------------------- */

int srsw_list_chunks(const uint8_t *data, size_t size, srsw_chunk_fn fn, void *user) {
    if (!data || !fn) return SRSW_EINVAL;
    if (size < RSW_SIG_LEN || memcmp(data, rsw_signature, RSW_SIG_LEN)) return SRSW_ESIGNATURE;
    size_t pos = RSW_SIG_LEN;
    while (pos < size) {
        if (size - pos < 8) return SRSW_ETRUNCATED;
        uint32_t len = rd32(data + pos);
        const uint8_t *type = data + pos + 4;
        if (!chunk_type_valid(type) || len > RSW_MAX_CHUNK) return SRSW_ECORRUPT;
        int ok = 0;
        if ((uint64_t)size - pos - 8 >= (uint64_t)len + 4) {
            ok = srsw_crc32(0, type, 4 + (size_t)len) == rd32(data + pos + 8 + len);
            fn(user, (const char *)type, pos, len, ok);
        } else {
            fn(user, (const char *)type, pos, len, -1);
            return SRSW_ETRUNCATED;
        }
        pos += 12 + (size_t)len;
        if (chunk_is(type, "IEND")) break;
    }
    return SRSW_OK;
}
