// The rANS core shared by the score/row encoder (core, ScoreCoding.h) and the decoder (player,
// ScoreDecoding.h): stream constants, the class models' byte layout, decoding tables, the
// stream reader and the per-view score contexts. Internal to the codec: not a stable API.
//
// rANS after Duda, "Asymmetric numeral systems" (2013), in the byte-renormalised 32-bit form:
// state x in [L, 256 L), L = 2^23; encoding symbol (start, freq) of total M = 2^12 maps
// x -> (x / freq) M + x mod freq + start after emitting low bytes while x >= (L / M) 256 freq;
// decoding inverts it. The encoder runs over a view's symbols backwards and the byte buffer is
// reversed at the end, so the decoder reads forwards.
#pragma once

#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/ScoreDecoding.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace eigenpack::rans {

inline constexpr uint32_t kRansLow = 1u << 23;

[[noreturn]] inline void failIn(const std::string& source, const std::string& section,
                                const std::string& what) {
    throw Error(std::filesystem::path(source), cat("section ", section, ": ", what));
}
[[noreturn]] inline void fail(const std::string& source, const std::string& what) {
    failIn(source, "QSCR", what);
}

// The class models as stored in QSCR and coded rows: per model u16 n, then n x u16 frequency.
using Models = std::vector<std::vector<uint16_t>>;

inline size_t modelsSize(const Models& models) {
    size_t size = 0;
    for (const auto& f : models)
        size += 2 + 2 * f.size();
    return size;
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
        if (n > uint32_t(kScoreSymbolCount))
            bad(cat("class ", k, ": ", n, " symbols (at most ", kScoreSymbolCount, ")"));
        need(2 * uint64_t(n));
        uint32_t sum = 0;
        for (uint32_t s = 0; s < n; ++s) {
            models[k].push_back(loadLe16(bytes.data() + at + 2 * s));
            sum += models[k].back();
        }
        at += 2 * size_t(n);
        if (n > 0 && sum != kScoreProbScale)
            bad(cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    return models;
}

// Decoding tables of one class: slot (12 bits) -> symbol, symbol -> (start, freq). false when the
// frequencies do not sum to the scale.
template <class Entry>
bool buildDecodeTables(const std::vector<uint16_t>& f, std::vector<uint8_t>& lookup,
                       std::vector<Entry>& entries) {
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
        return mSeen == 0 ? kScoreContextCount - 1
                          : int(std::min<int64_t>(mA + mB + mC, kScoreContextCount - 2));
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
inline size_t modelOf(const CodedScores& c, uint32_t j, ContextTracker& ctx) {
    if (c.contextCount == 1) return c.slotClass[j];
    return size_t(c.slotClass[j]) * c.contextCount + size_t(ctx.next(c.slotFirst[j] != 0));
}

} // namespace eigenpack::rans
