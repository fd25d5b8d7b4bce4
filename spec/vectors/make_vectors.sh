#!/usr/bin/env bash
# make_vectors.sh - regenerate the rsw conformance vectors and SHA256SUMS.
#
# Run from anywhere, after `make all`:   bash spec/vectors/make_vectors.sh [--keep]
#
# --keep: do not re-encode the encoded vectors (keep the committed ones):
# encode only the signal and curve vectors and the images with the Chaikin
# and Faber rules that are missing, then remake the crafted and derived
# vectors of make_crafted.py, SHA256SUMS and ERRORS.
# Use it when vectors are added, so that an encoder change does not change
# the existing ones.
#
# The format-version-1 vectors (names without the v2_ prefix) are never
# re-encoded: the encoder now writes version 2 only.  They were made by
# rswenc of libsrsw 1.0.0 (format version 1) with the options listed below
# and are kept as committed; they test the version-1 decoding path.
#
# The source images are synthetic and made here by a small C program (integer
# arithmetic only, so every platform makes the same bytes); they are encoded
# with ./rswenc, decoded with ./rswdec (PAM output), and the decoded samples
# are hashed as defined in README.md:
#   packed interleaved samples, rows top to bottom, left to right, channels in
#   file order; 1 byte per sample when the bit depth is <= 8, otherwise
#   2 bytes little-endian.
#
# Regenerating is only needed when the format or the reference encoder
# changes on purpose; the vectors and SHA256SUMS are committed.
#
# The signal and curve vectors (format version 2, HEAD kind 1 and 2; names
# v2_sig_*, v2_crv_*) are encoded from CSV and WAV files made by the same C
# program (integer arithmetic only) and hashed from srsw_signal_decode's
# samples by sigdump, a small program linked with libsrsw.a (README.md:
# two's complement, ceil(depth / 8) bytes little-endian per sample).
#
# The vectors the encoder cannot write (coefficients that reach the
# decoder's clamps, RGBA without colour transform, damaged ancillary chunks,
# an oversized meta item) are made by make_crafted.py (python3), byte by
# byte from the format document; their hashes come from ./rswdec like the
# others, and refdec.py must agree.
set -euo pipefail
KEEP=0
[ "${1:-}" = --keep ] && KEEP=1

cd "$(dirname "$0")/../.."
ROOT=$(pwd)
OUT="$ROOT/spec/vectors"
ENC="$ROOT/rswenc"
DEC="$ROOT/rswdec"
CC=${CC:-cc}
[ -x "$ENC" ] && [ -x "$DEC" ] || { echo "make_vectors: build ./rswenc and ./rswdec first (make all)" >&2; exit 2; }
command -v python3 >/dev/null 2>&1 || { echo "make_vectors: python3 is needed (make_crafted.py)" >&2; exit 2; }

W="$ROOT/build/vectors"
rm -rf "$W"
mkdir -p "$W"

cat >"$W/vecgen.c" <<'EOF'
/* vecgen - helper of make_vectors.sh.
 *   vecgen pam W H C MAXVAL SEED OUT      synthetic image as PAM
 *   vecgen pngtext W H SEED KEY TEXT OUT  8-bit gray PNG with one tEXt chunk
 *                                         (stored deflate, written by hand)
 *   vecgen addchunk IN OUT AFTER TYPE TEXT  copy an .rsw file, inserting an
 *                                         ancillary chunk TYPE (data TEXT)
 *                                         after chunk number AFTER (0 = HEAD)
 *   vecgen chunks FILE                    print "index type offset length"
 *   vecgen raw PAM                        samples as hashed (see README.md)
 *   vecgen series N C BITS SEED SHAPE OUT  signal as CSV: a header row, C
 *                                         integer columns (SHAPE 0: tones
 *                                         that saturate at the BITS-bit
 *                                         range; 1: one calm block of 1024,
 *                                         then a rough one; 2: runs at the
 *                                         maximum between runs of noise)
 *   vecgen wav N C BITS SEED OUT          SHAPE 0 as PCM WAV, 8/16/24 bits
 *   vecgen curve Z SEED OUT N0 [N1 ...]   closed contours of N0, N1, ...
 *                                         points as CSV x,y[,z],contour
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint32_t rng;
static uint32_t rnd16(void) { rng = rng * 1664525u + 1013904223u; return rng >> 16; }

/* One sample in 0..65535: ramps per channel, a disc with a sharp edge that
 * inverts the ramp, a checker patch of fine texture, stripes, and +-1/64 of
 * noise; alpha (channel 3 of RGBA, 1 of gray+alpha) has transparent,
 * opaque and graded rows. */
static uint32_t sample(uint32_t x, uint32_t y, uint32_t c, uint32_t w, uint32_t h, uint32_t C) {
    int64_t gx = w > 1 ? (int64_t)x * 65535 / (w - 1) : 32768;
    int64_t gy = h > 1 ? (int64_t)y * 65535 / (h - 1) : 32768;
    int alpha = (C == 2 && c == 1) || (C == 4 && c == 3);
    int64_t u;
    if (alpha) {
        if (y < h / 5) u = 0;
        else if (y >= h - h / 5) u = 65535;
        else u = 65535 - gx / 3 - (int64_t)((x * 7 + y * 3) % 16) * 1024;
    } else {
        switch (c) {
        case 0: u = (3 * gx + gy) / 4; break;
        case 1: u = (3 * gy + 65535 - gx) / 4; break;
        default: u = (gx + gy) / 2; break;
        }
        int64_t dx = 2 * (int64_t)x - w, dy = 2 * (int64_t)y - h;
        int64_t r = (w < h ? w : h) * 3 / 5 + 1;
        if (dx * dx + dy * dy < r * r) u = 65535 - u;
        if (x < w / 3 && y < h / 3 && ((x / 2 + y / 2) & 1)) u = u / 2 + 16384;
        if (y % 11 == 5 && x > w / 2) u = (c == 1) ? 60000 : 3000;
    }
    u += (int64_t)(rnd16() % 2049) - 1024;
    if (u < 0) u = 0;
    if (u > 65535) u = 65535;
    return (uint32_t)u;
}

static int cmd_pam(char **a) {
    uint32_t w = (uint32_t)atol(a[0]), h = (uint32_t)atol(a[1]), C = (uint32_t)atol(a[2]);
    uint32_t maxval = (uint32_t)atol(a[3]);
    rng = (uint32_t)atol(a[4]) * 2654435761u + 12345u;
    static const char *tup[5] = {"", "GRAYSCALE", "GRAYSCALE_ALPHA", "RGB", "RGB_ALPHA"};
    FILE *f = fopen(a[5], "wb");
    if (!f || C < 1 || C > 4) return 1;
    fprintf(f, "P7\nWIDTH %u\nHEIGHT %u\nDEPTH %u\nMAXVAL %u\nTUPLTYPE %s\nENDHDR\n", w, h, C, maxval, tup[C]);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            for (uint32_t c = 0; c < C; c++) {
                uint32_t v = (uint32_t)(((uint64_t)sample(x, y, c, w, h, C) * maxval + 32767) / 65535);
                if (maxval > 255) { fputc((int)(v >> 8), f); fputc((int)(v & 255), f); }
                else fputc((int)v, f);
            }
    return fclose(f) != 0;
}

static uint32_t crc_tab[256];
static void crc_init(void) {
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_tab[n] = c;
    }
}
static uint32_t crc32_upd(uint32_t crc, const uint8_t *p, size_t n) {
    crc = ~crc;
    while (n--) crc = crc_tab[(crc ^ *p++) & 255] ^ (crc >> 8);
    return ~crc;
}
static void put32(uint8_t *p, uint32_t v) { p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v; }
static uint32_t get32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }

static void chunk(FILE *f, const char *type, const uint8_t *d, uint32_t n) {
    uint8_t b[8];
    put32(b, n);
    memcpy(b + 4, type, 4);
    fwrite(b, 1, 8, f);
    if (n) fwrite(d, 1, n, f);
    uint32_t c = crc32_upd(0, (const uint8_t *)type, 4);
    c = crc32_upd(c, d, n);
    put32(b, c);
    fwrite(b, 1, 4, f);
}

static int cmd_pngtext(char **a) {
    uint32_t w = (uint32_t)atol(a[0]), h = (uint32_t)atol(a[1]);
    rng = (uint32_t)atol(a[2]) * 2654435761u + 12345u;
    const char *key = a[3], *text = a[4];
    crc_init();
    size_t rawn = (size_t)h * (w + 1);
    uint8_t *raw = malloc(rawn);
    for (uint32_t y = 0; y < h; y++) {
        raw[(size_t)y * (w + 1)] = 0; /* filter type None */
        for (uint32_t x = 0; x < w; x++)
            raw[(size_t)y * (w + 1) + 1 + x] = (uint8_t)(((uint64_t)sample(x, y, 0, w, h, 1) * 255 + 32767) / 65535);
    }
    /* zlib stream of stored deflate blocks */
    size_t nblk = (rawn + 65534) / 65535, zn = 2 + rawn + 5 * nblk + 4;
    uint8_t *z = malloc(zn), *p = z;
    *p++ = 0x78; *p++ = 0x01;
    for (size_t off = 0; off < rawn; off += 65535) {
        size_t n = rawn - off < 65535 ? rawn - off : 65535;
        *p++ = off + n == rawn ? 1 : 0;
        *p++ = (uint8_t)n; *p++ = (uint8_t)(n >> 8);
        *p++ = (uint8_t)~n; *p++ = (uint8_t)(~n >> 8);
        memcpy(p, raw + off, n); p += n;
    }
    uint32_t s1 = 1, s2 = 0;
    for (size_t i = 0; i < rawn; i++) { s1 = (s1 + raw[i]) % 65521; s2 = (s2 + s1) % 65521; }
    put32(p, s2 << 16 | s1); p += 4;
    FILE *f = fopen(a[5], "wb");
    if (!f) return 1;
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', 13, 10, 26, 10};
    fwrite(sig, 1, 8, f);
    uint8_t ihdr[13];
    put32(ihdr, w); put32(ihdr + 4, h);
    ihdr[8] = 8; ihdr[9] = 0; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    size_t kl = strlen(key), tl = strlen(text);
    uint8_t *t = malloc(kl + 1 + tl);
    memcpy(t, key, kl); t[kl] = 0; memcpy(t + kl + 1, text, tl);
    chunk(f, "tEXt", t, (uint32_t)(kl + 1 + tl));
    chunk(f, "IDAT", z, (uint32_t)(p - z));
    chunk(f, "IEND", NULL, 0);
    free(raw); free(z); free(t);
    return fclose(f) != 0;
}

static uint8_t *slurp(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, len = 0;
    uint8_t *b = malloc(cap);
    size_t k;
    while ((k = fread(b + len, 1, cap - len, f)) > 0) {
        len += k;
        if (len == cap) b = realloc(b, cap *= 2);
    }
    fclose(f);
    *n = len;
    return b;
}

static int cmd_chunks(char **a) {
    size_t n;
    uint8_t *b = slurp(a[0], &n);
    if (!b) return 1;
    size_t pos = 8;
    for (int i = 0; pos + 12 <= n; i++) {
        uint32_t len = get32(b + pos);
        printf("%d %.4s %zu %u\n", i, (const char *)b + pos + 4, pos, len);
        pos += 12 + (size_t)len;
    }
    return 0;
}

static int cmd_addchunk(char **a) {
    size_t n;
    uint8_t *b = slurp(a[0], &n);
    if (!b) return 1;
    crc_init();
    int after = atoi(a[2]);
    size_t pos = 8;
    for (int i = 0; i <= after; i++) pos += 12 + (size_t)get32(b + pos);
    FILE *f = fopen(a[1], "wb");
    if (!f) return 1;
    fwrite(b, 1, pos, f);
    chunk(f, a[3], (const uint8_t *)a[4], (uint32_t)strlen(a[4]));
    fwrite(b + pos, 1, n - pos, f);
    free(b);
    return fclose(f) != 0;
}

/* Samples of a PAM written by rswdec, packed as hashed. */
static int cmd_raw(char **a) {
    size_t n;
    uint8_t *b = slurp(a[0], &n);
    if (!b) return 1;
    const char *e = strstr((const char *)b, "ENDHDR\n");
    const char *mv = strstr((const char *)b, "MAXVAL ");
    if (!e || !mv) return 1;
    long maxval = atol(mv + 7);
    size_t pos = (size_t)(e - (const char *)b) + 7;
    if (maxval > 255) {
        for (size_t i = pos; i + 1 < n; i += 2) { putchar(b[i + 1]); putchar(b[i]); }
    } else {
        fwrite(b + pos, 1, n - pos, stdout);
    }
    free(b);
    return 0;
}

/* ---- signals and curves: integer arithmetic only ---- */

/* A parabola per half period: phase 0..65535 is one period, the result
 * -32768..32768 (Q15), close to a sine. */
static int64_t psin(uint32_t ph) {
    ph &= 65535;
    int64_t h = ph & 32767, v = 4 * h * (32768 - h) >> 15;
    return ph < 32768 ? v : -v;
}

/* Sample i of channel c in -2^(bits-1) .. 2^(bits-1)-1.  SHAPE 0: three
 * tones and noise, 1.15 times the range, saturated (flat runs at both
 * ends); channels after the first are 3/4 of channel 0 plus their own
 * tone.  SHAPE 1: samples 0..1023 a slow tone with little noise (channel
 * 1 close to channel 0), then a fast tone with changing sign and loud
 * noise, channel 1 noise only.  SHAPE 2: runs of 1 to 6 samples,
 * alternately at the maximum and random in -2^(bits-1) .. 0.8 times the
 * maximum (edges whose overshoot a coarse base clamps). */
static int64_t series(uint32_t i, uint32_t c, uint32_t bits, uint32_t shape) {
    int64_t A = (int64_t)1 << (bits - 1);
    int64_t v;
    if (shape == 2) {
        static uint32_t left, top;
        if (i == 0) left = 0, top = 0;
        if (!left) { left = 1 + rnd16() % 6; top = !top; }
        left--;
        v = top ? A - 1 : -A + (int64_t)(rnd16() % (uint32_t)(A * 9 / 5));
    } else if (shape == 1) {
        if (i < 1024) {
            v = psin(i * 2621u) * A / 98304 + (int64_t)(rnd16() % 7) - 3;
            if (c) v += (int64_t)(rnd16() % 11) - 5;
        } else if (c == 0) {
            v = psin(i * 29789u) * A / 131072 * ((i / 7) % 2 ? 1 : -1) + (int64_t)(rnd16() % 401) - 200;
        } else {
            v = (int64_t)(rnd16() % 2001) - 1000;
        }
    } else {
        int64_t t0 = psin(i * 1531u + c * 9000u) * 3 + psin(i * 211u) * 5 + psin(i * 7919u + c * 3000u);
        v = t0 * A * 115 / (9 * 32768 * 100);
        if (c) v = v * 3 / 4 + psin(i * 3301u) * A / (4 * 32768);
        v += ((int64_t)(rnd16() % 65536) - 32768) * A / (64 * 32768);
    }
    return v < -A ? -A : v > A - 1 ? A - 1 : v;
}

static int cmd_series(char **a) {
    uint32_t n = (uint32_t)atol(a[0]), C = (uint32_t)atol(a[1]), bits = (uint32_t)atol(a[2]);
    rng = (uint32_t)atol(a[3]) * 2654435761u + 12345u;
    uint32_t shape = (uint32_t)atol(a[4]);
    FILE *f = fopen(a[5], "w");
    if (!f || C < 1 || bits < 8 || bits > 24) return 1;
    for (uint32_t c = 0; c < C; c++) fprintf(f, "c%u%s", c, c + 1 < C ? "," : "\n");
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t c = 0; c < C; c++) fprintf(f, "%lld%s", (long long)series(i, c, bits, shape), c + 1 < C ? "," : "\n");
    return fclose(f) != 0;
}

static void put32le(uint8_t *p, uint32_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24); }

static int cmd_wav(char **a) {
    uint32_t n = (uint32_t)atol(a[0]), C = (uint32_t)atol(a[1]), bits = (uint32_t)atol(a[2]);
    rng = (uint32_t)atol(a[3]) * 2654435761u + 12345u;
    if (C < 1 || (bits != 8 && bits != 16 && bits != 24)) return 1;
    uint32_t nb = bits / 8, data = n * C * nb;
    FILE *f = fopen(a[4], "wb");
    if (!f) return 1;
    uint8_t h[44];
    memcpy(h, "RIFF", 4); put32le(h + 4, 36 + data); memcpy(h + 8, "WAVEfmt ", 8);
    put32le(h + 16, 16); h[20] = 1; h[21] = 0; h[22] = (uint8_t)C; h[23] = 0;
    put32le(h + 24, 8000); put32le(h + 28, 8000 * C * nb);
    h[32] = (uint8_t)(C * nb); h[33] = 0; h[34] = (uint8_t)bits; h[35] = 0;
    memcpy(h + 36, "data", 4); put32le(h + 40, data);
    fwrite(h, 1, 44, f);
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t c = 0; c < C; c++) {
            int64_t v = series(i, c, bits, 0);
            if (bits == 8) { fputc((int)(v + 128), f); continue; }   /* 8-bit PCM is unsigned */
            for (uint32_t k = 0; k < nb; k++) fputc((int)(((uint64_t)v >> (8 * k)) & 255), f);
        }
    return fclose(f) != 0;
}

/* Closed contours: contour k of n points around its own centre, radius
 * wobbling with 5 lobes, with +-1 of noise; z (Z = 1) a slow tone. */
static int cmd_curve(int argc, char **a) {
    int z = atoi(a[0]);
    rng = (uint32_t)atol(a[1]) * 2654435761u + 12345u;
    FILE *f = fopen(a[2], "w");
    if (!f) return 1;
    fprintf(f, z ? "x,y,z,contour\n" : "x,y,contour\n");
    for (int k = 0; k + 3 < argc; k++) {
        uint32_t n = (uint32_t)atol(a[3 + k]);
        int64_t cx = 300 + 160 * (k % 12), cy = 200 + 150 * (k / 12), r = 40 + 13 * (k % 7);
        if (argc == 5) r = k ? 55 : 120;   /* two contours: one large, one small */
        for (uint32_t i = 0; i < n; i++) {
            uint32_t ph = (uint32_t)((uint64_t)i * 65536 / n);
            int64_t rr = r * (4 * 32768 + psin(5 * ph + 4000)) / (4 * 32768);
            int64_t x = cx + rr * psin(ph + 16384) / 32768 + (int64_t)(rnd16() % 3) - 1;
            int64_t y = cy + rr * psin(ph) / 32768 + (int64_t)(rnd16() % 3) - 1;
            if (z) fprintf(f, "%lld,%lld,%lld,%d\n", (long long)x, (long long)y, (long long)(psin(3 * ph) * 30 / 32768 + k), k);
            else fprintf(f, "%lld,%lld,%d\n", (long long)x, (long long)y, k);
        }
    }
    return fclose(f) != 0;
}

int main(int argc, char **argv) {
    if (argc >= 8 && !strcmp(argv[1], "series")) return cmd_series(argv + 2);
    if (argc >= 7 && !strcmp(argv[1], "wav")) return cmd_wav(argv + 2);
    if (argc >= 6 && !strcmp(argv[1], "curve")) return cmd_curve(argc - 2, argv + 2);
    if (argc >= 8 && !strcmp(argv[1], "pam")) return cmd_pam(argv + 2);
    if (argc >= 8 && !strcmp(argv[1], "pngtext")) return cmd_pngtext(argv + 2);
    if (argc >= 7 && !strcmp(argv[1], "addchunk")) return cmd_addchunk(argv + 2);
    if (argc >= 3 && !strcmp(argv[1], "chunks")) return cmd_chunks(argv + 2);
    if (argc >= 3 && !strcmp(argv[1], "raw")) return cmd_raw(argv + 2);
    fprintf(stderr, "vecgen: bad arguments\n");
    return 2;
}
EOF
$CC -O1 -std=c11 -Wall -Wextra -o "$W/vecgen" "$W/vecgen.c"
G="$W/vecgen"

# The hashes of the signal and curve vectors come from the library's
# srsw_signal_decode (rswdec writes a signal in its input's units, through
# the layout item; the vectors hash the coded samples themselves).
cat >"$W/sigdump.c" <<'EOF'
/* sigdump - helper of make_vectors.sh, linked with libsrsw.
 *   sigdump hash FILE LEVEL BYTES     decode a signal or curve file (its
 *        first BYTES bytes, - for all) at LEVEL with srsw_signal_decode and
 *        print "rc sha256 length channels depth": rc the return code
 *        (0, or SRSW_ETRUNCATED -10, SRSW_ECRC -7, ...), the hash as
 *        README.md defines it (samples in order, channels interleaved, each
 *        in two's complement, ceil(depth / 8) bytes little-endian)
 *   sigdump samples FILE LEVEL BYTES  the samples, one line per sample,
 *        channels separated by spaces (as refdec.py --samples) */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "srsw.h"
#include "sha256.h"

int main(int argc, char **argv) {
    if (argc != 5) { fprintf(stderr, "sigdump: bad arguments\n"); return 2; }
    FILE *f = fopen(argv[2], "rb");
    if (!f) { perror(argv[2]); return 2; }
    static uint8_t buf[1 << 24];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    if (strcmp(argv[4], "-")) { size_t b = strtoul(argv[4], NULL, 10); if (b < n) n = b; }
    srsw_signal sig; srsw_signal_info info;
    memset(&sig, 0, sizeof sig);
    int rc = srsw_signal_decode(buf, n, (uint32_t)atoi(argv[3]), NULL, NULL, &sig, &info, NULL, NULL);
    if (!sig.samples) { printf("%d - 0 0 0\n", rc); return 1; }
    size_t ns = (size_t)sig.length * sig.channels;
    if (!strcmp(argv[1], "samples")) {
        for (size_t i = 0; i < sig.length; i++)
            for (uint32_t c = 0; c < sig.channels; c++)
                printf("%d%c", sig.samples[i * sig.channels + c], c + 1 < sig.channels ? ' ' : '\n');
    } else {
        unsigned nb = (sig.bit_depth + 7) / 8;
        sha256_ctx h; sha256_init(&h);
        for (size_t i = 0; i < ns; i++) {
            uint32_t v = (uint32_t)sig.samples[i];
            uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
            sha256_update(&h, b, nb);
        }
        uint8_t d[32]; char hex[65];
        sha256_final(&h, d); sha256_hex(d, hex);
        printf("%d %s %u %u %u\n", rc, hex, sig.length, sig.channels, sig.bit_depth);
    }
    srsw_signal_free(NULL, &sig, NULL, 0);
    return 0;
}
EOF
[ -f "$ROOT/libsrsw.a" ] || { echo "make_vectors: build libsrsw.a first (make all)" >&2; exit 2; }
$CC -O1 -std=c11 -Wall -Wextra -I"$ROOT/include" -I"$ROOT/tests" -o "$W/sigdump" "$W/sigdump.c" \
    "$ROOT/libsrsw.a" -lz -lm -pthread
SD="$W/sigdump"

if [ "$KEEP" = 0 ]; then
# ---- sources -----------------------------------------------------------------
$G pngtext 64 48 1 Comment "rsw conformance vector 1" "$W/gray8.png"
$G pam 80 72 3 255 2 "$W/rgb8.pam"
$G pam 45 37 4 255 3 "$W/rgba8.pam"
$G pam 40 36 1 65535 4 "$W/gray16.pam"
$G pam 37 23 3 255 5 "$W/rgb8_small.pam"
$G pam 50 41 1 255 6 "$W/gray8_b.pam"
$G pam 64 48 1 4095 10 "$W/gray12.pam"
$G pam 150 70 1 255 11 "$W/gray8_wide.pam"
$G pam 20 150 1 255 12 "$W/gray8_tall.pam"

# ---- format version 1 (kept as committed, see above) ---------------------------
# gray8_q75_meta.rsw       gray8.png (as below)      -q 75, then xTRa after chunk 2
# rgb8_q60_tile32.rsw      rgb8.pam                  -q 60 --tile 32
# rgba8_q85.rsw            rgba8.pam                 -q 85
# gray16_q80.rsw           gray16.pam                -q 80
# rgb8_lossless_tile16.rsw rgb8_small.pam            --lossless --tile 16
# gray8_maxerr3.rsw        gray8_b.pam               --max-error 3
# rgb8_paper_q70.rsw       pam 64 64 3 255 7         -q 70 --coords paper
# ga12_1x97_q90.rsw        pam 1 97 2 4095 8         -q 90

# ---- format version 2 ------------------------------------------------------------
# name | source | rswenc options
enc() { "$ENC" --threads 1 "$2" -o "$OUT/$1" "${@:3}"; }
enc v2_gray8_q75_meta.tmp    "$W/gray8.png"       -q 75
$G addchunk "$OUT/v2_gray8_q75_meta.tmp" "$OUT/v2_gray8_q75_meta.rsw" 2 xTRa "unknown ancillary chunk: skip me"
rm -f "$OUT/v2_gray8_q75_meta.tmp"
enc v2_rgb8_q60_tile32.rsw   "$W/rgb8.pam"        -q 60 --tile 32
enc v2_rgba8_q85.rsw         "$W/rgba8.pam"       -q 85
enc v2_gray16_q80.rsw        "$W/gray16.pam"      -q 80
enc v2_rgb8_lossless_t16.rsw "$W/rgb8_small.pam"  --lossless --tile 16
enc v2_gray8_maxerr3.rsw     "$W/gray8_b.pam"     --max-error 3
enc v2_gray12_q90.rsw        "$W/gray12.pam"      -q 90
enc v2_gray8_wide_tile64.rsw "$W/gray8_wide.pam"  -q 50 --tile 64
enc v2_gray8_tall_q70.rsw    "$W/gray8_tall.pam"  -q 70

fi

# ---- images with the open Chaikin and Faber rules (`filter` 2 and 3, §10.9) ------
# The sources are made in both modes; with --keep, ienc only encodes a
# vector that is missing.  The bounded one says --fast (one base step):
# the search over four (§15.5) keeps an all-zero base on this source, which
# would leave the rule's synthesis nothing to do.
$G pam 37 23 1 255 41 "$W/gray8_odd.pam"
$G pam 45 37 3 255 45 "$W/rgb8_b.pam"
$G pam 40 36 1 65535 4 "$W/gray16.pam"
ienc() {
    [ "$KEEP" = 1 ] && [ -f "$OUT/$1" ] && return 0
    "$ENC" --threads 1 "$2" -o "$OUT/$1" "${@:3}"
}
ienc v2_gray8_faber_q60.rsw        "$W/gray8_odd.pam" -q 60 --filter faber --tile 16
ienc v2_rgb8_chaikin_maxerr2.rsw   "$W/rgb8_b.pam"    --max-error 2 --fast --filter chaikin
ienc v2_gray16_faber_paper_q80.rsw "$W/gray16.pam"    -q 80 --coords paper --filter faber

# ---- signals and curves (format version 2, kind 1 and 2) -------------------------
# The sources are made in both modes; with --keep, senc only encodes a
# vector that is missing (one added since the last run).  The vectors of
# the paper's coordinates (`coords` = 0) say --coords paper: the encoder's
# default for lossy pyramids is orthonormal details since they were made
# (with these options it writes the same bytes as then).
# series N C BITS SEED SHAPE, wav N C BITS SEED, curve Z SEED N0 N1 ... (see vecgen)
$G series 300 1 8 21 0 "$W/sig8.csv"
$G series 300 2 16 22 0 "$W/sig16x2.csv"
$G series 250 3 16 24 0 "$W/sig16x3.csv"
$G series 2200 2 16 23 1 "$W/sig_blocks.csv"
$G series 300 1 8 28 2 "$W/sig_edges.csv"
$G wav 400 2 16 25 "$W/st16.wav"
$G wav 300 1 24 26 "$W/m24.wav"
$G wav 300 1 8 27 "$W/m8.wav"
$G curve 0 31 "$W/crv2.csv" 150 91
$G curve 1 32 "$W/crv3.csv" 150 91
# shellcheck disable=SC2046
$G curve 0 33 "$W/crvmany.csv" $(for k in $(seq 0 149); do echo $((8 + k % 5)); done)
senc() {
    [ "$KEEP" = 1 ] && [ -f "$OUT/$1" ] && return 0
    "$ENC" "$2" -o "$OUT/$1" "${@:3}"
}
senc v2_sig_cubic_q75.rsw            "$W/sig8.csv"       -q 75 --coords paper
senc v2_sig_chaikin_t128_q60.rsw     "$W/sig16x2.csv"    -q 60 --filter chaikin --tile 128 --coords paper
senc v2_sig_faber_maxerr2.rsw        "$W/sig8.csv"       --max-error 2 --method pyramid --filter faber --coords paper
senc v2_sig_lossless_t100.rsw        "$W/sig16x3.csv"    --lossless --method pyramid --tile 100 --coords paper
senc v2_sig_pred_lossless.rsw        "$W/st16.wav"       --lossless --method predict
senc v2_sig_pred_blocks.rsw          "$W/sig_blocks.csv" --max-error 2 --method predict
senc v2_sig_pred_t64.rsw             "$W/sig16x2.csv"    --max-error 1 --method predict --tile 64
senc v2_sig_wav24_maxerr100.rsw      "$W/m24.wav"        --max-error 100 --method pyramid --coords paper
senc v2_sig_wav8_chaikin_q30.rsw     "$W/m8.wav"         -q 30 --filter chaikin --coords paper
senc v2_sig_edges_maxerr10.rsw       "$W/sig_edges.csv"  --max-error 10 --method pyramid --coords paper
senc v2_crv_cubic_closed_q70.rsw     "$W/crv2.csv"       --closed -q 70 --coords paper
senc v2_crv_chaikin_closed_q70.rsw   "$W/crv2.csv"       --closed --filter chaikin -q 70 --coords paper
senc v2_crv_faber_closed_maxerr1.rsw "$W/crv2.csv"       --closed --filter faber --max-error 1 --method pyramid --coords paper
senc v2_crv_dlg_closed_q70.rsw       "$W/crv2.csv"       --closed --filter dlg -q 70 --coords paper
senc v2_crv_dlg_lossless.rsw         "$W/crv3.csv"       --closed --filter dlg --lossless --method pyramid --coords paper
senc v2_crv_chaikin_open_q60.rsw     "$W/crv2.csv"       --curve --filter chaikin -q 60 --coords paper
senc v2_crv_faber_open_q60.rsw       "$W/crv2.csv"       --curve --filter faber -q 60 --coords paper
senc v2_crv_cubic_open_maxerr2.rsw   "$W/crv3.csv"       --curve --max-error 2 --method pyramid --coords paper
senc v2_crv_pred_closed.rsw          "$W/crv3.csv"       --closed --lossless --method predict
senc v2_crv_many_q80.rsw             "$W/crvmany.csv"    --closed -q 80 --coords paper
# orthonormal details (`coords` = 1, §17.4)
senc v2_sig_ortho_t128_q60.rsw       "$W/sig16x2.csv"    -q 60 --tile 128 --coords ortho
senc v2_crv_ortho_dlg_closed_q70.rsw "$W/crv2.csv"       --closed --filter dlg -q 70 --coords ortho
senc v2_sig_ortho_wav24_maxerr3.rsw  "$W/m24.wav"        --max-error 3 --method pyramid --filter chaikin --coords ortho

# ---- crafted and derived vectors (need gray8_q75_meta.rsw, ga12_1x97_q90.rsw,
# v2_gray8_q75_meta.rsw, v2_gray12_q90.rsw, v2_sig_chaikin_t128_q60.rsw,
# v2_sig_edges_maxerr10.rsw, v2_crv_faber_open_q60.rsw and
# v2_crv_dlg_closed_q70.rsw) ----
python3 "$OUT/make_crafted.py" "$OUT"

# ---- SHA256SUMS ----------------------------------------------------------------
# hashline FILE LEVEL REGION BYTES: decode with rswdec and print the line.
hashline() {
    local f=$1 level=$2 region=$3 bytes=$4 args=() rc=0
    [ "$level" != 0 ] && args+=(--level "$level")
    [ "$region" != - ] && args+=(--region "$region")
    [ "$bytes" != - ] && args+=(--bytes "$bytes")
    "$DEC" --threads 1 "${args[@]}" "$OUT/$f" -o "$W/dec.pam" 2>/dev/null || rc=$?
    if [ "$bytes" = - ] && [ "$rc" -ne 0 ]; then echo "make_vectors: rswdec failed on $f" >&2; exit 1; fi
    if [ "$bytes" != - ] && [ "$rc" -ne 5 ]; then echo "make_vectors: $f prefix $bytes: rswdec exit $rc, expected 5" >&2; exit 1; fi
    local wd ht ch mv dp
    wd=$(sed -n 's/^WIDTH //p' "$W/dec.pam"); ht=$(sed -n 's/^HEIGHT //p' "$W/dec.pam")
    ch=$(sed -n 's/^DEPTH //p' "$W/dec.pam"); mv=$(sed -n 's/^MAXVAL //p' "$W/dec.pam")
    dp=1; while [ $(( (1 << dp) - 1 )) -lt "$mv" ]; do dp=$((dp + 1)); done
    local sum
    sum=$("$G" raw "$W/dec.pam" | sha256sum | cut -d' ' -f1)
    printf '%s  %-26s %2s %-12s %6s %5s %5s %2s %2s\n' "$sum" "$f" "$level" "$region" "$bytes" "$wd" "$ht" "$ch" "$dp"
}

# sighashline FILE LEVEL BYTES: a signal or curve file, decoded with
# srsw_signal_decode (sigdump); the line as hashline's, region "-".
sighashline() {
    local f=$1 level=$2 bytes=$3 rc sum len ch dp
    read -r rc sum len ch dp < <("$SD" hash "$OUT/$f" "$level" "$bytes")
    if [ "$bytes" = - ] && [ "$rc" != 0 ]; then echo "make_vectors: srsw_signal_decode failed on $f ($rc)" >&2; exit 1; fi
    if [ "$bytes" != - ] && [ "$rc" != -10 ]; then echo "make_vectors: $f prefix $bytes: $rc, expected SRSW_ETRUNCATED" >&2; exit 1; fi
    printf '%s  %-34s %2s %-12s %6s %5s %5s %2s %2s\n' "$sum" "$f" "$level" - "$bytes" "$len" 1 "$ch" "$dp"
}

# byte offset halfway through chunk number N of FILE
mid_of_chunk() { "$G" chunks "$OUT/$1" | awk -v n="$2" '$1 == n { print $3 + 8 + int($4 / 2) }'; }
# byte offset of the end of chunk number N (after its CRC)
end_of_chunk() { "$G" chunks "$OUT/$1" | awk -v n="$2" '$1 == n { print $3 + 12 + $4 }'; }
# u32 (big-endian) at byte offset OFF of FILE
u32_at() { od -An -tu1 -j "$2" -N 4 "$1" | awk '{ print (($1 * 256 + $2) * 256 + $3) * 256 + $4 }'; }
# byte offset right after piece K's segment in LEVL chunk number N of a
# signal or curve file (LEVL data: index and stream id, then the length and
# CRC of each of the HEAD's `pieces` segments, then the segments; the HEAD
# data starts at 16, `pieces` at its byte 5)
end_of_piece() {
    local f="$OUT/$1" off pieces at k
    off=$("$G" chunks "$f" | awk -v n="$2" '$1 == n { print $3 }')
    pieces=$(u32_at "$f" 21)
    at=$((off + 8 + 5 + 8 * pieces))
    for ((k = 0; k <= $3; k++)); do at=$((at + $(u32_at "$f" $((off + 8 + 5 + 8 * k))))); done
    echo "$at"
}

{
    echo "# rsw conformance vectors: SHA-256 of the decoded samples (see README.md)."
    echo "# sha256  file  level  region(x,y,w,h|-)  bytes(prefix length|-)  width  height  channels  depth"
    for f in gray8_q75_meta.rsw rgb8_q60_tile32.rsw rgba8_q85.rsw gray16_q80.rsw \
             rgb8_lossless_tile16.rsw gray8_maxerr3.rsw rgb8_paper_q70.rsw ga12_1x97_q90.rsw; do
        hashline "$f" 0 - -
    done
    # reduced levels, regions and prefixes (chunk 0 is HEAD; then LEVL 0, 1, ...)
    hashline rgb8_q60_tile32.rsw 1 - -
    hashline rgb8_q60_tile32.rsw 3 - -
    hashline rgb8_q60_tile32.rsw 0 20,10,41,30 -
    hashline rgb8_q60_tile32.rsw 2 33,0,47,72 -
    hashline rgb8_q60_tile32.rsw 0 - "$(mid_of_chunk rgb8_q60_tile32.rsw 1)"
    hashline rgb8_q60_tile32.rsw 0 - "$(mid_of_chunk rgb8_q60_tile32.rsw 3)"
    hashline gray8_maxerr3.rsw 0 - "$(end_of_chunk gray8_maxerr3.rsw 5)"
    hashline gray8_maxerr3.rsw 2 - -
    hashline rgba8_q85.rsw 1 10,5,20,20 -
    hashline ga12_1x97_q90.rsw 4 - -
    hashline gray16_q80.rsw 0 - "$(end_of_chunk gray16_q80.rsw 2)"
    # tiles that no segment reached are mid-grey and opaque: prefixes ending
    # inside LEVL 0 (RGBA, colour 1) and right after HEAD (gray+alpha)
    hashline rgba8_q85.rsw 0 - "$(mid_of_chunk rgba8_q85.rsw 1)"
    hashline ga12_1x97_q90.rsw 0 - "$(end_of_chunk ga12_1x97_q90.rsw 0)"
    # crafted and derived vectors (make_crafted.py)
    for f in gray16_clamps.rsw rgba8_colour0_tile16.rsw gray8_bad_ancillary.rsw ga12_meta_oversized.rsw; do
        hashline "$f" 0 - -
    done
    hashline gray16_clamps.rsw 1 - -
    hashline gray16_clamps.rsw 0 30,0,20,41 -
    hashline rgba8_colour0_tile16.rsw 0 - "$(mid_of_chunk rgba8_colour0_tile16.rsw 1)"
    hashline rgba8_colour0_tile16.rsw 0 - "$(mid_of_chunk rgba8_colour0_tile16.rsw 2)"
    hashline rgba8_colour0_tile16.rsw 1 - "$(mid_of_chunk rgba8_colour0_tile16.rsw 1)"
    # ---- format version 2 ----
    for f in v2_gray8_q75_meta.rsw v2_rgb8_q60_tile32.rsw v2_rgba8_q85.rsw v2_gray16_q80.rsw \
             v2_rgb8_lossless_t16.rsw v2_gray8_maxerr3.rsw v2_gray12_q90.rsw v2_gray8_wide_tile64.rsw \
             v2_gray8_tall_q70.rsw v2_gray16_clamps.rsw v2_gray12_clamps.rsw; do
        hashline "$f" 0 - -
    done
    hashline v2_rgb8_q60_tile32.rsw 1 - -
    hashline v2_rgb8_q60_tile32.rsw 3 - -
    hashline v2_rgb8_q60_tile32.rsw 0 20,10,41,30 -
    hashline v2_rgb8_q60_tile32.rsw 2 33,0,47,72 -
    hashline v2_gray8_wide_tile64.rsw 1 50,10,60,40 -
    hashline v2_gray8_tall_q70.rsw 3 - -
    hashline v2_gray8_maxerr3.rsw 2 - -
    hashline v2_gray12_clamps.rsw 1 - -
    # prefixes: inside LEVL 0 and 2; inside the 5-byte start of LEVL 2 (index
    # and 3 bytes of the stream id); after LEVL 2 of a 16-bit file; after the
    # last lossy LEVL of a bounded file; inside LEVL 0 (RGBA: mid-grey, opaque)
    hashline v2_rgb8_q60_tile32.rsw 0 - "$(mid_of_chunk v2_rgb8_q60_tile32.rsw 1)"
    hashline v2_rgb8_q60_tile32.rsw 0 - "$(mid_of_chunk v2_rgb8_q60_tile32.rsw 3)"
    hashline v2_rgb8_q60_tile32.rsw 0 - "$(( $(end_of_chunk v2_rgb8_q60_tile32.rsw 2) + 12 ))"
    hashline v2_gray16_q80.rsw 0 - "$(end_of_chunk v2_gray16_q80.rsw 3)"
    hashline v2_gray8_maxerr3.rsw 0 - "$(end_of_chunk v2_gray8_maxerr3.rsw 5)"
    hashline v2_rgba8_q85.rsw 0 - "$(mid_of_chunk v2_rgba8_q85.rsw 1)"
    # the open Chaikin and Faber rules (filter 2 and 3, §10.9): full decodes,
    # reduced levels, a region across four tiles, prefixes inside LEVL 1 and
    # 2, after the last lossy LEVL of the bounded file and after LEVL 2; the
    # crafted v2_gray12_faber_clamps.rsw (make_crafted.py) at levels 0 and 1
    for f in v2_gray8_faber_q60.rsw v2_rgb8_chaikin_maxerr2.rsw v2_gray16_faber_paper_q80.rsw \
             v2_gray12_faber_clamps.rsw; do
        hashline "$f" 0 - -
    done
    hashline v2_gray12_faber_clamps.rsw 1 - -
    hashline v2_gray8_faber_q60.rsw 1 - -
    hashline v2_gray8_faber_q60.rsw 3 - -
    hashline v2_gray8_faber_q60.rsw 1 10,5,20,15 -
    hashline v2_gray8_faber_q60.rsw 0 - "$(mid_of_chunk v2_gray8_faber_q60.rsw 3)"
    hashline v2_rgb8_chaikin_maxerr2.rsw 2 - -
    hashline v2_rgb8_chaikin_maxerr2.rsw 4 - -
    hashline v2_rgb8_chaikin_maxerr2.rsw 0 - "$(mid_of_chunk v2_rgb8_chaikin_maxerr2.rsw 2)"
    hashline v2_rgb8_chaikin_maxerr2.rsw 0 - "$(end_of_chunk v2_rgb8_chaikin_maxerr2.rsw 5)"
    hashline v2_gray16_faber_paper_q80.rsw 2 - -
    hashline v2_gray16_faber_paper_q80.rsw 0 - "$(end_of_chunk v2_gray16_faber_paper_q80.rsw 3)"
    # ---- signals and curves (format version 2, kind 1 and 2): width = samples
    # per channel at that level (all pieces), height 1; chunk 1 is the layout
    # meta item, LEVL(s) is chunk 2 + s ----
    for f in v2_sig_cubic_q75.rsw v2_sig_chaikin_t128_q60.rsw v2_sig_faber_maxerr2.rsw v2_sig_lossless_t100.rsw \
             v2_sig_pred_lossless.rsw v2_sig_pred_blocks.rsw v2_sig_pred_t64.rsw v2_sig_wav24_maxerr100.rsw \
             v2_sig_wav8_chaikin_q30.rsw v2_sig_edges_maxerr10.rsw v2_sig_rho.rsw \
             v2_crv_cubic_closed_q70.rsw v2_crv_chaikin_closed_q70.rsw v2_crv_faber_closed_maxerr1.rsw \
             v2_crv_dlg_closed_q70.rsw v2_crv_dlg_lossless.rsw v2_crv_chaikin_open_q60.rsw \
             v2_crv_faber_open_q60.rsw v2_crv_cubic_open_maxerr2.rsw v2_crv_pred_closed.rsw v2_crv_many_q80.rsw \
             v2_crv_empty_segment.rsw v2_sig_ortho_t128_q60.rsw v2_crv_ortho_dlg_closed_q70.rsw \
             v2_sig_ortho_wav24_maxerr3.rsw; do
        sighashline "$f" 0 -
    done
    # reduced levels: coarse signals, control polygons (the coarsest of each);
    # level 5 of v2_crv_empty_segment.rsw reads its empty segment last
    sighashline v2_sig_cubic_q75.rsw 2 -
    sighashline v2_sig_cubic_q75.rsw 6 -
    sighashline v2_sig_chaikin_t128_q60.rsw 1 -
    sighashline v2_sig_faber_maxerr2.rsw 3 -
    sighashline v2_sig_faber_maxerr2.rsw 7 -
    sighashline v2_sig_lossless_t100.rsw 2 -
    sighashline v2_sig_wav24_maxerr100.rsw 4 -
    sighashline v2_sig_rho.rsw 2 -
    sighashline v2_crv_cubic_closed_q70.rsw 2 -
    sighashline v2_crv_chaikin_closed_q70.rsw 3 -
    sighashline v2_crv_dlg_closed_q70.rsw 3 -
    sighashline v2_crv_faber_open_q60.rsw 6 -
    sighashline v2_crv_empty_segment.rsw 5 -
    sighashline v2_crv_many_q80.rsw 1 -
    sighashline v2_sig_ortho_t128_q60.rsw 2 -
    sighashline v2_crv_ortho_dlg_closed_q70.rsw 3 -
    sighashline v2_sig_ortho_wav24_maxerr3.rsw 4 -
    # prefixes: right after HEAD (zeros); after LEVL 0 (the coarse band
    # only); inside LEVL 2 (inside piece 0's segment); after the last detail
    # level of a bounded file (no residual); inside the one LEVL of a
    # predictive file (its first pieces, the others zeros); inside LEVL 3 of
    # a curve, and the same prefix at level 2
    sighashline v2_sig_cubic_q75.rsw 0 "$(end_of_chunk v2_sig_cubic_q75.rsw 0)"
    sighashline v2_sig_cubic_q75.rsw 0 "$(end_of_chunk v2_sig_cubic_q75.rsw 2)"
    sighashline v2_sig_chaikin_t128_q60.rsw 0 "$(mid_of_chunk v2_sig_chaikin_t128_q60.rsw 4)"
    sighashline v2_sig_faber_maxerr2.rsw 0 "$(end_of_chunk v2_sig_faber_maxerr2.rsw 9)"
    sighashline v2_sig_pred_t64.rsw 0 "$(mid_of_chunk v2_sig_pred_t64.rsw 2)"
    sighashline v2_crv_dlg_closed_q70.rsw 0 "$(mid_of_chunk v2_crv_dlg_closed_q70.rsw 5)"
    sighashline v2_crv_dlg_closed_q70.rsw 2 "$(mid_of_chunk v2_crv_dlg_closed_q70.rsw 5)"
    # orthonormal details: 10 bytes into piece 1's segment of LEVL 2 (piece 0
    # has its details of level L - 1 and changes them back, pieces 1 and 2
    # render them as zeros); 5 bytes into piece 1's segment of LEVL 3 of the
    # curve; after the last detail level of the bounded file (no residual)
    sighashline v2_sig_ortho_t128_q60.rsw 0 "$(( $(end_of_piece v2_sig_ortho_t128_q60.rsw 4 0) + 10 ))"
    sighashline v2_crv_ortho_dlg_closed_q70.rsw 0 "$(( $(end_of_piece v2_crv_ortho_dlg_closed_q70.rsw 5 0) + 5 ))"
    sighashline v2_sig_ortho_wav24_maxerr3.rsw 0 "$(end_of_chunk v2_sig_ortho_wav24_maxerr3.rsw 8)"
} >"$OUT/SHA256SUMS"

# ---- ERRORS ------------------------------------------------------------------------
# damaged FILE [BYTES]: true when rswdec reports the file (or its prefix of
# BYTES bytes) as damaged: exit 5 with a "damaged input" warning (damage
# after the header: it keeps what came before), or exit 2 (before the
# header is complete).  A truncated prefix is exit 5 without that warning.
damaged() {
    local r=0 m args=()
    [ -n "${2:-}" ] && args=(--bytes "$2")
    m=$("$DEC" --threads 1 "${args[@]}" "$OUT/$1" -o "$W/dec.pam" 2>&1 >/dev/null) || r=$?
    [ "$r" -eq 2 ] || { [ "$r" -eq 5 ] && [[ $m == *"damaged input"* ]]; }
}

# errline FILE: the file must fail (damaged, above).  "at" is the offset of
# the byte whose arrival reveals the error: the shortest failing prefix is
# at + 1 bytes (found by bisection; a prefix of at bytes decodes as a
# truncated file, exit 5).  The hash is that of the prefix of at bytes:
# what a decoder keeps when it stops at the error.
errline() {
    local f=$1 rc=0 msg
    msg=$("$DEC" --threads 1 "$OUT/$f" -o "$W/dec.pam" 2>&1 >/dev/null) || rc=$?
    damaged "$f" || { echo "make_vectors: $f: rswdec exit $rc ($msg), expected damaged input" >&2; exit 1; }
    local code
    case "$msg" in
        *"corrupt .rsw data"*) code=SRSW_ECORRUPT ;;
        *"CRC-32 mismatch"*) code=SRSW_ECRC ;;
        *"unsupported format version"*) code=SRSW_EVERSION ;;
        *"unsupported feature"*) code=SRSW_EUNSUPPORTED ;;
        *) echo "make_vectors: $f: unexpected message: $msg" >&2; exit 1 ;;
    esac
    local lo=8 hi size
    size=$(wc -c <"$OUT/$f")
    hi=$size     # prefix of hi bytes fails, of lo bytes does not
    while [ $((hi - lo)) -gt 1 ]; do
        local mid=$(( (lo + hi) / 2 ))
        if damaged "$f" "$mid"; then hi=$mid; else lo=$mid; fi
    done
    local at=$((hi - 1)) idx off
    read -r idx off < <("$G" chunks "$OUT/$f" | awk -v a="$at" '$3 <= a && a < $3 + 12 + $4 { print $1, $3 }')
    local line
    line=$(hashline "$f" 0 - "$at")
    set -- $line
    printf '%s  %-26s %-14s %2s %6s %6s %5s %5s %2s %2s\n' "$1" "$f" "$code" "$idx" "$off" "$at" "$6" "$7" "$8" "$9"
}

# sig_errline FILE: as errline, for a signal or curve file, with
# srsw_signal_decode: it returns the error for the whole file, and for a
# prefix SRSW_ETRUNCATED (-10) until the byte that reveals the error.
sig_errline() {
    local f=$1 rc sum len ch dp code
    read -r rc sum len ch dp < <("$SD" hash "$OUT/$f" 0 -)
    case "$rc" in
        -6) code=SRSW_ECORRUPT ;;
        -7) code=SRSW_ECRC ;;
        *) echo "make_vectors: $f: srsw_signal_decode gave $rc, expected an error" >&2; exit 1 ;;
    esac
    local lo=8 hi size r
    size=$(wc -c <"$OUT/$f")
    hi=$size
    while [ $((hi - lo)) -gt 1 ]; do
        local mid=$(( (lo + hi) / 2 ))
        read -r r _ < <("$SD" hash "$OUT/$f" 0 "$mid")
        if [ "$r" = "$rc" ]; then hi=$mid; else lo=$mid; fi
    done
    local at=$((hi - 1)) idx off
    read -r idx off < <("$G" chunks "$OUT/$f" | awk -v a="$at" '$3 <= a && a < $3 + 12 + $4 { print $1, $3 }')
    read -r r sum len ch dp < <("$SD" hash "$OUT/$f" 0 "$at")
    [ "$r" = -10 ] || { echo "make_vectors: $f: prefix $at gave $r, expected SRSW_ETRUNCATED" >&2; exit 1; }
    printf '%s  %-26s %-14s %2s %6s %6s %5s %5s %2s %2s\n' "$sum" "$f" "$code" "$idx" "$off" "$at" "$len" 1 "$ch" "$dp"
}

{
    echo "# rsw error vectors: files a decoder must reject (see README.md)."
    echo "# sha256(image kept)  file  error  chunk  offset  at  width  height  channels  depth"
    errline v2_spliced_levl.rsw
    errline v2_bad_digest.rsw
    sig_errline v2_sig_bad_crc.rsw
    sig_errline v2_sig_second_head.rsw
    sig_errline v2_crv_second_head_crc.rsw
} >"$OUT/ERRORS"

ls -l "$OUT"/*.rsw
cat "$OUT/SHA256SUMS" "$OUT/ERRORS"

# Cross-check with the independent decoder written from the format document
# (RSW_NO_REFDEC=1 skips it).
if [ "${RSW_NO_REFDEC:-0}" != 1 ] && command -v python3 >/dev/null 2>&1; then
    python3 "$OUT/refdec.py"
fi
