// Turning a folder of renders made elsewhere (a turntable of PNGs, a grid of EXRs) into an image
// set without writing a layout file: the images are taken in name order and fill the views of
// an azimuth x elevation grid. `eigenpack import` and the studio's "Open image folder" (a folder
// without manifest.json) call these; importImageFolder (ImageSetIo.h) reads a layout file.
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/core/ViewSet.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace eigenpack {

// How the images of a folder map to views.
struct ImportLayout {
    enum class Kind { LayoutFile, Grid, Turntable };
    Kind kind = Kind::Turntable;
    std::filesystem::path layoutFile; // LayoutFile: the JSON of importImageFolder
    int azimuthCount = 36;            // Grid / Turntable: views around
    int elevationCount = 1;           // Grid: rows of views (Turntable: 1)
    bool hemisphere = false;          // Grid: elevations in [0, max] instead of [-max, +max]
    float maxElevationDeg = 80;       // Grid: the highest row (Turntable: elevation 0)
    float fovYDeg = 30;               // the renders' vertical field of view (perspective)
    bool reverse = false;             // the files turn the other way: file i shows azimuth -i * step
};

// The .png / .exr files of `dir` (not recursing), in natural name order: digit runs compare as
// numbers, so "shot 2.png" comes before "shot 10.png". Throws Error(dir) when it is not a folder.
std::vector<std::filesystem::path> listImageFiles(const std::filesystem::path& dir);

// The view set a Grid / Turntable layout describes.
ViewSetSettings importViewSetSettings(const ImportLayout& layout);

// Imports `dir` as the layout says. Grid / Turntable: file i (natural order) is view i in view
// order (elevation-major: every azimuth of the lowest row first, azimuth 0 first); the file count
// must equal the view count. Throws Error naming the folder (count mismatch, no images, bad
// counts) or the image (unreadable, a size other than the first image's).
ImageSet importImages(const std::filesystem::path& dir, const ImportLayout& layout,
                      const std::function<void(int done, int total)>& progress = {});

} // namespace eigenpack
