// A random, reproducible pack for benchmarks and backend tests (SyntheticPack.h).
#include "eigenpack/core/SyntheticPack.h"

#include "eigenpack/core/CellGrid.h"
#include "eigenpack/player/Error.h"

#include <cmath>
#include <random>
#include <string>

namespace eigenpack {

PackModel syntheticPackModel(int width, int height, int cellSize, int k, ChannelMode mode, int views,
                             uint64_t seed) {
    if (k < 0 || views < 1) throw Error("synthetic pack: need k >= 0 and at least one view");
    PackModel model;
    model.imageWidth = width;
    model.imageHeight = height;
    model.cellSize = cellSize;
    model.channelMode = mode;
    model.storage = StorageType::Float16;
    for (int v = 0; v < views; ++v)
        model.viewAzEl.push_back({float(v) * 3.6f, 0.0f});
    model.blocks = blockLayout(makeCellGrid(width, height, cellSize), mode);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    uint32_t offset = 0;
    for (BlockModel& block : model.blocks) {
        const int n = block.valueCount();
        const int kept = std::min(k, n);
        block.kind = kept > 0 ? BlockKind::Pca : BlockKind::Constant;
        block.k = kept;
        block.mean.resize(size_t(n));
        for (float& m : block.mean)
            m = 0.5f + 0.25f * unit(rng);
        // Random rows, Gram-Schmidt orthonormalised (in double), so scores of size ~0.3 keep
        // values in a plausible range.
        std::vector<double> rows(size_t(kept) * size_t(n));
        for (double& r : rows)
            r = unit(rng);
        for (int j = 0; j < kept; ++j) {
            double* row = rows.data() + size_t(j) * size_t(n);
            for (int i = 0; i < j; ++i) {
                const double* prev = rows.data() + size_t(i) * size_t(n);
                double dot = 0;
                for (int v = 0; v < n; ++v)
                    dot += row[v] * prev[v];
                for (int v = 0; v < n; ++v)
                    row[v] -= dot * prev[v];
            }
            double norm = 0;
            for (int v = 0; v < n; ++v)
                norm += row[v] * row[v];
            norm = std::sqrt(norm);
            for (int v = 0; v < n; ++v)
                row[v] /= norm;
        }
        block.basis.assign(rows.begin(), rows.end());
        block.eigenvalues.assign(size_t(kept), 1.0);
        model.scoreOffset.push_back(offset);
        offset += uint32_t(kept);
    }
    model.scoresPerView = offset;
    model.scores.resize(size_t(views) * offset);
    for (float& s : model.scores)
        s = 0.3f * unit(rng);
    return model;
}

} // namespace eigenpack
