/*
 * signal_io.h - reading and writing 1-D signals (audio, time series,
 * curves) for the rsw tools: WAV (wav_io.c) and CSV (csv_io.c), with the
 * shared part in signal_io.c.
 *
 * A signal is `channels` integer sequences of `length` samples each, stored
 * planar: channel c is ch[c].samples[0..length-1].  Every channel has a
 * grid: its real value is sample * 10^-decimals (CSV), or the sample is a
 * raw PCM integer (WAV: decimals 0, pcm_bits 8/16/24/32; 8-bit WAV samples
 * are unsigned 0..255, the others signed).  What the file carried besides
 * the samples is kept so that writing it back gives the same bytes.
 *
 * WAV (RIFF/WAVE), read:
 *   WAVE_FORMAT_PCM and WAVE_FORMAT_EXTENSIBLE with the PCM subformat,
 *   8/16/24/32 bits, 1..64 channels, block align = channels * bits / 8.
 *   Samples are the container's integers (EXTENSIBLE valid bits below the
 *   container depth are not shifted out; they stay in fmt_extra).
 *   Refused with a message: float (tag 3 or the float subformat: the
 *   samples are not integers), compressed and other tags, zero or too many
 *   channels, other depths, a data chunk before the fmt chunk, a second
 *   fmt or data chunk, truncated headers and chunks (other than data), a
 *   data size that is not whole frames, a RIFF size below 4, RF64.
 *   Streamed WAVs: a data chunk whose size is 0xFFFFFFFF or runs past the
 *   end of the file is clamped to the bytes present (whole frames), with a
 *   warning through io_warn: a pipe writer cannot seek back to fix the
 *   size, and refusing would make `arecord | rswenc` useless.  The RIFF size
 *   is not trusted either (clamped with a warning when past the end); bytes
 *   after the RIFF form are kept verbatim (wav.trailer).
 *   Every chunk is kept in file order (wav.chunks): "fmt " and "data" as
 *   placeholders, the others (LIST, fact, cue, ...) with their bytes.
 * WAV, write: the chunks in wav.chunks' order (fmt then data when empty),
 *   odd chunks padded, the fmt chunk from the wav fields and fmt_extra.  A
 *   canonical file (sizes right, pads present) reads back to the same
 *   bytes.  The samples must fit their pcm_bits (checked).
 *
 * CSV, read: optional '#' comment lines (only before the header), a header
 * row naming the columns, then data rows with as many fields as the header.
 *   Separator: the first of ',' ';' TAB found in the header (',' for one
 *   column).  Line ends: LF or CRLF, the same for every line; a final line
 *   end may be missing; a UTF-8 BOM is kept.  Fields may be quoted
 *   ("a,b" with "" for a quote, no line breaks inside), and are kept
 *   verbatim, quotes included.
 *   A column is numeric when at least one of its cells is a number
 *   [+-](0|[1-9][0-9]*)[.[0-9]+] of at most 18 decimals and 64 bits; then
 *   every cell of it must be one: an empty cell, "NaN", "1e5", "007", ".5"
 *   is an error naming the line and column.  Other columns (dates, labels,
 *   zero-padded codes) are text, kept verbatim.  Numeric columns are the
 *   channels, in file order; the column's grid is its largest number of
 *   decimals (e.g. "316.1" -> decimals 1, sample 3161).  The first
 *   non-comment line is the header; if all its fields are numbers the file
 *   has no header, which is an error.
 *   How each column prints its numbers (io_csv_numfmt) is recorded so that
 *   writing gives the same text: FIXED (every cell has `decimals` digits),
 *   TRIMMED (trailing fraction zeros dropped but at least min_decimals
 *   kept: Python's "317.0", "316.15"), or PER_CELL (anything else, incl.
 *   "-0.0" and mixed '+' signs: one byte per cell).
 * Curves (io_read_curve_*): a CSV with numeric columns named x, y and
 *   optionally z (ASCII case-insensitive) and an optional integer column
 *   `contour` numbering closed contours in runs base, base+1, ...  Channels
 *   become x, y, [z], then other numeric columns in file order; the contour
 *   column becomes contour_start[] (row index of each contour's first
 *   point; contour_start[0] = 0) and is written back from it.
 *
 * Functions that can fail return 0 or -1 with a message (prefixed by the
 * name given) in err[0..errlen-1].  Readers initialise *out and leave it
 * empty on failure; writers write nothing (no file, no temporary) when
 * they fail.
 */
#ifndef RSW_SIGNAL_IO_H
#define RSW_SIGNAL_IO_H

#include <stddef.h>
#include <stdint.h>

#define IO_SIG_MAX_CHANNELS 64u
#define IO_SIG_MAX_LENGTH 0xFFFFFFFFu /* samples per channel */
#define IO_CSV_MAX_COLUMNS 1024u      /* numeric and text together */
#define IO_CSV_MAX_DECIMALS 18        /* 10^18 < 2^63 */
#define IO_WAV_MAX_CHUNKS 1024u

/* The file format a signal was read from / is written as. */
enum { IO_SIG_NONE = 0, IO_SIG_WAV = 1, IO_SIG_CSV = 2 };

/* ---- CSV number formats -------------------------------------------------- */

enum { IO_CSV_FIXED = 0, IO_CSV_TRIMMED = 1, IO_CSV_PER_CELL = 2 };
/* A PER_CELL byte: the cell's decimals (<= the channel's) and flags. */
#define IO_CSV_CELL_DECIMALS 0x1fu
#define IO_CSV_CELL_PLUS 0x20u    /* written with a '+' */
#define IO_CSV_CELL_NEGZERO 0x40u /* zero written with a '-' ("-0.0") */

typedef struct io_csv_numfmt {
    uint8_t style;        /* IO_CSV_* */
    uint8_t min_decimals; /* TRIMMED: decimals kept at least */
    uint8_t plus;         /* FIXED/TRIMMED: values >= 0 get a '+' */
    uint8_t *cell;        /* PER_CELL: `length` bytes; else NULL */
} io_csv_numfmt;

/* ---- a signal ------------------------------------------------------------ */

typedef struct io_sig_channel {
    int64_t *samples;      /* `length` samples (non-NULL once allocated) */
    uint32_t decimals;     /* grid: value = sample * 10^-decimals */
    uint32_t pcm_bits;     /* WAV: 8, 16, 24, 32; 0 for CSV */
    uint32_t pcm_unsigned; /* 8-bit WAV: samples are 0..255 */
    io_csv_numfmt fmt;     /* CSV: how the numbers print */
} io_sig_channel;

/* CSV column roles besides a channel index (>= 0). */
enum { IO_CSV_TEXT = -1, IO_CSV_CONTOUR = -2 };

typedef struct io_csv_column {
    char *name;      /* the header field, verbatim (quotes included) */
    int32_t channel; /* >= 0: a numeric column; IO_CSV_TEXT, IO_CSV_CONTOUR */
    char *text;      /* TEXT: the cells, each NUL-terminated, back to back */
    size_t *offset;  /* TEXT: row r's cell is text + offset[r] */
} io_csv_column;

/* A CSV file's layout; present when column_count > 0. */
typedef struct io_csv_info {
    char separator;        /* ',', ';' or '\t' */
    uint8_t crlf;          /* lines end in CR LF (else LF) */
    uint8_t final_newline; /* the last line ends with a line end */
    uint8_t bom;           /* the file starts with a UTF-8 BOM */
    char **comments;       /* the '#' lines before the header, verbatim
                              (without line end) */
    size_t comment_count;
    io_csv_column *columns; /* in file order */
    uint32_t column_count;
} io_csv_info;

/* A RIFF chunk kept for writing back. */
typedef struct io_wav_chunk {
    char id[4];
    uint32_t size;
    uint8_t *data; /* NULL for the "fmt " and "data" placeholders */
} io_wav_chunk;

/* WAV format fields; present when format_tag != 0.  Channels and bits
 * come from the signal (block align = channels * bits / 8). */
typedef struct io_wav_info {
    uint16_t format_tag;     /* 1 (PCM) or 0xFFFE (EXTENSIBLE) */
    uint32_t sample_rate;
    uint32_t byte_rate;      /* as read (written back even if odd) */
    uint8_t *fmt_extra;      /* fmt bytes after the first 16 (cbSize,
                                EXTENSIBLE fields, ...), verbatim */
    uint32_t fmt_extra_size;
    io_wav_chunk *chunks;    /* every chunk in file order */
    size_t chunk_count;
    uint8_t *trailer;        /* bytes after the RIFF form */
    size_t trailer_size;
} io_wav_info;

typedef struct io_signal {
    uint32_t channels; /* 1..IO_SIG_MAX_CHANNELS */
    uint32_t length;   /* samples per channel */
    io_sig_channel ch[IO_SIG_MAX_CHANNELS];
    int format;        /* IO_SIG_* it was read from */
    io_wav_info wav;
    io_csv_info csv;
    /* curves (io_read_curve_*); contour_count 0: not a curve */
    uint32_t curve_dims;      /* 2 (x, y) or 3 (x, y, z): channels 0.. */
    uint32_t contour_count;   /* >= 1 for a curve */
    uint32_t *contour_start;  /* contour_count row indices, [0] = 0 */
    int64_t contour_base;     /* the first contour's number in the file */
    /* values on a coarser grid than their decimals say (every value of
     * channel c is step * k + step_offset[c]): rswenc codes k, and the
     * layout item carries step and offsets; step 0 or 1: none */
    uint32_t step;
    uint32_t step_offset[IO_SIG_MAX_CHANNELS];
} io_signal;

void io_signal_init(io_signal *s);
/* Free everything and re-initialise (safe on an initialised signal). */
void io_signal_free(io_signal *s);

/* channels x length zeroed samples (sizes checked before allocating);
 * s must be empty. */
int io_signal_alloc(io_signal *s, uint32_t channels, uint32_t length,
                    const char *name, char *err, size_t errlen);

/* Keep only the rows (samples, cell formats, text cells) with keep[i] != 0,
 * in order; contours keep their starts (every contour must keep a row). */
void io_signal_keep_rows(io_signal *s, const uint8_t *keep);

/* Canonical WAV fields for a new file: PCM, the rate, byte rate =
 * rate * channels * bits / 8, no extra chunks. */
int io_wav_info_init(io_wav_info *w, uint32_t sample_rate, uint32_t channels,
                     uint32_t bits);

/* ---- reading: `name` is used in messages only ---------------------------- */

int io_read_wav_mem(const uint8_t *data, size_t size, const char *name,
                    io_signal *out, char *err, size_t errlen);
int io_read_csv_mem(const uint8_t *data, size_t size, const char *name,
                    io_signal *out, char *err, size_t errlen);
int io_read_curve_mem(const uint8_t *data, size_t size, const char *name,
                      io_signal *out, char *err, size_t errlen);

/* A path ("-" = stdin): WAV when it starts with "RIFF" (or "RF64", to
 * refuse it clearly), else CSV. */
int io_read_signal_path(const char *path, io_signal *out, char *err,
                        size_t errlen);
int io_read_curve_path(const char *path, io_signal *out, char *err,
                       size_t errlen);

/* ---- writing ---------------------------------------------------------------- */

/* Into a new malloc'd buffer.  WAV needs the wav fields (io_wav_info_init
 * for a signal not read from a WAV); CSV uses the csv layout when present,
 * else a header ch1,ch2,... (x,y[,z][,contour] for a curve), ',' and LF. */
int io_encode_wav(const io_signal *s, const char *name, uint8_t **out,
                  size_t *out_size, char *err, size_t errlen);
int io_encode_csv(const io_signal *s, const char *name, uint8_t **out,
                  size_t *out_size, char *err, size_t errlen);

/* The format for an output path: .wav -> WAV, .csv/.tsv/.txt -> CSV (ASCII
 * case-insensitive); "-" and other names: the format s was read from (CSV
 * for a new signal). */
int io_signal_format_for_path(const char *path, const io_signal *s);

/* Encode and write atomically (cli_write_file_atomic, "-" = stdout). */
int io_write_signal(const char *path, const io_signal *s, char *err,
                    size_t errlen);

#endif /* RSW_SIGNAL_IO_H */
