// DICOM series: slices written with GDCM's own writer.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <map>
#include <optional>
#include <string>

#ifdef EIGENPACK_WITH_GDCM
#include "../../renderer/src/DicomIoDetail.h"

#include <gdcmAttribute.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#endif

using namespace eigenpack;
namespace fs = std::filesystem;
using eigenpack::test::expectErrorContaining;

#ifndef EIGENPACK_WITH_GDCM

TEST(DicomIo, BuiltWithout) {
    expectErrorContaining([] { loadVolume("slice.dcm"); }, {"slice.dcm", "no DICOM support"});
}

#else

namespace {

struct SliceSpec {
    int cols = 4, rows = 3;
    std::array<double, 3> position{0, 0, 0};
    std::array<double, 6> orientation{1, 0, 0, 0, 1, 0}; // row direction, column direction (LPS)
    std::array<double, 2> pixelSpacing{0.5, 0.75};       // between rows, between columns
    double slope = 1, intercept = 0;
    std::string series = "1.2.3.4.5";
    bool jpeg2000Garbage = false;
    bool overlay = false; // an overlay plane (6000,xxxx) as a scanner writes one
    bool curve = false;   // curve data (5000,xxxx), retired since 2004
    gdcm::PixelFormat::ScalarType type = gdcm::PixelFormat::INT16; // of the stored values
    gdcm::TransferSyntax::TSType syntax = gdcm::TransferSyntax::ExplicitVRLittleEndian;
};

// Stored value of pixel (column c, row r) of slice k: distinct everywhere.
int16_t stored(int c, int r, int k) {
    return int16_t(1 + c + 10 * r + 100 * k);
}

void writeSlice(const fs::path& path, const SliceSpec& s, int k) {
    gdcm::Trace::WarningOff();
    gdcm::ImageWriter w;
    gdcm::Image& img = w.GetImage();
    img.SetNumberOfDimensions(2);
    img.SetDimension(0, unsigned(s.cols));
    img.SetDimension(1, unsigned(s.rows));
    img.SetPixelFormat(gdcm::PixelFormat(s.type));
    img.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    img.SetSpacing(0, s.pixelSpacing[1]);
    img.SetSpacing(1, s.pixelSpacing[0]);
    for (unsigned a = 0; a < 3; ++a) // SetOrigin(double*) keeps only NumberOfDimensions (2) values
        img.SetOrigin(a, s.position[a]);
    img.SetDirectionCosines(s.orientation.data());
    img.SetSlope(s.slope);
    img.SetIntercept(s.intercept);
    gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
    if (s.jpeg2000Garbage) {
        gdcm::SmartPointer<gdcm::SequenceOfFragments> frags = new gdcm::SequenceOfFragments;
        gdcm::Fragment frag;
        const char garbage[16] = {'n', 'o', 't', ' ', 'a', ' ', 'j', 'p',
                                  '2', 'k', ' ', 's', 't', 'r', 'e', 'm'};
        frag.SetByteValue(garbage, sizeof(garbage));
        frags->AddFragment(frag);
        pixels.SetValue(*frags);
        img.SetTransferSyntax(gdcm::TransferSyntax::JPEG2000Lossless);
    } else {
        // The stored values in the pixel type's bytes (little endian; 8 bit: modulo 256).
        const size_t bytes = img.GetPixelFormat().GetPixelSize();
        std::vector<char> v;
        for (int r = 0; r < s.rows; ++r)
            for (int c = 0; c < s.cols; ++c)
                for (size_t b = 0; b < bytes; ++b)
                    v.push_back(char(b < 2 ? (uint16_t(stored(c, r, k)) >> (8 * b)) & 0xff : 0));
        pixels.SetByteValue(v.data(), uint32_t(v.size()));
        img.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    }
    img.SetDataElement(pixels);
    if (!s.jpeg2000Garbage && s.syntax != gdcm::TransferSyntax::ExplicitVRLittleEndian) {
        gdcm::ImageChangeTransferSyntax change;
        change.SetTransferSyntax(gdcm::TransferSyntax(s.syntax));
        change.SetInput(img);
        ASSERT_TRUE(change.Change()) << path;
        w.SetImage(change.GetOutput());
    }
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sopClass = {"1.2.840.10008.5.1.4.1.1.2"}; // CT Image Storage
    ds.Replace(sopClass.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue(s.series.c_str());
    ds.Replace(series.GetAsDataElement());
    if (s.overlay) {
        ds.Replace(gdcm::Attribute<0x6000, 0x0010>{uint16_t(s.rows)}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x6000, 0x0011>{uint16_t(s.cols)}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x6000, 0x0040>{"G"}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x6000, 0x0050>{{1, 1}}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x6000, 0x0100>{1}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x6000, 0x0102>{0}.GetAsDataElement());
        const size_t bytes = (size_t(s.rows * s.cols) + 7) / 8;
        std::vector<char> bits(bytes + bytes % 2, char(0x5a));
        gdcm::DataElement data(gdcm::Tag(0x6000, 0x3000), 0, gdcm::VR::OW);
        data.SetByteValue(bits.data(), uint32_t(bits.size()));
        ds.Replace(data);
    }
    if (s.curve) {
        ds.Replace(gdcm::Attribute<0x5000, 0x0005>{1}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x5000, 0x0010>{2}.GetAsDataElement());
        ds.Replace(gdcm::Attribute<0x5000, 0x0103>{0}.GetAsDataElement());
        const char points[4] = {1, 0, 2, 0};
        gdcm::DataElement data(gdcm::Tag(0x5000, 0x3000), 0, gdcm::VR::OW);
        data.SetByteValue(points, sizeof points);
        ds.Replace(data);
    }
    w.SetFileName(path.c_str());
    ASSERT_TRUE(w.Write()) << path;
}

// Axial slices k = 0..n-1 at z = k * 2 mm (LPS), written in a shuffled file order.
fs::path axialSeries(const fs::path& dir, int n, const std::function<void(SliceSpec&, int)>& edit = {}) {
    fs::create_directories(dir);
    for (int k = 0; k < n; ++k) {
        SliceSpec s;
        s.position = {-10, -20, 2.0 * k};
        s.slope = 2, s.intercept = -1024;
        if (edit) edit(s, k);
        int name = (k * 7 + 3) % n; // file names out of position order
        writeSlice(dir / ("IM" + std::to_string(name)), s, k);
    }
    return dir;
}

double rawAt(const Volume& v, int x, int y, int z) {
    return v.sourceRange[0] + v.at(x, y, z) * (v.sourceRange[1] - v.sourceRange[0]);
}

// The fuzz regression inputs of the DICOM harness, tests/fuzz/regressions/fuzz_volume_dicom/.
fs::path regressionDir() {
    return fs::path(EIGENPACK_SOURCE_DIR) / "tests/fuzz/regressions/fuzz_volume_dicom";
}

// A regression input written into `folder` as the harness writes it (fuzz_volume_dicom.cpp):
// a.dcm, and after a "\n--SLICE--\n" separator b.dcm; returns what the harness loads, a.dcm alone
// or the folder.
fs::path writeRegressionSeries(const fs::path& input, const fs::path& folder) {
    std::ifstream in(input, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    fs::create_directories(folder);
    const std::string marker = "\n--SLICE--\n";
    const size_t cut = bytes.find(marker);
    std::ofstream(folder / "a.dcm", std::ios::binary) << bytes.substr(0, cut);
    if (cut == std::string::npos) return folder / "a.dcm";
    std::ofstream(folder / "b.dcm", std::ios::binary) << bytes.substr(cut + marker.size());
    return folder;
}

} // namespace

TEST(DicomIo, AxialSeriesSortedRescaledUpright) {
    fs::path dir = axialSeries(test::tempDir() / "ct", 5);
    std::ofstream(dir / "README.txt") << "not a DICOM file"; // skipped
    Volume v = loadVolume(dir);
    // Axial LPS slices: columns run to the patient's left (x), rows to posterior (z flipped),
    // slices to superior (y).
    ASSERT_EQ(v.dims, (std::array<int, 3>{4, 5, 3}));
    EXPECT_FLOAT_EQ(v.spacing[0], 0.75f); // between columns
    EXPECT_FLOAT_EQ(v.spacing[1], 2.0f);  // between slices
    EXPECT_FLOAT_EQ(v.spacing[2], 0.5f);  // between rows
    for (int z = 0; z < 3; ++z)
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 4; ++x)
                ASSERT_NEAR(rawAt(v, x, y, z), 2.0 * stored(x, 2 - z, y) - 1024, 1e-2)
                    << x << "," << y << "," << z;
    EXPECT_EQ(v.name, "ct");
    // One slice file reads its whole series.
    EXPECT_EQ(loadVolume(dir / "IM0").dims, v.dims);
}

TEST(DicomIo, SagittalSeries) {
    // Sagittal: rows run posterior (+y LPS), columns inferior (-z), slices along +x (left).
    fs::path dir = axialSeries(test::tempDir() / "sag", 3, [](SliceSpec& s, int k) {
        s.orientation = {0, 1, 0, 0, 0, -1};
        s.position = {1.5 * k, 0, 0};
        s.pixelSpacing = {1, 1};
    });
    Volume v = loadVolume(dir);
    // x (left) = slices, y (superior) = rows flipped... rows index goes inferior, so y = rows - 1 - r.
    ASSERT_EQ(v.dims, (std::array<int, 3>{3, 3, 4}));
    for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 3; ++x)
                ASSERT_NEAR(rawAt(v, x, y, z), 2.0 * stored(3 - z, 2 - y, x) - 1024, 1e-2);
}

TEST(DicomIoErrors, MixedSeriesMissingSlicesUndecodableAndMore) {
    fs::path root = test::tempDir();
    fs::path mixed =
        axialSeries(root / "mixed", 4, [](SliceSpec& s, int k) { s.series = k < 2 ? "1.2.3" : "1.2.4"; });
    expectErrorContaining([&] { loadVolume(mixed); },
                          {mixed.string(), "mixes 2 DICOM series", "1.2.3: 2 slices"});
    // A slice file names its series: no error then.
    EXPECT_EQ(loadVolume(mixed / "IM3").dims[1], 2);

    fs::path gap =
        axialSeries(root / "gap", 6, [](SliceSpec& s, int k) { s.position[2] = 2.0 * (k < 3 ? k : k + 1); });
    expectErrorContaining([&] { loadVolume(gap); },
                          {gap.string(), "uneven slice spacing", "missing slices?"});

    fs::path dup =
        axialSeries(root / "dup", 3, [](SliceSpec& s, int k) { s.position[2] = k == 2 ? 2 : 2.0 * k; });
    expectErrorContaining([&] { loadVolume(dup); }, {"same position"});

    fs::path jp2 = axialSeries(root / "jp2", 3, [](SliceSpec& s, int k) { s.jpeg2000Garbage = k == 1; });
    expectErrorContaining([&] { loadVolume(jp2); }, {"cannot decode the DICOM pixel data", "JPEG 2000"});

    fs::path sizes = axialSeries(root / "sizes", 3, [](SliceSpec& s, int k) { s.cols = k == 2 ? 5 : 4; });
    expectErrorContaining([&] { loadVolume(sizes); }, {"DICOM slice is 5x3"});

    fs::path tilt = axialSeries(root / "tilt", 3, [](SliceSpec& s, int k) {
        if (k == 1) s.orientation = {1, 0, 0, 0, 0.8, 0.6};
    });
    expectErrorContaining([&] { loadVolume(tilt); }, {"orientation differs"});

    fs::path none = root / "none";
    fs::create_directories(none);
    std::ofstream(none / "notes.txt") << "hello";
    expectErrorContaining([&] { loadVolume(none); }, {none.string(), "no DICOM images"});
    expectErrorContaining([&] { loadVolume(none / "notes.dcm"); }, {"notes.dcm", "does not exist"});
    std::ofstream(none / "fake.dcm") << "not DICOM";
    expectErrorContaining([&] { loadVolume(none / "fake.dcm"); }, {"fake.dcm", "not a DICOM file", "DICM"});

    // A slice whose file meta group is corrupt is not handed to GDCM (whose assertions would
    // abort): it is skipped, and the series then misses a slice.
    fs::path meta = axialSeries(root / "meta", 4);
    {
        std::fstream f(meta / "IM1", std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(132 + 4);
        f.write("\x01\x02", 2); // the first element's VR
    }
    expectErrorContaining([&] { loadVolume(meta); }, {meta.string(), "uneven slice spacing"});
}

// A slice cut short anywhere is an error, never handed to GDCM where that aborts the process: a
// data element running past the end of the file sends gdcm::Reader into a fallback that asserts
// (fuzz_volume_dicom's first finding, tests/fuzz/regressions/fuzz_volume_dicom/).
TEST(DicomIoErrors, SliceCutShortAnywhereIsAnError) {
    fs::path dir = test::tempDir() / "cut";
    fs::create_directories(dir);
    SliceSpec spec;
    writeSlice(dir / "whole.dcm", spec, 0);
    std::ifstream in(dir / "whole.dcm", std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), {});
    in.close();
    ASSERT_GT(whole.size(), 300u);
    fs::remove(dir / "whole.dcm");
    const fs::path cut = dir / "IM0";
    for (size_t n = 0; n < whole.size(); ++n) {
        std::ofstream(cut, std::ios::binary | std::ios::trunc).write(whole.data(), std::streamsize(n));
        expectErrorContaining([&] { loadVolume(cut); }, {"IM0"});
    }
    // Inside the data set (after the 132-byte preamble and marker, the meta group): named as such.
    std::ofstream(cut, std::ios::binary | std::ios::trunc)
        .write(whole.data(), std::streamsize(whole.size() - 5));
    expectErrorContaining([&] { loadVolume(cut); }, {"IM0", "not a DICOM file", "malformed data set"});
    std::ofstream(cut, std::ios::binary | std::ios::trunc) << whole;
    EXPECT_EQ(loadVolume(cut).dims[0], spec.cols);
}

// Rows x Columns that the slices' files cannot hold (a JPEG 2000 fragment of 16 bytes for 6000 x
// 6000 pixels) are an error naming the folder before the volume is allocated (finding 9 of
// docs/reliability.md: 2 GB asked for by a 703-byte input); the same slices at a size their bytes
// can hold get as far as the decoder.
TEST(DicomIoErrors, RowsAndColumnsTheFilesCannotHoldAreAnError) {
    const fs::path big = axialSeries(test::tempDir() / "claims", 3, [](SliceSpec& s, int) {
        s.cols = s.rows = 6000;
        s.jpeg2000Garbage = true;
    });
    expectErrorContaining([&] { loadVolume(big); },
                          {big.string(), "6000 x 6000", "do not match the pixel data"});
    const fs::path small = axialSeries(test::tempDir() / "small-claims", 3, [](SliceSpec& s, int) {
        s.cols = s.rows = 64;
        s.jpeg2000Garbage = true;
    });
    try {
        loadVolume(small);
        ADD_FAILURE() << "garbage JPEG 2000 decoded";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).find("do not match the pixel data"), std::string::npos) << e.what();
    }
}

// Every input the DICOM fuzzer found crashing the process inside GDCM (an assertion, or the
// RLE decoder's out-of-bounds read) is in tests/fuzz/regressions/fuzz_volume_dicom/; read as the
// harness reads them (one slice, or two split by "--SLICE--" read as a folder), each loads or is
// an Error naming the file (through the default path, GDCM in a child process; in-process:
// FuzzRegressionsGiveTheSameOutcomeInTheChild, where without the reader's checks this binary aborts).
TEST(DicomIoErrors, FuzzRegressionsAreErrorsNotCrashes) {
    const fs::path dir = regressionDir();
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    int inputs = 0, refused = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        const fs::path folder = test::tempDir() / ("regression-" + std::to_string(inputs++));
        const fs::path path = writeRegressionSeries(e.path(), folder);
        try {
            (void)loadDicomSeries(path);
        } catch (const Error& err) {
            ++refused;
            EXPECT_NE(std::string(err.what()).find(folder.string()), std::string::npos)
                << e.path() << ": " << err.what();
        }
    }
    EXPECT_GE(inputs, 10);
    EXPECT_GE(refused, inputs - 2); // at most the two that load after their fix
}

// Overlay planes, as scanners write them, are read past (the volume is the one without them);
// curve data (retired since 2004; GDCM's reader asserts on most malformed ones, so the structural
// check refuses them all) are an error naming the file, and for a folder of such slices the error
// says why its files were not read.
TEST(DicomIo, OverlaysAreReadPastCurvesAreRefused) {
    const Volume plain = loadDicomSeries(axialSeries(test::tempDir() / "plain", 3));
    const fs::path overlays =
        axialSeries(test::tempDir() / "overlay", 3, [](SliceSpec& s, int) { s.overlay = true; });
    std::ifstream in(overlays / "IM0", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_NE(bytes.find(std::string("\x00\x60\x00\x30OW", 6)), std::string::npos)
        << "no (6000,3000) written";
    const Volume withOverlay = loadDicomSeries(overlays);
    EXPECT_EQ(withOverlay.dims, plain.dims);
    EXPECT_EQ(withOverlay.data, plain.data);
    const fs::path curves =
        axialSeries(test::tempDir() / "curves", 3, [](SliceSpec& s, int) { s.curve = true; });
    test::expectErrorContaining([&] { (void)loadDicomSeries(curves / "IM0"); },
                                (curves / "IM0").string() +
                                    ": not a DICOM file: malformed data set: curve data "
                                    "(group 5000, retired since 2004) are not supported");
    test::expectErrorContaining([&] { (void)loadDicomSeries(curves); },
                                "(3 files not read as DICOM, the first IM0: malformed data set: curve data");
}

// [SECTION] The child process that runs GDCM (DicomIo.cpp, docs/reliability.md)

namespace {

using dicomio::testing::ChildFault;
using dicomio::testing::Decode;

// Restores the default path and clears any fault when a test ends, passed or not.
struct ChildHooks {
    ~ChildHooks() {
        dicomio::testing::setChildFault(ChildFault::None);
        dicomio::testing::setChildTimeoutMs(0);
        dicomio::testing::setDecode(Decode::FromEnvironment);
        dicomio::testing::setSkipStructureCheck(false);
    }
};

// What a load gives: the volume, or the error's text.
struct Outcome {
    std::optional<Volume> volume;
    std::string error;
};
Outcome loadThrough(Decode decode, const fs::path& path) {
    dicomio::testing::setDecode(decode);
    Outcome out;
    try {
        out.volume = loadDicomSeries(path);
    } catch (const Error& e) {
        out.error = e.what();
    }
    dicomio::testing::setDecode(Decode::FromEnvironment);
    return out;
}

// Bit for bit: dims, spacing, voxels, raw range, window, histogram, type, name.
void expectSameOutcome(const Outcome& a, const Outcome& b, const std::string& what) {
    ASSERT_EQ(a.volume.has_value(), b.volume.has_value()) << what << ": " << a.error << " | " << b.error;
    EXPECT_EQ(a.error, b.error) << what;
    if (!a.volume) return;
    const Volume &x = *a.volume, &y = *b.volume;
    EXPECT_EQ(x.dims, y.dims) << what;
    EXPECT_EQ(std::memcmp(x.spacing.data(), y.spacing.data(), sizeof x.spacing), 0) << what;
    ASSERT_EQ(x.data.size(), y.data.size()) << what;
    EXPECT_EQ(std::memcmp(x.data.data(), y.data.data(), x.data.size() * sizeof(float)), 0) << what;
    EXPECT_EQ(std::memcmp(x.sourceRange.data(), y.sourceRange.data(), sizeof x.sourceRange), 0) << what;
    EXPECT_EQ(x.window.low, y.window.low) << what;
    EXPECT_EQ(x.window.high, y.window.high) << what;
    EXPECT_EQ(x.histogram, y.histogram) << what;
    EXPECT_EQ(x.sourceType, y.sourceType) << what;
    EXPECT_EQ(x.name, y.name) << what;
}

} // namespace

// Valid series in every syntax and pixel type the seeds cover (explicit and implicit VR little
// endian, RLE Lossless; 8 and 16 bit, signed and unsigned; rescaled or not): the child's volume is
// the in-process volume bit for bit. And the errors GDCM's side reports without crashing (JPEG 2000
// it cannot decode, a slice of another size) reach the user word for word either way.
TEST(DicomIo, ChildProcessGivesTheInProcessVolumeBitForBit) {
    ChildHooks hooks;
    struct Case {
        const char* name;
        gdcm::PixelFormat::ScalarType type;
        gdcm::TransferSyntax::TSType syntax;
        double slope, intercept;
    };
    const Case cases[] = {
        {"explicit_int16", gdcm::PixelFormat::INT16, gdcm::TransferSyntax::ExplicitVRLittleEndian, 2, -1024},
        {"implicit_int16", gdcm::PixelFormat::INT16, gdcm::TransferSyntax::ImplicitVRLittleEndian, 2, -1024},
        {"rle_int16", gdcm::PixelFormat::INT16, gdcm::TransferSyntax::RLELossless, 2, -1024},
        {"explicit_uint16", gdcm::PixelFormat::UINT16, gdcm::TransferSyntax::ExplicitVRLittleEndian, 1, 0},
        {"rle_uint16", gdcm::PixelFormat::UINT16, gdcm::TransferSyntax::RLELossless, 1, 0},
        {"explicit_uint8", gdcm::PixelFormat::UINT8, gdcm::TransferSyntax::ExplicitVRLittleEndian, 1, 0},
        {"implicit_uint8", gdcm::PixelFormat::UINT8, gdcm::TransferSyntax::ImplicitVRLittleEndian, 0.5, 3},
        {"rle_uint8", gdcm::PixelFormat::UINT8, gdcm::TransferSyntax::RLELossless, 1, 0},
    };
    for (const Case& c : cases) {
        const fs::path dir = axialSeries(test::tempDir() / "same" / c.name, 4, [&](SliceSpec& s, int) {
            s.cols = 8, s.rows = 6;
            s.type = c.type, s.syntax = c.syntax, s.slope = c.slope, s.intercept = c.intercept;
        });
        const Outcome inProcess = loadThrough(Decode::InProcess, dir),
                      child = loadThrough(Decode::Child, dir);
        ASSERT_TRUE(child.volume) << c.name << ": " << child.error;
        EXPECT_EQ(child.volume->dims, (std::array<int, 3>{8, 4, 6})) << c.name;
        expectSameOutcome(inProcess, child, c.name);
        // Not a constant: the volume holds the stored values.
        EXPECT_LT(child.volume->sourceRange[0], child.volume->sourceRange[1]) << c.name;
    }
    // One slice of garbage JPEG 2000 (GDCM refuses it without crashing), one of another size.
    const fs::path jp2 = axialSeries(test::tempDir() / "same" / "jp2", 3,
                                     [](SliceSpec& s, int k) { s.jpeg2000Garbage = k == 1; });
    const Outcome jp2Child = loadThrough(Decode::Child, jp2);
    EXPECT_NE(jp2Child.error.find("cannot decode the DICOM pixel data (transfer syntax JPEG 2000"),
              std::string::npos)
        << jp2Child.error;
    expectSameOutcome(loadThrough(Decode::InProcess, jp2), jp2Child, "jp2");
    const fs::path sizes = axialSeries(test::tempDir() / "same" / "sizes", 3,
                                       [](SliceSpec& s, int k) { s.cols = k == 2 ? 5 : 4; });
    expectSameOutcome(loadThrough(Decode::InProcess, sizes), loadThrough(Decode::Child, sizes), "sizes");
}

// Every fuzz regression input gives the same outcome (volume or error text) through both paths.
// In-process, the structural check alone keeps GDCM from aborting this binary (as in the fuzz
// campaign, EIGENPACK_DICOM_IN_PROCESS=1); an input that crashes GDCM in the child is not run
// in-process (none does now: each has its check).
TEST(DicomIoErrors, FuzzRegressionsGiveTheSameOutcomeInTheChild) {
    ChildHooks hooks;
    int inputs = 0, crashing = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(regressionDir())) {
        const fs::path path = writeRegressionSeries(
            e.path(), test::tempDir() / ("same-regression-" + std::to_string(inputs++)));
        const Outcome child = loadThrough(Decode::Child, path);
        if (child.error.find("the DICOM decoder (GDCM) crashed") != std::string::npos) {
            ++crashing;
            continue;
        }
        expectSameOutcome(loadThrough(Decode::InProcess, path), child, e.path().filename().string());
    }
    EXPECT_GE(inputs, 10);
    EXPECT_EQ(crashing, 0);
}

// Containment: the child crashes (abort after printing a line, as a failed assertion does; a
// segfault), exits non-zero, sends half a record, claims a 4 GiB value or message, or hangs --
// during the header scan of one file or the decode of one slice. Each time the load is an error
// naming that file and what happened, this process lives on, and the next load of the same series
// works.
TEST(DicomIoErrors, ChildCrashIsAnErrorNamingTheFile) {
    ChildHooks hooks;
    dicomio::testing::setDecode(Decode::Child);
    // Slice k is file IM((7k + 3) % 4): position order 0..3 is IM3, IM2, IM1, IM0; the scan reads
    // the files in name order (IM0, IM1, IM2, IM3).
    const fs::path dir = axialSeries(test::tempDir() / "crash", 4);
    const Volume good = loadDicomSeries(dir);
    struct Case {
        ChildFault fault;
        bool inScan;
        size_t index;
        std::vector<std::string> expected;
    };
    const std::string inHeader = "while reading this file's header";
    const Case cases[] = {
        {ChildFault::Abort,
         false,
         1,
         {"IM2: ", "crashed on this slice (signal 6, SIGABRT", "it printed", "failed."}},
        {ChildFault::Segfault, false, 3, {"IM0: ", "crashed on this slice (signal 11, SIGSEGV)"}},
        {ChildFault::ExitNonZero, false, 0, {"IM3: ", "failed on this slice (exit status 3)"}},
        {ChildFault::CutShort, false, 2, {"IM1: ", "ended on this slice without its result (exit status 0)"}},
        {ChildFault::Oversized, false, 1, {"IM2: ", "sent a message of 4294967294 bytes (at most 4096)"}},
        {ChildFault::Hang, false, 0, {"IM3: ", "made no progress for 0.3 s on this slice (stopped)"}},
        {ChildFault::Abort, true, 2, {"IM2: ", "crashed " + inHeader + " (signal 6, SIGABRT"}},
        {ChildFault::Segfault, true, 0, {"IM0: ", "crashed " + inHeader + " (signal 11, SIGSEGV)"}},
        {ChildFault::CutShort, true, 3, {"IM3: ", "ended " + inHeader + " without its result"}},
        {ChildFault::Oversized, true, 1, {"IM1: ", "sent a header value of 4294967294 bytes (at most 1024)"}},
        {ChildFault::Hang, true, 1, {"IM1: ", "made no progress for 0.3 s " + inHeader}},
        // Between the passes: the parent's request for the slices meets a dead child (EPIPE, not
        // SIGPIPE, in this process), or the child dies before answering it.
        {ChildFault::Segfault, true, 4, {"IM3: ", "crashed on this slice (signal 11, SIGSEGV)"}},
    };
    for (const Case& c : cases) {
        dicomio::testing::setChildTimeoutMs(c.fault == ChildFault::Hang ? 300 : 0);
        dicomio::testing::setChildFault(c.fault, c.inScan, c.index);
        std::vector<std::string> parts = c.expected;
        parts[0] = (dir / parts[0]).string(); // "<folder>/IMn: ": the file, at the message's start
        try {
            (void)loadDicomSeries(dir);
            ADD_FAILURE() << "no error for fault " << int(c.fault) << (c.inScan ? " in the scan" : "");
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_EQ(what.rfind(parts[0], 0), 0u) << what;
            for (const std::string& p : parts)
                EXPECT_NE(what.find(p), std::string::npos) << "expected '" << p << "' in: " << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what; // one line
        }
        dicomio::testing::setChildFault(ChildFault::None);
        dicomio::testing::setChildTimeoutMs(0);
        const Volume again = loadDicomSeries(dir);
        EXPECT_EQ(again.data, good.data);
    }
}

// The real thing: the fuzz regression inputs handed to GDCM without the structural check that
// keeps them from it, in the child. GDCM asserts (or reads out of bounds) on them: each load is an
// error naming a file of the input's folder -- most of them "crashed ... SIGABRT" with GDCM's
// assertion in the message -- and this process lives on to load a valid series afterwards.
// (Without the child, this test dies at its first input.)
TEST(DicomIoErrors, GdcmCrashesOnUncheckedInputsAreContained) {
    ChildHooks hooks;
    dicomio::testing::setDecode(Decode::Child);
    dicomio::testing::setSkipStructureCheck(true);
    int inputs = 0, crashed = 0, asserted = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(regressionDir())) {
        // GDCM allocates 805 MB / 1 GB for these without the check: slow, not a crash.
        const std::string name = e.path().filename().string();
        if (name.find("805MB") != std::string::npos || name.find("1GB") != std::string::npos) continue;
        const fs::path folder = test::tempDir() / ("unchecked-" + std::to_string(inputs++));
        const fs::path path = writeRegressionSeries(e.path(), folder);
        try {
            (void)loadDicomSeries(path);
        } catch (const Error& err) {
            const std::string what = err.what();
            EXPECT_EQ(what.rfind(folder.string(), 0), 0u) << e.path() << ": " << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what;
            if (what.find("the DICOM decoder (GDCM) crashed") != std::string::npos) ++crashed;
            if (what.find("Assertion") != std::string::npos) ++asserted;
        }
    }
    dicomio::testing::setSkipStructureCheck(false);
    EXPECT_GE(inputs, 10);
    EXPECT_GE(crashed, inputs / 2) << crashed << " of " << inputs << " crashed GDCM";
    EXPECT_GE(asserted, 1);
    const fs::path valid = axialSeries(test::tempDir() / "after", 3);
    EXPECT_EQ(loadDicomSeries(valid).dims, (std::array<int, 3>{4, 3, 3}));
}

// The child's cost (docs/reliability.md, "The DICOM decoder in a child process"): a 256-slice
// series of 256 x 256 int16 slices (explicit VR, 32 MiB of pixels) loaded through both paths, runs
// interleaved, with the process holding `EIGENPACK_DICOM_BENCH_BALLAST_MB` (default 0) of touched
// memory (a studio with volumes open: fork copies the page tables). A measurement, not a test:
//   build/tests/renderer_tests --gtest_also_run_disabled_tests --gtest_filter='DicomIoBench.*'
TEST(DicomIoBench, DISABLED_ChildAgainstInProcess) {
    ChildHooks hooks;
    const int slices = 256, size = 256;
    const fs::path dir = axialSeries(test::tempDir() / "bench", slices,
                                     [&](SliceSpec& s, int) { s.cols = size, s.rows = size; });
    const char* ballastEnv = std::getenv("EIGENPACK_DICOM_BENCH_BALLAST_MB");
    std::vector<char> ballast(size_t(ballastEnv ? std::atoi(ballastEnv) : 0) << 20);
    for (size_t i = 0; i < ballast.size(); i += 4096)
        ballast[i] = char(i >> 12);
    std::map<std::string, std::vector<double>> ms;
    std::vector<float> reference;
    // Three ways: in-process, in the child, and in-process without the reader's checks (the
    // structural check of each file and the parse for its storage class before GDCM's image
    // reader): what the checks cost.
    for (int run = 0; run < 5; ++run)
        for (int way = 0; way < 3; ++way) {
            dicomio::testing::setDecode(way == 1 ? Decode::Child : Decode::InProcess);
            dicomio::testing::setSkipStructureCheck(way == 2);
            const auto t0 = std::chrono::steady_clock::now();
            const Volume v = loadDicomSeries(dir);
            const double t =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            ms[way == 1 ? "child" : way == 0 ? "in-process" : "in-process, unchecked"].push_back(t);
            if (reference.empty()) reference = v.data;
            ASSERT_EQ(v.data, reference);
        }
    dicomio::testing::setSkipStructureCheck(false);
    for (auto& [name, t] : ms) {
        std::sort(t.begin(), t.end());
        std::printf("DicomIoBench: %s: %d x %d x %d int16, ballast %zu MiB: median %.1f ms, min %.1f, max "
                    "%.1f (5 runs)\n",
                    name.c_str(), size, size, slices, ballast.size() >> 20, t[2], t[0], t[4]);
    }
}

#endif
