/* test_progressive.c - the incremental decoder on prefixes of a file.
 *
 * A small file (40x30 RGB, tile 16, levels 3; lossy and error-bounded) is
 * parsed here independently (chunks, LEVL tables) to know where every tile
 * segment ends.  Then:
 *   - every prefix 0..N fed to a fresh decoder is accepted; info is
 *     ENEEDMORE until HEAD is complete, then the progress it reports is the
 *     one the layout implies, and the render equals, bit for bit, a
 *     reference reconstruction made with the internal API (seg_decode +
 *     tile_reconstruct with each tile's own number of segments);
 *   - srsw_decode of a prefix (allow_truncated) gives the same image and
 *     SRSW_ETRUNCATED; at each segment boundary that is the file with its
 *     later LEVL chunks missing;
 *   - feeding one byte at a time (or in random pieces) equals one piece;
 *   - region renders equal the same rectangle of the full render at levels
 *     0..3, and level-K renders have the size srsw_decoder_render_size says;
 *   - a damaged segment stops the decoder with ECRC, keeping what it had;
 *   - on corpus photos (skipped when absent) the PSNR after each level
 *     boundary never decreases. */
#include "test_util.h"
#include "segment.h"
#include "image_io.h"

/* ---- file layout, parsed independently ------------------------------------- */

typedef struct tseg { size_t start, end; } tseg;  /* file offsets of a tile segment's bytes */

typedef struct layout {
    const uint8_t *f;
    size_t n;
    size_t head_off, head_len, head_end;  /* HEAD payload offset/length; end of its chunk */
    rsw_header h;
    uint32_t nt, nseg;
    tseg seg[32][64];                     /* [segment][tile] */
    size_t levl_end[32];                  /* end of each LEVL chunk (after its CRC) */
} layout;

static void parse_layout(layout *L, const uint8_t *f, size_t n) {
    memset(L, 0, sizeof *L);
    L->f = f; L->n = n;
    size_t pos = RSW_SIG_LEN;
    uint32_t s = 0;
    while (pos + 12 <= n) {
        uint32_t len = rd32(f + pos);
        const uint8_t *type = f + pos + 4, *d = f + pos + 8;
        assert_true(pos + 12 + len <= n);
        if (chunk_is(type, "HEAD")) {
            L->head_off = pos + 8; L->head_len = len; L->head_end = pos + 12 + len;
            assert_int_equal(header_parse(&L->h, d, len), SRSW_OK);
            L->nt = L->h.tiles_x * L->h.tiles_y;
            L->nseg = L->h.nsegments;
            assert_true(L->nt <= 64 && L->nseg <= 32);
        } else if (chunk_is(type, "LEVL")) {
            assert_int_equal(d[0], s);
            size_t hl = levl_header_size(&L->h);
            size_t at = pos + 8 + hl + 8 * (size_t)L->nt;
            for (uint32_t t = 0; t < L->nt; t++) {
                uint32_t sl = rd32(d + hl + 8 * t);
                L->seg[s][t].start = at;
                L->seg[s][t].end = at + sl;
                at += sl;
            }
            assert_int_equal(at, pos + 8 + len);
            L->levl_end[s] = pos + 12 + len;
            s++;
        }
        pos += 12 + len;
    }
    assert_int_equal(pos, n);
    assert_int_equal(s, L->nseg);
}

/* Segments of tile t complete within the first p bytes. */
static uint32_t segs_at(const layout *L, uint32_t t, size_t p) {
    uint32_t k = 0;
    while (k < L->nseg && L->seg[k][t].end <= p &&
           (L->seg[k][t].end > L->seg[k][t].start || L->seg[k][t].start <= p))
        k++;
    return k;
}

/* Level-K offset of tile i along an axis of full length F, tile size T. */
static uint32_t axis_base(uint32_t F, uint32_t T, uint32_t K, uint32_t i) {
    uint32_t b = 0;
    for (uint32_t j = 0; j < i; j++) b += tile_axis_len(SD_CUBIC, F - j * T < T ? F - j * T : T, K);
    return b;
}

/* Reference: tiles decoded with the internal API. */
typedef struct reference {
    const layout *L;
    srsw_mem mem;
    tf_cache tc;
    tile_scratch scr;
    tile_state ts[64];
} reference;

static void ref_init(reference *R, const layout *L) {
    memset(R, 0, sizeof *R);
    R->L = L;
    mem_init(&R->mem, NULL, 0);
    tf_cache_init(&R->tc, &R->mem);
    tile_scratch_init(&R->scr, &R->mem);
    for (uint32_t t = 0; t < L->nt; t++) assert_int_equal(tile_state_init(&R->ts[t], &L->h, t, &R->mem), SRSW_OK);
}

/* Bring every tile to the segments complete in the first p bytes. */
static void ref_advance(reference *R, size_t p) {
    const layout *L = R->L;
    for (uint32_t t = 0; t < L->nt; t++) {
        uint32_t want = segs_at(L, t, p);
        while (R->ts[t].segs_done < want) {
            uint32_t s = R->ts[t].segs_done;
            const tseg *g = &L->seg[s][t];
            assert_int_equal(seg_decode(&L->h, &R->ts[t], s, L->f + g->start, g->end - g->start, &R->mem, NULL), SRSW_OK);
        }
    }
}

/* The whole image at level K from the first nsegs[t] segments of tile t
 * (nsegs NULL: what each tile has). */
static srsw_image ref_render(reference *R, uint32_t K, const uint32_t *nsegs) {
    const rsw_header *h = &R->L->h;
    uint32_t W = axis_base(h->width, h->tile_size, K, h->tiles_x);
    uint32_t H = axis_base(h->height, h->tile_size, K, h->tiles_y);
    srsw_image im = tu_image_alloc(W, H, h->channels, h->bit_depth, 0, 1);
    for (uint32_t t = 0; t < R->L->nt; t++) {
        const tile_state *ts = &R->ts[t];
        uint32_t tw = tile_axis_len(SD_CUBIC, ts->w, K), th = tile_axis_len(SD_CUBIC, ts->h, K);
        int32_t *buf = malloc((size_t)tw * th * h->channels * sizeof *buf);
        assert_non_null(buf);
        uint32_t k = nsegs ? nsegs[t] : ts->segs_done;
        assert_int_equal(tile_reconstruct(h, ts, &R->tc, K, k, buf, &R->scr), SRSW_OK);
        uint32_t tx = t % h->tiles_x, ty = t / h->tiles_x;
        uint32_t bx = axis_base(h->width, h->tile_size, K, tx), by = axis_base(h->height, h->tile_size, K, ty);
        for (uint32_t y = 0; y < th; y++)
            for (uint32_t x = 0; x < tw; x++)
                for (uint32_t c = 0; c < h->channels; c++)
                    tu_set(&im, bx + x, by + y, c, (uint32_t)buf[((size_t)y * tw + x) * h->channels + c]);
        free(buf);
    }
    return im;
}

static void ref_free(reference *R) {
    for (uint32_t t = 0; t < R->L->nt; t++) tile_state_free(&R->ts[t], &R->mem);
    tf_cache_free(&R->tc);
    tile_scratch_free(&R->scr);
    assert_int_equal(R->mem.in_use, 0);
}

/* ---- decoder helpers ------------------------------------------------------------ */

static srsw_decoder *feed_new(const uint8_t *f, size_t n, size_t piece) {
    srsw_decoder *d;
    srsw_decode_options o;
    srsw_decode_options_default(&o);
    o.threads = 1;
    assert_int_equal(srsw_decoder_create(&o, NULL, &d), SRSW_OK);
    if (piece == 0) piece = n ? n : 1;
    for (size_t i = 0; i < n; i += piece) {
        int rc = srsw_decoder_feed(d, f + i, n - i < piece ? n - i : piece);
        if (rc) fail_msg("feed of %zu bytes (piece %zu at %zu) returned %d (%s)", n, piece, i, rc, srsw_strerror(rc));
    }
    return d;
}

static srsw_image render(srsw_decoder *d, uint32_t K, uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
    srsw_info info;
    assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
    uint32_t ow, oh;
    assert_int_equal(srsw_decoder_render_size(d, K, x, y, w, h, &ow, &oh), SRSW_OK);
    srsw_image im = tu_image_alloc(ow, oh, info.channels, info.bit_depth, 0, 1);
    int rc = srsw_decoder_render(d, K, x, y, w, h, &im);
    if (rc) fail_msg("render level %u (%u,%u %ux%u) returned %d (%s)", K, x, y, w, h, rc, srsw_strerror(rc));
    return im;
}

static uint8_t *make_file(int bounded, size_t *n) {
    srsw_image img = tu_image_make(40, 30, 3, 8, bounded ? 1001 : 1000, TU_MIXED);
    srsw_encode_options o = tu_opts(75, bounded ? 1 : -1, 3, 16, 1);
    uint8_t *f;
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, n, NULL), SRSW_OK);
    tu_image_free(&img);
    return f;
}

/* ---- tests ------------------------------------------------------------------------ */

static void check_every_prefix(int bounded) {
    size_t n;
    uint8_t *f = make_file(bounded, &n);
    layout L;
    parse_layout(&L, f, n);
    /* levels 3 asked for; the encoder may use fewer when a 16-sample tile
     * cannot split that often */
    assert_true(L.h.levels >= 2 && L.h.levels <= 3);
    assert_int_equal(L.nt, 6);
    assert_int_equal(L.nseg, L.h.levels + 1 + (uint32_t)bounded);
    reference R;
    ref_init(&R, &L);
    srsw_image ref = {0};
    uint32_t last_state = UINT32_MAX;
    size_t boundaries = 0;
    for (size_t p = 0; p <= n; p++) {
        srsw_decoder *d = feed_new(f, p, 0);
        srsw_info info;
        int rc = srsw_decoder_info(d, &info);
        srsw_image one;
        int rc1 = srsw_decode(f, p, NULL, NULL, 1, &one);
        if (p < L.head_end) {
            assert_int_equal(rc, SRSW_ENEEDMORE);
            uint32_t w, h;
            assert_int_equal(srsw_decoder_render_size(d, 0, 0, 0, 0, 0, &w, &h), SRSW_ENEEDMORE);
            assert_int_equal(rc1, SRSW_ETRUNCATED);
            assert_null(one.pixels);
            srsw_decoder_destroy(d);
            continue;
        }
        assert_int_equal(rc, SRSW_OK);
        assert_int_equal(info.width, 40);
        assert_int_equal(info.height, 30);
        assert_int_equal(info.segments, L.nseg);
        /* progress as the layout implies */
        uint32_t mn = L.nseg, nx = 0, state = 0;
        for (uint32_t t = 0; t < L.nt; t++) { uint32_t k = segs_at(&L, t, p); if (k < mn) mn = k; state = state * 7 + k; }
        for (uint32_t t = 0; t < L.nt; t++) nx += segs_at(&L, t, p) > mn;
        assert_int_equal(info.levels_complete, mn);
        assert_int_equal(info.tiles_complete_next, nx);
        assert_int_equal(info.complete, p == n);
        /* the render equals the reference for this state */
        if (state != last_state) {
            ref_advance(&R, p);
            tu_image_free(&ref);
            ref = ref_render(&R, 0, NULL);
            last_state = state;
        }
        srsw_image im = render(d, 0, 0, 0, 0, 0);
        if (tu_max_abs_diff(&im, &ref) != 0) fail_msg("prefix %zu of %zu: render differs from the reference", p, n);
        /* one-shot decode of the prefix */
        assert_int_equal(rc1, p == n ? SRSW_OK : SRSW_ETRUNCATED);
        assert_int_equal(tu_max_abs_diff(&one, &im), 0);
        srsw_free(NULL, one.pixels);
        if (p < n) {
            srsw_image strict;
            assert_int_equal(srsw_decode(f, p, NULL, NULL, 0, &strict), SRSW_ETRUNCATED);
            assert_null(strict.pixels);
        }
        /* at a LEVL chunk boundary every tile has exactly k segments: the
         * reference with nsegs = k for all tiles */
        for (uint32_t k = 0; k < L.nseg; k++)
            if (p == L.levl_end[k]) {
                uint32_t ns[64];
                for (uint32_t t = 0; t < L.nt; t++) ns[t] = k + 1;
                assert_int_equal(mn, k + 1);
                srsw_image rk = ref_render(&R, 0, ns);
                assert_int_equal(tu_max_abs_diff(&rk, &im), 0);
                tu_image_free(&rk);
                boundaries++;
            }
        tu_image_free(&im);
        srsw_decoder_destroy(d);
    }
    assert_int_equal(boundaries, L.nseg);
    tu_image_free(&ref);
    ref_free(&R);
    srsw_free(NULL, f);
}

static void test_every_prefix_lossy(void **state) { (void)state; check_every_prefix(0); }
static void test_every_prefix_bounded(void **state) { (void)state; check_every_prefix(1); }

static void test_piecewise_feeding(void **state) {
    (void)state;
    for (int bounded = 0; bounded < 2; bounded++) {
        size_t n;
        uint8_t *f = make_file(bounded, &n);
        srsw_image full = {0};
        assert_int_equal(srsw_decode(f, n, NULL, NULL, 0, &full), SRSW_OK);
        srsw_decoder *d = feed_new(f, n, 1);
        srsw_image im = render(d, 0, 0, 0, 0, 0);
        assert_int_equal(tu_max_abs_diff(&im, &full), 0);
        tu_image_free(&im);
        srsw_decoder_destroy(d);
        /* random piece sizes, including empty feeds */
        tu_rng r;
        tu_seed(&r, 1100 + (uint64_t)bounded);
        srsw_decoder *e;
        assert_int_equal(srsw_decoder_create(NULL, NULL, &e), SRSW_OK);
        for (size_t i = 0; i < n;) {
            size_t k = tu_below(&r, 40);
            if (k > n - i) k = n - i;
            assert_int_equal(srsw_decoder_feed(e, f + i, k), SRSW_OK);
            i += k;
        }
        assert_int_equal(srsw_decoder_feed(e, NULL, 0), SRSW_OK);
        im = render(e, 0, 0, 0, 0, 0);
        assert_int_equal(tu_max_abs_diff(&im, &full), 0);
        srsw_info info;
        assert_int_equal(srsw_decoder_info(e, &info), SRSW_OK);
        assert_int_equal(info.complete, 1);
        tu_image_free(&im);
        srsw_decoder_destroy(e);
        srsw_free(NULL, full.pixels);
        srsw_free(NULL, f);
    }
}

/* Level-K axis range covered by the full-size range [a, a+len) (len 0: all),
 * as a start in the level-K image and a length: per tile, the part
 * [floor(la n / m), ceil(lb n / m)) of its level-K line. */
static void axis_expect(uint32_t F, uint32_t T, uint32_t K, uint32_t a, uint32_t len, uint32_t *start, uint32_t *cnt) {
    if (len == 0) { a = 0; len = F; }
    uint32_t b = len > F - a ? F : a + len;
    uint32_t t0 = a / T, t1 = (b - 1) / T;
    *cnt = 0;
    *start = 0;  /* set below (t0 <= t1 always); said here for the compiler */
    for (uint32_t i = t0; i <= t1; i++) {
        uint32_t m = F - i * T < T ? F - i * T : T, nk = tile_axis_len(SD_CUBIC, m, K);
        uint32_t la = a > i * T ? a - i * T : 0, lb = b - i * T < m ? b - i * T : m;
        uint32_t lo = (uint32_t)((uint64_t)la * nk / m), hi = (uint32_t)(((uint64_t)lb * nk + m - 1) / m);
        if (hi <= lo) hi = lo + 1;
        if (hi > nk) { hi = nk; if (lo >= nk) lo = nk - 1; }
        if (i == t0) *start = axis_base(F, T, K, i) + lo;
        *cnt += hi - lo;
    }
}

static void test_regions(void **state) {
    (void)state;
    size_t n;
    uint8_t *f = make_file(0, &n);
    layout L;
    parse_layout(&L, f, n);
    const rsw_header *h = &L.h;
    /* a complete decoder and one that has only part of the file */
    size_t parts[2] = {n, L.levl_end[1] + (L.levl_end[2] - L.levl_end[1]) / 2};
    for (int pi = 0; pi < 2; pi++) {
        srsw_decoder *d = feed_new(f, parts[pi], 7);
        reference R;
        ref_init(&R, &L);
        ref_advance(&R, parts[pi]);
        for (uint32_t K = 0; K <= h->levels; K++) {
            srsw_image full = render(d, K, 0, 0, 0, 0);
            /* whole-image size at level K: the tiles' level-K sizes */
            assert_int_equal(full.width, axis_base(40, 16, K, h->tiles_x));
            assert_int_equal(full.height, axis_base(30, 16, K, h->tiles_y));
            srsw_image ref = ref_render(&R, K, NULL);
            assert_int_equal(tu_max_abs_diff(&full, &ref), 0);
            tu_image_free(&ref);
            /* wrong output sizes are refused */
            srsw_image bad = tu_image_alloc(full.width + 1, full.height, 3, 8, 0, 1);
            assert_int_equal(srsw_decoder_render(d, K, 0, 0, 0, 0, &bad), SRSW_EINVAL);
            tu_image_free(&bad);
            static const uint32_t rects[][4] = {
                {0, 0, 40, 30}, {0, 0, 1, 1}, {39, 29, 1, 1}, {5, 3, 10, 8}, {12, 10, 9, 9}, {15, 15, 2, 2},
                {16, 16, 16, 14}, {0, 20, 40, 5}, {30, 0, 100, 100}, {1, 1, 38, 28}, {17, 2, 3, 27}, {31, 14, 9, 3}};
            for (size_t i = 0; i < sizeof rects / sizeof rects[0]; i++) {
                const uint32_t *q = rects[i];
                srsw_image reg = render(d, K, q[0], q[1], q[2], q[3]);
                uint32_t sx, sy, cx, cy;
                axis_expect(40, 16, K, q[0], q[2], &sx, &cx);
                axis_expect(30, 16, K, q[1], q[3], &sy, &cy);
                assert_int_equal(reg.width, cx);
                assert_int_equal(reg.height, cy);
                if (K == 0) {
                    /* at full size the region is the rectangle itself, clipped */
                    assert_int_equal(sx, q[0]);
                    assert_int_equal(sy, q[1]);
                    assert_int_equal(reg.width, q[0] + q[2] > 40 ? 40 - q[0] : q[2]);
                    assert_int_equal(reg.height, q[1] + q[3] > 30 ? 30 - q[1] : q[3]);
                }
                if (!tu_equal_at(&full, sx, sy, &reg))
                    fail_msg("level %u region (%u,%u %ux%u): not the rectangle at (%u,%u) of the full render", K,
                             q[0], q[1], q[2], q[3], sx, sy);
                tu_image_free(&reg);
            }
            tu_image_free(&full);
        }
        /* argument errors */
        uint32_t w, hh;
        assert_int_equal(srsw_decoder_render_size(d, h->levels + 1, 0, 0, 0, 0, &w, &hh), SRSW_EINVAL);
        assert_int_equal(srsw_decoder_render_size(d, 0, 40, 0, 1, 1, &w, &hh), SRSW_EINVAL);
        assert_int_equal(srsw_decoder_render_size(d, 0, 0, 30, 1, 1, &w, &hh), SRSW_EINVAL);
        assert_int_equal(srsw_decoder_render_size(d, 0, 0, 0, 5, 0, &w, &hh), SRSW_EINVAL);
        assert_int_equal(srsw_decoder_render_size(d, 0, 0, 0, 0, 5, &w, &hh), SRSW_EINVAL);
        ref_free(&R);
        srsw_decoder_destroy(d);
    }
    srsw_free(NULL, f);
}

/* A damaged tile segment: ECRC from feed, the decoder keeps (and renders)
 * what it had; later feeds return the same error; the error record names
 * the chunk, its offset, the tile and the segment.  One shot: the same
 * best image with allow_truncated, none without. */
static void test_damaged_segment(void **state) {
    (void)state;
    size_t n;
    uint8_t *f = make_file(0, &n);
    layout L;
    parse_layout(&L, f, n);
    uint8_t *g = malloc(n);
    assert_non_null(g);
    memcpy(g, f, n);
    const tseg *bad = &L.seg[2][3];
    g[bad->start + (bad->end - bad->start) / 2] ^= 0x40;
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, g, n), SRSW_ECRC);
    assert_int_equal(srsw_decoder_feed(d, g, 1), SRSW_ECRC);
    srsw_info info;
    assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
    assert_int_equal(info.levels_complete, 2);
    assert_int_equal(info.tiles_complete_next, 3); /* tiles 0..2 got segment 2 */
    srsw_error_info e;
    assert_int_equal(srsw_decoder_error(d, &e), SRSW_OK);
    assert_int_equal(e.code, SRSW_ECRC);
    assert_string_equal(e.chunk, "LEVL");
    assert_int_equal(e.tile, 3);
    assert_int_equal(e.segment, 2);
    assert_true(e.offset < bad->start && e.offset + 8 + 5 + 8 * L.nt <= bad->start);
    assert_non_null(strstr(e.message, "tile 3, segment 2"));
    reference R;
    ref_init(&R, &L);
    ref_advance(&R, bad->end - 1);
    srsw_image ref = ref_render(&R, 0, NULL), im = render(d, 0, 0, 0, 0, 0);
    assert_int_equal(tu_max_abs_diff(&ref, &im), 0);
    tu_image_free(&im);
    ref_free(&R);
    srsw_decoder_destroy(d);
    srsw_image one;
    assert_int_equal(srsw_decode(g, n, NULL, NULL, 1, &one), SRSW_ECRC);
    assert_non_null(one.pixels);
    assert_int_equal(tu_max_abs_diff(&ref, &one), 0);
    srsw_free(NULL, one.pixels);
    assert_int_equal(srsw_decode(g, n, NULL, NULL, 0, &one), SRSW_ECRC);
    assert_null(one.pixels);
    tu_image_free(&ref);
    free(g);
    srsw_free(NULL, f);
}

/* Corpus photos: PSNR of the full-size render after each complete LEVL
 * chunk never decreases (lossy q 75 and max_error 2). */
static void test_corpus_psnr_progression(void **state) {
    (void)state;
    if (!tu_corpus_dir()) { print_message("corpus absent: skipped\n"); skip(); }
    static const char *files[] = {"photo/chelsea.png", "photo/astronaut.png", "gray/camera.png", "photo/coffee.png"};
    int done = 0;
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[4096], err[256];
        if (!tu_corpus_file(files[i], path, sizeof path)) continue;
        io_image io;
        io_image_init(&io);
        if (io_read_image_path(path, &io, err, sizeof err) != 0) fail_msg("%s", err);
        /* a 256x256 crop keeps the test quick */
        srsw_image img = tu_image_crop(&io.img, 40, 20, 256, 256);
        io_image_free(&io);
        for (int mode = 0; mode < 2; mode++) {
            srsw_encode_options o = tu_opts(75, mode ? 2 : -1, -2, 128, -2);
            uint8_t *f;
            size_t n;
            assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
            layout L;
            parse_layout(&L, f, n);
            double prev = -1;
            char line[256];
            size_t ll = 0;
            for (uint32_t k = 0; k < L.nseg; k++) {
                srsw_decoder *d = feed_new(f, L.levl_end[k], 0);
                srsw_info info;
                assert_int_equal(srsw_decoder_info(d, &info), SRSW_OK);
                assert_int_equal(info.levels_complete, k + 1);
                srsw_image im = render(d, 0, 0, 0, 0, 0);
                double p = tu_psnr(&img, &im);
                ll += (size_t)snprintf(line + ll, sizeof line - ll, " %.2f", p);
                if (p < prev) fail_msg("%s %s: PSNR after %u segments %.3f < %.3f after %u", files[i],
                                       mode ? "max_error 2" : "q75", k + 1, p, prev, k);
                prev = p;
                tu_image_free(&im);
                srsw_decoder_destroy(d);
            }
            print_message("%-20s %-11s PSNR after each segment:%s\n", files[i], mode ? "max_error 2" : "q75", line);
            srsw_free(NULL, f);
        }
        tu_image_free(&img);
        done++;
    }
    if (!done) skip();
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_prefix_lossy),
        cmocka_unit_test(test_every_prefix_bounded),
        cmocka_unit_test(test_piecewise_feeding),
        cmocka_unit_test(test_regions),
        cmocka_unit_test(test_damaged_segment),
        cmocka_unit_test(test_corpus_psnr_progression),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
