// DICOM series reader (GDCM, libgdcm-dev). A first pass reads only the headers of every file in
// the folder (gdcm::Scanner stops before the pixel data), so the series, the slice order and the
// volume's size are checked before anything large is allocated; a second pass decodes the slices
// one at a time in position order. Both passes call into GDCM, so both run in a forked child
// process (the [SECTION] below, ChildProcess.h): a crash inside GDCM is an Error naming the file.
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#ifdef EIGENPACK_WITH_GDCM
#include "ChildProcess.h"
#include "DicomIoDetail.h"
#include "VolumeAxes.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <gdcmImageReader.h>
#include <gdcmMediaStorage.h>
#include <gdcmPixelFormat.h>
#include <gdcmReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDs.h>
#include <map>
#include <memory>
#include <optional>
#include <unistd.h>
#include <vector>
#endif

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

#ifndef EIGENPACK_WITH_GDCM

Volume loadDicomSeries(const fs::path& path, const VolumeLoadOptions&) {
    throw Error(path, "this build has no DICOM support (install libgdcm-dev and rebuild)");
}

#else

namespace {

const gdcm::Tag kSeriesUid(0x0020, 0x000e), kPosition(0x0020, 0x0032), kOrientation(0x0020, 0x0037),
    kRows(0x0028, 0x0010), kColumns(0x0028, 0x0011), kPixelSpacing(0x0028, 0x0030), kSamples(0x0028, 0x0002),
    kFrames(0x0028, 0x0008);

std::vector<double> numbers(const char* text) {
    std::vector<double> out;
    if (!text) return out;
    std::string_view s(text);
    size_t b = 0;
    while (b <= s.size()) {
        size_t e = s.find('\\', b);
        if (e == std::string_view::npos) e = s.size();
        double v;
        if (parseDouble(trim(s.substr(b, e - b)), v))
            out.push_back(v);
        else
            out.push_back(std::nan(""));
        b = e + 1;
    }
    return out;
}

struct Slice {
    std::string file;
    std::array<double, 3> position{};
    double along = 0; // position along the slice normal
};

std::string shortName(const std::string& file) {
    return fs::path(file).filename().string();
}

// The bytes of a file, read where asked (the pre-screen below skips values by seeking).
struct FileBytes {
    std::ifstream in;
    unsigned long long size = 0;
    // n bytes at pos into out; false past the end.
    bool read(unsigned long long pos, size_t n, unsigned char* out) {
        if (pos > size || n > size - pos) return false;
        in.clear();
        in.seekg(std::streamoff(pos));
        in.read(reinterpret_cast<char*>(out), std::streamsize(n));
        return in.gcount() == std::streamsize(n);
    }
};

enum class Encoding { ExplicitLittle, ImplicitLittle, ExplicitBig };

std::string hex4(unsigned v) {
    char s[8];
    std::snprintf(s, sizeof s, "%04x", v & 0xffffu);
    return s;
}

unsigned word16(const unsigned char* p, bool big) {
    return big ? unsigned(p[0]) << 8 | p[1] : p[0] | unsigned(p[1]) << 8;
}
unsigned long long word32(const unsigned char* p, bool big) {
    return big ? (unsigned long long)p[0] << 24 | unsigned(p[1]) << 16 | unsigned(p[2]) << 8 | p[3]
               : p[0] | unsigned(p[1]) << 8 | unsigned(p[2]) << 16 | (unsigned long long)p[3] << 24;
}

bool longFormVr(std::string_view v) {
    return v == "OB" || v == "OW" || v == "OF" || v == "SQ" || v == "UT" || v == "UN" || v == "OD" ||
           v == "OL" || v == "OV" || v == "SV" || v == "UV" || v == "UC" || v == "UR";
}
bool knownVr(std::string_view v) {
    static constexpr std::string_view kVrs[] = {
        "AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO", "LT", "PN", "SH", "SL", "SS", "ST",
        "TM", "UI", "UL", "US", "OB", "OW", "OF", "SQ", "UT", "UN", "OD", "OL", "OV", "SV", "UV", "UC", "UR"};
    return std::find(std::begin(kVrs), std::end(kVrs), v) != std::end(kVrs);
}

constexpr unsigned long long kUndefined = 0xffffffffULL;

// The VR (and, for US, the length: one value; for AT, at least one tag) that the attributes GDCM's
// image reader reads through gdcm::Attribute must have: it asserts on another VR. (0028,0009)
// Frame Increment Pointer and the (0018,1063) Frame Time it may point to are read for the spacing
// (ImageHelper::GetSpacingValue; the campaign's finding 10).
bool attributeFits(unsigned group, unsigned element, std::string_view vr, unsigned long long length) {
    struct Expected {
        unsigned group, element;
        const char* vr;
    };
    static constexpr Expected kExpected[] = {
        {0x0008, 0x0016, "UI"}, {0x0008, 0x0060, "CS"}, {0x0018, 0x0050, "DS"}, {0x0018, 0x0088, "DS"},
        {0x0018, 0x1063, "DS"}, {0x0028, 0x0009, "AT"}, {0x0020, 0x0032, "DS"}, {0x0020, 0x0037, "DS"},
        {0x0028, 0x0002, "US"}, {0x0028, 0x0004, "CS"}, {0x0028, 0x0006, "US"}, {0x0028, 0x0008, "IS"},
        {0x0028, 0x0010, "US"}, {0x0028, 0x0011, "US"}, {0x0028, 0x0030, "DS"}, {0x0028, 0x0034, "IS"},
        {0x0028, 0x0100, "US"}, {0x0028, 0x0101, "US"}, {0x0028, 0x0102, "US"}, {0x0028, 0x0103, "US"},
        {0x0028, 0x1050, "DS"}, {0x0028, 0x1051, "DS"}, {0x0028, 0x1052, "DS"}, {0x0028, 0x1053, "DS"},
        {0x0028, 0x1054, "LO"}, {0x0028, 0x2110, "CS"}, {0x0018, 0x1164, "DS"}, {0x0018, 0x2010, "DS"}};
    for (const Expected& e : kExpected)
        if (e.group == group && e.element == element)
            return vr == e.vr && (vr != "US" || length == 2) &&
                   (vr != "AT" || (length >= 4 && length % 4 == 0));
    return true;
}

// Overlay planes (groups 6000-601E, even) at the top level, as GDCM's image reader reads them
// (gdcm::Overlay::Update, DoOverlays): it asserts on an element of the group it does not know,
// on the VR of those it reads through gdcm::Attribute, on an OverlayCompressionCode other than
// NONE and an OverlayFormat other than RECT, and on more than 16 overlays; an overlay without its
// Overlay Data (kept in the pixel data's unused bits, retired since 2004) goes through asserting
// code that reads the pixel data. So an overlay group must hold only these elements, with these
// VRs (explicit VR) and lengths, and its (60xx,3000) data. `value` is the element's first bytes.
struct OverlayElement {
    unsigned element;
    const char* vr;            // nullptr: any (GDCM keeps the text or ignores it)
    unsigned long long length; // 0: any
};
constexpr OverlayElement kOverlayElements[] = {
    {0x0000, "UL", 4},    {0x0010, "US", 2},    {0x0011, "US", 2},    {0x0015, "IS", 0},
    {0x0022, nullptr, 0}, {0x0040, nullptr, 0}, {0x0045, nullptr, 0}, {0x0050, "SS", 4},
    {0x0051, "US", 2},    {0x0060, nullptr, 4}, {0x0100, "US", 2},    {0x0102, "US", 2},
    {0x0110, nullptr, 4}, {0x0200, "US", 2},    {0x1301, nullptr, 0}, {0x1302, nullptr, 0},
    {0x1303, nullptr, 0}, {0x1500, nullptr, 0}, {0x3000, nullptr, 0}};

bool overlayElementFits(unsigned group, unsigned element, std::string_view vr, unsigned long long length,
                        std::string_view value, std::string& why) {
    const std::string tag = "(" + hex4(group) + "," + hex4(element) + ")";
    if (group > 0x601e)
        return why = "an overlay group " + hex4(group) + " beyond 601E (at most 16 overlays, PS3.3 C.9.2)",
               false;
    const OverlayElement* known = nullptr;
    for (const OverlayElement& e : kOverlayElements)
        if (e.element == element) known = &e;
    if (!known) return why = "an overlay element " + tag + " that is not an Overlay Plane attribute", false;
    if (length == 0) return true; // GDCM skips an empty element
    if ((known->vr && !vr.empty() && vr != known->vr) || (known->length && length != known->length))
        return why = "an overlay element " + tag + " with the wrong value representation or size", false;
    if ((element == 0x0060 && value != "NONE") || (element == 0x0110 && value != "RECT"))
        return why = "an overlay element " + tag + " whose value is not " +
                     (element == 0x0060 ? "NONE" : "RECT"),
               false;
    return true;
}

// The top-level image attributes the pixel data's length must agree with (native pixel data:
// GDCM's raw codec asserts on a length that does not match Rows x Columns x ...).
struct ImageInfo {
    bool native = false; // an uncompressed transfer syntax
    bool rle = false;    // RLE Lossless (1.2.840.10008.1.2.5)
    unsigned long long rows = 0, columns = 0, bits = 0, samples = 1, frames = 1, stored = 0, highBit = 0;
    unsigned long long representation = 0; // PixelRepresentation: 0 unsigned, 1 two's complement
    std::string photometric;               // PhotometricInterpretation, trimmed (empty: absent)
    bool intercept = false, slope = false; // RescaleIntercept (0028,1052), RescaleSlope (0028,1053) seen
};

bool walkElements(FileBytes& f, unsigned long long& pos, unsigned long long end, Encoding enc, int depth,
                  bool untilItemEnd, std::string& why, ImageInfo* image = nullptr);

// An RLE Lossless frame's 64-byte header (PS3.5 G.3.1): 1 to 15 segments, one per byte of a
// sample, starting at offset 64, in increasing order inside the fragment. GDCM's RLE decoder
// reads the offsets unchecked (a garbage segment count read far outside the fragment), and it
// asserts on a frame of 0 bytes, on samples other than 1 or 3 and BitsAllocated other than 8, 16
// or 32, and on a segment whose runs decode past its Rows x Columns bytes (PS3.5 G.3.2): each
// segment is decoded here first (byte counts only).
bool rleFrameFits(FileBytes& f, unsigned long long pos, unsigned long long length, const ImageInfo& image,
                  std::string& why) {
    if (image.rows == 0 || image.columns == 0 || (image.samples != 1 && image.samples != 3) ||
        (image.bits != 8 && image.bits != 16 && image.bits != 32))
        return why = "an RLE image of " + std::to_string(image.rows) + " x " + std::to_string(image.columns) +
                     " pixels, " + std::to_string(image.samples) + " samples of " +
                     std::to_string(image.bits) +
                     " bits (RLE Lossless needs pixels, 1 or 3 samples, 8, 16 or 32 bits)",
               false;
    unsigned char h[64];
    if (length < 64 || !f.read(pos, sizeof h, h))
        return why = "an RLE frame shorter than its 64-byte header", false;
    const unsigned long long segments = word32(h, false);
    const unsigned long long expected = image.samples * (image.bits / 8);
    if (segments < 1 || segments > 15 || (expected != 0 && segments != expected))
        return why = "an RLE frame of " + std::to_string(segments) + " segments (its samples need " +
                     std::to_string(expected) + ", at most 15)",
               false;
    unsigned long long previous = 0;
    for (unsigned long long s = 0; s < segments; ++s) {
        const unsigned long long offset = word32(h + 4 + 4 * s, false);
        if ((s == 0 && offset != 64) || (s > 0 && offset <= previous) || offset >= length)
            return why = "an RLE frame whose segment offsets are not increasing inside it", false;
        previous = offset;
    }
    // Each segment's runs must give exactly Rows x Columns bytes from the fragment (as GDCM reads
    // them: from the segment's offset on, until that many bytes are out).
    std::vector<unsigned char> frame(static_cast<size_t>(length));
    if (!f.read(pos, frame.size(), frame.data()))
        return why = "an RLE frame runs past the end of the file", false;
    const unsigned long long need = image.rows * image.columns;
    for (unsigned long long s = 0; s < segments; ++s) {
        unsigned long long at = word32(h + 4 + 4 * s, false), out = 0;
        while (out < need && at < length) {
            const int control = int(static_cast<signed char>(frame[size_t(at++)]));
            if (control >= 0) { // control + 1 literal bytes
                out += unsigned(control) + 1;
                at += unsigned(control) + 1;
            } else if (control >= -127) { // the next byte, 1 - control times
                out += unsigned(1 - control);
                at += 1;
            } // -128: no operation
        }
        if (out != need) // a last run past the fragment's end GDCM tolerates (an encoder's off-by-one)
            return why = "RLE segment " + std::to_string(s + 1) + " decodes to " +
                         (out < need ? "fewer" : "more") +
                         " than its Rows x Columns = " + std::to_string(need) + " bytes",
                   false;
    }
    return true;
}

// The items of a sequence (or the fragments of encapsulated pixel data: `fragments`) from pos:
// to `end` for a defined length, else to the sequence delimiter. `rle`: the pixel data are RLE
// frames, one a fragment after the basic offset table.
bool walkItems(FileBytes& f, unsigned long long& pos, unsigned long long end, bool defined, Encoding enc,
               int depth, bool fragments, std::string& why, const ImageInfo* rle = nullptr) {
    bool offsetTable = true; // the first fragment
    const bool big = enc == Encoding::ExplicitBig;
    unsigned char b[8];
    while (defined ? pos < end : true) {
        if (!f.read(pos, 8, b)) return why = "a sequence runs past the end of the file", false;
        const unsigned group = word16(b, big), element = word16(b + 2, big);
        const unsigned long long length = word32(b + 4, big);
        pos += 8;
        if (group == 0xfffe && element == 0xe0dd && !defined) { // sequence delimiter
            // GDCM reads a delimiter's length as a fragment's and allocates it.
            if (length != 0) return why = "a sequence delimiter with a length", false;
            return true;
        }
        if (group != 0xfffe || element != 0xe000)
            return why = "a sequence holds something that is not an item", false;
        if (length == kUndefined) {
            if (fragments) return why = "a pixel data fragment of undefined length", false;
            if (!walkElements(f, pos, f.size, enc, depth + 1, true, why)) return false;
        } else {
            if (length > f.size - pos || (defined && length > end - pos))
                return why = "an item runs past the end of its sequence or the file", false;
            unsigned long long inner = pos;
            if (!fragments && !walkElements(f, inner, pos + length, enc, depth + 1, false, why)) return false;
            if (fragments && rle && !offsetTable && !rleFrameFits(f, pos, length, *rle, why)) return false;
            offsetTable = false;
            pos += length;
        }
    }
    return pos == end || (why = "an item runs past the end of its sequence", false);
}

// The data elements from pos to `end` (or, untilItemEnd, to an item delimiter): every length inside
// the file, every explicit VR a DICOM one, sequences and items nested properly (at most 16 deep).
bool walkElements(FileBytes& f, unsigned long long& pos, unsigned long long end, Encoding enc, int depth,
                  bool untilItemEnd, std::string& why, ImageInfo* image) {
    if (depth > 16) return why = "sequences nested more than 16 deep", false;
    const bool big = enc == Encoding::ExplicitBig;
    unsigned char b[12];
    long long previousTag = -1; // data elements in ascending tag order (PS3.5 7.1)
    // The overlay group being walked (top level; group 0: none): its rows, columns, frames and
    // the length of its (60xx,3000) data, checked when the group ends. GDCM unpacks the overlay
    // to a byte a pixel for Rows x Columns (the campaign's finding 15: 634 million pixels for
    // 2 bytes of data), so the data must be exactly the bits the plane needs.
    struct {
        unsigned group = 0;
        unsigned long long rows = 0, columns = 0, frames = 1, data = 0;
    } overlay;
    const auto overlayEnds = [&](std::string& why) {
        if (overlay.group == 0) return true;
        const std::string name = "an overlay (group " + hex4(overlay.group) + ")";
        const unsigned long long bits = overlay.rows * overlay.columns * overlay.frames,
                                 bytes = (bits + 7) / 8;
        if (overlay.data == 0)
            return why =
                       name +
                       " without its Overlay Data (60xx,3000): overlays in the pixel data are not supported",
                   false;
        if (bits == 0 || (overlay.data != bytes && overlay.data != bytes + (bytes & 1)))
            return why = name + " of " + std::to_string(overlay.rows) + " x " +
                         std::to_string(overlay.columns) + " x " + std::to_string(overlay.frames) +
                         " bits whose Overlay Data hold " + std::to_string(overlay.data) + " bytes",
                   false;
        overlay = {};
        return true;
    };
    while (pos < end) {
        if (!f.read(pos, 8, b)) return why = "a data element is cut short by the end of the file", false;
        const unsigned group = word16(b, big), element = word16(b + 2, big);
        if (group != 0xfffe && group != 0xfeff) {
            // GDCM keeps one of a repeated element, which need not be the one checked here.
            const long long tag = (long long)group << 16 | element;
            if (tag <= previousTag) return why = "data elements out of tag order or repeated", false;
            previousTag = tag;
        }
        if (group == 0xfffe || group == 0xfeff) {
            if (untilItemEnd && group == 0xfffe && element == 0xe00d) {
                if (word32(b + 4, big) != 0) return why = "an item delimiter with a length", false;
                return pos += 8, true;
            }
            return why = "an item or delimiter tag outside a sequence", false;
        }
        unsigned long long length = 0;
        std::string_view vr;
        size_t header = 8;
        if (enc == Encoding::ImplicitLittle) {
            length = word32(b + 4, false);
        } else {
            vr = std::string_view(reinterpret_cast<const char*>(b + 4), 2);
            if (!knownVr(vr))
                return why = "a data element whose value representation is not a DICOM one", false;
            if (longFormVr(vr)) {
                if (!f.read(pos, 12, b))
                    return why = "a data element is cut short by the end of the file", false;
                length = word32(b + 8, big);
                header = 12;
            } else {
                length = word16(b + 6, big);
            }
        }
        if (!vr.empty() && !attributeFits(group, element, vr, length))
            return why = "an image attribute with the wrong value representation or size", false;
        pos += header;
        // RescaleSlope, at any depth (enhanced images keep it in a functional group): GDCM's
        // GetRescaleInterceptSlopeValue asserts that it is not 0 (the campaign's finding 11), and a
        // value it cannot parse reads as 0.
        if (group == 0x0028 && element == 0x1053 && length != kUndefined) {
            char text[65] = {};
            if (length > 64 || !f.read(pos, size_t(length), reinterpret_cast<unsigned char*>(text)))
                return why = "a RescaleSlope (0028,1053) longer than a decimal string", false;
            std::string_view value(text, size_t(length));
            while (!value.empty() && value.back() == '\0')
                value.remove_suffix(1);
            value = trim(value.substr(0, value.find('\\')));
            double slope = 0;
            if (!parseDouble(value, slope) || !std::isfinite(slope) || slope == 0)
                return why = "RescaleSlope (0028,1053) is not a non-zero number", false;
        }
        // The pixel format, for native and encapsulated (undefined-length) pixel data alike: the
        // image attributes (group 0028) come before it in tag order.
        if (image && group == 0x7fe0 && element == 0x0010 &&
            (image->bits == 0 || image->bits % 8 != 0 || image->bits > 64 || image->stored > image->bits ||
             image->highBit >= image->bits || (image->stored != 0 && image->highBit + 1 != image->stored)))
            return why = "BitsAllocated " + std::to_string(image->bits) + ", BitsStored " +
                         std::to_string(image->stored) + ", HighBit " + std::to_string(image->highBit) +
                         ": need whole bytes of at most 64 bits holding the stored bits, HighBit one less "
                         "than BitsStored (PS3.3 C.7.6.3.1)",
                   false;
        // GDCM's codecs assert on a representation other than these two.
        if (image && group == 0x7fe0 && element == 0x0010 && image->representation > 1)
            return why = "PixelRepresentation " + std::to_string(image->representation) + " (0 or 1)", false;
        // GDCM's image reader takes a RecognitionCode (0008,0010), retired since ACR-NEMA, as the
        // mark of an ACR-NEMA file and asserts that it says so: "ACR-NEMA", "ACRNEMA" or "MIPS 2.0"
        // (PixmapReader::ReadImageInternal; the campaign's finding 13). It reads the value as text,
        // so a sequence there (no text to read) would crash it too.
        if (image && group == 0x0008 && element == 0x0010 && length != 0) {
            unsigned char text[8] = {};
            const std::string_view v(reinterpret_cast<const char*>(text), sizeof text);
            if (length == kUndefined || vr == "SQ" || length < sizeof text || length > end - pos ||
                !f.read(pos, sizeof text, text) ||
                !(v.starts_with("ACR-NEMA") || v.starts_with("ACRNEMA") || v.starts_with("MIPS 2.0")))
                return why = "a RecognitionCode (0008,0010) that is not an ACR-NEMA one (ACR-NEMA, ACRNEMA, "
                             "MIPS 2.0)",
                       false;
        }
        // Curves (groups 5000-50FF, even; retired since 2004): GDCM's image reader asserts on most
        // of what a malformed one can hold (an element it does not know, a VR, a group without its
        // curve data, which makes its count and its loop disagree). Not read here, so refused.
        if (image && group >= 0x5000 && group <= 0x50ff && group % 2 == 0)
            return why = "curve data (group " + hex4(group) + ", retired since 2004) are not supported",
                   false;
        if (image && group != overlay.group && !overlayEnds(why)) return false;
        if (image && group >= 0x6000 && group <= 0x60ff && group % 2 == 0) {
            overlay.group = group;
            unsigned char text[12] = {}; // the value's first bytes (all the checks below read)
            if (length == kUndefined || length > end - pos ||
                !f.read(pos, size_t(std::min<unsigned long long>(length, sizeof text)), text))
                return why = "an overlay element (" + hex4(group) + "," + hex4(element) +
                             ") of undefined length or past the end of the file",
                       false;
            const std::string_view value(reinterpret_cast<const char*>(text),
                                         size_t(std::min<unsigned long long>(length, sizeof text)));
            if (!overlayElementFits(group, element, vr, length,
                                    value.substr(0, std::min<size_t>(4, value.size())), why))
                return false;
            if (element == 0x0010 && length == 2) overlay.rows = word16(text, big);
            if (element == 0x0011 && length == 2) overlay.columns = word16(text, big);
            long long frames = 1;
            if (element == 0x0015 && length > 0) {
                std::string_view v = value;
                while (!v.empty() && v.back() == '\0')
                    v.remove_suffix(1);
                if (!parseInt(trim(v), frames) || frames < 1 || frames > 65535)
                    return why = "an overlay's NumberOfFramesInOverlay (" + hex4(group) +
                                 ",0015) that is not a count of frames",
                           false;
                overlay.frames = (unsigned long long)frames;
            }
            if (element == 0x3000) overlay.data = length;
        }
        // The PixelMeasuresSequence and the PixelValueTransformationSequence of an enhanced
        // image's functional groups, at any depth: GDCM's spacing and rescale helpers take their
        // first item and assert that there is one (ImageHelper::GetSpacingValueFromSequence,
        // GetInterceptSlopeValueFromSequence).
        if (group == 0x0028 && (element == 0x9110 || element == 0x9145)) {
            unsigned char d[4] = {};
            const bool empty = length == 0 || (length == kUndefined && f.read(pos, 4, d) &&
                                               word16(d, big) == 0xfffe && word16(d + 2, big) == 0xe0dd);
            if (empty || (!vr.empty() && vr != "SQ"))
                return why =
                           std::string(element == 0x9110 ? "a PixelMeasuresSequence (0028,9110)"
                                                         : "a PixelValueTransformationSequence (0028,9145)") +
                           " that is not a sequence of at least one item",
                       false;
        }
        // GDCM reads an icon's segmented palette lookup table with `assert(0 && "Please report
        // this image")` (DoIconImage); top-level palette images are refused below, nested ones
        // matter only in an icon.
        if (depth > 0 && group == 0x0028 && element >= 0x1221 && element <= 0x1223)
            return why = "a segmented palette lookup table (0028," + hex4(element) + ") in a nested data set",
                   false;
        if (length == kUndefined) {
            // Undefined-length UN is a sequence in implicit VR (CP-246); OB / OW only as encapsulated
            // pixel data (GDCM asserts that any other undefined-length element is UN).
            const bool fragments = (vr == "OB" || vr == "OW") && group == 0x7fe0 && element == 0x0010;
            if (enc != Encoding::ImplicitLittle && vr != "SQ" && vr != "UN" && !fragments)
                return why = "a data element of undefined length that is neither a sequence nor pixel data",
                       false;
            if (!walkItems(f, pos, f.size, false, vr == "UN" ? Encoding::ImplicitLittle : enc, depth,
                           fragments, why, fragments && image && image->rle ? image : nullptr))
                return false;
            continue;
        }
        if (length > end - pos || length > f.size - pos)
            return why = "a data element runs past the end of the file", false;
        if (image && group == 0x0028) {
            unsigned char v[12] = {};
            const size_t n = size_t(std::min<unsigned long long>(length, sizeof(v)));
            if (!f.read(pos, n, v)) return why = "a data element runs past the end of the file", false;
            const unsigned long long us = length == 2 ? word16(v, big) : 0;
            if (element == 0x0010) image->rows = us;
            if (element == 0x0011) image->columns = us;
            if (element == 0x0100) image->bits = us;
            if (element == 0x0002) image->samples = us;
            if (element == 0x0101) image->stored = us;
            if (element == 0x0102) image->highBit = us;
            if (element == 0x0103) image->representation = us;
            if (element == 0x1052) image->intercept = true;
            if (element == 0x1053) image->slope = true;
            if (element == 0x0004) {
                unsigned char text[16] = {};
                const size_t m = size_t(std::min<unsigned long long>(length, sizeof(text)));
                if (!f.read(pos, m, text)) return why = "a data element runs past the end of the file", false;
                std::string_view value(reinterpret_cast<const char*>(text), m);
                while (!value.empty() && value.back() == '\0') // padding of a value of odd length
                    value.remove_suffix(1);
                image->photometric = std::string(trim(value)) + (length > sizeof(text) ? "..." : "");
                for (char& c : image->photometric) // into the message as printable text
                    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f)
                        c = '?';
                // Grey-scale only (the reader's one sample per pixel). GDCM asserts on a PALETTE
                // COLOR image without its lookup tables (before it looks for pixel data at all),
                // and on an interpretation it does not know.
                if (image->photometric != "MONOCHROME1" && image->photometric != "MONOCHROME2")
                    return why = "PhotometricInterpretation '" + image->photometric +
                                 "': only grey-scale images (MONOCHROME1, MONOCHROME2) are supported",
                           false;
            }
            long long frames = 1;
            if (element == 0x0008 &&
                parseInt(trim(std::string_view(reinterpret_cast<const char*>(v), n)), frames) && frames > 0)
                image->frames = (unsigned long long)frames;
        }
        if (image && image->native && group == 0x7fe0 && element == 0x0010) {
            const unsigned long long expected =
                image->rows * image->columns * image->samples * image->frames * (image->bits / 8);
            if (length != expected && length != expected + (expected & 1))
                return why = "the pixel data hold " + std::to_string(length) + " bytes, not the " +
                             std::to_string(expected) + " its Rows, Columns and BitsAllocated need",
                       false;
        }
        if (vr == "SQ") {
            unsigned long long inner = pos;
            if (!walkItems(f, inner, pos + length, true, enc, depth, false, why)) return false;
        }
        pos += length;
    }
    if (untilItemEnd) return why = "an item of undefined length without its delimiter", false;
    return !image || overlayEnds(why);
}

// Debian's GDCM keeps its assertions, and corrupt files abort the process inside gdcm::Reader:
// some corrupt file meta groups (0002), and a data set cut short or otherwise malformed (the
// reader's fallback for an explicit VR parse error seeks in a stream already at its end and
// asserts). Files reach GDCM only when they have the "DICM" marker after the 128-byte preamble,
// a well-formed meta group (explicit VR little endian, lengths inside the file) naming the
// transfer syntax, and -- for the syntaxes whose data set is not deflated -- a data set whose
// elements, sequences and items are well formed to the end of the file. Anything else is not
// read as DICOM. `why` says what is wrong.
bool plausibleDicomFile(const std::string& file, std::string& why) {
    FileBytes f;
    f.in.open(file, std::ios::binary);
    if (!f.in) return why = "cannot open", false;
    f.in.seekg(0, std::ios::end);
    f.size = (unsigned long long)std::max<std::streamoff>(0, f.in.tellg());
    std::vector<unsigned char> head(size_t(std::min<unsigned long long>(f.size, 64 * 1024)));
    f.in.seekg(0);
    f.in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    head.resize(size_t(f.in.gcount()));
    if (head.size() < 132 || std::memcmp(head.data() + 128, "DICM", 4) != 0)
        return why = "no DICM marker after the 128-byte preamble", false;
    size_t pos = 132;
    int elements = 0;
    std::string syntax;
    unsigned long long metaEnd = 0; // from the group length (0002,0000), where present
    while (true) {
        if (pos + 8 > head.size()) return why = "corrupt file meta information (cut short)", false;
        const unsigned group = head[pos] | unsigned(head[pos + 1]) << 8;
        if (group != 0x0002) break;
        const unsigned element = head[pos + 2] | unsigned(head[pos + 3]) << 8;
        const std::string_view v(reinterpret_cast<const char*>(&head[pos + 4]), 2);
        if (!knownVr(v))
            return why = "corrupt file meta information (a value representation that is not a DICOM one)",
                   false;
        // The meta group's elements have fixed VRs (PS3.10 7.1); GDCM asserts on a sequence there.
        static constexpr std::pair<unsigned, std::string_view> kMetaVr[] = {
            {0x0000, "UL"}, {0x0001, "OB"}, {0x0002, "UI"}, {0x0003, "UI"}, {0x0010, "UI"}, {0x0012, "UI"},
            {0x0013, "SH"}, {0x0016, "AE"}, {0x0017, "AE"}, {0x0018, "AE"}, {0x0100, "UI"}, {0x0102, "OB"}};
        for (const auto& [tag, metaVr] : kMetaVr)
            if (tag == element && v != metaVr)
                return why = "corrupt file meta information (element (0002," + hex4(element) + ") is " +
                             std::string(v) + ", not " + std::string(metaVr) + ")",
                       false;
        if (v == "SQ") return why = "corrupt file meta information (a sequence in the meta group)", false;
        unsigned long long length = 0;
        size_t header = 8;
        if (longFormVr(v)) {
            if (pos + 12 > head.size()) return why = "corrupt file meta information (cut short)", false;
            length = word32(&head[pos + 8], false);
            header = 12;
        } else {
            length = word16(&head[pos + 6], false);
        }
        if (length == kUndefined || pos + header + length > head.size())
            return why = "corrupt file meta information (an element runs past the header)", false;
        if (element == 0x0000 && length == 4) metaEnd = pos + 12 + word32(&head[pos + 8], false);
        if (element == 0x0010)
            syntax = std::string(
                trim(std::string_view(reinterpret_cast<const char*>(&head[pos + header]), size_t(length))));
        pos += header + size_t(length);
        ++elements;
    }
    if (elements == 0) return why = "no file meta information (group 0002)", false;
    if (metaEnd != 0 && metaEnd != pos)
        return why = "corrupt file meta information (its group length does not match its elements)", false;
    while (!syntax.empty() && syntax.back() == '\0')
        syntax.pop_back();
    if (syntax.empty()) return why = "no transfer syntax (0002,0010) in the file meta information", false;
    if (syntax == "1.2.840.10008.1.2.1.99") return true; // deflated: GDCM inflates and reads it
    const Encoding enc = syntax == "1.2.840.10008.1.2"     ? Encoding::ImplicitLittle
                         : syntax == "1.2.840.10008.1.2.2" ? Encoding::ExplicitBig
                                                           : Encoding::ExplicitLittle;
    unsigned long long at = pos;
    ImageInfo image;
    image.native = enc != Encoding::ExplicitLittle || syntax == "1.2.840.10008.1.2.1";
    image.rle = syntax == "1.2.840.10008.1.2.5";
    if (!walkElements(f, at, f.size, enc, 0, false, why, &image))
        return why = "malformed data set: " + why, false;
    // GDCM's rescale for MR images reads a missing slope beside an intercept as 0 and asserts that
    // it is not (the campaign's finding 11); DICOM requires the two together (PS3.3 C.7.6.16.2.9).
    if (image.intercept && !image.slope)
        return why =
                   "malformed data set: a RescaleIntercept (0028,1052) without its RescaleSlope (0028,1053)",
               false;
    return true;
}

// [SECTION] GDCM's part of the load, in a child process or in this one
//
// Everything that calls into GDCM -- the header scan of every file and the decode of every slice --
// runs in a forked child (ChildProcess.h) unless EIGENPACK_DICOM_IN_PROCESS=1: the structural check
// above refuses the corrupt files fuzzing found, but GDCM has more assertions (and decoders) than
// a check can mirror, and a crash there would take the studio or the CLI with it. The child sends
// its results through a pipe in the records below; the parent reads only what it expects (the
// scan: 8 values of at most kMaxScanValue bytes per file; the decode: Rows x Columns pixels of at
// most 8 bytes per slice, or a message of at most kMaxProblem bytes), so a child that dies or lies
// gives an Error naming the file, never an allocation the input cannot justify. Both paths run the
// same functions (scanFile, decodeSlice, storeSlice): the volumes are the same bit for bit.

// The attributes the first pass reads of every file (gdcm::Scanner stops before the pixel data).
const gdcm::Tag kScanTags[] = {kSeriesUid, kPosition,     kOrientation, kRows,
                               kColumns,   kPixelSpacing, kSamples,     kFrames};
constexpr size_t kScanTagCount = std::size(kScanTags);
// None of these attributes is legitimately this long (a UID is at most 64 bytes, 6 DS values 101);
// longer values are cut here, in both paths.
constexpr size_t kMaxScanValue = 1024;
constexpr uint32_t kNoValue = 0xffffffffu;
constexpr size_t kMaxProblem = 4096;
constexpr int kChildTimeoutMs = 60000; // no byte from the child for this long, per file or slice

struct ScannedFile {
    bool read = false; // GDCM read its header
    std::array<std::optional<std::string>, kScanTagCount> values;
    const char* get(const gdcm::Tag& t) const {
        for (size_t i = 0; i < kScanTagCount; ++i)
            if (kScanTags[i] == t) return values[i] ? values[i]->c_str() : nullptr;
        return nullptr;
    }
};

// One file's header through GDCM; false when the scanner refuses to run.
bool scanFile(const std::string& file, ScannedFile& out) {
    gdcm::Scanner scanner;
    for (const gdcm::Tag& t : kScanTags)
        scanner.AddTag(t);
    if (!scanner.Scan(std::vector<std::string>{file})) return false;
    out.read = scanner.IsKey(file.c_str());
    for (size_t i = 0; i < kScanTagCount; ++i)
        if (const char* v = out.read ? scanner.GetValue(file.c_str(), kScanTags[i]) : nullptr)
            out.values[i] = std::string(v, strnlen(v, kMaxScanValue));
    return true;
}

enum class PixelType : uint32_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64, Count };
constexpr size_t kPixelBytes[] = {1, 1, 2, 2, 4, 4, 4, 8};

struct DecodedSlice {
    std::string problem; // non-empty: the slice is refused, Error(file, problem)
    PixelType type = PixelType::UInt8;
    double slope = 1, intercept = 0;
    std::vector<char> pixels; // Rows x Columns x kPixelBytes[type] bytes, native byte order
};

std::atomic<bool> gSkipStructureCheck{false}; // dicomio::testing: hand GDCM unchecked files

// Whether GDCM's image reader will settle on an image storage class for the parsed file. It takes
// the file meta's Media Storage SOP Class (0002,0002), else the data set's SOP Class (0008,0016),
// else its own guess from the whole file, and asserts that the class its last resort settles on is
// an image one (gdcm::PixmapReader::ReadImageInternal; the campaign's finding 12: an unknown meta
// class and a data set naming Siemens' CSA Non-Image Storage). A class GDCM knows as not an image
// (a structured report, a DICOMDIR, spectroscopy, ...) is refused here, before it reads the image.
bool imageStorageClass(const gdcm::File& file, std::string& why) {
    using MS = gdcm::MediaStorage;
    const MS::MSType meta = file.GetHeader().GetMediaStorage();
    if (MS::IsImage(meta)) return true;
    const MS::MSType data = file.GetDataSet().GetMediaStorage();
    if (data != MS::MS_END && MS::IsImage(data)) return true;
    MS guessed;
    guessed.SetFromFile(file);
    if (MS::IsImage(guessed)) return true;
    const MS::MSType named = meta != MS::MS_END ? meta : data != MS::MS_END ? data : MS::MSType(guessed);
    const char* uid = named != MS::MS_END ? MS::GetMSString(named) : nullptr;
    if (!uid)
        return why = "not an image: neither its file meta (0002,0002) nor its SOP Class UID (0008,0016) "
                     "names an image storage class",
               false;
    gdcm::UIDs names;
    const std::string name =
        names.SetFromUID(uid) && names.GetName() ? std::string(names.GetName()) + ", " : "";
    return why = "not an image: its SOP class (" + name + uid + ") is not an image storage class", false;
}

// One slice through GDCM: read, checked against the series' size, decoded.
void decodeSlice(const std::string& f, long long cols, long long rows, DecodedSlice& out) {
    out.problem.clear();
    const size_t perSlice = size_t(cols) * size_t(rows);
    if (!gSkipStructureCheck.load()) { // a parse of its own first: the image reader asserts
        gdcm::Reader parse;
        parse.SetFileName(f.c_str());
        if (!parse.Read()) return void(out.problem = "GDCM cannot read this DICOM slice");
        if (std::string why; !imageStorageClass(parse.GetFile(), why)) return void(out.problem = why);
    }
    gdcm::ImageReader reader;
    reader.SetFileName(f.c_str());
    if (!reader.Read()) return void(out.problem = "GDCM cannot read this DICOM slice");
    const gdcm::Image& image = reader.GetImage();
    const gdcm::PixelFormat& pf = image.GetPixelFormat();
    if (image.GetDimension(0) != unsigned(cols) || image.GetDimension(1) != unsigned(rows))
        return void(out.problem = "DICOM pixel data size differs from its Rows / Columns");
    if (pf.GetSamplesPerPixel() != 1)
        return void(out.problem = "DICOM image has " + std::to_string(pf.GetSamplesPerPixel()) +
                                  " samples per pixel: only grey-scale is supported");
    const unsigned long length = image.GetBufferLength();
    const size_t bytes = pf.GetPixelSize();
    if (bytes == 0 || length != perSlice * bytes)
        return void(out.problem = "DICOM pixel data of " + std::to_string(length) + " bytes do not match " +
                                  std::to_string(cols) + "x" + std::to_string(rows) + " pixels of " +
                                  std::to_string(pf.GetBitsAllocated()) + " bits");
    switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
        out.type = PixelType::UInt8;
        break;
    case gdcm::PixelFormat::INT8:
        out.type = PixelType::Int8;
        break;
    case gdcm::PixelFormat::UINT16:
        out.type = PixelType::UInt16;
        break;
    case gdcm::PixelFormat::INT16:
        out.type = PixelType::Int16;
        break;
    case gdcm::PixelFormat::UINT32:
        out.type = PixelType::UInt32;
        break;
    case gdcm::PixelFormat::INT32:
        out.type = PixelType::Int32;
        break;
    case gdcm::PixelFormat::FLOAT32:
        out.type = PixelType::Float32;
        break;
    case gdcm::PixelFormat::FLOAT64:
        out.type = PixelType::Float64;
        break;
    default:
        return void(out.problem =
                        std::string("unsupported DICOM pixel format ") + pf.GetScalarTypeAsString());
    }
    if (kPixelBytes[size_t(out.type)] != bytes)
        return void(out.problem = std::string("unsupported DICOM pixel format ") +
                                  pf.GetScalarTypeAsString() + " in " + std::to_string(bytes) + " bytes");
    out.pixels.resize(length);
    if (!image.GetBuffer(out.pixels.data())) {
        const char* uid = reader.GetFile().GetHeader().GetDataSetTransferSyntax().GetString();
        gdcm::UIDs names;
        std::string syntax = uid ? uid : "?";
        if (uid && names.SetFromUID(uid) && names.GetName())
            syntax = std::string(names.GetName()) + ", " + uid;
        return void(out.problem = "cannot decode the DICOM pixel data (transfer syntax " + syntax +
                                  "): GDCM has no working codec for it here, or the data are corrupt");
    }
    out.slope = image.GetSlope();
    out.intercept = image.GetIntercept();
}

// A decoded slice into its place in the volume (floats), rescaled.
void storeSlice(const DecodedSlice& s, size_t perSlice, float* dst, VoxelType& sourceType, bool& rescaled) {
    const auto* src = reinterpret_cast<const unsigned char*>(s.pixels.data());
    const bool swap = false; // GDCM returns native byte order
    switch (s.type) {
    case PixelType::UInt8:
        decodeAs<uint8_t>(src, perSlice, swap, dst), sourceType = VoxelType::UInt8;
        break;
    case PixelType::Int8:
        decodeAs<int8_t>(src, perSlice, swap, dst);
        break;
    case PixelType::UInt16:
        decodeAs<uint16_t>(src, perSlice, swap, dst), sourceType = VoxelType::UInt16;
        break;
    case PixelType::Int16:
        decodeAs<int16_t>(src, perSlice, swap, dst), sourceType = VoxelType::Int16;
        break;
    case PixelType::UInt32:
        decodeAs<uint32_t>(src, perSlice, swap, dst);
        break;
    case PixelType::Int32:
        decodeAs<int32_t>(src, perSlice, swap, dst);
        break;
    case PixelType::Float32:
        decodeAs<float>(src, perSlice, swap, dst);
        break;
    case PixelType::Float64:
        decodeAs<double>(src, perSlice, swap, dst);
        break;
    case PixelType::Count:
        break;
    }
    if (std::isfinite(s.slope) && std::isfinite(s.intercept) && (s.slope != 1 || s.intercept != 0)) {
        rescaled = true;
        for (size_t i = 0; i < perSlice; ++i)
            dst[i] = float(double(dst[i]) * s.slope + s.intercept);
    }
}

// The decode child's record of one slice, followed by problemBytes of message or by the pixels.
struct SliceRecord {
    uint32_t problemBytes = 0;
    uint32_t type = 0; // a PixelType
    double slope = 1, intercept = 0;
};

// Test hooks (DicomIoDetail.h).
std::atomic<int> gDecodeMode{int(dicomio::testing::Decode::FromEnvironment)};
std::atomic<int> gFaultKind{int(dicomio::testing::ChildFault::None)};
std::atomic<bool> gFaultInScan{false};
std::atomic<size_t> gFaultIndex{0};
std::atomic<int> gTimeoutMs{0};

bool decodeInProcess() {
    using dicomio::testing::Decode;
    const auto mode = Decode(gDecodeMode.load());
    if (mode != Decode::FromEnvironment) return mode == Decode::InProcess;
    static const bool fromEnvironment = [] {
        const char* v = std::getenv("EIGENPACK_DICOM_IN_PROCESS");
        return v && *v && std::string_view(v) != "0";
    }();
    return fromEnvironment;
}

int childTimeoutMs() {
    const int t = gTimeoutMs.load();
    return t > 0 ? t : kChildTimeoutMs;
}

// In the child, before item `index` of the scan or the decode: the test's fault, if any. Faults
// that write (CutShort, Oversized) return true when they have replaced the item's record.
bool injectFault(bool scan, size_t index, int fd) {
    using dicomio::testing::ChildFault;
    const auto kind = ChildFault(gFaultKind.load());
    if (kind == ChildFault::None || gFaultInScan.load() != scan || gFaultIndex.load() != index) return false;
    switch (kind) {
    case ChildFault::Abort: // as a failed assertion does
        std::fprintf(stderr, "test: DicomIo.cpp: injectFault: Assertion `fault' failed.\n");
        std::abort();
    case ChildFault::Segfault:
        std::raise(SIGSEGV);
        break;
    case ChildFault::ExitNonZero:
        _exit(3);
    case ChildFault::Hang:
        for (;;)
            pause();
    case ChildFault::CutShort: {
        const char half[3] = {2, 0, 0}; // a record's first bytes
        detail::writeAll(fd, half, sizeof half);
        _exit(0);
    }
    case ChildFault::Oversized: {
        // A record claiming 4 GiB - 2: a value (scan) or a message (decode).
        const unsigned char status = 2;
        const uint32_t huge = 0xfffffffeu;
        const SliceRecord record{huge, 0, 1, 0};
        if (scan) detail::writeAll(fd, &status, 1), detail::writeAll(fd, &huge, sizeof huge);
        if (!scan) detail::writeAll(fd, &record, sizeof record);
        return true;
    }
    case ChildFault::None:
        break;
    }
    return false;
}

// "the DICOM decoder (GDCM) crashed on this slice (signal 6, SIGABRT; it printed "...")"
std::string childFailure(const detail::ChildProcess::Exit& e, const std::string& during) {
    std::string text = "the DICOM decoder (GDCM) " + std::string(e.signaled ? "crashed " : "failed ") +
                       during + " (" + detail::ChildProcess::describe(e);
    if (!e.lastLine.empty()) text += "; it printed \"" + e.lastLine + "\"";
    return text + ")";
}

std::string seconds(int ms) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", ms / 1000.0);
    return text;
}

// What the parent says when the child stops answering about `file`: it died, timed out or sent
// something other than what was asked.
[[noreturn]] void childGone(detail::ChildProcess& child, detail::ChildProcess::ReadResult r,
                            const std::string& file, const std::string& during) {
    if (r == detail::ChildProcess::ReadResult::TimedOut) {
        child.wait(true);
        throw Error(file, "the DICOM decoder (GDCM) made no progress for " + seconds(childTimeoutMs()) +
                              " s " + during + " (stopped)");
    }
    const detail::ChildProcess::Exit e = child.wait();
    if (e.signaled || e.code != 0) throw Error(file, childFailure(e, during));
    throw Error(file, "the DICOM decoder process ended " + during + " without its result (" +
                          detail::ChildProcess::describe(e) + ")");
}

void checkChildEnd(detail::ChildProcess& child, const fs::path& where, const std::string& after) {
    const detail::ChildProcess::Exit e = child.wait();
    if (e.signaled || e.code != 0) throw Error(where, childFailure(e, after));
}

// GDCM's two passes of one load, in one child process (or, EIGENPACK_DICOM_IN_PROCESS=1, in this
// one): scan() reads the header of every file, decode() the slices the parent then picked, in
// position order. Between the two the child waits for the parent's pick (a DecodeRequest and the
// files' indices): one fork per load.
struct DecodeRequest {
    uint64_t count = 0; // slices, then as many uint64 indices into the files
    int64_t cols = 0, rows = 0;
};

class GdcmPasses {
  public:
    GdcmPasses(std::vector<std::string> files, fs::path folder)
        : mFiles(std::move(files)), mFolder(std::move(folder)), mInProcess(decodeInProcess()) {}

    // Error(folder) when GDCM's scanner refuses to run.
    std::vector<ScannedFile> scan();
    // The slices mFiles[order[z]], z = 0.., into values (cols x rows floats each).
    void decode(const std::vector<size_t>& order, long long cols, long long rows, std::vector<float>& values,
                VoxelType& sourceType, bool& rescaled, const fs::path& where);

  private:
    static void childWork(const std::vector<std::string>& files, int in, int out);

    std::vector<std::string> mFiles;
    fs::path mFolder;
    bool mInProcess;
    std::unique_ptr<detail::ChildProcess> mChild; // from scan() to decode()
};

// The child: scan records, then -- once the parent asks -- slice records. Returns (exit 0) when
// the parent no longer reads or asks for nothing more.
void GdcmPasses::childWork(const std::vector<std::string>& files, int in, int out) {
    // Scan record per file: a status byte (0 the scanner refused, 1 not read, 2 read), then per
    // tag a 32-bit length (kNoValue: absent) and the value's bytes.
    for (size_t i = 0; i < files.size(); ++i) {
        if (injectFault(true, i, out)) continue;
        ScannedFile s;
        const unsigned char status = !scanFile(files[i], s) ? 0 : s.read ? 2 : 1;
        if (!detail::writeAll(out, &status, 1)) return;
        for (const std::optional<std::string>& v : s.values) {
            const uint32_t n = v ? uint32_t(v->size()) : kNoValue;
            if (!detail::writeAll(out, &n, sizeof n) || (v && !detail::writeAll(out, v->data(), n))) return;
        }
        if (status == 0) return;
    }
    injectFault(true, files.size(), out); // between the passes
    DecodeRequest request;
    if (!detail::readAll(in, &request, sizeof request) || request.count > files.size() || request.cols < 1 ||
        request.rows < 1 || request.cols > kMaxVolumeDim || request.rows > kMaxVolumeDim)
        return;
    std::vector<uint64_t> order(size_t(request.count));
    if (!detail::readAll(in, order.data(), order.size() * sizeof(uint64_t))) return;
    // Slice record per slice: a SliceRecord, then the message (problemBytes > 0) or the pixels.
    DecodedSlice d;
    for (size_t z = 0; z < order.size(); ++z) {
        if (order[z] >= files.size() || injectFault(false, z, out)) return;
        decodeSlice(files[size_t(order[z])], request.cols, request.rows, d);
        if (d.problem.size() > kMaxProblem) d.problem.resize(kMaxProblem);
        const SliceRecord r{uint32_t(d.problem.size()), uint32_t(d.type), d.slope, d.intercept};
        if (!detail::writeAll(out, &r, sizeof r)) return;
        if (!d.problem.empty()) return void(detail::writeAll(out, d.problem.data(), d.problem.size()));
        if (!detail::writeAll(out, d.pixels.data(), d.pixels.size())) return;
    }
}

std::vector<ScannedFile> GdcmPasses::scan() {
    std::vector<ScannedFile> out(mFiles.size());
    if (mFiles.empty()) return out; // no child for nothing
    if (mInProcess) {
        for (size_t i = 0; i < mFiles.size(); ++i)
            if (!scanFile(mFiles[i], out[i])) throw Error(mFolder, "cannot scan the DICOM folder");
        return out;
    }
    try {
        const std::vector<std::string>& files = mFiles;
        mChild = std::make_unique<detail::ChildProcess>([&files](int in, int o) { childWork(files, in, o); });
    } catch (const std::runtime_error& e) {
        throw Error(mFolder, std::string("cannot start the DICOM decoder process: ") + e.what());
    }
    detail::ChildProcess& child = *mChild;
    const std::string during = "while reading this file's header";
    for (size_t i = 0; i < mFiles.size(); ++i) {
        const std::string& f = mFiles[i];
        unsigned char status = 0;
        if (auto r = child.read(&status, 1, childTimeoutMs()); r != detail::ChildProcess::ReadResult::Ok)
            childGone(child, r, f, during);
        if (status > 2) throw Error(f, "the DICOM decoder process sent a malformed header record");
        for (std::optional<std::string>& v : out[i].values) {
            uint32_t n = 0;
            if (auto r = child.read(&n, sizeof n, childTimeoutMs());
                r != detail::ChildProcess::ReadResult::Ok)
                childGone(child, r, f, during);
            if (n == kNoValue) continue;
            if (n > kMaxScanValue)
                throw Error(f, "the DICOM decoder process sent a header value of " + std::to_string(n) +
                                   " bytes (at most " + std::to_string(kMaxScanValue) + ")");
            v.emplace(size_t(n), '\0');
            if (auto r = child.read(v->data(), n, childTimeoutMs());
                r != detail::ChildProcess::ReadResult::Ok)
                childGone(child, r, f, during);
        }
        if (status == 0) throw Error(mFolder, "cannot scan the DICOM folder");
        out[i].read = status == 2;
    }
    return out;
}

void GdcmPasses::decode(const std::vector<size_t>& order, long long cols, long long rows,
                        std::vector<float>& values, VoxelType& sourceType, bool& rescaled,
                        const fs::path& where) {
    const size_t perSlice = size_t(cols) * size_t(rows);
    DecodedSlice s;
    if (mInProcess) {
        values.assign(perSlice * order.size(), 0.0f);
        for (size_t z = 0; z < order.size(); ++z) {
            decodeSlice(mFiles[order[z]], cols, rows, s);
            if (!s.problem.empty()) throw Error(mFiles[order[z]], s.problem);
            storeSlice(s, perSlice, values.data() + z * perSlice, sourceType, rescaled);
        }
        return;
    }
    if (!mChild || order.empty()) throw Error(where, "no DICOM slices to decode");
    detail::ChildProcess& child = *mChild;
    const DecodeRequest request{order.size(), cols, rows};
    std::vector<uint64_t> indices(order.begin(), order.end());
    const std::string& first = mFiles[order.front()];
    if (!child.write(&request, sizeof request) ||
        !child.write(indices.data(), indices.size() * sizeof(uint64_t)))
        childGone(child, detail::ChildProcess::ReadResult::Ended, first, "on this slice");
    // Allocated after the fork: memory the parent writes while the child lives costs a copy-on-write
    // fault per page if it existed at the fork (a 64 MiB volume: about 10 times the decode itself).
    values.assign(perSlice * order.size(), 0.0f);
    const std::string during = "on this slice";
    for (size_t z = 0; z < order.size(); ++z) {
        const std::string& f = mFiles[order[z]];
        SliceRecord r;
        if (auto got = child.read(&r, sizeof r, childTimeoutMs());
            got != detail::ChildProcess::ReadResult::Ok)
            childGone(child, got, f, during);
        if (r.problemBytes > 0) {
            if (r.problemBytes > kMaxProblem)
                throw Error(f, "the DICOM decoder process sent a message of " +
                                   std::to_string(r.problemBytes) + " bytes (at most " +
                                   std::to_string(kMaxProblem) + ")");
            std::string problem(r.problemBytes, '\0');
            if (auto got = child.read(problem.data(), problem.size(), childTimeoutMs());
                got != detail::ChildProcess::ReadResult::Ok)
                childGone(child, got, f, during);
            throw Error(f, problem);
        }
        if (r.type >= uint32_t(PixelType::Count))
            throw Error(f, "the DICOM decoder process sent a malformed slice record");
        s.type = PixelType(r.type);
        s.slope = r.slope;
        s.intercept = r.intercept;
        // What Rows x Columns justify, at most 8 bytes a pixel.
        s.pixels.resize(perSlice * kPixelBytes[r.type]);
        if (auto got = child.read(s.pixels.data(), s.pixels.size(), childTimeoutMs());
            got != detail::ChildProcess::ReadResult::Ok)
            childGone(child, got, f, during);
        storeSlice(s, perSlice, values.data() + z * perSlice, sourceType, rescaled);
    }
    checkChildEnd(child, where, "after decoding the slices");
}

} // namespace

namespace dicomio::testing {
void setDecode(Decode decode) {
    gDecodeMode = int(decode);
}
void setChildFault(ChildFault fault, bool inScan, size_t index) {
    gFaultInScan = inScan;
    gFaultIndex = index;
    gFaultKind = int(fault);
}
void setChildTimeoutMs(int ms) {
    gTimeoutMs = ms;
}
void setSkipStructureCheck(bool skip) {
    gSkipStructureCheck = skip;
}
} // namespace dicomio::testing

// The volume the slices' Rows and Columns ask for must be one their files can hold: at most
// kDecodedBytesPerFileByte decoded float bytes per byte of the slice files, plus
// kDecodedAllowance. Native pixel data take at least their bytes, RLE one byte per 64 decoded at
// best and deflate about 1 per 1000; only the JPEG family compresses further, and a real series of
// 1024 to 1 is small anyway. Checked before the volume is allocated (the decode allocates it
// whole), so a small file claiming Rows x Columns of 30000 x 30000 is an error, not gigabytes
// (the DICOM fuzzer's out-of-memory finding 9, docs/reliability.md).
constexpr unsigned long long kDecodedBytesPerFileByte = 1024;
constexpr unsigned long long kDecodedAllowance = 64ull << 20;

template <class Slices>
void checkDecodedSize(const Slices& slices, long long cols, long long rows, const fs::path& where) {
    unsigned long long fileBytes = 0;
    for (const auto& sl : slices) {
        std::error_code ec;
        const auto n = fs::file_size(sl.file, ec);
        if (!ec) fileBytes += n;
    }
    const unsigned long long decoded =
        4ull * (unsigned long long)cols * (unsigned long long)rows * slices.size();
    if (decoded > kDecodedBytesPerFileByte * fileBytes + kDecodedAllowance)
        throw Error(where, "the DICOM slices claim " + std::to_string(cols) + " x " + std::to_string(rows) +
                               " pixels each (" + std::to_string(slices.size()) + " slices, " +
                               std::to_string(decoded >> 20) + " MiB as floats) but their files hold only " +
                               std::to_string(fileBytes) +
                               " bytes: Rows / Columns do not match the pixel data");
}

Volume loadDicomSeries(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "DICOM folder or file does not exist");
    // GDCM prints its warnings to stderr; the problems that matter come back as Error.
    gdcm::Trace::WarningOff();
    gdcm::Trace::DebugOff();
    const bool isFolder = fs::is_directory(path, ec);
    const fs::path folder = isFolder ? path : path.parent_path().empty() ? fs::path(".") : path.parent_path();

    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (entry.is_regular_file(ec)) files.push_back(entry.path().string());
    if (ec) throw Error(folder, "cannot list the DICOM folder: " + ec.message());
    std::sort(files.begin(), files.end());
    std::string why;
    const bool check = !gSkipStructureCheck.load();
    if (check && !isFolder && !plausibleDicomFile(path.string(), why))
        throw Error(path, "not a DICOM file: " + why);
    // Files the check refuses are skipped (a folder may hold notes, DICOMDIRs, ...); the first one's
    // reason is said when nothing else is left.
    std::string firstRefused;
    size_t refused = 0;
    if (check)
        std::erase_if(files, [&](const std::string& f) {
            if (plausibleDicomFile(f, why)) return false;
            if (refused++ == 0) firstRefused = fs::path(f).filename().string() + ": " + why;
            return true;
        });

    GdcmPasses gdcm(files, folder);
    std::map<std::string, ScannedFile> scanned;
    {
        std::vector<ScannedFile> headers = gdcm.scan();
        for (size_t i = 0; i < files.size(); ++i)
            scanned.emplace(files[i], std::move(headers[i]));
    }
    // What gdcm::Scanner's IsKey / GetValue answered when it ran here.
    auto isKey = [&](const std::string& f) {
        auto it = scanned.find(f);
        return it != scanned.end() && it->second.read;
    };
    auto get = [&](const std::string& f, const gdcm::Tag& t) -> const char* {
        auto it = scanned.find(f);
        return it == scanned.end() ? nullptr : it->second.get(t);
    };

    // Images: files GDCM read that have a position and a size. Others (DICOMDIR, notes) are skipped.
    std::map<std::string, std::vector<std::string>> bySeries;
    for (const std::string& f : files) {
        if (!isKey(f)) continue;
        if (!get(f, kRows) || !get(f, kPosition)) continue;
        const char* uid = get(f, kSeriesUid);
        bySeries[uid ? std::string(trim(uid)) : std::string()].push_back(f);
    }
    const fs::path where = isFolder ? folder : path;
    if (bySeries.empty())
        throw Error(where,
                    "no DICOM images (files with an image position and pixel data) in " + folder.string() +
                        (refused ? " (" + std::to_string(refused) + " file" + (refused > 1 ? "s" : "") +
                                       " not read as DICOM, the first " + firstRefused + ")"
                                 : std::string()));
    std::vector<std::string> series;
    if (!isFolder) {
        if (!isKey(path.string()) || !get(path.string(), kRows)) throw Error(path, "not a DICOM image file");
        const char* uid = get(path.string(), kSeriesUid);
        series = bySeries[uid ? std::string(trim(uid)) : std::string()];
    } else if (bySeries.size() > 1) {
        std::string list;
        for (const auto& [uid, members] : bySeries)
            list += (list.empty() ? "" : "; ") + std::string(uid.empty() ? "(no UID)" : uid) + ": " +
                    std::to_string(members.size()) + " slices";
        throw Error(folder, "the folder mixes " + std::to_string(bySeries.size()) + " DICOM series (" + list +
                                "); open one slice file to read its series, or give each series a folder");
    } else {
        series = bySeries.begin()->second;
    }

    // Size, orientation and spacing must agree across the series.
    const std::string& first = series.front();
    auto value = [&](const std::string& f, const gdcm::Tag& t) -> std::string {
        const char* v = get(f, t);
        return v ? std::string(trim(v)) : std::string();
    };
    long long rows = 0, cols = 0;
    if (!parseInt(value(first, kRows), rows) || !parseInt(value(first, kColumns), cols))
        throw Error(first, "DICOM Rows / Columns are not integers");
    // Every slice, not only the first (GDCM asserts on a SamplesPerPixel over 4 when it decodes).
    auto greySingleFrame = [&](const std::string& f) {
        if (std::string s = value(f, kSamples); !s.empty() && s != "1")
            throw Error(f,
                        "DICOM SamplesPerPixel " + s + ": only grey-scale (1 sample) images are supported");
        if (std::string s = value(f, kFrames); !s.empty() && s != "1")
            throw Error(f, "multi-frame DICOM (" + s +
                               " frames in one file) is not supported; a series of "
                               "single-frame slices is");
    };
    greySingleFrame(first);
    std::vector<double> iop = numbers(get(first, kOrientation));
    if (iop.empty()) iop = {1, 0, 0, 0, 1, 0};
    if (iop.size() != 6 || !std::all_of(iop.begin(), iop.end(), [](double v) { return std::isfinite(v); }))
        throw Error(first, "DICOM ImageOrientationPatient must hold 6 numbers");
    std::vector<double> pixel = numbers(get(first, kPixelSpacing));
    if (pixel.empty()) pixel = {1, 1};
    if (pixel.size() != 2 || !(pixel[0] > 0) || !(pixel[1] > 0) || !std::isfinite(pixel[0]) ||
        !std::isfinite(pixel[1]))
        throw Error(first, "DICOM PixelSpacing must hold 2 positive numbers");
    const std::array<double, 3> rowDir{iop[0], iop[1], iop[2]}, colDir{iop[3], iop[4], iop[5]};
    const std::array<double, 3> normal{rowDir[1] * colDir[2] - rowDir[2] * colDir[1],
                                       rowDir[2] * colDir[0] - rowDir[0] * colDir[2],
                                       rowDir[0] * colDir[1] - rowDir[1] * colDir[0]};
    std::vector<Slice> slices;
    for (const std::string& f : series) {
        greySingleFrame(f);
        if (value(f, kRows) != value(first, kRows) || value(f, kColumns) != value(first, kColumns))
            throw Error(f, "DICOM slice is " + value(f, kColumns) + "x" + value(f, kRows) + ", but " +
                               shortName(first) + " is " + value(first, kColumns) + "x" +
                               value(first, kRows));
        std::vector<double> o = numbers(get(f, kOrientation));
        if (o.empty()) o = {1, 0, 0, 0, 1, 0};
        for (size_t i = 0; i < 6; ++i)
            if (o.size() != 6 || !(std::abs(o[i] - iop[i]) < 1e-4))
                throw Error(f, "DICOM slice orientation differs from " + shortName(first) +
                                   "'s (ImageOrientationPatient): not one series of parallel slices");
        std::vector<double> p = numbers(get(f, kPosition));
        if (p.size() != 3 || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
            throw Error(f, "DICOM ImagePositionPatient must hold 3 numbers");
        Slice s{f, {p[0], p[1], p[2]}, p[0] * normal[0] + p[1] * normal[1] + p[2] * normal[2]};
        slices.push_back(s);
    }
    std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });

    // Gaps: equal spacing expected; a gap near twice the others means a slice is missing.
    double sliceSpacing = 1;
    if (slices.size() > 1) {
        std::vector<double> gaps;
        for (size_t i = 1; i < slices.size(); ++i)
            gaps.push_back(slices[i].along - slices[i - 1].along);
        std::vector<double> sorted = gaps;
        std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(sorted.size() / 2), sorted.end());
        const double median = sorted[sorted.size() / 2];
        for (size_t i = 0; i < gaps.size(); ++i) {
            if (gaps[i] < 1e-6 * std::max(1.0, median) || !(median > 0))
                throw Error(slices[i + 1].file, "two DICOM slices at the same position (" +
                                                    shortName(slices[i].file) + " and " +
                                                    shortName(slices[i + 1].file) + ")");
            if (std::abs(gaps[i] - median) > 0.2 * median)
                throw Error(folder, "DICOM series has uneven slice spacing: " + std::to_string(gaps[i]) +
                                        " mm between " + shortName(slices[i].file) + " and " +
                                        shortName(slices[i + 1].file) + ", " + std::to_string(median) +
                                        " mm elsewhere" +
                                        (gaps[i] > 1.5 * median ? " (missing slices?)" : ""));
        }
        sliceSpacing = median;
    }
    std::array<int, 3> dims = checkDims({cols, rows, (long long)slices.size()}, where);
    checkDecodedSize(slices, cols, rows, where);

    std::vector<float> values; // allocated by GdcmPasses::decode
    bool rescaled = false;
    VoxelType sourceType = VoxelType::Float32;
    std::vector<size_t> order; // the slices' indices in `files`, in position order
    for (const Slice& sl : slices)
        order.push_back(size_t(std::lower_bound(files.begin(), files.end(), sl.file) - files.begin()));
    gdcm.decode(order, cols, rows, values, sourceType, rescaled, where);
    if (rescaled) sourceType = VoxelType::Float32;
    requireFinite(values, dims, where);

    // Voxel axes in LPS (DICOM patient space) -> RAS: negate x and y; then the anatomical frame.
    std::array<float, 3> spacing{float(pixel[1]), float(pixel[0]),
                                 float(sliceSpacing)}; // columns, rows, slices
    Mat3 axes{{{-rowDir[0], -rowDir[1], rowDir[2]},
               {-colDir[0], -colDir[1], colDir[2]},
               {-normal[0], -normal[1], normal[2]}}};
    permuteAxes(values, dims, spacing, axesTowards(axes, kAnatomicalFromRas, where));
    std::string name = fs::absolute(folder).lexically_normal().filename().string();
    if (name.empty() || name == ".") name = "dicom";
    return volumeFromOwnedValues(std::move(values), dims, spacing, sourceType, options, name);
}

#endif

} // namespace eigenpack
