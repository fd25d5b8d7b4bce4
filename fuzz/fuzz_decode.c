/* fuzz_decode.c - one-shot srsw_decode() of a whole buffer.
 *
 * Input: one mode byte, then the .rsw bytes.
 *   mode bit 0    allow_truncated (1) or strict (0)
 *   mode bit 1    threads = 1 (set) or all cores
 *   mode bits 2-3 == 3: the allocator fails its Nth allocation,
 *                 N = 1 + ((mode >> 4) & 3) (out-of-memory paths)
 *   mode bit 6    first rewrite every chunk and tile CRC-32 to match
 *                 (fuzz_fix_crcs), so that mutations reach the parsers
 *                 and the segment decoder behind the CRC checks
 * The decode limits are the library's defaults except max_memory =
 * FUZZ_DECODE_LIMIT; the allocator given to the library counts the bytes
 * live at once and fails past FUZZ_DECODE_CAP (above the limit), so the
 * fuzzer hunts memory bombs: any input whose decode makes the allocator see
 * more than max_memory at once is a finding.
 *
 * Checked: the return code is one of the library's; the peak seen by the
 * allocator is within max_memory; an image is returned on success, and
 * otherwise only with allow_truncated (the best image of what came before
 * a truncation or damage), packed, with a valid shape and every sample
 * within its bit depth; nothing is left allocated. */
#include "fuzz_common.h"

#ifndef FUZZ_DECODE_CAP
#define FUZZ_DECODE_CAP ((size_t)192 << 20)
#endif
#define FUZZ_DECODE_LIMIT ((uint64_t)128 << 20)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    uint8_t mode = data[0];
    data++; size--;
    int allow_truncated = mode & 1;
    unsigned long fail_at = ((mode >> 2) & 3) == 3 ? 1 + ((mode >> 4) & 3) : 0;
    uint8_t *copy = NULL;
    if (mode & 0x40) {
        copy = malloc(size ? size : 1);
        if (!copy) return 0;
        memcpy(copy, data, size);
        fuzz_fix_crcs(copy, size);
        data = copy;
    }

    fuzz_alloc_state st;
    srsw_allocator alloc = fuzz_allocator(&st, FUZZ_DECODE_CAP, fail_at);
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    opt.threads = (mode & 2) ? 1 : 0;
    opt.max_memory = FUZZ_DECODE_LIMIT;

    srsw_image img;
    memset(&img, 0xA5, sizeof img);
    int rc = srsw_decode(size ? data : NULL, size, &opt, &alloc, allow_truncated, &img);
    FUZZ_CHECK(fuzz_known_error(rc));
    FUZZ_CHECK(srsw_strerror(rc) != NULL);
    FUZZ_CHECK(st.peak <= FUZZ_DECODE_LIMIT);
    if (rc == SRSW_OK) FUZZ_CHECK(img.pixels != NULL);
    if (img.pixels && rc != SRSW_OK) FUZZ_CHECK(allow_truncated);
    if (img.pixels) {
        FUZZ_CHECK(img.width >= 1 && img.width <= 65535 && img.height >= 1 && img.height <= 65535);
        FUZZ_CHECK(img.channels >= 1 && img.channels <= 4);
        FUZZ_CHECK(img.bit_depth >= 1 && img.bit_depth <= 16);
        FUZZ_CHECK(img.stride == srsw_image_row_bytes(img.width, img.channels, img.bit_depth));
        fuzz_check_range(&img);
        srsw_free(&alloc, img.pixels);
    } else {
        FUZZ_CHECK(img.pixels == NULL);
    }
    FUZZ_CHECK(st.live == 0 && st.blocks == 0);
    free(copy);
    return 0;
}
