/* common.c - version, error strings, allocation accounting. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE   /* madvise */
#endif
#include <sys/mman.h>
#include <stdlib.h>
#include <time.h>
#include <zlib.h>
#include "common.h"

int srsw_version(void) {
    return SRSW_VERSION_MAJOR * 10000 + SRSW_VERSION_MINOR * 100 + SRSW_VERSION_PATCH;
}

const char *srsw_strerror(int code) {
    switch (code) {
    case SRSW_OK: return "success";
    case SRSW_EINVAL: return "invalid argument";
    case SRSW_ENOMEM: return "out of memory (or past the max_memory limit)";
    case SRSW_ELIMIT: return "input exceeds a decoder or encoder limit";
    case SRSW_ESIGNATURE: return "not an .rsw file (bad signature, or corrupted in transfer)";
    case SRSW_EVERSION: return "unsupported format version (this library reads versions 1 to " SRSW_FORMAT_VERSION_STRING "; not the provisional version 2 of libsrsw 2.0 and 2.1)";
    case SRSW_ECORRUPT: return "corrupt .rsw data";
    case SRSW_ECRC: return "chunk CRC-32 mismatch";
    case SRSW_EUNSUPPORTED: return "unsupported feature";
    case SRSW_ENEEDMORE: return "more input needed";
    case SRSW_ETRUNCATED: return "input truncated before the image was complete";
    case SRSW_EIO: return "read or write failed";
    case SRSW_EBOUND: return "internal error: error bound violated";
    default: return "unknown error";
    }
}

/* Each block carries its size in a 16-byte header so that the in-use count
 * can be kept without the caller's help. */
#define MEM_HDR 16

void mem_init(srsw_mem *m, const srsw_allocator *a, uint64_t limit) {
    memset(m, 0, sizeof *m);
    /* both hooks or neither: a lone alloc with free() (or the reverse)
     * would release blocks through the wrong allocator */
    if (a && a->alloc && a->release) { m->hooks = *a; m->have_hooks = 1; }
    m->limit = limit;
}

int mem_fits(const srsw_mem *m, uint64_t size) {
    return !m->limit || (size <= m->limit && mem_in_use(m) <= m->limit - size);
}

/* Reserve `size` bytes of the limit, atomically; 0 when they do not fit. */
static int mem_reserve(srsw_mem *m, uint64_t size) {
    uint64_t cur = __atomic_load_n(&m->in_use, __ATOMIC_RELAXED), next;
    do {
        if (m->limit && (size > m->limit || cur > m->limit - size)) return 0;
        next = cur + size;
    } while (!__atomic_compare_exchange_n(&m->in_use, &cur, next, 1, __ATOMIC_RELAXED, __ATOMIC_RELAXED));
    uint64_t pk = __atomic_load_n(&m->peak, __ATOMIC_RELAXED);
    while (next > pk && !__atomic_compare_exchange_n(&m->peak, &pk, next, 1, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {}
    return 1;
}

int mem_charge(srsw_mem *m, uint64_t size) { return mem_reserve(m, size); }
void mem_uncharge(srsw_mem *m, uint64_t size) { __atomic_fetch_sub(&m->in_use, size, __ATOMIC_RELAXED); }

void *mem_alloc(srsw_mem *m, size_t size) {
    uint8_t *p = mem_alloc_scratch(m, size);
    if (p) memset(p, 0, size);
    return p;
}

/* The default allocator.  A block of 2 MiB or more starts on a 2 MiB
 * boundary and asks the kernel for huge pages (Linux: transparent huge
 * pages in "madvise" mode, the common default): a tile's planes are a few
 * MiB each and the transform walks them by columns, so 4 KiB pages cost a
 * page fault every 4 KiB and a TLB entry every row; faults of two threads
 * also queue on the process's memory map (measured on a 16.8 MP image:
 * page faults of a decode 9345 -> 413, a one-thread encode 5-7 % faster,
 * a two-thread one 9-10 %). */
enum { HUGE_PAGE = 2 << 20 };
static void *block_alloc(size_t n) {
#ifdef MADV_HUGEPAGE
    if (n >= HUGE_PAGE) {
        void *p = NULL;
        if (posix_memalign(&p, HUGE_PAGE, n)) return NULL;
        (void)madvise(p, n & ~((size_t)HUGE_PAGE - 1), MADV_HUGEPAGE);   /* advice: failure is harmless */
        return p;
    }
#endif
    return malloc(n);
}

void *mem_alloc_scratch(srsw_mem *m, size_t size) {
    if (size > SIZE_MAX - MEM_HDR) return NULL;
    /* the block header counts too: the limit bounds what the allocator sees */
    if (!mem_reserve(m, (uint64_t)size + MEM_HDR)) return NULL;
    uint8_t *p = m->have_hooks ? m->hooks.alloc(m->hooks.opaque, size + MEM_HDR) : block_alloc(size + MEM_HDR);
    if (!p) { __atomic_fetch_sub(&m->in_use, (uint64_t)size + MEM_HDR, __ATOMIC_RELAXED); return NULL; }
    memcpy(p, &size, sizeof size);
    return p + MEM_HDR;
}

void *mem_alloc_array(srsw_mem *m, size_t n, size_t elem) {
    size_t total;
    if (!size_mul(n, elem, &total)) return NULL;
    return mem_alloc(m, total ? total : 1);
}

void mem_free(srsw_mem *m, void *p) {
    if (!p) return;
    uint8_t *b = (uint8_t *)p - MEM_HDR;
    size_t size;
    memcpy(&size, b, sizeof size);
    __atomic_fetch_sub(&m->in_use, (uint64_t)size + MEM_HDR, __ATOMIC_RELAXED);
    if (m->have_hooks) m->hooks.release(m->hooks.opaque, b);
    else free(b);
}

void *mem_reuse_get(srsw_mem *m, mem_reuse *r, size_t size) {
    if (size <= r->size && r->p) return r->p;
    mem_free(m, r->p);
    r->p = mem_alloc_scratch(m, size ? size : 1);
    r->size = r->p ? size : 0;
    return r->p;
}

void mem_reuse_free(srsw_mem *m, mem_reuse *r) { mem_free(m, r->p); r->p = NULL; r->size = 0; }

void srsw_free(const srsw_allocator *alloc, void *ptr) {
    if (!ptr) return;
    if (alloc && alloc->alloc && alloc->release) alloc->release(alloc->opaque, ptr);
    else free(ptr);
}

uint32_t srsw_crc32(uint32_t crc, const uint8_t *p, size_t n) {
    while (n > 0) {
        uInt chunk = n > 0x40000000u ? 0x40000000u : (uInt)n;
        crc = (uint32_t)crc32(crc, p, chunk);
        p += chunk; n -= chunk;
    }
    return crc;
}

double clock_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int cost_dearer(const void *a, const void *b) {
    const tile_cost *x = a, *y = b;
    if (x->cost != y->cost) return x->cost < y->cost ? 1 : -1;
    return x->tile < y->tile ? -1 : x->tile > y->tile;
}

void tiles_dearest_first(tile_cost *costs, uint32_t n, uint32_t *order) {
    qsort(costs, n, sizeof *costs, cost_dearer);
    for (uint32_t i = 0; i < n; i++) order[i] = costs[i].tile;
}
