// The studio's view of the global rate-distortion budget (Project.h RdBudgetSettings): the sweep
// of byte budgets its chart shows and the target's label. The bake itself (settings, planner
// steps, the budgeted pack) is the pipeline's (BakeProject.h), shared with `eigenpack bake`. No GUI.
#pragma once

#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"

#include <string>
#include <vector>

namespace eigenpack::studio {

// A ladder of `count` byte budgets, geometric from just above the smallest k = 0 pack of the
// planner's candidates to the largest pack that keeps every component (the range a byte budget
// can usefully take). Only the candidates already costed count when there are any (costing
// every step for the ladder alone would take longer than the target's plan). Sorted ascending;
// empty for count < 1.
std::vector<double> rdSweepBudgets(const RdPlanner& planner, int count);

// "<= 4.00 MB", ">= 40.0 dB" (for labels and the bake summary).
std::string rdTargetText(const RdBudgetSettings& rd);

} // namespace eigenpack::studio
