// A view set's images in memory: one premultiplied RGBA float image per view, all the same size.
// Files (OpenEXR half, 8-bit sRGB PNG, manifest, import of foreign folders) are in ImageSetIo.h
// (library eigenpack_core_io).
#pragma once

#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/Image.h"

#include <vector>

namespace eigenpack {

struct ImageSet {
    ViewSet viewSet;
    std::vector<ImageRGBA> images; // images[i] is the render of viewSet[i]

    int width() const { return images.empty() ? 0 : images.front().width; }
    int height() const { return images.empty() ? 0 : images.front().height; }
    int size() const { return int(images.size()); }
};

} // namespace eigenpack
