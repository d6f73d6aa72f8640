// eigenpack: the command-line face of Eigenpack Studio. Every command is a thin layer over
// core + renderer; errors print one line naming the problem and the file, exit status 1.
#include "Commands.h"
#include "eigenpack/player/Error.h"

#include <CLI/CLI.hpp>
#include <cstdio>

int main(int argc, char** argv) {
    CLI::App app{"Eigenpack Studio: volumes to compact, real-time PCA view packs"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "eigenpack 0.1.0");
    eigenpack::cli::addRenderCommand(app);
    eigenpack::cli::addBakeCommand(app);
    eigenpack::cli::addEvalCommand(app);
    eigenpack::cli::addExtractCommand(app);
    eigenpack::cli::addInfoCommand(app);
    eigenpack::cli::addReportCommand(app);
    eigenpack::cli::addBenchCommand(app);
    eigenpack::cli::addExportWebCommand(app);
    eigenpack::cli::addImportCommand(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const eigenpack::Error& e) {
        std::fprintf(stderr, "eigenpack: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "eigenpack: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
