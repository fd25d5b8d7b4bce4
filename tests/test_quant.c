/* test_quant.c - step codes and dead-zone quantization (quant.h, quant.c).
 *
 * Units: a step s = q_code_step(code) is in 1/65536 sample; coefficients
 * are in 1/256 sample (TF_FRAC = 8), so a step is s/256 coefficient LSBs. */
#include "test_util.h"
#include "quant.h"
#include "transform.h"
#include "segment.h"

/* The exact real value of a code, (2048 + mantissa) 2^exponent / 2048. */
static double code_exact(uint16_t v) { return ldexp(2048.0 + (v & 2047), (int)(v >> 11)) / 2048.0; }

static void test_code_step_monotone(void **state) {
    (void)state;
    uint64_t prev = 0;
    double prev_exact = 0;
    for (uint32_t v = 0; v <= 0xFFFF; v++) {
        if (!q_code_valid((uint16_t)v)) {
            assert_true((v >> 11) > Q_MAX_EXP);
            continue;
        }
        uint64_t s = q_code_step((uint16_t)v);
        double ex = code_exact((uint16_t)v);
        assert_true(s >= prev);              /* non-decreasing */
        assert_true(ex > prev_exact);        /* the exact value strictly increases */
        assert_true((double)s <= ex && (double)s > ex - 1.0); /* s = floor(exact) */
        assert_true(s >= 1);
        prev = s;
        prev_exact = ex;
    }
    assert_int_equal(q_code_step(0), 1);
    assert_int_equal(q_code_step(11 << 11), 2048);
    assert_int_equal(q_code_step((16 << 11) | 1024), 98304); /* 1.5 * 65536 */
    assert_true(q_code_valid((Q_MAX_EXP << 11) | 2047));
    assert_false(q_code_valid((Q_MAX_EXP + 1) << 11));
}

/* q_step_code(step) is the smallest code whose exact value is >= step, and
 * that value is within 1/2048 (relative) above step. */
static void check_step(double step) {
    uint16_t v = q_step_code(step);
    assert_true(q_code_valid(v));
    double ex = code_exact(v);
    double want = step < 1.0 ? 1.0 : step;
    double maxex = code_exact((Q_MAX_EXP << 11) | 2047);
    if (want > maxex) { assert_int_equal(v, (Q_MAX_EXP << 11) | 2047); return; }
    if (!(ex >= want)) fail_msg("step %.17g: code %#x has value %.17g < step", step, v, ex);
    if (!(ex <= want * (1.0 + 1.0 / 2048.0))) fail_msg("step %.17g: code %#x value %.17g too far", step, v, ex);
    if (v > 0) assert_true(code_exact((uint16_t)(v - 1)) < want); /* smallest */
    /* for integer steps the truncated step is >= the request too */
    if (step >= 1.0 && step == floor(step)) {
        assert_true((double)q_code_step(v) >= step);
        assert_true((double)q_code_step(v) <= step * (1.0 + 1.0 / 2048.0));
    }
}

static void test_step_code(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 30);
    /* every integer step up to 70000, then log-uniform doubles */
    for (uint32_t s = 1; s <= 70000; s++) check_step(s);
    for (int i = 0; i < 200000; i++) check_step(exp2(40.0 * tu_unif(&r)));
    /* exact code values map to themselves */
    for (uint32_t v = 0; v <= ((Q_MAX_EXP << 11) | 2047); v += 37) {
        uint16_t c = (uint16_t)v;
        if (code_exact(c) > 1.0 || c == 0) {
            uint16_t back = q_step_code(code_exact(c));
            /* codes below exponent 0 mantissa 0 have equal values near 1 */
            assert_true(code_exact(back) == code_exact(c));
        }
    }
    /* clamps */
    assert_int_equal(q_step_code(0.0), 0);
    assert_int_equal(q_step_code(-5.0), 0);
    assert_int_equal(q_step_code(0.5), 0);
    assert_int_equal(q_step_code(NAN), 0);
    assert_int_equal(q_step_code(1e300), (Q_MAX_EXP << 11) | 2047);
    /* monotone in the request */
    uint16_t prev = 0;
    for (double s = 1.0; s < 1e9; s *= 1.0001) {
        uint16_t v = q_step_code(s);
        assert_true(v >= prev);
        prev = v;
    }
}

/* theta 32 (rounding) and rho 0: |dequant(quant(c)) - c| <= step/2 plus
 * the dequantizer's own rounding to a coefficient LSB, i.e.
 * 512 |err| <= s + 256 (err in LSBs, s in 1/65536); exactly <= step/2 when
 * the step is a whole number of LSBs (s % 256 == 0). */
static void test_roundtrip_error(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 31);
    for (int i = 0; i < 400000; i++) {
        uint16_t code = (uint16_t)tu_below(&r, (26u << 11));
        if (i % 4 == 0) code = (uint16_t)((tu_below(&r, 14) + 8) << 11); /* whole LSBs */
        uint64_t s = q_code_step(code);
        int32_t c = (int32_t)tu_range(&r, -(1 << 26), 1 << 26);
        if (i % 3 == 0) c = (int32_t)tu_range(&r, -3 * (int64_t)s / 256 - 3, 3 * (int64_t)s / 256 + 3); /* near 0 */
        /* stay below saturation */
        if ((double)llabs(c) * 256.0 / (double)s >= Q_MAX_MAG - 1) continue;
        int32_t q = q_quant(c, s, 32);
        int32_t back = q_dequant(q, s, 0);
        int64_t err = llabs((int64_t)back - c);
        if (512 * err > (int64_t)s + 256)
            fail_msg("c = %d, s = %lu: q = %d back = %d, error %ld LSB > step/2 + 1/2", c, (unsigned long)s, q, back, (long)err);
        if (s % 256 == 0 && 512 * err > (int64_t)s)
            fail_msg("c = %d, s = %lu: error %ld LSB > step/2", c, (unsigned long)s, (long)err);
        /* sign symmetry */
        assert_int_equal(q_quant(-c, s, 32), -q);
        assert_int_equal(q_dequant(-q, s, 0), -back);
    }
}

static void test_dead_zone(void **state) {
    (void)state;
    const uint64_t s = 256 * 10; /* 10 coefficient LSBs */
    /* theta 32 rounds: zero bin |c| < 5, then bins of 10 */
    assert_int_equal(q_quant(4, s, 32), 0);
    assert_int_equal(q_quant(5, s, 32), 1);
    assert_int_equal(q_quant(14, s, 32), 1);
    assert_int_equal(q_quant(15, s, 32), 2);
    /* theta 0 truncates: zero bin |c| < 10 (twice as wide as the others'
     * half-width each side) */
    assert_int_equal(q_quant(9, s, 0), 0);
    assert_int_equal(q_quant(10, s, 0), 1);
    assert_int_equal(q_quant(-19, s, 0), -1);
    assert_int_equal(q_quant(-20, s, 0), -2);
    /* theta 22 (the encoder's): zero for |c| < (1 - 22/64) step = 6.5625 */
    for (int theta = 0; theta <= 63; theta++) {
        double z = (1.0 - theta / 64.0) * 10.0; /* first nonzero |c| >= z */
        for (int32_t c = 0; c <= 40; c++) {
            int32_t q = q_quant(c, s, theta);
            int32_t want = (int32_t)floor(c / 10.0 + theta / 64.0);
            assert_int_equal(q, want);
            if (c < z) assert_int_equal(q, 0);
            else assert_true(q >= 1);
            assert_int_equal(q_quant(-c, s, theta), -q);
        }
    }
    /* monotone in c for every theta */
    for (int theta = 0; theta <= 63; theta += 7) {
        int32_t prev = q_quant(-5000, 777, theta);
        for (int32_t c = -5000; c <= 5000; c++) {
            int32_t q = q_quant(c, 777, theta);
            assert_true(q >= prev);
            assert_true(q - prev <= 1 + 256 / 777);
            prev = q;
        }
    }
    /* zero stays zero; the reconstruction offset moves nonzero values
     * outward by rho/64 of a step */
    assert_int_equal(q_dequant(0, s, 40), 0);
    assert_int_equal(q_dequant(1, s, 0), 10);
    assert_int_equal(q_dequant(1, s, 32), 15);
    assert_int_equal(q_dequant(-3, s, 32), -35);
    assert_int_equal(q_dequant(1, s, -32), 5);
    /* saturation */
    assert_int_equal(q_quant(INT32_MAX / 2, 1, 32), Q_MAX_MAG);
    assert_int_equal(q_quant(-(INT32_MAX / 2), 1, 32), -Q_MAX_MAG);
    assert_true(q_dequant(Q_MAX_MAG, q_code_step((Q_MAX_EXP << 11) | 2047), 63) == INT32_MAX / 4);
}

/* The residual quantizer's division by 2D + 1 as a multiplication
 * (resid_line_prepare) equals the division for every dividend below 2^20
 * and every D the format allows (0 .. 65535: here a spread of them, with
 * the extremes), and the slow path above 2^20 too. */
static void test_resid_divider(void **state) {
    (void)state;
    static const int32_t Ds[] = {0, 1, 2, 3, 4, 5, 7, 8, 15, 16, 17, 100, 255, 1000, 4095, 32767, 65534, 65535};
    for (size_t k = 0; k < sizeof Ds / sizeof Ds[0]; k++) {
        resid_line ln;
        resid_line_prepare(&ln, 1, 1, 0, Ds[k], 65535, 0);
        int64_t step = 2 * (int64_t)Ds[k] + 1;
        for (int64_t v = -(1 << 20); v <= (1 << 20) + 5; v++) {
            int64_t a = (v < 0 ? -v : v) + Ds[k], want = a / step;
            if (v < 0) want = -want;
            if (resid_units(&ln, v) != want)
                fail_msg("D %d v %lld: %d, want %lld", Ds[k], (long long)v, resid_units(&ln, v), (long long)want);
        }
    }
}

/* The gradient regions of a residual line (JPEG-LS's: 0 for |d| <= D,
 * then 1..4 by the thresholds t, signed as d), from resid_line_prepare's
 * table, for depths 1..16 and max errors up to where the table stops. */
static void test_resid_regions(void **state) {
    (void)state;
    static const int32_t Ds[] = {0, 1, 2, 3, 8, 17, 100, 106, 107, 143, 144, 1000};
    int tables = 0;
    for (int bits = 1; bits <= 16; bits++)
        for (size_t k = 0; k < sizeof Ds / sizeof Ds[0]; k++) {
            int32_t D = Ds[k], maxv = (int32_t)((1u << bits) - 1);
            resid_line ln;
            resid_line_prepare(&ln, 8, 1, 0, D, maxv, 1);
            int32_t fa = ((maxv < 4095 ? maxv : 4095) + 128) >> 8;
            int32_t t0 = fa + 2 + 3 * D, t1 = 4 * fa + 3 + 5 * D, t2 = 17 * fa + 4 + 7 * D;
            assert_int_equal(ln.t[0], t0);
            assert_int_equal(ln.t[1], t1);
            assert_int_equal(ln.t[2], t2);
            assert_int_equal(ln.region_max, t2 <= RESID_REGION_MAX ? t2 : 0);
            if (!ln.region_max) continue;
            tables++;
            for (int32_t d = -ln.region_max; d <= ln.region_max; d++) {
                int32_t a = d < 0 ? -d : d;
                int want = a <= D ? 0 : a < t0 ? 1 : a < t1 ? 2 : a < t2 ? 3 : 4;
                if (d < 0) want = -want;
                if (ln.region[d + ln.region_max] != want)
                    fail_msg("bits %d D %d d %d: region %d, want %d", bits, D, d, ln.region[d + ln.region_max], want);
            }
        }
    assert_true(tables > 100);   /* most lines have a table */
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_code_step_monotone),
        cmocka_unit_test(test_resid_divider),
        cmocka_unit_test(test_resid_regions),
        cmocka_unit_test(test_step_code),
        cmocka_unit_test(test_roundtrip_error),
        cmocka_unit_test(test_dead_zone),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
