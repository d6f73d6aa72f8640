#include "eigenpack/renderer/RayCaster.h"

#include "RayMarchCpu.h"
#include "RayMarchPaths.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/RayCasterShared.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace eigenpack {

namespace {

constexpr int kTileSize = 16; // pixels per side of a work unit
constexpr int kMaxBrickSize = 1024;
constexpr int kMaxSkipDistance = 32; // bricks; larger distances are clamped (shorter, still safe jumps)

void validateSettings(const RenderSettings& s) {
    if (!std::isfinite(s.stepVoxels) || s.stepVoxels <= 0.0f)
        throw Error("ray caster: stepVoxels must be a positive number, got " + std::to_string(s.stepVoxels));
    if (!(s.terminationAlpha > 0.0f && s.terminationAlpha <= 1.0f))
        throw Error("ray caster: terminationAlpha must lie in (0, 1], got " +
                    std::to_string(s.terminationAlpha));
    if (s.brickSize < 1 || s.brickSize > kMaxBrickSize)
        throw Error("ray caster: brickSize must lie in [1, " + std::to_string(kMaxBrickSize) + "], got " +
                    std::to_string(s.brickSize));
    if (s.threads < 0)
        throw Error("ray caster: threads must be >= 0 (0 = all cores), got " + std::to_string(s.threads));
    if (s.shading && !(s.shininess >= 0.0f)) throw Error("ray caster: shininess must be >= 0");
}

void validateVolume(const Volume& v) {
    std::string name = v.name.empty() ? std::string("volume") : "volume '" + v.name + "'";
    for (int k = 0; k < 3; ++k)
        if (v.dims[k] < 1) throw Error("ray caster: " + name + " has a zero dimension (no voxels)");
    if (v.data.size() != v.voxelCount()) {
        std::string msg = "ray caster: ";
        msg.append(name)
            .append(" holds ")
            .append(std::to_string(v.data.size()))
            .append(" values but its dims need ");
        msg.append(std::to_string(v.voxelCount()));
        throw Error(msg);
    }
    // The inner loop indexes the padded copy with int.
    size_t padded = (size_t(v.dims[0]) + 2) * (size_t(v.dims[1]) + 2) * (size_t(v.dims[2]) + 2);
    if (padded > size_t(0x7fffffff))
        throw Error("ray caster: " + name + " is too large (2^31 padded voxels at most)");
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(v.spacing[k]) || v.spacing[k] <= 0.0f)
            throw Error("ray caster: " + name + " has a non-positive spacing");
}

void validateReferenceStep(const TransferFunction& tf) {
    // referenceStep is a public member, so it may have been changed after validation.
    if (!std::isfinite(tf.referenceStep) || tf.referenceStep <= 0.0f)
        throw Error("ray caster: transfer function referenceStep must be positive, got " +
                    std::to_string(tf.referenceStep));
}

// N when every value of `v` is k / N for an integer k in [0, N] exactly as the volume loaders
// write it (float((raw - low) / (high - low)) for integer raw values and an integer window of
// N = high - low <= 65535 steps), else 0.
int quantisationLevels(const Volume& v) {
    if (v.sourceType == VoxelType::Float32) return 0;
    const double low = v.window.low, high = v.window.high;
    if (low != std::floor(low) || high != std::floor(high) || !(high > low) || high - low > 65535.0) return 0;
    const int n = int(high - low);
    const double scale = 1.0 / (high - low);
    for (float value : v.data) {
        const double k = std::nearbyint(double(value) * double(n));
        if (!(k >= 0.0 && k <= double(n)) || float(k * scale) != value) return 0;
    }
    return n;
}

// The pixels whose rays can meet the volume box, inclusive, in whole-image coordinates: the
// bounding rectangle of the box's 8 corners projected into the image (the projection of a box
// is the convex hull of its corners'), widened by 2 pixels (a pixel's ray passes through its
// centre; the projection rounds far less). The whole image when a corner is not in front of a
// perspective camera. Rays outside miss the box: their pixels stay transparent, as marched.
struct PixelRect {
    int x0, y0, x1, y1;
};

PixelRect boxPixels(const Camera& c, const CameraFrame& fr, float tanHalfFov, Vec3 extent, int width,
                    int height) {
    const PixelRect all{0, 0, width - 1, height - 1};
    const double aspect = double(width) / double(height);
    double xMin = 1e30, xMax = -1e30, yMin = 1e30, yMax = -1e30;
    for (int corner = 0; corner < 8; ++corner) {
        const double p[3] = {(corner & 1 ? 0.5 : -0.5) * double(extent.x),
                             (corner & 2 ? 0.5 : -0.5) * double(extent.y),
                             (corner & 4 ? 0.5 : -0.5) * double(extent.z)};
        const double rel[3] = {p[0] - double(c.eye.x), p[1] - double(c.eye.y), p[2] - double(c.eye.z)};
        auto along = [&rel](Vec3 axis) {
            return rel[0] * double(axis.x) + rel[1] * double(axis.y) + rel[2] * double(axis.z);
        };
        double u = along(fr.right), v = along(fr.up);
        if (c.projection == Projection::Perspective) {
            const double z = along(fr.forward);
            if (!(z > 1e-6)) return all;
            u /= z * double(tanHalfFov);
            v /= z * double(tanHalfFov);
        } else {
            u /= double(c.orthoHalfHeight);
            v /= double(c.orthoHalfHeight);
        }
        // cameraU / cameraV inverted: u = (2 (px + 0.5) / width - 1) aspect, v = 1 - 2 (py + 0.5) / height.
        const double px = (u / aspect + 1.0) * 0.5 * double(width) - 0.5,
                     py = (1.0 - v) * 0.5 * double(height) - 0.5;
        if (!std::isfinite(px) || !std::isfinite(py)) return all;
        xMin = std::min(xMin, px);
        xMax = std::max(xMax, px);
        yMin = std::min(yMin, py);
        yMax = std::max(yMax, py);
    }
    auto clampTo = [](double value, int hi) { return int(std::clamp(value, -1.0, double(hi) + 1.0)); };
    PixelRect r{clampTo(std::floor(xMin) - 2.0, width), clampTo(std::floor(yMin) - 2.0, height),
                clampTo(std::ceil(xMax) + 2.0, width), clampTo(std::ceil(yMax) + 2.0, height)};
    r.x0 = std::max(r.x0, 0);
    r.y0 = std::max(r.y0, 0);
    r.x1 = std::min(r.x1, width - 1);
    r.y1 = std::min(r.y1, height - 1);
    return r;
}

} // namespace

RayCaster::RayCaster(const Volume& volume, const TransferFunction& tf, const RenderSettings& settings)
    : mVolume(volume), mTf(tf), mSettings(settings) {
    validateSettings(mSettings);
    validateVolume(mVolume);
    validateReferenceStep(mTf);
    Vec3 ext = mVolume.worldExtent();
    float voxel = std::min(
        {ext.x / float(mVolume.dims[0]), ext.y / float(mVolume.dims[1]), ext.z / float(mVolume.dims[2])});
    mStep = mSettings.stepVoxels * voxel;

    // Bricks of B^3 trilinear cells (lower corners 0 .. max(dims - 2, 0) per axis).
    const int B = mSettings.brickSize;
    int cells[3];
    for (int k = 0; k < 3; ++k) {
        cells[k] = std::max(mVolume.dims[k] - 1, 1);
        mBrickCounts[k] = (cells[k] + B - 1) / B;
    }
    size_t brickCount = size_t(mBrickCounts[0]) * size_t(mBrickCounts[1]) * size_t(mBrickCounts[2]);
    const int nx = mVolume.dims[0], ny = mVolume.dims[1], nz = mVolume.dims[2];
    // Padded copy (see VolumeView): one replicated edge voxel on each side of every axis. Values
    // are clamped to [0, 1] (NaN -> 0) here so the inner loop can index the LUT without clamping.
    const size_t px = size_t(nx) + 2, py = size_t(ny) + 2, pz = size_t(nz) + 2;
    mPaddedCount = px * py * pz;
    mPadded.resize(mPaddedCount);
    for (size_t z = 0; z < pz; ++z) {
        size_t sz = size_t(std::clamp(int(z) - 1, 0, nz - 1));
        for (size_t y = 0; y < py; ++y) {
            size_t sy = size_t(std::clamp(int(y) - 1, 0, ny - 1));
            const float* src = mVolume.data.data() + (sz * size_t(ny) + sy) * size_t(nx);
            float* dst = mPadded.data() + (z * py + y) * px;
            for (int x = 0; x < nx; ++x) {
                float v = src[x];
                dst[x + 1] = v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f; // NaN fails v >= 0
            }
            dst[0] = dst[1];
            dst[px - 1] = dst[px - 2];
        }
    }
    // Brick min / max over the voxels its trilinear cells read: cells [b*B, (b+1)*B) touch voxels
    // [b*B, min((b+1)*B, dims-1)] (one voxel of overlap with the next brick).
    mBrickMin.assign(brickCount, 1.0f);
    mBrickMax.assign(brickCount, 0.0f);
    for (int bz = 0; bz < mBrickCounts[2]; ++bz)
        for (int by = 0; by < mBrickCounts[1]; ++by)
            for (int bx = 0; bx < mBrickCounts[0]; ++bx) {
                float lo = 1.0f, hi = 0.0f;
                const int z1 = std::min((bz + 1) * B, nz - 1), y1 = std::min((by + 1) * B, ny - 1),
                          x0 = bx * B, x1 = std::min((bx + 1) * B, nx - 1);
                for (int z = bz * B; z <= z1; ++z)
                    for (int y = by * B; y <= y1; ++y) {
                        const float* row = mPadded.data() + (size_t(z + 1) * py + size_t(y + 1)) * px + 1;
                        for (int x = x0; x <= x1; ++x) {
                            lo = std::min(lo, row[x]);
                            hi = std::max(hi, row[x]);
                        }
                    }
                size_t bi = (size_t(bz) * size_t(mBrickCounts[1]) + size_t(by)) * size_t(mBrickCounts[0]) +
                            size_t(bx);
                mBrickMin[bi] = lo;
                mBrickMax[bi] = hi;
            }
    // Padded lower trilinear corner I reads unpadded voxels I - 1 and I (edges replicated), i.e.
    // the cell clamp(I - 1, 0, dims - 2) of brick cell / B.
    for (int k = 0; k < 3; ++k) {
        const int dim = mVolume.dims[k];
        mBrickOf[k].resize(size_t(dim) + 1);
        for (int i = 0; i <= dim; ++i)
            mBrickOf[k][size_t(i)] = std::clamp(i - 1, 0, std::max(dim - 2, 0)) / B;
    }
    buildLut();
    buildOccupancy();
    // A quantised volume keeps its integer levels instead of the floats (VolumeView).
    if (const int n = quantisationLevels(mVolume); n > 0) {
        mLevelScale = float(1.0 / double(n));
        auto level = [&](size_t i) { return std::nearbyint(double(mPadded[i]) * double(n)); };
        if (n <= 255) {
            // 4 more bytes: the vector loop reads a cell's two x neighbours as one 32-bit word.
            mLevels8.assign(mPadded.size() + 4, 0);
            for (size_t i = 0; i < mPadded.size(); ++i)
                mLevels8[i] = uint8_t(level(i));
        } else {
            mLevels.resize(mPadded.size());
            for (size_t i = 0; i < mPadded.size(); ++i)
                mLevels[i] = uint16_t(level(i));
        }
        mPadded = std::vector<float>();
    }
}

void RayCaster::setTransferFunction(const TransferFunction& tf) {
    validateReferenceStep(tf); // before anything changes: a throw leaves the ray caster as it was
    mTf = tf;
    buildLut();
    buildOccupancy();
}

void RayCaster::buildLut() {
    // Opacity correction (see TransferFunction.h): alpha = 1 - (1 - a)^(step / referenceStep).
    const double exponent = double(mStep) / double(mTf.referenceStep);
    mLut.assign(size_t(kLutSize) * 4, 0.0f);
    for (int i = 0; i < kLutSize; ++i) {
        TfPoint p = mTf.evaluate(float(i) / float(kLutSize - 1));
        double a = std::clamp(double(p.a), 0.0, 1.0);
        float alpha = a <= 0.0 ? 0.0f : float(1.0 - std::pow(1.0 - a, exponent));
        mLut[size_t(i) * 4 + 0] = p.r * alpha;
        mLut[size_t(i) * 4 + 1] = p.g * alpha;
        mLut[size_t(i) * 4 + 2] = p.b * alpha;
        mLut[size_t(i) * 4 + 3] = alpha;
    }
    // The entries of non-zero opacity, when they are one run (TfLut::visibleFirst).
    mVisibleFirst = mVisibleLast = -1;
    int runs = 0;
    for (int i = 0; i < kLutSize; ++i) {
        const bool visible = mLut[size_t(i) * 4 + 3] > 0.0f;
        if (visible && (i == 0 || !(mLut[size_t(i - 1) * 4 + 3] > 0.0f))) {
            ++runs;
            mVisibleFirst = i;
        }
        if (visible) mVisibleLast = i;
    }
    if (runs != 1) mVisibleFirst = mVisibleLast = -1;
}

void RayCaster::buildOccupancy() {
    // Prefix count of non-zero LUT opacities so a brick's [min, max] test is O(1). The index range
    // is widened by one entry on each side: a trilinear value can exceed its corners by rounding.
    std::vector<int> nonZero(size_t(kLutSize) + 1, 0);
    for (int i = 0; i < kLutSize; ++i)
        nonZero[size_t(i) + 1] = nonZero[size_t(i)] + (mLut[size_t(i) * 4 + 3] > 0.0f ? 1 : 0);
    const float scale = float(kLutSize - 1);
    const size_t count = mBrickMin.size();
    // Chessboard distance transform over the brick grid, one axis at a time:
    // d(b) = min over occupied o of max_k |b_k - o_k| = nested 1D passes of min_j max(|i - j|, f(j)).
    // Clamped at kFar: min(kFar, d) only needs the j within kFar of i, and a smaller distance only
    // shortens jumps.
    constexpr int kFar = kMaxSkipDistance;
    std::vector<int> dist(count, kFar);
    for (size_t b = 0; b < count; ++b) {
        int lo = std::max(int(mBrickMin[b] * scale + 0.5f) - 1, 0);
        int hi = std::min(int(mBrickMax[b] * scale + 0.5f) + 1, kLutSize - 1);
        bool empty = nonZero[size_t(hi) + 1] - nonZero[size_t(lo)] == 0;
        if (!empty) dist[b] = 0;
    }
    const int n[3] = {mBrickCounts[0], mBrickCounts[1], mBrickCounts[2]};
    const size_t stride[3] = {1, size_t(n[0]), size_t(n[0]) * size_t(n[1])};
    std::vector<int> line, out;
    for (int axis = 0; axis < 3; ++axis) {
        const int len = n[axis];
        line.resize(size_t(len));
        out.resize(size_t(len));
        const int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
        for (int a = 0; a < n[o1]; ++a)
            for (int c = 0; c < n[o2]; ++c) {
                size_t base = size_t(a) * stride[o1] + size_t(c) * stride[o2];
                for (int i = 0; i < len; ++i)
                    line[size_t(i)] = dist[base + size_t(i) * stride[axis]];
                for (int i = 0; i < len; ++i) {
                    int best = kFar;
                    const int j0 = std::max(i - kFar + 1, 0), j1 = std::min(i + kFar, len);
                    for (int j = j0; j < j1; ++j)
                        best = std::min(best, std::max(std::abs(i - j), line[size_t(j)]));
                    out[size_t(i)] = best;
                }
                for (int i = 0; i < len; ++i)
                    dist[base + size_t(i) * stride[axis]] = out[size_t(i)];
            }
    }
    mBrickSkip.resize(count);
    for (size_t b = 0; b < count; ++b)
        mBrickSkip[b] = uint8_t(std::min(dist[b], kFar));
}

double RayCaster::emptyBrickFraction() const {
    if (mBrickSkip.empty()) return 0.0;
    size_t n = size_t(std::count_if(mBrickSkip.begin(), mBrickSkip.end(), [](uint8_t d) { return d > 0; }));
    return double(n) / double(mBrickSkip.size());
}

RayCaster::SharedViews RayCaster::sharedViews() const {
    SharedViews out;
    VolumeView& vv = out.volume;
    vv.data = mPadded.empty() ? nullptr : mPadded.data();
    vv.levels = mLevels.empty() ? nullptr : mLevels.data();
    vv.levels8 = mLevels8.empty() ? nullptr : mLevels8.data();
    vv.levelScale = mLevelScale;
    Vec3 ext = mVolume.worldExtent();
    const float extent[3] = {ext.x, ext.y, ext.z};
    for (int k = 0; k < 3; ++k) {
        vv.dims[k] = mVolume.dims[k];
        vv.boxMin[k] = -0.5f * extent[k];
        vv.toVoxel[k] = float(mVolume.dims[k]) / extent[k];
    }
    vv.strideY = mVolume.dims[0] + 2;
    vv.strideZ = (mVolume.dims[0] + 2) * (mVolume.dims[1] + 2);

    BrickView& bv = out.bricks;
    bv.skip = mBrickSkip.data();
    for (int k = 0; k < 3; ++k) {
        bv.counts[k] = mBrickCounts[k];
        bv.brickOf[k] = mBrickOf[k].data();
    }
    bv.size = mSettings.brickSize;

    TfLut& lut = out.lut;
    lut.rgba = mLut.data();
    lut.size = kLutSize;
    lut.scale = float(kLutSize - 1);
    lut.visibleFirst = mVisibleFirst;
    lut.visibleLast = mVisibleLast;

    MarchParams& mp = out.march;
    mp.step = mStep;
    mp.emptySpaceSkipping = mSettings.emptySpaceSkipping;
    mp.earlyTermination = mSettings.earlyTermination;
    mp.terminationAlpha = mSettings.terminationAlpha;
    mp.shading = mSettings.shading;
    mp.ambient = mSettings.ambient;
    mp.diffuse = mSettings.diffuse;
    mp.specular = mSettings.specular;
    mp.shininess = mSettings.shininess;

    return out;
}

ImageRGBA RayCaster::render(const Camera& camera, int width, int height, RenderStats* stats) const {
    return renderRows(camera, width, height, 0, height, stats);
}

ImageRGBA RayCaster::renderRows(const Camera& camera, int width, int height, int firstRow, int rowCount,
                                RenderStats* stats) const {
    if (width <= 0 || height <= 0)
        throw Error("ray caster: image size must be positive, got " + std::to_string(width) + "x" +
                    std::to_string(height));
    if (firstRow < 0 || rowCount < 1 || rowCount > height - firstRow) {
        std::string m = "ray caster: rows ";
        m.append(std::to_string(firstRow)).append(" + ").append(std::to_string(rowCount));
        m.append(" do not lie inside the ").append(std::to_string(height)).append(" rows of the image");
        throw Error(m);
    }
    auto start = std::chrono::steady_clock::now();
    ImageRGBA image(width, rowCount);

    const SharedViews views = sharedViews();
    const VolumeView& vv = views.volume;
    const BrickView& bv = views.bricks;
    const TfLut& lut = views.lut;
    const MarchParams& mp = views.march;

    const CameraFrame frame = cameraFrame(camera);
    const float tanHalfFov = cameraTanHalfFov(camera);
    const bool jitter = mSettings.jitter;
    const uint32_t seed = mSettings.jitterSeed;
    const bool reference = mSettings.referenceMarch;
    const PixelRect box = boxPixels(camera, frame, tanHalfFov, mVolume.worldExtent(), width, height);

    const int threadCount = parallelThreads(mSettings.threads);
    // Square tiles are handed out in order by parallelFor: neighbouring rays walk neighbouring
    // voxels, so a tile's rays share cache lines (a row of rays spans the whole volume and does not),
    // and small work units balance the load (rays through the middle cost far more). Every pixel
    // is a pure function of its ray, so the image does not depend on which thread rendered it.
    constexpr int kTile = kTileSize;
    // Tiles cover the band; rays and jitter take the pixel's row in the whole image (firstRow + y),
    // so a band is bit-identical to those rows of the full render.
    const int tilesX = (width + kTile - 1) / kTile, tilesY = (rowCount + kTile - 1) / kTile;
    const int tileCount = tilesX * tilesY;
    std::vector<uint64_t> raysPer(size_t(threadCount), 0), samplesPer(size_t(threadCount), 0),
        lookupsPer(size_t(threadCount), 0);
    parallelFor(
        size_t(tileCount),
        [&](size_t tileIndex, int worker) {
            const int tile = int(tileIndex);
            uint64_t rays = 0, samples = 0, lookups = 0;
            int x0 = (tile % tilesX) * kTile, y0 = (tile / tilesX) * kTile;
            int x1 = std::min(x0 + kTile, width), y1 = std::min(y0 + kTile, rowCount);
            // Only the pixels whose rays can meet the box (the image starts transparent).
            x0 = std::max(x0, box.x0);
            x1 = std::min(x1, box.x1 + 1);
            y0 = std::max(y0, box.y0 - firstRow);
            y1 = std::min(y1, box.y1 + 1 - firstRow);
            if (x0 >= x1 || y0 >= y1) return;
            float us[kTile];
            for (int x = x0; x < x1; ++x)
                us[x - x0] = cameraU(x, width, height);
            for (int y = y0; y < y1; ++y) {
                float* out = image.pixel(x0, y);
                const int row = firstRow + y;
                const float v = cameraV(row, height);
                for (int x = x0; x < x1; ++x, out += 4) {
                    Ray ray = cameraRayUV(camera, frame, tanHalfFov, us[x - x0], v);
                    float j = jitter ? pixelJitter(uint32_t(x), uint32_t(row), seed) : 0.5f;
                    RaySample s = reference ? marchRay(vv, bv, lut, mp, ray, j)
                                            : detail::marchRayCpu(vv, bv, lut, mp, ray, j);
                    out[0] = s.r;
                    out[1] = s.g;
                    out[2] = s.b;
                    out[3] = s.a;
                    samples += s.samples;
                    lookups += s.brickLookups;
                    rays += s.hit ? 1 : 0;
                }
            }
            raysPer[size_t(worker)] += rays;
            samplesPer[size_t(worker)] += samples;
            lookupsPer[size_t(worker)] += lookups;
        },
        threadCount);
    if (stats) {
        stats->rays = 0;
        stats->samples = 0;
        stats->brickLookups = 0;
        for (int t = 0; t < threadCount; ++t) {
            stats->rays += raysPer[size_t(t)];
            stats->samples += samplesPer[size_t(t)];
            stats->brickLookups += lookupsPer[size_t(t)];
        }
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return image;
}

namespace detail {

bool marchPathCompiled(MarchPath path) {
    switch (path) {
    case MarchPath::Scalar:
        return true;
#if defined(__AVX2__) && defined(__FMA__)
    case MarchPath::Avx2:
        return true;
#endif
#if defined(__AVX512F__)
    case MarchPath::Avx512:
        return true;
#endif
    default:
        return false;
    }
}

MarchPath marchPathUsed() {
#if defined(__AVX512F__)
    return MarchPath::Avx512;
#elif defined(__AVX2__) && defined(__FMA__)
    return MarchPath::Avx2;
#else
    return MarchPath::Scalar;
#endif
}

const char* marchPathName(MarchPath path) {
    switch (path) {
    case MarchPath::Scalar:
        return "scalar";
    case MarchPath::Avx2:
        return "avx2";
    case MarchPath::Avx512:
        return "avx512";
    }
    return "?";
}

int marchRunOn(MarchPath path, const VolumeView& v, const TfLut& lut, const MarchParams& mp,
               const RaySetup& s, int i0, int i1, float acc[4]) {
    switch (path) {
    case MarchPath::Scalar:
        return marchRunScalar(v, lut, mp, s, i0, i1, acc);
#if defined(__AVX2__) && defined(__FMA__)
    case MarchPath::Avx2:
        return marchRunAvx2(v, lut, mp, s, i0, i1, acc);
#endif
#if defined(__AVX512F__)
    case MarchPath::Avx512:
        return marchRunAvx512(v, lut, mp, s, i0, i1, acc);
#endif
    default:
        break;
    }
    throw Error(std::string("ray caster: the ") + marchPathName(path) +
                " march is not compiled in this build");
}

} // namespace detail

} // namespace eigenpack
