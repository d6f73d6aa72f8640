// Single image files: OpenEXR (half RGBA) and PNG (8-bit sRGB RGBA). Library eigenpack_core_io.
//
// In memory an ImageRGBA holds linear, premultiplied colour (Image.h). On disk:
//   .exr  half-float R,G,B,A, linear, premultiplied (the OpenEXR convention), ZIP compressed;
//   .png  8-bit sRGB-encoded colour with straight (un-premultiplied) alpha (the PNG convention).
// Every write is atomic (encoded in memory, then writeFileAtomic), so a crash never leaves a
// torn image. Every failure throws eigenpack::Error naming the file and the problem.
#pragma once

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/player/Image.h"

#include <cstdint>
#include <filesystem>
#include <span>

namespace eigenpack {

// Half-float RGBA EXR. Throws on an empty image, or on a NaN / infinite value or a magnitude
// above the half-float maximum (65504), which the file could not hold faithfully.
void writeExr(const std::filesystem::path& path, const ImageRGBA& image,
              Durability durability = Durability::Sync);

// 8-bit sRGB PNG with straight alpha: colour = premultiplied / alpha (clamped to [0, 1]),
// encoded with the sRGB transfer function and rounded to the nearest code. Pixels whose alpha
// rounds to code 0 are stored black. Throws on an empty image or a non-finite value.
void writePng(const std::filesystem::path& path, const ImageRGBA& image,
              Durability durability = Durability::Sync);

// An opaque 8-bit RGB PNG of ready-made bytes (plots, error maps): rgb holds width * height * 3
// bytes, rows top first, R G B order; written as is (no colour conversion).
void writePngRgb8(const std::filesystem::path& path, int width, int height, std::span<const uint8_t> rgb);

// Reads .exr (any channels RgbaInputFile understands; missing alpha reads as 1) or .png
// (gray / gray+alpha / RGB / RGBA, 8 or 16 bits; sRGB decoded to linear, then premultiplied).
// Throws Error naming the file when it is missing, corrupt, of an unknown extension, or when an
// EXR holds NaN / infinite values.
ImageRGBA readImage(const std::filesystem::path& path);

// writeExr or writePng by the (case-insensitive) extension; any other extension throws.
void writeImage(const std::filesystem::path& path, const ImageRGBA& image);

} // namespace eigenpack
