/* sample_layout.c - coded samples <-> file samples; see sample_layout.h. */
#include "sample_layout.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_util.h"

static uint32_t full(uint32_t bits)
{
    return (1u << bits) - 1u;
}

void io_layout_plain(io_layout *l, uint32_t bits)
{
    memset(l, 0, sizeof *l);
    l->mode = IO_LAYOUT_STORED;
    l->bits = l->file_bits = bits;
    l->maxval = full(bits);
}

int io_layout_needs_item(const io_layout *l)
{
    return l->mode != IO_LAYOUT_STORED || l->maxval != full(l->bits) ||
           l->sbit != 0;
}

int io_layout_format(const io_layout *l, char *buf, size_t cap)
{
    int n;
    if (l->mode == IO_LAYOUT_STORED) {
        n = snprintf(buf, cap, "stored %u", l->bits);
        if (n >= 0 && (size_t)n < cap && l->maxval != full(l->bits))
            n += snprintf(buf + n, cap - (size_t)n, " maxval %u", l->maxval);
        if (n >= 0 && (size_t)n < cap && l->sbit)
            n += snprintf(buf + n, cap - (size_t)n, " sbit %u", l->sbit);
    } else {
        n = snprintf(buf, cap, "%s %u in %u",
                     l->mode == IO_LAYOUT_REPLICATED ? "replicated"
                                                     : "zero-padded",
                     l->bits, l->file_bits);
    }
    return n >= 0 && (size_t)n < cap ? 0 : -1;
}

/* Split s (modified) into at most max blank-separated words. */
static int split_words(char *s, char **w, int max)
{
    int n = 0;
    char *p = s;
    for (;;) {
        while (*p == ' ')
            p++;
        if (!*p)
            return n;
        if (n == max)
            return -1;
        w[n++] = p;
        while (*p && *p != ' ')
            p++;
        if (*p)
            *p++ = '\0';
    }
}

static int parse_stored(char **w, int nw, io_layout *l)
{
    int i;
    long v;
    for (i = 2; i + 1 < nw; i += 2) {
        if (cli_parse_long(w[i + 1], 1, 65535, &v))
            return -1;
        if (strcmp(w[i], "maxval") == 0 && (uint32_t)v <= full(l->bits))
            l->maxval = (uint32_t)v;
        else if (strcmp(w[i], "sbit") == 0 && (uint32_t)v < l->bits)
            l->sbit = (uint32_t)v;
        else
            return -1;
    }
    return i == nw ? 0 : -1;
}

int io_layout_parse(const char *text, size_t n, io_layout *l)
{
    char buf[96], *w[6];
    int nw;
    long b, fb;
    if (n >= sizeof buf || memchr(text, '\0', n))
        return -1;
    memcpy(buf, text, n);
    buf[n] = '\0';
    nw = split_words(buf, w, 6);
    if (nw < 2 || cli_parse_long(w[1], 1, 16, &b))
        return -1;
    io_layout_plain(l, (uint32_t)b);
    if (strcmp(w[0], "stored") == 0)
        return parse_stored(w, nw, l);
    if (nw != 4 || strcmp(w[2], "in") != 0 ||
        cli_parse_long(w[3], b + 1, 16, &fb))
        return -1;
    if (strcmp(w[0], "replicated") == 0)
        l->mode = IO_LAYOUT_REPLICATED;
    else if (strcmp(w[0], "zero-padded") == 0)
        l->mode = IO_LAYOUT_PADDED;
    else
        return -1;
    l->file_bits = (uint32_t)fb;
    l->maxval = full(l->file_bits);
    l->sbit = l->bits;
    return 0;
}

int io_layout_is_item(const srsw_metadata *m)
{
    return m->kind == SRSW_META_TEXT && strcmp(m->name, IO_LAYOUT_KEY) == 0;
}

int io_layout_from_meta(const srsw_metadata *meta, size_t n,
                        uint32_t bit_depth, io_layout *l)
{
    size_t i;
    io_layout_plain(l, bit_depth);
    for (i = 0; i < n; i++) {
        if (!io_layout_is_item(&meta[i]))
            continue;
        if (meta[i].data &&
            io_layout_parse((const char *)meta[i].data, meta[i].size, l) == 0 &&
            l->bits == bit_depth)
            return 1;
        io_layout_plain(l, bit_depth);
        return -1;
    }
    return 0;
}

/* value v of s bits replicated to n bits (n >= s) */
static uint32_t replicate_bits(uint32_t v, uint32_t s, uint32_t n)
{
    uint32_t r = 0;
    int shift = (int)n - (int)s;
    while (shift > -(int)s) {
        r |= shift >= 0 ? v << shift : v >> -shift;
        shift -= (int)s;
    }
    return r & full(n);
}

uint32_t io_layout_restore_sample(const io_layout *l, uint32_t v)
{
    if (v > full(l->bits))
        v = full(l->bits);
    switch (l->mode) {
    case IO_LAYOUT_REPLICATED:
        return replicate_bits(v, l->bits, l->file_bits);
    case IO_LAYOUT_PADDED:
        return v << (l->file_bits - l->bits);
    default:
        return v > l->maxval ? l->maxval : v;
    }
}

static uint32_t get_sample(const void *row, size_t x, uint32_t depth)
{
    return depth > 8 ? ((const uint16_t *)row)[x] : ((const uint8_t *)row)[x];
}

static void put_sample(void *row, size_t x, uint32_t depth, uint32_t v)
{
    if (depth > 8)
        ((uint16_t *)row)[x] = (uint16_t)v;
    else
        ((uint8_t *)row)[x] = (uint8_t)v;
}

/* A packed image shaped like `like`, `depth` bits deep. */
static int new_image(const srsw_image *like, uint32_t depth, srsw_image *out)
{
    size_t row = srsw_image_row_bytes(like->width, like->channels, depth);
    *out = *like;
    out->bit_depth = depth;
    out->stride = row;
    out->pixels = row && like->height <= SIZE_MAX / row
                      ? malloc(row * like->height) : NULL;
    return out->pixels ? 0 : -1;
}

int io_layout_is_identity(const io_layout *l, uint32_t coded_depth)
{
    /* the decoder never gives a sample above 2^depth - 1 */
    return !io_layout_needs_item(l) && l->file_bits == coded_depth &&
           l->maxval == full(coded_depth);
}

void io_layout_restore_row(const io_layout *l, const void *coded,
                           uint32_t coded_depth, size_t nsamp, void *file)
{
    size_t x;
    if (io_layout_is_identity(l, coded_depth)) {
        memcpy(file, coded, nsamp * (coded_depth > 8 ? 2 : 1));
        return;
    }
    for (x = 0; x < nsamp; x++)
        put_sample(file, x, l->file_bits,
                   io_layout_restore_sample(l, get_sample(coded, x,
                                                          coded_depth)));
}

int io_layout_restore(const io_layout *l, const srsw_image *coded,
                      srsw_image *file)
{
    size_t n = (size_t)coded->width * coded->channels;
    size_t in_row = srsw_image_row_bytes(coded->width, coded->channels,
                                         coded->bit_depth);
    size_t stride = coded->stride ? coded->stride : in_row;
    uint32_t y;
    if (new_image(coded, l->file_bits, file))
        return -1;
    for (y = 0; y < coded->height; y++)
        io_layout_restore_row(l, (const uint8_t *)coded->pixels +
                                     (size_t)y * stride,
                              coded->bit_depth, n,
                              (uint8_t *)file->pixels + (size_t)y * file->stride);
    return 0;
}

/* Is every sample v of file restored from v >> (N - s) under l? */
static int reduces_exactly(const srsw_image *file, const io_layout *l)
{
    size_t count = (size_t)file->width * file->height * file->channels, i;
    uint32_t shift = l->file_bits - l->bits;
    for (i = 0; i < count; i++) {
        uint32_t v = get_sample(file->pixels, i, file->bit_depth);
        if (io_layout_restore_sample(l, v >> shift) != v)
            return 0;
    }
    return 1;
}

int io_layout_reduce(const srsw_image *file, uint32_t s, srsw_image *coded,
                     io_layout *l)
{
    static const int modes[2] = {IO_LAYOUT_REPLICATED, IO_LAYOUT_PADDED};
    uint32_t n = file->bit_depth;
    size_t count = (size_t)file->width * file->height * file->channels, i;
    int k;
    if (s < 1 || s >= n)
        return 0;
    for (k = 0; k < 2; k++) {
        io_layout c = {modes[k], s, n, full(n), s};
        if (!reduces_exactly(file, &c))
            continue;
        if (new_image(file, s, coded))
            return -1;
        for (i = 0; i < count; i++)
            put_sample(coded->pixels, i, s,
                       get_sample(file->pixels, i, n) >> (n - s));
        *l = c;
        return 1;
    }
    return 0;
}

uint32_t io_layout_file_error(const io_layout *l, uint32_t e)
{
    uint32_t a, worst = 0, top = full(l->bits);
    if (e > top)
        e = top;
    for (a = 0; a + e <= top; a++) {
        uint32_t d = io_layout_restore_sample(l, a + e) -
                     io_layout_restore_sample(l, a);
        if (d > worst)
            worst = d;
    }
    return worst;
}

uint32_t io_layout_coded_bound(const io_layout *l, uint32_t d)
{
    /* io_layout_file_error grows with e (restoring is monotonic) */
    uint32_t lo = 0, hi = full(l->bits);
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo + 1) / 2;
        if (io_layout_file_error(l, mid) <= d)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}
