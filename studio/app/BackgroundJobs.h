// A background worker for the studio: one thread running one job at a time, latest wins.
// Submitting a job cancels the running one (its cancel flag is set; jobs poll it) and replaces any
// job still waiting, so a burst of setting changes costs one restart, never a queue. Results go
// back through whatever the job captures (the panels keep a mutex-guarded mailbox); the UI thread
// never waits on a worker except in the destructor, which cancels and joins.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace eigenpack::studio {

class Worker {
  public:
    static constexpr int kNice = 10; // scheduling priority of the worker thread (and its children)

    using Job = std::function<void(const std::atomic<bool>& cancel)>;

    Worker();
    ~Worker();
    Worker(const Worker&) = delete;
    Worker& operator=(const Worker&) = delete;

    // Cancels the running job (if any) and queues `job` in place of any waiting one.
    void submit(Job job);
    // Cancels the running job and drops the waiting one.
    void cancel();
    // True while a job runs or waits.
    bool busy();

  private:
    void run();

    std::mutex mMutex;
    std::condition_variable mWake;
    Job mPending;
    bool mStop = false;
    bool mRunning = false;
    std::atomic<bool> mCancel{false};
    std::thread mThread; // last: starts after the members above exist
};

} // namespace eigenpack::studio
