// posix_spawnp with three pipes and a poll loop: stdin is written while stdout and stderr are
// drained, so a child that writes as it reads (a codec streaming frames) never blocks on a full pipe.
#include "Subprocess.h"

#include <array>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace eigenpack::detail {

namespace {

struct Fd {
    int fd = -1;
    Fd() = default;
    explicit Fd(int f) : fd(f) {}
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() { reset(); }
    void reset() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
};

// Close-on-exec pipes: children spawned by other threads at the same time must not inherit
// another child's stdin write end (its reader would never see end of file).
bool makePipe(Fd& readEnd, Fd& writeEnd) {
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) return false;
    readEnd.fd = p[0];
    writeEnd.fd = p[1];
    return true;
}

// SIGPIPE blocked on this thread while it writes to a child that may have exited: write() then
// fails with EPIPE instead of killing the process; a pending SIGPIPE is consumed before unblocking.
class SigpipeGuard {
  public:
    SigpipeGuard() {
        sigset_t pipeSet;
        sigemptyset(&pipeSet);
        sigaddset(&pipeSet, SIGPIPE);
        pthread_sigmask(SIG_BLOCK, &pipeSet, &mOld);
    }
    ~SigpipeGuard() {
        sigset_t pipeSet;
        sigemptyset(&pipeSet);
        sigaddset(&pipeSet, SIGPIPE);
        sigset_t pending;
        sigpending(&pending);
        if (sigismember(&pending, SIGPIPE)) {
            const timespec zero{0, 0};
            while (sigtimedwait(&pipeSet, nullptr, &zero) > 0) {
            }
        }
        pthread_sigmask(SIG_SETMASK, &mOld, nullptr);
    }
    SigpipeGuard(const SigpipeGuard&) = delete;
    SigpipeGuard& operator=(const SigpipeGuard&) = delete;

  private:
    sigset_t mOld{};
};

} // namespace

ProcessResult runPiped(const std::vector<std::string>& argv, std::span<const uint8_t> input,
                       const std::vector<std::string>& extraEnv) {
    ProcessResult r;
    if (argv.empty()) return r;
    Fd inRead, inWrite, outRead, outWrite, errRead, errWrite;
    if (!makePipe(inRead, inWrite) || !makePipe(outRead, outWrite) || !makePipe(errRead, errWrite)) {
        r.err = std::string("pipe: ") + std::strerror(errno);
        return r;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, inRead.fd, 0);
    posix_spawn_file_actions_adddup2(&actions, outWrite.fd, 1);
    posix_spawn_file_actions_adddup2(&actions, errWrite.fd, 2);

    std::vector<char*> args;
    for (const std::string& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::vector<char*> env;
    for (char** e = environ; e && *e; ++e)
        env.push_back(*e);
    for (const std::string& e : extraEnv)
        env.push_back(const_cast<char*>(e.c_str()));
    env.push_back(nullptr);

    pid_t pid = -1;
    const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
        r.err = argv[0] + ": " + std::strerror(spawned);
        return r;
    }
    r.started = true;
    inRead.reset();
    outWrite.reset();
    errWrite.reset();
    ::fcntl(inWrite.fd, F_SETFL, ::fcntl(inWrite.fd, F_GETFL) | O_NONBLOCK);
    if (input.empty()) inWrite.reset();

    {
        const SigpipeGuard guard;
        size_t written = 0;
        std::array<uint8_t, 65536> buffer{};
        while (outRead.fd >= 0 || errRead.fd >= 0) {
            std::array<pollfd, 3> fds{};
            nfds_t n = 0;
            const int inSlot = inWrite.fd >= 0 ? int(n) : -1;
            if (inWrite.fd >= 0) fds[n++] = {inWrite.fd, POLLOUT, 0};
            const int outSlot = outRead.fd >= 0 ? int(n) : -1;
            if (outRead.fd >= 0) fds[n++] = {outRead.fd, POLLIN, 0};
            const int errSlot = errRead.fd >= 0 ? int(n) : -1;
            if (errRead.fd >= 0) fds[n++] = {errRead.fd, POLLIN, 0};
            if (::poll(fds.data(), n, -1) < 0) {
                if (errno == EINTR) continue;
                break;
            }
            if (inSlot >= 0 && fds[size_t(inSlot)].revents) {
                const ssize_t w = ::write(inWrite.fd, input.data() + written, input.size() - written);
                if (w > 0) written += size_t(w);
                if ((w < 0 && errno != EAGAIN && errno != EINTR) || written == input.size()) inWrite.reset();
            }
            auto drain = [&](int slot, Fd& fd, auto&& sink) {
                if (slot < 0 || !fds[size_t(slot)].revents) return;
                const ssize_t got = ::read(fd.fd, buffer.data(), buffer.size());
                if (got > 0)
                    sink(buffer.data(), size_t(got));
                else if (got == 0 || (errno != EAGAIN && errno != EINTR))
                    fd.reset();
            };
            drain(outSlot, outRead, [&](const uint8_t* p, size_t k) { r.out.insert(r.out.end(), p, p + k); });
            drain(errSlot, errRead, [&](const uint8_t* p, size_t k) { r.err.append(p, p + k); });
        }
        inWrite.reset();
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

std::string reasonLine(const std::string& text) {
    auto clip = [](std::string line) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
            line.pop_back();
        return line.size() > 200 ? line.substr(0, 197) + "..." : line;
    };
    for (size_t begin = 0; begin < text.size();) {
        size_t end = text.find('\n', begin);
        if (end == std::string::npos) end = text.size();
        const size_t at = text.find(" @ ", begin);
        if (text.compare(begin, 1, "[") == 0 && at < end) {
            // "[libx265 @ 0x55eb...] message" -> "[libx265] message"
            const size_t close = text.find(']', at);
            if (close < end) return clip(text.substr(begin, at - begin) + text.substr(close, end - close));
            return clip(text.substr(begin, end - begin));
        }
        begin = end + 1;
    }
    size_t end = text.size();
    while (end > 0) {
        while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r' || text[end - 1] == ' '))
            --end;
        size_t begin = text.rfind('\n', end == 0 ? 0 : end - 1);
        begin = begin == std::string::npos ? 0 : begin + 1;
        if (end > begin) return clip(text.substr(begin, end - begin));
        end = begin;
    }
    return {};
}

} // namespace eigenpack::detail
