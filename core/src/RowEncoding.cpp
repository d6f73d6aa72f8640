// Coded integer rows, encoding side (ScoreCoding.h): models, the rANS stream and its bytes.
#include "RansEncoder.h"
#include "eigenpack/core/BasisTransform.h"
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

namespace {

// Calls visit(row, model index, level) for every level of transform rows in coding order.
template <class Visit>
void forEachTransformLevel(const std::vector<uint8_t>& rowClass, std::span<const int32_t> levels,
                           std::span<const uint32_t> rowLength, std::span<const uint32_t> planeLength,
                           Visit visit) {
    size_t at = 0;
    for (size_t r = 0; r < rowLength.size(); ++r) {
        const size_t base = size_t(rowClass[r]) * kBasisTransformContexts;
        const uint32_t plane = planeLength[r];
        for (uint32_t p = 0; plane > 0 && p < rowLength[r] / plane; ++p) {
            int32_t prev = 0, before = 0;
            for (uint32_t s = 0; s < plane; ++s) {
                const int32_t q = levels[at++];
                visit(r, base + size_t(basisTransformContext(prev, before, s)), q);
                before = prev;
                prev = q;
            }
        }
    }
}

void checkTransformRows(std::span<const int32_t> levels, std::span<const uint32_t> rowLength,
                        std::span<const uint32_t> planeLength, int32_t widest) {
    uint64_t total = 0;
    for (size_t r = 0; r < rowLength.size(); ++r) {
        if (r >= planeLength.size() || planeLength[r] == 0 || rowLength[r] % planeLength[r] != 0)
            throw Error(cat("transform rows: row ", r, " is not whole planes"));
        total += rowLength[r];
    }
    if (total != levels.size())
        throw Error(cat("transform rows: ", levels.size(), " levels for rows of ", total, " in all"));
    for (int32_t q : levels)
        if (q > widest || q < -widest) throw Error(cat("transform rows: level ", q, " beyond ", widest));
}

} // namespace

CodedRows encodeTransformRows(std::span<const int32_t> levels, std::span<const uint32_t> rowLength,
                              std::span<const uint32_t> planeLength, bool modelsOnly, int32_t maxMagnitude) {
    checkTransformRows(levels, rowLength, planeLength, maxMagnitude);
    CodedRows r;
    r.rowClass.resize(rowLength.size());
    int classCount = 1;
    size_t at = 0;
    for (size_t i = 0; i < rowLength.size(); ++i) {
        r.rowClass[i] = uint8_t(transformRowClass(levels.subspan(at, rowLength[i])));
        classCount = std::max(classCount, int(r.rowClass[i]) + 1);
        at += rowLength[i];
    }
    const size_t modelCount = size_t(classCount) * kBasisTransformContexts;
    std::vector<std::vector<uint64_t>> counts(modelCount, std::vector<uint64_t>(kScoreSymbolCount, 0));
    forEachTransformLevel(r.rowClass, levels, rowLength, planeLength, [&](size_t, size_t model, int32_t q) {
        ++counts[model][size_t(scoreSymbol(q).symbol)];
    });
    r.classFreq.resize(modelCount);
    for (size_t k = 0; k < modelCount; ++k)
        r.classFreq[k] = scoreFrequencies(counts[k]);
    if (modelsOnly) return r;
    // Encoding runs backwards: the symbols with their models, then put in reverse.
    std::vector<std::pair<uint32_t, int32_t>> symbols; // (model, level)
    symbols.reserve(levels.size());
    forEachTransformLevel(r.rowClass, levels, rowLength, planeLength,
                          [&](size_t, size_t model, int32_t q) { symbols.emplace_back(uint32_t(model), q); });
    const std::vector<std::vector<uint32_t>> start = cumulativeStarts(r.classFreq);
    Encoder enc;
    for (size_t i = symbols.size(); i-- > 0;)
        enc.putSymbol(scoreSymbol(symbols[i].second), start[symbols[i].first], r.classFreq[symbols[i].first]);
    enc.flush();
    std::reverse(enc.out.begin(), enc.out.end());
    r.stream = std::move(enc.out);
    if (levels.size() > kScoreMaxScoresPerByte * r.stream.size())
        throw Error(cat("transform rows: ", levels.size(),
                        " values compress below 1/512 bit each, past what a reader accepts"));
    return r;
}

std::vector<double> transformRowBits(const CodedRows& models, std::span<const int32_t> levels,
                                     std::span<const uint32_t> rowLength,
                                     std::span<const uint32_t> planeLength) {
    // The models were built by encodeTransformRows, which checked the values' range.
    checkTransformRows(levels, rowLength, planeLength, basisTransformCodedMax(true));
    std::vector<std::vector<double>> table(models.classFreq.size());
    std::vector<double> bits(rowLength.size(), 0.0);
    forEachTransformLevel(models.rowClass, levels, rowLength, planeLength,
                          [&](size_t r, size_t model, int32_t q) {
                              std::vector<double>& t = table[model];
                              if (t.empty())
                                  for (int sym = 0; sym < kScoreSymbolCount; ++sym)
                                      t.push_back(scoreSymbolBits(models.classFreq[model], sym));
                              bits[r] += t[size_t(scoreSymbol(q).symbol)];
                          });
    return bits;
}

std::vector<std::byte> serializeTransformRows(const CodedRows& r) {
    return serializeCodedRows(r); // the same layout: u32 model count, models, row classes, stream
}

} // namespace eigenpack
