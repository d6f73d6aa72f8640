// Alpha modelled apart from RGB (`eigenpack bake --alpha separate`, issue 16 item 5): every joint
// RGBA block gets RGB components (alpha values 0) from the RGB-only bake and alpha-only
// components (RGB values 0) from a PCA of the block's alpha alone; the mean keeps RGBA. The pack
// is an ordinary joint RGBA pack (same format, same runtime layout: every reader, backend and
// player reconstructs it as is), but no component mixes alpha into RGB, so the budget spends on
// alpha only what alpha's own error (times the planner's alpha weight) is worth.
//
// Most cells' alpha is 0 in every view (Empty), 1 in every view (no alpha component at all) or
// close to binary coverage, so a block needs few alpha components.
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ImageSet.h"
#include "eigenpack/player/PackModel.h"

namespace eigenpack {

// The planner's weight of alpha's squared error beside one RGB value's for separate alpha. An
// alpha error e over a background of grey g moves each of the three composited channels by
// g e, so its squared error counts 3 g^2 e^2 against the RGB MSE: 1 is a background of grey
// 0.58, between black (0: alpha is invisible) and white (3). docs/compression.md ("Alpha
// separate") has the measured choice.
inline constexpr double kAlphaSeparateWeight = 1.0;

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
// (0: as many as the rank), every one of positive eigenvalue. A block's components are ordered by
// weighted eigenvalue (RGB: lambda, alpha: alphaWeight lambda), descending, ties RGB first, so a
// budget's truncation to k keeps the k worth most to the planner with that weight. The basis rows
// are orthonormal (RGB and alpha rows are disjoint in support), scores are the projections of
// the centred values, eigenvalues, totalEnergy and discardedEnergy are the sums of both parts:
// with every component kept the pack reconstructs the views' alpha to the bake's rounding.
// Throws Error for a per-channel or mismatched `rgb`, a set whose size differs, or
// alphaWeight < 0.
PackModel mergeAlphaComponents(const PackModel& rgb, const ImageSet& images, double alphaWeight,
                               int alphaMaxK = 0, AlphaRows alphaRows = AlphaRows::Regressed, int threads = 0);

// The whole full bake with separate alpha: bakePack(images, settings with dropAlpha) and
// mergeAlphaComponents with settings' k bound (fixedK for FixedK, maxK otherwise) for alpha too.
// settings.dropAlpha must be false; settings.channelMode JointRgba. Alpha components are kept
// as FixedK keeps them (min(k bound, rank)) whatever the budget mode: the planner chooses.
PackModel bakePackAlphaSeparate(const ImageSet& images, const BakeSettings& settings, double alphaWeight,
                                AlphaRows alphaRows = AlphaRows::Regressed, const BakeProgress& progress = {});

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
