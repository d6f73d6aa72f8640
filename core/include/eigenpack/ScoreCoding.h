// Quantised, entropy-coded scores: pack format v2's QSCR section (docs/pack-format.md).
//
// Scores are quantised uniformly with ONE step for the whole pack, q = round(s / step), so the
// bits a component gets follow its eigenvalue by themselves (a component whose scores spread over
// 2^b steps costs about b bits per view; one below the step costs almost nothing). Each score slot
// (block b, component j: one column of the view-major score matrix) is assigned one of up to
// kScoreMaxClasses static probability models ("classes", by the slot's RMS in steps); the models
// are the measured histograms of their slots, stored in the section (no floating-point model is
// evaluated at decode time, so decoding is bit-exact everywhere). Every view is one rANS stream
// (range asymmetric numeral system, Duda 2013; 32-bit state, byte renormalisation, 12-bit
// probabilities), so a player decodes exactly one view's scores per frame.
//
// Symbols: the zigzag value z = 2|q| - (q < 0) is coded as z itself below 16, above as an
// exponent/2-bit-mantissa bucket (like Deflate's length codes) followed by its remaining low bits
// coded uniformly (8 bits at a time). |q| < 2^30.
//
// Standard library only (vendorable with the pack reader). Errors throw eigenpack::Error.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

inline constexpr int kScoreProbBits = 12;                 // model frequencies sum to 2^12
inline constexpr uint32_t kScoreProbScale = 1u << kScoreProbBits;
inline constexpr int kScoreMaxClasses = 64;
inline constexpr int kScoreSymbolCount = 16 + 27 * 4;    // direct 0..15, then buckets of exponents 4..30
inline constexpr int64_t kScoreMaxMagnitude = (int64_t(1) << 30) - 1;
// Entropy coding can make all-zero scores nearly free; to keep a reader's decoded size bounded by
// the file size, a section may hold at most this many scores per byte (1/512 bit per score on
// average; real packs stay far below). Both the encoder and the parser enforce it.
inline constexpr uint64_t kScoreMaxScoresPerByte = 4096;

// Zigzag symbol mapping (exposed for tests and cost estimates).
struct ScoreSymbol {
    int symbol = 0;     // [0, kScoreSymbolCount)
    int extraBits = 0;  // raw low bits that follow
    uint32_t extra = 0; // their value
};
ScoreSymbol scoreSymbol(int64_t q);
// The zigzag value's range [first, first + 2^extraBits) of a symbol.
uint64_t scoreSymbolBase(int symbol, int& extraBits);

// The section's content, decoded (or about to be encoded).
struct CodedScores {
    float step = 0; // > 0
    uint32_t viewCount = 0, scoresPerView = 0;
    std::vector<uint8_t> slotClass;              // scoresPerView entries, each < classFreq.size()
    std::vector<std::vector<uint16_t>> classFreq; // per class: frequencies of symbols 0..n-1, sum 2^12 (n = 0: unused)
    std::vector<uint64_t> viewOffset;            // viewCount + 1 byte offsets into `streams`, ascending
    std::vector<std::byte> streams;
};

// The probability models encodeScores would use, without coding: slotClass and classFreq of a
// CodedScores (streams and offsets left empty). For cost estimates (RateDistortion.h).
CodedScores scoreModels(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step);

// Quantises view-major scores (views x scoresPerView) with `step`, chooses classes and models,
// and codes every view. Throws Error for step <= 0 or not finite, a size mismatch, a non-finite
// score or |score / step| beyond kScoreMaxMagnitude (the step is too small for these scores).
CodedScores encodeScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step);

// Rounds every score to its quantised value q * step (what a v2 reader gives back).
void quantizeScoresInPlace(std::span<float> scores, float step);

// Section bytes <-> CodedScores. parse checks the structure (sizes, classes, frequency sums,
// offsets) and throws Error(sourceName, "section QSCR: ...").
std::vector<std::byte> serializeCodedScores(const CodedScores& coded);
CodedScores parseCodedScores(std::span<const std::byte> bytes, uint32_t viewCount, uint32_t scoresPerView,
                             const std::string& sourceName);

// Decodes views; owns its lookup tables (built once, ~4 KB per class) and refers to `coded`,
// which must outlive it. decodeView checks the
// stream (no read past its end, every byte used, final state as the encoder's initial one) and
// throws Error(sourceName, "section QSCR: view V: ...").
class ScoreDecoder {
public:
    ScoreDecoder(const CodedScores& coded, std::string sourceName = "pack");
    // Writes scoresPerView dequantised scores of `view` to out.
    void decodeView(uint32_t view, std::span<float> out) const;
    const CodedScores& coded() const { return mCoded; }

private:
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    const CodedScores& mCoded;
    std::string mSource;
    std::vector<std::vector<uint8_t>> mLookup; // per class: slot (12 bits) -> symbol
    std::vector<std::vector<Entry>> mEntries;  // per class: symbol -> (start, freq)
};

// Bits an entropy coder with these per-class frequencies spends on symbol `symbol` (including
// its extra bits): the cost model the rate-distortion budget uses.
double scoreSymbolBits(const std::vector<uint16_t>& freq, int symbol);

} // namespace eigenpack
