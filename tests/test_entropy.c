/* test_entropy.c - the binary range coder (entropy.c): round trips of
 * adaptive bits with skewed probabilities, bypass bits and long runs; the
 * decoder on truncated data (never reads out of bounds, reports overrun);
 * coding efficiency on a p = 0.05 stream. */
#include "test_util.h"
#include "entropy.h"

/* One coded symbol: an adaptive bit in context ctx (ctx >= 0) or nbits
 * bypass bits (ctx < 0). */
typedef struct sym { int ctx; uint32_t value; int nbits; } sym;

static srsw_mem g_mem;
static int g_version;  /* of the probability estimator: each group runs with 1 and with 2 */
static int setup_v1(void **state) { (void)state; g_version = 1; mem_init(&g_mem, NULL, 0); return 0; }
static int setup_v2(void **state) { (void)state; g_version = 2; mem_init(&g_mem, NULL, 0); return 0; }

/* Encode syms; returns a malloc'd copy of exactly the coded bytes (so that
 * ASan sees any read past them) and its length. */
static uint8_t *encode_syms(const sym *s, size_t n, int nctx, size_t *len) {
    rc_enc e;
    rc_enc_init(&e, &g_mem);
    rc_prob *p = malloc((size_t)(nctx ? nctx : 1) * sizeof *p);
    assert_non_null(p);
    rc_prob_init(p, (size_t)nctx, g_version);
    for (size_t i = 0; i < n; i++) {
        if (s[i].ctx >= 0) rc_enc_bit(&e, &p[s[i].ctx], (int)s[i].value);
        else rc_enc_bypass(&e, s[i].value, s[i].nbits);
    }
    rc_enc_finish(&e);
    assert_false(e.failed);
    *len = e.len;
    uint8_t *out = malloc(e.len ? e.len : 1);
    assert_non_null(out);
    if (e.len) memcpy(out, e.buf, e.len);
    rc_enc_free(&e);
    free(p);
    return out;
}

/* Decode n symbols from buf; returns the number that match s. */
static size_t decode_syms(const sym *s, size_t n, int nctx, const uint8_t *buf, size_t len, rc_dec *d) {
    rc_dec_init(d, buf, len);
    rc_prob *p = malloc((size_t)(nctx ? nctx : 1) * sizeof *p);
    assert_non_null(p);
    rc_prob_init(p, (size_t)nctx, g_version);
    size_t ok = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t v = s[i].ctx >= 0 ? (uint32_t)rc_dec_bit(d, &p[s[i].ctx]) : rc_dec_bypass(d, s[i].nbits);
        if (v == s[i].value && ok == i) ok++;
    }
    free(p);
    return ok;
}

static void roundtrip(const sym *s, size_t n, int nctx, const char *what) {
    size_t len;
    uint8_t *buf = encode_syms(s, n, nctx, &len);
    rc_dec d;
    size_t ok = decode_syms(s, n, nctx, buf, len, &d);
    if (ok != n) fail_msg("%s: symbol %zu of %zu decoded wrong", what, ok, n);
    assert_false(rc_dec_overrun(&d)); /* the coded bytes were enough */
    assert_true(rc_dec_pos(&d) <= len);
    free(buf);
}

static void test_skewed_contexts(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 10);
    enum { NCTX = 64, N = 200000 };
    double pr[NCTX];
    for (int i = 0; i < NCTX; i++) {
        /* from nearly deterministic to fair, both ways */
        double u = tu_unif(&r);
        pr[i] = i % 4 == 0 ? 0.5 : pow(u, 4.0);
        if (i % 2) pr[i] = 1.0 - pr[i];
    }
    sym *s = malloc(N * sizeof *s);
    assert_non_null(s);
    for (int rep = 0; rep < 4; rep++) {
        for (size_t i = 0; i < N; i++) {
            s[i].ctx = (int)tu_below(&r, NCTX);
            s[i].value = tu_unif(&r) < pr[s[i].ctx];
            s[i].nbits = 0;
        }
        roundtrip(s, N, NCTX, "skewed contexts");
    }
    free(s);
}

static void test_bypass_mixed(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 11);
    enum { N = 100000 };
    sym *s = malloc(N * sizeof *s);
    assert_non_null(s);
    for (size_t i = 0; i < N; i++) {
        if (tu_below(&r, 3) == 0) {
            s[i].ctx = -1;
            s[i].nbits = 1 + (int)tu_below(&r, 31); /* 1..31 bits */
            s[i].value = tu_u32(&r) & ((1u << s[i].nbits) - 1);
        } else {
            s[i].ctx = (int)tu_below(&r, 4);
            s[i].value = tu_unif(&r) < (s[i].ctx == 0 ? 0.02 : s[i].ctx == 1 ? 0.98 : 0.4);
            s[i].nbits = 0;
        }
    }
    roundtrip(s, N, 4, "mixed adaptive and bypass");
    /* bypass only, including all-ones and all-zeros values */
    for (size_t i = 0; i < N; i++) {
        s[i].ctx = -1;
        s[i].nbits = 1 + (int)(i % 31);
        uint32_t mask = (1u << s[i].nbits) - 1;
        s[i].value = i % 5 == 0 ? mask : i % 5 == 1 ? 0 : (tu_u32(&r) & mask);
    }
    roundtrip(s, N, 0, "bypass only");
    free(s);
}

static void test_long_runs(void **state) {
    (void)state;
    enum { N = 1000000 };
    sym *s = malloc(N * sizeof *s);
    assert_non_null(s);
    /* all zeros, all ones, and long runs alternating: the probability
     * saturates at its clamp and the coder must carry correctly */
    for (int pattern = 0; pattern < 4; pattern++) {
        for (size_t i = 0; i < N; i++) {
            s[i].ctx = 0;
            s[i].nbits = 0;
            if (pattern == 0) s[i].value = 0;
            else if (pattern == 1) s[i].value = 1;
            else if (pattern == 2) s[i].value = (i / 100000) & 1;
            else s[i].value = (i % 5000) == 4999; /* rare ones after long runs */
        }
        roundtrip(s, N, 1, pattern == 0 ? "run of zeros" : pattern == 1 ? "run of ones" : "runs");
    }
    /* all-ones bypass: low keeps growing, carries propagate through 0xFF */
    for (size_t i = 0; i < N / 10; i++) { s[i].ctx = -1; s[i].nbits = 8; s[i].value = 0xFF; }
    roundtrip(s, N / 10, 0, "bypass 0xFF run");
    free(s);
}

static void test_empty_and_tiny(void **state) {
    (void)state;
    size_t len;
    uint8_t *buf = encode_syms(NULL, 0, 0, &len);
    assert_true(len <= 8);
    rc_dec d;
    rc_dec_init(&d, buf, len);
    assert_false(rc_dec_overrun(&d));
    free(buf);
    sym one = {0, 1, 0};
    roundtrip(&one, 1, 1, "one bit");
    sym b1 = {-1, 1, 1};
    roundtrip(&b1, 1, 0, "one bypass bit");
}

/* Truncated input: decoding as many symbols as were coded never reads past
 * the buffer (the copy is exactly `cut` bytes, so ASan catches a read), the
 * symbols up to the cut can still come out right, and overrun is set. */
static void test_truncated(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 12);
    enum { N = 20000 };
    sym *s = malloc(N * sizeof *s);
    assert_non_null(s);
    for (size_t i = 0; i < N; i++) {
        s[i].ctx = i % 7 == 0 ? -1 : (int)(i % 3);
        s[i].nbits = s[i].ctx < 0 ? 5 : 0;
        s[i].value = s[i].ctx < 0 ? (tu_u32(&r) & 31) : (tu_unif(&r) < 0.3);
    }
    size_t len;
    uint8_t *full = encode_syms(s, N, 3, &len);
    assert_true(len > 100);
    size_t cuts[] = {0, 1, 2, 3, 4, 5, len / 3, len / 2, len - 5, len - 1};
    for (size_t k = 0; k < sizeof cuts / sizeof cuts[0]; k++) {
        size_t cut = cuts[k];
        uint8_t *part = malloc(cut ? cut : 1);
        assert_non_null(part);
        memcpy(part, full, cut);
        rc_dec d;
        size_t ok = decode_syms(s, N, 3, cut ? part : NULL, cut, &d);
        assert_true(rc_dec_pos(&d) <= cut);
        assert_true(rc_dec_overrun(&d));
        if (cut <= 5) assert_true(ok < N);
        /* what the first half of the bytes holds still decodes */
        if (cut == len / 2) assert_true(ok > N / 4);
        free(part);
    }
    /* the decoder also survives garbage */
    for (int rep = 0; rep < 20; rep++) {
        size_t n = tu_below(&r, 64);
        uint8_t *g = malloc(n ? n : 1);
        for (size_t i = 0; i < n; i++) g[i] = (uint8_t)tu_u32(&r);
        rc_dec d;
        (void)decode_syms(s, 2000, 3, g, n, &d);
        assert_true(rc_dec_pos(&d) <= n);
        assert_true(rc_dec_overrun(&d));
        free(g);
    }
    free(full);
    free(s);
}

/* Ideal code length, in bits, of the bits under the coder's own adaptive
 * model: before each bit, P(0) = mean of the fast and slow estimates (in
 * 1/65536; in version 1 clamped to [64, 65536 - 64] as the coder does), as
 * entropy.h documents; the library updates the state. */
static double model_bits(const sym *s, size_t n) {
    rc_enc e;
    rc_enc_init(&e, &g_mem);
    rc_prob p;
    rc_prob_init(&p, 1, g_version);
    double bits = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t q = ((uint32_t)p.fast + p.slow) >> 1;
        if (g_version == 1 && q < 64) q = 64;
        if (g_version == 1 && q > 65536 - 64) q = 65536 - 64;
        double p0 = q / 65536.0;
        bits -= log2(s[i].value ? 1.0 - p0 : p0);
        rc_enc_bit(&e, &p, (int)s[i].value);
    }
    rc_enc_free(&e);
    return bits;
}

/* One adaptive context, i.i.d. bits.  Two separate questions:
 *   - the range coder itself: coded size within 0.5 % (+ 64 bits of flush)
 *     of the ideal code length under its adaptive model;
 *   - the model: coded size against the empirical entropy of the bits.
 *     Version 1's rates (fast 2^-3, slow 2^-6) were chosen on the
 *     corpus, where real band statistics are far from stationary: they beat
 *     2^-4/2^-7 by about 3 % BD-rate and 2^-5/2^-8 by about 10 %.  On an
 *     i.i.d. source that costs 6.6 % at p = 0.05 (measured), which is what
 *     is bounded here (< 8 %, and < 4 % at p = 0.2 and 0.5).  Version 2's
 *     counted start and slower final rates (2^-4, 2^-8) do better here. */
#define EFF_TOL_P05 1.08
static void test_efficiency(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 13);
    const double ps[] = {0.05, 0.2, 0.5};
    for (size_t k = 0; k < sizeof ps / sizeof ps[0]; k++) {
        enum { N = 1000000 };
        sym *s = malloc(N * sizeof *s);
        assert_non_null(s);
        size_t ones = 0;
        for (size_t i = 0; i < N; i++) {
            s[i].ctx = 0; s[i].nbits = 0;
            s[i].value = tu_unif(&r) < ps[k];
            ones += s[i].value;
        }
        double p1 = (double)ones / N;
        double hbits = -(double)N * (p1 * log2(p1) + (1 - p1) * log2(1 - p1));
        double mbits = model_bits(s, N);
        size_t len;
        uint8_t *buf = encode_syms(s, N, 1, &len);
        double ratio = 8.0 * (double)len / hbits;
        print_message("p = %.2f: %zu bytes; %.2f %% over the entropy (%.0f bits), %.3f %% over the model's "
                      "ideal length (%.0f bits)\n",
                      ps[k], len, 100.0 * (ratio - 1), hbits, 100.0 * (8.0 * (double)len / mbits - 1), mbits);
        assert_true(8.0 * (double)len <= 1.005 * mbits + 64);
        assert_true(ratio < (k == 0 ? EFF_TOL_P05 : 1.04));
        assert_true(ratio > 0.99); /* cannot beat the entropy by more than noise */
        rc_dec d;
        assert_int_equal(decode_syms(s, N, 1, buf, len, &d), N);
        free(buf);
        free(s);
    }
    /* bypass bits cost one bit each */
    enum { NB = 100000 };
    sym *s = malloc(NB * sizeof *s);
    assert_non_null(s);
    for (size_t i = 0; i < NB; i++) { s[i].ctx = -1; s[i].nbits = 16; s[i].value = tu_u32(&r) & 0xFFFF; }
    size_t len;
    uint8_t *buf = encode_syms(s, NB, 0, &len);
    assert_true(len >= 2 * (size_t)NB && len <= 2 * (size_t)NB + 8);
    free(buf);
    free(s);
}

/* The coder is deterministic and the output does not depend on how the
 * allocation grows. */
static void test_deterministic(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 14);
    enum { N = 50000 };
    sym *s = malloc(N * sizeof *s);
    assert_non_null(s);
    for (size_t i = 0; i < N; i++) { s[i].ctx = (int)(i % 2); s[i].nbits = 0; s[i].value = tu_unif(&r) < 0.1; }
    size_t l1, l2;
    uint8_t *a = encode_syms(s, N, 2, &l1), *b = encode_syms(s, N, 2, &l2);
    assert_int_equal(l1, l2);
    assert_memory_equal(a, b, l1);
    free(a); free(b); free(s);
    assert_int_equal(g_mem.in_use, 0);
}

/* Version 2's estimator: a context's state counts its decisions up to
 * RC_STATE_V2_LAST; the rates are those of the formula of entropy.h, and
 * the first decision moves both estimates half way.  Version 1's state
 * never changes. */
static void test_estimator_states(void **state) {
    (void)state;
    for (int st = 0; st < 256; st++) {
        int k = 0;
        while ((2 << k) <= st + 2) k++;
        int fast = st == RC_STATE_V1 ? 3 : k < 4 ? k : 4, slow = st == RC_STATE_V1 ? 6 : k < 8 ? k : 8;
        uint32_t mf = rc_mul[st] & 0xFFFF, ms = rc_mul[st] >> 16;
        if (mf != 1u << (16 - fast) || ms != 1u << (16 - slow))
            fail_msg("state %d: multipliers %u %u, want rates %d %d", st, mf, ms, fast, slow);
    }
    rc_prob p;
    rc_prob_init(&p, 1, 2);
    assert_int_equal(p.state, 0);
    prob_update(&p, 0);
    /* half way to RC_P_MAX */
    assert_int_equal(p.fast, 32768 + (RC_P_MAX - 32768) / 2);
    assert_int_equal(p.slow, 32768 + (RC_P_MAX - 32768) / 2);
    assert_int_equal(p.p0, (p.fast + p.slow) >> 1);
    assert_int_equal(p.state, 1);
    rc_prob_init(&p, 1, 2);
    prob_update(&p, 1);
    assert_int_equal(p.fast, 32768 - (32768 - RC_P_MIN) / 2);
    for (int i = 0; i < 1000; i++) prob_update(&p, i % 3 == 0);
    assert_int_equal(p.state, RC_STATE_V2_LAST);
    /* long runs never pass the targets, and P(0) is the plain mean (no
     * clamp) on the way; the floor shifts reach RC_P_MIN exactly, and end
     * within 2^rate - 1 of RC_P_MAX (rates 4 and 8 at the end) */
    for (int bit = 0; bit < 2; bit++) {
        rc_prob_init(&p, 1, 2);
        for (int i = 0; i < 5000; i++) {
            prob_update(&p, bit);
            if (p.fast < RC_P_MIN || p.fast > RC_P_MAX || p.slow < RC_P_MIN || p.slow > RC_P_MAX)
                fail_msg("run of %d: estimates %u %u left [%d, %d]", bit, p.fast, p.slow, RC_P_MIN, RC_P_MAX);
            assert_int_equal(p.p0, (p.fast + p.slow) >> 1);
        }
        if (bit) {
            assert_int_equal(p.fast, RC_P_MIN);
            assert_int_equal(p.slow, RC_P_MIN);
        } else {
            assert_in_range(p.fast, RC_P_MAX - 15, RC_P_MAX);
            assert_in_range(p.slow, RC_P_MAX - 255, RC_P_MAX);
        }
    }
    rc_prob_init(&p, 1, 1);
    prob_update(&p, 1);
    assert_int_equal(p.state, RC_STATE_V1);
    assert_int_equal(p.fast, 32768 - (32768 >> 3));
    assert_int_equal(p.slow, 32768 - (32768 >> 6));
}

int main(void) {
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_skewed_contexts),
        cmocka_unit_test(test_bypass_mixed),
        cmocka_unit_test(test_long_runs),
        cmocka_unit_test(test_empty_and_tiny),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_efficiency),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_estimator_states),
    };
    int failed = cmocka_run_group_tests_name("estimator v1", tests, setup_v1, NULL);
    return failed + cmocka_run_group_tests_name("estimator v2", tests, setup_v2, NULL);
}
