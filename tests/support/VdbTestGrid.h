// A smoke-like OpenVDB grid for the tests and the fuzz seeds (tests/renderer/VdbIo_test.cpp,
// tests/fuzz/write_volume_seeds.cpp): active voxels in the box [lo, lo + size), value
// 1 + x + 10 y + 100 z of the box-relative index, one voxel (1, 1, 1) left inactive (it reads as
// the background), a linear transform of `voxel` pre-scaled by (1, 2, 0.5).
#pragma once

#include <openvdb/openvdb.h>
#include <string>

namespace eigenpack::test {

inline openvdb::FloatGrid::Ptr smokeGrid(const std::string& name, openvdb::Coord lo, openvdb::Coord size,
                                         double voxel) {
    openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(0.0f);
    g->setName(name);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto acc = g->getAccessor();
    for (int z = 0; z < size.z(); ++z)
        for (int y = 0; y < size.y(); ++y)
            for (int x = 0; x < size.x(); ++x)
                if (!(x == 1 && y == 1 && z == 1))
                    acc.setValue(lo + openvdb::Coord(x, y, z), float(1 + x + 10 * y + 100 * z));
    openvdb::math::Transform::Ptr t = openvdb::math::Transform::createLinearTransform(voxel);
    t->preScale(openvdb::Vec3d(1, 2, 0.5));
    g->setTransform(t);
    return g;
}

} // namespace eigenpack::test
