// A structural check of a .vdb file before OpenVDB reads it (VdbIo.cpp). Debian's OpenVDB 10
// allocates what a size in the file asks for before it reads a byte of it (a string length in
// MetaMap::readMeta, a zip block's size), so a 10 KB file can make it allocate gigabytes. This
// walks what OpenVDB will read -- header, file metadata, grid descriptors, each grid's metadata
// and transform, and the tree of every float grid -- and checks each length, count and offset
// against the bytes the file actually holds. Standard library only: no OpenVDB type is used, so
// the byte layout in VdbPrecheck.cpp is the whole of what it assumes about the format (file
// versions 222-224: OpenVDB 2.x to 12 write those).
// Private to eigenpack_renderer.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace eigenpack::volumeio {

// One grid descriptor as the file holds it.
struct VdbGridEntry {
    std::string uniqueName;        // the descriptor's name ("density", or "density\x1e1" for a repeat)
    std::string type;              // "Tree_float_5_4_3", "_HalfFloat" appended when stored as half
    std::string instanceParent;    // the unique name of the grid whose tree this one shares, or ""
    bool floatTreeChecked = false; // a float tree whose topology and buffers were walked
};

// Throws Error(path, "<where>: <what is wrong>") on the first size the file cannot hold, or on a
// layout this check does not know (another file version, a file written as a stream without
// grid offsets). Returns the descriptors in file order for every file OpenVDB's io::File writes.
std::vector<VdbGridEntry> checkVdbStructure(const std::filesystem::path& path);

// A name from the file as a message shows it: one line, at most 64 characters, '?' for bytes
// that are not printable ASCII.
std::string printable(const std::string& s);

} // namespace eigenpack::volumeio
