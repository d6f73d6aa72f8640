// Live estimates of a pack before it is exported: bytes by section, predicted quality, a
// quality-against-bytes curve over a budget sweep, and a bake-time extrapolation. Pure functions of
// a PackModel (and of measured timings), so the studio, the CLI and the tests compute the same
// numbers. Nothing here renders or bakes; callers bake once with a generous k (see Rebudget.h) and
// truncate.
#pragma once

#include "eigenpack/core/Budget.h"
#include "eigenpack/core/PackInfo.h"
#include "eigenpack/player/PackModel.h"

#include <cstdint>
#include <vector>

namespace eigenpack {

// Bytes per part of the pack serializePack(model) would write, in the order and with the names of
// bytesBySection (PackInfo.h): "header", "section table", VIEW, BLCK, MEAN, BASE, SCOR, EIGV,
// "padding". Computed from the model's array sizes without serialising; the parts add up to
// packFileSize(model).
std::vector<SectionBytes> estimateSectionBytes(const PackModel& model);

// The mean squared error the pack will have over every view, pixel and channel, predicted from the
// discarded eigenvalues alone:
//     MSE = sum over blocks of discardedEnergy / (views * imageWidth * imageHeight * 4).
// Each block's discardedEnergy is the squared reconstruction error of its values over all views
// (PackModel.h), and the blocks tile the image once per channel, so this is exact for the model
// (float arithmetic aside). The 4 channels are premultiplied R, G, B AND alpha: it is the RGBA
// MSE (Metrics.h mse(..., includeAlpha = true)), not the RGB one psnr() reports by default.
// Fp16 storage adds rounding the model does not hold. Returns 0 for a model with no views.
double predictedMse(const PackModel& model);

// 10 log10(peak^2 / mse) in dB; +infinity for mse == 0.
double psnrFromMse(double mse, double peak = 1.0);

struct PackEstimate {
    uint64_t packBytes = 0;             // packFileSize(model)
    std::vector<SectionBytes> sections; // estimateSectionBytes(model)
    double predictedMse = 0;            // RGBA, see predictedMse()
    double predictedPsnr = 0;           // dB, peak 1, from predictedMse
    PackKStats k;                       // PackInfo.h
};

PackEstimate estimatePack(const PackModel& model);

// One budget of a sweep: the setting, the exact pack size of rebudget(full, budget) and its
// predicted RGBA PSNR.
struct QualityPoint {
    BudgetSettings budget;
    uint64_t packBytes = 0;
    double predictedPsnr = 0;
};

// The budgets a quality curve visits for `base`'s mode: FixedK runs k = 1 .. maxK (the largest k of
// `full`), ExplainedVariance a fixed ladder of targets from 0.5 to 1 (maxK kept from base). Other
// fields are copied from base.
std::vector<BudgetSettings> qualitySweep(const PackModel& full, const BudgetSettings& base);

// rebudget(full, b) for each b of qualitySweep(full, base), sorted by packBytes (ties keep sweep
// order). `full` must be baked with at least as many components as the sweep asks for.
std::vector<QualityPoint> qualityCurve(const PackModel& full, const BudgetSettings& base);

// What a bake costs, for extrapolating a timing measured on one workload to another.
struct BakeWorkload {
    int views = 0;
    int imageWidth = 0, imageHeight = 0;
    int cellSize = 0;
    ChannelMode channelMode = ChannelMode::JointRgba;
};

struct BakeTiming {
    double renderSeconds = 0; // ray casting every view
    double pcaSeconds = 0;    // bakePack
};

// Extrapolates `measured` (taken on `from`) to `to`. Rendering scales with the number of rays
// (views * pixels). The PCA scales with the cost of forming each block's Gram matrix, the bake's
// dominant step: sum over blocks of views * values * min(views, values) (CellPca.h picks the
// smaller side). Both are linear models; they ignore cache effects and per-block overheads.
// Returns {0, 0} for an empty `from` workload.
BakeTiming extrapolateBakeTime(const BakeTiming& measured, const BakeWorkload& from, const BakeWorkload& to);

// The Gram-formation cost of a workload used above (multiply-adds).
double pcaCost(const BakeWorkload& w);

} // namespace eigenpack
