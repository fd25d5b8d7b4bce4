/* entropy.h - adaptive binary range coder (carry-less byte output after the
 * LZMA scheme) with two-rate probability estimates.  Nothing image-specific.
 * The decoder never reads past its buffer: missing bytes read as 0, and the
 * caller learns from rc_dec_overrun() that the data ran out. */
#ifndef SRSW_ENTROPY_H
#define SRSW_ENTROPY_H

#include <stddef.h>
#include <stdint.h>
#include "common.h"

/* P(bit = 0) in 1/65536, as the mean of a fast and a slow estimate.
 * state picks their adaptation rates (rc_mul): version 1 keeps 1/8 and
 * 1/64 (state RC_STATE_V1, which never changes); from version 2 a context
 * starts at state 0 and counts its decisions, so that a fresh context
 * learns as a running average (rate 1/2, 1/4, ... of the decisions seen)
 * until the rates reach 1/16 and 1/256.  Rarely used contexts thus reach
 * good estimates in a few decisions, and busy ones settle slowly.
 * Version 2's estimates move towards RC_P_MIN or RC_P_MAX (not 0 or
 * 65535) by a floor shift of the signed difference, which never passes
 * its target: they stay in [RC_P_MIN, RC_P_MAX], and so does their mean,
 * which needs no clamp. */
enum { RC_P_MIN = 8, RC_P_MAX = 65536 - 8 };
typedef struct rc_prob {
    uint16_t fast, slow;
    /* the mean of the two (prob0; clamped in version 1), kept up to date by every change
     * of them: a decision reads it with one load, and the work of forming
     * it is done at the update, off the path from one decision's context
     * to the next decision */
    uint16_t p0;
    uint8_t state;
} rc_prob;

enum { RC_STATE_V2_LAST = 254, RC_STATE_V1 = 255 };

static inline void rc_prob_init(rc_prob *p, size_t n, int version) {
    for (size_t i = 0; i < n; i++) {
        p[i].fast = 32768; p[i].slow = 32768; p[i].p0 = 32768;
        p[i].state = version >= 2 ? 0 : RC_STATE_V1;
    }
}

/* The coder's state (low .. cache_size) and its output.  A hot loop may
 * work on a copy of the state in a local (rc_enc_take copies it back), so
 * that the compiler can keep it in registers: the output goes through
 * `self`, the coder the copy was made from, so the local's address is
 * never taken. */
typedef struct rc_enc {
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    struct rc_enc *self;  /* where the bytes go (this coder, for a copy its original) */
    uint8_t *buf;
    size_t len, cap;
    srsw_mem *mem;
    int failed;           /* allocation failed: output is invalid */
    int skip_first;
} rc_enc;

void rc_enc_init(rc_enc *e, srsw_mem *mem);
/* The state of the copy `from` back into the coder it was made from. */
static inline void rc_enc_take(rc_enc *e, const rc_enc *from) {
    e->low = from->low; e->range = from->range; e->cache = from->cache; e->cache_size = from->cache_size;
}
void rc_put_byte(rc_enc *e, uint8_t b);
/* rc_enc_bit(e, p, bit): below, with the other per-decision functions */
void rc_enc_bypass(rc_enc *e, uint32_t value, int nbits);
/* Flush; the coded bytes are e->buf[0..e->len). */
void rc_enc_finish(rc_enc *e);
void rc_enc_free(rc_enc *e);

/* The input as a cursor and an end (two registers in a decoding loop,
 * not three); buf is kept for rc_dec_pos. */
typedef struct rc_dec {
    const uint8_t *p, *end;
    uint32_t range, code;
    const uint8_t *buf;
    size_t overrun;        /* bytes read past the end */
} rc_dec;

void rc_dec_init(rc_dec *d, const uint8_t *buf, size_t len);

/* The per-decision functions are here, always inline: the band coder
 * calls them tens of millions of times per image, and a call that the
 * compiler left out of line would take the address of the caller's coder
 * state and keep that state in memory for all of the caller's decisions. */
#define RC_INLINE static inline __attribute__((always_inline))
#define RC_TOP (1u << 24)

/* 2^(16 - rate) of each state's fast (low 16 bits) and slow (high 16
 * bits) estimate: for s <= RC_STATE_V2_LAST the rates (shifts) are
 * min(floor(log2(s + 2)), 4 and 8); RC_STATE_V1: 3 and 6. */
extern const uint32_t rc_mul[256];

/* P(0) of version 1's estimates: their mean, clamped (version 1's
 * estimates reach 0 .. 65535). */
RC_INLINE uint32_t prob_mean_v1(uint32_t fast, uint32_t slow) {
    uint32_t q = (fast + slow) >> 1;
    return q < 64 ? 64 : q > 65536 - 64 ? 65536 - 64 : q;
}
RC_INLINE uint32_t prob0(const rc_prob *p) { return p->p0; }

/* Version 1: both estimates move towards 0 or 65535 at rates 1/8, 1/64. */
static inline void prob_update_v1(rc_prob *p, int bit) {
    uint32_t f = p->fast, s = p->slow;
    if (bit) { f -= f >> 3; s -= s >> 6; }
    else { f += (65535u - f) >> 3; s += (65535u - s) >> 6; }
    p->fast = (uint16_t)f;
    p->slow = (uint16_t)s;
    p->p0 = (uint16_t)prob_mean_v1(f, s);
}

/* Both estimates move towards the target of the bit seen, written without
 * branches on the bit (which is as good as random).  The shifts of
 * negative differences are arithmetic (floor), as the format defines
 * them; every compiler the build supports does that for >> on int32_t. */
RC_INLINE void prob_update(rc_prob *p, int bit) {
    int32_t f = p->fast, s = p->slow;
    const uint32_t st = p->state;
    const int32_t target = bit ? RC_P_MIN : RC_P_MAX;
    if (__builtin_expect(st == RC_STATE_V2_LAST, 1)) {
        /* a settled context (most decisions of a large segment): the
         * rates of its state, 1/16 and 1/256, as shifts, and no count */
        f += (target - f) >> 4;
        s += (target - s) >> 8;
    } else if (__builtin_expect(st < RC_STATE_V2_LAST, 1)) {
        /* d >> r as (d * 2^(16 - r)) >> 16 for |d| < 2^16: a
         * multiplication by a table entry is cheaper than a shift by a
         * variable count */
        const int32_t mf = (int32_t)(rc_mul[st] & 0xFFFFu), ms = (int32_t)(rc_mul[st] >> 16);
        f += ((target - f) * mf) >> 16;
        s += ((target - s) * ms) >> 16;
        p->state = (uint8_t)(st + 1);
    } else {
        prob_update_v1(p, bit);
        return;
    }
    p->fast = (uint16_t)f;
    p->slow = (uint16_t)s;
    p->p0 = (uint16_t)((f + s) >> 1);
}

RC_INLINE uint8_t rc_next_byte(rc_dec *d) {
    if (d->p < d->end) return *d->p++;
    d->overrun++;
    return 0;
}

static inline void rc_shift_low(rc_enc *e) {
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        uint8_t temp = e->cache;
        do { rc_put_byte(e->self, (uint8_t)(temp + carry)); temp = 0xFF; } while (--e->cache_size != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

RC_INLINE void rc_enc_bit(rc_enc *e, rc_prob *p, int bit) {
    uint32_t bound = (e->range >> 16) * prob0(p);
    if (!bit) e->range = bound;
    else { e->low += bound; e->range -= bound; }
    prob_update(p, bit);
    while (e->range < RC_TOP) { e->range <<= 8; rc_shift_low(e); }
}

RC_INLINE int rc_dec_bit(rc_dec *d, rc_prob *p) {
    uint32_t bound = (d->range >> 16) * prob0(p);
    int bit = d->code >= bound;
    d->code -= bit ? bound : 0;
    d->range = bit ? d->range - bound : bound;
    prob_update(p, bit);
    /* range >= 2^14 after a decision: at most two bytes */
    while (d->range < RC_TOP) { d->range <<= 8; d->code = (d->code << 8) | rc_next_byte(d); }
    return bit;
}
/* Inline like rc_dec_bit, so that a caller's coder state can stay in
 * registers. */
RC_INLINE uint32_t rc_dec_bypass(rc_dec *d, int nbits) {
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
static inline int rc_dec_overrun(const rc_dec *d) { return d->overrun > 0; }
/* Bytes of the input read so far (never past its end). */
static inline size_t rc_dec_pos(const rc_dec *d) { return (size_t)(d->p - d->buf); }

#endif
