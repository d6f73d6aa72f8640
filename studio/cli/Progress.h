// A terminal progress bar: redraws one line on a TTY, prints a line every 10 % otherwise
// (so CI logs stay short). Thread-safe: workers may call update().
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace eigenpack::cli {

class Progress {
  public:
    // `unit` names what is counted (e.g. "views"); `rateUnit` and rateScale turn done items
    // into a second rate (e.g. rays/s = done * raysPerView).
    Progress(std::string label, int total, std::string rateUnit = "", double rateScale = 0);
    void update(int done);
    void finish();
    double seconds() const;

  private:
    void draw(int done, bool final);

    std::string mLabel;
    int mTotal;
    std::string mRateUnit;
    double mRateScale;
    bool mTty;
    int mLastDecile = -1;
    bool mFinished = false;
    std::chrono::steady_clock::time_point mStart;
    std::chrono::steady_clock::time_point mLastDraw;
    std::mutex mMutex;
};

// "1.23 GB", "456 kB"
std::string formatBytes(double bytes);
// "12.3 M"
std::string formatCount(double value);

} // namespace eigenpack::cli
