// Decoding of coded integer rows (basisStorage 4 and 5, QMEA) and of transform-coded basis rows
// (basisStorage 6, BasisTransformer in PackFormat.h): read once at load (ScoreDecoding.h).
#include "PackSections.h"
#include "eigenpack/player/RansCore.h"
#include "eigenpack/player/ScoreDecoding.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace eigenpack {

using namespace rans;

CodedRows parseCodedRows(std::span<const std::byte> bytes, size_t rowCount, const std::string& sourceName,
                         const std::string& section) {
    CodedRows r;
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            failIn(sourceName, section, cat("coded rows truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(4, "the class count");
    const uint32_t classCount = loadLe32(bytes.data());
    at = 4;
    if (classCount > uint32_t(kScoreMaxClasses))
        failIn(sourceName, section, cat(classCount, " classes (at most ", kScoreMaxClasses, ")"));
    r.classFreq = loadModels(bytes, at, classCount, [&](const std::string& what) {
        failIn(sourceName, section, "coded rows: " + what);
    });
    need(rowCount, "the row classes");
    r.rowClass.resize(rowCount);
    for (size_t i = 0; i < rowCount; ++i) {
        r.rowClass[i] = uint8_t(bytes[at + i]);
        if (r.rowClass[i] >= classCount)
            failIn(sourceName, section, cat("row ", i, " uses class ", r.rowClass[i], " of ", classCount));
    }
    at += rowCount;
    need(4, "the stream");
    r.stream.assign(bytes.begin() + std::ptrdiff_t(at), bytes.end());
    return r;
}

void decodeRows(const CodedRows& r, std::span<const uint32_t> rowLength, std::span<int32_t> out,
                int64_t maxMagnitude, const std::string& sourceName, const std::string& section) {
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (rowLength.size() != r.rowClass.size() || total != out.size())
        failIn(sourceName, section,
               cat("coded rows: ", r.rowClass.size(), " rows coded, ", rowLength.size(), " rows of ", total,
                   " values asked for ", out.size()));
    if (total > kScoreMaxScoresPerByte * r.stream.size())
        failIn(sourceName, section, cat(total, " values cannot be coded in ", r.stream.size(), " bytes"));
    if (r.stream.size() < 4) failIn(sourceName, section, "coded rows: stream shorter than 4 bytes");
    std::vector<std::vector<uint8_t>> lookup(r.classFreq.size());
    std::vector<std::vector<Entry>> entries(r.classFreq.size());
    for (size_t k = 0; k < r.classFreq.size(); ++k) {
        uint32_t sum = 0;
        for (uint16_t f : r.classFreq[k])
            sum += f;
        if (!r.classFreq[k].empty() &&
            (sum != kScoreProbScale || !buildDecodeTables(r.classFreq[k], lookup[k], entries[k])))
            failIn(sourceName, section,
                   cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    RansReader in(r.stream.data(), r.stream.data() + r.stream.size());
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        const uint8_t k = r.rowClass[i];
        if (rowLength[i] > 0 && lookup[k].empty())
            failIn(sourceName, section, cat("row ", i, " uses class ", k, ", which has no model"));
        for (uint32_t j = 0; j < rowLength[i]; ++j) {
            int64_t q = 0;
            if (!in.value(lookup[k], entries[k], q))
                failIn(sourceName, section, cat("coded rows: stream ends early in row ", i));
            if (q > maxMagnitude || -q > maxMagnitude)
                failIn(sourceName, section,
                       cat("row ", i, ": value ", q, " outside [-", maxMagnitude, ", ", maxMagnitude, "]"));
            out[at++] = int32_t(q);
        }
    }
    if (!in.finished()) failIn(sourceName, section, "coded rows: stream does not decode to its end");
}

namespace {

// pi as the nearest double (std::numbers::pi's value; <numbers> is outside the player's
// documented include closure, docs/player.md).
constexpr double kPi = 3.141592653589793;

// Cn[x][u] = round(2^20 c_u cos(pi (2x + 1) u / 2n)), entry [x * n + u]. llround, not nearbyint:
// the tables must not depend on the caller's floating-point rounding mode.
std::vector<int64_t> cosineMatrix(int n) {
    std::vector<int64_t> m(size_t(n) * size_t(n));
    const double unit = std::ldexp(1.0, kBasisTransformFixedBits);
    for (int x = 0; x < n; ++x)
        for (int u = 0; u < n; ++u) {
            const double c = std::sqrt((u == 0 ? 1.0 : 2.0) / n);
            m[size_t(x) * size_t(n) + size_t(u)] =
                int64_t(std::llround(unit * c * std::cos(kPi * double(2 * x + 1) * u / (2.0 * n))));
        }
    return m;
}

} // namespace

BasisTransformer::BasisTransformer(int width, int height, int channels, bool channelDifferences)
    : mWidth(width), mHeight(height), mChannels(channels), mDifferences(channelDifferences) {
    if (width < 1 || height < 1 || width > kBasisTransformMaxSide || height > kBasisTransformMaxSide ||
        channels < 1 || channels > 4)
        throw Error("basis transform: unsupported cell shape " + std::to_string(width) + "x" +
                    std::to_string(height) + " with " + std::to_string(channels) + " channels");
    for (int d = 0; d <= width + height - 2; ++d)
        for (int v = std::max(0, d - width + 1); v <= std::min(d, height - 1); ++v)
            mScan.push_back(uint32_t(v * width + (d - v)));
    mCw = cosineMatrix(width);
    mCh = cosineMatrix(height);
    mCwT.resize(mCw.size());
    for (int x = 0; x < width; ++x)
        for (int u = 0; u < width; ++u)
            mCwT[size_t(u) * size_t(width) + size_t(x)] = mCw[size_t(x) * size_t(width) + size_t(u)];
}

void BasisTransformer::differenceChannels(std::span<int32_t> levels) const {
    if (!mDifferences || mChannels != 4) return;
    const size_t plane = planeSize();
    for (size_t i = 0; i < plane; ++i) { // B - G first: it needs G's level, not G - R
        levels[2 * plane + i] -= levels[plane + i];
        levels[plane + i] -= levels[i];
    }
}

void BasisTransformer::undifferenceChannels(std::span<int32_t> levels) const {
    if (!mDifferences) return;
    const size_t plane = planeSize();
    if (mChannels == 4)
        for (size_t i = 0; i < plane; ++i) {
            levels[plane + i] += levels[i];
            levels[2 * plane + i] += levels[plane + i];
        }
    // Every channel level, undifferenced or not: the coded values may reach twice the limit.
    for (const int32_t v : levels)
        if (std::abs(v) > kBasisWideMaxMagnitude)
            throw Error("basis transform: a channel level beyond " + std::to_string(kBasisWideMaxMagnitude) +
                        " (after undoing the channel differences)");
}

void BasisTransformer::inverse(std::span<const int32_t> codedLevels, float scale,
                               std::span<float> out) const {
    const size_t w = size_t(mWidth), h = size_t(mHeight), plane = planeSize(), ch = size_t(mChannels);
    if (codedLevels.size() != valueCount() || out.size() != valueCount())
        throw Error("basis transform: " + std::to_string(codedLevels.size()) + " levels and " +
                    std::to_string(out.size()) + " outputs for a row of " + std::to_string(valueCount()) +
                    " values");
    const bool hadamard = this->hadamard();
    // Scratch kept per thread: a load decodes many rows of one shape.
    thread_local std::vector<int64_t> q, t, a;
    thread_local std::vector<uint8_t> rowUsed;
    thread_local std::vector<int32_t> channelLevels;
    std::span<const int32_t> levels = codedLevels;
    if (mDifferences) {
        channelLevels.assign(codedLevels.begin(), codedLevels.end());
        undifferenceChannels(channelLevels);
        levels = channelLevels;
    }
    q.assign(plane, 0);
    t.resize(plane);
    a.assign(plane * ch, 0);
    rowUsed.resize(h);
    for (size_t p = 0; p < ch; ++p) {
        std::fill(q.begin(), q.end(), 0);
        bool any = false;
        for (size_t s = 0; s < plane; ++s) {
            const int32_t v = levels[p * plane + s];
            q[mScan[s]] = v;
            any = any || v != 0;
        }
        if (!any) continue; // a[p] stays 0
        int64_t* ap = a.data() + p * plane;
        // t[v][x] = sum_u Cw[x][u] q[v][u]; rows v of q that are all zero give zero rows of t.
        for (size_t v = 0; v < h; ++v) {
            int64_t* tv = t.data() + v * w;
            std::fill(tv, tv + w, 0);
            rowUsed[v] = 0;
            for (size_t u = 0; u < w; ++u) {
                const int64_t c = q[v * w + u];
                if (c == 0) continue;
                rowUsed[v] = 1;
                const int64_t* cu = mCwT.data() + u * w; // Cw[x][u] over x
                for (size_t x = 0; x < w; ++x)
                    tv[x] += cu[x] * c;
            }
        }
        // a[y][x] = sum_v Ch[y][v] t[v][x]
        for (size_t v = 0; v < h; ++v) {
            if (!rowUsed[v]) continue;
            const int64_t* tv = t.data() + v * w;
            for (size_t y = 0; y < h; ++y) {
                const int64_t c = mCh[y * h + v];
                int64_t* ay = ap + y * w;
                for (size_t x = 0; x < w; ++x)
                    ay[x] += c * tv[x];
            }
        }
    }
    const double unit = double(scale) * std::ldexp(1.0, -(2 * kBasisTransformFixedBits + (hadamard ? 1 : 0)));
    if (hadamard) {
        const int64_t *a0 = a.data(), *a1 = a0 + plane, *a2 = a1 + plane, *a3 = a2 + plane;
        for (size_t i = 0; i < plane; ++i) {
            // (-1)^popcount(c & p): rows of the 4-point Sylvester Hadamard matrix
            out[i * 4 + 0] = float(double(a0[i] + a1[i] + a2[i] + a3[i]) * unit);
            out[i * 4 + 1] = float(double(a0[i] - a1[i] + a2[i] - a3[i]) * unit);
            out[i * 4 + 2] = float(double(a0[i] + a1[i] - a2[i] - a3[i]) * unit);
            out[i * 4 + 3] = float(double(a0[i] - a1[i] - a2[i] + a3[i]) * unit);
        }
    } else {
        for (size_t i = 0; i < plane; ++i)
            for (size_t c = 0; c < ch; ++c)
                out[i * ch + c] = float(double(a[c * plane + i]) * unit);
    }
}

void decodeTransformRows(std::span<const std::byte> bytes, std::span<const uint32_t> rowLength,
                         std::span<const uint32_t> planeLength, std::span<int32_t> out,
                         const std::string& sourceName, int32_t maxMagnitude) {
    const std::string section = "BASE";
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            failIn(sourceName, section,
                   cat("transform rows truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(4, "the model count");
    const uint32_t modelCount = loadLe32(bytes.data());
    at = 4;
    if (modelCount % kBasisTransformContexts != 0 ||
        modelCount > uint32_t(kBasisTransformMaxClasses * kBasisTransformContexts))
        failIn(sourceName, section,
               cat(modelCount, " models (a multiple of ", kBasisTransformContexts, ", at most ",
                   kBasisTransformMaxClasses * kBasisTransformContexts, ")"));
    const Models models = loadModels(bytes, at, modelCount, [&](const std::string& what) {
        failIn(sourceName, section, "transform rows: " + what);
    });
    const size_t rowCount = rowLength.size();
    need(rowCount, "the row classes");
    std::vector<uint8_t> rowClass(rowCount);
    const uint32_t classCount = modelCount / kBasisTransformContexts;
    for (size_t i = 0; i < rowCount; ++i) {
        rowClass[i] = uint8_t(bytes[at + i]);
        if (rowClass[i] >= classCount)
            failIn(sourceName, section, cat("row ", i, " uses class ", rowClass[i], " of ", classCount));
    }
    at += rowCount;
    need(4, "the stream");
    const std::span<const std::byte> stream = bytes.subspan(at);
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (total != out.size() || planeLength.size() != rowCount)
        failIn(sourceName, section, cat("transform rows: ", total, " values for ", out.size()));
    if (total > kScoreMaxScoresPerByte * stream.size())
        failIn(sourceName, section, cat(total, " values cannot be coded in ", stream.size(), " bytes"));
    std::vector<std::vector<uint8_t>> lookup(models.size());
    std::vector<std::vector<Entry>> entries(models.size());
    for (size_t k = 0; k < models.size(); ++k)
        if (!models[k].empty() && !buildDecodeTables(models[k], lookup[k], entries[k]))
            failIn(sourceName, section, cat("model ", k, ": frequencies do not sum to ", kScoreProbScale));
    RansReader in(stream.data(), stream.data() + stream.size());
    size_t pos = 0;
    for (size_t r = 0; r < rowCount; ++r) {
        const size_t base = size_t(rowClass[r]) * kBasisTransformContexts;
        const uint32_t plane = planeLength[r];
        if (plane == 0 || rowLength[r] % plane != 0)
            failIn(sourceName, section, cat("transform rows: row ", r, " is not whole planes"));
        for (uint32_t p = 0; p < rowLength[r] / plane; ++p) {
            int32_t prev = 0, before = 0;
            for (uint32_t s = 0; s < plane; ++s) {
                const size_t k = base + size_t(basisTransformContext(prev, before, s));
                if (lookup[k].empty())
                    failIn(sourceName, section, cat("row ", r, " uses model ", k, ", which is empty"));
                int64_t q = 0;
                if (!in.value(lookup[k], entries[k], q))
                    failIn(sourceName, section, cat("transform rows: stream ends early in row ", r));
                if (q > maxMagnitude || -q > maxMagnitude)
                    failIn(
                        sourceName, section,
                        cat("row ", r, ": level ", q, " outside [-", maxMagnitude, ", ", maxMagnitude, "]"));
                out[pos++] = int32_t(q);
                before = prev;
                prev = int32_t(q);
            }
        }
    }
    if (!in.finished()) failIn(sourceName, section, "transform rows: stream does not decode to its end");
}

} // namespace eigenpack
