/* test_util.h - helpers shared by the cmocka tests (header only).
 *
 *   tu_rng           seeded xorshift64* PRNG (never seeded with 0)
 *   tu_image_*       allocate / fill / read / compare srsw_image
 *   tu_max_abs_diff  largest |a - b| over all samples (-1 if shapes differ)
 *   tu_psnr          PSNR in dB relative to 2^depth - 1 (INFINITY if equal)
 *   tu_corpus_dir    ../shared/corpus (or $RSW_CORPUS) or NULL when absent,
 *                    so that tests can skip() cleanly
 *   tu_find_files    recursive, sorted list of the files below a directory
 *   tu_filter_from_env  RSW_TEST_FILTER=glob runs only matching tests
 *
 * Every function is static inline so that a test that does not use one
 * does not trip -Wunused-function under -Werror. */
#ifndef RSW_TEST_UTIL_H
#define RSW_TEST_UTIL_H

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <dirent.h>
#include <sys/stat.h>
#include <cmocka.h>

#include "srsw.h"

/* ---- PRNG ---------------------------------------------------------------- */

typedef struct tu_rng { uint64_t s; } tu_rng;

static inline void tu_seed(tu_rng *r, uint64_t seed) {
    /* splitmix64 of the seed, so that nearby seeds give unrelated streams */
    uint64_t z = seed + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    r->s = z ? z : 0x2545F4914F6CDD1Dull;
}

static inline uint64_t tu_next(tu_rng *r) {
    uint64_t x = r->s;
    x ^= x >> 12; x ^= x << 25; x ^= x >> 27;
    r->s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

static inline uint32_t tu_u32(tu_rng *r) { return (uint32_t)(tu_next(r) >> 32); }
/* uniform in [0, n), n > 0 */
static inline uint32_t tu_below(tu_rng *r, uint32_t n) { return (uint32_t)(((tu_next(r) >> 32) * (uint64_t)n) >> 32); }
/* uniform in [lo, hi] */
static inline int64_t tu_range(tu_rng *r, int64_t lo, int64_t hi) {
    uint64_t span = (uint64_t)(hi - lo) + 1;
    return lo + (int64_t)(span ? tu_next(r) % span : tu_next(r));
}
/* uniform in [0, 1) */
static inline double tu_unif(tu_rng *r) { return (double)(tu_next(r) >> 11) * (1.0 / 9007199254740992.0); }
/* Laplacian with scale b (mean |x| = b) */
static inline double tu_laplace(tu_rng *r, double b) {
    double u = tu_unif(r) - 0.5;
    double a = 1.0 - 2.0 * fabs(u);
    if (a < 1e-300) a = 1e-300;
    return (u < 0 ? 1.0 : -1.0) * b * log(a);
}

/* ---- images -------------------------------------------------------------- */

static inline size_t tu_packed_stride(uint32_t w, uint32_t c, uint32_t depth) {
    return (size_t)w * c * (depth > 8 ? 2 : 1);
}

/* Allocate a zeroed image; stride = packed row bytes + extra (extra = 0 gives
 * stride 0, i.e. "packed" in the API's sense, when packed0 is set). */
static inline srsw_image tu_image_alloc(uint32_t w, uint32_t h, uint32_t c, uint32_t depth,
                                        size_t extra, int packed0) {
    srsw_image im;
    memset(&im, 0, sizeof im);
    im.width = w; im.height = h; im.channels = c; im.bit_depth = depth;
    size_t rb = tu_packed_stride(w, c, depth) + extra;
    im.stride = (packed0 && extra == 0) ? 0 : rb;
    im.pixels = calloc((size_t)h ? (size_t)h : 1, rb ? rb : 1);
    return im;
}

static inline void tu_image_free(srsw_image *im) { free(im->pixels); im->pixels = NULL; }

static inline size_t tu_stride(const srsw_image *im) {
    return im->stride ? im->stride : tu_packed_stride(im->width, im->channels, im->bit_depth);
}

static inline uint32_t tu_get(const srsw_image *im, uint32_t x, uint32_t y, uint32_t c) {
    const uint8_t *row = (const uint8_t *)im->pixels + (size_t)y * tu_stride(im);
    size_t i = (size_t)x * im->channels + c;
    if (im->bit_depth > 8) { uint16_t v; memcpy(&v, row + 2 * i, 2); return v; }
    return row[i];
}

static inline void tu_set(srsw_image *im, uint32_t x, uint32_t y, uint32_t c, uint32_t v) {
    uint8_t *row = (uint8_t *)im->pixels + (size_t)y * tu_stride(im);
    size_t i = (size_t)x * im->channels + c;
    if (im->bit_depth > 8) { uint16_t s = (uint16_t)v; memcpy(row + 2 * i, &s, 2); }
    else row[i] = (uint8_t)v;
}

enum { TU_NOISE = 0, TU_SMOOTH = 1, TU_MIXED = 2 };

/* Fill with content: TU_NOISE uniform random samples, TU_SMOOTH a sum of a
 * few low-frequency cosines per channel plus +-1 LSB of noise (8-bit scale),
 * TU_MIXED smooth with sharp-edged rectangles and a noisy patch. */
static inline void tu_image_fill(srsw_image *im, uint64_t seed, int mode) {
    tu_rng r;
    tu_seed(&r, seed);
    uint32_t maxv = (1u << im->bit_depth) - 1;
    double fx[4][3], fy[4][3], ph[4][3], am[4][3];
    for (int c = 0; c < 4; c++)
        for (int k = 0; k < 3; k++) {
            fx[c][k] = (0.5 + 3.0 * tu_unif(&r)) * 6.283185307179586 / 256.0;
            fy[c][k] = (0.5 + 3.0 * tu_unif(&r)) * 6.283185307179586 / 256.0;
            ph[c][k] = 6.283185307179586 * tu_unif(&r);
            am[c][k] = 0.08 + 0.08 * tu_unif(&r);
        }
    uint32_t rx0 = tu_below(&r, im->width), ry0 = tu_below(&r, im->height);
    uint32_t rx1 = rx0 + im->width / 3 + 1, ry1 = ry0 + im->height / 3 + 1;
    for (uint32_t y = 0; y < im->height; y++)
        for (uint32_t x = 0; x < im->width; x++)
            for (uint32_t c = 0; c < im->channels; c++) {
                uint32_t v;
                if (mode == TU_NOISE) {
                    v = tu_u32(&r) % (maxv + 1);
                } else {
                    double s = 0.5;
                    for (int k = 0; k < 3; k++) s += am[c][k] * cos(fx[c][k] * x + fy[c][k] * y + ph[c][k]);
                    if (mode == TU_MIXED && x >= rx0 && x < rx1 && y >= ry0 && y < ry1) s = 1.0 - s;
                    if (mode == TU_MIXED && x < im->width / 4 && y < im->height / 4) s += 0.2 * (tu_unif(&r) - 0.5);
                    double lsb = maxv >= 255 ? maxv / 255.0 : 0.0;
                    double fv = s * maxv + lsb * (double)((int)tu_below(&r, 3) - 1);
                    if (fv < 0) fv = 0;
                    if (fv > maxv) fv = maxv;
                    v = (uint32_t)(fv + 0.5);
                }
                tu_set(im, x, y, c, v);
            }
}

static inline srsw_image tu_image_make(uint32_t w, uint32_t h, uint32_t c, uint32_t depth,
                                       uint64_t seed, int mode) {
    srsw_image im = tu_image_alloc(w, h, c, depth, 0, 1);
    if (im.pixels) tu_image_fill(&im, seed, mode);
    return im;
}

/* Largest |a - b| over every sample; -1 when the shapes differ. */
static inline long tu_max_abs_diff(const srsw_image *a, const srsw_image *b) {
    if (a->width != b->width || a->height != b->height || a->channels != b->channels ||
        (a->bit_depth > 8) != (b->bit_depth > 8))
        return -1;
    long m = 0;
    for (uint32_t y = 0; y < a->height; y++)
        for (uint32_t x = 0; x < a->width; x++)
            for (uint32_t c = 0; c < a->channels; c++) {
                long d = (long)tu_get(a, x, y, c) - (long)tu_get(b, x, y, c);
                if (d < 0) d = -d;
                if (d > m) m = d;
            }
    return m;
}

/* Sub-rectangle comparison: a at (ax, ay) against all of b. */
static inline int tu_equal_at(const srsw_image *a, uint32_t ax, uint32_t ay, const srsw_image *b) {
    if (a->channels != b->channels || ax + b->width > a->width || ay + b->height > a->height) return 0;
    for (uint32_t y = 0; y < b->height; y++)
        for (uint32_t x = 0; x < b->width; x++)
            for (uint32_t c = 0; c < b->channels; c++)
                if (tu_get(a, ax + x, ay + y, c) != tu_get(b, x, y, c)) return 0;
    return 1;
}

/* PSNR in dB with peak 2^depth - 1 of a; INFINITY when identical, -1 when
 * the shapes differ. */
static inline double tu_psnr(const srsw_image *a, const srsw_image *b) {
    if (tu_max_abs_diff(a, b) < 0) return -1.0;
    double se = 0;
    size_t n = 0;
    for (uint32_t y = 0; y < a->height; y++)
        for (uint32_t x = 0; x < a->width; x++)
            for (uint32_t c = 0; c < a->channels; c++) {
                double d = (double)tu_get(a, x, y, c) - (double)tu_get(b, x, y, c);
                se += d * d;
                n++;
            }
    if (se == 0) return INFINITY;
    double peak = (double)((1u << a->bit_depth) - 1);
    return 10.0 * log10(peak * peak * (double)n / se);
}

/* Copy of a rectangle of src (clipped) as a new packed image. */
static inline srsw_image tu_image_crop(const srsw_image *src, uint32_t x0, uint32_t y0, uint32_t w,
                                       uint32_t h) {
    if (x0 + w > src->width) w = src->width - x0;
    if (y0 + h > src->height) h = src->height - y0;
    srsw_image im = tu_image_alloc(w, h, src->channels, src->bit_depth, 0, 1);
    if (!im.pixels) return im;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            for (uint32_t c = 0; c < src->channels; c++) tu_set(&im, x, y, c, tu_get(src, x0 + x, y0 + y, c));
    return im;
}

/* ---- corpus --------------------------------------------------------------- */

static inline int tu_is_dir(const char *p) {
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* The shared corpus, or NULL when it is not there (a fresh clone). */
static inline const char *tu_corpus_dir(void) {
    static char buf[4096];
    const char *env = getenv("RSW_CORPUS");
    if (env && *env) {
        if (!tu_is_dir(env)) return NULL;
        snprintf(buf, sizeof buf, "%s", env);
        return buf;
    }
    static const char *cands[] = {"../shared/corpus", "../../shared/corpus", "../../../shared/corpus"};
    for (size_t i = 0; i < sizeof cands / sizeof cands[0]; i++)
        if (tu_is_dir(cands[i])) { snprintf(buf, sizeof buf, "%s", cands[i]); return buf; }
    return NULL;
}

/* Path of a corpus file (e.g. "photo/chelsea.png"), or NULL when absent. */
static inline const char *tu_corpus_file(const char *rel, char *buf, size_t n) {
    const char *d = tu_corpus_dir();
    if (!d) return NULL;
    size_t dl = strlen(d), rl = strlen(rel);
    if (dl + rl + 2 > n) return NULL;
    memcpy(buf, d, dl);
    buf[dl] = '/';
    memcpy(buf + dl + 1, rel, rl + 1);
    struct stat st;
    return stat(buf, &st) == 0 && S_ISREG(st.st_mode) ? buf : NULL;
}

typedef struct tu_paths { char **p; size_t n, cap; } tu_paths;

static inline int tu_cmp_str(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static inline void tu_paths_walk(tu_paths *ps, const char *dir, const char *suffix) {
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.') continue;
        size_t len = strlen(dir) + strlen(e->d_name) + 2;
        char *p = malloc(len);
        if (!p) break;
        snprintf(p, len, "%s/%s", dir, e->d_name);
        if (tu_is_dir(p)) { tu_paths_walk(ps, p, suffix); free(p); continue; }
        size_t nl = strlen(e->d_name), sl = strlen(suffix);
        if (nl < sl || strcmp(e->d_name + nl - sl, suffix) != 0) { free(p); continue; }
        if (ps->n == ps->cap) {
            size_t cap = ps->cap ? 2 * ps->cap : 32;
            char **np = realloc(ps->p, cap * sizeof *np);
            if (!np) { free(p); break; }
            ps->p = np; ps->cap = cap;
        }
        ps->p[ps->n++] = p;
    }
    closedir(d);
}

/* Sorted paths of the files ending in `suffix` below dir. */
static inline tu_paths tu_find_files(const char *dir, const char *suffix) {
    tu_paths ps = {NULL, 0, 0};
    tu_paths_walk(&ps, dir, suffix);
    if (ps.n) qsort(ps.p, ps.n, sizeof *ps.p, tu_cmp_str);
    return ps;
}

static inline void tu_paths_free(tu_paths *ps) {
    for (size_t i = 0; i < ps->n; i++) free(ps->p[i]);
    free(ps->p);
    memset(ps, 0, sizeof *ps);
}

/* ---- running ---------------------------------------------------------------- */

/* RSW_TEST_FILTER=pattern (cmocka wildcards) runs only the matching tests. */
static inline void tu_filter_from_env(void) {
    const char *f = getenv("RSW_TEST_FILTER");
    if (f && *f) cmocka_set_test_filter(f);
}

/* ---- a scratch directory under build/ ---------------------------------------- */

/* build/NAME.XXXXXX made for a test group (into dir, cap bytes) / removed
 * with everything in it; 0 or -1, as cmocka's group setup wants. */
static inline int tu_scratch_make(char *dir, size_t cap, const char *name) {
    mkdir("build", 0777);
    snprintf(dir, cap, "build/%s.XXXXXX", name);
    return mkdtemp(dir) ? 0 : -1;
}

static inline int tu_scratch_remove(const char *dir) {
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- codec shorthands ------------------------------------------------------ */

/* Encode with default options changed by the arguments (-2 = keep default). */
static inline srsw_encode_options tu_opts(int quality, int max_error, int levels, int tile, int threads) {
    srsw_encode_options o;
    srsw_encode_options_default(&o);
    if (quality != -2) o.quality = quality;
    if (max_error != -2) o.max_error = max_error;
    if (levels != -2) o.levels = levels;
    if (tile != -2) o.tile_size = tile;
    if (threads != -2) o.threads = threads;
    return o;
}


/* ---- a thread-safe counting allocator, and one that fails at call k ------- */

typedef struct tu_counting { size_t live, peak, calls; } tu_counting;

static inline void *tu_cnt_alloc(void *opaque, size_t n) {
    tu_counting *c = opaque;
    size_t *p = malloc(n + 16);
    if (!p) return NULL;
    p[0] = n;
    size_t live = __atomic_add_fetch(&c->live, n, __ATOMIC_SEQ_CST);
    size_t pk = __atomic_load_n(&c->peak, __ATOMIC_SEQ_CST);
    while (live > pk && !__atomic_compare_exchange_n(&c->peak, &pk, live, 1, __ATOMIC_SEQ_CST, __ATOMIC_SEQ_CST)) {}
    __atomic_add_fetch(&c->calls, 1, __ATOMIC_SEQ_CST);
    return (uint8_t *)p + 16;
}

static inline void tu_cnt_release(void *opaque, void *ptr) {
    tu_counting *c = opaque;
    if (!ptr) return;
    size_t *p = (size_t *)(void *)((uint8_t *)ptr - 16);
    __atomic_sub_fetch(&c->live, p[0], __ATOMIC_SEQ_CST);
    free(p);
}

/* n counts the calls; call number fail_at (from 1) returns NULL */
typedef struct tu_failing { tu_counting c; unsigned long n, fail_at; } tu_failing;

static inline void *tu_fail_alloc(void *opaque, size_t size) {
    tu_failing *f = opaque;
    if (__atomic_add_fetch(&f->n, 1, __ATOMIC_SEQ_CST) == f->fail_at) return NULL;
    return tu_cnt_alloc(&f->c, size);
}

static inline void tu_fail_release(void *opaque, void *ptr) { tu_cnt_release(&((tu_failing *)opaque)->c, ptr); }

#endif
