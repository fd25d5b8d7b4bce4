#!/usr/bin/env bash
# End-to-end tests of rswenc and rswdec (run by `make check` from the repo
# top, after `make all`).  Makes its own synthetic images with
# tests/cli_helper.c; uses ../shared/corpus too when it is there.
# Last line: "cli: N passed, M failed"; exit status non-zero on any failure.
set -u

cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)
# CLI_TEST_RSWENC / CLI_TEST_RSWDEC: other builds to test (e.g. an older
# one, to see that a new check fails there)
ENC=${CLI_TEST_RSWENC:-$ROOT/rswenc}
DEC=${CLI_TEST_RSWDEC:-$ROOT/rswdec}
CORPUS="${RSW_CORPUS:-$ROOT/../shared/corpus}"
# the version the tools must print, from the public header
VERSION=$(sed -n 's/^#define SRSW_VERSION_STRING "\(.*\)"/\1/p' include/srsw.h)
HCC=${CC:-cc}

mkdir -p build
T=$(mktemp -d "$ROOT/build/cli_test.XXXXXX") || exit 2
trap 'rm -rf "$T"' EXIT

pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() {
    fail=$((fail + 1))
    echo "FAIL: $*"
    if [ -s "$T/err" ]; then sed 's/^/    | /' "$T/err" | head -n 6; fi
}

# expect RC DESC CMD...: run CMD (stdout -> $T/out, stderr -> $T/err) and
# check its exit status.
expect() {
    local want=$1 desc=$2 rc
    shift 2
    "$@" >"$T/out" 2>"$T/err"
    rc=$?
    if [ "$rc" -eq "$want" ]; then ok; else bad "$desc: exit $rc, expected $want"; fi
    return 0
}
# check DESC CMD...: CMD must succeed (output kept in $T/out, $T/err).
check() {
    local desc=$1
    shift
    if "$@" >"$T/out" 2>"$T/err"; then ok; else bad "$desc"; fi
    return 0
}

for b in "$ENC" "$DEC"; do
    if [ ! -x "$b" ]; then
        echo "cli_test: $b not built (run make first)"
        echo "cli: 0 passed, 1 failed"
        exit 1
    fi
done

# ---- helper -------------------------------------------------------------
H="$T/helper"
# CFLAGS / LDFLAGS of the build (make check passes them): libsrsw.a may
# be a sanitizer build, whose runtime the helper must link too
# shellcheck disable=SC2086
if ! $HCC -O1 ${CFLAGS:-} -std=c11 -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc/cli \
        -o "$H" tests/cli_helper.c src/cli/image_io.c src/cli/image_reader.c src/cli/png_io.c src/cli/pnm_io.c \
        src/cli/sample_layout.c src/cli/cli_util.c \
        libsrsw.a ${LDFLAGS:-} -lpng -lz -lm -pthread 2>"$T/err"; then
    bad "compile tests/cli_helper.c"
    echo "cli: $pass passed, $fail failed"
    exit 1
fi
check "image_io self-test" "$H" selftest
dims() { "$H" dims "$1" 2>/dev/null; }

# ---- help, version, usage errors ------------------------------------------
for tool in "$ENC" "$DEC"; do
    n=$(basename "$tool")
    expect 0 "$n --help" "$tool" --help
    if grep -q "Exit status" "$T/out" && grep -q "^  4 " "$T/out"; then ok; else bad "$n --help lists exit codes"; fi
    expect 0 "$n -h" "$tool" -h
    expect 0 "$n --version" "$tool" --version
    if [ -n "$VERSION" ] && grep -qF "$VERSION" "$T/out"; then ok; else bad "$n --version prints the version ($VERSION)"; fi
    expect 1 "$n --bogus" "$tool" --bogus x -o y
    expect 1 "$n without input" "$tool" -o "$T/x"
    expect 1 "$n without -o" "$tool" "$T/nonexistent"
    expect 1 "$n --threads abc" "$tool" --threads abc x -o y
    expect 1 "$n two inputs" "$tool" a b -o y
done
expect 1 "rswenc -q 0" "$ENC" -q 0 x -o y
expect 1 "rswenc -q 101" "$ENC" -q 101 x -o y
expect 1 "rswenc -q 5x" "$ENC" -q 5x x -o y
expect 1 "rswenc --max-error -1" "$ENC" --max-error -1 x -o y
expect 1 "rswenc --coords bad" "$ENC" --coords bad x -o y
expect 1 "rswenc --tile 8" "$ENC" --tile 8 x -o y
expect 1 "rswenc -q without value" "$ENC" x -o y -q
expect 1 "rswenc --lossless --max-error 3" "$ENC" --lossless --max-error 3 x -o y
expect 1 "rswdec --level x" "$DEC" --level x in -o out
expect 1 "rswdec --region 1,2,3" "$DEC" --region 1,2,3 in -o out
expect 1 "rswdec --region 1,2,0,4" "$DEC" --region 1,2,0,4 in -o out
expect 1 "rswdec --bytes -5" "$DEC" --bytes -5 in -o out
if grep -q "rswdec" "$T/err"; then ok; else bad "usage error message names the tool"; fi

# ---- synthetic sources -------------------------------------------------------
# src_C_D.{pgm,ppm,pam}: 37x29 (odd sizes), C channels, D bits.
W=37
HGT=29
ext_for() { case $1 in 1) echo pgm ;; 3) echo ppm ;; *) echo pam ;; esac; }
for c in 1 2 3 4; do
    for d in 8 16; do
        e=$(ext_for $c)
        "$H" gen $W $HGT $c $d $((c * 10 + d)) "$T/src_${c}_$d.$e" || bad "gen $c $d"
        "$H" gen $W $HGT $c $d $((c * 10 + d)) "$T/srcpng_${c}_$d.png" || bad "gen png $c $d"
    done
done
"$H" gen 40 24 3 12 7 "$T/src_3_12.ppm" || bad "gen 12-bit"
"$H" gen 40 24 1 5 8 "$T/src_1_5.pgm" || bad "gen 5-bit"

# ---- lossless round trips: PNM bytes identical, PNG samples identical -----
for c in 1 2 3 4; do
    for d in 8 16; do
        e=$(ext_for $c)
        s="$T/src_${c}_$d.$e"
        r="$T/l_${c}_$d.rsw"
        expect 0 "lossless encode c$c d$d" "$ENC" --lossless "$s" -o "$r"
        expect 0 "lossless decode c$c d$d to .$e" "$DEC" "$r" -o "$T/l_${c}_$d.$e"
        if cmp -s "$s" "$T/l_${c}_$d.$e"; then ok; else bad "lossless c$c d$d: PNM bytes differ"; fi
        expect 0 "lossless decode c$c d$d to .png" "$DEC" "$r" -o "$T/l_${c}_$d.png"
        expect 0 "lossless c$c d$d: PNG samples identical" "$H" cmp "$s" "$T/l_${c}_$d.png" 0
        # PNG input
        expect 0 "lossless encode PNG c$c d$d" "$ENC" --lossless "$T/srcpng_${c}_$d.png" -o "$T/lp.rsw"
        expect 0 "lossless decode PNG c$c d$d" "$DEC" "$T/lp.rsw" -o "$T/lp.png"
        expect 0 "lossless PNG c$c d$d identical" "$H" cmp "$T/srcpng_${c}_$d.png" "$T/lp.png" 0
    done
done
for sd in 3_12.ppm 1_5.pgm; do
    expect 0 "lossless encode $sd" "$ENC" --lossless "$T/src_$sd" -o "$T/odd.rsw"
    expect 0 "lossless decode $sd" "$DEC" "$T/odd.rsw" -o "$T/odd_$sd"
    if cmp -s "$T/src_$sd" "$T/odd_$sd"; then ok; else bad "lossless $sd: PNM bytes differ"; fi
    expect 0 "decode $sd to PNG" "$DEC" "$T/odd.rsw" -o "$T/odd.png"
    expect 0 "$sd via PNG (sBIT) keeps depth and samples" "$H" cmpcoded "$T/src_$sd" "$T/odd.png" 0
done

# ---- error-bounded and lossy -------------------------------------------------
for c in 1 2 3 4; do
    for d in 8 16; do
        e=$(ext_for $c)
        s="$T/src_${c}_$d.$e"
        expect 0 "max-error 3 encode c$c d$d" "$ENC" --max-error 3 "$s" -o "$T/m.rsw"
        expect 0 "max-error 3 decode c$c d$d" "$DEC" "$T/m.rsw" -o "$T/m.$e"
        expect 0 "max-error 3 c$c d$d: max abs error <= 3" "$H" cmp "$s" "$T/m.$e" 3
    done
done
s="$T/src_3_8.ppm"
expect 0 "lossy encode -q 40" "$ENC" -q 40 "$s" -o "$T/q.rsw"
expect 0 "lossy decode" "$DEC" "$T/q.rsw" -o "$T/q.ppm"
if [ "$(dims "$T/q.ppm")" = "$W $HGT 3 8" ]; then ok; else bad "lossy decode keeps shape"; fi
expect 0 "encode with --levels 2 --tile 16 --threads 1 --coords paper" \
    "$ENC" --levels 2 --tile 16 --threads 1 --coords paper --max-error 1 "$s" -o "$T/opt.rsw"
expect 0 "decode it" "$DEC" --threads 1 "$T/opt.rsw" -o "$T/opt.ppm"
expect 0 "options file within bound 1" "$H" cmp "$s" "$T/opt.ppm" 1
expect 0 "--quality=60 form" "$ENC" --quality=60 "$s" -o "$T/q60.rsw"

# ---- the image's rules: --filter cubic|chaikin|faber ---------------------------
# lossless exact and --max-error 3 within 3 with each rule (PNG and PNM in,
# 8 and 16 bits), --info names the rule; dlg (a closed rule) and unknown
# names are usage errors that write nothing
for r in cubic chaikin faber; do
    for src in "$T/srcpng_3_8.png" "$T/srcpng_1_16.png" "$T/src_3_8.ppm"; do
        b=$(basename "$src")
        expect 0 "--filter $r lossless encode $b" "$ENC" --filter $r --lossless "$src" -o "$T/fr.rsw"
        expect 0 "--filter $r lossless decode $b" "$DEC" "$T/fr.rsw" -o "$T/fr.png"
        expect 0 "--filter $r lossless $b identical" "$H" cmp "$src" "$T/fr.png" 0
        expect 0 "--filter $r --max-error 3 encode $b" "$ENC" --filter $r --max-error 3 "$src" -o "$T/fr3.rsw"
        expect 0 "--filter $r --max-error 3 decode $b" "$DEC" "$T/fr3.rsw" -o "$T/fr3.png"
        expect 0 "--filter $r --max-error 3 $b within 3" "$H" cmp "$src" "$T/fr3.png" 3
    done
    expect 0 "rswdec --info of a --filter $r file" "$DEC" --info "$T/fr.rsw"
    case $r in
        cubic) want="filter: 1 (open cubic B-spline" ;;
        chaikin) want="filter: 2 (open Chaikin" ;;
        faber) want="filter: 3 (open Faber" ;;
    esac
    if grep -qF "$want" "$T/out"; then ok; else bad "rswdec --info names the filter $r ('$want')"; fi
    # lossy, paper's coordinates, small tiles, a level render
    expect 0 "--filter $r -q 50 --coords paper --tile 16" "$ENC" --filter $r -q 50 --coords paper --tile 16 \
        "$T/srcpng_3_8.png" -o "$T/frq.rsw"
    expect 0 "--filter $r lossy decode" "$DEC" "$T/frq.rsw" -o "$T/frq.png"
    if [ "$(dims "$T/frq.png")" = "$W $HGT 3 8" ]; then ok; else bad "--filter $r lossy decode keeps shape"; fi
    expect 0 "--filter $r --level 1" "$DEC" --level 1 "$T/frq.rsw" -o "$T/frq1.png"
    if "$DEC" --info "$T/frq.rsw" | grep -qF "coordinates: 0 (paper)"; then ok; else bad "--filter $r --coords paper: --info"; fi
done
expect 0 "--filter=faber form" "$ENC" --filter=faber --lossless "$T/srcpng_1_8.png" -o "$T/fe.rsw"
expect 0 "--filter=faber decode" "$DEC" "$T/fe.rsw" -o "$T/fe.png"
expect 0 "--filter=faber identical" "$H" cmp "$T/srcpng_1_8.png" "$T/fe.png" 0
for r in dlg bogus DLG ""; do
    rm -f "$T/fx.rsw"
    expect 1 "rswenc --filter '$r' on a PNG" "$ENC" "$T/srcpng_3_8.png" --filter "$r" -o "$T/fx.rsw"
    if [ -s "$T/err" ] && [ ! -e "$T/fx.rsw" ]; then ok; else bad "--filter '$r' on a PNG: a message, nothing written"; fi
done
if "$ENC" "$T/srcpng_3_8.png" --filter dlg -o "$T/fx.rsw" 2>&1 | grep -q "dlg"; then ok; else bad "--filter dlg: the message names dlg"; fi
expect 1 "rswenc --filter without a value" "$ENC" "$T/srcpng_3_8.png" -o "$T/fx.rsw" --filter

# ---- verbose and --psnr ----------------------------------------------------
expect 0 "rswenc -v --psnr" "$ENC" -v --psnr --max-error 2 "$s" -o "$T/v.rsw"
if grep -q "bpp" "$T/err" && grep -q "37x29" "$T/err"; then ok; else bad "-v reports size and bpp"; fi
if grep -q "PSNR" "$T/err" && grep -q "max abs error" "$T/err"; then ok; else bad "--psnr reports PSNR"; fi
if grep -qi "certified" "$T/err"; then ok; else bad "-v reports the certified bound"; fi
expect 0 "rswenc --psnr --lossless" "$ENC" --psnr --lossless "$s" -o "$T/v.rsw"
if grep -q "inf" "$T/err"; then ok; else bad "--psnr lossless reports inf"; fi
expect 0 "rswdec -v" "$DEC" -v "$T/v.rsw" -o "$T/v.png"
if grep -q "time" "$T/err"; then ok; else bad "rswdec -v reports time"; fi

# ---- stdin / stdout ----------------------------------------------------------
if "$ENC" --lossless - -o - <"$s" >"$T/pipe.rsw" 2>"$T/err"; then ok; else bad "rswenc stdin to stdout"; fi
if "$DEC" - -o - <"$T/pipe.rsw" >"$T/pipe.png" 2>"$T/err"; then ok; else bad "rswdec stdin to stdout"; fi
if [ "$(head -c 4 "$T/pipe.png" | od -An -c | tr -d ' ')" = "211PNG" ]; then ok; else bad "stdout output is PNG"; fi
expect 0 "stdin/stdout round trip identical" "$H" cmp "$s" "$T/pipe.png" 0
if cat "$T/pipe.rsw" | "$DEC" - -o "$T/pipe.ppm" 2>"$T/err" && cmp -s "$s" "$T/pipe.ppm"; then ok; else bad "rswdec from a pipe to .ppm"; fi
if cat "$T/srcpng_4_16.png" | "$ENC" --lossless - -o "$T/pipe2.rsw" 2>"$T/err"; then ok; else bad "rswenc PNG from a pipe"; fi

# ---- output format by extension ---------------------------------------------
r="$T/l_1_8.rsw"
magic() { head -c 2 "$1"; }
expect 0 "decode to .pgm" "$DEC" "$r" -o "$T/f.pgm"
if [ "$(magic "$T/f.pgm")" = "P5" ]; then ok; else bad ".pgm is P5"; fi
expect 0 "decode to .pam" "$DEC" "$r" -o "$T/f.pam"
if [ "$(magic "$T/f.pam")" = "P7" ]; then ok; else bad ".pam is P7"; fi
expect 0 "decode to .PNM" "$DEC" "$r" -o "$T/f.PNM"
if [ "$(magic "$T/f.PNM")" = "P5" ]; then ok; else bad ".PNM (gray) is P5"; fi
expect 0 "decode RGB to .ppm" "$DEC" "$T/l_3_8.rsw" -o "$T/f.ppm"
if [ "$(magic "$T/f.ppm")" = "P6" ]; then ok; else bad ".ppm is P6"; fi
expect 0 "decode RGBA to .pnm" "$DEC" "$T/l_4_8.rsw" -o "$T/f.pnm"
if [ "$(magic "$T/f.pnm")" = "P7" ]; then ok; else bad ".pnm (RGBA) is P7"; fi
expect 0 "decode to .img (PNG)" "$DEC" "$r" -o "$T/f.img"
if [ "$(head -c 4 "$T/f.img" | od -An -c | tr -d ' ')" = "211PNG" ]; then ok; else bad "unknown extension gives PNG"; fi
expect 4 "RGB to .pgm refused" "$DEC" "$T/l_3_8.rsw" -o "$T/f2.pgm"
if [ ! -e "$T/f2.pgm" ]; then ok; else bad "refused .pgm left a file"; fi
# format detected by content, not name
cp "$T/src_3_8.ppm" "$T/looks_like.png"
expect 0 "input format by magic bytes" "$ENC" --lossless "$T/looks_like.png" -o "$T/magic.rsw"

# ---- bad input -------------------------------------------------------------
printf 'this is not an image\n' >"$T/junk.png"
expect 2 "rswenc garbage input" "$ENC" "$T/junk.png" -o "$T/junk.rsw"
if grep -q "junk.png" "$T/err"; then ok; else bad "rswenc garbage message names the file"; fi
if [ ! -e "$T/junk.rsw" ]; then ok; else bad "no output after failed encode"; fi
expect 2 "rswenc missing input" "$ENC" "$T/does_not_exist.png" -o "$T/x.rsw"
expect 2 "rswenc empty input" "$ENC" - -o "$T/x.rsw" </dev/null
head -c 100 "$T/srcpng_3_8.png" >"$T/cut.png"
expect 2 "rswenc truncated PNG" "$ENC" "$T/cut.png" -o "$T/x.rsw"
if grep -q "truncated" "$T/err"; then ok; else bad "truncated PNG message"; fi
printf 'P5 0 5 255\n' >"$T/zero.pgm"
expect 2 "rswenc 0x5 PNM" "$ENC" "$T/zero.pgm" -o "$T/x.rsw"
if grep -q "0x5" "$T/err"; then ok; else bad "0x5 message"; fi
expect 2 "rswdec garbage input" "$DEC" "$T/junk.png" -o "$T/junk_out.png"
if [ -s "$T/err" ]; then ok; else bad "rswdec garbage gives a message"; fi
if [ ! -e "$T/junk_out.png" ]; then ok; else bad "rswdec garbage left output"; fi
expect 2 "rswdec missing input" "$DEC" "$T/does_not_exist.rsw" -o "$T/x.png"
# corrupt a byte in the middle of a valid file (CRC catches it)
sz=$(wc -c <"$T/l_3_8.rsw")
cp "$T/l_3_8.rsw" "$T/corrupt.rsw"
printf '\377' | dd of="$T/corrupt.rsw" bs=1 seek=$((sz / 2)) conv=notrunc 2>/dev/null
printf '\000' | dd of="$T/corrupt.rsw" bs=1 seek=$((sz / 2 + 1)) conv=notrunc 2>/dev/null
# damage after the header is like a truncation (issue 12): the best image of
# what came before it, exit 5, a warning naming the chunk and its offset;
# --strict refuses it (exit 2, nothing written)
expect 5 "rswdec corrupt input: the image before the damage" "$DEC" "$T/corrupt.rsw" -o "$T/corrupt.png"
if [ -s "$T/corrupt.png" ] && grep -q "damaged input: LEVL (chunk [0-9]*) at offset [0-9]*" "$T/err"; then ok; else
    bad "corrupt input: image written, warning names the chunk and offset"; fi
expect 2 "rswdec --strict corrupt input" "$DEC" --strict "$T/corrupt.rsw" -o "$T/corrupt_s.png"
if [ ! -e "$T/corrupt_s.png" ]; then ok; else bad "--strict corrupt input: nothing written"; fi

# ---- output failures: exit 4, nothing left, nothing clobbered ----------------
expect 4 "rswenc missing output dir" "$ENC" "$s" -o "$T/nodir/x.rsw"
if [ ! -e "$T/nodir" ]; then ok; else bad "missing dir: something was created"; fi
expect 4 "rswdec missing output dir" "$DEC" "$r" -o "$T/nodir/x.png"
mkdir "$T/adir"
expect 4 "rswenc output is a directory" "$ENC" "$s" -o "$T/adir"
printf 'keep me\n' >"$T/existing.rsw"
expect 2 "rswenc failing input, existing output" "$ENC" "$T/junk.png" -o "$T/existing.rsw"
if [ "$(cat "$T/existing.rsw")" = "keep me" ]; then ok; else bad "existing output clobbered by failed encode"; fi
printf 'keep me\n' >"$T/existing.png"
expect 2 "rswdec failing input, existing output" "$DEC" "$T/junk.png" -o "$T/existing.png"
if [ "$(cat "$T/existing.png")" = "keep me" ]; then ok; else bad "existing output clobbered by failed decode"; fi
expect 0 "rswenc replaces an existing output" "$ENC" --lossless "$s" -o "$T/existing.rsw"
if [ "$(head -c 7 "$T/existing.rsw")" != "keep me" ]; then ok; else bad "existing output not replaced"; fi
if ls -a "$T" | grep -q '^\..*\.[A-Za-z0-9]\{6\}$'; then bad "temporary files left behind"; else ok; fi

# ---- truncated input ---------------------------------------------------------
big="$T/src_big.ppm"
"$H" gen 160 120 3 8 99 "$big" || bad "gen big"
expect 0 "encode 160x120" "$ENC" --max-error 2 "$big" -o "$T/big.rsw"
sz=$(wc -c <"$T/big.rsw")
head -c $((sz * 2 / 3)) "$T/big.rsw" >"$T/trunc.rsw"
expect 5 "truncated input exits 5" "$DEC" "$T/trunc.rsw" -o "$T/trunc.png"
if [ "$(dims "$T/trunc.png")" = "160 120 3 8" ]; then ok; else bad "truncated input still gives a full-size image"; fi
if grep -qi "truncated" "$T/err" && grep -Eq "[0-9]+ of [0-9]+ segments complete" "$T/err"; then ok; else bad "truncation warning says what was complete"; fi
expect 2 "--strict on truncated input exits 2" "$DEC" --strict "$T/trunc.rsw" -o "$T/strict.png"
if [ ! -e "$T/strict.png" ]; then ok; else bad "--strict wrote output"; fi
expect 0 "--strict on complete input" "$DEC" --strict "$T/big.rsw" -o "$T/strict_ok.png"
expect 5 "--bytes N exits 5" "$DEC" --bytes $((sz / 2)) "$T/big.rsw" -o "$T/bytes.png"
if [ "$(dims "$T/bytes.png")" = "160 120 3 8" ]; then ok; else bad "--bytes output size"; fi
expect 2 "--bytes 0 exits 2" "$DEC" --bytes 0 "$T/big.rsw" -o "$T/bytes0.png"
expect 2 "--bytes 5 (header incomplete) exits 2" "$DEC" --bytes 5 "$T/big.rsw" -o "$T/bytes5.png"
expect 0 "--bytes beyond the size" "$DEC" --bytes $((sz * 4)) "$T/big.rsw" -o "$T/bytesall.png"
if head -c $((sz * 2 / 3)) "$T/big.rsw" | "$DEC" - -o "$T/trunc_pipe.png" 2>"$T/err"; then
    bad "truncated stdin should exit 5"
else
    [ $? -eq 5 ] && ok || bad "truncated stdin should exit 5"
fi

# ---- --info --------------------------------------------------------------------
expect 0 "--info" "$DEC" --info "$T/big.rsw"
if grep -q "^chunks:" "$T/out" && [ "$(grep -c "crc ok" "$T/out")" -ge 2 ]; then ok; else bad "--info prints the chunk list"; fi
if grep -q "160x120" "$T/out" && grep -q "levels:" "$T/out"; then ok; else bad "--info prints header fields"; fi
if grep -q "certified max error: 2" "$T/out"; then ok; else bad "--info prints the certified bound"; fi
expect 0 "--info on truncated input" "$DEC" --info "$T/trunc.rsw"
if grep -q "TRUNCATED" "$T/out"; then ok; else bad "--info reports truncation"; fi
expect 2 "--info on garbage" "$DEC" --info "$T/junk.png"

# ---- the input read in strips ------------------------------------------------
# rswenc reads PNM and non-interlaced PNG row by row and codes one tile row
# at a time; --psnr reads the image whole first.  Both, and standard input,
# must give the same file (lossy and bounded), over several tile rows.
for c in 1 2 3 4; do
    for d in 8 16; do
        e=$(ext_for $c)
        for f in "$T/strip_${c}_$d.$e" "$T/strip_${c}_$d.png"; do
            "$H" gen 150 97 $c $d $((c + d)) "$f" || bad "gen strip $c $d"
            for o in "-q 60" "--max-error 2"; do
                expect 0 "strips: encode ${f##*/} $o" "$ENC" $o --tile 32 "$f" -o "$T/s1.rsw"
                expect 0 "whole (--psnr): encode ${f##*/} $o" "$ENC" $o --tile 32 --psnr "$f" -o "$T/s2.rsw"
                if cmp -s "$T/s1.rsw" "$T/s2.rsw"; then ok; else bad "strips and whole image differ: ${f##*/} $o"; fi
                expect 0 "strips from stdin: ${f##*/} $o" sh -c "'$ENC' $o --tile 32 - -o '$T/s3.rsw' < '$f'"
                if cmp -s "$T/s1.rsw" "$T/s3.rsw"; then ok; else bad "stdin and file differ: ${f##*/} $o"; fi
            done
            expect 0 "strips: lossless ${f##*/}" "$ENC" --lossless --tile 32 "$f" -o "$T/s4.rsw"
            expect 0 "strips: decode lossless ${f##*/}" "$DEC" "$T/s4.rsw" -o "$T/s4.$e"
            expect 0 "strips: lossless ${f##*/} identical" "$H" cmp "$f" "$T/s4.$e" 0
        done
    done
done
# --max-pixels: the decoder's pixel limit (0: none)
expect 0 "strips: encode for --max-pixels" "$ENC" -q 60 "$T/strip_3_8.ppm" -o "$T/mp.rsw"
expect 2 "--max-pixels below the image" "$DEC" --max-pixels 14549 "$T/mp.rsw" -o "$T/mp.ppm"
if grep -q "limit" "$T/err"; then ok; else bad "--max-pixels: message"; fi
expect 0 "--max-pixels at the image" "$DEC" --max-pixels 14550 "$T/mp.rsw" -o "$T/mp.ppm"
expect 0 "--max-pixels 0" "$DEC" --max-pixels 0 "$T/mp.rsw" -o "$T/mp.ppm"
expect 1 "--max-pixels bad value" "$DEC" --max-pixels -3 "$T/mp.rsw" -o "$T/mp.ppm"
# interlaced PNG is read whole: same file as its non-interlaced twin
"$H" interlace "$T/strip_3_8.ppm" "$T/strip_adam7.png" || bad "make interlaced PNG"
expect 0 "interlaced PNG encodes" "$ENC" -q 60 --tile 32 "$T/strip_adam7.png" -o "$T/s5.rsw"
expect 0 "non-interlaced twin encodes" "$ENC" -q 60 --tile 32 "$T/strip_3_8.ppm" -o "$T/s6.rsw"
if cmp -s "$T/s5.rsw" "$T/s6.rsw"; then ok; else bad "interlaced PNG and its PPM give different files"; fi
# damage found in the last rows: exit 2, and nothing at the output
"$H" gen 150 97 3 8 5 "$T/whole.ppm" || bad "gen whole.ppm"
head -c $(( $(stat -c %s "$T/whole.ppm") - 1000 )) "$T/whole.ppm" > "$T/cut.ppm"
rm -f "$T/cut.rsw"
expect 2 "PPM cut in its last rows" "$ENC" --tile 32 "$T/cut.ppm" -o "$T/cut.rsw"
if grep -q "truncated PNM data" "$T/err"; then ok; else bad "truncated PPM: message"; fi
if [ ! -e "$T/cut.rsw" ]; then ok; else bad "truncated PPM: an output was left"; fi
expect 2 "PPM cut, from stdin" sh -c "'$ENC' --tile 32 - -o '$T/cut.rsw' < '$T/cut.ppm'"
if [ ! -e "$T/cut.rsw" ]; then ok; else bad "truncated PPM from stdin: an output was left"; fi
echo keep > "$T/old.rsw"
expect 2 "PPM cut: an existing output" "$ENC" --tile 32 "$T/cut.ppm" -o "$T/old.rsw"
if [ "$(cat "$T/old.rsw")" = keep ]; then ok; else bad "truncated PPM: the existing output was replaced"; fi
# a sample above maxval in the last row
"$H" genmax 40 70 1 200 3 "$T/max.pgm" || bad "genmax"
printf '\377' | dd of="$T/max.pgm" bs=1 seek=$(( $(stat -c %s "$T/max.pgm") - 1 )) conv=notrunc 2>/dev/null
expect 2 "sample above maxval in the last row" "$ENC" --tile 16 "$T/max.pgm" -o "$T/max.rsw"
if grep -q "above maxval" "$T/err" && [ ! -e "$T/max.rsw" ]; then ok; else bad "sample above maxval: message or output left"; fi
# a truncated PNG, cut in IDAT
head -c $(( $(stat -c %s "$T/strip_3_8.png") - 200 )) "$T/strip_3_8.png" > "$T/cut.png"
expect 2 "PNG cut in IDAT" "$ENC" --tile 32 "$T/cut.png" -o "$T/cutp.rsw"
if [ ! -e "$T/cutp.rsw" ]; then ok; else bad "truncated PNG: an output was left"; fi

# ---- metadata from PNG through .rsw to PNG -----------------------------------
check "make PNG with text metadata" "$H" convert "$T/srcpng_3_8.png" "$T/meta.png" \
    "Title=rsw test" "Author=Jos\303\251" "XMP=<x:xmpmeta/>"
expect 0 "encode PNG with metadata" "$ENC" "$T/meta.png" -o "$T/meta.rsw"
expect 0 "--info lists metadata" "$DEC" --info "$T/meta.rsw"
if grep -q "Title" "$T/out" && grep -q "XMP" "$T/out"; then ok; else bad "--info metadata list"; fi
expect 0 "decode with metadata" "$DEC" "$T/meta.rsw" -o "$T/meta_out.png"
"$H" meta "$T/meta_out.png" >"$T/meta.txt" 2>&1
if grep -q "^TEXT Title 8 rsw test" "$T/meta.txt" && grep -q "^TEXT Author" "$T/meta.txt" &&
    grep -q "^XMP - 12 <x:xmpmeta/>" "$T/meta.txt"; then ok; else bad "metadata written back to PNG"; fi

# ---- levels and regions ------------------------------------------------------
# Size of pyramid level 1 along one axis of a single tile: the coarse
# control points of the reverse subdivision, (m|1)+3)/2, for m >= 9.
half() { if [ "$1" -ge 9 ]; then echo $(((($1 | 1) + 3) / 2)); else echo "$1"; fi; }
r="$T/l_3_8.rsw"
expect 0 "--level 1" "$DEC" --level 1 "$r" -o "$T/lv1.png"
want="$(half $W) $(half $HGT) 3 8"
got=$(dims "$T/lv1.png")
if [ "$got" = "$want" ]; then ok; else bad "--level 1 of ${W}x$HGT is '$got', expected '$want'"; fi
expect 0 "--level 2" "$DEC" --level 2 "$r" -o "$T/lv2.png"
want="$(half "$(half $W)") $(half "$(half $HGT)") 3 8"
got=$(dims "$T/lv2.png")
if [ "$got" = "$want" ]; then ok; else bad "--level 2 of ${W}x$HGT is '$got', expected '$want'"; fi
expect 0 "--level 1 of 160x120" "$DEC" --level 1 "$T/big.rsw" -o "$T/blv1.png"
got=$(dims "$T/blv1.png")
want="$(half 160) $(half 120) 3 8"
if [ "$got" = "$want" ]; then ok; else bad "--level 1 of 160x120 is '$got', expected '$want'"; fi
expect 1 "--level beyond the pyramid" "$DEC" --level 40 "$r" -o "$T/lv40.png"
expect 0 "--region" "$DEC" --region 5,6,20,10 "$r" -o "$T/reg.png"
if [ "$(dims "$T/reg.png")" = "20 10 3 8" ]; then ok; else bad "--region 5,6,20,10 size is '$(dims "$T/reg.png")'"; fi
"$H" crop "$T/src_3_8.ppm" 5 6 20 10 "$T/reg_src.ppm" || bad "crop"
expect 0 "--region of a lossless file equals the source rectangle" "$H" cmp "$T/reg.png" "$T/reg_src.ppm" 0
expect 0 "--region clipped at the edge" "$DEC" --region 30,20,100,100 "$r" -o "$T/regc.png"
if [ "$(dims "$T/regc.png")" = "7 9 3 8" ]; then ok; else bad "clipped region size is '$(dims "$T/regc.png")', expected 7x9"; fi
expect 0 "--region with --level" "$DEC" --region 0,0,20,10 --level 1 "$r" -o "$T/regl.png"
expect 1 "--region outside the image" "$DEC" --region 500,500,10,10 "$r" -o "$T/rego.png"

# ---- --frames --------------------------------------------------------------
expect 0 "--frames" "$DEC" --frames "$T/frames" "$T/big.rsw"
nf=$(ls "$T/frames" 2>/dev/null | grep -c '^frame_[0-9][0-9]\.png$')
if [ "$nf" -ge 2 ] && [ -e "$T/frames/frame_00.png" ]; then ok; else bad "--frames wrote $nf frames"; fi
last=$(ls "$T/frames" | grep '^frame_' | sort | tail -n 1)
expect 0 "decode big for frame check" "$DEC" "$T/big.rsw" -o "$T/big_full.png"
expect 0 "last frame equals the full decode" "$H" cmp "$T/frames/$last" "$T/big_full.png" 0
if [ "$(dims "$T/frames/frame_00.png")" = "160 120 3 8" ]; then ok; else bad "frames are full size"; fi
expect 5 "--frames on truncated input" "$DEC" --frames "$T/frames_t" "$T/trunc.rsw"

# ---- exact samples through sBIT, containers and PNM maxval -------------------
# sbitpng W H C DEPTH SBIT MODE: s-bit values zero-padded or bit-replicated
# into DEPTH bits, or DEPTH-bit values the sBIT does not describe (raw).
# cmp compares the samples as in the files, depth and maxval included.
sbit_cases="1 8 4 padded
1 8 4 replicated
1 8 5 raw
3 8 3 padded
2 16 8 padded
3 16 8 replicated
4 16 12 padded
1 16 12 replicated
3 16 5 raw
1 16 1 replicated
1 4 2 padded
1 1 1 raw
1 2 2 raw
1 4 4 raw"
while read -r c d sb mode; do
    n="c${c}_${d}_s${sb}_$mode"
    "$H" sbitpng 37 29 "$c" "$d" "$sb" "$mode" 11 "$T/$n.png" || bad "sbitpng $n"
    expect 0 "sBIT $n: lossless encode" "$ENC" --lossless --psnr "$T/$n.png" -o "$T/$n.rsw"
    if grep -q "identical" "$T/err"; then ok; else bad "sBIT $n: --psnr lossless says identical"; fi
    expect 0 "sBIT $n: decode to PNG" "$DEC" "$T/$n.rsw" -o "$T/${n}_out.png"
    expect 0 "sBIT $n: PNG samples and depth exactly the input's" "$H" cmp "$T/$n.png" "$T/${n}_out.png" 0
    lin=$("$H" layout "$T/$n.png")
    lout=$("$H" layout "$T/${n}_out.png")
    if [ "$lin" = "$lout" ]; then ok; else bad "sBIT $n: layout (sBIT, depth) not kept: $lin -> $lout"; fi
    expect 0 "sBIT $n: decode to PAM" "$DEC" "$T/$n.rsw" -o "$T/${n}_out.pam"
    expect 0 "sBIT $n: PAM samples are the PNG's" "$H" cmp "$T/$n.png" "$T/${n}_out.pam" 0
done <<<"$sbit_cases"
# --max-error D holds in the units of the file: 17 on 4 bits padded in 8
# (one coded step is 16), 20 on 4 bits replicated (one step is 17), 300 on
# 8 bits in 16 (one step is 257)
bound_cases="1 8 4 padded 17
1 8 4 replicated 20
3 16 8 replicated 300
4 16 12 padded 40"
while read -r c d sb mode D; do
    n="c${c}_${d}_s${sb}_$mode"
    expect 0 "sBIT $n: --max-error $D encode" "$ENC" --max-error "$D" --psnr "$T/$n.png" -o "$T/${n}_me.rsw"
    reported=$(sed -n 's/.*max abs error \([0-9]*\).*/\1/p' "$T/err")
    expect 0 "sBIT $n: --max-error $D decode" "$DEC" "$T/${n}_me.rsw" -o "$T/${n}_me.png"
    expect 0 "sBIT $n: every sample within $D of the file's" "$H" cmp "$T/$n.png" "$T/${n}_me.png" "$D"
    measured=$(sed -n 's/^maxerr //p' "$T/out")
    if [ -n "$reported" ] && [ "$reported" = "$measured" ]; then ok; else
        bad "sBIT $n: --psnr max abs error '$reported' is not the decoded file's ($measured)"; fi
done <<<"$bound_cases"
n=c1_8_s4_padded
expect 0 "sBIT $n: --strip keeps the sample layout" "$ENC" --lossless --strip "$T/$n.png" -o "$T/${n}_strip.rsw"
expect 0 "sBIT $n: decode stripped" "$DEC" "$T/${n}_strip.rsw" -o "$T/${n}_strip.png"
expect 0 "sBIT $n: stripped file still exact" "$H" cmp "$T/$n.png" "$T/${n}_strip.png" 0
# PNM maxval that is not 2^n - 1: kept, samples unchanged
for mv in 200 1000 1 100; do
    for c in 1 3; do
        e=$(ext_for $c)
        s="$T/max${mv}_$c.$e"
        "$H" genmax 37 29 $c $mv 3 "$s" || bad "genmax $mv"
        expect 0 "maxval $mv c$c: lossless encode" "$ENC" --lossless "$s" -o "$T/mx.rsw"
        expect 0 "maxval $mv c$c: decode" "$DEC" "$T/mx.rsw" -o "$T/mx.$e"
        if cmp -s "$s" "$T/mx.$e"; then ok; else bad "maxval $mv c$c: PNM bytes differ"; fi
        expect 0 "maxval $mv c$c: --max-error 3" "$ENC" --max-error 3 "$s" -o "$T/mx3.rsw"
        expect 0 "maxval $mv c$c: decode bounded" "$DEC" "$T/mx3.rsw" -o "$T/mx3.$e"
        expect 0 "maxval $mv c$c: within 3, same maxval" "$H" cmp "$s" "$T/mx3.$e" 3
    done
done
expect 4 "maxval 100 to PNG refused" "$DEC" "$T/mx3.rsw" -o "$T/mx3.png"
if grep -q "maxval 100" "$T/err" && [ ! -e "$T/mx3.png" ]; then ok; else bad "maxval to PNG: message names the maxval, nothing written"; fi
printf 'P5 2 1 200 \001\311' >"$T/over.pgm"
expect 2 "sample above maxval" "$ENC" "$T/over.pgm" -o "$T/over.rsw"
if grep -q "over.pgm: sample 1 (at byte 12) is 201, above maxval 200" "$T/err"; then ok; else bad "sample above maxval: message"; fi
# a bad CRC in an ancillary PNG chunk: warned about and dropped
check "PNG with text" "$H" convert "$T/srcpng_3_8.png" "$T/t.png" "Title=x"
check "bad tEXt CRC" "$H" badcrc "$T/t.png" "$T/tbad.png" tEXt
expect 0 "bad CRC in ancillary tEXt: encodes" "$ENC" --lossless "$T/tbad.png" -o "$T/tbad.rsw"
if grep -q "warning: .*tbad.png: tEXt: CRC error" "$T/err"; then ok; else bad "bad tEXt CRC: warning"; fi
check "bad IDAT CRC" "$H" badcrc "$T/t.png" "$T/ibad.png" IDAT
expect 2 "bad CRC in IDAT: refused" "$ENC" "$T/ibad.png" -o "$T/ibad.rsw"
if grep -q "ibad.png: bad CRC in PNG data (IDAT" "$T/err"; then ok; else bad "bad IDAT CRC: message names the chunk"; fi

# ---- what an output may replace ---------------------------------------------
s="$T/src_1_8.pgm"
cp "$s" "$T/in_copy.pgm"
expect 4 "rswenc output = input refused" "$ENC" --lossless "$T/in_copy.pgm" -o "$T/in_copy.pgm"
if cmp -s "$s" "$T/in_copy.pgm" && grep -q "is the input" "$T/err"; then ok; else bad "output = input: input kept, message"; fi
ln -s in_copy.pgm "$T/alias.rsw"
expect 4 "rswenc output = input through a symlink refused" "$ENC" --lossless "$T/in_copy.pgm" -o "$T/alias.rsw"
cp "$T/l_1_8.rsw" "$T/self.rsw"
expect 4 "rswdec output = input refused" "$DEC" "$T/self.rsw" -o "$T/self.rsw"
if cmp -s "$T/l_1_8.rsw" "$T/self.rsw"; then ok; else bad "rswdec output = input: input kept"; fi
# character devices and FIFOs are written into, never replaced
"$ENC" --lossless "$s" -o "$T/fifo_want.rsw" 2>/dev/null
"$DEC" "$T/l_3_8.rsw" -o "$T/fifo_want.png" 2>/dev/null
mkfifo "$T/fifo.rsw" "$T/fifo.png"
timeout 20 cat "$T/fifo.rsw" >"$T/fifo_got.rsw" &
expect 0 "rswenc into a FIFO" timeout 20 "$ENC" --lossless "$s" -o "$T/fifo.rsw"
wait $!
if [ -p "$T/fifo.rsw" ] && cmp -s "$T/fifo_got.rsw" "$T/fifo_want.rsw"; then ok; else bad "rswenc FIFO: still a FIFO, the reader got the file"; fi
timeout 20 cat "$T/fifo.png" >"$T/fifo_got.png" &
expect 0 "rswdec into a FIFO" timeout 20 "$DEC" "$T/l_3_8.rsw" -o "$T/fifo.png"
wait $!
if [ -p "$T/fifo.png" ] && cmp -s "$T/fifo_got.png" "$T/fifo_want.png"; then ok; else bad "rswdec FIFO: still a FIFO, the reader got the image"; fi
nullmode=$(stat -c %a /dev/null)
expect 0 "rswdec -o /dev/null" "$DEC" "$T/l_3_8.rsw" -o /dev/null
expect 0 "rswenc -o /dev/null" "$ENC" --lossless "$s" -o /dev/null
if [ -c /dev/null ] && [ "$(stat -c %a /dev/null)" = "$nullmode" ]; then ok; else bad "/dev/null is no longer the character device it was"; fi
if [ -w /dev/full ]; then
    expect 4 "rswdec -o /dev/full" "$DEC" "$T/l_3_8.rsw" -o /dev/full
    if grep -q "cannot write /dev/full: No space left on device" "$T/err" && [ -c /dev/full ]; then ok; else bad "-o /dev/full: message, still a device"; fi
fi
if mknod "$T/null.png" c 1 3 2>/dev/null && chmod 600 "$T/null.png"; then
    expect 0 "a character device node is written into" "$DEC" "$T/l_1_8.rsw" -o "$T/null.png"
    if [ -c "$T/null.png" ] && [ "$(stat -c %a "$T/null.png")" = 600 ]; then ok; else bad "device output replaced or its mode changed"; fi
fi
if mknod "$T/blk.png" b 7 0 2>/dev/null; then
    expect 4 "block device output refused" "$DEC" "$T/l_1_8.rsw" -o "$T/blk.png"
    if [ -b "$T/blk.png" ] && grep -q "it is a block device" "$T/err"; then ok; else bad "block device: kept, message"; fi
fi
printf 'old\n' >"$T/hl1.png"
ln "$T/hl1.png" "$T/hl2.png"
expect 4 "hard-linked output refused" "$DEC" "$T/l_1_8.rsw" -o "$T/hl1.png"
if [ "$(cat "$T/hl2.png")" = old ] && grep -q "hard links" "$T/err"; then ok; else bad "hard link: kept, message"; fi
printf 'old\n' >"$T/target.png"
ln -s target.png "$T/link.png"
expect 0 "symlinked output: written through" "$DEC" "$T/l_1_8.rsw" -o "$T/link.png"
if [ -L "$T/link.png" ] && [ "$(head -c 4 "$T/target.png" | od -An -c | tr -d ' ')" = "211PNG" ]; then ok; else bad "symlink: link kept, target replaced"; fi
ln -s nowhere.png "$T/dangling.png"
expect 4 "symlink to a missing file refused" "$DEC" "$T/l_1_8.rsw" -o "$T/dangling.png"
printf 'old\n' >"$T/mode.rsw"
chmod 640 "$T/mode.rsw"
expect 0 "replace a mode-640 output" "$ENC" --lossless "$s" -o "$T/mode.rsw"
if [ "$(stat -c %a "$T/mode.rsw")" = 640 ]; then ok; else bad "mode not kept: $(stat -c %a "$T/mode.rsw")"; fi
if [ "$(id -u)" = 0 ]; then
    chown 1234:5678 "$T/mode.rsw"
    expect 0 "replace an output owned by another user (root)" "$ENC" --lossless "$s" -o "$T/mode.rsw"
    if [ "$(stat -c %u:%g "$T/mode.rsw")" = 1234:5678 ]; then ok; else bad "owner not kept: $(stat -c %u:%g "$T/mode.rsw")"; fi
fi
# a write that fails half-way (file size limit; SIGXFSZ ignored, so write()
# fails with EFBIG): exit 4, the old file kept, no temporary file left
printf 'keep me\n' >"$T/fsize.rsw"
expect 4 "write failing half-way" sh -c "ulimit -f 1; trap '' XFSZ; \"$ENC\" --lossless \"$big\" -o \"$T/fsize.rsw\"" 2>/dev/null
if [ "$(cat "$T/fsize.rsw")" = "keep me" ] && grep -q "cannot write .*fsize.rsw: File too large" "$T/err"; then ok; else bad "failed write: old file kept, message"; fi
# the same for rswdec, whose rows go out as they are decoded (PNM and PNG)
for e in ppm png; do
    printf 'keep me\n' >"$T/fsize.$e"
    expect 4 "rswdec write failing half-way (.$e)" sh -c "ulimit -f 1; trap '' XFSZ; \"$DEC\" \"$T/big.rsw\" -o \"$T/fsize.$e\"" 2>/dev/null
    if [ "$(cat "$T/fsize.$e")" = "keep me" ] && grep -q "cannot write .*fsize.$e: File too large" "$T/err"; then ok; else bad "rswdec failed write (.$e): old file kept, message"; fi
done
if ls -a "$T" | grep -q '^\..*\.[A-Za-z0-9]\{6\}$'; then bad "temporary files left behind"; else ok; fi
if [ -w /dev/full ]; then
    for cmd in "$ENC --help" "$ENC --version" "$DEC --help" "$DEC --version" "$DEC --info $T/l_1_8.rsw"; do
        expect 4 "'$cmd' > /dev/full" sh -c "$cmd >/dev/full"
        if grep -q "cannot write to standard output" "$T/err"; then ok; else bad "'$cmd' > /dev/full: message"; fi
    done
fi

# ---- options: one table for parsing and --help ----------------------------------
for o in output quality max-error lossless levels tile threads cpu coords verbose strip psnr help version; do
    if "$ENC" --help | grep -q -- "--$o\b"; then ok; else bad "rswenc --help lacks --$o"; fi
done
for o in output level bytes region frames strict info threads cpu verbose help version; do
    if "$DEC" --help | grep -q -- "--$o\b"; then ok; else bad "rswdec --help lacks --$o"; fi
done
expect 1 "--lossless=1 takes no value" "$ENC" --lossless=1 "$s" -o "$T/x.rsw"
expect 0 "-q50 attached value" "$ENC" -q50 "$s" -o "$T/x.rsw"
expect 0 "POSIXLY_CORRECT: options after the operand" env POSIXLY_CORRECT=1 "$ENC" "$s" -o "$T/x.rsw" -q 50
cp "$s" "$T/-dash.pgm"
expect 0 "operand after --" "$ENC" --lossless -o "$T/x.rsw" -- "$T/-dash.pgm"

# ---- --level K reads only what level K needs; exit 5 when that was not all there
big="$T/big.rsw"
sz=$(wc -c <"$big")
# the byte offset of the middle of LEVL chunk number $2 (0 = the first) of $1
mid_levl() { "$DEC" --info "$1" | awk -v k="$2" '$1 == "LEVL" { if (n++ == k) print $3 + 8 + int($5 / 2) }'; }
levels_of() { "$DEC" --info "$1" | sed -n 's/^levels: //p'; }
head -c $((sz - 10)) "$big" >"$T/cut10.rsw"
expect 0 "--level 1 of a file cut after level 1's part exits 0" "$DEC" --level 1 "$T/cut10.rsw" -o "$T/cut10.png"
if [ ! -s "$T/err" ]; then ok; else bad "--level 1 of a file cut after its part: no warning"; fi
expect 0 "the level-1 image equals the one from the whole file" "$H" cmp "$T/cut10.png" "$T/blv1.png" 0
expect 0 "--level 1 of that file from stdin exits 0" sh -c "\"$DEC\" --level 1 - -o \"$T/cut10p.png\" <\"$T/cut10.rsw\""
expect 0 "--level 1 --strict of that file exits 0" "$DEC" --level 1 --strict "$T/cut10.rsw" -o "$T/cut10s.png"
expect 5 "level 0 of that file exits 5" "$DEC" "$T/cut10.rsw" -o "$T/cut10l0.png"
# cut in the middle of the last segment level 1 needs (0 .. levels - 1)
lv=$(levels_of "$big")
head -c "$(mid_levl "$big" $((lv - 1)))" "$big" >"$T/cutl1.rsw"
expect 5 "--level 1 of a file cut inside level 1's part exits 5" "$DEC" --level 1 "$T/cutl1.rsw" -o "$T/cutl1.png"
if grep -q "truncated: $((lv - 1)) of $((lv + 2)) segments complete (level 1 needs $lv)" "$T/err" && [ "$(dims "$T/cutl1.png")" = "$(dims "$T/blv1.png")" ]; then ok; else
    bad "--level 1 cut inside its part: warning says what level 1 needs, the level-1 image"; fi
expect 2 "--level 1 --strict of it exits 2" "$DEC" --level 1 --strict "$T/cutl1.rsw" -o "$T/cutl1s.png"
if [ ! -e "$T/cutl1s.png" ]; then ok; else bad "--strict wrote output"; fi
expect 0 "--level 1 of the whole file exits 0" "$DEC" --level 1 "$big" -o "$T/blv1b.png"
# a file larger than rswdec's 64 KiB read piece, so that --level 2 stops
# reading early
"$H" gen 512 384 3 8 7 "$T/p.ppm" || bad "gen 512x384"
expect 0 "encode 512x384 lossless" "$ENC" --lossless "$T/p.ppm" -o "$T/p.rsw"
psz=$(wc -c <"$T/p.rsw")
expect 0 "--level 2 of the whole file" "$DEC" -v --level 2 "$T/p.rsw" -o "$T/p2.png"
nread=$(sed -n 's/.*--level 2: read the first \([0-9]*\) bytes of the input.*/\1/p' "$T/err")
if [ -n "$nread" ] && [ "$nread" -lt "$psz" ]; then ok; else bad "--level 2 reads only the start of a $psz-byte file (read '$nread')"; fi
expect 0 "--level 2 image is the whole-image decoder's" "$H" wholedec "$T/p.rsw" "$T/p2w.png" 2 0 0 0 0
if cmp -s "$T/p2.png" "$T/p2w.png"; then ok; else bad "--level 2 image differs from the whole-image decode"; fi
# from a pipe that stays open after the file: no waiting for its end
mkfifo "$T/slow.fifo"
(cat "$T/p.rsw"; exec sleep 15) >"$T/slow.fifo" &
writer=$!
expect 0 "--level 2 from a pipe that stays open: done without its end" timeout 8 "$DEC" --level 2 "$T/slow.fifo" -o "$T/pslow.png"
kill "$writer" 2>/dev/null
wait "$writer" 2>/dev/null
if cmp -s "$T/pslow.png" "$T/p2.png"; then ok; else bad "--level 2 from a slow pipe: same image"; fi
head -c "$(mid_levl "$T/p.rsw" $(($(levels_of "$T/p.rsw") + 1)))" "$T/p.rsw" >"$T/pcut.rsw"
expect 0 "--level 2, file cut in its last chunk: exit 0" "$DEC" --level 2 "$T/pcut.rsw" -o "$T/pcut.png"
expect 0 "--level 2 image of the cut file is the whole file's" "$H" cmp "$T/pcut.png" "$T/p2.png" 0
"$H" badcrc "$T/p.rsw" "$T/pbad.rsw" IEND || bad "badcrc IEND"
expect 0 "--level 2, bad IEND CRC after its part: exit 0" "$DEC" --level 2 "$T/pbad.rsw" -o "$T/pbad.png"
if cmp -s "$T/pbad.png" "$T/p2.png"; then ok; else bad "--level 2 bad IEND CRC: the same image"; fi
expect 5 "level 0, bad IEND CRC: exit 5" "$DEC" "$T/pbad.rsw" -o "$T/pbad0.png"
if grep -q "damaged input: IEND (chunk [0-9]*) at offset [0-9]*" "$T/err" && [ -s "$T/pbad0.png" ]; then ok; else
    bad "level 0 bad IEND CRC: message, the image"; fi
expect 0 "--info --level 2: the whole file is decoded" "$DEC" --info --level 2 "$T/p.rsw" -o "$T/p2i.png"
if grep -q "^progress: complete" "$T/out"; then ok; else bad "--info --level 2 reports the file complete"; fi
# a file read whole in one piece: damage after level 1's part is no error
# either (the same answer as for a file too long to be read that far)
"$H" badcrc "$big" "$T/badend.rsw" IEND || bad "badcrc IEND"
expect 0 "--level 1 with a bad CRC after its part exits 0" "$DEC" -v --level 1 "$T/badend.rsw" -o "$T/badend.png"
if grep -q "damage after the part it needs, not used: IEND" "$T/err" && cmp -s "$T/badend.png" "$T/blv1b.png"; then ok; else
    bad "bad CRC after level 1's part: -v note, the level-1 image"; fi
"$H" badcrc "$big" "$T/badlevl.rsw" LEVL || bad "badcrc LEVL"
expect 5 "bad LEVL CRC" "$DEC" "$T/badlevl.rsw" -o "$T/badlevl.png"
if grep -q "badlevl.rsw: damaged input: LEVL (chunk [0-9]*) at offset [0-9]*" "$T/err"; then ok; else bad "bad LEVL CRC: message names the chunk and offset"; fi
expect 5 "--level 1, bad CRC in the first LEVL (which it needs): exit 5" "$DEC" --level 1 "$T/badlevl.rsw" -o "$T/badlevl1.png"
if [ -s "$T/badlevl1.png" ]; then ok; else bad "bad LEVL CRC with --level 1: the image before the damage"; fi
expect 2 "--level 1 --strict, bad CRC in the first LEVL: exit 2" "$DEC" --strict --level 1 "$T/badlevl.rsw" -o "$T/badlevl1s.png"
if [ ! -e "$T/badlevl1s.png" ]; then ok; else bad "bad LEVL CRC, --strict: nothing written"; fi
# --info prints every certified bound: 16 levels + coarse band + residual
# make 18 bounds.  No image this encoder takes has 16 useful levels, so the
# HEAD chunk of a bounded file is rewritten for 16 levels (steps of its
# level 1 repeated, bounds 118 down to 101) and given alone: a valid prefix.
if command -v python3 >/dev/null; then
    python3 - "$T/big.rsw" "$T/l16.rsw" <<'PYEOF'
import struct, sys, zlib
d = open(sys.argv[1], 'rb').read()
n = struct.unpack('>I', d[8:12])[0]
assert d[12:16] == b'HEAD'
h = bytearray(d[16:16 + n])
ch, lv = h[9], h[18]
fixed = 32 if h[0] >= 2 else 28   # format version 2 adds the stream id
steps, p = [], fixed
for c in range(ch):
    det = h[p:p + 6]            # level 1's three detail steps
    p += 6 * lv
    steps.append(det * 16 + h[p:p + 2])
    p += 2
h[18] = 16
body = bytes(h[:fixed]) + b''.join(steps) + bytes([18]) + b''.join(struct.pack('>I', 118 - k) for k in range(18))
open(sys.argv[2], 'wb').write(d[:8] + struct.pack('>I', len(body)) + b'HEAD' + body +
                              struct.pack('>I', zlib.crc32(b'HEAD' + body) & 0xffffffff))
PYEOF
    expect 0 "--info of a 16-level header" "$DEC" --info "$T/l16.rsw"
    if grep -q "certified bound after k complete segments: 1:118 .* 17:102 18:101$" "$T/out"; then ok; else
        bad "--info of 16 levels: bounds '$(grep 'certified bound after' "$T/out")'"; fi
else
    echo "cli_test: python3 not found, 16-level --info check skipped"
fi
# the layout is shown, with bounds in the file's units
expect 0 "--info of an sBIT file" "$DEC" --info "$T/c1_8_s4_padded_me.rsw"
if grep -q "^sample layout: zero-padded 4 in 8" "$T/out" && grep -q "certified max error: 1 (file units: 16)" "$T/out"; then ok; else
    bad "--info: sample layout and bounds in file units"; fi

# ---- --cpu: the C kernels and the processor's give the same files ----------------
"$H" gen 160 120 3 8 21 "$T/cpu.ppm" || bad "gen cpu"
expect 0 "rswenc --cpu c" "$ENC" --cpu c -q 60 "$T/cpu.ppm" -o "$T/cpu_c.rsw"
expect 0 "rswenc --cpu auto -v" "$ENC" -v --cpu auto -q 60 "$T/cpu.ppm" -o "$T/cpu_a.rsw"
if grep -Eq "^rswenc: kernels: [a-z0-9]+$" "$T/err"; then ok; else bad "rswenc -v names the kernels"; fi
if cmp -s "$T/cpu_c.rsw" "$T/cpu_a.rsw"; then ok; else bad "rswenc --cpu c and --cpu auto: different files"; fi
for f in cpu_a.rsw big.rsw p.rsw; do
    for o in ppm png; do
        expect 0 "rswdec --cpu c $f to .$o" "$DEC" -v --cpu c "$T/$f" -o "$T/cpu_c.$o"
        if grep -q "^rswdec: kernels: c$" "$T/err"; then ok; else bad "rswdec -v --cpu c says 'kernels: c'"; fi
        expect 0 "rswdec --cpu auto $f to .$o" "$DEC" --cpu auto "$T/$f" -o "$T/cpu_a.$o"
        if cmp -s "$T/cpu_c.$o" "$T/cpu_a.$o"; then ok; else bad "rswdec --cpu c and auto of $f: different .$o files"; fi
    done
done
for tool in "$ENC" "$DEC"; do
    expect 1 "$(basename "$tool") --cpu avx9" "$tool" --cpu avx9 "$T/big.rsw" -o "$T/x.png"
    if grep -q "cpu must be 'c' or 'auto', not 'avx9'" "$T/err"; then ok; else bad "$(basename "$tool") --cpu avx9: message"; fi
done

# ---- rows written as decoded: the same bytes as the whole-image path -------------
# Several tile rows (--tile 32 and 16), 16-bit samples restored from sBIT,
# metadata, levels and regions: rswdec must write exactly what rendering the
# whole image and writing it at once (cli_helper wholedec, rswdec's old
# path) writes.
expect 0 "encode 160x120 with --tile 32" "$ENC" --max-error 1 --tile 32 "$T/cpu.ppm" -o "$T/st.rsw"
expect 0 "encode a 16-bit sBIT file with --tile 16" "$ENC" --lossless --tile 16 "$T/c3_16_s8_replicated.png" -o "$T/st16.rsw"
expect 0 "encode a file with metadata with --tile 16" "$ENC" --tile 16 "$T/meta.png" -o "$T/stm.rsw"
while read -r f k reg; do
    rr="0 0 0 0"
    ropt=""
    if [ "$reg" != - ]; then rr=$(echo "$reg" | tr , ' '); ropt="--region $reg"; fi
    for e in png pnm; do
        # shellcheck disable=SC2086
        expect 0 "streamed $f level $k region $reg .$e" "$DEC" --level "$k" $ropt "$T/$f" -o "$T/str.$e"
        # shellcheck disable=SC2086
        expect 0 "whole-image $f level $k region $reg .$e" "$H" wholedec "$T/$f" "$T/whole.$e" "$k" $rr
        if cmp -s "$T/str.$e" "$T/whole.$e"; then ok; else bad "$f level $k region $reg: streamed .$e differs from the whole-image path"; fi
    done
done <<'CASES'
st.rsw 0 -
st.rsw 1 -
st.rsw 2 -
st.rsw 0 5,40,100,50
st.rsw 1 33,31,64,70
st.rsw 3 0,0,160,1
st16.rsw 0 -
st16.rsw 1 3,5,20,20
stm.rsw 0 -
stm.rsw 2 -
CASES
expect 0 "streamed to stdout" sh -c "\"$DEC\" --level 1 \"$T/st.rsw\" -o - >\"$T/str_stdout.png\""
"$H" wholedec "$T/st.rsw" "$T/whole1.png" 1 0 0 0 0
if cmp -s "$T/str_stdout.png" "$T/whole1.png"; then ok; else bad "streamed to stdout differs from the whole-image path"; fi

# ---- memory: the decoded image is never whole in memory ---------------------------
# peak RSS of decoding a 4096x4096 RGB image (48 MiB of samples) coded with
# --tile 256 stays below the image's size, for PNM and PNG output
if [ -x /usr/bin/time ]; then
    "$H" gen 4096 4096 3 8 5 "$T/huge.ppm" || bad "gen 4096x4096"
    expect 0 "encode 4096x4096 --tile 256" "$ENC" --tile 256 --threads 2 "$T/huge.ppm" -o "$T/huge.rsw"
    rm -f "$T/huge.ppm"
    for e in ppm png; do
        expect 0 "decode 4096x4096 to .$e under /usr/bin/time" /usr/bin/time -o "$T/rss" -f %M "$DEC" --threads 2 "$T/huge.rsw" -o "$T/huge.$e"
        kb=$(tail -n 1 "$T/rss")
        if [ -n "$kb" ] && [ "$kb" -lt $((48 * 1024)) ]; then ok; else bad "decoding 4096x4096 to .$e: peak RSS ${kb} KiB, not below the 48 MiB image"; fi
        if [ "$(dims "$T/huge.$e")" = "4096 4096 3 8" ]; then ok; else bad "4096x4096 .$e output"; fi
        rm -f "$T/huge.$e"
    done
else
    echo "cli_test: /usr/bin/time not found, memory check skipped"
fi

# ---- the shared corpus, when present --------------------------------------------
if [ -d "$CORPUS" ]; then
    for f in photo/astronaut.png depth/motorcycle_disp16.png photo/logo.png gray/camera.png; do
        [ -f "$CORPUS/$f" ] || continue
        b=$(basename "$f" .png)
        expect 0 "corpus $b lossless encode" "$ENC" --lossless "$CORPUS/$f" -o "$T/c_$b.rsw"
        expect 0 "corpus $b lossless decode" "$DEC" "$T/c_$b.rsw" -o "$T/c_$b.png"
        expect 0 "corpus $b lossless identical" "$H" cmp "$CORPUS/$f" "$T/c_$b.png" 0
        expect 0 "corpus $b max-error 4" "$ENC" --max-error 4 "$CORPUS/$f" -o "$T/c4_$b.rsw"
        expect 0 "corpus $b max-error 4 decode" "$DEC" "$T/c4_$b.rsw" -o "$T/c4_$b.png"
        expect 0 "corpus $b max abs error <= 4" "$H" cmp "$CORPUS/$f" "$T/c4_$b.png" 4
    done
else
    echo "cli_test: $CORPUS not present, corpus checks skipped"
fi

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
