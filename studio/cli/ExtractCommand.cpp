// eigenpack extract PACK --view N -o FILE.png|.exr: one reconstructed view.
#include "CommandSupport.h"
#include "Commands.h"
#include "eigenpack/io/ImageIo.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/player/Reconstructor.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

namespace eigenpack::cli {

void addExtractCommand(CLI::App& app) {
    struct Options {
        std::string pack;
        int view = 0;
        std::string out;
        std::string seams;
        int seamKernel = 3;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("extract", "Reconstruct one view of a pack into a PNG or EXR file");
    cmd->add_option("pack", o->pack, "Pack file")->required();
    cmd->add_option("--view", o->view, "View index")->required();
    cmd->add_option("-o,--out", o->out, "Output image (.png or .exr)")->required();
    addSeamOption(*cmd, o->seams, o->seamKernel);
    cmd->callback([o] {
        LoadedPack p = loadPackFile(o->pack);
        if (o->view < 0 || o->view >= p.model.viewCount())
            throw Error(o->pack, "view " + std::to_string(o->view) + " out of range (pack has " +
                                     std::to_string(p.model.viewCount()) + " views)");
        ImageRGBA image = reconstructView(p.model, o->view);
        smoothSeams(image, p.model.cellSize, seamSmoothingFrom(o->seams, o->seamKernel));
        writeImage(o->out, image);
        const auto& azEl = p.model.viewAzEl[size_t(o->view)];
        std::printf("view %d (azimuth %.1f, elevation %.1f) -> %s\n", o->view, azEl[0], azEl[1],
                    o->out.c_str());
    });
}

} // namespace eigenpack::cli
