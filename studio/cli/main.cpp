// eigenpack: the command-line face of Eigenpack Studio. Every command is a thin layer over
// core + renderer; errors print one line naming the problem and the file, exit status 1.
#include "Commands.h"
#include "eigenpack/player/Error.h"

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>

// Out of memory: the readers bound what a file may ask for and name the file, but a request the
// bounds allow can still exceed this machine's memory. The replaced operator new remembers the
// size of the request that failed, so the one-line error says how much was asked for; main names
// the command and its arguments (the files).
namespace {
std::atomic<size_t> gFailedAllocation{0};

void* allocateOrThrow(size_t n) {
    for (;;) {
        if (void* p = std::malloc(n ? n : 1)) return p;
        if (std::new_handler h = std::get_new_handler())
            h();
        else {
            gFailedAllocation.store(n);
            throw std::bad_alloc();
        }
    }
}
} // namespace

void* operator new(size_t n) {
    return allocateOrThrow(n);
}
void* operator new[](size_t n) {
    return allocateOrThrow(n);
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, size_t) noexcept {
    std::free(p);
}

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
    } catch (const std::bad_alloc&) {
        std::string command;
        for (int i = 1; i < argc; ++i)
            command.append(i > 1 ? " " : "").append(argv[i]);
        std::fprintf(stderr, "eigenpack: error: out of memory: %zu bytes asked for (eigenpack %s)\n",
                     gFailedAllocation.load(), command.c_str());
        return 1;
    } catch (const eigenpack::Error& e) {
        std::fprintf(stderr, "eigenpack: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "eigenpack: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
