// Summary statistics of a series of per-frame timings (milliseconds), for the bench report.
#pragma once

#include <vector>

namespace eigenpack::desktop {

struct TimingStats {
    double mean = 0, median = 0, p95 = 0, min = 0, max = 0;
};

// Statistics of `ms` (empty: all zero). Takes a copy: sorts it.
TimingStats timingStats(std::vector<double> ms);

} // namespace eigenpack::desktop
