/* rswenc - encode a PNG or PNM image into an .rsw file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "signal_cli.h"
#include "image_io.h"
#include "srsw.h"

enum {
    EXIT_OK = 0,
    EXIT_USAGE = 1,
    EXIT_INPUT = 2,
    EXIT_ENCODE = 3,
    EXIT_OUTPUT = 4
};

/* cli_parse_args result: --help or --version was printed */
#define DONE 1000

static const char *prog = "rswenc";

/* Rows read and handed to the encoder at a time: about this many bytes. */
#define ROWS_BYTES ((size_t)1 << 20)

enum {
    O_OUTPUT, O_QUALITY, O_MAX_ERROR, O_LOSSLESS, O_LEVELS, O_TILE,
    O_THREADS, O_CPU, O_FAST, O_COORDS, O_FILTER, O_VERBOSE, O_STRIP, O_PSNR, O_HELP, O_VERSION,
    O_COUNT
};

static const cli_option options[O_COUNT] = {
    [O_OUTPUT] = {"output", 'o', "FILE",
                  "write the .rsw file to FILE (required unless --psnr)"},
    [O_QUALITY] = {"quality", 'q', "N",
                   "lossy quality 1..100 (default 75); ignored with\n"
                   "--max-error or --lossless"},
    [O_MAX_ERROR] = {"max-error", 0, "D",
                     "error-bounded coding: every decoded sample is within\n"
                     "D (integer >= 0) of the source, in the units of the\n"
                     "input file's samples"},
    [O_LOSSLESS] = {"lossless", 0, NULL,
                    "bit-exact coding (same as --max-error 0)"},
    [O_LEVELS] = {"levels", 0, "N",
                  "pyramid levels, 0 = automatic (default), up to 16"},
    [O_TILE] = {"tile", 0, "N",
                "tile edge in samples, 16..65535 (default: library's)"},
    [O_THREADS] = {"threads", 0, "N", "worker threads, 0 = all cores (default)"},
    [O_CPU] = CLI_CPU_OPTION,
    [O_FAST] = {"fast", 0, NULL,
                "bounded files (--max-error, --lossless): one base step\n"
                "instead of trials of four on a sample: 10-40 % faster,\n"
                "files larger (much larger for graphics and depth maps)"},
    [O_COORDS] = {"coords", 0, "C",
                  "'ortho' (orthonormal, default) or 'paper' coordinates"},
    [O_FILTER] = {"filter", 0, "R",
                  "subdivision rule: 'cubic' (open cubic B-spline,\n"
                  "default), 'chaikin' or 'faber' (open; no SIMD: slower)"},
    [O_VERBOSE] = {"verbose", 'v', NULL,
                   "report input size, output bytes, bits per pixel,\n"
                   "encode time, the kernels that ran and the certified\n"
                   "bound on standard error"},
    [O_STRIP] = {"strip", 0, NULL,
                 "do not store the input's metadata (the sample layout\n"
                 "that exact decoding needs is stored all the same)"},
    [O_PSNR] = {"psnr", 0, NULL,
                "decode the result and report the PSNR over all\n"
                "channels and the maximum absolute error against the\n"
                "samples of the input file (stderr)"},
    [O_HELP] = {"help", 'h', NULL, "show this help and exit"},
    [O_VERSION] = {"version", 0, NULL, "show the version and exit"},
};

static void usage(FILE *f)
{
    fprintf(f,
"Usage: rswenc [options] INPUT -o OUTPUT\n"
"Encode a PNG or PNM/PAM image (format detected from its contents) into an\n"
".rsw file.  INPUT or OUTPUT '-' means standard input / standard output.\n"
"\n"
"Options:\n");
    cli_print_options(f, options, O_COUNT);
    fprintf(f,
"\n"
"Signals and curves: a .wav, .csv or .tsv INPUT, or any of --curve, --closed,\n"
"--filter dlg, --method, --max-distance, selects them (WAV: PCM 8/16/24/32-bit;\n"
"CSV: a header row, numeric columns are the channels).  They take -o (not\n"
"--output), -q, --lossless and --max-error D, where D may have decimals and\n"
"is in the input's own units (sample values; numbers as the CSV writes them);\n"
"other image options are refused.  And:\n"
"      --curve         a CSV of points: x, y[, z] and an optional 'contour'\n"
"      --closed        closed (periodic) curves; implies --curve\n"
"      --filter R      cubic (default), chaikin, faber, dlg (--closed only)\n"
"      --coords C      auto (default: orthonormal for lossy files, the smaller\n"
"                      of both for bounded ones), paper, ortho\n"
"      --method M      bounded and lossless files: auto (default: the smaller),\n"
"                      pyramid (decodable at every level), predict\n"
"      --levels N      pyramid levels 1..16 (default: as many as fit)\n"
"      --tile N        samples per tile of a signal, 16 or more (default 65536)\n"
"      --max-distance D\n"
"                      curves, instead of -q/--max-error/--lossless: every\n"
"                      input point within distance D (input units) of the\n"
"                      decoded polyline, which may hold fewer points\n"
"See rswenc(1), SIGNALS AND CURVES.\n"
"\n"
"Metadata of a PNG input (ICC profile, EXIF, XMP, text) is stored in the\n"
".rsw file.  So is how the samples map to the input's (PNG sBIT, 16-bit\n"
"containers, PNM maxval), so that rswdec writes them back exactly.\n"
"\n"
"The input is read row by row and coded one tile row at a time, so it\n"
"never has to be in memory whole (PNM, non-interlaced PNG, standard input\n"
"too): memory is about one tile row of samples plus the coded file.\n"
"Interlaced PNG, PNG with an sBIT below the sample depth (whether the\n"
"samples reduce exactly needs all of them) and --psnr read the whole image\n"
"first.  The file is written only once every tile is coded.\n"
"\n"
"A regular OUTPUT is replaced only once the whole new file has been\n"
"written (a symbolic link is followed to the regular file it names, which\n"
"is replaced; the mode, and for root the owner, are kept).  A character\n"
"device or FIFO (-o /dev/null, a named pipe) is written into as it is.\n"
"Refused: directories, block devices, sockets, files with other hard\n"
"links, and the input itself.\n"
"\n"
"Exit status:\n"
"  0  success\n"
"  1  usage error (bad option or value)\n"
"  2  cannot read or parse the input image\n"
"  3  encoding failed\n"
"  4  cannot write the output (or standard output, for --help/--version)\n");
}

typedef struct enc_args {
    const char *input, *output;
    int verbose, want_psnr, strip;
    int quality, max_error, levels, tile, threads, coords, filter, cpu, fast;
} enc_args;

static int set_number(const char *what, const char *v, long min, long max,
                      int *out)
{
    long n;
    if (cli_parse_long(v, min, max, &n))
        return cli_usage_error(prog, "%s must be an integer %ld..%ld, not '%s'",
                               what, min, max, v);
    *out = (int)n;
    return 0;
}

static int set_max_error(enc_args *a, const char *v, int lossless)
{
    int d = 0;
    if (!lossless && set_number("max-error", v, 0, 65535, &d))
        return EXIT_USAGE;
    if (a->max_error >= 0 && a->max_error != d)
        return cli_usage_error(prog, "conflicting --max-error/--lossless "
                               "(%d and %d)", a->max_error, d);
    a->max_error = d;
    return 0;
}

static int set_operand(const char **slot, const char *what, const char *v)
{
    if (*slot)
        return cli_usage_error(prog, "more than one %s given ('%s')", what, v);
    if (!*v)
        return cli_usage_error(prog, "empty %s file name", what);
    *slot = v;
    return 0;
}

static int on_option(void *user, int opt, const char *v)
{
    enc_args *a = user;
    switch (opt) {
    case CLI_OPERAND: return set_operand(&a->input, "input", v);
    case O_OUTPUT: return set_operand(&a->output, "output", v);
    case O_QUALITY: return set_number("quality", v, 1, 100, &a->quality);
    case O_MAX_ERROR: return set_max_error(a, v, 0);
    case O_LOSSLESS: return set_max_error(a, v, 1);
    case O_LEVELS: return set_number("levels", v, 0, 16, &a->levels);
    case O_TILE: return set_number("tile", v, 16, 65535, &a->tile);
    case O_THREADS: return set_number("threads", v, 0, 1024, &a->threads);
    case O_VERBOSE: a->verbose = 1; return 0;
    case O_STRIP: a->strip = 1; return 0;
    case O_PSNR: a->want_psnr = 1; return 0;
    case O_CPU: return cli_parse_cpu(prog, v, &a->cpu);
    case O_FAST: a->fast = 1; return 0;
    case O_COORDS:
        if (strcmp(v, "paper") == 0 || strcmp(v, "ortho") == 0 ||
            strcmp(v, "orthonormal") == 0) {
            a->coords = strcmp(v, "paper") != 0;
            return 0;
        }
        return cli_usage_error(prog, "coords must be 'paper' or 'ortho', not "
                               "'%s'", v);
    case O_FILTER:
        a->filter = !strcmp(v, "cubic") ? SRSW_RULE_CUBIC : !strcmp(v, "chaikin") ? SRSW_RULE_CHAIKIN
                  : !strcmp(v, "faber") ? SRSW_RULE_FABER : -1;
        if (a->filter > 0)
            return 0;
        return cli_usage_error(prog, "an image's filter is 'cubic', 'chaikin' or 'faber', not '%s' "
                               "(dlg is a closed rule, for curves: --closed)", v);
    case O_HELP: usage(stdout); return DONE;
    default:
        cli_print_version("rswenc", "rsw format version");
        return DONE;
    }
}

static int parse_args(int argc, char **argv, enc_args *a)
{
    int r;
    memset(a, 0, sizeof *a);
    a->quality = a->max_error = a->levels = a->tile = -1;
    a->threads = a->coords = -1;
    a->cpu = SRSW_CPU_AUTO;
    r = cli_parse_args(argc, argv, prog, options, O_COUNT, on_option, a);
    if (r == DONE)
        return cli_finish_stdout(prog) ? EXIT_OUTPUT : DONE;
    if (r)
        return r;
    if (!a->input)
        return cli_usage_error(prog, "no input file given");
    if (!a->output && !a->want_psnr)
        return cli_usage_error(prog, "no output file given (use -o FILE, '-' "
                               "for standard output)");
    return 0;
}

static void print_warning(const char *msg)
{
    fprintf(stderr, "%s: warning: %s\n", prog, msg);
}

/* ---- encoding ------------------------------------------------------------ */

/* The metadata to store: the input's (none with --strip) and the sample
 * layout item when the samples need one.  *out is malloc'd; its items point
 * into in and into text. */
static int meta_to_store(const io_image *in, int strip, char *text,
                         size_t cap, srsw_metadata **out, size_t *count)
{
    size_t n = strip ? 0 : in->meta_count;
    srsw_metadata *m = calloc(n + 1, sizeof *m);
    *out = m;
    *count = n;
    if (!m)
        return -1;
    if (n)
        memcpy(m, in->meta, n * sizeof *m);
    if (io_layout_needs_item(&in->layout)) {
        if (io_layout_format(&in->layout, text, cap))
            return -1;
        m[n].kind = SRSW_META_TEXT;
        strcpy(m[n].name, IO_LAYOUT_KEY);
        m[n].data = (const uint8_t *)text;
        m[n].size = strlen(text);
        *count = n + 1;
    }
    return 0;
}

static void set_encode_options(const enc_args *a, const io_image *in,
                               srsw_encode_options *opt)
{
    srsw_encode_options_default(opt);
    if (a->quality >= 0)
        opt->quality = a->quality;
    if (a->max_error >= 0) /* the bound is in file units: the coded one */
        opt->max_error = (int)io_layout_coded_bound(&in->layout,
                                                    (uint32_t)a->max_error);
    if (a->levels >= 0)
        opt->levels = a->levels;
    if (a->tile >= 0)
        opt->tile_size = a->tile;
    if (a->threads >= 0)
        opt->threads = a->threads;
    if (a->coords >= 0)
        opt->coords = a->coords;
    opt->filter = a->filter;
    opt->cpu = a->cpu;
    opt->effort = a->fast ? SRSW_EFFORT_FAST : 0;
}

/* Where the coded file goes: the output file as it comes (replaced only
 * once complete), and for --psnr a copy in memory. */
typedef struct enc_sink {
    cli_outfile *out;    /* NULL: not written as it comes */
    uint8_t *copy;       /* --psnr: the whole file */
    size_t size, cap;
    int failed;          /* a message is in err */
    char err[512];
} enc_sink;

static int sink_write(void *user, const uint8_t *data, size_t size)
{
    enc_sink *k = user;
    if (k->out && cli_out_write(k->out, data, size, k->err, sizeof k->err)) {
        k->failed = 1;
        return -1;
    }
    if (k->cap) {
        if (size > k->cap - k->size) {
            size_t nc = k->cap;
            uint8_t *nb;
            while (nc - k->size < size)
                nc *= 2;
            nb = realloc(k->copy, nc);
            if (!nb) {
                snprintf(k->err, sizeof k->err, "out of memory");
                k->failed = 1;
                return -1;
            }
            k->copy = nb;
            k->cap = nc;
        }
        memcpy(k->copy + k->size, data, size);
    }
    k->size += size;
    return 0;
}

/* Every row of the input into the encoder, a few at a time.  0, or an exit
 * status after a message (the input's, or the encoder's). */
static int push_image(const enc_args *a, io_reader *rd, srsw_encoder *enc)
{
    const srsw_image *shape = &io_reader_image(rd)->img;
    size_t rb = srsw_image_row_bytes(shape->width, shape->channels,
                                     shape->bit_depth);
    uint32_t step = rb < ROWS_BYTES ? (uint32_t)(ROWS_BYTES / rb) : 1, y;
    uint8_t *rows = malloc(rb * (step < shape->height ? step : shape->height));
    char err[512];
    int st = 0, r;
    if (!rows) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return EXIT_ENCODE;
    }
    for (y = 0; y < shape->height && !st; y += step) {
        uint32_t k = shape->height - y < step ? shape->height - y : step;
        if (io_reader_rows(rd, rows, rb, k, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", prog, err);
            st = EXIT_INPUT;
        } else if ((r = srsw_encoder_push_rows(enc, rows, rb, k)) != SRSW_OK) {
            fprintf(stderr, "%s: encoding %s failed: %s\n", prog,
                    cli_input_name(a->input), srsw_strerror(r));
            st = EXIT_ENCODE;
        }
    }
    free(rows);
    if (!st && io_reader_finish(rd, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        st = EXIT_INPUT;
    }
    return st;
}

/* The metadata the input carried (all of it is known once its last rows
 * are read) and the layout item, into the encoder. */
static int add_metadata(const enc_args *a, const io_image *in,
                        srsw_encoder *enc)
{
    srsw_metadata *meta;
    size_t count, i;
    char text[96];
    int r = SRSW_OK;
    if (meta_to_store(in, a->strip, text, sizeof text, &meta, &count))
        r = SRSW_ENOMEM;
    for (i = 0; i < count && r == SRSW_OK; i++)
        r = srsw_encoder_add_metadata(enc, &meta[i]);
    free(meta);
    if (r != SRSW_OK)
        fprintf(stderr, "%s: encoding %s failed: %s\n", prog,
                cli_input_name(a->input), srsw_strerror(r));
    return r == SRSW_OK ? 0 : EXIT_ENCODE;
}

/* The file, once every tile is coded, into the sink. */
static int finish(const enc_args *a, srsw_encoder *enc, enc_sink *sink,
                  srsw_encode_stats *stats)
{
    int r;
    memset(stats, 0, sizeof *stats);
    stats->certified_bound = -1;
    r = srsw_encoder_finish(enc, sink_write, sink, stats);
    if (r == SRSW_OK)
        return 0;
    if (sink->failed) {
        fprintf(stderr, "%s: %s\n", prog, sink->err);
        return EXIT_OUTPUT;
    }
    fprintf(stderr, "%s: encoding %s failed: %s\n", prog,
            cli_input_name(a->input), srsw_strerror(r));
    return EXIT_ENCODE;
}

/* Read, encode and write, the rows going through as they are read. */
static int encode(const enc_args *a, io_reader *rd, enc_sink *sink,
                  srsw_encode_stats *stats)
{
    const io_image *in = io_reader_image(rd);
    srsw_encode_options opt;
    srsw_encoder *enc;
    int r, st;
    set_encode_options(a, in, &opt);
    if (a->verbose && a->max_error > 0 && opt.max_error != a->max_error)
        fprintf(stderr, "%s: --max-error %d in the input's units is %d in "
                "the coded %u-bit samples\n", prog, a->max_error,
                opt.max_error, in->img.bit_depth);
    r = srsw_encoder_create(in->img.width, in->img.height, in->img.channels,
                            in->img.bit_depth, &opt, NULL, &enc);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: encoding %s failed: %s\n", prog,
                cli_input_name(a->input), srsw_strerror(r));
        return EXIT_ENCODE;
    }
    st = push_image(a, rd, enc);
    if (!st)
        st = add_metadata(a, in, enc);
    if (!st)
        st = finish(a, enc, sink, stats);
    srsw_encoder_destroy(enc);
    return st;
}

/* ---- --psnr ---------------------------------------------------------------- */

/* Decode rsw and restore the file's samples: what rswdec would write. */
static int decode_to_file_samples(const enc_args *a, const io_image *in,
                                  const uint8_t *rsw, size_t rsw_size,
                                  srsw_image *out)
{
    srsw_decode_options dopt;
    srsw_image dec;
    int r;
    srsw_decode_options_default(&dopt);
    if (a->threads >= 0)
        dopt.threads = a->threads;
    dopt.cpu = a->cpu;
    memset(&dec, 0, sizeof dec);
    r = srsw_decode(rsw, rsw_size, &dopt, NULL, 0, &dec);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: decoding the result for --psnr failed: %s\n",
                prog, srsw_strerror(r));
        return -1;
    }
    r = io_layout_restore(&in->layout, &dec, out);
    srsw_free(NULL, dec.pixels);
    if (r)
        fprintf(stderr, "%s: out of memory for --psnr\n", prog);
    return r;
}

static int report_psnr(const enc_args *a, const io_image *in,
                       const uint8_t *rsw, size_t rsw_size)
{
    const srsw_image *src = io_image_file_samples(in);
    srsw_image dec;
    double psnr = 0;
    uint32_t maxe = 0;
    int r;
    if (decode_to_file_samples(a, in, rsw, rsw_size, &dec))
        return EXIT_ENCODE;
    r = cli_psnr(src, &dec, in->layout.maxval, &psnr, &maxe);
    free(dec.pixels);
    if (r) {
        fprintf(stderr, "%s: the decoded image does not have the shape of "
                "the source\n", prog);
        return EXIT_ENCODE;
    }
    if (isinf(psnr))
        fprintf(stderr, "%s: PSNR inf dB (identical), max abs error 0\n", prog);
    else
        fprintf(stderr, "%s: PSNR %.2f dB over all channels (peak %u), max "
                "abs error %u\n", prog, psnr, in->layout.maxval, maxe);
    if (a->max_error >= 0 && maxe > (uint32_t)a->max_error) {
        fprintf(stderr, "%s: error bound violated: max abs error %u > %d\n",
                prog, maxe, a->max_error);
        return EXIT_ENCODE;
    }
    return 0;
}

/* ---- main ------------------------------------------------------------------ */

static int open_input(const enc_args *a, io_reader **rd)
{
    char err[512];
    io_set_warning_handler(print_warning);
    /* --psnr compares with the samples read: it holds the image */
    if (io_reader_open(rd, a->input, a->want_psnr, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_INPUT;
    }
    /* fail before encoding when the output cannot be written */
    if (a->output && cli_check_output(a->output, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        io_reader_free(*rd);
        return EXIT_OUTPUT;
    }
    return 0;
}

static void report_input(const enc_args *a, const io_image *in)
{
    char text[96] = "";
    if (io_layout_needs_item(&in->layout))
        io_layout_format(&in->layout, text, sizeof text);
    fprintf(stderr, "%s: input %s: %ux%u, %u channel%s, %u-bit, %s, %zu "
            "metadata item%s%s%s\n", prog, strcmp(a->input, "-") == 0 ?
            "(stdin)" : a->input, in->img.width, in->img.height,
            in->img.channels, in->img.channels == 1 ? "" : "s",
            in->img.bit_depth, io_format_name(in->format), in->meta_count,
            in->meta_count == 1 ? "" : "s", text[0] ? ", samples " : "", text);
}

static void report_output(const enc_args *a, const io_image *in,
                          size_t rsw_size, const srsw_encode_stats *stats,
                          double seconds)
{
    double pixels = (double)in->img.width * (double)in->img.height;
    fprintf(stderr, "%s: output %s: %zu bytes, %.4f bpp\n", prog,
            !a->output ? "(none)" : strcmp(a->output, "-") == 0 ? "(stdout)"
                                                                : a->output,
            rsw_size, pixels > 0 ? (double)rsw_size * 8.0 / pixels : 0.0);
    fprintf(stderr, "%s: encode time %.3f s\n", prog,
            stats->seconds > 0 ? stats->seconds : seconds);
    fprintf(stderr, "%s: thread time: transform %.3f s, entropy %.3f s, bound %.3f s\n", prog,
            stats->transform_seconds, stats->entropy_seconds, stats->bound_seconds);
    cli_report_kernels(prog, a->cpu);
    if (stats->certified_bound >= 0)
        fprintf(stderr, "%s: certified bound: every sample within %u of the "
                "source (in the input's units; %g in the coded samples)\n",
                prog, io_layout_file_error(&in->layout,
                                           (uint32_t)ceil(stats->certified_bound)),
                stats->certified_bound);
}

/* --psnr: the file is kept in memory, checked, then written whole; else it
 * goes to the output as it is produced (a regular file is replaced only
 * once it is complete). */
static int run(const enc_args *a, io_reader *rd, srsw_encode_stats *stats,
               size_t *rsw_size)
{
    enc_sink sink;
    cli_outfile out;
    char err[512];
    int st;
    memset(&sink, 0, sizeof sink);
    if (a->want_psnr) {
        sink.cap = 65536;
        sink.copy = malloc(sink.cap);
        if (!sink.copy) {
            fprintf(stderr, "%s: out of memory\n", prog);
            return EXIT_ENCODE;
        }
    } else if (cli_out_open(&out, a->output, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_OUTPUT;
    } else {
        sink.out = &out;
    }
    st = encode(a, rd, &sink, stats);
    *rsw_size = sink.size;
    if (!st && a->want_psnr)
        st = report_psnr(a, io_reader_image(rd), sink.copy, sink.size);
    if (!st && a->want_psnr && a->output &&
        cli_write_file_atomic(a->output, sink.copy, sink.size, err, sizeof err))
        st = EXIT_OUTPUT;
    else if (!st && sink.out && cli_out_commit(&out, err, sizeof err))
        st = EXIT_OUTPUT;
    if (st == EXIT_OUTPUT && !sink.failed)
        fprintf(stderr, "%s: %s\n", prog, err);
    if (sink.out)
        cli_out_abort(&out);
    free(sink.copy);
    return st;
}

int main(int argc, char **argv)
{
    enc_args a;
    io_reader *rd;
    srsw_encode_stats stats;
    size_t rsw_size = 0;
    double t0;
    int status;

    if (rswenc_signal_wanted(argc, argv))   /* .wav / .csv inputs: signal_cli.c */
        return rswenc_signal_main(argc, argv);
    status = parse_args(argc, argv, &a);
    if (status)
        return status == DONE ? EXIT_OK : status;
    if ((status = open_input(&a, &rd)) != 0)
        return status;
    t0 = cli_now();
    status = run(&a, rd, &stats, &rsw_size);
    t0 = cli_now() - t0;
    if (!status && a.verbose) {
        report_input(&a, io_reader_image(rd));
        report_output(&a, io_reader_image(rd), rsw_size, &stats, t0);
    }
    io_reader_free(rd);
    return status;
}
