// Project panel: new / open / save / save-as, recent files, the volume or image folder in use and
// its info (dims, spacing, voxel type, value range, value window).
#pragma once

#include "eigenpack/io/ImageFolderImport.h"

#include <filesystem>
#include <string>

namespace eigenpack::studio {

struct App;

struct ProjectPanel {
    std::string pathInput;        // project file for open / save as
    std::string volumeInput;      // volume file (any loadVolume format) or DICOM folder
    std::string gridInput;        // OpenVDB grid / .vti array (empty: density / active scalars)
    std::string imageFolderInput; // image-set folder (manifest.json), or renders to import
    // A folder without manifest.json waits here for its layout (App::openImageFolder).
    std::filesystem::path layoutDir;
    ImportLayout layout;
    std::string layoutFileInput;
    double windowLow = 0, windowHigh = 1;
    bool windowSynced = false; // windowLow/High show the loaded volume's window

    void draw(App& app);
    void askLayout(const std::filesystem::path& dir) {
        layoutDir = dir;
        imageFolderInput = dir.string();
    }

  private:
    void drawLayoutQuestion(App& app);
};

} // namespace eigenpack::studio
