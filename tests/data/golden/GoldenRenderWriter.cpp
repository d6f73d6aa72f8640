// Writes tests/data/golden-render.u16 with the ray caster it is linked with (make-golden-render.sh
// links the one of an old commit): kViews views of GoldenRenderScene.h, kImageSize^2 RGBA each,
// every premultiplied value as round(v * 65535), uint16 little-endian (x86), view after view.
#include "GoldenRenderScene.h"

#include <cstdint>
#include <cstdio>

using namespace eigenpack;

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s OUT.u16\n", argv[0]);
        return 2;
    }
    const Volume floats = golden::renderSceneVolume(false), bytes = golden::renderSceneVolume(true);
    std::vector<uint16_t> out;
    for (int view = 0; view < golden::kViews; ++view) {
        const golden::RenderSceneView s = golden::renderSceneView(view, floats);
        const Volume& volume = s.quantised ? bytes : floats;
        ImageRGBA im = RayCaster(volume, golden::renderSceneTf(), s.settings)
                           .render(s.camera, golden::kImageSize, golden::kImageSize);
        for (float v : im.rgba)
            out.push_back(uint16_t(std::nearbyint(std::clamp(v, 0.0f, 1.0f) * 65535.0f)));
    }
    FILE* f = std::fopen(argv[1], "wb");
    if (!f || std::fwrite(out.data(), sizeof(uint16_t), out.size(), f) != out.size() || std::fclose(f) != 0) {
        std::fprintf(stderr, "%s: cannot write\n", argv[1]);
        return 1;
    }
    return 0;
}
