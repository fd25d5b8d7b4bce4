/*
 * pngio.h - tiny PNG/PNM reader and writer shared by the benchmark tools
 * (metrics.c, imgtool.c, jls_driver.c).  Benchmark-only; not part of libsrsw.
 *
 * Images are held as interleaved uint16_t samples whatever the bit depth
 * (8 or 16), channels 1 gray, 2 gray+alpha, 3 RGB, 4 RGBA.
 */
#ifndef BENCH_PNGIO_H
#define BENCH_PNGIO_H

#include <png.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    uint32_t w, h, c, bd; /* bd: 8 or 16 */
    uint16_t *px;         /* w*h*c samples */
} bimg;

static inline void bimg_free(bimg *im) { free(im->px); im->px = NULL; }

static inline int bimg_alloc(bimg *im, uint32_t w, uint32_t h, uint32_t c, uint32_t bd) {
    im->w = w; im->h = h; im->c = c; im->bd = bd;
    im->px = (uint16_t *)calloc((size_t)w * h * c, sizeof(uint16_t));
    return im->px ? 0 : -1;
}

static void pngio_warn(png_structp p, png_const_charp m) { (void)p; (void)m; }

static inline int png_read_file(const char *path, bimg *im) {
    FILE *f = strcmp(path, "-") ? fopen(path, "rb") : stdin;
    if (!f) { fprintf(stderr, "cannot open %s\n", path); return -1; }
    unsigned char sig[8];
    if (fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8)) {
        fprintf(stderr, "%s: not a PNG\n", path);
        if (f != stdin) fclose(f);
        return -1;
    }
    png_structp p = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, pngio_warn);
    png_infop info = png_create_info_struct(p);
    png_bytep row = NULL;
    im->px = NULL;
    if (setjmp(png_jmpbuf(p))) {
        fprintf(stderr, "%s: libpng error\n", path);
        png_destroy_read_struct(&p, &info, NULL);
        free(row); free(im->px); im->px = NULL;
        if (f != stdin) fclose(f);
        return -1;
    }
    png_init_io(p, f);
    png_set_sig_bytes(p, 8);
    png_set_user_limits(p, 0x7fffffff, 0x7fffffff);
    png_read_info(p, info);
    int ct = png_get_color_type(p, info);
    int bd = png_get_bit_depth(p, info);
    if (ct == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(p);
    if (ct == PNG_COLOR_TYPE_GRAY && bd < 8) png_set_expand_gray_1_2_4_to_8(p);
    if (png_get_valid(p, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(p);
    png_set_interlace_handling(p);
    png_read_update_info(p, info);
    uint32_t w = png_get_image_width(p, info), h = png_get_image_height(p, info);
    uint32_t c = png_get_channels(p, info);
    bd = png_get_bit_depth(p, info);
    if (bimg_alloc(im, w, h, c, bd == 16 ? 16 : 8)) png_error(p, "out of memory");
    size_t rb = png_get_rowbytes(p, info);
    /* Read whole image (needed for interlaced files). */
    png_bytep all = (png_bytep)malloc(rb * h);
    png_bytep *rows = (png_bytep *)malloc(sizeof(png_bytep) * h);
    if (!all || !rows) png_error(p, "out of memory");
    for (uint32_t y = 0; y < h; y++) rows[y] = all + rb * y;
    png_read_image(p, rows);
    png_read_end(p, NULL);
    size_t n = (size_t)w * c;
    for (uint32_t y = 0; y < h; y++) {
        uint16_t *d = im->px + n * y;
        const png_bytep s = rows[y];
        if (bd == 16) for (size_t i = 0; i < n; i++) d[i] = (uint16_t)((s[2 * i] << 8) | s[2 * i + 1]);
        else for (size_t i = 0; i < n; i++) d[i] = s[i];
    }
    free(rows); free(all);
    png_destroy_read_struct(&p, &info, NULL);
    if (f != stdin) fclose(f);
    return 0;
}

static inline int png_write_file(const char *path, const bimg *im) {
    FILE *f = strcmp(path, "-") ? fopen(path, "wb") : stdout;
    if (!f) { fprintf(stderr, "cannot create %s\n", path); return -1; }
    png_structp p = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(p);
    png_bytep row = NULL;
    if (setjmp(png_jmpbuf(p))) {
        fprintf(stderr, "%s: libpng write error\n", path);
        png_destroy_write_struct(&p, &info);
        free(row);
        if (f != stdout) fclose(f);
        return -1;
    }
    static const int cts[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                               PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
    png_init_io(p, f);
    png_set_compression_level(p, 1); /* intermediate files: fast */
    png_set_IHDR(p, info, im->w, im->h, (int)im->bd, cts[im->c], PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(p, info);
    size_t n = (size_t)im->w * im->c;
    row = (png_bytep)malloc(n * 2);
    if (!row) png_error(p, "out of memory");
    for (uint32_t y = 0; y < im->h; y++) {
        const uint16_t *s = im->px + n * y;
        if (im->bd == 16) for (size_t i = 0; i < n; i++) { row[2 * i] = (png_byte)(s[i] >> 8); row[2 * i + 1] = (png_byte)s[i]; }
        else for (size_t i = 0; i < n; i++) row[i] = (png_byte)s[i];
        png_write_row(p, row);
    }
    png_write_end(p, NULL);
    png_destroy_write_struct(&p, &info);
    free(row);
    if (f != stdout) fclose(f);
    return 0;
}

/* ---- PNM (P5/P6, maxval 255 or 65535 big-endian; P7 PAM read/write) ---- */
static inline int pnm_token(FILE *f, char *buf, size_t n) {
    int ch; size_t k = 0;
    for (;;) {
        ch = fgetc(f);
        if (ch == '#') { while (ch != '\n' && ch != EOF) ch = fgetc(f); continue; }
        if (ch == EOF) return -1;
        if (ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') break;
    }
    while (ch != EOF && ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r' && k + 1 < n) {
        buf[k++] = (char)ch; ch = fgetc(f);
    }
    buf[k] = 0;
    return 0;
}

static inline int pnm_read_file(const char *path, bimg *im) {
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "cannot open %s\n", path); return -1; }
    char t[64];
    unsigned long w = 0, h = 0, mx = 0, c = 0;
    if (pnm_token(f, t, sizeof t)) goto bad;
    if (!strcmp(t, "P5") || !strcmp(t, "P6")) {
        c = t[1] == '5' ? 1 : 3;
        if (pnm_token(f, t, sizeof t)) goto bad;
        w = strtoul(t, 0, 10);
        if (pnm_token(f, t, sizeof t)) goto bad;
        h = strtoul(t, 0, 10);
        if (pnm_token(f, t, sizeof t)) goto bad;
        mx = strtoul(t, 0, 10);
    } else if (!strcmp(t, "P7")) {
        for (;;) {
            if (pnm_token(f, t, sizeof t)) goto bad;
            if (!strcmp(t, "ENDHDR")) break;
            char v[64];
            if (pnm_token(f, v, sizeof v)) goto bad;
            if (!strcmp(t, "WIDTH")) w = strtoul(v, 0, 10);
            else if (!strcmp(t, "HEIGHT")) h = strtoul(v, 0, 10);
            else if (!strcmp(t, "DEPTH")) c = strtoul(v, 0, 10);
            else if (!strcmp(t, "MAXVAL")) mx = strtoul(v, 0, 10);
        }
    } else goto bad;
    if (!w || !h || !mx || mx > 65535 || c < 1 || c > 4) goto bad;
    /* exactly one whitespace byte was consumed by pnm_token after the last token */
    if (bimg_alloc(im, (uint32_t)w, (uint32_t)h, (uint32_t)c, mx > 255 ? 16 : 8)) goto bad;
    size_t n = (size_t)w * h * c;
    if (mx > 255) {
        unsigned char *b = (unsigned char *)malloc(n * 2);
        if (!b || fread(b, 2, n, f) != n) { free(b); bimg_free(im); goto bad; }
        for (size_t i = 0; i < n; i++) im->px[i] = (uint16_t)((b[2 * i] << 8) | b[2 * i + 1]);
        free(b);
    } else {
        unsigned char *b = (unsigned char *)malloc(n);
        if (!b || fread(b, 1, n, f) != n) { free(b); bimg_free(im); goto bad; }
        for (size_t i = 0; i < n; i++) im->px[i] = b[i];
        free(b);
    }
    if (mx != 255 && mx != 65535) { /* rescale odd maxvals */
        unsigned long tgt = mx > 255 ? 65535 : 255;
        for (size_t i = 0; i < n; i++) im->px[i] = (uint16_t)((im->px[i] * tgt + mx / 2) / mx);
    }
    fclose(f);
    return 0;
bad:
    fprintf(stderr, "%s: unsupported or corrupt PNM\n", path);
    fclose(f);
    return -1;
}

static inline int pnm_write_file(const char *path, const bimg *im) {
    FILE *f = fopen(path, "wb");
    if (!f) { fprintf(stderr, "cannot create %s\n", path); return -1; }
    unsigned mx = im->bd == 16 ? 65535u : 255u;
    if (im->c == 1 || im->c == 3)
        fprintf(f, "P%c\n%u %u\n%u\n", im->c == 1 ? '5' : '6', im->w, im->h, mx);
    else
        fprintf(f, "P7\nWIDTH %u\nHEIGHT %u\nDEPTH %u\nMAXVAL %u\nTUPLTYPE %s\nENDHDR\n", im->w,
                im->h, im->c, mx, im->c == 2 ? "GRAYSCALE_ALPHA" : "RGB_ALPHA");
    size_t n = (size_t)im->w * im->h * im->c;
    int ok = 1;
    if (im->bd == 16) {
        for (size_t i = 0; i < n && ok; i++) { if (fputc(im->px[i] >> 8, f) == EOF || fputc(im->px[i] & 255, f) == EOF) ok = 0; }
    } else {
        for (size_t i = 0; i < n && ok; i++) if (fputc(im->px[i], f) == EOF) ok = 0;
    }
    if (fclose(f) || !ok) { fprintf(stderr, "%s: write error\n", path); return -1; }
    return 0;
}

static inline int has_suffix(const char *s, const char *suf) {
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && !strcmp(s + a - b, suf);
}

/* Reads PNG or PNM by content. */
static inline int img_read(const char *path, bimg *im) {
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "cannot open %s\n", path); return -1; }
    int c0 = fgetc(f);
    fclose(f);
    if (c0 == 'P') return pnm_read_file(path, im);
    return png_read_file(path, im);
}

static inline int img_write(const char *path, const bimg *im) {
    if (has_suffix(path, ".pnm") || has_suffix(path, ".ppm") || has_suffix(path, ".pgm") ||
        has_suffix(path, ".pam"))
        return pnm_write_file(path, im);
    return png_write_file(path, im);
}

#endif
