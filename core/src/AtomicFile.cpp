#include "eigenpack/core/AtomicFile.h"

#include "eigenpack/player/Error.h"

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <random>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>
#include <vector>

namespace eigenpack {
namespace fs = std::filesystem;

namespace {

// ".<name>.tmp": what every temporary file of `path` starts with; the writer's pid follows.
std::string temporaryPrefix(const fs::path& path) {
    // Built by appending: GCC 12 -O3 warns falsely (-Wrestrict) on a chain of operator+.
    std::string name(".");
    name.append(path.filename().string()).append(".tmp");
    return name;
}

fs::path temporaryBeside(const fs::path& path) {
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    std::string name = temporaryPrefix(path);
    name.append(std::to_string(::getpid()));
    name.append("_").append(std::to_string(counter++)).append("_").append(std::to_string(rd() % 100000));
    return path.parent_path() / name;
}

void fsyncPath(const fs::path& path, int flags) {
    int fd = ::open(path.c_str(), flags);
    if (fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
}

void commit(const fs::path& tmp, const fs::path& path, Durability durability) {
    if (durability == Durability::Sync) fsyncPath(tmp, O_RDONLY);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw Error(path, "cannot replace file: " + ec.message());
    }
    if (durability == Durability::Sync)
        fsyncPath(path.parent_path().empty() ? fs::path(".") : path.parent_path(), O_RDONLY | O_DIRECTORY);
}

// The temporary file, created empty and locked (flock) for as long as this process writes it: a
// lock that is free means its writer is gone, also on a file system shared between machines.
class LockedTemporary {
  public:
    explicit LockedTemporary(const fs::path& path) : tmp_(temporaryBeside(path)) {
        fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd_ < 0) throw Error(path, std::string("cannot create file: ") + std::strerror(errno));
        ::flock(fd_, LOCK_EX | LOCK_NB); // best effort: where locks are unsupported the pid decides
    }
    ~LockedTemporary() {
        if (fd_ >= 0) ::close(fd_);
    }
    LockedTemporary(const LockedTemporary&) = delete;
    LockedTemporary& operator=(const LockedTemporary&) = delete;
    const fs::path& path() const { return tmp_; }

  private:
    fs::path tmp_;
    int fd_ = -1;
};

// Temporary files of `path` that killed writers left (docs/reliability.md, "Nothing lost"): their
// pid (in the name) is not a live process here and nobody holds their lock. Errors are ignored.
void removeStaleTemporaries(const fs::path& path) {
    const std::string prefix = temporaryPrefix(path);
    const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    std::error_code ec;
    std::vector<fs::path> stale;
    for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (!name.starts_with(prefix)) continue;
        const char* digits = name.c_str() + prefix.size();
        char* after = nullptr;
        const long pid = std::strtol(digits, &after, 10);
        if (after == digits || *after != '_' || pid <= 0 || pid == long(::getpid())) continue;
        if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
        stale.push_back(it->path());
    }
    for (const fs::path& p : stale) {
        const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
        if (fd < 0) continue;
        if (::flock(fd, LOCK_EX | LOCK_NB) == 0) ::unlink(p.c_str());
        ::close(fd);
    }
}

} // namespace

void writeFileAtomic(const fs::path& path, std::span<const std::byte> bytes, Durability durability) {
    writeFileAtomicVia(
        path,
        [&](const fs::path& tmp) {
            int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd < 0) throw Error(path, std::string("cannot create file: ") + std::strerror(errno));
            size_t done = 0;
            while (done < bytes.size()) {
                ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
                if (n < 0) {
                    if (errno == EINTR) continue;
                    int err = errno;
                    ::close(fd);
                    throw Error(path, std::string("write failed: ") + std::strerror(err));
                }
                done += size_t(n);
            }
            if (::close(fd) != 0) throw Error(path, std::string("close failed: ") + std::strerror(errno));
        },
        durability);
}

void writeFileAtomic(const fs::path& path, std::string_view text, Durability durability) {
    writeFileAtomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())), durability);
}

void writeFileAtomicVia(const fs::path& path, const std::function<void(const fs::path& tmp)>& write,
                        Durability durability) {
    if (!path.parent_path().empty() && !fs::is_directory(path.parent_path()))
        throw Error(path, "directory does not exist");
    const LockedTemporary tmp(path);
    try {
        write(tmp.path());
    } catch (...) {
        std::error_code ec;
        fs::remove(tmp.path(), ec);
        throw;
    }
    commit(tmp.path(), path, durability);
    // Sync writes (packs, manifests, projects, autosaves) remove what killed writes of the same
    // target left; NoSync ones (the many images of an image set, written into a staging folder
    // that is itself cleaned up) skip the folder scan.
    if (durability == Durability::Sync) removeStaleTemporaries(path);
}

} // namespace eigenpack
