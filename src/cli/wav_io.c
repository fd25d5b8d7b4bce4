/* wav_io.c - RIFF/WAVE PCM reading and writing; see signal_io.h. */
#include <stdlib.h>
#include <string.h>

#include "image_io_int.h" /* io_warn: one warning handler for all the I/O */
#include "signal_io_int.h"

#define WAVE_FORMAT_PCM 0x0001u
#define WAVE_FORMAT_IEEE_FLOAT 0x0003u
#define WAVE_FORMAT_EXTENSIBLE 0xFFFEu
#define EXT_FIELDS 24u /* cbSize, valid bits, channel mask, subformat */

/* KSDATAFORMAT_SUBTYPE_*: the format tag (2 bytes LE), then this. */
static const uint8_t guid_tail[14] = {0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80,
                                      0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71};

static uint32_t rd16(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }

static uint32_t rd32(const uint8_t *p)
{
    return rd16(p) | rd16(p + 2) << 16;
}

static uint8_t *wr16(uint8_t *o, uint32_t v)
{
    o[0] = (uint8_t)v;
    o[1] = (uint8_t)(v >> 8);
    return o + 2;
}

static uint8_t *wr32(uint8_t *o, uint32_t v)
{
    return wr16(wr16(o, v & 0xffff), v >> 16);
}

/* ---- format checks (shared by reading and writing) ----------------------- */

static const char *tag_name(uint32_t tag)
{
    switch (tag) {
    case 0x0002: return "MS ADPCM";
    case 0x0006: return "A-law";
    case 0x0007: return "mu-law";
    case 0x0011: return "IMA ADPCM";
    case 0x0031: return "GSM 6.10";
    case 0x0050: return "MPEG";
    case 0x0055: return "MPEG layer 3";
    default: return "compressed or unknown";
    }
}

/* The PCM tag, or the subformat of an EXTENSIBLE fmt: extra is the fmt
 * chunk after its first 16 bytes.  -1 with a message when not integer PCM. */
static int check_tag(uint32_t tag, const uint8_t *extra, uint32_t n,
                     const char *name, char *err, size_t errlen)
{
    if (tag == WAVE_FORMAT_EXTENSIBLE) {
        if (n < EXT_FIELDS || rd16(extra) < EXT_FIELDS - 2) {
            io_sig_err(err, errlen, name, "WAVE_FORMAT_EXTENSIBLE fmt chunk of "
                       "%u bytes (cbSize %u): the fields need 40 bytes",
                       16 + n, n >= 2 ? rd16(extra) : 0);
            return -1;
        }
        if (memcmp(extra + 10, guid_tail, sizeof guid_tail) != 0) {
            io_sig_err(err, errlen, name, "WAVE_FORMAT_EXTENSIBLE with an "
                       "unknown subformat GUID (only PCM is supported)");
            return -1;
        }
        tag = rd16(extra + 8);
    }
    if (tag == WAVE_FORMAT_PCM)
        return 0;
    if (tag == WAVE_FORMAT_IEEE_FLOAT)
        io_sig_err(err, errlen, name, "floating-point WAV is not supported: "
                   "rsw codes integer samples (convert to 16-, 24- or 32-bit "
                   "PCM)");
    else
        io_sig_err(err, errlen, name, "%s WAV (format tag 0x%04x) is not "
                   "supported: only uncompressed PCM", tag_name(tag), tag);
    return -1;
}

static int check_shape(uint32_t channels, uint32_t bits, uint32_t rate,
                       const char *name, char *err, size_t errlen)
{
    if (channels == 0 || channels > IO_SIG_MAX_CHANNELS)
        io_sig_err(err, errlen, name, "%u channels (1..%u supported)",
                   channels, IO_SIG_MAX_CHANNELS);
    else if (bits != 8 && bits != 16 && bits != 24 && bits != 32)
        io_sig_err(err, errlen, name, "%u bits per sample not supported (8, "
                   "16, 24 or 32)", bits);
    else if (rate == 0)
        io_sig_err(err, errlen, name, "sample rate 0");
    else
        return 0;
    return -1;
}

int io_wav_info_init(io_wav_info *w, uint32_t sample_rate, uint32_t channels,
                     uint32_t bits)
{
    uint64_t byte_rate = (uint64_t)sample_rate * channels * (bits / 8);
    if (check_shape(channels, bits, sample_rate, "", NULL, 0) ||
        byte_rate > UINT32_MAX)
        return -1;
    memset(w, 0, sizeof *w);
    w->format_tag = WAVE_FORMAT_PCM;
    w->sample_rate = sample_rate;
    w->byte_rate = (uint32_t)byte_rate;
    return 0;
}

/* ---- reading --------------------------------------------------------------- */

typedef struct wav_reader {
    const uint8_t *p;
    size_t size;  /* of the file */
    size_t end;   /* of the RIFF form, at most size */
    const char *name;
    io_signal *out;
    uint32_t channels, bits, block;
    int have_fmt, have_data, warned;
    char *err;
    size_t errlen;
} wav_reader;

static int wav_header(wav_reader *r)
{
    uint64_t riff_end;
    if (r->size >= 4 && memcmp(r->p, "RF64", 4) == 0) {
        io_sig_err(r->err, r->errlen, r->name, "RF64 (64-bit WAV) is not "
                   "supported");
        return -1;
    }
    if (r->size < 12 || memcmp(r->p, "RIFF", 4) != 0) {
        io_sig_err(r->err, r->errlen, r->name, r->size < 12 && r->size >= 4 &&
                   memcmp(r->p, "RIFF", 4) == 0 ? "truncated RIFF header (%zu "
                   "of 12 bytes)" : "not a RIFF file (%zu bytes)", r->size);
        return -1;
    }
    if (memcmp(r->p + 8, "WAVE", 4) != 0) {
        io_sig_err(r->err, r->errlen, r->name, "a RIFF file but not WAVE "
                   "(form type '%.4s')", (const char *)r->p + 8);
        return -1;
    }
    riff_end = (uint64_t)rd32(r->p + 4) + 8;
    r->end = riff_end < r->size ? (size_t)riff_end : r->size;
    if (riff_end < 12) {
        io_sig_err(r->err, r->errlen, r->name, "RIFF size %u is too small",
                   rd32(r->p + 4));
        return -1;
    }
    return 0;
}

/* Keep the fmt fields the signal does not hold, and the bytes after the
 * first 16 verbatim (cbSize, EXTENSIBLE fields, anything a writer added). */
static int wav_fmt_keep(wav_reader *r, const uint8_t *b, uint32_t n)
{
    io_wav_info *w = &r->out->wav;
    w->format_tag = (uint16_t)rd16(b);
    w->sample_rate = rd32(b + 4);
    w->byte_rate = rd32(b + 8);
    w->fmt_extra_size = n - 16;
    w->fmt_extra = malloc(n - 16 ? n - 16 : 1);
    if (!w->fmt_extra) {
        io_sig_err(r->err, r->errlen, r->name, "out of memory");
        return -1;
    }
    memcpy(w->fmt_extra, b + 16, n - 16);
    r->have_fmt = 1;
    return 0;
}

/* The fmt chunk: integer PCM of a shape a signal holds. */
static int wav_fmt(wav_reader *r, const uint8_t *b, uint32_t n)
{
    uint32_t tag = rd16(b), align;
    if (r->have_fmt || n < 16) {
        io_sig_err(r->err, r->errlen, r->name, r->have_fmt ? "a second fmt "
                   "chunk" : "fmt chunk of %u bytes (at least 16)", n);
        return -1;
    }
    if (check_tag(tag, b + 16, n - 16, r->name, r->err, r->errlen))
        return -1;
    r->channels = rd16(b + 2);
    r->bits = rd16(b + 14);
    align = rd16(b + 12);
    if (check_shape(r->channels, r->bits, rd32(b + 4), r->name, r->err,
                    r->errlen))
        return -1;
    r->block = r->channels * (r->bits / 8);
    if (align != r->block) {
        io_sig_err(r->err, r->errlen, r->name, "block align %u, but %u "
                   "channels of %u bits need %u", align, r->channels, r->bits,
                   r->block);
        return -1;
    }
    if (tag == WAVE_FORMAT_EXTENSIBLE && rd16(b + 18) > r->bits) {
        io_sig_err(r->err, r->errlen, r->name, "%u valid bits in %u-bit "
                   "samples", rd16(b + 18), r->bits);
        return -1;
    }
    return wav_fmt_keep(r, b, n);
}

/* Append a chunk to the list; data NULL makes a placeholder. */
static int wav_keep(wav_reader *r, const char *id, const uint8_t *data,
                    uint32_t n)
{
    io_wav_info *w = &r->out->wav;
    io_wav_chunk *c;
    if (w->chunk_count >= IO_WAV_MAX_CHUNKS) {
        io_sig_err(r->err, r->errlen, r->name, "more than %u chunks",
                   IO_WAV_MAX_CHUNKS);
        return -1;
    }
    c = realloc(w->chunks, (w->chunk_count + 1) * sizeof *c);
    if (!c) {
        io_sig_err(r->err, r->errlen, r->name, "out of memory");
        return -1;
    }
    w->chunks = c;
    c += w->chunk_count;
    memcpy(c->id, id, 4);
    c->size = n;
    c->data = NULL;
    if (data && !(c->data = malloc(n ? n : 1))) {
        io_sig_err(r->err, r->errlen, r->name, "out of memory");
        return -1;
    }
    if (data)
        memcpy(c->data, data, n);
    w->chunk_count++;
    return 0;
}

/* Little-endian PCM frames into planar samples (8-bit stays unsigned). */
static void wav_unpack(wav_reader *r, const uint8_t *b, uint32_t frames)
{
    io_signal *s = r->out;
    uint32_t i, c, nb = r->bits / 8;
    for (c = 0; c < r->channels; c++) {
        s->ch[c].pcm_bits = r->bits;
        s->ch[c].pcm_unsigned = r->bits == 8;
    }
    for (i = 0; i < frames; i++)
        for (c = 0; c < r->channels; c++, b += nb) {
            int64_t v;
            if (nb == 1)
                v = b[0];
            else if (nb == 2)
                v = (int16_t)rd16(b);
            else if (nb == 3)
                v = (int32_t)((uint32_t)b[0] << 8 | (uint32_t)b[1] << 16 |
                              (uint32_t)b[2] << 24) >> 8;
            else
                v = (int32_t)rd32(b);
            s->ch[c].samples[i] = v;
        }
}

/* The data chunk: n bytes at b, avail bytes left in the form.  A size past
 * the end (or the streaming 0xFFFFFFFF) is clamped to whole frames. */
static int wav_data(wav_reader *r, const uint8_t *b, uint32_t n, size_t avail)
{
    if (!r->have_fmt || r->have_data) {
        io_sig_err(r->err, r->errlen, r->name, r->have_data ? "a second data "
                   "chunk" : "the data chunk comes before the fmt chunk");
        return -1;
    }
    if (n == 0xFFFFFFFFu || n > avail) {
        uint32_t got = avail < 0xFFFFFFFFu ? (uint32_t)avail : 0xFFFFFFFFu;
        got -= got % r->block;
        io_warn("%s: the data chunk says %u bytes, the file has %zu: reading "
                "%u frames (a streamed or cut WAV)", r->name, n, avail,
                got / r->block);
        r->warned = 1;
        n = got;
    } else if (n % r->block) {
        io_sig_err(r->err, r->errlen, r->name, "data chunk of %u bytes is not "
                   "a whole number of %u-byte frames", n, r->block);
        return -1;
    }
    if (wav_keep(r, "data", NULL, n) ||
        io_signal_alloc(r->out, r->channels, n / r->block, r->name, r->err,
                        r->errlen))
        return -1;
    wav_unpack(r, b, n / r->block);
    r->have_data = 1;
    return 0;
}

/* One chunk at *pos; *pos moves past it (and its pad byte). */
static int wav_chunk(wav_reader *r, size_t *pos)
{
    const uint8_t *h = r->p + *pos;
    size_t avail;
    uint32_t n;
    if (r->end - *pos < 8) {
        io_sig_err(r->err, r->errlen, r->name, "truncated chunk header at "
                   "byte %zu (%zu bytes left)", *pos, r->end - *pos);
        return -1;
    }
    n = rd32(h + 4);
    avail = r->end - *pos - 8;
    if (memcmp(h, "data", 4) == 0) {
        if (wav_data(r, h + 8, n, avail))
            return -1;
        n = r->out->wav.chunks[r->out->wav.chunk_count - 1].size;
    } else if (n > avail) {
        io_sig_err(r->err, r->errlen, r->name, "truncated '%.4s' chunk at "
                   "byte %zu: %u bytes, %zu left", (const char *)h, *pos, n,
                   avail);
        return -1;
    } else if (memcmp(h, "fmt ", 4) == 0) {
        if (wav_fmt(r, h + 8, n) || wav_keep(r, "fmt ", NULL, n))
            return -1;
    } else if (wav_keep(r, (const char *)h, h + 8, n)) {
        return -1;
    }
    /* a pad byte missing at the very end is tolerated (written back) */
    *pos += 8 + (size_t)n;
    if ((n & 1) && *pos < r->end)
        (*pos)++;
    return 0;
}

static int wav_parse(wav_reader *r)
{
    size_t pos = 12;
    io_wav_info *w = &r->out->wav;
    if (wav_header(r))
        return -1;
    while (pos < r->end && !(r->have_data && r->warned))
        if (wav_chunk(r, &pos))
            return -1;
    if (!r->have_fmt || !r->have_data) {
        io_sig_err(r->err, r->errlen, r->name, "no %s chunk",
                   r->have_fmt ? "data" : "fmt");
        return -1;
    }
    if (!r->warned && (uint64_t)rd32(r->p + 4) + 8 > r->size)
        io_warn("%s: the RIFF size says %llu bytes, the file has %zu", r->name,
                (unsigned long long)rd32(r->p + 4) + 8, r->size);
    if (r->end < r->size) {
        w->trailer_size = r->size - r->end;
        w->trailer = malloc(w->trailer_size);
        if (!w->trailer) {
            io_sig_err(r->err, r->errlen, r->name, "out of memory");
            return -1;
        }
        memcpy(w->trailer, r->p + r->end, w->trailer_size);
    }
    return 0;
}

int io_read_wav_mem(const uint8_t *data, size_t size, const char *name,
                    io_signal *out, char *err, size_t errlen)
{
    wav_reader r;
    memset(&r, 0, sizeof r);
    r.p = data;
    r.size = size;
    r.name = name ? name : "input";
    r.out = out;
    r.err = err;
    r.errlen = errlen;
    io_signal_init(out);
    if (wav_parse(&r)) {
        io_signal_free(out);
        return -1;
    }
    out->format = IO_SIG_WAV;
    return 0;
}

/* ---- writing --------------------------------------------------------------- */

/* Every channel of channel 0's PCM depth (checked by the caller), every
 * sample within its range: checked before the output is allocated. */
static int check_samples(const io_signal *s, const char *name, char *err,
                         size_t errlen)
{
    uint32_t c, i, bits = s->ch[0].pcm_bits;
    int64_t lo = bits == 8 ? 0 : -((int64_t)1 << (bits - 1));
    int64_t hi = bits == 8 ? 255 : -lo - 1;
    for (c = 0; c < s->channels; c++) {
        const io_sig_channel *ch = &s->ch[c];
        if (ch->decimals != 0 || !ch->samples) {
            io_sig_err(err, errlen, name, "channel %u has %u decimals: a WAV "
                       "holds integers", c, ch->decimals);
            return -1;
        }
        if (ch->pcm_bits != bits || ch->pcm_unsigned != (bits == 8)) {
            io_sig_err(err, errlen, name, "channel %u is %u-bit%s, channel 0 "
                       "%u-bit (a WAV holds one depth; 8-bit is unsigned, the "
                       "others signed)", c, ch->pcm_bits, ch->pcm_unsigned ?
                       " unsigned" : "", bits);
            return -1;
        }
        for (i = 0; i < s->length; i++)
            if (ch->samples[i] < lo || ch->samples[i] > hi) {
                io_sig_err(err, errlen, name, "channel %u sample %u is %lld, "
                           "outside %u-bit PCM", c, i,
                           (long long)ch->samples[i], bits);
                return -1;
            }
    }
    return 0;
}

/* The chunk list holds one fmt, then one data placeholder. */
static int check_chunks(const io_wav_info *w, const char *name, char *err,
                        size_t errlen)
{
    size_t i;
    int fmt = 0, data = 0;
    for (i = 0; i < w->chunk_count; i++) {
        const io_wav_chunk *c = &w->chunks[i];
        int is_fmt = memcmp(c->id, "fmt ", 4) == 0;
        int is_data = memcmp(c->id, "data", 4) == 0;
        if ((is_fmt && fmt++) || (is_data && (data++ || !fmt)) ||
            (!is_fmt && !is_data && c->size && !c->data)) {
            io_sig_err(err, errlen, name, "WAV chunk list: chunk %zu '%.4s' "
                       "out of place or without data", i, c->id);
            return -1;
        }
    }
    if (w->chunk_count && (!fmt || !data)) {
        io_sig_err(err, errlen, name, "WAV chunk list without %s",
                   fmt ? "data" : "fmt");
        return -1;
    }
    return 0;
}

/* Bytes of the RIFF form (after "RIFF" and its size), or 0 when too big. */
static uint64_t form_size(const io_wav_info *w, uint64_t fmt_n, uint64_t data_n)
{
    uint64_t total = 4;
    size_t i;
    if (!w->chunk_count)
        return 4 + 8 + fmt_n + (fmt_n & 1) + 8 + data_n + (data_n & 1);
    for (i = 0; i < w->chunk_count; i++) {
        uint64_t n = memcmp(w->chunks[i].id, "fmt ", 4) == 0 ? fmt_n
                   : memcmp(w->chunks[i].id, "data", 4) == 0 ? data_n
                   : w->chunks[i].size;
        total += 8 + n + (n & 1);
    }
    return total;
}

static int check_wav(const io_signal *s, const char *name, uint32_t *bits,
                     uint64_t *total, char *err, size_t errlen)
{
    const io_wav_info *w = &s->wav;
    uint64_t data_n;
    if (w->format_tag == 0) {
        io_sig_err(err, errlen, name, "no WAV format (sample rate) for this "
                   "signal");
        return -1;
    }
    *bits = s->ch[0].pcm_bits;
    if (check_shape(s->channels, *bits, w->sample_rate, name, err, errlen) ||
        check_samples(s, name, err, errlen) ||
        check_tag(w->format_tag, w->fmt_extra, w->fmt_extra_size, name, err,
                  errlen) ||
        check_chunks(w, name, err, errlen))
        return -1;
    data_n = (uint64_t)s->length * s->channels * (*bits / 8);
    *total = form_size(w, 16 + (uint64_t)w->fmt_extra_size, data_n);
    if (data_n > UINT32_MAX || *total > UINT32_MAX ||
        *total + 8 + w->trailer_size > SIZE_MAX) {
        io_sig_err(err, errlen, name, "%u frames of %u channels are too long "
                   "for a WAV (4 GiB)", s->length, s->channels);
        return -1;
    }
    return 0;
}

static uint8_t *put_fmt(uint8_t *o, const io_signal *s, uint32_t bits)
{
    const io_wav_info *w = &s->wav;
    uint32_t n = 16 + w->fmt_extra_size;
    memcpy(o, "fmt ", 4);
    o = wr32(o + 4, n);
    o = wr16(o, w->format_tag);
    o = wr16(o, s->channels);
    o = wr32(o, w->sample_rate);
    o = wr32(o, w->byte_rate);
    o = wr16(o, s->channels * (bits / 8));
    o = wr16(o, bits);
    if (w->fmt_extra_size)
        memcpy(o, w->fmt_extra, w->fmt_extra_size);
    o += w->fmt_extra_size;
    if (n & 1)
        *o++ = 0;
    return o;
}

static uint8_t *put_data(uint8_t *o, const io_signal *s, uint32_t bits)
{
    uint32_t i, c, nb = bits / 8;
    uint32_t n = s->length * s->channels * nb; /* checked: fits */
    memcpy(o, "data", 4);
    o = wr32(o + 4, n);
    for (i = 0; i < s->length; i++)
        for (c = 0; c < s->channels; c++) {
            uint32_t v = (uint32_t)s->ch[c].samples[i];
            if (nb == 1)
                *o++ = (uint8_t)v;
            else if (nb == 2)
                o = wr16(o, v & 0xffff);
            else if (nb == 3) {
                o = wr16(o, v & 0xffff);
                *o++ = (uint8_t)(v >> 16);
            } else
                o = wr32(o, v);
        }
    if (n & 1)
        *o++ = 0;
    return o;
}

static uint8_t *put_chunk(uint8_t *o, const io_wav_chunk *c)
{
    memcpy(o, c->id, 4);
    o = wr32(o + 4, c->size);
    if (c->size)
        memcpy(o, c->data, c->size);
    o += c->size;
    if (c->size & 1)
        *o++ = 0;
    return o;
}

int io_encode_wav(const io_signal *s, const char *name, uint8_t **out,
                  size_t *out_size, char *err, size_t errlen)
{
    const io_wav_info *w = &s->wav;
    uint64_t total;
    uint32_t bits;
    uint8_t *buf, *o;
    size_t i;
    if (!name)
        name = "output";
    *out = NULL;
    *out_size = 0;
    if (check_wav(s, name, &bits, &total, err, errlen))
        return -1;
    buf = malloc((size_t)total + 8 + w->trailer_size);
    if (!buf) {
        io_sig_err(err, errlen, name, "out of memory");
        return -1;
    }
    memcpy(buf, "RIFF", 4);
    o = wr32(buf + 4, (uint32_t)total);
    memcpy(o, "WAVE", 4);
    o += 4;
    if (!w->chunk_count)
        o = put_data(put_fmt(o, s, bits), s, bits);
    for (i = 0; i < w->chunk_count; i++)
        o = memcmp(w->chunks[i].id, "fmt ", 4) == 0 ? put_fmt(o, s, bits)
          : memcmp(w->chunks[i].id, "data", 4) == 0 ? put_data(o, s, bits)
          : put_chunk(o, &w->chunks[i]);
    if (w->trailer_size)
        memcpy(o, w->trailer, w->trailer_size);
    *out = buf;
    *out_size = (size_t)total + 8 + w->trailer_size;
    return 0;
}
