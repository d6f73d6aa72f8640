#include "BakeTestSupport.h"
#include "eigenpack/core/Bake.h"
#include "eigenpack/core/StreamingBake.h"
#include "eigenpack/player/Error.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <gtest/gtest.h>
#include <limits>
#include <mutex>
#include <random>
#include <string>

using namespace eigenpack;
using eigenpack::test::expectIdentical;
using eigenpack::test::syntheticBakeSet;

namespace {

// Cuts rows [firstRow, firstRow + rowCount) out of the whole images.
BandSource bandsOf(const ImageSet& set) {
    return [&set](int firstRow, int rowCount, std::vector<ImageRGBA>& views) {
        for (size_t v = 0; v < views.size(); ++v) {
            const ImageRGBA& img = set.images[v];
            views[v] = ImageRGBA(img.width, rowCount);
            std::memcpy(views[v].rgba.data(), img.pixel(0, firstRow), views[v].rgba.size() * sizeof(float));
        }
    };
}

BakeSettings settings(ChannelMode mode, BudgetMode budget, int threads) {
    BakeSettings s;
    s.cellSize = 5;
    s.channelMode = mode;
    s.budget.mode = budget;
    s.budget.fixedK = 3;
    s.budget.explainedVariance = 0.999;
    s.threads = threads;
    return s;
}

std::string streamError(const ViewSet& viewSet, int w, int h, const BandSource& source, const BakeSettings& s,
                        const StreamingBakeSettings& stream = {}, const BakeProgress& progress = {}) {
    try {
        bakePackStreamed(viewSet, w, h, source, s, stream, progress);
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

} // namespace

// The invariant: the streamed pack is bakePack's, bit for bit, for every band height (one cell
// row, two, a band taller than the image), both channel modes, both budgets and thread counts.
TEST(StreamingBake, BitIdenticalToBakePackOnTheWholeSet) {
    const ImageSet set = syntheticBakeSet();
    for (ChannelMode mode : {ChannelMode::JointRgba, ChannelMode::PerChannel})
        for (BudgetMode budget : {BudgetMode::FixedK, BudgetMode::ExplainedVariance}) {
            const PackModel whole = bakePack(set, settings(mode, budget, 1));
            int kinds[3] = {0, 0, 0};
            for (const BlockModel& b : whole.blocks)
                ++kinds[int(b.kind)];
            ASSERT_GT(kinds[int(BlockKind::Empty)], 0); // every block kind is exercised
            ASSERT_GT(kinds[int(BlockKind::Constant)], 0);
            ASSERT_GT(kinds[int(BlockKind::Pca)], 0);
            for (int bandCellRows : {1, 2, 50})
                for (int threads : {1, 3}) {
                    SCOPED_TRACE("band cell rows " + std::to_string(bandCellRows) + ", threads " +
                                 std::to_string(threads));
                    StreamingBakeStats stats;
                    PackModel streamed =
                        bakePackStreamed(set.viewSet, set.width(), set.height(), bandsOf(set),
                                         settings(mode, budget, threads), {bandCellRows}, {}, &stats);
                    expectIdentical(whole, streamed);
                    const int bandRows = std::min(17, 5 * bandCellRows);
                    EXPECT_EQ(stats.bandRows, bandRows);
                    EXPECT_EQ(stats.bands, (17 + bandRows - 1) / bandRows);
                    // The first two bands at once (bands 1 and 2 are no larger), or the only band.
                    const size_t heldRows = size_t(std::min(17, 2 * bandRows));
                    EXPECT_EQ(stats.peakBandBytes, size_t(set.size()) * 23 * heldRows * 4 * sizeof(float));
                    EXPECT_GE(stats.wallSeconds, stats.bakeSeconds);
                }
        }
}

// Bands are requested in row order, each exactly once; band j + 2 only after band j is baked
// (so at most two are alive), and band j + 1 is produced while band j is being baked (overlap):
// the bake of band 0 blocks until the producer has started band 1, which a serial pipeline
// never does (the wait then times out and the test fails).
TEST(StreamingBake, ProducesTheNextBandWhileBakingAndHoldsAtMostTwo) {
    const ImageSet set = syntheticBakeSet();
    const BandSource cut = bandsOf(set);
    const int blocksPerBand = 5; // 5 columns of cells, joint RGBA
    std::mutex lock;
    std::condition_variable changed;
    std::vector<int> requested;
    int done = 0;
    bool overlapSeen = false;
    std::string orderError;
    BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& views) {
        {
            std::lock_guard guard(lock);
            const int band = firstRow / 5;
            if (firstRow != 5 * int(requested.size()) || rowCount != std::min(5, 17 - firstRow))
                orderError = "unexpected rows " + std::to_string(firstRow) + " + " + std::to_string(rowCount);
            if (band >= 2 && done < (band - 1) * blocksPerBand)
                orderError = "band " + std::to_string(band) + " requested before band " +
                             std::to_string(band - 2) + " was baked (" + std::to_string(done) +
                             " blocks done)";
            requested.push_back(firstRow);
        }
        changed.notify_all();
        cut(firstRow, rowCount, views);
    };
    BakeProgress progress;
    progress.report = [&](const char*, int d, int) {
        std::unique_lock guard(lock);
        done = d;
        if (d == 1) // a block of band 0 is being baked: band 1 must be in production now
            overlapSeen =
                changed.wait_for(guard, std::chrono::seconds(10), [&] { return requested.size() >= 2; });
    };
    PackModel streamed = bakePackStreamed(
        set.viewSet, 23, 17, source, settings(ChannelMode::JointRgba, BudgetMode::FixedK, 1), {1}, progress);
    EXPECT_TRUE(orderError.empty()) << orderError;
    EXPECT_TRUE(overlapSeen) << "band 1 was not produced while band 0 was baked";
    EXPECT_EQ(requested, (std::vector<int>{0, 5, 10, 15}));
    expectIdentical(bakePack(set, settings(ChannelMode::JointRgba, BudgetMode::FixedK, 1)), streamed);
}

TEST(StreamingBake, RejectsBadBandsNamingTheViewAndRows) {
    const ImageSet set = syntheticBakeSet();
    const BakeSettings s = settings(ChannelMode::JointRgba, BudgetMode::FixedK, 2);
    const BandSource cut = bandsOf(set);

    // A NaN in view 7 at whole-image pixel (6, 12): band rows 10..14, named in image coordinates.
    std::string e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            if (first == 10) views[7].pixel(6, 2)[1] = std::numeric_limits<float>::quiet_NaN();
        },
        s);
    EXPECT_TRUE(contains(e, "band rows 10..14")) << e;
    EXPECT_TRUE(contains(e, "view 7 (azimuth 210")) << e;
    EXPECT_TRUE(contains(e, "non-finite value (NaN) at pixel (6, 12) channel 1")) << e;

    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            if (first == 15) views[30].pixel(22, 1)[3] = std::numeric_limits<float>::infinity();
        },
        s);
    EXPECT_TRUE(contains(e, "band rows 15..16: view 30 ")) << e;
    EXPECT_TRUE(contains(e, "(infinity) at pixel (22, 16) channel 3")) << e;

    // Wrong size: a view of the wrong height, or width.
    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            if (first == 5) views[4] = ImageRGBA(23, rows + 1);
        },
        s);
    EXPECT_TRUE(
        contains(e, "band rows 5..9: view 4 (azimuth 120, elevation -80) is 23x6 but the band needs 23x5"))
        << e;
    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            views[0] = ImageRGBA(22, rows);
        },
        s);
    EXPECT_TRUE(
        contains(e, "band rows 0..4: view 0 (azimuth 0, elevation -80) is 22x5 but the band needs 23x5"))
        << e;
    // A view whose float count does not match its size.
    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            views[2].rgba.pop_back();
        },
        s);
    EXPECT_TRUE(contains(e, "view 2 (azimuth 60, elevation -80) holds 459 floats")) << e;
    // The wrong number of views.
    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            cut(first, rows, views);
            views.pop_back();
        },
        s);
    EXPECT_TRUE(contains(e, "band rows 0..4: the band source gave 35 images, the view set has 36 views"))
        << e;
    // The source's own error passes through unchanged.
    e = streamError(
        set.viewSet, 23, 17,
        [&](int first, int rows, std::vector<ImageRGBA>& views) {
            if (first == 10) throw Error("volume.raw", "read failed");
            cut(first, rows, views);
        },
        s);
    EXPECT_TRUE(contains(e, "volume.raw")) << e;
    EXPECT_TRUE(contains(e, "read failed")) << e;

    // Bad settings.
    EXPECT_TRUE(contains(streamError(set.viewSet, 23, 17, cut, s, {0}),
                         "a band must hold at least one row of cells, got 0"));
    EXPECT_TRUE(contains(streamError(ViewSet{}, 23, 17, cut, s), "the view set has no views"));
    EXPECT_TRUE(contains(streamError(set.viewSet, 23, 17, BandSource{}, s), "no band source"));
    BakeSettings big = s;
    big.cellSize = 18;
    EXPECT_TRUE(
        contains(streamError(set.viewSet, 23, 17, cut, big), "cell size 18 is larger than the 23x17 image"));
    BakeSettings threads = s;
    threads.threads = -1;
    EXPECT_TRUE(
        contains(streamError(set.viewSet, 23, 17, cut, threads), "thread count must not be negative"));
    BakeSettings budget = s;
    budget.budget.fixedK = 0;
    EXPECT_TRUE(contains(streamError(set.viewSet, 23, 17, cut, budget), "fixed k must be at least 1"));
}

TEST(StreamingBake, CancelStopsTheBake) {
    const ImageSet set = syntheticBakeSet();
    const BakeSettings s = settings(ChannelMode::JointRgba, BudgetMode::FixedK, 2);
    std::atomic<int> calls{0};
    BandSource counted = [&, cut = bandsOf(set)](int first, int rows, std::vector<ImageRGBA>& views) {
        ++calls;
        cut(first, rows, views);
    };
    std::atomic<bool> cancel{true};
    BakeProgress progress;
    progress.cancel = &cancel;
    EXPECT_EQ(streamError(set.viewSet, 23, 17, counted, s, {}, progress), "bake cancelled");
    EXPECT_EQ(calls.load(), 0); // cancelled before the first band was rendered

    cancel = false;
    progress.report = [&](const char*, int d, int) {
        if (d == 3) cancel = true;
    };
    EXPECT_EQ(streamError(set.viewSet, 23, 17, counted, s, {}, progress), "bake cancelled");
    EXPECT_LE(calls.load(), 2); // band 0 and at most the one already in production
}
