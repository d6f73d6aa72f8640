#include "BakeDetail.h"

#include "eigenpack/core/CellPca.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace eigenpack::detail {

namespace {

bool isTransparent(const ImageSet& set, const BlockModel& b, float transparentAlpha) { // b in source rows
    for (const ImageRGBA& img : set.images)
        for (int y = 0; y < b.height; ++y) {
            const float* row = img.pixel(b.x, b.y + y);
            for (int x = 0; x < b.width; ++x)
                if (!(row[x * 4 + 3] < transparentAlpha)) return false;
        }
    return true;
}

// The components chooseK needs. The full eigensolver spends most of its time on eigenvectors
// nobody keeps, so where the kept block is small beside the Gram matrix only the leading
// pairs are computed: FixedK directly; ExplainedVariance by doubling the count until the
// leading eigenvalues reach the target (their partial sums are exact to the Ritz tolerance,
// so chooseK picks the k the full spectrum would) or maxK is reached.
BlockPca leadingComponents(const BlockPcaSolver& solver, const BudgetSettings& budget) {
    if (budget.mode == BudgetMode::FixedK)
        return solver.leadingPays(budget.fixedK) ? solver.leading(budget.fixedK) : solver.full(budget.fixedK);
    for (int tryK = std::min(8, budget.maxK);; tryK = std::min(2 * tryK, budget.maxK)) {
        if (!solver.leadingPays(tryK)) return solver.full(budget.maxK);
        BlockPca pca = solver.leading(tryK);
        if (pca.eigenvalues.size() > size_t(pca.basis.rows())) // leading() fell back to the full solver
            return chooseK(pca.eigenvalues, pca.totalEnergy, budget) <= pca.basis.rows()
                       ? pca
                       : solver.full(budget.maxK);
        double sum = 0;
        for (double e : pca.eigenvalues)
            sum += e;
        const bool wholeRank = int(pca.eigenvalues.size()) < tryK;
        if (wholeRank || tryK == budget.maxK || sum >= budget.explainedVariance * pca.totalEnergy) return pca;
    }
}

} // namespace

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One block's share of the bake: fills the block in place and returns its scores, views x k
// row-major. Pure in the block's pixels, so the result does not depend on which thread runs it
// nor on whether `set` holds whole views or a band of their rows (starting at sourceFirstRow).
std::vector<float> bakeBlock(const ImageSet& set, int sourceFirstRow, const BakeSettings& s,
                             BlockModel& block, std::vector<float>& buffer) {
    const int views = set.size();
    const int values = block.valueCount();
    // The block's rectangle in the source's rows; only the geometry is copied.
    BlockModel at;
    at.x = block.x;
    at.y = block.y - sourceFirstRow;
    at.width = block.width;
    at.height = block.height;
    at.firstChannel = block.firstChannel;
    at.channelCount = block.channelCount;
    buffer.resize(size_t(views) * size_t(values));
    gatherBlock(set, at, buffer);
    const bool alphaOnly = s.dropAlpha && at.firstChannel == 3 && at.channelCount == 1;
    const bool transparent = !alphaOnly && isTransparent(set, at, s.budget.transparentAlpha);
    return bakeGatheredBlock(buffer, views, transparent, s, block);
}

std::vector<float> bakeGatheredBlock(std::vector<float>& buffer, int views, bool transparent,
                                     const BakeSettings& s, BlockModel& block) {
    const int values = block.valueCount();
    if (buffer.size() != size_t(views) * size_t(values))
        throw Error("bake: internal error, a gathered block of the wrong size");
    Eigen::Map<const RowMatrixXf> data(buffer.data(), views, values);
    const BudgetSettings& budget = s.budget;
    if (s.dropAlpha && block.firstChannel + block.channelCount == 4) {
        if (block.channelCount == 1) { // a per-channel alpha block: nothing to store
            block.kind = BlockKind::Empty;
            block.totalEnergy = block.discardedEnergy = 0;
            return {};
        }
        for (size_t i = size_t(block.channelCount - 1); i < buffer.size(); i += size_t(block.channelCount))
            buffer[i] = 0.0f;
    }

    if (transparent) {
        block.kind = BlockKind::Empty;
        block.totalEnergy = data.cast<double>().squaredNorm();
        block.discardedEnergy = block.totalEnergy;
        return {};
    }

    // The cheap scatter first: most constant blocks (background, flat interiors) then skip the
    // Gram matrix and the solver. Two passes in double, no copy of the block.
    std::vector<double> mean(size_t(values), 0.0);
    for (int v = 0; v < views; ++v)
        for (int i = 0; i < values; ++i)
            mean[size_t(i)] += double(buffer[size_t(v) * size_t(values) + size_t(i)]);
    for (double& m : mean)
        m /= double(views);
    double scatter = 0;
    for (int v = 0; v < views; ++v)
        for (int i = 0; i < values; ++i) {
            const double d = double(buffer[size_t(v) * size_t(values) + size_t(i)]) - mean[size_t(i)];
            scatter += d * d;
        }
    auto makeConstant = [&](double total) {
        block.kind = BlockKind::Constant;
        block.mean.assign(mean.begin(), mean.end());
        block.totalEnergy = total;
        block.discardedEnergy = total;
    };
    if (scatter / (double(views) * double(values)) < budget.constantThreshold) {
        makeConstant(scatter);
        return {};
    }

    const BlockPcaSolver solver(buffer.data(), views, values);
    BlockPca pca = leadingComponents(solver, budget);
    const int k = chooseK(pca.eigenvalues, pca.totalEnergy, budget);
    if (k == 0) {
        makeConstant(pca.totalEnergy);
        return {};
    }
    if (k > pca.basis.rows()) throw Error("bake: internal error, chose more components than were computed");
    block.kind = BlockKind::Pca;
    block.k = k;
    block.mean.assign(pca.mean.data(), pca.mean.data() + values);
    block.basis.resize(size_t(k) * size_t(values));
    Eigen::Map<RowMatrixXf>(block.basis.data(), k, values) = pca.basis.topRows(k);
    block.eigenvalues.assign(pca.eigenvalues.begin(), pca.eigenvalues.begin() + k);
    block.totalEnergy = pca.totalEnergy;
    double kept = 0;
    for (double e : block.eigenvalues)
        kept += e;
    block.discardedEnergy = std::max(0.0, pca.totalEnergy - kept);
    std::vector<float> scores(size_t(views) * size_t(k));
    Eigen::Map<RowMatrixXf>(scores.data(), views, k) = pca.scores.leftCols(k);
    return scores;
}

std::string describeView(const ViewSet& viewSet, int v) {
    std::string s = "view ";
    s.append(std::to_string(v));
    if (v >= 0 && v < viewSet.size()) {
        char buf[96];
        std::snprintf(buf, sizeof buf, " (azimuth %g, elevation %g)", double(viewSet[v].azimuthDeg),
                      double(viewSet[v].elevationDeg));
        s.append(buf);
    }
    return s;
}

void validateViewImage(const std::string& context, const ViewSet& viewSet, int v, const ImageRGBA& img, int w,
                       int rows, int firstRow, bool band) {
    if (img.width != w || img.height != rows) {
        std::string m = context;
        m.append(describeView(viewSet, v)).append(" is ").append(std::to_string(img.width)).append("x");
        m.append(std::to_string(img.height));
        if (!band)
            m.append(" but view 0 is ").append(std::to_string(w)).append("x").append(std::to_string(rows));
        else
            m.append(" but the band needs ")
                .append(std::to_string(w))
                .append("x")
                .append(std::to_string(rows));
        throw Error(m);
    }
    if (img.rgba.size() != img.pixelCount() * 4) {
        std::string m = context;
        m.append(describeView(viewSet, v)).append(" holds ").append(std::to_string(img.rgba.size()));
        m.append(" floats, not width * height * 4");
        throw Error(m);
    }
    for (size_t i = 0; i < img.rgba.size(); ++i) {
        if (!std::isfinite(img.rgba[i])) {
            size_t p = i / 4;
            std::string m = context;
            m.append(describeView(viewSet, v)).append(" has a non-finite value (");
            m.append(std::isnan(img.rgba[i]) ? "NaN" : "infinity").append(") at pixel (");
            m.append(std::to_string(p % size_t(w)))
                .append(", ")
                .append(std::to_string(p / size_t(w) + size_t(firstRow)));
            m.append(") channel ").append(std::to_string(i % 4));
            throw Error(m);
        }
    }
}

PackModel packSkeleton(const ViewSet& viewSet, const CellGrid& grid, const BakeSettings& s) {
    rejectSeparateAlpha(s);
    PackModel pack;
    pack.imageWidth = grid.imageWidth;
    pack.imageHeight = grid.imageHeight;
    pack.cellSize = grid.cellSize;
    pack.channelMode = s.channelMode;
    pack.storage = s.storage;
    for (const View& v : viewSet.views())
        pack.viewAzEl.push_back({v.azimuthDeg, v.elevationDeg});
    if (viewSet.fromSettings() && viewSet.layout() != ViewLayout::AzimuthElevation) {
        pack.viewLayout = viewSet.layout();
        pack.viewLayoutSide = uint32_t(viewSet.settings().octahedralSize);
    }
    pack.blocks = blockLayout(grid, s.channelMode);
    return pack;
}

StreamingBands streamingBands(const ViewSet& viewSet, int width, int height, const BakeSettings& s,
                              int bandCellRows, bool haveSource) {
    validateBudget(s.budget);
    if (s.threads < 0)
        throw Error("bake: thread count must not be negative, got " + std::to_string(s.threads));
    if (bandCellRows < 1)
        throw Error("bake: a band must hold at least one row of cells, got " + std::to_string(bandCellRows));
    if (viewSet.size() < 1) throw Error("bake: the view set has no views");
    if (!haveSource) throw Error("bake: no band source");
    StreamingBands b;
    b.grid = makeCellGrid(width, height, s.cellSize);
    b.bandRows = int(std::min<long long>(height, (long long)bandCellRows * b.grid.cellSize));
    b.bandCount = (height + b.bandRows - 1) / b.bandRows;
    return b;
}

int bandBlockEnd(const PackModel& pack, int begin, int bandEndRow) {
    int end = begin;
    while (end < int(pack.blocks.size()) && pack.blocks[size_t(end)].y < bandEndRow)
        ++end;
    return end;
}

int bakeThreads(const BakeSettings& s) {
    return parallelThreads(s.threads);
}

void bakeBlockRange(const ImageSet& source, int sourceFirstRow, const BakeSettings& s, PackModel& pack,
                    int begin, int end, std::vector<std::vector<float>>& blockScores, int threads,
                    const BakeProgress& progress, BlockCounter& counter) {
    if (end <= begin) return;
    auto cancelled = [&] { return progress.cancel && progress.cancel->load(); };
    std::vector<std::vector<float>> buffers(size_t(parallelThreads(threads))); // per worker, reused
    std::mutex lock;
    try {
        // parallelFor rethrows the lowest failing block's error, so it does not depend on scheduling.
        parallelFor(
            size_t(end - begin),
            [&](size_t i, int worker) {
                if (cancelled()) throw Error("bake cancelled");
                const int b = begin + int(i);
                blockScores[size_t(b)] =
                    bakeBlock(source, sourceFirstRow, s, pack.blocks[size_t(b)], buffers[size_t(worker)]);
                std::lock_guard guard(lock);
                ++counter.done;
                if (progress.report) progress.report("pca", counter.done, counter.total);
            },
            threads);
    } catch (...) {
        if (cancelled()) throw Error("bake cancelled"); // a cancel wins over what it interrupted
        throw;
    }
    if (cancelled()) throw Error("bake cancelled");
}

void rejectSeparateAlpha(const BakeSettings& settings) {
    if (settings.separateAlpha)
        throw Error(
            "bake: separate alpha is the RGB-only bake plus the alpha fit (bakeProject, AlphaSplit.h), "
            "not a setting of this bake");
}

void assembleScores(PackModel& pack, const std::vector<std::vector<float>>& blockScores) {
    const int blockCount = int(pack.blocks.size());
    pack.scoreOffset.resize(size_t(blockCount));
    uint64_t offset = 0;
    for (int b = 0; b < blockCount; ++b) {
        pack.scoreOffset[size_t(b)] = uint32_t(offset);
        offset += uint64_t(pack.blocks[size_t(b)].k);
    }
    if (offset > UINT32_MAX) throw Error("bake: more than 2^32 scores per view");
    pack.scoresPerView = uint32_t(offset);
    const size_t views = pack.viewAzEl.size();
    pack.scores.assign(views * offset, 0.0f);
    for (int b = 0; b < blockCount; ++b) {
        const size_t k = size_t(pack.blocks[size_t(b)].k);
        const std::vector<float>& src = blockScores[size_t(b)];
        for (size_t v = 0; v < views; ++v)
            std::copy_n(src.begin() + ptrdiff_t(v * k), k,
                        pack.scores.begin() + ptrdiff_t(v * offset + pack.scoreOffset[size_t(b)]));
    }
}

} // namespace eigenpack::detail

namespace eigenpack {

void regrowBlocks(const ImageSet& images, const BakeSettings& settings, PackModel& pack,
                  const std::vector<int>& blocks, const std::vector<int>& k, const BakeProgress& progress) {
    if (images.size() != int(pack.viewAzEl.size()) || images.width() != int(pack.imageWidth) ||
        images.height() != int(pack.imageHeight))
        throw Error("regrow: the images are not the pack's views");
    for (const ImageRGBA& img : images.images)
        if (img.width != images.width() || img.height != images.height())
            throw Error("regrow: the images are not the pack's views");
    const RegrowRows rows = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
        const size_t w = size_t(images.width());
        for (size_t v = 0; v < images.images.size(); ++v) {
            band[v] = ImageRGBA(int(w), rowCount);
            std::copy_n(images.images[v].rgba.begin() + ptrdiff_t(size_t(firstRow) * w * 4),
                        size_t(rowCount) * w * 4, band[v].rgba.begin());
        }
    };
    regrowBlocks(rows, images.viewSet, settings, pack, blocks, k, progress);
}

void regrowBlocks(const RegrowRows& rows, const ViewSet& viewSet, const BakeSettings& settings,
                  PackModel& pack, const std::vector<int>& blocks, const std::vector<int>& k,
                  const BakeProgress& progress) {
    detail::rejectSeparateAlpha(settings);
    if (blocks.size() != k.size()) throw Error("regrow: one k per block needed");
    if (viewSet.size() != int(pack.viewAzEl.size())) throw Error("regrow: the views are not the pack's");
    const int blockCount = int(pack.blocks.size());
    for (size_t i = 0; i < blocks.size(); ++i) {
        if (blocks[i] < 0 || blocks[i] >= blockCount)
            throw Error("regrow: block " + std::to_string(blocks[i]) + " outside the pack");
        if (k[i] < 1) throw Error("regrow: k must be at least 1, got " + std::to_string(k[i]));
    }
    if (blocks.empty()) return;
    auto cancelled = [&] { return progress.cancel && progress.cancel->load(); };
    std::vector<std::vector<float>> grown(blocks.size());
    std::vector<BlockModel> models(blocks.size());
    std::vector<std::vector<float>> buffers(size_t(parallelThreads(settings.threads)));
    std::mutex lock;
    int done = 0;
    // One row of cells at a time: only the rows of grown blocks are read, a cell's height each.
    std::vector<size_t> order(blocks.size());
    for (size_t i = 0; i < order.size(); ++i)
        order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return pack.blocks[size_t(blocks[a])].y < pack.blocks[size_t(blocks[b])].y;
    });
    ImageSet band;
    band.viewSet = viewSet;
    for (size_t at = 0; at < order.size();) {
        const BlockModel& first = pack.blocks[size_t(blocks[order[at]])];
        size_t end = at;
        int rowCount = 0;
        while (end < order.size() && pack.blocks[size_t(blocks[order[end]])].y == first.y) {
            rowCount = std::max(rowCount, pack.blocks[size_t(blocks[order[end]])].height);
            ++end;
        }
        band.images.assign(size_t(viewSet.size()), ImageRGBA());
        rows(first.y, rowCount, band.images);
        for (const ImageRGBA& img : band.images)
            if (img.width != int(pack.imageWidth) || img.height != rowCount ||
                img.rgba.size() != img.pixelCount() * 4)
                throw Error("regrow: a band of rows of the wrong size");
        try {
            parallelFor(
                end - at,
                [&](size_t n, int worker) {
                    if (cancelled()) throw Error("bake cancelled");
                    const size_t i = order[at + n];
                    BakeSettings s = settings;
                    s.budget.mode = BudgetMode::FixedK;
                    s.budget.fixedK = k[i];
                    s.budget.maxK = std::max(s.budget.maxK, k[i]);
                    models[i] = pack.blocks[size_t(blocks[i])];
                    grown[i] = detail::bakeBlock(band, first.y, s, models[i], buffers[size_t(worker)]);
                    std::lock_guard guard(lock);
                    ++done;
                    if (progress.report) progress.report("grow", done, int(blocks.size()));
                },
                settings.threads);
        } catch (...) {
            if (cancelled()) throw Error("bake cancelled");
            throw;
        }
        at = end;
    }
    if (cancelled()) throw Error("bake cancelled");

    // The scores re-packed view-major with the grown blocks' new counts.
    std::vector<int> grownAt(size_t(blockCount), -1);
    for (size_t i = 0; i < blocks.size(); ++i)
        grownAt[size_t(blocks[i])] = int(i);
    std::vector<uint32_t> offset(static_cast<size_t>(blockCount));
    uint64_t perView = 0;
    for (int b = 0; b < blockCount; ++b) {
        offset[size_t(b)] = uint32_t(perView);
        const int g = grownAt[size_t(b)];
        perView += uint64_t(g < 0 ? pack.blocks[size_t(b)].k : models[size_t(g)].k);
    }
    if (perView > UINT32_MAX) throw Error("bake: more than 2^32 scores per view");
    const size_t views = pack.viewAzEl.size();
    std::vector<float> scores(views * perView);
    parallelFor(views, [&](size_t v, int) {
        const float* src = pack.scores.data() + v * pack.scoresPerView;
        float* dst = scores.data() + v * perView;
        for (int b = 0; b < blockCount; ++b) {
            const int g = grownAt[size_t(b)];
            if (g < 0) {
                std::copy_n(src + pack.scoreOffset[size_t(b)], pack.blocks[size_t(b)].k,
                            dst + offset[size_t(b)]);
            } else {
                const size_t n = size_t(models[size_t(g)].k);
                std::copy_n(grown[size_t(g)].begin() + ptrdiff_t(v * n), n, dst + offset[size_t(b)]);
            }
        }
    });
    for (size_t i = 0; i < blocks.size(); ++i)
        pack.blocks[size_t(blocks[i])] = std::move(models[i]);
    pack.scoreOffset = std::move(offset);
    pack.scoresPerView = uint32_t(perView);
    pack.scores = std::move(scores);
}

} // namespace eigenpack
