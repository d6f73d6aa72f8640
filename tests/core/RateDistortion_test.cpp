#include "eigenpack/core/Bake.h"
#include "eigenpack/core/Metrics.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/core/RateDistortion.h"
#include "eigenpack/core/ScoreCoding.h"
#include "eigenpack/core/SyntheticPack.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <gtest/gtest.h>
#include <iterator>
#include <limits>
#include <random>

using namespace eigenpack;

namespace {

// Best total gain over every allocation (k per block) of at most `budget` bytes.
double bruteForceBest(const std::vector<std::vector<RdStep>>& steps, double budget) {
    double best = 0;
    std::vector<int> k(steps.size(), 0);
    std::function<void(size_t, double, double)> walk = [&](size_t b, double bytes, double gain) {
        if (b == steps.size()) {
            if (bytes <= budget + 1e-9) best = std::max(best, gain);
            return;
        }
        double c = 0, g = 0;
        walk(b + 1, bytes, gain);
        for (const RdStep& s : steps[b]) {
            c += s.bytes;
            g += s.gain;
            walk(b + 1, bytes + c, gain + g);
        }
    };
    walk(0, 0, 0);
    return best;
}

double totals(const std::vector<std::vector<RdStep>>& steps, const std::vector<int>& k, double& bytes) {
    double gain = 0;
    bytes = 0;
    for (size_t b = 0; b < k.size(); ++b)
        for (int j = 0; j < k[b]; ++j) {
            bytes += steps[b][size_t(j)].bytes;
            gain += steps[b][size_t(j)].gain;
        }
    return gain;
}

std::vector<std::vector<RdStep>> randomSteps(std::mt19937& rng, int blocks, int components, bool equalCosts) {
    std::uniform_real_distribution<double> unit(0.05, 1.0);
    std::vector<std::vector<RdStep>> steps(static_cast<size_t>(blocks));
    for (auto& s : steps) {
        double lambda = 10 * unit(rng);
        for (int j = 0; j < components; ++j) {
            s.push_back({equalCosts ? 3.0 : 1.0 + 9.0 * unit(rng), lambda});
            lambda *= unit(rng); // decreasing eigenvalues
        }
    }
    return steps;
}

// Low-rank synthetic views: 30 views of 12 x 8, RGBA varying smoothly with the view.
ImageSet syntheticSet() {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = 10, .elevationCount = 3});
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> noise(-2e-3f, 2e-3f);
    for (const View& v : set.viewSet.views()) {
        const float az = v.azimuthDeg * 0.0174533f, el = v.elevationDeg * 0.0174533f;
        ImageRGBA img(12, 8);
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 12; ++x) {
                float* p = img.pixel(x, y);
                const float a = 0.5f + 0.4f * std::sin(0.4f * float(x) + az) * std::cos(0.3f * float(y) - el);
                p[0] = a * (0.5f + 0.4f * std::sin(0.5f * float(x * y) * 0.1f + 2 * az)) + noise(rng);
                p[1] = a * (0.4f + 0.3f * std::cos(0.2f * float(x + y) + az - el)) + noise(rng);
                p[2] = a * 0.3f + noise(rng);
                p[3] = a;
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

PackModel bakeFull(const ImageSet& set, StorageType storage) {
    BakeSettings s;
    s.cellSize = 4;
    s.storage = storage;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 64; // full rank (29 for 30 views)
    s.budget.maxK = 64;
    s.threads = 1;
    PackModel m = bakePack(set, s);
    m.storage = storage;
    return m;
}

double measuredRgbSquaredError(const ImageSet& set, const PackModel& pack) {
    double sum = 0;
    ImageRGBA img;
    for (int v = 0; v < set.size(); ++v) {
        reconstructView(pack, v, img);
        sum += mse(set.images[size_t(v)], img) * double(img.pixelCount()) * 3.0;
    }
    return sum;
}

} // namespace

TEST(RateDistortion, EqualCostsTakeTheLargestEigenvaluesAndAreOptimalForEveryBudget) {
    std::mt19937 rng(1);
    for (int trial = 0; trial < 20; ++trial) {
        const auto steps = randomSteps(rng, 3, 4, true);
        for (int n = 0; n <= 12; ++n) {
            const double budget = 3.0 * n;
            const std::vector<int> k = allocateForBytes(steps, budget);
            double bytes = 0;
            const double gain = totals(steps, k, bytes);
            ASSERT_LE(bytes, budget);
            ASSERT_NEAR(gain, bruteForceBest(steps, budget), 1e-9)
                << "trial " << trial << " budget " << budget;
        }
    }
}

TEST(RateDistortion, UnequalCostsEverySegmentPrefixIsOptimalForItsBytes) {
    std::mt19937 rng(2);
    for (int trial = 0; trial < 20; ++trial) {
        const auto steps = randomSteps(rng, 3, 4, false);
        const std::vector<RdSegment> segments = rdSegments(steps);
        std::vector<int> k(steps.size(), 0);
        for (const RdSegment& s : segments) {
            ASSERT_EQ(k[size_t(s.block)], s.kFrom) << "segments of a block come in k order";
            k[size_t(s.block)] = s.kTo;
            double bytes = 0;
            const double gain = totals(steps, k, bytes);
            ASSERT_NEAR(gain, bruteForceBest(steps, bytes), 1e-9) << "trial " << trial;
        }
        // Budgets in between: never over, never worse than the longest prefix that fits.
        for (double budget : {0.0, 2.5, 7.0, 13.0, 21.0, 40.0, 200.0}) {
            double bytes = 0;
            const double gain = totals(steps, allocateForBytes(steps, budget), bytes);
            EXPECT_LE(bytes, budget);
            EXPECT_LE(gain, bruteForceBest(steps, budget) + 1e-9);
            double prefixBytes = 0, prefixGain = 0;
            for (const RdSegment& s : segments) {
                if (prefixBytes + s.bytes > budget) break;
                prefixBytes += s.bytes;
                prefixGain += s.gain;
            }
            EXPECT_GE(gain, prefixGain - 1e-9) << "budget " << budget;
        }
    }
}

TEST(RateDistortion, GainTargetTakesTheFewestSegments) {
    std::mt19937 rng(3);
    const auto steps = randomSteps(rng, 4, 5, false);
    const auto segments = rdSegments(steps);
    double total = 0;
    for (const auto& s : segments)
        total += s.gain;
    for (double fraction : {0.1, 0.5, 0.9, 0.999}) {
        double bytes = 0;
        const std::vector<int> k = allocateForGain(steps, fraction * total);
        const double gain = totals(steps, k, bytes);
        EXPECT_GE(gain, fraction * total);
        // Optimal for its bytes, and the prefix one segment shorter does not reach the target, so
        // no allocation reaching it saves more than that last segment's bytes.
        EXPECT_NEAR(gain, bruteForceBest(steps, bytes), 1e-9);
        double prefixGain = 0, lastBytes = 0;
        for (const RdSegment& s : segments) {
            if (prefixGain >= fraction * total) break;
            prefixGain += s.gain;
            lastBytes = s.bytes;
        }
        EXPECT_LT(bruteForceBest(steps, bytes - lastBytes - 1e-6), fraction * total) << fraction;
    }
}

TEST(RateDistortion, FloatPredictionIsTheMeasuredErrorAndTheBudgetIsMet) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float32);
    const RdProblem p = rdProblem(full, {});
    const uint64_t fullBytes = serializePack(full).size();
    for (double fraction : {0.3, 0.5, 0.8}) {
        RdOptions o;
        o.target = RdTargetKind::Bytes;
        o.bytes = fraction * double(fullBytes);
        o.scoreStep = 0;
        const RdResult r = rateDistortionPack(full, o);
        EXPECT_LE(r.bytes, uint64_t(o.bytes));
        EXPECT_EQ(r.bytes, serializePack(r.pack).size());
        EXPECT_NEAR(r.predicted.bytes, double(r.bytes), 0.02 * double(r.bytes));
        // Full rank, float32: the predicted squared RGB error is the measured one.
        const double measured = measuredRgbSquaredError(set, r.pack);
        EXPECT_NEAR(r.predicted.rgbSquaredError, measured, 1e-3 * measured + 1e-9) << fraction;
        EXPECT_EQ(r.predicted.rgbSquaredError, rdPredict(p, r.k).rgbSquaredError);
    }
}

TEST(RateDistortion, QuantisedPackReachesTheTargetPsnrAndRoundTripsAsV2) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    for (double target : {30.0, 36.0, 42.0}) {
        RdOptions o;
        o.target = RdTargetKind::Psnr;
        o.psnrDb = target;
        o.scoreStep = -1;
        const RdResult r = rateDistortionPack(full, o);
        EXPECT_GT(r.scoreStep, 0);
        EXPECT_GE(r.predicted.psnr, target);
        const double measuredMse = measuredRgbSquaredError(set, r.pack) / (30.0 * 12 * 8 * 3);
        const double measuredPsnr = 10 * std::log10(1 / measuredMse);
        EXPECT_NEAR(measuredPsnr, r.predicted.psnr, 0.5) << target;
        // The v2 file gives back exactly the model.
        const std::vector<std::byte> bytes = serializePack(r.pack);
        EXPECT_EQ(loadLe32(bytes.data() + 4), kPackFormatVersion);
        const PackModel back = parsePack(bytes, "rd.epk");
        EXPECT_EQ(back.scores, r.pack.scores);
        EXPECT_EQ(back.scoreStep, r.scoreStep);
        EXPECT_EQ(serializePack(back), bytes);
    }
}

TEST(RateDistortion, TruncateCutsEachBlockAndRejectsBadK) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float32);
    std::vector<int> k(full.blocks.size());
    for (size_t b = 0; b < k.size(); ++b)
        k[b] = int(b % 3);
    const PackModel t = truncatePack(full, k);
    for (size_t b = 0; b < k.size(); ++b) {
        EXPECT_EQ(t.blocks[b].k, k[b]);
        if (k[b] == 0) {
            EXPECT_EQ(t.blocks[b].kind, BlockKind::Constant);
        }
        for (int v = 0; v < full.viewCount(); ++v)
            for (int j = 0; j < k[b]; ++j)
                ASSERT_EQ(t.scores[size_t(v) * t.scoresPerView + t.scoreOffset[b] + size_t(j)],
                          full.scores[size_t(v) * full.scoresPerView + full.scoreOffset[b] + size_t(j)]);
    }
    k[0] = full.blocks[0].k + 1;
    try {
        truncatePack(full, k);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("block 0: k = "), std::string::npos) << e.what();
    }
    RdOptions o;
    o.bytes = 100; // below the k = 0 pack
    try {
        rateDistortionPack(full, o);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("below the pack with no components"), std::string::npos)
            << e.what();
    }
}

TEST(RateDistortion, Int8RowScaleFollowsTheScoreStepAndTheEigenvalue) {
    const std::vector<float> row = {0.5f, -0.25f, 0.125f, 0.0f};
    EXPECT_EQ(basisRowScale(row, 100.0, 0.0f), 0.5f / 2047.0f);   // no step: max |row| / 2047
    EXPECT_EQ(basisRowScale(row, 1e12, 0.1f), 0.5f / 2047.0f);    // strong component: the level limit
    EXPECT_FLOAT_EQ(basisRowScale(row, 4.0, 0.1f), 0.05f);        // weak: step / sqrt(eigenvalue)
    EXPECT_EQ(basisRowScale(row, 0.0, 0.1f), 0.5f / 2047.0f);     // no energy: the level limit
    EXPECT_EQ(basisRowScale(row, 1e8, 0.1f, 127), 0.5f / 127.0f); // int8 rows
    EXPECT_FLOAT_EQ(basisRowScale(row, 4.0, 0.1f, 127), 0.05f);
}

// The row's peak is max |w| from 0 with NaNs ignored, as std::max(peak, |w|) takes it, for rows
// of every length (the vector loop and its tail) and with zeros of both signs, subnormals,
// infinities and NaNs anywhere.
TEST(RateDistortion, RowScalePeakIsTheLargestMagnitudeIgnoringNaN) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    const float special[] = {0.0f,
                             -0.0f,
                             1e-40f,
                             -1e-40f,
                             std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(),
                             std::numeric_limits<float>::quiet_NaN(),
                             -std::numeric_limits<float>::quiet_NaN()};
    int checked = 0;
    for (size_t n = 0; n < 70; ++n)
        for (int trial = 0; trial < 20; ++trial) {
            std::vector<float> row(n);
            for (float& w : row)
                w = rng() % 5 == 0 ? special[rng() % std::size(special)] : u(rng) * float(trial);
            float peak = 0;
            for (float w : row)
                peak = std::max(peak, std::fabs(w));
            const float scale = basisRowScale(row, 0.0, 0.0f, 1);
            EXPECT_EQ(std::memcmp(&scale, &peak, sizeof peak), 0)
                << n << " " << trial << ": " << scale << " " << peak;
            ++checked;
        }
    EXPECT_EQ(checked, 1400);
}

TEST(RateDistortion, Int8BasisIsCodedWhenSmallerAndRoundTripsBitExactly) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    RdOptions o;
    o.target = RdTargetKind::Psnr;
    o.psnrDb = 40;
    o.scoreStep = 0.02f;
    o.transformBasis = false; // the pixel-level rows (transform-coded rows: BasisTransform_test)
    const RdResult r = rateDistortionPack(full, o);
    ASSERT_TRUE(r.quantizedBasis);
    const std::vector<std::byte> bytes = serializePack(r.pack);
    const PackLayout layout = readPackLayout(bytes, "rd.epk");
    // Coded int8 rows (4) when every level fits 127, else the wide coded rows (5); either way
    // smaller than plain int8 rows would be.
    int32_t top = 0;
    uint64_t plainInt8 = 0;
    for (const BlockModel& b : r.pack.blocks) {
        plainInt8 += uint64_t(b.k) * (4 + uint64_t(b.valueCount()));
        for (int j = 0; j < b.k; ++j)
            for (size_t i = 0; i < size_t(b.valueCount()); ++i)
                top = std::max(top, std::abs(basisLevel(b.basis[size_t(j) * size_t(b.valueCount()) + i],
                                                        b.basisScale[size_t(j)])));
    }
    EXPECT_EQ(layout.header.basisStorage,
              top > kBasisInt8MaxMagnitude ? kBasisStorageWideCoded : kBasisStorageInt8Coded);
    EXPECT_LT(layout.find(kSectionBasis)->size, plainInt8);
    EXPECT_NEAR(r.predicted.bytes, double(r.bytes), 0.05 * double(r.bytes));
    // Weak components' rows are coarser than the level limit, so the reader must take the scales
    // from the file, not recompute them.
    int coarser = 0;
    for (const BlockModel& b : r.pack.blocks)
        for (int j = 0; j < b.k; ++j) {
            const size_t n = size_t(b.valueCount());
            float peak = 0;
            for (size_t i = 0; i < n; ++i)
                peak = std::max(peak, std::fabs(b.basis[size_t(j) * n + i]));
            coarser += b.basisScale[size_t(j)] > peak / float(kBasisWideMaxMagnitude) * 1.01f;
        }
    EXPECT_GT(coarser, 0);
    const PackModel back = parsePack(bytes, "rd.epk");
    ASSERT_EQ(back.blocks.size(), r.pack.blocks.size());
    for (size_t b = 0; b < back.blocks.size(); ++b) {
        EXPECT_EQ(back.blocks[b].basis, r.pack.blocks[b].basis) << b;
        EXPECT_EQ(back.blocks[b].basisScale, r.pack.blocks[b].basisScale) << b;
    }
    EXPECT_EQ(serializePack(back), bytes);
    EXPECT_EQ(packFileSize(r.pack), bytes.size());
    // A v1 header cannot announce v2 sections, and the reader names the section of damaged bytes.
    std::vector<std::byte> v1 = bytes;
    PackHeader h = decodePackHeader(v1.data());
    h.version = 1;
    encodePackHeader(v1.data(), h);
    auto errorOf = [](const std::vector<std::byte>& b) {
        try {
            parsePack(b, "rd.epk");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(errorOf(v1).find("rd.epk: header: score storage 2 is not supported in version 1"),
              std::string::npos)
        << errorOf(v1);
    std::vector<std::byte> v2 = bytes;
    h = decodePackHeader(v2.data());
    h.version = 2;
    encodePackHeader(v2.data(), h);
    EXPECT_NE(errorOf(v2).find("rd.epk: header: basis storage 4 is not supported in version 2"),
              std::string::npos)
        << errorOf(v2);
    const PackSectionEntry base = *layout.find(kSectionBasis);
    for (uint64_t i = base.offset; i < base.offset + base.size; i += 7) {
        std::vector<std::byte> bad = bytes;
        bad[size_t(i)] ^= std::byte{0x21};
        EXPECT_NE(errorOf(bad).find("rd.epk: section BASE"), std::string::npos) << i << ": " << errorOf(bad);
    }
}

// The planner's one-pass step costs are the coder's models priced per slot: what scoreModels +
// scoreSlotBits give (with contexts, or without when that is smaller), the energies and the
// rounding errors of quantizeScore.
TEST(RateDistortion, StepCostsAreTheCodersModelsPricedPerSlot) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    const uint32_t views = uint32_t(full.viewCount()), perView = full.scoresPerView;
    for (float step : {0.002f, 0.01f, 0.05f}) {
        RdCostSettings cs;
        cs.scoreStep = step;
        const RdProblem p = rdProblem(full, cs);
        auto bytesOf = [&](const CodedScores& m, const std::vector<double>& bits) {
            double bytes = 0;
            for (double b : bits)
                bytes += b / 8;
            for (const auto& f : m.classFreq)
                bytes += 2 + 2.0 * double(f.size());
            return bytes;
        };
        const CodedScores ctx = scoreModels(full.scores, views, perView, step, scoreBlockStarts(full));
        const CodedScores plain = scoreModels(full.scores, views, perView, step);
        std::vector<double> bits = scoreSlotBits(ctx, full.scores);
        const std::vector<double> plainBits = scoreSlotBits(plain, full.scores);
        if (bytesOf(plain, plainBits) < bytesOf(ctx, bits)) bits = plainBits;
        int checked = 0;
        for (size_t b = 0; b < full.blocks.size(); ++b) {
            const BlockModel& m = full.blocks[b];
            if (m.kind != BlockKind::Pca) continue;
            for (int j = 0; j < m.k; ++j) {
                const uint32_t slot = full.scoreOffset[b] + uint32_t(j);
                const double expected = 2.0 * m.valueCount() + kPackEigenValueSize + 1.0 + bits[slot] / 8.0;
                EXPECT_NEAR(p.steps[b][size_t(j)].bytes, expected, 1e-9 * expected) << step << " " << b;
                double energy = 0, qError = 0;
                for (uint32_t v = 0; v < views; ++v) {
                    const double s = full.scores[size_t(v) * perView + slot];
                    const double e = s - double(quantizeScore(s, step)) * step;
                    energy += s * s;
                    qError += e * e;
                }
                double rgb = 0; // the row's share on RGB (joint RGBA rows: every 4th value is alpha)
                for (int i = 0; i < m.valueCount(); ++i)
                    if (i % 4 != 3)
                        rgb += double(m.basis[size_t(j) * size_t(m.valueCount()) + size_t(i)]) *
                               m.basis[size_t(j) * size_t(m.valueCount()) + size_t(i)];
                EXPECT_NEAR(p.rgbGain[b][size_t(j)], rgb * (energy - qError), 1e-9 * energy + 1e-12);
                ++checked;
            }
        }
        EXPECT_GT(checked, 20);
    }
}

// A slot's count of one (context, symbol) that does not fit the cost pass's 22-bit record field
// (more than 4 M views) is carried whole: the slot's bits are still the coder's.
TEST(RateDistortion, StepCostsCountMoreThanFourMillionViewsOfOneSymbol) {
    constexpr int kViews = (1 << 22) + 200000;
    PackModel full = syntheticPackModel(4, 4, 4, 1, ChannelMode::JointRgba, kViews);
    ASSERT_EQ(full.scoresPerView, 1u);
    for (int v = 0; v < kViews; ++v) // level 0 in 99 views of 100, +-1 in the others
        full.scores[size_t(v)] = v % 100 == 0 ? (v % 200 == 0 ? 1.0f : -1.0f) : 0.1f;
    RdCostSettings cs;
    cs.scoreStep = 1.0f;
    const RdProblem p = rdProblem(full, cs);
    const CodedScores ctx = scoreModels(full.scores, kViews, 1, cs.scoreStep, scoreBlockStarts(full));
    const double bits = scoreSlotBits(ctx, full.scores)[0];
    EXPECT_GT(bits, 0.0);
    const double expected = 2.0 * full.blocks[0].valueCount() + kPackEigenValueSize + 1.0 + bits / 8.0;
    EXPECT_NEAR(p.steps[0][0].bytes, expected, 1e-9 * expected);
}

// The ladder has steps finer than a half octave (kRdStepsPerOctave a octave): the search's
// prediction is never worse than the best half-octave step's (the first ladder's) where those
// predictions are unimodal in the step, and some budget is better served by a finer step.
TEST(RateDistortion, FinerStepsNeverPredictWorseThanHalfOctaveOnes) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    const double fullBytes = double(serializePack(full).size());
    const std::vector<float> ladder = rdStepCandidates();
    ASSERT_EQ(ladder.size(), size_t(12 * kRdStepsPerOctave + 1));
    const RdPlanner every(full); // each candidate's problem, costed on demand
    int finer = 0;
    for (double fraction : {0.15, 0.3, 0.5, 0.8}) {
        RdOptions o;
        o.bytes = fraction * fullBytes;
        const RdPlan plan = RdPlanner(full).plan(o);
        EXPECT_LE(plan.predicted.bytes, o.bytes) << fraction;
        std::vector<double> half; // the best prediction of each half-octave step
        constexpr size_t kHalf = size_t(kRdStepsPerOctave / 2); // ladder indices per half octave
        static_assert(kRdStepsPerOctave % 2 == 0 && kRdStepsPerOctave > 2);
        for (size_t si = 0; si < ladder.size(); si += kHalf) {
            double best = -1e300;
            for (size_t i = 0; i < every.candidateCount(); ++i) {
                if (every.candidate(i).scoreStep != ladder[si]) continue;
                const RdProblem& p = every.problem(i);
                if (p.baseBytes > o.bytes) continue;
                best = std::max(best, rdPredict(p, allocateForBytes(p.steps, o.bytes - p.baseBytes)).psnr);
            }
            half.push_back(best);
        }
        const size_t peak = size_t(std::max_element(half.begin(), half.end()) - half.begin());
        bool unimodal = true;
        for (size_t i = 0; i + 1 < half.size(); ++i)
            if (i + 1 <= peak ? half[i] > half[i + 1] : half[i] < half[i + 1]) unimodal = false;
        if (!unimodal) continue;
        EXPECT_GE(plan.predicted.psnr, half[peak] - 1e-9) << fraction;
        const size_t at = size_t(std::find(ladder.begin(), ladder.end(), plan.scoreStep) - ladder.begin());
        ASSERT_LT(at, ladder.size()) << fraction;
        if (at % kHalf != 0) {
            ++finer;
            EXPECT_GT(plan.predicted.psnr, half[peak]) << fraction;
        }
    }
    EXPECT_GT(finer, 0);
}

// A planner keeps what it costed: the same target gives the same pack whatever was asked
// before, and a second target costs no step already costed for the first.
TEST(RateDistortion, PlannerReusesItsCostsAndAnswersLikeAFreshOne) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    const double fullBytes = double(serializePack(full).size());
    RdOptions a, b;
    a.bytes = 0.3 * fullBytes;
    b.bytes = 0.5 * fullBytes;
    const RdPlanner warm(full);
    const RdResult first = warm.pack(a);
    EXPECT_GT(first.timings.stepsCosted, 0);
    EXPECT_LE(first.timings.stepsCosted, 15); // coarse to fine over the 97 default steps
    EXPECT_EQ(warm.stepsCosted(), first.timings.stepsCosted);
    const RdResult second = warm.pack(b);
    const RdResult fresh = RdPlanner(full).pack(b);
    EXPECT_EQ(second.file, fresh.file);
    EXPECT_EQ(second.file, serializePack(second.pack));
    EXPECT_EQ(second.bytes, second.file.size());
    EXPECT_LE(second.bytes, uint64_t(b.bytes));
    EXPECT_LE(second.timings.stepsCosted, fresh.timings.stepsCosted);
    EXPECT_GE(second.timings.codingAttempts, 1);
}

// The coarse-to-fine search finds what trying every step finds when the predictions are
// unimodal in the step, and never a worse prediction than the coarse steps alone.
TEST(RateDistortion, CoarseToFineSearchMatchesTheExhaustiveOne) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    const double fullBytes = double(serializePack(full).size());
    const std::vector<float> steps = rdStepCandidates();
    for (double fraction : {0.2, 0.4, 0.7}) {
        RdOptions o;
        o.bytes = fraction * fullBytes;
        const RdResult searched = RdPlanner(full).pack(o);
        // Every step on its own (at most kRdExhaustiveSteps: tried exhaustively).
        double best = -1e300;
        std::vector<double> curve;
        for (float step : steps) {
            double psnr = -1e300;
            try {
                const RdPlanner one(full, {step});
                const RdProblem& p0 = one.problem(0);
                if (p0.baseBytes <= o.bytes) psnr = one.pack(o).predicted.psnr;
            } catch (const Error&) {
            }
            curve.push_back(psnr);
            best = std::max(best, psnr);
        }
        for (size_t i = 0; i < curve.size(); i += 2 * kRdStepsPerOctave)
            EXPECT_GE(searched.predicted.psnr, curve[i] - 1e-9) << fraction << " step " << i;
        bool unimodal = true;
        const size_t peak = size_t(std::max_element(curve.begin(), curve.end()) - curve.begin());
        for (size_t i = 0; i + 1 < curve.size(); ++i)
            if (i + 1 <= peak ? curve[i] > curve[i + 1] : curve[i] < curve[i + 1]) unimodal = false;
        if (unimodal) {
            EXPECT_NEAR(searched.predicted.psnr, best, 1e-9) << fraction;
        }
    }
}

namespace {

// 200 views (40 az x 5 el) of 40 x 40 moving coloured blobs: enough scores (200 x 64 cells x
// up to 48) that the coder's models are paid back as in a real set.
ImageSet blobSet() {
    ImageSet set;
    set.viewSet = ViewSet(ViewSetSettings{.azimuthCount = 40, .elevationCount = 5});
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    struct Blob {
        float cx, cy, r, phase, colour[3];
    };
    std::vector<Blob> blobs(8);
    for (Blob& b : blobs)
        b = {u(rng), u(rng), 0.08f + 0.15f * u(rng), 6.28f * u(rng), {u(rng), u(rng), u(rng)}};
    constexpr int kSize = 40;
    for (const View& v : set.viewSet.views()) {
        const float az = v.azimuthDeg * 0.0174533f, el = v.elevationDeg * 0.0174533f;
        ImageRGBA img(kSize, kSize);
        for (int y = 0; y < kSize; ++y)
            for (int x = 0; x < kSize; ++x) {
                const float px = float(x) / kSize, py = float(y) / kSize;
                float a = 0, c[3] = {0, 0, 0};
                for (const Blob& b : blobs) {
                    const float bx = b.cx + 0.15f * std::sin(az + b.phase),
                                by = b.cy + 0.15f * std::sin(el + b.phase);
                    const float w = std::exp(-((px - bx) * (px - bx) + (py - by) * (py - by)) / (b.r * b.r));
                    a += w;
                    for (int i = 0; i < 3; ++i)
                        c[i] += w * b.colour[i] * (0.6f + 0.4f * std::sin(3 * az + float(i) + b.phase));
                }
                const float alpha = std::min(1.0f, a), scale = a > 0 ? alpha / a : 0;
                float* p = img.pixel(x, y);
                for (int i = 0; i < 3; ++i)
                    p[i] = c[i] * scale;
                p[3] = alpha;
            }
        set.images.push_back(std::move(img));
    }
    return set;
}

} // namespace

// What the studio shows before coding (the plan's bytes) is honest: within 3 % of the coded
// pack of the same allocation, for bytes and PSNR targets across the range; the same target
// gives the same plan (before and after any coding), and coding the plan is pack().
TEST(RateDistortion, PlanEstimateIsWithinThreePercentOfThePack) {
    const ImageSet set = blobSet();
    BakeSettings s;
    s.cellSize = 5;
    s.dropAlpha = true;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = 48;
    s.budget.maxK = 48;
    const PackModel full = bakePack(set, s);
    const double fullBytes = double(serializePack(full).size());
    const RdPlanner planner(full);
    double worst = 0;
    for (double fraction : {0.05, 0.1, 0.2, 0.4, 0.7}) {
        RdOptions o;
        o.bytes = fraction * fullBytes;
        const RdPlan plan = planner.plan(o);
        const double coded = double(serializePack(planner.planModel(plan)).size());
        const double error = std::abs(plan.predicted.bytes - coded) / coded;
        worst = std::max(worst, error);
        EXPECT_LE(error, 0.03) << "bytes target " << fraction << ": estimate " << plan.predicted.bytes
                               << ", coded " << coded;
        const RdResult exact = planner.code(plan, o);
        EXPECT_LE(double(exact.bytes), o.bytes);
        EXPECT_EQ(exact.file, serializePack(exact.pack));
        const RdPlan again = planner.plan(o);
        EXPECT_EQ(again.candidate, plan.candidate);
        EXPECT_EQ(again.k, plan.k);
        EXPECT_EQ(again.predicted.bytes, plan.predicted.bytes);
        EXPECT_EQ(RdPlanner(full).pack(o).file, exact.file) << "code(plan(o)) is pack(o)";
    }
    for (double psnr : {30.0, 38.0, 46.0}) {
        RdOptions o;
        o.target = RdTargetKind::Psnr;
        o.psnrDb = psnr;
        const RdPlan plan = planner.plan(o);
        const double coded = double(serializePack(planner.planModel(plan)).size());
        const double error = std::abs(plan.predicted.bytes - coded) / coded;
        worst = std::max(worst, error);
        EXPECT_LE(error, 0.03) << "PSNR target " << psnr;
    }
    std::printf("worst estimate error %.3f %%\n", 100.0 * worst);
}

// The one-pass truncation with quantised scores is the two steps, bit for bit (zero levels +0).
TEST(RateDistortion, TruncateWithAStepIsTruncateThenQuantise) {
    const ImageSet set = syntheticSet();
    const PackModel full = bakeFull(set, StorageType::Float16);
    std::vector<int> k;
    for (size_t b = 0; b < full.blocks.size(); ++b)
        k.push_back(full.blocks[b].k * int(b % 3) / 2);
    for (float step : {0.0005f, 0.01f, 0.3f}) {
        PackModel twoSteps = truncatePack(full, k);
        quantizeScores(twoSteps, step);
        const PackModel onePass = truncatePack(full, k, step);
        ASSERT_EQ(onePass.scores.size(), twoSteps.scores.size());
        EXPECT_EQ(
            std::memcmp(onePass.scores.data(), twoSteps.scores.data(), onePass.scores.size() * sizeof(float)),
            0)
            << step;
        EXPECT_EQ(onePass.scoreStep, twoSteps.scoreStep);
        EXPECT_EQ(serializePack(onePass), serializePack(twoSteps)) << step;
    }
    EXPECT_THROW(truncatePack(full, k, -1.0f), Error);
}

namespace {

PackModel bakeCapped(const ImageSet& set, int kMax, BakeSettings* settings = nullptr) {
    BakeSettings s;
    s.cellSize = 4;
    s.storage = StorageType::Float32;
    s.budget.mode = BudgetMode::FixedK;
    s.budget.fixedK = kMax;
    s.budget.maxK = kMax;
    s.threads = 1;
    if (settings) *settings = s;
    return bakePack(set, s);
}

} // namespace

TEST(RateDistortionGrowth, RegrownBlocksAreTheBakeWithThatK) {
    const ImageSet set = syntheticSet();
    BakeSettings s;
    PackModel grown = bakeCapped(set, 3, &s);
    const PackModel wide = bakeCapped(set, 12), narrow = bakeCapped(set, 3);
    const std::vector<int> blocks{0, 3, 5};
    regrowBlocks(set, s, grown, blocks, {12, 12, 12});
    for (size_t b = 0; b < grown.blocks.size(); ++b) {
        const BlockModel& g = grown.blocks[b];
        const bool regrown = std::find(blocks.begin(), blocks.end(), int(b)) != blocks.end();
        const BlockModel& ref = regrown ? wide.blocks[b] : narrow.blocks[b];
        ASSERT_EQ(g.k, ref.k) << b;
        EXPECT_EQ(g.eigenvalues, ref.eigenvalues) << b;
        EXPECT_EQ(g.basis, ref.basis) << b;
        EXPECT_EQ(g.discardedEnergy, ref.discardedEnergy) << b;
        for (int v = 0; v < set.size(); ++v)
            for (int j = 0; j < g.k; ++j)
                ASSERT_EQ(grown.scores[size_t(v) * grown.scoresPerView + grown.scoreOffset[b] + size_t(j)],
                          (regrown ? wide : narrow)
                              .scores[size_t(v) * (regrown ? wide : narrow).scoresPerView +
                                      (regrown ? wide : narrow).scoreOffset[b] + size_t(j)])
                    << b << " " << v << " " << j;
    }
    EXPECT_THROW(regrowBlocks(set, s, grown, {int(grown.blocks.size())}, {4}), Error);
    EXPECT_THROW(regrowBlocks(set, s, grown, {0}, {0}), Error);
    EXPECT_THROW(regrowBlocks(set, s, grown, {0, 1}, {4}), Error);
}

TEST(RateDistortionGrowth, ABudgetAboveTheCapGetsTheNextEigenpairsAndLessError) {
    const ImageSet set = syntheticSet();
    BakeSettings s;
    const PackModel capped = bakeCapped(set, 3, &s);
    const PackModel uncapped = bakeCapped(set, 64); // full rank (29 for 30 views)
    const RdPlanner cappedPlanner(capped, {0.0f});
    const RdPlanner fullPlanner(uncapped, {0.0f});
    RdOptions o;
    o.bytes = 0.7 * double(serializePack(uncapped).size());
    const RdPlan cappedPlan = cappedPlanner.plan(o);
    ASSERT_FALSE(rdCappedBlocks(cappedPlanner, cappedPlan, 1000).empty());
    EXPECT_TRUE(rdCappedBlocks(fullPlanner, fullPlanner.plan(o), 1000).empty()); // the rank is reached

    PackModel grown = capped;
    const RdGrownPlan g = rdPlanGrowing(set, s, grown, {0.0f}, 0, true, false, o);
    EXPECT_GE(g.stats.rounds, 1);
    EXPECT_GT(g.stats.componentsAdded, 0);
    EXPECT_EQ(g.stats.cappedLeft, 0);
    EXPECT_TRUE(rdCappedBlocks(*g.planner, g.plan, 1000).empty());
    EXPECT_LT(g.plan.predicted.rgbSquaredError, 0.5 * cappedPlan.predicted.rgbSquaredError);
    // As good as the plan over a bake of every component (growth only where the plan asks).
    const RdPlan fullPlan = fullPlanner.plan(o);
    EXPECT_LE(g.plan.predicted.rgbSquaredError, fullPlan.predicted.rgbSquaredError * 1.01 + 1e-12);

    // The added components are the next eigenpairs: each block's spectrum is a prefix of the
    // full-rank bake's, and what it drops is the rest of it.
    for (size_t b = 0; b < grown.blocks.size(); ++b) {
        const BlockModel& m = grown.blocks[b];
        const BlockModel& ref = uncapped.blocks[b];
        ASSERT_LE(m.k, ref.k) << b;
        double rest = 0;
        for (int j = 0; j < ref.k; ++j) {
            if (j < m.k)
                EXPECT_NEAR(m.eigenvalues[size_t(j)], ref.eigenvalues[size_t(j)], 1e-9 * ref.totalEnergy)
                    << b;
            else
                rest += ref.eigenvalues[size_t(j)];
        }
        EXPECT_NEAR(m.discardedEnergy, rest + ref.discardedEnergy, 1e-9 * ref.totalEnergy + 1e-12) << b;
    }
    // Float scores: the coded pack's measured error is the discarded eigenvalues the plan predicts
    // (up to the planner's estimate of the discarded tail's RGB share, 3/4 of a joint block's).
    const RdResult r = g.planner->code(g.plan, o);
    EXPECT_LE(r.bytes, uint64_t(o.bytes));
    const double measured = measuredRgbSquaredError(set, r.pack);
    EXPECT_NEAR(r.predicted.rgbSquaredError, measured, 0.15 * measured);
    EXPECT_LT(measured, measuredRgbSquaredError(set, cappedPlanner.code(cappedPlan, o).pack));
}

TEST(RateDistortionGrowth, APlanBelowTheCapIsTheSameBytesAndGrowsNothing) {
    const ImageSet set = syntheticSet();
    BakeSettings s;
    const PackModel capped = bakeCapped(set, 12, &s);
    for (float step : {0.0f, 0.004f}) {
        const RdPlanner planner(capped, {step});
        RdOptions o;
        o.bytes = 0.25 * double(serializePack(capped).size());
        const RdPlan plan = planner.plan(o);
        ASSERT_TRUE(rdCappedBlocks(planner, plan, 1000).empty()) << step;
        PackModel grown = capped;
        const RdGrownPlan g = rdPlanGrowing(set, s, grown, {step}, 0, true, false, o);
        EXPECT_EQ(g.stats.rounds, 0);
        EXPECT_EQ(g.planner->code(g.plan, o).file, planner.code(plan, o).file) << step;
        // Growth off: never re-bakes, even where capped.
        RdGrowth off;
        off.enabled = false;
        PackModel small = bakeCapped(set, 2);
        o.bytes = 0.9 * double(serializePack(capped).size());
        EXPECT_EQ(rdPlanGrowing(set, s, small, {step}, 0, true, false, o, off).stats.rounds, 0);
        EXPECT_EQ(small.blocks[0].k, 2);
    }
}
