// Decoding of coded integer rows (basisStorage 4 and 5, QMEA): read once at load (ScoreDecoding.h).
#include "eigenpack/player/RansCore.h"
#include "eigenpack/player/ScoreDecoding.h"

namespace eigenpack {

using namespace rans;

CodedRows parseCodedRows(std::span<const std::byte> bytes, size_t rowCount, const std::string& sourceName,
                         const std::string& section) {
    CodedRows r;
    size_t at = 0;
    auto need = [&](uint64_t n, const char* what) {
        if (n > bytes.size() - at)
            failIn(sourceName, section, cat("coded rows truncated in ", what, " (", bytes.size(), " bytes)"));
    };
    need(4, "the class count");
    const uint32_t classCount = loadLe32(bytes.data());
    at = 4;
    if (classCount > uint32_t(kScoreMaxClasses))
        failIn(sourceName, section, cat(classCount, " classes (at most ", kScoreMaxClasses, ")"));
    r.classFreq = loadModels(bytes, at, classCount, [&](const std::string& what) {
        failIn(sourceName, section, "coded rows: " + what);
    });
    need(rowCount, "the row classes");
    r.rowClass.resize(rowCount);
    for (size_t i = 0; i < rowCount; ++i) {
        r.rowClass[i] = uint8_t(bytes[at + i]);
        if (r.rowClass[i] >= classCount)
            failIn(sourceName, section, cat("row ", i, " uses class ", r.rowClass[i], " of ", classCount));
    }
    at += rowCount;
    need(4, "the stream");
    r.stream.assign(bytes.begin() + std::ptrdiff_t(at), bytes.end());
    return r;
}

void decodeRows(const CodedRows& r, std::span<const uint32_t> rowLength, std::span<int32_t> out,
                int64_t maxMagnitude, const std::string& sourceName, const std::string& section) {
    struct Entry {
        uint16_t start = 0, freq = 0;
    };
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (rowLength.size() != r.rowClass.size() || total != out.size())
        failIn(sourceName, section,
               cat("coded rows: ", r.rowClass.size(), " rows coded, ", rowLength.size(), " rows of ", total,
                   " values asked for ", out.size()));
    if (total > kScoreMaxScoresPerByte * r.stream.size())
        failIn(sourceName, section, cat(total, " values cannot be coded in ", r.stream.size(), " bytes"));
    if (r.stream.size() < 4) failIn(sourceName, section, "coded rows: stream shorter than 4 bytes");
    std::vector<std::vector<uint8_t>> lookup(r.classFreq.size());
    std::vector<std::vector<Entry>> entries(r.classFreq.size());
    for (size_t k = 0; k < r.classFreq.size(); ++k) {
        uint32_t sum = 0;
        for (uint16_t f : r.classFreq[k])
            sum += f;
        if (!r.classFreq[k].empty() &&
            (sum != kScoreProbScale || !buildDecodeTables(r.classFreq[k], lookup[k], entries[k])))
            failIn(sourceName, section,
                   cat("class ", k, ": frequencies sum to ", sum, ", not ", kScoreProbScale));
    }
    RansReader in(r.stream.data(), r.stream.data() + r.stream.size());
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        const uint8_t k = r.rowClass[i];
        if (rowLength[i] > 0 && lookup[k].empty())
            failIn(sourceName, section, cat("row ", i, " uses class ", k, ", which has no model"));
        for (uint32_t j = 0; j < rowLength[i]; ++j) {
            int64_t q = 0;
            if (!in.value(lookup[k], entries[k], q))
                failIn(sourceName, section, cat("coded rows: stream ends early in row ", i));
            if (q > maxMagnitude || -q > maxMagnitude)
                failIn(sourceName, section,
                       cat("row ", i, ": value ", q, " outside [-", maxMagnitude, ", ", maxMagnitude, "]"));
            out[at++] = int32_t(q);
        }
    }
    if (!in.finished()) failIn(sourceName, section, "coded rows: stream does not decode to its end");
}

} // namespace eigenpack
