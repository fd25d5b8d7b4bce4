/* entropy.h - adaptive binary range coder (carry-less byte output after the
 * LZMA scheme) with two-rate probability estimates.  Nothing image-specific.
 * The decoder never reads past its buffer: missing bytes read as 0, and the
 * caller learns from rc_dec_overrun() that the data ran out. */
#ifndef SRSW_ENTROPY_H
#define SRSW_ENTROPY_H

#include <stddef.h>
#include <stdint.h>
#include "common.h"

/* P(bit = 0) in 1/65536, as the mean of a fast and a slow estimate. */
typedef struct rc_prob { uint16_t fast, slow; } rc_prob;
#define RC_PROB_INIT {32768, 32768}

static inline void rc_prob_init(rc_prob *p, size_t n) {
    for (size_t i = 0; i < n; i++) { p[i].fast = 32768; p[i].slow = 32768; }
}

typedef struct rc_enc {
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    uint8_t *buf;
    size_t len, cap;
    srsw_mem *mem;
    int failed;           /* allocation failed: output is invalid */
    int skip_first;
} rc_enc;

void rc_enc_init(rc_enc *e, srsw_mem *mem);
void rc_enc_bit(rc_enc *e, rc_prob *p, int bit);
void rc_enc_bypass(rc_enc *e, uint32_t value, int nbits);
/* Flush; the coded bytes are e->buf[0..e->len). */
void rc_enc_finish(rc_enc *e);
void rc_enc_free(rc_enc *e);

typedef struct rc_dec {
    const uint8_t *buf;
    size_t len, pos;
    uint32_t range, code;
    size_t overrun;        /* bytes read past the end */
} rc_dec;

void rc_dec_init(rc_dec *d, const uint8_t *buf, size_t len);
int rc_dec_bit(rc_dec *d, rc_prob *p);
uint32_t rc_dec_bypass(rc_dec *d, int nbits);
static inline int rc_dec_overrun(const rc_dec *d) { return d->overrun > 0; }

#endif
