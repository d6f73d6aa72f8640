// The bake: image set -> in-memory pack (PackModel), cell by cell, in parallel.
#pragma once

#include "eigenpack/core/Budget.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/player/PackModel.h"

#include <atomic>
#include <functional>
#include <vector>

namespace eigenpack {

struct BakeSettings {
    int cellSize = 10; // pixels
    ChannelMode channelMode = ChannelMode::JointRgba;
    StorageType storage = StorageType::Float16; // recorded for the writer; the model keeps floats
    BudgetSettings budget;
    // RGB only: the views' alpha is baked as 0 (it still decides which cells are Empty), so the
    // pack stores no alpha and reconstructs alpha 0. For opaque presentation (premultiplied RGB
    // over black) and for comparisons with codecs that store RGB only; per-channel alpha blocks
    // become Empty.
    bool dropAlpha = false;
    // Joint RGBA only, with dropAlpha false: alpha modelled apart (core/AlphaSplit.h, weight 0):
    // the components are the RGB-only bake's and each row's alpha values the least-squares fit of
    // the cell's alpha on that component's scores, so alpha costs no score. bakePack itself
    // refuses it (it is bakeProject's, studio/pipeline BakeProject.h, and AlphaSplit.h's).
    bool separateAlpha = false;
    int threads = 0; // 0: std::thread::hardware_concurrency()
};

// The three ways a bake treats alpha (the project's "bake.alpha": keep, drop, separate).
enum class AlphaMode { Keep, Drop, Separate };
inline AlphaMode alphaMode(const BakeSettings& s) {
    return s.dropAlpha ? AlphaMode::Drop : s.separateAlpha ? AlphaMode::Separate : AlphaMode::Keep;
}
inline void setAlphaMode(BakeSettings& s, AlphaMode mode) {
    s.dropAlpha = mode == AlphaMode::Drop;
    s.separateAlpha = mode == AlphaMode::Separate;
}

// report is called from worker threads, one call at a time (under a lock), with stage "pca"
// and blocks done / total. Setting *cancel makes bakePack throw Error("bake cancelled").
struct BakeProgress {
    std::function<void(const char* stage, int done, int total)> report;
    const std::atomic<bool>* cancel = nullptr;
};

// Fills every PackModel field. Per block:
//  - Empty: alpha < budget.transparentAlpha at every pixel of the cell in every view; stores
//    nothing and reconstructs to 0, so discardedEnergy = totalEnergy = sum of squared values
//    (energy about the implicit zero mean).
//  - Constant: scatter / (views * values) < budget.constantThreshold; mean only,
//    discardedEnergy = totalEnergy.
//  - Pca: mean, k = chooseK(...) orthonormal basis rows, their eigenvalues, discardedEnergy =
//    totalEnergy - sum of kept eigenvalues (clamped at 0).
// In every case the squared reconstruction error over all views is discardedEnergy.
// Pca blocks whose kept count is small beside the Gram matrix get only their leading
// eigenpairs (BlockPcaSolver::leading); others the full solver. Either way k is what the full
// spectrum gives (the leading path is checked against it in Bake_test).
// Memory per thread: the block (views x values floats), its centred double copy and the
// Gram matrix of the smaller side (n x n doubles); never a whole-image matrix. The result is
// bit-identical whatever the thread count. Throws Error on bad settings, mismatched image
// sizes or view counts, non-finite values (naming the view) and cancellation.
PackModel bakePack(const ImageSet& images, const BakeSettings& settings, const BakeProgress& progress = {});

// Re-bakes blocks `blocks` of `pack` (bakePack(images, settings)) with up to k[i] components each
// (FixedK k[i], fewer where the rank is lower), in parallel, and re-packs the scores: what the
// rate-distortion planner calls when it wants more components than were baked
// (rdPlanGrowing). Each block is the bake of its pixels with that k, so the result is the same
// bits as bakePack with FixedK k[i] gives for that block. Throws Error for a bad block index, a
// k < 1, sizes unlike the pack's or on cancel (progress stage "grow").
void regrowBlocks(const ImageSet& images, const BakeSettings& settings, PackModel& pack,
                  const std::vector<int>& blocks, const std::vector<int>& k,
                  const BakeProgress& progress = {});

// The same reading the views a band of rows at a time: rows(firstRow, rowCount, band) fills band
// (one image per view of viewSet, pack width x rowCount) with those rows of every view. Only the
// rows of the grown blocks are asked for, one row of cells at a time, so a caller can keep the
// views on disk (bakeProject does while it plans).
using RegrowRows = std::function<void(int firstRow, int rowCount, std::vector<ImageRGBA>& band)>;
void regrowBlocks(const RegrowRows& rows, const ViewSet& viewSet, const BakeSettings& settings,
                  PackModel& pack, const std::vector<int>& blocks, const std::vector<int>& k,
                  const BakeProgress& progress = {});

} // namespace eigenpack
