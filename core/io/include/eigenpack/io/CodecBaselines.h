// What other codecs do with the same view set: GPU texture compression (ASTC via astcenc, BC1 via
// libsquish) and per-view image coding (JPEG, WebP via OpenCV), for the comparison in
// `eigenpack report --compare` (docs/compression.md). Library eigenpack_core_io.
//
// Every codec gets each view's premultiplied RGB (composited over black) as 8-bit linear values
// round(255 v / peak) with alpha 255 (opaque), so it spends nothing on alpha; peak = max(1, the
// set's largest RGB value), so shaded highlights above 1 are scaled rather than clipped. The
// decoded RGB x peak / 255 is compared with the float render. Bytes are the codec's payload summed over all
// views (ASTC / BC1: blocks x 16 / 8 bytes; JPEG / WebP: the encoded file), no container.
#pragma once

#include "eigenpack/core/ImageSet.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

// One point of the quality-against-bytes comparison (a row of compare.csv).
struct ComparePoint {
    std::string method; // e.g. "astc", "bc1", "jpeg", "webp", "pack"
    std::string params; // e.g. "8x8 medium", "q92"
    uint64_t bytes = 0;
    double psnrDb = 0; // the set PSNR (Metrics.h setPsnr): RGB over all views, peak 1
    double ssim = 0;   // mean over views, Gaussian11 on luminance (Metrics.h)
    float peak = 0;    // codecs: the value 8-bit code 255 stood for (0 for packs)
    // Memory a player holds to show any view, GPU-resident + CPU-resident bytes
    // (docs/compression-video.md): a pack's runtime estimate (RuntimeEstimate gpuBytes + cpuBytes);
    // ASTC / BC1 their blocks as stored; JPEG / WebP / video / rgb8 one decoded RGBA8 texture
    // (W x H x 4) + the coded bytes kept in CPU memory. 0: not known.
    uint64_t playerBytes = 0;
    // Frames decoded to show one view, worst case: 1 for packs and per-view codecs, up to the
    // GOP for video (VideoBaselines.h).
    int accessFrames = 1;
};

// The 8-bit scale every codec gets: peak = max(1, the set's largest finite RGB value); a value v
// is coded as round(255 v / peak), clamped to [0, 255], and code b stands for b peak / 255.
float codecPeak(const ImageSet& set);
inline uint8_t codecByte(float v, float peak) {
    return uint8_t(std::clamp(std::lround(double(v) / double(peak) * 255.0), 0L, 255L));
}
inline float codecValue(uint8_t b, float peak) {
    return float(b) * peak / 255.0f;
}

struct CodecBaselineSettings {
    std::vector<int> astcBlocks{4, 6, 8, 12}; // square ASTC block sides (LDR, medium preset)
    bool bc1 = true;                          // libsquish kDxt1 | kColourClusterFit
    std::vector<int> jpegQualities{50, 75, 92, 97};
    std::vector<int> webpQualities{50, 75, 92, 97};
    bool raw8 = true; // also the uncompressed 8-bit input (method "rgb8"): the codecs' ceiling
    int threads = 0;  // parallelFor's: 0 = hardware concurrency
    // > 0: ASTC and BC1 code every view area-downscaled to codedWidth x codedHeight and the
    // decoded image is upscaled back (bilinear) before it is measured against the full-size
    // render: how a fixed-rate texture codec meets a byte budget (a smaller atlas). Params then
    // end in " at WxH". 0: the views' own size.
    int codedWidth = 0, codedHeight = 0;
};

// The largest coded size of the views' aspect whose ASTC (block x block) or BC1 (block 0) bytes
// over `views` views stay within `bytes`; {0, 0} when even 1 block per view is too many.
std::array<int, 2> codedSizeForBytes(int width, int height, int views, int block, uint64_t bytes);

// Runs every configured codec over every view. progress(label) is called before each codec.
// Throws Error when a codec fails (naming it and the view).
std::vector<ComparePoint> codecBaselines(const ImageSet& set, const CodecBaselineSettings& settings,
                                         const std::function<void(const std::string&)>& progress = {});

// zstd-compressed size of `bytes` at `level` (for comparing our rANS score coding with zstd).
uint64_t zstdCompressedSize(std::span<const std::byte> bytes, int level);

// Comparison points as CSV: header "method,params,bytes,psnr_db,ssim,player_bytes,access_frames",
// one line per point (readers of the older five columns: QualityChart's parseCompareCsv takes both).
std::string compareCsv(const std::vector<ComparePoint>& points);

} // namespace eigenpack
