#include "ReferenceViews.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <cmath>
#include <cstdio>
#include <stb_image.h>

namespace eigenpack::desktop {

namespace {

float srgbToLinear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

} // namespace

ReferenceViews::ReferenceViews(const std::filesystem::path& dir, int viewCount) {
    for (int v = 0; v < viewCount; ++v) {
        char name[32];
        std::snprintf(name, sizeof(name), "view_%04d.png", v);
        const std::filesystem::path p = dir / name;
        if (!std::filesystem::exists(p))
            throw Error(p, cat("missing: --views needs one PNG per stored view (", viewCount, ")"));
        mFiles.push_back(p);
    }
}

ReferenceViews::~ReferenceViews() {
    if (mTexture) glDeleteTextures(1, &mTexture);
}

GLuint ReferenceViews::texture(int view) {
    if (view == mLoaded || view < 0 || view >= int(mFiles.size())) return mTexture;
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load(mFiles[size_t(view)].string().c_str(), &w, &h, &n, 4);
    if (!px) throw Error(mFiles[size_t(view)], "cannot read the PNG");
    // PNG is sRGB, straight alpha (docs/image-sets.md); the reconstruction is linear, premultiplied.
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
        const float a = float(px[i * 4 + 3]) / 255.0f;
        for (int c = 0; c < 3; ++c)
            px[i * 4 + size_t(c)] =
                (unsigned char)std::lround(srgbToLinear(float(px[i * 4 + size_t(c)]) / 255.0f) * a * 255.0f);
    }
    if (!mTexture) glGenTextures(1, &mTexture);
    glBindTexture(GL_TEXTURE_2D, mTexture);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    // Rows bottom-up, as the reconstruction's output texture.
    std::vector<unsigned char> flipped(size_t(w) * size_t(h) * 4);
    for (int y = 0; y < h; ++y)
        std::copy(px + size_t(h - 1 - y) * size_t(w) * 4, px + size_t(h - y) * size_t(w) * 4,
                  flipped.data() + size_t(y) * size_t(w) * 4);
    stbi_image_free(px);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, flipped.data());
    mLoaded = view;
    return mTexture;
}

} // namespace eigenpack::desktop
