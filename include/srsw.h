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

#define SRSW_VERSION_MAJOR 2
#define SRSW_VERSION_MINOR 5
#define SRSW_VERSION_PATCH 2
#define SRSW_VERSION_STRING "2.5.2"
/* The container format version this library writes, and the highest it
 * reads (it reads every version from 1 on). */
#define SRSW_FORMAT_VERSION 2
#define SRSW_FORMAT_VERSION_STRING "2"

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
    SRSW_EBOUND = -12     /* internal check: error bound violated (a bug) */
};

/* ---- limits of the format ---------------------------------------------- */
#define SRSW_MAX_DIMENSION 65535u  /* width, height */
#define SRSW_MAX_CHANNELS 4u
#define SRSW_MAX_BIT_DEPTH 16u
#define SRSW_MIN_TILE 16u
#define SRSW_MAX_TILE 65535u
#define SRSW_MAX_LEVELS 16u
#define SRSW_MAX_ERROR 65535       /* largest max_error */
/* segments per tile at most: coarse band, one per level, residual */
#define SRSW_MAX_SEGMENTS (SRSW_MAX_LEVELS + 2u)

SRSW_API const char *srsw_strerror(int code);

/* ---- memory ----------------------------------------------------------- */
/* Both functions, or pass NULL for malloc/free (an allocator with only one
 * of them is rejected with SRSW_EINVAL).  With more than one thread they
 * are called from several threads at once. */
typedef struct srsw_allocator {
    void *(*alloc)(void *opaque, size_t size);
    void (*release)(void *opaque, void *ptr);
    void *opaque;
} srsw_allocator;

/* ---- processor features ---------------------------------------------- */
/* Which kernels to run: the best this processor has (default), or the
 * portable C reference only.  Every choice gives the same bits. */
enum { SRSW_CPU_AUTO = 0, SRSW_CPU_C = 1 };

/* Name of the kernel set `cpu` selects on this processor ("c", "avx2"). */
SRSW_API const char *srsw_cpu_name(int cpu);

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
    int quality;        /* 1..100, default 75; ignored (any value) when max_error >= 0 */
    int max_error;      /* -1 (default): plain lossy; D >= 0: every decoded
                           sample within D of the source (0 = lossless) */
    int levels;         /* pyramid levels, 0 = automatic (default) */
    int tile_size;      /* tile edge in samples, SRSW_MIN_TILE..SRSW_MAX_TILE; 0 = default */
    int threads;        /* worker threads, 0 = all cores (default) */
    int coords;         /* 1 (default): orthonormal coordinates; 0: paper's */
    int cpu;            /* SRSW_CPU_AUTO (default) or SRSW_CPU_C (same bytes) */
    int effort;         /* 0 (default): bounded files try four base steps
                           on a sample and keep the best; SRSW_EFFORT_FAST:
                           one, the usual best (10-40 % faster; files larger,
                           most of all for graphics and depth maps, where an
                           empty base wins) */
    int filter;         /* 0 (default) or SRSW_RULE_CUBIC: the open cubic
                           B-spline; SRSW_RULE_CHAIKIN, SRSW_RULE_FABER: the
                           open rules of the signal path (slower, no SIMD) */
    int reserved[7];    /* must be zero (as srsw_encode_options_default sets
                           them): fields to come, 0 meaning today's behaviour */
} srsw_encode_options;

#define SRSW_EFFORT_FAST 1
SRSW_API void srsw_encode_options_default(srsw_encode_options *opt);

typedef struct srsw_encode_stats {
    double seconds;
    size_t bytes;
    double certified_bound; /* -1 when the file is not error-bounded */
    /* seconds of the worker threads, summed over them: analysis (the
     * transform into bands), coding (quantization with rate-distortion
     * choices, and the range coder), and for bounded files the residual
     * and its verification (base-step trials included in all three) */
    double transform_seconds, entropy_seconds, bound_seconds;
    double reserved[1];     /* zero */
} srsw_encode_stats;

/* Encode img into a newly allocated buffer (*out, *out_size), freed with
 * srsw_free(alloc, *out).  meta may be NULL when meta_count is 0; an item's
 * data may be NULL only when its size is 0.  stats may be NULL.  Samples
 * above 2^bit_depth - 1 are an error (SRSW_EINVAL), not clipped. */
SRSW_API int srsw_encode(const srsw_image *img, const srsw_encode_options *opt,
                const srsw_metadata *meta, size_t meta_count,
                const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                srsw_encode_stats *stats);

SRSW_API void srsw_free(const srsw_allocator *alloc, void *ptr);

/* Stream variant: the encoded file is handed to write(user, data, size) in
 * pieces, in order, straight from the coded segments (no copy of the whole
 * file); a nonzero return from write stops with SRSW_EIO.  The callback is
 * called only once the whole file has been encoded (and, for bounded files,
 * verified), so a failing encode writes nothing. */
typedef int (*srsw_write_fn)(void *user, const uint8_t *data, size_t size);
SRSW_API int srsw_encode_write(const srsw_image *img, const srsw_encode_options *opt,
                      const srsw_metadata *meta, size_t meta_count,
                      const srsw_allocator *alloc, srsw_write_fn write,
                      void *user, srsw_encode_stats *stats);

/* ---- encoder fed by rows ---------------------------------------------- */
/* An encoder that takes the image in rows, top to bottom, so that the image
 * never has to be in memory: it holds one tile row of samples (tile_size
 * rows of the image width) and, until the file is written, the coded
 * segments of the tiles done (about the size of the file).  Once a tile
 * row is complete its tiles are coded on the workers.  The file is written
 * by srsw_encoder_finish, only once every tile is coded (and, for bounded
 * files, verified): its header holds a digest of every segment, and a
 * failing encode writes nothing.
 *
 * Lossy files (max_error < 0) are the bytes srsw_encode gives for the same
 * image and options.  A bounded file's base step is chosen by trials on a
 * sample of tiles; srsw_encode samples the whole image, this encoder the
 * tiles of the first tile row (all of them up to 8, else 8 spread along
 * it), so for an image of more than one tile row the base step, and the
 * bytes, may differ from srsw_encode's (the bound holds either way).
 * Bounded files are verified tile by tile as they are coded: each tile is
 * decoded from its coded bytes with the decoder's arithmetic and every
 * sample checked against the source rows (SRSW_EBOUND on a violation).
 *
 * Memory: the strip (width x tile_size samples), the coded segments, and
 * per worker thread the working set of one tile (about 40 bytes per pixel
 * of it, 64 for bounded files: 42 / 67 MiB for a 1024 x 1024 RGB tile).
 * The encoder has no memory limit of its own (srsw_encode_options has no
 * max_memory); every allocation goes through the allocator given.
 *
 * Every function returns 0 or a negative SRSW_E* code.  After an error the
 * encoder only gives that error again; destroy it. */
typedef struct srsw_encoder srsw_encoder;

/* An encoder of a width x height image of `channels` and `bit_depth`, as in
 * srsw_image.  opt may be NULL (defaults), alloc NULL (malloc/free).  All
 * the encoder's big buffers are allocated here. */
SRSW_API int srsw_encoder_create(uint32_t width, uint32_t height, uint32_t channels,
                        uint32_t bit_depth, const srsw_encode_options *opt,
                        const srsw_allocator *alloc, srsw_encoder **out);
/* A metadata item for the file (copied), at any time before
 * srsw_encoder_finish: items that follow the image data in the input (PNG
 * text after IDAT) can come after the rows. */
SRSW_API int srsw_encoder_add_metadata(srsw_encoder *enc, const srsw_metadata *meta);
/* The next `rows` rows, packed as in srsw_image, `stride` bytes apart (0:
 * packed); any number of rows at a time.  The pixels are copied: the
 * caller's buffer can be reused on return.  Samples above 2^bit_depth - 1
 * are an error (SRSW_EINVAL), as are more rows than the image has. */
SRSW_API int srsw_encoder_push_rows(srsw_encoder *enc, const void *pixels, size_t stride,
                           uint32_t rows);
/* After the last row: the file to write(user, data, size), in pieces in
 * order (a nonzero return stops it with SRSW_EIO: the caller discards what
 * it got).  SRSW_EINVAL when rows are missing.  stats may be NULL. */
SRSW_API int srsw_encoder_finish(srsw_encoder *enc, srsw_write_fn write, void *user,
                        srsw_encode_stats *stats);
SRSW_API void srsw_encoder_destroy(srsw_encoder *enc);

/* The same in one call, the rows pulled from read(user, y, rows, pixels,
 * stride): it fills rows y .. y + rows - 1 into the encoder's strip
 * (`stride` bytes apart, packed samples), called top to bottom with one tile
 * row (tile_size rows, fewer at the bottom) at a time; a nonzero return
 * stops the encode with SRSW_EIO and nothing is written. */
typedef int (*srsw_read_rows_fn)(void *user, uint32_t y, uint32_t rows, uint8_t *pixels,
                                 size_t stride);
SRSW_API int srsw_encode_rows(uint32_t width, uint32_t height, uint32_t channels,
                     uint32_t bit_depth, srsw_read_rows_fn read, void *read_user,
                     const srsw_encode_options *opt, const srsw_metadata *meta,
                     size_t meta_count, const srsw_allocator *alloc,
                     srsw_write_fn write, void *write_user, srsw_encode_stats *stats);

/* ---- decoder ---------------------------------------------------------- */
/* Every limit: 0 means no limit. */
typedef struct srsw_decode_options {
    uint64_t max_pixels;  /* width x height at most; default 1 << 28 (268 MP) */
    uint64_t max_memory;  /* bytes the decoder may have allocated at once,
                             everything counted (coded bytes kept, worker
                             buffers, srsw_decode's output); default 4 GiB;
                             an allocation past it fails with SRSW_ENOMEM */
    uint32_t max_tiles;   /* default 1 << 20 */
    uint32_t max_levels;  /* default 16 */
    int threads;          /* render threads, 0 = one per core (default);
                             with two or more the calling thread only waits
                             for them (and, in srsw_decoder_render_rows,
                             takes the rows of one tile row while they
                             render the next) */
    int cpu;              /* SRSW_CPU_AUTO (default) or SRSW_CPU_C */
    int reserved[8];      /* must be zero (as srsw_decode_options_default
                             sets them): fields to come */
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
    uint32_t filter_id;          /* SRSW_RULE_*: 1 open cubic B-spline, 2 Chaikin, 3 Faber */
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
    int32_t level_bound[SRSW_MAX_SEGMENTS + 1];
    uint32_t reserved[8];        /* zero; room for fields to come */
} srsw_info;

typedef struct srsw_decoder srsw_decoder;

SRSW_API int srsw_decoder_create(const srsw_decode_options *opt,
                        const srsw_allocator *alloc, srsw_decoder **out);
SRSW_API void srsw_decoder_destroy(srsw_decoder *dec);

/* Feed the next bytes of the file, in pieces of any size.  Returns 0 when the
 * bytes were taken (more may be needed), or a negative error.  Once an error
 * was returned, the decoder keeps what it had decoded before it. */
SRSW_API int srsw_decoder_feed(srsw_decoder *dec, const uint8_t *data, size_t size);

/* Keep only the coded segments of the tiles that the region (x, y, w, h)
 * (full-size coordinates) touches: the others are checked against their
 * CRC as they stream past and dropped, so that a decoder of a big file for
 * one region holds only that region's bytes.  Renders then see the tiles
 * outside as not received (the empty tile, mid-grey); progress and errors
 * are reported as without it.  w = h = 0 keeps every tile (the default).
 * Call it before the first tile data is fed (SRSW_EINVAL after). */
SRSW_API int srsw_decoder_keep_region(srsw_decoder *dec, uint32_t x, uint32_t y, uint32_t w,
                             uint32_t h);

/* Read tile data again instead of keeping it, for an input the caller can
 * read at any offset (a seekable file): the decoder still checks the tile
 * data as it is fed (every CRC, as without it) but keeps only its index (16
 * bytes per tile and segment), and a render reads the segments of the tiles
 * it needs through read_at(user, offset, buf, size), offset counted from the
 * first byte fed; read_at returns 0 when it filled buf, and is called from
 * the render threads, several at once.  A read that fails, or gives other
 * bytes than those fed, makes the render fail with SRSW_EIO.  With
 * srsw_decoder_keep_region too, the region's tiles are kept and only the
 * others read again.  NULL read_at: keep everything (the default).  Call it
 * before the first tile data is fed (SRSW_EINVAL after). */
typedef int (*srsw_read_at_fn)(void *user, uint64_t offset, uint8_t *buf, size_t size);
SRSW_API int srsw_decoder_set_tile_reader(srsw_decoder *dec, srsw_read_at_fn read_at, void *user);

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
 * Missing details count as zero.
 *
 * The decoder keeps the coded segments and reconstructs tiles when a render
 * needs them, on worker buffers that are reused from render to render: the
 * memory it needs is the compressed bytes plus a working set per thread
 * (4 bytes per sample of one tile for its coefficients, over which the
 * planes are reconstructed, and about 16 bytes per pixel of it for the
 * transform: some 30 MiB for a 1024 x 1024 RGB tile), and a reduced level
 * or a region decodes only the segments and tiles it needs.  Returns
 * SRSW_ECORRUPT when a segment that passed its CRC check turns out to be
 * undecodable: the image is then complete, with the tiles concerned
 * rendered from the segments before the damaged one
 * (srsw_decoder_error() says which). */
SRSW_API int srsw_decoder_render(srsw_decoder *dec, uint32_t level, uint32_t x,
                        uint32_t y, uint32_t w, uint32_t h, srsw_image *out);

/* Render in strips of rows: fn(user, y, rows, pixels, stride) is called
 * with the rendered rows y .. y + rows - 1 (relative to the region) in
 * order, top to bottom, at most max_rows at a time (0: as produced, one tile
 * row at a time); samples are packed as in srsw_image for the file's
 * channels and bit depth.  The pixels are valid during the call only.  The
 * image never has to be in memory: the decoder holds one tile row of it.
 * A nonzero return from fn stops the render with SRSW_EIO.  Same result,
 * and same SRSW_ECORRUPT rule, as srsw_decoder_render. */
typedef int (*srsw_rows_fn)(void *user, uint32_t y, uint32_t rows,
                            const uint8_t *pixels, size_t stride);
SRSW_API int srsw_decoder_render_rows(srsw_decoder *dec, uint32_t level, uint32_t x,
                             uint32_t y, uint32_t w, uint32_t h,
                             uint32_t max_rows, srsw_rows_fn fn, void *user);

/* Where the decoder's first error happened.  code is 0 while there is none. */
typedef struct srsw_error_info {
    int code;              /* SRSW_E* */
    char chunk[5];         /* type of the chunk concerned, "" if none */
    uint32_t chunk_index;  /* 0 = the first chunk after the signature */
    uint64_t offset;       /* file offset of that chunk (or of the byte
                              where the error was found, without chunk) */
    int32_t tile;          /* tile index, -1 if not about one tile */
    int32_t segment;       /* segment index, -1 if not about one segment */
    char message[160];     /* one line saying all of the above */
    uint32_t reserved[4];  /* zero */
} srsw_error_info;
SRSW_API int srsw_decoder_error(const srsw_decoder *dec, srsw_error_info *info);

/* Where a decoder's time went since it was created: seconds of its worker
 * threads in each stage, summed over the threads (with several threads the
 * sum can pass the wall time).  Feeding (CRC checks) and the caller's
 * callbacks are not in them. */
typedef struct srsw_decode_times {
    double entropy;    /* band decoding: the range decoder and its contexts */
    double transform;  /* dequantization, coordinate change, synthesis */
    double output;     /* planes to samples: colour, clamp, packing, residual */
    double reserved[5];   /* zero */
} srsw_decode_times;
SRSW_API int srsw_decoder_times(const srsw_decoder *dec, srsw_decode_times *times);

/* Metadata chunks received so far; pointers stay valid until destroy. */
SRSW_API size_t srsw_decoder_metadata_count(const srsw_decoder *dec);
SRSW_API int srsw_decoder_metadata(const srsw_decoder *dec, size_t index,
                          srsw_metadata *out);

/* One-shot decode of a whole buffer into a newly allocated packed image
 * (free img->pixels with srsw_free).  Built on the incremental decoder.
 * With `allow_truncated`, a buffer that ends early (SRSW_ETRUNCATED) or is
 * damaged after its header (SRSW_ECRC, SRSW_ECORRUPT) still gives the best
 * image of what came before the damage; whether an image was returned is
 * told by img->pixels != NULL alone (a buffer without a complete header
 * gives SRSW_ETRUNCATED and no image).  The output image counts towards
 * max_memory. */
SRSW_API int srsw_decode(const uint8_t *data, size_t size,
                const srsw_decode_options *opt, const srsw_allocator *alloc,
                int allow_truncated, srsw_image *img);

/* Chunk listing for tools: calls fn for every chunk header parsed in data
 * (type, offset, length, crc_ok).  Stops at the first error. */
typedef void (*srsw_chunk_fn)(void *user, const char type[4], uint64_t offset,
                              uint32_t length, int crc_ok);
SRSW_API int srsw_list_chunks(const uint8_t *data, size_t size, srsw_chunk_fn fn,
                     void *user);

/* ==== 1-D signals and curves (format version 2, HEAD kind 1 and 2) =====
 * N-channel integer sequences (audio, time series) and point sequences
 * (x, y[, z] on an integer grid) through the same reverse subdivision,
 * with any rule of the first paper, open or closed.  A file says what it
 * holds: srsw_file_kind().  The image decoder refuses signal files with
 * SRSW_EUNSUPPORTED; these functions refuse image files the same way. */
enum { SRSW_KIND_IMAGE = 0, SRSW_KIND_SIGNAL = 1, SRSW_KIND_CURVE = 2 };
/* Subdivision rules: open cubic B-spline (the image rule) or periodic cubic,
 * Chaikin, Faber (open or closed), Dyn-Levin-Gregory (closed only). */
enum { SRSW_RULE_CUBIC = 1, SRSW_RULE_CHAIKIN = 2, SRSW_RULE_FABER = 3, SRSW_RULE_DLG = 4 };
#define SRSW_SIGNAL_MAX_CHANNELS 64u
#define SRSW_SIGNAL_MIN_DEPTH 8u
#define SRSW_SIGNAL_MAX_DEPTH 32u
#define SRSW_SIGNAL_MAX_ERROR 0x3FFFFFFF   /* largest max_error, sample units */
#define SRSW_SIGNAL_MAX_PIECES 65536u      /* contours of a curve */
#define SRSW_SIGNAL_MIN_TILE 16u

/* channels x length samples, interleaved (sample i of channel c at
 * samples[i * channels + c]), each in [-2^(bit_depth-1), 2^(bit_depth-1) - 1].
 * Pieces are coded independently: a curve's contours (piece_start[k] is the
 * first point of contour k, piece_start[0] = 0, increasing; pieces = 0 or
 * piece_start = NULL: one contour); a signal is cut into tiles of
 * tile_length samples instead (pieces must be 0). */
typedef struct srsw_signal {
    uint32_t channels, length, bit_depth;
    int32_t *samples;
    uint32_t pieces;
    uint32_t *piece_start;
} srsw_signal;

typedef struct srsw_signal_options {
    int kind;              /* SRSW_KIND_SIGNAL (default) or SRSW_KIND_CURVE */
    int rule;              /* SRSW_RULE_*; default cubic */
    int closed;            /* 1: periodic rule, each piece is a closed curve */
    int quality;           /* 1..100 for lossy files (default 75) */
    int32_t max_error;     /* -1 lossy (default), 0 lossless, D: every sample within D */
    uint32_t levels;       /* 0: as many as the pieces allow (at most 16) */
    uint32_t tile_length;  /* signals: samples per tile, 0 = 65536 */
    int method;            /* bounded and lossless files: SRSW_METHOD_*, default auto */
    int coords;            /* SRSW_SIGNAL_COORDS_*, default auto */
    uint32_t reserved[2];  /* zero */
} srsw_signal_options;
/* The coordinates a pyramid's details are quantized in: the paper's
 * (||Q||_inf = 1) or orthonormal ones (L^T E with Q^T Q = L D L^T, spec
 * 17.4; data of at most 24 bits).  Auto: orthonormal for lossy files, for
 * bounded ones the smaller file of both. */
enum { SRSW_SIGNAL_COORDS_AUTO = 0, SRSW_SIGNAL_COORDS_PAPER = 1, SRSW_SIGNAL_COORDS_ORTHO = 2 };
/* How a bounded or lossless signal or curve is coded: auto (the smaller
 * file of both), the subdivision pyramid (decodable at every level: a
 * curve's control polygons), or per-block linear prediction (level 0
 * only).  Lossy files always use the pyramid. */
enum { SRSW_METHOD_AUTO = 0, SRSW_METHOD_SUBDIV = 1, SRSW_METHOD_PREDICT = 2 };

SRSW_API void srsw_signal_options_default(srsw_signal_options *opt);
/* Encode into a new buffer (free with srsw_free).  certified_bound (may be
 * NULL) gets the largest error of the full decode, measured with the
 * decoder's arithmetic, or -1 for a lossy file. */
SRSW_API int srsw_signal_encode(const srsw_signal *sig, const srsw_signal_options *opt,
                                const srsw_metadata *meta, size_t meta_count,
                                const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                                int32_t *certified_bound);

/* A curve within a distance: the file may hold fewer points.  Each contour
 * keeps the points Douglas-Peucker keeps at some tolerance t <= D, coded
 * with a coordinate bound the encoder picks; of the (t, bound) pairs tried
 * the smallest file is kept whose decode passes within max_distance = D
 * > 0 grid units (Euclidean over the channels; D may be below 1: then
 * only points within D of their chord go, and the bound is 0 or 1) of
 * every original point, each
 * measured against the decoded segment between the kept points around it
 * (so the distance to the decoded polyline is at most that).  opt->kind
 * must be SRSW_KIND_CURVE and opt->max_error -1: the encoder sets the
 * bound (the file's own max_error, the bound of its points).  kept (may
 * be NULL; curve->length bytes) gets 1 for each point the file holds, in
 * order; certified_distance (may be NULL) the largest distance measured.
 * The encoder is deterministic: the kept points encoded again with
 * srsw_signal_encode at the file's max_error and the same options give
 * the same coded points (the CLI does so to add a layout for them). */
SRSW_API int srsw_curve_encode_within(const srsw_signal *curve, const srsw_signal_options *opt,
                                      double max_distance, const srsw_metadata *meta, size_t meta_count,
                                      const srsw_allocator *alloc, uint8_t **out, size_t *out_size,
                                      uint8_t *kept, double *certified_distance);

/* SRSW_KIND_* of a file from its signature and HEAD, or a negative error
 * (SRSW_ETRUNCATED when the HEAD is not complete). */
SRSW_API int srsw_file_kind(const uint8_t *data, size_t size);

typedef struct srsw_signal_info {
    int kind, rule, closed, quality;    /* quality -1 when unknown */
    uint32_t channels, length, bit_depth, levels, tile_length, pieces;
    int32_t max_error;                  /* -1 lossy */
    uint32_t segments;                  /* per piece: levels + 1 (+1 residual) */
    uint32_t segments_complete;         /* segments every piece has */
    int complete;                       /* the end chunk was read and checked */
    int32_t level_bound[SRSW_MAX_SEGMENTS + 1]; /* as srsw_info's */
    uint32_t block_length;              /* predictive files: samples per block; else 0 */
    uint32_t coords;                    /* 1: details in orthonormal coordinates; 0 paper's */
    uint32_t reserved[2];
} srsw_signal_info;

/* Decode the signal (level 0) or its coarse version after `level` splits
 * (the coarse signal, or a curve's control polygon; pieces shrink alike and
 * out->piece_start says where).  A buffer that ends early or is damaged
 * after the HEAD still gives the best signal of what came before: the
 * return code says which (SRSW_ETRUNCATED, SRSW_ECRC, SRSW_ECORRUPT) and
 * out->samples != NULL tells that a signal was returned.  meta / meta_count
 * may be NULL; else they get the metadata items (free with
 * srsw_signal_free).  Limits: opt->max_pixels bounds channels x length,
 * max_memory everything allocated, max_tiles the pieces. */
SRSW_API int srsw_signal_decode(const uint8_t *data, size_t size, uint32_t level,
                                const srsw_decode_options *opt, const srsw_allocator *alloc,
                                srsw_signal *out, srsw_signal_info *info,
                                srsw_metadata **meta, size_t *meta_count);
/* Frees what srsw_signal_decode gave (any of the pointers may be NULL). */
SRSW_API void srsw_signal_free(const srsw_allocator *alloc, srsw_signal *sig,
                               srsw_metadata *meta, size_t meta_count);
/* ==== end of 1-D signals and curves ===================================== */

#ifdef __cplusplus
}
#endif
#endif /* SRSW_H */
