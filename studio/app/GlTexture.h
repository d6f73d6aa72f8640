// An RGBA8 OpenGL texture for showing images in ImGui. Owns the GL name (move-only); needs a
// current GL context for every call, destructor included.
#pragma once

#include "eigenpack/player/Image.h"

#include <cstdint>
#include <vector>

namespace eigenpack::studio {

class GlTexture {
  public:
    GlTexture() = default;
    ~GlTexture();
    GlTexture(const GlTexture&) = delete;
    GlTexture& operator=(const GlTexture&) = delete;

    // Premultiplied linear RGBA composited over `background` (linear grey), sRGB-encoded for
    // display unless `srgb` is false (images whose values are already display codes / 255, such as
    // errorHeatMap's ramp).
    void upload(const ImageRGBA& image, float background = 0.0f, bool srgb = true);
    // Ready-made 8-bit RGB (width * height * 3 bytes, top row first).
    void uploadRgb8(const std::vector<uint8_t>& rgb, int width, int height);
    // Nearest filtering shows single pixels / cells when zoomed in; linear looks better at 1:1.
    void setNearest(bool nearest);

    bool valid() const { return mId != 0; }
    void* imguiId() const { return reinterpret_cast<void*>(uintptr_t(mId)); }
    int width() const { return mWidth; }
    int height() const { return mHeight; }

  private:
    void uploadRgba8(const std::vector<uint8_t>& rgba, int width, int height);

    unsigned mId = 0;
    int mWidth = 0, mHeight = 0;
    bool mNearest = false;
};

// Linear [0, 1] -> 8-bit sRGB code.
uint8_t linearToSrgb8(float v);

} // namespace eigenpack::studio
