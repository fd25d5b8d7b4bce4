#!/bin/bash
# codecs.sh - one encode or decode by one codec, for tests/bench/run.sh.
#
#   codecs.sh enc CODEC PARAM INBASE OUTFILE THREADS
#   codecs.sh dec CODEC INFILE OUTBASE THREADS INBASE
#   codecs.sh ext CODEC            file extension of the coded file
#
# INBASE is a prepared image: INBASE.png, INBASE.ppm or INBASE.pgm (same
# pixels) and INBASE.info ("W H C BD").  Encoders read the PNM when they can
# (no PNG decode in the timed work), avifenc reads the PNG.  A decoder writes
# OUTBASE.ppm / OUTBASE.pgm / OUTBASE.pnm / OUTBASE.png (raw-ish formats where
# the tool has them); the caller takes whichever exists.  The codec itself is
# exec'ed, so /usr/bin/time around this script measures the codec process.
#
# PARAM tokens (comma separated):
#   rsw   qN (quality), eD (--max-error D), ll (--lossless), tN (--tile N)
#   opj   rR (irreversible 9/7, compression ratio R), ll (reversible 5/3),
#         rpcl (RPCL progression)
#   ojph  sS (irreversible, qstep S), ll (reversible)
#   jpeg  qN (cjpeg -quality N -optimize, 4:2:0 default)
#   webp  qN (cwebp -q N -m 6), ll (-lossless -exact)
#   jxl   dD (cjxl -d D -e 7), ll (-d 0 -e 7)
#   avif  qN (avifenc aom speed 6, --min N --max N, 4:4:4 or 4:0:0)
#   jls   nD (JPEG-LS NEAR=D via CharLS, jls_driver)
#   png   o2 (optipng -o2)
set -u
BIN=${BENCH_BIN:?BENCH_BIN not set}
RSWENC=${RSWENC:-./rswenc}
RSWDEC=${RSWDEC:-./rswdec}

ext_of() {
    case $1 in
        rsw) echo rsw ;; opj) echo j2k ;; ojph) echo j2c ;; jpeg) echo jpg ;;
        webp) echo webp ;; jxl) echo jxl ;; avif) echo avif ;; jls) echo jls ;;
        png) echo png ;; *) echo bin ;;
    esac
}

mode=${1:-}
codec=${2:-}
case $mode in
ext)
    ext_of "$codec"; exit 0 ;;
enc)
    param=$3 in=$4 out=$5 thr=${6:-1}
    read -r W H C BD < "$in.info" || { echo "codecs.sh: no $in.info" >&2; exit 2; }
    pnm=$in.ppm; [ "$C" = 1 ] && pnm=$in.pgm
    [ -f "$pnm" ] || pnm=$in.png
    IFS=, read -ra toks <<< "$param"
    case $codec in
    rsw)
        args=()
        for t in "${toks[@]}"; do
            case $t in
                q*) args+=(-q "${t#q}") ;;
                e*) args+=(--max-error "${t#e}") ;;
                ll) args+=(--lossless) ;;
                t*) args+=(--tile "${t#t}") ;;
            esac
        done
        # '-o -' writes to stdout without the tool's fsync (durable-write
        # cost is not codec work); rswdec writes PNM, into the tmpfs scratch
        # directory for timed runs, where fsync costs nothing.
        exec "$RSWENC" "$pnm" -o - "${args[@]}" --threads "$thr" > "$out" ;;
    opj)
        args=()
        for t in "${toks[@]}"; do
            case $t in
                rpcl) args+=(-p RPCL) ;;
                r*) args+=(-I -r "${t#r}") ;;
                ll) ;;
            esac
        done
        exec opj_compress -i "$pnm" -o "$out" "${args[@]}" -threads "$thr" > /dev/null ;;
    ojph)
        case ${toks[0]} in
            ll) exec ojph_compress -i "$pnm" -o "$out" -reversible true > /dev/null ;;
            s*) exec ojph_compress -i "$pnm" -o "$out" -qstep "${toks[0]#s}" > /dev/null ;;
        esac ;;
    jpeg)
        exec cjpeg -quality "${toks[0]#q}" -optimize -outfile "$out" "$pnm" ;;
    webp)
        mt=(); [ "$thr" -gt 1 ] && mt=(-mt)
        case ${toks[0]} in
            ll) exec cwebp -quiet -lossless -exact "${mt[@]}" "$pnm" -o "$out" ;;
            q*) exec cwebp -quiet -q "${toks[0]#q}" -m 6 "${mt[@]}" "$pnm" -o "$out" ;;
        esac ;;
    jxl)
        d=0; [ "${toks[0]}" != ll ] && d=${toks[0]#d}
        exec cjxl "$pnm" "$out" -d "$d" -e 7 --num_threads="$thr" --quiet ;;
    avif)
        yuv=444; [ "$C" -le 2 ] && yuv=400
        dep=8; [ "$BD" -gt 8 ] && dep=12
        exec avifenc -c aom -s 6 -j "$thr" --min "${toks[0]#q}" --max "${toks[0]#q}" \
            -y "$yuv" -d "$dep" "$in.png" "$out" > /dev/null ;;
    jls)
        exec "$BIN/jls_driver" enc "${toks[0]#n}" "$pnm" "$out" ;;
    png)
        rm -f "$out"
        exec optipng -quiet -o2 -out "$out" "$in.png" ;;
    esac
    echo "codecs.sh: unknown codec/param $codec $param" >&2
    exit 2 ;;
dec)
    in=$3 ob=$4 thr=${5:-1} src=$6
    read -r W H C BD < "$src.info" || { echo "codecs.sh: no $src.info" >&2; exit 2; }
    pe=ppm; [ "$C" = 1 ] && pe=pgm
    [ "$C" = 2 ] || [ "$C" = 4 ] && pe=pam
    case $codec in
    rsw) exec "$RSWDEC" "$in" -o "$ob.$pe" --threads "$thr" ;;
    opj)
        if [ "$pe" = pam ]; then exec opj_decompress -i "$in" -o "$ob.png" -threads "$thr" > /dev/null
        else exec opj_decompress -i "$in" -o "$ob.$pe" -threads "$thr" > /dev/null; fi ;;
    ojph) exec ojph_expand -i "$in" -o "$ob.$pe" > /dev/null ;;
    jpeg) exec djpeg -outfile "$ob.$pe" "$in" ;;
    webp)
        mt=(); [ "$thr" -gt 1 ] && mt=(-mt)
        if [ "$pe" = pam ]; then exec dwebp -quiet "${mt[@]}" -pam "$in" -o "$ob.pam"
        else exec dwebp -quiet "${mt[@]}" -ppm "$in" -o "$ob.ppm"; fi ;;
    jxl)
        if [ "$pe" = pam ]; then exec djxl "$in" "$ob.png" --num_threads="$thr" --quiet
        else exec djxl "$in" "$ob.$pe" --num_threads="$thr" --quiet; fi ;;
    avif) exec avifdec -j "$thr" --png-compress 0 "$in" "$ob.png" > /dev/null ;;
    jls) exec "$BIN/jls_driver" dec "$in" "$ob.pnm" ;;
    png) exec "$BIN/imgtool" conv "$in" "$ob.pnm" ;;
    esac
    echo "codecs.sh: unknown codec $codec" >&2
    exit 2 ;;
*)
    echo "usage: codecs.sh enc|dec|ext ..." >&2
    exit 2 ;;
esac
