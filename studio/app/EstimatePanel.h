// Live estimates panel: pack bytes by section, predicted and measured quality, reconstruction
// time / FPS, bake-time estimate, and the quality-against-bytes curve with the current setting
// marked. Shows the latest Analysis result; says when it is stale and what is running.
#pragma once

namespace eigenpack::studio {

struct App;

struct EstimatePanel {
    void draw(App& app);
    // The analysis stage and progress bar (also used in the status bar and the compare panel).
    static void drawStatus(App& app);

  private:
    void drawCurve(App& app, float width, float height);
};

// "12.3 MB", "456 KB", "789 B" (decimal units).
const char* formatBytes(double bytes, char* buffer, int size);

} // namespace eigenpack::studio
