// Internals shared by bakePack (Bake.cpp) and bakePackStreamed (StreamingBake.cpp), so both
// run the same per-block code and produce the same bits. Not a public header.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/CellGrid.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/player/PackModel.h"

#include <string>
#include <vector>

namespace eigenpack::detail {

// "view 7 (azimuth 210, elevation -80)"; the angles only when v is inside the view set.
std::string describeView(const ViewSet& viewSet, int v);

// Throws Error unless `image` is width x rows, holds width * rows * 4 floats and only finite
// values. `context` starts the message ("bake: "), `firstRow` is the image's first row in the
// whole view, so a bad pixel is named in whole-image coordinates; `band`: the image is a band of
// rows (the size is compared with the band's, not with view 0's).
void validateViewImage(const std::string& context, const ViewSet& viewSet, int v, const ImageRGBA& image,
                       int width, int rows, int firstRow, bool band);

// Everything of the pack but the per-block results: sizes, settings, views, block layout.
PackModel packSkeleton(const ViewSet& viewSet, const CellGrid& grid, const BakeSettings& settings);

// The streaming bakes' (StreamingBake.cpp, core/cuda CudaBake.cpp) shared checks and band
// layout: throws Error on bad settings (validateBudget, threads < 0, bandCellRows < 1), an empty
// view set or a missing source; bands are bandCellRows rows of cells (the last one clipped).
struct StreamingBands {
    CellGrid grid;
    int bandRows = 0;
    int bandCount = 0;
};
StreamingBands streamingBands(const ViewSet& viewSet, int width, int height, const BakeSettings& settings,
                              int bandCellRows, bool haveSource);

// The end of a band's blocks, from its first block `begin`: the layout is cell-major, cells
// row-major, so the blocks above pixel row `bandEndRow` are contiguous.
int bandBlockEnd(const PackModel& pack, int begin, int bandEndRow);

// The shared progress of one bake: blocks done of total, reported as stage "pca".
struct BlockCounter {
    int done = 0;
    int total = 0;
};

// Bakes pack.blocks[begin, end) on `threads` threads (clamped to the range) from `source`,
// whose images hold the view rows from `sourceFirstRow` on (0 for whole images); the blocks
// must lie inside those rows. blockScores[b] receives block b's scores (views x k). Each block
// is a pure function of its pixels, so the result is the same bits whichever source holds
// them and whichever thread runs it. Rethrows the lowest failing block's error; throws
// Error("bake cancelled") when progress.cancel is set.
void bakeBlockRange(const ImageSet& source, int sourceFirstRow, const BakeSettings& settings, PackModel& pack,
                    int begin, int end, std::vector<std::vector<float>>& blockScores, int threads,
                    const BakeProgress& progress, BlockCounter& counter);

// One block's bake from its values gathered over all views (`buffer`: views x values in
// gatherBlock's layout; its alpha values are zeroed here when the settings drop alpha) and
// whether the block is transparent in every view (all alpha below budget.transparentAlpha, over
// the pixel's alpha whichever channels the block holds; false for a dropped alpha block). Fills
// `block` (kind, k, mean, basis, eigenvalues, energies) and returns its scores, views x k.
// bakeBlockRange runs it after gathering; the GPU bake runs it for blocks it does not solve.
std::vector<float> bakeGatheredBlock(std::vector<float>& buffer, int views, bool transparent,
                                     const BakeSettings& settings, BlockModel& block);

// One block gathered from `source` (whose images hold the view rows from sourceFirstRow on)
// and baked (bakeGatheredBlock); `buffer` is scratch. What bakeBlockRange and regrowBlocks run.
std::vector<float> bakeBlock(const ImageSet& source, int sourceFirstRow, const BakeSettings& settings,
                             BlockModel& block, std::vector<float>& buffer);

// Fills pack.scoreOffset, scoresPerView and scores (view-major) from the per-block scores.
void assembleScores(PackModel& pack, const std::vector<std::vector<float>>& blockScores);

// Throws Error when settings.separateAlpha is set: the bakes of this file bake RGB-only or joint
// RGBA blocks; separate alpha is the RGB-only bake plus AlphaSplit.h's fit (bakeProject).
void rejectSeparateAlpha(const BakeSettings& settings);

// settings.threads resolved: 0 -> hardware concurrency, at least 1.
int bakeThreads(const BakeSettings& settings);

} // namespace eigenpack::detail
