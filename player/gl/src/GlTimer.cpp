#include "eigenpack/player/gl/GlTimer.h"

#include <cstddef>

namespace eigenpack::gl {

GlTimer::GlTimer() {
    glGenQueries(kRing, mQueries.data());
}

GlTimer::~GlTimer() {
    glDeleteQueries(kRing, mQueries.data());
}

void GlTimer::begin() {
    // A query still in flight in this slot is dropped (its result is older than kRing frames).
    glBeginQuery(GL_TIME_ELAPSED, mQueries[std::size_t(mNext)]);
}

void GlTimer::end() {
    glEndQuery(GL_TIME_ELAPSED);
    mPending[std::size_t(mNext)] = true;
    mNext = (mNext + 1) % kRing;
}

double GlTimer::latestMs() {
    for (int i = 1; i <= kRing; ++i) { // oldest first, so the newest finished one wins
        const std::size_t q = std::size_t((mNext + i - 1) % kRing);
        if (!mPending[q]) continue;
        GLint ready = 0;
        glGetQueryObjectiv(mQueries[q], GL_QUERY_RESULT_AVAILABLE, &ready);
        if (!ready) continue;
        GLuint64 ns = 0;
        glGetQueryObjectui64v(mQueries[q], GL_QUERY_RESULT, &ns);
        mPending[q] = false;
        mLatest = double(ns) * 1e-6;
    }
    return mLatest;
}

double GlTimer::waitMs() {
    const std::size_t q = std::size_t((mNext + kRing - 1) % kRing);
    GLuint64 ns = 0;
    glGetQueryObjectui64v(mQueries[q], GL_QUERY_RESULT, &ns); // blocks until available
    mPending[q] = false;
    mLatest = double(ns) * 1e-6;
    return mLatest;
}

} // namespace eigenpack::gl
