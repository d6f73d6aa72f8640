// `eigenpack report --compare`: quality against bytes of the pack's compression steps beside GPU
// texture compression, per-view image codecs and video codecs, on the same view set
// (docs/compression.md, docs/compression-video.md).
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
    // Cells a budget's plan keeps whole while their next component still pays are re-baked with
    // more components (rdPlanGrowing), up to growMaxK (0: the cell's rank); false: capped at maxK.
    bool growth = true;
    int growMaxK = 0;
    int thesisCell = 10;
    std::vector<int> thesisK{4, 7, 13, 19};
    std::vector<double> extraBudgetsMb{0.5, 1, 2, 3, 4};
    int novelViews = 24; // 0: skip
    bool codecs = true;  // ASTC, BC1, JPEG, WebP, rgb8
    bool packs = true;   // false: only the baselines (no bake, no pack studies)
    // Video baselines (VideoBaselines.h) through ffmpeg when it is on PATH.
    bool video = true;
    std::vector<std::string> videoCodecs{"av1", "hevc", "vp9"};
    std::vector<int> videoGops{1, 10};
    std::vector<int> av1Crf, av1AomCrf, hevcCrf, vp9Crf; // empty: defaultVideoCrf
    int svtPreset = 8, aomCpuUsed = 6, vp9CpuUsed = 4;
    std::string x265Preset = "medium";
    // The packs store RGB only (BakeSettings::dropAlpha), as the codecs do (they get alpha 255);
    // "keep" bakes RGBA packs, which then carry alpha the codecs do not; "separate" RGBA
    // rate-distortion packs with alpha modelled apart (AlphaSplit.h).
    std::string alpha = "drop";
};

void addCompareOptions(CLI::App& cmd, CompareOptions& o);
void runCompare(const CompareOptions& o);

} // namespace eigenpack::cli
