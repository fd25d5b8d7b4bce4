#!/usr/bin/env bash
# The shared library (run by `make check` after `make all`): the real file
# libsrsw.so.MAJOR.MINOR.PATCH with SONAME libsrsw.so.MAJOR (MAJOR and the
# rest from include/srsw.h), the links libsrsw.so.MAJOR and libsrsw.so, and
# its dynamic symbols: exactly the functions include/srsw.h declares (all
# srsw_*), nothing internal.
. "$(dirname "$0")/pkg_lib.sh"

real=libsrsw.so.$V_MAJOR.$V_MINOR.$V_PATCH
soname=libsrsw.so.$V_MAJOR
if [ "$VERSION" = "$V_MAJOR.$V_MINOR.$V_PATCH" ]; then ok; else bad "SRSW_VERSION_STRING $VERSION is not MAJOR.MINOR.PATCH"; fi
for f in "$real" "$soname" libsrsw.so; do
    if [ -e "$f" ]; then ok; else bad "$f not built"; finish; fi
done
if [ -f "$real" ] && [ ! -L "$real" ]; then ok; else bad "$real is not a regular file"; fi
if [ "$(readlink "$soname")" = "$real" ]; then ok; else bad "$soname does not link to $real"; fi
if [ "$(readlink libsrsw.so)" = "$soname" ]; then ok; else bad "libsrsw.so does not link to $soname"; fi

for tool in readelf nm; do
    command -v $tool >/dev/null || { skip "$tool not found (binutils)"; finish; }
done
got=$(readelf -d "$real" | sed -n 's/.*(SONAME).*\[\(.*\)\].*/\1/p')
if [ "$got" = "$soname" ]; then ok; else bad "SONAME is '$got', expected $soname"; fi

# What the header declares: function names in the preprocessed header
# (comments gone), marked with SRSW_API.
if ! ${CC} -E -P -DSRSW_API=SRSW_API_MARK include/srsw.h >"$T/h.i" 2>"$T/err"; then
    bad "preprocess include/srsw.h"; finish
fi
grep -o 'srsw_[a-z0-9_]*[[:space:]]*(' "$T/h.i" | tr -d '( \t' | sort -u >"$T/declared"
grep -o 'SRSW_API_MARK[^(]*(' "$T/h.i" | grep -o 'srsw_[a-z0-9_]*' | sort -u >"$T/marked"
if [ -s "$T/declared" ]; then ok; else bad "no function found in include/srsw.h"; fi
if cmp -s "$T/declared" "$T/marked"; then ok; else
    bad "functions in include/srsw.h without SRSW_API: $(comm -23 "$T/declared" "$T/marked" | tr '\n' ' ')"
fi

# Defined dynamic symbols, less what linkers and sanitizer runtimes add.
nm -D --defined-only "$real" | awk '{print $NF}' | sed 's/@.*//' |
    grep -Ev '^(_init|_fini|_edata|_end|__bss_start|_ITM_.*|__gmon_start__|__(asan|ubsan|odr_asan|sancov|lsan|msan|tsan)[a-zA-Z0-9_.]*|___asan[a-zA-Z0-9_.]*)$' |
    sort -u >"$T/exported"
n=$(wc -l <"$T/exported")
if ! grep -qv '^srsw_' "$T/exported"; then ok; else
    bad "exported symbols outside srsw_*: $(grep -v '^srsw_' "$T/exported" | head -n 20 | tr '\n' ' ')"
fi
if cmp -s "$T/declared" "$T/exported"; then ok; else
    bad "exported symbols differ from the header's functions: missing: $(comm -23 "$T/declared" "$T/exported" | tr '\n' ' ') extra: $(comm -13 "$T/declared" "$T/exported" | tr '\n' ' ')"
fi
# The library's internal functions are hidden.
for s in mem_alloc header_parse srsw_crc32; do
    if grep -qx "$s" "$T/exported"; then bad "internal $s is exported"; else ok; fi
done
echo "$NAME: $real, SONAME $soname, $n exported symbols"
finish
