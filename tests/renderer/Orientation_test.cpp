#include "eigenpack/renderer/Orientation.h"

#include <algorithm>
#include <gtest/gtest.h>

using namespace eigenpack;

namespace {

Volume ramp(int nx, int ny, int nz) {
    Volume v;
    v.dims = {nx, ny, nz};
    v.spacing = {1, 2, 3};
    v.data.resize(v.voxelCount());
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x)
                v.data[(size_t(z) * ny + y) * nx + x] = float(x + 10 * y + 100 * z);
    return v;
}

} // namespace

TEST(Orientation, PlusZBecomesUpWithoutMirroring) {
    Volume v = ramp(4, 3, 2);
    Volume r = reorientUp(v, UpAxis::PlusZ);
    EXPECT_EQ(r.dims, (std::array<int, 3>{4, 2, 3}));
    EXPECT_EQ(r.spacing, (std::array<float, 3>{1, 3, 2}));
    // y' = z, z' = -y: the new voxel (x, y', z') reads old (x, y = ny-1-z', z = y').
    for (int z = 0; z < 3; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 4; ++x)
                EXPECT_EQ(r.at(x, y, z), v.at(x, 3 - 1 - z, y));
}

TEST(Orientation, EveryMappingIsAPermutationOfTheValues) {
    Volume v = ramp(5, 4, 3);
    for (UpAxis a :
         {UpAxis::PlusY, UpAxis::MinusY, UpAxis::PlusZ, UpAxis::MinusZ, UpAxis::PlusX, UpAxis::MinusX}) {
        Volume r = reorientUp(v, a);
        EXPECT_EQ(r.voxelCount(), v.voxelCount()) << toString(a);
        std::vector<float> a1 = v.data, a2 = r.data;
        std::sort(a1.begin(), a1.end());
        std::sort(a2.begin(), a2.end());
        EXPECT_EQ(a1, a2) << toString(a);
        EXPECT_EQ(upAxisFromName(toString(a)), a);
    }
    // +z up and -z up are the same turn in opposite directions: their corners swap.
    Volume p = reorientUp(v, UpAxis::PlusZ), m = reorientUp(v, UpAxis::MinusZ);
    EXPECT_EQ(p.at(0, 0, 0), m.at(0, p.dims[1] - 1, p.dims[2] - 1));
    EXPECT_FALSE(upAxisFromName("up").has_value());
}
