/* dsp.h - the decoder's per-sample kernels, one table per instruction set.
 *
 * Every kernel family has a portable C reference (the normative arithmetic
 * of spec section 10) and, on x86-64, SSE4.1 and AVX2 versions
 * (transform_sse41.c, transform_avx2.c), one chosen at run time from cpuid:
 * AVX2 when the processor has it, else SSE4.1, else C.  The SSE4.1 table
 * uses the reference for the encoder's analysis.  Every variant gives the
 * same bits as the reference for every input (tests/test_checkasm.c
 * compares them); a variant that cannot for some input (a clamp above what
 * its int32 lanes hold) hands that call to the reference.  Tables are
 * constant: selecting one changes no global state. */
#ifndef SRSW_DSP_H
#define SRSW_DSP_H

#include "transform.h"

typedef struct srsw_dsp {
    const char *name;   /* "c", "sse41", "avx2" */
    /* rows i0 .. i1 - 1 (of t->m) of the synthesis of `lanes` parallel
     * lines stored as rows of `lanes` values (c: t->n rows, e: t->e rows),
     * row i of the output at x + (i - i0) * lanes: a caller can take the
     * output a strip of rows at a time */
    void (*synth_lanes)(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, size_t lanes,
                        uint32_t i0, uint32_t i1, int32_t vmax);
    /* synthesis of one line: t->m values of x from t->n of c and t->e of e */
    void (*synth_row)(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, int32_t vmax);
    /* back from orthonormal coordinates along the lanes (rows of `lanes`
     * values, f->n rows) / along each of `rows` rows of f->n values stored
     * `stride` apart (tmp: 16 * f->n values of scratch) */
    void (*from_ortho_lanes)(const tf_ldl *f, int32_t *v, size_t lanes, int32_t vmax);
    void (*from_ortho_rows)(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t vmax, int32_t *tmp);
    /* dequantization of n values (spec 9.2), clamped to +-vmax; out may
     * be q (in place) */
    void (*dequant)(const int32_t *q, size_t n, uint64_t step, int rho, int32_t vmax, int32_t *out);
    /* encoder analysis (tf_analyze_lanes) of `lanes` lines stored as rows
     * of lanes (strides xs, cs, es; work: (m + n + e) * max(lanes, 16) doubles)
     * / of `rows` contiguous lines stored xs apart (tmp: 16 (m + n + e)
     * values) */
    void (*analyze_lanes)(const tf_line *t, const int32_t *x, ptrdiff_t xs, int32_t *c, ptrdiff_t cs, int32_t *e,
                          ptrdiff_t es, size_t lanes, double *work);
    void (*analyze_rows)(const tf_line *t, const int32_t *x, ptrdiff_t xs, uint32_t rows, int32_t *c, ptrdiff_t cs,
                         int32_t *e, ptrdiff_t es, double *work, int32_t *tmp);
    /* encoder: into orthonormal coordinates (tf_to_ortho), along lanes /
     * along rows (tmp: 8 * f->n values) */
    void (*to_ortho_lanes)(const tf_ldl *f, int32_t *v, size_t lanes);
    void (*to_ortho_rows)(const tf_ldl *f, int32_t *v, size_t stride, uint32_t rows, int32_t *tmp);
    /* decoder output (spec 11.3): n pixels of reconstructed planes (p[c]
     * rows of int32) to packed samples: YCoCg-R inverse when colour, clamp
     * to 0..maxv, one byte per sample when maxv < 256, else native uint16
     * (out needs no alignment) */
    void (*store_row)(const int32_t *const p[4], size_t n, uint32_t channels, int colour, int32_t maxv,
                      uint8_t *out);
} srsw_dsp;

/* The C reference of synth_lanes (also the variants' path for clamps
 * past int32 lanes). */
void dsp_synth_lanes_ref(const tf_line *t, const int32_t *c, const int32_t *e, int32_t *x, size_t lanes,
                         uint32_t i0, uint32_t i1, int32_t vmax);
/* SRSW_CPU_* of srsw.h: AUTO picks the best the processor runs. */
const srsw_dsp *srsw_dsp_get(int cpu);
/* Every table this build has that this processor runs, C first (c, sse41,
 * avx2); returns how many (at most max). */
int srsw_dsp_all(const srsw_dsp **out, int max);

/* The C reference and the variants (NULL when not built or when the
 * processor lacks the instructions). */
extern const srsw_dsp srsw_dsp_c;
const srsw_dsp *srsw_dsp_sse41(void);
const srsw_dsp *srsw_dsp_avx2(void);

#endif
