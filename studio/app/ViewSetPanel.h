// View set and cell grid panel: layout (azimuth x elevation, octahedral, hemi-octahedral), view counts,
// hemisphere, image size, cell size, channel mode, budget (fixed k / explained variance), storage, seam
// smoothing, analysis sampling.
#pragma once

namespace eigenpack::studio {

struct App;

struct ViewSetPanel {
    void draw(App& app);
};

} // namespace eigenpack::studio
