#include "EstimatePanel.h"

#include "App.h"
#include "RdBudget.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <imgui.h>
#include <stdexcept>
#include <vector>

namespace eigenpack::studio {

const char* formatBytes(double bytes, char* buffer, int size) {
    if (bytes >= 1e6)
        std::snprintf(buffer, size_t(size), "%.2f MB", bytes / 1e6);
    else if (bytes >= 1e3)
        std::snprintf(buffer, size_t(size), "%.1f KB", bytes / 1e3);
    else
        std::snprintf(buffer, size_t(size), "%.0f B", bytes);
    return buffer;
}

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The GL state GlReconstructor changes (framebuffer, viewport, program, VAO, textures, blend,
// depth, unpack alignment), put back afterwards: the measurement runs in the middle of the
// studio's frame, with its context current.
class SavedGlState {
  public:
    SavedGlState() {
        glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &mDrawFb);
        glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &mReadFb);
        glGetIntegerv(GL_VIEWPORT, mViewport);
        glGetIntegerv(GL_CURRENT_PROGRAM, &mProgram);
        glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &mVao);
        glGetIntegerv(GL_ACTIVE_TEXTURE, &mActiveTexture);
        glGetIntegerv(GL_UNPACK_ALIGNMENT, &mUnpack);
        glGetIntegerv(GL_PACK_ALIGNMENT, &mPack);
        for (int i = 0; i < kUnits; ++i) {
            glActiveTexture(GLenum(GL_TEXTURE0 + i));
            glGetIntegerv(GL_TEXTURE_BINDING_2D, &mTexture2d[i]);
            glGetIntegerv(GL_TEXTURE_BINDING_2D_ARRAY, &mTextureArray[i]);
        }
        glActiveTexture(GLenum(mActiveTexture));
        mBlend = glIsEnabled(GL_BLEND);
        mDepth = glIsEnabled(GL_DEPTH_TEST);
    }
    SavedGlState(const SavedGlState&) = delete;
    SavedGlState& operator=(const SavedGlState&) = delete;
    ~SavedGlState() {
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, GLuint(mDrawFb));
        glBindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(mReadFb));
        glViewport(mViewport[0], mViewport[1], mViewport[2], mViewport[3]);
        glUseProgram(GLuint(mProgram));
        glBindVertexArray(GLuint(mVao));
        for (int i = 0; i < kUnits; ++i) {
            glActiveTexture(GLenum(GL_TEXTURE0 + i));
            glBindTexture(GL_TEXTURE_2D, GLuint(mTexture2d[i]));
            glBindTexture(GL_TEXTURE_2D_ARRAY, GLuint(mTextureArray[i]));
        }
        glActiveTexture(GLenum(mActiveTexture));
        glPixelStorei(GL_UNPACK_ALIGNMENT, mUnpack);
        glPixelStorei(GL_PACK_ALIGNMENT, mPack);
        mBlend ? glEnable(GL_BLEND) : glDisable(GL_BLEND);
        mDepth ? glEnable(GL_DEPTH_TEST) : glDisable(GL_DEPTH_TEST);
    }

  private:
    static constexpr int kUnits = 4; // the reconstructor's four samplers
    GLint mDrawFb = 0, mReadFb = 0, mViewport[4] = {0, 0, 0, 0}, mProgram = 0, mVao = 0;
    GLint mActiveTexture = GL_TEXTURE0, mUnpack = 4, mPack = 4;
    GLint mTexture2d[kUnits] = {}, mTextureArray[kUnits] = {};
    GLboolean mBlend = GL_FALSE, mDepth = GL_FALSE;
};

// Times the GL player's reconstruction of one stored view on the current context: upload the
// layout, one view's coefficients, one warm-up pass (drivers compile lazily), then up to
// kFrames passes with glFinish around them (fewer when a pass is slow: about 1 s at most).
void measureGlPlayer(const PlayerPack& pack, GpuBasisFormat format, int view, StudioRuntimeFigures& f) {
    constexpr int kFrames = 20;
    const SavedGlState saved;
    GpuLayout layout = buildGpuLayout(pack.runtime(), format);
    gl::GlReconstructor gpu(layout);
    layout.releaseBasisTexels();
    std::vector<float> scores(pack.scoresPerView()), coefficients(layout.coefficientFloats());
    const auto d0 = Clock::now();
    pack.decodeScores(view, scores);
    layout.fillCoefficients(scores, coefficients);
    f.decodeMs = msSince(d0);
    gpu.uploadCoefficients(coefficients);
    glFinish();
    double warmMs = 0; // the second warm-up pass: the first includes the driver's lazy compile
    for (int i = 0; i < 2; ++i) {
        const auto w0 = Clock::now();
        gpu.reconstruct(gl::GlReconstructPath::Fragment);
        glFinish();
        warmMs = msSince(w0);
    }
    const int frames = std::clamp(int(1000.0 / std::max(warmMs, 1e-3)), 3, kFrames);
    const auto t0 = Clock::now();
    for (int i = 0; i < frames; ++i)
        gpu.reconstruct(gl::GlReconstructPath::Fragment);
    glFinish();
    f.glMs = msSince(t0) / frames;
    f.glFrames = frames;
    f.glView = view;
    f.glGpuBytes = gpu.gpuBytes();
    f.glWidth = gpu.width();
    f.glHeight = gpu.height();
    const GLubyte* renderer = glGetString(GL_RENDERER);
    f.renderer = renderer ? reinterpret_cast<const char*>(renderer) : "?";
    const GLenum error = glGetError();
    if (error != GL_NO_ERROR) {
        char text[64];
        std::snprintf(text, sizeof text, "GL error 0x%04x during the measurement", unsigned(error));
        throw std::runtime_error(text);
    }
    f.measured = f.glMs > 0;
}

} // namespace

const StudioRuntimeFigures& EstimatePanel::runtimeFigures(App& app) {
    const auto r = app.analysis.result();
    if (r == mRuntimeFor) return mRuntime;
    mRuntimeFor = r;
    mRuntime = StudioRuntimeFigures{};
    if (!r || !r->model) return mRuntime;
    if (r->rd && !r->file) {
        // The answer before its pack is coded (Analysis.h): the figures come with the coded pack.
        mRuntime.error = "the pack is being coded";
        return mRuntime;
    }
    try {
        // The analysis's coded pack when it has one (rate-distortion), else the model serialised.
        const std::vector<std::byte> bytes = r->file ? *r->file : serializePack(*r->model);
        const PlayerPack pack = PlayerPack::fromBytes(bytes, "analysis pack");
        const GpuBasisFormat format = pack.recommendedGpuFormat();
        mRuntime.estimate = estimateRuntime(pack, format);
        mRuntime.valid = true;
        try {
            const int view = std::clamp(app.selectedView, 0, std::max(0, pack.viewCount() - 1));
            measureGlPlayer(pack, format, view, mRuntime);
        } catch (const std::exception& e) {
            mRuntime.measured = false;
            mRuntime.measureError = e.what();
        }
    } catch (const std::exception& e) {
        mRuntime.valid = false;
        mRuntime.error = e.what();
    }
    return mRuntime;
}

void EstimatePanel::drawRuntime(App& app) {
    const StudioRuntimeFigures& f = runtimeFigures(app);
    ImGui::TextColored(ImVec4(0.6f, 0.85f, 1, 1), "Runtime (player)");
    if (!f.valid) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "  no runtime figures: %s",
                           f.error.empty() ? "no pack" : f.error.c_str());
        return;
    }
    const RuntimeEstimate& e = f.estimate;
    char a[48], b[48], c[48];
    if (f.measured)
        ImGui::TextColored(ImVec4(0.55f, 1, 0.6f, 1), "Player (GL, this machine): %.2f ms/frame = %.0f FPS",
                           f.glMs, f.glFps());
    else
        ImGui::TextColored(ImVec4(1, 0.7f, 0.3f, 1), "Player (GL, this machine): not measured (%s)",
                           f.measureError.c_str());
    ImGui::Text("  basis textures: %s (the player's pick)", gpuBasisFormatName(e.format).data());
    ImGui::Text("  disk %s, GPU %s, CPU %s after upload", formatBytes(double(e.fileBytes), a, sizeof a),
                formatBytes(double(e.gpuBytes), b, sizeof b), formatBytes(double(e.cpuBytes), c, sizeof c));
    ImGui::Text("  (GPU + CPU) / file = %.2fx; reads %s per frame", e.memoryRatio(),
                formatBytes(double(e.bytesPerFrame), a, sizeof a));
    if (ImGui::BeginTable("modelled", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
        ImGui::TableSetupColumn("modelled device class", ImGuiTableColumnFlags_WidthStretch);
        ImGui::TableSetupColumn("ms/frame", ImGuiTableColumnFlags_WidthFixed, 64);
        ImGui::TableSetupColumn("FPS", ImGuiTableColumnFlags_WidthFixed, 48);
        ImGui::TableHeadersRow();
        for (const ModelledFrame& m : e.modelled) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(m.device.c_str());
            ImGui::TableNextColumn();
            ImGui::Text("%.3f", m.ms);
            ImGui::TableNextColumn();
            ImGui::Text("%.0f", m.fps);
        }
        ImGui::EndTable();
    }
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    if (f.measured)
        ImGui::TextWrapped("GL: %d x %d, view %d, mean of %d passes on %s; view change (decode + "
                           "coefficients) %.3f ms.",
                           f.glWidth, f.glHeight, f.glView, f.glFrames, f.renderer.c_str(), f.decodeMs);
    ImGui::TextWrapped("Model: fixed + bytes per frame / (efficiency x bandwidth), docs/player.md.");
    ImGui::PopStyleColor();
}

void EstimatePanel::drawStatus(App& app) {
    const AnalysisStatus s = app.analysis.status();
    if (!s.error.empty()) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "estimate failed: %s", s.error.c_str());
    } else if (!s.stage.empty()) {
        char overlay[64];
        std::snprintf(overlay, sizeof overlay, "%s %d / %d", s.stage.c_str(), s.done, s.total);
        ImGui::ProgressBar(s.total > 0 ? float(s.done) / float(s.total) : 0.0f, ImVec2(-1, 0), overlay);
    } else if (app.analysis.busy()) {
        ImGui::TextDisabled("settings changed: estimating...");
    } else {
        ImGui::TextDisabled("estimates up to date");
    }
}

void EstimatePanel::drawCurve(App& app, float width, float height) {
    const auto r = app.analysis.result();
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const ImVec2 o = ImGui::GetCursorScreenPos();
    const float left = 50, bottom = 30;
    const ImVec2 p0(o.x + left, o.y), p1(o.x + width, o.y + height - bottom);
    draw->AddRectFilled(p0, p1, IM_COL32(24, 24, 28, 255));
    draw->AddRect(p0, p1, IM_COL32(110, 110, 120, 255));
    ImGui::Dummy(ImVec2(width, height));
    if (!r || r->curve.empty()) return;

    // x: log10 bytes, y: predicted RGBA PSNR (dB). Lossless points (inf) are drawn at the top.
    double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = -1e300;
    for (const QualityPoint& q : r->curve) {
        xmin = std::min(xmin, double(q.packBytes));
        xmax = std::max(xmax, double(q.packBytes));
        if (std::isfinite(q.predictedPsnr)) {
            ymin = std::min(ymin, q.predictedPsnr);
            ymax = std::max(ymax, q.predictedPsnr);
        }
    }
    const double cur = double(r->estimate.packBytes),
                 curY = r->rd ? r->rdPredicted.psnr : r->estimate.predictedPsnr;
    xmin = std::min(xmin, cur);
    xmax = std::max(xmax, cur);
    if (std::isfinite(curY)) {
        ymin = std::min(ymin, curY);
        ymax = std::max(ymax, curY);
    }
    if (ymin > ymax) ymin = 0, ymax = 60;
    ymin = std::floor(ymin / 5) * 5;
    ymax = std::ceil((ymax + 1) / 5) * 5;
    const double lx0 = std::log10(std::max(1.0, xmin)) - 0.05, lx1 = std::log10(std::max(1.0, xmax)) + 0.05;
    auto toScreen = [&](double bytes, double psnr) {
        const double fx = (std::log10(std::max(1.0, bytes)) - lx0) / std::max(1e-9, lx1 - lx0);
        const double y = std::isfinite(psnr) ? psnr : ymax;
        const double fy = (y - ymin) / std::max(1e-9, ymax - ymin);
        return ImVec2(p0.x + float(fx) * (p1.x - p0.x), p1.y - float(fy) * (p1.y - p0.y));
    };
    char label[48];
    for (double y = ymin; y <= ymax + 1e-9; y += 5) {
        const ImVec2 a = toScreen(std::pow(10.0, lx0), y);
        draw->AddLine(ImVec2(p0.x, a.y), ImVec2(p1.x, a.y), IM_COL32(60, 60, 70, 255));
        std::snprintf(label, sizeof label, "%.0f dB", y);
        draw->AddText(ImVec2(o.x, a.y - 7), IM_COL32(180, 180, 190, 255), label);
    }
    for (int e = int(std::ceil(lx0 * 2)); e <= int(std::floor(lx1 * 2)); ++e) {
        const double bytes = std::pow(10.0, e / 2.0);
        const ImVec2 a = toScreen(bytes, ymin);
        draw->AddLine(ImVec2(a.x, p0.y), ImVec2(a.x, p1.y), IM_COL32(60, 60, 70, 255));
        draw->AddText(ImVec2(a.x - 20, p1.y + 4), IM_COL32(180, 180, 190, 255),
                      formatBytes(bytes, label, sizeof label));
    }
    for (size_t i = 0; i + 1 < r->curve.size(); ++i)
        draw->AddLine(toScreen(double(r->curve[i].packBytes), r->curve[i].predictedPsnr),
                      toScreen(double(r->curve[i + 1].packBytes), r->curve[i + 1].predictedPsnr),
                      IM_COL32(90, 200, 255, 255), 2.0f);
    for (const QualityPoint& q : r->curve)
        draw->AddCircleFilled(toScreen(double(q.packBytes), q.predictedPsnr), 3.0f,
                              IM_COL32(90, 200, 255, 255));
    const ImVec2 c = toScreen(cur, curY);
    draw->AddCircleFilled(c, 7.0f, IM_COL32(255, 80, 60, 255));
    const bool nearRight = c.x > p1.x - 70;
    draw->AddText(ImVec2(nearRight ? c.x - 62 : c.x + 9, c.y + 6), IM_COL32(255, 120, 100, 255), "current");
    draw->AddText(ImVec2(p0.x + 6, p0.y + 4), IM_COL32(200, 200, 210, 255),
                  r->rd ? "predicted PSNR (RGB) against pack bytes, byte budgets"
                  : app.doc.project.bake.dropAlpha
                      ? "predicted PSNR (RGB + alpha 0) against pack bytes, budget sweep"
                  : app.doc.project.bake.separateAlpha
                      ? "predicted PSNR (RGB, alpha fitted) against pack bytes, budget sweep"
                      : "predicted PSNR (RGBA) against pack bytes, budget sweep");
}

void EstimatePanel::draw(App& app) {
    drawStatus(app);
    const auto r = app.analysis.result();
    if (!r) {
        ImGui::TextDisabled("no estimate yet");
        return;
    }
    if (!app.analysis.upToDate())
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "showing the previous settings' estimate");
    char buf[48];
    const bool dropAlpha = app.doc.project.bake.dropAlpha;
    const char* predictedOf = dropAlpha                            ? "RGB + alpha 0"
                              : app.doc.project.bake.separateAlpha ? "RGB; alpha fit error not counted"
                                                                   : "RGBA";
    const float leftWidth = 420;
    ImGui::BeginChild("estimate-numbers", ImVec2(leftWidth, 0));
    ImGui::Text("Pack: %s  (%llu bytes)", formatBytes(double(r->estimate.packBytes), buf, sizeof buf),
                static_cast<unsigned long long>(r->estimate.packBytes));
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    if (r->rd)
        ImGui::TextWrapped(
            "%s: serializePack(rate-distortion pack of the bake with k=%d) over %d of %d views at "
            "%d x %d",
            r->analysedViews == r->projectViews ? "exact" : "on a reduced view set", r->kBaked,
            r->analysedViews, r->projectViews, r->images->width(), r->images->height());
    else
        ImGui::TextWrapped(
            "%s: packFileSize(rebudget(bake with k=%d, budget)) over %d of %d views at %d x %d",
            r->analysedViews == r->projectViews ? "exact" : "on a reduced view set", r->kBaked,
            r->analysedViews, r->projectViews, r->images->width(), r->images->height());
    ImGui::PopStyleColor();
    if (ImGui::BeginTable("sections", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
        ImGui::TableSetupColumn("section");
        ImGui::TableSetupColumn("bytes");
        ImGui::TableSetupColumn("share");
        ImGui::TableHeadersRow();
        for (const SectionBytes& s : r->estimate.sections) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(s.id.c_str());
            ImGui::TableNextColumn();
            ImGui::Text("%llu", static_cast<unsigned long long>(s.bytes));
            ImGui::TableNextColumn();
            ImGui::Text("%5.1f %%",
                        100.0 * double(s.bytes) / double(std::max<uint64_t>(1, r->estimate.packBytes)));
        }
        ImGui::EndTable();
    }
    const PackKStats& k = r->estimate.k;
    ImGui::Text("k: mean %.2f  median %.1f  max %d  total %llu", k.meanK, k.medianK, k.maxK,
                static_cast<unsigned long long>(k.totalK));
    ImGui::Text("blocks: %d pca, %d constant, %d empty", k.pcaBlocks, k.constantBlocks, k.emptyBlocks);
    ImGui::Separator();
    if (r->rd) {
        ImGui::TextColored(ImVec4(0.6f, 0.85f, 1, 1), "Rate-distortion budget %s",
                           rdTargetText(app.doc.project.rdBudget).c_str());
        ImGui::Text("  %s, score step %.4g, %s basis",
                    r->rdScoreStep > 0 ? "quantised (rANS scores)" : "float scores", r->rdScoreStep,
                    r->rdQuantizedBasis ? "quantised, coded" : "storage-type");
        ImGui::Text("Predicted PSNR (RGB, all views, with quantisation): %.2f dB", r->rdPredicted.psnr);
        const RdBudgetSettings& rd = app.doc.project.rdBudget;
        if (rd.mode == RdBudgetMode::TargetPsnr && r->rdPredicted.psnr < rd.targetPsnr - 1e-9)
            ImGui::TextColored(ImVec4(1, 0.7f, 0.3f, 1),
                               "  target not reached with baked k = %d: all kept; raise it", r->kBaked);
        ImGui::Text("Measured  PSNR (RGB, %zu views, 1/mean MSE): %.2f dB", r->sampleViews.size(),
                    r->chartCurrent.measuredPsnr);
    } else {
        // With alpha dropped the bake models RGB and an alpha of 0, and so does this prediction.
        ImGui::Text("Predicted PSNR (%s, all views): %.2f dB", predictedOf, r->estimate.predictedPsnr);
    }
    ImGui::Text("Measured  PSNR (RGBA, %zu views%s): %.2f dB", r->sampleViews.size(),
                dropAlpha ? ", alpha dropped: it reconstructs as 0" : "", r->measuredRgbaPsnr);
    ImGui::Text("Measured  PSNR (RGB%s): %.2f dB",
                app.doc.project.seams.mode != SeamMode::Off ? ", smoothed" : "", r->measuredPsnr);
    ImGui::Text("Measured  SSIM (luminance): %.4f", r->measuredSsim);
    ImGui::Separator();
    drawRuntime(app);
    const double frameMs = r->reconstructMs + r->smoothMs;
    // The reference path, for comparison only: smaller and dimmed (the FPS figure is the player's).
    ImGui::SetWindowFontScale(0.9f);
    ImGui::TextDisabled("CPU reference path (not the player): %.2f ms/frame = %.0f FPS", frameMs,
                        frameMs > 0 ? 1000.0 / frameMs : 0.0);
    ImGui::SetWindowFontScale(1.0f);
    ImGui::Separator();
    ImGui::Text("Analysis took: render %.1f s, PCA (k=%d) %.1f s", r->measured.renderSeconds, r->kBaked,
                r->measured.pcaSeconds);
    ImGui::Text("Bake estimate (%d views): render %.1f s + PCA %.1f s", r->projectViews,
                r->bakeEstimate.renderSeconds, r->bakeEstimate.pcaSeconds);
    ImGui::EndChild();
    ImGui::SameLine();
    ImGui::BeginGroup();
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    drawCurve(app, avail.x - 10, std::min(avail.y - 10, 420.0f));
    ImGui::EndGroup();
}

} // namespace eigenpack::studio
