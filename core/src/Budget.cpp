#include "eigenpack/core/Budget.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace eigenpack {

void validateBudget(const BudgetSettings& s) {
    if (s.mode == BudgetMode::FixedK && s.fixedK < 1)
        throw Error("budget: fixed k must be at least 1, got " + std::to_string(s.fixedK));
    if (s.mode == BudgetMode::ExplainedVariance) {
        if (!(s.explainedVariance > 0 && s.explainedVariance <= 1))
            throw Error("budget: explained variance must be in (0, 1], got " +
                        std::to_string(s.explainedVariance));
        if (s.maxK < 1) throw Error("budget: max k must be at least 1, got " + std::to_string(s.maxK));
    }
    if (!(s.constantThreshold >= 0 && std::isfinite(s.constantThreshold)))
        throw Error("budget: constant threshold must be finite and non-negative");
    if (!(s.transparentAlpha >= 0 && std::isfinite(s.transparentAlpha)))
        throw Error("budget: transparent alpha must be finite and non-negative");
}

int chooseK(const std::vector<double>& eigenvalues, double totalEnergy, const BudgetSettings& s) {
    validateBudget(s);
    const int rank = int(eigenvalues.size());
    if (s.mode == BudgetMode::FixedK) return std::min(s.fixedK, rank);
    const int cap = std::min(s.maxK, rank);
    const double target = s.explainedVariance * totalEnergy;
    double sum = 0;
    for (int k = 1; k <= cap; ++k) {
        sum += eigenvalues[size_t(k - 1)];
        if (sum >= target) return k;
    }
    return cap; // rounding can leave the full sum a hair under the total
}

KStats kStatistics(const PackModel& pack) {
    KStats st;
    st.blocks = int(pack.blocks.size());
    std::vector<int> ks;
    for (const BlockModel& b : pack.blocks) {
        switch (b.kind) {
        case BlockKind::Empty:
            ++st.empty;
            break;
        case BlockKind::Constant:
            ++st.constant;
            break;
        case BlockKind::Pca:
            ks.push_back(b.k);
            break;
        }
    }
    st.pca = int(ks.size());
    if (ks.empty()) return st;
    std::sort(ks.begin(), ks.end());
    st.minK = ks.front();
    st.maxK = ks.back();
    st.medianK = ks[(ks.size() - 1) / 2];
    st.histogram.assign(size_t(st.maxK) + 1, 0);
    for (int k : ks)
        ++st.histogram[size_t(k)];
    return st;
}

namespace {

// Five stops of matplotlib's viridis (van der Walt & Smith), linearly interpolated.
constexpr std::array<std::array<double, 3>, 5> kStops{
    {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};

std::array<uint8_t, 3> ramp(double t) {
    t = std::clamp(t, 0.0, 1.0) * double(kStops.size() - 1);
    size_t i = std::min(size_t(t), kStops.size() - 2);
    double f = t - double(i);
    std::array<uint8_t, 3> c{};
    for (size_t j = 0; j < 3; ++j)
        c[j] = uint8_t(std::lround(kStops[i][j] * (1 - f) + kStops[i + 1][j] * f));
    return c;
}

} // namespace

std::vector<uint8_t> kMapRgb(const PackModel& pack, int& width, int& height) {
    const int cols = pack.gridColumns(), rows = pack.gridRows();
    const bool perChannel = pack.channelMode == ChannelMode::PerChannel;
    const int scale = perChannel ? 2 : 1;
    width = cols * scale;
    height = rows * scale;
    std::vector<uint8_t> rgb(size_t(width) * size_t(height) * 3, 0);
    int largestK = 1;
    for (const BlockModel& b : pack.blocks)
        if (b.kind == BlockKind::Pca) largestK = std::max(largestK, b.k);
    for (const BlockModel& b : pack.blocks) {
        if (b.cell < 0 || b.cell >= cols * rows)
            throw Error("k map: block cell " + std::to_string(b.cell) + " outside the grid");
        int px = (b.cell % cols) * scale, py = (b.cell / cols) * scale;
        if (perChannel) {
            px += b.firstChannel % 2;
            py += b.firstChannel / 2;
        }
        std::array<uint8_t, 3> c{};
        if (b.kind == BlockKind::Empty)
            c = {kMapEmptyGrey, kMapEmptyGrey, kMapEmptyGrey};
        else if (b.kind == BlockKind::Constant)
            c = {kMapConstantGrey, kMapConstantGrey, kMapConstantGrey};
        else
            c = ramp(largestK > 1 ? double(b.k - 1) / double(largestK - 1) : 1.0);
        std::copy(c.begin(), c.end(), rgb.begin() + (ptrdiff_t(py) * width + px) * 3);
    }
    return rgb;
}

} // namespace eigenpack
