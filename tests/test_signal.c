/* test_signal.c - srsw_signal_encode / srsw_signal_decode, every rule open
 * and closed, 1..4 channels, lengths of every class (shorter than a split,
 * both parities, several tiles), 8..32-bit samples:
 *   - lossless gives the samples back exactly; --max-error D keeps every
 *     sample within D and the certified bound is the measured one;
 *   - lossy files decode, with an error that shrinks with quality;
 *   - level K gives the pieces' coarse lengths; every prefix of a file
 *     decodes (SRSW_ETRUNCATED) without reading out of bounds, and the
 *     bound after the coarse segments is what the HEAD says;
 *   - bad arguments and image files are refused; a flipped byte never
 *     crashes (damage gives SRSW_ECRC / SRSW_ECORRUPT). */
#include "test_util.h"
#include "subdiv.h"

typedef struct rule_case { int rule, closed; } rule_case;
static const rule_case k_rules[] = {{SRSW_RULE_CUBIC, 0}, {SRSW_RULE_CUBIC, 1}, {SRSW_RULE_CHAIKIN, 0},
                                    {SRSW_RULE_CHAIKIN, 1}, {SRSW_RULE_FABER, 0}, {SRSW_RULE_FABER, 1},
                                    {SRSW_RULE_DLG, 1}};
#define NRULES (sizeof k_rules / sizeof k_rules[0])

/* A smooth wave plus noise and a jump, per channel. */
static int32_t *make_signal(uint32_t len, uint32_t C, uint32_t depth, tu_rng *r) {
    int32_t *s = malloc((size_t)len * C * sizeof *s);
    assert_non_null(s);
    double amp = ldexp(1.0, (int)depth - 2);
    int64_t lo = -((int64_t)1 << (depth - 1)), hi = ((int64_t)1 << (depth - 1)) - 1;
    for (uint32_t i = 0; i < len; i++)
        for (uint32_t c = 0; c < C; c++) {
            double v = amp * sin(0.05 * i * (c + 1)) + (i > len / 2 ? amp / 3 : 0) + (tu_unif(r) - 0.5) * amp / 50;
            int64_t q = (int64_t)llround(v);
            s[(size_t)i * C + c] = (int32_t)(q < lo ? lo : q > hi ? hi : q);
        }
    return s;
}

static int64_t max_diff(const int32_t *a, const int32_t *b, size_t n) {
    int64_t m = 0;
    for (size_t i = 0; i < n; i++) { int64_t d = llabs((int64_t)a[i] - b[i]); if (d > m) m = d; }
    return m;
}

static void roundtrip(const rule_case *rc, uint32_t len, uint32_t C, uint32_t depth, int32_t D, tu_rng *r) {
    srsw_signal sig = {C, len, depth, make_signal(len, C, depth, r), 0, NULL};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    o.rule = rc->rule; o.closed = rc->closed; o.max_error = D; o.tile_length = 300;
    if (rc->closed) o.kind = SRSW_KIND_CURVE;
    uint8_t *buf; size_t n; int32_t bound;
    int erc = srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, &bound);
    if (erc) print_message("rule %d closed %d len %u C %u depth %u D %d: %d\n", rc->rule, rc->closed, len, C, depth, D, erc);
    assert_int_equal(erc, SRSW_OK);
    assert_int_equal(srsw_file_kind(buf, n), o.kind);
    srsw_signal out; srsw_signal_info info;
    assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL), SRSW_OK);
    assert_int_equal(out.length, len);
    assert_int_equal(out.channels, C);
    assert_true(info.complete);
    int64_t err = max_diff(sig.samples, out.samples, (size_t)len * C);
    if (D >= 0) {
        assert_true(err <= D);
        assert_int_equal(err, bound);
        assert_int_equal(info.level_bound[info.segments], bound);
    }
    srsw_signal_free(NULL, &out, NULL, 0);
    /* every level: the coarse lengths */
    for (uint32_t K = 1; K <= info.levels; K++) {
        assert_int_equal(srsw_signal_decode(buf, n, K, NULL, NULL, &out, NULL, NULL, NULL), SRSW_OK);
        uint32_t expect = 0;
        if (o.kind == SRSW_KIND_CURVE) expect = sd_axis_len(rc->rule, rc->closed, len, K);
        else for (uint32_t s = 0; s < len; s += 300) expect += sd_axis_len(rc->rule, rc->closed, len - s < 300 ? len - s : 300, K);
        assert_int_equal(out.length, expect);
        srsw_signal_free(NULL, &out, NULL, 0);
    }
    assert_int_equal(srsw_signal_decode(buf, n, info.levels + 1, NULL, NULL, &out, NULL, NULL, NULL), SRSW_EINVAL);
    srsw_free(NULL, buf);
    free(sig.samples);
}

static void test_lossless_and_bounded(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 7);
    static const uint32_t lens[] = {1, 2, 5, 8, 9, 10, 17, 64, 299, 300, 301, 1001};
    for (size_t k = 0; k < NRULES; k++)
        for (size_t li = 0; li < sizeof lens / sizeof lens[0]; li++) {
            uint32_t C = 1 + (uint32_t)((k + li) % 4);
            uint32_t depth = (uint32_t[]){8, 16, 24, 32}[(k + li) % 4];
            roundtrip(&k_rules[k], lens[li], C, depth, 0, &r);
            roundtrip(&k_rules[k], lens[li], C, depth, 3, &r);
            roundtrip(&k_rules[k], lens[li], C, depth, 40, &r);
        }
}

static void test_lossy_quality(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 8);
    for (size_t k = 0; k < NRULES; k++) {
        srsw_signal sig = {2, 4000, 16, make_signal(4000, 2, 16, &r), 0, NULL};
        size_t last_n = 0;
        int64_t last_err = -1;
        for (int q = 30; q <= 90; q += 30) {
            srsw_signal_options o;
            srsw_signal_options_default(&o);
            o.rule = k_rules[k].rule; o.closed = k_rules[k].closed; o.quality = q;
            uint8_t *buf; size_t n;
            assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_OK);
            srsw_signal out;
            assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, NULL, NULL, NULL), SRSW_OK);
            int64_t err = max_diff(sig.samples, out.samples, 8000);
            assert_true(n > last_n);                      /* more quality, more bytes */
            assert_true(last_err < 0 || err <= last_err); /* and no larger error */
            last_n = n; last_err = err;
            srsw_signal_free(NULL, &out, NULL, 0);
            srsw_free(NULL, buf);
        }
        free(sig.samples);
    }
}

/* Every prefix decodes or says why; the bound of the coarse part holds. */
static void test_prefixes_and_damage(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 9);
    srsw_signal sig = {2, 700, 16, make_signal(700, 2, 16, &r), 0, NULL};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    o.max_error = 2; o.tile_length = 256;
    srsw_metadata m = {SRSW_META_TEXT, "k", (const uint8_t *)"hello", 5};
    uint8_t *buf; size_t n;
    assert_int_equal(srsw_signal_encode(&sig, &o, &m, 1, NULL, &buf, &n, NULL), SRSW_OK);
    srsw_signal out; srsw_signal_info info;
    srsw_metadata *mo; size_t mn;
    assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, &mo, &mn), SRSW_OK);
    assert_int_equal(mn, 1);
    assert_memory_equal(mo[0].data, "hello", 5);
    srsw_signal_free(NULL, &out, mo, mn);
    srsw_free(NULL, buf);
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_OK);
    for (size_t cut = 0; cut < n; cut++) {
        uint8_t *p = malloc(cut ? cut : 1);
        memcpy(p, buf, cut);
        int rc = srsw_signal_decode(p, cut, 0, NULL, NULL, &out, &info, NULL, NULL);
        assert_true(rc == SRSW_ETRUNCATED);
        if (out.samples) {
            assert_int_equal(out.length, 700);
            if (info.segments_complete >= 1) {
                int64_t e = max_diff(sig.samples, out.samples, 1400);
                assert_true(e <= info.level_bound[info.segments_complete]);
            }
        }
        srsw_signal_free(NULL, &out, NULL, 0);
        free(p);
    }
    /* one flipped bit anywhere: never a crash, and an error or the same data */
    for (size_t i = 0; i < n; i += 3) {
        uint8_t *p = malloc(n);
        memcpy(p, buf, n);
        p[i] ^= (uint8_t)(1u << (i % 8));
        int rc = srsw_signal_decode(p, n, 0, NULL, NULL, &out, NULL, NULL, NULL);
        assert_true(rc != SRSW_OK);   /* every byte is under a CRC (no ancillary chunk here) */
        srsw_signal_free(NULL, &out, NULL, 0);
        free(p);
    }
    srsw_free(NULL, buf);
    free(sig.samples);
}

static void test_refusals(void **state) {
    (void)state;
    int32_t s[20] = {0};
    srsw_signal sig = {1, 20, 16, s, 0, NULL};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    uint8_t *buf; size_t n;
    o.rule = SRSW_RULE_DLG;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);  /* open DLG */
    srsw_signal_options_default(&o);
    s[3] = 40000;   /* outside 16 bits */
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    s[3] = 0;
    sig.bit_depth = 7;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    sig.bit_depth = 16;
    o.reserved[0] = 1;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    o.reserved[0] = 0;
    uint32_t starts[2] = {0, 25};
    sig.pieces = 2; sig.piece_start = starts; o.kind = SRSW_KIND_CURVE;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    starts[1] = 10;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_OK);
    /* limits before allocation */
    srsw_decode_options d;
    srsw_decode_options_default(&d);
    d.max_pixels = 19;
    srsw_signal out;
    assert_int_equal(srsw_signal_decode(buf, n, 0, &d, NULL, &out, NULL, NULL, NULL), SRSW_ELIMIT);
    assert_null(out.samples);
    srsw_decode_options_default(&d);
    assert_int_equal(srsw_signal_decode(buf, n, 0, &d, NULL, &out, NULL, NULL, NULL), SRSW_OK);
    assert_int_equal(out.pieces, 2);
    assert_int_equal(out.piece_start[1], 10);
    srsw_signal_free(NULL, &out, NULL, 0);
    /* the image decoder refuses a signal file */
    srsw_image img;
    assert_int_equal(srsw_decode(buf, n, NULL, NULL, 0, &img), SRSW_EUNSUPPORTED);
    srsw_free(NULL, buf);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_lossless_and_bounded),
        cmocka_unit_test(test_lossy_quality),
        cmocka_unit_test(test_prefixes_and_damage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
