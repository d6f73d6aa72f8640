// The scene of tests/data/golden-render.u16: a few Gaussian blobs, a threshold transfer function
// and three views, built from this header alone so that the ray caster of an old commit
// (tests/data/make-golden-render.sh) and today's test (tests/renderer/RayCaster_test.cpp,
// RayCaster.MatchesTheGoldenRenderOfTheOldPath) render the same thing.
// Uses only what every ray caster since the first has: Volume, TransferFunction, RenderSettings,
// orbitCamera.
#pragma once

#include "eigenpack/renderer/RayCaster.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace eigenpack::golden {

constexpr int kImageSize = 48; // square views, 3 of them, RGBA
constexpr int kViews = 3;

// n^3 blobs in [0, 1]; quantised: the values rounded to k / 255 and typed as an 8-bit volume
// under the window [0, 255] (what loading an 8-bit file gives).
inline Volume renderSceneVolume(bool quantised) {
    const int n = 40;
    Volume v;
    v.dims = {n, n, n};
    v.spacing = {1, 1, 1};
    v.data.assign(v.voxelCount(), 0.0f);
    v.name = "golden-blobs";
    const float centres[3][3] = {{-0.2f, -0.15f, 0.1f}, {0.18f, 0.2f, -0.1f}, {0.1f, -0.2f, -0.2f}};
    const float widths[3] = {0.08f, 0.06f, 0.05f};
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const float p[3] = {(float(i) + 0.5f) / float(n) - 0.5f, (float(j) + 0.5f) / float(n) - 0.5f,
                                    (float(k) + 0.5f) / float(n) - 0.5f};
                double val = 0;
                for (int b = 0; b < 3; ++b) {
                    double d2 = 0;
                    for (int a = 0; a < 3; ++a)
                        d2 += double(p[a] - centres[b][a]) * double(p[a] - centres[b][a]);
                    val += std::exp(-d2 / (2.0 * double(widths[b]) * double(widths[b])));
                }
                val = std::min(val, 1.0);
                if (quantised) val = std::nearbyint(val * 255.0) * (1.0 / 255.0);
                v.data[(size_t(k) * n + size_t(j)) * n + size_t(i)] = float(val);
            }
    if (quantised) {
        v.sourceType = VoxelType::UInt8;
        v.window = {0.0, 255.0};
        v.sourceRange = {0.0, 255.0};
    }
    return v;
}

inline TransferFunction renderSceneTf() {
    return TransferFunction({{0.0f, 0, 0, 0, 0},
                             {0.3f, 0.2f, 0.4f, 0.9f, 0},
                             {0.6f, 0.9f, 0.6f, 0.3f, 0.3f},
                             {1.0f, 1.0f, 1.0f, 1.0f, 0.6f}},
                            1.0f / 40.0f);
}

struct RenderSceneView {
    bool quantised;
    RenderSettings settings;
    Camera camera;
};

// View 0: floats, perspective; 1: the 8-bit volume, orthographic, jitter; 2: floats, shading.
inline RenderSceneView renderSceneView(int view, const Volume& volume) {
    RenderSceneView out{view == 1, RenderSettings{}, Camera{}};
    out.settings.stepVoxels = 0.5f;
    if (view == 0) out.camera = orbitCamera(30, 20, volume.boundingRadius(), Projection::Perspective);
    if (view == 1) {
        out.settings.jitter = true;
        out.camera = orbitCamera(200, -35, volume.boundingRadius(), Projection::Orthographic);
    }
    if (view == 2) {
        out.settings.shading = true;
        out.camera = orbitCamera(120, 50, volume.boundingRadius(), Projection::Perspective);
    }
    return out;
}

} // namespace eigenpack::golden
