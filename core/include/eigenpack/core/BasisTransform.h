// Transform coding of basis rows (pack basisStorage 6, docs/pack-format.md and
// docs/spatial-coding.md): each cell's eigen-image row goes through an orthonormal 2-D DCT per
// channel (joint RGBA: after a 4-point Hadamard across the channels), its coefficients are rounded
// to levels of one step per row, and the levels are rANS-coded with contexts. The player decodes
// them at load (BasisTransformer::inverse, exact integer arithmetic) into the same runtime basis
// as every other basis storage. The transform is orthonormal, so a coefficient rounding error e
// costs e^2 x eigenvalue exactly as a basis value's does: the rate-distortion budget's step rule
// (basisRowScale) carries over to coefficients unchanged.
#pragma once

#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackModel.h"
#include "eigenpack/player/ScoreDecoding.h" // CodedRows

#include <cstdint>
#include <span>
#include <vector>

namespace eigenpack {

// Whether every block of the model fits the transform (a cell size of at most
// kBasisTransformMaxSide pixels, Pca blocks of 1 to 4 channels).
bool basisTransformFits(const PackModel& model);

// The transformer of block m's shape; channelDifferences: basisStorage 8's (no Hadamard, channel
// levels differenced), else 6's.
BasisTransformer basisTransformerOf(const BlockModel& m, bool channelDifferences = false);

// Whether new transform-coded packs difference their channel levels (basisStorage 8) rather than
// mix the channels with the Hadamard (6): kBasisChannelDifferencesDefault, or the environment
// variable EIGENPACK_BASIS_CHANNELS ("hadamard" 6, "differences" 8) when set, for measurements.
inline constexpr bool kBasisChannelDifferencesDefault = true;
bool basisChannelDifferencesDefault();

// The exact (double) orthonormal transform of one row (t.valueCount() values, pixels row-major,
// channels interleaved) into coefficients in t's layout (planes, each in scan order): per channel,
// or per Hadamard plane (t.hadamard()).
void forwardBasisTransform(const BasisTransformer& t, std::span<const float> row, std::span<double> coeffs);

// A row's coefficient step: max |coefficient| / kBasisWideMaxMagnitude, coarsened to
// scoreStep / sqrt(eigenvalue) when that is larger (basisRowScale's rule).
float transformRowStep(std::span<const double> coeffs, double eigenvalue, float scoreStep);

// A coefficient's level at a step: rounding with the zero bin widened by kScoreRoundingOffset, as
// scores are quantised, clamped to +-kBasisWideMaxMagnitude (0 for step 0).
int32_t transformLevel(double coefficient, float step);

// Transform-quantises every Pca row of the model: levels at transformRowStep, the row replaced by
// BasisTransformer::inverse of them (what a reader decodes), basisScale = the steps; sets
// quantizedBasis, transformedBasis and transformChannelDifferences (basisStorage 8 when true, 6
// when false). Throws Error when !basisTransformFits(model).
void transformQuantizeBasis(PackModel& model, float scoreStep,
                            bool channelDifferences = basisChannelDifferencesDefault());

// The coded values of a row's coefficients at a step: each coefficient's transformLevel, then the
// channel differences of t (BasisTransformer::differenceChannels).
void transformCodedLevels(const BasisTransformer& t, std::span<const double> coeffs, float step,
                          std::span<int32_t> coded);

// The coded levels of a transform-coded row (the writer's side: forward transform of the row /
// step, rounded, channel-differenced as t codes them); false when the row is not exactly
// BasisTransformer::inverse of them.
bool transformRowLevels(const BasisTransformer& t, std::span<const float> row, float step,
                        std::span<int32_t> levels);

// The class of a row of levels (one model set per class): floor(2 log2(1 + rms)), at most
// kBasisTransformMaxClasses - 1.
int transformRowClass(std::span<const int32_t> levels);

// Coding (RowEncoding.cpp). Rows of levels (rowLength[r] each, in planes of planeLength[r]) as one
// rANS stream, coefficient models per (row class, context): classFreq holds classes x
// kBasisTransformContexts models. modelsOnly: the models and classes, no stream (cost estimates).
// maxMagnitude: the widest coded value (basisTransformCodedMax: 2047 for basisStorage 6, 4094 for
// 8's channel differences); a value beyond it is an Error.
CodedRows encodeTransformRows(std::span<const int32_t> levels, std::span<const uint32_t> rowLength,
                              std::span<const uint32_t> planeLength, bool modelsOnly = false,
                              int32_t maxMagnitude = kBasisWideMaxMagnitude);
// Bits the models of encodeTransformRows spend on each row (symbols and extra bits).
std::vector<double> transformRowBits(const CodedRows& models, std::span<const int32_t> levels,
                                     std::span<const uint32_t> rowLength,
                                     std::span<const uint32_t> planeLength);
// The section bytes after the steps: u32 model count, the models, the row classes, the stream.
std::vector<std::byte> serializeTransformRows(const CodedRows& rows);

} // namespace eigenpack
