// The GPU reconstruction of a pack: uploads a GpuLayout's textures once, takes one view's
// coefficients per view change (GpuLayout::fillCoefficients from PlayerPack's decoded or
// blended scores), and rebuilds the premultiplied RGBA8 image into its output texture with a
// fragment pass (GL 3.3 / ES 3.0 / WebGL2) or a compute pass (GL 4.3 / ES 3.1).
// Needs a current context on the calling thread for its whole life; owns its GL objects.
#pragma once

#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/gl/GlApi.h"
#include "eigenpack/player/gl/GlProgram.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace eigenpack::gl {

enum class GlReconstructPath : unsigned char { Fragment = 0, Compute = 1 };

class GlReconstructor {
  public:
    // Uploads the layout's textures (the layout's texel data may be released afterwards) and
    // compiles the programs (compute only when the context has GL 4.3 / ES 3.1). Throws Error
    // when the layout has no texel data or the driver refuses a texture or shader.
    GlReconstructor(const GpuLayout& layout, GlslDialect dialect = GlslDialect::DesktopCore);
    GlReconstructor(const GlReconstructor&) = delete;
    GlReconstructor& operator=(const GlReconstructor&) = delete;
    ~GlReconstructor();

    bool computeAvailable() const { return mCompute.id() != 0; }
    // coefficientFloats() coefficients (GpuLayout::fillCoefficients). Throws Error for a wrong size.
    void uploadCoefficients(std::span<const float> coefficients);
    // Rebuilds the output texture. Leaves the viewport, framebuffer and program changed
    // (callers set their own). Compute falls back to Fragment when unavailable.
    void reconstruct(GlReconstructPath path = GlReconstructPath::Fragment);

    // RGBA8, premultiplied, imageWidth x imageHeight; row 0 is the image's bottom row.
    GLuint outputTexture() const { return mOutput; }
    // The output read back, top row first (RGBA8, width * height * 4 bytes).
    std::vector<uint8_t> readOutput() const;
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    // GPU bytes held: GpuLayout::gpuBytes() of the uploaded layout.
    size_t gpuBytes() const { return mGpuBytes; }

  private:
    void bindInputs(const GlProgram& program) const;

    int mWidth = 0, mHeight = 0;
    size_t mGpuBytes = 0;
    uint32_t mRowCount = 0;                // coefficient texels (GpuLayout::coefficientTexels)
    bool mCoefRgba = false;                // Nibble4: RGBA32F coefficients
    GLint mImageUniform[4] = {0, 0, 0, 0}; // image w, h, cell, blocks per cell
    GLint mLayoutUniform[4] = {0, 0, 0, 0};
    GpuTextureExtent mCoefExtent;
    GLuint mBasis = 0, mCoefficients = 0, mBlockTable = 0, mCellMap = 0, mOutput = 0;
    GLuint mFramebuffer = 0, mVertexArray = 0;
    GlProgram mFragment;
    GlProgram mCompute;
};

} // namespace eigenpack::gl
