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

[[noreturn]] void failIn(const std::string& source, const std::string& section, const std::string& what) {
    throw Error(std::filesystem::path(source), cat("section ", section, ": ", what));
}
[[noreturn]] void fail(const std::string& source, const std::string& what) { failIn(source, "QSCR", what); }

// The class models as stored in QSCR and coded rows: per model u16 n, then n x u16 frequency.
using Models = std::vector<std::vector<uint16_t>>;

size_t modelsSize(const Models& models) {
    size_t size = 0;
    for (const auto& f : models)
        size += 2 + 2 * f.size();
    return size;
}

std::byte* storeModels(std::byte* p, const Models& models) {
    for (const auto& f : models) {
        storeLe16(p, uint16_t(f.size()));
        p += 2;
        for (uint16_t v : f) {
            storeLe16(p, v);
            p += 2;
        }
    }
    return p;
}

// Reads `count` models from bytes[at...] (advancing at), checking their sizes and sums;
// bad(what) reports a problem and does not return.
template <class Bad>
Models loadModels(std::span<const std::byte> bytes, size_t& at, uint32_t count, Bad bad) {
    Models models(count);
    auto need = [&](uint64_t n) {
        if (n > bytes.size() - at) bad(cat("truncated in a class model (", bytes.size(), " bytes)"));
    };
    for (uint32_t k = 0; k < count; ++k) {
        need(2);
        const uint32_t n = loadLe16(bytes.data() + at);
        at += 2;
        if (n > uint32_t(kScoreSymbolCount)) bad(cat("class ", k, ": ", n, " symbols (at most ", kScoreSymbolCount, ")"));
        need(2 * uint64_t(n));
        uint32_t sum = 0;
        for (uint32_t s = 0; s < n; ++s) {
            models[k].push_back(loadLe16(bytes.data() + at + 2 * s));
            sum += models[k].back();
        }
        at += 2 * size_t(n);
        if (n > 0 && sum != kScoreProbScale) bad(cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    return models;
}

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

namespace {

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
    // A symbol and its extra bits. The decoder reads the symbol, then the extra bits in 8-bit
    // chunks, low chunk first; encoding runs backwards, so the high chunk goes in first and the
    // symbol last.
    void putSymbol(const ScoreSymbol& s, const std::vector<uint32_t>& start, const std::vector<uint16_t>& freq) {
        const int chunks = (s.extraBits + 7) / 8;
        for (int chunk = chunks; chunk-- > 0;) {
            const int done = 8 * chunk;
            const int n = std::min(8, s.extraBits - done);
            putBits((s.extra >> done) & ((1u << n) - 1u), n);
        }
        put(start[size_t(s.symbol)], freq[size_t(s.symbol)]);
    }
};

// Cumulative starts of every class's frequencies (one more entry than symbols).
std::vector<std::vector<uint32_t>> cumulativeStarts(const std::vector<std::vector<uint16_t>>& classFreq) {
    std::vector<std::vector<uint32_t>> start(classFreq.size());
    for (size_t k = 0; k < classFreq.size(); ++k) {
        const auto& f = classFreq[k];
        start[k].assign(f.size() + 1, 0);
        for (size_t s = 0; s < f.size(); ++s)
            start[k][s + 1] = start[k][s] + f[s];
    }
    return start;
}

// Decoding tables of one class: slot (12 bits) -> symbol, symbol -> (start, freq). false when the
// frequencies do not sum to the scale.
template <class Entry>
bool buildDecodeTables(const std::vector<uint16_t>& f, std::vector<uint8_t>& lookup, std::vector<Entry>& entries) {
    lookup.assign(kScoreProbScale, 0);
    entries.resize(f.size());
    uint32_t start = 0;
    for (size_t s = 0; s < f.size(); ++s) {
        entries[s] = {uint16_t(start), f[s]};
        if (start + f[s] > kScoreProbScale) return false;
        std::fill_n(lookup.begin() + start, f[s], uint8_t(s));
        start += f[s];
    }
    return start == kScoreProbScale;
}

// The decoding side of one rANS stream in [p, end) (at least 4 bytes).
class RansReader {
public:
    RansReader(const std::byte* p, const std::byte* end) : mP(p), mEnd(end) {
        for (int i = 0; i < 4; ++i)
            mX = (mX << 8) | uint32_t(*mP++);
    }
    // One value (symbol and extra bits) with a class's tables; false when the stream ends early.
    template <class Entry>
    bool value(const std::vector<uint8_t>& lookup, const std::vector<Entry>& entries, int64_t& q) {
        const uint32_t slot = mX & (kScoreProbScale - 1);
        const int symbol = lookup[slot];
        const Entry e = entries[size_t(symbol)];
        if (!take(slot, e.start, e.freq)) return false;
        int extraBits = 0;
        uint64_t z = scoreSymbolBase(symbol, extraBits);
        for (int done = 0; done < extraBits;) {
            const int n = std::min(8, extraBits - done);
            const uint32_t s = mX & (kScoreProbScale - 1);
            const uint32_t bits = s >> (kScoreProbBits - n);
            if (!take(s, bits << (kScoreProbBits - n), 1u << (kScoreProbBits - n))) return false;
            z |= uint64_t(bits) << done;
            done += n;
        }
        q = (z & 1u) ? -int64_t((z + 1) / 2) : int64_t(z / 2);
        return true;
    }
    // Every byte used and the state back at the encoder's initial one.
    bool finished() const { return mP == mEnd && mX == kRansLow; }

private:
    bool take(uint32_t slot, uint32_t start, uint32_t freq) {
        mX = freq * (mX >> kScoreProbBits) + slot - start;
        while (mX < kRansLow) {
            if (mP == mEnd) return false;
            mX = (mX << 8) | uint32_t(*mP++);
        }
        return true;
    }
    const std::byte* mP;
    const std::byte* mEnd;
    uint32_t mX = 0;
};

// The context of each score of a view in slot order (ScoreCoding.h): the magnitudes of up to
// three earlier components of the same block.
class ContextTracker {
public:
    int next(bool first) {
        if (first) mA = mB = mC = mSeen = 0;
        return mSeen == 0 ? kScoreContextCount - 1 : int(std::min<int64_t>(mA + mB + mC, kScoreContextCount - 2));
    }
    void push(int64_t q) {
        mC = mB;
        mB = mA;
        mA = std::min<int64_t>(q < 0 ? -q : q, kScoreContextCount);
        ++mSeen;
    }

private:
    int64_t mA = 0, mB = 0, mC = 0;
    int mSeen = 0;
};

// The model of slot j given its context.
size_t modelOf(const CodedScores& c, uint32_t j, ContextTracker& ctx) {
    if (c.contextCount == 1) return c.slotClass[j];
    return size_t(c.slotClass[j]) * c.contextCount + size_t(ctx.next(c.slotFirst[j] != 0));
}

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

Modelled modelScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                     std::span<const uint8_t> firstOfBlock) {
    if (!(step > 0) || !std::isfinite(step))
        throw Error(cat("score coding: step ", step, " must be > 0 and finite"));
    if (scores.size() != uint64_t(viewCount) * scoresPerView)
        throw Error(cat("score coding: ", scores.size(), " scores for ", viewCount, " views x ", scoresPerView));
    Modelled m;
    CodedScores& c = m.coded;
    c.step = step;
    c.viewCount = viewCount;
    c.scoresPerView = scoresPerView;
    if (!firstOfBlock.empty()) {
        if (firstOfBlock.size() != scoresPerView)
            throw Error(cat("score coding: ", firstOfBlock.size(), " block-start flags for ", scoresPerView, " slots"));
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
        throw Error(cat("score coding: ", scores.size(), " scores for ", c.viewCount, " views x ", c.scoresPerView));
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

CodedScores encodeScores(std::span<const float> scores, uint32_t viewCount, uint32_t scoresPerView, float step,
                         std::span<const uint8_t> firstOfBlock) {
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
        throw Error(cat("score coding: ", scores.size(), " scores compress below 1/512 bit each, past what a "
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
    const uint32_t modelField = loadLe32(bytes.data() + 4);
    const uint32_t classCount = modelField & 0xffffu; // models: classes x contexts
    const uint32_t contexts = modelField >> 16;
    at = 8;
    if (!(c.step > 0) || !std::isfinite(c.step)) fail(sourceName, cat("step ", c.step, " is not > 0 and finite"));
    if (contexts != 0 && contexts != uint32_t(kScoreContextCount))
        fail(sourceName, cat(contexts, " contexts per class (0 or ", kScoreContextCount, ")"));
    c.contextCount = contexts == 0 ? 1 : contexts;
    if (classCount > uint32_t(kScoreMaxClasses) * c.contextCount)
        fail(sourceName, cat(classCount, " classes (at most ", kScoreMaxClasses * c.contextCount, ")"));
    c.classFreq = loadModels(bytes, at, classCount, [&](const std::string& what) { fail(sourceName, what); });
    need(scoresPerView, "the slot classes");
    c.slotClass.resize(scoresPerView);
    if (c.contextCount > 1) c.slotFirst.resize(scoresPerView);
    for (uint32_t j = 0; j < scoresPerView; ++j) {
        const uint8_t byte = uint8_t(bytes[at + j]);
        c.slotClass[j] = byte & 0x7fu;
        if (c.contextCount > 1) {
            c.slotFirst[j] = byte >> 7;
            // Every context of the class must fit in the table; empty models are found when used.
            if ((uint64_t(c.slotClass[j]) + 1) * c.contextCount > classCount)
                fail(sourceName, cat("score slot ", j, " uses class ", c.slotClass[j], ", which has no models"));
        } else if (byte >= classCount || c.classFreq[byte].empty()) {
            fail(sourceName, cat("score slot ", j, " uses class ", uint32_t(byte), ", which has no model"));
        }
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
    for (size_t k = 0; k < coded.classFreq.size(); ++k)
        if (!coded.classFreq[k].empty() && !buildDecodeTables(coded.classFreq[k], mLookup[k], mEntries[k]))
            fail(mSource, cat("class ", k, ": frequencies do not sum to the scale"));
    if (coded.contextCount == 1)
        for (uint8_t k : coded.slotClass)
            if (k >= mLookup.size() || mLookup[k].empty()) fail(mSource, "a score slot uses a class without a model");
    if (coded.contextCount > 1 && coded.slotFirst.size() != coded.slotClass.size())
        fail(mSource, "contexts without block-start flags");
}

void ScoreDecoder::decodeView(uint32_t view, std::span<float> out) const {
    const CodedScores& c = mCoded;
    if (view >= c.viewCount) fail(mSource, cat("view ", view, " out of range (", c.viewCount, " views)"));
    if (out.size() != c.scoresPerView)
        fail(mSource, cat("decode buffer holds ", out.size(), " scores, not ", c.scoresPerView));
    // viewOffset ascends by >= 4 (parseCodedScores): the initial state is in range.
    RansReader in(c.streams.data() + c.viewOffset[view], c.streams.data() + c.viewOffset[size_t(view) + 1]);
    const double step = c.step;
    ContextTracker ctx;
    for (uint32_t j = 0; j < c.scoresPerView; ++j) {
        const size_t k = modelOf(c, j, ctx);
        if (k >= mLookup.size() || mLookup[k].empty())
            fail(mSource, cat("view ", view, ": score slot ", j, " needs model ", k, ", which is empty"));
        int64_t q = 0;
        if (!in.value(mLookup[k], mEntries[k], q)) fail(mSource, cat("view ", view, ": stream ends early"));
        ctx.push(q);
        out[j] = float(double(q) * step);
    }
    if (!in.finished()) fail(mSource, cat("view ", view, ": stream does not decode to its end"));
}

namespace {

CodedRows modelRows(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (total != values.size())
        throw Error(cat("row coding: ", values.size(), " values for rows of ", total, " in all"));
    CodedRows r;
    r.rowClass.resize(rowLength.size());
    int classCount = 1;
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        double sumSq = 0;
        for (uint32_t j = 0; j < rowLength[i]; ++j) {
            const int64_t v = values[at + j];
            if (v > kScoreMaxMagnitude || -v > kScoreMaxMagnitude)
                throw Error(cat("row coding: value ", v, " beyond 2^30"));
            sumSq += double(v) * double(v);
        }
        r.rowClass[i] = uint8_t(scoreClassOf(std::sqrt(sumSq / std::max<uint32_t>(1, rowLength[i]))));
        classCount = std::max(classCount, int(r.rowClass[i]) + 1);
        at += rowLength[i];
    }
    std::vector<std::vector<uint64_t>> counts(size_t(classCount), std::vector<uint64_t>(kScoreSymbolCount, 0));
    at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i)
        for (uint32_t j = 0; j < rowLength[i]; ++j)
            ++counts[r.rowClass[i]][size_t(scoreSymbol(values[at++]).symbol)];
    r.classFreq.resize(size_t(classCount));
    for (int k = 0; k < classCount; ++k)
        r.classFreq[size_t(k)] = scoreFrequencies(counts[size_t(k)]);
    return r;
}

} // namespace

CodedRows rowModels(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    return modelRows(values, rowLength);
}

CodedRows encodeRows(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    CodedRows r = modelRows(values, rowLength);
    const std::vector<std::vector<uint32_t>> start = cumulativeStarts(r.classFreq);
    Encoder enc;
    size_t at = values.size();
    for (size_t i = rowLength.size(); i-- > 0;) {
        const int k = r.rowClass[i];
        for (uint32_t j = rowLength[i]; j-- > 0;)
            enc.putSymbol(scoreSymbol(values[--at]), start[size_t(k)], r.classFreq[size_t(k)]);
    }
    enc.flush();
    std::reverse(enc.out.begin(), enc.out.end());
    r.stream = std::move(enc.out);
    if (values.size() > kScoreMaxScoresPerByte * r.stream.size())
        throw Error(cat("row coding: ", values.size(), " values compress below 1/512 bit each, past what a reader accepts"));
    return r;
}

std::vector<std::byte> serializeCodedRows(const CodedRows& r) {
    std::vector<std::byte> out(4 + modelsSize(r.classFreq) + r.rowClass.size() + r.stream.size());
    std::byte* p = out.data();
    storeLe32(p, uint32_t(r.classFreq.size()));
    p = storeModels(p + 4, r.classFreq);
    for (uint8_t k : r.rowClass)
        *p++ = std::byte(k);
    std::copy(r.stream.begin(), r.stream.end(), p);
    return out;
}

CodedRows parseCodedRows(std::span<const std::byte> bytes, size_t rowCount, const std::string& sourceName,
                         const std::string& section) {
    CodedRows r;
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            failIn(sourceName, section, cat("coded rows truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(4, "the class count");
    const uint32_t classCount = loadLe32(bytes.data());
    at = 4;
    if (classCount > uint32_t(kScoreMaxClasses))
        failIn(sourceName, section, cat(classCount, " classes (at most ", kScoreMaxClasses, ")"));
    r.classFreq = loadModels(bytes, at, classCount, [&](const std::string& what) { failIn(sourceName, section, "coded rows: " + what); });
    need(rowCount, "the row classes");
    r.rowClass.resize(rowCount);
    for (size_t i = 0; i < rowCount; ++i) {
        r.rowClass[i] = uint8_t(bytes[at + i]);
        if (r.rowClass[i] >= classCount)
            failIn(sourceName, section, cat("row ", i, " uses class ", r.rowClass[i], " of ", classCount));
    }
    at += rowCount;
    need(4, "the stream");
    r.stream.assign(bytes.begin() + std::ptrdiff_t(at), bytes.end());
    return r;
}

void decodeRows(const CodedRows& r, std::span<const uint32_t> rowLength, std::span<int32_t> out,
                int64_t maxMagnitude, const std::string& sourceName, const std::string& section) {
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (rowLength.size() != r.rowClass.size() || total != out.size())
        failIn(sourceName, section, cat("coded rows: ", r.rowClass.size(), " rows coded, ", rowLength.size(),
                                        " rows of ", total, " values asked for ", out.size()));
    if (total > kScoreMaxScoresPerByte * r.stream.size())
        failIn(sourceName, section, cat(total, " values cannot be coded in ", r.stream.size(), " bytes"));
    if (r.stream.size() < 4) failIn(sourceName, section, "coded rows: stream shorter than 4 bytes");
    std::vector<std::vector<uint8_t>> lookup(r.classFreq.size());
    std::vector<std::vector<Entry>> entries(r.classFreq.size());
    for (size_t k = 0; k < r.classFreq.size(); ++k) {
        uint32_t sum = 0;
        for (uint16_t f : r.classFreq[k])
            sum += f;
        if (!r.classFreq[k].empty() && (sum != kScoreProbScale || !buildDecodeTables(r.classFreq[k], lookup[k], entries[k])))
            failIn(sourceName, section, cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    RansReader in(r.stream.data(), r.stream.data() + r.stream.size());
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        const uint8_t k = r.rowClass[i];
        if (rowLength[i] > 0 && lookup[k].empty())
            failIn(sourceName, section, cat("row ", i, " uses class ", k, ", which has no model"));
        for (uint32_t j = 0; j < rowLength[i]; ++j) {
            int64_t q = 0;
            if (!in.value(lookup[k], entries[k], q))
                failIn(sourceName, section, cat("coded rows: stream ends early in row ", i));
            if (q > maxMagnitude || -q > maxMagnitude)
                failIn(sourceName, section, cat("row ", i, ": value ", q, " outside [-", maxMagnitude, ", ", maxMagnitude, "]"));
            out[at++] = int32_t(q);
        }
    }
    if (!in.finished()) failIn(sourceName, section, "coded rows: stream does not decode to its end");
}

} // namespace eigenpack
