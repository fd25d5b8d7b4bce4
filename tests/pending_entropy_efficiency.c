/* pending_entropy_efficiency.c - NOT BUILT BY THE MAKEFILE (pending a
 * decision on the probability estimator; changing it changes the format).
 *
 * Requirement: one adaptive context coding i.i.d. bits with P(1) = 0.05
 * costs within 3 % of the entropy.  Measured 3.27 % over.  The range coder
 * itself is within 0.05 % of the ideal code length of its model (asserted
 * in test_entropy.c); the excess is the two-rate estimator: P(0) = mean of
 * a fast (rate 2^-4) and a slow (2^-7) estimate.  Model cost over entropy
 * for other rates (same stream, computed offline):
 *     fast/slow 4/7: 3.22 %   5/7: 2.14 %   4/8: 2.50 %   5/8: 1.55 %
 *               6/8: 1.02 %   5/9: 1.24 %
 * (at p = 0.01: 4/7 8.3 %, 5/8 4.3 %).  Whether slower rates lose on real,
 * non-stationary band data has to be measured on the corpus.
 *
 * Build and run (from the repository top, after `make`):
 *   cc -Iinclude -Isrc/lib -Itests -D_POSIX_C_SOURCE=200809L -O2 \
 *      tests/pending_entropy_efficiency.c libsrsw.a -lcmocka -lz -lm -pthread \
 *      -o build/pending_entropy_efficiency && ./build/pending_entropy_efficiency */
#include "test_util.h"
#include "entropy.h"

static void test_p005_within_3_percent(void **state) {
    (void)state;
    srsw_mem mem;
    mem_init(&mem, NULL, 0);
    tu_rng r;
    tu_seed(&r, 13);
    enum { N = 1000000 };
    uint8_t *bits = malloc(N);
    assert_non_null(bits);
    size_t ones = 0;
    for (size_t i = 0; i < N; i++) { bits[i] = tu_unif(&r) < 0.05; ones += bits[i]; }
    double p1 = (double)ones / N;
    double h = -(double)N * (p1 * log2(p1) + (1 - p1) * log2(1 - p1));
    rc_enc e;
    rc_enc_init(&e, &mem);
    rc_prob p;
    rc_prob_init(&p, 1);
    for (size_t i = 0; i < N; i++) rc_enc_bit(&e, &p, bits[i]);
    rc_enc_finish(&e);
    double ratio = 8.0 * (double)e.len / h;
    print_message("p = 0.05: %zu bytes, %.2f %% over the entropy\n", e.len, 100 * (ratio - 1));
    assert_true(ratio <= 1.03);
    rc_enc_free(&e);
    free(bits);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_p005_within_3_percent)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
