// parse -> runtime layout -> reconstruction, on resealed bytes: what a pack that passes the
// reader drives in the players (the reference reconstructor, the runtime pack in fp16 and fp32,
// the CPU SIMD path, the GPU texture plan). Anything parsePack accepts must get through all of
// them without a crash, a sanitizer report or an exception other than eigenpack::Error.
#include "FuzzSupport.h"
#include "PackReseal.h"
#include "eigenpack/player/CpuSimdReconstructor.h"
#include "eigenpack/player/GpuLayout.h"
#include "eigenpack/player/PackReader.h"
#include "eigenpack/player/Reconstructor.h"
#include "eigenpack/player/RuntimePack.h"

#include <algorithm>

using namespace eigenpack;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<std::byte> bytes(reinterpret_cast<const std::byte*>(data),
                                 reinterpret_cast<const std::byte*>(data) + size);
    test::resealPack(bytes, test::ResealFileSize::FromBytes);
    PackModel model;
    try {
        model = parsePack(bytes, "fuzz.epk");
    } catch (const Error&) {
        return 0;
    }
    const int views = std::min(model.viewCount(), 3);
    fuzz::expectErrorsOnly([&] {
        for (int v = 0; v < views; ++v)
            (void)reconstructView(model, v);
    });
    for (StorageType storage : {StorageType::Float16, StorageType::Float32}) {
        fuzz::expectErrorsOnly([&] {
            const RuntimePack runtime = buildRuntimePack(model, storage);
            CpuSimdReconstructor cpu(runtime, 1);
            std::vector<float> out(size_t(model.imageWidth) * size_t(model.imageHeight) * 4);
            std::vector<uint8_t> out8(out.size());
            for (int v = 0; v < views; ++v) {
                cpu.reconstruct(v, out.data());
                cpu.reconstructRgba8(v, out8.data());
            }
            for (GpuBasisFormat format : {GpuBasisFormat::Float16, GpuBasisFormat::Snorm8}) {
                fuzz::expectErrorsOnly([&] {
                    const GpuLayout layout = buildGpuLayout(runtime, format, 256);
                    if (views > 0) {
                        std::vector<float> scores(model.scoresPerView);
                        std::copy_n(model.scores.begin(), scores.size(), scores.begin());
                        (void)layout.coefficientsFor(scores);
                    }
                });
            }
        });
    }
    return 0;
}
