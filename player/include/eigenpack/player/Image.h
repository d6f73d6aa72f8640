// An RGBA float image, premultiplied alpha, row-major, top row first.
#pragma once

#include <cstddef>
#include <vector>

namespace eigenpack {

struct ImageRGBA {
    int width = 0;
    int height = 0;
    std::vector<float> rgba; // width * height * 4, premultiplied

    ImageRGBA() = default;
    ImageRGBA(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0.0f) {}

    float* pixel(int x, int y) { return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4; }
    const float* pixel(int x, int y) const {
        return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4;
    }
    size_t pixelCount() const { return size_t(width) * size_t(height); }
    bool empty() const { return rgba.empty(); }
};

} // namespace eigenpack
