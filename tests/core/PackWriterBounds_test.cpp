// The writer never writes what the reader refuses (docs/reliability.md): packs past the reader's
// decoded-size bound or holding numbers the reader refuses are an Error of the writer, before
// anything is written; and every pack the writer accepts reads back (a property test over random
// models, hostile values among them). PackWriter's checkPackReadable; the bounds in PackReader.h.
#include "PackTestModels.h"
#include "TestSupport.h"
#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/PackReader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <gtest/gtest.h>
#include <limits>
#include <random>
#include <string>

using namespace eigenpack;
using eigenpack::test::makeTestModel;

namespace {

const PackWriteOptions kUnchecked{.checkReadable = false};

std::string writeError(const PackModel& m, const PackWriteOptions& options = {}) {
    try {
        serializePack(m, options);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

std::string readError(const std::vector<std::byte>& bytes) {
    try {
        parsePack(bytes, "test.epk");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

// Whether a parsed model holds a number the format forbids (docs/pack-format.md: every decoded
// number finite).
bool holdsNonFinite(const PackModel& m) {
    auto bad = [](const std::vector<float>& v) {
        return std::any_of(v.begin(), v.end(), [](float x) { return !std::isfinite(x); });
    };
    if (bad(m.scores)) return true;
    for (const BlockModel& b : m.blocks)
        if (bad(b.mean) || bad(b.basis)) return true;
    return false;
}

// Whether a model to be written holds a non-finite number anywhere (values, steps, scales, energies).
bool modelHoldsNonFinite(const PackModel& m) {
    if (holdsNonFinite(m) || !std::isfinite(m.meanStep) || !std::isfinite(m.scoreStep)) return true;
    for (const auto& v : m.viewAzEl)
        if (!std::isfinite(v[0]) || !std::isfinite(v[1])) return true;
    for (const BlockModel& b : m.blocks) {
        if (!std::isfinite(b.totalEnergy) || !std::isfinite(b.discardedEnergy)) return true;
        for (float x : b.basisScale)
            if (!std::isfinite(x)) return true;
        for (double x : b.eigenvalues)
            if (!std::isfinite(x)) return true;
    }
    return false;
}

// The reader refuses the bytes, or decodes them to a number the format forbids (a reader gap:
// QSCR's level x step and int8 rows' level x scale are not checked for overflow yet).
bool readerRefusesOrDecodesNonFinite(const std::vector<std::byte>& bytes) {
    try {
        return holdsNonFinite(parsePack(bytes, "test.epk"));
    } catch (const Error&) {
        return true;
    }
}

// A grid model: every cell one block of `kind` (joint RGBA), k components for Pca blocks, means
// `meanValue`, unit-ish bases, scores 0.5, one view per entry of `views`.
PackModel gridModel(int width, int height, int cellSize, BlockKind kind, int k, float meanValue, int views,
                    StorageType storage = StorageType::Float32) {
    PackModel m;
    m.imageWidth = width;
    m.imageHeight = height;
    m.cellSize = cellSize;
    m.storage = storage;
    for (int v = 0; v < views; ++v)
        m.viewAzEl.push_back({float(v), 0.0f});
    uint32_t cursor = 0;
    for (int cell = 0; cell < m.gridColumns() * m.gridRows(); ++cell) {
        BlockModel b;
        b.cell = cell;
        b.x = (cell % m.gridColumns()) * cellSize;
        b.y = (cell / m.gridColumns()) * cellSize;
        b.width = std::min(cellSize, width - b.x);
        b.height = std::min(cellSize, height - b.y);
        b.kind = kind;
        b.k = kind == BlockKind::Pca ? k : 0;
        const int n = b.valueCount();
        if (kind != BlockKind::Empty) b.mean.assign(size_t(n), meanValue);
        b.basis.assign(size_t(b.k) * size_t(n), 1.0f / std::sqrt(float(n)));
        b.eigenvalues.assign(size_t(b.k), 1.0);
        b.totalEnergy = kind == BlockKind::Empty ? 0.0 : 2.0;
        b.discardedEnergy = kind == BlockKind::Pca ? 1.0 : b.totalEnergy;
        m.scoreOffset.push_back(cursor);
        cursor += uint32_t(b.k);
        m.blocks.push_back(std::move(b));
    }
    m.scoresPerView = cursor;
    m.scores.assign(size_t(views) * cursor, 0.5f);
    return m;
}

} // namespace

// Coded means (QMEA) compress a nearly constant image to a few bytes: one 128 x 128 RGBA Constant
// block (level 1 with a 2 every 200 values) takes under 1 KB and decodes to 65536 values, past the
// reader's 64 per byte, while its 16384 pixels are within 256 per byte. The unchecked writer shows
// the pack is one the reader refuses; the writer refuses it first, naming the bound.
TEST(PackWriterBounds, CodedMeansPastTheDecodedSizeBoundAreTheWritersError) {
    PackModel m = gridModel(128, 128, 128, BlockKind::Constant, 0, 1.0f / 255.0f, 1);
    m.meanStep = 1.0f / 255.0f;
    for (size_t i = 0; i < m.blocks[0].mean.size(); i += 200)
        m.blocks[0].mean[i] = 2.0f / 255.0f;
    const std::vector<std::byte> unchecked = serializePack(m, kUnchecked);
    const uint64_t values = 128ull * 128 * 4;
    ASSERT_GT(values, kPackMaxDecodedValuesPerByte * unchecked.size()) << "the case must exceed the bound";
    ASSERT_TRUE(packPixelsWithinBound(128ull * 128, unchecked.size())) << "only the values bound is hit";
    EXPECT_NE(readError(unchecked).find("decoded-size bound"), std::string::npos) << readError(unchecked);
    const std::string e = writeError(m);
    EXPECT_NE(
        e.find("pack writer: the scores, means and basis values number 65536, more than 64 per byte of the " +
               std::to_string(unchecked.size()) + "-byte pack allow"),
        std::string::npos)
        << e;
    EXPECT_NE(e.find("decoded-size bound"), std::string::npos) << e;
    // writePack leaves no file behind.
    const auto dir = test::tempDir();
    EXPECT_THROW(writePack(dir / "p.epk", m), Error);
    EXPECT_FALSE(std::filesystem::exists(dir / "p.epk"));
    // Means varied enough to cost their bytes: within the bound, written and read.
    for (size_t i = 0; i < m.blocks[0].mean.size(); ++i)
        m.blocks[0].mean[i] = float((i * 7919) % 256) / 255.0f;
    const std::vector<std::byte> varied = serializePack(m);
    EXPECT_EQ(readError(varied), "");
}

// An image of Empty blocks in large cells holds nothing and costs almost nothing: past the
// reader's pixels bound (256 per byte).
TEST(PackWriterBounds, ImagesPastThePixelsBoundAreTheWritersError) {
    const PackModel m = gridModel(4096, 4096, 4096, BlockKind::Empty, 0, 0.0f, 1);
    const std::vector<std::byte> unchecked = serializePack(m, kUnchecked);
    EXPECT_NE(readError(unchecked).find("pixels, more than 256 per byte"), std::string::npos)
        << readError(unchecked);
    const std::string e = writeError(m);
    EXPECT_NE(e.find("pack writer: the 4096x4096 image has 16777216 pixels, more than 256 per byte of the " +
                     std::to_string(unchecked.size()) + "-byte pack allow"),
              std::string::npos)
        << e;
}

// Numbers the reader refuses as stored: NaN / Inf anywhere, a finite value that overflows fp16,
// a coded value whose level x step overflows float, a basis row scale whose levels overflow,
// energies beyond float range. Each: the unchecked pack is refused by the reader, the writer
// refuses the model naming the value.
TEST(PackWriterBounds, NumbersTheReaderRefusesAreTheWritersError) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    struct Case {
        const char* expect; // in the writer's message
        void (*poison)(PackModel&);
    };
    const Case cases[] = {
        {"block 1: mean value 0 is nan", [](PackModel& m) { m.blocks[1].mean[0] = std::nanf(""); }},
        {"block 2: basis value 3 is inf",
         [](PackModel& m) { m.blocks[2].basis[3] = std::numeric_limits<float>::infinity(); }},
        {"score 2 is -inf", [](PackModel& m) { m.scores[2] = -std::numeric_limits<float>::infinity(); }},
        {"block 2: eigenvalue 0 is nan", [](PackModel& m) { m.blocks[2].eigenvalues[0] = std::nan(""); }},
        {"block 0: total energy is 1e+300", [](PackModel& m) { m.blocks[0].totalEnergy = 1e300; }},
        {"block 3: discarded energy is", [](PackModel& m) { m.blocks[3].discardedEnergy = -1e39; }},
        {"block 3: eigenvalue 0 is", [](PackModel& m) { m.blocks[3].eigenvalues[0] = 5e38; }},
        {"view 1's direction is inf",
         [](PackModel& m) { m.viewAzEl[1][1] = std::numeric_limits<float>::infinity(); }},
        {"block 1: mean value 2 (as fp16) is 70000",
         [](PackModel& m) {
             m.storage = StorageType::Float16;
             m.blocks[1].mean[2] = 70000.0f;
         }},
        {"block 4: basis value 0 (as fp16) is -1e+06",
         [](PackModel& m) {
             m.storage = StorageType::Float16;
             m.blocks[4].basis[0] = -1e6f;
         }},
        {"block 1: mean value 1 (step 2e+38) is 3.39e+38", // level 2: 4e38 overflows
         [](PackModel& m) {
             m.meanStep = 2e38f;
             m.blocks[1].mean[1] = 3.39e38f;
         }},
        {"score 0 (step 2e+38) is -3.39e+38",
         [](PackModel& m) {
             m.scoreStep = 2e38f;
             m.scores[0] = -3.39e38f;
         }},
        {"block 2: basis value 0 (row scale 2e+38) is 3.39e+38",
         [](PackModel& m) {
             m.quantizedBasis = true;
             for (BlockModel& b : m.blocks)
                 b.basisScale.assign(size_t(b.k), 0.01f);
             m.blocks[2].basisScale[0] = 2e38f;
             m.blocks[2].basis[0] = 3.39e38f;
         }},
        {"the mean step is inf", // found by the property test below: written even with no means
         [](PackModel& m) { m.meanStep = std::numeric_limits<float>::infinity(); }},
        {"block 2: basis row 1's scale is inf",
         [](PackModel& m) {
             m.quantizedBasis = true;
             for (BlockModel& b : m.blocks)
                 b.basisScale.assign(size_t(b.k), 0.01f);
             m.blocks[2].basisScale[1] = std::numeric_limits<float>::infinity();
         }},
    };
    (void)nan;
    (void)inf;
    for (const Case& c : cases) {
        PackModel m = makeTestModel(ChannelMode::JointRgba, StorageType::Float32);
        c.poison(m);
        const std::string e = writeError(m);
        EXPECT_NE(e.find(std::string("pack writer: ") + c.expect), std::string::npos)
            << c.expect << ": " << e;
        EXPECT_NE(e.find("the reader refuses"), std::string::npos) << e;
        // The same model written without the check: a pack the reader refuses (or the coders do).
        std::vector<std::byte> bytes;
        try {
            bytes = serializePack(m, kUnchecked);
        } catch (const Error&) {
            continue; // a coder refused it on its own (e.g. |score / step| beyond 2^30)
        }
        EXPECT_TRUE(readerRefusesOrDecodesNonFinite(bytes))
            << c.expect << ": the reader accepted what the writer refuses, and decodes it finite";
    }
}

// The property: for random models -- sizes, channel modes, storages, score / mean / basis
// quantisation, block kinds, and in a third of them one hostile number (NaN, Inf, fp16 overflow,
// values near FLT_MAX, huge steps and scales); one in eight a large image of Empty blocks, or of
// mostly Empty and a few Constant ones with nearly constant coded means (the decoded-size bounds) --
// the writer either refuses the model with an Error or writes a pack that parsePack reads.
TEST(PackWriterBounds, EveryPackTheWriterAcceptsReadsBack) {
    std::mt19937 rng(20261223);
    auto uniform = [&](float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng); };
    auto pick = [&](int n) { return int(std::uniform_int_distribution<int>(0, n - 1)(rng)); };
    const float hostile[] = {std::numeric_limits<float>::quiet_NaN(),
                             std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(),
                             65504.0f,
                             65520.0f,
                             7e4f,
                             -1e30f,
                             3e38f,
                             std::numeric_limits<float>::max(),
                             -std::numeric_limits<float>::max(),
                             1e-45f};
    int accepted = 0, refused = 0, refusedByBoth = 0, refusedByBound = 0;
    for (int trial = 0; trial < 600; ++trial) {
        const bool large = pick(8) == 0;
        const int width = large ? 256 + pick(768) : 1 + pick(40);
        const int height = large ? 256 + pick(768) : 1 + pick(40);
        const int cellSize = large ? 64 << pick(4) : 1 + pick(12);
        const ChannelMode mode = pick(2) ? ChannelMode::JointRgba : ChannelMode::PerChannel;
        PackModel m;
        m.imageWidth = width;
        m.imageHeight = height;
        m.cellSize = cellSize;
        m.channelMode = mode;
        m.storage = pick(2) ? StorageType::Float32 : StorageType::Float16;
        const int views = 1 + pick(6);
        for (int v = 0; v < views; ++v)
            m.viewAzEl.push_back({uniform(-180, 180), uniform(-90, 90)});
        const bool constantImage = large; // Empty / Constant blocks, nearly constant means: bound territory
        const int constantOneIn = pick(2) ? 16 : 1 << 30; // half of them Empty blocks only
        const int channelBlocks = mode == ChannelMode::JointRgba ? 1 : 4;
        uint32_t cursor = 0;
        for (int cell = 0; cell < m.gridColumns() * m.gridRows(); ++cell)
            for (int c = 0; c < channelBlocks; ++c) {
                BlockModel b;
                b.cell = cell;
                b.x = (cell % m.gridColumns()) * cellSize;
                b.y = (cell / m.gridColumns()) * cellSize;
                b.width = std::min(cellSize, width - b.x);
                b.height = std::min(cellSize, height - b.y);
                b.firstChannel = mode == ChannelMode::JointRgba ? 0 : c;
                b.channelCount = mode == ChannelMode::JointRgba ? 4 : 1;
                const int n = b.valueCount();
                b.kind = constantImage ? (pick(constantOneIn) ? BlockKind::Empty : BlockKind::Constant)
                                       : BlockKind(pick(3));
                b.k = b.kind == BlockKind::Pca ? (large ? 1 : std::min(n, pick(4))) : 0;
                if (b.kind != BlockKind::Empty)
                    for (int i = 0; i < n; ++i)
                        b.mean.push_back(constantImage ? (pick(200) ? 0.5f : 0.75f) : uniform(0, 1));
                for (int i = 0; i < b.k * n; ++i)
                    b.basis.push_back(uniform(-1, 1));
                b.eigenvalues.assign(size_t(b.k), double(uniform(0, 3)));
                b.totalEnergy = b.kind == BlockKind::Empty ? 0.0 : 4.0;
                b.discardedEnergy = b.kind == BlockKind::Pca ? 1.0 : b.totalEnergy;
                m.scoreOffset.push_back(cursor);
                cursor += uint32_t(b.k);
                m.blocks.push_back(std::move(b));
            }
        m.scoresPerView = cursor;
        for (size_t i = 0; i < size_t(views) * cursor; ++i)
            m.scores.push_back(uniform(-2, 2));
        if (pick(2)) m.scoreStep = uniform(0.001f, 0.1f);
        if (pick(2) || constantImage) m.meanStep = uniform(0.001f, 0.05f);
        if (pick(3) == 0) m.quantizedBasis = true;
        if (pick(3) == 0) {
            // One hostile number somewhere.
            const float h = hostile[pick(int(std::size(hostile)))];
            std::vector<float*> places;
            for (auto& v : m.viewAzEl)
                places.push_back(&v[0]);
            for (float& s : m.scores)
                places.push_back(&s);
            for (BlockModel& b : m.blocks) {
                for (float& v : b.mean)
                    places.push_back(&v);
                for (float& v : b.basis)
                    places.push_back(&v);
            }
            const int where = pick(6);
            if (where == 0 && !places.empty()) *places[size_t(pick(int(places.size())))] = h;
            if (where == 1) m.scoreStep = std::fabs(h);
            if (where == 2) m.meanStep = std::fabs(h);
            if (where == 3 && !m.blocks.empty())
                m.blocks[size_t(pick(int(m.blocks.size())))].totalEnergy = double(h) * 1e10;
            if (where == 4 && !places.empty()) *places[size_t(pick(int(places.size())))] = h;
            if (where == 5) {
                m.quantizedBasis = true;
                for (BlockModel& b : m.blocks)
                    b.basisScale.assign(size_t(b.k), std::fabs(h));
            }
        }
        std::vector<std::byte> bytes;
        try {
            bytes = serializePack(m);
        } catch (const Error& e) {
            ++refused;
            refusedByBound += std::string(e.what()).find("decoded-size bound") != std::string::npos;
            // A non-finite number is forbidden by the format as such; the unchecked writer's coders
            // must not see one (converting NaN levels to int is undefined: UBSan stops there).
            if (modelHoldsNonFinite(m)) {
                ++refusedByBoth;
                continue;
            }
            try {
                if (readerRefusesOrDecodesNonFinite(serializePack(m, kUnchecked))) ++refusedByBoth;
            } catch (const Error&) {
                ++refusedByBoth; // validatePackModel or a coder: the writer refuses it either way
            }
            continue;
        }
        ++accepted;
        const std::string e = readError(bytes);
        EXPECT_EQ(e, "") << "trial " << trial << ": the writer wrote a pack the reader refuses: " << e;
        if (!e.empty()) break;
    }
    // The generator reaches both outcomes, and the writer's refusals are (nearly all) ones the
    // reader would make too: it is not simply stricter.
    EXPECT_GT(accepted, 300) << refused << " refused";
    EXPECT_GT(refused, 50) << accepted << " accepted";
    EXPECT_GT(refusedByBound, 5) << "the generator must reach the decoded-size bounds";
    EXPECT_GE(refusedByBoth, refused * 9 / 10)
        << refusedByBoth << " of " << refused << " refused by the reader too";
    std::printf(
        "PackWriterBounds: %d accepted, %d refused (%d past the decoded-size bounds; %d refused by the "
        "reader too)\n",
        accepted, refused, refusedByBound, refusedByBoth);
}
