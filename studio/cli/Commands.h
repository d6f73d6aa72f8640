// The `eigenpack` sub-commands: each registers itself on the CLI11 app and runs when chosen.
#pragma once

namespace CLI {
class App;
}

namespace eigenpack::cli {

void addRenderCommand(CLI::App& app);
void addBakeCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);
void addExtractCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addExportWebCommand(CLI::App& app);
void addImportCommand(CLI::App& app);

} // namespace eigenpack::cli
