// What a runtime player holds of a pack: the basis (means included) in the runtime layout, ready
// to upload or to stream on the CPU, and the scores still entropy-coded as in the file (float32
// packs keep their float scores). A view's scores are decoded on demand, when the view changes.
// Built from the file's bytes alone; the bytes are not kept.
#pragma once

#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackModel.h"
#include "eigenpack/player/RuntimePack.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/ViewBlend.h"

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

class PlayerPack {
  public:
    // Parses and validates the whole pack (PackReader's checks). basisStorage: the runtime basis
    // type (fp16 halves the memory; fp32 is exact). Throws Error(sourceName, ...).
    static PlayerPack fromBytes(std::span<const std::byte> bytes, const std::string& sourceName = "pack",
                                StorageType basisStorage = StorageType::Float16);
    static PlayerPack fromFile(const std::filesystem::path& path,
                               StorageType basisStorage = StorageType::Float16);

    PlayerPack(PlayerPack&&) noexcept;
    PlayerPack& operator=(PlayerPack&&) noexcept;
    ~PlayerPack();

    // The runtime layout; its `scores` are empty (decodeScores fills a view's worth).
    const RuntimePack& runtime() const { return mRuntime; }
    int viewCount() const { return int(mViewAzEl.size()); }
    uint32_t scoresPerView() const { return mRuntime.scoresPerView; }
    const std::vector<std::array<float, 2>>& viewAzEl() const { return mViewAzEl; }
    // The stored views' grid, when they form one (bilinear blending); nullopt for scattered sets.
    const std::optional<ViewGrid>& grid() const { return mGrid; }
    bool scoresCoded() const { return mCoded != nullptr; }
    float scoreStep() const;

    // Writes scoresPerView() scores of a stored view. Throws Error for a view out of range or a
    // wrong buffer size.
    void decodeScores(int view, std::span<float> out) const;
    // The stored views a direction blends (weights sum to 1).
    SurroundingViews surrounding(float azimuthDeg, float elevationDeg, BlendMode mode) const;
    // sum_i weight_i * scores(view_i): one view's worth, reconstruction being affine in the scores.
    // The last kCachedViews decoded views are kept, so orbiting between the same stored views
    // decodes nothing. Not thread-safe (one player thread per PlayerPack).
    void blendScores(const SurroundingViews& around, std::span<float> out) const;
    static constexpr int kCachedViews = 4; // a grid cell's corners

    // Frees the runtime basis (means included) once a GPU player has uploaded it: the CPU then
    // keeps only the block table, the coded scores and the view list. runtime() keeps its block
    // table and sizes; CPU reconstruction is no longer possible.
    void releaseBasis();
    bool basisReleased() const { return mBasisReleased; }

    // The GPU basis format that keeps this pack's quality (chooseGpuBasisFormat, GpuLayout.h).
    GpuBasisFormat recommendedGpuFormat() const { return mRecommendedFormat; }

    size_t fileBytes() const { return mFileBytes; }
    // CPU memory this object keeps (runtime basis, block table, coded or float scores, decoder
    // tables, view list), bytes.
    size_t cpuBytes() const;
    const std::string& sourceName() const { return mSource; }

  private:
    PlayerPack() = default;

    std::string mSource;
    size_t mFileBytes = 0;
    RuntimePack mRuntime;
    std::vector<std::array<float, 2>> mViewAzEl;
    std::optional<ViewGrid> mGrid;
    std::vector<float> mFloatScores;        // float32 packs only
    std::unique_ptr<CodedScores> mCoded;    // coded packs only
    std::unique_ptr<ScoreDecoder> mDecoder; // refers to *mCoded
    // blendScores' decoded views: view index (-1 free) and last use; their integer levels in
    // mCacheLevels (coded packs whose levels fit 16 bits: half the bytes, exact), else their
    // scores in mCacheScores; kCachedViews * scoresPerView each.
    mutable std::array<int, kCachedViews> mCacheView{};
    mutable std::array<uint64_t, kCachedViews> mCacheUse{};
    mutable std::vector<float> mCacheScores;
    mutable std::vector<int16_t> mCacheLevels;
    mutable uint64_t mCacheClock = 0;
    int cacheSlot(int view) const; // the view's slot, decoding it first when it is not cached
    bool mBasisReleased = false;
    GpuBasisFormat mRecommendedFormat = GpuBasisFormat::Float16;
};

} // namespace eigenpack
