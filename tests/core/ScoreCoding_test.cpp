#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"

#include <cmath>
#include <gtest/gtest.h>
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
    // Quantisation error at most (1 - offset) steps, and every value pulled towards zero by at most
    // (1/2 - offset) steps more than rounding would: q is rounding's or one step nearer zero.
    for (size_t i = 0; i < scores.size(); ++i) {
        ASSERT_LE(std::fabs(scores[i] - expected[i]), float(1 - kScoreRoundingOffset) * step * 1.0001f);
        ASSERT_LE(std::fabs(expected[i]), std::fabs(scores[i]) + 0.5f * step * 1.0001f);
        const double rounded = std::round(double(scores[i]) / step);
        const double q = double(expected[i]) / step;
        ASSERT_TRUE(std::fabs(q - rounded) < 1e-3 || std::fabs(q - (rounded - (rounded > 0 ? 1 : -1))) < 1e-3)
            << i;
    }
}

TEST(ScoreCoding, RoundTripKeepsEveryMagnitudeUpToTheLargest) {
    // Magnitudes 2^0 .. 2^29 steps (up to 28 extra bits, four chunks), signs alternating, in
    // views long enough for the decoder's unchecked path and short ones for its checked tail.
    const float step = 1.0f;
    for (uint32_t slots : {3u, 60u, 600u}) {
        const uint32_t views = 5;
        std::mt19937 rng(slots);
        std::vector<float> scores(size_t(views) * slots);
        for (size_t i = 0; i < scores.size(); ++i) {
            const int e = int(rng() % 30);
            const double m = std::ldexp(1.0, e) + double(rng() % (1u << std::min(e, 20)));
            scores[i] = float(std::min(m, double(kScoreMaxMagnitude)) * ((i % 2) ? -1.0 : 1.0));
        }
        std::vector<float> expected = scores;
        quantizeScoresInPlace(expected, step);
        const CodedScores coded = encodeScores(scores, views, slots, step);
        const CodedScores parsed = parseCodedScores(serializeCodedScores(coded), views, slots, "t.epk");
        const ScoreDecoder decoder(parsed, "t.epk");
        std::vector<float> view(slots);
        for (uint32_t v = 0; v < views; ++v) {
            decoder.decodeView(v, view);
            for (uint32_t j = 0; j < slots; ++j)
                ASSERT_EQ(view[j], expected[size_t(v) * slots + j])
                    << slots << " slots, view " << v << " slot " << j;
        }
    }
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
        EXPECT_NE(errorOf([&] {
                      parseCodedScores(bad, views, slots, "t.epk");
                  }).find("t.epk: section QSCR: class " + std::to_string(used) + ": frequencies sum"),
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
        EXPECT_NE(errorOf([&] { decoder.decodeView(2, out); }).find("t.epk: section QSCR: view 2"),
                  std::string::npos);
        EXPECT_NE(errorOf([&] { decoder.decodeView(views, out); }).find("out of range"), std::string::npos);
    }
    // Bad steps and too small steps.
    const std::vector<float> s = {1.0f, 2.0f};
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 2, 0.0f); }).find("step"), std::string::npos);
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 2, 1e-12f); }).find("step is too small"), std::string::npos);
    EXPECT_NE(errorOf([&] { encodeScores(s, 1, 3, 1.0f); }).find("2 scores for 1 views x 3"),
              std::string::npos);
}

namespace {

// Rows of Laplacian integers, row r with scale 2^(r % 8) / 4 and length 1 + (r * 7) % 23, so
// every class, long and short rows and values past the direct symbols occur.
void laplacianRows(size_t rows, unsigned seed, std::vector<int32_t>& values, std::vector<uint32_t>& lengths) {
    std::mt19937 rng(seed);
    std::exponential_distribution<double> expo(1.0);
    std::bernoulli_distribution sign(0.5);
    for (size_t r = 0; r < rows; ++r) {
        lengths.push_back(uint32_t(1 + (r * 7) % 23));
        for (uint32_t i = 0; i < lengths.back(); ++i) {
            const double v = expo(rng) * double(1 << (r % 8)) / 4.0;
            values.push_back(int32_t(std::min(127.0, std::round(v))) * (sign(rng) ? 1 : -1));
        }
    }
}

} // namespace

TEST(ScoreCoding, CodedRowsRoundTripExactlyNearTheirEntropy) {
    std::vector<int32_t> values;
    std::vector<uint32_t> lengths;
    laplacianRows(400, 11, values, lengths);
    const CodedRows coded = encodeRows(values, lengths);
    const CodedRows parsed = parseCodedRows(serializeCodedRows(coded), lengths.size(), "r.epk", "BASE");
    EXPECT_EQ(parsed.rowClass, coded.rowClass);
    EXPECT_EQ(parsed.classFreq, coded.classFreq);
    std::vector<int32_t> back(values.size());
    decodeRows(parsed, lengths, back, 127, "r.epk", "BASE");
    EXPECT_EQ(back, values);
    // The models are the ones rowModels gives for cost estimates.
    const CodedRows models = rowModels(values, lengths);
    EXPECT_EQ(models.rowClass, coded.rowClass);
    EXPECT_EQ(models.classFreq, coded.classFreq);
    EXPECT_TRUE(models.stream.empty());
    // The stream costs what the models say within a few percent (the class models are the
    // measured histograms, so this is their empirical entropy).
    double bits = 0;
    size_t at = 0;
    for (size_t r = 0; r < lengths.size(); ++r)
        for (uint32_t i = 0; i < lengths[r]; ++i)
            bits += scoreSymbolBits(coded.classFreq[coded.rowClass[r]], scoreSymbol(values[at++]).symbol);
    EXPECT_NEAR(8.0 * double(coded.stream.size()), bits, 0.03 * bits + 64);
}

TEST(ScoreCoding, CorruptCodedRowsAreReported) {
    std::vector<int32_t> values;
    std::vector<uint32_t> lengths;
    laplacianRows(60, 12, values, lengths);
    const CodedRows coded = encodeRows(values, lengths);
    const std::vector<std::byte> bytes = serializeCodedRows(coded);
    std::vector<int32_t> out(values.size());
    auto decode = [&](const CodedRows& rows, int64_t maxMagnitude = 127) {
        return errorOf([&] { decodeRows(rows, lengths, out, maxMagnitude, "r.epk", "BASE"); });
    };
    EXPECT_EQ(decode(coded), "no error");
    // Truncated before the stream, a row class without a model, too many classes.
    EXPECT_NE(errorOf([&] {
                  parseCodedRows(std::span<const std::byte>(bytes).first(3), lengths.size(), "r.epk", "BASE");
              }).find("r.epk: section BASE: coded rows truncated"),
              std::string::npos);
    {
        std::vector<std::byte> bad = bytes;
        storeLe32(bad.data(), 65);
        EXPECT_NE(errorOf([&] { parseCodedRows(bad, lengths.size(), "r.epk", "BASE"); }).find("65 classes"),
                  std::string::npos);
    }
    // The stream one byte short, one byte long, a flipped byte, a value past the bound.
    CodedRows shortStream = coded;
    shortStream.stream.pop_back();
    EXPECT_NE(decode(shortStream).find("r.epk: section BASE: coded rows: stream"), std::string::npos)
        << decode(shortStream);
    CodedRows longStream = coded;
    longStream.stream.push_back(std::byte{0});
    EXPECT_NE(decode(longStream).find("r.epk: section BASE: coded rows: stream"), std::string::npos)
        << decode(longStream);
    EXPECT_NE(decode(coded, 3).find("outside [-3, 3]"), std::string::npos);
    CodedRows badFreq = coded;
    for (auto& f : badFreq.classFreq)
        if (!f.empty()) {
            f[0] ^= 1;
            break;
        }
    EXPECT_NE(decode(badFreq).find("frequencies sum"), std::string::npos);
    // Lengths that do not match the values or the rows.
    EXPECT_NE(errorOf([&] {
                  encodeRows(values, std::vector<uint32_t>{1, 2});
              }).find("row coding"),
              std::string::npos);
    std::vector<uint32_t> fewer(lengths.begin(), lengths.end() - 1);
    EXPECT_NE(errorOf([&] { decodeRows(coded, fewer, out, 127, "r.epk", "BASE"); }).find("rows"),
              std::string::npos);
}

namespace {

// views x (blocks x 6 components): within a block of a view, every component shares one
// magnitude (0.01 or 1 times 2^-j), so the earlier components predict the later ones' size.
std::vector<float> blockCorrelatedScores(uint32_t views, uint32_t blocks, unsigned seed,
                                         std::vector<uint8_t>& first) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    std::bernoulli_distribution loud(0.3);
    const uint32_t slots = blocks * 6;
    first.assign(slots, 0);
    for (uint32_t b = 0; b < blocks; ++b)
        first[b * 6] = 1;
    std::vector<float> s(size_t(views) * slots);
    for (uint32_t v = 0; v < views; ++v)
        for (uint32_t b = 0; b < blocks; ++b) {
            const float scale = loud(rng) ? 1.0f : 0.01f;
            for (uint32_t j = 0; j < 6; ++j)
                s[size_t(v) * slots + b * 6 + j] = scale * normal(rng) / float(1 << j);
        }
    return s;
}

} // namespace

TEST(ScoreCoding, ContextsRoundTripAndPayWhereBlocksShareTheirMagnitude) {
    const uint32_t views = 2000, blocks = 10, slots = blocks * 6;
    const float step = 0.02f;
    std::vector<uint8_t> first;
    const std::vector<float> scores = blockCorrelatedScores(views, blocks, 21, first);
    const CodedScores plain = encodeScores(scores, views, slots, step);
    const CodedScores coded = encodeScores(scores, views, slots, step, first);
    EXPECT_EQ(plain.contextCount, 1u);
    EXPECT_EQ(coded.contextCount, uint32_t(kScoreContextCount));
    const std::vector<std::byte> bytes = serializeCodedScores(coded);
    // The streams shrink by a sixth; the section by less, as contexts multiply the models.
    EXPECT_LT(double(coded.streams.size()), 0.85 * double(plain.streams.size()));
    EXPECT_LT(bytes.size(), serializeCodedScores(plain).size());
    const CodedScores parsed = parseCodedScores(bytes, views, slots, "t.epk");
    EXPECT_EQ(parsed.contextCount, coded.contextCount);
    EXPECT_EQ(parsed.slotFirst, first);
    EXPECT_EQ(serializeCodedScores(parsed), bytes);
    std::vector<float> expected = scores;
    quantizeScoresInPlace(expected, step);
    const ScoreDecoder decoder(parsed, "t.epk");
    std::vector<float> view(slots);
    for (uint32_t v : {views - 1, 0u, 123u}) {
        decoder.decodeView(v, view);
        for (uint32_t j = 0; j < slots; ++j)
            ASSERT_EQ(view[j], expected[size_t(v) * slots + j]) << "view " << v << " slot " << j;
    }
    // The cost estimate is what the coder spends.
    double estimate = 0;
    for (double b : scoreSlotBits(scoreModels(scores, views, slots, step, first), scores))
        estimate += b;
    // Each view ends with its 4-byte final state, of which 3 or so are the coder's constant start
    // (23 of 32 bits), so the spent bits lie between these two.
    EXPECT_LE(8.0 * double(coded.streams.size() - 4 * views), estimate * 1.01);
    EXPECT_GE(8.0 * double(coded.streams.size() - 3 * views), estimate * 0.99);
    // A context count other than 0 or 8, and a block-start flag without contexts, are refused.
    std::vector<std::byte> bad = bytes;
    storeLe32(bad.data() + 4, (loadLe32(bad.data() + 4) & 0xffffu) | (3u << 16));
    EXPECT_NE(errorOf([&] { parseCodedScores(bad, views, slots, "t.epk"); }).find("3 contexts per class"),
              std::string::npos);
    std::vector<std::byte> flagged = serializeCodedScores(plain);
    size_t at = 8;
    for (const auto& f : plain.classFreq)
        at += 2 + 2 * f.size();
    flagged[at] = std::byte(uint8_t(flagged[at]) | 0x80u);
    EXPECT_NE(errorOf([&] {
                  parseCodedScores(flagged, views, slots, "t.epk");
              }).find("t.epk: section QSCR: score slot 0"),
              std::string::npos);
    EXPECT_NE(errorOf([&] {
                  encodeScores(scores, views, slots, step, std::vector<uint8_t>(3, 0));
              }).find("3 block-start flags"),
              std::string::npos);
}

// The writer's choice: the smaller serialised section of encodeScores with and without
// contexts, coded the same bytes (the two-model pass and the parallel coder change nothing).
TEST(ScoreCoding, SmallestCodingIsTheSmallerOfBothCodings) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 6; ++trial) {
        const uint32_t views = 40 + 17 * uint32_t(trial), perView = 24;
        std::vector<uint8_t> first(perView, 0);
        for (uint32_t j = 0; j < perView; j += 6)
            first[j] = 1;
        std::vector<float> scores(size_t(views) * perView);
        std::normal_distribution<float> n(0.0f, 1.0f);
        for (uint32_t v = 0; v < views; ++v) {
            float shared = n(rng);
            for (uint32_t j = 0; j < perView; ++j) {
                if (first[j]) shared = n(rng);
                // Trials alternate between scores whose blocks share their magnitude (contexts
                // pay) and independent ones (the plain models are smaller).
                scores[size_t(v) * perView + j] =
                    (trial % 2 ? shared * 3.0f : n(rng)) / float(1 + j % 6) + 0.1f * n(rng);
            }
        }
        const float step = 0.05f * float(1 + trial);
        const std::vector<std::byte> plain = serializeCodedScores(encodeScores(scores, views, perView, step));
        const std::vector<std::byte> withContexts =
            serializeCodedScores(encodeScores(scores, views, perView, step, first));
        const std::vector<std::byte> smallest =
            serializeCodedScores(encodeScoresSmallest(scores, views, perView, step, first));
        EXPECT_EQ(smallest, withContexts.size() < plain.size() ? withContexts : plain) << trial;
    }
}
