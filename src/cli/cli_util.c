/* cli_util.c - small helpers shared by rswenc and rswdec; see cli_util.h. */
#define _XOPEN_SOURCE 700 /* realpath */
#include "cli_util.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <stddef.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

void cli_set_err(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (!err || errlen == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* ---- numbers ------------------------------------------------------------ */

int cli_parse_long(const char *s, long min, long max, long *out)
{
    const char *p = s;
    int neg = 0;
    unsigned long v = 0, limit;
    if (!s || !*s)
        return -1;
    if (*p == '+' || *p == '-')
        neg = (*p++ == '-');
    if (!*p)
        return -1;
    limit = neg ? (unsigned long)LONG_MAX + 1ul : (unsigned long)LONG_MAX;
    for (; *p; p++) {
        unsigned d;
        if (*p < '0' || *p > '9')
            return -1;
        d = (unsigned)(*p - '0');
        if (v > (limit - d) / 10)
            return -1;
        v = v * 10 + d;
    }
    if (neg) {
        /* -(v - 1) - 1 does not overflow for v == LONG_MAX + 1 */
        long r = v ? -(long)(v - 1) - 1 : 0;
        if (r < min || r > max)
            return -1;
        *out = r;
        return 0;
    }
    if ((long)v < min || (long)v > max)
        return -1;
    *out = (long)v;
    return 0;
}

int cli_parse_u32_list(const char *s, uint32_t *vals, int count, uint32_t max)
{
    int i;
    const char *p = s;
    if (!s)
        return -1;
    for (i = 0; i < count; i++) {
        uint64_t v = 0;
        int digits = 0;
        while (*p >= '0' && *p <= '9') {
            v = v * 10 + (uint64_t)(*p - '0');
            if (v > max)
                return -1;
            p++;
            digits++;
        }
        if (!digits)
            return -1;
        vals[i] = (uint32_t)v;
        if (i + 1 < count) {
            if (*p != ',')
                return -1;
            p++;
        }
    }
    return *p ? -1 : 0;
}

int cli_ends_with(const char *name, const char *suffix)
{
    size_t n = strlen(name), m = strlen(suffix), i;
    if (m > n)
        return 0;
    for (i = 0; i < m; i++) {
        char a = name[n - m + i], b = suffix[i];
        if (a >= 'A' && a <= 'Z')
            a = (char)(a - 'A' + 'a');
        if (b >= 'A' && b <= 'Z')
            b = (char)(b - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

/* ---- command line ------------------------------------------------------- */

#define CLI_MAX_OPTS 32
/* getopt_long values of long options: index + OPT_BASE, apart from letters */
#define OPT_BASE 256

int cli_usage_error(const char *prog, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", prog);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '%s --help' for more information.\n", prog);
    return 1;
}

static int short_index(const cli_option *opts, size_t n, int c)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (opts[i].shrt && opts[i].shrt == c)
            return (int)i;
    return -1;
}

/* The usage error for getopt_long's ':' and '?' results. */
static int getopt_failure(const char *prog, const cli_option *opts, size_t n,
                          int c, const char *arg)
{
    int idx = optopt >= OPT_BASE ? optopt - OPT_BASE
                                 : short_index(opts, n, optopt);
    if (c == ':' && optopt >= OPT_BASE)
        return cli_usage_error(prog, "option '--%s' needs a value",
                               opts[idx].name);
    if (c == ':')
        return cli_usage_error(prog, "option '-%c' needs a value", optopt);
    if (optopt >= OPT_BASE)
        return cli_usage_error(prog, "option '--%s' takes no value",
                               opts[idx].name);
    if (optopt)
        return cli_usage_error(prog, "unknown option '-%c'", optopt);
    return cli_usage_error(prog, "unknown or ambiguous option '%s'", arg);
}

/* getopt_long's tables from ours: "-:" first, so that operands come back
 * in order (whatever POSIXLY_CORRECT says) and a missing value is ':'. */
static void build_getopt(const cli_option *opts, size_t n, struct option *lo,
                         char *shorts)
{
    size_t i, k = 0;
    shorts[k++] = '-';
    shorts[k++] = ':';
    for (i = 0; i < n; i++) {
        lo[i].name = opts[i].name;
        lo[i].has_arg = opts[i].arg ? required_argument : no_argument;
        lo[i].flag = NULL;
        lo[i].val = OPT_BASE + (int)i;
        if (opts[i].shrt) {
            shorts[k++] = opts[i].shrt;
            if (opts[i].arg)
                shorts[k++] = ':';
        }
    }
    shorts[k] = '\0';
    memset(&lo[n], 0, sizeof lo[n]);
}

int cli_parse_args(int argc, char **argv, const char *prog,
                   const cli_option *opts, size_t n, cli_option_fn fn,
                   void *user)
{
    struct option lo[CLI_MAX_OPTS + 1];
    char shorts[2 + 2 * CLI_MAX_OPTS + 1];
    int c, r = 0;
    if (n > CLI_MAX_OPTS)
        return cli_usage_error(prog, "too many options in the table");
    build_getopt(opts, n, lo, shorts);
    optind = 0; /* 0: a full restart of glibc's getopt */
    opterr = 0;
    while (r == 0 && (c = getopt_long(argc, argv, shorts, lo, NULL)) != -1) {
        if (c == 1)
            r = fn(user, CLI_OPERAND, optarg);
        else if (c == ':' || c == '?')
            return getopt_failure(prog, opts, n, c, argv[optind - 1]);
        else
            r = fn(user, c >= OPT_BASE ? c - OPT_BASE
                                       : short_index(opts, n, c), optarg);
    }
    for (; r == 0 && optind < argc; optind++) /* operands after "--" */
        r = fn(user, CLI_OPERAND, argv[optind]);
    return r;
}

#define HELP_COLUMN 22

void cli_print_options(FILE *f, const cli_option *opts, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        char left[64];
        const char *h = opts[i].help, *nl;
        int len;
        if (opts[i].shrt)
            len = snprintf(left, sizeof left, "  -%c, --%s%s%s", opts[i].shrt,
                           opts[i].name, opts[i].arg ? " " : "",
                           opts[i].arg ? opts[i].arg : "");
        else
            len = snprintf(left, sizeof left, "      --%s%s%s", opts[i].name,
                           opts[i].arg ? " " : "",
                           opts[i].arg ? opts[i].arg : "");
        if (len < HELP_COLUMN)
            fprintf(f, "%-*s", HELP_COLUMN, left);
        else
            fprintf(f, "%s\n%*s", left, HELP_COLUMN, "");
        while ((nl = strchr(h, '\n')) != NULL) {
            fprintf(f, "%.*s\n%*s", (int)(nl - h), h, HELP_COLUMN, "");
            h = nl + 1;
        }
        fprintf(f, "%s\n", h);
    }
}

int cli_parse_cpu(const char *prog, const char *v, int *cpu)
{
    if (strcmp(v, "auto") == 0)
        *cpu = SRSW_CPU_AUTO;
    else if (strcmp(v, "c") == 0)
        *cpu = SRSW_CPU_C;
    else
        return cli_usage_error(prog, "cpu must be 'c' or 'auto', not '%s'", v);
    return 0;
}

void cli_report_kernels(const char *prog, int cpu)
{
    fprintf(stderr, "%s: kernels: %s\n", prog, srsw_cpu_name(cpu));
}

int cli_finish_stdout(const char *prog)
{
    if (fflush(stdout) == 0 && !ferror(stdout))
        return 0;
    fprintf(stderr, "%s: cannot write to standard output: %s\n", prog,
            errno ? strerror(errno) : "write error");
    return -1;
}

/* ---- inputs of this run ------------------------------------------------- */

#define MAX_INPUTS 8
static struct { dev_t dev; ino_t ino; } inputs[MAX_INPUTS];
static size_t n_inputs;

/* Remember an opened input, so that no output replaces it. */
static void note_input(int fd)
{
    struct stat st;
    if (n_inputs < MAX_INPUTS && fstat(fd, &st) == 0) {
        inputs[n_inputs].dev = st.st_dev;
        inputs[n_inputs].ino = st.st_ino;
        n_inputs++;
    }
}

static int is_input(const struct stat *st)
{
    size_t i;
    for (i = 0; i < n_inputs; i++)
        if (inputs[i].dev == st->st_dev && inputs[i].ino == st->st_ino)
            return 1;
    return 0;
}

const char *cli_input_name(const char *path)
{
    return strcmp(path, "-") == 0 ? "standard input" : path;
}

/* ---- output files -------------------------------------------------------- */

static const char *file_kind(mode_t m)
{
    if (S_ISDIR(m))
        return "a directory";
    if (S_ISCHR(m))
        return "a character device";
    if (S_ISBLK(m))
        return "a block device";
    if (S_ISFIFO(m))
        return "a FIFO";
    if (S_ISSOCK(m))
        return "a socket";
    return "not a regular file";
}

/* Written into as they are, never replaced: a character device (/dev/null,
 * a terminal) or a FIFO.  Replacing one with a regular file would break
 * whatever reads it. */
static int is_direct(mode_t m)
{
    return S_ISCHR(m) || S_ISFIFO(m);
}

/* The file that writing `path` replaces: path itself, or the target of the
 * symbolic link path is (a link to a device or FIFO is kept as path, and
 * opened through: /dev/stdout's target may have no name, as for a pipe).
 * *exists = 0 when there is none (st unset). */
static int resolve_output(const char *path, char **target, struct stat *st,
                          int *exists, char *err, size_t errlen)
{
    struct stat lst;
    *exists = 0;
    *target = NULL;
    if (lstat(path, &lst) != 0) {
        if (errno != ENOENT) {
            cli_set_err(err, errlen, "cannot write %s: %s", path,
                        strerror(errno));
            return -1;
        }
        *target = strdup(path);
    } else if (S_ISLNK(lst.st_mode) && stat(path, st) == 0 &&
               is_direct(st->st_mode)) {
        *exists = 1;
        *target = strdup(path);
    } else if (S_ISLNK(lst.st_mode)) {
        *target = realpath(path, NULL);
        if (!*target || stat(*target, st) != 0) {
            cli_set_err(err, errlen, "cannot write %s: it is a symbolic link "
                        "to a missing file", path);
            free(*target);
            *target = NULL;
            return -1;
        }
        *exists = 1;
    } else {
        *st = lst;
        *exists = 1;
        *target = strdup(path);
    }
    if (!*target) {
        cli_set_err(err, errlen, "cannot write %s: out of memory", path);
        return -1;
    }
    return 0;
}

/* May the existing file st (reached through path) be replaced, or for a
 * device or FIFO written into? */
static int check_existing(const char *path, const char *target,
                          const struct stat *st, char *err, size_t errlen)
{
    if (!S_ISREG(st->st_mode) && !is_direct(st->st_mode)) {
        cli_set_err(err, errlen, "cannot write %s: it is %s (outputs are "
                    "regular files, which are replaced, or character devices "
                    "and FIFOs, which are written into)", path,
                    file_kind(st->st_mode));
        return -1;
    }
    if (is_input(st)) {
        cli_set_err(err, errlen, "cannot write %s: it is the input file "
                    "(write the output under another name)", path);
        return -1;
    }
    if (S_ISREG(st->st_mode) && st->st_nlink > 1) {
        cli_set_err(err, errlen, "cannot write %s: it has %lu hard links, and "
                    "replacing it would split it from the others (remove it "
                    "first, or write to a new name)", path,
                    (unsigned long)st->st_nlink);
        return -1;
    }
    if (access(target, W_OK) != 0) {
        cli_set_err(err, errlen, "cannot write %s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int check_output(const char *path, char **target, struct stat *st,
                        int *exists, char *err, size_t errlen)
{
    size_t n = strlen(path);
    if (n == 0) {
        cli_set_err(err, errlen, "empty output file name");
        return -1;
    }
    if (path[n - 1] == '/') {
        cli_set_err(err, errlen, "cannot write %s: it is a directory", path);
        return -1;
    }
    if (resolve_output(path, target, st, exists, err, errlen))
        return -1;
    if (*exists && check_existing(path, *target, st, err, errlen)) {
        free(*target);
        *target = NULL;
        return -1;
    }
    return 0;
}

int cli_check_output(const char *path, char *err, size_t errlen)
{
    char *target;
    struct stat st;
    int exists;
    if (strcmp(path, "-") == 0)
        return 0;
    if (check_output(path, &target, &st, &exists, err, errlen))
        return -1;
    free(target);
    return 0;
}

/* The temporary file that a signal must not leave behind.  Set and cleared
 * with the signals blocked; the handler only reads it. */
static char *volatile signal_tmp;

static void on_fatal_signal(int sig)
{
    char *p = signal_tmp;
    if (p)
        unlink(p);
    signal(sig, SIG_DFL);
    raise(sig); /* delivered, with the default action, once we return */
}

static void install_signal_cleanup(void)
{
    static int done;
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    size_t i;
    if (done)
        return;
    done = 1;
    for (i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
        struct sigaction old, sa;
        /* a signal ignored by our caller (nohup) stays ignored */
        if (sigaction(sigs[i], NULL, &old) != 0 || old.sa_handler == SIG_IGN)
            continue;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_fatal_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[i], &sa, NULL);
    }
}

static void block_signals(sigset_t *old)
{
    sigset_t s;
    sigemptyset(&s);
    sigaddset(&s, SIGINT);
    sigaddset(&s, SIGTERM);
    sigaddset(&s, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &s, old);
}

static void restore_signals(const sigset_t *old)
{
    pthread_sigmask(SIG_SETMASK, old, NULL);
}

/* "<dir>/.<base>.XXXXXX" next to target. */
static char *temp_name(const char *target)
{
    const char *slash = strrchr(target, '/');
    size_t dlen = slash ? (size_t)(slash - target) + 1 : 0;
    size_t cap = strlen(target) + 9;
    char *t = malloc(cap);
    if (t)
        snprintf(t, cap, "%.*s.%s.XXXXXX", (int)dlen, target, target + dlen);
    return t;
}

/* New files get 0666 & ~umask; a replaced file's mode (and, for root, its
 * owner and group) carry over. */
static int set_mode(int fd, const struct stat *old)
{
    mode_t mask;
    if (old) {
        if (geteuid() == 0 && fchown(fd, old->st_uid, old->st_gid) != 0)
            return -1;
        return fchmod(fd, old->st_mode & 0777);
    }
    mask = umask(0);
    umask(mask);
    return fchmod(fd, 0666 & ~mask);
}

static int create_temp(cli_outfile *o, char *err, size_t errlen)
{
    sigset_t old;
    install_signal_cleanup();
    o->tmp = temp_name(o->target);
    if (!o->tmp) {
        cli_set_err(err, errlen, "cannot write %s: out of memory", o->path);
        return -1;
    }
    block_signals(&old);
    o->fd = mkstemp(o->tmp);
    if (o->fd >= 0)
        signal_tmp = o->tmp;
    restore_signals(&old);
    if (o->fd < 0) {
        cli_set_err(err, errlen, "cannot create %s: %s", o->path,
                    strerror(errno));
        free(o->tmp);
        o->tmp = NULL;
        return -1;
    }
    return 0;
}

/* A device or FIFO: opened as it is (no O_CREAT, no O_TRUNC, no mode
 * change); a FIFO's open waits for a reader, as a shell's '>' does. */
static int open_direct(cli_outfile *o, char *err, size_t errlen)
{
    struct stat st;
    o->direct = 1;
    do
        o->fd = open(o->target, O_WRONLY | O_NOCTTY);
    while (o->fd < 0 && errno == EINTR);
    if (o->fd < 0) {
        cli_set_err(err, errlen, "cannot write %s: %s", o->path,
                    strerror(errno));
        return -1;
    }
    /* the name may have been replaced since it was checked */
    if (fstat(o->fd, &st) != 0 || !is_direct(st.st_mode)) {
        cli_set_err(err, errlen, "cannot write %s: it changed while being "
                    "opened (no longer a device or FIFO)", o->path);
        return -1;
    }
    return 0;
}

int cli_out_open(cli_outfile *o, const char *path, char *err, size_t errlen)
{
    struct stat st;
    int exists;
    memset(o, 0, sizeof *o);
    o->fd = -1;
    o->path = path;
    if (strcmp(path, "-") == 0) {
        o->to_stdout = 1;
        o->fd = STDOUT_FILENO;
        return 0;
    }
    if (check_output(path, &o->target, &st, &exists, err, errlen))
        return -1;
    if (exists && is_direct(st.st_mode)) {
        if (open_direct(o, err, errlen) == 0)
            return 0;
        goto fail;
    }
    if (create_temp(o, err, errlen))
        goto fail;
    if (set_mode(o->fd, exists ? &st : NULL) != 0) {
        cli_set_err(err, errlen, "cannot set the mode of %s: %s", o->tmp,
                    strerror(errno));
        goto fail;
    }
    return 0;
fail:
    cli_out_abort(o);
    return -1;
}

static int write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        size_t chunk = n > (1u << 30) ? (1u << 30) : n;
        ssize_t w = write(fd, p, chunk);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        if (w == 0) {
            errno = EIO;
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int cli_out_write(cli_outfile *o, const void *data, size_t size, char *err,
                  size_t errlen)
{
    if (write_all(o->fd, data, size) == 0)
        return 0;
    if (o->to_stdout)
        cli_set_err(err, errlen, "cannot write to standard output: %s",
                    strerror(errno));
    else
        cli_set_err(err, errlen, "cannot write %s: %s", o->path,
                    strerror(errno));
    return -1;
}

/* Make the rename durable; failure here is not fatal. */
static void sync_dir_of(const char *target)
{
    const char *slash = strrchr(target, '/');
    char *dir = slash ? strndup(target, slash == target ? 1 : (size_t)(slash - target))
                      : strdup(".");
    int dfd = dir ? open(dir, O_RDONLY) : -1;
    if (dfd >= 0) {
        (void)fsync(dfd);
        close(dfd);
    }
    free(dir);
}

int cli_out_commit(cli_outfile *o, char *err, size_t errlen)
{
    sigset_t old;
    int fd = o->fd, r;
    if (o->to_stdout)
        return 0;
    if (o->direct) {
        o->fd = -1;
        r = close(fd);
        if (r != 0)
            cli_set_err(err, errlen, "cannot write %s: %s", o->path,
                        strerror(errno));
        cli_out_abort(o);
        return r == 0 ? 0 : -1;
    }
    if (fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {
        cli_set_err(err, errlen, "cannot sync %s: %s", o->path, strerror(errno));
        goto fail;
    }
    o->fd = -1;
    if (close(fd) != 0) {
        cli_set_err(err, errlen, "cannot write %s: %s", o->path, strerror(errno));
        goto fail;
    }
    block_signals(&old);
    r = rename(o->tmp, o->target);
    if (r == 0)
        signal_tmp = NULL;
    restore_signals(&old);
    if (r != 0) {
        cli_set_err(err, errlen, "cannot write %s: %s", o->path, strerror(errno));
        goto fail;
    }
    sync_dir_of(o->target);
    free(o->tmp);
    o->tmp = NULL;
    cli_out_abort(o);
    return 0;
fail:
    cli_out_abort(o);
    return -1;
}

void cli_out_abort(cli_outfile *o)
{
    if (o->fd >= 0 && !o->to_stdout)
        close(o->fd);
    o->fd = -1;
    if (o->tmp) {
        sigset_t old;
        block_signals(&old);
        unlink(o->tmp);
        signal_tmp = NULL;
        restore_signals(&old);
        free(o->tmp);
        o->tmp = NULL;
    }
    free(o->target);
    o->target = NULL;
}

int cli_write_file_atomic(const char *path, const void *data, size_t size,
                          char *err, size_t errlen)
{
    cli_outfile o;
    if (cli_out_open(&o, path, err, errlen))
        return -1;
    if (cli_out_write(&o, data, size, err, errlen)) {
        cli_out_abort(&o);
        return -1;
    }
    return cli_out_commit(&o, err, errlen);
}

/* ---- input files --------------------------------------------------------- */

int cli_reader_open(cli_reader *r, const char *path, char *err, size_t errlen)
{
    struct stat st;
    r->is_stdin = strcmp(path, "-") == 0;
    r->name = cli_input_name(path);
    r->f = r->is_stdin ? stdin : fopen(path, "rb");
    if (!r->f) {
        cli_set_err(err, errlen, "cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    if (fstat(fileno(r->f), &st) == 0 && S_ISDIR(st.st_mode)) {
        cli_set_err(err, errlen, "cannot read %s: it is a directory", path);
        cli_reader_close(r);
        return -1;
    }
    note_input(fileno(r->f));
    return 0;
}

/* read(2), not fread: from a pipe, the bytes there are now come back at
 * once, so that a reader can stop (rswdec --level K) or show them
 * (--frames) without waiting for a whole buffer or the end of the input. */
size_t cli_reader_read(cli_reader *r, uint8_t *buf, size_t n, char *err, size_t errlen)
{
    ssize_t got;
    if (n > SSIZE_MAX)
        n = SSIZE_MAX;
    do
        got = read(fileno(r->f), buf, n);
    while (got < 0 && errno == EINTR);
    if (got < 0) {
        cli_set_err(err, errlen, "cannot read %s: %s", r->name, strerror(errno));
        return (size_t)-1;
    }
    return (size_t)got;
}

void cli_reader_close(cli_reader *r)
{
    if (r->f && !r->is_stdin)
        fclose(r->f);
    r->f = NULL;
}

/* First buffer size: the file's size when it is known, capped by max. */
static size_t initial_capacity(FILE *f, size_t max_bytes)
{
    struct stat st;
    size_t cap = 65536;
    if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 &&
        (uint64_t)st.st_size < SIZE_MAX - 1)
        cap = (size_t)st.st_size + 1; /* +1: end of file seen without growing */
    if (max_bytes != SIZE_MAX && cap > max_bytes + 1)
        cap = max_bytes + 1;
    return cap;
}

static int grow(uint8_t **buf, size_t *cap)
{
    size_t ncap = *cap <= PTRDIFF_MAX / 2 ? *cap * 2 : 0;
    uint8_t *nb = ncap ? realloc(*buf, ncap) : NULL;
    if (!nb)
        return -1;
    *buf = nb;
    *cap = ncap;
    return 0;
}

int cli_read_file(const char *path, size_t max_bytes, uint8_t **data,
                  size_t *size, char *err, size_t errlen)
{
    cli_reader r;
    uint8_t *buf;
    size_t cap, len = 0, got = 1;
    *data = NULL;
    *size = 0;
    if (cli_reader_open(&r, path, err, errlen))
        return -1;
    cap = initial_capacity(r.f, max_bytes);
    buf = malloc(cap);
    while (buf && len < max_bytes && got != 0 && got != (size_t)-1) {
        size_t want = cap - len < max_bytes - len ? cap - len : max_bytes - len;
        got = cli_reader_read(&r, buf + len, want, err, errlen);
        if (got != (size_t)-1)
            len += got;
        if (len == cap && len < max_bytes && grow(&buf, &cap)) {
            free(buf);
            buf = NULL;
        }
    }
    cli_reader_close(&r);
    if (!buf)
        cli_set_err(err, errlen, "cannot read %s: out of memory", r.name);
    if (!buf || got == (size_t)-1) {
        free(buf);
        return -1;
    }
    *data = buf;
    *size = len;
    return 0;
}

/* ---- misc ---------------------------------------------------------------- */

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static uint32_t sample_at(const uint8_t *row, size_t x, int wide)
{
    uint16_t v;
    if (!wide)
        return row[x];
    memcpy(&v, row + 2 * x, 2);
    return v;
}

int cli_psnr(const srsw_image *a, const srsw_image *b, uint32_t peak,
             double *psnr, uint32_t *max_abs_error)
{
    uint32_t x, y, maxe = 0;
    size_t n, sa, sb, row;
    double sse = 0.0, count;
    int wide;

    if (a->width != b->width || a->height != b->height ||
        a->channels != b->channels || a->bit_depth != b->bit_depth ||
        a->bit_depth < 1 || a->bit_depth > 16 || a->channels < 1 ||
        a->channels > 4)
        return -1;
    wide = a->bit_depth > 8;
    n = (size_t)a->width * a->channels;
    row = n * (wide ? 2u : 1u);
    sa = a->stride ? a->stride : row;
    sb = b->stride ? b->stride : row;
    for (y = 0; y < a->height; y++) {
        const uint8_t *ra = (const uint8_t *)a->pixels + (size_t)y * sa;
        const uint8_t *rb = (const uint8_t *)b->pixels + (size_t)y * sb;
        uint64_t rowsse = 0;
        for (x = 0; x < n; x++) {
            uint32_t va = sample_at(ra, x, wide), vb = sample_at(rb, x, wide);
            uint32_t ad = va > vb ? va - vb : vb - va;
            if (ad > maxe)
                maxe = ad;
            rowsse += (uint64_t)ad * ad;
        }
        sse += (double)rowsse;
    }
    count = (double)n * (double)a->height;
    if (peak == 0)
        peak = (1u << a->bit_depth) - 1u;
    if (sse == 0.0 || count == 0.0)
        *psnr = INFINITY;
    else
        *psnr = 10.0 * log10((double)peak * peak / (sse / count));
    if (max_abs_error)
        *max_abs_error = maxe;
    return 0;
}

void cli_print_version(const char *tool, const char *format_text)
{
    printf("%s %s (library %d.%d.%d, %s %d)\n", tool, SRSW_VERSION_STRING, srsw_version() / 10000,
           srsw_version() / 100 % 100, srsw_version() % 100, format_text, SRSW_FORMAT_VERSION);
}
