#include "eigenpack/core/AtomicFile.h"

#include "eigenpack/player/Error.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <random>
#include <unistd.h>

namespace eigenpack {
namespace fs = std::filesystem;

namespace {

fs::path temporaryBeside(const fs::path& path) {
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    // Built by appending: GCC 12 -O3 warns falsely (-Wrestrict) on a chain of operator+.
    std::string name(".");
    name.append(path.filename().string()).append(".tmp").append(std::to_string(::getpid()));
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
    fs::path tmp = temporaryBeside(path);
    try {
        write(tmp);
    } catch (...) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw;
    }
    commit(tmp, path, durability);
}

} // namespace eigenpack
