// OpenVDB reader (libopenvdb-dev): one float grid of a .vdb file, its active voxels' bounding
// box densified. Houdini, Blender and EmberGen write smoke and fire as a float grid "density".
#include "VolumeIoDetail.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/VolumeIo.h"

#ifdef EIGENPACK_WITH_OPENVDB
#include "VdbPrecheck.h"
#include "VolumeAxes.h"

#include <cmath>
#include <limits>
#include <openvdb/io/File.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#endif

namespace eigenpack {
namespace fs = std::filesystem;
using namespace volumeio;

#ifndef EIGENPACK_WITH_OPENVDB

Volume loadOpenVdb(const fs::path& path, const VolumeLoadOptions&) {
    throw Error(path, "this build has no OpenVDB support (install libopenvdb-dev and rebuild)");
}

#else

namespace {

std::string mib(unsigned long long bytes) {
    bytes = std::min(bytes, std::numeric_limits<unsigned long long>::max() >> 1);
    return std::to_string((bytes + (1 << 20) - 1) >> 20) + " MiB";
}
// The size of `voxels` dense float32 values (voxels may be saturated).
std::string denseMib(unsigned long long voxels) {
    return mib(std::min(voxels, std::numeric_limits<unsigned long long>::max() / 8) * sizeof(float));
}

// Dims of the inclusive box [lo, hi] (0 where empty), in 64 bits; their product saturates.
std::array<long long, 3> boxDims(const std::array<long long, 3>& lo, const std::array<long long, 3>& hi) {
    std::array<long long, 3> d{};
    for (size_t a = 0; a < 3; ++a)
        d[a] = std::max(0LL, hi[a] - lo[a] + 1);
    return d;
}
unsigned long long boxVoxels(const std::array<long long, 3>& dims) {
    unsigned long long v = 1;
    for (long long d : dims) {
        if (d != 0 && v > std::numeric_limits<unsigned long long>::max() / (unsigned long long)d)
            return std::numeric_limits<unsigned long long>::max();
        v *= (unsigned long long)d;
    }
    return v;
}

std::string gridList(const openvdb::GridPtrVec& grids) {
    std::string s;
    for (const auto& g : grids) {
        if (!s.empty()) s += ", ";
        s += (g->getName().empty() ? std::string("(unnamed)") : g->getName()) + " (" + g->valueType() + ")";
    }
    return s.empty() ? "none" : s;
}

// File::readGrid(name) finds its descriptor by the grid name without the unique suffix
// (GridDescriptor::stripSuffix: the first of several in file order unless the name says "[N]"),
// then reads its tree or that of its instance parent (found the same way). Whichever of those
// descriptors OpenVDB takes, its tree must be a float tree checkVdbStructure walked: every
// descriptor of that grid name, and every descriptor of each one's parent's, is checked.
void requireCheckedTree(const std::vector<VdbGridEntry>& entries, const std::string& name,
                        const fs::path& path) {
    using openvdb::io::GridDescriptor;
    auto matching = [&](const std::string& unique) {
        std::vector<const VdbGridEntry*> found;
        const std::string stem = GridDescriptor::stripSuffix(unique);
        for (const VdbGridEntry& e : entries)
            if (GridDescriptor::stripSuffix(e.uniqueName) == stem) found.push_back(&e);
        return found;
    };
    const std::vector<const VdbGridEntry*> grids = matching(GridDescriptor::stringAsUniqueName(name));
    if (grids.empty()) throw Error(path, "no grid descriptor named '" + printable(name) + "'");
    for (const VdbGridEntry* g : grids) {
        std::vector<const VdbGridEntry*> trees{g};
        if (!g->instanceParent.empty()) {
            trees = matching(g->instanceParent);
            if (trees.empty())
                throw Error(path, "grid '" + printable(name) + "' shares the tree of '" +
                                      printable(GridDescriptor::nameAsString(g->instanceParent)) +
                                      "', which is missing");
        }
        for (const VdbGridEntry* t : trees) {
            if (!t->instanceParent.empty())
                throw Error(path, "grid '" + printable(name) + "' shares the tree of '" +
                                      printable(GridDescriptor::nameAsString(t->uniqueName)) +
                                      "', which is itself an instance");
            if (!t->floatTreeChecked)
                throw Error(path, "grid '" + printable(name) + "' is stored as a " + printable(t->type) +
                                      " tree; only float grids are read");
        }
    }
}

} // namespace

Volume loadOpenVdb(const fs::path& path, const VolumeLoadOptions& options) {
    checkWindow(options, path);
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "OpenVDB file does not exist");
    if (fs::is_directory(path, ec)) throw Error(path, "OpenVDB file is a directory, not a file");
    // Every size OpenVDB will read is checked against the file first: it allocates them unchecked.
    const std::vector<VdbGridEntry> entries = checkVdbStructure(path);
    openvdb::initialize();

    openvdb::FloatGrid::Ptr grid;
    std::string name;
    try {
        openvdb::io::File file(path.string());
        file.open(false); // no delayed loading: the file is read now, not memory-mapped
        openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
        const openvdb::GridBase* chosen = nullptr;
        if (!options.grid.empty()) {
            for (const auto& g : *meta)
                if (g->getName() == options.grid) chosen = g.get();
            if (!chosen)
                throw Error(path, "no grid named '" + options.grid +
                                      "' (grids in the file: " + gridList(*meta) + ")");
        } else {
            for (const auto& g : *meta)
                if (g->getName() == "density") chosen = g.get();
            if (!chosen) {
                const openvdb::GridBase* onlyFloat = nullptr;
                int floats = 0;
                for (const auto& g : *meta)
                    if (g->valueType() == "float") onlyFloat = g.get(), ++floats;
                if (floats == 1) chosen = onlyFloat;
            }
            if (!chosen)
                throw Error(path,
                            "no grid named 'density' and no single float grid to take instead; choose one "
                            "with --grid NAME / volume.grid (grids in the file: " +
                                gridList(*meta) + ")");
        }
        name = chosen->getName();
        if (chosen->valueType() != "float")
            throw Error(
                path, "grid '" + name + "' holds " + chosen->valueType() +
                          " values; only float grids are read (grids in the file: " + gridList(*meta) + ")");
        // The stored bounding box (file metadata) bounds the dense box before any voxel is read.
        if (openvdb::Vec3IMetadata::ConstPtr lo =
                chosen->getMetadata<openvdb::Vec3IMetadata>("file_bbox_min"),
            hi = chosen->getMetadata<openvdb::Vec3IMetadata>("file_bbox_max");
            lo && hi) {
            const unsigned long long voxels =
                boxVoxels(boxDims({lo->value()[0], lo->value()[1], lo->value()[2]},
                                  {hi->value()[0], hi->value()[1], hi->value()[2]}));
            if (voxels > options.maxDenseBytes / sizeof(float))
                throw Error(path, "grid '" + name + "' spans " + std::to_string(voxels) + " voxels (" +
                                      denseMib(voxels) + " dense float32), beyond the bound of " +
                                      mib(options.maxDenseBytes));
        }
        requireCheckedTree(entries, name, path);
        openvdb::GridBase::Ptr base = file.readGrid(name);
        file.close();
        grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        if (!grid) throw Error(path, "grid '" + name + "' is not a float grid");
    } catch (const Error&) {
        throw;
    } catch (const openvdb::Exception& e) {
        throw Error(path, std::string("cannot read OpenVDB file: ") + e.what());
    } catch (const std::exception& e) {
        throw Error(path, std::string("cannot read OpenVDB file: ") + e.what());
    }

    if (!grid->transform().isLinear())
        throw Error(path, "grid '" + name +
                              "' has a non-linear (frustum) transform; only linear ones are supported");
    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    if (box.empty()) throw Error(path, "grid '" + name + "' has no active voxels");
    // copyToDense splits the box at (min + max) / 2 in int32: beyond +-2^30 that overflows.
    constexpr int kMaxIndex = 1 << 30;
    for (int a = 0; a < 3; ++a)
        if (box.min()[a] < -kMaxIndex || box.max()[a] >= kMaxIndex)
            throw Error(path, "grid '" + name + "' has active voxels at index " +
                                  std::to_string(box.min()[a]) + " to " + std::to_string(box.max()[a]) +
                                  " on axis " + std::string(1, "xyz"[a]) +
                                  ", beyond the +-2^30 this reader takes");
    // In 64 bits: a box spanning most of the int32 range overflows openvdb::CoordBBox::dim().
    const std::array<long long, 3> rawDims =
        boxDims({box.min().x(), box.min().y(), box.min().z()}, {box.max().x(), box.max().y(), box.max().z()});
    const unsigned long long voxels = boxVoxels(rawDims);
    if (voxels > options.maxDenseBytes / sizeof(float))
        throw Error(path, "grid '" + name + "' has an active box of " + std::to_string(rawDims[0]) + "x" +
                              std::to_string(rawDims[1]) + "x" + std::to_string(rawDims[2]) + " voxels (" +
                              denseMib(voxels) + " dense float32), beyond the bound of " +
                              mib(options.maxDenseBytes));
    std::array<int, 3> dims = checkDims(rawDims, path);

    std::vector<float> values(static_cast<size_t>(voxels));
    // LayoutXYZ: x fastest, as Volume stores it.
    openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ> dense(box, values.data());
    openvdb::tools::copyToDense(*grid, dense);
    requireFinite(values, dims, path);

    const openvdb::Vec3d voxel = grid->voxelSize();
    std::array<float, 3> spacing{};
    for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(voxel[a]) || !(voxel[a] > 0))
            throw Error(path, "grid '" + name + "' has a voxel size that is not positive");
        spacing[size_t(a)] = float(voxel[a]);
    }
    VoxelType sourceType = VoxelType::Float32;
    return volumeFromOwnedValues(std::move(values), dims, spacing, sourceType, options,
                                 path.stem().string() + (name == "density" ? "" : ":" + name));
}

#endif

} // namespace eigenpack
