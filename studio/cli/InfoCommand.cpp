// eigenpack info PACK [--json] [--player-bench]: header, bytes by section, k statistics, and what
// the pack costs the runtime players (RuntimeFigures.h).
#include "CommandSupport.h"
#include "Commands.h"
#include "RuntimeFigures.h"
#include "eigenpack/core/PackInfo.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

namespace eigenpack::cli {

void addInfoCommand(CLI::App& app) {
    struct Options {
        std::string pack;
        bool json = false;
        bool playerBench = false;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand("info", "Print a pack's header, bytes by section and k statistics");
    cmd->add_option("pack", o->pack, "Pack file")->required();
    cmd->add_flag("--json", o->json, "Print one JSON object");
    cmd->add_flag("--player-bench", o->playerBench,
                  "Also measure the desktop player's frame time on this machine (eigenpack-player --bench)");
    cmd->callback([o] {
        LoadedPack p = loadPackFile(o->pack);
        const RuntimeFigures runtime = runtimeFigures(p.bytes, o->pack, o->playerBench);
        std::string text;
        if (o->json) {
            nlohmann::json j = nlohmann::json::parse(packInfoJson(p.model, p.bytes));
            j["runtime"] = runtimeFiguresJson(runtime);
            text = j.dump(2);
        } else {
            text = packInfoText(p.model, p.bytes);
            if (!text.empty() && text.back() != '\n') text += '\n';
            text += runtimeFiguresText(runtime);
        }
        std::fputs(text.c_str(), stdout);
        if (!text.empty() && text.back() != '\n') std::fputc('\n', stdout);
    });
}

} // namespace eigenpack::cli
