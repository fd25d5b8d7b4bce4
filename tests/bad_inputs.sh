#!/usr/bin/env bash
# Bad-input table: feeds corrupted, truncated and malformed variants of a
# small valid .rsw file to ./rswdec and, built with
# -fsanitize=address,undefined, to an rswdec of its own and to the library
# through the fuzz harnesses (tests/fuzz_driver.c), and writes what happened
# to fuzz/BAD_INPUTS.md (or $BAD_INPUTS_MD).
#
# Run from anywhere after `make`; needs python3 (standard library) for the
# case generator tests/bad_inputs_gen.py and a compiler with ASan/UBSan
# ($SAN_CC, default clang, else $CC) for the sanitizer runs (skipped, and
# said so in the table, when none builds).
#
# Exit status: non-zero when any case crashed (killed by a signal), hung
# (timeout) or made a sanitizer report, or when a case of
# tests/bad_inputs_cli.sh (run last, for the "CLI cases" section) did not
# end as expected.
set -u
cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)
DEC="$ROOT/rswdec"
ENC="$ROOT/rswenc"
MD=${BAD_INPUTS_MD:-$ROOT/fuzz/BAD_INPUTS.md}
TMO=${BAD_INPUTS_TIMEOUT:-30}
# plain rswdec runs get this much address space (KiB): a header may ask
# for gigabytes, which then fails cleanly instead of taking the machine
VMEM=${BAD_INPUTS_VMEM_KB:-3145728}
for b in "$DEC" "$ENC"; do
    [ -x "$b" ] || { echo "bad_inputs: $b not built (run make first)"; exit 2; }
done
command -v python3 >/dev/null || { echo "bad_inputs: python3 needed"; exit 2; }

B="$ROOT/build/bad_inputs"
rm -rf "$B/cases" "$B/work"
mkdir -p "$B/cases" "$B/work"
W="$B/work"

# ---- the valid base file: 24x20 RGB with a text chunk, 2x2 tiles of 16,
# one level, error-bounded (so it has the residual segment and bounds)
python3 - "$B/base.png" <<'EOF'
import struct, sys, zlib
w, h = 24, 20
def ch(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
raw = b''.join(b'\0' + bytes(((x * 9 + y * 5 + c * 70) % 256) for x in range(w) for c in range(3)) for y in range(h))
png = (b'\x89PNG\r\n\x1a\n' + ch(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0)) +
       ch(b'tEXt', b'Title\0bad inputs') + ch(b'IDAT', zlib.compress(raw)) + ch(b'IEND', b''))
open(sys.argv[1], 'wb').write(png)
EOF
"$ENC" "$B/base.png" -o "$B/base.rsw" --max-error 2 --tile 16 --levels 1 --threads 1 || exit 2
python3 tests/bad_inputs_gen.py "$B/base.rsw" "$B/cases" || exit 2

# ---- sanitizer builds
SCC=${SAN_CC:-}
if [ -z "$SCC" ]; then
    if command -v clang >/dev/null 2>&1; then SCC=clang; else SCC=${CC:-cc}; fi
fi
SANF="-g -O1 -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
CPPF="-Iinclude -Isrc/lib -Isrc/cli -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE"
# the library sources, as the Makefile's LIB_SRC: src/lib/*.c and src/lib/*/*.c
LIBSRC=(src/lib/*.c)
for f in src/lib/*/*.c; do [ -f "$f" ] && LIBSRC+=("$f"); done
san_note=""
SAN_DEC=""
if $SCC $SANF $CPPF -o "$B/rswdec_asan" src/cli/rswdec.c src/cli/image_io.c src/cli/image_reader.c src/cli/png_io.c \
    src/cli/pnm_io.c src/cli/sample_layout.c src/cli/cli_util.c \
    "${LIBSRC[@]}" -lpng -lz -lm -pthread >"$B/build.log" 2>&1; then
    SAN_DEC="$B/rswdec_asan"
else
    san_note="rswdec could not be built with sanitizers ($SCC); "
fi
HARN=()
for h in fuzz_decode fuzz_stream fuzz_info; do
    if $SCC $SANF $CPPF -o "$B/${h}_asan" "fuzz/$h.c" tests/fuzz_driver.c "${LIBSRC[@]}" -lz -lm -pthread \
        >>"$B/build.log" 2>&1; then
        HARN+=("$h")
    else
        san_note="$san_note$h could not be built with sanitizers; "
    fi
done
export ASAN_OPTIONS="exitcode=86:detect_leaks=1:abort_on_error=0:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:exitcode=87:print_stacktrace=1"

san_hit() { grep -qE "ERROR: (Address|Leak)Sanitizer|runtime error:|SUMMARY: UndefinedBehaviorSanitizer" "$1"; }

# ---- per case: plain rswdec (normal, --strict, --info), sanitized rswdec
RES="$B/results.tsv"
: >"$RES"
bad=0
ncases=0
while IFS=$'\t' read -r gid _title _expect; do
    total=$(find "$B/cases/$gid" -type f | wc -l)
    for f in "$B/cases/$gid"/*; do
        [ -f "$f" ] || continue
        ncases=$((ncases + 1))
        cname=$(basename "$f")
        rm -f "$W/out.pam"
        (ulimit -v "$VMEM"; timeout -k 5 "$TMO" "$DEC" "$f" -o "$W/out.pam") >/dev/null 2>"$W/err"
        rc=$?
        msg=$(head -n 1 "$W/err" | sed "s|$f|FILE|g; s|$W/||g" | tr '\t' ' ' | cut -c1-160)
        dims="-"
        if [ -s "$W/out.pam" ]; then
            dims=$(head -c 200 "$W/out.pam" | awk '/^WIDTH/{w=$2} /^HEIGHT/{h=$2} /^DEPTH/{d=$2} /^MAXVAL/{m=$2} END{printf "%sx%s c%s max%s", w, h, d, m}')
        fi
        (ulimit -v "$VMEM"; timeout -k 5 "$TMO" "$DEC" --strict "$f" -o "$W/out2.pam") >/dev/null 2>"$W/err2"
        rcs=$?
        (ulimit -v "$VMEM"; timeout -k 5 "$TMO" "$DEC" --info "$f") >/dev/null 2>"$W/err3"
        rci=$?
        crash=""
        for r in $rc $rcs $rci; do
            if [ "$r" -eq 124 ] || [ "$r" -eq 137 ]; then crash="${crash}timeout;"
            elif [ "$r" -gt 128 ]; then crash="${crash}signal $((r - 128));"; fi
        done
        san="-"
        if [ -n "$SAN_DEC" ]; then
            # truncations: every 4th prefix and the last 16 (the library
            # sees every prefix under ASan through the harnesses below)
            run=1
            if [ "$gid" = B_truncated ]; then
                n=${cname#*len}; n=$((10#$n))
                if [ $((n % 4)) -ne 0 ] && [ "$n" -lt $((total - 16)) ]; then run=0; fi
            fi
            if [ "$run" -eq 1 ]; then
                timeout -k 5 "$TMO" "$SAN_DEC" "$f" -o "$W/out3.pam" >/dev/null 2>"$W/serr"
                sr=$?
                timeout -k 5 "$TMO" "$SAN_DEC" --info "$f" >/dev/null 2>>"$W/serr"
                sr2=$?
                san="clean"
                if san_hit "$W/serr" || [ "$sr" -ge 86 ] || [ "$sr2" -ge 86 ]; then
                    san="REPORT: $(grep -m1 -E "ERROR: |runtime error:" "$W/serr" | cut -c1-120)"
                    cp "$W/serr" "$B/san_${gid}_$cname.log" 2>/dev/null
                fi
            else
                san="skip"
            fi
        fi
        if [ -n "$crash" ] || [[ "$san" == REPORT* ]]; then
            bad=$((bad + 1))
            echo "BAD: $gid/$cname: rswdec exit $rc/$rcs/$rci ${crash} sanitizer: $san"
        fi
        printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$gid" "$cname" "$rc" "$msg" "$dims" "$rcs" "$rci" \
            "${crash:--}" "$san" >>"$RES"
    done
done <"$B/cases/manifest.tsv"

# ---- the library under ASan/UBSan through the harnesses, a batch per group
# (fuzz_decode in both allow_truncated modes, fuzz_stream, fuzz_info)
LIBRES="$B/lib_results.tsv"
: >"$LIBRES"
run_batch() {  # harness prefix group -> "clean" or a report
    local h=$1 pre=$2 gid=$3 out
    out="$W/lib_${h}_$gid.log"
    if FUZZ_DRIVER_PREFIX=$pre timeout -k 5 600 "$B/${h}_asan" "$B/cases/$gid" >/dev/null 2>"$out" && ! san_hit "$out"; then
        echo clean
        return
    fi
    # find the culprits one by one
    local list="" f
    for f in "$B/cases/$gid"/*; do
        if ! FUZZ_DRIVER_PREFIX=$pre timeout -k 5 "$TMO" "$B/${h}_asan" "$f" >/dev/null 2>"$W/one" || san_hit "$W/one"; then
            list="$list $(basename "$f")[$(grep -m1 -E "ERROR: |runtime error:|check failed" "$W/one" | cut -c1-100)]"
            cp "$W/one" "$B/lib_${h}_${gid}_$(basename "$f").log"
        fi
    done
    echo "REPORT:$list"
}
while IFS=$'\t' read -r gid _title _expect; do
    for spec in "fuzz_decode:03:allow" "fuzz_decode:00:strict" "fuzz_stream:0712345678:stream" "fuzz_info::info"; do
        IFS=: read -r h pre label <<<"$spec"
        found=0
        for x in "${HARN[@]}"; do [ "$x" = "$h" ] && found=1; done
        [ "$found" -eq 1 ] || continue
        r=$(run_batch "$h" "$pre" "$gid")
        if [ "$r" != clean ]; then
            bad=$((bad + 1))
            echo "BAD: library via $h ($label) on $gid: $r"
        fi
        printf '%s\t%s\t%s\n' "$gid" "$label" "$r" >>"$LIBRES"
    done
done <"$B/cases/manifest.tsv"

# ---- the Markdown table
python3 - "$B/cases/manifest.tsv" "$RES" "$LIBRES" "$MD" "$(wc -c <"$B/base.rsw")" "$san_note" "$SCC" <<'EOF'
import collections, re, sys
man, res, libres, md, base_size, san_note, scc = sys.argv[1:8]
groups = [l.rstrip('\n').split('\t') for l in open(man) if l.strip()]
rows = collections.defaultdict(list)
for l in open(res):
    p = l.rstrip('\n').split('\t')
    rows[p[0]].append(p)
lib = collections.defaultdict(dict)
for l in open(libres):
    g, label, r = l.rstrip('\n').split('\t', 2)
    lib[g][label] = r
names = {'0': 'ok', '1': 'usage', '2': 'error', '4': 'write', '5': 'truncated', '124': 'TIMEOUT'}
def codes(rs, i):
    c = collections.Counter(r[i] for r in rs)
    return ', '.join('%s×%s' % (n, k) if len(rs) > 1 else k for k, n in sorted(c.items(), key=lambda kv: int(kv[0])))
def esc(s):
    return s.replace('|', '\\|')
out = []
out.append('# Bad-input table\n')
out.append('Made by `tests/bad_inputs.sh` (cases from `tests/bad_inputs_gen.py`). Base file: a valid '
           '%s-byte `.rsw` (24x20 RGB, a text `meta` chunk, 2x2 tiles of 16, 1 level, `--max-error 2`, '
           'so HEAD, meta, 3 LEVL chunks (coarse band, level 1, residual) and IEND). Edited headers and '
           'chunks get their CRC-32 recomputed unless the case is about CRCs.\n' % base_size)
out.append('Columns: **rswdec** = exit status of `rswdec FILE -o out.pam` (0 ok, 2 corrupt/unreadable, '
           '5 truncated but decoded) with counts when a row has several cases, and the distinct first '
           'lines of its error output; **image** = the output written, if any; **--strict / --info** = '
           'their exit statuses; **ASan rswdec** = `rswdec` and `rswdec --info` built with '
           '`-fsanitize=address,undefined`; **ASan library** = every case of the row through the fuzz '
           'harnesses (`fuzz_decode` with allow_truncated 1 and 0, `fuzz_stream` fed in pieces with '
           'renders, `fuzz_info`), built with the same sanitizers (%s). Plain rswdec runs had %s of '
           'address space (`ulimit -v`).\n' % (scc, 'a limit of 3 GiB'))
if san_note:
    out.append('Note: ' + san_note + '\n')
out.append('| # | case | n | rswdec | error text (distinct, first lines) | image | --strict / --info | crash | ASan rswdec | ASan library |')
out.append('|---|---|---|---|---|---|---|---|---|---|')
total = crashes = sanrep = 0
for i, (gid, title, expect) in enumerate(groups):
    rs = rows.get(gid, [])
    total += len(rs)
    if len(rs) > 40:  # numbers in the messages vary from case to case
        msgs = collections.Counter(re.sub(r'(?<!CRC-)\d+', 'N', r[3]) for r in rs if r[3])
    else:
        msgs = collections.Counter(r[3] for r in rs if r[3])
    mtxt = '; '.join('`%s`%s' % (esc(m), ' (×%d)' % n if len(rs) > 1 else '') for m, n in msgs.most_common(4))
    if len(msgs) > 4:
        mtxt += '; … %d more distinct' % (len(msgs) - 4)
    dims = collections.Counter(r[4] for r in rs if r[4] != '-')
    dtxt = '; '.join('%s%s' % (d, ' (×%d)' % n if len(rs) > 1 else '') for d, n in dims.most_common(3)) or 'none'
    cr = [r for r in rs if r[7] != '-']
    crashes += len(cr)
    crtxt = 'none' if not cr else '; '.join('%s: %s' % (r[1], r[7]) for r in cr[:5])
    sans = [r for r in rs if r[8].startswith('REPORT')]
    sanrep += len(sans)
    ran = [r for r in rs if r[8] in ('clean',) or r[8].startswith('REPORT')]
    stxt = ('clean (%d run)' % len(ran) if ran else 'not run') if not sans else '**%d reports**: %s' % (
        len(sans), '; '.join(esc(r[1] + ' ' + r[8]) for r in sans[:3]))
    lb = lib.get(gid, {})
    bad_l = [k for k, v in lb.items() if v != 'clean']
    ltxt = ('clean (%s)' % ', '.join(lb) if lb else 'not run') if not bad_l else '**REPORT** ' + esc(
        '; '.join('%s: %s' % (k, lb[k]) for k in bad_l))[:400]
    out.append('| %s | %s. Expected: %s | %d | %s | %s | %s | %s / %s | %s | %s | %s |' % (
        gid.split('_')[0], esc(title), esc(expect), len(rs), codes(rs, 2), mtxt or '-', dtxt,
        codes(rs, 5), codes(rs, 6), crtxt, stxt, ltxt))
out.append('\n%d cases; %d crashes or hangs of rswdec; %d sanitizer reports from rswdec; library rows with '
           'a report: %d.\n' % (total, crashes, sanrep,
                                 sum(1 for g in lib.values() for v in g.values() if v != 'clean')))
# per-case detail for the small rows
out.append('## Cases one by one (rows with up to 40 cases)\n')
out.append('| row | case | rswdec | error text | image | --strict | --info |')
out.append('|---|---|---|---|---|---|---|')
for gid, title, expect in groups:
    rs = rows.get(gid, [])
    if len(rs) > 40:
        continue
    for r in rs:
        out.append('| %s | %s | %s | %s | %s | %s | %s |' % (gid.split('_')[0], esc(r[1][4:]), r[2],
                   '`%s`' % esc(r[3]) if r[3] else '-', r[4], r[5], r[6]))
open(md, 'w').write('\n'.join(out) + '\n')
EOF

echo "bad-inputs: $ncases cases, $bad with a crash, hang or sanitizer report; table in ${MD#$ROOT/}"
# the tools' own cases, as the last section of the same file
BAD_INPUTS_MD="$MD" bash tests/bad_inputs_cli.sh || bad=$((bad + 1))
[ "$bad" -eq 0 ]
