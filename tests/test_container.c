/* test_container.c - the .rsw byte layout (container.c): HEAD round trip
 * and every validation error of header_parse, chunk framing and CRC-32,
 * metadata chunks, srsw_list_chunks on a real file, srsw_strerror; the
 * HEAD filter byte by version (Chaikin and Faber from version 2 on), in
 * headers and in patched files. */
#include "test_util.h"
#include <zlib.h>
#include "container.h"

static srsw_mem g_mem;
static int setup(void **state) { (void)state; mem_init(&g_mem, NULL, 0); return 0; }

/* Offsets in the HEAD payload (see header_write). */
enum { H_VERSION = 0, H_WIDTH = 1, H_HEIGHT = 5, H_CHANNELS = 9, H_DEPTH = 10, H_COLOUR = 11,
       H_FILTER = 12, H_COORDS = 13, H_TILE = 14, H_LEVELS = 18, H_QUALITY = 19, H_RHO = 20,
       H_FLAGS = 21, H_MAXERR = 22, H_RES0 = 26, H_REVISION = 27, H_STREAM = 28, H_STEPS = 32 };

static rsw_header sample_header(int bounded) {
    rsw_header h;
    memset(&h, 0, sizeof h);
    h.version = SRSW_FORMAT_VERSION;
    h.width = 1000; h.height = 77;
    h.channels = 4; h.bit_depth = 12;
    h.colour = 1;
    h.filter = RSW_FILTER_CUBIC_BSPLINE;
    h.coords = 1;
    h.tile_size = 256;
    h.levels = 5;
    h.quality = bounded ? 0 : 80;
    h.rho = -3;
    h.flags = bounded ? RSW_FLAG_RESIDUAL : 0;
    h.max_error = bounded ? 2 : -1;
    for (uint32_t c = 0; c < h.channels; c++) {
        for (uint32_t l = 1; l <= h.levels; l++)
            for (int o = 0; o < 3; o++) h.steps[c].detail[l][o] = (uint16_t)(1000 * c + 100 * l + o);
        h.steps[c].ll = (uint16_t)(0xF7FF - c); /* near the largest valid code */
    }
    h.nbounds = bounded ? h.levels + 2 : 0;
    for (uint32_t i = 0; i < h.nbounds; i++) h.bounds[i] = (int32_t)(100 - 10 * i);
    assert_int_equal(header_finish(&h), SRSW_OK);
    return h;
}

static void assert_headers_equal(const rsw_header *a, const rsw_header *b) {
    assert_int_equal(a->version, b->version);
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(a->channels, b->channels);
    assert_int_equal(a->bit_depth, b->bit_depth);
    assert_int_equal(a->colour, b->colour);
    assert_int_equal(a->filter, b->filter);
    assert_int_equal(a->coords, b->coords);
    assert_int_equal(a->tile_size, b->tile_size);
    assert_int_equal(a->levels, b->levels);
    assert_int_equal(a->quality, b->quality);
    assert_int_equal(a->rho, b->rho);
    assert_int_equal(a->flags, b->flags);
    assert_int_equal(a->max_error, b->max_error);
    for (uint32_t c = 0; c < a->channels; c++) {
        for (uint32_t l = 1; l <= a->levels; l++)
            for (int o = 0; o < 3; o++) assert_int_equal(a->steps[c].detail[l][o], b->steps[c].detail[l][o]);
        assert_int_equal(a->steps[c].ll, b->steps[c].ll);
    }
    assert_int_equal(a->nbounds, b->nbounds);
    for (uint32_t i = 0; i < a->nbounds; i++) assert_int_equal(a->bounds[i], b->bounds[i]);
    assert_int_equal(a->nplanes, b->nplanes);
    assert_int_equal(a->tiles_x, b->tiles_x);
    assert_int_equal(a->tiles_y, b->tiles_y);
    assert_int_equal(a->nsegments, b->nsegments);
}

static void test_header_roundtrip(void **state) {
    (void)state;
    for (int bounded = 0; bounded < 2; bounded++) {
        rsw_header h = sample_header(bounded);
        assert_int_equal(h.tiles_x, 4);
        assert_int_equal(h.tiles_y, 1);
        assert_int_equal(h.nplanes, 4);
        assert_int_equal(h.nsegments, h.levels + 1 + (uint32_t)bounded);
        uint8_t buf[HEADER_MAX_BYTES + 16];
        size_t n = header_size(&h);
        assert_true(n <= HEADER_MAX_BYTES);
        memset(buf, 0xEE, sizeof buf);
        header_write(&h, buf);
        assert_int_equal(buf[n], 0xEE); /* writes exactly header_size bytes */
        rsw_header p;
        assert_int_equal(header_parse(&p, buf, n), SRSW_OK);
        assert_headers_equal(&h, &p);
    }
    /* the largest header fits in HEADER_MAX_BYTES */
    rsw_header h = sample_header(1);
    h.levels = MAX_LEVELS;
    h.nbounds = h.levels + 2;
    assert_int_equal(header_finish(&h), SRSW_OK);
    assert_true(header_size(&h) <= HEADER_MAX_BYTES);
    uint8_t buf[HEADER_MAX_BYTES];
    header_write(&h, buf);
    rsw_header p;
    assert_int_equal(header_parse(&p, buf, header_size(&h)), SRSW_OK);
    assert_headers_equal(&h, &p);
    /* extremes of the fields */
    h = sample_header(0);
    h.width = 65535; h.height = 1; h.channels = 1; h.colour = 0; h.bit_depth = 1; h.tile_size = 16;
    h.levels = 0; h.rho = 127; h.quality = 100; h.coords = 0;
    assert_int_equal(header_finish(&h), SRSW_OK);
    header_write(&h, buf);
    assert_int_equal(header_parse(&p, buf, header_size(&h)), SRSW_OK);
    assert_headers_equal(&h, &p);
    assert_int_equal(p.tiles_x, 4096);
}

/* Parse a patched copy of a valid payload. */
static int parse_patched(const rsw_header *h, size_t off, const uint8_t *bytes, size_t nb, long dlen) {
    uint8_t buf[HEADER_MAX_BYTES + 16];
    memset(buf, 0, sizeof buf);
    header_write(h, buf);
    if (nb) memcpy(buf + off, bytes, nb);
    rsw_header p;
    return header_parse(&p, buf, (size_t)((long)header_size(h) + dlen));
}

static int parse_u8(const rsw_header *h, size_t off, uint8_t v) { return parse_patched(h, off, &v, 1, 0); }
static int parse_u32(const rsw_header *h, size_t off, uint32_t v) {
    uint8_t b[4];
    wr32(b, v);
    return parse_patched(h, off, b, 4, 0);
}

static void test_header_errors(void **state) {
    (void)state;
    rsw_header h = sample_header(0), hb = sample_header(1);
    assert_int_equal(parse_u8(&h, H_VERSION, SRSW_FORMAT_VERSION), SRSW_OK);
    /* version */
    assert_int_equal(parse_u8(&h, H_VERSION, SRSW_FORMAT_VERSION + 1), SRSW_EVERSION);
    assert_int_equal(parse_u8(&h, H_VERSION, 0), SRSW_EVERSION);
    assert_int_equal(parse_u8(&h, H_VERSION, 255), SRSW_EVERSION);
    /* dimensions */
    assert_int_equal(parse_u32(&h, H_WIDTH, 0), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_HEIGHT, 0), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_WIDTH, 65536), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_HEIGHT, 0xFFFFFFFFu), SRSW_ECORRUPT);
    /* channels 0 and 5 */
    assert_int_equal(parse_u8(&h, H_CHANNELS, 0), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_CHANNELS, 5), SRSW_ECORRUPT);
    /* depth 0 and 17 */
    assert_int_equal(parse_u8(&h, H_DEPTH, 0), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_DEPTH, 17), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_DEPTH, 16), SRSW_OK);
    assert_int_equal(parse_u8(&h, H_DEPTH, 1), SRSW_OK);
    /* colour transform: unknown, or with fewer than 3 channels */
    assert_int_equal(parse_u8(&h, H_COLOUR, 2), SRSW_ECORRUPT);
    {
        rsw_header g = sample_header(0);
        g.channels = 2; g.colour = 0;
        assert_int_equal(header_finish(&g), SRSW_OK);
        assert_int_equal(parse_u8(&g, H_COLOUR, 0), SRSW_OK);
        assert_int_equal(parse_u8(&g, H_COLOUR, 1), SRSW_ECORRUPT);
        g.channels = 1;
        assert_int_equal(header_finish(&g), SRSW_OK);
        assert_int_equal(parse_u8(&g, H_COLOUR, 1), SRSW_ECORRUPT);
        g.channels = 3;
        assert_int_equal(header_finish(&g), SRSW_OK);
        assert_int_equal(parse_u8(&g, H_COLOUR, 1), SRSW_OK);
    }
    /* filter: an unknown one is a feature we do not have */
    assert_int_equal(parse_u8(&h, H_FILTER, 0), SRSW_EUNSUPPORTED);
    assert_int_equal(parse_u8(&h, H_FILTER, 2), SRSW_OK);   /* Chaikin, 3 Faber (version 2) */
    assert_int_equal(parse_u8(&h, H_FILTER, 3), SRSW_OK);
    assert_int_equal(parse_u8(&h, H_FILTER, 4), SRSW_EUNSUPPORTED);   /* DLG: closed only */
    assert_int_equal(parse_u8(&h, H_COORDS, 2), SRSW_ECORRUPT);
    /* tile size 16..65535 */
    assert_int_equal(parse_u32(&h, H_TILE, 15), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_TILE, 0), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_TILE, 16), SRSW_OK);
    assert_int_equal(parse_u32(&h, H_TILE, 65536), SRSW_ECORRUPT);
    /* levels > 16 */
    assert_int_equal(parse_u8(&h, H_LEVELS, MAX_LEVELS + 1), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_LEVELS, 255), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_QUALITY, 101), SRSW_ECORRUPT);
    /* flags: unknown bits; residual flag and max_error must agree */
    assert_int_equal(parse_u8(&h, H_FLAGS, 2), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_FLAGS, 0x80), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&h, H_MAXERR, 0), SRSW_ECORRUPT);   /* bound without residual */
    assert_int_equal(parse_u32(&hb, H_MAXERR, 0xFFFFFFFFu), SRSW_ECORRUPT); /* residual without bound */
    assert_int_equal(parse_u32(&hb, H_MAXERR, 65536), SRSW_ECORRUPT);
    assert_int_equal(parse_u32(&hb, H_MAXERR, 65535), SRSW_OK);
    /* byte 26: the kind in version 2 (1 signal, 2 curve: not an image,
     * header_parse refuses them; 3.. corrupt); byte 27 the band coder's
     * revision: 3; 0, 1 and 2 (libsrsw 2.0.0's provisional coder, 2.1.0's
     * unpredicted residuals, 2.2-2.4's estimator without row decisions)
     * are versions this library does not read, anything else corrupt */
    assert_int_equal(parse_u8(&h, H_RES0, 1), SRSW_EUNSUPPORTED);
    assert_int_equal(parse_u8(&h, H_RES0, 2), SRSW_EUNSUPPORTED);
    assert_int_equal(parse_u8(&h, H_RES0, 3), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_REVISION, 0x80), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_REVISION, 4), SRSW_ECORRUPT);
    assert_int_equal(parse_u8(&h, H_REVISION, 0), SRSW_EVERSION);
    assert_int_equal(parse_u8(&h, H_REVISION, 1), SRSW_EVERSION);
    assert_int_equal(parse_u8(&h, H_REVISION, 2), SRSW_EVERSION);
    assert_int_equal(parse_u8(&h, H_REVISION, 3), SRSW_OK);
    /* step codes with an exponent above Q_MAX_EXP, in the first detail
     * step, and in the LL step of the last channel */
    uint8_t bad[2];
    wr16(bad, (Q_MAX_EXP + 1) << 11);
    assert_int_equal(parse_patched(&h, H_STEPS, bad, 2, 0), SRSW_ECORRUPT);
    size_t last_ll = H_STEPS + (size_t)h.channels * (3 * h.levels + 1) * 2 - 2;
    assert_int_equal(parse_patched(&h, last_ll, bad, 2, 0), SRSW_ECORRUPT);
    wr16(bad, 0xFFFF);
    assert_int_equal(parse_patched(&h, last_ll, bad, 2, 0), SRSW_ECORRUPT);
    wr16(bad, (Q_MAX_EXP << 11) | 2047);
    assert_int_equal(parse_patched(&h, last_ll, bad, 2, 0), SRSW_OK);
    /* wrong lengths */
    assert_int_equal(parse_patched(&h, 0, NULL, 0, -1), SRSW_ECORRUPT);
    assert_int_equal(parse_patched(&h, 0, NULL, 0, +1), SRSW_ECORRUPT);
    assert_int_equal(parse_patched(&hb, 0, NULL, 0, -4), SRSW_ECORRUPT);
    assert_int_equal(parse_patched(&hb, 0, NULL, 0, +4), SRSW_ECORRUPT);
    uint8_t buf[HEADER_MAX_BYTES];
    header_write(&h, buf);
    rsw_header p;
    for (size_t n = 0; n < header_size(&h); n++) assert_int_not_equal(header_parse(&p, buf, n), SRSW_OK);
    /* the bounds count must be 0 or the number of segments */
    size_t nb_off = header_size(&h) - 1;
    assert_int_equal(parse_u8(&h, nb_off, 0), SRSW_OK);
    {
        /* nbounds = 1 with its 4 bytes present */
        uint8_t b2[HEADER_MAX_BYTES + 8];
        memset(b2, 0, sizeof b2);
        header_write(&h, b2);
        b2[nb_off] = 1;
        assert_int_equal(header_parse(&p, b2, header_size(&h) + 4), SRSW_ECORRUPT);
        uint32_t nseg = h.levels + 1 + ((h.flags & RSW_FLAG_RESIDUAL) ? 1 : 0);
        b2[nb_off] = (uint8_t)nseg;
        assert_int_equal(header_parse(&p, b2, header_size(&h) + 4 * nseg), SRSW_OK);
        b2[nb_off] = (uint8_t)(nseg + 1);
        assert_int_equal(header_parse(&p, b2, header_size(&h) + 4 * (nseg + 1)), SRSW_ECORRUPT);
        b2[nb_off] = 200;
        assert_int_equal(header_parse(&p, b2, sizeof b2), SRSW_ECORRUPT);
    }
}

/* An independent bitwise CRC-32 (IEEE, reflected, as zlib and PNG). */
static uint32_t crc32_ref(const uint8_t *p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1)));
    }
    return c ^ 0xFFFFFFFFu;
}

static void test_chunk_crc(void **state) {
    (void)state;
    assert_int_equal(srsw_crc32(0, (const uint8_t *)"123456789", 9), 0xCBF43926u);
    assert_int_equal(crc32_ref((const uint8_t *)"123456789", 9), 0xCBF43926u);
    tu_rng r;
    tu_seed(&r, 40);
    obuf b;
    obuf_init(&b, NULL);
    uint8_t data[1000];
    for (size_t i = 0; i < sizeof data; i++) data[i] = (uint8_t)tu_u32(&r);
    size_t sizes[] = {0, 1, 999, 1000};
    const char *types[] = {"IEND", "meta", "LEVL", "abcd"};
    for (int k = 0; k < 4; k++) assert_int_equal(obuf_chunk(&b, types[k], data, sizes[k]), SRSW_OK);
    size_t pos = 0;
    for (int k = 0; k < 4; k++) {
        assert_true(pos + 12 + sizes[k] <= b.len);
        assert_int_equal(rd32(b.p + pos), sizes[k]);
        assert_memory_equal(b.p + pos + 4, types[k], 4);
        if (sizes[k]) assert_memory_equal(b.p + pos + 8, data, sizes[k]);
        uint32_t crc = rd32(b.p + pos + 8 + sizes[k]);
        assert_int_equal(crc, crc32_ref(b.p + pos + 4, 4 + sizes[k]));     /* over type + data */
        assert_int_equal(crc, (uint32_t)crc32(0, b.p + pos + 4, (uInt)(4 + sizes[k])));
        pos += 12 + sizes[k];
    }
    assert_int_equal(pos, b.len);
    obuf_release(&b);
    /* chunk type classes */
    assert_true(chunk_critical((const uint8_t *)"HEAD"));
    assert_false(chunk_critical((const uint8_t *)"meta"));
    assert_true(chunk_type_valid((const uint8_t *)"LEVL"));
    assert_false(chunk_type_valid((const uint8_t *)"LE\x01L"));
    assert_false(chunk_type_valid((const uint8_t *)"1234"));
}

static void meta_roundtrip(const srsw_metadata *m, const char *want_name) {
    obuf b;
    obuf_init(&b, NULL);
    assert_int_equal(meta_chunk_write(&b, m, &g_mem), SRSW_OK);
    assert_true(b.len >= 12);
    assert_memory_equal(b.p + 4, "meta", 4);
    uint32_t n = rd32(b.p);
    assert_int_equal(b.len, 12 + (size_t)n);
    assert_int_equal(rd32(b.p + 8 + n), crc32_ref(b.p + 4, 4 + (size_t)n));
    srsw_metadata out;
    assert_int_equal(meta_chunk_parse(b.p + 8, n, &out, &g_mem, 1u << 26), SRSW_OK);
    assert_int_equal(out.kind, m->kind);
    assert_string_equal(out.name, want_name);
    assert_int_equal(out.size, m->size);
    if (m->size) assert_memory_equal(out.data, m->data, m->size);
    mem_free(&g_mem, (void *)(uintptr_t)out.data);
    obuf_release(&b);
}

static void test_meta_chunks(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 41);
    srsw_metadata m;
    memset(&m, 0, sizeof m);
    /* text */
    m.kind = SRSW_META_TEXT;
    strcpy(m.name, "Title");
    m.data = (const uint8_t *)"a picture";
    m.size = 9;
    meta_roundtrip(&m, "Title");
    /* empty payload, empty name */
    m.kind = SRSW_META_EXIF; m.name[0] = 0; m.data = NULL; m.size = 0;
    meta_roundtrip(&m, "");
    /* longest name (79 characters); an unterminated 80-byte name is cut */
    m.kind = SRSW_META_ICC;
    memset(m.name, 'n', 79); m.name[79] = 0;
    m.data = (const uint8_t *)"x"; m.size = 1;
    meta_roundtrip(&m, m.name);
    {
        char want[80];
        memcpy(want, m.name, 80);
        memset(m.name, 'u', sizeof m.name); /* not NUL-terminated */
        memset(want, 'u', 79);
        want[79] = 0;
        meta_roundtrip(&m, want);
    }
    /* large, incompressible and compressible payloads */
    size_t big = 300000;
    uint8_t *d = malloc(big);
    assert_non_null(d);
    for (size_t i = 0; i < big; i++) d[i] = (uint8_t)tu_u32(&r);
    m.kind = SRSW_META_XMP; strcpy(m.name, "XML:com.adobe.xmp"); m.data = d; m.size = big;
    meta_roundtrip(&m, "XML:com.adobe.xmp");
    memset(d, 'A', big);
    meta_roundtrip(&m, "XML:com.adobe.xmp");

    /* parse errors */
    obuf b;
    obuf_init(&b, NULL);
    assert_int_equal(meta_chunk_write(&b, &m, &g_mem), SRSW_OK);
    uint32_t n = rd32(b.p);
    uint8_t *pl = b.p + 8;
    srsw_metadata out;
    /* the size limit */
    assert_int_equal(meta_chunk_parse(pl, n, &out, &g_mem, 100000), SRSW_ELIMIT);
    /* too short, name running past the end, name too long */
    assert_int_equal(meta_chunk_parse(pl, 1, &out, &g_mem, 1u << 26), SRSW_ECORRUPT);
    uint8_t hdr[3] = {1, 5, 'a'};
    assert_int_equal(meta_chunk_parse(hdr, 3, &out, &g_mem, 1u << 26), SRSW_ECORRUPT);
    uint8_t *longname = calloc(1, 2 + 80 + 16);
    assert_non_null(longname);
    longname[0] = 4; longname[1] = 80;
    assert_int_equal(meta_chunk_parse(longname, 2 + 80 + 16, &out, &g_mem, 1u << 26), SRSW_ECORRUPT);
    free(longname);
    /* truncated and damaged zlib data */
    assert_int_equal(meta_chunk_parse(pl, n / 2, &out, &g_mem, 1u << 26), SRSW_ECORRUPT);
    size_t zoff = 2 + pl[1];
    pl[zoff] ^= 0xFF;
    assert_int_equal(meta_chunk_parse(pl, n, &out, &g_mem, 1u << 26), SRSW_ECORRUPT);
    obuf_release(&b);
    free(d);
    assert_int_equal(g_mem.in_use, 0);
}

/* ---- srsw_list_chunks on a real file ----------------------------------------- */

typedef struct chunk_rec { char type[5]; uint64_t off; uint32_t len; int crc_ok; } chunk_rec;
typedef struct chunk_list { chunk_rec c[64]; int n; } chunk_list;

static void on_chunk(void *user, const char type[4], uint64_t off, uint32_t len, int crc_ok) {
    chunk_list *l = user;
    if (l->n >= 64) return;
    memcpy(l->c[l->n].type, type, 4);
    l->c[l->n].type[4] = 0;
    l->c[l->n].off = off; l->c[l->n].len = len; l->c[l->n].crc_ok = crc_ok;
    l->n++;
}

static void test_list_chunks(void **state) {
    (void)state;
    srsw_image img = tu_image_make(70, 40, 3, 8, 42, TU_SMOOTH);
    srsw_encode_options o = tu_opts(60, -2, 3, 32, 1);
    srsw_metadata meta;
    memset(&meta, 0, sizeof meta);
    meta.kind = SRSW_META_TEXT; strcpy(meta.name, "k"); meta.data = (const uint8_t *)"v"; meta.size = 1;
    uint8_t *f;
    size_t n;
    assert_int_equal(srsw_encode(&img, &o, &meta, 1, NULL, &f, &n, NULL), SRSW_OK);
    chunk_list l;
    memset(&l, 0, sizeof l);
    assert_int_equal(srsw_list_chunks(f, n, on_chunk, &l), SRSW_OK);
    /* HEAD, meta, LEVL x (levels + 1), IEND, contiguous from the signature */
    assert_true(l.n >= 4);
    assert_string_equal(l.c[0].type, "HEAD");
    rsw_header h;
    assert_int_equal(header_parse(&h, f + l.c[0].off + 8, l.c[0].len), SRSW_OK);
    assert_int_equal(h.width, 70);
    assert_int_equal(h.height, 40);
    assert_int_equal(h.tile_size, 32);
    assert_true(h.levels >= 1 && h.levels <= 3);
    assert_int_equal(l.n, 1 + 1 + (int)h.levels + 1 + 1);
    assert_string_equal(l.c[1].type, "meta");
    for (int i = 2; i < 2 + (int)h.levels + 1; i++) {
        assert_string_equal(l.c[i].type, "LEVL");
        assert_int_equal(f[l.c[i].off + 8], (uint8_t)(i - 2)); /* segment index */
    }
    assert_string_equal(l.c[l.n - 1].type, "IEND");
    assert_int_equal(l.c[l.n - 1].len, 0);
    uint64_t pos = RSW_SIG_LEN;
    for (int i = 0; i < l.n; i++) {
        assert_int_equal(l.c[i].off, pos);
        assert_int_equal(l.c[i].crc_ok, 1);
        pos += 12 + l.c[i].len;
    }
    assert_int_equal(pos, n);
    /* a damaged byte shows as a bad CRC in that chunk only */
    uint8_t *g = malloc(n);
    assert_non_null(g);
    memcpy(g, f, n);
    g[l.c[3].off + 8 + l.c[3].len / 2] ^= 0x10;
    chunk_list l2;
    memset(&l2, 0, sizeof l2);
    assert_int_equal(srsw_list_chunks(g, n, on_chunk, &l2), SRSW_OK);
    assert_int_equal(l2.n, l.n);
    for (int i = 0; i < l.n; i++) assert_int_equal(l2.c[i].crc_ok, i == 3 ? 0 : 1);
    /* truncated inside a chunk: reported with crc_ok -1, then ETRUNCATED */
    memset(&l2, 0, sizeof l2);
    assert_int_equal(srsw_list_chunks(f, l.c[4].off + 20, on_chunk, &l2), SRSW_ETRUNCATED);
    assert_int_equal(l2.n, 5);
    assert_int_equal(l2.c[4].crc_ok, -1);
    memset(&l2, 0, sizeof l2);
    assert_int_equal(srsw_list_chunks(f, l.c[4].off + 3, on_chunk, &l2), SRSW_ETRUNCATED);
    assert_int_equal(l2.n, 4);
    /* signature */
    memset(&l2, 0, sizeof l2);
    assert_int_equal(srsw_list_chunks(f, 7, on_chunk, &l2), SRSW_ESIGNATURE);
    memcpy(g, f, n);
    g[4] = '\n'; /* CR LF -> LF damage */
    assert_int_equal(srsw_list_chunks(g, n, on_chunk, &l2), SRSW_ESIGNATURE);
    assert_int_equal(l2.n, 0);
    /* invalid chunk type */
    memcpy(g, f, n);
    g[l.c[1].off + 5] = 0x01;
    memset(&l2, 0, sizeof l2);
    assert_int_equal(srsw_list_chunks(g, n, on_chunk, &l2), SRSW_ECORRUPT);
    assert_int_equal(l2.n, 1);
    assert_int_equal(srsw_list_chunks(NULL, n, on_chunk, &l2), SRSW_EINVAL);
    assert_int_equal(srsw_list_chunks(f, n, NULL, &l2), SRSW_EINVAL);
    /* the signature is the documented 8 bytes */
    static const uint8_t sig[8] = {0x8B, 'R', 'S', 'W', 0x0D, 0x0A, 0x1A, 0x0A};
    assert_memory_equal(f, sig, 8);
    free(g);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

/* Every code from SRSW_OK to the last one, SRSW_EBOUND, has its own
 * message (a code added without one fails here); anything outside that
 * range gets the "unknown" one. */
static void test_strerror(void **state) {
    (void)state;
    const char *unknown = srsw_strerror(-1000);
    assert_non_null(unknown);
    for (int c = SRSW_OK; c >= SRSW_EBOUND; c--) {
        const char *s = srsw_strerror(c);
        assert_non_null(s);
        assert_true(strlen(s) > 0);
        if (strcmp(s, unknown) == 0) fail_msg("code %d has no message", c);
        for (int d = SRSW_OK; d > c; d--) assert_true(strcmp(s, srsw_strerror(d)) != 0);
    }
    /* the version message names the versions this library reads */
    assert_non_null(strstr(srsw_strerror(SRSW_EVERSION), SRSW_FORMAT_VERSION_STRING));
    assert_string_equal(srsw_strerror(1), unknown);
    assert_string_equal(srsw_strerror(SRSW_EBOUND - 1), unknown);
    assert_int_equal(srsw_version(), SRSW_VERSION_MAJOR * 10000 + SRSW_VERSION_MINOR * 100 + SRSW_VERSION_PATCH);
}

/* ---- per-tile cost of a header ------------------------------------------------- */

/* Peak of the bytes the decoder holds, through its allocator hooks. */
typedef struct peak_alloc { size_t live, peak; } peak_alloc;
static void *pk_alloc(void *opaque, size_t n) {
    peak_alloc *a = opaque;
    size_t *p = malloc(n + 16);
    if (!p) return NULL;
    p[0] = n;
    a->live += n;
    if (a->live > a->peak) a->peak = a->live;
    return (uint8_t *)p + 16;
}
static void pk_release(void *opaque, void *ptr) {
    peak_alloc *a = opaque;
    if (!ptr) return;
    size_t *p = (size_t *)(void *)((uint8_t *)ptr - 16);
    a->live -= p[0];
    free(p);
}

/* A 16384 x 16384 header with 16-sample tiles claims 2^20 tiles in a few
 * dozen bytes.  The decoder takes it with the default limits, keeps one
 * pointer per tile until data arrives (found by fuzzing: it used to hold
 * ~1.8 KB of state per tile from HEAD on), and renders tiles that no
 * segment reached as mid-grey. */
static void test_many_tiles_cost_little(void **state) {
    (void)state;
    rsw_header h;
    memset(&h, 0, sizeof h);
    h.version = SRSW_FORMAT_VERSION;
    h.width = 16384; h.height = 16384;
    h.channels = 1; h.bit_depth = 8;
    h.filter = RSW_FILTER_CUBIC_BSPLINE;
    h.tile_size = 16; h.levels = 1; h.quality = 50; h.max_error = -1;
    h.steps[0].detail[1][0] = h.steps[0].detail[1][1] = h.steps[0].detail[1][2] = 0x8000;
    h.steps[0].ll = 0x8000;
    assert_int_equal(header_finish(&h), SRSW_OK);
    assert_int_equal(h.tiles_x * h.tiles_y, 1u << 20);
    uint8_t payload[HEADER_MAX_BYTES];
    header_write(&h, payload);
    obuf b;
    obuf_init(&b, NULL);
    assert_int_equal(obuf_put(&b, rsw_signature, RSW_SIG_LEN), SRSW_OK);
    assert_int_equal(obuf_chunk(&b, "HEAD", payload, header_size(&h)), SRSW_OK);
    /* the start of a LEVL chunk: length, type, segment index 0, a table entry */
    uint8_t levl[17] = {0};
    wr32(levl, levl_header_size(&h) + 8u * (1u << 20) + 100);
    memcpy(levl + 4, "LEVL", 4);
    assert_int_equal(obuf_put(&b, levl, sizeof levl), SRSW_OK);

    peak_alloc pk = {0, 0};
    srsw_allocator a = {pk_alloc, pk_release, &pk};
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, &a, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, b.p, b.len), SRSW_OK);
    srsw_info info;
    assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
    assert_int_equal(info.tiles_x, 1024);
    assert_int_equal(info.levels_complete, 0);
    /* pointers (8 MiB) + the LEVL tile table (8 MiB), not 2^20 tile states */
    print_message("2^20 tiles from %zu bytes: peak %zu bytes held\n", b.len, pk.peak);
    assert_true(pk.peak <= ((size_t)17 << 20));
    uint32_t ow, oh;
    assert_int_equal(srsw_decoder_render_size(d, 0, 100, 100, 40, 20, &ow, &oh), SRSW_OK);
    assert_int_equal(ow, 40);
    assert_int_equal(oh, 20);
    uint8_t px[40 * 20];
    srsw_image img = {40, 20, 1, 8, 40, px};
    assert_int_equal(srsw_decoder_render(d, 0, 100, 100, 40, 20, &img), SRSW_OK);
    for (size_t i = 0; i < sizeof px; i++) assert_int_equal(px[i], 128);
    srsw_decoder_destroy(d);
    assert_int_equal(pk.live, 0);
    obuf_release(&b);
}

/* The filter byte by format version: 1 (cubic) in every version, 2 and 3
 * (open Chaikin, Faber) from version 2 on, anything else a feature this
 * library does not have; in a header and in whole files (a version-1
 * vector and a version-2 file, HEAD patched and its CRC fixed). */
static int decode_patched_filter(const uint8_t *f, size_t n, uint8_t filter) {
    uint8_t *p = malloc(n);
    assert_non_null(p);
    memcpy(p, f, n);
    assert_memory_equal(p + RSW_SIG_LEN + 4, "HEAD", 4);
    uint32_t len = rd32(p + RSW_SIG_LEN);
    p[RSW_SIG_LEN + 8 + H_FILTER] = filter;
    wr32(p + RSW_SIG_LEN + 8 + len, srsw_crc32(0, p + RSW_SIG_LEN + 4, 4 + (size_t)len));
    srsw_image img;
    int rc = srsw_decode(p, n, NULL, NULL, 0, &img);
    if (rc == SRSW_OK) srsw_free(NULL, img.pixels);
    else assert_null(img.pixels);
    /* the incremental decoder says the same when the HEAD arrives */
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    int frc = srsw_decoder_feed(d, p, RSW_SIG_LEN + 12 + (size_t)len);
    srsw_info info;
    if (rc == SRSW_EUNSUPPORTED) {
        assert_int_equal(frc, rc);
    } else {   /* the HEAD is fine (damage, if any, comes later) */
        assert_int_equal(frc, SRSW_OK);
        assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
        assert_int_equal(info.filter_id, filter);
    }
    srsw_decoder_destroy(d);
    free(p);
    return rc;
}

static void test_filter_versions(void **state) {
    (void)state;
    rsw_header h2 = sample_header(0), h1 = sample_header(1);
    h1.version = 1;
    assert_int_equal(header_finish(&h1), SRSW_OK);
    for (uint32_t f = 0; f < 256; f++) {
        int want2 = f >= RSW_FILTER_CUBIC_BSPLINE && f <= RSW_FILTER_FABER ? SRSW_OK : SRSW_EUNSUPPORTED;
        int want1 = f == RSW_FILTER_CUBIC_BSPLINE ? SRSW_OK : SRSW_EUNSUPPORTED;
        assert_int_equal(parse_u8(&h2, H_FILTER, (uint8_t)f), want2);
        assert_int_equal(parse_u8(&h1, H_FILTER, (uint8_t)f), want1);
    }
    h1.filter = RSW_FILTER_CHAIKIN;
    assert_int_equal(header_finish(&h1), SRSW_EUNSUPPORTED);
    h1.filter = RSW_FILTER_FABER;
    assert_int_equal(header_finish(&h1), SRSW_EUNSUPPORTED);
    h2.filter = RSW_FILTER_FABER;
    assert_int_equal(header_finish(&h2), SRSW_OK);
    /* a version-1 file (a conformance vector) */
    static const char *cands[] = {"spec/vectors/gray8_maxerr3.rsw", "../spec/vectors/gray8_maxerr3.rsw"};
    FILE *fp = NULL;
    for (size_t i = 0; i < 2 && !fp; i++) fp = fopen(cands[i], "rb");
    if (fp) {
        static uint8_t v1[1 << 16];
        size_t n = fread(v1, 1, sizeof v1, fp);
        fclose(fp);
        assert_true(n > 40 && n < sizeof v1);
        assert_int_equal(v1[RSW_SIG_LEN + 8 + H_VERSION], 1);
        assert_int_equal(decode_patched_filter(v1, n, RSW_FILTER_CUBIC_BSPLINE), SRSW_OK);
        assert_int_equal(decode_patched_filter(v1, n, RSW_FILTER_CHAIKIN), SRSW_EUNSUPPORTED);
        assert_int_equal(decode_patched_filter(v1, n, RSW_FILTER_FABER), SRSW_EUNSUPPORTED);
        assert_int_equal(decode_patched_filter(v1, n, 4), SRSW_EUNSUPPORTED);
    } else {
        print_message("spec/vectors/gray8_maxerr3.rsw not found: the version-1 file check skipped\n");
    }
    /* a version-2 file of each rule, relabelled as another */
    srsw_image img = tu_image_make(40, 30, 1, 8, 77, TU_SMOOTH);
    for (int rule = SRSW_RULE_CUBIC; rule <= SRSW_RULE_FABER; rule++) {
        srsw_encode_options o = tu_opts(70, -2, -2, 16, 1);
        o.filter = rule;
        uint8_t *f;
        size_t n;
        assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
        assert_int_equal(f[RSW_SIG_LEN + 8 + H_VERSION], 2);
        assert_int_equal(f[RSW_SIG_LEN + 8 + H_FILTER], rule);
        for (uint8_t g = 0; g <= 5; g++) {
            int rc = decode_patched_filter(f, n, g);
            /* another rule decodes (band sizes can disagree with the
             * data: then the damage is reported, still no crash) */
            if (g == rule) assert_int_equal(rc, SRSW_OK);
            else if (g < 1 || g > 3) assert_int_equal(rc, SRSW_EUNSUPPORTED);
            else assert_true(rc == SRSW_OK || rc == SRSW_ECORRUPT);
        }
        srsw_free(NULL, f);
    }
    tu_image_free(&img);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_header_roundtrip),
        cmocka_unit_test(test_header_errors),
        cmocka_unit_test(test_chunk_crc),
        cmocka_unit_test(test_meta_chunks),
        cmocka_unit_test(test_list_chunks),
        cmocka_unit_test(test_strerror),
        cmocka_unit_test(test_many_tiles_cost_little),
        cmocka_unit_test(test_filter_versions),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
