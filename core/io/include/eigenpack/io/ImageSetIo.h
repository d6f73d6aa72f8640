// Image-set folders: saving and loading a rendered view set, importing foreign renders, and a
// contact sheet of chosen views. Library eigenpack_core_io. Format details: docs/image-sets.md.
//
// An image-set folder holds one file (or two) per view plus manifest.json:
//   view_0000.exr  view_0000.png  view_0001.exr ...  manifest.json
// manifest.json (written LAST and atomically, so a folder with a manifest is complete):
//   {
//     "format": "eigenpack-imageset",       // must be exactly this
//     "version": 1,                         // readers refuse other versions
//     "width": 256, "height": 256,          // pixels, every image has this size
//     "view_set": { ... },                  // ViewSet::toJson(): settings, grid flag, scattered views
//     "views": [                            // one entry per view, in view order
//       {"index": 0, "azimuth_deg": 0.0, "elevation_deg": -80.0,
//        "exr": "view_0000.exr", "png": "view_0000.png"},   // either key may be absent
//       ...
//     ],
//     "created_by": "Eigenpack Studio eigenpack_core_io"
//   }
// Image file names are plain names inside the folder. The azimuth/elevation entries are for
// people and other tools; the loader takes the views from "view_set".
#pragma once

#include "eigenpack/core/ImageSet.h"

#include <filesystem>
#include <functional>
#include <vector>

namespace eigenpack {

struct ImageSetWriteOptions {
    bool exr = true; // half-float premultiplied, exact enough for PCA (relative error ~1e-3)
    bool png = true; // 8-bit sRGB straight alpha, for viewing; loaded only when there is no EXR
};

// Progress callbacks get (images done, total images). They are called on the calling thread
// only, never concurrently, and a last time with (total, total) on success. A callback may
// throw to cancel: the workers stop after their current image and the exception propagates.

// Writes the images over 2 threads, then the manifest, into a staging folder beside `dir`
// (.<name>.saving-<pid>), then swaps it in atomically: killed at any moment, `dir` holds the
// previous set or the new one, complete (files of the old folder that are not the image set's
// are kept). Creates the parents if needed. Throws Error on an empty or inconsistent set (image count != view
// count, images of different sizes), when both formats are switched off, or on a failed write.
void saveImageSet(const std::filesystem::path& dir, const ImageSet& set,
                  const ImageSetWriteOptions& options = {},
                  const std::function<void(int done, int total)>& progress = {});

// Reads dir/manifest.json and every view's image (EXR when listed and present, else PNG).
// Throws Error naming the file on a missing or malformed manifest, a wrong format or version,
// a missing or corrupt image, or an image whose size is not the manifest's.
ImageSet loadImageSet(const std::filesystem::path& dir,
                      const std::function<void(int done, int total)>& progress = {});

// Imports renders made elsewhere (.png or .exr files in `dir`) described by a JSON layout file:
//   grid:      {"grid": {"azimuth_count": 6, "elevation_count": 3, "hemisphere": false,
//                        "max_elevation_deg": 60, ...other ViewSetSettings keys},
//               "pattern": "img_%04d.png", "first_index": 0}
//              files pattern(first_index + i) for view i in view order (elevation-major); the
//              pattern holds exactly one %d / %Nd / %0Nd ("%%" is a literal %); first_index
//              defaults to 0. Files in `dir` matching the pattern beyond the grid's count are an
//              error (the grid is probably wrong).
//   scattered: {"views": [{"file": "a.png", "azimuth_deg": 10, "elevation_deg": 5}, ...],
//               "settings": {...ViewSetSettings keys, optional}}
//              gives ViewSet(settings, azimuthElevation) in list order.
// Throws Error naming the layout file (bad JSON, bad keys, count mismatch) or the image
// (missing, corrupt, a size different from the first image's).
ImageSet importImageFolder(const std::filesystem::path& dir, const std::filesystem::path& layoutFile);

// A contact sheet of the views `viewIndices` (all views when empty), in that order, row by row
// in min(columns, count) columns. Each thumbnail is thumbWidth x thumbHeight pixels with
// thumbHeight = max(1, round(thumbWidth * height / width)), area-resampled from the
// premultiplied image and composited over kContactSheetTile; tiles are kContactSheetGap
// pixels apart with that gap (and a border of the same width) in kContactSheetBackground.
// Tile k sits at x = gap + (k % cols) * (thumbWidth + gap), y = gap + (k / cols) * (thumbHeight + gap).
// The result is opaque (alpha 1). Throws Error on an empty set, an index out of range,
// columns < 1 or thumbWidth < 1.
inline constexpr int kContactSheetGap = 2;
inline constexpr float kContactSheetBackground = 0.0f; // linear grey of gaps and border
inline constexpr float kContactSheetTile = 0.03f;      // linear grey behind each thumbnail
ImageRGBA contactSheet(const ImageSet& set, const std::vector<int>& viewIndices, int columns, int thumbWidth);

} // namespace eigenpack
