#include "TestSupport.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <gtest/gtest.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>
#include <zlib.h>

using namespace eigenpack;
namespace fs = std::filesystem;

using eigenpack::test::expectErrorContaining;

namespace {

using Bytes = std::vector<std::byte>;

// Raw bytes of `values` stored as `type` in the given byte order.
Bytes encode(const std::vector<float>& values, VoxelType type, bool bigEndian) {
    Bytes out;
    auto put = [&](const void* p, size_t n) {
        const auto* b = static_cast<const std::byte*>(p);
        bool swap = bigEndian != (std::endian::native == std::endian::big);
        for (size_t i = 0; i < n; ++i)
            out.push_back(b[swap ? n - 1 - i : i]);
    };
    for (float v : values) {
        switch (type) {
        case VoxelType::UInt8: {
            auto x = uint8_t(v);
            put(&x, 1);
            break;
        }
        case VoxelType::UInt16: {
            auto x = uint16_t(v);
            put(&x, 2);
            break;
        }
        case VoxelType::Int16: {
            auto x = int16_t(v);
            put(&x, 2);
            break;
        }
        case VoxelType::Float32:
            put(&v, 4);
            break;
        }
    }
    return out;
}

void writeBytes(const fs::path& p, const Bytes& b) {
    writeFileAtomic(p, std::span<const std::byte>(b));
}
void writeText(const fs::path& p, const std::string& s) {
    writeFileAtomic(p, std::string_view(s));
}

fs::path writeRawJson(const fs::path& dir, const std::string& name, const nlohmann::json& header,
                      const Bytes& raw) {
    fs::path json = dir / (name + ".json");
    writeText(json, header.dump(1));
    writeBytes(dir / (name + ".raw"), raw);
    return json;
}

nlohmann::json sidecar(const std::string& name, std::array<int, 3> dims, const char* type,
                       const char* endian = "little", std::array<float, 3> spacing = {1, 1, 1}) {
    return {{"dims", dims},
            {"type", type},
            {"endian", endian},
            {"spacing", spacing},
            {"raw_file", name + ".raw"}};
}

std::vector<float> ramp(size_t n, float scale, float offset) {
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i)
        v[i] = std::round(float((i * 37) % 101) * scale + offset);
    return v;
}

// zlib (windowBits 15) or gzip (windowBits 31) stream of `raw`.
Bytes deflateBytes(const Bytes& raw, int windowBits) {
    z_stream zs{};
    EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, windowBits, 8, Z_DEFAULT_STRATEGY), Z_OK);
    Bytes out(deflateBound(&zs, uLong(raw.size())) + 64);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(raw.data()));
    zs.avail_in = uInt(raw.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    return out;
}

Bytes concat(const std::string& header, const Bytes& data) {
    Bytes out;
    for (char c : header)
        out.push_back(std::byte(c));
    out.insert(out.end(), data.begin(), data.end());
    return out;
}

const char* nrrdType(VoxelType t) {
    switch (t) {
    case VoxelType::UInt8:
        return "uchar";
    case VoxelType::UInt16:
        return "ushort";
    case VoxelType::Int16:
        return "short";
    case VoxelType::Float32:
        return "float";
    }
    return "?";
}

const char* metType(VoxelType t) {
    switch (t) {
    case VoxelType::UInt8:
        return "MET_UCHAR";
    case VoxelType::UInt16:
        return "MET_USHORT";
    case VoxelType::Int16:
        return "MET_SHORT";
    case VoxelType::Float32:
        return "MET_FLOAT";
    }
    return "?";
}

std::string dimsWords(std::array<int, 3> d) {
    return std::to_string(d[0]) + " " + std::to_string(d[1]) + " " + std::to_string(d[2]);
}

std::string spacingWords(std::array<float, 3> s) {
    std::string r;
    for (float v : s)
        r += std::to_string(v) + " ";
    return r;
}

std::string nrrdHeader(VoxelType type, std::array<int, 3> dims, bool big, const char* encoding,
                       const std::string& extra) {
    return "NRRD0004\n# a comment\ntype: " + std::string(nrrdType(type)) +
           "\ndimension: 3\nsizes: " + dimsWords(dims) + "\nendian: " + (big ? "big" : "little") +
           "\nencoding: " + encoding + "\nkey:=value pair\n" + extra;
}

std::string metaHeader(VoxelType type, std::array<int, 3> dims, std::array<float, 3> spacing, bool big,
                       bool compressed, const std::string& dataFile) {
    return "ObjectType = Image\nNDims = 3\nDimSize = " + dimsWords(dims) +
           "\nElementSpacing = " + spacingWords(spacing) +
           "\nBinaryData = True\nBinaryDataByteOrderMSB = " + (big ? "True" : "False") +
           "\nCompressedData = " + (compressed ? "True" : "False") + "\nElementType = " + metType(type) +
           "\nElementDataFile = " + dataFile + "\n";
}

uint64_t histogramSum(const Volume& v) {
    return std::accumulate(v.histogram.begin(), v.histogram.end(), uint64_t(0));
}

} // namespace

// ---- volumeFromValues ------------------------------------------------------------------------

TEST(VolumeFromValues, NormalisesThroughFullRangeByDefault) {
    std::vector<float> values(256);
    std::iota(values.begin(), values.end(), 0.0f);
    Volume v = volumeFromValues(values, {16, 4, 4}, {1, 2, 3}, VoxelType::UInt8, {}, "ramp");
    EXPECT_EQ(v.dims, (std::array<int, 3>{16, 4, 4}));
    EXPECT_EQ(v.spacing, (std::array<float, 3>{1, 2, 3}));
    EXPECT_EQ(v.name, "ramp");
    EXPECT_EQ(v.sourceType, VoxelType::UInt8);
    EXPECT_DOUBLE_EQ(v.sourceRange[0], 0);
    EXPECT_DOUBLE_EQ(v.sourceRange[1], 255);
    EXPECT_DOUBLE_EQ(v.window.low, 0);
    EXPECT_DOUBLE_EQ(v.window.high, 255);
    ASSERT_EQ(v.data.size(), 256u);
    for (size_t i = 0; i < 256; ++i)
        EXPECT_FLOAT_EQ(v.data[i], float(i) / 255.0f);
    // 256 distinct values over 256 bins of [0, 255]: all but the top bin get one, 255 joins 254's bin.
    ASSERT_EQ(v.histogram.size(), 256u);
    EXPECT_EQ(histogramSum(v), 256u);
    for (size_t b = 0; b < 254; ++b)
        EXPECT_EQ(v.histogram[b], 1u) << b;
    EXPECT_EQ(v.histogram[254] + v.histogram[255], 2u);
}

TEST(VolumeFromValues, ExplicitWindowClampsAndHistogramCountsEveryVoxel) {
    std::vector<float> values{-100, 0, 50, 100, 150, 1000, 75, 25};
    VolumeLoadOptions opt;
    opt.window = ValueWindow{0, 100};
    Volume v = volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::Int16, opt, "w");
    std::vector<float> expect{0, 0, 0.5f, 1, 1, 1, 0.75f, 0.25f};
    for (size_t i = 0; i < values.size(); ++i)
        EXPECT_FLOAT_EQ(v.data[i], expect[i]) << i;
    EXPECT_DOUBLE_EQ(v.sourceRange[0], -100);
    EXPECT_DOUBLE_EQ(v.sourceRange[1], 1000);
    EXPECT_EQ(histogramSum(v), 8u);
    EXPECT_EQ(v.histogram[0], 2u);   // -100 and 0
    EXPECT_EQ(v.histogram[255], 3u); // 100, 150, 1000
    EXPECT_EQ(v.histogram[128], 1u); // 50
    EXPECT_EQ(v.histogram[192], 1u); // 75
    EXPECT_EQ(v.histogram[64], 1u);  // 25
}

TEST(VolumeFromValues, ConstantVolumeMapsToZero) {
    std::vector<float> values(8, 7.0f);
    Volume v = volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::Float32, {}, "c");
    EXPECT_DOUBLE_EQ(v.window.low, 7);
    EXPECT_GT(v.window.high, v.window.low);
    for (float x : v.data)
        EXPECT_EQ(x, 0.0f);
    EXPECT_EQ(v.histogram[0], 8u);
}

TEST(VolumeFromValues, RejectsBadInput) {
    std::vector<float> values(8, 1.0f);
    expectErrorContaining(
        [&] {
            volumeFromValues(values, {2, 2, 3}, {1, 1, 1}, VoxelType::UInt8, {}, "n");
        },
        {"'n'", "8 values", "2x2x3"});
    expectErrorContaining(
        [&] {
            volumeFromValues(values, {2, 0, 4}, {1, 1, 1}, VoxelType::UInt8, {}, "n");
        },
        {"dims must be positive"});
    expectErrorContaining(
        [&] {
            volumeFromValues(values, {2, 2, 2}, {1, 0, 1}, VoxelType::UInt8, {}, "n");
        },
        {"spacing must be positive"});
    VolumeLoadOptions opt;
    opt.window = ValueWindow{5, 5};
    expectErrorContaining(
        [&] {
            volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::UInt8, opt, "n");
        },
        {"high > low"});
    values[3] = std::nanf("");
    values[5] = INFINITY;
    expectErrorContaining(
        [&] {
            volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::Float32, {}, "n");
        },
        {"2 NaN/Inf values", "voxel 3 = (1,1,0)"});
}

// ---- raw + JSON ------------------------------------------------------------------------------

TEST(RawJson, LoadsEveryTypeInBothByteOrders) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{5, 3, 2};
    struct Case {
        VoxelType type;
        const char* name;
        std::vector<float> values;
    };
    std::vector<Case> cases{{VoxelType::UInt8, "uint8", ramp(30, 2.0f, 3.0f)},
                            {VoxelType::UInt16, "uint16", ramp(30, 600.0f, 1.0f)},
                            {VoxelType::Int16, "int16", ramp(30, 300.0f, -15000.0f)},
                            {VoxelType::Float32, "float32", ramp(30, 0.25f, -3.5f)}};
    for (const auto& c : cases) {
        for (bool big : {false, true}) {
            std::string name = std::string(c.name) + (big ? "_be" : "_le");
            fs::path json =
                writeRawJson(dir, name, sidecar(name, dims, c.name, big ? "big" : "little", {0.5f, 1, 2}),
                             encode(c.values, c.type, big));
            Volume v = loadRawJson(json);
            Volume expect = volumeFromValues(c.values, dims, {0.5f, 1, 2}, c.type, {}, name);
            EXPECT_EQ(v.dims, dims);
            EXPECT_EQ(v.spacing, (std::array<float, 3>{0.5f, 1, 2}));
            EXPECT_EQ(v.sourceType, c.type);
            EXPECT_EQ(v.name, name);
            EXPECT_EQ(v.data, expect.data) << name;
            EXPECT_EQ(v.sourceRange, expect.sourceRange) << name;
            EXPECT_EQ(v.histogram, expect.histogram) << name;
            EXPECT_EQ(histogramSum(v), 30u);
            auto [mn, mx] = std::minmax_element(c.values.begin(), c.values.end());
            EXPECT_DOUBLE_EQ(v.sourceRange[0], *mn);
            EXPECT_DOUBLE_EQ(v.sourceRange[1], *mx);
        }
    }
}

TEST(RawJson, EndianAndSpacingDefaultAndLoadVolumeDispatches) {
    fs::path dir = test::tempDir();
    std::vector<float> values = ramp(24, 100.0f, 0.0f);
    nlohmann::json h{{"dims", {2, 3, 4}}, {"type", "uint16"}, {"raw_file", "d.raw"}, {"extra", "ignored"}};
    fs::path json = writeRawJson(dir, "d", h, encode(values, VoxelType::UInt16, false));
    Volume v = loadVolume(json);
    EXPECT_EQ(v.spacing, (std::array<float, 3>{1, 1, 1}));
    EXPECT_EQ(v.data, volumeFromValues(values, {2, 3, 4}, {1, 1, 1}, VoxelType::UInt16, {}, "d").data);
}

TEST(RawJson, AppliesAnExplicitWindow) {
    fs::path dir = test::tempDir();
    std::vector<float> values = ramp(8, 2.5f, 0.0f); // 0..250
    fs::path json =
        writeRawJson(dir, "w", sidecar("w", {2, 2, 2}, "uint8"), encode(values, VoxelType::UInt8, false));
    VolumeLoadOptions opt;
    opt.window = ValueWindow{100, 200};
    Volume v = loadRawJson(json, opt);
    EXPECT_DOUBLE_EQ(v.window.low, 100);
    EXPECT_DOUBLE_EQ(v.window.high, 200);
    for (size_t i = 0; i < values.size(); ++i)
        EXPECT_FLOAT_EQ(v.data[i], std::clamp((values[i] - 100.0f) / 100.0f, 0.0f, 1.0f));
    EXPECT_EQ(histogramSum(v), 8u);
}

TEST(RawJsonErrors, MissingJsonAndMissingRawFile) {
    fs::path dir = test::tempDir();
    expectErrorContaining([&] { loadRawJson(dir / "nope.json"); },
                          {(dir / "nope.json").string(), "does not exist"});
    writeText(dir / "a.json", sidecar("gone", {2, 2, 2}, "uint8").dump());
    expectErrorContaining([&] { loadRawJson(dir / "a.json"); },
                          {(dir / "gone.raw").string(), "does not exist", "a.json"});
}

TEST(RawJsonErrors, SizeMismatchSaysBothNumbers) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "s", sidecar("s", {4, 4, 4}, "uint16"), Bytes(100));
    expectErrorContaining([&] { loadRawJson(json); },
                          {(dir / "s.raw").string(), "100 bytes", "128 bytes", "4x4x4 uint16"});
}

TEST(RawJsonErrors, UnknownType) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "t", sidecar("t", {2, 2, 2}, "int64"), Bytes(64));
    expectErrorContaining([&] { loadRawJson(json); }, {json.string(), "unknown voxel type 'int64'"});
}

TEST(RawJsonErrors, NanAndInfInFloatData) {
    fs::path dir = test::tempDir();
    std::vector<float> values(27, 1.0f);
    values[13] = std::nanf("");
    values[20] = -INFINITY;
    fs::path json =
        writeRawJson(dir, "f", sidecar("f", {3, 3, 3}, "float32"), encode(values, VoxelType::Float32, false));
    expectErrorContaining([&] { loadRawJson(json); },
                          {(dir / "f.raw").string(), "2 NaN/Inf values", "voxel 13 = (1,1,1)"});
}

TEST(RawJsonErrors, ZeroNegativeAndAbsurdDims) {
    fs::path dir = test::tempDir();
    struct Case {
        std::array<long long, 3> dims;
        std::string message;
    };
    std::vector<Case> cases{{{4, 0, 4}, "dims must be positive, got 4x0x4"},
                            {{4, -2, 4}, "dims must be positive, got 4x-2x4"},
                            {{70000, 1, 1}, "each dim must be <= 65536"},
                            {{2048, 2048, 1024}, "4294967296 voxels exceed the limit"}};
    for (const auto& c : cases) {
        nlohmann::json h{{"dims", c.dims}, {"type", "uint8"}, {"raw_file", "x.raw"}};
        writeText(dir / "x.json", h.dump());
        expectErrorContaining([&] { loadRawJson(dir / "x.json"); }, {(dir / "x.json").string(), c.message});
    }
}

TEST(RawJsonErrors, MalformedJson) {
    fs::path dir = test::tempDir();
    fs::path json = dir / "m.json";
    writeBytes(dir / "m.raw", Bytes(8));
    auto base = sidecar("m", {2, 2, 2}, "uint8");
    struct Case {
        std::string text;
        std::string message;
    };
    auto without = [&](const char* key) {
        auto h = base;
        h.erase(key);
        return h.dump();
    };
    auto with = [&](const char* key, nlohmann::json v) {
        auto h = base;
        h[key] = v;
        return h.dump();
    };
    std::vector<Case> cases{
        {"{\"dims\": [2, 2, 2], ", "malformed JSON"},
        {"[1, 2, 3]", "top level must be an object"},
        {without("dims"), "missing key \"dims\""},
        {without("type"), "missing key \"type\""},
        {without("raw_file"), "missing key \"raw_file\""},
        {with("dims", {2, 2}), "\"dims\" must be an array of 3 integers"},
        {with("dims", "2x2x2"), "\"dims\" must be an array of 3 integers"},
        {with("dims", {2, 2.5, 2}), "\"dims\" must be an array of 3 integers"},
        {with("type", 8), "\"type\" must be a string"},
        {with("endian", "middle"), "\"endian\" must be"},
        {with("spacing", {1, -1, 1}), "\"spacing\" must be an array of 3 positive numbers"},
        {with("spacing", "1"), "\"spacing\" must be an array of 3 positive numbers"},
        {with("raw_file", 3), "\"raw_file\" must be a non-empty string"},
    };
    for (const auto& c : cases) {
        writeText(json, c.text);
        expectErrorContaining([&] { loadRawJson(json); }, {json.string(), c.message});
    }
}

TEST(RawJsonErrors, WindowHighNotAboveLow) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "w", sidecar("w", {2, 2, 2}, "uint8"), Bytes(8));
    VolumeLoadOptions opt;
    opt.window = ValueWindow{10, 10};
    expectErrorContaining([&] { loadRawJson(json, opt); }, {json.string(), "high > low"});
    opt.window = ValueWindow{10, 3};
    expectErrorContaining([&] { loadVolume(json, opt); }, {json.string(), "high > low"});
}

TEST(VolumeIoErrors, UnknownExtension) {
    expectErrorContaining([] { loadVolume("volume.xyz"); },
                          {"volume.xyz", "unknown volume file extension '.xyz'"});
}

// ---- shared CT volumes -----------------------------------------------------------------------

TEST(SharedVolumes, EngineAndHeadsqLoad) {
    fs::path engine = test::sharedVolume("engine"), headsq = test::sharedVolume("headsq_ct");
    if (engine.empty() || headsq.empty()) GTEST_SKIP() << "../shared/volumes is absent";

    Volume e = loadVolume(engine);
    EXPECT_EQ(e.dims, (std::array<int, 3>{256, 256, 128}));
    EXPECT_EQ(e.sourceType, VoxelType::UInt8);
    EXPECT_EQ(e.name, "engine");
    EXPECT_GE(e.sourceRange[0], 0);
    EXPECT_LE(e.sourceRange[1], 255);
    EXPECT_GT(e.sourceRange[1], e.sourceRange[0] + 100); // a real CT, not a constant
    EXPECT_EQ(e.data.size(), e.voxelCount());
    EXPECT_EQ(histogramSum(e), e.voxelCount());
    auto [emin, emax] = std::minmax_element(e.data.begin(), e.data.end());
    EXPECT_EQ(*emin, 0.0f);
    EXPECT_EQ(*emax, 1.0f);

    Volume h = loadVolume(headsq);
    EXPECT_EQ(h.dims, (std::array<int, 3>{64, 64, 93}));
    EXPECT_EQ(h.sourceType, VoxelType::UInt16);
    EXPECT_EQ(h.spacing, (std::array<float, 3>{3.2f, 3.2f, 1.5f}));
    // The sidecar records the value range it was written with.
    auto doc = nlohmann::json::parse(std::ifstream(headsq));
    EXPECT_DOUBLE_EQ(h.sourceRange[0], doc["value_range"][0].get<double>());
    EXPECT_DOUBLE_EQ(h.sourceRange[1], doc["value_range"][1].get<double>());
    EXPECT_EQ(histogramSum(h), h.voxelCount());
}

// ---- round trips: one volume, every format --------------------------------------------------

TEST(VolumeFormats, EveryFormatLoadsToIdenticalData) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{7, 5, 3};
    const std::array<float, 3> spacing{0.5f, 0.75f, 2.0f};
    struct Case {
        VoxelType type;
        std::vector<float> values;
    };
    std::vector<Case> cases{{VoxelType::UInt8, ramp(105, 2.5f, 0.0f)},
                            {VoxelType::UInt16, ramp(105, 640.0f, 7.0f)},
                            {VoxelType::Int16, ramp(105, 320.0f, -16000.0f)},
                            {VoxelType::Float32, ramp(105, 0.125f, -6.0f)}};
    for (const auto& c : cases) {
        for (bool big : {false, true}) {
            SCOPED_TRACE(std::string(toString(c.type)) + (big ? " big" : " little"));
            Bytes raw = encode(c.values, c.type, big);
            Bytes gz = deflateBytes(raw, 16 + MAX_WBITS), zl = deflateBytes(raw, MAX_WBITS);
            std::string spacings = "spacings: " + spacingWords(spacing) + "\n";
            std::string directions = "space: right-anterior-superior\nspace directions: (" +
                                     std::to_string(spacing[0]) + ",0,0) (0,-" + std::to_string(spacing[1]) +
                                     ",0) (0,0," + std::to_string(spacing[2]) + ")\n";

            std::vector<fs::path> files;
            files.push_back(writeRawJson(
                dir, "v_json", sidecar("v_json", dims, toString(c.type), big ? "big" : "little", spacing),
                raw));
            files.push_back(dir / "v_raw.nrrd");
            writeBytes(files.back(), concat(nrrdHeader(c.type, dims, big, "raw", spacings) + "\n", raw));
            files.push_back(dir / "v_gzip.nrrd");
            writeBytes(files.back(), concat(nrrdHeader(c.type, dims, big, "gzip", directions) + "\n", gz));
            files.push_back(dir / "v_detached.nhdr");
            writeText(files.back(),
                      nrrdHeader(c.type, dims, big, "raw", spacings + "data file: v_detached.raw\n"));
            writeBytes(dir / "v_detached.raw", raw);
            files.push_back(dir / "v_detached_gz.nhdr");
            writeText(files.back(), nrrdHeader(c.type, dims, big, "gz",
                                               directions + "data file: ./v_detached_gz.raw.gz\n"));
            writeBytes(dir / "v_detached_gz.raw.gz", gz);
            files.push_back(dir / "v_mhd.mhd");
            writeText(files.back(), metaHeader(c.type, dims, spacing, big, false, "v_mhd.raw"));
            writeBytes(dir / "v_mhd.raw", raw);
            files.push_back(dir / "v_mha.mha");
            writeBytes(files.back(), concat(metaHeader(c.type, dims, spacing, big, false, "LOCAL"), raw));
            files.push_back(dir / "v_mha_z.mha");
            writeBytes(files.back(), concat(metaHeader(c.type, dims, spacing, big, true, "LOCAL"), zl));
            files.push_back(dir / "v_mhd_z.mhd");
            writeText(files.back(), metaHeader(c.type, dims, spacing, big, true, "v_mhd_z.zraw"));
            writeBytes(dir / "v_mhd_z.zraw", zl);

            Volume expect = volumeFromValues(c.values, dims, spacing, c.type, {}, "x");
            for (const auto& f : files) {
                SCOPED_TRACE(f.filename().string());
                Volume v = loadVolume(f);
                EXPECT_EQ(v.name, f.stem().string());
                EXPECT_EQ(v.dims, dims);
                EXPECT_EQ(v.sourceType, c.type);
                for (int i = 0; i < 3; ++i)
                    EXPECT_NEAR(v.spacing[size_t(i)], spacing[size_t(i)], 1e-6f);
                EXPECT_EQ(v.sourceRange, expect.sourceRange);
                EXPECT_EQ(v.data, expect.data);
                EXPECT_EQ(v.histogram, expect.histogram);
            }
        }
    }
}

TEST(Nrrd, TypeAliasesSkipsAndDefaults) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{3, 2, 2};
    std::vector<float> values = ramp(12, 500.0f, 1.0f);
    Bytes raw = encode(values, VoxelType::UInt16, false);
    Volume expect = volumeFromValues(values, dims, {1, 1, 1}, VoxelType::UInt16, {}, "x");
    for (const char* alias : {"unsigned short", "unsigned short int", "uint16", "uint16_t"}) {
        // No endian (little assumed), no spacing (1 assumed), CRLF line ends.
        std::string h = std::string("NRRD0005\r\ntype: ") + alias +
                        "\r\ndimension: 3\r\nsizes: 3 2 2\r\nencoding: raw\r\n\r\n";
        writeBytes(dir / "a.nrrd", concat(h, raw));
        Volume v = loadNrrd(dir / "a.nrrd");
        EXPECT_EQ(v.data, expect.data) << alias;
        EXPECT_EQ(v.spacing, (std::array<float, 3>{1, 1, 1}));
    }
    // byte skip / line skip in a detached file, and byte skip -1 (data at the end).
    Bytes padded = concat("junk line\nmore\nXYZW", raw);
    writeBytes(dir / "p.raw", padded);
    writeText(dir / "p.nhdr",
              nrrdHeader(VoxelType::UInt16, dims, false, "raw",
                         "line skip: 2\nbyte skip: 4\nspacings: nan 2 3\ndata file: p.raw\n"));
    Volume p = loadNrrd(dir / "p.nhdr");
    EXPECT_EQ(p.data, expect.data);
    EXPECT_EQ(p.spacing, (std::array<float, 3>{1, 2, 3}));
    writeText(dir / "q.nhdr",
              nrrdHeader(VoxelType::UInt16, dims, false, "raw", "byte skip: -1\ndata file: p.raw\n"));
    EXPECT_EQ(loadNrrd(dir / "q.nhdr").data, expect.data);
}

TEST(MetaImage, HeaderSizeAndElementSizeFallback) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{3, 2, 2};
    std::vector<float> values = ramp(12, 2.0f, 1.0f);
    Bytes raw = encode(values, VoxelType::UInt8, false);
    writeBytes(dir / "h.raw", concat("HEADER", raw));
    writeText(dir / "h.mhd", "NDims = 3\nDimSize = 3 2 2\nElementSize = 1 2 4\nHeaderSize = 6\n"
                             "ElementType = MET_UCHAR\nElementDataFile = h.raw\n");
    Volume v = loadMetaImage(dir / "h.mhd");
    EXPECT_EQ(v.data, volumeFromValues(values, dims, {1, 1, 1}, VoxelType::UInt8, {}, "x").data);
    EXPECT_EQ(v.spacing, (std::array<float, 3>{1, 2, 4}));
    writeText(dir / "e.mhd", "NDims = 3\nDimSize = 3 2 2\nHeaderSize = -1\n"
                             "ElementType = MET_UCHAR\nElementDataFile = h.raw\n");
    EXPECT_EQ(loadMetaImage(dir / "e.mhd").data, v.data);
}

// ---- NRRD errors -----------------------------------------------------------------------------

TEST(NrrdErrors, MalformedHeaders) {
    fs::path dir = test::tempDir();
    fs::path f = dir / "bad.nrrd";
    const std::array<int, 3> dims{2, 2, 2};
    Bytes raw(8);
    struct Case {
        std::string header;
        std::string message;
    };
    std::string good = nrrdHeader(VoxelType::UInt8, dims, false, "raw", "");
    auto replace = [&](const std::string& from, const std::string& to) {
        std::string h = good;
        h.replace(h.find(from), from.size(), to);
        return h;
    };
    std::vector<Case> cases{
        {"NRRX0004\ntype: uchar\n", "not a NRRD file"},
        {"", "not a NRRD file"},
        {replace("type: uchar\n", ""), "missing required field 'type'"},
        {replace("sizes: 2 2 2\n", ""), "missing required field 'sizes'"},
        {replace("dimension: 3\n", ""), "missing required field 'dimension'"},
        {replace("encoding: raw\n", ""), "missing required field 'encoding'"},
        {replace("type: uchar", "type: int"), "unsupported NRRD type 'int'"},
        {replace("type: uchar", "type: double"), "unsupported NRRD type 'double'"},
        {replace("dimension: 3", "dimension: 2"), "dimension 2 is not supported"},
        {replace("dimension: 3", "dimension: three"), "'dimension' must be an integer"},
        {replace("sizes: 2 2 2", "sizes: 2 2"), "'sizes' must give 3 integers"},
        {replace("sizes: 2 2 2", "sizes: 2 x 2"), "'sizes' must give 3 integers"},
        {replace("sizes: 2 2 2", "sizes: 2 0 2"), "dims must be positive, got 2x0x2"},
        {replace("sizes: 2 2 2", "sizes: 2 -3 2"), "dims must be positive"},
        {replace("sizes: 2 2 2", "sizes: 100000 2 2"), "each dim must be <= 65536"},
        {replace("sizes: 2 2 2", "sizes: 65536 65536 2"), "voxels exceed the limit"},
        {replace("sizes: 2 2 2", "sizes: 99999999999999999999 2 2"), "each dim must be <= 65536"},
        {replace("endian: little", "endian: middle"), "'endian' must be little or big"},
        {replace("encoding: raw", "encoding: ascii"), "unsupported NRRD encoding 'ascii'"},
        {replace("encoding: raw", "encoding: bzip2"), "unsupported NRRD encoding 'bzip2'"},
        {good + "spacings: 1 1\n", "'spacings' must give 3 numbers"},
        {good + "spacings: 1 0 1\n", "'spacings' must be non-zero numbers"},
        {good + "space directions: (1,0,0) (0,1,0)\n", "'space directions' must give 3 vectors"},
        {good + "space directions: (1,0,0) (0,a,0) (0,0,1)\n", "bad component"},
        {good + "space directions: 1,0,0 (0,1,0) (0,0,1)\n", "must be vectors like (1,0,0)"},
        {good + "space directions: (1,0,0) (0,0,0) (0,0,1)\n", "zero-length vector"},
        {good + "this line has no colon\n", "line 9 'this line has no colon' is not 'field: value'"},
        {good + "type: uchar\n", "field 'type' appears twice"},
        {good + "byte skip: -2\n", "'byte skip' must be an integer >= -1"},
        {good + "data file: LIST\n", "unsupported 'data file: LIST'"},
        {good + "data file: slice%03d.raw 1 2 1\n", "unsupported 'data file"},
    };
    for (const auto& c : cases) {
        writeBytes(f, concat(c.header + "\n", raw));
        expectErrorContaining([&] { loadNrrd(f); }, {f.string(), c.message});
    }
    // A header with no blank line and no data file.
    writeText(f, good);
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "no blank line ends the header"});
}

TEST(NrrdErrors, DataProblems) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{4, 4, 2};
    fs::path f = dir / "d.nrrd";
    // Size mismatch, attached raw: both numbers.
    writeBytes(f, concat(nrrdHeader(VoxelType::UInt16, dims, false, "raw", "") + "\n", Bytes(40)));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "40 bytes", "4x4x2 uint16 = 64 bytes"});
    // Detached data file missing.
    fs::path h = dir / "d.nhdr";
    writeText(h, nrrdHeader(VoxelType::UInt16, dims, false, "raw", "data file: missing.raw\n"));
    expectErrorContaining([&] { loadNrrd(h); }, {(dir / "missing.raw").string(), "does not exist", "d.nhdr"});
    // An empty detached file with a line skip (the campaign's fuzz_volume_nrrd finding: memchr on
    // the empty file's null data pointer, undefined behaviour the sanitizer suite catches).
    writeBytes(dir / "empty.raw", Bytes{});
    writeText(h, nrrdHeader(VoxelType::UInt16, dims, false, "raw", "line skip: 1\ndata file: empty.raw\n"));
    expectErrorContaining([&] { loadNrrd(h); },
                          {(dir / "empty.raw").string(), "'line skip: 1' skips past the end"});
    // Gzip: garbage, truncated, too long, too short.
    Bytes raw = encode(ramp(32, 100.0f, 0.0f), VoxelType::UInt16, false);
    Bytes gz = deflateBytes(raw, 16 + MAX_WBITS);
    Bytes garbage(50, std::byte(0x5a));
    writeBytes(f, concat(nrrdHeader(VoxelType::UInt16, dims, false, "gzip", "") + "\n", garbage));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "bad gzip stream"});
    Bytes truncated(gz.begin(), gz.begin() + long(gz.size() / 2));
    writeBytes(f, concat(nrrdHeader(VoxelType::UInt16, dims, false, "gzip", "") + "\n", truncated));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "truncated gzip stream"});
    Bytes longer = raw;
    longer.insert(longer.end(), raw.begin(), raw.end());
    writeBytes(f, concat(nrrdHeader(VoxelType::UInt16, dims, false, "gzip", "") + "\n",
                         deflateBytes(longer, 16 + MAX_WBITS)));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "inflates to more than the expected 64 bytes"});
    Bytes shorter(raw.begin(), raw.begin() + 20);
    writeBytes(f, concat(nrrdHeader(VoxelType::UInt16, dims, false, "gzip", "") + "\n",
                         deflateBytes(shorter, 16 + MAX_WBITS)));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "inflates to 20 bytes", "64 bytes"});
    // NaN in float data.
    std::vector<float> values(32, 0.5f);
    values[31] = std::nanf("");
    writeBytes(f, concat(nrrdHeader(VoxelType::Float32, dims, true, "raw", "") + "\n",
                         encode(values, VoxelType::Float32, true)));
    expectErrorContaining([&] { loadNrrd(f); }, {f.string(), "1 NaN/Inf value", "voxel 31 = (3,3,1)"});
    // Missing file, bad window.
    expectErrorContaining([&] { loadNrrd(dir / "none.nrrd"); },
                          {(dir / "none.nrrd").string(), "does not exist"});
    VolumeLoadOptions opt;
    opt.window = ValueWindow{1, 0};
    expectErrorContaining([&] { loadNrrd(f, opt); }, {f.string(), "high > low"});
}

// A constant volume of a huge magnitude and a window narrower than a double resolves (the
// campaign's fuzz_volume_nrrd / fuzz_volume_metaimage finding: 0 * inf = NaN converted to int in
// the normalisation, undefined behaviour; in a plain build a NaN voxel and a histogram write far
// out of bounds). Every voxel must come out finite in [0, 1] and the histogram must count them all.
TEST(NrrdErrors, ExtremeValuesNormaliseToFiniteLevels) {
    fs::path dir = test::tempDir();
    fs::path f = dir / "huge.nrrd";
    auto expectSane = [](const Volume& v) {
        uint64_t counted = 0;
        for (uint64_t c : v.histogram)
            counted += c;
        EXPECT_EQ(counted, v.data.size());
        for (float x : v.data) {
            EXPECT_TRUE(std::isfinite(x));
            EXPECT_GE(x, 0.0f);
            EXPECT_LE(x, 1.0f);
        }
    };
    for (float value :
         {1.7e28f, -3.0e38f, std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest()}) {
        const std::array<int, 3> one{1, 1, 1};
        writeBytes(f, concat(nrrdHeader(VoxelType::Float32, one, false, "raw", "") + "\n",
                             encode({value}, VoxelType::Float32, false)));
        Volume v = loadNrrd(f);
        expectSane(v);
        EXPECT_EQ(v.data[0], 0.0f) << value;
        EXPECT_TRUE(std::isfinite(v.window.high - v.window.low)) << value;
        EXPECT_GT(v.window.high, v.window.low) << value;
    }
    // A denormal-wide window: its scale overflows to infinity; the low end maps to 0, above it 1.
    const std::array<int, 3> dims{2, 1, 1};
    writeBytes(f, concat(nrrdHeader(VoxelType::Float32, dims, false, "raw", "") + "\n",
                         encode({0.0f, 0.5f}, VoxelType::Float32, false)));
    VolumeLoadOptions opt;
    opt.window = ValueWindow{0.0, 5e-324};
    Volume v = loadNrrd(f, opt);
    expectSane(v);
    EXPECT_EQ(v.data[0], 0.0f);
    EXPECT_EQ(v.data[1], 1.0f);
}

// ---- MetaImage errors ------------------------------------------------------------------------

TEST(MetaImageErrors, MalformedHeaders) {
    fs::path dir = test::tempDir();
    fs::path f = dir / "bad.mha";
    const std::array<int, 3> dims{2, 2, 2};
    std::string good = metaHeader(VoxelType::UInt8, dims, {1, 1, 1}, false, false, "LOCAL");
    auto replace = [&](const std::string& from, const std::string& to) {
        std::string h = good;
        h.replace(h.find(from), from.size(), to);
        return h;
    };
    struct Case {
        std::string header;
        std::string message;
    };
    std::vector<Case> cases{
        {replace("ElementDataFile = LOCAL\n", ""), "missing ElementDataFile"},
        {replace("NDims = 3\n", ""), "missing required tag NDims"},
        {replace("DimSize = 2 2 2\n", ""), "missing required tag DimSize"},
        {replace("ElementType = MET_UCHAR\n", ""), "missing required tag ElementType"},
        {replace("NDims = 3", "NDims = 2"), "NDims 2 is not supported"},
        {replace("NDims = 3", "NDims = x"), "NDims must be an integer"},
        {replace("DimSize = 2 2 2", "DimSize = 2 2"), "DimSize must give 3 integers"},
        {replace("DimSize = 2 2 2", "DimSize = 2 0 2"), "dims must be positive"},
        {replace("DimSize = 2 2 2", "DimSize = 2 2 70000"), "each dim must be <= 65536"},
        {replace("MET_UCHAR", "MET_INT"), "unsupported MetaImage ElementType 'MET_INT'"},
        {replace("ObjectType = Image", "ObjectType = Mesh"), "ObjectType 'Mesh' is not supported"},
        {replace("BinaryDataByteOrderMSB = False", "BinaryDataByteOrderMSB = maybe"),
         "must be True or False"},
        {replace("BinaryData = True", "BinaryData = False"), "ASCII MetaImage data"},
        {replace("ElementSpacing = ", "ElementSpacing = 1 "), "ElementSpacing must give 3 positive numbers"},
        {replace("NDims = 3\n", "NDims = 3\nthis has no equals\n"),
         "line 3 'this has no equals' is not 'Tag = Value'"},
        {replace("NDims = 3\n", "NDims = 3\nElementNumberOfChannels = 3\n"), "ElementNumberOfChannels 3"},
        {replace("LOCAL", "LIST"), "unsupported ElementDataFile 'LIST'"},
        {"just some words\n", "is not 'Tag = Value'"},
    };
    for (const auto& c : cases) {
        writeBytes(f, concat(c.header, Bytes(8)));
        expectErrorContaining([&] { loadMetaImage(f); }, {f.string(), c.message});
    }
}

TEST(MetaImageErrors, DataProblems) {
    fs::path dir = test::tempDir();
    const std::array<int, 3> dims{4, 2, 2};
    fs::path f = dir / "d.mha";
    writeBytes(f, concat(metaHeader(VoxelType::Int16, dims, {1, 1, 1}, false, false, "LOCAL"), Bytes(33)));
    expectErrorContaining([&] { loadMetaImage(f); }, {f.string(), "33 bytes", "4x2x2 int16 = 32 bytes"});
    fs::path m = dir / "d.mhd";
    writeText(m, metaHeader(VoxelType::Int16, dims, {1, 1, 1}, false, false, "gone.raw"));
    expectErrorContaining([&] { loadMetaImage(m); },
                          {(dir / "gone.raw").string(), "does not exist", "d.mhd"});
    writeBytes(f, concat(metaHeader(VoxelType::Int16, dims, {1, 1, 1}, false, true, "LOCAL"),
                         Bytes(40, std::byte(7))));
    expectErrorContaining([&] { loadMetaImage(f); }, {f.string(), "bad zlib stream"});
    std::vector<float> values(16, 1.0f);
    values[4] = INFINITY;
    writeBytes(f, concat(metaHeader(VoxelType::Float32, dims, {1, 1, 1}, false, false, "LOCAL"),
                         encode(values, VoxelType::Float32, false)));
    expectErrorContaining([&] { loadMetaImage(f); }, {f.string(), "1 NaN/Inf value", "voxel 4 = (0,1,0)"});
    expectErrorContaining([&] { loadMetaImage(dir / "none.mhd"); },
                          {(dir / "none.mhd").string(), "does not exist"});
}

// Regressions (../shared/repro): a 96-byte NRRD and a 136-byte MetaImage whose headers claim
// 1024^3 floats over a 16-byte stream (not a valid one). The inflate buffer grows with the stream,
// so under a 1 GiB address-space cap they fail with the stream's error naming the file (before the
// fix: a 4 GiB buffer was allocated and zeroed first, std::bad_alloc under the cap).
TEST(VolumeIoErrors, CompressedDataClaimingGigabytesAllocatesOnlyWhatItInflates) {
    int checked = 0;
    for (const char* name : {"nrrd_gzip_claims_4GiB.nrrd", "mha_zlib_claims_4GiB.mha"}) {
        const fs::path path = test::reproFile(name);
        if (path.empty()) continue;
        ++checked;
        const std::string e = test::underMemoryLimit(size_t(1) << 30, [&] { loadVolume(path); });
        EXPECT_NE(e.find(path.string() + ": bad "), std::string::npos) << name << ": " << e;
        EXPECT_NE(e.find(" stream: "), std::string::npos) << name << ": " << e;
    }
    EXPECT_EQ(checked, 2) << "../shared/repro is absent";

    // The same made here, and a stream that inflates past a small claim: both still exact.
    const fs::path dir = test::tempDir();
    const Bytes raw = encode(ramp(5 * 4 * 3, 1, 0), VoxelType::UInt16, false);
    const Bytes gz = deflateBytes(raw, 31);
    writeBytes(dir / "claims.nrrd",
               concat(nrrdHeader(VoxelType::UInt16, {1024, 1024, 1024}, false, "gzip", "\n"), gz));
    const std::string e = test::underMemoryLimit(size_t(1) << 30, [&] { loadVolume(dir / "claims.nrrd"); });
    EXPECT_NE(e.find("gzip data inflates to 120 bytes, but 2147483648 bytes are expected"), std::string::npos)
        << e;
    writeBytes(dir / "small.nrrd", concat(nrrdHeader(VoxelType::UInt16, {5, 4, 2}, false, "gzip", "\n"), gz));
    expectErrorContaining([&] { loadVolume(dir / "small.nrrd"); }, "small.nrrd",
                          "inflates to more than the expected 80 bytes");
    // A stream larger than the first chunk (64 KiB) grows the buffer and loads exactly.
    const std::vector<float> values = ramp(64 * 64 * 40, 1, 3);
    writeBytes(dir / "big.nrrd", concat(nrrdHeader(VoxelType::UInt16, {64, 64, 40}, false, "gzip", "\n"),
                                        deflateBytes(encode(values, VoxelType::UInt16, false), 31)));
    const Volume v = loadVolume(dir / "big.nrrd");
    EXPECT_EQ(v.sourceRange[0], *std::min_element(values.begin(), values.end()));
    EXPECT_EQ(v.sourceRange[1], *std::max_element(values.begin(), values.end()));
}

// The rule for a sidecar's data file (docs/reliability.md): beside or below the sidecar's folder,
// unless VolumeLoadOptions::allowDataOutsideSidecar. Raw JSON, NRRD and MetaImage alike.
TEST(VolumeIoErrors, DataFilesMustLieBesideOrBelowTheirSidecar) {
    const fs::path dir = test::tempDir();
    fs::create_directories(dir / "inner" / "deeper");
    const Bytes raw = encode(ramp(2 * 3 * 4, 1, 0), VoxelType::UInt8, false);
    writeBytes(dir / "outside.raw", raw);
    writeBytes(dir / "inner" / "deeper" / "below.raw", raw);
    fs::create_symlink(dir / "outside.raw", dir / "inner" / "link.raw");

    auto rawJson = [&](const std::string& file) {
        writeText(dir / "inner" / "v.json",
                  nlohmann::json{{"dims", {2, 3, 4}}, {"type", "uint8"}, {"raw_file", file}}.dump());
        return dir / "inner" / "v.json";
    };
    auto nrrd = [&](const std::string& file) {
        writeText(dir / "inner" / "v.nhdr",
                  nrrdHeader(VoxelType::UInt8, {2, 3, 4}, false, "raw", "data file: " + file + "\n"));
        return dir / "inner" / "v.nhdr";
    };
    auto mhd = [&](const std::string& file) {
        writeText(dir / "inner" / "v.mhd",
                  metaHeader(VoxelType::UInt8, {2, 3, 4}, {1, 1, 1}, false, false, file));
        return dir / "inner" / "v.mhd";
    };
    for (auto make :
         {std::function<fs::path(const std::string&)>(rawJson), std::function(nrrd), std::function(mhd)}) {
        EXPECT_EQ(loadVolume(make("deeper/below.raw")).voxelCount(), 24u);
        EXPECT_EQ(loadVolume(make("./deeper/../deeper/below.raw")).voxelCount(), 24u);
        const fs::path absolute = dir / "outside.raw";
        expectErrorContaining([&] { loadVolume(make(absolute.string())); }, "is an absolute path",
                              "data files must lie beside or below their sidecar");
        expectErrorContaining([&] { loadVolume(make("../outside.raw")); }, "leaves the sidecar's folder");
        expectErrorContaining([&] { loadVolume(make("deeper/../../outside.raw")); },
                              "leaves the sidecar's folder");
        expectErrorContaining([&] { loadVolume(make("link.raw")); }, "through a symlink");
        VolumeLoadOptions allow;
        allow.allowDataOutsideSidecar = true;
        EXPECT_EQ(loadVolume(make(absolute.string()), allow).voxelCount(), 24u);
        EXPECT_EQ(loadVolume(make("../outside.raw"), allow).voxelCount(), 24u);
    }
}
