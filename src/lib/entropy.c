/* entropy.c - the binary range coder.  Normative for the decoder side. */
#include "entropy.h"


/* prob_update shifts negative differences of version 2's estimates and
 * relies on >> being arithmetic (floor) for int32_t, as the format's
 * definition is. */
_Static_assert((-3 >> 1) == -2, "right shifts of negative int32_t must be arithmetic");

/* 2^(16 - rate) of each state's fast (bits 0-15) and slow (bits 16-31)
 * estimate (entropy.h): states 0 .. 254 have k = floor(log2(state + 2)),
 * rate min(k, 4) (fast) and min(k, 8) (slow); state 255 (RC_STATE_V1) has
 * version 1's 3 and 6 (prob_update_v1 shifts by them directly).  One
 * table, so that an update loads one entry. */
const uint32_t rc_mul[256] = {
    0x80008000, 0x80008000, 0x40004000, 0x40004000, 0x40004000, 0x40004000, 0x20002000, 0x20002000,
    0x20002000, 0x20002000, 0x20002000, 0x20002000, 0x20002000, 0x20002000, 0x10001000, 0x10001000,
    0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000,
    0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x10001000, 0x08001000, 0x08001000,
    0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000,
    0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000,
    0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000,
    0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x08001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000,
    0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x04001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000,
    0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x02001000, 0x01001000, 0x04002000,
};


void rc_enc_init(rc_enc *e, srsw_mem *mem) {
    memset(e, 0, sizeof *e);
    e->range = 0xFFFFFFFFu;
    e->cache_size = 1;
    e->skip_first = 1;
    e->mem = mem;
    e->self = e;
}

void rc_put_byte(rc_enc *e, uint8_t b) {
    if (e->failed) return;
    /* The first byte of the scheme is always 0: it is not stored. */
    if (e->skip_first) { e->skip_first = 0; return; }
    if (e->len == e->cap) {
        size_t cap = e->cap ? e->cap * 2 : 4096;
        uint8_t *nb = mem_alloc(e->mem, cap);
        if (!nb) { e->failed = 1; return; }
        if (e->len) memcpy(nb, e->buf, e->len);
        mem_free(e->mem, e->buf);
        e->buf = nb; e->cap = cap;
    }
    e->buf[e->len++] = b;
}

void rc_enc_bypass(rc_enc *e, uint32_t value, int nbits) {
    while (nbits-- > 0) {
        int bit = (value >> nbits) & 1;
        e->range >>= 1;
        if (bit) e->low += e->range;
        while (e->range < RC_TOP) { e->range <<= 8; rc_shift_low(e); }
    }
}

void rc_enc_finish(rc_enc *e) {
    for (int i = 0; i < 5; i++) rc_shift_low(e);
}

void rc_enc_free(rc_enc *e) { mem_free(e->mem, e->buf); e->buf = NULL; e->len = e->cap = 0; }

void rc_dec_init(rc_dec *d, const uint8_t *buf, size_t len) {
    memset(d, 0, sizeof *d);
    d->buf = d->p = d->end = buf;
    if (buf) d->end = buf + len;
    d->range = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++) d->code = (d->code << 8) | rc_next_byte(d);
}
