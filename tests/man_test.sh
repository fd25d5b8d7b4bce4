#!/usr/bin/env bash
# The man pages (run by `make check` after `make all`): man/rswenc.1,
# man/rswdec.1 and man/libsrsw.3 format without a warning (mandoc -T lint
# when there, groff -man -ww, man --warnings -l), and say what the code says:
# every option and exit status that `rswenc --help` / `rswdec --help` list,
# every function and SRSW_E* code of include/srsw.h.
. "$(dirname "$0")/pkg_lib.sh"

PAGES="man/rswenc.1 man/rswdec.1 man/libsrsw.3"
have() { command -v "$1" >/dev/null 2>&1; }
linted=0
for p in $PAGES; do
    [ -f "$p" ] || { bad "$p missing"; continue; }
    if have mandoc; then
        linted=1
        mandoc -T lint -W warning "$p" >"$T/err" 2>&1
        if [ ! -s "$T/err" ]; then ok; else bad "mandoc -T lint $p"; fi
    fi
    if have groff; then
        linted=1
        groff -man -ww -z "$p" >"$T/err" 2>&1
        if [ ! -s "$T/err" ]; then ok; else bad "groff -man -ww $p"; fi
    fi
    if have man; then
        linted=1
        LC_ALL=C MANWIDTH=250 man --warnings -l "$p" >"$T/$(basename "$p").txt" 2>"$T/err"
        if [ ! -s "$T/err" ] && grep -q '^NAME' "$T/$(basename "$p").txt"; then ok; else bad "man --warnings -l $p"; fi
    elif have groff; then
        groff -man -Tascii -P-cbou -rLL=250n "$p" >"$T/$(basename "$p").txt" 2>/dev/null
    fi
done
if [ $linted = 0 ]; then
    skip "none of mandoc, groff, man found (apt-get install man-db): man pages not checked"
    finish
fi

# section SECTION FILE: the rendered text of one section
section() { awk -v s="$1" '/^[A-Z][A-Z ]*$/ { on = ($0 == s); next } on' "$2"; }
word() { grep -qE -- "(^|[^A-Za-z0-9-])$1([^A-Za-z0-9-]|\$)" "$2"; }

for tool in rswenc rswdec; do
    txt="$T/$tool.1.txt"
    [ -s "$txt" ] || continue
    if ! ./$tool --help >"$T/help" 2>&1; then bad "./$tool --help (run make first)"; continue; fi
    opts=$(grep -E '^ +-' "$T/help" | grep -oE -- '(^|[ ,])--?[A-Za-z][A-Za-z0-9-]*' | tr -d ' ,' | sort -u)
    [ -n "$opts" ] || bad "no option found in $tool --help"
    for o in $opts; do
        if word "$o" "$txt"; then ok; else bad "man/$tool.1 does not document $o (listed by $tool --help)"; fi
    done
    codes=$(sed -n '/^Exit status/,$p' "$T/help" | sed -n 's/^ *\([0-9][0-9]*\)  .*/\1/p')
    [ -n "$codes" ] || bad "no exit status found in $tool --help"
    section "EXIT STATUS" "$txt" >"$T/exit"
    for c in $codes; do
        if grep -qE "^ +$c( |\$)" "$T/exit"; then ok; else bad "man/$tool.1 EXIT STATUS lacks $c (listed by $tool --help)"; fi
    done
    for c in $(sed -n 's/^ *\([0-9][0-9]*\)  .*/\1/p' "$T/exit"); do
        if echo "$codes" | grep -qx "$c"; then ok; else bad "man/$tool.1 lists exit status $c, $tool --help does not"; fi
    done
done

txt="$T/libsrsw.3.txt"
if [ -s "$txt" ]; then
    $CC -E -P include/srsw.h 2>/dev/null | grep -o 'srsw_[a-z0-9_]*[[:space:]]*(' | tr -d '( \t' | sort -u >"$T/funcs"
    [ -s "$T/funcs" ] || bad "no function found in include/srsw.h"
    section SYNOPSIS "$txt" >"$T/synopsis"
    while read -r f; do
        if word "$f" "$T/synopsis"; then ok; else bad "man/libsrsw.3 SYNOPSIS lacks $f (declared in include/srsw.h)"; fi
        if [ "$(grep -oE -- "(^|[^A-Za-z0-9_])$f\(" "$txt" | wc -l)" -ge 2 ]; then ok; else bad "man/libsrsw.3 does not describe $f"; fi
    done <"$T/funcs"
    for e in $(grep -oE '\bSRSW_E[A-Z]+\b' include/srsw.h | sort -u); do
        if word "$e" "$txt"; then ok; else bad "man/libsrsw.3 lacks $e (include/srsw.h)"; fi
    done
fi
finish
