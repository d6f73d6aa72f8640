// Quantised, entropy-coded scores and coded rows: the encoding side -- the quantiser, the
// probability models, the rANS encoder, the cost models the rate-distortion budget uses, and the
// section bytes. The format and the decoder are the player's (eigenpack/player/ScoreDecoding.h).
#pragma once

#include "eigenpack/player/ScoreDecoding.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

// The quantiser: q = sign(s) floor(|s| / step + offset). An offset below 1/2 widens the zero bin
// and pulls every value towards zero (a dead zone): fewer bits for slightly more error, which
// the rate-distortion budget prices like any other error. Exact multiples of the step map to
// themselves, so re-quantising decoded scores gives the same integers.
inline constexpr double kScoreRoundingOffset = 0.40;
int64_t quantizeScore(double s, double step);

// The probability models encodeScores would use, without coding: slotClass and classFreq of a
// CodedScores (streams and offsets left empty). For cost estimates (RateDistortion.h).
// firstOfBlock (scoresPerView flags, 1 at every block's first score slot) turns the contexts on;
// empty gives a section without them.
CodedScores scoreModels(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                        std::span<const uint8_t> firstOfBlock = {});

// Quantises view-major scores (views x scoresPerView) with `step`, chooses classes and models,
// and codes every view. Throws Error for step <= 0 or not finite, a size mismatch, a non-finite
// score or |score / step| beyond kScoreMaxMagnitude (the step is too small for these scores).
CodedScores encodeScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView,
                         float step, std::span<const uint8_t> firstOfBlock = {});

// The smaller of encodeScores with contexts (firstOfBlock) and without, as the pack writer stores
// it (the serialised sizes compared; equal sizes keep the plain one): one modelling pass serves
// both (the plain models are the context models added over contexts), and only the one whose
// modelled size is clearly smaller is coded; both when they are within about 1 %. Views are coded
// in parallel. Throws as encodeScores.
CodedScores encodeScoresSmallest(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView,
                                 float step, std::span<const uint8_t> firstOfBlock);

// Per score slot, the bits the models spend on it over all views (symbols and extra bits):
// what the rate-distortion budget charges a component's scores.
std::vector<double> scoreSlotBits(const CodedScores& models, std::span<const float> scores);

// Rounds every score to its quantised value q * step (what a v2 reader gives back).
void quantizeScoresInPlace(std::span<float> scores, float step);

// CodedScores -> section bytes (parseCodedScores, in the player, reads them back).
std::vector<std::byte> serializeCodedScores(const CodedScores& coded);

// Bits an entropy coder with these per-class frequencies spends on symbol `symbol` (including
// its extra bits): the cost model the rate-distortion budget uses.
double scoreSymbolBits(const std::vector<uint16_t>& freq, int symbol);

// The model rules shared by score slots and coded rows (for cost estimates): the class of a slot
// or row from the RMS of its quantised values in steps (4 classes per octave of 1 + rms, at most
// kScoreMaxClasses), and a class's frequencies from its symbol counts (sum 2^12, every seen
// symbol >= 1; empty when nothing was seen).
int scoreClassOf(double rms);
std::vector<uint16_t> scoreFrequencies(const std::vector<uint64_t>& counts);

// The models encodeRows would use, without coding (for cost estimates and tests).
CodedRows rowModels(std::span<const int32_t> values, std::span<const uint32_t> rowLength);
// Throws Error when the lengths do not add up to values.size() or a value is out of range.
CodedRows encodeRows(std::span<const int32_t> values, std::span<const uint32_t> rowLength);
// CodedRows -> bytes (parseCodedRows, in the player, reads them back).
std::vector<std::byte> serializeCodedRows(const CodedRows& rows);

} // namespace eigenpack
