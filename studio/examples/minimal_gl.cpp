// Minimal OpenGL player: open a pack, upload its textures, and each frame decode the scores of
// the camera's direction, reconstruct on the GPU and draw the result as a camera-facing quad over
// a ground grid. The whole engine-side integration is the ten lines marked "(*)".
//
//   eigenpack_gl_example PACK.epk [--frames N] [--check]
// --check: exits non-zero unless the reconstruction of stored view 0 is non-empty (for CI,
// under xvfb-run). Without a display it exits 77 (skipped).
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/gl/GlBillboard.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <GLFW/glfw3.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

struct ExampleOptions {
    std::string pack;
    int frames = 0; // 0: until the window closes
    bool check = false;
};

// The window and its GL 3.3 core context, released in reverse order.
struct Window {
    GLFWwindow* handle = nullptr;
    explicit Window(bool visible) {
        if (!glfwInit()) return;
        glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        handle = glfwCreateWindow(800, 600, "eigenpack example", nullptr, nullptr);
        if (handle) glfwMakeContextCurrent(handle);
    }
    ~Window() {
        if (handle) glfwDestroyWindow(handle);
        glfwTerminate();
    }
};

int play(const ExampleOptions& o) {
    Window window(!o.check);
    if (!window.handle) {
        std::fprintf(stderr, "eigenpack_gl_example: no OpenGL 3.3 context (run under xvfb-run): skipped\n");
        return 77;
    }
    using namespace eigenpack;
    const PlayerPack pack = PlayerPack::fromFile(o.pack);                       // (*) parse
    GpuLayout layout = buildGpuLayout(pack.runtime(), GpuBasisFormat::Float16); // (*) plan
    gl::GlReconstructor gpu(layout);                                            // (*) upload
    layout.releaseBasisTexels();                                                // (*)
    gl::GlBillboard quad;
    gl::GlGround ground;
    std::vector<float> scores(pack.scoresPerView()), coefficients(layout.coefficientFloats());

    gl::OrbitCamera camera;
    camera.distance = 4.7f;
    for (int frame = 0; !glfwWindowShouldClose(window.handle) && (o.frames == 0 || frame < o.frames);
         ++frame) {
        glfwPollEvents();
        camera.azimuthDeg = o.check && frame == 0 ? pack.viewAzEl()[0][0] : float(frame) * 0.5f;
        camera.elevationDeg = o.check && frame == 0 ? pack.viewAzEl()[0][1] : 15.0f;
        // A direction change: blend the surrounding stored views' scores, upload one view's worth.
        pack.blendScores(pack.surrounding(camera.azimuthDeg, camera.elevationDeg, BlendMode::Bilinear),
                         scores);                      // (*)
        layout.fillCoefficients(scores, coefficients); // (*)
        gpu.uploadCoefficients(coefficients);          // (*)
        gpu.reconstruct();                             // (*)

        if (o.check && frame == 0) {
            const std::vector<uint8_t> rgba = gpu.readOutput();
            size_t covered = 0;
            for (size_t i = 3; i < rgba.size(); i += 4)
                covered += rgba[i] > 0 ? 1 : 0;
            std::printf("view 0: %zu of %zu pixels covered, GPU %zu bytes\n", covered, rgba.size() / 4,
                        gpu.gpuBytes());
            if (covered == 0) {
                std::fprintf(stderr, "eigenpack_gl_example: %s: view 0 reconstructs empty\n", o.pack.c_str());
                return 1;
            }
        }
        int w = 0, h = 0;
        glfwGetFramebufferSize(window.handle, &w, &h);
        const float aspect = float(w) / float(h > 0 ? h : 1);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, w, h);
        ground.draw(camera, aspect, -1.05f);
        quad.draw(gpu.outputTexture(), gpu.width(), gpu.height(), camera, aspect, 1.0f); // (*) composite
        glfwSwapBuffers(window.handle);
    }
    return glGetError() == GL_NO_ERROR ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    ExampleOptions o;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            o.frames = std::atoi(argv[++i]);
        else if (std::strcmp(argv[i], "--check") == 0)
            o.check = true;
        else
            o.pack = argv[i];
    }
    if (o.pack.empty()) {
        std::fprintf(stderr, "usage: eigenpack_gl_example PACK.epk [--frames N] [--check]\n");
        return 2;
    }
    try {
        return play(o);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "eigenpack_gl_example: %s\n", e.what());
        return 1;
    }
}
