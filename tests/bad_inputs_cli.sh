#!/usr/bin/env bash
# Bad-input cases of the tools themselves (image inputs of rswenc, output
# targets, exit statuses of rswdec): runs each case on ./rswenc and ./rswdec
# and writes what happened as the "CLI cases" section of fuzz/BAD_INPUTS.md
# (or of $BAD_INPUTS_MD), replacing that section and leaving the rest of the
# file alone.  tests/bad_inputs.sh runs it after writing its own table.
#
# Run from anywhere after `make`.  Exit status non-zero when a case's exit
# status is not the expected one.  `make check` runs it with BAD_INPUTS_MD
# under build/ (the committed table is rewritten by tests/bad_inputs.sh).
set -u
cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)
ENC="$ROOT/rswenc"
DEC="$ROOT/rswdec"
MD=${BAD_INPUTS_MD:-$ROOT/fuzz/BAD_INPUTS.md}
for b in "$ENC" "$DEC"; do
    [ -x "$b" ] || { echo "bad_inputs_cli: $b not built (run make first)"; exit 2; }
done
mkdir -p build
W=$(mktemp -d "$ROOT/build/bad_inputs_cli.XXXXXX") || exit 2
trap 'rm -rf "$W"' EXIT
H="$W/helper"
# CC / CFLAGS / LDFLAGS of the build (make check passes them): libsrsw.a
# may be a sanitizer build, whose runtime the helper must link too
# shellcheck disable=SC2086
${CC:-cc} -O1 ${CFLAGS:-} -std=c11 -D_POSIX_C_SOURCE=200809L -Iinclude -Isrc/cli -o "$H" tests/cli_helper.c \
    src/cli/image_io.c src/cli/image_reader.c src/cli/png_io.c src/cli/pnm_io.c src/cli/sample_layout.c \
    src/cli/cli_util.c libsrsw.a ${LDFLAGS:-} -lpng -lz -lm -pthread || exit 2

ROWS="$W/rows"
: >"$ROWS"
failed=0
n=0
# case DESC EXPECTED-EXIT EXPECTED-TEXT CHECK CMD...: run CMD in $W (stdout
# to out, stderr to err), then CHECK (a shell test, "" for none); one row.
case_row() {
    local desc=$1 want=$2 expect=$3 chk=$4 rc first verdict shown
    shift 4
    n=$((n + 1))
    (cd "$W" && "$@" >out 2>err)
    rc=$?
    first=$(grep -av '^Try ' "$W/err" | tr -d '\000' | head -n 1 | sed "s|$W/||g" | cut -c1-200)
    verdict=""
    if [ -n "$chk" ]; then
        if (cd "$W" && eval "$chk"); then verdict="; check holds"; else verdict="; **check fails**"; fi
    fi
    [ "$rc" = "$want" ] && [ "$verdict" != "; **check fails**" ] || failed=$((failed + 1))
    shown=$(printf '%s ' "$@" | sed "s|$W/||g; s|$ROOT/||g")
    printf '| %d | %s | `%s` | exit %s; %s | exit %s%s%s |\n' "$n" "$desc" "${shown% }" "$want" \
        "$expect" "$rc" "${first:+; \`$first\`}" "$verdict" >>"$ROWS"
}

# ---- inputs
"$H" sbitpng 37 29 1 8 4 padded 1 "$W/pad4.png"
"$H" sbitpng 37 29 3 16 8 replicated 1 "$W/rep8in16.png"
"$H" sbitpng 37 29 1 8 4 raw 1 "$W/raw_sbit4.png"
"$H" genmax 37 29 1 200 1 "$W/max200.pgm"
"$H" gen 37 29 3 8 1 "$W/rgb.png"
"$H" convert "$W/rgb.png" "$W/text.png" "Title=x"
"$H" badcrc "$W/text.png" "$W/badtext.png" tEXt
"$H" badcrc "$W/rgb.png" "$W/badidat.png" IDAT
head -c 100 "$W/rgb.png" >"$W/cut.png"
printf 'P5 2 1 200 \001\311' >"$W/over.pgm"
# a PNG 70000 pixels wide, and rgb.png with a tEXt chunk of the layout's key
python3 - "$W/wide.png" "$W/rgb.png" "$W/reserved.png" <<'PYEOF'
import struct, sys, zlib
def ch(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + ch(b'IHDR', struct.pack('>IIBBBBB', 70000, 1, 8, 0, 0, 0, 0)) +
                              ch(b'IDAT', zlib.compress(b'\0' * 70001)) + ch(b'IEND', b''))
d = open(sys.argv[2], 'rb').read()
open(sys.argv[3], 'wb').write(d[:-12] + ch(b'tEXt', b'rsw:sample-layout\0zero-padded 4 in 8') + d[-12:])
PYEOF
"$ENC" --max-error 2 --levels 2 "$W/rgb.png" -o "$W/ok.rsw" 2>/dev/null
sz=$(wc -c <"$W/ok.rsw")
last=$("$DEC" --info "$W/ok.rsw" | awk '$1 == "LEVL" {o = $3; l = $5} END {print o + 8 + int(l / 2)}')
head -c "$last" "$W/ok.rsw" >"$W/cutres.rsw"
lv=$("$DEC" --info "$W/ok.rsw" | sed -n 's/^levels: //p')
inl1=$("$DEC" --info "$W/ok.rsw" | awk -v k=$((lv - 1)) '$1 == "LEVL" { if (n++ == k) print $3 + 8 + int($5 / 2) }')
head -c "$inl1" "$W/ok.rsw" >"$W/cutl1.rsw"
"$H" badcrc "$W/ok.rsw" "$W/badiend.rsw" IEND
"$H" badcrc "$W/ok.rsw" "$W/badlevl.rsw" LEVL

case_row "8-bit gray PNG, sBIT 4, samples zero-padded (0x00, 0x10, ...): lossless round trip" 0 \
    "coded as 4 bits with layout 'zero-padded 4 in 8'; rswdec restores the very samples" \
    './helper cmp pad4.png pad4_out.png 0 >/dev/null' \
    sh -c "$ENC --lossless pad4.png -o pad4.rsw && $DEC pad4.rsw -o pad4_out.png"
case_row "16-bit RGB PNG, sBIT 8, samples bit-replicated: lossless round trip" 0 \
    "coded as 8 bits; written back as a 16-bit PNG with sBIT 8" \
    './helper cmp rep8in16.png rep8.png 0 >/dev/null' \
    sh -c "$ENC --lossless rep8in16.png -o rep8.rsw && $DEC rep8.rsw -o rep8.png"
case_row "8-bit PNG, sBIT 4, samples not of 4-bit form: lossless round trip" 0 \
    "coded at 8 bits (no reduction), sBIT 4 written back" \
    './helper cmp raw_sbit4.png raw4.png 0 >/dev/null' \
    sh -c "$ENC --lossless raw_sbit4.png -o raw4.rsw && $DEC raw4.rsw -o raw4.png"
case_row "sBIT 4 padded, --max-error 17 (file units)" 0 \
    "coded bound 1 (one coded step is 16); decoded within 17 of the file's samples" \
    './helper cmp pad4.png pad17.png 17 >/dev/null' \
    sh -c "$ENC --max-error 17 --psnr pad4.png -o pad17.rsw && $DEC pad17.rsw -o pad17.png"
case_row "PNM maxval 200: lossless to .pgm" 0 "maxval 200 and samples unchanged (byte-identical file)" \
    'cmp -s max200.pgm max200_out.pgm' \
    sh -c "$ENC --lossless max200.pgm -o max200.rsw && $DEC max200.rsw -o max200_out.pgm"
case_row "PNM maxval 200 decoded to PNG" 4 "refused: a PNG cannot hold maxval 200 without rescaling" \
    '[ ! -e max200.png ]' "$DEC" max200.rsw -o max200.png
case_row "PNM sample above maxval" 2 "error naming the sample, its offset and the maxval" "" \
    "$ENC" over.pgm -o over.rsw
case_row "PNG with a bad CRC in an ancillary tEXt chunk" 0 "warning; the chunk is dropped, the image encoded" \
    "" "$ENC" badtext.png -o badtext.rsw
case_row "PNG text chunk with the reserved key rsw:sample-layout" 0 \
    "warning; the chunk is dropped (it cannot steer the decoder)" \
    '! grep -q "zero-padded" out' sh -c "$ENC reserved.png -o reserved.rsw && $DEC --info reserved.rsw"
case_row "PNG with a bad CRC in IDAT" 2 "error naming the chunk" "" "$ENC" badidat.png -o x.rsw
case_row "PNG cut after 100 bytes" 2 "truncated PNG data, where the file ends" "" "$ENC" cut.png -o x.rsw
case_row "PNG 70000 pixels wide" 2 "libpng's user limit, with the limit" "" "$ENC" wide.png -o x.rsw
# ---- output targets
mkfifo "$W/fifo.rsw"
mkdir "$W/dir.rsw"
printf 'old\n' >"$W/hl1.rsw"
ln "$W/hl1.rsw" "$W/hl2.rsw"
printf 'old\n' >"$W/target.rsw"
ln -s target.rsw "$W/link.rsw"
ln -s nowhere.rsw "$W/dangling.rsw"
mknod "$W/null.rsw" c 1 3 2>/dev/null
"$ENC" "$W/rgb.png" -o "$W/fifo_want.rsw" 2>/dev/null
case_row "output is a FIFO, with a reader" 0 "written into: the reader gets the whole file; the FIFO stays" \
    '[ -p fifo.rsw ] && cmp -s fifo_got.rsw fifo_want.rsw' \
    sh -c "timeout 20 cat fifo.rsw >fifo_got.rsw & timeout 20 $ENC rgb.png -o fifo.rsw; s=\$?; wait; exit \$s"
if [ -c "$W/null.rsw" ]; then
    chmod 600 "$W/null.rsw"
    case_row "output is a character device node (mode 600)" 0 "written into; the device and its mode stay" \
        '[ -c null.rsw ] && [ "$(stat -c %a null.rsw)" = 600 ]' "$ENC" rgb.png -o null.rsw
fi
case_row "output is /dev/null" 0 "written into (timing a decode); /dev/null stays a character device" \
    '[ -c /dev/null ]' "$DEC" ok.rsw -o /dev/null
if [ -w /dev/full ]; then
    case_row "output is /dev/full" 4 "written into; the write error names the device" '[ -c /dev/full ]' \
        "$DEC" ok.rsw -o /dev/full
fi
if mknod "$W/blk.rsw" b 7 0 2>/dev/null; then
    case_row "output is a block device" 4 "refused; the device stays" '[ -b blk.rsw ]' "$ENC" rgb.png -o blk.rsw
fi
case_row "output is a directory" 4 "refused" "" "$ENC" rgb.png -o dir.rsw
case_row "output has a second hard link" 4 "refused; both names keep the old contents" \
    '[ "$(cat hl2.rsw)" = old ]' "$ENC" rgb.png -o hl1.rsw
case_row "output is a symlink to a regular file" 0 "written through: the link stays, its target is replaced" \
    '[ -L link.rsw ] && ! grep -qx old target.rsw' "$ENC" rgb.png -o link.rsw
case_row "output is a symlink to a missing file" 4 "refused; nothing created" '[ ! -e nowhere.rsw ]' \
    "$ENC" rgb.png -o dangling.rsw
case_row "output is the input" 4 "refused; the input stays" 'cmp -s rgb.png rgb_copy.png' \
    sh -c "cp rgb.png rgb_copy.png && $ENC rgb_copy.png -o rgb_copy.png"
case_row "--help to a full device" 4 "error: cannot write to standard output" "" sh -c "$ENC --help >/dev/full"
case_row "--info to a full device" 4 "error: cannot write to standard output" "" sh -c "$DEC --info ok.rsw >/dev/full"
# ---- rswdec exit statuses
case_row "--level 1 of a file cut in its last chunk (the residual)" 0 \
    "all that level 1 needs is there: the level-1 image is written, no warning" '[ -s cutres.png ] && [ ! -s err ]' \
    "$DEC" --level 1 cutres.rsw -o cutres.png
case_row "--level 1 --strict of that file" 0 "the level-1 image is written" '[ -s cutress.png ]' \
    "$DEC" --level 1 --strict cutres.rsw -o cutress.png
case_row "--level 1 of a file cut inside the last segment level 1 needs" 5 \
    "the level-1 image is written; warning saying what level 1 needs" '[ -s cutl1.png ]' \
    "$DEC" --level 1 cutl1.rsw -o cutl1.png
case_row "--level 1 --strict of that file" 2 "nothing written" '[ ! -e cutl1s.png ]' \
    "$DEC" --level 1 --strict cutl1.rsw -o cutl1s.png
case_row "--level 1 of a file whose IEND CRC is bad" 0 \
    "level 1 does not use IEND: the level-1 image is written (-v notes the damage)" 'cmp -s badiend.png cutres.png' \
    "$DEC" --level 1 badiend.rsw -o badiend.png
case_row "the same file at level 0" 5 \
    "damage after the header is like a truncation: warning naming IEND and its offset; every segment came before it, so the full image is written" \
    '[ -s badiend0.png ]' "$DEC" badiend.rsw -o badiend0.png
case_row "the same with --strict" 2 "error naming IEND and its offset, nothing written" '[ ! -e badiend0s.png ]' \
    "$DEC" --strict badiend.rsw -o badiend0s.png
case_row "a LEVL chunk with a bad CRC" 5 \
    "warning naming the chunk and its offset; the image of what came before it is written" '[ -s badlevl.png ]' \
    "$DEC" badlevl.rsw -o badlevl.png
case_row "the same with --strict" 2 "error naming the chunk and its offset, nothing written" '[ ! -e badlevls.png ]' \
    "$DEC" --strict badlevl.rsw -o badlevls.png

{
    echo "## CLI cases"
    echo
    echo "Made by \`tests/bad_inputs_cli.sh\` on ./rswenc and ./rswdec ($(date -u +%Y-%m-%d)). Each row is one command"
    echo "run in a scratch directory; **observed** gives its exit status, the first line of its error output and,"
    echo "where the row has one, whether the check on the files it left holds. A signal during the writing of an"
    echo "output is covered by \`tests/test_cli_util.c\` (test_signal_removes_temp: the temporary file is removed"
    echo "and the process ends by the signal)."
    echo
    echo "| # | case | command | expected | observed |"
    echo "|---|---|---|---|---|"
    cat "$ROWS"
    echo
    echo "$n cases; $failed not as expected."
} >"$W/section.md"
# replace the section (from its heading to the end of the file) or append it
if [ -f "$MD" ] && grep -q '^## CLI cases' "$MD"; then
    sed -n '/^## CLI cases/q;p' "$MD" >"$W/md"
else
    cat "$MD" 2>/dev/null >"$W/md"
    echo >>"$W/md"
fi
cat "$W/md" "$W/section.md" >"$MD"
echo "bad-inputs-cli: $n cases, $failed not as expected; section in ${MD#$ROOT/}"
[ "$failed" -eq 0 ]
