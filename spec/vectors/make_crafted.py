#!/usr/bin/env python3
"""make_crafted.py - the conformance vectors that the reference encoder
cannot write, made byte by byte from the format document.

    python3 spec/vectors/make_crafted.py [OUTDIR]      (default: this directory)

Called by make_vectors.sh.  It writes:

  gray16_clamps.rsw        crafted: coefficients that reach every saturation
                           and clamp of the decoder (§10.8)
  rgba8_colour0_tile16.rsw crafted: RGBA coded without colour transform,
                           3 x 3 tiles; its prefixes leave tiles that no
                           segment reached (opaque alpha, §11.3)
  gray8_bad_ancillary.rsw  gray8_q75_meta.rsw with damaged ancillary chunks
                           inserted (bad CRCs, broken meta items, §2.3, §4.2)
  ga12_meta_oversized.rsw  ga12_1x97_q90.rsw with a meta item that inflates
                           to 2^26 + 1 bytes (skipped, §4.2, §14.1)
  v2_gray16_clamps.rsw     gray16_clamps.rsw as a version-2 file (same
                           samples: depth 16 keeps the bound 2^30)
  v2_gray12_clamps.rsw     crafted, version 2, depth 12: values reach every
                           clamp at 2^26 (§10.8)
  v2_gray12_faber_clamps.rsw  the same with the open Faber rule (filter 3):
                           every clamp of §10.9 at 2^26
  v2_spliced_levl.rsw      error: LEVL chunks of v2_gray12_q90.rsw after the
                           HEAD of v2_gray8_q75_meta.rsw (stream id, §6.2)
  v2_bad_digest.rsw        error: the same splice with the stream ids
                           rewritten; the digest at IEND fails (§6.4)
  v2_sig_rho.rsw           v2_sig_chaikin_t128_q60.rsw with rho = -100 in
                           its HEAD: rho on the coarse band, and 64|q| +
                           rho < 0 taken as 0 (§17.4)
  v2_sig_bad_crc.rsw       error: v2_sig_chaikin_t128_q60.rsw with one byte
                           of piece 1's segment in LEVL(2) changed (the
                           piece's CRC fails, §6.2 rule 4, §17.1)
  v2_crv_empty_segment.rsw v2_crv_faber_open_q60.rsw with piece 1's segment
                           in LEVL(1), which holds no value (the piece does
                           not split at level 6), cut to 0 bytes: never
                           checked for overrun, the same samples (§8.4)
  v2_sig_second_head.rsw   error: v2_sig_chaikin_t128_q60.rsw with a copy of
                           its HEAD after LEVL(2): refused after its CRC
                           (SRSW_ECORRUPT, §2.4)
  v2_crv_second_head_crc.rsw  error: v2_crv_dlg_closed_q70.rsw with a copy
                           of its HEAD with a bad CRC after LEVL(2): the CRC
                           is checked first (SRSW_ECRC, §2.4)

Everything is deterministic (a fixed linear congruential generator, zlib
level 9), so the same bytes are written everywhere.  The derived ones need
the encoded vectors they are made from.  The script also checks, with
refdec.py, that each file exercises what it is made for: gray16_clamps.rsw,
v2_gray12_clamps.rsw and v2_gray12_faber_clamps.rsw must decode differently
when any one of the clamps is left out (the last also with §10.4's
placement of the coordinate change's clamp), v2_sig_rho.rsw when the coarse band ignores rho or 64|q| + rho
may be negative, the encoded v2_sig_edges_maxerr10.rsw when the residual is
added before the sample clamp (§17.4), v2_crv_empty_segment.rsw when a
segment of no value is checked for overrun (and it must give the samples of
v2_crv_faber_open_q60.rsw at every level), and the error vectors must fail
where they are meant to (a second HEAD at the last byte of its CRC, its
prefixes before that truncated files).

Section numbers refer to spec/rsw-format.md.
"""
import os
import struct
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True   # no __pycache__ in spec/vectors
import refdec  # noqa: E402  (its context update and the self-checks)

M32 = 0xFFFFFFFF
SIG = bytes([0x8B, 0x52, 0x53, 0x57, 0x0D, 0x0A, 0x1A, 0x0A])


class Rng:
    def __init__(self, seed): self.s = seed & M32

    def next(self):
        self.s = (self.s * 1664525 + 1013904223) & M32
        return self.s >> 16

    def range(self, lo, hi):  # lo..hi inclusive
        return lo + self.next() % (hi - lo + 1)


# ---- container ---------------------------------------------------------------
def chunk(typ, data, crc=None):
    if crc is None:
        crc = zlib.crc32(typ + data)
    return struct.pack('>I', len(data)) + typ + data + struct.pack('>I', crc & M32)


def split_chunks(data):
    """[(type, whole chunk bytes)] of a file, signature excluded."""
    out, pos = [], 8
    while pos + 12 <= len(data):
        n = struct.unpack('>I', data[pos:pos + 4])[0]
        out.append((data[pos + 4:pos + 8], data[pos:pos + 12 + n]))
        pos += 12 + n
    return out


def head(width, height, C, depth, colour, coords, T, L, quality, rho, steps, flags=0, D=-1, bounds=(),
         version=1, stream_id=0, filt=1):
    """steps[p] = (detail[l][o] for l = 1..L as a dict {(l, o): code}, ll code); filt: the rule (§3.1)."""
    d = struct.pack('>BIIBBBBBIBBbBi', version, width, height, C, depth, colour, filt, coords, T, L, quality, rho,
                    flags, D) + bytes([0, 3 if version >= 2 else 0])   # kind 0 (image), revision (§3.1)
    if version >= 2:
        d += struct.pack('>I', stream_id)            # §3.1: stream_id at 28..31
    for p in range(C):
        det, ll = steps[p]
        for l in range(1, L + 1):
            for o in range(3):
                d += struct.pack('>H', det[(l, o)])
        d += struct.pack('>H', ll)
    d += bytes([len(bounds)]) + b''.join(struct.pack('>i', b) for b in bounds)
    return chunk(b'HEAD', d)


def levl(s, segs, version=1, stream_id=0):
    tab = b''.join(struct.pack('>II', len(g), zlib.crc32(g)) for g in segs)
    sid = struct.pack('>I', stream_id) if version >= 2 else b''
    return chunk(b'LEVL', bytes([s]) + sid + tab + b''.join(segs))


def stream_id(segs_in_file_order):
    """§6.4: CRC-32 over the big-endian CRC-32 of every tile segment."""
    c = 0
    for g in segs_in_file_order:
        c = zlib.crc32(struct.pack('>I', zlib.crc32(g)), c)
    return c


# ---- §8 range encoder (LZMA style; the decoder of §8 inverts it) ----------------
def adapt(st, b):
    """§8.2: the update of a context state [fast, slow, n] after decision b
    (n is None in version 1): the decoder's own (refdec.update)."""
    refdec.update(st, b)


p0 = refdec.p0  # §8.2


class RCEnc:
    def __init__(self):
        self.low, self.range, self.cache, self.cache_size = 0, M32, 0, 1
        self.skip_first, self.out = True, bytearray()

    def put(self, b):
        if self.skip_first:   # the always-zero first byte is not stored (§8.1)
            self.skip_first = False
            return
        self.out.append(b & 255)

    def shift_low(self):
        if (self.low & M32) < 0xFF000000 or (self.low >> 32) != 0:
            carry, temp = self.low >> 32, self.cache
            while True:
                self.put(temp + carry)
                temp = 0xFF
                self.cache_size -= 1
                if self.cache_size == 0:
                    break
            self.cache = (self.low >> 24) & 255
        self.cache_size += 1
        self.low = (self.low & 0x00FFFFFF) << 8

    def norm(self):
        while self.range < (1 << 24):
            self.range = (self.range << 8) & M32
            self.shift_low()

    def bit(self, st, b):
        bound = (self.range >> 16) * p0(st)
        if b:
            self.low += bound
            self.range -= bound
        else:
            self.range = bound
        adapt(st, b)
        self.norm()

    def bypass(self, v, n):
        for i in range(n - 1, -1, -1):
            self.range >>= 1
            if (v >> i) & 1:
                self.low += self.range
            self.norm()

    def finish(self):
        for _ in range(5):
            self.shift_low()
        return bytes(self.out)


# ---- §7 band coding --------------------------------------------------------------
TAB = [0, 1, 2, 3, 4, 5, 5, 6, 6, 6, 7, 7, 7, 7, 7, 8, 8, 8, 8, 8, 8, 8, 8, 9]


def new_ctx(version):  # §7.1
    n0 = 0 if version >= 2 else None
    s = lambda n: [[32768, 32768, n0] for _ in range(n)]
    return dict(zero=[s(30) for _ in range(10)], gt1=[s(30) for _ in range(10)], gt2=[s(30) for _ in range(10)],
                sign=[s(9) for _ in range(10)], eg=[[s(16) for _ in range(5)] for _ in range(10)],
                mant=[s(27) for _ in range(10)], group=[s(4) for _ in range(10)], first=[s(8) for _ in range(10)],
                row=[s(2) for _ in range(10)])


def encode_band(rc, cx, cls, q, bw, bh, parent, v2):  # §7.6; v2: with zero groups
    m = lambda v: min(abs(v), 15)
    g = lambda x, y: q[y * bw + x] if 0 <= x < bw and 0 <= y else 0

    def pbucket(x, y):
        if not parent:
            return 0
        P, pw, ph = parent
        py, px = min(y >> 1, ph - 1), min(x >> 1, pw - 1)
        p = 2 * m(P[py * pw + px]) + (m(P[py * pw + px - 1]) if px > 0 else 0) + \
            (m(P[py * pw + px + 1]) if px + 1 < pw else 0) + (m(P[(py - 1) * pw + px]) if py > 0 else 0) + \
            (m(P[(py + 1) * pw + px]) if py + 1 < ph else 0)
        return 0 if p == 0 else 1 if p <= 3 else 2

    def quiet(x, y):  # §7.6, version 2
        return not (g(x - 2, y) or g(x - 1, y) or any(g(i, y - 1) for i in range(x - 1, x + 9)) or
                    any(g(i, y - 2) for i in range(x, x + 8)))

    for y in range(bh):
        # §7.6 row decision (the crafted files have no luma band: context 0)
        if v2 and bw >= 8 and not any(g(x, y - 1) or g(x, y - 2) or pbucket(x, y) for x in range(bw)):
            nz = any(q[y * bw + x] for x in range(bw))
            rc.bit(cx['row'][cls][0], nz)
            if not nz:
                continue
        x = 0
        while x < bw:
            if v2 and x % 8 == 0 and x + 8 <= bw and quiet(x, y):
                gctx = 0
                for i in range(8):
                    gctx |= pbucket(x + i, y)
                nz = [i for i in range(8) if q[y * bw + x + i]]
                rc.bit(cx['group'][cls][gctx], bool(nz))
                if nz:
                    k, node = nz[0], 1              # the first nonzero position: 3 decisions, MSB first
                    for j in (2, 1, 0):
                        b = (k >> j) & 1
                        rc.bit(cx['first'][cls][node], b)
                        node = 2 * node + b
                    encode_value(rc, cx, cls, q, bw, x + k, y, pbucket, nonzero=True)
                    for i in range(k + 1, 8):
                        encode_value(rc, cx, cls, q, bw, x + i, y, pbucket)
                x += 8
                continue
            encode_value(rc, cx, cls, q, bw, x, y, pbucket)
            x += 1


def encode_value(rc, cx, cls, q, bw, x, y, pbucket, nonzero=False):  # §7.2-§7.5; nonzero: no zero decision
    m = lambda v: min(abs(v), 15)
    sg = lambda v: (v > 0) - (v < 0)
    g = lambda x, y: q[y * bw + x] if 0 <= x < bw and 0 <= y else 0
    W, WW, N, NN, NW, NE = g(x - 1, y), g(x - 2, y), g(x, y - 1), g(x, y - 2), g(x - 1, y - 1), g(x + 1, y - 1)
    s = 2 * m(W) + 2 * m(N) + m(NW) + m(NE) + m(WW) + m(NN)
    zb = TAB[s] if s < 24 else 9
    pb = pbucket(x, y)
    zctx, egctx, sctx = 3 * zb + pb, min((zb + pb) // 3, 4), 3 * (sg(W) + 1) + (sg(N) + 1)
    v = q[y * bw + x]
    if nonzero:
        assert v != 0
    else:
        rc.bit(cx['zero'][cls][zctx], v != 0)
        if v == 0:
            return
    rc.bit(cx['sign'][cls][sctx], v < 0)
    a = abs(v)
    assert a <= (1 << 27) + 1
    rc.bit(cx['gt1'][cls][zctx], a > 1)
    if a == 1:
        return
    rc.bit(cx['gt2'][cls][zctx], a > 2)
    if a == 2:
        return
    r = a - 2
    k = r.bit_length() - 1
    for i in range(k):
        rc.bit(cx['eg'][cls][egctx][min(i, 15)], 1)
    if k < 26:
        rc.bit(cx['eg'][cls][egctx][min(k, 15)], 0)
    if k > 0:
        rc.bit(cx['mant'][cls][k], (r >> (k - 1)) & 1)
        if k > 1:
            rc.bypass(r & ((1 << (k - 1)) - 1), k - 1)


def med_residuals(v, w, h):
    res = []
    for y in range(h):
        for x in range(w):
            if y == 0:
                pred = v[x - 1] if x > 0 else 0
            elif x == 0:
                pred = v[(y - 1) * w]
            else:
                W, N, NW = v[y * w + x - 1], v[(y - 1) * w + x], v[(y - 1) * w + x - 1]
                pred = min(W, N) if NW >= max(W, N) else max(W, N) if NW <= min(W, N) else W + N - NW
            res.append(v[y * w + x] - pred)
    return res


def tile_segments(H, w, h, planes):
    """The L + 1 segments of one tile.  planes[p] = {'LL': values, (l, o): values}."""
    L, C, v2, rule = H['L'], H['C'], H.get('version', 1) >= 2, H.get('filter', 1)
    chroma = lambda p: 1 if H['colour'] == 1 and p in (1, 2) else 0
    segs = []
    for s in range(L + 1):
        rc, cx = RCEnc(), new_ctx(H.get('version', 1))
        if s == 0:
            cw, ch = refdec.axis_len(w, L, rule), refdec.axis_len(h, L, rule)
            for p in range(C):
                res = med_residuals(planes[p]['LL'], cw, ch)
                assert max(abs(x) for x in res) <= (1 << 27) + 1
                encode_band(rc, cx, 6 + chroma(p), res, cw, ch, None, v2)
        else:
            l = L + 1 - s
            for p in range(C):
                for o in range(3):
                    bw, bh = refdec.band_size(w, h, l, o, rule)
                    if bw == 0:
                        continue
                    parent = None
                    if l < L:
                        pw, ph = refdec.band_size(w, h, l + 1, o, rule)
                        if pw:
                            parent = (planes[p][(l + 1, o)], pw, ph)
                    encode_band(rc, cx, o + 3 * chroma(p), planes[p][(l, o)], bw, bh, parent, v2)
        segs.append(rc.finish())
    return segs


def crafted_file(H, tile_planes, steps):
    """H: width, height, C, depth, colour, coords, T, L, rho [, version, filter]; tile_planes(t, w, h) -> planes."""
    tx, ty = -(-H['width'] // H['T']), -(-H['height'] // H['T'])
    allsegs = []
    for t in range(tx * ty):
        x0, y0 = (t % tx) * H['T'], (t // tx) * H['T']
        w, h = min(H['T'], H['width'] - x0), min(H['T'], H['height'] - y0)
        allsegs.append(tile_segments(H, w, h, tile_planes(t, w, h)))
    version = H.get('version', 1)
    sid = stream_id([allsegs[t][s] for s in range(H['L'] + 1) for t in range(tx * ty)])  # segment by segment
    out = SIG + head(H['width'], H['height'], H['C'], H['depth'], H['colour'], H['coords'], H['T'], H['L'], 0,
                     H['rho'], steps, version=version, stream_id=sid, filt=H.get('filter', 1))
    for s in range(H['L'] + 1):
        out += levl(s, [allsegs[t][s] for t in range(tx * ty)], version, sid)
    return out + chunk(b'IEND', b'')


def band_sizes(w, h, L, rule=1):
    return {(l, o): refdec.band_size(w, h, l, o, rule) for l in range(1, L + 1) for o in range(3)}


def ll_towards(target, w, h):
    """LL values as close to target as MED residuals of at most 2^27 + 1 and
    |value| <= 2^30 - 1 (§7.5, §7.7) allow, chosen in raster order."""
    v = [0] * (w * h)
    lim, vmax = (1 << 27) + 1, 1073741823
    for y in range(h):
        for x in range(w):
            if y == 0:
                pred = v[x - 1] if x > 0 else 0
            elif x == 0:
                pred = v[(y - 1) * w]
            else:
                W, N, NW = v[y * w + x - 1], v[(y - 1) * w + x], v[(y - 1) * w + x - 1]
                pred = min(W, N) if NW >= max(W, N) else max(W, N) if NW <= min(W, N) else W + N - NW
            want = max(-vmax, min(vmax, target[y * w + x]))
            v[y * w + x] = pred + max(-lim, min(lim, want - pred))
    return v


# ---- gray16_clamps.rsw -------------------------------------------------------------
# 82 x 41 samples of 16-bit gray in two 41 x 41 tiles (T = 41), L = 2,
# orthonormal coordinates, rho = -128.
#
# Detail steps are the largest there are (level 1: code 0xF7FF, 32760
# sample units; level 2: exponent 30), so every |q| >= 64 saturates in the
# dequantizer (|c| = 2^29 - 1, §9.2), and |q| = 1 or 2 gives 64|q| + rho <= 0,
# which dequantizes to 0.  In tile 0 the top-left part of every band holds
# such values with alternating signs: the coordinate change (§10.4) and the
# synthesis (§10.5) reach their clamps at +-2^30.  The rest of tile 0 is
# quiet (details that dequantize to 0, LL values on a ramp of samples), so
# the transition shows how the clamped values spread.  The LL step is 16
# sample units: LL values of magnitude above 2^17 saturate too.
#
# Tile 1 has no details; its LL band climbs, with MED residuals of 2^27, to
# the largest value a segment may hold, 2^30 - 1 in row 0, and falls to
# -(2^30 - 1) in row 6 (§7.7), both saturating in the dequantizer.
#
# v2_gray16_clamps.rsw: the same values in a version-2 file.  Depths above
# 12 keep the bound 2^30 in version 2 (§10.8), so it decodes to the same
# samples as gray16_clamps.rsw.
#
# v2_gray12_clamps.rsw: the same layout in a version-2 file of depth 12,
# where every transform value is clamped at +-2^26 (§10.8).  The LL step is
# 1 sample unit and the LL values of the loud part lie between 2^15 and
# 2^15 + 65535 (Rng.range spans at most 2^16 values: |c| from 2^23 to about
# 2^24.6, below the clamp, which tile 1's LL values reach); the quiet part
# ramps within 0..4095.  make_crafted.py checks that it decodes differently if any one of
# the four clamps at 2^26 (LL and detail dequantization, coordinate change,
# synthesis) is left out, and with the version-1 bound.
#
# v2_gray12_faber_clamps.rsw: v2_gray12_clamps.rsw's layout and values with
# the open Faber rule (`filter` 3, §10.9: 41 -> 21 -> 11, the integer factors
# of §17.4 for P^T P and Q^T Q), except that the loud LL values of tile 0
# have |c| from 2^26 to 2^29, and its details are quiet in a strip of the
# first columns: there LL values of opposite signs beyond the clamp meet in
# the synthesis without details that would saturate it anyway.  make_crafted.py checks that it decodes
# differently if any one clamp at 2^26 is left out (the dequantizations, the
# clamp after each pass of the coordinate change, the synthesis), with the
# version-1 bound, and with §10.4's placement of the coordinate change's
# clamp (at VMAX inside the back-substitution instead of after it).
def clamps_file(version=1, depth=16, rule=1):
    H = dict(width=82, height=41, C=1, depth=depth, colour=0, coords=1, T=41, L=2, rho=-128, version=version,
             filter=rule)
    deep = depth > 12
    w = h = 41
    sizes = band_sizes(w, h, H['L'], rule)
    big = (1 << 27) + 1
    cw, ch = refdec.axis_len(w, 2, rule), refdec.axis_len(h, 2, rule)
    quiet = lambda x, y, bw, bh: 5 * x >= 3 * bw or 5 * y >= 3 * bh

    def tile0(r):
        planes = {}
        target = []
        for y in range(ch):
            for x in range(cw):
                if quiet(x, y, cw, ch) and deep:
                    target.append(500 + 160 * x + 90 * y + r.range(0, 60))   # samples / 16
                elif quiet(x, y, cw, ch):
                    target.append((500 + 160 * x + 90 * y + r.range(0, 60)) // 2)   # samples
                elif deep:
                    target.append((1 if (x + y) % 2 else -1) * r.range(1 << 18, 1 << 26))
                elif rule == 1:
                    target.append((1 if (x + y) % 2 else -1) * r.range(1 << 15, 1 << 21))
                else:   # |c| from 2^26 to 2^29 (r.range spans at most 2^16)
                    target.append((1 if (x + y) % 2 else -1) * ((1 << 18) + 28 * r.range(0, 65535)))
        planes['LL'] = ll_towards(target, cw, ch)
        for (l, o), (bw, bh) in sizes.items():
            vals = []
            for y in range(bh):
                for x in range(bw):
                    u = r.next() % 8
                    if quiet(x, y, bw, bh) or (rule != 1 and x < (6 if l == 1 else 3)):
                        # (the other rules: also a strip of quiet details under loud LL values,
                        # where the LL clamp is not hidden by the synthesis clamp)
                        v = r.range(0, 2)             # dequantizes to 0 (rho = -128)
                    elif u == 0:
                        v = r.range(1, 2)             # 64|q| + rho <= 0: dequantizes to 0
                    elif u < 3:
                        v = r.range(3, 63)            # below the saturation
                    else:
                        v = r.range(64, big)          # saturates
                    sign = 1 if (x + y + (l + o) % 2) % 2 else -1
                    if l == 1 and o == 0 and y < bh // 2:
                        sign = 1 if x % 2 else -1      # column stripes for the vertical pass
                    vals.append(sign * v)
            planes[(l, o)] = vals
        return planes

    def tile1(r):
        target = []
        for y in range(ch):
            for x in range(cw):
                if y == 0:
                    target.append(min(x << 27, (1 << 30) - 1))
                elif y == 6:
                    target.append(-min(x << 27, (1 << 30) - 1))
                else:
                    target.append(2000 + 150 * y)          # rows without noise: MED follows W
        ll = ll_towards(target, cw, ch)
        assert ll[8] == (1 << 30) - 1 and ll[6 * cw + 8] == -((1 << 30) - 1)
        planes = {'LL': ll}
        for (l, o), (bw, bh) in sizes.items():
            planes[(l, o)] = [0] * (bw * bh)
        return planes

    r = Rng(20251216)
    tiles = [tile0(r), tile1(r)]
    steps = [({(l, o): (0xF7FF if l == 1 else 0xF000 + 0x100 * o) for l in (1, 2) for o in range(3)},
              0xA000 if deep else 0x8000)]
    return crafted_file(H, lambda t, tw, th: [tiles[t]], steps)


# ---- rgba8_colour0_tile16.rsw ------------------------------------------------------
# 40 x 40 RGBA, 8 bit, colour = 0 (R, G, B, A coded directly), T = 16: 3 x 3
# tiles, the last column and row 8 samples wide (not split), L = 1.  Smooth
# LL values (step 1.0, so each LL value is a sample value) and small details.
def colour0_file():
    H = dict(width=40, height=40, C=4, depth=8, colour=0, coords=1, T=16, L=1, rho=4)
    r = Rng(7)

    def planes_of(t, w, h):
        tx, ty = t % 3, t // 3
        out = []
        for p in range(4):
            cw, ch = refdec.axis_len(w, 1), refdec.axis_len(h, 1)
            ll = []
            for y in range(ch):
                for x in range(cw):
                    if p == 3:
                        v = 255 if (tx + ty) % 2 else 64 + 16 * x
                    else:
                        v = (40 * p + 60 * tx + 50 * ty + 9 * x + 7 * y + r.range(-3, 3)) % 256
                    ll.append(v)
            pl = {'LL': ll}
            for (l, o), (bw, bh) in band_sizes(w, h, 1).items():
                pl[(l, o)] = [r.range(-3, 3) if r.next() % 3 == 0 else 0 for _ in range(bw * bh)]
            out.append(pl)
        return out
    steps = [({(1, 0): 0x8800, (1, 1): 0x8800, (1, 2): 0x9000}, 0x8000) for _ in range(4)]
    return crafted_file(H, planes_of, steps)


# ---- gray8_bad_ancillary.rsw -----------------------------------------------------------
def bad_ancillary_file(base):
    ch = split_chunks(base)
    assert [t for t, _ in ch][:2] == [b'HEAD', b'meta']
    good = zlib.compress(b'damaged item', 9)
    bad_crc = lambda t, d: chunk(t, d, zlib.crc32(t + d) ^ 0x00010000)
    ins = {
        # after HEAD: a meta chunk with a wrong CRC (dropped, §2.3)
        0: [bad_crc(b'meta', bytes([4, 7]) + b'Comment' + good)],
        # after LEVL 0 (and before xTRa): broken items with good CRCs (skipped, §4.2)
        2: [chunk(b'meta', b'\x04'),                                        # shorter than 2 bytes
            chunk(b'meta', bytes([4, 80]) + b'k' * 80 + good),              # namelen 80
            chunk(b'meta', bytes([4, 9]) + b'Comment'),                     # name runs past the data
            chunk(b'meta', bytes([4, 1]) + b'K' + good[:-3]),               # zlib stream ends early
            chunk(b'meta', bytes([4, 1]) + b'K' + good[:-1] + bytes([good[-1] ^ 1])),  # bad Adler-32
            chunk(b'meta', bytes([4, 1]) + b'K' + b'\x78\x9c\xff\xff')],    # invalid deflate data
        # between LEVL chunks: an unknown ancillary chunk with a wrong CRC
        4: [bad_crc(b'xBAD', b'unknown ancillary chunk with a bad CRC: drop it')],
        # after the last LEVL, before IEND: a damaged meta and a damaged chunk of a space type
        len(ch) - 2: [bad_crc(b'meta', bytes([2, 0]) + good), bad_crc(b'x  y', b'')],
    }
    out = SIG
    for i, (t, c) in enumerate(ch):
        out += c + b''.join(ins.get(i, []))
    return out


# ---- ga12_meta_oversized.rsw -------------------------------------------------------------
def oversized_meta_file(base):
    ch = split_chunks(base)
    assert ch[0][0] == b'HEAD'
    z = zlib.compress(b'\0' * ((1 << 26) + 1), 9)       # inflates to 2^26 + 1 bytes
    small = zlib.compress(b'kept', 9)
    return SIG + ch[0][1] + chunk(b'meta', bytes([4, 7]) + b'Comment' + z) + \
        chunk(b'meta', bytes([4, 4]) + b'Note' + small) + b''.join(c for _, c in ch[1:])


# ---- v2_spliced_levl.rsw, v2_bad_digest.rsw ----------------------------------------------
# Two version-2 files of the same geometry (64 x 48 gray, one tile, L = 4):
# A = v2_gray8_q75_meta.rsw, B = v2_gray12_q90.rsw.  v2_spliced_levl.rsw is
# A up to and including its LEVL(1), then B's LEVL(2) .. LEVL(4) and IEND:
# in version 1 such a splice decodes without error (to a mixture of the
# two images); in version 2 the stream id of B's LEVL(2) differs from A's
# HEAD (§6.2: SRSW_ECORRUPT when its 5th data byte arrives).
# v2_bad_digest.rsw is the same splice with the stream id of B's LEVL
# chunks rewritten to A's (and their CRCs recomputed): every LEVL passes,
# and the digest of the tile CRCs checked at IEND (§6.4) does not match.
def with_stream_id(c, sid):
    """A LEVL chunk (whole chunk bytes) with its stream id replaced."""
    data = c[8:-4]
    return chunk(b'LEVL', data[:1] + struct.pack('>I', sid) + data[5:])


def splice(a, b, rewrite):
    ca, cb = split_chunks(a), split_chunks(b)
    sid = struct.unpack('>I', ca[0][1][8 + 28:8 + 32])[0]
    out, nlevl = SIG, 0
    for t, c in ca:                        # A through its LEVL(1)
        out += c
        nlevl += t == b'LEVL'
        if nlevl == 2:
            break
    seen = 0
    for t, c in cb:                        # B from its LEVL(2) on
        if t == b'LEVL':
            seen += 1
            if seen > 2:
                out += with_stream_id(c, sid) if rewrite else c
        elif t == b'IEND':
            out += c
    return out


# ---- self-checks with refdec.py ----------------------------------------------------------
def full_hash(data):
    H, tiles, complete, meta = refdec.read_file(data)
    assert complete
    return refdec.sample_hash(H, refdec.render(H, tiles, 0))[0], meta


def _from_ortho_unclamped(f, v, vmax):
    l1, l2 = f
    N = len(v)
    for j in range(N - 1, -1, -1):
        c1 = l1[j] if j + 1 < N else 0
        c2 = l2[j] if j + 2 < N else 0
        if c1 or c2:
            v[j] -= (c1 * v[j + 1] + (c2 * v[j + 2] if j + 2 < N else 0) + (1 << 23)) >> 24


def _synth_unclamped(self, C, E, vmax):
    out = []
    for i in range(self.m):
        s = 24
        for j, wt in self.P[i].items(): s += wt * C[j]
        for k, wt in self.Q[i].items(): s += wt * E[k]
        out.append(s // 48)
    return out


def _rule_from_ortho_inside(f, v, vmax):
    """§17.4 (d) with §10.4's placement of the clamp: at VMAX, inside."""
    first, L = f
    acc = [0] * len(v)
    for i in range(len(v) - 1, -1, -1):
        vi = refdec.clamp(v[i] - ((acc[i] + (1 << (refdec.SIG_FB - 1))) >> refdec.SIG_FB), -vmax, vmax)
        v[i] = vi
        for k in range(first[i], i):
            acc[k] += L[i][k - first[i]] * vi


def _variants(version, rule=1):
    """(name, module attribute, replacement) for each clamp left out."""
    dq = refdec.dequant
    if rule == 1:
        out = [('coordinate change clamp', 'from_ortho', _from_ortho_unclamped),
               ('synthesis clamp', 'Line.synth', _synth_unclamped)]
    else:   # §10.9
        synth = refdec.SigLine.synth
        out = [('coordinate change clamp', 'rule_from_ortho', lambda f, v, vmax: refdec.sig_from_ortho(f, v)),
               ("coordinate change clamp at VMAX inside (§10.4's placement)", 'rule_from_ortho',
                _rule_from_ortho_inside),
               ('synthesis clamp', 'SigLine.synth', lambda self, C, E, vmax=None: synth(self, C, E))]
    if version == 1:
        out.append(('dequantizer saturation', 'Q_VMAX', 1 << 62))
    else:
        out += [('LL dequantization clamp', 'dequant_ll', lambda vals, s, vmax: [dq(v, s, 0) for v in vals]),
                ('detail dequantization clamp', 'dequant_detail',
                 lambda vals, s, rho, vmax: [dq(v, s, rho) for v in vals]),
                ('version-2 bound (2^30 instead)', 'TF_VMAX_V2', 1 << 30)]
    return out


def _patched(attr, value):
    """Decode with one attribute of refdec replaced; returns a restore function."""
    obj, name = (refdec.Line, 'synth') if attr == 'Line.synth' else \
        (refdec.SigLine, 'synth') if attr == 'SigLine.synth' else (refdec, attr)
    saved = getattr(obj, name)
    setattr(obj, name, value)
    return lambda: setattr(obj, name, saved)


def check_clamps(name, data, version, depth, rule=1):
    """Each clamp must matter: leaving any one out changes the decode."""
    ref, _ = full_hash(data)
    for what, attr, value in _variants(version, rule):
        restore = _patched(attr, value)
        try:
            hsh = full_hash(data)[0]
        finally:
            restore()
        if hsh == ref:
            sys.exit('make_crafted: %s does not depend on the %s' % (name, what))
    H, tiles, _, _ = refdec.read_file(data)
    maxv = (1 << depth) - 1
    px = [s for row in refdec.render(H, tiles, 0) for p in row for s in p]
    inner = sum(1 for s in px if 0 < s < maxv)
    print('make_crafted: %s depends on each clamp; %d of %d samples inside (0, %d)' % (name, inner, len(px), maxv))


def expect_error(name, data, typ, idx_of_type):
    """refdec must stop with SRSW_ECORRUPT at chunk idx_of_type of type typ."""
    H, tiles, complete, meta, err = refdec.read_stream(data)
    ch = split_chunks(data)
    want = [i for i, (t, _) in enumerate(ch) if t == typ][idx_of_type]
    assert err is not None and err.code == 'ECORRUPT' and err.chunk == want, (name, err)
    print('make_crafted: %s: %s at chunk %d (%s), byte %d: %s' % (name, err.code, err.chunk, typ.decode(), err.at, err))


# ---- signals (§17) -------------------------------------------------------------------
def with_rho(data, rho):
    """A file with its HEAD's rho (byte 20) replaced and the HEAD CRC redone."""
    ch = split_chunks(data)
    assert ch[0][0] == b'HEAD'
    d = bytearray(ch[0][1][8:-4])
    d[20] = rho & 255
    return SIG + chunk(b'HEAD', bytes(d)) + b''.join(c for _, c in ch[1:])


def bad_piece_crc(data, s, k):
    """The last byte of piece k's segment in LEVL(s) changed (its table CRC kept)."""
    out, nlevl = bytearray(data), 0
    pos, H = 8, None
    for t, c in split_chunks(data):
        if t == b'HEAD':
            H = refdec.parse_head(c[8:-4])
        if t == b'LEVL':
            if nlevl == s:
                npc = len(H['pieces'])
                tab = [struct.unpack('>II', c[13 + 8 * i:21 + 8 * i]) for i in range(npc)]
                off = pos + 8 + 5 + 8 * npc + sum(n for n, _ in tab[:k])
                assert tab[k][0] > 0
                out[off + tab[k][0] - 1] ^= 0x5A
                return bytes(out), off + tab[k][0] - 1
            nlevl += 1
        pos += len(c)
    raise AssertionError('no LEVL(%d)' % s)


def sig_hash(data):
    H, pieces, complete, meta = refdec.read_file(data)
    assert complete
    return refdec.sig_hash(H, refdec.render_signal(H, pieces, 0))[0]


def check_rho(name, data):
    """The decode changes if the coarse band ignores rho, or if 64|q| + rho
    may go below 0."""
    ref = sig_hash(data)
    for what, attr, value in (('rho of the coarse band', 'SIG_COARSE_RHO', False),
                              ('floor of 64|q| + rho at 0', 'SIG_M_FLOOR', -(1 << 40))):
        restore = _patched(attr, value)
        try:
            hsh = sig_hash(data)
        finally:
            restore()
        if hsh == ref:
            sys.exit('make_crafted: %s does not depend on the %s' % (name, what))
    print('make_crafted: %s depends on the coarse band\'s rho and on the floor of 64|q| + rho' % name)


def levl_segments(data):
    """(HEAD data, [[segment of piece k] for each LEVL in file order]) of a
    version-2 signal or curve file."""
    ch = split_chunks(data)
    assert ch[0][0] == b'HEAD'
    hd = ch[0][1][8:-4]
    npc = len(refdec.parse_head(hd)['pieces'])
    out = []
    for t, c in ch:
        if t == b'LEVL':
            body = c[8:-4]
            assert body[0] == len(out) and body[1:5] == hd[28:32]
            tab = [struct.unpack('>II', body[5 + 8 * k:13 + 8 * k]) for k in range(npc)]
            off, segs = 5 + 8 * npc, []
            for n, crc in tab:
                segs.append(body[off:off + n])
                assert zlib.crc32(segs[-1]) == crc
                off += n
            assert off == len(body)
            out.append(segs)
    return hd, out


def with_segments(data, hd, levls):
    """data with its HEAD and LEVL chunks rebuilt from hd and the segments:
    the LEVL tables, the stream id (§6.4, in HEAD and every LEVL) and the
    CRCs recomputed; the other chunks as they are."""
    sid = stream_id([g for segs in levls for g in segs])
    d = bytearray(hd)
    d[28:32] = struct.pack('>I', sid)
    out, li = SIG, 0
    for t, c in split_chunks(data):
        if t == b'HEAD':
            out += chunk(b'HEAD', bytes(d))
        elif t == b'LEVL':
            out += levl(li, levls[li], 2, sid)
            li += 1
        else:
            out += c
    return out


def empty_segment_file(data, s, k):
    """Piece k's segment in LEVL(s) cut to 0 bytes (it must hold no value)."""
    hd, levls = levl_segments(data)
    assert with_segments(data, hd, levls) == data       # the rebuild alone changes nothing
    H = refdec.parse_head(hd)
    pc = refdec.new_piece(H, *H['pieces'][k])
    assert 1 <= s <= H['L'] and pc['dlen'][H['L'] + 1 - s] == 0 and len(levls[s][k]) > 0
    levls[s][k] = b''
    return with_segments(data, hd, levls)


def second_head_file(data, after, bad_crc):
    """A copy of the file's HEAD inserted after its LEVL(after), with a bad
    CRC if bad_crc.  Returns the file, the index of the copy's chunk and the
    offsets of the last bytes of its chunk header and of its CRC."""
    ch = split_chunks(data)
    h = ch[0][1]
    if bad_crc:
        h = h[:-4] + struct.pack('>I', struct.unpack('>I', h[-4:])[0] ^ 0x00400000)
    out, nlevl = bytearray(SIG), 0
    for i, (t, c) in enumerate(ch):
        out += c
        if t == b'LEVL':
            if nlevl == after:
                idx, pos = i + 1, len(out)
                out += h
            nlevl += 1
    return bytes(out), idx, pos + 7, pos + len(h) - 1


def _overrun_always_checked(orig):
    """decode_signal_segment with the overrun check also on a segment that
    holds no value (what §8.4 forbids)."""
    def dec(H, pc, s, data):
        if not H['flags'] & 4 and 1 <= s <= H['L'] and pc['dlen'][H['L'] + 1 - s] == 0 and refdec.RC(data).overrun:
            raise refdec.Corrupt("overrun of a segment of no value")
        return orig(H, pc, s, data)
    return dec


def check_empty_segment(name, data, base):
    """The same samples as base at every level, and different ones (or an
    error) when a segment of no value is checked for overrun."""
    H = refdec.read_file(data)[0]
    for K in range(H['L'] + 1):
        a = refdec.read_file(data)
        b = refdec.read_file(base)
        assert refdec.sig_hash(a[0], refdec.render_signal(a[0], a[1], K)) == \
            refdec.sig_hash(b[0], refdec.render_signal(b[0], b[1], K)), (name, K)
    restore = _patched('decode_signal_segment', _overrun_always_checked(refdec.decode_signal_segment))
    try:
        try:
            hsh = sig_hash(data)
        except refdec.Corrupt as e:
            hsh = 'error: %s' % e
    finally:
        restore()
    if hsh == sig_hash(base):
        sys.exit('make_crafted: %s does not depend on a segment of no value being unchecked' % name)
    print('make_crafted: %s: the samples of the base at every level; with the overrun checked: %s' % (name, hsh))


def check_second_head(name, data, base, code, idx, hdr_end, crc_end, after):
    """The error at the last byte of the second HEAD's CRC (not at its chunk
    header), with what came before kept; a prefix up to it is a truncated
    file with the same pieces."""
    assert refdec.parse_head(split_chunks(data)[idx][1][8:-4]) == refdec.parse_head(split_chunks(base)[0][1][8:-4])
    H, pieces, complete, meta, err = refdec.read_stream(data)
    assert err is not None and err.code == code and err.chunk == idx and err.at == crc_end > hdr_end, (name, err)
    assert all(pc['segs'] == after + 1 for pc in pieces), name
    kept = refdec.sig_hash(H, refdec.render_signal(H, pieces, 0))
    for n in (hdr_end + 1, (hdr_end + crc_end) // 2, crc_end):
        H2, p2, complete, meta, e2 = refdec.read_stream(data[:n])
        assert e2 is None and not complete and refdec.sig_hash(H2, refdec.render_signal(H2, p2, 0)) == kept, (name, n)
    # the same prefix of the base file (without the second HEAD) keeps the same signal
    H3, p3, _, _, e3 = refdec.read_stream(base[:hdr_end - 7])
    assert e3 is None and refdec.sig_hash(H3, refdec.render_signal(H3, p3, 0)) == kept, name
    print('make_crafted: %s: %s at chunk %d, byte %d (its chunk header ends at %d): %s' %
          (name, err.code, err.chunk, err.at, hdr_end, err))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else HERE
    files = {'gray16_clamps.rsw': clamps_file(), 'rgba8_colour0_tile16.rsw': colour0_file(),
             'v2_gray16_clamps.rsw': clamps_file(2, 16), 'v2_gray12_clamps.rsw': clamps_file(2, 12),
             'v2_gray12_faber_clamps.rsw': clamps_file(2, 12, 3)}
    base = open(os.path.join(out, 'gray8_q75_meta.rsw'), 'rb').read()
    files['gray8_bad_ancillary.rsw'] = bad_ancillary_file(base)
    base2 = open(os.path.join(out, 'ga12_1x97_q90.rsw'), 'rb').read()
    files['ga12_meta_oversized.rsw'] = oversized_meta_file(base2)
    a = open(os.path.join(out, 'v2_gray8_q75_meta.rsw'), 'rb').read()
    b = open(os.path.join(out, 'v2_gray12_q90.rsw'), 'rb').read()
    files['v2_spliced_levl.rsw'] = splice(a, b, False)
    files['v2_bad_digest.rsw'] = splice(a, b, True)
    sg = open(os.path.join(out, 'v2_sig_chaikin_t128_q60.rsw'), 'rb').read()
    files['v2_sig_rho.rsw'] = with_rho(sg, -100)
    files['v2_sig_bad_crc.rsw'], bad_at = bad_piece_crc(sg, 2, 1)
    fo = open(os.path.join(out, 'v2_crv_faber_open_q60.rsw'), 'rb').read()
    files['v2_crv_empty_segment.rsw'] = empty_segment_file(fo, 1, 1)
    files['v2_sig_second_head.rsw'], *sh = second_head_file(sg, 2, False)
    dlg = open(os.path.join(out, 'v2_crv_dlg_closed_q70.rsw'), 'rb').read()
    files['v2_crv_second_head_crc.rsw'], *shc = second_head_file(dlg, 2, True)
    for name, data in files.items():
        with open(os.path.join(out, name), 'wb') as f:
            f.write(data)
        print('make_crafted: %s, %d bytes' % (name, len(data)))
    check_clamps('gray16_clamps.rsw', files['gray16_clamps.rsw'], 1, 16)
    check_clamps('v2_gray12_clamps.rsw', files['v2_gray12_clamps.rsw'], 2, 12)
    check_clamps('v2_gray12_faber_clamps.rsw', files['v2_gray12_faber_clamps.rsw'], 2, 12, 3)
    # version 2 keeps the bound 2^30 for 16-bit samples: the same image as version 1
    assert full_hash(files['v2_gray16_clamps.rsw'])[0] == full_hash(files['gray16_clamps.rsw'])[0]
    # the damaged chunks change nothing: same image, same items as the base
    assert full_hash(files['gray8_bad_ancillary.rsw']) == full_hash(base)
    h, meta = full_hash(files['ga12_meta_oversized.rsw'])
    assert h == full_hash(base2)[0] and [m[1] for m in meta] == ['Note'], meta
    expect_error('v2_spliced_levl.rsw', files['v2_spliced_levl.rsw'], b'LEVL', 2)
    expect_error('v2_bad_digest.rsw', files['v2_bad_digest.rsw'], b'IEND', 0)
    check_rho('v2_sig_rho.rsw', files['v2_sig_rho.rsw'])
    # an encoded vector: its residual must land on clamped samples somewhere
    edges = open(os.path.join(out, 'v2_sig_edges_maxerr10.rsw'), 'rb').read()
    restore = _patched('SIG_CLAMP_BEFORE_RESIDUAL', False)
    try:
        unclamped = sig_hash(edges)
    finally:
        restore()
    if unclamped == sig_hash(edges):
        sys.exit('make_crafted: v2_sig_edges_maxerr10.rsw does not depend on the clamp before the residual')
    print('make_crafted: v2_sig_edges_maxerr10.rsw depends on the clamp before the residual')
    H, pieces, complete, meta, err = refdec.read_stream(files['v2_sig_bad_crc.rsw'])
    assert err is not None and err.code == 'ECRC' and err.at == bad_at and pieces[0]['segs'] == 3 and \
        pieces[1]['segs'] == 2, err
    print('make_crafted: v2_sig_bad_crc.rsw: %s at chunk %d, byte %d: %s' % (err.code, err.chunk, err.at, err))
    check_empty_segment('v2_crv_empty_segment.rsw', files['v2_crv_empty_segment.rsw'], fo)
    check_second_head('v2_sig_second_head.rsw', files['v2_sig_second_head.rsw'], sg, 'ECORRUPT', *sh, 2)
    check_second_head('v2_crv_second_head_crc.rsw', files['v2_crv_second_head_crc.rsw'], dlg, 'ECRC', *shc, 2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
