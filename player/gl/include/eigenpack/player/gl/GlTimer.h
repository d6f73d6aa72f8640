// GPU time of a stretch of GL commands (GL_TIME_ELAPSED queries, GL 3.3 core). A small ring of
// queries so reading a result never stalls the pipeline: latestMs() is the newest finished
// measurement (a frame or two old), waitMs() blocks for the one just ended (benchmarks).
#pragma once

#include "eigenpack/player/gl/GlApi.h"

#include <array>

namespace eigenpack::gl {

class GlTimer {
  public:
    GlTimer();
    GlTimer(const GlTimer&) = delete;
    GlTimer& operator=(const GlTimer&) = delete;
    ~GlTimer();

    void begin();
    void end();
    // Milliseconds of the newest finished begin/end pair; negative before the first one.
    double latestMs();
    // Milliseconds of the pair that end() just closed, waiting for the GPU.
    double waitMs();

  private:
    static constexpr int kRing = 4;
    std::array<GLuint, kRing> mQueries{};
    std::array<bool, kRing> mPending{};
    int mNext = 0;
    double mLatest = -1.0;
};

} // namespace eigenpack::gl
