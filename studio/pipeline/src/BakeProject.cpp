#include "eigenpack/pipeline/BakeProject.h"

#include "eigenpack/core/AlphaSplit.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/RayCaster.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <sys/mman.h>
#include <unistd.h>

namespace eigenpack {

BakeRequest bakeRequest(const Project& project) {
    BakeRequest r;
    r.bake = project.bake;
    r.rd = project.rdBudget;
    return r;
}

BakeSettings fullBakeSettings(const BakeRequest& request) {
    BakeSettings s = request.bake;
    if (!request.rd.active()) return s;
    if (request.rd.maxK < 1) throw Error("rate-distortion budget: max k must be at least 1");
    // A generous k_max per block; the global budget truncates it.
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = request.rd.maxK;
    s.budget.maxK = request.rd.maxK;
    return s;
}

RdOptions rdOptions(const RdBudgetSettings& rd) {
    if (!rd.active()) throw Error("rate-distortion budget is off");
    RdOptions o;
    o.target = rd.mode == RdBudgetMode::Bytes ? RdTargetKind::Bytes : RdTargetKind::Psnr;
    o.bytes = rd.bytes;
    o.psnrDb = rd.targetPsnr;
    o.scoreStep = float(rd.scoreStep);
    o.transformBasis = rd.transformBasis;
    return o;
}

std::vector<float> rdPlannerSteps(const RdBudgetSettings& rd) {
    return rd.scoreStep < 0 ? rdStepCandidates() : std::vector<float>{float(rd.scoreStep)};
}

namespace {

// What bakePack / the streaming bake / regrowBlocks run for `request`: fullBakeSettings, or for
// separate alpha its RGB-only part (the alpha fit comes after, AlphaSplit.h).
BakeSettings bakeItself(const BakeRequest& request) {
    BakeSettings s = fullBakeSettings(request);
    if (!s.separateAlpha) return s;
    if (s.dropAlpha) throw Error("bake: alpha cannot be both dropped and separate");
    if (s.channelMode != ChannelMode::JointRgba)
        throw Error(
            "bake: separate alpha needs joint-rgba channels (per-channel packs model alpha apart already)");
    setAlphaMode(s, AlphaMode::Drop);
    return s;
}

// A streaming bake that fits separate alpha into each band's blocks once they are baked.
StreamingBakeSettings withAlphaFit(StreamingBakeSettings stream, const BakeRequest& request) {
    if (!request.bake.separateAlpha) return stream;
    const int threads = request.bake.threads;
    stream.bandBaked = [threads](const ImageSet& band, int firstRow, PackModel& pack, int begin, int end,
                                 const std::vector<std::vector<float>>& blockScores) {
        parallelFor(
            size_t(end - begin),
            [&](size_t i, int) {
                const size_t b = size_t(begin) + i;
                fitSeparateAlpha(pack.blocks[b], band, firstRow, blockScores[b].data(),
                                 size_t(pack.blocks[b].k));
            },
            parallelThreads(threads));
    };
    return stream;
}

// The re-bake of capped blocks from their views' rows (RegrowRows), alpha fitted again for
// separate alpha.
RdRegrow regrowFromRows(const RegrowRows& rows, const ViewSet& viewSet, const BakeRequest& request,
                        const BakeProgress& progress) {
    return [rows, viewSet, request, progress](PackModel& pack, const std::vector<int>& blocks,
                                              const std::vector<int>& k) {
        regrowBlocks(rows, viewSet, bakeItself(request), pack, blocks, k, progress);
        if (request.bake.separateAlpha) fitSeparateAlpha(pack, blocks, rows, request.bake.threads);
    };
}

} // namespace

namespace {

// Rows [firstRow, firstRow + rowCount) of `image`, as an image of their own.
ImageRGBA copyRows(const ImageRGBA& image, int firstRow, int rowCount) {
    ImageRGBA rows(image.width, rowCount);
    std::copy_n(image.rgba.begin() + ptrdiff_t(size_t(firstRow) * size_t(image.width) * 4),
                size_t(rowCount) * size_t(image.width) * 4, rows.rgba.begin());
    return rows;
}

} // namespace

RdRegrow bakeRegrow(const ImageSet& views, const BakeRequest& request, const BakeProgress& progress) {
    if (!request.bake.separateAlpha) {
        const BakeSettings settings = bakeItself(request);
        return [&views, settings, progress](PackModel& pack, const std::vector<int>& blocks,
                                            const std::vector<int>& k) {
            regrowBlocks(views, settings, pack, blocks, k, progress);
        };
    }
    const RegrowRows rows = [&views](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
        if (band.size() != views.images.size())
            throw Error("bake: internal error, a band of the wrong view count");
        for (size_t v = 0; v < band.size(); ++v)
            band[v] = copyRows(views.images[v], firstRow, rowCount);
    };
    return regrowFromRows(rows, views.viewSet, request, progress);
}

namespace {

BakedPack bakedFrom(RdResult&& r) {
    BakedPack out;
    out.pack = std::move(r.pack);
    out.rd = true;
    out.scoreStep = r.scoreStep;
    out.quantizedBasis = r.quantizedBasis;
    out.predicted = r.predicted;
    out.bytes = r.bytes;
    out.file = std::move(r.file);
    out.timings = r.timings;
    return out;
}

RdPlanProgress planProgress(const BakeProgress& progress) {
    RdPlanProgress plan;
    if (progress.report) plan = [&progress](int done, int total) { progress.report("plan", done, total); };
    return plan;
}

} // namespace

BakedPack planBudget(const RdPlanner& planner, const RdBudgetSettings& rd, const BakeProgress& progress) {
    return bakedFrom(planner.pack(rdOptions(rd), planProgress(progress)));
}

BakedPack applyBudget(PackModel full, const BakeRequest& request, const BakeProgress& progress) {
    if (request.rd.active()) {
        const RdOptions options = rdOptions(request.rd);
        const RdPlanner planner(full, rdPlannerSteps(request.rd), options.alphaWeight, options.int8Basis,
                                options.transformBasis);
        return planBudget(planner, request.rd, progress);
    }
    if (request.scoreStep > 0) quantizeScores(full, request.scoreStep);
    BakedPack out;
    out.pack = std::move(full);
    return out;
}

BakedPack planGrowing(const RdRegrow& regrow, PackModel& full, const BakeRequest& request,
                      const BakeProgress& progress) {
    const RdOptions options = rdOptions(request.rd);
    RdGrownPlan grown =
        rdPlanGrowing(regrow, full, rdPlannerSteps(request.rd), options.alphaWeight, options.int8Basis,
                      options.transformBasis, options, request.growth, planProgress(progress));
    BakedPack out = bakedFrom(grown.planner->code(grown.plan, options));
    out.growth = grown.stats;
    return out;
}

BakedPack bakeProject(const ImageSet& views, const BakeRequest& request, const BakeProgress& progress,
                      const std::function<void()>& planning) {
    PackModel full = bakePack(views, bakeItself(request), progress);
    if (request.bake.separateAlpha) {
        if (progress.cancel && progress.cancel->load()) throw Error("bake cancelled");
        fitSeparateAlpha(full, views, request.bake.threads);
    }
    if (planning) planning();
    if (!request.rd.active() || !request.growth.enabled)
        return applyBudget(std::move(full), request, progress);
    return planGrowing(bakeRegrow(views, request, progress), full, request, progress);
}

namespace {

// Gives the whole memory pages of rows [0, rows) of `image` back to the system (they read as
// zeros afterwards and are never read again). The vector itself stays valid.
void releaseRows(ImageRGBA& image, int rows) {
    static const uintptr_t page = uintptr_t(sysconf(_SC_PAGESIZE));
    const uintptr_t begin = reinterpret_cast<uintptr_t>(image.rgba.data());
    const uintptr_t end = begin + size_t(rows) * size_t(image.width) * 4 * sizeof(float);
    const uintptr_t first = (begin + page - 1) / page * page, last = end / page * page;
    if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

} // namespace

BakedPack bakeProject(ImageSet&& views, const BakeRequest& request, const BakeProgress& progress,
                      const std::function<void()>& planning) {
    // The streaming bake (the same pack, bit for bit) over bands cut from the owned views: once a
    // band is copied out its rows are released, so the views shrink while the scores grow and the
    // peak stays near the views alone, not views + scores.
    // Growing capped blocks after the plan needs the views again: they wait in an unlinked
    // temporary file (the page cache, not this process, holds them) instead of beside the planner.
    const bool grow = request.rd.active() && request.growth.enabled;
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> spill(nullptr, &std::fclose);
    PackModel full;
    if (views.images.empty() || views.viewSet.size() != views.size()) {
        return bakeProject(static_cast<const ImageSet&>(views), request, progress, planning); // its errors
    } else {
        const int w = views.width(), h = views.height();
        for (const ImageRGBA& img : views.images)
            if (img.width != w || img.height != h || img.rgba.size() != size_t(w) * size_t(h) * 4)
                return bakeProject(static_cast<const ImageSet&>(views), request, progress, planning);
        if (grow) {
            spill.reset(std::tmpfile());
            for (const ImageRGBA& img : views.images)
                if (!spill || std::fwrite(img.rgba.data(), sizeof(float), img.rgba.size(), spill.get()) !=
                                  img.rgba.size())
                    return bakeProject(static_cast<const ImageSet&>(views), request, progress, planning);
        }
        BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
            for (size_t v = 0; v < views.images.size(); ++v) {
                ImageRGBA& img = views.images[v];
                band[v] = copyRows(img, firstRow, rowCount);
                releaseRows(img, firstRow + rowCount);
            }
        };
        full = bakePackStreamed(views.viewSet, w, h, source, bakeItself(request), withAlphaFit({}, request),
                                progress);
        if (request.bake.separateAlpha) full.basisAlphaFactor = alphaSeparateRowFactor();
    }
    const ViewSet viewSet = views.viewSet;
    const int w = views.width(), h = views.height();
    views = ImageSet{};
    if (planning) planning();
    if (!grow || !spill) return applyBudget(std::move(full), request, progress);
    const RegrowRows rows = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
        const long viewFloats = long(w) * long(h) * 4;
        for (size_t v = 0; v < band.size(); ++v) {
            band[v] = ImageRGBA(w, rowCount);
            const long at = (long(v) * viewFloats + long(firstRow) * long(w) * 4) * long(sizeof(float));
            if (std::fseek(spill.get(), at, SEEK_SET) != 0 ||
                std::fread(band[v].rgba.data(), sizeof(float), band[v].rgba.size(), spill.get()) !=
                    band[v].rgba.size())
                throw Error("bake: could not read back the views for the re-bake of capped cells");
        }
    };
    return planGrowing(regrowFromRows(rows, viewSet, request, progress), full, request, progress);
}

BakedPack bakeProjectStreamed(const Project& project, const Volume& volume, const BakeRequest& request,
                              const StreamingBakeSettings& stream, const BakeProgress& progress,
                              StreamingBakeStats* stats, RenderStats* render) {
    const ViewSet viewSet = projectViewSet(project, volume);
    const RayCaster caster(volume, project.transferFunction, project.render);
    const int w = project.imageWidth, h = project.imageHeight;
    RenderStats total;
    // The source runs on the streaming bake's producer thread, one band at a time.
    BandSource source = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& images) {
        for (int v = 0; v < viewSet.size(); ++v) {
            RenderStats s;
            images[size_t(v)] = caster.renderRows(viewSet[v].camera, w, h, firstRow, rowCount, &s);
            total.rays += s.rays;
            total.samples += s.samples;
            total.seconds += s.seconds;
        }
    };
    PackModel full = bakePackStreamed(viewSet, w, h, source, bakeItself(request),
                                      withAlphaFit(stream, request), progress, stats);
    if (request.bake.separateAlpha) full.basisAlphaFactor = alphaSeparateRowFactor();
    if (render) *render = total;
    if (!request.rd.active() || !request.growth.enabled)
        return applyBudget(std::move(full), request, progress);
    // Cells the plan caps are re-baked from their rows rendered again (the same pixels: a row's
    // render does not depend on the band it is rendered in).
    const RegrowRows rows = [&](int firstRow, int rowCount, std::vector<ImageRGBA>& band) {
        for (int v = 0; v < viewSet.size(); ++v)
            band[size_t(v)] = caster.renderRows(viewSet[v].camera, w, h, firstRow, rowCount);
    };
    return planGrowing(regrowFromRows(rows, viewSet, request, progress), full, request, progress);
}

} // namespace eigenpack
