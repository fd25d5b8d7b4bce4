/*
 * image_io_int.h - what image_io.c, png_io.c and pnm_io.c share; not for
 * the tools.
 */
#ifndef RSW_IMAGE_IO_INT_H
#define RSW_IMAGE_IO_INT_H

#include "image_io.h"

/* Allocate a packed w x h image (sizes checked for overflow). */
int io_alloc_pixels(srsw_image *img, uint32_t w, uint32_t h, uint32_t ch,
                    uint32_t depth, const char *name, char *err,
                    size_t errlen);

/* A warning to the handler of io_set_warning_handler. */
void io_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* Readers: data is the whole file, its magic bytes already recognised. */
int io_read_png(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen);
int io_read_pnm(const uint8_t *data, size_t size, const char *name,
                io_image *out, char *err, size_t errlen);

/* Encoders of file samples (layouts already applied), one row at a time:
 * begin writes the header; row(state, row) encodes one packed row of the
 * file's samples (file->bit_depth bits); end writes the end of the file;
 * release frees the state (after end, or instead of it on failure).  All
 * bytes go to put. */
typedef struct io_row_encoder {
    int (*row)(void *state, const uint8_t *row, char *err, size_t errlen);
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
