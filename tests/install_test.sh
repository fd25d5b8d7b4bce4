#!/usr/bin/env bash
# make install / make uninstall (run by `make check` after `make all`):
#  1. default locations under a temporary DESTDIR: every file where it
#     belongs, srsw.pc with the header's version; a program built with
#     `pkg-config --cflags --libs srsw` against the installed tree links the
#     shared libsrsw.so.MAJOR and, run with LD_LIBRARY_PATH, encodes and
#     decodes through the public API (tests/pkg_consumer.c); the same
#     program linked statically from `pkg-config --static --libs srsw`
#  2. PREFIX, LIBDIR, INCLUDEDIR, BINDIR, MANDIR, PKGCONFIGDIR all given
#  3. after each `make uninstall`, no file or link is left
# $MAKE, $CC, $CFLAGS, $LDFLAGS come from `make check`.
. "$(dirname "$0")/pkg_lib.sh"

command -v pkg-config >/dev/null || { skip "pkg-config not found (apt-get install pkg-config)"; finish; }
soname=libsrsw.so.$V_MAJOR
real=$soname.$V_MINOR.$V_PATCH

# left DIR: files and links under DIR (none expected after uninstall)
left() { find "$1" ! -type d | sed "s|^$1||"; }
# mk DESC ARGS...: make ARGS, quietly
mk() {
    local desc=$1
    shift
    if $MAKE --no-print-directory -s "$@" >"$T/out" 2>"$T/err"; then ok; else bad "$desc"; return 1; fi
}
# consumer DESTDIR PKGCONFIGDIR LIBDIR: build and run tests/pkg_consumer.c
consumer() {
    local d=$1 pcdir=$2 libdir=$3 cflags libs
    export PKG_CONFIG_PATH="$d$pcdir" PKG_CONFIG_SYSROOT_DIR="$d" PKG_CONFIG_LIBDIR="$d$pcdir"
    if [ "$(pkg-config --modversion srsw 2>"$T/err")" = "$VERSION" ]; then ok; else bad "pkg-config --modversion srsw is not $VERSION"; fi
    cflags=$(pkg-config --cflags srsw) && libs=$(pkg-config --libs srsw) || { bad "pkg-config --cflags --libs srsw"; return; }
    case " $cflags " in *" -I$d"*) ok ;; *) bad "pkg-config --cflags '$cflags' outside the install tree" ;; esac
    # shellcheck disable=SC2086
    check "build pkg_consumer against the installed tree ($cflags $libs)" \
        $CC $CFLAGS $cflags -o "$T/consumer" tests/pkg_consumer.c $LDFLAGS $libs
    if readelf -d "$T/consumer" 2>/dev/null | grep -q "NEEDED.*\[$soname\]"; then ok; else bad "pkg_consumer does not need $soname"; fi
    if LD_LIBRARY_PATH="$d$libdir" "$T/consumer" >"$T/out" 2>"$T/err" && grep -q "^pkg_consumer: ok $VERSION" "$T/out"; then ok
    else bad "pkg_consumer with the installed shared library"; fi
    # static: -lsrsw taken as libsrsw.a, Libs.private must be enough
    libs=$(pkg-config --static --libs srsw | sed 's/-lsrsw\b/-l:libsrsw.a/')
    # shellcheck disable=SC2086
    check "link pkg_consumer statically ($libs)" \
        $CC $CFLAGS $cflags -o "$T/consumer_static" tests/pkg_consumer.c $LDFLAGS $libs
    if ! readelf -d "$T/consumer_static" 2>/dev/null | grep -q "NEEDED.*libsrsw"; then ok; else bad "static pkg_consumer needs libsrsw"; fi
    check "run static pkg_consumer" "$T/consumer_static"
    unset PKG_CONFIG_PATH PKG_CONFIG_SYSROOT_DIR PKG_CONFIG_LIBDIR
}

stamp() { stat -c '%Y %n' libsrsw.a "$real" rswenc rswdec 2>/dev/null; }
before=$(stamp)

# ---- 1. defaults -------------------------------------------------------------
D="$T/dest1"
P=/usr/local
mk "make install DESTDIR=$D" install DESTDIR="$D"
for f in bin/rswenc bin/rswdec lib/libsrsw.a lib/$real include/srsw.h lib/pkgconfig/srsw.pc \
         share/man/man1/rswenc.1 share/man/man1/rswdec.1 share/man/man3/libsrsw.3; do
    if [ -f "$D$P/$f" ] && [ ! -L "$D$P/$f" ]; then ok; else bad "not installed: $P/$f"; fi
done
if [ "$(readlink "$D$P/lib/$soname")" = "$real" ]; then ok; else bad "$P/lib/$soname is not a link to $real"; fi
if [ "$(readlink "$D$P/lib/libsrsw.so")" = "$soname" ]; then ok; else bad "$P/lib/libsrsw.so is not a link to $soname"; fi
if cmp -s include/srsw.h "$D$P/include/srsw.h"; then ok; else bad "installed srsw.h differs"; fi
if [ -x "$D$P/bin/rswenc" ] && [ ! -x "$D$P/lib/libsrsw.a" ]; then ok; else bad "modes of installed files"; fi
pc="$D$P/lib/pkgconfig/srsw.pc"
if grep -qx "prefix=$P" "$pc" && grep -qx "Version: $VERSION" "$pc" && grep -qx 'libdir=${prefix}/lib' "$pc" &&
   grep -q '^Libs.private:.*-lz' "$pc"; then ok; else bad "srsw.pc contents"; sed 's/^/    | /' "$pc"; fi
if "$D$P/bin/rswenc" --version 2>&1 | grep -qF "$VERSION"; then ok; else bad "installed rswenc --version"; fi
consumer "$D" "$P/lib/pkgconfig" "$P/lib"
mk "make uninstall DESTDIR=$D" uninstall DESTDIR="$D"
if [ -z "$(left "$D")" ]; then ok; else bad "left after make uninstall: $(left "$D" | tr '\n' ' ')"; fi

# ---- 2. every directory given ---------------------------------------------------
D="$T/dest2"
vars=(PREFIX=/opt/rsw LIBDIR=/opt/rsw/lib64 INCLUDEDIR=/opt/rsw/inc/rsw BINDIR=/opt/bin
      MANDIR=/opt/man PKGCONFIGDIR=/opt/pc)
mk "make install ${vars[*]} DESTDIR=$D" install "${vars[@]}" DESTDIR="$D"
for f in /opt/bin/rswenc /opt/bin/rswdec /opt/rsw/lib64/libsrsw.a /opt/rsw/lib64/$real /opt/rsw/inc/rsw/srsw.h \
         /opt/pc/srsw.pc /opt/man/man1/rswdec.1 /opt/man/man3/libsrsw.3; do
    if [ -f "$D$f" ]; then ok; else bad "not installed: $f"; fi
done
if [ -L "$D/opt/rsw/lib64/$soname" ] && [ -L "$D/opt/rsw/lib64/libsrsw.so" ]; then ok; else bad "links in LIBDIR"; fi
pc="$D/opt/pc/srsw.pc"
if grep -qx 'libdir=${prefix}/lib64' "$pc" && grep -qx 'includedir=${prefix}/inc/rsw' "$pc"; then ok
else bad "srsw.pc libdir/includedir"; sed 's/^/    | /' "$pc"; fi
consumer "$D" /opt/pc /opt/rsw/lib64
mk "make uninstall ${vars[*]} DESTDIR=$D" uninstall "${vars[@]}" DESTDIR="$D"
if [ -z "$(left "$D")" ]; then ok; else bad "left after make uninstall: $(left "$D" | tr '\n' ' ')"; fi
# make install rebuilt nothing that make all had built (same flags)
if [ "$(stamp)" = "$before" ]; then ok; else bad "make install rebuilt the library or the tools"; fi
finish
