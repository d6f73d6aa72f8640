#include "eigenpack/core/Estimate.h"

#include "eigenpack/core/CellGrid.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/player/PackFormat.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace eigenpack {

std::vector<SectionBytes> estimateSectionBytes(const PackModel& model) {
    // Mirrors the writer's layout (PackWriter.cpp): fixed sections in kPackSections order, each at
    // the next 64-byte boundary. Estimate_test checks it against bytesBySection(serializePack()).
    const uint64_t elementSize = model.storage == StorageType::Float16 ? 2 : 4;
    uint64_t means = 0, bases = 0, eigenvalues = 0;
    for (const BlockModel& b : model.blocks) {
        means += b.mean.size();
        bases += b.basis.size();
        eigenvalues += b.eigenvalues.size();
    }
    const bool compact = packUsesCompactBlocks(model);
    const uint64_t sizes[] = {
        uint64_t(model.viewAzEl.size()) * 8,
        uint64_t(model.blocks.size()) * (compact ? kPackCompactRecordSize : kPackBlockRecordSize),
        means * elementSize,
        bases * elementSize,
        uint64_t(model.scores.size()) * 4,
        uint64_t(model.blocks.size()) * kPackEigenPairSize + eigenvalues * kPackEigenValueSize};
    // The optional VSET (octahedral view sets) comes last.
    const size_t sections = kPackSections.size() + (model.viewLayout != ViewLayout::AzimuthElevation ? 1 : 0);
    std::vector<SectionBytes> out;
    out.push_back({"header", kPackHeaderSize});
    out.push_back({"section table", uint64_t(sections) * kPackSectionEntrySize});
    uint64_t end = kPackHeaderSize + sections * kPackSectionEntrySize;
    uint64_t used = end;
    for (size_t i = 0; i < sections; ++i) {
        const uint32_t id = i == kPackSections.size() ? kSectionViewSet
                            : i == 1 && compact       ? kSectionCompactBlock
                                                      : kPackSections[i];
        const uint64_t size = i == kPackSections.size() ? kPackViewSetSize : sizes[i];
        out.push_back({packFourCcName(id), size});
        end = packAlignUp(end) + size;
        used += size;
    }
    out.push_back({"padding", packAlignUp(end) - used});
    return out;
}

double predictedMse(const PackModel& model) {
    const double samples = double(model.viewCount()) * model.imageWidth * model.imageHeight * 4.0;
    if (samples <= 0) return 0;
    double discarded = 0;
    for (const BlockModel& b : model.blocks)
        discarded += b.discardedEnergy;
    return discarded / samples;
}

double psnrFromMse(double mse, double peak) {
    if (mse <= 0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(peak * peak / mse);
}

PackEstimate estimatePack(const PackModel& model) {
    PackEstimate e;
    e.packBytes = packFileSize(model);
    e.sections = estimateSectionBytes(model);
    e.predictedMse = predictedMse(model);
    e.predictedPsnr = psnrFromMse(e.predictedMse);
    e.k = packKStats(model);
    return e;
}

std::vector<BudgetSettings> qualitySweep(const PackModel& full, const BudgetSettings& base) {
    std::vector<BudgetSettings> out;
    if (base.mode == BudgetMode::FixedK) {
        int maxK = 0;
        for (const BlockModel& b : full.blocks)
            maxK = std::max(maxK, b.k);
        for (int k = 1; k <= std::max(1, maxK); ++k) {
            BudgetSettings b = base;
            b.fixedK = k;
            out.push_back(b);
        }
    } else {
        // Denser towards 1, where the bytes grow fastest per dB.
        constexpr double kTargets[] = {0.5,  0.7,   0.8,   0.9,   0.95,   0.97,   0.98,
                                       0.99, 0.995, 0.998, 0.999, 0.9995, 0.9999, 1.0};
        for (double t : kTargets) {
            BudgetSettings b = base;
            b.explainedVariance = t;
            out.push_back(b);
        }
    }
    return out;
}

std::vector<QualityPoint> qualityCurve(const PackModel& full, const BudgetSettings& base) {
    std::vector<QualityPoint> out;
    for (const BudgetSettings& b : qualitySweep(full, base)) {
        const PackModel m = rebudget(full, b);
        out.push_back({b, packFileSize(m), psnrFromMse(predictedMse(m))});
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const QualityPoint& a, const QualityPoint& b) { return a.packBytes < b.packBytes; });
    return out;
}

double pcaCost(const BakeWorkload& w) {
    if (w.views <= 0 || w.imageWidth <= 0 || w.imageHeight <= 0 || w.cellSize <= 0) return 0;
    const CellGrid grid{w.imageWidth, w.imageHeight, w.cellSize};
    const int channelBlocks = w.channelMode == ChannelMode::JointRgba ? 1 : 4;
    const int channels = w.channelMode == ChannelMode::JointRgba ? 4 : 1;
    double cost = 0;
    for (int cell = 0; cell < grid.cellCount(); ++cell) {
        const CellRect r = grid.cellRect(cell);
        const double values = double(r.width) * r.height * channels;
        cost += channelBlocks * double(w.views) * values * std::min(double(w.views), values);
    }
    return cost;
}

BakeTiming extrapolateBakeTime(const BakeTiming& measured, const BakeWorkload& from, const BakeWorkload& to) {
    const double raysFrom = double(from.views) * from.imageWidth * from.imageHeight;
    const double raysTo = double(to.views) * to.imageWidth * to.imageHeight;
    const double costFrom = pcaCost(from);
    if (raysFrom <= 0 || costFrom <= 0) return {};
    return {measured.renderSeconds * raysTo / raysFrom, measured.pcaSeconds * pcaCost(to) / costFrom};
}

} // namespace eigenpack
