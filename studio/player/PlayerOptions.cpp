#include "PlayerOptions.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/StringCat.h"

#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace eigenpack::desktop {

namespace {

constexpr const char* kHelp =
    "eigenpack-player PACK.epk [options]\n"
    "  --views DIR            stored renders (image set) for the error overlay\n"
    "  --screenshot OUT.png   render one frame and write it (headless: run under xvfb-run)\n"
    "  --bench N [--json]     time an orbit of N frames: frame, reconstruction and decode ms\n"
    "  --quality DIR [--every N]  PSNR of the GPU path on every Nth stored view (JSON)\n"
    "  --azimuth A --elevation E --distance D   camera (degrees, world units)\n"
    "  --size WxH             framebuffer size (default 1280x720)\n"
    "  --blend bilinear|nearest   blending of the stored views (default bilinear)\n"
    "  --format auto|fp16|snorm8|nibble4|nibble4w   basis texture format (default auto: the\n"
    "                         smallest that keeps the pack's quality, chooseGpuBasisFormat)\n"
    "  --path fragment|compute    reconstruction pass (compute needs GL 4.3)\n"
    "  --no-hud               no overlay\n";

float parseFloat(std::string_view option, const char* text) {
    char* end = nullptr;
    const float v = std::strtof(text, &end);
    if (end == text || *end != '\0') throw Error(cat(std::string(option), ": not a number: ", text));
    return v;
}

} // namespace

std::optional<PlayerOptions> parsePlayerOptions(int argc, char** argv) {
    PlayerOptions o;
    for (int i = 1; i < argc; ++i) {
        const std::string_view a = argv[i];
        const auto value = [&]() -> const char* {
            if (i + 1 >= argc) throw Error(cat(std::string(a), " needs a value"));
            return argv[++i];
        };
        if (a == "--help" || a == "-h") {
            std::fputs(kHelp, stdout);
            return std::nullopt;
        } else if (a == "--views") {
            o.views = value();
        } else if (a == "--screenshot") {
            o.screenshot = value();
        } else if (a == "--bench") {
            o.benchFrames = int(parseFloat(a, value()));
            if (o.benchFrames < 1) throw Error("--bench: the frame count must be at least 1");
        } else if (a == "--quality") {
            o.quality = value();
        } else if (a == "--every") {
            o.qualityEvery = int(parseFloat(a, value()));
            if (o.qualityEvery < 1) throw Error("--every: must be at least 1");
        } else if (a == "--json") {
            o.json = true;
        } else if (a == "--no-hud") {
            o.hud = false;
        } else if (a == "--azimuth") {
            o.azimuthDeg = parseFloat(a, value());
        } else if (a == "--elevation") {
            o.elevationDeg = parseFloat(a, value());
        } else if (a == "--distance") {
            o.distance = parseFloat(a, value());
        } else if (a == "--size") {
            const std::string s = value();
            const size_t x = s.find('x');
            if (x == std::string::npos) throw Error(cat("--size: expected WxH, got ", s));
            o.width = int(parseFloat(a, s.substr(0, x).c_str()));
            o.height = int(parseFloat(a, s.substr(x + 1).c_str()));
            if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
                throw Error(cat("--size: ", s, " is outside 16..8192 per side"));
        } else if (a == "--blend") {
            const std::string_view v = value();
            if (v == "bilinear")
                o.blend = BlendMode::Bilinear;
            else if (v == "nearest")
                o.blend = BlendMode::Nearest;
            else
                throw Error(cat("--blend: expected bilinear or nearest, got ", std::string(v)));
        } else if (a == "--format") {
            const std::string_view v = value();
            GpuBasisFormat f{};
            if (v == "auto")
                o.format.reset();
            else if (parseGpuBasisFormat(v, f))
                o.format = f;
            else
                throw Error(
                    cat("--format: expected auto, fp16, snorm8, nibble4 or nibble4w, got ", std::string(v)));
        } else if (a == "--path") {
            const std::string_view v = value();
            if (v == "fragment")
                o.path = gl::GlReconstructPath::Fragment;
            else if (v == "compute")
                o.path = gl::GlReconstructPath::Compute;
            else
                throw Error(cat("--path: expected fragment or compute, got ", std::string(v)));
        } else if (a.starts_with("--")) {
            throw Error(cat("unknown option ", std::string(a), " (see --help)"));
        } else if (o.pack.empty()) {
            o.pack = std::string(a);
        } else {
            throw Error(cat("more than one pack given: ", std::string(a)));
        }
    }
    if (o.pack.empty()) throw Error("no pack given (eigenpack-player PACK.epk; --help for options)");
    return o;
}

} // namespace eigenpack::desktop
