// Decoding of QSCR score sections and coded basis rows (ScoreDecoding.h): what every reader runs.
#include "eigenpack/player/ScoreDecoding.h"

#include "eigenpack/player/RansCore.h"

#include <algorithm>
#include <cmath>

namespace eigenpack {

using namespace rans;

CodedScores parseCodedScores(std::span<const std::byte> bytes, uint32_t viewCount, uint32_t scoresPerView,
                             const std::string& sourceName) {
    CodedScores c;
    c.viewCount = viewCount;
    c.scoresPerView = scoresPerView;
    if (uint64_t(viewCount) * scoresPerView > kScoreMaxScoresPerByte * uint64_t(bytes.size()))
        fail(sourceName, cat(viewCount, " views x ", scoresPerView, " scores cannot be coded in ",
                             bytes.size(), " bytes (at most ", kScoreMaxScoresPerByte, " scores per byte)"));
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            fail(sourceName, cat("truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(8, "the step and class count");
    c.step = loadLeF32(bytes.data());
    const uint32_t modelField = loadLe32(bytes.data() + 4);
    const uint32_t classCount = modelField & 0xffffu; // models: classes x contexts
    const uint32_t contexts = modelField >> 16;
    at = 8;
    if (!(c.step > 0) || !std::isfinite(c.step))
        fail(sourceName, cat("step ", c.step, " is not > 0 and finite"));
    if (contexts != 0 && contexts != uint32_t(kScoreContextCount))
        fail(sourceName, cat(contexts, " contexts per class (0 or ", kScoreContextCount, ")"));
    c.contextCount = contexts == 0 ? 1 : contexts;
    if (classCount > uint32_t(kScoreMaxClasses) * c.contextCount)
        fail(sourceName, cat(classCount, " classes (at most ", kScoreMaxClasses * c.contextCount, ")"));
    c.classFreq = loadModels(bytes, at, classCount, [&](const std::string& what) { fail(sourceName, what); });
    need(scoresPerView, "the slot classes");
    c.slotClass.resize(scoresPerView);
    if (c.contextCount > 1) c.slotFirst.resize(scoresPerView);
    for (uint32_t j = 0; j < scoresPerView; ++j) {
        const uint8_t byte = uint8_t(bytes[at + j]);
        c.slotClass[j] = byte & 0x7fu;
        if (c.contextCount > 1) {
            c.slotFirst[j] = byte >> 7;
            // Every context of the class must fit in the table; empty models are found when used.
            if ((uint64_t(c.slotClass[j]) + 1) * c.contextCount > classCount)
                fail(sourceName,
                     cat("score slot ", j, " uses class ", c.slotClass[j], ", which has no models"));
        } else if (byte >= classCount || c.classFreq[byte].empty()) {
            fail(sourceName, cat("score slot ", j, " uses class ", uint32_t(byte), ", which has no model"));
        }
    }
    at += scoresPerView;
    need(8 * (uint64_t(viewCount) + 1), "the view offsets");
    c.viewOffset.resize(size_t(viewCount) + 1);
    for (size_t v = 0; v <= viewCount; ++v)
        c.viewOffset[v] = loadLe64(bytes.data() + at + 8 * v);
    at += 8 * (size_t(viewCount) + 1);
    const uint64_t streamBytes = bytes.size() - at;
    if (c.viewOffset[0] != 0) fail(sourceName, "view offsets do not start at 0");
    for (size_t v = 0; v < viewCount; ++v)
        if (c.viewOffset[v + 1] > streamBytes || c.viewOffset[v + 1] < c.viewOffset[v] ||
            c.viewOffset[v + 1] - c.viewOffset[v] < 4)
            fail(sourceName, cat("view ", v, ": stream offsets are not ascending by at least 4 bytes"));
    if (c.viewOffset[viewCount] != streamBytes)
        fail(sourceName, cat("the streams end at ", c.viewOffset[viewCount], ", but the section has ",
                             streamBytes, " stream bytes"));
    c.streams.assign(bytes.begin() + std::ptrdiff_t(at), bytes.end());
    return c;
}

ScoreDecoder::ScoreDecoder(const CodedScores& coded, std::string sourceName)
    : mCoded(coded), mSource(std::move(sourceName)) {
    mLookup.resize(coded.classFreq.size());
    mEntries.resize(coded.classFreq.size());
    for (size_t k = 0; k < coded.classFreq.size(); ++k)
        if (!coded.classFreq[k].empty() && !buildDecodeTables(coded.classFreq[k], mLookup[k], mEntries[k]))
            fail(mSource, cat("class ", k, ": frequencies do not sum to the scale"));
    if (coded.contextCount == 1)
        for (uint8_t k : coded.slotClass)
            if (k >= mLookup.size() || mLookup[k].empty())
                fail(mSource, "a score slot uses a class without a model");
    if (coded.contextCount > 1 && coded.slotFirst.size() != coded.slotClass.size())
        fail(mSource, "contexts without block-start flags");
}

void ScoreDecoder::decodeView(uint32_t view, std::span<float> out) const {
    const CodedScores& c = mCoded;
    if (view >= c.viewCount) fail(mSource, cat("view ", view, " out of range (", c.viewCount, " views)"));
    if (out.size() != c.scoresPerView)
        fail(mSource, cat("decode buffer holds ", out.size(), " scores, not ", c.scoresPerView));
    // viewOffset ascends by >= 4 (parseCodedScores): the initial state is in range.
    RansReader in(c.streams.data() + c.viewOffset[view], c.streams.data() + c.viewOffset[size_t(view) + 1]);
    const double step = c.step;
    ContextTracker ctx;
    for (uint32_t j = 0; j < c.scoresPerView; ++j) {
        const size_t k = modelOf(c, j, ctx);
        if (k >= mLookup.size() || mLookup[k].empty())
            fail(mSource, cat("view ", view, ": score slot ", j, " needs model ", k, ", which is empty"));
        int64_t q = 0;
        if (!in.value(mLookup[k], mEntries[k], q)) fail(mSource, cat("view ", view, ": stream ends early"));
        ctx.push(q);
        out[j] = float(double(q) * step);
    }
    if (!in.finished()) fail(mSource, cat("view ", view, ": stream does not decode to its end"));
}

} // namespace eigenpack
