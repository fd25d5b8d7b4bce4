/* rswdec - decode an .rsw file (or any prefix of one) into PNG or PNM. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "cli_util.h"
#include "signal_cli.h"
#include "image_io.h"
#include "srsw.h"

enum {
    EXIT_OK = 0,
    EXIT_USAGE = 1,
    EXIT_INPUT = 2,
    EXIT_OUTPUT = 4,
    EXIT_TRUNCATED = 5
};

/* cli_parse_args result: --help or --version was printed */
#define DONE 1000
/* Piece size for --frames: small enough to see every level boundary. */
#define FRAME_PIECE 512
/* Bytes read from the input at a time (and fed to the decoder). */
#define READ_PIECE 65536
/* Entries of srsw_info.level_bound: bounds after k = 1..18 segments. */
#define MAX_BOUNDS ((int)(sizeof ((srsw_info *)0)->level_bound / sizeof(int32_t)) - 1)

static const char *prog = "rswdec";

enum {
    O_OUTPUT, O_LEVEL, O_BYTES, O_REGION, O_FRAMES, O_STRICT, O_INFO,
    O_MAX_PIXELS, O_THREADS, O_CPU, O_VERBOSE, O_HELP, O_VERSION, O_COUNT
};

static const cli_option options[O_COUNT] = {
    [O_OUTPUT] = {"output", 'o', "FILE", "write the decoded image to FILE"},
    [O_LEVEL] = {"level", 0, "K",
                 "render pyramid level K (0 = full size, default); each\n"
                 "level keeps the coarse control points of one reverse\n"
                 "subdivision step, (n+3)/2 of n samples per tile (n>=9);\n"
                 "--level K reads only what level K needs; exit 5 when\n"
                 "that was not all there"},
    [O_BYTES] = {"bytes", 0, "N", "use only the first N bytes of the input"},
    [O_REGION] = {"region", 0, "X,Y,W,H",
                  "render only this rectangle, given in full-size\n"
                  "coordinates (clipped to the image; combines with\n"
                  "--level)"},
    [O_FRAMES] = {"frames", 0, "DIR",
                  "write DIR/frame_00.png, frame_01.png, ... : the image\n"
                  "each time one more level boundary of the progressive\n"
                  "file has arrived (the file is fed in small pieces);\n"
                  "frames are full size unless --level/--region are\n"
                  "given; -o is optional with --frames"},
    [O_STRICT] = {"strict", 0, NULL,
                  "treat truncated input as an error (exit 2, no output);\n"
                  "with --level K: input without all that K needs"},
    [O_INFO] = {"info", 0, NULL,
                "print the header, certified bounds, metadata and the\n"
                "chunk list to standard output; no -o needed"},
    [O_MAX_PIXELS] = {"max-pixels", 0, "N",
                      "refuse images of more than N pixels (default\n"
                      "268435456 = 2^28, the library's; 0 = no limit): a\n"
                      "small file can claim a huge image"},
    [O_THREADS] = {"threads", 0, "N", "worker threads, 0 = all cores (default)"},
    [O_CPU] = CLI_CPU_OPTION,
    [O_VERBOSE] = {"verbose", 'v', NULL,
                   "report sizes, the kernels that ran and the decode time\n"
                   "on standard error"},
    [O_HELP] = {"help", 'h', NULL, "show this help and exit"},
    [O_VERSION] = {"version", 0, NULL, "show the version and exit"},
};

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
"Options:\n");
    cli_print_options(f, options, O_COUNT);
    fprintf(f,
"\n"
"Signals and curves (an INPUT file, not '-', that holds one) take -o, --info,\n"
"--strict and:\n"
"      --level K       the coarse signal, or a curve's control polygon, of\n"
"                      pyramid level K (0..16; not for predictive files)\n"
"      --svg FILE      an SVG of channels 0 and 1 as x, y: one polyline per\n"
"                      level, coarse (light) to fine (dark)\n"
"-o FILE writes WAV for .wav, CSV for .csv, .tsv, .txt, else the input's\n"
"format.  The full decode has the input's layout (comments, header, text\n"
"columns, number formats, WAV chunks: a lossless file gives the same bytes);\n"
"--level K and a truncated file give the numeric columns only.\n"
"See rswdec(1), SIGNALS AND CURVES.\n"
"\n"
"Metadata stored in the file (ICC profile, EXIF, XMP, text) is written to PNG\n"
"output, and the samples are restored as the encoder's input had them (PNG\n"
"sBIT and container depth, PNM maxval; a maxval other than 2^n-1 needs PNM\n"
"output).  A truncated file still decodes to the best image it holds;\n"
"rswdec then warns which segments were complete and exits with status 5.\n"
"--level K reads only what level K needs; exit 5 when that was not all\n"
"there.  Damage after that part is no error: level K does not use it.\n"
"\n"
"Rows are written as they are decoded (memory: the compressed file plus\n"
"one tile row of the image, and per thread the working set of one tile).\n"
"The compressed bytes are read in order and checked as they come.  From a\n"
"regular file none of the tile data is kept: a tile row's segments are\n"
"read again through the file's segment index when they are rendered.  From\n"
"a pipe the compressed bytes are held; with --region only those of the\n"
"tiles the region touches.  A small region uses one thread.\n"
"\n"
"A regular OUTPUT is replaced only once the whole new file has been\n"
"written (a symbolic link is followed to the regular file it names, which\n"
"is replaced; the mode, and for root the owner, are kept).  A character\n"
"device or FIFO (-o /dev/null, a named pipe) is written into as it is.\n"
"Refused: directories, block devices, sockets, files with other hard\n"
"links, and the input itself.\n"
"\n"
"Exit status:\n"
"  0  success (for --info alone: the file was readable, even if truncated)\n"
"  1  usage error (bad option or value, level or region out of range)\n"
"  2  input unreadable, or corrupt before its header is complete (or\n"
"     truncated or damaged, with --strict); nothing\n"
"     is written\n"
"  4  cannot write the output (or standard output, for --info/--help)\n"
"  5  input was truncated (for --level K: before all that K needs) or\n"
"     damaged after its header; the image was decoded from what came\n"
"     before, and a warning names the chunk and its offset\n");
}

typedef struct render_req {
    uint32_t level;
    uint32_t rx, ry, rw, rh; /* rw = rh = 0: whole image */
} render_req;

typedef struct dec_args {
    const char *input, *output, *frames_dir;
    int verbose, strict, want_info, threads, cpu;
    long bytes_limit, max_pixels;
    render_req rq;
} dec_args;

static int set_operand(const char **slot, const char *what, const char *v)
{
    if (*slot)
        return cli_usage_error(prog, "more than one %s given ('%s')", what, v);
    if (!*v)
        return cli_usage_error(prog, "empty %s name", what);
    *slot = v;
    return 0;
}

static int set_region(render_req *rq, const char *v)
{
    uint32_t vals[4];
    if (cli_parse_u32_list(v, vals, 4, 0xffffffffu) || vals[2] == 0 ||
        vals[3] == 0)
        return cli_usage_error(prog, "region must be X,Y,W,H with W, H >= 1, "
                               "not '%s'", v);
    rq->rx = vals[0];
    rq->ry = vals[1];
    rq->rw = vals[2];
    rq->rh = vals[3];
    return 0;
}

static int on_option(void *user, int opt, const char *v)
{
    dec_args *a = user;
    long n;
    switch (opt) {
    case CLI_OPERAND: return set_operand(&a->input, "input", v);
    case O_OUTPUT: return set_operand(&a->output, "output file", v);
    case O_FRAMES: return set_operand(&a->frames_dir, "frames directory", v);
    case O_REGION: return set_region(&a->rq, v);
    case O_STRICT: a->strict = 1; return 0;
    case O_CPU: return cli_parse_cpu(prog, v, &a->cpu);
    case O_INFO: a->want_info = 1; return 0;
    case O_VERBOSE: a->verbose = 1; return 0;
    case O_LEVEL:
        if (cli_parse_long(v, 0, 64, &n))
            return cli_usage_error(prog, "level must be an integer 0..64, not "
                                   "'%s'", v);
        a->rq.level = (uint32_t)n;
        return 0;
    case O_BYTES:
        if (cli_parse_long(v, 0, LONG_MAX, &n))
            return cli_usage_error(prog, "bytes must be an integer >= 0, not "
                                   "'%s'", v);
        a->bytes_limit = n;
        return 0;
    case O_MAX_PIXELS:
        if (cli_parse_long(v, 0, LONG_MAX, &n))
            return cli_usage_error(prog, "max-pixels must be an integer >= 0, "
                                   "not '%s'", v);
        a->max_pixels = n;
        return 0;
    case O_THREADS:
        if (cli_parse_long(v, 0, 1024, &n))
            return cli_usage_error(prog, "threads must be an integer 0..1024, "
                                   "not '%s'", v);
        a->threads = (int)n;
        return 0;
    case O_HELP: usage(stdout); return DONE;
    default:
        cli_print_version("rswdec", "reads rsw format up to version");
        return DONE;
    }
}

static int parse_args(int argc, char **argv, dec_args *a)
{
    int r;
    memset(a, 0, sizeof *a);
    a->threads = -1;
    a->bytes_limit = -1;
    a->max_pixels = -1;
    a->cpu = SRSW_CPU_AUTO;
    r = cli_parse_args(argc, argv, prog, options, O_COUNT, on_option, a);
    if (r == DONE)
        return cli_finish_stdout(prog) ? EXIT_OUTPUT : DONE;
    if (r)
        return r;
    if (!a->input)
        return cli_usage_error(prog, "no input file given");
    if (!a->output && !a->want_info && !a->frames_dir)
        return cli_usage_error(prog, "no output file given (use -o FILE, '-' "
                               "for standard output)");
    return 0;
}

static void print_warning(const char *msg)
{
    fprintf(stderr, "%s: warning: %s\n", prog, msg);
}

/* ---- the run -------------------------------------------------------------- */

typedef struct dec_run {
    dec_args a;
    const char *in_name;
    srsw_decoder *dec;
    srsw_info info;
    size_t size;         /* bytes read from the input */
    uint8_t *data;       /* those bytes, kept for --info's chunk list only */
    size_t cap;
    int stopped_early;   /* --level K: reading stopped once its part was in */
    srsw_error_info ignored; /* --level K: damage after its part (code 0:
                                none), not an error: level K does not use it */
    int complete;        /* everything the output needs was there */
    srsw_error_info damage;  /* the input was damaged after its header (code
                                0: not): decoded from what came before it */
    unsigned frames;
} dec_run;

/* "corrupt input", with the chunk whose CRC is bad. */
static void report_corrupt(const dec_run *run, int r)
{
    srsw_error_info e;
    if (r == SRSW_ECRC && srsw_decoder_error(run->dec, &e) == SRSW_OK &&
        e.chunk[0])
        fprintf(stderr, "%s: %s: corrupt input: chunk %s at offset %llu: %s\n",
                prog, run->in_name, e.chunk, (unsigned long long)e.offset,
                srsw_strerror(r));
    else
        fprintf(stderr, "%s: %s: corrupt input: %s\n", prog, run->in_name,
                srsw_strerror(r));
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

static const char *channel_name(uint32_t c)
{
    static const char *names[5] = {"?", "gray", "gray+alpha", "RGB", "RGBA"};
    return c <= 4 ? names[c] : "?";
}

static void print_header(const srsw_info *info)
{
    printf("format version: %u\n", info->format_version);
    printf("size: %ux%u\n", info->width, info->height);
    printf("channels: %u (%s)\n", info->channels, channel_name(info->channels));
    printf("bit depth: %u\n", info->bit_depth);
    printf("colour transform: %u (%s)\n", info->colour_transform,
           info->colour_transform == 0 ? "none"
           : info->colour_transform == 1 ? "YCoCg-R" : "unknown");
    printf("tile size: %u (%ux%u tiles)\n", info->tile_size, info->tiles_x,
           info->tiles_y);
    printf("levels: %u\n", info->levels);
    printf("filter: %u (%s)\n", info->filter_id,
           info->filter_id == 1   ? "open cubic B-spline reverse subdivision"
           : info->filter_id == 2 ? "open Chaikin reverse subdivision"
           : info->filter_id == 3 ? "open Faber reverse subdivision"
                                  : "unknown");
    printf("coordinates: %u (%s)\n", info->coords,
           info->coords == 0 ? "paper" : info->coords == 1 ? "orthonormal"
                                                           : "unknown");
    if (info->quality >= 0)
        printf("quality: %d\n", info->quality);
    else
        printf("quality: unknown\n");
}

/* Bounds are certified on the coded samples; with a sample layout that
 * widens them (sBIT), they are shown in the original file's units too. */
static void print_bound(const io_layout *l, int32_t b)
{
    uint32_t f = io_layout_file_error(l, (uint32_t)b);
    if (f != (uint32_t)b)
        printf("%d (file units: %u)", b, f);
    else
        printf("%d", b);
}

static void print_bounds(const srsw_info *info, const io_layout *l)
{
    int k, last = 0, n = (int)info->segments;
    if (n > MAX_BOUNDS)
        n = MAX_BOUNDS;
    printf("certified max error: ");
    if (info->max_error >= 0)
        print_bound(l, info->max_error);
    else
        printf("none (not error-bounded)");
    printf("\n");
    /* level_bound[k]: bound once k segments are complete, k = 1..segments */
    for (k = 1; k <= n; k++)
        if (info->level_bound[k] >= 0)
            last = k;
    if (last == 0)
        return;
    printf("certified bound after k complete segments:");
    for (k = 1; k <= last; k++) {
        printf(" %d:", k);
        if (info->level_bound[k] >= 0)
            print_bound(l, info->level_bound[k]);
        else
            printf("-");
    }
    printf("\n");
}

static void print_metadata(const srsw_decoder *dec)
{
    size_t nmeta = srsw_decoder_metadata_count(dec), i;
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
        if (m.kind == SRSW_META_TEXT && m.data) {
            printf(": \"");
            print_escaped(stdout, m.data, m.size, 60);
            printf("\"");
        }
        printf("\n");
    }
}

static void print_info(const dec_run *run, const srsw_metadata *meta,
                       size_t meta_count)
{
    const srsw_info *info = &run->info;
    chunk_list_ctx cl = {0, 0};
    io_layout l;
    char text[96];
    int r;

    printf("file: %s (%zu bytes)\n", run->in_name, run->size);
    print_header(info);
    if (io_layout_from_meta(meta, meta_count, info->bit_depth, &l) > 0 &&
        io_layout_format(&l, text, sizeof text) == 0)
        printf("sample layout: %s\n", text);
    print_bounds(info, &l);
    if (info->complete)
        printf("progress: complete (%u of %u segments)\n",
               info->levels_complete, info->segments);
    else
        printf("progress: TRUNCATED: %u of %u segments complete, %u tiles "
               "complete in the next segment\n", info->levels_complete,
               info->segments, info->tiles_complete_next);
    print_metadata(run->dec);
    printf("chunks:\n");
    r = srsw_list_chunks(run->data, run->size, print_chunk, &cl);
    if (r != SRSW_OK)
        printf("  (listing stopped: %s)\n", srsw_strerror(r));
    printf("chunk count: %zu%s\n", cl.count,
           cl.bad ? " (some with bad CRC)" : "");
}

/* ---- rendering ---------------------------------------------------------- */

static int check_request(const dec_run *run, const render_req *rq)
{
    const srsw_info *info = &run->info;
    if (rq->level > info->levels) {
        fprintf(stderr, "%s: %s: level %u out of range: the file has levels "
                "0..%u\n", prog, run->in_name, rq->level, info->levels);
        return EXIT_USAGE;
    }
    if (rq->rw && (rq->rx >= info->width || rq->ry >= info->height)) {
        fprintf(stderr, "%s: %s: region %u,%u,%u,%u lies outside the %ux%u "
                "image\n", prog, run->in_name, rq->rx, rq->ry, rq->rw, rq->rh,
                info->width, info->height);
        return EXIT_USAGE;
    }
    return 0;
}

/* The shape (pixels NULL) of the image rq asks for: 0, or an exit status
 * (message printed). */
static int render_shape(const dec_run *run, const render_req *rq,
                        srsw_image *shape)
{
    const srsw_info *info = &run->info;
    uint32_t w = 0, h = 0;
    int r, st = check_request(run, rq);
    memset(shape, 0, sizeof *shape);
    if (st)
        return st;
    r = srsw_decoder_render_size(run->dec, rq->level, rq->rx, rq->ry, rq->rw,
                                 rq->rh, &w, &h);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: %s: cannot render level %u / region of this "
                "%ux%u image: %s\n", prog, run->in_name, rq->level,
                info->width, info->height, srsw_strerror(r));
        return r == SRSW_EINVAL ? EXIT_USAGE : EXIT_INPUT;
    }
    shape->width = w;
    shape->height = h;
    shape->channels = info->channels;
    shape->bit_depth = info->bit_depth;
    return 0;
}

/* The decoder's metadata as an array (pointers stay the decoder's). */
static srsw_metadata *get_metadata(const srsw_decoder *dec, size_t *count)
{
    size_t n = srsw_decoder_metadata_count(dec), i, k = 0;
    srsw_metadata *m = n ? calloc(n, sizeof *m) : NULL;
    for (i = 0; m && i < n; i++)
        if (srsw_decoder_metadata(dec, i, &m[k]) == SRSW_OK)
            k++;
    *count = k;
    return m;
}

/* Rows from the decoder to the image writer, as they are rendered. */
typedef struct row_pipe {
    dec_run *run;
    const render_req *rq;
    io_writer *w;
    char *err;
    size_t errlen;
    int write_failed;    /* the writer failed (exit 4) */
    int decode_failed;   /* the decoder failed (exit 2) */
} row_pipe;

static int pipe_rows(void *user, uint32_t y, uint32_t rows,
                     const uint8_t *pixels, size_t stride)
{
    row_pipe *p = user;
    (void)y; /* rows come top to bottom, and the writer counts them */
    if (io_writer_rows(p->w, pixels, stride, rows, p->err, p->errlen) == 0)
        return 0;
    p->write_failed = 1;
    return 1;
}

/* io_rows_fn: render rq into w one tile row at a time. */
static int render_into(void *user, io_writer *w, char *err, size_t errlen)
{
    row_pipe *p = user;
    const render_req *rq = p->rq;
    int r;
    p->w = w;
    p->err = err;
    p->errlen = errlen;
    r = srsw_decoder_render_rows(p->run->dec, rq->level, rq->rx, rq->ry,
                                 rq->rw, rq->rh, 0, pipe_rows, p);
    /* an undecodable segment: the image is complete, its tiles drawn from
     * the segments before; reported as damage (exit 5) */
    if (r == SRSW_ECORRUPT && !p->write_failed && !p->run->damage.code) {
        srsw_decoder_error(p->run->dec, &p->run->damage);
        p->run->complete = 0;
    }
    if (r == SRSW_OK || (r == SRSW_ECORRUPT && !p->write_failed))
        return 0;
    if (!p->write_failed) { /* else err has the writer's message */
        p->decode_failed = 1;
        cli_set_err(err, errlen, "%s: decoding failed: %s", p->run->in_name,
                    srsw_strerror(r));
    }
    return -1;
}

/* Render and write one image, row by row: 0 ok, else an exit status. */
static int write_image(dec_run *run, const render_req *rq, const char *path)
{
    char err[512];
    srsw_image shape;
    srsw_metadata *meta;
    size_t count;
    row_pipe p;
    int st = render_shape(run, rq, &shape);
    if (st)
        return st;
    memset(&p, 0, sizeof p);
    p.run = run;
    p.rq = rq;
    meta = get_metadata(run->dec, &count);
    if (io_write_image_rows(path, &shape, meta, count, render_into, &p, err,
                            sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        st = p.decode_failed ? EXIT_INPUT : EXIT_OUTPUT;
    }
    free(meta);
    return st;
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

/* One frame of --frames: the image after info.levels_complete segments. */
static int write_frame(dec_run *run, size_t bytes)
{
    const char *dir = run->a.frames_dir;
    size_t plen = strlen(dir) + 32;
    char *path = malloc(plen);
    int st;
    if (!path) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return EXIT_OUTPUT;
    }
    snprintf(path, plen, "%s%sframe_%02u.png", dir,
             dir[strlen(dir) - 1] == '/' ? "" : "/", run->frames++);
    st = write_image(run, &run->a.rq, path);
    if (!st && run->a.verbose)
        fprintf(stderr, "%s: %s: %u segments complete, after %zu bytes\n",
                prog, path, run->info.levels_complete, bytes);
    free(path);
    return st;
}

/* ---- feeding ---------------------------------------------------------------- */

/* Keep the bytes read, for --info's chunk list. */
static int keep_bytes(dec_run *run, const uint8_t *p, size_t n)
{
    if (n > run->cap - run->size) {
        size_t nc = run->cap ? run->cap : READ_PIECE;
        uint8_t *nd;
        while (nc - run->size < n)
            nc *= 2;
        nd = realloc(run->data, nc);
        if (!nd) {
            fprintf(stderr, "%s: %s: out of memory\n", prog, run->in_name);
            return -1;
        }
        run->data = nd;
        run->cap = nc;
    }
    memcpy(run->data + run->size, p, n);
    return 0;
}

/* Feed n bytes (in small pieces for --frames, writing a frame at each new
 * segment boundary).  0, an exit status, or -1 with *r the library error. */
static int feed(dec_run *run, const uint8_t *p, size_t n, size_t at, int *r)
{
    size_t pos = 0, piece = run->a.frames_dir ? FRAME_PIECE : n;
    while (pos < n) {
        size_t k = n - pos < piece ? n - pos : piece;
        uint32_t before = run->info.levels_complete;
        *r = srsw_decoder_feed(run->dec, p + pos, k);
        pos += k;
        if (*r != SRSW_OK)
            return -1;
        if (run->a.frames_dir &&
            srsw_decoder_info(run->dec, &run->info) == SRSW_OK &&
            run->info.levels_complete > before) {
            int st = write_frame(run, at + pos);
            if (st)
                return st;
        }
    }
    return 0;
}

/* Segments every tile needs for level K: the coarse band and the detail
 * levels down to K; all of them (the residual too) for level 0. */
static uint32_t segments_needed(const srsw_info *info, uint32_t k)
{
    return k == 0 ? info->segments : info->levels - k + 1;
}

/* Is everything --level K needs in?  (Updates run->info.) */
static int level_part_in(dec_run *run)
{
    uint32_t k = run->a.rq.level;
    return k > 0 && srsw_decoder_info(run->dec, &run->info) == SRSW_OK &&
           k <= run->info.levels &&
           run->info.levels_complete >= segments_needed(&run->info, k);
}

/* May reading stop now?  --level K stops once its part is in; --frames
 * and --info want every segment. */
static int may_stop(dec_run *run)
{
    return !run->a.frames_dir && !run->a.want_info && level_part_in(run);
}

/* A feed error after level K's part was in lies in bytes K does not use:
 * noted (for -v), not an error, whether or not this piece reached it. */
static int ignore_error(dec_run *run)
{
    if (!may_stop(run))
        return 0;
    srsw_decoder_error(run->dec, &run->ignored);
    run->stopped_early = 1;
    return 1;
}

/* A feed error once the header is in: like a truncation, the image is
 * what came before the damage (exit 5; --strict refuses it). */
static int damaged_after_header(dec_run *run)
{
    srsw_info info;
    if (srsw_decoder_info(run->dec, &info) != SRSW_OK)
        return 0;
    srsw_decoder_error(run->dec, &run->damage);
    return 1;
}

/* Read the input in pieces and feed the decoder, until the end of the
 * input (or --bytes), an error, or, for --level K, until K's part is in.
 * 0 or an exit status. */
static int read_input(dec_run *run)
{
    cli_reader rd;
    uint8_t buf[READ_PIECE];
    char err[512];
    size_t limit = run->a.bytes_limit >= 0 ? (size_t)run->a.bytes_limit : SIZE_MAX;
    int st = 0, r = SRSW_OK;
    if (cli_reader_open(&rd, run->a.input, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_INPUT;
    }
    while (st == 0 && !run->stopped_early && run->size < limit) {
        size_t want = limit - run->size < sizeof buf ? limit - run->size : sizeof buf;
        size_t n = cli_reader_read(&rd, buf, want, err, sizeof err);
        if (n == (size_t)-1) {
            fprintf(stderr, "%s: %s\n", prog, err);
            st = EXIT_INPUT;
        } else if (n == 0) {
            break;
        } else if (run->a.want_info && keep_bytes(run, buf, n)) {
            st = EXIT_INPUT;
        } else {
            run->size += n;
            st = feed(run, buf, n, run->size - n, &r);
            if (st < 0 && ignore_error(run))
                st = 0;
            else if (st < 0 && damaged_after_header(run)) {
                st = 0;
                break;
            }
            else if (st == 0)
                run->stopped_early = may_stop(run);
        }
    }
    cli_reader_close(&rd);
    if (st < 0) {
        report_corrupt(run, r);
        st = EXIT_INPUT;
    }
    return st;
}

static int read_and_decode(dec_run *run)
{
    int st = read_input(run), r;
    if (st)
        return st;
    r = srsw_decoder_info(run->dec, &run->info);
    if (r == SRSW_ENEEDMORE) {
        if (run->size == 0)
            fprintf(stderr, "%s: %s: empty input\n", prog, run->in_name);
        else
            fprintf(stderr, "%s: %s: input ends before the header is complete "
                    "(%zu bytes)\n", prog, run->in_name, run->size);
        return EXIT_INPUT;
    }
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: %s: %s\n", prog, run->in_name, srsw_strerror(r));
        return EXIT_INPUT;
    }
    /* for --level K, complete means all that K needs */
    run->complete = !run->damage.code && (run->info.complete || level_part_in(run));
    return 0;
}

/* ---- main ------------------------------------------------------------------ */

/* What was there of a truncated input, for the warning and for --strict. */
static void describe_truncation(const dec_run *run, char *buf, size_t cap)
{
    const srsw_info *info = &run->info;
    uint32_t k = run->a.rq.level;
    char need[64] = "";
    if (k > 0 && k <= info->levels)
        snprintf(need, sizeof need, " (level %u needs %u)", k,
                 segments_needed(info, k));
    snprintf(buf, cap, "the input is truncated: %u of %u segments complete%s, "
             "%u tile%s complete in the next segment", info->levels_complete,
             info->segments, need, info->tiles_complete_next,
             info->tiles_complete_next == 1 ? "" : "s");
}

static void print_truncation_warning(const dec_run *run)
{
    char what[256];
    if (run->damage.code) {
        fprintf(stderr, "%s: warning: %s: damaged input: %s; decoded from what "
                "came before it\n", prog, run->in_name, run->damage.message);
        return;
    }
    describe_truncation(run, what, sizeof what);
    fprintf(stderr, "%s: warning: %s: %s; decoded with the missing details "
            "zero\n", prog, run->in_name, what);
}

static int do_info(dec_run *run)
{
    size_t count;
    srsw_metadata *meta = get_metadata(run->dec, &count);
    print_info(run, meta, count);
    free(meta);
    if (cli_finish_stdout(prog))
        return EXIT_OUTPUT;
    /* --info alone is about the whole file */
    if (!run->a.output && run->a.strict && !run->info.complete) {
        fprintf(stderr, "%s: %s: input is truncated (--strict)\n", prog,
                run->in_name);
        return EXIT_INPUT;
    }
    return 0;
}

/* Metadata other than the sample layout (which is applied, not written)? */
static int has_plain_metadata(const srsw_decoder *dec)
{
    size_t i, n = srsw_decoder_metadata_count(dec);
    srsw_metadata m;
    for (i = 0; i < n; i++)
        if (srsw_decoder_metadata(dec, i, &m) == SRSW_OK && !io_layout_is_item(&m))
            return 1;
    return 0;
}

static void report_output(const dec_run *run, double seconds)
{
    const srsw_info *info = &run->info;
    const char *out = run->a.output;
    fprintf(stderr, "%s: input %s: %zu bytes, %ux%u, %u channel%s, %u-bit, "
            "%u levels\n", prog, run->in_name, run->size, info->width,
            info->height, info->channels, info->channels == 1 ? "" : "s",
            info->bit_depth, info->levels);
    fprintf(stderr, "%s: output %s: level %u%s, %s\n", prog,
            strcmp(out, "-") == 0 ? "(stdout)" : out, run->a.rq.level,
            run->a.rq.rw ? ", region" : "",
            io_format_name(io_format_for_path(out)));
    if (io_format_for_path(out) != IO_FORMAT_PNG && has_plain_metadata(run->dec))
        fprintf(stderr, "%s: note: metadata is not written to PNM output\n",
                prog);
    if (run->stopped_early)
        fprintf(stderr, "%s: --level %u: read the first %zu bytes of the "
                "input, up to the %u segments it needs; the rest was not "
                "read\n", prog, run->a.rq.level, run->size,
                segments_needed(info, run->a.rq.level));
    if (run->ignored.code)
        fprintf(stderr, "%s: --level %u: damage after the part it needs, not "
                "used: %s\n", prog, run->a.rq.level, run->ignored.message);
    fprintf(stderr, "%s: decode time %.3f s\n", prog, seconds);
    srsw_decode_times t;
    if (srsw_decoder_times(run->dec, &t) == SRSW_OK)
        fprintf(stderr, "%s: thread time: entropy %.3f s, transform %.3f s, output %.3f s\n", prog, t.entropy,
                t.transform, t.output);
}

/* Everything after parsing: an exit status. */
/* The decoder's tile reader: n bytes at off of the input file. */
static int read_tile_bytes(void *user, uint64_t off, uint8_t *buf, size_t n)
{
    int fd = *(const int *)user;
    while (n > 0) {
        ssize_t k = pread(fd, buf, n, (off_t)off);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return -1;
        buf += k;
        n -= (size_t)k;
        off += (uint64_t)k;
    }
    return 0;
}

/* From a regular file the decoder keeps no tile data: it reads a tile's
 * segments again when a render needs them (a pipe's bytes are held). */
static int reread_tiles(dec_run *run, int *fd)
{
    struct stat st;
    *fd = -1;
    if (strcmp(run->a.input, "-") == 0)
        return SRSW_OK;
    *fd = open(run->a.input, O_RDONLY);
    if (*fd < 0)
        return SRSW_OK; /* reading the input says why */
    if (fstat(*fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(*fd);
        *fd = -1;
        return SRSW_OK;
    }
    return srsw_decoder_set_tile_reader(run->dec, read_tile_bytes, fd);
}

static int run_decode(dec_run *run)
{
    double t0 = cli_now();
    char err[512];
    int st;
    if (run->a.frames_dir && make_dir(run->a.frames_dir))
        return EXIT_OUTPUT;
    if ((st = read_and_decode(run)) != 0)
        return st;
    if (run->a.output && cli_check_output(run->a.output, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_OUTPUT;
    }
    if (run->a.want_info && ((st = do_info(run)) != 0 || !run->a.output))
        return st;
    if (run->a.strict && !run->complete) {
        if (run->damage.code)
            snprintf(err, sizeof err, "damaged input: %s", run->damage.message);
        else
            describe_truncation(run, err, sizeof err);
        fprintf(stderr, "%s: %s: %s (--strict: nothing written)\n", prog,
                run->in_name, err);
        return EXIT_INPUT;
    }
    if (run->a.output && (st = write_image(run, &run->a.rq, run->a.output)))
        return st;
    if (run->a.output && run->a.verbose)
        report_output(run, cli_now() - t0);
    if (run->a.frames_dir && run->a.verbose)
        fprintf(stderr, "%s: wrote %u frame%s to %s\n", prog, run->frames,
                run->frames == 1 ? "" : "s", run->a.frames_dir);
    if (run->a.verbose)
        cli_report_kernels(prog, run->a.cpu);
    if (!run->complete) {
        print_truncation_warning(run);
        return EXIT_TRUNCATED;
    }
    return EXIT_OK;
}

/* A signal or curve file (HEAD kind 1 or 2, from the first bytes of a
 * named input) goes to signal_cli.c; -1 for anything else. */
static int signal_dispatch(int argc, char **argv)
{
    static const char *const with_value[] = {"-o", "--output", "--level", "--bytes", "--region",
                                             "--frames", "--threads", "--cpu", "--svg"};
    const char *in = NULL;
    uint8_t *data;
    size_t size;
    char err[256];
    int i, k, st;
    for (i = 1; i < argc; i++)   /* the image side prints them */
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help") || !strcmp(argv[i], "--version"))
            return -1;
    for (i = 1; i < argc && !in; i++) {
        int skip = 0;
        for (k = 0; k < (int)(sizeof with_value / sizeof with_value[0]); k++)
            skip |= !strcmp(argv[i], with_value[k]);
        if (skip) i++;
        else if (argv[i][0] != '-') in = argv[i];
    }
    /* regular files only: a pipe read here would be consumed */
    struct stat sb;
    if (!in || stat(in, &sb) || !S_ISREG(sb.st_mode) || cli_read_file(in, (size_t)1 << 19, &data, &size, err, sizeof err))
        return -1;
    k = srsw_file_kind(data, size);
    free(data);
    if (k != SRSW_KIND_SIGNAL && k != SRSW_KIND_CURVE)
        return -1;
    if (cli_read_file(in, SIZE_MAX, &data, &size, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return EXIT_INPUT;
    }
    st = rswdec_signal_main(argc, argv, data, size);
    free(data);
    return st;
}

int main(int argc, char **argv)
{
    dec_run run;
    srsw_decode_options dopt;
    int r, st, tile_fd = -1;

    memset(&run, 0, sizeof run);
    if ((st = signal_dispatch(argc, argv)) >= 0)
        return st;
    st = parse_args(argc, argv, &run.a);
    if (st)
        return st == DONE ? EXIT_OK : st;
    run.in_name = cli_input_name(run.a.input);
    io_set_warning_handler(print_warning);
    srsw_decode_options_default(&dopt);
    if (run.a.threads >= 0)
        dopt.threads = run.a.threads;
    if (run.a.max_pixels >= 0)
        dopt.max_pixels = (uint64_t)run.a.max_pixels;
    dopt.cpu = run.a.cpu;
    r = srsw_decoder_create(&dopt, NULL, &run.dec);
    /* a region needs the bytes of its tiles only */
    if (r == SRSW_OK && run.a.rq.rw)
        r = srsw_decoder_keep_region(run.dec, run.a.rq.rx, run.a.rq.ry,
                                     run.a.rq.rw, run.a.rq.rh);
    if (r == SRSW_OK)
        r = reread_tiles(&run, &tile_fd);
    if (r != SRSW_OK) {
        fprintf(stderr, "%s: cannot create decoder: %s\n", prog,
                srsw_strerror(r));
        return EXIT_INPUT;
    }
    st = run_decode(&run);
    srsw_decoder_destroy(run.dec);
    if (tile_fd >= 0)
        close(tile_fd);
    free(run.data);
    return st;
}
