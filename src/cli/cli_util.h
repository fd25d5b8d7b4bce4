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

/* snprintf into err (nothing when err is NULL or errlen 0). */
void cli_set_err(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Strict integer parsing: optional sign, decimal digits only, nothing else
 * (no spaces, no trailing characters), within [min, max]. */
int cli_parse_long(const char *s, long min, long max, long *out);

/* Parse exactly `count` comma-separated unsigned integers (each 0..max),
 * e.g. "10,20,30,40". */
int cli_parse_u32_list(const char *s, uint32_t *vals, int count, uint32_t max);

/* ---- command line ------------------------------------------------------ */

/* One option of a tool.  The same table drives getopt_long and --help, so
 * the help lists every option there is. */
typedef struct cli_option {
    const char *name;  /* long name, without "--" */
    char shrt;         /* short letter, 0 for none */
    const char *arg;   /* value placeholder shown in --help; NULL: no value */
    const char *help;  /* description; '\n' starts a continuation line */
} cli_option;

/* Option callback: opt is the index in the table, or CLI_OPERAND for an
 * operand (val = the operand).  Returns 0 to go on; anything else stops the
 * parse, and cli_parse_args returns it. */
#define CLI_OPERAND (-1)
typedef int (*cli_option_fn)(void *user, int opt, const char *val);

/* Parse argv in order (GNU style: options and operands mixed, "--" ends the
 * options, "-" is an operand, --name=value and -cVALUE forms).  Unknown
 * options, missing values and values given to options that take none print
 * a usage error naming the option and give 1. */
int cli_parse_args(int argc, char **argv, const char *prog,
                   const cli_option *opts, size_t n, cli_option_fn fn,
                   void *user);

/* The option list of --help, from the table. */
void cli_print_options(FILE *f, const cli_option *opts, size_t n);

/* "prog: <message>" and "Try 'prog --help'..." on stderr; returns 1. */
int cli_usage_error(const char *prog, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* The --cpu option of both tools (an entry of their option tables), and
 * its value: "auto" is SRSW_CPU_AUTO, "c" SRSW_CPU_C; anything else is a
 * usage error (returns 1, message printed). */
#define CLI_CPU_OPTION                                                      \
    {"cpu", 0, "c|auto",                                                    \
     "kernels to run: 'auto' (default) the fastest this\n"                  \
     "processor has, 'c' the portable C reference; the\n"                   \
     "output is the same"}
int cli_parse_cpu(const char *prog, const char *v, int *cpu);

/* "prog: kernels: NAME" on stderr, for -v: the kernel set `cpu` ran. */
void cli_report_kernels(const char *prog, int cpu);

/* Flush standard output; on a write error (a full disk, /dev/full, a closed
 * pipe) print "prog: cannot write to standard output: ..." and return -1. */
int cli_finish_stdout(const char *prog);

/* ---- output files -------------------------------------------------------
 *
 * Output files are replaced atomically: a temporary file in the target's
 * directory is written, fsync'ed and renamed over the target, so the target
 * either keeps its old contents or gets the whole new ones.  What is
 * replaced, and how:
 *   - a missing file is created with mode 0666 & ~umask;
 *   - an existing regular file keeps its mode (permission bits) and, when
 *     running as root, its owner and group; it must be writable by us;
 *   - a symbolic link is kept: the regular file it points to is replaced
 *     (in that file's directory), a device or FIFO it points to written
 *     into; a link to a missing file or to anything else is refused;
 *   - a regular file with more than one hard link is refused (renaming over
 *     it would split it from its other names);
 *   - a character device (/dev/null) or a FIFO is written into directly:
 *     opened O_WRONLY, without a temporary file, rename, chmod or chown
 *     (what was written before a failure stays written there);
 *   - directories, block devices and sockets are refused;
 *   - a file that is one of this run's inputs (same device and inode, as
 *     recorded by cli_read_file / cli_reader_open) is refused.
 * The temporary file is removed on any failure, and on SIGINT, SIGTERM and
 * SIGHUP while it exists (the signal is then re-raised).  Path "-" writes to
 * standard output. */

/* Is path acceptable as an output by the rules above?  (Checked again when
 * writing; call it early to fail before doing the work.) */
int cli_check_output(const char *path, char *err, size_t errlen);

typedef struct cli_outfile {
    const char *path; /* as given, for messages */
    char *target;   /* the file to replace (symbolic links resolved) */
    char *tmp;      /* the temporary file */
    int fd;         /* -1 when closed */
    int to_stdout;
    int direct;     /* a device or FIFO, written into (no temporary file) */
} cli_outfile;

/* Create the temporary file for path (registered for removal on a signal),
 * or open the device or FIFO path names. */
int cli_out_open(cli_outfile *o, const char *path, char *err, size_t errlen);
int cli_out_write(cli_outfile *o, const void *data, size_t size, char *err,
                  size_t errlen);
/* fsync, close and rename over the target; on failure the temp is gone.
 * A device or FIFO is just closed. */
int cli_out_commit(cli_outfile *o, char *err, size_t errlen);
/* Remove the temporary file (safe after a failed or completed commit). */
void cli_out_abort(cli_outfile *o);

/* The whole buffer through cli_out_open/write/commit. */
int cli_write_file_atomic(const char *path, const void *data, size_t size,
                          char *err, size_t errlen);

/* ---- input files ------------------------------------------------------- */

/* Piecewise reading of a file or standard input ("-"). */
typedef struct cli_reader { FILE *f; int is_stdin; const char *name; } cli_reader;
int cli_reader_open(cli_reader *r, const char *path, char *err, size_t errlen);
/* Bytes read, at most n but from a pipe maybe fewer (0 at the end), or
 * (size_t)-1 on a read error. */
size_t cli_reader_read(cli_reader *r, uint8_t *buf, size_t n, char *err, size_t errlen);
void cli_reader_close(cli_reader *r);

/* Read a whole file ("-" = stdin) into a new malloc'd buffer (*data, *size;
 * *data is non-NULL even when the file is empty).  At most max_bytes are
 * read (SIZE_MAX: no limit). */
int cli_read_file(const char *path, size_t max_bytes, uint8_t **data,
                  size_t *size, char *err, size_t errlen);

/* "standard input" for "-", else path: the name used in messages. */
const char *cli_input_name(const char *path);

/* ---- misc -------------------------------------------------------------- */

/* Seconds on a monotonic clock. */
double cli_now(void);

/* PSNR in dB over all samples of two images of the same size, channels and
 * bit depth, with peak value `peak` (0: 2^bit_depth - 1), and the maximum
 * absolute sample error.  *psnr is INFINITY for identical images.  Returns
 * -1 if the images do not match in shape. */
int cli_psnr(const srsw_image *a, const srsw_image *b, uint32_t peak,
             double *psnr, uint32_t *max_abs_error);

/* Does name end with suffix (ASCII case-insensitive)? */
int cli_ends_with(const char *name, const char *suffix);

/* The --version line: "TOOL X.Y.Z (library A.B.C, FORMAT_TEXT N)". */
void cli_print_version(const char *tool, const char *format_text);

#endif /* RSW_CLI_UTIL_H */
