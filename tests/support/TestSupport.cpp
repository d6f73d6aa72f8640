#include "TestSupport.h"

#include "eigenpack/player/Error.h"

#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <new>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define EIGENPACK_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define EIGENPACK_TEST_ASAN 1
#endif
#endif

namespace eigenpack::test {
namespace fs = std::filesystem;

fs::path sourceDir() {
    return fs::path(EIGENPACK_SOURCE_DIR);
}

fs::path sharedVolume(const std::string& name) {
    fs::path p = sourceDir().parent_path() / "shared" / "volumes" / name / (name + ".json");
    return fs::exists(p) ? p : fs::path();
}

fs::path reproFile(const std::string& name) {
    fs::path p = sourceDir().parent_path() / "shared" / "repro" / name;
    return fs::exists(p) ? p : fs::path();
}

std::string underMemoryLimit(size_t limitBytes, const std::function<void()>& f) {
    auto run = [&]() -> std::string {
        try {
            f();
        } catch (const Error& e) {
            return e.what();
        } catch (const std::bad_alloc&) {
            return "std::bad_alloc";
        } catch (const std::exception& e) {
            return std::string("exception: ") + e.what();
        }
        return "";
    };
#ifdef EIGENPACK_TEST_ASAN
    (void)limitBytes;
    return run();
#else
    int fds[2];
    if (::pipe(fds) != 0) return "pipe failed";
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) return "fork failed";
    if (pid == 0) {
        ::close(fds[0]);
        rlimit limit{rlim_t(limitBytes), rlim_t(limitBytes)};
        ::setrlimit(RLIMIT_AS, &limit);
        const std::string message = run();
        size_t at = 0;
        while (at < message.size()) {
            const ssize_t n = ::write(fds[1], message.data() + at, message.size() - at);
            if (n <= 0) break;
            at += size_t(n);
        }
        ::_exit(0);
    }
    ::close(fds[1]);
    std::string message;
    char buffer[4096];
    for (;;) {
        const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
        if (n <= 0) break;
        message.append(buffer, size_t(n));
    }
    ::close(fds[0]);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
    return message;
#endif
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
