// The streaming bake: the same pack as bakePack, built from bands of rows that a callback
// produces (e.g. renders) on demand, so a view set never has to be held whole. The next band is
// produced on a second thread while the blocks of the current one are baked (render and PCA
// overlap), and at most two bands are held at any time.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/Image.h"
#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <functional>
#include <vector>

namespace eigenpack {

// Fills `views` with rows [firstRow, firstRow + rowCount) of every view of the set: on return
// views.size() must be the view count and views[v] a width x rowCount image of view v (rows
// as in the whole image, top first). `views` arrives with that many empty images; the callback
// may assign or fill them. Called from the producer thread, one band at a time, in row order.
// It may throw; the error is passed on unchanged.
using BandSource = std::function<void(int firstRow, int rowCount, std::vector<ImageRGBA>& views)>;

// Called on the baking thread once the blocks of a band are baked: the band (rows [firstRow,
// firstRow + band height) of every view), blocks [begin, end) of `pack` (baked: kind, k, mean,
// basis, energies) and their scores (blockScores[b], views x k, view-major). It may change those
// blocks' values but not their k. Separate alpha fits alpha here (AlphaSplit.h, bakeProject).
using BandBaked = std::function<void(const ImageSet& band, int firstRow, PackModel& pack, int begin, int end,
                                     const std::vector<std::vector<float>>& blockScores)>;

struct StreamingBakeSettings {
    int bandCellRows =
        1; // rows of cells per band: a band is bandCellRows * cellSize pixel rows (the last one clipped)
    BandBaked bandBaked = nullptr; // optional
};

struct StreamingBakeStats {
    int bands = 0;
    int bandRows = 0;          // pixel rows per band (the last band may be shorter)
    double produceSeconds = 0; // time inside the callback, summed over bands (producer thread)
    double bakeSeconds = 0;    // time baking blocks, summed over bands (consumer thread)
    double waitSeconds = 0;    // time the consumer waited for a band it needed
    double wallSeconds = 0;    // the whole call
    // produceSeconds + bakeSeconds - wallSeconds, at least 0: time both stages ran at once.
    double overlapSeconds = 0;
    // Largest sum of the pixel bytes of the bands held at once (the band being baked and the one
    // being produced; at most two): 2 * views * width * bandRows * 16 bytes for equal bands.
    size_t peakBandBytes = 0;
};

// Bakes the pack of `viewSet` rendered at width x height from bands supplied by `source`. The
// result is bit-identical to bakePack on the whole image set the bands are cut from (blocks,
// kinds, bases, eigenvalues, energies, score offsets and scores; any thread count), because each
// block runs the same code on the same pixels. progress.report gets stage "pca" with blocks done
// / total across all bands; progress.cancel is checked between blocks and before every band.
// Throws Error on bad settings (as bakePack, plus bandCellRows < 1), an empty view set, a band
// of the wrong view count or size, non-finite values (naming the view, its angles and the pixel
// in whole-image coordinates) and cancellation ("bake cancelled").
PackModel bakePackStreamed(const ViewSet& viewSet, int width, int height, const BandSource& source,
                           const BakeSettings& settings, const StreamingBakeSettings& stream = {},
                           const BakeProgress& progress = {}, StreamingBakeStats* stats = nullptr);

} // namespace eigenpack
