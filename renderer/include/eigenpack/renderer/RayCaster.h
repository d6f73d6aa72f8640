// CPU ray caster: emission-absorption, front-to-back, trilinear, with min-max brick empty-space
// skipping, early ray termination, optional jitter and optional headlight Blinn-Phong shading.
// The per-ray code lives in RayCasterShared.h (host/device: marchRay, what the CUDA caster runs);
// the CPU marches with a reorganised loop over the same helpers (renderer/src/RayMarchCpu.h: a
// brick walk, 16 samples per AVX-512 step) that gives marchRay's image bit for bit. This class owns
// the lookup table, the padded volume copy (floats, or the integer levels of 8- / 16-bit data) and
// the brick tables, and spreads 16x16 pixel tiles over std::threads.
// Output is bit-identical for any thread count and with skipping on or off.
// Units: world units (longest volume side = 1, box centred at the origin, see Volume.h).
// Opacity: see TransferFunction.h (power-law correction to the sample spacing).
#pragma once

#include "eigenpack/core/Camera.h"
#include "eigenpack/player/Image.h"
#include "eigenpack/renderer/RayCasterShared.h"
#include "eigenpack/renderer/TransferFunction.h"
#include "eigenpack/renderer/Volume.h"

#include <cstdint>
#include <vector>

namespace eigenpack {

struct RenderSettings {
    float stepVoxels = 0.5f;        // sample spacing in units of the smallest voxel side; > 0
    bool emptySpaceSkipping = true; // bit-identical output either way
    bool earlyTermination =
        true; // stop once alpha >= terminationAlpha (unshaded: changes a channel by <= 1 - terminationAlpha)
    float terminationAlpha = 0.995f;
    bool jitter = false;     // per-pixel offset of the samples inside their segments (0.5 = midpoint without)
    uint32_t jitterSeed = 1; // jitter is a pure function of (pixel, seed)
    bool shading = false;    // Blinn-Phong, headlight, gradient by central differences
    float ambient = 0.3f;
    float diffuse = 0.7f;
    float specular = 0.2f;
    float shininess = 32.0f;
    int brickSize = 8; // min-max brick side in voxels; 1 .. 1024
    int threads = 0;   // 0 = all cores
    // March every ray with RayCasterShared.h's marchRay (the reference, what the CUDA caster
    // runs) instead of the CPU's reorganised loop: the same image and counts bit for bit, slower.
    // For tests.
    bool referenceMarch = false;
};

struct RenderStats {
    uint64_t rays = 0;    // rays that hit the volume box
    uint64_t samples = 0; // trilinear samples taken (those in skipped bricks are not counted)
    uint64_t brickLookups =
        0;              // occupancy lookups of empty-space skipping (one per brick a ray enters, or fewer)
    double seconds = 0; // wall time of render() / renderRows()
};

class RayCaster {
  public:
    // Number of entries of the transfer-function lookup table (nearest-entry lookup).
    static constexpr int kLutSize = 4096;

    // Keeps a reference to `volume` (it must outlive the ray caster and not change) and a padded
    // copy of its samples (one replicated voxel per side, so the inner loop needs no clamping);
    // copies the transfer function. Throws Error on an empty / inconsistent volume or invalid settings.
    RayCaster(const Volume& volume, const TransferFunction& tf, const RenderSettings& settings);

    // Premultiplied RGBA, top row first. Throws Error for a non-positive image size.
    ImageRGBA render(const Camera& camera, int width, int height, RenderStats* stats = nullptr) const;
    // Rows [firstRow, firstRow + rowCount) of the width x height render, as a width x rowCount image:
    // bit-identical to those rows of render() (every pixel is a pure function of its ray and, with
    // jitter, of its position in the whole image). For streaming bakes that never hold a whole view
    // set. Throws Error for a non-positive image size or rows outside the image.
    ImageRGBA renderRows(const Camera& camera, int width, int height, int firstRow, int rowCount,
                         RenderStats* stats = nullptr) const;

    // Rebuilds the lookup table and the brick occupancy (the brick min / max stay).
    void setTransferFunction(const TransferFunction& tf);

    const RenderSettings& settings() const { return mSettings; }
    const TransferFunction& transferFunction() const { return mTf; }
    // World-space distance between samples: stepVoxels times the smallest voxel side.
    float stepWorld() const { return mStep; }
    // Fraction of bricks the current transfer function marks empty (0..1).
    double emptyBrickFraction() const;

    // The per-ray views of this caster's tables (RayCasterShared.h) that renderRows marches
    // through, pointing into its buffers: valid while the caster lives and keeps its transfer
    // function. A device caster (renderer/cuda) copies the buffers below and repoints them.
    struct SharedViews {
        VolumeView volume;
        BrickView bricks;
        TfLut lut;
        MarchParams march;
    };
    SharedViews sharedViews() const;
    // Element counts of the buffers the views point into: padded voxels (of volume.data,
    // volume.levels or volume.levels8, whichever is set), bricks.skip,
    // bricks.brickOf[axis], lut.rgba (floats).
    size_t paddedVoxelCount() const { return mPaddedCount; }
    size_t brickCount() const { return mBrickSkip.size(); }
    size_t brickOfCount(int axis) const { return mBrickOf[axis].size(); }
    size_t lutFloatCount() const { return mLut.size(); }

  private:
    void buildLut();
    void buildOccupancy();

    const Volume& mVolume;
    TransferFunction mTf;
    RenderSettings mSettings;
    float mStep = 0;
    int mBrickCounts[3] = {0, 0, 0};
    // The volume with one replicated edge voxel per side, one of three ways (VolumeView): floats,
    // or the integer levels of a quantised volume, 16- or 8-bit.
    size_t mPaddedCount = 0;
    std::vector<float> mPadded;
    std::vector<uint16_t> mLevels;
    std::vector<uint8_t> mLevels8; // paddedVoxelCount + 4 (VolumeView::levels8)
    float mLevelScale = 0;
    std::vector<int> mBrickOf[3];              // per axis: padded trilinear corner -> brick coordinate
    std::vector<float> mLut;                   // kLutSize * 4, premultiplied per-step colour + opacity
    int mVisibleFirst = -1, mVisibleLast = -1; // TfLut::visibleFirst / visibleLast
    std::vector<float> mBrickMin, mBrickMax;
    std::vector<uint8_t> mBrickSkip; // chessboard distance to the nearest non-empty brick (BrickView)
};

} // namespace eigenpack
