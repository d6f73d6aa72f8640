// The CUDA tests' shared checks: plain executables (the GPU machine may lack GoogleTest) that
// count failures and print each one; main returns 1 when failures > 0.
#pragma once

#include <cstdio>
#include <string>

namespace eigenpack::test {

inline int failures = 0;

inline void expect(bool ok, const std::string& what) {
    if (!ok) {
        ++failures;
        std::printf("FAIL: %s\n", what.c_str());
    }
}

} // namespace eigenpack::test
