// Helpers shared by the test suites.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace eigenpack::test {

// The repository root (tests run from there; ../shared/volumes is beside it).
std::filesystem::path sourceDir();
// ../shared/volumes/<name>/<name>.json, or an empty path when the shared data is absent.
std::filesystem::path sharedVolume(const std::string& name);
// ../shared/repro/<name> (inputs found by fuzzing, ../shared/repro/README.md), or an empty path
// when it is absent.
std::filesystem::path reproFile(const std::string& name);

// Runs f in a forked child whose address space is capped at `limitBytes` (RLIMIT_AS) and returns
// what happened there: "" when f returned, the message of an eigenpack::Error it threw,
// "std::bad_alloc" / "exception: <what>" for others, "killed by signal N" when it crashed. Under
// AddressSanitizer (which reserves terabytes of shadow memory) the cap is left off.
std::string underMemoryLimit(size_t limitBytes, const std::function<void()>& f);

// A fresh, empty temporary directory unique to the calling test.
std::filesystem::path tempDir();

// Runs f and expects an eigenpack::Error whose message contains every one of `parts` (a gtest
// failure naming the message otherwise, or when nothing or something else is thrown).
void expectErrorContaining(const std::function<void()>& f, const std::vector<std::string>& parts);
template <class... Parts> void expectErrorContaining(const std::function<void()>& f, const Parts&... parts) {
    expectErrorContaining(f, std::vector<std::string>{std::string(parts)...});
}

} // namespace eigenpack::test
