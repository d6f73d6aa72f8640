#include "eigenpack/Smoothing.h"

#include "eigenpack/Error.h"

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
    const int r = smoothing.kernel / 2;
    const int taps = smoothing.kernel * smoothing.kernel;
    const size_t mid = size_t(taps / 2);
    std::array<float, 25> values{};
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            if (!whole && !nearX[size_t(x)] && !nearY[size_t(y)]) {
                continue;
            }
            float* out = image.pixel(x, y);
            for (int c = 0; c < 4; ++c) {
                int k = 0;
                for (int dy = -r; dy <= r; ++dy) {
                    const int sy = std::clamp(y + dy, 0, image.height - 1); // replicate borders
                    for (int dx = -r; dx <= r; ++dx) {
                        const int sx = std::clamp(x + dx, 0, image.width - 1);
                        values[size_t(k++)] = source.pixel(sx, sy)[c];
                    }
                }
                std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(mid), values.begin() + taps);
                out[c] = values[mid];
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
