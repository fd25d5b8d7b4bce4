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
/* Seconds of a monotonic clock (differences only). */
double clock_seconds(void);

/* Tiles dearest first: threads that take a row's tiles in this order end
 * the image on its cheapest ones, the last work that nothing overlaps (in
 * the image's order a dear tile last left a thread idle for up to a tile's
 * time).  The cost is an estimate; any order gives the same output. */
typedef struct tile_cost { uint64_t cost; uint32_t tile; } tile_cost;
/* Sorts costs[0 .. n) dearest first (ties: lower tile first) and writes
 * their tiles to order[0 .. n). */
void tiles_dearest_first(tile_cost *costs, uint32_t n, uint32_t *order);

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

/* Are the n values at v all zero?  Blocks of 32 ORed together (vector
 * code) and tested, so that a row with a nonzero value ends the scan
 * early. */
static inline int i32_all_zero(const int32_t *v, size_t n) {
    size_t i = 0;
    for (; i + 32 <= n; i += 32) {
        int32_t any = 0;
        for (int k = 0; k < 32; k++) any |= v[i + k];
        if (any) return 0;
    }
    int32_t any = 0;
    for (; i < n; i++) any |= v[i];
    return any == 0;
}

/* a * b into *out, 0 on overflow */
static inline int size_mul(size_t a, size_t b, size_t *out) {
    if (a != 0 && b > SIZE_MAX / a) return 0;
    *out = a * b;
    return 1;
}

/* One accounting context per encoder or decoder, shared by its worker
 * threads: every byte the library allocates for that context is counted
 * here, and an allocation that would take the count past `limit` fails
 * before the allocator is called.  The counters are updated atomically; the
 * caller's hooks may be called from several threads at once. */
typedef struct srsw_mem {
    srsw_allocator hooks;
    int have_hooks;
    uint64_t limit;    /* bytes, 0 = none */
    uint64_t in_use;   /* atomic */
    uint64_t peak;     /* atomic: highest in_use seen */
} srsw_mem;

/* Both hooks or neither (a NULL allocator or two NULL hooks: malloc/free). */
static inline int mem_hooks_valid(const srsw_allocator *a) { return !a || (!a->alloc == !a->release); }
void mem_init(srsw_mem *m, const srsw_allocator *a, uint64_t limit);
void *mem_alloc(srsw_mem *m, size_t size);            /* zeroed */
void *mem_alloc_scratch(srsw_mem *m, size_t size);    /* not zeroed */
void *mem_alloc_array(srsw_mem *m, size_t n, size_t elem); /* zeroed, checked */
void mem_free(srsw_mem *m, void *p);
/* Count (or stop counting) `size` bytes the library holds outside the
 * allocator, e.g. thread stacks; 0 when they do not fit the limit. */
int mem_charge(srsw_mem *m, uint64_t size);
void mem_uncharge(srsw_mem *m, uint64_t size);
/* Would `size` more bytes fit under the limit now? */
int mem_fits(const srsw_mem *m, uint64_t size);
static inline uint64_t mem_in_use(const srsw_mem *m) { return __atomic_load_n(&m->in_use, __ATOMIC_RELAXED); }

/* A buffer reused across jobs of one worker: grows (never shrinks) to the
 * largest size asked for, so that per-tile work does not allocate. */
typedef struct mem_reuse { void *p; size_t size; } mem_reuse;
void *mem_reuse_get(srsw_mem *m, mem_reuse *r, size_t size);   /* not zeroed */
void mem_reuse_free(srsw_mem *m, mem_reuse *r);

uint32_t srsw_crc32(uint32_t crc, const uint8_t *p, size_t n);

#endif
