// The quality-against-bytes chart under the compare view: codec baselines (ASTC, BC1, JPEG,
// WebP, the 8-bit input) measured in the background on the analysis' views, the pack's budget
// sweep (predicted line, measured dots), points of a loaded compare.csv (`eigenpack report
// --compare`), and the current setting as a highlighted marker. Data: QualityChart.h.
#pragma once

#include "CodecBaselineJob.h"
#include "QualityChart.h"

#include <imgui.h>
#include <string>
#include <vector>

namespace eigenpack::studio {

struct App;

struct QualityChartPanel {
    int codecViews = 90; // the codecs run on at most this many of the analysed views
    std::string csvPath; // typed in the field
    std::vector<ComparePoint> csvPoints;
    std::string csvFile, csvError;
    CodecBaselineJob codecs;

    // Starts the codec job for the latest analysis' views (called while the chart is shown).
    void update(App& app);
    // The codecs are wanted for the current analysis and not finished yet (App::idle counts it).
    bool pending(App& app);
    QualityChart chart(App& app);
    bool loadCsv(const std::string& path); // false: csvError says why
    void draw(App& app, float width, float height);

  private:
    void drawControls(const CodecBaselineJob::Snapshot& snap); // codec views, csv field, status
    void drawLegend(App& app, ImDrawList* draw, ImVec2 p0, ImVec2 p1,
                    const CodecBaselineJob::Snapshot& snap) const;
};

} // namespace eigenpack::studio
