// Work in a forked child process whose crash cannot take the caller with it: the DICOM reader runs
// GDCM (whose assertions abort and whose decoders have read out of bounds on corrupt files,
// docs/reliability.md) this way. Private to eigenpack_renderer; POSIX (fork, pipe, waitpid).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <sys/types.h>

namespace eigenpack::detail {

// One child, started by the constructor, that writes its results to a pipe the parent reads and
// reads requests from a second pipe the parent writes.
// The parent may be multi-threaded: the child only runs `work` and leaves through _exit (no
// atexit handlers, no flushing of stdio buffers it inherited). In the child, before `work`: the
// crash signals (SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP, SIGSYS) and SIGPIPE get their
// default action and are unblocked, a sanitizer runtime's death callback is dropped (a fuzzer's
// would write the parent's input as a crash file), its stderr goes to a capture the parent reads
// back (at most 1 MiB is kept), and every other inherited descriptor is closed (Linux), so another
// thread's child does not hold these pipes open.
class ChildProcess {
  public:
    // Forks and runs work(in, out) in the child: `in` the requests' read end (end of file once the
    // parent is done with the child), `out` the results' write end (see writeAll, readAll); the
    // child exits with status 0 when work returns, kWorkThrewStatus when it throws. Throws
    // std::runtime_error when a pipe or the fork fails.
    explicit ChildProcess(const std::function<void(int in, int out)>& work);
    // A child still running is killed (SIGKILL) and reaped.
    ~ChildProcess();
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    static constexpr int kWorkThrewStatus = 70;

    enum class ReadResult { Ok, Ended, TimedOut };
    // Exactly n bytes from the child into out. Ended: the pipe closed first (the child exited or
    // died); TimedOut: no byte came for timeoutMs. Either way out may hold a part.
    ReadResult read(void* out, size_t n, int timeoutMs);

    // All n bytes to the child; false when it has gone (never SIGPIPE in the parent).
    bool write(const void* data, size_t n);

    struct Exit {
        bool signaled = false; // killed by a signal (code: its number), else exited (code: status)
        int code = 0;
        std::string lastLine; // the last non-empty line the child wrote to stderr (240 chars: its middle cut)
    };
    // Waits for the child's end; kill: SIGKILL it first (after a timeout, or when the parent stops
    // reading early).
    Exit wait(bool kill = false);

    // "signal 6, SIGABRT" or "exit status 3".
    static std::string describe(const Exit& exit);

  private:
    // Bytes read from the pipe but not yet asked for: the records are small, read in one go.
    static constexpr size_t kBufferBytes = size_t(1) << 16;
    std::unique_ptr<unsigned char[]> mBuffer;
    size_t mBegin = 0, mEnd = 0;
    pid_t mPid = -1;
    int mRead = -1;   // the results pipe's read end
    int mWrite = -1;  // the requests pipe's write end
    int mStderr = -1; // the child's stderr capture (-1: the child writes to the parent's stderr)
    bool mReaped = false;
    Exit mExit;
};

// Child side: writes all n bytes to fd; false when the parent has gone.
bool writeAll(int fd, const void* data, size_t n);
// Child side: reads exactly n bytes from fd; false at the end of the file first.
bool readAll(int fd, void* data, size_t n);

} // namespace eigenpack::detail
