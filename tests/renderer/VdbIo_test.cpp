// OpenVDB: .vdb files written with OpenVDB's own writer.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <cstring>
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

std::string readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}
void writeBytes(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
}
template <class T> T getAt(const std::string& bytes, size_t pos) {
    T v{};
    std::memcpy(&v, bytes.data() + pos, sizeof v);
    return v;
}
template <class T> void putAt(std::string& bytes, size_t pos, T v) {
    std::memcpy(bytes.data() + pos, &v, sizeof v);
}

// A .vdb with one file metadata entry ("creator" = "test") and one grid "density", in the
// given compression (openvdb::io::COMPRESS_*). OpenVDB never zips a fog volume's values
// (Archive::setGridCompression): `fog` false writes the grid as of unknown class.
fs::path writeSmoke(const fs::path& path, uint32_t compression, bool fog = false) {
    openvdb::initialize();
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("test"));
    openvdb::FloatGrid::Ptr g = test::smokeGrid("density", {0, 0, 0}, {5, 4, 3}, 1);
    if (!fog) g->setGridClass(openvdb::GRID_UNKNOWN);
    openvdb::io::File f(path.string());
    f.setCompression(compression);
    f.write({g}, meta);
    f.close();
    return path;
}

// Where the fields of writeSmoke's file lie: the layout the reader's structural check walks
// (header 57 bytes, then the file metadata), found from the names it holds.
struct SmokeLayout {
    size_t metaCount = 57, firstNameLength = 61, gridCount = 0, descriptor = 0, gridPos = 0, blockPos = 0,
           endPos = 0;
};
SmokeLayout smokeLayout(const std::string& b) {
    SmokeLayout l;
    const std::string density = std::string("\x07\0\0\0density", 11);
    l.descriptor = b.find(density);
    l.gridCount = l.descriptor - 4;
    // unique name, type name, instance parent (empty), then three int64 offsets
    const size_t typeLength = l.descriptor + 11;
    const size_t parent = typeLength + 4 + getAt<uint32_t>(b, typeLength);
    const size_t offsets = parent + 4 + getAt<uint32_t>(b, parent);
    l.gridPos = offsets;
    l.blockPos = offsets + 8;
    l.endPos = offsets + 16;
    return l;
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
    expectErrorContaining([&] { loadVolume(junk); }, {junk.string(), "not an OpenVDB file"});
    expectErrorContaining([&] { loadVolume(dir / "missing.vdb"); }, {"missing.vdb", "does not exist"});
}

// OpenVDB's readGrid(name) takes the first descriptor of that grid name (unique suffixes
// stripped): with a vec3s grid named "density" before the float one, the tree OpenVDB would read
// is the vec3s one, which the structural check never walked, so the load is refused.
TEST(VdbIoErrors, ADuplicateGridNameIsRefusedWhenAnyOfItsTreesIsNotFloat) {
    fs::path dir = test::tempDir();
    openvdb::Vec3SGrid::Ptr vel = openvdb::Vec3SGrid::create();
    vel->setName("density");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    fs::path f = writeVdb(dir / "dup.vdb", {vel, test::smokeGrid("density", {0, 0, 0}, {4, 4, 4}, 1)});
    expectErrorContaining([&] { loadVolume(f); }, {f.string(), "grid 'density' is stored as a", "vec3s"});
    // Two float grids of one name: every tree was walked, the file loads.
    fs::path floats = writeVdb(dir / "floats.vdb", {test::smokeGrid("density", {0, 0, 0}, {4, 4, 4}, 1),
                                                    test::smokeGrid("density", {0, 0, 0}, {2, 2, 2}, 1)});
    EXPECT_GT(loadVolume(floats).voxelCount(), 0u);
}

// Files OpenVDB writes pass the structural check whatever their compression, half floats,
// instancing (a grid sharing another's tree) and transform.
TEST(VdbIo, EveryCompressionHalfFloatsInstancesAndTransformsPassTheCheck) {
    fs::path dir = test::tempDir();
    using namespace openvdb::io;
    for (uint32_t c : {uint32_t(COMPRESS_NONE), uint32_t(COMPRESS_ZIP), uint32_t(COMPRESS_ACTIVE_MASK),
                       uint32_t(COMPRESS_BLOSC), uint32_t(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK),
                       uint32_t(COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK)}) {
        for (bool fog : {false, true}) {
            fs::path f = writeSmoke(dir / ("c" + std::to_string(c) + (fog ? "-fog" : "") + ".vdb"), c, fog);
            EXPECT_EQ(loadOpenVdb(f).dims, (std::array<int, 3>{5, 4, 3})) << c;
        }
    }
    openvdb::FloatGrid::Ptr half = test::smokeGrid("density", {-40, 3, 9}, {30, 20, 10}, 0.5);
    half->setSaveFloatAsHalf(true);
    EXPECT_EQ(loadOpenVdb(writeVdb(dir / "half.vdb", {half})).dims, (std::array<int, 3>{30, 20, 10}));

    openvdb::FloatGrid::Ptr parent = test::smokeGrid("heat", {0, 0, 0}, {3, 3, 3}, 1);
    openvdb::FloatGrid::Ptr instance = parent->copy(); // shares the tree: written as an instance
    instance->setName("density");
    fs::path shared = writeVdb(dir / "instance.vdb", {parent, instance});
    EXPECT_EQ(loadOpenVdb(shared).dims, (std::array<int, 3>{3, 3, 3}));

    openvdb::FloatGrid::Ptr affine = test::smokeGrid("density", {0, 0, 0}, {2, 3, 4}, 1);
    openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
    m.preRotate(openvdb::math::Y_AXIS, 0.3);
    affine->setTransform(openvdb::math::Transform::createLinearTransform(m));
    EXPECT_EQ(loadOpenVdb(writeVdb(dir / "affine.vdb", {affine})).dims, (std::array<int, 3>{2, 3, 4}));

    openvdb::FloatGrid::Ptr frustum = test::smokeGrid("density", {0, 0, 0}, {2, 2, 2}, 1);
    frustum->setTransform(openvdb::math::Transform::createFrustumTransform(
        openvdb::BBoxd(openvdb::Vec3d(0), openvdb::Vec3d(10)), 0.5, 2, 1));
    fs::path fr = writeVdb(dir / "frustum.vdb", {frustum});
    // past the structural check, refused by the reader for its transform
    expectErrorContaining([&] { loadOpenVdb(fr); }, {fr.string(), "non-linear (frustum) transform"});
}

// Lengths, counts and offsets that the file's bytes cannot hold are errors naming the file and
// the field before OpenVDB sees them (it would allocate what they say).
TEST(VdbIoErrors, LengthsCountsAndOffsetsBeyondTheFile) {
    fs::path dir = test::tempDir();
    const fs::path valid =
        writeSmoke(dir / "valid.vdb", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
    const std::string good = readBytes(valid);
    const SmokeLayout l = smokeLayout(good);
    ASSERT_NE(l.descriptor, std::string::npos);
    ASSERT_EQ(getAt<uint32_t>(good, l.metaCount), 1u);
    ASSERT_EQ(getAt<uint32_t>(good, l.firstNameLength), 7u); // "creator"
    ASSERT_EQ(getAt<int32_t>(good, l.gridCount), 1);
    EXPECT_EQ(loadOpenVdb(valid).dims, (std::array<int, 3>{5, 4, 3}));
    const size_t size = good.size();

    auto corrupt = [&](const std::string& name, auto&& edit) {
        std::string b = good;
        edit(b);
        const fs::path f = dir / name;
        writeBytes(f, b);
        return f;
    };
    // The metadata entry's name length: the 1.9 GB string of the first fuzz finding.
    fs::path f =
        corrupt("name.vdb", [&](std::string& b) { putAt<uint32_t>(b, l.firstNameLength, 1912602624u); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "file metadata entry 0: a 1912602624-byte string, but only " +
                                           std::to_string(size - l.firstNameLength - 4) + " bytes are left"});
    // The metadata entry count.
    f = corrupt("metacount.vdb", [&](std::string& b) { putAt<uint32_t>(b, l.metaCount, 50000000u); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "file metadata: 50000000 entries, but only " +
                                           std::to_string(size - l.metaCount - 4) + " bytes are left"});
    // The grid count.
    f = corrupt("gridcount.vdb", [&](std::string& b) { putAt<int32_t>(b, l.gridCount, 2147483647); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "grid descriptors: 2147483647 grids, but only " +
                                           std::to_string(size - l.gridCount - 4) + " bytes are left"});
    // The grid type's length (the second fuzz finding).
    f = corrupt("type.vdb", [&](std::string& b) { putAt<uint32_t>(b, l.descriptor + 11, 1650419052u); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "grid 0 ('density') descriptor: a 1650419052-byte string"});
    // The end offset past the file's end, and a block offset before the grid offset.
    f = corrupt("end.vdb", [&](std::string& b) { putAt<int64_t>(b, l.endPos, int64_t(size) + 1); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "grid 0 ('density') descriptor: grid, block and end offsets",
                           std::to_string(size + 1), "are not in order"});
    f = corrupt("block.vdb",
                [&](std::string& b) { putAt<int64_t>(b, l.blockPos, getAt<int64_t>(b, l.gridPos) - 1); });
    expectErrorContaining([&] { loadOpenVdb(f); }, {f.string(), "are not in order"});
    // A block offset that is not where the topology ends (OpenVDB reads the buffers from there,
    // whatever the offset says).
    const int64_t blockAt = getAt<int64_t>(good, l.blockPos);
    f = corrupt("blockshift.vdb", [&](std::string& b) { putAt<int64_t>(b, l.blockPos, blockAt + 8); });
    expectErrorContaining([&] { loadOpenVdb(f); },
                          {f.string(), "grid 0 ('density') topology: the topology ends at byte " +
                                           std::to_string(blockAt) + ", but the block offset is " +
                                           std::to_string(blockAt + 8)});
    // The first leaf buffer's zip block size (a 64-byte value mask and a compression flag
    // before it): OpenVDB allocates it before reading.
    const size_t block = size_t(getAt<int64_t>(good, l.blockPos));
    const size_t end = size_t(getAt<int64_t>(good, l.endPos));
    ASSERT_EQ(good[block + 64], 0) << "no inactive values stored: the block size follows the flag";
    ASSERT_GT(getAt<int64_t>(good, block + 65), 0);
    f = corrupt("zip.vdb", [&](std::string& b) { putAt<int64_t>(b, block + 65, int64_t(1) << 40); });
    expectErrorContaining(
        [&] { loadOpenVdb(f); },
        {f.string(), "grid 0 ('density') leaf buffer 0: a 1099511627776-byte compressed block, "
                     "but only " +
                         std::to_string(end - block - 73) + " bytes are left"});
}

// Voxels beyond +-2^30 in index space: OpenVDB's dense copy would overflow int32 splitting the
// box; just inside, the grid loads.
TEST(VdbIoErrors, ActiveVoxelsBeyondTwoToTheThirty) {
    fs::path dir = test::tempDir();
    fs::path far = writeVdb(dir / "far.vdb", {test::smokeGrid("density", {0, 1 << 30, 0}, {2, 2, 2}, 1)});
    expectErrorContaining(
        [&] { loadOpenVdb(far); },
        {far.string(), "active voxels at index 1073741824 to 1073741825 on axis y", "beyond the +-2^30"});
    fs::path near = writeVdb(dir / "near.vdb",
                             {test::smokeGrid("density", {0, (1 << 30) - 2, -(1 << 30)}, {2, 2, 2}, 1)});
    EXPECT_EQ(loadOpenVdb(near).dims, (std::array<int, 3>{2, 2, 2}));
}

// A file cut anywhere is an error naming it (OpenVDB 10 leaks the node it was reading when a
// truncated tree makes it throw: the check stops such files first).
TEST(VdbIoErrors, TruncatedAnywhereIsAnError) {
    fs::path dir = test::tempDir();
    const std::string good = readBytes(
        writeSmoke(dir / "whole.vdb", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK));
    const fs::path f = dir / "cut.vdb";
    for (size_t n = 0; n < good.size(); n += 37) {
        writeBytes(f, good.substr(0, n));
        expectErrorContaining([&] { loadOpenVdb(f); }, {f.string()});
    }
}

// Every input the OpenVDB fuzzer found (tests/fuzz/regressions/fuzz_volume_vdb/) loads or is
// an Error naming the file; before the structural check the first two made OpenVDB allocate
// about 1.9 GB.
TEST(VdbIoErrors, FuzzRegressionsAreErrorsNotCrashes) {
    const fs::path dir = fs::path(EIGENPACK_SOURCE_DIR) / "tests/fuzz/regressions/fuzz_volume_vdb";
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    int inputs = 0, refused = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        const fs::path f = test::tempDir() / ("regression-" + std::to_string(inputs++) + ".vdb");
        writeBytes(f, readBytes(e.path()));
        VolumeLoadOptions options;
        options.maxDenseBytes = size_t(1) << 20; // as the harness reads them
        try {
            (void)loadOpenVdb(f, options);
        } catch (const Error& err) {
            ++refused;
            EXPECT_NE(std::string(err.what()).find(f.string()), std::string::npos)
                << e.path() << ": " << err.what();
        }
    }
    EXPECT_GE(inputs, 3);
    EXPECT_EQ(refused, inputs);
}

#endif
