/* encode.c - image -> colour planes -> tiles -> segments -> container. */
#include <math.h>
#include <stdlib.h>
#include <time.h>
#include "segment.h"
#include "colour.h"
#include "parallel.h"

#define DEFAULT_TILE 1024
#define DEFAULT_MAX_LEVELS 6

void srsw_encode_options_default(srsw_encode_options *o) {
    memset(o, 0, sizeof *o);
    o->quality = 75;
    o->max_error = -1;
    o->levels = 0;
    o->tile_size = 0;
    o->threads = 0;
    o->coords = 1;
}

size_t srsw_image_row_bytes(uint32_t width, uint32_t channels, uint32_t bit_depth) {
    if (channels < 1 || channels > 4 || bit_depth < 1 || bit_depth > 16) return 0;
    size_t r;
    if (!size_mul(width, (size_t)channels * (bit_depth > 8 ? 2 : 1), &r)) return 0;
    return r;
}

static int check_image(const srsw_image *img) {
    if (!img || !img->pixels) return SRSW_EINVAL;
    if (img->width < 1 || img->height < 1 || img->width > SRSW_MAX_DIMENSION || img->height > SRSW_MAX_DIMENSION) return SRSW_EINVAL;
    size_t rb = srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    if (!rb) return SRSW_EINVAL;
    if (img->stride != 0 && img->stride < rb) return SRSW_EINVAL;
    return SRSW_OK;
}

/* Samples must fit the declared depth (a 16-bit buffer labelled 12-bit
 * with values above 4095 is a caller's mistake, not something to clip). */
SRSW_NO_COVERAGE
static int check_rows(const uint8_t *pixels, size_t stride, uint32_t rows, size_t samples_per_row,
                      uint32_t bit_depth) {
    if (bit_depth == 8 || bit_depth == 16) return SRSW_OK;
    uint32_t maxv = (1u << bit_depth) - 1, over = 0;
    for (uint32_t y = 0; y < rows; y++) {
        const uint8_t *row = pixels + (size_t)y * stride;
        if (bit_depth > 8)
            for (size_t i = 0; i < samples_per_row; i++) { uint16_t u; memcpy(&u, row + 2 * i, 2); over |= u > maxv; }
        else
            for (size_t i = 0; i < samples_per_row; i++) over |= row[i] > maxv;
    }
    return over ? SRSW_EINVAL : SRSW_OK;
}

static int check_options(const srsw_encode_options *o) {
    if (o->max_error < 0 && (o->quality < 1 || o->quality > 100)) return SRSW_EINVAL;
    if (o->max_error < -1 || o->max_error > SRSW_MAX_ERROR) return SRSW_EINVAL;
    if (o->levels < 0 || o->levels > (int)MAX_LEVELS) return SRSW_EINVAL;
    if (o->tile_size != 0 && (o->tile_size < (int)SRSW_MIN_TILE || o->tile_size > (int)SRSW_MAX_TILE)) return SRSW_EINVAL;
    if (o->coords < 0 || o->coords > 1 || o->threads < 0) return SRSW_EINVAL;
    if (o->cpu != SRSW_CPU_AUTO && o->cpu != SRSW_CPU_C) return SRSW_EINVAL;
    if (o->effort != 0 && o->effort != SRSW_EFFORT_FAST) return SRSW_EINVAL;
    for (int i = 0; i < 7; i++) if (o->reserved[i]) return SRSW_EINVAL;
    if (o->filter != 0 && !tile_rule_valid(o->filter)) return SRSW_EINVAL;
    return SRSW_OK;
}

/* Automatic number of levels: split while a direction of the nominal tile
 * is still long enough, at most DEFAULT_MAX_LEVELS. */
static uint32_t useful_levels(int rule, uint32_t tw, uint32_t th, uint32_t cap) {
    uint32_t l = 0;
    while (l < cap && (sd_detail_len(rule, 0, tile_axis_len(rule, tw, l)) || sd_detail_len(rule, 0, tile_axis_len(rule, th, l)))) l++;
    return l;
}

/* Quality -> pixel-domain step (8-bit units): 4 at q = 90, doubling every
 * 15.4 quality points; about 2.5 at q = 100 and 220 at q = 1. */
static double quality_step(int q) { return 4.0 * pow(2.0, (90 - q) / 15.4); }

#define CHROMA_FACTOR 6.0
#define THETA64 32
#define RHO64 4
#define LAMBDA 0.13
#define FINE_HV_FACTOR 0.9
#define LL_FACTOR 1.4

/* Chroma (Co, Cg) step relative to luma: coarse at low quality where the
 * eye and PSNR-Y care least, near 1.5 at q = 100; 1 for bounded files,
 * whose bound is on every channel. */
static double chroma_factor(int quality, int bounded) {
    if (bounded) return 1.0;
    double f = quality / 100.0;
    return CHROMA_FACTOR - (CHROMA_FACTOR - 2.0) * f * f;
}

static int make_steps(rsw_header *h, tf_cache *tc, double delta, double chroma) {
    double nc[MAX_LEVELS + 1], no[MAX_LEVELS + 1], nd[MAX_LEVELS + 1];
    for (uint32_t l = 1; l <= h->levels; l++) {
        int rc = tile_synthesis_norm(tc, (int)h->filter, l, 0, (int)h->coords, &nc[l]);
        if (!rc) rc = tile_synthesis_norm(tc, (int)h->filter, l, 1, (int)h->coords, &no[l]);
        if (!rc) rc = tile_synthesis_norm(tc, (int)h->filter, l, 2, (int)h->coords, &nd[l]);
        if (rc) return rc;
    }
    for (uint32_t p = 0; p < h->nplanes; p++) {
        double dp = delta * ((h->colour == 1 && (p == 1 || p == 2)) ? chroma : 1.0) * 65536.0;
        for (uint32_t l = 1; l <= h->levels; l++) {
            /* Measured on the corpus: the finest HL/LH bands a little finer
             * than the norms alone say (about -1 % BD-rate). */
            double lm = l == 1 ? FINE_HV_FACTOR : 1.0;
            h->steps[p].detail[l][BAND_HL] = q_step_code(lm * dp / (nd[l] * no[l]));
            h->steps[p].detail[l][BAND_LH] = q_step_code(lm * dp / (no[l] * nd[l]));
            h->steps[p].detail[l][BAND_HH] = q_step_code(dp / (nd[l] * nd[l]));
        }
        double ll = h->levels ? nc[h->levels] * nc[h->levels] : 1.0;
        /* The coarsest band is cheap and visible: a finer step there. */
        h->steps[p].ll = q_step_code(dp / ll / LL_FACTOR);
    }
    return SRSW_OK;
}


/* ---- the encoder ---------------------------------------------------------------
 *
 * Rows arrive top to bottom into a strip of one tile row (or, for
 * srsw_encode, the caller's whole image stands in for the strip); once a
 * strip is complete its tiles are coded on the workers and only their coded
 * segments are kept.  The file is written when every row is in: its HEAD
 * holds the stream id, a digest of every segment, so nothing can go out
 * before the last tile is coded (and a failing encode writes nothing). */

typedef struct enc_worker {
    tf_cache tc;
    tile_scratch scr;
    mem_reuse coef, resid, rec, pred;
    double t_transform, t_entropy, t_bound;   /* seconds in encode_tile's stages */
} enc_worker;

/* One pass over some tiles: the header (its steps) and where the coded
 * bytes go; trials have their own of both. */
typedef struct enc_job {
    srsw_encoder *e;
    const rsw_header *h;
    const srsw_image *img;  /* the source rows ... */
    uint32_t img_y0;        /* ... from this image row on */
    obuf *segs;             /* [s * ntiles + t] */
    const uint32_t *only;   /* job k: tile only[k]; NULL: tile first + k */
    uint32_t first;
    int final;              /* the file's pass: bounds measured, tiles verified */
    int theta64;
    double lambda;
} enc_job;

struct srsw_encoder {
    srsw_mem mem;               /* every allocation of the encode */
    srsw_encode_options opt;
    rsw_header h;               /* geometry from create; steps once the base step is known */
    int steps_ready;
    int err;                    /* first error: sticky, and nothing is written */
    int nw;                     /* workers */
    enc_worker workers[SRSW_MAX_THREADS];
    obuf *segs;                 /* [s * ntiles + t] */
    int32_t (*tile_bounds)[MAX_LEVELS + 2];   /* bounded files: per tile, per segment count */
    float cost[BC_COST_TAB];    /* bits per decision, for the rate-distortion choices */
    const srsw_image *whole;    /* srsw_encode: the caller's image, read in place */
    obuf *out_buf;              /* srsw_encode: the output, reserved at its size */
    srsw_image strip;           /* rows strip_y0 .. strip_y0 + strip.height - 1 (owned) */
    uint32_t strip_y0, strip_fill;
    /* With threads, a strip's tile row is coded on the pool while the
     * caller fills the other strip: busy[] and their jobs (pending[]),
     * oldest busy_first % SRSW_POOL_JOBS; two for a moment, so that the
     * next tile row starts before the last tiles of this one end */
    srsw_pool *pool;
    tile_cost *costs;           /* with threads: the tiles of a job, by tile_detail */
    uint32_t *order;            /* with threads: SRSW_POOL_JOBS orders of a job's tiles, dearest first */
    uint8_t *strip_spare;       /* the second strip's rows, or NULL */
    srsw_image busy[SRSW_POOL_JOBS];
    enc_job pending[SRSW_POOL_JOBS];
    uint32_t busy_first, busy_n;
    uint32_t rows_in;           /* rows received */
    srsw_metadata *meta;        /* copies */
    size_t nmeta;
    double t0;
};


/* The caller's hooks, as the encoder keeps them (coded segments are
 * allocated with them directly, like srsw_encode's output). */
static const srsw_allocator *enc_hooks(const srsw_encoder *e) { return e->mem.have_hooks ? &e->mem.hooks : NULL; }

/* Row y (image coordinates), channel-interleaved, of the source as int32. */
SRSW_NO_COVERAGE
static void image_row(const enc_job *j, uint32_t y, uint32_t x0, uint32_t w, int32_t *out) {
    const srsw_image *img = j->img;
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    const uint8_t *row = (const uint8_t *)img->pixels + (size_t)(y - j->img_y0) * stride;
    size_t n = (size_t)w * img->channels, i0 = (size_t)x0 * img->channels;
    if (img->bit_depth > 8) {
        for (size_t i = 0; i < n; i++) { uint16_t u; memcpy(&u, row + 2 * (i0 + i), 2); out[i] = u; } /* any alignment */
    } else {
        for (size_t i = 0; i < n; i++) out[i] = row[i0 + i];
    }
}

/* One row of w pixels of C interleaved samples into planes p[c] (restrict
 * and the layout in locals, so that the loops are vectorized). */
static void row_to_planes(const int32_t *restrict px, uint32_t w, uint32_t C, int colour, int32_t *restrict p0,
                          int32_t *restrict p1, int32_t *restrict p2, int32_t *restrict p3) {
    if (colour && C == 3) {
        for (uint32_t x = 0; x < w; x++) ycocg_forward(px[3 * x], px[3 * x + 1], px[3 * x + 2], &p0[x], &p1[x], &p2[x]);
    } else if (colour) {
        for (uint32_t x = 0; x < w; x++) {
            ycocg_forward(px[4 * x], px[4 * x + 1], px[4 * x + 2], &p0[x], &p1[x], &p2[x]);
            p3[x] = px[4 * x + 3];
        }
    } else {
        int32_t *p[4] = {p0, p1, p2, p3};
        for (uint32_t c = 0; c < C; c++)
            for (uint32_t x = 0; x < w; x++) p[c][x] = px[(size_t)x * C + c];
    }
}

/* Planes of one tile from the image: YCoCg-R for colour, alpha as is. */
SRSW_NO_COVERAGE
static void tile_samples(const enc_job *j, const tile_state *ts, int32_t *planes, int32_t *row) {
    const rsw_header *h = j->h;
    const size_t area = (size_t)ts->w * ts->h;
    const uint32_t C = h->channels, w = ts->w;
    const int colour = h->colour == 1;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(j, ts->y0 + y, ts->x0, w, row);
        int32_t *p0 = planes + (size_t)y * w;
        row_to_planes(row, w, C, colour, p0, C > 1 ? p0 + area : NULL, C > 2 ? p0 + 2 * area : NULL,
                      C > 3 ? p0 + 3 * area : NULL);
    }
}

static obuf *job_seg(const enc_job *j, uint32_t s, uint32_t t) {
    return &j->segs[(size_t)s * j->h->tiles_x * j->h->tiles_y + t];
}

static int code_segment(enc_job *j, tile_state *ts, uint32_t t, uint32_t s, srsw_mem *mem) {
    rc_enc e;
    rc_enc_init(&e, mem);
    seg_rdo rdo = {j->theta64, j->lambda, j->e->cost};
    int rc = seg_encode(j->h, ts, s, (s >= 1 && s <= j->h->levels) ? &rdo : NULL, &e, mem);
    rc_enc_finish(&e);
    if (!rc && e.failed) rc = SRSW_ENOMEM;
    /* segments are kept until the file is written: exactly their size */
    obuf *o = job_seg(j, s, t);
    if (!rc && e.len) rc = obuf_reserve(o, o->len + e.len);
    if (!rc) rc = obuf_put(o, e.buf, e.len);
    rc_enc_free(&e);
    return rc;
}

static int32_t max_i32(int32_t a, int32_t b) { return a > b ? a : b; }

/* About the bits the band coder spends on v: the sum of the values' bit
 * lengths (a sum of magnitudes would let a few large values outweigh
 * thousands of small ones). */
static uint64_t sum_bits(const int32_t *v, size_t n) {
    uint64_t s = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t a = (uint32_t)iabs32(v[i]);
        s += a ? 33u - (uint32_t)__builtin_clz(a) : 0u;
    }
    return s;
}

/* Bounded files: the residual of every channel against the decoder's own
 * reconstruction rec (step 2D + 1) three ways: as it is, predicted by MED
 * or the base (resid_row), and so with MED's bias corrected; each channel
 * keeps the one of fewest bits (ts->resid_pred, resid_bias say which).
 * The predicted ways are sequential and cost most: all three run over
 * the first quarter of the tile's rows, then only the one of fewest bits
 * there, which is the pick (on the corpus the files are within +-0.5 % of
 * computing all three to the end, and 2.6 % larger on the depth map at
 * D = 2, where the bias and no-bias ways tie in bits over the whole tile;
 * the bounded encode of the 4 MP mosaic takes 35 % less time; the plain
 * residual stopping there too, rather than running on to compare whole
 * tiles, changed the corpus' bounded files by at most +0.03 % and took 5 %
 * of a lossless encode's instructions).
 * Returns the largest error of the full decode, measured on the final
 * samples as the decoder computes them.  pred: 2 C areas of scratch, then
 * per variant 2 rows of C-interleaved final samples, 4 C rows and C bias
 * states of predictor state (RESID_SCRATCH). */
enum { RESID_VARIANTS = 2 };   /* predicted: without and with bias */

static size_t resid_scratch(uint32_t w, uint32_t ht, uint32_t C) {
    return RESID_VARIANTS * (((size_t)w * ht + 6 * (size_t)w + RESID_BIAS_STATE) * C);
}

/* Per channel, the variant (-1: none) of fewest bits over the first n
 * samples of each plane. */
static void resid_trial_pick(const int32_t *plain, int32_t *const *q, int nv, uint32_t C, size_t area, size_t n,
                             int *pick) {
    for (uint32_t c = 0; c < C; c++) {
        uint64_t best = sum_bits(plain + c * area, n);
        pick[c] = -1;
        for (int v = 0; v < nv; v++) {
            uint64_t b = sum_bits(q[v] + c * area, n);
            if (b < best) { best = b; pick[c] = v; }
        }
    }
}

SRSW_NO_COVERAGE
static int32_t tile_residual(const enc_job *j, tile_state *ts, const int32_t *rec, int32_t *row, int32_t *pred) {
    const rsw_header *h = j->h;
    const uint32_t w = ts->w, C = h->channels;
    const size_t area = (size_t)w * ts->h, wc = (size_t)w * C;
    const int32_t D = h->max_error, maxv = (int32_t)((1u << h->bit_depth) - 1);
    const int64_t step = 2 * (int64_t)D + 1;
    const int nv = h->version >= 2 ? RESID_VARIANTS : 0;
    const uint32_t trial_rows = ts->h / 4 > 16 ? ts->h / 4 : 16;
    /* variant v: its planes, final rows, predictor rows and bias states */
    int32_t *q[RESID_VARIANTS], *fin[RESID_VARIANTS], *rows[RESID_VARIANTS], *bias[RESID_VARIANTS];
    for (int v = 0; v < RESID_VARIANTS; v++) {
        q[v] = pred + v * area * C;
        fin[v] = pred + RESID_VARIANTS * area * C + v * (6 * wc + RESID_BIAS_STATE * C);
        rows[v] = fin[v] + 2 * wc;
        bias[v] = rows[v] + 4 * wc;
        memset(bias[v], 0, RESID_BIAS_STATE * C * sizeof *bias[v]);
    }
    int32_t err[RESID_VARIANTS + 1][MAX_PLANES] = {{0}};
    int running[MAX_PLANES];   /* past the trial rows: the variant still computed, -1 none, nv both */
    resid_line ln[MAX_PLANES];
    for (uint32_t c = 0; c < C; c++) {
        resid_line_prepare(&ln[c], w, C, c, D, maxv, 0);
        running[c] = nv;
    }
    for (uint32_t y = 0; y < ts->h; y++) {
        if (y == trial_rows && nv) resid_trial_pick(ts->resid, q, nv, C, area, (size_t)y * w, running);
        image_row(j, ts->y0 + y, ts->x0, w, row);
        const int32_t *base = rec + y * wc;
        for (uint32_t c = 0; c < C; c++) {
            int32_t *e = ts->resid + c * area + (size_t)y * w, m = err[0][c];
            for (uint32_t x = 0; x < w && (running[c] < 0 || running[c] == nv); x++) {
                size_t o = (size_t)x * C + c;
                int32_t r = resid_units(&ln[c], (int64_t)row[o] - base[o]);
                e[x] = r;
                m = max_i32(m, iabs32(row[o] - clamp_i32(base[o] + step * r, 0, maxv)));
            }
            err[0][c] = m;
            for (int v = 0; v < nv; v++) {
                if (running[c] != nv && running[c] != v) continue;
                int32_t *f = fin[v] + (y & 1) * wc;
                ln[c].bias = v;
                resid_row(&ln[c], y, base, y ? fin[v] + ((y - 1) & 1) * wc : NULL, f,
                          q[v] + c * area + (size_t)y * w, row, rows[v] + 4 * (size_t)w * c,
                          bias[v] + RESID_BIAS_STATE * c);
                m = err[v + 1][c];
                for (uint32_t x = 0; x < w; x++) m = max_i32(m, iabs32(row[x * C + c] - f[x * C + c]));
                err[v + 1][c] = m;
            }
        }
    }
    int32_t worst = 0;
    ts->resid_pred = ts->resid_bias = 0;
    for (uint32_t c = 0; c < C; c++) {
        int32_t *e = ts->resid + c * area;
        /* past the trial rows only the way of fewest bits there was
         * computed: it is the pick */
        int pick = running[c];
        if (pick == nv) {
            uint64_t best = sum_bits(e, area);
            pick = -1;
            for (int v = 0; v < nv; v++) {
                uint64_t b = sum_bits(q[v] + c * area, area);
                if (b < best) { best = b; pick = v; }
            }
        }
        if (pick >= 0) {
            memcpy(e, q[pick] + c * area, area * sizeof *e);
            ts->resid_pred |= 1u << c;
            ts->resid_bias |= (uint32_t)pick << c;
        }
        worst = max_i32(worst, err[pick + 1][c]);
    }
    return worst;
}

/* Largest |source - rec| over the tile. */
SRSW_NO_COVERAGE
static int32_t tile_max_error(const enc_job *j, const tile_state *ts, const int32_t *rec, int32_t *row) {
    uint32_t C = j->h->channels;
    int32_t m = 0;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(j, ts->y0 + y, ts->x0, ts->w, row);
        const int32_t *r = rec + (size_t)y * ts->w * C;
        for (size_t i = 0; i < (size_t)ts->w * C; i++) {
            int32_t d = iabs32(row[i] - r[i]);
            if (d > m) m = d;
        }
    }
    return m;
}

/* The tile as a decoder reads it from the bytes just coded, every sample
 * checked against the source while its rows are still here: the bound
 * holds for what is written, not only for the encoder's own values.  The
 * worker's coefficient buffers are cleared and reused (the tile is coded). */
static int verify_tile(enc_job *j, uint32_t t, enc_worker *w, int32_t *rec, int32_t *row) {
    const rsw_header *h = j->h;
    memset(w->coef.p, 0, w->coef.size);
    if (w->resid.p) memset(w->resid.p, 0, w->resid.size);
    tile_state ts;
    tile_state_bind(&ts, h, t, 0, w->coef.p, w->resid.p);
    for (uint32_t s = 0; s < h->nsegments; s++) {
        const obuf *o = job_seg(j, s, t);
        int rc = seg_decode(h, &ts, s, o->p, o->len, &j->e->mem, NULL);
        if (rc) return rc == SRSW_ENOMEM ? rc : SRSW_EBOUND;
    }
    int rc = tile_reconstruct(h, &ts, &w->tc, 0, h->nsegments, rec, &w->scr);
    if (!rc && tile_max_error(j, &ts, rec, row) > h->max_error) rc = SRSW_EBOUND;
    return rc;
}

/* Does segment s (0: LL, else the bands of level L + 1 - s) hold only
 * zeros, in every plane? */
static int segment_zero(const rsw_header *h, const tile_state *ts, uint32_t s) {
    for (uint32_t p = 0; p < h->nplanes; p++)
        if (!(s == 0 ? tile_ll_zero(&ts->plane[p]) : tile_level_zero(&ts->plane[p], h->levels + 1 - s))) return 0;
    return 1;
}

/* Bounded files: residual segment, and (final pass) the bound after each
 * segment boundary, measured with the decoder's arithmetic, then the
 * tile's verification.  The base (L + 1 segments) is reconstructed once,
 * for the residual and its bound; the full decode's bound follows from it
 * and the residual. */
static int tile_bounded(enc_job *j, tile_state *ts, uint32_t t, enc_worker *w) {
    const rsw_header *h = j->h;
    srsw_mem *mem = &j->e->mem;
    size_t area = (size_t)ts->w * ts->h;
    int32_t *rec = mem_reuse_get(mem, &w->rec, area * h->channels * sizeof *rec);
    int32_t *row = mem_reuse_get(mem, &w->scr.buf[TS_SAMPLES], (size_t)ts->w * h->channels * sizeof *row);
    size_t npred = resid_scratch(ts->w, ts->h, h->channels);
    int32_t *pred = mem_reuse_get(mem, &w->pred, npred * sizeof *pred);
    if (!rec || !row || !pred) return SRSW_ENOMEM;
    int rc = tile_reconstruct(h, ts, &w->tc, 0, h->levels + 1, rec, &w->scr);
    if (rc) return rc;
    int32_t final_error = tile_residual(j, ts, rec, row, pred);
    ts->segs_done = h->levels + 2;
    rc = code_segment(j, ts, t, h->levels + 1, mem);
    if (rc || !j->final) return rc;
    /* b[k - 1]: the bound after k segments; a segment of zeros leaves the
     * reconstruction, and so the bound, as it was */
    int32_t *b = j->e->tile_bounds[t];
    int last_zero = h->levels > 0 && segment_zero(h, ts, h->levels);
    if (!last_zero) b[h->levels] = tile_max_error(j, ts, rec, row);
    b[h->levels + 1] = final_error;
    for (uint32_t k = 1; k <= h->levels && !rc; k++) {
        if (k > 1 && segment_zero(h, ts, k - 1)) { b[k - 1] = b[k - 2]; continue; }
        rc = tile_reconstruct(h, ts, &w->tc, 0, k, rec, &w->scr);
        if (!rc) b[k - 1] = tile_max_error(j, ts, rec, row);
    }
    if (last_zero) b[h->levels] = b[h->levels - 1];
    return rc ? rc : verify_tile(j, t, w, rec, row);
}

/* Worker: transform, quantize and code every segment of one tile, on the
 * worker's buffers (only the coded bytes outlive the job). */
static int encode_tile(void *arg, uint32_t k, int worker) {
    enc_job *j = arg;
    uint32_t t = j->only ? j->only[k] : j->first + k;
    srsw_mem *mem = &j->e->mem;
    const rsw_header *h = j->h;
    enc_worker *w = &j->e->workers[worker];
    tile_scratch *scr = &w->scr;
    tile_state ts;
    tile_state_bind(&ts, h, t, 0, w->coef.p, w->resid.p);
    size_t area = (size_t)ts.w * ts.h;
    int32_t *planes = mem_reuse_get(mem, &scr->buf[TS_PLANES], area * h->nplanes * sizeof *planes);
    int32_t *row = mem_reuse_get(mem, &scr->buf[TS_SAMPLES], (size_t)ts.w * h->channels * sizeof *row);
    if (!planes || !row) return SRSW_ENOMEM;
    tile_samples(j, &ts, planes, row);
    tile_quant tq = {(int)h->coords, h->rho, j->theta64, 1, TF_VMAX};
    int rc = SRSW_OK;
    double t0 = clock_seconds();
    for (uint32_t p = 0; p < h->nplanes && !rc; p++)
        rc = tile_forward(&w->tc, planes + p * area, &h->steps[p], &tq, &ts.plane[p], scr);
    double t1 = clock_seconds();
    for (uint32_t s = 0; s <= h->levels && !rc; s++) rc = code_segment(j, &ts, t, s, mem);
    ts.segs_done = h->levels + 1;
    double t2 = clock_seconds();
    w->t_transform += t1 - t0;
    w->t_entropy += t2 - t1;
    if (!rc && (h->flags & RSW_FLAG_RESIDUAL)) {
        rc = tile_bounded(j, &ts, t, w);
        w->t_bound += clock_seconds() - t2;
    }
    return rc;
}

/* Every worker's big buffers for the largest tile, before any job runs. */
static int workers_ready(srsw_encoder *e) {
    const rsw_header *h = &e->h;
    uint32_t ws[2], hs[2];
    header_tile_shapes(h, ws, hs);
    uint64_t coef = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) {
            uint64_t c = tile_state_coef_need(h, ws[a], hs[b], 0) * sizeof(int32_t);
            if (c > coef) coef = c;
        }
    uint64_t resid = tile_state_resid_need(h, ws[0], hs[0]) * sizeof(int32_t);
    if (coef > SIZE_MAX || resid > SIZE_MAX) return SRSW_ELIMIT;
    for (int i = 0; i < e->nw; i++) {
        if (!mem_reuse_get(&e->mem, &e->workers[i].coef, (size_t)coef)) return SRSW_ENOMEM;
        if (resid && !mem_reuse_get(&e->mem, &e->workers[i].resid, (size_t)resid)) return SRSW_ENOMEM;
    }
    return SRSW_OK;
}

/* Tile t's detail in img (rows from img_y0 on): the sum of |a - b| over
 * horizontal neighbours of every 16th row.  A tile's coding time goes
 * with its bits, its bits with its detail (on the 16 tiles of the bench's
 * 16.8 MP image the correlation of this sum with the measured times of a
 * one-thread encode was 0.79); 1/16 of a pass over the samples. */
SRSW_NO_COVERAGE
static uint64_t tile_detail(const rsw_header *h, const srsw_image *img, uint32_t img_y0, uint32_t t) {
    uint32_t tx = t % h->tiles_x, ty = t / h->tiles_x, C = h->channels;
    uint32_t x0 = tx * h->tile_size, x1 = x0 + h->tile_size < h->width ? x0 + h->tile_size : h->width;
    uint32_t y0 = ty * h->tile_size, y1 = y0 + h->tile_size < h->height ? y0 + h->tile_size : h->height;
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    size_t i0 = (size_t)x0 * C, i1 = (size_t)x1 * C;
    uint64_t sum = 0;
    for (uint32_t y = y0; y < y1; y += 16) {
        const uint8_t *row = (const uint8_t *)img->pixels + (size_t)(y - img_y0) * stride;
        if (img->bit_depth > 8) {
            for (size_t i = i0 + C; i < i1; i++) {
                uint16_t a, b;
                memcpy(&a, row + 2 * i, 2); memcpy(&b, row + 2 * (i - C), 2);
                sum += a > b ? a - b : b - a;
            }
        } else {
            for (size_t i = i0 + C; i < i1; i++) sum += row[i] > row[i - C] ? row[i] - row[i - C] : row[i - C] - row[i];
        }
    }
    return sum;
}

/* Tiles first .. first + count - 1 of img, dearest first, into order
 * (tiles_dearest_first); NULL without threads (one worker takes them in
 * any order as fast). */
static const uint32_t *tiles_ordered(srsw_encoder *e, const srsw_image *img, uint32_t img_y0, uint32_t first,
                                     uint32_t count, uint32_t *order) {
    if (!e->costs || !order) return NULL;
    for (uint32_t k = 0; k < count; k++) e->costs[k] = (tile_cost){tile_detail(&e->h, img, img_y0, first + k), first + k};
    tiles_dearest_first(e->costs, count, order);
    return order;
}

/* Code `count` tiles (tiles[k], or first + k) of rows held by img from
 * image row img_y0 on, with the steps of h, into segs. */
static int run_tiles(srsw_encoder *e, const rsw_header *h, obuf *segs, const uint32_t *tiles, uint32_t first,
                     uint32_t count, const srsw_image *img, uint32_t img_y0, int final) {
    enc_job j = {e, h, img, img_y0, segs, tiles, first, final, THETA64, LAMBDA};
    int nw = (uint32_t)e->nw < count ? e->nw : (int)count;
    return srsw_pool_run(e->pool, nw, count, encode_tile, &j);
}

/* The oldest tile row started on the pool, done: its strip is the spare
 * (there is none while two buffers are busy).  Its result. */
static int pending_finish(srsw_encoder *e) {
    if (!e->busy_n) return SRSW_OK;
    int rc = srsw_pool_finish(e->pool);
    srsw_image *b = &e->busy[e->busy_first % SRSW_POOL_JOBS];
    e->strip_spare = b->pixels;
    b->pixels = NULL;
    e->busy_first++;
    e->busy_n--;
    return rc;
}

/* Tile row ty of the strip: on the pool's threads while the caller fills
 * the spare strip, when there is one (or the strip of the row before,
 * once that row is done: the two rows overlap meanwhile); else here. */
static int strip_code(srsw_encoder *e, uint32_t ty) {
    const rsw_header *h = &e->h;
    if (!e->strip_spare && !e->busy_n)
        return run_tiles(e, h, e->segs, NULL, ty * h->tiles_x, h->tiles_x, &e->strip, e->strip_y0, 1);
    uint32_t k = (e->busy_first + e->busy_n) % SRSW_POOL_JOBS;
    e->busy[k] = e->strip;
    const uint32_t *order = tiles_ordered(e, &e->strip, e->strip_y0, ty * h->tiles_x, h->tiles_x,
                                          e->order ? e->order + (size_t)k * h->tiles_x : NULL);
    e->pending[k] = (enc_job){e, h, &e->busy[k], e->strip_y0, e->segs, order, ty * h->tiles_x, 1, THETA64, LAMBDA};
    int nw = (uint32_t)e->nw < h->tiles_x ? e->nw : (int)h->tiles_x;
    if (!srsw_pool_start(e->pool, nw > 1 ? nw : 2, h->tiles_x, encode_tile, &e->pending[k])) {
        e->busy[k].pixels = NULL;
        return srsw_parallel_for(1, h->tiles_x, encode_tile, &e->pending[k]);
    }
    e->busy_n++;
    int rc = e->strip_spare ? SRSW_OK : pending_finish(e);
    e->strip.pixels = e->strip_spare;
    e->strip_spare = NULL;
    return rc;
}

/* ---- set-up ------------------------------------------------------------------- */

/* The header of an image of this shape with these options (no steps yet). */
static int header_for(rsw_header *h, uint32_t width, uint32_t height, uint32_t channels, uint32_t bit_depth,
                      const srsw_encode_options *opt) {
    memset(h, 0, sizeof *h);
    h->version = SRSW_FORMAT_VERSION;
    h->width = width; h->height = height;
    h->channels = channels; h->bit_depth = bit_depth;
    h->colour = channels >= 3 ? 1 : 0;
    h->filter = opt->filter ? (uint32_t)opt->filter : RSW_FILTER_CUBIC_BSPLINE;
    h->coords = (uint32_t)opt->coords;
    h->tile_size = opt->tile_size ? (uint32_t)opt->tile_size : DEFAULT_TILE;
    uint32_t tw = h->width < h->tile_size ? h->width : h->tile_size;
    uint32_t th = h->height < h->tile_size ? h->height : h->tile_size;
    /* Levels where no direction of the nominal tile splits would be empty:
     * a request for more is clamped to the useful number. */
    h->levels = useful_levels((int)h->filter, tw, th, opt->levels ? (uint32_t)opt->levels : DEFAULT_MAX_LEVELS);
    h->quality = opt->max_error >= 0 ? 0 : (uint32_t)opt->quality;
    h->rho = RHO64;
    h->max_error = opt->max_error;
    h->flags = opt->max_error >= 0 ? RSW_FLAG_RESIDUAL : 0;
    h->nbounds = opt->max_error >= 0 ? h->levels + 2 : 0;
    int rc = header_finish(h);
    return rc == SRSW_ECORRUPT ? SRSW_EINVAL : rc;
}

/* The file's header with the steps of pixel-domain step delta into *out. */
static int steps_on(srsw_encoder *e, const rsw_header *base, double delta, rsw_header *out) {
    *out = *base;
    /* Quality steps are in 8-bit units and follow the depth; a bound's
     * base step is in sample units already. */
    const srsw_encode_options *o = &e->opt;
    double depth_scale = o->max_error >= 0 ? 1.0 : ldexp(1.0, (int)out->bit_depth - 8);
    return make_steps(out, &e->workers[0].tc, delta * depth_scale, chroma_factor(o->quality, o->max_error >= 0));
}

static int header_with_step(srsw_encoder *e, double delta, rsw_header *out) {
    return steps_on(e, &e->h, delta, out);
}

static void segs_release(obuf *segs, size_t n) {
    for (size_t i = 0; segs && i < n; i++) obuf_release(&segs[i]);
}

static size_t seg_slots(const rsw_header *h) { return (size_t)h->nsegments * h->tiles_x * h->tiles_y; }

/* Base step of a bounded file: the residual against the base is coded
 * with step 2D + 1, so the base only needs to be good enough that the
 * residual is cheap.  The encoder tries a few and keeps the smallest file
 * (measured on the corpus: 6 suits D = 0, 1.2 (2D + 1) photos at D >= 1,
 * up to 4x that for graphics and depth maps). */
static const double bounded_mul[] = {1.0, 2.0, 4.0, 16777216.0};
#define BOUNDED_TRIALS (int)(sizeof bounded_mul / sizeof bounded_mul[0])
static double bounded_step(int32_t D, int k) {
    return (D == 0 ? 1.5 * 2.0 : 1.2 * (2.0 * D + 1.0)) * bounded_mul[k];
}

/* The base step's trials code a sample of the tiles the encoder can read:
 * all of them up to TRIAL_TILES, else TRIAL_TILES spread evenly (the
 * steps are compared on the same tiles, so only their order matters).
 * With the whole image (srsw_encode) that is every tile; with rows by
 * strips, the tiles of the first tile row.  Of a sampled tile larger than
 * TRIAL_TILE a trial codes only the TRIAL_TILE square at its centre, on a
 * grid of such tiles (when the file's tile size is a multiple): a 1024
 * tile costs a sixteenth, and the order of the steps is the same on the
 * corpus (it is a choice between a base that carries the image and one
 * that leaves it to the residual). */
#define TRIAL_TILES 8
#define TRIAL_TILE 256u

static uint32_t trial_sample(uint32_t avail, uint32_t sample[TRIAL_TILES]) {
    uint32_t n = avail < TRIAL_TILES ? avail : TRIAL_TILES;
    for (uint32_t i = 0; i < n; i++)
        sample[i] = avail <= TRIAL_TILES ? i : (uint32_t)(((2 * (uint64_t)i + 1) * avail) / (2 * TRIAL_TILES));
    return n;
}

/* The trials' tile grid: the file's header on TRIAL_TILE tiles, or the
 * file's own when its tiles are not larger multiples of it, or hold no
 * more than four such squares (a 600 x 400 photo: its centre square is a
 * quarter of it, too little to choose by when two steps come close). */
static int trial_grid(const srsw_encoder *e, rsw_header *grid) {
    uint64_t tw = e->h.width < e->h.tile_size ? e->h.width : e->h.tile_size;
    uint64_t th = e->h.height < e->h.tile_size ? e->h.height : e->h.tile_size;
    if (e->h.tile_size <= TRIAL_TILE || e->h.tile_size % TRIAL_TILE || tw * th <= 4 * TRIAL_TILE * TRIAL_TILE) {
        *grid = e->h;
        return SRSW_OK;
    }
    srsw_encode_options o = e->opt;
    o.tile_size = (int)TRIAL_TILE;
    return header_for(grid, e->h.width, e->h.height, e->h.channels, e->h.bit_depth, &o);
}

/* The tile of `grid` at the centre of the file's tile t (inside it: the
 * grids nest). */
static uint32_t trial_tile(const rsw_header *h, const rsw_header *grid, uint32_t t) {
    uint32_t x0 = t % h->tiles_x * h->tile_size, y0 = t / h->tiles_x * h->tile_size;
    uint32_t w = h->width - x0 < h->tile_size ? h->width - x0 : h->tile_size;
    uint32_t ht = h->height - y0 < h->tile_size ? h->height - y0 : h->tile_size;
    return (y0 + ht / 2) / grid->tile_size * grid->tiles_x + (x0 + w / 2) / grid->tile_size;
}

/* Bytes of the trial tiles (indices in `grid`) coded at the base step of
 * trial k. */
static int trial_bytes(srsw_encoder *e, const rsw_header *grid, int k, const uint32_t *tiles, uint32_t count,
                       const srsw_image *img, uint32_t img_y0, size_t *bytes) {
    rsw_header h;
    int rc = steps_on(e, grid, bounded_step(e->opt.max_error, k), &h);
    size_t n = rc ? 0 : seg_slots(&h);
    obuf *segs = rc ? NULL : mem_alloc_array(&e->mem, n, sizeof *segs);
    if (!rc && !segs) rc = SRSW_ENOMEM;
    for (size_t i = 0; segs && i < n; i++) obuf_init(&segs[i], enc_hooks(e));
    if (!rc) rc = run_tiles(e, &h, segs, tiles, 0, count, img, img_y0, 0);
    *bytes = 0;
    for (size_t i = 0; !rc && i < n; i++) *bytes += segs[i].len;
    segs_release(segs, n);
    mem_free(&e->mem, segs);
    return rc;
}

/* The file's steps: from the quality, or for a bounded file the base step
 * whose trials gave the fewest bytes (the fast effort takes the first, the
 * one that wins most often).  An allocation failure in a trial fails the
 * encode: it would give a worse file, not an error. */
static int choose_steps(srsw_encoder *e, const uint32_t *tiles, uint32_t count, const srsw_image *img,
                        uint32_t img_y0) {
    double delta = quality_step(e->opt.quality);
    if (e->opt.max_error >= 0) {
        int best = 0;
        size_t best_len = SIZE_MAX;
        rsw_header grid;
        uint32_t on_grid[TRIAL_TILES];
        int rc = e->opt.effort == SRSW_EFFORT_FAST ? SRSW_OK : trial_grid(e, &grid);
        if (rc) return rc;
        for (uint32_t i = 0; i < count && e->opt.effort != SRSW_EFFORT_FAST; i++) on_grid[i] = trial_tile(&e->h, &grid, tiles[i]);
        for (int k = 0; k < BOUNDED_TRIALS && e->opt.effort != SRSW_EFFORT_FAST; k++) {
            size_t bytes;
            rc = trial_bytes(e, &grid, k, on_grid, count, img, img_y0, &bytes);
            if (rc) return rc;
            if (bytes < best_len) { best_len = bytes; best = k; }
        }
        delta = bounded_step(e->opt.max_error, best);
    }
    rsw_header h;
    int rc = header_with_step(e, delta, &h);
    if (rc) return rc;
    e->h = h;
    e->steps_ready = 1;
    return SRSW_OK;
}

static void encoder_free(srsw_encoder *e) {
    srsw_mem *m = &e->mem;
    while (e->busy_n) pending_finish(e);   /* its threads use what is freed below */
    srsw_pool_destroy(e->pool);
    mem_free(m, e->costs);
    mem_free(m, e->order);
    segs_release(e->segs, seg_slots(&e->h));
    mem_free(m, e->segs);
    mem_free(m, e->tile_bounds);
    for (int i = 0; i < e->nw; i++) {
        enc_worker *w = &e->workers[i];
        mem_reuse_free(m, &w->coef); mem_reuse_free(m, &w->resid); mem_reuse_free(m, &w->rec);
        mem_reuse_free(m, &w->pred);
        tf_cache_free(&w->tc); tile_scratch_free(&w->scr);
    }
    for (size_t i = 0; i < e->nmeta; i++) mem_free(m, (void *)(uintptr_t)e->meta[i].data);
    mem_free(m, e->meta);
    if (!e->whole) { mem_free(m, e->strip.pixels); mem_free(m, e->strip_spare); }
}

void srsw_encoder_destroy(srsw_encoder *e) {
    if (!e) return;
    encoder_free(e);
    srsw_mem m = e->mem;
    mem_free(&m, e);
}

/* An encoder of width x height; with `whole`, the rows are read from it in
 * place (no strip buffer). */
static int encoder_open(uint32_t width, uint32_t height, uint32_t channels, uint32_t bit_depth,
                        const srsw_encode_options *opt_in, const srsw_allocator *alloc, const srsw_image *whole,
                        srsw_encoder **out) {
    if (!out) return SRSW_EINVAL;
    *out = NULL;
    srsw_encode_options opt;
    if (opt_in) opt = *opt_in; else srsw_encode_options_default(&opt);
    if (!mem_hooks_valid(alloc)) return SRSW_EINVAL;
    if (width < 1 || height < 1 || width > SRSW_MAX_DIMENSION || height > SRSW_MAX_DIMENSION) return SRSW_EINVAL;
    size_t row_bytes = srsw_image_row_bytes(width, channels, bit_depth);
    int rc = row_bytes ? check_options(&opt) : SRSW_EINVAL;
    rsw_header h;
    if (!rc) rc = header_for(&h, width, height, channels, bit_depth, &opt);
    if (rc) return rc;
    srsw_mem m;
    mem_init(&m, alloc, 0);
    srsw_encoder *e = mem_alloc(&m, sizeof *e);
    if (!e) return SRSW_ENOMEM;
    e->mem = m;
    e->opt = opt;
    e->h = h;
    e->whole = whole;
    e->t0 = clock_seconds();
    uint32_t nt = h.tiles_x * h.tiles_y;
    e->nw = srsw_worker_count(opt.threads, whole ? nt : h.tiles_x);
    for (int i = 0; i < e->nw; i++) {
        tf_cache_init(&e->workers[i].tc, &e->mem);
        tile_scratch_init(&e->workers[i].scr, &e->mem);
        e->workers[i].scr.dsp = srsw_dsp_get(opt.cpu);
    }
    bc_cost_table(e->cost);
    e->segs = mem_alloc_array(&e->mem, seg_slots(&h), sizeof *e->segs);
    if (!e->segs) rc = SRSW_ENOMEM;
    for (size_t i = 0; !rc && i < seg_slots(&h); i++) obuf_init(&e->segs[i], enc_hooks(e));
    if (!rc && (h.flags & RSW_FLAG_RESIDUAL)) {
        e->tile_bounds = mem_alloc_array(&e->mem, nt, sizeof *e->tile_bounds);
        if (!e->tile_bounds) rc = SRSW_ENOMEM;
    }
    if (!rc && !whole) {
        e->strip = (srsw_image){width, height < h.tile_size ? height : h.tile_size, channels, bit_depth, row_bytes, NULL};
        size_t bytes;
        if (!size_mul(row_bytes, e->strip.height, &bytes)) rc = SRSW_ELIMIT;
        else if (!(e->strip.pixels = mem_alloc_scratch(&e->mem, bytes))) rc = SRSW_ENOMEM;
        /* the second strip is optional: without it, rows wait for the coding */
        if (!rc && e->nw > 1 && h.tiles_y > 1) e->strip_spare = mem_alloc_scratch(&e->mem, bytes);
    }
    if (!rc) rc = srsw_pool_create(&e->pool, e->nw, 1, &e->mem);
    if (!rc && srsw_pool_size(e->pool) > 1) {
        uint32_t n = whole ? nt : h.tiles_x;   /* tiles of the largest job */
        e->costs = mem_alloc_array(&e->mem, n, sizeof *e->costs);
        e->order = mem_alloc_array(&e->mem, (size_t)n * SRSW_POOL_JOBS, sizeof *e->order);
        if (!e->costs || !e->order) rc = SRSW_ENOMEM;
    }
    if (!rc) rc = workers_ready(e);
    /* lossy files know their steps now; bounded ones after their trials */
    if (!rc && opt.max_error < 0) rc = choose_steps(e, NULL, 0, NULL, 0);
    if (rc) { srsw_encoder_destroy(e); return rc; }
    *out = e;
    return SRSW_OK;
}

int srsw_encoder_create(uint32_t width, uint32_t height, uint32_t channels, uint32_t bit_depth,
                        const srsw_encode_options *opt, const srsw_allocator *alloc, srsw_encoder **out) {
    return encoder_open(width, height, channels, bit_depth, opt, alloc, NULL, out);
}

int srsw_encoder_add_metadata(srsw_encoder *e, const srsw_metadata *m) {
    if (!e || !m || (!m->data && m->size)) return SRSW_EINVAL;
    if (e->err) return e->err;
    srsw_metadata *nm = mem_alloc_array(&e->mem, e->nmeta + 1, sizeof *nm);
    uint8_t *data = nm ? mem_alloc_scratch(&e->mem, m->size ? m->size : 1) : NULL;
    if (!data) { mem_free(&e->mem, nm); return e->err = SRSW_ENOMEM; }
    if (m->size) memcpy(data, m->data, m->size);
    if (e->nmeta) memcpy(nm, e->meta, e->nmeta * sizeof *nm);
    nm[e->nmeta] = *m;
    nm[e->nmeta].name[sizeof nm->name - 1] = 0;
    nm[e->nmeta].data = data;
    mem_free(&e->mem, e->meta);
    e->meta = nm;
    e->nmeta++;
    return SRSW_OK;
}

/* ---- rows in ------------------------------------------------------------------ */

/* The strip is complete: choose the steps if the trials were waiting for
 * its tiles, then code its tile row. */
static int strip_done(srsw_encoder *e) {
    const rsw_header *h = &e->h;
    uint32_t ty = e->strip_y0 / h->tile_size;
    int rc = SRSW_OK;
    if (!e->steps_ready) {
        uint32_t sample[TRIAL_TILES];
        rc = choose_steps(e, sample, trial_sample(h->tiles_x, sample), &e->strip, e->strip_y0);
    }
    if (!rc) rc = strip_code(e, ty);
    e->strip_y0 += e->strip_fill;
    e->strip_fill = 0;
    return rc;
}

/* Rows of the strip still to come. */
static uint32_t strip_room(const srsw_encoder *e) {
    uint32_t want = e->h.height - e->strip_y0 < e->h.tile_size ? e->h.height - e->strip_y0 : e->h.tile_size;
    return want - e->strip_fill;
}

int srsw_encoder_push_rows(srsw_encoder *e, const void *pixels, size_t stride, uint32_t rows) {
    if (!e || (!pixels && rows)) return SRSW_EINVAL;
    if (e->err) return e->err;
    if (e->whole || rows > e->h.height - e->rows_in) return SRSW_EINVAL;
    size_t rb = e->strip.stride;
    if (stride == 0) stride = rb;
    if (stride < rb) return SRSW_EINVAL;
    int rc = check_rows(pixels, stride, rows, (size_t)e->h.width * e->h.channels, e->h.bit_depth);
    const uint8_t *src = pixels;
    while (!rc && rows > 0) {
        uint32_t k = rows < strip_room(e) ? rows : strip_room(e);
        uint8_t *dst = (uint8_t *)e->strip.pixels + (size_t)e->strip_fill * rb;
        for (uint32_t y = 0; y < k; y++) memcpy(dst + (size_t)y * rb, src + (size_t)y * stride, rb);
        src += (size_t)k * stride;
        rows -= k;
        e->strip_fill += k;
        e->rows_in += k;
        if (strip_room(e) == 0) rc = strip_done(e);
    }
    return rc ? (e->err = rc) : SRSW_OK;
}

/* ---- the file out ----------------------------------------------------------------- */

/* Output through write(), in pieces gathered up to SINK_PIECE bytes. */
#define SINK_PIECE 65536
typedef struct sink {
    srsw_write_fn write;
    void *user;
    uint8_t buf[SINK_PIECE];
    size_t fill;
    int rc;
} sink;

static void sink_flush(sink *k) {
    if (!k->rc && k->fill && k->write(k->user, k->buf, k->fill)) k->rc = SRSW_EIO;
    k->fill = 0;
}

static void sink_put(sink *k, const uint8_t *p, size_t n) {
    if (k->rc || n == 0) return;
    if (n > SINK_PIECE - k->fill) sink_flush(k);
    if (n >= SINK_PIECE) {
        if (!k->rc && k->write(k->user, p, n)) k->rc = SRSW_EIO;
        return;
    }
    memcpy(k->buf + k->fill, p, n);
    k->fill += n;
}

/* A chunk whose payload is given piece by piece: sink_chunk_begin, pieces
 * through sink_chunk_data, sink_chunk_end (the CRC covers type + data). */
static uint32_t sink_chunk_begin(sink *k, const char type[4], size_t n) {
    uint8_t hdr[8];
    wr32(hdr, (uint32_t)n);
    memcpy(hdr + 4, type, 4);
    sink_put(k, hdr, 8);
    return srsw_crc32(0, hdr + 4, 4);
}
static void sink_chunk_data(sink *k, uint32_t *crc, const uint8_t *p, size_t n) {
    *crc = srsw_crc32(*crc, p, n);
    sink_put(k, p, n);
}
static void sink_chunk_end(sink *k, uint32_t crc) {
    uint8_t b[4];
    wr32(b, crc);
    sink_put(k, b, 4);
}

/* CRC-32 over the CRC of every tile segment in file order: the stream id
 * that binds the LEVL chunks to this header. */
static uint32_t stream_id(const rsw_header *h, const obuf *segs) {
    size_t n = seg_slots(h);
    uint32_t c = 0;
    for (size_t i = 0; i < n; i++) {
        uint8_t b[4];
        wr32(b, srsw_crc32(0, segs[i].p, segs[i].len));
        c = srsw_crc32(c, b, 4);
    }
    return c;
}

/* Signature, HEAD and the metadata chunks, into a buffer. */
static int file_start(const srsw_encoder *e, srsw_mem *mem, obuf *out) {
    obuf_put(out, rsw_signature, RSW_SIG_LEN);
    uint8_t head[HEADER_MAX_BYTES];
    header_write(&e->h, head);
    int rc = obuf_chunk(out, "HEAD", head, header_size(&e->h));
    for (size_t i = 0; i < e->nmeta && !rc; i++) rc = meta_chunk_write(out, &e->meta[i], mem);
    return rc ? rc : out->failed ? SRSW_ENOMEM : SRSW_OK;
}

/* Payload bytes of the LEVL chunk of segment s. */
static uint64_t levl_size(const rsw_header *h, const obuf *segs, uint32_t s) {
    uint32_t nt = h->tiles_x * h->tiles_y;
    uint64_t total = levl_header_size(h) + 8 * (uint64_t)nt;
    for (uint32_t t = 0; t < nt; t++) total += segs[(size_t)s * nt + t].len;
    return total;
}

/* The LEVL chunk of segment s, from the tiles' segments as they are. */
static void levl_write(sink *k, const rsw_header *h, const obuf *segs, uint32_t s) {
    uint32_t nt = h->tiles_x * h->tiles_y;
    const obuf *sg = segs + (size_t)s * nt;
    uint32_t crc = sink_chunk_begin(k, "LEVL", (size_t)levl_size(h, segs, s));
    uint8_t hdr[8];
    levl_header_write(h, s, hdr);
    sink_chunk_data(k, &crc, hdr, levl_header_size(h));
    for (uint32_t t = 0; t < nt; t++) {
        uint8_t entry[8];
        wr32(entry, (uint32_t)sg[t].len);
        wr32(entry + 4, srsw_crc32(0, sg[t].p, sg[t].len));
        sink_chunk_data(k, &crc, entry, 8);
    }
    for (uint32_t t = 0; t < nt; t++) sink_chunk_data(k, &crc, sg[t].p, sg[t].len);
    sink_chunk_end(k, crc);
}

/* Every tile is coded: the bounds, then the whole file to k (nothing is
 * written when something is wrong). */
static int write_file(srsw_encoder *e, sink *k, uint64_t *bytes) {
    rsw_header *h = &e->h;
    uint32_t nt = h->tiles_x * h->tiles_y;
    for (uint32_t b = 0; b < h->nbounds; b++) {
        int32_t m = 0;
        for (uint32_t t = 0; t < nt; t++) if (e->tile_bounds[t][b] > m) m = e->tile_bounds[t][b];
        h->bounds[b] = m;
    }
    if (h->nbounds && h->bounds[h->nsegments - 1] > h->max_error) return SRSW_EBOUND;
    for (uint32_t s = 0; s < h->nsegments; s++)
        if (levl_size(h, e->segs, s) > RSW_MAX_CHUNK) return SRSW_ELIMIT;
    h->stream_id = stream_id(h, e->segs);
    obuf start;
    obuf_init(&start, enc_hooks(e));
    int rc = file_start(e, &e->mem, &start);
    if (!rc) {
        *bytes = start.len + 12;   /* ... + IEND */
        for (uint32_t s = 0; s < h->nsegments; s++) *bytes += 12 + levl_size(h, e->segs, s);
        if (e->out_buf && (*bytes > SIZE_MAX || obuf_reserve(e->out_buf, (size_t)*bytes))) rc = SRSW_ENOMEM;
    }
    if (!rc) {
        sink_put(k, start.p, start.len);
        for (uint32_t s = 0; s < h->nsegments; s++) levl_write(k, h, e->segs, s);
        sink_chunk_end(k, sink_chunk_begin(k, "IEND", 0));
        sink_flush(k);
        rc = k->rc;
    }
    obuf_release(&start);
    return rc;
}

int srsw_encoder_finish(srsw_encoder *e, srsw_write_fn write, void *user, srsw_encode_stats *stats) {
    if (!e || !write) return SRSW_EINVAL;
    if (e->err) return e->err;
    if (e->rows_in != e->h.height) return e->err = SRSW_EINVAL;   /* rows missing */
    int prc = SRSW_OK;
    while (e->busy_n) {
        int r = pending_finish(e);
        if (!prc) prc = r;
    }
    if (prc) return e->err = prc;
    sink *k = mem_alloc_scratch(&e->mem, sizeof *k);
    if (!k) return e->err = SRSW_ENOMEM;
    k->write = write; k->user = user; k->fill = 0; k->rc = SRSW_OK;
    uint64_t bytes = 0;
    int rc = write_file(e, k, &bytes);
    mem_free(&e->mem, k);
    if (rc) return e->err = rc;
    if (stats) {
        memset(stats, 0, sizeof *stats);
        stats->seconds = clock_seconds() - e->t0;
        for (int i = 0; i < e->nw; i++) {
            stats->transform_seconds += e->workers[i].t_transform;
            stats->entropy_seconds += e->workers[i].t_entropy;
            stats->bound_seconds += e->workers[i].t_bound;
        }
        stats->bytes = (size_t)bytes;
        stats->certified_bound = e->h.nbounds ? e->h.bounds[e->h.nsegments - 1] : -1;
    }
    e->err = SRSW_EINVAL;   /* finished: no more rows, no second file */
    return SRSW_OK;
}

/* ---- one call ---------------------------------------------------------------------- */

int srsw_encode_rows(uint32_t width, uint32_t height, uint32_t channels, uint32_t bit_depth,
                     srsw_read_rows_fn read, void *read_user, const srsw_encode_options *opt,
                     const srsw_metadata *meta, size_t meta_count, const srsw_allocator *alloc,
                     srsw_write_fn write, void *write_user, srsw_encode_stats *stats) {
    if (!read || !write || (meta_count && !meta)) return SRSW_EINVAL;
    srsw_encoder *e;
    int rc = srsw_encoder_create(width, height, channels, bit_depth, opt, alloc, &e);
    for (size_t i = 0; i < meta_count && !rc; i++) rc = srsw_encoder_add_metadata(e, &meta[i]);
    /* the rows are read straight into the encoder's strip */
    while (!rc && e->rows_in < height) {
        uint32_t k = strip_room(e);
        uint8_t *dst = (uint8_t *)e->strip.pixels + (size_t)e->strip_fill * e->strip.stride;
        if (read(read_user, e->rows_in, k, dst, e->strip.stride)) { rc = SRSW_EIO; break; }
        rc = check_rows(dst, e->strip.stride, k, (size_t)width * channels, bit_depth);
        e->strip_fill += k;
        e->rows_in += k;
        if (!rc) rc = strip_done(e);
    }
    if (!rc) rc = srsw_encoder_finish(e, write, write_user, stats);
    srsw_encoder_destroy(e);
    return rc;
}

/* The caller's image in place: the trials sample tiles over all of it, and
 * all its tiles are coded in one pass. */
static int encode_image(const srsw_image *img, const srsw_encode_options *opt, const srsw_metadata *meta,
                        size_t meta_count, const srsw_allocator *alloc, srsw_write_fn write, void *user,
                        obuf *out_buf, srsw_encode_stats *stats) {
    int rc = check_image(img);
    if (!rc && meta_count && !meta) rc = SRSW_EINVAL;
    size_t stride = rc ? 0 : img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    if (!rc) rc = check_rows(img->pixels, stride, img->height, (size_t)img->width * img->channels, img->bit_depth);
    srsw_encoder *e = NULL;
    if (!rc) rc = encoder_open(img->width, img->height, img->channels, img->bit_depth, opt, alloc, img, &e);
    if (!rc) e->out_buf = out_buf;
    for (size_t i = 0; i < meta_count && !rc; i++) rc = srsw_encoder_add_metadata(e, &meta[i]);
    if (!rc && !e->steps_ready) {
        uint32_t sample[TRIAL_TILES];
        rc = choose_steps(e, sample, trial_sample(e->h.tiles_x * e->h.tiles_y, sample), img, 0);
    }
    uint32_t nt = e ? e->h.tiles_x * e->h.tiles_y : 0;
    if (!rc) rc = run_tiles(e, &e->h, e->segs, tiles_ordered(e, img, 0, 0, nt, e->order), 0, nt, img, 0, 1);
    if (!rc) { e->rows_in = img->height; rc = srsw_encoder_finish(e, write, user, stats); }
    srsw_encoder_destroy(e);
    return rc;
}

/* srsw_encode's output: one buffer from the caller's allocator. */
static int obuf_write(void *user, const uint8_t *data, size_t size) { return obuf_put(user, data, size); }

int srsw_encode(const srsw_image *img, const srsw_encode_options *opt, const srsw_metadata *meta,
                size_t meta_count, const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                srsw_encode_stats *stats) {
    if (!out || !out_size) return SRSW_EINVAL;
    *out = NULL; *out_size = 0;
    if (!mem_hooks_valid(alloc)) return SRSW_EINVAL;
    obuf o;
    obuf_init(&o, alloc);
    int rc = encode_image(img, opt, meta, meta_count, alloc, obuf_write, &o, &o, stats);
    if (rc == SRSW_EIO) rc = SRSW_ENOMEM;   /* the only way obuf_write fails */
    if (rc) { obuf_release(&o); return rc; }
    *out = o.p; *out_size = o.len;
    return SRSW_OK;
}

int srsw_encode_write(const srsw_image *img, const srsw_encode_options *opt, const srsw_metadata *meta,
                      size_t meta_count, const srsw_allocator *alloc, srsw_write_fn write, void *user,
                      srsw_encode_stats *stats) {
    if (!write) return SRSW_EINVAL;
    return encode_image(img, opt, meta, meta_count, alloc, write, user, NULL, stats);
}
