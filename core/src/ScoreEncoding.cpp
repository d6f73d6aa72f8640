// Quantisation, models and rANS encoding of scores (ScoreCoding.h); the decoder is the player's
// (ScoreDecoding.cpp), the shared stream core is RansCore.h.
#include "RansEncoder.h"
#include "eigenpack/core/ScoreCoding.h"

#include <algorithm>
#include <cmath>

namespace eigenpack {

using namespace rans;

namespace {

size_t serializedCodedScoresSize(const CodedScores& c) {
    return 8 + modelsSize(c.classFreq) + c.slotClass.size() + 8 * c.viewOffset.size() + c.streams.size();
}

int64_t quantize(float s, float step) {
    return quantizeScore(s, step);
}

} // namespace

int64_t quantizeScore(double s, double step) {
    const double v = s / step;
    const double m = std::floor(std::fabs(v) + kScoreRoundingOffset);
    return int64_t(v < 0 ? -m : m);
}

int scoreClassOf(double rms) {
    const double c = std::floor(4.0 * std::log2(1.0 + rms));
    return int(std::clamp(c, 0.0, double(kScoreMaxClasses - 1)));
}

// The rounding surplus/deficit goes to (comes from) the most frequent symbols.
std::vector<uint16_t> scoreFrequencies(const std::vector<uint64_t>& counts) {
    int last = -1;
    uint64_t total = 0;
    for (size_t s = 0; s < counts.size(); ++s)
        if (counts[s]) {
            last = int(s);
            total += counts[s];
        }
    if (last < 0) return {};
    std::vector<uint16_t> freq(size_t(last) + 1, 0);
    int64_t sum = 0;
    for (int s = 0; s <= last; ++s)
        if (counts[size_t(s)]) {
            const double f = double(counts[size_t(s)]) * kScoreProbScale / double(total);
            freq[size_t(s)] = uint16_t(std::max<int64_t>(1, std::llround(f)));
            sum += freq[size_t(s)];
        }
    while (sum != int64_t(kScoreProbScale)) {
        if (sum > int64_t(kScoreProbScale)) {
            // Take from the largest frequency that stays >= 2.
            auto it = std::max_element(freq.begin(), freq.end());
            if (*it <= 1) break; // cannot happen: at most kScoreSymbolCount < 2^12 symbols
            --*it;
            --sum;
        } else {
            ++*std::max_element(freq.begin(), freq.end());
            ++sum;
        }
    }
    return freq;
}

void quantizeScoresInPlace(std::span<float> scores, float step) {
    if (!(step > 0) || !std::isfinite(step)) throw Error("score quantisation: step must be > 0 and finite");
    for (float& s : scores)
        s = float(double(quantize(s, step)) * double(step));
}

double scoreSymbolBits(const std::vector<uint16_t>& freq, int symbol) {
    int extra = 0;
    scoreSymbolBase(symbol, extra);
    const double f = size_t(symbol) < freq.size() ? freq[size_t(symbol)] : 0;
    const double p = std::max(f, 0.5) / kScoreProbScale; // an unseen symbol: as if half a count
    return -std::log2(p) + extra;
}

namespace {

struct Modelled {
    CodedScores coded;
    std::vector<ScoreSymbol> symbols;
};

Modelled modelScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                     std::span<const uint8_t> firstOfBlock) {
    if (!(step > 0) || !std::isfinite(step))
        throw Error(cat("score coding: step ", step, " must be > 0 and finite"));
    if (scores.size() != uint64_t(viewCount) * scoresPerView)
        throw Error(
            cat("score coding: ", scores.size(), " scores for ", viewCount, " views x ", scoresPerView));
    Modelled m;
    CodedScores& c = m.coded;
    c.step = step;
    c.viewCount = viewCount;
    c.scoresPerView = scoresPerView;
    if (!firstOfBlock.empty()) {
        if (firstOfBlock.size() != scoresPerView)
            throw Error(cat("score coding: ", firstOfBlock.size(), " block-start flags for ", scoresPerView,
                            " slots"));
        c.contextCount = kScoreContextCount;
        c.slotFirst.assign(firstOfBlock.begin(), firstOfBlock.end());
    }

    std::vector<double> sumSq(scoresPerView, 0.0);
    m.symbols.resize(scores.size());
    for (size_t i = 0; i < scores.size(); ++i) {
        if (!std::isfinite(scores[i])) throw Error(cat("score coding: score ", i, " is not finite"));
        const double v = double(scores[i]) / double(step);
        if (std::fabs(v) > double(kScoreMaxMagnitude))
            throw Error(cat("score coding: score ", scores[i], " is more than 2^30 steps of ", step,
                            " (the step is too small)"));
        const int64_t q = quantize(scores[i], step);
        m.symbols[i] = scoreSymbol(q);
        sumSq[i % scoresPerView] += double(q) * double(q);
    }
    c.slotClass.resize(scoresPerView);
    int classCount = 0;
    for (uint32_t j = 0; j < scoresPerView; ++j) {
        c.slotClass[j] = uint8_t(scoreClassOf(std::sqrt(sumSq[j] / std::max<uint32_t>(1, viewCount))));
        classCount = std::max(classCount, int(c.slotClass[j]) + 1);
    }
    const size_t models = size_t(classCount) * c.contextCount;
    std::vector<std::vector<uint64_t>> counts(models, std::vector<uint64_t>(kScoreSymbolCount, 0));
    for (uint32_t v = 0; v < viewCount; ++v) {
        ContextTracker ctx;
        for (uint32_t j = 0; j < scoresPerView; ++j) {
            const size_t i = size_t(v) * scoresPerView + j;
            ++counts[modelOf(c, j, ctx)][size_t(m.symbols[i].symbol)];
            ctx.push(quantize(scores[i], step));
        }
    }
    c.classFreq.resize(models);
    for (size_t k = 0; k < models; ++k)
        c.classFreq[k] = scoreFrequencies(counts[k]);
    return m;
}

} // namespace

CodedScores scoreModels(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                        std::span<const uint8_t> firstOfBlock) {
    return modelScores(scores, viewCount, scoresPerView, step, firstOfBlock).coded;
}

std::vector<double> scoreSlotBits(const CodedScores& c, std::span<const float> scores) {
    if (scores.size() != uint64_t(c.viewCount) * c.scoresPerView)
        throw Error(
            cat("score coding: ", scores.size(), " scores for ", c.viewCount, " views x ", c.scoresPerView));
    std::vector<std::vector<double>> table(c.classFreq.size());
    for (size_t k = 0; k < table.size(); ++k)
        for (int s = 0; s < kScoreSymbolCount; ++s)
            table[k].push_back(scoreSymbolBits(c.classFreq[k], s));
    std::vector<double> bits(c.scoresPerView, 0.0);
    for (uint32_t v = 0; v < c.viewCount; ++v) {
        ContextTracker ctx;
        for (uint32_t j = 0; j < c.scoresPerView; ++j) {
            const int64_t q = quantize(scores[size_t(v) * c.scoresPerView + j], c.step);
            bits[j] += table[modelOf(c, j, ctx)][size_t(scoreSymbol(q).symbol)];
            ctx.push(q);
        }
    }
    return bits;
}

CodedScores encodeScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView,
                         float step, std::span<const uint8_t> firstOfBlock) {
    Modelled m = modelScores(scores, viewCount, scoresPerView, step, firstOfBlock);
    CodedScores& c = m.coded;
    const std::vector<ScoreSymbol>& symbols = m.symbols;
    const std::vector<std::vector<uint32_t>> start = cumulativeStarts(c.classFreq);

    c.viewOffset.assign(size_t(viewCount) + 1, 0);
    std::vector<size_t> model(scoresPerView);
    Encoder enc;
    for (uint32_t v = 0; v < viewCount; ++v) {
        enc.x = kRansLow;
        enc.out.clear();
        // Contexts run forwards; the coder backwards.
        ContextTracker ctx;
        for (uint32_t j = 0; j < scoresPerView; ++j) {
            model[j] = modelOf(c, j, ctx);
            ctx.push(quantize(scores[size_t(v) * scoresPerView + j], step));
        }
        for (uint32_t j = scoresPerView; j-- > 0;)
            enc.putSymbol(symbols[size_t(v) * scoresPerView + j], start[model[j]], c.classFreq[model[j]]);
        enc.flush();
        std::reverse(enc.out.begin(), enc.out.end());
        c.streams.insert(c.streams.end(), enc.out.begin(), enc.out.end());
        c.viewOffset[size_t(v) + 1] = c.streams.size();
    }
    if (scores.size() > kScoreMaxScoresPerByte * serializedCodedScoresSize(c))
        throw Error(cat("score coding: ", scores.size(),
                        " scores compress below 1/512 bit each, past what a "
                        "reader accepts; use a smaller step"));
    return std::move(m.coded);
}

// Layout: f32 step, u32 (model count | contexts << 16; contexts 0 for none), per model (u16 n,
// n x u16 frequency), scoresPerView x u8 (slot class | 0x80 at a block's first component, the
// flag only with contexts), (viewCount + 1) x u64 view offsets, the streams.
std::vector<std::byte> serializeCodedScores(const CodedScores& c) {
    std::vector<std::byte> out(serializedCodedScoresSize(c));
    std::byte* p = out.data();
    storeLeF32(p, c.step);
    storeLe32(p + 4, uint32_t(c.classFreq.size()) | (c.contextCount > 1 ? c.contextCount << 16 : 0u));
    p = storeModels(p + 8, c.classFreq);
    for (size_t j = 0; j < c.slotClass.size(); ++j)
        *p++ = std::byte(uint8_t(c.slotClass[j] | (c.contextCount > 1 && c.slotFirst[j] ? 0x80u : 0u)));
    for (uint64_t o : c.viewOffset) {
        storeLe64(p, o);
        p += 8;
    }
    std::copy(c.streams.begin(), c.streams.end(), p);
    return out;
}

} // namespace eigenpack
