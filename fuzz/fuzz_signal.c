/* fuzz_signal.c - srsw_signal_decode() of a whole buffer: signal and curve
 * files, the pyramid and the predictive path (spec 17.6).
 *
 * Input: one mode byte, then the .rsw bytes.
 *   mode bit 0    first rewrite the piece CRCs of every LEVL table, the
 *                 stream digest (HEAD and every LEVL) and every chunk
 *                 CRC-32 to match, so that mutations reach the HEAD
 *                 checks and the segment decoders behind the CRCs
 *   mode bits 1-2 level to render (0..3)
 *   mode bits 3-4 == 3: the allocator fails its Nth allocation,
 *                 N = 1 + ((mode >> 5) & 3) (out-of-memory paths)
 *   mode bit 7    ask for the metadata too
 * Limits: max_memory = FUZZ_SIGNAL_LIMIT, the library's defaults else.
 *
 * Checked: the return code is one of the library's; the allocator's peak
 * is within max_memory; samples come back only with a usable HEAD, each
 * within the file's bit depth; nothing is left allocated. */
#include "fuzz_common.h"

#define FUZZ_SIGNAL_CAP ((size_t)192 << 20)
#define FUZZ_SIGNAL_LIMIT ((uint64_t)128 << 20)

/* Two passes: piece CRCs and the digest of them, then the ids and the
 * chunk CRCs. */
static void fix_signal_crcs(uint8_t *b, size_t n) {
    uint32_t pieces = 0, digest = 0;
    size_t head = 0;
    for (int pass = 0; pass < 2; pass++) {
        size_t pos = 8;
        while (pos + 12 <= n) {
            uint32_t len = fuzz_rd32(b + pos);
            if ((uint64_t)len + 12 > n - pos) break;
            uint8_t *type = b + pos + 4, *d = b + pos + 8;
            if (!memcmp(type, "HEAD", 4) && len >= 32) { head = pos + 8; pieces = fuzz_rd32(d + 5); }
            if (!memcmp(type, "LEVL", 4) && pass == 0 && len >= 5 + 8 * (uint64_t)pieces) {
                size_t off = 5 + 8 * (size_t)pieces;
                for (uint32_t k = 0; k < pieces; k++) {
                    uint32_t l = fuzz_rd32(d + 5 + 8 * (size_t)k);
                    if (off + l > len) break;
                    uint32_t c = fuzz_crc32(d + off, l);
                    fuzz_wr32(d + 9 + 8 * (size_t)k, c);
                    off += l;
                    uint8_t c4[4];
                    fuzz_wr32(c4, c);
                    digest = (uint32_t)crc32(digest, c4, 4);
                }
            }
            if (pass == 1) {
                if (!memcmp(type, "LEVL", 4) && len >= 5) fuzz_wr32(d + 1, digest);
                if (head && pos + 8 == head) fuzz_wr32(d + 28, digest);
                fuzz_wr32(d + len, fuzz_crc32(type, 4 + (size_t)len));
            }
            pos += 12 + (size_t)len;
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 1) return 0;
    uint8_t mode = data[0];
    data++; size--;
    unsigned long fail_at = ((mode >> 3) & 3) == 3 ? 1 + ((mode >> 5) & 3) : 0;
    uint8_t *copy = NULL;
    if (mode & 1) {
        copy = malloc(size ? size : 1);
        if (!copy) return 0;
        memcpy(copy, data, size);
        fix_signal_crcs(copy, size);
        data = copy;
    }
    fuzz_alloc_state st;
    srsw_allocator alloc = fuzz_allocator(&st, FUZZ_SIGNAL_CAP, fail_at);
    srsw_decode_options opt;
    srsw_decode_options_default(&opt);
    opt.max_memory = FUZZ_SIGNAL_LIMIT;
    srsw_signal out;
    srsw_signal_info info;
    srsw_metadata *meta = NULL;
    size_t nmeta = 0;
    int rc = srsw_signal_decode(size ? data : NULL, size, (mode >> 1) & 3, &opt, &alloc, &out, &info,
                                (mode & 0x80) ? &meta : NULL, (mode & 0x80) ? &nmeta : NULL);
    FUZZ_CHECK(fuzz_known_error(rc));
    FUZZ_CHECK(srsw_strerror(rc) != NULL);
    FUZZ_CHECK(st.peak <= FUZZ_SIGNAL_LIMIT);
    if (rc == SRSW_OK) FUZZ_CHECK(out.samples != NULL);
    if (out.samples) {
        FUZZ_CHECK(out.channels >= 1 && out.channels <= SRSW_SIGNAL_MAX_CHANNELS);
        FUZZ_CHECK(out.bit_depth >= SRSW_SIGNAL_MIN_DEPTH && out.bit_depth <= SRSW_SIGNAL_MAX_DEPTH);
        const int64_t lo = -((int64_t)1 << (out.bit_depth - 1)), hi = ((int64_t)1 << (out.bit_depth - 1)) - 1;
        for (size_t i = 0; i < (size_t)out.length * out.channels; i++)
            FUZZ_CHECK(out.samples[i] >= lo && out.samples[i] <= hi);
        FUZZ_CHECK(info.block_length == 0 || (info.levels == 0 && info.block_length >= 16));
    }
    srsw_signal_free(&alloc, &out, meta, nmeta);
    FUZZ_CHECK(st.live == 0 && st.blocks == 0);
    free(copy);
    return 0;
}
