#!/usr/bin/env python3
"""Turns the benchmark's TSV results into tests/bench/RESULTS.md and gnuplot
scripts for the rate-distortion plots (pure Python, no numpy).

    report.py RESULTS_DIR RESULTS.md PLOT_DIR FAILURES NOTES PLOT_OUT_DIR
"""
import math
import os
import sys

sys.dont_write_bytecode = True  # keep tests/bench free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bdrate  # noqa: E402

CLASSES = ["photo", "gray", "texture", "text", "depth"]
CODEC_ORDER = ["rsw", "opj", "ojph", "jpeg", "webp", "jxl", "avif", "jls", "png"]
NAMES = {
    "rsw": "rsw", "opj": "OpenJPEG", "ojph": "OpenJPH (HTJ2K)",
    "jpeg": "libjpeg-turbo", "webp": "WebP", "jxl": "JPEG XL e7",
    "avif": "AVIF (aom s6)", "jls": "JPEG-LS (CharLS)", "png": "PNG (optipng -o2)",
}
RATES = [0.25, 0.5, 1.0, 2.0]
COLOURS = {"rsw": "#000000", "opj": "#009e73", "ojph": "#56b4e9", "jpeg": "#e69f00",
           "webp": "#d55e00", "jxl": "#cc79a7", "avif": "#0072b2"}


def fnum(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v


def read_tsv(path):
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line:
                rows.append(line.split("\t"))
    return rows


def order(codecs):
    return sorted(codecs, key=lambda c: (CODEC_ORDER.index(c) if c in CODEC_ORDER else 99, c))


def fmt(v, spec="%.2f", na="–"):
    if v is None:
        return na
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return spec % v


def median(xs):
    xs = sorted(x for x in xs if x is not None)
    if not xs:
        return None
    n = len(xs)
    return xs[n // 2] if n % 2 else (xs[n // 2 - 1] + xs[n // 2]) / 2


def mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


# ---------------------------------------------------------------------------
# rate-distortion
# ---------------------------------------------------------------------------
def load_rd(path):
    """{class: {image: {codec: [(param, bpp, psnr, psnr_y, ssim, maxerr, psnr_611)]}}}
    (psnr_611 is None on lines from before run.sh's RD_FMT m2)"""
    data = {}
    bad = 0
    for r in read_tsv(path):
        if len(r) < 5 or r[4] != "ok" or len(r) < 11:
            bad += 1
            continue
        cls, img, codec, param = r[0], r[1], r[2], r[3]
        bpp, psnr, psy, ssim, mx = fnum(r[6]), fnum(r[7]), fnum(r[8]), fnum(r[9]), fnum(r[10])
        p611 = fnum(r[13]) if len(r) > 13 else None
        data.setdefault(cls, {}).setdefault(img, {}).setdefault(codec, []).append(
            (param, bpp, psnr, psy, ssim, mx, p611))
    return data, bad


def pareto(pts):
    """(rate, q) points -> increasing-rate, strictly increasing-q frontier."""
    out = []
    for r, q in sorted(pts):
        if q is None or not math.isfinite(q):
            continue
        if not out or q > out[-1][1]:
            out.append((r, q))
    return out


def interp(pts, rate):
    """Linear interpolation of q at rate in log(rate) on the frontier."""
    f = pareto(pts)
    if len(f) < 2 or rate < f[0][0] or rate > f[-1][0]:
        return None
    for (r0, q0), (r1, q1) in zip(f, f[1:]):
        if r0 <= rate <= r1:
            if r1 == r0:
                return q1
            t = (math.log(rate) - math.log(r0)) / (math.log(r1) - math.log(r0))
            return q0 + t * (q1 - q0)
    return None


def fixed_rate_table(data, classes, col, spec):
    """Class means of metric column col (3 PSNR-Y, 4 SSIM) at RATES over
    the images that every codec of the class covers at that rate."""
    out = ["| class | codec | " + " | ".join("%.2g bpp" % r for r in RATES) + " |",
           "|---|---|" + "---|" * len(RATES)]
    for cls in classes:
        imgs = data[cls]
        codecs = order({c for im in imgs.values() for c in im})
        val = {}  # (img, codec, rate) -> value
        common = []
        for r in RATES:
            keep = []
            for name, im in imgs.items():
                ok = True
                for c in codecs:
                    v = interp([(p[1], p[col]) for p in im[c]], r) if c in im else None
                    if v is None:
                        ok = False
                        break
                    val[(name, c, r)] = v
                if ok:
                    keep.append(name)
            common.append(keep)
        out.append("| %s | *images* | %s |" % (cls, " | ".join("%d/%d" % (len(k), len(imgs)) for k in common)))
        for c in codecs:
            cells = []
            for r, keep in zip(RATES, common):
                cells.append(fmt(mean([val[(n, c, r)] for n in keep]), spec) if keep else "–")
            out.append("| %s | %s | %s |" % (cls, NAMES.get(c, c), " | ".join(cells)))
    out.append("")
    return out


def rd_section(data, out, plot_dir, plot_out):
    lines = []
    classes = [c for c in CLASSES if c in data] + sorted(c for c in data if c not in CLASSES)
    # --- BD-rate table
    lines.append("### BD-rate vs OpenJPEG (9/7 irreversible)\n")
    lines.append("Per image: Bjontegaard delta rate (cubic fit of log-rate vs PSNR, "
                 "integrated over the overlapping PSNR interval, each fit on the points inside "
                 "that interval plus one on each side); the table gives the mean and the median "
                 "over the class's images (n = images with an overlapping interval, when not "
                 "all). A single odd image (photo/color, a synthetic chart) can dominate a mean: "
                 "see the per-image table. "
                 "Negative = fewer bits than OpenJPEG for the same quality. "
                 "PSNR-YCbCr 6:1:1 = (6 PSNR-Y + PSNR-Cb + PSNR-Cr) / 8, the video-coding weighting, "
                 "on BT.601 full-range YCbCr of the RGB samples (Cb and Cr PSNR capped at "
                 "6 x bit depth + 12 = 60 dB, so that an RGB image of gray content decoded with no "
                 "chroma error at all stays finite); for gray (one-channel) images it is PSNR-Y, so "
                 "on an all-gray class that column equals the PSNR-Y one.\n")
    lines.append("| class | codec | images | BD-rate PSNR mean (median) | BD-rate PSNR-Y mean (median) "
                 "| BD-rate PSNR-YCbCr 6:1:1 mean (median) | BD-PSNR-Y dB mean |")
    lines.append("|---|---|---|---|---|---|---|")
    summary = {}
    per_image = ["<details><summary>BD-rate vs OpenJPEG per image (PSNR-Y)</summary>\n",
                 "| class | image | " + " | ".join(NAMES.get(c, c) for c in CODEC_ORDER[:7] if c != "opj") + " |",
                 "|---|---|" + "---|" * 6]
    pimg = {}
    for cls in classes:
        imgs = data[cls]
        codecs = order({c for im in imgs.values() for c in im})
        for c in codecs:
            if c == "opj":
                continue
            bds, bdy, bd6, bdp = [], [], [], []
            for iname, im in imgs.items():
                if c not in im or "opj" not in im:
                    continue
                anc = im["opj"]
                tst = im[c]
                a = bdrate.clean_curve([p[1] for p in anc], [p[2] for p in anc])
                t = bdrate.clean_curve([p[1] for p in tst], [p[2] for p in tst])
                ay = bdrate.clean_curve([p[1] for p in anc], [p[3] for p in anc])
                ty = bdrate.clean_curve([p[1] for p in tst], [p[3] for p in tst])
                a6 = bdrate.clean_curve([p[1] for p in anc], [p[6] for p in anc])
                t6 = bdrate.clean_curve([p[1] for p in tst], [p[6] for p in tst])
                v = bdrate.bd_rate(a, t)
                vy = bdrate.bd_rate(ay, ty)
                v6 = bdrate.bd_rate(a6, t6)
                vp = bdrate.bd_psnr(ay, ty)
                if v is not None:
                    bds.append(v)
                if vy is not None:
                    bdy.append(vy)
                if v6 is not None:
                    bd6.append(v6)
                pimg[(cls, iname, c)] = vy
                if vp is not None:
                    bdp.append(vp)
            summary[(cls, c)] = (mean(bds), mean(bdy), mean(bd6))
            lines.append("| %s | %s | %d | %s | %s | %s | %s |" % (
                cls, NAMES.get(c, c), len(imgs),
                fmt(mean(bds), "%+.1f %%") + " (%s)" % fmt(median(bds), "%+.1f") +
                (" n=%d" % len(bds) if len(bds) != len(imgs) else ""),
                fmt(mean(bdy), "%+.1f %%") + " (%s)" % fmt(median(bdy), "%+.1f") +
                (" n=%d" % len(bdy) if len(bdy) != len(imgs) else ""),
                fmt(mean(bd6), "%+.1f %%") + " (%s)" % fmt(median(bd6), "%+.1f") +
                (" n=%d" % len(bd6) if len(bd6) != len(imgs) else ""),
                fmt(mean(bdp), "%+.2f")))
        for name in sorted(imgs):
            per_image.append("| %s | %s | %s |" % (cls, name, " | ".join(
                fmt(pimg.get((cls, name, c)), "%+.1f %%") for c in CODEC_ORDER[:7] if c != "opj")))
    lines.append("")
    per_image.append("\n</details>\n")
    lines += per_image

    # --- PSNR-Y at fixed rates and the JPEG/WebP check
    lines.append("### PSNR-Y (dB) at fixed rates\n")
    lines.append("Per image, PSNR-Y interpolated (linear in log bpp on the Pareto frontier of the "
                 "sweep) at each rate, then the class mean over the images that every codec's sweep "
                 "reaches at that rate (row 'images'; a very compressible image may not use that "
                 "many bits even at a codec's highest setting, and a codec's lowest setting may "
                 "still be above the rate), so every column compares the codecs on the same "
                 "images.\n")
    lines += fixed_rate_table(data, classes, 3, "%.2f")

    lines.append("### Check: rsw better than libjpeg-turbo and WebP at every rate 0.25..2 bpp\n")
    lines.append("PSNR-Y margin of rsw over each peer (dB, class mean over the images where all three "
                 "cover the rate) at 0.25, 0.5, 1, 2 bpp; 'images' counts images where rsw wins at "
                 "every covered rate against both.\n")
    lines.append("| class | rsw − JPEG | rsw − WebP | images won | verdict |")
    lines.append("|---|---|---|---|---|")
    for cls in classes:
        imgs = data[cls]
        if not any("rsw" in im for im in imgs.values()):
            lines.append("| %s | – | – | – | rsw not measured |" % cls)
            continue
        peers = [p for p in ("jpeg", "webp") if any(p in im for im in imgs.values())]
        if not peers:
            lines.append("| %s | – | – | – | no JPEG/WebP (not applicable to this class) |" % cls)
            continue
        margins = {p: [] for p in peers}
        won = 0
        counted = 0
        ok_all = True
        for r in RATES:
            per = {p: [] for p in peers}
            for im in imgs.values():
                if "rsw" not in im or any(p not in im for p in peers):
                    continue
                q = interp([(x[1], x[3]) for x in im["rsw"]], r)
                qs = {p: interp([(x[1], x[3]) for x in im[p]], r) for p in peers}
                if q is None or any(v is None for v in qs.values()):
                    continue
                for p in peers:
                    per[p].append(q - qs[p])
            for p in peers:
                m = mean(per[p])
                margins[p].append(m)
                if m is None or m <= 0:
                    ok_all = False
        for im in imgs.values():
            if "rsw" not in im or any(p not in im for p in peers):
                continue
            counted += 1
            w = True
            for r in RATES:
                q = interp([(x[1], x[3]) for x in im["rsw"]], r)
                for p in peers:
                    v = interp([(x[1], x[3]) for x in im[p]], r)
                    if q is not None and v is not None and q <= v:
                        w = False
            won += w
        cells = []
        for p in ("jpeg", "webp"):
            if p in margins:
                cells.append(" / ".join(fmt(m, "%+.2f") for m in margins[p]))
            else:
                cells.append("–")
        verdict = "PASS" if ok_all and all(m is not None for p in peers for m in margins[p]) else "FAIL"
        if any(m is None for p in peers for m in margins[p]) and ok_all:
            verdict = "incomplete (rate not covered)"
        lines.append("| %s | %s | %s | %d/%d | %s |" % (cls, cells[0], cells[1], won, counted, verdict))
    lines.append("")

    # --- SSIM at fixed rates
    lines.append("### SSIM (luma, Gaussian 11x11) at fixed rates\n")
    lines.append("Same interpolation and image sets as the PSNR-Y table.\n")
    lines += fixed_rate_table(data, classes, 4, "%.4f")

    # --- per-parameter means (appendix) and plots
    appendix = ["<details><summary>Sweep points: class means per codec parameter</summary>\n",
                "| class | codec | param | bpp | PSNR | PSNR-Y | SSIM | images |",
                "|---|---|---|---|---|---|---|---|"]
    os.makedirs(plot_dir, exist_ok=True)
    for cls in classes:
        imgs = data[cls]
        curves = {}
        for c in order({c for im in imgs.values() for c in im}):
            byp = {}
            for im in imgs.values():
                for p in im.get(c, []):
                    byp.setdefault(p[0], []).append(p)
            pts = []
            for param, ps in byp.items():
                if len(ps) != sum(1 for im in imgs.values() if c in im):
                    continue  # a failed point: mean would be biased
                bpp = mean([p[1] for p in ps])
                fin = [p for p in ps if p[2] is not None and math.isfinite(p[2]) and math.isfinite(p[3])]
                if len(fin) != len(ps):
                    psnr = psy = float("inf")
                else:
                    psnr = mean([p[2] for p in ps])
                    psy = mean([p[3] for p in ps])
                ssim = mean([p[4] for p in ps])
                pts.append((bpp, psnr, psy, ssim, param, len(ps)))
            pts.sort()
            curves[c] = pts
            for bpp, psnr, psy, ssim, param, n in pts:
                appendix.append("| %s | %s | %s | %.4f | %s | %s | %.4f | %d |" % (
                    cls, c, param, bpp, fmt(psnr), fmt(psy), ssim, n))
        # gnuplot
        gp = ["set terminal pngcairo size 960,640 enhanced font 'DejaVu Sans,10'",
              "set output '%s'" % os.path.join(plot_out, "rd_%s.png" % cls),
              "set title 'rsw benchmark: %s (%d images, class mean per parameter)'" % (cls, len(imgs)),
              "set xlabel 'bits per pixel'", "set ylabel 'PSNR-Y (dB)'",
              "set logscale x", "set xrange [0.05:4.5]", "set grid", "set key bottom right",
              "set datafile separator whitespace"]
        plots = []
        for c, pts in curves.items():
            fn = os.path.join(plot_dir, "rd_%s_%s.dat" % (cls, c))
            with open(fn, "w") as f:
                for bpp, psnr, psy, ssim, param, n in pts:
                    if math.isfinite(psy) and 0.02 <= bpp <= 4.5:
                        f.write("%.5f %.4f\n" % (bpp, psy))
            lw = 3 if c == "rsw" else 1.5
            col = COLOURS.get(c, "#777777")
            plots.append("'%s' using 1:2 with linespoints lw %s lc rgb '%s' pt 7 ps 0.6 title '%s'" % (
                fn, lw, col, NAMES.get(c, c)))
        if plots:
            gp.append("plot " + ", \\\n     ".join(plots))
            with open(os.path.join(plot_dir, "rd_%s.gp" % cls), "w") as f:
                f.write("\n".join(gp) + "\n")
    appendix.append("\n</details>\n")
    return lines, appendix, summary


# ---------------------------------------------------------------------------
# lossless
# ---------------------------------------------------------------------------
LL_PEERS = [("opj", "ll", "OpenJPEG 5/3"), ("jxl", "ll", "JPEG XL e7")]  # lossless-only peers in the main table
LL_NAMES = {"rsw": "rsw", "jls": "JPEG-LS", "opj": "OpenJPEG 5/3", "jxl": "JPEG XL", "png": "PNG",
            "ojph": "OpenJPH", "webp": "WebP"}


def ll_bound(codec, param):
    """The max error a lossless / near-lossless job promises: D of eD / nD, 0 otherwise."""
    if codec in ("rsw", "jls") and param[1:].isdigit():
        return int(param[1:])
    return 0


def ll_section(path, skipped_path=None):
    rows = read_tsv(path)
    per = {}  # (class, codec, param) -> {image: (bytes, pixels, maxerr)}
    failed = {}  # (class, codec, param) -> [image, ...] (FAIL_enc / _dec / _metrics)
    nimg = {}
    for r in rows:
        if len(r) < 5:
            continue
        cls, img, codec, param, st = r[0], r[1], r[2], r[3], r[4]
        nimg.setdefault(cls, set()).add(img)
        if st != "ok" or len(r) < 13:
            failed.setdefault((cls, codec, param), []).append(img)
            continue
        me = fnum(r[10])
        per.setdefault((cls, codec, param), {})[img] = (int(r[5]), int(r[11]) * int(r[12]),
                                                        int(me) if me is not None else None)
    skipped = {}  # (class, codec) -> [(image, reason)]
    for r in read_tsv(skipped_path) if skipped_path else []:
        if len(r) >= 4:
            skipped.setdefault((r[0], r[2]), []).append((r[1], r[3]))

    def total(cls, codec, param, imgs=None):
        """(bpp, max error, images) over the class, or over imgs only"""
        d = per.get((cls, codec, param), {})
        ks = [k for k in d if imgs is None or k in imgs]
        if not ks:
            return None
        by = sum(d[k][0] for k in ks)
        px = sum(d[k][1] for k in ks)
        mes = [d[k][2] for k in ks]
        return 8.0 * by / px, (None if None in mes else max(mes)), len(ks)

    def cell(cls, codec, param):
        t = total(cls, codec, param)
        if t is None:
            return "–"
        s = "%.3f (max %s)" % (t[0], "?" if t[1] is None else t[1])
        n = len(nimg.get(cls, ()))
        if t[2] != n:
            s += " %d/%d" % (t[2], n)
        return s

    def held(cls, codec, param):
        """None (no result), True or the largest error when it exceeds the bound"""
        d = per.get((cls, codec, param), {})
        if not d:
            return None
        mes = [v[2] for v in d.values()]
        if None in mes:
            return "?"
        m = max(mes)
        return True if m <= ll_bound(codec, param) else m

    classes = [c for c in CLASSES if c in nimg]
    peers = [(c, p, n) for c, p, n in LL_PEERS if any((cls, c, p) in per for cls in classes)]
    lines = ["## Lossless and near-lossless (issues 4, 18)\n",
             "Original images (alpha and 16 bits kept). bpp = 8 x total bytes / total pixels of the "
             "class; 'max' is the largest absolute sample error measured after decoding. rsw uses "
             "`--max-error D`, JPEG-LS NEAR=D (CharLS, no colour transform). OpenJPEG 5/3 is "
             "`opj_compress` without `-I` (reversible 5/3 wavelet, reversible colour transform on RGB, "
             "6 resolutions, .j2k) decoded by `opj_decompress`; JPEG XL is `cjxl -d 0 -e 7` decoded by "
             "`djxl` (issue 18); both have no near-lossless mode, so their cells are empty for D > 0. "
             "Every round trip is measured: 'bound held' says whether rsw's max error is <= D, 'peers "
             "exact' whether JPEG-LS kept NEAR=D and the lossless peers (this table's and the D = 0 "
             "table's below) decoded with max error 0. A cell marked k/N covers only k of the N "
             "images (the codec cannot code the others, e.g. WebP has no 16-bit, the OpenJPH tools "
             "no alpha).\n"]
    # coverage of this run, from ll_skipped.tsv and the failed jobs
    cov = []
    for codec, param, name in [("rsw", "e0", "rsw"), ("jls", "n0", "JPEG-LS")] + [(c, p, n) for c, p, n in peers] + \
            [("png", "o2", "PNG"), ("ojph", "ll", "OpenJPH"), ("webp", "ll", "WebP")]:
        if not any((cls, codec, param) in per or (cls, codec, param) in failed for cls in classes):
            continue
        miss = []
        for cls in classes:
            for img, why in skipped.get((cls, codec), []):
                miss.append("%s/%s (%s)" % (cls, img, why))
            for img in failed.get((cls, codec, param), []):
                miss.append("%s/%s (failed, see Notes and failures)" % (cls, img))
        if miss:
            cov.append("%s did not code %s." % (name, ", ".join(miss)))
        elif codec in ("opj", "jxl"):
            cov.append("%s coded every image (alpha and 16-bit included)." % name)
    if cov:
        lines.append("Coverage in this run: " + " ".join(cov) + "\n")

    hdr = ["class", "D", "rsw", "JPEG-LS"] + [n for _, _, n in peers] + ["rsw bound held", "peers exact"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    viol = nrsw = nfail = 0
    bad_peers = []
    for cls in classes:
        for d in (0, 1, 2, 4, 8):
            rp = "e%d" % d
            d_rsw = per.get((cls, "rsw", rp), {})
            f_rsw = failed.get((cls, "rsw", rp), [])
            nrsw += len(d_rsw)
            nfail += len(f_rsw)
            v = [k for k, x in d_rsw.items() if x[2] is None or x[2] > d]
            viol += len(v)
            h = held(cls, "rsw", rp)
            hs = "–" if h is None else ("yes" if h is True else "NO (max %s)" % h)
            if f_rsw:
                hs += " (%d failed)" % len(f_rsw)
            # peers' round trips: JPEG-LS at this D, the lossless peers at D = 0
            chk = [("jls", "n%d" % d)]
            if d == 0:
                chk += [(c, p) for c, p, _ in peers] + [("png", "o2"), ("ojph", "ll"), ("webp", "ll")]
            res = [(c, held(cls, c, p)) for c, p in chk]
            res = [(c, x) for c, x in res if x is not None]
            bad = ["%s max %s" % (LL_NAMES[c], x) for c, x in res if x is not True]
            bad_peers += ["%s D=%d: %s" % (cls, d, b) for b in bad]
            ps = "–" if not res else ("yes" if not bad else "NO: " + ", ".join(bad))
            pc = [cell(cls, c, p) if d == 0 else "" for c, p, _ in peers]
            lines.append("| " + " | ".join([cls, str(d), cell(cls, "rsw", rp), cell(cls, "jls", "n%d" % d)] + pc + [hs, ps]) + " |")
    lines.append("")
    lines.append("Lossless (D = 0), bpp:\n")
    cols = [("rsw", "e0"), ("jls", "n0"), ("png", "o2"), ("opj", "ll"), ("ojph", "ll"), ("jxl", "ll"), ("webp", "ll")]
    names = dict(NAMES, opj="OpenJPEG 5/3")
    lines.append("| class | " + " | ".join(names[c] for c, _ in cols) + " |")
    lines.append("|---|" + "---|" * len(cols))
    for cls in classes:
        lines.append("| %s | %s |" % (cls, " | ".join(cell(cls, c, p) for c, p in cols)))
    lines.append("")

    # issue 18's targets, from the numbers above (same run)
    lines.append("### Lossless and error-bounded targets (issue 18)\n")
    lines.append("Class totals in bpp from the tables above (one run); each comparison is over the images "
                 "both codecs coded (marked k/N when that is not the whole class). rsw / peer < 1 is "
                 "smaller.\n")
    lines.append("| class | D | target | rsw | peer | rsw / peer | |")
    lines.append("|---|---|---|---|---|---|---|")
    npass = nmiss = 0
    for cls in classes:
        goals = [(0, "e0", "opj", "ll", "OpenJPEG 5/3 lossless")]
        if cls == "photo":
            goals.append((0, "e0", "jxl", "ll", "JPEG XL lossless (`-d 0 -e 7`)"))
        goals += [(d, "e%d" % d, "jls", "n%d" % d, "JPEG-LS NEAR=%d" % d) for d in (1, 2, 4, 8)]
        n = len(nimg.get(cls, ()))
        for d, rp, pc, pp, pname in goals:
            tname = "rsw <= %s" % pname
            common = set(per.get((cls, "rsw", rp), {})) & set(per.get((cls, pc, pp), {}))
            a, b = total(cls, "rsw", rp, common), total(cls, pc, pp, common)
            if not a or not b:
                lines.append("| %s | %d | %s | – | – | not measured | – |" % (cls, d, tname))
                continue
            ok = a[0] <= b[0]
            npass += ok
            nmiss += not ok
            sub = "" if len(common) == n else " %d/%d" % (len(common), n)
            lines.append("| %s | %d | %s | %.3f%s | %.3f%s | %.4f | %s |" % (cls, d, tname, a[0], sub, b[0], sub,
                                                                        a[0] / b[0], "PASS" if ok else "MISS"))
    if nrsw or nfail:
        okb = viol == 0 and nfail == 0
        lines.append("| all | all | 0 bound violations over the corpus | %d of %d rsw round trips over D%s | | | %s |" % (
            viol, nrsw, ", %d encodes failed" % nfail if nfail else "", "PASS" if okb else "MISS"))
        npass += okb
        nmiss += not okb
    else:
        lines.append("| all | all | 0 bound violations over the corpus | not measured | | | – |")
    lines.append("")
    lines.append("%d PASS, %d MISS.%s\n" % (npass, nmiss, (" Peer round trips off their bound: " + "; ".join(bad_peers) + ".")
                                           if bad_peers else " Every peer round trip kept its bound (max error 0 for the lossless peers)."))
    return lines


def targets_13(sp, ceil=None, pairs=None):
    """Issue 13's speed targets from the speed.tsv rows (median wall times);
    ceil: the ceiling.tsv row (one decode alone, two at once, rounds);
    pairs: the pairs.tsv rows (dec|enc, median OpenJPEG/rsw ratio, the ratios)."""
    def t(c, mode, thr, col):
        for r in sp:
            if len(r) >= 12 and r[0] == c and r[1] == mode and r[3] == thr:
                return fnum(r[col])
        return None
    solo = fnum(ceil[0]) if ceil and len(ceil) >= 3 else None
    both = fnum(ceil[1]) if ceil and len(ceil) >= 3 else None
    cx = 2 * solo / both if solo and both else None
    out = ["### Speed targets (issue 13)\n",
           "From the table above (OpenJPEG `-threads 1`; rsw lossy at its ~1 bpp quality, OpenJPEG at 1 bpp).\n",
           "| target | measured | |", "|---|---|---|"]
    paired = {r[0]: r for r in (pairs or []) if len(r) >= 3}
    for mode in ("lossy", "lossless"):
        for col, what in ((10, "decode"), (8, "encode")):
            a, b = t("opj", mode, "1", col), t("rsw", mode, "1", col)
            name = "rsw %s %s >= 4x faster than OpenJPEG" % (mode, what)
            pr = paired.get("dec" if col == 10 else "enc") if mode == "lossy" else None
            if pr and fnum(pr[1]):
                x = fnum(pr[1])
                table = " (table: %.2fx)" % (a / b) if a and b else ""
                out.append("| %s | %.2fx, median of %d pairs%s | %s |" % (name, x, len(pr[2].split()), table,
                                                                          "PASS" if x >= 4 else "MISS"))
            elif a and b:
                out.append("| %s | %.2fx | %s |" % (name, a / b, "PASS" if a / b >= 4 else "MISS"))
            else:
                out.append("| %s | not measured | – |" % name)
        for col, what in ((8, "encode"), (10, "decode")):
            a, b = t("rsw", mode, "1", col), t("rsw", mode, "2", col)
            name = "rsw %s %s, 2 threads >= 1.8x 1 thread" % (mode, what)
            if a and b:
                of = " (%.0f %% of the ceiling)" % (100 * (a / b) / cx) if cx else ""
                out.append("| %s | %.2fx%s | %s |" % (name, a / b, of, "PASS" if a / b >= 1.8 else "MISS"))
            else:
                out.append("| %s | not measured | – |" % name)
    out.append("")
    for w in ("dec", "enc"):
        pr = paired.get(w)
        if pr:
            out.append("Pairs (%s): OpenJPEG's one-thread %s and then rsw's straight after, both pinned, each pair's "
                       "time ratio: %s. The lossy %s target is judged on their median: the table's rounds run "
                       "rsw some ten seconds before OpenJPEG, and this VM's speed drifts by up to 40 %% within "
                       "minutes.\n" % (w, "decode" if w == "dec" else "encode", ", ".join(pr[2].split()),
                                         "decode" if w == "dec" else "encode"))
    if cx:
        out.append("The ceiling: a one-thread rsw lossy decode alone on CPU 0 took %.3f s, two of them at once on "
                   "CPUs 0 and 1 %.3f s (medians of %s rounds, one pair per round of the speed table), so this "
                   "machine did at most %.2fx the work of one CPU on two; where a VM's two CPUs share a physical "
                   "core or its caches no program gets more from two threads.\n" % (solo, both, ceil[2], cx))
    return out


def targets_18_speed(sp):
    """Issue 18's encoding speed: a bounded encode (lossless, --max-error 2)
    at most 2x the time of a -q 75 encode of the same image, one thread."""
    def t(mode):
        for r in sp:
            if len(r) >= 12 and r[0] == "rsw" and r[1] == mode and r[3] == "1":
                return fnum(r[8])
        return None
    ref = t("reference")
    out = ["### Bounded encoding speed (issue 18)\n",
           "One-thread encode times of the table's rows: a bounded encode against the `-q 75` encode "
           "(row 'reference') of the same image.\n",
           "| target | measured | |", "|---|---|---|"]
    for mode, what in (("lossless", "`--lossless`"), ("bounded", "`--max-error 2`")):
        name = "rsw %s encode <= 2x a `-q 75` encode" % what
        b = t(mode)
        if b and ref:
            out.append("| %s | %.2fx (%.3f s / %.3f s) | %s |" % (name, b / ref, b, ref, "PASS" if b / ref <= 2 else "MISS"))
        else:
            out.append("| %s | not measured | – |" % name)
    out.append("")
    return out


def include_md(path):
    """A Markdown fragment written by speed.sh / memory.sh, if present."""
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [f.read().rstrip("\n"), ""]


# ---------------------------------------------------------------------------
def main():
    res, md, plot_dir, faillog, notes, plot_out = sys.argv[1:7]
    meta = {}
    for r in read_tsv(os.path.join(res, "meta.tsv")):
        if len(r) >= 2:
            meta[r[0]] = r[1]
    out = ["# rsw benchmark results\n",
           "Generated by `make bench` (tests/bench/run.sh); do not edit by hand.\n",
           "| | |", "|---|---|",
           "| date | %s |" % meta.get("date", "?"),
           "| machine | %s, %s cores (nproc), %s RAM, %s |" % (meta.get("cpu", "?"), meta.get("nproc", "?"),
                                                             meta.get("mem", "?"), meta.get("os", "?")),
           "| mode | %s%s |" % ("QUICK (BENCH_QUICK=1: few images and points)" if meta.get("quick") == "1" else "full",
                                "; only %s (BENCH_ONLY)" % meta["only"] if meta.get("only") else ""),
           "| corpus | %s |" % meta.get("corpus", "?"),
           "| compiler (helpers) | %s |" % meta.get("cc", "?"),
           "| run time | %s s total (rd sweep %s s, lossless %s s, speed %s s, memory %s s, progressive %s s, seams %s s) |" % (
               meta.get("time_total", "?"), meta.get("time_rd", "–"), meta.get("time_ll", "–"),
               meta.get("time_speed", "–"), meta.get("time_memory", "–"), meta.get("time_prog", "–"),
               meta.get("time_seam", "–"))]
    for k in sorted(meta):
        if k.startswith("ver_"):
            out.append("| %s | %s |" % (k[4:], meta[k]))
    out.append("")
    out.append("Settings: rsw `-q Q` (default options); OpenJPEG `opj_compress -I -r R` (.j2k, 6 "
               "resolutions, 1 layer; R from the target bpp); OpenJPH `-qstep S`; cjpeg `-quality Q "
               "-optimize` (4:2:0); cwebp `-q Q -m 6`; cjxl `-d D -e 7`; avifenc `-c aom -s 6 --min Q "
               "--max Q` (4:4:4, 4:0:0 for gray, 12-bit for 16-bit input). Lossy sweeps use the "
               "prepared inputs: alpha composited over white, 16-bit reduced to 8-bit except the "
               "depth class (16-bit gray), where JPEG and WebP (8-bit only) are left out. "
               "bpp = 8 x file bytes / (width x height). PSNR over all channels with peak "
               "2^bitdepth-1; PSNR-Y on BT.601 luma; PSNR-YCbCr 6:1:1 = (6 Y + Cb + Cr) / 8 of the "
               "BT.601 full-range components' PSNRs; SSIM on luma.\n")

    data, bad = load_rd(os.path.join(res, "rd.tsv"))
    out.append("## Rate-distortion\n")
    if not data:
        out.append("No rate-distortion results.\n")
        appendix = []
    else:
        for cls in [c for c in CLASSES if c in data]:
            n = len(data[cls])
            out.append("- %s: %d image%s (%s)%s" % (cls, n, "" if n == 1 else "s", ", ".join(sorted(data[cls])),
                       "; plot: [rd_%s.png](rd_%s.png)" % (cls, cls)))
        out.append("")
        lines, appendix, _ = rd_section(data, out, plot_dir, plot_out)
        out += lines
        if bad:
            out.append("%d sweep points failed (see Failures).\n" % bad)

    out += ll_section(os.path.join(res, "ll.tsv"), os.path.join(res, "ll_skipped.tsv"))

    # speed
    sp = read_tsv(os.path.join(res, "speed.tsv"))
    out.append("## Speed and memory\n")
    if not sp:
        out.append("Not measured (BENCH_SKIP_SPEED=1, or the large image could not be built).\n")
    else:
        size = meta.get("large", "?")
        try:
            w, h = (int(x) for x in size.split("x"))
            mp = w * h / 1e6
        except ValueError:
            mp = None
        out.append("Large image: %s (%.1f MP) mosaic of 500x500 mirror-extended crops of the photos (500: block edges never meet the 256 or 1024 tile grid). "
                   "Lossy rows at about 1 bpp (parameter found by bisection on the top-left quarter). "
                   "Wall time: median of %s runs interleaved in rounds: after a first pass that runs every row's "
                   "encode and decode once (it makes and checks the files, bpp and PSNR; not counted), each "
                   "round times every row's encode and then decode once, in table order, so that the "
                   "machine's speed drift hits all rows alike (a measurement whose first-pass run takes over "
                   "20 s has that one run only; one whose round run takes over 20 s is not run in the later "
                   "rounds); threads = 1 runs are "
                   "pinned to one core with taskset. Peak RSS from /usr/bin/time (max over all the runs). Encoders read PNM "
                   "(avifenc: PNG), decoders write PNM (avifdec: uncompressed PNG); outputs in tmpfs. "
                   "The libpng-read row is the cost of decoding the input PNG, for reference.\n" % (
                       size, mp or 0, meta.get("speed_runs", "3")))
        out.append("| codec | mode | param | threads | bpp | PSNR-Y | max err | encode MP/s | encode RSS MiB | decode MP/s | decode RSS MiB |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in sp:
            if len(r) < 12:
                continue
            c, mode, p, thr, by, bpp, psy, mx, te, re_, td, rd_ = r[:12]

            def mps(t):
                v = fnum(t)
                return "%.2f" % (mp / v) if v and mp else "–"

            def mib(k):
                v = fnum(k)
                return "%.0f" % (v / 1024) if v else "–"
            out.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                NAMES.get(c, c), mode, p, thr, bpp, psy, mx, mps(te), mib(re_), mps(td), mib(rd_)))
        out.append("")
        ceil = read_tsv(os.path.join(res, "ceiling.tsv"))
        out += targets_13(sp, ceil[0] if ceil else None, read_tsv(os.path.join(res, "pairs.tsv")))
        out += targets_18_speed(sp)
    out += include_md(os.path.join(res, "kernels.md"))
    out += include_md(os.path.join(res, "memory.md"))

    # progressive
    pr = read_tsv(os.path.join(res, "prog.tsv"))
    out.append("## Progressive decoding (issue 3)\n")
    if not pr:
        out.append("Not measured (needs rsw and BENCH_SKIP_SPEED unset).\n")
    else:
        out.append("rsw at the large image's ~1 bpp quality; OpenJPEG with RPCL progression at the same "
                   "bpp (`opj_decompress -r K`). 'bytes' = smallest prefix whose decode at that "
                   "level equals the decode of the whole file at that level (binary search, ~0.4 % "
                   "precision), as a fraction of the file; times are medians of 3 single-thread decodes in a row "
                   "of the whole file at that level. First image: decode of level 3 from a prefix of "
                   "that many bytes read through a pipe (rsw) or file (OpenJPEG); '@10 Mbit/s' adds "
                   "the transfer time of those bytes; 'frames' = time until `rswdec --frames` fed by "
                   "`cat file |` wrote its first frame.\n")
        out.append("| image | codec | file bytes | 1/8 bytes | 1/8 time s | 1/2 bytes | 1/2 time s | full time s | first image s | @10 Mbit/s s | frames s |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in pr:
            if len(r) < 11:
                continue
            lab, c, size = r[0], r[1], fnum(r[2])

            def frac(v):
                x = fnum(v)
                return "%d (%.1f %%)" % (x, 100 * x / size) if x is not None and size else "–"
            b3 = fnum(r[3])
            ttfi = fnum(r[9])
            sim = "%.3f" % (b3 * 8 / 10e6 + ttfi) if b3 is not None and ttfi is not None else "–"
            out.append("| %s | %s | %d | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                lab, NAMES.get(c, c), size or 0, frac(r[3]), r[4], frac(r[5]), r[6], r[8], r[9], sim, r[10]))
        out.append("")

    # seams
    se = read_tsv(os.path.join(res, "seam.tsv"))
    out.append("## Tile seams\n")
    if not se:
        out.append("Not measured (needs rsw).\n")
    else:
        out.append("PSNR (all channels) over the 4-pixel strips along interior tile edges (2 pixels "
                   "each side) vs the rest of the image, mean over the photos (single tile by default, so "
                   "small tiles are forced with `--tile T`) and for the large image with rsw's "
                   "default tiling and with 256; OpenJPEG `-t T,T` at the same bpp as a reference "
                   "for a tiled wavelet coder. "
                   "Δ = interior − seam (dB, > 0: edges worse).\n")
        out.append("| images | codec | quality | tile | bpp | PSNR | PSNR seam | PSNR interior | Δ dB | max err seam |")
        out.append("|---|---|---|---|---|---|---|---|---|---|")
        groups = {}
        for r in se:
            if len(r) < 6:
                continue
            kv = dict(x.split("=", 1) for x in r[5].split() if "=" in x)
            groups.setdefault((r[0] if r[0] == "large" else "photos", r[1], r[2], int(r[3])), []).append(
                (fnum(r[4]), fnum(kv.get("psnr")), fnum(kv.get("psnr_seam")),
                 fnum(kv.get("psnr_interior")), fnum(kv.get("maxerr_seam"))))
        for (st, c, q, t) in sorted(groups, key=lambda k: (k[0] == "large", CODEC_ORDER.index(k[1]) if k[1] in CODEC_ORDER else 9,
                                                            int(k[2][1:]) if k[2][1:].isdigit() else 0, k[3])):
            g = groups[(st, c, q, t)]
            ms = [mean([x[i] for x in g]) for i in range(4)]
            d = ms[3] - ms[2] if ms[2] is not None and ms[3] is not None else None
            out.append("| %s | %s | %s | %d | %s | %s | %s | %s | %s | %d |" % (
                st if st == "large" else "photos (%d)" % len(g), NAMES.get(c, c), q, t, fmt(ms[0], "%.3f"), fmt(ms[1]), fmt(ms[2]), fmt(ms[3]),
                fmt(d, "%+.2f"), max(int(x[4] or 0) for x in g)))
        out.append("")

    out += appendix
    out.append("## Notes and failures\n")
    for path, title in ((notes, "Notes"), (faillog, "Failures")):
        items = []
        if os.path.exists(path):
            with open(path) as f:
                items = [x.strip() for x in f if x.strip()]
        out.append("%s: %s\n" % (title, "none" if not items else ""))
        for x in items[:200]:
            out.append("- " + x.replace("|", "\\|"))
        if len(items) > 200:
            out.append("- ... %d more" % (len(items) - 200))
        out.append("")
    with open(md, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
