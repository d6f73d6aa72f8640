// eigenpack_gl_bench: headless GL reconstruction benchmark (EGL, no window, no GLFW), the GL
// counterpart of cuda_bench (bench/cuda/CudaBench.cpp) on the same synthetic pack:
// syntheticPackModel(W, H, cell, k, JointRgba, 16 views, seed 1) -> buildRuntimePack(fp16) ->
// buildGpuLayout(fp16 | snorm8 | nibble4) -> GlReconstructor. One JSON object per line.
//
// usage: eigenpack_gl_bench [--size W H] [--cell C] [--k K] [--views V] [--seconds S] [--quick]
//                           [--platform auto|device|surfaceless|default] [--formats fp16,snorm8,nibble4]
//                           [--paths fragment,compute]
//
// Per format and pass it first checks one reconstruction against the CPU float reference
// (reconstructFromScores; <= 2/255 per RGBA8 channel for fp16, 3/255 for snorm8 and nibble4), then times:
//   ms_per_frame            best batch of back-to-back passes (coefficients resident, as
//                           cuda_bench's timeFrames), GL_TIMESTAMP queries around the batch
//   median_ms_per_frame     the median batch
//   isolated_ms_median      one pass between its own timestamp pair, pipeline drained each time
//   upload_ms_per_frame     batches where every frame first uploads another view's coefficients
//                           (the player's per-view-change work on the GPU side)
//   wall_ms_per_frame       host clock over a batch, glFinish on both ends (CPU submission included)
// Exit status: 0, 1 on an error, 2 when a pass is outside its tolerance.
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/RuntimePack.h"
#include "eigenpack/player/gl/GlApi.h"
#include "eigenpack/player/gl/GlHeadlessContext.h"
#include "eigenpack/player/gl/GlReconstructor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

using namespace eigenpack;

namespace {

std::string hex(unsigned v) {
    char text[16];
    std::snprintf(text, sizeof text, "0x%x", v);
    return text;
}

std::string jsonEscape(const char* s) {
    std::string out;
    for (const char* p = s ? s : ""; *p; ++p) {
        if (*p == '"' || *p == '\\') out += '\\';
        if (static_cast<unsigned char>(*p) >= 0x20) out += *p;
    }
    return out;
}

struct Options {
    int width = 720, height = 720, cell = 10, k = 13, views = 16;
    double seconds = 1.0;
    std::string platform = "auto";
    std::vector<GpuBasisFormat> formats{GpuBasisFormat::Float16, GpuBasisFormat::Snorm8,
                                        GpuBasisFormat::Nibble4};
    std::vector<gl::GlReconstructPath> paths{gl::GlReconstructPath::Fragment, gl::GlReconstructPath::Compute};
};

std::vector<std::string> splitList(const char* s) {
    std::vector<std::string> out;
    std::string cur;
    for (const char* p = s;; ++p) {
        if (*p == ',' || *p == '\0') {
            if (!cur.empty()) out.push_back(cur);
            cur.clear();
            if (*p == '\0') break;
        } else {
            cur += *p;
        }
    }
    return out;
}

Options parseOptions(int argc, char** argv) {
    Options o;
    auto need = [&](int i, int n) {
        if (i + n >= argc)
            throw Error(std::string("gl bench: ") + argv[i] + " needs " + std::to_string(n) + " value(s)");
    };
    for (int i = 1; i < argc; ++i) {
        const std::string_view a = argv[i];
        if (a == "--size") {
            need(i, 2);
            o.width = std::atoi(argv[i + 1]);
            o.height = std::atoi(argv[i + 2]);
            i += 2;
        } else if (a == "--cell") {
            need(i, 1);
            o.cell = std::atoi(argv[++i]);
        } else if (a == "--k") {
            need(i, 1);
            o.k = std::atoi(argv[++i]);
        } else if (a == "--views") {
            need(i, 1);
            o.views = std::atoi(argv[++i]);
        } else if (a == "--seconds") {
            need(i, 1);
            o.seconds = std::atof(argv[++i]);
        } else if (a == "--quick") {
            o.seconds = 0.2;
        } else if (a == "--platform") {
            need(i, 1);
            o.platform = argv[++i];
        } else if (a == "--formats") {
            need(i, 1);
            o.formats.clear();
            for (const std::string& f : splitList(argv[++i])) {
                GpuBasisFormat format{};
                if (!parseGpuBasisFormat(f, format)) throw Error("gl bench: unknown format " + f);
                o.formats.push_back(format);
            }
        } else if (a == "--paths") {
            need(i, 1);
            o.paths.clear();
            for (const std::string& p : splitList(argv[++i])) {
                if (p == "fragment")
                    o.paths.push_back(gl::GlReconstructPath::Fragment);
                else if (p == "compute")
                    o.paths.push_back(gl::GlReconstructPath::Compute);
                else
                    throw Error("gl bench: unknown path " + p);
            }
        } else {
            throw Error(
                "gl bench: unknown argument " + std::string(a) +
                " (--size W H, --cell, --k, --views, --seconds, --quick, --platform, --formats, --paths)");
        }
    }
    if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384 || o.cell < 1 || o.k < 0 ||
        o.views < 1 || !(o.seconds > 0))
        throw Error("gl bench: sizes, cell, views and seconds must be positive and k >= 0");
    return o;
}

uint8_t toByte(float v) {
    return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct PassResult {
    int maxDiff = 0;
    int brightest = 0;
    int frames = 0;
    int batch = 0;
    double bestMs = 0, medianMs = 0, isolatedMs = 0, uploadMs = 0, wallMs = 0;
};

// A pair of GL_TIMESTAMP queries (glQueryCounter). The bench keeps its own pair rather than
// gl::GlTimer, whose constructor generates kRing query names for its 2 * kRing slots (slots 2 and 3
// use query name 0: GL_INVALID_OPERATION, and a result of 0 ms every other measurement).
class TimestampPair {
  public:
    TimestampPair() { glGenQueries(2, mQueries); }
    TimestampPair(const TimestampPair&) = delete;
    TimestampPair& operator=(const TimestampPair&) = delete;
    ~TimestampPair() { glDeleteQueries(2, mQueries); }
    void begin() { glQueryCounter(mQueries[0], GL_TIMESTAMP); }
    void end() { glQueryCounter(mQueries[1], GL_TIMESTAMP); }
    // Milliseconds between begin and end, waiting for the GPU.
    double waitMs() const {
        GLuint64 a = 0, b = 0;
        glGetQueryObjectui64v(mQueries[0], GL_QUERY_RESULT, &a);
        glGetQueryObjectui64v(mQueries[1], GL_QUERY_RESULT, &b);
        return b > a ? double(b - a) * 1e-6 : 0.0;
    }

  private:
    GLuint mQueries[2] = {0, 0};
};

// Times `batch` frames between one pair of timestamps; upload: each frame first uploads the next
// view's coefficients.
double timeBatch(gl::GlReconstructor& gpu, TimestampPair& timer, gl::GlReconstructPath path, int batch,
                 const std::vector<std::vector<float>>* upload, int& view) {
    timer.begin();
    for (int f = 0; f < batch; ++f) {
        if (upload) {
            gpu.uploadCoefficients((*upload)[size_t(view)]);
            view = (view + 1) % int(upload->size());
        }
        gpu.reconstruct(path);
    }
    timer.end();
    return timer.waitMs();
}

PassResult runPass(const Options& o, const PackModel& model, gl::GlReconstructor& gpu,
                   const std::vector<std::vector<float>>& coefficients, gl::GlReconstructPath path,
                   const std::vector<float>& scores0) {
    PassResult r;
    // Correctness first: view 0 against the CPU float reference.
    gpu.uploadCoefficients(coefficients[0]);
    std::vector<uint8_t> poison(size_t(gpu.width()) * size_t(gpu.height()) * 4, 0x5a);
    glBindTexture(GL_TEXTURE_2D, gpu.outputTexture());
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, gpu.width(), gpu.height(), GL_RGBA, GL_UNSIGNED_BYTE,
                    poison.data());
    gpu.reconstruct(path);
    const std::vector<uint8_t> got = gpu.readOutput();
    ImageRGBA ref;
    reconstructFromScores(model, scores0, ref);
    for (size_t i = 0; i < ref.rgba.size() && i < got.size(); ++i) {
        r.maxDiff = std::max(r.maxDiff, std::abs(int(got[i]) - int(toByte(ref.rgba[i]))));
        r.brightest = std::max(r.brightest, int(got[i]));
    }

    TimestampPair timer;
    int view = 0;
    for (int i = 0; i < 20; ++i)
        gpu.reconstruct(path); // warm-up
    glFinish();
    timeBatch(gpu, timer, path, 3, nullptr, view);
    // The probe takes the larger of GPU and host time, so a driver whose timestamps miss the work
    // (llvmpipe) does not make huge batches.
    const auto p0 = std::chrono::steady_clock::now();
    const double probeGpu = timeBatch(gpu, timer, path, 5, nullptr, view) / 5.0;
    glFinish();
    const double probeWall =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - p0).count() / 5.0;
    const double probe = std::max(probeGpu, probeWall);
    // About 50 ms of frames a batch, as cuda_bench's benchBackend.
    r.batch = std::clamp(int(50.0 / std::max(probe, 1e-4)), 5, 20000);
    std::vector<double> perFrame;
    double total = 0;
    while (total < o.seconds * 1e3 || perFrame.size() < 3) {
        const double ms = timeBatch(gpu, timer, path, r.batch, nullptr, view);
        perFrame.push_back(ms / r.batch);
        total += ms;
        r.frames += r.batch;
    }
    r.bestMs = *std::min_element(perFrame.begin(), perFrame.end());
    r.medianMs = median(perFrame);

    // One pass between its own timestamps, the pipeline drained in between.
    std::vector<double> isolated;
    const int isolatedCount = std::clamp(int(0.2 * o.seconds * 1e3 / std::max(probe, 1e-4)), 5, 200);
    for (int i = 0; i < isolatedCount; ++i)
        isolated.push_back(timeBatch(gpu, timer, path, 1, nullptr, view));
    r.isolatedMs = median(isolated);

    // Every frame another view's coefficients first.
    std::vector<double> upload;
    total = 0;
    while (total < 0.3 * o.seconds * 1e3 || upload.size() < 3) {
        const double ms = timeBatch(gpu, timer, path, r.batch, &coefficients, view);
        upload.push_back(ms / r.batch);
        total += ms;
    }
    r.uploadMs = median(upload);

    // Host clock, CPU submission included.
    std::vector<double> wall;
    for (int rep = 0; rep < 3; ++rep) {
        glFinish();
        const auto t0 = std::chrono::steady_clock::now();
        for (int f = 0; f < r.batch; ++f)
            gpu.reconstruct(path);
        glFinish();
        const auto t1 = std::chrono::steady_clock::now();
        wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count() / r.batch);
    }
    r.wallMs = median(wall);
    return r;
}

} // namespace

int main(int argc, char** argv) {
    try {
        const Options o = parseOptions(argc, argv);
        gl::GlHeadlessContext context(o.platform);
        const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
        std::printf(
            "{\"backend\":\"gl-context\",\"platform\":\"%s\",\"egl_vendor\":\"%s\",\"surfaceless\":%s,"
            "\"renderer\":\"%s\",\"gl_version\":\"%s\"}\n",
            jsonEscape(context.platform().c_str()).c_str(), jsonEscape(context.vendor()).c_str(),
            context.surfaceless() ? "true" : "false", jsonEscape(renderer).c_str(),
            jsonEscape(version).c_str());
        std::fflush(stdout);

        // cuda_bench's headline pack: the same function, sizes, views and seed.
        const PackModel model =
            syntheticPackModel(o.width, o.height, o.cell, o.k, ChannelMode::JointRgba, o.views);
        const RuntimePack runtime = buildRuntimePack(model, StorageType::Float16);
        const std::vector<float> scores0(runtime.viewScores(0),
                                         runtime.viewScores(0) + runtime.scoresPerView);
        bool allWithin = true;
        for (GpuBasisFormat format : o.formats) {
            GpuLayout layout = buildGpuLayout(runtime, format);
            std::vector<std::vector<float>> coefficients;
            for (int v = 0; v < runtime.viewCount; ++v)
                coefficients.push_back(layout.coefficientsFor(
                    std::span<const float>(runtime.viewScores(v), size_t(runtime.scoresPerView))));
            gl::GlReconstructor gpu(layout);
            layout.releaseBasisTexels();
            const int tolerance = format == GpuBasisFormat::Float16 ? 2 : 3;
            for (gl::GlReconstructPath path : o.paths) {
                const char* pathName = path == gl::GlReconstructPath::Fragment ? "fragment" : "compute";
                if (path == gl::GlReconstructPath::Compute && !gpu.computeAvailable()) {
                    std::printf("{\"backend\":\"gl-compute\",\"skipped\":\"no GL 4.3 context\"}\n");
                    continue;
                }
                const PassResult r = runPass(o, model, gpu, coefficients, path, scores0);
                const bool within = r.maxDiff <= tolerance && r.brightest > 64;
                allWithin = allWithin && within;
                const size_t bytes = layout.bytesPerFrame();
                std::printf(
                    "{\"backend\":\"gl-%s\",\"width\":%d,\"height\":%d,\"cell\":%d,\"k\":%d,\"storage\":\"%"
                    "s\","
                    "\"output\":\"rgba8\",\"frames\":%d,\"batch\":%d,\"fps\":%.3f,\"ms_per_frame\":%.6f,"
                    "\"median_ms_per_frame\":%.6f,\"isolated_ms_median\":%.6f,\"upload_ms_per_frame\":%.6f,"
                    "\"wall_ms_per_frame\":%.6f,\"bytes_per_frame\":%zu,\"runtime_bytes_per_frame\":%zu,"
                    "\"effective_gbs\":%.2f,\"gpu_bytes\":%zu,\"max_diff_255\":%d,\"tolerance_255\":%d,"
                    "\"within\":%s,\"renderer\":\"%s\"}\n",
                    pathName, o.width, o.height, o.cell, o.k, std::string(gpuBasisFormatName(format)).c_str(),
                    r.frames, r.batch, 1e3 / r.bestMs, r.bestMs, r.medianMs, r.isolatedMs, r.uploadMs,
                    r.wallMs, bytes, runtime.bytesPerFrame(), double(bytes) / (r.bestMs * 1e-3) / 1e9,
                    gpu.gpuBytes(), r.maxDiff, tolerance, within ? "true" : "false",
                    jsonEscape(renderer).c_str());
                std::fflush(stdout);
            }
        }
        const GLenum e = glGetError();
        if (e != GL_NO_ERROR) throw Error("gl bench: GL error " + hex(unsigned(e)) + " after the runs");
        return allWithin ? 0 : 2;
    } catch (const std::exception& e) {
        std::printf("{\"error\":\"%s\"}\n", jsonEscape(e.what()).c_str());
        return 1;
    }
}
