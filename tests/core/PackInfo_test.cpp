#include "PackTestModels.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace eigenpack;
using eigenpack::test::kFullRecords;
using eigenpack::test::makeTestModel;

TEST(PackInfo, BytesBySectionAddUpToThePack) {
    const PackModel model = makeTestModel(ChannelMode::PerChannel, StorageType::Float16);
    const std::vector<std::byte> bytes = serializePack(model, kFullRecords);
    const std::vector<SectionBytes> parts = bytesBySection(bytes);
    ASSERT_EQ(parts.size(), 2 + kPackSections.size() + 1);
    uint64_t sum = 0;
    for (const SectionBytes& p : parts)
        sum += p.bytes;
    EXPECT_EQ(sum, bytes.size());
    EXPECT_EQ(parts[0].id, "header");
    EXPECT_EQ(parts[0].bytes, 64u);
    EXPECT_EQ(parts[1].id, "section table");
    EXPECT_EQ(parts[1].bytes, 6u * 32u);
    const PackLayout layout = readPackLayout(bytes);
    for (size_t i = 0; i < kPackSections.size(); ++i) {
        EXPECT_EQ(parts[2 + i].id, packFourCcName(kPackSections[i]));
        EXPECT_EQ(parts[2 + i].bytes, layout.sections[i].size);
    }
    EXPECT_EQ(parts.back().id, "padding");
    EXPECT_LT(parts.back().bytes, 7u * 64u); // at most 63 bytes after the table and each section

    std::vector<std::byte> broken = bytes;
    broken[100] ^= std::byte{1};
    EXPECT_THROW(bytesBySection(broken), Error);
}

TEST(PackInfo, KStatsCountKindsAndSummariseK) {
    // makeTestModel: block 0 Empty, block 1 Constant, blocks 2.. Pca with k = 1 + b % 3.
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float32); // 6 blocks
    const PackKStats s = packKStats(model);
    // k = 0, 0, 3, 1, 2, 3
    EXPECT_EQ(s.emptyBlocks, 1);
    EXPECT_EQ(s.constantBlocks, 1);
    EXPECT_EQ(s.pcaBlocks, 4);
    EXPECT_EQ(s.minK, 0);
    EXPECT_EQ(s.maxK, 3);
    EXPECT_EQ(s.totalK, 9u);
    EXPECT_DOUBLE_EQ(s.meanK, 1.5);
    EXPECT_DOUBLE_EQ(s.medianK, 1.5); // sorted 0 0 1 2 3 3
    double discarded = 0, total = 0;
    for (const BlockModel& b : model.blocks) {
        discarded += b.discardedEnergy;
        total += b.totalEnergy;
    }
    EXPECT_DOUBLE_EQ(s.retainedEnergy, 1 - discarded / total);
}

TEST(PackInfo, JsonHoldsHeaderSectionsAndStats) {
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float16);
    const std::vector<std::byte> bytes = serializePack(model);
    const nlohmann::json j = nlohmann::json::parse(packInfoJson(model, bytes));
    EXPECT_EQ(j.at("format_version"), kPackFormatVersion);
    EXPECT_EQ(j.at("image_width"), 10);
    EXPECT_EQ(j.at("image_height"), 6);
    EXPECT_EQ(j.at("cell_size"), 4);
    EXPECT_EQ(j.at("grid_columns"), 3);
    EXPECT_EQ(j.at("grid_rows"), 2);
    EXPECT_EQ(j.at("channel_mode"), "joint_rgba");
    EXPECT_EQ(j.at("storage"), "fp16");
    EXPECT_EQ(j.at("score_storage"), "fp32");
    EXPECT_EQ(j.at("basis_coding"), model.quantizedBasis ? "levels" : "float");
    EXPECT_EQ(j.at("view_count"), model.viewCount());
    EXPECT_EQ(j.at("block_count"), model.blocks.size());
    EXPECT_EQ(j.at("scores_per_view"), model.scoresPerView);
    EXPECT_EQ(j.at("pack_bytes"), bytes.size());
    uint64_t sum = 0;
    for (const SectionBytes& p : bytesBySection(bytes)) {
        EXPECT_EQ(j.at("bytes_by_section").at(p.id), p.bytes) << p.id;
        sum += p.bytes;
    }
    EXPECT_EQ(sum, j.at("pack_bytes").get<uint64_t>());
    EXPECT_EQ(j.at("k").at("max"), 3);
    EXPECT_EQ(j.at("k").at("total"), 9);
    EXPECT_DOUBLE_EQ(j.at("k").at("median").get<double>(), 1.5);
    EXPECT_EQ(j.at("blocks").at("pca"), 4);
    EXPECT_EQ(j.at("blocks").at("empty"), 1);
}

TEST(PackInfo, TextNamesEverySectionAndTheStats) {
    const PackModel model = makeTestModel(ChannelMode::PerChannel, StorageType::Float32);
    const std::vector<std::byte> bytes = serializePack(model, kFullRecords);
    const std::string text = packInfoText(model, bytes);
    for (const char* id : {"VIEW", "BLCK", "MEAN", "BASE", "SCOR", "EIGV", "header", "padding"})
        EXPECT_NE(text.find(id), std::string::npos) << id << "\n" << text;
    EXPECT_NE(text.find("pack format v" + std::to_string(kPackFormatVersion) + ", " +
                        std::to_string(bytes.size()) + " bytes"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("per_channel"), std::string::npos);
    EXPECT_NE(text.find("1 empty, 1 constant, 22 pca"), std::string::npos) << text;
}
