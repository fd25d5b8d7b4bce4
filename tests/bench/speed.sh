#!/bin/bash
# tests/bench/speed.sh - quick speed check of rsw against OpenJPEG and OpenJPH
# (issue 13), a few minutes on 2 cores.  Prints a Markdown report on stdout
# (also written to BENCH_OUT/speed/speed.md); progress on stderr.
#
# Image: the bench's 4096x4096 (16.8 MP) RGB mosaic of the corpus photos
# (run.sh's "large" image), cached in BENCH_OUT/speed, timed from a PPM in
# /dev/shm.  Decoders write PPM there.  A first pass runs every case's encode
# and decode once (the files, bpp, metrics; not timed into the medians), then
# SPEED_RUNS rounds each time every case's encode and then decode once, the
# cases in the same order each round, so that the machine's speed drift hits
# all cases alike; the table gives the median of each case's round times.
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
#   SPEED_RUNS=N       timed rounds (default 3); a measurement (a case's encode
#                      or decode) whose first-pass run takes over SPEED_LONG s
#                      (default 20) is not run again: that run is its one sample
#                      (and one whose round run takes over SPEED_LONG s is not
#                      run in the later rounds)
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
[[ $RUNS =~ ^[1-9][0-9]*$ ]] || { bl_log "SPEED_RUNS=$RUNS: not a positive integer"; exit 2; }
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

# ---- the cases: a first pass, then RUNS interleaved rounds ---------------------
# pcase CODEC MODE PARAM THREADS  (PARAM: qN, e2, ll, rR, sS) adds a case and runs
# its encode and decode once (the first pass: makes and checks the file, the bpp
# and the metrics); then rounds() times every case that passed, one encode and
# one decode per case per round, the cases in the same order each round.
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
over_long() { awk -v t="$1" -v l="$LONG" 'BEGIN{exit !(t > l)}'; }
since() { awk -v u=$(( $(bl_usec "$EPOCHREALTIME") - $(bl_usec "$1") )) 'BEGIN{printf "%.1f", u / 1e6}'; } # T0 -> s

# Per case K (0, 1, ... in table order): codec, mode, param, threads, file, status
# (ok, FAIL_enc, FAIL_dec), bytes, PSNR-Y, max error; per "K.enc" / "K.dec": the
# timed samples (walls, CPU s: comma lists), the max RSS (KiB) over all its runs,
# and NOMORE (set: no more timed runs, the LONG rule).
CC=() CM=() CP=() CT=() CF=() CS=() CB=() CPSY=() CMX=()
declare -A SW=() SC=() SR=() NOMORE=()

# onerun K enc|dec: one run of case K's encode (writes its file) or decode (writes
# $S/dec.ppm) under bl_run; 1, with a note, when it fails or writes nothing
onerun() {
    local k=$1 w=$2 out label
    label="${CC[k]} ${CM[k]} $([ "$w" = enc ] && echo encode || echo decode), ${CT[k]} thread(s)"
    if [ "$w" = enc ]; then out=${CF[k]}; else out=$S/dec.ppm; fi
    rm -f "$out"
    # shellcheck disable=SC2046
    if [ "$w" = enc ]; then set -- $(enc_cmd "${CC[k]}" "${CP[k]}" "${CT[k]}" "$out")
    else set -- $(dec_cmd "${CC[k]}" "${CF[k]}" "${CT[k]}" "$out"); fi
    if ! BL_PIN=$(pin_for "${CT[k]}") bl_run "$S/run" "$@"; then
        note "$label failed (exit $TM_RC): $(grep -v '^Command exited' "$S/run.err" | head -c 300 | tr '\n' ' ')"
        return 1
    fi
    [ -s "$out" ] || { note "$label wrote no output"; return 1; }
    [ -n "$TM_RSS" ] && [ "$TM_RSS" -gt "${SR[$k.$w]:-0}" ] && SR[$k.$w]=$TM_RSS
    return 0
}
keep() { # K enc|dec: the last run is a sample
    SW[$1.$2]=${SW[$1.$2]:+${SW[$1.$2]},}$TM_WALL
    SC[$1.$2]=${SC[$1.$2]:+${SC[$1.$2]},}${TM_CPU:-NA}
}

pcase() {
    local c=$1 mode=$2 p=$3 t=$4 k=${#CC[@]} w m
    CC+=("$c") CM+=("$mode") CP+=("$p") CT+=("$t") CF+=("$S/$c.$mode.t$t.$(ext_of "$c")")
    CS+=(ok) CB+=("") CPSY+=(NA) CMX+=(NA)
    bl_log "$c $mode $p, $t thread(s): first pass"
    for w in enc dec; do
        onerun "$k" $w || { CS[k]=FAIL_$w; rm -f "$S/dec.ppm"; return 1; }
        [ $w = enc ] && CB[k]=$(stat -c %s "${CF[k]}")
        # the LONG rule: over LONG s, the first run is the measurement's one sample
        if over_long "$TM_WALL"; then keep "$k" $w; NOMORE[$k.$w]=1; bl_log "  $w $TM_WALL s (over $LONG s: no more runs)"
        else bl_log "  $w $TM_WALL s"; fi
    done
    if m=$("$BENCH_BIN/metrics" "$S/in.ppm" "$S/dec.ppm" 2> /dev/null); then
        CPSY[k]=$(sed -n 's/.*psnr_y=\([^ ]*\).*/\1/p' <<< "$m"); CMX[k]=$(sed -n 's/.*maxerr=\([^ ]*\).*/\1/p' <<< "$m")
    fi
    rm -f "$S/dec.ppm"
    LASTBPP=$(bl_bpp "${CF[k]}" $NPIX)
}

rounds() {
    local r k w t0 line
    for ((r = 1; r <= RUNS; r++)); do
        t0=$EPOCHREALTIME
        for ((k = 0; k < ${#CC[@]}; k++)); do
            [ "${CS[k]}" = ok ] || continue
            line=
            for w in enc dec; do
                [ -n "${NOMORE[$k.$w]:-}" ] && continue
                onerun "$k" $w || { CS[k]=FAIL_$w; line+=" $w failed"; break; }
                keep "$k" $w
                [ $w = enc ] && [ "$(stat -c %s "${CF[k]}")" != "${CB[k]}" ] &&
                    note "${CC[k]} ${CM[k]}, ${CT[k]} thread(s): round $r's file has $(stat -c %s "${CF[k]}") bytes, the first pass's ${CB[k]}"
                over_long "$TM_WALL" && NOMORE[$k.$w]=1
                line+=" $w $TM_WALL s"
            done
            rm -f "$S/dec.ppm"
            [ -n "$line" ] && bl_log "round $r/$RUNS ${CC[k]} ${CM[k]}, ${CT[k]} thread(s):$line"
        done
        bl_log "round $r/$RUNS took $(since "$t0") s"
    done
}

write_tsv() {
    local k
    for ((k = 0; k < ${#CC[@]}; k++)); do
        case ${CS[k]} in
        FAIL_enc) printf '%s\t%s\t%s\t%s\t%s\tFAIL_enc\n' "${CC[k]}" "${CM[k]}" "${CP[k]}" "${CT[k]}" "$NPIX" ;;
        FAIL_dec) printf '%s\t%s\t%s\t%s\t%s\tFAIL_dec\t%s\n' "${CC[k]}" "${CM[k]}" "${CP[k]}" "${CT[k]}" "$NPIX" "${CB[k]}" ;;
        *) printf '%s\t%s\t%s\t%s\t%s\tok\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "${CC[k]}" "${CM[k]}" "${CP[k]}" "${CT[k]}" "$NPIX" \
               "${CB[k]}" "${CPSY[k]}" "${CMX[k]}" "${SW[$k.enc]:-}" "${SC[$k.enc]:-}" "${SR[$k.enc]:-0}" \
               "${SW[$k.dec]:-}" "${SC[$k.dec]:-}" "${SR[$k.dec]:-0}" ;;
        esac
    done > "$TSV.$$"
    mv "$TSV.$$" "$TSV"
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
    LASTBPP=
    T0=$EPOCHREALTIME
    pcase rsw lossy "q$Q" 1
    RSWBPP=${LASTBPP:-1}
    [ $THR_OPT = 1 ] && pcase rsw lossy "q$Q" 2
    if [ $HAVE_OPJ = 1 ]; then
        OPJ_R=$(awk -v b="$RSWBPP" 'BEGIN{printf "%.4f", 24 / b}')
        pcase opj lossy "r$OPJ_R" 1
    fi
    if [ $HAVE_OJPH = 1 ]; then
        bl_log "OpenJPH: searching -qstep for $RSWBPP bpp"
        OJPH_S=$(ojph_qstep "$RSWBPP") && pcase ojph lossy "s$OJPH_S" 1
    fi
    pcase rsw maxerr2 e2 1
    [ $THR_OPT = 1 ] && pcase rsw maxerr2 e2 2
    pcase rsw lossless ll 1
    [ $THR_OPT = 1 ] && pcase rsw lossless ll 2
    [ $HAVE_OPJ = 1 ] && pcase opj lossless ll 1
    [ $HAVE_OJPH = 1 ] && pcase ojph lossless ll 1
    bl_log "first pass took $(since "$T0") s; $RUNS timed round(s)"
    rounds
    write_tsv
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
        echo "- median of $RUNS run(s) interleaved in rounds (after a first pass that makes and checks the files," \
            "each round times every case's encode and then decode once, in table order, so that the machine's speed drift hits all rows alike;" \
            "a measurement whose first-pass run took over $LONG s has that one run only: marked \\*); wall time;" \
            "one-thread runs $([ -n "${SPEED_PIN:-}" ] && echo "pinned to CPU $SPEED_PIN" || echo "not pinned"); peak RSS from /usr/bin/time -v (max over the runs, first pass included)"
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
