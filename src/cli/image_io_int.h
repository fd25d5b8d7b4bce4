/*
 * image_io_int.h - what image_io.c, png_io.c and pnm_io.c share; not for
 * the tools.
 */
#ifndef RSW_IMAGE_IO_INT_H
#define RSW_IMAGE_IO_INT_H

#include "cli_util.h"
#include "image_io.h"

/* Allocate a packed w x h image (sizes checked for overflow). */
int io_alloc_pixels(srsw_image *img, uint32_t w, uint32_t h, uint32_t ch,
                    uint32_t depth, const char *name, char *err,
                    size_t errlen);

/* A warning to the handler of io_set_warning_handler. */
void io_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* The format family magic bytes say: IO_FORMAT_PNG, IO_FORMAT_PNM (any of
 * P5, P6, P7), or -1 with a message (empty, unsupported, unknown).  Needs
 * the first 8 bytes (fewer when the input is shorter). */
int io_detect_format(const uint8_t *data, size_t size, const char *name,
                     char *err, size_t errlen);

/* Readers: data is the whole file, its magic bytes already recognised. */
int io_read_png(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen);
int io_read_pnm(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen);

/* Bytes of an input for the row readers: a file or standard input, read
 * in pieces through a buffer.  Bytes can be looked at before they are
 * consumed (peek), and while `keep` is set every byte consumed is kept, so
 * that a reader can go back to reading the whole input from its start
 * (io_source_all). */
typedef struct io_source {
    cli_reader rd;
    const char *name;
    uint8_t *buf;          /* bytes read, not consumed: buf[pos .. len) */
    size_t pos, len, cap;
    int eof;
    int keep;
    uint8_t *kept;         /* bytes consumed while keep was set */
    size_t kept_len, kept_cap;
    uint64_t consumed;     /* bytes consumed from the start */
} io_source;

/* The next n bytes without consuming them: *got of them (fewer only at the
 * end of the input); NULL with err on a read error or out of memory. */
const uint8_t *io_source_peek(io_source *s, size_t n, size_t *got, char *err,
                              size_t errlen);
/* Consume up to n bytes into out (NULL: drop them); the count (fewer only
 * at the end of the input), or (size_t)-1 with err. */
size_t io_source_read(io_source *s, void *out, size_t n, char *err,
                      size_t errlen);
/* The kept bytes, those not consumed and the rest of the input, in one new
 * malloc'd buffer. */
int io_source_all(io_source *s, uint8_t **data, size_t *size, char *err,
                  size_t errlen);

/* A format's rows, for io_reader: rows() gives the next rows (coded
 * samples, packed), finish() reads the end of the file (adding metadata to
 * im), release() frees the state. */
typedef struct io_row_decoder {
    int (*rows)(void *state, uint8_t *pixels, size_t stride, uint32_t rows,
                char *err, size_t errlen);
    int (*finish)(void *state, io_image *im, char *err, size_t errlen);
    void (*release)(void *state);
    void *state;
} io_row_decoder;

/* Start reading a PNG / PNM from src (its magic bytes peeked, not
 * consumed): fills im's shape, format, layout and early metadata and dec,
 * and returns 0; or returns 1 when the image must be read whole (dec not
 * set); or -1 with err. */
int io_png_open_rows(io_source *src, io_image *im, io_row_decoder *dec,
                     char *err, size_t errlen);
int io_pnm_open_rows(io_source *src, io_image *im, io_row_decoder *dec,
                     char *err, size_t errlen);

/* Encoders of file samples (layouts already applied), one row at a time:
 * begin writes the header; row(state, row) encodes one packed row of the
 * file's samples (file->bit_depth bits); end writes the end of the file;
 * release frees the state (after end, or instead of it on failure).  All
 * bytes go to put.  With `raw` set, row() only puts the row's bytes as
 * they are, so the writer may put many rows in one call instead (fewer
 * copies and system calls: 50 MB of PPM was 4096 writes of a row). */
typedef struct io_row_encoder {
    int (*row)(void *state, const uint8_t *row, char *err, size_t errlen);
    int raw;
    int (*end)(void *state, char *err, size_t errlen);
    void (*release)(void *state);
    void *state;
} io_row_encoder;

/* PNG of depth 1, 2, 4 (gray only), 8 or 16, with sBIT sbit (0 = none)
 * and the metadata (written with the header). */
int io_png_depth_ok(uint32_t depth, uint32_t channels);
int io_png_begin(const srsw_image *file, uint32_t sbit,
                 const srsw_metadata *meta, size_t meta_count,
                 const char *name, io_put_fn put, void *user,
                 io_row_encoder *enc, char *err, size_t errlen);

/* Can `format` (IO_FORMAT_PGM..PAM) hold `channels`?  0, or -1 with a
 * message naming the format. */
int io_pnm_check(int format, uint32_t channels, const char *name, char *err,
                 size_t errlen);
/* PNM/PAM with maxval. */
int io_pnm_begin(const srsw_image *file, int format, uint32_t maxval,
                 const char *name, io_put_fn put, void *user,
                 io_row_encoder *enc, char *err, size_t errlen);

#endif /* RSW_IMAGE_IO_INT_H */
