// The player's HUD (Dear ImGui): timings, memory, the current direction and the views it blends,
// and the settings a user may switch. A state struct with draw(), as the studio's panels.
#pragma once

#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/ViewBlend.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <cstddef>
#include <string>

namespace eigenpack::desktop {

// What the HUD shows (filled by the app each frame).
struct HudFigures {
    std::string packName;
    int imageWidth = 0, imageHeight = 0;
    int viewCount = 0;
    bool grid = false;
    const char* format = "fp16";
    double frameMs = 0;       // GPU time of the whole frame (timer query)
    double cpuFrameMs = 0;    // wall time between frames
    double reconstructMs = 0; // GPU time of the reconstruction pass
    double decodeMs = 0;      // CPU: decode + blend + coefficient upload at the last view change
    size_t gpuBytes = 0, cpuBytes = 0, fileBytes = 0;
    float azimuthDeg = 0, elevationDeg = 0;
    SurroundingViews around;
    bool computeAvailable = false;
    bool haveReference = false;
};

struct PlayerHud {
    BlendMode blend = BlendMode::Bilinear;
    gl::GlReconstructPath path = gl::GlReconstructPath::Fragment;
    bool errorOverlay = false;
    float errorGain = 8.0f;
    bool ground = true;

    // Draws the HUD window; returns true when a setting changed.
    bool draw(const HudFigures& f);
};

} // namespace eigenpack::desktop
