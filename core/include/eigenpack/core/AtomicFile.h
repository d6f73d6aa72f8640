// Atomic file writes: write to a temporary file beside the target, fsync, rename.
// A crash leaves either the old file or the new one, never a torn one. The temporary is
// ".<name>.tmp<pid>_<n>_<r>", locked (flock) while it is written; a Sync write, once it has
// replaced the target, removes the temporaries of that target whose writer was killed (pid gone
// and lock free), so killed writes do not accumulate (docs/reliability.md, "Nothing lost").
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <string_view>

namespace eigenpack {

// Sync: fsync the file and its folder before returning (survives power loss). NoSync: rename only
// (still never torn for readers or after a crash of this process) — for the many files of an
// image set, whose manifest, written last with Sync, is what makes the set valid.
enum class Durability { Sync, NoSync };

// Writes bytes to path atomically. Throws Error naming the path on failure.
void writeFileAtomic(const std::filesystem::path& path, std::span<const std::byte> bytes,
                     Durability durability = Durability::Sync);
void writeFileAtomic(const std::filesystem::path& path, std::string_view text,
                     Durability durability = Durability::Sync);

// For writers that need a file name (OpenEXR, PNG encoders): `write` fills the temporary
// path it is given; on success it is renamed over `path`, on an exception it is removed.
void writeFileAtomicVia(const std::filesystem::path& path,
                        const std::function<void(const std::filesystem::path& tmp)>& write,
                        Durability durability = Durability::Sync);

} // namespace eigenpack
