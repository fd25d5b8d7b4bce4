/* cli_util.c - small helpers shared by rswenc and rswdec. */
#include "cli_util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (!err || errlen == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

int cli_parse_long(const char *s, long min, long max, long *out)
{
    const char *p = s;
    int neg = 0;
    unsigned long v = 0;
    if (!s || !*s)
        return -1;
    if (*p == '+' || *p == '-') {
        neg = (*p == '-');
        p++;
    }
    if (!*p)
        return -1;
    for (; *p; p++) {
        unsigned d;
        if (*p < '0' || *p > '9')
            return -1;
        d = (unsigned)(*p - '0');
        if (v > (ULONG_MAX - d) / 10)
            return -1;
        v = v * 10 + d;
    }
    if (neg) {
        if (v > (unsigned long)LONG_MAX + 1ul)
            return -1;
        if (v == (unsigned long)LONG_MAX + 1ul) {
            if (LONG_MIN < min)
                return -1;
            *out = LONG_MIN;
            return 0;
        }
        if (-(long)v < min || -(long)v > max)
            return -1;
        *out = -(long)v;
        return 0;
    }
    if (v > (unsigned long)LONG_MAX || (long)v < min || (long)v > max)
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

int cli_write_file_atomic(const char *path, const void *data, size_t size,
                          char *err, size_t errlen)
{
    char *tmp = NULL, *dir = NULL, *slash;
    int fd = -1, e;
    mode_t mask;
    size_t plen;

    if (strcmp(path, "-") == 0) {
        if (write_all(STDOUT_FILENO, (const uint8_t *)data, size) != 0) {
            set_err(err, errlen, "cannot write to standard output: %s",
                    strerror(errno));
            return -1;
        }
        return 0;
    }
    if (!*path) {
        set_err(err, errlen, "empty output file name");
        return -1;
    }
    plen = strlen(path);
    if (path[plen - 1] == '/') {
        set_err(err, errlen, "cannot write %s: is a directory", path);
        return -1;
    }
    tmp = malloc(plen + 16);
    dir = malloc(plen + 2);
    if (!tmp || !dir) {
        set_err(err, errlen, "cannot write %s: out of memory", path);
        free(tmp);
        free(dir);
        return -1;
    }
    /* Temp file next to the target: "<dir>/.<base>.XXXXXX". */
    memcpy(dir, path, plen + 1);
    slash = strrchr(dir, '/');
    if (slash) {
        size_t dlen = (size_t)(slash - dir) + 1;
        memcpy(tmp, path, dlen);
        snprintf(tmp + dlen, plen + 16 - dlen, ".%s.XXXXXX", path + dlen);
        if (slash == dir)
            dir[1] = '\0'; /* "/name" -> "/" */
        else
            *slash = '\0';
    } else {
        snprintf(tmp, plen + 16, ".%s.XXXXXX", path);
        strcpy(dir, ".");
    }
    fd = mkstemp(tmp);
    if (fd < 0) {
        e = errno;
        set_err(err, errlen, "cannot create %s: %s", path, strerror(e));
        goto fail_nofile;
    }
    /* mkstemp creates 0600; give the file the usual 0666 & ~umask. */
    mask = umask(0);
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) != 0) {
        e = errno;
        set_err(err, errlen, "cannot set mode of %s: %s", tmp, strerror(e));
        goto fail;
    }
    if (write_all(fd, (const uint8_t *)data, size) != 0) {
        e = errno;
        set_err(err, errlen, "cannot write %s: %s", path, strerror(e));
        goto fail;
    }
    if (fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {
        e = errno;
        set_err(err, errlen, "cannot sync %s: %s", path, strerror(e));
        goto fail;
    }
    if (close(fd) != 0) {
        fd = -1;
        e = errno;
        set_err(err, errlen, "cannot write %s: %s", path, strerror(e));
        goto fail;
    }
    fd = -1;
    if (rename(tmp, path) != 0) {
        e = errno;
        set_err(err, errlen, "cannot write %s: %s", path, strerror(e));
        goto fail;
    }
    /* Make the rename durable; failure here is not fatal. */
    {
        int dfd = open(dir, O_RDONLY);
        if (dfd >= 0) {
            (void)fsync(dfd);
            close(dfd);
        }
    }
    free(tmp);
    free(dir);
    return 0;
fail:
    if (fd >= 0)
        close(fd);
    unlink(tmp);
fail_nofile:
    free(tmp);
    free(dir);
    return -1;
}

int cli_reader_open(cli_reader *r, const char *path, char *err, size_t errlen)
{
    struct stat st;
    r->is_stdin = strcmp(path, "-") == 0;
    r->name = r->is_stdin ? "standard input" : path;
    if (r->is_stdin) {
        r->f = stdin;
        return 0;
    }
    r->f = fopen(path, "rb");
    if (!r->f) {
        set_err(err, errlen, "cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    if (fstat(fileno(r->f), &st) == 0 && S_ISDIR(st.st_mode)) {
        set_err(err, errlen, "cannot read %s: is a directory", path);
        fclose(r->f);
        r->f = NULL;
        return -1;
    }
    return 0;
}

size_t cli_reader_read(cli_reader *r, uint8_t *buf, size_t n, char *err, size_t errlen)
{
    size_t got = fread(buf, 1, n, r->f);
    if (got == 0 && ferror(r->f)) {
        set_err(err, errlen, "cannot read %s: %s", r->name, strerror(errno));
        return (size_t)-1;
    }
    return got;
}

void cli_reader_close(cli_reader *r)
{
    if (r->f && !r->is_stdin)
        fclose(r->f);
    r->f = NULL;
}

int cli_read_file(const char *path, size_t max_bytes, uint8_t **data,
                  size_t *size, char *err, size_t errlen)
{
    FILE *f;
    int is_stdin = strcmp(path, "-") == 0;
    uint8_t *buf = NULL;
    size_t cap = 0, len = 0;
    const char *shown = is_stdin ? "standard input" : path;

    *data = NULL;
    *size = 0;
    if (is_stdin) {
        f = stdin;
    } else {
        struct stat st;
        f = fopen(path, "rb");
        if (!f) {
            set_err(err, errlen, "cannot open %s: %s", path, strerror(errno));
            return -1;
        }
        if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
            set_err(err, errlen, "cannot read %s: is a directory", path);
            fclose(f);
            return -1;
        }
        if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
            uint64_t want = (uint64_t)st.st_size;
            if (want > max_bytes)
                want = max_bytes;
            if (want < SIZE_MAX - 1)
                cap = (size_t)want + 1;
        }
    }
    if (cap == 0)
        cap = 65536;
    if (max_bytes != SIZE_MAX && cap > max_bytes + 1)
        cap = max_bytes + 1;
    buf = malloc(cap);
    if (!buf) {
        set_err(err, errlen, "cannot read %s: out of memory", shown);
        goto fail;
    }
    while (len < max_bytes) {
        size_t want, got;
        if (len == cap) {
            size_t ncap = cap < SIZE_MAX / 2 ? cap * 2 : SIZE_MAX;
            uint8_t *nb;
            if (ncap == cap) {
                set_err(err, errlen, "cannot read %s: too large", shown);
                goto fail;
            }
            nb = realloc(buf, ncap);
            if (!nb) {
                set_err(err, errlen, "cannot read %s: out of memory", shown);
                goto fail;
            }
            buf = nb;
            cap = ncap;
        }
        want = cap - len;
        if (want > max_bytes - len)
            want = max_bytes - len;
        got = fread(buf + len, 1, want, f);
        len += got;
        if (got < want) {
            if (ferror(f)) {
                set_err(err, errlen, "cannot read %s: %s", shown,
                        strerror(errno));
                goto fail;
            }
            break; /* EOF */
        }
    }
    if (!is_stdin)
        fclose(f);
    *data = buf;
    *size = len;
    return 0;
fail:
    free(buf);
    if (!is_stdin)
        fclose(f);
    return -1;
}

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int cli_psnr(const srsw_image *a, const srsw_image *b, double *psnr,
             uint32_t *max_abs_error)
{
    uint32_t x, y;
    size_t n, sa, sb, row;
    double sse = 0.0, peak, count;
    uint32_t maxe = 0;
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
            int32_t va, vb, d;
            uint32_t ad;
            if (wide) {
                uint16_t ua, ub;
                memcpy(&ua, ra + 2 * (size_t)x, 2);
                memcpy(&ub, rb + 2 * (size_t)x, 2);
                va = ua;
                vb = ub;
            } else {
                va = ra[x];
                vb = rb[x];
            }
            d = va - vb;
            ad = (uint32_t)(d < 0 ? -d : d);
            if (ad > maxe)
                maxe = ad;
            rowsse += (uint64_t)ad * ad;
        }
        sse += (double)rowsse;
    }
    count = (double)n * (double)a->height;
    peak = (double)((1u << a->bit_depth) - 1u);
    if (sse == 0.0 || count == 0.0)
        *psnr = INFINITY;
    else
        *psnr = 10.0 * log10(peak * peak / (sse / count));
    if (max_abs_error)
        *max_abs_error = maxe;
    return 0;
}

/* Matches argv[*i] against a long option (--name or --name=value) and/or a
 * short one (-c, -cVALUE).  For options that take a value, *val receives it
 * (taken from the next argument when not attached).  Returns 1 on a match,
 * 0 otherwise, -1 when the value is missing, -2 when a value is attached to
 * a long option that takes none. */
int cli_match_opt(int argc, char **argv, int *i, const char *lng, char shrt,
                  int takes_value, const char **val)
{
    const char *a = argv[*i];
    size_t n;
    if (lng && a[0] == '-' && a[1] == '-') {
        n = strlen(lng);
        if (strncmp(a + 2, lng, n) == 0 && (a[2 + n] == '\0' || a[2 + n] == '=')) {
            if (!takes_value)
                return a[2 + n] == '\0' ? 1 : -2;
            if (a[2 + n] == '=') {
                *val = a + 3 + n;
                return 1;
            }
            if (*i + 1 >= argc)
                return -1;
            *val = argv[++*i];
            return 1;
        }
        return 0;
    }
    if (shrt && a[0] == '-' && a[1] == shrt) {
        if (!takes_value)
            return a[2] == '\0' ? 1 : 0;
        if (a[2]) {
            *val = a + 2;
            return 1;
        }
        if (*i + 1 >= argc)
            return -1;
        *val = argv[++*i];
        return 1;
    }
    return 0;
}
