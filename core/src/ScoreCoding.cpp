// Quantised, rANS-coded scores (ScoreCoding.h). Standard library only: vendorable.
//
// rANS after Duda, "Asymmetric numeral systems" (2013), in the byte-renormalised 32-bit form:
// state x in [L, 256 L), L = 2^23; encoding symbol (start, freq) of total M = 2^12 maps
// x -> (x / freq) M + x mod freq + start after emitting low bytes while x >= (L / M) 256 freq;
// decoding inverts it. The encoder runs over a view's symbols backwards and the byte buffer is
// reversed at the end, so the decoder reads forwards.
#include "eigenpack/ScoreCoding.h"
#include "eigenpack/StringCat.h"

#include "eigenpack/Error.h"
#include "eigenpack/PackFormat.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>

namespace eigenpack {

namespace {

constexpr uint32_t kRansLow = 1u << 23;

[[noreturn]] void fail(const std::string& source, const std::string& what) {
    throw Error(std::filesystem::path(source), cat("section QSCR: ", what));
}

size_t serializedCodedScoresSize(const CodedScores& c) {
    size_t size = 8;
    for (const auto& f : c.classFreq)
        size += 2 + 2 * f.size();
    return size + c.slotClass.size() + 8 * c.viewOffset.size() + c.streams.size();
}

int64_t quantize(float s, float step) {
    return int64_t(std::llround(double(s) / double(step)));
}

// Class of a slot from the RMS of its quantised values (in steps): 4 classes per octave of 1 + rms.
int classOf(double rms) {
    const double c = std::floor(4.0 * std::log2(1.0 + rms));
    return int(std::clamp(c, 0.0, double(kScoreMaxClasses - 1)));
}

// Normalises counts to frequencies summing to kScoreProbScale, every seen symbol >= 1. The
// rounding surplus/deficit goes to (comes from) the most frequent symbols.
std::vector<uint16_t> normalise(const std::vector<uint64_t>& counts) {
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

struct Encoder {
    uint32_t x = kRansLow;
    std::vector<std::byte> out; // reversed at the end

    void put(uint32_t start, uint32_t freq) {
        const uint32_t xMax = ((kRansLow >> kScoreProbBits) << 8) * freq;
        while (x >= xMax) {
            out.push_back(std::byte(x & 0xffu));
            x >>= 8;
        }
        x = ((x / freq) << kScoreProbBits) + (x % freq) + start;
    }
    // Uniform bits, at most 8 at a time (frequency 2^(12 - n) each).
    void putBits(uint32_t value, int n) {
        const uint32_t freq = 1u << (kScoreProbBits - n);
        put(value << (kScoreProbBits - n), freq);
    }
    void flush() {
        for (int i = 0; i < 4; ++i) {
            out.push_back(std::byte(x & 0xffu));
            x >>= 8;
        }
    }
};

} // namespace

ScoreSymbol scoreSymbol(int64_t q) {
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

uint64_t scoreSymbolBase(int symbol, int& extraBits) {
    if (symbol < 16) {
        extraBits = 0;
        return uint64_t(symbol);
    }
    const int e = 4 + (symbol - 16) / 4;
    const int m = (symbol - 16) % 4;
    extraBits = e - 2;
    return uint64_t(4 + m) << extraBits;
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

Modelled modelScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step) {
    if (!(step > 0) || !std::isfinite(step))
        throw Error(cat("score coding: step ", step, " must be > 0 and finite"));
    if (scores.size() != uint64_t(viewCount) * scoresPerView)
        throw Error(cat("score coding: ", scores.size(), " scores for ", viewCount, " views x ", scoresPerView));
    Modelled m;
    CodedScores& c = m.coded;
    c.step = step;
    c.viewCount = viewCount;
    c.scoresPerView = scoresPerView;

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
        c.slotClass[j] = uint8_t(classOf(std::sqrt(sumSq[j] / std::max<uint32_t>(1, viewCount))));
        classCount = std::max(classCount, int(c.slotClass[j]) + 1);
    }
    std::vector<std::vector<uint64_t>> counts(size_t(classCount), std::vector<uint64_t>(kScoreSymbolCount, 0));
    for (size_t i = 0; i < m.symbols.size(); ++i)
        ++counts[c.slotClass[i % scoresPerView]][size_t(m.symbols[i].symbol)];
    c.classFreq.resize(size_t(classCount));
    for (int k = 0; k < classCount; ++k)
        c.classFreq[size_t(k)] = normalise(counts[size_t(k)]);
    return m;
}

} // namespace

CodedScores scoreModels(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step) {
    return modelScores(scores, viewCount, scoresPerView, step).coded;
}

CodedScores encodeScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step) {
    Modelled m = modelScores(scores, viewCount, scoresPerView, step);
    CodedScores& c = m.coded;
    const std::vector<ScoreSymbol>& symbols = m.symbols;
    const size_t classCount = c.classFreq.size();
    std::vector<std::vector<uint32_t>> start(classCount);
    for (size_t k = 0; k < classCount; ++k) {
        const auto& f = c.classFreq[k];
        start[k].assign(f.size() + 1, 0);
        for (size_t s = 0; s < f.size(); ++s)
            start[k][s + 1] = start[k][s] + f[s];
    }

    c.viewOffset.assign(size_t(viewCount) + 1, 0);
    Encoder enc;
    for (uint32_t v = 0; v < viewCount; ++v) {
        enc.x = kRansLow;
        enc.out.clear();
        for (uint32_t j = scoresPerView; j-- > 0;) {
            const ScoreSymbol& s = symbols[size_t(v) * scoresPerView + j];
            // The decoder reads the symbol, then the extra bits in 8-bit chunks, low chunk first;
            // encoding runs backwards, so the high chunk goes in first and the symbol last.
            const int chunks = (s.extraBits + 7) / 8;
            for (int chunk = chunks; chunk-- > 0;) {
                const int done = 8 * chunk;
                const int n = std::min(8, s.extraBits - done);
                enc.putBits((s.extra >> done) & ((1u << n) - 1u), n);
            }
            const int k = c.slotClass[j];
            enc.put(start[size_t(k)][size_t(s.symbol)], c.classFreq[size_t(k)][size_t(s.symbol)]);
        }
        enc.flush();
        std::reverse(enc.out.begin(), enc.out.end());
        c.streams.insert(c.streams.end(), enc.out.begin(), enc.out.end());
        c.viewOffset[size_t(v) + 1] = c.streams.size();
    }
    if (scores.size() > kScoreMaxScoresPerByte * serializedCodedScoresSize(c))
        throw Error(cat("score coding: ", scores.size(), " scores compress below 1/512 bit each, past what a "
                        "reader accepts; use a smaller step"));
    return std::move(m.coded);
}

// Layout: f32 step, u32 classCount, per class (u16 n, n x u16 frequency), scoresPerView x u8 slot
// class, (viewCount + 1) x u64 view offsets, the streams.
std::vector<std::byte> serializeCodedScores(const CodedScores& c) {
    std::vector<std::byte> out(serializedCodedScoresSize(c));
    std::byte* p = out.data();
    storeLeF32(p, c.step);
    storeLe32(p + 4, uint32_t(c.classFreq.size()));
    p += 8;
    for (const auto& f : c.classFreq) {
        storeLe16(p, uint16_t(f.size()));
        p += 2;
        for (uint16_t v : f) {
            storeLe16(p, v);
            p += 2;
        }
    }
    for (uint8_t k : c.slotClass)
        *p++ = std::byte(k);
    for (uint64_t o : c.viewOffset) {
        storeLe64(p, o);
        p += 8;
    }
    std::copy(c.streams.begin(), c.streams.end(), p);
    return out;
}

CodedScores parseCodedScores(std::span<const std::byte> bytes, uint32_t viewCount, uint32_t scoresPerView,
                             const std::string& sourceName) {
    CodedScores c;
    c.viewCount = viewCount;
    c.scoresPerView = scoresPerView;
    if (uint64_t(viewCount) * scoresPerView > kScoreMaxScoresPerByte * uint64_t(bytes.size()))
        fail(sourceName, cat(viewCount, " views x ", scoresPerView, " scores cannot be coded in ", bytes.size(),
                             " bytes (at most ", kScoreMaxScoresPerByte, " scores per byte)"));
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            fail(sourceName, cat("truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(8, "the step and class count");
    c.step = loadLeF32(bytes.data());
    const uint32_t classCount = loadLe32(bytes.data() + 4);
    at = 8;
    if (!(c.step > 0) || !std::isfinite(c.step)) fail(sourceName, cat("step ", c.step, " is not > 0 and finite"));
    if (classCount > uint32_t(kScoreMaxClasses))
        fail(sourceName, cat(classCount, " classes (at most ", kScoreMaxClasses, ")"));
    c.classFreq.resize(classCount);
    for (uint32_t k = 0; k < classCount; ++k) {
        need(2, "a class model");
        const uint32_t n = loadLe16(bytes.data() + at);
        at += 2;
        if (n > uint32_t(kScoreSymbolCount))
            fail(sourceName, cat("class ", k, ": ", n, " symbols (at most ", kScoreSymbolCount, ")"));
        need(2 * uint64_t(n), "a class model");
        uint32_t sum = 0;
        for (uint32_t s = 0; s < n; ++s) {
            c.classFreq[k].push_back(loadLe16(bytes.data() + at + 2 * s));
            sum += c.classFreq[k].back();
        }
        at += 2 * size_t(n);
        if (n > 0 && sum != kScoreProbScale)
            fail(sourceName, cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    need(scoresPerView, "the slot classes");
    c.slotClass.resize(scoresPerView);
    for (uint32_t j = 0; j < scoresPerView; ++j) {
        c.slotClass[j] = uint8_t(bytes[at + j]);
        if (c.slotClass[j] >= classCount || c.classFreq[c.slotClass[j]].empty())
            fail(sourceName, cat("score slot ", j, " uses class ", c.slotClass[j], ", which has no model"));
    }
    at += scoresPerView;
    need(8 * (uint64_t(viewCount) + 1), "the view offsets");
    c.viewOffset.resize(size_t(viewCount) + 1);
    for (size_t v = 0; v <= viewCount; ++v)
        c.viewOffset[v] = loadLe64(bytes.data() + at + 8 * v);
    at += 8 * (size_t(viewCount) + 1);
    const uint64_t streamBytes = bytes.size() - at;
    if (c.viewOffset[0] != 0) fail(sourceName, "view offsets do not start at 0");
    for (size_t v = 0; v < viewCount; ++v)
        if (c.viewOffset[v + 1] > streamBytes || c.viewOffset[v + 1] < c.viewOffset[v] ||
            c.viewOffset[v + 1] - c.viewOffset[v] < 4)
            fail(sourceName, cat("view ", v, ": stream offsets are not ascending by at least 4 bytes"));
    if (c.viewOffset[viewCount] != streamBytes)
        fail(sourceName, cat("the streams end at ", c.viewOffset[viewCount], ", but the section has ", streamBytes,
                             " stream bytes"));
    c.streams.assign(bytes.begin() + std::ptrdiff_t(at), bytes.end());
    return c;
}

ScoreDecoder::ScoreDecoder(const CodedScores& coded, std::string sourceName)
    : mCoded(coded), mSource(std::move(sourceName)) {
    mLookup.resize(coded.classFreq.size());
    mEntries.resize(coded.classFreq.size());
    for (size_t k = 0; k < coded.classFreq.size(); ++k) {
        const auto& f = coded.classFreq[k];
        if (f.empty()) continue;
        mLookup[k].assign(kScoreProbScale, 0);
        mEntries[k].resize(f.size());
        uint32_t start = 0;
        for (size_t s = 0; s < f.size(); ++s) {
            mEntries[k][s] = {uint16_t(start), f[s]};
            if (start + f[s] > kScoreProbScale) fail(mSource, cat("class ", k, ": frequencies exceed the scale"));
            std::fill_n(mLookup[k].begin() + start, f[s], uint8_t(s));
            start += f[s];
        }
        if (start != kScoreProbScale) fail(mSource, cat("class ", k, ": frequencies do not sum to the scale"));
    }
    for (uint8_t k : coded.slotClass)
        if (k >= mLookup.size() || mLookup[k].empty()) fail(mSource, "a score slot uses a class without a model");
}

void ScoreDecoder::decodeView(uint32_t view, std::span<float> out) const {
    const CodedScores& c = mCoded;
    if (view >= c.viewCount) fail(mSource, cat("view ", view, " out of range (", c.viewCount, " views)"));
    if (out.size() != c.scoresPerView)
        fail(mSource, cat("decode buffer holds ", out.size(), " scores, not ", c.scoresPerView));
    const std::byte* p = c.streams.data() + c.viewOffset[view];
    const std::byte* const end = c.streams.data() + c.viewOffset[size_t(view) + 1];
    auto overrun = [&] { fail(mSource, cat("view ", view, ": stream ends early")); };
    uint32_t x = 0;
    for (int i = 0; i < 4; ++i)
        x = (x << 8) | uint32_t(*p++); // viewOffset ascends by >= 4: in range
    auto take = [&](uint32_t slot, uint32_t start, uint32_t freq) {
        x = freq * (x >> kScoreProbBits) + slot - start;
        while (x < kRansLow) {
            if (p == end) overrun();
            x = (x << 8) | uint32_t(*p++);
        }
    };
    const double step = c.step;
    for (uint32_t j = 0; j < c.scoresPerView; ++j) {
        const uint8_t k = c.slotClass[j];
        const uint32_t slot = x & (kScoreProbScale - 1);
        const int symbol = mLookup[k][slot];
        const Entry e = mEntries[k][size_t(symbol)];
        take(slot, e.start, e.freq);
        int extraBits = 0;
        uint64_t z = scoreSymbolBase(symbol, extraBits);
        for (int done = 0; done < extraBits;) {
            const int n = std::min(8, extraBits - done);
            const uint32_t s = x & (kScoreProbScale - 1);
            const uint32_t value = s >> (kScoreProbBits - n);
            take(s, value << (kScoreProbBits - n), 1u << (kScoreProbBits - n));
            z |= uint64_t(value) << done;
            done += n;
        }
        const int64_t q = (z & 1u) ? -int64_t((z + 1) / 2) : int64_t(z / 2);
        out[j] = float(double(q) * step);
    }
    if (p != end || x != kRansLow) fail(mSource, cat("view ", view, ": stream does not decode to its end"));
}

} // namespace eigenpack
