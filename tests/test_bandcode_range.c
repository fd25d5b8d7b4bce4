/* test_bandcode_range.c - the largest LL residuals through the value coder.
 *
 * bc_encode_ll codes MED residuals q - pred with the same value coder as
 * bc_encode_band.  With |q| <= Q_MAX_MAG (what q_quant produces) a residual
 * reaches 2 Q_MAX_MAG = 2^26 - 2, whose Exp-Golomb length k = 25 needed
 * BC_MAXK >= 25 (it was 24, and the decoder desynchronised silently); a 2x1
 * LL band {Q_MAX_MAG, -Q_MAX_MAG} must come back exactly, or give an honest
 * error. */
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
    bc_ctx_init(c, 1);
    bc_encode_ll(&e, c, 6, q, 2, 1, scr);
    rc_enc_finish(&e);
    rc_dec d;
    rc_dec_init(&d, e.buf, e.len);
    bc_ctx_init(c, 1);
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
