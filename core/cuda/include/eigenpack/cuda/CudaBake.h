// The streaming bake on the GPU (eigenpack_cuda): bands of rows of every view are produced in
// device memory (a DeviceBandSource, e.g. the CUDA ray caster rendering straight into it), each
// band's blocks are gathered, classified and solved on the device (GpuPcaContext: top-k block
// subspace iteration), and only the per-block results come back to the host -- means, bases,
// eigenvalues, scores -- never the views. The result is the pack bakePackStreamed gives, within
// the float precision of the GPU solve (the test, tests/cuda/BakeCuda_test.cpp, states it): the
// same block kinds except where a block's variance sits on the constant threshold, k from the
// same budget rule over the computed eigenvalues, and a reconstruction error equal to the
// discarded energy.
//
// What the GPU computes per block: min(k wanted, values, kGpuPcaMaxBlock) components for FixedK
// (k wanted = budget.fixedK), min(budget.maxK, values, kGpuPcaMaxBlock - guard) for
// ExplainedVariance (k then chosen among the computed ones: a maxK above that is capped).
// A FixedK wanting more than kGpuPcaMaxBlock, a view set of one view, or settings the GPU does not
// handle bake those blocks on the CPU from their gathered values (downloaded: the only time
// pixels come back), with the CPU bake's code (detail::bakeGatheredBlock).
#pragma once

#include "eigenpack/core/Bake.h"
#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <functional>

namespace eigenpack {

// Fills `deviceRgba` -- device memory of views x rowCount x width x 4 floats (premultiplied
// RGBA, view-major, rows top first), owned by the bake -- with rows [firstRow, firstRow +
// rowCount) of every view. Called once per band, in row order, on the calling thread. May throw.
using DeviceBandSource = std::function<void(int firstRow, int rowCount, float* deviceRgba)>;

struct GpuBakeSettings {
    int bandCellRows = 1; // rows of cells per band (bandCellRows * cellSize pixel rows)
    int guard = 8;        // extra subspace-iteration vectors (fewer where the block has fewer values)
    int iterations = 30;  // subspace iterations per band
};

struct GpuBakeStats {
    int bands = 0, bandRows = 0;
    int gpuBlocks = 0;              // blocks solved on the device
    int cpuBlocks = 0;              // blocks baked on the host from their downloaded values
    double produceSeconds = 0;      // inside the source (rendering), summed over bands
    double gatherSeconds = 0;       // gathering and classifying on the device
    double pcaSeconds = 0;          // the device PCA (with its result download)
    double hostSeconds = 0;         // filling the blocks on the host (and any CPU blocks)
    double wallSeconds = 0;         // the whole call
    size_t deviceBandBytes = 0;     // one band of all views on the device
    size_t downloadedBytes = 0;     // device-to-host bytes of per-block results (and CPU blocks' values)
    double maxRelativeResidual = 0; // max over bands of the PCA's |G v - theta v| / theta_max
};

// Bakes `viewSet` at width x height from device bands. Settings, progress ("pca": blocks done of
// the total, per band; cancel checked before every band) and errors as bakePackStreamed,
// including non-finite values (the band is then downloaded so the message names the view and
// the pixel); plus Error without a CUDA device. Memory on the device: about three bands of all
// views (the band, its gathered blocks, the PCA's Gram matrices).
PackModel gpuBakePackStreamed(const ViewSet& viewSet, int width, int height, const DeviceBandSource& source,
                              const BakeSettings& settings, const GpuBakeSettings& gpu = {},
                              const BakeProgress& progress = {}, GpuBakeStats* stats = nullptr);

} // namespace eigenpack
