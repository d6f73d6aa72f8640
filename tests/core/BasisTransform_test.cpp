// Transform-coded basis rows (basisStorage 6 and 8, BasisTransform.h): the coded levels round trip
// bit-exactly, the reader decodes exactly the writer's own dequantised basis, fine steps reach the
// float reconstruction, damage to the section is a one-line error naming the file.
#include "../../player/src/PackSections.h" // decodeTransformRows (the reader's internal decoder)
#include "PackTestModels.h"
#include "SeedPack.h"
#include "eigenpack/core/BasisTransform.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Quantize.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/Rebudget.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>
#include <numbers>
#include <random>

using namespace eigenpack;
using eigenpack::test::makeTestModel;
using eigenpack::test::orthonormalise;

namespace {

// The file with section `id`'s payload replaced (sections re-placed, CRCs and header rewritten),
// so the decoder itself, not the checksum, meets the damage.
std::vector<std::byte> withSection(const std::vector<std::byte>& bytes, uint32_t id,
                                   const std::vector<std::byte>& payload) {
    const PackLayout layout = readPackLayout(bytes, "in");
    std::vector<std::vector<std::byte>> payloads;
    for (const PackSectionEntry& e : layout.sections)
        payloads.push_back(e.id == id
                               ? payload
                               : std::vector<std::byte>(bytes.begin() + std::ptrdiff_t(e.offset),
                                                        bytes.begin() + std::ptrdiff_t(e.offset + e.size)));
    const size_t tableBytes = layout.sections.size() * kPackSectionEntrySize;
    std::vector<uint64_t> offsets;
    uint64_t end = kPackHeaderSize + tableBytes;
    for (const auto& p : payloads) {
        offsets.push_back(packAlignUp(end));
        end = offsets.back() + p.size();
    }
    std::vector<std::byte> out(size_t(packAlignUp(end)), std::byte{0});
    for (size_t i = 0; i < payloads.size(); ++i) {
        std::copy(payloads[i].begin(), payloads[i].end(), out.begin() + std::ptrdiff_t(offsets[i]));
        PackSectionEntry e = layout.sections[i];
        e.offset = offsets[i];
        e.size = payloads[i].size();
        e.crc = crc32(payloads[i]);
        encodePackSectionEntry(out.data() + kPackHeaderSize + i * kPackSectionEntrySize, e);
    }
    PackHeader h = layout.header;
    h.fileSize = out.size();
    h.tableCrc = crc32(std::span<const std::byte>(out.data() + kPackHeaderSize, tableBytes));
    encodePackHeader(out.data(), h);
    return out;
}

std::vector<std::byte> sectionOf(const std::vector<std::byte>& bytes, uint32_t id) {
    const PackSectionEntry e = *readPackLayout(bytes, "in").find(id);
    return {bytes.begin() + std::ptrdiff_t(e.offset), bytes.begin() + std::ptrdiff_t(e.offset + e.size)};
}

std::string parseError(const std::vector<std::byte>& bytes) {
    try {
        parsePack(bytes, "spatial.epk");
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

// A model of smooth eigen-images (low-frequency cosines over each cell, orthonormalised): what
// real bases look like, unlike makeTestModel's white noise.
PackModel smoothModel(ChannelMode mode, unsigned seed) {
    PackModel m = makeTestModel(mode, StorageType::Float32, seed, 12);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi), freq(0.2, 1.2);
    for (BlockModel& b : m.blocks) {
        const int n = b.valueCount();
        for (int j = 0; j < b.k; ++j) {
            const double fx = freq(rng), fy = freq(rng), p = phase(rng);
            for (int y = 0; y < b.height; ++y)
                for (int x = 0; x < b.width; ++x)
                    for (int c = 0; c < b.channelCount; ++c)
                        b.basis[size_t(j) * size_t(n) + size_t((y * b.width + x) * b.channelCount + c)] =
                            float(std::cos(fx * x + fy * y + p + 0.1 * c) + 0.01 * (j + 1) * c);
        }
        orthonormalise(b.basis, b.k, n);
    }
    return m;
}

// A larger model of smooth rows (80 x 80 pixels in 10-pixel cells, k = 6): enough rows that the
// coders' models are a small part of the section, as in a real pack.
PackModel largeSmoothModel(unsigned seed) {
    PackModel m = syntheticPackModel(80, 80, 10, 6, ChannelMode::JointRgba, 16, seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi), freq(0.05, 0.6);
    for (BlockModel& b : m.blocks) {
        const int n = b.valueCount();
        for (int j = 0; j < b.k; ++j) {
            const double fx = freq(rng), fy = freq(rng), p = phase(rng);
            for (int i = 0; i < n; ++i) {
                const int pixel = i / 4, x = pixel % b.width, y = pixel / b.width;
                b.basis[size_t(j) * size_t(n) + size_t(i)] =
                    float(std::cos(fx * (j + 1) * x + fy * (j + 1) * y + p) * (1.0 + 0.2 * (i % 4)));
            }
        }
        orthonormalise(b.basis, b.k, n);
    }
    return m;
}

} // namespace

TEST(BasisTransform, InverseOfTheForwardTransformGivesTheRowBack) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    for (auto [w, h, ch] :
         {std::tuple{4, 4, 4}, {10, 10, 4}, {6, 10, 4}, {1, 1, 4}, {7, 3, 1}, {64, 64, 1}}) {
        const BasisTransformer t(w, h, ch);
        ASSERT_EQ(t.scan().size(), size_t(w * h));
        std::vector<bool> seen(size_t(w * h), false);
        for (uint32_t p : t.scan())
            seen[p] = true;
        EXPECT_EQ(std::count(seen.begin(), seen.end(), true), w * h) << "the scan visits every coefficient";
        std::vector<float> row(t.valueCount()), back(t.valueCount());
        for (float& v : row)
            v = unit(rng);
        std::vector<double> c(t.valueCount());
        forwardBasisTransform(t, row, c);
        // Orthonormal: the energy is kept.
        double e0 = 0, e1 = 0;
        for (size_t i = 0; i < row.size(); ++i) {
            e0 += double(row[i]) * row[i];
            e1 += c[i] * c[i];
        }
        EXPECT_NEAR(e1, e0, 1e-9 * e0) << w << "x" << h << "x" << ch;
        // Levels at a fine step come back within the step (plus the integer matrices' rounding).
        double peak = 0;
        for (double v : c)
            peak = std::max(peak, std::fabs(v));
        const float step = float(peak / 2000.0); // every level within the limit of 2047
        std::vector<int32_t> q(t.valueCount());
        for (size_t i = 0; i < q.size(); ++i)
            q[i] = int32_t(std::nearbyint(c[i] / step));
        t.inverse(q, step, back);
        double err = 0;
        for (size_t i = 0; i < row.size(); ++i)
            err += double(back[i] - row[i]) * (back[i] - row[i]);
        EXPECT_LE(err, double(row.size()) * step * step / 4 * 1.05) << w << "x" << h << "x" << ch;
        // The writer recovers exactly these levels from the decoded row.
        std::vector<int32_t> recovered(q.size());
        ASSERT_TRUE(transformRowLevels(t, back, step, recovered));
        EXPECT_EQ(recovered, q);
    }
    EXPECT_THROW(BasisTransformer(65, 4, 4), Error);
    EXPECT_THROW(BasisTransformer(4, 4, 0), Error);
    // Spans of the wrong length are refused, not read or written past their ends.
    const BasisTransformer t(4, 4, 4);
    std::vector<int32_t> levels(t.valueCount() - 1, 0);
    std::vector<float> out(t.valueCount());
    EXPECT_THROW(t.inverse(levels, 1.0f, out), Error);
    levels.resize(t.valueCount());
    out.resize(t.valueCount() + 1);
    EXPECT_THROW(t.inverse(levels, 1.0f, out), Error);
}

TEST(BasisTransform, CodedLevelsRoundTripBitExactly) {
    std::mt19937 rng(5);
    std::vector<int32_t> levels;
    std::vector<uint32_t> lengths, planes;
    // Rows of many shapes and magnitudes: zeros, small, geometric decay, the extreme levels.
    for (int r = 0; r < 60; ++r) {
        const int w = 1 + r % 10, h = 1 + (r / 3) % 7, ch = r % 2 ? 4 : 1;
        const uint32_t n = uint32_t(w * h * ch);
        const double scale = r % 5 == 0 ? 0.0 : std::pow(3.0, r % 8);
        std::normal_distribution<double> g(0.0, 1.0);
        for (uint32_t i = 0; i < n; ++i) {
            const double decay = scale / (1.0 + double(i % uint32_t(w * h)));
            levels.push_back(int32_t(std::clamp(std::nearbyint(g(rng) * decay), -2047.0, 2047.0)));
        }
        if (r == 7) levels.back() = kBasisWideMaxMagnitude;
        if (r == 9) levels.back() = -kBasisWideMaxMagnitude;
        lengths.push_back(n);
        planes.push_back(uint32_t(w * h));
    }
    const CodedRows coded = encodeTransformRows(levels, lengths, planes);
    const std::vector<std::byte> bytes = serializeTransformRows(coded);
    std::vector<int32_t> back(levels.size(), 12345);
    decodeTransformRows(bytes, lengths, planes, back, "rows.epk");
    EXPECT_EQ(back, levels);
    // The cost model prices the same stream: its bits are within a few bytes of the stream's.
    double bits = 0;
    for (double b : transformRowBits(coded, levels, lengths, planes))
        bits += b;
    EXPECT_NEAR(bits / 8.0, double(coded.stream.size()), 8.0 + 0.01 * double(coded.stream.size()));
    // Truncated or cut short: one line naming the file and the section.
    for (size_t cut : {size_t(2), bytes.size() / 2, bytes.size() - 1}) {
        const std::vector<std::byte> shorter(bytes.begin(), bytes.begin() + std::ptrdiff_t(cut));
        try {
            decodeTransformRows(shorter, lengths, planes, back, "rows.epk");
            ADD_FAILURE() << "no error at " << cut;
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_EQ(what.rfind("rows.epk: section BASE: ", 0), 0u) << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what;
        }
    }
    EXPECT_THROW(
        encodeTransformRows(std::vector<int32_t>{2048}, std::vector<uint32_t>{1}, std::vector<uint32_t>{1}),
        Error);
    // basisStorage 8's coded values reach twice that, no further.
    EXPECT_NO_THROW(encodeTransformRows(std::vector<int32_t>{4094}, std::vector<uint32_t>{1},
                                        std::vector<uint32_t>{1}, false, basisTransformCodedMax(true)));
    EXPECT_THROW(encodeTransformRows(std::vector<int32_t>{4095}, std::vector<uint32_t>{1},
                                     std::vector<uint32_t>{1}, false, basisTransformCodedMax(true)),
                 Error);
}

// basisStorage 8's channel differences: the coded planes are R, G - R, B - G, A of the channel
// levels, undone exactly (the extremes included), and a channel level beyond the limit after
// undoing them is an error, never a value.
TEST(BasisTransform, ChannelDifferencesRoundTripAndRefuseLevelsBeyondTheLimit) {
    const BasisTransformer t(2, 1, 4, true);
    ASSERT_FALSE(t.hadamard());
    const std::vector<int32_t> channel = {5, -7, 2047, -2047, 2047, 2047, 0, 3}; // plane-major R, G, B, A
    std::vector<int32_t> coded = channel;
    t.differenceChannels(coded);
    EXPECT_EQ(coded, (std::vector<int32_t>{5, -7, 2042, -2040, 0, 4094, 0, 3}));
    std::vector<int32_t> back = coded;
    t.undifferenceChannels(back);
    EXPECT_EQ(back, channel);
    // The inverse of the coded levels is the per-channel inverse of the channel levels.
    std::vector<float> viaCoded(8), viaChannels(8);
    t.inverse(coded, 0.5f, viaCoded);
    BasisTransformer(2, 1, 4, false).inverse(channel, 0.5f, viaChannels); // Hadamard: differs
    EXPECT_NE(viaCoded, viaChannels);
    const BasisTransformer perPlane(2, 1, 1, true); // one channel: nothing to difference
    std::vector<int32_t> one = {3, -4};
    perPlane.differenceChannels(one);
    EXPECT_EQ(one, (std::vector<int32_t>{3, -4}));
    // Coded values up to 4094 pass the stream's bound; every channel level beyond 2047 after
    // undoing the differences is refused: G, B, and the undifferenced R and A planes alike.
    const std::vector<std::vector<int32_t>> beyond = {{2047, 0, 1, 0, 0, 0, 0, 0},      // G = 2048
                                                      {-2047, 0, -2047, 0, 0, 0, 0, 0}, // G = -4094
                                                      {0, 0, 2047, 0, 1, 0, 0, 0},      // B = 2048
                                                      {2048, 0, -2048, 0, 0, 0, 0, 0},  // R = 2048 (G = 0)
                                                      {0, 0, 0, 0, 0, 0, 0, 4094}};     // A = 4094
    for (const std::vector<int32_t>& bad : beyond) {
        std::vector<float> out(8);
        EXPECT_THROW(t.inverse(bad, 1.0f, out), Error) << bad[0] << " " << bad[2] << " " << bad[7];
    }
    std::vector<float> two(2);
    EXPECT_THROW(perPlane.inverse(std::vector<int32_t>{2048, 0}, 1.0f, two), Error) << "one channel";
    EXPECT_NO_THROW(perPlane.inverse(std::vector<int32_t>{2047, -2047}, 1.0f, two));
}

// Rows whose alpha is zero (RGB-only packs) with correlated channels: the channel differences
// code fewer basis bytes than the Hadamard, which spreads the RGB energy over all four planes;
// both decode to the writer's rows exactly.
TEST(BasisTransform, ChannelDifferencesCodeRgbRowsSmallerThanTheHadamard) {
    PackModel rgb = largeSmoothModel(37);
    for (BlockModel& b : rgb.blocks) {
        const int n = b.valueCount();
        for (int j = 0; j < b.k; ++j)
            for (int i = 0; i < n; i += 4) {
                float* v = b.basis.data() + size_t(j) * size_t(n) + size_t(i);
                v[1] = 0.9f * v[0];
                v[2] = 0.8f * v[0];
                v[3] = 0;
            }
        orthonormalise(b.basis, b.k, n);
    }
    quantizeScores(rgb, 0.01f);
    size_t bytes[2] = {0, 0};
    for (bool differences : {false, true}) {
        PackModel m = rgb;
        transformQuantizeBasis(m, 0.01f, differences);
        EXPECT_EQ(m.transformChannelDifferences, differences);
        const std::vector<std::byte> file = serializePack(m);
        EXPECT_EQ(readPackLayout(file, "x").header.basisStorage,
                  differences ? kBasisStorageTransformChannels : kBasisStorageTransformCoded);
        bytes[differences] = readPackLayout(file, "x").find(kSectionBasis)->size;
        const PackModel back = parsePack(file, "x");
        EXPECT_EQ(back.transformChannelDifferences, differences);
        // A re-budget keeps the coding (truncatePack copies the flag; the rows stay coded rows).
        std::vector<int> fewer;
        for (const BlockModel& b : m.blocks)
            fewer.push_back(std::max(0, b.k - 1));
        EXPECT_EQ(readPackLayout(serializePack(truncatePack(m, fewer)), "x").header.basisStorage,
                  readPackLayout(file, "x").header.basisStorage);
        for (size_t b = 0; b < m.blocks.size(); ++b)
            ASSERT_EQ(back.blocks[b].basis, m.blocks[b].basis) << b;
        EXPECT_EQ(serializePack(back), file);
    }
    EXPECT_LT(double(bytes[1]), 0.9 * double(bytes[0])) << bytes[1] << " vs " << bytes[0];
}

TEST(BasisTransform, ReaderDecodesExactlyTheWritersDequantisedBasis) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (bool differences : {false, true}) {
            PackModel m = smoothModel(mode, 11);
            quantizeScores(m, 0.02f);
            transformQuantizeBasis(m, 0.02f, differences);
            ASSERT_TRUE(m.quantizedBasis && m.transformedBasis);
            const std::vector<std::byte> bytes = serializePack(m);
            const PackLayout layout = readPackLayout(bytes, "spatial.epk");
            EXPECT_EQ(layout.header.basisStorage,
                      differences ? kBasisStorageTransformChannels : kBasisStorageTransformCoded);
            EXPECT_EQ(layout.header.version, kPackFormatVersion);
            const PackModel back = parsePack(bytes, "spatial.epk");
            EXPECT_TRUE(back.transformedBasis);
            EXPECT_EQ(back.transformChannelDifferences, differences);
            for (size_t b = 0; b < m.blocks.size(); ++b) {
                ASSERT_EQ(back.blocks[b].basis, m.blocks[b].basis) << b; // float ==, every value
                ASSERT_EQ(back.blocks[b].basisScale, m.blocks[b].basisScale) << b;
            }
            EXPECT_EQ(serializePack(back), bytes);
            EXPECT_EQ(packFileSize(m), bytes.size());
        }
}

TEST(BasisTransform, FineStepsReachTheFloatReconstruction) {
    const PackModel full = smoothModel(ChannelMode::JointRgba, 13);
    // Step at the level limit (no score step), then ever coarser score steps a decade apart: the
    // error grows with the step and is tiny at the finest.
    for (bool differences : {false, true}) {
        double previous = 0;
        for (float scoreStep : {0.0f, 0.01f, 0.1f}) {
            PackModel m = full;
            transformQuantizeBasis(m, scoreStep, differences);
            double err = 0, energy = 0;
            for (int v = 0; v < m.viewCount(); ++v) {
                const ImageRGBA a = reconstructView(full, v), b = reconstructView(m, v);
                for (size_t i = 0; i < a.rgba.size(); ++i) {
                    err += std::pow(double(a.rgba[i]) - b.rgba[i], 2);
                    energy += std::pow(double(a.rgba[i]), 2);
                }
            }
            if (scoreStep == 0.0f) {
                EXPECT_LT(err, 1e-6 * energy); // 11 significant bits per row
            } else {
                EXPECT_GE(err, previous * 0.9999) << scoreStep;
            }
            previous = err;
        }
    }
}

TEST(BasisTransform, SmoothRowsCodeSmallerThanCodedPixelRows) {
    PackModel pixels = largeSmoothModel(17);
    quantizeScores(pixels, 0.01f);
    PackModel spatial = pixels;
    quantizeBasis(pixels, 0.01f);
    transformQuantizeBasis(spatial, 0.01f);
    const auto basisBytes = [](const PackModel& m) {
        return readPackLayout(serializePack(m), "x").find(kSectionBasis)->size;
    };
    EXPECT_LT(basisBytes(spatial), basisBytes(pixels));
}

TEST(BasisTransform, DamagedSectionsAreOneLineErrorsNamingTheFile) {
    PackModel m = smoothModel(ChannelMode::JointRgba, 19);
    quantizeScores(m, 0.02f);
    transformQuantizeBasis(m, 0.02f);
    const std::vector<std::byte> bytes = serializePack(m);
    const std::vector<std::byte> base = sectionOf(bytes, kSectionBasis);
    auto expectBase = [](const std::vector<std::byte>& file, const std::string& what) {
        const std::string e = parseError(file);
        // section BASE, or the records' check of BASE's size (CBLK: ... outside section BASE)
        EXPECT_EQ(e.rfind("spatial.epk: section ", 0), 0u) << what << ": " << e;
        EXPECT_NE(e.find("BASE"), std::string::npos) << what << ": " << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    };
    for (size_t cut : {size_t(0), size_t(3), base.size() / 3, base.size() - 1})
        expectBase(withSection(bytes, kSectionBasis,
                               std::vector<std::byte>(base.begin(), base.begin() + std::ptrdiff_t(cut))),
                   "truncated");
    std::vector<std::byte> longer = base;
    longer.push_back(std::byte{0x5a});
    expectBase(withSection(bytes, kSectionBasis, longer), "a byte too many");
    // A NaN step.
    std::vector<std::byte> nanStep = base;
    storeLeF32(nanStep.data(), std::numeric_limits<float>::quiet_NaN());
    expectBase(withSection(bytes, kSectionBasis, nanStep), "NaN step");
    // A step so large that the decoded values overflow to Inf.
    std::vector<std::byte> hugeStep = base;
    for (size_t r = 0; r < 4; ++r)
        storeLeF32(hugeStep.data() + 4 * r, 3e38f);
    expectBase(withSection(bytes, kSectionBasis, hugeStep), "Inf values");
    // Flipped bits anywhere (checksums made to match): an error naming BASE, or a pack that
    // still decodes (a stream may decode to other valid levels), never anything else.
    for (size_t i = 0; i < base.size(); i += 5) {
        std::vector<std::byte> bad = base;
        bad[i] ^= std::byte{0x24};
        const std::string e = parseError(withSection(bytes, kSectionBasis, bad));
        if (e != "no error") {
            EXPECT_EQ(e.rfind("spatial.epk: section BASE: ", 0), 0u) << i << ": " << e;
        }
    }
    // Not beyond 64-pixel cells, not before version 3.
    auto relabel = [&](uint32_t version) {
        std::vector<std::byte> out = bytes;
        PackHeader h = decodePackHeader(out.data());
        h.version = version;
        encodePackHeader(out.data(), h);
        return out;
    };
    const std::string storage = std::to_string(int(readPackLayout(bytes, "x").header.basisStorage));
    EXPECT_NE(parseError(relabel(2)).find("basis storage " + storage + " is not supported in version 2"),
              std::string::npos)
        << parseError(relabel(2));
}

TEST(BasisTransform, WriterRefusesRowsThatAreNotTransformCoded) {
    PackModel m = smoothModel(ChannelMode::JointRgba, 23);
    quantizeScores(m, 0.02f);
    transformQuantizeBasis(m, 0.02f);
    m.blocks[2].basis[1] += 1e-3f;
    try {
        serializePack(m);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("pack writer: block 2 row 0 is not a transform-coded row"),
                  std::string::npos)
            << e.what();
    }
    PackModel big = m;
    big.cellSize = 65;
    EXPECT_THROW(transformQuantizeBasis(big, 0.02f), Error) << "cells beyond 64 pixels";
}

TEST(BasisTransform, PlannerPricesTransformRowsAndTheyDecodeBack) {
    PackModel full = largeSmoothModel(29);
    RdOptions o;
    o.target = RdTargetKind::Bytes;
    o.bytes = 0.5 * double(serializePack(full).size());
    o.scoreStep = 0.02f;
    o.transformBasis = true;
    const RdResult r = rateDistortionPack(full, o);
    ASSERT_TRUE(r.quantizedBasis);
    EXPECT_TRUE(r.pack.transformedBasis);
    const std::vector<std::byte> bytes = serializePack(r.pack);
    EXPECT_EQ(readPackLayout(bytes, "rd.epk").header.basisStorage, basisChannelDifferencesDefault()
                                                                       ? kBasisStorageTransformChannels
                                                                       : kBasisStorageTransformCoded);
    EXPECT_NEAR(r.predicted.bytes, double(r.bytes), 0.05 * double(r.bytes));
    const PackModel back = parsePack(bytes, "rd.epk");
    for (size_t b = 0; b < back.blocks.size(); ++b)
        EXPECT_EQ(back.blocks[b].basis, r.pack.blocks[b].basis) << b;
    o.transformBasis = false;
    const RdResult plain = rateDistortionPack(full, o);
    EXPECT_FALSE(plain.pack.transformedBasis);
    const uint8_t plainStorage = readPackLayout(serializePack(plain.pack), "rd.epk").header.basisStorage;
    EXPECT_NE(plainStorage, kBasisStorageTransformCoded);
    EXPECT_NE(plainStorage, kBasisStorageTransformChannels);
}

// tests/data/spatial-v3.epk: a small transform-coded pack, a seed of the pack fuzzers
// (scripts/fuzz-seeds takes every tests/data/*.epk). It must be what today's writer writes for
// the model below; regenerate it with
//   EIGENPACK_UPDATE_SPATIAL_SEED=1 build/tests/core_tests --gtest_filter='BasisTransform.SeedPack*'
// tests/data/spatial-channels-v3.epk: the same model with channel differences (basisStorage 8).
TEST(BasisTransform, SeedPackIsTheWritersTransformCodedPack) {
    for (bool differences : {false, true}) {
        PackModel m = smoothModel(ChannelMode::JointRgba, 31);
        quantizeScores(m, 0.02f);
        quantizeMeans(m, meanStepFor(0.02f, m.viewCount()));
        transformQuantizeBasis(m, 0.02f, differences);
        eigenpack::test::expectSeedPackIsWritersPack(
            m, differences ? "spatial-channels-v3.epk" : "spatial-v3.epk", "EIGENPACK_UPDATE_SPATIAL_SEED",
            differences ? kBasisStorageTransformChannels : kBasisStorageTransformCoded);
    }
}
