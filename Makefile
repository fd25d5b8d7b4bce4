# rsw - build, test, demo, install.  See README.md.
#
# Command-line variables:
#   CC CFLAGS CPPFLAGS LDFLAGS   compiler and flags, e.g.
#                      make CC=clang CFLAGS="-O1 -g -fsanitize=address,undefined" \
#                           LDFLAGS="-fsanitize=address,undefined"
#   WERROR=1           warnings are errors (the default of `make check`;
#                      `make check WERROR=0` turns it off); plain `make` does
#                      not use -Werror, so a newer compiler's warnings still build
#   PREFIX LIBDIR INCLUDEDIR BINDIR MANDIR PKGCONFIGDIR DESTDIR
#                      where `make install` / `make uninstall` put things
#   DEPS=install|check|no  what the dependency step of demo, check, bench,
#                      fuzz does (mk/deps.sh): install missing Debian
#                      packages when it can (default), only check, or skip
# Changed flags are noticed (build/flags): objects are rebuilt with them.
.DEFAULT_GOAL := all
CC      ?= cc
CFLAGS  ?= -O3 -g
LDFLAGS ?=

PREFIX       ?= /usr/local
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
BINDIR       ?= $(PREFIX)/bin
MANDIR       ?= $(PREFIX)/share/man
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig
INSTALL      ?= install

# ---- version, from the public header ------------------------------------
hdr_define = $(shell sed -n 's/^\#define SRSW_VERSION_$(1)  *"*\([0-9A-Za-z.+~-]*\)"*.*/\1/p' include/srsw.h)
VERSION_MAJOR := $(call hdr_define,MAJOR)
VERSION_MINOR := $(call hdr_define,MINOR)
VERSION_PATCH := $(call hdr_define,PATCH)
VERSION       := $(call hdr_define,STRING)
ifneq ($(VERSION),$(VERSION_MAJOR).$(VERSION_MINOR).$(VERSION_PATCH))
$(warning include/srsw.h: SRSW_VERSION_STRING "$(VERSION)" is not MAJOR.MINOR.PATCH)
endif

# The SONAME carries the major version: it changes exactly when the ABI does.
SO_LINK := libsrsw.so
SO_NAME := libsrsw.so.$(VERSION_MAJOR)
SO_REAL := libsrsw.so.$(VERSION_MAJOR).$(VERSION_MINOR).$(VERSION_PATCH)

# ---- flags ----------------------------------------------------------------
WERROR ?= $(if $(filter check,$(MAKECMDGOALS)),1,0)
export WERROR
WARN := -Wall -Wextra $(if $(filter 1,$(WERROR)),-Werror)
CPPFLAGS_LIB := -Iinclude -Isrc/lib -D_POSIX_C_SOURCE=200809L $(CPPFLAGS)
# The tools see the public header only.
CPPFLAGS_CLI := -Iinclude -D_POSIX_C_SOURCE=200809L $(CPPFLAGS)
ALL_CFLAGS := -std=c11 $(WARN) $(CFLAGS) -pthread
LIB_CFLAGS := $(ALL_CFLAGS) -fPIC -fvisibility=hidden
DEPFLAGS   := -MMD -MP
LIBS_LIB := -lz -lm -pthread
LIBS_CLI := -lpng -lz -lm -pthread

# ---- sources ------------------------------------------------------------
LIB_SRC := $(sort $(wildcard src/lib/*.c src/lib/*/*.c))
LIB_OBJ := $(LIB_SRC:%.c=build/%.o)
CLI_COMMON := build/src/cli/image_io.o build/src/cli/image_reader.o build/src/cli/png_io.o build/src/cli/pnm_io.o \
              build/src/cli/sample_layout.o build/src/cli/cli_util.o build/src/cli/signal_io.o build/src/cli/wav_io.o \
              build/src/cli/csv_io.o build/src/cli/signal_cli.o
CLI_OBJ := $(CLI_COMMON) build/src/cli/rswenc.o build/src/cli/rswdec.o

TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(TEST_SRC:tests/%.c=build/tests/%)

# Stamps: build/flags holds the flags, build/lib-sources the library's
# source list; each is rewritten (a new mtime) only when that changes, so
# objects are rebuilt with new flags and the libraries lose a removed file.
define write_stamp
ifneq ($$(file <$(1)),$$($(2)))
$$(file >$(1),$$($(2)))
endif
endef
FLAGS_NOW := $(CC) | $(CPPFLAGS_LIB) | $(LIB_CFLAGS) | $(LDFLAGS)
$(shell mkdir -p build)
$(eval $(call write_stamp,build/flags,FLAGS_NOW))
$(eval $(call write_stamp,build/lib-sources,LIB_SRC))
build/flags build/lib-sources:
	@mkdir -p build
	@echo '$(subst ','\'',$(if $(filter build/flags,$@),$(FLAGS_NOW),$(LIB_SRC)))' > $@

# ---- dependency step: Debian packages before anything is compiled ---------
DEPS ?= install
DEPS_SETS := $(strip $(if $(filter demo bench,$(MAKECMDGOALS)),build) \
                     $(if $(filter check,$(MAKECMDGOALS)),check) \
                     $(if $(filter fuzz fuzz-run fuzz-run-%,$(MAKECMDGOALS)),fuzz))
DEPS_STEP := $(if $(and $(DEPS_SETS),$(filter-out no,$(DEPS))),deps)

MAN1 := man/rswenc.1 man/rswdec.1
MAN3 := man/libsrsw.3

all: libsrsw.a $(SO_REAL) $(SO_NAME) $(SO_LINK) rswenc rswdec

build/src/lib/%.o: src/lib/%.c build/flags | $(DEPS_STEP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_LIB) $(LIB_CFLAGS) $(DEPFLAGS) -c $< -o $@

build/src/cli/%.o: src/cli/%.c build/flags | $(DEPS_STEP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_CLI) $(ALL_CFLAGS) $(DEPFLAGS) -c $< -o $@

libsrsw.a: $(LIB_OBJ) build/lib-sources
	rm -f $@
	ar rcs $@ $(LIB_OBJ)

# One set of objects (PIC, hidden visibility) for both libraries.
$(SO_REAL): $(LIB_OBJ) build/lib-sources
	$(CC) -shared $(LIB_CFLAGS) $(LDFLAGS) -Wl,-soname,$(SO_NAME) -o $@ $(LIB_OBJ) $(LIBS_LIB)

$(SO_NAME): $(SO_REAL)
	ln -sf $(SO_REAL) $@

$(SO_LINK): $(SO_NAME)
	ln -sf $(SO_NAME) $@

# The tools link the static library: they run from the build tree as is.
rswenc: build/src/cli/rswenc.o $(CLI_COMMON) libsrsw.a
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $^ $(LIBS_CLI)

rswdec: build/src/cli/rswdec.o $(CLI_COMMON) libsrsw.a
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $^ $(LIBS_CLI)

# Unit tests link libsrsw.a: they call internal (hidden) functions too.
build/tests/%: tests/%.c libsrsw.a $(CLI_COMMON) build/flags | $(DEPS_STEP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS_LIB) -Isrc/cli $(ALL_CFLAGS) $(DEPFLAGS) $(LDFLAGS) -o $@ $< $(CLI_COMMON) libsrsw.a $(LIBS_CLI) -lcmocka

-include $(LIB_OBJ:.o=.d) $(CLI_OBJ:.o=.d) $(TEST_BIN:=.d)

# pkg-config file; libdir and includedir relative to ${prefix} when inside it.
pc_dir = $(patsubst $(PREFIX)/%,$${prefix}/%,$(1))
build/srsw.pc: srsw.pc.in include/srsw.h FORCE
	@sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@LIBDIR@|$(call pc_dir,$(LIBDIR))|g' \
	     -e 's|@INCLUDEDIR@|$(call pc_dir,$(INCLUDEDIR))|g' -e 's|@VERSION@|$(VERSION)|g' \
	     srsw.pc.in > $@.tmp
	@if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv -f $@.tmp $@; echo "generated $@"; fi

deps:
	@sh mk/deps.sh $(if $(filter no,$(DEPS)),check,$(DEPS)) $(or $(DEPS_SETS),build)

# The test command of the README and of CI.  WERROR defaults to 1 here.
PKG_TESTS := tests/signal_cli_test.sh tests/deps_test.sh tests/shared_lib_test.sh tests/header_test.sh \
             tests/man_test.sh tests/install_test.sh
check: all $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; ./$$t; done
	@CC="$(CC)" CFLAGS="$(CFLAGS)" LDFLAGS="$(LDFLAGS)" bash tests/cli_test.sh
	@CC="$(CC)" FUZZ_LDFLAGS="$(LDFLAGS)" bash tests/fuzz_regressions.sh
	@bash tests/refdec_check.sh
	@CC="$(CC)" CFLAGS="$(CFLAGS)" LDFLAGS="$(LDFLAGS)" BAD_INPUTS_MD=build/bad_inputs_check.md bash tests/bad_inputs_cli.sh
	@set -e; for t in $(PKG_TESTS); do \
	  echo "== $$t"; \
	  MAKE="$(MAKE)" CC="$(CC)" CFLAGS="$(CFLAGS)" LDFLAGS="$(LDFLAGS)" bash $$t; \
	done

demo: all
	./rswenc samples/sample.png -o build/sample.rsw -q 75 -v --psnr
	./rswdec build/sample.rsw -o build/sample_decoded.png -v
	./rswdec build/sample.rsw -o build/sample_level2.png --level 2
	./rswdec --info build/sample.rsw
	@echo "demo: wrote build/sample.rsw, build/sample_decoded.png, build/sample_level2.png"

# The per-kernel table of the speed section comes from test_checkasm --bench
# (it needs cmocka: without it the bench runs and says the table is missing).
bench: all
	@$(MAKE) --no-print-directory build/tests/test_checkasm || echo "bench: test_checkasm not built (cmocka missing?): no per-kernel table"
	bash tests/bench/run.sh

# Fuzzers need clang with libFuzzer.
FUZZ_CC ?= clang
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
FUZZ_HARNESS := $(basename $(notdir $(wildcard fuzz/fuzz_*.c)))
SECONDS ?= 60
FUZZ_BIN := $(addprefix build/fuzz/,$(FUZZ_HARNESS))
# The library is compiled once per flavour and linked into every harness.
# fuzz_roundtrip's input is parameters and pixels, not a format to parse:
# comparison tracing finds nothing there and made it 4x slower, so it links
# objects built without it.
FUZZ_OBJ_CMP := $(LIB_SRC:%.c=build/fuzz/cmp/%.o)
FUZZ_OBJ_NOCMP := $(LIB_SRC:%.c=build/fuzz/nocmp/%.o)
FUZZ_LIB_FLAGS := $(CPPFLAGS_LIB) -D_DEFAULT_SOURCE -g -O1 \
    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
# One target per harness: `make -j2 fuzz-run` builds and runs them two at a
# time (each fuzzer is one process on one core), each into its own log.
# Binaries are built aside and renamed, so a running fuzzer is not disturbed.
fuzz: $(FUZZ_BIN)

build/fuzz/cmp/%.o: %.c | $(DEPS_STEP)
	@mkdir -p $(@D)
	@$(FUZZ_CC) $(FUZZ_LIB_FLAGS) $(DEPFLAGS) -c $< -o $@
build/fuzz/nocmp/%.o: %.c | $(DEPS_STEP)
	@mkdir -p $(@D)
	@$(FUZZ_CC) $(FUZZ_LIB_FLAGS) -fno-sanitize-coverage=trace-cmp $(DEPFLAGS) -c $< -o $@
-include $(FUZZ_OBJ_CMP:.o=.d) $(FUZZ_OBJ_NOCMP:.o=.d)

$(filter-out build/fuzz/fuzz_roundtrip,$(FUZZ_BIN)): $(FUZZ_OBJ_CMP)
build/fuzz/fuzz_roundtrip: $(FUZZ_OBJ_NOCMP)
build/fuzz/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz_common.h | $(DEPS_STEP)
	@echo "== build $(@F)"
	@$(FUZZ_CC) $(CPPFLAGS_LIB) -D_DEFAULT_SOURCE $(FUZZ_FLAGS) \
	    $(if $(filter fuzz_roundtrip,$(@F)),-fno-sanitize-coverage=trace-cmp) \
	    -o $@.tmp $< $(filter %.o,$^) -lz -lm -pthread
	@mv -f $@.tmp $@

fuzz-run: $(addprefix fuzz-run-,$(FUZZ_HARNESS))

# Not .PHONY (a phony target skips the pattern rule); no such file exists,
# so each run happens every time.  The log is printed whole on a failure.
fuzz-run-%: build/fuzz/%
	@mkdir -p build/fuzz/corpus_$*
	@dict=""; [ -f fuzz/$*.dict ] && dict="-dict=fuzz/$*.dict"; \
	  [ -f fuzz/rsw.dict ] && [ -z "$$dict" ] && dict="-dict=fuzz/rsw.dict"; \
	  echo "== $* for $(SECONDS) s (log build/fuzz/$*.log)"; \
	  if ./build/fuzz/$* $$dict -max_total_time=$(SECONDS) -print_final_stats=1 -rss_limit_mb=2048 \
	      build/fuzz/corpus_$* fuzz/corpus/$* > build/fuzz/$*.log 2>&1; then \
	    grep -E "^(Done|stat::number_of_executed_units|stat::peak_rss_mb)" build/fuzz/$*.log | sed "s/^/$*: /"; \
	  else cat build/fuzz/$*.log; echo "fuzz-run: $* FAILED (log build/fuzz/$*.log)"; exit 1; fi

# ---- install ------------------------------------------------------------
install: all build/srsw.pc
	$(INSTALL) -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(BINDIR) \
	    $(DESTDIR)$(PKGCONFIGDIR) $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man3
	$(INSTALL) -m 644 libsrsw.a $(SO_REAL) $(DESTDIR)$(LIBDIR)
	ln -sf $(SO_REAL) $(DESTDIR)$(LIBDIR)/$(SO_NAME)
	ln -sf $(SO_NAME) $(DESTDIR)$(LIBDIR)/$(SO_LINK)
	$(INSTALL) -m 644 include/srsw.h $(DESTDIR)$(INCLUDEDIR)
	$(INSTALL) -m 644 build/srsw.pc $(DESTDIR)$(PKGCONFIGDIR)
	$(INSTALL) -m 755 rswenc rswdec $(DESTDIR)$(BINDIR)
	$(INSTALL) -m 644 $(MAN1) $(DESTDIR)$(MANDIR)/man1
	$(INSTALL) -m 644 $(MAN3) $(DESTDIR)$(MANDIR)/man3

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/libsrsw.a $(DESTDIR)$(LIBDIR)/$(SO_REAL) \
	    $(DESTDIR)$(LIBDIR)/$(SO_NAME) $(DESTDIR)$(LIBDIR)/$(SO_LINK) \
	    $(DESTDIR)$(INCLUDEDIR)/srsw.h $(DESTDIR)$(PKGCONFIGDIR)/srsw.pc \
	    $(DESTDIR)$(BINDIR)/rswenc $(DESTDIR)$(BINDIR)/rswdec \
	    $(addprefix $(DESTDIR)$(MANDIR)/man1/,$(notdir $(MAN1))) \
	    $(addprefix $(DESTDIR)$(MANDIR)/man3/,$(notdir $(MAN3)))

clean:
	rm -rf build libsrsw.a libsrsw.so libsrsw.so.[0-9]* rswenc rswdec

FORCE:

.PHONY: all check demo bench fuzz fuzz-run install uninstall clean deps FORCE
