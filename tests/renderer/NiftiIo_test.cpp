// NIfTI-1 / NIfTI-2: every file here is written by the small writer below.
#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <vector>
#include <zlib.h>

using namespace eigenpack;
namespace fs = std::filesystem;
using eigenpack::test::expectErrorContaining;

namespace {

// "prefix<n><suffix>" (a helper: GCC 12 warns falsely on "s" + std::to_string(n) inlined in a test body).
std::string numbered(const char* prefix, int n, const char* suffix) {
    std::string s = prefix;
    s += std::to_string(n);
    s += suffix;
    return s;
}

using Mat3 = std::array<std::array<double, 3>, 3>; // [voxel axis][RAS component]

struct NiftiSpec {
    int version = 1;
    std::array<long long, 8> dim{3, 4, 5, 6, 1, 1, 1, 1};
    int datatype = 16; // float32
    std::array<double, 3> pixdim{1, 1, 1};
    double slope = 0, inter = 0;
    int qformCode = 0, sformCode = 0;
    double qfac = 1;
    std::array<double, 3> quatern{0, 0, 0};
    Mat3 sform{}; // srow as [voxel axis][RAS]
    bool bigEndian = false;
    bool gz = false;
    const char* magic = nullptr;     // default n+1 / n+2
    long long voxOffset = -1;        // default: right after the header (352 / 544)
    std::vector<unsigned char> data; // already encoded in the file's byte order
};

template <class T> void put(std::vector<unsigned char>& out, size_t offset, T value, bool big) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (big)
        for (size_t i = 0; i < sizeof(T) / 2; ++i)
            std::swap(b[i], b[sizeof(T) - 1 - i]);
    if (out.size() < offset + sizeof(T)) out.resize(offset + sizeof(T));
    std::memcpy(out.data() + offset, b, sizeof(T));
}

template <class T> std::vector<unsigned char> encode(const std::vector<double>& values, bool big) {
    std::vector<unsigned char> out;
    for (size_t i = 0; i < values.size(); ++i)
        put<T>(out, i * sizeof(T), T(values[i]), big);
    return out;
}

fs::path writeNifti(const fs::path& path, const NiftiSpec& s) {
    std::vector<unsigned char> h;
    const bool b = s.bigEndian;
    const size_t headerBytes = s.version == 1 ? 348 : 540;
    const long long offset = s.voxOffset >= 0 ? s.voxOffset : (long long)headerBytes + 4;
    if (s.version == 1) {
        h.assign(348, 0);
        put<int32_t>(h, 0, 348, b);
        for (int i = 0; i < 8; ++i)
            put<int16_t>(h, 40 + 2 * size_t(i), int16_t(s.dim[size_t(i)]), b);
        put<int16_t>(h, 70, int16_t(s.datatype), b);
        put<float>(h, 76, float(s.qfac), b);
        for (int i = 0; i < 3; ++i)
            put<float>(h, 80 + 4 * size_t(i), float(s.pixdim[size_t(i)]), b);
        put<float>(h, 108, float(offset), b);
        put<float>(h, 112, float(s.slope), b);
        put<float>(h, 116, float(s.inter), b);
        put<int16_t>(h, 252, int16_t(s.qformCode), b);
        put<int16_t>(h, 254, int16_t(s.sformCode), b);
        for (int i = 0; i < 3; ++i)
            put<float>(h, 256 + 4 * size_t(i), float(s.quatern[size_t(i)]), b);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                put<float>(h, 280 + 16 * size_t(r) + 4 * size_t(c), float(s.sform[size_t(c)][size_t(r)]), b);
        std::memcpy(h.data() + 344, s.magic ? s.magic : "n+1", 4);
    } else {
        h.assign(540, 0);
        put<int32_t>(h, 0, 540, b);
        std::memcpy(h.data() + 4, s.magic ? s.magic : "n+2\0\r\n\032\n", 8);
        put<int16_t>(h, 12, int16_t(s.datatype), b);
        for (int i = 0; i < 8; ++i)
            put<int64_t>(h, 16 + 8 * size_t(i), s.dim[size_t(i)], b);
        put<double>(h, 104, s.qfac, b);
        for (int i = 0; i < 3; ++i)
            put<double>(h, 112 + 8 * size_t(i), s.pixdim[size_t(i)], b);
        put<int64_t>(h, 168, offset, b);
        put<double>(h, 176, s.slope, b);
        put<double>(h, 184, s.inter, b);
        put<int32_t>(h, 344, s.qformCode, b);
        put<int32_t>(h, 348, s.sformCode, b);
        for (int i = 0; i < 3; ++i)
            put<double>(h, 352 + 8 * size_t(i), s.quatern[size_t(i)], b);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                put<double>(h, 400 + 32 * size_t(r) + 8 * size_t(c), s.sform[size_t(c)][size_t(r)], b);
    }
    h.resize(size_t(std::max<long long>(offset, (long long)headerBytes)), 0);
    h.insert(h.end(), s.data.begin(), s.data.end());
    if (s.gz) {
        gzFile f = gzopen(path.c_str(), "wb");
        gzwrite(f, h.data(), unsigned(h.size()));
        gzclose(f);
    } else {
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char*>(h.data()), std::streamsize(h.size()));
    }
    return path;
}

// The canonical volume in the reader's output frame (x = left, y = superior, z = anterior):
// every voxel a distinct value, so any wrong permutation or flip shows.
constexpr std::array<int, 3> kCanon{4, 5, 6};
double canonValue(int x, int y, int z) {
    return 1 + x + 10 * y + 100 * z;
}

// RAS directions of the canonical axes.
constexpr std::array<std::array<double, 3>, 3> kCanonRas{{{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}};

struct Storage {
    std::array<int, 3> canonAxis; // stored voxel axis j holds canonical axis canonAxis[j]...
    std::array<bool, 3> flip;     // ...running backwards when flip[j]
};

// The stored array and its voxel-to-RAS axes (spacing s[j] on stored axis j).
std::vector<double> storedValues(const Storage& st, std::array<long long, 3>& dims) {
    for (int j = 0; j < 3; ++j)
        dims[size_t(j)] = kCanon[size_t(st.canonAxis[size_t(j)])];
    std::vector<double> v;
    for (long long k = 0; k < dims[2]; ++k)
        for (long long jj = 0; jj < dims[1]; ++jj)
            for (long long i = 0; i < dims[0]; ++i) {
                std::array<long long, 3> idx{i, jj, k};
                std::array<int, 3> c{};
                for (int j = 0; j < 3; ++j)
                    c[size_t(st.canonAxis[size_t(j)])] =
                        int(st.flip[size_t(j)] ? dims[size_t(j)] - 1 - idx[size_t(j)] : idx[size_t(j)]);
                v.push_back(canonValue(c[0], c[1], c[2]));
            }
    return v;
}

Mat3 storedAxes(const Storage& st, const std::array<double, 3>& spacing) {
    Mat3 m{};
    for (int j = 0; j < 3; ++j)
        for (int w = 0; w < 3; ++w)
            m[size_t(j)][size_t(w)] = kCanonRas[size_t(st.canonAxis[size_t(j)])][size_t(w)] *
                                      (st.flip[size_t(j)] ? -1 : 1) * spacing[size_t(j)];
    return m;
}

// nifti_mat44_to_quatern for a rotation with orthonormal columns; qfac for a reflection.
void toQuatern(Mat3 axes, NiftiSpec& s) {
    double r[3][3];
    for (int j = 0; j < 3; ++j) {
        double n =
            std::sqrt(axes[size_t(j)][0] * axes[size_t(j)][0] + axes[size_t(j)][1] * axes[size_t(j)][1] +
                      axes[size_t(j)][2] * axes[size_t(j)][2]);
        for (int w = 0; w < 3; ++w)
            r[w][j] = axes[size_t(j)][size_t(w)] / n;
    }
    double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) -
                 r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                 r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    s.qfac = det < 0 ? -1 : 1;
    if (det < 0)
        for (int w = 0; w < 3; ++w)
            r[w][2] = -r[w][2];
    double a = r[0][0] + r[1][1] + r[2][2] + 1, b, c, d;
    if (a > 0.5) {
        a = 0.5 * std::sqrt(a);
        b = 0.25 * (r[2][1] - r[1][2]) / a;
        c = 0.25 * (r[0][2] - r[2][0]) / a;
        d = 0.25 * (r[1][0] - r[0][1]) / a;
    } else {
        double xd = 1 + r[0][0] - (r[1][1] + r[2][2]), yd = 1 + r[1][1] - (r[0][0] + r[2][2]),
               zd = 1 + r[2][2] - (r[0][0] + r[1][1]);
        if (xd > 1) {
            b = 0.5 * std::sqrt(xd), c = 0.25 * (r[0][1] + r[1][0]) / b, d = 0.25 * (r[0][2] + r[2][0]) / b,
            a = 0.25 * (r[2][1] - r[1][2]) / b;
        } else if (yd > 1) {
            c = 0.5 * std::sqrt(yd), b = 0.25 * (r[0][1] + r[1][0]) / c, d = 0.25 * (r[1][2] + r[2][1]) / c,
            a = 0.25 * (r[0][2] - r[2][0]) / c;
        } else {
            d = 0.5 * std::sqrt(zd), b = 0.25 * (r[0][2] + r[2][0]) / d, c = 0.25 * (r[1][2] + r[2][1]) / d,
            a = 0.25 * (r[1][0] - r[0][1]) / d;
        }
        if (a < 0) b = -b, c = -c, d = -d;
    }
    s.quatern = {b, c, d};
}

void expectCanonical(const Volume& v, const std::array<float, 3>& canonSpacing) {
    ASSERT_EQ(v.dims, kCanon);
    for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(v.spacing[size_t(a)], canonSpacing[size_t(a)], 1e-5) << "axis " << a;
    const double lo = v.sourceRange[0], hi = v.sourceRange[1];
    for (int z = 0; z < kCanon[2]; ++z)
        for (int y = 0; y < kCanon[1]; ++y)
            for (int x = 0; x < kCanon[0]; ++x) {
                double raw = lo + v.at(x, y, z) * (hi - lo);
                ASSERT_NEAR(raw, canonValue(x, y, z), 1e-3) << "voxel " << x << "," << y << "," << z;
            }
}

const std::vector<Storage> kStorages = {
    {{0, 1, 2}, {false, false, false}}, // already L, S, A
    {{0, 2, 1}, {true, false, false}},  // RAS: x = right, y = anterior, z = superior (the NIfTI default)
    {{0, 2, 1}, {false, true, false}},  // LPS (DICOM-like): x = left, y = posterior, z = superior
    {{2, 0, 1}, {true, false, true}},   // sagittal: x = posterior, y = left, z = inferior
    {{1, 2, 0}, {true, false, true}},   // coronal-ish: x = inferior, y = anterior, z = right
};

} // namespace

TEST(NiftiIo, SformOrientsEveryStorageUpright) {
    fs::path dir = test::tempDir();
    int n = 0;
    for (int version : {1, 2})
        for (const Storage& st : kStorages) {
            NiftiSpec s;
            s.version = version;
            std::array<long long, 3> d{};
            std::vector<double> values = storedValues(st, d);
            s.dim = {3, d[0], d[1], d[2], 1, 1, 1, 1};
            s.pixdim = {1.5, 2, 3};
            s.sformCode = 1;
            s.sform = storedAxes(st, s.pixdim);
            s.data = encode<float>(values, false);
            fs::path f = writeNifti(dir / numbered("s", n++, ".nii"), s);
            std::array<float, 3> canonSpacing{};
            for (int j = 0; j < 3; ++j)
                canonSpacing[size_t(st.canonAxis[size_t(j)])] = float(s.pixdim[size_t(j)]);
            SCOPED_TRACE(f.string());
            expectCanonical(loadVolume(f), canonSpacing);
        }
}

TEST(NiftiIo, QformOrientsEveryStorageUpright) {
    fs::path dir = test::tempDir();
    int n = 0;
    for (const Storage& st : kStorages) {
        NiftiSpec s;
        std::array<long long, 3> d{};
        std::vector<double> values = storedValues(st, d);
        s.dim = {3, d[0], d[1], d[2], 1, 1, 1, 1};
        s.pixdim = {2, 1, 0.5};
        s.qformCode = 1;
        toQuatern(storedAxes(st, s.pixdim), s);
        s.datatype = 4; // int16
        s.data = encode<int16_t>(values, false);
        fs::path f = writeNifti(dir / numbered("q", n++, ".nii"), s);
        std::array<float, 3> canonSpacing{};
        for (int j = 0; j < 3; ++j)
            canonSpacing[size_t(st.canonAxis[size_t(j)])] = float(s.pixdim[size_t(j)]);
        SCOPED_TRACE(f.string());
        Volume v = loadNifti(f);
        EXPECT_EQ(v.sourceType, VoxelType::Int16);
        expectCanonical(v, canonSpacing);
    }
}

TEST(NiftiIo, NoOrientationMeansRas) {
    // qform_code = sform_code = 0: voxel axes are R, A, S (the stored array is RAS).
    fs::path dir = test::tempDir();
    Storage ras{{0, 2, 1}, {true, false, false}};
    NiftiSpec s;
    std::array<long long, 3> d{};
    std::vector<double> values = storedValues(ras, d);
    s.dim = {3, d[0], d[1], d[2], 1, 1, 1, 1};
    s.data = encode<float>(values, false);
    expectCanonical(loadNifti(writeNifti(dir / "plain.nii", s)), {1, 1, 1});
}

TEST(NiftiIo, DataTypesByteOrdersGzipAndScaling) {
    fs::path dir = test::tempDir();
    Storage ras{{0, 2, 1}, {true, false, false}};
    std::array<long long, 3> d{};
    std::vector<double> values = storedValues(ras, d); // 1..546
    struct Case {
        int code;
        std::vector<unsigned char> (*enc)(const std::vector<double>&, bool);
        double scale; // values fit the type after this
    };
    const Case cases[] = {{2, encode<uint8_t>, 0.4},  {256, encode<int8_t>, 0.2},  {4, encode<int16_t>, 1},
                          {512, encode<uint16_t>, 1}, {8, encode<int32_t>, 1},     {768, encode<uint32_t>, 1},
                          {1024, encode<int64_t>, 1}, {1280, encode<uint64_t>, 1}, {16, encode<float>, 1},
                          {64, encode<double>, 1}};
    int n = 0;
    for (const Case& c : cases)
        for (bool big : {false, true})
            for (bool gz : {false, true}) {
                std::vector<double> scaled;
                for (double v : values)
                    scaled.push_back(std::floor(v * c.scale));
                NiftiSpec s;
                s.version = n % 2 ? 2 : 1;
                s.dim = {3, d[0], d[1], d[2], 1, 1, 1, 1};
                s.datatype = c.code;
                s.bigEndian = big;
                s.gz = gz;
                s.slope = 2;
                s.inter = -100;
                s.data = c.enc(scaled, big);
                fs::path f = writeNifti(dir / numbered("t", n++, gz ? ".nii.gz" : ".nii"), s);
                SCOPED_TRACE(f.string());
                Volume v = loadVolume(f);
                ASSERT_EQ(v.dims, kCanon);
                double lo = 1e30, hi = -1e30;
                for (double x : scaled)
                    lo = std::min(lo, 2 * x - 100), hi = std::max(hi, 2 * x - 100);
                EXPECT_DOUBLE_EQ(v.sourceRange[0], lo);
                EXPECT_DOUBLE_EQ(v.sourceRange[1], hi);
                EXPECT_EQ(v.sourceType, VoxelType::Float32); // scaled values are floats
                // Voxel (x, y, z) of the canonical frame holds the scaled value of canonValue.
                double expect = 2 * std::floor(canonValue(1, 2, 3) * c.scale) - 100;
                EXPECT_NEAR(lo + v.at(1, 2, 3) * (hi - lo), expect, 1e-3 * (hi - lo));
            }
}

TEST(NiftiIo, FourDWithOneVolumeAndTheName) {
    fs::path dir = test::tempDir();
    NiftiSpec s;
    s.dim = {4, 2, 2, 2, 1, 1, 1, 1};
    s.data = encode<float>({0, 1, 2, 3, 4, 5, 6, 7}, false);
    Volume v = loadVolume(writeNifti(dir / "brain.nii.gz", s));
    EXPECT_EQ(v.name, "brain");
    EXPECT_EQ(v.voxelCount(), 8u);
}

TEST(NiftiIoErrors, EveryBadHeader) {
    fs::path dir = test::tempDir();
    auto base = [] {
        NiftiSpec s;
        s.dim = {3, 2, 2, 2, 1, 1, 1, 1};
        s.data = encode<float>({0, 1, 2, 3, 4, 5, 6, 7}, false);
        return s;
    };
    struct Case {
        const char* name;
        std::function<void(NiftiSpec&)> edit;
        const char* message;
    };
    const std::vector<Case> cases = {
        {"magic", [](NiftiSpec& s) { s.magic = "xyz"; }, "bad magic"},
        {"ni1", [](NiftiSpec& s) { s.magic = "ni1"; }, "separate .img"},
        {"ni2", [](NiftiSpec& s) { s.version = 2, s.magic = "ni2\0\r\n\032\n"; }, "separate .img"},
        {"rgb", [](NiftiSpec& s) { s.datatype = 128; }, "unsupported NIfTI datatype 128"},
        {"timeseries", [](NiftiSpec& s) { s.dim = {4, 2, 2, 1, 2, 1, 1, 1}; }, "only one 3D volume"},
        {"dim0", [](NiftiSpec& s) { s.dim[0] = 9; }, "dim[0] is 9"},
        {"negative", [](NiftiSpec& s) { s.dim[2] = -2; }, "dims must be positive"},
        {"offset", [](NiftiSpec& s) { s.voxOffset = 100; }, "vox_offset"},
        {"truncated", [](NiftiSpec& s) { s.data.resize(20); }, "file has"},
        {"hostile", [](NiftiSpec& s) { s.version = 2, s.dim = {3, 2000, 2000, 500, 1, 1, 1, 1}; },
         "file has"},
        {"hostile-gz",
         [](NiftiSpec& s) { s.gz = true, s.version = 2, s.dim = {3, 2000, 2000, 500, 1, 1, 1, 1}; },
         "more than a"},
        {"truncated-gz", [](NiftiSpec& s) { s.gz = true, s.data.resize(20); }, "truncated NIfTI file"},
        {"nan",
         [](NiftiSpec& s) {
             s.data = encode<float>({0, 1, NAN, 3, 4, 5, 6, 7}, false);
         },
         "NaN/Inf"},
        {"pixdim", [](NiftiSpec& s) { s.sformCode = 1; }, "voxel size along axis 0"},
    };
    for (const Case& c : cases) {
        NiftiSpec s = base();
        c.edit(s);
        fs::path f = writeNifti(dir / (std::string(c.name) + (s.gz ? ".nii.gz" : ".nii")), s);
        SCOPED_TRACE(c.name);
        expectErrorContaining([&] { loadVolume(f); }, {f.string(), c.message});
    }
    // Shorter than any header; a header size that is neither 348 nor 540.
    fs::path tiny = dir / "tiny.nii";
    std::ofstream(tiny) << "hello";
    expectErrorContaining([&] { loadNifti(tiny); }, {tiny.string(), "shorter than the 348-byte"});
    fs::path odd = dir / "odd.nii";
    std::ofstream(odd) << std::string(400, 'x');
    expectErrorContaining([&] { loadNifti(odd); }, {odd.string(), "sizeof_hdr"});
    expectErrorContaining([&] { loadNifti(dir / "missing.nii"); }, {"missing.nii", "does not exist"});
}
