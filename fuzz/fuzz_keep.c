/* fuzz_keep.c - srsw_decoder_keep_region and srsw_decoder_set_tile_reader
 * against a decoder that keeps everything: three decoders fed the same
 * bytes in the same pieces (the reader's reads come from the input).
 *
 * Input: 9 bytes of parameters, then the .rsw bytes.
 *   byte 0 bit 0   threads 1 (0) or 2 (1)
 *          bits 1-7 piece size: 1 + 37 * (byte0 >> 1) bytes
 *   bytes 1-8      the region kept: x, y, w, h as 16-bit big-endian
 *                  (w = h = 0 keeps everything; w or h alone 0 is refused)
 *
 * Checked: keep_region takes exactly the valid regions; the decoders
 * return the same code for every feed (unless one ran out of memory, after
 * which nothing more is compared), report the same progress and the same
 * error (code, tile, segment); renders of the kept region (and, for the
 * reader, of the whole image) at every level the file has (up to 3) give
 * the same code and the same pixels; nothing is left allocated. */
#include "fuzz_common.h"

#define FUZZ_MAX_RENDER ((uint64_t)4 << 20)   /* output samples per render */
#define FUZZ_KEEP_CAP ((size_t)256 << 20)

static uint32_t be16(const uint8_t *p) { return (uint32_t)p[0] << 8 | p[1]; }

typedef struct file_src { const uint8_t *p; size_t n; } file_src;
static int read_at(void *user, uint64_t off, uint8_t *buf, size_t size) {
    const file_src *fs = user;
    if (off > fs->n || size > fs->n - off) return 1;
    memcpy(buf, fs->p + off, size);
    return 0;
}

/* Render the region with d into a new buffer; pixels NULL when skipped. */
static int render(srsw_decoder *d, uint32_t level, const uint32_t r[4], srsw_image *img) {
    memset(img, 0, sizeof *img);
    uint32_t ow, oh;
    int rc = srsw_decoder_render_size(d, level, r[0], r[1], r[2], r[3], &ow, &oh);
    FUZZ_CHECK(fuzz_known_error(rc));
    if (rc) return rc;
    srsw_info in;
    FUZZ_CHECK(srsw_decoder_info(d, &in) == SRSW_OK);
    if ((uint64_t)ow * oh * in.channels > FUZZ_MAX_RENDER) return 1;   /* skipped */
    *img = (srsw_image){ow, oh, in.channels, in.bit_depth, 0, NULL};
    img->pixels = malloc(srsw_image_row_bytes(ow, in.channels, in.bit_depth) * oh);
    FUZZ_CHECK(img->pixels != NULL);
    rc = srsw_decoder_render(d, level, r[0], r[1], r[2], r[3], img);
    FUZZ_CHECK(fuzz_known_error(rc));
    return rc;
}

static void compare_renders(srsw_decoder *all, srsw_decoder *kept, const uint32_t r[4]) {
    srsw_info in;
    if (srsw_decoder_info(kept, &in) != SRSW_OK) return;
    for (uint32_t level = 0; level <= in.levels && level <= 3; level++) {
        srsw_image a, b;
        int ra = render(all, level, r, &a), rb = render(kept, level, r, &b);
        if (ra != SRSW_ENOMEM && rb != SRSW_ENOMEM) {
            FUZZ_CHECK(ra == rb);
            if ((ra == SRSW_OK || ra == SRSW_ECORRUPT) && a.pixels)
                FUZZ_CHECK(memcmp(a.pixels, b.pixels, srsw_image_row_bytes(a.width, a.channels, a.bit_depth) *
                                                         a.height) == 0);
        }
        free(a.pixels);
        free(b.pixels);
    }
}

static void compare_state(srsw_decoder *all, srsw_decoder *kept) {
    srsw_info ia, ik;
    int ra = srsw_decoder_info(all, &ia), rk = srsw_decoder_info(kept, &ik);
    FUZZ_CHECK(ra == rk);
    if (ra == SRSW_OK)
        FUZZ_CHECK(ia.levels_complete == ik.levels_complete && ia.tiles_complete_next == ik.tiles_complete_next &&
                   ia.complete == ik.complete);
    srsw_error_info ea, ek;
    FUZZ_CHECK(srsw_decoder_error(all, &ea) == SRSW_OK && srsw_decoder_error(kept, &ek) == SRSW_OK);
    FUZZ_CHECK(ea.code == ek.code && ea.tile == ek.tile && ea.segment == ek.segment && ea.offset == ek.offset);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 9) return 0;
    const int threads = (data[0] & 1) + 1;
    const size_t piece = 1 + 37 * (size_t)(data[0] >> 1);
    const uint32_t r[4] = {be16(data + 1), be16(data + 3), be16(data + 5), be16(data + 7)};
    const uint8_t *f = data + 9;
    size_t n = size - 9;
    fuzz_alloc_state sa, sk, sr;
    srsw_allocator aa = fuzz_allocator(&sa, FUZZ_KEEP_CAP, 0), ak = fuzz_allocator(&sk, FUZZ_KEEP_CAP, 0),
                   ar = fuzz_allocator(&sr, FUZZ_KEEP_CAP, 0);
    srsw_decode_options o;
    srsw_decode_options_default(&o);
    o.max_pixels = (uint64_t)16 << 20;
    o.threads = threads;
    srsw_decoder *all, *kept, *reader;
    FUZZ_CHECK(srsw_decoder_create(&o, &aa, &all) == SRSW_OK);
    FUZZ_CHECK(srsw_decoder_create(&o, &ak, &kept) == SRSW_OK);
    FUZZ_CHECK(srsw_decoder_create(&o, &ar, &reader) == SRSW_OK);
    file_src fs = {f, n};
    FUZZ_CHECK(srsw_decoder_set_tile_reader(reader, read_at, &fs) == SRSW_OK);
    int rc = srsw_decoder_keep_region(kept, r[0], r[1], r[2], r[3]);
    FUZZ_CHECK(rc == ((r[2] == 0) == (r[3] == 0) ? SRSW_OK : SRSW_EINVAL));
    int out_of_memory = 0;
    for (size_t pos = 0; pos < n && !out_of_memory; pos += piece) {
        size_t k = n - pos < piece ? n - pos : piece;
        int ra = srsw_decoder_feed(all, f + pos, k), rk = srsw_decoder_feed(kept, f + pos, k);
        int rr = srsw_decoder_feed(reader, f + pos, k);
        FUZZ_CHECK(fuzz_known_error(ra) && fuzz_known_error(rk) && fuzz_known_error(rr));
        out_of_memory = ra == SRSW_ENOMEM || rk == SRSW_ENOMEM || rr == SRSW_ENOMEM;
        if (!out_of_memory) FUZZ_CHECK(ra == rk && ra == rr);
        if (ra && !out_of_memory) break;
    }
    if (!out_of_memory) {
        compare_state(all, kept);
        /* once tile data has been fed, the kept set can no longer change */
        srsw_info in;
        if (rc == SRSW_OK && srsw_decoder_info(kept, &in) == SRSW_OK && in.levels_complete + in.tiles_complete_next)
            FUZZ_CHECK(srsw_decoder_keep_region(kept, 0, 0, 0, 0) == SRSW_EINVAL);
        if (rc == SRSW_OK && r[2]) compare_renders(all, kept, r);
        compare_state(all, reader);
        const uint32_t whole[4] = {0, 0, 0, 0};
        compare_renders(all, reader, rc == SRSW_OK && r[2] ? r : whole);
    }
    srsw_decoder_destroy(all);
    srsw_decoder_destroy(kept);
    srsw_decoder_destroy(reader);
    FUZZ_CHECK(sa.live == 0 && sk.live == 0 && sr.live == 0);
    return 0;
}
