#include "ViewSetPanel.h"

#include "App.h"

#include <algorithm>
#include <imgui.h>

namespace eigenpack::studio {

void ViewSetPanel::draw(App& app) {
    Project& p = app.doc.project;
    bool changed = false;
    if (ImGui::CollapsingHeader("View set and cell grid", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::PushItemWidth(150);
        int layout = int(p.viewSet.layout);
        if (ImGui::Combo("layout", &layout, "azimuth x elevation\0octahedral (sphere)\0hemi-octahedral\0")) {
            p.viewSet.layout = ViewLayout(layout);
            changed = true;
        }
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip(
                "Octahedral: an N x N grid over the octahedral map of the sphere, as game impostor\n"
                "bakers lay it out (Amplify Impostors, ImpostorBaker, SideFX Labs); a direction\n"
                "blends the three views of its grid triangle. Hemi-octahedral: the upper half.");
        if (p.viewSet.layout == ViewLayout::AzimuthElevation) {
            changed |= ImGui::InputInt("azimuths", &p.viewSet.azimuthCount);
            changed |= ImGui::InputInt("elevations", &p.viewSet.elevationCount);
            changed |= ImGui::Checkbox("hemisphere", &p.viewSet.hemisphere);
            ImGui::SameLine();
            changed |= ImGui::SliderFloat("max elev", &p.viewSet.maxElevationDeg, 0, 90, "%.0f deg");
        } else {
            changed |= ImGui::InputInt("grid N (N x N views)", &p.viewSet.octahedralSize);
        }
        p.viewSet.azimuthCount = std::clamp(p.viewSet.azimuthCount, 1, 3600);
        p.viewSet.elevationCount = std::clamp(p.viewSet.elevationCount, 1, 181);
        p.viewSet.octahedralSize =
            std::clamp(p.viewSet.octahedralSize, minOctahedralSide(p.viewSet.layout), 300);
        int size[2] = {p.imageWidth, p.imageHeight};
        if (ImGui::InputInt2("image w x h", size)) {
            p.imageWidth = std::clamp(size[0], 8, 4096);
            p.imageHeight = std::clamp(size[1], 8, 4096);
            changed = true;
        }
        if (ImGui::InputInt("cell size", &p.bake.cellSize)) {
            p.bake.cellSize = std::clamp(p.bake.cellSize, 1, std::min(p.imageWidth, p.imageHeight));
            changed = true;
        }
        ImGui::Text("grid %d x %d cells, %d views (%s)",
                    (p.imageWidth + p.bake.cellSize - 1) / p.bake.cellSize,
                    (p.imageHeight + p.bake.cellSize - 1) / p.bake.cellSize, int(viewSetViewCount(p.viewSet)),
                    describeViewSet(p.viewSet).c_str());

        int channel = int(p.bake.channelMode);
        if (ImGui::Combo("channels", &channel, "joint RGBA\0per channel\0")) {
            p.bake.channelMode = ChannelMode(channel);
            changed = true;
        }
        int alpha = int(alphaMode(p.bake));
        const bool joint = p.bake.channelMode == ChannelMode::JointRgba;
        if (ImGui::Combo("alpha", &alpha,
                         joint ? "keep (in the PCA)\0drop (RGB only)\0separate (fitted)\0"
                               : "keep (in the PCA)\0drop (RGB only)\0")) {
            setAlphaMode(p.bake, AlphaMode(alpha));
            changed = true;
        }
        if (!joint && p.bake.separateAlpha) { // separate needs joint RGBA blocks
            setAlphaMode(p.bake, AlphaMode::Keep);
            changed = true;
        }
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip(
                "keep: alpha is a fourth value of every component (costs RGB quality at equal bytes).\n"
                "drop: the pack stores no alpha (it reconstructs as 0): opaque presentation over black.\n"
                "separate: the RGB-only components, each with alpha fitted on its scores: alpha costs no\n"
                "score bytes (within 1 dB of RGB-only at equal bytes); alpha is as exact as RGB explains "
                "it.\n"
                "Transparent cells cost nothing in every mode.");
        int storage = int(p.bake.storage);
        if (ImGui::Combo("storage", &storage, "fp32\0fp16\0")) {
            p.bake.storage = StorageType(storage);
            changed = true;
        }
        BudgetSettings& b = p.bake.budget;
        RdBudgetSettings& rd = p.rdBudget;
        // fixed k / explained variance (bake.budget), or the global rate-distortion budget.
        int mode = rd.mode == RdBudgetMode::Bytes ? 2 : rd.mode == RdBudgetMode::TargetPsnr ? 3 : int(b.mode);
        if (ImGui::Combo("budget", &mode, "fixed k\0explained variance\0byte budget\0target PSNR\0")) {
            if (mode < 2) {
                b.mode = BudgetMode(mode);
                rd.mode = RdBudgetMode::Off;
            } else {
                rd.mode = mode == 2 ? RdBudgetMode::Bytes : RdBudgetMode::TargetPsnr;
            }
            changed = true;
        }
        if (rd.mode == RdBudgetMode::Bytes) {
            float mb = float(rd.bytes / 1e6);
            if (ImGui::SliderFloat("pack MB", &mb, 0.05f, 200.0f, "%.3f MB", ImGuiSliderFlags_Logarithmic)) {
                rd.bytes = std::clamp(double(mb), 0.001, 1e5) * 1e6;
                changed = true;
            }
        } else if (rd.mode == RdBudgetMode::TargetPsnr) {
            float db = float(rd.targetPsnr);
            if (ImGui::SliderFloat("target PSNR", &db, 15.0f, 80.0f, "%.1f dB (RGB)")) {
                rd.targetPsnr = double(db);
                changed = true;
            }
        }
        if (rd.active()) {
            int stepMode = rd.scoreStep < 0 ? 0 : rd.scoreStep == 0 ? 1 : 2;
            if (ImGui::Combo("score step", &stepMode, "searched\0float32\0fixed step\0")) {
                rd.scoreStep = stepMode == 0 ? -1.0 : stepMode == 1 ? 0.0 : 0.05;
                changed = true;
            }
            if (stepMode == 2) {
                float step = float(rd.scoreStep);
                if (ImGui::SliderFloat("step", &step, 0.0005f, 2.0f, "%.4f", ImGuiSliderFlags_Logarithmic)) {
                    rd.scoreStep = std::clamp(double(step), 1e-4, 10.0);
                    changed = true;
                }
            }
            if (ImGui::SliderInt("baked k", &rd.maxK, 1, 128)) {
                rd.maxK = std::clamp(rd.maxK, 1, 128);
                changed = true;
            }
            int coding = rd.transformBasis ? 1 : 0;
            if (ImGui::Combo("basis coding", &coding, "pixel levels\0transform (DCT)\0")) {
                rd.transformBasis = coding == 1;
                changed = true;
            }
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip(
                    "pixel levels: the least GPU memory in the players (games).\n"
                    "transform: each cell's eigen-images DCT-coded: the smallest file at the same\n"
                    "quality (downloads, web), about twice the players' GPU memory.");
        } else if (b.mode == BudgetMode::FixedK) {
            if (ImGui::SliderInt("k", &b.fixedK, 1, 64)) changed = true;
        } else {
            float ev = float(b.explainedVariance);
            if (ImGui::SliderFloat("explained var", &ev, 0.5f, 1.0f, "%.4f", ImGuiSliderFlags_Logarithmic)) {
                b.explainedVariance = std::clamp(double(ev), 1e-4, 1.0);
                changed = true;
            }
            if (ImGui::SliderInt("max k", &b.maxK, 1, 128)) changed = true;
        }
        int seams = int(p.seams.mode);
        if (ImGui::Combo("seam smoothing", &seams, "off\0band\0whole\0")) {
            p.seams.mode = SeamMode(seams);
            changed = true;
        }
        if (p.seams.mode != SeamMode::Off) {
            int kernel = p.seams.kernel == 5 ? 1 : 0;
            if (ImGui::Combo("median", &kernel, "3 x 3\0005 x 5\0")) {
                p.seams.kernel = kernel == 1 ? 5 : 3;
                changed = true;
            }
            if (p.seams.mode == SeamMode::Band && ImGui::SliderInt("band px", &p.seams.band, 1, 8))
                changed = true;
        }
        if (ImGui::SliderInt("analyse every Nth azimuth", &app.azimuthStride, 1, 10))
            app.azimuthStride = std::max(1, app.azimuthStride);
        ImGui::PopItemWidth();
    }
    if (changed) app.doc.markDirty();
}

} // namespace eigenpack::studio
