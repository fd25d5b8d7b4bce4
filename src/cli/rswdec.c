/* rswdec - decode an .rsw file (or any prefix of one) into PNG or PNM. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "cli_util.h"
#include "image_io.h"
#include "srsw.h"

enum {
    EXIT_OK = 0,
    EXIT_USAGE = 1,
    EXIT_INPUT = 2,
    EXIT_OUTPUT = 4,
    EXIT_TRUNCATED = 5
};

/* Piece size for --frames: small enough to see every level boundary. */
#define FRAME_PIECE 512

static const char *prog = "rswdec";

static void usage(FILE *f)
{
    fprintf(f,
"Usage: rswdec [options] INPUT -o OUTPUT\n"
"       rswdec --info INPUT\n"
"       rswdec --frames DIR INPUT\n"
"Decode an .rsw file, or any prefix of one, into an image.  INPUT or OUTPUT\n"
"'-' means standard input / standard output.  OUTPUT names ending in .pgm,\n"
".ppm, .pnm or .pam give PNM/PAM; anything else (and '-') gives PNG.\n"
"\n"
"Options:\n"
"  -o, --output FILE   write the decoded image to FILE\n"
"      --level K       render pyramid level K (0 = full size, default); each\n"
"                      level keeps the coarse control points of one reverse\n"
"                      subdivision step, (n+3)/2 of n samples per tile (n>=9)\n"
"      --bytes N       use only the first N bytes of the input\n"
"      --region X,Y,W,H  render only this rectangle, given in full-size\n"
"                      coordinates (clipped to the image; combines with\n"
"                      --level)\n"
"      --frames DIR    write DIR/frame_00.png, frame_01.png, ... : the image\n"
"                      each time one more level boundary of the progressive\n"
"                      file has arrived (the file is fed in small pieces);\n"
"                      frames are full size unless --level/--region are\n"
"                      given; -o is optional with --frames\n"
"      --strict        treat truncated input as an error (exit 2, no output)\n"
"      --info          print the header, certified bounds, metadata and the\n"
"                      chunk list to standard output; no -o needed\n"
"      --threads N     worker threads, 0 = all cores (default)\n"
"  -v, --verbose       report sizes and decode time on standard error\n"
"  -h, --help          show this help and exit\n"
"      --version       show the version and exit\n"
"\n"
"Metadata stored in the file (ICC profile, EXIF, XMP, text) is written to PNG\n"
"output.  A truncated file still decodes to the best image it holds; rswdec\n"
"then warns which levels were complete and exits with status 5.\n"
"\n"
"Exit status:\n"
"  0  success\n"
"  1  usage error (bad option or value, level or region out of range)\n"
"  2  input unreadable or corrupt (or truncated, with --strict)\n"
"  4  cannot write the output\n"
"  5  input was truncated; the image was decoded from what was there\n");
}

static int usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "%s: ", prog);
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nTry '%s --help' for more information.\n", prog);
    return EXIT_USAGE;
}

/* ---- --info ------------------------------------------------------------- */

static void print_escaped(FILE *f, const uint8_t *p, size_t n, size_t max)
{
    size_t i;
    for (i = 0; i < n && i < max; i++) {
        uint8_t c = p[i];
        if (c == '\n')
            fputs("\\n", f);
        else if (c == '\\')
            fputs("\\\\", f);
        else if (c == '"')
            fputs("\\\"", f);
        else if (c < 32 || c == 127)
            fprintf(f, "\\x%02x", c);
        else
            fputc(c, f);
    }
    if (n > max)
        fputs("...", f);
}

typedef struct chunk_list_ctx {
    size_t count;
    size_t bad;
} chunk_list_ctx;

static void print_chunk(void *user, const char type[4], uint64_t offset,
                        uint32_t length, int crc_ok)
{
    chunk_list_ctx *c = user;
    char t[17];
    int k, j = 0;
    for (k = 0; k < 4; k++) {
        unsigned char ch = (unsigned char)type[k];
        if (ch >= 33 && ch <= 126)
            t[j++] = (char)ch;
        else
            j += snprintf(t + j, sizeof t - (size_t)j, "\\x%02x", ch);
    }
    t[j] = '\0';
    printf("  %-6s offset %10llu  length %10lu  crc %s\n", t,
           (unsigned long long)offset, (unsigned long)length,
           crc_ok < 0 ? "truncated" : crc_ok ? "ok" : "BAD");
    c->count++;
    if (!crc_ok)
        c->bad++;
}

static void print_info(const char *name, const uint8_t *data, size_t size,
                       const srsw_decoder *dec, const srsw_info *info)
{
    size_t nmeta = srsw_decoder_metadata_count(dec), i;
    chunk_list_ctx cl = {0, 0};
    int r;
    uint32_t k;

    printf("file: %s (%zu bytes)\n", name, size);
    printf("format version: %u\n", info->format_version);
    printf("size: %ux%u\n", info->width, info->height);
    printf("channels: %u (%s)\n", info->channels,
           info->channels == 1 ? "gray" : info->channels == 2 ? "gray+alpha"
           : info->channels == 3 ? "RGB" : info->channels == 4 ? "RGBA" : "?");
    printf("bit depth: %u\n", info->bit_depth);
    printf("colour transform: %u (%s)\n", info->colour_transform,
           info->colour_transform == 0 ? "none"
           : info->colour_transform == 1 ? "YCoCg-R" : "unknown");
    printf("tile size: %u (%ux%u tiles)\n", info->tile_size, info->tiles_x,
           info->tiles_y);
    printf("levels: %u\n", info->levels);
    printf("filter: %u (%s)\n", info->filter_id,
           info->filter_id == 1 ? "open cubic B-spline reverse subdivision"
                                : "unknown");
    printf("coordinates: %u (%s)\n", info->coords,
           info->coords == 0 ? "paper" : info->coords == 1 ? "orthonormal"
                                                           : "unknown");
    if (info->quality >= 0)
        printf("quality: %d\n", info->quality);
    else
        printf("quality: unknown\n");
    if (info->max_error >= 0)
        printf("certified max error: %d\n", info->max_error);
    else
        printf("certified max error: none (not error-bounded)\n");
    {
        /* level_bound[k]: bound once k level boundaries are complete; print
           up to the last known one. */
        int last = -1;
        for (k = 0; k < 18; k++)
            if (info->level_bound[k] >= 0)
                last = (int)k;
        if (last >= 0) {
            printf("certified bound after k complete segments:");
            for (k = 0; (int)k <= last; k++) {
                if (info->level_bound[k] >= 0)
                    printf(" %u:%d", k, info->level_bound[k]);
                else
                    printf(" %u:-", k);
            }
            printf("\n");
        }
    }
    if (info->complete)
        printf("progress: complete (%u of %u segments)\n",
               info->levels_complete, info->segments);
    else
        printf("progress: TRUNCATED: %u of %u segments complete, %u tiles "
               "complete in the next segment\n",
               info->levels_complete, info->segments,
               info->tiles_complete_next);
    printf("metadata: %zu item%s\n", nmeta, nmeta == 1 ? "" : "s");
    for (i = 0; i < nmeta; i++) {
        srsw_metadata m;
        if (srsw_decoder_metadata(dec, i, &m) != SRSW_OK)
            continue;
        printf("  [%zu] %s", i, io_meta_kind_name(m.kind));
        if (m.name[0]) {
            printf(" \"");
            print_escaped(stdout, (const uint8_t *)m.name, strlen(m.name), 79);
            printf("\"");
        }
        printf(", %zu bytes", m.size);
        if ((m.kind == SRSW_META_TEXT) && m.data) {
            printf(": \"");
            print_escaped(stdout, m.data, m.size, 60);
            printf("\"");
        }
        printf("\n");
    }
    printf("chunks:\n");
    r = srsw_list_chunks(data, size, print_chunk, &cl);
    if (r != SRSW_OK)
        printf("  (listing stopped: %s)\n", srsw_strerror(r));
    printf("chunk count: %zu%s\n", cl.count,
           cl.bad ? " (some with bad CRC)" : "");
}

/* ---- rendering ---------------------------------------------------------- */

typedef struct render_req {
    uint32_t level;
    uint32_t rx, ry, rw, rh; /* rw = rh = 0: whole image */
} render_req;

/* Render into a new buffer: 0 ok, else an exit status (message printed). */
static int render(srsw_decoder *dec, const srsw_info *info,
                  const render_req *rq, srsw_image *img)
{
    uint32_t w = 0, h = 0;
    size_t row;
    int r;
    memset(img, 0, sizeof *img);
    if (rq->level > info->levels) {
        fprintf(stderr, "%s: level %u out of range: the file has levels 0..%u\n",
                prog, rq->level, info->levels);
        return EXIT_USAGE;
    }
    if (rq->rw && (rq->rx >= info->width || rq->ry >= info->height)) {
        fprintf(stderr, "%s: region %u,%u,%u,%u lies outside the %ux%u image\n",
                prog, rq->rx, rq->ry, rq->rw, rq->rh, info->width,
                info->height);
        return EXIT_USAGE;
    }
    r = srsw_decoder_render_size(dec, rq->level, rq->rx, rq->ry, rq->rw,
                                 rq->rh, &w, &h);
    if (r == SRSW_EINVAL) {
        fprintf(stderr, "%s: level %u / region not valid for this %ux%u "
                "image: %s\n", prog, rq->level, info->width, info->height,
                srsw_strerror(r));
        return EXIT_USAGE;
    }
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: cannot render: %s\n", prog, srsw_strerror(r));
        return EXIT_INPUT;
    }
    row = srsw_image_row_bytes(w, info->channels, info->bit_depth);
    if (row == 0 || h == 0 || (size_t)h > SIZE_MAX / row) {
        fprintf(stderr, "%s: output %ux%u is too large\n", prog, w, h);
        return EXIT_INPUT;
    }
    img->pixels = malloc(row * h);
    if (!img->pixels) {
        fprintf(stderr, "%s: out of memory for a %ux%u image\n", prog, w, h);
        return EXIT_INPUT;
    }
    img->width = w;
    img->height = h;
    img->channels = info->channels;
    img->bit_depth = info->bit_depth;
    img->stride = row;
    r = srsw_decoder_render(dec, rq->level, rq->rx, rq->ry, rq->rw, rq->rh,
                            img);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: decoding failed: %s\n", prog, srsw_strerror(r));
        free(img->pixels);
        img->pixels = NULL;
        return EXIT_INPUT;
    }
    return 0;
}

/* Collect the decoder's metadata into an array (pointers stay the
 * decoder's). */
static srsw_metadata *get_metadata(const srsw_decoder *dec, size_t *count)
{
    size_t n = srsw_decoder_metadata_count(dec), i, k = 0;
    srsw_metadata *m;
    *count = 0;
    if (n == 0)
        return NULL;
    m = calloc(n, sizeof *m);
    if (!m)
        return NULL;
    for (i = 0; i < n; i++)
        if (srsw_decoder_metadata(dec, i, &m[k]) == SRSW_OK)
            k++;
    *count = k;
    return m;
}

static int make_dir(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (S_ISDIR(st.st_mode))
            return 0;
        fprintf(stderr, "%s: %s exists and is not a directory\n", prog, dir);
        return -1;
    }
    if (mkdir(dir, 0777) != 0) {
        fprintf(stderr, "%s: cannot create directory %s: %s\n", prog, dir,
                strerror(errno));
        return -1;
    }
    return 0;
}

static void print_truncation_warning(const srsw_info *info)
{
    fprintf(stderr,
            "%s: warning: decoded from truncated input: %u of %u "
            "segments complete, %u tile%s complete in the next segment; "
            "missing details are zero\n",
            prog, info->levels_complete, info->segments,
            info->tiles_complete_next,
            info->tiles_complete_next == 1 ? "" : "s");
}

/* Grow *data to hold len + n bytes and append. */
static int append(uint8_t **data, size_t *cap, size_t len, const uint8_t *p, size_t n)
{
    if (len + n > *cap) {
        size_t nc = *cap ? *cap : 65536;
        uint8_t *nd;
        while (nc < len + n)
            nc *= 2;
        nd = realloc(*data, nc);
        if (!nd)
            return -1;
        *data = nd;
        *cap = nc;
    }
    memcpy(*data + len, p, n);
    return 0;
}

/* One frame of --frames: the image after `info.levels_complete` segments. */
static int write_frame(srsw_decoder *dec, const srsw_info *info, const render_req *rq,
                       const char *dir, unsigned frame, size_t bytes, int verbose)
{
    char err[512], *path;
    size_t plen = strlen(dir) + 32;
    srsw_image fimg;
    int st = render(dec, info, rq, &fimg);
    if (st)
        return st;
    path = malloc(plen);
    if (!path) {
        free(fimg.pixels);
        fprintf(stderr, "%s: out of memory\n", prog);
        return EXIT_OUTPUT;
    }
    snprintf(path, plen, "%s%sframe_%02u.png", dir, dir[strlen(dir) - 1] == '/' ? "" : "/", frame);
    st = io_write_image(path, &fimg, NULL, 0, err, sizeof err);
    free(fimg.pixels);
    if (st) {
        fprintf(stderr, "%s: %s\n", prog, err);
        free(path);
        return EXIT_OUTPUT;
    }
    if (verbose)
        fprintf(stderr, "%s: %s: %u segments complete, after %zu bytes\n", prog, path,
                info->levels_complete, bytes);
    free(path);
    return 0;
}

int main(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *frames_dir = NULL;
    int verbose = 0, strict = 0, want_info = 0, threads = -1;
    long bytes_limit = -1;
    render_req rq;
    int i, only_positional = 0, r, status = EXIT_OK;
    char err[512];
    uint8_t *data = NULL;
    size_t size = 0, size_cap = 0;
    int stopped_early = 0;
    srsw_decode_options dopt;
    srsw_decoder *dec = NULL;
    srsw_info info;
    srsw_image img;
    srsw_metadata *meta = NULL;
    size_t meta_count = 0;
    double t0, t1;
    const char *in_name;

    memset(&rq, 0, sizeof rq);
    memset(&img, 0, sizeof img);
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
            printf("rswdec %s (library %d.%d.%d, reads rsw format up to "
                   "version %d)\n", SRSW_VERSION_STRING,
                   srsw_version() / 10000, srsw_version() / 100 % 100,
                   srsw_version() % 100, SRSW_FORMAT_VERSION);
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
        } else if ((m = cli_match_opt(argc, argv, &i, "level", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, 64, &n))
                return usage_error("level must be an integer >= 0, not '%s'", v);
            rq.level = (uint32_t)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "bytes", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, LONG_MAX, &n))
                return usage_error("bytes must be an integer >= 0, not '%s'", v);
            bytes_limit = n;
        } else if ((m = cli_match_opt(argc, argv, &i, "region", 0, 1, &v)) != 0) {
            uint32_t vals[4];
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_u32_list(v, vals, 4, 0xffffffffu) || vals[2] == 0 ||
                vals[3] == 0)
                return usage_error("region must be X,Y,W,H with W, H >= 1, "
                                   "not '%s'", v);
            rq.rx = vals[0];
            rq.ry = vals[1];
            rq.rw = vals[2];
            rq.rh = vals[3];
        } else if ((m = cli_match_opt(argc, argv, &i, "frames", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a directory", a);
            if (!*v)
                return usage_error("empty frames directory name%s", "");
            frames_dir = v;
        } else if ((m = cli_match_opt(argc, argv, &i, "strict", 0, 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            strict = 1;
        } else if ((m = cli_match_opt(argc, argv, &i, "info", 0, 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            want_info = 1;
        } else if ((m = cli_match_opt(argc, argv, &i, "threads", 0, 1, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' needs a value", a);
            if (cli_parse_long(v, 0, 1024, &n))
                return usage_error("threads must be an integer 0..1024, not '%s'", v);
            threads = (int)n;
        } else if ((m = cli_match_opt(argc, argv, &i, "verbose", 'v', 0, &v)) != 0) {
            if (m < 0)
                return usage_error("option '%s' takes no value", a);
            verbose = 1;
        } else {
            return usage_error("unknown option '%s'", a);
        }
    }
    if (!input)
        return usage_error("no input file given%s", "");
    if (!output && !want_info && !frames_dir)
        return usage_error("no output file given (use -o FILE, '-' for "
                           "standard output)%s", "");
    in_name = strcmp(input, "-") == 0 ? "standard input" : input;

    /* Read and feed the input in pieces: frames appear as soon as their
     * bytes are in (a pipe shows the first image early), and a reduced
     * level stops reading once the segments it needs are complete. */
    if (frames_dir && make_dir(frames_dir))
        return EXIT_OUTPUT;
    srsw_decode_options_default(&dopt);
    if (threads >= 0)
        dopt.threads = threads;
    r = srsw_decoder_create(&dopt, NULL, &dec);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: cannot create decoder: %s\n", prog,
                srsw_strerror(r));
        return EXIT_INPUT;
    }
    t0 = cli_now();
    if (!frames_dir && rq.level == 0) {
        /* Whole input at once: the decoder then entropy-decodes each level's
         * tiles in parallel. */
        if (cli_read_file(input, bytes_limit >= 0 ? (size_t)bytes_limit : SIZE_MAX, &data, &size,
                          err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", prog, err);
            srsw_decoder_destroy(dec);
            return EXIT_INPUT;
        }
        r = srsw_decoder_feed(dec, data, size);
    } else {
        cli_reader rd;
        uint8_t buf[65536];
        size_t limit = bytes_limit >= 0 ? (size_t)bytes_limit : SIZE_MAX;
        uint32_t last_levels = 0;
        unsigned frame = 0;
        if (cli_reader_open(&rd, input, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", prog, err);
            srsw_decoder_destroy(dec);
            return EXIT_INPUT;
        }
        r = SRSW_OK;
        while (size < limit) {
            size_t want = limit - size < sizeof buf ? limit - size : sizeof buf;
            size_t n = cli_reader_read(&rd, buf, want, err, sizeof err);
            if (n == (size_t)-1) {
                fprintf(stderr, "%s: %s\n", prog, err);
                status = EXIT_INPUT;
                cli_reader_close(&rd);
                goto out;
            }
            if (n == 0)
                break;
            if (want_info && append(&data, &size_cap, size, buf, n)) {
                fprintf(stderr, "%s: out of memory\n", prog);
                status = EXIT_INPUT;
                cli_reader_close(&rd);
                goto out;
            }
            for (size_t pos = 0; pos < n && r == SRSW_OK;) {
                size_t piece = frames_dir ? (n - pos < FRAME_PIECE ? n - pos : FRAME_PIECE) : n - pos;
                r = srsw_decoder_feed(dec, buf + pos, piece);
                pos += piece;
                if (frames_dir && r == SRSW_OK && srsw_decoder_info(dec, &info) == SRSW_OK &&
                    info.levels_complete > last_levels) {
                    last_levels = info.levels_complete;
                    status = write_frame(dec, &info, &rq, frames_dir, frame++, size + pos,
                                         verbose);
                    if (status) {
                        cli_reader_close(&rd);
                        goto out;
                    }
                }
            }
            size += n;
            if (r != SRSW_OK)
                break;
            if (!frames_dir && !want_info && rq.level > 0 &&
                srsw_decoder_info(dec, &info) == SRSW_OK &&
                info.levels_complete >= info.levels - rq.level + 1) {
                stopped_early = 1;   /* everything level K needs is in */
                break;
            }
        }
        cli_reader_close(&rd);
        if (frames_dir && verbose)
            fprintf(stderr, "%s: wrote %u frame%s to %s\n", prog, frame,
                    frame == 1 ? "" : "s", frames_dir);
    }
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: %s: corrupt input: %s\n", prog, in_name,
                srsw_strerror(r));
        status = EXIT_INPUT;
        goto out;
    }
    r = srsw_decoder_info(dec, &info);
    if (r == SRSW_ENEEDMORE) {
        if (size == 0)
            fprintf(stderr, "%s: %s: empty input\n", prog, in_name);
        else
            fprintf(stderr, "%s: %s: input ends before the header is complete "
                    "(%zu bytes)\n", prog, in_name, size);
        status = EXIT_INPUT;
        goto out;
    }
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: %s: %s\n", prog, in_name, srsw_strerror(r));
        status = EXIT_INPUT;
        goto out;
    }

    if (want_info) {
        print_info(in_name, data, size, dec, &info);
        fflush(stdout);
        if (!output) {
            if (strict && !info.complete) {
                fprintf(stderr, "%s: %s: input is truncated (--strict)\n", prog,
                        in_name);
                status = EXIT_INPUT;
            }
            goto out;
        }
    }
    if (strict && !info.complete && !stopped_early) {
        fprintf(stderr, "%s: %s: input is truncated: %u of %u segments "
                "complete, %u tiles complete in the next segment (--strict: "
                "nothing written)\n", prog, in_name,
                info.levels_complete, info.segments, info.tiles_complete_next);
        status = EXIT_INPUT;
        goto out;
    }

    if (output) {
        status = render(dec, &info, &rq, &img);
        t1 = cli_now();
        if (status)
            goto out;
        meta = get_metadata(dec, &meta_count);
        if (io_format_for_path(output) != IO_FORMAT_PNG && meta_count &&
            verbose)
            fprintf(stderr, "%s: note: %zu metadata item%s not written to "
                    "PNM output\n", prog, meta_count,
                    meta_count == 1 ? "" : "s");
        if (io_write_image(output, &img, meta, meta_count, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", prog, err);
            status = EXIT_OUTPUT;
            goto out;
        }
        if (verbose) {
            fprintf(stderr, "%s: input %s: %zu bytes, %ux%u, %u channel%s, "
                    "%u-bit, %u levels\n", prog, in_name, size, info.width,
                    info.height, info.channels, info.channels == 1 ? "" : "s",
                    info.bit_depth, info.levels);
            fprintf(stderr, "%s: output %s: %ux%u (level %u%s), %s\n", prog,
                    strcmp(output, "-") == 0 ? "(stdout)" : output, img.width,
                    img.height, rq.level, rq.rw ? ", region" : "",
                    io_format_name(io_format_for_path(output)));
            fprintf(stderr, "%s: decode time %.3f s\n", prog, t1 - t0);
        }
    }
    if (!info.complete && !stopped_early) {
        print_truncation_warning(&info);
        status = EXIT_TRUNCATED;
    }
out:
    free(meta);
    free(img.pixels);
    srsw_decoder_destroy(dec);
    free(data);
    return status;
}
