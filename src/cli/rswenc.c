/* rswenc - encode a PNG or PNM image into an .rsw file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"
#include "image_io.h"
#include "srsw.h"

enum {
    EXIT_OK = 0,
    EXIT_USAGE = 1,
    EXIT_INPUT = 2,
    EXIT_ENCODE = 3,
    EXIT_OUTPUT = 4
};

static const char *prog = "rswenc";

static void usage(FILE *f)
{
    fprintf(f,
"Usage: rswenc [options] INPUT -o OUTPUT\n"
"Encode a PNG or PNM/PAM image (format detected from its contents) into an\n"
".rsw file.  INPUT or OUTPUT '-' means standard input / standard output.\n"
"\n"
"Options:\n"
"  -o, --output FILE   write the .rsw file to FILE (required unless --psnr)\n"
"  -q, --quality N     lossy quality 1..100 (default 75); ignored with\n"
"                      --max-error or --lossless\n"
"      --max-error D   error-bounded coding: every decoded sample is within\n"
"                      D (integer >= 0) of the source\n"
"      --lossless      bit-exact coding (same as --max-error 0)\n"
"      --levels N      pyramid levels, 0 = automatic (default), up to 16\n"
"      --tile N        tile edge in samples, 16..65535 (default: library's)\n"
"      --threads N     worker threads, 0 = all cores (default)\n"
"      --coords C      'ortho' (orthonormal, default) or 'paper' coordinates\n"
"  -v, --verbose       report input size, output bytes, bits per pixel,\n"
"                      encode time and certified bound on standard error\n"
"      --strip         do not store the input's metadata\n"
"      --psnr          decode the result and report the PSNR over all\n"
"                      channels and the maximum absolute error (stderr)\n"
"  -h, --help          show this help and exit\n"
"      --version       show the version and exit\n"
"\n"
"Metadata of a PNG input (ICC profile, EXIF, XMP, text) is stored in the\n"
".rsw file.  An existing OUTPUT is replaced only once the whole new file\n"
"has been written.\n"
"\n"
"Exit status:\n"
"  0  success\n"
"  1  usage error (bad option or value)\n"
"  2  cannot read or parse the input image\n"
"  3  encoding failed\n"
"  4  cannot write the output\n");
}

static int usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "%s: ", prog);
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nTry '%s --help' for more information.\n", prog);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    const char *input = NULL, *output = NULL;
    int verbose = 0, want_psnr = 0, strip = 0;
    int quality = -1, max_error = -1, levels = -1, tile = -1;
    int threads = -1, coords = -1;
    int i, only_positional = 0;
    char err[512];
    io_image in;
    srsw_encode_options opt;
    srsw_encode_stats stats;
    uint8_t *rsw = NULL;
    size_t rsw_size = 0;
    double t0, t1;
    int r;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        long n;
        int m;
        if (only_positional || a[0] != '-' || strcmp(a, "-") == 0) {
            if (input)
                return usage_error("more than one input given ('%s')", a);
            input = a;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_positional = 1;
            continue;
        }
        if ((m = cli_match_opt(argc, argv, &i, "help", 'h', 0, &v)) == 1) {
            usage(stdout);
            return EXIT_OK;
        }
        if (m == -2)
            return usage_error("option '%s' takes no value", a);
        if ((m = cli_match_opt(argc, argv, &i, "version", 0, 0, &v)) == 1) {
            printf("rswenc %s (library %d.%d.%d, rsw format version %d)\n",
                   SRSW_VERSION_STRING, srsw_version() / 10000,
                   srsw_version() / 100 % 100, srsw_version() % 100,
                   SRSW_FORMAT_VERSION);
            return EXIT_OK;
        }
        if (m == -2)
            return usage_error("option '%s' takes no value", a);
        if ((m = cli_match_opt(argc, argv, &i, "output", 'o', 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a file name", a);
            if (output)
                return usage_error("more than one output given ('%s')", v);
            if (!*v)
                return usage_error("empty output file name%s", "");
            output = v;
        } else if ((m = cli_match_opt(argc, argv, &i, "quality", 'q', 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 1, 100, &n))
                return usage_error("quality must be an integer 1..100, not '%s'", v);
            quality = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "max-error", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, 65535, &n))
                return usage_error("max-error must be an integer 0..65535, not '%s'", v);
            if (max_error >= 0 && max_error != (int)n)
                return usage_error("conflicting --max-error/--lossless ('%s')", v);
            max_error = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "lossless", 0, 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            if (max_error > 0)
                return usage_error("--lossless conflicts with --max-error%s", "");
            max_error = 0;
        } else if ((m = cli_match_opt(argc, argv, &i, "levels", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, 16, &n))
                return usage_error("levels must be an integer 0..16, not '%s'", v);
            levels = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "tile", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 16, 65535, &n))
                return usage_error("tile must be an integer 16..65535, not '%s'", v);
            tile = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "threads", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, 1024, &n))
                return usage_error("threads must be an integer 0..1024, not '%s'", v);
            threads = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "coords", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (strcmp(v, "paper") == 0)
                coords = 0;
            else if (strcmp(v, "ortho") == 0 || strcmp(v, "orthonormal") == 0)
                coords = 1;
            else
                return usage_error("coords must be 'paper' or 'ortho', not '%s'", v);
        } else if ((m = cli_match_opt(argc, argv, &i, "verbose", 'v', 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            verbose = 1;
        } else if ((m = cli_match_opt(argc, argv, &i, "psnr", 0, 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            want_psnr = 1;
        } else if ((m = cli_match_opt(argc, argv, &i, "strip", 0, 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            strip = 1;
        } else {
            return usage_error("unknown option '%s'", a);
        }
    }
    if (!input)
        return usage_error("no input file given%s", "");
    if (!output && !want_psnr)
        return usage_error("no output file given (use -o FILE, '-' for "
                           "standard output)%s", "");

    /* read */
    if (io_read_image_path(input, &in, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_INPUT;
    }
    if (verbose)
        fprintf(stderr, "%s: input %s: %ux%u, %u channel%s, %u-bit, %s, "
                "%zu metadata item%s\n", prog,
                strcmp(input, "-") == 0 ? "(stdin)" : input, in.img.width,
                in.img.height, in.img.channels, in.img.channels == 1 ? "" : "s",
                in.img.bit_depth, io_format_name(in.format), in.meta_count,
                in.meta_count == 1 ? "" : "s");

    /* encode */
    srsw_encode_options_default(&opt);
    if (quality >= 0)
        opt.quality = quality;
    if (max_error >= 0)
        opt.max_error = max_error;
    if (levels >= 0)
        opt.levels = levels;
    if (tile >= 0)
        opt.tile_size = tile;
    if (threads >= 0)
        opt.threads = threads;
    if (coords >= 0)
        opt.coords = coords;
    memset(&stats, 0, sizeof stats);
    stats.certified_bound = -1;
    t0 = cli_now();
    r = srsw_encode(&in.img, &opt, strip ? NULL : in.meta, strip ? 0 : in.meta_count, NULL, &rsw,
                    &rsw_size, &stats);
    t1 = cli_now();
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: encoding %s failed: %s\n", prog,
                strcmp(input, "-") == 0 ? "standard input" : input,
                srsw_strerror(r));
        io_image_free(&in);
        return EXIT_ENCODE;
    }

    /* verify */
    if (want_psnr) {
        srsw_decode_options dopt;
        srsw_image dec;
        double psnr = 0;
        uint32_t maxe = 0;
        srsw_decode_options_default(&dopt);
        if (threads >= 0)
            dopt.threads = threads;
        memset(&dec, 0, sizeof dec);
        r = srsw_decode(rsw, rsw_size, &dopt, NULL, 0, &dec);
        if (r != SRSW_OK) {
            fprintf(stderr, "%s: decoding the result for --psnr failed: %s\n",
                    prog, srsw_strerror(r));
            srsw_free(NULL, rsw);
            io_image_free(&in);
            return EXIT_ENCODE;
        }
        if (cli_psnr(&in.img, &dec, &psnr, &maxe)) {
            fprintf(stderr, "%s: decoded image is %ux%u, %u channels, %u-bit; "
                    "source is %ux%u, %u channels, %u-bit\n", prog, dec.width,
                    dec.height, dec.channels, dec.bit_depth, in.img.width,
                    in.img.height, in.img.channels, in.img.bit_depth);
            srsw_free(NULL, dec.pixels);
            srsw_free(NULL, rsw);
            io_image_free(&in);
            return EXIT_ENCODE;
        }
        srsw_free(NULL, dec.pixels);
        if (isinf(psnr))
            fprintf(stderr, "%s: PSNR inf dB (identical), max abs error 0\n",
                    prog);
        else
            fprintf(stderr, "%s: PSNR %.2f dB over all channels, max abs "
                    "error %u\n", prog, psnr, maxe);
        if (max_error >= 0 && maxe > (uint32_t)max_error) {
            fprintf(stderr, "%s: error bound violated: max abs error %u > %d\n",
                    prog, maxe, max_error);
            srsw_free(NULL, rsw);
            io_image_free(&in);
            return EXIT_ENCODE;
        }
    }

    /* write */
    if (output) {
        if (cli_write_file_atomic(output, rsw, rsw_size, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", prog, err);
            srsw_free(NULL, rsw);
            io_image_free(&in);
            return EXIT_OUTPUT;
        }
    }
    if (verbose) {
        double pixels = (double)in.img.width * (double)in.img.height;
        fprintf(stderr, "%s: output %s: %zu bytes, %.4f bpp\n", prog,
                !output ? "(none)" : strcmp(output, "-") == 0 ? "(stdout)"
                                                              : output,
                rsw_size, pixels > 0 ? (double)rsw_size * 8.0 / pixels : 0.0);
        fprintf(stderr, "%s: encode time %.3f s\n", prog,
                stats.seconds > 0 ? stats.seconds : t1 - t0);
        if (stats.certified_bound >= 0)
            fprintf(stderr, "%s: certified bound: every sample within %g of "
                    "the source\n", prog, stats.certified_bound);
    }
    srsw_free(NULL, rsw);
    io_image_free(&in);
    return EXIT_OK;
}
