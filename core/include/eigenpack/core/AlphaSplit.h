// Alpha that costs little (`eigenpack bake --alpha separate [--alpha-weight W]`, issue 16 item 5).
// Today's joint RGBA bake gives alpha the weight of an RGB value in the PCA but 0 in the planner:
// the components and their scores carry alpha's scatter (on the shared volumes about half of
// RGB's), so at equal bytes the scores are coarser and the RGB error larger (engine, 7 MB:
// -3.4 dB against the RGB-only pack). Here the PCA uses the planner's own metric, RGB error plus
// W times alpha error: alpha is scaled by sqrt(W) for the PCA (bakePackAlphaWeighted), so each
// component's eigenvalue is exactly what the planner, given the same W, gains by keeping it. With
// W = 0 (bakePackAlphaSeparate, AlphaRows::Regressed) the components are the RGB-only bake's and
// each row's alpha values are the least-squares fit of alpha on the component's scores: alpha
// then costs only its row values and its mean, no score. The pack is an ordinary joint RGBA pack
// (same format and runtime layout: every reader, backend and player reconstructs it as is); its
// rows are orthonormal on RGB but not unit vectors (the alpha part), which nothing relies on.
// docs/compression.md ("Alpha separate") has the measurements.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/player/PackModel.h"

#include <cstdint>

namespace eigenpack {

// The default weight of alpha's squared error beside one RGB value's with separate alpha. An
// alpha error e composited over a background of grey g moves each of the three channels by g e,
// so it counts 3 g^2 e^2 against the RGB MSE: W = 3 g^2 (0: a black background, where alpha is
// invisible, as the RGB PSNR of every comparison measures; 0.03: grey 0.1; 3: white). 0 is the
// only weight measured within 1 dB of the RGB-only packs at every rate (docs/compression.md).
inline constexpr double kAlphaSeparateWeight = 0.0;

// How much coarser than its RGB values a joint row's alpha values are coded with separate alpha
// at weight 0 (PackModel::basisAlphaFactor, pack basisStorage 7): alpha is then only as exact
// as the RGB scores explain it, far less than the rows' rounding, so finer alpha values buy
// nothing (docs/compression.md, "Coarse alpha rows"). alphaSeparateRowFactor() is this, or the
// environment variable EIGENPACK_ALPHA_ROW_FACTOR (1, 2, 4 or 8) when set, for measurements.
inline constexpr uint32_t kAlphaSeparateRowFactor = 4;
uint32_t alphaSeparateRowFactor();

// What the RGB components' rows hold on alpha.
enum class AlphaRows {
    // The least-squares fit of the block's centred alpha on the component's scores (a premultiplied
    // silhouette moves alpha with RGB, so the RGB components carry most of alpha at no score
    // bytes); the alpha components then model what those leave. The rows are no longer unit
    // vectors (RGB part orthonormal, plus the alpha part), which the planner prices exactly: a
    // row's alpha share times its eigenvalue is the alpha scatter it explains.
    Regressed,
    // 0: RGB and alpha components are disjoint in support (the rows orthonormal).
    Zero,
};

// The merged pack of `rgb` (bakePack with dropAlpha, joint RGBA) and the alpha PCA of `images`
// over the same blocks (Empty blocks stay Empty). Per block at most alphaMaxK alpha components
// (0: as many as the rank; < 0: none, the alpha the regressed rows leave is discarded: with weight
// 0 the planner never keeps an alpha component, and one left last in a block would hide that the
// plan keeps every RGB component from rdCappedBlocks; that alpha is not counted in totalEnergy or
// discardedEnergy either), every one of positive eigenvalue. A block's components
// are ordered by weighted gain (RGB: lambda plus alphaWeight times the alpha scatter its regressed row
// explains, alpha: alphaWeight lambda), descending, ties RGB first, so a budget's truncation to k keeps the
// k worth most to the planner with that weight. Scores are the projections of the centred
// values; eigenvalues are the scores' scatter; totalEnergy and discardedEnergy the sums of both parts:
// with every component kept the pack reconstructs the views' alpha to the bake's rounding.
// With alphaWeight 0 and Regressed rows the pack's basisAlphaFactor is alphaSeparateRowFactor().
// Throws Error for a per-channel or mismatched `rgb`, a set whose size differs, or
// alphaWeight < 0.
PackModel mergeAlphaComponents(const PackModel& rgb, const ImageSet& images, double alphaWeight,
                               int alphaMaxK = 0, AlphaRows alphaRows = AlphaRows::Regressed,
                               int threads = 0);

// The whole full bake with separate alpha: bakePack(images, settings with dropAlpha) and
// mergeAlphaComponents with settings' k bound (fixedK for FixedK, maxK otherwise) for alpha too.
// settings.dropAlpha must be false; settings.channelMode JointRgba. Alpha components are kept
// as FixedK keeps them (min(k bound, rank)) whatever the budget mode: the planner chooses.
PackModel bakePackAlphaSeparate(const ImageSet& images, const BakeSettings& settings, double alphaWeight,
                                AlphaRows alphaRows = AlphaRows::Regressed,
                                const BakeProgress& progress = {});

// The separate-alpha bake a budget plans and grows (weight 0, AlphaRows Regressed): the RGB-only
// bake, kept in `rgb` for alphaSeparateRegrow, merged with no alpha components (the planner keeps
// none at weight 0). Same checks as bakePackAlphaSeparate.
PackModel bakePackAlphaSeparateToGrow(const ImageSet& images, const BakeSettings& settings, PackModel& rgb,
                                      const BakeProgress& progress = {});

// The re-bake rdPlanGrowing needs to grow bakePackAlphaSeparateToGrow's pack: the blocks of `rgb`
// are regrown as regrowBlocks does, then the pack is merged again from `rgb` the same way.
// `images` and `rgb` must outlive the function; `settings` are the separate bake's (alpha kept).
// The regrown RGB components are exactly the RGB-only bake's with that k, so the grown pack is
// what bakePackAlphaSeparateToGrow gives with those k.
RdRegrow alphaSeparateRegrow(const ImageSet& images, const BakeSettings& settings, PackModel& rgb,
                             const BakeProgress& progress = {});

// Separate alpha in place: the form the pipeline's bakes use (bakeProject, studio/pipeline
// BakeProject.h; weight 0, AlphaRows::Regressed, no alpha components). `block`, baked RGB-only
// (dropAlpha) from the same pixels, gets as its rows' alpha values the least-squares fit of its
// centred alpha on each component's scores, its alpha mean, and its energies with the alpha those
// rows explain (what they leave is not modelled and not counted, as with mergeAlphaComponents'
// alphaMaxK < 0); k, the scores and the RGB values do not change, so a streamed bake can fit a
// band's blocks as it goes. `band` holds rows [firstRow, firstRow + band height) of every view,
// the block's among them; scores[v * stride + j] is component j's score in view v. The same bits
// as mergeAlphaComponents(rgb, images, 0, -1, AlphaRows::Regressed) gives the block.
void fitSeparateAlpha(BlockModel& block, const ImageSet& band, int firstRow, const float* scores,
                      size_t stride);
// Every block of `pack` (bakePack of `images` with dropAlpha, joint RGBA), in parallel, and
// pack.basisAlphaFactor = alphaSeparateRowFactor(): mergeAlphaComponents(pack, images, 0, -1,
// AlphaRows::Regressed) in place.
void fitSeparateAlpha(PackModel& pack, const ImageSet& images, int threads = 0);
// Blocks `blocks` of `pack` only (after regrowBlocks re-baked them RGB-only), their views' rows
// read with `rows` one row of cells at a time (Bake.h RegrowRows), and basisAlphaFactor as above.
void fitSeparateAlpha(PackModel& pack, const std::vector<int>& blocks, const RegrowRows& rows,
                      int threads = 0);

// Joint RGBA PCA in the planner's metric: alpha scaled by sqrt(alphaWeight) for the PCA (and the
// Empty threshold with it), the rows' and means' alpha scaled back after, so a component's RGB
// gain plus alphaWeight times its alpha gain is its eigenvalue. `images` is restored exactly.
PackModel bakePackAlphaWeighted(ImageSet& images, const BakeSettings& settings, double alphaWeight,
                                const BakeProgress& progress = {});

// How well a pack reconstructs the views' alpha (reference CPU reconstruction, values as stored).
struct AlphaMetrics {
    double psnr = 0;     // set PSNR of alpha (peak 1): 10 log10(1 / mean squared alpha error)
    double maxError = 0; // largest |alpha error| over all pixels of all views
    // Coverage: pixels whose alpha is >= 0.5 in the view and in the reconstruction, or < 0.5 in
    // both, over all pixels; and the same over the pixels with alpha > 0 in the view or the
    // reconstruction (the silhouette, where a mismatch can happen at all).
    double coverageAgreement = 0;
    double silhouetteAgreement = 0;
    // Set PSNR of RGB composited over white (premultiplied RGB + (1 - alpha)): what alpha's
    // error costs a viewer on a light page.
    double psnrOverWhite = 0;
};

// Throws Error when the pack and the set differ in views or size.
AlphaMetrics measureAlpha(const PackModel& pack, const ImageSet& truth, int threads = 0);

} // namespace eigenpack
