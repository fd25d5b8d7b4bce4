/* fuzz_common.h - helpers shared by the fuzz harnesses (header only, so that
 * each fuzz/fuzz_*.c still builds alone with the library sources, as the
 * Makefile's `fuzz` target and tests/fuzz_regressions.sh do).
 *
 * FUZZ_CHECK(cond) aborts with a message: the harnesses use it for the
 * properties they assert, so that libFuzzer (and the regression driver)
 * report a crash. */
#ifndef RSW_FUZZ_COMMON_H
#define RSW_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include "srsw.h"

#define FUZZ_CHECK(cond)                                                       \
    do {                                                                       \
        if (!(cond)) {                                                         \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__,   \
                    #cond);                                                    \
            abort();                                                           \
        }                                                                      \
    } while (0)

/* Per-sample loops of the harnesses carry no coverage worth having; the
 * comparison callbacks would dominate the run time. */
#if defined(__clang__)
#define FUZZ_NO_COVERAGE __attribute__((no_sanitize("coverage")))
#else
#define FUZZ_NO_COVERAGE
#endif

/* xorshift32: a tiny deterministic PRNG driven by the input. */
typedef struct fuzz_rng { uint32_t s; } fuzz_rng;
static inline void fuzz_rng_seed(fuzz_rng *r, uint32_t seed) { r->s = seed ? seed : 0x9E3779B9u; }
static inline uint32_t fuzz_rng_next(fuzz_rng *r) {
    uint32_t x = r->s;
    x ^= x << 13; x ^= x >> 17; x ^= x << 5;
    return r->s = x;
}
/* 0..n-1 (n >= 1) */
static inline uint32_t fuzz_rng_below(fuzz_rng *r, uint32_t n) { return n ? fuzz_rng_next(r) % n : 0; }

/* An allocator that caps the bytes live at once and can fail the Nth
 * allocation: it keeps the fuzzer inside its RSS limit whatever sizes a
 * header claims, and drives the library's out-of-memory paths.  Each block
 * carries its size; release checks a canary so that a pointer not from
 * this allocator (or freed twice with a stale header) is caught. */
typedef struct fuzz_alloc_state {
    size_t cap, live, peak;         /* peak: most bytes live at once */
    unsigned long count, fail_at;   /* fail_at 0: never */
    unsigned long failed;
    size_t blocks;
} fuzz_alloc_state;

#define FUZZ_ALLOC_HDR 32
#define FUZZ_ALLOC_MAGIC 0x52535746555A5A31ull

/* The library calls the hooks from its worker threads: the counters are
 * updated atomically. */
static void *fuzz_alloc_fn(void *opaque, size_t size) {
    fuzz_alloc_state *st = opaque;
    unsigned long n = __atomic_add_fetch(&st->count, 1, __ATOMIC_SEQ_CST);
    if (st->fail_at && n == st->fail_at) { __atomic_add_fetch(&st->failed, 1, __ATOMIC_SEQ_CST); return NULL; }
    if (size > st->cap || size > SIZE_MAX - FUZZ_ALLOC_HDR) { __atomic_add_fetch(&st->failed, 1, __ATOMIC_SEQ_CST); return NULL; }
    size_t live = __atomic_add_fetch(&st->live, size, __ATOMIC_SEQ_CST);
    if (live > st->cap) {
        __atomic_sub_fetch(&st->live, size, __ATOMIC_SEQ_CST);
        __atomic_add_fetch(&st->failed, 1, __ATOMIC_SEQ_CST);
        return NULL;
    }
    size_t pk = __atomic_load_n(&st->peak, __ATOMIC_SEQ_CST);
    while (live > pk && !__atomic_compare_exchange_n(&st->peak, &pk, live, 1, __ATOMIC_SEQ_CST, __ATOMIC_SEQ_CST)) {}
    unsigned char *p = malloc(size + FUZZ_ALLOC_HDR);
    if (!p) { __atomic_sub_fetch(&st->live, size, __ATOMIC_SEQ_CST); return NULL; }
    uint64_t magic = FUZZ_ALLOC_MAGIC;
    memcpy(p, &size, sizeof size);
    memcpy(p + 8, &magic, sizeof magic);
    __atomic_add_fetch(&st->blocks, 1, __ATOMIC_SEQ_CST);
    /* not zeroed (the library zeroes what it needs zeroed): a pattern in
       the first bytes makes reliance on malloc'ed zeroes visible */
    memset(p + FUZZ_ALLOC_HDR, 0xBE, size < 4096 ? size : 4096);
    return p + FUZZ_ALLOC_HDR;
}

static void fuzz_release_fn(void *opaque, void *ptr) {
    fuzz_alloc_state *st = opaque;
    if (!ptr) return;
    unsigned char *p = (unsigned char *)ptr - FUZZ_ALLOC_HDR;
    size_t size;
    uint64_t magic;
    memcpy(&size, p, sizeof size);
    memcpy(&magic, p + 8, sizeof magic);
    FUZZ_CHECK(magic == FUZZ_ALLOC_MAGIC);
    magic = 0;
    memcpy(p + 8, &magic, sizeof magic);
    size_t before = __atomic_fetch_sub(&st->live, size, __ATOMIC_SEQ_CST);
    size_t blocks = __atomic_fetch_sub(&st->blocks, 1, __ATOMIC_SEQ_CST);
    FUZZ_CHECK(size <= before && blocks > 0);
    free(p);
}

static inline srsw_allocator fuzz_allocator(fuzz_alloc_state *st, size_t cap, unsigned long fail_at) {
    memset(st, 0, sizeof *st);
    st->cap = cap;
    st->fail_at = fail_at;
    srsw_allocator a = {fuzz_alloc_fn, fuzz_release_fn, st};
    return a;
}

/* Every byte of a rendered image must have been written: fill with a
 * pattern before, and check the padding after each row was left alone. */
static inline void fuzz_check_padding(const uint8_t *buf, size_t stride, size_t row_bytes, uint32_t h,
                                      uint8_t pat) {
    for (uint32_t y = 0; y < h; y++)
        for (size_t i = row_bytes; i < stride; i++) FUZZ_CHECK(buf[(size_t)y * stride + i] == pat);
}

/* Every sample of a rendered image must lie in 0 .. 2^depth - 1. */
FUZZ_NO_COVERAGE
static inline void fuzz_check_range(const srsw_image *img) {
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    if (img->bit_depth <= 8) {
        if (img->bit_depth == 8) return;
        uint32_t maxv = (1u << img->bit_depth) - 1;
        for (uint32_t y = 0; y < img->height; y++) {
            const uint8_t *r = (const uint8_t *)img->pixels + (size_t)y * stride;
            for (size_t i = 0; i < (size_t)img->width * img->channels; i++) FUZZ_CHECK(r[i] <= maxv);
        }
    } else {
        uint32_t maxv = (1u << img->bit_depth) - 1;
        for (uint32_t y = 0; y < img->height; y++) {
            const uint16_t *r = (const uint16_t *)(const void *)((const uint8_t *)img->pixels + (size_t)y * stride);
            for (size_t i = 0; i < (size_t)img->width * img->channels; i++) FUZZ_CHECK(r[i] <= maxv);
        }
    }
}

/* Rewrite, in place, every CRC-32 that a mutation broke: each complete
 * chunk's CRC and, in LEVL chunks whose tile table fits, each tile
 * segment's CRC (tile count from the first HEAD chunk).  Lets the fuzzer
 * reach the segment decoder and the header checks with mutated bytes,
 * which the CRCs would otherwise stop. */
static inline uint32_t fuzz_rd32(const uint8_t *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}
static inline void fuzz_wr32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}
static inline uint32_t fuzz_crc32(const uint8_t *p, size_t n) {
    uLong c = crc32(0L, Z_NULL, 0);
    while (n > 0) {
        uInt k = n > 0x40000000u ? 0x40000000u : (uInt)n;
        c = crc32(c, p, k);
        p += k; n -= k;
    }
    return (uint32_t)c;
}
static inline void fuzz_fix_crcs(uint8_t *b, size_t n) {
    size_t pos = 8;
    uint64_t ntiles = 0, hl = 1;   /* LEVL header: segment index, + stream id from version 2 */
    while (pos + 12 <= n) {
        uint32_t len = fuzz_rd32(b + pos);
        if ((uint64_t)len + 12 > n - pos) break;
        uint8_t *type = b + pos + 4, *d = b + pos + 8;
        if (memcmp(type, "HEAD", 4) == 0 && ntiles == 0 && len >= 18) {
            uint32_t w = fuzz_rd32(d + 1), h = fuzz_rd32(d + 5), ts = fuzz_rd32(d + 14);
            if (ts) ntiles = (uint64_t)((w + (uint64_t)ts - 1) / ts) * ((h + (uint64_t)ts - 1) / ts);
            hl = d[0] >= 2 ? 5 : 1;
        } else if (memcmp(type, "LEVL", 4) == 0 && ntiles && hl + 8 * ntiles <= len) {
            uint64_t off = hl + 8 * ntiles;
            for (uint64_t t = 0; t < ntiles; t++) {
                uint32_t l = fuzz_rd32(d + hl + 8 * t);
                if (off + l > len) break;
                fuzz_wr32(d + hl + 4 + 8 * t, fuzz_crc32(d + off, l));
                off += l;
            }
        }
        fuzz_wr32(d + len, fuzz_crc32(type, 4 + (size_t)len));
        pos += 12 + (size_t)len;
    }
}

/* Error codes the library may return at all. */
static inline int fuzz_known_error(int rc) { return rc <= 0 && rc >= SRSW_EBOUND; }

#endif
