#include "PlayerHud.h"

#include <imgui.h>

namespace eigenpack::desktop {

namespace {

double mib(size_t bytes) {
    return double(bytes) / (1024.0 * 1024.0);
}

} // namespace

bool PlayerHud::draw(const HudFigures& f) {
    bool changed = false;
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.75f);
    ImGui::Begin("eigenpack-player", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
    ImGui::Text("%s  %dx%d  %d views%s  %s", f.packName.c_str(), f.imageWidth, f.imageHeight, f.viewCount,
                f.grid ? " (grid)" : "", f.format);
    ImGui::Separator();
    ImGui::Text("frame        %6.2f ms GPU  %6.2f ms wall (%.0f fps)", f.frameMs, f.cpuFrameMs,
                f.cpuFrameMs > 0 ? 1000.0 / f.cpuFrameMs : 0.0);
    ImGui::Text("reconstruct  %6.2f ms GPU", f.reconstructMs);
    ImGui::Text("decode+blend %6.3f ms CPU (last view change)", f.decodeMs);
    ImGui::Text("memory  GPU %.2f MiB  CPU %.2f MiB  file %.2f MiB  (%.2fx file)", mib(f.gpuBytes),
                mib(f.cpuBytes), mib(f.fileBytes),
                f.fileBytes ? double(f.gpuBytes + f.cpuBytes) / double(f.fileBytes) : 0.0);
    ImGui::Separator();
    ImGui::Text("azimuth %.1f  elevation %.1f", f.azimuthDeg, f.elevationDeg);
    for (int i = 0; i < f.around.count; ++i)
        ImGui::Text("  view %4d  weight %.3f", f.around.index[size_t(i)], f.around.weight[size_t(i)]);
    int blendIndex = blend == BlendMode::Nearest ? 0 : 1;
    if (ImGui::Combo("blend", &blendIndex, "nearest\0bilinear / scattered\0")) {
        blend = blendIndex == 0 ? BlendMode::Nearest : BlendMode::Bilinear;
        changed = true;
    }
    if (f.computeAvailable) {
        int pathIndex = path == gl::GlReconstructPath::Fragment ? 0 : 1;
        if (ImGui::Combo("pass", &pathIndex, "fragment\0compute\0")) {
            path = pathIndex == 0 ? gl::GlReconstructPath::Fragment : gl::GlReconstructPath::Compute;
            changed = true;
        }
    }
    changed |= ImGui::Checkbox("ground", &ground);
    if (f.haveReference) {
        changed |= ImGui::Checkbox("error vs nearest stored render", &errorOverlay);
        if (errorOverlay) changed |= ImGui::SliderFloat("gain", &errorGain, 1.0f, 32.0f);
    }
    ImGui::TextDisabled("drag: orbit   wheel: zoom");
    ImGui::End();
    return changed;
}

} // namespace eigenpack::desktop
