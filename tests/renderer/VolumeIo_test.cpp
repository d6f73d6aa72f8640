#include "eigenpack/VolumeIo.h"

#include "TestSupport.h"
#include "eigenpack/AtomicFile.h"
#include "eigenpack/Error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

using namespace eigenpack;
namespace fs = std::filesystem;

namespace {

using Bytes = std::vector<std::byte>;

// Raw bytes of `values` stored as `type` in the given byte order.
Bytes encode(const std::vector<float>& values, VoxelType type, bool bigEndian) {
    Bytes out;
    auto put = [&](const void* p, size_t n) {
        const auto* b = static_cast<const std::byte*>(p);
        bool swap = bigEndian != (std::endian::native == std::endian::big);
        for (size_t i = 0; i < n; ++i) out.push_back(b[swap ? n - 1 - i : i]);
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
        case VoxelType::Float32: put(&v, 4); break;
        }
    }
    return out;
}

void writeBytes(const fs::path& p, const Bytes& b) { writeFileAtomic(p, std::span<const std::byte>(b)); }
void writeText(const fs::path& p, const std::string& s) { writeFileAtomic(p, std::string_view(s)); }

fs::path writeRawJson(const fs::path& dir, const std::string& name, const nlohmann::json& header, const Bytes& raw) {
    fs::path json = dir / (name + ".json");
    writeText(json, header.dump(1));
    writeBytes(dir / (name + ".raw"), raw);
    return json;
}

nlohmann::json sidecar(const std::string& name, std::array<int, 3> dims, const char* type, const char* endian = "little",
                       std::array<float, 3> spacing = {1, 1, 1}) {
    return {{"dims", dims}, {"type", type}, {"endian", endian}, {"spacing", spacing}, {"raw_file", name + ".raw"}};
}

// Runs f, expects an eigenpack::Error whose message contains every one of `parts`.
void expectError(const std::function<void()>& f, const std::vector<std::string>& parts) {
    try {
        f();
        ADD_FAILURE() << "no eigenpack::Error thrown; expected one mentioning '" << parts.front() << "'";
    } catch (const Error& e) {
        std::string what = e.what();
        for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    }
}

std::vector<float> ramp(size_t n, float scale, float offset) {
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = std::round(float((i * 37) % 101) * scale + offset);
    return v;
}

uint64_t histogramSum(const Volume& v) { return std::accumulate(v.histogram.begin(), v.histogram.end(), uint64_t(0)); }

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
    for (size_t i = 0; i < 256; ++i) EXPECT_FLOAT_EQ(v.data[i], float(i) / 255.0f);
    // 256 distinct values over 256 bins of [0, 255]: all but the top bin get one, 255 joins 254's bin.
    ASSERT_EQ(v.histogram.size(), 256u);
    EXPECT_EQ(histogramSum(v), 256u);
    for (size_t b = 0; b < 254; ++b) EXPECT_EQ(v.histogram[b], 1u) << b;
    EXPECT_EQ(v.histogram[254] + v.histogram[255], 2u);
}

TEST(VolumeFromValues, ExplicitWindowClampsAndHistogramCountsEveryVoxel) {
    std::vector<float> values{-100, 0, 50, 100, 150, 1000, 75, 25};
    VolumeLoadOptions opt;
    opt.window = ValueWindow{0, 100};
    Volume v = volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::Int16, opt, "w");
    std::vector<float> expect{0, 0, 0.5f, 1, 1, 1, 0.75f, 0.25f};
    for (size_t i = 0; i < values.size(); ++i) EXPECT_FLOAT_EQ(v.data[i], expect[i]) << i;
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
    for (float x : v.data) EXPECT_EQ(x, 0.0f);
    EXPECT_EQ(v.histogram[0], 8u);
}

TEST(VolumeFromValues, RejectsBadInput) {
    std::vector<float> values(8, 1.0f);
    expectError([&] { volumeFromValues(values, {2, 2, 3}, {1, 1, 1}, VoxelType::UInt8, {}, "n"); },
                {"'n'", "8 values", "2x2x3"});
    expectError([&] { volumeFromValues(values, {2, 0, 4}, {1, 1, 1}, VoxelType::UInt8, {}, "n"); },
                {"dims must be positive"});
    VolumeLoadOptions opt;
    opt.window = ValueWindow{5, 5};
    expectError([&] { volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::UInt8, opt, "n"); },
                {"high > low"});
    values[3] = std::nanf("");
    values[5] = INFINITY;
    expectError([&] { volumeFromValues(values, {2, 2, 2}, {1, 1, 1}, VoxelType::Float32, {}, "n"); },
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
            fs::path json = writeRawJson(dir, name, sidecar(name, dims, c.name, big ? "big" : "little", {0.5f, 1, 2}),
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
    fs::path json = writeRawJson(dir, "w", sidecar("w", {2, 2, 2}, "uint8"), encode(values, VoxelType::UInt8, false));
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
    expectError([&] { loadRawJson(dir / "nope.json"); }, {(dir / "nope.json").string(), "does not exist"});
    writeText(dir / "a.json", sidecar("gone", {2, 2, 2}, "uint8").dump());
    expectError([&] { loadRawJson(dir / "a.json"); }, {(dir / "gone.raw").string(), "does not exist", "a.json"});
}

TEST(RawJsonErrors, SizeMismatchSaysBothNumbers) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "s", sidecar("s", {4, 4, 4}, "uint16"), Bytes(100));
    expectError([&] { loadRawJson(json); }, {(dir / "s.raw").string(), "100 bytes", "128 bytes", "4x4x4 uint16"});
}

TEST(RawJsonErrors, UnknownType) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "t", sidecar("t", {2, 2, 2}, "int64"), Bytes(64));
    expectError([&] { loadRawJson(json); }, {json.string(), "unknown voxel type 'int64'"});
}

TEST(RawJsonErrors, NanAndInfInFloatData) {
    fs::path dir = test::tempDir();
    std::vector<float> values(27, 1.0f);
    values[13] = std::nanf("");
    values[20] = -INFINITY;
    fs::path json = writeRawJson(dir, "f", sidecar("f", {3, 3, 3}, "float32"), encode(values, VoxelType::Float32, false));
    expectError([&] { loadRawJson(json); }, {(dir / "f.raw").string(), "2 NaN/Inf values", "voxel 13 = (1,1,1)"});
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
        expectError([&] { loadRawJson(dir / "x.json"); }, {(dir / "x.json").string(), c.message});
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
        expectError([&] { loadRawJson(json); }, {json.string(), c.message});
    }
}

TEST(RawJsonErrors, WindowHighNotAboveLow) {
    fs::path dir = test::tempDir();
    fs::path json = writeRawJson(dir, "w", sidecar("w", {2, 2, 2}, "uint8"), Bytes(8));
    VolumeLoadOptions opt;
    opt.window = ValueWindow{10, 10};
    expectError([&] { loadRawJson(json, opt); }, {json.string(), "high > low"});
    opt.window = ValueWindow{10, 3};
    expectError([&] { loadVolume(json, opt); }, {json.string(), "high > low"});
}

TEST(VolumeIoErrors, UnknownExtension) {
    expectError([] { loadVolume("volume.vti"); }, {"volume.vti", "unknown volume file extension '.vti'"});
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
