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
// A fresh, empty temporary directory unique to the calling test.
std::filesystem::path tempDir();

// Runs f and expects an eigenpack::Error whose message contains every one of `parts` (a gtest
// failure naming the message otherwise, or when nothing or something else is thrown).
void expectErrorContaining(const std::function<void()>& f, const std::vector<std::string>& parts);
template <class... Parts> void expectErrorContaining(const std::function<void()>& f, const Parts&... parts) {
    expectErrorContaining(f, std::vector<std::string>{std::string(parts)...});
}

} // namespace eigenpack::test
