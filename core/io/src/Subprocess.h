// A child process fed through pipes (private to eigenpack_core_io): the video baselines run the
// ffmpeg command line this way, so no frame touches the disk.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace eigenpack::detail {

struct ProcessResult {
    int exitCode = -1;        // the child's exit status; -1 when it could not start or was killed
    std::vector<uint8_t> out; // everything it wrote to stdout
    std::string err;          // everything it wrote to stderr
    bool started = false;     // false: the executable was not found (or fork failed)
};

// Runs argv[0] (looked up on PATH) with argv, writes `input` to its stdin (then closes it) while
// reading its stdout and stderr, and waits for it. `extraEnv` entries ("NAME=value") are added to
// this process' environment for the child. Never throws for the child's own failures: see the
// result.
ProcessResult runPiped(const std::vector<std::string>& argv, std::span<const uint8_t> input,
                       const std::vector<std::string>& extraEnv = {});

// One line of a child's stderr for a one-line error message, at most 200 chars: the first line a
// library tagged ("[libx265 @ 0x...] ..." in ffmpeg's log: usually the cause), else the last
// non-empty line.
std::string reasonLine(const std::string& text);

} // namespace eigenpack::detail
