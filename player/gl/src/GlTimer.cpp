#include "eigenpack/player/gl/GlTimer.h"

#include <cstddef>

namespace eigenpack::gl {

GlTimer::GlTimer() {
    glGenQueries(2 * kRing, mQueries.data());
}

GlTimer::~GlTimer() {
    glDeleteQueries(2 * kRing, mQueries.data());
}

void GlTimer::begin() {
    // A query still in flight in this slot is dropped (its result is older than kRing frames).
    glQueryCounter(mQueries[std::size_t(2 * mNext)], GL_TIMESTAMP);
}

void GlTimer::end() {
    glQueryCounter(mQueries[std::size_t(2 * mNext + 1)], GL_TIMESTAMP);
    mPending[std::size_t(mNext)] = true;
    mNext = (mNext + 1) % kRing;
}

double GlTimer::resultMs(std::size_t slot) {
    GLuint64 begin = 0, end = 0;
    glGetQueryObjectui64v(mQueries[2 * slot], GL_QUERY_RESULT, &begin);
    glGetQueryObjectui64v(mQueries[2 * slot + 1], GL_QUERY_RESULT, &end);
    mPending[slot] = false;
    return end > begin ? double(end - begin) * 1e-6 : 0.0;
}

double GlTimer::latestMs() {
    for (int i = 1; i <= kRing; ++i) { // oldest first, so the newest finished one wins
        const std::size_t q = std::size_t((mNext + i - 1) % kRing);
        if (!mPending[q]) continue;
        GLint ready = 0;
        glGetQueryObjectiv(mQueries[2 * q + 1], GL_QUERY_RESULT_AVAILABLE, &ready);
        if (!ready) continue;
        mLatest = resultMs(q);
    }
    return mLatest;
}

double GlTimer::waitMs() {
    const std::size_t q = std::size_t((mNext + kRing - 1) % kRing);
    mLatest = resultMs(q); // blocks until available
    return mLatest;
}

} // namespace eigenpack::gl
