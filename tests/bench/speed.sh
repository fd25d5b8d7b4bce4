#!/bin/bash
# tests/bench/speed.sh - quick speed check of rsw against OpenJPEG and OpenJPH
# (issue 13), a few minutes on 2 cores.  Prints a Markdown report on stdout
# (also written to BENCH_OUT/speed/speed.md); progress on stderr.
#
# Image: the bench's 4096x4096 (16.8 MP) RGB mosaic of the corpus photos
# (run.sh's "large" image), cached in BENCH_OUT/speed, timed from a PPM in
# /dev/shm.  Decoders write PPM there.  Median of SPEED_RUNS runs.
#   rsw  -q Q (~1 bpp; searched once on the 2048x2048 top-left and cached),
#        --max-error 2, --lossless; each with --threads 1 and --threads 2
#   OpenJPEG  opj_compress -I -r R (R = 24 / rsw's bpp) -threads 1,
#        opj_decompress -threads 1; lossless opj_compress without -I
#   OpenJPH   ojph_compress -qstep S (S searched for rsw's bpp), -reversible
# Then the per-kernel table of build/tests/test_checkasm --bench (if built) and
# the time breakdown printed by rswenc -v / rswdec -v (if they print one).
#
# Environment:
#   RSWENC, RSWDEC     tools under test (default ./rswenc ./rswdec)
#   SPEED_RUNS=N       runs per measurement (default 3); a measurement whose
#                      first run takes over SPEED_LONG s (default 20) runs once
#   SPEED_QUICK=1      2048x2048 (4.2 MP) image
#   SPEED_IMAGE=PPM    time this RGB PPM instead of the mosaic
#   SPEED_RSW_Q=Q      skip the quality search
#   SPEED_PARTS=LIST   table,hooks (default both); hooks = checkasm + breakdown
#   SPEED_PIN=CPUS     pin the one-thread runs with taskset -c CPUS (default:
#                      not pinned, so a busy core can be avoided on a shared box)
#   CHECKASM=PATH      checkasm binary (default: build/tests/test_checkasm next to
#                      RSWDEC, then in this tree)
#   SPEED_MD=FILE      where the report goes (default BENCH_OUT/speed/speed.md)
#   SPEED_HLEVEL=N     Markdown heading level of the report (default 2)
#   BENCH_OUT, BENCH_DIR, BENCH_NO_INSTALL as in run.sh
set -u
BL_NAME=speed
. "$(dirname "${BASH_SOURCE[0]}")/benchlib.sh"
cd "$BL_ROOT" || exit 1

RSWENC=${RSWENC:-$BL_ROOT/rswenc}
RSWDEC=${RSWDEC:-$BL_ROOT/rswdec}
RUNS=${SPEED_RUNS:-3}
LONG=${SPEED_LONG:-20}
QUICK=${SPEED_QUICK:-0}
PARTS=${SPEED_PARTS:-table,hooks}
MD=${SPEED_MD:-$BENCH_OUT/speed/speed.md}
TSV=$BENCH_OUT/speed/speed.tsv
BD=  # set with the scratch directory
NOTES=()
note() { NOTES+=("$*"); bl_log "note: $*"; }

for t in "$RSWENC" "$RSWDEC"; do
    [ -x "$t" ] || { bl_log "$t not built (run make)"; exit 2; }
done
bl_peers opj_compress:libopenjp2-tools ojph_compress:openjph-tools /usr/bin/time:time \
    /usr/include/png.h:libpng-dev python3:python3-minimal
command -v python3 > /dev/null || { bl_log "python3 is required"; exit 2; }
bl_helper imgtool -lpng -lm || exit 2
bl_helper metrics -lpng -lm || exit 2
[ -x /usr/bin/time ] || note "/usr/bin/time missing: no peak RSS or CPU time"
HAVE_OPJ=0; bl_have opj_compress && bl_have opj_decompress && HAVE_OPJ=1
HAVE_OJPH=0; bl_have ojph_compress && bl_have ojph_expand && HAVE_OJPH=1
[ $HAVE_OPJ = 1 ] || note "OpenJPEG (opj_compress) not installed: no OpenJPEG rows and no ratios"
[ $HAVE_OJPH = 1 ] || note "OpenJPH (ojph_compress) not installed: no OpenJPH rows"
pkgver() { dpkg-query -W -f '${Version}' "$1" 2> /dev/null || echo '?'; }

# ---- scratch in /dev/shm, frozen copies of the tools ------------------------
S=$(bl_scratch $((200 << 20))) || { bl_log "no scratch directory with room"; exit 2; }
trap 'rm -rf "$S"' EXIT
BD=$S/breakdown
mkdir -p "$S/bin" "$BD"
cp "$RSWENC" "$S/bin/rswenc" && cp "$RSWDEC" "$S/bin/rswdec" || exit 2
RSW_ID="$(md5sum < "$RSWENC" | cut -c1-8)/$(md5sum < "$RSWDEC" | cut -c1-8)"
RSWENC_ORIG=$RSWENC RSWDEC_ORIG=$RSWDEC
RSWENC=$S/bin/rswenc RSWDEC=$S/bin/rswdec
THR_OPT=0
"$RSWENC" --help 2>&1 | grep -q -- '--threads' && "$RSWDEC" --help 2>&1 | grep -q -- '--threads' && THR_OPT=1
[ $THR_OPT = 1 ] || note "rswenc/rswdec have no --threads: rsw rows use the tools' default, no 2-thread rows"
rsw_thr() { [ $THR_OPT = 1 ] && echo "--threads $1"; }

LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
CPU=$(bl_cpu)
bl_log "CPU: $CPU, $(nproc) cores; load $LOAD0; scratch $S"

# ---- the image -----------------------------------------------------------------
if [ -n "${SPEED_IMAGE:-}" ]; then
    SRC=$SPEED_IMAGE
    IMGDESC="$(basename "$SRC")"
    IMGKEY=$(stat -c '%n %s %Y' "$SRC" | md5sum | cut -c1-12)
else
    LS=4096; [ "$QUICK" = 1 ] && LS=2048
    SRC=$(bl_mosaic_cached $LS $LS) || { bl_log "cannot build the mosaic"; exit 2; }
    bl_photos
    IMGDESC="mosaic of ${#BL_PHOTOS[@]} corpus photos (500x500 blocks, as run.sh's large image)"
    IMGKEY=$(cat "$SRC.key")
fi
cp "$SRC" "$S/in.ppm" || exit 2
read -r W H < <(bl_ppm_size "$S/in.ppm")
[ -n "${W:-}" ] || { bl_log "$SRC is not a binary PPM"; exit 2; }
NPIX=$((W * H))
MP=$(awk -v n=$NPIX 'BEGIN{printf "%.1f", n / 1e6}')

# ---- one measurement: encode RUNS times, decode RUNS times -------------------
# mcase CODEC MODE PARAM THREADS  (PARAM: qN, e2, ll, rR, sS)
enc_cmd() { # CODEC PARAM THREADS OUT
    local c=$1 p=$2 t=$3 o=$4
    case $c in
    rsw)
        local a
        case $p in q*) a="-q ${p#q}" ;; e*) a="--max-error ${p#e}" ;; ll) a=--lossless ;; esac
        # shellcheck disable=SC2086
        echo "$RSWENC" "$S/in.ppm" -o "$o" $a $(rsw_thr "$t") ;;
    opj)
        case $p in r*) echo opj_compress -i "$S/in.ppm" -o "$o" -I -r "${p#r}" -threads 1 ;;
            ll) echo opj_compress -i "$S/in.ppm" -o "$o" -threads 1 ;; esac ;;
    ojph)
        case $p in s*) echo ojph_compress -i "$S/in.ppm" -o "$o" -qstep "${p#s}" ;;
            ll) echo ojph_compress -i "$S/in.ppm" -o "$o" -reversible true ;; esac ;;
    esac
}
dec_cmd() { # CODEC FILE THREADS OUT
    case $1 in
    rsw) echo "$RSWDEC" "$2" -o "$4" $(rsw_thr "$3") ;;
    opj) echo opj_decompress -i "$2" -o "$4" -threads 1 ;;
    ojph) echo ojph_expand -i "$2" -o "$4" ;;
    esac
}
ext_of() { case $1 in rsw) echo rsw ;; opj) echo j2k ;; ojph) echo j2c ;; esac; }
pin_for() { [ "$1" = 1 ] && echo "${SPEED_PIN:-}"; }

# timeloop LABEL PIN CMD... -> LW (walls, comma list), LC (cpu), LR (max RSS KiB); 1 on failure
timeloop() {
    local label=$1 pin=$2; shift 2
    local i w=() c=() r=0
    for ((i = 1; i <= RUNS; i++)); do
        if ! BL_PIN=$pin bl_run "$S/run" "$@"; then
            note "$label failed (exit $TM_RC): $(grep -v '^Command exited' "$S/run.err" | head -c 300 | tr '\n' ' ')"
            return 1
        fi
        w+=("$TM_WALL"); c+=("${TM_CPU:-NA}")
        [ -n "$TM_RSS" ] && [ "$TM_RSS" -gt $r ] && r=$TM_RSS
        awk -v t="$TM_WALL" -v l="$LONG" 'BEGIN{exit !(t > l)}' && break
    done
    LW=$(IFS=,; echo "${w[*]}") LC=$(IFS=,; echo "${c[*]}") LR=$r
    bl_log "  $label: ${LW//,/ } s"
}

mcase() {
    local c=$1 mode=$2 p=$3 t=$4 ext; ext=$(ext_of "$c")
    local f=$S/$c.$mode.t$t.$ext
    bl_log "$c $mode $p, $t thread(s)"
    rm -f "$f"
    # shellcheck disable=SC2046
    if ! timeloop "$c $mode encode" "$(pin_for "$t")" $(enc_cmd "$c" "$p" "$t" "$f") || [ ! -s "$f" ]; then
        printf '%s\t%s\t%s\t%s\t%s\tFAIL_enc\n' "$c" "$mode" "$p" "$t" "$NPIX" >> "$TSV.$$"; return 1
    fi
    local ew=$LW ec=$LC er=$LR bytes; bytes=$(stat -c %s "$f")
    rm -f "$S/dec.ppm"
    # shellcheck disable=SC2046
    if ! timeloop "$c $mode decode" "$(pin_for "$t")" $(dec_cmd "$c" "$f" "$t" "$S/dec.ppm") || [ ! -s "$S/dec.ppm" ]; then
        printf '%s\t%s\t%s\t%s\t%s\tFAIL_dec\t%s\n' "$c" "$mode" "$p" "$t" "$NPIX" "$bytes" >> "$TSV.$$"; return 1
    fi
    local m psy=NA mx=NA
    if m=$("$BENCH_BIN/metrics" "$S/in.ppm" "$S/dec.ppm" 2> /dev/null); then
        psy=$(sed -n 's/.*psnr_y=\([^ ]*\).*/\1/p' <<< "$m"); mx=$(sed -n 's/.*maxerr=\([^ ]*\).*/\1/p' <<< "$m")
    fi
    rm -f "$S/dec.ppm"
    printf '%s\t%s\t%s\t%s\t%s\tok\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$c" "$mode" "$p" "$t" "$NPIX" \
        "$bytes" "$psy" "$mx" "$ew" "$ec" "$er" "$LW" "$LC" "$LR" >> "$TSV.$$"
    LASTBPP=$(bl_bpp "$f" $NPIX)
}

# ojph_qstep TARGET_BPP: log bisection on the image itself (OpenJPH is fast), cached
ojph_qstep() {
    local target=$1 cache
    cache=$BENCH_OUT/speed/ojph_s.$IMGKEY.$(pkgver openjph-tools).$(awk -v t="$target" 'BEGIN{printf "%.2f", t}')
    [ -s "$cache" ] && { cat "$cache"; return; }
    local lo=0.0005 hi=0.5 mid b best= bestd= d it
    for ((it = 0; it < 10; it++)); do
        mid=$(awk -v a=$lo -v b=$hi 'BEGIN{printf "%.5g", sqrt(a * b)}')
        ojph_compress -i "$S/in.ppm" -o "$S/probe.j2c" -qstep "$mid" > /dev/null 2>&1 || return 1
        b=$(bl_bpp "$S/probe.j2c" $NPIX)
        d=$(awk -v b="$b" -v t="$target" 'BEGIN{d = b - t; print d < 0 ? -d : d}')
        if [ -z "$best" ] || awk -v d="$d" -v e="$bestd" 'BEGIN{exit !(d < e)}'; then best=$mid bestd=$d; fi
        if awk -v b="$b" -v t="$target" 'BEGIN{exit !(b > t)}'; then lo=$mid; else hi=$mid; fi
    done
    rm -f "$S/probe.j2c"
    echo "$best" > "$cache"; echo "$best"
}

Q=
if [[ ,$PARTS, == *,table,* ]] || [[ ,$PARTS, == *,hooks,* ]]; then
    Q=${SPEED_RSW_Q:-}
    [ -n "$Q" ] || Q=$(bl_rsw_q 1.0)
    Q=${Q#q}
    [ -n "$Q" ] || { note "rsw quality search failed; using -q 75"; Q=75; }
fi

OPJ_R= OJPH_S=
if [[ ,$PARTS, == *,table,* ]]; then
    : > "$TSV.$$"
    LASTBPP=
    mcase rsw lossy "q$Q" 1
    RSWBPP=${LASTBPP:-1}
    [ $THR_OPT = 1 ] && mcase rsw lossy "q$Q" 2
    if [ $HAVE_OPJ = 1 ]; then
        OPJ_R=$(awk -v b="$RSWBPP" 'BEGIN{printf "%.4f", 24 / b}')
        mcase opj lossy "r$OPJ_R" 1
    fi
    if [ $HAVE_OJPH = 1 ]; then
        bl_log "OpenJPH: searching -qstep for $RSWBPP bpp"
        OJPH_S=$(ojph_qstep "$RSWBPP") && mcase ojph lossy "s$OJPH_S" 1
    fi
    mcase rsw maxerr2 e2 1
    [ $THR_OPT = 1 ] && mcase rsw maxerr2 e2 2
    mcase rsw lossless ll 1
    [ $THR_OPT = 1 ] && mcase rsw lossless ll 2
    [ $HAVE_OPJ = 1 ] && mcase opj lossless ll 1
    [ $HAVE_OJPH = 1 ] && mcase ojph lossless ll 1
    mv "$TSV.$$" "$TSV"
fi

# ---- hooks: checkasm --bench, -v time breakdowns -------------------------------
CA_OUT=$S/checkasm.txt CA_RC=
if [[ ,$PARTS, == *,hooks,* ]]; then
    CA= CA_LOOKED=
    if [ -n "${CHECKASM:-}" ]; then cands=("$CHECKASM")
    else cands=("$(dirname "$RSWDEC_ORIG")/build/tests/test_checkasm" "$BL_ROOT/build/tests/test_checkasm"); fi
    for c in "${cands[@]}"; do
        [[ ", $CA_LOOKED, " == *", $c, "* ]] && continue
        CA_LOOKED="${CA_LOOKED:+$CA_LOOKED, }$c"
        [ -x "$c" ] && [ -f "$c" ] && { CA=$c; break; }
    done
    export CA_LOOKED
    if [ -n "$CA" ]; then
        bl_log "running $CA --bench"
        timeout "${SPEED_CHECKASM_TIMEOUT:-900}" "$CA" --bench > "$CA_OUT" 2>&1 < /dev/null
        CA_RC=$?
        cp "$CA_OUT" "$BENCH_OUT/speed/checkasm.txt"
    fi
    # breakdowns: 1-thread runs with -v (not timed again; output parsed by speedfmt.py)
    bl_log "rswenc/rswdec -v breakdown runs"
    { echo "#label: rswenc -q $Q, 1 thread"
      # shellcheck disable=SC2046
      "$RSWENC" "$S/in.ppm" -o "$S/bd.rsw" -q "$Q" $(rsw_thr 1) -v < /dev/null 2>&1 > /dev/null; } > "$BD/1-enc-lossy.txt"
    k=2
    for mode in lossy maxerr2 lossless; do
        f=$S/rsw.$mode.t1.rsw
        [ $mode = lossy ] && [ ! -s "$f" ] && f=$S/bd.rsw
        [ -s "$f" ] || continue
        { echo "#label: rswdec ($mode file), 1 thread"
          # shellcheck disable=SC2046
          "$RSWDEC" "$f" -o "$S/dec.ppm" $(rsw_thr 1) -v < /dev/null 2>&1 > /dev/null; } > "$BD/$k-dec-$mode.txt"
        k=$((k + 1))
        rm -f "$S/dec.ppm"
    done
fi

LOAD1=$(cut -d' ' -f1-3 /proc/loadavg)
# ---- report --------------------------------------------------------------------
HL=$(printf '#%.0s' $(seq "${SPEED_HLEVEL:-2}"))
export SPEED_HLEVEL=${SPEED_HLEVEL:-2} SPEED_RUNS=$RUNS
{
    if [[ ,$PARTS, == *,table,* ]]; then echo "$HL rsw speed (tests/bench/speed.sh)"
    else echo "$HL rsw per-kernel figures and time breakdown (tests/bench/speed.sh)"; fi
    echo
    echo "- CPU: $CPU, $(nproc) cores (nproc); load average $LOAD0 at start, $LOAD1 at the end"
    echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); rsw binaries $RSWENC_ORIG, $RSWDEC_ORIG (md5 $RSW_ID)"
    echo "- image: ${W}x$H RGB 8-bit ($MP MP), $IMGDESC; PPM in $(dirname "$S"), decoders write PPM there"
    if [[ ,$PARTS, == *,table,* ]]; then
        echo "- median of $RUNS run(s) (one run when the first took over $LONG s: marked \\*); wall time;" \
            "one-thread runs $([ -n "${SPEED_PIN:-}" ] && echo "pinned to CPU $SPEED_PIN" || echo "not pinned"); peak RSS from /usr/bin/time -v (max over the runs)"
        echo "- rsw \`-q $Q\` (~1 bpp on the 2048x2048 search image), \`--max-error 2\`, \`--lossless\`;" \
            "OpenJPEG $(pkgver libopenjp2-tools) \`opj_compress -I -r ${OPJ_R:-R} -threads 1\` (same bpp as rsw)," \
            "lossless without -I, \`opj_decompress -threads 1\`; OpenJPH $(pkgver openjph-tools) \`-qstep ${OJPH_S:-S}\` (searched for rsw's bpp), lossless \`-reversible true\`"
    else
        echo "- rsw \`-q $Q\`"
    fi
    echo
    if [[ ,$PARTS, == *,table,* ]]; then
        python3 "$BL_HERE/speedfmt.py" table "$TSV"
    fi
    if [[ ,$PARTS, == *,hooks,* ]]; then
        python3 "$BL_HERE/speedfmt.py" checkasm "${CA:-}" "$CA_OUT" "${CA_RC:-}"
        python3 "$BL_HERE/speedfmt.py" breakdown "$BD"
    fi
    if [ ${#NOTES[@]} -gt 0 ]; then
        echo "Notes:"; echo
        for n in "${NOTES[@]}"; do echo "- $n"; done
        echo
    fi
} > "$MD.$$"
mv "$MD.$$" "$MD"
cat "$MD"
