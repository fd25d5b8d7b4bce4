/* png_io.c - PNG reading and writing with libpng; see image_io.h. */
#include <png.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io_int.h"

#define XMP_KEYWORD "XML:com.adobe.xmp"
/* Largest ancillary chunk (decompressed) accepted from a PNG. */
#define IO_MAX_CHUNK_BYTES (64u << 20)
#define IO_MAX_DIMENSION_TEXT "65535" /* IO_MAX_DIMENSION */

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    uint8_t b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* ---- Latin-1 / UTF-8 ---------------------------------------------------- */

/* Latin-1 -> UTF-8 into a new buffer (NUL-terminated). */
static char *latin1_to_utf8(const char *s, size_t n, size_t *out_len)
{
    size_t i, k = 0;
    char *o;
    if (n > (SIZE_MAX - 1) / 2)
        return NULL;
    o = malloc(2 * n + 1);
    if (!o)
        return NULL;
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if (c < 0x80) {
            o[k++] = (char)c;
        } else {
            o[k++] = (char)(0xC0 | (c >> 6));
            o[k++] = (char)(0x80 | (c & 0x3F));
        }
    }
    o[k] = '\0';
    *out_len = k;
    return o;
}

/* Copy a Latin-1 keyword into a UTF-8 name[80], not splitting characters. */
static void keyword_to_name(const char *key, char name[80])
{
    size_t k = 0;
    for (; *key; key++) {
        unsigned char c = (unsigned char)*key;
        if (k + (c < 0x80 ? 1 : 2) >= 80)
            break;
        if (c < 0x80) {
            name[k++] = (char)c;
        } else {
            name[k++] = (char)(0xC0 | (c >> 6));
            name[k++] = (char)(0x80 | (c & 0x3F));
        }
    }
    name[k] = '\0';
}

/* UTF-8 name -> a valid PNG keyword (Latin-1, 1..79 bytes, printable, no
 * leading/trailing/double spaces).  Characters that do not fit become '_'. */
static void name_to_keyword(const char *name, const char *fallback,
                            char key[80])
{
    const unsigned char *p = (const unsigned char *)name;
    size_t k = 0;
    while (*p && k < 79) {
        unsigned c;
        if (*p < 0x80) {
            c = *p++;
        } else if ((*p & 0xE0) == 0xC0 && (p[1] & 0xC0) == 0x80) {
            c = ((unsigned)(p[0] & 0x1F) << 6) | (p[1] & 0x3F);
            p += 2;
        } else {
            /* longer or malformed sequence: skip it whole */
            p++;
            while ((*p & 0xC0) == 0x80)
                p++;
            c = '_';
        }
        if (c == ' ') {
            if (k == 0 || key[k - 1] == ' ')
                continue;
        } else if (!((c >= 33 && c <= 126) || (c >= 161 && c <= 255))) {
            c = '_';
        }
        key[k++] = (char)c;
    }
    while (k > 0 && key[k - 1] == ' ')
        k--;
    key[k] = '\0';
    if (k == 0) {
        strncpy(key, fallback, 79);
        key[79] = '\0';
    }
}

static int is_ascii(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (p[i] >= 0x80)
            return 0;
    return 1;
}

/* ---- reading ------------------------------------------------------------ */

typedef struct png_read_ctx {
    jmp_buf jmp;
    const uint8_t *data;
    size_t size, pos;
    int truncated;
    const char *name;
    char msg[200];
    char ihdr_reason[200]; /* libpng warns why IHDR is bad, then fails */
    png_bytep *rows;
    io_source *src;        /* reading row by row: the bytes come from here */
} png_read_ctx;

static void png_read_error_fn(png_structp png, png_const_charp msg)
{
    png_read_ctx *ctx = png_get_error_ptr(png);
    if (!ctx->msg[0])
        snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "PNG error");
    longjmp(ctx->jmp, 1);
}

static void png_read_warning_fn(png_structp png, png_const_charp msg)
{
    png_read_ctx *ctx = png_get_error_ptr(png);
    if (msg && strstr(msg, "in IHDR") && !ctx->ihdr_reason[0])
        snprintf(ctx->ihdr_reason, sizeof ctx->ihdr_reason, "%s", msg);
    else
        io_warn("%s: %s (ignored)", ctx->name, msg ? msg : "PNG warning");
}

static void png_mem_read_fn(png_structp png, png_bytep out, size_t n)
{
    png_read_ctx *ctx = png_get_io_ptr(png);
    if (n > ctx->size - ctx->pos) {
        ctx->truncated = 1;
        png_error(png, "truncated");
    }
    memcpy(out, ctx->data + ctx->pos, n);
    ctx->pos += n;
}

static void png_source_read_fn(png_structp png, png_bytep out, size_t n)
{
    png_read_ctx *ctx = png_get_io_ptr(png);
    char err[200];
    size_t got = io_source_read(ctx->src, out, n, err, sizeof err);
    ctx->pos = (size_t)ctx->src->consumed;
    if (got == (size_t)-1)
        png_error(png, err);
    if (got < n) {
        ctx->truncated = 1;
        ctx->size = ctx->pos;
        png_error(png, "truncated");
    }
}

static void png_read_failure(const png_read_ctx *ctx, char *err, size_t errlen)
{
    if (ctx->truncated)
        cli_set_err(err, errlen, "%s: truncated PNG data (the file ends at "
                    "byte %zu)", ctx->name, ctx->size);
    else if (strstr(ctx->msg, "CRC"))
        cli_set_err(err, errlen, "%s: bad CRC in PNG data (%s, before byte "
                    "%zu)", ctx->name, ctx->msg, ctx->pos);
    else if (ctx->ihdr_reason[0])
        cli_set_err(err, errlen, "%s: invalid PNG: %s%s", ctx->name,
                    ctx->ihdr_reason, strstr(ctx->ihdr_reason, "user limit")
                    ? " (the limit is " IO_MAX_DIMENSION_TEXT ")" : "");
    else
        cli_set_err(err, errlen, "%s: invalid PNG: %s (before byte %zu)",
                    ctx->name, ctx->msg, ctx->pos);
}

static int add_text(io_image *out, const png_text *t, const char *file)
{
    const char *key = t->key ? t->key : "";
    const char *s = t->text ? t->text : "";
    int utf8 = t->compression == PNG_ITXT_COMPRESSION_NONE ||
               t->compression == PNG_ITXT_COMPRESSION_zTXt;
    char name[80];
    size_t len = strlen(s);
    char *u;
    int r;
    if (utf8 && strcmp(key, XMP_KEYWORD) == 0)
        return io_image_add_metadata(out, SRSW_META_XMP, "",
                                     (const uint8_t *)s, len);
    keyword_to_name(key, name);
    if (strcmp(name, IO_LAYOUT_KEY) == 0) {
        io_warn("%s: text chunk '%s' dropped (the key is reserved for rsw's "
                "own use)", file, name);
        return 0;
    }
    if (utf8)
        return io_image_add_metadata(out, SRSW_META_TEXT, name,
                                     (const uint8_t *)s, len);
    u = latin1_to_utf8(s, len, &len);
    if (!u)
        return -1;
    r = io_image_add_metadata(out, SRSW_META_TEXT, name, (const uint8_t *)u,
                              len);
    free(u);
    return r;
}

static int png_collect_metadata(png_structp png, png_infop info,
                                io_image *out, const char *file)
{
    png_textp text = NULL;
    int ntext = 0, i;
    png_charp pname = NULL;
    int comp = 0;
    png_bytep prof = NULL, exif = NULL;
    png_uint_32 plen = 0, exif_len = 0;
    if (png_get_iCCP(png, info, &pname, &comp, &prof, &plen) && prof &&
        plen > 0) {
        char name[80];
        keyword_to_name(pname ? pname : "", name);
        if (io_image_add_metadata(out, SRSW_META_ICC, name, prof, plen))
            return -1;
    }
    if (png_get_eXIf_1(png, info, &exif_len, &exif) && exif && exif_len > 0 &&
        io_image_add_metadata(out, SRSW_META_EXIF, "", exif, exif_len))
        return -1;
    if (png_get_text(png, info, &text, &ntext) > 0 && text)
        for (i = 0; i < ntext; i++)
            if (add_text(out, &text[i], file))
                return -1;
    return 0;
}

/* The sBIT depth shared by every channel; 0 when absent or not shared. */
static uint32_t png_uniform_sbit(png_structp png, png_infop info, int ctype)
{
    png_color_8p sb = NULL;
    uint32_t v[4], n = 0, k;
    if (!png_get_sBIT(png, info, &sb) || !sb)
        return 0;
    if (ctype & PNG_COLOR_MASK_COLOR) {
        v[n++] = sb->red;
        v[n++] = sb->green;
        v[n++] = sb->blue;
    } else {
        v[n++] = sb->gray;
    }
    if (ctype & PNG_COLOR_MASK_ALPHA)
        v[n++] = sb->alpha;
    for (k = 1; k < n; k++)
        if (v[k] != v[0])
            return 0;
    return v[0];
}

/* Transformations to 1..4 channels of 8 or 16 bits, or of the stored 1, 2
 * or 4 bits for gray without tRNS; returns the depth of the samples. */
static uint32_t png_setup_transforms(png_structp png, png_infop info,
                                     int depth, int ctype, int interlace)
{
    int trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
    uint32_t out = depth == 16 ? 16 : 8;
    png_set_crc_action(png, PNG_CRC_DEFAULT, PNG_CRC_WARN_DISCARD);
    if (ctype == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(png);
    if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8 && !trns) {
        png_set_packing(png); /* one sample a byte, values unscaled */
        out = (uint32_t)depth;
    } else if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8) {
        png_set_expand_gray_1_2_4_to_8(png);
    }
    if (trns)
        png_set_tRNS_to_alpha(png);
    if (depth == 16 && host_is_little_endian())
        png_set_swap(png);
    if (interlace != PNG_INTERLACE_NONE)
        (void)png_set_interlace_handling(png);
    return out;
}

/* sBIT below the sample depth: code s-bit samples when that is exact, and
 * keep the samples read as im->file.  Otherwise keep the sBIT to write it
 * back. */
static int png_apply_sbit(io_image *im, uint32_t s, const char *name,
                          char *err, size_t errlen)
{
    srsw_image coded;
    int r;
    if (s == 0 || s >= im->img.bit_depth)
        return 0;
    r = io_layout_reduce(&im->img, s, &coded, &im->layout);
    if (r < 0) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    if (r == 0) {
        im->layout.sbit = s;
        return 0;
    }
    im->file = im->img;
    im->img = coded;
    return 0;
}

/* Everything that may longjmp; returns 0 or -1 with err set. */
static int read_png_body(png_structp png, png_infop info, png_read_ctx *ctx,
                         io_image *out, char *err, size_t errlen)
{
    png_uint_32 w, h, y;
    int depth, ctype, interlace;
    uint32_t sample_depth, channels;

    png_set_read_fn(png, ctx, png_mem_read_fn);
    png_set_user_limits(png, IO_MAX_DIMENSION, IO_MAX_DIMENSION);
    png_set_chunk_malloc_max(png, IO_MAX_CHUNK_BYTES);
    png_set_benign_errors(png, 1);
    png_read_info(png, info);
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, &interlace, NULL, NULL);
    sample_depth = png_setup_transforms(png, info, depth, ctype, interlace);
    png_read_update_info(png, info);
    channels = png_get_channels(png, info);
    if (io_alloc_pixels(&out->img, w, h, channels, sample_depth, ctx->name,
                        err, errlen))
        return -1;
    if (png_get_rowbytes(png, info) != out->img.stride) {
        cli_set_err(err, errlen, "%s: unexpected PNG row size", ctx->name);
        return -1;
    }
    ctx->rows = malloc(sizeof(png_bytep) * h);
    if (!ctx->rows) {
        cli_set_err(err, errlen, "%s: out of memory", ctx->name);
        return -1;
    }
    for (y = 0; y < h; y++)
        ctx->rows[y] = (png_bytep)out->img.pixels + (size_t)y * out->img.stride;
    png_read_image(png, ctx->rows);
    png_read_end(png, info);
    if (png_collect_metadata(png, info, out, ctx->name)) {
        cli_set_err(err, errlen, "%s: out of memory reading metadata",
                    ctx->name);
        return -1;
    }
    io_layout_plain(&out->layout, sample_depth);
    /* palette sBIT refers to the expanded 8-bit samples, so it applies */
    if (png_apply_sbit(out, png_uniform_sbit(png, info, ctype), ctx->name,
                       err, errlen))
        return -1;
    out->format = IO_FORMAT_PNG;
    return 0;
}

int io_read_png(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen)
{
    png_structp png;
    png_infop info = NULL;
    png_read_ctx *ctx;
    volatile int ret = -1;

    ctx = calloc(1, sizeof *ctx);
    if (!ctx) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    ctx->data = data;
    ctx->size = size;
    ctx->name = name;
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, ctx,
                                 png_read_error_fn, png_read_warning_fn);
    if (png)
        info = png_create_info_struct(png);
    if (!info)
        cli_set_err(err, errlen, "%s: cannot initialise libpng", name);
    else if (setjmp(ctx->jmp))
        png_read_failure(ctx, err, errlen);
    else
        ret = read_png_body(png, info, ctx, out, err, errlen);
    png_destroy_read_struct(&png, info ? &info : NULL, NULL);
    free(ctx->rows);
    free(ctx);
    return ret;
}

/* ---- reading row by row ---------------------------------------------------- */

typedef struct png_rows {
    png_read_ctx ctx;
    png_structp png;
    png_infop info;
} png_rows;

static void png_rows_release(void *state)
{
    png_rows *p = state;
    if (!p)
        return;
    png_destroy_read_struct(&p->png, p->info ? &p->info : NULL, NULL);
    free(p);
}

/* Up to the first IDAT (may longjmp): the shape, or 1 when the image must
 * be read whole (interlaced; an sBIT to try to reduce the samples to). */
static int png_rows_head(png_rows *p, io_image *im, char *err, size_t errlen)
{
    png_structp png = p->png;
    png_infop info = p->info;
    png_uint_32 w, h;
    int depth, ctype, interlace;
    uint32_t sample_depth, sbit;
    png_set_read_fn(png, &p->ctx, png_source_read_fn);
    png_set_user_limits(png, IO_MAX_DIMENSION, IO_MAX_DIMENSION);
    png_set_chunk_malloc_max(png, IO_MAX_CHUNK_BYTES);
    png_set_benign_errors(png, 1);
    png_read_info(png, info);
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, &interlace, NULL, NULL);
    if (interlace != PNG_INTERLACE_NONE)
        return 1;
    sample_depth = png_setup_transforms(png, info, depth, ctype, interlace);
    sbit = png_uniform_sbit(png, info, ctype);
    if (sbit != 0 && sbit < sample_depth)
        return 1;
    png_read_update_info(png, info);
    im->img = (srsw_image){w, h, png_get_channels(png, info), sample_depth, 0,
                           NULL};
    im->img.stride = srsw_image_row_bytes(w, im->img.channels, sample_depth);
    if (png_get_rowbytes(png, info) != im->img.stride) {
        cli_set_err(err, errlen, "%s: unexpected PNG row size", p->ctx.name);
        return -1;
    }
    io_layout_plain(&im->layout, sample_depth);
    im->format = IO_FORMAT_PNG;
    return 0;
}

static void png_rows_read(png_rows *p, uint8_t *pixels, size_t stride,
                          uint32_t rows)
{
    uint32_t y;
    for (y = 0; y < rows; y++)
        png_read_row(p->png, pixels + (size_t)y * stride, NULL);
}

static int png_rows_next(void *state, uint8_t *pixels, size_t stride,
                         uint32_t rows, char *err, size_t errlen)
{
    png_rows *p = state;
    if (setjmp(p->ctx.jmp)) {
        png_read_failure(&p->ctx, err, errlen);
        return -1;
    }
    png_rows_read(p, pixels, stride, rows);
    return 0;
}

/* The chunks after the image data, and the metadata of all of them (in
 * the order io_read_png gives it). */
static int png_rows_end(png_rows *p, io_image *im, char *err, size_t errlen)
{
    png_read_end(p->png, p->info);
    if (png_collect_metadata(p->png, p->info, im, p->ctx.name)) {
        cli_set_err(err, errlen, "%s: out of memory reading metadata",
                    p->ctx.name);
        return -1;
    }
    return 0;
}

static int png_rows_finish(void *state, io_image *im, char *err,
                           size_t errlen)
{
    png_rows *p = state;
    if (setjmp(p->ctx.jmp)) {
        png_read_failure(&p->ctx, err, errlen);
        return -1;
    }
    return png_rows_end(p, im, err, errlen);
}

int io_png_open_rows(io_source *src, io_image *im, io_row_decoder *dec,
                     char *err, size_t errlen)
{
    png_rows *p = calloc(1, sizeof *p);
    int rc;
    if (!p) {
        cli_set_err(err, errlen, "%s: out of memory", src->name);
        return -1;
    }
    p->ctx.name = src->name;
    p->ctx.src = src;
    p->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &p->ctx,
                                    png_read_error_fn, png_read_warning_fn);
    if (p->png)
        p->info = png_create_info_struct(p->png);
    if (!p->info) {
        cli_set_err(err, errlen, "%s: cannot initialise libpng", src->name);
        png_rows_release(p);
        return -1;
    }
    if (setjmp(p->ctx.jmp)) {
        png_read_failure(&p->ctx, err, errlen);
        png_rows_release(p);
        return -1;
    }
    rc = png_rows_head(p, im, err, errlen);
    if (rc) {
        png_rows_release(p);
        return rc;
    }
    *dec = (io_row_decoder){png_rows_next, png_rows_finish, png_rows_release,
                            p};
    return 0;
}

/* ---- writing ------------------------------------------------------------ */

/* One PNG being written: libpng's state and what it points to. */
typedef struct png_enc {
    jmp_buf jmp;
    png_structp png;
    png_infop info;
    io_put_fn put;
    void *user;
    const char *name;
    int put_failed;      /* msg is put's message, to be passed on as it is */
    char msg[512];
    uint8_t *row;        /* one row in PNG's byte layout */
    size_t nsamp;
    uint32_t depth;
    png_textp texts;     /* texts[k].text: our NUL-terminated copies */
    int ntext;
    char (*keys)[80];
} png_enc;

static void png_write_error_fn(png_structp png, png_const_charp msg)
{
    png_enc *e = png_get_error_ptr(png);
    if (!e->msg[0])
        snprintf(e->msg, sizeof e->msg, "%s", msg ? msg : "PNG error");
    longjmp(e->jmp, 1);
}

static void png_write_warning_fn(png_structp png, png_const_charp msg)
{
    (void)png;
    io_warn("PNG writer: %s", msg ? msg : "warning");
}

static void png_put_fn(png_structp png, png_bytep d, size_t n)
{
    png_enc *e = png_get_io_ptr(png);
    if (e->put(e->user, d, n, e->msg, sizeof e->msg)) {
        e->put_failed = 1;
        png_error(png, e->msg);
    }
}

static void png_flush_fn(png_structp png)
{
    (void)png;
}

/* The message of a longjmp out of libpng. */
static void png_enc_failure(const png_enc *e, char *err, size_t errlen)
{
    if (e->put_failed)
        cli_set_err(err, errlen, "%s", e->msg);
    else
        cli_set_err(err, errlen, "%s: cannot encode PNG: %s", e->name, e->msg);
}

int io_png_depth_ok(uint32_t depth, uint32_t channels)
{
    return depth == 8 || depth == 16 ||
           (channels == 1 && (depth == 1 || depth == 2 || depth == 4));
}

/* A png_text for a TEXT or XMP item, with a NUL-terminated copy of the
 * text (png_set_text wants one). */
static int make_text(png_textp t, const srsw_metadata *m, char key[80])
{
    int big = m->size > 1024, ascii = is_ascii(m->data, m->size);
    char *copy = malloc(m->size + 1);
    if (!copy)
        return -1;
    memcpy(copy, m->data, m->size);
    copy[m->size] = '\0';
    memset(t, 0, sizeof *t);
    if (m->kind == SRSW_META_XMP) {
        strcpy(key, XMP_KEYWORD);
        t->compression = PNG_ITXT_COMPRESSION_NONE;
    } else {
        name_to_keyword(m->name, "Comment", key);
        if (ascii)
            t->compression = big ? PNG_TEXT_COMPRESSION_zTXt
                                 : PNG_TEXT_COMPRESSION_NONE;
        else
            t->compression = big ? PNG_ITXT_COMPRESSION_zTXt
                                 : PNG_ITXT_COMPRESSION_NONE;
    }
    t->key = key;
    t->text = copy;
    if (t->compression >= PNG_ITXT_COMPRESSION_NONE)
        t->itxt_length = m->size;
    else
        t->text_length = m->size;
    return 0;
}

/* The first ICC, EXIF and XMP, and every TEXT but the layout item. */
static int png_set_metadata(png_structp png, png_infop info,
                            png_enc *ctx, const srsw_metadata *meta,
                            size_t meta_count)
{
    int have_icc = 0, have_exif = 0, have_xmp = 0;
    size_t i;
    for (i = 0; i < meta_count; i++) {
        const srsw_metadata *m = &meta[i];
        if ((!m->data && m->size) || m->size > 0x7fffffffu)
            continue;
        if (m->kind == SRSW_META_ICC && !have_icc && m->size > 0) {
            name_to_keyword(m->name, "ICC profile", ctx->keys[i]);
            png_set_iCCP(png, info, ctx->keys[i], 0, m->data,
                         (png_uint_32)m->size);
            have_icc = 1;
        } else if (m->kind == SRSW_META_EXIF && !have_exif && m->size > 0) {
            png_set_eXIf_1(png, info, (png_uint_32)m->size, (png_bytep)m->data);
            have_exif = 1;
        } else if ((m->kind == SRSW_META_XMP && !have_xmp) ||
                   (m->kind == SRSW_META_TEXT && !io_layout_is_item(m))) {
            if (make_text(&ctx->texts[ctx->ntext], m, ctx->keys[i]))
                return -1;
            ctx->ntext++;
            have_xmp |= m->kind == SRSW_META_XMP;
        }
    }
    if (ctx->ntext > 0)
        png_set_text(png, info, ctx->texts, ctx->ntext);
    return 0;
}

/* One row of file samples into PNG's byte layout (16-bit big-endian;
 * 1/2/4-bit rows stay one sample a byte: png_set_packing packs them). */
static void png_fill_row(uint8_t *dst, const uint8_t *src, size_t nsamp,
                         uint32_t depth)
{
    size_t x;
    if (depth <= 8) {
        memcpy(dst, src, nsamp);
        return;
    }
    for (x = 0; x < nsamp; x++) {
        uint16_t v;
        memcpy(&v, src + 2 * x, 2);
        dst[2 * x] = (uint8_t)(v >> 8);
        dst[2 * x + 1] = (uint8_t)(v & 0xff);
    }
}

/* IHDR, sBIT, metadata and the header chunks out: may longjmp. */
static int png_write_header(png_enc *e, const srsw_image *img, uint32_t sbit,
                            const srsw_metadata *meta, size_t meta_count)
{
    static const int ctypes[5] = {0, PNG_COLOR_TYPE_GRAY,
                                  PNG_COLOR_TYPE_GRAY_ALPHA,
                                  PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA};
    png_structp png = e->png;
    uint32_t d = img->bit_depth;

    png_set_benign_errors(png, 1);
    png_set_write_fn(png, e, png_put_fn, png_flush_fn);
    png_set_IHDR(png, e->info, img->width, img->height, (int)d,
                 ctypes[img->channels], PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (sbit > 0 && sbit < d) {
        png_color_8 sb;
        memset(&sb, 0, sizeof sb);
        sb.red = sb.green = sb.blue = sb.gray = sb.alpha = (png_byte)sbit;
        png_set_sBIT(png, e->info, &sb);
    }
    if (png_set_metadata(png, e->info, e, meta, meta_count))
        return -1;
    png_write_info(png, e->info);
    if (d < 8)
        png_set_packing(png);
    return 0;
}

static int png_enc_row(void *state, const uint8_t *row, char *err,
                       size_t errlen)
{
    png_enc *e = state;
    if (setjmp(e->jmp)) {
        png_enc_failure(e, err, errlen);
        return -1;
    }
    png_fill_row(e->row, row, e->nsamp, e->depth);
    png_write_row(e->png, e->row);
    return 0;
}

static int png_enc_end(void *state, char *err, size_t errlen)
{
    png_enc *e = state;
    if (setjmp(e->jmp)) {
        png_enc_failure(e, err, errlen);
        return -1;
    }
    png_write_end(e->png, e->info);
    return 0;
}

static void png_enc_release(void *state)
{
    png_enc *e = state;
    int k;
    png_destroy_write_struct(&e->png, e->info ? &e->info : NULL);
    for (k = 0; k < e->ntext; k++)
        free(e->texts[k].text);
    free(e->row);
    free(e->texts);
    free(e->keys);
    free(e);
}

static png_enc *png_enc_new(const srsw_image *img, size_t meta_count,
                            const char *name, io_put_fn put, void *user)
{
    png_enc *e = calloc(1, sizeof *e);
    size_t nmeta = meta_count ? meta_count : 1;
    if (!e)
        return NULL;
    e->name = name;
    e->put = put;
    e->user = user;
    e->nsamp = (size_t)img->width * img->channels;
    e->depth = img->bit_depth;
    e->row = malloc(e->nsamp * 2);
    e->texts = calloc(nmeta, sizeof *e->texts);
    e->keys = calloc(nmeta, sizeof *e->keys);
    if (e->row && e->texts && e->keys)
        e->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, e,
                                         png_write_error_fn,
                                         png_write_warning_fn);
    if (e->png)
        e->info = png_create_info_struct(e->png);
    if (!e->info) {
        png_enc_release(e);
        return NULL;
    }
    return e;
}

int io_png_begin(const srsw_image *file, uint32_t sbit,
                 const srsw_metadata *meta, size_t meta_count,
                 const char *name, io_put_fn put, void *user,
                 io_row_encoder *enc, char *err, size_t errlen)
{
    png_enc *e = png_enc_new(file, meta_count, name, put, user);
    if (!e) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    if (setjmp(e->jmp)) {
        png_enc_failure(e, err, errlen);
        png_enc_release(e);
        return -1;
    }
    if (png_write_header(e, file, sbit, meta, meta_count)) {
        cli_set_err(err, errlen, "%s: out of memory", name);
        png_enc_release(e);
        return -1;
    }
    enc->row = png_enc_row;
    enc->raw = 0;
    enc->end = png_enc_end;
    enc->release = png_enc_release;
    enc->state = e;
    return 0;
}
