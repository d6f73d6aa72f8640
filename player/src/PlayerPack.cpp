#include "eigenpack/player/PlayerPack.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>

namespace eigenpack {

PlayerPack::PlayerPack(PlayerPack&&) noexcept = default;
PlayerPack& PlayerPack::operator=(PlayerPack&&) noexcept = default;
PlayerPack::~PlayerPack() = default;

PlayerPack PlayerPack::fromBytes(std::span<const std::byte> bytes, const std::string& sourceName,
                                 StorageType basisStorage) {
    PackModel model = parsePack(bytes, sourceName);
    PlayerPack p;
    p.mSource = sourceName;
    p.mFileBytes = bytes.size();
    p.mRuntime = buildRuntimePack(model, basisStorage);
    std::vector<float>().swap(p.mRuntime.scores);
    p.mViewAzEl = model.viewAzEl;
    p.mGrid = detectViewGrid(p.mViewAzEl);
    p.mRecommendedFormat = chooseGpuBasisFormat(model);
    const PackLayout layout = readPackLayout(bytes, sourceName);
    if (const PackSectionEntry* q = layout.find(kSectionQuantizedScore)) {
        // parsePack has checked the section; keep it coded.
        p.mCoded = std::make_unique<CodedScores>(
            parseCodedScores(bytes.subspan(size_t(q->offset), size_t(q->size)), layout.header.viewCount,
                             layout.header.scoresPerView, sourceName));
        p.mDecoder = std::make_unique<ScoreDecoder>(*p.mCoded, sourceName);
    } else {
        p.mFloatScores = std::move(model.scores);
        p.mFloatScores.shrink_to_fit();
    }
    p.mCacheView.fill(-1);
    p.mCacheScores.resize(size_t(kCachedViews) * p.mRuntime.scoresPerView);
    return p;
}

PlayerPack PlayerPack::fromFile(const std::filesystem::path& path, StorageType basisStorage) {
    return fromBytes(readPackBytes(path), path.string(), basisStorage);
}

float PlayerPack::scoreStep() const {
    return mCoded ? mCoded->step : 0.0f;
}

void PlayerPack::decodeScores(int view, std::span<float> out) const {
    if (view < 0 || view >= viewCount())
        throw Error(std::filesystem::path(mSource),
                    cat("view ", view, " out of range (", viewCount(), " views)"));
    if (out.size() != mRuntime.scoresPerView)
        throw Error(std::filesystem::path(mSource),
                    cat("score buffer holds ", out.size(), " scores, not ", mRuntime.scoresPerView));
    if (mDecoder) {
        mDecoder->decodeView(uint32_t(view), out);
        return;
    }
    const float* s = mFloatScores.data() + size_t(view) * mRuntime.scoresPerView;
    std::copy(s, s + mRuntime.scoresPerView, out.begin());
}

SurroundingViews PlayerPack::surrounding(float azimuthDeg, float elevationDeg, BlendMode mode) const {
    if (mode == BlendMode::Nearest) return nearestView(mViewAzEl, azimuthDeg, elevationDeg);
    if (mGrid) return surroundingOnGrid(*mGrid, azimuthDeg, elevationDeg);
    return surroundingScattered(mViewAzEl, azimuthDeg, elevationDeg);
}

const float* PlayerPack::cachedScores(int view) const {
    int slot = 0;
    for (int i = 0; i < kCachedViews; ++i) {
        if (mCacheView[size_t(i)] == view) {
            mCacheUse[size_t(i)] = ++mCacheClock;
            return mCacheScores.data() + size_t(i) * mRuntime.scoresPerView;
        }
        if (mCacheUse[size_t(i)] < mCacheUse[size_t(slot)]) slot = i;
    }
    float* s = mCacheScores.data() + size_t(slot) * mRuntime.scoresPerView;
    mCacheView[size_t(slot)] = -1; // stays free if decoding throws
    decodeScores(view, std::span<float>(s, mRuntime.scoresPerView));
    mCacheView[size_t(slot)] = view;
    mCacheUse[size_t(slot)] = ++mCacheClock;
    return s;
}

void PlayerPack::blendScores(const SurroundingViews& around, std::span<float> out) const {
    if (around.count < 1 || around.count > 4)
        throw Error(std::filesystem::path(mSource), "blend: no surrounding views");
    if (out.size() != mRuntime.scoresPerView)
        throw Error(std::filesystem::path(mSource),
                    cat("score buffer holds ", out.size(), " scores, not ", mRuntime.scoresPerView));
    std::fill(out.begin(), out.end(), 0.0f);
    for (int i = 0; i < around.count; ++i) {
        const float* scores = cachedScores(around.index[size_t(i)]);
        const float w = around.weight[size_t(i)];
        for (size_t j = 0; j < out.size(); ++j)
            out[j] += w * scores[j];
    }
}

void PlayerPack::releaseBasis() {
    // swap, not `= {}`: assigning an empty list keeps the capacity.
    std::vector<uint16_t>().swap(mRuntime.basis16);
    std::vector<float>().swap(mRuntime.basis32);
    mBasisReleased = true;
}

size_t PlayerPack::cpuBytes() const {
    size_t n = mRuntime.basisBytes() + mRuntime.blocks.size() * sizeof(RuntimeBlock) +
               mViewAzEl.size() * sizeof(mViewAzEl[0]) + mFloatScores.size() * sizeof(float) +
               mCacheScores.size() * sizeof(float);
    if (mCoded) {
        n += mCoded->streams.size() + mCoded->viewOffset.size() * sizeof(uint64_t) +
             mCoded->slotClass.size() + mCoded->slotFirst.size();
        for (const auto& f : mCoded->classFreq)
            n += f.size() * sizeof(uint16_t);
        if (mDecoder) n += mDecoder->tableBytes();
    }
    return n;
}

} // namespace eigenpack
