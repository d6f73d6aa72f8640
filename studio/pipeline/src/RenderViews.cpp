#include "eigenpack/pipeline/RenderViews.h"

#include "eigenpack/player/Error.h"

namespace eigenpack {

ImageSet renderViews(const Project& project, const Volume& volume, const ViewSet& views,
                     const RenderViewsControl& control) {
    ImageSet set;
    set.viewSet = views;
    const RayCaster caster(volume, project.transferFunction, project.render);
    const int n = set.viewSet.size();
    set.images.resize(size_t(n));
    RenderStats total;
    for (int i = 0; i < n; ++i) {
        if (control.cancel && *control.cancel) throw Error("render cancelled");
        RenderStats stats;
        set.images[size_t(i)] =
            caster.render(set.viewSet[i].camera, project.imageWidth, project.imageHeight, &stats);
        total.rays += stats.rays;
        total.samples += stats.samples;
        total.seconds += stats.seconds;
        if (control.progress) control.progress(i + 1, n);
    }
    if (control.stats) *control.stats = total;
    return set;
}

ImageSet renderViews(const Project& project, const Volume& volume, const RenderViewsControl& control) {
    return renderViews(project, volume, projectViewSet(project, volume), control);
}

} // namespace eigenpack
