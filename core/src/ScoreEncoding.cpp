// Quantisation, models and rANS encoding of scores (ScoreCoding.h); the decoder is the player's
// (ScoreDecoding.cpp), the shared stream core is RansCore.h.
#include "RansEncoder.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/core/ScoreCoding.h"

#include <algorithm>
#include <bit>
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

// The models only: the coder recomputes each symbol from its score (a symbol per score would be
// 12 bytes a score in memory, more than the scores themselves). With contexts, `plain` (when
// given) receives the models without them: the same classes, the counts added over contexts.
// Views are modelled in parallel chunks; sums of squared integers and counts are exact, so the
// models do not depend on the chunking.
struct Modelled {
    CodedScores coded;
    double bits = 0, plainBits = 0; // what the models spend on the symbols (cost model), in bits
};

Modelled modelScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                     std::span<const uint8_t> firstOfBlock, CodedScores* plain = nullptr) {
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

    const size_t chunks = std::min<size_t>(viewCount, size_t(4 * parallelThreads()));
    auto chunkViews = [&](size_t i, uint32_t& v0, uint32_t& v1) {
        v0 = uint32_t(uint64_t(viewCount) * i / chunks);
        v1 = uint32_t(uint64_t(viewCount) * (i + 1) / chunks);
    };
    std::vector<std::vector<double>> chunkSumSq(chunks);
    parallelFor(chunks, [&](size_t ci, int) {
        uint32_t v0, v1;
        chunkViews(ci, v0, v1);
        std::vector<double>& sumSq = chunkSumSq[ci];
        sumSq.assign(scoresPerView, 0.0);
        for (size_t i = size_t(v0) * scoresPerView; i < size_t(v1) * scoresPerView; ++i) {
            if (!std::isfinite(scores[i])) throw Error(cat("score coding: score ", i, " is not finite"));
            const double v = double(scores[i]) / double(step);
            if (std::fabs(v) > double(kScoreMaxMagnitude))
                throw Error(cat("score coding: score ", scores[i], " is more than 2^30 steps of ", step,
                                " (the step is too small)"));
            const int64_t q = quantize(scores[i], step);
            sumSq[i % scoresPerView] += double(q) * double(q);
        }
    });
    std::vector<double> sumSq(scoresPerView, 0.0);
    for (const std::vector<double>& part : chunkSumSq)
        for (uint32_t j = 0; j < scoresPerView; ++j)
            sumSq[j] += part[j];
    chunkSumSq.clear();
    c.slotClass.resize(scoresPerView);
    int classCount = 0;
    for (uint32_t j = 0; j < scoresPerView; ++j) {
        c.slotClass[j] = uint8_t(scoreClassOf(std::sqrt(sumSq[j] / std::max<uint32_t>(1, viewCount))));
        classCount = std::max(classCount, int(c.slotClass[j]) + 1);
    }
    const size_t models = size_t(classCount) * c.contextCount;
    std::vector<std::vector<uint64_t>> chunkCounts(chunks);
    parallelFor(chunks, [&](size_t ci, int) {
        uint32_t v0, v1;
        chunkViews(ci, v0, v1);
        std::vector<uint64_t>& counts = chunkCounts[ci];
        counts.assign(models * kScoreSymbolCount, 0);
        for (uint32_t v = v0; v < v1; ++v) {
            ContextTracker ctx;
            for (uint32_t j = 0; j < scoresPerView; ++j) {
                const int64_t q = quantize(scores[size_t(v) * scoresPerView + j], step);
                ++counts[modelOf(c, j, ctx) * kScoreSymbolCount + size_t(scoreSymbol(q).symbol)];
                ctx.push(q);
            }
        }
    });
    std::vector<std::vector<uint64_t>> counts(models, std::vector<uint64_t>(kScoreSymbolCount, 0));
    for (const std::vector<uint64_t>& part : chunkCounts)
        for (size_t k = 0; k < models; ++k)
            for (int sym = 0; sym < kScoreSymbolCount; ++sym)
                counts[k][size_t(sym)] += part[k * kScoreSymbolCount + size_t(sym)];
    c.classFreq.resize(models);
    auto bitsOf = [](const std::vector<uint16_t>& freq, const std::vector<uint64_t>& n) {
        double bits = 0;
        for (int sym = 0; sym < kScoreSymbolCount; ++sym)
            if (n[size_t(sym)]) bits += double(n[size_t(sym)]) * scoreSymbolBits(freq, sym);
        return bits;
    };
    for (size_t k = 0; k < models; ++k) {
        c.classFreq[k] = scoreFrequencies(counts[k]);
        m.bits += bitsOf(c.classFreq[k], counts[k]);
    }
    if (plain) {
        *plain = CodedScores{};
        plain->step = step;
        plain->viewCount = viewCount;
        plain->scoresPerView = scoresPerView;
        plain->slotClass = c.slotClass;
        plain->classFreq.resize(size_t(classCount));
        for (int k = 0; k < classCount; ++k) {
            std::vector<uint64_t> sum(kScoreSymbolCount, 0);
            for (uint32_t x = 0; x < c.contextCount; ++x)
                for (int sym = 0; sym < kScoreSymbolCount; ++sym)
                    sum[size_t(sym)] += counts[size_t(k) * c.contextCount + x][size_t(sym)];
            plain->classFreq[size_t(k)] = scoreFrequencies(sum);
            m.plainBits += bitsOf(plain->classFreq[size_t(k)], sum);
        }
    }
    return m;
}

// Codes every view of `scores` with c's models into c's streams and offsets. Each view is its
// own rANS stream, so views are coded in parallel and joined in order.
void codeViews(CodedScores& c, std::span<const float> scores) {
    const uint32_t viewCount = c.viewCount, scoresPerView = c.scoresPerView;
    const float step = c.step;
    const std::vector<std::vector<uint32_t>> start = cumulativeStarts(c.classFreq);
    std::vector<std::vector<std::byte>> streams(viewCount);
    struct Scratch {
        std::vector<size_t> model;
        std::vector<ScoreSymbol> symbols;
        Encoder enc;
    };
    std::vector<Scratch> scratch(static_cast<size_t>(parallelThreads()));
    parallelFor(viewCount, [&](size_t v, int worker) {
        Scratch& w = scratch[size_t(worker)];
        w.model.resize(scoresPerView);
        w.symbols.resize(scoresPerView);
        Encoder& enc = w.enc;
        enc.x = kRansLow;
        enc.out.clear();
        // Contexts run forwards; the coder backwards.
        ContextTracker ctx;
        for (uint32_t j = 0; j < scoresPerView; ++j) {
            w.model[j] = modelOf(c, j, ctx);
            const int64_t q = quantize(scores[v * scoresPerView + j], step);
            w.symbols[j] = scoreSymbol(q);
            ctx.push(q);
        }
        for (uint32_t j = scoresPerView; j-- > 0;)
            enc.putSymbol(w.symbols[j], start[w.model[j]], c.classFreq[w.model[j]]);
        enc.flush();
        streams[v].assign(enc.out.rbegin(), enc.out.rend());
    });
    c.viewOffset.assign(size_t(viewCount) + 1, 0);
    size_t total = 0;
    for (const auto& st : streams)
        total += st.size();
    c.streams.clear();
    c.streams.reserve(total);
    for (uint32_t v = 0; v < viewCount; ++v) {
        c.streams.insert(c.streams.end(), streams[v].begin(), streams[v].end());
        c.viewOffset[size_t(v) + 1] = c.streams.size();
    }
    if (uint64_t(viewCount) * scoresPerView > kScoreMaxScoresPerByte * serializedCodedScoresSize(c))
        throw Error(cat("score coding: ", uint64_t(viewCount) * scoresPerView,
                        " scores compress below 1/512 bit each, past what a "
                        "reader accepts; use a smaller step"));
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
    codeViews(m.coded, scores);
    return std::move(m.coded);
}

CodedScores encodeScoresSmallest(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView,
                                 float step, std::span<const uint8_t> firstOfBlock) {
    CodedScores plain;
    Modelled m = modelScores(scores, viewCount, scoresPerView, step, firstOfBlock, &plain);
    CodedScores& withContexts = m.coded;
    if (firstOfBlock.empty()) {
        codeViews(withContexts, scores);
        return std::move(withContexts);
    }
    // Modelled sizes decide when they are clearly apart (the coder is within a few bytes a view
    // of its model); close calls are settled by coding both.
    const double ctxBytes = double(modelsSize(withContexts.classFreq)) + m.bits / 8.0;
    const double plainBytes = double(modelsSize(plain.classFreq)) + m.plainBits / 8.0;
    const double margin = 0.01 * std::min(ctxBytes, plainBytes) + 16.0 * viewCount + 1024;
    if (ctxBytes + margin < plainBytes) {
        codeViews(withContexts, scores);
        return std::move(withContexts);
    }
    if (plainBytes + margin < ctxBytes) {
        codeViews(plain, scores);
        return plain;
    }
    codeViews(withContexts, scores);
    codeViews(plain, scores);
    return serializedCodedScoresSize(withContexts) < serializedCodedScoresSize(plain)
               ? std::move(withContexts)
               : std::move(plain);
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
