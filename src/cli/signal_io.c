/* signal_io.c - io_signal, and reading and writing dispatched to wav_io.c
 * and csv_io.c; see signal_io.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "signal_io_int.h"

void io_sig_err(char *err, size_t errlen, const char *name, const char *fmt,
                ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cli_set_err(err, errlen, "%s: %s", name, msg);
}

void io_signal_init(io_signal *s)
{
    memset(s, 0, sizeof *s);
}

static void free_wav(io_wav_info *w)
{
    size_t i;
    for (i = 0; i < w->chunk_count; i++)
        free(w->chunks[i].data);
    free(w->chunks);
    free(w->fmt_extra);
    free(w->trailer);
}

static void free_csv(io_csv_info *c)
{
    size_t i;
    for (i = 0; i < c->comment_count; i++)
        free(c->comments[i]);
    free(c->comments);
    for (i = 0; i < c->column_count; i++) {
        free(c->columns[i].name);
        free(c->columns[i].text);
        free(c->columns[i].offset);
    }
    free(c->columns);
}

void io_signal_free(io_signal *s)
{
    uint32_t c;
    if (!s)
        return;
    /* every slot, not only `channels`: a reader may fail half-way */
    for (c = 0; c < IO_SIG_MAX_CHANNELS; c++) {
        free(s->ch[c].samples);
        free(s->ch[c].fmt.cell);
    }
    free_wav(&s->wav);
    free_csv(&s->csv);
    free(s->contour_start);
    io_signal_init(s);
}

int io_signal_alloc(io_signal *s, uint32_t channels, uint32_t length,
                    const char *name, char *err, size_t errlen)
{
    size_t bytes;
    uint32_t c;
    if (channels < 1 || channels > IO_SIG_MAX_CHANNELS) {
        cli_set_err(err, errlen, "%s: %u channels (1..%u supported)", name,
                    channels, IO_SIG_MAX_CHANNELS);
        return -1;
    }
    /* checked before any allocation: 64 x (2^32 - 1) samples overflow a
     * 32-bit size_t, and must not wrap into a small buffer */
    if ((uint64_t)length > SIZE_MAX / sizeof(int64_t) / channels) {
        cli_set_err(err, errlen, "%s: %u channels of %u samples do not fit "
                    "in memory", name, channels, length);
        return -1;
    }
    bytes = (size_t)length * sizeof(int64_t);
    for (c = 0; c < channels; c++) {
        s->ch[c].samples = calloc(1, bytes ? bytes : 1);
        if (!s->ch[c].samples) {
            cli_set_err(err, errlen, "%s: out of memory for %u channels of "
                        "%u samples (%zu bytes each)", name, channels, length,
                        bytes);
            return -1; /* the caller's io_signal_free releases the rest */
        }
    }
    s->channels = channels;
    s->length = length;
    return 0;
}

/* ---- paths ---------------------------------------------------------------- */

void io_signal_keep_rows(io_signal *s, const uint8_t *keep)
{
    uint32_t c, i, k, m = 0, kc = 0;
    for (i = 0; i < s->length; i++) {
        if (!keep[i])
            continue;
        for (c = 0; c < s->channels; c++) {
            s->ch[c].samples[m] = s->ch[c].samples[i];
            if (s->ch[c].fmt.cell)
                s->ch[c].fmt.cell[m] = s->ch[c].fmt.cell[i];
        }
        for (k = 0; k < s->csv.column_count; k++)
            if (s->csv.columns[k].offset)
                s->csv.columns[k].offset[m] = s->csv.columns[k].offset[i];
        m++;
    }
    /* a contour starts at its first kept row (every contour keeps one) */
    for (k = 0, m = 0, i = 0; k < s->contour_count; k++) {
        uint32_t end = k + 1 < s->contour_count ? s->contour_start[k + 1]
                                                : s->length;
        s->contour_start[kc++] = m;
        for (; i < end; i++)
            m += keep[i] != 0;
    }
    s->length = m;
}

static int is_wav(const uint8_t *data, size_t size)
{
    return size >= 4 && (memcmp(data, "RIFF", 4) == 0 ||
                         memcmp(data, "RF64", 4) == 0);
}

int io_read_signal_path(const char *path, io_signal *out, char *err,
                        size_t errlen)
{
    uint8_t *data;
    size_t size;
    const char *name = cli_input_name(path);
    int r;
    io_signal_init(out);
    if (cli_read_file(path, SIZE_MAX, &data, &size, err, errlen))
        return -1;
    r = is_wav(data, size)
            ? io_read_wav_mem(data, size, name, out, err, errlen)
            : io_read_csv_mem(data, size, name, out, err, errlen);
    free(data);
    return r;
}

int io_read_curve_path(const char *path, io_signal *out, char *err,
                       size_t errlen)
{
    uint8_t *data;
    size_t size;
    int r;
    io_signal_init(out);
    if (cli_read_file(path, SIZE_MAX, &data, &size, err, errlen))
        return -1;
    r = io_read_curve_mem(data, size, cli_input_name(path), out, err, errlen);
    free(data);
    return r;
}

int io_signal_format_for_path(const char *path, const io_signal *s)
{
    if (cli_ends_with(path, ".wav"))
        return IO_SIG_WAV;
    if (cli_ends_with(path, ".csv") || cli_ends_with(path, ".tsv") ||
        cli_ends_with(path, ".txt"))
        return IO_SIG_CSV;
    return s->format == IO_SIG_WAV ? IO_SIG_WAV : IO_SIG_CSV;
}

int io_write_signal(const char *path, const io_signal *s, char *err,
                    size_t errlen)
{
    uint8_t *buf = NULL;
    size_t size = 0;
    const char *name = strcmp(path, "-") == 0 ? "standard output" : path;
    int r = io_signal_format_for_path(path, s) == IO_SIG_WAV
                ? io_encode_wav(s, name, &buf, &size, err, errlen)
                : io_encode_csv(s, name, &buf, &size, err, errlen);
    if (r == 0)
        r = cli_write_file_atomic(path, buf, size, err, errlen);
    free(buf);
    return r;
}
