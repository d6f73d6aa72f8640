// The desktop player's command line.
#pragma once

#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/ViewBlend.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <filesystem>
#include <optional>
#include <string>

namespace eigenpack::desktop {

struct PlayerOptions {
    std::filesystem::path pack;
    std::filesystem::path views;           // --views DIR: stored renders for the error overlay
    std::filesystem::path screenshot;      // --screenshot OUT.png: render one frame and exit
    std::filesystem::path quality;         // --quality DIR: PSNR of the GPU path on stored views, exit
    int qualityEvery = 10;                 // --every N: every Nth view for --quality
    int benchFrames = 0;                   // --bench N: time an orbit of N frames and exit
    bool json = false;                     // --json: the bench report as JSON on stdout
    bool hud = true;                       // --no-hud: no ImGui overlay (screenshots of the asset alone)
    float azimuthDeg = 30.0f;              // --azimuth
    float elevationDeg = 15.0f;            // --elevation
    float distance = 0.0f;                 // --distance (world units; 0: frame the quad)
    int width = 1280, height = 720;        // --size WxH (window / framebuffer)
    BlendMode blend = BlendMode::Bilinear; // --blend bilinear|nearest
    std::optional<GpuBasisFormat> format;  // --format fp16|snorm8; unset (auto): the pack's recommendation
    gl::GlReconstructPath path = gl::GlReconstructPath::Fragment; // --path fragment|compute
};

// Parses argv. Returns nullopt after printing help (--help); throws Error with one line naming
// the bad option.
std::optional<PlayerOptions> parsePlayerOptions(int argc, char** argv);

} // namespace eigenpack::desktop
