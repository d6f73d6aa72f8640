// Project panel: new / open / save / save-as, recent files, the volume or image folder in use and
// its info (dims, spacing, voxel type, value range, value window).
#pragma once

#include <string>

namespace eigenpack::studio {

struct App;

struct ProjectPanel {
    std::string pathInput;        // project file for open / save as
    std::string volumeInput;      // volume file (.json sidecar, .nrrd, .mhd/.mha)
    std::string imageFolderInput; // image-set folder (manifest.json)
    double windowLow = 0, windowHigh = 1;
    bool windowSynced = false; // windowLow/High show the loaded volume's window

    void draw(App& app);
};

} // namespace eigenpack::studio
