// DICOM series: slices written with GDCM's own writer.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <string>

#ifdef EIGENPACK_WITH_GDCM
#include <gdcmAttribute.h>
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
    img.SetPixelFormat(gdcm::PixelFormat::INT16);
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
        std::vector<int16_t> v;
        for (int r = 0; r < s.rows; ++r)
            for (int c = 0; c < s.cols; ++c)
                v.push_back(stored(c, r, k));
        pixels.SetByteValue(reinterpret_cast<const char*>(v.data()), uint32_t(v.size() * 2));
        img.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    }
    img.SetDataElement(pixels);
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sopClass = {"1.2.840.10008.5.1.4.1.1.2"}; // CT Image Storage
    ds.Replace(sopClass.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue(s.series.c_str());
    ds.Replace(series.GetAsDataElement());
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

// Every input the DICOM fuzzer found crashing the process inside GDCM (an assertion, or the
// RLE decoder's out-of-bounds read) is in tests/fuzz/regressions/fuzz_volume_dicom/; read as the
// harness reads them (one slice, or two split by "--SLICE--" read as a folder), each loads or is
// an Error naming the file. Without the reader's checks this binary aborts here. (The sanitizer
// build's short fuzz pass skips fuzz_volume_dicom while a finding is open: this replays them.)
TEST(DicomIoErrors, FuzzRegressionsAreErrorsNotCrashes) {
    const fs::path dir = fs::path(EIGENPACK_SOURCE_DIR) / "tests/fuzz/regressions/fuzz_volume_dicom";
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    int inputs = 0, refused = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        std::ifstream in(e.path(), std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), {});
        const fs::path folder = test::tempDir() / ("regression-" + std::to_string(inputs++));
        fs::create_directories(folder);
        const std::string marker = "\n--SLICE--\n";
        const size_t cut = bytes.find(marker);
        std::ofstream(folder / "a.dcm", std::ios::binary) << bytes.substr(0, cut);
        if (cut != std::string::npos)
            std::ofstream(folder / "b.dcm", std::ios::binary) << bytes.substr(cut + marker.size());
        try {
            (void)loadDicomSeries(cut == std::string::npos ? folder / "a.dcm" : folder);
        } catch (const Error& err) {
            ++refused;
            EXPECT_NE(std::string(err.what()).find(folder.string()), std::string::npos)
                << e.path() << ": " << err.what();
        }
    }
    EXPECT_GE(inputs, 10);
    EXPECT_GE(refused, inputs - 2); // at most the two that load after their fix
}

#endif
