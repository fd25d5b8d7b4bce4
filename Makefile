# rsw - build, test, demo.  CC, CFLAGS, LDFLAGS, PREFIX may be given on the
# command line: `make CC=clang CFLAGS="-O1 -g -fsanitize=address,undefined"`.
CC      ?= cc
CFLAGS  ?= -O2 -g
LDFLAGS ?=
PREFIX  ?= /usr/local
WARN    := -Wall -Wextra -Werror -std=c11
CPPFLAGS_ALL := -Iinclude -Isrc/lib -D_POSIX_C_SOURCE=200809L $(CPPFLAGS)
ALL_CFLAGS := $(WARN) $(CFLAGS) -fPIC -pthread
LIBS_LIB := -lz -lm -pthread
LIBS_CLI := -lpng -lz -lm -pthread

LIB_SRC := $(sort $(wildcard src/lib/*.c))
LIB_OBJ := $(LIB_SRC:%.c=build/%.o)
CLI_COMMON := build/src/cli/image_io.o build/src/cli/png_io.o build/src/cli/pnm_io.o build/src/cli/sample_layout.o build/src/cli/cli_util.o

TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(TEST_SRC:tests/%.c=build/tests/%)

all: libsrsw.a libsrsw.so rswenc rswdec

build/%.o: %.c $(wildcard include/*.h src/lib/*.h src/cli/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(ALL_CFLAGS) -c $< -o $@

# The tools see the public header only.
build/src/cli/%.o: src/cli/%.c $(wildcard include/*.h src/cli/*.h)
	@mkdir -p $(dir $@)
	$(CC) -Iinclude -D_POSIX_C_SOURCE=200809L $(CPPFLAGS) $(ALL_CFLAGS) -c $< -o $@

libsrsw.a: $(LIB_OBJ)
	rm -f $@
	ar rcs $@ $^

libsrsw.so: $(LIB_OBJ)
	$(CC) -shared $(ALL_CFLAGS) $(LDFLAGS) -o $@ $^ $(LIBS_LIB)

rswenc: build/src/cli/rswenc.o $(CLI_COMMON) libsrsw.a
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $^ $(LIBS_CLI)

rswdec: build/src/cli/rswdec.o $(CLI_COMMON) libsrsw.a
	$(CC) $(ALL_CFLAGS) $(LDFLAGS) -o $@ $^ $(LIBS_CLI)

build/tests/%: tests/%.c libsrsw.a $(CLI_COMMON) $(wildcard tests/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Isrc/cli $(ALL_CFLAGS) $(LDFLAGS) -o $@ $< $(CLI_COMMON) libsrsw.a $(LIBS_CLI) -lcmocka

# The test command of the README and of CI.
check: all $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; ./$$t; done
	@bash tests/cli_test.sh
	@CC="$(CC)" FUZZ_LDFLAGS="$(LDFLAGS)" bash tests/fuzz_regressions.sh

demo: all
	./rswenc samples/sample.png -o build/sample.rsw -q 75 -v --psnr
	./rswdec build/sample.rsw -o build/sample_decoded.png -v
	./rswdec build/sample.rsw -o build/sample_level2.png --level 2
	./rswdec --info build/sample.rsw
	@echo "demo: wrote build/sample.rsw, build/sample_decoded.png, build/sample_level2.png"

bench: all
	bash tests/bench/run.sh

# Fuzzers need clang with libFuzzer.
FUZZ_CC ?= clang
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
FUZZ_HARNESS := $(basename $(notdir $(wildcard fuzz/fuzz_*.c)))
SECONDS ?= 60
# fuzz_roundtrip's input is parameters and pixels, not a format to parse:
# comparison tracing finds nothing there and made it 4x slower.
# Binaries are built aside and renamed, so a running fuzzer is not disturbed.
fuzz:
	@mkdir -p build/fuzz
	@for h in $(FUZZ_HARNESS); do \
	  echo "== $$h"; \
	  extra=""; [ $$h = fuzz_roundtrip ] && extra="-fno-sanitize-coverage=trace-cmp"; \
	  $(FUZZ_CC) $(CPPFLAGS_ALL) -D_DEFAULT_SOURCE $(FUZZ_FLAGS) $$extra -o build/fuzz/$$h.tmp fuzz/$$h.c $(LIB_SRC) -lz -lm -pthread || exit 1; \
	  mv -f build/fuzz/$$h.tmp build/fuzz/$$h; \
	done

fuzz-run: fuzz
	@for h in $(FUZZ_HARNESS); do \
	  mkdir -p build/fuzz/corpus_$$h; \
	  dict=""; [ -f fuzz/$$h.dict ] && dict="-dict=fuzz/$$h.dict"; [ -f fuzz/rsw.dict ] && [ -z "$$dict" ] && dict="-dict=fuzz/rsw.dict"; \
	  echo "== $$h for $(SECONDS) s"; \
	  ./build/fuzz/$$h $$dict -max_total_time=$(SECONDS) -print_final_stats=1 -rss_limit_mb=2048 \
	      build/fuzz/corpus_$$h fuzz/corpus/$$h || exit 1; \
	done

install: all
	install -d $(DESTDIR)$(PREFIX)/lib $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/bin
	install -m 644 libsrsw.a libsrsw.so $(DESTDIR)$(PREFIX)/lib
	install -m 644 include/srsw.h $(DESTDIR)$(PREFIX)/include
	install -m 755 rswenc rswdec $(DESTDIR)$(PREFIX)/bin

clean:
	rm -rf build libsrsw.a libsrsw.so rswenc rswdec

.PHONY: all check demo bench fuzz fuzz-run install clean
