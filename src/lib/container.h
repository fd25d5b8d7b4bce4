/* container.h - the .rsw byte layout: signature, chunks with length and
 * CRC-32, the HEAD chunk, metadata chunks.  No pixels here.
 *
 *   file   = signature chunk*
 *   chunk  = length:u32be type:4 data[length] crc:u32be   (crc over type+data)
 *   type   : first letter upper case = critical (an unknown one is an
 *            error), lower case = ancillary (an unknown one is skipped). */
#ifndef SRSW_CONTAINER_H
#define SRSW_CONTAINER_H

#include "common.h"
#include "tile.h"

#define RSW_SIG_LEN 8
extern const uint8_t rsw_signature[RSW_SIG_LEN];
#define RSW_MAX_CHUNK 0x7FFFFFFFu
#define RSW_FILTER_CUBIC_BSPLINE 1
/* format version 2: the open Chaikin and Faber rules (= SD_CHAIKIN, SD_FABER) */
#define RSW_FILTER_CHAIKIN 2
#define RSW_FILTER_FABER 3

static inline uint32_t rd32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }
static inline uint16_t rd16(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }
static inline void wr32(uint8_t *p, uint32_t v) { p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v; }
static inline void wr16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)(v >> 8); p[1] = (uint8_t)v; }
static inline int chunk_is(const uint8_t *type, const char *name) { return memcmp(type, name, 4) == 0; }
static inline int chunk_critical(const uint8_t *type) { return type[0] >= 'A' && type[0] <= 'Z'; }
static inline int chunk_type_valid(const uint8_t *t) {
    for (int i = 0; i < 4; i++) {
        uint8_t c = t[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == ' ')) return 0;
    }
    return 1;
}

/* Growing output buffer; allocated with the caller's hooks directly so the
 * result can be handed out and freed with srsw_free(). */
typedef struct obuf {
    uint8_t *p;
    size_t len, cap;
    const srsw_allocator *alloc;
    int failed;
} obuf;
void obuf_init(obuf *b, const srsw_allocator *alloc);
int obuf_put(obuf *b, const void *data, size_t n);
/* Room for `cap` bytes in all, allocated exactly (no doubling): for a
 * buffer whose final size is known, such as a coded tile segment. */
int obuf_reserve(obuf *b, size_t cap);
int obuf_chunk(obuf *b, const char type[4], const uint8_t *data, size_t n);
void obuf_release(obuf *b);

/* The HEAD chunk. */
typedef struct rsw_header {
    uint32_t version, width, height, channels, bit_depth;
    uint32_t colour;        /* 0 none, 1 YCoCg-R */
    uint32_t filter, coords, tile_size, levels, quality;
    int rho;                /* reconstruction offset, 1/64 of a step */
    uint32_t flags;         /* bit 0: residual segment present */
    int32_t max_error;      /* certified bound, -1 none */
    plane_steps steps[MAX_PLANES];
    uint32_t nbounds;       /* 0 or nsegments */
    uint32_t stream_id;     /* version >= 2: CRC-32 of every tile segment's CRC, in file order */
    uint32_t kind;          /* version >= 2, HEAD byte 26: SRSW_KIND_* (0 image) */
    int32_t bounds[MAX_LEVELS + 2];
    /* derived, not stored */
    uint32_t nplanes, tiles_x, tiles_y, nsegments;
} rsw_header;

#define RSW_FLAG_RESIDUAL 1u

#define HEADER_MAX_BYTES 512
/* Oldest format version this library still reads. */
#define RSW_OLDEST_VERSION 1
size_t header_size(const rsw_header *h);
void header_write(const rsw_header *h, uint8_t *out);
/* Offset of HEAD's kind byte (version 2; reserved, 0, in version 1). */
#define HEAD_KIND_OFFSET 26
/* Offset of HEAD's revision byte: 0 in version 1; in version 2 the
 * revision of its band coder, RSW_V2_REVISION.  Revision 0 was the
 * provisional coder of libsrsw 2.0.0 (no counted adaptation, no first
 * positions), revision 1 that of libsrsw 2.1.0 (residuals not
 * predicted), revision 2 that of libsrsw 2.2 to 2.4 (estimates towards 0
 * and 65535 with a clamped mean, no row decisions), which this library
 * does not decode: such files are SRSW_EVERSION rather than wrong pixels. */
#define HEAD_REVISION_OFFSET 27
#define RSW_V2_REVISION 3
static inline uint8_t head_revision(uint32_t version) { return version >= 2 ? RSW_V2_REVISION : 0; }
/* The SRSW_KIND_* of a HEAD payload, or SRSW_ECORRUPT / SRSW_EVERSION. */
int header_kind(const uint8_t *p, size_t n);
/* Parse and validate a HEAD payload; fills derived fields.  A signal or
 * curve HEAD (kind != 0) is SRSW_EUNSUPPORTED here, with h->kind set. */
int header_parse(rsw_header *h, const uint8_t *p, size_t n);
/* Derived fields and consistency checks shared by writer and parser. */
int header_finish(rsw_header *h);

static inline void tile_rect(const rsw_header *h, uint32_t t, uint32_t *x0, uint32_t *y0,
                             uint32_t *w, uint32_t *ht) {
    uint32_t tx = t % h->tiles_x, ty = t / h->tiles_x;
    *x0 = tx * h->tile_size; *y0 = ty * h->tile_size;
    *w = h->width - *x0 < h->tile_size ? h->width - *x0 : h->tile_size;
    *ht = h->height - *y0 < h->tile_size ? h->height - *y0 : h->tile_size;
}

/* The widths ws[] and heights hs[] of the tiles: the nominal one and the
 * last column's / row's (at most four shapes; a worker sized for each can
 * take any tile). */
static inline void header_tile_shapes(const rsw_header *h, uint32_t ws[2], uint32_t hs[2]) {
    uint32_t T = h->tile_size;
    ws[0] = h->width < T ? h->width : T;
    ws[1] = h->width - (h->tiles_x - 1) * T;
    hs[0] = h->height < T ? h->height : T;
    hs[1] = h->height - (h->tiles_y - 1) * T;
}

/* The decoder's clamp of transform values (transform.h). */
static inline int32_t header_vmax(const rsw_header *h) {
    return h->version >= 2 && h->bit_depth <= 12 ? TF_VMAX32 : TF_VMAX;
}

/* The start of a LEVL payload: the segment index, and from version 2 on
 * the header's stream id, which binds the chunk to its HEAD. */
static inline int header_has_stream_id(const rsw_header *h) { return h->version >= 2; }
static inline uint32_t levl_header_size(const rsw_header *h) { return header_has_stream_id(h) ? 5 : 1; }
void levl_header_write(const rsw_header *h, uint32_t seg, uint8_t *out);
/* SRSW_ECORRUPT unless p holds segment `seg` of this header's stream. */
int levl_header_check(const rsw_header *h, const uint8_t *p, uint32_t seg);

/* Metadata chunk 'meta': kind:u8 namelen:u8 name zlib(payload). */
int meta_chunk_write(obuf *b, const srsw_metadata *m, srsw_mem *mem);
/* Parses into *m with data allocated from mem (caller frees m->data). */
int meta_chunk_parse(const uint8_t *p, size_t n, srsw_metadata *m, srsw_mem *mem,
                     uint64_t max_size);

#endif
