#!/usr/bin/env bash
# Regenerates the seed corpora fuzz/corpus/<harness>/ from synthetic images
# (PGM/PPM/PAM/PNG written by the Python below) encoded with ./rswenc.
# Run from anywhere after `make`; needs python3 (standard library only).
# The seeds are committed; this script only documents how they were made.
set -eu
cd "$(dirname "$0")/.."
ROOT=$(pwd)
ENC="$ROOT/rswenc"
[ -x "$ENC" ] || { echo "make_seeds: build ./rswenc first (make)"; exit 1; }
T=$(mktemp -d "${TMPDIR:-/tmp}/rsw_seeds.XXXXXX")
trap 'rm -rf "$T"' EXIT

python3 - "$T" <<'EOF'
import struct, sys, zlib, random, os
out = sys.argv[1]
random.seed(1234)

def samples(w, h, c, maxv, kind):
    v = []
    for y in range(h):
        for x in range(w):
            for k in range(c):
                if kind == 'smooth':
                    s = (x * 7 + y * 5 + k * 40) % 256 / 255.0
                    s = int(s * maxv) + random.randint(0, 2)
                elif kind == 'noise':
                    s = random.randint(0, maxv)
                elif kind == 'edges':
                    s = maxv if ((x // 4 + y // 3 + k) % 2) else 0
                else:
                    s = maxv // 2
                v.append(min(max(s, 0), maxv))
    return v

def pack(v, maxv):
    if maxv < 256:
        return bytes(v)
    return b''.join(struct.pack('>H', s) for s in v)

def write_pnm(name, w, h, c, maxv, kind):
    v = samples(w, h, c, maxv, kind)
    if c == 1:
        hdr = b'P5\n%d %d\n%d\n' % (w, h, maxv)
    elif c == 3:
        hdr = b'P6\n%d %d\n%d\n' % (w, h, maxv)
    else:
        tt = {2: b'GRAYSCALE_ALPHA', 4: b'RGB_ALPHA'}[c]
        hdr = b'P7\nWIDTH %d\nHEIGHT %d\nDEPTH %d\nMAXVAL %d\nTUPLTYPE %s\nENDHDR\n' % (w, h, c, maxv, tt)
    open(os.path.join(out, name), 'wb').write(hdr + pack(v, maxv))

def png_chunk(t, d):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)

def write_png(name, w, h, c, depth, kind, text=True):
    maxv = (1 << depth) - 1
    v = samples(w, h, c, maxv, kind)
    ct = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    raw = b''
    bps = c * (2 if depth == 16 else 1)
    data = pack(v, 65535 if depth == 16 else 255)
    for y in range(h):
        raw += b'\0' + data[y * w * bps:(y + 1) * w * bps]
    png = b'\x89PNG\r\n\x1a\n' + png_chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, depth, ct, 0, 0, 0))
    if text:
        png += png_chunk(b'tEXt', b'Title\0rsw fuzz seed')
        png += png_chunk(b'tEXt', b'Comment\0' + b'x' * 40)
        png += png_chunk(b'eXIf', b'MM\0*\0\0\0\x08\0\0\0\0\0\0')
    png += png_chunk(b'IDAT', zlib.compress(raw, 9)) + png_chunk(b'IEND', b'')
    open(os.path.join(out, name), 'wb').write(png)

write_pnm('g1x1.pgm', 1, 1, 1, 255, 'noise')
write_pnm('g3x17.pgm', 3, 17, 1, 255, 'smooth')
write_pnm('g40x9.pgm', 40, 9, 1, 255, 'edges')
write_pnm('g64.pgm', 64, 64, 1, 255, 'smooth')
write_pnm('g70x33_16.pgm', 70, 33, 1, 65535, 'smooth')
write_pnm('g20x20_10.pgm', 20, 20, 1, 1023, 'noise')
write_pnm('g17x5_1.pgm', 17, 5, 1, 1, 'edges')
write_pnm('g33x12_12.pgm', 33, 12, 1, 4095, 'smooth')
write_pnm('ga9x31.pam', 9, 31, 2, 255, 'smooth')
write_pnm('ga24x24_16.pam', 24, 24, 2, 65535, 'edges')
write_pnm('rgb1x1.ppm', 1, 1, 3, 255, 'noise')
write_pnm('rgb3x17.ppm', 3, 17, 3, 255, 'smooth')
write_pnm('rgb40x9.ppm', 40, 9, 3, 255, 'edges')
write_pnm('rgb48x40.ppm', 48, 40, 3, 255, 'smooth')
write_pnm('rgb25x19_16.ppm', 25, 19, 3, 65535, 'smooth')
write_pnm('rgb16x16_5.ppm', 16, 16, 3, 31, 'noise')
write_pnm('rgba40x9.pam', 40, 9, 4, 255, 'smooth')
write_pnm('rgba33x29.pam', 33, 29, 4, 255, 'edges')
write_pnm('rgba12x12_16.pam', 12, 12, 4, 65535, 'noise')
write_pnm('rgba130x20.pam', 130, 20, 4, 255, 'flat')
write_pnm('g40x24.pgm', 40, 24, 1, 255, 'edges')
write_pnm('rgb24x17.ppm', 24, 17, 3, 255, 'smooth')
write_png('meta_rgb20x14.png', 20, 14, 3, 8, 'smooth')
write_png('meta_g16x16_16.png', 16, 16, 1, 16, 'smooth')
write_png('meta_ga10x10.png', 10, 10, 2, 8, 'edges')
EOF

# name:input:options
specs=(
  "g1x1_lossless:g1x1.pgm:--lossless"
  "g1x1_q75:g1x1.pgm:-q 75"
  "g3x17_q50:g3x17.pgm:-q 50"
  "g3x17_me2:g3x17.pgm:--max-error 2"
  "g40x9_lossless_t16:g40x9.pgm:--lossless --tile 16"
  "g40x9_q90_l1:g40x9.pgm:-q 90 --levels 1"
  "g64_q30_t32_l3:g64.pgm:-q 30 --tile 32 --levels 3"
  "g64_me2_t16:g64.pgm:--max-error 2 --tile 16"
  "g64_paper:g64.pgm:-q 60 --coords paper"
  "g70x33_16_me2_t64:g70x33_16.pgm:--max-error 2 --tile 64"
  "g70x33_16_q80:g70x33_16.pgm:-q 80 --levels 2"
  "g20x20_10_lossless:g20x20_10.pgm:--lossless --tile 16 --levels 4"
  "g17x5_1_lossless:g17x5_1.pgm:--lossless"
  "g33x12_12_me1:g33x12_12.pgm:--max-error 1 --tile 24"
  "ga9x31_q75:ga9x31.pam:-q 75"
  "ga9x31_lossless_t16:ga9x31.pam:--lossless --tile 16"
  "ga24x24_16_me2:ga24x24_16.pam:--max-error 2 --levels 6"
  "rgb1x1_lossless:rgb1x1.ppm:--lossless"
  "rgb3x17_me2:rgb3x17.ppm:--max-error 2"
  "rgb40x9_q75_t16:rgb40x9.ppm:-q 75 --tile 16"
  "rgb48x40_q20_t32:rgb48x40.ppm:-q 20 --tile 32 --levels 2"
  "rgb48x40_lossless_l0:rgb48x40.ppm:--lossless --levels 0"
  "rgb25x19_16_q95:rgb25x19_16.ppm:-q 95"
  "rgb16x16_5_me2:rgb16x16_5.ppm:--max-error 2 --tile 16"
  "rgba40x9_me2:rgba40x9.pam:--max-error 2 --tile 16"
  "rgba33x29_q60_paper:rgba33x29.pam:-q 60 --coords paper --levels 5"
  "rgba12x12_16_lossless:rgba12x12_16.pam:--lossless"
  "rgba130x20_q75_t64:rgba130x20.pam:-q 75 --tile 64"
  "meta_rgb20x14_q75:meta_rgb20x14.png:-q 75"
  "meta_g16x16_16_me2:meta_g16x16_16.png:--max-error 2"
  "meta_ga10x10_lossless:meta_ga10x10.png:--lossless"
  "g40x24_faber_q50:g40x24.pgm:--filter faber -q 50"
  "g40x24_faber_paper_maxerr3:g40x24.pgm:--filter faber --coords paper --max-error 3"
  "rgb24x17_chaikin_lossless_t16:rgb24x17.ppm:--filter chaikin --lossless --tile 16"
)
mkdir -p "$T/rsw"
for s in "${specs[@]}"; do
  IFS=: read -r name input opts <<<"$s"
  # shellcheck disable=SC2086
  "$ENC" "$T/$input" -o "$T/rsw/$name.rsw" --threads 1 $opts
done

python3 - "$T/rsw" "$ROOT/fuzz/corpus" <<'EOF'
import os, sys, random, struct, shutil
src, dst = sys.argv[1], sys.argv[2]
random.seed(99)
names = sorted(os.listdir(src))
files = [(n[:-4], open(os.path.join(src, n), 'rb').read()) for n in names]
for h in ('fuzz_decode', 'fuzz_stream', 'fuzz_info', 'fuzz_roundtrip'):
    d = os.path.join(dst, h)
    os.makedirs(d, exist_ok=True)
    for old in os.listdir(d):  # seeds are rewritten; grown-* (merged fuzzer finds) stay
        if not old.startswith('grown-'):
            os.remove(os.path.join(d, old))
def put(h, name, data):
    assert len(data) < 20000, (name, len(data))
    open(os.path.join(dst, h, name), 'wb').write(data)
for i, (n, b) in enumerate(files):
    # decode: mode byte (allow_truncated, threads, allocator failure)
    put('fuzz_decode', n, bytes([i % 4]) + b)
    if i % 5 == 0:
        put('fuzz_decode', n + '_oom', bytes([0x0C | (i % 2) | ((i % 16) << 4)]) + b)
    if i % 3 == 0:
        put('fuzz_decode', n + '_cut', bytes([1]) + b[:len(b) * 2 // 3])
    if i % 3 == 1:  # CRCs rewritten before decoding
        put('fuzz_decode', n + '_fixcrc', bytes([0x41 | (i & 2)]) + b)
    # stream: flags byte + 4 seed bytes
    flags = 0x04 | (i % 4) | ((i % 4) << 4) | (0x08 if i % 2 else 0)
    put('fuzz_stream', n, bytes([flags]) + struct.pack('>I', random.getrandbits(32)) + b)
    if i % 4 == 0:
        put('fuzz_stream', n + '_cut', bytes([0x07]) + struct.pack('>I', random.getrandbits(32)) + b[:len(b) // 2])
    # info: the file itself, and a header-only prefix now and then
    put('fuzz_info', n, b)
    if i % 6 == 0:
        hl = struct.unpack('>I', b[8:12])[0]
        put('fuzz_info', n + '_head', b[:8 + 12 + hl])
# roundtrip: 9 parameter bytes + pixel bytes (see fuzz/fuzz_roundtrip.c)
shapes = [  # w, h, channels, depth code, quality, max_error code, levels, tile, b2 extra, flags
    (1, 1, 1, 0, 75, 1, 0, 0, 0x00, 0x07), (3, 17, 1, 0, 50, 0, 0, 0, 0x10, 0x03),
    (40, 9, 1, 0, 90, 3, 1, 0, 0x20, 0x01), (64, 64, 1, 0, 30, 1, 3, 16, 0x14, 0x05),
    (17, 33, 2, 0, 75, 0, 0, 0, 0x04, 0x02), (24, 24, 2, 4, 75, 3, 6, 8, 0x30, 0x01),
    (3, 17, 3, 0, 75, 3, 0, 0, 0x1C, 0x07), (40, 9, 3, 0, 75, 0, 2, 0, 0x14, 0x00),
    (48, 40, 3, 4, 95, 1, 0, 16, 0x54, 0x03), (16, 16, 3, 14, 60, 9, 4, 0, 0x34, 0x01),
    (40, 9, 4, 0, 75, 3, 0, 0, 0x14, 0x05), (33, 29, 4, 0, 10, 0, 5, 48, 0x10, 0x02),
    (12, 12, 4, 4, 75, 1, 0, 0, 0x94, 0x07), (64, 20, 4, 9, 75, 5, 2, 20, 0x24, 0x01),
    (20, 20, 1, 9, 75, 1, 4, 0, 0x34, 0x03), (31, 7, 1, 8, 75, 2, 0, 10, 0x44, 0x01),
]
for k, (w, h, c, dc, q, me, lv, t, extra, fl) in enumerate(shapes):
    params = bytes([w - 1, h - 1, (c - 1) | extra, dc, q - 1, me, lv, t, fl])
    npix = w * h * c * 2
    pix = bytes(random.getrandbits(8) if k % 2 else (i * 3 + (i // 7)) & 0xFF for i in range(min(npix, 3000)))
    put('fuzz_roundtrip', 'rt%02d_%dx%dx%d' % (k, w, h, c), params + pix)
print('seeds:', {h: len(os.listdir(os.path.join(dst, h))) for h in os.listdir(dst)})
EOF
# fuzz_signal: signal and curve files (pyramid, predictive, lossy, curve),
# mode byte 0x00 (as is), 0x01 (CRCs rewritten), 0x03 (and level 1)
D="$ROOT/fuzz/corpus/fuzz_signal"; mkdir -p "$D"
python3 - "$T" <<'EOF'
import math, struct, sys
t = sys.argv[1]
with open(t + '/s.csv', 'w') as f:
    f.write('date,value\n')
    for i in range(300): f.write('2020-%03d,%d.%02d\n' % (i, 300 + i % 17, i * 7 % 100))
with open(t + '/c.csv', 'w') as f:
    f.write('x,y\n')
    for i in range(60): f.write('%d,%d\n' % (1000 * math.cos(i * 0.1047), 600 * math.sin(i * 0.1047)))
fr = [(int(8000 * math.sin(i * 0.05)), int(8000 * math.sin(i * 0.05)) + (i * 7919 % 13) - 6) for i in range(700)]
data = b''.join(struct.pack('<hh', a, b) for a, b in fr)
hdr = b'RIFF' + struct.pack('<I', 36 + len(data)) + b'WAVEfmt ' + struct.pack('<IHHIIHH', 16, 1, 2, 8000, 32000, 4, 16)
open(t + '/st.wav', 'wb').write(hdr + b'data' + struct.pack('<I', len(data)) + data)
EOF
seed() { # name, rswenc arguments
    n=$1; shift
    "$ENC" "$@" -o "$T/sig.rsw" 2>/dev/null || return 0
    for m in 00 01 03; do { printf "\\x$m"; cat "$T/sig.rsw"; } > "$D/${n}_$m"; done
}
seed pred_lossless "$T/s.csv" --lossless --method predict
seed pred_bounded "$T/s.csv" --max-error 0.05 --method predict
seed pred_stereo "$T/st.wav" --lossless --method predict --tile 256
seed pred_stereo_d3 "$T/st.wav" --max-error 3 --method predict
seed pyr_lossless "$T/s.csv" --lossless --method pyramid
seed pyr_lossy "$T/st.wav" -q 60
seed curve_closed "$T/c.csv" --closed --filter dlg --max-error 2
du -sh "$ROOT/fuzz"
