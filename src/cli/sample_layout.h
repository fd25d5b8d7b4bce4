/*
 * sample_layout.h - how the samples rsw codes map to the samples of the
 * image file they came from, so that the tools restore them exactly.
 *
 * A PNG may hold s significant bits in a wider sample (sBIT): either
 * bit-replicated (0x5 in 4 of 8 bits is 0x55) or zero-padded (0x50).  rsw
 * then codes the s-bit values, and the layout says how to get the file's
 * samples back.  A PNM maxval that is not 2^n - 1 (200, 1000) is kept as the
 * maxval the samples are relative to; they are coded as they are.
 *
 * The layout travels in the .rsw file as a TEXT metadata item with key
 * IO_LAYOUT_KEY and one of these values (B: coded bits, N: file bits):
 *     "stored B"                   samples as coded (the default)
 *     "stored B maxval M"          PNM samples relative to maxval M
 *     "stored B sbit S"            as coded; the PNG had sBIT S
 *     "replicated B in N"          restore by bit replication, sBIT B
 *     "zero-padded B in N"         restore by shifting left, sBIT B
 * Without the item the writers use their format's default for the depth.
 */
#ifndef RSW_SAMPLE_LAYOUT_H
#define RSW_SAMPLE_LAYOUT_H

#include <stddef.h>
#include <stdint.h>

#include "srsw.h"

#define IO_LAYOUT_KEY "rsw:sample-layout"

enum { IO_LAYOUT_STORED = 0, IO_LAYOUT_REPLICATED = 1, IO_LAYOUT_PADDED = 2 };

typedef struct io_layout {
    int mode;            /* IO_LAYOUT_* */
    uint32_t bits;       /* depth of the coded samples (srsw_image.bit_depth) */
    uint32_t file_bits;  /* depth of a file sample (== bits when stored) */
    uint32_t maxval;     /* largest file sample: 2^file_bits - 1 or a maxval */
    uint32_t sbit;       /* PNG sBIT to write back, 0 = none */
} io_layout;

/* Samples stored as they are, full range, no sBIT. */
void io_layout_plain(io_layout *l, uint32_t bits);

/* Does the layout need the metadata item (is it not the plain one)? */
int io_layout_needs_item(const io_layout *l);

/* The item's text (NUL-terminated); 0, or -1 when cap is too small. */
int io_layout_format(const io_layout *l, char *buf, size_t cap);

/* Parse an item's text; 0 when it is well-formed and consistent. */
int io_layout_parse(const char *text, size_t n, io_layout *l);

/* Is m the layout item? */
int io_layout_is_item(const srsw_metadata *m);

/* The layout of the item among meta that fits img, or the plain one.
 * Returns 1 when an item was found and used, 0 when none was there, -1
 * when one was there but malformed or made for another depth (then *l is
 * plain, and the caller should warn). */
int io_layout_from_meta(const srsw_metadata *meta, size_t n,
                        uint32_t bit_depth, io_layout *l);

/* File sample of a coded sample (clamped to the coded and file ranges). */
uint32_t io_layout_restore_sample(const io_layout *l, uint32_t v);

/* Are the coded samples (coded_depth bits) the file's samples as they are
 * (the plain layout in the same container)? */
int io_layout_is_identity(const io_layout *l, uint32_t coded_depth);

/* One row: nsamp coded samples (coded_depth bits) to file samples
 * (l->file_bits bits), both packed as in srsw_image. */
void io_layout_restore_row(const io_layout *l, const void *coded,
                           uint32_t coded_depth, size_t nsamp, void *file);

/* A new packed image (file_bits deep) of the file samples of `coded` (any
 * stride).  0, or -1 when out of memory. */
int io_layout_restore(const io_layout *l, const srsw_image *coded,
                      srsw_image *file);

/* If every sample of `file` (packed) is the s-bit form of a value, by bit
 * replication (tried first) or zero padding, make *coded the s-bit image
 * and *l its layout and return 1; 0 when not exact (nothing made), -1 when
 * out of memory.  Exactness is checked with io_layout_restore_sample, so a
 * reduced image always restores to `file`. */
int io_layout_reduce(const srsw_image *file, uint32_t s, srsw_image *coded,
                     io_layout *l);

/* Largest error, in file units, that a coded error of at most e can make. */
uint32_t io_layout_file_error(const io_layout *l, uint32_t e);

/* Largest coded error bound whose file error is at most d. */
uint32_t io_layout_coded_bound(const io_layout *l, uint32_t d);

#endif /* RSW_SAMPLE_LAYOUT_H */
