// What a per-region cell size would buy (issue 16 item 3, adaptive cells), measured with the
// planner's own costs before any format is built; and the quantised score levels of a pack for
// estimating inter-view score prediction (scripts/score-prediction-estimate). A measurement tool
// (docs/compression.md, "Adaptive cells and inter-view prediction: measured first"), not a test.
//
//   cell_size_probe VIEWS BYTES...            (env CELLS=5,10,20,40 KMAX=48 TRANSFORM=1)
//   cell_size_probe --dump-levels PACK DIR    (header.txt, levels.i32, view_az_el.txt)
//
// Probe: bakes VIEWS (RGB only, k_max components per cell) at every cell size of CELLS -- sizes
// doubling, so every cell of one size is 2 x 2 cells of the next smaller one (clipped at the image
// edge) -- and prices every block's components with RdPlanner's costs at each score step. For a
// slope lambda a block's best k minimises J = error + lambda * bytes; a quadtree node keeps its
// own block or its children's, whichever J is smaller (the optimal per-region choice at that
// slope, costs being additive). lambda is bisected to the byte budget, the step searched, and the
// predicted RGB PSNR printed for each single cell size (the same estimator, one size everywhere)
// and for the quadtree, with how many blocks of each size it keeps. The difference of the two is
// what per-region cell sizes buy over the best single size per budget.
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

using namespace eigenpack;

namespace {

constexpr double kBlockOverhead = 3 + 8; // CBLK record + f32 energy pair, per block

// One cell size's blocks priced at one score step.
struct PricedGrid {
    int columns = 0, rows = 0;
    std::vector<double> error0;              // per block: RGB squared error with k = 0
    std::vector<std::vector<double>> bytes;  // per block: bytes of its first k components, k = 0..
    std::vector<std::vector<double>> gain;   // per block: RGB error they remove
    double sharedError = 0, sharedBytes = 0; // what no block choice changes (means, tables)
};

PricedGrid price(const PackModel& full, const RdProblem& p) {
    PricedGrid g;
    g.columns = full.gridColumns();
    g.rows = full.gridRows();
    double blockError = 0;
    for (size_t b = 0; b < full.blocks.size(); ++b) {
        const BlockModel& m = full.blocks[b];
        const int n = m.valueCount();
        // As the planner counts it: the discarded tail at the RGB share of a joint row, the kept
        // components at their rows' RGB share.
        double e = (m.channelCount == 4 ? 0.75 : 1.0) * m.discardedEnergy;
        for (int j = 0; m.kind == BlockKind::Pca && j < m.k; ++j) {
            double rgb = 0;
            for (int i = 0; i < n; ++i)
                if (m.channelCount != 4 || i % 4 < 3)
                    rgb += double(m.basis[size_t(j) * n + i]) * m.basis[size_t(j) * n + i];
            e += rgb * m.eigenvalues[size_t(j)];
        }
        g.error0.push_back(e);
        blockError += e;
        std::vector<double> by{0}, ga{0};
        for (size_t j = 0; j < p.steps[b].size(); ++j) {
            by.push_back(by.back() + p.steps[b][j].bytes);
            ga.push_back(ga.back() + p.rgbGain[b][j]);
        }
        g.bytes.push_back(std::move(by));
        g.gain.push_back(std::move(ga));
    }
    g.sharedError = p.baseRgbError - blockError;
    g.sharedBytes = p.baseBytes - double(full.blocks.size()) * kBlockOverhead;
    return g;
}

struct Choice {
    double j = 0, bytes = 0, error = 0;
    void add(const Choice& o) {
        j += o.j;
        bytes += o.bytes;
        error += o.error;
    }
};

Choice bestK(const PricedGrid& g, size_t b, double lambda) {
    Choice best{1e300, 0, 0};
    for (size_t k = 0; k < g.bytes[b].size(); ++k) {
        const double error = g.error0[b] - g.gain[b][k], bytes = g.bytes[b][k] + kBlockOverhead;
        if (error + lambda * bytes < best.j) best = {error + lambda * bytes, bytes, error};
    }
    return best;
}

// The quadtree below cell (cx, cy) of size index s, sizes [lowest, s]; counts the blocks kept.
Choice node(const std::vector<PricedGrid>& grids, size_t lowest, size_t s, int cx, int cy, double lambda,
            std::vector<int>& kept) {
    const PricedGrid& g = grids[s];
    const Choice self = bestK(g, size_t(cy) * size_t(g.columns) + size_t(cx), lambda);
    if (s == lowest) {
        ++kept[s];
        return self;
    }
    std::vector<int> childKept(kept.size(), 0);
    Choice children;
    const PricedGrid& c = grids[s - 1];
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
            if (2 * cx + dx < c.columns && 2 * cy + dy < c.rows)
                children.add(node(grids, lowest, s - 1, 2 * cx + dx, 2 * cy + dy, lambda, childKept));
    if (self.j <= children.j) {
        ++kept[s];
        return self;
    }
    for (size_t i = 0; i < kept.size(); ++i)
        kept[i] += childKept[i];
    return children;
}

// Sizes [lowest, highest] (a single size when equal) at the budget: predicted PSNR, blocks kept.
double predictPsnr(const std::vector<PricedGrid>& grids, size_t lowest, size_t highest, double budget,
                   double rgbValues, std::vector<int>* keptOut) {
    auto evaluate = [&](double lambda, std::vector<int>& kept) {
        Choice total{0, grids[lowest].sharedBytes, grids[lowest].sharedError};
        const PricedGrid& top = grids[highest];
        for (int cy = 0; cy < top.rows; ++cy)
            for (int cx = 0; cx < top.columns; ++cx)
                total.add(node(grids, lowest, highest, cx, cy, lambda, kept));
        return total;
    };
    double lo = 1e-12, hi = 1e6;
    std::vector<int> kept(grids.size(), 0);
    if (evaluate(hi, kept).bytes > budget) return -1; // not even k = 0 fits
    for (int it = 0; it < 80; ++it) {
        const double mid = std::sqrt(lo * hi);
        std::fill(kept.begin(), kept.end(), 0);
        (evaluate(mid, kept).bytes > budget ? lo : hi) = mid;
    }
    std::fill(kept.begin(), kept.end(), 0);
    const Choice c = evaluate(hi, kept);
    if (keptOut) *keptOut = kept;
    return 10 * std::log10(rgbValues / std::max(c.error, 1e-30));
}

std::vector<int> cellSizes() {
    std::vector<int> cells;
    const std::string list = std::getenv("CELLS") ? std::getenv("CELLS") : "5,10,20,40";
    for (size_t pos = 0; pos < list.size();) {
        cells.push_back(std::stoi(list.substr(pos)));
        const size_t comma = list.find(',', pos);
        if (comma == std::string::npos) break;
        pos = comma + 1;
    }
    for (size_t i = 1; i < cells.size(); ++i)
        if (cells[i] != 2 * cells[i - 1]) throw Error("CELLS: each size must double the one before");
    return cells;
}

int probe(const char* views, const std::vector<double>& budgets) {
    const std::vector<int> cells = cellSizes();
    const bool transform = !std::getenv("TRANSFORM") || std::string(std::getenv("TRANSFORM")) != "0";
    const int kMax = std::getenv("KMAX") ? std::atoi(std::getenv("KMAX")) : 48;
    const ImageSet set = loadImageSet(views, {});
    const double rgbValues = double(set.size()) * set.width() * set.height() * 3.0;
    std::vector<PackModel> fulls;
    for (int c : cells) {
        BakeSettings bake;
        bake.cellSize = c;
        bake.dropAlpha = true;
        bake.budget.mode = BudgetMode::FixedK;
        bake.budget.fixedK = kMax;
        fulls.push_back(bakePack(set, bake));
    }
    const std::vector<float> ladder = rdStepCandidates();
    std::map<size_t, std::vector<PricedGrid>> priced; // step index -> every size's grid
    auto at = [&](size_t si) -> const std::vector<PricedGrid>& {
        auto it = priced.find(si);
        if (it != priced.end()) return it->second;
        std::vector<PricedGrid> grids;
        for (const PackModel& full : fulls) {
            const RdPlanner planner(full, {ladder[si]}, 0, true, transform);
            size_t candidate = 0;
            for (size_t i = 0; i < planner.candidateCount(); ++i)
                if (planner.candidate(i).quantizedBasis) candidate = i;
            grids.push_back(price(full, planner.problem(candidate)));
        }
        return priced[si] = std::move(grids);
    };
    std::printf("| budget | planner's prediction per size | this estimator, one size | quadtree %d..%d px | "
                "quadtree - best size | blocks kept per size |\n|---|---|---|---|---|---|\n",
                cells.front(), cells.back());
    for (double budget : budgets) {
        // The planner's own best step per size centres the step search.
        std::string planned;
        std::vector<size_t> centres;
        for (size_t s = 0; s < fulls.size(); ++s) {
            const RdPlanner planner(fulls[s], {}, 0, true, transform);
            RdOptions o;
            o.bytes = budget;
            o.transformBasis = transform;
            const RdPlan plan = planner.plan(o);
            planned +=
                std::to_string(cells[s]) + " px " + std::to_string(plan.predicted.psnr).substr(0, 5) + "; ";
            centres.push_back(
                size_t(std::lower_bound(ladder.begin(), ladder.end(), plan.scoreStep) - ladder.begin()));
        }
        std::vector<size_t> steps;
        for (size_t c : centres)
            for (int d = -3; d <= 3; ++d)
                if (int(c) + d >= 0 && size_t(int(c) + d) < ladder.size())
                    steps.push_back(size_t(int(c) + d));
        std::sort(steps.begin(), steps.end());
        steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
        std::vector<double> single(fulls.size(), -1);
        double mix = -1;
        std::vector<int> mixKept;
        for (size_t si : steps) {
            const std::vector<PricedGrid>& grids = at(si);
            for (size_t s = 0; s < fulls.size(); ++s)
                single[s] = std::max(single[s], predictPsnr(grids, s, s, budget, rgbValues, nullptr));
            std::vector<int> kept;
            const double p = predictPsnr(grids, 0, fulls.size() - 1, budget, rgbValues, &kept);
            if (p > mix) {
                mix = p;
                mixKept = kept;
            }
        }
        std::string one, keptText;
        for (size_t s = 0; s < fulls.size(); ++s) {
            one += std::to_string(cells[s]) + " px " + std::to_string(single[s]).substr(0, 5) + "; ";
            keptText += std::to_string(cells[s]) + " px " + std::to_string(mixKept[s]) + "; ";
        }
        std::printf("| %.2f MB | %s | %s | %.2f dB | %+.2f dB | %s |\n", budget / 1e6, planned.c_str(),
                    one.c_str(), mix, mix - *std::max_element(single.begin(), single.end()),
                    keptText.c_str());
        std::fflush(stdout);
    }
    return 0;
}

int dumpLevels(const char* packPath, const std::string& dir) {
    const PackModel m = parsePack(readPackBytes(packPath), packPath);
    if (!(m.scoreStep > 0)) throw Error(packPath, "the pack's scores are not quantised");
    auto check = [&](const std::ostream& out, const char* name) {
        if (!out) throw Error(dir + "/" + name, "cannot write");
    };
    std::ofstream header(dir + "/header.txt");
    header << m.viewCount() << ' ' << m.scoresPerView << ' ' << m.scoreStep << '\n';
    header.close();
    check(header, "header.txt");
    std::vector<int32_t> levels(m.scores.size());
    for (size_t i = 0; i < levels.size(); ++i)
        levels[i] = int32_t(std::lround(m.scores[i] / m.scoreStep));
    std::ofstream raw(dir + "/levels.i32", std::ios::binary);
    raw.write(reinterpret_cast<const char*>(levels.data()), std::streamsize(levels.size() * 4));
    raw.close();
    check(raw, "levels.i32");
    std::ofstream starts(dir + "/block_starts.u8", std::ios::binary); // 1 at each block's first slot
    const std::vector<uint8_t> first = scoreBlockStarts(m);
    starts.write(reinterpret_cast<const char*>(first.data()), std::streamsize(first.size()));
    starts.close();
    check(starts, "block_starts.u8");
    std::ofstream directions(dir + "/view_az_el.txt");
    for (const auto& v : m.viewAzEl)
        directions << v[0] << ' ' << v[1] << '\n';
    directions.close();
    check(directions, "view_az_el.txt");
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        if (argc == 4 && std::string(argv[1]) == "--dump-levels") return dumpLevels(argv[2], argv[3]);
        if (argc < 3) {
            std::fprintf(stderr, "usage: cell_size_probe VIEWS BYTES... | --dump-levels PACK DIR\n");
            return 2;
        }
        std::vector<double> budgets;
        for (int i = 2; i < argc; ++i)
            budgets.push_back(std::atof(argv[i]));
        return probe(argv[1], budgets);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cell_size_probe: %s\n", e.what());
        return 1;
    }
}
