#include "eigenpack/Bake.h"

#include "eigenpack/CellGrid.h"
#include "eigenpack/CellPca.h"
#include "eigenpack/Error.h"

#include <Eigen/Core>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <string>
#include <thread>

namespace eigenpack {

namespace {

std::string describeView(const ImageSet& set, int v) {
    std::string s = "view ";
    s.append(std::to_string(v));
    if (v < set.viewSet.size()) {
        char buf[96];
        std::snprintf(buf, sizeof buf, " (azimuth %g, elevation %g)", double(set.viewSet[v].azimuthDeg),
                      double(set.viewSet[v].elevationDeg));
        s.append(buf);
    }
    return s;
}

void validateImages(const ImageSet& set) {
    if (set.images.empty()) throw Error("bake: the image set has no images");
    if (set.viewSet.size() != set.size()) {
        std::string m = "bake: the view set has ";
        m.append(std::to_string(set.viewSet.size())).append(" views but there are ");
        m.append(std::to_string(set.size())).append(" images");
        throw Error(m);
    }
    const int w = set.images.front().width, h = set.images.front().height;
    for (int v = 0; v < set.size(); ++v) {
        const ImageRGBA& img = set.images[size_t(v)];
        if (img.width != w || img.height != h) {
            std::string m = "bake: ";
            m.append(describeView(set, v)).append(" is ").append(std::to_string(img.width)).append("x");
            m.append(std::to_string(img.height)).append(" but view 0 is ").append(std::to_string(w)).append("x");
            m.append(std::to_string(h));
            throw Error(m);
        }
        if (img.rgba.size() != img.pixelCount() * 4) {
            std::string m = "bake: ";
            m.append(describeView(set, v)).append(" holds ").append(std::to_string(img.rgba.size()));
            m.append(" floats, not width * height * 4");
            throw Error(m);
        }
        for (size_t i = 0; i < img.rgba.size(); ++i) {
            if (!std::isfinite(img.rgba[i])) {
                size_t p = i / 4;
                std::string m = "bake: ";
                m.append(describeView(set, v)).append(" has a non-finite value (");
                m.append(std::isnan(img.rgba[i]) ? "NaN" : "infinity").append(") at pixel (");
                m.append(std::to_string(p % size_t(w))).append(", ").append(std::to_string(p / size_t(w)));
                m.append(") channel ").append(std::to_string(i % 4));
                throw Error(m);
            }
        }
    }
}

bool isTransparent(const ImageSet& set, const BlockModel& b, float transparentAlpha) {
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
            return chooseK(pca.eigenvalues, pca.totalEnergy, budget) <= pca.basis.rows() ? pca : solver.full(budget.maxK);
        double sum = 0;
        for (double e : pca.eigenvalues) sum += e;
        const bool wholeRank = int(pca.eigenvalues.size()) < tryK;
        if (wholeRank || tryK == budget.maxK || sum >= budget.explainedVariance * pca.totalEnergy) return pca;
    }
}

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One block's share of the bake: fills the block in place and returns its scores, views x k
// row-major. Pure in its inputs, so the result does not depend on which thread runs it.
std::vector<float> bakeBlock(const ImageSet& set, const BakeSettings& s, BlockModel& block, std::vector<float>& buffer) {
    const int views = set.size();
    const int values = block.valueCount();
    buffer.resize(size_t(views) * size_t(values));
    gatherBlock(set, block, buffer);
    Eigen::Map<const RowMatrixXf> data(buffer.data(), views, values);
    const BudgetSettings& budget = s.budget;

    if (isTransparent(set, block, budget.transparentAlpha)) {
        block.kind = BlockKind::Empty;
        block.totalEnergy = data.cast<double>().squaredNorm();
        block.discardedEnergy = block.totalEnergy;
        return {};
    }

    // The cheap scatter first: most constant blocks (background, flat interiors) then skip the
    // Gram matrix and the solver. Two passes in double, no copy of the block.
    std::vector<double> mean(size_t(values), 0.0);
    for (int v = 0; v < views; ++v)
        for (int i = 0; i < values; ++i) mean[size_t(i)] += double(buffer[size_t(v) * size_t(values) + size_t(i)]);
    for (double& m : mean) m /= double(views);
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
    for (double e : block.eigenvalues) kept += e;
    block.discardedEnergy = std::max(0.0, pca.totalEnergy - kept);
    std::vector<float> scores(size_t(views) * size_t(k));
    Eigen::Map<RowMatrixXf>(scores.data(), views, k) = pca.scores.leftCols(k);
    return scores;
}

} // namespace

PackModel bakePack(const ImageSet& set, const BakeSettings& s, const BakeProgress& progress) {
    validateBudget(s.budget);
    if (s.threads < 0) throw Error("bake: thread count must not be negative, got " + std::to_string(s.threads));
    validateImages(set);
    const CellGrid grid = makeCellGrid(set.width(), set.height(), s.cellSize);

    PackModel pack;
    pack.imageWidth = grid.imageWidth;
    pack.imageHeight = grid.imageHeight;
    pack.cellSize = grid.cellSize;
    pack.channelMode = s.channelMode;
    pack.storage = s.storage;
    for (const View& v : set.viewSet.views()) pack.viewAzEl.push_back({v.azimuthDeg, v.elevationDeg});
    pack.blocks = blockLayout(grid, s.channelMode);

    const int blockCount = int(pack.blocks.size());
    std::vector<std::vector<float>> blockScores(static_cast<size_t>(blockCount));
    int threads = s.threads > 0 ? s.threads : int(std::thread::hardware_concurrency());
    threads = std::clamp(threads, 1, blockCount);

    std::atomic<int> next{0};
    std::atomic<bool> stop{false};
    std::mutex lock;
    int done = 0;
    int failedBlock = INT_MAX;
    std::exception_ptr failure;
    auto cancelled = [&] { return progress.cancel && progress.cancel->load(); };

    auto worker = [&] {
        std::vector<float> buffer;
        while (!stop.load() && !cancelled()) {
            const int b = next.fetch_add(1);
            if (b >= blockCount) break;
            try {
                blockScores[size_t(b)] = bakeBlock(set, s, pack.blocks[size_t(b)], buffer);
            } catch (...) {
                std::lock_guard guard(lock);
                if (b < failedBlock) { // the lowest failing block, so the error does not depend on scheduling
                    failedBlock = b;
                    failure = std::current_exception();
                }
                stop.store(true);
                continue;
            }
            std::lock_guard guard(lock);
            ++done;
            if (progress.report) progress.report("pca", done, blockCount);
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();

    if (cancelled()) throw Error("bake cancelled");
    if (failure) std::rethrow_exception(failure);

    pack.scoreOffset.resize(size_t(blockCount));
    uint64_t offset = 0;
    for (int b = 0; b < blockCount; ++b) {
        pack.scoreOffset[size_t(b)] = uint32_t(offset);
        offset += uint64_t(pack.blocks[size_t(b)].k);
    }
    if (offset > UINT32_MAX) throw Error("bake: more than 2^32 scores per view");
    pack.scoresPerView = uint32_t(offset);
    const size_t views = size_t(set.size());
    pack.scores.assign(views * offset, 0.0f);
    for (int b = 0; b < blockCount; ++b) {
        const size_t k = size_t(pack.blocks[size_t(b)].k);
        const std::vector<float>& src = blockScores[size_t(b)];
        for (size_t v = 0; v < views; ++v)
            std::copy_n(src.begin() + ptrdiff_t(v * k), k,
                        pack.scores.begin() + ptrdiff_t(v * offset + pack.scoreOffset[size_t(b)]));
    }
    return pack;
}

} // namespace eigenpack
