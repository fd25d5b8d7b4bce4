/* pending_alloc_hooks.c - NOT BUILT BY THE MAKEFILE (pending library fix).
 *
 * srsw.h: "Memory comes from the allocator given (or malloc/free when it is
 * NULL)."  With hooks given, srsw_encode still calls malloc/free directly
 * for the per-tile segment buffers: encode.c does
 * obuf_init(&j.segs[i], NULL), so obuf_put -> raw_alloc(NULL) -> malloc.
 * (The hooks are balanced, so the counting test in test_roundtrip.c passes;
 * this one sees the direct calls by wrapping malloc at link time.)
 *
 * Build and run (from the repository top, after `make`):
 *   cc -Iinclude -Isrc/lib -Itests -D_POSIX_C_SOURCE=200809L -O1 -g \
 *      tests/pending_alloc_hooks.c libsrsw.a -lcmocka -lz -lm -pthread \
 *      -Wl,--wrap=malloc -Wl,--wrap=free -o build/pending_alloc_hooks
 *   ./build/pending_alloc_hooks
 * Only calls from the statically linked libsrsw objects (and this file)
 * are wrapped; zlib's and libc's own allocations are not counted. */
#include "test_util.h"

void *__real_malloc(size_t n);
void __real_free(void *p);

static volatile int g_counting;
static volatile size_t g_mallocs, g_frees;

void *__wrap_malloc(size_t n) {
    if (g_counting) __atomic_add_fetch(&g_mallocs, 1, __ATOMIC_RELAXED);
    return __real_malloc(n);
}
void __wrap_free(void *p) {
    if (g_counting && p) __atomic_add_fetch(&g_frees, 1, __ATOMIC_RELAXED);
    __real_free(p);
}

static size_t g_hook_allocs;
static void *h_alloc(void *o, size_t n) { (void)o; g_hook_allocs++; return __real_malloc(n ? n : 1); }
static void h_release(void *o, void *p) { (void)o; __real_free(p); }

static void test_encode_uses_only_hooks(void **state) {
    (void)state;
    srsw_image img = tu_image_make(100, 70, 3, 8, 1, TU_MIXED);
    srsw_allocator a = {h_alloc, h_release, NULL};
    srsw_encode_options o = tu_opts(75, -1, -2, 32, 1);
    uint8_t *f;
    size_t n;
    g_mallocs = g_frees = 0;
    g_counting = 1;
    int rc = srsw_encode(&img, &o, NULL, 0, &a, &f, &n, NULL);
    g_counting = 0;
    assert_int_equal(rc, SRSW_OK);
    print_message("hooks: %zu allocations; direct malloc: %zu, free: %zu\n", g_hook_allocs, g_mallocs, g_frees);
    assert_true(g_hook_allocs > 0);
    assert_int_equal(g_mallocs, 0);   /* fails: one per tile segment, 12 tiles x 4 = 48 */
    assert_int_equal(g_frees, 0);
    srsw_free(&a, f);
    tu_image_free(&img);
}

static void test_decode_uses_only_hooks(void **state) {
    (void)state;
    srsw_image img = tu_image_make(100, 70, 3, 8, 2, TU_MIXED);
    uint8_t *f;
    size_t n;
    assert_int_equal(srsw_encode(&img, NULL, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
    srsw_allocator a = {h_alloc, h_release, NULL};
    srsw_image out;
    g_mallocs = g_frees = 0;
    g_counting = 1;
    int rc = srsw_decode(f, n, NULL, &a, 0, &out);
    g_counting = 0;
    assert_int_equal(rc, SRSW_OK);
    print_message("decode: direct malloc: %zu, free: %zu\n", g_mallocs, g_frees);
    assert_int_equal(g_mallocs, 0);
    srsw_free(&a, out.pixels);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_uses_only_hooks),
        cmocka_unit_test(test_decode_uses_only_hooks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
