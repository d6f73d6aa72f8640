// Recently opened projects, newest first, kept in <config>/recent.json where <config> is
// $XDG_CONFIG_HOME/eigenpack-studio (or ~/.config/eigenpack-studio).
#pragma once

#include <filesystem>
#include <vector>

namespace eigenpack::studio {

std::filesystem::path studioConfigDir();

struct RecentFiles {
    static constexpr size_t kMaxFiles = 10;
    std::vector<std::filesystem::path> files;
    std::filesystem::path store; // the JSON file

    // Reads `store` (a missing or malformed file gives an empty list: it is only a convenience).
    void load();
    // Moves `file` (made absolute) to the front and saves. Write errors are returned, not thrown.
    bool add(const std::filesystem::path& file);
    bool save() const;
};

} // namespace eigenpack::studio
