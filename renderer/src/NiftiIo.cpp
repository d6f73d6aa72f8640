// NIfTI-1 and NIfTI-2 reader (nifti.nimh.nih.gov/nifti-1, .../nifti-2): one .nii file (header,
// optional extensions, data from vox_offset), plain or gzip-compressed, either byte order.
// Orientation: the sform when sform_code > 0, else the qform (quaternion, qfac in pixdim[0])
// when qform_code > 0, else the identity; the voxels are then reordered to the anatomical frame
// of VolumeAxes.h so a head stands upright.
#include "VolumeAxes.h"
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#include <bit>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>
#include <zlib.h>

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

namespace {

constexpr size_t kNifti1HeaderBytes = 348, kNifti2HeaderBytes = 540;
// Deflate cannot shrink data by more than about 1032:1; a header asking for more voxel bytes
// than that from a compressed file is lying, and is refused before anything is allocated.
constexpr unsigned long long kMaxDeflateRatio = 1032;

struct GzCloser {
    void operator()(gzFile_s* f) const { gzclose(f); }
};

// Reads exactly n bytes (n may exceed the 2 GiB a gzread call takes); false when the file ends first.
bool readExactly(gzFile f, void* dst, size_t n) {
    auto* p = static_cast<unsigned char*>(dst);
    while (n > 0) {
        unsigned chunk = unsigned(std::min<size_t>(n, size_t(1) << 30));
        int got = gzread(f, p, chunk);
        if (got <= 0) return false;
        p += got;
        n -= size_t(got);
    }
    return true;
}

class HeaderView {
  public:
    HeaderView(const unsigned char* bytes, bool swap) : mBytes(bytes), mSwap(swap) {}
    template <class T> T get(size_t offset) const {
        unsigned char b[sizeof(T)];
        std::memcpy(b, mBytes + offset, sizeof(T));
        if (mSwap)
            for (size_t i = 0; i < sizeof(T) / 2; ++i)
                std::swap(b[i], b[sizeof(T) - 1 - i]);
        T v;
        std::memcpy(&v, b, sizeof(T));
        return v;
    }

  private:
    const unsigned char* mBytes;
    bool mSwap;
};

struct NiftiType {
    int code;
    const char* name;
    size_t bytes;
    VoxelType sourceType; // what Volume::sourceType reports when no scaling applies
};

constexpr NiftiType kTypes[] = {
    {2, "uint8", 1, VoxelType::UInt8},      {256, "int8", 1, VoxelType::Float32},
    {4, "int16", 2, VoxelType::Int16},      {512, "uint16", 2, VoxelType::UInt16},
    {8, "int32", 4, VoxelType::Float32},    {768, "uint32", 4, VoxelType::Float32},
    {1024, "int64", 8, VoxelType::Float32}, {1280, "uint64", 8, VoxelType::Float32},
    {16, "float32", 4, VoxelType::Float32}, {64, "float64", 8, VoxelType::Float32},
};

void convertAll(int code, const unsigned char* src, size_t n, bool swap, float* dst) {
    switch (code) {
    case 2:
        return decodeAs<uint8_t>(src, n, false, dst);
    case 256:
        return decodeAs<int8_t>(src, n, false, dst);
    case 4:
        return decodeAs<int16_t>(src, n, swap, dst);
    case 512:
        return decodeAs<uint16_t>(src, n, swap, dst);
    case 8:
        return decodeAs<int32_t>(src, n, swap, dst);
    case 768:
        return decodeAs<uint32_t>(src, n, swap, dst);
    case 1024:
        return decodeAs<int64_t>(src, n, swap, dst);
    case 1280:
        return decodeAs<uint64_t>(src, n, swap, dst);
    case 16:
        return decodeAs<float>(src, n, swap, dst);
    case 64:
        return decodeAs<double>(src, n, swap, dst);
    }
}

// The quaternion rotation of the NIfTI-1 standard (nifti1.h, "METHOD 2"), qfac on the third column.
Mat3 qformAxes(double b, double c, double d, double qfac, const std::array<double, 3>& pix) {
    double a = 1.0 - (b * b + c * c + d * d);
    a = a < 1e-7 ? 0.0 : std::sqrt(a);
    const double r[3][3] = {{a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
                            {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
                            {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
    Mat3 axes{};
    for (int j = 0; j < 3; ++j)
        for (int w = 0; w < 3; ++w)
            axes[size_t(j)][size_t(w)] = r[w][j] * pix[size_t(j)] * (j == 2 ? qfac : 1.0);
    return axes;
}

} // namespace

Volume loadNifti(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "NIfTI file does not exist");
    if (fs::is_directory(path, ec)) throw Error(path, "NIfTI file is a directory, not a file");
    const unsigned long long fileBytes = fs::file_size(path, ec);
    if (ec) throw Error(path, "cannot read the size of the NIfTI file");
    std::unique_ptr<gzFile_s, GzCloser> f(gzopen(path.c_str(), "rb"));
    if (!f) throw Error(path, "cannot open NIfTI file");
    gzbuffer(f.get(), 1 << 17);

    unsigned char hdr[kNifti2HeaderBytes] = {};
    if (!readExactly(f.get(), hdr, kNifti1HeaderBytes))
        throw Error(path, "not a NIfTI file: shorter than the 348-byte NIfTI-1 header");
    const bool compressed = gzdirect(f.get()) == 0;
    int32_t sizeofHdr;
    std::memcpy(&sizeofHdr, hdr, 4);
    const int32_t swapped = int32_t(__builtin_bswap32(uint32_t(sizeofHdr)));
    bool swap = false;
    int version = 0;
    if (sizeofHdr == 348 || swapped == 348) version = 1, swap = sizeofHdr != 348;
    if (sizeofHdr == 540 || swapped == 540) version = 2, swap = sizeofHdr != 540;
    if (version == 0)
        throw Error(path,
                    "not a NIfTI file: sizeof_hdr is " + std::to_string(sizeofHdr) + " (need 348 or 540)");
    if (std::endian::native == std::endian::big) swap = !swap;
    if (version == 2 &&
        !readExactly(f.get(), hdr + kNifti1HeaderBytes, kNifti2HeaderBytes - kNifti1HeaderBytes))
        throw Error(path, "truncated NIfTI-2 header: the file ends before 540 bytes");
    HeaderView h(hdr, swap);

    // Field offsets differ between the versions (nifti1.h / nifti2.h).
    std::array<long long, 8> dim{};
    std::array<double, 8> pixdim{};
    int datatype;
    double voxOffset, slope, inter;
    int qformCode, sformCode;
    double qb, qc, qd;
    Mat3 srow{};
    if (version == 1) {
        const char* magic = reinterpret_cast<const char*>(hdr + 344);
        if (std::memcmp(magic, "ni1\0", 4) == 0)
            throw Error(path, "NIfTI-1 header with a separate .img file (magic 'ni1') is not supported; "
                              "convert it to a single .nii");
        if (std::memcmp(magic, "n+1\0", 4) != 0)
            throw Error(path, "not a NIfTI-1 file: bad magic (need 'n+1')");
        for (int i = 0; i < 8; ++i) {
            dim[size_t(i)] = h.get<int16_t>(40 + 2 * size_t(i));
            pixdim[size_t(i)] = h.get<float>(76 + 4 * size_t(i));
        }
        datatype = h.get<int16_t>(70);
        voxOffset = h.get<float>(108);
        slope = h.get<float>(112);
        inter = h.get<float>(116);
        qformCode = h.get<int16_t>(252);
        sformCode = h.get<int16_t>(254);
        qb = h.get<float>(256), qc = h.get<float>(260), qd = h.get<float>(264);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                srow[size_t(r)][size_t(c)] = h.get<float>(280 + 16 * size_t(r) + 4 * size_t(c));
    } else {
        if (std::memcmp(hdr + 4, "ni2\0", 4) == 0)
            throw Error(path, "NIfTI-2 header with a separate .img file (magic 'ni2') is not supported; "
                              "convert it to a single .nii");
        if (std::memcmp(hdr + 4, "n+2\0", 4) != 0)
            throw Error(path, "not a NIfTI-2 file: bad magic (need 'n+2')");
        for (int i = 0; i < 8; ++i) {
            dim[size_t(i)] = h.get<int64_t>(16 + 8 * size_t(i));
            pixdim[size_t(i)] = h.get<double>(104 + 8 * size_t(i));
        }
        datatype = h.get<int16_t>(12);
        int64_t off = h.get<int64_t>(168);
        voxOffset = double(off);
        slope = h.get<double>(176);
        inter = h.get<double>(184);
        qformCode = h.get<int32_t>(344);
        sformCode = h.get<int32_t>(348);
        qb = h.get<double>(352), qc = h.get<double>(360), qd = h.get<double>(368);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                srow[size_t(r)][size_t(c)] = h.get<double>(400 + 32 * size_t(r) + 8 * size_t(c));
    }

    const long long ndim = dim[0];
    if (ndim < 1 || ndim > 7)
        throw Error(path, "malformed NIfTI header: dim[0] is " + std::to_string(ndim) + " (need 1..7)");
    std::array<long long, 3> rawDims{1, 1, 1};
    for (int i = 1; i <= 3 && i <= ndim; ++i)
        rawDims[size_t(i - 1)] = dim[size_t(i)];
    for (int i = 4; i <= ndim; ++i)
        if (dim[size_t(i)] != 1)
            throw Error(path, "NIfTI dimension " + std::to_string(i) + " has " +
                                  std::to_string(dim[size_t(i)]) +
                                  " entries: only one 3D volume is supported (a time series or vector "
                                  "field is not)");
    std::array<int, 3> dims = checkDims(rawDims, path);

    const NiftiType* type = nullptr;
    for (const NiftiType& t : kTypes)
        if (t.code == datatype) type = &t;
    if (!type)
        throw Error(path, "unsupported NIfTI datatype " + std::to_string(datatype) +
                              " (supported: uint8, int8, int16, uint16, int32, uint32, int64, uint64, "
                              "float32, float64; not RGB or complex)");

    const unsigned long long headerBytes = version == 1 ? kNifti1HeaderBytes : kNifti2HeaderBytes;
    if (!std::isfinite(voxOffset) || voxOffset < double(headerBytes) || voxOffset > 1e18)
        throw Error(path, "malformed NIfTI header: vox_offset " + std::to_string(voxOffset) +
                              " lies before the end of the header (" + std::to_string(headerBytes) + ")");
    const unsigned long long offset = (unsigned long long)voxOffset;
    const size_t n = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
    const unsigned long long need = (unsigned long long)n * type->bytes;
    // Sizes against the file's bytes before allocating anything.
    if (!compressed && offset + need > fileBytes)
        throw Error(path, "NIfTI data need " + std::to_string(need) + " bytes from offset " +
                              std::to_string(offset) + " (" + dimsText(dims) + " " + type->name +
                              "), but the file has " + std::to_string(fileBytes) + " bytes");
    if (compressed && (offset + need) / kMaxDeflateRatio > fileBytes)
        throw Error(path, "NIfTI header asks for " + std::to_string(need) + " bytes of " + dimsText(dims) +
                              " " + type->name + " data, more than a " + std::to_string(fileBytes) +
                              "-byte gzip file can hold");

    if (gzseek(f.get(), z_off_t(offset), SEEK_SET) != z_off_t(offset))
        throw Error(path, "truncated NIfTI file: it ends before vox_offset " + std::to_string(offset));
    std::vector<unsigned char> raw(static_cast<size_t>(need));
    if (!readExactly(f.get(), raw.data(), raw.size())) {
        int err = 0;
        const char* msg = gzerror(f.get(), &err);
        if (err != Z_OK && err != Z_BUF_ERROR)
            throw Error(path, std::string("bad gzip stream: ") + (msg ? msg : "unknown error"));
        throw Error(path, "truncated NIfTI file: the data (" + dimsText(dims) + " " + type->name + " = " +
                              std::to_string(need) + " bytes from offset " + std::to_string(offset) +
                              ") run past its end");
    }
    std::vector<float> values(n);
    convertAll(type->code, raw.data(), n, swap, values.data());
    raw = {};
    requireFinite(values, dims, path);

    VoxelType sourceType = type->sourceType;
    if (std::isfinite(slope) && slope != 0 && std::isfinite(inter) && (slope != 1 || inter != 0)) {
        for (float& v : values)
            v = float(double(v) * slope + inter);
        sourceType = VoxelType::Float32;
        requireFinite(values, dims, path);
    }

    // Voxel axes in RAS (mm per voxel step) and the spacing.
    std::array<double, 3> pix{};
    for (int i = 0; i < 3; ++i)
        pix[size_t(i)] = i < ndim ? std::abs(pixdim[size_t(i + 1)]) : 1.0;
    Mat3 axes{};
    if (sformCode > 0) {
        for (int j = 0; j < 3; ++j)
            for (int w = 0; w < 3; ++w)
                axes[size_t(j)][size_t(w)] = srow[size_t(w)][size_t(j)];
        for (int j = 0; j < 3; ++j) {
            const auto& d = axes[size_t(j)];
            pix[size_t(j)] = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        }
    } else if (qformCode > 0) {
        double qfac = pixdim[0] < 0 ? -1.0 : 1.0;
        axes = qformAxes(qb, qc, qd, qfac, pix);
    } else {
        axes = {{{pix[0], 0, 0}, {0, pix[1], 0}, {0, 0, pix[2]}}};
    }
    std::array<float, 3> spacing{};
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(pix[size_t(i)]) || !(pix[size_t(i)] > 0))
            throw Error(path, "malformed NIfTI header: voxel size along axis " + std::to_string(i) +
                                  " is not positive (pixdim / srow)");
        spacing[size_t(i)] = float(pix[size_t(i)]);
    }
    permuteAxes(values, dims, spacing, axesTowards(axes, kAnatomicalFromRas, path));

    std::string name = path.filename().string();
    for (const char* suffix : {".gz", ".nii"})
        if (lower(name).ends_with(suffix)) name.resize(name.size() - std::strlen(suffix));
    return volumeFromOwnedValues(std::move(values), dims, spacing, sourceType, options, name);
}

} // namespace eigenpack
