/* image_io.c - io_image, and reading and writing dispatched by format to
 * png_io.c and pnm_io.c; see image_io.h. */
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io_int.h"

/* ---- io_image ----------------------------------------------------------- */

void io_image_init(io_image *im)
{
    memset(im, 0, sizeof *im);
}

void io_image_free(io_image *im)
{
    size_t i;
    if (!im)
        return;
    free(im->img.pixels);
    free(im->file.pixels);
    for (i = 0; i < im->meta_count; i++)
        free((void *)im->meta[i].data);
    free(im->meta);
    io_image_init(im);
}

const srsw_image *io_image_file_samples(const io_image *im)
{
    return im->file.pixels ? &im->file : &im->img;
}

int io_image_add_metadata(io_image *im, uint32_t kind, const char *name,
                          const uint8_t *data, size_t size)
{
    srsw_metadata *m;
    uint8_t *copy;
    if (im->meta_count >= SIZE_MAX / sizeof *im->meta - 1)
        return -1;
    m = realloc(im->meta, (im->meta_count + 1) * sizeof *m);
    if (!m)
        return -1;
    im->meta = m;
    copy = malloc(size ? size : 1);
    if (!copy)
        return -1;
    if (size)
        memcpy(copy, data, size);
    m = &im->meta[im->meta_count];
    memset(m, 0, sizeof *m);
    m->kind = kind;
    if (name) {
        size_t n = strlen(name);
        if (n >= sizeof m->name)
            n = sizeof m->name - 1;
        memcpy(m->name, name, n);
        m->name[n] = '\0';
    }
    m->data = copy;
    m->size = size;
    im->meta_count++;
    return 0;
}

const char *io_meta_kind_name(uint32_t kind)
{
    switch (kind) {
    case SRSW_META_ICC: return "ICC";
    case SRSW_META_EXIF: return "EXIF";
    case SRSW_META_XMP: return "XMP";
    case SRSW_META_TEXT: return "TEXT";
    default: return "unknown";
    }
}

int io_alloc_pixels(srsw_image *img, uint32_t w, uint32_t h, uint32_t ch,
                    uint32_t depth, const char *name, char *err,
                    size_t errlen)
{
    size_t row = srsw_image_row_bytes(w, ch, depth);
    if (row == 0 || h == 0 || (size_t)h > SIZE_MAX / row) {
        cli_set_err(err, errlen, "%s: a %ux%u image with %u channels is too "
                    "large", name, w, h, ch);
        return -1;
    }
    img->pixels = malloc(row * h);
    if (!img->pixels) {
        cli_set_err(err, errlen, "%s: out of memory for a %ux%u image (%zu "
                    "bytes)", name, w, h, row * h);
        return -1;
    }
    img->width = w;
    img->height = h;
    img->channels = ch;
    img->bit_depth = depth;
    img->stride = row;
    return 0;
}

/* ---- warnings ------------------------------------------------------------ */

static io_warn_fn warn_handler;

void io_set_warning_handler(io_warn_fn fn)
{
    warn_handler = fn;
}

void io_warn(const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (warn_handler)
        warn_handler(msg);
    else
        fprintf(stderr, "warning: %s\n", msg);
}

/* ---- reading ------------------------------------------------------------- */

int io_detect_format(const uint8_t *data, size_t size, const char *name,
                     char *err, size_t errlen)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a,
                                       '\n'};
    if (size == 0)
        cli_set_err(err, errlen, "%s: empty input", name);
    else if (size >= 8 && memcmp(data, png_sig, 8) == 0)
        return IO_FORMAT_PNG;
    else if (size >= 2 && data[0] == 'P' && (data[1] == '5' || data[1] == '6'))
        return IO_FORMAT_PNM;
    else if (size >= 3 && data[0] == 'P' && data[1] == '7' &&
             (data[2] == '\n' || data[2] == '\r' || data[2] == ' '))
        return IO_FORMAT_PNM;
    else if (size >= 2 && data[0] == 'P' && data[1] >= '1' && data[1] <= '4')
        cli_set_err(err, errlen, "%s: PNM type P%c is not supported (use P5, "
                    "P6 or P7)", name, data[1]);
    else if (size >= 4 && memcmp(data, "\x89PNG", 4) == 0)
        cli_set_err(err, errlen, "%s: damaged PNG signature", name);
    else
        cli_set_err(err, errlen, "%s: not a PNG or PNM image", name);
    return -1;
}

int io_read_image_mem(const uint8_t *data, size_t size, const char *name,
                      io_image *out, char *err, size_t errlen)
{
    int r = -1, format;
    if (!name)
        name = "input";
    io_image_init(out);
    format = io_detect_format(data, size, name, err, errlen);
    if (format == IO_FORMAT_PNG)
        r = io_read_png(data, size, name, out, err, errlen);
    else if (format == IO_FORMAT_PNM)
        r = io_read_pnm(data, size, name, out, err, errlen);
    if (r)
        io_image_free(out);
    return r;
}

int io_read_image_path(const char *path, io_image *out, char *err,
                       size_t errlen)
{
    uint8_t *data;
    size_t size;
    int r;
    io_image_init(out);
    if (cli_read_file(path, SIZE_MAX, &data, &size, err, errlen))
        return -1;
    r = io_read_image_mem(data, size, cli_input_name(path), out, err, errlen);
    free(data);
    return r;
}

/* ---- writing ------------------------------------------------------------- */

int io_format_for_path(const char *path)
{
    static const struct { const char *ext; int format; } exts[] = {
        {".pgm", IO_FORMAT_PGM}, {".ppm", IO_FORMAT_PPM},
        {".pnm", IO_FORMAT_PNM}, {".pam", IO_FORMAT_PAM}};
    size_t i;
    for (i = 0; path && i < sizeof exts / sizeof exts[0]; i++)
        if (cli_ends_with(path, exts[i].ext))
            return exts[i].format;
    return IO_FORMAT_PNG;
}

const char *io_format_name(int format)
{
    switch (format) {
    case IO_FORMAT_PNG: return "PNG";
    case IO_FORMAT_PGM: return "PGM";
    case IO_FORMAT_PPM: return "PPM";
    case IO_FORMAT_PNM: return "PNM";
    case IO_FORMAT_PAM: return "PAM";
    default: return "unknown";
    }
}

/* Can the writers take an image of this shape?  (Pixels aside.) */
static int check_shape(const srsw_image *img, const char *name, char *err,
                       size_t errlen)
{
    if (!img || img->width == 0 || img->height == 0 || img->channels < 1 ||
        img->channels > 4 || img->bit_depth < 1 || img->bit_depth > 16) {
        cli_set_err(err, errlen, "%s: invalid image to write", name);
        return -1;
    }
    if (img->width > IO_MAX_DIMENSION || img->height > IO_MAX_DIMENSION) {
        cli_set_err(err, errlen, "%s: dimensions %ux%u exceed %u", name,
                    img->width, img->height, IO_MAX_DIMENSION);
        return -1;
    }
    return 0;
}

/* The layout to write img with in `format`: the item's, else the format's
 * default.  PNG: depths it cannot hold natively are bit-replicated into 8
 * or 16 bits with sBIT, and maxvals other than 2^n - 1 are refused. */
static int target_layout(const srsw_image *img, int format,
                         const srsw_metadata *meta, size_t meta_count,
                         const char *name, io_layout *l, char *err,
                         size_t errlen)
{
    char text[96];
    if (io_layout_from_meta(meta, meta_count, img->bit_depth, l) < 0)
        io_warn("%s: ignoring a malformed '%s' metadata item, or one made for "
                "another bit depth (samples written as decoded)", name,
                IO_LAYOUT_KEY);
    if (format != IO_FORMAT_PNG)
        return io_pnm_check(format, img->channels, name, err, errlen);
    if (l->maxval != (1u << l->file_bits) - 1u) {
        io_layout_format(l, text, sizeof text);
        cli_set_err(err, errlen, "%s: the samples are relative to PNM maxval "
                    "%u, which a PNG cannot hold without rescaling (layout "
                    "'%s'); write .pgm, .ppm, .pnm or .pam instead", name,
                    l->maxval, text);
        return -1;
    }
    if (l->mode == IO_LAYOUT_STORED && !io_png_depth_ok(l->bits, img->channels)) {
        l->mode = IO_LAYOUT_REPLICATED;
        l->file_bits = l->bits < 8 ? 8 : 16;
        l->maxval = (1u << l->file_bits) - 1u;
        l->sbit = l->bits;
    }
    return 0;
}

/* ---- the row writer -------------------------------------------------------- */

struct io_writer {
    int format;
    const char *name;
    const srsw_metadata *meta;
    size_t meta_count;
    io_layout layout;
    srsw_image shape;    /* the coded samples' shape */
    srsw_image file;     /* the file samples' shape; pixels: one row */
    uint32_t y;          /* rows written */
    io_put_fn put;
    void *user;
    io_row_encoder enc;  /* enc.state is NULL until the header is out */
};

int io_writer_open(io_writer **out, const srsw_image *shape, int format,
                   const srsw_metadata *meta, size_t meta_count,
                   const char *name, io_put_fn put, void *user, char *err,
                   size_t errlen)
{
    io_writer *w;
    size_t row;
    *out = NULL;
    if (!name)
        name = "output";
    w = calloc(1, sizeof *w);
    if (!w) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    if (check_shape(shape, name, err, errlen) ||
        target_layout(shape, format, meta, meta_count, name, &w->layout, err,
                      errlen)) {
        free(w);
        return -1;
    }
    w->format = format;
    w->name = name;
    w->meta = meta;
    w->meta_count = meta_count;
    w->shape = *shape;
    w->shape.pixels = NULL;
    w->file = w->shape;
    w->file.bit_depth = w->layout.file_bits;
    row = srsw_image_row_bytes(w->file.width, w->file.channels,
                               w->file.bit_depth);
    w->file.stride = row;
    w->file.pixels = row ? malloc(row) : NULL;
    if (!w->file.pixels) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        free(w);
        return -1;
    }
    w->put = put;
    w->user = user;
    *out = w;
    return 0;
}

static int writer_begin(io_writer *w, char *err, size_t errlen)
{
    if (w->format == IO_FORMAT_PNG)
        return io_png_begin(&w->file, w->layout.sbit, w->meta, w->meta_count,
                            w->name, w->put, w->user, &w->enc, err, errlen);
    return io_pnm_begin(&w->file, w->format, w->layout.maxval, w->name,
                        w->put, w->user, &w->enc, err, errlen);
}

/* Rows that are the file's bytes as they are: straight from pixels to
 * put, in one call when they are contiguous. */
static int put_raw_rows(io_writer *w, const uint8_t *pixels, size_t stride,
                        uint32_t rows, char *err, size_t errlen)
{
    size_t row = w->file.stride;
    uint32_t k;
    if (stride == row) {
        w->y += rows;
        return w->put(w->user, pixels, row * rows, err, errlen);
    }
    for (k = 0; k < rows; k++, w->y++)
        if (w->put(w->user, pixels + (size_t)k * stride, row, err, errlen))
            return -1;
    return 0;
}

int io_writer_rows(io_writer *w, const void *pixels, size_t stride,
                   uint32_t rows, char *err, size_t errlen)
{
    size_t nsamp = (size_t)w->shape.width * w->shape.channels;
    uint32_t k;
    if (rows > w->shape.height - w->y) {
        cli_set_err(err, errlen, "%s: more rows than the image's %u", w->name,
                    w->shape.height);
        return -1;
    }
    if (!w->enc.state && writer_begin(w, err, errlen))
        return -1;
    if (w->enc.raw && io_layout_is_identity(&w->layout, w->shape.bit_depth))
        return put_raw_rows(w, (const uint8_t *)pixels, stride, rows, err,
                            errlen);
    for (k = 0; k < rows; k++) {
        io_layout_restore_row(&w->layout,
                              (const uint8_t *)pixels + (size_t)k * stride,
                              w->shape.bit_depth, nsamp, w->file.pixels);
        if (w->enc.row(w->enc.state, w->file.pixels, err, errlen))
            return -1;
        w->y++;
    }
    return 0;
}

int io_writer_finish(io_writer *w, char *err, size_t errlen)
{
    if (w->y != w->shape.height) {
        cli_set_err(err, errlen, "%s: %u of the image's %u rows were given",
                    w->name, w->y, w->shape.height);
        return -1;
    }
    return w->enc.end(w->enc.state, err, errlen);
}

void io_writer_free(io_writer *w)
{
    if (!w)
        return;
    if (w->enc.state)
        w->enc.release(w->enc.state);
    free(w->file.pixels);
    free(w);
}

/* ---- whole images ------------------------------------------------------------ */

typedef struct membuf {
    uint8_t *p;
    size_t len, cap;
} membuf;

static int membuf_put(void *user, const void *d, size_t n, char *err,
                      size_t errlen)
{
    membuf *m = user;
    if (n > m->cap - m->len) {
        size_t ncap = m->cap ? m->cap : 4096;
        uint8_t *np;
        while (ncap - m->len < n && ncap <= SIZE_MAX / 2)
            ncap *= 2;
        np = ncap - m->len >= n ? realloc(m->p, ncap) : NULL;
        if (!np) {
            cli_set_err(err, errlen, "out of memory for the encoded image");
            return -1;
        }
        m->p = np;
        m->cap = ncap;
    }
    memcpy(m->p + m->len, d, n);
    m->len += n;
    return 0;
}

/* io_rows_fn pushing the rows of a whole image. */
static int push_image(void *user, io_writer *w, char *err, size_t errlen)
{
    const srsw_image *img = user;
    size_t stride = img->stride ? img->stride
                                : srsw_image_row_bytes(img->width,
                                                       img->channels,
                                                       img->bit_depth);
    if (!img->pixels || stride < srsw_image_row_bytes(img->width, img->channels,
                                                      img->bit_depth)) {
        cli_set_err(err, errlen, "invalid image stride or pixels");
        return -1;
    }
    return io_writer_rows(w, img->pixels, stride, img->height, err, errlen);
}

int io_encode_image(const srsw_image *img, int format,
                    const srsw_metadata *meta, size_t meta_count,
                    const char *name, uint8_t **out, size_t *out_size,
                    char *err, size_t errlen)
{
    membuf m = {NULL, 0, 0};
    io_writer *w;
    int r;
    *out = NULL;
    *out_size = 0;
    if (io_writer_open(&w, img, format, meta, meta_count, name, membuf_put,
                       &m, err, errlen))
        return -1;
    r = push_image((void *)img, w, err, errlen);
    if (r == 0)
        r = io_writer_finish(w, err, errlen);
    io_writer_free(w);
    if (r) {
        free(m.p);
        return -1;
    }
    *out = m.p;
    *out_size = m.len;
    return 0;
}

static int outfile_put(void *user, const void *d, size_t n, char *err,
                       size_t errlen)
{
    return cli_out_write(user, d, n, err, errlen);
}

int io_write_image_rows(const char *path, const srsw_image *shape,
                        const srsw_metadata *meta, size_t meta_count,
                        io_rows_fn produce, void *user, char *err,
                        size_t errlen)
{
    const char *name = strcmp(path, "-") == 0 ? "standard output" : path;
    cli_outfile o;
    io_writer *w;
    /* refuse the image before opening: a FIFO's open waits for a reader */
    if (io_writer_open(&w, shape, io_format_for_path(path), meta, meta_count,
                       name, outfile_put, &o, err, errlen))
        return -1;
    if (cli_out_open(&o, path, err, errlen)) {
        io_writer_free(w);
        return -1;
    }
    if (produce(user, w, err, errlen) || io_writer_finish(w, err, errlen)) {
        io_writer_free(w);
        cli_out_abort(&o);
        return -1;
    }
    io_writer_free(w);
    return cli_out_commit(&o, err, errlen);
}

int io_write_image(const char *path, const srsw_image *img,
                   const srsw_metadata *meta, size_t meta_count, char *err,
                   size_t errlen)
{
    return io_write_image_rows(path, img, meta, meta_count, push_image,
                               (void *)img, err, errlen);
}
