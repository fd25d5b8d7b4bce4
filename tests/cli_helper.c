/*
 * cli_helper.c - helper program for tests/cli_test.sh (not a cmocka test).
 *
 *   cli_helper gen W H C DEPTH SEED OUT   synthetic image, written as PNM by
 *                                         hand (.pgm/.ppm/.pam) independently
 *                                         of image_io, or as PNG via image_io
 *   cli_helper cmp A B MAXERR             same shape and max |A-B| <= MAXERR
 *   cli_helper dims FILE                  print "W H C DEPTH"
 *   cli_helper convert IN OUT [KEY=VAL]   re-encode, adding TEXT metadata
 *   cli_helper meta FILE                  list metadata "KIND name size"
 *   cli_helper box IN OUT N               N x N box-filter downscale
 *   cli_helper crop IN X Y W H OUT        cut a rectangle (clipped)
 *   cli_helper wholedec IN.rsw OUT K X Y W H
 *                                         rswdec's old whole-image path:
 *                                         level K, region X,Y,W,H (W = H =
 *                                         0: all) rendered into memory at
 *                                         once, written with the file's
 *                                         metadata
 *   cli_helper selftest                   image_io checks on PNGs made here
 *                                         with libpng (palette, tRNS, 1/2/4-
 *                                         bit gray, interlace, 16-bit, sBIT,
 *                                         metadata, hostile input)
 */
#include <png.h>
#include <zlib.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io.h"

static uint32_t rng_state;
static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

/* smooth gradients + a disc + mild noise, samples 0..maxval: something like
 * a picture */
static uint16_t *synth(long w, long h, long c, uint32_t maxval, long seed)
{
    uint16_t *buf = malloc(sizeof *buf * (size_t)w * (size_t)h * (size_t)c);
    uint32_t x, y, k;
    rng_state = (uint32_t)seed;
    for (y = 0; buf && y < (uint32_t)h; y++)
        for (x = 0; x < (uint32_t)w; x++)
            for (k = 0; k < (uint32_t)c; k++) {
                double fx = (double)x / (double)w, fy = (double)y / (double)h;
                double v;
                double dx = fx - 0.5, dy = fy - 0.45;
                if (k == 3 || (c == 2 && k == 1))
                    v = 0.5 + 0.5 * fx; /* alpha ramp */
                else
                    v = 0.15 + 0.35 * fx * (1 + (double)k * 0.3) + 0.3 * fy;
                if (dx * dx + dy * dy < 0.06 && k != 3 && !(c == 2 && k == 1))
                    v = 0.9 - 0.2 * (double)k;
                v += ((double)(rnd() % 1000) / 1000.0 - 0.5) * 0.04;
                if (v < 0)
                    v = 0;
                if (v > 1)
                    v = 1;
                buf[((size_t)y * (size_t)w + x) * (size_t)c + k] =
                    (uint16_t)(v * maxval + 0.5);
            }
    return buf;
}

/* PNM/PAM written by hand, independently of image_io. */
static int write_pnm_raw(const char *out, long w, long h, long c,
                         uint32_t maxval, const uint16_t *buf)
{
    static const char *tuples[5] = {"", "GRAYSCALE", "GRAYSCALE_ALPHA", "RGB",
                                    "RGB_ALPHA"};
    size_t i, n = (size_t)w * (size_t)h * (size_t)c;
    int pam = cli_ends_with(out, ".pam");
    FILE *f;
    if (!pam && c != (cli_ends_with(out, ".pgm") ? 1 : 3)) {
        fprintf(stderr, "gen: channels do not fit %s\n", out);
        return 2;
    }
    f = fopen(out, "wb");
    if (!f)
        return 2;
    if (pam)
        fprintf(f, "P7\nWIDTH %ld\nHEIGHT %ld\nDEPTH %ld\nMAXVAL %u\n"
                "TUPLTYPE %s\nENDHDR\n", w, h, c, maxval, tuples[c]);
    else
        fprintf(f, "P%c\n%ld %ld\n%u\n", c == 1 ? '5' : '6', w, h, maxval);
    for (i = 0; i < n; i++) {
        if (maxval > 255)
            fputc(buf[i] >> 8, f);
        fputc(buf[i] & 0xff, f);
    }
    return fclose(f) ? 2 : 0;
}

static int write_png_io(const char *out, long w, long h, long c, long d,
                        uint16_t *buf)
{
    srsw_image img;
    char err[512];
    size_t i, n = (size_t)w * (size_t)h * (size_t)c;
    uint8_t *p = NULL;
    int r;
    img.width = (uint32_t)w;
    img.height = (uint32_t)h;
    img.channels = (uint32_t)c;
    img.bit_depth = (uint32_t)d;
    img.stride = 0;
    img.pixels = buf;
    if (d <= 8) {
        p = malloc(n);
        for (i = 0; p && i < n; i++)
            p[i] = (uint8_t)buf[i];
        img.pixels = p;
    }
    r = io_write_image(out, &img, NULL, 0, err, sizeof err);
    if (r)
        fprintf(stderr, "gen: %s\n", err);
    free(p);
    return r ? 2 : 0;
}

static int is_pnm_name(const char *out)
{
    return cli_ends_with(out, ".pgm") || cli_ends_with(out, ".ppm") ||
           cli_ends_with(out, ".pam");
}

static int cmd_gen(int argc, char **argv)
{
    long w, h, c, d, seed;
    uint16_t *buf;
    int r;
    if (argc != 8 || cli_parse_long(argv[2], 1, 65535, &w) ||
        cli_parse_long(argv[3], 1, 65535, &h) ||
        cli_parse_long(argv[4], 1, 4, &c) ||
        cli_parse_long(argv[5], 1, 16, &d) ||
        cli_parse_long(argv[6], 0, 1000000, &seed)) {
        fprintf(stderr, "usage: gen W H C DEPTH SEED OUT\n");
        return 2;
    }
    buf = synth(w, h, c, (1u << d) - 1u, seed);
    if (!buf)
        return 2;
    if (is_pnm_name(argv[7]))
        r = write_pnm_raw(argv[7], w, h, c, (1u << d) - 1u, buf);
    else
        r = write_png_io(argv[7], w, h, c, d, buf);
    free(buf);
    return r;
}

/* PNM with any maxval; the first pixel is white (maxval). */
static int cmd_genmax(int argc, char **argv)
{
    long w, h, c, maxval, seed, k;
    uint16_t *buf;
    int r;
    if (argc != 8 || cli_parse_long(argv[2], 1, 65535, &w) ||
        cli_parse_long(argv[3], 1, 65535, &h) ||
        cli_parse_long(argv[4], 1, 4, &c) ||
        cli_parse_long(argv[5], 1, 65535, &maxval) ||
        cli_parse_long(argv[6], 0, 1000000, &seed) || !is_pnm_name(argv[7])) {
        fprintf(stderr, "usage: genmax W H C MAXVAL SEED OUT.{pgm,ppm,pam}\n");
        return 2;
    }
    buf = synth(w, h, c, (uint32_t)maxval, seed);
    if (!buf)
        return 2;
    for (k = 0; k < c; k++)
        buf[k] = (uint16_t)maxval;
    r = write_pnm_raw(argv[7], w, h, c, (uint32_t)maxval, buf);
    free(buf);
    return r;
}

static uint32_t sample(const srsw_image *im, size_t i)
{
    if (im->bit_depth > 8)
        return ((const uint16_t *)im->pixels)[i];
    return ((const uint8_t *)im->pixels)[i];
}

/* cmp: the samples as in the files (so 0x10 and 0x11 of two 8-bit PNGs
 * with sBIT 4 differ); cmpcoded: the samples as coded (both 1 there). */
static int cmd_cmp(int argc, char **argv)
{
    io_image a, b;
    const srsw_image *x, *y;
    char err[512];
    long maxerr;
    size_t n, i;
    uint32_t worst = 0;
    int coded = strcmp(argv[1], "cmpcoded") == 0;
    if (argc != 5 || cli_parse_long(argv[4], 0, 65535, &maxerr)) {
        fprintf(stderr, "usage: %s A B MAXERR\n", argv[1]);
        return 2;
    }
    if (io_read_image_path(argv[2], &a, err, sizeof err) ||
        io_read_image_path(argv[3], &b, err, sizeof err)) {
        fprintf(stderr, "cmp: %s\n", err);
        return 2;
    }
    x = coded ? &a.img : io_image_file_samples(&a);
    y = coded ? &b.img : io_image_file_samples(&b);
    if (x->width != y->width || x->height != y->height ||
        x->channels != y->channels || x->bit_depth != y->bit_depth ||
        (!coded && a.layout.maxval != b.layout.maxval)) {
        fprintf(stderr, "cmp: shapes differ: %ux%u c%u d%u max%u vs %ux%u c%u "
                "d%u max%u\n", x->width, x->height, x->channels, x->bit_depth,
                a.layout.maxval, y->width, y->height, y->channels, y->bit_depth,
                b.layout.maxval);
        return 1;
    }
    n = (size_t)x->width * x->height * x->channels;
    for (i = 0; i < n; i++) {
        uint32_t u = sample(x, i), v = sample(y, i);
        uint32_t e = u > v ? u - v : v - u;
        if (e > worst)
            worst = e;
    }
    printf("maxerr %u\n", worst);
    io_image_free(&a);
    io_image_free(&b);
    return worst <= (uint32_t)maxerr ? 0 : 1;
}

/* The sample layout image_io reads from FILE, as the .rsw item would say. */
static int cmd_layout(int argc, char **argv)
{
    io_image a;
    char err[512], text[96];
    if (argc != 3 || io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "layout: %s\n", argc == 3 ? err : "usage: layout FILE");
        return 2;
    }
    io_layout_format(&a.layout, text, sizeof text);
    printf("%s\n", text);
    io_image_free(&a);
    return 0;
}

static int cmd_badcrc(int argc, char **argv);
static int cmd_sbitpng(int argc, char **argv);

static int cmd_dims(int argc, char **argv)
{
    io_image a;
    char err[512];
    if (argc != 3)
        return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "dims: %s\n", err);
        return 2;
    }
    printf("%u %u %u %u\n", a.img.width, a.img.height, a.img.channels,
           a.img.bit_depth);
    io_image_free(&a);
    return 0;
}

static int cmd_convert(int argc, char **argv)
{
    io_image a;
    char err[512];
    int i;
    if (argc < 4)
        return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "convert: %s\n", err);
        return 2;
    }
    for (i = 4; i < argc; i++) {
        const char *eq = strchr(argv[i], '=');
        char key[80];
        size_t kl;
        if (!eq)
            return 2;
        kl = (size_t)(eq - argv[i]);
        if (kl > 79)
            kl = 79;
        memcpy(key, argv[i], kl);
        key[kl] = '\0';
        if (strcmp(key, "XMP") == 0)
            io_image_add_metadata(&a, SRSW_META_XMP, "",
                                  (const uint8_t *)eq + 1, strlen(eq + 1));
        else if (strcmp(key, "EXIF") == 0)
            io_image_add_metadata(&a, SRSW_META_EXIF, "",
                                  (const uint8_t *)eq + 1, strlen(eq + 1));
        else
            io_image_add_metadata(&a, SRSW_META_TEXT, key,
                                  (const uint8_t *)eq + 1, strlen(eq + 1));
    }
    if (io_write_image(argv[3], &a.img, a.meta, a.meta_count, err,
                       sizeof err)) {
        fprintf(stderr, "convert: %s\n", err);
        return 2;
    }
    io_image_free(&a);
    return 0;
}

static int cmd_meta(int argc, char **argv)
{
    io_image a;
    char err[512];
    size_t i;
    if (argc != 3)
        return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "meta: %s\n", err);
        return 2;
    }
    for (i = 0; i < a.meta_count; i++) {
        printf("%s %s %zu ", io_meta_kind_name(a.meta[i].kind),
               a.meta[i].name[0] ? a.meta[i].name : "-", a.meta[i].size);
        fwrite(a.meta[i].data, 1, a.meta[i].size, stdout);
        printf("\n");
    }
    io_image_free(&a);
    return 0;
}

static int cmd_box(int argc, char **argv)
{
    io_image a;
    srsw_image o;
    char err[512];
    long f;
    uint32_t x, y, k, w, h, c;
    if (argc != 5 || cli_parse_long(argv[4], 1, 64, &f))
        return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "box: %s\n", err);
        return 2;
    }
    w = a.img.width / (uint32_t)f;
    h = a.img.height / (uint32_t)f;
    c = a.img.channels;
    if (w == 0 || h == 0 || a.img.bit_depth > 8)
        return 2;
    o.width = w;
    o.height = h;
    o.channels = c;
    o.bit_depth = a.img.bit_depth;
    o.stride = 0;
    o.pixels = malloc((size_t)w * h * c);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (k = 0; k < c; k++) {
                uint32_t sum = 0, i, j;
                for (j = 0; j < (uint32_t)f; j++)
                    for (i = 0; i < (uint32_t)f; i++)
                        sum += ((uint8_t *)a.img.pixels)
                            [(((size_t)(y * f + j) * a.img.width) + x * f + i) *
                                 c + k];
                ((uint8_t *)o.pixels)[((size_t)y * w + x) * c + k] =
                    (uint8_t)((sum + (uint32_t)(f * f) / 2) / (uint32_t)(f * f));
            }
    if (io_write_image(argv[3], &o, a.meta, a.meta_count, err, sizeof err)) {
        fprintf(stderr, "box: %s\n", err);
        return 2;
    }
    free(o.pixels);
    io_image_free(&a);
    return 0;
}

static int cmd_crop(int argc, char **argv)
{
    io_image a;
    srsw_image o;
    char err[512];
    long v[4];
    uint32_t y, x0, y0, w, h;
    size_t bps, row_in, row_out;
    int k;
    if (argc != 8)
        return 2;
    for (k = 0; k < 4; k++)
        if (cli_parse_long(argv[3 + k], 0, 65535, &v[k]))
            return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err)) {
        fprintf(stderr, "crop: %s\n", err);
        return 2;
    }
    x0 = (uint32_t)v[0];
    y0 = (uint32_t)v[1];
    if (x0 >= a.img.width || y0 >= a.img.height)
        return 2;
    w = (uint32_t)v[2];
    h = (uint32_t)v[3];
    if (w > a.img.width - x0)
        w = a.img.width - x0;
    if (h > a.img.height - y0)
        h = a.img.height - y0;
    bps = a.img.bit_depth > 8 ? 2 : 1;
    row_in = (size_t)a.img.width * a.img.channels * bps;
    row_out = (size_t)w * a.img.channels * bps;
    o = a.img;
    o.width = w;
    o.height = h;
    o.stride = 0;
    o.pixels = malloc(row_out * h);
    for (y = 0; y < h; y++)
        memcpy((uint8_t *)o.pixels + y * row_out,
               (uint8_t *)a.img.pixels + (y0 + y) * row_in +
                   x0 * a.img.channels * bps,
               row_out);
    if (io_write_image(argv[7], &o, NULL, 0, err, sizeof err)) {
        fprintf(stderr, "crop: %s\n", err);
        return 2;
    }
    free(o.pixels);
    io_image_free(&a);
    return 0;
}

static int cmd_wholedec(int argc, char **argv)
{
    srsw_decoder *dec = NULL;
    srsw_metadata *meta = NULL;
    srsw_image img = {0, 0, 0, 0, 0, NULL};
    srsw_info info;
    uint8_t *data = NULL;
    size_t size = 0, n = 0, i;
    char err[512];
    long v[5];
    int k, r = 2;
    if (argc != 9)
        return 2;
    for (k = 0; k < 5; k++)
        if (cli_parse_long(argv[4 + k], 0, 65535, &v[k]))
            return 2;
    if (cli_read_file(argv[2], SIZE_MAX, &data, &size, err, sizeof err) ||
        srsw_decoder_create(NULL, NULL, &dec) != SRSW_OK ||
        srsw_decoder_feed(dec, data, size) != SRSW_OK ||
        srsw_decoder_info(dec, &info) != SRSW_OK ||
        srsw_decoder_render_size(dec, (uint32_t)v[0], (uint32_t)v[1],
                                 (uint32_t)v[2], (uint32_t)v[3],
                                 (uint32_t)v[4], &img.width,
                                 &img.height) != SRSW_OK)
        goto done;
    img.channels = info.channels;
    img.bit_depth = info.bit_depth;
    img.pixels = malloc(srsw_image_row_bytes(img.width, img.channels,
                                             img.bit_depth) * img.height);
    n = srsw_decoder_metadata_count(dec);
    meta = calloc(n + 1, sizeof *meta);
    for (i = 0; meta && i < n; i++)
        srsw_decoder_metadata(dec, i, &meta[i]);
    if (!img.pixels || !meta ||
        srsw_decoder_render(dec, (uint32_t)v[0], (uint32_t)v[1],
                            (uint32_t)v[2], (uint32_t)v[3], (uint32_t)v[4],
                            &img) != SRSW_OK)
        goto done;
    if (io_write_image(argv[3], &img, meta, n, err, sizeof err))
        fprintf(stderr, "wholedec: %s\n", err);
    else
        r = 0;
done:
    if (r)
        fprintf(stderr, "wholedec: cannot decode %s\n", argv[2]);
    free(meta);
    free(img.pixels);
    srsw_decoder_destroy(dec);
    free(data);
    return r;
}

/* ---- selftest ------------------------------------------------------------ */

static int st_pass, st_fail;
#define CHECK(cond, what)                                                      \
    do {                                                                       \
        if (cond) {                                                            \
            st_pass++;                                                         \
        } else {                                                               \
            st_fail++;                                                         \
            printf("selftest FAIL: %s (line %d)\n", what, __LINE__);          \
        }                                                                      \
    } while (0)

typedef struct mbuf {
    uint8_t *p;
    size_t n, cap;
} mbuf;

static void mwrite(png_structp png, png_bytep d, size_t n)
{
    mbuf *m = png_get_io_ptr(png);
    if (m->n + n > m->cap) {
        m->cap = (m->n + n) * 2 + 1024;
        m->p = realloc(m->p, m->cap);
    }
    memcpy(m->p + m->n, d, n);
    m->n += n;
}
static void mflush(png_structp png)
{
    (void)png;
}

/* Make a PNG with libpng: rows are given packed in PNG's own layout. */
static mbuf make_png(uint32_t w, uint32_t h, int depth, int ctype,
                     int interlace, const uint8_t *rows, size_t rowbytes,
                     const png_color *pal, int npal, const uint8_t *trns,
                     int ntrns, const png_color_16 *trns_col,
                     const png_color_8 *sbit, int add_meta)
{
    mbuf m = {NULL, 0, 0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL,
                                              NULL, NULL);
    png_infop info = png_create_info_struct(png);
    uint32_t y;
    int pass, passes;
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(m.p);
        m.p = NULL;
        m.n = 0;
        return m;
    }
    png_set_write_fn(png, &m, mwrite, mflush);
    png_set_IHDR(png, info, w, h, depth, ctype, interlace,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (pal)
        png_set_PLTE(png, info, pal, npal);
    if (trns || trns_col)
        png_set_tRNS(png, info, trns, ntrns, trns_col);
    if (sbit)
        png_set_sBIT(png, info, sbit);
    if (add_meta) {
        png_text t[3];
        static uint8_t exif[] = "MM\0*\0\0\0\x08\0\0";
        memset(t, 0, sizeof t);
        t[0].compression = PNG_TEXT_COMPRESSION_NONE;
        t[0].key = "Title";
        t[0].text = "caf\xe9"; /* Latin-1 */
        t[1].compression = PNG_ITXT_COMPRESSION_NONE;
        t[1].key = "XML:com.adobe.xmp";
        t[1].text = "<x:xmpmeta/>";
        t[2].compression = PNG_TEXT_COMPRESSION_zTXt;
        t[2].key = "Comment";
        t[2].text = "zipped comment";
        png_set_text(png, info, t, 3);
        png_set_eXIf_1(png, info, sizeof exif - 1, exif);
    }
    png_write_info(png, info);
    passes = interlace ? png_set_interlace_handling(png) : 1;
    for (pass = 0; pass < passes; pass++)
        for (y = 0; y < h; y++)
            png_write_row(png, (png_bytep)rows + (size_t)y * rowbytes);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return m;
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 |
           p[3];
}

/* Offset of the length field of the first chunk of `type` in a PNG. */
static size_t find_chunk(const uint8_t *png, size_t n, const char *type)
{
    size_t pos = 8;
    while (pos + 12 <= n && memcmp(png + pos + 4, type, 4) != 0)
        pos += 12 + be32(png + pos);
    return pos;
}

static int st_warnings;
static void count_warning(const char *msg)
{
    (void)msg;
    st_warnings++;
}

#define S(x) x, sizeof(x) - 1
static int selftest(void)
{
    io_image im;
    char err[512];
    int r;
    uint8_t rows[4096];
    uint32_t x, y;

    io_set_warning_handler(count_warning);

    /* palette 2x2 with tRNS -> RGBA */
    {
        png_color pal[3] = {{10, 20, 30}, {40, 50, 60}, {70, 80, 90}};
        uint8_t trns[2] = {0, 128};
        uint8_t idx[4] = {0, 1, 2, 1};
        mbuf m = make_png(2, 2, 8, PNG_COLOR_TYPE_PALETTE, 0, idx, 2, pal, 3,
                          trns, 2, NULL, NULL, 0);
        r = io_read_image_mem(m.p, m.n, "pal.png", &im, err, sizeof err);
        CHECK(r == 0, "palette+tRNS read");
        if (r == 0) {
            const uint8_t *p = im.img.pixels;
            CHECK(im.img.channels == 4 && im.img.bit_depth == 8,
                  "palette+tRNS -> RGBA 8");
            CHECK(p[0] == 10 && p[3] == 0 && p[4] == 40 && p[7] == 128 &&
                      p[8] == 70 && p[11] == 255,
                  "palette+tRNS samples");
            io_image_free(&im);
        }
        /* truncations of it must fail cleanly */
        {
            size_t cut;
            int all_fail = 1;
            for (cut = 0; cut < m.n; cut++) {
                if (io_read_image_mem(m.p, cut, "cut.png", &im, err,
                                      sizeof err) == 0) {
                    all_fail = 0;
                    io_image_free(&im);
                }
            }
            CHECK(all_fail, "every truncated PNG is an error");
            io_read_image_mem(m.p, m.n - 20, "cut.png", &im, err, sizeof err);
            CHECK(strstr(err, "truncated") != NULL, "truncated message");
        }
        /* a bad CRC: in a critical chunk an error naming the chunk, in an
           ancillary one (tRNS) a warning, and the image reads without it */
        {
            uint8_t *c = malloc(m.n);
            size_t k;
            static const char *crit[2] = {"IDAT", "PLTE"};
            for (k = 0; k < 2; k++) {
                size_t at = find_chunk(m.p, m.n, crit[k]);
                memcpy(c, m.p, m.n);
                c[at + 8 + be32(c + at)] ^= 0x40; /* first byte of the CRC */
                r = io_read_image_mem(c, m.n, "crc.png", &im, err, sizeof err);
                CHECK(r != 0 && strstr(err, "CRC") && strstr(err, crit[k]),
                      "bad CRC in a critical chunk: error naming it");
                if (r == 0)
                    io_image_free(&im);
            }
            memcpy(c, m.p, m.n);
            c[find_chunk(c, m.n, "tRNS") + 8] ^= 0x01;
            st_warnings = 0;
            r = io_read_image_mem(c, m.n, "anc.png", &im, err, sizeof err);
            CHECK(r == 0 && im.img.channels == 3 && st_warnings == 1,
                  "bad CRC in ancillary tRNS: warning, image read without it");
            if (r == 0)
                io_image_free(&im);
            /* random corruption never crashes */
            for (k = 0; k < 2000; k++) {
                memcpy(c, m.p, m.n);
                c[8 + rnd() % (m.n - 8)] ^= (uint8_t)(1u << (rnd() % 8));
                c[8 + rnd() % (m.n - 8)] = (uint8_t)rnd();
                if (io_read_image_mem(c, m.n, "fuzz.png", &im, err,
                                      sizeof err) == 0)
                    io_image_free(&im);
            }
            CHECK(1, "random corruption survived");
            free(c);
        }
        free(m.p);
    }
    /* palette without tRNS -> RGB */
    {
        png_color pal[2] = {{1, 2, 3}, {4, 5, 6}};
        uint8_t idx[1] = {0x40}; /* 1-bit: 0,1,0,0 */
        mbuf m = make_png(4, 1, 1, PNG_COLOR_TYPE_PALETTE, 0, idx, 1, pal, 2,
                          NULL, 0, NULL, NULL, 0);
        r = io_read_image_mem(m.p, m.n, "pal1.png", &im, err, sizeof err);
        CHECK(r == 0 && im.img.channels == 3 && im.img.bit_depth == 8,
              "1-bit palette -> RGB 8");
        if (r == 0) {
            const uint8_t *p = im.img.pixels;
            CHECK(p[0] == 1 && p[3] == 4 && p[6] == 1, "1-bit palette samples");
            io_image_free(&im);
        }
        free(m.p);
    }
    /* gray 1, 2, 4-bit keeps its depth and values, interlaced or not, and
       is written back as the same depth */
    {
        int d, il;
        for (d = 1; d <= 4; d *= 2)
            for (il = 0; il < 2; il++) {
                /* 5x3: pixel 0 of each row = max, the others 0 */
                uint32_t maxv = (1u << d) - 1u;
                /* rows of 5 d-bit pixels: (5 d + 7) / 8 bytes each */
                size_t rb = (5 * (size_t)d + 7) / 8;
                uint8_t row[9] = {0};
                mbuf m;
                uint8_t *enc = NULL;
                size_t encn = 0;
                row[0] = row[rb] = row[2 * rb] = (uint8_t)(maxv << (8 - d));
                st_warnings = 0;
                m = make_png(5, 3, d, PNG_COLOR_TYPE_GRAY,
                             il ? PNG_INTERLACE_ADAM7 : 0, row, rb, NULL, 0,
                             NULL, 0, NULL, NULL, 0);
                r = io_read_image_mem(m.p, m.n, "g.png", &im, err, sizeof err);
                CHECK(r == 0 && im.img.channels == 1 &&
                          im.img.bit_depth == (uint32_t)d && st_warnings == 0,
                      "low-depth gray keeps its depth, without warnings");
                if (r == 0) {
                    const uint8_t *p = im.img.pixels;
                    CHECK(p[0] == maxv && p[1] == 0 && p[5] == maxv &&
                              p[10] == maxv && p[14] == 0,
                          "low-depth gray samples");
                    r = io_encode_image(&im.img, IO_FORMAT_PNG, NULL, 0, "g2.png",
                                        &enc, &encn, err, sizeof err);
                    CHECK(r == 0 && encn > 25 && enc[24] == d,
                          "low-depth gray written at its depth");
                    free(enc);
                    io_image_free(&im);
                }
                free(m.p);
            }
    }
    /* gray with tRNS -> gray+alpha */
    {
        png_color_16 tc;
        uint8_t row[3] = {7, 9, 7};
        memset(&tc, 0, sizeof tc);
        tc.gray = 7;
        {
            mbuf m = make_png(3, 1, 8, PNG_COLOR_TYPE_GRAY, 0, row, 3, NULL, 0,
                              NULL, 0, &tc, NULL, 0);
            r = io_read_image_mem(m.p, m.n, "gt.png", &im, err, sizeof err);
            CHECK(r == 0 && im.img.channels == 2, "gray+tRNS -> GA");
            if (r == 0) {
                const uint8_t *p = im.img.pixels;
                CHECK(p[0] == 7 && p[1] == 0 && p[2] == 9 && p[3] == 255,
                      "gray+tRNS samples");
                io_image_free(&im);
            }
            free(m.p);
        }
    }
    /* interlaced 16-bit RGB, 13x11 */
    {
        const uint32_t w = 13, h = 11;
        mbuf m;
        for (y = 0; y < h; y++)
            for (x = 0; x < w * 3; x++) {
                uint16_t v = (uint16_t)(y * 5000 + x * 37 + 1);
                rows[(y * w * 3 + x) * 2] = (uint8_t)(v >> 8);
                rows[(y * w * 3 + x) * 2 + 1] = (uint8_t)v;
            }
        m = make_png(w, h, 16, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_ADAM7, rows,
                     w * 6, NULL, 0, NULL, 0, NULL, NULL, 1);
        r = io_read_image_mem(m.p, m.n, "i16.png", &im, err, sizeof err);
        CHECK(r == 0 && im.img.channels == 3 && im.img.bit_depth == 16,
              "interlaced 16-bit RGB");
        if (r == 0) {
            int ok = 1;
            const uint16_t *p = im.img.pixels;
            for (y = 0; y < h; y++)
                for (x = 0; x < w * 3; x++)
                    if (p[y * w * 3 + x] != (uint16_t)(y * 5000 + x * 37 + 1))
                        ok = 0;
            CHECK(ok, "interlaced 16-bit samples in native order");
            CHECK(im.meta_count == 4, "4 metadata items");
            if (im.meta_count == 4) {
                size_t k;
                int t = 0, xmp = 0, exif = 0, z = 0;
                for (k = 0; k < 4; k++) {
                    const srsw_metadata *md = &im.meta[k];
                    if (md->kind == SRSW_META_TEXT &&
                        strcmp(md->name, "Title") == 0 && md->size == 5 &&
                        memcmp(md->data, "caf\xc3\xa9", 5) == 0)
                        t = 1;
                    if (md->kind == SRSW_META_TEXT &&
                        strcmp(md->name, "Comment") == 0 && md->size == 14)
                        z = 1;
                    if (md->kind == SRSW_META_XMP && md->size == 12)
                        xmp = 1;
                    if (md->kind == SRSW_META_EXIF && md->size == 10)
                        exif = 1;
                }
                CHECK(t && z && xmp && exif, "metadata kinds and contents");
            }
            /* write back to PNG and read again: same samples and metadata */
            {
                uint8_t *enc;
                size_t encn;
                io_image im2;
                r = io_encode_image(&im.img, IO_FORMAT_PNG, im.meta,
                                    im.meta_count, "x.png", &enc, &encn, err,
                                    sizeof err);
                CHECK(r == 0, "encode PNG with metadata");
                if (r == 0) {
                    r = io_read_image_mem(enc, encn, "x.png", &im2, err,
                                          sizeof err);
                    CHECK(r == 0 && im2.meta_count == 4 &&
                              memcmp(im2.img.pixels, im.img.pixels,
                                     (size_t)w * h * 6) == 0,
                          "PNG round trip with metadata");
                    if (r == 0)
                        io_image_free(&im2);
                    free(enc);
                }
            }
            io_image_free(&im);
        }
        free(m.p);
    }
    /* 12-bit written by image_io (sBIT) reads back as 12-bit, and so does a
       zero-padded 16-bit PNG with sBIT 12 made by libpng directly */
    {
        srsw_image s;
        uint16_t px[6] = {0, 4095, 1234, 2048, 1, 4094};
        uint8_t *enc;
        size_t encn;
        s.width = 3;
        s.height = 2;
        s.channels = 1;
        s.bit_depth = 12;
        s.stride = 0;
        s.pixels = px;
        r = io_encode_image(&s, IO_FORMAT_PNG, NULL, 0, "s.png", &enc, &encn,
                            err, sizeof err);
        CHECK(r == 0, "encode 12-bit PNG");
        if (r == 0) {
            r = io_read_image_mem(enc, encn, "s.png", &im, err, sizeof err);
            CHECK(r == 0 && im.img.bit_depth == 12 &&
                      memcmp(im.img.pixels, px, sizeof px) == 0,
                  "12-bit PNG round trip via sBIT");
            if (r == 0)
                io_image_free(&im);
            free(enc);
        }
        {
            png_color_8 sb;
            mbuf m;
            memset(&sb, 0, sizeof sb);
            sb.gray = 12;
            for (x = 0; x < 6; x++) {
                uint16_t v = (uint16_t)(px[x] << 4);
                rows[2 * x] = (uint8_t)(v >> 8);
                rows[2 * x + 1] = (uint8_t)v;
            }
            m = make_png(3, 2, 16, PNG_COLOR_TYPE_GRAY, 0, rows, 6, NULL, 0,
                         NULL, 0, NULL, &sb, 0);
            r = io_read_image_mem(m.p, m.n, "pad.png", &im, err, sizeof err);
            CHECK(r == 0 && im.img.bit_depth == 12 &&
                      memcmp(im.img.pixels, px, sizeof px) == 0,
                  "zero-padded sBIT 12 -> 12-bit");
            if (r == 0)
                io_image_free(&im);
            free(m.p);
        }
        /* 5-bit RGB written as 8-bit PNG */
        {
            uint8_t p5[6] = {0, 31, 17, 3, 30, 16};
            s.width = 2;
            s.height = 1;
            s.channels = 3;
            s.bit_depth = 5;
            s.pixels = p5;
            r = io_encode_image(&s, IO_FORMAT_PNG, NULL, 0, "s5.png", &enc,
                                &encn, err, sizeof err);
            CHECK(r == 0, "encode 5-bit PNG");
            if (r == 0) {
                r = io_read_image_mem(enc, encn, "s5.png", &im, err,
                                      sizeof err);
                CHECK(r == 0 && im.img.bit_depth == 5 &&
                          memcmp(im.img.pixels, p5, sizeof p5) == 0,
                      "5-bit PNG round trip via sBIT");
                if (r == 0)
                    io_image_free(&im);
                free(enc);
            }
        }
    }
    /* PNM header variants and errors */
    {
        static const struct {
            const char *data;
            size_t len;
            int ok;
            uint32_t ch, depth;
            const char *msg;
        } cases[] = {
            {S("P5\n# c\n2 1\n# c2\n255\n\x01\x02"), 1, 1, 8, NULL},
            {S("P5 2 1 100 \x01\x02"), 1, 1, 7, NULL},
            {S("P5 2 1 100 \x01\x65"), 0, 0, 0, "is 101, above maxval 100"},
            {S("P6 1 1 1023 \x03\xff\x00\x00\x01\x00"), 1, 3, 10, NULL},
            {S("P6 1 1 256 \x01\x00\x00\x00\x00\x01"), 1, 3, 9, NULL},
            {S("P5 0 5 255 "), 0, 0, 0, "image is 0x5"},
            {S("P5 70000 1 255 "), 0, 0, 0, "dimensions 70000x1 exceed 65535"},
            {S("P5 2 2 255 \x01"), 0, 0, 0, "truncated"},
            {S("P5 2 2 0 \x01\x01\x01\x01"), 0, 0, 0, "maxval 0"},
            {S("P5 2 2 65536 \x01\x01\x01\x01"), 0, 0, 0, "maxval"},
            {S("P7\nWIDTH 1\nHEIGHT 1\nDEPTH 2\nMAXVAL 65535\nTUPLTYPE "
               "GRAYSCALE_ALPHA\nENDHDR\n\x12\x34\xff\xff"),
             1, 2, 16, NULL},
            {"P7\nWIDTH 1\nHEIGHT 1\nDEPTH 3\nMAXVAL 255\nTUPLTYPE "
             "RGB_ALPHA\nENDHDR\n\x01\x02\x03",
             0, 0, 0, 0, "does not match"},
            {"P7\nWIDTH 1\nHEIGHT 1\nDEPTH 4\nMAXVAL 255\nENDHDR\n\x01\x02\x03\x04",
             0, 1, 4, 8, NULL},
            {"P7\nWIDTH 1\nHEIGHT 1\nDEPTH 4\nMAXVAL 255\n", 0, 0, 0, 0,
             "ENDHDR"},
            {"P3 1 1 255 1 2 3", 0, 0, 0, 0, "not supported"},
            {"GIF89a", 0, 0, 0, 0, "not a PNG or PNM"},
            {"", 0, 0, 0, 0, "empty"},
        };
        size_t k;
        for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
            size_t len = cases[k].len ? cases[k].len : strlen(cases[k].data);
            char what[600];
            r = io_read_image_mem((const uint8_t *)cases[k].data, len, "t.pnm",
                                  &im, err, sizeof err);
            snprintf(what, sizeof what, "PNM case %zu (%s)", k,
                     r ? err : "ok");
            if (cases[k].ok) {
                CHECK(r == 0 && im.img.channels == cases[k].ch &&
                          im.img.bit_depth == cases[k].depth,
                      what);
            } else {
                CHECK(r != 0 && strstr(err, cases[k].msg) != NULL, what);
            }
            if (r == 0)
                io_image_free(&im);
        }
        /* 10-bit sample value check */
        r = io_read_image_mem((const uint8_t *)"P6 1 1 1023 \x03\xff\x00\x00\x01\x00",
                              18, "t.ppm", &im, err, sizeof err);
        if (r == 0) {
            const uint16_t *p = im.img.pixels;
            CHECK(p[0] == 1023 && p[1] == 0 && p[2] == 256,
                  "16-bit PNM samples big-endian -> native");
            io_image_free(&im);
        }
    }
    /* PNG with huge IHDR dimensions: clear message, no allocation */
    {
        static const uint8_t ihdr_big[] = {
            0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13,
            'I', 'H', 'D', 'R', 0, 1, 0x11, 0x70, 0, 0, 0, 1, 8, 0, 0, 0, 0};
        uint8_t buf[64];
        uint32_t crc;
        memcpy(buf, ihdr_big, sizeof ihdr_big);
        crc = (uint32_t)crc32(0, buf + 12, 17);
        buf[29] = (uint8_t)(crc >> 24);
        buf[30] = (uint8_t)(crc >> 16);
        buf[31] = (uint8_t)(crc >> 8);
        buf[32] = (uint8_t)crc;
        r = io_read_image_mem(buf, 33, "big.png", &im, err, sizeof err);
        CHECK(r != 0 && strstr(err, "width exceeds user limit") &&
                  strstr(err, "limit is 65535"),
              "PNG dimension limit message");
    }
    /* PNM writing: .pgm refuses RGB, .pnm picks PAM for gray+alpha */
    {
        srsw_image s;
        uint8_t px[8] = {1, 2, 3, 4, 5, 6, 7, 8};
        uint8_t *enc;
        size_t encn;
        s.width = 2;
        s.height = 1;
        s.channels = 3;
        s.bit_depth = 8;
        s.stride = 0;
        s.pixels = px;
        r = io_encode_image(&s, IO_FORMAT_PGM, NULL, 0, "x.pgm", &enc, &encn,
                            err, sizeof err);
        CHECK(r != 0, ".pgm refuses 3 channels");
        s.channels = 2;
        r = io_encode_image(&s, IO_FORMAT_PNM, NULL, 0, "x.pnm", &enc, &encn,
                            err, sizeof err);
        CHECK(r == 0 && encn > 2 && memcmp(enc, "P7", 2) == 0,
              ".pnm gives PAM for 2 channels");
        if (r == 0)
            free(enc);
    }
    printf("image_io selftest: %d passed, %d failed\n", st_pass, st_fail);
    return st_fail ? 1 : 0;
}

/* An s-bit picture in a DEPTH-bit PNG (1, 2, 4 gray; 8, 16) with sBIT s:
 * MODE padded (value << (DEPTH - s)), replicated, or raw (DEPTH-bit values,
 * so the sBIT does not describe them). */
static int cmd_sbitpng(int argc, char **argv)
{
    static const int ctypes[5] = {0, PNG_COLOR_TYPE_GRAY,
                                  PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                  PNG_COLOR_TYPE_RGB_ALPHA};
    long w, h, c, d, sb, seed;
    const char *mode = argc > 7 ? argv[7] : "";
    int raw = strcmp(mode, "raw") == 0, pad = strcmp(mode, "padded") == 0;
    uint16_t *buf;
    uint8_t *rows;
    size_t rowbytes, x, y, n;
    png_color_8 sbit;
    mbuf m;
    FILE *f;
    if (argc != 10 || cli_parse_long(argv[2], 1, 4096, &w) ||
        cli_parse_long(argv[3], 1, 4096, &h) || cli_parse_long(argv[4], 1, 4, &c) ||
        cli_parse_long(argv[5], 1, 16, &d) || cli_parse_long(argv[6], 1, 16, &sb) ||
        (!raw && !pad && strcmp(mode, "replicated") != 0) ||
        cli_parse_long(argv[8], 0, 1000000, &seed) || sb > d) {
        fprintf(stderr, "usage: sbitpng W H C DEPTH SBIT padded|replicated|raw "
                "SEED OUT\n");
        return 2;
    }
    buf = synth(w, h, c, (1u << (raw ? d : sb)) - 1u, seed);
    n = (size_t)w * (size_t)c;
    rowbytes = d == 16 ? 2 * n : d == 8 ? n : (n * (size_t)d + 7) / 8;
    rows = calloc(rowbytes, (size_t)h);
    for (y = 0; buf && rows && y < (size_t)h; y++)
        for (x = 0; x < n; x++) {
            uint32_t v = buf[y * n + x], s = (uint32_t)sb, k;
            if (!raw) {
                uint32_t r = 0;
                for (k = 0; k < (uint32_t)d; k += s) /* replicate downwards */
                    r |= (v << (d - s)) >> k;
                v = pad ? v << (d - s) : r & ((1u << d) - 1u);
            }
            if (d == 16) {
                rows[y * rowbytes + 2 * x] = (uint8_t)(v >> 8);
                rows[y * rowbytes + 2 * x + 1] = (uint8_t)v;
            } else if (d == 8) {
                rows[y * rowbytes + x] = (uint8_t)v;
            } else {
                rows[y * rowbytes + x * (size_t)d / 8] |=
                    (uint8_t)(v << (8 - d - (x * (size_t)d) % 8));
            }
        }
    memset(&sbit, 0, sizeof sbit);
    sbit.red = sbit.green = sbit.blue = sbit.gray = sbit.alpha = (png_byte)sb;
    m = make_png((uint32_t)w, (uint32_t)h, (int)d, ctypes[c], 0, rows, rowbytes,
                 NULL, 0, NULL, 0, NULL, &sbit, 0);
    free(buf);
    free(rows);
    f = m.p ? fopen(argv[9], "wb") : NULL;
    if (!f || fwrite(m.p, 1, m.n, f) != m.n || fclose(f)) {
        fprintf(stderr, "sbitpng: cannot make %s\n", argv[9]);
        return 2;
    }
    free(m.p);
    return 0;
}

/* interlace IN OUT.png: an 8-bit RGB image as an interlaced (Adam7) PNG. */
static int cmd_interlace(int argc, char **argv)
{
    io_image a;
    char err[512];
    mbuf m;
    FILE *f;
    if (argc != 4)
        return 2;
    if (io_read_image_path(argv[2], &a, err, sizeof err) ||
        a.img.channels != 3 || a.img.bit_depth != 8) {
        fprintf(stderr, "interlace: %s: needs an 8-bit RGB image\n", argv[2]);
        return 2;
    }
    m = make_png(a.img.width, a.img.height, 8, PNG_COLOR_TYPE_RGB, 1,
                 a.img.pixels, a.img.stride, NULL, 0, NULL, 0, NULL, NULL, 0);
    io_image_free(&a);
    f = m.p ? fopen(argv[3], "wb") : NULL;
    if (!f || fwrite(m.p, 1, m.n, f) != m.n || fclose(f)) {
        fprintf(stderr, "interlace: cannot make %s\n", argv[3]);
        return 2;
    }
    free(m.p);
    return 0;
}

/* Copy IN (a PNG or an .rsw file: both are signature + length/type/data/CRC
 * chunks) to OUT with one bit of the CRC of its first TYPE chunk flipped. */
static int cmd_badcrc(int argc, char **argv)
{
    uint8_t *d;
    size_t n, at;
    char err[512];
    if (argc != 5 || cli_read_file(argv[2], SIZE_MAX, &d, &n, err, sizeof err))
        return 2;
    at = find_chunk(d, n, argv[4]);
    if (at + 12 > n || at + 12 + be32(d + at) > n) {
        fprintf(stderr, "badcrc: no %s chunk in %s\n", argv[4], argv[2]);
        return 2;
    }
    d[at + 8 + be32(d + at)] ^= 0x01;
    if (cli_write_file_atomic(argv[3], d, n, err, sizeof err)) {
        fprintf(stderr, "badcrc: %s\n", err);
        return 2;
    }
    free(d);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: cli_helper gen|genmax|sbitpng|cmp|cmpcoded|"
                        "dims|layout|convert|meta|badcrc|box|crop|wholedec|"
                        "interlace|"
                        "selftest "
                        "...\n");
        return 2;
    }
    if (strcmp(argv[1], "gen") == 0)
        return cmd_gen(argc, argv);
    if (strcmp(argv[1], "cmp") == 0 || strcmp(argv[1], "cmpcoded") == 0)
        return cmd_cmp(argc, argv);
    if (strcmp(argv[1], "genmax") == 0)
        return cmd_genmax(argc, argv);
    if (strcmp(argv[1], "layout") == 0)
        return cmd_layout(argc, argv);
    if (strcmp(argv[1], "sbitpng") == 0)
        return cmd_sbitpng(argc, argv);
    if (strcmp(argv[1], "badcrc") == 0)
        return cmd_badcrc(argc, argv);
    if (strcmp(argv[1], "dims") == 0)
        return cmd_dims(argc, argv);
    if (strcmp(argv[1], "convert") == 0)
        return cmd_convert(argc, argv);
    if (strcmp(argv[1], "meta") == 0)
        return cmd_meta(argc, argv);
    if (strcmp(argv[1], "box") == 0)
        return cmd_box(argc, argv);
    if (strcmp(argv[1], "crop") == 0)
        return cmd_crop(argc, argv);
    if (strcmp(argv[1], "wholedec") == 0)
        return cmd_wholedec(argc, argv);
    if (strcmp(argv[1], "interlace") == 0)
        return cmd_interlace(argc, argv);
    if (strcmp(argv[1], "selftest") == 0)
        return selftest();
    fprintf(stderr, "cli_helper: unknown command %s\n", argv[1]);
    return 2;
}
