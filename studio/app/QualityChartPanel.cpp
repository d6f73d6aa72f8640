#include "QualityChartPanel.h"

#include "App.h"
#include "EstimatePanel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <imgui.h>
#include <imgui_stdlib.h>

namespace eigenpack::studio {

namespace {

constexpr const char* kChartTitle = "PSNR (RGB) against bytes, whole view set: pack vs codecs";

ImU32 codecColour(const std::string& label) {
    if (label.rfind("astc", 0) == 0) return IM_COL32(255, 160, 60, 255);
    if (label.rfind("bc1", 0) == 0) return IM_COL32(240, 220, 80, 255);
    if (label.rfind("jp", 0) == 0) return IM_COL32(110, 220, 120, 255);
    if (label.rfind("webp", 0) == 0) return IM_COL32(230, 110, 230, 255);
    return IM_COL32(220, 220, 220, 255);
}

// "astc 8x8 medium" -> "ASTC 8x8", "jpg q92" -> "JPEG q92": short labels beside the points.
std::string shortLabel(const std::string& label) {
    std::string s = label;
    if (s.rfind("astc ", 0) == 0)
        s = "ASTC " + s.substr(5, s.find(' ', 5) - 5);
    else if (s.rfind("bc1", 0) == 0)
        s = "BC1";
    else if (s.rfind("jpg ", 0) == 0)
        s = "JPEG " + s.substr(4);
    else if (s.rfind("webp ", 0) == 0)
        s = "WebP " + s.substr(5);
    else if (s.rfind("rgb8", 0) == 0)
        s = "8-bit input";
    return s;
}

} // namespace

void QualityChartPanel::update(App& app) {
    if (const auto r = app.analysis.result()) codecs.request(r->images, codecViews);
}

bool QualityChartPanel::pending(App& app) {
    if (codecs.busy()) return true;
    if (app.panel != PanelId::Compare) return false;
    const auto r = app.analysis.result();
    return r && !codecs.isFor(r->images.get(), codecViews);
}

bool QualityChartPanel::loadCsv(const std::string& path) {
    try {
        csvPoints = loadCompareCsv(path);
        csvFile = path;
        csvError.clear();
        return true;
    } catch (const std::exception& e) {
        csvError = e.what();
        return false;
    }
}

QualityChart QualityChartPanel::chart(App& app) {
    QualityChartInput in;
    const auto r = app.analysis.result();
    const CodecBaselineJob::Snapshot c = codecs.snapshot();
    if (r && c.source == r->images && c.views > 0) {
        in.codecs = c.points;
        in.codecViews = c.views;
    }
    if (r) {
        in.projectViews = r->projectViews;
        in.analysedViews = r->analysedViews;
        in.sweep = r->chartSweep;
        in.current = r->chartCurrent;
    }
    in.csv = csvPoints;
    return buildQualityChart(in);
}

namespace {

// Where the chart is drawn: the plot rectangle p0-p1 inside the widget at o, and the mapping of
// (bytes, PSNR) to screen pixels.
struct ChartCanvas {
    const QualityChart& c;
    ImDrawList* draw;
    ImVec2 o, p0, p1;
    ImVec2 at(double bytes, double psnr) const {
        return ImVec2(p0.x + float(chartFractionX(c, bytes)) * (p1.x - p0.x),
                      p1.y - float(chartFractionY(c, psnr)) * (p1.y - p0.y));
    }
};

constexpr ImU32 kPredicted = IM_COL32(90, 200, 255, 255), kMeasured = IM_COL32(170, 240, 255, 255);
constexpr ImU32 kCsvColour = IM_COL32(150, 150, 160, 255);

struct CodecMark {
    ImVec2 at;
    ImU32 colour;
    std::string text;
};

// Grid lines every 5 dB and every half decade of bytes, with their labels.
void drawAxes(const ChartCanvas& k) {
    const QualityChart& c = k.c;
    ImDrawList* draw = k.draw;
    const ImVec2 o = k.o, p0 = k.p0, p1 = k.p1;
    auto at = [&](double bytes, double psnr) { return k.at(bytes, psnr); };
    char label[64];
    const ImU32 axisText = IM_COL32(180, 180, 190, 255), grid = IM_COL32(60, 60, 70, 255);
    for (double y = c.psnrMin; y <= c.psnrMax + 1e-9; y += 5) {
        const float sy = at(1, y).y;
        draw->AddLine(ImVec2(p0.x, sy), ImVec2(p1.x, sy), grid);
        std::snprintf(label, sizeof label, "%.0f dB", y);
        draw->AddText(ImVec2(o.x, sy - 7), axisText, label);
    }
    for (int e = int(std::ceil(c.logBytesMin * 2)); e <= int(std::floor(c.logBytesMax * 2)); ++e) {
        const double bytes = std::pow(10.0, e / 2.0);
        const float sx = at(bytes, c.psnrMin).x;
        draw->AddLine(ImVec2(sx, p0.y), ImVec2(sx, p1.y), grid);
        draw->AddText(ImVec2(sx - 20, p1.y + 4), axisText, formatBytes(bytes, label, sizeof label));
    }
}

// Every point by series (the sweep as a line); returns the codec markers for labelling.
std::vector<CodecMark> drawPoints(const ChartCanvas& k) {
    const QualityChart& c = k.c;
    ImDrawList* draw = k.draw;
    auto at = [&](double bytes, double psnr) { return k.at(bytes, psnr); };
    const ImU32 predicted = kPredicted, measured = kMeasured, csvColour = kCsvColour;
    const ChartPoint* previous = nullptr;
    std::vector<CodecMark> codecMarks;
    for (const ChartPoint& p : c.points) {
        const ImVec2 s = at(p.bytes, p.psnr);
        switch (p.series) {
        case ChartSeries::Csv:
            draw->AddRectFilled(ImVec2(s.x - 2, s.y - 2), ImVec2(s.x + 2, s.y + 2), csvColour);
            break;
        case ChartSeries::SweepPredicted:
            if (previous) draw->AddLine(at(previous->bytes, previous->psnr), s, predicted, 2.0f);
            previous = &p;
            break;
        case ChartSeries::SweepMeasured:
            draw->AddCircle(s, 3.5f, measured, 12, 1.5f);
            break;
        case ChartSeries::Codec: {
            const ImU32 col = codecColour(p.label);
            draw->AddQuadFilled(ImVec2(s.x, s.y - 5), ImVec2(s.x + 5, s.y), ImVec2(s.x, s.y + 5),
                                ImVec2(s.x - 5, s.y), col);
            codecMarks.push_back({s, col, shortLabel(p.label)});
            break;
        }
        case ChartSeries::Current:
            break;
        }
    }
    return codecMarks;
}

// The current setting's label and marker, then the codecs' labels where they overlap nothing.
void drawLabels(const ChartCanvas& k, const std::vector<CodecMark>& codecMarks) {
    const QualityChart& c = k.c;
    ImDrawList* draw = k.draw;
    const ImVec2 p0 = k.p0, p1 = k.p1;
    auto at = [&](double bytes, double psnr) { return k.at(bytes, psnr); };
    char label[64];
    // Codec labels: right of the point, else left, above or below, wherever they overlap no label
    // or marker already placed (a label that fits nowhere is left out; the colour still tells).
    std::vector<ImVec4> taken; // x0, y0, x1, y1
    for (const CodecMark& m : codecMarks)
        taken.push_back(ImVec4(m.at.x - 5, m.at.y - 5, m.at.x + 5, m.at.y + 5));
    if (c.haveCurrent) {
        const ImVec2 s = at(c.current.bytes, c.current.psnr);
        taken.push_back(ImVec4(s.x - 10, s.y - 10, s.x + 10, s.y + 10));
    }
    // The title and the note (drawn last, top left) are taken too.
    taken.push_back(ImVec4(p0.x, p0.y, p0.x + 12 + ImGui::CalcTextSize(kChartTitle).x, p0.y + 20));
    if (!c.note.empty())
        taken.push_back(ImVec4(p0.x, p0.y, p0.x + 12 + ImGui::CalcTextSize(c.note.c_str()).x, p0.y + 36));
    auto overlaps = [&](const ImVec4& r) {
        if (r.x < p0.x || r.z > p1.x || r.y < p0.y || r.w > p1.y) return true; // off the plot
        for (const ImVec4& t : taken)
            if (r.x < t.z && t.x < r.z && r.y < t.w && t.y < r.w) return true;
        return false;
    };
    // The current setting's label first (it matters most): below right, below left, above.
    if (c.haveCurrent) {
        const ImVec2 m = at(c.current.bytes, c.current.psnr);
        char bytes[32];
        std::snprintf(label, sizeof label, "current: %s, %.1f dB",
                      formatBytes(c.current.bytes, bytes, sizeof bytes), c.current.psnr);
        const ImVec2 size = ImGui::CalcTextSize(label);
        const ImVec2 tries[] = {
            ImVec2(m.x + 10, m.y + 8), ImVec2(m.x - 10 - size.x, m.y + 8), ImVec2(m.x + 10, m.y - 8 - size.y),
            ImVec2(m.x - 10 - size.x, m.y - 8 - size.y), ImVec2(m.x - size.x / 2, m.y + 12)};
        ImVec2 where = tries[0];
        for (const ImVec2& t : tries)
            if (!overlaps(ImVec4(t.x, t.y, t.x + size.x, t.y + size.y))) {
                where = t;
                break;
            }
        draw->AddText(where, IM_COL32(255, 130, 110, 255), label);
        taken.push_back(ImVec4(where.x, where.y, where.x + size.x, where.y + size.y));
    }
    for (const CodecMark& m : codecMarks) {
        const ImVec2 size = ImGui::CalcTextSize(m.text.c_str());
        const ImVec2 tries[] = {ImVec2(m.at.x + 7, m.at.y - size.y / 2),
                                ImVec2(m.at.x - 7 - size.x, m.at.y - size.y / 2),
                                ImVec2(m.at.x - size.x / 2, m.at.y - 6 - size.y),
                                ImVec2(m.at.x - size.x / 2, m.at.y + 6),
                                ImVec2(m.at.x + 5, m.at.y - 4 - size.y),
                                ImVec2(m.at.x + 5, m.at.y + 4),
                                ImVec2(m.at.x - 5 - size.x, m.at.y - 4 - size.y),
                                ImVec2(m.at.x - 5 - size.x, m.at.y + 4)};
        for (const ImVec2& t : tries) {
            const ImVec4 r(t.x, t.y, t.x + size.x, t.y + size.y);
            if (overlaps(r)) continue;
            draw->AddText(t, m.colour, m.text.c_str());
            taken.push_back(r);
            break;
        }
    }
    if (c.haveCurrent) {
        const ImVec2 s = at(c.current.bytes, c.current.psnr);
        draw->AddCircleFilled(s, 7.0f, IM_COL32(255, 80, 60, 255));
        draw->AddCircle(s, 10.0f, IM_COL32(255, 255, 255, 200), 20, 1.5f);
    }
}

// Hover: the nearest point within 8 px names itself (labels that found no room included).
void drawHover(const ChartCanvas& k) {
    const QualityChart& c = k.c;
    auto at = [&](double bytes, double psnr) { return k.at(bytes, psnr); };
    const ImVec2 p0 = k.p0, p1 = k.p1;
    if (ImGui::IsMouseHoveringRect(p0, p1)) {
        const ImVec2 mouse = ImGui::GetIO().MousePos;
        const ChartPoint* best = nullptr;
        float bestD = 64;
        for (const ChartPoint& p : c.points) {
            const ImVec2 s = at(p.bytes, p.psnr);
            const float d = (s.x - mouse.x) * (s.x - mouse.x) + (s.y - mouse.y) * (s.y - mouse.y);
            if (d < bestD) bestD = d, best = &p;
        }
        if (best) {
            char bytes[32];
            const char* kind = best->series == ChartSeries::SweepPredicted  ? " (predicted)"
                               : best->series == ChartSeries::SweepMeasured ? " (measured)"
                               : best->series == ChartSeries::Csv           ? " (compare.csv)"
                                                                            : "";
            ImGui::SetTooltip("%s%s\n%s, %.2f dB", best->label.c_str(), kind,
                              formatBytes(best->bytes, bytes, sizeof bytes), best->psnr);
        }
    }
}

} // namespace

void QualityChartPanel::drawControls(const CodecBaselineJob::Snapshot& snap) {
    ImGui::PushItemWidth(120);
    if (ImGui::InputInt("codec views", &codecViews, 10, 100)) codecViews = std::clamp(codecViews, 1, 100000);
    ImGui::PopItemWidth();
    ImGui::SameLine();
    ImGui::PushItemWidth(260);
    ImGui::InputTextWithHint("##csv", "compare.csv from eigenpack report --compare", &csvPath);
    ImGui::PopItemWidth();
    ImGui::SameLine();
    if (ImGui::Button("Load csv")) loadCsv(csvPath);
    if (!csvPoints.empty()) {
        ImGui::SameLine();
        if (ImGui::Button("Clear csv")) {
            csvPoints.clear();
            csvFile.clear();
        }
    }
    ImGui::SameLine();
    if (!snap.stage.empty())
        ImGui::TextDisabled("codecs: %s ...", snap.stage.c_str());
    else if (!snap.error.empty())
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "codecs failed: %s", snap.error.c_str());
    else if (!csvError.empty())
        ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "%s", csvError.c_str());
    else if (!csvFile.empty())
        ImGui::TextDisabled("%zu points from %s", csvPoints.size(), csvFile.c_str());
    else if (snap.views > 0)
        ImGui::TextDisabled("codecs done on %d views", snap.views);
    else
        ImGui::TextDisabled("codecs: waiting for the analysis");
}

void QualityChartPanel::drawLegend(App& app, ImDrawList* draw, ImVec2 p0, ImVec2 p1,
                                   const CodecBaselineJob::Snapshot& snap) const {
    const ImU32 predicted = kPredicted, measured = kMeasured, csvColour = kCsvColour;
    // Legend, right of the plot.
    float ly = p0.y + 4;
    const float lx = p1.x + 12;
    auto legendLine = [&](ImU32 col, const char* text, int shape) {
        const ImVec2 m(lx + 6, ly + 7);
        if (shape == 0) draw->AddLine(ImVec2(m.x - 6, m.y), ImVec2(m.x + 6, m.y), col, 2.0f);
        if (shape == 1) draw->AddCircle(m, 3.5f, col, 12, 1.5f);
        if (shape == 2)
            draw->AddQuadFilled(ImVec2(m.x, m.y - 5), ImVec2(m.x + 5, m.y), ImVec2(m.x, m.y + 5),
                                ImVec2(m.x - 5, m.y), col);
        if (shape == 3) draw->AddRectFilled(ImVec2(m.x - 2, m.y - 2), ImVec2(m.x + 2, m.y + 2), col);
        if (shape == 4) draw->AddCircleFilled(m, 6.0f, col);
        draw->AddText(ImVec2(lx + 18, ly), IM_COL32(200, 200, 210, 255), text);
        ly += 17;
    };
    const auto r = app.analysis.result();
    const bool rd = r && r->rd;
    legendLine(predicted, rd ? "pack: byte budgets" : "pack: budget sweep", 0);
    legendLine(predicted, "  predicted, all views", -1);
    legendLine(measured, "  measured, sample", 1);
    legendLine(IM_COL32(255, 80, 60, 255), "current (measured)", 4);
    legendLine(codecColour("astc"), "ASTC 4/6/8/12", 2);
    legendLine(codecColour("bc1"), "BC1", 2);
    legendLine(codecColour("jpg"), "JPEG per view", 2);
    legendLine(codecColour("webp"), "WebP per view", 2);
    legendLine(codecColour("rgb8"), "8-bit input", 2);
    if (!csvPoints.empty()) legendLine(csvColour, "compare.csv", 3);
    if (snap.views == 0 && snap.stage.empty() && snap.error.empty())
        draw->AddText(ImVec2(lx, ly + 6), IM_COL32(160, 160, 170, 255), "codecs: waiting");
}

void QualityChartPanel::draw(App& app, float width, float height) {
    const CodecBaselineJob::Snapshot snap = codecs.snapshot();
    drawControls(snap);
    const QualityChart c = chart(app);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const ImVec2 o = ImGui::GetCursorScreenPos();
    const float left = 50, top = 8, bottom = 22, legend = 190;
    const ChartCanvas k{c, draw, o, ImVec2(o.x + left, o.y + top),
                        ImVec2(o.x + width - legend, o.y + height - bottom)};
    draw->AddRectFilled(k.p0, k.p1, IM_COL32(24, 24, 28, 255));
    draw->AddRect(k.p0, k.p1, IM_COL32(110, 110, 120, 255));
    ImGui::Dummy(ImVec2(width, height));
    draw->PushClipRect(ImVec2(o.x, o.y), ImVec2(o.x + width, o.y + height), true);
    drawAxes(k);
    draw->PushClipRect(k.p0, k.p1, true);
    drawLabels(k, drawPoints(k));
    draw->PopClipRect();
    drawHover(k);
    draw->AddText(ImVec2(k.p0.x + 6, k.p0.y + 4), IM_COL32(200, 200, 210, 255), kChartTitle);
    if (!c.note.empty())
        draw->AddText(ImVec2(k.p0.x + 6, k.p0.y + 20), IM_COL32(255, 200, 110, 255), c.note.c_str());
    drawLegend(app, draw, k.p0, k.p1, snap);
    draw->PopClipRect();
}

} // namespace eigenpack::studio
