// The committed seed packs of the pack fuzzers (tests/data/*.epk) checked against the writer (the
// unit tests only: needs gtest and EIGENPACK_SOURCE_DIR, unlike PackTestModels.h, which the CUDA
// test also includes).
#pragma once

#include "eigenpack/core/PackWriter.h"
#include "eigenpack/player/PackModel.h"
#include "eigenpack/player/PackReader.h"

#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>

namespace eigenpack::test {

// A small pack committed as tests/data/`name` (a seed of the pack fuzzers: scripts/fuzz-seeds takes
// every tests/data/*.epk) must be what today's writer writes for `m`, with basisStorage `storage`,
// and read back to m's basis. With the environment variable `update` set the file is first
// rewritten from m. Returns the file as read.
inline PackModel expectSeedPackIsWritersPack(const PackModel& m, const char* name, const char* update,
                                             uint8_t storage) {
    const std::vector<std::byte> bytes = serializePack(m);
    const std::filesystem::path path = std::filesystem::path(EIGENPACK_SOURCE_DIR) / "tests/data" / name;
    if (std::getenv(update)) writePack(path, m);
    const std::vector<std::byte> stored = readPackBytes(path);
    EXPECT_EQ(readPackLayout(stored, path.string()).header.basisStorage, storage);
    EXPECT_EQ(stored, bytes) << "regenerate " << path << " (" << update << "=1)";
    const PackModel back = parsePack(stored, path.string());
    for (size_t b = 0; b < m.blocks.size() && b < back.blocks.size(); ++b)
        EXPECT_EQ(back.blocks[b].basis, m.blocks[b].basis) << b;
    EXPECT_EQ(back.blocks.size(), m.blocks.size());
    return back;
}

} // namespace eigenpack::test
