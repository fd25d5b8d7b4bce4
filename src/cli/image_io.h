/*
 * image_io.h - reading and writing PNG and PNM/PAM images for the rsw tools.
 *
 * This is the only part of the project that talks to libpng.  Images are
 * returned as srsw_image (packed, interleaved; bit_depth <= 8: uint8_t
 * samples, 9..16: uint16_t samples in native byte order) together with the
 * metadata the file carried, as srsw_metadata.
 *
 * Reading (format detected by the magic bytes, never by the name):
 *   PNG  every colour type and depth.  Palette images become RGB (RGBA with
 *        tRNS), tRNS becomes an alpha channel, gray 1/2/4-bit is expanded to
 *        8-bit, interlaced images are de-interlaced, 16-bit stays 16-bit.
 *        An sBIT chunk giving one depth s below the stored depth for every
 *        channel reduces bit_depth to s when that is exact (every sample is
 *        the bit-replicated or zero-padded form of an s-bit value), so the
 *        PNGs this module writes for depths 9..15 (and 1..7) read back as
 *        the same samples and depth.
 *        Metadata: iCCP -> SRSW_META_ICC (decompressed, name = profile name),
 *        eXIf -> SRSW_META_EXIF, iTXt "XML:com.adobe.xmp" -> SRSW_META_XMP,
 *        other tEXt/zTXt/iTXt -> SRSW_META_TEXT (name = keyword, data = UTF-8
 *        text; tEXt/zTXt Latin-1 is converted to UTF-8).
 *   PNM  P5 (gray), P6 (RGB), P7/PAM with TUPLTYPE GRAYSCALE, GRAYSCALE_ALPHA,
 *        RGB, RGB_ALPHA (BLACKANDWHITE[_ALPHA] is read as gray); maxval
 *        1..65535.  maxval == 255 -> bit_depth 8; other maxval < 256 ->
 *        uint8_t samples, bit_depth = ceil(log2(maxval + 1)); maxval >= 256
 *        -> uint16_t samples, bit_depth = ceil(log2(maxval + 1)).  Samples
 *        are kept as stored (not rescaled); a sample above maxval is an error.
 *   Limits: width and height 1..65535; the pixel buffer size is checked for
 *   overflow before allocation.
 *
 * Writing (format chosen by the output name: .pgm/.ppm/.pnm/.pam, case
 * insensitive, give PNM; anything else and "-" give PNG):
 *   PNG  8-bit when bit_depth <= 8, 16-bit otherwise; samples of other
 *        depths are scaled up by bit replication and an sBIT chunk records
 *        the true depth.  Metadata is written back: the first ICC as iCCP,
 *        the first EXIF as eXIf, the first XMP as iTXt "XML:com.adobe.xmp",
 *        TEXT as tEXt (ASCII), zTXt (long ASCII) or iTXt (other UTF-8).
 *   PNM  .pgm -> P5 (1 channel only), .ppm -> P6 (3 channels only),
 *        .pnm -> P5/P6 for 1/3 channels and PAM for 2/4, .pam -> P7 always.
 *        maxval = 2^bit_depth - 1, samples as they are.  No metadata.
 *
 * Every function that can fail returns 0 on success or -1 with a message
 * (prefixed by the file name given) in err[0..errlen-1].
 */
#ifndef RSW_IMAGE_IO_H
#define RSW_IMAGE_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "srsw.h"

#define IO_MAX_DIMENSION 65535u

/* An image with the metadata read from (or to be written to) a file.  All
 * memory (pixels, the meta array and each meta[i].data) is owned and is
 * released by io_image_free. */
typedef struct io_image {
    srsw_image img;       /* packed: img.stride == row bytes */
    srsw_metadata *meta;
    size_t meta_count;
    int format;           /* IO_FORMAT_* the image was read from */
} io_image;

enum {
    IO_FORMAT_PNG = 1,
    IO_FORMAT_PGM = 2,  /* P5 */
    IO_FORMAT_PPM = 3,  /* P6 */
    IO_FORMAT_PNM = 4,  /* P5/P6/P7 by channel count */
    IO_FORMAT_PAM = 5   /* P7 */
};

void io_image_init(io_image *im);
void io_image_free(io_image *im);

/* Append a copy of (kind, name, data, size) to im's metadata. */
int io_image_add_metadata(io_image *im, uint32_t kind, const char *name,
                          const uint8_t *data, size_t size);

/* Read a PNG or PNM image from a memory buffer / a stream (read to its end) /
 * a path ("-" = stdin).  `name` is used in messages only. */
int io_read_image_mem(const uint8_t *data, size_t size, const char *name,
                      io_image *out, char *err, size_t errlen);
int io_read_image(FILE *f, const char *name, io_image *out, char *err,
                  size_t errlen);
int io_read_image_path(const char *path, io_image *out, char *err,
                       size_t errlen);

/* The output format for a path (IO_FORMAT_PNG for "-" and unknown names). */
int io_format_for_path(const char *path);
const char *io_format_name(int format);

/* Encode img (any stride) in `format` into a new malloc'd buffer. */
int io_encode_image(const srsw_image *img, int format,
                    const srsw_metadata *meta, size_t meta_count,
                    const char *name, uint8_t **out, size_t *out_size,
                    char *err, size_t errlen);

/* Encode in the format given by the path and write it atomically (temp file
 * + fsync + rename; "-" = stdout).  On failure nothing is left at path. */
int io_write_image(const char *path, const srsw_image *img,
                   const srsw_metadata *meta, size_t meta_count, char *err,
                   size_t errlen);

/* Name of a metadata kind ("ICC", "EXIF", "XMP", "TEXT", "unknown"). */
const char *io_meta_kind_name(uint32_t kind);

#endif /* RSW_IMAGE_IO_H */
