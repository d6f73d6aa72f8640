#include "RitzHost.h"

#include "eigenpack/core/ParallelFor.h"

#include <Eigen/Eigenvalues>

namespace eigenpack::detail {

void ritzOnHost(float* t, int blocks, int b, float* w) {
    parallelFor(size_t(blocks), [&](size_t blk, int) {
        float* m = t + blk * size_t(b) * size_t(b);
        Eigen::MatrixXd a(b, b);
        for (int c = 0; c < b; ++c)
            for (int r = 0; r < b; ++r)
                a(r, c) = 0.5 * (double(m[size_t(c) * size_t(b) + size_t(r)]) +
                                 double(m[size_t(r) * size_t(b) + size_t(c)]));
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(a);
        for (int c = 0; c < b; ++c) {
            w[blk * size_t(b) + size_t(c)] = float(solver.eigenvalues()(c));
            for (int r = 0; r < b; ++r)
                m[size_t(c) * size_t(b) + size_t(r)] = float(solver.eigenvectors()(r, c));
        }
    });
}

} // namespace eigenpack::detail
