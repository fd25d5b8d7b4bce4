#!/bin/sh
# mk/deps.sh - the Debian/Ubuntu packages rsw needs: check them, or install
# the missing ones.  `make demo`, `make check`, `make bench` and `make fuzz`
# run `mk/deps.sh install <set>` before they compile anything.
#
#   mk/deps.sh check   SET...  list what is missing; exit 1 when anything is
#   mk/deps.sh install SET...  as root with apt-get: `apt-get update` once,
#                              then `apt-get install` of what is missing;
#                              otherwise print the one command to run, exit 1
#   mk/deps.sh list    SET...  print the packages of the sets
#
# SET:  build  build-essential libpng-dev zlib1g-dev       (make, make demo)
#       check  build + libcmocka-dev pkg-config man-db      (make check)
#       fuzz   build-essential zlib1g-dev clang             (make fuzz)
#       ci     check + clang                                (.ci/run)
# Optional, reported but never installed: python3 (tests/bad_inputs.sh).
#
# Not a Debian system (no dpkg-query): says what is needed and exits 0, so
# that the build goes on and the compiler names what is missing.
#
# Environment (the tests use these to simulate a fresh machine without
# touching the system's packages):
#   RSW_DEPS_EXTRA="pkg ..."  also require these packages
#   RSW_DEPS_AS_USER=1        behave as when not root
#   RSW_DEPS_APT_GET=CMD      apt-get to run (default apt-get)
#   RSW_DEPS_DRYRUN=1         print the apt-get commands instead of running
#                             them (exit 1: the packages are still missing)
set -u

me="mk/deps.sh"
usage() {
    echo "usage: $me check|install|list build|check|fuzz|ci ..." >&2
    exit 2
}
[ $# -ge 2 ] || usage
mode=$1
shift
case $mode in check|install|list) ;; *) usage ;; esac

pkgs=""
optional=""
add() {
    for p in "$@"; do
        case " $pkgs " in *" $p "*) ;; *) pkgs="$pkgs $p" ;; esac
    done
}
for set in "$@"; do
    case $set in
    build) add build-essential libpng-dev zlib1g-dev ;;
    check) add build-essential libpng-dev zlib1g-dev libcmocka-dev pkg-config man-db
           optional="python3" ;;
    fuzz) add build-essential zlib1g-dev clang ;;
    ci) add build-essential libpng-dev zlib1g-dev libcmocka-dev pkg-config man-db clang
        optional="python3" ;;
    *) echo "$me: unknown set '$set' (build, check, fuzz, ci)" >&2; exit 2 ;;
    esac
done
# shellcheck disable=SC2086
add ${RSW_DEPS_EXTRA:-}
pkgs=${pkgs# }

if [ "$mode" = list ]; then
    echo "$pkgs"
    exit 0
fi

if ! command -v dpkg-query >/dev/null 2>&1; then
    echo "$me: not a Debian/Ubuntu system; rsw needs a C11 compiler, make, libpng and zlib"
    echo "$me: (and cmocka, pkg-config, man for make check; clang for make fuzz)"
    exit 0
fi

installed() {
    [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" = "install ok installed" ]
}
missing() {
    m=""
    for p in $pkgs; do installed "$p" || m="$m $p"; done
    echo "${m# }"
}

miss=$(missing)
for p in $optional; do
    command -v "$p" >/dev/null 2>&1 || echo "$me: optional $p not found (apt-get install $p)"
done
[ -z "$miss" ] && exit 0

cmd="apt-get update && apt-get install -y $miss"
if [ "$mode" = check ]; then
    echo "$me: missing packages: $miss"
    echo "$me: to install them: $cmd"
    exit 1
fi

apt=${RSW_DEPS_APT_GET:-apt-get}
uid=$(id -u 2>/dev/null || echo 1)
[ "${RSW_DEPS_AS_USER:-0}" = 1 ] && uid=1000
if [ "$uid" != 0 ] || ! command -v "$apt" >/dev/null 2>&1; then
    echo "$me: missing packages: $miss"
    if [ "$uid" != 0 ] && command -v sudo >/dev/null 2>&1; then
        echo "$me: run:  sudo sh -c '$cmd'"
    else
        echo "$me: run as root:  $cmd"
    fi
    exit 1
fi

echo "$me: installing $miss"
if [ "${RSW_DEPS_DRYRUN:-0}" = 1 ]; then
    echo "$me: dry run, would run: $apt update"
    echo "$me: dry run, would run: $apt install -y $miss"
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
# Another apt may hold the locks for a while (a shared machine).
tries=0
until "$apt" -o DPkg::Lock::Timeout=300 update -qq; do
    tries=$((tries + 1))
    if [ $tries -ge 5 ]; then
        echo "$me: '$apt update' failed; run as root:  $cmd"
        exit 1
    fi
    sleep 10
done
# shellcheck disable=SC2086
if ! "$apt" -o DPkg::Lock::Timeout=300 install -y -qq $miss; then
    echo "$me: '$apt install' failed; run as root:  $cmd"
    exit 1
fi
miss=$(missing)
if [ -n "$miss" ]; then
    echo "$me: still missing after $apt install: $miss"
    exit 1
fi
echo "$me: installed"
