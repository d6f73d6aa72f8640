// The symbol mapping shared by the score encoder and decoder (ScoreDecoding.h).
#include "eigenpack/player/ScoreDecoding.h"

#include <bit>

namespace eigenpack {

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

} // namespace eigenpack
