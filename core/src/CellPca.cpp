// Per-block PCA through the Gram matrix of the smaller side (the "snapshot" method of
// Sirovich 1987 when views < values): for centred data X (views x values),
//   values side:  X^T X v = lambda v, basis = v, scores = X v;
//   views side:   X X^T u = lambda u, basis = X^T u / sqrt(lambda), scores = X basis.
// Both share the nonzero spectrum, which is the scatter (sum over views of squared scores).
// Everything after the float input is double: the Gram matrix squares the condition number,
// so float accumulation would lose the small eigenvalues the explained-variance budget needs.
#include "eigenpack/core/CellPca.h"

#include "eigenpack/player/Error.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace eigenpack {

namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Modified Gram-Schmidt over the rows, run twice ("twice is enough", Giraud et al. 2005):
// the dual recovery X^T u / sqrt(lambda) loses orthogonality like eps * lambdaMax / lambda.
void orthonormaliseRows(Eigen::MatrixXd& b) {
    for (int pass = 0; pass < 2; ++pass) {
        for (Eigen::Index i = 0; i < b.rows(); ++i) {
            for (Eigen::Index j = 0; j < i; ++j)
                b.row(i) -= b.row(i).dot(b.row(j)) * b.row(j);
            double norm = b.row(i).norm();
            if (norm > 0) b.row(i) /= norm;
        }
    }
}

// Orthonormal basis of the columns (thin Q of a Householder QR).
Eigen::MatrixXd orthonormalColumns(const Eigen::MatrixXd& y) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
    return qr.householderQ() * Eigen::MatrixXd::Identity(y.rows(), y.cols());
}

// A fixed, platform-independent start block (splitmix64), so leading() is deterministic.
Eigen::MatrixXd startBlock(Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd m(rows, cols);
    uint64_t state = 0x9e3779b97f4a7c15ull;
    for (Eigen::Index i = 0; i < m.size(); ++i) {
        uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        z ^= z >> 31;
        m.data()[i] = double(z >> 11) * 0x1.0p-53 * 2.0 - 1.0;
    }
    return m;
}

// The subspace-iteration block: the kept components plus as many guards (at least 8), which
// speeds convergence of the kept ones from (lambda_b+1 / lambda_i) per step.
Eigen::Index leadingBlockSize(int kMax, Eigen::Index n) {
    return std::min<Eigen::Index>(n, Eigen::Index(kMax) + std::max(kMax, 8));
}

} // namespace

BlockPcaSolver::BlockPcaSolver(const float* data, int views, int values, GramSide side) {
    if (views < 1 || values < 1) {
        std::string m = "cell PCA: need at least one view and one value, got ";
        m.append(std::to_string(views)).append(" x ").append(std::to_string(values));
        throw Error(m);
    }
    if (data == nullptr) throw Error("cell PCA: no data");
    Eigen::Map<const RowMatrixXf> input(data, views, values);
    mCentred = input.cast<double>();
    mMean = mCentred.colwise().mean();
    mCentred.rowwise() -= mMean;
    mTotalEnergy = mCentred.squaredNorm();
    mViewsSide = side == GramSide::Views || (side == GramSide::Auto && views <= values);
    const Eigen::Index n = mViewsSide ? views : values;
    mGram = Eigen::MatrixXd::Zero(n, n);
    // Only the lower triangle is formed; the solvers read only that.
    if (mViewsSide)
        mGram.selfadjointView<Eigen::Lower>().rankUpdate(mCentred);
    else
        mGram.selfadjointView<Eigen::Lower>().rankUpdate(mCentred.transpose());
}

BlockPca BlockPcaSolver::fromEigenpairs(const Eigen::VectorXd& lambda, const Eigen::MatrixXd& vectors,
                                        int kMax) const {
    BlockPca out;
    out.mean = mMean.transpose().cast<float>();
    out.totalEnergy = mTotalEnergy;
    const Eigen::Index n = mGram.rows();
    const double lambdaMax = lambda.size() > 0 ? lambda(0) : 0.0;
    const double tolerance = kRankTolerance * double(n) * lambdaMax;
    for (Eigen::Index i = 0; i < lambda.size() && lambda(i) > tolerance && lambda(i) > 0; ++i)
        out.eigenvalues.push_back(lambda(i));

    const Eigen::Index values = mCentred.cols();
    const Eigen::Index kept = std::min<Eigen::Index>(kMax, Eigen::Index(out.eigenvalues.size()));
    Eigen::MatrixXd basis(kept, values);
    for (Eigen::Index i = 0; i < kept; ++i) {
        if (mViewsSide)
            basis.row(i) = (vectors.col(i).transpose() * mCentred) / std::sqrt(out.eigenvalues[size_t(i)]);
        else
            basis.row(i) = vectors.col(i).transpose();
    }
    if (mViewsSide) orthonormaliseRows(basis);

    // Deterministic signs: each row's largest-magnitude entry (first on ties) is positive.
    for (Eigen::Index i = 0; i < kept; ++i) {
        Eigen::Index at = 0;
        for (Eigen::Index j = 1; j < values; ++j)
            if (std::abs(basis(i, j)) > std::abs(basis(i, at))) at = j;
        if (basis(i, at) < 0) basis.row(i) *= -1.0;
    }
    out.basis = basis.cast<float>();
    out.scores = (mCentred * basis.transpose()).cast<float>();
    return out;
}

BlockPca BlockPcaSolver::full(int kMax) const {
    if (kMax < 0) throw Error("cell PCA: kMax must not be negative, got " + std::to_string(kMax));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(mGram, Eigen::ComputeEigenvectors);
    if (solver.info() != Eigen::Success) throw Error("cell PCA: the eigen solver did not converge");
    // Eigen sorts ascending; the model wants descending.
    return fromEigenpairs(solver.eigenvalues().reverse(), solver.eigenvectors().rowwise().reverse(), kMax);
}

bool BlockPcaSolver::leadingPays(int kMax) const {
    return 4 * leadingBlockSize(kMax, mGram.rows()) <= mGram.rows();
}

BlockPca BlockPcaSolver::leading(int kMax) const {
    if (kMax < 0) throw Error("cell PCA: kMax must not be negative, got " + std::to_string(kMax));
    const Eigen::Index n = mGram.rows();
    const Eigen::Index b = leadingBlockSize(kMax, n);
    if (kMax == 0 || b >= n) return full(kMax);
    const auto gram = mGram.selfadjointView<Eigen::Lower>();
    Eigen::MatrixXd q = orthonormalColumns(startBlock(n, b));
    for (int iteration = 0; iteration < kLeadingMaxIterations; ++iteration) {
        Eigen::MatrixXd y = gram * q;
        // Rayleigh-Ritz on span(q): T = q^T G q, Ritz pairs (theta, q w).
        Eigen::MatrixXd t = q.transpose() * y;
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> small(0.5 * (t + t.transpose()));
        if (small.info() != Eigen::Success) break;
        Eigen::VectorXd theta = small.eigenvalues().reverse();
        Eigen::MatrixXd w = small.eigenvectors().rowwise().reverse();
        Eigen::MatrixXd ritz = q * w, gRitz = y * w;
        const double top = std::max(theta(0), 0.0);
        bool converged = true;
        for (Eigen::Index i = 0; i < kMax && converged; ++i)
            converged = (gRitz.col(i) - theta(i) * ritz.col(i)).norm() <= kLeadingTolerance * top;
        if (converged) {
            BlockPca out = fromEigenpairs(theta.head(kMax), ritz.leftCols(kMax), kMax);
            out.leadingIterations = iteration + 1;
            return out;
        }
        q = orthonormalColumns(gRitz);
    }
    return full(kMax);
}

BlockPca computeBlockPca(const float* data, int views, int values, int kMax, GramSide side) {
    if (kMax < 0) throw Error("cell PCA: kMax must not be negative, got " + std::to_string(kMax));
    return BlockPcaSolver(data, views, values, side).full(kMax);
}

} // namespace eigenpack
