// GL conformance: the fragment and compute reconstructions equal the CPU float reference
// (reconstructFromScores on the pack model, with PlayerPack's decoded / blended scores) within
// 2/255 per RGBA8 channel for fp16 textures, for a stored view and a blended direction, on small
// packs written here. Runs under Xvfb (a hidden GLFW window); skips without a display.
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/Quantize.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <memory>

namespace eigenpack {
namespace {

class GlContext {
  public:
    GlContext() {
        if (!glfwInit()) return;
        glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        for (int minor : {3, -1}) { // 4.3 for the compute path, else 3.3
            glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, minor < 0 ? 3 : 4);
            glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, minor < 0 ? 3 : minor);
            mWindow = glfwCreateWindow(64, 64, "player_gl_tests", nullptr, nullptr);
            if (mWindow) break;
        }
        if (mWindow) glfwMakeContextCurrent(mWindow);
    }
    ~GlContext() {
        if (mWindow) glfwDestroyWindow(mWindow);
        glfwTerminate();
    }
    bool ok() const { return mWindow != nullptr; }

  private:
    GLFWwindow* mWindow = nullptr;
};

GlContext& context() {
    static GlContext c; // one context for the process: GLFW allows one init at a time
    return c;
}

// 4 azimuths x 3 elevations: a grid, so a direction between views blends four of them.
PackModel gridPack(ChannelMode mode, int k) {
    PackModel m = syntheticPackModel(45, 37, 8, k, mode, 12, 11);
    m.viewAzEl.clear();
    for (int e = 0; e < 3; ++e)
        for (int a = 0; a < 4; ++a)
            m.viewAzEl.push_back({float(a) * 90.0f, -30.0f + 30.0f * float(e)});
    return m;
}

uint8_t toByte(float v) {
    return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

// Largest |GL - reference| over all pixels and channels, in 1/255 units.
int worstDifference(const PackModel& model, const PlayerPack& pack, gl::GlReconstructor& gpu,
                    const GpuLayout& layout, float azimuth, float elevation, gl::GlReconstructPath path) {
    std::vector<float> scores(pack.scoresPerView());
    pack.blendScores(pack.surrounding(azimuth, elevation, BlendMode::Bilinear), scores);
    gpu.uploadCoefficients(layout.coefficientsFor(scores));
    gpu.reconstruct(path);
    const std::vector<uint8_t> got = gpu.readOutput();
    ImageRGBA ref;
    reconstructFromScores(model, scores, ref);
    // A blank output would match a blank reference: the test pack must show something.
    EXPECT_GT(*std::max_element(got.begin(), got.end()), 64);
    int worst = 0;
    for (size_t i = 0; i < ref.rgba.size(); ++i)
        worst = std::max(worst, std::abs(int(got[i]) - int(toByte(ref.rgba[i]))));
    return worst;
}

void expectConformance(PackModel model, GpuBasisFormat format, int tolerance) {
    if (!context().ok()) GTEST_SKIP() << "no OpenGL 3.3 context (run under xvfb-run)";
    const PlayerPack pack = PlayerPack::fromBytes(serializePack(model), "test pack");
    // The reference is the model as the file gives it back (quantised bases included).
    GpuLayout layout = buildGpuLayout(pack.runtime(), format);
    gl::GlReconstructor gpu(layout);
    layout.releaseBasisTexels();
    if (!gpu.computeAvailable()) std::printf("note: no GL 4.3 context, the compute path is not tested\n");
    for (gl::GlReconstructPath path : {gl::GlReconstructPath::Fragment, gl::GlReconstructPath::Compute}) {
        if (path == gl::GlReconstructPath::Compute && !gpu.computeAvailable()) continue;
        SCOPED_TRACE(path == gl::GlReconstructPath::Fragment ? "fragment" : "compute");
        EXPECT_LE(worstDifference(model, pack, gpu, layout, 90.0f, 0.0f, path), tolerance) << "stored view";
        EXPECT_LE(worstDifference(model, pack, gpu, layout, 127.0f, -11.0f, path), tolerance)
            << "blended direction";
    }
    EXPECT_EQ(gpu.gpuBytes(), layout.gpuBytes());
}

TEST(GlReconstructor, JointFp16MatchesReference) {
    expectConformance(gridPack(ChannelMode::JointRgba, 6), GpuBasisFormat::Float16, 2);
}

TEST(GlReconstructor, PerChannelFp16MatchesReference) {
    expectConformance(gridPack(ChannelMode::PerChannel, 4), GpuBasisFormat::Float16, 2);
}

// int8 basis rows (levels <= 127): SNORM8 keeps them; the means lose up to max|mean| / 254.
TEST(GlReconstructor, JointSnorm8OnInt8RowsIsClose) {
    PackModel m = gridPack(ChannelMode::JointRgba, 6);
    quantizeBasis(m, 0.0f, 127);
    expectConformance(std::move(m), GpuBasisFormat::Snorm8, 3);
}

} // namespace
} // namespace eigenpack
