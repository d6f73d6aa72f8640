#include "eigenpack/core/PackInfo.h"

#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/PackReader.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace eigenpack {

namespace {

const char* channelModeName(ChannelMode mode) {
    return mode == ChannelMode::PerChannel ? "per_channel" : "joint_rgba";
}
// How the basis rows are stored: "float" (in `storage`), "levels" (coded integer levels,
// basisStorage 3/4/5/7) or "transform" (DCT-coded levels, basisStorage 6 or 8).
const char* basisCodingName(const PackModel& model) {
    return !model.quantizedBasis ? "float" : model.transformedBasis ? "transform" : "levels";
}

const char* storageName(StorageType storage) {
    return storage == StorageType::Float16 ? "fp16" : "fp32";
}

std::string formatDouble(double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.4g", v);
    return buffer;
}

} // namespace

std::vector<SectionBytes> bytesBySection(std::span<const std::byte> packBytes) {
    const PackLayout layout = readPackLayout(packBytes, "pack");
    std::vector<SectionBytes> out;
    out.push_back({"header", kPackHeaderSize});
    out.push_back({"section table", uint64_t(layout.header.sectionCount) * kPackSectionEntrySize});
    uint64_t used = out[0].bytes + out[1].bytes;
    for (const PackSectionEntry& e : layout.sections) {
        out.push_back({packFourCcName(e.id), e.size});
        used += e.size;
    }
    out.push_back({"padding", uint64_t(packBytes.size()) - used});
    return out;
}

double meanK(const PackModel& model) {
    if (model.blocks.empty()) return 0;
    uint64_t total = 0;
    for (const BlockModel& b : model.blocks)
        total += uint64_t(b.k);
    return double(total) / double(model.blocks.size());
}

PackKStats packKStats(const PackModel& model) {
    PackKStats s;
    if (model.blocks.empty()) return s;
    std::vector<int> ks;
    ks.reserve(model.blocks.size());
    double discarded = 0, total = 0;
    for (const BlockModel& b : model.blocks) {
        ks.push_back(b.k);
        s.totalK += uint64_t(b.k);
        s.emptyBlocks += b.kind == BlockKind::Empty;
        s.constantBlocks += b.kind == BlockKind::Constant;
        s.pcaBlocks += b.kind == BlockKind::Pca;
        discarded += b.discardedEnergy;
        total += b.totalEnergy;
    }
    std::sort(ks.begin(), ks.end());
    const size_t n = ks.size();
    s.minK = ks.front();
    s.maxK = ks.back();
    s.meanK = meanK(model);
    s.medianK = n % 2 ? ks[n / 2] : 0.5 * (ks[n / 2 - 1] + ks[n / 2]);
    s.retainedEnergy = total > 0 ? 1.0 - discarded / total : 1.0;
    return s;
}

std::string packInfoText(const PackModel& model, std::span<const std::byte> packBytes) {
    const PackLayout layout = readPackLayout(packBytes, "pack");
    const PackKStats k = packKStats(model);
    std::string s;
    s.append("pack format v").append(std::to_string(layout.header.version)).append(", ");
    s.append(std::to_string(packBytes.size())).append(" bytes\n");
    s.append("image ")
        .append(std::to_string(model.imageWidth))
        .append("x")
        .append(std::to_string(model.imageHeight));
    s.append(", cell ").append(std::to_string(model.cellSize)).append(", grid ");
    s.append(std::to_string(model.gridColumns())).append("x").append(std::to_string(model.gridRows()));
    s.append(", channels ").append(channelModeName(model.channelMode));
    s.append(", storage ").append(storageName(model.storage));
    if (model.scoreStep > 0) {
        char step[32];
        std::snprintf(step, sizeof step, "%.4g", double(model.scoreStep));
        s.append(" (scores quantised, step ").append(step).append("; basis ");
        s.append(!model.quantizedBasis ? storageName(model.storage)
                 : model.transformedBasis
                     ? (model.transformChannelDifferences ? "DCT-coded levels, channel differences"
                                                          : "DCT-coded levels")
                 : model.basisAlphaFactor > 1 ? "coded levels, alpha coarser"
                                              : "coded levels");
        s.append(")\n");
    } else {
        s.append(" (scores fp32)\n");
    }
    s.append(std::to_string(model.viewCount())).append(" views, ");
    if (model.viewLayout != ViewLayout::AzimuthElevation) // section VSET
        s.append(viewLayoutName(model.viewLayout))
            .append(" ")
            .append(std::to_string(model.viewLayoutSide))
            .append("x")
            .append(std::to_string(model.viewLayoutSide))
            .append(", ");
    s.append(std::to_string(model.blocks.size())).append(" blocks, ");
    s.append(std::to_string(model.scoresPerView)).append(" scores per view\n");
    s.append("bytes by section:\n");
    for (const SectionBytes& b : bytesBySection(packBytes)) {
        char line[96];
        std::snprintf(line, sizeof line, "  %-14s %14llu  %5.1f%%\n", b.id.c_str(),
                      static_cast<unsigned long long>(b.bytes),
                      packBytes.empty() ? 0.0 : 100.0 * double(b.bytes) / double(packBytes.size()));
        s.append(line);
    }
    s.append("k over all blocks: min ").append(std::to_string(k.minK));
    s.append(", mean ").append(formatDouble(k.meanK));
    s.append(", median ").append(formatDouble(k.medianK));
    s.append(", max ").append(std::to_string(k.maxK));
    s.append(", total ").append(std::to_string(k.totalK)).append("\n");
    s.append("blocks: ").append(std::to_string(k.emptyBlocks)).append(" empty, ");
    s.append(std::to_string(k.constantBlocks)).append(" constant, ");
    s.append(std::to_string(k.pcaBlocks)).append(" pca\n");
    s.append("retained energy: ").append(formatDouble(k.retainedEnergy)).append("\n");
    return s;
}

std::string packInfoJson(const PackModel& model, std::span<const std::byte> packBytes) {
    const PackLayout layout = readPackLayout(packBytes, "pack");
    const PackKStats k = packKStats(model);
    nlohmann::ordered_json j;
    j["format_version"] = layout.header.version;
    j["image_width"] = model.imageWidth;
    j["image_height"] = model.imageHeight;
    j["cell_size"] = model.cellSize;
    j["grid_columns"] = model.gridColumns();
    j["grid_rows"] = model.gridRows();
    j["channel_mode"] = channelModeName(model.channelMode);
    j["storage"] = storageName(model.storage);
    j["score_storage"] = model.scoreStep > 0 ? "quantized" : "fp32";
    if (model.scoreStep > 0) j["score_step"] = model.scoreStep;
    j["basis_coding"] = basisCodingName(model);
    if (model.quantizedBasis && model.basisAlphaFactor > 1) j["basis_alpha_factor"] = model.basisAlphaFactor;
    j["view_count"] = model.viewCount();
    if (model.viewLayout != ViewLayout::AzimuthElevation) { // section VSET
        j["view_layout"] = viewLayoutName(model.viewLayout);
        j["view_layout_side"] = model.viewLayoutSide;
    }
    j["block_count"] = model.blocks.size();
    j["scores_per_view"] = model.scoresPerView;
    nlohmann::ordered_json bytes = nlohmann::ordered_json::object();
    for (const SectionBytes& b : bytesBySection(packBytes))
        bytes[b.id] = b.bytes;
    j["bytes_by_section"] = bytes;
    j["pack_bytes"] = packBytes.size();
    j["k"] = {
        {"min", k.minK}, {"mean", k.meanK}, {"median", k.medianK}, {"max", k.maxK}, {"total", k.totalK}};
    j["blocks"] = {{"empty", k.emptyBlocks}, {"constant", k.constantBlocks}, {"pca", k.pcaBlocks}};
    j["retained_energy"] = k.retainedEnergy;
    return j.dump();
}

} // namespace eigenpack
