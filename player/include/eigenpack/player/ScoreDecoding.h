// Quantised, entropy-coded scores and coded rows: the decoding side (pack format v2/v3's QSCR
// section, coded basis rows and coded means; docs/pack-format.md). The encoder, the quantiser and
// the cost models are in core (eigenpack/core/ScoreCoding.h); the shared stream core is RansCore.h.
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
// Contexts (written by this version; files without them still read): a slot's model also depends
// on the magnitudes already decoded in the same view for the previous (up to three) components of
// the same block, ctx = min(|q1| + |q2| + |q3|, 6), or 7 for a block's first component; the
// table used is class * 8 + ctx. Strong components come with strong neighbours, so this cuts the
// bits of engine-like packs by about a tenth at no decode cost beyond a few adds.
//
// Symbols: the zigzag value z = 2|q| - (q < 0) is coded as z itself below 16, above as an
// exponent/2-bit-mantissa bucket (like Deflate's length codes) followed by its remaining low bits
// coded uniformly (8 bits at a time). |q| < 2^30.
//
// Standard library only (part of the player). Errors throw eigenpack::Error.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack {

inline constexpr int kScoreProbBits = 12; // model frequencies sum to 2^12
inline constexpr uint32_t kScoreProbScale = 1u << kScoreProbBits;
inline constexpr int kScoreMaxClasses = 64;
inline constexpr int kScoreContextCount = 8;          // contexts per class when a section has them
inline constexpr int kScoreSymbolCount = 16 + 27 * 4; // direct 0..15, then buckets of exponents 4..30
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
// Inline: the encoder's inner loops (core ScoreEncoding.cpp) call it once a score.
inline ScoreSymbol scoreSymbol(int64_t q) {
    const uint64_t z = q >= 0 ? uint64_t(q) * 2 : uint64_t(-q) * 2 - 1;
    ScoreSymbol s;
    if (z < 16) {
        s.symbol = int(z);
        return s;
    }
    const int e = 63 - std::countl_zero(z); // 4..30
    s.extraBits = e - 2;
    s.symbol = 16 + (e - 4) * 4 + int((z >> s.extraBits) & 3u);
    s.extra = uint32_t(z & ((uint64_t(1) << s.extraBits) - 1));
    return s;
}
// The zigzag value's range [first, first + 2^extraBits) of a symbol.
uint64_t scoreSymbolBase(int symbol, int& extraBits);

// The section's content, decoded (or about to be encoded).
struct CodedScores {
    float step = 0; // > 0
    uint32_t viewCount = 0, scoresPerView = 0;
    // 1: one model per class (no contexts); kScoreContextCount: model class * 8 + ctx.
    uint32_t contextCount = 1;
    std::vector<uint8_t> slotClass; // scoresPerView entries, each < kScoreMaxClasses
    std::vector<uint8_t> slotFirst; // contexts only: 1 where a block's first component is
    // per model (class, or class * contextCount + ctx): frequencies of symbols 0..n-1, sum 2^12
    // (n = 0: unused)
    std::vector<std::vector<uint16_t>> classFreq;
    std::vector<uint64_t> viewOffset; // viewCount + 1 byte offsets into `streams`, ascending
    std::vector<std::byte> streams;
};

// Section bytes <-> CodedScores. parse checks the structure (sizes, classes, frequency sums,
// offsets) and throws Error(sourceName, "section QSCR: ...").
CodedScores parseCodedScores(std::span<const std::byte> bytes, uint32_t viewCount, uint32_t scoresPerView,
                             const std::string& sourceName);

// Decodes views; owns its lookup tables (built once, ~1 KB per model) and refers to `coded`,
// which must outlive it. decodeView checks the
// stream (no read past its end, every byte used, final state as the encoder's initial one) and
// throws Error(sourceName, "section QSCR: view V: ...").
class ScoreDecoder {
  public:
    ScoreDecoder(const CodedScores& coded, std::string sourceName = "pack");
    // Writes scoresPerView dequantised scores of `view` to out.
    void decodeView(uint32_t view, std::span<float> out) const;
    // The same view's integer levels q (score = q * step); throws Error if one is beyond int16
    // (PlayerPack checks the pack's largest level first).
    void decodeViewLevels(uint32_t view, std::span<int16_t> out) const;
    const CodedScores& coded() const { return mCoded; }

    // Bytes of the decoding tables (for the players' memory figures).
    size_t tableBytes() const;

  private:
    static constexpr size_t kEntriesPerModel = 128; // >= kScoreSymbolCount
    // Slots are looked up in buckets of 2^kBucketShift: a bucket gives the symbol of its first
    // slot, and decodeView steps over the (rare) symbol starts inside the bucket. 0.5 KB a table
    // instead of 4 KB for a slot-per-entry table: the players' memory holds a few hundred tables.
    static constexpr int kBucketShift = 3;
    static constexpr size_t kBucketsPerModel = kScoreProbScale >> kBucketShift;
    const CodedScores& mCoded;
    std::string mSource;
    std::vector<uint32_t> mTableOf; // per model: its table (0: the empty models' shared one)
    std::vector<uint8_t> mSymbolOf; // per table kBucketsPerModel entries: bucket -> first symbol
    // per table kEntriesPerModel entries: start << 16 | freq; a symbol of frequency 0 starts where
    // the next one does (the empty table: at 4096), so start + freq <= slot means "a later symbol".
    std::vector<uint32_t> mEntry;
    std::vector<uint16_t> mSlotModel; // per slot: its model (contexts: class * 8 | first-flag)
    // The decoding loop; emit(j, q) stores slot j's level.
    template <class Emit> void decode(uint32_t view, size_t outSize, Emit emit) const;
};

// Integer rows coded as ONE rANS stream, for data a reader decodes once at load rather than per
// frame (pack v2's entropy-coded int8 basis rows, basisStorage 4). Row r holds rowLength[r]
// values, is given a class by its RMS as a score slot is, and is coded with its class's model
// (symbols and extra bits as for scores). |value| < 2^30.
struct CodedRows {
    std::vector<uint8_t> rowClass;                // one per row
    std::vector<std::vector<uint16_t>> classFreq; // as CodedScores::classFreq
    std::vector<std::byte> stream;                // empty from rowModels
};

// Coded rows' layout: u32 classCount, per class (u16 n, n x u16 frequency), rowCount x u8 row class, the
// stream (to the end). parse checks the structure and throws Error(sourceName, "section S: ...").
CodedRows parseCodedRows(std::span<const std::byte> bytes, size_t rowCount, const std::string& sourceName,
                         const std::string& section);
// Decodes every row into out (the sum of rowLength values), checking that the stream holds exactly
// them and that every |value| <= maxMagnitude; throws Error(sourceName, "section S: ...").
void decodeRows(const CodedRows& rows, std::span<const uint32_t> rowLength, std::span<int32_t> out,
                int64_t maxMagnitude, const std::string& sourceName, const std::string& section);

} // namespace eigenpack
