/* fuzz_stream.c - the incremental decoder fed in pieces, with info and
 * renders (full size, reduced levels, regions) at random points.
 *
 * Input: 5 bytes of parameters, then the .rsw bytes.
 *   byte 0 bit 0   threads 1 (0) or 2 (1)
 *          bit 1   try invalid render calls too (wrong sizes, bad regions)
 *          bit 2   compare the final full render with srsw_decode()
 *          bit 3   first rewrite every chunk and tile CRC-32 to match
 *                  (fuzz_fix_crcs)
 *          bits 4-7 how often to probe: after a feed, probe with
 *                  probability 1 / (1 + (byte0 >> 4))
 *   bytes 1-4      PRNG seed (big endian): piece sizes, probe points,
 *                  levels, regions and strides all come from it
 *
 * Decode options: library defaults with max_pixels = 16 MP; renders larger
 * than FUZZ_MAX_RENDER samples are skipped (render_size still called).
 *
 * Checked: known return codes; errors are sticky (a failed decoder returns
 * the same error to every later feed); info fields are consistent; render
 * sizes lie within the image; renders succeed whenever render_size did
 * (or fail with SRSW_ENOMEM), write only inside each row (padding between
 * rows is untouched) and only samples within the bit depth; a level-0
 * region render equals the crop of the full render; after the whole input
 * was taken, the full render equals what srsw_decode() returns for the
 * same bytes; nothing is left allocated. */
#include "fuzz_common.h"

#define FUZZ_MAX_RENDER ((uint64_t)4 << 20)   /* output samples per render */
#define FUZZ_CROP_CHECK ((uint64_t)1 << 20)   /* full render kept for crop checks */
#define FUZZ_STREAM_CAP ((size_t)512 << 20)

typedef struct ctx {
    fuzz_rng rng;
    srsw_decoder *dec;
    srsw_allocator alloc;
    int bad_calls;
    int have_info;
    srsw_info info;
} ctx;

static void check_info(const srsw_info *in) {
    FUZZ_CHECK(in->width >= 1 && in->width <= 65535 && in->height >= 1 && in->height <= 65535);
    FUZZ_CHECK(in->channels >= 1 && in->channels <= 4);
    FUZZ_CHECK(in->bit_depth >= 1 && in->bit_depth <= 16);
    FUZZ_CHECK(in->format_version >= 1 && in->format_version <= SRSW_FORMAT_VERSION);
    FUZZ_CHECK(in->tile_size >= 16 && in->tile_size <= 65535);
    FUZZ_CHECK(in->levels <= 16);
    FUZZ_CHECK(in->segments == in->levels + 1 || in->segments == in->levels + 2);
    FUZZ_CHECK(in->levels_complete <= in->segments);
    FUZZ_CHECK(in->tiles_x == (in->width + in->tile_size - 1) / in->tile_size);
    FUZZ_CHECK(in->tiles_y == (in->height + in->tile_size - 1) / in->tile_size);
    FUZZ_CHECK((uint64_t)in->tiles_complete_next <= (uint64_t)in->tiles_x * in->tiles_y);
    FUZZ_CHECK(in->colour_transform <= 1 && in->coords <= 1);
    FUZZ_CHECK(!in->complete || in->levels_complete == in->segments);
}

/* Rows from srsw_decoder_render_rows into a caller buffer: in order, each
 * strip where the last one ended. */
typedef struct strip_sink { uint8_t *buf; size_t stride, row; uint32_t height, next; } strip_sink;
static int strip_copy(void *user, uint32_t y, uint32_t rows, const uint8_t *px, size_t stride) {
    strip_sink *sk = user;
    FUZZ_CHECK(y == sk->next && rows >= 1 && y + rows <= sk->height && stride >= sk->row);
    for (uint32_t i = 0; i < rows; i++) memcpy(sk->buf + (size_t)(y + i) * sk->stride, px + (size_t)i * stride, sk->row);
    sk->next = y + rows;
    return 0;
}

/* Render (level, region) into a fresh buffer with a random stride; returns
 * the image (pixels malloc'ed, caller frees) or pixels NULL when skipped. */
static srsw_image render(ctx *c, uint32_t level, uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
    srsw_image img;
    memset(&img, 0, sizeof img);
    uint32_t ow = 0, oh = 0;
    int rc = srsw_decoder_render_size(c->dec, level, x, y, w, h, &ow, &oh);
    FUZZ_CHECK(fuzz_known_error(rc));
    const srsw_info *in = &c->info;
    int valid = level <= in->levels && (w == 0) == (h == 0) && (w == 0 || (x < in->width && y < in->height));
    FUZZ_CHECK(valid ? rc == SRSW_OK : rc == SRSW_EINVAL);
    if (rc) return img;
    FUZZ_CHECK(ow >= 1 && oh >= 1 && ow <= in->width && oh <= in->height);
    if (w == 0) {
        if (level == 0) FUZZ_CHECK(ow == in->width && oh == in->height);
    } else if (level == 0) {
        uint32_t ew = w > in->width - x ? in->width - x : w, eh = h > in->height - y ? in->height - y : h;
        FUZZ_CHECK(ow == ew && oh == eh);
    }
    if ((uint64_t)ow * oh * in->channels > FUZZ_MAX_RENDER) return img;
    size_t row = srsw_image_row_bytes(ow, in->channels, in->bit_depth);
    FUZZ_CHECK(row != 0);
    uint32_t r = fuzz_rng_next(&c->rng);
    size_t pad = (r & 3) == 0 ? 0 : (r >> 2) % 9;
    if (in->bit_depth > 8) pad &= ~(size_t)1;
    size_t stride = row + pad;
    size_t bytes = stride * oh;
    uint8_t *buf = malloc(bytes ? bytes : 1);
    FUZZ_CHECK(buf != NULL);
    memset(buf, 0x5A, bytes);
    img.width = ow; img.height = oh; img.channels = in->channels; img.bit_depth = in->bit_depth;
    img.stride = (pad == 0 && (r & 4)) ? 0 : stride;  /* 0 = packed */
    img.pixels = buf;
    if (c->bad_calls && (r & 0x300) == 0x300) {
        srsw_image bad = img;
        switch ((r >> 10) & 3) {
        case 0: bad.width++; break;
        case 1: bad.channels = bad.channels % 4 + 1; break;
        case 2: bad.bit_depth = bad.bit_depth == 8 ? 16 : 8; break;
        default: if (row > 1) { bad.stride = row - 1; break; } bad.height++; break;
        }
        FUZZ_CHECK(srsw_decoder_render(c->dec, level, x, y, w, h, &bad) == SRSW_EINVAL);
        FUZZ_CHECK(srsw_decoder_render(c->dec, level, x, y, w, h, NULL) == SRSW_EINVAL);
    }
    if (r & 0x1000) {
        /* the strip renderer, assembled into the same buffer */
        strip_sink sk = {buf, stride, row, oh, 0};
        rc = srsw_decoder_render_rows(c->dec, level, x, y, w, h, (r >> 13) % 5, strip_copy, &sk);
        if (rc == SRSW_OK || rc == SRSW_ECORRUPT) FUZZ_CHECK(sk.next == oh);
    } else {
        rc = srsw_decoder_render(c->dec, level, x, y, w, h, &img);
    }
    /* SRSW_ECORRUPT: a segment that passed its CRC did not decode; the
       image is complete all the same */
    FUZZ_CHECK(rc == SRSW_OK || rc == SRSW_ENOMEM || rc == SRSW_ECORRUPT);
    if (rc == SRSW_ENOMEM) { free(buf); img.pixels = NULL; return img; }
    fuzz_check_padding(buf, stride, row, oh, 0x5A);
    img.stride = stride;
    fuzz_check_range(&img);
    return img;
}

static uint32_t pick_level(ctx *c) {
    uint32_t r = fuzz_rng_next(&c->rng), L = c->info.levels;
    if ((r & 3) == 0) return 0;
    if ((r & 15) == 1 && c->bad_calls) return L + 1 + (r >> 8) % 3;  /* out of range */
    return L ? 1 + (r >> 4) % L : 0;
}

static void probe(ctx *c) {
    srsw_info in;
    int rc = srsw_decoder_info(c->dec, &in);
    FUZZ_CHECK(fuzz_known_error(rc));
    if (rc) {
        FUZZ_CHECK(!c->have_info);  /* once the header is in, info stays available */
        uint32_t ow, oh;
        FUZZ_CHECK(srsw_decoder_render_size(c->dec, 0, 0, 0, 0, 0, &ow, &oh) == rc);
        return;
    }
    check_info(&in);
    if (c->have_info) {
        /* progress only grows; the header does not change */
        FUZZ_CHECK(in.width == c->info.width && in.height == c->info.height && in.levels == c->info.levels);
        FUZZ_CHECK(in.levels_complete >= c->info.levels_complete);
        FUZZ_CHECK(in.complete >= c->info.complete);
    }
    c->info = in;
    c->have_info = 1;
    size_t nm = srsw_decoder_metadata_count(c->dec);
    for (size_t i = 0; i < nm; i++) {
        srsw_metadata m;
        FUZZ_CHECK(srsw_decoder_metadata(c->dec, i, &m) == SRSW_OK);
        FUZZ_CHECK(memchr(m.name, 0, sizeof m.name) != NULL);
        volatile uint8_t sink = 0;
        for (size_t k = 0; k < m.size; k += 97) sink ^= m.data[k];
        if (m.size) sink ^= m.data[m.size - 1];
        (void)sink;
    }
    srsw_metadata m;
    FUZZ_CHECK(srsw_decoder_metadata(c->dec, nm, &m) == SRSW_EINVAL);

    uint32_t r = fuzz_rng_next(&c->rng);
    uint32_t level = pick_level(c);
    uint32_t x = 0, y = 0, w = 0, h = 0;
    if (r & 1) {
        /* a region: mostly inside, sometimes hanging over the edge or (with
           bad calls) starting outside */
        uint32_t spanx = in.width + (c->bad_calls ? 2 : 0), spany = in.height + (c->bad_calls ? 2 : 0);
        x = fuzz_rng_below(&c->rng, spanx);
        y = fuzz_rng_below(&c->rng, spany);
        w = 1 + fuzz_rng_below(&c->rng, (r & 2) ? in.width : 64);
        h = 1 + fuzz_rng_below(&c->rng, (r & 4) ? in.height : 64);
        if (c->bad_calls && (r & 0x70) == 0x70) h = 0;  /* w xor h zero: EINVAL */
    }
    srsw_image img = render(c, level, x, y, w, h);
    if (img.pixels && level == 0 && w != 0 && (uint64_t)in.width * in.height * in.channels <= FUZZ_CROP_CHECK) {
        /* a level-0 region is exactly the crop of the full image */
        srsw_image full = render(c, 0, 0, 0, 0, 0);
        if (full.pixels) {
            size_t bps = in.bit_depth > 8 ? 2 : 1, rb = (size_t)img.width * in.channels * bps;
            for (uint32_t yy = 0; yy < img.height; yy++)
                FUZZ_CHECK(memcmp((uint8_t *)img.pixels + (size_t)yy * img.stride,
                                  (uint8_t *)full.pixels + (size_t)(y + yy) * full.stride +
                                      (size_t)x * in.channels * bps,
                                  rb) == 0);
            free(full.pixels);
        }
    }
    free(img.pixels);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 5) return 0;
    uint8_t flags = data[0];
    uint32_t seed = (uint32_t)data[1] << 24 | (uint32_t)data[2] << 16 | (uint32_t)data[3] << 8 | data[4];
    data += 5; size -= 5;
    uint8_t *copy = NULL;
    if (flags & 8) {
        copy = malloc(size ? size : 1);
        if (!copy) return 0;
        memcpy(copy, data, size);
        fuzz_fix_crcs(copy, size);
        data = copy;
    }

    ctx c;
    memset(&c, 0, sizeof c);
    fuzz_rng_seed(&c.rng, seed);
    c.bad_calls = (flags >> 1) & 1;
    fuzz_alloc_state st;
    c.alloc = fuzz_allocator(&st, FUZZ_STREAM_CAP, 0);
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    opt.max_pixels = (uint64_t)16 << 20;
    opt.threads = (flags & 1) ? 2 : 1;
    FUZZ_CHECK(srsw_decoder_create(&opt, &c.alloc, &c.dec) == SRSW_OK);
    uint32_t probe_every = 1 + (flags >> 4);

    size_t pos = 0;
    int err = 0;
    probe(&c);  /* nothing fed yet: SRSW_ENEEDMORE */
    while (pos < size) {
        uint32_t r = fuzz_rng_next(&c.rng);
        size_t piece;
        switch (r & 7) {
        case 0: case 1: piece = 1; break;
        case 2: case 3: piece = 1 + (r >> 3) % 16; break;
        case 4: case 5: piece = 1 + (r >> 3) % 300; break;
        case 6: piece = 1 + (r >> 3) % 5000; break;
        default: piece = size - pos; break;
        }
        if (piece > size - pos) piece = size - pos;
        int rc = srsw_decoder_feed(c.dec, data + pos, piece);
        FUZZ_CHECK(fuzz_known_error(rc) && rc != SRSW_ENEEDMORE);
        pos += piece;
        if (rc) {
            err = rc;
            /* errors are sticky */
            FUZZ_CHECK(srsw_decoder_feed(c.dec, data, size) == rc);
            probe(&c);
            break;
        }
        if (fuzz_rng_below(&c.rng, probe_every) == 0) probe(&c);
    }
    FUZZ_CHECK(srsw_decoder_feed(c.dec, NULL, 0) == err);
    probe(&c);

    if (!err && (flags & 4) && c.have_info &&
        (uint64_t)c.info.width * c.info.height * c.info.channels <= FUZZ_MAX_RENDER) {
        /* the decoder fed in pieces and the one-shot decoder agree */
        srsw_image full = render(&c, 0, 0, 0, 0, 0);
        srsw_image one;
        fuzz_alloc_state st2;
        srsw_allocator a2 = fuzz_allocator(&st2, FUZZ_STREAM_CAP, 0);
        int rc = srsw_decode(data, size, &opt, &a2, 1, &one);
        if (full.pixels && one.pixels) {
            if (rc == SRSW_OK) FUZZ_CHECK(c.info.complete != 0);
            FUZZ_CHECK(one.width == full.width && one.height == full.height);
            size_t rb = srsw_image_row_bytes(one.width, one.channels, one.bit_depth);
            for (uint32_t y = 0; y < one.height; y++)
                FUZZ_CHECK(memcmp((uint8_t *)one.pixels + (size_t)y * one.stride,
                                  (uint8_t *)full.pixels + (size_t)y * full.stride, rb) == 0);
        } else if (full.pixels) {
            FUZZ_CHECK(rc == SRSW_ENOMEM);
        }
        srsw_free(&a2, one.pixels);
        FUZZ_CHECK(st2.live == 0);
        free(full.pixels);
    }
    srsw_decoder_destroy(c.dec);
    FUZZ_CHECK(st.live == 0 && st.blocks == 0);
    free(copy);
    return 0;
}
