#include "eigenpack/renderer/Orientation.h"

#include <array>

namespace eigenpack {

std::optional<UpAxis> upAxisFromName(std::string_view n) {
    if (n == "+y" || n == "y") return UpAxis::PlusY;
    if (n == "-y") return UpAxis::MinusY;
    if (n == "+z" || n == "z") return UpAxis::PlusZ;
    if (n == "-z") return UpAxis::MinusZ;
    if (n == "+x" || n == "x") return UpAxis::PlusX;
    if (n == "-x") return UpAxis::MinusX;
    return std::nullopt;
}

const char* toString(UpAxis a) {
    switch (a) {
    case UpAxis::PlusY:
        return "+y";
    case UpAxis::MinusY:
        return "-y";
    case UpAxis::PlusZ:
        return "+z";
    case UpAxis::MinusZ:
        return "-z";
    case UpAxis::PlusX:
        return "+x";
    case UpAxis::MinusX:
        return "-x";
    }
    return "?";
}

Volume reorientUp(const Volume& v, UpAxis up) {
    // For each new axis (x', y', z'): which old axis it reads and whether it runs backwards.
    // Every mapping is a proper rotation (determinant +1), so nothing is mirrored.
    struct Axis {
        int source;
        bool flip;
    };
    std::array<Axis, 3> map;
    switch (up) {
    case UpAxis::PlusY:
        return v;
    case UpAxis::MinusY:
        map = {{{0, true}, {1, true}, {2, false}}};
        break; // rotate 180 deg about z
    case UpAxis::PlusZ:
        map = {{{0, false}, {2, false}, {1, true}}};
        break; // y' = z, z' = -y
    case UpAxis::MinusZ:
        map = {{{0, false}, {2, true}, {1, false}}};
        break; // y' = -z, z' = y
    case UpAxis::PlusX:
        map = {{{1, true}, {0, false}, {2, false}}};
        break; // x' = -y, y' = x
    case UpAxis::MinusX:
        map = {{{1, false}, {0, true}, {2, false}}};
        break; // x' = y, y' = -x
    }
    Volume out = v;
    for (int a = 0; a < 3; ++a) {
        out.dims[size_t(a)] = v.dims[size_t(map[size_t(a)].source)];
        out.spacing[size_t(a)] = v.spacing[size_t(map[size_t(a)].source)];
    }
    const size_t nx = size_t(out.dims[0]), ny = size_t(out.dims[1]), nz = size_t(out.dims[2]);
    std::array<size_t, 3> strideOld{1, size_t(v.dims[0]), size_t(v.dims[0]) * size_t(v.dims[1])};
    std::array<size_t, 3> sizeOld{size_t(v.dims[0]), size_t(v.dims[1]), size_t(v.dims[2])};
    for (size_t z = 0; z < nz; ++z)
        for (size_t y = 0; y < ny; ++y)
            for (size_t x = 0; x < nx; ++x) {
                std::array<size_t, 3> nw{x, y, z};
                size_t src = 0;
                for (int a = 0; a < 3; ++a) {
                    const Axis& m = map[size_t(a)];
                    size_t i = m.flip ? sizeOld[size_t(m.source)] - 1 - nw[size_t(a)] : nw[size_t(a)];
                    src += i * strideOld[size_t(m.source)];
                }
                out.data[(z * ny + y) * nx + x] = v.data[src];
            }
    return out;
}

} // namespace eigenpack
