# eigenpack-player: the desktop player (GLFW + OpenGL 3.3 core, Dear ImGui HUD). Plays a .epk
# through eigenpack_player_gl; headless modes (--screenshot, --bench) run under Xvfb.
add_executable(eigenpack-player main.cpp PlayerOptions.cpp PlayerWindow.cpp PlayerApp.cpp PlayerQuality.cpp PlayerHud.cpp ReferenceViews.cpp
                                FrameStats.cpp)
target_compile_definitions(eigenpack-player PRIVATE GLFW_INCLUDE_NONE)
target_link_libraries(eigenpack-player PRIVATE eigenpack_player_gl PkgConfig::IMGUI PkgConfig::STB glfw OpenGL::GL
                                               Threads::Threads)
eigenpack_warnings(eigenpack-player)
