/*
 * image_io.h - reading and writing PNG and PNM/PAM images for the rsw tools.
 *
 * image_io.c dispatches by format to png_io.c (the only part of the project
 * that talks to libpng) and pnm_io.c.  Images are srsw_image (packed,
 * interleaved; bit_depth <= 8: uint8_t samples, 9..16: uint16_t samples in
 * native byte order) with the metadata the file carried, and the sample
 * layout (sample_layout.h) that maps the samples to code back to the file's.
 *
 * Reading (format detected by the magic bytes, never by the name):
 *   PNG  every colour type and depth; libpng checks CRCs (a bad CRC in an
 *        ancillary chunk drops that chunk with a warning), chunk order,
 *        truncation and the dimension limit.  Palette images become RGB
 *        (RGBA with tRNS), tRNS becomes an alpha channel (gray 1/2/4-bit
 *        with tRNS is then expanded to 8-bit), 1/2/4-bit gray otherwise
 *        keeps its depth, interlaced images are de-interlaced.  An sBIT
 *        chunk giving one depth s below the stored depth for every channel
 *        reduces the samples to s bits when every sample is exactly the
 *        bit-replicated or zero-padded form of an s-bit value; the layout
 *        records which (and the stored depth), so writing restores the very
 *        samples read.  Otherwise samples are kept at the stored depth.
 *        Metadata: iCCP -> SRSW_META_ICC (decompressed, name = profile name),
 *        eXIf -> SRSW_META_EXIF, iTXt "XML:com.adobe.xmp" -> SRSW_META_XMP,
 *        other tEXt/zTXt/iTXt -> SRSW_META_TEXT (name = keyword, data = UTF-8
 *        text; tEXt/zTXt Latin-1 is converted to UTF-8).  A text chunk with
 *        the layout's key is dropped with a warning.
 *   PNM  P5 (gray), P6 (RGB), P7/PAM with TUPLTYPE GRAYSCALE, GRAYSCALE_ALPHA,
 *        RGB, RGB_ALPHA (BLACKANDWHITE[_ALPHA] is read as gray); maxval
 *        1..65535, bit_depth = ceil(log2(maxval + 1)); samples are kept as
 *        stored (not rescaled), a maxval other than 2^n - 1 goes into the
 *        layout; a sample above maxval is an error.
 *   Limits: width and height 1..IO_MAX_DIMENSION.
 *
 * Writing (format chosen by the output name: .pgm/.ppm/.pnm/.pam, case
 * insensitive, give PNM; anything else and "-" give PNG).  The layout item
 * in the metadata, if any, says how to restore the file's samples:
 *   PNG  1/2/4-bit gray, 8-bit and 16-bit natively; other depths are
 *        written bit-replicated into 8 or 16 bits with an sBIT chunk.
 *        Samples with a PNM maxval other than 2^n - 1 are refused (a PNG
 *        cannot hold them without rescaling).  Metadata is written back:
 *        the first ICC as iCCP, the first EXIF as eXIf, the first XMP as iTXt
 *        "XML:com.adobe.xmp", TEXT as tEXt (ASCII), zTXt (long ASCII) or
 *        iTXt (other UTF-8); never the layout item.
 *   PNM  .pgm -> P5 (1 channel only), .ppm -> P6 (3 channels only),
 *        .pnm -> P5/P6 for 1/3 channels and PAM for 2/4, .pam -> P7 always.
 *        maxval = the layout's (2^bit_depth - 1 by default).  No metadata.
 *
 * Every function that can fail returns 0 on success or -1 with a message
 * (prefixed by the file name given) in err[0..errlen-1].
 */
#ifndef RSW_IMAGE_IO_H
#define RSW_IMAGE_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "sample_layout.h"
#include "srsw.h"

#define IO_MAX_DIMENSION 65535u

/* An image with the metadata read from (or to be written to) a file.  All
 * memory (pixels, the meta array and each meta[i].data) is owned and is
 * released by io_image_free. */
typedef struct io_image {
    srsw_image img;       /* the samples to code; packed */
    srsw_image file;      /* the samples as in the file, when they differ
                             from img (sBIT reduction); else pixels NULL */
    io_layout layout;     /* img -> the file's samples */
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

/* The samples as read from the file (img when nothing was reduced). */
const srsw_image *io_image_file_samples(const io_image *im);

/* Append a copy of (kind, name, data, size) to im's metadata. */
int io_image_add_metadata(io_image *im, uint32_t kind, const char *name,
                          const uint8_t *data, size_t size);

/* Warnings (e.g. an ancillary PNG chunk dropped for a bad CRC) go to fn;
 * by default (NULL) to stderr as "warning: MSG". */
typedef void (*io_warn_fn)(const char *msg);
void io_set_warning_handler(io_warn_fn fn);

/* Read a PNG or PNM image from a memory buffer / a path ("-" = stdin).
 * `name` is used in messages only. */
int io_read_image_mem(const uint8_t *data, size_t size, const char *name,
                      io_image *out, char *err, size_t errlen);
int io_read_image_path(const char *path, io_image *out, char *err,
                       size_t errlen);

/* ---- reading row by row -------------------------------------------------
 * A reader gives an image's rows top to bottom, so that a big image never
 * has to be in memory: it holds the bytes of one row (PNG: libpng's state
 * of one row; PNM: one row of the file's samples).  The shape, format and
 * layout are known once it is open.  Metadata comes from the chunks before
 * the image data at open and from those after it at io_reader_finish (PNG
 * text may follow IDAT), in the order io_read_image_path gives them.
 * Some inputs are read whole at open, as io_read_image_path does, and then
 * handed out row by row: interlaced PNG (its passes need every row) and PNG
 * with an sBIT below the sample depth (whether the samples reduce exactly
 * is known only once all of them are in); io_reader_whole() says so.  So is
 * everything when `whole` is asked for (rswenc --psnr).  Errors found in
 * the rows (truncation, a sample above maxval, a bad CRC in IDAT) come
 * from io_reader_rows: the caller must not use what it had before as an
 * image. */
typedef struct io_reader io_reader;

int io_reader_open(io_reader **r, const char *path, int whole, char *err,
                   size_t errlen);
/* The image: shape (img.width, height, channels, bit_depth of the coded
 * samples), format, layout, metadata so far; img.pixels is set only when the
 * image is held whole (io_reader_whole). */
const io_image *io_reader_image(const io_reader *r);
int io_reader_whole(const io_reader *r);
/* The next `rows` rows of the coded samples, packed as in srsw_image, into
 * pixels (`stride` bytes apart). */
int io_reader_rows(io_reader *r, void *pixels, size_t stride, uint32_t rows,
                   char *err, size_t errlen);
/* After the last row: the end of the file (PNG: its chunks after the image
 * data, their metadata added to the image). */
int io_reader_finish(io_reader *r, char *err, size_t errlen);
void io_reader_free(io_reader *r);

/* The output format for a path (IO_FORMAT_PNG for "-" and unknown names). */
int io_format_for_path(const char *path);
const char *io_format_name(int format);

/* ---- writing row by row -------------------------------------------------
 * An image goes out as its rows are given, so it never has to be in memory
 * whole: the writer holds one row (two for PNG).  The encoded bytes go to
 * put(user, data, size, err, errlen), which returns 0, or -1 with a message
 * in err (then passed on as it is). */
typedef int (*io_put_fn)(void *user, const void *data, size_t size,
                         char *err, size_t errlen);

typedef struct io_writer io_writer;

/* A writer of an image of shape's width, height, channels and bit_depth
 * (the coded samples; shape->pixels is not used) in `format`.  Everything
 * that can refuse the image (a format that cannot hold it, a maxval PNG
 * cannot hold) is checked here, and nothing is written yet: the header
 * goes out with the first rows. */
int io_writer_open(io_writer **w, const srsw_image *shape, int format,
                   const srsw_metadata *meta, size_t meta_count,
                   const char *name, io_put_fn put, void *user, char *err,
                   size_t errlen);
/* The next `rows` rows, top to bottom: packed as in srsw_image, `stride`
 * bytes apart. */
int io_writer_rows(io_writer *w, const void *pixels, size_t stride,
                   uint32_t rows, char *err, size_t errlen);
/* After the last row: the end of the file.  Fails when rows are missing. */
int io_writer_finish(io_writer *w, char *err, size_t errlen);
void io_writer_free(io_writer *w);

/* The rows of an image to write: pushes all of them into w with
 * io_writer_rows and returns 0, or -1 with a message in err. */
typedef int (*io_rows_fn)(void *user, io_writer *w, char *err, size_t errlen);

/* Write an image whose rows produce(user, ...) pushes to path by the rules
 * of cli_out_open ("-" = stdout): a regular file is replaced only once the
 * whole image is written, and on failure is left as it was.  The format is
 * the path's (io_format_for_path); it is checked before path is opened. */
int io_write_image_rows(const char *path, const srsw_image *shape,
                        const srsw_metadata *meta, size_t meta_count,
                        io_rows_fn produce, void *user, char *err,
                        size_t errlen);

/* Encode img (any stride) in `format` into a new malloc'd buffer; the
 * layout item among meta, if any, is applied and not written. */
int io_encode_image(const srsw_image *img, int format,
                    const srsw_metadata *meta, size_t meta_count,
                    const char *name, uint8_t **out, size_t *out_size,
                    char *err, size_t errlen);

/* img through io_write_image_rows.  On failure nothing is left at path. */
int io_write_image(const char *path, const srsw_image *img,
                   const srsw_metadata *meta, size_t meta_count, char *err,
                   size_t errlen);

/* Name of a metadata kind ("ICC", "EXIF", "XMP", "TEXT", "unknown"). */
const char *io_meta_kind_name(uint32_t kind);

#endif /* RSW_IMAGE_IO_H */
