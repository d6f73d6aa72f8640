// Two-stage pipeline: a producer thread (std::async) fills band i + 1 while this thread bakes
// the blocks of band i. A band is only requested once the band before the one being baked is
// released, so at most two are alive. The per-block work is detail::bakeBlockRange, the code
// bakePack runs, on an ImageSet whose images are the band's rows: the same pixels give the same
// bits.
#include "eigenpack/core/StreamingBake.h"

#include "BakeDetail.h"
#include "eigenpack/core/CellGrid.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <chrono>
#include <future>
#include <string>

namespace eigenpack {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Band {
    ImageSet images; // images only; the view set stays with the caller
    int firstRow = 0;
    int rowCount = 0;
    double seconds = 0;
    size_t bytes = 0;
};

std::string rowsText(int firstRow, int rowCount) {
    std::string s = "rows ";
    s.append(std::to_string(firstRow)).append("..").append(std::to_string(firstRow + rowCount - 1));
    return s;
}

} // namespace

PackModel bakePackStreamed(const ViewSet& viewSet, int width, int height, const BandSource& source,
                           const BakeSettings& s, const StreamingBakeSettings& stream,
                           const BakeProgress& progress, StreamingBakeStats* stats) {
    const auto start = Clock::now();
    const detail::StreamingBands layout =
        detail::streamingBands(viewSet, width, height, s, stream.bandCellRows, bool(source));
    const CellGrid& grid = layout.grid;
    const int bandRows = layout.bandRows, bandCount = layout.bandCount;
    const int views = viewSet.size();

    PackModel pack = detail::packSkeleton(viewSet, grid, s);
    const int blockCount = int(pack.blocks.size());
    std::vector<std::vector<float>> blockScores(static_cast<size_t>(blockCount));
    std::vector<int> blockK(stream.bandBaked ? size_t(blockCount) : 0);
    detail::BlockCounter counter{0, blockCount};
    auto cancelled = [&] { return progress.cancel && progress.cancel->load(); };

    auto produce = [&](int index) {
        Band band;
        band.firstRow = index * bandRows;
        band.rowCount = std::min(bandRows, height - band.firstRow);
        if (cancelled()) return band; // the consumer throws "bake cancelled"
        const auto t0 = Clock::now();
        band.images.images.resize(size_t(views));
        source(band.firstRow, band.rowCount, band.images.images);
        band.seconds = secondsSince(t0);
        std::string context = "bake: band ";
        context.append(rowsText(band.firstRow, band.rowCount)).append(": ");
        if (band.images.size() != views) {
            std::string m = context;
            m.append("the band source gave ").append(std::to_string(band.images.size()));
            m.append(" images, the view set has ").append(std::to_string(views)).append(" views");
            throw Error(m);
        }
        for (int v = 0; v < views; ++v) {
            const ImageRGBA& img = band.images.images[size_t(v)];
            detail::validateViewImage(context, viewSet, v, img, width, band.rowCount, band.firstRow, true);
            band.bytes += img.rgba.size() * sizeof(float);
        }
        return band;
    };

    StreamingBakeStats st;
    st.bands = bandCount;
    st.bandRows = bandRows;
    const int threads = detail::bakeThreads(s);
    std::future<Band> pending = std::async(std::launch::async, produce, 0);
    size_t previousBytes = 0;
    int nextBlock = 0;
    for (int i = 0; i < bandCount; ++i) {
        const auto tWait = Clock::now();
        Band band = pending.get(); // rethrows the producer's error
        st.waitSeconds += secondsSince(tWait);
        if (cancelled()) throw Error("bake cancelled");
        st.produceSeconds += band.seconds;
        // Held while band i - 1 was baked: it and this one.
        st.peakBandBytes = std::max(st.peakBandBytes, previousBytes + band.bytes);
        previousBytes = band.bytes;
        if (i + 1 < bandCount) pending = std::async(std::launch::async, produce, i + 1);

        // The band's blocks are contiguous: the layout is cell-major, cells row-major.
        const int begin = nextBlock;
        const int end = detail::bandBlockEnd(pack, begin, band.firstRow + band.rowCount);
        nextBlock = end;
        const auto tBake = Clock::now();
        // On a throw here `pending`'s destructor waits for the band in production: no thread outlives the
        // call.
        detail::bakeBlockRange(band.images, band.firstRow, s, pack, begin, end, blockScores, threads,
                               progress, counter);
        if (stream.bandBaked) {
            for (int b = begin; b < end; ++b) // k is the scores' layout: fixed once baked
                blockK[size_t(b)] = pack.blocks[size_t(b)].k;
            stream.bandBaked(band.images, band.firstRow, pack, begin, end, blockScores);
            for (int b = begin; b < end; ++b)
                if (pack.blocks[size_t(b)].k != blockK[size_t(b)])
                    throw Error("bake: internal error, a band hook changed a block's k");
        }
        st.bakeSeconds += secondsSince(tBake);
    }
    if (nextBlock != blockCount) throw Error("bake: internal error, blocks left outside every band");
    detail::assembleScores(pack, blockScores);
    st.wallSeconds = secondsSince(start);
    st.overlapSeconds = std::max(0.0, st.produceSeconds + st.bakeSeconds - st.wallSeconds);
    if (stats) *stats = st;
    return pack;
}

} // namespace eigenpack
