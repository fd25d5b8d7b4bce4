/* signal_cli.h - the signal and curve halves of rswenc and rswdec (WAV and
 * CSV in, .rsw out, and back), and what they share: the layout item that
 * makes a lossless round trip give the same file. */
#ifndef RSW_SIGNAL_CLI_H
#define RSW_SIGNAL_CLI_H

#include <stddef.h>
#include <stdint.h>
#include "signal_io.h"

/* Name of the metadata item holding the input's layout: rswenc writes
 * the short one (small files feel every byte), rswdec reads both. */
#define SIG_LAYOUT_META "rsw.sl"
#define SIG_LAYOUT_META_OLD "rsw.signal-layout"

/* rswenc: is this command line for a signal (a .wav/.csv/.tsv input, or
 * --filter, --closed, --curve)? */
int rswenc_signal_wanted(int argc, char **argv);
int rswenc_signal_main(int argc, char **argv);
/* rswdec: the input file's bytes say it is a signal or curve file. */
int rswdec_signal_main(int argc, char **argv, const uint8_t *data, size_t size);

/* The layout of s (everything but the samples) as one blob (malloc'd),
 * and back: *out gets the layout with channels x length zero samples. */
int sig_layout_pack(const io_signal *s, uint8_t **blob, size_t *size, char *err, size_t errlen);
int sig_layout_unpack(const uint8_t *blob, size_t size, io_signal *out, char *err, size_t errlen);

#endif
