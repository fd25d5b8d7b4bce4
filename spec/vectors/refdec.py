#!/usr/bin/env python3
"""refdec.py - an independent rsw decoder written from spec/rsw-format.md.

It shares no code with libsrsw; its purpose is to show that the format
document is enough to decode the conformance vectors bit-exactly, in format
versions 1 and 2: images (version 2: with every `filter`, the cubic rule of
§10.1-§10.8 and the Chaikin and Faber rules of §10.9), and (version 2)
signals and curves (§17). It is
slow (pure Python) and meant for the small vectors only.

    python3 spec/vectors/refdec.py                  check every line of SHA256SUMS and ERRORS
    python3 spec/vectors/refdec.py --max-size N     ... whose vector has at most N bytes
    python3 spec/vectors/refdec.py FILE.rsw         print the SHA-256 of the full decode
    python3 spec/vectors/refdec.py --meta FILE.rsw  list the meta items a decoder keeps
    python3 spec/vectors/refdec.py --samples [--level K] [--bytes N] FILE.rsw
                                                    a signal's or curve's samples at level K
                                                    (of its first N bytes): one line per
                                                    sample, channels separated by spaces

The check prints "ok", "FAIL" or "skip" per line and a summary; it exits 1
if a line failed (tests/refdec_check.sh runs it in `make check`).

Section numbers in comments refer to spec/rsw-format.md.
"""
import hashlib
import os
import struct
import sys
import zlib

M32 = 0xFFFFFFFF
SIG = bytes([0x8B, 0x52, 0x53, 0x57, 0x0D, 0x0A, 0x1A, 0x0A])

# §10.8: the saturations and clamps of the decoding process.  They are
# module constants only so that make_crafted.py can check that a vector
# really depends on them (by decoding it once without); decoding always uses
# these values.
Q_VMAX = 536870911          # §9.2: dequantized magnitudes saturate at 2^29 - 1
TF_VMAX = 1 << 30           # §10.8: transform clamp of version 1, and of depths 13..16
TF_VMAX_V2 = 1 << 26        # §10.8: transform clamp from version 2 on, depths 1..12
LL_MAX = 1073741823         # §7.7: |LL value| above this is a corrupt segment
META_MAX = 1 << 26          # §4.2: meta chunk length and inflated item size
META_COUNT = 256            # §4.2: items kept


def clamp(v, lo, hi): return lo if v < lo else hi if v > hi else v


def vmax_of(H):  # §10.8: the bound of every transform clamp
    return TF_VMAX_V2 if H['version'] >= 2 and H['depth'] <= 12 else TF_VMAX


class Corrupt(Exception):
    """A decoding error.  code: the SRSW_E* name of §14.2; chunk: index of the
    chunk (0 = HEAD), offset: its file offset, at: offset of the byte whose
    arrival reveals the error (None where refdec does not track them)."""
    def __init__(self, msg, code='ECORRUPT', chunk=None, offset=None, at=None):
        Exception.__init__(self, msg)
        self.code, self.chunk, self.offset, self.at = code, chunk, offset, at


# ---- §5 line lengths ---------------------------------------------------------
# rule: the image's `filter` (§3.1): 1 open cubic, 2 open Chaikin, 3 open
# Faber; min, parity of the fitted length and n are the open rows of
# §17.3's table (RULES, below).
def ext(m): return m | 1                          # the cubic rule's fitted length
def splits(m, rule=1): return m >= RULES[(rule, 0)][0]
def fit_len(m, rule=1): return m if m % 2 == RULES[(rule, 0)][1] else m + 1
def coarse_len(m, rule=1): return RULES[(rule, 0)][2](fit_len(m, rule)) if splits(m, rule) else m
def detail_len(m, rule=1): return fit_len(m, rule) - coarse_len(m, rule) if splits(m, rule) else 0


def axis_len(m, l, rule=1):
    for _ in range(l):
        m = coarse_len(m, rule)
    return m


def band_size(w, h, l, o, rule=1):
    mw, mh = axis_len(w, l - 1, rule), axis_len(h, l - 1, rule)
    bw = coarse_len(mw, rule) if o == 1 else detail_len(mw, rule)
    bh = coarse_len(mh, rule) if o == 0 else detail_len(mh, rule)
    return (0, 0) if bw == 0 or bh == 0 else (bw, bh)


# ---- §8 range decoder ----------------------------------------------------------
V1 = None   # the count n of a version-1 context state: it has none (fixed rates)


def rates(n):  # §8.2: the adaptation rates (shifts) of a state that has seen n decisions
    if n is V1:
        return 3, 6
    k = (n + 2).bit_length() - 1                # floor(log2(n + 2)), 1..8
    return min(k, 4), min(k, 8)


def update(st, b):  # §8.2, with the state as it was when the decision was coded
    rf, rs = rates(st[2])
    if st[2] is V1:
        if b:
            st[0] -= st[0] >> rf
            st[1] -= st[1] >> rs
        else:
            st[0] += (65535 - st[0]) >> rf
            st[1] += (65535 - st[1]) >> rs
        return
    t = 8 if b else 65536 - 8                   # version 2: towards P_MIN / P_MAX; Python's >> is floor
    st[0] += (t - st[0]) >> rf
    st[1] += (t - st[1]) >> rs
    if st[2] < 254:
        st[2] += 1


def p0(st):  # §8.2
    q = (st[0] + st[1]) >> 1
    return min(max(q, 64), 65536 - 64) if st[2] is V1 else q


class RC:
    def __init__(self, buf):
        self.buf, self.pos, self.overrun = buf, 0, 0
        self.range, self.code = M32, 0
        for _ in range(4):
            self.code = ((self.code << 8) | self.next()) & M32

    def next(self):
        if self.pos < len(self.buf):
            self.pos += 1
            return self.buf[self.pos - 1]
        self.overrun += 1
        return 0

    def norm(self):
        while self.range < (1 << 24):
            self.range = (self.range << 8) & M32
            self.code = ((self.code << 8) | self.next()) & M32

    def bit(self, st):  # §8.2; st = [fast, slow, n], see Ctx
        bound = ((self.range >> 16) * p0(st)) & M32
        if self.code < bound:
            self.range, b = bound, 0
        else:
            self.code -= bound
            self.range -= bound
            b = 1
        update(st, b)
        self.norm()
        return b

    def bypass(self, n):
        v = 0
        for _ in range(n):
            self.range >>= 1
            b = 1 if self.code >= self.range else 0
            if b:
                self.code -= self.range
            v = (v << 1) | b
            self.norm()
        return v


# ---- §7 band coding -------------------------------------------------------------
TAB = [0, 1, 2, 3, 4, 5, 5, 6, 6, 6, 7, 7, 7, 7, 7, 8, 8, 8, 8, 8, 8, 8, 8, 9]


class Ctx:
    """The context states of one segment (§7.1): [fast, slow, n], n the
    number of decisions seen (up to 254) in version 2, V1 in version 1."""
    def __init__(self, version):
        n0 = 0 if version >= 2 else V1
        s = lambda: [32768, 32768, n0]
        self.zero = [[s() for _ in range(90)] for _ in range(10)]   # 30..89: version 2, with luma (§7.3)
        self.gt1 = [[s() for _ in range(90)] for _ in range(10)]
        self.gt2 = [[s() for _ in range(90)] for _ in range(10)]
        self.sign = [[s() for _ in range(27)] for _ in range(10)]   # 9..26: version 2, with luma
        self.eg = [[[s() for _ in range(16)] for _ in range(5)] for _ in range(10)]
        self.mant = [[s() for _ in range(27)] for _ in range(10)]
        self.group = [[s() for _ in range(4)] for _ in range(10)]   # version 2 (§7.6)
        self.first = [[s() for _ in range(8)] for _ in range(10)]   # version 2 (§7.6), nodes 1..7
        self.row = [[s() for _ in range(2)] for _ in range(10)]     # version 2 (§7.6), row decisions


def mag(v): return min(abs(v), 15)
def sgn(v): return (v > 0) - (v < 0)


def decode_value(rc, cx, cls, zctx, egctx, sctx):  # §7.5
    if not rc.bit(cx.zero[cls][zctx]):
        return 0
    return decode_nonzero(rc, cx, cls, zctx, egctx, sctx)


def decode_nonzero(rc, cx, cls, zctx, egctx, sctx):  # §7.5: a value known to be nonzero
    neg = rc.bit(cx.sign[cls][sctx])
    a = 1
    if rc.bit(cx.gt1[cls][zctx]):
        a = 2
        if rc.bit(cx.gt2[cls][zctx]):
            k = 0
            while k < 26 and rc.bit(cx.eg[cls][egctx][min(k, 15)]):
                k += 1
            r = 1
            if k > 0:
                r = (r << 1) | rc.bit(cx.mant[cls][k])
                if k > 1:
                    r = (r << (k - 1)) | rc.bypass(k - 1)
            a = r + 2
    return -a if neg else a


def wide_bucket(s):  # §7.4, wide bands: half steps of log2 s
    if s == 0:
        return 0
    k = s.bit_length() - 1
    return 1 + 2 * k + (1 if 128 * s >= 181 << k else 0)


def decode_band(rc, cx, cls, bw, bh, parent, v2, luma=None, wide=False):  # §7.6; v2: with zero groups
    # luma: version 2, chroma bands of YCoCg files: the luma band of the same
    # level and orientation (bw x bh), already decoded (§7.3); wide: version
    # 2, residual bands of images (§7.3-§7.4)
    q = [0] * (bw * bh)
    nmag = (lambda v: min(abs(v), 127)) if wide else mag   # neighbours' magnitudes
    g = lambda xx, yy: q[yy * bw + xx] if 0 <= xx < bw and 0 <= yy else 0

    def pbucket(x, y):  # §7.3-§7.4
        if not parent:
            return 0
        P, pw, ph = parent
        py, px = min(y >> 1, ph - 1), min(x >> 1, pw - 1)
        p = 2 * mag(P[py * pw + px])
        if px > 0: p += mag(P[py * pw + px - 1])
        if px + 1 < pw: p += mag(P[py * pw + px + 1])
        if py > 0: p += mag(P[(py - 1) * pw + px])
        if py + 1 < ph: p += mag(P[(py + 1) * pw + px])
        return 0 if p == 0 else 1 if p <= 3 else 2

    def one(x, y, dec=decode_value):  # §7.2-§7.5
        W, WW, N, NN, NW, NE = g(x - 1, y), g(x - 2, y), g(x, y - 1), g(x, y - 2), g(x - 1, y - 1), g(x + 1, y - 1)
        s = 2 * nmag(W) + 2 * nmag(N) + nmag(NW) + nmag(NE) + nmag(WW) + nmag(NN)
        if wide:                                    # §7.4: no parent, log2 buckets
            zb = wide_bucket(s)
            zctx, egctx = zb, min(zb // 5, 4)
        else:
            zb, pb = (TAB[s] if s < 24 else 9), pbucket(x, y)
            zctx, egctx = 3 * zb + pb, min((zb + pb) // 3, 4)
        sctx = 3 * (sgn(W) + 1) + (sgn(N) + 1)
        if luma is not None:                        # §7.3: the luma value at (x, y)
            Y = luma[y * bw + x]
            zctx += 30 * min(abs(Y), 2)
            sctx += 9 * (sgn(Y) + 1)
        q[y * bw + x] = dec(rc, cx, cls, zctx, egctx, sctx)

    def quiet(x, y):  # §7.6: every neighbour the contexts of x .. x+7 read is zero
        return (g(x - 2, y) == 0 and g(x - 1, y) == 0 and all(g(i, y - 1) == 0 for i in range(x - 1, x + 9)) and
                all(g(i, y - 2) == 0 for i in range(x, x + 8)))

    def row_decision(y):  # §7.6: the context of row y's row decision, or None when it has none
        if bw < 8 or any(g(x, y - 1) or g(x, y - 2) for x in range(bw)) or any(pbucket(x, y) for x in range(bw)):
            return None
        return 1 if luma is not None and any(luma[y * bw + x] for x in range(bw)) else 0

    for y in range(bh):
        if v2:
            rctx = row_decision(y)
            if rctx is not None and not rc.bit(cx.row[cls][rctx]):
                if rc.overrun:                      # a row of zeros, nothing more coded
                    raise Corrupt("segment data ran out")
                continue
        x = 0
        while x < bw:
            if v2 and x % 8 == 0 and x + 8 <= bw and quiet(x, y):
                gctx = 0
                for i in range(8):
                    gctx |= pbucket(x + i, y)
                if rc.bit(cx.group[cls][gctx]):     # 1: not all zero
                    node = 1                        # the position k of the first nonzero value,
                    for _ in range(3):              # 3 decisions on a tree, most significant first
                        node = 2 * node + rc.bit(cx.first[cls][node])
                    k = node - 8                    # node = 8 + k after the three steps
                    one(x + k, y, decode_nonzero)   # values x .. x+k-1 stay 0; x+k has no zero decision
                    for i in range(k + 1, 8):       # the rest one by one
                        one(x + i, y)
                x += 8                              # 0: eight zeros
                continue
            one(x, y)
            x += 1
        if rc.overrun:
            raise Corrupt("segment data ran out")
    return q


def decode_ll(rc, cx, cls, w, h, v2):
    q = decode_band(rc, cx, cls, w, h, None, v2)
    for y in range(h):
        for x in range(w):
            if y == 0:
                pred = q[x - 1] if x > 0 else 0
            elif x == 0:
                pred = q[(y - 1) * w]
            else:
                W, N, NW = q[y * w + x - 1], q[(y - 1) * w + x], q[(y - 1) * w + x - 1]
                pred = min(W, N) if NW >= max(W, N) else max(W, N) if NW <= min(W, N) else W + N - NW
            v = q[y * w + x] + pred
            if abs(v) > LL_MAX:
                raise Corrupt("LL value out of range")
            q[y * w + x] = v
    return q


# ---- §9 quantization -------------------------------------------------------------
def step(v): return ((2048 + (v & 2047)) << (v >> 11)) >> 11


def dequant(q, s, rho):
    if q == 0:
        return 0
    m = max(64 * abs(q) + rho, 0)
    v = Q_VMAX if m > (Q_VMAX << 14) // s else min((m * s + 8192) >> 14, Q_VMAX)
    return -v if q < 0 else v


# §10.7-§10.8: a band's dequantized values, clamped to the transform bound
def dequant_ll(vals, s, vmax): return [clamp(dequant(v, s, 0), -vmax, vmax) for v in vals]
def dequant_detail(vals, s, rho, vmax): return [clamp(dequant(v, s, rho), -vmax, vmax) for v in vals]


# ---- §10 transform ---------------------------------------------------------------
class Line:
    """Tables of one odd length m: rows {col: weight} of 48P and 48Q, factors."""
    cache = {}

    def __init__(self, m):
        self.m, self.n, self.e = m, (m + 3) // 2, (m - 3) // 2
        m, n, e = self.m, self.n, self.e
        P = [dict() for _ in range(m)]
        top = {0: {0: 48}, 1: {0: 24, 1: 24}, 2: {1: 36, 2: 12}, 3: {1: 9, 2: 33, 3: 6}}
        for i, row in top.items():
            for j, wt in row.items():
                P[i][j] = wt
                P[m - 1 - i][n - 1 - j] = wt
        for i in range(4, m - 4):
            j = i // 2
            if i % 2 == 0:
                P[i][j] = 24; P[i][j + 1] = 24
            else:
                P[i][j] = 6; P[i][j + 1] = 36; P[i][j + 2] = 6
        Q = [dict() for _ in range(m)]
        endc, mid = [-24, 48, -36, 16, -4], [6, -24, 36, -24, 6]
        for i in range(5):
            Q[i][0] = endc[i]
            Q[m - 1 - i][e - 1] = endc[i]
        for k in range(1, e - 1):
            for i in range(5):
                Q[2 * k + i][k] = mid[i]
        self.P, self.Q = P, Q
        self.fp, self.fq = self.ldl(P, n), self.ldl(Q, e)

    @staticmethod
    def ldl(M, N):  # §10.2-10.3
        g = [[0] * N for _ in range(3)]
        for row in M:
            for a, wa in row.items():
                for b, wb in row.items():
                    if 0 <= b - a <= 2:
                        g[b - a][a] += wa * wb
        A = lambda x: (x << 24) // 2304          # floor division
        fmul = lambda a, b: (a * b) >> 24
        fdiv = lambda a, b: (a << 24) // b
        l1, l2, d = [0] * N, [0] * N, [0] * N
        for i in range(N):
            dd = A(g[0][i])
            if i >= 1: dd -= fmul(fmul(l1[i - 1], l1[i - 1]), d[i - 1])
            if i >= 2: dd -= fmul(fmul(l2[i - 2], l2[i - 2]), d[i - 2])
            d[i] = dd
            if i + 1 < N:
                a1 = A(g[1][i])
                if i >= 1: a1 -= fmul(fmul(l2[i - 1], l1[i - 1]), d[i - 1])
                l1[i] = fdiv(a1, dd)
            if i + 2 < N:
                l2[i] = fdiv(A(g[2][i]), dd)
        return (l1, l2)

    @classmethod
    def get(cls, m):
        if m not in cls.cache:
            cls.cache[m] = Line(m)
        return cls.cache[m]

    def synth(self, C, E, vmax):  # §10.5
        out = []
        for i in range(self.m):
            s = 24
            for j, wt in self.P[i].items(): s += wt * C[j]
            for k, wt in self.Q[i].items(): s += wt * E[k]
            out.append(clamp(s // 48, -vmax, vmax))
        return out


def from_ortho(f, v, vmax):  # §10.4, in place
    l1, l2 = f
    N = len(v)
    for j in range(N - 1, -1, -1):
        c1 = l1[j] if j + 1 < N else 0
        c2 = l2[j] if j + 2 < N else 0
        if c1 == 0 and c2 == 0:
            continue
        t = v[j] - ((c1 * v[j + 1] + (c2 * v[j + 2] if j + 2 < N else 0) + (1 << 23)) >> 24)
        v[j] = clamp(t, -vmax, vmax)


def rule_from_ortho(f, v, vmax):  # §10.9: §17.4 (d) (clamps at ±2^36), then every value clamped to ±VMAX
    sig_from_ortho(f, v)
    v[:] = [clamp(x, -vmax, vmax) for x in v]


class CubicLines:  # §10: the lines, factors and coordinate change of filter 1
    @staticmethod
    def line(m):
        return Line.get(ext(m)) if splits(m) else None

    @staticmethod
    def factor(t, which):
        return t.fp if which == 'P' else t.fq

    @staticmethod
    def change(f, v, vmax):  # by name at each call, so that make_crafted.py can leave a clamp out
        from_ortho(f, v, vmax)


class RuleLines:  # §10.9: those of filter 2 and 3, on the open lines of §17.3 (SigLine, below)
    def __init__(self, rule):
        self.rule = rule

    def line(self, m):
        return SigLine.get(self.rule, 0, m) if splits(m, self.rule) else None

    @staticmethod
    def factor(t, which):
        return t.factor(which)

    @staticmethod
    def change(f, v, vmax):  # by name at each call, as CubicLines.change
        rule_from_ortho(f, v, vmax)


def inverse_plane(tp, w, h, L, steps, rho, coords, K, have, vmax, rule=1):  # §10.7, and §10.9 for filter 2, 3
    lines = CubicLines if rule == 1 else RuleLines(rule)
    cw, ch = axis_len(w, L, rule), axis_len(h, L, rule)
    a = dequant_ll(tp['LL'], step(steps['LL']), vmax)
    for l in range(L, K, -1):
        mw, mh = axis_len(w, l - 1, rule), axis_len(h, l - 1, rule)
        nw, ew = coarse_len(mw, rule), detail_len(mw, rule)
        tx, ty = lines.line(mw), lines.line(mh)
        B = {}
        for o in range(3):
            bw, bh = band_size(w, h, l, o, rule)
            if bw == 0:
                B[o] = []
                continue
            if not have[l]:
                B[o] = [0] * (bw * bh)
                continue
            b = dequant_detail(tp[(l, o)], step(steps[(l, o)]), rho, vmax)
            if coords == 1:                           # along y first (columns), then along x (rows)
                fx = lines.factor(tx, 'P' if o == 1 else 'Q') if tx else None
                fy = lines.factor(ty, 'P' if o == 0 else 'Q') if ty else None
                if fy:
                    for x in range(bw):
                        col = b[x::bw]
                        lines.change(fy, col, vmax)
                        b[x::bw] = col
                if fx:
                    for y in range(bh):
                        row = b[y * bw:(y + 1) * bw]
                        lines.change(fx, row, vmax)
                        b[y * bw:(y + 1) * bw] = row
            B[o] = b
        # vertical: [LL; LH] -> lo (mh rows of nw), [HL; HH] -> hi (mh rows of ew); the first mh values
        if ty:
            nh, eh = ty.n, ty.e
            lo = [[0] * nw for _ in range(mh)]
            for j in range(nw):
                col = ty.synth([a[i * nw + j] for i in range(nh)], [B[1][i * nw + j] for i in range(eh)], vmax)
                for i in range(mh): lo[i][j] = col[i]
            hi = [[0] * ew for _ in range(mh)]
            for j in range(ew):
                col = ty.synth([B[0][i * ew + j] for i in range(nh)], [B[2][i * ew + j] for i in range(eh)], vmax)
                for i in range(mh): hi[i][j] = col[i]
        else:
            lo = [a[i * nw:(i + 1) * nw] for i in range(mh)]
            hi = [B[0][i * ew:(i + 1) * ew] for i in range(mh)] if ew else [[] for _ in range(mh)]
        # horizontal: the first mw values per row
        a = []
        for y in range(mh):
            a += tx.synth(lo[y], hi[y], vmax)[:mw] if tx else lo[y]
        cw, ch = mw, mh
    return [(v + 128) >> 8 for v in a], cw, ch


# ---- §17 signals and curves ------------------------------------------------------
# A signal (kind 1) or curve (kind 2) file: the image container with pieces
# in the place of tiles (§17.1), its own HEAD (§17.2), one line per piece and
# channel through the rules of §17.3, the band coder of §7 and §8 (version 2)
# with h = 1 (§17.4), or per-block linear prediction (§17.6).
SIG_MAX = 1 << 50            # §17.4: dequantized values and synthesis outputs within ±2^50
# §17.4: rho applies to the coarse band too, 64|q| + rho is taken as 0 when
# negative, and the residual goes to the clamped sample.  Constants only so
# that make_crafted.py can check that v2_sig_rho.rsw and
# v2_sig_edges_maxerr10.rsw depend on them; decoding always uses these values.
SIG_COARSE_RHO = True
SIG_M_FLOOR = 0
SIG_CLAMP_BEFORE_RESIDUAL = True
SIG_HEAD_MAX = 32 + 2 * 17 + 1 + 4 * 18 + 4 * 65536   # §17.2: the longest HEAD a signal decoder reads
SIG_FB = 20                  # §17.4: fractional bits of the integer factor of Q^T Q (coords = 1)
SIG_OVMAX = 1 << 36          # §17.4: values entering and leaving from_ortho within ±2^36
SIG_ORTHO_MAX_DEPTH = 24     # §17.2: coords = 1 only up to 24-bit samples

# §17.3: per (rule, closed): the smallest length that splits, the wanted
# parity of the fitted length f (1: odd, 0: even), n(f), den, and the
# stencils of den·P (column j) and den·Q (column k) as (first row, weights).
def _stencils(rule, closed, f, n, e):
    if rule == 1 and not closed:                  # open cubic: §10.1, eq. 18 and 25
        ln = Line.get(f)
        P = [[(i, w) for i in range(f) for jj, w in ln.P[i].items() if jj == j] for j in range(n)]
        Q = [[(i, w) for i in range(f) for kk, w in ln.Q[i].items() if kk == k] for k in range(e)]
        return P, Q
    def col(first, ws):
        return [(first + t, w) for t, w in enumerate(ws) if w]
    if rule == 1:                                 # closed cubic
        P = [col(2 * j - 4, [1, 4, 6, 4, 1]) for j in range(n)]
        Q = [col(2 * k - 3, [1, -4, 6, -4, 1]) for k in range(e)]
    elif rule == 2 and closed:                    # closed Chaikin
        P = [col(2 * j - 2, [1, 2, 2, 1]) for j in range(n)]
        Q = [col(2 * k - 2, [1, -2, 2, -1]) for k in range(e)]
    elif rule == 2:                               # open Chaikin
        P = [col(0, [3, 2, 1]) if j == 0 else col(f - 3, [1, 2, 3]) if j == n - 1 else col(2 * j - 1, [1, 2, 2, 1])
             for j in range(n)]
        Q = [col(0, [1, -2, 1]) if k == 0 else col(f - 3, [1, -2, 1]) if k == e - 1 else col(2 * k - 1, [1, -2, 2, -1])
             for k in range(e)]
    elif rule == 3:                               # Faber, open or closed
        P = [col(2 * j - 1, [1, 2, 1]) for j in range(n)]
        Q = [col(2 * k, [1, -2, 1]) for k in range(e)]
    else:                                         # DLG (closed only)
        P = [col(2 * j - 5, [-5, 0, 45, 80, 45, 0, -5]) for j in range(n)]
        Q = [col(2 * k - 4, [-4, 0, 36, -64, 36, 0, -4]) for k in range(e)]
    # rows outside 0..f-1: dropped (open), modulo f (closed)
    fix = (lambda c: [(r % f, w) for r, w in c]) if closed else (lambda c: [(r, w) for r, w in c if 0 <= r < f])
    return [fix(c) for c in P], [fix(c) for c in Q]


RULES = {  # (rule, closed): (min, odd, n(f), den)
    (1, 0): (9, 1, lambda f: (f + 3) // 2, 48),
    (1, 1): (8, 0, lambda f: f // 2, 8),
    (2, 0): (6, 0, lambda f: f // 2, 3),
    (2, 1): (6, 0, lambda f: f // 2, 3),
    (3, 0): (5, 1, lambda f: (f + 1) // 2, 2),
    (3, 1): (6, 0, lambda f: f // 2, 2),
    (4, 1): (8, 0, lambda f: f // 2, 80),
}


class SigLine:
    """One level of a rule on a line of length m (>= the rule's min):
    the fitted length f, n, e, den and the synthesis rows."""
    cache = {}

    def __init__(self, rule, closed, m):
        mn, odd, nf, den = RULES[(rule, closed)]
        self.m, self.den = m, den
        self.f = f = m if m % 2 == odd else m + 1   # §17.3: the other parity repeats its last value
        self.n = n = nf(f)
        self.e = e = f - n
        P, Q = _stencils(rule, closed, f, n, e)
        # rows: {col: weight} of den·P and den·Q (entries on the same row and column add)
        self.P, self.Q = [dict() for _ in range(f)], [dict() for _ in range(f)]
        for j, c in enumerate(P):
            for r, w in c: self.P[r][j] = self.P[r].get(j, 0) + w
        for k, c in enumerate(Q):
            for r, w in c: self.Q[r][k] = self.Q[r].get(k, 0) + w
        self.fac = {}                             # the factors of Q^T Q and P^T P, when a file needs them

    def factor(self, of='Q'):
        """§17.4 (coords = 1): the integer envelope LDL^T of Q^T Q, made once;
        of = 'P': the same of P^T P (an image band's coarse direction, §10.9)."""
        if of not in self.fac:
            M, N = (self.Q, self.e) if of == 'Q' else (self.P, self.n)
            den2 = self.den * self.den
            first = list(range(N))                # (a) smallest column sharing a row with column i
            for row in M:
                for i in row:
                    for j in row:
                        first[i] = min(first[i], j)
            G = [dict() for _ in range(N)]        # (b) G[i][j], first[i] <= j <= i, exact
            for row in M:
                for i, wi in row.items():
                    for j, wj in row.items():
                        if j <= i: G[i][j] = G[i].get(j, 0) + wi * wj
            fmul = lambda a, b: (a * b) >> SIG_FB                 # floor
            L, d = [], [0] * N                    # (c) L[i][j - first[i]] for first[i] <= j < i
            for i in range(N):
                fi = first[i]
                li = [(G[i].get(j, 0) << SIG_FB) // den2 for j in range(fi, i)]   # floor
                for j in range(fi, i):
                    s, fj = li[j - fi], first[j]
                    for k in range(max(fi, fj), j):
                        s -= fmul(fmul(li[k - fi], L[j][k - fj]), d[k])
                    li[j - fi] = (s << SIG_FB) // d[j]          # floor, d[j] >= 1
                dd = (G[i][i] << SIG_FB) // den2
                for k in range(fi, i):
                    dd -= fmul(fmul(li[k - fi], li[k - fi]), d[k])
                d[i] = max(1, dd)
                L.append(li)
            self.fac[of] = (first, L)
        return self.fac[of]

    @classmethod
    def get(cls, rule, closed, m):
        key = (rule, closed, m)
        if key not in cls.cache:
            cls.cache[key] = SigLine(rule, closed, m)
        return cls.cache[key]

    def synth(self, C, E, vmax=SIG_MAX):  # §17.4 (§10.9: VMAX): f values, of which the caller keeps the first m
        out, h = [], self.den // 2
        for i in range(self.f):
            s = h
            for j, w in self.P[i].items(): s += w * C[j]
            for k, w in self.Q[i].items(): s += w * E[k]
            out.append(clamp(s // self.den, -vmax, vmax))   # floor
        return out


def sig_from_ortho(fq, v):  # §17.4 (d), in place: from the last entry to the first
    first, L = fq
    acc = [0] * len(v)
    for i in range(len(v) - 1, -1, -1):
        vi = clamp(clamp(v[i], -SIG_OVMAX, SIG_OVMAX) - ((acc[i] + (1 << (SIG_FB - 1))) >> SIG_FB),
                   -SIG_OVMAX, SIG_OVMAX)
        v[i] = vi
        for k in range(first[i], i):
            acc[k] += L[i][k - first[i]] * vi


def sig_splits(H, m): return m >= RULES[(H['rule'], H['closed'])][0]


def sig_lengths(H, ln):
    """axis[l]: the coarse length after l splits, dlen[l]: the details of level l."""
    axis, dlen = [ln], [0]
    for l in range(1, H['L'] + 1):
        m = axis[-1]
        if sig_splits(H, m):
            sl = SigLine.get(H['rule'], H['closed'], m)
            axis.append(sl.n); dlen.append(sl.e)
        else:
            axis.append(m); dlen.append(0)
    return axis, dlen


def u32(d, o): return struct.unpack('>I', d[o:o + 4])[0]


def parse_signal_head(d):  # §17.2, checks in the order of its table (after checks 1-3 of §3.3 and the revision)
    H = dict(version=d[0], kind=d[26], length=u32(d, 1), npieces=u32(d, 5), C=d[9], depth=d[10], colour=d[11],
             rule=d[12], coords=d[13], T=u32(d, 14), L=d[18], quality=d[19], rho=struct.unpack('b', d[20:21])[0],
             flags=d[21], D=struct.unpack('>i', d[22:26])[0], stream_id=u32(d, 28))
    H['closed'] = (H['flags'] >> 1) & 1
    pred, resid = H['flags'] & 4, H['flags'] & 1
    C, L, ln, np_, T = H['C'], H['L'], H['length'], H['npieces'], H['T']
    if H['colour']: raise Corrupt("colour")                                                  # 1
    if L > 16: raise Corrupt("levels")                                                      # 2
    pos = 32 + (4 if pred else 2 * (L + 1))
    if len(d) < pos + 1: raise Corrupt("HEAD short")                                        # 3
    if pred:
        H['block'], H['steps'] = u32(d, 32), []
    else:
        H['steps'] = [struct.unpack('>H', d[32 + 2 * i:34 + 2 * i])[0] for i in range(L + 1)]  # level 1..L, coarse
    nb = d[pos]; pos += 1
    if nb > 18: raise Corrupt("nbounds")                                                    # 4
    H['bounds'] = [struct.unpack('>i', d[pos + 4 * i:pos + 4 * i + 4])[0] for i in range(nb) if pos + 4 * i + 4 <= len(d)]
    H['nseg'] = 1 if pred else L + 1 + resid
    if ln == 0 or np_ == 0 or np_ > ln: raise Corrupt("length or pieces")                   # 5
    if not 1 <= C <= 64: raise Corrupt("channels")                                          # 6
    if not 8 <= H['depth'] <= 32: raise Corrupt("bit depth")                                # 7
    if not 1 <= H['rule'] <= 4 or (H['rule'] == 4 and not H['closed']):                     # 8
        raise Corrupt("rule %d" % H['rule'], 'EUNSUPPORTED' if H['rule'] > 4 else 'ECORRUPT')
    if H['quality'] > 100: raise Corrupt("quality")                                         # 9
    if H['flags'] & ~7: raise Corrupt("flags")                                              # 10
    if H['coords'] > 1 or (H['coords'] and (pred or H['depth'] > SIG_ORTHO_MAX_DEPTH)):     # 11
        raise Corrupt("coords")
    if pred and (L != 0 or not resid or not 16 <= H['block'] <= 65536 or                    # 12
                 (H['kind'] == 1 and H['block'] > T)):
        raise Corrupt("predictive file")
    if not (0 <= H['D'] <= (1 << 30) - 1 if resid else H['D'] == -1): raise Corrupt("max_error")   # 13
    if H['kind'] == 1:                                                                      # 14
        if T < 16 or np_ != -(-ln // T): raise Corrupt("tile_length or pieces")
    elif T != 0 or np_ > 65536:
        raise Corrupt("tile_length or pieces")
    if nb not in (0, H['nseg']) or any(b < 0 for b in H['bounds']): raise Corrupt("bounds")   # 15
    if any((v >> 11) > 30 for v in H['steps']): raise Corrupt("step code")                  # 16
    npt = np_ - 1 if H['kind'] == 2 else 0
    if len(d) != pos + 4 * nb + 4 * npt: raise Corrupt("HEAD length")                      # 17
    pos += 4 * nb                                                                           # 18: limits (none here)
    starts = [0] + [u32(d, pos + 4 * i) for i in range(npt)] if H['kind'] == 2 else [i * T for i in range(np_)]
    if not (all(a < b for a, b in zip(starts, starts[1:])) and starts[-1] < ln):            # 19
        raise Corrupt("piece table")
    H['pieces'] = [(a, b - a) for a, b in zip(starts, starts[1:] + [ln])]
    return H


def new_piece(H, start, ln):
    axis, dlen = ([ln], [0]) if H['flags'] & 4 else sig_lengths(H, ln)
    return dict(start=start, len=ln, axis=axis, dlen=dlen, segs=0, ll=[], det={}, resid=[], y=None)


def decode_signal_segment(H, pc, s, data):  # §17.1, §17.4: segment s of one piece
    rc, cx = RC(data), Ctx(2)
    C, L = H['C'], H['L']
    if H['flags'] & 4:
        pc['y'] = decode_predictive(H, pc, rc)
    elif s == 0:                                  # the coarse band of every channel
        pc['ll'] = [decode_ll(rc, cx, 6, pc['axis'][L], 1, True) for c in range(C)]
    elif s <= L:                                  # details of level l of every channel
        l = L + 1 - s
        e = pc['dlen'][l]
        for c in range(C):
            if e == 0:
                pc['det'][(c, l)] = []
                continue
            parent = None
            if l < L and pc['dlen'][l + 1]:
                parent = (pc['det'][(c, l + 1)], pc['dlen'][l + 1], 1)
            pc['det'][(c, l)] = decode_band(rc, cx, 0 if c == 0 else 3, e, 1, parent, True)
    else:                                         # the residual of every channel
        pc['resid'] = [decode_band(rc, cx, 8 if c == 0 else 9, pc['len'], 1, None, True) for c in range(C)]
    pc['segs'] = s + 1


def sig_dequant(q, s, rho):  # §17.4
    if q == 0:
        return 0
    m = max(64 * abs(q) + rho, SIG_M_FLOOR)       # as §9.2: rho < -64 gives 0 for |q| = 1
    v = min(SIG_MAX, (m * s + 8192) >> 14)
    return -v if q < 0 else v


def render_piece(H, pc, K):
    """Channel lists of the piece's samples at level K (§17.4, §17.6)."""
    C, L = H['C'], H['L']
    lo, hi = -(1 << (H['depth'] - 1)), (1 << (H['depth'] - 1)) - 1
    n_out = pc['axis'][K]
    if H['flags'] & 4:                            # §17.6: a missing piece renders as zeros
        return pc['y'] if pc['segs'] else [[0] * n_out for _ in range(C)]
    k = pc['segs']
    out = []
    for c in range(C):
        if k == 0:
            out.append([0] * n_out)
            continue
        x = [sig_dequant(q, step(H['steps'][L]), H['rho'] if SIG_COARSE_RHO else 0) for q in pc['ll'][c]]
        for l in range(L, K, -1):
            m = pc['axis'][l - 1]
            if not sig_splits(H, m):
                continue
            sl = SigLine.get(H['rule'], H['closed'], m)
            if L + 1 - l < k:
                E = [sig_dequant(q, step(H['steps'][l - 1]), H['rho']) for q in pc['det'][(c, l)]]
                if H['coords'] == 1:                  # orthonormal details: back to the paper's
                    sig_from_ortho(sl.factor(), E)
            else:
                E = [0] * sl.e
            x = sl.synth(x, E)[:m]
        y = [clamp((v + 128) >> 8, lo, hi) if SIG_CLAMP_BEFORE_RESIDUAL else (v + 128) >> 8 for v in x]
        if K == 0 and H['flags'] & 1 and k == H['nseg']:
            t = 2 * H['D'] + 1
            y = [clamp(v + t * r, lo, hi) for v, r in zip(y, pc['resid'][c])]
        out.append(y)
    return out


def render_signal(H, pieces, K):
    """The samples at level K, one list of channels per sample, pieces in order."""
    if K > 0 and H['flags'] & 4:
        raise Corrupt("level %d of a predictive file" % K, 'EINVAL')
    rows = []
    for pc in pieces:
        ch = render_piece(H, pc, K)
        rows += [list(v) for v in zip(*ch)]
    return rows


def sig_hash(H, rows):  # README.md: two's complement, ceil(depth / 8) bytes little-endian
    nb = (H['depth'] + 7) // 8
    b = bytearray()
    for px in rows:
        for s in px:
            b += (s & ((1 << (8 * nb)) - 1)).to_bytes(nb, 'little')
    return hashlib.sha256(bytes(b)).hexdigest(), len(rows), 1


# §17.6: predictive pieces
def decode_predictive(H, pc, rc):
    C, ln, B = H['C'], pc['len'], H['block']
    t = 2 * H['D'] + 1
    lo, hi = -(1 << (H['depth'] - 1)), (1 << (H['depth'] - 1)) - 1
    s = lambda: [32768, 32768, 0]
    mag = [[[s() for _ in range(35)] for _ in range(41)] for _ in range(2)]
    mant = [[[s() for _ in range(3)] for _ in range(36)] for _ in range(2)]
    sign = [[s() for _ in range(3)] for _ in range(2)]
    cmag = [[s() for _ in range(16)] for _ in range(5)]
    mode_ctx = s()
    qmax = (1 << 34) // t

    def mag_read(un, mn, emax):
        b = 0
        while b < emax and rc.bit(un[b]) == 1:
            b += 1
        if b == 0:
            return 0
        m, r, node = 1, b - 1, 1
        while mn is not None and r > 0 and node < 4:
            x = rc.bit(mn[b][node - 1])
            m, node, r = 2 * m + x, 2 * node + x, r - 1
        while r > 0:
            k = min(r, 16)
            m = (m << k) | rc.bypass(k)
            r -= k
        return m

    def cls(v): return v if v < 4 else v.bit_length() - 1 + 2

    y = [[0] * ln for _ in range(C)]
    sums, last = [0] * C, [0] * C
    for b0 in range(0, ln, B):
        b1 = min(b0 + B, ln)
        for c in range(C):
            g = 0 if c == 0 else 1
            mode = rc.bit(mode_ctx) if c > 0 else 0
            order = rc.bypass(6)
            shift, a = 0, []
            if order > 0:
                shift = rc.bypass(5)
                for j in range(order):
                    m = mag_read(cmag[min(j, 4)], None, 16)
                    a.append(-m if m != 0 and rc.bypass(1) == 1 else m)
            if mode:
                v = lambda i: y[c][i] - y[0][i]
                dlo, dhi = lo - hi, hi - lo
            else:
                v = lambda i: y[c][i]
                dlo, dhi = lo, hi
            for p in range(b0, b1):
                if p < order:
                    pr = v(p - 1) if p > 0 else 0
                else:
                    pr = sum(a[j] * v(p - 1 - j) for j in range(order)) >> shift
                pr = clamp(pr, dlo, dhi)
                m = mag_read(mag[g][cls(sums[c])], mant[g], 35)
                if m > qmax: raise Corrupt("prediction error out of range")
                q = -m if m != 0 and rc.bit(sign[g][last[c]]) == 1 else m
                sums[c] = sums[c] - (sums[c] >> 4) + m
                last[c] = 0 if m == 0 else 2 if q < 0 else 1
                w = clamp(pr + q * t, dlo, dhi)
                y[c][p] = clamp(w + (y[0][p] if mode else 0), lo, hi)
            if rc.overrun:
                raise Corrupt("segment data ran out")
    return y


# ---- §2-§6 container -------------------------------------------------------------
def parse_head(d):  # §3.1-§3.3, checks in the order of the table of §3.3
    if len(d) < 1: raise Corrupt("HEAD empty")
    if d[0] not in (1, 2): raise Corrupt("version %d" % d[0], 'EVERSION')
    fixed = 28 if d[0] == 1 else 32              # version 2: stream_id at 28..31
    if len(d) < fixed + 1: raise Corrupt("HEAD short")
    H = dict(version=d[0], width=struct.unpack('>I', d[1:5])[0], height=struct.unpack('>I', d[5:9])[0], C=d[9],
             depth=d[10], colour=d[11], filter=d[12], coords=d[13], T=struct.unpack('>I', d[14:18])[0], L=d[18],
             quality=d[19], rho=struct.unpack('b', d[20:21])[0], flags=d[21],
             D=struct.unpack('>i', d[22:26])[0])
    revision = 3 if d[0] >= 2 else 0                 # §3.1: the v2 band coder's revision
    if d[27] != revision:
        raise Corrupt("revision %d" % d[27], 'EVERSION' if d[0] >= 2 and d[27] < 3 else 'ECORRUPT')
    if d[0] >= 2 and d[26] in (1, 2):
        return parse_signal_head(d)              # §17.2: a signal or a curve
    if d[26]: raise Corrupt("kind %d" % d[26])      # version 1: reserved; version 2: 0, 1 or 2
    H['stream_id'] = struct.unpack('>I', d[28:32])[0] if d[0] >= 2 else None
    C, L = H['C'], H['L']
    if not 1 <= C <= 4 or L > 16: raise Corrupt("C/L")
    need = fixed + 1 + 2 * C * (3 * L + 1)
    if len(d) < need: raise Corrupt("HEAD short")
    pos, steps = fixed, []
    for p in range(C):
        st = {}
        for l in range(1, L + 1):
            for o in range(3):
                st[(l, o)] = struct.unpack('>H', d[pos:pos + 2])[0]; pos += 2
        st['LL'] = struct.unpack('>H', d[pos:pos + 2])[0]; pos += 2
        steps.append(st)
    nb = d[pos]; pos += 1
    if nb > 18 or len(d) != need + 4 * nb: raise Corrupt("nbounds")
    H['bounds'] = [struct.unpack('>i', d[pos + 4 * i:pos + 4 * i + 4])[0] for i in range(nb)]
    H['steps'] = steps
    H['nseg'] = L + 1 + (H['flags'] & 1)
    ok = (1 <= H['width'] <= 65535 and 1 <= H['height'] <= 65535 and 1 <= H['depth'] <= 16 and
          H['colour'] <= 1 and (H['colour'] == 0 or C >= 3))
    if ok and not (H['filter'] == 1 or H['version'] >= 2 and H['filter'] in (2, 3)):   # version 1: cubic only
        raise Corrupt("filter", 'EUNSUPPORTED')
    ok = (ok and H['coords'] <= 1 and
          16 <= H['T'] <= 65535 and H['quality'] <= 100 and not (H['flags'] & 0xFE) and
          (H['D'] >= 0 if H['flags'] & 1 else H['D'] == -1) and H['D'] <= 65535 and
          nb in (0, H['nseg']) and all(0 <= b <= 65535 for b in H['bounds']) and
          all((v >> 11) <= 30 for st in steps for v in st.values()))
    if not ok: raise Corrupt("HEAD field")
    H['kind'] = 0
    H['tx'] = -(-H['width'] // H['T'])
    H['ty'] = -(-H['height'] // H['T'])
    return H


def tile_rect(H, t):
    tx, ty = t % H['tx'], t // H['tx']
    x0, y0 = tx * H['T'], ty * H['T']
    return x0, y0, min(H['T'], H['width'] - x0), min(H['T'], H['height'] - y0)


def decode_segment(H, tile, s, data):  # §6.3
    if H['kind']:
        return decode_signal_segment(H, tile, s, data)
    rc, cx = RC(data), Ctx(H['version'])
    L, C, v2, rule = H['L'], H['C'], H['version'] >= 2, H['filter']
    w, h = tile['w'], tile['h']
    chroma = lambda p: 1 if H['colour'] == 1 and p in (1, 2) else 0
    if s == 0:
        for p in range(C):
            tile['planes'][p]['LL'] = decode_ll(rc, cx, 6 + chroma(p), axis_len(w, L, rule), axis_len(h, L, rule), v2)
    elif s <= L:
        l = L + 1 - s
        for p in range(C):
            for o in range(3):
                bw, bh = band_size(w, h, l, o, rule)
                if bw == 0:
                    continue
                parent = None
                if l < L:
                    pw, ph = band_size(w, h, l + 1, o, rule)
                    if pw:
                        parent = (tile['planes'][p][(l + 1, o)], pw, ph)
                luma = tile['planes'][0][(l, o)] if v2 and chroma(p) else None
                tile['planes'][p][(l, o)] = decode_band(rc, cx, o + 3 * chroma(p), bw, bh, parent, v2, luma)
    else:
        tile['resid'], tile['pred'] = [], []
        for c in range(C):  # §13.1: version 2 codes a prediction flag first (0, 1, or 2: with bias)
            pred = rc.bypass(1) if v2 else 0
            tile['pred'].append(pred + rc.bypass(1) if pred else 0)
            luma = tile['resid'][0] if v2 and c > 0 else None  # §13.1: channel 0's residual as side
            tile['resid'].append(decode_band(rc, cx, 8 if c == 0 else 9, w, h, None, v2, luma, wide=v2))
    tile['segs'] = s + 1


def parse_meta(d):  # §4: the item of a meta chunk, or None when the chunk is skipped
    if len(d) < 2 or d[1] >= 80 or 2 + d[1] > len(d):
        return None
    z = zlib.decompressobj()
    try:
        item = z.decompress(d[2 + d[1]:], META_MAX + 1)
    except zlib.error:
        return None
    if len(item) > META_MAX or not z.eof:   # too large, or the stream ends early
        return None
    return d[0], d[2:2 + d[1]].decode('latin-1'), item


def stream_digest(tables):  # §6.4: CRC-32 over the tile CRCs of every LEVL table, in file order
    c = 0
    for tab in tables:
        for _, crc in tab:
            c = zlib.crc32(struct.pack('>I', crc), c)
    return c


def read_stream(data):
    """Reads chunks until IEND, the end of the data or the first error.
    Returns (header, tiles, complete, metadata items, error): error is None
    or the Corrupt raised, and the tiles keep the segments decoded before it."""
    meta = []
    try:
        H, tiles, complete = read_chunks(data, meta)
    except Corrupt as e:
        H, tiles = getattr(e, 'state', (None, None))
        return H, tiles, False, meta, e
    return H, tiles, complete, meta, None


def read_chunks(data, meta):
    if data[:8] != SIG: raise Corrupt("signature", 'ESIGNATURE')
    st = [None, None]                # header and tiles, kept when an error is raised
    pos, ci, nlevl, tables = 8, 0, 0, []

    def fail(msg, at, code='ECORRUPT'):
        e = Corrupt(msg, code, ci, pos, at)
        e.state = st
        return e
    try:
        while pos + 8 <= len(data):
            H, tiles = st
            # §2.3-§2.4: checks at the chunk header
            n = struct.unpack('>I', data[pos:pos + 4])[0]
            typ = data[pos + 4:pos + 8]
            hdr_end = pos + 7
            if n > 0x7FFFFFFF or not all(chr(c).isascii() and (chr(c).isalpha() or c == 32) for c in typ):
                raise fail("chunk header", hdr_end)
            critical = 65 <= typ[0] <= 90
            if H is None and typ != b'HEAD': raise fail("HEAD not first", hdr_end)
            # §2.4: at most 512 bytes; a signal or curve HEAD (the kind byte,
            # data offset 26, says so) up to SIG_HEAD_MAX (§17.2)
            if typ == b'HEAD' and (n > SIG_HEAD_MAX or n > 512 and not (
                    len(data) >= pos + 8 + 27 and data[pos + 8] >= 2 and data[pos + 8 + 26] in (1, 2))):
                raise fail("HEAD length", hdr_end)
            if typ == b'IEND' and n != 0: raise fail("IEND length", hdr_end)
            if critical and typ not in (b'HEAD', b'LEVL', b'IEND'):
                raise fail("unknown critical chunk", hdr_end, 'EUNSUPPORTED')
            body = data[pos + 8:pos + 8 + n]
            have_crc = pos + 12 + n <= len(data)
            if typ == b'LEVL':  # §6.1-§6.2, tile segments are used as they arrive
                hl = 5 if H['version'] >= 2 else 1      # index, and from version 2 the stream id
                nt = len(tiles)
                if nlevl >= H['nseg'] or n < hl + 8 * nt: raise fail("LEVL", hdr_end)
                if len(body) >= hl:
                    if body[0] != nlevl: raise fail("LEVL index", pos + 8 + hl - 1)
                    if hl == 5 and struct.unpack('>I', body[1:5])[0] != H['stream_id']:
                        raise fail("LEVL stream id", pos + 12)
                if len(body) >= hl + 8 * nt:
                    tab = [struct.unpack('>II', body[hl + 8 * t:hl + 8 + 8 * t]) for t in range(nt)]
                    # exact sum (Python integers), as the u64 sum of §6.2
                    if hl + 8 * nt + sum(x[0] for x in tab) != n: raise fail("LEVL table", pos + 8 + hl + 8 * nt - 1)
                    off = hl + 8 * nt
                    for t in range(nt):  # complete tile segments of a partial chunk are used (§6.2)
                        ln, crc = tab[t]
                        if off + ln > len(body): break
                        seg = body[off:off + ln]
                        if zlib.crc32(seg) != crc: raise fail("tile CRC", pos + 8 + off + ln - 1, 'ECRC')
                        if not H['kind']:
                            decode_segment(H, tiles[t], nlevl, seg)
                        elif 'failed' not in tiles[t]:
                            # §17.4: a signal's segment that does not decode is an
                            # error of the render: the piece keeps the segments
                            # before it, the stream and the other pieces go on
                            try:
                                decode_segment(H, tiles[t], nlevl, seg)
                            except Corrupt as e:
                                tiles[t]['failed'] = e
                        off += ln
                    if nlevl == len(tables): tables.append(tab)
            if not have_crc:
                break
            crc_end = pos + 11 + n
            if zlib.crc32(typ + body) != struct.unpack('>I', data[pos + 8 + n:pos + 12 + n])[0]:
                if critical: raise fail("chunk CRC", crc_end, 'ECRC')
                pos += 12 + n   # §2.3: a damaged ancillary chunk is dropped
                ci += 1
                continue
            if typ == b'HEAD':
                if H is not None: raise fail("second HEAD", crc_end)
                try:
                    H = parse_head(body)
                except Corrupt as e:
                    raise fail(str(e), crc_end, e.code)
                tiles = []
                if H['kind']:                # §17.1: pieces in the place of tiles
                    tiles = [new_piece(H, a, n) for a, n in H['pieces']]
                for t in range(0 if H['kind'] else H['tx'] * H['ty']):
                    x0, y0, w, h = tile_rect(H, t)
                    tiles.append(dict(x0=x0, y0=y0, w=w, h=h, segs=0, resid=None, planes=[{} for _ in range(H['C'])]))
                st[0], st[1] = H, tiles
            elif typ == b'LEVL':
                nlevl += 1
            elif typ == b'IEND':
                if nlevl != H['nseg']: raise fail("IEND", crc_end)
                if H['version'] >= 2 and stream_digest(tables) != H['stream_id']:   # §6.4
                    raise fail("stream digest", crc_end)
                bad = [t for t in tiles if 'failed' in t] if H['kind'] else []
                if bad:                      # §17.4: reported by the render, at no byte
                    e = Corrupt("piece %d: %s" % (tiles.index(bad[0]), bad[0]['failed']))
                    e.state = st
                    raise e
                return H, tiles, True
            elif typ == b'meta' and n <= META_MAX and len(meta) < META_COUNT:
                item = parse_meta(body)      # §4.2: a broken or oversized item is skipped
                if item is not None:
                    meta.append(item)
            pos += 12 + n                    # other ancillary chunks are skipped
            ci += 1
    except Corrupt as e:
        if not hasattr(e, "state"):      # raised while decoding a segment (§6.2; refdec decodes on arrival)
            e.chunk, e.offset, e.state = ci, pos, st
        raise
    if st[0] is None: raise fail("no HEAD", len(data))
    return st[0], st[1], False


def read_file(data):
    """Returns (header, tiles, complete, metadata items). Raises Corrupt on errors."""
    H, tiles, complete, meta, err = read_stream(data)
    if err is not None:
        raise err
    return H, tiles, complete, meta


# ---- §11-§12 reconstruction ------------------------------------------------------
def render_tile(H, tile, K):
    L, C, k, rule = H['L'], H['C'], tile['segs'], H['filter']
    w, h = tile['w'], tile['h']
    maxv = (1 << H['depth']) - 1
    ow, oh = axis_len(w, K, rule), axis_len(h, K, rule)
    have = {l: (L + 1 - l < k) for l in range(1, L + 1)}
    planes = []
    for p in range(C):
        if k == 0:
            planes.append([0] * (ow * oh))
        else:
            planes.append(inverse_plane(tile['planes'][p], w, h, L, H['steps'][p], H['rho'], H['coords'], K, have,
                                        vmax_of(H), rule)[0])
    mid = (maxv + 1) // 2 if k == 0 else 0
    out = []
    for i in range(ow * oh):  # §11.3
        if H['colour'] == 1:
            Y, Co, Cg = planes[0][i] + mid, planes[1][i], planes[2][i]
            t = Y - (Cg >> 1); G = Cg + t; B = t - (Co >> 1); R = B + Co
            v = [R, G, B] + ([planes[3][i]] if C == 4 else [])
        else:
            v = [planes[c][i] + mid for c in range(C)]
        if k == 0 and C in (2, 4):
            v[C - 1] = maxv  # a tile no segment reached is opaque
        out.append([clamp(s, 0, maxv) for s in v])
    if K == 0 and H['flags'] & 1 and k == H['nseg']:
        for c in range(C):
            add_residual(out, c, tile['resid'][c], tile['pred'][c], ow, oh, H['D'], maxv)
    return out, ow, oh


def grad_region(d, D, t):  # §13.1: JPEG-LS's 9 regions of a gradient
    a = abs(d)
    r = 0 if a <= D else 1 if a < t[0] else 2 if a < t[1] else 3 if a < t[2] else 4
    return -r if d < 0 else r


def add_residual(out, c, r, pred, w, h, D, maxv):  # §13.1, channel c of the tile's samples, in place
    st = 2 * D + 1
    if not pred:
        for i in range(w * h):
            out[i][c] = clamp(out[i][c] + st * r[i], 0, maxv)
        return
    fa = (min(maxv, 4095) + 128) >> 8
    t = (fa + 2 + 3 * D, 4 * fa + 3 + 5 * D, 17 * fa + 4 + 7 * D)
    Cb, Bb, Nb = [0] * 365, [0] * 365, [0] * 365   # bias correction, error sum, count per context
    eb, em = [0] * (w * h), [0] * (w * h)  # |final - base|, |final - MED|
    for y in range(h):
        for x in range(w):
            i = y * w + x
            base = M = P = out[i][c]
            k, sg = 0, 1
            if x or y:
                W = out[i - 1][c] if x else out[i - w][c]
                N = out[i - w][c] if y else W
                NW = out[i - w - 1][c] if x and y else N
                NE = out[i - w + 1][c] if y and x + 1 < w else N
                if pred == 2:
                    k = 81 * grad_region(NE - N, D, t) + 9 * grad_region(N - NW, D, t) + grad_region(NW - W, D, t)
                    if k < 0:
                        k, sg = -k, -1
                hi, lo = max(W, N), min(W, N)
                med = lo if NW >= hi else hi if NW <= lo else W + N - NW
                P = M = clamp(med + (sg * Cb[k] if k else 0), 0, maxv)
                if x and y and eb[i - 1] + eb[i - w] <= em[i - 1] + em[i - w]:
                    P = base
            f = clamp(P + st * r[i], 0, maxv)
            out[i][c], eb[i], em[i] = f, abs(f - base), abs(f - M)
            if k:  # the bias of context k (JPEG-LS C[Q]), counts halved at 64
                Bb[k] += sg * (f - M)
                Nb[k] += 1
                if Nb[k] == 64:
                    Nb[k] = 32
                    Bb[k] = Bb[k] // 2 if Bb[k] >= 0 else -((1 - Bb[k]) // 2)
                if Bb[k] <= -Nb[k]:
                    Bb[k] += Nb[k]
                    if Cb[k] > -32768: Cb[k] -= 1
                    if Bb[k] <= -Nb[k]: Bb[k] = -Nb[k] + 1
                elif Bb[k] > 0:
                    Bb[k] -= Nb[k]
                    if Cb[k] < 32767: Cb[k] += 1
                    if Bb[k] > 0: Bb[k] = 0


def axis_part(full, T, K, a, b, i, rule=1):
    m = min(T, full - i * T)
    n = axis_len(m, K, rule)
    x0 = i * T
    la, lb = max(a - x0, 0), min(b - x0, m)
    lo, hi = la * n // m, -(-lb * n // m)
    if hi <= lo: hi = lo + 1
    if hi > n:
        hi = n
        if lo >= n: lo = n - 1
    return lo, hi


def render(H, tiles, K, region=None):
    x, y, w, h = region if region else (0, 0, H['width'], H['height'])
    ax, bx = x, min(x + w, H['width'])
    ay, by = y, min(y + h, H['height'])
    T = H['T']
    rows = []
    for ty in range(ay // T, (by - 1) // T + 1):
        y0, y1 = axis_part(H['height'], T, K, ay, by, ty, H['filter'])
        band = [[] for _ in range(y1 - y0)]
        for tx in range(ax // T, (bx - 1) // T + 1):
            x0, x1 = axis_part(H['width'], T, K, ax, bx, tx, H['filter'])
            px, ow, oh = render_tile(H, tiles[ty * H['tx'] + tx], K)
            for yy in range(y0, y1):
                band[yy - y0] += px[yy * ow + x0: yy * ow + x1]
        rows += band
    return rows


def sample_hash(H, rows):
    b = bytearray()
    for row in rows:
        for px in row:
            for s in px:
                b += bytes([s & 255, s >> 8]) if H['depth'] > 8 else bytes([s])
    return hashlib.sha256(bytes(b)).hexdigest(), (len(rows[0]) if rows else 0), len(rows)


def decoded_hash(H, tiles, K, reg=None):
    """(sha256, width, height) of the decode at level K, as SHA256SUMS has
    them: an image's rendered samples, or a signal's samples (width = the
    samples per channel, height 1)."""
    if H['kind']:
        if reg is not None: raise Corrupt("region of a signal", 'EINVAL')
        return sig_hash(H, render_signal(H, tiles, K))
    return sample_hash(H, render(H, tiles, K, reg))


def check_line(here, line):
    """One line of SHA256SUMS: True when refdec.py gives the same result."""
    sha, f, lev, region, nb, w, h, c, d = line.split()
    data = open(os.path.join(here, f), 'rb').read()
    if nb != '-':
        data = data[:int(nb)]
    H, tiles, complete, _ = read_file(data)
    reg = tuple(map(int, region.split(','))) if region != '-' else None
    got, gw, gh = decoded_hash(H, tiles, int(lev), reg)
    return got == sha and (gw, gh, H['C'], H['depth']) == (int(w), int(h), int(c), int(d)) and complete == (nb == '-')


def check_error_line(here, line):
    """One line of ERRORS: the same error, at the same chunk and byte, and
    the same image from what was decoded before it."""
    sha, f, code, chunk, off, at, w, h, c, d = line.split()
    H, tiles, complete, _, err = read_stream(open(os.path.join(here, f), 'rb').read())
    if err is None or 'SRSW_' + err.code != code or (err.chunk, err.offset, err.at) != (int(chunk), int(off), int(at)):
        return False
    got, gw, gh = decoded_hash(H, tiles, 0)
    return got == sha and (gw, gh, H['C'], H['depth']) == (int(w), int(h), int(c), int(d))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    args = sys.argv[1:]
    if args and args[0] == '--meta' and len(args) == 2:
        H, tiles, complete, meta = read_file(open(args[1], 'rb').read())
        for kind, name, item in meta:
            print('kind=%d name=%r bytes=%d' % (kind, name, len(item)))
        print('%d item%s' % (len(meta), '' if len(meta) == 1 else 's'))
        return 0
    if args and args[0] == '--samples':
        # --samples [--level K] [--bytes N] FILE: a signal's samples, one line
        # per sample, the channels separated by spaces (pieces in order)
        K, nb, i = 0, None, 1
        while i + 1 < len(args) and args[i] in ('--level', '--bytes'):
            if args[i] == '--level': K = int(args[i + 1])
            else: nb = int(args[i + 1])
            i += 2
        if i + 1 != len(args):
            print('usage: refdec.py --samples [--level K] [--bytes N] FILE.rsw', file=sys.stderr)
            return 2
        data = open(args[i], 'rb').read()
        H, tiles, complete, _, err = read_stream(data if nb is None else data[:nb])
        if H is None or not H['kind']:
            print('refdec: %s' % (err if err else 'not a signal or curve file'), file=sys.stderr)
            return 1
        out = sys.stdout
        for px in render_signal(H, tiles, K):
            out.write(' '.join(map(str, px)) + '\n')
        if err or not complete:
            print('refdec: %s' % ('%s: %s' % (err.code, err) if err else 'truncated'), file=sys.stderr)
            return 5
        return 0
    max_size = None
    if len(args) == 2 and args[0] == '--max-size':
        max_size = int(args[1])
    elif args:
        H, tiles, _, _ = read_file(open(args[0], 'rb').read())
        print(decoded_hash(H, tiles, 0)[0])
        return 0
    passed = failed = skipped = 0
    lines = [('SHA256SUMS', l) for l in open(os.path.join(here, 'SHA256SUMS'))]
    lines += [('ERRORS', l) for l in open(os.path.join(here, 'ERRORS'))]
    for src, line in lines:
        if line.startswith('#') or not line.strip():
            continue
        f = line.split()[1]
        if src == 'SHA256SUMS':
            lev, region, nb = line.split()[2:5]
            name = '%s level=%s region=%s bytes=%s' % (f, lev, region, nb)
        else:
            name = '%s error=%s chunk=%s at=%s' % (f, line.split()[2], line.split()[3], line.split()[5])
        if max_size is not None and os.path.getsize(os.path.join(here, f)) > max_size:
            skipped += 1
            print('skip %s' % name)
            continue
        try:
            ok, why = (check_line if src == 'SHA256SUMS' else check_error_line)(here, line), ''
        except Exception as e:  # a crash on one line must not hide the others
            ok, why = False, ' (%s: %s)' % (type(e).__name__, e)
        passed += ok
        failed += not ok
        print('%-4s %s%s' % ('ok' if ok else 'FAIL', name, why))
        sys.stdout.flush()
    print('refdec: %d passed, %d failed%s' % (passed, failed, ', %d skipped' % skipped if skipped else ''))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
