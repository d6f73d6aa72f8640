#include "eigenpack/core/CellGrid.h"

#include "eigenpack/player/Error.h"

#include <algorithm>
#include <string>

namespace eigenpack {

CellRect CellGrid::cellRect(int cell) const {
    int cols = columns();
    if (cell < 0 || cell >= cellCount())
        throw Error("cell grid: cell index " + std::to_string(cell) + " out of range");
    CellRect r;
    r.x = (cell % cols) * cellSize;
    r.y = (cell / cols) * cellSize;
    r.width = std::min(cellSize, imageWidth - r.x);
    r.height = std::min(cellSize, imageHeight - r.y);
    return r;
}

CellGrid makeCellGrid(int imageWidth, int imageHeight, int cellSize) {
    if (imageWidth < 1 || imageHeight < 1) {
        std::string m = "cell grid: image size ";
        m.append(std::to_string(imageWidth))
            .append("x")
            .append(std::to_string(imageHeight))
            .append(" is empty");
        throw Error(m);
    }
    if (cellSize < 1 || cellSize > kMaxCellSize) {
        std::string m = "cell grid: cell size must be 1..";
        m.append(std::to_string(kMaxCellSize)).append(", got ").append(std::to_string(cellSize));
        throw Error(m);
    }
    if (cellSize > imageWidth || cellSize > imageHeight) {
        std::string m = "cell grid: cell size ";
        m.append(std::to_string(cellSize))
            .append(" is larger than the ")
            .append(std::to_string(imageWidth))
            .append("x")
            .append(std::to_string(imageHeight))
            .append(" image");
        throw Error(m);
    }
    return CellGrid{imageWidth, imageHeight, cellSize};
}

std::vector<BlockModel> blockLayout(const CellGrid& grid, ChannelMode mode) {
    std::vector<BlockModel> blocks;
    int perCell = mode == ChannelMode::PerChannel ? 4 : 1;
    blocks.reserve(size_t(grid.cellCount()) * size_t(perCell));
    for (int cell = 0; cell < grid.cellCount(); ++cell) {
        CellRect r = grid.cellRect(cell);
        for (int c = 0; c < perCell; ++c) {
            BlockModel b;
            b.cell = cell;
            b.x = r.x;
            b.y = r.y;
            b.width = r.width;
            b.height = r.height;
            b.firstChannel = mode == ChannelMode::PerChannel ? c : 0;
            b.channelCount = mode == ChannelMode::PerChannel ? 1 : 4;
            blocks.push_back(std::move(b));
        }
    }
    return blocks;
}

void gatherBlock(const ImageSet& images, const BlockModel& block, std::span<float> out) {
    const size_t values = size_t(block.valueCount());
    if (out.size() != values * images.images.size()) {
        std::string m = "gather: buffer holds ";
        m.append(std::to_string(out.size()))
            .append(" floats, block needs ")
            .append(std::to_string(values * images.images.size()));
        throw Error(m);
    }
    if (block.channelCount < 1 || block.firstChannel < 0 || block.firstChannel + block.channelCount > 4)
        throw Error("gather: block channels out of range");
    for (size_t v = 0; v < images.images.size(); ++v) {
        const ImageRGBA& img = images.images[v];
        if (block.x < 0 || block.y < 0 || block.x + block.width > img.width ||
            block.y + block.height > img.height || img.rgba.size() != img.pixelCount() * 4) {
            std::string m = "gather: block at (";
            m.append(std::to_string(block.x)).append(", ").append(std::to_string(block.y));
            m.append(") lies outside the image of view ").append(std::to_string(v));
            throw Error(m);
        }
        float* dst = out.data() + v * values;
        for (int y = 0; y < block.height; ++y) {
            const float* row = img.pixel(block.x, block.y + y);
            for (int x = 0; x < block.width; ++x)
                for (int c = 0; c < block.channelCount; ++c)
                    *dst++ = row[x * 4 + block.firstChannel + c];
        }
    }
}

} // namespace eigenpack
