// The rANS encoder shared by score and row coding (core only; the decoder is the player's RansCore.h).
#pragma once

#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/player/RansCore.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenpack::rans {

inline std::byte* storeModels(std::byte* p, const Models& models) {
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
    void putSymbol(const ScoreSymbol& s, const std::vector<uint32_t>& start,
                   const std::vector<uint16_t>& freq) {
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
inline std::vector<std::vector<uint32_t>>
cumulativeStarts(const std::vector<std::vector<uint16_t>>& classFreq) {
    std::vector<std::vector<uint32_t>> start(classFreq.size());
    for (size_t k = 0; k < classFreq.size(); ++k) {
        const auto& f = classFreq[k];
        start[k].assign(f.size() + 1, 0);
        for (size_t s = 0; s < f.size(); ++s)
            start[k][s + 1] = start[k][s] + f[s];
    }
    return start;
}

} // namespace eigenpack::rans
