#include "GoldenPacks.h"

#include "eigenpack/player/Error.h"
#include "eigenpack/player/NovelView.h"
#include "eigenpack/player/Reconstructor.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

namespace eigenpack::test {

namespace {
std::filesystem::path manifestPath() {
    return goldenDataDir() / "golden-packs.txt";
}
} // namespace

std::filesystem::path goldenDataDir() {
    return std::filesystem::path(EIGENPACK_SOURCE_DIR) / "tests" / "data";
}

std::vector<GoldenEntry> readGoldenManifest() {
    const std::filesystem::path path = manifestPath();
    std::ifstream in(path);
    if (!in) throw Error(path, "cannot open the golden manifest");
    std::vector<GoldenEntry> out;
    std::string line;
    for (int lineNo = 1; std::getline(in, line); ++lineNo) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream s(line);
        GoldenEntry e;
        int mode = 0;
        if (!(s >> e.file >> e.version >> e.expected >> e.view >> e.azimuthDeg >> e.elevationDeg >> mode))
            throw Error(path, "line " + std::to_string(lineNo) +
                                  ": expected FILE VERSION EXPECTED VIEW AZ EL MODE");
        e.mode = mode == 0 ? BlendMode::Nearest : BlendMode::Bilinear;
        std::vector<uint64_t> hashes;
        for (std::string h; s >> h;)
            hashes.push_back(std::stoull(h, nullptr, 16));
        if (hashes.size() < 2) throw Error(path, "line " + std::to_string(lineNo) + ": too few hashes");
        e.blendHash = hashes.back();
        hashes.pop_back();
        e.viewHashes = std::move(hashes);
        out.push_back(std::move(e));
    }
    if (out.empty()) throw Error(path, "no golden packs listed");
    return out;
}

void writeGoldenManifest(const std::vector<GoldenEntry>& entries) {
    std::ofstream out(manifestPath());
    out << "# Golden packs and their expected reference reconstructions (tests/player/GoldenPacks.h).\n"
           "# Written by EIGENPACK_UPDATE_GOLDEN=1 build/tests/player/player_tests "
           "--gtest_filter='GoldenPack.*'\n"
           "# FILE VERSION EXPECTED VIEW AZIMUTH ELEVATION MODE SCORES_HASH_0 .. SCORES_HASH_{views-1} "
           "BASIS_HASH\n";
    for (const GoldenEntry& e : entries) {
        out << e.file << ' ' << e.version << ' ' << e.expected << ' ' << e.view << ' ' << e.azimuthDeg << ' '
            << e.elevationDeg << ' ' << (e.mode == BlendMode::Nearest ? 0 : 1);
        char hex[17];
        for (uint64_t h : e.viewHashes) {
            std::snprintf(hex, sizeof hex, "%016" PRIx64, h);
            out << ' ' << hex;
        }
        std::snprintf(hex, sizeof hex, "%016" PRIx64, e.blendHash);
        out << ' ' << hex << '\n';
    }
    if (!out) throw Error(manifestPath(), "cannot write the golden manifest");
}

std::vector<std::byte> readBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path, "cannot open");
    std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::byte> out(raw.size());
    std::transform(raw.begin(), raw.end(), out.begin(), [](char c) { return std::byte(uint8_t(c)); });
    return out;
}

void writeBytes(const std::filesystem::path& path, std::span<const std::byte> bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    if (!out) throw Error(path, "cannot write");
}

uint64_t fnv1a64(std::span<const uint8_t> bytes) {
    uint64_t h = 14695981039346656037ull;
    for (uint8_t b : bytes)
        h = (h ^ b) * 1099511628211ull;
    return h;
}

std::vector<uint8_t> toRgba8(std::span<const float> values) {
    std::vector<uint8_t> out(values.size());
    for (size_t i = 0; i < values.size(); ++i)
        out[i] = uint8_t(std::lround(std::clamp(values[i], 0.0f, 1.0f) * 255.0f));
    return out;
}

std::vector<uint8_t> referenceViewRgba8(const PackModel& model, int view) {
    const ImageRGBA image = reconstructView(model, view);
    return toRgba8(image.rgba);
}

std::vector<uint8_t> referenceScoresRgba8(const PackModel& model, std::span<const float> scores) {
    ImageRGBA image;
    reconstructFromScores(model, scores, image);
    return toRgba8(image.rgba);
}

SurroundingViews surroundingOf(const PackModel& model, float azimuthDeg, float elevationDeg, BlendMode mode) {
    if (mode == BlendMode::Nearest) return nearestView(model.viewAzEl, azimuthDeg, elevationDeg);
    if (const auto grid = detectViewGrid(model.viewAzEl))
        return surroundingOnGrid(*grid, azimuthDeg, elevationDeg);
    return surroundingScattered(model.viewAzEl, azimuthDeg, elevationDeg);
}

} // namespace eigenpack::test
