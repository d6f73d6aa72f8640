// Coded integer rows, encoding side (ScoreCoding.h): models, the rANS stream and its bytes.
#include "RansEncoder.h"
#include "eigenpack/core/ScoreCoding.h"

#include <algorithm>
#include <cmath>

namespace eigenpack {

using namespace rans;

namespace {

CodedRows modelRows(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    uint64_t total = 0;
    for (uint32_t n : rowLength)
        total += n;
    if (total != values.size())
        throw Error(cat("row coding: ", values.size(), " values for rows of ", total, " in all"));
    CodedRows r;
    r.rowClass.resize(rowLength.size());
    int classCount = 1;
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        double sumSq = 0;
        for (uint32_t j = 0; j < rowLength[i]; ++j) {
            const int64_t v = values[at + j];
            if (v > kScoreMaxMagnitude || -v > kScoreMaxMagnitude)
                throw Error(cat("row coding: value ", v, " beyond 2^30"));
            sumSq += double(v) * double(v);
        }
        r.rowClass[i] = uint8_t(scoreClassOf(std::sqrt(sumSq / std::max<uint32_t>(1, rowLength[i]))));
        classCount = std::max(classCount, int(r.rowClass[i]) + 1);
        at += rowLength[i];
    }
    std::vector<std::vector<uint64_t>> counts(size_t(classCount),
                                              std::vector<uint64_t>(kScoreSymbolCount, 0));
    at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i)
        for (uint32_t j = 0; j < rowLength[i]; ++j)
            ++counts[r.rowClass[i]][size_t(scoreSymbol(values[at++]).symbol)];
    r.classFreq.resize(size_t(classCount));
    for (int k = 0; k < classCount; ++k)
        r.classFreq[size_t(k)] = scoreFrequencies(counts[size_t(k)]);
    return r;
}

} // namespace

CodedRows rowModels(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    return modelRows(values, rowLength);
}

CodedRows encodeRows(std::span<const int32_t> values, std::span<const uint32_t> rowLength) {
    CodedRows r = modelRows(values, rowLength);
    const std::vector<std::vector<uint32_t>> start = cumulativeStarts(r.classFreq);
    Encoder enc;
    size_t at = values.size();
    for (size_t i = rowLength.size(); i-- > 0;) {
        const int k = r.rowClass[i];
        for (uint32_t j = rowLength[i]; j-- > 0;)
            enc.putSymbol(scoreSymbol(values[--at]), start[size_t(k)], r.classFreq[size_t(k)]);
    }
    enc.flush();
    std::reverse(enc.out.begin(), enc.out.end());
    r.stream = std::move(enc.out);
    if (values.size() > kScoreMaxScoresPerByte * r.stream.size())
        throw Error(cat("row coding: ", values.size(),
                        " values compress below 1/512 bit each, past what a reader accepts"));
    return r;
}

std::vector<std::byte> serializeCodedRows(const CodedRows& r) {
    std::vector<std::byte> out(4 + modelsSize(r.classFreq) + r.rowClass.size() + r.stream.size());
    std::byte* p = out.data();
    storeLe32(p, uint32_t(r.classFreq.size()));
    p = storeModels(p + 4, r.classFreq);
    for (uint8_t k : r.rowClass)
        *p++ = std::byte(k);
    std::copy(r.stream.begin(), r.stream.end(), p);
    return out;
}

} // namespace eigenpack
