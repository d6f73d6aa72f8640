#include "ProjectPanel.h"

#include "App.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <imgui.h>
#include <imgui_stdlib.h>

namespace eigenpack::studio {

namespace {
constexpr const char* kVolumeFormats =
    ".json (raw), .nrrd/.nhdr, .mhd/.mha, .vdb, .nii/.nii.gz, .vti, DICOM folder or .dcm";
} // namespace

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
        if (!doc.project.volume.isPhantom()) {
            int up = int(doc.project.volume.up);
            const char* axes[] = {"+y", "-y", "+z", "-z", "+x", "-x"}; // UpAxis order
            if (ImGui::Combo("up axis", &up, axes, 6) && up != int(doc.project.volume.up)) {
                VolumeSource s = doc.project.volume;
                s.up = UpAxis(up);
                try {
                    setVolumeSource(doc, s);
                } catch (const std::exception& e) {
                    app.message = e.what();
                }
            }
            if (!doc.project.volume.grid.empty())
                ImGui::Text("grid / array %s", doc.project.volume.grid.c_str());
        }
        ImGui::InputText("volume file", &volumeInput);
        ImGui::InputText("grid / array", &gridInput);
        ImGui::PushTextWrapPos(0.0f);
        ImGui::TextDisabled("%s", kVolumeFormats);
        ImGui::PopTextWrapPos();
        if (ImGui::Button("Open volume")) {
            app.openVolume(volumeInput, gridInput);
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
        if (!layoutDir.empty()) drawLayoutQuestion(app);
    }
}

void ProjectPanel::drawLayoutQuestion(App& app) {
    ImGui::Separator();
    ImGui::TextWrapped(
        "%s has no manifest.json. How were its images taken? (name order: shot 2 before shot 10)",
        layoutDir.string().c_str());
    int kind = int(layout.kind);
    ImGui::RadioButton("turntable", &kind, int(ImportLayout::Kind::Turntable));
    ImGui::SameLine();
    ImGui::RadioButton("grid", &kind, int(ImportLayout::Kind::Grid));
    ImGui::SameLine();
    ImGui::RadioButton("layout file", &kind, int(ImportLayout::Kind::LayoutFile));
    layout.kind = ImportLayout::Kind(kind);
    if (layout.kind == ImportLayout::Kind::LayoutFile) {
        ImGui::InputText("layout JSON", &layoutFileInput);
        layout.layoutFile = layoutFileInput;
    } else {
        ImGui::InputInt("views around", &layout.azimuthCount);
        if (layout.kind == ImportLayout::Kind::Grid) {
            ImGui::InputInt("elevation rows", &layout.elevationCount);
            ImGui::Checkbox("hemisphere", &layout.hemisphere);
            ImGui::InputFloat("max elevation", &layout.maxElevationDeg, 0, 0, "%.1f deg");
        }
        ImGui::InputFloat("field of view", &layout.fovYDeg, 0, 0, "%.1f deg");
        ImGui::Checkbox("turning the other way", &layout.reverse);
        layout.azimuthCount = std::max(layout.azimuthCount, 1);
        layout.elevationCount = std::max(layout.elevationCount, 1);
    }
    if (ImGui::Button("Import")) app.openImageFolder(layoutDir, layout);
    ImGui::SameLine();
    if (ImGui::Button("Cancel import")) layoutDir.clear();
}

} // namespace eigenpack::studio
