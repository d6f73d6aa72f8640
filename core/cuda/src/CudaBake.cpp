// The streaming GPU bake (CudaBake.h). Per band: the source renders into the device band; the
// band's blocks, grouped by value count (edge cells are smaller), are gathered and classified
// on the device; the groups' non-transparent blocks go through GpuPcaContext; the host turns the
// small results into BlockModels with the CPU bake's rules (BakeDetail.cpp's bakeGatheredBlock:
// Empty when transparent, Constant below the variance threshold or with k = 0, Pca otherwise).
#include "eigenpack/cuda/CudaBake.h"

#include "BakeDetail.h"
#include "CudaBakeKernels.h"
#include "CudaCheck.h"
#include "eigenpack/core/CellGrid.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/cuda/CudaPca.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <string>

namespace eigenpack {

using cuda::check;
using cuda::DeviceBuffer;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Ritz values at or below this fraction of the block's largest are float rounding of a zero
// eigenvalue (the GPU's Gram matrix is float: relative accuracy about 1e-7 of lambda_max), so
// they count as beyond the rank, as the CPU's kRankTolerance does in double.
constexpr double kGpuRankTolerance = 1e-6;

// The Gram matrices of one PCA launch stay under this many bytes (blocks of many values).
constexpr size_t kGramBytes = size_t(1) << 30;

// The components the budget can ask of a block: fixedK, or maxK to choose from.
int wantedK(const BudgetSettings& b) {
    return b.mode == BudgetMode::FixedK ? b.fixedK : b.maxK;
}

// Throws the CPU bake's named error for the first non-finite value of the band (downloaded).
[[noreturn]] void throwNonFinite(const ViewSet& viewSet, const float* deviceBand, int width, int firstRow,
                                 int rowCount) {
    const int views = viewSet.size();
    std::string context = "bake: band rows ";
    context.append(std::to_string(firstRow)).append("..").append(std::to_string(firstRow + rowCount - 1));
    context.append(": ");
    const size_t perView = size_t(width) * size_t(rowCount) * 4;
    for (int v = 0; v < views; ++v) {
        ImageRGBA img(width, rowCount);
        check(cudaMemcpy(img.rgba.data(), deviceBand + size_t(v) * perView, perView * sizeof(float),
                         cudaMemcpyDeviceToHost),
              "cudaMemcpy (band)");
        detail::validateViewImage(context, viewSet, v, img, width, rowCount, firstRow, true);
    }
    throw Error("bake: internal error, the device saw a non-finite value the host does not");
}

} // namespace

PackModel gpuBakePackStreamed(const ViewSet& viewSet, int width, int height, const DeviceBandSource& source,
                              const BakeSettings& s, const GpuBakeSettings& gpu, const BakeProgress& progress,
                              GpuBakeStats* stats) {
    const auto start = Clock::now();
    if (gpu.guard < 0 || gpu.iterations < 1)
        throw Error("gpu bake: need guard >= 0 and at least one iteration");
    if (viewSet.size() > 65535)
        throw Error("gpu bake: at most 65535 views, got " + std::to_string(viewSet.size()));
    const detail::StreamingBands layout =
        detail::streamingBands(viewSet, width, height, s, gpu.bandCellRows, bool(source));
    const CellGrid& grid = layout.grid;
    const int bandRows = layout.bandRows, bandCount = layout.bandCount;
    const int views = viewSet.size();
    GpuPcaContext context; // throws without a device

    PackModel pack = detail::packSkeleton(viewSet, grid, s);
    const int blockCount = int(pack.blocks.size());
    std::vector<std::vector<float>> blockScores(static_cast<size_t>(blockCount));
    auto cancelled = [&] { return progress.cancel && progress.cancel->load(); };
    const int threads = detail::bakeThreads(s);
    const int kWanted = wantedK(s.budget);

    GpuBakeStats st;
    st.bands = bandCount;
    st.bandRows = bandRows;
    st.deviceBandBytes = size_t(views) * size_t(bandRows) * size_t(width) * 4 * sizeof(float);
    DeviceBuffer<float> band(st.deviceBandBytes / sizeof(float));
    int nextBlock = 0, done = 0;
    for (int i = 0; i < bandCount; ++i) {
        if (cancelled()) throw Error("bake cancelled");
        const int firstRow = i * bandRows, rowCount = std::min(bandRows, height - firstRow);
        auto t = Clock::now();
        source(firstRow, rowCount, band.ptr);
        check(cudaDeviceSynchronize(), "band source");
        st.produceSeconds += since(t);

        const int begin = nextBlock;
        const int end = detail::bandBlockEnd(pack, begin, firstRow + rowCount);
        nextBlock = end;
        // Per value count, the band's blocks (a dropped alpha block holds nothing: done here).
        std::map<int, std::vector<int>> groups;
        for (int b = begin; b < end; ++b) {
            BlockModel& blk = pack.blocks[size_t(b)];
            if (s.dropAlpha && blk.firstChannel == 3 && blk.channelCount == 1) {
                blk.kind = BlockKind::Empty;
                blk.totalEnergy = blk.discardedEnergy = 0;
                continue;
            }
            groups[blk.valueCount()].push_back(b);
        }
        for (const auto& [values, members] : groups) {
            // ExplainedVariance keeps guard vectors inside the block size (the last computed pairs
            // converge at the rate of the first one left out); FixedK gives them up for k.
            const int capK = kGpuPcaMaxBlock - (s.budget.mode == BudgetMode::FixedK ? 0 : gpu.guard);
            const int kc = std::max(1, std::min({kWanted, values, capK}));
            const int guard = std::min(gpu.guard, std::min(values, kGpuPcaMaxBlock) - kc);
            // The device solves the group when it can give every component asked for, and not when
            // FixedK asks for every component of the block: the CPU's exact rank cut-off then
            // reconstructs the views exactly, the device's (1e-6 of the largest eigenvalue) would
            // drop the smallest ones (on the device: error 0.0085 against 7.7e-10 for 2 px cells).
            const bool onDevice = views >= 2 && (s.budget.mode != BudgetMode::FixedK ||
                                                 (kc >= std::min(kWanted, values) && kc < values));
            const size_t chunk =
                std::max<size_t>(1, kGramBytes / (size_t(values) * size_t(values) * sizeof(float)));
            for (size_t c0 = 0; c0 < members.size(); c0 += chunk) {
                const std::vector<int> part(members.begin() + ptrdiff_t(c0),
                                            members.begin() +
                                                ptrdiff_t(std::min(members.size(), c0 + chunk)));
                const int n = int(part.size());
                t = Clock::now();
                std::vector<detail::GatherBlock> geometry(static_cast<size_t>(n));
                for (int j = 0; j < n; ++j) {
                    const BlockModel& blk = pack.blocks[size_t(part[size_t(j)])];
                    geometry[size_t(j)] = {blk.x,      blk.y - firstRow, blk.width,
                                           blk.height, blk.firstChannel, blk.channelCount};
                }
                DeviceBuffer<detail::GatherBlock> dGeometry(static_cast<size_t>(n));
                dGeometry.upload(geometry.data(), geometry.size());
                DeviceBuffer<float> gathered(size_t(n) * size_t(views) * size_t(values));
                DeviceBuffer<int> dOpaque(static_cast<size_t>(n)), dBad(static_cast<size_t>(n));
                DeviceBuffer<double> dNorm(static_cast<size_t>(n)), partial(size_t(n) * size_t(views));
                detail::gatherBand(band.ptr, views, width, rowCount, dGeometry.ptr, n, values, s.dropAlpha,
                                   s.budget.transparentAlpha, gathered.ptr, dOpaque.ptr, dNorm.ptr, dBad.ptr,
                                   partial.ptr);
                std::vector<int> opaque(static_cast<size_t>(n)), bad(static_cast<size_t>(n));
                std::vector<double> norm(static_cast<size_t>(n));
                dOpaque.download(opaque.data(), opaque.size());
                dBad.download(bad.data(), bad.size());
                dNorm.download(norm.data(), norm.size());
                st.downloadedBytes += size_t(n) * (2 * sizeof(int) + sizeof(double));
                st.gatherSeconds += since(t);
                if (std::any_of(bad.begin(), bad.end(), [](int x) { return x > 0; }))
                    throwNonFinite(viewSet, band.ptr, width, firstRow, rowCount);

                if (!onDevice) {
                    // The CPU bake's code on the downloaded values.
                    t = Clock::now();
                    std::vector<float> values_(gathered.count);
                    gathered.download(values_.data(), values_.size());
                    st.downloadedBytes += values_.size() * sizeof(float);
                    parallelFor(
                        size_t(n),
                        [&](size_t j, int) {
                            const int b = part[j];
                            std::vector<float> buffer(
                                values_.begin() + ptrdiff_t(j * size_t(views) * size_t(values)),
                                values_.begin() + ptrdiff_t((j + 1) * size_t(views) * size_t(values)));
                            blockScores[size_t(b)] = detail::bakeGatheredBlock(buffer, views, opaque[j] == 0,
                                                                               s, pack.blocks[size_t(b)]);
                        },
                        threads);
                    st.cpuBlocks += n;
                    st.hostSeconds += since(t);
                    continue;
                }

                t = Clock::now();
                GpuPcaSettings ps;
                ps.k = kc;
                ps.guard = guard;
                ps.iterations = gpu.iterations;
                const GpuPcaResult r = context.run(gathered.ptr, n, views, values, ps);
                st.pcaSeconds += since(t);
                st.maxRelativeResidual = std::max(st.maxRelativeResidual, r.maxRelativeResidual);
                st.downloadedBytes +=
                    (r.mean.size() + r.basis.size() + r.eigenvalues.size() + r.scores.size()) *
                        sizeof(float) +
                    r.totalEnergy.size() * sizeof(double);
                st.gpuBlocks += n;

                t = Clock::now();
                for (int j = 0; j < n; ++j) {
                    BlockModel& blk = pack.blocks[size_t(part[size_t(j)])];
                    const float* mean = r.mean.data() + size_t(j) * size_t(values);
                    if (!opaque[size_t(j)]) { // as the CPU: energy about the implicit zero mean
                        blk.kind = BlockKind::Empty;
                        blk.totalEnergy = blk.discardedEnergy = norm[size_t(j)];
                        continue;
                    }
                    const double scatter = r.totalEnergy[size_t(j)];
                    auto makeConstant = [&] {
                        blk.kind = BlockKind::Constant;
                        blk.mean.assign(mean, mean + values);
                        blk.totalEnergy = blk.discardedEnergy = scatter;
                    };
                    if (scatter / (double(views) * double(values)) < s.budget.constantThreshold) {
                        makeConstant();
                        continue;
                    }
                    // The computed eigenvalues within the numerical rank, descending.
                    std::vector<double> lambda;
                    const float* ev = r.eigenvalues.data() + size_t(j) * size_t(kc);
                    for (int q = 0; q < kc; ++q)
                        if (double(ev[q]) > kGpuRankTolerance * double(ev[0]) && ev[q] > 0)
                            lambda.push_back(double(ev[q]));
                        else
                            break;
                    const int k = lambda.empty() ? 0 : chooseK(lambda, scatter, s.budget);
                    if (k == 0) {
                        makeConstant();
                        continue;
                    }
                    blk.kind = BlockKind::Pca;
                    blk.k = k;
                    blk.mean.assign(mean, mean + values);
                    const float* basis = r.basis.data() + size_t(j) * size_t(kc) * size_t(values);
                    blk.basis.assign(basis, basis + size_t(k) * size_t(values));
                    blk.eigenvalues.assign(lambda.begin(), lambda.begin() + k);
                    blk.totalEnergy = scatter;
                    double kept = 0;
                    for (double e : blk.eigenvalues)
                        kept += e;
                    blk.discardedEnergy = std::max(0.0, scatter - kept);
                    std::vector<float>& out = blockScores[size_t(part[size_t(j)])];
                    out.resize(size_t(views) * size_t(k));
                    const float* sc = r.scores.data() + size_t(j) * size_t(views) * size_t(kc);
                    for (int v = 0; v < views; ++v)
                        std::copy_n(sc + size_t(v) * size_t(kc), k,
                                    out.begin() + ptrdiff_t(size_t(v) * size_t(k)));
                }
                st.hostSeconds += since(t);
            }
        }
        done += end - begin;
        if (progress.report) progress.report("pca", done, blockCount);
    }
    if (nextBlock != blockCount) throw Error("bake: internal error, blocks left outside every band");
    if (cancelled()) throw Error("bake cancelled");
    detail::assembleScores(pack, blockScores);
    st.wallSeconds = since(start);
    if (stats) *stats = st;
    return pack;
}

} // namespace eigenpack
