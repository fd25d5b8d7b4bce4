/* signal_cli.c - rswenc / rswdec for signals and curves (see signal_cli.h).
 *
 * The input's own units: --max-error D is a sample value for WAV and a
 * number as written for CSV (0.05 on a column with two decimals is 5 grid
 * units); with columns of different decimals the smallest bound in grid
 * units is taken, so that every column keeps within D.  The layout item
 * (the file's comments, header, text columns, number formats, WAV chunks)
 * is a template of the input with zero samples, packed with the number
 * formats that zeros would not show. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "srsw.h"
#include "cli_util.h"
#include "signal_cli.h"

enum { S_EXIT_OK = 0, S_EXIT_USAGE = 1, S_EXIT_INPUT = 2, S_EXIT_ENCODE = 3, S_EXIT_OUTPUT = 4, S_EXIT_PARTIAL = 5 };

/* ---- layout item ------------------------------------------------------------ */

static int put(uint8_t **b, size_t *n, size_t *cap, const void *d, size_t k) {
    if (*n + k > *cap) {
        size_t nc = (*cap ? *cap : 256);
        while (nc < *n + k) nc *= 2;
        uint8_t *nb = realloc(*b, nc);
        if (!nb) return -1;
        *b = nb; *cap = nc;
    }
    memcpy(*b + *n, d, k);
    *n += k;
    return 0;
}
static int put32(uint8_t **b, size_t *n, size_t *cap, uint32_t v) {
    uint8_t x[4] = {(uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8), (uint8_t)v};
    return put(b, n, cap, x, 4);
}
static uint32_t get32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }

/* The run of identical consecutive units of t that covers the most bytes:
 * units are lines (text: CSV) or single bytes (binary: a WAV's zero
 * samples); its first byte, the unit length and the count. */
static void longest_run(const uint8_t *t, size_t n, size_t *at, size_t *len, uint32_t *reps) {
    *at = 0; *len = 0; *reps = 0;
    for (int bytes = 0; bytes < 2; bytes++)
        for (size_t i = 0; i < n;) {
            const uint8_t *e = bytes ? NULL : memchr(t + i, '\n', n - i);
            size_t l = bytes ? 1 : e ? (size_t)(e - (t + i)) + 1 : n - i;
            uint32_t k = 1;
            while (i + (size_t)(k + 1) * l <= n && !memcmp(t + i, t + i + (size_t)k * l, l) && k < (1u << 30)) k++;
            if (k > 1 && (uint64_t)k * l > (uint64_t)*reps * *len) { *at = i; *len = l; *reps = k; }
            i += (size_t)k * l;
        }
}

/* The template as RSL1 stores it (u32 length, bytes), or (RSL2) as a
 * prefix, one line repeated, and a suffix: a CSV of numbers alone is its
 * header and one line of zeros, and zlib's 258-byte matches would spend
 * some 50 bytes on the repeats of a few thousand rows. */
static int put_template(uint8_t **b, size_t *n, size_t *cap, const uint8_t *t, size_t tn) {
    size_t at, len;
    uint32_t reps;
    longest_run(t, tn, &at, &len, &reps);
    if (reps < 8) return put32(b, n, cap, (uint32_t)tn) || put(b, n, cap, t, tn);
    (*b)[3] = '2';
    size_t tail = at + (size_t)reps * len;
    return put32(b, n, cap, (uint32_t)at) || put(b, n, cap, t, at) || put32(b, n, cap, (uint32_t)len) ||
           put(b, n, cap, t + at, len) || put32(b, n, cap, reps) || put32(b, n, cap, (uint32_t)(tn - tail)) ||
           put(b, n, cap, t + tail, tn - tail);
}

/* The template back from put_template's form (version '1' or '2') at p,
 * n bytes; *tmpl is malloc'd for RSL2, else points into p. */
static int get_template(int version, const uint8_t *p, size_t n, const uint8_t **tmpl, size_t *tn, uint8_t **owned) {
    *owned = NULL;
    if (n < 4 || n - 4 < get32(p)) return -1;
    uint32_t a = get32(p);
    if (version == '1') { *tmpl = p + 4; *tn = a; return 0; }
    const uint8_t *pre = p + 4;
    size_t at = 4 + (size_t)a;
    if (n - at < 4 || n - at - 4 < get32(p + at)) return -1;
    uint32_t len = get32(p + at);
    const uint8_t *row = p + at + 4;
    at += 4 + (size_t)len;
    if (n - at < 8 || n - at - 8 < get32(p + at + 4)) return -1;
    uint32_t reps = get32(p + at), sl = get32(p + at + 4);
    const uint8_t *suf = p + at + 8;
    /* a layout describes the decoded file: well under 2^31 bytes */
    if (!len || reps > (1u << 30) / len) return -1;
    size_t total = (size_t)a + (size_t)reps * len + sl;
    uint8_t *t = malloc(total ? total : 1);
    if (!t) return -1;
    memcpy(t, pre, a);
    for (uint32_t k = 0; k < reps; k++) memcpy(t + a + (size_t)k * len, row, len);
    memcpy(t + a + (size_t)reps * len, suf, sl);
    *tmpl = t; *tn = total; *owned = t;
    return 0;
}

int sig_layout_pack(const io_signal *s, uint8_t **blob, size_t *size, char *err, size_t errlen) {
    io_signal t = *s;   /* shallow: the same layout, zero samples */
    int64_t *zero = calloc(s->length ? s->length : 1, sizeof *zero);
    uint8_t *tmpl = NULL, *b = NULL;
    size_t tn = 0, n = 0, cap = 0;
    int rc = zero ? 0 : -1;
    for (uint32_t c = 0; c < s->channels; c++) t.ch[c].samples = zero;
    if (!rc) rc = s->format == IO_SIG_WAV ? io_encode_wav(&t, "layout", &tmpl, &tn, err, errlen)
                                          : io_encode_csv(&t, "layout", &tmpl, &tn, err, errlen);
    uint8_t head[6] = {'R', 'S', 'L', '1', (uint8_t)s->format, (uint8_t)(s->contour_count > 0)};
    if (!rc) rc = put(&b, &n, &cap, head, 6) || put32(&b, &n, &cap, s->channels) || put32(&b, &n, &cap, s->length);
    for (uint32_t c = 0; c < s->channels && !rc; c++) {
        const io_sig_channel *ch = &s->ch[c];
        uint8_t f[6] = {(uint8_t)ch->pcm_bits, (uint8_t)ch->pcm_unsigned, ch->fmt.style, ch->fmt.min_decimals,
                        ch->fmt.plus, (uint8_t)(ch->fmt.cell != NULL)};
        rc = put32(&b, &n, &cap, ch->decimals) || put(&b, &n, &cap, f, 6);
        if (!rc && ch->fmt.cell) rc = put(&b, &n, &cap, ch->fmt.cell, s->length);
    }
    int stepped = s->step > 1;   /* RSL3 / RSL4: RSL1 / RSL2 with the step block */
    if (!rc && stepped) rc = put32(&b, &n, &cap, s->step);
    for (uint32_t c = 0; c < s->channels && !rc && stepped; c++) rc = put32(&b, &n, &cap, s->step_offset[c]);
    if (!rc) rc = put_template(&b, &n, &cap, tmpl, tn);
    if (!rc && stepped) b[3] = (uint8_t)(b[3] + 2);
    free(zero); free(tmpl);
    if (rc) { free(b); if (err && !err[0]) cli_set_err(err, errlen, "layout: out of memory"); return -1; }
    *blob = b; *size = n;
    return 0;
}

int sig_layout_unpack(const uint8_t *p, size_t n, io_signal *out, char *err, size_t errlen) {
    io_signal_init(out);
    if (n < 14 || memcmp(p, "RSL", 3) || p[3] < '1' || p[3] > '4') { cli_set_err(err, errlen, "layout item: not one"); return -1; }
    int stepped = p[3] >= '3', form = stepped ? p[3] - 2 : p[3];
    int format = p[4], curve = p[5];
    uint32_t C = get32(p + 6), len = get32(p + 10);
    size_t at = 14;
    if (C < 1 || C > IO_SIG_MAX_CHANNELS) { cli_set_err(err, errlen, "layout item: bad channels"); return -1; }
    const uint8_t *chp = p + at;
    for (uint32_t c = 0; c < C; c++) {
        if (n - at < 10) goto bad;
        int cells = p[at + 9];
        at += 10;
        if (cells) { if (n - at < len) goto bad; at += len; }
    }
    const uint8_t *stp = p + at;
    if (stepped) {
        if ((n - at) / 4 < 1 + (size_t)C || get32(stp) < 2) goto bad;
        for (uint32_t c = 0; c < C; c++) if (get32(stp + 4 + 4 * c) >= get32(stp)) goto bad;
        at += 4 + 4 * (size_t)C;
    }
    const uint8_t *tmpl;
    size_t tn;
    uint8_t *owned;
    if (get_template(form, p + at, n - at, &tmpl, &tn, &owned)) goto bad;
    int rc = format == IO_SIG_WAV ? io_read_wav_mem(tmpl, tn, "layout", out, err, errlen)
             : curve ? io_read_curve_mem(tmpl, tn, "layout", out, err, errlen)
                     : io_read_csv_mem(tmpl, tn, "layout", out, err, errlen);
    free(owned);
    if (rc) return -1;
    if (out->channels != C || out->length != len) { io_signal_free(out); goto bad; }
    if (stepped) {
        out->step = get32(stp);
        for (uint32_t c = 0; c < C; c++) out->step_offset[c] = get32(stp + 4 + 4 * c);
    }
    for (uint32_t c = 0; c < C; c++) {
        io_sig_channel *ch = &out->ch[c];
        ch->decimals = get32(chp);
        ch->pcm_bits = chp[4]; ch->pcm_unsigned = chp[5];
        ch->fmt.style = chp[6]; ch->fmt.min_decimals = chp[7]; ch->fmt.plus = chp[8];
        free(ch->fmt.cell);
        ch->fmt.cell = NULL;
        int cells = chp[9];
        chp += 10;
        if (cells) {
            ch->fmt.cell = malloc(len ? len : 1);
            if (!ch->fmt.cell) { io_signal_free(out); cli_set_err(err, errlen, "out of memory"); return -1; }
            memcpy(ch->fmt.cell, chp, len);
            chp += len;
        }
    }
    return 0;
bad:
    cli_set_err(err, errlen, "layout item: truncated or inconsistent");
    return -1;
}

/* ---- rswenc ---------------------------------------------------------------- */

static int is_signal_name(const char *s) {
    return cli_ends_with(s, ".wav") || cli_ends_with(s, ".csv") || cli_ends_with(s, ".tsv");
}

static int is_image_name(const char *s) {
    static const char *ext[] = {".png", ".ppm", ".pgm", ".pnm", ".pam", ".pbm"};
    for (size_t i = 0; i < sizeof ext / sizeof *ext; i++) if (cli_ends_with(s, ext[i])) return 1;
    return 0;
}

int rswenc_signal_wanted(int argc, char **argv) {
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--closed") || !strcmp(argv[i], "--curve") || !strcmp(argv[i], "--method")) return 1;
        /* images take the open rules too: only the closed-only one says
         * "signal" (an image input with it is refused by the signal CLI) */
        if (!strcmp(argv[i], "--filter") && i + 1 < argc && !strcmp(argv[i + 1], "dlg")) return 1;
        if (!strcmp(argv[i], "--max-distance")) return 1;
        if (!strcmp(argv[i], "-o") || !strcmp(argv[i], "-q") || !strcmp(argv[i], "--max-error") ||
            !strcmp(argv[i], "--filter") || !strcmp(argv[i], "--coords")) { i++; continue; }
        if (argv[i][0] != '-' && is_signal_name(argv[i])) return 1;
    }
    return 0;
}

static int parse_rule(const char *s) {
    return !strcmp(s, "cubic") ? SRSW_RULE_CUBIC : !strcmp(s, "chaikin") ? SRSW_RULE_CHAIKIN
         : !strcmp(s, "faber") ? SRSW_RULE_FABER : !strcmp(s, "dlg") ? SRSW_RULE_DLG : 0;
}

static int parse_method(const char *s) {
    return !strcmp(s, "auto") ? SRSW_METHOD_AUTO : !strcmp(s, "pyramid") ? SRSW_METHOD_SUBDIV
         : !strcmp(s, "predict") ? SRSW_METHOD_PREDICT : -1;
}

static int parse_coords(const char *s) {
    return !strcmp(s, "auto") ? SRSW_SIGNAL_COORDS_AUTO : !strcmp(s, "paper") ? SRSW_SIGNAL_COORDS_PAPER
         : !strcmp(s, "ortho") ? SRSW_SIGNAL_COORDS_ORTHO : -1;
}

static int usage(const char *fmt, const char *arg) {
    fprintf(stderr, "rswenc: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nusage: rswenc IN.wav|IN.csv -o OUT.rsw [-q N | --max-error D | --lossless] "
                    "[--filter cubic|chaikin|faber|dlg] [--closed] [--curve] [--levels N] [--tile N]\n"
                    "       [--method auto|pyramid|predict] [--coords auto|paper|ortho] [--max-distance D (curves)]\n");
    return S_EXIT_USAGE;
}

/* Bits of a signed integer holding lo .. hi (at least 8; 33: more than 32). */
static uint32_t depth_of_range(int64_t lo, int64_t hi) {
    uint32_t d = 8;
    while (d <= 32 && (lo < -((int64_t)1 << (d - 1)) || hi > ((int64_t)1 << (d - 1)) - 1)) d++;
    return d;
}

/* Bits of a signed integer holding every sample (at least 8). */
static uint32_t depth_for(const io_signal *s, int64_t *bias) {
    int64_t lo = 0, hi = 0;
    *bias = s->format == IO_SIG_WAV && s->ch[0].pcm_unsigned ? 128 : 0;
    for (uint32_t c = 0; c < s->channels; c++)
        for (uint32_t i = 0; i < s->length; i++) {
            int64_t v = s->ch[c].samples[i] - *bias;
            if (v < lo) lo = v;
            if (v > hi) hi = v;
        }
    return depth_of_range(lo, hi);
}

/* D in the input's units as grid units: the smallest over the channels,
 * so that every column keeps within D. */
static int32_t grid_units(const io_signal *s, double D) {
    double g = 1e300;
    for (uint32_t c = 0; c < s->channels; c++) {
        double u = floor(D * pow(10.0, s->ch[c].decimals) + 1e-9);
        if (u < g) g = u;
    }
    return g > SRSW_SIGNAL_MAX_ERROR ? SRSW_SIGNAL_MAX_ERROR : (int32_t)g;
}

/* Channel-interleaved samples of s (minus bias) into sig->samples. */
static void interleave(const io_signal *s, int64_t bias, srsw_signal *sig) {
    for (uint32_t i = 0; i < s->length; i++)
        for (uint32_t c = 0; c < s->channels; c++) sig->samples[(size_t)i * s->channels + c] = (int32_t)(s->ch[c].samples[i] - bias);
}

static uint64_t gcd64(uint64_t a, uint64_t b) { while (b) { uint64_t t = a % b; a = b; b = t; } return a; }

/* Values on a coarser grid than their decimals (a CSV of half pixels with
 * three decimals, audio with unused low bits): the largest step g that
 * all of channel c's samples are k g + r_c apart on, over all channels (a
 * curve's distances must stay Euclidean); the samples become k, and s
 * records g and the r_c for the layout. */
static void find_step(const srsw_signal *sig, io_signal *s) {
    const uint32_t C = sig->channels;
    uint64_t g = 0;
    for (size_t i = 1; i < sig->length && g != 1; i++)
        for (uint32_t c = 0; c < C; c++)
            g = gcd64(g, (uint64_t)llabs((int64_t)sig->samples[i * C + c] - sig->samples[c]));
    s->step = 0;
    if (g < 2 || g > UINT32_MAX) return;
    s->step = (uint32_t)g;
    for (uint32_t c = 0; c < C; c++) {
        int64_t r = (int64_t)sig->samples[c] % (int64_t)g;
        s->step_offset[c] = (uint32_t)(r < 0 ? r + (int64_t)g : r);
    }
}

/* The samples as k on s's step (none: unchanged). */
static void apply_step(srsw_signal *sig, const io_signal *s) {
    const uint32_t C = sig->channels;
    if (s->step < 2) return;
    const int64_t g = s->step;
    for (size_t i = 0; i < sig->length; i++)
        for (uint32_t c = 0; c < C; c++)
            sig->samples[i * C + c] = (int32_t)(((int64_t)sig->samples[i * C + c] - s->step_offset[c]) / g);
}

/* Bits of a signed integer holding every coded sample (at least 8). */
static uint32_t depth_of(const srsw_signal *sig) {
    int64_t lo = 0, hi = 0;
    for (size_t i = 0; i < (size_t)sig->length * sig->channels; i++) {
        if (sig->samples[i] < lo) lo = sig->samples[i];
        if (sig->samples[i] > hi) hi = sig->samples[i];
    }
    return depth_of_range(lo, hi);   /* <= 32: the samples are int32 */
}

/* Whether two files decode to the same samples (and both decode). */
static int same_decode(const uint8_t *a, size_t an, const uint8_t *b, size_t bn, int32_t *max_error) {
    srsw_signal x, y;
    srsw_signal_info xi;
    int rx = srsw_signal_decode(a, an, 0, NULL, NULL, &x, &xi, NULL, NULL);
    int ry = srsw_signal_decode(b, bn, 0, NULL, NULL, &y, NULL, NULL, NULL);
    int same = !rx && !ry && x.length == y.length && x.channels == y.channels &&
               !memcmp(x.samples, y.samples, (size_t)x.length * x.channels * sizeof *x.samples);
    if (!rx) *max_error = xi.max_error;
    srsw_signal_free(NULL, &x, NULL, 0);
    srsw_signal_free(NULL, &y, NULL, 0);
    return same;
}

/* Samples of s (minus bias) interleaved into sig, on s's step; bit depth
 * `depth`, or (0) what they need. */
static void fill_samples(const io_signal *s, int64_t bias, srsw_signal *sig, uint32_t depth) {
    sig->length = s->length;
    interleave(s, bias, sig);
    apply_step(sig, s);
    sig->bit_depth = depth ? depth : depth_of(sig);
}

/* One file of s as it stands (-q / --max-error grid units Dg, or -1):
 * layout packed, signal encoded. */
static int encode_plain(const io_signal *s, int64_t bias, srsw_signal *sig, uint32_t depth, srsw_signal_options o,
                        int32_t Dg, uint8_t **rsw, size_t *rn) {
    char err[512] = "";
    uint8_t *blob = NULL;
    size_t bn = 0;
    fill_samples(s, bias, sig, depth);
    if (Dg >= 0) o.max_error = Dg / (int32_t)(s->step > 1 ? s->step : 1);
    if (sig_layout_pack(s, &blob, &bn, err, sizeof err)) { fprintf(stderr, "rswenc: %s\n", err); return SRSW_ENOMEM; }
    srsw_metadata m = {SRSW_META_TEXT, SIG_LAYOUT_META, blob, bn};
    int32_t bound;
    int rc = srsw_signal_encode(sig, &o, &m, 1, NULL, rsw, rn, &bound);
    free(blob);
    return rc;
}

/* The library's pick of points and bound for s as it stands, distance Dg
 * grid units (a file without layout, and the kept points). */
static int pick_within(const io_signal *s, srsw_signal *sig, const srsw_signal_options *o, int32_t Dg, uint8_t **f,
                       size_t *fn, uint8_t *keep) {
    fill_samples(s, 0, sig, 0);   /* (curves: no bias) */
    double dist;
    return srsw_curve_encode_within(sig, o, (double)Dg / (s->step > 1 ? s->step : 1), NULL, 0, NULL, f, fn, keep, &dist);
}

/* --max-distance: the library picks the points and their bound (with and
 * without the coarser grid when both apply: the smaller file); the kept
 * rows then get their layout and are encoded again at that bound, which
 * gives the same coded points (checked). */
static int encode_within(io_signal *s, srsw_signal *sig, const srsw_signal_options *o, int32_t Dg, int both,
                         uint8_t **rsw, size_t *rn) {
    uint8_t *first = NULL, *other = NULL, *keep = malloc(s->length), *keep2 = malloc(s->length);
    size_t fn = 0, on = 0;
    int rc = keep && keep2 ? pick_within(s, sig, o, Dg, &first, &fn, keep) : SRSW_ENOMEM;
    uint32_t depth = sig->bit_depth;   /* the re-encode must see what the pick saw */
    if (!rc && both) {
        uint32_t step = s->step;
        s->step = 0;
        rc = pick_within(s, sig, o, Dg, &other, &on, keep2);
        if (!rc && on < fn) {
            srsw_free(NULL, first); first = other; fn = on; other = NULL;
            memcpy(keep, keep2, s->length);
            depth = sig->bit_depth;
        } else s->step = step;
    }
    int32_t bound = -1, b2;
    if (!rc && !same_decode(first, fn, first, fn, &bound)) rc = SRSW_EBOUND;
    if (!rc) {
        io_signal_keep_rows(s, keep);
        srsw_signal_options oo = *o;
        oo.max_error = bound;
        rc = encode_plain(s, 0, sig, depth, oo, -1, rsw, rn);
        if (!rc && !same_decode(first, fn, *rsw, *rn, &b2)) rc = SRSW_EBOUND;
    }
    if (rc) { srsw_free(NULL, *rsw); *rsw = NULL; }
    srsw_free(NULL, first); srsw_free(NULL, other);
    free(keep); free(keep2);
    return rc;
}

int rswenc_signal_main(int argc, char **argv) {
    const char *in = NULL, *outp = NULL;
    srsw_signal_options o;
    srsw_signal_options_default(&o);
    double D = -1, within = -1;
    int curve = 0, method = -1, pyramid_asked = 0, quality_asked = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        long l;
        if (!strcmp(a, "-o") && v) { outp = v; i++; }
        else if (!strcmp(a, "-q") && v) { if (cli_parse_long(v, 1, 100, &l)) return usage("bad quality '%s'", v); o.quality = (int)l; quality_asked = 1; i++; }
        else if (!strcmp(a, "--max-error") && v) {
            char *e; double d = strtod(v, &e);
            if (*e || !(d >= 0) || d > 1e12) return usage("bad --max-error '%s'", v);
            if (D >= 0 && D != d) return usage("%s", "conflicting --max-error/--lossless");
            D = d;
            i++;
        }
        else if (!strcmp(a, "--max-distance") && v) {
            char *e; within = strtod(v, &e);
            if (*e || !(within > 0) || within > 1e12) return usage("bad --max-distance '%s' (a distance > 0)", v);
            i++;
        }
        else if (!strcmp(a, "--lossless")) {
            if (D > 0) return usage("%s", "conflicting --max-error/--lossless");
            D = 0;
        }
        else if (!strcmp(a, "--filter") && v) { if (!(o.rule = parse_rule(v))) return usage("unknown filter '%s'", v); pyramid_asked = 1; i++; }
        else if (!strcmp(a, "--coords") && v) { if ((o.coords = parse_coords(v)) < 0) return usage("unknown coordinates '%s' (auto, paper or ortho)", v); i++; }
        else if (!strcmp(a, "--method") && v) { if ((method = parse_method(v)) < 0) return usage("unknown method '%s'", v); i++; }
        else if (!strcmp(a, "--closed")) { o.closed = 1; curve = 1; }
        else if (!strcmp(a, "--curve")) curve = 1;
        else if (!strcmp(a, "--levels") && v) { if (cli_parse_long(v, 1, 16, &l)) return usage("bad levels '%s'", v); o.levels = (uint32_t)l; pyramid_asked = 1; i++; }
        else if (!strcmp(a, "--tile") && v) { if (cli_parse_long(v, 16, 1L << 30, &l)) return usage("bad tile '%s'", v); o.tile_length = (uint32_t)l; i++; }
        else if (a[0] != '-' || !strcmp(a, "-")) { if (in) return usage("two inputs ('%s')", a); in = a; }
        else return usage("unknown option '%s'", a);
    }
    if (!in || !outp) return usage("%s", "an input and -o OUTPUT are needed");
    if (is_image_name(in))
        return usage("'%s' is an image: --curve, --closed, --method, --max-distance and --filter dlg are for "
                     "signals and curves (an image takes --filter cubic, chaikin or faber)", in);
    if (o.rule == SRSW_RULE_DLG && !o.closed) return usage("%s", "dlg is a closed (periodic) rule: add --closed");
    if (within > 0 && (!curve || D >= 0 || quality_asked))
        return usage("%s", "--max-distance is for curves (--curve) and replaces -q, --max-error and --lossless");
    if (method == SRSW_METHOD_PREDICT && D < 0 && within < 0)
        return usage("%s", "--method predict codes bounded or lossless files (--max-error, --lossless)");
    /* a rule or a level count asks for the pyramid, unless --method says otherwise */
    o.method = method >= 0 ? method : pyramid_asked ? SRSW_METHOD_SUBDIV : SRSW_METHOD_AUTO;
    char err[512] = "";
    io_signal s;
    if ((curve ? io_read_curve_path(in, &s, err, sizeof err) : io_read_signal_path(in, &s, err, sizeof err))) {
        fprintf(stderr, "rswenc: %s\n", err);
        return S_EXIT_INPUT;
    }
    if (curve) o.kind = SRSW_KIND_CURVE;
    int64_t bias;
    srsw_signal sig = {s.channels, s.length, depth_for(&s, &bias), NULL, curve ? s.contour_count : 0,
                       curve ? s.contour_start : NULL};
    int status = S_EXIT_OK;
    if (sig.bit_depth > 32) { fprintf(stderr, "rswenc: %s: values need more than 32 bits\n", in); status = S_EXIT_INPUT; }
    if (!status && o.coords == SRSW_SIGNAL_COORDS_ORTHO && sig.bit_depth > 24) {
        fprintf(stderr, "rswenc: --coords ortho takes data of at most 24 bits; the values of %s need %u "
                        "(use --coords paper or auto)\n", in, sig.bit_depth);
        status = S_EXIT_USAGE;
    }
    int32_t Dg = within > 0 ? grid_units(&s, within) : 0;
    if (!status && within > 0 && Dg < 1) {
        fprintf(stderr, "rswenc: --max-distance %g is below the grid step of %s\n", within, in);
        status = S_EXIT_USAGE;
    }
    sig.samples = status ? NULL : malloc((size_t)s.length * s.channels * sizeof *sig.samples + 1);
    if (!status && !sig.samples) { fprintf(stderr, "rswenc: out of memory\n"); status = S_EXIT_INPUT; }
    if (!status) {   /* the step is found on the samples as read; the encodes fill their own */
        interleave(&s, bias, &sig);
        find_step(&sig, &s);
    }
    /* a bound of at least one step of the coarser grid: the file on that
     * grid and the one on the decimals' grid, the smaller kept (errors on
     * the coarser grid are whole steps, the finer one uses all of D) */
    int32_t Derr = D >= 0 ? grid_units(&s, D) : -1;
    const uint32_t step = s.step;
    int both = step > 1 && (within > 0 ? Dg : Derr) >= (int32_t)step;
    uint8_t *rsw = NULL;
    size_t rn = 0;
    int rc = SRSW_OK;
    if (!status && within > 0) rc = encode_within(&s, &sig, &o, Dg, both, &rsw, &rn);
    else if (!status) {
        rc = encode_plain(&s, bias, &sig, 0, o, Derr, &rsw, &rn);
        if (!rc && both) {
            uint8_t *r2 = NULL;
            size_t n2 = 0;
            s.step = 0;
            rc = encode_plain(&s, bias, &sig, 0, o, Derr, &r2, &n2);
            if (!rc && n2 < rn) { srsw_free(NULL, rsw); rsw = r2; rn = n2; }
            else srsw_free(NULL, r2);
        }
    }
    if (!status && rc) { fprintf(stderr, "rswenc: %s: %s\n", in, srsw_strerror(rc)); status = S_EXIT_ENCODE; }
    if (!status && cli_write_file_atomic(outp, rsw, rn, err, sizeof err)) { fprintf(stderr, "rswenc: %s\n", err); status = S_EXIT_OUTPUT; }
    srsw_free(NULL, rsw);
    free(sig.samples);
    io_signal_free(&s);
    return status;
}

/* ---- rswdec ---------------------------------------------------------------- */

static const char *rule_name(int r) {
    return r == SRSW_RULE_CUBIC ? "cubic" : r == SRSW_RULE_CHAIKIN ? "chaikin" : r == SRSW_RULE_FABER ? "faber" : "dlg";
}

/* The layout item of a decoded file, unpacked into t (0), or -1. */
static int find_layout(const srsw_metadata *meta, size_t nmeta, io_signal *t, char *err, size_t errlen) {
    for (size_t i = 0; i < nmeta; i++)
        if (!strcmp(meta[i].name, SIG_LAYOUT_META) || !strcmp(meta[i].name, SIG_LAYOUT_META_OLD))
            return sig_layout_unpack(meta[i].data, meta[i].size, t, err, errlen);
    return -1;
}

/* A bound in coded units as the file's own: steps of the coarser grid,
 * grid units of the decimals (the first channel's). */
static void print_bound(const char *what, int32_t b, const io_signal *lay) {
    if (!lay) { printf("%s: %d (grid units)\n", what, b); return; }
    double v = (double)b * (lay->step > 1 ? lay->step : 1) / pow(10.0, lay->ch[0].decimals);
    if (lay->step > 1) printf("%s: %d steps of %u grid units = %.*f\n", what, b, lay->step, (int)lay->ch[0].decimals, v);
    else printf("%s: %d grid units = %.*f\n", what, b, (int)lay->ch[0].decimals, v);
}

static void print_info(const srsw_signal_info *in, const io_signal *lay) {
    printf("kind: %s\nrule: %s %s\nchannels: %u\nlength: %u\nbit depth: %u\nlevels: %u\npieces: %u\n",
           in->kind == SRSW_KIND_CURVE ? "curve" : "signal", rule_name(in->rule), in->closed ? "closed" : "open",
           in->channels, in->length, in->bit_depth, in->levels, in->pieces);
    if (in->tile_length) printf("tile length: %u\n", in->tile_length);
    if (in->block_length) printf("coding: linear prediction, blocks of %u samples\n", in->block_length);
    else printf("coordinates: %s\n", in->coords ? "orthonormal" : "paper's");
    if (lay && lay->step > 1) printf("coarser grid: steps of %u grid units\n", lay->step);
    if (in->max_error >= 0) print_bound("max error", in->max_error, lay);
    else printf("quality: %d\n", in->quality);
    printf("segments: %u of %u complete%s\n", in->segments_complete, in->segments, in->complete ? "" : " (truncated)");
    for (uint32_t k = 1; k <= in->segments; k++)
        if (in->level_bound[k] >= 0) {
            char what[48];
            snprintf(what, sizeof what, "bound after %u segments", k);
            print_bound(what, in->level_bound[k], lay);
        }
}

/* One polyline per level, coarse (light) to fine (dark), like the
 * papers' figures; channels 0 and 1 are x and y. */
static int write_svg(const char *path, const uint8_t *data, size_t size, uint32_t levels, int closed) {
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    srsw_signal lv[SRSW_MAX_LEVELS + 1];
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (uint32_t k = 0; k <= levels; k++) {
        if (srsw_signal_decode(data, size, k, NULL, NULL, &lv[k], NULL, NULL, NULL) && !lv[k].samples) {
            for (uint32_t j = 0; j < k; j++) srsw_signal_free(NULL, &lv[j], NULL, 0);
            fclose(f);
            return -1;
        }
    }
    for (uint32_t i = 0; i < lv[0].length; i++) {
        double x = lv[0].samples[(size_t)i * lv[0].channels], y = lv[0].samples[(size_t)i * lv[0].channels + 1];
        x0 = x < x0 ? x : x0; x1 = x > x1 ? x : x1;
        y0 = y < y0 ? y : y0; y1 = y > y1 ? y : y1;
    }
    double w = x1 - x0 + 1, h = y1 - y0 + 1, m = 0.05 * (w > h ? w : h);
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"%g %g %g %g\" width=\"800\" height=\"%g\">\n",
            x0 - m, -(y1 + m), w + 2 * m, h + 2 * m, 800 * (h + 2 * m) / (w + 2 * m));
    for (uint32_t k = levels + 1; k-- > 0;) {
        const srsw_signal *s = &lv[k];
        int shade = levels ? (int)(200 * k / levels) : 0;
        uint32_t np = s->pieces ? s->pieces : 1;
        for (uint32_t p = 0; p < np; p++) {
            uint32_t a = s->pieces ? s->piece_start[p] : 0, b = s->pieces && p + 1 < np ? s->piece_start[p + 1] : s->length;
            fprintf(f, "<%s fill=\"none\" stroke=\"rgb(%d,%d,255)\" stroke-width=\"%g\" points=\"", closed ? "polygon" : "polyline",
                    shade, shade, (w > h ? w : h) / 400);
            for (uint32_t i = a; i < b; i++)
                fprintf(f, "%d,%d ", s->samples[(size_t)i * s->channels], -s->samples[(size_t)i * s->channels + 1]);
            fprintf(f, "\"/>\n");
        }
    }
    fprintf(f, "</svg>\n");
    for (uint32_t k = 0; k <= levels; k++) srsw_signal_free(NULL, &lv[k], NULL, 0);
    return fclose(f) ? -1 : 0;
}

/* The decoded signal as an io_signal: the layout item's file when the
 * full signal is there, else a plain CSV (WAV for .wav) of the same grid. */
static int to_io(const srsw_signal *d, const srsw_metadata *meta, size_t nmeta, int full, io_signal *s,
                 char *err, size_t errlen) {
    io_signal t;
    int have = !find_layout(meta, nmeta, &t, err, errlen);
    if (have && full && t.channels == d->channels && t.length == d->length) { *s = t; }
    else {
        io_signal_init(s);
        if (io_signal_alloc(s, d->channels, d->length, "output", err, errlen)) { if (have) io_signal_free(&t); return -1; }
        s->format = have ? t.format : IO_SIG_CSV;
        for (uint32_t c = 0; c < d->channels; c++) {
            s->ch[c].decimals = have ? t.ch[c].decimals : 0;
            s->ch[c].pcm_bits = have ? t.ch[c].pcm_bits : (d->bit_depth <= 16 ? 16 : 32);
            s->ch[c].pcm_unsigned = have ? t.ch[c].pcm_unsigned : 0;
        }
        if (s->format == IO_SIG_WAV)
            io_wav_info_init(&s->wav, have ? t.wav.sample_rate : 44100, d->channels, s->ch[0].pcm_bits);
        if (d->pieces) {
            s->curve_dims = d->channels >= 3 && have && t.curve_dims == 3 ? 3 : 2;
            s->contour_count = d->pieces;
            s->contour_start = malloc(d->pieces * sizeof *s->contour_start);
            if (!s->contour_start) { if (have) io_signal_free(&t); return -1; }
            memcpy(s->contour_start, d->piece_start, d->pieces * sizeof *s->contour_start);
        }
        if (have) {
            s->step = t.step;
            memcpy(s->step_offset, t.step_offset, sizeof s->step_offset);
            io_signal_free(&t);
        }
    }
    int64_t bias = s->format == IO_SIG_WAV && s->ch[0].pcm_unsigned ? 128 : 0, g = s->step > 1 ? s->step : 1;
    for (uint32_t i = 0; i < d->length; i++)
        for (uint32_t c = 0; c < d->channels; c++)
            s->ch[c].samples[i] = g * d->samples[(size_t)i * d->channels + c] + (g > 1 ? s->step_offset[c] : 0) + bias;
    return 0;
}

static int dec_usage(const char *fmt, const char *arg) {
    fprintf(stderr, "rswdec: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nusage: rswdec IN.rsw -o OUT.wav|OUT.csv [--level K] [--bytes N] [--svg FILE] [--strict]\n"
                    "       rswdec --info IN.rsw      (signal and curve files; see rswdec --help)\n");
    return S_EXIT_USAGE;
}

int rswdec_signal_main(int argc, char **argv, const uint8_t *data, size_t size) {
    const char *outp = NULL, *svg = NULL;
    int info = 0, strict = 0, have_in = 0;
    long level = 0, bytes = -1;
    srsw_decode_options dopt;   /* max_pixels bounds channels x length */
    srsw_decode_options_default(&dopt);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && v) { outp = v; i++; }
        else if (!strcmp(a, "--level") && v) {
            if (cli_parse_long(v, 0, 16, &level)) return dec_usage("bad level '%s' (0..16)", v);
            i++;
        }
        else if (!strcmp(a, "--bytes") && v) {
            if (cli_parse_long(v, 0, LONG_MAX, &bytes)) return dec_usage("bad byte count '%s'", v);
            i++;
        }
        else if (!strcmp(a, "--max-pixels") && v) {
            long mp;
            if (cli_parse_long(v, 0, LONG_MAX, &mp)) return dec_usage("bad --max-pixels '%s'", v);
            dopt.max_pixels = (uint64_t)mp;
            i++;
        }
        /* the image decoder's: signals decode on one thread, in C */
        else if ((!strcmp(a, "--threads") || !strcmp(a, "--cpu")) && v) i++;
        else if (!strcmp(a, "-v") || !strcmp(a, "--verbose")) {}
        else if (!strcmp(a, "--svg") && v) { svg = v; i++; }
        else if (!strcmp(a, "--info")) info = 1;
        else if (!strcmp(a, "--strict")) strict = 1;
        else if (a[0] != '-' && !have_in) have_in = 1;
        else return dec_usage("'%s' is not an option for signal and curve files", a);
    }
    if (!outp && !info && !svg) return dec_usage("%s", "an output is needed (-o FILE, --svg FILE or --info)");
    if (bytes >= 0 && (size_t)bytes < size) size = (size_t)bytes;
    srsw_signal d;
    srsw_signal_info in;
    srsw_metadata *meta = NULL;
    size_t nmeta = 0;
    int rc = srsw_signal_decode(data, size, (uint32_t)level, &dopt, NULL, &d, &in, &meta, &nmeta);
    if (rc == SRSW_EINVAL && level > 0) {   /* a level the file does not have? */
        srsw_signal_info in0;
        srsw_signal d0;
        int r0 = srsw_signal_decode(data, size, 0, &dopt, NULL, &d0, &in0, NULL, NULL);
        srsw_signal_free(NULL, &d0, NULL, 0);
        if (r0 == SRSW_OK || d0.samples) {
            srsw_signal_free(NULL, &d, meta, nmeta);
            fprintf(stderr, "rswdec: --level %ld: the file has levels 0..%u%s\n", level, in0.levels,
                    in0.block_length ? " (a predictive file: level 0 only)" : "");
            return S_EXIT_USAGE;
        }
    }
    char err[512] = "";
    io_signal lay;
    int have_lay = (rc == SRSW_OK || d.samples) && !find_layout(meta, nmeta, &lay, err, sizeof err);
    if (info && (rc == SRSW_OK || d.samples)) print_info(&in, have_lay ? &lay : NULL);
    if (have_lay) io_signal_free(&lay);
    err[0] = 0;
    if (!d.samples) { fprintf(stderr, "rswdec: %s\n", srsw_strerror(rc)); srsw_signal_free(NULL, &d, meta, nmeta); return S_EXIT_INPUT; }
    int status = rc && (outp || svg) ? S_EXIT_PARTIAL : S_EXIT_OK;   /* --info alone: 0, as for images */
    if (rc) fprintf(stderr, "rswdec: warning: %s: decoded what came before\n", srsw_strerror(rc));
    if (rc && strict) status = S_EXIT_INPUT;
    if (status != S_EXIT_INPUT && svg && in.channels < 2) fprintf(stderr, "rswdec: warning: --svg needs x and y: one channel, no SVG written\n");
    if (status != S_EXIT_INPUT && svg && in.channels >= 2 &&
        write_svg(svg, data, size, in.levels, in.closed)) { fprintf(stderr, "rswdec: cannot write %s\n", svg); status = S_EXIT_OUTPUT; }
    if (status != S_EXIT_INPUT && outp) {
        io_signal s;
        if (to_io(&d, meta, nmeta, level == 0 && !rc, &s, err, sizeof err) || io_write_signal(outp, &s, err, sizeof err)) {
            fprintf(stderr, "rswdec: %s\n", err[0] ? err : "cannot write the output");
            status = S_EXIT_OUTPUT;
        }
        io_signal_free(&s);
    }
    srsw_signal_free(NULL, &d, meta, nmeta);
    return status;
}
