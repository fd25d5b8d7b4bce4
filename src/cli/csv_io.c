/* csv_io.c - CSV time series and curves, reading and writing; see
 * signal_io.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "signal_io_int.h"

static const uint64_t pow10_tab[IO_CSV_MAX_DECIMALS + 1] = {
    1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull,
    10000000ull, 100000000ull, 1000000000ull, 10000000000ull,
    100000000000ull, 1000000000000ull, 10000000000000ull,
    100000000000000ull, 1000000000000000ull, 10000000000000000ull,
    100000000000000000ull, 1000000000000000000ull};

/* ---- lines and fields ------------------------------------------------------ */

typedef struct csv_src {
    const char *p;
    size_t size, pos;
    size_t line_no;    /* of the line last returned, 1-based */
    int crlf;          /* -1 until the first line end */
    int final_newline; /* the line last returned ended with a line end */
    const char *name;
    char *err;
    size_t errlen;
} csv_src;

typedef struct csv_line {
    const char *p;
    size_t n;  /* without the line end */
    size_t no; /* line number */
} csv_line;

/* The next line: 1, 0 at the end, -1 (message set) when it is malformed.
 * One line end for the whole file, so that writing can reproduce it. */
static int next_line(csv_src *s, csv_line *l)
{
    const char *p = s->p + s->pos, *nl;
    size_t n;
    if (s->pos >= s->size)
        return 0;
    nl = memchr(p, '\n', s->size - s->pos);
    n = nl ? (size_t)(nl - p) : s->size - s->pos;
    s->pos += n + (nl != NULL);
    s->line_no++;
    s->final_newline = nl != NULL;
    if (nl) {
        int cr = n > 0 && p[n - 1] == '\r';
        if (s->crlf < 0)
            s->crlf = cr;
        if (cr != s->crlf) {
            io_sig_err(s->err, s->errlen, s->name, "line %zu ends in %s, the "
                       "lines before it in %s (mixed line ends)", s->line_no,
                       cr ? "CR LF" : "LF", cr ? "LF" : "CR LF");
            return -1;
        }
        n -= (size_t)cr;
    }
    if (memchr(p, '\r', n) || memchr(p, '\0', n)) {
        io_sig_err(s->err, s->errlen, s->name, "line %zu holds a %s", s->line_no,
                   memchr(p, '\0', n) ? "NUL byte" : "carriage return");
        return -1;
    }
    l->p = p;
    l->n = n;
    l->no = s->line_no;
    return 1;
}

typedef struct csv_fields {
    const char *p;
    size_t n, pos;
    int done;
    char sep;
} csv_fields;

static void fields_init(csv_fields *f, const csv_line *l, char sep)
{
    f->p = l->p;
    f->n = l->n;
    f->pos = 0;
    f->done = 0;
    f->sep = sep;
}

/* Length of a quoted field at p (rest bytes), or 0 when its quote is not
 * closed or the closing quote is not followed by the separator. */
static size_t quoted_len(const char *p, size_t rest, char sep)
{
    size_t k = 1;
    while (k < rest) {
        if (p[k] != '"') {
            k++;
        } else if (k + 1 < rest && p[k + 1] == '"') {
            k += 2; /* "" is a quote */
        } else {
            k++;
            return k == rest || p[k] == sep ? k : 0;
        }
    }
    return 0;
}

/* The next field, verbatim: 1, 0 after the last, -1 for bad quoting. */
static int next_field(csv_fields *f, const char **start, size_t *len)
{
    const char *p = f->p + f->pos, *q;
    size_t rest = f->n - f->pos, k;
    if (f->done)
        return 0;
    if (rest > 0 && p[0] == '"') {
        k = quoted_len(p, rest, f->sep);
        if (k == 0)
            return -1;
    } else {
        q = memchr(p, f->sep, rest);
        k = q ? (size_t)(q - p) : rest;
    }
    *start = p;
    *len = k;
    if (k < rest)
        f->pos += k + 1;
    else
        f->done = 1;
    return 1;
}

/* The separator: the first ',', ';' or TAB outside quotes in the header. */
static char find_separator(const csv_line *l)
{
    size_t i;
    int quoted = 0;
    for (i = 0; i < l->n; i++) {
        char c = l->p[i];
        if (c == '"')
            quoted = !quoted;
        else if (!quoted && (c == ',' || c == ';' || c == '\t'))
            return c;
    }
    return ',';
}

/* ---- numbers --------------------------------------------------------------- */

enum { NUM_OK, NUM_EMPTY, NUM_SYNTAX, NUM_LEADING_ZERO, NUM_DECIMALS, NUM_RANGE };

typedef struct csv_num {
    uint64_t mant; /* the digits, without the point */
    size_t dec;    /* digits after the point */
    size_t tz;     /* trailing zeros among those */
    int neg, plus;
} csv_num;

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Digits of s[*i..n) into v->mant; *range set on overflow; count returned. */
static size_t lex_digits(const char *s, size_t n, size_t *i, csv_num *v,
                         int *range, int frac)
{
    size_t start = *i;
    for (; *i < n && is_digit(s[*i]); (*i)++) {
        unsigned d = (unsigned)(s[*i] - '0');
        if (v->mant > (UINT64_MAX - d) / 10)
            *range = 1;
        else
            v->mant = v->mant * 10 + d;
        if (frac)
            v->tz = d == 0 ? v->tz + 1 : 0;
    }
    return *i - start;
}

/* [+-](0|[1-9][0-9]*)[.[0-9]+], at most 18 decimals, |v| < 2^63. */
static int lex_number(const char *s, size_t n, csv_num *v)
{
    size_t i = 0, int_digits;
    int range = 0;
    memset(v, 0, sizeof *v);
    if (n == 0)
        return NUM_EMPTY;
    if (s[0] == '+' || s[0] == '-') {
        v->neg = s[0] == '-';
        v->plus = s[0] == '+';
        i++;
    }
    int_digits = lex_digits(s, n, &i, v, &range, 0);
    if (int_digits == 0)
        return NUM_SYNTAX;
    if (i < n && s[i] == '.') {
        i++;
        v->dec = lex_digits(s, n, &i, v, &range, 1);
        if (v->dec == 0)
            return NUM_SYNTAX;
    }
    if (i != n)
        return NUM_SYNTAX;
    if (int_digits > 1 && s[v->neg || v->plus] == '0')
        return NUM_LEADING_ZERO;
    if (v->dec > IO_CSV_MAX_DECIMALS)
        return NUM_DECIMALS;
    return range || v->mant > (uint64_t)INT64_MAX ? NUM_RANGE : NUM_OK;
}

/* v on a grid of `decimals` (>= v->dec); -1 when it does not fit. */
static int scale_number(const csv_num *v, uint32_t decimals, int64_t *out)
{
    uint64_t f = pow10_tab[decimals - v->dec];
    if (v->mant > (uint64_t)INT64_MAX / f)
        return -1;
    *out = (int64_t)(v->mant * f);
    if (v->neg)
        *out = -*out;
    return 0;
}

/* ---- reading ----------------------------------------------------------------- */

typedef struct csv_col_stat {
    size_t first_num_line; /* 0: no cell is a number (a text column) */
    size_t text_bytes;     /* the cells with their NULs */
    uint32_t max_dec, min_dec;
    uint32_t tz_min, tz_max; /* decimals of cells with trailing zeros */
    int any_tz;
    uint32_t plus, nonneg, negzero;
    size_t filled;         /* text: bytes of the pool used */
} csv_col_stat;

typedef struct csv_reader {
    csv_src src;
    size_t body;         /* offset of the first data line */
    size_t body_line;    /* its line number - 1 */
    char sep;
    uint32_t ncols;
    uint32_t rows;       /* data rows (pass 2: the current one) */
    csv_col_stat *st;
    io_signal *out;
} csv_reader;

static int csv_fail(csv_reader *r, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

static int csv_fail(csv_reader *r, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    io_sig_err(r->src.err, r->src.errlen, r->src.name, "%s", msg);
    return -1;
}

/* A verbatim copy of n bytes as a string. */
static char *dup_n(const char *p, size_t n)
{
    char *s = malloc(n + 1);
    if (s) {
        memcpy(s, p, n);
        s[n] = '\0';
    }
    return s;
}

static int add_comment(csv_reader *r, const csv_line *l)
{
    io_csv_info *c = &r->out->csv;
    char **nc = realloc(c->comments, (c->comment_count + 1) * sizeof *nc);
    if (!nc)
        return csv_fail(r, "out of memory");
    c->comments = nc;
    if (!(nc[c->comment_count] = dup_n(l->p, l->n)))
        return csv_fail(r, "out of memory");
    c->comment_count++;
    return 0;
}

/* Header fields into csv.columns (as text columns until classified). */
static int read_names(csv_reader *r, const csv_line *l)
{
    io_csv_info *c = &r->out->csv;
    csv_fields f;
    const char *s;
    size_t n;
    int k, all_numbers = 1;
    csv_num v;
    fields_init(&f, l, r->sep);
    while ((k = next_field(&f, &s, &n)) > 0) {
        if (c->column_count >= IO_CSV_MAX_COLUMNS)
            return csv_fail(r, "more than %u columns", IO_CSV_MAX_COLUMNS);
        if (!(c->columns[c->column_count].name = dup_n(s, n)))
            return csv_fail(r, "out of memory");
        c->columns[c->column_count++].channel = IO_CSV_TEXT;
        all_numbers &= lex_number(s, n, &v) == NUM_OK;
    }
    if (k < 0)
        return csv_fail(r, "line %zu: a quote is not closed, or text "
                        "follows a closing quote", l->no);
    if (all_numbers)
        return csv_fail(r, "no header row: line %zu holds numbers (the "
                        "first line after the '#' comments must name the "
                        "columns)", l->no);
    return 0;
}

/* Comments, the header, the separator; src is left at the first data row. */
static int read_preamble(csv_reader *r)
{
    csv_line l;
    int k;
    while ((k = next_line(&r->src, &l)) > 0 && l.n > 0 && l.p[0] == '#')
        if (add_comment(r, &l))
            return -1;
    if (k < 0)
        return -1;
    if (k == 0)
        return csv_fail(r, r->out->csv.comment_count ? "no header row (only "
                        "'#' comments)" : "empty file");
    if (l.n == 0)
        return csv_fail(r, "line %zu is empty: the header row must name the "
                        "columns", l.no);
    r->sep = find_separator(&l);
    r->out->csv.columns = calloc(IO_CSV_MAX_COLUMNS, sizeof *r->out->csv.columns);
    if (!r->out->csv.columns)
        return csv_fail(r, "out of memory");
    if (read_names(r, &l))
        return -1;
    r->ncols = r->out->csv.column_count;
    r->body = r->src.pos;
    r->body_line = r->src.line_no;
    return 0;
}

typedef int (*cell_fn)(csv_reader *r, uint32_t col, const char *s, size_t n,
                       size_t line);

/* Every data row through fn, cell by cell; the row count in r->rows. */
static int scan_rows(csv_reader *r, cell_fn fn)
{
    csv_line l;
    csv_fields f;
    const char *s;
    size_t n;
    int k, fk;
    r->src.pos = r->body;
    r->src.line_no = r->body_line;
    for (r->rows = 0; (k = next_line(&r->src, &l)) > 0; r->rows++) {
        uint32_t col = 0;
        if (l.n > 0 && l.p[0] == '#')
            return csv_fail(r, "line %zu: '#' comment lines are only "
                            "allowed before the header", l.no);
        if (r->rows == IO_SIG_MAX_LENGTH)
            return csv_fail(r, "more than %u data rows",
                            IO_SIG_MAX_LENGTH);
        fields_init(&f, &l, r->sep);
        while ((fk = next_field(&f, &s, &n)) > 0 && col < r->ncols)
            if (fn(r, col++, s, n, l.no))
                return -1;
        if (fk < 0)
            return csv_fail(r, "line %zu: a quote is not closed, or text "
                            "follows a closing quote", l.no);
        if (fk > 0 || col < r->ncols) {
            return csv_fail(r, "line %zu has %s%u fields, the header %u "
                            "(ragged row)", l.no, fk > 0 ? "more than " : "",
                            col, r->ncols);
        }
    }
    return k;
}

/* Pass 1: which columns hold numbers, their decimals, the text sizes. */
static int stat_cell(csv_reader *r, uint32_t col, const char *s, size_t n,
                     size_t line)
{
    csv_col_stat *st = &r->st[col];
    csv_num v;
    st->text_bytes += n + 1;
    if (lex_number(s, n, &v) != NUM_OK)
        return 0;
    if (!st->first_num_line)
        st->first_num_line = line;
    if (v.dec > st->max_dec)
        st->max_dec = (uint32_t)v.dec;
    return 0;
}

static const char *num_problem(int code)
{
    switch (code) {
    case NUM_EMPTY: return "an empty cell";
    case NUM_LEADING_ZERO: return "a leading zero (it would not be written "
                                  "back) in";
    case NUM_DECIMALS: return "more than 18 decimals in";
    case NUM_RANGE: return "a number too large for 64 bits in";
    default: return "not a number of the form -123.45:";
    }
}

static int bad_number(csv_reader *r, uint32_t col, const char *s, size_t n,
                      size_t line, const char *why)
{
    return csv_fail(r, "line %zu (data row %u), column %u (%.40s): %s '%.*s' "
                    "(the column holds numbers, as at line %zu; empty cells "
                    "and NaN are not supported)", line, r->rows + 1, col + 1,
                    r->out->csv.columns[col].name, why, n > 40 ? 40 : (int)n,
                    s, r->st[col].first_num_line);
}

/* The number's print facts, for choosing the column's format. */
static void note_format(csv_col_stat *st, const csv_num *v, uint8_t *cell)
{
    uint32_t d = (uint32_t)v->dec;
    int negzero = v->neg && v->mant == 0;
    if (d < st->min_dec)
        st->min_dec = d;
    if (v->tz) {
        st->tz_min = st->any_tz && st->tz_min < d ? st->tz_min : d;
        st->tz_max = st->any_tz && st->tz_max > d ? st->tz_max : d;
        st->any_tz = 1;
    }
    st->plus += (uint32_t)v->plus;
    st->nonneg += (uint32_t)!v->neg;
    st->negzero += (uint32_t)negzero;
    *cell = (uint8_t)(d | (v->plus ? IO_CSV_CELL_PLUS : 0) |
                      (negzero ? IO_CSV_CELL_NEGZERO : 0));
}

/* Pass 2: numbers onto the column's grid, text into the column's pool. */
static int fill_cell(csv_reader *r, uint32_t col, const char *s, size_t n,
                     size_t line)
{
    io_csv_column *c = &r->out->csv.columns[col];
    csv_col_stat *st = &r->st[col];
    io_sig_channel *ch;
    csv_num v;
    int code;
    if (c->channel == IO_CSV_TEXT) {
        memcpy(c->text + st->filled, s, n);
        c->text[st->filled + n] = '\0';
        c->offset[r->rows] = st->filled;
        st->filled += n + 1;
        return 0;
    }
    ch = &r->out->ch[c->channel];
    code = lex_number(s, n, &v);
    if (code != NUM_OK)
        return bad_number(r, col, s, n, line, num_problem(code));
    if (scale_number(&v, ch->decimals, &ch->samples[r->rows]))
        return bad_number(r, col, s, n, line, "a number too large for 64 "
                          "bits on the column's grid of its most decimals:");
    note_format(st, &v, &ch->fmt.cell[r->rows]);
    return 0;
}

/* Numeric columns become channels; memory for pass 2, sizes checked. */
static int classify(csv_reader *r)
{
    io_signal *s = r->out;
    uint32_t col, nch = 0;
    if (r->rows == 0)
        return csv_fail(r, "no data rows after the header");
    for (col = 0; col < r->ncols; col++)
        nch += r->st[col].first_num_line != 0;
    if (nch == 0 || nch > IO_SIG_MAX_CHANNELS)
        return nch ? csv_fail(r, "%u numeric columns (at most %u channels)",
                              nch, IO_SIG_MAX_CHANNELS)
                   : csv_fail(r, "no numeric column");
    if (io_signal_alloc(s, nch, r->rows, r->src.name, r->src.err,
                        r->src.errlen))
        return -1;
    for (nch = 0, col = 0; col < r->ncols; col++) {
        io_csv_column *c = &s->csv.columns[col];
        csv_col_stat *st = &r->st[col];
        if (st->first_num_line) {
            c->channel = (int32_t)nch;
            s->ch[nch].decimals = st->max_dec;
            st->min_dec = st->max_dec;
            if (!(s->ch[nch++].fmt.cell = malloc(r->rows)))
                return csv_fail(r, "out of memory");
        } else if (!(c->text = malloc(st->text_bytes)) ||
                   !(c->offset = malloc((size_t)r->rows * sizeof *c->offset))) {
            return csv_fail(r, "out of memory");
        }
    }
    return 0;
}

/* The most compact print format that reproduces every cell. */
static void choose_format(io_sig_channel *ch, const csv_col_stat *st)
{
    io_csv_numfmt *f = &ch->fmt;
    int plus_all = st->plus == st->nonneg && st->nonneg > 0;
    f->plus = (uint8_t)plus_all;
    f->min_decimals = (uint8_t)st->min_dec;
    if (st->negzero || (st->plus && !plus_all) ||
        (st->min_dec != ch->decimals && st->any_tz &&
         (st->tz_min != st->min_dec || st->tz_max != st->min_dec))) {
        f->style = IO_CSV_PER_CELL;
        f->plus = 0;
        f->min_decimals = 0;
        return;
    }
    f->style = st->min_dec == ch->decimals ? IO_CSV_FIXED : IO_CSV_TRIMMED;
    if (f->style == IO_CSV_FIXED)
        f->min_decimals = 0;
    free(f->cell);
    f->cell = NULL;
}

static int csv_parse(csv_reader *r)
{
    uint32_t col;
    if (read_preamble(r))
        return -1;
    r->st = calloc(r->ncols, sizeof *r->st);
    if (!r->st)
        return csv_fail(r, "out of memory");
    if (scan_rows(r, stat_cell) || classify(r) || scan_rows(r, fill_cell))
        return -1;
    for (col = 0; col < r->ncols; col++) {
        int32_t c = r->out->csv.columns[col].channel;
        if (c >= 0)
            choose_format(&r->out->ch[c], &r->st[col]);
    }
    r->out->csv.separator = r->sep;
    r->out->csv.crlf = (uint8_t)(r->src.crlf == 1);
    r->out->csv.final_newline = (uint8_t)r->src.final_newline;
    return 0;
}

int io_read_csv_mem(const uint8_t *data, size_t size, const char *name,
                    io_signal *out, char *err, size_t errlen)
{
    csv_reader r;
    int bom = size >= 3 && memcmp(data, "\xEF\xBB\xBF", 3) == 0;
    int rc;
    memset(&r, 0, sizeof r);
    r.src.p = (const char *)data + (bom ? 3 : 0);
    r.src.size = size - (bom ? 3 : 0);
    r.src.crlf = -1;
    r.src.name = name ? name : "input";
    r.src.err = err;
    r.src.errlen = errlen;
    r.out = out;
    io_signal_init(out);
    rc = size == 0 ? csv_fail(&r, "empty file") : csv_parse(&r);
    free(r.st);
    if (rc) {
        io_signal_free(out);
        return -1;
    }
    out->csv.bom = (uint8_t)bom;
    out->format = IO_SIG_CSV;
    return 0;
}

/* ---- curves ------------------------------------------------------------------- */

/* Does a header name (quotes aside) equal want, ASCII case-insensitive? */
static int name_is(const char *name, const char *want)
{
    size_t n = strlen(name), i;
    if (n >= 2 && name[0] == '"' && name[n - 1] == '"') {
        name++;
        n -= 2;
    }
    if (n != strlen(want))
        return 0;
    for (i = 0; i < n; i++) {
        char c = name[i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != want[i])
            return 0;
    }
    return 1;
}

/* The channel of the numeric column named want: >= 0, -1 when absent,
 * -2 (message set) when it is twice there or not numeric. */
static int curve_channel(const io_signal *s, const char *want,
                         const char *name, char *err, size_t errlen)
{
    uint32_t i;
    int found = -1;
    for (i = 0; i < s->csv.column_count; i++) {
        if (!name_is(s->csv.columns[i].name, want))
            continue;
        if (found != -1 || s->csv.columns[i].channel < 0) {
            io_sig_err(err, errlen, name, found != -1 ? "two '%s' columns"
                       : "the '%s' column does not hold numbers", want);
            return -2;
        }
        found = s->csv.columns[i].channel;
    }
    return found;
}

/* contour_start from the contour channel: runs numbered base, base+1, ... */
static int contour_runs(io_signal *s, const io_sig_channel *ch,
                        const char *name, char *err, size_t errlen)
{
    uint32_t i, k = 0;
    const int64_t *v = ch->samples;
    if (ch->decimals || ch->fmt.plus || ch->fmt.style == IO_CSV_PER_CELL) {
        io_sig_err(err, errlen, name, "the contour column must hold plain "
                   "integers (0, 1, 2, ...)");
        return -1;
    }
    for (i = 1; i < s->length; i++) {
        if (v[i] == v[i - 1])
            continue;
        if (v[i - 1] == INT64_MAX || v[i] != v[i - 1] + 1) {
            io_sig_err(err, errlen, name, "line %zu: contour %lld follows "
                       "contour %lld (contours must be numbered in order, "
                       "each in one run of rows)", s->csv.comment_count + 2 + i,
                       (long long)v[i], (long long)v[i - 1]);
            return -1;
        }
        k++;
    }
    s->contour_start = malloc(((size_t)k + 1) * sizeof *s->contour_start);
    if (!s->contour_start) {
        io_sig_err(err, errlen, name, "out of memory");
        return -1;
    }
    for (s->contour_count = 1, s->contour_start[0] = 0, i = 1; i < s->length; i++)
        if (v[i] != v[i - 1])
            s->contour_start[s->contour_count++] = i;
    s->contour_base = v[0];
    return 0;
}

/* Channels reordered to x, y, [z], the others; the contour one dropped. */
static void curve_reorder(io_signal *s, const int first[3], int contour)
{
    io_sig_channel old[IO_SIG_MAX_CHANNELS];
    int map[IO_SIG_MAX_CHANNELS];
    uint32_t c, i, n = 0;
    memcpy(old, s->ch, sizeof old);
    for (i = 0; i < 3; i++)
        if (first[i] >= 0)
            map[first[i]] = (int)n++;
    for (c = 0; c < s->channels; c++)
        if ((int)c != first[0] && (int)c != first[1] && (int)c != first[2])
            map[c] = (int)c == contour ? IO_CSV_CONTOUR : (int)n++;
    memset(s->ch, 0, sizeof s->ch);
    for (c = 0; c < s->channels; c++) {
        if (map[c] >= 0)
            s->ch[map[c]] = old[c];
        else {
            free(old[c].samples);
            free(old[c].fmt.cell);
        }
    }
    for (i = 0; i < s->csv.column_count; i++)
        if (s->csv.columns[i].channel >= 0)
            s->csv.columns[i].channel = map[s->csv.columns[i].channel];
    s->channels = n;
}

static int make_curve(io_signal *s, const char *name, char *err, size_t errlen)
{
    static const char *axes[3] = {"x", "y", "z"};
    int first[3], contour, i;
    for (i = 0; i < 3; i++) {
        first[i] = curve_channel(s, axes[i], name, err, errlen);
        if (first[i] == -2)
            return -1;
        if (first[i] == -1 && i < 2) {
            io_sig_err(err, errlen, name, "no '%s' column: a curve needs "
                       "numeric x and y columns", axes[i]);
            return -1;
        }
    }
    contour = curve_channel(s, "contour", name, err, errlen);
    if (contour == -2)
        return -1;
    if (contour >= 0) {
        if (contour_runs(s, &s->ch[contour], name, err, errlen))
            return -1;
    } else if (!(s->contour_start = calloc(1, sizeof *s->contour_start))) {
        io_sig_err(err, errlen, name, "out of memory");
        return -1;
    } else {
        s->contour_count = 1;
    }
    curve_reorder(s, first, contour);
    s->curve_dims = first[2] >= 0 ? 3 : 2;
    return 0;
}

int io_read_curve_mem(const uint8_t *data, size_t size, const char *name,
                      io_signal *out, char *err, size_t errlen)
{
    if (!name)
        name = "input";
    if (io_read_csv_mem(data, size, name, out, err, errlen))
        return -1;
    if (make_curve(out, name, err, errlen)) {
        io_signal_free(out);
        return -1;
    }
    return 0;
}

/* ---- writing ------------------------------------------------------------------- */

typedef struct csv_buf {
    char *p;
    size_t n, cap;
    int oom;
} csv_buf;

static void put(csv_buf *b, const char *s, size_t n)
{
    if (b->oom || n == 0)
        return;
    if (n > b->cap - b->n) {
        size_t cap = b->cap ? b->cap : 4096;
        char *np;
        while (cap - b->n < n && cap <= SIZE_MAX / 2)
            cap *= 2;
        np = cap - b->n >= n ? realloc(b->p, cap) : NULL;
        if (!np) {
            b->oom = 1;
            return;
        }
        b->p = np;
        b->cap = cap;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
}

static void put_str(csv_buf *b, const char *s) { put(b, s, strlen(s)); }

/* sample / 10^(grid - dec), exactly, with dec decimals and the sign. */
static void put_number(csv_buf *b, int64_t sample, uint32_t grid, uint32_t dec,
                       unsigned flags)
{
    int64_t v = sample / (int64_t)pow10_tab[grid - dec];
    uint64_t u = v < 0 ? 0 - (uint64_t)v : (uint64_t)v;
    char text[48];
    int n;
    const char *sign = v < 0 || (v == 0 && (flags & IO_CSV_CELL_NEGZERO)) ? "-"
                     : flags & IO_CSV_CELL_PLUS ? "+" : "";
    if (dec == 0)
        n = snprintf(text, sizeof text, "%s%llu", sign, (unsigned long long)u);
    else
        n = snprintf(text, sizeof text, "%s%llu.%0*llu", sign,
                     (unsigned long long)(u / pow10_tab[dec]), (int)dec,
                     (unsigned long long)(u % pow10_tab[dec]));
    put(b, text, (size_t)n);
}

/* Decimals a TRIMMED cell prints: its significant ones, at least min. */
static uint32_t trimmed_decimals(int64_t sample, uint32_t grid, uint32_t min)
{
    uint64_t u = sample < 0 ? 0 - (uint64_t)sample : (uint64_t)sample;
    uint32_t d = grid;
    while (d > min && u % 10 == 0) {
        u /= 10;
        d--;
    }
    return d;
}

/* How channel c prints sample i: decimals and IO_CSV_CELL_* flags. */
static unsigned cell_format(const io_sig_channel *ch, uint32_t i,
                            uint32_t *dec)
{
    const io_csv_numfmt *f = &ch->fmt;
    unsigned flags;
    if (f->style == IO_CSV_PER_CELL) {
        *dec = f->cell[i] & IO_CSV_CELL_DECIMALS;
        return f->cell[i] & ~IO_CSV_CELL_DECIMALS;
    }
    flags = f->plus && ch->samples[i] >= 0 ? IO_CSV_CELL_PLUS : 0;
    *dec = f->style == IO_CSV_TRIMMED
               ? trimmed_decimals(ch->samples[i], ch->decimals, f->min_decimals)
               : ch->decimals;
    return flags;
}

static void put_eol(csv_buf *b, const io_csv_info *L)
{
    put(b, L->crlf ? "\r\n" : "\n", L->crlf ? 2 : 1);
}

static void put_row(csv_buf *b, const io_signal *s, const io_csv_info *L,
                    uint32_t row, uint32_t contour)
{
    uint32_t col, dec;
    char id[32];
    for (col = 0; col < L->column_count; col++) {
        const io_csv_column *c = &L->columns[col];
        if (col)
            put(b, &L->separator, 1);
        if (c->channel == IO_CSV_TEXT) {
            put_str(b, c->text + c->offset[row]);
        } else if (c->channel == IO_CSV_CONTOUR) {
            snprintf(id, sizeof id, "%lld", (long long)(s->contour_base + contour));
            put_str(b, id);
        } else {
            const io_sig_channel *ch = &s->ch[c->channel];
            unsigned flags = cell_format(ch, row, &dec);
            put_number(b, ch->samples[row], ch->decimals, dec, flags);
        }
    }
}

static void put_csv(csv_buf *b, const io_signal *s, const io_csv_info *L)
{
    uint32_t row, contour = 0;
    size_t i;
    if (L->bom)
        put(b, "\xEF\xBB\xBF", 3);
    for (i = 0; i < L->comment_count; i++) {
        put_str(b, L->comments[i]);
        put_eol(b, L);
    }
    for (i = 0; i < L->column_count; i++) {
        if (i)
            put(b, &L->separator, 1);
        put_str(b, L->columns[i].name);
    }
    if (s->length > 0 || L->final_newline)
        put_eol(b, L);
    for (row = 0; row < s->length; row++) {
        while (contour + 1 < s->contour_count &&
               s->contour_start[contour + 1] <= row)
            contour++;
        put_row(b, s, L, row, contour);
        if (row + 1 < s->length || L->final_newline)
            put_eol(b, L);
    }
}

/* ---- checks before writing ------------------------------------------------- */

/* Is t one field that reads back as itself (no line break, separator only
 * inside quotes, no '#' starting a line)? */
static int field_ok(const char *t, char sep, int first)
{
    csv_line l;
    csv_fields f;
    const char *s;
    size_t n;
    l.p = t;
    l.n = strlen(t);
    if (memchr(t, '\n', l.n) || memchr(t, '\r', l.n) || (first && t[0] == '#'))
        return 0;
    fields_init(&f, &l, sep);
    return next_field(&f, &s, &n) == 1 && n == l.n;
}

static int check_channel(const io_signal *s, uint32_t c, const char *name,
                         char *err, size_t errlen)
{
    const io_sig_channel *ch = &s->ch[c];
    const io_csv_numfmt *f = &ch->fmt;
    uint32_t i, dec;
    if (!ch->samples || ch->decimals > IO_CSV_MAX_DECIMALS ||
        f->style > IO_CSV_PER_CELL || f->min_decimals > ch->decimals ||
        (f->style == IO_CSV_PER_CELL && !f->cell)) {
        io_sig_err(err, errlen, name, "channel %u: invalid grid or number "
                   "format", c);
        return -1;
    }
    for (i = 0; f->style == IO_CSV_PER_CELL && i < s->length; i++) {
        dec = f->cell[i] & IO_CSV_CELL_DECIMALS;
        if (dec > ch->decimals ||
            ch->samples[i] % (int64_t)pow10_tab[ch->decimals - dec]) {
            io_sig_err(err, errlen, name, "channel %u sample %u: %lld cannot "
                       "be written with %u of the grid's %u decimals", c, i,
                       (long long)ch->samples[i], dec, ch->decimals);
            return -1;
        }
    }
    return 0;
}

static int check_contours(const io_signal *s, const char *name, char *err,
                          size_t errlen)
{
    uint32_t k;
    for (k = 0; k < s->contour_count; k++)
        if (k ? s->contour_start[k] <= s->contour_start[k - 1] ||
                    s->contour_start[k] >= s->length
              : s->contour_start[0] != 0) {
            io_sig_err(err, errlen, name, "contour %u starts at row %u: "
                       "contours must start at 0 and go up", k,
                       s->contour_start[k]);
            return -1;
        }
    if (s->contour_count &&
        (s->contour_base < INT64_MIN / 2 || s->contour_base > INT64_MAX / 2)) {
        io_sig_err(err, errlen, name, "contour base out of range");
        return -1;
    }
    return 0;
}

/* Every channel in exactly one column; text columns with their cells. */
static int check_columns(const io_signal *s, const io_csv_info *L,
                         const char *name, char *err, size_t errlen)
{
    uint64_t seen = 0;
    uint32_t col, row;
    for (col = 0; col < L->column_count; col++) {
        const io_csv_column *c = &L->columns[col];
        int ok = c->name && field_ok(c->name, L->separator, col == 0);
        if (c->channel >= 0)
            ok = ok && (uint32_t)c->channel < s->channels &&
                 !(seen >> c->channel & 1);
        if (c->channel >= 0)
            seen |= (uint64_t)1 << (c->channel & 63);
        else if (c->channel == IO_CSV_CONTOUR)
            ok = ok && s->contour_count > 0;
        else
            ok = ok && c->channel == IO_CSV_TEXT && c->text && c->offset;
        for (row = 0; ok && c->channel == IO_CSV_TEXT && row < s->length; row++)
            ok = field_ok(c->text + c->offset[row], L->separator, col == 0);
        if (!ok) {
            io_sig_err(err, errlen, name, "CSV column %u is invalid (its name, "
                       "channel or cells)", col + 1);
            return -1;
        }
    }
    if (seen != (s->channels == 64 ? ~(uint64_t)0 : ((uint64_t)1 << s->channels) - 1)) {
        io_sig_err(err, errlen, name, "the CSV columns do not name every "
                   "channel once");
        return -1;
    }
    return 0;
}

static int check_layout(const io_signal *s, const io_csv_info *L,
                        const char *name, char *err, size_t errlen)
{
    size_t i;
    uint32_t c;
    if (s->channels < 1 || s->channels > IO_SIG_MAX_CHANNELS ||
        (L->separator != ',' && L->separator != ';' && L->separator != '\t') ||
        L->column_count > IO_CSV_MAX_COLUMNS) {
        io_sig_err(err, errlen, name, "invalid signal or CSV layout (%u "
                   "channels, separator 0x%02x)", s->channels,
                   (unsigned char)L->separator);
        return -1;
    }
    for (i = 0; i < L->comment_count; i++)
        if (L->comments[i][0] != '#' || strpbrk(L->comments[i], "\r\n")) {
            io_sig_err(err, errlen, name, "comment %zu does not start with "
                       "'#' or breaks the line", i + 1);
            return -1;
        }
    for (c = 0; c < s->channels; c++)
        if (check_channel(s, c, name, err, errlen))
            return -1;
    return check_contours(s, name, err, errlen) ||
           check_columns(s, L, name, err, errlen) ? -1 : 0;
}

/* The layout of a signal not read from a CSV: ch1,ch2,... or x,y[,z] for
 * a curve (then contour when there are several), ',' and LF. */
static void default_layout(const io_signal *s, io_csv_info *L,
                           io_csv_column *cols, char names[][16])
{
    uint32_t c, n = 0;
    memset(L, 0, sizeof *L);
    L->separator = ',';
    L->final_newline = 1;
    for (c = 0; c < s->channels; c++, n++) {
        if (c < s->curve_dims && c < 3)
            snprintf(names[n], 16, "%c", "xyz"[c]);
        else
            snprintf(names[n], 16, "ch%u", c + 1);
        cols[n].name = names[n];
        cols[n].channel = (int32_t)c;
    }
    if (s->contour_count > 1) {
        snprintf(names[n], 16, "contour");
        cols[n].name = names[n];
        cols[n++].channel = IO_CSV_CONTOUR;
    }
    L->columns = cols;
    L->column_count = n;
}

int io_encode_csv(const io_signal *s, const char *name, uint8_t **out,
                  size_t *out_size, char *err, size_t errlen)
{
    io_csv_column cols[IO_SIG_MAX_CHANNELS + 1];
    char names[IO_SIG_MAX_CHANNELS + 1][16];
    io_csv_info def;
    const io_csv_info *L = &s->csv;
    csv_buf b = {NULL, 0, 0, 0};
    if (!name)
        name = "output";
    *out = NULL;
    *out_size = 0;
    memset(cols, 0, sizeof cols);
    if (s->csv.column_count == 0 && s->channels <= IO_SIG_MAX_CHANNELS) {
        default_layout(s, &def, cols, names);
        L = &def;
    }
    if (check_layout(s, L, name, err, errlen))
        return -1;
    put_csv(&b, s, L);
    if (!b.p && !b.oom) /* nothing to write: still a buffer to free */
        b.oom = !(b.p = malloc(1));
    if (b.oom) {
        free(b.p);
        io_sig_err(err, errlen, name, "out of memory");
        return -1;
    }
    *out = (uint8_t *)b.p;
    *out_size = b.n;
    return 0;
}
