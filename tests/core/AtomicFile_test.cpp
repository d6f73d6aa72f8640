// Atomic writes leave nothing behind: a write killed mid-way leaves the old file whole and a
// temporary file, which the next write of the same target removes once its writer is gone
// (docs/reliability.md, "Nothing lost"). Temporaries of live writers, or locked ones, stay.
#include "TestSupport.h"
#include "eigenpack/core/AtomicFile.h"

#include <csignal>
#include <fcntl.h>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using namespace eigenpack;

namespace {

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// The temporary files beside `target` (".<name>.tmp*").
std::vector<fs::path> temporariesOf(const fs::path& target) {
    std::vector<fs::path> out;
    std::string prefix(".");
    prefix.append(target.filename().string()).append(".tmp");
    for (const auto& e : fs::directory_iterator(target.parent_path()))
        if (e.path().filename().string().starts_with(prefix)) out.push_back(e.path());
    return out;
}

// Runs `body` in a child process and returns how it ended (waitpid status).
template <class F> int inChild(F body) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        body();
        ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
}

// A pid that was a process a moment ago and is gone now.
pid_t deadPid() {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return pid;
}

// `head` `pid` `tail`, built by appending (GCC 12 -O3 warns falsely, -Wrestrict, on operator+ chains).
std::string named(const std::string& head, long pid, const std::string& tail = "") {
    std::string s(head);
    s.append(std::to_string(pid)).append(tail);
    return s;
}

void touch(const fs::path& p, const std::string& text = "partial") {
    std::ofstream(p) << text;
}

} // namespace

TEST(AtomicFile, WriteKilledMidWayLeavesTheOldFileAndTheNextWriteRemovesItsTemporary) {
    const fs::path dir = test::tempDir();
    const fs::path target = dir / "p.epk";
    writeFileAtomic(target, std::string_view("old contents"));
    ASSERT_TRUE(temporariesOf(target).empty());
    // Three writers SIGKILLed while they write (half the new bytes are in their temporary file).
    for (int i = 0; i < 3; ++i) {
        const int status = inChild([&] {
            writeFileAtomicVia(target, [](const fs::path& tmp) {
                std::ofstream(tmp) << "new con";
                ::raise(SIGKILL);
            });
        });
        ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    }
    EXPECT_EQ(readText(target), "old contents");
    ASSERT_EQ(temporariesOf(target).size(), 3u) << "each killed write leaves its temporary";
    writeFileAtomic(target, std::string_view("new contents"));
    EXPECT_EQ(readText(target), "new contents");
    EXPECT_TRUE(temporariesOf(target).empty()) << temporariesOf(target).front();
}

TEST(AtomicFile, TemporariesOfLiveOrLockedWritersAndOtherFilesStay) {
    const fs::path dir = test::tempDir();
    const fs::path target = dir / "p.epk";
    // A writer that is still running (its pid is alive): its temporary is in use.
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t live = ::fork();
    if (live == 0) {
        char c;
        ::close(ready[1]);
        [[maybe_unused]] ssize_t n = ::read(ready[0], &c, 1); // until the parent closes its end
        ::_exit(0);
    }
    ::close(ready[0]);
    const fs::path ofLive = dir / named(".p.epk.tmp", live, "_0_1");
    // A writer whose pid is not alive here but whose lock is held (another machine on a shared
    // file system; this process stands in for it).
    const fs::path locked = dir / named(".p.epk.tmp", deadPid(), "_0_2");
    // Names that are not this target's temporaries, or not in the temporary form.
    const pid_t dead = deadPid();
    const std::vector<fs::path> others = {dir / named(".q.epk.tmp", dead, "_0_3"),
                                          dir / named(".p.epk.tmp", dead), dir / ".p.epk.tmpnotapid_0_4",
                                          dir / "p.epk.tmp1_0_5"};
    const fs::path stale = dir / named(".p.epk.tmp", dead, "_0_6");
    for (const fs::path& p : others)
        touch(p);
    touch(ofLive);
    touch(locked);
    touch(stale);
    const int lockFd = ::open(locked.c_str(), O_RDONLY);
    ASSERT_GE(lockFd, 0);
    ASSERT_EQ(::flock(lockFd, LOCK_EX | LOCK_NB), 0);

    writeFileAtomic(target, std::string_view("contents"));
    EXPECT_FALSE(fs::exists(stale)) << "a dead writer's temporary must go";
    EXPECT_TRUE(fs::exists(ofLive)) << "a live writer's temporary must stay";
    EXPECT_TRUE(fs::exists(locked)) << "a locked temporary must stay";
    for (const fs::path& p : others)
        EXPECT_TRUE(fs::exists(p)) << p;

    // NoSync writes (an image set's images) do not scan the folder.
    touch(stale);
    writeFileAtomic(target, std::string_view("contents"), Durability::NoSync);
    EXPECT_TRUE(fs::exists(stale));

    // Once the lock is free and the live writer is gone, both are leftovers too.
    ::close(lockFd);
    ::close(ready[1]);
    ::waitpid(live, nullptr, 0);
    writeFileAtomic(target, std::string_view("contents"));
    EXPECT_FALSE(fs::exists(ofLive));
    EXPECT_FALSE(fs::exists(locked));
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_EQ(readText(target), "contents");
}
