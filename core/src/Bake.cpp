#include "eigenpack/core/Bake.h"

#include "BakeDetail.h"
#include "eigenpack/core/CellGrid.h"
#include "eigenpack/player/Error.h"

#include <string>

namespace eigenpack {

namespace {

void validateImages(const ImageSet& set) {
    if (set.images.empty()) throw Error("bake: the image set has no images");
    if (set.viewSet.size() != set.size()) {
        std::string m = "bake: the view set has ";
        m.append(std::to_string(set.viewSet.size())).append(" views but there are ");
        m.append(std::to_string(set.size())).append(" images");
        throw Error(m);
    }
    const int w = set.images.front().width, h = set.images.front().height;
    for (int v = 0; v < set.size(); ++v)
        detail::validateViewImage("bake: ", set.viewSet, v, set.images[size_t(v)], w, h, 0, false);
}

} // namespace

PackModel bakePack(const ImageSet& set, const BakeSettings& s, const BakeProgress& progress) {
    validateBudget(s.budget);
    if (s.threads < 0)
        throw Error("bake: thread count must not be negative, got " + std::to_string(s.threads));
    validateImages(set);
    const CellGrid grid = makeCellGrid(set.width(), set.height(), s.cellSize);

    PackModel pack = detail::packSkeleton(set.viewSet, grid, s);
    const int blockCount = int(pack.blocks.size());
    std::vector<std::vector<float>> blockScores(static_cast<size_t>(blockCount));
    detail::BlockCounter counter{0, blockCount};
    detail::bakeBlockRange(set, 0, s, pack, 0, blockCount, blockScores, detail::bakeThreads(s), progress,
                           counter);
    detail::assembleScores(pack, blockScores);
    return pack;
}

} // namespace eigenpack
