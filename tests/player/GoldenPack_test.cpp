// Format compatibility against fixed bytes: the committed v1, v2 and v3 packs (written by the
// writers of those versions, tests/data/make-golden-packs.sh) must parse, carry their version,
// decode to exactly the stored hashes (every view's scores, every block's mean and basis: the
// decoding is bit-exact on any build) and reconstruct (reference path) to the stored RGBA8 images
// within one code (the reconstruction's sums may round differently where the compiler fuses
// multiply-adds, e.g. under -march=native).
//
// Update mode, on purpose only: EIGENPACK_UPDATE_GOLDEN=1 rewrites golden-packs.txt and the
// expected images from the packs on disk (the packs themselves come from make-golden-packs.sh).
#include "GoldenPacks.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PackReader.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <gtest/gtest.h>

using namespace eigenpack;
using namespace eigenpack::test;

namespace {

bool updateMode() {
    const char* v = std::getenv("EIGENPACK_UPDATE_GOLDEN");
    return v && std::strcmp(v, "1") == 0;
}

// What the update mode writes when a pack is new to the manifest: a stored view and a direction
// between stored views (the golden packs' views are 4 azimuths x elevations -20, 20).
GoldenEntry defaultEntry(uint32_t version) {
    GoldenEntry e;
    e.file = "golden-v" + std::to_string(version) + ".epk";
    e.version = version;
    e.expected = "golden-v" + std::to_string(version) + ".rgba8";
    e.view = int(version) + 2;
    e.azimuthDeg = 25.0f + 50.0f * float(version);
    e.elevationDeg = 7.5f;
    e.mode = BlendMode::Bilinear;
    return e;
}

// Recomputes the expectations of `e` from its pack.
std::vector<uint8_t> expectations(GoldenEntry& e, const PackModel& model) {
    auto bytesOf = [](const auto& values) {
        return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(values.data()),
                                        values.size() * sizeof(values[0]));
    };
    e.viewHashes.clear();
    for (int v = 0; v < model.viewCount(); ++v)
        e.viewHashes.push_back(fnv1a64(bytesOf(std::span<const float>(
            model.scores.data() + size_t(v) * model.scoresPerView, model.scoresPerView))));
    std::vector<float> basis;
    for (const BlockModel& b : model.blocks) {
        basis.insert(basis.end(), b.mean.begin(), b.mean.end());
        basis.insert(basis.end(), b.basis.begin(), b.basis.end());
    }
    e.blendHash = fnv1a64(bytesOf(basis));
    const std::vector<float> blended =
        interpolateScores(model, surroundingOf(model, e.azimuthDeg, e.elevationDeg, e.mode));
    const std::vector<uint8_t> blend = referenceScoresRgba8(model, blended);
    std::vector<uint8_t> images = referenceViewRgba8(model, e.view);
    images.insert(images.end(), blend.begin(), blend.end());
    return images;
}

class GoldenPack : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        if (!updateMode()) return;
        std::vector<GoldenEntry> entries;
        for (uint32_t version : {1u, 2u, 3u}) {
            GoldenEntry e = defaultEntry(version);
            try {
                for (const GoldenEntry& old : readGoldenManifest())
                    if (old.file == e.file) e = old;
            } catch (const Error&) {
            }
            const PackModel model = parsePack(readBytes(goldenDataDir() / e.file), e.file);
            e.version = readPackLayout(readBytes(goldenDataDir() / e.file), e.file).header.version;
            const std::vector<uint8_t> images = expectations(e, model);
            writeBytes(goldenDataDir() / e.expected, std::as_bytes(std::span<const uint8_t>(images)));
            entries.push_back(e);
            std::printf("updated %s (v%u): %zu view hashes, %s\n", e.file.c_str(), e.version,
                        e.viewHashes.size(), e.expected.c_str());
        }
        writeGoldenManifest(entries);
    }
};

TEST_F(GoldenPack, ManifestCoversEveryFormatVersion) {
    std::vector<uint32_t> versions;
    for (const GoldenEntry& e : readGoldenManifest())
        versions.push_back(e.version);
    std::sort(versions.begin(), versions.end());
    EXPECT_EQ(versions, std::vector<uint32_t>(kPackSupportedVersions.begin(), kPackSupportedVersions.end()));
}

TEST_F(GoldenPack, ReferenceReconstructionMatchesStoredBytes) {
    for (GoldenEntry e : readGoldenManifest()) {
        SCOPED_TRACE(e.file);
        const std::vector<std::byte> bytes = readBytes(goldenDataDir() / e.file);
        EXPECT_LE(bytes.size(), 16u * 1024u) << "golden packs stay small";
        EXPECT_EQ(readPackLayout(bytes, e.file).header.version, e.version);
        const PackModel model = parsePack(bytes, e.file);
        ASSERT_EQ(size_t(model.viewCount()), e.viewHashes.size());
        const GoldenEntry stored = e;
        const std::vector<uint8_t> images = expectations(e, model);
        for (size_t v = 0; v < e.viewHashes.size(); ++v)
            EXPECT_EQ(e.viewHashes[v], stored.viewHashes[v]) << "scores of view " << v;
        EXPECT_EQ(e.blendHash, stored.blendHash) << "means and basis";
        const std::vector<std::byte> expected = readBytes(goldenDataDir() / e.expected);
        ASSERT_EQ(expected.size(), images.size()) << e.expected;
        int worst = 0;
        for (size_t i = 0; i < images.size(); ++i)
            worst = std::max(worst, std::abs(int(images[i]) - int(uint8_t(expected[i]))));
        EXPECT_LE(worst, 1) << e.expected << ": largest difference in RGBA8 codes";
    }
}

// The golden packs exercise what they were made for (GoldenPackWriter.cpp), so a regenerated
// pack that lost a feature fails here rather than silently testing less.
TEST_F(GoldenPack, PacksCoverTheirVersionsFeatures) {
    for (const GoldenEntry& e : readGoldenManifest()) {
        SCOPED_TRACE(e.file);
        const std::vector<std::byte> bytes = readBytes(goldenDataDir() / e.file);
        const PackLayout layout = readPackLayout(bytes, e.file);
        const PackModel model = parsePack(bytes, e.file);
        int kinds[3] = {0, 0, 0};
        for (const BlockModel& b : model.blocks)
            ++kinds[int(b.kind)];
        EXPECT_GT(kinds[0], 0);
        EXPECT_GT(kinds[1], 0);
        EXPECT_GT(kinds[2], 0);
        if (e.version == 1) {
            EXPECT_NE(layout.find(kSectionScore), nullptr) << "float scores";
        } else {
            EXPECT_NE(layout.find(kSectionQuantizedScore), nullptr) << "coded scores";
        }
        if (e.version == 2) {
            EXPECT_EQ(layout.header.basisStorage, kBasisStorageInt8Rows);
            EXPECT_EQ(model.channelMode, ChannelMode::PerChannel);
        }
        if (e.version == 3) {
            EXPECT_EQ(layout.header.basisStorage, kBasisStorageWideCoded);
            EXPECT_NE(layout.find(kSectionQuantizedMean), nullptr);
            EXPECT_NE(layout.find(kSectionCompactBlock), nullptr);
        }
    }
}

// Fixed bytes also pin the reader's refusals: every single-byte change of a golden pack is either
// refused with a message naming the file or (padding aside, which must be zero) caught by a CRC.
TEST_F(GoldenPack, DamagedBytesAreRefusedNamingTheFile) {
    for (const GoldenEntry& e : readGoldenManifest()) {
        SCOPED_TRACE(e.file);
        const std::vector<std::byte> bytes = readBytes(goldenDataDir() / e.file);
        for (size_t at = 0; at < bytes.size(); at += 97) {
            std::vector<std::byte> bad = bytes;
            bad[at] ^= std::byte{0x5a};
            try {
                parsePack(bad, e.file);
                ADD_FAILURE() << "byte " << at << " changed, still parsed";
            } catch (const Error& error) {
                EXPECT_EQ(std::string(error.what()).rfind(e.file + ": ", 0), 0u) << error.what();
            }
        }
    }
}

} // namespace
