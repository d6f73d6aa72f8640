#include "ConformanceBackends.h"

#include "eigenpack/player/CpuSimdReconstructor.h"

#ifdef EIGENPACK_HAVE_OPENCL
#include "eigenpack/opencl/OpenClReconstructor.h"
#endif
#ifdef EIGENPACK_HAVE_GL_HEADLESS
#include "eigenpack/player/Error.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/gl/GlHeadlessContext.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <chrono>
#endif

namespace eigenpack::test {

namespace {

ConformanceBackend cpu(const char* name, CpuIsa isa) {
    return {name,
            [isa] {
                return cpuIsaSupported(isa) ? std::string()
                                            : std::string(cpuIsaName(isa)) + " not on this CPU";
            },
            // Two threads: the block split between threads is part of what is tested.
            [isa](const RuntimePack& pack) { return std::make_unique<CpuSimdReconstructor>(pack, 2, isa); }};
}

#ifdef EIGENPACK_HAVE_GL_HEADLESS
// The GL player's path on a headless context (EGL; llvmpipe here): the pack's GpuLayout with fp16
// textures, one view's coefficients uploaded, the fragment or compute pass, the RGBA8 output read
// back -- what eigenpack-player and the web page do per view change.
class GlConformanceBackend final : public ReconstructionBackend {
  public:
    GlConformanceBackend(const RuntimePack& pack, gl::GlReconstructPath path, GpuBasisFormat format)
        : ReconstructionBackend(pack.imageWidth, pack.imageHeight), mPack(pack), mPath(path),
          mLayout(buildGpuLayout(pack, format)), mGpu(mLayout),
          mCoefficients(mLayout.coefficients.texels() * size_t(mLayout.coefficientChannels), 0.0f) {
        if (path == gl::GlReconstructPath::Compute && !mGpu.computeAvailable())
            throw Error("gl conformance: no compute shaders on this context");
    }
    std::string name() const override {
        return mPath == gl::GlReconstructPath::Compute ? "gl-compute" : "gl";
    }
    void reconstructRgba8(int view, uint8_t* out) override {
        checkView(mPack, view);
        mLayout.fillCoefficients(std::span<const float>(mPack.viewScores(view), mPack.scoresPerView),
                                 mCoefficients);
        mGpu.uploadCoefficients(std::span<const float>(mCoefficients.data(), mLayout.coefficientFloats()));
        mGpu.reconstruct(mPath);
        const std::vector<uint8_t> image = mGpu.readOutput();
        std::copy(image.begin(), image.end(), out);
    }
    void reconstruct(int view, float* out) override {
        std::vector<uint8_t> image(size_t(width()) * size_t(height()) * 4);
        reconstructRgba8(view, image.data());
        for (size_t i = 0; i < image.size(); ++i)
            out[i] = float(image[i]) / 255.0f;
    }
    double timeFrames(int firstView, int frames, OutputFormat) override {
        std::vector<uint8_t> image(size_t(width()) * size_t(height()) * 4);
        const auto start = std::chrono::steady_clock::now();
        for (int f = 0; f < frames; ++f)
            reconstructRgba8((firstView + f) % mPack.viewCount, image.data());
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

  private:
    const RuntimePack& mPack;
    gl::GlReconstructPath mPath;
    GpuLayout mLayout;
    gl::GlReconstructor mGpu;
    std::vector<float> mCoefficients;
};

// One headless context for the process (made on first use, current on the test thread).
gl::GlHeadlessContext* glContext(std::string* why) {
    static std::string failure;
    static std::unique_ptr<gl::GlHeadlessContext> context = [] {
        try {
            return std::make_unique<gl::GlHeadlessContext>("auto");
        } catch (const std::exception& e) {
            failure = e.what();
            return std::unique_ptr<gl::GlHeadlessContext>();
        }
    }();
    if (why) *why = failure;
    return context.get();
}

ConformanceBackend glBackend(const char* name, gl::GlReconstructPath path,
                             GpuBasisFormat format = GpuBasisFormat::Float16) {
    ConformanceBackend b{name,
                         [path] {
                             std::string why;
                             gl::GlHeadlessContext* c = glContext(&why);
                             if (!c) return "no headless GL context: " + why;
                             if (path == gl::GlReconstructPath::Compute && c->version() < 43)
                                 return std::string("no GL 4.3 compute shaders");
                             return std::string();
                         },
                         [path, format](const RuntimePack& pack) {
                             glContext(nullptr);
                             return std::make_unique<GlConformanceBackend>(pack, path, format);
                         }};
    b.floatOutput = false;
    b.fp16Always = true;
    // Nibble4 stores integer-level rows exactly and the others (means, float bases) at 127
    // levels of max|row|, as Snorm8 would; measured worst: 1 on the golden and synthetic packs,
    // 2 on the six shared-volume 3 MB packs (docs/player.md).
    if (isNibbleFormat(format)) b.rgba8Tolerance = 2;
    return b;
}
#endif

} // namespace

const std::vector<ConformanceBackend>& conformanceBackends() {
    static const std::vector<ConformanceBackend> backends = [] {
        std::vector<ConformanceBackend> b;
        b.push_back(cpu("cpu_scalar", CpuIsa::Scalar));
        b.push_back(cpu("cpu_avx2", CpuIsa::Avx2));
        b.push_back(cpu("cpu_avx512", CpuIsa::Avx512));
#ifdef EIGENPACK_HAVE_OPENCL
        b.push_back({"opencl",
                     [] { return openClAvailable() ? std::string() : std::string("no OpenCL device"); },
                     [](const RuntimePack& pack) { return std::make_unique<OpenClReconstructor>(pack); }});
#endif
#ifdef EIGENPACK_HAVE_GL_HEADLESS
        b.push_back(glBackend("gl_fragment", gl::GlReconstructPath::Fragment));
        b.push_back(glBackend("gl_compute", gl::GlReconstructPath::Compute));
        b.push_back(
            glBackend("gl_fragment_nibble4", gl::GlReconstructPath::Fragment, GpuBasisFormat::Nibble4));
        b.push_back(
            glBackend("gl_fragment_nibble4w", gl::GlReconstructPath::Fragment, GpuBasisFormat::Nibble4Wide));
#endif
        return b;
    }();
    return backends;
}

} // namespace eigenpack::test
