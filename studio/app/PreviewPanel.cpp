#include "PreviewPanel.h"

#include "App.h"
#include "eigenpack/core/Camera.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <imgui.h>
#include <nlohmann/json.hpp>

namespace eigenpack::studio {

namespace {

Camera previewCamera(const App& app, float az, float el, float zoom) {
    const ViewSetSettings& s = app.doc.project.viewSet;
    return orbitCamera(az, el, app.doc.volume->boundingRadius(), s.projection, s.fovYDeg, 1.05f / zoom);
}

} // namespace

void PreviewPanel::update(App& app) {
    const Project& p = app.doc.project;
    // The view set for the overlay; cheap, rebuilt when its settings change.
    const std::string vsKey = toJson(p.viewSet).dump() + std::to_string(app.doc.volume->boundingRadius());
    if (vsKey != mViewSetKey) {
        mViewSet = projectViewSet(p, *app.doc.volume);
        mViewSetKey = vsKey;
    }
    app.selectedView = std::clamp(app.selectedView, 0, std::max(0, mViewSet.size() - 1));

    const std::string tfKey = p.transferFunction.toJson().dump();
    const std::string settingsKey = projectToJson(p)["render"].dump(); // every render setting
    char camKey[96];
    std::snprintf(camKey, sizeof camKey, "%.3f %.3f %.4f %p", azimuthDeg, elevationDeg, zoom,
                  static_cast<const void*>(app.doc.volume.get()));
    const std::string key = tfKey + settingsKey + camKey;

    auto submit = [&](int resolution) {
        const Camera camera = previewCamera(app, azimuthDeg, elevationDeg, zoom);
        mWorker.submit([this, volume = app.doc.volume, tf = p.transferFunction, settings = p.render, tfKey,
                        settingsKey, camera, resolution](const std::atomic<bool>& cancel) {
            RenderContext& c = mContext;
            if (c.volume != volume || c.settingsKey != settingsKey || !c.caster) {
                c.caster.reset();
                c.volume = volume;
                c.caster = std::make_unique<RayCaster>(*volume, tf, settings);
                c.settingsKey = settingsKey;
                c.tfKey = tfKey;
            } else if (c.tfKey != tfKey) {
                c.caster->setTransferFunction(tf);
                c.tfKey = tfKey;
            }
            if (cancel) return;
            const auto t0 = std::chrono::steady_clock::now();
            ImageRGBA image = c.caster->render(camera, resolution, resolution);
            const double ms =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            std::lock_guard lock(mMutex);
            mFrame.image = std::move(image);
            mFrame.resolution = resolution;
            mFrame.ms = ms;
            ++mFrame.sequence;
        });
    };
    if (key != mKey) {
        mKey = key;
        mKeyTime = app.now;
        mRefined = false;
        submit(kLowResolution);
    } else if (!mRefined && app.now - mKeyTime > kRefineAfterSeconds && !mWorker.busy()) {
        mRefined = true;
        submit(kHighResolution);
    }

    std::lock_guard lock(mMutex);
    if (mFrame.sequence != mUploaded && !mFrame.image.empty()) {
        texture.upload(mFrame.image, 0.02f);
        mUploaded = mFrame.sequence;
        lastRenderMs = mFrame.ms;
        lastResolution = mFrame.resolution;
    }
}

void PreviewPanel::drawImage(App& app, float side, bool interactive) {
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    const ImVec2 size(side, side);
    const auto result = app.analysis.result();
    const bool stored = showStoredView && result && app.selectedView < result->analysedViews;
    if (stored) {
        if (storedTextureSource != result->images.get() || storedTextureView != app.selectedView) {
            storedTexture.upload(result->images->images[size_t(app.selectedView)], 0.02f);
            storedTextureSource = result->images.get();
            storedTextureView = app.selectedView;
        }
        ImGui::Image(storedTexture.imguiId(), size);
    } else if (texture.valid()) {
        ImGui::Image(texture.imguiId(), size);
    } else {
        ImGui::Dummy(size);
    }
    ImDrawList* draw = ImGui::GetWindowDrawList();
    if (interactive && ImGui::IsItemHovered()) {
        const ImGuiIO& io = ImGui::GetIO();
        if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
            azimuthDeg -= io.MouseDelta.x * 0.4f;
            elevationDeg += io.MouseDelta.y * 0.4f;
            showStoredView = false;
        }
        if (io.MouseWheel != 0) zoom = std::clamp(zoom * std::pow(1.1f, io.MouseWheel), 0.3f, 8.0f);
        if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) azimuthDeg -= 5;
        if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) azimuthDeg += 5;
        if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_UpArrow))) elevationDeg += 5;
        if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_DownArrow))) elevationDeg -= 5;
        azimuthDeg = std::fmod(azimuthDeg + 360.0f, 360.0f);
        elevationDeg = std::clamp(elevationDeg, -89.0f, 89.0f);
    }
    if (!showViewSet || mViewSet.size() == 0) return;

    // Camera directions on the sphere: each stored view's eye direction at the bounding radius,
    // projected with the preview camera. Dots on the far side are dimmed.
    const View* shown = nullptr;
    const Camera cam =
        stored ? mViewSet[app.selectedView].camera : previewCamera(app, azimuthDeg, elevationDeg, zoom);
    const CameraFrame fr = cameraFrame(cam);
    const float radius = app.doc.volume->boundingRadius() * 1.02f;
    const float t = std::tan(degToRad(cam.fovYDeg) * 0.5f);
    const Vec3 toEye = normalize(cam.eye - cam.target);
    // Where a stored view's direction lands in the preview (nothing behind the camera).
    auto place = [&](const View& v, ImVec2& pt) {
        const Vec3 dir = normalize(v.camera.eye - v.camera.target);
        const Vec3 q = dir * radius - cam.eye;
        const float z = dot(q, fr.forward);
        if (z <= 1e-4f) return false;
        float u, w;
        if (cam.projection == Projection::Orthographic) {
            u = dot(q, fr.right) / cam.orthoHalfHeight;
            w = dot(q, fr.up) / cam.orthoHalfHeight;
        } else {
            u = dot(q, fr.right) / (z * t);
            w = dot(q, fr.up) / (z * t);
        }
        pt = ImVec2(origin.x + (u * 0.5f + 0.5f) * side, origin.y + (0.5f - w * 0.5f) * side);
        return true;
    };
    for (const View& v : mViewSet.views()) {
        ImVec2 pt;
        if (!place(v, pt)) continue;
        const Vec3 dir = normalize(v.camera.eye - v.camera.target);
        const bool front = dot(dir, toEye) > 0;
        if (v.index == app.selectedView) shown = &v;
        draw->AddCircleFilled(pt, front ? 2.0f : 1.2f,
                              front ? IM_COL32(90, 200, 255, 200) : IM_COL32(90, 140, 200, 70));
        if (v.index == app.selectedView) draw->AddCircle(pt, 6.0f, IM_COL32(255, 80, 60, 255), 12, 2.0f);
    }
    // The stored views the player blends for the preview's direction (the octahedral grid's
    // triangle, the azimuth x elevation grid's four corners), ring size by weight.
    if (!stored) {
        const SurroundingViews around = mViewSet.surrounding(azimuthDeg, elevationDeg);
        for (int k = 0; k < around.count; ++k) {
            ImVec2 pt;
            if (around.index[size_t(k)] < 0 || !place(mViewSet[around.index[size_t(k)]], pt)) continue;
            draw->AddCircle(pt, 3.0f + 7.0f * around.weight[size_t(k)], IM_COL32(255, 220, 60, 230), 16,
                            1.5f);
        }
    }
    (void)shown;
}

void PreviewPanel::draw(App& app) {
    const float side =
        std::min(ImGui::GetContentRegionAvail().x - 290, ImGui::GetContentRegionAvail().y - 10);
    ImGui::BeginGroup();
    drawImage(app, std::max(64.0f, side), true);
    ImGui::EndGroup();
    ImGui::SameLine();
    ImGui::BeginGroup();
    ImGui::PushItemWidth(170);
    ImGui::SliderFloat("azimuth", &azimuthDeg, 0, 360, "%.1f deg");
    ImGui::SliderFloat("elevation", &elevationDeg, -89, 89, "%.1f deg");
    ImGui::SliderFloat("zoom", &zoom, 0.3f, 8, "%.2f", ImGuiSliderFlags_Logarithmic);
    ImGui::Checkbox("view-set overlay", &showViewSet);
    ImGui::Separator();
    ImGui::Text("stored views: %d", mViewSet.size());
    if (mViewSet.size() > 0) {
        ImGui::SliderInt("view", &app.selectedView, 0, mViewSet.size() - 1);
        const View& v = mViewSet[std::clamp(app.selectedView, 0, mViewSet.size() - 1)];
        ImGui::Text("az %.1f  el %.1f deg", v.azimuthDeg, v.elevationDeg);
        if (ImGui::Button("Go to view")) {
            azimuthDeg = v.azimuthDeg;
            elevationDeg = std::clamp(v.elevationDeg, -89.0f, 89.0f);
            zoom = 1;
        }
        ImGui::SameLine();
        ImGui::Checkbox("show stored render", &showStoredView);
    }
    ImGui::PopItemWidth();
    ImGui::Separator();
    ImGui::Text("live: %d x %d in %.1f ms%s", lastResolution, lastResolution, lastRenderMs,
                lastResolution < kHighResolution ? " (refining)" : "");
    ImGui::TextDisabled("drag: orbit   wheel: zoom   arrows: step");
    ImGui::EndGroup();
}

} // namespace eigenpack::studio
