// The player's window: GLFW, an OpenGL core context (4.3 when the driver has it, for the compute
// path; else 3.3) and Dear ImGui's GLFW + OpenGL3 backends. Owns all three; one per process.
#pragma once

struct GLFWwindow;

namespace eigenpack::desktop {

class PlayerWindow {
  public:
    // visible = false for the headless modes (the framebuffer is still the window's). Throws
    // Error when GLFW or the context cannot start (no display: run under xvfb-run).
    PlayerWindow(int width, int height, const char* title, bool visible);
    PlayerWindow(const PlayerWindow&) = delete;
    PlayerWindow& operator=(const PlayerWindow&) = delete;
    ~PlayerWindow();

    GLFWwindow* handle() const { return mWindow; }
    bool shouldClose() const;
    void framebufferSize(int& width, int& height) const;

  private:
    GLFWwindow* mWindow = nullptr;
};

} // namespace eigenpack::desktop
