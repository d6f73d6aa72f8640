#include "Autosave.h"

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/player/Error.h"

#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace eigenpack::studio {
namespace fs = std::filesystem;

fs::path autosavePath(const fs::path& projectFile) {
    fs::path p = projectFile;
    p += ".autosave";
    return p;
}

void writeAutosave(const Project& project, AutosaveKill kill) {
    const std::string text = projectToJson(project).dump(2);
    if (kill == AutosaveKill::None) {
        writeFileAtomic(autosavePath(project.file), text);
        return;
    }
    writeFileAtomicVia(autosavePath(project.file), [&](const fs::path& tmp) {
        {
            std::ofstream out(tmp, std::ios::binary);
            out << (kill == AutosaveKill::MidWrite ? text.substr(0, text.size() / 2) : text);
        }
        std::fflush(nullptr);
        std::raise(SIGKILL); // no destructors, no clean-up: what a crash mid-save leaves
    });
}

bool autosaveIsNewer(const fs::path& projectFile) {
    std::error_code ec;
    const fs::path a = autosavePath(projectFile);
    if (!fs::exists(a, ec)) return false;
    if (!fs::exists(projectFile, ec)) return true;
    return fs::last_write_time(a, ec) > fs::last_write_time(projectFile, ec);
}

Project loadAutosave(const fs::path& projectFile) {
    const fs::path a = autosavePath(projectFile);
    std::ifstream in(a);
    if (!in) throw Error(a, "cannot read the autosave");
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text.str());
    } catch (const nlohmann::json::exception& e) {
        throw Error(a, std::string("autosave is not valid JSON: ") + e.what());
    }
    // Parsed as if it were the project file, so relative volume paths mean the same.
    return projectFromJson(j, projectFile);
}

void removeAutosave(const fs::path& projectFile) {
    std::error_code ec;
    fs::remove(autosavePath(projectFile), ec);
}

} // namespace eigenpack::studio
