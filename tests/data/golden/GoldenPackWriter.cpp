// Writes one golden pack (tests/data/golden-vN.epk) from a small, fixed, hand-built model.
// Compiled once per format version against the pack writer that wrote that version
// (make-golden-packs.sh): v1 and v2 against an old commit's core/ (git history), v3 against
// today's core. So the three files are what those writers really wrote, not today's writer
// relabelled. GOLDEN_VERSION selects the model's fields, which the writers' PackModel grew over
// time (v2: scoreStep, basisInt8; v3: quantizedBasis renamed, meanStep).
//
// The model: 30x20 pixels, 8 px cells (4 x 3, the right and bottom ones clipped to 6 and 4 px),
// 8 views on a 4 x 2 azimuth x elevation grid, Empty, Constant and Pca blocks with k = 1..3, orthonormal
// basis rows (Gram-Schmidt of a fixed pseudo-random sequence), means and scores in a plausible range. Values
// are rounded to what each format stores, so the writer's own rounding is a no-op where it can be.
//   v1: joint RGBA, fp16 MEAN/BASE, float32 scores (SCOR), full BLCK records.
//   v2: per channel, int8 basis rows (basisStorage 3), quantised rANS-coded scores (QSCR).
//   v3: joint RGBA, coded basis rows with levels up to 2047 (basisStorage 5), coded means
//       (QMEA), QSCR with contexts, compact block records (CBLK).
#ifndef GOLDEN_VERSION
#error "define GOLDEN_VERSION (1, 2 or 3)"
#endif

#if GOLDEN_VERSION >= 3
#include "eigenpack/core/PackWriter.h"
#else
#include "eigenpack/PackWriter.h"
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <vector>

using namespace eigenpack;

namespace {

// xorshift64*: the same sequence on every compiler (no <random> distributions).
struct Sequence {
    uint64_t state;
    double next() { // [0, 1)
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        return double((state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
    }
};

float quantize(double v, double step) {
    return float(std::nearbyint(v / step) * step);
}

// Rows orthonormal in double precision, then rounded to float.
std::vector<float> orthonormalRows(int k, int n, Sequence& seq) {
    std::vector<double> rows(size_t(k) * size_t(n));
    for (int j = 0; j < k; ++j) {
        double* r = rows.data() + size_t(j) * size_t(n);
        for (int i = 0; i < n; ++i)
            r[i] =
                seq.next() - 0.5 + 0.6 * std::sin(0.05 * (j + 1) * i); // smooth + noise, like an eigen-image
        for (int p = 0; p < j; ++p) {
            const double* q = rows.data() + size_t(p) * size_t(n);
            double dot = 0;
            for (int i = 0; i < n; ++i)
                dot += r[i] * q[i];
            for (int i = 0; i < n; ++i)
                r[i] -= dot * q[i];
        }
        double norm = 0;
        for (int i = 0; i < n; ++i)
            norm += r[i] * r[i];
        norm = std::sqrt(norm);
        for (int i = 0; i < n; ++i)
            r[i] /= norm;
    }
    return std::vector<float>(rows.begin(), rows.end());
}

PackModel goldenModel() {
    const int version = GOLDEN_VERSION;
    PackModel m;
    m.imageWidth = 30;
    m.imageHeight = 20;
    m.cellSize = 8;
    m.channelMode = version == 2 ? ChannelMode::PerChannel : ChannelMode::JointRgba;
    m.storage = StorageType::Float16;
    for (int e = 0; e < 2; ++e)
        for (int a = 0; a < 4; ++a)
            m.viewAzEl.push_back({float(a * 90), e == 0 ? -20.0f : 20.0f});
    const int views = int(m.viewAzEl.size());
    const double scoreStep = 1.0 / 64;
    Sequence seq{0x9E3779B97F4A7C15ull + uint64_t(version)};
    const int channelBlocks = m.channelMode == ChannelMode::JointRgba ? 1 : 4;
    std::vector<std::vector<float>> blockScores; // per block: views x k
    for (int cell = 0; cell < m.gridColumns() * m.gridRows(); ++cell)
        for (int c = 0; c < channelBlocks; ++c) {
            BlockModel b;
            b.cell = cell;
            b.x = (cell % m.gridColumns()) * m.cellSize;
            b.y = (cell / m.gridColumns()) * m.cellSize;
            b.width = std::min(m.cellSize, m.imageWidth - b.x);
            b.height = std::min(m.cellSize, m.imageHeight - b.y);
            b.firstChannel = channelBlocks == 1 ? 0 : c;
            b.channelCount = channelBlocks == 1 ? 4 : 1;
            // Cell 0 transparent, cell 5 flat, the rest PCA with k cycling 1..3 (per channel: the
            // alpha block of odd cells flat as well).
            const bool empty = cell == 0;
            const bool flat = cell == 5 || (channelBlocks == 4 && c == 3 && cell % 2 == 1);
            b.kind = empty ? BlockKind::Empty : flat ? BlockKind::Constant : BlockKind::Pca;
            b.k = b.kind == BlockKind::Pca ? 1 + (cell + c) % 3 : 0;
            const int n = b.valueCount();
            if (!empty) {
                b.mean.resize(size_t(n));
                for (int i = 0; i < n; ++i)
                    b.mean[size_t(i)] = float(0.25 + 0.2 * std::sin(0.02 * i + cell) + 0.1 * seq.next());
            }
            b.basis = orthonormalRows(b.k, n, seq);
            std::vector<float> s(size_t(views) * size_t(b.k));
            for (int v = 0; v < views; ++v)
                for (int j = 0; j < b.k; ++j)
                    s[size_t(v) * size_t(b.k) + size_t(j)] = float(
                        (1.5 / (j + 1)) * std::cos(0.7 * v + j + 0.3 * cell) + 0.2 * (seq.next() - 0.5));
            blockScores.push_back(std::move(s));
            m.blocks.push_back(std::move(b));
        }

    // Round to what each format stores.
    for (BlockModel& b : m.blocks) {
        const size_t n = size_t(b.valueCount());
#if GOLDEN_VERSION >= 2
        {
            const double maxLevel = version == 2 ? 127 : 2047;
            b.basisScale.resize(size_t(b.k));
            for (int j = 0; j < b.k; ++j) {
                float* r = b.basis.data() + size_t(j) * n;
                float peak = 0;
                for (size_t i = 0; i < n; ++i)
                    peak = std::max(peak, std::fabs(r[i]));
                const float scale = float(peak / maxLevel);
                b.basisScale[size_t(j)] = scale;
                for (size_t i = 0; i < n; ++i)
                    r[i] = float(std::nearbyint(double(r[i]) / scale)) * scale;
            }
        }
#endif
        if (version == 3)
            for (float& v : b.mean)
                v = quantize(v, 1.0 / 1024);
    }
    uint32_t offset = 0;
    for (const BlockModel& b : m.blocks) {
        m.scoreOffset.push_back(offset);
        offset += uint32_t(b.k);
    }
    m.scoresPerView = offset;
    m.scores.assign(size_t(views) * offset, 0.0f);
    for (size_t bi = 0; bi < m.blocks.size(); ++bi) {
        BlockModel& b = m.blocks[bi];
        b.eigenvalues.assign(size_t(b.k), 0.0);
        for (int v = 0; v < views; ++v)
            for (int j = 0; j < b.k; ++j) {
                const float raw = blockScores[bi][size_t(v) * size_t(b.k) + size_t(j)];
                const float s = version >= 2 ? quantize(raw, scoreStep) : raw;
                m.scores[size_t(v) * offset + m.scoreOffset[bi] + size_t(j)] = s;
                b.eigenvalues[size_t(j)] += double(s) * s;
            }
        for (double e : b.eigenvalues)
            b.totalEnergy += e;
        b.discardedEnergy = 0;
    }
#if GOLDEN_VERSION >= 2
    m.scoreStep = float(scoreStep);
#endif
#if GOLDEN_VERSION == 2
    m.basisInt8 = true;
#elif GOLDEN_VERSION >= 3
    m.quantizedBasis = true;
    m.meanStep = float(1.0 / 1024);
#endif
    return m;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s OUT.epk\n", argv[0]);
        return 2;
    }
    try {
        const std::vector<std::byte> bytes = serializePack(goldenModel());
        std::ofstream out(argv[1], std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        if (!out) {
            std::fprintf(stderr, "%s: cannot write\n", argv[1]);
            return 1;
        }
        std::printf("%s: %zu bytes (format v%d)\n", argv[1], bytes.size(), GOLDEN_VERSION);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
