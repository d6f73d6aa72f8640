// Re-budgeting a baked pack without redoing the PCA: a pack baked with k_max components per
// block holds every smaller budget, so sweeps (the report, the studio's live estimates) truncate.
#pragma once

#include "eigenpack/Budget.h"
#include "eigenpack/PackModel.h"

namespace eigenpack {

// The pack with each Pca block cut to chooseK(...) of `budget` (never more than it has).
// Discarded eigenvalues move into discardedEnergy; scores are re-packed view-major.
PackModel rebudget(const PackModel& full, const BudgetSettings& budget);

} // namespace eigenpack
