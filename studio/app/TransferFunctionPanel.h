// Transfer-function editor: colour + opacity control points over the volume's log histogram.
// Double click adds a point, drag moves one (value between its neighbours, opacity up/down),
// right click deletes it; colour picker, presets, opacity-axis zoom. The live preview sits beside
// it and follows every drag (low resolution while dragging, refined when still).
#pragma once

#include "eigenpack/renderer/TransferFunction.h"

#include <vector>

namespace eigenpack::studio {

struct App;

struct TransferFunctionPanel {
    int selected = -1;
    bool dragging = false;
    float opacityAxisMax = 1.0f;
    int preset = 0;

    void draw(App& app);
    // Moves point `index` to (value, opacity), kept between its neighbours, as a drag does.
    // Returns false for an index out of range.
    static bool movePoint(App& app, int index, float value, float opacity);
    static void addPoint(App& app, float value, float opacity);
    static bool removePoint(App& app, int index); // keeps at least two points
    static void applyPreset(App& app, TfPreset p);

  private:
    void drawCanvas(App& app, float width, float height);
};

} // namespace eigenpack::studio
