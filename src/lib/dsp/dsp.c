/* dsp.c - the C reference table and the choice of a table at run time. */
#include "dsp.h"
#include "quant.h"
#include "colour.h"

/* Row i of the output at x + (i - i0) * lanes: each row written with a
 * row step of 0 from its own start. */
void dsp_synth_lanes_ref(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, size_t lanes,
                         uint32_t i0, uint32_t i1, int32_t vmax) {
    for (uint32_t i = i0; i < i1; i++)
        tf_synth_rows(t, i, i + 1, c, e, x + (size_t)(i - i0) * lanes, lanes, (ptrdiff_t)lanes, (ptrdiff_t)lanes, 0,
                      vmax);
}

static void synth_row_c(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, int32_t vmax) {
    tf_synth(t, c, e, x, 1, 1, 1, 1, vmax);
}

static void from_ortho_lanes_c(const tf_ldl *f, int32_t *v, size_t lanes, int32_t vmax) {
    tf_from_ortho(f, v, lanes, (ptrdiff_t)lanes, vmax);
}

static void from_ortho_rows_c(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t vmax,
                              int32_t *tmp) {
    (void)tmp;
    for (uint32_t y = 0; y < rows; y++) tf_from_ortho(f, v + (size_t)y * stride, 1, 1, vmax);
}

SRSW_NO_COVERAGE
static void dequant_c(const int32_t *q, size_t n, uint64_t step, int rho, int32_t vmax, int32_t *out) {
    for (size_t i = 0; i < n; i++) out[i] = clamp_i32(q_dequant(q[i], step, rho), -vmax, vmax);
}

static void analyze_rows_c(const tf_line *t, const int32_t *x, ptrdiff_t xs, uint32_t rows, int32_t *c,
                           ptrdiff_t cs, int32_t *e, ptrdiff_t es, double *work, int32_t *tmp) {
    (void)tmp;
    for (uint32_t y = 0; y < rows; y++) tf_analyze_lanes(t, x + y * xs, 1, c + y * cs, 1, e + y * es, 1, 1, work);
}

static void to_ortho_lanes_c(const tf_ldl *f, int32_t *v, size_t lanes) {
    tf_to_ortho(f, v, lanes, (ptrdiff_t)lanes);
}

static void to_ortho_rows_c(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t *tmp) {
    (void)tmp;
    for (uint32_t y = 0; y < rows; y++) tf_to_ortho(f, v + (size_t)y * stride, 1, 1);
}

SRSW_NO_COVERAGE
static void store_row_c(const int32_t *const p[4], size_t n, uint32_t C, int colour, int32_t maxv, uint8_t *out) {
    for (size_t i = 0; i < n; i++) {
        int32_t v[4];
        if (colour) {
            ycocg_inverse(p[0][i], p[1][i], p[2][i], &v[0], &v[1], &v[2]);
            if (C == 4) v[3] = p[3][i];
        } else {
            for (uint32_t c = 0; c < C; c++) v[c] = p[c][i];
        }
        for (uint32_t c = 0; c < C; c++) {
            int32_t x = clamp_i32(v[c], 0, maxv);
            if (maxv < 256) out[i * C + c] = (uint8_t)x;
            else { uint16_t u = (uint16_t)x; memcpy(out + 2 * (i * C + c), &u, 2); }
        }
    }
}

const srsw_dsp srsw_dsp_c = {"c", dsp_synth_lanes_ref, synth_row_c, from_ortho_lanes_c, from_ortho_rows_c, dequant_c,
                             tf_analyze_lanes, analyze_rows_c, to_ortho_lanes_c, to_ortho_rows_c, store_row_c};

#if !(defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)))
const srsw_dsp *srsw_dsp_sse41(void) { return NULL; }
const srsw_dsp *srsw_dsp_avx2(void) { return NULL; }
#endif

int srsw_dsp_all(const srsw_dsp **out, int max) {
    const srsw_dsp *all[3] = {&srsw_dsp_c, srsw_dsp_sse41(), srsw_dsp_avx2()};
    int n = 0;
    for (int k = 0; k < 3; k++)
        if (all[k] && n < max) out[n++] = all[k];
    return n;
}

/* AUTO: the widest the processor runs, AVX2, then SSE4.1, then C. */
const srsw_dsp *srsw_dsp_get(int cpu) {
    if (cpu == SRSW_CPU_C) return &srsw_dsp_c;
    const srsw_dsp *a = srsw_dsp_avx2();
    if (!a) a = srsw_dsp_sse41();
    return a ? a : &srsw_dsp_c;
}

const char *srsw_cpu_name(int cpu) { return srsw_dsp_get(cpu)->name; }
