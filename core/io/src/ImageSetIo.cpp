#include "eigenpack/io/ImageSetIo.h"

#include "eigenpack/core/AtomicFile.h"
#include "eigenpack/core/JsonInt.h"
#include "eigenpack/core/ParallelFor.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <system_error>
#include <unistd.h>

namespace eigenpack {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kManifestName = "manifest.json";
constexpr const char* kFormat = "eigenpack-imageset";
constexpr int kVersion = 1;
// EXR/PNG encoding dominates; two threads halve a 900-view save on the 2-core target machines
// without fighting the renderer for more.
constexpr int kIoThreads = 2;

// Runs task(i) for every i in [0, count) on kIoThreads threads (parallelFor: the caller's is
// worker 0). progress runs on the calling thread only; an exception stops the remaining work and
// the lowest failing view's is rethrown, so a corrupt file is named the same way on every run.
void forEachParallel(int count, const std::function<void(int)>& task,
                     const std::function<void(int, int)>& progress) {
    std::atomic<int> done{0};
    int reported = -1;
    parallelFor(
        size_t(std::max(count, 0)),
        [&](size_t i, int worker) {
            task(int(i));
            const int d = ++done;
            if (worker == 0 && progress) {
                progress(d, count);
                reported = d;
            }
        },
        kIoThreads);
    if (progress && reported != count) progress(count, count);
}

std::string viewFileName(int index, const char* ext) {
    char name[32];
    std::snprintf(name, sizeof name, "view_%04d.%s", index, ext);
    return name;
}

std::string sizeText(int w, int h) {
    return std::to_string(w) + "x" + std::to_string(h);
}

json readJsonFile(const fs::path& path, const char* what) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, std::string("missing ") + what);
    std::ifstream in(path);
    if (!in) throw Error(path, std::string("cannot open ") + what);
    try {
        return json::parse(in);
    } catch (const json::exception& e) {
        throw Error(path, std::string("malformed JSON in ") + what + ": " + e.what());
    }
}

// A file name from a manifest or layout must stay inside the folder.
fs::path fileInside(const fs::path& dir, const std::string& name, const fs::path& listedIn) {
    fs::path p(name);
    if (name.empty() || p.is_absolute() || p.has_parent_path() || name == "." || name == "..")
        throw Error(listedIn, "image file name '" + name + "' must be a plain file name inside the folder");
    return dir / p;
}

void requireImageSize(const fs::path& file, const ImageRGBA& image, int width, int height,
                      const std::string& ref) {
    if (image.width != width || image.height != height)
        throw Error(file, "image is " + sizeText(image.width, image.height) + " but " + ref + " is " +
                              sizeText(width, height));
}

// Reads images[i] = readImage(files[i]) in parallel and checks they all have the first one's size.
std::vector<ImageRGBA> readAllSameSize(const std::vector<fs::path>& files,
                                       const std::function<void(int, int)>& progress) {
    std::vector<ImageRGBA> images(files.size());
    forEachParallel(
        int(files.size()), [&](int i) { images[size_t(i)] = readImage(files[size_t(i)]); }, progress);
    for (size_t i = 1; i < images.size(); ++i)
        requireImageSize(files[i], images[i], images[0].width, images[0].height,
                         "the first image (" + files[0].filename().string() + ")");
    return images;
}

// A printf-like pattern with one integer conversion: %d, %Nd or %0Nd ("%%" is a literal %).
// Formatted here rather than by snprintf, so a layout file cannot pass arbitrary conversions.
struct FilePattern {
    std::string prefix, suffix;
    int width = 0;
    bool zeroPad = false;

    std::string format(long n) const {
        std::string digits = std::to_string(n);
        if (int(digits.size()) < width) digits.insert(0, size_t(width) - digits.size(), zeroPad ? '0' : ' ');
        std::string out(prefix);
        return out.append(digits).append(suffix);
    }
    // Whether `name` is format(n) for some n >= 0.
    bool matches(const std::string& name) const {
        if (name.size() <= prefix.size() + suffix.size()) return false;
        if (name.compare(0, prefix.size(), prefix) != 0) return false;
        if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
        std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
        size_t start = middle.find_first_not_of(' ');
        if (start == std::string::npos || middle.size() - start > 9) return false;
        for (size_t i = start; i < middle.size(); ++i)
            if (!std::isdigit(static_cast<unsigned char>(middle[i]))) return false;
        return format(std::stol(middle.substr(start))) == name;
    }
};

FilePattern parsePattern(const std::string& pattern, const fs::path& layoutFile) {
    FilePattern p;
    bool seen = false;
    std::string* out = &p.prefix;
    auto bad = [&](const std::string& why) {
        return Error(layoutFile, "bad file pattern '" + pattern + "': " + why);
    };
    for (size_t i = 0; i < pattern.size(); ++i) {
        char c = pattern[i];
        if (c != '%') {
            out->push_back(c);
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out->push_back('%');
            ++i;
            continue;
        }
        if (seen) throw bad("more than one % conversion");
        size_t j = i + 1;
        if (j < pattern.size() && pattern[j] == '0') {
            p.zeroPad = true;
            ++j;
        }
        size_t digitsStart = j;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])))
            ++j;
        if (j - digitsStart > 2) throw bad("field width too large");
        if (j > digitsStart) p.width = std::stoi(pattern.substr(digitsStart, j - digitsStart));
        if (j >= pattern.size() || pattern[j] != 'd') throw bad("only %d, %Nd and %0Nd are supported");
        seen = true;
        out = &p.suffix;
        i = j;
    }
    if (!seen) throw bad("no %d conversion for the view number");
    if (p.prefix.find('/') != std::string::npos || p.suffix.find('/') != std::string::npos)
        throw bad("must be a plain file name inside the folder");
    return p;
}

template <typename T>
T layoutValue(const json& j, const char* key, const fs::path& layoutFile, const std::string& where) {
    if (!j.contains(key)) throw Error(layoutFile, where + ": missing '" + key + "'");
    try {
        return j.at(key).get<T>();
    } catch (const json::exception& e) {
        throw Error(layoutFile, where + ": bad '" + key + "': " + e.what());
    }
}

// An integer field, type and range checked before conversion (JsonInt.h).
template <typename T>
T layoutInt(const json& j, const char* key, T lo, T hi, const fs::path& layoutFile,
            const std::string& where) {
    if (!j.contains(key)) throw Error(layoutFile, where + ": missing '" + key + "'");
    try {
        return jsonInt<T>(j.at(key), lo, hi, key);
    } catch (const Error& e) {
        throw Error(layoutFile, where + ": " + e.what());
    }
}

// A float field: a JSON number whose value fits a float (a double like 1e300 would not convert).
float layoutFloat(const json& j, const char* key, const fs::path& layoutFile, const std::string& where) {
    const double v = layoutValue<double>(j, key, layoutFile, where);
    if (!std::isfinite(v) || std::fabs(v) > 3.0e38)
        throw Error(layoutFile, where + ": '" + key + "' must be a finite number, got " + j.at(key).dump());
    return float(v);
}

// Largest image side an image set or layout may claim (the pack format's own bound).
constexpr int kMaxImageSetSide = 65536;

// Replaces folder `dir` by the complete folder `staging` (same parent) in one atomic step:
// renameat2(RENAME_EXCHANGE) where the file system has it, else two renames (a kill between them
// leaves the old set complete in the backup folder). Files in the old folder that are not part of
// an image set (not manifest.json, not view_NNNN.exr / .png) move over to the new one.
void swapInFolder(const fs::path& staging, const fs::path& dir) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) {
        fs::rename(staging, dir, ec);
        if (ec) throw Error(dir, "cannot move the new image set in place: " + ec.message());
        return;
    }
    fs::path old = staging;
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) != 0) {
        old = staging.string() + ".old";
        fs::remove_all(old, ec);
        fs::rename(dir, old, ec);
        if (ec) throw Error(dir, "cannot move the old image set aside: " + ec.message());
        fs::rename(staging, dir, ec);
        if (ec) {
            fs::rename(old, dir);
            throw Error(dir, "cannot move the new image set in place: " + ec.message());
        }
    }
    // `old` now holds the previous folder: keep what was not the image set's.
    for (const auto& entry : fs::directory_iterator(old, ec)) {
        const std::string name = entry.path().filename().string();
        const bool viewFile = name.size() > 9 && name.starts_with("view_") &&
                              (name.ends_with(".exr") || name.ends_with(".png")) &&
                              std::all_of(name.begin() + 5, name.end() - 4,
                                          [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
        const bool setFile = name == kManifestName || viewFile;
        if (!setFile && !fs::exists(dir / name)) fs::rename(entry.path(), dir / name, ec);
    }
    fs::remove_all(old, ec);
}

} // namespace

void saveImageSet(const fs::path& dir, const ImageSet& set, const ImageSetWriteOptions& options,
                  const std::function<void(int, int)>& progress) {
    if (!options.exr && !options.png) throw Error(dir, "image set: both EXR and PNG output are switched off");
    if (set.images.empty()) throw Error(dir, "image set: no images to save");
    if (set.size() != set.viewSet.size())
        throw Error(dir, "image set: " + std::to_string(set.size()) + " images for a view set of " +
                             std::to_string(set.viewSet.size()) + " views");
    const int width = set.width(), height = set.height();
    if (width <= 0 || height <= 0) throw Error(dir, "image set: empty images");
    for (int i = 0; i < set.size(); ++i) {
        const ImageRGBA& im = set.images[size_t(i)];
        if (im.width != width || im.height != height)
            throw Error(dir, "image set: image " + std::to_string(i) + " is " +
                                 sizeText(im.width, im.height) + " but image 0 is " +
                                 sizeText(width, height));
    }

    // Nothing lost (docs/reliability.md): the new set is written whole into a staging folder beside
    // `dir`, manifest last, then swapped in with one atomic exchange of the two folders. Killed at
    // any moment, `dir` holds either the previous set or the new one, never a mix or neither.
    std::error_code ec;
    const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
    fs::create_directories(parent, ec);
    if (!fs::is_directory(parent))
        throw Error(dir, "cannot create the image set's parent folder: " + ec.message());
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw Error(dir, "exists and is not a folder");
    const std::string stagingPrefix = "." + dir.filename().string() + ".saving-";
    // Staging folders of saves that were killed (their process is gone): leftovers, removed.
    for (const auto& entry : fs::directory_iterator(parent, ec)) {
        const std::string name = entry.path().filename().string();
        if (!name.starts_with(stagingPrefix)) continue;
        const long pid = std::strtol(name.c_str() + stagingPrefix.size(), nullptr, 10);
        if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(entry.path(), ec);
    }
    const fs::path staging = parent / (stagingPrefix + std::to_string(::getpid()));
    fs::remove_all(staging, ec);
    fs::create_directories(staging, ec);
    if (!fs::is_directory(staging)) throw Error(staging, "cannot create the staging folder: " + ec.message());
    try {
        forEachParallel(
            set.size(),
            [&](int i) {
                if (options.exr)
                    writeExr(staging / viewFileName(i, "exr"), set.images[size_t(i)], Durability::NoSync);
                if (options.png)
                    writePng(staging / viewFileName(i, "png"), set.images[size_t(i)], Durability::NoSync);
            },
            progress);

        json views = json::array();
        for (const View& v : set.viewSet.views()) {
            json entry = {
                {"index", v.index}, {"azimuth_deg", v.azimuthDeg}, {"elevation_deg", v.elevationDeg}};
            if (options.exr) entry["exr"] = viewFileName(v.index, "exr");
            if (options.png) entry["png"] = viewFileName(v.index, "png");
            views.push_back(std::move(entry));
        }
        json manifest = {{"format", kFormat},
                         {"version", kVersion},
                         {"width", width},
                         {"height", height},
                         {"view_set", set.viewSet.toJson()},
                         {"views", std::move(views)},
                         {"created_by", "Eigenpack Studio eigenpack_core_io"}};
        // Sync: the images (NoSync) reach the disk before the manifest that names them.
        writeFileAtomic(staging / kManifestName, manifest.dump(2) + "\n");
        swapInFolder(staging, dir);
    } catch (...) {
        fs::remove_all(staging, ec);
        throw;
    }
}

ImageSet loadImageSet(const fs::path& dir, const std::function<void(int, int)>& progress) {
    const fs::path manifestPath = dir / kManifestName;
    std::error_code ec;
    if (!fs::exists(manifestPath, ec))
        throw Error(manifestPath,
                    "missing image-set manifest (not an image-set folder, or its save did not finish)");
    json m = readJsonFile(manifestPath, "image-set manifest");
    if (!m.is_object()) throw Error(manifestPath, "image-set manifest must be a JSON object");
    if (!m.contains("format") || !m["format"].is_string() || m["format"].get<std::string>() != kFormat)
        throw Error(manifestPath,
                    std::string("not an image-set manifest (\"format\" must be \"") + kFormat + "\", got " +
                        (m.contains("format") ? m["format"].dump() : std::string("nothing")) + ")");
    if (!m.contains("version") || !m["version"].is_number_integer())
        throw Error(manifestPath, "image-set manifest has no integer \"version\"");
    if (m["version"] != json(kVersion))
        throw Error(manifestPath, "unsupported image-set version " + m["version"].dump() +
                                      " (this build reads version " + std::to_string(kVersion) + ")");

    const std::string where = "image-set manifest";
    int width = layoutInt<int>(m, "width", 1, kMaxImageSetSide, manifestPath, where);
    int height = layoutInt<int>(m, "height", 1, kMaxImageSetSide, manifestPath, where);
    if (width <= 0 || height <= 0)
        throw Error(manifestPath, "image size " + sizeText(width, height) + " is not positive");
    if (!m.contains("view_set")) throw Error(manifestPath, "image-set manifest has no \"view_set\"");
    ImageSet set;
    try {
        set.viewSet = ViewSet::fromJson(m["view_set"]);
    } catch (const Error& e) {
        throw Error(manifestPath, std::string("bad \"view_set\": ") + e.what());
    }
    if (!m.contains("views") || !m["views"].is_array())
        throw Error(manifestPath, "image-set manifest has no \"views\" list");
    const json& views = m["views"];
    if (int(views.size()) != set.viewSet.size())
        throw Error(manifestPath, "\"views\" lists " + std::to_string(views.size()) +
                                      " images but the view set has " + std::to_string(set.viewSet.size()) +
                                      " views");

    std::vector<fs::path> files;
    for (size_t i = 0; i < views.size(); ++i) {
        const json& v = views[i];
        std::string at = "views[" + std::to_string(i) + "]";
        if (!v.is_object()) throw Error(manifestPath, at + " must be an object");
        if (v.contains("index") && v["index"] != json(i))
            throw Error(manifestPath,
                        at + " has index " + v["index"].dump() + ", expected " + std::to_string(i));
        std::optional<fs::path> exr, png;
        if (v.contains("exr"))
            exr = fileInside(dir, layoutValue<std::string>(v, "exr", manifestPath, at), manifestPath);
        if (v.contains("png"))
            png = fileInside(dir, layoutValue<std::string>(v, "png", manifestPath, at), manifestPath);
        if (!exr && !png) throw Error(manifestPath, at + " names no \"exr\" or \"png\" file");
        // EXR keeps the precision; the PNG is a fallback for sets saved (or left) without one.
        if (exr && fs::exists(*exr, ec))
            files.push_back(*exr);
        else if (png && fs::exists(*png, ec))
            files.push_back(*png);
        else
            throw Error(exr ? *exr : *png,
                        "image listed in the manifest (view " + std::to_string(i) + ") is missing");
    }

    std::vector<ImageRGBA> images(files.size());
    forEachParallel(
        int(files.size()),
        [&](int i) {
            images[size_t(i)] = readImage(files[size_t(i)]);
            requireImageSize(files[size_t(i)], images[size_t(i)], width, height, "the manifest's size");
        },
        progress);
    set.images = std::move(images);
    return set;
}

ImageSet importImageFolder(const fs::path& dir, const fs::path& layoutFile) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir, "image folder not found");
    json layout = readJsonFile(layoutFile, "layout file");
    if (!layout.is_object()) throw Error(layoutFile, "layout file must be a JSON object");
    const bool grid = layout.contains("grid"), scattered = layout.contains("views");
    if (grid == scattered)
        throw Error(layoutFile,
                    "layout file needs either \"grid\" with \"pattern\" or a \"views\" list (not both)");

    ImageSet set;
    std::vector<fs::path> files;
    if (grid) {
        try {
            set.viewSet = ViewSet(viewSetSettingsFromJson(layout["grid"]));
        } catch (const Error& e) {
            throw Error(layoutFile, std::string("bad \"grid\": ") + e.what());
        }
        FilePattern pattern =
            parsePattern(layoutValue<std::string>(layout, "pattern", layoutFile, "layout"), layoutFile);
        long first = layout.contains("first_index")
                         ? layoutInt<long>(layout, "first_index", 0, 1000000000L, layoutFile, "layout")
                         : 0;
        if (first < 0) throw Error(layoutFile, "\"first_index\" must not be negative");
        const int n = set.viewSet.size();
        for (int i = 0; i < n; ++i) {
            fs::path f = dir / pattern.format(first + i);
            if (!fs::exists(f, ec))
                throw Error(f, "image for view " + std::to_string(i) + " not found (pattern '" +
                                   layout["pattern"].get<std::string>() + "' in " + layoutFile.string() +
                                   ")");
            files.push_back(f);
        }
        // More matching files than views: the grid in the layout is most likely wrong.
        int matching = 0;
        for (const auto& entry : fs::directory_iterator(dir))
            if (entry.is_regular_file() && pattern.matches(entry.path().filename().string())) ++matching;
        if (matching != n)
            throw Error(layoutFile, "folder " + dir.string() + " has " + std::to_string(matching) +
                                        " images matching the pattern but the grid has " + std::to_string(n) +
                                        " views (" + describeViewSet(set.viewSet.settings()) + ")");
    } else {
        const json& list = layout["views"];
        if (!list.is_array() || list.empty()) throw Error(layoutFile, "\"views\" must be a non-empty list");
        ViewSetSettings settings;
        if (layout.contains("settings")) {
            try {
                settings = viewSetSettingsFromJson(layout["settings"]);
            } catch (const Error& e) {
                throw Error(layoutFile, std::string("bad \"settings\": ") + e.what());
            }
        }
        std::vector<std::array<float, 2>> azEl;
        for (size_t i = 0; i < list.size(); ++i) {
            std::string at = "views[" + std::to_string(i) + "]";
            if (!list[i].is_object()) throw Error(layoutFile, at + " must be an object");
            files.push_back(
                fileInside(dir, layoutValue<std::string>(list[i], "file", layoutFile, at), layoutFile));
            azEl.push_back({layoutFloat(list[i], "azimuth_deg", layoutFile, at),
                            layoutFloat(list[i], "elevation_deg", layoutFile, at)});
            if (!fs::exists(files.back(), ec))
                throw Error(files.back(), "image for view " + std::to_string(i) + " not found (listed in " +
                                              layoutFile.string() + ")");
        }
        try {
            set.viewSet = ViewSet(settings, azEl);
        } catch (const Error& e) {
            throw Error(layoutFile, e.what());
        }
    }
    set.images = readAllSameSize(files, {});
    return set;
}

} // namespace eigenpack
