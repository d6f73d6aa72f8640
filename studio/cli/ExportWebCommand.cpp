// eigenpack export-web PACK -o DIR: a self-contained web player folder (page, scripts,
// WebAssembly module, shared shader, the pack and a player-config.json naming it) that plays the
// pack from any static file server. The web files are the build's player/web output
// (EIGENPACK_WEB_DIR, set by player/web/CMakeLists.txt when emcc is found); --web-dir or the
// EIGENPACK_WEB_DIR environment variable point elsewhere (an installed copy).
#include "Commands.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PlayerPack.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

namespace eigenpack::cli {
namespace {

#ifdef EIGENPACK_WEB_DIR
constexpr const char* kBuiltWebDir = EIGENPACK_WEB_DIR;
#else
constexpr const char* kBuiltWebDir = "";
#endif

// What the page needs to run; checked before anything is written.
constexpr const char* kRequiredWebFiles[] = {"index.html", "eigenpack_player.js", "eigenpack_player.wasm",
                                             "js/player.js", "shaders/reconstruct.glsl"};

fs::path findWebDir(const std::string& option) {
    fs::path dir = option;
    if (dir.empty())
        if (const char* env = std::getenv("EIGENPACK_WEB_DIR")) dir = env;
    if (dir.empty()) dir = kBuiltWebDir;
    if (dir.empty())
        throw Error("export-web: this eigenpack was built without the web player (EIGENPACK_WITH_WEB needs "
                    "emscripten's emcc); pass --web-dir DIR");
    for (const char* f : kRequiredWebFiles)
        if (!fs::is_regular_file(dir / f))
            throw Error(dir / f,
                        "web player file missing (build the eigenpack_web target, or pass --web-dir)");
    return dir;
}

// JSON string contents for a file name (quotes and backslashes escaped, controls dropped).
std::string jsonEscape(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) >= 0x20) out += c;
    }
    return out;
}

} // namespace

void addExportWebCommand(CLI::App& app) {
    struct Options {
        std::string pack;
        std::string out;
        std::string webDir;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("export-web", "Write a self-contained web player folder for a pack");
    cmd->add_option("pack", o->pack, "Pack file")->required();
    cmd->add_option("-o,--out", o->out, "Output folder (created; files of the same name are replaced)")
        ->required();
    cmd->add_option("--web-dir", o->webDir, "The built web player (default: this build's player/web output)");
    cmd->callback([o] {
        // Parse the pack with the player library the page runs, so a pack the page would refuse is
        // refused here, with the same message.
        const PlayerPack pack = PlayerPack::fromFile(o->pack);
        const fs::path webDir = findWebDir(o->webDir);
        const fs::path out = o->out;
        std::error_code ec;
        fs::create_directories(out, ec);
        if (ec) throw Error(out, "cannot create the folder: " + ec.message());
        fs::copy(webDir, out, fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error(out, "cannot copy the web player from " + webDir.string() + ": " + ec.message());
        const std::string packName = fs::path(o->pack).filename().string();
        fs::copy_file(o->pack, out / packName, fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error(out / packName, "cannot copy the pack: " + ec.message());
        // The page opens this pack when the URL names none (?pack= still wins).
        {
            std::ofstream config(out / "player-config.json");
            config << "{\"pack\": \"" << jsonEscape(packName) << "\"}\n";
            if (!config) throw Error(out / "player-config.json", "write failed");
        }
        std::printf("%s (%dx%d, %d views, %.2f MB) -> %s: open http://HOST/.../index.html from any static "
                    "file server (file:// blocks fetch)\n",
                    o->pack.c_str(), pack.runtime().imageWidth, pack.runtime().imageHeight, pack.viewCount(),
                    double(pack.fileBytes()) / 1e6, out.string().c_str());
    });
}

} // namespace eigenpack::cli
