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
static int check_samples(const srsw_image *img) {
    if (img->bit_depth == 8 || img->bit_depth == 16) return SRSW_OK;
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    size_t n = (size_t)img->width * img->channels;
    uint32_t maxv = (1u << img->bit_depth) - 1, over = 0;
    for (uint32_t y = 0; y < img->height; y++) {
        const uint8_t *row = (const uint8_t *)img->pixels + (size_t)y * stride;
        if (img->bit_depth > 8)
            for (size_t i = 0; i < n; i++) { uint16_t u; memcpy(&u, row + 2 * i, 2); over |= u > maxv; }
        else
            for (size_t i = 0; i < n; i++) over |= row[i] > maxv;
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
    for (int i = 0; i < 8; i++) if (o->reserved[i]) return SRSW_EINVAL;
    return SRSW_OK;
}

static inline int32_t sample_at(const srsw_image *img, uint32_t x, uint32_t y, uint32_t c) {
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    const uint8_t *row = (const uint8_t *)img->pixels + (size_t)y * stride;
    size_t i = (size_t)x * img->channels + c;
    int32_t maxv = (int32_t)((1u << img->bit_depth) - 1);
    int32_t v;
    if (img->bit_depth > 8) { uint16_t u; memcpy(&u, row + 2 * i, 2); v = u; } /* any alignment */
    else v = row[i];
    return v > maxv ? maxv : v;  /* never clips: check_samples refused such images */
}

/* Automatic number of levels: split while a direction of the nominal tile
 * is still long enough, at most DEFAULT_MAX_LEVELS. */
static uint32_t useful_levels(uint32_t tw, uint32_t th, uint32_t cap) {
    uint32_t l = 0;
    while (l < cap && (tf_splits(tile_axis_len(tw, l)) || tf_splits(tile_axis_len(th, l)))) l++;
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
        int rc = tile_synthesis_norm(tc, l, 0, (int)h->coords, &nc[l]);
        if (!rc) rc = tile_synthesis_norm(tc, l, 1, (int)h->coords, &no[l]);
        if (!rc) rc = tile_synthesis_norm(tc, l, 2, (int)h->coords, &nd[l]);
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

typedef struct enc_job {
    const rsw_header *h;
    const srsw_image *img;
    obuf *segs;             /* [s * ntiles + t] */
    tf_cache *tcs;          /* one per worker */
    tile_scratch *scrs;     /* one per worker */
    mem_reuse coef[SRSW_MAX_THREADS], resid[SRSW_MAX_THREADS], rec[SRSW_MAX_THREADS];  /* per worker */
    srsw_mem *mem;          /* shared by the workers */
    int with_bounds;        /* measure the bound after every segment */
    const uint32_t *only;   /* the tiles to code (job k: tile only[k]), NULL: all */
    int32_t (*tile_bounds)[MAX_LEVELS + 2];  /* per tile, per segment count */
    int theta64;
    double lambda;
    float cost[BC_COST_TAB];   /* bits per decision, for the rate-distortion choices */
} enc_job;

/* Row y, channel-interleaved, of the image as int32 samples. */
SRSW_NO_COVERAGE
static void image_row(const srsw_image *img, uint32_t y, uint32_t x0, uint32_t w, int32_t *out) {
    size_t stride = img->stride ? img->stride : srsw_image_row_bytes(img->width, img->channels, img->bit_depth);
    const uint8_t *row = (const uint8_t *)img->pixels + (size_t)y * stride;
    size_t n = (size_t)w * img->channels, i0 = (size_t)x0 * img->channels;
    if (img->bit_depth > 8) {
        for (size_t i = 0; i < n; i++) { uint16_t u; memcpy(&u, row + 2 * (i0 + i), 2); out[i] = u; } /* any alignment */
    } else {
        for (size_t i = 0; i < n; i++) out[i] = row[i0 + i];
    }
}

/* Planes of one tile from the image: YCoCg-R for colour, alpha as is. */
SRSW_NO_COVERAGE
static void tile_samples(const rsw_header *h, const srsw_image *img, const tile_state *ts, int32_t *planes,
                         int32_t *row) {
    size_t area = (size_t)ts->w * ts->h;
    uint32_t C = h->channels;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(img, ts->y0 + y, ts->x0, ts->w, row);
        int32_t *p0 = planes + (size_t)y * ts->w;
        for (uint32_t x = 0; x < ts->w; x++) {
            const int32_t *px = row + (size_t)x * C;
            if (h->colour == 1) {
                ycocg_forward(px[0], px[1], px[2], &p0[x], &p0[area + x], &p0[2 * area + x]);
                if (C == 4) p0[3 * area + x] = px[3];
            } else {
                for (uint32_t c = 0; c < C; c++) p0[c * area + x] = px[c];
            }
        }
    }
}

static int code_segment(enc_job *j, tile_state *ts, uint32_t t, uint32_t s, srsw_mem *mem) {
    rc_enc e;
    rc_enc_init(&e, mem);
    seg_rdo rdo = {j->theta64, j->lambda, j->cost};
    int rc = seg_encode(j->h, ts, s, (s >= 1 && s <= j->h->levels) ? &rdo : NULL, &e, mem);
    rc_enc_finish(&e);
    if (!rc && e.failed) rc = SRSW_ENOMEM;
    obuf *o = &j->segs[(size_t)s * j->h->tiles_x * j->h->tiles_y + t];
    if (!rc) rc = obuf_put(o, e.buf, e.len);
    rc_enc_free(&e);
    return rc;
}

/* Bounded files: the residual against the decoder's own reconstruction
 * (rec), quantized with step 2D + 1. */
SRSW_NO_COVERAGE
static void tile_residual(const rsw_header *h, const srsw_image *img, tile_state *ts, const int32_t *rec,
                          int32_t *row) {
    size_t area = (size_t)ts->w * ts->h;
    uint32_t C = h->channels;
    int64_t step = 2 * (int64_t)h->max_error + 1;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(img, ts->y0 + y, ts->x0, ts->w, row);
        for (uint32_t x = 0; x < ts->w; x++)
            for (uint32_t c = 0; c < C; c++) {
                size_t i = (size_t)y * ts->w + x;
                int64_t r = (int64_t)row[(size_t)x * C + c] - rec[i * C + c];
                int64_t q = (llabs(r) + h->max_error) / step;
                ts->resid[c * area + i] = (int32_t)(r < 0 ? -q : q);
            }
    }
}

/* Largest |source - rec| over the tile. */
SRSW_NO_COVERAGE
static int32_t tile_max_error(const srsw_image *img, const tile_state *ts, uint32_t C, const int32_t *rec,
                              int32_t *row) {
    int32_t m = 0;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(img, ts->y0 + y, ts->x0, ts->w, row);
        const int32_t *r = rec + (size_t)y * ts->w * C;
        for (size_t i = 0; i < (size_t)ts->w * C; i++) {
            int32_t d = iabs32(row[i] - r[i]);
            if (d > m) m = d;
        }
    }
    return m;
}

/* Largest error of the full decode, rec plus the residual (as the
 * decoder adds it: clamped to the sample range), without reconstructing. */
SRSW_NO_COVERAGE
static int32_t tile_final_error(const rsw_header *h, const srsw_image *img, const tile_state *ts, const int32_t *rec,
                                int32_t *row) {
    size_t area = (size_t)ts->w * ts->h;
    uint32_t C = h->channels;
    const int32_t maxv = (int32_t)((1u << h->bit_depth) - 1);
    int64_t step = 2 * (int64_t)h->max_error + 1;
    int32_t m = 0;
    for (uint32_t y = 0; y < ts->h; y++) {
        image_row(img, ts->y0 + y, ts->x0, ts->w, row);
        for (uint32_t x = 0; x < ts->w; x++)
            for (uint32_t c = 0; c < C; c++) {
                size_t i = (size_t)y * ts->w + x;
                int32_t v = clamp_i32(rec[i * C + c] + step * ts->resid[c * area + i], 0, maxv);
                int32_t d = iabs32(row[(size_t)x * C + c] - v);
                if (d > m) m = d;
            }
    }
    return m;
}

/* Bounded files: residual segment, and (with_bounds) the bound after each
 * segment boundary, measured with the decoder's arithmetic.  The base
 * (L + 1 segments) is reconstructed once, for the residual and its bound;
 * the full decode's bound follows from it and the residual. */
static int tile_bounded(enc_job *j, tile_state *ts, uint32_t t, int worker) {
    const rsw_header *h = j->h;
    tile_scratch *scr = &j->scrs[worker];
    size_t area = (size_t)ts->w * ts->h;
    int32_t *rec = mem_reuse_get(j->mem, &j->rec[worker], area * h->channels * sizeof *rec);
    int32_t *row = mem_reuse_get(j->mem, &scr->buf[TS_SAMPLES], (size_t)ts->w * h->channels * sizeof *row);
    if (!rec || !row) return SRSW_ENOMEM;
    int rc = tile_reconstruct(h, ts, &j->tcs[worker], 0, h->levels + 1, rec, scr);
    if (rc) return rc;
    tile_residual(h, j->img, ts, rec, row);
    ts->segs_done = h->levels + 2;
    rc = code_segment(j, ts, t, h->levels + 1, j->mem);
    if (rc || !j->with_bounds) return rc;
    int32_t *b = j->tile_bounds[t];
    b[h->levels] = tile_max_error(j->img, ts, h->channels, rec, row);
    b[h->levels + 1] = tile_final_error(h, j->img, ts, rec, row);
    for (uint32_t k = 1; k <= h->levels && !rc; k++) {
        rc = tile_reconstruct(h, ts, &j->tcs[worker], 0, k, rec, scr);
        if (!rc) b[k - 1] = tile_max_error(j->img, ts, h->channels, rec, row);
    }
    return rc;
}

/* Worker: transform, quantize and code every segment of one tile, on the
 * worker's buffers (only the coded bytes outlive the job). */
static int encode_tile(void *arg, uint32_t k, int worker) {
    enc_job *j = arg;
    uint32_t t = j->only ? j->only[k] : k;
    srsw_mem *mem = j->mem;
    const rsw_header *h = j->h;
    tile_scratch *scr = &j->scrs[worker];
    tile_state ts;
    tile_state_bind(&ts, h, t, 0, j->coef[worker].p, j->resid[worker].p);
    size_t area = (size_t)ts.w * ts.h;
    int32_t *planes = mem_reuse_get(mem, &scr->buf[TS_PLANES], area * h->nplanes * sizeof *planes);
    int32_t *row = mem_reuse_get(mem, &scr->buf[TS_SAMPLES], (size_t)ts.w * h->channels * sizeof *row);
    if (!planes || !row) return SRSW_ENOMEM;
    tile_samples(h, j->img, &ts, planes, row);
    tile_quant tq = {(int)h->coords, h->rho, j->theta64, 1, TF_VMAX};
    int rc = SRSW_OK;
    for (uint32_t p = 0; p < h->nplanes && !rc; p++)
        rc = tile_forward(&j->tcs[worker], planes + p * area, &h->steps[p], &tq, &ts.plane[p], scr);
    for (uint32_t s = 0; s <= h->levels && !rc; s++) rc = code_segment(j, &ts, t, s, mem);
    ts.segs_done = h->levels + 1;
    if (!rc && (h->flags & RSW_FLAG_RESIDUAL)) rc = tile_bounded(j, &ts, t, worker);
    return rc;
}

/* Every worker's buffers for the largest tile, before any job runs. */
static int workers_ready(enc_job *j, int nw) {
    const rsw_header *h = j->h;
    uint32_t ws[2], hs[2];
    header_tile_shapes(h, ws, hs);
    uint32_t tw = ws[0], th = hs[0];
    uint64_t coef = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) {
            uint64_t c = tile_state_coef_need(h, ws[a], hs[b], 0) * sizeof(int32_t);
            if (c > coef) coef = c;
        }
    uint64_t resid = tile_state_resid_need(h, tw, th) * sizeof(int32_t);
    if (coef > SIZE_MAX || resid > SIZE_MAX) return SRSW_ELIMIT;
    for (int i = 0; i < nw; i++) {
        if (!mem_reuse_get(j->mem, &j->coef[i], (size_t)coef)) return SRSW_ENOMEM;
        if (resid && !mem_reuse_get(j->mem, &j->resid[i], (size_t)resid)) return SRSW_ENOMEM;
    }
    return SRSW_OK;
}

/* CRC-32 over the CRC of every tile segment in file order: the stream id
 * that binds the LEVL chunks to this header. */
static uint32_t stream_id(const rsw_header *h, const obuf *segs) {
    size_t n = (size_t)h->nsegments * h->tiles_x * h->tiles_y;
    uint32_t c = 0;
    for (size_t i = 0; i < n; i++) {
        uint8_t b[4];
        wr32(b, srsw_crc32(0, segs[i].p, segs[i].len));
        c = srsw_crc32(c, b, 4);
    }
    return c;
}

static int assemble(rsw_header *h, const srsw_metadata *meta, size_t nmeta, obuf *segs,
                    obuf *out, srsw_mem *mem) {
    uint32_t nt = h->tiles_x * h->tiles_y;
    h->stream_id = stream_id(h, segs);
    obuf_put(out, rsw_signature, RSW_SIG_LEN);
    uint8_t head[HEADER_MAX_BYTES];
    header_write(h, head);
    int rc = obuf_chunk(out, "HEAD", head, header_size(h));
    for (size_t i = 0; i < nmeta && !rc; i++) rc = meta_chunk_write(out, &meta[i], mem);
    for (uint32_t s = 0; s < h->nsegments && !rc; s++) {
        size_t hl = levl_header_size(h);
        size_t total = hl + 8 * (size_t)nt;
        for (uint32_t t = 0; t < nt; t++) total += segs[(size_t)s * nt + t].len;
        if (total > RSW_MAX_CHUNK) return SRSW_ELIMIT;
        uint8_t *buf = mem_alloc(mem, total);
        if (!buf) return SRSW_ENOMEM;
        levl_header_write(h, s, buf);
        size_t pos = hl + 8 * (size_t)nt;
        for (uint32_t t = 0; t < nt; t++) {
            obuf *sg = &segs[(size_t)s * nt + t];
            wr32(buf + hl + 8 * (size_t)t, (uint32_t)sg->len);
            wr32(buf + hl + 4 + 8 * (size_t)t, srsw_crc32(0, sg->p, sg->len));
            if (sg->len) memcpy(buf + pos, sg->p, sg->len);
            pos += sg->len;
        }
        rc = obuf_chunk(out, "LEVL", buf, total);
        mem_free(mem, buf);
    }
    if (!rc) rc = obuf_chunk(out, "IEND", NULL, 0);
    return rc ? rc : out->failed ? SRSW_ENOMEM : SRSW_OK;
}

/* Decode what was written and check the bound on every sample. */
SRSW_NO_COVERAGE
static int verify_bound(const srsw_image *img, const uint8_t *data, size_t n, int32_t bound,
                        const srsw_encode_options *opt, const srsw_allocator *alloc) {
    srsw_image dec;
    srsw_decode_options dopt;
    srsw_decode_options_default(&dopt);
    dopt.threads = opt->threads;
    dopt.cpu = opt->cpu;
    int rc = srsw_decode(data, n, &dopt, alloc, 0, &dec);
    if (rc) return rc;
    if (dec.width != img->width || dec.height != img->height || dec.channels != img->channels) rc = SRSW_EBOUND;
    for (uint32_t y = 0; y < img->height && !rc; y++)
        for (uint32_t x = 0; x < img->width && !rc; x++)
            for (uint32_t c = 0; c < img->channels; c++)
                if (iabs32(sample_at(img, x, y, c) - sample_at(&dec, x, y, c)) > bound) { rc = SRSW_EBOUND; break; }
    srsw_free(alloc, dec.pixels);
    return rc;
}

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Base step of a bounded file: the residual against the base is coded
 * with step 2D + 1, so the base only needs to be good enough that the
 * residual is cheap.  The encoder tries a few and keeps the smallest file
 * (measured on the corpus: 6 suits D = 0, 1.2 (2D + 1) photos at D >= 1,
 * up to 4x that for graphics and depth maps). */
static const double bounded_mul[3] = {1.0, 2.0, 4.0};
static double bounded_step(int32_t D, int k) {
    return (D == 0 ? 1.5 * 2.0 : 1.2 * (2.0 * D + 1.0)) * bounded_mul[k];
}

/* A trial: only some tiles are coded, and only their bytes are counted. */
typedef struct enc_trial { const uint32_t *tiles; uint32_t count; size_t bytes; } enc_trial;

/* The base step's trials code a sample of the tiles: all of them up to
 * TRIAL_TILES, else TRIAL_TILES spread evenly over the image (the three
 * steps are compared on the same tiles, so only their order matters). */
#define TRIAL_TILES 8

static void trial_tiles(const srsw_image *img, const srsw_encode_options *opt, uint32_t *sample, enc_trial *t) {
    uint32_t T = opt->tile_size ? (uint32_t)opt->tile_size : DEFAULT_TILE;
    uint32_t nt = ((img->width + T - 1) / T) * ((img->height + T - 1) / T);
    t->tiles = NULL;
    t->count = nt;
    if (nt <= TRIAL_TILES) return;
    for (uint32_t i = 0; i < TRIAL_TILES; i++) sample[i] = (uint32_t)(((2 * (uint64_t)i + 1) * nt) / (2 * TRIAL_TILES));
    t->tiles = sample;
    t->count = TRIAL_TILES;
}

/* One encode at pixel-domain step delta.  with_bounds: measure the bound
 * after every segment (bounded files; a trial run can skip it).  trial:
 * code only its tiles and count their bytes (nothing is assembled). */

static int encode_with(const srsw_image *img, const srsw_encode_options *opt, const srsw_metadata *meta,
                       size_t nmeta, const srsw_allocator *alloc, double delta, int with_bounds,
                       enc_trial *trial, obuf *out, rsw_header *hout) {
    rsw_header h;
    memset(&h, 0, sizeof h);
    h.version = SRSW_FORMAT_VERSION;
    h.width = img->width; h.height = img->height;
    h.channels = img->channels; h.bit_depth = img->bit_depth;
    h.colour = img->channels >= 3 ? 1 : 0;
    h.filter = RSW_FILTER_CUBIC_BSPLINE;
    h.coords = (uint32_t)opt->coords;
    h.tile_size = opt->tile_size ? (uint32_t)opt->tile_size : DEFAULT_TILE;
    uint32_t tw = h.width < h.tile_size ? h.width : h.tile_size;
    uint32_t th = h.height < h.tile_size ? h.height : h.tile_size;
    /* Levels where no direction of the nominal tile splits would be empty:
     * a request for more is clamped to the useful number. */
    h.levels = useful_levels(tw, th, opt->levels ? (uint32_t)opt->levels : DEFAULT_MAX_LEVELS);
    h.quality = opt->max_error >= 0 ? 0 : (uint32_t)opt->quality;
    h.rho = RHO64;
    h.max_error = opt->max_error;
    h.flags = opt->max_error >= 0 ? RSW_FLAG_RESIDUAL : 0;
    h.nbounds = opt->max_error >= 0 ? h.levels + 2 : 0;
    int rc = header_finish(&h);
    if (rc) return rc == SRSW_ECORRUPT ? SRSW_EINVAL : rc;
    uint32_t nt = h.tiles_x * h.tiles_y;
    int nw = srsw_worker_count(opt->threads, nt);

    enc_job j;
    memset(&j, 0, sizeof j);
    j.h = &h; j.img = img; j.theta64 = THETA64;
    j.lambda = LAMBDA;
    bc_cost_table(j.cost);
    /* one accounting context for the whole encode, shared by the workers */
    srsw_mem mem;
    mem_init(&mem, alloc, 0);
    tf_cache tcs[SRSW_MAX_THREADS];
    tile_scratch scrs[SRSW_MAX_THREADS];
    for (int i = 0; i < nw; i++) {
        tf_cache_init(&tcs[i], &mem);
        tile_scratch_init(&scrs[i], &mem);
        scrs[i].dsp = srsw_dsp_get(opt->cpu);
    }
    j.mem = &mem; j.tcs = tcs; j.scrs = scrs;
    srsw_mem *m0 = &mem;
    /* Quality steps are in 8-bit units and follow the depth; a bound's
     * base step is in sample units already. */
    double depth_scale = opt->max_error >= 0 ? 1.0 : ldexp(1.0, (int)h.bit_depth - 8);
    rc = make_steps(&h, &tcs[0], delta * depth_scale, chroma_factor(opt->quality, opt->max_error >= 0));
    size_t nslots = (size_t)h.nsegments * nt;
    j.segs = mem_alloc_array(m0, nslots, sizeof *j.segs);
    j.with_bounds = with_bounds;
    if (h.flags & RSW_FLAG_RESIDUAL) j.tile_bounds = mem_alloc_array(m0, nt, sizeof *j.tile_bounds);
    if (!rc) rc = (j.segs && (j.tile_bounds || !(h.flags & RSW_FLAG_RESIDUAL))) ? SRSW_OK : SRSW_ENOMEM;
    for (size_t i = 0; j.segs && i < nslots; i++) obuf_init(&j.segs[i], alloc);
    if (!rc) rc = workers_ready(&j, nw);
    j.only = trial ? trial->tiles : NULL;
    if (!rc) rc = srsw_parallel_for(nw, j.only ? trial->count : nt, encode_tile, &j);
    if (!rc && trial) {
        trial->bytes = 0;
        for (size_t i = 0; i < nslots; i++) trial->bytes += j.segs[i].len;
    }
    for (uint32_t k = 0; k < h.nbounds && !rc && !trial; k++) {
        int32_t m = 0;
        for (uint32_t t = 0; t < nt; t++) if (j.tile_bounds[t][k] > m) m = j.tile_bounds[t][k];
        h.bounds[k] = m;
    }
    if (!rc && h.nbounds && h.bounds[h.nsegments - 1] > h.max_error) rc = SRSW_EBOUND;
    if (!rc && !trial) rc = assemble(&h, meta, nmeta, j.segs, out, m0);
    if (j.segs) for (size_t i = 0; i < nslots; i++) obuf_release(&j.segs[i]);
    mem_free(m0, j.segs); mem_free(m0, j.tile_bounds);
    for (int i = 0; i < nw; i++) {
        mem_reuse_free(m0, &j.coef[i]); mem_reuse_free(m0, &j.resid[i]); mem_reuse_free(m0, &j.rec[i]);
    }
    for (int i = 0; i < nw; i++) { tf_cache_free(&tcs[i]); tile_scratch_free(&scrs[i]); }
    if (hout) *hout = h;
    return rc;
}

int srsw_encode(const srsw_image *img, const srsw_encode_options *opt_in, const srsw_metadata *meta,
                size_t meta_count, const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                srsw_encode_stats *stats) {
    if (!out || !out_size) return SRSW_EINVAL;
    *out = NULL; *out_size = 0;
    srsw_encode_options opt;
    if (opt_in) opt = *opt_in; else srsw_encode_options_default(&opt);
    int rc = check_image(img);
    if (!rc) rc = check_options(&opt);
    if (!rc && !mem_hooks_valid(alloc)) rc = SRSW_EINVAL;
    if (!rc && meta_count && !meta) rc = SRSW_EINVAL;
    for (size_t i = 0; i < meta_count && !rc; i++)
        if (!meta[i].data && meta[i].size) rc = SRSW_EINVAL;
    if (!rc) rc = check_samples(img);
    if (rc) return rc;
    double t0 = now_seconds();
    obuf o;
    obuf_init(&o, alloc);
    rsw_header h;
    if (opt.max_error < 0) {
        rc = encode_with(img, &opt, meta, meta_count, alloc, quality_step(opt.quality), 0, NULL, &o, &h);
    } else {
        /* trials without the per-segment bounds, then the best one with
         * (the fast effort takes the first, the one that wins most often) */
        size_t best_len = SIZE_MAX;
        int best = opt.effort == SRSW_EFFORT_FAST ? 0 : -1;
        uint32_t sample[TRIAL_TILES];
        enc_trial trial = {NULL, 0, 0};
        trial_tiles(img, &opt, sample, &trial);
        for (int k = 0; k < 3 && opt.effort != SRSW_EFFORT_FAST; k++) {
            rc = encode_with(img, &opt, meta, meta_count, alloc, bounded_step(opt.max_error, k), 0, &trial, NULL, &h);
            if (rc == SRSW_OK && trial.bytes < best_len) { best_len = trial.bytes; best = k; }
            if (rc && rc != SRSW_EBOUND) break;   /* out of memory: fail, not a worse file */
        }
        if (rc && rc != SRSW_EBOUND) best = -1;
        if (best >= 0)
            rc = encode_with(img, &opt, meta, meta_count, alloc, bounded_step(opt.max_error, best), 1, NULL, &o, &h);
    }
    if (!rc && opt.max_error >= 0) rc = verify_bound(img, o.p, o.len, opt.max_error, &opt, alloc);
    if (rc) { obuf_release(&o); return rc; }
    *out = o.p; *out_size = o.len;
    if (stats) {
        stats->seconds = now_seconds() - t0;
        stats->bytes = o.len;
        stats->certified_bound = opt.max_error >= 0 ? h.bounds[h.nsegments - 1] : -1;
    }
    return SRSW_OK;
}

int srsw_encode_write(const srsw_image *img, const srsw_encode_options *opt, const srsw_metadata *meta,
                      size_t meta_count, const srsw_allocator *alloc, srsw_write_fn write, void *user,
                      srsw_encode_stats *stats) {
    if (!write) return SRSW_EINVAL;
    uint8_t *buf;
    size_t n;
    int rc = srsw_encode(img, opt, meta, meta_count, alloc, &buf, &n, stats);
    if (rc) return rc;
    for (size_t pos = 0; pos < n && !rc;) {
        size_t piece = n - pos < ((size_t)1 << 20) ? n - pos : ((size_t)1 << 20);
        if (write(user, buf + pos, piece)) rc = SRSW_EIO;
        pos += piece;
    }
    srsw_free(alloc, buf);
    return rc;
}
