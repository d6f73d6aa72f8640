#include "RuntimeFigures.h"

#include "Progress.h"
#include "eigenpack/pipeline/RuntimeEstimateJson.h"
#include "eigenpack/player/PlayerPack.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <unistd.h>

namespace eigenpack::cli {
namespace fs = std::filesystem;

namespace {

// build/studio/cli/eigenpack -> build/studio/player/eigenpack-player
fs::path playerExecutable() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return {};
    const fs::path candidate = self.parent_path().parent_path() / "player/eigenpack-player";
    return fs::exists(candidate, ec) ? candidate : fs::path();
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::optional<MeasuredPlayer> measurePlayer(const fs::path& pack, std::string& note) {
    const fs::path player = playerExecutable();
    if (player.empty()) {
        note = "eigenpack-player is not built beside this CLI";
        return std::nullopt;
    }
    std::string command = shellQuote(player.string()) + " " + shellQuote(fs::absolute(pack).string()) +
                          " --bench 120 --json --no-hud --size 640x480 2>/dev/null";
    if (!std::getenv("DISPLAY")) {
        if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) {
            note = "no DISPLAY and no xvfb-run";
            return std::nullopt;
        }
        command = "xvfb-run -a -s '-screen 0 1280x800x24' " + command;
    }
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
    if (!pipe) {
        note = "could not start eigenpack-player";
        return std::nullopt;
    }
    std::string out;
    std::array<char, 4096> buffer{};
    while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe.get()))
        out.append(buffer.data(), n);
    const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
    if (j.is_discarded() || !j.contains("frameMs")) {
        note = "eigenpack-player --bench gave no result";
        return std::nullopt;
    }
    MeasuredPlayer m;
    m.frameMs = j["frameMs"].value("mean", 0.0);
    m.reconstructMs = j["reconstructMs"].value("mean", 0.0);
    m.renderer = j.value("renderer", std::string("?"));
    m.frames = j.value("frames", 0);
    return m;
}

} // namespace

RuntimeFigures runtimeFigures(std::span<const std::byte> packBytes, const fs::path& packPath, bool measure) {
    const PlayerPack pack = PlayerPack::fromBytes(packBytes, packPath.string());
    RuntimeFigures f;
    const GpuBasisFormat chosen = pack.recommendedGpuFormat();
    f.estimate = estimateRuntime(pack, chosen);
    f.other = estimateRuntime(pack, chosen == GpuBasisFormat::Float16 ? GpuBasisFormat::Snorm8
                                                                      : GpuBasisFormat::Float16);
    if (measure)
        f.measured = measurePlayer(packPath, f.measuredNote);
    else
        f.measuredNote = "not measured (--player-bench)";
    return f;
}

std::string runtimeFiguresText(const RuntimeFigures& f) {
    const RuntimeEstimate& e = f.estimate;
    std::string s;
    char line[256];
    std::snprintf(line, sizeof(line), "runtime  player textures %s (%s would need GPU %s)\n",
                  gpuBasisFormatName(e.format).data(), gpuBasisFormatName(f.other.format).data(),
                  formatBytes(double(f.other.gpuBytes)).c_str());
    s += line;
    std::snprintf(line, sizeof(line), "  memory disk %s, GPU %s, CPU %s: %.2fx the file\n",
                  formatBytes(double(e.fileBytes)).c_str(), formatBytes(double(e.gpuBytes)).c_str(),
                  formatBytes(double(e.cpuBytes)).c_str(), e.memoryRatio());
    s += line;
    std::snprintf(line, sizeof(line), "  frame   reads %s per reconstructed frame\n",
                  formatBytes(double(e.bytesPerFrame)).c_str());
    s += line;
    if (f.measured) {
        std::snprintf(line, sizeof(line),
                      "  GL      %.2f ms per frame measured (%.0f FPS; reconstruction %.2f ms) on %s\n",
                      f.measured->frameMs, f.measured->frameMs > 0 ? 1000.0 / f.measured->frameMs : 0.0,
                      f.measured->reconstructMs, f.measured->renderer.c_str());
        s += line;
    } else {
        s += "  GL      " + f.measuredNote + "\n";
    }
    for (const ModelledFrame& m : e.modelled) {
        std::snprintf(line, sizeof(line), "  model   %-36s %7.2f ms  %6.0f FPS\n", m.device.c_str(), m.ms,
                      m.fps);
        s += line;
    }
    return s;
}

nlohmann::json runtimeFiguresJson(const RuntimeFigures& f) {
    nlohmann::json j = runtimeEstimateJson(f.estimate);
    j["other_format"] = runtimeEstimateJson(f.other);
    if (f.measured)
        j["measured"] = {{"frame_ms", f.measured->frameMs},
                         {"reconstruct_ms", f.measured->reconstructMs},
                         {"renderer", f.measured->renderer},
                         {"frames", f.measured->frames}};
    else
        j["measured"] = nullptr;
    return j;
}

} // namespace eigenpack::cli
