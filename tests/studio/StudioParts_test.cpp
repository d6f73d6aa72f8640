// Unit tests of the studio's non-GUI parts (background worker, autosave files, recent files),
// compiled in from studio/app when the GUI is built (see tests/CMakeLists.txt).
#include "TestSupport.h"

#ifdef EIGENPACK_STUDIO_PARTS
#include "Autosave.h"
#include "BackgroundJobs.h"
#include "RecentFiles.h"
#include "eigenpack/player/Error.h"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <gtest/gtest.h>
#include <thread>

namespace fs = std::filesystem;
using namespace eigenpack;
using namespace eigenpack::studio;

namespace {

void waitIdle(Worker& w) {
    for (int i = 0; i < 2000 && w.busy(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

} // namespace

TEST(StudioWorker, LatestJobWinsAndTheRunningOneIsCancelled) {
    Worker w;
    std::atomic<bool> firstStarted{false}, firstSawCancel{false}, released{false};
    std::atomic<int> ran{0}, last{0};
    w.submit([&](const std::atomic<bool>& cancel) {
        firstStarted = true;
        // Held until all three submissions are in, so the test does not race the worker.
        while (!cancel || !released)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        firstSawCancel = true;
    });
    while (!firstStarted)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_TRUE(w.busy());
    // Three submissions while the first one runs: it is cancelled, only the last one runs.
    for (int i = 1; i <= 3; ++i)
        w.submit([&, i](const std::atomic<bool>&) {
            ++ran;
            last = i;
        });
    released = true;
    waitIdle(w);
    EXPECT_FALSE(w.busy());
    EXPECT_TRUE(firstSawCancel);
    EXPECT_EQ(ran, 1);
    EXPECT_EQ(last, 3);
}

TEST(StudioWorker, CancelDropsTheWaitingJobAndAFailingJobDoesNotStopTheWorker) {
    Worker w;
    w.submit([](const std::atomic<bool>&) { throw Error("boom"); });
    waitIdle(w);
    std::atomic<bool> ran{false};
    w.submit([&](const std::atomic<bool>&) { ran = true; });
    waitIdle(w);
    EXPECT_TRUE(ran);
    std::atomic<bool> blockerStarted{false}, dropped{true};
    w.submit([&](const std::atomic<bool>& cancel) {
        blockerStarted = true;
        while (!cancel)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    while (!blockerStarted)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    w.submit([&](const std::atomic<bool>&) { dropped = false; });
    w.cancel();
    waitIdle(w);
    EXPECT_FALSE(w.busy());
    EXPECT_TRUE(dropped);
}

TEST(StudioAutosave, NewerAutosaveIsOfferedAndRoundTrips) {
    const fs::path dir = test::tempDir();
    Project p;
    p.name = "auto";
    p.volume.phantomSize = 16;
    p.bake.cellSize = 7;
    p.file = dir / "p.json";
    saveProject(p.file, p);
    EXPECT_FALSE(autosaveIsNewer(p.file));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    p.bake.cellSize = 9;
    writeAutosave(p);
    EXPECT_EQ(autosavePath(p.file), dir / "p.json.autosave");
    EXPECT_TRUE(autosaveIsNewer(p.file));
    const Project back = loadAutosave(p.file);
    EXPECT_EQ(back.bake.cellSize, 9);
    EXPECT_EQ(back.file, p.file);
    // Saving the project afterwards makes the autosave stale.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    saveProject(p.file, p);
    EXPECT_FALSE(autosaveIsNewer(p.file));
    removeAutosave(p.file);
    EXPECT_FALSE(fs::exists(autosavePath(p.file)));
    removeAutosave(p.file); // absent: no error
}

TEST(StudioAutosave, BrokenAutosaveNamesTheFile) {
    const fs::path dir = test::tempDir();
    std::ofstream(dir / "p.json.autosave") << "{ not json";
    try {
        loadAutosave(dir / "p.json");
        FAIL() << "expected an Error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("p.json.autosave"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
    }
}

TEST(StudioRecentFiles, NewestFirstDeduplicatedCappedAndPersisted) {
    const fs::path dir = test::tempDir();
    RecentFiles r;
    r.store = dir / "cfg" / "recent.json";
    for (int i = 0; i < 12; ++i) {
        std::string name = "p";
        name.append(std::to_string(i)).append(".json"); // append: GCC 12 -Wrestrict on operator+ chains
        ASSERT_TRUE(r.add(dir / name));
    }
    ASSERT_TRUE(r.add(dir / "p5.json"));
    ASSERT_EQ(r.files.size(), RecentFiles::kMaxFiles);
    EXPECT_EQ(r.files.front(), dir / "p5.json");
    EXPECT_EQ(r.files[1], dir / "p11.json");
    EXPECT_EQ(std::count(r.files.begin(), r.files.end(), dir / "p5.json"), 1);
    RecentFiles again;
    again.store = r.store;
    again.load();
    EXPECT_EQ(again.files, r.files);
    std::ofstream(r.store) << "garbage";
    again.load();
    EXPECT_TRUE(again.files.empty()) << "a broken list is dropped";
}

TEST(StudioRecentFiles, ConfigDirFollowsXdg) {
    const char* old = std::getenv("XDG_CONFIG_HOME");
    const std::string saved = old ? old : "";
    setenv("XDG_CONFIG_HOME", "/tmp/xdg-test", 1);
    EXPECT_EQ(studioConfigDir(), fs::path("/tmp/xdg-test/eigenpack-studio"));
    if (old)
        setenv("XDG_CONFIG_HOME", saved.c_str(), 1);
    else
        unsetenv("XDG_CONFIG_HOME");
}
#endif
