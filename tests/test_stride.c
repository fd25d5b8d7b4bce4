/* test_stride.c - 16-bit images at odd strides and odd buffer addresses.
 *
 * srsw_image: "stride is in bytes between row starts"; nothing requires it
 * (or pixels) to be 2-byte aligned for 16-bit samples, so the library reads
 * and writes such samples with memcpy.  These tests encode from and render
 * into misaligned buffers; under UBSan (-fsanitize=undefined, which checks
 * alignment; CI runs `make check` so) a misaligned uint16_t access fails
 * them.  They are part of `make check`. */
#include "test_util.h"

static void test_encode_odd_stride_16bit(void **state) {
    (void)state;
    srsw_image img = tu_image_alloc(5, 4, 1, 16, 1, 0); /* stride 11 */
    for (uint32_t y = 0; y < 4; y++)
        for (uint32_t x = 0; x < 5; x++) tu_set(&img, x, y, 0, 1000 * y + x);
    srsw_encode_options o = tu_opts(-2, 0, -2, -2, 1);
    uint8_t *f;
    size_t n;
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
    srsw_image out;
    assert_int_equal(srsw_decode(f, n, NULL, NULL, 0, &out), SRSW_OK);
    assert_int_equal(tu_max_abs_diff(&img, &out), 0);
    srsw_free(NULL, out.pixels);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

static void test_render_odd_stride_16bit(void **state) {
    (void)state;
    srsw_image img = tu_image_make(5, 4, 1, 16, 7, TU_NOISE);
    srsw_encode_options o = tu_opts(-2, 0, -2, -2, 1);
    uint8_t *f;
    size_t n;
    assert_int_equal(srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, NULL), SRSW_OK);
    srsw_decoder *d;
    assert_int_equal(srsw_decoder_create(NULL, NULL, &d), SRSW_OK);
    assert_int_equal(srsw_decoder_feed(d, f, n), SRSW_OK);
    srsw_image out = tu_image_alloc(5, 4, 1, 16, 1, 0); /* stride 11 */
    assert_int_equal(srsw_decoder_render(d, 0, 0, 0, 0, 0, &out), SRSW_OK);
    assert_int_equal(tu_max_abs_diff(&img, &out), 0);
    srsw_decoder_destroy(d);
    tu_image_free(&out);
    srsw_free(NULL, f);
    tu_image_free(&img);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_odd_stride_16bit),
        cmocka_unit_test(test_render_odd_stride_16bit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
