#include "ChildProcess.h"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <stdexcept>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

// Set by a sanitizer runtime where one is linked (libFuzzer registers a death callback through it
// that writes the current input as a crash file); absent otherwise.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

namespace eigenpack::detail {

namespace {

constexpr int kCrashSignals[] = {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP, SIGSYS, SIGPIPE};
constexpr int kChildInFd = 3, kChildOutFd = 4;
constexpr rlim_t kStderrLimit = rlim_t(1) << 20;

// Runs in the child between fork and work: only system calls.
void prepareChild(int readFd, int writeFd, int stderrFd) {
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigset_t unblock;
    sigemptyset(&unblock);
    for (int s : kCrashSignals) {
        sigaction(s, &dfl, nullptr);
        sigaddset(&unblock, s);
    }
    sigprocmask(SIG_UNBLOCK, &unblock, nullptr);
    // A child that writes more than the limit to its stderr capture gets EFBIG, not SIGXFSZ.
    struct sigaction ign {};
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    sigaction(SIGXFSZ, &ign, nullptr);
    if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
    if (stderrFd >= 0) {
        const struct rlimit limit { kStderrLimit, kStderrLimit };
        setrlimit(RLIMIT_FSIZE, &limit);
        dup2(stderrFd, STDERR_FILENO);
    }
    // The two pipe ends to 3 and 4 (copied above 10 first: one may sit on the other's number).
    const int in = fcntl(readFd, F_DUPFD, 10), out = fcntl(writeFd, F_DUPFD, 10);
    dup2(in, kChildInFd);
    dup2(out, kChildOutFd);
#if defined(__linux__) && defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
    close_range(kChildOutFd + 1, ~0U, 0);
#else
    for (int fd : {in, out, readFd, writeFd, stderrFd})
        if (fd > kChildOutFd) close(fd);
#endif
}

std::string lastLineOf(int fd) {
    struct stat st {};
    if (fd < 0 || fstat(fd, &st) != 0 || st.st_size <= 0) return {};
    const off_t size = st.st_size, from = size > 4096 ? size - 4096 : 0;
    std::string text(size_t(size - from), '\0');
    const ssize_t got = pread(fd, text.data(), text.size(), from);
    text.resize(got > 0 ? size_t(got) : 0);
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
        text.pop_back();
    const size_t start = text.find_last_of('\n');
    std::string line = start == std::string::npos ? text : text.substr(start + 1);
    for (char& c : line)
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    // The start (program, file and line) and the end (an assertion's expression) matter most.
    if (line.size() > 240) line = line.substr(0, 100) + " ... " + line.substr(line.size() - 135);
    return line;
}

} // namespace

ChildProcess::ChildProcess(const std::function<void(int in, int out)>& work) {
    int results[2], requests[2];
    if (pipe2(results, O_CLOEXEC) != 0)
        throw std::runtime_error(std::string("cannot create a pipe: ") + std::strerror(errno));
    if (pipe2(requests, O_CLOEXEC) != 0) {
        const int e = errno;
        close(results[0]);
        close(results[1]);
        throw std::runtime_error(std::string("cannot create a pipe: ") + std::strerror(e));
    }
#ifdef F_SETPIPE_SZ
    // 1 MiB (Linux's default limit for a process) instead of 64 KiB: the child blocks on a full
    // pipe, and waits for the parent's next time slice, 16 times less often.
    fcntl(results[1], F_SETPIPE_SZ, 1 << 20); // a failure leaves the default
#endif
#ifdef __linux__
    mStderr = memfd_create("eigenpack-child-stderr", MFD_CLOEXEC); // -1: not captured
#endif
    const pid_t pid = fork();
    if (pid < 0) {
        const int e = errno;
        for (int fd : {results[0], results[1], requests[0], requests[1], mStderr})
            if (fd >= 0) close(fd);
        throw std::runtime_error(std::string("cannot start a child process: ") + std::strerror(e));
    }
    if (pid == 0) {
        close(results[0]);
        close(requests[1]);
        prepareChild(requests[0], results[1], mStderr);
        try {
            work(kChildInFd, kChildOutFd);
        } catch (...) {
            _exit(kWorkThrewStatus);
        }
        _exit(0);
    }
    mPid = pid;
    mRead = results[0];
    mWrite = requests[1];
    close(results[1]);
    close(requests[0]);
}

ChildProcess::~ChildProcess() {
    if (!mReaped) wait(true);
    if (mStderr >= 0) close(mStderr);
}

ChildProcess::ReadResult ChildProcess::read(void* out, size_t n, int timeoutMs) {
    auto* p = static_cast<unsigned char*>(out);
    while (n > 0) {
        if (mBegin < mEnd) { // what an earlier read took in
            const size_t take = std::min(n, mEnd - mBegin);
            std::memcpy(p, mBuffer.get() + mBegin, take);
            mBegin += take, p += take, n -= take;
            continue;
        }
        if (mRead < 0) return ReadResult::Ended;
        struct pollfd pfd {
            mRead, POLLIN, 0
        };
        const int ready = poll(&pfd, 1, timeoutMs);
        if (ready < 0 && errno == EINTR) continue;
        if (ready == 0) return ReadResult::TimedOut;
        if (ready < 0) return ReadResult::Ended;
        // Large reads go straight to `out`; small ones through the buffer, as much as is there.
        const bool direct = n >= kBufferBytes;
        if (!direct && !mBuffer) mBuffer = std::make_unique<unsigned char[]>(kBufferBytes);
        const ssize_t got = ::read(mRead, direct ? p : mBuffer.get(), direct ? n : kBufferBytes);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) return ReadResult::Ended;
        if (direct) {
            p += got;
            n -= size_t(got);
        } else {
            mBegin = 0;
            mEnd = size_t(got);
        }
    }
    return ReadResult::Ok;
}

ChildProcess::Exit ChildProcess::wait(bool kill) {
    if (mReaped) return mExit;
    if (kill) ::kill(mPid, SIGKILL);
    // Closed first: a child still writing then gets SIGPIPE, one waiting for a request the end of
    // the file, instead of blocking this wait.
    if (mRead >= 0) close(mRead);
    if (mWrite >= 0) close(mWrite);
    mRead = mWrite = -1;
    int status = 0;
    while (waitpid(mPid, &status, 0) < 0 && errno == EINTR) {
    }
    mReaped = true;
    mExit.signaled = WIFSIGNALED(status);
    mExit.code = mExit.signaled ? WTERMSIG(status) : WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    mExit.lastLine = lastLineOf(mStderr);
    return mExit;
}

bool ChildProcess::write(const void* data, size_t n) {
    if (mWrite < 0) return false;
    // SIGPIPE blocked in this thread while writing: a child that has died gives EPIPE, and the
    // signal that raised is taken back before unblocking (the parent may not ignore SIGPIPE).
    sigset_t pipeSignal, old, pending;
    sigemptyset(&pipeSignal);
    sigaddset(&pipeSignal, SIGPIPE);
    sigemptyset(&pending);
    sigpending(&pending);
    const bool wasPending = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipeSignal, &old);
    const bool ok = writeAll(mWrite, data, n);
    if (!ok && errno == EPIPE && !wasPending) {
        const struct timespec zero {};
        while (sigtimedwait(&pipeSignal, nullptr, &zero) < 0 && errno == EINTR) {
        }
    }
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    return ok;
}

std::string ChildProcess::describe(const Exit& exit) {
    if (!exit.signaled) return "exit status " + std::to_string(exit.code);
    std::string text = "signal " + std::to_string(exit.code);
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 32))
    if (const char* name = sigabbrev_np(exit.code)) text += std::string(", SIG") + name;
#else
    if (const char* name = strsignal(exit.code)) text += std::string(", ") + name;
#endif
    return text;
}

bool writeAll(int fd, const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (n > 0) {
        const ssize_t put = ::write(fd, p, n);
        if (put < 0 && errno == EINTR) continue;
        if (put <= 0) return false;
        p += put;
        n -= size_t(put);
    }
    return true;
}

bool readAll(int fd, void* data, size_t n) {
    auto* p = static_cast<unsigned char*>(data);
    while (n > 0) {
        const ssize_t got = ::read(fd, p, n);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) return false;
        p += got;
        n -= size_t(got);
    }
    return true;
}

} // namespace eigenpack::detail
