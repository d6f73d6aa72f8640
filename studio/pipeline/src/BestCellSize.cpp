#include "eigenpack/pipeline/BestCellSize.h"

#include "eigenpack/pipeline/EvaluatePack.h"
#include "eigenpack/player/Error.h"

#include <string>
#include <utility>

namespace eigenpack {

namespace {

// Whether trial a is better than b (the kept one so far) for the request's target.
bool better(const CellSizeTrial& a, const CellSizeTrial& b, const RdBudgetSettings& rd) {
    if (rd.mode == RdBudgetMode::Bytes) return a.psnr > b.psnr;
    const bool reaches = a.psnr >= rd.targetPsnr, bestReaches = b.psnr >= rd.targetPsnr;
    if (reaches != bestReaches) return reaches;
    return reaches ? a.bytes < b.bytes : a.psnr > b.psnr;
}

} // namespace

BestCellSizeBake bakeBestCellSize(const ImageSet& views, const BakeRequest& request,
                                  const std::vector<int>& cellSizes, const BakeProgress& progress,
                                  const std::function<void(const CellSizeTrial&)>& tried) {
    if (cellSizes.empty()) throw Error("cell sizes: give at least one");
    for (int c : cellSizes)
        if (c < 1) throw Error("cell sizes: " + std::to_string(c) + " is not a size (at least 1 pixel)");
    if (!request.rd.active())
        throw Error("cell sizes: choosing the cell size needs a budget (bytes or a target PSNR)");
    BestCellSizeBake best;
    size_t kept = 0; // best.trials[kept] is best.baked's
    for (int c : cellSizes) {
        BakeRequest r = request;
        r.bake.cellSize = c;
        BakedPack baked;
        try {
            baked = bakeProject(views, r, progress);
        } catch (const Error& e) {
            if (progress.cancel && progress.cancel->load()) throw;
            CellSizeTrial failed;
            failed.cellSize = c;
            failed.failed = e.what();
            best.trials.push_back(failed);
            if (tried) tried(failed);
            continue;
        }
        EvaluateOptions evaluate;
        evaluate.ssims = SsimSet::None;
        evaluate.threads = request.bake.threads;
        CellSizeTrial trial;
        trial.cellSize = c;
        trial.bytes = baked.bytes;
        trial.predictedPsnr = baked.predicted.psnr;
        trial.psnr = evaluatePack(baked.pack, views, evaluate).psnrOverall;
        best.trials.push_back(trial);
        if (tried) tried(trial);
        if (best.cellSize == 0 || better(trial, best.trials[kept], request.rd)) {
            best.baked = std::move(baked);
            best.cellSize = c;
            kept = best.trials.size() - 1;
        }
    }
    if (best.cellSize == 0) { // every size failed: name each one's reason (not always the budget)
        std::string why;
        for (const CellSizeTrial& t : best.trials)
            why += (why.empty() ? "" : "; ") + std::to_string(t.cellSize) + " px: " + t.failed;
        throw Error("cell sizes: no size could be baked (" + why + ")");
    }
    best.reached =
        request.rd.mode != RdBudgetMode::TargetPsnr || best.trials[kept].psnr >= request.rd.targetPsnr;
    return best;
}

} // namespace eigenpack
