// The studio's global rate-distortion budget (Project.h RdBudgetSettings, RateDistortion.h): the
// settings the bake runs with and the options the planner gets, shared by the live analysis and
// the studio's bake so that both give exactly what `eigenpack bake PROJECT` writes. No GUI.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/pipeline/Project.h"
#include "eigenpack/core/RateDistortion.h"

#include <functional>
#include <string>
#include <vector>

namespace eigenpack::studio {

// The bake settings the budget starts from: the project's, with FixedK = maxK components per
// block (as `eigenpack bake --bytes/--target-psnr --rd-max-k` bakes).
BakeSettings rdBakeSettings(const BakeSettings& bake, const RdBudgetSettings& rd);

// The target as RdOptions (scoreStep as set: < 0 searched). Throws Error when rd is Off.
RdOptions rdOptions(const RdBudgetSettings& rd);

// The score steps the planner costs: rdStepCandidates() when searched, else just rd.scoreStep.
std::vector<float> rdPlannerSteps(const RdBudgetSettings& rd);

// A ladder of `count` byte budgets, geometric from just above the smallest k = 0 pack of the
// planner's candidates to the largest pack that keeps every component (the range a byte budget
// can usefully take). Sorted ascending; empty for count < 1.
std::vector<double> rdSweepBudgets(const RdPlanner& planner, int count);

// "<= 4.00 MB", ">= 40.0 dB" (for labels and the bake summary).
std::string rdTargetText(const RdBudgetSettings& rd);

// The whole budgeted bake of `set` (bake with maxK, then the planner), as the studio's Bake
// button runs it. progress / cancel as bakePack.
// planning (optional) is called between the bake and the planner (the costing of every score step
// can take as long as the PCA).
RdResult bakeWithRdBudget(const ImageSet& set, const BakeSettings& bake, const RdBudgetSettings& rd,
                          const BakeProgress& progress = {}, const std::function<void()>& planning = {});

} // namespace eigenpack::studio
