// The pack writer: PackModel -> pack format v2 bytes (docs/pack-format.md). Used by the bake and
// tools only; the runtime side is PackReader.
#pragma once

#include "eigenpack/player/PackModel.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace eigenpack {

// Serialises a model. Deterministic: the same model gives the same bytes (all padding and reserved
// fields are zero). MEAN and BASE are stored as model.storage (float16 rounds to nearest even);
// scores are float32 (section SCOR) or, when model.scoreStep > 0, quantised to multiples of it and
// rANS-coded (section QSCR, ScoreCoding.h); eigenvalues/energies float64. Validates the model first
// (validatePackModel) and throws Error("pack model: ...") naming the inconsistency.
std::vector<std::byte> serializePack(const PackModel& model);

struct PackWriteOptions {
    // Compact block records (CBLK) where the model allows them (packUsesCompactBlocks); false
    // writes full 64-byte BLCK records always (tools and tests of the record checks).
    bool compactBlocks = true;
    // The reader's bounds (checkPackReadable): true refuses, before anything is written, a model
    // whose pack the reader would refuse. false only for tests of the reader's own refusals.
    bool checkReadable = true;
};
std::vector<std::byte> serializePack(const PackModel& model, const PackWriteOptions& options);

// The writer never writes what the reader refuses (docs/reliability.md): throws Error("pack writer:
// ...") naming the value or the bound when a pack of `fileSize` bytes made from `model` would break
// one of the reader's rules that validatePackModel does not check -- the decoded-size bound
// (PackReader.h: image pixels and decoded values per file byte) and finite numbers as stored (fp16
// overflow, level x step and level x scale of coded values, energies and eigenvalues as float32).
// serializePack calls it; fileSize is packFileSize(model).
void checkPackReadable(const PackModel& model, uint64_t fileSize);

// serializePack, written atomically (writeFileAtomic). Errors name the path.
void writePack(const std::filesystem::path& path, const PackModel& model);

// The exact size in bytes serializePack(model) will produce, without building it (for budgets and
// estimates). Does not validate the model. With quantised scores this runs the entropy coder.
uint64_t packFileSize(const PackModel& model, const PackWriteOptions& options = {});

// Whether serializePack stores the block records compactly (section CBLK, 3 bytes a block):
// every block in the grid's canonical order and rectangle (as the bake makes them), k < 2^16
// and running score offsets. Otherwise BLCK, 64 bytes a block.
bool packUsesCompactBlocks(const PackModel& model);

} // namespace eigenpack
