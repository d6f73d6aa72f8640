// Shared by the libFuzzer harnesses (tests/fuzz/README.md): a per-process scratch folder for the
// readers that take paths, and the one rule of every harness -- eigenpack::Error (the readers' one
// exception type, a clear one-line message) is the expected outcome of bad input; anything else
// (another exception, a crash, an ASan / UBSan report, an allocation over -malloc_limit_mb)
// is a finding.
#pragma once

#include "eigenpack/player/Error.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

namespace eigenpack::fuzz {

// /dev/shm/eigenpack-fuzz-<pid> (or under the temp folder): files written there per input.
inline const std::filesystem::path& scratchDir() {
    static const std::filesystem::path dir = [] {
        std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                         ? std::filesystem::path("/dev/shm")
                                         : std::filesystem::temp_directory_path();
        std::filesystem::path d = base / ("eigenpack-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(scratchDir(), ec);
        });
        return d;
    }();
    return dir;
}

inline void writeFile(const std::filesystem::path& p, const uint8_t* data, size_t size) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
}
inline void writeFile(const std::filesystem::path& p, std::string_view s) {
    writeFile(p, reinterpret_cast<const uint8_t*>(s.data()), s.size());
}

// Splits the input at the first occurrence of `separator` (a header and its detached data file,
// a layout and a folder, ...): [first, second). Without it, second is empty.
inline std::pair<std::string_view, std::string_view> splitAt(const uint8_t* data, size_t size,
                                                             std::string_view separator) {
    std::string_view all(reinterpret_cast<const char*>(data), size);
    const size_t at = all.find(separator);
    if (at == std::string_view::npos) return {all, {}};
    return {all.substr(0, at), all.substr(at + separator.size())};
}

// EIGENPACK_FUZZ_VERBOSE=1: expectErrorsOnly prints each input's outcome ("loaded" or the
// error) to stderr -- to check seeds and regression inputs: `EIGENPACK_FUZZ_VERBOSE=1 fuzz_x FILE...`.
inline bool verbose() {
    static const bool on = [] {
        const char* v = std::getenv("EIGENPACK_FUZZ_VERBOSE");
        return v && *v && std::string_view(v) != "0";
    }();
    return on;
}

// Runs f; swallows eigenpack::Error (expected), lets everything else through to libFuzzer.
template <class F> void expectErrorsOnly(F&& f) {
    try {
        f();
        if (verbose()) std::fprintf(stderr, "fuzz: loaded\n");
    } catch (const eigenpack::Error& e) {
        if (verbose()) std::fprintf(stderr, "fuzz: error: %s\n", e.what());
    }
}

} // namespace eigenpack::fuzz
