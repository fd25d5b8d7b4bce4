#!/usr/bin/env python3
"""Bjontegaard delta rate (BD-rate), pure Python (no numpy).

The classic VCEG-M33 method: for each codec, fit log10(rate) as a cubic
polynomial of PSNR by least squares, integrate both fits over the PSNR
interval where the two curves overlap, and turn the mean log-rate difference
into a percentage: negative = the test codec needs fewer bits than the anchor
for the same PSNR.  With long sweeps, each fit uses only the points inside
the overlap plus the nearest one on each side (trim()).

    bdrate.py ANCHOR.txt TEST.txt     files of "rate psnr" lines
    bdrate.py --selftest
"""
import math
import sys


def _solve(a, b):
    """Gaussian elimination with partial pivoting; a is n x n, b length n."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[piv][col]) < 1e-300:
            raise ValueError("singular system")
        m[col], m[piv] = m[piv], m[col]
        for r in range(col + 1, n):
            f = m[r][col] / m[col][col]
            for c in range(col, n + 1):
                m[r][c] -= f * m[col][c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))
        x[r] = s / m[r][r]
    return x


def polyfit(xs, ys, deg):
    """Least-squares polynomial coefficients c[0] + c[1] x + ... (normal
    equations; callers should centre and scale x)."""
    n = deg + 1
    ata = [[sum(x ** (i + j) for x in xs) for j in range(n)] for i in range(n)]
    aty = [sum((x ** i) * y for x, y in zip(xs, ys)) for i in range(n)]
    return _solve(ata, aty)


def _integral(c, lo, hi):
    return sum(ci * (hi ** (i + 1) - lo ** (i + 1)) / (i + 1) for i, ci in enumerate(c))


def clean_curve(rates, psnrs, rmin=0.0, rmax=float("inf")):
    """Drops non-finite / non-positive points and rates outside [rmin, rmax]."""
    pts = []
    for r, p in zip(rates, psnrs):
        if r is None or p is None:
            continue
        if not (r > 0 and math.isfinite(r) and math.isfinite(p)):
            continue
        if r < rmin or r > rmax:
            continue
        pts.append((r, p))
    pts.sort()
    return pts


def _fit(pts):
    lr = [math.log10(r) for r, _ in pts]
    ps = [p for _, p in pts]
    mu = sum(ps) / len(ps)
    sd = math.sqrt(sum((p - mu) ** 2 for p in ps) / len(ps)) or 1.0
    ts = [(p - mu) / sd for p in ps]
    deg = min(3, len(set(ps)) - 1)
    return polyfit(ts, lr, deg), mu, sd


def trim(pts, lo, hi, key):
    """The points whose key lies in [lo, hi] plus the nearest one on each
    side (widened to at least 4 points): far-away sweep points (say a
    near-lossless setting at 9 bpp) would otherwise bend the cubic inside
    the interval that is integrated."""
    pts = sorted(pts, key=key)
    idx = [i for i, q in enumerate(pts) if lo <= key(q) <= hi]
    if not idx:
        return pts
    a, b = max(idx[0] - 1, 0), min(idx[-1] + 1, len(pts) - 1)
    while b - a + 1 < 4 and (a > 0 or b < len(pts) - 1):
        if a > 0:
            a -= 1
        if b - a + 1 < 4 and b < len(pts) - 1:
            b += 1
    return pts[a:b + 1]


def bd_rate(anchor, test, trim_fit=True):
    """anchor, test: lists of (rate, psnr).  Returns the BD-rate in percent,
    or None when a curve has fewer than 4 points or the curves do not
    overlap in PSNR.  trim_fit: fit each curve only on the points in the
    overlap plus one neighbour each side (see trim)."""
    if len(anchor) < 4 or len(test) < 4:
        return None
    lo = max(min(p for _, p in anchor), min(p for _, p in test))
    hi = min(max(p for _, p in anchor), max(p for _, p in test))
    if hi <= lo:
        return None
    avg = []
    for pts in (anchor, test):
        if trim_fit:
            pts = trim(pts, lo, hi, key=lambda q: q[1])
        c, mu, sd = _fit(pts)
        a, b = (lo - mu) / sd, (hi - mu) / sd
        avg.append(_integral(c, a, b) * sd / (hi - lo))
    return (10 ** (avg[1] - avg[0]) - 1) * 100.0


def bd_psnr(anchor, test):
    """BD-PSNR in dB (fit PSNR as cubic in log rate), or None."""
    if len(anchor) < 4 or len(test) < 4:
        return None
    la = [(math.log10(r), p) for r, p in anchor]
    lt = [(math.log10(r), p) for r, p in test]
    lo = max(min(x for x, _ in la), min(x for x, _ in lt))
    hi = min(max(x for x, _ in la), max(x for x, _ in lt))
    if hi <= lo:
        return None
    avg = []
    for pts in (la, lt):
        pts = trim(pts, lo, hi, key=lambda q: q[0])
        xs = [x for x, _ in pts]
        mu = sum(xs) / len(xs)
        sd = math.sqrt(sum((x - mu) ** 2 for x in xs) / len(xs)) or 1.0
        c = polyfit([(x - mu) / sd for x in xs], [p for _, p in pts], min(3, len(set(xs)) - 1))
        avg.append(_integral(c, (lo - mu) / sd, (hi - mu) / sd) * sd / (hi - lo))
    return avg[1] - avg[0]


def _read(path):
    pts = []
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) >= 2 and not w[0].startswith("#"):
                pts.append((float(w[0]), float(w[1])))
    return clean_curve([r for r, _ in pts], [p for _, p in pts])


def _selftest():
    # VCEG-style example curves
    a = [(0.2, 30.0), (0.4, 33.0), (0.8, 36.2), (1.6, 39.5), (3.2, 43.0)]
    # same PSNR at 20 % fewer bits -> exactly -20 %
    t = [(r * 0.8, p) for r, p in a]
    v = bd_rate(a, t)
    assert abs(v + 20.0) < 1e-6, v
    t2 = [(r, p + 1.0) for r, p in a]
    d = bd_psnr(a, t2)
    assert abs(d - 1.0) < 1e-9, d
    assert bd_rate(a, a) == 0.0 or abs(bd_rate(a, a)) < 1e-9
    assert bd_rate(a, [(r, p + 100) for r, p in a]) is None  # no overlap
    # shifted curve: more PSNR at the same rate means negative BD-rate
    assert bd_rate(a, t2) < 0
    print("bdrate selftest: 5 passed, 0 failed")


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--selftest":
        _selftest()
    elif len(sys.argv) == 3:
        r = bd_rate(_read(sys.argv[1]), _read(sys.argv[2]))
        print("BD-rate: n/a (curves do not overlap or too few points)" if r is None else "BD-rate: %+.2f %%" % r)
    else:
        print(__doc__)
        sys.exit(2)
