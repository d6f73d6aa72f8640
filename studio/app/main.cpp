// eigenpack-studio: the ImGui editor. See docs/studio.md.
//   eigenpack-studio [--project P] [--screenshot out.png --frames N] [--script FILE]
#include "App.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    eigenpack::studio::AppOptions o;
    CLI::App cli(
        "Eigenpack Studio: tune a volume's pack (transfer function, cell grid, budget) with live estimates");
    std::string project, screenshot, script;
    cli.add_option("--project", project, "Project file to open (default: projects/default/project.json)");
    cli.add_option("--screenshot", screenshot, "Write the window as PNG after --frames frames, then quit");
    cli.add_option("--frames", o.frames, "Frames to run before the screenshot / quitting (0: until closed)");
    cli.add_option("--script", script, "Run scripted UI actions (docs/studio.md)");
    cli.add_option("--autosave-seconds", o.autosaveSeconds,
                   "Autosave interval while there are unsaved changes");
    cli.add_option("--width", o.width, "Window width");
    cli.add_option("--height", o.height, "Window height");
    cli.add_option("--panel", o.panel, "Panel to show first: preview|tf|estimates|compare|bake");
    CLI11_PARSE(cli, argc, argv);
    o.project = project;
    o.screenshot = screenshot;
    o.script = script;
    if (!o.screenshot.empty() && o.frames <= 0) o.frames = 30;
    try {
        eigenpack::studio::App app(o);
        return app.run();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "eigenpack-studio: %s\n", e.what());
        return 1;
    }
}
