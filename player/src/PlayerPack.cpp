#include "eigenpack/player/PlayerPack.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cmath>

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
    // Coded scores are integer levels times the step: cached as int16 when every level fits
    // (parsePack has decoded them all; real packs stay far below 2^15).
    bool levels16 = p.mCoded != nullptr;
    if (levels16) {
        const double step = p.mCoded->step;
        for (float v : model.scores)
            if (std::abs(double(v) / step) > 32767.0) {
                levels16 = false;
                break;
            }
    }
    const size_t cached = size_t(kCachedViews) * p.mRuntime.scoresPerView;
    if (levels16)
        p.mCacheLevels.resize(cached);
    else
        p.mCacheScores.resize(cached);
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

int PlayerPack::cacheSlot(int view) const {
    int slot = 0;
    for (int i = 0; i < kCachedViews; ++i) {
        if (mCacheView[size_t(i)] == view) {
            mCacheUse[size_t(i)] = ++mCacheClock;
            return i;
        }
        if (mCacheUse[size_t(i)] < mCacheUse[size_t(slot)]) slot = i;
    }
    const size_t n = mRuntime.scoresPerView, at = size_t(slot) * n;
    mCacheView[size_t(slot)] = -1; // stays free if decoding throws
    if (!mCacheLevels.empty()) {
        if (view < 0 || view >= viewCount())
            throw Error(std::filesystem::path(mSource),
                        cat("view ", view, " out of range (", viewCount(), " views)"));
        mDecoder->decodeViewLevels(uint32_t(view), std::span<int16_t>(mCacheLevels.data() + at, n));
    } else {
        decodeScores(view, std::span<float>(mCacheScores.data() + at, n));
    }
    mCacheView[size_t(slot)] = view;
    mCacheUse[size_t(slot)] = ++mCacheClock;
    return slot;
}

void PlayerPack::blendScores(const SurroundingViews& around, std::span<float> out) const {
    if (around.count < 1 || around.count > 4)
        throw Error(std::filesystem::path(mSource), "blend: no surrounding views");
    if (out.size() != mRuntime.scoresPerView)
        throw Error(std::filesystem::path(mSource),
                    cat("score buffer holds ", out.size(), " scores, not ", mRuntime.scoresPerView));
    std::fill(out.begin(), out.end(), 0.0f);
    const size_t n = out.size();
    for (int i = 0; i < around.count; ++i) {
        const size_t at = size_t(cacheSlot(around.index[size_t(i)])) * n;
        const float w = around.weight[size_t(i)];
        if (!mCacheLevels.empty()) {
            // (w * step) * q: for w = 1 exactly decodeScores' float(q * step), both being one
            // rounding of the same product.
            const float ws = w * mCoded->step;
            const int16_t* q = mCacheLevels.data() + at;
            for (size_t j = 0; j < n; ++j)
                out[j] += ws * float(q[j]);
        } else {
            const float* scores = mCacheScores.data() + at;
            for (size_t j = 0; j < n; ++j)
                out[j] += w * scores[j];
        }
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
               mCacheScores.size() * sizeof(float) + mCacheLevels.size() * sizeof(int16_t);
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
