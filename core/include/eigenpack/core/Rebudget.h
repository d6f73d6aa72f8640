// Re-budgeting a baked pack without redoing the PCA: a pack baked with k_max components per
// block holds every smaller budget, so sweeps (the report, the studio's live estimates, the
// rate-distortion planner) truncate.
#pragma once

#include "eigenpack/core/Budget.h"
#include "eigenpack/player/PackModel.h"

#include <vector>

namespace eigenpack {

// The pack with block b cut to k[b] components (k[b] <= its k; 0 makes a Pca block Constant).
// Discarded eigenvalues move into discardedEnergy; scores are re-packed view-major; scoreStep is
// kept (call quantizeScores after a step change).
PackModel truncatePack(const PackModel& full, const std::vector<int>& k);

// truncatePack followed by quantizeScores(pack, scoreStep), in one pass over the kept scores
// (parallel over views): bit-identical to the two calls, without a second pass. scoreStep 0
// keeps float scores. Throws Error as both.
PackModel truncatePack(const PackModel& full, const std::vector<int>& k, float scoreStep);

// truncatePack with each Pca block cut to chooseK(...) of `budget` (never more than it has).
PackModel rebudget(const PackModel& full, const BudgetSettings& budget);

} // namespace eigenpack
