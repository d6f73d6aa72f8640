// Format v2 (quantised, rANS-coded scores) and reading v1 files.
#include "PackReseal.h"
#include "PackTestModels.h"
#include "SeedPack.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>
#include <tuple>

using namespace eigenpack;
using eigenpack::test::kFullRecords;
using eigenpack::test::makeTestModel;

namespace {

// A file as a v1 or v2 writer laid it out: this writer's sections, with EIGV widened to f64
// and the sections re-placed (offsets, CRCs, header).
std::vector<std::byte> asLegacyFile(const std::vector<std::byte>& bytes, uint32_t version) {
    const PackLayout layout = readPackLayout(bytes, "legacy");
    std::vector<std::vector<std::byte>> payloads;
    for (const PackSectionEntry& e : layout.sections) {
        std::vector<std::byte> p(bytes.begin() + std::ptrdiff_t(e.offset),
                                 bytes.begin() + std::ptrdiff_t(e.offset + e.size));
        if (e.id == kSectionEigen) {
            std::vector<std::byte> wide(p.size() * 2);
            for (size_t i = 0; i < p.size() / 4; ++i)
                storeLeF64(wide.data() + 8 * i, double(loadLeF32(p.data() + 4 * i)));
            p = std::move(wide);
        }
        payloads.push_back(std::move(p));
    }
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
    h.version = version;
    h.fileSize = out.size();
    h.tableCrc = crc32(std::span<const std::byte>(out.data() + kPackHeaderSize, tableBytes));
    encodePackHeader(out.data(), h);
    return out;
}

std::vector<std::byte> withHeader(std::vector<std::byte> bytes, void (*edit)(PackHeader&)) {
    PackHeader h = decodePackHeader(bytes.data());
    edit(h);
    encodePackHeader(bytes.data(), h);
    return bytes;
}

std::string parseError(const std::vector<std::byte>& bytes) {
    try {
        parsePack(bytes, "v2.epk");
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

} // namespace

TEST(PackFormatV2, QuantisedScoresRoundTripAndShrinkTheScoreSection) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 4, 40);
    const std::vector<std::byte> floatBytes = serializePack(m);
    quantizeScores(m, 0.05f);
    const std::vector<std::byte> bytes = serializePack(m);
    const PackLayout layout = readPackLayout(bytes, "v2.epk");
    EXPECT_EQ(layout.header.version, kPackFormatVersion);
    EXPECT_EQ(layout.header.scoreStorage, kScoreStorageQuantizedRans);
    ASSERT_NE(layout.find(kSectionQuantizedScore), nullptr);
    EXPECT_EQ(layout.find(kSectionScore), nullptr);
    // Scores in [-2, 2] at step 0.05: ~6.3 bits each instead of 32, plus the models and offsets.
    EXPECT_LT(layout.find(kSectionQuantizedScore)->size, uint64_t(m.scores.size()) * 4);
    EXPECT_LT(bytes.size(), floatBytes.size());
    const PackModel back = parsePack(bytes, "v2.epk");
    EXPECT_EQ(back.scores, m.scores);
    EXPECT_EQ(back.scoreStep, 0.05f);
    EXPECT_EQ(serializePack(back), bytes);
    EXPECT_EQ(packFileSize(m), bytes.size());
}

TEST(PackFormatV2, Version1And2FilesStillRead) {
    const PackModel m = makeTestModel(ChannelMode::PerChannel, StorageType::Float32, 5);
    const std::vector<std::byte> v3 = serializePack(m, kFullRecords);
    const auto v1 = asLegacyFile(v3, 1);
    const PackModel back = parsePack(v1, "v1.epk");
    EXPECT_EQ(back.scores, m.scores);
    EXPECT_EQ(back.scoreStep, 0.0f);
    // The f64 values come back as written (here: the f32 ones widened), so the model is the v3 one.
    const PackModel fromV3 = parsePack(v3, "v3.epk");
    for (size_t b = 0; b < m.blocks.size(); ++b) {
        EXPECT_EQ(back.blocks[b].eigenvalues, fromV3.blocks[b].eigenvalues) << b;
        EXPECT_EQ(back.blocks[b].totalEnergy, fromV3.blocks[b].totalEnergy) << b;
    }
    // A v2 file with quantised scores and int8 rows reads too.
    PackModel q2 = m;
    quantizeScores(q2, 0.1f);
    quantizeBasis(q2, 0, kBasisInt8MaxMagnitude);
    const auto v2 = asLegacyFile(serializePack(q2, kFullRecords), 2);
    EXPECT_EQ(parsePack(v2, "v2.epk").scores, q2.scores);
    // The f32 EIGV of a v3 file under a v2 header is refused by its size.
    const auto mislabelled = withHeader(v3, [](PackHeader& h) { h.version = 2; });
    EXPECT_NE(parseError(mislabelled).find("section EIGV"), std::string::npos) << parseError(mislabelled);
    // A v1 header cannot announce quantised scores.
    PackModel q = m;
    quantizeScores(q, 0.1f);
    const auto bad = withHeader(serializePack(q, kFullRecords), [](PackHeader& h) { h.version = 1; });
    EXPECT_NE(parseError(bad).find("v2.epk: header: score storage 2 is not supported in version 1"),
              std::string::npos)
        << parseError(bad);
}

TEST(PackFormatV2, EveryByteFlipInTheCodedScoresIsReported) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 6, 8);
    quantizeScores(m, 0.1f);
    const std::vector<std::byte> bytes = serializePack(m);
    const PackSectionEntry e = *readPackLayout(bytes).find(kSectionQuantizedScore);
    for (uint64_t i = e.offset; i < e.offset + e.size; ++i) {
        std::vector<std::byte> bad = bytes;
        bad[size_t(i)] ^= std::byte{0x10};
        EXPECT_NE(parseError(bad).find("v2.epk: section QSCR"), std::string::npos) << i;
    }
}

TEST(PackFormatV2, Int8BasisRowsRoundTripWithinHalfAStep) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 7, 10);
    const PackModel original = m;
    quantizeBasis(m, 0, kBasisInt8MaxMagnitude);
    quantizeScores(m, 0.02f);
    for (size_t b = 0; b < m.blocks.size(); ++b) {
        const BlockModel& q = m.blocks[b];
        const size_t n = size_t(q.valueCount());
        ASSERT_EQ(q.basisScale.size(), size_t(q.k));
        for (int j = 0; j < q.k; ++j)
            for (size_t i = 0; i < n; ++i)
                ASSERT_LE(std::fabs(q.basis[size_t(j) * n + i] - original.blocks[b].basis[size_t(j) * n + i]),
                          0.5f * q.basisScale[size_t(j)] * 1.0001f);
    }
    const std::vector<std::byte> bytes = serializePack(m);
    const PackLayout layout = readPackLayout(bytes, "v2.epk");
    EXPECT_EQ(layout.header.basisStorage, kBasisStorageInt8Rows);
    uint64_t rows = 0, values = 0;
    for (const BlockModel& b : m.blocks) {
        rows += uint64_t(b.k);
        values += b.basis.size();
    }
    EXPECT_EQ(layout.find(kSectionBasis)->size, values + 4 * rows);
    const PackModel back = parsePack(bytes, "v2.epk");
    EXPECT_TRUE(back.quantizedBasis);
    for (size_t b = 0; b < m.blocks.size(); ++b)
        ASSERT_EQ(back.blocks[b].basis, m.blocks[b].basis) << b;
    EXPECT_EQ(serializePack(back), bytes);
    // Not in a v1 file (float scores here, so the basis storage is what is refused).
    PackModel floatScores = original;
    quantizeBasis(floatScores, 0, kBasisInt8MaxMagnitude);
    const auto v1 = withHeader(serializePack(floatScores), [](PackHeader& h) { h.version = 1; });
    EXPECT_NE(parseError(v1).find("basis storage 3 is not supported in version 1"), std::string::npos)
        << parseError(v1);
}

// Levels up to 2047 (the default quantiser without a score step: max |row| / 2047) need the wide
// coded rows of basisStorage 5: bit-exact round trip, not under a v2 header, damage reported.
TEST(PackFormatV2, WideCodedBasisRowsRoundTripBitExactlyAndNeedVersion3) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 7, 10);
    quantizeScores(m, 0.02f);
    quantizeBasis(m);
    int32_t peak = 0;
    for (const BlockModel& b : m.blocks)
        for (int j = 0; j < b.k; ++j)
            for (size_t i = 0; i < size_t(b.valueCount()); ++i) {
                const float v = b.basis[size_t(j) * size_t(b.valueCount()) + i];
                ASSERT_EQ(float(basisLevel(v, b.basisScale[size_t(j)])) * b.basisScale[size_t(j)], v);
                peak = std::max(peak, std::abs(basisLevel(v, b.basisScale[size_t(j)])));
            }
    EXPECT_EQ(peak, kBasisWideMaxMagnitude); // every row's largest value is the top level
    const std::vector<std::byte> bytes = serializePack(m, kFullRecords);
    const PackLayout layout = readPackLayout(bytes, "wide.epk");
    EXPECT_EQ(layout.header.basisStorage, kBasisStorageWideCoded);
    const PackModel back = parsePack(bytes, "wide.epk");
    for (size_t b = 0; b < m.blocks.size(); ++b) {
        ASSERT_EQ(back.blocks[b].basis, m.blocks[b].basis) << b;
        ASSERT_EQ(back.blocks[b].basisScale, m.blocks[b].basisScale) << b;
    }
    EXPECT_EQ(serializePack(back, kFullRecords), bytes);
    EXPECT_EQ(packFileSize(m, kFullRecords), bytes.size());
    const auto v2 = withHeader(bytes, [](PackHeader& h) { h.version = 2; });
    EXPECT_NE(parseError(v2).find("basis storage 5 is not supported in version 2"), std::string::npos)
        << parseError(v2);
    // Relabelled as coded int8 rows, the levels above 127 are refused.
    const auto asInt8 = withHeader(bytes, [](PackHeader& h) { h.basisStorage = kBasisStorageInt8Coded; });
    EXPECT_NE(parseError(asInt8).find("section BASE: row 0: value"), std::string::npos) << parseError(asInt8);
    EXPECT_NE(parseError(asInt8).find("outside [-127, 127]"), std::string::npos) << parseError(asInt8);
    const PackSectionEntry e = *layout.find(kSectionBasis);
    for (uint64_t i = e.offset; i < e.offset + e.size; i += 7) {
        std::vector<std::byte> bad = bytes;
        bad[size_t(i)] ^= std::byte{0x10};
        EXPECT_NE(parseError(bad).find("section BASE"), std::string::npos) << i << ": " << parseError(bad);
    }
}

// basisStorage 7: joint RGBA rows whose alpha values are coded F times coarser. The RGB values
// and the scales are exactly factor 1's, the alpha levels multiples of F, the section smaller,
// and the file reads back bit for bit; the reader checks the factor and the stored alpha levels.
TEST(PackFormatV2, CoarseAlphaRowsRoundTripBitExactlyAndChangeOnlyAlpha) {
    PackModel fine = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 11, 10);
    quantizeScores(fine, 0.02f);
    PackModel coarse = fine;
    quantizeBasis(fine);
    coarse.basisAlphaFactor = 4;
    quantizeBasis(coarse);
    size_t alphaValues = 0, alphaMoved = 0;
    for (size_t b = 0; b < fine.blocks.size(); ++b) {
        const BlockModel &f = fine.blocks[b], &c = coarse.blocks[b];
        ASSERT_EQ(c.basisScale, f.basisScale) << b;
        const size_t n = size_t(f.valueCount());
        for (int j = 0; j < f.k; ++j) {
            const float scale = f.basisScale[size_t(j)];
            for (size_t i = 0; i < n; ++i) {
                const float fv = f.basis[size_t(j) * n + i], cv = c.basis[size_t(j) * n + i];
                if (i % 4 != 3) {
                    ASSERT_EQ(cv, fv) << b << " " << j << " " << i;
                    continue;
                }
                const int32_t level = int32_t(std::nearbyint(double(cv) / double(scale))); // up to 2048
                ASSERT_EQ(float(level) * scale, cv);
                ASSERT_EQ(level % 4, 0) << b << " " << j << " " << i;
                ASSERT_LE(std::fabs(double(cv) - double(fv)), 2.5 * double(scale))
                    << b << " " << j << " " << i;
                ++alphaValues;
                alphaMoved += cv != fv;
            }
        }
    }
    EXPECT_GT(alphaValues, 0u);
    EXPECT_GT(alphaMoved, alphaValues / 2); // most alpha values are on the coarser grid only
    const std::vector<std::byte> fineBytes = serializePack(fine, kFullRecords);
    const std::vector<std::byte> bytes = serializePack(coarse, kFullRecords);
    const PackLayout layout = readPackLayout(bytes, "alpha.epk");
    EXPECT_EQ(layout.header.basisStorage, kBasisStorageAlphaCoarse);
    EXPECT_EQ(readPackLayout(fineBytes, "fine.epk").header.basisStorage, kBasisStorageWideCoded);
    EXPECT_LT(layout.find(kSectionBasis)->size,
              readPackLayout(fineBytes, "fine.epk").find(kSectionBasis)->size);
    const PackModel back = parsePack(bytes, "alpha.epk");
    EXPECT_EQ(back.basisAlphaFactor, 4u);
    for (size_t b = 0; b < coarse.blocks.size(); ++b) {
        ASSERT_EQ(back.blocks[b].basis, coarse.blocks[b].basis) << b;
        ASSERT_EQ(back.blocks[b].basisScale, coarse.blocks[b].basisScale) << b;
    }
    EXPECT_EQ(serializePack(back, kFullRecords), bytes);
    EXPECT_EQ(packFileSize(coarse, kFullRecords), bytes.size());
    EXPECT_EQ(parsePack(fineBytes, "fine.epk").basisAlphaFactor, 1u);

    const auto v2 = withHeader(bytes, [](PackHeader& h) { h.version = 2; });
    EXPECT_NE(parseError(v2).find("basis storage 7 is not supported in version 2"), std::string::npos)
        << parseError(v2);
    // The factor and the stored alpha levels are checked (CRCs made right again, so the checks
    // behind them are what answers).
    auto withBase = [](std::vector<std::byte> file, uint32_t factor) {
        storeLe32(file.data() + readPackLayout(file, "x").find(kSectionBasis)->offset, factor);
        eigenpack::test::resealPack(file);
        return file;
    };
    EXPECT_NE(parseError(withBase(bytes, 3)).find("section BASE: alpha factor 3 is not 2, 4 or 8"),
              std::string::npos)
        << parseError(withBase(bytes, 3));
    EXPECT_EQ(parseError(withBase(bytes, 4)), "no error");
    // Factor 2's stored alpha levels go up to 1024; read as factor 8 (limit 256) they are refused.
    PackModel two = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 11, 10);
    quantizeScores(two, 0.02f);
    two.basisAlphaFactor = 2;
    quantizeBasis(two);
    const std::string eight = parseError(withBase(serializePack(two, kFullRecords), 8));
    EXPECT_NE(eight.find("alpha level"), std::string::npos) << eight;
    EXPECT_NE(eight.find("outside [-256, 256] (factor 8)"), std::string::npos) << eight;
    // Per-channel blocks have no joint rows: the factor does not apply and the file is basisStorage 5.
    PackModel perChannel = makeTestModel(ChannelMode::PerChannel, StorageType::Float16, 11, 10);
    quantizeScores(perChannel, 0.02f);
    perChannel.basisAlphaFactor = 4;
    quantizeBasis(perChannel);
    const std::vector<std::byte> pc = serializePack(perChannel, kFullRecords);
    EXPECT_NE(readPackLayout(pc, "pc.epk").header.basisStorage, kBasisStorageAlphaCoarse);
    const PackSectionEntry e = *layout.find(kSectionBasis);
    for (uint64_t i = e.offset; i < e.offset + e.size; i += 5) {
        std::vector<std::byte> bad = bytes;
        bad[size_t(i)] ^= std::byte{0x10};
        EXPECT_NE(parseError(bad).find("section BASE"), std::string::npos) << i << ": " << parseError(bad);
    }
}

// tests/data/alpha-coarse-v3.epk: a small basisStorage 7 pack, a seed of the pack fuzzers
// (scripts/fuzz-seeds takes every tests/data/*.epk). It must be what today's writer writes for
// the model below; regenerate it with
//   EIGENPACK_UPDATE_ALPHA_SEED=1 build/tests/core_tests --gtest_filter='PackFormatV2.CoarseAlphaSeed*'
TEST(PackFormatV2, CoarseAlphaSeedPackIsTheWritersPack) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 5, 6);
    quantizeScores(m, 0.02f);
    quantizeMeans(m, meanStepFor(0.02f, m.viewCount()));
    m.basisAlphaFactor = 4;
    quantizeBasis(m, 0.02f);
    const PackModel back = eigenpack::test::expectSeedPackIsWritersPack(
        m, "alpha-coarse-v3.epk", "EIGENPACK_UPDATE_ALPHA_SEED", kBasisStorageAlphaCoarse);
    EXPECT_EQ(back.basisAlphaFactor, 4u);
}

TEST(PackFormatV2, CodedMeansRoundTripBitExactlyAndNeedVersion3) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 9, 12);
    quantizeScores(m, 0.02f);
    const float meanStep = meanStepFor(0.02f, m.viewCount());
    EXPECT_FLOAT_EQ(meanStep, 0.02f / std::sqrt(12.0f));
    const PackModel unrounded = m;
    quantizeMeans(m, meanStep);
    EXPECT_EQ(m.meanStep, meanStep);
    for (size_t b = 0; b < m.blocks.size(); ++b)
        for (size_t i = 0; i < m.blocks[b].mean.size(); ++i)
            ASSERT_LE(std::fabs(m.blocks[b].mean[i] - unrounded.blocks[b].mean[i]),
                      0.5f * meanStep * 1.0001f);
    const std::vector<std::byte> bytes = serializePack(m, kFullRecords);
    const PackLayout layout = readPackLayout(bytes, "v3.epk");
    ASSERT_NE(layout.find(kSectionQuantizedMean), nullptr);
    EXPECT_EQ(layout.find(kSectionMean), nullptr);
    const PackModel back = parsePack(bytes, "v3.epk");
    EXPECT_EQ(back.meanStep, meanStep);
    for (size_t b = 0; b < m.blocks.size(); ++b)
        ASSERT_EQ(back.blocks[b].mean, m.blocks[b].mean) << b;
    EXPECT_EQ(serializePack(back, kFullRecords), bytes);
    EXPECT_EQ(packFileSize(m, kFullRecords), bytes.size());
    // Not under a v2 header; a damaged QMEA names its section.
    const auto v2 = withHeader(bytes, [](PackHeader& h) { h.version = 2; });
    EXPECT_NE(parseError(v2).find("v2.epk: section QMEA: coded means are not supported in version 2"),
              std::string::npos)
        << parseError(v2);
    const PackSectionEntry e = *layout.find(kSectionQuantizedMean);
    for (uint64_t i = e.offset; i < e.offset + e.size; ++i) {
        std::vector<std::byte> bad = bytes;
        bad[size_t(i)] ^= std::byte{0x08};
        EXPECT_NE(parseError(bad).find("v2.epk: section QMEA"), std::string::npos)
            << i << ": " << parseError(bad);
    }
}

TEST(PackFormatV2, CompactBlockRecordsRoundTripAndNeedTheCanonicalLayout) {
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        const PackModel m = makeTestModel(mode, StorageType::Float16, 10);
        ASSERT_TRUE(packUsesCompactBlocks(m));
        const std::vector<std::byte> bytes = serializePack(m);
        const PackLayout layout = readPackLayout(bytes, "c.epk");
        ASSERT_NE(layout.find(kSectionCompactBlock), nullptr);
        EXPECT_EQ(layout.find(kSectionBlock), nullptr);
        EXPECT_EQ(layout.find(kSectionCompactBlock)->size, 3 * m.blocks.size());
        EXPECT_EQ(packFileSize(m), bytes.size());
        // The reader rebuilds the same model as from full records, and writes the same file back.
        const PackModel back = parsePack(bytes, "c.epk");
        const PackModel full = parsePack(serializePack(m, kFullRecords), "full.epk");
        ASSERT_EQ(back.blocks.size(), full.blocks.size());
        for (size_t b = 0; b < back.blocks.size(); ++b) {
            const BlockModel &x = back.blocks[b], &y = full.blocks[b];
            EXPECT_EQ(std::tie(x.cell, x.x, x.y, x.width, x.height, x.firstChannel, x.channelCount, x.k),
                      std::tie(y.cell, y.x, y.y, y.width, y.height, y.firstChannel, y.channelCount, y.k))
                << b;
            EXPECT_EQ(x.kind, y.kind);
            EXPECT_EQ(x.mean, y.mean);
            EXPECT_EQ(x.basis, y.basis);
        }
        EXPECT_EQ(back.scoreOffset, full.scoreOffset);
        EXPECT_EQ(serializePack(back), bytes);
        // A kind byte out of range, a k that breaks the running offsets, a v2 header.
        const uint64_t at = layout.find(kSectionCompactBlock)->offset;
        auto patched = [&](size_t byte, uint8_t value) {
            std::vector<std::byte> bad = bytes;
            bad[size_t(at) + byte] = std::byte(value);
            // Re-seal the section and the table so only the content is wrong.
            PackLayout l = readPackLayout(bytes, "c.epk");
            for (size_t i = 0; i < l.sections.size(); ++i)
                if (l.sections[i].id == kSectionCompactBlock) {
                    l.sections[i].crc =
                        crc32(std::span<const std::byte>(bad.data() + at, size_t(l.sections[i].size)));
                    encodePackSectionEntry(bad.data() + kPackHeaderSize + i * kPackSectionEntrySize,
                                           l.sections[i]);
                }
            l.header.tableCrc = crc32(std::span<const std::byte>(bad.data() + kPackHeaderSize,
                                                                 l.sections.size() * kPackSectionEntrySize));
            encodePackHeader(bad.data(), l.header);
            return parseError(bad);
        };
        EXPECT_NE(patched(0, 7).find("v2.epk: section CBLK: block 0: unknown block kind 7"),
                  std::string::npos)
            << patched(0, 7);
        EXPECT_NE(patched(3 * 2 + 1, 200).find("v2.epk: section CBLK: block 2: "), std::string::npos)
            << patched(7, 200);
        const auto v2 = withHeader(bytes, [](PackHeader& h) { h.version = 2; });
        EXPECT_NE(parseError(v2).find("section CBLK: compact block records are not supported in version 2"),
                  std::string::npos)
            << parseError(v2);
    }
    // Blocks out of the grid's order (or one missing) keep full records.
    PackModel shuffled = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 11);
    std::swap(shuffled.blocks[1], shuffled.blocks[2]);
    EXPECT_FALSE(packUsesCompactBlocks(shuffled));
    PackModel fewer = makeTestModel(ChannelMode::JointRgba, StorageType::Float32, 12);
    fewer.blocks.pop_back();
    fewer.scoreOffset.pop_back();
    EXPECT_FALSE(packUsesCompactBlocks(fewer));
}
