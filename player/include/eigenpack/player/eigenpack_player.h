/* eigenpack_player.h -- the player's C API: what a game engine, a plugin or a WebAssembly module
 * calls to play a pack (docs/player.md).
 *
 * C89-compatible (no <stdint.h>, no // comments), usable from C and C++ (extern "C"). Nothing
 * throws across it: every function returns a status (or a value with a documented "no value"),
 * the library catches every C++ exception at this boundary, so a caller compiled with
 * -fno-exceptions -fno-rtti links it safely.
 *
 * Ownership: eigenpack_player_open_memory copies and parses what it needs; the caller's bytes may
 * be freed as soon as it returns. A handle owns its memory until eigenpack_player_close. Every
 * output buffer is the caller's; the library never keeps a pointer to one.
 *
 * Thread-safety: distinct handles are independent. One handle must not be used from two threads
 * at the same time (it keeps scratch buffers and a reconstruction thread pool); calls that only
 * read (info, view angles, decode scores) may overlap each other but not a blend or a
 * reconstruction. The last-error message is per thread.
 *
 * Units: angles in degrees (azimuth wraps at 360, elevation in [-90, 90]); sizes in bytes unless
 * named *_count; images are premultiplied, linear RGBA, row-major, top row first, width * height
 * * 4 values. */
#ifndef EIGENPACK_PLAYER_H
#define EIGENPACK_PLAYER_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The library's version (not the pack format's): major * 10000 + minor * 100 + patch. */
#define EIGENPACK_PLAYER_VERSION 100
unsigned long eigenpack_player_version(void);
/* "0.1.0" */
const char* eigenpack_player_version_string(void);

typedef enum eigenpack_status {
    EIGENPACK_OK = 0,
    EIGENPACK_ERROR_INVALID_ARGUMENT = 1, /* a null pointer, a view out of range, a wrong buffer size */
    EIGENPACK_ERROR_BAD_PACK = 2,         /* the bytes are not a valid pack (the message names the part) */
    EIGENPACK_ERROR_OUT_OF_MEMORY = 3,
    EIGENPACK_ERROR_UNSUPPORTED = 4, /* e.g. a pack the runtime layout cannot hold */
    EIGENPACK_ERROR_INTERNAL = 5
} eigenpack_status;

/* "ok", "invalid argument", ...; never NULL. */
const char* eigenpack_status_name(eigenpack_status status);

/* The message of the last call that failed in this thread, e.g. "golden.epk: section BASE:
 * checksum mismatch"; "" when none failed. Valid until the next failing call in this thread. */
const char* eigenpack_player_last_error(void);

typedef struct eigenpack_player eigenpack_player; /* opaque */

typedef enum eigenpack_channel_mode {
    EIGENPACK_CHANNELS_JOINT_RGBA = 0, /* one block per cell, four channels */
    EIGENPACK_CHANNELS_PER_CHANNEL = 1 /* four blocks per cell, one channel each */
} eigenpack_channel_mode;

typedef enum eigenpack_blend_mode {
    EIGENPACK_BLEND_NEAREST = 0, /* the closest stored view, weight 1 */
    EIGENPACK_BLEND_BILINEAR = 1 /* bilinear in azimuth x elevation on a view grid; on an octahedral
                                    grid the three views of the grid triangle, barycentric; for
                                    scattered sets the four nearest by inverse angular distance */
} eigenpack_blend_mode;

typedef struct eigenpack_open_options {
    int threads;       /* reconstruction threads; 0: one per hardware thread */
    int basis_float32; /* 0: runtime basis in fp16 (half the memory, <= 2/255 from the float
                          reference); 1: fp32 (exact) */
} eigenpack_open_options;

typedef struct eigenpack_pack_info {
    int format_version;  /* the file's pack format version (1, 2, 3) */
    int width, height;   /* image size, pixels */
    int cell_size;       /* pixels */
    int view_count;      /* stored views */
    int scores_per_view; /* floats one view's scores hold */
    int max_k;           /* largest number of components of a block */
    int scores_coded;    /* 1: scores entropy-coded (decoded per view); 0: float32 */
    eigenpack_channel_mode channel_mode;
    size_t file_bytes;      /* bytes of the pack given to open */
    size_t cpu_bytes;       /* memory the handle keeps for the pack (runtime basis,
                               block table, coded or float scores, decoder tables) */
    size_t bytes_per_frame; /* bytes one reconstruction reads: runtime basis + one
                               view's scores + block table */
} eigenpack_pack_info;

/* The views and weights a blend used (weights sum to 1; count 1..4). */
typedef struct eigenpack_blend {
    int count;
    int view[4];
    float weight[4];
} eigenpack_blend;

/* Parses and validates `size` bytes of a pack. source_name (may be NULL: "pack") names the pack
 * in error messages. options may be NULL (defaults: all zero). On success *out is a new handle;
 * on failure *out is NULL and the status says why. */
eigenpack_status eigenpack_player_open_memory(const void* bytes, size_t size, const char* source_name,
                                              const eigenpack_open_options* options, eigenpack_player** out);

/* Frees the handle; NULL is allowed. */
void eigenpack_player_close(eigenpack_player* player);

eigenpack_status eigenpack_player_get_info(const eigenpack_player* player, eigenpack_pack_info* out);

/* Direction of stored view `view` (0 <= view < view_count), degrees. */
eigenpack_status eigenpack_player_view_angles(const eigenpack_player* player, int view, float* azimuth_deg,
                                              float* elevation_deg);

/* Writes the scores_per_view scores of stored view `view` into scores (score_count must equal
 * scores_per_view). Coded packs decode the view's stream here. */
eigenpack_status eigenpack_player_decode_scores(const eigenpack_player* player, int view, float* scores,
                                                size_t score_count);

/* Scores for any direction: the blend of the surrounding stored views' scores (reconstruction is
 * affine in the scores, so reconstructing them equals blending the views' images). used may be
 * NULL. */
eigenpack_status eigenpack_player_blend_scores(eigenpack_player* player, float azimuth_deg,
                                               float elevation_deg, eigenpack_blend_mode mode, float* scores,
                                               size_t score_count, eigenpack_blend* used);

/* Reconstructs an image from one view's worth of scores (decoded or blended) on the CPU SIMD path.
 * rgba8: round(clamp(v, 0, 1) * 255) of the premultiplied linear values, out_bytes must be width *
 * height * 4. float: the unclamped values, out_count must be width * height * 4 floats. The first
 * call starts the handle's thread pool. */
eigenpack_status eigenpack_player_reconstruct_rgba8(eigenpack_player* player, const float* scores,
                                                    size_t score_count, unsigned char* out, size_t out_bytes);
eigenpack_status eigenpack_player_reconstruct_float(eigenpack_player* player, const float* scores,
                                                    size_t score_count, float* out, size_t out_count);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* EIGENPACK_PLAYER_H */
