# tests/pkg_lib.sh - sourced by the packaging tests (deps_test.sh,
# shared_lib_test.sh, header_test.sh, man_test.sh, install_test.sh):
# pass/fail counting, the version from include/srsw.h, a scratch directory.
# Each test ends with "NAME: N passed, M failed (K skipped)" and exits
# non-zero on any failure.
set -u
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 2
ROOT=$(pwd)
NAME=$(basename "$0" .sh)
pass=0
fail=0
skipped=0
ok() { pass=$((pass + 1)); }
bad() {
    fail=$((fail + 1))
    echo "FAIL: $*"
    if [ -n "${T:-}" ] && [ -s "$T/err" ]; then sed 's/^/    | /' "$T/err" | head -n 8; fi
    return 0
}
skip() { skipped=$((skipped + 1)); echo "skip: $*"; }
finish() {
    echo "$NAME: $pass passed, $fail failed ($skipped skipped)"
    [ "$fail" -eq 0 ]
    exit $?
}
# check DESC CMD...: CMD must succeed (stdout in $T/out, stderr in $T/err).
check() {
    local desc=$1
    shift
    if "$@" >"$T/out" 2>"$T/err"; then ok; else bad "$desc"; fi
}
hdr_define() { sed -n "s/^#define $1  *\"*\([^\" ]*\)\"*.*/\1/p" "$ROOT/include/srsw.h"; }
VERSION=$(hdr_define SRSW_VERSION_STRING)
V_MAJOR=$(hdr_define SRSW_VERSION_MAJOR)
V_MINOR=$(hdr_define SRSW_VERSION_MINOR)
V_PATCH=$(hdr_define SRSW_VERSION_PATCH)
: "${CC:=cc}" "${CFLAGS:=-O2 -g}" "${LDFLAGS:=}" "${MAKE:=make}"
mkdir -p "$ROOT/build"
T=$(mktemp -d "$ROOT/build/$NAME.XXXXXX") || exit 2
trap 'rm -rf "$T"' EXIT
