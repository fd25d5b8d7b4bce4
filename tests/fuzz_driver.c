/* fuzz_driver.c - a main() for the fuzz harnesses without libFuzzer: runs
 * LLVMFuzzerTestOneInput once on each file named on the command line (a
 * directory is walked, one level).  Used by tests/fuzz_regressions.sh and
 * tests/bad_inputs.sh; link with one fuzz/fuzz_*.c and libsrsw.a.
 * A failing input aborts (the harness's checks) or is reported by the
 * sanitizers when built with them; otherwise prints "ok N" and exits 0.
 * FUZZ_DRIVER_PREFIX=HEX (e.g. "03") puts those bytes before each file's
 * contents: the parameter bytes of harnesses that take some. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "fuzz_driver: cannot open %s\n", path); return 1; }
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    if (!buf) { fclose(f); return 1; }
    for (;;) {
        if (n == cap) {
            uint8_t *nb = realloc(buf, cap * 2);
            if (!nb) { free(buf); fclose(f); return 1; }
            buf = nb; cap *= 2;
        }
        size_t k = fread(buf + n, 1, cap - n, f);
        if (k == 0) break;
        n += k;
    }
    fclose(f);
    /* an exactly sized copy, so that reads past the end are caught */
    const char *pre = getenv("FUZZ_DRIVER_PREFIX");
    size_t np = pre ? strlen(pre) / 2 : 0;
    uint8_t *exact = malloc(np + n ? np + n : 1);
    if (!exact) { free(buf); return 1; }
    for (size_t i = 0; i < np; i++) {
        unsigned v = 0;
        sscanf(pre + 2 * i, "%2x", &v);
        exact[i] = (uint8_t)v;
    }
    memcpy(exact + np, buf, n);
    n += np;
    free(buf);
    if (getenv("FUZZ_DRIVER_VERBOSE")) fprintf(stderr, "fuzz_driver: %s (%zu bytes)\n", path, n);
    LLVMFuzzerTestOneInput(exact, n);
    free(exact);
    return 0;
}

int main(int argc, char **argv) {
    int count = 0, bad = 0;
    for (int i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st) == 0 && S_ISDIR(st.st_mode)) {
            DIR *d = opendir(argv[i]);
            if (!d) { bad++; continue; }
            struct dirent *e;
            while ((e = readdir(d)) != NULL) {
                if (e->d_name[0] == '.') continue;
                char path[4096];
                snprintf(path, sizeof path, "%s/%s", argv[i], e->d_name);
                bad += run_file(path);
                count++;
            }
            closedir(d);
        } else {
            bad += run_file(argv[i]);
            count++;
        }
    }
    printf("ok %d\n", count - bad);
    return bad ? 1 : 0;
}
