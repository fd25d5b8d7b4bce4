/* curve_within.c - curves coded within a distance of their points.
 *
 * A bound on every coordinate (max_error) keeps every point, so a contour
 * traced pixel by pixel costs all its points however straight it runs.  A
 * user who asks for the shape within a distance D allows the file to hold
 * fewer points: here each contour keeps the points Douglas-Peucker keeps
 * at a tolerance t <= D, and those are coded with a coordinate bound d, the
 * pair (t, d) giving the smallest file whose decoded polyline passes within
 * D of every original point.  The decoder is the ordinary curve decoder:
 * the file is a curve of fewer points.
 *
 * The check is made on the decoded file: original point i, lying between
 * the kept points a <= i <= b of its contour, must be within D of the
 * decoded segment (a', b').  That bounds the distance to the whole decoded
 * polyline from above.  Distances are computed in double on coordinates
 * below 2^32 apart; a point passes when its distance is below D by more
 * than a margin (1/1024 grid unit, or D / 4 for smaller D) far above the
 * rounding error. */
#include <math.h>
#include <stdlib.h>
#include "signal_core.h"

#define WITHIN_MARGIN (1.0 / 1024)   /* or D / 4, when that is smaller */

typedef struct contour_view {
    const int32_t *pts;   /* the contour's first point, interleaved */
    uint32_t C, n;        /* channels, points */
} contour_view;

/* Point p against segment (a, b), all C-dimensional, as double. */
static double seg_distance(const double *p, const double *a, const double *b, uint32_t C) {
    double ab2 = 0, apab = 0;
    for (uint32_t c = 0; c < C; c++) { double u = b[c] - a[c]; ab2 += u * u; apab += (p[c] - a[c]) * u; }
    double t = ab2 > 0 ? apab / ab2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double d2 = 0;
    for (uint32_t c = 0; c < C; c++) { double v = p[c] - (a[c] + t * (b[c] - a[c])); d2 += v * v; }
    return sqrt(d2);
}

static void load(double *dst, const int32_t *src, uint32_t C) { for (uint32_t c = 0; c < C; c++) dst[c] = src[c]; }

/* Index of the point of (i, j) farthest from segment (i, j mod n), its
 * distance in *dist; (i, j) must have a point inside. */
static uint32_t farthest(const contour_view *v, uint32_t i, uint32_t j, double *dist) {
    double a[SRSW_SIGNAL_MAX_CHANNELS], b[SRSW_SIGNAL_MAX_CHANNELS], p[SRSW_SIGNAL_MAX_CHANNELS];
    load(a, v->pts + (size_t)i * v->C, v->C);
    load(b, v->pts + (size_t)(j % v->n) * v->C, v->C);
    uint32_t best = i + 1;
    double bd = -1;
    for (uint32_t k = i + 1; k < j; k++) {
        load(p, v->pts + (size_t)k * v->C, v->C);
        double d = seg_distance(p, a, b, v->C);
        if (d > bd) { bd = d; best = k; }
    }
    *dist = bd;
    return best;
}

/* Douglas-Peucker on points [i, j] (j == n: the closing point, point 0
 * again), marking kept points in keep[]; stack: room for n pairs. */
static void simplify_span(const contour_view *v, uint32_t i, uint32_t j, double tol, uint8_t *keep, uint32_t *stack) {
    size_t top = 0;
    stack[top++] = i; stack[top++] = j;
    while (top) {
        uint32_t b = stack[--top], a = stack[--top];
        if (b - a < 2) continue;
        double d;
        uint32_t k = farthest(v, a, b, &d);
        if (d <= tol) continue;
        keep[k] = 1;
        stack[top++] = a; stack[top++] = k;
        stack[top++] = k; stack[top++] = b;
    }
}

/* Kept points of one contour at tolerance tol: the first point always; a
 * closed contour also the point farthest from it, and its two halves are
 * simplified apart; an open one keeps its last point. */
static void simplify_contour(const contour_view *v, int closed, double tol, uint8_t *keep, uint32_t *stack) {
    memset(keep, 0, v->n);
    keep[0] = 1;
    if (v->n == 1) return;
    if (!closed) { keep[v->n - 1] = 1; simplify_span(v, 0, v->n - 1, tol, keep, stack); return; }
    uint32_t far = 0;
    double fd = -1, a[SRSW_SIGNAL_MAX_CHANNELS], p[SRSW_SIGNAL_MAX_CHANNELS];
    load(a, v->pts, v->C);
    for (uint32_t k = 1; k < v->n; k++) {
        load(p, v->pts + (size_t)k * v->C, v->C);
        double d2 = 0;
        for (uint32_t c = 0; c < v->C; c++) d2 += (p[c] - a[c]) * (p[c] - a[c]);
        if (d2 > fd) { fd = d2; far = k; }
    }
    keep[far] = 1;
    simplify_span(v, 0, far, tol, keep, stack);
    simplify_span(v, far, v->n, tol, keep, stack);
}

/* What one tolerance keeps, over all contours. */
typedef struct kept_set {
    uint8_t *keep;          /* per original point */
    srsw_signal sub;        /* the kept points as a curve */
} kept_set;

static contour_view view_of(const srsw_signal *s, uint32_t k) {
    uint32_t P = s->pieces > 1 ? s->pieces : 1;
    uint32_t a = P > 1 ? s->piece_start[k] : 0, b = k + 1 < P ? s->piece_start[k + 1] : s->length;
    return (contour_view){s->samples + (size_t)a * s->channels, s->channels, b - a};
}

static void build_kept(const srsw_signal *s, int closed, double tol, kept_set *ks, uint32_t *stack) {
    const uint32_t P = s->pieces > 1 ? s->pieces : 1, C = s->channels;
    uint32_t m = 0;
    for (uint32_t k = 0; k < P; k++) {
        contour_view v = view_of(s, k);
        uint8_t *keep = ks->keep + (v.pts - s->samples) / C;
        simplify_contour(&v, closed, tol, keep, stack);
        if (P > 1) ks->sub.piece_start[k] = m;
        for (uint32_t i = 0; i < v.n; i++)
            if (keep[i]) memcpy(ks->sub.samples + (size_t)m++ * C, v.pts + (size_t)i * C, C * sizeof(int32_t));
    }
    ks->sub.length = m;
}

/* Largest distance of the original points to the decoded segments between
 * their kept points (decoded: the kept points as decoded, same layout as
 * ks->sub). */
static double decoded_distance(const srsw_signal *s, int closed, const kept_set *ks, const int32_t *decoded) {
    const uint32_t P = s->pieces > 1 ? s->pieces : 1, C = s->channels;
    double worst = 0, a[SRSW_SIGNAL_MAX_CHANNELS], b[SRSW_SIGNAL_MAX_CHANNELS], p[SRSW_SIGNAL_MAX_CHANNELS];
    size_t m = 0;
    for (uint32_t k = 0; k < P; k++) {
        contour_view v = view_of(s, k);
        const uint8_t *keep = ks->keep + (v.pts - s->samples) / C;
        size_t first = m, mk = m;   /* decoded index of the contour's first / current kept point */
        uint32_t kept = 0;
        for (uint32_t i = 0; i < v.n; i++) kept += keep[i];
        for (uint32_t i = 0; i < v.n; i++) {
            if (keep[i]) mk = m++;
            /* the segment from the last kept point to the next one (the
             * first again past the end of a closed contour) */
            size_t next = mk + 1 < first + kept ? mk + 1 : closed ? first : mk;
            load(a, decoded + mk * C, C);
            load(b, decoded + next * C, C);
            load(p, v.pts + (size_t)i * C, C);
            double d = seg_distance(p, a, b, C);
            if (d > worst) worst = d;
        }
    }
    return worst;
}

/* One encode of the kept set at coordinate bound d, decoded with the
 * decoder and measured: the file goes to *file (the caller frees it). */
static int try_bound(const srsw_signal *s, const srsw_signal_options *opt, const kept_set *ks, int32_t d,
                     const srsw_metadata *meta, size_t nmeta, const srsw_allocator *alloc,
                     uint8_t **file, size_t *size, double *dist) {
    srsw_signal_options o = *opt;
    o.max_error = d;
    int32_t bound;
    int rc = srsw_signal_encode(&ks->sub, &o, meta, nmeta, alloc, file, size, &bound);
    if (rc) return rc;
    srsw_decode_options dopt;
    srsw_decode_options_default(&dopt);
    dopt.max_memory = 0; dopt.max_pixels = 0; dopt.max_tiles = 0;
    srsw_signal back;
    rc = srsw_signal_decode(*file, *size, 0, &dopt, alloc, &back, NULL, NULL, NULL);
    if (rc && rc != SRSW_ENOMEM) rc = SRSW_EBOUND;   /* our own file refused: never */
    if (!rc && (back.length != ks->sub.length || back.channels != s->channels)) rc = SRSW_EBOUND;
    if (!rc) *dist = decoded_distance(s, opt->closed, ks, back.samples);
    srsw_signal_free(alloc, &back, NULL, 0);
    if (rc) { srsw_free(alloc, *file); *file = NULL; }
    return rc;
}

/* The best file so far, and which points it holds. */
typedef struct within_best { uint8_t *p; size_t n; double dist; uint8_t *keep; } within_best;

static void keep_if_smaller(within_best *best, const kept_set *ks, size_t points, uint8_t *p, size_t n, double dist,
                            const srsw_allocator *alloc) {
    if (best->p && n >= best->n) { srsw_free(alloc, p); return; }
    srsw_free(alloc, best->p);
    best->p = p; best->n = n; best->dist = dist;
    memcpy(best->keep, ks->keep, points);
}

/* For one kept set: the largest coordinate bound whose file passes, by
 * bisection up from the bound that passes by construction ((D - t) /
 * sqrt 2: kept points moved that far move the segments at most D - t); if
 * that one fails the margin, down from it. */
static int search_bound(const srsw_signal *s, const srsw_signal_options *opt, const kept_set *ks, double D, double t,
                        double margin, const srsw_metadata *meta, size_t nmeta, const srsw_allocator *alloc,
                        within_best *best) {
    double top = fmin(2 * D + 1, (double)SRSW_SIGNAL_MAX_ERROR + 1);
    int32_t lo = (int32_t)floor((D - t) / sqrt(2.0)), hi = (int32_t)top;
    int have_lo = 0;
    for (int step = 0; step < 8 && (!have_lo || hi - lo > 1); step++) {
        int32_t d = have_lo ? lo + (hi - lo) / 2 : lo;
        uint8_t *p;
        size_t n;
        double dist;
        int rc = try_bound(s, opt, ks, d, meta, nmeta, alloc, &p, &n, &dist);
        if (rc) return rc;
        if (dist <= D - margin) {
            keep_if_smaller(best, ks, s->length, p, n, dist, alloc);
            lo = d; have_lo = 1;
            continue;
        }
        srsw_free(alloc, p);
        if (have_lo) hi = d;
        else if (lo == 0) return SRSW_OK;   /* this tolerance alone is too much */
        else { hi = lo; lo = 0; }
    }
    return SRSW_OK;
}

/* Tolerances tried, as fractions of D: all of D to the points (then the
 * coordinates must be exact) ... none (only collinear points dropped). */
static const double tolerance_share[] = {1.0, 0.85, 0.7, 0.55, 0.4, 0.25, 0.1, 0.0};

static int within_checked(const srsw_signal *s, const srsw_signal_options *opt, double max_distance,
                          const srsw_metadata *meta, size_t nmeta, const srsw_allocator *alloc) {
    if (!opt || !mem_hooks_valid(alloc) || (nmeta && !meta)) return SRSW_EINVAL;
    if (opt->kind != SRSW_KIND_CURVE || opt->max_error != -1) return SRSW_EINVAL;
    if (!(max_distance > 0) || max_distance > SRSW_SIGNAL_MAX_ERROR) return SRSW_EINVAL;   /* NaN too */
    srsw_signal_options o = *opt;   /* the curve itself, as the bounded encodes made will check it */
    o.max_error = 0;
    return sig_check_input(s, &o);
}

int srsw_curve_encode_within(const srsw_signal *curve, const srsw_signal_options *opt, double max_distance,
                             const srsw_metadata *meta, size_t meta_count, const srsw_allocator *alloc,
                             uint8_t **out, size_t *out_size, uint8_t *kept, double *certified_distance) {
    if (!out || !out_size) return SRSW_EINVAL;
    *out = NULL; *out_size = 0;
    int rc = within_checked(curve, opt, max_distance, meta, meta_count, alloc);
    if (rc) return rc;
    srsw_mem mem;
    mem_init(&mem, alloc, 0);
    const uint32_t C = curve->channels, P = curve->pieces > 1 ? curve->pieces : 1;
    kept_set ks = {0};
    ks.sub = *curve;
    ks.keep = mem_alloc_array(&mem, curve->length, 1);
    ks.sub.samples = mem_alloc_array(&mem, (size_t)curve->length * C, sizeof(int32_t));
    ks.sub.piece_start = P > 1 ? mem_alloc_array(&mem, P, sizeof(uint32_t)) : NULL;
    uint32_t *stack = mem_alloc_array(&mem, 2 * (size_t)curve->length + 4, sizeof *stack);
    uint8_t *prev = mem_alloc_array(&mem, curve->length, 1);   /* the last tolerance's kept set */
    if (!ks.keep || !ks.sub.samples || (P > 1 && !ks.sub.piece_start) || !stack || !prev) rc = SRSW_ENOMEM;
    uint32_t prev_len = 0;
    within_best best = {0};
    best.keep = mem_alloc_array(&mem, curve->length, 1);
    if (!best.keep) rc = SRSW_ENOMEM;
    const double D = max_distance, margin = fmin(WITHIN_MARGIN, D / 4);
    for (size_t k = 0; !rc && k < sizeof tolerance_share / sizeof *tolerance_share; k++) {
        double t = fmax(0, D * tolerance_share[k] - 2 * margin);
        build_kept(curve, opt->closed, t, &ks, stack);
        if (k && ks.sub.length == prev_len && !memcmp(prev, ks.keep, curve->length)) continue;   /* same points */
        rc = search_bound(curve, opt, &ks, D, t, margin, meta, meta_count, alloc, &best);
        memcpy(prev, ks.keep, curve->length);
        prev_len = ks.sub.length;
    }
    mem_free(&mem, prev);
    mem_free(&mem, stack);
    mem_free(&mem, ks.sub.piece_start);
    mem_free(&mem, ks.sub.samples);
    mem_free(&mem, ks.keep);
    if (!rc && !best.p) rc = SRSW_EBOUND;
    if (!rc && kept) memcpy(kept, best.keep, curve->length);
    mem_free(&mem, best.keep);
    if (rc) { srsw_free(alloc, best.p); return rc; }
    *out = best.p; *out_size = best.n;
    if (certified_distance) *certified_distance = best.dist;
    return SRSW_OK;
}
