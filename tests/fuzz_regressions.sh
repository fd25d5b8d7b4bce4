#!/usr/bin/env bash
# Replays the fuzz corpora and the saved fuzzer findings without libFuzzer
# (run by `make check` from the repo top, after `make all`).
#
# Each fuzz/fuzz_<name>.c harness is linked with tests/fuzz_driver.c (a
# main() that calls LLVMFuzzerTestOneInput on each file) and libsrsw.a,
# using $CC (default cc).  Every file under fuzz/corpus/fuzz_<name>/ and
# every fuzz/regressions/fuzz_<name>-* goes through its harness: all files
# of a harness in one process first (FUZZ_REGRESSIONS_BATCH_TIMEOUT, default
# 300 s), and when that fails each file in a process of its own, so that the
# culprits are named; a file passes when the harness returns (its checks
# abort() otherwise) within FUZZ_REGRESSIONS_TIMEOUT seconds (default 20).
#
# FUZZ_SAN=1 builds the library sources and the harnesses with
# -fsanitize=address,undefined instead of linking libsrsw.a (needs a
# compiler that has them, e.g. CC=clang or gcc with libasan/libubsan); any
# sanitizer report then fails the file.
#
# Last line: "fuzz-regressions: N passed, M failed"; exit status non-zero on
# any failure.
set -u
cd "$(dirname "$0")/.." || exit 2
ROOT=$(pwd)
HCC=${CC:-cc}
TMO=${FUZZ_REGRESSIONS_TIMEOUT:-20}
BATCH_TMO=${FUZZ_REGRESSIONS_BATCH_TIMEOUT:-300}
B="$ROOT/build/fuzz_regressions"
mkdir -p "$B"

pass=0
fail=0
finish() {
    echo "fuzz-regressions: $pass passed, $fail failed"
    [ "$fail" -eq 0 ]
    exit $?
}

CFL="-O1 -g -std=c11 -D_DEFAULT_SOURCE -Iinclude -Isrc/lib"
if [ "${FUZZ_SAN:-0}" = 1 ]; then
    CFL="$CFL -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
    LIBIN=(src/lib/*.c)
    for f in src/lib/*/*.c; do [ -f "$f" ] && LIBIN+=("$f"); done
    export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    mode="sanitizers"
else
    if [ ! -f libsrsw.a ]; then
        echo "fuzz_regressions: libsrsw.a not built (run make first)"
        fail=1
        finish
    fi
    LIBIN=(libsrsw.a)
    mode="libsrsw.a"
fi

harnesses=()
for src in fuzz/fuzz_*.c; do
    [ -f "$src" ] || continue
    h=$(basename "$src" .c)
    # shellcheck disable=SC2086
    if ! $HCC $CFL ${FUZZ_LDFLAGS:-} -o "$B/$h" "$src" tests/fuzz_driver.c "${LIBIN[@]}" -lz -lm -pthread \
        >"$B/$h.build.log" 2>&1; then
        echo "FAIL: cannot build $h with $HCC ($mode):"
        sed 's/^/    | /' "$B/$h.build.log" | head -n 10
        fail=$((fail + 1))
        continue
    fi
    harnesses+=("$h")
done
if [ "${#harnesses[@]}" -eq 0 ]; then
    echo "fuzz_regressions: no harness built"
    fail=$((fail + 1))
    finish
fi

TO=()
TOB=()
if command -v timeout >/dev/null 2>&1; then TO=(timeout -k 5 "$TMO"); TOB=(timeout -k 5 "$BATCH_TMO"); fi

# one process per harness over all its files; when that fails, each file
# on its own to name the culprits
run_one() {  # harness file -> 0 when it passed, message in $why otherwise
    "${TO[@]}" "$B/$1" "$2" >"$B/out" 2>"$B/err"
    local rc=$?
    [ "$rc" -eq 0 ] && return 0
    if [ "$rc" -eq 124 ]; then why="timeout after ${TMO}s"
    elif [ "$rc" -gt 128 ]; then why="signal $((rc - 128))"
    else why="exit $rc"; fi
    return 1
}
for h in "${harnesses[@]}"; do
    files=()
    if [ -d "fuzz/corpus/$h" ]; then
        for f in "fuzz/corpus/$h"/*; do [ -f "$f" ] && files+=("$f"); done
    fi
    for f in fuzz/regressions/"$h"-*; do [ -f "$f" ] && files+=("$f"); done
    [ "${#files[@]}" -gt 0 ] || continue
    if "${TOB[@]}" "$B/$h" "${files[@]}" >"$B/out" 2>"$B/err"; then
        pass=$((pass + ${#files[@]}))
        echo "$h: ${#files[@]} of ${#files[@]} inputs passed ($mode)"
        continue
    fi
    hp=0
    for f in "${files[@]}"; do
        if run_one "$h" "$f"; then
            pass=$((pass + 1))
            hp=$((hp + 1))
        else
            fail=$((fail + 1))
            echo "FAIL: $h $f ($why)"
            grep -E "ERROR|SUMMARY|runtime error|check failed|#[0-9] " "$B/err" | head -n 8 | sed 's/^/    | /'
        fi
    done
    echo "$h: $hp of ${#files[@]} inputs passed ($mode)"
done
finish
