#!/usr/bin/env bash
# The public header on its own (run by `make check` after `make all`):
# include/srsw.h compiles alone as C99 and C11 with -Wall -Wextra -Werror
# -pedantic, and as C++ (tests/cxx_header.cpp, g++ -std=c++11 -Wall -Wextra
# -Werror -pedantic, when g++ is there), linked with libsrsw.a and run.
. "$(dirname "$0")/pkg_lib.sh"

printf '#include <srsw.h>\n#include <srsw.h>\nint main(void) { return srsw_version() > 0 ? 0 : 1; }\n' >"$T/h.c"
for std in c99 c11; do
    check "srsw.h alone as $std -pedantic (included twice)" \
        $CC -std=$std -Wall -Wextra -Werror -pedantic -Iinclude -c "$T/h.c" -o "$T/h.o"
done

CXX_=${HEADER_TEST_CXX:-g++}
if ! command -v "$CXX_" >/dev/null 2>&1; then
    skip "$CXX_ not found: C++ check of srsw.h"
    finish
fi
[ -f libsrsw.a ] || { bad "libsrsw.a not built (run make first)"; finish; }
# Compiled without the sanitizers CFLAGS may carry (they may be another
# compiler's); linked with $CC and $LDFLAGS like the other tests.
check "tests/cxx_header.cpp with $CXX_ -std=c++11 -Wall -Wextra -Werror -pedantic" \
    "$CXX_" -std=c++11 -Wall -Wextra -Werror -pedantic -O1 -Iinclude -c tests/cxx_header.cpp -o "$T/cxx.o"
# shellcheck disable=SC2086
check "link cxx_header with libsrsw.a" \
    $CC $CFLAGS $LDFLAGS -o "$T/cxx_header" "$T/cxx.o" libsrsw.a -lz -lm -pthread -lstdc++
check "run cxx_header" "$T/cxx_header"
if grep -q "^cxx_header: ok" "$T/out"; then ok; else bad "cxx_header printed no ok"; fi
finish
