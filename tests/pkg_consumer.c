/* pkg_consumer.c - a user's program, built by tests/install_test.sh against
 * an installed libsrsw (pkg-config --cflags --libs srsw): encodes a tiny RGB
 * image losslessly and with a bound through the public API, decodes it one-shot
 * and incrementally, and checks the samples.  Sees only <srsw.h>.
 * Prints "pkg_consumer: ok VERSION" and exits 0 when all is well. */
#include <srsw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 23
#define H 17
#define C 3

static int fail(const char *what, int rc) {
    fprintf(stderr, "pkg_consumer: %s: %s\n", what, srsw_strerror(rc));
    return 1;
}

static int check(const uint8_t *a, const uint8_t *b, int bound) {
    for (size_t i = 0; i < (size_t)W * H * C; i++) {
        int d = (int)a[i] - (int)b[i];
        if (d < -bound || d > bound) return 0;
    }
    return 1;
}

int main(void) {
    static uint8_t src[W * H * C], out[W * H * C];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < C; c++)
                src[(y * W + x) * C + c] = (uint8_t)(x * 11 + y * 7 + c * 40 + ((x * y) & 15));
    srsw_image img = {W, H, C, 8, 0, src};

    if (srsw_version() != SRSW_VERSION_MAJOR * 10000 + SRSW_VERSION_MINOR * 100 + SRSW_VERSION_PATCH) {
        fprintf(stderr, "pkg_consumer: header %s but library %d\n", SRSW_VERSION_STRING, srsw_version());
        return 1;
    }
    for (int bound = 0; bound <= 3; bound += 3) {
        srsw_encode_options opt;
        srsw_encode_options_default(&opt);
        opt.max_error = bound;
        opt.threads = 1;
        uint8_t *buf = NULL;
        size_t n = 0;
        int rc = srsw_encode(&img, &opt, NULL, 0, NULL, &buf, &n, NULL);
        if (rc) return fail("srsw_encode", rc);

        srsw_image back;
        rc = srsw_decode(buf, n, NULL, NULL, 0, &back);
        if (rc) { srsw_free(NULL, buf); return fail("srsw_decode", rc); }
        int ok = back.width == W && back.height == H && back.channels == C && back.bit_depth == 8 &&
                 check(src, back.pixels, bound);
        srsw_free(NULL, back.pixels);
        if (!ok) { srsw_free(NULL, buf); fprintf(stderr, "pkg_consumer: decode differs (bound %d)\n", bound); return 1; }

        /* incremental decoder, fed in small pieces */
        srsw_decoder *d;
        rc = srsw_decoder_create(NULL, NULL, &d);
        if (rc) { srsw_free(NULL, buf); return fail("srsw_decoder_create", rc); }
        for (size_t off = 0; off < n && !rc; off += 7)
            rc = srsw_decoder_feed(d, buf + off, n - off < 7 ? n - off : 7);
        srsw_free(NULL, buf);
        srsw_info info;
        uint32_t w = 0, h = 0;
        if (!rc) rc = srsw_decoder_info(d, &info);
        if (!rc && (!info.complete || info.format_version != SRSW_FORMAT_VERSION)) rc = SRSW_ECORRUPT;
        if (!rc) rc = srsw_decoder_render_size(d, 0, 0, 0, 0, 0, &w, &h);
        srsw_image o = {w, h, C, 8, (size_t)W * C, out};
        if (!rc && (w != W || h != H)) rc = SRSW_ECORRUPT;
        if (!rc) rc = srsw_decoder_render(d, 0, 0, 0, 0, 0, &o);
        srsw_decoder_destroy(d);
        if (rc) return fail("incremental decode", rc);
        if (!check(src, out, bound)) { fprintf(stderr, "pkg_consumer: incremental decode differs\n"); return 1; }
    }
    printf("pkg_consumer: ok %s\n", SRSW_VERSION_STRING);
    return 0;
}
