/* test_checkasm.c - every DSP kernel variant against the C reference, bit
 * for bit (after dav1d's checkasm).
 *
 * For every table this processor runs (srsw_dsp_all), every kernel is
 * called on random inputs with the reference beside it: every odd line
 * length 9..301 and some large ones, lane counts and row counts that are
 * and are not multiples of the vector width, buffers at odd offsets (no
 * alignment), values spread over the whole clamp range, the extremes
 * +-vmax among them, for both clamps (TF_VMAX32 of format version 2 at
 * depths up to 12, where the int32 kernels run, and TF_VMAX).
 *
 * `test_checkasm --bench` instead prints nanoseconds per output value for
 * each kernel and variant (a 1024-sample tile level's worth of work; for
 * store_row, per pixel of 8-bit RGB). */
#include <time.h>
#include "test_util.h"
#include "dsp/dsp.h"
#include "quant.h"

static srsw_mem g_mem;
static tf_cache g_tc;
static const srsw_dsp *g_v[8];
static int g_nv;

static int setup(void **state) {
    (void)state;
    mem_init(&g_mem, NULL, 0);
    tf_cache_init(&g_tc, &g_mem);
    g_nv = srsw_dsp_all(g_v, 8);
    return 0;
}

static int teardown(void **state) {
    (void)state;
    tf_cache_free(&g_tc);
    return 0;
}

/* Values over the whole range: mostly moderate, some huge, some extremes. */
static void fill(tu_rng *r, int32_t *v, size_t n, int32_t vmax) {
    for (size_t i = 0; i < n; i++) {
        uint32_t k = tu_below(r, 16);
        if (k == 0) v[i] = vmax;
        else if (k == 1) v[i] = -vmax;
        else if (k == 2) v[i] = 0;
        else if (k < 6) v[i] = (int32_t)tu_range(r, -vmax, vmax);
        else v[i] = (int32_t)tu_range(r, -(1 << 20), 1 << 20);
    }
}

static void expect_same(const int32_t *a, const int32_t *b, size_t n, const char *what, const char *variant,
                        uint32_t m, size_t lanes) {
    for (size_t i = 0; i < n; i++)
        if (a[i] != b[i])
            fail_msg("%s %s, m %u lanes %zu: value %zu is %d, the C reference gives %d", variant, what, m, lanes, i,
                     b[i], a[i]);
}

static const int32_t vmaxes[2] = {TF_VMAX32, TF_VMAX};

static void lengths(uint32_t *ms, int *count) {
    int n = 0;
    for (uint32_t m = 9; m <= 301; m += 2) ms[n++] = m;
    ms[n++] = 1025; ms[n++] = 2049; ms[n++] = 4097;
    *count = n;
}

static void test_synth(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 1);
    uint32_t ms[200];
    int nm;
    lengths(ms, &nm);
    const size_t lane_counts[] = {1, 3, 8, 13, 40};
    for (int mi = 0; mi < nm; mi++) {
        const tf_line *t = tf_cache_get(&g_tc, ms[mi]);
        assert_non_null(t);
        for (int vi = 0; vi < 2; vi++)
            for (size_t li = 0; li < sizeof lane_counts / sizeof lane_counts[0]; li++) {
                size_t lanes = lane_counts[li];
                if (ms[mi] > 400 && lanes > 8) continue;
                size_t off = tu_below(&r, 4);
                int32_t *c = malloc((t->n * lanes + 4) * 4), *e = malloc((t->e * lanes + 4) * 4);
                int32_t *xr = malloc((t->m * lanes + 8) * 4), *xv = malloc((t->m * lanes + 8) * 4);
                assert_true(c && e && xr && xv);
                fill(&r, c + off, t->n * lanes, vmaxes[vi]);
                fill(&r, e + off, t->e * lanes, vmaxes[vi]);
                srsw_dsp_c.synth_lanes(t, c + off, e + off, xr, lanes, 0, t->m, vmaxes[vi]);
                for (int v = 1; v < g_nv; v++) {
                    memset(xv, 0x55, (t->m * lanes + 8) * 4);
                    g_v[v]->synth_lanes(t, c + off, e + off, xv + off, lanes, 0, t->m, vmaxes[vi]);
                    expect_same(xr, xv + off, t->m * lanes, "synth_lanes", g_v[v]->name, t->m, lanes);
                }
                /* a strip of rows (the C reference too): rows i0 .. i1 - 1 of
                 * the whole, from the start of the output */
                for (int v = 0; v < g_nv; v++) {
                    uint32_t i0 = (uint32_t)tu_below(&r, t->m), i1 = i0 + 1 + (uint32_t)tu_below(&r, t->m - i0);
                    memset(xv, 0x55, (t->m * lanes + 8) * 4);
                    g_v[v]->synth_lanes(t, c + off, e + off, xv + off, lanes, i0, i1, vmaxes[vi]);
                    expect_same(xr + (size_t)i0 * lanes, xv + off, (size_t)(i1 - i0) * lanes, "synth_lanes strip",
                                g_v[v]->name, t->m, lanes);
                    /* nothing written past the strip */
                    assert_int_equal(xv[off + (size_t)(i1 - i0) * lanes], 0x55555555);
                }
                if (lanes == 1) {
                    srsw_dsp_c.synth_row(t, c + off, e + off, xr, vmaxes[vi]);
                    for (int v = 1; v < g_nv; v++) {
                        memset(xv, 0x55, (t->m + 8) * 4);
                        g_v[v]->synth_row(t, c + off, e + off, xv + off, vmaxes[vi]);
                        expect_same(xr, xv + off, t->m, "synth_row", g_v[v]->name, t->m, 1);
                        /* exactly m values written */
                        assert_int_equal(xv[off + t->m], 0x55555555);
                    }
                }
                free(c); free(e); free(xr); free(xv);
            }
    }
    print_message("synth: %d variant(s) beyond C checked over %d lengths\n", g_nv - 1, nm);
}

static void test_from_ortho(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 2);
    uint32_t ms[200];
    int nm;
    lengths(ms, &nm);
    for (int mi = 0; mi < nm; mi++) {
        const tf_line *t = tf_cache_get(&g_tc, ms[mi]);
        assert_non_null(t);
        const tf_ldl *fs[2] = {&t->fp, &t->fq};
        for (int fi = 0; fi < 2; fi++)
            for (int vi = 0; vi < 2; vi++) {
                const tf_ldl *f = fs[fi];
                /* along lanes */
                size_t lanes = 1 + tu_below(&r, 24), off = tu_below(&r, 4), n = f->n * lanes;
                int32_t *a = malloc((n + 4) * 4), *b = malloc((n + 4) * 4);
                assert_true(a && b);
                fill(&r, a + off, n, vmaxes[vi]);
                memcpy(b + off, a + off, n * 4);
                srsw_dsp_c.from_ortho_lanes(f, a + off, lanes, vmaxes[vi]);
                for (int v = 1; v < g_nv; v++) {
                    int32_t *bb = malloc((n + 4) * 4);
                    assert_non_null(bb);
                    memcpy(bb + off, b + off, n * 4);
                    g_v[v]->from_ortho_lanes(f, bb + off, lanes, vmaxes[vi]);
                    expect_same(a + off, bb + off, n, "from_ortho_lanes", g_v[v]->name, f->n, lanes);
                    free(bb);
                }
                free(a); free(b);
                /* along rows, at a stride with padding */
                uint32_t rows = 1 + tu_below(&r, 40);  /* blocks of 16 and of 8, and the rest */
                size_t stride = f->n + tu_below(&r, 5), total = stride * rows + 4;
                a = malloc(total * 4); b = malloc(total * 4);
                int32_t *tmp = malloc(16 * (size_t)f->n * 4);
                assert_true(a && b && tmp);
                fill(&r, a, total, vmaxes[vi]);
                memcpy(b, a, total * 4);
                srsw_dsp_c.from_ortho_rows(f, a + off, stride, rows, vmaxes[vi], tmp);
                for (int v = 1; v < g_nv; v++) {
                    int32_t *bb = malloc(total * 4);
                    assert_non_null(bb);
                    memcpy(bb, b, total * 4);
                    g_v[v]->from_ortho_rows(f, bb + off, stride, rows, vmaxes[vi], tmp);
                    /* the padding between rows too: untouched */
                    expect_same(a, bb, total, "from_ortho_rows", g_v[v]->name, f->n, rows);
                    free(bb);
                }
                free(a); free(b); free(tmp);
            }
    }
}

static void test_dequant(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 3);
    for (int it = 0; it < 400; it++) {
        size_t n = 1 + tu_below(&r, 300), off = tu_below(&r, 4);
        int32_t *q = malloc((n + 4) * 4), *a = malloc((n + 4) * 4), *b = malloc((n + 4) * 4);
        assert_true(q && a && b);
        for (size_t i = 0; i < n; i++) {
            uint32_t k = tu_below(&r, 8);
            /* runs of zeros, small values, the largest magnitudes */
            q[off + i] = k < 4 ? 0 : k < 7 ? (int32_t)tu_range(&r, -40, 40) : (int32_t)tu_range(&r, -Q_MAX_MAG, Q_MAX_MAG);
        }
        uint16_t code = (uint16_t)(tu_below(&r, Q_MAX_EXP + 1) << 11 | tu_below(&r, 2048));
        int rho = (int)tu_range(&r, -128, 127);   /* the header's int8 */
        int32_t vmax = vmaxes[it & 1];
        srsw_dsp_c.dequant(q + off, n, q_code_step(code), rho, vmax, a);
        for (int v = 1; v < g_nv; v++) {
            g_v[v]->dequant(q + off, n, q_code_step(code), rho, vmax, b + off);
            expect_same(a, b + off, n, "dequant", g_v[v]->name, code, n);
        }
        /* in place (the decoder's last level): every variant, the reference too */
        for (int v = 0; v < g_nv; v++) {
            memcpy(b + off, q + off, n * sizeof *b);
            g_v[v]->dequant(b + off, n, q_code_step(code), rho, vmax, b + off);
            expect_same(a, b + off, n, "dequant in place", g_v[v]->name, code, n);
        }
        free(q); free(a); free(b);
    }
}

/* Output samples: every channel count, with and without the colour
 * transform, every depth class, values past both ends of the range. */
static void test_store_row(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 6);
    const int32_t maxvs[] = {255, 127, 1023, 4095, 65535};
    for (int it = 0; it < 600; it++) {
        uint32_t C = 1 + tu_below(&r, 4);
        int colour = C >= 3 && tu_below(&r, 2);
        int32_t maxv = maxvs[tu_below(&r, 5)];
        size_t n = 1 + tu_below(&r, 70), bps = maxv < 256 ? 1 : 2;
        int32_t *pl[4];
        for (int c = 0; c < 4; c++) {
            pl[c] = malloc(n * 4);
            assert_non_null(pl[c]);
            for (size_t i = 0; i < n; i++) pl[c][i] = (int32_t)tu_range(&r, -maxv / 2 - 40, maxv + 40);
            /* without the colour transform, values anywhere in the clamp */
            for (size_t i = 0; i < n && !colour; i++)
                if (tu_below(&r, 8) == 0) pl[c][i] = (int32_t)tu_range(&r, -TF_VMAX, TF_VMAX);
        }
        const int32_t *rows[4] = {pl[0], pl[1], pl[2], pl[3]};
        size_t bytes = n * C * bps;
        uint8_t *a = malloc(bytes + 16), *b = malloc(bytes + 16);
        assert_true(a && b);
        memset(a, 0x77, bytes + 16);
        srsw_dsp_c.store_row(rows, n, C, colour, maxv, a);
        for (int v = 1; v < g_nv; v++) {
            memset(b, 0x77, bytes + 16);
            g_v[v]->store_row(rows, n, C, colour, maxv, b);
            /* the same samples, and nothing written past them */
            if (memcmp(a, b, bytes + 16) != 0)
                fail_msg("%s store_row: %zu pixels, %u channels, colour %d, maxv %d differ", g_v[v]->name, n, C,
                         colour, maxv);
        }
        for (int c = 0; c < 4; c++) free(pl[c]);
        free(a); free(b);
    }
}

/* Encoder: into orthonormal coordinates, lanes and rows (values in the
 * ranges the analysis gives). */
static void test_to_ortho(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 5);
    uint32_t ms[200];
    int nm;
    lengths(ms, &nm);
    for (int mi = 0; mi < nm; mi++) {
        const tf_line *t = tf_cache_get(&g_tc, ms[mi]);
        assert_non_null(t);
        const tf_ldl *fs[2] = {&t->fp, &t->fq};
        for (int fi = 0; fi < 2; fi++) {
            const tf_ldl *f = fs[fi];
            uint32_t rows = 1 + tu_below(&r, 19);
            size_t stride = f->n + tu_below(&r, 5), total = stride * rows;
            int32_t *a = malloc(total * 4), *b = malloc(total * 4), *tmp = malloc(8 * (size_t)f->n * 4);
            assert_true(a && b && tmp);
            for (size_t i = 0; i < total; i++) a[i] = (int32_t)tu_range(&r, -(1 << 24), 1 << 24);
            memcpy(b, a, total * 4);
            srsw_dsp_c.to_ortho_rows(f, a, stride, rows, tmp);
            for (int v = 1; v < g_nv; v++) {
                int32_t *bb = malloc(total * 4);
                assert_non_null(bb);
                memcpy(bb, b, total * 4);
                g_v[v]->to_ortho_rows(f, bb, stride, rows, tmp);
                expect_same(a, bb, total, "to_ortho_rows", g_v[v]->name, f->n, rows);
                /* and along lanes: rows of `stride` lanes */
                memcpy(bb, b, total * 4);
                int32_t *cc = malloc(f->n * stride * 4), *dd = malloc(f->n * stride * 4);
                assert_true(cc && dd);
                for (size_t i = 0; i < f->n * stride; i++) cc[i] = dd[i] = (int32_t)tu_range(&r, -(1 << 24), 1 << 24);
                srsw_dsp_c.to_ortho_lanes(f, cc, stride);
                g_v[v]->to_ortho_lanes(f, dd, stride);
                expect_same(cc, dd, f->n * stride, "to_ortho_lanes", g_v[v]->name, f->n, stride);
                free(bb); free(cc); free(dd);
            }
            free(a); free(b); free(tmp);
        }
    }
}

/* Encoder analysis: lanes and rows, inputs in the sample ranges the encoder
 * gives it (8- and 16-bit samples times 2^TF_FRAC, signed chroma). */
static void test_analyze(void **state) {
    (void)state;
    tu_rng r;
    tu_seed(&r, 4);
    uint32_t ms[200];
    int nm;
    lengths(ms, &nm);
    const size_t lane_counts[] = {1, 3, 4, 7, 8, 13, 16, 21, 40};
    for (int mi = 0; mi < nm; mi++) {
        const tf_line *t = tf_cache_get(&g_tc, ms[mi]);
        assert_non_null(t);
        for (size_t li = 0; li < sizeof lane_counts / sizeof lane_counts[0]; li++) {
            size_t lanes = lane_counts[li];
            if (ms[mi] > 400 && lanes > 8) continue;
            int32_t range = tu_below(&r, 2) ? 255 << TF_FRAC : 65535 << TF_FRAC;
            int32_t *x = malloc(t->m * lanes * 4), *c0 = malloc(t->n * lanes * 4), *e0 = malloc(t->e * lanes * 4);
            int32_t *c1 = malloc(t->n * lanes * 4), *e1 = malloc(t->e * lanes * 4);
            double *work = malloc(((size_t)t->m + t->n + t->e) * (lanes < 16 ? 16 : lanes) * sizeof *work);
            int32_t *tmp = malloc(16 * ((size_t)t->m + t->n + t->e) * 4);
            assert_true(x && c0 && e0 && c1 && e1 && work && tmp);
            for (size_t i = 0; i < t->m * lanes; i++) x[i] = (int32_t)tu_range(&r, -range, range);
            srsw_dsp_c.analyze_lanes(t, x, (ptrdiff_t)lanes, c0, (ptrdiff_t)lanes, e0, (ptrdiff_t)lanes, lanes, work);
            for (int v = 1; v < g_nv; v++) {
                g_v[v]->analyze_lanes(t, x, (ptrdiff_t)lanes, c1, (ptrdiff_t)lanes, e1, (ptrdiff_t)lanes, lanes, work);
                expect_same(c0, c1, t->n * lanes, "analyze_lanes (C)", g_v[v]->name, t->m, lanes);
                expect_same(e0, e1, t->e * lanes, "analyze_lanes (E)", g_v[v]->name, t->m, lanes);
            }
            /* the same numbers as rows: `lanes` rows of m values */
            int32_t *xr = malloc(t->m * lanes * 4);
            assert_non_null(xr);
            for (size_t j = 0; j < lanes; j++)
                for (uint32_t i = 0; i < t->m; i++) xr[j * t->m + i] = x[i * lanes + j];
            srsw_dsp_c.analyze_rows(t, xr, t->m, (uint32_t)lanes, c0, t->n, e0, t->e, work, tmp);
            for (int v = 1; v < g_nv; v++) {
                g_v[v]->analyze_rows(t, xr, t->m, (uint32_t)lanes, c1, t->n, e1, t->e, work, tmp);
                expect_same(c0, c1, t->n * lanes, "analyze_rows (C)", g_v[v]->name, t->m, lanes);
                expect_same(e0, e1, t->e * lanes, "analyze_rows (E)", g_v[v]->name, t->m, lanes);
            }
            free(x); free(xr); free(c0); free(e0); free(c1); free(e1); free(work); free(tmp);
        }
    }
}

/* The encoder's bytes do not depend on the kernels it ran. */
static void test_encoder_bytes(void **state) {
    (void)state;
    const struct { uint32_t w, h, c, d; int q, me, tile; } cases[] = {
        {300, 200, 3, 8, 75, -1, 0}, {97, 131, 1, 12, 90, 2, 32}, {64, 80, 4, 16, 50, 0, 0}, {129, 33, 2, 8, 30, -1, 16}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        srsw_image im = tu_image_make(cases[k].w, cases[k].h, cases[k].c, cases[k].d, 40 + k, TU_MIXED);
        srsw_encode_options o = tu_opts(cases[k].q, cases[k].me, -2, cases[k].tile, 1);
        uint8_t *a, *b;
        size_t na, nb;
        o.cpu = SRSW_CPU_C;
        assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &a, &na, NULL), SRSW_OK);
        o.cpu = SRSW_CPU_AUTO;
        assert_int_equal(srsw_encode(&im, &o, NULL, 0, NULL, &b, &nb, NULL), SRSW_OK);
        assert_int_equal(na, nb);
        assert_memory_equal(a, b, na);
        srsw_free(NULL, a); srsw_free(NULL, b);
        tu_image_free(&im);
    }
}

/* ---- --bench ---------------------------------------------------------------------- */

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Best of 5 of `reps` calls, in ns per value produced. */
#define BENCH(label, values, call)                                                      \
    do {                                                                                \
        double best = 1e30;                                                             \
        for (int rep = 0; rep < 5; rep++) {                                             \
            double t0 = now();                                                          \
            for (int k = 0; k < reps; k++) { call; }                                    \
            double dt = (now() - t0) / reps;                                            \
            if (dt < best) best = dt;                                                   \
        }                                                                               \
        printf("| %-18s | %-6s | %8.3f |\n", label, g_v[v]->name, best * 1e9 / (values)); \
    } while (0)

/* `rows` rows of m pixels of 8-bit RGB from the planes in v (3 m values a
 * row), all into px. */
static void store_rows(const srsw_dsp *d, const int32_t *v, uint32_t m, uint32_t rows, uint8_t *px) {
    for (uint32_t y = 0; y < rows; y++) {
        const int32_t *row = v + (size_t)y * 3 * m, *pl[4] = {row, row + m, row + 2 * m, NULL};
        d->store_row(pl, m, 3, 1, 255, px);
    }
}

static int bench(void) {
    setup(NULL);
    tu_rng r;
    tu_seed(&r, 9);
    const uint32_t m = 1025, lanes = 513;   /* level 1 of a 1024 tile */
    const tf_line *t = tf_cache_get(&g_tc, m);
    if (!t) return 1;
    size_t big = (size_t)m * lanes;
    int32_t *c = malloc(big * 4), *e = malloc(big * 4), *x = malloc((big + 8) * 4), *tmp = malloc(8 * (size_t)m * 4);
    int32_t *q = malloc(big * 4), *o = malloc(big * 4);
    uint8_t *px = malloc(3 * (size_t)m);
    double *work = malloc((size_t)m * 64 * sizeof *work);
    tmp = realloc(tmp, 16 * 3 * (size_t)m * 4);
    if (!c || !e || !x || !tmp || !q || !o || !px || !work) return 1;
    for (size_t i = 0; i < big; i++) {
        c[i] = (int32_t)tu_range(&r, -(1 << 16), 1 << 16);
        e[i] = (int32_t)tu_range(&r, -(1 << 12), 1 << 12);
        q[i] = tu_below(&r, 8) == 0 ? (int32_t)tu_range(&r, -5, 5) : 0;
    }
    const int reps = 3;
    printf("| kernel             | cpu    | ns/value |\n|---|---|---|\n");
    for (int v = 0; v < g_nv; v++) {
        const srsw_dsp *d = g_v[v];
        BENCH("synth_lanes", (double)m * lanes, d->synth_lanes(t, c, e, x, lanes, 0, t->m, TF_VMAX32));
        BENCH("synth_row", (double)m * lanes,
              for (uint32_t y = 0; y < lanes; y++) d->synth_row(t, c + (size_t)y * t->n, e + (size_t)y * t->e, x + (size_t)y * m, TF_VMAX32));
        BENCH("from_ortho_lanes", (double)t->n * lanes, d->from_ortho_lanes(&t->fp, c, lanes, TF_VMAX32));
        BENCH("from_ortho_rows", (double)t->n * lanes, d->from_ortho_rows(&t->fp, c, t->n, lanes, TF_VMAX32, tmp));
        BENCH("dequant", (double)big, d->dequant(q, big, 1 << 16, 4, TF_VMAX32, x));
        BENCH("analyze_lanes", (double)m * 64, d->analyze_lanes(t, c, lanes, e, lanes, x, lanes, 64, work));
        BENCH("analyze_rows", (double)m * 64, d->analyze_rows(t, c, m, 64, e, t->n, x, t->e, work, tmp));
        /* values of -1..1, so that the 15 multiplications by L^T stay in int32 */
        for (size_t i = 0; i < big; i++) o[i] = (int32_t)tu_range(&r, -1, 1);
        BENCH("to_ortho_lanes", (double)t->n * lanes, d->to_ortho_lanes(&t->fp, o, lanes));
        for (size_t i = 0; i < big; i++) o[i] = (int32_t)tu_range(&r, -1, 1);
        BENCH("to_ortho_rows", (double)t->n * lanes, d->to_ortho_rows(&t->fp, o, t->n, lanes, tmp));
        BENCH("store_row", (double)m * 64, store_rows(d, c, m, 64, px));
    }
    free(c); free(e); free(x); free(tmp); free(q); free(o); free(px); free(work);
    teardown(NULL);
    return 0;
}

int main(int argc, char **argv) {
    if (argc > 1 && strcmp(argv[1], "--bench") == 0) return bench();
    tu_filter_from_env();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_synth),
        cmocka_unit_test(test_from_ortho),
        cmocka_unit_test(test_dequant),
        cmocka_unit_test(test_analyze),
        cmocka_unit_test(test_to_ortho),
        cmocka_unit_test(test_store_row),
        cmocka_unit_test(test_encoder_bytes),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
