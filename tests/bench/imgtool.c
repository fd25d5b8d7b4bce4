/*
 * imgtool.c - image plumbing for the rsw benchmark (benchmark-only).
 *
 *   imgtool info IN                 prints "W H C BD"
 *   imgtool conv IN OUT             PNG/PNM -> PNG/PNM (by OUT's suffix:
 *                                   .pnm/.ppm/.pgm/.pam write PNM, else PNG)
 *   imgtool prep [--keep16] IN OUT  benchmark input: alpha composited over
 *                                   white, 16-bit reduced to 8-bit unless
 *                                   --keep16
 *   imgtool crop IN OUT X Y W H
 *   imgtool mosaic OUT W H B IN...  W x H RGB image of B x B blocks, each a
 *                                   mirror-extended crop of one input
 *   imgtool mosaic-ppm OUT W H B IN...  the same pixels streamed row by row
 *                                   as a binary PPM (OUT '-' = stdout):
 *                                   memory is the inputs and one row, so
 *                                   any size (32768x32768 = 3 GiB) works;
 *                                   a W x H mosaic is the top-left crop of
 *                                   every larger one with the same B and IN
 *   imgtool time-read IN            decode only (PNG decode speed)
 */
#include "pngio.h"

static int to_rgb8(bimg *im) {
    bimg t;
    if (bimg_alloc(&t, im->w, im->h, 3, 8)) return -1;
    size_t np = (size_t)im->w * im->h;
    for (size_t i = 0; i < np; i++) {
        const uint16_t *s = im->px + i * im->c;
        double v[3], a = 1;
        double mx = im->bd == 16 ? 65535.0 : 255.0;
        if (im->c >= 3) { v[0] = s[0]; v[1] = s[1]; v[2] = s[2]; }
        else v[0] = v[1] = v[2] = s[0];
        if (im->c == 2 || im->c == 4) a = s[im->c - 1] / mx;
        for (int k = 0; k < 3; k++) {
            double x = (v[k] * a + mx * (1 - a)) * 255.0 / mx;
            t.px[i * 3 + k] = (uint16_t)(x + 0.5);
        }
    }
    bimg_free(im);
    *im = t;
    return 0;
}

static int prep(bimg *im, int keep16) {
    size_t np = (size_t)im->w * im->h;
    uint32_t oc = (im->c == 2 || im->c == 4) ? im->c - 1 : im->c;
    uint32_t obd = (im->bd == 16 && keep16) ? 16 : 8;
    bimg t;
    if (bimg_alloc(&t, im->w, im->h, oc, obd)) return -1;
    double mx = im->bd == 16 ? 65535.0 : 255.0, omx = obd == 16 ? 65535.0 : 255.0;
    for (size_t i = 0; i < np; i++) {
        const uint16_t *s = im->px + i * im->c;
        double a = (oc != im->c) ? s[im->c - 1] / mx : 1.0;
        for (uint32_t k = 0; k < oc; k++) {
            double x = (s[k] * a + mx * (1 - a)) * omx / mx;
            t.px[i * oc + k] = (uint16_t)(x + 0.5);
        }
    }
    bimg_free(im);
    *im = t;
    return 0;
}

static long mirror(long v, long n) {
    if (n <= 1) return 0;
    long p = 2 * n;
    v %= p;
    if (v < 0) v += p;
    return v < n ? v : p - 1 - v;
}

/* Source pixel of mosaic pixel (x, y): input index and coordinates. */
static void mosaic_src(long x, long y, long B, int n, const bimg *src, int *k, long *sx, long *sy) {
    long by = y / B, bx = x / B;
    *k = (int)((bx * 3 + by * 5 + bx * by) % n);
    const bimg *s = &src[*k];
    long ox = (bx * 131 + by * 71) % (long)s->w, oy = (bx * 37 + by * 97) % (long)s->h;
    /* every other block is mirrored so neighbours differ */
    long lx = x % B, ly = y % B;
    if ((bx + by) & 1) lx = B - 1 - lx;
    *sx = mirror(ox + lx, s->w);
    *sy = mirror(oy + ly, s->h);
}

/* mosaic-ppm: row-streamed writer (inputs converted to 8-bit RGB bytes). */
static int mosaic_ppm(const char *out, long W, long H, long B, int n, char **in) {
    bimg *src = calloc((size_t)n, sizeof(bimg));
    unsigned char **px8 = calloc((size_t)n, sizeof(unsigned char *));
    unsigned char *row = malloc((size_t)W * 3);
    if (!src || !px8 || !row) return 1;
    for (int i = 0; i < n; i++) {
        if (img_read(in[i], &src[i]) || to_rgb8(&src[i])) return 1;
        size_t np = (size_t)src[i].w * src[i].h * 3;
        if (!(px8[i] = malloc(np))) return 1;
        for (size_t j = 0; j < np; j++) px8[i][j] = (unsigned char)src[i].px[j];
        free(src[i].px);
        src[i].px = NULL;
    }
    FILE *f = strcmp(out, "-") ? fopen(out, "wb") : stdout;
    if (!f) { fprintf(stderr, "cannot create %s\n", out); return 1; }
    if (fprintf(f, "P6\n%ld %ld\n255\n", W, H) < 0) return 1;
    for (long y = 0; y < H; y++) {
        for (long x0 = 0; x0 < W; x0 += B) { /* one block's span of the row */
            long x1 = x0 + B < W ? x0 + B : W;
            int k; long sx, sy;
            mosaic_src(x0, y, B, n, src, &k, &sx, &sy); /* k and sy are the span's */
            const unsigned char *srow = px8[k] + (size_t)sy * src[k].w * 3;
            for (long x = x0; x < x1; x++) {
                mosaic_src(x, y, B, n, src, &k, &sx, &sy);
                memcpy(row + x * 3, srow + sx * 3, 3);
            }
        }
        if (fwrite(row, 3, (size_t)W, f) != (size_t)W) { fprintf(stderr, "%s: write error\n", out); return 1; }
    }
    if ((f != stdout && fclose(f)) || (f == stdout && fflush(f))) { fprintf(stderr, "%s: write error\n", out); return 1; }
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: imgtool info|conv|prep|crop|mosaic|mosaic-ppm|time-read ...\n");
        return 2;
    }
    const char *cmd = argv[1];
    bimg im;
    if (!strcmp(cmd, "info") || !strcmp(cmd, "time-read")) {
        if (img_read(argv[2], &im)) return 1;
        if (cmd[0] == 'i') printf("%u %u %u %u\n", im.w, im.h, im.c, im.bd);
        bimg_free(&im);
        return 0;
    }
    if (!strcmp(cmd, "conv") && argc == 4) {
        if (img_read(argv[2], &im)) return 1;
        return img_write(argv[3], &im) ? 1 : 0;
    }
    if (!strcmp(cmd, "prep")) {
        int a = 2, keep16 = 0;
        if (argc > a && !strcmp(argv[a], "--keep16")) { keep16 = 1; a++; }
        if (argc - a != 2) return 2;
        if (img_read(argv[a], &im) || prep(&im, keep16)) return 1;
        return img_write(argv[a + 1], &im) ? 1 : 0;
    }
    if (!strcmp(cmd, "crop") && argc == 8) {
        if (img_read(argv[2], &im)) return 1;
        long x0 = atol(argv[4]), y0 = atol(argv[5]), w = atol(argv[6]), h = atol(argv[7]);
        if (x0 < 0 || y0 < 0 || w <= 0 || h <= 0 || x0 + w > (long)im.w || y0 + h > (long)im.h) {
            fprintf(stderr, "crop: out of range\n");
            return 1;
        }
        bimg t;
        if (bimg_alloc(&t, (uint32_t)w, (uint32_t)h, im.c, im.bd)) return 1;
        for (long y = 0; y < h; y++)
            memcpy(t.px + (size_t)y * w * im.c, im.px + ((size_t)(y + y0) * im.w + x0) * im.c,
                   (size_t)w * im.c * sizeof(uint16_t));
        return img_write(argv[3], &t) ? 1 : 0;
    }
    if (!strcmp(cmd, "mosaic") && argc >= 7) {
        long W = atol(argv[3]), H = atol(argv[4]), B = atol(argv[5]);
        int n = argc - 6;
        if (W <= 0 || H <= 0 || B <= 0) return 2;
        bimg *src = calloc((size_t)n, sizeof(bimg));
        for (int i = 0; i < n; i++)
            if (img_read(argv[6 + i], &src[i]) || to_rgb8(&src[i])) return 1;
        bimg t;
        if (bimg_alloc(&t, (uint32_t)W, (uint32_t)H, 3, 8)) return 1;
        for (long y = 0; y < H; y++)
            for (long x = 0; x < W; x++) {
                int k; long sx, sy;
                mosaic_src(x, y, B, n, src, &k, &sx, &sy);
                const bimg *s = &src[k];
                memcpy(t.px + ((size_t)y * W + x) * 3, s->px + ((size_t)sy * s->w + sx) * 3, 3 * sizeof(uint16_t));
            }
        return img_write(argv[2], &t) ? 1 : 0;
    }
    if (!strcmp(cmd, "mosaic-ppm") && argc >= 7) {
        long W = atol(argv[3]), H = atol(argv[4]), B = atol(argv[5]);
        if (W <= 0 || H <= 0 || B <= 0) return 2;
        return mosaic_ppm(argv[2], W, H, B, argc - 6, argv + 6);
    }
    fprintf(stderr, "imgtool: bad command or arguments\n");
    return 2;
}
