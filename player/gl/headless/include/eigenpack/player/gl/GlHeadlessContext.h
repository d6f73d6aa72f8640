// A headless OpenGL context (EGL, no window, no X): what the GL tests and benchmarks run on --
// NVIDIA's EGL device platform on the GPU machine, Mesa's surfaceless platform (llvmpipe) here.
// The context is current on the constructing thread for the object's life.
#pragma once

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <string>
#include <string_view>

namespace eigenpack::gl {

// A current GL 4.3+ (else 3.3) core context. platform: "auto", "device", "surfaceless" or
// "default". Throws Error when no display gives one.
class GlHeadlessContext {
  public:
    explicit GlHeadlessContext(std::string_view platform = "auto");
    GlHeadlessContext(const GlHeadlessContext&) = delete;
    GlHeadlessContext& operator=(const GlHeadlessContext&) = delete;
    ~GlHeadlessContext();

    const std::string& platform() const { return mPlatform; }
    const char* vendor() const;
    int version() const { return mVersion; } // e.g. 45 for GL 4.5
    bool surfaceless() const { return mSurface == EGL_NO_SURFACE; }

  private:
    void tryDevices(PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay);
    void tryDisplay(EGLDisplay display, const std::string& name);

    EGLDisplay mDisplay = EGL_NO_DISPLAY;
    EGLContext mContext = nullptr;
    EGLSurface mSurface = EGL_NO_SURFACE;
    std::string mPlatform;
    int mVersion = 0;
};

} // namespace eigenpack::gl
