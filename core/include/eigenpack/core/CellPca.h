// PCA of one block over all views: the eigen-images of the paper's cell eigenspace.
// Input is a views x values row-major float matrix (see gatherBlock); nothing is kept.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace eigenpack {

struct BlockPca {
    // Every eigenvalue above the rank tolerance, descending, as scatter: the sum over views
    // of squared scores (not divided by the view count). Its size is the numerical rank.
    std::vector<double> eigenvalues;
    Eigen::VectorXf mean;      // values: mean over views
    Eigen::MatrixXf basis;     // min(kMax, rank) x values, orthonormal rows, descending eigenvalue
    Eigen::MatrixXf scores;    // views x basis.rows(): (x_view - mean) . basis_i
    double totalEnergy = 0;    // sum over views and values of (x - mean)^2 = sum of all eigenvalues
    int leadingIterations = 0; // subspace iterations BlockPcaSolver::leading took; 0: the full solver ran
};

// Which Gram matrix to diagonalise. Auto picks the smaller side; the others exist for tests
// and benchmarks (both sides give the same result up to rounding).
enum class GramSide { Auto, Views, Values };

// Centres the data (mean in double), forms the Gram matrix of the chosen side in double,
// diagonalises it (Eigen::SelfAdjointEigenSolver), drops eigenvalues at or below
// kRankTolerance * size * largest, and keeps min(kMax, rank) components. On the views side the
// basis is recovered as X^T u / sqrt(lambda) and re-orthonormalised. Each basis row's
// largest-magnitude entry (first on ties) is made positive, so results are deterministic.
// Throws Error when views < 1, values < 1 or kMax < 0.
BlockPca computeBlockPca(const float* data, int views, int values, int kMax, GramSide side = GramSide::Auto);

// One block's centred data and Gram matrix, formed once, solved one or more times (the bake
// widens the leading solve until the explained-variance target is met). Holds copies; the
// input pointer is not kept.
class BlockPcaSolver {
  public:
    // Throws Error like computeBlockPca.
    BlockPcaSolver(const float* data, int views, int values, GramSide side = GramSide::Auto);

    double totalEnergy() const { return mTotalEnergy; }
    int gramSize() const { return int(mGram.rows()); }

    // Full eigensolver, as computeBlockPca.
    BlockPca full(int kMax) const;
    // Only the leading min(kMax, rank) eigenpairs, by block subspace iteration with
    // Rayleigh-Ritz on the Gram matrix (Saad, "Numerical Methods for Large Eigenvalue
    // Problems", ch. 5), iterated until every kept Ritz pair's residual is below
    // kLeadingTolerance * lambdaMax; falls back to full() when that takes more than
    // kLeadingMaxIterations. eigenvalues then holds only the kept ones (Ritz values).
    BlockPca leading(int kMax) const;
    // Whether leading(kMax) is expected to beat full(kMax): its block is well below the Gram size.
    bool leadingPays(int kMax) const;

  private:
    BlockPca fromEigenpairs(const Eigen::VectorXd& lambdaDescending, const Eigen::MatrixXd& vectors,
                            int kMax) const;

    Eigen::MatrixXd mCentred; // views x values
    Eigen::RowVectorXd mMean;
    Eigen::MatrixXd mGram; // lower triangle only
    double mTotalEnergy = 0;
    bool mViewsSide = false;
};

inline constexpr double kLeadingTolerance = 1e-10;
inline constexpr int kLeadingMaxIterations = 60;

// Eigenvalues at or below kRankTolerance * gramSize * lambdaMax are treated as zero: double
// rounding in the Gram matrix and the solver leaves noise of order 1e-16 * gramSize * lambdaMax.
inline constexpr double kRankTolerance = 1e-14;

} // namespace eigenpack
