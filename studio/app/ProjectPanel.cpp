#include "ProjectPanel.h"

#include "App.h"
#include "eigenpack/player/Error.h"

#include <imgui.h>
#include <imgui_stdlib.h>

namespace eigenpack::studio {

void ProjectPanel::draw(App& app) {
    Document& doc = app.doc;
    if (pathInput.empty() && !doc.project.file.empty()) pathInput = doc.project.file.string();

    if (ImGui::CollapsingHeader("Project", ImGuiTreeNodeFlags_DefaultOpen)) {
        std::string name = doc.project.name;
        if (ImGui::InputText("name", &name, ImGuiInputTextFlags_EnterReturnsTrue) &&
            name != doc.project.name) {
            doc.project.name = name;
            doc.markDirty();
        }
        ImGui::TextDisabled("%s%s",
                            doc.project.file.empty() ? "(not saved yet)" : doc.project.file.string().c_str(),
                            doc.dirty ? "  *modified" : "");
        ImGui::InputText("file", &pathInput);
        if (ImGui::Button("New")) app.requestNew();
        ImGui::SameLine();
        if (ImGui::Button("Open")) app.requestOpen(pathInput);
        ImGui::SameLine();
        ImGui::BeginDisabled(doc.project.file.empty());
        if (ImGui::Button("Save")) app.doSave({});
        ImGui::EndDisabled();
        ImGui::SameLine();
        if (ImGui::Button("Save as")) app.doSave(pathInput);
        if (!app.recent.files.empty() && ImGui::TreeNode("Recent files")) {
            for (const auto& f : app.recent.files)
                if (ImGui::Selectable(f.string().c_str())) {
                    pathInput = f.string();
                    app.requestOpen(f);
                    break; // the list may change
                }
            ImGui::TreePop();
        }
    }

    if (ImGui::CollapsingHeader("Volume", ImGuiTreeNodeFlags_DefaultOpen)) {
        if (doc.imageFolder) {
            ImGui::Text("image folder %s", doc.imageFolderPath.string().c_str());
            ImGui::Text("%d views of %d x %d", doc.imageFolder->size(), doc.imageFolder->width(),
                        doc.imageFolder->height());
            ImGui::TextDisabled("analysis and bake use these images");
            if (ImGui::Button("Back to the volume")) {
                doc.imageFolder.reset();
                doc.imageFolderPath.clear();
            }
        }
        const Volume& v = *doc.volume;
        ImGui::Text("%s", doc.project.volume.isPhantom() ? "Shepp-Logan phantom"
                                                         : doc.project.volume.path.string().c_str());
        ImGui::Text("dims %d x %d x %d   spacing %.3g %.3g %.3g", v.dims[0], v.dims[1], v.dims[2],
                    v.spacing[0], v.spacing[1], v.spacing[2]);
        ImGui::Text("type %s   raw range [%.6g, %.6g]", toString(v.sourceType), v.sourceRange[0],
                    v.sourceRange[1]);
        ImGui::Text("window [%.6g, %.6g]   %.1f M voxels", v.window.low, v.window.high,
                    double(v.voxelCount()) / 1e6);
        if (!windowSynced) {
            windowLow = v.window.low;
            windowHigh = v.window.high;
            windowSynced = true;
        }
        ImGui::InputDouble("window low", &windowLow, 0, 0, "%.6g");
        ImGui::InputDouble("window high", &windowHigh, 0, 0, "%.6g");
        if (ImGui::Button("Apply window")) {
            VolumeSource s = doc.project.volume;
            s.window = ValueWindow{windowLow, windowHigh};
            try {
                setVolumeSource(doc, s);
            } catch (const std::exception& e) {
                app.message = e.what();
            }
            windowSynced = false;
        }
        ImGui::SameLine();
        if (ImGui::Button("Full range")) {
            VolumeSource s = doc.project.volume;
            s.window.reset();
            try {
                setVolumeSource(doc, s);
            } catch (const std::exception& e) {
                app.message = e.what();
            }
            windowSynced = false;
        }
        ImGui::InputText("volume file", &volumeInput);
        if (ImGui::Button("Open volume")) {
            app.openVolume(volumeInput);
            windowSynced = false;
        }
        ImGui::SameLine();
        if (ImGui::Button("Phantom")) {
            VolumeSource s;
            s.phantomSize = 96;
            try {
                setVolumeSource(doc, s);
            } catch (const std::exception& e) {
                app.message = e.what();
            }
            windowSynced = false;
        }
        ImGui::InputText("image folder", &imageFolderInput);
        if (app.imageLoader.busy()) {
            const auto [done, total] = app.imageLoader.progress();
            ImGui::ProgressBar(total > 0 ? float(done) / float(total) : 0.0f, ImVec2(-1, 0),
                               "loading images");
        } else if (ImGui::Button("Open image folder")) {
            app.openImageFolder(imageFolderInput);
        }
    }
}

} // namespace eigenpack::studio
