// Global rate-distortion budget: choose k per block so that the whole pack is optimal for a byte
// budget or a target error, as a re-budget of a pack baked with a generous k_max (see Rebudget.h).
//
// Every extra component of a block costs bytes (its basis vector, its eigenvalue, one score per
// view: 4 bytes as float32, or what the entropy coder spends on its quantised values) and removes
// squared error (its eigenvalue, less the quantisation error of its scores, weighted by the share of
// the basis vector on the channels that are measured). Taking components in order of gain per byte
// is the Lagrangian (convex-hull) solution: within a block the points (bytes, gain) of k = 0, 1, ...
// are reduced to their upper concave hull, and hull segments of all blocks are taken by descending
// slope. With equal costs per component and decreasing eigenvalues this is the plain "largest
// eigenvalues across all blocks first" rule, optimal for every budget; in general every allocation
// on the segment sequence is optimal among allocations of no more bytes (Everett 1963).
//
// Units: bytes are pack file bytes; squared error is summed over views and over the measured
// values (premultiplied RGB, plus alpha times alphaWeight); MSE / PSNR are per RGB value with
// peak 1 (Metrics.h psnr). Pure numerics: no files.
#pragma once

#include "eigenpack/core/Bake.h"     // regrowBlocks (rdPlanGrowing)
#include "eigenpack/core/Quantize.h" // the quantisers the budget applies
#include "eigenpack/core/Rebudget.h" // truncatePack
#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <vector>

namespace eigenpack {

// One component's price and worth, as the allocator sees it.
struct RdStep {
    double bytes = 0; // >= 0
    double gain = 0;  // squared error removed (may be <= 0: never worth it)
};

// A hull segment: block `block` goes from k = kFrom to k = kTo for `bytes`, removing `gain`.
struct RdSegment {
    int block = 0;
    int kFrom = 0, kTo = 0;
    double bytes = 0, gain = 0;
};

// All blocks' hull segments with positive gain, by descending gain per byte (ties: lower block,
// then lower kFrom first; zero-byte segments first). Within a block the segments are in k order.
std::vector<RdSegment> rdSegments(const std::vector<std::vector<RdStep>>& steps);

// k per block for at most `budgetBytes` extra bytes: segments in order while they fit, then every
// later segment that still fits and continues its block (the "fill"). Optimal among allocations
// of no more bytes whenever no segment was skipped. budgetBytes < 0 keeps nothing.
std::vector<int> allocateForBytes(const std::vector<std::vector<RdStep>>& steps, double budgetBytes);

// The fewest segments (in order) whose gain reaches `gainNeeded`; all of them when it cannot.
std::vector<int> allocateForGain(const std::vector<std::vector<RdStep>>& steps, double gainNeeded);

struct RdCostSettings {
    // 0: float32 scores; > 0: scores quantised with this step and entropy-coded (pack v2).
    float scoreStep = 0;
    // Weight of alpha's squared error beside RGB's (the comparison's PSNR is on RGB: 0).
    double alphaWeight = 0;
    // Basis rows as int8 x scale (quantizeBasis) instead of the pack's storage type: n + 4 bytes a
    // row, and the rounding error of the row (times the component's energy) taken off its gain.
    bool quantizedBasis = false;
    // With quantizedBasis: the rows transform-coded (transformQuantizeBasis, basisStorage 6):
    // their coded levels' bytes and the coefficients' rounding error.
    bool transformBasis = false;
};

// Whether the planner transform-codes its quantised basis rows (basisStorage 6,
// docs/spatial-coding.md) when none is asked for: kRdTransformBasisDefault, or the environment
// variable EIGENPACK_BASIS_TRANSFORM ("0" off, anything else on) when set, so a bake or
// comparison can be measured both ways. Off by default: transform-coded rows give +0.5 to +4.5 dB
// at equal file bytes, but the players' Nibble4 textures hold them at 8 or 16 bits a value, so a
// pack's GPU memory and bytes read a frame grow 1.7-2.6x (docs/spatial-coding.md, "What it costs").
inline constexpr bool kRdTransformBasisDefault = false;
bool rdTransformBasisDefault();

// The costs and gains of every component of `full`'s Pca blocks, plus what does not depend on k.
struct RdProblem {
    std::vector<std::vector<RdStep>> steps;   // per block, components 0..k_max-1
    std::vector<std::vector<double>> rgbGain; // per block: the RGB-only gain of each component
    double baseBytes = 0;    // the pack with k = 0 everywhere (header, records, means, tables)
    double baseError = 0;    // its squared error (objective weights: RGB + alphaWeight alpha)
    double baseRgbError = 0; // its squared RGB error
    double rgbValues = 0;    // views x pixels x 3 (divides squared RGB error into MSE)
};

// Throws Error for a model without Pca eigenvalues of the right size or bad settings.
RdProblem rdProblem(const PackModel& full, const RdCostSettings& settings);

struct RdPrediction {
    double bytes = 0;
    double rgbSquaredError = 0;
    double mse = 0;  // per RGB value
    double psnr = 0; // dB, peak 1 (+inf when mse is 0)
};
RdPrediction rdPredict(const RdProblem& problem, const std::vector<int>& k);

enum class RdTargetKind { Bytes, Psnr };

struct RdOptions {
    RdTargetKind target = RdTargetKind::Bytes;
    double bytes = 0;   // Bytes: total pack bytes, measured (serializePack) never above this
    double psnrDb = 40; // Psnr: predicted PSNR (RGB) to reach with the fewest bytes
    // Score step: 0 float32 scores; > 0 this step; < 0 search a geometric grid of steps for the
    // best prediction (smallest error for Bytes, fewest bytes for Psnr).
    float scoreStep = -1;
    double alphaWeight = 0;
    bool int8Basis = true;                           // also consider int8 basis rows (with quantised scores)
    bool transformBasis = rdTransformBasisDefault(); // those rows transform-coded (where cells fit)
};

// Where a plan's time went (seconds, wall clock).
struct RdTimings {
    double costSeconds = 0;   // costing score steps this call needed (0 when the planner had them)
    int stepsCosted = 0;      // score steps costed in this call
    double searchSeconds = 0; // allocations and predictions of the candidates searched
    int candidatesSearched = 0;
    double codingSeconds = 0; // truncate, quantise, serialise (every attempt)
    int codingAttempts = 0;   // serialisations until the byte budget was met
};

struct RdResult {
    PackModel pack;
    std::vector<int> k; // per block
    float scoreStep = 0;
    bool quantizedBasis = false;
    RdPrediction predicted;
    uint64_t bytes = 0;          // measured: serializePack(pack).size()
    std::vector<std::byte> file; // serializePack(pack): the pack file, serialised once
    RdTimings timings;
};

// The planner's answer before any coding (RdPlanner::plan): the chosen candidate, k per block
// and the hull's prediction. A pure function of the planner's costs and the target, so the same
// target always gives the same plan. predicted.bytes prices the kept scores with the full pack's
// models; the coded pack (RdPlanner::code) differs from it by the change of models under
// truncation (RateDistortion_test bounds it: RateDistortion.PlanEstimateIsWithinTwoPercentOfThePack).
struct RdPlan {
    size_t candidate = 0;
    std::vector<int> k; // per block
    float scoreStep = 0;
    bool quantizedBasis = false;
    RdPrediction predicted;
    RdTimings timings; // costs and search only (codingSeconds 0)
};

// Score steps per octave in rdStepCandidates. 8 (2 until 2026-12-24, then 4): where a plan keeps
// every component a coarser ladder's next step either leaves part of the budget unspent or drops
// components, and at 60 dB one half-octave is worth about 3 dB (docs/compression.md, "A finer
// score-step ladder"). The coarse-to-fine search costs two more steps per halving of the distance.
inline constexpr int kRdStepsPerOctave = 8;

// The candidate score steps rateDistortionPack searches when RdOptions::scoreStep < 0:
// 0.0005 x 2^(i/8), i = 0..96 (0.0005 ... 2.05, in units of a premultiplied value): twelve
// octaves, kRdStepsPerOctave steps each.
std::vector<float> rdStepCandidates();

// Reports the score steps costed so far against the most a search may cost (`total`).
using RdPlanProgress = std::function<void(int done, int total)>;

// Costs computed lazily, once per score step, and kept for many targets (sweeps, the studio's
// live chart, re-budgets): each candidate's problem and its sorted hull segments are built the
// first time a search needs them and reused by every later pack() call, so a new target costs
// an allocation over the cached hulls plus the coding of one pack. Holds a reference to `full`,
// which must outlive it. Thread-safe (the cache is locked).
class RdPlanner {
  public:
    // steps: 0 (float scores) and/or positive steps; empty = rdStepCandidates(). int8Basis: also
    // try int8 basis rows with every positive step (the better prediction wins).
    RdPlanner(const PackModel& full, std::vector<float> steps = {}, double alphaWeight = 0,
              bool int8Basis = true, bool transformBasis = rdTransformBasisDefault());
    ~RdPlanner();
    RdPlanner(const RdPlanner&) = delete;
    RdPlanner& operator=(const RdPlanner&) = delete;

    // As rateDistortionPack, searching this planner's steps (options.scoreStep is ignored). More
    // than kRdExhaustiveSteps steps are searched coarse to fine (every 16th step -- two octaves
    // of the default ladder -- then the best one's neighbours at distance 8, 4, 2 and 1: at most
    // 15 of the 97 default steps), which finds
    // the best step whenever the best prediction is unimodal in the step (checked on the
    // shared projects, docs/bake-speed.md); fewer are all tried. progress (optional) is told
    // about each score step costed.
    RdResult pack(const RdOptions& options, const RdPlanProgress& progress = {}) const;
    // The search of pack() alone: costs (when not cached), allocation, prediction; no coding. A
    // re-budget on a planner that has its steps costed is an allocation over cached hulls
    // (milliseconds). Throws Error as pack() for a budget below every k = 0 pack.
    RdPlan plan(const RdOptions& options, const RdPlanProgress& progress = {}) const;
    // The plan's pack without serialising it: truncated, scores / means (/ basis) quantised as
    // the writer will code them (what reconstructs the plan's views).
    PackModel planModel(const RdPlan& plan) const;
    // The coding of pack(): the plan's pack serialised, and for a bytes target re-allocated with
    // a smaller budget until the measured size fits (pack() == code(plan(options), options)).
    RdResult code(const RdPlan& plan, const RdOptions& options) const;
    size_t candidateCount() const { return mCandidates.size(); }
    const PackModel& model() const { return mFull; } // the pack it plans over
    // Costs candidate i's step when it is not yet cached.
    const RdProblem& problem(size_t i) const;
    const RdCostSettings& candidate(size_t i) const { return mCandidates[i]; }
    // How many of the score steps are costed (cached) now, and whether candidate i's is.
    int stepsCosted() const;
    bool costed(size_t i) const;

  private:
    struct Cache;
    // Costs the given steps that are not cached yet (each step on all cores); returns the
    // seconds spent and adds the steps costed to *count.
    double ensureSteps(const std::vector<size_t>& steps, int* count, const RdPlanProgress& progress,
                       int progressTotal) const;

    const PackModel& mFull;
    std::vector<float> mSteps;
    std::vector<RdCostSettings> mCandidates;
    std::vector<size_t> mStepOf; // candidate -> index into mSteps
    std::unique_ptr<Cache> mCache;
};

// Score-step counts up to this are searched exhaustively by RdPlanner::pack.
inline constexpr size_t kRdExhaustiveSteps = 8;

// The plan's slope: the least gain per byte among the hull segments it takes (0 when it takes
// none); a component pays in this plan when its gain per byte is above it.
double rdPlanSlope(const RdPlanner& planner, const RdPlan& plan);

// Blocks the plan keeps whole (plan.k == the baked k) where the bake stopped short of the block's
// rank (discarded energy left, k below `maxK` and the value count) and the next component may
// still pay: an upper bound on its gain per byte -- the discarded energy (the next eigenvalue is
// at most that) over the cheapest component the block has -- is at least rdPlanSlope. Ascending.
std::vector<int> rdCappedBlocks(const RdPlanner& planner, const RdPlan& plan, int maxK);

// Discarded energy at or below this fraction of a block's total is rounding: its rank was reached.
inline constexpr double kRdGrowthTolerance = 1e-9;

// Growing the bake where the planner asks for more components (rdPlanGrowing).
struct RdGrowth {
    bool enabled = true;
    int maxK = 0;      // components per block at most; 0: bounded by the block's values and views only
    int maxRounds = 8; // re-bake / re-plan rounds at most
};

struct RdGrowthStats {
    int rounds = 0;          // re-bakes (0: the first plan was not capped anywhere)
    int blocksGrown = 0;     // over all rounds (a block grown twice counts twice)
    int componentsAdded = 0; // components the re-bakes added
    int cappedLeft = 0;      // blocks still capped when it stopped (at maxK, maxRounds or no gain)
    double bakeSeconds = 0;  // the re-bakes
    double planSeconds = 0;  // the re-plans (costing included)
};

// A planner over `full` and its plan for `options`.
struct RdGrownPlan {
    std::unique_ptr<RdPlanner> planner; // over `full` as grown
    RdPlan plan;
    RdGrowthStats stats;
};

// The planner gets the components it asks for: plans `options` over `full` (bakePack(images,
// bake) with FixedK, the bake's k_max), then while the plan has capped blocks (rdCappedBlocks)
// re-bakes them with twice their components (regrowBlocks, up to growth.maxK and each block's
// rank) and re-plans the whole pack. `full` is grown in place; the planner holds a reference to
// it. When the first plan is not capped anywhere that plan is returned as is, so the pack is the
// same bytes as without growth. The planner's arguments are RdPlanner's.
RdGrownPlan rdPlanGrowing(const ImageSet& images, const BakeSettings& bake, PackModel& full,
                          const std::vector<float>& steps, double alphaWeight, bool int8Basis,
                          bool transformBasis, const RdOptions& options, const RdGrowth& growth = {},
                          const RdPlanProgress& progress = {});

// The same with the re-bake left to `regrow` (it must grow `blocks` of `full` to at most k[i]
// components each, as regrowBlocks does), for callers that keep the views elsewhere than in
// memory while planning (bakeProject spills them to a file). No planner is alive while it runs.
using RdRegrow =
    std::function<void(PackModel& full, const std::vector<int>& blocks, const std::vector<int>& k)>;
RdGrownPlan rdPlanGrowing(const RdRegrow& regrow, PackModel& full, const std::vector<float>& steps,
                          double alphaWeight, bool int8Basis, bool transformBasis, const RdOptions& options,
                          const RdGrowth& growth = {}, const RdPlanProgress& progress = {});

// The whole budget: costs, allocation, truncation, quantisation. Bytes targets are met by the
// measured size (the allocation is retried with a smaller budget when the entropy coder spends
// more than predicted). Throws Error for an impossible target (a budget below the k = 0 pack, a
// PSNR that all of full's components cannot reach is NOT an error: everything is kept).
RdResult rateDistortionPack(const PackModel& full, const RdOptions& options);

} // namespace eigenpack
