/* common.h - small helpers shared by every layer of libsrsw: allocation
 * through the caller's hooks, fixed-point arithmetic with defined rounding,
 * and checked size arithmetic.  Nothing here knows about images. */
#ifndef SRSW_COMMON_H
#define SRSW_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "srsw.h"

/* The decoder relies on >> of a negative int64 being a floor division by a
 * power of two (two's complement arithmetic shift), as on every compiler the
 * project targets.  The spec states the operation as floor(a / 2^s). */
typedef char srsw_assert_arith_shift[((-3LL) >> 1) == -2LL ? 1 : -1];

static inline int64_t fx_floor_shift(int64_t a, int s) { return a >> s; }
/* round(a / 2^s), halves towards +infinity */
static inline int64_t fx_round_shift(int64_t a, int s) { return (a + ((int64_t)1 << (s - 1))) >> s; }
/* floor(a / b) for b > 0 */
static inline int64_t fx_floor_div(int64_t a, int64_t b) {
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

/* Per-sample loops with no control flow worth exploring: the fuzzers'
 * coverage instrumentation (a callback per comparison) would make them
 * two orders of magnitude slower than the code around them. */
#if defined(__clang__)
#define SRSW_NO_COVERAGE __attribute__((no_sanitize("coverage")))
#else
#define SRSW_NO_COVERAGE
#endif

static inline int32_t clamp_i32(int64_t v, int32_t lo, int32_t hi) {
    return v < lo ? lo : v > hi ? hi : (int32_t)v;
}
static inline int32_t iabs32(int32_t v) { return v < 0 ? -v : v; }

/* a * b into *out, 0 on overflow */
static inline int size_mul(size_t a, size_t b, size_t *out) {
    if (a != 0 && b > SIZE_MAX / a) return 0;
    *out = a * b;
    return 1;
}

typedef struct srsw_mem {
    srsw_allocator hooks;
    int have_hooks;
    uint64_t limit;    /* bytes, 0 = none */
    uint64_t in_use;
} srsw_mem;

void mem_init(srsw_mem *m, const srsw_allocator *a, uint64_t limit);
void *mem_alloc(srsw_mem *m, size_t size);            /* zeroed */
void *mem_alloc_scratch(srsw_mem *m, size_t size);    /* not zeroed */
void *mem_alloc_array(srsw_mem *m, size_t n, size_t elem); /* zeroed, checked */
void mem_free(srsw_mem *m, void *p);

/* Default allocator used when the caller gives none. */
void *srsw_default_alloc(void *opaque, size_t size);
void srsw_default_release(void *opaque, void *ptr);

uint32_t srsw_crc32(uint32_t crc, const uint8_t *p, size_t n);

#endif
