/* entropy.c - the binary range coder.  Normative for the decoder side. */
#include "entropy.h"


void rc_enc_init(rc_enc *e, srsw_mem *mem) {
    memset(e, 0, sizeof *e);
    e->range = 0xFFFFFFFFu;
    e->cache_size = 1;
    e->skip_first = 1;
    e->mem = mem;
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
    d->buf = buf; d->len = len;
    d->range = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++) d->code = (d->code << 8) | rc_next_byte(d);
}

uint32_t rc_dec_bypass(rc_dec *d, int nbits) {
    uint32_t v = 0;
    while (nbits-- > 0) {
        d->range >>= 1;
        int bit = d->code >= d->range;
        if (bit) d->code -= d->range;
        v = (v << 1) | (uint32_t)bit;
        while (d->range < RC_TOP) { d->range <<= 8; d->code = (d->code << 8) | rc_next_byte(d); }
    }
    return v;
}
