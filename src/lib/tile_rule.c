/* tile_rule.c - the pyramid of one tile plane with the image's other rules
 * (open Chaikin and Faber, spec 10.9): the same levels, bands, coordinates
 * and quantization as the cubic rule of tile.c, on the 1-D lines of
 * subdiv.h, one row or column at a time in int64.  The cubic rule keeps its
 * dsp kernels; these rules have no SIMD versions. */
#include <math.h>
#include "tile.h"

static inline int32_t clamp32(int64_t v, int32_t vmax) { return (int32_t)(v < -vmax ? -vmax : v > vmax ? vmax : v); }

/* Values i = 0 .. n-1 of an int32 array at a stride, into a line. */
static void gather(int64_t *line, const int32_t *a, ptrdiff_t stride, uint32_t n) {
    for (uint32_t i = 0; i < n; i++) line[i] = a[(ptrdiff_t)i * stride];
}

static void scatter(int32_t *a, ptrdiff_t stride, const int64_t *line, uint32_t n, int32_t vmax) {
    for (uint32_t i = 0; i < n; i++) a[(ptrdiff_t)i * stride] = clamp32(line[i], vmax);
}

/* The line a direction of length m splits with at this rule, or NULL (it
 * does not split; *fail when it should but memory ran out). */
static const sd_line *rule_line(tf_cache *tc, int rule, uint32_t m, int *fail) {
    if (!sd_detail_len(rule, 0, m)) return NULL;
    const sd_line *t = sd_cache_get(&tc->rules, rule, 0, sd_fit_len(rule, 0, m));
    if (!t) *fail = 1;
    return t;
}

/* Factors of band o along x and y, as tile.c's band_factors. */
static void rule_band_factors(const sd_line *lx, const sd_line *ly, int o, int coords, const sd_ldl **fx,
                              const sd_ldl **fy) {
    *fx = *fy = NULL;
    if (!coords) return;
    if (lx) *fx = o == BAND_LH ? &lx->fp : &lx->fq;
    if (ly) *fy = o == BAND_HL ? &ly->fp : &ly->fq;
}

/* Coordinate change of a bw x bh band: along x per row, along y per
 * column; to_ortho does x then y, from_ortho (normative) y then x.  line:
 * 2 * max(bw, bh) int64. */
static void band_ortho(const sd_ldl *fx, const sd_ldl *fy, int32_t *b, uint32_t bw, uint32_t bh, int inverse,
                       int32_t vmax, int64_t *line) {
    int64_t *acc = line + (bw > bh ? bw : bh);
    for (int pass = 0; pass < 2; pass++) {
        int along_y = inverse ? pass == 0 : pass == 1;
        const sd_ldl *f = along_y ? fy : fx;
        if (!f) continue;
        uint32_t count = along_y ? bw : bh, n = along_y ? bh : bw;
        ptrdiff_t step = along_y ? (ptrdiff_t)bw : 1, next = along_y ? 1 : (ptrdiff_t)bw;
        for (uint32_t j = 0; j < count; j++) {
            gather(line, b + (ptrdiff_t)j * next, step, n);
            if (inverse) sd_from_ortho(f, line, acc);
            else sd_to_ortho(f, line, acc);
            scatter(b + (ptrdiff_t)j * next, step, line, n, vmax);
        }
    }
}

/* ---- encoder ------------------------------------------------------------ */

/* Analysis of `count` lines of length m (element i of line j at
 * src[i * step + j * next]) into coarse values (dst_c) and details (dst_e)
 * laid out the same way.  line: 3 * fitted length int64; work: doubles of
 * sd_analyze. */
static void analyze_lines(const sd_line *t, const int32_t *src, uint32_t m, uint32_t count, ptrdiff_t step,
                          ptrdiff_t next, int32_t *dst_c, ptrdiff_t cstep, ptrdiff_t cnext, int32_t *dst_e,
                          ptrdiff_t estep, ptrdiff_t enext, int64_t *line, double *work) {
    int64_t *x = line, *c = line + t->m, *e = line + 2 * (size_t)t->m;
    for (uint32_t j = 0; j < count; j++) {
        gather(x, src + (ptrdiff_t)j * next, step, m);
        if (t->m > m) x[t->m - 1] = x[m - 1];   /* repeat the last value */
        sd_analyze(t, x, c, e, work);
        scatter(dst_c + (ptrdiff_t)j * cnext, cstep, c, t->n, TF_VMAX);
        scatter(dst_e + (ptrdiff_t)j * enext, estep, e, t->e, TF_VMAX);
    }
}

int tile_forward_rule(tf_cache *tc, const int32_t *samples, const plane_steps *st, const tile_quant *tq,
                      tile_plane *tp, tile_scratch *scr) {
    const int rule = tp->rule;
    uint32_t w = tp->w, h = tp->h, maxlen = (w > h ? w : h) + 4;
    size_t area = (size_t)w * h;
    srsw_mem *mem = scr->mem;
    int32_t *a = mem_reuse_get(mem, &scr->buf[TS_A], area * sizeof *a + 16);
    int32_t *lo = mem_reuse_get(mem, &scr->buf[TS_LO], area * sizeof *a + 16);
    int32_t *hi = mem_reuse_get(mem, &scr->buf[TS_HI], area * sizeof *a + 16);
    int64_t *line = mem_reuse_get(mem, &scr->buf[TS_X], 3 * (size_t)maxlen * sizeof *line);
    double *work = mem_reuse_get(mem, &scr->buf[TS_WORK], 3 * (size_t)maxlen * sizeof *work);
    if (!a || !lo || !hi || !line || !work) return SRSW_ENOMEM;
    for (size_t i = 0; i < area; i++) a[i] = samples[i] * (1 << TF_FRAC);
    uint32_t cw = w, ch = h;
    for (uint32_t l = 1; l <= tp->levels; l++) {
        int fail = 0;
        const sd_line *lx = rule_line(tc, rule, cw, &fail), *ly = rule_line(tc, rule, ch, &fail);
        if (fail) return SRSW_ENOMEM;
        uint32_t nw = sd_coarse_len(rule, 0, cw), ew = sd_detail_len(rule, 0, cw), nh = sd_coarse_len(rule, 0, ch);
        int32_t *band[3] = {tp->band[l][BAND_HL], tp->band[l][BAND_LH], tp->band[l][BAND_HH]};
        /* rows: a (ch x cw) -> lo (ch x nw), hi (ch x ew) */
        if (lx) analyze_lines(lx, a, cw, ch, 1, cw, lo, 1, nw, hi, 1, ew, line, work);
        else memcpy(lo, a, (size_t)cw * ch * sizeof *a);
        /* columns: lo -> a (nh x nw) and LH; hi -> HL and HH */
        if (ly) {
            analyze_lines(ly, lo, ch, nw, nw, 1, a, nw, 1, band[BAND_LH], nw, 1, line, work);
            if (ew) analyze_lines(ly, hi, ch, ew, ew, 1, band[BAND_HL], ew, 1, band[BAND_HH], ew, 1, line, work);
        } else {
            memcpy(a, lo, (size_t)nw * ch * sizeof *a);
            if (ew) memcpy(band[BAND_HL], hi, (size_t)ew * ch * sizeof *a);
        }
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(rule, w, h, l, o, &bw, &bh);
            if (!bw) continue;
            const sd_ldl *fx, *fy;
            rule_band_factors(lx, ly, o, tq->coords, &fx, &fy);
            band_ortho(fx, fy, band[o], bw, bh, 0, TF_VMAX, line);
            tile_band_quantize(band[o], (size_t)bw * bh, st->detail[l][o], tq);
        }
        cw = nw; ch = nh;
    }
    uint64_t s = q_code_step(st->ll);
    for (size_t i = 0; i < (size_t)cw * ch; i++) tp->ll[i] = q_quant(a[i], s, 32);
    return SRSW_OK;
}

/* ---- decoder (normative, spec 10.9) ---------------------------------------- */

/* The longest fitted line of a render at `level`, plus room. */
static uint32_t rule_maxlen(int rule, uint32_t w, uint32_t h, uint32_t level) {
    uint32_t mw = sd_fit_len(rule, 0, tile_axis_len(rule, w, level));
    uint32_t mh = sd_fit_len(rule, 0, tile_axis_len(rule, h, level));
    return (mw > mh ? mw : mh) + 4;
}

size_t tile_rule_line_bytes(int rule, uint32_t w, uint32_t h, uint32_t level) {
    return 3 * (size_t)rule_maxlen(rule, w, h, level) * sizeof(int64_t);
}

/* Synthesis of `count` lines: coarse values (c, n per line) and details
 * (e, or none when e is NULL) into m values per line (the fitted line's
 * first m), each clamped to vmax. */
static void synth_lines(const sd_line *t, const int32_t *c, ptrdiff_t cstep, ptrdiff_t cnext, const int32_t *e,
                        ptrdiff_t estep, ptrdiff_t enext, uint32_t count, int32_t *x, uint32_t m, ptrdiff_t xstep,
                        ptrdiff_t xnext, int32_t vmax, int64_t *line) {
    int64_t *lc = line, *le = line + t->m, *lx = line + 2 * (size_t)t->m;
    for (uint32_t j = 0; j < count; j++) {
        gather(lc, c + (ptrdiff_t)j * cnext, cstep, t->n);
        if (e) gather(le, e + (ptrdiff_t)j * enext, estep, t->e);
        else memset(le, 0, t->e * sizeof *le);
        sd_synth(t, lc, le, lx);
        scatter(x + (ptrdiff_t)j * xnext, xstep, lx, m, vmax);
    }
}

int tile_inverse_rule(tf_cache *tc, const tile_plane *tp, const plane_steps *st, const tile_quant *tq,
                      uint32_t level, const uint8_t *have_level, int32_t *out, tile_scratch *scr) {
    const int rule = tp->rule;
    uint32_t w = tp->w, h = tp->h, L = tp->levels;
    size_t big, row;
    tile_inverse_sizes(rule, w, h, level, &big, &row);
    int32_t *a = mem_reuse_get(scr->mem, &scr->buf[TS_A], big);
    int32_t *lo = mem_reuse_get(scr->mem, &scr->buf[TS_LO], big);
    int32_t *hi = mem_reuse_get(scr->mem, &scr->buf[TS_HI], big);
    int32_t *bands = mem_reuse_get(scr->mem, &scr->buf[TS_BANDS], big);
    int64_t *line = mem_reuse_get(scr->mem, &scr->buf[TS_WORK], tile_rule_line_bytes(rule, w, h, level));
    if (!a || !lo || !hi || !bands || !line) return SRSW_ENOMEM;
    const srsw_dsp *dsp = scr->dsp;
    const int32_t vmax = tq->vmax;
    uint32_t cw = tile_axis_len(rule, w, L), ch = tile_axis_len(rule, h, L);
    dsp->dequant(tp->ll, (size_t)cw * ch, q_code_step(st->ll), 0, vmax, a);
    for (uint32_t l = L; l > level; l--) {
        uint32_t mw = tile_axis_len(rule, w, l - 1), mh = tile_axis_len(rule, h, l - 1);
        int fail = 0;
        const sd_line *lx = rule_line(tc, rule, mw, &fail), *ly = rule_line(tc, rule, mh, &fail);
        if (fail) return SRSW_ENOMEM;
        uint32_t nw = sd_coarse_len(rule, 0, mw), ew = sd_detail_len(rule, 0, mw);
        int32_t *band[3];
        size_t off = 0;
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            band[o] = bands + off;
            size_t n = tile_band_dequant(tp, st, tq, l, o, have_level[l], dsp, band[o], &bw, &bh);
            off += n;
            if (!n || !have_level[l]) continue;
            const sd_ldl *fx, *fy;
            rule_band_factors(lx, ly, o, tq->coords, &fx, &fy);
            band_ortho(fx, fy, band[o], bw, bh, 1, vmax, line);
        }
        /* vertical: [LL; LH] -> lo (mh x nw), [HL; HH] -> hi (mh x ew) */
        if (ly) {
            synth_lines(ly, a, nw, 1, band[BAND_LH], nw, 1, nw, lo, mh, nw, 1, vmax, line);
            if (ew) synth_lines(ly, band[BAND_HL], ew, 1, band[BAND_HH], ew, 1, ew, hi, mh, ew, 1, vmax, line);
        } else {
            memcpy(lo, a, (size_t)nw * mh * sizeof *a);
            if (ew) memcpy(hi, band[BAND_HL], (size_t)ew * mh * sizeof *a);
        }
        /* horizontal: rows of lo and hi -> a (mh x mw) */
        if (lx) synth_lines(lx, lo, 1, nw, hi, 1, ew, mh, a, mw, 1, mw, vmax, line);
        else memcpy(a, lo, (size_t)mw * mh * sizeof *a);
        cw = mw; ch = mh;
    }
    tile_samples_from_fixed(a, (size_t)cw * ch, out);
    return SRSW_OK;
}

/* ---- statistics for the encoder's step weights --------------------------- */

int tile_synthesis_norm_rule(tf_cache *tc, int rule, uint32_t l, int kind, int coords, double *norm_out) {
    uint32_t m0 = (1u << (l + 5)) + 3;
    uint32_t len[MAX_LEVELS + 2];
    len[0] = m0;
    for (uint32_t i = 1; i <= l; i++) len[i] = sd_coarse_len(rule, 0, len[i - 1]);
    srsw_mem *mem = tc->mem;
    size_t n = (size_t)m0 + 8;
    int64_t *buf = mem_alloc_array(mem, 4 * n, sizeof *buf);
    if (!buf) return SRSW_ENOMEM;
    int64_t *c = buf, *e = buf + n, *x = buf + 2 * n, *acc = buf + 3 * n;
    memset(buf, 0, 4 * n * sizeof *buf);
    int rc = SRSW_ENOMEM, fail = 0;
    const sd_line *t = rule_line(tc, rule, len[l - 1], &fail);
    if (!t) goto out;
    const int64_t amp = 1 << 20;
    if (kind == 2) {
        e[t->e / 2] = amp;
        if (coords) sd_from_ortho(&t->fq, e, acc);
    } else {
        c[t->n / 2] = amp;
        if (kind == 1 && coords) sd_from_ortho(&t->fp, c, acc);
    }
    for (uint32_t i = l; i >= 1; i--) {
        const sd_line *ti = rule_line(tc, rule, len[i - 1], &fail);
        if (!ti) goto out;
        sd_synth(ti, c, e, x);
        memcpy(c, x, len[i - 1] * sizeof *c);
        memset(e, 0, n * sizeof *e);
    }
    double s2 = 0;
    for (uint32_t i = 0; i < m0; i++) s2 += (double)c[i] * (double)c[i];
    *norm_out = sqrt(s2) / (double)amp;
    rc = SRSW_OK;
out:
    mem_free(mem, buf);
    return rc;
}
