/* tile.c - pyramid of one tile plane: forward (encoder) and inverse
 * (decoder, normative) transforms with quantization. */
#include <math.h>
#include "tile.h"

uint32_t tile_axis_len(int rule, uint32_t m, uint32_t l) {
    while (l-- > 0) m = sd_coarse_len(rule, 0, m);
    return m;
}

void tile_band_size(int rule, uint32_t w, uint32_t h, uint32_t l, int o, uint32_t *bw, uint32_t *bh) {
    uint32_t mw = tile_axis_len(rule, w, l - 1), mh = tile_axis_len(rule, h, l - 1);
    *bw = o == BAND_LH ? sd_coarse_len(rule, 0, mw) : sd_detail_len(rule, 0, mw);
    *bh = o == BAND_HL ? sd_coarse_len(rule, 0, mh) : sd_detail_len(rule, 0, mh);
    if (*bw == 0 || *bh == 0) *bw = *bh = 0;
}

uint64_t tile_coef_count_above(int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t keep_from) {
    uint64_t n = (uint64_t)tile_axis_len(rule, w, levels) * tile_axis_len(rule, h, levels);
    for (uint32_t l = keep_from + 1; l <= levels; l++)
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(rule, w, h, l, o, &bw, &bh);
            n += (uint64_t)bw * bh;
        }
    return n;
}

uint64_t tile_coef_count(int rule, uint32_t w, uint32_t h, uint32_t levels) {
    return tile_coef_count_above(rule, w, h, levels, 0);
}

int tile_plane_alloc(tile_plane *tp, int rule, uint32_t w, uint32_t h, uint32_t levels, srsw_mem *mem) {
    memset(tp, 0, sizeof *tp);
    if (levels > MAX_LEVELS || !tile_rule_valid(rule)) return SRSW_EINVAL;
    uint64_t n = tile_coef_count(rule, w, h, levels);
    if (n > SIZE_MAX / sizeof(int32_t)) return SRSW_ELIMIT;
    int32_t *storage = mem_alloc_array(mem, (size_t)n, sizeof(int32_t));
    if (!storage) return SRSW_ENOMEM;
    tile_plane_layout(tp, rule, w, h, levels, 0, storage);
    tp->storage = storage;
    return SRSW_OK;
}

void tile_plane_layout(tile_plane *tp, int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t keep_from,
                       int32_t *storage) {
    memset(tp, 0, sizeof *tp);
    tp->rule = rule; tp->w = w; tp->h = h; tp->levels = levels;
    int32_t *p = storage;
    tp->ll = p;
    p += (size_t)tile_axis_len(rule, w, levels) * tile_axis_len(rule, h, levels);
    for (uint32_t l = levels; l > keep_from; l--)
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(rule, w, h, l, o, &bw, &bh);
            tp->band[l][o] = p;
            p += (size_t)bw * bh;
        }
}

/* Scratch of tile_inverse: three arrays of the largest level synthesized
 * (the one rendered), the bands of a level, 16 lines. */
void tile_inverse_sizes(int rule, uint32_t w, uint32_t h, uint32_t level, size_t *big, size_t *line) {
    uint32_t maxw = sd_fit_len(rule, 0, tile_axis_len(rule, w, level)) + 4;
    uint32_t maxh = sd_fit_len(rule, 0, tile_axis_len(rule, h, level)) + 4;
    *big = (size_t)maxw * maxh * sizeof(int32_t);
    *line = (size_t)maxw * sizeof(int32_t);
}

/* The test of tile_last_ok from a tile's shape (the scratch is reserved before any plane exists). */
static int last_splits(int rule, uint32_t w, uint32_t levels, uint32_t level) {
    return rule == SD_CUBIC && level < levels && tf_splits(tile_axis_len(SD_CUBIC, w, level));
}

static size_t size_max(size_t a, size_t b) { return a > b ? a : b; }


void tile_cubic_room(uint32_t w, uint32_t h, uint32_t levels, uint32_t level, tile_room *r) {
    size_t a = (size_t)tile_axis_len(SD_CUBIC, w, levels) * tile_axis_len(SD_CUBIC, h, levels);
    size_t lo = 0, hi = 0, bands = 0;
    for (uint32_t l = levels; l > level; l--) {
        uint32_t mw = tile_axis_len(SD_CUBIC, w, l - 1), mh = tile_axis_len(SD_CUBIC, h, l - 1);
        /* synth_lanes writes t->m rows: an even length's extension row
         * too; the last level, when it splits along x, a strip at a time */
        size_t rows = tf_splits(mh) ? tf_ext_len(mh) : mh;
        if (l == level + 1 && tf_splits(mw)) rows = TILE_STRIP;
        lo = size_max(lo, (size_t)tf_coarse_len(mw) * rows);
        hi = size_max(hi, (size_t)tf_detail_len(mw) * rows);
        size_t n = 0;
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(SD_CUBIC, w, h, l, o, &bw, &bh);
            n += (size_t)bw * bh;
        }
        bands = size_max(bands, n);
        /* the last level, when it splits along x, goes row by row to the
         * output; the others end in a (+1: the extension value of the
         * last row) */
        if (l > level + 1 || !tf_splits(mw)) a = size_max(a, (size_t)mw * mh + 1);
    }
    /* a few values of slack past every array, for vector kernels */
    r->a = (a + 16) * sizeof(int32_t);
    r->lo = (lo + 16) * sizeof(int32_t);
    r->hi = (hi + 16) * sizeof(int32_t);
    r->bands = (bands + 16) * sizeof(int32_t);
}

int tile_scratch_reserve(tile_scratch *s, int rule, uint32_t w, uint32_t h, uint32_t levels, uint32_t level,
                         uint32_t nplanes, int resid) {
    size_t big, line;
    tile_inverse_sizes(rule, w, h, level, &big, &line);
    size_t area = (size_t)tile_axis_len(rule, w, level) * tile_axis_len(rule, h, level) * sizeof(int32_t);
    if (rule != SD_CUBIC && !mem_reuse_get(s->mem, &s->buf[TS_WORK], tile_rule_line_bytes(rule, w, h, level)))
        return SRSW_ENOMEM;
    /* the rules' synthesis takes the largest size for each array */
    tile_room room = {big, big, big, big};
    if (rule == SD_CUBIC) tile_cubic_room(w, h, levels, level, &room);
    if (!mem_reuse_get(s->mem, &s->buf[TS_A], room.a) || !mem_reuse_get(s->mem, &s->buf[TS_LO], room.lo) ||
        !mem_reuse_get(s->mem, &s->buf[TS_HI], room.hi) || !mem_reuse_get(s->mem, &s->buf[TS_BANDS], room.bands))
        return SRSW_ENOMEM;
    if (!mem_reuse_get(s->mem, &s->buf[TS_X], 16 * line)) return SRSW_ENOMEM;
    if (!mem_reuse_get(s->mem, &s->buf[TS_PLANES], resid ? area * nplanes : 0)) return SRSW_ENOMEM;
    if (last_splits(rule, w, levels, level)) {
        size_t rows = (size_t)TILE_STRIP * tile_axis_len(SD_CUBIC, w, level) * sizeof(int32_t);
        if (!mem_reuse_get(s->mem, &s->buf[TS_LAST], room.a * nplanes) ||
            !mem_reuse_get(s->mem, &s->buf[TS_ROWS], rows * nplanes))
            return SRSW_ENOMEM;
    }
    return SRSW_OK;
}

void tile_scratch_free(tile_scratch *s) {
    for (int i = 0; i < TS_COUNT; i++) mem_reuse_free(s->mem, &s->buf[i]);
}

void tile_plane_free(tile_plane *tp, srsw_mem *mem) {
    mem_free(mem, tp->storage);
    memset(tp, 0, sizeof *tp);
}

/* Coordinate change of a band along x (per row) and along y (per column):
 * to_ortho does x then y; from_ortho undoes y then x. */
SRSW_NO_COVERAGE
static void band_to_ortho(const srsw_dsp *dsp, const tf_ldl *fx, const tf_ldl *fy, int32_t *b, uint32_t bw,
                          uint32_t bh, int32_t *tmp) {
    if (fx) dsp->to_ortho_rows(fx, b, bw, bh, tmp);
    if (fy) dsp->to_ortho_lanes(fy, b, bw);
}

/* Which factors apply to band o along x and y (NULL: that direction did
 * not split, or paper coordinates). */
static void band_factors(const tf_line *lx, const tf_line *ly, int o, int coords,
                         const tf_ldl **fx, const tf_ldl **fy) {
    *fx = *fy = NULL;
    if (!coords) return;
    if (lx) *fx = o == BAND_LH ? &lx->fp : &lx->fq;
    if (ly) *fy = o == BAND_HL ? &ly->fp : &ly->fq;
}

void tile_band_quantize(int32_t *band, size_t n, uint16_t code, const tile_quant *tq) {
    if (tq->defer) return;
    uint64_t s = q_code_step(code);
    for (size_t i = 0; i < n; i++) band[i] = q_quant(band[i], s, tq->theta64);
}

/* The end of the run of blocks of `block` rows, from row y of the h rows
 * of w values at v, that are all zero (*zero = 1) or all hold a nonzero
 * value (*zero = 0), as the block at y does.  Lets the decoder's passes
 * skip the rows of zeros of a sparse band: the dequantization and the
 * coordinate change along x give zeros for them. */
static uint32_t row_run(const int32_t *v, uint32_t w, uint32_t h, uint32_t y, uint32_t block, int *zero) {
    *zero = -1;
    for (; y < h; y += block) {
        uint32_t rows = h - y < block ? h - y : block;
        int z = i32_all_zero(v + (size_t)y * w, (size_t)rows * w);
        if (*zero >= 0 && z != *zero) return y;
        *zero = z;
    }
    return h;
}

size_t tile_band_dequant(const tile_plane *tp, const plane_steps *st, const tile_quant *tq, uint32_t l, int o,
                         int have, const srsw_dsp *dsp, int32_t *dst, uint32_t *bw, uint32_t *bh) {
    tile_band_size(tp->rule, tp->w, tp->h, l, o, bw, bh);
    size_t n = (size_t)*bw * *bh;
    if (n && !have) memset(dst, 0, n * sizeof *dst);
    if (!n || !have) return n;
    const uint64_t step = q_code_step(st->detail[l][o]);
    const int32_t *q = tp->band[l][o];
    for (uint32_t y = 0, y1; y < *bh; y = y1) {
        int zero;
        y1 = row_run(q, *bw, *bh, y, 1, &zero);
        size_t at = (size_t)y * *bw, len = (size_t)(y1 - y) * *bw;
        /* in place (dst == q), rows of zeros are already what they become */
        if (!zero) dsp->dequant(q + at, len, step, tq->rho, tq->vmax, dst + at);
        else if (dst != q) memset(dst + at, 0, len * sizeof *dst);
    }
    return n;
}

/* Band b (bw x bh) back from the orthonormal coordinates: along y, then x
 * (spec 10.4).  Rows past the band's last nonzero row are zero and stay so
 * (the pass along y works upwards from the end, and rounds 0 to 0): that
 * pass starts at that row.  The pass along x skips blocks of 8 rows of
 * zeros (each row is on its own; 8 rows is the kernels' step). */
static void band_from_ortho(const srsw_dsp *dsp, const tf_ldl *fx, const tf_ldl *fy, int32_t *b, uint32_t bw,
                            uint32_t bh, int32_t vmax, int32_t *t8) {
    uint32_t rows = bh;
    while (rows > 0 && i32_all_zero(b + (size_t)(rows - 1) * bw, bw)) rows--;
    if (rows == 0) return;
    if (fy) {
        tf_ldl upper = *fy;
        upper.n = rows;
        dsp->from_ortho_lanes(&upper, b, bw, vmax);
    }
    if (!fx) return;
    for (uint32_t y = 0, y1; y < rows; y = y1) {
        int zero;
        y1 = row_run(b, bw, rows, y, 8, &zero);
        if (!zero) dsp->from_ortho_rows(fx, b + (size_t)y * bw, bw, y1 - y, vmax, t8);
    }
}

/* ---- encoder ------------------------------------------------------------ */

/* Columns analysed together: a strip of them stays in cache. */
#define AN_STRIP 64

/* Analysis along y of the w columns of an h-row array a (stride w; row h
 * is overwritten for the extension of an even h) into c (n rows) and e. */
static void analyze_cols(const srsw_dsp *dsp, const tf_line *t, int32_t *a, uint32_t w, uint32_t h, int32_t *c,
                         int32_t *e, double *work) {
    if (t->m > h) memcpy(a + (size_t)h * w, a + (size_t)(h - 1) * w, w * sizeof *a);
    for (uint32_t j = 0; j < w; j += AN_STRIP) {
        uint32_t lanes = w - j < AN_STRIP ? w - j : AN_STRIP;
        dsp->analyze_lanes(t, a + j, (ptrdiff_t)w, c + j, (ptrdiff_t)w, e + j, (ptrdiff_t)w, lanes, work);
    }
}

/* Rows of the extended copy of an even-width level (analyze_rows). */
enum { XB_ROWS = 16 };

/* Analysis along x of the h rows of a (w wide) into c (h x n) and e (h x
 * e); an even w is extended through xb, XB_ROWS rows of t->m at a time
 * (the rows are independent lines). */
static void analyze_rows(const srsw_dsp *dsp, const tf_line *t, const int32_t *a, uint32_t w, uint32_t h,
                         int32_t *c, int32_t *e, int32_t *xb, double *work, int32_t *tmp) {
    if (t->m == w) {
        dsp->analyze_rows(t, a, (ptrdiff_t)w, h, c, (ptrdiff_t)t->n, e, (ptrdiff_t)t->e, work, tmp);
        return;
    }
    for (uint32_t y0 = 0; y0 < h; y0 += XB_ROWS) {
        uint32_t rows = h - y0 < XB_ROWS ? h - y0 : XB_ROWS;
        for (uint32_t y = 0; y < rows; y++) {
            const int32_t *src = a + (size_t)(y0 + y) * w;
            memcpy(xb + (size_t)y * t->m, src, w * sizeof *a);
            xb[(size_t)y * t->m + w] = src[w - 1];
        }
        dsp->analyze_rows(t, xb, (ptrdiff_t)t->m, rows, c + (size_t)y0 * t->n, (ptrdiff_t)t->n,
                          e + (size_t)y0 * t->e, (ptrdiff_t)t->e, work, tmp);
    }
}

int tile_forward(tf_cache *tc, const int32_t *samples, const plane_steps *st, const tile_quant *tq,
                 tile_plane *tp, tile_scratch *scr) {
    if (tp->rule != SD_CUBIC) return tile_forward_rule(tc, samples, st, tq, tp, scr);
    uint32_t w = tp->w, h = tp->h, maxlen = (w > h ? w : h) + 2;
    size_t area = (size_t)w * h;
    const srsw_dsp *dsp = scr->dsp;
    srsw_mem *mem = scr->mem;
    /* the levels' samples fit in (h + 3) x (w + 3); their coarse and detail
     * halves along x (analyze_cols adds an extension row) in the first
     * level's widths and h + 3 rows */
    size_t room = ((size_t)h + 3) * ((size_t)w + 3) * sizeof(int32_t);
    size_t lo_room = ((size_t)h + 3) * (tf_coarse_len(w) + 3) * sizeof(int32_t);
    size_t hi_room = ((size_t)h + 3) * (tf_detail_len(w) + 3) * sizeof(int32_t);
    int32_t *a = mem_reuse_get(mem, &scr->buf[TS_A], room);
    int32_t *lo = mem_reuse_get(mem, &scr->buf[TS_LO], lo_room);
    int32_t *hi = mem_reuse_get(mem, &scr->buf[TS_HI], hi_room);
    int32_t *xb = mem_reuse_get(mem, &scr->buf[TS_BANDS], (size_t)XB_ROWS * ((size_t)w + 3) * sizeof(int32_t));
    int32_t *tmp = mem_reuse_get(mem, &scr->buf[TS_X], 16 * 3 * (size_t)maxlen * sizeof *tmp);
    double *work = mem_reuse_get(mem, &scr->buf[TS_WORK], 2 * (size_t)maxlen * AN_STRIP * sizeof *work);
    if (!a || !lo || !hi || !xb || !tmp || !work) return SRSW_ENOMEM;
    for (size_t i = 0; i < area; i++) a[i] = samples[i] * (1 << TF_FRAC);  /* multiply: samples may be negative */
    uint32_t cw = w, ch = h;
    for (uint32_t l = 1; l <= tp->levels; l++) {
        const tf_line *lx = tf_splits(cw) ? tf_cache_get(tc, tf_ext_len(cw)) : NULL;
        const tf_line *ly = tf_splits(ch) ? tf_cache_get(tc, tf_ext_len(ch)) : NULL;
        if ((tf_splits(cw) && !lx) || (tf_splits(ch) && !ly)) return SRSW_ENOMEM;
        uint32_t nw = tf_coarse_len(cw), ew = tf_detail_len(cw);
        uint32_t nh = tf_coarse_len(ch);
        if (lx) analyze_rows(dsp, lx, a, cw, ch, lo, hi, xb, work, tmp);
        else memcpy(lo, a, (size_t)cw * ch * sizeof *a);
        int32_t *band[3] = {tp->band[l][BAND_HL], tp->band[l][BAND_LH], tp->band[l][BAND_HH]};
        if (ly) {
            analyze_cols(dsp, ly, lo, nw, ch, a, band[BAND_LH], work);
            if (ew) analyze_cols(dsp, ly, hi, ew, ch, band[BAND_HL], band[BAND_HH], work);
        } else {
            memcpy(a, lo, (size_t)nw * ch * sizeof *a);
            if (ew) memcpy(band[BAND_HL], hi, (size_t)ew * ch * sizeof *a);
        }
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            tile_band_size(SD_CUBIC, w, h, l, o, &bw, &bh);
            if (!bw) continue;
            const tf_ldl *fx, *fy;
            band_factors(lx, ly, o, tq->coords, &fx, &fy);
            band_to_ortho(dsp, fx, fy, band[o], bw, bh, tmp);
            tile_band_quantize(band[o], (size_t)bw * bh, st->detail[l][o], tq);
        }
        cw = nw; ch = nh;
    }
    uint64_t s = q_code_step(st->ll);
    for (size_t i = 0; i < (size_t)cw * ch; i++) tp->ll[i] = q_quant(a[i], s, 32);
    return SRSW_OK;
}

/* ---- decoder (normative) ------------------------------------------------ */

/* fx_round_shift(v, TF_FRAC) of n values, in int32 (|v| <= vmax <= 2^30
 * leaves room for the rounding term), on distinct arrays: a plain loop,
 * which the compiler turns into vector code (blocks of 8 through a local
 * array went through the stack: 4 % of a decode). */
void tile_samples_from_fixed(const int32_t *restrict v, size_t n, int32_t *restrict out) {
    enum { HALF = 1 << (TF_FRAC - 1) };
    for (size_t i = 0; i < n; i++) out[i] = (v[i] + HALF) >> TF_FRAC;
}

int tile_ll_zero(const tile_plane *tp) {
    uint32_t L = tp->levels;
    return i32_all_zero(tp->ll, (size_t)tile_axis_len(tp->rule, tp->w, L) * tile_axis_len(tp->rule, tp->h, L));
}

int tile_level_zero(const tile_plane *tp, uint32_t l) {
    for (int o = 0; o < 3; o++) {
        uint32_t bw, bh;
        tile_band_size(tp->rule, tp->w, tp->h, l, o, &bw, &bh);
        if (!i32_all_zero(tp->band[l][o], (size_t)bw * bh)) return 0;
    }
    return 1;
}

/* Are the coefficients that a reconstruction at `level` reads all zero?
 * (A bounded file whose residual carries the image has such a base.) */
static int plane_reads_zero(const tile_plane *tp, uint32_t level, const uint8_t *have_level) {
    if (!tile_ll_zero(tp)) return 0;
    for (uint32_t l = tp->levels; l > level; l--)
        if (have_level[l] && !tile_level_zero(tp, l)) return 0;
    return 1;
}

void tile_inverse_rows(const srsw_dsp *dsp, const tile_last *t, uint32_t y0, uint32_t y1, int32_t *lo,
                       int32_t *hi, int32_t *row, int32_t *out) {
    const uint32_t mw = t->mw, nw = tf_coarse_len(mw), ew = tf_detail_len(mw);
    if (t->zero) {
        memset(out, 0, (size_t)(y1 - y0) * mw * sizeof *out);
        return;
    }
    const int32_t *lo_rows = t->a + (size_t)y0 * nw, *hi_rows = t->band[BAND_HL] + (size_t)y0 * ew;
    if (t->ly) {
        dsp->synth_lanes(t->ly, t->a, t->band[BAND_LH], lo, nw, y0, y1, t->vmax);
        dsp->synth_lanes(t->ly, t->band[BAND_HL], t->band[BAND_HH], hi, ew, y0, y1, t->vmax);
        lo_rows = lo;
        hi_rows = hi;
    }
    for (uint32_t y = y0; y < y1; y++) {
        dsp->synth_row(t->lx, lo_rows + (size_t)(y - y0) * nw, hi_rows + (size_t)(y - y0) * ew, row, t->vmax);
        tile_samples_from_fixed(row, mw, out + (size_t)(y - y0) * mw);
    }
}

int tile_last_ok(const tile_plane *tp, uint32_t level) { return last_splits(tp->rule, tp->w, tp->levels, level); }

/* The synthesis of levels L .. level + 1 into a; or, when the last level
 * splits along x, of levels L .. level + 2, with the last level's bands
 * made ready (in the scratch, or with in_place over the plane's own) and
 * described in *last (return 1).  Returns 0 when a holds the whole output
 * (cw x ch), or a negative error. */
static int inverse_levels(tf_cache *tc, const tile_plane *tp, const plane_steps *st, const tile_quant *tq,
                          uint32_t level, const uint8_t *have_level, int32_t *a, int in_place, tile_scratch *scr,
                          tile_last *last) {
    uint32_t w = tp->w, h = tp->h, L = tp->levels;
    /* every entry of the scratch is written before it is read, so it is
     * not cleared */
    size_t big, line;
    tile_inverse_sizes(SD_CUBIC, w, h, level, &big, &line);
    tile_room room;
    tile_cubic_room(w, h, L, level, &room);
    int32_t *lo = mem_reuse_get(scr->mem, &scr->buf[TS_LO], room.lo);
    int32_t *hi = mem_reuse_get(scr->mem, &scr->buf[TS_HI], room.hi);
    int32_t *bands = mem_reuse_get(scr->mem, &scr->buf[TS_BANDS], room.bands);
    int32_t *t8 = mem_reuse_get(scr->mem, &scr->buf[TS_X], 16 * line);
    if (!lo || !hi || !bands || !t8) return SRSW_ENOMEM;
    uint32_t cw = tile_axis_len(SD_CUBIC, w, L), ch = tile_axis_len(SD_CUBIC, h, L);
    const srsw_dsp *dsp = scr->dsp;
    const int32_t vmax = tq->vmax;
    dsp->dequant(tp->ll, (size_t)cw * ch, q_code_step(st->ll), 0, vmax, a);
    for (uint32_t l = L; l > level; l--) {
        uint32_t mw = tile_axis_len(SD_CUBIC, w, l - 1), mh = tile_axis_len(SD_CUBIC, h, l - 1);
        const tf_line *lx = tf_splits(mw) ? tf_cache_get(tc, tf_ext_len(mw)) : NULL;
        const tf_line *ly = tf_splits(mh) ? tf_cache_get(tc, tf_ext_len(mh)) : NULL;
        if ((tf_splits(mw) && !lx) || (tf_splits(mh) && !ly)) return SRSW_ENOMEM;
        uint32_t nw = tf_coarse_len(mw), ew = tf_detail_len(mw);
        const int stop = l == level + 1 && lx;
        /* dequantized detail bands, back in B-spline coordinates */
        int32_t *band[3];
        size_t off = 0;
        for (int o = 0; o < 3; o++) {
            uint32_t bw, bh;
            /* in place: the band's values become its coefficients */
            band[o] = stop && in_place ? tp->band[l][o] : bands + off;
            size_t n = tile_band_dequant(tp, st, tq, l, o, have_level[l], dsp, band[o], &bw, &bh);
            off += n;
            if (!n || !have_level[l]) continue;
            const tf_ldl *fx, *fy;
            band_factors(lx, ly, o, tq->coords, &fx, &fy);
            band_from_ortho(dsp, fx, fy, band[o], bw, bh, vmax, t8);
        }
        if (stop) {
            *last = (tile_last){lx, ly, a, {band[0], band[1], band[2]}, mw, mh, vmax, 0};
            return 1;
        }
        /* vertical synthesis: [LL; LH] -> lo (mh x nw), [HL; HH] -> hi */
        if (ly) {
            dsp->synth_lanes(ly, a, band[BAND_LH], lo, nw, 0, ly->m, vmax);
            if (ew) dsp->synth_lanes(ly, band[BAND_HL], band[BAND_HH], hi, ew, 0, ly->m, vmax);
        } else {
            memcpy(lo, a, (size_t)nw * mh * sizeof *a);
            if (ew) memcpy(hi, band[BAND_HL], (size_t)ew * mh * sizeof *a);
        }
        /* horizontal synthesis into a (mh x mw) */
        if (lx) {
            /* rows of t->m values at a stride of mw: the extension sample of
             * an even length lands where the next row starts, and is
             * overwritten by it (the last one in the scratch's slack) */
            for (uint32_t y = 0; y < mh; y++)
                dsp->synth_row(lx, lo + (size_t)y * nw, hi + (size_t)y * ew, a + (size_t)y * mw, vmax);
        } else {
            memcpy(a, lo, (size_t)mw * mh * sizeof *a);
        }
    }
    return 0;
}

int tile_inverse_begin(tf_cache *tc, const tile_plane *tp, const plane_steps *st, const tile_quant *tq,
                       uint32_t level, const uint8_t *have_level, int32_t *a, tile_scratch *scr, tile_last *last) {
    if (!tile_last_ok(tp, level)) return SRSW_EINVAL;
    if (plane_reads_zero(tp, level, have_level)) {
        *last = (tile_last){NULL, NULL, NULL, {NULL, NULL, NULL}, tile_axis_len(SD_CUBIC, tp->w, level),
                            tile_axis_len(SD_CUBIC, tp->h, level), tq->vmax, 1};
        return SRSW_OK;
    }
    int rc = inverse_levels(tc, tp, st, tq, level, have_level, a, 1, scr, last);
    return rc < 0 ? rc : rc == 1 ? SRSW_OK : SRSW_EINVAL;
}

int tile_inverse(tf_cache *tc, const tile_plane *tp, const plane_steps *st,
                 const tile_quant *tq, uint32_t level, const uint8_t *have_level,
                 int32_t *out, tile_scratch *scr) {
    /* the synthesis is linear and rounds half up, so zero coefficients
     * give zero samples on every rule and path: no need to run it */
    if (plane_reads_zero(tp, level, have_level)) {
        memset(out, 0, (size_t)tile_axis_len(tp->rule, tp->w, level) * tile_axis_len(tp->rule, tp->h, level) *
                           sizeof *out);
        return SRSW_OK;
    }
    if (tp->rule != SD_CUBIC) return tile_inverse_rule(tc, tp, st, tq, level, have_level, out, scr);
    tile_room room;
    tile_cubic_room(tp->w, tp->h, tp->levels, level, &room);
    int32_t *a = mem_reuse_get(scr->mem, &scr->buf[TS_A], room.a);
    if (!a) return SRSW_ENOMEM;
    tile_last last;
    int rc = inverse_levels(tc, tp, st, tq, level, have_level, a, 0, scr, &last);
    if (rc < 0) return rc;
    if (rc == 0) {
        tile_samples_from_fixed(a, (size_t)tile_axis_len(SD_CUBIC, tp->w, level) *
                                       tile_axis_len(SD_CUBIC, tp->h, level), out);
        return SRSW_OK;
    }
    /* the last level a strip of rows at a time, each row to samples while
     * it is in cache: no array of the level's size is written but out */
    for (uint32_t y0 = 0; y0 < last.mh; y0 += TILE_STRIP) {
        uint32_t y1 = last.mh - y0 < TILE_STRIP ? last.mh : y0 + TILE_STRIP;
        tile_inverse_rows(scr->dsp, &last, y0, y1, scr->buf[TS_LO].p, scr->buf[TS_HI].p, scr->buf[TS_X].p,
                          out + (size_t)y0 * last.mw);
    }
    return SRSW_OK;
}

/* ---- statistics for the encoder's step weights --------------------------- */

int tile_synthesis_norm(tf_cache *tc, int rule, uint32_t l, int kind, int coords, double *norm_out) {
    if (rule != SD_CUBIC) return tile_synthesis_norm_rule(tc, rule, l, kind, coords, norm_out);
    /* A line long enough that level l is well inside; the response of an
     * impulse of amplitude 2^20 through the integer synthesis is linear to
     * far better than the precision needed here. */
    uint32_t m0 = (1u << (l + 5)) + 3;  /* stays odd at every level */
    uint32_t len[MAX_LEVELS + 2];
    len[0] = m0;
    for (uint32_t i = 1; i <= l; i++) len[i] = tf_coarse_len(len[i - 1]);
    srsw_mem *mem = tc->mem;
    int32_t *c = mem_alloc_array(mem, (size_t)m0 + 8, sizeof *c);
    int32_t *e = mem_alloc_array(mem, (size_t)m0 + 8, sizeof *e);
    int32_t *x = mem_alloc_array(mem, (size_t)m0 + 8, sizeof *x);
    int rc = SRSW_ENOMEM;
    if (!c || !e || !x) goto out;
    const tf_line *t = tf_cache_get(tc, len[l - 1]);
    if (!t) goto out;
    const double amp = 1048576.0;
    if (kind == 2) {
        e[t->e / 2] = (int32_t)amp;
        if (coords) tf_from_ortho(&t->fq, e, 1, 1, TF_VMAX);
    } else {
        c[t->n / 2] = (int32_t)amp;
        if (kind == 1 && coords) tf_from_ortho(&t->fp, c, 1, 1, TF_VMAX);
    }
    for (uint32_t i = l; i >= 1; i--) {
        const tf_line *ti = tf_cache_get(tc, len[i - 1]);
        if (!ti) goto out;
        tf_synth(ti, c, e, x, 1, 1, 1, 1, TF_VMAX);
        memcpy(c, x, ti->m * sizeof *c);
        memset(e, 0, ((size_t)m0 + 8) * sizeof *e);
    }
    double s2 = 0;
    for (uint32_t i = 0; i < m0; i++) s2 += (double)c[i] * c[i];
    *norm_out = sqrt(s2) / amp;
    rc = SRSW_OK;
out:
    mem_free(mem, c); mem_free(mem, e); mem_free(mem, x);
    return rc;
}
