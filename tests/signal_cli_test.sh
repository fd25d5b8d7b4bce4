#!/bin/bash
# signal_cli_test.sh - rswenc/rswdec on signals and curves: lossless WAV and
# CSV round trips give the same bytes, --max-error D holds in the input's
# units, --level/--info/--svg work, malformed inputs give an error and write
# nothing.  Uses the corpus when present and small generated files always.
set -u
cd "$(dirname "$0")/.."
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
fail=0; pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
# a small CSV series with two decimals and a text column, and a curve
{ echo "# generated"; echo "date,value,other"
  for i in $(seq 0 299); do printf '2020-%03d,%d.%02d,%d\n' $i $((300 + i % 17)) $((i * 7 % 100)) $((i * i % 50)); done; } > "$T/s.csv"
{ echo "x,y"; for i in $(seq 0 99); do awk -v i=$i 'BEGIN{printf "%d,%d\n", 1000*cos(i*0.0628), 600*sin(i*0.0628)}'; done; } > "$T/c.csv"
for f in "$T/s.csv" /work/shared/corpus/signal/*.wav; do
  [ -f "$f" ] || continue
  ./rswenc "$f" -o "$T/a.rsw" --lossless && ./rswdec "$T/a.rsw" -o "$T/back.${f##*.}" && cmp -s "$f" "$T/back.${f##*.}" && ok || bad "lossless $f"
done
for r in cubic chaikin faber dlg; do
  ./rswenc "$T/c.csv" -o "$T/c.rsw" --closed --filter $r --lossless && ./rswdec "$T/c.rsw" -o "$T/cb.csv" --svg "$T/c.svg" \
    && cmp -s "$T/c.csv" "$T/cb.csv" && grep -q "<polygon" "$T/c.svg" && ok || bad "closed curve $r"
done
./rswenc "$T/s.csv" -o "$T/d.rsw" --max-error 0.05 && ./rswdec "$T/d.rsw" -o "$T/d.csv" && \
  paste -d, "$T/s.csv" "$T/d.csv" | awk -F, 'NR>2 { d = $2 - $5; if (d < 0) d = -d; if (d > 0.05 + 1e-9) bad = 1 } END { exit bad }' \
  && ok || bad "--max-error 0.05 on a 2-decimal column"
./rswdec "$T/d.rsw" --info > "$T/info" && grep -q "kind: signal" "$T/info" && ok || bad "--info"
./rswenc "$T/s.csv" -o "$T/dp.rsw" --max-error 0.05 --method pyramid && ./rswdec "$T/dp.rsw" -o "$T/l2.csv" --level 2 \
  && [ $(wc -l < "$T/l2.csv") -lt 100 ] && ok || bad "--level 2"
# prediction: lossless and bounded, --info says so, no levels to render, not for curves or lossy files
./rswenc "$T/s.csv" -o "$T/p.rsw" --lossless --method predict && ./rswdec "$T/p.rsw" -o "$T/p.csv" && cmp -s "$T/s.csv" "$T/p.csv" \
  && ./rswdec "$T/p.rsw" --info | grep -q "linear prediction" && ok || bad "--method predict lossless"
./rswenc "$T/s.csv" -o "$T/pb.rsw" --max-error 0.05 --method predict && ./rswdec "$T/pb.rsw" -o "$T/pb.csv" && \
  paste -d, "$T/s.csv" "$T/pb.csv" | awk -F, 'NR>2 { d = $2 - $5; if (d < 0) d = -d; if (d > 0.05 + 1e-9) bad = 1 } END { exit bad }' \
  && ok || bad "--method predict --max-error 0.05"
./rswdec "$T/p.rsw" -o "$T/pl.csv" --level 1 2>/dev/null; [ $? != 0 ] && ok || bad "--level 1 of a predictive file refused"
./rswenc "$T/c.csv" -o "$T/pc.rsw" --closed --lossless --method predict && ./rswdec "$T/pc.rsw" -o "$T/pcb.csv" --svg "$T/pc.svg" \
  && cmp -s "$T/c.csv" "$T/pcb.csv" && ./rswdec "$T/pc.rsw" --info | grep -q "linear prediction" && ok || bad "predict closed curve"
./rswenc "$T/s.csv" -o "$T/x.rsw" -q 50 --method predict 2>/dev/null; [ $? = 1 ] && [ ! -e "$T/x.rsw" ] && ok || bad "predict lossy refused"
./rswenc "$T/s.csv" -o "$T/x.rsw" --method nope 2>/dev/null; [ $? = 1 ] && [ ! -e "$T/x.rsw" ] && ok || bad "unknown method refused"
head -c 300 "$T/d.rsw" > "$T/cut.rsw"; ./rswdec "$T/cut.rsw" -o "$T/cut.csv" 2>/dev/null; [ $? = 5 ] && ok || bad "truncated file exit 5"
./rswenc "$T/s.csv" -o "$T/x.rsw" --filter dlg 2>/dev/null; [ $? = 1 ] && [ ! -e "$T/x.rsw" ] && ok || bad "open dlg refused"
# a numbers-only CSV (its layout stores one repeated line: RSL2) round trips; a file of the
# earlier layout form (RSL1, tests/data, made before the change) still decodes to what it held
{ echo "a,b"; for i in $(seq 0 499); do echo "$((i % 13)).$((i % 10)),-$((i % 5))"; done; } > "$T/n.csv"
./rswenc "$T/n.csv" -o "$T/n.rsw" --lossless && ./rswdec "$T/n.rsw" -o "$T/nb.csv" && cmp -s "$T/n.csv" "$T/nb.csv" && ok || bad "numbers-only CSV"
./rswdec tests/data/signal_rsl1.rsw -o "$T/r1.csv" && cmp -s tests/data/signal_rsl1.expected.csv "$T/r1.csv" && ok || bad "RSL1 layout"
# rswdec's options on signal files: --output and --bytes work; an unknown option, no output
# and a level the file lacks are usage errors (exit 1) that write nothing; --info alone exits 0
./rswdec "$T/d.rsw" --output "$T/o1.csv" && cmp -s "$T/d.csv" "$T/o1.csv" && ok || bad "rswdec --output"
./rswdec "$T/d.rsw" --bytes 300 -o "$T/o2.csv" 2>/dev/null; [ $? = 5 ] && [ -s "$T/o2.csv" ] && ok || bad "rswdec --bytes 300: exit 5, a partial output"
./rswdec "$T/d.rsw" --frobnicate -o "$T/o3.csv" 2>/dev/null; [ $? = 1 ] && [ ! -e "$T/o3.csv" ] && ok || bad "unknown rswdec option refused"
./rswdec "$T/d.rsw" 2>/dev/null; [ $? = 1 ] && ok || bad "rswdec without an output refused"
./rswdec "$T/dp.rsw" --level 9 -o "$T/o4.csv" 2> "$T/err"; [ $? = 1 ] && grep -q "levels 0\.\." "$T/err" && [ ! -e "$T/o4.csv" ] && ok || bad "a level the file lacks: exit 1 saying its levels"
./rswdec "$T/cut.rsw" --info > /dev/null 2>&1; [ $? = 0 ] && ok || bad "--info alone on a truncated file exits 0"
./rswenc "$T/s.csv" -o "$T/x.rsw" --lossless --max-error 0.05 2>/dev/null; [ $? = 1 ] && [ ! -e "$T/x.rsw" ] && ok || bad "--lossless with --max-error refused"
# values on a coarser grid than their decimals (halves written with three decimals): coded in
# steps of it (--info says so), lossless gives the same bytes, the bound holds in the file's units
{ echo "x,y"; for i in $(seq 0 399); do echo "$((i % 37)).$(( (i % 2) * 5 ))00,$((i / 3)).500"; done; } > "$T/h.csv"
./rswenc "$T/h.csv" -o "$T/h.rsw" --lossless && ./rswdec "$T/h.rsw" -o "$T/hb.csv" && cmp -s "$T/h.csv" "$T/hb.csv" \
  && ./rswdec "$T/h.rsw" --info | grep -q "coarser grid: steps of 500" && ok || bad "coarser grid: lossless, --info"
./rswenc "$T/h.csv" -o "$T/h2.rsw" --max-error 1.2 && ./rswdec "$T/h2.rsw" -o "$T/h2.csv" && \
  paste -d, "$T/h.csv" "$T/h2.csv" | awk -F, 'NR>1 { for (k = 1; k <= 2; k++) { d = $k - $(k+2); if (d < 0) d = -d; if (d > 1.2 + 1e-9) bad = 1 } } END { exit bad }' \
  && ok || bad "coarser grid: --max-error 1.2"
# --coords: orthonormal details (lossy default, or asked), the paper's; --info says which;
# lossless round trips in both; an unknown value is a usage error; orthonormal asked for data
# of more than 24 bits fails and writes nothing
./rswenc "$T/s.csv" -o "$T/co.rsw" --coords ortho && ./rswdec "$T/co.rsw" --info > "$T/info" \
  && grep -q "^coordinates: orthonormal" "$T/info" && ./rswdec "$T/co.rsw" -o "$T/co.csv" && [ -s "$T/co.csv" ] && ok || bad "--coords ortho: --info"
./rswenc "$T/s.csv" -o "$T/ca.rsw" -q 60 && ./rswdec "$T/ca.rsw" --info | grep -q "^coordinates: orthonormal" && ok || bad "lossy default: orthonormal"
./rswenc "$T/s.csv" -o "$T/cp.rsw" --coords paper && ./rswdec "$T/cp.rsw" --info | grep -q "^coordinates: paper's" && ok || bad "--coords paper: --info"
for c in ortho paper auto; do
  for m in pyramid auto; do
    ./rswenc "$T/s.csv" -o "$T/cl.rsw" --lossless --coords $c --method $m && ./rswdec "$T/cl.rsw" -o "$T/cl.csv" && cmp -s "$T/s.csv" "$T/cl.csv" \
      && ok || bad "--coords $c --method $m lossless"
  done
  ./rswenc "$T/c.csv" -o "$T/cc.rsw" --closed --filter dlg --coords $c --max-error 2 --method pyramid && ./rswdec "$T/cc.rsw" -o "$T/ccb.csv" \
    && paste -d, "$T/c.csv" "$T/ccb.csv" | awk -F, 'NR>1 { for (k = 1; k <= 2; k++) { d = $k - $(k+2); if (d < 0) d = -d; if (d > 2) bad = 1 } } END { exit bad }' \
    && ok || bad "--coords $c closed dlg curve --max-error 2"
done
./rswenc "$T/s.csv" -o "$T/clp.rsw" --lossless --coords ortho --method pyramid && ./rswdec "$T/clp.rsw" --info | grep -q "^coordinates: orthonormal" \
  && ./rswdec "$T/clp.rsw" -o "$T/clp1.csv" --level 1 && ok || bad "--coords ortho --method pyramid: --info, --level 1"
./rswenc "$T/c.csv" -o "$T/cco.rsw" --closed --coords ortho && ./rswdec "$T/cco.rsw" --info | grep -q "^coordinates: orthonormal" && ok || bad "curve --coords ortho: --info"
for c in bogus ORTHO ""; do
  rm -f "$T/x.rsw"; ./rswenc "$T/s.csv" -o "$T/x.rsw" --coords "$c" 2> "$T/err"; st=$?
  [ $st = 1 ] && [ -s "$T/err" ] && [ ! -e "$T/x.rsw" ] && ok || bad "--coords '$c': exit $st (want 1), output $([ -e "$T/x.rsw" ] && echo written || echo none)"
done
awk 'BEGIN { print "a"; for (i = 0; i < 200; i++) printf "%d\n", (i * i * 123457 + i * 7) % 4000000000 - 2000000000 }' > "$T/big.csv"
./rswenc "$T/big.csv" -o "$T/big.rsw" && ./rswdec "$T/big.rsw" --info | grep -q "^coordinates: paper's" && ok || bad "31-bit data: auto gives the paper's coordinates"
rm -f "$T/x.rsw"; ./rswenc "$T/big.csv" -o "$T/x.rsw" --coords ortho 2> "$T/err"; st=$?
[ $st != 0 ] && [ -s "$T/err" ] && [ ! -e "$T/x.rsw" ] && ok || bad "31-bit data --coords ortho: exit $st (want an error), output $([ -e "$T/x.rsw" ] && echo written || echo none)"
# help: the signal and curve options are listed
./rswenc --help > "$T/help" && grep -q -- "--max-distance" "$T/help" && grep -q -- "--curve" "$T/help" && ok || bad "rswenc --help lists --max-distance and --curve"
./rswdec --help | grep -q -- "--svg" && ok || bad "rswdec --help lists --svg"
# --max-distance D: fewer rows, the same comments and header, every original point within D
# (Euclidean) of the decoded polyline of its contour (closed: the last point joins the first)
within() {  # within D CLOSED ORIGINAL DECODED
  awk -F, -v D="$1" -v closed="$2" '
    function seg(px, py, ax, ay, bx, by,   ux, uy, L, t, ex, ey) {
      ux = bx - ax; uy = by - ay; L = ux * ux + uy * uy
      t = L > 0 ? ((px - ax) * ux + (py - ay) * uy) / L : 0
      if (t < 0) t = 0
      if (t > 1) t = 1
      ex = px - ax - t * ux; ey = py - ay - t * uy
      return sqrt(ex * ex + ey * ey)
    }
    FNR == 1 { f++; head = 0 }
    /^#/ { next }
    !head { head = 1; for (i = 1; i <= NF; i++) col[f, $i] = i; next }
    { k = col[f, "contour"] ? $col[f, "contour"] : 0 }
    f == 1 { n++; ox[n] = $col[1, "x"]; oy[n] = $col[1, "y"]; oc[n] = k; next }
    { m[k]++; qx[k, m[k]] = $col[2, "x"]; qy[k, m[k]] = $col[2, "y"]; rows++ }
    END {
      worst = 0
      for (i = 1; i <= n; i++) {
        k = oc[i]; M = m[k]; best = 1e300
        for (j = 1; j <= M; j++) {
          j2 = j < M ? j + 1 : (closed ? 1 : j)
          d = seg(ox[i], oy[i], qx[k, j], qy[k, j], qx[k, j2], qy[k, j2])
          if (d < best) best = d
        }
        if (best > worst) worst = best
      }
      printf "%d points, %d kept, largest distance %.4f\n", n, rows, worst
      exit !(rows > 0 && rows < n && worst <= D + 1e-9)
    }' "$3" "$4"
}
# two contours: an ellipse rounded to integers and a square traced point by point
{ echo "# generated: two contours"; echo "x,y,contour"
  awk 'BEGIN { for (i = 0; i < 240; i++) printf "%d,%d,0\n", 300 * cos(i * 0.0261799), 200 * sin(i * 0.0261799)
               for (i = 0; i < 100; i++) printf "%d,0,1\n", 1000 + i
               for (i = 0; i < 100; i++) printf "1100,%d,1\n", i
               for (i = 0; i < 100; i++) printf "%d,100,1\n", 1100 - i
               for (i = 0; i < 100; i++) printf "1000,%d,1\n", 100 - i }'; } > "$T/w.csv"
for mode in closed open; do
  flag=--closed; [ $mode = open ] && flag=--curve
  rm -f "$T/w.rsw" "$T/wb.csv"
  ./rswenc "$T/w.csv" $flag --max-distance 4 -o "$T/w.rsw" && ./rswdec "$T/w.rsw" -o "$T/wb.csv" \
    && [ "$(sed -n 1,2p "$T/w.csv")" = "$(sed -n 1,2p "$T/wb.csv")" ] \
    && within 4 $([ $mode = closed ] && echo 1 || echo 0) "$T/w.csv" "$T/wb.csv" > "$T/within" && ok \
    || bad "--max-distance 4, $mode contours: $(cat "$T/within" 2>/dev/null)"
done
H=/work/shared/corpus/curve/horse_outline.csv
if [ -f "$H" ]; then
  ./rswenc "$H" --curve --closed --max-distance 4 -o "$T/h.rsw" && ./rswdec "$T/h.rsw" -o "$T/h.csv" \
    && within 4 1 "$H" "$T/h.csv" > "$T/within" && ok || bad "--max-distance 4, horse outline: $(cat "$T/within" 2>/dev/null)"
fi
# --max-distance: curves only, instead of -q/--max-error/--lossless, a distance of a grid unit or more
for args in "--max-distance 4" "--closed --max-distance 4 --max-error 1" "--closed --max-distance 4 -q 50" \
            "--closed --lossless --max-distance 4" "--closed --max-distance 0" "--closed --max-distance -2" \
            "--closed --max-distance abc" "--closed --max-distance 4x" "--closed --max-distance 0.5"; do
  rm -f "$T/x.rsw"; ./rswenc "$T/w.csv" -o "$T/x.rsw" $args 2> "$T/err"; st=$?
  [ $st = 1 ] && [ -s "$T/err" ] && [ ! -e "$T/x.rsw" ] && ok || bad "rswenc $args: exit $st (want 1), output $([ -e "$T/x.rsw" ] && echo written || echo none)"
done
# malformed inputs: an error naming the problem, nothing written
printf 'a,b\n1,2\n3,x,5\n' > "$T/m1.csv"
printf 'a,b\n1,2\n3,\n' > "$T/m2.csv"
printf 'RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x03\x00\x01\x00' > "$T/m3.wav"
printf 'RIFF\x04\x00\x00\x00WAVE' > "$T/m4.wav"
for m in m1.csv m2.csv m3.wav m4.wav; do
  rm -f "$T/m.rsw"; ./rswenc "$T/$m" -o "$T/m.rsw" 2> "$T/err"; st=$?
  [ $st = 2 ] && [ -s "$T/err" ] && [ ! -e "$T/m.rsw" ] && ok || bad "malformed $m (exit $st: $(cat "$T/err"))"
done
echo "signal_cli_test: $pass passed, $fail failed"
[ $fail = 0 ]
