/* decode.c - the incremental decoder: bytes in, best image out.
 *
 * A state machine over the chunk stream.  LEVL chunks are consumed tile
 * segment by tile segment, so memory holds the coefficients, the segment
 * being received and nothing else of the file; each segment is decoded as
 * soon as its bytes are in and its CRC-32 matches.  srsw_decode() is this
 * same path fed in one piece. */
#include <stdlib.h>
#include "segment.h"
#include "parallel.h"

#define META_MAX_BYTES (64u << 20)
#define META_MAX_COUNT 256

enum { ST_SIG, ST_CHDR, ST_BODY, ST_CRC, ST_DONE, ST_FAILED };
enum { LV_INDEX, LV_TABLE, LV_DATA };

struct srsw_decoder {
    srsw_mem mem;
    srsw_decode_options opt;
    const srsw_allocator *alloc_hooks;
    srsw_allocator hooks_copy;
    int state, err;
    uint8_t small[8];
    size_t small_len;
    /* current chunk */
    uint32_t clen, cpos, crc;
    uint8_t ctype[4];
    uint8_t *cbuf;          /* whole payload for HEAD/meta; NULL when streamed */
    int skip;               /* ancillary chunk streamed without keeping it */
    /* LEVL streaming */
    int lv_state;
    uint32_t lv_seg, lv_tile, lv_fill;
    uint8_t *lv_table;      /* 8 bytes per tile */
    uint8_t *lv_buf;        /* current tile segment */
    uint32_t lv_buf_len;
    /* file state */
    int have_head, complete;
    rsw_header h;
    tile_state **tiles;     /* one pointer per tile, NULL until its first segment */
    uint32_t ntiles, next_seg;
    srsw_metadata *meta;
    size_t nmeta;
};

void srsw_decode_options_default(srsw_decode_options *o) {
    memset(o, 0, sizeof *o);
    o->max_pixels = (uint64_t)1 << 28;
    o->max_memory = (uint64_t)4 << 30;
    o->max_tiles = 1u << 20;  /* at HEAD a tile costs one pointer; its state comes with its data */
    o->max_levels = MAX_LEVELS;
    o->threads = 0;
}

int srsw_decoder_create(const srsw_decode_options *opt, const srsw_allocator *alloc, srsw_decoder **out) {
    if (!out) return SRSW_EINVAL;
    *out = NULL;
    srsw_mem m;
    mem_init(&m, alloc, 0);
    srsw_decoder *d = mem_alloc(&m, sizeof *d);
    if (!d) return SRSW_ENOMEM;
    d->mem = m;
    if (opt) d->opt = *opt; else srsw_decode_options_default(&d->opt);
    if (d->opt.max_levels > MAX_LEVELS) d->opt.max_levels = MAX_LEVELS;
    d->mem.limit = d->opt.max_memory;
    if (alloc) { d->hooks_copy = *alloc; d->alloc_hooks = &d->hooks_copy; }
    d->state = ST_SIG;
    *out = d;
    return SRSW_OK;
}

void srsw_decoder_destroy(srsw_decoder *d) {
    if (!d) return;
    if (d->tiles)
        for (uint32_t t = 0; t < d->ntiles; t++)
            if (d->tiles[t]) { tile_state_free(d->tiles[t], &d->mem); mem_free(&d->mem, d->tiles[t]); }
    mem_free(&d->mem, d->tiles);
    for (size_t i = 0; i < d->nmeta; i++) mem_free(&d->mem, (void *)(uintptr_t)d->meta[i].data);
    mem_free(&d->mem, d->meta);
    mem_free(&d->mem, d->cbuf);
    mem_free(&d->mem, d->lv_table);
    mem_free(&d->mem, d->lv_buf);
    srsw_mem m = d->mem;
    mem_free(&m, d);
}

static int fail(srsw_decoder *d, int err) {
    d->state = ST_FAILED;
    d->err = err;
    return err;
}

/* ---- chunk handlers ------------------------------------------------------- */

static int on_head(srsw_decoder *d, const uint8_t *p, size_t n) {
    if (d->have_head) return SRSW_ECORRUPT;
    int rc = header_parse(&d->h, p, n);
    if (rc) return rc;
    const rsw_header *h = &d->h;
    if ((uint64_t)h->width * h->height > d->opt.max_pixels) return SRSW_ELIMIT;
    if ((uint64_t)h->tiles_x * h->tiles_y > d->opt.max_tiles) return SRSW_ELIMIT;
    if (h->levels > d->opt.max_levels) return SRSW_ELIMIT;
    /* what the coefficients will need, before allocating any of it */
    uint64_t need = 0;
    uint32_t nt = h->tiles_x * h->tiles_y;
    /* tiles have at most four shapes: full, last column, last row, corner */
    uint32_t T = h->tile_size;
    uint32_t cw[2] = {T, h->width - (h->tiles_x - 1) * T}, chh[2] = {T, h->height - (h->tiles_y - 1) * T};
    uint32_t ncol[2] = {h->tiles_x - 1, 1}, nrow[2] = {h->tiles_y - 1, 1};
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 2; k++) {
            uint64_t count = (uint64_t)ncol[i] * nrow[k];
            if (!count) continue;
            uint64_t per = tile_coef_count(cw[i], chh[k], h->levels) * h->nplanes * 4 + sizeof(tile_state) +
                           sizeof(tile_state *);
            if (h->flags & RSW_FLAG_RESIDUAL) per += (uint64_t)cw[i] * chh[k] * h->channels * 4;
            need += count * per;
        }
    if (d->opt.max_memory && need > d->opt.max_memory) return SRSW_ELIMIT;
    d->tiles = mem_alloc_array(&d->mem, nt, sizeof *d->tiles);
    if (!d->tiles) return SRSW_ENOMEM;
    d->ntiles = nt;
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
        d->lv_state = LV_INDEX;
        d->lv_tile = 0; d->lv_fill = 0;
        if (d->next_seg >= d->h.nsegments) return SRSW_ECORRUPT;
        if ((uint64_t)d->clen < 1 + 8 * (uint64_t)d->ntiles) return SRSW_ECORRUPT;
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

/* Tile t's state, created (geometry only; coefficients come with its first
 * segment) when a segment first reaches it. */
static int tile_get(srsw_decoder *d, uint32_t t, tile_state **out) {
    if (!d->tiles[t]) {
        tile_state *ts = mem_alloc(&d->mem, sizeof *ts);
        if (!ts) return SRSW_ENOMEM;
        tile_state_init(ts, &d->h, t, NULL);
        d->tiles[t] = ts;
    }
    *out = d->tiles[t];
    return SRSW_OK;
}

static uint32_t tile_done(const srsw_decoder *d, uint32_t t) {
    return d->tiles[t] ? d->tiles[t]->segs_done : 0;
}

typedef struct levl_job {
    srsw_decoder *d;
    const uint8_t *data;
    size_t *off;
    int *rcs;
    srsw_mem *mems;
} levl_job;

/* Never fails the loop, so that every tile gets its result in rcs[]. */
static int levl_tile(void *arg, uint32_t t, int worker) {
    levl_job *j = arg;
    srsw_decoder *d = j->d;
    uint32_t len = rd32(d->lv_table + 8 * (size_t)t);
    j->rcs[t] = seg_decode(&d->h, d->tiles[t], d->lv_seg, j->data + j->off[t], len, &j->mems[worker]);
    return 0;
}

/* Every tile segment of the current LEVL chunk is in `data`: check the
 * CRCs, allocate what the tiles keep on this thread (the decoder's memory
 * accounting is not shared), then entropy-decode the tiles on the workers.
 * The result does not depend on the number of threads. */
static int levl_parallel(srsw_decoder *d, const uint8_t *data) {
    uint32_t nt = d->ntiles;
    size_t *off = mem_alloc_array(&d->mem, nt, sizeof *off);
    int *rcs = mem_alloc_array(&d->mem, nt, sizeof *rcs);
    if (!off || !rcs) { mem_free(&d->mem, off); mem_free(&d->mem, rcs); return SRSW_ENOMEM; }
    /* As in the sequential path, the tiles before a damaged segment are
     * still decoded and kept. */
    int rc = SRSW_OK, crc_rc = SRSW_OK;
    uint32_t good = nt;
    size_t pos = 0;
    for (uint32_t t = 0; t < nt && !rc; t++) {
        uint32_t len = rd32(d->lv_table + 8 * (size_t)t);
        off[t] = pos;
        if (srsw_crc32(0, data + pos, len) != rd32(d->lv_table + 8 * (size_t)t + 4)) {
            good = t; crc_rc = SRSW_ECRC;
            break;
        }
        pos += len;
        tile_state *ts;
        rc = tile_get(d, t, &ts);
        if (!rc && !ts->plane[0].storage) rc = tile_state_alloc(ts, &d->h, &d->mem);
        if (!rc && d->lv_seg == d->h.levels + 1 && !ts->resid) {
            ts->resid = mem_alloc_array(&d->mem, (size_t)ts->w * ts->h * d->h.channels, sizeof(int32_t));
            if (!ts->resid) rc = SRSW_ENOMEM;
        }
    }
    if (!rc) {
        int nw = srsw_worker_count(d->opt.threads, good);
        srsw_mem mems[SRSW_MAX_THREADS];
        for (int i = 0; i < nw; i++) mem_init(&mems[i], d->alloc_hooks, 0);
        levl_job j = {d, data, off, rcs, mems};
        srsw_parallel_for(nw, good, levl_tile, &j);
        /* keep what the sequential decoder would: the tiles before the
         * first failure (later ones are rolled back) */
        for (uint32_t t = 0; t < good; t++)
            if (rcs[t]) { rc = rcs[t]; good = t; break; }
        for (uint32_t t = good; t < nt; t++)
            if (d->tiles[t] && d->tiles[t]->segs_done > d->lv_seg) d->tiles[t]->segs_done = d->lv_seg;
    }
    mem_free(&d->mem, off);
    mem_free(&d->mem, rcs);
    if (!rc) rc = crc_rc;
    d->lv_tile = good;
    return rc;
}

/* LEVL payload bytes, consumed as they come. */
static int levl_bytes(srsw_decoder *d, const uint8_t *p, size_t n) {
    uint32_t nt = d->ntiles;
    while (n > 0) {
        if (d->lv_state == LV_INDEX) {
            d->lv_seg = p[0];
            if (d->lv_seg != d->next_seg) return SRSW_ECORRUPT;
            p++; n--;
            d->lv_table = mem_alloc_array(&d->mem, nt, 8);
            if (!d->lv_table) return SRSW_ENOMEM;
            d->lv_state = LV_TABLE; d->lv_fill = 0;
        } else if (d->lv_state == LV_TABLE) {
            size_t want = 8 * (size_t)nt - d->lv_fill, k = n < want ? n : want;
            memcpy(d->lv_table + d->lv_fill, p, k);
            d->lv_fill += (uint32_t)k; p += k; n -= k;
            if (d->lv_fill == 8 * nt) {
                uint64_t total = 1 + 8 * (uint64_t)nt;
                for (uint32_t t = 0; t < nt; t++) total += rd32(d->lv_table + 8 * (size_t)t);
                if (total != d->clen) return SRSW_ECORRUPT;
                d->lv_state = LV_DATA; d->lv_tile = 0; d->lv_fill = 0;
                d->lv_buf_len = 0;
            }
        } else {
            if (d->lv_tile >= nt) return SRSW_ECORRUPT;
            if (d->lv_tile == 0 && d->lv_fill == 0 && n >= (size_t)(d->clen - 1 - 8 * (uint64_t)nt)) {
                /* the whole level is in this piece: decode its tiles in parallel */
                int rc = levl_parallel(d, p);
                if (rc) return rc;
                size_t all = d->clen - 1 - 8 * (size_t)nt;
                p += all; n -= all;
                continue;
            }
            uint32_t len = rd32(d->lv_table + 8 * (size_t)d->lv_tile);
            size_t want = len - d->lv_fill, k = n < want ? n : want;
            /* The buffer grows with the bytes that arrive, not with the
             * length the table claims: a short file cannot make the
             * decoder allocate a large segment. */
            if (d->lv_fill + k > d->lv_buf_len) {
                size_t cap = d->lv_buf_len ? 2 * (size_t)d->lv_buf_len : 65536;
                if (cap < d->lv_fill + k) cap = d->lv_fill + k;
                if (cap > len) cap = len;
                uint8_t *nb = mem_alloc(&d->mem, cap);
                if (!nb) return SRSW_ENOMEM;
                if (d->lv_fill) memcpy(nb, d->lv_buf, d->lv_fill);
                mem_free(&d->mem, d->lv_buf);
                d->lv_buf = nb;
                d->lv_buf_len = (uint32_t)cap;
            }
            if (k) memcpy(d->lv_buf + d->lv_fill, p, k);
            d->lv_fill += (uint32_t)k; p += k; n -= k;
            if (d->lv_fill == len) {
                if (srsw_crc32(0, d->lv_buf, len) != rd32(d->lv_table + 8 * (size_t)d->lv_tile + 4))
                    return SRSW_ECRC;
                tile_state *ts;
                int rc = tile_get(d, d->lv_tile, &ts);
                if (!rc) rc = seg_decode(&d->h, ts, d->lv_seg, d->lv_buf, len, &d->mem);
                if (rc) return rc;
                d->lv_tile++; d->lv_fill = 0;   /* the buffer is reused */
            }
        }
    }
    return SRSW_OK;
}

/* Decode the zero-length segments that end a LEVL chunk (they need no
 * bytes, so levl_bytes never sees them). */
static int levl_finish(srsw_decoder *d) {
    while (d->lv_state == LV_DATA && d->lv_tile < d->ntiles &&
           rd32(d->lv_table + 8 * (size_t)d->lv_tile) == 0) {
        int rc = levl_bytes(d, NULL, 0);
        if (rc) return rc;
        uint32_t t = d->lv_tile;
        if (rd32(d->lv_table + 4 + 8 * (size_t)t) != 0) return SRSW_ECRC;
        tile_state *ts;
        rc = tile_get(d, t, &ts);
        if (!rc) rc = seg_decode(&d->h, ts, d->lv_seg, NULL, 0, &d->mem);
        if (rc) return rc;
        d->lv_tile++;
    }
    return SRSW_OK;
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
        if (d->lv_state != LV_DATA || d->lv_tile != d->ntiles) return SRSW_ECORRUPT;
        mem_free(&d->mem, d->lv_table); d->lv_table = NULL;
        mem_free(&d->mem, d->lv_buf); d->lv_buf = NULL; d->lv_buf_len = 0;
        d->next_seg++;
    } else if (chunk_is(d->ctype, "IEND")) {
        if (d->next_seg != d->h.nsegments) return SRSW_ECORRUPT;
        d->complete = 1;
    }
    mem_free(&d->mem, d->cbuf);
    d->cbuf = NULL;
    return rc;
}

int srsw_decoder_feed(srsw_decoder *d, const uint8_t *p, size_t n) {
    if (!d || (!p && n)) return SRSW_EINVAL;
    if (d->state == ST_FAILED) return d->err;
    while (n > 0 && d->state != ST_DONE) {
        int rc = SRSW_OK;
        if (d->state == ST_SIG || d->state == ST_CHDR || d->state == ST_CRC) {
            size_t want = (d->state == ST_CRC ? 4 : 8) - d->small_len, k = n < want ? n : want;
            memcpy(d->small + d->small_len, p, k);
            d->small_len += k; p += k; n -= k;
            if (d->small_len < (d->state == ST_CRC ? 4u : 8u)) break;
            d->small_len = 0;
            if (d->state == ST_SIG) {
                if (memcmp(d->small, rsw_signature, RSW_SIG_LEN)) return fail(d, SRSW_ESIGNATURE);
                d->state = ST_CHDR;
            } else if (d->state == ST_CHDR) {
                rc = chunk_begin(d);
                d->state = ST_BODY;
                if (!rc && d->clen == 0) d->state = ST_CRC;
            } else {
                rc = chunk_end(d);
                d->state = d->complete ? ST_DONE : ST_CHDR;
            }
        } else { /* ST_BODY */
            size_t want = d->clen - d->cpos, k = n < want ? n : want;
            d->crc = srsw_crc32(d->crc, p, k);
            if (chunk_is(d->ctype, "LEVL")) rc = levl_bytes(d, p, k);
            else if (!d->skip) memcpy(d->cbuf + d->cpos, p, k);
            d->cpos += (uint32_t)k; p += k; n -= k;
            if (!rc && chunk_is(d->ctype, "LEVL")) rc = levl_finish(d);
            if (d->cpos == d->clen) d->state = ST_CRC;
        }
        if (rc) return fail(d, rc);
    }
    return SRSW_OK;
}

/* ---- progress and info ------------------------------------------------------- */

static uint32_t segments_complete(const srsw_decoder *d) {
    uint32_t m = d->h.nsegments;
    for (uint32_t t = 0; t < d->ntiles; t++) if (tile_done(d, t) < m) m = tile_done(d, t);
    return m;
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
    for (uint32_t t = 0; t < d->ntiles; t++) if (tile_done(d, t) > done) info->tiles_complete_next++;
    info->complete = d->complete;
    for (uint32_t k = 0; k < 19; k++) info->level_bound[k] = -1;
    for (uint32_t k = 1; k <= h->nbounds && k < 19; k++) info->level_bound[k] = h->bounds[k - 1];
    return SRSW_OK;
}

size_t srsw_decoder_metadata_count(const srsw_decoder *d) { return d ? d->nmeta : 0; }

int srsw_decoder_metadata(const srsw_decoder *d, size_t i, srsw_metadata *out) {
    if (!d || !out || i >= d->nmeta) return SRSW_EINVAL;
    *out = d->meta[i];
    return SRSW_OK;
}

/* ---- rendering --------------------------------------------------------------- */

/* One axis of a region at a level: the tiles it touches and, per tile, the
 * part of the tile's level-K line it covers. */
typedef struct axis_span { uint32_t t0, t1; uint32_t total; } axis_span;

static uint32_t tile_len(uint32_t full, uint32_t T, uint32_t i) {
    uint32_t x0 = i * T;
    return full - x0 < T ? full - x0 : T;
}

/* Level-K part [lo, hi) of tile i covered by the full-size range [a, b). */
static void axis_tile_part(uint32_t full, uint32_t T, uint32_t K, uint32_t a, uint32_t b, uint32_t i,
                           uint32_t *lo, uint32_t *hi) {
    uint32_t m = tile_len(full, T, i), n = tile_axis_len(m, K);
    uint32_t x0 = i * T;
    uint32_t la = a > x0 ? a - x0 : 0, lb = b - x0 < m ? b - x0 : m;
    *lo = (uint32_t)(((uint64_t)la * n) / m);
    *hi = (uint32_t)(((uint64_t)lb * n + m - 1) / m);
    if (*hi <= *lo) *hi = *lo + 1;
    if (*hi > n) { *hi = n; if (*lo >= n) *lo = n - 1; }
}

static int axis_region(uint32_t full, uint32_t T, uint32_t K, uint32_t a, uint32_t len, uint32_t *ra,
                       uint32_t *rb, axis_span *sp) {
    if (len == 0) { a = 0; len = full; }
    if (a >= full) return SRSW_EINVAL;
    uint32_t b = len > full - a ? full : a + len;
    *ra = a; *rb = b;
    sp->t0 = a / T; sp->t1 = (b - 1) / T;
    sp->total = 0;
    for (uint32_t i = sp->t0; i <= sp->t1; i++) {
        uint32_t lo, hi;
        axis_tile_part(full, T, K, a, b, i, &lo, &hi);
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
    int rc = axis_region(d->h.width, d->h.tile_size, level, x, w, &a, &b, &sx);
    if (!rc) rc = axis_region(d->h.height, d->h.tile_size, level, y, h, &a, &b, &sy);
    if (rc) return rc;
    *ow = sx.total; *oh = sy.total;
    return SRSW_OK;
}

typedef struct render_job {
    srsw_decoder *d;
    uint32_t level, ax, bx, ay, by;
    axis_span sx, sy;
    uint32_t *xoff, *yoff;  /* output offset of each touched tile column/row */
    srsw_image *out;
    srsw_mem *mems;
    tf_cache *tcs;
} render_job;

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

static int render_tile(void *arg, uint32_t k, int worker) {
    render_job *j = arg;
    srsw_decoder *d = j->d;
    const rsw_header *h = &d->h;
    uint32_t ncols = j->sx.t1 - j->sx.t0 + 1;
    uint32_t tx = j->sx.t0 + k % ncols, ty = j->sy.t0 + k / ncols;
    const tile_state *ts = d->tiles[ty * h->tiles_x + tx];
    uint32_t x0, x1, y0, y1;
    axis_tile_part(h->width, h->tile_size, j->level, j->ax, j->bx, tx, &x0, &x1);
    axis_tile_part(h->height, h->tile_size, j->level, j->ay, j->by, ty, &y0, &y1);
    uint32_t ox = j->xoff[tx - j->sx.t0], oy = j->yoff[ty - j->sy.t0];
    if (!ts || ts->segs_done == 0) {
        store_empty(j->out, h, x0, x1, y0, y1, ox, oy);
        return SRSW_OK;
    }
    srsw_mem *mem = &j->mems[worker];
    uint32_t tw = tile_axis_len(ts->w, j->level), th = tile_axis_len(ts->h, j->level), C = h->channels;
    int32_t *buf = mem_alloc_array(mem, (size_t)tw * th * C, sizeof *buf);
    if (!buf) return SRSW_ENOMEM;
    int rc = tile_reconstruct(h, ts, &j->tcs[worker], j->level, ts->segs_done, buf, mem);
    if (!rc) store_rows(j->out, buf, tw, x0, x1, y0, y1, ox, oy);
    mem_free(mem, buf);
    return rc;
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
    memset(&j, 0, sizeof j);
    j.d = d; j.level = level; j.out = out;
    axis_region(d->h.width, d->h.tile_size, level, x, w, &j.ax, &j.bx, &j.sx);
    axis_region(d->h.height, d->h.tile_size, level, y, h, &j.ay, &j.by, &j.sy);
    uint32_t ncols = j.sx.t1 - j.sx.t0 + 1, nrows = j.sy.t1 - j.sy.t0 + 1;
    j.xoff = mem_alloc_array(&d->mem, ncols, sizeof *j.xoff);
    j.yoff = mem_alloc_array(&d->mem, nrows, sizeof *j.yoff);
    int nw = srsw_worker_count(d->opt.threads, ncols * nrows);
    srsw_mem mems[SRSW_MAX_THREADS];
    tf_cache tcs[SRSW_MAX_THREADS];
    for (int i = 0; i < nw; i++) { mem_init(&mems[i], d->alloc_hooks, 0); tf_cache_init(&tcs[i], &mems[i]); }
    j.mems = mems; j.tcs = tcs;
    rc = (j.xoff && j.yoff) ? SRSW_OK : SRSW_ENOMEM;
    if (!rc) {
        uint32_t acc = 0, lo, hi;
        for (uint32_t i = 0; i < ncols; i++) {
            j.xoff[i] = acc;
            axis_tile_part(d->h.width, d->h.tile_size, level, j.ax, j.bx, j.sx.t0 + i, &lo, &hi);
            acc += hi - lo;
        }
        acc = 0;
        for (uint32_t i = 0; i < nrows; i++) {
            j.yoff[i] = acc;
            axis_tile_part(d->h.height, d->h.tile_size, level, j.ay, j.by, j.sy.t0 + i, &lo, &hi);
            acc += hi - lo;
        }
        rc = srsw_parallel_for(nw, ncols * nrows, render_tile, &j);
    }
    for (int i = 0; i < nw; i++) tf_cache_free(&tcs[i]);
    mem_free(&d->mem, j.xoff); mem_free(&d->mem, j.yoff);
    return rc;
}

/* ---- one shot ------------------------------------------------------------------ */

int srsw_decode(const uint8_t *data, size_t size, const srsw_decode_options *opt,
                const srsw_allocator *alloc, int allow_truncated, srsw_image *img) {
    if (!img || (!data && size)) return SRSW_EINVAL;
    memset(img, 0, sizeof *img);
    srsw_decoder *d;
    int rc = srsw_decoder_create(opt, alloc, &d);
    if (rc) return rc;
    rc = srsw_decoder_feed(d, data, size);
    int truncated = !rc && !d->complete;
    if (!rc && !d->have_head) rc = SRSW_ETRUNCATED;
    if (!rc && truncated && !allow_truncated) rc = SRSW_ETRUNCATED;
    uint32_t w = 0, h = 0;
    if (!rc) rc = srsw_decoder_render_size(d, 0, 0, 0, 0, 0, &w, &h);
    if (!rc) {
        img->width = w; img->height = h;
        img->channels = d->h.channels; img->bit_depth = d->h.bit_depth;
        img->stride = srsw_image_row_bytes(w, img->channels, img->bit_depth);
        size_t bytes;
        if (!size_mul(img->stride, h, &bytes)) rc = SRSW_ELIMIT;
        else {
            img->pixels = alloc && alloc->alloc ? alloc->alloc(alloc->opaque, bytes) : malloc(bytes);
            if (!img->pixels) rc = SRSW_ENOMEM;
        }
        if (!rc) rc = srsw_decoder_render(d, 0, 0, 0, 0, 0, img);
        if (rc) { srsw_free(alloc, img->pixels); img->pixels = NULL; }
    }
    srsw_decoder_destroy(d);
    if (!rc && truncated) return SRSW_ETRUNCATED;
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
