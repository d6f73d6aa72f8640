#include "TestSupport.h"

#include <gtest/gtest.h>

namespace eigenpack::test {
namespace fs = std::filesystem;

fs::path sourceDir() { return fs::path(EIGENPACK_SOURCE_DIR); }

fs::path sharedVolume(const std::string& name) {
    fs::path p = sourceDir().parent_path() / "shared" / "volumes" / name / (name + ".json");
    return fs::exists(p) ? p : fs::path();
}

fs::path tempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "eigenpack";
    fs::path dir = fs::temp_directory_path() / "eigenpack-tests" / name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

} // namespace eigenpack::test
