/* test_corpus.c - every PNG under ../shared/corpus (skipped cleanly when the
 * corpus is absent), read with image_io:
 *   - lossless (max_error 0) is bit-exact;
 *   - max_error 2: every sample within 2, certified bound within 2;
 *   - lossy -q 75: decodes to the right shape; bpp and PSNR are printed
 *     (not asserted: the encoder is still being tuned).
 * To keep the suite quick, images are cut to at most CROP_W x CROP_H (from
 * the centre; smaller images and their odd sizes are kept as they are);
 * RSW_CORPUS_FULL=1 uses the whole images. */
#include "test_util.h"
#include "image_io.h"

#define CROP_W 320
#define CROP_H 256

static void test_corpus(void **state) {
    (void)state;
    const char *dir = tu_corpus_dir();
    if (!dir) { print_message("corpus absent (../shared/corpus): skipped\n"); skip(); }
    tu_paths ps = tu_find_files(dir, ".png");
    if (ps.n == 0) { tu_paths_free(&ps); print_message("no PNG in %s: skipped\n", dir); skip(); }
    const char *full = getenv("RSW_CORPUS_FULL");
    int use_full = full && *full && *full != '0';
    size_t checked = 0;
    print_message("%-34s %-11s %9s %9s %9s %9s\n", "image", "size", "lossless", "max_err 2", "q75 bpp", "q75 PSNR");
    for (size_t i = 0; i < ps.n; i++) {
        io_image io;
        io_image_init(&io);
        char err[512];
        if (io_read_image_path(ps.p[i], &io, err, sizeof err) != 0) fail_msg("cannot read %s: %s", ps.p[i], err);
        srsw_image img;
        if (use_full) {
            img = tu_image_crop(&io.img, 0, 0, io.img.width, io.img.height);
        } else {
            uint32_t w = io.img.width < CROP_W ? io.img.width : CROP_W;
            uint32_t h = io.img.height < CROP_H ? io.img.height : CROP_H;
            img = tu_image_crop(&io.img, (io.img.width - w) / 2, (io.img.height - h) / 2, w, h);
        }
        io_image_free(&io);
        assert_non_null(img.pixels);
        const char *name = ps.p[i] + strlen(dir) + 1;
        double pixels = (double)img.width * img.height;
        double bpp[3];
        double psnr = 0;
        for (int mode = 0; mode < 3; mode++) {
            srsw_encode_options o = tu_opts(75, mode == 0 ? 0 : mode == 1 ? 2 : -1, -2, -2, -2);
            uint8_t *f;
            size_t n;
            srsw_encode_stats st;
            int rc = srsw_encode(&img, &o, NULL, 0, NULL, &f, &n, &st);
            if (rc) fail_msg("%s mode %d: srsw_encode returned %d (%s)", name, mode, rc, srsw_strerror(rc));
            srsw_image out;
            rc = srsw_decode(f, n, NULL, NULL, 0, &out);
            if (rc) fail_msg("%s mode %d: srsw_decode returned %d (%s)", name, mode, rc, srsw_strerror(rc));
            assert_int_equal(out.width, img.width);
            assert_int_equal(out.height, img.height);
            assert_int_equal(out.channels, img.channels);
            assert_int_equal(out.bit_depth, img.bit_depth);
            long m = tu_max_abs_diff(&img, &out);
            if (mode == 0 && m != 0) fail_msg("%s: lossless max error %ld", name, m);
            if (mode == 1) {
                if (m > 2) fail_msg("%s: max_error 2 gave max error %ld", name, m);
                assert_true(st.certified_bound >= m && st.certified_bound <= 2);
            }
            if (mode == 2) psnr = tu_psnr(&img, &out);
            bpp[mode] = 8.0 * (double)n / pixels;
            srsw_free(NULL, out.pixels);
            srsw_free(NULL, f);
        }
        char size[32];
        snprintf(size, sizeof size, "%ux%ux%u/%u", img.width, img.height, img.channels, img.bit_depth);
        print_message("%-34s %-11s %9.3f %9.3f %9.3f %9.2f\n", name, size, bpp[0], bpp[1], bpp[2], psnr);
        /* lossless never expands much beyond the raw samples */
        assert_true(bpp[0] <= 8.0 * img.channels * (img.bit_depth > 8 ? 2 : 1) * 1.05 + 1.0);
        /* q 75 keeps images recognisable: PSNR well above a blur's */
        if (psnr < 30.0) fail_msg("%s: q75 PSNR %.2f dB", name, psnr);
        tu_image_free(&img);
        checked++;
    }
    /* the walk found every class of the corpus, not just some files */
    static const char *classes[] = {"photo/", "gray/", "texture/", "text/", "depth/"};
    for (size_t c = 0; c < sizeof classes / sizeof classes[0]; c++) {
        size_t found = 0;
        for (size_t i = 0; i < ps.n; i++) found += strstr(ps.p[i] + strlen(dir), classes[c]) != NULL;
        if (!found) fail_msg("no image of class %s found under %s", classes[c], dir);
    }
    print_message("%zu corpus images checked%s\n", checked, use_full ? "" : " (cropped; RSW_CORPUS_FULL=1 for whole images)");
    tu_paths_free(&ps);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corpus),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
