#!/bin/bash
# tests/bench/memory.sh - peak memory of rswenc/rswdec on big images (issue 14).
# Prints a Markdown report on stdout (also BENCH_OUT/speed/memory.md) with
# PASS/MISS against each target; progress on stderr.
#
# Input: the bench's photo mosaic (500x500 blocks of the corpus photos, as
# run.sh's large image), streamed as PPM by `imgtool mosaic-ppm` (the generator
# holds one row, never the image).  rsw at ~1 bpp (-q from the same cached
# search as speed.sh), default options otherwise (threads: all cores).  PPM
# in, PPM out; peak RSS from /usr/bin/time -v; one run each.
#   MEM_SIZE x MEM_SIZE (default 8192, 192 MiB raw):
#     encode (no target), decode to PPM (<= 1.25 x raw), --level 3 (<= 32 MiB),
#     a 1024x1024 --region at the centre (<= 32 MiB)
#   BENCH_HUGE=1, also 16384x16384 and 32768x32768 (3 GiB raw): encode from
#     PPM and decode to PPM, peak RSS <= 512 MiB + compressed size, and the
#     32768 time / the 16384 time <= 4.4 (4x the pixels; CPU seconds: wall
#     time on a shared machine, with files on disk or tmpfs as room allows,
#     is noise).  The verdict is on user CPU, the codec's own work; user +
#     sys is beside it with the kernel's time to write the same output bytes
#     (dd, 96 KiB blocks, to the same directory): on the KVM guests of this
#     project, writing 3 GiB to tmpfs cost 4.8-10.7x the system time of 768
#     MiB with dd alone, doing no compute at all
# Big files go where there is room (/dev/shm, /tmp, BENCH_OUT/tmp; see
# df -h in the report) and are deleted as soon as they are used.
#
# Environment: RSWENC, RSWDEC (default ./rswenc ./rswdec); MEM_SIZE; BENCH_HUGE;
#   MEM_HUGE_SIZES="A B" (default "16384 32768"; smaller to try the script);
#   MEM_CAP_MIB (address-space cap of each codec run, default 75 % of the
#   available memory less the tmpfs files: a decoder that would exhaust the
#   shared machine fails instead, and is reported as such); MEM_MD (report
#   file); BENCH_OUT, BENCH_DIR, BENCH_NO_INSTALL as in run.sh.
set -u
BL_NAME=memory
. "$(dirname "${BASH_SOURCE[0]}")/benchlib.sh"
cd "$BL_ROOT" || exit 1

RSWENC=${RSWENC:-$BL_ROOT/rswenc}
RSWDEC=${RSWDEC:-$BL_ROOT/rswdec}
SIZE=${MEM_SIZE:-8192}
HUGE=${BENCH_HUGE:-0}
MD=${MEM_MD:-$BENCH_OUT/speed/memory.md}
NOTES=()
note() { NOTES+=("$*"); bl_log "note: $*"; }
for t in "$RSWENC" "$RSWDEC"; do
    [ -x "$t" ] || { bl_log "$t not built (run make)"; exit 2; }
done
bl_peers /usr/bin/time:time /usr/include/png.h:libpng-dev
bl_helper imgtool -lpng -lm || exit 2
[ -x /usr/bin/time ] || { bl_log "/usr/bin/time missing (package time): no peak RSS"; exit 2; }

BIN=$(mktemp -d "$BENCH_OUT/tmp/membin.XXXXXX")
SCR=
cleanup() { rm -rf "$BIN"; [ -n "$SCR" ] && rm -rf "$SCR"; }
trap cleanup EXIT
cp "$RSWENC" "$BIN/rswenc" && cp "$RSWDEC" "$BIN/rswdec" || exit 2
RSW_ID="$(md5sum < "$RSWENC" | cut -c1-8)/$(md5sum < "$RSWDEC" | cut -c1-8)"
RSWENC_ORIG=$RSWENC RSWDEC_ORIG=$RSWDEC
RSWENC=$BIN/rswenc RSWDEC=$BIN/rswdec

CPU=$(bl_cpu)
DF=$(df -h /dev/shm /tmp 2> /dev/null)
bl_log "CPU: $CPU; disk:"; printf '%s\n' "$DF" >&2
Q=${SPEED_RSW_Q:-}
[ -n "$Q" ] || Q=$(bl_rsw_q 1.0)
Q=${Q#q}
[ -n "$Q" ] || { note "rsw quality search failed: -q 75"; Q=75; }

ROWS=()   # image|work|time|rss KiB|target KiB|target text|rc|output
addrow() { ROWS+=("$1|$2|$3|$4|$5|$6|$7|$8"); }
cmib() { awk -v b="$1" 'BEGIN{printf "%.1f", b / 1048576}'; } # bytes -> MiB
memavail_kb() { awk '/^MemAvailable:/{print $2}' /proc/meminfo; }

# scratch SIZE_BYTES: a fresh scratch directory with room; sets SCR and the cap
scratch() {
    [ -n "$SCR" ] && rm -rf "$SCR"
    SCR=$(bl_scratch "$1") || { SCR=; note "no directory with room for $(( $1 >> 20 )) MiB (df: /dev/shm /tmp $BENCH_OUT/tmp)"; return 1; }
    local onshm=0; [[ $SCR == /dev/shm/* ]] && onshm=$(( $1 >> 10 ))
    if [ -n "${MEM_CAP_MIB:-}" ]; then BL_VLIMIT_KB=$((MEM_CAP_MIB * 1024))
    else BL_VLIMIT_KB=$(( ($(memavail_kb) - onshm) * 3 / 4 )); fi
    bl_log "scratch $SCR; codec address space capped at $((BL_VLIMIT_KB >> 10)) MiB"
}

# one FILE-in, FILE-out run; records a row.  mrun IMAGE WORK TARGET_KIB TARGET_TEXT CMD...
mrun() {
    local img=$1 work=$2 tk=$3 tt=$4; shift 4
    bl_log "$img: $work"
    BL_VLIMIT_KB=$BL_VLIMIT_KB bl_run "$SCR/run" "$@"
    local rc=$TM_RC
    [ $rc = 0 ] || note "$img $work: exit $rc (address space capped at $((BL_VLIMIT_KB >> 10)) MiB, MEM_CAP_MIB): $(grep -v '^Command' "$SCR/run.err" | head -c 300 | tr '\n' ' ')"
    # the time ratio is taken on CPU seconds: on a shared machine, and with
    # the big files on disk or in RAM as room allows, wall time is noise
    LAST_T=${TM_USER:-$TM_WALL} LAST_TS=${TM_CPU:-} LAST_RC=$rc
    addrow "$img" "$work" "$TM_WALL (${TM_CPU:-?})" "${TM_RSS:-}" "$tk" "$tt" "$rc" ""
    bl_log "  $TM_WALL s (CPU ${TM_CPU:-?} s), peak RSS $(( ${TM_RSS:-0} >> 10 )) MiB, exit $rc"
}
outdesc() { # PPM -> "WxH" of the output, or "none"
    local s; s=$( [ -s "$1" ] && bl_ppm_size "$1")
    [ -n "$s" ] && echo "${s/ /x}" || echo none
}

# ---- MEM_SIZE: full decode, level 3, region ---------------------------------------
RAW=$((SIZE * SIZE * 3))
if scratch $((RAW + RAW / 4)); then
    bl_log "generating ${SIZE}x$SIZE mosaic ($((RAW >> 20)) MiB)"
    if bl_mosaic $SIZE $SIZE "$SCR/in.ppm"; then
        mrun "${SIZE}x$SIZE" "encode, PPM in" "" "–" "$RSWENC" "$SCR/in.ppm" -o "$SCR/x.rsw" -q "$Q"
        rm -f "$SCR/in.ppm"
        if [ $LAST_RC = 0 ] && [ -s "$SCR/x.rsw" ]; then
            CB=$(stat -c %s "$SCR/x.rsw")
            ROWS[${#ROWS[@]}-1]=${ROWS[${#ROWS[@]}-1]%|*}"|$(cmib $CB) MiB ($(bl_bpp "$SCR/x.rsw" $((SIZE * SIZE))) bpp)"
            mrun "${SIZE}x$SIZE" "decode to PPM" $((RAW * 5 / 4 >> 10)) "<= 1.25 x raw ($((RAW * 5 / 4 >> 20)) MiB)" \
                "$RSWDEC" "$SCR/x.rsw" -o "$SCR/out.ppm"
            ROWS[${#ROWS[@]}-1]=${ROWS[${#ROWS[@]}-1]%|*}"|$(outdesc "$SCR/out.ppm")"; rm -f "$SCR/out.ppm"
            mrun "${SIZE}x$SIZE" "decode --level 3" $((32 << 10)) "<= 32 MiB" "$RSWDEC" "$SCR/x.rsw" --level 3 -o "$SCR/out.ppm"
            ROWS[${#ROWS[@]}-1]=${ROWS[${#ROWS[@]}-1]%|*}"|$(outdesc "$SCR/out.ppm")"; rm -f "$SCR/out.ppm"
            X=$(( (SIZE - 1024) / 2 ))
            mrun "${SIZE}x$SIZE" "decode --region $X,$X,1024,1024" $((32 << 10)) "<= 32 MiB" \
                "$RSWDEC" "$SCR/x.rsw" --region "$X,$X,1024,1024" -o "$SCR/out.ppm"
            ROWS[${#ROWS[@]}-1]=${ROWS[${#ROWS[@]}-1]%|*}"|$(outdesc "$SCR/out.ppm")"; rm -f "$SCR/out.ppm"
        else
            note "${SIZE}x$SIZE: encode failed, no decode measured"
        fi
    else
        note "cannot generate the ${SIZE}x$SIZE mosaic"
    fi
    rm -rf "$SCR"; SCR=
fi

# ---- BENCH_HUGE: 16384 and 32768, encode + decode, time ratio -------------------------
declare -A HT
read -r HA HB <<< "${MEM_HUGE_SIZES:-16384 32768}" # (other sizes: to try the script quickly)
if [ "$HUGE" = 1 ]; then
    for N in $HA $HB; do
        RAW=$((N * N * 3))
        scratch $((RAW + RAW / 4)) || continue
        bl_log "generating ${N}x$N mosaic ($((RAW >> 20)) MiB), streaming"
        if ! bl_mosaic $N $N "$SCR/in.ppm"; then note "cannot generate the ${N}x$N mosaic"; continue; fi
        # the target needs the compressed size: filled in after the encode
        mrun "${N}x$N" "encode, PPM in" pending "<= 512 MiB + compressed" "$RSWENC" "$SCR/in.ppm" -o "$SCR/x.rsw" -q "$Q"
        ei=$((${#ROWS[@]} - 1))
        HT[enc$N]=$([ $LAST_RC = 0 ] && echo "$LAST_T") HT[encs$N]=$([ $LAST_RC = 0 ] && echo "$LAST_TS")
        rm -f "$SCR/in.ppm"
        if [ $LAST_RC = 0 ] && [ -s "$SCR/x.rsw" ]; then
            CB=$(stat -c %s "$SCR/x.rsw")
            TK=$(( (512 << 10) + (CB >> 10) )) TT="<= 512 MiB + compressed ($(cmib $(( (512 << 20) + CB ))) MiB)"
            IFS='|' read -r a b c d _ _ g _ <<< "${ROWS[$ei]}"
            ROWS[$ei]="$a|$b|$c|$d|$TK|$TT|$g|$(cmib $CB) MiB ($(bl_bpp "$SCR/x.rsw" $((N * N))) bpp)"
            # (above 2^28 pixels rswdec needs --max-pixels)
            mrun "${N}x$N" "decode to PPM" "$TK" "$TT" "$RSWDEC" "$SCR/x.rsw" --max-pixels 0 -o "$SCR/out.ppm"
            HT[dec$N]=$([ $LAST_RC = 0 ] && echo "$LAST_T") HT[decs$N]=$([ $LAST_RC = 0 ] && echo "$LAST_TS")
            ROWS[${#ROWS[@]}-1]=${ROWS[${#ROWS[@]}-1]%|*}"|$(outdesc "$SCR/out.ppm")"
            # the kernel alone writing as many bytes to the same place
            OB=$(stat -c %s "$SCR/out.ppm" 2> /dev/null || echo 0)
            rm -f "$SCR/out.ppm"
            BL_VLIMIT_KB= bl_run "$SCR/dd" dd if=/dev/zero of="$SCR/dd.bin" bs=96k count=$(( (OB + 98303) / 98304 ))
            HT[dd$N]=$TM_SYS
            rm -f "$SCR/dd.bin"
        fi
        rm -rf "$SCR"; SCR=
    done
fi

# ---- report ---------------------------------------------------------------------------
mib() { [ -n "$1" ] && awk -v k="$1" 'BEGIN{printf "%.1f", k / 1024}' || echo –; }
{
    echo "## rsw memory (tests/bench/memory.sh, issue 14)"
    echo
    echo "- CPU: $CPU, $(nproc) cores; $(free -g | awk '/^Mem:/{print $2 " GiB RAM"}'); date $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo "- rsw binaries $RSWENC_ORIG, $RSWDEC_ORIG (md5 $RSW_ID); \`-q $Q\` (~1 bpp), otherwise default options (threads: all cores)"
    echo "- input: RGB 8-bit mosaic of the corpus photos (500x500 blocks), PPM generated row by row;" \
        "PPM out; peak RSS = maximum resident set size from /usr/bin/time -v, one run each" \
        "(RAM-backed /dev/shm files are not counted in it)"
    echo "- BENCH_HUGE=$HUGE$([ "$HUGE" = 1 ] || echo " ($HA and $HB not run)")"
    echo
    echo "| image | work | time s: wall (CPU) | peak RSS MiB | target | result | output |"
    echo "|---|---|---|---|---|---|---|"
    for r in "${ROWS[@]}"; do
        IFS='|' read -r img work t rss tk tt rc outd <<< "$r"
        res=info
        if [ "$rc" != 0 ]; then res="FAIL (exit $rc)"; [ -n "$tk" ] && res="MISS (exit $rc)"
        elif [ -n "$tk" ] && [ -n "$rss" ]; then
            [ "$rss" -le "$tk" ] && res=PASS || res=MISS
        fi
        echo "| $img | $work | $t | $(mib "$rss") | ${tt:-–} | $res | ${outd:-} |"
    done
    echo
    if [ "$HUGE" = 1 ]; then
        ratio() { [ -n "$1" ] && [ -n "$2" ] && awk -v a="$1" -v b="$2" 'BEGIN{if (b > 0) printf "%.2f", a / b; else print "–"}' || echo –; }
        echo "| CPU time ratio $HB / $HA (4x the pixels) | user CPU s | user ratio | target | result | user + sys s | user + sys ratio | dd writing the output: sys s | dd ratio |"
        echo "|---|---|---|---|---|---|---|---|---|"
        for k in enc dec; do
            a=${HT[$k$HB]:-} b=${HT[$k$HA]:-}
            w=encode; [ $k = dec ] && w=decode
            dd="– | –"; [ $k = dec ] && dd="${HT[dd$HA]:-?} / ${HT[dd$HB]:-?} | $(ratio "${HT[dd$HB]:-}" "${HT[dd$HA]:-}")"
            us="${HT[${k}s$HA]:-?} / ${HT[${k}s$HB]:-?} | $(ratio "${HT[${k}s$HB]:-}" "${HT[${k}s$HA]:-}")"
            if [ -n "$a" ] && [ -n "$b" ]; then
                x=$(ratio "$a" "$b")
                echo "| $w | $b / $a | $x | <= 4.4 | $(awk -v x="$x" 'BEGIN{print (x <= 4.4) ? "PASS" : "MISS"}') | $us | $dd |"
            else
                echo "| $w | – | not measured (a run failed) | <= 4.4 | MISS | $us | $dd |"
            fi
        done
        echo
        echo "The verdict is on user CPU time (the codec's own work); system time is mostly the kernel"
        echo "allocating the output file's pages, whose cost on this virtual machine grows faster than"
        echo "the bytes: the dd columns are that cost alone, measured after each decode."
        echo
    fi
    echo "Disk at the start (\`df -h /dev/shm /tmp\`):"
    echo
    echo '```'
    printf '%s\n' "$DF"
    echo '```'
    echo
    if [ ${#NOTES[@]} -gt 0 ]; then
        echo "Notes:"; echo
        for n in "${NOTES[@]}"; do echo "- ${n//|/\\|}"; done
        echo
    fi
} > "$MD.$$"
mv "$MD.$$" "$MD"
cat "$MD"
