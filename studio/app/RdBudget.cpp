// The studio's global rate-distortion budget (see RdBudget.h).
#include "RdBudget.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace eigenpack::studio {

std::vector<double> rdSweepBudgets(const RdPlanner& planner, int count) {
    if (count < 1 || planner.candidateCount() == 0) return {};
    double lo = 1e300, hi = 0;
    // The candidates already costed (those the target's search needed), so that the ladder does
    // not cost every score step; all of them when none is.
    bool any = false;
    for (size_t i = 0; i < planner.candidateCount(); ++i)
        any = any || planner.costed(i);
    for (size_t i = 0; i < planner.candidateCount(); ++i) {
        if (any && !planner.costed(i)) continue;
        const RdProblem& p = planner.problem(i);
        double total = p.baseBytes;
        for (const auto& block : p.steps)
            for (const RdStep& s : block)
                total += s.bytes;
        lo = std::min(lo, p.baseBytes);
        hi = std::max(hi, total);
    }
    // A quarter above the k = 0 pack (room for the first components and for the coder's tables,
    // which the prediction underestimates for tiny budgets), up to everything.
    lo *= 1.25;
    hi = std::max(hi, lo * 1.01);
    std::vector<double> out;
    for (int i = 0; i < count; ++i)
        out.push_back(count == 1 ? hi : lo * std::pow(hi / lo, double(i) / double(count - 1)));
    return out;
}

std::string rdTargetText(const RdBudgetSettings& rd) {
    char buf[64];
    if (rd.mode == RdBudgetMode::Bytes)
        std::snprintf(buf, sizeof buf, "<= %.2f MB", rd.bytes / 1e6);
    else if (rd.mode == RdBudgetMode::TargetPsnr)
        std::snprintf(buf, sizeof buf, ">= %.1f dB", rd.targetPsnr);
    else
        std::snprintf(buf, sizeof buf, "off");
    return buf;
}

} // namespace eigenpack::studio
