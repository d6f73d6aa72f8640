#include "GlTexture.h"

#include <GL/gl.h>
#include <algorithm>
#include <cmath>

namespace eigenpack::studio {

uint8_t linearToSrgb8(float v) {
    v = std::clamp(v, 0.0f, 1.0f);
    const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
    return uint8_t(std::lround(s * 255.0f));
}

GlTexture::~GlTexture() {
    if (mId) glDeleteTextures(1, &mId);
}

void GlTexture::setNearest(bool nearest) {
    mNearest = nearest;
    if (!mId) return;
    glBindTexture(GL_TEXTURE_2D, mId);
    const GLint f = nearest ? GL_NEAREST : GL_LINEAR;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, f);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, f);
}

void GlTexture::uploadRgba8(const std::vector<uint8_t>& rgba, int width, int height) {
    if (!mId) glGenTextures(1, &mId);
    glBindTexture(GL_TEXTURE_2D, mId);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    mWidth = width;
    mHeight = height;
    setNearest(mNearest);
}

void GlTexture::upload(const ImageRGBA& image, float background, bool srgb) {
    std::vector<uint8_t> rgba(image.pixelCount() * 4);
    for (size_t i = 0; i < image.pixelCount(); ++i) {
        const float* p = image.rgba.data() + 4 * i;
        const float rest = background * (1.0f - std::clamp(p[3], 0.0f, 1.0f));
        for (int c = 0; c < 3; ++c) {
            const float v = p[c] + rest;
            rgba[4 * i + size_t(c)] =
                srgb ? linearToSrgb8(v) : uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
        }
        rgba[4 * i + 3] = 255;
    }
    uploadRgba8(rgba, image.width, image.height);
}

void GlTexture::uploadRgb8(const std::vector<uint8_t>& rgb, int width, int height) {
    std::vector<uint8_t> rgba(size_t(width) * size_t(height) * 4);
    for (size_t i = 0; i < size_t(width) * size_t(height); ++i) {
        rgba[4 * i] = rgb[3 * i];
        rgba[4 * i + 1] = rgb[3 * i + 1];
        rgba[4 * i + 2] = rgb[3 * i + 2];
        rgba[4 * i + 3] = 255;
    }
    uploadRgba8(rgba, width, height);
}

} // namespace eigenpack::studio
