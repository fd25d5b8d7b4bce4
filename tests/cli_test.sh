#!/usr/bin/env bash
# End-to-end tests of rswenc and rswdec (run by `make check` from the repo
# top, after `make all`).  Makes its own synthetic images with
# tests/cli_helper.c; uses ../shared/corpus too when it is there.
# Last line: "cli: N passed, M failed"; exit status non-zero on any failure.
set -u

cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)
ENC="$ROOT/rswenc"
DEC="$ROOT/rswdec"
CORPUS="$ROOT/../shared/corpus"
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
if ! $HCC -O1 -std=c11 -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc/cli \
        -o "$H" tests/cli_helper.c src/cli/image_io.c src/cli/png_io.c src/cli/pnm_io.c \
        src/cli/sample_layout.c src/cli/cli_util.c \
        libsrsw.a -lpng -lz -lm -pthread 2>"$T/err"; then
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
    if grep -q "1\.0\.0" "$T/out"; then ok; else bad "$n --version prints the version"; fi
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
    expect 0 "$sd via PNG (sBIT) keeps depth and samples" "$H" cmp "$T/src_$sd" "$T/odd.png" 0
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
expect 2 "rswdec corrupt input" "$DEC" "$T/corrupt.rsw" -o "$T/corrupt.png"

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
