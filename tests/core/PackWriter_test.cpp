#include "PackTestModels.h"
#include "TestSupport.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackReader.h"

#include <cstring>
#include <functional>
#include <gtest/gtest.h>

using namespace eigenpack;
using eigenpack::test::kFullRecords;
using eigenpack::test::makeTestModel;

namespace {

std::string serializeError(const PackModel& model) {
    try {
        serializePack(model);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(PackWriter, SameModelGivesSameBytes) {
    for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
        const PackModel a = makeTestModel(ChannelMode::PerChannel, storage, 11);
        const PackModel b = makeTestModel(ChannelMode::PerChannel, storage, 11); // built separately
        const std::vector<std::byte> bytes = serializePack(a);
        EXPECT_EQ(serializePack(a), bytes);
        EXPECT_EQ(serializePack(b), bytes);
        EXPECT_NE(serializePack(makeTestModel(ChannelMode::PerChannel, storage, 12)), bytes);
    }
}

TEST(PackWriter, LayoutIsAlignedContiguousAndSizedByTheModel) {
    for (StorageType storage : {StorageType::Float32, StorageType::Float16}) {
        const PackModel model = makeTestModel(ChannelMode::JointRgba, storage);
        const std::vector<std::byte> bytes = serializePack(model, kFullRecords);
        EXPECT_EQ(bytes.size(), packFileSize(model, kFullRecords));
        EXPECT_EQ(bytes.size() % kPackAlignment, 0u);
        const PackLayout layout = readPackLayout(bytes);
        ASSERT_EQ(layout.sections.size(), kPackSections.size());
        uint64_t means = 0, bases = 0, eigenvalues = 0;
        for (const BlockModel& b : model.blocks) {
            means += b.mean.size();
            bases += b.basis.size();
            eigenvalues += size_t(b.k);
        }
        const uint64_t element = storage == StorageType::Float16 ? 2 : 4;
        const uint64_t expected[] = {8 * uint64_t(model.viewCount()),
                                     64 * model.blocks.size(),
                                     element * means,
                                     element * bases,
                                     4 * model.scores.size(),
                                     8 * model.blocks.size() + 4 * eigenvalues}; // float32 from v3
        uint64_t end = kPackHeaderSize + kPackSections.size() * kPackSectionEntrySize;
        for (size_t i = 0; i < layout.sections.size(); ++i) {
            const PackSectionEntry& e = layout.sections[i];
            EXPECT_EQ(e.id, kPackSections[i]);
            EXPECT_EQ(e.offset % kPackAlignment, 0u);
            EXPECT_EQ(e.offset, packAlignUp(end)) << packFourCcName(e.id); // no gap beyond alignment
            EXPECT_EQ(e.size, expected[i]) << packFourCcName(e.id);
            end = e.offset + e.size;
        }
        EXPECT_EQ(bytes.size(), packAlignUp(end));

        const PackHeader h = layout.header;
        EXPECT_EQ(h.version, kPackFormatVersion);
        EXPECT_EQ(h.fileSize, bytes.size());
        EXPECT_EQ(h.imageWidth, 10u);
        EXPECT_EQ(h.imageHeight, 6u);
        EXPECT_EQ(h.cellSize, 4u);
        EXPECT_EQ(h.gridColumns, 3u);
        EXPECT_EQ(h.gridRows, 2u);
        EXPECT_EQ(h.viewCount, uint32_t(model.viewCount()));
        EXPECT_EQ(h.blockCount, uint32_t(model.blocks.size()));
        EXPECT_EQ(h.scoresPerView, model.scoresPerView);
        EXPECT_EQ(h.storage, uint8_t(storage));
        EXPECT_EQ(h.scoreStorage, uint8_t(StorageType::Float32));
        EXPECT_EQ(std::memcmp(bytes.data(), "EPCK", 4), 0);
    }
}

TEST(PackWriter, BlockRecordsHoldRunningOffsets) {
    const PackModel model = makeTestModel(ChannelMode::PerChannel, StorageType::Float16);
    const std::vector<std::byte> bytes = serializePack(model, kFullRecords);
    const PackSectionEntry blck = *readPackLayout(bytes).find(kSectionBlock);
    uint64_t mean = 0, basis = 0, eigen = 0;
    for (size_t b = 0; b < model.blocks.size(); ++b) {
        const BlockModel& m = model.blocks[b];
        const PackBlockRecord r =
            decodePackBlockRecord(bytes.data() + blck.offset + b * kPackBlockRecordSize);
        EXPECT_EQ(r.cell, uint32_t(m.cell));
        EXPECT_EQ(r.x, uint32_t(m.x));
        EXPECT_EQ(r.width, uint32_t(m.width));
        EXPECT_EQ(r.firstChannel, m.firstChannel);
        EXPECT_EQ(r.kind, uint8_t(m.kind));
        EXPECT_EQ(r.k, uint32_t(m.k));
        EXPECT_EQ(r.valueCount, uint32_t(m.valueCount()));
        EXPECT_EQ(r.meanOffset, mean);
        EXPECT_EQ(r.basisOffset, basis);
        EXPECT_EQ(r.eigenOffset, eigen);
        EXPECT_EQ(r.scoreOffset, model.scoreOffset[b]);
        mean += m.mean.size();
        basis += m.basis.size();
        eigen += size_t(m.k);
    }
}

TEST(PackWriter, Fp16HalvesMeansAndBasesButNotScores) {
    const PackModel a = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    PackModel b = a;
    b.storage = StorageType::Float16;
    const PackLayout la = readPackLayout(serializePack(a));
    const PackLayout lb = readPackLayout(serializePack(b));
    EXPECT_EQ(lb.find(kSectionMean)->size * 2, la.find(kSectionMean)->size);
    EXPECT_EQ(lb.find(kSectionBasis)->size * 2, la.find(kSectionBasis)->size);
    EXPECT_EQ(lb.find(kSectionScore)->size, la.find(kSectionScore)->size);
    EXPECT_EQ(lb.find(kSectionEigen)->size, la.find(kSectionEigen)->size);
}

TEST(PackWriter, RejectsInconsistentModels) {
    const PackModel good = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
    ASSERT_EQ(serializeError(good), "");
    const auto expectError = [&](const std::function<void(PackModel&)>& edit, const std::string& part) {
        PackModel m = good;
        edit(m);
        const std::string message = serializeError(m);
        EXPECT_NE(message.find("pack model: " + part), std::string::npos) << message;
    };
    expectError([](PackModel& m) { m.blocks[2].mean.pop_back(); }, "section BLCK: block 2: mean has");
    expectError([](PackModel& m) { m.blocks[0].mean.push_back(1); },
                "section BLCK: block 0: mean has 1 values");
    expectError([](PackModel& m) { m.blocks[2].basis.pop_back(); }, "section BLCK: block 2: basis has");
    expectError([](PackModel& m) { m.blocks[2].eigenvalues.clear(); },
                "section BLCK: block 2: 0 eigenvalues");
    expectError([](PackModel& m) { m.blocks[2].k = 9999; }, "section BLCK: block 2: k = 9999 outside");
    expectError([](PackModel& m) { m.blocks[1].k = 1; }, "section BLCK: block 1: k = 1 on a Constant block");
    expectError([](PackModel& m) { m.blocks[2].y += 1; },
                "section BLCK: block 2: rect (8, 1, 2x4) is not cell 2");
    expectError([](PackModel& m) { m.blocks[2].width = 4; },
                "section BLCK: block 2: cell rect (8, 0, 4x4) outside");
    expectError([](PackModel& m) { m.blocks[2].cell = 6; },
                "section BLCK: block 2: cell 6 outside the 3x2 grid");
    expectError([](PackModel& m) { m.blocks[2].channelCount = 1; }, "section BLCK: block 2: channels");
    expectError([](PackModel& m) { m.blocks[2].kind = BlockKind(3); },
                "section BLCK: block 2: unknown block kind 3");
    expectError([](PackModel& m) { m.channelMode = ChannelMode::PerChannel; },
                "section BLCK: block 0: channels");
    expectError([](PackModel& m) { m.channelMode = ChannelMode(2); }, "header: unknown channel mode 2");
    expectError([](PackModel& m) { m.storage = StorageType(2); }, "header: unknown storage type 2");
    expectError([](PackModel& m) { m.scores.pop_back(); }, "section SCOR:");
    expectError([](PackModel& m) { m.scoreOffset.pop_back(); }, "section BLCK: 5 score offsets for 6 blocks");
    expectError([](PackModel& m) { m.scoreOffset[5] = m.scoresPerView; }, "section BLCK: block 5: scores [");
    expectError([](PackModel& m) { m.cellSize = 0; }, "header: cell size 0");
    expectError([](PackModel& m) { m.imageWidth = 70000; }, "header: image size 70000x6");
    expectError(
        [](PackModel& m) {
            m.blocks.push_back(m.blocks[3]);
            m.scoreOffset.push_back(0);
        },
        "section BLCK: blocks 3 and 6 both cover cell 3");
}

TEST(PackWriter, WritePackIsAtomicAndNamesThePath) {
    const auto dir = eigenpack::test::tempDir();
    const PackModel model = makeTestModel(ChannelMode::JointRgba, StorageType::Float16);
    const auto path = dir / "a.epk";
    writePack(path, model);
    EXPECT_EQ(std::filesystem::file_size(path), packFileSize(model));
    EXPECT_EQ(serializePack(readPack(path)), serializePack(model));
    // Nothing but the pack is left beside it (no temporary files).
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()),
              1);

    const auto bad = dir / "no-such-dir" / "b.epk";
    try {
        writePack(bad, model);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
}
