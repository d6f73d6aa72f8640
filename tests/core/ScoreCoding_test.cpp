#include "eigenpack/Error.h"
#include "eigenpack/ScoreCoding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

using namespace eigenpack;

namespace {

// views x slots scores, slot j Laplacian with scale 2^(j % 12) * 0.01 (some below the step, some
// far above it, so every symbol range and the extra bits are exercised).
std::vector<float> laplacianScores(uint32_t views, uint32_t slots, unsigned seed) {
    std::mt19937 rng(seed);
    std::exponential_distribution<float> expo(1.0f);
    std::bernoulli_distribution sign(0.5);
    std::vector<float> s(size_t(views) * slots);
    for (uint32_t v = 0; v < views; ++v)
        for (uint32_t j = 0; j < slots; ++j) {
            const float scale = 0.01f * float(1 << (j % 12));
            s[size_t(v) * slots + j] = (sign(rng) ? 1.0f : -1.0f) * expo(rng) * scale;
        }
    return s;
}

template <class F> std::string errorOf(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

} // namespace

TEST(ScoreCoding, SymbolMappingIsABijectionOnZigzagValues) {
    for (int64_t q = -70000; q <= 70000; ++q) {
        const ScoreSymbol s = scoreSymbol(q);
        ASSERT_GE(s.symbol, 0);
        ASSERT_LT(s.symbol, kScoreSymbolCount);
        int extraBits = -1;
        const uint64_t base = scoreSymbolBase(s.symbol, extraBits);
        ASSERT_EQ(extraBits, s.extraBits);
        ASSERT_LT(s.extra, uint64_t(1) << std::max(0, extraBits));
        const uint64_t z = q >= 0 ? uint64_t(q) * 2 : uint64_t(-q) * 2 - 1;
        ASSERT_EQ(base + s.extra, z) << q;
    }
    EXPECT_LT(scoreSymbol(kScoreMaxMagnitude).symbol, kScoreSymbolCount);
    EXPECT_LT(scoreSymbol(-kScoreMaxMagnitude).symbol, kScoreSymbolCount);
}

TEST(ScoreCoding, RoundTripGivesTheQuantisedScoresViewByView) {
    const uint32_t views = 37, slots = 29;
    const float step = 0.013f;
    const std::vector<float> scores = laplacianScores(views, slots, 3);
    std::vector<float> expected = scores;
    quantizeScoresInPlace(expected, step);
    const CodedScores coded = encodeScores(scores, views, slots, step);
    const std::vector<std::byte> bytes = serializeCodedScores(coded);
    const CodedScores parsed = parseCodedScores(bytes, views, slots, "t.epk");
    EXPECT_EQ(serializeCodedScores(parsed), bytes);
    const ScoreDecoder decoder(parsed, "t.epk");
    std::vector<float> view(slots);
    // Any view alone, in any order.
    for (uint32_t v : {views - 1, 0u, 17u, 5u}) {
        decoder.decodeView(v, view);
        for (uint32_t j = 0; j < slots; ++j)
            ASSERT_EQ(view[j], expected[size_t(v) * slots + j]) << "view " << v << " slot " << j;
    }
    // Quantisation error at most half a step.
    for (size_t i = 0; i < scores.size(); ++i)
        ASSERT_LE(std::fabs(scores[i] - expected[i]), 0.5f * step * 1.0001f);
}

TEST(ScoreCoding, CostIsNearTheEntropyOfTheQuantisedScores) {
    // Slots of one Laplacian distribution (scale 6 steps): the coded size, less the 4-byte state
    // each view flushes, is within a few percent of the empirical entropy of the quantised values.
    const uint32_t views = 400, slots = 50;
    std::mt19937 rng(9);
    std::exponential_distribution<float> expo(1.0f);
    std::bernoulli_distribution sign(0.5);
    std::vector<float> scores(size_t(views) * slots);
    std::map<int64_t, int> histogram;
    for (float& s : scores) {
        s = (sign(rng) ? 1.0f : -1.0f) * expo(rng) * 6.0f;
        ++histogram[std::llround(s)];
    }
    double entropyBits = 0;
    for (const auto& [q, n] : histogram)
        entropyBits -= n * std::log2(double(n) / double(scores.size()));
    const CodedScores coded = encodeScores(scores, views, slots, 1.0f);
    const double bits = 8.0 * double(coded.streams.size() - 4 * views);
    EXPECT_LT(bits, entropyBits * 1.06);
    EXPECT_GT(bits, entropyBits * 0.94);
}

TEST(ScoreCoding, CorruptStreamsAndTablesAreReported) {
    const uint32_t views = 6, slots = 20;
    const CodedScores coded = encodeScores(laplacianScores(views, slots, 5), views, slots, 0.02f);
    std::vector<std::byte> bytes = serializeCodedScores(coded);
    // A frequency table that does not sum to the scale.
    {
        std::vector<std::byte> bad = bytes;
        size_t at = 8, used = 0;
        while (coded.classFreq[used].empty()) {
            at += 2;
            ++used;
        }
        bad[at + 2] = std::byte(uint8_t(bad[at + 2]) ^ 0x01u); // first frequency of the first used class
        EXPECT_NE(errorOf([&] { parseCodedScores(bad, views, slots, "t.epk"); })
                      .find("t.epk: section QSCR: class " + std::to_string(used) + ": frequencies sum"),
                  std::string::npos);
    }
    // Truncation.
    EXPECT_NE(errorOf([&] {
                  parseCodedScores(std::span<const std::byte>(bytes).first(9), views, slots, "t.epk");
              }).find("section QSCR: truncated"),
              std::string::npos);
    // A flipped byte inside view 2's stream: decoding that view reports it (or decodes to other
    // values; the pack's CRC catches that case before).
    {
        CodedScores bad = coded;
        bad.streams[size_t(bad.viewOffset[2]) + 4] ^= std::byte{0x5a};
        bad.viewOffset[3] -= 1; // and one byte short: must not read past it
        const ScoreDecoder decoder(bad, "t.epk");
        std::vector<float> out(slots);
        EXPECT_NE(errorOf([&] { decoder.decodeView(2, out); }).find("t.epk: section QSCR: view 2"), std::string::npos);
        EXPECT_NE(errorOf([&] { decoder.decodeView(views, out); }).find("out of range"), std::string::npos);
    }
    // Bad steps and too small steps.
    const std::vector<float> s = {1.0f, 2.0f};
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 2, 0.0f); }).find("step"), std::string::npos);
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 2, 1e-12f); }).find("step is too small"), std::string::npos);
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 3, 1.0f); }).find("2 scores for 1 views x 3"), std::string::npos);
}
