#include "Progress.h"

#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace eigenpack::cli {

Progress::Progress(std::string label, int total, std::string rateUnit, double rateScale)
    : mLabel(std::move(label)), mTotal(total), mRateUnit(std::move(rateUnit)), mRateScale(rateScale),
      mTty(::isatty(STDERR_FILENO)), mStart(std::chrono::steady_clock::now()), mLastDraw(mStart) {}

double Progress::seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
}

void Progress::update(int done) {
    std::lock_guard lock(mMutex);
    if (mFinished) return;
    auto now = std::chrono::steady_clock::now();
    if (mTty) {
        if (now - mLastDraw < std::chrono::milliseconds(100) && done < mTotal) return;
        mLastDraw = now;
        draw(done, false);
    } else {
        int decile = mTotal > 0 ? done * 10 / mTotal : 10;
        if (decile == mLastDecile || decile >= 10) return; // finish() prints the last line
        mLastDecile = decile;
        draw(done, false);
    }
}

void Progress::finish() {
    std::lock_guard lock(mMutex);
    if (mFinished) return;
    mFinished = true;
    draw(mTotal, true);
}

void Progress::draw(int done, bool final) {
    double t = seconds();
    double frac = mTotal > 0 ? double(done) / mTotal : 1.0;
    constexpr int kWidth = 28;
    int filled = int(frac * kWidth + 0.5);
    std::string bar(size_t(filled), '#');
    bar.append(size_t(kWidth - filled), '.');
    std::string rate;
    if (!mRateUnit.empty() && t > 0) rate = "  " + formatCount(done * mRateScale / t) + " " + mRateUnit;
    std::string eta;
    if (!final && done > 0 && done < mTotal) {
        double remaining = t * (mTotal - done) / done;
        char buf[32];
        std::snprintf(buf, sizeof buf, "  ETA %.0f s", std::ceil(remaining));
        eta = buf;
    } else if (final) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "  %.2f s", t);
        eta = buf;
    }
    std::fprintf(stderr, "%s%-8s [%s] %d/%d%s%s%s", mTty ? "\r" : "", mLabel.c_str(), bar.c_str(), done,
                 mTotal, rate.c_str(), eta.c_str(), mTty ? "\033[K" : "\n");
    if (mTty && final) std::fputc('\n', stderr);
    std::fflush(stderr);
}

std::string formatBytes(double bytes) {
    const char* units[] = {"B", "kB", "MB", "GB", "TB"};
    int u = 0;
    while (bytes >= 1000 && u < 4) {
        bytes /= 1000;
        ++u;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.2f %s", bytes, units[u]);
    return buf;
}

std::string formatCount(double v) {
    const char* units[] = {"", " k", " M", " G"};
    int u = 0;
    while (std::abs(v) >= 1000 && u < 3) {
        v /= 1000;
        ++u;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g%s", v, units[u]);
    return buf;
}

} // namespace eigenpack::cli
