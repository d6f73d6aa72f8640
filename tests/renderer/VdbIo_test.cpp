// OpenVDB: .vdb files written with OpenVDB's own writer.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <fstream>
#include <gtest/gtest.h>

#ifdef EIGENPACK_WITH_OPENVDB
#include "VdbTestGrid.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#endif

using namespace eigenpack;
namespace fs = std::filesystem;
using eigenpack::test::expectErrorContaining;

#ifndef EIGENPACK_WITH_OPENVDB

TEST(VdbIo, BuiltWithout) {
    expectErrorContaining([] { loadVolume("smoke.vdb"); }, {"smoke.vdb", "no OpenVDB support"});
}

#else

namespace {

fs::path writeVdb(const fs::path& path, const openvdb::GridPtrVec& grids) {
    openvdb::initialize();
    openvdb::io::File f(path.string());
    f.write(grids);
    f.close();
    return path;
}

double rawAt(const Volume& v, int x, int y, int z) {
    return v.sourceRange[0] + v.at(x, y, z) * (v.sourceRange[1] - v.sourceRange[0]);
}

} // namespace

TEST(VdbIo, DensityByDefaultActiveBoxAndSpacing) {
    fs::path dir = test::tempDir();
    openvdb::Vec3SGrid::Ptr vel = openvdb::Vec3SGrid::create();
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    fs::path f = writeVdb(dir / "smoke.vdb", {test::smokeGrid("temperature", {0, 0, 0}, {2, 2, 2}, 1), vel,
                                              test::smokeGrid("density", {-3, 5, 7}, {4, 3, 5}, 0.25)});
    Volume v = loadVolume(f);
    ASSERT_EQ(v.dims, (std::array<int, 3>{4, 3, 5}));
    EXPECT_FLOAT_EQ(v.spacing[0], 0.25f);
    EXPECT_FLOAT_EQ(v.spacing[1], 0.5f);
    EXPECT_FLOAT_EQ(v.spacing[2], 0.125f);
    for (int z = 0; z < 5; ++z)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 4; ++x)
                ASSERT_NEAR(rawAt(v, x, y, z), (x == 1 && y == 1 && z == 1) ? 0.0 : 1 + x + 10 * y + 100 * z,
                            1e-3);
    EXPECT_EQ(v.sourceRange[0], 0); // the background voxel
    EXPECT_EQ(v.name, "smoke");

    VolumeLoadOptions opt;
    opt.grid = "temperature";
    Volume t = loadVolume(f, opt);
    EXPECT_EQ(t.dims, (std::array<int, 3>{2, 2, 2}));
    EXPECT_EQ(t.name, "smoke:temperature");
}

TEST(VdbIo, TheOnlyFloatGridWithoutDensity) {
    fs::path dir = test::tempDir();
    fs::path f = writeVdb(dir / "fire.vdb", {test::smokeGrid("heat", {0, 0, 0}, {3, 2, 2}, 1)});
    EXPECT_EQ(loadOpenVdb(f).dims, (std::array<int, 3>{3, 2, 2}));
}

TEST(VdbIoErrors, MissingGridNonFloatGridBoxBeyondTheBound) {
    fs::path dir = test::tempDir();
    openvdb::Vec3SGrid::Ptr vel = openvdb::Vec3SGrid::create();
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    fs::path f = writeVdb(dir / "smoke.vdb", {test::smokeGrid("density", {0, 0, 0}, {20, 20, 20}, 1), vel});
    VolumeLoadOptions opt;
    opt.grid = "flames";
    expectErrorContaining([&] { loadVolume(f, opt); },
                          {f.string(), "no grid named 'flames'", "density (float)", "vel (vec3s)"});
    opt.grid = "vel";
    expectErrorContaining([&] { loadVolume(f, opt); }, {f.string(), "grid 'vel' holds vec3s values"});
    opt.grid = "";
    opt.maxDenseBytes = 20 * 20 * 20 * 4 - 1;
    expectErrorContaining([&] { loadVolume(f, opt); }, {f.string(), "beyond the bound"});
    opt.maxDenseBytes = 20 * 20 * 20 * 4;
    EXPECT_EQ(loadVolume(f, opt).voxelCount(), 8000u);

    fs::path two = writeVdb(dir / "two.vdb", {test::smokeGrid("a", {0, 0, 0}, {2, 2, 2}, 1),
                                              test::smokeGrid("b", {0, 0, 0}, {2, 2, 2}, 1)});
    expectErrorContaining([&] { loadVolume(two); }, {two.string(), "no grid named 'density'", "--grid"});
    openvdb::FloatGrid::Ptr none = openvdb::FloatGrid::create(0.0f);
    none->setName("density");
    fs::path inactive = writeVdb(dir / "inactive.vdb", {none});
    expectErrorContaining([&] { loadVolume(inactive); }, {inactive.string(), "no active voxels"});
    fs::path junk = dir / "junk.vdb";
    std::ofstream(junk) << "not a vdb file at all";
    expectErrorContaining([&] { loadVolume(junk); }, {junk.string(), "cannot read OpenVDB file"});
    expectErrorContaining([&] { loadVolume(dir / "missing.vdb"); }, {"missing.vdb", "does not exist"});
}

#endif
