#include "eigenpack/core/Smoothing.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

namespace eigenpack {
namespace {

// nearBorder[i] = true when coordinate i lies within `band` of an interior grid line k * cellSize
// (0 < k * cellSize < extent), i.e. in [k * cellSize - band, k * cellSize + band).
std::vector<char> nearBorder(int extent, int cellSize, int band) {
    std::vector<char> near(size_t(extent), 0);
    for (long long line = cellSize; line < extent; line += cellSize) {
        const long long lo = std::max(0LL, line - band);
        const long long hi = std::min<long long>(extent, line + band);
        for (long long i = lo; i < hi; ++i) {
            near[size_t(i)] = 1;
        }
    }
    return near;
}

float median3(float a, float b, float c) {
    return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

// Median of a 3x3 window: sort each column (lo <= mid <= hi), then the median is
// med3(max of the lows, med3 of the mids, min of the highs) (A. Paeth, "Median finding on a 3x3
// grid", Graphics Gems, 1990), with branch-free min/max instead of a sort.
float median3x3(const std::array<const float*, 5>& rows, const std::array<int, 5>& cols, int c) {
    std::array<float, 3> lo{}, mid{}, hi{};
    for (size_t j = 0; j < 3; ++j) {
        const float a = rows[0][cols[j] + c], b = rows[1][cols[j] + c], d = rows[2][cols[j] + c];
        const float l = std::min(a, b), h = std::max(a, b);
        lo[j] = std::min(l, d);
        hi[j] = std::max(h, d);
        mid[j] = std::max(l, std::min(h, d));
    }
    return median3(std::max({lo[0], lo[1], lo[2]}), median3(mid[0], mid[1], mid[2]),
                   std::min({hi[0], hi[1], hi[2]}));
}

void compareExchange(float& a, float& b) {
    const float lo = std::min(a, b);
    b = std::max(a, b);
    a = lo;
}

// Odd-even transposition sort of v[i * stride], i < 5: 5 rounds sort 5 values. Written out with
// constant indices so that it unrolls into branch-free min/max on registers.
template <size_t Stride> void sort5(float* v) {
    for (size_t round = 0; round < 5; ++round) {
        if (round % 2 == 0) {
            compareExchange(v[0 * Stride], v[1 * Stride]);
            compareExchange(v[2 * Stride], v[3 * Stride]);
        } else {
            compareExchange(v[1 * Stride], v[2 * Stride]);
            compareExchange(v[3 * Stride], v[4 * Stride]);
        }
    }
}

// Median of a 5x5 window. Sort the columns, then the rows (rows stay sorted column-wise). Entry
// (i, j) then has at least (i+1)(j+1) values <= it and (5-i)(5-j) values >= it. The 6 entries with
// (5-i)(5-j) >= 14 are <= the median (rank 13 of 25) and the 6 with (i+1)(j+1) >= 14 are >= it,
// so the median is the median (7th) of the 13 remaining candidates. Holds with ties too, since
// the argument is about values.
float median5x5(const std::array<const float*, 5>& rows, const std::array<int, 5>& cols, int c) {
    std::array<float, 25> m{}; // m[i * 5 + j]: row i, column j
    for (size_t i = 0; i < 5; ++i) {
        for (size_t j = 0; j < 5; ++j) {
            m[i * 5 + j] = rows[i][cols[j] + c];
        }
    }
    for (size_t j = 0; j < 5; ++j) {
        sort5<5>(m.data() + j);
    }
    for (size_t i = 0; i < 5; ++i) {
        sort5<1>(m.data() + i * 5);
    }
    std::array<float, 13> candidates{};
    size_t n = 0;
    for (size_t i = 0; i < 5; ++i) {
        for (size_t j = 0; j < 5; ++j) {
            if ((i + 1) * (j + 1) <= 13 && (5 - i) * (5 - j) <= 13) {
                candidates[n++] = m[i * 5 + j];
            }
        }
    }
    std::nth_element(candidates.begin(), candidates.begin() + 6, candidates.end());
    return candidates[6];
}

} // namespace

void smoothSeams(ImageRGBA& image, int cellSize, const SeamSmoothing& smoothing) {
    if (smoothing.kernel != 3 && smoothing.kernel != 5) {
        throw Error("smoothSeams: median kernel must be 3 or 5, got " + std::to_string(smoothing.kernel));
    }
    if (smoothing.band < 1) {
        throw Error("smoothSeams: band must be >= 1 px, got " + std::to_string(smoothing.band));
    }
    if (cellSize < 1) {
        throw Error("smoothSeams: cellSize must be >= 1 px, got " + std::to_string(cellSize));
    }
    if (smoothing.mode == SeamMode::Off || image.empty()) {
        return;
    }
    const bool whole = smoothing.mode == SeamMode::Whole;
    const std::vector<char> nearX =
        whole ? std::vector<char>() : nearBorder(image.width, cellSize, smoothing.band);
    const std::vector<char> nearY =
        whole ? std::vector<char>() : nearBorder(image.height, cellSize, smoothing.band);

    const ImageRGBA source = image; // every median reads unfiltered values
    const int k = smoothing.kernel;
    const int r = k / 2;
    std::array<const float*, 5> rows{};
    std::array<int, 5> cols{};
    for (int y = 0; y < image.height; ++y) {
        for (int i = 0; i < k; ++i) { // replicate borders: clamp the window's rows...
            rows[size_t(i)] = source.pixel(0, std::clamp(y - r + i, 0, image.height - 1));
        }
        for (int x = 0; x < image.width; ++x) {
            if (!whole && !nearX[size_t(x)] && !nearY[size_t(y)]) {
                continue;
            }
            for (int i = 0; i < k; ++i) { // ...and columns (as float offsets)
                cols[size_t(i)] = 4 * std::clamp(x - r + i, 0, image.width - 1);
            }
            float* out = image.pixel(x, y);
            for (int c = 0; c < 4; ++c) {
                out[c] = k == 3 ? median3x3(rows, cols, c) : median5x5(rows, cols, c);
            }
        }
    }
}

std::optional<SeamMode> seamModeFromName(std::string_view name) {
    for (SeamMode mode : {SeamMode::Off, SeamMode::Band, SeamMode::Whole}) {
        if (name == toString(mode)) {
            return mode;
        }
    }
    return std::nullopt;
}

const char* toString(SeamMode mode) {
    switch (mode) {
    case SeamMode::Off:
        return "off";
    case SeamMode::Band:
        return "band";
    case SeamMode::Whole:
        return "whole";
    }
    return "unknown";
}

} // namespace eigenpack
