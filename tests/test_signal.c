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
 *     crashes (damage gives SRSW_ECRC / SRSW_ECORRUPT);
 *   - srsw_curve_encode_within: fewer points, every original point within
 *     the distance of the decoded polyline (checked here against every
 *     segment), the kept points re-encoded at the file's bound give the
 *     same file;
 *   - detail coordinates (HEAD byte 13): paper's and orthonormal for every
 *     rule, 1..3 channels, awkward lengths: lossless exact, bounded within
 *     the bound, lossy decodes, info.coords as asked, every level; auto
 *     (orthonormal when lossy up to 24 bits, the smaller when bounded);
 *     orthonormal above 24 bits refused; HEADs patched to coords 2, coords
 *     with prediction or above 24 bits are SRSW_ECORRUPT; every LEVL
 *     boundary of orthonormal files decodes within its bound. */
#include "test_util.h"
#include "subdiv.h"
#include "container.h"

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
    o.method = 3;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    o.method = SRSW_METHOD_AUTO;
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

/* ---- predictive files (spec 17.6) ---- */

/* Kinds of test signal: 0 the smooth wave, 1 full-scale noise (errors
 * near 2^depth), 2 channels that follow channel 0 (the difference mode),
 * 3 a constant at the lower or upper end of the range (the clamps). */
static int32_t *make_kind(int kind, uint32_t len, uint32_t C, uint32_t depth, tu_rng *r) {
    if (kind == 0) return make_signal(len, C, depth, r);
    int32_t *s = malloc((size_t)len * C * sizeof *s);
    assert_non_null(s);
    const int64_t lo = -((int64_t)1 << (depth - 1)), hi = ((int64_t)1 << (depth - 1)) - 1;
    for (uint32_t i = 0; i < len; i++)
        for (uint32_t c = 0; c < C; c++) {
            int64_t v = kind == 1 ? tu_range(r, lo, hi)
                      : kind == 3 ? ((i / 7 + c) % 2 ? hi : lo)
                      : c == 0 ? (int64_t)llround(ldexp(sin(0.01 * i), (int)depth - 2)) : s[(size_t)i * C] + tu_range(r, -3, 3);
            s[(size_t)i * C + c] = (int32_t)(v < lo ? lo : v > hi ? hi : v);
        }
    return s;
}

static size_t encode_method(const srsw_signal *sig, int method, int32_t D, uint32_t tile, uint8_t **buf, int32_t *bound) {
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    o.max_error = D; o.method = method; o.tile_length = tile;
    size_t n = 0;
    int rc = srsw_signal_encode(sig, &o, NULL, 0, NULL, buf, &n, bound);
    if (rc) print_message("method %d len %u C %u depth %u D %d: %d\n", method, sig->length, sig->channels, sig->bit_depth, D, rc);
    assert_int_equal(rc, SRSW_OK);
    return n;
}

static void pred_roundtrip(int kind, uint32_t len, uint32_t C, uint32_t depth, int32_t D, tu_rng *r) {
    srsw_signal sig = {C, len, depth, make_kind(kind, len, C, depth, r), 0, NULL};
    uint8_t *buf; int32_t bound;
    size_t n = encode_method(&sig, SRSW_METHOD_PREDICT, D, 700, &buf, &bound);
    srsw_signal out; srsw_signal_info info;
    assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL), SRSW_OK);
    assert_int_equal(out.length, len);
    assert_int_equal(out.channels, C);
    assert_true(info.block_length >= 16);
    assert_int_equal(info.levels, 0);
    int64_t err = max_diff(sig.samples, out.samples, (size_t)len * C);
    assert_true(err <= D);
    assert_int_equal(err, bound);
    assert_int_equal(info.level_bound[1], bound);
    srsw_signal_free(NULL, &out, NULL, 0);
    assert_int_equal(srsw_signal_decode(buf, n, 1, NULL, NULL, &out, NULL, NULL, NULL), SRSW_EINVAL);
    /* auto keeps the smaller of prediction and the pyramid */
    uint8_t *b2, *b3; int32_t bd;
    size_t na = encode_method(&sig, SRSW_METHOD_AUTO, D, 700, &b2, &bd);
    size_t ns = encode_method(&sig, SRSW_METHOD_SUBDIV, D, 700, &b3, &bd);
    assert_true(na <= n && na <= ns);
    srsw_free(NULL, b2); srsw_free(NULL, b3);
    srsw_free(NULL, buf);
    free(sig.samples);
}

static void test_predictive(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 11);
    static const uint32_t lens[] = {1, 2, 5, 16, 17, 300, 701, 2500};
    static const uint32_t depths[] = {8, 16, 24, 32};
    static const int32_t Ds[] = {0, 1, 3, 40, 1 << 20};
    for (int kind = 0; kind < 4; kind++)
        for (size_t li = 0; li < sizeof lens / sizeof lens[0]; li++)
            for (size_t di = 0; di < 4; di++) {
                uint32_t C = 1 + (uint32_t)((kind + li + di) % 4);
                for (size_t k = 0; k < sizeof Ds / sizeof Ds[0]; k++)
                    if (k == 0 || (li + k) % 2) pred_roundtrip(kind, lens[li], C, depths[di], Ds[k], &r);
            }
    pred_roundtrip(2, 999, 7, 16, 0, &r);   /* more channels than the classes */
    /* a closed curve of three contours */
    for (int32_t D = 0; D <= 5; D += 5) {
        uint32_t starts[3] = {0, 40, 41};
        srsw_signal sig = {2, 300, 20, make_kind(0, 300, 2, 20, &r), 3, starts};
        srsw_signal_options o;
        srsw_signal_options_default(&o);
        o.kind = SRSW_KIND_CURVE; o.closed = 1; o.max_error = D; o.method = SRSW_METHOD_PREDICT;
        uint8_t *buf; size_t n; int32_t bound;
        assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, &bound), SRSW_OK);
        srsw_signal out; srsw_signal_info info;
        assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL), SRSW_OK);
        assert_true(info.block_length > 0 && info.closed && info.kind == SRSW_KIND_CURVE);
        assert_int_equal(out.pieces, 3);
        assert_int_equal(out.piece_start[1], 40);
        assert_int_equal(out.piece_start[2], 41);
        assert_true(max_diff(sig.samples, out.samples, 600) <= D);
        srsw_signal_free(NULL, &out, NULL, 0);
        srsw_free(NULL, buf);
        free(sig.samples);
    }
}

/* Rewrite the tile CRCs, the stream digest and every chunk CRC of a
 * signal file, so that damage reaches the parsers behind them. */
static void fix_crcs(uint8_t *b, size_t n) {
    size_t pos = 8, head = 0;
    uint32_t pieces = 0, digest = 0;
    for (int pass = 0; pass < 2; pass++, pos = 8)
        while (pos + 12 <= n) {
            uint32_t len = rd32(b + pos);
            if ((uint64_t)len + 12 > n - pos) break;
            uint8_t *d = b + pos + 8;
            if (!memcmp(b + pos + 4, "HEAD", 4)) { head = pos + 8; pieces = rd32(d + 5); }
            if (!memcmp(b + pos + 4, "LEVL", 4) && pass == 0 && len >= 5 + 8 * (uint64_t)pieces) {
                size_t off = 5 + 8 * (size_t)pieces;
                for (uint32_t k = 0; k < pieces && off + rd32(d + 5 + 8 * k) <= len; k++) {
                    uint32_t l = rd32(d + 5 + 8 * k);
                    wr32(d + 9 + 8 * k, srsw_crc32(0, d + off, l));
                    off += l;
                    uint8_t c4[4];
                    wr32(c4, rd32(d + 9 + 8 * k));
                    digest = srsw_crc32(digest, c4, 4);
                }
            }
            if (pass == 1) {
                if (!memcmp(b + pos + 4, "LEVL", 4) && len >= 5) wr32(d + 1, digest);
                if (pos + 8 == head) wr32(d + 28, digest);
                wr32(d + len, srsw_crc32(srsw_crc32(0, b + pos + 4, 4), d, len));
            }
            pos += 12 + (size_t)len;
        }
}

static int decode_check(const uint8_t *p, size_t n, uint32_t depth) {
    srsw_signal out;
    int rc = srsw_signal_decode(p, n, 0, NULL, NULL, &out, NULL, NULL, NULL);
    assert_true(rc <= 0 && rc >= SRSW_EBOUND);
    if (out.samples)
        for (size_t i = 0; i < (size_t)out.length * out.channels; i++)
            assert_true(out.samples[i] >= -((int64_t)1 << (depth - 1)) && out.samples[i] < ((int64_t)1 << (depth - 1)));
    srsw_signal_free(NULL, &out, NULL, 0);
    return rc;
}

/* Prefixes, flipped bits behind valid CRCs, and bad HEAD fields. */
static void test_predictive_damage(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 12);
    srsw_signal sig = {2, 900, 16, make_kind(2, 900, 2, 16, &r), 0, NULL};
    uint8_t *buf; int32_t bound;
    size_t n = encode_method(&sig, SRSW_METHOD_PREDICT, 0, 300, &buf, &bound);
    for (size_t cut = 0; cut < n; cut++) {
        srsw_signal out;
        assert_int_equal(srsw_signal_decode(buf, cut, 0, NULL, NULL, &out, NULL, NULL, NULL), SRSW_ETRUNCATED);
        /* the pieces present are exact, the others zeros */
        for (uint32_t i = 0; out.samples && i < 1800; i++)
            assert_true(out.samples[i] == 0 || out.samples[i] == sig.samples[i]);
        srsw_signal_free(NULL, &out, NULL, 0);
    }
    uint8_t *p = malloc(n);
    for (size_t i = 8; i < n; i++)
        for (int bit = 0; bit < 8; bit += 3) {
            memcpy(p, buf, n);
            p[i] ^= (uint8_t)(1u << bit);
            fix_crcs(p, n);
            decode_check(p, n, 16);
        }
    /* HEAD fields: 8 + 8 is the HEAD data; flags at 21 (no residual bit; an unknown bit),
     * levels at 18, the block length at 32 */
    const size_t H = 16;
    struct { size_t at; uint32_t v; } bad[] = {{H + 21, 4}, {H + 21, 13}, {H + 18, 1}, {H + 32, 15}, {H + 32, 301}};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        memcpy(p, buf, n);
        if (bad[k].at == H + 32) wr32(p + bad[k].at, bad[k].v);   /* the block length */
        else p[bad[k].at] = (uint8_t)bad[k].v;
        fix_crcs(p, n);
        srsw_signal out;
        assert_int_equal(srsw_signal_decode(p, n, 0, NULL, NULL, &out, NULL, NULL, NULL), SRSW_ECORRUPT);
        assert_null(out.samples);
    }
    free(p);
    srsw_free(NULL, buf);
    /* a pyramid file claiming prediction is refused */
    n = encode_method(&sig, SRSW_METHOD_SUBDIV, 0, 300, &buf, &bound);
    buf[H + 21] |= 4;
    fix_crcs(buf, n);
    assert_int_equal(decode_check(buf, n, 16), SRSW_ECORRUPT);
    srsw_free(NULL, buf);
    free(sig.samples);
}

/* ---- srsw_curve_encode_within ---------------------------------------------- */

/* Distance of point p to the polyline (closed: with its closing segment)
 * of n points, C channels, checked independently of the library: the
 * minimum over all segments. */
static double poly_distance(const int32_t *p, const int32_t *poly, uint32_t n, uint32_t C, int closed) {
    double best = 1e300;
    uint32_t segs = closed || n == 1 ? n : n - 1;
    for (uint32_t k = 0; k < segs; k++) {
        const int32_t *a = poly + (size_t)k * C, *b = poly + (size_t)((k + 1) % n) * C;
        double ab = 0, ap = 0, d2 = 0;
        for (uint32_t c = 0; c < C; c++) { ab += ((double)b[c] - a[c]) * ((double)b[c] - a[c]); ap += ((double)p[c] - a[c]) * ((double)b[c] - a[c]); }
        double t = ab > 0 ? fmin(1, fmax(0, ap / ab)) : 0;
        for (uint32_t c = 0; c < C; c++) { double v = p[c] - (a[c] + t * ((double)b[c] - a[c])); d2 += v * v; }
        if (sqrt(d2) < best) best = sqrt(d2);
    }
    return best;
}

/* Contours traced in unit steps (a pixel outline: long straight runs)
 * around a square, and a circle sampled finely, with noise of +-noise. */
static int32_t *make_outline(uint32_t C, uint32_t pieces, uint32_t side, int noise, uint32_t *len, uint32_t *start,
                             tu_rng *r) {
    uint32_t n = 0, cap = pieces * (4 * side + 400);
    int32_t *s = calloc((size_t)cap * C, sizeof *s);
    assert_non_null(s);
    for (uint32_t k = 0; k < pieces; k++) {
        start[k] = n;
        uint32_t m = k % 2 ? 300 : 4 * side;
        for (uint32_t i = 0; i < m; i++, n++) {
            double x, y;
            if (!(k % 2)) {   /* the square, one unit a point */
                uint32_t e = i / side, u = i % side;
                x = e == 0 ? u : e == 1 ? side : e == 2 ? side - u : 0;
                y = e == 0 ? 0 : e == 1 ? u : e == 2 ? side : side - u;
                x *= 1000; y *= 1000;
            } else {
                x = 40000 * cos(6.283185307179586 * i / m); y = 40000 * sin(6.283185307179586 * i / m);
            }
            int32_t *q = s + (size_t)n * C;
            q[0] = (int32_t)llround(x + 100000.0 * k) + (int32_t)tu_range(r, -noise, noise);
            q[1] = (int32_t)llround(y) + (int32_t)tu_range(r, -noise, noise);
            for (uint32_t c = 2; c < C; c++) q[c] = (int32_t)(i % 50) * 100;
        }
    }
    *len = n;
    return s;
}

static void within_case(uint32_t C, uint32_t pieces, int closed, int noise, double D, tu_rng *r) {
    uint32_t start[4], len;
    int32_t *pts = make_outline(C, pieces, 200, noise, &len, start, r);
    srsw_signal sig = {C, len, 24, pts, pieces, start};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    o.kind = SRSW_KIND_CURVE; o.closed = closed;
    uint8_t *buf, *kept = malloc(len);
    size_t n;
    double dist;
    assert_int_equal(srsw_curve_encode_within(&sig, &o, D, NULL, 0, NULL, &buf, &n, kept, &dist), SRSW_OK);
    assert_true(dist <= D);
    srsw_signal back;
    srsw_signal_info info;
    assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &back, &info, NULL, NULL), SRSW_OK);
    uint32_t nkept = 0;
    for (uint32_t i = 0; i < len; i++) nkept += kept[i];
    assert_int_equal(back.length, nkept);
    assert_true(back.length < len / 4);            /* straight runs and a smooth circle: few points */
    assert_int_equal(back.pieces > 1 ? back.pieces : 1, pieces);
    /* every original point within D of its contour's decoded polyline */
    for (uint32_t k = 0; k < pieces; k++) {
        uint32_t a = start[k], b = k + 1 < pieces ? start[k + 1] : len;
        uint32_t da = pieces > 1 ? back.piece_start[k] : 0, db = k + 1 < pieces ? back.piece_start[k + 1] : back.length;
        for (uint32_t i = a; i < b; i++)
            assert_true(poly_distance(pts + (size_t)i * C, back.samples + (size_t)da * C, db - da, C, closed) <= dist + 1e-9);
        assert_true(kept[a]);                      /* a contour's first point is kept */
    }
    /* the kept points encoded again at the file's bound: the same points */
    int32_t *sub = malloc((size_t)nkept * C * sizeof *sub);
    uint32_t m = 0, sstart[4];
    for (uint32_t k = 0, i = 0; k < pieces; k++) {
        sstart[k] = m;
        for (uint32_t b = k + 1 < pieces ? start[k + 1] : len; i < b; i++)
            if (kept[i]) memcpy(sub + (size_t)m++ * C, pts + (size_t)i * C, C * sizeof *sub);
    }
    srsw_signal ss = {C, nkept, 24, sub, pieces, sstart};
    o.max_error = info.max_error;
    uint8_t *buf2;
    size_t n2;
    int32_t bound;
    assert_int_equal(srsw_signal_encode(&ss, &o, NULL, 0, NULL, &buf2, &n2, &bound), SRSW_OK);
    assert_int_equal(n2, n);
    assert_memory_equal(buf2, buf, n);
    srsw_free(NULL, buf2);
    free(sub);
    srsw_signal_free(NULL, &back, NULL, 0);
    srsw_free(NULL, buf);
    free(kept); free(pts);
}

static void test_curve_within(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 77);
    within_case(2, 1, 1, 0, 1, &r);        /* exact outline: collinear points dropped at D = 1 */
    within_case(2, 1, 1, 0, 0.25, &r);     /* below a grid unit: the same, the rest lossless */
    within_case(2, 2, 1, 0, 500, &r);
    within_case(2, 2, 1, 3, 2000, &r);     /* noisy, two contours */
    within_case(2, 3, 0, 2, 800, &r);      /* open */
    within_case(3, 2, 1, 1, 1500, &r);     /* x, y, z */
    /* refusals: not a curve, a bound given, no distance */
    uint32_t start[1], len;
    int32_t *pts = make_outline(2, 1, 50, 0, &len, start, &r);
    srsw_signal sig = {2, len, 24, pts, 1, start};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    uint8_t *buf = (uint8_t *)&o;
    size_t n = 1;
    assert_int_equal(srsw_curve_encode_within(&sig, &o, 10, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    assert_null(buf);
    o.kind = SRSW_KIND_CURVE;
    o.max_error = 3;
    assert_int_equal(srsw_curve_encode_within(&sig, &o, 10, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    o.max_error = -1;
    assert_int_equal(srsw_curve_encode_within(&sig, &o, 0, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    assert_int_equal(srsw_curve_encode_within(&sig, &o, -1, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    assert_int_equal(srsw_curve_encode_within(&sig, &o, NAN, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    sig.bit_depth = 4;
    assert_int_equal(srsw_curve_encode_within(&sig, &o, 10, NULL, 0, NULL, &buf, &n, NULL, NULL), SRSW_EINVAL);
    free(pts);
}

/* ---- detail coordinates (spec 17.5): paper's and orthonormal ---------------- */

/* HEAD data at 16 (8 signature, 8 chunk header): 10 bit depth, 13 coords, 21 flags */
enum { SIG_H = 16, SIG_H_DEPTH = 10, SIG_H_COORDS = 13, SIG_H_FLAGS = 21 };

static uint8_t *encode_coords(const srsw_signal *sig, const rule_case *rc, int coords, int method, int32_t D,
                              int quality, size_t *n, int32_t *bound) {
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    o.rule = rc->rule; o.closed = rc->closed; o.max_error = D; o.coords = coords; o.method = method;
    if (quality > 0) o.quality = quality;
    if (rc->closed) o.kind = SRSW_KIND_CURVE;
    else o.tile_length = 300;
    uint8_t *buf = NULL;
    int erc = srsw_signal_encode(sig, &o, NULL, 0, NULL, &buf, n, bound);
    if (erc)
        fail_msg("rule %d closed %d len %u C %u depth %u coords %d method %d D %d: %d (%s)", rc->rule, rc->closed,
                 sig->length, sig->channels, sig->bit_depth, coords, method, D, erc, srsw_strerror(erc));
    return buf;
}

/* The coarse length of the whole signal or curve after K splits. */
static uint32_t coarse_total(const rule_case *rc, uint32_t len, uint32_t K) {
    if (rc->closed) return sd_axis_len(rc->rule, rc->closed, len, K);
    uint32_t expect = 0;
    for (uint32_t s = 0; s < len; s += 300) expect += sd_axis_len(rc->rule, rc->closed, len - s < 300 ? len - s : 300, K);
    return expect;
}

/* One signal in the coordinates asked: lossless exact, D = 3 within 3 with
 * the certified bound measured, lossy decodes; the HEAD says the
 * coordinates asked; every level has the coarse length. */
static void coords_case(const rule_case *rc, uint32_t len, uint32_t C, uint32_t depth, int coords, tu_rng *r) {
    srsw_signal sig = {C, len, depth, make_signal(len, C, depth, r), 0, NULL};
    const uint32_t want = coords == SRSW_SIGNAL_COORDS_ORTHO ? 1 : 0;
    static const int32_t Ds[] = {0, 3, -1};
    for (size_t k = 0; k < 3; k++) {
        const int32_t D = Ds[k];
        size_t n; int32_t bound;
        uint8_t *buf = encode_coords(&sig, rc, coords, D >= 0 ? SRSW_METHOD_SUBDIV : SRSW_METHOD_AUTO, D, 60, &n,
                                     &bound);
        srsw_signal out; srsw_signal_info info;
        int drc = srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL);
        if (drc) fail_msg("decode rule %d closed %d len %u coords %d D %d: %d", rc->rule, rc->closed, len, coords, D, drc);
        assert_int_equal(out.length, len);
        assert_int_equal(out.channels, C);
        assert_int_equal(info.coords, want);
        assert_int_equal(info.block_length, 0);
        int64_t err = max_diff(sig.samples, out.samples, (size_t)len * C);
        if (D >= 0) {
            if (err > D || err != bound)
                fail_msg("rule %d closed %d len %u C %u depth %u coords %d D %d: error %lld, certified %d", rc->rule,
                         rc->closed, len, C, depth, coords, D, (long long)err, bound);
            assert_true(bound <= D);
            assert_int_equal(info.level_bound[info.segments], bound);
        } else {
            assert_int_equal(bound, -1);
            assert_true(err < ((int64_t)1 << (depth - 1)));
        }
        srsw_signal_free(NULL, &out, NULL, 0);
        for (uint32_t K = 1; K <= info.levels; K++) {
            assert_int_equal(srsw_signal_decode(buf, n, K, NULL, NULL, &out, NULL, NULL, NULL), SRSW_OK);
            assert_int_equal(out.length, coarse_total(rc, len, K));
            srsw_signal_free(NULL, &out, NULL, 0);
        }
        srsw_free(NULL, buf);
    }
    free(sig.samples);
}

static void test_coords_roundtrip(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 1750);
    static const uint32_t lens[] = {1, 5, 17, 100, 1000, 4099};
    static const uint32_t depths[] = {8, 16, 24};
    for (size_t k = 0; k < NRULES; k++)
        for (uint32_t C = 1; C <= 3; C++)
            for (size_t li = 0; li < sizeof lens / sizeof lens[0]; li++) {
                uint32_t depth = depths[(k + C + li) % 3];
                coords_case(&k_rules[k], lens[li], C, depth, SRSW_SIGNAL_COORDS_PAPER, &r);
                coords_case(&k_rules[k], lens[li], C, depth, SRSW_SIGNAL_COORDS_ORTHO, &r);
            }
}

/* Auto: orthonormal for lossy files of up to 24 bits, the paper's above;
 * bounded files the smaller of both; orthonormal asked above 24 bits is
 * refused, as are unknown values. */
static void test_coords_auto_and_refusals(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 1751);
    for (size_t k = 0; k < NRULES; k++)
        for (uint32_t depth = 8; depth <= 32; depth += 8) {
            srsw_signal sig = {2, 700, depth, make_signal(700, 2, depth, &r), 0, NULL};
            size_t n; int32_t bound;
            uint8_t *buf = encode_coords(&sig, &k_rules[k], SRSW_SIGNAL_COORDS_AUTO, SRSW_METHOD_AUTO, -1, 0, &n, &bound);
            srsw_signal out; srsw_signal_info info;
            assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL), SRSW_OK);
            assert_int_equal(info.coords, depth <= 24 ? 1 : 0);
            srsw_signal_free(NULL, &out, NULL, 0);
            srsw_free(NULL, buf);
            /* bounded: auto is no larger than either */
            size_t na, np, no;
            srsw_free(NULL, encode_coords(&sig, &k_rules[k], SRSW_SIGNAL_COORDS_AUTO, SRSW_METHOD_SUBDIV, 2, 0, &na, &bound));
            srsw_free(NULL, encode_coords(&sig, &k_rules[k], SRSW_SIGNAL_COORDS_PAPER, SRSW_METHOD_SUBDIV, 2, 0, &np, &bound));
            if (depth <= 24) {
                srsw_free(NULL, encode_coords(&sig, &k_rules[k], SRSW_SIGNAL_COORDS_ORTHO, SRSW_METHOD_SUBDIV, 2, 0, &no, &bound));
                assert_true(na <= np && na <= no);
            } else {
                assert_int_equal(na, np);
            }
            /* orthonormal asked for more than 24 bits */
            srsw_signal_options o;
            srsw_signal_options_default(&o);
            o.rule = k_rules[k].rule; o.closed = k_rules[k].closed;
            if (o.closed) o.kind = SRSW_KIND_CURVE;
            o.coords = SRSW_SIGNAL_COORDS_ORTHO;
            for (int32_t D = -1; D <= 1; D++) {
                o.max_error = D;
                buf = NULL;
                assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL),
                                 depth > 24 ? SRSW_EINVAL : SRSW_OK);
                srsw_free(NULL, buf);
            }
            free(sig.samples);
        }
    int32_t s[40] = {0};
    srsw_signal sig = {1, 40, 16, s, 0, NULL};
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    assert_int_equal(o.coords, SRSW_SIGNAL_COORDS_AUTO);
    uint8_t *buf; size_t n;
    o.coords = 3;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    o.coords = -1;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    o.coords = SRSW_SIGNAL_COORDS_AUTO;
    o.reserved[1] = 1;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_EINVAL);
    /* predictive files have no details: coords asked or not, 0 */
    o.reserved[1] = 0;
    o.coords = SRSW_SIGNAL_COORDS_ORTHO; o.max_error = 0; o.method = SRSW_METHOD_PREDICT;
    assert_int_equal(srsw_signal_encode(&sig, &o, NULL, 0, NULL, &buf, &n, NULL), SRSW_OK);
    srsw_signal out; srsw_signal_info info;
    assert_int_equal(srsw_signal_decode(buf, n, 0, NULL, NULL, &out, &info, NULL, NULL), SRSW_OK);
    assert_true(info.block_length > 0);
    assert_int_equal(info.coords, 0);
    srsw_signal_free(NULL, &out, NULL, 0);
    srsw_free(NULL, buf);
}

/* A patched HEAD (CRCs fixed): coords 1 with prediction, coords 2, coords
 * 1 above 24 bits are corrupt; decode gives no signal and says so. */
static void expect_corrupt_head(const uint8_t *file, size_t n, size_t at, uint8_t v, size_t at2, uint8_t v2) {
    uint8_t *p = malloc(n);
    assert_non_null(p);
    memcpy(p, file, n);
    p[SIG_H + at] = v;
    if (at2) p[SIG_H + at2] = v2;
    fix_crcs(p, n);
    srsw_signal out; srsw_signal_info info;
    int rc = srsw_signal_decode(p, n, 0, NULL, NULL, &out, &info, NULL, NULL);
    if (rc != SRSW_ECORRUPT) fail_msg("HEAD byte %zu = %u (and %zu = %u): %d, not SRSW_ECORRUPT", at, v, at2, v2, rc);
    assert_null(out.samples);
    srsw_signal_free(NULL, &out, NULL, 0);
    free(p);
}

static void test_coords_bad_head(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 1752);
    srsw_signal sig = {2, 500, 16, make_signal(500, 2, 16, &r), 0, NULL};
    const rule_case cubic = {SRSW_RULE_CUBIC, 0};
    size_t n; int32_t bound;
    /* the unpatched files decode, and a rewritten CRC alone changes nothing */
    uint8_t *ortho = encode_coords(&sig, &cubic, SRSW_SIGNAL_COORDS_ORTHO, SRSW_METHOD_SUBDIV, 1, 0, &n, &bound);
    assert_int_equal(ortho[SIG_H + SIG_H_COORDS], 1);
    fix_crcs(ortho, n);
    assert_int_equal(decode_check(ortho, n, 16), SRSW_OK);
    expect_corrupt_head(ortho, n, SIG_H_COORDS, 2, 0, 0);
    expect_corrupt_head(ortho, n, SIG_H_COORDS, 255, 0, 0);
    expect_corrupt_head(ortho, n, SIG_H_DEPTH, 25, 0, 0);               /* coords 1 with 25 bits */
    expect_corrupt_head(ortho, n, SIG_H_DEPTH, 32, 0, 0);
    expect_corrupt_head(ortho, n, SIG_H_FLAGS, ortho[SIG_H + SIG_H_FLAGS] | 4, 0, 0);   /* and prediction */
    /* the paper's file with coords set decodes (to other values: not checked) */
    uint8_t *paper = encode_coords(&sig, &cubic, SRSW_SIGNAL_COORDS_PAPER, SRSW_METHOD_SUBDIV, 1, 0, &n, &bound);
    assert_int_equal(paper[SIG_H + SIG_H_COORDS], 0);
    uint8_t *p = malloc(n);
    memcpy(p, paper, n);
    p[SIG_H + SIG_H_COORDS] = 1;
    fix_crcs(p, n);
    decode_check(p, n, 16);
    free(p);
    expect_corrupt_head(paper, n, SIG_H_COORDS, 2, 0, 0);
    expect_corrupt_head(paper, n, SIG_H_COORDS, 1, SIG_H_DEPTH, 25);
    srsw_free(NULL, paper);
    srsw_free(NULL, ortho);
    /* a predictive file claiming orthonormal coordinates */
    uint8_t *pred;
    n = encode_method(&sig, SRSW_METHOD_PREDICT, 0, 300, &pred, &bound);
    assert_int_equal(pred[SIG_H + SIG_H_COORDS], 0);
    expect_corrupt_head(pred, n, SIG_H_COORDS, 1, 0, 0);
    srsw_free(NULL, pred);
    /* a 32-bit paper's file claiming them */
    free(sig.samples);
    sig = (srsw_signal){1, 300, 32, make_signal(300, 1, 32, &r), 0, NULL};
    uint8_t *deep = encode_coords(&sig, &cubic, SRSW_SIGNAL_COORDS_AUTO, SRSW_METHOD_SUBDIV, -1, 50, &n, &bound);
    assert_int_equal(deep[SIG_H + SIG_H_DEPTH], 32);
    assert_int_equal(deep[SIG_H + SIG_H_COORDS], 0);
    expect_corrupt_head(deep, n, SIG_H_COORDS, 1, 0, 0);
    srsw_free(NULL, deep);
    free(sig.samples);
}

/* Every LEVL boundary (and a byte either side) of orthonormal files, lossy
 * and bounded, signals in tiles and a closed curve: a signal of the full
 * length, SRSW_ETRUNCATED, the bound of the segments complete; every
 * level renders. */
static void test_coords_prefixes(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 1753);
    static const rule_case rules[] = {{SRSW_RULE_CUBIC, 0}, {SRSW_RULE_DLG, 1}, {SRSW_RULE_FABER, 0}};
    for (size_t k = 0; k < 3; k++)
        for (int32_t D = -1; D <= 2; D += 3) {
            const uint32_t len = 1500, C = 2;
            srsw_signal sig = {C, len, 24, make_signal(len, C, 24, &r), 0, NULL};
            size_t n; int32_t bound;
            uint8_t *buf = encode_coords(&sig, &rules[k], SRSW_SIGNAL_COORDS_ORTHO, SRSW_METHOD_SUBDIV, D, 70, &n, &bound);
            size_t cuts[64], nc = 0, pos = 8;
            while (pos + 12 <= n && nc + 3 <= 64) {
                uint32_t l = rd32(buf + pos);
                pos += 12 + (size_t)l;
                if (!memcmp(buf + pos - l - 8, "LEVL", 4)) { cuts[nc++] = pos - 1; cuts[nc++] = pos; cuts[nc++] = pos + 1; }
            }
            assert_true(nc >= 6);
            uint32_t last_done = 0, segs = 0;
            for (size_t i = 0; i < nc; i++) {
                size_t cut = cuts[i] < n ? cuts[i] : n;
                srsw_signal out; srsw_signal_info info;
                int rc = srsw_signal_decode(buf, cut, 0, NULL, NULL, &out, &info, NULL, NULL);
                assert_int_equal(rc, cut == n ? SRSW_OK : SRSW_ETRUNCATED);
                assert_non_null(out.samples);
                assert_int_equal(out.length, len);
                assert_int_equal(info.coords, 1);
                assert_true(info.segments_complete >= last_done);
                last_done = info.segments_complete;
                segs = info.segments;
                for (size_t j = 0; j < (size_t)len * C; j++)
                    assert_true(out.samples[j] >= -(1 << 23) && out.samples[j] < (1 << 23));
                if (D >= 0 && info.segments_complete >= 1) {
                    int64_t e = max_diff(sig.samples, out.samples, (size_t)len * C);
                    assert_true(e <= info.level_bound[info.segments_complete]);
                }
                srsw_signal_free(NULL, &out, NULL, 0);
                for (uint32_t K = 1; K <= info.levels; K++) {
                    rc = srsw_signal_decode(buf, cut, K, NULL, NULL, &out, NULL, NULL, NULL);
                    assert_int_equal(rc, cut == n ? SRSW_OK : SRSW_ETRUNCATED);
                    assert_int_equal(out.length, coarse_total(&rules[k], len, K));
                    srsw_signal_free(NULL, &out, NULL, 0);
                }
            }
            assert_int_equal(last_done, segs);
            srsw_free(NULL, buf);
            free(sig.samples);
        }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_lossless_and_bounded),
        cmocka_unit_test(test_lossy_quality),
        cmocka_unit_test(test_prefixes_and_damage),
        cmocka_unit_test(test_predictive),
        cmocka_unit_test(test_predictive_damage),
        cmocka_unit_test(test_curve_within),
        cmocka_unit_test(test_coords_roundtrip),
        cmocka_unit_test(test_coords_auto_and_refusals),
        cmocka_unit_test(test_coords_bad_head),
        cmocka_unit_test(test_coords_prefixes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
