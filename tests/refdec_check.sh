#!/usr/bin/env bash
# refdec_check.sh - decode the conformance vectors with the independent
# Python decoder spec/vectors/refdec.py (written from spec/rsw-format.md,
# no code shared with libsrsw; format versions 1 and 2, images, signals and
# curves) and compare with spec/vectors/SHA256SUMS and spec/vectors/ERRORS
# (error vectors: code, chunk, byte and the image or signal kept), whose
# contents come from the C decoder.
# Part of `make check`.
#
#   bash tests/refdec_check.sh
#
# Every line of SHA256SUMS and ERRORS is checked whose vector file is at
# most REFDEC_MAX_SIZE bytes (default 262144: today that is all of them, in
# about 6 s: the images 4.5 s, the signals and curves under 2 s);
# REFDEC_ALL=1 checks every line whatever the size.  Without python3
# the check is skipped (exit 0).  Prints one line per check, then
# "N passed, N failed"; exits 1 if any check failed.
set -u
here=${BASH_SOURCE[0]%/*}
[ "$here" = "${BASH_SOURCE[0]}" ] && here=.
cd "$here/.." || exit 2

if ! command -v python3 >/dev/null 2>&1; then
    echo "refdec: python3 not found, skipped"
    exit 0
fi

args=()
[ "${REFDEC_ALL:-0}" = 1 ] || args=(--max-size "${REFDEC_MAX_SIZE:-262144}")

log=$(mktemp "${TMPDIR:-/tmp}/refdec_check.XXXXXX") || exit 2
trap 'rm -f "$log"' EXIT

# refdec.py prints "ok ...", "FAIL ..." or "skip ..." per line of SHA256SUMS
# and ERRORS
# and a summary of its own, which is replaced by the closing line below.
PYTHONDONTWRITEBYTECODE=1 python3 spec/vectors/refdec.py "${args[@]}" >"$log" 2>&1
rc=$?
grep -v '^refdec: [0-9]* passed' "$log"

passed=$(grep -c '^ok ' "$log")
failed=$(grep -c '^FAIL ' "$log")
skipped=$(grep -c '^skip ' "$log")
if [ "$rc" -ne 0 ] && [ "$failed" -eq 0 ]; then
    echo "refdec: refdec.py stopped with status $rc"
    failed=1
fi
if [ "$passed" -eq 0 ] && [ "$failed" -eq 0 ]; then
    echo "refdec: no check was run"
    failed=1
fi
[ "$skipped" -gt 0 ] && echo "refdec: $skipped skipped (vector larger than ${REFDEC_MAX_SIZE:-262144} bytes; REFDEC_ALL=1 checks them)"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
