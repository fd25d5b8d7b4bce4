/*
 * signal_io_int.h - what signal_io.c, wav_io.c and csv_io.c share; not for
 * the tools.
 */
#ifndef RSW_SIGNAL_IO_INT_H
#define RSW_SIGNAL_IO_INT_H

#include "signal_io.h"

/* "name: MESSAGE" into err. */
void io_sig_err(char *err, size_t errlen, const char *name, const char *fmt,
                ...) __attribute__((format(printf, 4, 5)));

#endif /* RSW_SIGNAL_IO_INT_H */
