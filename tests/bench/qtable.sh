#!/usr/bin/env bash
# qtable.sh - rsw at -q 30/50/75/90 next to OpenJPEG at the same bpp, per
# image of the given corpus classes (default photo and gray).  Prints a
# Markdown table.  Usage: bash tests/bench/qtable.sh [CORPUS_DIR] [classes...]
# Needs ./rswenc ./rswdec (make), opj_compress/opj_decompress and the bench's
# metrics tool (built by tests/bench/run.sh into build/bench/bin).
set -u
cd "$(dirname "$0")/../.." || exit 2
CORPUS=${1:-../shared/corpus}; shift || true
CLASSES=${*:-photo gray}
M=build/bench/bin/metrics
[ -x "$M" ] || { mkdir -p build/bench/bin && cc -O2 -o "$M" tests/bench/metrics.c -lpng -lm -lz || exit 2; }
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
now() { date +%s.%N; }
echo "| class | image | q | rsw bpp | rsw PSNR | rsw PSNR-Y | enc s | dec s | OpenJPEG bpp | OpenJPEG PSNR | OpenJPEG PSNR-Y | enc s | dec s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for cls in $CLASSES; do
  for img in "$CORPUS/$cls"/*.png; do
    [ -f "$img" ] || continue
    name=$(basename "$img" .png)
    # a metadata-free PNM of the image for both codecs (alpha kept)
    ./rswenc --lossless --strip "$img" -o "$W/l.rsw" 2>/dev/null || continue
    ./rswdec "$W/l.rsw" -o "$W/src.pnm" 2>/dev/null
    ./rswdec "$W/l.rsw" -o "$W/src.png" 2>/dev/null
    read -r w h c <<<"$(head -c 200 "$W/src.pnm" | tr '\n' ' ' | awk '{ if ($1=="P7") { for(i=1;i<=NF;i++){ if($i=="WIDTH")w=$(i+1); if($i=="HEIGHT")h=$(i+1); if($i=="DEPTH")c=$(i+1)}; print w,h,c } else print $2,$3,($1=="P5"?1:3) }')"
    for q in 30 50 75 90; do
      t0=$(now); ./rswenc "$W/src.pnm" -o "$W/a.rsw" -q $q --threads 1 2>/dev/null; t1=$(now)
      ./rswdec "$W/a.rsw" -o "$W/a.pnm" --threads 1 2>/dev/null; t2=$(now)
      b=$(stat -c %s "$W/a.rsw")
      bpp=$(awk -v b="$b" -v w="$w" -v h="$h" 'BEGIN{printf "%.4f", 8*b/(w*h)}')
      rm=$($M "$W/src.png" "$W/a.pnm")
      rp=$(echo "$rm" | tr ' ' '\n' | sed -n 's/^psnr=//p'); ry=$(echo "$rm" | tr ' ' '\n' | sed -n 's/^psnr_y=//p')
      ratio=$(awk -v bpp="$bpp" -v c="$c" 'BEGIN{printf "%.4f", 8*c/bpp}')
      t3=$(now); opj_compress -i "$W/src.pnm" -o "$W/a.j2k" -I -r "$ratio" >/dev/null 2>&1; t4=$(now)
      opj_decompress -i "$W/a.j2k" -o "$W/b.pnm" >/dev/null 2>&1; t5=$(now)
      jb=$(stat -c %s "$W/a.j2k" 2>/dev/null || echo 0)
      jbpp=$(awk -v b="$jb" -v w="$w" -v h="$h" 'BEGIN{printf "%.4f", 8*b/(w*h)}')
      jm=$($M "$W/src.png" "$W/b.pnm" 2>/dev/null)
      jp=$(echo "$jm" | tr ' ' '\n' | sed -n 's/^psnr=//p'); jy=$(echo "$jm" | tr ' ' '\n' | sed -n 's/^psnr_y=//p')
      awk -v a="$cls" -v n="$name" -v q=$q -v bpp="$bpp" -v rp="$rp" -v ry="$ry" -v t0="$t0" -v t1="$t1" -v t2="$t2" \
          -v jbpp="$jbpp" -v jp="$jp" -v jy="$jy" -v t3="$t3" -v t4="$t4" -v t5="$t5" \
          'BEGIN{printf "| %s | %s | %d | %s | %.2f | %.2f | %.3f | %.3f | %s | %.2f | %.2f | %.3f | %.3f |\n", a,n,q,bpp,rp,ry,t1-t0,t2-t1,jbpp,jp,jy,t4-t3,t5-t4}'
    done
  done
done
