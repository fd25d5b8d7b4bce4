/*
 * cli_util.h - small helpers shared by rswenc and rswdec.
 *
 * Functions that can fail return 0 on success or -1 with a message in
 * err[0..errlen-1].
 */
#ifndef RSW_CLI_UTIL_H
#define RSW_CLI_UTIL_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>

#include "srsw.h"

/* Strict integer parsing: optional sign, decimal digits only, nothing else
 * (no spaces, no trailing characters), within [min, max]. */
int cli_parse_long(const char *s, long min, long max, long *out);

/* Parse exactly `count` comma-separated unsigned integers (each 0..max),
 * e.g. "10,20,30,40". */
int cli_parse_u32_list(const char *s, uint32_t *vals, int count, uint32_t max);

/* Write the whole buffer to path atomically: a temporary file in the same
 * directory is written, fsync'ed and renamed over path, so path either keeps
 * its old contents or gets the whole new ones; on any failure the temporary
 * file is removed.  path "-" writes to stdout. */
int cli_write_file_atomic(const char *path, const void *data, size_t size,
                          char *err, size_t errlen);

/* Read a whole file ("-" = stdin) into a new malloc'd buffer (*data, *size;
 * *data is non-NULL even when the file is empty).  At most max_bytes are
 * read (SIZE_MAX: no limit). */
/* Piecewise reading of a file or standard input ("-"). */
typedef struct cli_reader { FILE *f; int is_stdin; const char *name; } cli_reader;
int cli_reader_open(cli_reader *r, const char *path, char *err, size_t errlen);
/* Bytes read (0 at the end), or (size_t)-1 on a read error. */
size_t cli_reader_read(cli_reader *r, uint8_t *buf, size_t n, char *err, size_t errlen);
void cli_reader_close(cli_reader *r);

int cli_read_file(const char *path, size_t max_bytes, uint8_t **data,
                  size_t *size, char *err, size_t errlen);

/* Seconds on a monotonic clock. */
double cli_now(void);

/* PSNR in dB over all samples of two images of the same size, channels and
 * bit depth (peak 2^bit_depth - 1), and the maximum absolute sample error.
 * *psnr is INFINITY for identical images.  Returns -1 if the images do not
 * match in shape. */
int cli_psnr(const srsw_image *a, const srsw_image *b, double *psnr,
             uint32_t *max_abs_error);

/* Does name end with suffix (ASCII case-insensitive)? */
int cli_ends_with(const char *name, const char *suffix);

/* Matches argv[*i] against a long option (--name or --name=value) and/or a
 * short one (-c, -cVALUE).  For options that take a value, *val receives it
 * (taken from the next argument when not attached).  Returns 1 on a match,
 * 0 otherwise, -1 when the value is missing, -2 when a value is attached to
 * a long option that takes none. */
int cli_match_opt(int argc, char **argv, int *i, const char *lng, char shrt,
                  int takes_value, const char **val);

#endif /* RSW_CLI_UTIL_H */
