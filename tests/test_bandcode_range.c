/* pending_bandcode_ll_range.c - regression test (was pending; fixed).
 *
 * bc_encode_ll codes MED residuals q - pred with the same value coder as
 * bc_encode_band.  With |q| <= Q_MAX_MAG (what q_quant produces) a residual
 * reaches 2 Q_MAX_MAG = 2^26 - 2, whose Exp-Golomb length k = 25 exceeds
 * BC_MAXK = 24: the encoder writes 25 prefix ones (no terminator, then
 * k - 1 = 24 raw bits), the decoder stops the prefix at 24 and desyncs.
 * Nothing reports it (bc_encode_ll is void); decoding "succeeds" with wrong
 * values.  Not reachable through srsw_encode with today's step choices
 * (LL indices stay far below 2^24), but the internal contract is broken:
 * either clamp/limit LL indices to |q| <= Q_MAX_MAG / 2, or let the value
 * coder take k up to 25 (or return an error).
 *
 * Minimal reproducer: a 2x1 LL band {Q_MAX_MAG, -Q_MAX_MAG} decodes as
 * {Q_MAX_MAG, -1}.
 *
 * Build and run (from the repository top, after `make`):
 *   cc -Iinclude -Isrc/lib -Itests -D_POSIX_C_SOURCE=200809L -O1 -g \
 *      tests/pending_bandcode_ll_range.c libsrsw.a -lcmocka -lz -lm -pthread \
 *      -o build/pending_bandcode_ll_range && ./build/pending_bandcode_ll_range */
#include "test_util.h"
#include "bandcode.h"
#include "quant.h"

static void test_ll_extreme_residual(void **state) {
    (void)state;
    srsw_mem mem;
    mem_init(&mem, NULL, 0);
    int32_t q[2] = {Q_MAX_MAG, -Q_MAX_MAG}, scr[2], out[2] = {0, 0};
    bc_ctx *c = malloc(sizeof *c);
    assert_non_null(c);
    rc_enc e;
    rc_enc_init(&e, &mem);
    bc_ctx_init(c);
    bc_encode_ll(&e, c, 6, q, 2, 1, scr);
    rc_enc_finish(&e);
    rc_dec d;
    rc_dec_init(&d, e.buf, e.len);
    bc_ctx_init(c);
    int rc = bc_decode_ll(&d, c, 6, out, 2, 1);
    print_message("rc %d, decoded {%d, %d}, want {%d, %d}\n", rc, out[0], out[1], q[0], q[1]);
    /* either an honest error or the right values */
    if (rc == SRSW_OK) {
        assert_int_equal(out[0], q[0]);
        assert_int_equal(out[1], q[1]);
    }
    rc_enc_free(&e);
    free(c);
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_ll_extreme_residual)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
