// Helpers shared by the test suites.
#pragma once

#include <filesystem>
#include <string>

namespace eigenpack::test {

// The repository root (tests run from there; ../shared/volumes is beside it).
std::filesystem::path sourceDir();
// ../shared/volumes/<name>/<name>.json, or an empty path when the shared data is absent.
std::filesystem::path sharedVolume(const std::string& name);
// A fresh, empty temporary directory unique to the calling test.
std::filesystem::path tempDir();

} // namespace eigenpack::test
