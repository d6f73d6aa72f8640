#include "BackgroundJobs.h"

#include <cstdio>
#include <exception>
#include <sys/resource.h>
#include <unistd.h>

namespace eigenpack::studio {

Worker::Worker() : mThread([this] { run(); }) {}

Worker::~Worker() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
        mPending = nullptr;
        mCancel = true;
    }
    mWake.notify_all();
    mThread.join();
}

void Worker::submit(Job job) {
    {
        std::lock_guard lock(mMutex);
        mPending = std::move(job);
        mCancel = true; // the running job, if any; reset before the next one starts
    }
    mWake.notify_all();
}

void Worker::cancel() {
    std::lock_guard lock(mMutex);
    mPending = nullptr;
    mCancel = true;
}

bool Worker::busy() {
    std::lock_guard lock(mMutex);
    return mRunning || mPending;
}

void Worker::run() {
    // Background work yields to the UI thread: nice is per thread on Linux and inherited by the
    // threads the ray caster and the bake start from here. Best effort; failure changes nothing.
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), kNice);
    for (;;) {
        Job job;
        {
            std::unique_lock lock(mMutex);
            mWake.wait(lock, [this] { return mStop || mPending; });
            if (mStop) return;
            job = std::move(mPending);
            mPending = nullptr;
            mCancel = false;
            mRunning = true;
        }
        try {
            job(mCancel);
        } catch (const std::exception& e) {
            // Jobs report their own errors to their mailbox; this is the last resort.
            std::fprintf(stderr, "eigenpack-studio: background job failed: %s\n", e.what());
        }
        std::lock_guard lock(mMutex);
        mRunning = false;
    }
}

} // namespace eigenpack::studio
