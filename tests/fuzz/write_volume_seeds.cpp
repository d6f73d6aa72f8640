// Seeds of the OpenVDB and DICOM harnesses, written with the libraries' own writers (as the
// renderer tests write their inputs): small valid files that scripts/fuzz-seeds cannot build by
// hand. Usage: write_volume_seeds OUT -> OUT/fuzz_volume_vdb/*, OUT/fuzz_volume_dicom/*.
// Deterministic apart from what the libraries stamp in (GDCM's UIDs, OpenVDB's file UUID).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#ifdef EIGENPACK_WITH_OPENVDB
#include "VdbTestGrid.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#endif
#ifdef EIGENPACK_WITH_GDCM
#include <gdcmAttribute.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#endif

namespace fs = std::filesystem;

namespace {

std::string readAll(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

#ifdef EIGENPACK_WITH_OPENVDB

void writeVdb(const fs::path& path, const openvdb::GridPtrVec& grids, uint32_t compression) {
    openvdb::io::File f(path.string());
    f.setCompression(compression);
    f.write(grids);
    f.close();
}

void vdbSeeds(const fs::path& dir) {
    openvdb::initialize();
    fs::create_directories(dir);
    writeVdb(dir / "density.vdb", {eigenpack::test::smokeGrid("density", {0, 0, 0}, {4, 3, 2}, 0.5)},
             openvdb::io::COMPRESS_ACTIVE_MASK);
    // Across leaf nodes (negative and positive coordinates). (COMPRESS_NONE / ZIP alone store the
    // internal nodes' 32^3 tile values: 300 KB.)
    writeVdb(dir / "density_offset.vdb", {eigenpack::test::smokeGrid("density", {-3, 5, 7}, {4, 3, 2}, 0.25)},
             openvdb::io::COMPRESS_ACTIVE_MASK);
    writeVdb(dir / "density_zip.vdb", {eigenpack::test::smokeGrid("density", {0, 0, 0}, {3, 3, 3}, 1)},
             openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
    // Two leaf nodes (x 6..9 crosses 8), saved as half floats.
    openvdb::FloatGrid::Ptr half = eigenpack::test::smokeGrid("density", {6, 0, 0}, {4, 2, 2}, 1);
    half->setSaveFloatAsHalf(true);
    writeVdb(dir / "density_half.vdb", {half}, openvdb::io::COMPRESS_ACTIVE_MASK);
    // Zip and blosc blocks of float and half-float values. OpenVDB compresses a grid's values only
    // when it is not a fog volume (Archive::setGridCompression): density_zip above has the active
    // mask alone, so these are of unknown class. (The structural check decodes both kinds of
    // block, renderer/src/VdbPrecheck.cpp; two of fuzz_volume_vdb's findings came only from such
    // seeds, docs/reliability.md.)
    struct Compressed {
        const char* name;
        uint32_t compression;
        bool half;
    };
    for (const Compressed& c :
         {Compressed{"values_zip.vdb", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK, false},
          Compressed{"values_blosc.vdb", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK,
                     false},
          Compressed{"values_zip_half.vdb", openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK,
                     true},
          Compressed{"values_blosc_half.vdb", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK,
                     true}}) {
        openvdb::FloatGrid::Ptr g = eigenpack::test::smokeGrid("density", {0, 0, 0}, {5, 4, 3}, 1);
        g->setGridClass(openvdb::GRID_UNKNOWN);
        g->setSaveFloatAsHalf(c.half);
        writeVdb(dir / c.name, {g}, c.compression);
    }
    // No "density": the single float grid is taken; beside it a vector grid.
    openvdb::Vec3SGrid::Ptr vel = openvdb::Vec3SGrid::create();
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    writeVdb(dir / "temperature_vel.vdb",
             {eigenpack::test::smokeGrid("temperature", {0, 0, 0}, {2, 2, 2}, 1), vel},
             openvdb::io::COMPRESS_ACTIVE_MASK);
}

#endif

#ifdef EIGENPACK_WITH_GDCM

struct SliceSpec {
    gdcm::PixelFormat::ScalarType type = gdcm::PixelFormat::INT16;
    double z = 0;
    gdcm::TransferSyntax::TSType syntax = gdcm::TransferSyntax::ExplicitVRLittleEndian;
};

// A 4 x 3 axial slice at height z (LPS), rescale slope 2 / intercept -1024.
bool writeSlice(const fs::path& path, const SliceSpec& s) {
    gdcm::ImageWriter w;
    gdcm::Image& img = w.GetImage();
    img.SetNumberOfDimensions(2);
    img.SetDimension(0, 4);
    img.SetDimension(1, 3);
    img.SetPixelFormat(gdcm::PixelFormat(s.type));
    img.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    img.SetSpacing(0, 0.75);
    img.SetSpacing(1, 0.5);
    const double origin[3] = {-10, -20, s.z};
    for (unsigned a = 0; a < 3; ++a)
        img.SetOrigin(a, origin[a]);
    const double cosines[6] = {1, 0, 0, 0, 1, 0};
    img.SetDirectionCosines(cosines);
    img.SetSlope(2);
    img.SetIntercept(-1024);
    const size_t bytes = img.GetPixelFormat().GetPixelSize();
    std::vector<char> v(12 * bytes);
    for (size_t i = 0; i < 12; ++i)
        v[i * bytes] = char(1 + i + size_t(s.z) * 13); // low byte (little endian), distinct
    gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
    pixels.SetByteValue(v.data(), uint32_t(v.size()));
    img.SetDataElement(pixels);
    img.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    if (s.syntax != gdcm::TransferSyntax::ExplicitVRLittleEndian) {
        gdcm::ImageChangeTransferSyntax change;
        change.SetTransferSyntax(gdcm::TransferSyntax(s.syntax));
        change.SetInput(img);
        if (!change.Change()) return false;
        w.SetImage(change.GetOutput());
    }
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sopClass = {"1.2.840.10008.5.1.4.1.1.2"}; // CT Image Storage
    ds.Replace(sopClass.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue("1.2.3.4.5");
    ds.Replace(series.GetAsDataElement());
    w.SetFileName(path.string().c_str());
    return w.Write();
}

bool dicomSeeds(const fs::path& dir) {
    gdcm::Trace::WarningOff();
    fs::create_directories(dir);
    const fs::path tmp = dir / "slice.tmp";
    auto slice = [&](const SliceSpec& s) {
        if (!writeSlice(tmp, s)) return std::string();
        std::string bytes = readAll(tmp);
        fs::remove(tmp);
        return bytes;
    };
    bool ok = true;
    auto put = [&](const char* name, const std::string& bytes) {
        ok = ok && !bytes.empty();
        std::ofstream(dir / name, std::ios::binary) << bytes;
    };
    put("int16.dcm", slice({}));
    put("uint8.dcm", slice({gdcm::PixelFormat::UINT8}));
    put("uint16.dcm", slice({gdcm::PixelFormat::UINT16}));
    put("implicit.dcm", slice({gdcm::PixelFormat::INT16, 0, gdcm::TransferSyntax::ImplicitVRLittleEndian}));
    put("rle.dcm", slice({gdcm::PixelFormat::INT16, 0, gdcm::TransferSyntax::RLELossless}));
    // Two slices 2 mm apart: the harness writes both into the folder and reads the series.
    put("two_slices", slice({}) + "\n--SLICE--\n" + slice({gdcm::PixelFormat::INT16, 2}));
    return ok;
}

#endif

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: write_volume_seeds OUT\n");
        return 2;
    }
    const fs::path out = argv[1];
#ifdef EIGENPACK_WITH_OPENVDB
    vdbSeeds(out / "fuzz_volume_vdb");
#endif
#ifdef EIGENPACK_WITH_GDCM
    if (!dicomSeeds(out / "fuzz_volume_dicom")) {
        std::fprintf(stderr, "write_volume_seeds: GDCM could not write a DICOM seed\n");
        return 1;
    }
#endif
    return 0;
}
