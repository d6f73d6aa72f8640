// Step 2 of the pipeline: bake a view set into a pack with the project's budget -- the per-block
// budget (bake.budget), or a global rate-distortion budget (bake.rate_distortion: bake maxK
// components per block, then the planner picks k per block for the whole pack, RateDistortion.h).
// The one bake-then-budget of `eigenpack bake`, the studio's Bake button, its live analysis and
// the report / compare studies: the same request gives the same pack, to the byte.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/StreamingBake.h"
#include "eigenpack/pipeline/Project.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace eigenpack {

// Everything bakeProject needs besides the views.
struct BakeRequest {
    BakeSettings bake;   // cell grid, channels, storage; bake.budget picks k when rd is Off
    RdBudgetSettings rd; // a global rate-distortion budget (Project.h); Off: none
    // rd Off only: > 0 rounds the scores to multiples of this step (`eigenpack bake --score-step`).
    float scoreStep = 0;
    // rd active: where the plan keeps every baked component of a block and the next one may still
    // pay, those blocks are re-baked with more components and the pack re-planned (rdPlanGrowing):
    // bakeProject and bakeProjectStreamed (its rows rendered again), not applyBudget.
    RdGrowth growth;
};

// The project's own request: its bake settings and its rate-distortion budget.
BakeRequest bakeRequest(const Project& project);

// The settings of the bake before the budget: request.bake, or with rd active FixedK = maxK
// components per block (what the planner then truncates).
BakeSettings fullBakeSettings(const BakeRequest& request);
// The rate-distortion target as RdOptions (scoreStep as set: < 0 searched). Throws Error when rd is Off.
RdOptions rdOptions(const RdBudgetSettings& rd);
// The score steps the planner costs: rdStepCandidates() when searched, else just rd.scoreStep.
std::vector<float> rdPlannerSteps(const RdBudgetSettings& rd);

// A baked pack and what the budget chose.
struct BakedPack {
    PackModel pack;
    bool rd = false;             // the rate-distortion budget chose k (the fields below are set)
    float scoreStep = 0;         // rd: the chosen score step (0: float32 scores)
    bool quantizedBasis = false; // rd: coded basis rows
    RdPrediction predicted;      // rd: predicted size and RGB PSNR of all views
    uint64_t bytes = 0;          // rd: serializePack(pack).size()
    std::vector<std::byte> file; // rd: serializePack(pack), the pack file serialised once
    RdTimings timings;           // rd: where the planner's time went (its last plan)
    RdGrowthStats growth;        // rd: the re-bakes of capped blocks (rounds 0: none)
};

// The rate-distortion step alone: the planner's pack for rd's target (a planner built over a pack
// baked with fullBakeSettings, with rdPlannerSteps(rd); the studio and compare keep one for many
// targets). Throws Error when rd is Off or the target is impossible.
// progress (optional) gets stage "plan": score steps costed of the most the search may cost.
BakedPack planBudget(const RdPlanner& planner, const RdBudgetSettings& rd, const BakeProgress& progress = {});

// request.rd's plan over `full` (baked with fullBakeSettings(request)) with the blocks it caps
// re-baked by `regrow` (rdPlanGrowing, request.growth), coded: what bakeProject does with growth,
// with the re-bake left to the caller (bakeRegrow, or AlphaSplit.h alphaSeparateRegrow).
BakedPack planGrowing(const RdRegrow& regrow, PackModel& full, const BakeRequest& request,
                      const BakeProgress& progress = {});

// The re-bake rdPlanGrowing needs to grow packs bakeProject(views, request) baked: regrowBlocks
// with the request's settings, and for separate alpha (request.bake.separateAlpha) the RGB-only
// re-bake with alpha fitted again (AlphaSplit.h fitSeparateAlpha). `views` must outlive it.
RdRegrow bakeRegrow(const ImageSet& views, const BakeRequest& request, const BakeProgress& progress = {});

// The budget step on a pack baked with fullBakeSettings(request): with rd active planBudget over
// a planner built for it, else `full` itself with request.scoreStep applied.
BakedPack applyBudget(PackModel full, const BakeRequest& request, const BakeProgress& progress = {});

// The whole bake of `views`: bakePack(views, fullBakeSettings(request), progress) -- with separate
// alpha (request.bake.separateAlpha) the RGB-only bake with alpha fitted on its scores,
// AlphaSplit.h fitSeparateAlpha, the same pack as mergeAlphaComponents(rgb, views, 0, -1) --, then
// applyBudget, with rd active growing the blocks its plan caps (request.growth). planning (optional) is
// called between the two (costing every score step can take as long as the PCA). Throws Error for bad
// settings, an impossible budget, or on cancel.
BakedPack bakeProject(const ImageSet& views, const BakeRequest& request, const BakeProgress& progress = {},
                      const std::function<void()>& planning = {});
// The same, releasing the views once the PCA is done (before planning): the budget needs only
// the baked model, so the views' memory is not held beside the planner's. With rd active and
// request.growth enabled the views are kept until the plan is final (the re-bakes read them).
BakedPack bakeProject(ImageSet&& views, const BakeRequest& request, const BakeProgress& progress = {},
                      const std::function<void()>& planning = {});

// The same bake with the project's views rendered band by band straight into the streaming bake
// (StreamingBake.h): render and PCA overlap, at most two bands of rows in memory; the same pack
// as bakeProject(renderViews(project, volume), request). `stats` (optional) receives the stream's
// timings; `render` (optional) the rays and samples of all views.
BakedPack bakeProjectStreamed(const Project& project, const Volume& volume, const BakeRequest& request,
                              const StreamingBakeSettings& stream, const BakeProgress& progress = {},
                              StreamingBakeStats* stats = nullptr, RenderStats* render = nullptr);

} // namespace eigenpack
