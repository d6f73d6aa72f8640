// The default project shrunk to 12 x 3 views of 40 x 40 (fast): what the pipeline bake tests
// render and bake (BakeProjectAlpha_test, BestCellSize_test).
#pragma once

#include "TestSupport.h"
#include "eigenpack/pipeline/Project.h"

namespace eigenpack::test {

inline Project smallDefaultProject() {
    Project p = loadProject(sourceDir() / "projects/default/project.json");
    p.viewSet.azimuthCount = 12;
    p.viewSet.elevationCount = 3;
    p.imageWidth = p.imageHeight = 40;
    p.bake.threads = 2;
    p.volume.phantomSize = 48;
    p.volume.phantomSupersample = 1;
    return p;
}

} // namespace eigenpack::test
