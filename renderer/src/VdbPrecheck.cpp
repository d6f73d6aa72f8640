// The byte layout walked here is OpenVDB's (io/Archive, io/GridDescriptor, MetaMap, Metadata,
// math/Maps, tree/RootNode, InternalNode, LeafNode, io/Compression), little-endian, as OpenVDB
// 10 reads it for file versions 222 to 224:
//   header      int64 magic 0x56444220, uint32 file version, uint32 x2 library version,
//               uint8 has-grid-offsets, 36-char UUID
//   MetaMap     uint32 count; per entry: string name, string type name, uint32 value size, value
//   string      uint32 length, bytes
//   descriptors int32 count; per grid: string unique name, string type, string instance parent,
//               int64 grid, block and end offsets; the next descriptor starts at the end offset
//   grid        (at its grid offset) uint32 compression flags, MetaMap, transform (string map
//               type, the map's doubles), then unless an instance the tree's topology, and at the
//               block offset its leaf buffers
// Every read is checked against the bytes left before the current limit (the file's end, or the
// grid's block / end offset) before it is made, so nothing here allocates more than the file.
#include "VdbPrecheck.h"

#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <zlib.h>

#ifdef EIGENPACK_WITH_BLOSC
#include <blosc.h>
#endif

namespace eigenpack::volumeio {
namespace fs = std::filesystem;

namespace {

constexpr uint32_t kFirstVersion = 222; // per-grid compression flags, node mask compression
constexpr uint32_t kLastVersion = 224;  // what OpenVDB 5 to 12 write
// io/Compression.h
constexpr uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;
// Metadata names and types longer than this are kept cut (they match no registered type).
constexpr uint32_t kKeep = 256;

std::string num(unsigned long long v) {
    return std::to_string(v);
}

uint32_t le32(const unsigned char* p) {
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

class Reader {
  public:
    explicit Reader(const fs::path& path) : mPath(path), mIn(path, std::ios::binary) {
        if (!mIn) throw Error(path, "cannot open the OpenVDB file");
        mIn.seekg(0, std::ios::end);
        const std::streamoff end = mIn.tellg();
        if (end < 0) throw Error(path, "cannot read the OpenVDB file");
        mSize = uint64_t(end);
        mLimit = mSize;
    }

    [[noreturn]] void fail(const std::string& where, const std::string& what) const {
        throw Error(mPath, where + ": " + what);
    }
    const fs::path& path() const { return mPath; }
    uint64_t pos() const { return mPos; }
    uint64_t size() const { return mSize; }
    uint64_t left() const { return mLimit - mPos; }
    // Reads from here on end at or before `limit`; pos <= limit <= size is the caller's to ensure.
    void setLimit(uint64_t limit) { mLimit = limit; }
    uint64_t limit() const { return mLimit; }
    void seek(uint64_t pos) { mPos = pos; }

    void need(uint64_t n, const std::string& where, const std::string& what) const {
        if (n > left())
            fail(where, what + " of " + num(n) + " bytes, but only " + num(left()) + " bytes are left");
    }
    void skip(uint64_t n, const std::string& where, const std::string& what) {
        need(n, where, what);
        mPos += n;
    }
    // n bytes at the current position, without moving past them.
    // Served from a window of the file: the walk reads a few bytes per leaf, and a seek on the
    // stream per read would cost as much as OpenVDB's whole read.
    void peek(void* out, size_t n, const std::string& where, const std::string& what) {
        need(n, where, what);
        if (mPos < mWindowStart || mPos + n > mWindowStart + mWindow.size()) {
            if (n > kWindow) return readDirect(out, n, where);
            mWindowStart = mPos;
            mWindow.resize(size_t(std::min<uint64_t>(kWindow, mSize - mPos)));
            readDirect(mWindow.data(), mWindow.size(), where);
        }
        std::memcpy(out, mWindow.data() + (mPos - mWindowStart), n);
    }
    void bytes(void* out, size_t n, const std::string& where, const std::string& what) {
        peek(out, n, where, what);
        mPos += n;
    }
    uint8_t u8(const std::string& where, const std::string& what) {
        unsigned char b = 0;
        bytes(&b, 1, where, what);
        return b;
    }
    uint32_t u32(const std::string& where, const std::string& what) {
        unsigned char b[4];
        bytes(b, 4, where, what);
        return le32(b);
    }
    int64_t i64(const std::string& where, const std::string& what) {
        unsigned char b[8];
        bytes(b, 8, where, what);
        return int64_t(uint64_t(le32(b)) | uint64_t(le32(b + 4)) << 32);
    }
    // io::readString: OpenVDB sizes the string from its length before reading it.
    std::string string(const std::string& where, uint32_t keep = UINT32_MAX) {
        const uint32_t n = u32(where, "a string length");
        if (n > left())
            fail(where, "a " + num(n) + "-byte string, but only " + num(left()) + " bytes are left");
        std::string s(std::min(n, keep), '\0');
        bytes(s.data(), s.size(), where, "a string");
        mPos += n - s.size();
        return s;
    }

  private:
    static constexpr size_t kWindow = size_t(1) << 16;
    void readDirect(void* out, size_t n, const std::string& where) {
        mIn.clear();
        mIn.seekg(std::streamoff(mPos));
        mIn.read(static_cast<char*>(out), std::streamsize(n));
        if (mIn.gcount() != std::streamsize(n)) fail(where, "the file could not be read");
    }

    fs::path mPath;
    std::ifstream mIn;
    std::vector<unsigned char> mWindow;
    uint64_t mWindowStart = 0;
    uint64_t mSize = 0, mLimit = 0, mPos = 0;
};

// The fixed-size metadata types openvdb::initialize() registers (Metadata.h): OpenVDB reads
// sizeof(T) whatever size the entry states, so another size would make it read the next entry
// from the wrong place.
std::optional<uint32_t> fixedMetadataSize(const std::string& type) {
    static constexpr std::pair<const char*, uint32_t> kSizes[] = {
        {"bool", 1},   {"int32", 4},  {"int64", 8},  {"float", 4},  {"double", 8}, {"vec2i", 8},
        {"vec2s", 8},  {"vec2d", 16}, {"vec3i", 12}, {"vec3s", 12}, {"vec3d", 24}, {"vec4i", 16},
        {"vec4s", 16}, {"vec4d", 32}, {"mat4s", 64}, {"mat4d", 128}};
    for (const auto& [name, size] : kSizes)
        if (type == name) return size;
    return std::nullopt;
}

// A blosc block's 16-byte header holds its decompressed size (bytes 4-7) and its own length
// (12-15); blosc trusts both, so they must be the block's and what the reader expects.
// `padded`: the points compressor (DelayedLoadMetadata) pads arrays under 128 bytes to 128.
void checkBloscHeader(Reader& r, const std::string& where, uint64_t blockBytes, uint64_t expected,
                      bool padded) {
    if (blockBytes < 16)
        r.fail(where, "a " + num(blockBytes) + "-byte blosc block, shorter than blosc's 16-byte header");
    unsigned char h[16];
    r.peek(h, 16, where, "a blosc header");
    const uint64_t decoded = le32(h + 4), coded = le32(h + 12);
    const bool sizeOk = decoded == expected || (padded && expected < 128 && decoded == 128);
    if (coded != blockBytes || !sizeOk)
        r.fail(where, "a blosc block of " + num(blockBytes) + " bytes whose header says " + num(coded) +
                          " bytes decoding to " + num(decoded) + " (" + num(expected) + " expected)");
}

// DelayedLoadMetadata ("__delayedload", in each grid's metadata since OpenVDB 6): uint32 leaf
// count; uint32 mask bytes, then a blosc block of that size or (0) one byte a leaf; int32 size
// bytes, then a blosc block of that size, (0) eight bytes a leaf or (-1) nothing. OpenVDB sizes
// its tables from the leaf count, so it must be one the file can hold (a leaf takes at least
// 64 bytes of mask).
void checkDelayedLoad(Reader& r, const std::string& where, uint32_t valueBytes) {
    if (valueBytes == 0) return;
    const uint64_t end = r.pos() + valueBytes, outer = r.limit();
    r.setLimit(end);
    const uint32_t leaves = r.u32(where, "a leaf count");
    if (uint64_t(leaves) * 64 > r.size())
        r.fail(where, "a delayed-load table of " + num(leaves) + " leaves, but the file's " + num(r.size()) +
                          " bytes hold at most " + num(r.size() / 64));
    const uint32_t maskBytes = r.u32(where, "a mask size");
    if (maskBytes == 0) {
        r.skip(leaves, where, "a leaf mask table");
    } else {
        r.need(maskBytes, where, "a compressed leaf mask table");
        checkBloscHeader(r, where, maskBytes, leaves, true);
        r.skip(maskBytes, where, "a compressed leaf mask table");
    }
    const uint32_t sizeBytes = r.u32(where, "a leaf size table size");
    if (sizeBytes == 0) {
        r.skip(uint64_t(leaves) * 8, where, "a leaf size table");
    } else if (sizeBytes != UINT32_MAX) {
        r.need(sizeBytes, where, "a compressed leaf size table");
        checkBloscHeader(r, where, sizeBytes, uint64_t(leaves) * 8, true);
        r.skip(sizeBytes, where, "a compressed leaf size table");
    }
    if (r.pos() != end)
        r.fail(where, "a delayed-load value of " + num(valueBytes) + " bytes whose tables take " +
                          num(r.pos() - (end - valueBytes)));
    r.setLimit(outer);
}

// Returns whether the grid's values are stored as halves: OpenVDB takes that from the metadata
// entry "is_saved_as_half_float" (GridBase::saveFloatAsHalf, read after MetaMap::readMeta has
// replaced the grid's metadata), not from the "_HalfFloat" suffix of the descriptor's type.
bool checkMetaMap(Reader& r, const std::string& where, bool ofGrid) {
    bool half = false;
    const uint32_t count = r.u32(where, "an entry count");
    // An entry holds at least its name length, its type name length and its value size.
    if (count > r.left() / 12)
        r.fail(where,
               num(count) + " entries, but only " + num(r.left()) + " bytes are left (12 at least an entry)");
    for (uint32_t i = 0; i < count; ++i) {
        std::string at = where + " entry " + num(i);
        const std::string name = r.string(at, kKeep);
        at += " ('" + printable(name) + "')";
        const std::string type = r.string(at, kKeep);
        const uint32_t valueBytes = r.u32(at, "a value size");
        if (valueBytes > r.left())
            r.fail(at, "a " + num(valueBytes) + "-byte " + printable(type) + " value, but only " +
                           num(r.left()) + " bytes are left");
        if (const std::optional<uint32_t> fixed = fixedMetadataSize(type); fixed && valueBytes != *fixed)
            r.fail(at, "a " + type + " value of " + num(valueBytes) + " bytes (a " + type + " takes " +
                           num(*fixed) + ")");
        const uint64_t end = r.pos() + valueBytes;
        if (type == "__delayedload") checkDelayedLoad(r, at, valueBytes);
        if (ofGrid && name == "is_saved_as_half_float") {
            // OpenVDB converts any type to a bool here; the writer stores a bool.
            if (type != "bool") r.fail(at, "a " + printable(type) + " where a bool is expected");
            const uint8_t value = r.u8(at, "a bool");
            if (value > 1) r.fail(at, "a bool of value " + num(value));
            half = value == 1;
        }
        r.seek(end);
    }
    return half;
}

// math::Transform: a map type name, then the map (its doubles; a frustum adds a second map).
void checkTransform(Reader& r, const std::string& where, bool inFrustum = false) {
    static constexpr std::pair<const char*, uint32_t> kMaps[] = {
        {"ScaleMap", 120},          {"UniformScaleMap", 120},          {"TranslationMap", 24},
        {"ScaleTranslateMap", 144}, {"UniformScaleTranslateMap", 144}, {"AffineMap", 128},
        {"UnitaryMap", 128}};
    const std::string type = r.string(where, kKeep);
    if (type == "NonlinearFrustumMap") {
        if (inFrustum) r.fail(where, "a frustum map inside a frustum map");
        r.skip(64, where, "a frustum map"); // bounding box, taper, depth
        checkTransform(r, where + " (the frustum's second map)", true);
        return;
    }
    for (const auto& [name, bytes] : kMaps)
        if (type == name) return r.skip(bytes, where, "a " + type);
    r.fail(where, "an unknown transform map type '" + printable(type) + "'");
}

struct TreeWalk {
    uint32_t compression = 0;
    bool half = false;                // values stored as 16-bit halves (the grid's metadata says)
    bool decode = false;              // decode compressed blocks (in the topology)
    std::vector<uint16_t> leafActive; // active values of each leaf, in the order read
};

// Decodes the compressed block of n bytes at the current position, which must give `bytes`.
// Only the topology's blocks: when decoding one throws, RootNode::readTopology (OpenVDB 10) leaks
// the child node it is reading; a leaf buffer that fails to decode leaks nothing.
void decodeBlock(Reader& r, const std::string& where, uint64_t n, uint64_t bytes, uint32_t compression) {
    if (bytes == 0) return;
    std::vector<std::byte> block(n);
    r.peek(block.data(), block.size(), where, "a compressed block");
    if (compression & kBlosc) {
#ifdef EIGENPACK_WITH_BLOSC
        // As io::bloscFromStream: the block must decode to exactly `bytes`.
        std::vector<std::byte> out(bytes);
        const int got = blosc_decompress_ctx(block.data(), out.data(), out.size(), 1);
        if (got < 0 || uint64_t(got) != bytes)
            r.fail(where, "a blosc block that does not decode to the " + num(bytes) + " bytes expected");
#endif
    } else {
        (void)inflateExactly(block, bytes, MAX_WBITS, r.path(), where + ": zip");
    }
}

// io::readData: `bytes` raw, or (zip / blosc) an int64 block size, negative for a raw block.
void checkData(Reader& r, const std::string& where, uint64_t bytes, uint32_t compression, bool decode) {
    if (!(compression & (kZip | kBlosc))) return r.skip(bytes, where, "values");
    const int64_t n = r.i64(where, "a compressed block size");
    if (n <= 0) {
        const uint64_t raw = uint64_t(0) - uint64_t(n);
        if (raw != bytes)
            r.fail(where,
                   "an uncompressed block of " + num(raw) + " bytes where " + num(bytes) + " are expected");
        return r.skip(raw, where, "an uncompressed block");
    }
    if (uint64_t(n) > r.left())
        r.fail(where, "a " + num(uint64_t(n)) + "-byte compressed block, but only " + num(r.left()) +
                          " bytes are left");
    if (compression & kBlosc) checkBloscHeader(r, where, uint64_t(n), bytes, false);
    if (decode) decodeBlock(r, where, uint64_t(n), bytes, compression);
    r.skip(uint64_t(n), where, "a compressed block");
}

// io::readCompressedValues for `count` float values, `active` of them active.
void checkValues(Reader& r, const std::string& where, const TreeWalk& t, uint32_t count, uint32_t active) {
    const uint8_t flag = r.u8(where, "a value-compression flag");
    if (flag > 6) r.fail(where, "value-compression flag " + num(flag) + " (0 to 6 are defined)");
    if (flag == 2 || flag == 4 || flag == 5) r.skip(flag == 5 ? 8 : 4, where, "inactive values");
    if (flag >= 3 && flag <= 5) r.skip(count / 8, where, "a selection mask");
    const uint32_t stored = (t.compression & kActiveMask) && flag != 6 ? active : count;
    if (t.half && stored == 0) return; // HalfReader reads nothing for no values
    checkData(r, where, uint64_t(stored) * (t.half ? 2 : 4), t.compression, t.decode);
}

// A node mask of `bits` bits; returns how many are set.
uint32_t readMask(Reader& r, const std::string& where, uint32_t bits, const std::string& what) {
    uint64_t words[512]; // 32768 bits at most (InternalNode<_, 5>)
    r.bytes(words, bits / 8, where, what);
    uint32_t on = 0;
    for (uint32_t i = 0; i < bits / 64; ++i)
        on += uint32_t(std::popcount(words[i]));
    return on;
}

// InternalNode<ChildT, log2dim>::readTopology, down to LeafNode<float, 3>::readTopology.
void checkNodeTopology(Reader& r, const std::string& where, TreeWalk& t, int log2dim) {
    const uint32_t size = 1u << (3 * log2dim);
    if (log2dim == 3) {
        const uint32_t active = readMask(r, where, size, "a leaf value mask");
        t.leafActive.push_back(uint16_t(active));
        return;
    }
    const uint32_t children = readMask(r, where, size, "a node child mask");
    const uint32_t active = readMask(r, where, size, "a node value mask");
    checkValues(r, where, t, size, active);
    for (uint32_t i = 0; i < children; ++i)
        checkNodeTopology(r, where, t, log2dim == 5 ? 4 : 3);
}

// Tree<RootNode<InternalNode<InternalNode<LeafNode<float, 3>, 4>, 5>>>: topology up to the
// block offset, then one buffer per leaf up to the end offset.
void checkFloatTree(Reader& r, const std::string& where, TreeWalk& t, uint64_t blockPos, uint64_t endPos) {
    const std::string topo = where + " topology";
    t.decode = true;
    r.skip(4, topo, "a buffer count");
    r.skip(4, topo, "a background value");
    const uint32_t tiles = r.u32(topo, "a tile count");
    const uint32_t children = r.u32(topo, "a child count");
    if (tiles > r.left() / 17)
        r.fail(topo, num(tiles) + " root tiles, but only " + num(r.left()) + " bytes are left (17 a tile)");
    // Root tiles and children span 4096^3 voxels from an origin that is a multiple of 4096
    // (RootNode::coordToKey): OpenVDB adds up to 4095 to it, which overflows int32 elsewhere.
    auto requireAligned = [&](const unsigned char* o, const std::string& what) {
        for (int a = 0; a < 3; ++a)
            if (le32(o + 4 * a) & 4095u)
                r.fail(topo, what + " at (" + std::to_string(int32_t(le32(o))) + ", " +
                                 std::to_string(int32_t(le32(o + 4))) + ", " +
                                 std::to_string(int32_t(le32(o + 8))) + "), not a multiple of 4096");
    };
    for (uint32_t i = 0; i < tiles; ++i) {
        unsigned char tile[17];
        r.bytes(tile, 17, topo, "a root tile");
        requireAligned(tile, "root tile " + num(i));
    }
    // A child of the root: its origin, two 4096-byte masks and a value-compression flag at least.
    if (children > r.left() / 8205)
        r.fail(topo, num(children) + " root children, but only " + num(r.left()) +
                         " bytes are left (8205 at least a child)");
    std::array<int32_t, 3> previous{};
    for (uint32_t c = 0; c < children; ++c) {
        unsigned char o[12];
        r.bytes(o, 12, topo, "a child origin");
        requireAligned(o, "root child " + num(c));
        const std::array<int32_t, 3> origin{int32_t(le32(o)), int32_t(le32(o + 4)), int32_t(le32(o + 8))};
        // RootNode keeps its children in a map by origin and reads their buffers in that order;
        // a repeated origin would replace (and leak) the child read before.
        if (c > 0 && !(previous < origin))
            r.fail(topo, "root child " + num(c) + " at (" + std::to_string(origin[0]) + ", " +
                             std::to_string(origin[1]) + ", " + std::to_string(origin[2]) +
                             ") does not follow the one before it in order");
        previous = origin;
        checkNodeTopology(r, topo + " root child " + num(c), t, 5);
    }
    // OpenVDB reads the buffers where the topology ends (Archive::readGrid does not seek to the
    // block offset): the two must agree for this walk to be OpenVDB's.
    if (r.pos() != blockPos)
        r.fail(topo,
               "the topology ends at byte " + num(r.pos()) + ", but the block offset is " + num(blockPos));
    r.setLimit(endPos);
    t.decode = false;
    for (size_t i = 0; i < t.leafActive.size(); ++i) {
        const std::string at = where + " leaf buffer " + num(i);
        const uint32_t active = readMask(r, at, 512, "a leaf value mask");
        if (active != t.leafActive[i])
            r.fail(at, "a value mask of " + num(active) + " active values where the topology has " +
                           num(t.leafActive[i]));
        checkValues(r, at, t, 512, active);
    }
}

bool isUuid(const unsigned char* s) {
    for (int i = 0; i < 36; ++i) {
        const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash ? s[i] != '-' : !std::isxdigit(s[i])) return false;
    }
    return true;
}

} // namespace

std::string printable(const std::string& s) {
    std::string out = s.substr(0, 64);
    for (char& c : out)
        if (c < 0x20 || c > 0x7e) c = '?';
    return out;
}

std::vector<VdbGridEntry> checkVdbStructure(const fs::path& path) {
    Reader r(path);
    unsigned char head[8] = {};
    static constexpr unsigned char kMagic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    if (r.size() < 8)
        r.fail("header", "not an OpenVDB file (" + num(r.size()) + " bytes, no VDB magic number)");
    r.bytes(head, 8, "header", "a magic number");
    if (std::memcmp(head, kMagic, 8) != 0) r.fail("header", "not an OpenVDB file (no VDB magic number)");
    const uint32_t version = r.u32("header", "a file version");
    if (version < kFirstVersion || version > kLastVersion)
        r.fail("header", "OpenVDB file format version " + num(version) + "; this reader takes " +
                             num(kFirstVersion) + " to " + num(kLastVersion) + " (OpenVDB 2 to 12)");
    r.skip(8, "header", "a library version");
    if (r.u8("header", "a grid-offsets flag") == 0)
        r.fail("header", "no grid offsets (a file written as a stream, openvdb::io::Stream); save it with "
                         "openvdb::io::File");
    unsigned char uuid[36];
    r.bytes(uuid, 36, "header", "a UUID");
    if (!isUuid(uuid)) r.fail("header", "a UUID that is not 36 hex digits and dashes");
    (void)checkMetaMap(r, "file metadata", false);

    const int64_t grids = int32_t(r.u32("grid descriptors", "a grid count"));
    // A descriptor: three string lengths and three offsets at least.
    if (grids < 0 || uint64_t(grids) > r.left() / 36)
        r.fail("grid descriptors", std::to_string(grids) + " grids, but only " + num(r.left()) +
                                       " bytes are left (36 at least a descriptor)");
    std::vector<VdbGridEntry> entries;
    for (int64_t g = 0; g < grids; ++g) {
        std::string at = "grid " + num(uint64_t(g));
        VdbGridEntry e;
        e.uniqueName = r.string(at + " descriptor");
        at += " ('" + printable(e.uniqueName.substr(0, e.uniqueName.find('\x1e'))) + "')";
        e.type = r.string(at + " descriptor");
        e.instanceParent = r.string(at + " descriptor");
        const int64_t gridPos = r.i64(at + " descriptor", "a grid offset");
        const int64_t blockPos = r.i64(at + " descriptor", "a block offset");
        const int64_t endPos = r.i64(at + " descriptor", "an end offset");
        // An instance has no tree and (as OpenVDB writes it) a block offset of 0.
        const bool instance = !e.instanceParent.empty();
        const bool blockOk = (instance && blockPos == 0) || (gridPos <= blockPos && blockPos <= endPos);
        if (!(int64_t(r.pos()) <= gridPos && gridPos <= endPos && blockOk && uint64_t(endPos) <= r.size()))
            r.fail(at + " descriptor", "grid, block and end offsets " + std::to_string(gridPos) + ", " +
                                           std::to_string(blockPos) + ", " + std::to_string(endPos) +
                                           " are not in order between the descriptor's end (" + num(r.pos()) +
                                           ") and the file's (" + num(r.size()) + ")");
        r.seek(uint64_t(gridPos));
        r.setLimit(uint64_t(instance ? endPos : blockPos));
        TreeWalk tree;
        tree.compression = r.u32(at, "compression flags");
        tree.half = checkMetaMap(r, at + " metadata", true);
        checkTransform(r, at + " transform");
        const std::string halfSuffix = "_HalfFloat";
        const bool suffix = e.type.size() > halfSuffix.size() && e.type.ends_with(halfSuffix);
        const std::string base = suffix ? e.type.substr(0, e.type.size() - halfSuffix.size()) : e.type;
        if (base == "Tree_float_5_4_3" && !instance) {
            checkFloatTree(r, at, tree, uint64_t(blockPos), uint64_t(endPos));
            e.floatTreeChecked = true;
        }
        entries.push_back(std::move(e));
        r.setLimit(r.size());
        r.seek(uint64_t(endPos));
    }
    return entries;
}

} // namespace eigenpack::volumeio
