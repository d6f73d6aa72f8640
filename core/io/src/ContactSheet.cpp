// contactSheet (declared in ImageSetIo.h): thumbnails of chosen views in a grid.
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace eigenpack {

ImageRGBA contactSheet(const ImageSet& set, const std::vector<int>& viewIndices, int columns,
                       int thumbWidth) {
    if (set.images.empty()) throw Error("contact sheet: the image set is empty");
    if (columns < 1) throw Error("contact sheet: columns must be at least 1, got " + std::to_string(columns));
    if (thumbWidth < 1)
        throw Error("contact sheet: thumbnail width must be at least 1, got " + std::to_string(thumbWidth));
    std::vector<int> indices = viewIndices;
    if (indices.empty()) {
        indices.resize(set.images.size());
        std::iota(indices.begin(), indices.end(), 0);
    }
    for (int i : indices)
        if (i < 0 || i >= set.size())
            throw Error("contact sheet: view " + std::to_string(i) + " is out of range (the set has " +
                        std::to_string(set.size()) + " views)");

    const int count = int(indices.size());
    const int cols = std::min(columns, count);
    const int rows = (count + cols - 1) / cols;
    const int thumbHeight = std::max(1, int(std::lround(double(thumbWidth) * set.height() / set.width())));
    const int gap = kContactSheetGap;
    const int width = gap + cols * (thumbWidth + gap);
    const int height = gap + rows * (thumbHeight + gap);

    ImageRGBA sheet(width, height);
    for (size_t p = 0; p < sheet.pixelCount(); ++p) {
        float* px = sheet.rgba.data() + p * 4;
        px[0] = px[1] = px[2] = kContactSheetBackground;
        px[3] = 1.0f;
    }
    cv::Mat thumb;
    for (int k = 0; k < count; ++k) {
        const ImageRGBA& im = set.images[size_t(indices[size_t(k)])];
        // Resampling premultiplied colour keeps edges against transparency free of dark fringes.
        // cv::Mat wraps the image without copying; resize only reads it.
        cv::Mat src(im.height, im.width, CV_32FC4, const_cast<float*>(im.rgba.data()));
        // INTER_AREA averages the covered source pixels (box filter) when shrinking.
        cv::resize(src, thumb, cv::Size(thumbWidth, thumbHeight), 0, 0,
                   thumbWidth < im.width ? cv::INTER_AREA : cv::INTER_LINEAR);
        const int x0 = gap + (k % cols) * (thumbWidth + gap);
        const int y0 = gap + (k / cols) * (thumbHeight + gap);
        for (int y = 0; y < thumbHeight; ++y) {
            const float* in = thumb.ptr<float>(y);
            for (int x = 0; x < thumbWidth; ++x, in += 4) {
                // Porter-Duff "over" with premultiplied colour: c + (1 - a) * background.
                float a = std::clamp(in[3], 0.0f, 1.0f);
                float* out = sheet.pixel(x0 + x, y0 + y);
                for (int c = 0; c < 3; ++c)
                    out[c] = in[c] + (1.0f - a) * kContactSheetTile;
                out[3] = 1.0f;
            }
        }
    }
    return sheet;
}

} // namespace eigenpack
