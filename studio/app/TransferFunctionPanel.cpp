#include "TransferFunctionPanel.h"

#include "App.h"

#include <algorithm>
#include <cmath>
#include <imgui.h>

namespace eigenpack::studio {

namespace {

void setPoints(App& app, std::vector<TfPoint> points) {
    app.doc.project.transferFunction =
        TransferFunction(std::move(points), app.doc.project.transferFunction.referenceStep);
    app.doc.markDirty();
}

ImU32 pointColour(const TfPoint& p, int alpha = 255) {
    return IM_COL32(int(p.r * 255), int(p.g * 255), int(p.b * 255), alpha);
}

} // namespace

bool TransferFunctionPanel::movePoint(App& app, int index, float value, float opacity) {
    std::vector<TfPoint> pts = app.doc.project.transferFunction.points();
    if (index < 0 || index >= int(pts.size())) return false;
    const float lo = index > 0 ? pts[size_t(index) - 1].value : 0.0f;
    const float hi = index + 1 < int(pts.size()) ? pts[size_t(index) + 1].value : 1.0f;
    pts[size_t(index)].value = std::clamp(value, lo, hi);
    pts[size_t(index)].a = std::clamp(opacity, 0.0f, 1.0f);
    setPoints(app, std::move(pts));
    return true;
}

void TransferFunctionPanel::addPoint(App& app, float value, float opacity) {
    std::vector<TfPoint> pts = app.doc.project.transferFunction.points();
    TfPoint p = app.doc.project.transferFunction.evaluate(std::clamp(value, 0.0f, 1.0f));
    p.value = std::clamp(value, 0.0f, 1.0f);
    p.a = std::clamp(opacity, 0.0f, 1.0f);
    pts.push_back(p);
    setPoints(app, std::move(pts));
}

bool TransferFunctionPanel::removePoint(App& app, int index) {
    std::vector<TfPoint> pts = app.doc.project.transferFunction.points();
    if (index < 0 || index >= int(pts.size()) || pts.size() <= 2) return false;
    pts.erase(pts.begin() + index);
    setPoints(app, std::move(pts));
    return true;
}

void TransferFunctionPanel::applyPreset(App& app, TfPreset p) {
    app.doc.project.transferFunction = TransferFunction::preset(p);
    app.doc.markDirty();
}

void TransferFunctionPanel::drawCanvas(App& app, float width, float height) {
    const TransferFunction& tf = app.doc.project.transferFunction;
    const std::vector<TfPoint>& pts = tf.points();
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const ImVec2 o = ImGui::GetCursorScreenPos();
    const float axis = std::max(0.01f, opacityAxisMax);
    auto toScreen = [&](float value, float a) {
        return ImVec2(o.x + value * width, o.y + height - std::min(a / axis, 1.0f) * height);
    };

    draw->AddRectFilled(o, ImVec2(o.x + width, o.y + height), IM_COL32(24, 24, 28, 255));
    // Log histogram of the volume's raw values over its window (256 bins).
    const std::vector<uint64_t>& hist = app.doc.volume->histogram;
    if (!hist.empty()) {
        const double top = std::log1p(double(*std::max_element(hist.begin(), hist.end())));
        const float bw = width / float(hist.size());
        for (size_t i = 0; i < hist.size(); ++i) {
            const float h = top > 0 ? float(std::log1p(double(hist[i])) / top) * height : 0;
            draw->AddRectFilled(ImVec2(o.x + float(i) * bw, o.y + height - h),
                                ImVec2(o.x + float(i + 1) * bw, o.y + height), IM_COL32(90, 90, 100, 255));
        }
    }
    // Opacity curve, filled with the transfer function's colour.
    const int steps = int(width / 2);
    for (int s = 0; s < steps; ++s) {
        const float v0 = float(s) / float(steps), v1 = float(s + 1) / float(steps);
        const TfPoint p0 = tf.evaluate(v0), p1 = tf.evaluate(v1);
        const ImVec2 a = toScreen(v0, p0.a), b = toScreen(v1, p1.a);
        draw->AddQuadFilled(ImVec2(a.x, o.y + height), a, b, ImVec2(b.x, o.y + height), pointColour(p0, 110));
        draw->AddLine(a, b, IM_COL32(255, 255, 255, 230), 1.5f);
    }
    // Colour strip below.
    for (int s = 0; s < steps; ++s) {
        const float v0 = float(s) / float(steps);
        draw->AddRectFilled(ImVec2(o.x + v0 * width, o.y + height + 4),
                            ImVec2(o.x + v0 * width + width / float(steps) + 1, o.y + height + 18),
                            pointColour(tf.evaluate(v0)));
    }

    ImGui::InvisibleButton("tf-canvas", ImVec2(width, height + 18),
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    const bool hovered = ImGui::IsItemHovered();
    const ImVec2 mouse = ImGui::GetIO().MousePos;
    int hoveredPoint = -1;
    float best = 8.0f * 8.0f;
    for (size_t i = 0; i < pts.size(); ++i) {
        const ImVec2 s = toScreen(pts[i].value, pts[i].a);
        const float d = (s.x - mouse.x) * (s.x - mouse.x) + (s.y - mouse.y) * (s.y - mouse.y);
        if (d < best) {
            best = d;
            hoveredPoint = int(i);
        }
    }
    const float mouseValue = std::clamp((mouse.x - o.x) / width, 0.0f, 1.0f);
    const float mouseOpacity = std::clamp((o.y + height - mouse.y) / height, 0.0f, 1.0f) * axis;
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left) && hoveredPoint >= 0) {
        selected = hoveredPoint;
        dragging = true;
    }
    if (dragging) {
        const ImVec2 delta = ImGui::GetIO().MouseDelta;
        if (!ImGui::IsMouseDown(ImGuiMouseButton_Left))
            dragging = false;
        else if (delta.x != 0 || delta.y != 0)
            movePoint(app, selected, mouseValue, mouseOpacity); // a click alone is no edit
    }
    if (hovered && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) && hoveredPoint < 0) {
        addPoint(app, mouseValue, mouseOpacity);
        selected = -1;
    }
    if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right) && hoveredPoint >= 0) {
        removePoint(app, hoveredPoint);
        selected = -1;
    }
    const std::vector<TfPoint>& now = app.doc.project.transferFunction.points();
    for (size_t i = 0; i < now.size(); ++i) {
        const ImVec2 s = toScreen(now[i].value, now[i].a);
        draw->AddCircleFilled(s, 6.0f, pointColour(now[i]));
        draw->AddCircle(s, 6.0f,
                        int(i) == selected ? IM_COL32(255, 80, 60, 255) : IM_COL32(255, 255, 255, 220), 12,
                        int(i) == selected ? 2.5f : 1.5f);
    }
    if (hovered)
        ImGui::SetTooltip("value %.3f  opacity %.3f\ndouble click: add   drag: move   right click: delete",
                          mouseValue, mouseOpacity);
}

void TransferFunctionPanel::draw(App& app) {
    const float avail = ImGui::GetContentRegionAvail().x;
    const float previewSide = std::min(340.0f, ImGui::GetContentRegionAvail().y - 20);
    const float width = std::max(200.0f, avail - previewSide - 20);
    ImGui::BeginGroup();
    ImGui::Text("Opacity over the log histogram of %s (raw window [%.4g, %.4g])",
                app.doc.volume->name.c_str(), app.doc.volume->window.low, app.doc.volume->window.high);
    drawCanvas(app, width, 260);
    ImGui::PushItemWidth(200);
    static_assert(int(TfPreset::Ramp) == 3);
    ImGui::Combo("preset", &preset, "ct-skin\0ct-bone\0mri\0ramp\0");
    ImGui::SameLine();
    if (ImGui::Button("Apply preset")) {
        applyPreset(app, TfPreset(preset));
        selected = -1;
    }
    ImGui::SliderFloat("opacity axis", &opacityAxisMax, 0.05f, 1.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
    const std::vector<TfPoint>& pts = app.doc.project.transferFunction.points();
    ImGui::Text("%zu points", pts.size());
    if (selected >= 0 && selected < int(pts.size())) {
        TfPoint p = pts[size_t(selected)];
        ImGui::Text("point %d", selected);
        float value = p.value, opacity = p.a;
        bool moved = ImGui::SliderFloat("value", &value, 0, 1, "%.3f");
        moved |= ImGui::SliderFloat("opacity", &opacity, 0, 1, "%.3f");
        if (moved) movePoint(app, selected, value, opacity);
        float rgb[3] = {p.r, p.g, p.b};
        if (ImGui::ColorEdit3("colour", rgb)) {
            std::vector<TfPoint> edit = pts;
            edit[size_t(selected)].r = rgb[0];
            edit[size_t(selected)].g = rgb[1];
            edit[size_t(selected)].b = rgb[2];
            setPoints(app, std::move(edit));
        }
        if (ImGui::Button("Delete point")) {
            removePoint(app, selected);
            selected = -1;
        }
    } else {
        ImGui::TextDisabled("click a point to edit its colour");
    }
    ImGui::PopItemWidth();
    ImGui::EndGroup();
    ImGui::SameLine();
    ImGui::BeginGroup();
    app.preview.drawImage(app, previewSide, true);
    ImGui::Text("live preview %d px, %.1f ms", app.preview.lastResolution, app.preview.lastRenderMs);
    ImGui::EndGroup();
}

} // namespace eigenpack::studio
