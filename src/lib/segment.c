/* segment.c - segment coding and tile reconstruction. */
#include "segment.h"
#include "colour.h"

int tile_state_init(tile_state *ts, const rsw_header *h, uint32_t t, srsw_mem *mem) {
    memset(ts, 0, sizeof *ts);
    tile_rect(h, t, &ts->x0, &ts->y0, &ts->w, &ts->h);
    return mem ? tile_state_alloc(ts, h, mem) : SRSW_OK;
}

int tile_state_alloc(tile_state *ts, const rsw_header *h, srsw_mem *mem) {
    for (uint32_t p = 0; p < h->nplanes; p++) {
        int rc = tile_plane_alloc(&ts->plane[p], (int)h->filter, ts->w, ts->h, h->levels, mem);
        if (rc) { tile_state_free(ts, mem); return rc; }
    }
    return SRSW_OK;
}

void tile_state_free(tile_state *ts, srsw_mem *mem) {
    if (ts->bound) return;
    for (uint32_t p = 0; p < MAX_PLANES; p++) tile_plane_free(&ts->plane[p], mem);
    mem_free(mem, ts->resid);
    ts->resid = NULL;
}

uint64_t tile_state_coef_need(const rsw_header *h, uint32_t w, uint32_t ht, uint32_t level) {
    return tile_coef_count_above((int)h->filter, w, ht, h->levels, level) * h->nplanes;
}

uint64_t tile_state_resid_need(const rsw_header *h, uint32_t w, uint32_t ht) {
    return (h->flags & RSW_FLAG_RESIDUAL) ? (uint64_t)w * ht * h->channels : 0;
}

void tile_state_bind(tile_state *ts, const rsw_header *h, uint32_t t, uint32_t level, int32_t *coef,
                     int32_t *resid) {
    memset(ts, 0, sizeof *ts);
    tile_rect(h, t, &ts->x0, &ts->y0, &ts->w, &ts->h);
    size_t per = (size_t)tile_coef_count_above((int)h->filter, ts->w, ts->h, h->levels, level);
    for (uint32_t p = 0; p < h->nplanes; p++)
        tile_plane_layout(&ts->plane[p], (int)h->filter, ts->w, ts->h, h->levels, level, coef + p * per);
    ts->resid = resid;
    ts->bound = 1;
}

static int plane_chroma(const rsw_header *h, uint32_t p) { return h->colour == 1 && (p == 1 || p == 2); }

static int seg_level(const rsw_header *h, uint32_t s) { return (int)h->levels + 1 - (int)s; }

/* The parent band, and for chroma planes of version-2 YCoCg files the luma
 * plane's band of the same level and orientation (coded before them in the
 * segment). */
static void band_parent_luma(const rsw_header *h, const tile_state *ts, uint32_t p, uint32_t l, int o,
                             bc_parent *par);

static void band_parent(const tile_plane *tp, uint32_t l, int o, bc_parent *par) {
    memset(par, 0, sizeof *par);
    if (l >= tp->levels) return;
    uint32_t pw, ph;
    tile_band_size(tp->rule, tp->w, tp->h, l + 1, o, &pw, &ph);
    if (!pw) return;
    par->data = tp->band[l + 1][o]; par->w = pw; par->h = ph; par->shift = 1;
}

static void band_parent_luma(const rsw_header *h, const tile_state *ts, uint32_t p, uint32_t l, int o,
                             bc_parent *par) {
    band_parent(&ts->plane[p], l, o, par);
    if (h->version >= 2 && plane_chroma(h, p)) par->luma = ts->plane[0].band[l][o];
}

/* One segment's coder: fresh contexts, and the version's band coder. */
typedef struct seg_coder { bc_ctx *ctx; bc_work *wk, own; int v2; } seg_coder;

static int coder_open(seg_coder *sc, const rsw_header *h, bc_work *wk, srsw_mem *mem) {
    sc->v2 = h->version >= 2;
    bc_work_init(&sc->own, mem);
    sc->wk = wk ? wk : &sc->own;
    sc->ctx = bc_work_ctx(sc->wk, (int)h->version);
    return sc->ctx ? SRSW_OK : SRSW_ENOMEM;
}

static void coder_close(seg_coder *sc) {
    bc_work_free(&sc->own);   /* the contexts too, unless they are the caller's wk's */
}

static int enc_band(seg_coder *sc, rc_enc *e, int cls, int32_t *q, uint32_t w, uint32_t h, const bc_parent *par,
                    const bc_rdo *rdo) {
    if (sc->v2) return bc2_encode_band(e, sc->ctx, cls, q, w, h, par, rdo, sc->wk);
    if (rdo) bc_encode_band_rdo(e, sc->ctx, cls, q, w, h, par, rdo);
    else bc_encode_band(e, sc->ctx, cls, q, w, h, par);
    return SRSW_OK;
}

static int dec_band(seg_coder *sc, rc_dec *d, int cls, int32_t *q, uint32_t w, uint32_t h, const bc_parent *par) {
    return sc->v2 ? bc2_decode_band(d, sc->ctx, cls, q, w, h, par, sc->wk) : bc_decode_band(d, sc->ctx, cls, q, w, h, par);
}

/* ---- residual prediction (version 2) ---------------------------------- */

static inline int32_t med3(int32_t W, int32_t N, int32_t NW) {
    int32_t mx = W > N ? W : N, mn = W > N ? N : W;
    return NW >= mx ? mn : NW <= mn ? mx : W + N - NW;
}

static inline int32_t abs_diff(int32_t a, int32_t b) { return a > b ? a - b : b - a; }

/* JPEG-LS's context of a gradient: 9 regions, thresholds t[0..2]. */
static inline int grad_region(int32_t d, int32_t D, const int32_t *t) {
    int32_t a = d < 0 ? -d : d;
    int r = a <= D ? 0 : a < t[0] ? 1 : a < t[1] ? 2 : a < t[2] ? 3 : 4;
    return d < 0 ? -r : r;
}

void resid_line_prepare(resid_line *ln, uint32_t w, uint32_t C, uint32_t c, int32_t D, int32_t maxv, int bias) {
    ln->w = w; ln->C = C; ln->c = c; ln->D = D; ln->maxv = maxv; ln->bias = bias;
    /* JPEG-LS's default thresholds for the depth (factor 1 at 8 bits, 16
     * from 12 bits up) */
    const int32_t fa = ((maxv < 4095 ? maxv : 4095) + 128) >> 8;
    ln->t[0] = fa + 2 + 3 * D; ln->t[1] = 4 * fa + 3 + 5 * D; ln->t[2] = 17 * fa + 4 + 7 * D;
    /* gradients of t[2] and more are region +-4: a table up to there */
    ln->region_max = ln->t[2] <= RESID_REGION_MAX ? ln->t[2] : 0;
    for (int32_t d = -ln->region_max; d <= ln->region_max && ln->region_max; d++)
        ln->region[d + ln->region_max] = (int8_t)grad_region(d, D, ln->t);
    uint64_t div = 2 * (uint64_t)D + 1;
    int l = 0;
    while ((1ull << l) < div) l++;
    ln->div_shift = 20 + l;
    ln->div_mul = ((1ull << ln->div_shift) + div - 1) / div;
}

/* The region of gradient d, from the table when the line has one (table:
 * a constant of the caller's loop, 1 when ln->region_max is not 0). */
static inline __attribute__((always_inline)) int line_region(const resid_line *ln, int32_t d, int table) {
    if (!table) return grad_region(d, ln->D, ln->t);
    int32_t m = ln->region_max;
    return ln->region[(d < -m ? -m : d > m ? m : d) + m];
}

/* The MED prediction's bias correction in context k (JPEG-LS's C[Q]):
 * bias[k] the correction, bias[K + k] the sum of errors B, bias[2K + k]
 * the count N (halved with B at 64). */
static inline void bias_update(int32_t *bias, int k, int32_t err) {
    int32_t *C = bias + k, *B = bias + RESID_BIAS_CTX + k, *N = bias + 2 * RESID_BIAS_CTX + k;
    *B += err;
    if (++*N == 64) { *N = 32; *B = *B >= 0 ? *B / 2 : -((1 - *B) / 2); }
    if (*B <= -*N) {
        *B += *N; if (*C > -32768) --*C;
        if (*B <= -*N) *B = -*N + 1;
    } else if (*B > 0) {
        *B -= *N; if (*C < 32767) ++*C;
        if (*B > 0) *B = 0;
    }
}

/* One sample of resid_row at x, o = x C + c, with its neighbours
 * (has_up: row y - 1 exists; edge: x = 0 or x + 1 = w, where W, NW, NE
 * take their stand-ins).  The checks of has_up and edge are constants in
 * the loops that call it.  kup: 81 region(NE - N) + 9 region(N - NW), or
 * KUP_NONE to compute it here. */
enum { KUP_NONE = 1 << 20 };
static inline __attribute__((always_inline)) void resid_px(const resid_line *ln, uint32_t x, int has_up, int edge,
                                                           int bias_on, int table, int kup, const int32_t *base, const int32_t *up,
                                                           int32_t *fin, int32_t *q, const int32_t *src, int32_t *eb,
                                                           const int32_t *eb_up, int32_t *em, const int32_t *em_up,
                                                           int32_t *bias) {
    const uint32_t w = ln->w, C = ln->C;
    const size_t o = (size_t)x * C + ln->c;
    int32_t R = base[o], M = R, P = R;
    int k = -1, sg = 1;
    if (x || has_up) {
        int32_t W = !edge || x ? fin[o - C] : up[o];
        int32_t N = has_up ? up[o] : W;
        int32_t NW = !edge || (x && has_up) ? up[o - C] : N;
        if (bias_on) {
            int32_t NE = has_up && (!edge || x + 1 < w) ? up[o + C] : N;
            if (kup == KUP_NONE) kup = 81 * line_region(ln, NE - N, table) + 9 * line_region(ln, N - NW, table);
            k = kup + line_region(ln, NW - W, table);
            if (k < 0) { k = -k; sg = -1; }
            if (k == 0) k = -1;   /* flat: MED is exact, no bias to learn */
        }
        int32_t m = med3(W, N, NW) + (k > 0 ? sg * bias[k] : 0);   /* |bias| < 2^15 */
        P = M = m < 0 ? 0 : m > ln->maxv ? ln->maxv : m;
        /* |f - R| <= maxv < 2^17: the sums fit */
        if ((!edge || (x && has_up)) && eb[x - 1] + eb_up[x] <= em[x - 1] + em_up[x]) P = R;
    }
    if (src) q[x] = resid_units(ln, (int64_t)src[o] - P);
    int64_t v = P + (2 * (int64_t)ln->D + 1) * q[x];   /* |q| < 2^27 (bandcode.h), step <= 2^17 */
    int32_t f = (int32_t)(v < 0 ? 0 : v > ln->maxv ? ln->maxv : v);
    fin[o] = f;   /* after base[o] was read: the decoder's fin is its base */
    eb[x] = abs_diff(f, R);
    em[x] = abs_diff(f, M);
    if (k >= 0) bias_update(bias, k, sg * (f - M));
}

/* The interior of a row below the first (x = 1 .. w - 2), compiled for
 * each setting of the bias, the region table and the encoder (src). */
static inline __attribute__((always_inline)) void resid_inner(const resid_line *ln, int bias_on, int table,
                                                              const int32_t *base, const int32_t *up, int32_t *fin,
                                                              int32_t *q, const int32_t *src, int32_t *eb,
                                                              const int32_t *eb_up, int32_t *em, const int32_t *em_up,
                                                              int32_t *bias) {
    /* N - NW at x is NE - N at x - 1: one region of the row above a step */
    const size_t C = ln->C;
    const int32_t *u = up + ln->c;
    int r_nw = bias_on && ln->w > 2 ? line_region(ln, u[C] - u[0], table) : 0;
    for (uint32_t x = 1; x + 1 < ln->w; x++) {
        int r_ne = bias_on ? line_region(ln, u[(x + 1) * C] - u[x * C], table) : 0;
        resid_px(ln, x, 1, 0, bias_on, table, 81 * r_ne + 9 * r_nw, base, up, fin, q, src, eb, eb_up, em, em_up,
                 bias);
        r_nw = r_ne;
    }
}

SRSW_NO_COVERAGE
void resid_row(const resid_line *ln, uint32_t y, const int32_t *base, const int32_t *up, int32_t *fin, int32_t *q,
               const int32_t *src, int32_t *rows, int32_t *bias) {
    const uint32_t w = ln->w;
    /* |f - base| and |f - MED| of rows y - 1 and y */
    int32_t *eb_up = rows + (size_t)((y + 1) & 1) * w, *eb = rows + (size_t)(y & 1) * w;
    int32_t *em_up = eb_up + 2 * (size_t)w, *em = eb + 2 * (size_t)w;
    if (!up) {
        for (uint32_t x = 0; x < w; x++)
            resid_px(ln, x, 0, 1, ln->bias, 0, KUP_NONE, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
        return;
    }
    resid_px(ln, 0, 1, 1, ln->bias, 0, KUP_NONE, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
    if (!ln->bias && src) resid_inner(ln, 0, 0, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
    else if (!ln->bias) resid_inner(ln, 0, 0, base, up, fin, q, NULL, eb, eb_up, em, em_up, bias);
    else if (ln->region_max && src) resid_inner(ln, 1, 1, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
    else if (ln->region_max) resid_inner(ln, 1, 1, base, up, fin, q, NULL, eb, eb_up, em, em_up, bias);
    else if (src) resid_inner(ln, 1, 0, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
    else resid_inner(ln, 1, 0, base, up, fin, q, NULL, eb, eb_up, em, em_up, bias);
    if (w > 1) resid_px(ln, w - 1, 1, 1, ln->bias, 0, KUP_NONE, base, up, fin, q, src, eb, eb_up, em, em_up, bias);
}

/* Version 2: the residual of channel c >= 1 reads channel 0's at the same
 * position into its contexts, as chroma bands read luma (§7.3): the
 * channels' residuals share the base's luma error, and their signs agree
 * more often than not. */
static const bc_parent *resid_side(const seg_coder *sc, const tile_state *ts, uint32_t c, bc_parent *par) {
    if (!sc->v2) return NULL;
    memset(par, 0, sizeof *par);
    if (c > 0) par->luma = ts->resid;
    par->wide = 1;
    return par;
}

int seg_encode(const rsw_header *h, tile_state *ts, uint32_t s, const seg_rdo *rdo, rc_enc *e,
               srsw_mem *mem) {
    seg_coder sc;
    int rc = coder_open(&sc, h, NULL, mem);
    if (!rc && s == 0) {
        uint32_t w = tile_axis_len((int)h->filter, ts->w, h->levels), ht = tile_axis_len((int)h->filter, ts->h, h->levels);
        int32_t *scr = mem_alloc_array(mem, (size_t)w * ht, sizeof *scr);
        if (!scr) rc = SRSW_ENOMEM;
        for (uint32_t p = 0; p < h->nplanes && !rc; p++) {
            int cls = 6 + plane_chroma(h, p);
            if (sc.v2) rc = bc2_encode_ll(e, sc.ctx, cls, ts->plane[p].ll, w, ht, scr, sc.wk);
            else bc_encode_ll(e, sc.ctx, cls, ts->plane[p].ll, w, ht, scr);
        }
        mem_free(mem, scr);
    } else if (!rc && s <= h->levels) {
        uint32_t l = (uint32_t)seg_level(h, s);
        for (uint32_t p = 0; p < h->nplanes && !rc; p++)
            for (int o = 0; o < 3 && !rc; o++) {
                uint32_t bw, bh;
                tile_band_size((int)h->filter, ts->w, ts->h, l, o, &bw, &bh);
                if (!bw) continue;
                bc_parent par;
                band_parent_luma(h, ts, p, l, o, &par);
                bc_rdo q = {.step = q_code_step(h->steps[p].detail[l][o]), .theta64 = rdo ? rdo->theta64 : 0,
                            .rho = h->rho, .lambda = rdo ? rdo->lambda : 0, .cost = rdo ? rdo->cost : NULL};
                rc = enc_band(&sc, e, o + 3 * plane_chroma(h, p), ts->plane[p].band[l][o], bw, bh, &par, rdo ? &q : NULL);
            }
    } else if (!rc) {
        size_t area = (size_t)ts->w * ts->h;
        for (uint32_t c = 0; c < h->channels && !rc; c++) {
            bc_parent par;
            if (sc.v2) {
                rc_enc_bypass(e, ts->resid_pred >> c & 1, 1);
                if (ts->resid_pred >> c & 1) rc_enc_bypass(e, ts->resid_bias >> c & 1, 1);
            }
            rc = enc_band(&sc, e, c == 0 ? 8 : 9, ts->resid + c * area, ts->w, ts->h, resid_side(&sc, ts, c, &par),
                          NULL);
        }
    }
    coder_close(&sc);
    return rc;
}

int seg_decode(const rsw_header *h, tile_state *ts, uint32_t s, const uint8_t *data,
               size_t n, srsw_mem *mem, bc_work *wk) {
    if (s != ts->segs_done || s >= h->nsegments) return SRSW_ECORRUPT;
    if (!ts->plane[0].ll) {
        int arc = tile_state_alloc(ts, h, mem);
        if (arc) return arc;
    }
    seg_coder sc;
    int rc = coder_open(&sc, h, wk, mem);
    rc_dec d;
    rc_dec_init(&d, data, n);
    if (!rc && s == 0) {
        uint32_t w = tile_axis_len((int)h->filter, ts->w, h->levels), ht = tile_axis_len((int)h->filter, ts->h, h->levels);
        for (uint32_t p = 0; p < h->nplanes && !rc; p++) {
            int cls = 6 + plane_chroma(h, p);
            rc = sc.v2 ? bc2_decode_ll(&d, sc.ctx, cls, ts->plane[p].ll, w, ht, sc.wk)
                       : bc_decode_ll(&d, sc.ctx, cls, ts->plane[p].ll, w, ht);
        }
    } else if (!rc && s <= h->levels) {
        uint32_t l = (uint32_t)seg_level(h, s);
        for (uint32_t p = 0; p < h->nplanes && !rc; p++)
            for (int o = 0; o < 3 && !rc; o++) {
                uint32_t bw, bh;
                tile_band_size((int)h->filter, ts->w, ts->h, l, o, &bw, &bh);
                if (!bw) continue;
                bc_parent par;
                band_parent_luma(h, ts, p, l, o, &par);
                rc = dec_band(&sc, &d, o + 3 * plane_chroma(h, p), ts->plane[p].band[l][o], bw, bh, &par);
            }
    } else if (!rc) {
        size_t area = (size_t)ts->w * ts->h;
        /* the decoder's workers bring their own */
        if (!ts->resid) ts->resid = mem_alloc_array(mem, area * h->channels, sizeof(int32_t));
        if (!ts->resid) rc = SRSW_ENOMEM;
        ts->resid_pred = ts->resid_bias = 0;
        for (uint32_t c = 0; c < h->channels && !rc; c++) {
            bc_parent par;
            if (sc.v2) ts->resid_pred |= rc_dec_bypass(&d, 1) << c;
            if (ts->resid_pred >> c & 1) ts->resid_bias |= rc_dec_bypass(&d, 1) << c;
            rc = dec_band(&sc, &d, c == 0 ? 8 : 9, ts->resid + c * area, ts->w, ts->h, resid_side(&sc, ts, c, &par));
        }
        /* on failure the residual stays allocated (it is not used: segs_done
         * stays below) and is freed with the tile */
    }
    coder_close(&sc);
    if (rc == SRSW_OK) ts->segs_done = s + 1;
    return rc;
}

/* Planes (nplanes x area, already reconstructed) to interleaved final
 * samples.  Before anything of a tile has arrived (empty) it is mid-grey
 * and opaque. */
SRSW_NO_COVERAGE
static void planes_to_samples(const rsw_header *h, const int32_t *planes, size_t area, int empty,
                              int32_t *out) {
    const int32_t maxv = (int32_t)((1u << h->bit_depth) - 1);
    const int32_t *P0 = planes, *P1 = planes + area, *P2 = planes + 2 * area;
    uint32_t C = h->channels;
    int32_t mid = empty ? (maxv + 1) / 2 : 0;
    uint32_t alpha = (C == 2 || C == 4) ? C - 1 : 4;
    for (size_t i = 0; i < area; i++) {
        int32_t v[4];
        if (h->colour == 1) {
            ycocg_inverse(P0[i] + mid, P1[i], P2[i], &v[0], &v[1], &v[2]);
            if (C == 4) v[3] = planes[3 * area + i];
        } else {
            for (uint32_t c = 0; c < C; c++) v[c] = planes[c * area + i] + mid;
        }
        if (empty && alpha < 4) v[alpha] = maxv;
        for (uint32_t c = 0; c < C; c++) out[i * C + c] = clamp_i32(v[c], 0, maxv);
    }
}

/* The final samples: base plus residual, each channel as its flag says
 * (rows: 4 w values of scratch). */
SRSW_NO_COVERAGE
static void add_residual(const rsw_header *h, const tile_state *ts, int32_t *out, int32_t *rows) {
    const int32_t maxv = (int32_t)((1u << h->bit_depth) - 1);
    int64_t step = 2 * (int64_t)h->max_error + 1;
    uint32_t C = h->channels;
    size_t area = (size_t)ts->w * ts->h;
    for (uint32_t c = 0; c < C; c++) {
        const int32_t *resid = ts->resid + c * area;
        if (ts->resid_pred >> c & 1) {
            resid_line ln;
            resid_line_prepare(&ln, ts->w, C, c, h->max_error, maxv, (int)(ts->resid_bias >> c & 1));
            int32_t bias[RESID_BIAS_STATE] = {0};
            for (uint32_t y = 0; y < ts->h; y++) {
                int32_t *r = out + (size_t)y * ts->w * C;
                resid_row(&ln, y, r, y ? r - (size_t)ts->w * C : NULL, r, (int32_t *)resid + (size_t)y * ts->w, NULL,
                          rows, bias);
            }
            continue;
        }
        for (size_t i = 0; i < area; i++)
            out[i * C + c] = clamp_i32(out[i * C + c] + step * resid[i], 0, maxv);
    }
}

void tile_empty_pixel(const rsw_header *h, int32_t px[MAX_PLANES]) {
    int32_t zero[MAX_PLANES] = {0};
    planes_to_samples(h, zero, 1, 1, px);
}

/* The detail levels that nsegs segments of a tile bring (have[l] = 1). */
static void tile_have(const rsw_header *h, uint32_t nsegs, uint8_t have[MAX_LEVELS + 1]) {
    memset(have, 0, MAX_LEVELS + 1);
    for (uint32_t s = 1; s < nsegs && s <= h->levels; s++) have[seg_level(h, s)] = 1;
}

/* The planes of the tile at `level` from nsegs >= 1 segments (no residual)
 * into out[p]: in the scratch, or (consume) each over its own
 * coefficients, which tile_inverse allows, so that nothing but the
 * coefficients holds a tile (the caller must decode it again to reuse it). */
static int tile_planes(const rsw_header *h, const tile_state *ts, tf_cache *tc, uint32_t level, uint32_t nsegs,
                       tile_scratch *scr, int consume, int32_t *out[MAX_PLANES]) {
    uint32_t ow = tile_axis_len((int)h->filter, ts->w, level), oh = tile_axis_len((int)h->filter, ts->h, level);
    size_t area = (size_t)ow * oh;
    int in_place = consume && tile_coef_count_above((int)h->filter, ts->w, ts->h, h->levels, level) >= area;
    int32_t *planes = in_place ? NULL
                               : mem_reuse_get(scr->mem, &scr->buf[TS_PLANES], area * h->nplanes * sizeof *planes);
    if (!in_place && !planes) return SRSW_ENOMEM;
    uint8_t have[MAX_LEVELS + 1];
    tile_have(h, nsegs, have);
    tile_quant tq = {(int)h->coords, h->rho, 0, 0, header_vmax(h)};
    for (uint32_t p = 0; p < h->nplanes; p++) {
        out[p] = in_place ? ts->plane[p].ll : planes + p * area;
        int rc = tile_inverse(tc, &ts->plane[p], &h->steps[p], &tq, level, have, out[p], scr);
        if (rc) return rc;
    }
    return SRSW_OK;
}

/* tile_reconstruct_into when every plane's last level splits along x
 * (tile_last_ok): the planes up to their last levels, then that level of
 * all planes a strip of rows at a time, and the strip's rows of the region
 * straight to pixels: the planes are never written whole. */
static int tile_strips_into(const rsw_header *h, const tile_state *ts, tf_cache *tc, uint32_t level,
                            uint32_t nsegs, tile_scratch *scr, uint8_t *pixels, size_t stride, uint32_t x0,
                            uint32_t x1, uint32_t y0, uint32_t y1) {
    double t0 = clock_seconds(), t_out = 0;
    uint8_t have[MAX_LEVELS + 1];
    tile_have(h, nsegs, have);
    tile_quant tq = {(int)h->coords, h->rho, 0, 0, header_vmax(h)};
    tile_room room;
    tile_cubic_room(ts->w, ts->h, h->levels, level, &room);
    const uint32_t ow = tile_axis_len((int)h->filter, ts->w, level);
    const size_t strip = (size_t)TILE_STRIP * ow;
    int32_t *a = mem_reuse_get(scr->mem, &scr->buf[TS_LAST], room.a * h->nplanes);
    int32_t *rows = mem_reuse_get(scr->mem, &scr->buf[TS_ROWS], strip * sizeof *rows * h->nplanes);
    if (!a || !rows) return SRSW_ENOMEM;
    tile_last last[MAX_PLANES];
    for (uint32_t p = 0; p < h->nplanes; p++) {
        int rc = tile_inverse_begin(tc, &ts->plane[p], &h->steps[p], &tq, level, have,
                                    a + p * (room.a / sizeof *a), scr, &last[p]);
        if (rc) return rc;
    }
    const int32_t maxv = (int32_t)((1u << h->bit_depth) - 1);
    /* the strips that hold rows of the region */
    for (uint32_t s0 = y0 - y0 % TILE_STRIP; s0 < y1; s0 += TILE_STRIP) {
        uint32_t s1 = last[0].mh - s0 < TILE_STRIP ? last[0].mh : s0 + TILE_STRIP;
        for (uint32_t p = 0; p < h->nplanes; p++)
            tile_inverse_rows(scr->dsp, &last[p], s0, s1, scr->buf[TS_LO].p, scr->buf[TS_HI].p, scr->buf[TS_X].p,
                              rows + p * strip);
        double t1 = clock_seconds();
        for (uint32_t y = s0 > y0 ? s0 : y0; y < s1 && y < y1; y++) {
            const int32_t *r[4] = {NULL, NULL, NULL, NULL};
            for (uint32_t p = 0; p < h->nplanes; p++) r[p] = rows + p * strip + (size_t)(y - s0) * ow + x0;
            scr->dsp->store_row(r, x1 - x0, h->channels, h->colour == 1, maxv, pixels + (size_t)(y - y0) * stride);
        }
        t_out += clock_seconds() - t1;
    }
    scr->t_transform += clock_seconds() - t0 - t_out;
    scr->t_output += t_out;
    return SRSW_OK;
}

int tile_reconstruct_into(const rsw_header *h, const tile_state *ts, tf_cache *tc, uint32_t level, uint32_t nsegs,
                          tile_scratch *scr, srsw_image *o, uint32_t x0, uint32_t x1, uint32_t y0, uint32_t y1,
                          uint32_t ox, uint32_t oy) {
    if (nsegs == 0 || (level == 0 && ts->resid && nsegs > h->levels + 1)) return SRSW_EINVAL;
    size_t stride = o->stride ? o->stride : srsw_image_row_bytes(o->width, o->channels, o->bit_depth);
    size_t pix = (size_t)o->channels * (o->bit_depth > 8 ? 2 : 1);
    if (h->nplanes <= MAX_PLANES && tile_last_ok(&ts->plane[0], level)) {
        uint8_t *at = (uint8_t *)o->pixels + (size_t)oy * stride + (size_t)ox * pix;
        return tile_strips_into(h, ts, tc, level, nsegs, scr, at, stride, x0, x1, y0, y1);
    }
    int32_t *planes[MAX_PLANES];
    double t0 = clock_seconds();
    int rc = tile_planes(h, ts, tc, level, nsegs, scr, 1, planes);
    double t1 = clock_seconds();
    scr->t_transform += t1 - t0;
    if (rc) return rc;
    uint32_t ow = tile_axis_len((int)h->filter, ts->w, level);
    int32_t maxv = (int32_t)((1u << h->bit_depth) - 1);
    for (uint32_t y = y0; y < y1; y++) {
        const int32_t *rows[4] = {NULL, NULL, NULL, NULL};
        for (uint32_t p = 0; p < h->nplanes; p++) rows[p] = planes[p] + (size_t)y * ow + x0;
        uint8_t *dst = (uint8_t *)o->pixels + (size_t)(oy + y - y0) * stride + (size_t)ox * pix;
        scr->dsp->store_row(rows, x1 - x0, h->channels, h->colour == 1, maxv, dst);
    }
    scr->t_output += clock_seconds() - t1;
    return SRSW_OK;
}

int tile_reconstruct(const rsw_header *h, const tile_state *ts, tf_cache *tc, uint32_t level,
                     uint32_t nsegs, int32_t *out, tile_scratch *scr) {
    size_t area = (size_t)tile_axis_len((int)h->filter, ts->w, level) * tile_axis_len((int)h->filter, ts->h, level);
    if (nsegs == 0) {   /* nothing arrived: the empty pixel everywhere */
        int32_t px[MAX_PLANES];
        tile_empty_pixel(h, px);
        for (size_t i = 0; i < area; i++) memcpy(out + i * h->channels, px, h->channels * sizeof *px);
        return SRSW_OK;
    }
    int32_t *planes[MAX_PLANES];
    double t0 = clock_seconds();
    int rc = tile_planes(h, ts, tc, level, nsegs, scr, 0, planes);  /* not consumed */
    double t1 = clock_seconds();
    scr->t_transform += t1 - t0;
    if (rc) return rc;
    planes_to_samples(h, planes[0], area, 0, out);
    if (level == 0 && ts->resid && nsegs > h->levels + 1) {
        /* TS_X holds 16 rows of the tile's width (tile_scratch_reserve) */
        int32_t *rows = mem_reuse_get(scr->mem, &scr->buf[TS_X], 4 * (size_t)ts->w * sizeof *rows);
        if (!rows) return SRSW_ENOMEM;
        add_residual(h, ts, out, rows);
    }
    scr->t_output += clock_seconds() - t1;
    return SRSW_OK;
}
