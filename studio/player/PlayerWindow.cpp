#include "PlayerWindow.h"

#include "eigenpack/player/Error.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

namespace eigenpack::desktop {

PlayerWindow::PlayerWindow(int width, int height, const char* title, bool visible) {
    if (!glfwInit()) throw Error("eigenpack-player: GLFW cannot start (no display? run under xvfb-run)");
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    mWindow = glfwCreateWindow(width, height, title, nullptr, nullptr);
    if (!mWindow) { // no 4.3: the fragment path needs 3.3 only
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        mWindow = glfwCreateWindow(width, height, title, nullptr, nullptr);
    }
    if (!mWindow) {
        glfwTerminate();
        throw Error("eigenpack-player: no OpenGL 3.3 core context");
    }
    glfwMakeContextCurrent(mWindow);
    glfwSwapInterval(visible ? 1 : 0);
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr; // no imgui.ini beside the user's files
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(mWindow, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
}

PlayerWindow::~PlayerWindow() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(mWindow);
    glfwTerminate();
}

bool PlayerWindow::shouldClose() const {
    return glfwWindowShouldClose(mWindow) != 0;
}

void PlayerWindow::framebufferSize(int& width, int& height) const {
    glfwGetFramebufferSize(mWindow, &width, &height);
}

} // namespace eigenpack::desktop
