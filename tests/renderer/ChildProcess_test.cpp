// The forked child the DICOM reader runs GDCM in (renderer/src/ChildProcess.h).
#include "../../renderer/src/ChildProcess.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <gtest/gtest.h>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

using eigenpack::detail::ChildProcess;

// A request there and its answer back; the child's clean exit.
TEST(ChildProcess, RequestAndAnswerRoundTrip) {
    ChildProcess child([](int in, int out) {
        std::array<int, 4> v{};
        if (!eigenpack::detail::readAll(in, v.data(), sizeof v)) return;
        for (int& x : v)
            x *= 3;
        eigenpack::detail::writeAll(out, v.data(), sizeof v);
    });
    const std::array<int, 4> sent{1, -2, 30, 400};
    ASSERT_TRUE(child.write(sent.data(), sizeof sent));
    std::array<int, 4> got{};
    ASSERT_EQ(child.read(got.data(), sizeof got, 10000), ChildProcess::ReadResult::Ok);
    EXPECT_EQ(got, (std::array<int, 4>{3, -6, 90, 1200}));
    int more = 0;
    EXPECT_EQ(child.read(&more, sizeof more, 10000), ChildProcess::ReadResult::Ended);
    const ChildProcess::Exit e = child.wait();
    EXPECT_FALSE(e.signaled);
    EXPECT_EQ(e.code, 0);
    EXPECT_EQ(ChildProcess::describe(e), "exit status 0");
}

// More than the pipe holds (8 MiB), read in pieces of every size: nothing lost or reordered.
TEST(ChildProcess, LargeResultsArriveWhole) {
    const size_t n = size_t(2) << 20; // ints
    ChildProcess child([n](int, int out) {
        std::vector<int> v(n);
        for (size_t i = 0; i < n; ++i)
            v[i] = int(i * 2654435761u);
        eigenpack::detail::writeAll(out, v.data(), n * sizeof(int));
    });
    std::vector<int> got(n);
    size_t at = 0, piece = 1;
    while (at < n) {
        const size_t take = std::min(piece, n - at);
        ASSERT_EQ(child.read(got.data() + at, take * sizeof(int), 10000), ChildProcess::ReadResult::Ok);
        at += take;
        piece = piece * 3 + 1;
    }
    for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(got[i], int(i * 2654435761u)) << i;
}

// A crash is the child's alone: its signal and the last line it printed come back.
TEST(ChildProcess, CrashReportsTheSignalAndTheLastLine) {
    ChildProcess child([](int, int) {
        std::fprintf(stderr, "first line\nsomething: Assertion `x' failed.\n");
        std::abort();
    });
    char c = 0;
    EXPECT_EQ(child.read(&c, 1, 10000), ChildProcess::ReadResult::Ended);
    const ChildProcess::Exit e = child.wait();
    EXPECT_TRUE(e.signaled);
    EXPECT_EQ(e.code, SIGABRT);
    EXPECT_EQ(e.lastLine, "something: Assertion `x' failed.");
    EXPECT_EQ(ChildProcess::describe(e), "signal 6, SIGABRT");

    // A long line keeps its start and its end.
    const std::string longLine =
        "prog: file.cxx:12: " + std::string(300, 'f') + ": Assertion `spp <= 4' failed.";
    ChildProcess verbose([&](int, int) {
        std::fprintf(stderr, "%s\n", longLine.c_str());
        std::abort();
    });
    const std::string kept = verbose.wait().lastLine;
    EXPECT_EQ(kept.size(), 240u);
    EXPECT_EQ(kept.rfind("prog: file.cxx:12: ", 0), 0u) << kept;
    EXPECT_NE(kept.find(" ... "), std::string::npos) << kept;
    const std::string tail = "Assertion `spp <= 4' failed.";
    EXPECT_EQ(kept.substr(kept.size() - tail.size()), tail) << kept;

    ChildProcess thrower([](int, int) { throw std::runtime_error("no"); });
    EXPECT_EQ(thrower.wait().code, ChildProcess::kWorkThrewStatus);
}

// Writing to a child that has gone is false, not SIGPIPE (which would end this process: its
// disposition here is the default).
TEST(ChildProcess, WritingToADeadChildIsFalseNotSigpipe) {
    ASSERT_EQ(std::signal(SIGPIPE, SIG_DFL), SIG_DFL);
    ChildProcess child([](int, int) { _exit(0); });
    char c = 0;
    EXPECT_EQ(child.read(&c, 1, 10000), ChildProcess::ReadResult::Ended);
    std::vector<char> big(size_t(4) << 20, 'x'); // more than a pipe holds
    EXPECT_FALSE(child.write(big.data(), big.size()));
    EXPECT_FALSE(child.write(big.data(), 1));
    EXPECT_EQ(child.wait().code, 0);
}

// A silent child times the read out; wait(true) then ends it (SIGKILL). A child still running when
// its ChildProcess goes is killed and reaped too.
TEST(ChildProcess, SilentChildTimesOutAndIsKilled) {
    ChildProcess child([](int, int) {
        for (;;)
            pause();
    });
    char c = 0;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(child.read(&c, 1, 200), ChildProcess::ReadResult::TimedOut);
    EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(150));
    const ChildProcess::Exit e = child.wait(true);
    EXPECT_TRUE(e.signaled);
    EXPECT_EQ(e.code, SIGKILL);
    {
        ChildProcess forgotten([](int, int) { pause(); });
    }
}
