#include "PlayerApp.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <GLFW/glfw3.h>
#include <algorithm>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <imgui.h>
#include <stb_image_write.h>

namespace eigenpack::desktop {

namespace {

constexpr float kHalfHeight = 1.0f; // the quad's half height, world units
constexpr float kGroundY = -1.05f;

double nowMs() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// Camera distance at which the quad's height fills 80% of the vertical field of view.
float framingDistance(float fovYDeg) {
    return kHalfHeight / std::tan(fovYDeg * 3.14159265f / 360.0f) / 0.8f;
}

} // namespace

PlayerApp::PlayerApp(const PlayerOptions& options)
    : mOptions(options), mPack(PlayerPack::fromFile(options.pack)),
      mWindow(options.width, options.height, "eigenpack-player",
              options.screenshot.empty() && options.benchFrames == 0 && options.quality.empty()) {
    mFormat = options.format.value_or(mPack.recommendedGpuFormat());
    mLayout = buildGpuLayout(mPack.runtime(), mFormat);
    mGpu = std::make_unique<gl::GlReconstructor>(mLayout);
    // On the GPU now: the CPU keeps the coded scores and the small tables only.
    mLayout.releaseBasisTexels();
    mPack.releaseBasis();
    mBillboard = std::make_unique<gl::GlBillboard>();
    mGround = std::make_unique<gl::GlGround>();
    mFrameTimer = std::make_unique<gl::GlTimer>();
    mReconstructTimer = std::make_unique<gl::GlTimer>();
    if (!options.views.empty())
        mReference = std::make_unique<ReferenceViews>(options.views, mPack.viewCount());
    mScores.assign(mPack.scoresPerView(), 0.0f);
    mCoefficients.assign(mLayout.coefficientFloats(), 0.0f);
    mCamera.azimuthDeg = options.azimuthDeg;
    mCamera.elevationDeg = options.elevationDeg;
    mCamera.distance = options.distance > 0 ? options.distance : framingDistance(mCamera.fovYDeg);
    mHud.blend = options.blend;
    mHud.path = options.path;
    mDrawHud = options.hud;

    const std::string name = options.pack.filename().string();
    mFigures.packName = name;
    mFigures.imageWidth = mLayout.imageWidth;
    mFigures.imageHeight = mLayout.imageHeight;
    mFigures.viewCount = mPack.viewCount();
    mFigures.grid = mPack.grid().has_value();
    mFigures.format = gpuBasisFormatName(mFormat).data();
    mFigures.gpuBytes = mGpu->gpuBytes();
    mFigures.fileBytes = mPack.fileBytes();
    mFigures.computeAvailable = mGpu->computeAvailable();
    mFigures.haveReference = mReference != nullptr;
}

PlayerApp::~PlayerApp() = default;

size_t PlayerApp::cpuBytes() const {
    return mPack.cpuBytes() + mLayout.cpuBytes() + mScores.capacity() * 4 + mCoefficients.capacity() * 4;
}

// A view change: decode the surrounding stored views' scores, blend, and upload one view's worth.
void PlayerApp::updateScores() {
    const float az = wrapAzimuthDeg(mCamera.azimuthDeg), el = mCamera.elevationDeg;
    if (mScoresValid && az == mScoredAzimuth && el == mScoredElevation && mHud.blend == mScoredBlend) return;
    const double t0 = nowMs();
    const SurroundingViews around = mPack.surrounding(az, el, mHud.blend);
    mPack.blendScores(around, mScores);
    mLayout.fillCoefficients(mScores, mCoefficients);
    mGpu->uploadCoefficients(mCoefficients);
    mFigures.decodeMs = nowMs() - t0;
    mFigures.around = around;
    int best = 0; // the heaviest stored view: the error overlay's reference
    for (int i = 1; i < around.count; ++i)
        if (around.weight[size_t(i)] > around.weight[size_t(best)]) best = i;
    mNearestView = around.index[size_t(best)];
    mScoredAzimuth = az;
    mScoredElevation = el;
    mScoredBlend = mHud.blend;
    mScoresValid = true;
}

void PlayerApp::handleInput() {
    const ImGuiIO& io = ImGui::GetIO();
    if (io.WantCaptureMouse) return;
    if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
        mCamera.azimuthDeg -= io.MouseDelta.x * 0.4f;
        mCamera.elevationDeg = std::clamp(mCamera.elevationDeg + io.MouseDelta.y * 0.4f, -89.0f, 89.0f);
    }
    if (io.MouseWheel != 0.0f)
        mCamera.distance = std::clamp(mCamera.distance * std::pow(0.9f, io.MouseWheel), 1.2f, 40.0f);
}

void PlayerApp::renderFrame(bool withHud) {
    int fbw = 0, fbh = 0;
    mWindow.framebufferSize(fbw, fbh);
    const float aspect = float(fbw) / float(std::max(fbh, 1));

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    handleInput();

    mFrameTimer->begin();
    updateScores();
    mReconstructTimer->begin();
    mGpu->reconstruct(mHud.path);
    mReconstructTimer->end();

    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fbw, fbh);
    if (mHud.ground) {
        mGround->draw(mCamera, aspect, kGroundY);
    } else {
        glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
    }
    GLuint reference = 0;
    if (mReference && mHud.errorOverlay) reference = mReference->texture(mNearestView);
    mBillboard->draw(mGpu->outputTexture(), mGpu->width(), mGpu->height(), mCamera, aspect, kHalfHeight,
                     reference, mHud.errorGain);
    mFrameTimer->end();

    const double now = nowMs();
    if (mLastFrameStart > 0) mFigures.cpuFrameMs = now - mLastFrameStart;
    mLastFrameStart = now;
    mFigures.frameMs = std::max(0.0, mFrameTimer->latestMs());
    mFigures.reconstructMs = std::max(0.0, mReconstructTimer->latestMs());
    mFigures.cpuBytes = cpuBytes();
    mFigures.azimuthDeg = wrapAzimuthDeg(mCamera.azimuthDeg);
    mFigures.elevationDeg = mCamera.elevationDeg;
    if (withHud) mHud.draw(mFigures);
    ImGui::Render();
    if (withHud) ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

void PlayerApp::writeScreenshot() const {
    int w = 0, h = 0;
    mWindow.framebufferSize(w, h);
    std::vector<unsigned char> px(size_t(w) * size_t(h) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
    for (size_t i = 3; i < px.size(); i += 4)
        px[i] = 255; // the window is opaque
    stbi_flip_vertically_on_write(1);
    if (!stbi_write_png(mOptions.screenshot.string().c_str(), w, h, 4, px.data(), w * 4))
        throw Error(mOptions.screenshot, "cannot write the screenshot");
}

int PlayerApp::runInteractive() {
    while (!mWindow.shouldClose()) {
        glfwPollEvents();
        renderFrame(mDrawHud);
        glfwSwapBuffers(mWindow.handle());
    }
    return 0;
}

// An orbit of N frames (azimuth through 360 degrees at the given elevation): every frame is a
// view change (decode + blend + upload) and a reconstruction, as while a user orbits.
int PlayerApp::runBench() {
    const int n = mOptions.benchFrames;
    std::vector<double> frameMs, gpuFrameMs, reconstructMs, decodeMs;
    const float startAz = mCamera.azimuthDeg;
    for (int i = -3; i < n; ++i) { // 3 warm-up frames (shader compilation, first uploads)
        const double t0 = nowMs();
        mCamera.azimuthDeg =
            startAz + 360.0f * float(std::max(i, 0)) / float(n) + (i < 0 ? 0.37f * float(i) : 0.0f);
        glfwPollEvents();
        renderFrame(mDrawHud);
        glfwSwapBuffers(mWindow.handle());
        glFinish();
        const double frame = nowMs() - t0;
        const double reconstruct = mReconstructTimer->waitMs();
        const double gpuFrame = mFrameTimer->waitMs();
        if (i < 0) continue;
        frameMs.push_back(frame);
        gpuFrameMs.push_back(gpuFrame);
        reconstructMs.push_back(reconstruct);
        decodeMs.push_back(mFigures.decodeMs);
    }
    const TimingStats f = timingStats(frameMs), g = timingStats(gpuFrameMs), r = timingStats(reconstructMs),
                      d = timingStats(decodeMs);
    int fbw = 0, fbh = 0;
    mWindow.framebufferSize(fbw, fbh);
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const size_t cpu = cpuBytes();
    if (mOptions.json) {
        std::printf("{\n  \"pack\": \"%s\",\n  \"renderer\": \"%s\",\n  \"image\": [%d, %d],\n  "
                    "\"framebuffer\": [%d, %d],\n"
                    "  \"format\": \"%s\",\n  \"path\": \"%s\",\n  \"blend\": \"%s\",\n  \"frames\": %d,\n",
                    mOptions.pack.string().c_str(), renderer ? renderer : "?", mLayout.imageWidth,
                    mLayout.imageHeight, fbw, fbh, mFigures.format,
                    mHud.path == gl::GlReconstructPath::Compute && mGpu->computeAvailable() ? "compute"
                                                                                            : "fragment",
                    mHud.blend == BlendMode::Nearest ? "nearest" : "bilinear", n);
        const auto stats = [](const char* name, const TimingStats& s, bool comma) {
            std::printf("  \"%s\": {\"mean\": %.4f, \"median\": %.4f, \"p95\": %.4f, \"min\": %.4f, \"max\": "
                        "%.4f}%s\n",
                        name, s.mean, s.median, s.p95, s.min, s.max, comma ? "," : "");
        };
        stats("frameMs", f, true);
        stats("gpuFrameMs", g, true);
        stats("reconstructMs", r, true);
        stats("decodeMs", d, true);
        std::printf("  \"fps\": %.2f,\n  \"fileBytes\": %zu,\n  \"gpuBytes\": %zu,\n  \"cpuBytes\": %zu,\n"
                    "  \"memoryToFile\": %.3f,\n  \"bytesPerFrame\": %zu\n}\n",
                    f.mean > 0 ? 1000.0 / f.mean : 0.0, mPack.fileBytes(), mGpu->gpuBytes(), cpu,
                    double(mGpu->gpuBytes() + cpu) / double(mPack.fileBytes()), mLayout.bytesPerFrame());
    } else {
        std::printf(
            "%s: %d frames at %dx%d (image %dx%d, %s): frame %.2f ms mean (%.1f fps), median %.2f, p95 %.2f; "
            "reconstruct %.2f ms GPU; decode %.3f ms; GPU %zu B, CPU %zu B, file %zu B\n",
            mOptions.pack.string().c_str(), n, fbw, fbh, mLayout.imageWidth, mLayout.imageHeight,
            mFigures.format, f.mean, f.mean > 0 ? 1000.0 / f.mean : 0.0, f.median, f.p95, r.mean, d.mean,
            mGpu->gpuBytes(), cpu, mPack.fileBytes());
    }
    return 0;
}

int PlayerApp::run() {
    if (mOptions.benchFrames > 0) return runBench();
    if (!mOptions.quality.empty()) return runQuality();
    if (!mOptions.screenshot.empty()) {
        // A few frames first: ImGui lays its window out over the first frames.
        for (int i = 0; i < 3; ++i) {
            glfwPollEvents();
            renderFrame(mDrawHud);
            if (i < 2) glfwSwapBuffers(mWindow.handle());
        }
        glFinish();
        writeScreenshot();
        return 0;
    }
    return runInteractive();
}

} // namespace eigenpack::desktop
