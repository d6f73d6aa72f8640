// The Rayleigh-Ritz step of the GPU PCA on the host (plain C++, Eigen): the b x b projected
// matrices are small beside the data, so they are downloaded, solved in double and uploaded.
// Not a public header.
#pragma once

namespace eigenpack::detail {

// t: blocks column-major b x b matrices (symmetric up to rounding: the mean of T and T^T is
// solved). On return t holds each block's eigenvectors as columns and w (blocks x b) its
// eigenvalues, both in ascending order (cuSOLVER's syevj convention).
void ritzOnHost(float* t, int blocks, int b, float* w);

} // namespace eigenpack::detail
