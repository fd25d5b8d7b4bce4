/*
 * srsw.h - public API of libsrsw, the rsw image codec.
 *
 * rsw codes images with a fixed-point reverse cubic B-spline subdivision
 * (Samavati & Bartels), per-band dead-zone quantization and a context-adaptive
 * binary range coder, in a .rsw container laid out coarse to fine so that any
 * prefix of a file decodes to the best image it holds.
 *
 * Conventions: every function that can fail returns an int, 0 on success and
 * a negative SRSW_E* code on failure; srsw_strerror() names it.  There is no
 * global state: distinct encoders/decoders may be used from distinct threads.
 * Memory comes from the allocator given (or malloc/free when it is NULL).
 */
#ifndef SRSW_H
#define SRSW_H

#include <stddef.h>
#include <stdint.h>

/* SRSW_API marks the functions the shared library exports; libsrsw is built
 * with -fvisibility=hidden, so nothing else in it is visible. */
#ifndef SRSW_API
#if defined(__GNUC__) && __GNUC__ >= 4
#define SRSW_API __attribute__((visibility("default")))
#else
#define SRSW_API
#endif
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define SRSW_VERSION_MAJOR 1
#define SRSW_VERSION_MINOR 0
#define SRSW_VERSION_PATCH 0
#define SRSW_VERSION_STRING "1.0.0"
/* The container format version this library writes (and the highest it reads). */
#define SRSW_FORMAT_VERSION 1

/* Library version at run time, as MAJOR*10000 + MINOR*100 + PATCH. */
SRSW_API int srsw_version(void);

/* ---- error codes ------------------------------------------------------ */
enum {
    SRSW_OK = 0,
    SRSW_EINVAL = -1,     /* an argument is out of range or inconsistent */
    SRSW_ENOMEM = -2,     /* an allocation failed */
    SRSW_ELIMIT = -3,     /* the input exceeds a configured limit */
    SRSW_ESIGNATURE = -4, /* not an .rsw file, or corrupted in transfer */
    SRSW_EVERSION = -5,   /* format version other than the one this library reads */
    SRSW_ECORRUPT = -6,   /* malformed header, chunk or coded data */
    SRSW_ECRC = -7,       /* a chunk's CRC-32 does not match */
    SRSW_EUNSUPPORTED = -8, /* a feature this library does not implement */
    SRSW_ENEEDMORE = -9,  /* more input bytes are needed (incremental decoder) */
    SRSW_ETRUNCATED = -10,/* input ended before the image was complete */
    SRSW_EIO = -11,       /* a read or write callback failed */
    SRSW_EBOUND = -12,    /* internal check: error bound violated (a bug) */
    SRSW_ESTATE = -13     /* call not valid in the current state */
};

SRSW_API const char *srsw_strerror(int code);

/* ---- memory ----------------------------------------------------------- */
typedef struct srsw_allocator {
    void *(*alloc)(void *opaque, size_t size);
    void (*release)(void *opaque, void *ptr);
    void *opaque;
} srsw_allocator;

/* ---- images ----------------------------------------------------------- */
/* Interleaved samples.  bit_depth 8: uint8_t samples; 1..16 (>8): uint16_t
 * samples in native byte order.  channels: 1 gray, 2 gray+alpha, 3 RGB,
 * 4 RGBA.  stride is in bytes between row starts (0 means packed). */
typedef struct srsw_image {
    uint32_t width;
    uint32_t height;
    uint32_t channels;
    uint32_t bit_depth;
    size_t stride;
    void *pixels;
} srsw_image;

/* Bytes per row of a packed image; 0 on overflow or bad parameters. */
SRSW_API size_t srsw_image_row_bytes(uint32_t width, uint32_t channels, uint32_t bit_depth);

/* ---- metadata carried through the container --------------------------- */
enum {
    SRSW_META_ICC = 1,  /* ICC profile; name = profile name */
    SRSW_META_EXIF = 2,
    SRSW_META_XMP = 3,
    SRSW_META_TEXT = 4  /* key/value text; name = key */
};

typedef struct srsw_metadata {
    uint32_t kind;      /* SRSW_META_* */
    char name[80];      /* NUL-terminated; may be empty */
    const uint8_t *data;
    size_t size;
} srsw_metadata;

/* ---- encoder ---------------------------------------------------------- */
typedef struct srsw_encode_options {
    int quality;        /* 1..100, default 75; ignored when max_error >= 0 */
    int max_error;      /* -1 (default): plain lossy; D >= 0: every decoded
                           sample within D of the source (0 = lossless) */
    int levels;         /* pyramid levels, 0 = automatic (default) */
    int tile_size;      /* tile edge in samples, 16..65535; 0 = default */
    int threads;        /* worker threads, 0 = all cores (default) */
    int coords;         /* 1 (default): orthonormal coordinates; 0: paper's */
} srsw_encode_options;

SRSW_API void srsw_encode_options_default(srsw_encode_options *opt);

typedef struct srsw_encode_stats {
    double seconds;
    size_t bytes;
    double certified_bound; /* -1 when the file is not error-bounded */
} srsw_encode_stats;

/* Encode img into a newly allocated buffer (*out, *out_size), freed with
 * srsw_free(alloc, *out).  meta may be NULL when meta_count is 0.  stats may
 * be NULL. */
SRSW_API int srsw_encode(const srsw_image *img, const srsw_encode_options *opt,
                const srsw_metadata *meta, size_t meta_count,
                const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                srsw_encode_stats *stats);

SRSW_API void srsw_free(const srsw_allocator *alloc, void *ptr);

/* Stream variant: the encoded file is handed to write(user, data, size) in
 * pieces, in order; a nonzero return from write stops with SRSW_EIO.  The
 * callback is called only once the whole file has been encoded (and, for
 * bounded files, verified), so a failing encode writes nothing. */
typedef int (*srsw_write_fn)(void *user, const uint8_t *data, size_t size);
SRSW_API int srsw_encode_write(const srsw_image *img, const srsw_encode_options *opt,
                      const srsw_metadata *meta, size_t meta_count,
                      const srsw_allocator *alloc, srsw_write_fn write,
                      void *user, srsw_encode_stats *stats);

/* ---- decoder ---------------------------------------------------------- */
typedef struct srsw_decode_options {
    uint64_t max_pixels;  /* default 1 << 28 (268 MP) */
    uint64_t max_memory;  /* bytes the decoder may allocate, default 4 GiB */
    uint32_t max_tiles;   /* default 1 << 20 */
    uint32_t max_levels;  /* default 16 */
    int threads;          /* 0 = all cores (default) */
} srsw_decode_options;

SRSW_API void srsw_decode_options_default(srsw_decode_options *opt);

/* What the header says, and how much of the file has been received. */
typedef struct srsw_info {
    uint32_t width, height, channels, bit_depth;
    uint32_t format_version;
    uint32_t colour_transform;   /* 0 none, 1 YCoCg-R */
    uint32_t tile_size;
    uint32_t levels;             /* pyramid levels in the file */
    uint32_t segments;           /* segments per tile: levels + 1, plus 1
                                    for the residual of bounded files */
    uint32_t filter_id;          /* 1 = open cubic B-spline reverse subdivision */
    uint32_t coords;             /* 0 paper's coordinates, 1 orthonormal */
    uint32_t tiles_x, tiles_y;
    int32_t quality;             /* as recorded by the encoder, -1 if unknown */
    int32_t max_error;           /* certified bound of the full decode, -1 none */
    /* Progress: segments complete in every tile (0..segments; segment 0 is
       the coarsest band, 1..levels the detail levels coarse to fine, then
       the residual of bounded files) and tiles that also have the next. */
    uint32_t levels_complete;
    uint32_t tiles_complete_next;
    int complete;                /* 1 when the end chunk has been read */
    /* Certified max error of a full-size decode from the first k segments
       (index k = 1..segments), -1 when unknown.  Set for bounded files. */
    int32_t level_bound[19];
} srsw_info;

typedef struct srsw_decoder srsw_decoder;

SRSW_API int srsw_decoder_create(const srsw_decode_options *opt,
                        const srsw_allocator *alloc, srsw_decoder **out);
SRSW_API void srsw_decoder_destroy(srsw_decoder *dec);

/* Feed the next bytes of the file, in pieces of any size.  Returns 0 when the
 * bytes were taken (more may be needed), or a negative error.  Once an error
 * was returned, the decoder keeps what it had decoded before it. */
SRSW_API int srsw_decoder_feed(srsw_decoder *dec, const uint8_t *data, size_t size);

/* Header and progress; SRSW_ENEEDMORE while the header is not complete. */
SRSW_API int srsw_decoder_info(const srsw_decoder *dec, srsw_info *info);

/* Dimensions of an image rendered at pyramid level `level` (0 = full size)
 * and region (x, y, w, h) in full-size coordinates (w = h = 0: whole image).
 * The region is clipped to the image; it covers at least one sample. */
SRSW_API int srsw_decoder_render_size(const srsw_decoder *dec, uint32_t level,
                             uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                             uint32_t *out_w, uint32_t *out_h);

/* Render the best image available now into caller memory: out->width,
 * height must be those given by srsw_decoder_render_size, out->channels and
 * out->bit_depth those of the file, out->pixels and out->stride the caller's.
 * Missing details count as zero. */
SRSW_API int srsw_decoder_render(srsw_decoder *dec, uint32_t level, uint32_t x,
                        uint32_t y, uint32_t w, uint32_t h, srsw_image *out);

/* Metadata chunks received so far; pointers stay valid until destroy. */
SRSW_API size_t srsw_decoder_metadata_count(const srsw_decoder *dec);
SRSW_API int srsw_decoder_metadata(const srsw_decoder *dec, size_t index,
                          srsw_metadata *out);

/* One-shot decode of a whole buffer into a newly allocated packed image
 * (free img->pixels with srsw_free).  Built on the incremental decoder.  A
 * truncated buffer gives the best image it holds and SRSW_ETRUNCATED when
 * `allow_truncated`, an error otherwise. */
SRSW_API int srsw_decode(const uint8_t *data, size_t size,
                const srsw_decode_options *opt, const srsw_allocator *alloc,
                int allow_truncated, srsw_image *img);

/* Chunk listing for tools: calls fn for every chunk header parsed in data
 * (type, offset, length, crc_ok).  Stops at the first error. */
typedef void (*srsw_chunk_fn)(void *user, const char type[4], uint64_t offset,
                              uint32_t length, int crc_ok);
SRSW_API int srsw_list_chunks(const uint8_t *data, size_t size, srsw_chunk_fn fn,
                     void *user);

#ifdef __cplusplus
}
#endif
#endif /* SRSW_H */
