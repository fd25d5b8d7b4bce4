/* test_memory.c - what the decoder allocates, and the row renderer.
 *
 * Every allocation of a decoder goes through one accounting context whose
 * limit is max_memory: these tests give the library a counting allocator
 * and check that the peak it sees never passes the limit, for a memory bomb
 * (a 428-byte file that claims a 16384 x 16384 x 3 image in one tile: rsw
 * 1.0 peaked at 12.3 GB on it) and for real files under limits from tiny to
 * ample, with one and two threads.  The row renderer must give exactly the
 * whole render, for every strip height, level, region and prefix.  Also:
 * API edges of the allocator and the encoder's argument checks, and
 * chunks spliced from two files. */
#include "test_util.h"
#include "container.h"

/* ---- the bomb of the hardening report ----------------------------------------- */

static void put_chunk(uint8_t *out, size_t *pos, const char *type, const uint8_t *data, uint32_t n) {
    wr32(out + *pos, n);
    memcpy(out + *pos + 4, type, 4);
    if (n) memcpy(out + *pos + 8, data, n);
    wr32(out + *pos + 8 + n, srsw_crc32(0, out + *pos + 4, 4 + (size_t)n));
    *pos += 12 + n;
}

/* Signature, HEAD 16384 x 16384, 3 channels, tile 16384, 16 levels, one LEVL
 * 0 with one 64-byte all-zero tile segment, no IEND: 428 bytes in format
 * version 1 (436 in version 2). */
static size_t make_bomb(uint32_t version, uint8_t *out) {
    rsw_header h;
    memset(&h, 0, sizeof h);
    h.version = version;
    h.width = h.height = 16384;
    h.channels = 3; h.bit_depth = 8; h.colour = 1;
    h.filter = RSW_FILTER_CUBIC_BSPLINE; h.coords = 1;
    h.tile_size = 16384; h.levels = 16; h.quality = 75; h.rho = 4; h.max_error = -1;
    for (uint32_t c = 0; c < 3; c++) {
        for (uint32_t l = 1; l <= 16; l++) h.steps[c].detail[l][0] = h.steps[c].detail[l][1] = h.steps[c].detail[l][2] = 0x4000;
        h.steps[c].ll = 0x4000;
    }
    h.stream_id = 0x12345678;
    assert_int_equal(header_finish(&h), SRSW_OK);
    uint8_t head[HEADER_MAX_BYTES], levl[80];
    header_write(&h, head);
    uint8_t seg[64] = {0};
    uint32_t hl = levl_header_size(&h);
    levl_header_write(&h, 0, levl);
    wr32(levl + hl, 64);
    wr32(levl + hl + 4, srsw_crc32(0, seg, 64));
    memcpy(levl + hl + 8, seg, 64);
    size_t pos = 0;
    memcpy(out, rsw_signature, RSW_SIG_LEN);
    pos = RSW_SIG_LEN;
    put_chunk(out, &pos, "HEAD", head, (uint32_t)header_size(&h));
    put_chunk(out, &pos, "LEVL", levl, hl + 8 + 64);
    return pos;
}

/* Default decoding options with a memory limit and a thread count. */
static srsw_decode_options limited(uint64_t limit, int threads) {
    srsw_decode_options o;
    srsw_decode_options_default(&o);
    o.max_memory = limit;
    o.threads = threads;
    return o;
}

static void test_bomb_is_bounded(void **state) {
    (void)state;
    for (uint32_t version = 1; version <= 2; version++) {
        uint8_t f[512];
        size_t n = make_bomb(version, f);
        assert_int_equal(n, version == 1 ? 428 : 436);
        const uint64_t limit = (uint64_t)1200 << 20;
        for (int threads = 1; threads <= 2; threads++) {
            tu_counting c = {0, 0, 0};
            srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c};
            srsw_decode_options o = limited(limit, threads);
            srsw_image img;
            int rc = srsw_decode(f, n, &o, &a, 1, &img);
            /* a full-size render needs 768 MiB of output and a 3 GiB tile:
             * it must fail cleanly, having seen no more than the limit */
            assert_int_equal(rc, SRSW_ENOMEM);
            assert_null(img.pixels);
            print_message("v%u bomb, %d thread(s): %s, allocator peak %.1f MiB (limit %.0f MiB)\n", version,
                          threads, srsw_strerror(rc), c.peak / 1048576.0, limit / 1048576.0);
            assert_true(c.peak <= limit);
            assert_int_equal(c.live, 0);
            /* a thumbnail of it fits: 1/16 of each side */
            srsw_decoder *d;
            assert_int_equal(srsw_decoder_create(&o, &a, &d), SRSW_OK);
            assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
            uint32_t w, hh;
            assert_int_equal(srsw_decoder_render_size(d, 4, 0, 0, 0, 0, &w, &hh), SRSW_OK);
            srsw_image th = tu_image_alloc(w, hh, 3, 8, 0, 1);
            assert_int_equal(srsw_decoder_render(d, 4, 0, 0, 0, 0, &th), SRSW_OK);
            srsw_decoder_destroy(d);
            tu_image_free(&th);
            assert_true(c.peak <= limit);
            assert_int_equal(c.live, 0);
        }
    }
}

/* ---- real files under every limit ------------------------------------------------ */

static uint8_t *encode(const srsw_image *im, int quality, int max_error, int tile, size_t *n) {
    srsw_encode_options o = tu_opts(quality, max_error, -2, tile, 2);
    uint8_t *f = NULL;
    assert_int_equal(srsw_encode(im, &o, NULL, 0, NULL, &f, n, NULL), SRSW_OK);
    return f;
}

static void test_limits_hold(void **state) {
    (void)state;
    srsw_image im = tu_image_make(300, 200, 3, 8, 7, TU_MIXED);
    for (int mode = 0; mode < 2; mode++) {
        size_t n;
        uint8_t *f = encode(&im, 75, mode ? 1 : -1, 64, &n);
        srsw_image ref;
        assert_int_equal(srsw_decode(f, n, NULL, NULL, 0, &ref), SRSW_OK);
        int ok_seen[3] = {0, 0, 0};
        for (uint64_t limit = 4096; limit <= ((uint64_t)64 << 20); limit = limit * 3 / 2) {
            for (int threads = 1; threads <= 2; threads++) {
                tu_counting c = {0, 0, 0};
                srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c};
                srsw_decode_options o = limited(limit, threads);
                srsw_image img;
                int rc = srsw_decode(f, n, &o, &a, 0, &img);
                if (rc != SRSW_OK && rc != SRSW_ENOMEM) fail_msg("limit %llu: %s", (unsigned long long)limit, srsw_strerror(rc));
                if (c.peak > limit) fail_msg("limit %llu, %d threads: the allocator saw %zu bytes at once",
                                             (unsigned long long)limit, threads, c.peak);
                if (rc == SRSW_OK) {
                    ok_seen[threads] = 1;
                    assert_int_equal(tu_max_abs_diff(&ref, &img), 0);
                    srsw_free(&a, img.pixels);
                } else {
                    /* once a limit is enough, larger ones are too; two
                     * threads need no more than one (workers that do not
                     * fit are not started) */
                    assert_false(ok_seen[threads]);
                    assert_false(ok_seen[1]);
                }
                assert_int_equal(c.live, 0);
            }
        }
        assert_true(ok_seen[1] && ok_seen[2]);
        srsw_free(NULL, ref.pixels);
        srsw_free(NULL, f);
    }
    tu_image_free(&im);
}

/* ---- the row renderer ---------------------------------------------------------------- */

typedef struct rows_sink { srsw_image *img; uint32_t next, max_rows, calls; } rows_sink;

static int rows_copy(void *user, uint32_t y, uint32_t rows, const uint8_t *px, size_t stride) {
    rows_sink *s = user;
    assert_int_equal(y, s->next);
    assert_true(rows >= 1 && y + rows <= s->img->height);
    if (s->max_rows) assert_true(rows <= s->max_rows);
    size_t rb = srsw_image_row_bytes(s->img->width, s->img->channels, s->img->bit_depth);
    assert_true(stride >= rb);
    for (uint32_t i = 0; i < rows; i++)
        memcpy((uint8_t *)s->img->pixels + (size_t)(y + i) * tu_stride(s->img), px + (size_t)i * stride, rb);
    s->next = y + rows;
    s->calls++;
    return 0;
}

static int rows_stop(void *user, uint32_t y, uint32_t rows, const uint8_t *px, size_t stride) {
    (void)y; (void)rows; (void)px; (void)stride;
    return ++*(int *)user >= 2;
}

/* Whole render and row render of the same request: identical. */
static void check_rows(srsw_decoder *d, uint32_t level, uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                       uint32_t max_rows, uint32_t C, uint32_t depth) {
    uint32_t ow, oh;
    assert_int_equal(srsw_decoder_render_size(d, level, x, y, w, h, &ow, &oh), SRSW_OK);
    srsw_image whole = tu_image_alloc(ow, oh, C, depth, 3 * (depth > 8 ? 2 : 1), 0);
    srsw_image strips = tu_image_alloc(ow, oh, C, depth, 0, 1);
    assert_int_equal(srsw_decoder_render(d, level, x, y, w, h, &whole), SRSW_OK);
    rows_sink s = {&strips, 0, max_rows, 0};
    assert_int_equal(srsw_decoder_render_rows(d, level, x, y, w, h, max_rows, rows_copy, &s), SRSW_OK);
    assert_int_equal(s.next, oh);
    if (tu_max_abs_diff(&whole, &strips) != 0)
        fail_msg("level %u region %u,%u,%u,%u strips of %u: differs from the whole render", level, x, y, w, h, max_rows);
    tu_image_free(&whole);
    tu_image_free(&strips);
}

static void test_render_rows(void **state) {
    (void)state;
    const struct { uint32_t w, h, c, depth; int tile, max_error; } cases[] = {
        {300, 200, 3, 8, 64, -1}, {97, 131, 1, 12, 32, 2}, {80, 45, 4, 8, 0, -1}, {40, 300, 2, 16, 16, 0}};
    const uint32_t heights[] = {0, 1, 7, 64, 1000};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        srsw_image im = tu_image_make(cases[k].w, cases[k].h, cases[k].c, cases[k].depth, 11 + k, TU_MIXED);
        size_t n;
        uint8_t *f = encode(&im, 80, cases[k].max_error, cases[k].tile, &n);
        /* prefixes: a third, two thirds, all */
        for (int part = 1; part <= 3; part++) {
            srsw_decoder *d;
            srsw_decode_options o;
            srsw_decode_options_default(&o);
            o.threads = part == 2 ? 1 : 2;
            assert_int_equal(srsw_decoder_create(&o, NULL, &d), SRSW_OK);
            assert_int_equal(srsw_decoder_feed(d, f, n * (size_t)part / 3), SRSW_OK);
            srsw_info info;
            assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
            for (uint32_t level = 0; level <= info.levels && level <= 2; level++)
                for (size_t hi = 0; hi < sizeof heights / sizeof heights[0]; hi++) {
                    check_rows(d, level, 0, 0, 0, 0, heights[hi], cases[k].c, cases[k].depth);
                    check_rows(d, level, cases[k].w / 3, cases[k].h / 4, cases[k].w / 2 + 1, cases[k].h / 2 + 3,
                               heights[hi], cases[k].c, cases[k].depth);
                }
            /* a callback that stops the render */
            int calls = 0;
            assert_int_equal(srsw_decoder_render_rows(d, 0, 0, 0, 0, 0, 1, rows_stop, &calls), SRSW_EIO);
            assert_int_equal(calls, 2);
            assert_int_equal(srsw_decoder_render_rows(d, 0, 0, 0, 0, 0, 1, NULL, NULL), SRSW_EINVAL);
            srsw_decoder_destroy(d);
        }
        srsw_free(NULL, f);
        tu_image_free(&im);
    }
}

/* The row renderer under every limit, with one and two threads: two tile
 * rows may be on the threads at once (the next starts before this one is
 * waited for), and a worker that finds no memory for a tile sends its
 * row back to one worker while the next row is still out: the rows come
 * out the same, or the render says SRSW_ENOMEM, and the allocator never
 * sees more than the limit.  (Steps of 2 %: the window in which a second
 * worker starts but a tile's small buffers do not fit beside it is narrow;
 * these steps land in it, with the next row out, as a probe showed.) */
static void test_render_rows_limits(void **state) {
    (void)state;
    srsw_image im = tu_image_make(300, 200, 3, 8, 9, TU_MIXED);
    size_t n;
    uint8_t *f = encode(&im, 75, -1, 32, &n);
    srsw_image ref;
    assert_int_equal(srsw_decode(f, n, NULL, NULL, 0, &ref), SRSW_OK);
    int ok_seen[3] = {0, 0, 0};
    for (uint64_t limit = 4096; limit <= ((uint64_t)16 << 20); limit = limit * 51 / 50) {
        for (int threads = 1; threads <= 2; threads++) {
            tu_counting c = {0, 0, 0};
            srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c};
            srsw_decode_options o = limited(limit, threads);
            srsw_decoder *d;
            int rc = srsw_decoder_create(&o, &a, &d);
            if (rc == SRSW_ENOMEM) continue;
            assert_int_equal(rc, SRSW_OK);
            rc = srsw_decoder_feed(d, f, n);
            if (rc == SRSW_OK) {
                srsw_image out = tu_image_alloc(300, 200, 3, 8, 0, 1);
                rows_sink s = {&out, 0, 0, 0};
                rc = srsw_decoder_render_rows(d, 0, 0, 0, 0, 0, 0, rows_copy, &s);
                if (rc == SRSW_OK) {
                    ok_seen[threads] = 1;
                    assert_int_equal(s.next, 200);
                    assert_int_equal(tu_max_abs_diff(&ref, &out), 0);
                }
                tu_image_free(&out);
            }
            if (rc != SRSW_OK && rc != SRSW_ENOMEM) fail_msg("limit %llu: %s", (unsigned long long)limit, srsw_strerror(rc));
            srsw_decoder_destroy(d);
            if (c.peak > limit) fail_msg("limit %llu, %d threads: the allocator saw %zu bytes at once",
                                         (unsigned long long)limit, threads, c.peak);
            assert_int_equal(c.live, 0);
        }
    }
    assert_true(ok_seen[1] && ok_seen[2]);
    srsw_free(NULL, ref.pixels);
    srsw_free(NULL, f);
    tu_image_free(&im);
}

/* The row renderer holds one tile row of the image, not the image. */
static void test_render_rows_memory(void **state) {
    (void)state;
    srsw_image im = tu_image_make(2048, 1024, 3, 8, 5, TU_SMOOTH);
    size_t n;
    uint8_t *f = encode(&im, 75, -1, 128, &n);
    tu_counting c = {0, 0, 0};
    srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c};
    srsw_decode_options o;
    srsw_decode_options_default(&o);
    o.threads = 1;
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(&o, &a, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    srsw_image out = tu_image_alloc(2048, 1024, 3, 8, 0, 1);
    rows_sink s = {&out, 0, 0, 0};
    assert_int_equal(srsw_decoder_render_rows(d, 0, 0, 0, 0, 0, 0, rows_copy, &s), SRSW_OK);
    assert_int_equal(s.calls, 8);  /* one call per tile row */
    size_t raw = (size_t)2048 * 1024 * 3;
    print_message("2048x1024 RGB, tile 128, rows: decoder peak %.2f MiB (image %.2f MiB, file %.2f MiB)\n",
                  c.peak / 1048576.0, raw / 1048576.0, n / 1048576.0);
    /* coded bytes + one strip of 128 rows (1/8 of the image) + one tile's
     * working set (~1 MiB), well below the image */
    assert_true(c.peak < n + raw / 3);
    assert_true(tu_psnr(&im, &out) > 30.0);
    srsw_decoder_destroy(d);
    tu_image_free(&out);
    tu_image_free(&im);
    srsw_free(NULL, f);
}

/* srsw_decoder_keep_region: the region's renders are those of a decoder
 * that kept everything, fed in any pieces; the tiles outside are empty;
 * their bytes are still checked (a flipped byte in a dropped tile is a CRC
 * error); the decoder holds about the region's share of the file; it must
 * be asked before the tile data. */
static void test_keep_region(void **state) {
    (void)state;
    srsw_image im = tu_image_make(640, 384, 3, 8, 17, TU_MIXED);
    for (int mode = 0; mode < 2; mode++) {
        size_t n;
        uint8_t *f = encode(&im, 80, mode ? 1 : -1, 64, &n);
        /* tiles 5..6 x 2..3 of 10 x 6: away from the test image's detailed
         * top-left corner, whose six tiles hold well over half of the file
         * (so that "4 tiles of 60" means a small part of it) */
        const uint32_t rx = 330, ry = 170, rw = 100, rh = 50;
        const size_t pieces[] = {n, 1000, 7};
        for (size_t pi = 0; pi < sizeof pieces / sizeof pieces[0]; pi++) {
            tu_counting c = {0, 0, 0}, ca = {0, 0, 0};
            srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c}, aa = {tu_cnt_alloc, tu_cnt_release, &ca};
            srsw_decoder *all, *kept;
            assert_int_equal(srsw_decoder_create(NULL, &aa, &all), SRSW_OK);
            assert_int_equal(srsw_decoder_create(NULL, &a, &kept), SRSW_OK);
            assert_int_equal(srsw_decoder_keep_region(kept, 1, 2, 3, 0), SRSW_EINVAL);
            assert_int_equal(srsw_decoder_keep_region(kept, rx, ry, rw, rh), SRSW_OK);
            assert_int_equal(srsw_decoder_feed(all, f, n), SRSW_OK);
            for (size_t pos = 0; pos < n; pos += pieces[pi]) {
                size_t k = n - pos < pieces[pi] ? n - pos : pieces[pi];
                assert_int_equal(srsw_decoder_feed(kept, f + pos, k), SRSW_OK);
            }
            assert_int_equal(srsw_decoder_keep_region(kept, 0, 0, 0, 0), SRSW_EINVAL);
            srsw_info ia, ik;
            assert_int_equal(srsw_decoder_info(all, &ia), SRSW_OK);
            assert_int_equal(srsw_decoder_info(kept, &ik), SRSW_OK);
            assert_int_equal(ik.complete, 1);
            assert_int_equal(ik.levels_complete, ia.levels_complete);
            /* 4 of 60 tiles kept: the bytes held are a fraction of the file */
            if (pi == 0)
                print_message("keep_region, %s: %zu of %zu bytes held (file %zu)\n", mode ? "max_error 1" : "q80",
                              c.peak, ca.peak, n);
            assert_true(c.peak + n / 2 < ca.peak);
            for (uint32_t level = 0; level <= 2; level++) {
                uint32_t ow, oh;
                assert_int_equal(srsw_decoder_render_size(kept, level, rx, ry, rw, rh, &ow, &oh), SRSW_OK);
                srsw_image x = tu_image_alloc(ow, oh, 3, 8, 0, 1), y = tu_image_alloc(ow, oh, 3, 8, 0, 1);
                assert_int_equal(srsw_decoder_render(all, level, rx, ry, rw, rh, &x), SRSW_OK);
                assert_int_equal(srsw_decoder_render(kept, level, rx, ry, rw, rh, &y), SRSW_OK);
                assert_int_equal(tu_max_abs_diff(&x, &y), 0);
                tu_image_free(&x);
                tu_image_free(&y);
            }
            /* a tile outside (the first) renders as the empty tile */
            srsw_image e = tu_image_alloc(10, 10, 3, 8, 0, 1);
            assert_int_equal(srsw_decoder_render(kept, 0, 0, 0, 10, 10, &e), SRSW_OK);
            for (uint32_t i = 0; i < 300; i++) assert_int_equal(((uint8_t *)e.pixels)[i], 128);
            tu_image_free(&e);
            srsw_decoder_destroy(all);
            srsw_decoder_destroy(kept);
            assert_int_equal(c.live, 0);
        }
        /* a flipped byte in the last tile's finest segment (a dropped tile) */
        uint8_t *g = malloc(n);
        memcpy(g, f, n);
        g[n - 12 - 4 - 1] ^= 0x10;   /* before IEND (12 bytes) and the LEVL CRC: the last tile's last byte */
        srsw_decoder *kept;
        assert_int_equal(srsw_decoder_create(NULL, NULL, &kept), SRSW_OK);
        assert_int_equal(srsw_decoder_keep_region(kept, rx, ry, rw, rh), SRSW_OK);
        assert_int_equal(srsw_decoder_feed(kept, g, n), SRSW_ECRC);
        srsw_error_info ei;
        assert_int_equal(srsw_decoder_error(kept, &ei), SRSW_OK);
        assert_int_equal(ei.tile, 59);
        srsw_decoder_destroy(kept);
        free(g);
        srsw_free(NULL, f);
    }
    tu_image_free(&im);
}

/* srsw_decoder_set_tile_reader: the file read again at render time. */
typedef struct file_src { const uint8_t *p; size_t n; int fail, calls; } file_src;

static int read_file_at(void *user, uint64_t off, uint8_t *buf, size_t size) {
    file_src *fs = user;
    __atomic_add_fetch(&fs->calls, 1, __ATOMIC_SEQ_CST);
    if (fs->fail || off > fs->n || size > fs->n - off) return 1;
    memcpy(buf, fs->p + off, size);
    return 0;
}

/* With a tile reader the decoder holds the index, not the tile data: its
 * renders (every level, regions, rows) are those of a decoder that kept
 * everything; a tu_failing reader, or a file changed since it was fed, makes
 * the render fail with SRSW_EIO. */
static void test_tile_reader(void **state) {
    (void)state;
    srsw_image im = tu_image_make(640, 384, 3, 8, 29, TU_MIXED);
    for (int mode = 0; mode < 2; mode++) {
        size_t n;
        uint8_t *f = encode(&im, 80, mode ? 1 : -1, 64, &n);
        tu_counting c = {0, 0, 0}, ca = {0, 0, 0};
        srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c}, aa = {tu_cnt_alloc, tu_cnt_release, &ca};
        file_src fs = {f, n, 0, 0};
        srsw_decoder *all, *rd;
        assert_int_equal(srsw_decoder_create(NULL, &aa, &all), SRSW_OK);
        assert_int_equal(srsw_decoder_create(NULL, &a, &rd), SRSW_OK);
        assert_int_equal(srsw_decoder_set_tile_reader(rd, read_file_at, &fs), SRSW_OK);
        assert_int_equal(srsw_decoder_feed(all, f, n), SRSW_OK);
        size_t all_fed = ca.peak;
        for (size_t pos = 0; pos < n; pos += 999)
            assert_int_equal(srsw_decoder_feed(rd, f + pos, n - pos < 999 ? n - pos : 999), SRSW_OK);
        assert_int_equal(srsw_decoder_set_tile_reader(rd, NULL, NULL), SRSW_EINVAL);
        size_t fed_peak = c.peak;
        assert_int_equal(fs.calls, 0);
        const uint32_t reg[][4] = {{0, 0, 0, 0}, {70, 60, 100, 50}, {600, 300, 40, 84}};
        for (size_t k = 0; k < sizeof reg / sizeof reg[0]; k++)
            for (uint32_t level = 0; level <= 2; level++) {
                uint32_t ow, oh;
                assert_int_equal(srsw_decoder_render_size(rd, level, reg[k][0], reg[k][1], reg[k][2], reg[k][3], &ow, &oh),
                                 SRSW_OK);
                srsw_image x = tu_image_alloc(ow, oh, 3, 8, 0, 1), y = tu_image_alloc(ow, oh, 3, 8, 0, 1);
                assert_int_equal(srsw_decoder_render(all, level, reg[k][0], reg[k][1], reg[k][2], reg[k][3], &x), SRSW_OK);
                assert_int_equal(srsw_decoder_render(rd, level, reg[k][0], reg[k][1], reg[k][2], reg[k][3], &y), SRSW_OK);
                assert_int_equal(tu_max_abs_diff(&x, &y), 0);
                tu_image_free(&x);
                tu_image_free(&y);
            }
        assert_true(fs.calls > 0);
        print_message("tile reader, %s: %zu bytes held once fed, %zu for a decoder that keeps the data (file %zu)\n",
                      mode ? "max_error 1" : "q80", fed_peak, all_fed, n);
        assert_true(fed_peak + n / 2 < all_fed);
        srsw_image out = tu_image_alloc(640, 384, 3, 8, 0, 1);
        fs.fail = 1;
        assert_int_equal(srsw_decoder_render(rd, 0, 0, 0, 0, 0, &out), SRSW_EIO);
        fs.fail = 0;
        uint8_t *g = malloc(n);
        memcpy(g, f, n);
        g[n - 12 - 4 - 1] ^= 1;   /* the file changed under the decoder */
        fs.p = g;
        assert_int_equal(srsw_decoder_render(rd, 0, 0, 0, 0, 0, &out), SRSW_EIO);
        fs.p = f;
        assert_int_equal(srsw_decoder_render(rd, 0, 0, 0, 0, 0, &out), SRSW_OK);
        free(g);
        tu_image_free(&out);
        srsw_decoder_destroy(all);
        srsw_decoder_destroy(rd);
        assert_int_equal(c.live, 0);
        srsw_free(NULL, f);
    }
    tu_image_free(&im);
}

/* Peak bytes of a decoder with `threads` that renders (x, y, w, h). */
static size_t render_peak(const uint8_t *f, size_t n, int threads, uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
    tu_counting c = {0, 0, 0};
    srsw_allocator a = {tu_cnt_alloc, tu_cnt_release, &c};
    srsw_decode_options o;
    srsw_decode_options_default(&o);
    o.threads = threads;
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(&o, &a, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    uint32_t ow, oh;
    assert_int_equal(srsw_decoder_render_size(d, 0, x, y, w, h, &ow, &oh), SRSW_OK);
    srsw_image out = tu_image_alloc(ow, oh, 3, 8, 0, 1);
    assert_int_equal(srsw_decoder_render(d, 0, x, y, w, h, &out), SRSW_OK);
    tu_image_free(&out);
    srsw_decoder_destroy(d);
    return c.peak;
}

/* A region smaller than a worker's coefficients renders on one worker
 * whatever the threads (a second would double the working set); the whole
 * image takes two. */
static void test_small_region_one_worker(void **state) {
    (void)state;
    srsw_image im = tu_image_make(1024, 512, 3, 8, 23, TU_SMOOTH);
    size_t n;
    uint8_t *f = encode(&im, 75, -1, 256, &n);
    /* 256 x 256 over 4 tiles: 192 KiB of output, 768 KiB of coefficients a worker */
    size_t one = render_peak(f, n, 1, 128, 128, 256, 256), two = render_peak(f, n, 2, 128, 128, 256, 256);
    size_t whole1 = render_peak(f, n, 1, 0, 0, 0, 0), whole2 = render_peak(f, n, 2, 0, 0, 0, 0);
    print_message("region peak %zu / %zu bytes (1 / 2 threads), whole image %zu / %zu\n", one, two, whole1, whole2);
    assert_true(two < one + (one >> 3));       /* the pool's stack at most */
    assert_true(whole2 > whole1 + (512 << 10)); /* a second worker's buffers */
    srsw_free(NULL, f);
    tu_image_free(&im);
}

/* ---- the encoder under tu_failing allocations ---------------------------------------- */


/* Every allocation of an encode may fail: the encode then reports
 * SRSW_ENOMEM, or (when that allocation had a way around it) gives exactly
 * the bytes of an undisturbed encode, never a different file.  (rsw 1.0's
 * tile_synthesis_norm answered 1.0 when its buffers could not be had, and
 * the encoder went on with wrong steps.) */
static void test_encoder_allocation_failures(void **state) {
    (void)state;
    srsw_image im = tu_image_make(70, 50, 3, 8, 21, TU_MIXED);
    for (int mode = 0; mode < 2; mode++) {
        srsw_encode_options o = tu_opts(75, mode ? 1 : -1, -2, 32, 1);
        uint8_t *ref;
        size_t nref;
        assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &ref, &nref, NULL), SRSW_OK);
        unsigned long total = 0;
        for (unsigned long k = 1;; k++) {
            tu_failing f;
            memset(&f, 0, sizeof f);
            f.fail_at = k;
            srsw_allocator a = {tu_fail_alloc, tu_fail_release, &f};
            uint8_t *out = NULL;
            size_t n = 0;
            int rc = srsw_encode(&im, &o, NULL, 0, &a, &out, &n, NULL);
            if (rc == SRSW_OK) {
                if (n != nref || memcmp(out, ref, n) != 0)
                    fail_msg("mode %d: allocation %lu failed and the encode gave other bytes", mode, k);
                srsw_free(&a, out);
            } else {
                if (rc != SRSW_ENOMEM) fail_msg("mode %d: allocation %lu failed: %s", mode, k, srsw_strerror(rc));
                assert_null(out);
            }
            assert_int_equal(f.c.live, 0);
            if (f.n < k) { total = k - 1; break; }   /* no allocation k: every one was tried */
        }
        print_message("encode %s: each of its %lu allocations failed in turn\n", mode ? "max_error 1" : "q75", total);
        srsw_free(NULL, ref);
    }
    tu_image_free(&im);
}

/* ---- API edges ----------------------------------------------------------------------- */

/* Stage times: the encoder's stats and srsw_decoder_times account for the
 * work done (zero before it, positive after, the bound stage only for
 * bounded files), sum over the workers, and refuse NULL. */
static void test_stage_times(void **state) {
    (void)state;
    srsw_image im = tu_image_make(300, 200, 3, 8, 5, TU_MIXED);
    for (int bounded = 0; bounded < 2; bounded++) {
        srsw_encode_options o = tu_opts(80, bounded ? 2 : -1, -2, 64, 2);
        srsw_encode_stats st;
        uint8_t *f = NULL;
        size_t n;
        assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &f, &n, &st), SRSW_OK);
        assert_true(st.transform_seconds > 0 && st.entropy_seconds > 0);
        assert_true(bounded ? st.bound_seconds > 0 : st.bound_seconds == 0);
        assert_true(st.reserved[0] == 0);
        srsw_decoder *d;
        srsw_decode_options dopt;
        srsw_decode_options_default(&dopt);
        assert_int_equal(srsw_decoder_create(&dopt, NULL, &d), SRSW_OK);
        srsw_decode_times t;
        assert_int_equal(srsw_decoder_times(d, &t), SRSW_OK);
        assert_true(t.entropy == 0 && t.transform == 0 && t.output == 0);
        assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
        srsw_image out = tu_image_alloc(im.width, im.height, im.channels, im.bit_depth, 0, 1);
        assert_int_equal(srsw_decoder_render(d, 0, 0, 0, 0, 0, &out), SRSW_OK);
        assert_int_equal(srsw_decoder_times(d, &t), SRSW_OK);
        assert_true(t.entropy > 0 && t.transform > 0 && t.output > 0);
        for (int i = 0; i < 5; i++) assert_true(t.reserved[i] == 0);
        /* a second render adds to them */
        srsw_decode_times t2;
        assert_int_equal(srsw_decoder_render(d, 0, 0, 0, 0, 0, &out), SRSW_OK);
        assert_int_equal(srsw_decoder_times(d, &t2), SRSW_OK);
        assert_true(t2.entropy > t.entropy && t2.transform > t.transform);
        assert_int_equal(srsw_decoder_times(NULL, &t), SRSW_EINVAL);
        assert_int_equal(srsw_decoder_times(d, NULL), SRSW_EINVAL);
        srsw_decoder_destroy(d);
        tu_image_free(&out);
        free(f);
    }
    tu_image_free(&im);
}

static void test_api_edges(void **state) {
    (void)state;
    srsw_image im = tu_image_make(40, 30, 1, 7, 3, TU_SMOOTH);
    srsw_encode_options o = tu_opts(75, -1, -2, -2, 1);
    uint8_t *f;
    size_t n;
    /* an allocator with one hook of two */
    tu_counting c = {0, 0, 0};
    srsw_allocator half = {tu_cnt_alloc, NULL, &c}, other = {NULL, tu_cnt_release, &c};
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, &half, &d), SRSW_EINVAL);
    assert_int_equal(srsw_decoder_create(NULL, &other, &d), SRSW_EINVAL);
    assert_int_equal(srsw_encode(&im, &o, NULL, 0, &half, &f, &n, NULL), SRSW_EINVAL);
    assert_int_equal(c.calls, 0);
    /* metadata without data */
    srsw_metadata m;
    memset(&m, 0, sizeof m);
    m.kind = SRSW_META_EXIF;
    m.size = 100000;
    assert_int_equal(srsw_encode(&im, &o, &m, 1, NULL, &f, &n, NULL), SRSW_EINVAL);
    m.size = 0;
    assert_int_equal(srsw_encode(&im, &o, &m, 1, NULL, &f, &n, NULL), SRSW_OK);
    srsw_free(NULL, f);
    /* quality is ignored, whatever it is, when max_error is set */
    o.quality = 0;
    o.max_error = 2;
    assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
    srsw_free(NULL, f);
    o.max_error = -1;
    assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_EINVAL);
    /* samples above the declared depth are refused, not clipped */
    o.quality = 75;
    tu_set(&im, 5, 5, 0, 200);
    assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_EINVAL);
    tu_set(&im, 5, 5, 0, 127);
    assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
    /* effort: the fast bounded encode keeps the bound, and the full search
     * never gives a larger file (the fast one is one of its three trials) */
    {
        srsw_image g = tu_image_make(120, 90, 3, 8, 8, TU_MIXED);
        srsw_encode_options fo = tu_opts(75, 2, -2, -2, 1);
        uint8_t *fast, *full;
        size_t nfast, nfull;
        fo.effort = SRSW_EFFORT_FAST;
        assert_int_equal(srsw_encode(&g, &fo, NULL, 0, NULL, &fast, &nfast, NULL), SRSW_OK);
        fo.effort = 0;
        assert_int_equal(srsw_encode(&g, &fo, NULL, 0, NULL, &full, &nfull, NULL), SRSW_OK);
        assert_true(nfull <= nfast);
        srsw_image back;
        assert_int_equal(srsw_decode(fast, nfast, NULL, NULL, 0, &back), SRSW_OK);
        assert_true(tu_max_abs_diff(&g, &back) <= 2);
        srsw_free(NULL, back.pixels);
        srsw_free(NULL, fast);
        fo.effort = 7;
        assert_int_equal(srsw_encode(&g, &fo, NULL, 0, NULL, &fast, &nfast, NULL) == SRSW_EINVAL, 1);
        srsw_free(NULL, full);
        tu_image_free(&g);
    }
    /* a bad signature: the error record names no chunk */
    {
        srsw_decoder *dd;
        assert_int_equal(srsw_decoder_create(NULL, NULL, &dd), SRSW_OK);
        assert_int_equal(srsw_decoder_feed(dd, (const uint8_t *)"not an rsw", 10), SRSW_ESIGNATURE);
        srsw_error_info e;
        assert_int_equal(srsw_decoder_error(dd, &e), SRSW_OK);
        assert_int_equal(e.code, SRSW_ESIGNATURE);
        assert_string_equal(e.chunk, "");
        assert_int_equal(e.tile, -1);
        srsw_decoder_destroy(dd);
    }
    /* 0 means "no limit" for every decoder limit */
    srsw_decode_options dopt;
    memset(&dopt, 0, sizeof dopt);
    srsw_image out;
    assert_int_equal(srsw_decode(f, n, &dopt, NULL, 0, &out), SRSW_OK);
    srsw_free(NULL, out.pixels);
    srsw_free(NULL, f);
    tu_image_free(&im);
}

/* LEVL chunks of one file after the HEAD of another: refused at the first
 * LEVL, whose stream id does not match, even when the two headers are
 * identical but for it (same size, same options, other pixels). */
static size_t head_end(const uint8_t *f) { return RSW_SIG_LEN + 12 + rd32(f + RSW_SIG_LEN); }

static void test_spliced_chunks(void **state) {
    (void)state;
    srsw_image a = tu_image_make(96, 64, 3, 8, 1, TU_MIXED), b = tu_image_make(96, 64, 3, 8, 2, TU_MIXED);
    const int qa[2] = {30, 75}, qb[2] = {90, 75};
    for (int k = 0; k < 2; k++) {
        size_t na, nb;
        uint8_t *fa = encode(&a, qa[k], -1, 0, &na), *fb = encode(k ? &b : &a, qb[k], -1, 0, &nb);
        size_t ha = head_end(fa), hb = head_end(fb);
        if (k == 1) {
            assert_int_equal(ha, hb);
            /* the headers differ in the stream id (bytes 28..31) only */
            assert_int_equal(memcmp(fa + RSW_SIG_LEN + 8, fb + RSW_SIG_LEN + 8, 28), 0);
        }
        uint8_t *g = malloc(ha + nb - hb);
        assert_non_null(g);
        memcpy(g, fa, ha);
        memcpy(g + ha, fb + hb, nb - hb);
        srsw_image out;
        assert_int_equal(srsw_decode(g, ha + nb - hb, NULL, NULL, 0, &out), SRSW_ECORRUPT);
        assert_null(out.pixels);
        srsw_decoder *d;
        assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
        assert_int_equal(srsw_decoder_feed(d, g, ha + nb - hb), SRSW_ECORRUPT);
        srsw_error_info e;
        assert_int_equal(srsw_decoder_error(d, &e), SRSW_OK);
        assert_string_equal(e.chunk, "LEVL");
        assert_int_equal(e.offset, ha);
        print_message("spliced (q%d head, q%d data): %s\n", qa[k], qb[k], e.message);
        srsw_decoder_destroy(d);
        free(g);
        srsw_free(NULL, fa);
        srsw_free(NULL, fb);
    }
    tu_image_free(&a);
    tu_image_free(&b);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bomb_is_bounded),
        cmocka_unit_test(test_limits_hold),
        cmocka_unit_test(test_render_rows),
        cmocka_unit_test(test_render_rows_memory),
        cmocka_unit_test(test_render_rows_limits),
        cmocka_unit_test(test_keep_region),
        cmocka_unit_test(test_small_region_one_worker),
        cmocka_unit_test(test_tile_reader),
        cmocka_unit_test(test_api_edges),
        cmocka_unit_test(test_stage_times),
        cmocka_unit_test(test_encoder_allocation_failures),
        cmocka_unit_test(test_spliced_chunks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
