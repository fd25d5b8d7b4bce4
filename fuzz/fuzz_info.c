/* fuzz_info.c - the `rswdec --info` path: srsw_list_chunks() over the whole
 * input, and the incremental decoder fed only until the header is parsed
 * (srsw_decoder_info() stops saying SRSW_ENEEDMORE), then the rest of the
 * input as rswdec does, with the metadata listing.
 *
 * Input: the .rsw bytes as they are (no parameter bytes).  Piece sizes of
 * the header phase cycle through 1, 2, 3, ... 13 bytes.
 *
 * Checked: srsw_list_chunks() reports chunks in order, inside the buffer
 * when it says their CRC was checked, and with a valid return code; the
 * decoder reports the header exactly once the HEAD chunk has been read
 * (never before its last byte), with consistent fields; metadata entries
 * are readable end to end with NUL-terminated names; nothing leaks. */
#include "fuzz_common.h"

#define FUZZ_INFO_CAP ((size_t)192 << 20)

typedef struct list_ctx {
    size_t size;
    uint64_t next;       /* offset the next chunk must start at */
    size_t count;
    int stopped;         /* a truncated chunk was reported: no more calls */
    uint64_t head_end;   /* end offset of the first chunk when it is HEAD */
} list_ctx;

static void on_chunk(void *user, const char type[4], uint64_t offset, uint32_t length, int crc_ok) {
    list_ctx *c = user;
    FUZZ_CHECK(!c->stopped);
    FUZZ_CHECK(offset == c->next);
    FUZZ_CHECK(offset + 8 <= c->size);
    for (int i = 0; i < 4; i++) {
        unsigned char ch = (unsigned char)type[i];
        FUZZ_CHECK((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || ch == ' ');
    }
    FUZZ_CHECK(crc_ok == 0 || crc_ok == 1 || crc_ok == -1);
    if (crc_ok == -1) {
        FUZZ_CHECK(offset + 12 + (uint64_t)length > c->size);
        c->stopped = 1;
    } else {
        FUZZ_CHECK(offset + 12 + (uint64_t)length <= c->size);
    }
    if (c->count == 0 && memcmp(type, "HEAD", 4) == 0) c->head_end = offset + 12 + (uint64_t)length;
    c->next = offset + 12 + (uint64_t)length;
    c->count++;
}

static void check_info(const srsw_info *in) {
    FUZZ_CHECK(in->width >= 1 && in->width <= 65535 && in->height >= 1 && in->height <= 65535);
    FUZZ_CHECK(in->channels >= 1 && in->channels <= 4);
    FUZZ_CHECK(in->bit_depth >= 1 && in->bit_depth <= 16);
    FUZZ_CHECK(in->format_version >= 1 && in->format_version <= SRSW_FORMAT_VERSION);
    /* images have the open rules: cubic (every version), Chaikin and Faber (version 2) */
    FUZZ_CHECK(in->filter_id == SRSW_RULE_CUBIC ||
               (in->format_version >= 2 && (in->filter_id == SRSW_RULE_CHAIKIN || in->filter_id == SRSW_RULE_FABER)));
    FUZZ_CHECK(in->tile_size >= 16 && in->tile_size <= 65535);
    FUZZ_CHECK(in->levels <= 16);
    FUZZ_CHECK(in->segments == in->levels + 1 || in->segments == in->levels + 2);
    FUZZ_CHECK(in->levels_complete <= in->segments);
    FUZZ_CHECK(in->quality == -1 || (in->quality >= 1 && in->quality <= 100));
    FUZZ_CHECK(in->max_error >= -1 && in->max_error <= 65535);
    FUZZ_CHECK((in->max_error >= 0) == (in->segments == in->levels + 2));
    FUZZ_CHECK(in->level_bound[0] == -1);
}

static void walk_metadata(const srsw_decoder *dec) {
    size_t n = srsw_decoder_metadata_count(dec);
    for (size_t i = 0; i < n; i++) {
        srsw_metadata m;
        FUZZ_CHECK(srsw_decoder_metadata(dec, i, &m) == SRSW_OK);
        FUZZ_CHECK(memchr(m.name, 0, sizeof m.name) != NULL);
        FUZZ_CHECK(m.size == 0 || m.data != NULL);
        volatile uint32_t sum = 0;
        for (size_t k = 0; k < m.size; k++) sum += m.data[k];
        (void)sum;
    }
    srsw_metadata m;
    FUZZ_CHECK(srsw_decoder_metadata(dec, n, &m) == SRSW_EINVAL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    /* chunk listing */
    list_ctx lc;
    memset(&lc, 0, sizeof lc);
    lc.size = size;
    lc.next = 8;
    int rc = srsw_list_chunks(size ? data : (const uint8_t *)"", size, on_chunk, &lc);
    FUZZ_CHECK(rc == SRSW_OK || rc == SRSW_ESIGNATURE || rc == SRSW_ETRUNCATED || rc == SRSW_ECORRUPT);
    if (rc == SRSW_ESIGNATURE) FUZZ_CHECK(lc.count == 0);
    if (lc.stopped) FUZZ_CHECK(rc == SRSW_ETRUNCATED);

    /* header phase */
    fuzz_alloc_state st;
    srsw_allocator alloc = fuzz_allocator(&st, FUZZ_INFO_CAP, 0);
    srsw_decoder *dec = NULL;
    FUZZ_CHECK(srsw_decoder_create(NULL, &alloc, &dec) == SRSW_OK);
    srsw_info info;
    size_t pos = 0, piece = 1;
    int irc = SRSW_ENEEDMORE, frc = SRSW_OK;
    while (pos < size) {
        size_t k = size - pos < piece ? size - pos : piece;
        frc = srsw_decoder_feed(dec, data + pos, k);
        FUZZ_CHECK(fuzz_known_error(frc) && frc != SRSW_ENEEDMORE);
        pos += k;
        piece = piece % 13 + 1;
        irc = srsw_decoder_info(dec, &info);
        FUZZ_CHECK(fuzz_known_error(irc));
        if (irc != SRSW_ENEEDMORE) break;
    }
    if (irc == SRSW_OK) {
        check_info(&info);
        /* the header is complete only once the whole HEAD chunk (with its
           CRC) was fed, and then the listing saw that chunk with a good CRC */
        FUZZ_CHECK(lc.head_end != 0 && pos >= lc.head_end);
        FUZZ_CHECK(size >= 8 && memcmp(data + 8 + 4, "HEAD", 4) == 0);
        uint32_t ow, oh;
        FUZZ_CHECK(srsw_decoder_render_size(dec, 0, 0, 0, 0, 0, &ow, &oh) == SRSW_OK);
        FUZZ_CHECK(ow == info.width && oh == info.height);
        FUZZ_CHECK(srsw_decoder_render_size(dec, info.levels + 1, 0, 0, 0, 0, &ow, &oh) == SRSW_EINVAL);
        walk_metadata(dec);
        /* then the rest, as rswdec --info does */
        if (pos < size) {
            frc = srsw_decoder_feed(dec, data + pos, size - pos);
            FUZZ_CHECK(fuzz_known_error(frc) && frc != SRSW_ENEEDMORE);
        }
        srsw_info again;
        FUZZ_CHECK(srsw_decoder_info(dec, &again) == SRSW_OK);
        check_info(&again);
        FUZZ_CHECK(again.width == info.width && again.height == info.height &&
                   again.levels_complete >= info.levels_complete);
        walk_metadata(dec);
    } else if (irc == SRSW_ENEEDMORE) {
        FUZZ_CHECK(pos == size);
    } else {
        FUZZ_CHECK(frc == irc);
    }
    srsw_decoder_destroy(dec);
    FUZZ_CHECK(st.live == 0 && st.blocks == 0);
    return 0;
}
