// Per-block PCA through the Gram matrix of the smaller side (the "snapshot" method of
// Sirovich 1987 when views < values): for centred data X (views x values),
//   values side:  X^T X v = lambda v, basis = v, scores = X v;
//   views side:   X X^T u = lambda u, basis = X^T u / sqrt(lambda), scores = X basis.
// Both share the nonzero spectrum, which is the scatter (sum over views of squared scores).
// Everything after the float input is double: the Gram matrix squares the condition number,
// so float accumulation would lose the small eigenvalues the explained-variance budget needs.
#include "eigenpack/CellPca.h"

#include "eigenpack/Error.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

namespace eigenpack {

namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Modified Gram-Schmidt over the rows, run twice ("twice is enough", Giraud et al. 2005):
// the dual recovery X^T u / sqrt(lambda) loses orthogonality like eps * lambdaMax / lambda.
void orthonormaliseRows(Eigen::MatrixXd& b) {
    for (int pass = 0; pass < 2; ++pass) {
        for (Eigen::Index i = 0; i < b.rows(); ++i) {
            for (Eigen::Index j = 0; j < i; ++j) b.row(i) -= b.row(i).dot(b.row(j)) * b.row(j);
            double norm = b.row(i).norm();
            if (norm > 0) b.row(i) /= norm;
        }
    }
}

} // namespace

BlockPca computeBlockPca(const float* data, int views, int values, int kMax, GramSide side) {
    if (views < 1 || values < 1) {
        std::string m = "cell PCA: need at least one view and one value, got ";
        m.append(std::to_string(views)).append(" x ").append(std::to_string(values));
        throw Error(m);
    }
    if (kMax < 0) throw Error("cell PCA: kMax must not be negative, got " + std::to_string(kMax));
    if (data == nullptr) throw Error("cell PCA: no data");

    Eigen::Map<const RowMatrixXf> input(data, views, values);
    Eigen::MatrixXd x = input.cast<double>();
    Eigen::RowVectorXd mean = x.colwise().mean();
    x.rowwise() -= mean;

    BlockPca out;
    out.mean = mean.transpose().cast<float>();
    out.totalEnergy = x.squaredNorm();

    const bool viewsSide = side == GramSide::Views || (side == GramSide::Auto && views <= values);
    const Eigen::Index n = viewsSide ? views : values;
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n, n);
    // Only the lower triangle is formed; SelfAdjointEigenSolver reads only that.
    if (viewsSide)
        gram.selfadjointView<Eigen::Lower>().rankUpdate(x);
    else
        gram.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());

    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(gram, Eigen::ComputeEigenvectors);
    if (solver.info() != Eigen::Success) throw Error("cell PCA: the eigen solver did not converge");
    const Eigen::VectorXd& lambda = solver.eigenvalues(); // ascending
    const double lambdaMax = lambda(n - 1);
    const double tolerance = kRankTolerance * double(n) * lambdaMax;
    for (Eigen::Index i = n - 1; i >= 0 && lambda(i) > tolerance && lambda(i) > 0; --i)
        out.eigenvalues.push_back(lambda(i));

    const Eigen::Index rank = Eigen::Index(out.eigenvalues.size());
    const Eigen::Index kept = std::min<Eigen::Index>(kMax, rank);
    Eigen::MatrixXd basis(kept, values);
    for (Eigen::Index i = 0; i < kept; ++i) {
        auto vec = solver.eigenvectors().col(n - 1 - i);
        if (viewsSide)
            basis.row(i) = (vec.transpose() * x) / std::sqrt(out.eigenvalues[size_t(i)]);
        else
            basis.row(i) = vec.transpose();
    }
    if (viewsSide) orthonormaliseRows(basis);

    // Deterministic signs: each row's largest-magnitude entry (first on ties) is positive.
    for (Eigen::Index i = 0; i < kept; ++i) {
        Eigen::Index at = 0;
        for (Eigen::Index j = 1; j < values; ++j)
            if (std::abs(basis(i, j)) > std::abs(basis(i, at))) at = j;
        if (basis(i, at) < 0) basis.row(i) *= -1.0;
    }

    out.basis = basis.cast<float>();
    out.scores = (x * basis.transpose()).cast<float>();
    return out;
}

} // namespace eigenpack
