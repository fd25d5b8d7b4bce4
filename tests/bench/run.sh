#!/bin/bash
# tests/bench/run.sh - rsw benchmark against its peers (`make bench`).
#
# Sections: rate-distortion sweep per image class with BD-rate vs OpenJPEG,
# lossless / near-lossless table, speed and peak memory on a >= 16 MP image,
# progressive decoding (bytes and time per pyramid level), tile seams,
# signals and curves (signal.sh, appended as the last section).
# Output: tests/bench/RESULTS.md, tests/bench/rd_<class>.png and
# tests/bench/curve_levels.svg; all
# intermediate files under build/bench/.
#
# Environment:
#   BENCH_DIR=DIR        corpus (default ../shared/corpus): DIR/<class>/*.png
#   BENCH_QUICK=1        few images and sweep points, 2048x2048 large image
#   BENCH_SKIP_SPEED=1   no speed/memory and no progressive timing section
#   BENCH_SPEED_RUNS=N   timed rounds of the speed table (default 3): after a
#                        first pass that runs every row's encode and decode
#                        once (files, bpp, metrics; not timed into the
#                        medians), N rounds each time every row's encode and
#                        then decode once, in table order, so that the
#                        machine's speed drift hits all rows alike; median of
#                        the rounds.  A measurement whose first-pass run takes
#                        over 20 s has that run as its one sample (and one
#                        whose round run does is not run in later rounds)
#   BENCH_SPEED_PAIRS=N  pairs of one-thread decodes (OpenJPEG, then rsw) for the
#                        issue-13 ratios (default 9; encodes (N + 1) / 2, at least 3)
#   BENCH_SKIP_MEMORY=1  no memory.sh section (big-image peak RSS)
#   BENCH_HUGE=1         memory.sh also on 16384^2 and 32768^2 (3 GiB) images
#   BENCH_SKIP_SIGNAL=1  no signals-and-curves section (signal.sh, issue 16;
#                        it skips itself without ../shared/corpus/signal|curve)
#   BENCH_ONLY="PART..." run only these sections (rd ll speed memory prog seam
#                        signal), e.g. BENCH_ONLY=ll: the lossless section
#                        alone; the report then goes to BENCH_OUT/RESULTS.<parts>.md
#                        unless BENCH_RESULTS is set (RESULTS.md stays whole)
#   CHECKASM=PATH        checkasm binary for the per-kernel table
#                        (default build/tests/test_checkasm, if built)
#   BENCH_JOBS=N         parallel jobs in the sweeps (default: nproc)
#   BENCH_FRESH=1        ignore cached results (peers' and rsw's results are
#                        cached by tool version + image; rsw's by binary hash)
#   BENCH_NO_INSTALL=1   do not apt-get missing peers
#   BENCH_OUT=DIR        intermediate directory (default build/bench)
#   BENCH_RESULTS=FILE   report path (default tests/bench/RESULTS.md)
#   RSWENC, RSWDEC       tools under test (default ./rswenc ./rswdec)
#
# Every failing command is reported (and listed in RESULTS.md) but never
# aborts the run; a missing peer is skipped with a note.
set -u
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
cd "$ROOT" || exit 1

export BENCH_OUT=${BENCH_OUT:-build/bench}
mkdir -p "$BENCH_OUT" || exit 1
export BENCH_OUT=$(cd "$BENCH_OUT" && pwd)
export BENCH_BIN=$BENCH_OUT/bin
export RSWENC=${RSWENC:-$ROOT/rswenc}
export RSWDEC=${RSWDEC:-$ROOT/rswdec}
RSW_TREE=$(cd "$(dirname "$RSWDEC")" 2> /dev/null && pwd || echo "$ROOT") # for build/tests/test_checkasm
export CODECS_SH=$HERE/codecs.sh
export FAILLOG=$BENCH_OUT/failures.log
export NOTES=$BENCH_OUT/notes.txt
QUICK=${BENCH_QUICK:-0}
[ "$QUICK" = 0 ] || QUICK=1
NJOBS=${BENCH_JOBS:-$(nproc 2>/dev/null || echo 2)}
SPEED_RUNS=${BENCH_SPEED_RUNS:-3}
[[ $SPEED_RUNS =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: BENCH_SPEED_RUNS=$SPEED_RUNS: not a positive integer" >&2; exit 2; }
SPEED_PAIRS=${BENCH_SPEED_PAIRS:-9}
[[ $SPEED_PAIRS =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: BENCH_SPEED_PAIRS=$SPEED_PAIRS: not a positive integer" >&2; exit 2; }
BENCH_ONLY=$(echo ${BENCH_ONLY:-}) # trimmed, single spaces
for p in $BENCH_ONLY; do
    case $p in rd|ll|speed|memory|prog|seam|signal) ;;
        *) echo "run.sh: unknown part '$p' in BENCH_ONLY (rd ll speed memory prog seam signal)" >&2; exit 2 ;;
    esac
done
want() { [ -z "$BENCH_ONLY" ] || [[ " $BENCH_ONLY " == *" $1 "* ]]; } # want PART
if [ -n "$BENCH_ONLY" ]; then
    RESULTS_MD=${BENCH_RESULTS:-$BENCH_OUT/RESULTS.${BENCH_ONLY// /-}.md}
else
    RESULTS_MD=${BENCH_RESULTS:-$HERE/RESULTS.md}
fi

log() { printf '[bench %s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }
note() { printf '%s\n' "$*" >> "$NOTES"; log "note: $*"; }
fail() { printf '%s\n' "$*" >> "$FAILLOG"; log "FAILED: $*"; }
export -f log note fail

usec() { local t=${1/./}; echo $((10#$t)); } # EPOCHREALTIME -> microseconds

# ======================================================================
# Job entry points (run by xargs in child shells)
# ======================================================================

# Result cache: BENCH_OUT/cache/SET/CODEC.VKEY[.RDFMT]/CLASS.NAME.KEY/PARAM.tsv.
# The rd set's directories carry RD_FMT, the layout of its result lines
# (bump it when metrics' output or rdjob's line changes, so that old lines
# are recomputed): m2 = 14 fields, psnr_611 (issue 15) after W H; the ll
# set needs only maxerr and W H and keeps its older entries.
RD_FMT=m2
cache_file() { # SET CLASS NAME CODEC PARAM
    local set=$1 class=$2 name=$3 codec=$4 param=$5
    local dir=img; [ "$set" = ll ] && dir=orig
    local key; key=$(cat "$BENCH_OUT/$dir/$class/$name.key" 2>/dev/null || echo nokey)
    local vkey; vkey=$(cat "$BENCH_OUT/vkey/$codec" 2>/dev/null || echo nover)
    [ "$set" = rd ] && vkey=$vkey.$RD_FMT
    echo "$BENCH_OUT/cache/$set/$codec.$vkey/$class.$name.$key/$param.tsv"
}

# rdjob SET CLASS NAME CODEC PARAM
#   SET rd: prepared lossy inputs (BENCH_OUT/img), SET ll: originals
#   (BENCH_OUT/orig).  Appends nothing on success except the result file;
#   failures go to FAILLOG and a FAIL line.
rdjob() {
    local set=$1 class=$2 name=$3 codec=$4 param=$5
    local dir=img; [ "$set" = ll ] && dir=orig
    local base=$BENCH_OUT/$dir/$class/$name
    local res; res=$(cache_file "$@")
    if [ -s "$res" ] && [ "${BENCH_FRESH:-0}" != 1 ]; then return 0; fi
    mkdir -p "$(dirname "$res")"
    local W H C BD
    read -r W H C BD < "$base.info"
    local cparam=$param
    if [ "$codec" = opj ] && [ "${param#b}" != "$param" ]; then
        # target bpp -> compression ratio of the raw samples
        cparam=r$(awk -v b="${param#b}" -v c="$C" -v d="$BD" 'BEGIN{printf "%.4f", c*d/b}')
    fi
    local tmp; tmp=$(mktemp -d "$BENCH_OUT/tmp/job.XXXXXX")
    local ext; ext=$(bash "$CODECS_SH" ext "$codec")
    local tag="[$set] $codec $param $class/$name"
    local line
    if ! bash "$CODECS_SH" enc "$codec" "$cparam" "$base" "$tmp/enc.$ext" 1 2> "$tmp/err" || [ ! -s "$tmp/enc.$ext" ]; then
        fail "$tag: encode: $(head -c 300 "$tmp/err" | tr '\n' ' ')"
        printf '%s\t%s\t%s\t%s\tFAIL_enc\n' "$class" "$name" "$codec" "$param" > "$res"
        rm -rf "$tmp"; return 0
    fi
    local bytes; bytes=$(stat -c %s "$tmp/enc.$ext")
    if ! bash "$CODECS_SH" dec "$codec" "$tmp/enc.$ext" "$tmp/dec" 1 "$base" 2> "$tmp/err"; then
        fail "$tag: decode: $(head -c 300 "$tmp/err" | tr '\n' ' ')"
        printf '%s\t%s\t%s\t%s\tFAIL_dec\t%s\n' "$class" "$name" "$codec" "$param" "$bytes" > "$res"
        rm -rf "$tmp"; return 0
    fi
    local decf; decf=$(ls "$tmp"/dec.* 2>/dev/null | head -1)
    local m
    if [ -z "$decf" ] || ! m=$("$BENCH_BIN/metrics" "$base.png" "$decf" 2> "$tmp/err"); then
        fail "$tag: metrics: $(head -c 300 "$tmp/err" | tr '\n' ' ')"
        printf '%s\t%s\t%s\t%s\tFAIL_metrics\t%s\n' "$class" "$name" "$codec" "$param" "$bytes" > "$res"
        rm -rf "$tmp"; return 0
    fi
    # m: w= h= c= bd= psnr= psnr_y= ssim= maxerr= mse= psnr_cb= psnr_cr= psnr_611=
    # line: class name codec param ok bytes bpp psnr psnr_y ssim maxerr W H psnr_611
    line=$(awk -v m="$m" -v bytes="$bytes" -v W="$W" -v H="$H" 'BEGIN{
        n = split(m, kv, " "); for (i = 1; i <= n; i++) { split(kv[i], p, "="); v[p[1]] = p[2] }
        printf "%s\t%.5f\t%s\t%s\t%s\t%s\t%s\t%s\t%s", bytes, bytes * 8 / (W * H), v["psnr"], v["psnr_y"],
            v["ssim"], v["maxerr"], W, H, v["psnr_611"] }')
    printf '%s\t%s\t%s\t%s\tok\t%s\n' "$class" "$name" "$codec" "$param" "$line" > "$res"
    rm -rf "$tmp"
}

case ${1:-} in
    __rdjob) shift; rdjob "$@"; exit 0 ;;
esac

# ======================================================================
# Setup
# ======================================================================
T_START=$EPOCHREALTIME
rm -f "$FAILLOG" "$NOTES"
: > "$FAILLOG"; : > "$NOTES"
mkdir -p "$BENCH_OUT"/{bin,tmp,img,orig,cache,vkey,results,plot,speed,prog,seam}
rm -rf "$BENCH_OUT"/tmp/* "$BENCH_OUT"/results/*
META=$BENCH_OUT/results/meta.tsv
: > "$META"
meta() { printf '%s\t%s\n' "$1" "$2" >> "$META"; }
section_time() { meta "time_$1" "$(( ($(usec "$EPOCHREALTIME") - $(usec "$2")) / 1000000 ))"; }

BENCH_DIR=${BENCH_DIR:-$ROOT/../shared/corpus}
log "rsw benchmark: corpus $BENCH_DIR, output $BENCH_OUT, quick=$QUICK, jobs=$NJOBS"
if [ ! -d "$BENCH_DIR" ]; then
    log "corpus directory $BENCH_DIR not found: nothing to benchmark (set BENCH_DIR)"
    exit 0
fi
BENCH_DIR=$(cd "$BENCH_DIR" && pwd)

# ---- peers: install what is missing ----------------------------------------
# "probe:package"; probe is a command name or an absolute file path.
PEERS="opj_compress:libopenjp2-tools ojph_compress:openjph-tools cjpeg:libjpeg-turbo-progs
cwebp:webp cjxl:libjxl-tools avifenc:libavif-bin /usr/include/charls/charls.h:libcharls-dev
optipng:optipng gnuplot:gnuplot-nox /usr/bin/time:time /usr/include/png.h:libpng-dev
taskset:util-linux cc:gcc python3:python3-minimal"
have() { case $1 in /*) [ -e "$1" ] ;; *) command -v "$1" > /dev/null 2>&1 ;; esac; }
missing=()
for pp in $PEERS; do have "${pp%%:*}" || missing+=("${pp#*:}"); done
if [ ${#missing[@]} -gt 0 ]; then
    if [ "${BENCH_NO_INSTALL:-0}" = 1 ]; then
        note "not installing missing packages (BENCH_NO_INSTALL=1): ${missing[*]}"
    elif [ "$(id -u)" != 0 ] || ! command -v apt-get > /dev/null; then
        note "cannot install missing packages (not root or no apt-get): ${missing[*]}"
    else
        log "installing missing packages: ${missing[*]}"
        apt-get update -qq > "$BENCH_OUT/tmp/apt-update.log" 2>&1 || log "apt-get update failed (see $BENCH_OUT/tmp/apt-update.log); trying anyway"
        for pkg in "${missing[@]}"; do
            if ! apt-cache policy "$pkg" 2>/dev/null | grep -q 'Candidate: [0-9]'; then
                note "package $pkg is not available from apt: its benchmark rows are skipped"
                continue
            fi
            if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$pkg" > "$BENCH_OUT/tmp/apt-$pkg.log" 2>&1; then
                note "apt-get install $pkg failed (see $BENCH_OUT/tmp/apt-$pkg.log): skipped"
            fi
        done
    fi
fi
for t in cc python3 awk; do
    command -v $t > /dev/null || { log "$t is required for the benchmark but missing: giving up"; exit 0; }
done
HAVE_TIME=0; [ -x /usr/bin/time ] && HAVE_TIME=1
[ $HAVE_TIME = 1 ] || note "/usr/bin/time missing: no peak-memory numbers"
PIN1=(); command -v taskset > /dev/null && PIN1=(taskset -c 0)
[ ${#PIN1[@]} -gt 0 ] || note "taskset missing: single-thread runs are not pinned to one core"

# ---- helper tools ---------------------------------------------------------
HCFLAGS="-O2 -Wall -Wextra"
build_tool() { # name libs...
    local n=$1; shift
    if ! cc $HCFLAGS -o "$BENCH_BIN/$n" "$HERE/$n.c" "$@" 2> "$BENCH_OUT/tmp/cc-$n.log"; then
        fail "compile $n: $(head -c 400 "$BENCH_OUT/tmp/cc-$n.log" | tr '\n' ' ')"; return 1
    fi
}
build_tool metrics -lpng -lm || { log "metrics tool does not build: giving up"; exit 0; }
build_tool imgtool -lpng -lm || { log "imgtool does not build: giving up"; exit 0; }
HAVE_JLS=0
if [ -e /usr/include/charls/charls.h ]; then
    build_tool jls_driver -lpng -lcharls -lm && HAVE_JLS=1
else
    note "CharLS (libcharls-dev) missing: JPEG-LS skipped"
fi

# ---- which codecs work -----------------------------------------------------
pkgver() { dpkg-query -W -f '${Version}' "$1" 2>/dev/null || echo unknown; }
declare -A VER
AVAIL=()
probe() { # codec needed-commands... ; records availability
    local c=$1; shift
    for x in "$@"; do
        if ! have "$x"; then note "$c skipped: $x not found"; return 1; fi
    done
    AVAIL+=("$c")
}
probe opj opj_compress opj_decompress && VER[opj]="OpenJPEG $(pkgver libopenjp2-tools)"
probe ojph ojph_compress ojph_expand && VER[ojph]="OpenJPH $(pkgver openjph-tools)"
probe jpeg cjpeg djpeg && VER[jpeg]="libjpeg-turbo $(pkgver libjpeg-turbo-progs)"
probe webp cwebp dwebp && VER[webp]="libwebp $(pkgver webp)"
probe jxl cjxl djxl && VER[jxl]="libjxl $(pkgver libjxl-tools)"
probe avif avifenc avifdec && VER[avif]="libavif $(pkgver libavif-bin) (aom $(pkgver libaom3))"
[ $HAVE_JLS = 1 ] && AVAIL+=(jls) && VER[jls]="CharLS $(pkgver libcharls-dev) (jls_driver)"
probe png optipng && VER[png]="optipng $(pkgver optipng), libpng $(pkgver libpng16-16)"

# rsw: must exist and pass a smoke test (encode + decode a small image)
HAVE_RSW=0
smoke=$BENCH_OUT/tmp/smoke
mkdir -p "$smoke"
: > "$smoke/err"
first_png=
for f in "$BENCH_DIR"/*/*.png; do
    if [ -f "$f" ] && "$BENCH_BIN/imgtool" info "$f" > /dev/null 2>&1; then first_png=$f; break; fi
done
if [ -x "$RSWENC" ] && [ -x "$RSWDEC" ] && [ -n "$first_png" ]; then
    # freeze the tools under test for this run (the tree may be rebuilt meanwhile)
    cp "$RSWENC" "$BENCH_BIN/rswenc" && cp "$RSWDEC" "$BENCH_BIN/rswdec" &&
        export RSWENC=$BENCH_BIN/rswenc RSWDEC=$BENCH_BIN/rswdec
    if "$BENCH_BIN/imgtool" prep "$first_png" "$smoke/s.png" 2> /dev/null &&
        "$RSWENC" "$smoke/s.png" -o "$smoke/s.rsw" -q 75 2> "$smoke/err" &&
        "$RSWDEC" "$smoke/s.rsw" -o "$smoke/d.png" 2>> "$smoke/err" &&
        "$BENCH_BIN/metrics" "$smoke/s.png" "$smoke/d.png" > "$smoke/m" 2>> "$smoke/err"; then
        HAVE_RSW=1
        VER[rsw]="rsw $("$RSWENC" --version 2>/dev/null | head -1)"
        AVAIL=(rsw "${AVAIL[@]}")
    else
        note "rsw skipped: smoke test failed: $(head -c 300 "$smoke/err" | tr '\n' ' ')"
    fi
else
    note "rsw skipped: $RSWENC / $RSWDEC not built (run make)"
fi
log "codecs available: ${AVAIL[*]}"
is_avail() { local c; for c in "${AVAIL[@]}"; do [ "$c" = "$1" ] && return 0; done; return 1; }

# version keys for the result cache: tool version + this benchmark's flags
cs_sum=$(cat "$CODECS_SH" "$HERE/jls_driver.c" | md5sum | cut -c1-8)
for c in "${AVAIL[@]}"; do
    if [ "$c" = rsw ]; then
        v=$(cat "$RSWENC" "$RSWDEC" | md5sum | cut -c1-10)
    else
        v=$(printf '%s' "${VER[$c]}" | md5sum | cut -c1-10)
    fi
    echo "$v$cs_sum" > "$BENCH_OUT/vkey/$c"
done

meta date "$(date -u '+%Y-%m-%d %H:%M UTC')"
meta cpu "$(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1)"
meta nproc "$(nproc)"
meta mem "$(free -g 2>/dev/null | awk '/^Mem:/{print $2 " GiB"}')"
meta os "$(. /etc/os-release 2>/dev/null; echo "${PRETTY_NAME:-unknown}")"
meta quick "$QUICK"
meta only "$BENCH_ONLY"
[ -z "$BENCH_ONLY" ] || note "only these sections run: $BENCH_ONLY (BENCH_ONLY; the others are left out of the report)"
meta corpus "$BENCH_DIR"
for c in "${AVAIL[@]}"; do meta "ver_$c" "${VER[$c]}"; done
meta cc "$(cc --version | head -1)"

# ======================================================================
# Images
# ======================================================================
CLASSES="photo gray texture text depth"
log "preparing images"
declare -A IMGS
for class in $CLASSES; do
    list=()
    for f in "$BENCH_DIR/$class"/*.png; do [ -f "$f" ] && list+=("$f"); done
    if [ ${#list[@]} -eq 0 ]; then note "class $class: no images in $BENCH_DIR/$class"; continue; fi
    if [ $QUICK = 1 ]; then list=("${list[@]:0:2}"); fi
    names=()
    mkdir -p "$BENCH_OUT/img/$class" "$BENCH_OUT/orig/$class"
    for f in "${list[@]}"; do
        n=$(basename "$f" .png)
        keep=(); [ "$class" = depth ] && keep=(--keep16)
        ok=1
        for set in img orig; do
            b=$BENCH_OUT/$set/$class/$n
            if [ ! -s "$b.png" ] || [ "$f" -nt "$b.png" ] || [ ! -s "$b.key" ]; then
                if [ $set = img ]; then
                    "$BENCH_BIN/imgtool" prep "${keep[@]}" "$f" "$b.png" || ok=0
                else
                    "$BENCH_BIN/imgtool" conv "$f" "$b.png" || ok=0
                fi
                [ $ok = 1 ] || { fail "prepare $class/$n ($set)"; break; }
                read -r W H C BD < <("$BENCH_BIN/imgtool" info "$b.png")
                echo "$W $H $C $BD" > "$b.info"
                rm -f "$b.ppm" "$b.pgm"
                case $C in
                    1) "$BENCH_BIN/imgtool" conv "$b.png" "$b.pgm" ;;
                    3) "$BENCH_BIN/imgtool" conv "$b.png" "$b.ppm" ;;
                esac
                md5sum < "$b.png" | cut -c1-10 > "$b.key"
            fi
        done
        [ $ok = 1 ] && names+=("$n")
    done
    IMGS[$class]="${names[*]}"
    log "  $class: ${names[*]}"
done

# ======================================================================
# Rate-distortion sweep
# ======================================================================
if [ $QUICK = 1 ]; then
    P_rsw="q10 q30 q50 q70 q85 q95"
    P_opj="b0.1 b0.25 b0.5 b1 b2 b3"
    P_ojph="s0.25 s0.12 s0.06 s0.03 s0.016 s0.008"
    P_jpeg="q10 q30 q50 q70 q85 q95"
    P_webp="q5 q30 q50 q70 q85 q95"
    P_jxl="d12 d6 d3 d1.5 d0.8 d0.4"
    P_avif="q63 q52 q40 q28 q16 q4"
else
    P_rsw="q5 q10 q15 q20 q25 q30 q35 q40 q45 q50 q55 q60 q70 q80 q90 q95"
    P_opj="b0.1 b0.15 b0.25 b0.35 b0.5 b0.75 b1 b1.5 b2 b3"
    P_ojph="s0.4 s0.25 s0.16 s0.11 s0.075 s0.05 s0.033 s0.022 s0.015 s0.01 s0.006 s0.004 s0.0025 s0.0015"
    P_jpeg="q1 q3 q5 q10 q20 q30 q40 q50 q60 q70 q80 q90 q95 q98"
    P_webp="q0 q5 q10 q20 q30 q40 q50 q60 q70 q80 q90 q95 q98 q100"
    P_jxl="d25 d15 d10 d7 d5 d3.5 d2.5 d1.8 d1.3 d0.9 d0.6 d0.4 d0.25"
    P_avif="q63 q58 q52 q46 q40 q34 q28 q22 q16 q10 q6 q2 q0"
fi
# 16-bit depth maps: JPEG and WebP are 8-bit only (left out); AVIF codes 12
# bits.
LOSSY="rsw opj ojph jpeg webp jxl avif"
DEPTH_OK="rsw opj ojph jxl avif"

run_jobs() { # name jobfile: runs 'SET CLASS NAME CODEC PARAM' lines in parallel
    local name=$1 jf=$2 n; n=$(wc -l < "$jf")
    log "$name: $n jobs on $NJOBS workers"
    local t0=$EPOCHREALTIME
    xargs -r -P "$NJOBS" -L 1 bash "$HERE/run.sh" __rdjob < "$jf" &
    local xp=$! last=$EPOCHREALTIME
    while kill -0 $xp 2> /dev/null; do
        sleep 2
        if [ $(( $(usec "$EPOCHREALTIME") - $(usec "$last") )) -ge 30000000 ]; then
            last=$EPOCHREALTIME
            log "$name: $(collect "$jf" "") of $n done"
        fi
    done
    wait $xp || log "$name: some jobs exited non-zero (see failures)"
    section_time "$name" "$t0"
}
# collect JOBFILE OUT: concatenates the results of the jobs into OUT (none
# when OUT is empty); prints the count
collect() {
    local jf=$1 out=$2 k=0 set class name codec param res
    local tmpf=${out:-/dev/null}
    [ -n "$out" ] && { tmpf=$out.tmp; : > "$tmpf"; }
    while read -r set class name codec param; do
        res=$(cache_file "$set" "$class" "$name" "$codec" "$param")
        if [ -s "$res" ]; then [ -n "$out" ] && cat "$res" >> "$tmpf"; k=$((k + 1)); fi
    done < "$jf"
    [ -n "$out" ] && mv "$tmpf" "$out"
    echo $k
}

if want rd; then
T_RD=$EPOCHREALTIME
JF=$BENCH_OUT/results/rd.jobs
: > "$JF"
for class in $CLASSES; do
    for n in ${IMGS[$class]:-}; do
        for c in $LOSSY; do
            is_avail $c || continue
            if [ "$class" = depth ]; then case " $DEPTH_OK " in *" $c "*) ;; *) continue ;; esac; fi
            pv=P_$c
            for p in ${!pv}; do echo "rd $class $n $c $p" >> "$JF"; done
        done
    done
done
# slow codecs first so the two workers finish together
awk '{o = ($4=="avif")?0:($4=="jxl")?1:($4=="webp")?2:3; print o "\t" $0}' "$JF" | sort -k1,1n -s | cut -f2- > "$JF.s" && mv "$JF.s" "$JF"
run_jobs rd "$JF"
n=$(collect "$JF" "$BENCH_OUT/results/rd.tsv")
log "rd: $n results in $BENCH_OUT/results/rd.tsv"
fi

# ======================================================================
# Lossless / near-lossless
# ======================================================================
# Originals (alpha and 16 bits kept).  rsw --max-error D and JPEG-LS NEAR=D
# at every D; the lossless-only peers (issue 18: OpenJPEG 5/3 = opj_compress
# without -I, JPEG XL cjxl -d 0 -e 7; and PNG, WebP, OpenJPH) at D = 0.  An
# image a tool cannot code is listed in ll_skipped.tsv (class image codec
# reason) for the report's k/N cells; every round trip's max error is
# measured (metrics) and checked by report.py (0 for the lossless peers).
if want ll; then
JF=$BENCH_OUT/results/ll.jobs
SKF=$BENCH_OUT/results/ll_skipped.tsv
: > "$JF"; : > "$SKF"
for class in $CLASSES; do
    for n in ${IMGS[$class]:-}; do
        read -r W H C BD < "$BENCH_OUT/orig/$class/$n.info"
        for d in 0 1 2 4 8; do
            is_avail rsw && echo "ll $class $n rsw e$d" >> "$JF"
            is_avail jls && echo "ll $class $n jls n$d" >> "$JF"
        done
        for c in png opj jxl webp ojph; do
            is_avail $c || continue
            # WebP is 8-bit; OpenJPH's tools read PGM/PPM only (no alpha)
            if [ $c = webp ] && [ "$BD" -gt 8 ]; then printf '%s\t%s\t%s\t%s\n' $class $n $c "$BD-bit" >> "$SKF"; continue; fi
            if [ $c = ojph ] && { [ "$C" = 2 ] || [ "$C" = 4 ]; }; then printf '%s\t%s\t%s\t%s\n' $class $n $c alpha >> "$SKF"; continue; fi
            p=ll; [ $c = png ] && p=o2
            echo "ll $class $n $c $p" >> "$JF"
        done
    done
done
awk '{o = ($4=="jxl"||$4=="png")?0:1; print o "\t" $0}' "$JF" | sort -k1,1n -s | cut -f2- > "$JF.s" && mv "$JF.s" "$JF"
run_jobs ll "$JF"
n=$(collect "$JF" "$BENCH_OUT/results/ll.tsv")
log "lossless: $n results"
fi

# ======================================================================
# Speed and memory on a large image
# ======================================================================
SCRATCH=
mkscratch() {
    if [ -d /dev/shm ] && [ -w /dev/shm ]; then SCRATCH=$(mktemp -d /dev/shm/rswbench.XXXXXX)
    else SCRATCH=$(mktemp -d "$BENCH_OUT/tmp/scratch.XXXXXX"); fi
}
cleanup() { [ -n "$SCRATCH" ] && rm -rf "$SCRATCH"; }
trap cleanup EXIT

# once NAME THREADS cmd... : one run (threads = 1: pinned with PIN1), its wall
# time (microseconds) into T_US and its peak RSS (KiB; 0 without /usr/bin/time)
# into T_RSS1; returns non-zero, with the failure reported, if the command failed.
once() {
    local name=$1 thr=$2; shift 2
    local pin=(); [ "$thr" = 1 ] && pin=("${PIN1[@]}")
    local t0 t1 r m
    t0=$EPOCHREALTIME
    if [ $HAVE_TIME = 1 ]; then
        /usr/bin/time -f %M -o "$SCRATCH/rss" "${pin[@]}" "$@" > /dev/null 2> "$SCRATCH/err"; r=$?
    else
        "${pin[@]}" "$@" > /dev/null 2> "$SCRATCH/err"; r=$?
    fi
    t1=$EPOCHREALTIME
    if [ $r != 0 ]; then
        fail "speed $name: exit $r: $(grep -v 'Command exited' "$SCRATCH/err" | head -c 300 | tr '\n' ' ')"
        return 1
    fi
    T_US=$(( $(usec "$t1") - $(usec "$t0") ))
    T_RSS1=0
    if [ $HAVE_TIME = 1 ]; then
        m=$(tail -1 "$SCRATCH/rss")
        [ "${m:-0}" -gt 0 ] 2> /dev/null && T_RSS1=$m
    fi
    return 0
}
SLOW_US=20000000 # a run over 20 s: one run is enough
# median_s USEC...: their median, in seconds (%.3f)
median_s() {
    printf '%s\n' "$@" | sort -n |
        awk '{v[NR] = $1} END{printf "%.3f", ((NR % 2) ? v[(NR + 1) / 2] : int((v[NR / 2] + v[NR / 2 + 1]) / 2)) / 1e6}'
}

# timed NAME THREADS REPS cmd... : median wall time (s) of REPS runs in a row
# into T_BEST; returns non-zero if the command failed.
# (The machine is shared: the median is steadier than the best run.)  The
# speed table does not use it: its rows are timed in interleaved rounds.
timed() {
    local name=$1 thr=$2 reps=$3; shift 3
    local i all=()
    for ((i = 0; i < reps; i++)); do
        once "$name" "$thr" "$@" || return 1
        all+=("$T_US")
        [ "$T_US" -gt $SLOW_US ] && break # slow: one run is enough
    done
    T_BEST=$(median_s "${all[@]}")
    return 0
}

# bpp of one encode of the crop with CODEC PARAM
crop_bpp() {
    local c=$1 p=$2 ext; ext=$(bash "$CODECS_SH" ext "$c")
    rm -f "$SCRATCH/probe.$ext"
    bash "$CODECS_SH" enc "$c" "$p" "$CROP" "$SCRATCH/probe.$ext" 2 2> /dev/null || { echo 0; return; }
    awk -v b="$(stat -c %s "$SCRATCH/probe.$ext")" -v W="$CW" -v H="$CH" 'BEGIN{printf "%.5f", b * 8 / (W * H)}'
}
# find_param CODEC: prints the parameter token giving about TARGET bpp on the crop
find_param() {
    local c=$1 lo hi dir kind pre
    case $c in
        rsw) lo=1 hi=100 dir=1 kind=int pre=q ;;
        jpeg) lo=1 hi=100 dir=1 kind=int pre=q ;;
        webp) lo=0 hi=100 dir=1 kind=int pre=q ;;
        avif) lo=0 hi=63 dir=-1 kind=int pre=q ;;
        jxl) lo=0.1 hi=25 dir=-1 kind=log pre=d ;;
        ojph) lo=0.0005 hi=0.5 dir=-1 kind=log pre=s ;;
        *) return 1 ;;
    esac
    local it mid b best= bestd=
    for ((it = 0; it < 12; it++)); do
        if [ $kind = int ]; then
            [ $((hi - lo)) -le 1 ] && break
            mid=$(( (lo + hi) / 2 ))
        else
            mid=$(awk -v a=$lo -v b=$hi 'BEGIN{printf "%.5g", sqrt(a * b)}')
            [ $it -ge 9 ] && break
        fi
        b=$(crop_bpp $c "$pre$mid")
        local d; d=$(awk -v b=$b -v t=$TARGET 'BEGIN{d = b - t; if (d < 0) d = -d; print d}')
        if [ -z "$best" ] || awk -v d=$d -v e=$bestd 'BEGIN{exit !(d < e)}'; then best=$mid bestd=$d; fi
        # too many bits: move towards lower quality
        if awk -v b=$b -v t=$TARGET 'BEGIN{exit !(b > t)}'; then
            if [ $dir = 1 ]; then hi=$mid; else lo=$mid; fi
        else
            if [ $dir = 1 ]; then lo=$mid; else hi=$mid; fi
        fi
    done
    if [ $kind = int ]; then # try the untested neighbour too
        for mid in $lo $hi; do
            [ "$mid" = "$best" ] && continue
            b=$(crop_bpp $c "$pre$mid")
            local d; d=$(awk -v b=$b -v t=$TARGET 'BEGIN{d = b - t; if (d < 0) d = -d; print d}')
            if awk -v d=$d -v e=$bestd 'BEGIN{exit !(d < e)}'; then best=$mid bestd=$d; fi
        done
    fi
    echo "$pre$best"
}

# The speed table's rows (cases), timed like speed.sh: speed_row adds a case
# and runs its encode and decode once (the first pass: makes and checks the
# file, the bpp and the metrics; a failing case is reported and gets no row);
# then speed_rounds times every case that passed SPEED_RUNS times, one encode and
# one decode per case per round, the cases in table order each round, so that
# the machine's speed drift hits all rows alike; speed_write writes the rows
# (median wall time of the rounds, max RSS over all runs) to speed.tsv.
# First-pass times are not samples, except for a measurement whose first-pass
# run took over SLOW_US: that run is its one sample, it is not run again (and a
# measurement whose round run takes over SLOW_US is not run in later rounds).
# Per case K (table order): codec, mode, param, threads, coded file, passed
# (1/0), bytes, PSNR-Y, max error; per "K.enc" / "K.dec": the samples (usec,
# space separated), the max RSS (KiB) and NOMORE (set: no more runs).
SPEED_TSV=$BENCH_OUT/results/speed.tsv
SP_C=() SP_M=() SP_P=() SP_T=() SP_F=() SP_OK=() SP_B=() SP_PSY=() SP_MX=()
declare -A SP_W=() SP_R=() SP_NOMORE=()
# sp_run K enc|dec: one run of case K's encode (writes its file; the
# libpng-read case: the PNG read) or decode (writes $SCRATCH/dec.*)
sp_run() {
    local k=$1 w=$2 c=${SP_C[$1]}
    local cmd=(bash "$CODECS_SH" dec "$c" "${SP_F[k]}" "$SCRATCH/dec" "${SP_T[k]}" "$LARGE")
    if [ "$c" = libpng-read ]; then cmd=("$BENCH_BIN/imgtool" time-read "$LARGE.png")
    elif [ "$w" = enc ]; then cmd=(bash "$CODECS_SH" enc "$c" "${SP_P[k]}" "$LARGE" "${SP_F[k]}" "${SP_T[k]}"); fi
    if [ "$w" = enc ]; then [ -n "${SP_F[k]}" ] && rm -f "${SP_F[k]}"; else rm -f "$SCRATCH"/dec.*; fi
    local name="$c ${SP_P[k]} $w"; [ "$c" = libpng-read ] && name="png read"
    once "$name" "${SP_T[k]}" "${cmd[@]}" || return 1
    [ "$T_RSS1" -gt "${SP_R[$k.$w]:-0}" ] && SP_R[$k.$w]=$T_RSS1
    return 0
}
sp_secs() { awk -v u="$1" 'BEGIN{printf "%.3f", u / 1e6}'; } # usec -> s
# speed_row CODEC MODE PARAM THREADS: adds a case, its first pass (CODEC
# libpng-read: the PNG read of LARGE, no decode)
speed_row() {
    local c=$1 mode=$2 p=$3 thr=$4 k=${#SP_C[@]} ext='' enc='' w
    if [ "$c" != libpng-read ]; then ext=$(bash "$CODECS_SH" ext "$c"); enc=$SCRATCH/large_${c}_${mode}_t$thr.$ext; fi
    SP_C+=("$c") SP_M+=("$mode") SP_P+=("$p") SP_T+=("$thr") SP_F+=("$enc") SP_OK+=(0) SP_B+=("") SP_PSY+=(NA) SP_MX+=(NA)
    log "speed: $c $mode $p threads=$thr (first pass)"
    for w in enc dec; do
        [ $w = dec ] && [ -z "$enc" ] && break
        sp_run "$k" $w || return 1
        if [ $w = enc ] && [ -n "$enc" ]; then
            [ -s "$enc" ] || { fail "speed $c $p: no output"; return 1; }
            SP_B[k]=$(stat -c %s "$enc")
        fi
        if [ "$T_US" -gt $SLOW_US ]; then
            SP_W[$k.$w]=$T_US SP_NOMORE[$k.$w]=1
            log "speed:   $w $(sp_secs "$T_US") s (over $((SLOW_US / 1000000)) s: its one run)"
        else
            log "speed:   $w $(sp_secs "$T_US") s"
        fi
    done
    if [ -n "$enc" ]; then
        local decf m
        decf=$(ls "$SCRATCH"/dec.* 2> /dev/null | head -1)
        if [ -n "$decf" ] && m=$("$BENCH_BIN/metrics" "$LARGE.png" "$decf" 2> /dev/null); then
            SP_PSY[k]=$(sed -n 's/.*psnr_y=\([^ ]*\).*/\1/p' <<< "$m")
            SP_MX[k]=$(sed -n 's/.*maxerr=\([^ ]*\).*/\1/p' <<< "$m")
        fi
        rm -f "$SCRATCH"/dec.*
    fi
    SP_OK[k]=1
}
# The machine's own ceiling for two threads: each round, after the cases,
# a one-thread decode of the rsw lossy row's file alone on CPU 0, then two of
# them at once on CPUs 0 and 1.  Where the two CPUs of a VM share one
# physical core (its execution units or caches: it varies with where the host
# puts them), two at once take longer than one alone, and no program runs 2x
# faster on two threads than on one; 2 x alone / at once is the most that the
# 2-thread rows can reach on the machine of that run (ceiling.tsv).
PAIR_SOLO= PAIR_BOTH=
pair_round() { # K: the case whose file is decoded
    [ ${#PIN1[@]} -gt 0 ] && [ "$(nproc)" -ge 2 ] || return 0
    local f=${SP_F[$1]} t0 t1 t2
    t0=$EPOCHREALTIME
    taskset -c 0 "$RSWDEC" "$f" -o "$SCRATCH/pair0.ppm" --threads 1 > /dev/null 2>&1 || return 0
    t1=$EPOCHREALTIME
    taskset -c 0 "$RSWDEC" "$f" -o "$SCRATCH/pair0.ppm" --threads 1 > /dev/null 2>&1 &
    taskset -c 1 "$RSWDEC" "$f" -o "$SCRATCH/pair1.ppm" --threads 1 > /dev/null 2>&1
    wait
    t2=$EPOCHREALTIME
    PAIR_SOLO+=" $(( $(usec "$t1") - $(usec "$t0") ))"
    PAIR_BOTH+=" $(( $(usec "$t2") - $(usec "$t1") ))"
    rm -f "$SCRATCH/pair0.ppm" "$SCRATCH/pair1.ppm"
}
speed_rounds() {
    local r k w t0 line n kp=-1
    for ((k = 0; k < ${#SP_C[@]}; k++)); do
        [ "${SP_C[k]}" = rsw ] && [ "${SP_M[k]}" = lossy ] && [ "${SP_T[k]}" = 1 ] && [ "${SP_OK[k]}" = 1 ] && kp=$k
    done
    for ((r = 1; r <= SPEED_RUNS; r++)); do
        t0=$EPOCHREALTIME
        for ((k = 0; k < ${#SP_C[@]}; k++)); do
            [ "${SP_OK[k]}" = 1 ] || continue
            line=
            for w in enc dec; do
                [ $w = dec ] && [ -z "${SP_F[k]}" ] && break
                [ -n "${SP_NOMORE[$k.$w]:-}" ] && continue
                if ! sp_run "$k" $w; then SP_OK[k]=0; line+=" $w failed"; break; fi
                if [ $w = enc ] && [ -n "${SP_F[k]}" ]; then
                    if [ ! -s "${SP_F[k]}" ]; then
                        fail "speed ${SP_C[k]} ${SP_P[k]}: no output (round $r)"; SP_OK[k]=0; line+=" enc: no output"; break
                    fi
                    n=$(stat -c %s "${SP_F[k]}")
                    [ "$n" = "${SP_B[k]}" ] ||
                        note "speed ${SP_C[k]} ${SP_M[k]} ${SP_P[k]} threads=${SP_T[k]}: round $r's file has $n bytes, the first pass's ${SP_B[k]}"
                fi
                SP_W[$k.$w]="${SP_W[$k.$w]:-} $T_US"
                [ "$T_US" -gt $SLOW_US ] && SP_NOMORE[$k.$w]=1
                line+=" $w $(sp_secs "$T_US") s"
            done
            rm -f "$SCRATCH"/dec.*
            [ -n "$line" ] && log "speed: round $r/$SPEED_RUNS ${SP_C[k]} ${SP_M[k]} ${SP_P[k]} threads=${SP_T[k]}:$line"
        done
        [ $kp -ge 0 ] && pair_round $kp
        log "speed: round $r/$SPEED_RUNS took $(sp_secs $(( $(usec "$EPOCHREALTIME") - $(usec "$t0") ))) s"
    done
}
# The issue-13 ratios against OpenJPEG, paired: this VM's speed drifts by up
# to 40 % within minutes, and a table round runs rsw's decode some ten
# seconds before OpenJPEG's, so the ratio of the table's medians moves with
# the drift (three rounds of one run: 3.34x, 2.86x, 3.68x).  Here each pair
# runs OpenJPEG's decode (encode) and then rsw's straight after, both pinned
# like the table's one-thread rows, SPEED_PAIRS times (default 9; encodes
# half as many, at least 3); pairs.tsv has every pair's ratio and their
# median, which is what the targets are judged on (the table's ratio is
# shown beside it).
speed_pairs() {
    local kr=-1 ko=-1 k w n r t_o t_r ratios
    for ((k = 0; k < ${#SP_C[@]}; k++)); do
        [ "${SP_OK[k]}" = 1 ] && [ "${SP_M[k]}" = lossy ] && [ "${SP_T[k]}" = 1 ] || continue
        [ "${SP_C[k]}" = rsw ] && kr=$k
        [ "${SP_C[k]}" = opj ] && ko=$k
    done
    [ $kr -ge 0 ] && [ $ko -ge 0 ] || return 0
    : > "$BENCH_OUT/results/pairs.tsv"
    for w in dec enc; do
        n=$SPEED_PAIRS; [ $w = enc ] && n=$(( (SPEED_PAIRS + 1) / 2 < 3 ? 3 : (SPEED_PAIRS + 1) / 2 ))
        ratios=
        for ((r = 1; r <= n; r++)); do
            sp_run $ko $w || return 0; t_o=$T_US
            sp_run $kr $w || return 0; t_r=$T_US
            rm -f "$SCRATCH"/dec.*
            ratios+=" $(awk -v a=$t_o -v b=$t_r 'BEGIN{printf "%.4f", a / b}')"
        done
        printf '%s\t%s\t%s\n' "$w" "$(tr ' ' '\n' <<< "$ratios" | sed '/^$/d' | sort -g |
            awk '{v[NR] = $1} END{printf "%.4f", NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}')" \
            "${ratios# }" >> "$BENCH_OUT/results/pairs.tsv"
        log "speed: $w pairs OpenJPEG/rsw:$ratios"
    done
}

# speed_write: the rows of the cases that passed, in table order (same columns
# as ever), and their coded files copied to BENCH_OUT/speed/large_*.EXT
speed_write() {
    local k c te td
    for ((k = 0; k < ${#SP_C[@]}; k++)); do
        [ "${SP_OK[k]}" = 1 ] || continue
        c=${SP_C[k]}
        # shellcheck disable=SC2086 # the samples: a space-separated list
        te=$(median_s ${SP_W[$k.enc]})
        if [ "$c" = libpng-read ]; then
            printf 'libpng-read\tref\t-\t1\t-\t-\t-\t-\t%s\t%s\t-\t-\n' "$te" "${SP_R[$k.enc]:-0}" >> "$SPEED_TSV"
            continue
        fi
        # shellcheck disable=SC2086
        td=$(median_s ${SP_W[$k.dec]})
        printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$c" "${SP_M[k]}" "${SP_P[k]}" "${SP_T[k]}" "${SP_B[k]}" \
            "$(awk -v b="${SP_B[k]}" -v n=$LPIX 'BEGIN{printf "%.4f", b * 8 / n}')" "${SP_PSY[k]}" "${SP_MX[k]}" \
            "$te" "${SP_R[$k.enc]:-0}" "$td" "${SP_R[$k.dec]:-0}" >> "$SPEED_TSV"
        cp "${SP_F[k]}" "$BENCH_OUT/speed/large_${c}_${SP_M[k]}_t${SP_T[k]}.${SP_F[k]##*.}" 2> /dev/null
    done
    # shellcheck disable=SC2086 # the samples: space-separated lists
    [ -n "$PAIR_SOLO" ] && printf '%s\t%s\t%s\n' "$(median_s $PAIR_SOLO)" "$(median_s $PAIR_BOTH)" \
        "$(wc -w <<< "$PAIR_SOLO")" > "$BENCH_OUT/results/ceiling.tsv"
}

: > "$SPEED_TSV"
rm -f "$BENCH_OUT/results/ceiling.tsv" "$BENCH_OUT/results/pairs.tsv"
: > "$BENCH_OUT/results/prog.tsv"
: > "$BENCH_OUT/results/seam.tsv"
declare -A LPARAM
if [ "${BENCH_SKIP_SPEED:-0}" = 1 ]; then
    note "speed, memory and progressive timing skipped (BENCH_SKIP_SPEED=1)"
elif ! want speed; then
    :
else
    T_SP=$EPOCHREALTIME
    mkscratch
    photos=()
    for n in ${IMGS[photo]:-}; do photos+=("$BENCH_OUT/img/photo/$n.png"); done
    if [ ${#photos[@]} -eq 0 ]; then
        note "no photos: speed section skipped"
    else
        LS=4096; [ $QUICK = 1 ] && LS=2048
        LARGE=$BENCH_OUT/speed/large
        log "speed: building ${LS}x$LS mosaic of ${#photos[@]} photos"
        if "$BENCH_BIN/imgtool" mosaic "$LARGE.png" $LS $LS 500 "${photos[@]}" &&
            "$BENCH_BIN/imgtool" conv "$LARGE.png" "$LARGE.ppm" &&
            "$BENCH_BIN/imgtool" crop "$LARGE.png" "$LARGE.crop.png" 0 0 $((LS / 2)) $((LS / 2)) &&
            "$BENCH_BIN/imgtool" conv "$LARGE.crop.png" "$LARGE.crop.ppm"; then
            echo "$LS $LS 3 8" > "$LARGE.info"
            echo "$((LS / 2)) $((LS / 2)) 3 8" > "$LARGE.crop.info"
            CROP=$LARGE.crop CW=$((LS / 2)) CH=$((LS / 2)) LPIX=$((LS * LS)) TARGET=1.0
            meta large "${LS}x$LS"
            meta speed_runs "$SPEED_RUNS"
            # the first pass: parameter searches, every row's files and metrics
            T_FP=$EPOCHREALTIME
            # PNG decode of the input, for reference (rswenc/avifenc read PNG or PNM)
            speed_row libpng-read ref - 1
            for c in rsw opj ojph jpeg webp jxl avif; do
                is_avail $c || continue
                if [ $c = opj ]; then p=r24; else
                    log "speed: searching $c parameter for ~$TARGET bpp on the ${CW}x$CH crop"
                    p=$(find_param $c)
                fi
                LPARAM[$c]=$p
                if [ $c = rsw ]; then
                    speed_row rsw lossy "$p" 1
                    speed_row rsw lossy "$p" 2
                else
                    speed_row $c lossy "$p" 1
                fi
            done
            for c in rsw jls opj ojph jxl webp png; do
                is_avail $c || continue
                case $c in rsw) p=ll ;; jls) p=n0 ;; png) p=o2 ;; *) p=ll ;; esac
                speed_row $c lossless "$p" 1
                [ $c = rsw ] && speed_row rsw lossless "$p" 2
            done
            # issue 18: a bounded encode against a -q 75 encode of the same image
            if is_avail rsw; then
                speed_row rsw bounded e2 1
                speed_row rsw reference q75 1
            fi
            log "speed: first pass took $(sp_secs $(( $(usec "$EPOCHREALTIME") - $(usec "$T_FP") ))) s; $SPEED_RUNS timed round(s)"
            T_RO=$EPOCHREALTIME
            speed_rounds
            log "speed: the rounds took $(sp_secs $(( $(usec "$EPOCHREALTIME") - $(usec "$T_RO") ))) s"
            speed_write
            T_RO=$EPOCHREALTIME
            speed_pairs
            log "speed: the pairs took $(sp_secs $(( $(usec "$EPOCHREALTIME") - $(usec "$T_RO") ))) s"
            # per-kernel figures (checkasm --bench) and the -v time breakdown
            if is_avail rsw; then
                log "speed: checkasm --bench and the rswenc/rswdec -v breakdown (speed.sh hooks)"
                SPEED_PARTS=hooks SPEED_IMAGE=$LARGE.ppm SPEED_RSW_Q=${LPARAM[rsw]:-q75} SPEED_HLEVEL=3 \
                    SPEED_MD=$BENCH_OUT/results/kernels.md BENCH_NO_INSTALL=1 \
                    CHECKASM=${CHECKASM:-$RSW_TREE/build/tests/test_checkasm} \
                    bash "$HERE/speed.sh" > /dev/null 2> "$BENCH_OUT/tmp/speed-hooks.log" ||
                    fail "speed.sh hooks: $(tail -c 300 "$BENCH_OUT/tmp/speed-hooks.log" | tr '\n' ' ')"
            fi
        else
            fail "building the large image"
        fi
    fi
    section_time speed "$T_SP"
fi

# ======================================================================
# Memory on big images (issue 14): memory.sh, BENCH_HUGE=1 for 32768x32768
# ======================================================================
rm -f "$BENCH_OUT/results/memory.md"
if [ "${BENCH_SKIP_SPEED:-0}" != 1 ] && [ "${BENCH_SKIP_MEMORY:-0}" != 1 ] && want memory && is_avail rsw && [ $HAVE_TIME = 1 ]; then
    T_ME=$EPOCHREALTIME
    ms=8192; [ $QUICK = 1 ] && ms=4096
    log "memory: ${ms}x$ms decode, --level 3, --region$([ "${BENCH_HUGE:-0}" = 1 ] && echo '; 16384 and 32768 encode + decode')"
    MEM_SIZE=${MEM_SIZE:-$ms} MEM_MD=$BENCH_OUT/results/memory.md BENCH_NO_INSTALL=1 \
        bash "$HERE/memory.sh" > /dev/null 2> "$BENCH_OUT/tmp/memory.log" ||
        fail "memory.sh: $(tail -c 300 "$BENCH_OUT/tmp/memory.log" | tr '\n' ' ')"
    section_time memory "$T_ME"
fi

# ======================================================================
# Progressive decoding
# ======================================================================
# prefix_for CODEC FILE LEVEL REF OUTPNM: smallest prefix (bytes, within
# ~0.4 %) whose decode at LEVEL equals REF (the decode of the whole file).
dec_level() { # CODEC FILE LEVEL OUT [BYTES]
    local c=$1 f=$2 k=$3 o=$4 nb=${5:-}
    rm -f "$o"
    if [ $c = rsw ]; then
        local bb=(); [ -n "$nb" ] && bb=(--bytes "$nb")
        "$RSWDEC" "$f" --level "$k" "${bb[@]}" --threads 1 -o "$o" 2> /dev/null
        local r=$?; [ $r = 0 ] || [ $r = 5 ]
    else
        local src=$f
        if [ -n "$nb" ]; then head -c "$nb" "$f" > "$SCRATCH/prefix.j2k"; src=$SCRATCH/prefix.j2k; fi
        opj_decompress -i "$src" -o "$o" -r "$k" -allow-partial -threads 1 > /dev/null 2>&1
    fi
    [ -s "$o" ]
}
prefix_for() {
    local c=$1 f=$2 k=$3 ref=$4 o=$5 size lo hi mid m
    size=$(stat -c %s "$f")
    lo=0 hi=$size
    local tol=$(( size / 256 )); [ $tol -lt 32 ] && tol=32
    while [ $((hi - lo)) -gt $tol ]; do
        mid=$(( (lo + hi) / 2 ))
        if dec_level $c "$f" "$k" "$o" $mid && m=$("$BENCH_BIN/metrics" "$ref" "$o" 2> /dev/null) &&
            [[ $m == *" maxerr=0 "* ]]; then hi=$mid; else lo=$mid; fi
    done
    echo $hi
}
# prog_row LABEL CODEC FILE NPIX: bytes/time for levels 3, 1, 0
prog_row() {
    local label=$1 c=$2 f=$3 size k pre
    size=$(stat -c %s "$f")
    pre=rsw; [ $c = opj ] && pre=j2k
    local row="$label\t$c\t$size"
    for k in 3 1 0; do
        local out=$SCRATCH/lv$k.pnm; [ $c = opj ] && out=$SCRATCH/lv$k.ppm
        local cmd=("$RSWDEC" "$f" --level $k --threads 1 -o "$out")
        [ $c = opj ] && cmd=(opj_decompress -i "$f" -o "$out" -r $k -threads 1)
        rm -f "$out"
        if ! timed "$c level $k" 1 3 "${cmd[@]}"; then row="$row\tNA\tNA"; continue; fi
        local t=$T_BEST nb=$size
        [ $k != 0 ] && nb=$(prefix_for $c "$f" $k "$out" "$SCRATCH/lvp.${out##*.}")
        row="$row\t$nb\t$t"
        if [ $k = 3 ]; then # time to first image from a prefix of nb bytes
            local t0 t1
            if [ $c = rsw ]; then
                t0=$EPOCHREALTIME
                head -c "$nb" "$f" | "${PIN1[@]}" "$RSWDEC" - --level 3 --threads 1 -o "$SCRATCH/first.pnm" 2> /dev/null
                t1=$EPOCHREALTIME
            else
                head -c "$nb" "$f" > "$SCRATCH/first.j2k"
                t0=$EPOCHREALTIME
                "${PIN1[@]}" opj_decompress -i "$SCRATCH/first.j2k" -o "$SCRATCH/first.ppm" -r 3 -allow-partial -threads 1 > /dev/null 2>&1
                t1=$EPOCHREALTIME
            fi
            TTFI=$(awk -v u=$(( $(usec "$t1") - $(usec "$t0") )) 'BEGIN{printf "%.3f", u / 1e6}')
        fi
    done
    # rsw --frames from a pipe: time until frame_00.png exists
    local tf=NA
    if [ $c = rsw ]; then
        local fd=$SCRATCH/frames; rm -rf "$fd"; mkdir -p "$fd"
        local t0=$EPOCHREALTIME
        (cat "$f" | "$RSWDEC" --frames "$fd" - --threads 1 > /dev/null 2>&1) &
        local fp=$!
        while kill -0 $fp 2> /dev/null && ! compgen -G "$fd/frame_00*" > /dev/null; do sleep 0.002; done
        if compgen -G "$fd/frame_00*" > /dev/null; then
            tf=$(awk -v u=$(( $(usec "$EPOCHREALTIME") - $(usec "$t0") )) 'BEGIN{printf "%.3f", u / 1e6}')
        fi
        wait $fp
        rm -rf "$fd"
    fi
    printf "$row\t%s\t%s\n" "$TTFI" "$tf" >> "$BENCH_OUT/results/prog.tsv"
}

if [ "${BENCH_SKIP_SPEED:-0}" != 1 ] && want prog && is_avail rsw && [ -n "${IMGS[photo]:-}" ]; then
    T_PR=$EPOCHREALTIME
    [ -n "$SCRATCH" ] || mkscratch
    qp=${LPARAM[rsw]:-q75}
    log "progressive: rsw $qp and OpenJPEG RPCL at the same bpp"
    items=()
    [ -s "${LARGE:-/nonexistent}.png" ] && items+=("$LARGE")
    for n in ${IMGS[photo]}; do items+=("$BENCH_OUT/img/photo/$n"); done
    for b in "${items[@]}"; do
        label=$(basename "$b")
        read -r W H C BD < "$b.info"
        if ! bash "$CODECS_SH" enc rsw "$qp" "$b" "$SCRATCH/p.rsw" 0 2> "$SCRATCH/err"; then
            fail "progressive rsw $label: $(head -c 200 "$SCRATCH/err")"; continue
        fi
        prog_row "$label" rsw "$SCRATCH/p.rsw"
        if is_avail opj; then
            sz=$(stat -c %s "$SCRATCH/p.rsw")
            r=$(awk -v s=$sz -v w=$W -v h=$H -v c=$C -v d=$BD 'BEGIN{printf "%.4f", w*h*c*d/(8*s)}')
            if bash "$CODECS_SH" enc opj "r$r,rpcl" "$b" "$SCRATCH/p.j2k" 1 2> "$SCRATCH/err"; then
                prog_row "$label" opj "$SCRATCH/p.j2k"
            else
                fail "progressive opj $label: $(head -c 200 "$SCRATCH/err")"
            fi
        fi
        log "progressive: $label done"
    done
    section_time prog "$T_PR"
fi

# ======================================================================
# Tile seams (rsw --tile; OpenJPEG -t as a reference at the same bpp)
# ======================================================================
# seam_one LABEL BASE Q TILE: rsw at quality Q with tile TILE ('' = the
# default, read back from rswdec --info) and OpenJPEG -t at the same bpp
seam_one() {
    local label=$1 b=$2 q=$3 t=$4 W H C BD p=$3
    read -r W H C BD < "$b.info"
    [ -n "$t" ] && p="$q,t$t"
    rm -f "$SCRATCH"/sd.*
    if ! bash "$CODECS_SH" enc rsw "$p" "$b" "$SCRATCH/s.rsw" 0 2> "$SCRATCH/err" ||
        ! bash "$CODECS_SH" dec rsw "$SCRATCH/s.rsw" "$SCRATCH/sd" 0 "$b" 2>> "$SCRATCH/err"; then
        fail "seam rsw $p $label: $(head -c 200 "$SCRATCH/err" | tr '\n' ' ')"; return 1
    fi
    if [ -z "$t" ]; then
        t=$("$RSWDEC" --info "$SCRATCH/s.rsw" 2> /dev/null | sed -n 's/^tile size: \([0-9]*\).*/\1/p')
        [ -n "$t" ] || { fail "seam $label: no tile size in rswdec --info"; return 1; }
    fi
    local sz m r
    sz=$(stat -c %s "$SCRATCH/s.rsw")
    m=$("$BENCH_BIN/metrics" --seam "$t" "$b.png" "$(ls "$SCRATCH"/sd.* | head -1)") || { fail "seam metrics $label"; return 1; }
    echo -e "$label\trsw\t$q\t$t\t$(awk -v s=$sz -v w=$W -v h=$H 'BEGIN{printf "%.4f", s*8/(w*h)}')\t$m" >> "$BENCH_OUT/results/seam.tsv"
    is_avail opj || return 0
    r=$(awk -v s=$sz -v w=$W -v h=$H -v c=$C -v d=$BD 'BEGIN{printf "%.4f", w*h*c*d/(8*s)}')
    if opj_compress -i "$b.png" -o "$SCRATCH/s.j2k" -I -r "$r" -t "$t,$t" > /dev/null 2> "$SCRATCH/err" &&
        opj_decompress -i "$SCRATCH/s.j2k" -o "$SCRATCH/sj.png" > /dev/null 2>> "$SCRATCH/err"; then
        sz=$(stat -c %s "$SCRATCH/s.j2k")
        m=$("$BENCH_BIN/metrics" --seam "$t" "$b.png" "$SCRATCH/sj.png") &&
            echo -e "$label\topj\t$q\t$t\t$(awk -v s=$sz -v w=$W -v h=$H 'BEGIN{printf "%.4f", s*8/(w*h)}')\t$m" >> "$BENCH_OUT/results/seam.tsv"
    else
        fail "seam opj -t $t $label: $(head -c 200 "$SCRATCH/err" | tr '\n' ' ')"
    fi
}
if want seam && is_avail rsw && [ -n "${IMGS[photo]:-}" ]; then
    T_SE=$EPOCHREALTIME
    [ -n "$SCRATCH" ] || mkscratch
    log "tile seams"
    tiles="64 128 256"; qs="q30 q60 q85"
    [ $QUICK = 1 ] && tiles="64 128" qs="q50"
    for n in ${IMGS[photo]}; do
        for q in $qs; do
            for t in $tiles; do seam_one "$n" "$BENCH_OUT/img/photo/$n" "$q" "$t"; done
        done
    done
    # the large image with the default tiling and with 256, at its ~1 bpp quality
    if [ -s "${LARGE:-/nonexistent}.png" ] && [ -n "${LPARAM[rsw]:-}" ]; then
        seam_one large "$LARGE" "${LPARAM[rsw]}" ""
        seam_one large "$LARGE" "${LPARAM[rsw]}" 256
    fi
    section_time seam "$T_SE"
fi

# ======================================================================
# Signals and curves (issue 16): signal.sh, appended to RESULTS.md
# ======================================================================
rm -f "$BENCH_OUT/results/signal.md"
if [ "${BENCH_SKIP_SIGNAL:-0}" != 1 ] && want signal; then
    T_SG=$EPOCHREALTIME
    log "signals and curves: lossless audio, bounded signals, curves, rules (signal.sh)"
    BENCH_DIR=$BENCH_DIR SIGNAL_MD=$BENCH_OUT/results/signal.md \
        SIGNAL_SVG=$(dirname "$RESULTS_MD")/curve_levels.svg SIGNAL_SVG_REL=curve_levels.svg \
        bash "$HERE/signal.sh" > /dev/null 2> "$BENCH_OUT/tmp/signal.log" ||
        fail "signal.sh: $(tail -c 300 "$BENCH_OUT/tmp/signal.log" | tr '\n' ' ')"
    grep -q 'FAILED:' "$BENCH_OUT/results/signal.md" 2> /dev/null && fail "signal.sh: failures listed in its section"
    section_time signal "$T_SG"
elif want signal; then
    note "signals and curves skipped (BENCH_SKIP_SIGNAL=1)"
fi

# ======================================================================
# Report and plots
# ======================================================================
section_time total "$T_START"
for c in "${AVAIL[@]}"; do meta "param_large_$c" "${LPARAM[$c]:-}"; done
log "writing $RESULTS_MD"
rm -f "$BENCH_OUT"/plot/*
if python3 "$HERE/report.py" "$BENCH_OUT/results" "$RESULTS_MD" "$BENCH_OUT/plot" "$FAILLOG" "$NOTES" "$(dirname "$RESULTS_MD")"; then
    if command -v gnuplot > /dev/null; then
        for gp in "$BENCH_OUT"/plot/rd_*.gp; do
            [ -f "$gp" ] || continue
            gnuplot "$gp" 2> "$BENCH_OUT/tmp/gnuplot.log" || fail "gnuplot $(basename "$gp"): $(head -c 200 "$BENCH_OUT/tmp/gnuplot.log")"
        done
    else
        note "gnuplot missing: no plots"
    fi
else
    fail "report.py"
fi
if [ -s "$BENCH_OUT/results/signal.md" ] && [ -s "$RESULTS_MD" ]; then
    { echo; cat "$BENCH_OUT/results/signal.md"; } >> "$RESULTS_MD"
fi
nf=$(wc -l < "$FAILLOG")
log "done in $(( ($(usec "$EPOCHREALTIME") - $(usec "$T_START")) / 1000000 )) s; $nf failure(s) (see $FAILLOG); report: $RESULTS_MD"
exit 0
