// The symbol mapping shared by the score encoder and decoder (ScoreDecoding.h).
#include "eigenpack/player/ScoreDecoding.h"

#include <bit>

namespace eigenpack {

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
