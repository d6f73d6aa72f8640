// eigenpack-player: plays a pack on the desktop (see PlayerOptions.cpp for the command line).
#include "PlayerApp.h"
#include "PlayerOptions.h"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    try {
        const auto options = eigenpack::desktop::parsePlayerOptions(argc, argv);
        if (!options) return 0;
        eigenpack::desktop::PlayerApp app(*options);
        return app.run();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "eigenpack-player: %s\n", e.what());
        return 1;
    }
}
