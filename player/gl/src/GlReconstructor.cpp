#include "eigenpack/player/gl/GlReconstructor.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <algorithm>
#include <cstring>

namespace eigenpack::gl {

namespace {

GLuint makeTexture(GLenum target) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(target, t);
    // texelFetch ignores filtering, but a texture with mipmap filtering and one level is
    // incomplete (fetches return 0), and integer textures must not be filtered linearly.
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(target, GL_TEXTURE_MAX_LEVEL, 0);
    glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
}

void checkGl(const char* what) {
    const GLenum e = glGetError();
    if (e != GL_NO_ERROR) throw Error(cat("GL reconstructor: ", what, " failed (GL error 0x", int(e), ")"));
}

int log2Exact(int v) {
    int l = 0;
    while ((1 << l) < v)
        ++l;
    return l;
}

} // namespace

GlReconstructor::GlReconstructor(const GpuLayout& g, GlslDialect dialect)
    : mWidth(g.imageWidth), mHeight(g.imageHeight), mGpuBytes(g.gpuBytes()), mRowCount(g.coefficientTexels),
      mCoefExtent(g.coefficients) {
    const bool half = g.format == GpuBasisFormat::Float16;
    const bool nibble = isNibbleFormat(g.format);
    const size_t values = g.basis.texels() * size_t(g.texelChannels);
    const size_t held = half ? g.basisHalf.size() : nibble ? g.basisWords.size() : g.basisSnorm.size();
    if (held != values)
        throw Error("GL reconstructor: the GPU layout holds no basis texels (planGpuLayout, or released)");
    const bool joint = g.texelChannels == 4;
    glGetError(); // start clean: errors below are ours
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);

    mBasis = makeTexture(GL_TEXTURE_2D_ARRAY);
    GLenum internal = half ? (joint ? GL_RGBA16F : GL_R16F) : (joint ? GL_RGBA8_SNORM : GL_R8_SNORM);
    GLenum format = joint ? GL_RGBA : GL_RED, type = half ? GL_HALF_FLOAT : GL_BYTE;
    const void* texels =
        half ? static_cast<const void*>(g.basisHalf.data()) : static_cast<const void*>(g.basisSnorm.data());
    if (nibble) {
        internal = joint ? GL_RGBA16UI : GL_R16UI;
        format = joint ? GL_RGBA_INTEGER : GL_RED_INTEGER;
        type = GL_UNSIGNED_SHORT;
        texels = g.basisWords.data();
    }
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GLint(internal), g.basis.width, g.basis.height, g.basis.layers, 0,
                 format, type, texels);
    checkGl("basis upload");

    mCoefficients = makeTexture(GL_TEXTURE_2D);
    mCoefRgba = g.coefficientChannels == 4;
    glTexImage2D(GL_TEXTURE_2D, 0, mCoefRgba ? GL_RGBA32F : GL_R32F, g.coefficients.width,
                 g.coefficients.height, 0, mCoefRgba ? GL_RGBA : GL_RED, GL_FLOAT, nullptr);
    mBlockTable = makeTexture(GL_TEXTURE_2D);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32UI, g.blockTable.width, g.blockTable.height, 0, GL_RGBA_INTEGER,
                 GL_UNSIGNED_INT, g.blockTexels.data());
    mCellMap = makeTexture(GL_TEXTURE_2D);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32UI, g.cellMap.width, g.cellMap.height, 0, GL_RED_INTEGER,
                 GL_UNSIGNED_INT, g.cellBlocks.data());
    mOutput = makeTexture(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, mWidth, mHeight, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    checkGl("texture allocation");

    glGenFramebuffers(1, &mFramebuffer);
    glBindFramebuffer(GL_FRAMEBUFFER, mFramebuffer);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, mOutput, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw Error("GL reconstructor: the RGBA8 output framebuffer is incomplete");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glGenVertexArrays(1, &mVertexArray); // core profile: drawing needs a bound VAO, even empty

    const bool perChannel = !joint;
    mFragment = GlProgram(dialect, "RECONSTRUCT_VS", "RECONSTRUCT_FS", perChannel, nibble);
    GLint major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    const int version = major * 10 + minor;
    if (dialect == GlslDialect::Es ? version >= 31 : version >= 43)
        mCompute = GlProgram::compute(dialect, "RECONSTRUCT_CS", perChannel, nibble);

    mImageUniform[0] = g.imageWidth;
    mImageUniform[1] = g.imageHeight;
    mImageUniform[2] = g.cellSize;
    mImageUniform[3] = g.blocksPerCell;
    mLayoutUniform[0] = g.basisWidthLog2;
    mLayoutUniform[1] = g.basis.height;
    mLayoutUniform[2] = log2Exact(g.coefficients.width);
    mLayoutUniform[3] = log2Exact(g.blockTable.width);
    checkGl("setup");
}

GlReconstructor::~GlReconstructor() {
    const GLuint textures[] = {mBasis, mCoefficients, mBlockTable, mCellMap, mOutput};
    glDeleteTextures(5, textures);
    if (mFramebuffer) glDeleteFramebuffers(1, &mFramebuffer);
    if (mVertexArray) glDeleteVertexArrays(1, &mVertexArray);
}

void GlReconstructor::uploadCoefficients(std::span<const float> c) {
    const size_t channels = mCoefRgba ? 4 : 1;
    if (c.size() < mRowCount * channels)
        throw Error(cat("GL reconstructor: ", c.size(), " coefficients given, the layout needs ",
                        mRowCount * channels));
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glBindTexture(GL_TEXTURE_2D, mCoefficients);
    // Whole texture rows, then the partial last row (the rest of it is never read).
    const GLenum format = mCoefRgba ? GL_RGBA : GL_RED;
    const int w = mCoefExtent.width;
    const int fullRows = int(mRowCount / uint32_t(w));
    if (fullRows > 0) glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, fullRows, format, GL_FLOAT, c.data());
    const int tail = int(mRowCount % uint32_t(w));
    if (tail > 0)
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, fullRows, tail, 1, format, GL_FLOAT,
                        c.data() + size_t(fullRows) * size_t(w) * channels);
}

void GlReconstructor::bindInputs(const GlProgram& program) const {
    glUseProgram(program.id());
    const GLuint textures[] = {mBasis, mCoefficients, mBlockTable, mCellMap};
    const GLenum targets[] = {GL_TEXTURE_2D_ARRAY, GL_TEXTURE_2D, GL_TEXTURE_2D, GL_TEXTURE_2D};
    const char* names[] = {"uBasis", "uCoefficients", "uBlockTable", "uCellMap"};
    for (int i = 0; i < 4; ++i) {
        glActiveTexture(GLenum(GL_TEXTURE0 + i));
        glBindTexture(targets[i], textures[i]);
        glUniform1i(program.uniform(names[i]), i);
    }
    glActiveTexture(GL_TEXTURE0);
    glUniform4iv(program.uniform("uImage"), 1, mImageUniform);
    glUniform4iv(program.uniform("uLayout"), 1, mLayoutUniform);
}

void GlReconstructor::reconstruct(GlReconstructPath path) {
    if (path == GlReconstructPath::Compute && computeAvailable()) {
        bindInputs(mCompute);
        glBindImageTexture(0, mOutput, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA8);
        glDispatchCompute(GLuint((mWidth + 7) / 8), GLuint((mHeight + 7) / 8), 1);
        // The quad samples the image next; readOutput reads it through the framebuffer.
        glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_FRAMEBUFFER_BARRIER_BIT);
        return;
    }
    bindInputs(mFragment);
    glBindFramebuffer(GL_FRAMEBUFFER, mFramebuffer);
    glViewport(0, 0, mWidth, mHeight);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glBindVertexArray(mVertexArray);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

std::vector<uint8_t> GlReconstructor::readOutput() const {
    std::vector<uint8_t> bottomUp(size_t(mWidth) * size_t(mHeight) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, mFramebuffer);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, mWidth, mHeight, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    std::vector<uint8_t> out(bottomUp.size());
    const size_t row = size_t(mWidth) * 4;
    for (int y = 0; y < mHeight; ++y)
        std::memcpy(out.data() + size_t(y) * row, bottomUp.data() + size_t(mHeight - 1 - y) * row, row);
    return out;
}

} // namespace eigenpack::gl
