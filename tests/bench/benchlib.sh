# tests/bench/benchlib.sh - helpers shared by speed.sh and memory.sh (sourced,
# not run).  Benchmark-only.
#
# Defines BL_ROOT (repository), BL_HERE (tests/bench), BENCH_OUT (default
# build/bench), BENCH_BIN, BENCH_DIR (corpus, default ../shared/corpus) and:
#   bl_log MSG                 progress line on stderr
#   bl_peers PROBE:PKG...      apt-get what is missing (root, apt, and not
#                              BENCH_NO_INSTALL=1); never fails
#   bl_have PROBE              command name or absolute path exists
#   bl_helper NAME LIBS...     tests/bench/NAME.c -> BENCH_BIN/NAME (rebuilt
#                              when a source is newer; atomic rename)
#   bl_cpu                     CPU model (lscpu)
#   bl_photos                  BL_PHOTOS=(corpus photo/*.png)
#   bl_mosaic W H OUT          the bench's photo mosaic (500x500 blocks, as
#                              run.sh's large image) streamed to OUT as PPM
#   bl_mosaic_cached W H       same, cached in BENCH_OUT/speed; prints path
#   bl_run PREFIX CMD...       runs CMD under /usr/bin/time -v; sets TM_WALL
#                              (s), TM_CPU (user+sys s), TM_USER, TM_SYS, TM_RSS (KiB, or
#                              empty), TM_RC; stdout/stderr in PREFIX.out/.err
#   bl_median X...             median of numbers
#   bl_rsw_q                   rsw -q giving ~1 bpp on the 2048x2048 top-left
#                              of the mosaic (searched once, cached, checked)
#   bl_ppm_size PPM            prints "W H"
#   bl_scratch NEED_BYTES      prints a directory with room (/dev/shm, /tmp,
#                              BENCH_OUT/tmp), created by mktemp
BL_HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
BL_ROOT=$(cd "$BL_HERE/../.." && pwd)
BL_NAME=${BL_NAME:-bench}
BENCH_OUT=${BENCH_OUT:-$BL_ROOT/build/bench}
mkdir -p "$BENCH_OUT" || exit 1
BENCH_OUT=$(cd "$BENCH_OUT" && pwd)
BENCH_BIN=$BENCH_OUT/bin
BENCH_DIR=${BENCH_DIR:-$BL_ROOT/../shared/corpus}
mkdir -p "$BENCH_BIN" "$BENCH_OUT/speed" "$BENCH_OUT/tmp"
BL_MOSAIC_BLOCK=500

bl_log() { printf '[%s %s] %s\n' "$BL_NAME" "$(date +%H:%M:%S)" "$*" >&2; }
bl_have() { case $1 in /*) [ -e "$1" ] ;; *) command -v "$1" > /dev/null 2>&1 ;; esac; }
bl_usec() { local t=${1/./}; echo $((10#$t)); }

bl_peers() {
    local pp missing=() pkg
    for pp in "$@"; do bl_have "${pp%%:*}" || missing+=("${pp#*:}"); done
    [ ${#missing[@]} -gt 0 ] || return 0
    if [ "${BENCH_NO_INSTALL:-0}" = 1 ]; then
        bl_log "not installing (BENCH_NO_INSTALL=1): ${missing[*]}"; return 0
    fi
    if [ "$(id -u)" != 0 ] || ! command -v apt-get > /dev/null; then
        bl_log "cannot install (not root or no apt-get): ${missing[*]}"; return 0
    fi
    bl_log "installing: ${missing[*]}"
    apt-get update -qq > "$BENCH_OUT/tmp/apt-update.log" 2>&1 || bl_log "apt-get update failed (see $BENCH_OUT/tmp/apt-update.log)"
    for pkg in "${missing[@]}"; do
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$pkg" \
            > "$BENCH_OUT/tmp/apt-$pkg.log" 2>&1 || bl_log "apt-get install $pkg failed (see $BENCH_OUT/tmp/apt-$pkg.log)"
    done
    return 0
}

bl_helper() {
    local n=$1; shift
    local out=$BENCH_BIN/$n
    if [ -x "$out" ] && [ ! "$BL_HERE/$n.c" -nt "$out" ] && [ ! "$BL_HERE/pngio.h" -nt "$out" ]; then return 0; fi
    if ! cc -O2 -Wall -Wextra -o "$out.tmp.$$" "$BL_HERE/$n.c" "$@" 2> "$BENCH_OUT/tmp/cc-$n.log"; then
        bl_log "cannot compile $n: $(head -c 300 "$BENCH_OUT/tmp/cc-$n.log" | tr '\n' ' ')"
        rm -f "$out.tmp.$$"; return 1
    fi
    mv -f "$out.tmp.$$" "$out"
}

bl_cpu() { lscpu 2> /dev/null | sed -n 's/^Model name: *//p' | head -1; }

bl_photos() {
    BL_PHOTOS=()
    local f
    for f in "$BENCH_DIR"/photo/*.png; do [ -f "$f" ] && BL_PHOTOS+=("$f"); done
    [ ${#BL_PHOTOS[@]} -gt 0 ]
}

bl_mosaic() { # W H OUT
    bl_photos || { bl_log "no photos in $BENCH_DIR/photo"; return 1; }
    "$BENCH_BIN/imgtool" mosaic-ppm "$3" "$1" "$2" $BL_MOSAIC_BLOCK "${BL_PHOTOS[@]}"
}

bl_mosaic_cached() { # W H -> prints the path of the cached PPM
    bl_photos || { bl_log "no photos in $BENCH_DIR/photo"; return 1; }
    local out=$BENCH_OUT/speed/mosaic_${1}x$2.ppm key
    key=$( { printf '%s %s %s\n' "$1" "$2" $BL_MOSAIC_BLOCK; stat -c '%n %s %Y' "${BL_PHOTOS[@]}";
             cat "$BL_HERE/imgtool.c" "$BL_HERE/pngio.h"; } | md5sum | cut -c1-12)
    if [ -s "$out" ] && [ "$(cat "$out.key" 2> /dev/null)" = "$key" ]; then echo "$out"; return 0; fi
    bl_log "building the ${1}x$2 mosaic of ${#BL_PHOTOS[@]} photos ($out)"
    rm -f "$out.key"
    bl_mosaic "$1" "$2" "$out.tmp.$$" && mv -f "$out.tmp.$$" "$out" || { rm -f "$out.tmp.$$"; return 1; }
    echo "$key" > "$out.key"
    echo "$out"
}

# The command runs with stdin from /dev/null; BL_PIN (a taskset CPU list)
# pins it, BL_VLIMIT_KB caps its address space (ulimit -v).
bl_run() {
    local pre=$1; shift
    local pin=(); [ -n "${BL_PIN:-}" ] && command -v taskset > /dev/null && pin=(taskset -c "$BL_PIN")
    local t0 t1
    TM_RSS= TM_CPU= TM_USER= TM_SYS=
    t0=$EPOCHREALTIME
    if [ -x /usr/bin/time ]; then
        ( [ -n "${BL_VLIMIT_KB:-}" ] && ulimit -v "$BL_VLIMIT_KB"
          exec /usr/bin/time -v -o "$pre.time" "${pin[@]}" "$@" < /dev/null > "$pre.out" 2> "$pre.err" )
        TM_RC=$?
    else
        ( [ -n "${BL_VLIMIT_KB:-}" ] && ulimit -v "$BL_VLIMIT_KB"
          exec "${pin[@]}" "$@" < /dev/null > "$pre.out" 2> "$pre.err" )
        TM_RC=$?
    fi
    t1=$EPOCHREALTIME
    TM_WALL=$(awk -v u=$(( $(bl_usec "$t1") - $(bl_usec "$t0") )) 'BEGIN{printf "%.3f", u / 1e6}')
    if [ -s "$pre.time" ]; then
        TM_RSS=$(sed -n 's/^[[:space:]]*Maximum resident set size (kbytes): *//p' "$pre.time" | head -1)
        TM_CPU=$(awk -F': *' '/User time \(seconds\)/{u=$2} /System time \(seconds\)/{s=$2} END{if (u != "") printf "%.2f", u + s}' "$pre.time")
        TM_USER=$(awk -F': *' '/User time \(seconds\)/{print $2}' "$pre.time")
        TM_SYS=$(awk -F': *' '/System time \(seconds\)/{print $2}' "$pre.time")
    fi
    rm -f "$pre.time"
    return $TM_RC
}

bl_median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END{if (NR == 0) exit; if (NR % 2) print v[(NR+1)/2]; else printf "%.3f\n", (v[NR/2] + v[NR/2+1]) / 2}'; }

bl_bpp() { awk -v b="$(stat -c %s "$1")" -v n="$2" 'BEGIN{printf "%.4f", b * 8 / n}'; } # FILE NPIX

# bl_rsw_q [TARGET_BPP]: uses RSWENC; the search image is the top-left
# 2048x2048 of the mosaic (= run.sh's crop of its large image).  The cache
# (BENCH_OUT/speed/rsw_q.*) is kept while the cached quality still gives
# TARGET +-12 % with the current encoder; otherwise searched again.
bl_rsw_q() {
    local target=${1:-1.0} img cache q b
    img=$(bl_mosaic_cached 2048 2048) || return 1
    local npix=$((2048 * 2048))
    cache=$BENCH_OUT/speed/rsw_q.$(cat "$img.key").$target
    local tmp; tmp=$(mktemp -d "$BENCH_OUT/tmp/q.XXXXXX")
    _blq_probe() { rm -f "$tmp/p.rsw"; "$RSWENC" "$img" -o "$tmp/p.rsw" -q "$1" > /dev/null 2>&1 && bl_bpp "$tmp/p.rsw" $npix || echo 0; }
    if [ -s "$cache" ]; then
        q=$(cat "$cache"); b=$(_blq_probe "$q")
        if awk -v b="$b" -v t="$target" 'BEGIN{exit !(b > t * 0.88 && b < t * 1.12)}'; then bl_log "rsw -q $q (cached) gives $b bpp on the 2048x2048 search image"; rm -rf "$tmp"; echo "$q"; return 0; fi
        bl_log "cached rsw -q $q now gives $b bpp: searching again"
    fi
    local lo=1 hi=100 mid best= bestd= d
    while [ $((hi - lo)) -gt 1 ]; do
        mid=$(( (lo + hi) / 2 )); b=$(_blq_probe $mid)
        bl_log "  rsw -q $mid: $b bpp"
        d=$(awk -v b="$b" -v t="$target" 'BEGIN{d = b - t; print d < 0 ? -d : d}')
        if [ -z "$best" ] || awk -v d="$d" -v e="$bestd" 'BEGIN{exit !(d < e)}'; then best=$mid bestd=$d; fi
        if awk -v b="$b" -v t="$target" 'BEGIN{exit !(b > t)}'; then hi=$mid; else lo=$mid; fi
    done
    for mid in $lo $hi; do
        [ "$mid" = "$best" ] && continue
        b=$(_blq_probe $mid)
        d=$(awk -v b="$b" -v t="$target" 'BEGIN{d = b - t; print d < 0 ? -d : d}')
        awk -v d="$d" -v e="$bestd" 'BEGIN{exit !(d < e)}' && best=$mid bestd=$d
    done
    rm -rf "$tmp"
    [ -n "$best" ] || return 1
    echo "$best" > "$cache"
    bl_log "rsw -q $best: closest to $target bpp on the search image (cached in $cache)"
    echo "$best"
}

bl_ppm_size() { # PPM -> "W H" (binary P6/P5 header without comments)
    head -c 64 "$1" | tr '\n' ' ' | awk '($1 == "P6" || $1 == "P5") {print $2, $3; exit}'
}

bl_scratch() { # NEED_BYTES
    local need=$1 d avail memavail
    memavail=$(awk '/^MemAvailable:/{printf "%d", $2 * 1024}' /proc/meminfo 2> /dev/null || echo 0)
    for d in /dev/shm /tmp "$BENCH_OUT/tmp"; do
        [ -d "$d" ] && [ -w "$d" ] || continue
        avail=$(df -P -B1 "$d" 2> /dev/null | awk 'NR==2{print $4}')
        [ -n "$avail" ] || continue
        # tmpfs is RAM: leave the codec 8 GiB (or half of what is available)
        if [ "$d" = /dev/shm ]; then
            local keep=$((8 << 30)); [ $((memavail / 2)) -lt $keep ] && keep=$((memavail / 2))
            [ $((memavail - need)) -ge $keep ] || continue
        fi
        if [ "$avail" -gt $((need + need / 10 + (256 << 20))) ]; then
            mktemp -d "$d/rswbench.XXXXXX"; return
        fi
    done
    return 1
}
