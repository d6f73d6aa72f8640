#include "ComparePanel.h"

#include "App.h"
#include "RdBudget.h"
#include "eigenpack/core/Budget.h"
#include "eigenpack/core/Smoothing.h"
#include "eigenpack/player/Reconstructor.h"

#include <algorithm>
#include <cmath>
#include <imgui.h>

namespace eigenpack::studio {

void ComparePanel::update(App& app) {
    const auto r = app.analysis.result();
    if (!r || r->images->size() == 0) return;
    const int view = std::clamp(app.selectedView, 0, r->images->size() - 1);
    if (r == shownResult && view == shownView && smoothing == shownSmoothing) return;
    const ImageRGBA& gt = r->images->images[size_t(view)];
    ImageRGBA rec = reconstructView(*r->model, view);
    if (smoothing) {
        SeamSmoothing s = app.doc.project.seams;
        if (s.mode == SeamMode::Off) s.mode = SeamMode::Band;
        smoothSeams(rec, r->model->cellSize, s);
    }
    metrics = measureView(gt, rec);
    truth.upload(gt, 0.02f);
    reconstruction.upload(rec, 0.02f);
    error.upload(errorHeatMap(gt, rec), 0.0f, false);
    int w = 0, h = 0;
    const std::vector<uint8_t> k = kMapRgb(*r->model, w, h);
    kMap.uploadRgb8(k, w, h);
    for (GlTexture* t : {&truth, &reconstruction, &error, &kMap})
        t->setNearest(true);
    shownResult = r;
    shownView = view;
    shownSmoothing = smoothing;
    mHaveTextures = true;
}

void ComparePanel::draw(App& app) {
    EstimatePanel::drawStatus(app);
    const auto r = app.analysis.result();
    if (!r || !mHaveTextures) {
        ImGui::TextDisabled("waiting for the first estimate");
        return;
    }
    ImGui::PushItemWidth(160);
    ImGui::SliderInt("view", &app.selectedView, 0, r->images->size() - 1);
    ImGui::SameLine();
    ImGui::SliderFloat("zoom", &zoom, 1, 16, "%.1fx", ImGuiSliderFlags_Logarithmic);
    ImGui::SameLine();
    ImGui::Checkbox("seam smoothing", &smoothing);
    ImGui::PopItemWidth();
    const View& v = r->images->viewSet[shownView];
    ImGui::Text("view %d (az %.1f, el %.1f): PSNR %.2f dB  SSIM %.4f  MSE %.3g   k mean %.2f", shownView,
                v.azimuthDeg, v.elevationDeg, metrics.psnr, metrics.ssim, metrics.mse, r->estimate.k.meanK);

    const float gap = 8;
    // Each bordered image is 2 px wider than its side; keep all four inside the window.
    // The quality chart goes under the pictures: they get at most 45 % of the height.
    const float side = std::min((ImGui::GetContentRegionAvail().x - 3 * gap - 12) / 4,
                                ImGui::GetContentRegionAvail().y * 0.45f - 40);
    const float half = 0.5f / zoom;
    centreX = std::clamp(centreX, half, 1 - half);
    centreY = std::clamp(centreY, half, 1 - half);
    const ImVec2 uv0(centreX - half, centreY - half), uv1(centreX + half, centreY + half);
    const char* titles[] = {"ground truth", "reconstruction", "error |rgb| (99th pct = yellow)",
                            "k per cell"};
    GlTexture* textures[] = {&truth, &reconstruction, &error, &kMap};
    for (int i = 0; i < 4; ++i) {
        if (i > 0) ImGui::SameLine(0, gap);
        ImGui::BeginGroup();
        ImGui::TextUnformatted(titles[i]);
        ImGui::Image(textures[i]->imguiId(), ImVec2(side, side), uv0, uv1, ImVec4(1, 1, 1, 1),
                     ImVec4(0.45f, 0.45f, 0.5f, 1));
        if (ImGui::IsItemHovered()) {
            const ImGuiIO& io = ImGui::GetIO();
            if (io.MouseWheel != 0) zoom = std::clamp(zoom * std::pow(1.25f, io.MouseWheel), 1.0f, 16.0f);
            if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
                centreX -= io.MouseDelta.x / side / zoom;
                centreY -= io.MouseDelta.y / side / zoom;
            }
        }
        ImGui::EndGroup();
    }
    ImGui::TextDisabled(
        "wheel: zoom   drag: pan (all four together, nearest filtering)   k map: violet k=1 .. yellow k=%d, "
        "near-black empty, grey constant",
        r->estimate.k.maxK);
    if (r->rd) {
        char buf[32];
        ImGui::Text(
            "rate-distortion budget %s: %s, k mean %.2f (max %d), step %.4g, %s basis, predicted %.2f dB "
            "(RGB)",
            rdTargetText(app.doc.project.rdBudget).c_str(),
            formatBytes(double(r->estimate.packBytes), buf, sizeof buf), r->estimate.k.meanK,
            r->estimate.k.maxK, r->rdScoreStep,
            r->rdQuantizedBasis ? "coded"
                                : (app.doc.project.bake.storage == StorageType::Float16 ? "fp16" : "fp32"),
            r->rdPredicted.psnr);
        const RdBudgetSettings& rd = app.doc.project.rdBudget;
        if (rd.mode == RdBudgetMode::TargetPsnr && r->rdPredicted.psnr < rd.targetPsnr - 1e-9) {
            ImGui::SameLine();
            ImGui::TextColored(ImVec4(1, 0.7f, 0.3f, 1), " target not reached: raise baked k (%d)",
                               r->kBaked);
        }
    }
    ImGui::Separator();
    app.qualityChart.update(app);
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    app.qualityChart.draw(app, avail.x - 4, std::max(200.0f, avail.y - 28));
}

} // namespace eigenpack::studio
