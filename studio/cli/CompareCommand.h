// `eigenpack report --compare`: quality against bytes of the pack's compression steps beside GPU
// texture compression and per-view image codecs, on the same view set (docs/compression.md).
#pragma once

#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace eigenpack::cli {

struct CompareOptions {
    std::string input;   // project or image-set folder
    std::string out;     // output folder: compare.csv, compare.md, compare_psnr.svg, ...
    std::string project; // for novel views when input is a folder (the project that rendered it)
    int cell = 5;        // cell size of the rate-distortion packs
    int maxK = 48;       // components baked per cell before the budget chooses
    int thesisCell = 10;
    std::vector<int> thesisK{4, 7, 13, 19};
    std::vector<double> extraBudgetsMb{0.5, 1, 2, 3, 4};
    int novelViews = 24; // 0: skip
    bool codecs = true;
    // The packs store RGB only (BakeSettings::dropAlpha), as the codecs do (they get alpha 255);
    // "keep" bakes RGBA packs, which then carry alpha the codecs do not.
    std::string alpha = "drop";
};

void addCompareOptions(CLI::App& cmd, CompareOptions& o);
void runCompare(const CompareOptions& o);

} // namespace eigenpack::cli
