// GPU time of a stretch of GL commands: a pair of GL_TIMESTAMP queries (glQueryCounter, GL 3.3
// core), which, unlike GL_TIME_ELAPSED, may nest (a frame timer around a pass timer). A small ring
// of pairs so reading a result never stalls the pipeline: latestMs() is the newest finished
// measurement (a frame or two old), waitMs() blocks for the one just ended (benchmarks).
#pragma once

#include "eigenpack/player/gl/GlApi.h"

#include <array>
#include <cstddef>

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
    double resultMs(std::size_t slot);

    static constexpr int kRing = 4;
    std::array<GLuint, 2 * kRing> mQueries{}; // (begin, end) per slot
    std::array<bool, kRing> mPending{};
    int mNext = 0;
    double mLatest = -1.0;
};

} // namespace eigenpack::gl
