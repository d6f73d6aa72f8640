// The common face of the fast reconstructors (CPU SIMD, OpenCL, CUDA), selectable at run time.
// Every backend reconstructs a view of a RuntimePack it was built from (the pack is copied to
// the device, or referenced on the CPU: it must outlive the backend) into a host image:
//  - float: RGBA, premultiplied, linear, unclamped, width * height * 4 floats row-major, top
//    row first (the reference reconstructView's values);
//  - RGBA8: the same values in linear (not sRGB) unorm8: round(clamp(v, 0, 1) * 255).
// Outputs agree with the reference reconstructView to fp tolerance (fp32 accumulation; the
// order of the sum differs) and, for RGBA8, within one code value.
#pragma once

#include "eigenpack/player/Image.h"
#include "eigenpack/player/RuntimePack.h"

#include <cstdint>
#include <string>

namespace eigenpack {

enum class OutputFormat { Float32, Rgba8 };

class ReconstructionBackend {
  public:
    ReconstructionBackend(int width, int height) : mWidth(width), mHeight(height) {}
    virtual ~ReconstructionBackend() = default;
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    // "cpu-avx512", "opencl", "cuda", ...
    virtual std::string name() const = 0;
    // Reconstructs `view` (0 <= view < pack.viewCount) into host memory; throws Error for a
    // view out of range. out holds width * height * 4 values.
    virtual void reconstruct(int view, float* out) = 0;
    virtual void reconstructRgba8(int view, uint8_t* out) = 0;
    // Throughput: reconstructs `frames` views (cycling from firstView) back to back and returns
    // the wall seconds, synchronised at the end. GPU backends keep the frames on the device
    // (no per-frame download); the CPU backend writes them into a host buffer.
    virtual double timeFrames(int firstView, int frames, OutputFormat format) = 0;

    // Into an image, resized to the pack's size (its buffer reused when the size matches).
    void reconstruct(int view, ImageRGBA& out);

  private:
    int mWidth, mHeight;
};

// The pack's view check, shared by the backends.
void checkView(const RuntimePack& pack, int view);

} // namespace eigenpack
