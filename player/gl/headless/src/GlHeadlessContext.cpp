#include "eigenpack/player/gl/GlHeadlessContext.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/gl/GlApi.h"

#include <cstdio>
#include <cstring>

namespace eigenpack::gl {

namespace {

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string hex(unsigned v) {
    char text[16];
    std::snprintf(text, sizeof text, "0x%x", v);
    return text;
}

} // namespace

GlHeadlessContext::GlHeadlessContext(std::string_view platform) {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    const bool any = platform == "auto";
    if ((any || platform == "device") && getPlatformDisplay &&
        hasExtension(client, "EGL_EXT_platform_device"))
        tryDevices(getPlatformDisplay);
    if (!mContext && (any || platform == "surfaceless") && getPlatformDisplay &&
        hasExtension(client, "EGL_MESA_platform_surfaceless"))
        tryDisplay(getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
                   "surfaceless");
    if (!mContext && (any || platform == "default"))
        tryDisplay(eglGetDisplay(EGL_DEFAULT_DISPLAY), "default");
    if (!mContext)
        throw Error("headless GL: no EGL display gave a GL 4.3+ (or 3.3) core context (platform " +
                    std::string(platform) + ", EGL error " + hex(eglGetError()) +
                    "; client extensions: " + (client ? client : "none") + ")");
}

GlHeadlessContext::~GlHeadlessContext() {
    if (mDisplay == EGL_NO_DISPLAY) return;
    eglMakeCurrent(mDisplay, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (mContext) eglDestroyContext(mDisplay, mContext);
    if (mSurface != EGL_NO_SURFACE) eglDestroySurface(mDisplay, mSurface);
    eglTerminate(mDisplay);
}

const char* GlHeadlessContext::vendor() const {
    return eglQueryString(mDisplay, EGL_VENDOR);
}

void GlHeadlessContext::tryDevices(PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto queryDeviceString =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    if (!queryDevices) return;
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (!queryDevices(16, devices, &count)) return;
    // Hardware devices first: Mesa lists a software device (llvmpipe) as well.
    for (int pass = 0; pass < 2 && !mContext; ++pass)
        for (EGLint i = 0; i < count && !mContext; ++i) {
            const char* ext = queryDeviceString ? queryDeviceString(devices[i], EGL_EXTENSIONS) : nullptr;
            if (hasExtension(ext, "EGL_MESA_device_software") != (pass == 1)) continue;
            tryDisplay(getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr),
                       "device " + std::to_string(i) + "/" + std::to_string(count));
        }
}

void GlHeadlessContext::tryDisplay(EGLDisplay display, const std::string& name) {
    if (display == EGL_NO_DISPLAY) return;
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) return;
    if (!eglBindAPI(EGL_OPENGL_API)) {
        eglTerminate(display);
        return;
    }
    const EGLint withPbuffer[] = {EGL_SURFACE_TYPE,
                                  EGL_PBUFFER_BIT,
                                  EGL_RENDERABLE_TYPE,
                                  EGL_OPENGL_BIT,
                                  EGL_RED_SIZE,
                                  8,
                                  EGL_GREEN_SIZE,
                                  8,
                                  EGL_BLUE_SIZE,
                                  8,
                                  EGL_ALPHA_SIZE,
                                  8,
                                  EGL_NONE};
    const EGLint anySurface[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    bool pbufferConfig = true;
    if (!eglChooseConfig(display, withPbuffer, &config, 1, &configs) || configs < 1) {
        pbufferConfig = false;
        if (!eglChooseConfig(display, anySurface, &config, 1, &configs) || configs < 1) {
            eglTerminate(display);
            return;
        }
    }
    for (int version : {46, 45, 44, 43, 33}) {
        const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                     version / 10,
                                     EGL_CONTEXT_MINOR_VERSION,
                                     version % 10,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                     EGL_NONE};
        mContext = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
        if (mContext) break;
    }
    if (!mContext) {
        eglTerminate(display);
        return;
    }
    bool current = false;
    if (hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context"))
        current = eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, mContext);
    if (!current && pbufferConfig) {
        const EGLint size[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
        mSurface = eglCreatePbufferSurface(display, config, size);
        if (mSurface != EGL_NO_SURFACE) current = eglMakeCurrent(display, mSurface, mSurface, mContext);
    }
    if (!current) {
        if (mSurface != EGL_NO_SURFACE) eglDestroySurface(display, mSurface);
        mSurface = EGL_NO_SURFACE;
        eglDestroyContext(display, mContext);
        mContext = nullptr;
        eglTerminate(display);
        return;
    }
    GLint glMajor = 0, glMinor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &glMajor);
    glGetIntegerv(GL_MINOR_VERSION, &glMinor);
    mVersion = glMajor * 10 + glMinor;
    mDisplay = display;
    mPlatform = name;
}

} // namespace eigenpack::gl
