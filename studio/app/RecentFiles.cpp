#include "RecentFiles.h"

#include "eigenpack/core/AtomicFile.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

namespace eigenpack::studio {
namespace fs = std::filesystem;

fs::path studioConfigDir() {
    if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg)
        return fs::path(xdg) / "eigenpack-studio";
    if (const char* home = std::getenv("HOME"); home && *home)
        return fs::path(home) / ".config" / "eigenpack-studio";
    return fs::current_path() / ".eigenpack-studio";
}

void RecentFiles::load() {
    files.clear();
    std::ifstream in(store);
    if (!in) return;
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        for (const auto& f : j.at("files"))
            if (files.size() < kMaxFiles) files.emplace_back(f.get<std::string>());
    } catch (const std::exception&) {
        files.clear(); // a broken list is dropped, not fatal
    }
}

bool RecentFiles::add(const fs::path& file) {
    std::error_code ec;
    fs::path abs = fs::absolute(file, ec).lexically_normal();
    files.erase(std::remove(files.begin(), files.end(), abs), files.end());
    files.insert(files.begin(), abs);
    if (files.size() > kMaxFiles) files.resize(kMaxFiles);
    return save();
}

bool RecentFiles::save() const {
    try {
        nlohmann::json j;
        j["files"] = nlohmann::json::array();
        for (const auto& f : files)
            j["files"].push_back(f.string());
        fs::create_directories(store.parent_path());
        writeFileAtomic(store, j.dump(2));
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

} // namespace eigenpack::studio
