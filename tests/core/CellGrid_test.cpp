#include "eigenpack/core/CellGrid.h"
#include "eigenpack/player/Error.h"

#include <gtest/gtest.h>
#include <numeric>
#include <string>

using namespace eigenpack;

namespace {

std::string errorOf(int w, int h, int cell) {
    try {
        makeCellGrid(w, h, cell);
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

// A distinct, recomputable value for every (view, pixel, channel).
float probe(int view, int x, int y, int c) {
    return float(view * 100000 + y * 1000 + x * 10 + c);
}

ImageSet probeSet(int views, int w, int h) {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = views, .elevationCount = 1});
    for (int v = 0; v < views; ++v) {
        ImageRGBA img(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 4; ++c)
                    img.pixel(x, y)[c] = probe(v, x, y, c);
        set.images.push_back(std::move(img));
    }
    return set;
}

} // namespace

TEST(CellGrid, ClippedCellsTileTheImageExactly) {
    for (auto [w, h, cell] : {std::tuple{23, 17, 5}, std::tuple{23, 17, 1}, std::tuple{23, 17, 17},
                              std::tuple{64, 64, 10}, std::tuple{20, 10, 10}}) {
        SCOPED_TRACE(testing::Message() << w << "x" << h << " cell " << cell);
        CellGrid g = makeCellGrid(w, h, cell);
        EXPECT_EQ(g.columns(), (w + cell - 1) / cell);
        EXPECT_EQ(g.rows(), (h + cell - 1) / cell);
        EXPECT_EQ(g.cellCount(), g.columns() * g.rows());
        std::vector<int> covered(size_t(w) * size_t(h), 0);
        for (int i = 0; i < g.cellCount(); ++i) {
            CellRect r = g.cellRect(i);
            EXPECT_EQ(r.x, (i % g.columns()) * cell);
            EXPECT_EQ(r.y, (i / g.columns()) * cell);
            EXPECT_GE(r.width, 1);
            EXPECT_GE(r.height, 1);
            EXPECT_LE(r.width, cell);
            EXPECT_LE(r.height, cell);
            for (int y = r.y; y < r.y + r.height; ++y)
                for (int x = r.x; x < r.x + r.width; ++x)
                    ++covered[size_t(y) * size_t(w) + size_t(x)];
        }
        for (int c : covered)
            ASSERT_EQ(c, 1);
    }
    CellGrid g = makeCellGrid(23, 17, 5);
    CellRect corner = g.cellRect(g.cellCount() - 1);
    EXPECT_EQ(corner.width, 3);
    EXPECT_EQ(corner.height, 2);
    EXPECT_THROW(g.cellRect(g.cellCount()), Error);
    EXPECT_THROW(g.cellRect(-1), Error);
}

TEST(CellGrid, RejectsImpossibleSettings) {
    EXPECT_NE(errorOf(23, 17, 0).find("cell size must be 1.."), std::string::npos);
    EXPECT_NE(errorOf(23, 17, -3).find("got -3"), std::string::npos);
    EXPECT_NE(errorOf(23, 17, 18).find("cell size 18 is larger than the 23x17 image"), std::string::npos)
        << errorOf(23, 17, 18);
    EXPECT_NE(errorOf(0, 17, 4).find("image size 0x17 is empty"), std::string::npos);
    EXPECT_NE(errorOf(4096, 4096, kMaxCellSize + 1).find("cell size must be 1.."), std::string::npos);
    EXPECT_EQ(errorOf(4096, 4096, kMaxCellSize), "no error");
}

TEST(CellGrid, BlockLayoutCoversEveryValueOnceInBothModes) {
    CellGrid g = makeCellGrid(23, 17, 5);
    std::vector<BlockModel> joint = blockLayout(g, ChannelMode::JointRgba);
    std::vector<BlockModel> split = blockLayout(g, ChannelMode::PerChannel);
    ASSERT_EQ(joint.size(), size_t(g.cellCount()));
    ASSERT_EQ(split.size(), size_t(g.cellCount()) * 4);
    auto total = [](const std::vector<BlockModel>& bs) {
        return std::accumulate(bs.begin(), bs.end(), 0,
                               [](int s, const BlockModel& b) { return s + b.valueCount(); });
    };
    EXPECT_EQ(total(joint), 23 * 17 * 4);
    EXPECT_EQ(total(split), 23 * 17 * 4);
    for (size_t i = 0; i < joint.size(); ++i) {
        CellRect r = g.cellRect(int(i));
        EXPECT_EQ(joint[i].cell, int(i));
        EXPECT_EQ(joint[i].x, r.x);
        EXPECT_EQ(joint[i].y, r.y);
        EXPECT_EQ(joint[i].width, r.width);
        EXPECT_EQ(joint[i].height, r.height);
        EXPECT_EQ(joint[i].firstChannel, 0);
        EXPECT_EQ(joint[i].channelCount, 4);
        EXPECT_EQ(joint[i].k, 0);
        EXPECT_TRUE(joint[i].mean.empty());
        for (int c = 0; c < 4; ++c) {
            const BlockModel& b = split[i * 4 + size_t(c)];
            EXPECT_EQ(b.cell, int(i));
            EXPECT_EQ(b.x, r.x);
            EXPECT_EQ(b.width, r.width);
            EXPECT_EQ(b.firstChannel, c);
            EXPECT_EQ(b.channelCount, 1);
        }
    }
}

TEST(CellGrid, GatherFollowsThePackValueOrder) {
    ImageSet set = probeSet(3, 23, 17);
    CellGrid g = makeCellGrid(23, 17, 5);
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel}) {
        for (const BlockModel& b : blockLayout(g, mode)) {
            std::vector<float> out(size_t(b.valueCount()) * 3, -1.0f);
            gatherBlock(set, b, out);
            for (int v = 0; v < 3; ++v)
                for (int y = 0; y < b.height; ++y)
                    for (int x = 0; x < b.width; ++x)
                        for (int c = 0; c < b.channelCount; ++c) {
                            size_t at = size_t(v) * size_t(b.valueCount()) +
                                        size_t((y * b.width + x) * b.channelCount + c);
                            ASSERT_EQ(out[at], probe(v, b.x + x, b.y + y, b.firstChannel + c));
                        }
        }
    }
}

TEST(CellGrid, GatherRejectsWrongBuffersAndBlocks) {
    ImageSet set = probeSet(2, 8, 8);
    BlockModel b = blockLayout(makeCellGrid(8, 8, 4), ChannelMode::JointRgba)[3];
    std::vector<float> small(size_t(b.valueCount()));
    try {
        gatherBlock(set, b, small);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("buffer holds 64 floats, block needs 128"), std::string::npos)
            << e.what();
    }
    b.x = 6; // 4 wide from x = 6 runs off an 8 wide image
    std::vector<float> out(size_t(b.valueCount()) * 2);
    try {
        gatherBlock(set, b, out);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("outside the image of view 0"), std::string::npos) << e.what();
    }
}
