// eigenpack info PACK [--json]: header, bytes by section, k statistics.
#include "CommandSupport.h"
#include "Commands.h"

#include "eigenpack/core/PackInfo.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

namespace eigenpack::cli {

void addInfoCommand(CLI::App& app) {
    struct Options {
        std::string pack;
        bool json = false;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("info", "Print a pack's header, bytes by section and k statistics");
    cmd->add_option("pack", o->pack, "Pack file")->required();
    cmd->add_flag("--json", o->json, "Print one JSON object");
    cmd->callback([o] {
        LoadedPack p = loadPackFile(o->pack);
        std::string text = o->json ? packInfoJson(p.model, p.bytes) : packInfoText(p.model, p.bytes);
        std::fputs(text.c_str(), stdout);
        if (!text.empty() && text.back() != '\n') std::fputc('\n', stdout);
    });
}

} // namespace eigenpack::cli
