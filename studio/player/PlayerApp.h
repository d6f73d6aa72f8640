// The desktop player: a pack (PlayerPack, scores decoded per view change), its GPU textures
// (GpuLayout -> GlReconstructor), the scene (ground, camera-facing quad), the HUD, and the three
// modes: interactive, --screenshot, --bench.
#pragma once

#include "FrameStats.h"
#include "PlayerHud.h"
#include "PlayerOptions.h"
#include "PlayerWindow.h"
#include "ReferenceViews.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/PlayerPack.h"
#include "eigenpack/player/gl/GlBillboard.h"
#include "eigenpack/player/gl/GlReconstructor.h"
#include "eigenpack/player/gl/GlTimer.h"
#include "eigenpack/player/gl/OrbitCamera.h"

#include <memory>
#include <vector>

namespace eigenpack::desktop {

class PlayerApp {
  public:
    // Opens the window and the pack, uploads the textures. Throws Error (bad pack, no display).
    explicit PlayerApp(const PlayerOptions& options);
    ~PlayerApp();
    // Runs the mode the options ask for; returns the process exit code.
    int run();

  private:
    void updateScores();
    void handleInput();
    void renderFrame(bool withHud);
    void writeScreenshot() const;
    int runInteractive();
    int runBench();
    int runQuality(); // PlayerQuality.cpp
    size_t cpuBytes() const;

    PlayerOptions mOptions;
    PlayerPack mPack;
    PlayerWindow mWindow;                             // before every GL object: it owns the context
    GpuBasisFormat mFormat = GpuBasisFormat::Float16; // --format, or the pack's recommendation
    GpuLayout mLayout;                                // texel data released after upload
    std::unique_ptr<gl::GlReconstructor> mGpu;
    std::unique_ptr<gl::GlBillboard> mBillboard;
    std::unique_ptr<gl::GlGround> mGround;
    std::unique_ptr<gl::GlTimer> mFrameTimer, mReconstructTimer;
    std::unique_ptr<ReferenceViews> mReference;
    gl::OrbitCamera mCamera;
    PlayerHud mHud;
    HudFigures mFigures;

    std::vector<float> mScores, mCoefficients;
    bool mScoresValid = false;
    float mScoredAzimuth = 0, mScoredElevation = 0;
    BlendMode mScoredBlend = BlendMode::Bilinear;
    int mNearestView = 0;
    double mLastFrameStart = 0;
    bool mDrawHud = true;
};

} // namespace eigenpack::desktop
