// The whole bake of a project on the GPU (eigenpack_pipeline_cuda, EIGENPACK_WITH_CUDA): the
// project's views rendered band by band by the CUDA ray caster straight into the GPU bake
// (CudaBake.h: gather, classify and PCA on the device, only per-block results to the host),
// then the project's budget on the host (applyBudget: the planner and the pack's coding).
// `eigenpack bake PROJECT --render-stream --device cuda` and `raycast_cuda_bench bake` run it.
#pragma once

#include "eigenpack/cuda/CudaBake.h"
#include "eigenpack/cuda/CudaRayCaster.h"
#include "eigenpack/pipeline/BakeProject.h"
#include "eigenpack/pipeline/Project.h"

namespace eigenpack {

// The same pack as bakeProjectStreamed(project, volume, request, ...) within the GPU bake's
// precision (CudaBake.h). `stats` (optional) receives the GPU bake's stage times, `render`
// (optional) the ray caster's. Throws Error without a CUDA device, on bad settings, an
// impossible budget, non-finite views or cancel.
BakedPack bakeProjectOnGpu(const Project& project, const Volume& volume, const BakeRequest& request,
                           const GpuBakeSettings& gpu = {}, const BakeProgress& progress = {},
                           GpuBakeStats* stats = nullptr, CudaRenderStats* render = nullptr);

} // namespace eigenpack
