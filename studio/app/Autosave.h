// Autosave side files: `<project>.autosave` next to the project, the project JSON as it was at
// the last autosave, written atomically. A newer autosave than its project means the studio
// stopped without saving (a crash or kill); opening the project then offers to recover it.
#pragma once

#include "eigenpack/pipeline/Project.h"

#include <filesystem>

namespace eigenpack::studio {

std::filesystem::path autosavePath(const std::filesystem::path& projectFile);
// For the tests of "nothing lost" (docs/reliability.md): SIGKILL the studio inside the write --
// MidWrite with half the new autosave in its temporary file, BeforeRename with all of it there but
// not yet renamed over the previous autosave. None: an ordinary write.
enum class AutosaveKill { None, MidWrite, BeforeRename };

// Writes projectToJson(project) to autosavePath(project.file) atomically (writeFileAtomic: a kill
// at any moment leaves the previous autosave or the new one; the next write removes the temporary
// files killed writes left). Throws Error naming the file.
void writeAutosave(const Project& project, AutosaveKill kill = AutosaveKill::None);
// True when the autosave exists and is newer than the project file (or the project is gone).
bool autosaveIsNewer(const std::filesystem::path& projectFile);
// The autosaved project; relative paths resolve against the project's folder. Throws Error.
Project loadAutosave(const std::filesystem::path& projectFile);
void removeAutosave(const std::filesystem::path& projectFile); // no error when absent

} // namespace eigenpack::studio
