#!/usr/bin/env python3
"""tests/bench/signal_report.py - the signals and curves benchmark (issue 16),
run by signal.sh.  Runs every codec itself (subprocess for rswenc/rswdec,
flac, wavpack, xz; pysz, zfpy and shapely in process), measures sizes and the
actual errors of every decode, and writes one Markdown section.

    signal_report.py --rswenc P --rswdec P --corpus DIR --work DIR --md OUT
                     [--svg OUT] [--svg-rel NAME] [--d "1 4 16"]
                     [--curve-d "1 2 4 8 16"] [--rule-d 4] [--rule-curve-d 2]

Missing optional peers (flac, wavpack, pysz, zfpy, shapely, xz) give '–'
cells and a note; numpy is required (signal.sh installs it).
"""
import argparse
import glob
import math
import os
import shutil
import subprocess
import sys
import time
import wave

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bdrate  # noqa: E402  (tests/bench/bdrate.py)

NOTES = []
FAILS = []


def note(s):
    NOTES.append(s)
    print("[signal] note: " + s, file=sys.stderr)


def fail(s):
    FAILS.append(s)
    print("[signal] FAILED: " + s, file=sys.stderr)


def log(s):
    print("[signal %s] %s" % (time.strftime("%H:%M:%S"), s), file=sys.stderr)


def run(cmd, **kw):
    """Runs cmd; returns (rc, stderr text)."""
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)
    return p.returncode, p.stderr.decode(errors="replace") + p.stdout.decode(errors="replace")[:0]


def opt_import(name):
    try:
        return __import__(name)
    except Exception as e:  # noqa: BLE001 - any import failure means "peer missing"
        note("python module %s unavailable (%s): its columns are '–'" % (name, e.__class__.__name__))
        return None


# ---------------------------------------------------------------------------
# readers

def read_wav(path):
    """-> (int64 array [n, C], sample width in bytes)"""
    with wave.open(path, "rb") as w:
        C, sw, n = w.getnchannels(), w.getsampwidth(), w.getnframes()
        raw = w.readframes(n)
    if sw == 1:
        a = np.frombuffer(raw, np.uint8).astype(np.int64) - 128
    elif sw == 2:
        a = np.frombuffer(raw, "<i2").astype(np.int64)
    elif sw == 3:
        b = np.frombuffer(raw, np.uint8).reshape(-1, 3).astype(np.int64)
        a = b[:, 0] | b[:, 1] << 8 | b[:, 2] << 16
        a = np.where(a >= 1 << 23, a - (1 << 24), a)
    else:
        a = np.frombuffer(raw, "<i4").astype(np.int64)
    return a.reshape(-1, C), sw


def read_csv(path):
    """-> (header names, rows of cells) without # comment lines"""
    names, rows = None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\r\n")
            if not line or (names is None and line.startswith("#")):
                continue
            cells = line.split(",")
            if names is None:
                names = [c.strip() for c in cells]
            else:
                rows.append([c.strip() for c in cells])
    return names or [], rows


def numeric_columns(path):
    """-> list of (name, decimals, int64 grid values) for the numeric columns"""
    names, rows = read_csv(path)
    out = []
    for j, nm in enumerate(names):
        cells = [r[j] if j < len(r) else "" for r in rows]
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            continue
        if not cells:
            continue
        dec = max((len(c.split(".", 1)[1]) if "." in c else 0) for c in cells)
        g = np.array([round(v * 10 ** dec) for v in vals], dtype=np.int64)
        out.append((nm, dec, g))
    return out


def curve_contours(path):
    """-> (decimals, list of float arrays [n, 2] per contour, in input units)"""
    names, rows = read_csv(path)
    ix, iy = names.index("x"), names.index("y")
    ic = names.index("contour") if "contour" in names else None
    dec = max((len(r[k].split(".", 1)[1]) if "." in r[k] else 0) for r in rows for k in (ix, iy))
    conts, cur, last = [], [], None
    for r in rows:
        c = r[ic] if ic is not None else "0"
        if last is not None and c != last:
            conts.append(cur)
            cur = []
        last = c
        cur.append((float(r[ix]), float(r[iy])))
    if cur:
        conts.append(cur)
    return dec, [np.array(c, dtype=np.float64) for c in conts]


# ---------------------------------------------------------------------------
# geometry

def dist_to_polygon(pts, poly):
    """max over pts of the distance to the closed polyline poly (both [n, 2])"""
    A = poly
    B = np.roll(poly, -1, axis=0)
    AB = B - A
    L2 = np.maximum((AB ** 2).sum(axis=1), 1e-300)
    worst = 0.0
    for s in range(0, len(pts), 512):
        P = pts[s:s + 512]
        AP = P[:, None, :] - A[None, :, :]
        t = np.clip((AP * AB[None, :, :]).sum(axis=2) / L2[None, :], 0.0, 1.0)
        Q = A[None, :, :] + t[:, :, None] * AB[None, :, :]
        d = np.sqrt(((P[:, None, :] - Q) ** 2).sum(axis=2)).min(axis=1)
        worst = max(worst, float(d.max()))
    return worst


def curve_distance(orig, dec):
    """max distance of the original points to the decoded polygon of their contour"""
    if len(orig) != len(dec):
        return float("nan")
    return max(dist_to_polygon(o, d) for o, d in zip(orig, dec))


# ---------------------------------------------------------------------------
class Bench:
    def __init__(self, a):
        self.a = a
        self.work = a.work
        os.makedirs(self.work, exist_ok=True)
        self.have = {t: shutil.which(t) is not None for t in ("flac", "wavpack", "xz")}
        for t, h in self.have.items():
            if not h:
                note("%s not installed: its columns are '–'" % t)
        self.sz = opt_import("pysz")
        self.zfpy = opt_import("zfpy")
        self.shapely = opt_import("shapely")
        self.k = 0

    def tmp(self, ext):
        self.k += 1
        return os.path.join(self.work, "t%05d.%s" % (self.k, ext))

    # rsw ------------------------------------------------------------------
    def rsw_enc(self, src, args, tag):
        out = self.tmp("rsw")
        rc, err = run([self.a.rswenc, src, "-o", out] + args)
        if rc != 0 or not os.path.exists(out):
            fail("rswenc %s %s: exit %d: %s" % (tag, " ".join(args), rc, err.strip()[:300]))
            return None
        return out

    def rsw_dec(self, rsw, ext, tag, extra=()):
        out = self.tmp(ext)
        rc, err = run([self.a.rswdec, rsw, "-o", out] + list(extra))
        if rc != 0 or not os.path.exists(out):
            fail("rswdec %s: exit %d: %s" % (tag, rc, err.strip()[:300]))
            return None
        return out

    def rsw_info_bound(self, rsw):
        p = subprocess.run([self.a.rswdec, "--info", rsw], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        for line in p.stdout.decode(errors="replace").splitlines():
            if line.startswith("max error:"):
                return line.split(":")[1].split()[0]
        return "?"

    # SZ3 / ZFP on one 1-D integer array (grid units) ------------------------
    def sz3(self, g, D):
        """best valid SZ3 stream over dtype x predictor: (bytes, maxerr, variant) or None"""
        if self.sz is None:
            return None
        best, bestbad = None, None
        algs = [("interp+lorenzo", "INTERP_LORENZO"), ("lorenzo+reg", "LORENZO_REG"), ("interp", "INTERP")]
        for dt in (np.int32, np.float64):
            x = g.astype(dt)
            for an, ae in algs:
                try:
                    cfg = self.sz.szConfig(x.shape)
                    cfg.errorBoundMode = self.sz.szErrorBoundMode.ABS
                    cfg.absErrorBound = float(D)
                    cfg.cmprAlgo = getattr(self.sz.szAlgorithm, ae)
                    comp, _ = self.sz.sz.compress(x, cfg)
                    comp = np.array(comp, dtype=np.uint8)
                    dec, _ = self.sz.sz.decompress(comp, dt, x.shape)
                    err = float(np.max(np.abs(dec.astype(np.float64) - g.astype(np.float64)))) if len(g) else 0.0
                except Exception as e:  # noqa: BLE001
                    fail("SZ3 %s %s D=%s: %s" % (np.dtype(dt).name, an, D, e))
                    continue
                r = (len(comp), err, "%s %s" % (np.dtype(dt).name, an))
                if err <= D + 1e-9:
                    if best is None or r[0] < best[0]:
                        best = r
                elif bestbad is None or r[0] < bestbad[0]:
                    bestbad = r
        return best or bestbad

    def zfp(self, g, D):
        if self.zfpy is None:
            return None
        x = g.astype(np.float64)
        try:
            comp = self.zfpy.compress_numpy(x, tolerance=float(D))
            dec = self.zfpy.decompress_numpy(comp)
            err = float(np.max(np.abs(dec.reshape(-1) - x))) if len(g) else 0.0
        except Exception as e:  # noqa: BLE001
            fail("ZFP D=%s: %s" % (D, e))
            return None
        return (len(comp), err, "float64 fixed-accuracy")


# ---------------------------------------------------------------------------
def fmt_b(x):
    return "–" if x is None else str(x)


def bps(nbytes, n):
    return "–" if nbytes is None else "%.3f" % (nbytes * 8.0 / n)


def verdict(ok):
    return "PASS" if ok else "**MISS**"


def lossless_audio(B, wavs):
    log("lossless audio: %d WAV" % len(wavs))
    out = ["### Lossless audio (bits per sample)\n",
           "Bits per sample = file bytes x 8 / (frames x channels). FLAC `-8` as Debian's `flac` "
           "writes it (with its default 8 KiB PADDING block and SEEKTABLE, as the issue measured), "
           "and `-8 --no-padding --no-seektable` (the coded audio alone) beside it; WavPack `-hhx`. "
           "rsw `--lossless`; 'round trip' = `rswdec` output compared with `cmp` to the input WAV "
           "(and, if the bytes differ, sample by sample). Target: rsw <= FLAC -8.\n",
           "| file | samples | rsw --lossless | round trip | FLAC -8 | FLAC -8 no pad | WavPack -hhx | target rsw <= FLAC -8 | rsw <= FLAC no pad |",
           "|---|---|---|---|---|---|---|---|---|"]
    for w in wavs:
        name = os.path.basename(w)
        a, _ = read_wav(w)
        n = a.size
        r = B.rsw_enc(w, ["--lossless"], name)
        rb, rt = None, "–"
        if r:
            rb = os.path.getsize(r)
            d = B.rsw_dec(r, "wav", name)
            if d:
                with open(w, "rb") as f1, open(d, "rb") as f2:
                    same = f1.read() == f2.read()
                if same:
                    rt = "bit-exact (same bytes)"
                else:
                    b2, _ = read_wav(d)
                    rt = "samples equal, bytes differ" if b2.shape == a.shape and (b2 == a).all() else "**NOT EXACT**"
                    if rt.startswith("**"):
                        fail("rsw --lossless round trip of %s is not exact" % name)
        fb = fnb = wb = None
        if B.have["flac"]:
            f = B.tmp("flac")
            if run(["flac", "-8", "-s", "-f", "-o", f, w])[0] == 0:
                fb = os.path.getsize(f)
            else:
                fail("flac -8 %s" % name)
            f = B.tmp("flac")
            if run(["flac", "-8", "--no-padding", "--no-seektable", "-s", "-f", "-o", f, w])[0] == 0:
                fnb = os.path.getsize(f)
        if B.have["wavpack"]:
            f = B.tmp("wv")
            if run(["wavpack", "-q", "-y", "-hhx", w, "-o", f])[0] == 0:
                wb = os.path.getsize(f)
            else:
                fail("wavpack -hhx %s" % name)
        t1 = "–" if rb is None or fb is None else verdict(rb <= fb)
        t2 = "–" if rb is None or fnb is None else verdict(rb <= fnb)
        out.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s |" % (
            name, n, bps(rb, n), rt, bps(fb, n), bps(fnb, n), bps(wb, n), t1, t2))
    out.append("")
    return out


def signal_inputs(B, corpus):
    """-> list of dicts: name, path (as is), numpath (numbers only or None), kind, cols [(name, dec, grid)]"""
    items = []
    for w in sorted(glob.glob(os.path.join(corpus, "*.wav"))):
        a, _ = read_wav(w)
        items.append({"name": os.path.basename(w), "path": w, "numpath": None, "kind": "wav",
                      "cols": [("ch%d" % c, 0, a[:, c]) for c in range(a.shape[1])]})
    for c in sorted(glob.glob(os.path.join(corpus, "*.csv"))):
        cols = numeric_columns(c)
        if not cols:
            note("%s: no numeric column" % c)
            continue
        names, rows = read_csv(c)
        keep = [names.index(nm) for nm, _, _ in cols]
        num = os.path.join(B.work, "num_" + os.path.basename(c))
        with open(num, "w") as f:
            f.write(",".join(names[j] for j in keep) + "\n")
            for r in rows:
                f.write(",".join(r[j] for j in keep) + "\n")
        items.append({"name": os.path.basename(c), "path": c, "numpath": num, "kind": "csv", "cols": cols})
    return items


def grid_of(item, path):
    """decoded file -> list of grid arrays, one per numeric column"""
    if item["kind"] == "wav":
        a, _ = read_wav(path)
        return [a[:, c] for c in range(a.shape[1])]
    cols = numeric_columns(path)
    byname = {nm: (dec, g) for nm, dec, g in cols}
    res = []
    for nm, dec, _ in item["cols"]:
        if nm not in byname:
            return None
        d2, g = byname[nm]
        res.append(g * 10 ** (dec - d2) if d2 <= dec else np.round(g / 10 ** (d2 - dec)).astype(np.int64))
    return res


def rsw_bounded(B, item, src, D, tag):
    """-> (bytes, max error in grid units, stored bound) or None"""
    dec = min(d for _, d, _ in item["cols"])
    arg = "%d" % D if dec == 0 else "%.*f" % (dec, D / 10.0 ** dec)
    r = B.rsw_enc(src, ["--max-error", arg], tag)
    if not r:
        return None
    d = B.rsw_dec(r, "wav" if item["kind"] == "wav" else "csv", tag)
    if not d:
        return (os.path.getsize(r), None, B.rsw_info_bound(r), arg)
    g = grid_of(item, d)
    if g is None or any(len(x) != len(c[2]) for x, c in zip(g, item["cols"])):
        fail("rsw %s D=%s: decoded columns do not match" % (tag, D))
        return (os.path.getsize(r), None, B.rsw_info_bound(r), arg)
    err = max(float(np.max(np.abs(x - c[2]))) for x, c in zip(g, item["cols"]))
    return (os.path.getsize(r), err, B.rsw_info_bound(r), arg)


def bounded_signals(B, items, Ds):
    log("error-bounded signals: %d inputs x D = %s" % (len(items), " ".join(map(str, Ds))))
    out = ["### Error-bounded signals (bytes; measured max error in units of the last decimal)\n",
           "D in units of the last decimal of each column (WAV: sample values; co2: 0.1 ppm; "
           "sunspots: 0.1; El Nino SST: 0.01 C), passed to `rswenc --max-error` in the file's own "
           "units (the argument is shown). rsw 'as is' codes the whole CSV (its date column and comments "
           "travel verbatim in the layout metadata); 'numbers' codes a CSV of only the numeric "
           "column(s), the same values SZ3 and ZFP get. SZ3 (pysz, ABS mode, bound D on the integer "
           "grid values): the smallest stream over int32/float64 input and the interp+lorenzo / "
           "lorenzo+reg / interp predictors that keeps the bound (variant shown); ZFP (zfpy, "
           "fixed-accuracy, tolerance D, float64). Multi-column CSVs: one stream per column, bytes "
           "added. 'err' = max |decoded - original| over all values, measured on the decode; a value "
           "above D is flagged **OVER**. Target: rsw (numbers) <= SZ3.\n",
           "| input | values | D | rsw arg | rsw as is | err | rsw numbers | err | SZ3 | err | SZ3 variant | ZFP | err | target rsw <= SZ3 |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def e(x, D):
        if x is None:
            return "–"
        s = ("%d" % x) if float(x).is_integer() else ("%.3g" % x)
        return s + (" **OVER**" if x > D + 1e-9 else "")

    for it in items:
        nval = sum(len(c[2]) for c in it["cols"])
        for D in Ds:
            ra = rsw_bounded(B, it, it["path"], D, it["name"])
            rn = rsw_bounded(B, it, it["numpath"], D, it["name"] + " (numbers)") if it["numpath"] else ra
            szr = [B.sz3(c[2], D) for c in it["cols"]]
            zr = [B.zfp(c[2], D) for c in it["cols"]]
            sz = None if any(x is None for x in szr) else (sum(x[0] for x in szr), max(x[1] for x in szr),
                                                            "; ".join(sorted(set(x[2] for x in szr))))
            zf = None if any(x is None for x in zr) else (sum(x[0] for x in zr), max(x[1] for x in zr))
            if ra and ra[2] not in ("?", str(D)):
                note("%s D=%d: rswenc stored bound %s grid units" % (it["name"], D, ra[2]))
            tgt = "–"
            if rn and sz:
                tgt = verdict(rn[0] <= sz[0] and rn[1] is not None and rn[1] <= D)
            out.append("| %s | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                it["name"], nval, D, ra[3] if ra else "–",
                fmt_b(ra and ra[0]), e(ra and ra[1], D), fmt_b(rn and rn[0]), e(rn and rn[1], D),
                fmt_b(sz and sz[0]), e(sz and sz[1], D), sz[2] if sz else "–",
                fmt_b(zf and zf[0]), e(zf and zf[1], D), tgt))
    out.append("")
    return out


# ---------------------------------------------------------------------------
def dp_stream(B, dec, conts, D):
    """Douglas-Peucker with shapely; kept vertices on the CSV grid as int32 deltas; -> (xz, xz raw, vertices, dist)"""
    if B.shapely is None:
        return None
    from shapely.geometry import LineString
    s = 10 ** dec
    words, polys, nv = [len(conts)], [], 0
    for c in conts:
        ring = np.vstack([c, c[:1]])
        simp = np.asarray(LineString(ring).simplify(D, preserve_topology=False).coords)[:-1]
        if len(simp) < 3:  # degenerate: keep the 3 points farthest apart along the ring
            simp = c[[0, len(c) // 3, 2 * len(c) // 3]]
        g = np.round(simp * s).astype(np.int64)
        polys.append(g / s)
        nv += len(g)
        words.append(len(g))
        words += [int(g[0, 0]), int(g[0, 1])]
        dd = np.diff(g, axis=0)
        words += [int(v) for v in dd.reshape(-1)]
    raw = np.array(words, dtype="<i4").tobytes()
    dist = max(dist_to_polygon(c, p) for c, p in zip(conts, polys))
    xb = xr = None
    if B.have["xz"]:
        p = subprocess.run(["xz", "-9e", "-c"], input=raw, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        xb = len(p.stdout) if p.returncode == 0 else None
        p = subprocess.run(["xz", "-9e", "--format=raw", "-c"], input=raw, stdout=subprocess.PIPE,
                           stderr=subprocess.DEVNULL)
        xr = len(p.stdout) if p.returncode == 0 else None
    return xb, xr, nv, dist


def rsw_curve_round(B, path, args, tag):
    """-> (file bytes, decoded contours or None) of rswenc ARGS and rswdec to CSV; None if the encode failed"""
    r = B.rsw_enc(path, args, tag)
    if not r:
        return None
    o = B.rsw_dec(r, "csv", tag)
    return os.path.getsize(r), (curve_contours(o)[1] if o else None)


def rsw_curve(B, path, dec, conts, d, extra, tag):
    """-> (bytes, distance, max coordinate error) for rswenc --max-error d --curve [extra]"""
    rt = rsw_curve_round(B, path, ["--max-error", "%.*f" % (dec, d), "--curve"] + extra, tag)
    if not rt or rt[1] is None:
        return rt and (rt[0], None, None)
    n, dc = rt
    if len(dc) != len(conts) or any(len(a) != len(b) for a, b in zip(dc, conts)):
        fail("%s: decoded contours differ in shape" % tag)
        return (n, None, None)
    cerr = max(float(np.max(np.abs(a - b))) for a, b in zip(dc, conts))
    return (n, curve_distance(conts, dc), cerr)


def strip_comments(B, path):
    """the CSV without its '#' lines: the vertices alone, as Douglas-Peucker + xz stores them"""
    o = B.tmp("csv")
    with open(path) as f, open(o, "w") as g:
        g.writelines(l for l in f if not l.startswith("#"))
    return o


def rsw_within(B, path, dec, conts, D, tag):
    """-> (bytes, distance, points) for rswenc --max-distance D --curve --closed"""
    rt = rsw_curve_round(B, path, ["--max-distance", "%.*f" % (dec, D), "--curve", "--closed"], tag)
    if not rt or rt[1] is None:
        return rt and (rt[0], None, None)
    n, dc = rt
    if len(dc) != len(conts):
        fail("%s: --max-distance: decoded contour count differs" % tag)
        return (n, None, None)
    return (n, max(dist_to_polygon(c, p) for c, p in zip(conts, dc)), sum(len(c) for c in dc))


def curves(B, files, Ds, grid=False):
    log("curves: %d files x D = %s%s" % (len(files), " ".join(map(str, Ds)), " grid steps" if grid else ""))
    if grid:
        out = ["### Curves at D = %s steps of the CSV grid\n" % ", ".join(map(str, Ds)),
               "The same measurement with D counted in steps of the files' last decimal (0.001 unit), "
               "the other reading of \"1..16 grid units\": nearly lossless; columns as above (D here in "
               "grid steps, 'd' and the distances in the curve's units).\n"]
        out += curve_rows(B, files, Ds, grid)
        return out
    out = ["### Curves (bytes at a maximum distance D)\n",
           "D in the curve's own units (font units for the DejaVu glyphs, pixels for the horse); "
           "the CSVs give 3 decimals, so the integer grid both codecs store is 0.001 unit and D is "
           "1000 D grid steps. 'dist' = the largest distance from an original point to the decoded "
           "closed polyline of its contour (numpy, point-to-segment). rsw `--max-error D --curve "
           "--closed` bounds each coordinate by D, so a point may move up to D sqrt 2: 'rsw @ equal "
           "dist' is the largest `--max-error d <= D` (bisection, 8 steps) whose measured dist <= D, "
           "and it is what the target compares. Douglas-Peucker: shapely "
           "`LineString(ring).simplify(D, preserve_topology=False)` per contour, kept vertices "
           "(original points, exact on the grid) written as int32 (contour count; per contour the "
           "vertex count, the first point, then x/y deltas) and compressed with `xz -9e` "
           "(.xz container) — `xz -9e --format=raw` (no container) beside it. 'coord err' = rsw's "
           "largest |decoded - original| coordinate (the bound it certifies). A dist above D is "
           "flagged **OVER**. `--max-distance D` (libsrsw 2.3) lets the file hold fewer points: each contour "
           "keeps the points Douglas-Peucker keeps at a tolerance t <= D, coded with a coordinate bound the "
           "encoder picks, the smallest file whose decoded polyline the encoder measured within D of every "
           "original point; 'points' = how many the file holds. It is given the CSV as is (its '#' comment "
           "line travels in the layout metadata) and without the comment lines ('no comments': the vertices "
           "alone, what Douglas-Peucker + xz stores). Target: the smaller rsw of 'rsw @ equal dist' and "
           "'--max-distance, no comments' smaller than Douglas-Peucker + xz at every D.\n"]
    return out + curve_rows(B, files, Ds, grid)


def curve_rows(B, files, Ds, grid):
    out = [
           "| curve | points | D | rsw --max-error D | coord err | dist | rsw @ equal dist: d | bytes | dist "
           "| rsw --max-distance D: points | bytes | dist | no comments: bytes | dist "
           "| DP vertices | DP + xz | DP + raw xz | dist | target rsw < DP + xz |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def dd(x, D):
        if x is None or (isinstance(x, float) and math.isnan(x)):
            return "–"
        return ("%.3f" if D >= 0.5 else "%.4f") % x + (" **OVER**" if x > D + 1e-9 else "")

    for f in files:
        name = os.path.basename(f)
        dec, conts = curve_contours(f)
        npts = sum(len(c) for c in conts)
        for Dg in Ds:
            D = Dg / 10.0 ** dec if grid else Dg
            r0 = rsw_curve(B, f, dec, conts, D, ["--closed"], name)
            best = None
            if r0 and r0[1] is not None and r0[1] <= D + 1e-9:
                best = (D, r0)
            elif r0 and r0[1] is not None:
                lo, hi = 0.0, float(D)
                for _ in range(8):
                    mid = round((lo + hi) / 2, dec)
                    if mid <= lo or mid >= hi:
                        break
                    r = rsw_curve(B, f, dec, conts, mid, ["--closed"], name)
                    if r and r[1] is not None and r[1] <= D + 1e-9:
                        lo, best = mid, (mid, r)
                    else:
                        hi = mid
            if best is None and r0 and r0[1] is not None:  # nothing on the grid between 0 and D: lossless
                r = rsw_curve(B, f, dec, conts, 0, ["--closed"], name)
                if r and r[1] is not None and r[1] <= D + 1e-9:
                    best = (0, r)
            w = rsw_within(B, f, dec, conts, D, name)
            wn = rsw_within(B, strip_comments(B, f), dec, conts, D, name + " (no comments)")
            dp = dp_stream(B, dec, conts, D)
            sizes = [best[1][0]] if best else []
            if wn and wn[1] is not None and wn[1] <= D + 1e-9:
                sizes.append(wn[0])
            tgt = "–"
            if sizes and dp and dp[0] is not None:
                tgt = verdict(min(sizes) < dp[0])
            out.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                name, npts, Dg, fmt_b(r0 and r0[0]), dd(r0 and r0[2], D), dd(r0 and r0[1], D),
                ("%g" % best[0]) if best else "–", fmt_b(best and best[1][0]), dd(best and best[1][1], D),
                fmt_b(w and w[2]), fmt_b(w and w[0]), dd(w and w[1], D), fmt_b(wn and wn[0]), dd(wn and wn[1], D),
                fmt_b(dp and dp[2]), fmt_b(dp and dp[0]), fmt_b(dp and dp[1]), dd(dp and dp[3], D), tgt))
    out.append("")
    return out


# ---------------------------------------------------------------------------
def rules(B, items, cfiles, Dsig, Dcur):
    log("rule table")
    rl = ["cubic", "chaikin", "faber"]
    out = ["### Bits per value for each rule\n",
           "Signals: bits per value (rsw file bytes x 8 / values; CSVs as their numeric columns only, "
           "as in the 'numbers' column above) with `--filter R`, open (the closed rules need `--curve`); lossless and at "
           "`--max-error` D = %s units of the last decimal. Curves: bits per point (x and y) with "
           "`--curve` (open, the outline cut at its first point) and `--curve --closed`; lossless and "
           "at D = %s units. The smallest of each row is in bold; 'FAIL' = rswenc refused "
           "or failed (see notes).\n" % (Dsig, Dcur)]
    out.append("| input | mode | " + " | ".join("%s open" % r for r in rl) + " | " +
               " | ".join("%s closed" % r for r in rl + ["dlg"]) + " |")
    out.append("|---|---|" + "---|" * 7)

    def row(name, mode, vals, n):
        cells = [("–" if v is None else ("FAIL" if v < 0 else "%.3f" % (v * 8.0 / n))) for v in vals]
        good = [v for v in vals if v is not None and v >= 0]
        if good:
            m = min(good)
            cells = ["**%s**" % c if v == m else c for c, v in zip(cells, vals)]
        out.append("| %s | %s | %s |" % (name, mode, " | ".join(cells)))

    def size(src, args, tag):
        r = B.rsw_enc(src, args, tag)
        return os.path.getsize(r) if r else -1

    for it in items:
        n = sum(len(c[2]) for c in it["cols"])
        dec = min(d for _, d, _ in it["cols"])
        arg = "%d" % Dsig if dec == 0 else "%.*f" % (dec, Dsig / 10.0 ** dec)
        for mode, a in (("lossless", ["--lossless"]), ("D=%s" % Dsig, ["--max-error", arg])):
            vals = [size(it["numpath"] or it["path"], a + ["--filter", r], it["name"]) for r in rl] + [None] * 4
            row(it["name"], mode, vals, n)
    for f in cfiles:
        name = os.path.basename(f)
        dec, conts = curve_contours(f)
        n = sum(len(c) for c in conts)
        for mode, a in (("lossless", ["--lossless"]), ("D=%s" % Dcur, ["--max-error", "%.*f" % (dec, Dcur)])):
            vals = [size(f, a + ["--curve", "--filter", r], name) for r in rl]
            vals += [size(f, a + ["--curve", "--closed", "--filter", r], name) for r in rl + ["dlg"]]
            row(name, mode, vals, n)
    out.append("")
    return out


def coords_table(B, items, cfiles, qs=(20, 35, 50, 65, 80)):
    """Lossy files in the paper's and in orthonormal coordinates: BD-rate per
    input and rule (PSNR over the peak-to-peak range of the values)."""
    log("coordinates table")
    rl, crl = ["cubic", "chaikin", "faber"], ["cubic", "chaikin", "faber", "dlg"]
    out = ["### Lossy files: orthonormal against the paper's coordinates\n",
           "`rswenc -q Q --filter R --coords paper|ortho` for Q = %s; rate = bits per value, PSNR over the "
           "peak-to-peak range of the input's values (CSVs as their numeric columns; curves `--curve --closed`, "
           "x and y), both measured on `rswdec`'s output. Each cell is the BD-rate of `--coords ortho` against "
           "`--coords paper` (negative: orthonormal coordinates need fewer bits for the same PSNR), the "
           "reason `--coords auto` codes lossy files in orthonormal coordinates. '–' = rule not run.\n"
           % ", ".join(str(q) for q in qs)]
    out.append("| input | " + " | ".join(crl) + " |")
    out.append("|---|" + "---|" * len(crl))

    def values(path, kind):
        if kind == "wav":
            return read_wav(path)[0].astype(np.float64).ravel()
        cols = numeric_columns(path)
        if kind == "curve":
            cols = [c for c in cols if c[0] in ("x", "y")]
        return np.concatenate([c[2].astype(np.float64) for c in cols])

    def curve_of(src, kind, args, ref, tag):
        pts = []
        for q in qs:
            r = B.rsw_enc(src, ["-q", str(q)] + args, tag)
            d = r and B.rsw_dec(r, "wav" if kind == "wav" else "csv", tag)
            if not d:
                return None
            got = values(d, kind)
            if got.shape != ref.shape:
                fail("%s %s: decoded %d values, not %d" % (tag, " ".join(args), got.size, ref.size))
                return None
            mse = float(np.mean((got - ref) ** 2))
            pp = float(ref.max() - ref.min()) or 1.0
            pts.append((os.path.getsize(r) * 8.0 / ref.size, 10 * math.log10(pp * pp / max(mse, 1e-12))))
        return pts

    rows = [(it["name"], it["numpath"] or it["path"], it["kind"], rl, []) for it in items]
    rows += [(os.path.basename(f), f, "curve", crl, ["--curve", "--closed"]) for f in cfiles]
    for name, src, kind, rules_, extra in rows:
        ref = values(src, kind)
        cells = []
        for r in crl:
            if r not in rules_:
                cells.append("–")
                continue
            a = extra + ["--filter", r]
            pa = curve_of(src, kind, a + ["--coords", "paper"], ref, name)
            po = curve_of(src, kind, a + ["--coords", "ortho"], ref, name)
            bd = bdrate.bd_rate(pa, po) if pa and po else None
            cells.append("FAIL" if bd is None else "%+.1f %%" % bd)
        out.append("| %s | %s |" % (name, " | ".join(cells)))
    out.append("")
    return out


# ---------------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rswenc", required=True)
    ap.add_argument("--rswdec", required=True)
    ap.add_argument("--corpus", required=True, help="directory holding signal/ and curve/")
    ap.add_argument("--work", required=True)
    ap.add_argument("--md", required=True)
    ap.add_argument("--svg")
    ap.add_argument("--svg-rel", default=None, help="the SVG's name as the Markdown links it")
    ap.add_argument("--d", default="1 4 16")
    ap.add_argument("--curve-d", default="1 2 4 8 16")
    ap.add_argument("--curve-d-grid", default="1 4 16", help="extra curve table, D in CSV grid steps ('' = none)")
    ap.add_argument("--rule-d", type=int, default=4)
    ap.add_argument("--rule-curve-d", type=int, default=2)
    ap.add_argument("--header", default="")
    a = ap.parse_args()
    t0 = time.time()
    B = Bench(a)
    sdir, cdir = os.path.join(a.corpus, "signal"), os.path.join(a.corpus, "curve")
    wavs = sorted(glob.glob(os.path.join(sdir, "*.wav")))
    cfiles = sorted(glob.glob(os.path.join(cdir, "*.csv")))
    out = ["## Signals and curves (issue 16)\n"]
    if a.header:
        out.append(a.header + "\n")
    body = []
    if wavs:
        body += lossless_audio(B, wavs)
    else:
        note("no WAV in %s: no lossless audio table" % sdir)
    items = signal_inputs(B, sdir) if os.path.isdir(sdir) else []
    Ds = [int(x) for x in a.d.split()]
    if items:
        body += bounded_signals(B, items, Ds)
    else:
        note("no signal in %s" % sdir)
    if cfiles:
        body += curves(B, cfiles, [int(x) if float(x).is_integer() else float(x) for x in a.curve_d.split()])
        if a.curve_d_grid.split():
            body += curves(B, cfiles, [int(x) for x in a.curve_d_grid.split()], grid=True)
    else:
        note("no curve in %s" % cdir)
    if items or cfiles:
        body += rules(B, items, cfiles, a.rule_d, a.rule_curve_d)
        body += coords_table(B, items, cfiles)
    if a.svg and cfiles:
        f = next((c for c in cfiles if "glyph_g" in c), cfiles[0])
        r = B.rsw_enc(f, ["--lossless", "--curve", "--closed", "--method", "pyramid"], "svg")
        ok = False
        if r:
            rc, err = run([a.rswdec, r, "--svg", a.svg, "-o", B.tmp("csv")])
            ok = rc == 0 and os.path.exists(a.svg)
            if not ok:
                fail("rswdec --svg: exit %d: %s" % (rc, err[:200]))
        if ok:
            body += ["### Levels of a curve\n",
                     "`rswenc %s --lossless --curve --closed --method pyramid` then `rswdec --svg`: every level's control "
                     "polygon, coarse (light) to full (dark): [%s](%s)\n" % (
                         os.path.basename(f), a.svg_rel or os.path.basename(a.svg), a.svg_rel or os.path.basename(a.svg)),
                     "![levels of %s](%s)\n" % (os.path.basename(f), a.svg_rel or os.path.basename(a.svg))]
    out += body
    out.append("Signal section: %.0f s. " % (time.time() - t0) +
               "Tools: %s." % "; ".join(tool_versions(B)) + "\n")
    if NOTES or FAILS:
        out.append("Notes and failures of this section:\n")
        out += ["- " + s for s in NOTES] + ["- FAILED: " + s for s in FAILS]
        out.append("")
    with open(a.md, "w") as f:
        f.write("\n".join(out).rstrip("\n") + "\n")
    log("wrote %s (%d failure(s))" % (a.md, len(FAILS)))
    return 0


def tool_versions(B):
    v = []
    for cmd in (["flac", "--version"], ["wavpack", "--version"], ["xz", "--version"]):
        if shutil.which(cmd[0]):
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            line = p.stdout.decode(errors="replace").strip().splitlines()
            v.append(line[0] if line else cmd[0])
    try:
        from importlib.metadata import version
        for m in ("numpy", "pysz", "zfpy", "shapely"):
            try:
                v.append("%s %s" % (m, version(m)))
            except Exception:  # noqa: BLE001
                pass
    except ImportError:
        pass
    return v


if __name__ == "__main__":
    sys.exit(main())
