// The cell grid a view is cut into, and the blocks (cell x channel run) the PCA works on.
// Pixels; cells are cellSize x cellSize, row-major, clipped at the right / bottom edge.
#pragma once

#include "eigenpack/core/ImageSet.h"
#include "eigenpack/player/PackModel.h"

#include <span>
#include <vector>

namespace eigenpack {

// A cell's pixel rectangle (clipped to the image).
struct CellRect {
    int x = 0, y = 0;
    int width = 0, height = 0;
};

struct CellGrid {
    int imageWidth = 0;
    int imageHeight = 0;
    int cellSize = 0;

    int columns() const { return cellSize > 0 ? (imageWidth + cellSize - 1) / cellSize : 0; }
    int rows() const { return cellSize > 0 ? (imageHeight + cellSize - 1) / cellSize : 0; }
    int cellCount() const { return columns() * rows(); }
    // The rectangle of cell `cell` (row-major index), clipped at the image edges.
    CellRect cellRect(int cell) const;
};

// Largest accepted cell side: a block of 1024 x 1024 RGBA values is already far past what a
// PCA over views can afford; the bound also keeps values x views inside size_t arithmetic.
inline constexpr int kMaxCellSize = 1024;

// Throws Error when the image is empty, cellSize < 1, cellSize > kMaxCellSize or the cell is
// larger than the image in either direction.
CellGrid makeCellGrid(int imageWidth, int imageHeight, int cellSize);

// One block per cell (JointRgba) or four per cell, channels 0..3 in order, cell-major
// (PerChannel: block index = cell * 4 + channel). Only cell/x/y/width/height/firstChannel/
// channelCount are filled; kind and the rest keep their defaults.
std::vector<BlockModel> blockLayout(const CellGrid& grid, ChannelMode mode);

// Gathers one block's values for every view into `out`, a views x block.valueCount() row-major
// matrix: out[view * valueCount + (y * width + x) * channelCount + c] is the premultiplied
// channel firstChannel + c of pixel (block.x + x, block.y + y) of images[view].
// Throws Error when out has the wrong size or the block is outside an image.
void gatherBlock(const ImageSet& images, const BlockModel& block, std::span<float> out);

} // namespace eigenpack
