#!/usr/bin/env bash
# The dependency step, mk/deps.sh (run by `make check`), on a simulated
# fresh machine: a package that does not exist stands for a missing one
# (RSW_DEPS_EXTRA), a fake apt-get records what would be run, and
# RSW_DEPS_AS_USER=1 plays a user who is not root.  The system's packages
# are never touched.
. "$(dirname "$0")/pkg_lib.sh"

DEPS=mk/deps.sh
NOPKG=rsw-no-such-package-for-test
unset RSW_DEPS_EXTRA RSW_DEPS_AS_USER RSW_DEPS_APT_GET RSW_DEPS_DRYRUN
# expect RC DESC CMD...
expect() {
    local want=$1 desc=$2 rc
    shift 2
    "$@" >"$T/out" 2>&1
    rc=$?
    if [ "$rc" -eq "$want" ]; then ok; else bad "$desc: exit $rc, expected $want"; sed 's/^/    | /' "$T/out" | head -n 8; fi
}
has() { if grep -qF -- "$1" "$T/out"; then ok; else bad "$2: output lacks '$1'"; sed 's/^/    | /' "$T/out" | head -n 8; fi; }

# the sets
expect 0 "list" sh $DEPS list build check fuzz ci
for p in build-essential libpng-dev zlib1g-dev libcmocka-dev pkg-config man-db clang; do has "$p" "list"; done
expect 2 "unknown set" sh $DEPS check nosuchset
expect 2 "unknown mode" sh $DEPS frobnicate build

if ! command -v dpkg-query >/dev/null 2>&1; then
    expect 0 "not Debian: no stop" sh $DEPS install check
    has "not a Debian" "not Debian"
    finish
fi

# what make check needs is there (make check ran the step first)
expect 0 "check build" sh $DEPS check build

# a missing package: check names it and the command
expect 1 "check with a missing package" env RSW_DEPS_EXTRA=$NOPKG sh $DEPS check build
has "missing packages: $NOPKG" "check"
has "apt-get install -y $NOPKG" "check"

# not root: stops with the one command, runs nothing
printf '#!/bin/sh\necho "$*" >> "%s/apt.log"\n' "$T" >"$T/apt-get"
chmod +x "$T/apt-get"
expect 1 "install as a user" env RSW_DEPS_EXTRA=$NOPKG RSW_DEPS_AS_USER=1 RSW_DEPS_APT_GET="$T/apt-get" sh $DEPS install build
has "apt-get update && apt-get install -y $NOPKG" "install as a user"
if [ ! -e "$T/apt.log" ]; then ok; else bad "install as a user ran apt-get"; fi

# root without apt-get: the command too
expect 1 "install without apt-get" env RSW_DEPS_EXTRA=$NOPKG RSW_DEPS_APT_GET=/nonexistent/apt-get sh $DEPS install build
has "apt-get install -y $NOPKG" "install without apt-get"

# root with apt-get (fake): update once, then install of exactly what is missing
if [ "$(id -u)" = 0 ]; then
    expect 1 "install as root (fake apt-get)" env RSW_DEPS_EXTRA=$NOPKG RSW_DEPS_APT_GET="$T/apt-get" sh $DEPS install build
    has "installing $NOPKG" "install as root"
    has "still missing after" "install as root"
    if [ "$(grep -c '^-o .* update' "$T/apt.log")" = 1 ]; then ok; else bad "apt-get update not run exactly once"; fi
    if grep -qE "install -y( -qq)? $NOPKG\$" "$T/apt.log"; then ok; else bad "apt-get install of the missing package"; sed 's/^/    | /' "$T/apt.log"; fi
else
    skip "not root: install path with a fake apt-get"
fi

# dry run prints the commands
expect 1 "dry run" env RSW_DEPS_EXTRA=$NOPKG RSW_DEPS_DRYRUN=1 sh $DEPS install build
has "apt-get install -y $NOPKG" "dry run"

# through make: demo stops before compiling anything, with the command
expect 2 "make demo with a missing package" env RSW_DEPS_EXTRA=$NOPKG RSW_DEPS_AS_USER=1 $MAKE --no-print-directory demo
has "apt-get install -y $NOPKG" "make demo"
if ! grep -qE -- "(^| )-c .*\.c|rswenc samples" "$T/out"; then ok; else bad "make demo went on after the dependency step"; fi
# DEPS=no skips the step
expect 0 "make -n demo DEPS=no" env RSW_DEPS_EXTRA=$NOPKG $MAKE --no-print-directory -n demo DEPS=no
finish
