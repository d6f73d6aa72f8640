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

namespace {

// Symbol -> (base of z, extra bits), the inverse of scoreSymbol (ScoreSymbols.cpp), as a table.
struct SymbolBase {
    uint32_t base[kScoreSymbolCount];
    uint8_t extraBits[kScoreSymbolCount];
};
constexpr SymbolBase makeSymbolBase() {
    SymbolBase t{};
    for (int s = 0; s < kScoreSymbolCount; ++s) {
        if (s < 16) {
            t.base[s] = uint32_t(s);
            t.extraBits[s] = 0;
        } else {
            const int e = 4 + (s - 16) / 4;
            t.base[s] = uint32_t(4 + (s - 16) % 4) << (e - 2);
            t.extraBits[s] = uint8_t(e - 2);
        }
    }
    return t;
}
constexpr SymbolBase kSymbolBase = makeSymbolBase();
constexpr uint32_t kFirstFlag = 0x8000u; // mSlotModel: the slot starts a block (contexts only)

} // namespace

ScoreDecoder::ScoreDecoder(const CodedScores& coded, std::string sourceName)
    : mCoded(coded), mSource(std::move(sourceName)) {
    const size_t models = coded.classFreq.size();
    // Flat tables, one per non-empty model, found through mTableOf (no per-value pointer chasing
    // in decodeView). Table 0 is shared by the empty models: frequency 0 everywhere, which
    // decodeView reports when a value needs it.
    mTableOf.assign(models, 0);
    uint32_t tables = 1;
    for (size_t k = 0; k < models; ++k)
        if (!coded.classFreq[k].empty()) mTableOf[k] = tables++;
    mSymbolOf.assign(size_t(tables) * kBucketsPerModel, 0);
    // Table 0 (empty models): every symbol starts at the scale, so decodeView never steps past it.
    mEntry.assign(size_t(tables) * kEntriesPerModel, 0);
    std::fill_n(mEntry.begin(), kEntriesPerModel, kScoreProbScale << 16);
    for (size_t k = 0; k < models; ++k) {
        const std::vector<uint16_t>& f = coded.classFreq[k];
        if (f.empty()) continue;
        if (f.size() > kEntriesPerModel)
            fail(mSource, cat("class ", k, ": ", f.size(), " symbols (at most ", kEntriesPerModel, ")"));
        const size_t table = mTableOf[k];
        uint32_t start = 0;
        uint32_t* const e = &mEntry[table * kEntriesPerModel];
        uint8_t* const bucket = &mSymbolOf[table * kBucketsPerModel];
        for (size_t s = 0; s < f.size(); ++s) {
            if (start + f[s] > kScoreProbScale) break;
            e[s] = (start << 16) | f[s];
            // Buckets whose first slot is this symbol's.
            for (uint32_t b = (start + (1u << kBucketShift) - 1) >> kBucketShift;
                 f[s] > 0 && (b << kBucketShift) < start + f[s]; ++b)
                bucket[b] = uint8_t(s);
            start += f[s];
        }
        if (start != kScoreProbScale)
            fail(mSource, cat("class ", k, ": frequencies do not sum to the scale"));
        for (size_t s = f.size(); s < kEntriesPerModel; ++s)
            e[s] = kScoreProbScale << 16;
    }
    if (coded.contextCount > 1 && coded.slotFirst.size() != coded.slotClass.size())
        fail(mSource, "contexts without block-start flags");
    // Per slot its model (contexts: the first of its class's contexts) and the block-start flag;
    // every model a slot can reach exists, so decodeView indexes without checks.
    mSlotModel.resize(coded.slotClass.size());
    for (size_t j = 0; j < coded.slotClass.size(); ++j) {
        const uint32_t k = coded.slotClass[j];
        if (coded.contextCount == 1) {
            if (k >= models || coded.classFreq[k].empty())
                fail(mSource, "a score slot uses a class without a model");
            mSlotModel[j] = uint16_t(k);
        } else {
            if ((size_t(k) + 1) * coded.contextCount > models)
                fail(mSource, cat("score slot ", j, " uses class ", k, ", which has no models"));
            mSlotModel[j] = uint16_t(k * coded.contextCount | (coded.slotFirst[j] ? kFirstFlag : 0u));
        }
    }
}

size_t ScoreDecoder::tableBytes() const {
    return mSymbolOf.size() + mEntry.size() * sizeof(uint32_t) + mSlotModel.size() * sizeof(uint16_t) +
           mTableOf.size() * sizeof(uint32_t);
}

template <class Emit> void ScoreDecoder::decode(uint32_t view, size_t outSize, Emit emit) const {
    const CodedScores& c = mCoded;
    if (view >= c.viewCount) fail(mSource, cat("view ", view, " out of range (", c.viewCount, " views)"));
    if (outSize != c.scoresPerView)
        fail(mSource, cat("decode buffer holds ", outSize, " scores, not ", c.scoresPerView));
    // viewOffset ascends by >= 4 (parseCodedScores): the initial state is in range. The loop is
    // RansReader::value and ContextTracker (RansCore.h) with the state in registers and the
    // tables flat; the encoder (core ScoreEncoding.cpp) is the other half of the same format.
    const std::byte* p = c.streams.data() + c.viewOffset[view];
    const std::byte* const end = c.streams.data() + c.viewOffset[size_t(view) + 1];
    uint32_t x = 0;
    for (int i = 0; i < 4; ++i)
        x = (x << 8) | uint32_t(*p++);
    const uint8_t* const symbolOf = mSymbolOf.data();
    const uint32_t* const entry = mEntry.data();
    const uint32_t* const tableOf = mTableOf.data();
    const uint16_t* const slotModel = mSlotModel.data();
    const bool contexts = c.contextCount > 1;
    uint32_t a = 0, b = 0, m3 = 0; // magnitudes of the last three components of the block
    bool seen = false;
    // One value needs at most 2 renormalisation bytes for its symbol and 2 per 8 extra bits (at
    // most 28): away from the stream's end the loop reads without bounds checks, and near it
    // renormalise() checks each byte. Branch-free where the data decides (renormalisation, sign,
    // up to 8 extra bits), as those branches are unpredictable.
    constexpr ptrdiff_t kMaxBytesPerValue = 2 + 2 * 4;
    auto renormaliseFast = [&]() {
        const uint32_t one = x < kRansLow;
        x = one ? (x << 8) | uint32_t(*p) : x;
        p += one;
        const uint32_t two = x < kRansLow;
        x = two ? (x << 8) | uint32_t(*p) : x;
        p += two;
    };
    auto renormaliseChecked = [&]() {
        while (x < kRansLow) {
            if (p == end) fail(mSource, cat("view ", view, ": stream ends early"));
            x = (x << 8) | uint32_t(*p++);
        }
    };
    const uint32_t n = c.scoresPerView;
    for (uint32_t j = 0; j < n; ++j) {
        const bool fast = end - p >= kMaxBytesPerValue;
        uint32_t model = slotModel[j];
        if (contexts) {
            if (model & kFirstFlag) {
                a = b = m3 = 0;
                seen = false;
                model &= ~kFirstFlag;
            }
            model += seen ? std::min<uint32_t>(a + b + m3, uint32_t(kScoreContextCount - 2))
                          : uint32_t(kScoreContextCount - 1);
        }
        const uint32_t slot = x & (kScoreProbScale - 1);
        const size_t table = tableOf[model];
        const uint32_t* const te = entry + table * kEntriesPerModel;
        uint32_t symbol = symbolOf[table * kBucketsPerModel + (slot >> kBucketShift)];
        uint32_t e = te[symbol];
        while ((e >> 16) + (e & 0xffffu) <= slot) // a later symbol starts inside the bucket
            e = te[++symbol];
        const uint32_t freq = e & 0xffffu;
        if (freq == 0)
            fail(mSource, cat("view ", view, ": score slot ", j, " needs model ", model, ", which is empty"));
        x = freq * (x >> kScoreProbBits) + slot - (e >> 16);
        fast ? renormaliseFast() : renormaliseChecked();
        uint64_t z = kSymbolBase.base[symbol];
        const int extraBits = kSymbolBase.extraBits[symbol];
        // Extra bits in chunks of <= 8 with uniform frequency; a chunk of 0 bits leaves x as is.
        for (int done = 0;;) {
            const int bitsNow = std::min(8, extraBits - done);
            const uint32_t s = x & (kScoreProbScale - 1);
            const uint32_t bits = s >> (kScoreProbBits - bitsNow);
            x = ((x >> kScoreProbBits) << (kScoreProbBits - bitsNow)) +
                (s - (bits << (kScoreProbBits - bitsNow)));
            fast ? renormaliseFast() : renormaliseChecked();
            z |= uint64_t(bits) << done;
            done += bitsNow;
            if (done >= extraBits) break;
        }
        // z -> q: even z = 2q, odd z = -2q - 1; |q| = (z + 1) / 2.
        const int64_t q = int64_t(z >> 1) ^ -int64_t(z & 1u);
        m3 = b;
        b = a;
        a = uint32_t(std::min<uint64_t>((z + 1) >> 1, kScoreContextCount));
        seen = true;
        emit(j, q);
    }
    if (p != end || x != kRansLow) fail(mSource, cat("view ", view, ": stream does not decode to its end"));
}

void ScoreDecoder::decodeView(uint32_t view, std::span<float> out) const {
    const double step = mCoded.step;
    decode(view, out.size(), [&](uint32_t j, int64_t q) { out[j] = float(double(q) * step); });
}

void ScoreDecoder::decodeViewLevels(uint32_t view, std::span<int16_t> out) const {
    decode(view, out.size(), [&](uint32_t j, int64_t q) {
        if (q < -32768 || q > 32767)
            fail(mSource, cat("view ", view, ": score ", j, " is beyond 16-bit levels"));
        out[j] = int16_t(q);
    });
}

} // namespace eigenpack
