/* image_reader.c - reading an image row by row (io_reader, image_io.h) and
 * the byte source the format readers pull from (io_source). */
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io_int.h"

#define SOURCE_PIECE ((size_t)1 << 16)

/* ---- io_source ------------------------------------------------------------ */

/* Make buf hold at least n unconsumed bytes, unless the input ends. */
static int source_fill(io_source *s, size_t n, char *err, size_t errlen)
{
    while (s->len - s->pos < n && !s->eof) {
        size_t got;
        if (s->pos > 0) { /* slide what is left to the front */
            memmove(s->buf, s->buf + s->pos, s->len - s->pos);
            s->len -= s->pos;
            s->pos = 0;
        }
        if (s->cap - s->len < SOURCE_PIECE) {
            size_t nc = s->cap ? s->cap : SOURCE_PIECE;
            uint8_t *nb;
            while (nc - s->len < SOURCE_PIECE || nc < n)
                nc *= 2;
            nb = realloc(s->buf, nc);
            if (!nb) {
                cli_set_err(err, errlen, "%s: out of memory", s->name);
                return -1;
            }
            s->buf = nb;
            s->cap = nc;
        }
        got = cli_reader_read(&s->rd, s->buf + s->len, s->cap - s->len, err,
                              errlen);
        if (got == (size_t)-1)
            return -1;
        s->eof = got == 0;
        s->len += got;
    }
    return 0;
}

const uint8_t *io_source_peek(io_source *s, size_t n, size_t *got, char *err,
                              size_t errlen)
{
    if (source_fill(s, n, err, errlen))
        return NULL;
    *got = s->len - s->pos < n ? s->len - s->pos : n;
    return s->buf ? s->buf + s->pos : (const uint8_t *)"";
}

static int keep_bytes(io_source *s, const uint8_t *p, size_t n, char *err,
                      size_t errlen)
{
    if (n > s->kept_cap - s->kept_len) {
        size_t nc = s->kept_cap ? s->kept_cap : SOURCE_PIECE;
        uint8_t *nk;
        while (nc - s->kept_len < n)
            nc *= 2;
        nk = realloc(s->kept, nc);
        if (!nk) {
            cli_set_err(err, errlen, "%s: out of memory", s->name);
            return -1;
        }
        s->kept = nk;
        s->kept_cap = nc;
    }
    memcpy(s->kept + s->kept_len, p, n);
    s->kept_len += n;
    return 0;
}

size_t io_source_read(io_source *s, void *out, size_t n, char *err,
                      size_t errlen)
{
    size_t done = 0;
    while (done < n) {
        size_t k;
        if (source_fill(s, 1, err, errlen))
            return (size_t)-1;
        k = s->len - s->pos < n - done ? s->len - s->pos : n - done;
        if (k == 0)
            break; /* end of the input */
        if (s->keep && keep_bytes(s, s->buf + s->pos, k, err, errlen))
            return (size_t)-1;
        if (out)
            memcpy((uint8_t *)out + done, s->buf + s->pos, k);
        s->pos += k;
        s->consumed += k;
        done += k;
    }
    return done;
}

int io_source_all(io_source *s, uint8_t **data, size_t *size, char *err,
                  size_t errlen)
{
    s->keep = 1;
    if (io_source_read(s, NULL, SIZE_MAX, err, errlen) == (size_t)-1)
        return -1;
    *data = s->kept ? s->kept : malloc(1);
    *size = s->kept_len;
    s->kept = NULL;
    s->kept_len = s->kept_cap = 0;
    if (!*data) {
        cli_set_err(err, errlen, "%s: out of memory", s->name);
        return -1;
    }
    return 0;
}

/* ---- io_reader ------------------------------------------------------------- */

struct io_reader {
    io_source src;
    io_image im;
    io_row_decoder dec;   /* streaming; dec.rows NULL when im is held whole */
    uint32_t next_row;
};

const io_image *io_reader_image(const io_reader *r) { return &r->im; }
int io_reader_whole(const io_reader *r) { return r->dec.rows == NULL; }

void io_reader_free(io_reader *r)
{
    if (!r)
        return;
    if (r->dec.release)
        r->dec.release(r->dec.state);
    io_image_free(&r->im);
    cli_reader_close(&r->src.rd);
    free(r->src.buf);
    free(r->src.kept);
    free(r);
}

/* The whole input into im, as io_read_image_path does. */
static int read_whole(io_reader *r, char *err, size_t errlen)
{
    uint8_t *data;
    size_t size;
    int rc;
    if (io_source_all(&r->src, &data, &size, err, errlen))
        return -1;
    rc = io_read_image_mem(data, size, r->src.name, &r->im, err, errlen);
    free(data);
    return rc;
}

int io_reader_open(io_reader **out, const char *path, int whole, char *err,
                   size_t errlen)
{
    io_reader *r = calloc(1, sizeof *r);
    const uint8_t *magic;
    size_t got = 0;
    int format = -1, rc = -1;
    *out = NULL;
    if (!r) {
        cli_set_err(err, errlen, "out of memory");
        return -1;
    }
    io_image_init(&r->im);
    r->src.name = cli_input_name(path);
    r->src.keep = 1; /* until the format reader knows it streams */
    if (cli_reader_open(&r->src.rd, path, err, errlen)) {
        free(r);
        return -1;
    }
    magic = io_source_peek(&r->src, 8, &got, err, errlen);
    if (magic)
        format = io_detect_format(magic, got, r->src.name, err, errlen);
    if (format < 0)
        rc = -1;
    else if (whole)
        rc = read_whole(r, err, errlen);
    else if ((rc = format == IO_FORMAT_PNG ?
              io_png_open_rows(&r->src, &r->im, &r->dec, err, errlen) :
              io_pnm_open_rows(&r->src, &r->im, &r->dec, err, errlen)) == 1)
        rc = read_whole(r, err, errlen);
    if (rc) {
        io_reader_free(r);
        return -1;
    }
    r->src.keep = 0;
    free(r->src.kept);
    r->src.kept = NULL;
    r->src.kept_len = r->src.kept_cap = 0;
    *out = r;
    return 0;
}

int io_reader_rows(io_reader *r, void *pixels, size_t stride, uint32_t rows,
                   char *err, size_t errlen)
{
    const srsw_image *img = &r->im.img;
    size_t rb = srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    uint32_t y;
    if (rows > img->height - r->next_row) {
        cli_set_err(err, errlen, "%s: rows asked past the end of the image",
                    r->src.name);
        return -1;
    }
    if (r->dec.rows) {
        if (r->dec.rows(r->dec.state, pixels, stride, rows, err, errlen))
            return -1;
    } else {
        for (y = 0; y < rows; y++)
            memcpy((uint8_t *)pixels + (size_t)y * stride,
                   (const uint8_t *)img->pixels +
                   (size_t)(r->next_row + y) * img->stride, rb);
    }
    r->next_row += rows;
    return 0;
}

int io_reader_finish(io_reader *r, char *err, size_t errlen)
{
    if (r->next_row != r->im.img.height) {
        cli_set_err(err, errlen, "%s: rows missing", r->src.name);
        return -1;
    }
    return r->dec.finish ? r->dec.finish(r->dec.state, &r->im, err, errlen) : 0;
}
