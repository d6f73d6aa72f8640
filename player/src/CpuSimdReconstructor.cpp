// Fast CPU reconstruction: x = mean + sum_j s_j * basis_j per block (the PCA reconstruction
// x ~ mu + W^T s), tile by tile over the RuntimePack's tile-major basis. The kernels are memory
// bound (one fp16 multiply-add per basis element), so everything is about streaming the basis
// once, in order, on all cores, and keeping enough independent FMAs in flight.
#include "eigenpack/player/CpuSimdReconstructor.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/Half.h"

// x86 SIMD kernels where the compiler targets x86; elsewhere (ARM phones, WebAssembly) the scalar
// kernels only, and cpuIsaSupported says so.
#if defined(__x86_64__) || defined(__i386__)
#define EP_X86_SIMD 1
#include <immintrin.h>
#else
#define EP_X86_SIMD 0
#endif

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace eigenpack {

namespace {

constexpr int kGroup = 4; // tiles accumulated together: 4 independent FMA chains hide the latency

// ---- scalar ---------------------------------------------------------------------------------

template <typename Basis> float loadScalar(const Basis* p) {
    if constexpr (std::is_same_v<Basis, uint16_t>)
        return halfToFloat(*p);
    else
        return *p;
}

// basis: a block's tiles, each (k + 1) rows of kTileWidth (row 0 the mean); s: k scores.
template <typename Basis>
void tilesScalar(const Basis* basis, const float* s, int k, int tiles, float* values) {
    for (int t = 0; t < tiles; ++t) {
        float acc[kTileWidth];
        const Basis* b = basis + size_t(t) * size_t(k + 1) * kTileWidth;
        for (int l = 0; l < kTileWidth; ++l)
            acc[l] = loadScalar(b + l);
        for (int j = 0; j < k; ++j)
            for (int l = 0; l < kTileWidth; ++l)
                acc[l] += s[j] * loadScalar(b + (j + 1) * kTileWidth + l);
        std::memcpy(values + t * kTileWidth, acc, sizeof acc);
    }
}

inline uint8_t toUnorm8(float v) {
    v = v > 0.0f ? v : 0.0f; // NaN -> 0
    v = v < 1.0f ? v : 1.0f;
    return uint8_t(int(v * 255.0f + 0.5f));
}

void toRgba8Scalar(const float* v, uint8_t* out, int n) {
    for (int i = 0; i < n; ++i)
        out[i] = toUnorm8(v[i]);
}

#if EP_X86_SIMD
// ---- AVX2 + F16C + FMA ----------------------------------------------------------------------

#define EP_AVX2 __attribute__((target("avx2,f16c,fma")))

EP_AVX2 inline void load16(const uint16_t* p, __m256& lo, __m256& hi) {
    lo = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
    hi = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 8)));
}
EP_AVX2 inline void load16(const float* p, __m256& lo, __m256& hi) {
    lo = _mm256_loadu_ps(p);
    hi = _mm256_loadu_ps(p + 8);
}

template <typename Basis>
EP_AVX2 void tilesAvx2(const Basis* basis, const float* s, int k, int tiles, float* values) {
    const size_t stride = size_t(k + 1) * kTileWidth;
    int t = 0;
    for (; t + kGroup <= tiles; t += kGroup) {
        __m256 lo[kGroup], hi[kGroup];
        const Basis* b = basis + size_t(t) * stride;
        for (int q = 0; q < kGroup; ++q)
            load16(b + q * stride, lo[q], hi[q]);
        b += kTileWidth;
        for (int j = 0; j < k; ++j) {
            const __m256 sj = _mm256_set1_ps(s[j]);
            for (int q = 0; q < kGroup; ++q) {
                __m256 bl, bh;
                load16(b + q * stride + size_t(j) * kTileWidth, bl, bh);
                lo[q] = _mm256_fmadd_ps(bl, sj, lo[q]);
                hi[q] = _mm256_fmadd_ps(bh, sj, hi[q]);
            }
        }
        for (int q = 0; q < kGroup; ++q) {
            _mm256_storeu_ps(values + (t + q) * kTileWidth, lo[q]);
            _mm256_storeu_ps(values + (t + q) * kTileWidth + 8, hi[q]);
        }
    }
    for (; t < tiles; ++t) {
        __m256 lo, hi;
        const Basis* b = basis + size_t(t) * stride;
        load16(b, lo, hi);
        b += kTileWidth;
        for (int j = 0; j < k; ++j) {
            const __m256 sj = _mm256_set1_ps(s[j]);
            __m256 bl, bh;
            load16(b + size_t(j) * kTileWidth, bl, bh);
            lo = _mm256_fmadd_ps(bl, sj, lo);
            hi = _mm256_fmadd_ps(bh, sj, hi);
        }
        _mm256_storeu_ps(values + t * kTileWidth, lo);
        _mm256_storeu_ps(values + t * kTileWidth + 8, hi);
    }
}

EP_AVX2 void toRgba8Avx2(const float* v, uint8_t* out, int n) {
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), scale = _mm256_set1_ps(255.0f),
                 half = _mm256_set1_ps(0.5f);
    int i = 0;
    // max(v, 0) returns 0 for NaN (the second operand), as toUnorm8 does.
    for (; i + 8 <= n; i += 8) {
        __m256 x = _mm256_min_ps(_mm256_max_ps(_mm256_loadu_ps(v + i), zero), one);
        __m256i q = _mm256_cvttps_epi32(_mm256_fmadd_ps(x, scale, half));
        __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(out + i), _mm_packus_epi16(w, w));
    }
    for (; i < n; ++i)
        out[i] = toUnorm8(v[i]);
}

// ---- AVX-512F + F16C ------------------------------------------------------------------------

#define EP_AVX512 __attribute__((target("avx512f,avx2,f16c,fma")))

EP_AVX512 inline __m512 load16x(const uint16_t* p) {
    return _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
}
EP_AVX512 inline __m512 load16x(const float* p) {
    return _mm512_loadu_ps(p);
}

template <typename Basis>
EP_AVX512 void tilesAvx512(const Basis* basis, const float* s, int k, int tiles, float* values) {
    const size_t stride = size_t(k + 1) * kTileWidth;
    int t = 0;
    for (; t + kGroup <= tiles; t += kGroup) {
        __m512 acc[kGroup];
        const Basis* b = basis + size_t(t) * stride;
        for (int q = 0; q < kGroup; ++q)
            acc[q] = load16x(b + q * stride);
        b += kTileWidth;
        for (int j = 0; j < k; ++j) {
            const __m512 sj = _mm512_set1_ps(s[j]);
            for (int q = 0; q < kGroup; ++q)
                acc[q] = _mm512_fmadd_ps(load16x(b + q * stride + size_t(j) * kTileWidth), sj, acc[q]);
        }
        for (int q = 0; q < kGroup; ++q)
            _mm512_storeu_ps(values + (t + q) * kTileWidth, acc[q]);
    }
    for (; t < tiles; ++t) {
        const Basis* b = basis + size_t(t) * stride;
        __m512 acc = load16x(b);
        b += kTileWidth;
        for (int j = 0; j < k; ++j)
            acc = _mm512_fmadd_ps(load16x(b + size_t(j) * kTileWidth), _mm512_set1_ps(s[j]), acc);
        _mm512_storeu_ps(values + t * kTileWidth, acc);
    }
}

EP_AVX512 void toRgba8Avx512(const float* v, uint8_t* out, int n) {
    const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f), scale = _mm512_set1_ps(255.0f),
                 half = _mm512_set1_ps(0.5f);
    int i = 0;
    // max(v, 0) returns 0 for NaN (the second operand), as toUnorm8 does.
    for (; i + 16 <= n; i += 16) {
        __m512 x = _mm512_min_ps(_mm512_max_ps(_mm512_loadu_ps(v + i), zero), one);
        __m512i q = _mm512_cvttps_epi32(_mm512_fmadd_ps(x, scale, half));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm512_cvtusepi32_epi8(q));
    }
    if (i < n) {
        const __mmask16 m = __mmask16((1u << (n - i)) - 1u);
        __m512 x = _mm512_min_ps(_mm512_max_ps(_mm512_maskz_loadu_ps(m, v + i), zero), one);
        __m512i q = _mm512_cvttps_epi32(_mm512_fmadd_ps(x, scale, half));
        _mm512_mask_cvtusepi32_storeu_epi8(out + i, m, q);
    }
}

#endif // EP_X86_SIMD

// ---- dispatch -------------------------------------------------------------------------------

using TilesFn16 = void (*)(const uint16_t*, const float*, int, int, float*);
using TilesFn32 = void (*)(const float*, const float*, int, int, float*);
using ConvertFn = void (*)(const float*, uint8_t*, int);

struct Kernels {
    TilesFn16 half;
    TilesFn32 single;
    ConvertFn rgba8;
};

Kernels kernelsFor(CpuIsa isa) {
    switch (isa) {
#if EP_X86_SIMD
    case CpuIsa::Avx512:
        return {tilesAvx512<uint16_t>, tilesAvx512<float>, toRgba8Avx512};
    case CpuIsa::Avx2:
        return {tilesAvx2<uint16_t>, tilesAvx2<float>, toRgba8Avx2};
#endif
    default:
        return {tilesScalar<uint16_t>, tilesScalar<float>, toRgba8Scalar};
    }
}

CpuIsa resolve(CpuIsa isa) {
    if (isa != CpuIsa::Auto) return isa;
    if (cpuIsaSupported(CpuIsa::Avx512)) return CpuIsa::Avx512;
    if (cpuIsaSupported(CpuIsa::Avx2)) return CpuIsa::Avx2;
    return CpuIsa::Scalar;
}

// Writes one block's values (model order) into the image: whole rows at a time for joint RGBA
// blocks, channel-strided otherwise.
void writeFloat(const RuntimeBlock& b, const float* values, float* out, int imageWidth) {
    const int ch = b.channelCount;
    for (int y = 0; y < b.height; ++y) {
        float* row = out + (size_t(b.y + y) * size_t(imageWidth) + b.x) * 4 + b.firstChannel;
        const float* v = values + size_t(y) * b.width * ch;
        if (ch == 4) {
            std::memcpy(row, v, sizeof(float) * 4 * b.width);
        } else {
            for (int x = 0; x < b.width; ++x)
                for (int c = 0; c < ch; ++c)
                    row[x * 4 + c] = v[x * ch + c];
        }
    }
}

void writeRgba8(const RuntimeBlock& b, const float* values, uint8_t* out, int imageWidth, ConvertFn convert) {
    const int ch = b.channelCount;
    for (int y = 0; y < b.height; ++y) {
        uint8_t* row = out + (size_t(b.y + y) * size_t(imageWidth) + b.x) * 4 + b.firstChannel;
        const float* v = values + size_t(y) * b.width * ch;
        if (ch == 4) {
            convert(v, row, 4 * b.width);
        } else {
            for (int x = 0; x < b.width; ++x)
                for (int c = 0; c < ch; ++c)
                    row[x * 4 + c] = toUnorm8(v[x * ch + c]);
        }
    }
}

} // namespace

#if EP_X86_SIMD
namespace {
// F16C: clang before 15 has no __builtin_cpu_supports("f16c"); there, AVX2 stands for it (every
// x86 CPU with AVX2 has F16C: Intel from Haswell, AMD from Piledriver).
bool cpuHasF16c() {
#if defined(__clang__) && __clang_major__ < 15
    return __builtin_cpu_supports("avx2");
#else
    return __builtin_cpu_supports("f16c");
#endif
}
} // namespace
#endif

bool cpuIsaSupported(CpuIsa isa) {
    switch (isa) {
#if EP_X86_SIMD
    case CpuIsa::Avx512:
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") &&
               __builtin_cpu_supports("fma") && cpuHasF16c();
    case CpuIsa::Avx2:
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && cpuHasF16c();
#else
    case CpuIsa::Avx512:
    case CpuIsa::Avx2:
        return false;
#endif
    default:
        return true;
    }
}

const char* cpuIsaName(CpuIsa isa) {
    switch (isa) {
    case CpuIsa::Avx512:
        return "avx512";
    case CpuIsa::Avx2:
        return "avx2";
    case CpuIsa::Scalar:
        return "scalar";
    default:
        return "auto";
    }
}

// A persistent pool: workers 1..n-1 sleep on a condition variable between frames; the caller
// is worker 0. One frame = one generation.
struct CpuSimdReconstructor::Pool {
    std::mutex lock;
    std::condition_variable wake, finished;
    uint64_t generation = 0;
    int pending = 0;
    bool quit = false;
    std::function<void(int)> job;
    std::vector<std::thread> workers;
    std::vector<std::vector<float>> scratch; // one block's values per thread

    void runAll(const std::function<void(int)>& f) {
        {
            std::lock_guard g(lock);
            job = f;
            pending = int(workers.size());
            ++generation;
        }
        wake.notify_all();
        f(0);
        std::unique_lock g(lock);
        finished.wait(g, [&] { return pending == 0; });
    }
    void workerLoop(int id) {
        uint64_t seen = 0;
        for (;;) {
            std::function<void(int)> f;
            {
                std::unique_lock g(lock);
                wake.wait(g, [&] { return quit || generation != seen; });
                if (quit) return;
                seen = generation;
                f = job;
            }
            f(id);
            std::lock_guard g(lock);
            if (--pending == 0) finished.notify_one();
        }
    }
};

CpuSimdReconstructor::CpuSimdReconstructor(const RuntimePack& pack, int threads, CpuIsa isa)
    : ReconstructionBackend(pack.imageWidth, pack.imageHeight), mPack(pack), mIsa(resolve(isa)),
      mPool(std::make_unique<Pool>()) {
    if (!cpuIsaSupported(mIsa))
        throw Error(std::string("cpu reconstruction: this CPU lacks ") + cpuIsaName(mIsa));
    if (threads < 0)
        throw Error("cpu reconstruction: thread count must not be negative, got " + std::to_string(threads));
    int n = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    n = std::max(1, std::min<int>(n, int(std::max<size_t>(1, pack.blocks.size()))));

    // Equal work per thread in contiguous block runs: cost ~ basis + mean + written values.
    std::vector<double> prefix(pack.blocks.size() + 1, 0.0);
    size_t maxValues = 0;
    for (size_t b = 0; b < pack.blocks.size(); ++b) {
        const RuntimeBlock& rb = pack.blocks[b];
        prefix[b + 1] = prefix[b] + double(rb.tiles) * rb.rows() + 0.25 * rb.valueCount();
        maxValues = std::max(maxValues, size_t(rb.tiles) * kTileWidth);
    }
    mSplit.assign(size_t(n) + 1, pack.blocks.size());
    mSplit[0] = 0;
    for (int t = 1; t < n; ++t) {
        const double target = prefix.back() * t / n;
        mSplit[size_t(t)] = size_t(std::lower_bound(prefix.begin(), prefix.end(), target) - prefix.begin());
        mSplit[size_t(t)] = std::max(mSplit[size_t(t)], mSplit[size_t(t) - 1]);
    }
    mPool->scratch.assign(size_t(n), std::vector<float>(maxValues + kTileWidth));
    for (int t = 1; t < n; ++t)
        mPool->workers.emplace_back([this, t] { mPool->workerLoop(t); });
}

CpuSimdReconstructor::~CpuSimdReconstructor() {
    {
        std::lock_guard g(mPool->lock);
        mPool->quit = true;
    }
    mPool->wake.notify_all();
    for (std::thread& t : mPool->workers)
        t.join();
}

int CpuSimdReconstructor::threads() const {
    return int(mSplit.size()) - 1;
}

std::string CpuSimdReconstructor::name() const {
    return std::string("cpu-") + cpuIsaName(mIsa);
}

void CpuSimdReconstructor::run(const float* scores, void* out, OutputFormat format) {
    const RuntimePack& p = mPack;
    const size_t pixels = size_t(p.imageWidth) * size_t(p.imageHeight) * 4;
    if (!p.coversImage) {
        if (format == OutputFormat::Float32)
            std::fill_n(static_cast<float*>(out), pixels, 0.0f);
        else
            std::memset(out, 0, pixels);
    }
    const Kernels kernels = kernelsFor(mIsa);
    auto job = [&](int t) {
        float* values = mPool->scratch[size_t(t)].data();
        for (size_t b = mSplit[size_t(t)]; b < mSplit[size_t(t) + 1]; ++b) {
            const RuntimeBlock& rb = p.blocks[b];
            const int n = rb.valueCount();
            if (rb.empty) {
                std::fill_n(values, n, 0.0f);
            } else if (p.storage == StorageType::Float16) {
                kernels.half(p.basis16.data() + rb.basisOffset, scores + rb.scoreOffset, rb.k, rb.tiles,
                             values);
            } else {
                kernels.single(p.basis32.data() + rb.basisOffset, scores + rb.scoreOffset, rb.k, rb.tiles,
                               values);
            }
            if (format == OutputFormat::Float32)
                writeFloat(rb, values, static_cast<float*>(out), p.imageWidth);
            else
                writeRgba8(rb, values, static_cast<uint8_t*>(out), p.imageWidth, kernels.rgba8);
        }
    };
    mPool->runAll(job);
}

void CpuSimdReconstructor::reconstruct(int view, float* out) {
    checkView(mPack, view);
    run(mPack.viewScores(view), out, OutputFormat::Float32);
}

void CpuSimdReconstructor::reconstructRgba8(int view, uint8_t* out) {
    checkView(mPack, view);
    run(mPack.viewScores(view), out, OutputFormat::Rgba8);
}

void CpuSimdReconstructor::reconstructScores(const float* scores, float* out) {
    run(scores, out, OutputFormat::Float32);
}

void CpuSimdReconstructor::reconstructScoresRgba8(const float* scores, uint8_t* out) {
    run(scores, out, OutputFormat::Rgba8);
}

double CpuSimdReconstructor::timeFrames(int firstView, int frames, OutputFormat format) {
    checkView(mPack, firstView);
    mTimingBuffer.resize(size_t(mPack.imageWidth) * size_t(mPack.imageHeight) * 4 * sizeof(float));
    const auto start = std::chrono::steady_clock::now();
    for (int f = 0; f < frames; ++f)
        run(mPack.viewScores((firstView + f) % mPack.viewCount), mTimingBuffer.data(), format);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace eigenpack
