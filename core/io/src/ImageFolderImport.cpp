#include "eigenpack/io/ImageFolderImport.h"

#include "eigenpack/io/ImageIo.h"
#include "eigenpack/io/ImageSetIo.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <cctype>

namespace eigenpack {
namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const fs::path& p) {
    std::string e = p.extension().string();
    for (char& c : e)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

// Natural order: runs of digits compare by value (then by length, so "01" < "001" stays stable).
bool naturalLess(const std::string& a, const std::string& b) {
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
        const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
        if (da && db) {
            size_t ei = i, ej = j;
            while (ei < a.size() && std::isdigit(static_cast<unsigned char>(a[ei])))
                ++ei;
            while (ej < b.size() && std::isdigit(static_cast<unsigned char>(b[ej])))
                ++ej;
            std::string_view na(a.data() + i, ei - i), nb(b.data() + j, ej - j);
            while (na.size() > 1 && na[0] == '0')
                na.remove_prefix(1);
            while (nb.size() > 1 && nb[0] == '0')
                nb.remove_prefix(1);
            if (na.size() != nb.size()) return na.size() < nb.size();
            if (na != nb) return na < nb;
            if (ei - i != ej - j) return ei - i < ej - j;
            i = ei, j = ej;
            continue;
        }
        if (a[i] != b[j]) return a[i] < b[j];
        ++i, ++j;
    }
    return a.size() - i < b.size() - j;
}

} // namespace

std::vector<fs::path> listImageFiles(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir, "image folder not found");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
        if (!entry.is_regular_file(ec)) continue;
        const std::string e = lowerExtension(entry.path());
        if (e == ".png" || e == ".exr") files.push_back(entry.path());
    }
    if (ec) throw Error(dir, "cannot list the image folder: " + ec.message());
    std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
        return naturalLess(a.filename().string(), b.filename().string());
    });
    return files;
}

ViewSetSettings importViewSetSettings(const ImportLayout& layout) {
    ViewSetSettings s;
    s.azimuthCount = layout.azimuthCount;
    s.fovYDeg = layout.fovYDeg;
    if (layout.kind == ImportLayout::Kind::Turntable) {
        s.elevationCount = 1;
        s.hemisphere = false;
        s.maxElevationDeg = 0;
    } else {
        s.elevationCount = layout.elevationCount;
        s.hemisphere = layout.hemisphere;
        s.maxElevationDeg = layout.maxElevationDeg;
    }
    return s;
}

ImageSet importImages(const fs::path& dir, const ImportLayout& layout,
                      const std::function<void(int done, int total)>& progress) {
    if (layout.kind == ImportLayout::Kind::LayoutFile) return importImageFolder(dir, layout.layoutFile);
    if (layout.azimuthCount < 1 || layout.elevationCount < 1)
        throw Error(dir, "import: the view counts must be at least 1 (got " +
                             std::to_string(layout.azimuthCount) + " x " +
                             std::to_string(layout.elevationCount) + ")");
    ImageSet set;
    try {
        set.viewSet = ViewSet(importViewSetSettings(layout));
    } catch (const Error& e) {
        throw Error(dir, std::string("import: ") + e.what());
    }
    std::vector<fs::path> files = listImageFiles(dir);
    const size_t n = size_t(set.viewSet.size());
    if (files.empty()) throw Error(dir, "no .png or .exr images in the folder");
    if (files.size() != n)
        throw Error(dir, "the folder has " + std::to_string(files.size()) + " images, but " +
                             std::to_string(layout.azimuthCount) + " x " +
                             std::to_string(
                                 layout.kind == ImportLayout::Kind::Turntable ? 1 : layout.elevationCount) +
                             " = " + std::to_string(n) + " views need one each");
    if (layout.reverse) {
        // Within each row, file k shows azimuth -k * step: view a takes file (count - a) % count.
        const size_t az = size_t(layout.azimuthCount);
        std::vector<fs::path> ordered(files.size());
        for (size_t row = 0; row * az < files.size(); ++row)
            for (size_t a = 0; a < az; ++a)
                ordered[row * az + a] = files[row * az + (az - a) % az];
        files = std::move(ordered);
    }
    set.images.reserve(n);
    for (size_t i = 0; i < n; ++i) {
        ImageRGBA img = readImage(files[i]);
        if (i > 0 && (img.width != set.images[0].width || img.height != set.images[0].height))
            throw Error(files[i], "image is " + std::to_string(img.width) + " x " +
                                      std::to_string(img.height) + ", but " + files[0].filename().string() +
                                      " is " + std::to_string(set.images[0].width) + " x " +
                                      std::to_string(set.images[0].height));
        set.images.push_back(std::move(img));
        if (progress) progress(int(i + 1), int(n));
    }
    return set;
}

} // namespace eigenpack
