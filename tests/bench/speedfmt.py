#!/usr/bin/env python3
"""Markdown for tests/bench/speed.sh (pure Python).

    speedfmt.py table SPEED_TSV          speed table and the issue-13 targets
    speedfmt.py checkasm PATH OUT RC     the checkasm --bench section
    speedfmt.py breakdown DIR            the -v time breakdown section
    speedfmt.py parse FILE               (debug) what the breakdown parser finds

SPEED_TSV rows (speed.sh): codec mode param threads npix status [bytes psnr_y
maxerr enc_walls enc_cpus enc_rss dec_walls dec_cpus dec_rss], the walls and
cpus comma-separated per run, RSS in KiB.
"""
import os
import re
import sys

NAMES = {"rsw": "rsw", "opj": "OpenJPEG", "ojph": "OpenJPH"}
MODES = {"lossy": "lossy ~1 bpp", "maxerr2": "--max-error 2", "lossless": "lossless"}
REF_MODE = {"lossy": "lossy", "maxerr2": "lossless", "lossless": "lossless"}


def h(title):
    """Sub-heading one level below the report's (SPEED_HLEVEL, default 2)."""
    return "#" * (int(os.environ.get("SPEED_HLEVEL", "2") or 2) + 1) + " " + title + "\n"


def nums(s):
    out = []
    for x in (s or "").split(","):
        try:
            out.append(float(x))
        except ValueError:
            pass
    return out


def median(xs):
    xs = sorted(xs)
    if not xs:
        return None
    n = len(xs)
    return xs[n // 2] if n % 2 else (xs[n // 2 - 1] + xs[n // 2]) / 2


def f(v, spec="%.2f"):
    return "–" if v is None else spec % v


def table(path):
    runs = int(os.environ.get("SPEED_RUNS", "3") or 3)
    rows = []
    with open(path) as fh:
        for line in fh:
            r = line.rstrip("\n").split("\t")
            if len(r) < 6:
                continue
            d = {"codec": r[0], "mode": r[1], "param": r[2], "thr": r[3], "npix": int(r[4]), "status": r[5]}
            if r[5] == "ok" and len(r) >= 15:
                d.update(bytes=int(r[6]), psy=r[7], mx=r[8])
                for k, i in (("enc", 9), ("dec", 12)):
                    w = nums(r[i])
                    d[k] = median(w)
                    d[k + "_n"] = len(w)
                    d[k + "_cpu"] = median(nums(r[i + 1]))
                    d[k + "_rss"] = float(r[i + 2]) / 1024 if r[i + 2] not in ("", "0") else None
            rows.append(d)
    ref = {}
    for d in rows:
        if d["codec"] == "opj" and d["status"] == "ok":
            ref[d["mode"]] = d
    out = ["| codec | mode | threads | bpp | PSNR-Y dB | max err | encode s | decode s | enc MP/s | dec MP/s "
           "| enc CPU s | dec CPU s | enc RSS MiB | dec RSS MiB | enc vs OpenJPEG | dec vs OpenJPEG |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in rows:
        name = NAMES.get(d["codec"], d["codec"])
        mode = MODES.get(d["mode"], d["mode"])
        if d["codec"] != "rsw":
            mode = {"lossy": "lossy, rsw's bpp", "lossless": "lossless"}.get(d["mode"], mode)
        if d["status"] != "ok":
            out.append("| %s | %s | %s | %s |%s" % (name, mode, d["thr"], d["status"], " |" * 12))
            continue
        mp = d["npix"] / 1e6
        bpp = d["bytes"] * 8 / d["npix"]
        rf = ref.get(REF_MODE.get(d["mode"], d["mode"]))

        def t(k):
            s = f(d[k], "%.3f")
            return s + ("\\*" if d[k + "_n"] == 1 and runs > 1 else "")

        def ratio(k):
            if not rf or not d[k] or not rf.get(k):
                return "–"
            return "%.2fx" % (rf[k] / d[k])
        out.append("| %s | %s | %s | %.3f | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, mode, d["thr"], bpp, d["psy"], d["mx"], t("enc"), t("dec"),
            f(mp / d["enc"] if d["enc"] else None), f(mp / d["dec"] if d["dec"] else None),
            f(d["enc_cpu"]), f(d["dec_cpu"]), f(d["enc_rss"], "%.0f"), f(d["dec_rss"], "%.0f"),
            ratio("enc"), ratio("dec")))
    out.append("")
    out.append("'vs OpenJPEG' = OpenJPEG's time / this time (lossy rows against OpenJPEG lossy at the same bpp, "
               "--max-error 2 and lossless rows against OpenJPEG lossless); > 1: faster than OpenJPEG.\n")

    # targets
    def get(codec, mode, thr):
        for d in rows:
            if d["codec"] == codec and d["mode"] == mode and d["thr"] == thr and d["status"] == "ok":
                return d
        return None
    tg = [h("Targets (issue 13)"),
          "PASS/MISS on the median wall times; for the one-thread comparisons the ratio of CPU seconds "
          "(user + sys, less sensitive to other load on the machine) is given as well.\n",
          "| target | measured | CPU-time ratio | |", "|---|---|---|---|"]
    for mode in ("lossy", "lossless"):
        r1, o = get("rsw", mode, "1"), get("opj", mode, "1")
        for k, tool in (("dec", "opj_decompress -threads 1"), ("enc", "opj_compress")):
            what = "rsw %s %s >= 4x faster than %s" % (mode, "decode" if k == "dec" else "encode", tool)
            if r1 and o and r1[k] and o[k]:
                x = o[k] / r1[k]
                c1, c0 = r1.get(k + "_cpu"), o.get(k + "_cpu")
                cx = "%.2fx" % (c0 / c1) if c1 and c0 else "–"
                tg.append("| %s | %.2fx | %s | %s |" % (what, x, cx, "PASS" if x >= 4 else "MISS"))
            else:
                tg.append("| %s | not measured | – | – |" % what)
    for mode in ("lossy", "maxerr2", "lossless"):
        r1, r2 = get("rsw", mode, "1"), get("rsw", mode, "2")
        for k in ("enc", "dec"):
            what = "rsw %s %s, 2 threads >= 1.8x 1 thread" % (MODES[mode], "encode" if k == "enc" else "decode")
            if r1 and r2 and r1[k] and r2[k]:
                x = r1[k] / r2[k]
                tg.append("| %s | %.2fx | | %s |" % (what, x, "PASS" if x >= 1.8 else "MISS"))
            else:
                tg.append("| %s | not measured | | – |" % what)
    out += tg
    out.append("")
    print("\n".join(out))


def checkasm(path, outf, rc):
    print(h("Per-kernel figures (checkasm --bench)"))
    if not path:
        print("checkasm not built (looked for %s; set CHECKASM=PATH).\n"
              % os.environ.get("CA_LOOKED", "build/tests/checkasm"))
        return
    text = ""
    if os.path.exists(outf):
        with open(outf, errors="replace") as fh:
            text = fh.read()
    lines = text.splitlines()
    status = ""
    if rc == "124":
        status = " (timed out)"
    elif rc not in ("", "0"):
        status = " (exit status %s)" % rc
    print("`%s --bench`%s:\n" % (path, status))
    tab = [x for x in lines if x.lstrip().startswith("|")]
    if len(tab) >= 2:
        print("\n".join(x.strip() for x in tab))
        rest = [x for x in lines if not x.lstrip().startswith("|") and x.strip()]
        if rest:
            print("\nOther output:\n\n```\n%s\n```" % "\n".join(rest[:40]))
    elif lines:
        more = "\n... %d more lines" % (len(lines) - 200) if len(lines) > 200 else ""
        print("```\n%s%s\n```" % ("\n".join(lines[:200]), more))
    else:
        print("(no output)")
    print()


UNIT = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}
PAIR = re.compile(r"([A-Za-z][A-Za-z0-9_ ./+-]*?)\s*[:=]?\s*(\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)\s*(ms|us|µs|ns|s)\b")
TOTAL_WORDS = {"", "encode", "decode", "total", "wall", "elapsed", "encoding", "decoding", "overall"}


def clean(label):
    x = label.strip().strip(",;:=").strip()
    x = re.sub(r"^(and|time|times)\b[: ]*", "", x, flags=re.I).strip()
    x = re.sub(r"\b(time|times)$", "", x, flags=re.I).strip().strip(":").strip()
    return x


def parse(text):
    """-> (total seconds or None, [(part, seconds)]), from -v output."""
    total, parts = None, []
    for line in text.splitlines():
        if line.startswith("#label:") or "time" not in line.lower():
            continue
        body = re.sub(r"^\s*rsw(enc|dec)\s*:\s*", "", line)
        pairs = [(clean(a), float(b) * UNIT[u]) for a, b, u in PAIR.findall(body)]
        if len(pairs) >= 2:
            for a, v in pairs:
                if a.lower() in TOTAL_WORDS:
                    total = v
                else:
                    parts.append((a, v))
        elif len(pairs) == 1:
            a, v = pairs[0]
            if a.lower() in TOTAL_WORDS:
                total = v
            else:
                parts.append((a, v))
    return total, parts


def breakdown(d):
    print(h("Time breakdown (`rswenc -v` / `rswdec -v`, one thread)"))
    files = sorted(os.listdir(d)) if os.path.isdir(d) else []
    if not files:
        print("Not measured.\n")
        return
    rows, totals = [], []
    for fn in files:
        with open(os.path.join(d, fn), errors="replace") as fh:
            text = fh.read()
        m = re.search(r"^#label: (.*)$", text, re.M)
        label = m.group(1) if m else fn
        total, parts = parse(text)
        totals.append("%s: %s" % (label, f(total, "%.3f s") if total is not None else "no time printed"))
        if parts:
            s = sum(v for _, v in parts)
            base = total if total and total >= s else s
            cells = ["%s %.3f s (%.0f %%)" % (a, v, 100 * v / base if base else 0) for a, v in parts]
            if total and total > s * 1.001:
                cells.append("other %.3f s (%.0f %%)" % (total - s, 100 * (total - s) / total))
            rows.append("| %s | %s | %s |" % (label, f(total, "%.3f"), " · ".join(cells)))
    if rows:
        print("| run | total s | parts (share of the total) |\n|---|---|---|")
        print("\n".join(rows))
        print()
    else:
        print("The tools print no time breakdown with -v yet (no `time: transform X s, entropy Y s, ...` "
              "line), so no shares; totals printed: %s.\n" % "; ".join(totals))


def main():
    sys.dont_write_bytecode = True
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "table":
        table(sys.argv[2])
    elif cmd == "checkasm":
        checkasm(sys.argv[2], sys.argv[3], sys.argv[4] if len(sys.argv) > 4 else "")
    elif cmd == "breakdown":
        breakdown(sys.argv[2])
    elif cmd == "parse":
        with open(sys.argv[2], errors="replace") as fh:
            print(parse(fh.read()))
    else:
        print(__doc__, file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
