#include "PackReseal.h"
#include "PackTestModels.h"
#include "TestSupport.h"
#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"

#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <limits>
#include <string_view>
#include <sys/stat.h>
#include <thread>

using namespace eigenpack;
using eigenpack::test::kFullRecords;
using eigenpack::test::kUncheckedFullRecords;
using eigenpack::test::makeTestModel;

namespace {

std::span<const std::byte> asBytes(std::string_view s) {
    return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

// The message parsePack throws for these bytes ("" when it does not throw).
std::string parseError(std::span<const std::byte> bytes, const std::string& source = "test.epk") {
    try {
        parsePack(bytes, source);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

void reseal(std::vector<std::byte>& bytes) {
    test::resealPack(bytes);
}

PackSectionEntry entryOf(const std::vector<std::byte>& bytes, uint32_t id) {
    const PackLayout layout = readPackLayout(bytes);
    return *layout.find(id);
}
std::byte* entryBytesOf(std::vector<std::byte>& bytes, uint32_t id) {
    const PackHeader h = decodePackHeader(bytes.data());
    for (uint32_t i = 0; i < h.sectionCount; ++i) {
        std::byte* p = bytes.data() + kPackHeaderSize + i * kPackSectionEntrySize;
        if (decodePackSectionEntry(p).id == id) return p;
    }
    return nullptr;
}

// Edits block `b`'s record in BLCK and reseals.
template <class Edit> std::vector<std::byte> withRecord(std::vector<std::byte> bytes, uint32_t b, Edit edit) {
    const PackSectionEntry blck = entryOf(bytes, kSectionBlock);
    std::byte* p = bytes.data() + blck.offset + b * kPackBlockRecordSize;
    PackBlockRecord r = decodePackBlockRecord(p);
    edit(r);
    encodePackBlockRecord(p, r);
    reseal(bytes);
    return bytes;
}
template <class Edit> std::vector<std::byte> withHeader(std::vector<std::byte> bytes, Edit edit) {
    PackHeader h = decodePackHeader(bytes.data());
    edit(h);
    encodePackHeader(bytes.data(), h);
    reseal(bytes);
    return bytes;
}
template <class Edit> std::vector<std::byte> withEntry(std::vector<std::byte> bytes, uint32_t id, Edit edit) {
    std::byte* p = entryBytesOf(bytes, id);
    PackSectionEntry e = decodePackSectionEntry(p);
    edit(e);
    encodePackSectionEntry(p, e);
    reseal(bytes);
    return bytes;
}

void expectModelsEqual(const PackModel& a, const PackModel& b) {
    EXPECT_EQ(a.imageWidth, b.imageWidth);
    EXPECT_EQ(a.imageHeight, b.imageHeight);
    EXPECT_EQ(a.cellSize, b.cellSize);
    EXPECT_EQ(a.channelMode, b.channelMode);
    EXPECT_EQ(a.storage, b.storage);
    EXPECT_EQ(a.viewAzEl, b.viewAzEl);
    EXPECT_EQ(a.scoreOffset, b.scoreOffset);
    EXPECT_EQ(a.scoresPerView, b.scoresPerView);
    EXPECT_EQ(a.scores, b.scores);
    ASSERT_EQ(a.blocks.size(), b.blocks.size());
    for (size_t i = 0; i < a.blocks.size(); ++i) {
        const BlockModel& x = a.blocks[i];
        const BlockModel& y = b.blocks[i];
        EXPECT_EQ(x.cell, y.cell);
        EXPECT_EQ(x.x, y.x);
        EXPECT_EQ(x.y, y.y);
        EXPECT_EQ(x.width, y.width);
        EXPECT_EQ(x.height, y.height);
        EXPECT_EQ(x.firstChannel, y.firstChannel);
        EXPECT_EQ(x.channelCount, y.channelCount);
        EXPECT_EQ(x.kind, y.kind);
        EXPECT_EQ(x.k, y.k);
        EXPECT_EQ(x.mean, y.mean);
        EXPECT_EQ(x.basis, y.basis);
        // EIGV holds float32 values (v3): a (as read) has b's rounded to float.
        ASSERT_EQ(x.eigenvalues.size(), y.eigenvalues.size());
        for (size_t j = 0; j < x.eigenvalues.size(); ++j)
            EXPECT_EQ(x.eigenvalues[j], double(float(y.eigenvalues[j])));
        EXPECT_EQ(x.discardedEnergy, double(float(y.discardedEnergy)));
        EXPECT_EQ(x.totalEnergy, double(float(y.totalEnergy)));
    }
}

struct Variant {
    ChannelMode mode;
    StorageType storage;
};
const Variant kVariants[] = {{ChannelMode::JointRgba, StorageType::Float32},
                             {ChannelMode::JointRgba, StorageType::Float16},
                             {ChannelMode::PerChannel, StorageType::Float32},
                             {ChannelMode::PerChannel, StorageType::Float16}};

} // namespace

// ---- CRC-32 and half conversion --------------------------------------------------------------

TEST(Crc32, MatchesTheStandardCheckValue) {
    EXPECT_EQ(crc32(asBytes("123456789")), 0xCBF43926u);
    EXPECT_EQ(crc32(asBytes("")), 0u);
    EXPECT_EQ(crc32(asBytes("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
}

TEST(Crc32, DetectsEverySingleBitFlip) {
    std::string text = "eigenpack section payload 0123456789";
    const uint32_t reference = crc32(asBytes(text));
    for (size_t i = 0; i < text.size(); ++i)
        for (int bit = 0; bit < 8; ++bit) {
            std::string flipped = text;
            flipped[i] = char(flipped[i] ^ (1 << bit));
            EXPECT_NE(crc32(asBytes(flipped)), reference) << i << ":" << bit;
        }
}

TEST(Half, AllHalvesRoundTripThroughFloatExactly) {
    for (uint32_t bits = 0; bits < 65536; ++bits) {
        const uint16_t h = uint16_t(bits);
        const float f = halfToFloat(h);
        ASSERT_EQ(floatToHalf(f), h) << std::hex << bits;
        const int exponent = (bits >> 10) & 0x1f;
        const int mantissa = bits & 0x3ff;
        const float sign = (bits & 0x8000) ? -1.0f : 1.0f;
        if (exponent == 0x1f) {
            ASSERT_EQ(std::isnan(f), mantissa != 0) << std::hex << bits;
            ASSERT_EQ(std::isinf(f), mantissa == 0) << std::hex << bits;
        } else {
            // Reference value from the IEEE 754 definition.
            const double ref = exponent == 0 ? std::ldexp(double(mantissa), -24)
                                             : std::ldexp(1.0 + mantissa / 1024.0, exponent - 15);
            ASSERT_EQ(double(f), sign * ref) << std::hex << bits;
            ASSERT_EQ(std::signbit(f), (bits & 0x8000) != 0);
        }
    }
}

TEST(Half, RoundsToNearestTiesToEvenBetweenEveryPairOfNeighbours) {
    for (uint32_t h = 0; h < 0x7c00; ++h) { // every non-negative finite half and its upper neighbour
        const float lo = halfToFloat(uint16_t(h));
        const float hi = h == 0x7bff ? 65536.0f : halfToFloat(uint16_t(h + 1));
        const float mid = 0.5f * (lo + hi);  // exact: halves have 11 significant bits, floats 24
        const uint16_t up = uint16_t(h + 1); // 0x7c00 (inf) above the largest half
        ASSERT_EQ(floatToHalf(lo), h);
        ASSERT_EQ(floatToHalf(std::nextafter(mid, lo)), h) << std::hex << h;
        ASSERT_EQ(floatToHalf(std::nextafter(mid, hi)), up) << std::hex << h;
        ASSERT_EQ(floatToHalf(mid), (h & 1u) ? up : uint16_t(h)) << std::hex << h;
        ASSERT_EQ(floatToHalf(-mid), uint16_t(((h & 1u) ? up : h) | 0x8000u)) << std::hex << h;
    }
}

TEST(Half, OverflowUnderflowInfinityAndNan) {
    EXPECT_EQ(floatToHalf(65504.0f), 0x7bff);
    EXPECT_EQ(floatToHalf(65519.996f), 0x7bff);
    EXPECT_EQ(floatToHalf(65520.0f), 0x7c00);
    EXPECT_EQ(floatToHalf(1e30f), 0x7c00);
    EXPECT_EQ(floatToHalf(-1e30f), 0xfc00);
    EXPECT_EQ(floatToHalf(INFINITY), 0x7c00);
    EXPECT_EQ(floatToHalf(-INFINITY), 0xfc00);
    EXPECT_EQ(floatToHalf(std::ldexp(1.0f, -25)), 0x0000); // tie between 0 and 2^-24 goes to 0
    EXPECT_EQ(floatToHalf(std::nextafter(std::ldexp(1.0f, -25), 1.0f)), 0x0001);
    EXPECT_EQ(floatToHalf(std::ldexp(1.0f, -30)), 0x0000);
    EXPECT_EQ(floatToHalf(-0.0f), 0x8000);
    EXPECT_EQ(floatToHalf(std::ldexp(1.0f, -14)), 0x0400);
    EXPECT_EQ(floatToHalf(std::ldexp(1023.0f, -24)), 0x03ff);
    // A NaN whose payload sits only in the bits half drops must stay a NaN, not become infinity.
    const float lowPayloadNan = std::bit_cast<float>(0x7f800001u);
    ASSERT_TRUE(std::isnan(lowPayloadNan));
    EXPECT_TRUE(std::isnan(halfToFloat(floatToHalf(lowPayloadNan))));
    EXPECT_TRUE(std::isnan(halfToFloat(floatToHalf(std::nanf("")))));
}

TEST(Half, RelativeErrorIsAtMostTwoToTheMinusEleven) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> exponent(-14.0f, 14.99f), mantissa(1.0f, 2.0f);
    const double bound = std::ldexp(1.0, -11);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        const float f = std::ldexp(mantissa(rng), int(std::floor(exponent(rng)))) * (i % 2 ? 1.0f : -1.0f);
        const double err = std::abs(double(halfToFloat(floatToHalf(f))) - f) / std::abs(double(f));
        worst = std::max(worst, err);
    }
    EXPECT_LE(worst, bound);
    EXPECT_GT(worst, 0.9 * bound); // the bound is tight (and the test can fail)
    // Below 2^-14 the error is absolute: half a subnormal step, 2^-25.
    for (float f = 1e-9f; f < std::ldexp(1.0f, -14); f *= 1.01f)
        ASSERT_LE(std::abs(double(halfToFloat(floatToHalf(f))) - f), std::ldexp(1.0, -25));
}

// ---- round trips -------------------------------------------------------------------------------

TEST(PackReader, RoundTripIsBitExact) {
    for (const Variant& v : kVariants) {
        const PackModel model = makeTestModel(v.mode, v.storage);
        const std::vector<std::byte> bytes = serializePack(model);
        const PackModel parsed = parsePack(bytes);
        EXPECT_EQ(serializePack(parsed), bytes);
        if (v.storage == StorageType::Float32) {
            expectModelsEqual(parsed, model);
        } else {
            EXPECT_EQ(parsed.storage, StorageType::Float16);
            // Float16 storage: exactly the rounded values, everything else exact.
            PackModel rounded = model;
            for (BlockModel& b : rounded.blocks) {
                for (float& x : b.mean)
                    x = halfToFloat(floatToHalf(x));
                for (float& x : b.basis)
                    x = halfToFloat(floatToHalf(x));
            }
            expectModelsEqual(parsed, rounded);
        }
    }
}

TEST(PackReader, Fp16MeansAndBasesAreWithinHalfPrecisionAndScoresStayExact) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float16, 3);
    const PackModel parsed = parsePack(serializePack(model));
    const double bound = std::ldexp(1.0, -11);
    double worst = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const auto check = [&](const std::vector<float>& original, const std::vector<float>& decoded) {
            ASSERT_EQ(original.size(), decoded.size());
            for (size_t i = 0; i < original.size(); ++i) {
                const double x = original[i];
                const double err = std::abs(double(decoded[i]) - x);
                if (std::abs(x) >= std::ldexp(1.0, -14)) {
                    worst = std::max(worst, err / std::abs(x));
                    ASSERT_LE(err, bound * std::abs(x));
                } else {
                    ASSERT_LE(err, std::ldexp(1.0, -25));
                }
            }
        };
        check(model.blocks[b].mean, parsed.blocks[b].mean);
        check(model.blocks[b].basis, parsed.blocks[b].basis);
    }
    EXPECT_GT(worst, 0.0);
    EXPECT_EQ(parsed.scores, model.scores);
}

TEST(PackReader, ReadPackReadsWhatWritePackWrote) {
    const auto dir = eigenpack::test::tempDir();
    const auto path = dir / "model.epk";
    const PackModel model = makeTestModel(ChannelMode::PerChannel, StorageType::Float32);
    writePack(path, model);
    expectModelsEqual(readPack(path), model);
}

// ---- corruption ----------------------------------------------------------------------------------

// Every byte of the file belongs to the header, the section table (with its padding) or a section
// (with the padding after it). Flipping any bit of any byte must be reported, naming that part.
TEST(PackReader, EveryByteFlipIsReportedAndNamesItsPart) {
    for (const Variant& v : kVariants) {
        const std::vector<std::byte> bytes = serializePack(makeTestModel(v.mode, v.storage));
        const PackLayout layout = readPackLayout(bytes);
        std::vector<std::string> part(bytes.size(), "section table");
        for (size_t i = 0; i < kPackHeaderSize; ++i)
            part[i] = "header";
        for (size_t s = 0; s < layout.sections.size(); ++s) {
            const uint64_t end =
                s + 1 < layout.sections.size() ? layout.sections[s + 1].offset : bytes.size();
            for (uint64_t i = layout.sections[s].offset; i < end; ++i)
                part[i] = "section " + packFourCcName(layout.sections[s].id);
        }
        for (size_t i = 0; i < bytes.size(); ++i) {
            for (int bit : {0, 7}) {
                std::vector<std::byte> corrupt = bytes;
                corrupt[i] ^= std::byte(1 << bit);
                const std::string message = parseError(corrupt);
                ASSERT_NE(message.find("test.epk: "), std::string::npos)
                    << "byte " << i << ": '" << message << "'";
                ASSERT_NE(message.find(part[i]), std::string::npos)
                    << "byte " << i << " (" << part[i] << "): '" << message << "'";
            }
        }
    }
}

TEST(PackReader, SectionChecksumMismatchNamesTheSection) {
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    std::vector<std::byte> corrupt = bytes;
    corrupt[entryOf(bytes, kSectionBasis).offset + 5] ^= std::byte{0x10};
    EXPECT_EQ(parseError(corrupt), "test.epk: section BASE: checksum mismatch");
}

TEST(PackReader, TruncationAtEveryLengthIsReported) {
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float16));
    for (size_t length = 0; length < bytes.size(); ++length) {
        const std::string message = parseError(std::span<const std::byte>(bytes).first(length));
        ASSERT_NE(message.find("test.epk: truncated"), std::string::npos) << length << ": " << message;
        ASSERT_NE(message.find(std::to_string(length) + " bytes"), std::string::npos) << message;
        if (length >= kPackHeaderSize) {
            ASSERT_NE(message.find(std::to_string(bytes.size())), std::string::npos) << message;
        }
    }
}

TEST(PackReader, TrailingDataIsReported) {
    std::vector<std::byte> bytes = serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    bytes.push_back(std::byte{0});
    EXPECT_NE(parseError(bytes).find("trailing data"), std::string::npos) << parseError(bytes);
}

TEST(PackReader, WrongMagicAndUnknownVersionAreReported) {
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    std::vector<std::byte> notAPack = bytes;
    std::memcpy(notAPack.data(), "PK\x03\x04", 4);
    EXPECT_EQ(parseError(notAPack),
              "test.epk: header: wrong magic (not an Eigenpack pack; expected \"EPCK\")");

    const auto future = withHeader(bytes, [](PackHeader& h) { h.version = 4; });
    EXPECT_EQ(parseError(future),
              "test.epk: header: unsupported format version 4 (this reader supports version 1, 2, 3)");
}

// Inconsistencies behind valid CRCs: only a buggy or hostile writer produces these.
TEST(PackReader, InconsistentHeaderFieldsAreReported) {
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32), kFullRecords);
    const auto expectError = [](const std::vector<std::byte>& b, const std::string& part) {
        const std::string message = parseError(b);
        EXPECT_NE(message.find("test.epk: " + part), std::string::npos) << message;
    };
    expectError(withHeader(bytes, [](PackHeader& h) { h.channelMode = 9; }),
                "header: unknown channel mode 9");
    expectError(withHeader(bytes, [](PackHeader& h) { h.storage = 5; }), "header: unknown storage type 5");
    expectError(withHeader(bytes, [](PackHeader& h) { h.scoreStorage = 1; }), "header: score storage 1");
    expectError(withHeader(bytes, [](PackHeader& h) { h.gridColumns = 4; }),
                "header: grid 4x2 does not match");
    expectError(withHeader(bytes, [](PackHeader& h) { h.cellSize = 0; }), "header: cell size 0");
    expectError(withHeader(bytes, [](PackHeader& h) { h.imageWidth = 0; }), "header: image size 0x6");
    expectError(withHeader(bytes, [](PackHeader& h) { h.scoresPerView += 1; }), "section SCOR:");
    expectError(withHeader(bytes,
                           [](PackHeader& h) {
                               h.scoresPerView = 0xffffffffu;
                               h.viewCount = 0xffffffu;
                           }),
                "section VIEW:");
    expectError(withHeader(bytes, [](PackHeader& h) { h.blockCount += 1; }), "section BLCK:");
    expectError(withHeader(bytes, [](PackHeader& h) { h.sectionCount = 0x7fffffffu; }),
                "section table: 2147483647 entries do not fit");
}

TEST(PackReader, SectionPlacementErrorsAreReported) {
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32), kFullRecords);
    const auto expectError = [](const std::vector<std::byte>& b, const std::string& part) {
        const std::string message = parseError(b);
        EXPECT_NE(message.find("test.epk: " + part), std::string::npos) << message;
    };
    expectError(withEntry(bytes, kSectionBlock, [](PackSectionEntry& e) { e.offset += 4; }),
                "section BLCK: offset");
    const uint64_t viewOffset = entryOf(bytes, kSectionView).offset;
    expectError(withEntry(bytes, kSectionBlock, [&](PackSectionEntry& e) { e.offset = viewOffset; }),
                "section BLCK: offset " + std::to_string(viewOffset) + " overlaps section VIEW");
    expectError(withEntry(bytes, kSectionEigen, [](PackSectionEntry& e) { e.size = ~uint64_t(0); }),
                "section EIGV: 18446744073709551615 bytes at offset");
    expectError(withEntry(bytes, kSectionEigen, [](PackSectionEntry& e) { e.offset = ~uint64_t(63); }),
                "section EIGV:");
    expectError(withEntry(bytes, kSectionEigen, [](PackSectionEntry& e) { e.id = packFourCc("XTRA"); }),
                "missing section EIGV");
    expectError(withEntry(bytes, kSectionEigen, [](PackSectionEntry& e) { e.id = kSectionScore; }),
                "section SCOR: appears more than once");
    expectError(withEntry(bytes, kSectionMean, [](PackSectionEntry& e) { e.reserved1 = 1; }),
                "section table: entry 2 (section MEAN)");
    // A section that shrinks leaves nonzero bytes where padding should be.
    expectError(withEntry(bytes, kSectionMean, [](PackSectionEntry& e) { e.size -= 4; }),
                "section MEAN: padding is not zero");
}

TEST(PackReader, UnknownSectionsAreSkipped) {
    // A pack with an extra section (a later minor addition) still parses: rebuild the table with
    // a seventh entry pointing at a new 64-byte section appended at the end.
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    const std::vector<std::byte> bytes = serializePack(model);
    const PackLayout layout = readPackLayout(bytes);
    const uint64_t shift = kPackAlignment; // the table grows by 32 bytes: move every section by 64
    std::vector<std::byte> extended(bytes.size() + shift + 64, std::byte{0});
    std::memcpy(extended.data(), bytes.data(), kPackHeaderSize);
    for (size_t i = 0; i < layout.sections.size(); ++i) {
        PackSectionEntry e = layout.sections[i];
        std::memcpy(extended.data() + e.offset + shift, bytes.data() + e.offset, size_t(e.size));
        e.offset += shift;
        encodePackSectionEntry(extended.data() + kPackHeaderSize + i * kPackSectionEntrySize, e);
    }
    PackSectionEntry extra;
    extra.id = packFourCc("XTRA");
    extra.offset = bytes.size() + shift;
    extra.size = 64;
    for (size_t i = 0; i < 64; ++i)
        extended[size_t(extra.offset) + i] = std::byte(i + 1);
    encodePackSectionEntry(extended.data() + kPackHeaderSize + layout.sections.size() * kPackSectionEntrySize,
                           extra);
    withHeader(extended, [](PackHeader&) {}); // no-op edit, just to exercise the helper
    PackHeader h = decodePackHeader(extended.data());
    h.sectionCount += 1;
    h.fileSize = extended.size();
    encodePackHeader(extended.data(), h);
    reseal(extended);
    expectModelsEqual(parsePack(extended), model);
    ASSERT_NE(readPackLayout(extended).find(packFourCc("XTRA")), nullptr);
}

TEST(PackReader, InconsistentBlockRecordsAreReported) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    const std::vector<std::byte> bytes = serializePack(model, kFullRecords);
    ASSERT_EQ(model.blocks[2].kind, BlockKind::Pca);
    const auto expectError = [](const std::vector<std::byte>& b, const std::string& part, int block = 2) {
        const std::string message = parseError(b);
        EXPECT_NE(message.find("test.epk: section BLCK: block " + std::to_string(block) + ": " + part),
                  std::string::npos)
            << message;
    };
    const uint32_t values = uint32_t(model.blocks[2].valueCount());
    expectError(withRecord(bytes, 2, [&](PackBlockRecord& r) { r.k = values + 1; }),
                "k = " + std::to_string(values + 1) + " exceeds the value count " + std::to_string(values));
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.kind = 7; }), "unknown block kind 7");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.x = 10; }),
                "cell rect at (10, 0) outside the 10x6 image");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.x = 0; }),
                "rect (0, 0, 2x4) is not cell 2's rect");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.width = 5; }),
                "size 5x4 outside [1, cell size 4]");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.valueCount += 1; }), "value count");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.channelCount = 2; }), "channels [0, 2)");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.channelCount = 1; }),
                "value count"); // a 1-channel block in a joint pack also has the wrong value count
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.meanOffset += 1; }), "offsets (mean");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.eigenOffset = ~uint64_t(0); }),
                "offsets (mean");
    expectError(withRecord(bytes, 2, [&](PackBlockRecord& r) { r.scoreOffset = model.scoresPerView; }),
                "scores [");
    expectError(withRecord(bytes, 2, [](PackBlockRecord& r) { r.cell = 3; }),
                "rect (8, 0, 2x4) is not cell 3's rect");
    expectError(withRecord(bytes, 1, [](PackBlockRecord& r) { r.k = 1; }), "k = 1 on a Constant block", 1);
    // Block 1 (Constant) claiming block 2's cell: two blocks cover one pixel channel.
    const std::string overlap = parseError(withRecord(bytes, 1, [](PackBlockRecord& r) {
        r.cell = 0;
        r.x = 0;
    }));
    EXPECT_NE(overlap.find("section BLCK: blocks 0 and 1 both cover cell 0"), std::string::npos) << overlap;
    // The last block's basis running past BASE.
    const uint32_t last = uint32_t(model.blocks.size() - 1);
    const std::string past = parseError(withRecord(bytes, last, [](PackBlockRecord& r) {
        r.k += 1;
        r.scoreOffset -= 1;
    }));
    EXPECT_NE(past.find("outside section BASE"), std::string::npos) << past;
}

TEST(PackReader, ReadPackNamesTheFile) {
    const auto dir = eigenpack::test::tempDir();
    const auto missing = dir / "missing.epk";
    try {
        readPack(missing);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(missing.string() + ": cannot open"), std::string::npos)
            << e.what();
    }
    std::vector<std::byte> bytes = serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    bytes[bytes.size() / 2] ^= std::byte{1};
    const auto corrupt = dir / "corrupt.epk";
    writeFileAtomic(corrupt, bytes);
    try {
        readPack(corrupt);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(corrupt.string() + ": section "), std::string::npos) << e.what();
        EXPECT_EQ(e.file(), corrupt);
    }
}

// Regressions from the fuzzing campaign (../shared/repro/README.md): CRC-valid packs whose header
// asks for far more than their bytes can justify. Each must fail in parsePack, naming the file and
// the decoded-size bound, before anything of that size is allocated.
TEST(PackReader, ReproPacksThatAskForMoreThanTheirBytesAreRejected) {
    int checked = 0;
    for (const char* name : {"huge_image_noblocks.epk", "image_16k.epk", "qscr_amp_256MiB.epk",
                             "qmea_amp_256MiB_writer_made.epk"}) {
        const auto path = eigenpack::test::sourceDir() / "../shared/repro" / name;
        if (!std::filesystem::exists(path)) continue;
        ++checked;
        try {
            readPack(path);
            ADD_FAILURE() << name << ": no error";
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(path.string() + ": "), std::string::npos) << what;
            EXPECT_NE(what.find("per byte of the"), std::string::npos) << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what;
        }
    }
    EXPECT_EQ(checked, 4) << "../shared/repro is absent";
}

// The same bound on a pack made here: a valid model whose image grows while its bytes stay put
// is rejected once width x height x 4 passes kPackMaxDecodedValuesPerByte x file bytes.
TEST(PackReader, DecodedSizeIsBoundedByASmallMultipleOfTheFileSize) {
    PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    const std::vector<std::byte> good = serializePack(m, kFullRecords);
    EXPECT_EQ(parseError(good), "");
    // Every value the reader decodes, against the bound it promises.
    const PackModel back = parsePack(good);
    uint64_t decoded = back.scores.size();
    for (const BlockModel& b : back.blocks)
        decoded += b.mean.size() + b.basis.size();
    EXPECT_LE(decoded, kPackMaxDecodedValuesPerByte * good.size());
    EXPECT_LE(uint64_t(back.imageWidth) * back.imageHeight, kPackMaxPixelsPerByte * good.size());
    // The header's image grows (2 x 2 grid cells of 4096 pixels) while the bytes stay put: the
    // size bound fires before any block is looked at, naming the pack.
    const std::string big = parseError(withHeader(good, [](PackHeader& h) {
        h.imageWidth = h.imageHeight = 8192;
        h.cellSize = 4096;
        h.gridColumns = h.gridRows = 2;
    }));
    EXPECT_NE(big.find("test.epk: header: the 8192x8192 image has 67108864 pixels, more than"),
              std::string::npos)
        << big;
    // Views x scores per view past the bound (the SCOR size check is what a float pack hits
    // first; a quantised one reaches the bound): named too.
    const std::string scores =
        parseError(withHeader(good, [](PackHeader& h) { h.scoresPerView = 1u << 31; }));
    EXPECT_NE(scores.find("test.epk: "), std::string::npos) << scores;
}

// fp32 means, basis, scores and eigenvalues holding NaN / Inf are refused, naming the section.
TEST(PackReader, NonFiniteFloatsAreRejected) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    struct Case {
        const char* expect;
        void (*poison)(PackModel&, float);
    };
    const Case cases[] = {
        {"section MEAN: block 1: value 0 is", [](PackModel& m, float v) { m.blocks[1].mean[0] = v; }},
        {"section BASE: block 2: value 3 is", [](PackModel& m, float v) { m.blocks[2].basis[3] = v; }},
        {"section SCOR: value 2 is", [](PackModel& m, float v) { m.scores[2] = v; }},
        {"section EIGV: block 2 eigenvalues: value 0 is",
         [](PackModel& m, float v) { m.blocks[2].eigenvalues[0] = v; }},
        {"section EIGV: block 0 energies: value 1 is",
         [](PackModel& m, float v) { m.blocks[0].totalEnergy = v; }},
        {"section VIEW: view 1: direction", [](PackModel& m, float v) { m.viewAzEl[1][0] = v; }},
    };
    int written = 0;
    for (const Case& c : cases) {
        for (float v : {nan, inf, -inf}) {
            PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
            c.poison(m, v);
            std::vector<std::byte> bytes;
            try {
                bytes = serializePack(m, kUncheckedFullRecords); // the writer itself refuses them
            } catch (const Error&) {
                continue;
            }
            ++written;
            const std::string e = parseError(bytes);
            EXPECT_NE(e.find(c.expect), std::string::npos) << c.expect << " / " << v << ": " << e;
        }
    }
    EXPECT_EQ(written, 18) << "the writer refused some: those cases went untested";
}

// Directories and pipes: one-line errors naming the path, no size taken from the directory entry.
TEST(PackReader, ReadPackBytesRefusesDirectoriesAndReadsPipes) {
    const auto dir = eigenpack::test::tempDir();
    eigenpack::test::expectErrorContaining([&] { readPackBytes(dir); }, dir.string(), "is a directory");
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    const auto fifo = dir / "pipe.epk";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::thread writer([&] {
        std::ofstream out(fifo, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    });
    const std::vector<std::byte> got = readPackBytes(fifo);
    writer.join();
    EXPECT_EQ(got, bytes);
}

// A pipe has no size to check first: at most maxStreamBytes (kPackMaxStreamBytes, 1 GiB, by
// default) are read, so an endless stream (/dev/zero, a runaway producer) is an error naming the
// path, not all of memory. A pack of exactly the cap still reads.
TEST(PackReader, ReadPackBytesCapsWhatAPipeMayDeliver) {
    EXPECT_EQ(kPackMaxStreamBytes, uint64_t(1) << 30);
    const auto dir = eigenpack::test::tempDir();
    const std::vector<std::byte> bytes =
        serializePack(makeTestModel(ChannelMode::JointRgba, StorageType::Float32));
    std::signal(SIGPIPE, SIG_IGN); // the writer of a refused stream sees EPIPE, not a signal
    int n = 0;
    auto throughPipe = [&](const std::vector<std::byte>& data, uint64_t cap) {
        const auto fifo = dir / ("pipe" + std::to_string(n++) + ".epk");
        EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
        std::thread writer([&] {
            std::ofstream out(fifo, std::ios::binary);
            out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
        });
        struct Join {
            std::thread& t;
            ~Join() { t.join(); }
        } join{writer};
        return readPackBytes(fifo, cap);
    };
    EXPECT_EQ(throughPipe(bytes, bytes.size()), bytes);
    eigenpack::test::expectErrorContaining([&] { throughPipe(bytes, bytes.size() - 1); }, "pipe1.epk",
                                           "more than " + std::to_string(bytes.size() - 1) +
                                               " bytes, the stream cap");
    // 8 MiB of zeros against a 1 MiB cap: refused once the cap is passed.
    const std::vector<std::byte> endless(size_t(8) << 20, std::byte{0});
    eigenpack::test::expectErrorContaining([&] { throughPipe(endless, uint64_t(1) << 20); }, "pipe2.epk",
                                           "more than 1048576 bytes, the stream cap");
}

// The means bound on its own (the QMEA repro is caught by its image first): one Constant block
// of 128 x 128 RGBA whose coded means (nearly one level everywhere) take a few hundred bytes decodes to
// 65536 values, more than kPackMaxDecodedValuesPerByte per byte, while its 16384 pixels are within
// kPackMaxPixelsPerByte. The reader refuses it before sizing the block's means.
TEST(PackReader, CodedMeansPastTheDecodedSizeBoundAreRejected) {
    auto constantPack = [](int side) {
        PackModel m;
        m.imageWidth = m.imageHeight = m.cellSize = side;
        m.channelMode = ChannelMode::JointRgba;
        m.storage = StorageType::Float32;
        m.meanStep = 1.0f / 255.0f;
        m.viewAzEl = {{0, 0}};
        BlockModel b;
        b.cell = 0;
        b.width = b.height = side;
        b.channelCount = 4;
        b.kind = BlockKind::Constant;
        // Level 1 with a 2 every 200 values: about 0.05 bit a value (the writer refuses < 1/512).
        b.mean.assign(size_t(side) * side * 4, 1.0f / 255.0f);
        for (size_t i = 0; i < b.mean.size(); i += 200)
            b.mean[i] = 2.0f / 255.0f;
        m.blocks = {b};
        m.scoreOffset = {0};
        return serializePack(m, {.checkReadable = false}); // the writer itself refuses the large one
    };
    const std::vector<std::byte> small = constantPack(16); // 1024 values: within the bound
    EXPECT_EQ(parseError(small), "");
    const std::vector<std::byte> big = constantPack(128);
    ASSERT_GT(65536u, kPackMaxDecodedValuesPerByte * big.size())
        << big.size() << " bytes: the test needs a denser pack";
    ASSERT_LE(128u * 128u, kPackMaxPixelsPerByte * big.size());
    const std::string e = parseError(big);
    EXPECT_NE(
        e.find("test.epk: the scores and the means and basis values of blocks 0..0 decode to 65536 values"),
        std::string::npos)
        << e;
}
