#include "eigenpack/cuda/BakeProjectCuda.h"

#include "eigenpack/renderer/RayCaster.h"

namespace eigenpack {

BakedPack bakeProjectOnGpu(const Project& project, const Volume& volume, const BakeRequest& request,
                           const GpuBakeSettings& gpu, const BakeProgress& progress, GpuBakeStats* stats,
                           CudaRenderStats* render) {
    const ViewSet viewSet = projectViewSet(project, volume);
    const RayCaster caster(volume, project.transferFunction, project.render);
    CudaRayCaster device(caster);
    std::vector<Camera> cameras;
    cameras.reserve(size_t(viewSet.size()));
    for (int v = 0; v < viewSet.size(); ++v)
        cameras.push_back(viewSet[v].camera);
    const int w = project.imageWidth, h = project.imageHeight;
    CudaRenderStats rs;
    const DeviceBandSource source = [&](int firstRow, int rowCount, float* deviceRgba) {
        device.renderRowsInto(cameras, w, h, firstRow, rowCount, deviceRgba, &rs);
    };
    PackModel full =
        gpuBakePackStreamed(viewSet, w, h, source, fullBakeSettings(request), gpu, progress, stats);
    if (render) *render = rs;
    return applyBudget(std::move(full), request, progress);
}

} // namespace eigenpack
