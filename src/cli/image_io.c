/* image_io.c - PNG (libpng) and PNM/PAM reading and writing; see image_io.h. */
#include "image_io.h"

#include <png.h>
#include <setjmp.h>
#include <zlib.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"

#define XMP_KEYWORD "XML:com.adobe.xmp"
/* Largest ancillary chunk (decompressed) accepted from a PNG. */
#define IO_MAX_CHUNK_BYTES (64u << 20)

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (!err || errlen == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* Bytes per packed row; 0 on bad parameters or overflow. */
static size_t row_bytes(uint32_t w, uint32_t ch, uint32_t depth)
{
    size_t bps = depth > 8 ? 2 : 1;
    if (w == 0 || ch < 1 || ch > 4 || depth < 1 || depth > 16 ||
        (size_t)w > SIZE_MAX / ch / bps)
        return 0;
    return (size_t)w * ch * bps;
}

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    uint8_t b;
    memcpy(&b, &one, 1);
    return b == 1;
}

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
    for (i = 0; i < im->meta_count; i++)
        free((void *)im->meta[i].data);
    free(im->meta);
    io_image_init(im);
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

/* Allocate a packed image buffer after checking sizes.  */
static int alloc_pixels(srsw_image *img, uint32_t w, uint32_t h, uint32_t ch,
                        uint32_t depth, const char *name, char *err,
                        size_t errlen)
{
    size_t bps = depth > 8 ? 2 : 1, row;
    if (w == 0 || h == 0) {
        set_err(err, errlen, "%s: image is %ux%u", name, w, h);
        return -1;
    }
    if (w > IO_MAX_DIMENSION || h > IO_MAX_DIMENSION) {
        set_err(err, errlen, "%s: dimensions %ux%u exceed %u", name, w, h,
                IO_MAX_DIMENSION);
        return -1;
    }
    if ((size_t)w > SIZE_MAX / ch / bps) {
        set_err(err, errlen, "%s: image %ux%u is too large", name, w, h);
        return -1;
    }
    row = (size_t)w * ch * bps;
    if ((size_t)h > SIZE_MAX / row) {
        set_err(err, errlen, "%s: image %ux%u is too large", name, w, h);
        return -1;
    }
    img->pixels = malloc(row * h);
    if (!img->pixels) {
        set_err(err, errlen, "%s: out of memory for a %ux%u image (%zu bytes)",
                name, w, h, row * h);
        return -1;
    }
    img->width = w;
    img->height = h;
    img->channels = ch;
    img->bit_depth = depth;
    img->stride = row;
    return 0;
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
        if (c < 0x80) {
            if (k + 1 >= 80)
                break;
            name[k++] = (char)c;
        } else {
            if (k + 2 >= 80)
                break;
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

/* ---- sBIT depth reduction ----------------------------------------------- */

/* value v of s bits replicated to n bits */
static uint32_t replicate_bits(uint32_t v, unsigned s, unsigned n)
{
    uint32_t r = 0;
    int shift = (int)n - (int)s;
    while (shift > -(int)s) {
        r |= shift >= 0 ? v << shift : v >> -shift;
        shift -= (int)s;
    }
    return r & ((1u << n) - 1u);
}

/* If every sample of img (depth n = 8 or 16) is the replicated or the
 * zero-padded form of an s-bit value, convert to s-bit samples. */
static void reduce_depth_by_sbit(srsw_image *img, unsigned s)
{
    unsigned n = img->bit_depth;
    size_t count = (size_t)img->width * img->height * img->channels, i;
    int rep_ok = 1, pad_ok = 1;
    unsigned shift;
    uint32_t lowmask;
    if (s < 1 || s >= n)
        return;
    shift = n - s;
    lowmask = (1u << shift) - 1u;
    for (i = 0; i < count && (rep_ok || pad_ok); i++) {
        uint32_t v = n > 8 ? ((uint16_t *)img->pixels)[i]
                           : ((uint8_t *)img->pixels)[i];
        if (rep_ok && replicate_bits(v >> shift, s, n) != v)
            rep_ok = 0;
        if (pad_ok && (v & lowmask) != 0)
            pad_ok = 0;
    }
    if (!rep_ok && !pad_ok)
        return;
    if (n > 8 && s <= 8) {
        /* 16-bit container to 8-bit samples */
        uint16_t *src = img->pixels;
        uint8_t *dst = img->pixels;
        for (i = 0; i < count; i++)
            dst[i] = (uint8_t)(src[i] >> shift);
        img->stride = (size_t)img->width * img->channels;
    } else if (n > 8) {
        uint16_t *p = img->pixels;
        for (i = 0; i < count; i++)
            p[i] = (uint16_t)(p[i] >> shift);
    } else {
        uint8_t *p = img->pixels;
        for (i = 0; i < count; i++)
            p[i] = (uint8_t)(p[i] >> shift);
    }
    img->bit_depth = s;
}

/* ---- PNG reading -------------------------------------------------------- */

typedef struct png_read_ctx {
    jmp_buf jmp;
    const uint8_t *data;
    size_t size, pos;
    char msg[200];
    png_bytep *rows;
} png_read_ctx;

static void png_read_error_fn(png_structp png, png_const_charp msg)
{
    png_read_ctx *ctx = png_get_error_ptr(png);
    if (!ctx->msg[0])
        snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "PNG error");
    longjmp(ctx->jmp, 1);
}

static void png_warning_fn(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* ancillary problems are not fatal; stay quiet */
}

static void png_mem_read_fn(png_structp png, png_bytep out, size_t n)
{
    png_read_ctx *ctx = png_get_io_ptr(png);
    if (n > ctx->size - ctx->pos) {
        snprintf(ctx->msg, sizeof ctx->msg, "truncated PNG data");
        png_error(png, ctx->msg);
    }
    memcpy(out, ctx->data + ctx->pos, n);
    ctx->pos += n;
}

static void png_error_message(const char *name, const char *msg, char *err,
                              size_t errlen)
{
    if (strstr(msg, "CRC"))
        set_err(err, errlen, "%s: bad CRC in PNG data (%s)", name, msg);
    else if (strstr(msg, "truncated") || strstr(msg, "Not enough image data") ||
             strstr(msg, "Read Error"))
        set_err(err, errlen, "%s: truncated PNG data", name);
    else
        set_err(err, errlen, "%s: invalid PNG: %s", name, msg);
}

static int png_collect_metadata(png_structp png, png_infop info,
                                io_image *out)
{
    png_textp text = NULL;
    int ntext = 0, i;
#ifdef PNG_iCCP_SUPPORTED
    {
        png_charp pname = NULL;
        int comp = 0;
        png_bytep prof = NULL;
        png_uint_32 plen = 0;
        if (png_get_iCCP(png, info, &pname, &comp, &prof, &plen) &&
            prof && plen > 0) {
            char name[80];
            keyword_to_name(pname ? pname : "", name);
            if (io_image_add_metadata(out, SRSW_META_ICC, name, prof, plen))
                return -1;
        }
    }
#endif
#ifdef PNG_eXIf_SUPPORTED
    {
        png_uint_32 n = 0;
        png_bytep exif = NULL;
        if (png_get_eXIf_1(png, info, &n, &exif) && exif && n > 0)
            if (io_image_add_metadata(out, SRSW_META_EXIF, "", exif, n))
                return -1;
    }
#endif
    if (png_get_text(png, info, &text, &ntext) > 0 && text) {
        for (i = 0; i < ntext; i++) {
            const char *key = text[i].key ? text[i].key : "";
            const char *t = text[i].text ? text[i].text : "";
            size_t tlen = strlen(t);
            int itxt = text[i].compression == PNG_ITXT_COMPRESSION_NONE ||
                       text[i].compression == PNG_ITXT_COMPRESSION_zTXt;
            if (itxt && strcmp(key, XMP_KEYWORD) == 0) {
                if (io_image_add_metadata(out, SRSW_META_XMP, "",
                                          (const uint8_t *)t, tlen))
                    return -1;
            } else if (itxt) {
                char name[80];
                keyword_to_name(key, name);
                if (io_image_add_metadata(out, SRSW_META_TEXT, name,
                                          (const uint8_t *)t, tlen))
                    return -1;
            } else {
                char name[80];
                size_t ulen = 0;
                char *u = latin1_to_utf8(t, tlen, &ulen);
                int r;
                if (!u)
                    return -1;
                keyword_to_name(key, name);
                r = io_image_add_metadata(out, SRSW_META_TEXT, name,
                                          (const uint8_t *)u, ulen);
                free(u);
                if (r)
                    return -1;
            }
        }
    }
    return 0;
}

/* Everything that may longjmp; returns 0 or -1 with err set. */
static int read_png_body(png_structp png, png_infop info, png_read_ctx *ctx,
                         const char *name, io_image *out, char *err,
                         size_t errlen)
{
    png_uint_32 w, h, y;
    int depth, ctype, interlace, channels, out_depth, sbit_s;
    size_t row;

    png_set_read_fn(png, ctx, png_mem_read_fn);
#ifdef PNG_SET_USER_LIMITS_SUPPORTED
    /* our own, clearer checks below do the limiting */
    png_set_user_limits(png, 0x7fffffffu, 0x7fffffffu);
    png_set_chunk_malloc_max(png, IO_MAX_CHUNK_BYTES);
#endif
    png_read_info(png, info);
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, &interlace, NULL, NULL);
    if (w == 0 || h == 0) {
        set_err(err, errlen, "%s: image is %ux%u", name, (unsigned)w,
                (unsigned)h);
        return -1;
    }
    if (w > IO_MAX_DIMENSION || h > IO_MAX_DIMENSION) {
        set_err(err, errlen, "%s: dimensions %ux%u exceed %u", name,
                (unsigned)w, (unsigned)h, IO_MAX_DIMENSION);
        return -1;
    }
    sbit_s = 0;
#ifdef PNG_sBIT_SUPPORTED
    {
        png_color_8p sb = NULL;
        if (png_get_sBIT(png, info, &sb) && sb) {
            int s = -1, ok = 1;
            int vals[4], nv = 0, k;
            if (ctype & PNG_COLOR_MASK_COLOR) {
                vals[nv++] = sb->red;
                vals[nv++] = sb->green;
                vals[nv++] = sb->blue;
            } else {
                vals[nv++] = sb->gray;
            }
            if (ctype & PNG_COLOR_MASK_ALPHA)
                vals[nv++] = sb->alpha;
            for (k = 0; k < nv; k++) {
                if (s < 0)
                    s = vals[k];
                else if (vals[k] != s)
                    ok = 0;
            }
            if (ok && s > 0)
                sbit_s = s;
        }
    }
#endif
    if (ctype == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(png);
    if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8)
        png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(png);
    if (depth == 16 && host_is_little_endian())
        png_set_swap(png);
    if (interlace != PNG_INTERLACE_NONE)
        (void)png_set_interlace_handling(png);
    png_read_update_info(png, info);
    channels = png_get_channels(png, info);
    out_depth = png_get_bit_depth(png, info);
    if (channels < 1 || channels > 4 || (out_depth != 8 && out_depth != 16)) {
        set_err(err, errlen, "%s: unsupported PNG layout (%d channels, %d-bit)",
                name, channels, out_depth);
        return -1;
    }
    if (alloc_pixels(&out->img, w, h, (uint32_t)channels, (uint32_t)out_depth,
                     name, err, errlen))
        return -1;
    row = out->img.stride;
    if (png_get_rowbytes(png, info) != row) {
        set_err(err, errlen, "%s: unexpected PNG row size", name);
        return -1;
    }
    ctx->rows = malloc(sizeof(png_bytep) * h);
    if (!ctx->rows) {
        set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    for (y = 0; y < h; y++)
        ctx->rows[y] = (png_bytep)out->img.pixels + (size_t)y * row;
    png_read_image(png, ctx->rows);
    png_read_end(png, info);
    if (png_collect_metadata(png, info, out)) {
        set_err(err, errlen, "%s: out of memory reading metadata", name);
        return -1;
    }
    /* sBIT: true depth below the stored one (palette sBIT refers to the
       expanded 8-bit samples, so it applies alike). */
    if (sbit_s > 0 && sbit_s < out_depth)
        reduce_depth_by_sbit(&out->img, (unsigned)sbit_s);
    out->format = IO_FORMAT_PNG;
    return 0;
}

static uint32_t be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) |
           ((uint32_t)p[2] << 8) | p[3];
}

/* Walk the chunk structure before libpng sees the data, for precise
 * messages: truncation, bad CRCs (in any chunk), missing IHDR, and the
 * dimension limits checked before anything is decompressed. */
static int png_prescan(const uint8_t *data, size_t size, const char *name,
                       char *err, size_t errlen)
{
    size_t pos = 8;
    int first = 1;
    for (;;) {
        uint32_t len, crc, want;
        char type[5];
        int k;
        if (size - pos < 12) {
            set_err(err, errlen, "%s: truncated PNG data (ends at byte %zu "
                    "before IEND)", name, size);
            return -1;
        }
        len = be32(data + pos);
        for (k = 0; k < 4; k++) {
            uint8_t c = data[pos + 4 + (size_t)k];
            type[k] = (c >= 33 && c <= 126) ? (char)c : '?';
        }
        type[4] = '\0';
        if (len > 0x7fffffffu) {
            set_err(err, errlen, "%s: invalid PNG: chunk %s at offset %zu has "
                    "length %u", name, type, pos, len);
            return -1;
        }
        if (len > size - pos - 12) {
            set_err(err, errlen, "%s: truncated PNG data (chunk %s at offset "
                    "%zu needs %u bytes, %zu present)", name, type, pos,
                    len + 12u, size - pos);
            return -1;
        }
        crc = (uint32_t)crc32(0L, data + pos + 4, (uInt)len + 4u);
        want = be32(data + pos + 8 + len);
        if (crc != want) {
            set_err(err, errlen, "%s: bad CRC in PNG chunk %s at offset %zu",
                    name, type, pos);
            return -1;
        }
        if (first) {
            uint32_t w, h;
            if (memcmp(data + pos + 4, "IHDR", 4) != 0 || len != 13) {
                set_err(err, errlen, "%s: invalid PNG: no IHDR chunk first",
                        name);
                return -1;
            }
            w = be32(data + pos + 8);
            h = be32(data + pos + 12);
            if (w == 0 || h == 0) {
                set_err(err, errlen, "%s: image is %ux%u", name, w, h);
                return -1;
            }
            if (w > IO_MAX_DIMENSION || h > IO_MAX_DIMENSION) {
                set_err(err, errlen, "%s: dimensions %ux%u exceed %u", name, w,
                        h, IO_MAX_DIMENSION);
                return -1;
            }
            first = 0;
        }
        if (memcmp(data + pos + 4, "IEND", 4) == 0)
            return 0;
        pos += 12 + (size_t)len;
    }
}

static int read_png(const uint8_t *data, size_t size, const char *name,
                    io_image *out, char *err, size_t errlen)
{
    png_structp png;
    png_infop info;
    png_read_ctx *ctx;
    volatile int ret = -1;

    if (png_prescan(data, size, name, err, errlen))
        return -1;
    ctx = calloc(1, sizeof *ctx);
    if (!ctx) {
        set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    ctx->data = data;
    ctx->size = size;
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, ctx,
                                 png_read_error_fn, png_warning_fn);
    if (!png) {
        set_err(err, errlen, "%s: cannot initialise libpng", name);
        free(ctx);
        return -1;
    }
    info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        set_err(err, errlen, "%s: cannot initialise libpng", name);
        free(ctx);
        return -1;
    }
    if (setjmp(ctx->jmp))
        png_error_message(name, ctx->msg, err, errlen);
    else
        ret = read_png_body(png, info, ctx, name, out, err, errlen);
    png_destroy_read_struct(&png, &info, NULL);
    free(ctx->rows);
    free(ctx);
    return ret;
}

/* ---- PNM reading -------------------------------------------------------- */

typedef struct pnm_reader {
    const uint8_t *p;
    size_t size, pos;
} pnm_reader;

/* Skip whitespace and '#' comments. */
static void pnm_skip_space(pnm_reader *r)
{
    while (r->pos < r->size) {
        uint8_t c = r->p[r->pos];
        if (c == '#') {
            while (r->pos < r->size && r->p[r->pos] != '\n' &&
                   r->p[r->pos] != '\r')
                r->pos++;
        } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' ||
                   c == '\v' || c == '\f') {
            r->pos++;
        } else {
            break;
        }
    }
}

/* Unsigned decimal header field; -1 when missing, -2 when too large. */
static long pnm_read_uint(pnm_reader *r)
{
    long v = 0;
    int digits = 0;
    pnm_skip_space(r);
    while (r->pos < r->size && r->p[r->pos] >= '0' && r->p[r->pos] <= '9') {
        v = v * 10 + (r->p[r->pos] - '0');
        if (v > 100000000L)
            return -2;
        r->pos++;
        digits++;
    }
    if (!digits)
        return -1;
    return v;
}

static uint32_t depth_for_maxval(long maxval)
{
    uint32_t d = 1;
    if (maxval == 255)
        return 8;
    while (d < 16 && ((1L << d) - 1) < maxval)
        d++;
    return d;
}

static int pnm_read_samples(const uint8_t *data, size_t size, size_t pos,
                            long maxval, io_image *out, const char *name,
                            char *err, size_t errlen)
{
    size_t count = (size_t)out->img.width * out->img.height *
                   out->img.channels;
    size_t need, i;
    int wide = maxval >= 256;
    need = count * (wide ? 2u : 1u); /* fits: alloc_pixels checked it */
    if (size - pos < need) {
        set_err(err, errlen, "%s: truncated PNM data (%zu of %zu bytes)", name,
                size - pos, need);
        return -1;
    }
    if (wide) {
        uint16_t *dst = out->img.pixels;
        const uint8_t *src = data + pos;
        for (i = 0; i < count; i++) {
            uint16_t v = (uint16_t)((src[2 * i] << 8) | src[2 * i + 1]);
            if (v > maxval) {
                set_err(err, errlen, "%s: sample value %u exceeds maxval %ld",
                        name, (unsigned)v, maxval);
                return -1;
            }
            dst[i] = v;
        }
    } else {
        uint8_t *dst = out->img.pixels;
        const uint8_t *src = data + pos;
        for (i = 0; i < count; i++) {
            if (src[i] > maxval) {
                set_err(err, errlen, "%s: sample value %u exceeds maxval %ld",
                        name, (unsigned)src[i], maxval);
                return -1;
            }
            dst[i] = src[i];
        }
    }
    return 0;
}

static int check_maxval(long maxval, const char *name, char *err,
                        size_t errlen)
{
    if (maxval == -2 || maxval > 65535) {
        set_err(err, errlen, "%s: PNM maxval too large (at most 65535)", name);
        return -1;
    }
    if (maxval < 0) {
        set_err(err, errlen, "%s: PNM header has no valid maxval", name);
        return -1;
    }
    if (maxval == 0) {
        set_err(err, errlen, "%s: PNM with maxval 0 (must be 1..65535)", name);
        return -1;
    }
    return 0;
}

static int check_dims(long w, long h, const char *name, char *err,
                      size_t errlen)
{
    if (w == -1 || h == -1) {
        set_err(err, errlen, "%s: PNM header has no valid width/height", name);
        return -1;
    }
    if (w == -2 || h == -2 || w > (long)IO_MAX_DIMENSION ||
        h > (long)IO_MAX_DIMENSION) {
        if (w >= 0 && h >= 0)
            set_err(err, errlen, "%s: dimensions %ldx%ld exceed %u", name, w, h,
                    IO_MAX_DIMENSION);
        else
            set_err(err, errlen, "%s: dimensions exceed %u", name,
                    IO_MAX_DIMENSION);
        return -1;
    }
    if (w == 0 || h == 0) {
        set_err(err, errlen, "%s: image is %ldx%ld", name, w, h);
        return -1;
    }
    return 0;
}

static int read_pnm_p56(const uint8_t *data, size_t size, const char *name,
                        io_image *out, char *err, size_t errlen)
{
    pnm_reader r = {data, size, 2};
    uint32_t ch = data[1] == '5' ? 1 : 3;
    long w, h, maxval;
    w = pnm_read_uint(&r);
    h = pnm_read_uint(&r);
    if (check_dims(w, h, name, err, errlen))
        return -1;
    maxval = pnm_read_uint(&r);
    if (check_maxval(maxval, name, err, errlen))
        return -1;
    if (r.pos >= size) {
        set_err(err, errlen, "%s: truncated PNM data (no samples)", name);
        return -1;
    }
    {
        uint8_t c = data[r.pos];
        if (!(c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
              c == '\f')) {
            set_err(err, errlen, "%s: malformed PNM header", name);
            return -1;
        }
    }
    r.pos++; /* the single whitespace after maxval */
    if (alloc_pixels(&out->img, (uint32_t)w, (uint32_t)h, ch,
                     maxval >= 256 ? 16 : 8, name, err, errlen))
        return -1;
    out->img.bit_depth = depth_for_maxval(maxval);
    if (pnm_read_samples(data, size, r.pos, maxval, out, name, err, errlen))
        return -1;
    out->format = ch == 1 ? IO_FORMAT_PGM : IO_FORMAT_PPM;
    return 0;
}

/* Read one header line of a PAM into buf (without newline); 0 at the end of
 * data. */
static int pam_line(pnm_reader *r, char *buf, size_t cap)
{
    size_t k = 0;
    if (r->pos >= r->size)
        return 0;
    while (r->pos < r->size && r->p[r->pos] != '\n') {
        if (k + 1 < cap)
            buf[k++] = (char)r->p[r->pos];
        else
            return -1; /* over-long line */
        r->pos++;
    }
    if (r->pos < r->size)
        r->pos++; /* '\n' */
    else
        return 0; /* header cut before the newline */
    if (k > 0 && buf[k - 1] == '\r')
        k--;
    buf[k] = '\0';
    return 1;
}

static int read_pam(const uint8_t *data, size_t size, const char *name,
                    io_image *out, char *err, size_t errlen)
{
    pnm_reader r = {data, size, 3};
    char line[512], tupl[512] = "";
    long w = -1, h = -1, depth = -1, maxval = -1;
    int ended = 0;
    uint32_t ch;

    while (!ended) {
        char *p, *key, *val;
        int lr = pam_line(&r, line, sizeof line);
        if (lr == 0) {
            set_err(err, errlen, "%s: truncated PAM header (no ENDHDR)", name);
            return -1;
        }
        if (lr < 0) {
            set_err(err, errlen, "%s: malformed PAM header (line too long)",
                    name);
            return -1;
        }
        p = line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '#' || *p == '\0')
            continue;
        key = p;
        while (*p && *p != ' ' && *p != '\t')
            p++;
        if (*p)
            *p++ = '\0';
        while (*p == ' ' || *p == '\t')
            p++;
        val = p;
        {
            /* trim trailing blanks */
            size_t n = strlen(val);
            while (n > 0 && (val[n - 1] == ' ' || val[n - 1] == '\t'))
                val[--n] = '\0';
        }
        if (strcmp(key, "ENDHDR") == 0) {
            ended = 1;
        } else if (strcmp(key, "TUPLTYPE") == 0) {
            if (strlen(tupl) + strlen(val) + 2 < sizeof tupl) {
                if (tupl[0])
                    strcat(tupl, " ");
                strcat(tupl, val);
            }
        } else if (strcmp(key, "WIDTH") == 0 || strcmp(key, "HEIGHT") == 0 ||
                   strcmp(key, "DEPTH") == 0 || strcmp(key, "MAXVAL") == 0) {
            long v;
            if (cli_parse_long(val, 0, 100000000L, &v)) {
                set_err(err, errlen, "%s: malformed PAM header field %s '%s'",
                        name, key, val);
                return -1;
            }
            if (key[0] == 'W')
                w = v;
            else if (key[0] == 'H')
                h = v;
            else if (key[0] == 'D')
                depth = v;
            else
                maxval = v;
        } else {
            set_err(err, errlen, "%s: unknown PAM header field '%s'", name, key);
            return -1;
        }
    }
    if (check_dims(w, h, name, err, errlen))
        return -1;
    if (check_maxval(maxval, name, err, errlen))
        return -1;
    if (depth < 1 || depth > 4) {
        set_err(err, errlen, "%s: PAM DEPTH %ld not supported (1..4)", name,
                depth);
        return -1;
    }
    ch = (uint32_t)depth;
    if (tupl[0]) {
        uint32_t want;
        if (strcmp(tupl, "GRAYSCALE") == 0 || strcmp(tupl, "BLACKANDWHITE") == 0)
            want = 1;
        else if (strcmp(tupl, "GRAYSCALE_ALPHA") == 0 ||
                 strcmp(tupl, "BLACKANDWHITE_ALPHA") == 0)
            want = 2;
        else if (strcmp(tupl, "RGB") == 0)
            want = 3;
        else if (strcmp(tupl, "RGB_ALPHA") == 0)
            want = 4;
        else {
            set_err(err, errlen, "%s: PAM TUPLTYPE '%s' not supported", name,
                    tupl);
            return -1;
        }
        if (want != ch) {
            set_err(err, errlen, "%s: PAM TUPLTYPE %s does not match DEPTH %ld",
                    name, tupl, depth);
            return -1;
        }
    }
    if (alloc_pixels(&out->img, (uint32_t)w, (uint32_t)h, ch,
                     maxval >= 256 ? 16 : 8, name, err, errlen))
        return -1;
    out->img.bit_depth = depth_for_maxval(maxval);
    if (pnm_read_samples(data, size, r.pos, maxval, out, name, err, errlen))
        return -1;
    out->format = IO_FORMAT_PAM;
    return 0;
}

/* ---- reading entry points ----------------------------------------------- */

int io_read_image_mem(const uint8_t *data, size_t size, const char *name,
                      io_image *out, char *err, size_t errlen)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a,
                                       '\n'};
    int r;
    if (!name)
        name = "input";
    io_image_init(out);
    if (size == 0) {
        set_err(err, errlen, "%s: empty input", name);
        return -1;
    }
    if (size >= 8 && memcmp(data, png_sig, 8) == 0) {
        r = read_png(data, size, name, out, err, errlen);
    } else if (size >= 2 && data[0] == 'P' && (data[1] == '5' || data[1] == '6')) {
        r = read_pnm_p56(data, size, name, out, err, errlen);
    } else if (size >= 3 && data[0] == 'P' && data[1] == '7' &&
               (data[2] == '\n' || data[2] == '\r' || data[2] == ' ')) {
        r = read_pam(data, size, name, out, err, errlen);
    } else if (size >= 2 && data[0] == 'P' && data[1] >= '1' && data[1] <= '4') {
        set_err(err, errlen,
                "%s: PNM type P%c is not supported (use P5, P6 or P7)", name,
                data[1]);
        r = -1;
    } else if (size >= 4 && memcmp(data, "\x89PNG", 4) == 0) {
        set_err(err, errlen, "%s: damaged PNG signature", name);
        r = -1;
    } else {
        set_err(err, errlen, "%s: not a PNG or PNM image", name);
        r = -1;
    }
    if (r)
        io_image_free(out);
    return r;
}

int io_read_image(FILE *f, const char *name, io_image *out, char *err,
                  size_t errlen)
{
    uint8_t *buf = NULL;
    size_t cap = 0, len = 0;
    int r;
    if (!name)
        name = "input";
    io_image_init(out);
    for (;;) {
        size_t got;
        if (len == cap) {
            size_t ncap = cap ? cap * 2 : 65536;
            uint8_t *nb;
            if (ncap < cap || !(nb = realloc(buf, ncap))) {
                free(buf);
                set_err(err, errlen, "%s: out of memory reading input", name);
                return -1;
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f)) {
                free(buf);
                set_err(err, errlen, "%s: read error", name);
                return -1;
            }
            break;
        }
    }
    r = io_read_image_mem(buf, len, name, out, err, errlen);
    free(buf);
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
    r = io_read_image_mem(data, size,
                          strcmp(path, "-") == 0 ? "standard input" : path, out,
                          err, errlen);
    free(data);
    return r;
}

/* ---- writing ------------------------------------------------------------ */

int io_format_for_path(const char *path)
{
    if (!path || strcmp(path, "-") == 0)
        return IO_FORMAT_PNG;
    if (cli_ends_with(path, ".pgm"))
        return IO_FORMAT_PGM;
    if (cli_ends_with(path, ".ppm"))
        return IO_FORMAT_PPM;
    if (cli_ends_with(path, ".pnm"))
        return IO_FORMAT_PNM;
    if (cli_ends_with(path, ".pam"))
        return IO_FORMAT_PAM;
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

static int check_image(const srsw_image *img, const char *name, char *err,
                       size_t errlen)
{
    if (!img || !img->pixels || img->width == 0 || img->height == 0 ||
        img->channels < 1 || img->channels > 4 || img->bit_depth < 1 ||
        img->bit_depth > 16) {
        set_err(err, errlen, "%s: invalid image to write", name);
        return -1;
    }
    if (img->width > IO_MAX_DIMENSION || img->height > IO_MAX_DIMENSION) {
        set_err(err, errlen, "%s: dimensions %ux%u exceed %u", name,
                img->width, img->height, IO_MAX_DIMENSION);
        return -1;
    }
    {
        size_t row = row_bytes(img->width, img->channels,
                                          img->bit_depth);
        if (row == 0 || (img->stride != 0 && img->stride < row)) {
            set_err(err, errlen, "%s: invalid image stride", name);
            return -1;
        }
    }
    return 0;
}

typedef struct membuf {
    uint8_t *p;
    size_t len, cap;
    int failed;
} membuf;

static int membuf_put(membuf *m, const void *d, size_t n)
{
    if (m->failed)
        return -1;
    if (n > m->cap - m->len) {
        size_t ncap = m->cap ? m->cap : 4096;
        uint8_t *np;
        while (ncap - m->len < n) {
            if (ncap > SIZE_MAX / 2) {
                m->failed = 1;
                return -1;
            }
            ncap *= 2;
        }
        np = realloc(m->p, ncap);
        if (!np) {
            m->failed = 1;
            return -1;
        }
        m->p = np;
        m->cap = ncap;
    }
    memcpy(m->p + m->len, d, n);
    m->len += n;
    return 0;
}

typedef struct png_write_ctx {
    jmp_buf jmp;
    membuf out;
    char msg[200];
    uint8_t *row;
    png_textp texts;
    int ntext;           /* entries used in texts */
    int copied;          /* texts[0..ntext-1].text are our malloc'd copies */
    char (*keys)[80];
} png_write_ctx;

static void png_write_error_fn(png_structp png, png_const_charp msg)
{
    png_write_ctx *ctx = png_get_error_ptr(png);
    if (!ctx->msg[0])
        snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "PNG error");
    longjmp(ctx->jmp, 1);
}

static void png_mem_write_fn(png_structp png, png_bytep d, size_t n)
{
    png_write_ctx *ctx = png_get_io_ptr(png);
    if (membuf_put(&ctx->out, d, n))
        png_error(png, "out of memory");
}

static void png_mem_flush_fn(png_structp png)
{
    (void)png;
}

/* Everything that may longjmp. */
static int encode_png_body(png_structp png, png_infop info,
                           png_write_ctx *ctx, const srsw_image *img,
                           const srsw_metadata *meta, size_t meta_count,
                           const char *name, char *err, size_t errlen)
{
    uint32_t y, x, ch = img->channels, d = img->bit_depth;
    int png_depth = d <= 8 ? 8 : 16;
    int ctype;
    size_t in_row = row_bytes(img->width, ch, d);
    size_t stride = img->stride ? img->stride : in_row;
    size_t nsamp = (size_t)img->width * ch;
    size_t i;

#ifdef PNG_BENIGN_ERRORS_SUPPORTED
    png_set_benign_errors(png, 1);
#endif
    png_set_write_fn(png, ctx, png_mem_write_fn, png_mem_flush_fn);
    switch (ch) {
    case 1: ctype = PNG_COLOR_TYPE_GRAY; break;
    case 2: ctype = PNG_COLOR_TYPE_GRAY_ALPHA; break;
    case 3: ctype = PNG_COLOR_TYPE_RGB; break;
    default: ctype = PNG_COLOR_TYPE_RGB_ALPHA; break;
    }
    png_set_IHDR(png, info, img->width, img->height, png_depth, ctype,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if ((int)d != png_depth) {
        png_color_8 sb;
        memset(&sb, 0, sizeof sb);
        sb.red = sb.green = sb.blue = sb.gray = sb.alpha = (png_byte)d;
        png_set_sBIT(png, info, &sb);
    }
    /* metadata */
    {
        int have_icc = 0, have_exif = 0, have_xmp = 0;
        for (i = 0; i < meta_count; i++) {
            const srsw_metadata *m = &meta[i];
            if (!m->data && m->size)
                continue;
            if (m->kind == SRSW_META_ICC && !have_icc && m->size > 0 &&
                m->size <= 0x7fffffffu) {
                name_to_keyword(m->name, "ICC profile", ctx->keys[i]);
                png_set_iCCP(png, info, ctx->keys[i], 0, m->data,
                             (png_uint_32)m->size);
                have_icc = 1;
            } else if (m->kind == SRSW_META_EXIF && !have_exif &&
                       m->size > 0 && m->size <= 0x7fffffffu) {
#ifdef PNG_eXIf_SUPPORTED
                png_set_eXIf_1(png, info, (png_uint_32)m->size,
                               (png_bytep)m->data);
                have_exif = 1;
#endif
            } else if (m->kind == SRSW_META_XMP && !have_xmp) {
                png_textp t = &ctx->texts[ctx->ntext++];
                strcpy(ctx->keys[i], XMP_KEYWORD);
                t->compression = PNG_ITXT_COMPRESSION_NONE;
                t->key = ctx->keys[i];
                t->text = (png_charp)m->data;
                t->itxt_length = m->size;
                t->lang = NULL;
                t->lang_key = NULL;
                have_xmp = 1;
            } else if (m->kind == SRSW_META_TEXT) {
                png_textp t = &ctx->texts[ctx->ntext++];
                int ascii = is_ascii(m->data, m->size);
                int big = m->size > 1024;
                name_to_keyword(m->name, "Comment", ctx->keys[i]);
                t->key = ctx->keys[i];
                t->text = (png_charp)m->data;
                if (ascii) {
                    t->compression = big ? PNG_TEXT_COMPRESSION_zTXt
                                         : PNG_TEXT_COMPRESSION_NONE;
                    t->text_length = m->size;
                } else {
                    t->compression = big ? PNG_ITXT_COMPRESSION_zTXt
                                         : PNG_ITXT_COMPRESSION_NONE;
                    t->itxt_length = m->size;
                }
            }
        }
    }
    /* png_set_text takes NUL-terminated strings: make copies that are. */
    if (ctx->ntext > 0) {
        int k;
        for (k = 0; k < ctx->ntext; k++) {
            png_textp t = &ctx->texts[k];
            size_t n = t->compression >= PNG_ITXT_COMPRESSION_NONE
                           ? t->itxt_length
                           : t->text_length;
            char *c = malloc(n + 1);
            if (!c) {
                int j;
                for (j = 0; j < k; j++)
                    free(ctx->texts[j].text);
                ctx->ntext = 0;
                set_err(err, errlen, "%s: out of memory", name);
                return -1;
            }
            memcpy(c, t->text, n);
            c[n] = '\0';
            t->text = c;
        }
        ctx->copied = 1;
        png_set_text(png, info, ctx->texts, ctx->ntext);
        for (k = 0; k < ctx->ntext; k++) {
            free(ctx->texts[k].text);
            ctx->texts[k].text = NULL;
        }
        ctx->ntext = 0;
    }
    png_write_info(png, info);
    for (y = 0; y < img->height; y++) {
        const uint8_t *src = (const uint8_t *)img->pixels + (size_t)y * stride;
        if (png_depth == 8) {
            if (d == 8) {
                memcpy(ctx->row, src, nsamp);
            } else {
                uint32_t maxv = (1u << d) - 1u;
                for (x = 0; x < nsamp; x++)
                    ctx->row[x] = (uint8_t)replicate_bits(
                        src[x] > maxv ? maxv : src[x], d, 8);
            }
        } else {
            for (x = 0; x < nsamp; x++) {
                uint16_t v;
                memcpy(&v, src + 2 * (size_t)x, 2);
                if (d != 16)
                    v = (uint16_t)replicate_bits(
                        v > (1u << d) - 1u ? (1u << d) - 1u : v, d, 16);
                ctx->row[2 * (size_t)x] = (uint8_t)(v >> 8);
                ctx->row[2 * (size_t)x + 1] = (uint8_t)(v & 0xff);
            }
        }
        png_write_row(png, ctx->row);
    }
    png_write_end(png, info);
    if (ctx->out.failed) {
        set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    return 0;
}

static int encode_png(const srsw_image *img, const srsw_metadata *meta,
                      size_t meta_count, const char *name, uint8_t **out,
                      size_t *out_size, char *err, size_t errlen)
{
    png_structp png;
    png_infop info;
    png_write_ctx *ctx;
    size_t out_row = (size_t)img->width * img->channels *
                     (img->bit_depth > 8 ? 2u : 1u);
    volatile int ret = -1;

    ctx = calloc(1, sizeof *ctx);
    if (!ctx) {
        set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    ctx->row = malloc(out_row);
    if (meta_count) {
        ctx->texts = calloc(meta_count, sizeof *ctx->texts);
        ctx->keys = calloc(meta_count, sizeof *ctx->keys);
    }
    if (!ctx->row || (meta_count && (!ctx->texts || !ctx->keys))) {
        set_err(err, errlen, "%s: out of memory", name);
        free(ctx->row);
        free(ctx->texts);
        free(ctx->keys);
        free(ctx);
        return -1;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, ctx,
                                  png_write_error_fn, png_warning_fn);
    info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        set_err(err, errlen, "%s: cannot initialise libpng", name);
        png_destroy_write_struct(&png, NULL);
        free(ctx->row);
        free(ctx->texts);
        free(ctx->keys);
        free(ctx);
        return -1;
    }
    if (setjmp(ctx->jmp))
        set_err(err, errlen, "%s: cannot encode PNG: %s", name, ctx->msg);
    else
        ret = encode_png_body(png, info, ctx, img, meta, meta_count, name, err,
                              errlen);
    png_destroy_write_struct(&png, &info);
    if (ret == 0) {
        *out = ctx->out.p;
        *out_size = ctx->out.len;
        ctx->out.p = NULL;
    }
    if (ctx->texts && ctx->copied) {
        int k;
        for (k = 0; k < ctx->ntext; k++)
            free(ctx->texts[k].text);
    }
    free(ctx->out.p);
    free(ctx->row);
    free(ctx->texts);
    free(ctx->keys);
    free(ctx);
    return ret;
}

static int encode_pnm(const srsw_image *img, int format, const char *name,
                      uint8_t **out, size_t *out_size, char *err,
                      size_t errlen)
{
    uint32_t ch = img->channels, d = img->bit_depth, y, x;
    unsigned maxval = (1u << d) - 1u;
    int wide = d > 8;
    size_t nsamp = (size_t)img->width * ch;
    size_t row_in = row_bytes(img->width, ch, d);
    size_t stride = img->stride ? img->stride : row_in;
    size_t row_out = nsamp * (wide ? 2u : 1u), total;
    char hdr[256];
    int hl;
    uint8_t *buf, *o;
    static const char *tuples[5] = {"", "GRAYSCALE", "GRAYSCALE_ALPHA", "RGB",
                                    "RGB_ALPHA"};

    if (format == IO_FORMAT_PGM && ch != 1) {
        set_err(err, errlen,
                "%s: a .pgm file holds 1 channel but the image has %u "
                "(use .pam, .pnm or .png)", name, ch);
        return -1;
    }
    if (format == IO_FORMAT_PPM && ch != 3) {
        set_err(err, errlen,
                "%s: a .ppm file holds 3 channels but the image has %u "
                "(use .pam, .pnm or .png)", name, ch);
        return -1;
    }
    if (format == IO_FORMAT_PNM)
        format = ch == 1 ? IO_FORMAT_PGM : ch == 3 ? IO_FORMAT_PPM
                                                   : IO_FORMAT_PAM;
    if (format == IO_FORMAT_PAM)
        hl = snprintf(hdr, sizeof hdr,
                      "P7\nWIDTH %u\nHEIGHT %u\nDEPTH %u\nMAXVAL %u\n"
                      "TUPLTYPE %s\nENDHDR\n",
                      img->width, img->height, ch, maxval, tuples[ch]);
    else
        hl = snprintf(hdr, sizeof hdr, "P%c\n%u %u\n%u\n",
                      format == IO_FORMAT_PGM ? '5' : '6', img->width,
                      img->height, maxval);
    if ((size_t)img->height > (SIZE_MAX - (size_t)hl) / row_out) {
        set_err(err, errlen, "%s: image too large", name);
        return -1;
    }
    total = (size_t)hl + row_out * img->height;
    buf = malloc(total);
    if (!buf) {
        set_err(err, errlen, "%s: out of memory (%zu bytes)", name, total);
        return -1;
    }
    memcpy(buf, hdr, (size_t)hl);
    o = buf + hl;
    for (y = 0; y < img->height; y++) {
        const uint8_t *src = (const uint8_t *)img->pixels + (size_t)y * stride;
        if (!wide && d == 8) {
            memcpy(o, src, nsamp);
            o += nsamp;
        } else if (!wide) {
            for (x = 0; x < nsamp; x++)
                *o++ = src[x] > maxval ? (uint8_t)maxval : src[x];
        } else {
            for (x = 0; x < nsamp; x++) {
                uint16_t v;
                memcpy(&v, src + 2 * (size_t)x, 2);
                if (v > maxval)
                    v = (uint16_t)maxval; /* keep the file valid */
                *o++ = (uint8_t)(v >> 8);
                *o++ = (uint8_t)(v & 0xff);
            }
        }
    }
    *out = buf;
    *out_size = total;
    return 0;
}

int io_encode_image(const srsw_image *img, int format,
                    const srsw_metadata *meta, size_t meta_count,
                    const char *name, uint8_t **out, size_t *out_size,
                    char *err, size_t errlen)
{
    if (!name)
        name = "output";
    *out = NULL;
    *out_size = 0;
    if (check_image(img, name, err, errlen))
        return -1;
    if (format == IO_FORMAT_PNG)
        return encode_png(img, meta, meta_count, name, out, out_size, err,
                          errlen);
    if (format == IO_FORMAT_PGM || format == IO_FORMAT_PPM ||
        format == IO_FORMAT_PNM || format == IO_FORMAT_PAM)
        return encode_pnm(img, format, name, out, out_size, err, errlen);
    set_err(err, errlen, "%s: unknown output format", name);
    return -1;
}

int io_write_image(const char *path, const srsw_image *img,
                   const srsw_metadata *meta, size_t meta_count, char *err,
                   size_t errlen)
{
    uint8_t *buf = NULL;
    size_t size = 0;
    int r;
    const char *name = strcmp(path, "-") == 0 ? "standard output" : path;
    if (io_encode_image(img, io_format_for_path(path), meta, meta_count, name,
                        &buf, &size, err, errlen))
        return -1;
    r = cli_write_file_atomic(path, buf, size, err, errlen);
    free(buf);
    return r;
}
