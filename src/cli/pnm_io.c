/* pnm_io.c - PNM (P5, P6) and PAM (P7) reading and writing; see image_io.h. */
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io_int.h"

/* ---- reading ------------------------------------------------------------ */

typedef struct pnm_reader {
    const uint8_t *p;
    size_t size, pos;
} pnm_reader;

static int is_space(uint8_t c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
           c == '\f';
}

/* Skip whitespace and '#' comments. */
static void pnm_skip_space(pnm_reader *r)
{
    while (r->pos < r->size) {
        uint8_t c = r->p[r->pos];
        if (c == '#') {
            while (r->pos < r->size && r->p[r->pos] != '\n' &&
                   r->p[r->pos] != '\r')
                r->pos++;
        } else if (is_space(c)) {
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
    return digits ? v : -1;
}

static uint32_t depth_for_maxval(long maxval)
{
    uint32_t d = 1;
    while (d < 16 && ((1L << d) - 1) < maxval)
        d++;
    return d;
}

static int check_maxval(long maxval, const char *name, char *err,
                        size_t errlen)
{
    if (maxval == -2 || maxval > 65535)
        cli_set_err(err, errlen, "%s: PNM maxval too large (at most 65535)",
                    name);
    else if (maxval < 0)
        cli_set_err(err, errlen, "%s: PNM header has no valid maxval", name);
    else if (maxval == 0)
        cli_set_err(err, errlen, "%s: PNM with maxval 0 (must be 1..65535)",
                    name);
    else
        return 0;
    return -1;
}

static int check_dims(long w, long h, const char *name, char *err,
                      size_t errlen)
{
    if (w == -1 || h == -1)
        cli_set_err(err, errlen, "%s: PNM header has no valid width/height",
                    name);
    else if (w == -2 || h == -2)
        cli_set_err(err, errlen, "%s: dimensions exceed %u", name,
                    IO_MAX_DIMENSION);
    else if (w > (long)IO_MAX_DIMENSION || h > (long)IO_MAX_DIMENSION)
        cli_set_err(err, errlen, "%s: dimensions %ldx%ld exceed %u", name, w,
                    h, IO_MAX_DIMENSION);
    else if (w == 0 || h == 0)
        cli_set_err(err, errlen, "%s: image is %ldx%ld", name, w, h);
    else
        return 0;
    return -1;
}

/* count samples from src (big-endian 16-bit when maxval > 255) into dst
 * (packed, as in srsw_image); src holds samples first .. first + count - 1
 * of the file, whose samples start at byte `base` (for messages). */
static int pnm_convert(const uint8_t *src, size_t count, long maxval,
                       void *dst, size_t first, size_t base, const char *name,
                       char *err, size_t errlen)
{
    int wide = maxval >= 256;
    size_t i;
    if (maxval == 255) {   /* every byte is a valid sample */
        if (dst != src) memmove(dst, src, count);
        return 0;
    }
    for (i = 0; i < count; i++) {
        const uint8_t *s = src + (wide ? 2 * i : i);
        uint32_t v = wide ? (uint32_t)(s[0] << 8 | s[1]) : s[0];
        if (v > (uint32_t)maxval) {
            cli_set_err(err, errlen, "%s: sample %zu (at byte %zu) is %u, "
                        "above maxval %ld", name, first + i,
                        base + (first + i) * (wide ? 2u : 1u), v, maxval);
            return -1;
        }
        if (wide)
            ((uint16_t *)dst)[i] = (uint16_t)v;
        else
            ((uint8_t *)dst)[i] = (uint8_t)v;
    }
    return 0;
}

/* What a PNM header says: shape, format, and where the samples start. */
typedef struct pnm_shape {
    long w, h, maxval;
    uint32_t ch;
    int format;
    size_t pos;
} pnm_shape;

static void pnm_set_layout(const pnm_shape *sh, io_image *out)
{
    io_layout_plain(&out->layout, depth_for_maxval(sh->maxval));
    out->layout.maxval = (uint32_t)sh->maxval;
    out->format = sh->format;
}

/* Samples from data[sh->pos..]: the maxval goes into the layout (coded as
 * they are, written back as it is). */
static int pnm_read_samples(const uint8_t *data, size_t size,
                            const pnm_shape *sh, io_image *out,
                            const char *name, char *err, size_t errlen)
{
    size_t count, need;
    int wide = sh->maxval >= 256;
    if (io_alloc_pixels(&out->img, (uint32_t)sh->w, (uint32_t)sh->h, sh->ch,
                        depth_for_maxval(sh->maxval), name, err, errlen))
        return -1;
    count = (size_t)sh->w * (size_t)sh->h * sh->ch;
    need = count * (wide ? 2u : 1u); /* fits: io_alloc_pixels checked it */
    if (size - sh->pos < need) {
        cli_set_err(err, errlen, "%s: truncated PNM data (%zu of %zu bytes of "
                    "samples)", name, size - sh->pos, need);
        return -1;
    }
    if (pnm_convert(data + sh->pos, count, sh->maxval, out->img.pixels, 0,
                    sh->pos, name, err, errlen))
        return -1;
    pnm_set_layout(sh, out);
    return 0;
}

static int parse_pnm_p56(const uint8_t *data, size_t size, const char *name,
                         pnm_shape *sh, char *err, size_t errlen)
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
        cli_set_err(err, errlen, "%s: truncated PNM data (no samples)", name);
        return -1;
    }
    if (!is_space(data[r.pos])) {
        cli_set_err(err, errlen, "%s: malformed PNM header (byte %zu after "
                    "maxval is not a space)", name, r.pos);
        return -1;
    }
    r.pos++; /* the single whitespace after maxval */
    *sh = (pnm_shape){w, h, maxval, ch, ch == 1 ? IO_FORMAT_PGM : IO_FORMAT_PPM,
                      r.pos};
    return 0;
}

/* Read one header line of a PAM into buf (without newline); 0 at the end of
 * data, -1 when too long. */
static int pam_line(pnm_reader *r, char *buf, size_t cap)
{
    size_t k = 0;
    while (r->pos < r->size && r->p[r->pos] != '\n') {
        if (k + 1 >= cap)
            return -1;
        buf[k++] = (char)r->p[r->pos++];
    }
    if (r->pos >= r->size)
        return 0; /* header cut before the newline */
    r->pos++;
    if (k > 0 && buf[k - 1] == '\r')
        k--;
    buf[k] = '\0';
    return 1;
}

typedef struct pam_header {
    long w, h, depth, maxval;
    char tupl[512];
} pam_header;

/* One "KEY value" line into hd; 1 at ENDHDR. */
static int pam_field(char *line, pam_header *hd, const char *name, char *err,
                     size_t errlen)
{
    char *p = line + strspn(line, " \t"), *key, *val;
    size_t n;
    long v, *field = NULL;
    if (*p == '#' || *p == '\0')
        return 0;
    key = p;
    p += strcspn(p, " \t");
    if (*p)
        *p++ = '\0';
    val = p + strspn(p, " \t");
    for (n = strlen(val); n > 0 && (val[n - 1] == ' ' || val[n - 1] == '\t');)
        val[--n] = '\0';
    if (strcmp(key, "ENDHDR") == 0)
        return 1;
    if (strcmp(key, "TUPLTYPE") == 0) {
        if (strlen(hd->tupl) + strlen(val) + 2 < sizeof hd->tupl) {
            if (hd->tupl[0])
                strcat(hd->tupl, " ");
            strcat(hd->tupl, val);
        }
        return 0;
    }
    field = strcmp(key, "WIDTH") == 0 ? &hd->w : strcmp(key, "HEIGHT") == 0 ? &hd->h
          : strcmp(key, "DEPTH") == 0 ? &hd->depth
          : strcmp(key, "MAXVAL") == 0 ? &hd->maxval : NULL;
    if (!field) {
        cli_set_err(err, errlen, "%s: unknown PAM header field '%s'", name, key);
        return -1;
    }
    if (cli_parse_long(val, 0, 100000000L, &v)) {
        cli_set_err(err, errlen, "%s: malformed PAM header field %s '%s'",
                    name, key, val);
        return -1;
    }
    *field = v;
    return 0;
}

/* Channels the TUPLTYPE names (0 when none is given), -1 when unknown. */
static int pam_tuple_channels(const char *t)
{
    if (!t[0])
        return 0;
    if (strcmp(t, "GRAYSCALE") == 0 || strcmp(t, "BLACKANDWHITE") == 0)
        return 1;
    if (strcmp(t, "GRAYSCALE_ALPHA") == 0 ||
        strcmp(t, "BLACKANDWHITE_ALPHA") == 0)
        return 2;
    if (strcmp(t, "RGB") == 0)
        return 3;
    if (strcmp(t, "RGB_ALPHA") == 0)
        return 4;
    return -1;
}

static int check_pam(const pam_header *hd, const char *name, char *err,
                     size_t errlen)
{
    int tc = pam_tuple_channels(hd->tupl);
    if (check_dims(hd->w, hd->h, name, err, errlen) ||
        check_maxval(hd->maxval, name, err, errlen))
        return -1;
    if (hd->depth < 1 || hd->depth > 4)
        cli_set_err(err, errlen, "%s: PAM DEPTH %ld not supported (1..4)",
                    name, hd->depth);
    else if (tc < 0)
        cli_set_err(err, errlen, "%s: PAM TUPLTYPE '%s' not supported", name,
                    hd->tupl);
    else if (tc > 0 && tc != hd->depth)
        cli_set_err(err, errlen, "%s: PAM TUPLTYPE %s does not match DEPTH "
                    "%ld", name, hd->tupl, hd->depth);
    else
        return 0;
    return -1;
}

static int parse_pam(const uint8_t *data, size_t size, const char *name,
                     pnm_shape *sh, char *err, size_t errlen)
{
    pnm_reader r = {data, size, 3};
    pam_header hd = {-1, -1, -1, -1, ""};
    char line[512];
    int f = 0;
    while (f == 0) {
        int lr = pam_line(&r, line, sizeof line);
        if (lr <= 0) {
            cli_set_err(err, errlen, lr == 0 ? "%s: truncated PAM header (no "
                        "ENDHDR)" : "%s: malformed PAM header (line too long)",
                        name);
            return -1;
        }
        f = pam_field(line, &hd, name, err, errlen);
    }
    if (f < 0 || check_pam(&hd, name, err, errlen))
        return -1;
    *sh = (pnm_shape){hd.w, hd.h, hd.maxval, (uint32_t)hd.depth, IO_FORMAT_PAM,
                      r.pos};
    return 0;
}

static int parse_pnm(const uint8_t *data, size_t size, const char *name,
                     pnm_shape *sh, char *err, size_t errlen)
{
    if (size >= 2 && (data[1] == '5' || data[1] == '6'))
        return parse_pnm_p56(data, size, name, sh, err, errlen);
    return parse_pam(data, size, name, sh, err, errlen);
}

int io_read_pnm(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen)
{
    pnm_shape sh;
    if (parse_pnm(data, size, name, &sh, err, errlen))
        return -1;
    return pnm_read_samples(data, size, &sh, out, name, err, errlen);
}

/* ---- reading row by row ---------------------------------------------------- */

/* Largest PNM header read (comments included). */
#define PNM_MAX_HEADER ((size_t)1 << 20)

typedef struct pnm_rows {
    io_source *src;
    pnm_shape sh;
    uint8_t *row;          /* one row of the file's bytes */
    size_t row_bytes;
    size_t done;           /* samples given so far */
} pnm_rows;

static int pnm_rows_next(void *state, uint8_t *pixels, size_t stride,
                         uint32_t rows, char *err, size_t errlen)
{
    pnm_rows *p = state;
    const char *name = p->src->name;
    size_t per_row = (size_t)p->sh.w * p->sh.ch, bps = p->sh.maxval >= 256 ? 2 : 1;
    uint32_t y;
    for (y = 0; y < rows; y++) {
        size_t got = io_source_read(p->src, p->row, p->row_bytes, err, errlen);
        if (got == (size_t)-1)
            return -1;
        if (got < p->row_bytes) {
            cli_set_err(err, errlen, "%s: truncated PNM data (%zu of %zu bytes "
                        "of samples)", name, p->done * bps + got,
                        (size_t)p->sh.w * (size_t)p->sh.h * p->sh.ch * bps);
            return -1;
        }
        if (pnm_convert(p->row, per_row, p->sh.maxval,
                        pixels + (size_t)y * stride, p->done, p->sh.pos, name,
                        err, errlen))
            return -1;
        p->done += per_row;
    }
    return 0;
}

static void pnm_rows_release(void *state)
{
    pnm_rows *p = state;
    if (p)
        free(p->row);
    free(p);
}

/* The header from the bytes peeked: a longer look while it fails to parse
 * and the input goes on (comments may be long). */
static int pnm_peek_header(io_source *src, pnm_shape *sh, char *err,
                           size_t errlen)
{
    size_t want = 4096;
    for (;;) {
        size_t got;
        const uint8_t *p = io_source_peek(src, want, &got, err, errlen);
        if (!p)
            return -1;
        if (parse_pnm(p, got, src->name, sh, err, errlen) == 0)
            return 0;
        if (got < want || want >= PNM_MAX_HEADER)
            return -1;
        want *= 2;
    }
}

int io_pnm_open_rows(io_source *src, io_image *im, io_row_decoder *dec,
                     char *err, size_t errlen)
{
    pnm_shape sh;
    pnm_rows *p;
    if (pnm_peek_header(src, &sh, err, errlen) ||
        io_source_read(src, NULL, sh.pos, err, errlen) != sh.pos)
        return -1;
    p = calloc(1, sizeof *p);
    if (p) {
        p->src = src;
        p->sh = sh;
        p->row_bytes = (size_t)sh.w * sh.ch * (sh.maxval >= 256 ? 2 : 1);
        p->row = malloc(p->row_bytes);
    }
    if (!p || !p->row) {
        pnm_rows_release(p);
        cli_set_err(err, errlen, "%s: out of memory", src->name);
        return -1;
    }
    im->img = (srsw_image){(uint32_t)sh.w, (uint32_t)sh.h, sh.ch,
                           depth_for_maxval(sh.maxval), 0, NULL};
    im->img.stride = srsw_image_row_bytes(im->img.width, sh.ch,
                                          im->img.bit_depth);
    pnm_set_layout(&sh, im);
    *dec = (io_row_decoder){pnm_rows_next, NULL, pnm_rows_release, p};
    return 0;
}

/* ---- writing ------------------------------------------------------------ */

int io_pnm_check(int format, uint32_t channels, const char *name, char *err,
                 size_t errlen)
{
    if ((format == IO_FORMAT_PGM && channels != 1) ||
        (format == IO_FORMAT_PPM && channels != 3)) {
        cli_set_err(err, errlen, "%s: a .%s file holds %d channel%s but the "
                    "image has %u (use .pam, .pnm or .png)", name,
                    format == IO_FORMAT_PGM ? "pgm" : "ppm",
                    format == IO_FORMAT_PGM ? 1 : 3,
                    format == IO_FORMAT_PGM ? "" : "s", channels);
        return -1;
    }
    return 0;
}

/* The PNM/PAM header for format (PNM resolved by channels), which
 * io_pnm_check has accepted. */
static int pnm_header(const srsw_image *img, int format, uint32_t maxval,
                      char *hdr, size_t cap)
{
    static const char *tuples[5] = {"", "GRAYSCALE", "GRAYSCALE_ALPHA", "RGB",
                                    "RGB_ALPHA"};
    uint32_t ch = img->channels;
    if (format == IO_FORMAT_PNM)
        format = ch == 1 ? IO_FORMAT_PGM : ch == 3 ? IO_FORMAT_PPM
                                                   : IO_FORMAT_PAM;
    if (format == IO_FORMAT_PAM)
        return snprintf(hdr, cap, "P7\nWIDTH %u\nHEIGHT %u\nDEPTH %u\nMAXVAL "
                        "%u\nTUPLTYPE %s\nENDHDR\n", img->width, img->height,
                        ch, maxval, tuples[ch]);
    return snprintf(hdr, cap, "P%c\n%u %u\n%u\n",
                    format == IO_FORMAT_PGM ? '5' : '6', img->width,
                    img->height, maxval);
}

typedef struct pnm_enc {
    io_put_fn put;
    void *user;
    size_t nsamp;
    uint32_t depth;
    int wide;            /* maxval > 255: two bytes a sample, big-endian */
    int raw;             /* one byte a sample: rows go out as they are */
    uint8_t *bytes;      /* one row as in the file */
} pnm_enc;

static int pnm_enc_row(void *state, const uint8_t *row, char *err,
                       size_t errlen)
{
    pnm_enc *e = state;
    uint8_t *o = e->bytes;
    size_t x;
    if (e->raw)
        return e->put(e->user, row, e->nsamp, err, errlen);
    for (x = 0; x < e->nsamp; x++) {
        uint32_t v = e->depth > 8 ? ((const uint16_t *)row)[x] : row[x];
        if (e->wide)
            *o++ = (uint8_t)(v >> 8);
        *o++ = (uint8_t)(v & 0xff);
    }
    return e->put(e->user, e->bytes, (size_t)(o - e->bytes), err, errlen);
}

static int pnm_enc_end(void *state, char *err, size_t errlen)
{
    (void)state;
    (void)err;
    (void)errlen;
    return 0;
}

static void pnm_enc_release(void *state)
{
    pnm_enc *e = state;
    free(e->bytes);
    free(e);
}

int io_pnm_begin(const srsw_image *file, int format, uint32_t maxval,
                 const char *name, io_put_fn put, void *user,
                 io_row_encoder *enc, char *err, size_t errlen)
{
    char hdr[256];
    int hl = pnm_header(file, format, maxval, hdr, sizeof hdr);
    pnm_enc *e = calloc(1, sizeof *e);
    if (e) {
        e->nsamp = (size_t)file->width * file->channels;
        e->bytes = malloc(e->nsamp * 2);
    }
    if (!e || !e->bytes) {
        free(e);
        cli_set_err(err, errlen, "%s: out of memory", name);
        return -1;
    }
    e->put = put;
    e->user = user;
    e->depth = file->bit_depth;
    e->wide = maxval > 255;
    e->raw = e->depth <= 8 && !e->wide;
    if (put(user, hdr, (size_t)hl, err, errlen)) {
        pnm_enc_release(e);
        return -1;
    }
    enc->row = pnm_enc_row;
    enc->raw = e->raw;
    enc->end = pnm_enc_end;
    enc->release = pnm_enc_release;
    enc->state = e;
    return 0;
}
