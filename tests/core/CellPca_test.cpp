#include "eigenpack/core/CellPca.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <gtest/gtest.h>
#include <random>
#include <vector>

using namespace eigenpack;

namespace {

struct Data {
    int views = 0, values = 0;
    std::vector<float> x; // views x values row-major

    double at(int v, int j) const { return double(x[size_t(v) * size_t(values) + size_t(j)]); }
};

// offset + sum_r scale * decay^r * a(v, r) * u_r, with random a and u: a generic spectrum
// (distinct eigenvalues) of rank <= `rank` after centring.
Data lowRank(int views, int values, int rank, double scale, double offset, unsigned seed,
             double decay = 0.85) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n01(0.0, 1.0);
    std::vector<double> u(size_t(rank) * size_t(values)), a(size_t(views) * size_t(rank));
    std::vector<double> off(static_cast<size_t>(values));
    for (double& e : u)
        e = n01(rng);
    for (double& e : a)
        e = n01(rng);
    for (double& e : off)
        e = offset * (1.0 + 0.25 * n01(rng));
    Data d{views, values, std::vector<float>(size_t(views) * size_t(values))};
    for (int v = 0; v < views; ++v)
        for (int j = 0; j < values; ++j) {
            double s = off[size_t(j)];
            double w = scale;
            for (int r = 0; r < rank; ++r, w *= decay)
                s += w * a[size_t(v) * size_t(rank) + size_t(r)] * u[size_t(r) * size_t(values) + size_t(j)];
            d.x[size_t(v) * size_t(values) + size_t(j)] = float(s);
        }
    return d;
}

double maxAbs(const Data& d) {
    double m = 0;
    for (float f : d.x)
        m = std::max(m, double(std::abs(f)));
    return m;
}

double rawEnergy(const Data& d) {
    double e = 0;
    for (float f : d.x)
        e += double(f) * double(f);
    return e;
}

// Squared error over all views of mean + sum_{i<k} score_i basis_i, in double, and the
// largest per-entry error.
std::pair<double, double> reconstructionError(const Data& d, const BlockPca& p, int k) {
    double sq = 0, worst = 0;
    for (int v = 0; v < d.views; ++v)
        for (int j = 0; j < d.values; ++j) {
            double r = double(p.mean(j));
            for (int i = 0; i < k; ++i)
                r += double(p.scores(v, i)) * double(p.basis(i, j));
            double e = d.at(v, j) - r;
            sq += e * e;
            worst = std::max(worst, std::abs(e));
        }
    return {sq, worst};
}

// The invariants every result must satisfy.
void expectInvariants(const Data& d, const BlockPca& p, int kMax) {
    const int rank = int(p.eigenvalues.size());
    const int kept = std::min(kMax, rank);
    ASSERT_EQ(p.mean.size(), d.values);
    ASSERT_EQ(p.basis.rows(), kept);
    ASSERT_EQ(p.basis.cols(), d.values);
    ASSERT_EQ(p.scores.rows(), d.views);
    ASSERT_EQ(p.scores.cols(), kept);

    // Mean over views.
    for (int j = 0; j < d.values; ++j) {
        double m = 0;
        for (int v = 0; v < d.views; ++v)
            m += d.at(v, j);
        m /= d.views;
        EXPECT_NEAR(p.mean(j), m, 1e-6 * (std::abs(m) + 1e-30) + 1e-37) << "value " << j;
    }
    // Eigenvalues: positive, descending, summing to the total scatter.
    double sum = 0;
    for (int i = 0; i < rank; ++i) {
        EXPECT_GT(p.eigenvalues[size_t(i)], 0.0);
        if (i > 0) {
            EXPECT_LE(p.eigenvalues[size_t(i)], p.eigenvalues[size_t(i - 1)]);
        }
        sum += p.eigenvalues[size_t(i)];
    }
    EXPECT_NEAR(sum, p.totalEnergy, 1e-9 * p.totalEnergy);
    // Orthonormal rows.
    Eigen::MatrixXd b = p.basis.cast<double>();
    Eigen::MatrixXd gram = b * b.transpose();
    if (kept > 0) {
        EXPECT_LT((gram - Eigen::MatrixXd::Identity(kept, kept)).cwiseAbs().maxCoeff(), 1e-5);
    }
    // Deterministic signs: each row's largest-magnitude entry is positive.
    for (int i = 0; i < kept; ++i) {
        Eigen::Index at = 0;
        b.row(i).cwiseAbs().maxCoeff(&at);
        EXPECT_GT(b(i, at), 0.0) << "component " << i;
    }
    // Scores are (x - mean) . basis; the float rounding of mean and basis bounds the difference.
    double rowNorm = 0;
    for (int v = 0; v < d.views; ++v) {
        double n = 0;
        for (int j = 0; j < d.values; ++j)
            n += d.at(v, j) * d.at(v, j);
        rowNorm = std::max(rowNorm, std::sqrt(n));
    }
    for (int v = 0; v < d.views; ++v)
        for (int i = 0; i < kept; ++i) {
            double s = 0;
            for (int j = 0; j < d.values; ++j)
                s += (d.at(v, j) - double(p.mean(j))) * b(i, j);
            EXPECT_NEAR(p.scores(v, i), s, 1e-5 * rowNorm) << "view " << v << " component " << i;
        }
    // Scatter: sum over views of squared scores.
    for (int i = 0; i < kept; ++i) {
        double s = double(p.scores.col(i).cast<double>().squaredNorm());
        EXPECT_NEAR(s, p.eigenvalues[size_t(i)], 1e-5 * p.eigenvalues[size_t(i)] + 1e-9 * p.totalEnergy);
    }
    if (kept == rank) {
        // Everything kept: exact to float tolerance.
        auto [sq, worst] = reconstructionError(d, p, kept);
        EXPECT_LE(worst, 1e-5 * maxAbs(d)) << "squared error " << sq;
    }
    // With k components the squared error is the sum of the discarded eigenvalues. The second
    // term is the float floor: rounding mean / basis / scores to float (~6e-8 relative).
    for (int k = 0; k <= kept; k += std::max(1, kept / 6)) {
        double discarded = 0;
        for (int i = k; i < rank; ++i)
            discarded += p.eigenvalues[size_t(i)];
        auto [sq, worst] = reconstructionError(d, p, k);
        EXPECT_NEAR(sq, discarded, 1e-4 * discarded + 1e-11 * rawEnergy(d)) << "k = " << k;
    }
}

void expectSameResult(const BlockPca& a, const BlockPca& b, int compareRows) {
    ASSERT_EQ(a.eigenvalues.size(), b.eigenvalues.size());
    ASSERT_EQ(a.basis.rows(), b.basis.rows());
    const double top = a.eigenvalues.empty() ? 0 : a.eigenvalues.front();
    for (size_t i = 0; i < a.eigenvalues.size(); ++i)
        EXPECT_NEAR(a.eigenvalues[i], b.eigenvalues[i], 1e-10 * top) << "eigenvalue " << i;
    EXPECT_NEAR(a.totalEnergy, b.totalEnergy, 1e-12 * a.totalEnergy);
    EXPECT_EQ(a.mean, b.mean);
    const double scoreScale = std::sqrt(top);
    for (int i = 0; i < std::min<int>(compareRows, int(a.basis.rows())); ++i) {
        EXPECT_LT((a.basis.row(i) - b.basis.row(i)).cwiseAbs().maxCoeff(), 1e-5) << "component " << i;
        EXPECT_LT((a.scores.col(i) - b.scores.col(i)).cwiseAbs().maxCoeff(), 1e-5 * scoreScale)
            << "component " << i;
    }
}

} // namespace

TEST(CellPca, MoreValuesThanViewsSatisfiesTheInvariants) {
    Data d = lowRank(40, 256, 60, 1.0, 0.5, 1);
    BlockPca p = computeBlockPca(d.x.data(), d.views, d.values, 64);
    EXPECT_EQ(p.eigenvalues.size(), 39u); // centring 40 views leaves rank 39
    expectInvariants(d, p, 64);
}

TEST(CellPca, MoreViewsThanValuesSatisfiesTheInvariants) {
    Data d = lowRank(120, 16, 16, 2.0, -1.0, 2);
    BlockPca p = computeBlockPca(d.x.data(), d.views, d.values, 64);
    EXPECT_EQ(p.eigenvalues.size(), 16u);
    expectInvariants(d, p, 64);
}

TEST(CellPca, BothGramSidesGiveTheSameResult) {
    for (auto [views, values] : {std::pair{40, 256}, std::pair{120, 16}, std::pair{33, 33}}) {
        SCOPED_TRACE(testing::Message() << views << " views x " << values << " values");
        Data d = lowRank(views, values, std::min(views, values), 1.0, 0.3, unsigned(views + values));
        BlockPca byViews = computeBlockPca(d.x.data(), views, values, 64, GramSide::Views);
        BlockPca byValues = computeBlockPca(d.x.data(), views, values, 64, GramSide::Values);
        BlockPca automatic = computeBlockPca(d.x.data(), views, values, 64);
        expectInvariants(d, byViews, 64);
        expectInvariants(d, byValues, 64);
        expectSameResult(byViews, byValues, 12);
        const BlockPca& chosen = views <= values ? byViews : byValues;
        EXPECT_EQ(automatic.eigenvalues, chosen.eigenvalues);
        EXPECT_EQ(automatic.basis, chosen.basis);
    }
}

TEST(CellPca, KMaxKeepsTheLeadingComponentsButReportsTheWholeSpectrum) {
    Data d = lowRank(40, 64, 20, 1.0, 0.0, 3);
    BlockPca all = computeBlockPca(d.x.data(), d.views, d.values, 64);
    BlockPca three = computeBlockPca(d.x.data(), d.views, d.values, 3);
    EXPECT_EQ(three.eigenvalues, all.eigenvalues);
    ASSERT_EQ(three.basis.rows(), 3);
    EXPECT_EQ(three.basis, all.basis.topRows(3));
    EXPECT_EQ(three.scores, all.scores.leftCols(3));
    expectInvariants(d, three, 3);
    BlockPca none = computeBlockPca(d.x.data(), d.views, d.values, 0);
    EXPECT_EQ(none.basis.rows(), 0);
    EXPECT_EQ(none.eigenvalues.size(), 20u);
}

TEST(CellPca, ConstantDataHasNoComponents) {
    Data d = lowRank(40, 64, 1, 0.0, 0.7, 4);
    for (GramSide side : {GramSide::Views, GramSide::Values}) {
        BlockPca p = computeBlockPca(d.x.data(), d.views, d.values, 8, side);
        EXPECT_TRUE(p.eigenvalues.empty());
        EXPECT_EQ(p.basis.rows(), 0);
        EXPECT_EQ(p.scores.cols(), 0);
        EXPECT_EQ(p.totalEnergy, 0.0);
        for (int j = 0; j < d.values; ++j)
            EXPECT_EQ(p.mean(j), d.x[size_t(j)]);
    }
}

TEST(CellPca, RankTwoDataInSixtyFourValuesHasTwoComponents) {
    Data d = lowRank(40, 64, 2, 1.0, 0.5, 5, 0.5);
    for (GramSide side : {GramSide::Views, GramSide::Values}) {
        BlockPca p = computeBlockPca(d.x.data(), d.views, d.values, 64, side);
        EXPECT_EQ(p.eigenvalues.size(), 2u);
        expectInvariants(d, p, 64);
        auto [sq, worst] = reconstructionError(d, p, 2);
        EXPECT_LE(worst, 1e-5 * maxAbs(d));
    }
}

TEST(CellPca, DuplicatingEveryViewDoublesTheScatter) {
    Data d = lowRank(20, 64, 30, 1.0, 0.2, 6);
    Data twice{40, 64, d.x};
    twice.x.insert(twice.x.end(), d.x.begin(), d.x.end());
    BlockPca once = computeBlockPca(d.x.data(), d.views, d.values, 64);
    BlockPca doubled = computeBlockPca(twice.x.data(), twice.views, twice.values, 64);
    expectInvariants(twice, doubled, 64);
    ASSERT_EQ(doubled.eigenvalues.size(), once.eigenvalues.size()); // duplicates add no rank
    for (size_t i = 0; i < once.eigenvalues.size(); ++i)
        EXPECT_NEAR(doubled.eigenvalues[i], 2 * once.eigenvalues[i], 1e-9 * once.eigenvalues.front());
    EXPECT_NEAR(doubled.totalEnergy, 2 * once.totalEnergy, 1e-12 * once.totalEnergy);
    for (int i = 0; i < 10; ++i) {
        EXPECT_LT((doubled.basis.row(i) - once.basis.row(i)).cwiseAbs().maxCoeff(), 1e-5);
        for (int v = 0; v < 20; ++v) {
            EXPECT_FLOAT_EQ(doubled.scores(v, i), doubled.scores(v + 20, i));
            EXPECT_NEAR(doubled.scores(v, i), once.scores(v, i), 1e-5 * std::sqrt(once.eigenvalues.front()));
        }
    }
}

TEST(CellPca, TinyAndHugeValueRangesScaleExactly) {
    Data unit = lowRank(40, 64, 64, 1.0, 0.5, 7);
    BlockPca ref = computeBlockPca(unit.x.data(), unit.views, unit.values, 64);
    for (float scale : {1e-6f, 1e4f}) {
        SCOPED_TRACE(testing::Message() << "scale " << scale);
        Data d = unit;
        for (float& f : d.x)
            f *= scale;
        for (GramSide side : {GramSide::Views, GramSide::Values}) {
            BlockPca p = computeBlockPca(d.x.data(), d.views, d.values, 64, side);
            expectInvariants(d, p, 64);
            ASSERT_EQ(p.eigenvalues.size(), ref.eigenvalues.size());
            const double s2 = double(scale) * double(scale);
            for (size_t i = 0; i < ref.eigenvalues.size(); ++i)
                EXPECT_NEAR(p.eigenvalues[i] / s2, ref.eigenvalues[i], 1e-5 * ref.eigenvalues.front());
            for (int i = 0; i < 10; ++i)
                EXPECT_LT((p.basis.row(i) - ref.basis.row(i)).cwiseAbs().maxCoeff(), 1e-4)
                    << "component " << i;
        }
    }
}

TEST(CellPca, ASingleViewIsAllMean) {
    Data d = lowRank(1, 48, 3, 1.0, 0.5, 8);
    BlockPca p = computeBlockPca(d.x.data(), 1, 48, 8);
    EXPECT_TRUE(p.eigenvalues.empty());
    EXPECT_EQ(p.totalEnergy, 0.0);
    EXPECT_EQ(p.scores.rows(), 1);
    EXPECT_EQ(p.scores.cols(), 0);
    for (int j = 0; j < 48; ++j)
        EXPECT_EQ(p.mean(j), d.x[size_t(j)]);
}

TEST(CellPca, ASingleValueHasOneComponent) {
    Data d = lowRank(30, 1, 1, 1.0, 0.5, 9);
    BlockPca p = computeBlockPca(d.x.data(), 30, 1, 8);
    ASSERT_EQ(p.eigenvalues.size(), 1u);
    EXPECT_EQ(p.basis(0, 0), 1.0f); // positive by the sign rule
    expectInvariants(d, p, 8);
}

TEST(CellPca, SignsAreDeterministicAndFollowTheData) {
    Data d = lowRank(40, 100, 40, 1.0, 0.0, 10);
    BlockPca a = computeBlockPca(d.x.data(), d.views, d.values, 16);
    BlockPca b = computeBlockPca(d.x.data(), d.views, d.values, 16);
    EXPECT_EQ(a.basis, b.basis);
    EXPECT_EQ(a.scores, b.scores);
    EXPECT_EQ(a.eigenvalues, b.eigenvalues);
    // Negating the data leaves the basis (sign-fixed) and negates the scores.
    Data neg = d;
    for (float& f : neg.x)
        f = -f;
    BlockPca n = computeBlockPca(neg.x.data(), neg.views, neg.values, 16);
    for (int i = 0; i < 16; ++i) {
        EXPECT_LT((n.basis.row(i) - a.basis.row(i)).cwiseAbs().maxCoeff(), 1e-5) << "component " << i;
        EXPECT_LT((n.scores.col(i) + a.scores.col(i)).cwiseAbs().maxCoeff(), 1e-4) << "component " << i;
    }
}

TEST(CellPca, RejectsImpossibleShapes) {
    std::vector<float> x(16, 1.0f);
    auto message = [&](int views, int values, int kMax) {
        try {
            computeBlockPca(x.data(), views, values, kMax);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(0, 4, 2).find("at least one view"), std::string::npos) << message(0, 4, 2);
    EXPECT_NE(message(4, 0, 2).find("at least one view and one value"), std::string::npos);
    EXPECT_NE(message(4, 4, -1).find("kMax must not be negative"), std::string::npos);
    EXPECT_THROW(computeBlockPca(nullptr, 4, 4, 2), Error);
}

TEST(CellPca, LeadingSolverMatchesTheFullSolver) {
    // 300 views x 120 values (values side) and 60 x 400 (views side), fast-decaying spectra.
    for (auto [views, values] : {std::pair{300, 120}, std::pair{60, 400}}) {
        SCOPED_TRACE(testing::Message() << views << " views x " << values << " values");
        Data d = lowRank(views, values, 50, 1.0, 0.4, unsigned(views), 0.7);
        BlockPcaSolver solver(d.x.data(), views, values);
        for (int k : {1, 4, 6}) {
            ASSERT_TRUE(solver.leadingPays(k));
            BlockPca full = solver.full(k), lead = solver.leading(k);
            EXPECT_GT(lead.leadingIterations, 0); // the subspace iteration converged, no fallback
            EXPECT_EQ(full.leadingIterations, 0);
            ASSERT_EQ(lead.eigenvalues.size(), size_t(k));
            ASSERT_EQ(lead.basis.rows(), k);
            EXPECT_EQ(lead.totalEnergy, full.totalEnergy);
            EXPECT_EQ(lead.mean, full.mean);
            for (int i = 0; i < k; ++i)
                EXPECT_NEAR(lead.eigenvalues[size_t(i)], full.eigenvalues[size_t(i)],
                            1e-9 * full.eigenvalues[0]);
            for (int i = 0; i < k; ++i) {
                EXPECT_LT((lead.basis.row(i) - full.basis.row(i)).cwiseAbs().maxCoeff(), 1e-5)
                    << "component " << i;
                EXPECT_LT((lead.scores.col(i) - full.scores.col(i)).cwiseAbs().maxCoeff(),
                          1e-5 * std::sqrt(full.eigenvalues[0]));
            }
            // Orthonormal, and the error with k components is the total minus the kept ones.
            Eigen::MatrixXd b = lead.basis.cast<double>();
            EXPECT_LT((b * b.transpose() - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-5);
            double kept = 0;
            for (double e : lead.eigenvalues)
                kept += e;
            auto [sq, worst] = reconstructionError(d, lead, k);
            EXPECT_NEAR(sq, lead.totalEnergy - kept, 1e-4 * (lead.totalEnergy - kept) + 1e-11 * rawEnergy(d));
            BlockPca again = solver.leading(k);
            EXPECT_EQ(again.basis, lead.basis); // deterministic start block
        }
    }
}

TEST(CellPca, LeadingSolverHandlesRankDeficiencyAndFlatSpectra) {
    // Rank 2 asked for 8: only 2 come back.
    Data r2 = lowRank(200, 64, 2, 1.0, 0.5, 21, 0.5);
    BlockPcaSolver s2(r2.x.data(), r2.views, r2.values);
    BlockPca p = s2.leading(8);
    EXPECT_EQ(p.eigenvalues.size(), 2u);
    EXPECT_EQ(p.basis.rows(), 2);
    auto [sq, worst] = reconstructionError(r2, p, 2);
    EXPECT_LE(worst, 1e-5 * maxAbs(r2));
    // White noise: no gap, slow convergence; whatever path it takes, the invariants hold.
    Data noise = lowRank(400, 100, 100, 1.0, 0.0, 22, 1.0);
    BlockPcaSolver sn(noise.x.data(), noise.views, noise.values);
    BlockPca q = sn.leading(4);
    ASSERT_EQ(q.basis.rows(), 4);
    BlockPca f = sn.full(4);
    for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(q.eigenvalues[size_t(i)], f.eigenvalues[size_t(i)], 1e-8 * f.eigenvalues[0]);
    Eigen::MatrixXd b = q.basis.cast<double>();
    EXPECT_LT((b * b.transpose() - Eigen::MatrixXd::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(CellPca, ExactlyDegenerateEigenvaluesStillGiveAValidBasis) {
    // Views on a circle in the plane of two orthogonal patterns: both components have scatter
    // V / 2 exactly, so any rotation of the pair is an eigenbasis. The invariants must hold.
    const int views = 48, values = 64;
    Data d{views, values, std::vector<float>(size_t(views) * size_t(values))};
    for (int v = 0; v < views; ++v) {
        const double t = 2 * 3.14159265358979 * v / views;
        for (int j = 0; j < values; ++j) {
            const double u1 = (j % 2 == 0 ? 1.0 : -1.0) / 8.0,
                         u2 = (j < 32 ? 1.0 : -1.0) / 8.0; // orthonormal
            d.x[size_t(v) * size_t(values) + size_t(j)] =
                float(0.5 + std::cos(t) * u1 + std::sin(t) * u2 + 0.01 * (j % 3) * std::cos(3 * t));
        }
    }
    for (GramSide side : {GramSide::Views, GramSide::Values}) {
        BlockPca p = computeBlockPca(d.x.data(), views, values, 64, side);
        expectInvariants(d, p, 64);
        ASSERT_GE(p.eigenvalues.size(), 3u);
        EXPECT_NEAR(p.eigenvalues[0], views / 2.0, 1e-4 * views);
        EXPECT_NEAR(p.eigenvalues[1], views / 2.0, 1e-4 * views);
        BlockPca again = computeBlockPca(d.x.data(), views, values, 64, side);
        EXPECT_EQ(again.basis, p.basis);
    }
}
