// Autosave side files: `<project>.autosave` next to the project, the project JSON as it was at
// the last autosave, written atomically. A newer autosave than its project means the studio
// stopped without saving (a crash or kill); opening the project then offers to recover it.
#pragma once

#include "eigenpack/pipeline/Project.h"

#include <filesystem>

namespace eigenpack::studio {

std::filesystem::path autosavePath(const std::filesystem::path& projectFile);
// Writes projectToJson(project) to autosavePath(project.file). Throws Error naming the file.
void writeAutosave(const Project& project);
// True when the autosave exists and is newer than the project file (or the project is gone).
bool autosaveIsNewer(const std::filesystem::path& projectFile);
// The autosaved project; relative paths resolve against the project's folder. Throws Error.
Project loadAutosave(const std::filesystem::path& projectFile);
void removeAutosave(const std::filesystem::path& projectFile); // no error when absent

} // namespace eigenpack::studio
