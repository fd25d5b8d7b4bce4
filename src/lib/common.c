/* common.c - version, error strings, allocation accounting. */
#include <stdlib.h>
#include <zlib.h>
#include "common.h"

int srsw_version(void) {
    return SRSW_VERSION_MAJOR * 10000 + SRSW_VERSION_MINOR * 100 + SRSW_VERSION_PATCH;
}

const char *srsw_strerror(int code) {
    switch (code) {
    case SRSW_OK: return "success";
    case SRSW_EINVAL: return "invalid argument";
    case SRSW_ENOMEM: return "out of memory";
    case SRSW_ELIMIT: return "input exceeds a decoder or encoder limit";
    case SRSW_ESIGNATURE: return "not an .rsw file (bad signature, or corrupted in transfer)";
    case SRSW_EVERSION: return "unsupported format version (this library reads version 1)";
    case SRSW_ECORRUPT: return "corrupt .rsw data";
    case SRSW_ECRC: return "chunk CRC-32 mismatch";
    case SRSW_EUNSUPPORTED: return "unsupported feature";
    case SRSW_ENEEDMORE: return "more input needed";
    case SRSW_ETRUNCATED: return "input truncated before the image was complete";
    case SRSW_EIO: return "read or write failed";
    case SRSW_EBOUND: return "internal error: error bound violated";
    case SRSW_ESTATE: return "call not valid in this state";
    default: return "unknown error";
    }
}

void *srsw_default_alloc(void *opaque, size_t size) { (void)opaque; return malloc(size); }
void srsw_default_release(void *opaque, void *ptr) { (void)opaque; free(ptr); }

/* Each block carries its size in a 16-byte header so that the in-use count
 * can be kept without the caller's help. */
#define MEM_HDR 16

void mem_init(srsw_mem *m, const srsw_allocator *a, uint64_t limit) {
    memset(m, 0, sizeof *m);
    if (a && a->alloc && a->release) { m->hooks = *a; m->have_hooks = 1; }
    m->limit = limit;
}

void *mem_alloc(srsw_mem *m, size_t size) {
    uint8_t *p = mem_alloc_scratch(m, size);
    if (p) memset(p, 0, size);
    return p;
}

void *mem_alloc_scratch(srsw_mem *m, size_t size) {
    if (size > SIZE_MAX - MEM_HDR) return NULL;
    if (m->limit && (uint64_t)size + m->in_use > m->limit) return NULL;
    uint8_t *p = m->have_hooks ? m->hooks.alloc(m->hooks.opaque, size + MEM_HDR)
                               : malloc(size + MEM_HDR);
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    m->in_use += size;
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
    m->in_use -= size;
    if (m->have_hooks) m->hooks.release(m->hooks.opaque, b);
    else free(b);
}

void srsw_free(const srsw_allocator *alloc, void *ptr) {
    if (!ptr) return;
    if (alloc && alloc->release) alloc->release(alloc->opaque, ptr);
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
