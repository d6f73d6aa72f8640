// The quantisers of a pack model: scores, basis rows and means rounded to steps, as the global
// rate-distortion budget (RateDistortion.h) applies them and as `eigenpack bake --score-step`
// does alone. Each sets the model's field that tells the writer to store the quantised form
// (format v2 / v3: PackFormat.h). In place on the caller's model; no files.
#pragma once

#include "eigenpack/player/PackFormat.h" // kBasisWideMaxMagnitude
#include "eigenpack/player/PackModel.h"

#include <cstdint>
#include <span>

namespace eigenpack {

// Rounds the scores to multiples of step and sets model.scoreStep (step 0: leaves them float).
void quantizeScores(PackModel& model, float step);

// The scale of a quantised basis row: max |row| / maxLevel (levels in [-maxLevel, maxLevel];
// 2047 by default, 127 for int8 rows), coarsened to scoreStep / sqrt(eigenvalue) when that is
// larger (scoreStep > 0). The coarser step matches the
// score step in squared error per byte: a basis rounding error e_i adds e_i^2 x eigenvalue (the
// sum over views of the squared score) to the error, a score rounding error d_v adds d_v^2, so
// equal steps in those units give every quantised value the same distortion-rate slope; the
// coded rows (basisStorage 4 and 5) then spend few bits on weak components' rows, and strong
// components' rows keep the 11 significant bits a fp16 runtime basis holds.
float basisRowScale(std::span<const float> row, double eigenvalue, float scoreStep,
                    int32_t maxLevel = kBasisWideMaxMagnitude);

// Rounds every basis row to level x basisRowScale(row, its eigenvalue, scoreStep, maxLevel) and
// sets model.quantizedBasis (a quantised basis: header basisStorage 3 (int8) or 4 (coded int8) when
// every level fits 127, else 5 (coded levels up to 2047)). The reconstruction then differs by
// at most scale / 2 per basis value.
void quantizeBasis(PackModel& model, float scoreStep = 0, int32_t maxLevel = kBasisWideMaxMagnitude);

// The mean step that goes with a score step over `views` views: a mean value's rounding error e
// is in every view (e^2 x views of squared error), a score's d in one (d^2), so equal steps in
// those units are step / sqrt(views). 0 for step 0.
float meanStepFor(float scoreStep, int views);

// Rounds every mean value of the non-Empty blocks to a multiple of step and sets model.meanStep
// (format v3, section QMEA); step 0 leaves them as they are.
void quantizeMeans(PackModel& model, float step);

} // namespace eigenpack
