// Hand-built PackModels for the pack writer/reader/reconstructor tests (the bake is tested
// elsewhere). Small on purpose: a 10x6 image in 4-pixel cells gives a 3x2 grid whose right
// column is 2 pixels wide and bottom row 2 pixels high, so clipped edge cells are always covered.
#pragma once

#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/PackFormat.h"
#include "eigenpack/player/PackModel.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace eigenpack::test {

// Full 64-byte block records (BLCK) even where the writer would write compact ones: for the
// tests of the record checks and of files as v1 / v2 writers laid them out.
inline const PackWriteOptions kFullRecords{.compactBlocks = false};
// ... and without the writer's reader-bounds check: for tests of what the reader refuses.
inline const PackWriteOptions kUncheckedFullRecords{.compactBlocks = false, .checkReadable = false};

// Rows of `basis` (k rows of n values) made orthonormal by Gram-Schmidt.
inline void orthonormalise(std::vector<float>& basis, int k, int n) {
    for (int j = 0; j < k; ++j) {
        float* row = basis.data() + size_t(j) * size_t(n);
        for (int p = 0; p < j; ++p) {
            const float* prev = basis.data() + size_t(p) * size_t(n);
            double dot = 0;
            for (int i = 0; i < n; ++i)
                dot += double(row[i]) * prev[i];
            for (int i = 0; i < n; ++i)
                row[i] -= float(dot) * prev[i];
        }
        double norm = 0;
        for (int i = 0; i < n; ++i)
            norm += double(row[i]) * row[i];
        for (int i = 0; i < n; ++i)
            row[i] = float(row[i] / std::sqrt(norm));
    }
}

// A model with every block kind, k from 1 to 3, random means in [0, 1], orthonormal bases and
// scores in [-2, 2]. Blocks are cell-major (channel-minor in per-channel mode); the first block
// is Empty and the second Constant, the rest Pca with k = 1 + (b % 3).
inline PackModel makeTestModel(ChannelMode mode, StorageType storage, unsigned seed = 1, int views = 5) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f), signedUnit(-1.0f, 1.0f);
    PackModel m;
    m.imageWidth = 10;
    m.imageHeight = 6;
    m.cellSize = 4;
    m.channelMode = mode;
    m.storage = storage;
    for (int v = 0; v < views; ++v)
        m.viewAzEl.push_back({3.6f * float(v), -80.0f + 20.0f * float(v % 9)});
    const int channelBlocks = mode == ChannelMode::JointRgba ? 1 : 4;
    uint32_t scoreCursor = 0;
    for (int cell = 0; cell < m.gridColumns() * m.gridRows(); ++cell) {
        for (int c = 0; c < channelBlocks; ++c) {
            BlockModel b;
            b.cell = cell;
            b.x = (cell % m.gridColumns()) * m.cellSize;
            b.y = (cell / m.gridColumns()) * m.cellSize;
            b.width = std::min(m.cellSize, m.imageWidth - b.x);
            b.height = std::min(m.cellSize, m.imageHeight - b.y);
            b.firstChannel = mode == ChannelMode::JointRgba ? 0 : c;
            b.channelCount = mode == ChannelMode::JointRgba ? 4 : 1;
            const size_t index = m.blocks.size();
            b.kind = index == 0 ? BlockKind::Empty : index == 1 ? BlockKind::Constant : BlockKind::Pca;
            b.k = b.kind == BlockKind::Pca ? 1 + int(index % 3) : 0;
            const int n = b.valueCount();
            if (b.kind != BlockKind::Empty)
                for (int i = 0; i < n; ++i)
                    b.mean.push_back(unit(rng));
            for (int i = 0; i < b.k * n; ++i)
                b.basis.push_back(signedUnit(rng));
            orthonormalise(b.basis, b.k, n);
            b.eigenvalues.assign(size_t(b.k), 0.0);
            b.totalEnergy = b.kind == BlockKind::Empty ? 0.0 : 0.5 + double(unit(rng));
            b.discardedEnergy = b.kind == BlockKind::Pca ? 0.1 * b.totalEnergy : b.totalEnergy;
            m.scoreOffset.push_back(scoreCursor);
            scoreCursor += uint32_t(b.k);
            m.blocks.push_back(std::move(b));
        }
    }
    m.scoresPerView = scoreCursor;
    for (size_t i = 0; i < size_t(views) * scoreCursor; ++i)
        m.scores.push_back(2.0f * signedUnit(rng));
    // Eigenvalues as sums over views of squared scores (PackModel's definition), descending order
    // is not required by the format.
    for (size_t b = 0; b < m.blocks.size(); ++b)
        for (int j = 0; j < m.blocks[b].k; ++j)
            for (int v = 0; v < views; ++v) {
                const double s = m.scores[size_t(v) * m.scoresPerView + m.scoreOffset[b] + size_t(j)];
                m.blocks[b].eigenvalues[size_t(j)] += s * s;
            }
    return m;
}

} // namespace eigenpack::test
