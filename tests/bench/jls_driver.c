/*
 * jls_driver.c - minimal JPEG-LS encoder/decoder driver over CharLS, used
 * only by the rsw benchmark (never linked into libsrsw).
 *
 *   jls_driver enc NEAR IN.png|IN.pnm OUT.jls
 *   jls_driver dec IN.jls OUT.png|OUT.pnm
 *
 * Standard JPEG-LS (no HP colour transform): 3 components sample-
 * interleaved, 1, 2 or 4 components planar (interleave none; CharLS 2.4.1's
 * 4-component sample interleave did not round-trip text/horse.png).
 */
#include <charls/charls.h>

#include "pngio.h"

static unsigned char *read_all(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 20, len = 0;
    unsigned char *b = malloc(cap);
    for (;;) {
        if (len == cap) b = realloc(b, cap *= 2);
        size_t r = fread(b + len, 1, cap - len, f);
        if (!r) break;
        len += r;
    }
    fclose(f);
    *n = len;
    return b;
}

static int fail(const char *what, charls_jpegls_errc e) {
    fprintf(stderr, "jls_driver: %s: %s\n", what, charls_get_error_message(e));
    return 1;
}

int main(int argc, char **argv) {
    if (argc == 5 && !strcmp(argv[1], "enc")) {
        int near = atoi(argv[2]);
        bimg im;
        if (img_read(argv[3], &im)) return 1;
        size_t np = (size_t)im.w * im.h, ns = np * im.c;
        size_t bps = im.bd > 8 ? 2 : 1;
        unsigned char *buf = malloc(ns * bps);
        charls_interleave_mode il = im.c == 3 ? CHARLS_INTERLEAVE_MODE_SAMPLE : CHARLS_INTERLEAVE_MODE_NONE;
        for (size_t i = 0; i < np; i++)
            for (uint32_t c = 0; c < im.c; c++) {
                size_t dst = il == CHARLS_INTERLEAVE_MODE_NONE ? c * np + i : i * im.c + c;
                uint16_t v = im.px[i * im.c + c];
                if (bps == 2) ((uint16_t *)buf)[dst] = v;
                else buf[dst] = (unsigned char)v;
            }
        charls_jpegls_encoder *enc = charls_jpegls_encoder_create();
        charls_frame_info fi = {im.w, im.h, (int32_t)im.bd, (int32_t)im.c};
        charls_jpegls_errc e;
        if ((e = charls_jpegls_encoder_set_frame_info(enc, &fi))) return fail("frame info", e);
        if ((e = charls_jpegls_encoder_set_near_lossless(enc, near))) return fail("near", e);
        if ((e = charls_jpegls_encoder_set_interleave_mode(enc, il))) return fail("interleave", e);
        size_t cap = 0;
        if ((e = charls_jpegls_encoder_get_estimated_destination_size(enc, &cap))) return fail("size", e);
        unsigned char *out = malloc(cap);
        if ((e = charls_jpegls_encoder_set_destination_buffer(enc, out, cap))) return fail("dest", e);
        if ((e = charls_jpegls_encoder_encode_from_buffer(enc, buf, ns * bps, 0))) return fail("encode", e);
        size_t wr = 0;
        if ((e = charls_jpegls_encoder_get_bytes_written(enc, &wr))) return fail("written", e);
        FILE *f = fopen(argv[4], "wb");
        if (!f || fwrite(out, 1, wr, f) != wr || fclose(f)) { fprintf(stderr, "jls_driver: write %s failed\n", argv[4]); return 1; }
        charls_jpegls_encoder_destroy(enc);
        free(out); free(buf); bimg_free(&im);
        return 0;
    }
    if (argc == 4 && !strcmp(argv[1], "dec")) {
        size_t n = 0;
        unsigned char *src = read_all(argv[2], &n);
        if (!src) { fprintf(stderr, "jls_driver: cannot read %s\n", argv[2]); return 1; }
        charls_jpegls_decoder *dec = charls_jpegls_decoder_create();
        charls_jpegls_errc e;
        if ((e = charls_jpegls_decoder_set_source_buffer(dec, src, n))) return fail("source", e);
        if ((e = charls_jpegls_decoder_read_header(dec))) return fail("header", e);
        charls_frame_info fi;
        if ((e = charls_jpegls_decoder_get_frame_info(dec, &fi))) return fail("frame info", e);
        charls_interleave_mode il;
        if ((e = charls_jpegls_decoder_get_interleave_mode(dec, &il))) return fail("interleave", e);
        size_t sz = 0;
        if ((e = charls_jpegls_decoder_get_destination_size(dec, 0, &sz))) return fail("dest size", e);
        unsigned char *buf = malloc(sz);
        if ((e = charls_jpegls_decoder_decode_to_buffer(dec, buf, sz, 0))) return fail("decode", e);
        bimg im;
        uint32_t bd = fi.bits_per_sample > 8 ? 16 : 8;
        if (bimg_alloc(&im, fi.width, fi.height, (uint32_t)fi.component_count, bd)) return 1;
        size_t np = (size_t)im.w * im.h;
        for (size_t i = 0; i < np; i++)
            for (uint32_t c = 0; c < im.c; c++) {
                size_t s = il == CHARLS_INTERLEAVE_MODE_NONE ? c * np + i : i * im.c + c;
                uint16_t v = bd == 16 ? ((uint16_t *)buf)[s] : buf[s];
                if (bd == 16 && fi.bits_per_sample < 16) v = (uint16_t)(v << (16 - fi.bits_per_sample));
                im.px[i * im.c + c] = v;
            }
        charls_jpegls_decoder_destroy(dec);
        free(buf); free(src);
        return img_write(argv[3], &im) ? 1 : 0;
    }
    fprintf(stderr, "usage: jls_driver enc NEAR IN OUT.jls | jls_driver dec IN.jls OUT\n");
    return 2;
}
