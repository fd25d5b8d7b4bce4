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

/* Writers of file samples (layouts already applied): PNG of depth 1, 2, 4
 * (gray only), 8 or 16 with sBIT sbit (0 = none); PNM with maxval. */
int io_png_depth_ok(uint32_t depth, uint32_t channels);
int io_encode_png(const srsw_image *file, uint32_t sbit,
                  const srsw_metadata *meta, size_t meta_count,
                  const char *name, uint8_t **out, size_t *out_size,
                  char *err, size_t errlen);
int io_encode_pnm(const srsw_image *file, int format, uint32_t maxval,
                  const char *name, uint8_t **out, size_t *out_size,
                  char *err, size_t errlen);

#endif /* RSW_IMAGE_IO_INT_H */
