// The GLFW window with its OpenGL 3.3 core context and the Dear ImGui context + backends.
// App holds it as its first member after the options, so it is destroyed last: every texture
// and worker goes while the GL context still exists.
#pragma once

struct GLFWwindow;

namespace eigenpack::studio {

struct GlWindow {
    GlWindow(int width, int height, const char* title); // throws Error when there is no display
    ~GlWindow();
    GlWindow(const GlWindow&) = delete;
    GlWindow& operator=(const GlWindow&) = delete;

    GLFWwindow* window = nullptr;
};

} // namespace eigenpack::studio
