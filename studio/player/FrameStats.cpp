#include "FrameStats.h"

#include <algorithm>
#include <numeric>

namespace eigenpack::desktop {

TimingStats timingStats(std::vector<double> ms) {
    TimingStats s;
    if (ms.empty()) return s;
    std::sort(ms.begin(), ms.end());
    s.mean = std::accumulate(ms.begin(), ms.end(), 0.0) / double(ms.size());
    s.median = ms[ms.size() / 2];
    s.p95 = ms[std::min(ms.size() - 1, size_t(double(ms.size()) * 0.95))];
    s.min = ms.front();
    s.max = ms.back();
    return s;
}

} // namespace eigenpack::desktop
