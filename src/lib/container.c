/* container.c - signature, chunk framing, HEAD and metadata chunks. */
#include <stdlib.h>
#include <zlib.h>
#include "container.h"

/* Like PNG's: a high-bit byte catches 7-bit transfers, CR LF and LF catch
 * line-ending conversion, ^Z stops DOS type. */
const uint8_t rsw_signature[RSW_SIG_LEN] = {0x8B, 'R', 'S', 'W', 0x0D, 0x0A, 0x1A, 0x0A};

void obuf_init(obuf *b, const srsw_allocator *alloc) { memset(b, 0, sizeof *b); b->alloc = alloc; }

static void *raw_alloc(const srsw_allocator *a, size_t n) {
    return (a && a->alloc) ? a->alloc(a->opaque, n) : malloc(n);
}

int obuf_reserve(obuf *b, size_t cap) {
    if (b->failed) return SRSW_ENOMEM;
    if (cap <= b->cap) return SRSW_OK;
    uint8_t *np = raw_alloc(b->alloc, cap);
    if (!np) { b->failed = 1; return SRSW_ENOMEM; }
    if (b->len) memcpy(np, b->p, b->len);
    srsw_free(b->alloc, b->p);
    b->p = np; b->cap = cap;
    return SRSW_OK;
}

int obuf_put(obuf *b, const void *data, size_t n) {
    if (b->failed) return SRSW_ENOMEM;
    if (n > SIZE_MAX - b->len) { b->failed = 1; return SRSW_ENOMEM; }
    if (b->len + n > b->cap) {
        size_t cap = b->cap ? b->cap : 65536;
        while (cap < b->len + n) { if (cap > SIZE_MAX / 2) { b->failed = 1; return SRSW_ENOMEM; } cap *= 2; }
        uint8_t *np = raw_alloc(b->alloc, cap);
        if (!np) { b->failed = 1; return SRSW_ENOMEM; }
        if (b->len) memcpy(np, b->p, b->len);
        srsw_free(b->alloc, b->p);
        b->p = np; b->cap = cap;
    }
    if (n) memcpy(b->p + b->len, data, n);
    b->len += n;
    return SRSW_OK;
}

int obuf_chunk(obuf *b, const char type[4], const uint8_t *data, size_t n) {
    if (n > RSW_MAX_CHUNK) return SRSW_ELIMIT;
    uint8_t hdr[8], crc[4];
    wr32(hdr, (uint32_t)n);
    memcpy(hdr + 4, type, 4);
    uint32_t c = srsw_crc32(0, hdr + 4, 4);
    c = srsw_crc32(c, data, n);
    wr32(crc, c);
    obuf_put(b, hdr, 8);
    obuf_put(b, data, n);
    return obuf_put(b, crc, 4);
}

void obuf_release(obuf *b) { srsw_free(b->alloc, b->p); memset(b, 0, sizeof *b); }

/* ---- HEAD ----------------------------------------------------------------- */

/* Fixed part of HEAD: 28 bytes in version 1, 32 from version 2 (stream id). */
static size_t head_fixed(uint32_t version) { return version >= 2 ? 32 : 28; }

size_t header_size(const rsw_header *h) {
    return head_fixed(h->version) + (size_t)h->channels * (3 * h->levels + 1) * 2 + 1 + 4 * (size_t)h->nbounds;
}

void levl_header_write(const rsw_header *h, uint32_t seg, uint8_t *out) {
    out[0] = (uint8_t)seg;
    if (header_has_stream_id(h)) wr32(out + 1, h->stream_id);
}

int levl_header_check(const rsw_header *h, const uint8_t *p, uint32_t seg) {
    if (p[0] != seg) return SRSW_ECORRUPT;
    if (header_has_stream_id(h) && rd32(p + 1) != h->stream_id) return SRSW_ECORRUPT;
    return SRSW_OK;
}

void header_write(const rsw_header *h, uint8_t *o) {
    o[0] = (uint8_t)h->version;
    wr32(o + 1, h->width); wr32(o + 5, h->height);
    o[9] = (uint8_t)h->channels; o[10] = (uint8_t)h->bit_depth; o[11] = (uint8_t)h->colour;
    o[12] = (uint8_t)h->filter; o[13] = (uint8_t)h->coords;
    wr32(o + 14, h->tile_size);
    o[18] = (uint8_t)h->levels; o[19] = (uint8_t)h->quality;
    o[20] = (uint8_t)(int8_t)h->rho; o[21] = (uint8_t)h->flags;
    wr32(o + 22, (uint32_t)h->max_error);
    o[HEAD_KIND_OFFSET] = (uint8_t)h->kind;   /* 0 in version 1 */
    o[HEAD_REVISION_OFFSET] = head_revision(h->version);
    if (h->version >= 2) wr32(o + 28, h->stream_id);
    uint8_t *p = o + head_fixed(h->version);
    for (uint32_t c = 0; c < h->channels; c++) {
        for (uint32_t l = 1; l <= h->levels; l++)
            for (int b = 0; b < 3; b++) { wr16(p, h->steps[c].detail[l][b]); p += 2; }
        wr16(p, h->steps[c].ll); p += 2;
    }
    *p++ = (uint8_t)h->nbounds;
    for (uint32_t i = 0; i < h->nbounds; i++) { wr32(p, (uint32_t)h->bounds[i]); p += 4; }
}

int header_finish(rsw_header *h) {
    if (h->version < RSW_OLDEST_VERSION || h->version > SRSW_FORMAT_VERSION) return SRSW_EVERSION;
    if (h->width == 0 || h->height == 0 || h->width > SRSW_MAX_DIMENSION || h->height > SRSW_MAX_DIMENSION) return SRSW_ECORRUPT;
    if (h->channels < 1 || h->channels > 4) return SRSW_ECORRUPT;
    if (h->bit_depth < 1 || h->bit_depth > 16) return SRSW_ECORRUPT;
    if (h->colour > 1 || (h->colour == 1 && h->channels < 3)) return SRSW_ECORRUPT;
    if (h->filter < RSW_FILTER_CUBIC_BSPLINE || h->filter > RSW_FILTER_FABER ||
        (h->version < 2 && h->filter != RSW_FILTER_CUBIC_BSPLINE))
        return SRSW_EUNSUPPORTED;
    if (h->coords > 1) return SRSW_ECORRUPT;
    if (h->tile_size < SRSW_MIN_TILE || h->tile_size > SRSW_MAX_TILE) return SRSW_ECORRUPT;
    if (h->levels > MAX_LEVELS) return SRSW_ECORRUPT;
    if (h->quality > 100) return SRSW_ECORRUPT;
    if (h->flags & ~RSW_FLAG_RESIDUAL) return SRSW_ECORRUPT;
    if ((h->flags & RSW_FLAG_RESIDUAL) ? h->max_error < 0 : h->max_error != -1) return SRSW_ECORRUPT;
    if (h->max_error > SRSW_MAX_ERROR) return SRSW_ECORRUPT;
    h->nsegments = h->levels + 1 + ((h->flags & RSW_FLAG_RESIDUAL) ? 1 : 0);
    if (h->nbounds != 0 && h->nbounds != h->nsegments) return SRSW_ECORRUPT;
    for (uint32_t i = 0; i < h->nbounds; i++)
        if (h->bounds[i] < 0 || h->bounds[i] > SRSW_MAX_ERROR) return SRSW_ECORRUPT;
    for (uint32_t c = 0; c < h->channels; c++) {
        for (uint32_t l = 1; l <= h->levels; l++)
            for (int b = 0; b < 3; b++) if (!q_code_valid(h->steps[c].detail[l][b])) return SRSW_ECORRUPT;
        if (!q_code_valid(h->steps[c].ll)) return SRSW_ECORRUPT;
    }
    h->nplanes = h->channels;
    h->tiles_x = (h->width + h->tile_size - 1) / h->tile_size;
    h->tiles_y = (h->height + h->tile_size - 1) / h->tile_size;
    h->nsegments = h->levels + 1 + ((h->flags & RSW_FLAG_RESIDUAL) ? 1 : 0);
    return SRSW_OK;
}

int header_kind(const uint8_t *o, size_t n) {
    if (n < 1) return SRSW_ECORRUPT;
    if (o[0] < RSW_OLDEST_VERSION || o[0] > SRSW_FORMAT_VERSION) return SRSW_EVERSION;
    if (n < head_fixed(o[0]) + 1) return SRSW_ECORRUPT;
    if (o[HEAD_REVISION_OFFSET] != head_revision(o[0]))
        return o[0] >= 2 && o[HEAD_REVISION_OFFSET] < RSW_V2_REVISION ? SRSW_EVERSION : SRSW_ECORRUPT;
    uint8_t kind = o[HEAD_KIND_OFFSET];
    if (o[0] < 2 ? kind != 0 : kind > SRSW_KIND_CURVE) return SRSW_ECORRUPT;
    return kind;
}

int header_parse(rsw_header *h, const uint8_t *o, size_t n) {
    memset(h, 0, sizeof *h);
    if (n < 1) return SRSW_ECORRUPT;
    h->version = o[0];
    if (h->version < RSW_OLDEST_VERSION || h->version > SRSW_FORMAT_VERSION) return SRSW_EVERSION;
    const size_t fixed = head_fixed(h->version);
    if (n < fixed + 1) return SRSW_ECORRUPT;
    h->width = rd32(o + 1); h->height = rd32(o + 5);
    h->channels = o[9]; h->bit_depth = o[10]; h->colour = o[11];
    h->filter = o[12]; h->coords = o[13];
    h->tile_size = rd32(o + 14);
    h->levels = o[18]; h->quality = o[19];
    h->rho = (int8_t)o[20]; h->flags = o[21];
    h->max_error = (int32_t)rd32(o + 22);
    int kind = header_kind(o, n);
    if (kind < 0) return kind;
    h->kind = (uint32_t)kind;
    if (kind != SRSW_KIND_IMAGE) return SRSW_EUNSUPPORTED;   /* signal_format.c reads it */
    if (h->version >= 2) h->stream_id = rd32(o + 28);
    if (h->channels < 1 || h->channels > 4 || h->levels > MAX_LEVELS) return SRSW_ECORRUPT;
    size_t need = fixed + (size_t)h->channels * (3 * h->levels + 1) * 2 + 1;
    if (n < need) return SRSW_ECORRUPT;
    const uint8_t *p = o + fixed;
    for (uint32_t c = 0; c < h->channels; c++) {
        for (uint32_t l = 1; l <= h->levels; l++)
            for (int b = 0; b < 3; b++) { h->steps[c].detail[l][b] = rd16(p); p += 2; }
        h->steps[c].ll = rd16(p); p += 2;
    }
    h->nbounds = *p++;
    if (h->nbounds > MAX_LEVELS + 2 || n != need + 4 * (size_t)h->nbounds) return SRSW_ECORRUPT;
    for (uint32_t i = 0; i < h->nbounds; i++) { h->bounds[i] = (int32_t)rd32(p); p += 4; }
    return header_finish(h);
}

/* ---- metadata --------------------------------------------------------------- */

int meta_chunk_write(obuf *b, const srsw_metadata *m, srsw_mem *mem) {
    size_t nl = strnlen(m->name, sizeof m->name - 1);
    if (!m->data && m->size) return SRSW_EINVAL;
    if (m->size > 0x3FFFFFFF) return SRSW_ELIMIT;
    uLong bound = compressBound((uLong)m->size);
    uint8_t *buf = mem_alloc(mem, 2 + nl + bound);
    if (!buf) return SRSW_ENOMEM;
    buf[0] = (uint8_t)m->kind; buf[1] = (uint8_t)nl;
    memcpy(buf + 2, m->name, nl);
    uLongf clen = bound;
    if (compress2(buf + 2 + nl, &clen, m->data ? m->data : (const uint8_t *)"", (uLong)m->size, 9) != Z_OK) {
        mem_free(mem, buf);
        return SRSW_ENOMEM;
    }
    int rc = obuf_chunk(b, "meta", buf, 2 + nl + clen);
    mem_free(mem, buf);
    return rc;
}

int meta_chunk_parse(const uint8_t *p, size_t n, srsw_metadata *m, srsw_mem *mem, uint64_t max_size) {
    memset(m, 0, sizeof *m);
    if (n < 2 || (size_t)p[1] + 2 > n || p[1] >= sizeof m->name) return SRSW_ECORRUPT;
    m->kind = p[0];
    memcpy(m->name, p + 2, p[1]);
    m->name[p[1]] = 0;
    const uint8_t *z = p + 2 + p[1];
    size_t zn = n - 2 - p[1];
    /* inflate in steps, checking the limit before each growth */
    z_stream s;
    memset(&s, 0, sizeof s);
    if (inflateInit(&s) != Z_OK) return SRSW_ENOMEM;
    size_t cap = 4096, len = 0;
    uint8_t *out = mem_alloc(mem, cap);
    int rc = out ? SRSW_OK : SRSW_ENOMEM;
    s.next_in = (Bytef *)(uintptr_t)z;
    s.avail_in = (uInt)zn;
    while (rc == SRSW_OK) {
        if (len == cap) {
            if (cap * 2 > max_size) { rc = SRSW_ELIMIT; break; }
            uint8_t *no = mem_alloc(mem, cap * 2);
            if (!no) { rc = SRSW_ENOMEM; break; }
            memcpy(no, out, len); mem_free(mem, out); out = no; cap *= 2;
        }
        s.next_out = out + len;
        s.avail_out = (uInt)(cap - len);
        int zr = inflate(&s, Z_NO_FLUSH);
        len = cap - s.avail_out;
        if (zr == Z_STREAM_END) break;
        if (zr != Z_OK) { rc = SRSW_ECORRUPT; break; }
        if (s.avail_in == 0 && s.avail_out != 0) { rc = SRSW_ECORRUPT; break; }
    }
    inflateEnd(&s);
    if (rc != SRSW_OK) { mem_free(mem, out); return rc; }
    m->data = out; m->size = len;
    return SRSW_OK;
}
