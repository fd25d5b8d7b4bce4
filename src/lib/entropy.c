/* entropy.c - the binary range coder.  Normative for the decoder side. */
#include "entropy.h"

#define RC_TOP (1u << 24)
#define RATE_FAST 3
#define RATE_SLOW 6

static inline uint32_t prob0(const rc_prob *p) {
    uint32_t q = ((uint32_t)p->fast + p->slow) >> 1;
    return q < 64 ? 64 : q > 65536 - 64 ? 65536 - 64 : q;
}

static inline void prob_update(rc_prob *p, int bit) {
    if (bit) {
        p->fast = (uint16_t)(p->fast - (p->fast >> RATE_FAST));
        p->slow = (uint16_t)(p->slow - (p->slow >> RATE_SLOW));
    } else {
        p->fast = (uint16_t)(p->fast + ((65535u - p->fast) >> RATE_FAST));
        p->slow = (uint16_t)(p->slow + ((65535u - p->slow) >> RATE_SLOW));
    }
}

void rc_enc_init(rc_enc *e, srsw_mem *mem) {
    memset(e, 0, sizeof *e);
    e->range = 0xFFFFFFFFu;
    e->cache_size = 1;
    e->skip_first = 1;
    e->mem = mem;
}

static void put_byte(rc_enc *e, uint8_t b) {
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

static void shift_low(rc_enc *e) {
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        uint8_t temp = e->cache;
        do { put_byte(e, (uint8_t)(temp + carry)); temp = 0xFF; } while (--e->cache_size != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

void rc_enc_bit(rc_enc *e, rc_prob *p, int bit) {
    uint32_t bound = (e->range >> 16) * prob0(p);
    if (!bit) e->range = bound;
    else { e->low += bound; e->range -= bound; }
    prob_update(p, bit);
    while (e->range < RC_TOP) { e->range <<= 8; shift_low(e); }
}

void rc_enc_bypass(rc_enc *e, uint32_t value, int nbits) {
    while (nbits-- > 0) {
        int bit = (value >> nbits) & 1;
        e->range >>= 1;
        if (bit) e->low += e->range;
        while (e->range < RC_TOP) { e->range <<= 8; shift_low(e); }
    }
}

void rc_enc_finish(rc_enc *e) {
    for (int i = 0; i < 5; i++) shift_low(e);
}

void rc_enc_free(rc_enc *e) { mem_free(e->mem, e->buf); e->buf = NULL; e->len = e->cap = 0; }

static inline uint8_t next_byte(rc_dec *d) {
    if (d->pos < d->len) return d->buf[d->pos++];
    d->overrun++;
    return 0;
}

void rc_dec_init(rc_dec *d, const uint8_t *buf, size_t len) {
    memset(d, 0, sizeof *d);
    d->buf = buf; d->len = len;
    d->range = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++) d->code = (d->code << 8) | next_byte(d);
}

int rc_dec_bit(rc_dec *d, rc_prob *p) {
    uint32_t bound = (d->range >> 16) * prob0(p);
    int bit;
    if (d->code < bound) { d->range = bound; bit = 0; }
    else { d->code -= bound; d->range -= bound; bit = 1; }
    prob_update(p, bit);
    while (d->range < RC_TOP) { d->range <<= 8; d->code = (d->code << 8) | next_byte(d); }
    return bit;
}

uint32_t rc_dec_bypass(rc_dec *d, int nbits) {
    uint32_t v = 0;
    while (nbits-- > 0) {
        d->range >>= 1;
        int bit = d->code >= d->range;
        if (bit) d->code -= d->range;
        v = (v << 1) | (uint32_t)bit;
        while (d->range < RC_TOP) { d->range <<= 8; d->code = (d->code << 8) | next_byte(d); }
    }
    return v;
}
