#include "TestSupport.h"

#include "eigenpack/player/Error.h"

#include <gtest/gtest.h>

namespace eigenpack::test {
namespace fs = std::filesystem;

fs::path sourceDir() {
    return fs::path(EIGENPACK_SOURCE_DIR);
}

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

void expectErrorContaining(const std::function<void()>& f, const std::vector<std::string>& parts) {
    std::string expected;
    for (const std::string& p : parts)
        expected += (expected.empty() ? "'" : ", '") + p + "'";
    try {
        f();
        ADD_FAILURE() << "no eigenpack::Error thrown; expected one mentioning " << expected;
    } catch (const Error& e) {
        const std::string what = e.what();
        for (const std::string& p : parts)
            EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    }
}

} // namespace eigenpack::test
