#!/usr/bin/env bash
# On a machine without nvcc: compiles renderer/cuda/src/CudaRayCaster.cu as C++ against the
# sequential stand-in tests/cuda/emulation/cuda_runtime.h (kernel launches become loops over
# blocks and threads, warp shuffles return 0 and every thread adds its own counts) and runs the
# device test (tests/cuda/RayCasterCuda_test.cpp) and a small bake of the device bench with it.
# Checks the host logic (tables copied, batches, bands, copies back); the images must equal the
# CPU caster's exactly here. Needs the normal build in build/ (renderer, pipeline).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/raycast-emulated}
mkdir -p "$out"
sed -e 's/marchKernel<<<grid, block>>>(/EMU_LAUNCH(marchKernel, grid, block, /' \
    -e 's/if (((threadIdx.y \* kBlockX + threadIdx.x) & 31u) == 0) {/if (true) {/' \
    renderer/cuda/src/CudaRayCaster.cu > "$out/CudaRayCasterEmulated.cpp"
grep -q EMU_LAUNCH "$out/CudaRayCasterEmulated.cpp" || { echo "raycast-emulated: the kernel launch was not found" >&2; exit 1; }
flags=(-std=c++20 -O2 -march=native -ffp-contract=off -D__CUDACC__ -include tests/cuda/emulation/cuda_runtime.h -Itests/cuda/emulation
       -Irenderer/cuda/include -Irenderer/include -Icore/include -Iplayer/include -Istudio/pipeline/include)
libs=(-Wl,--start-group build/studio/pipeline/libeigenpack_pipeline.a build/renderer/libeigenpack_renderer.a
      build/core/libeigenpack_core.a build/player/libeigenpack_player.a -Wl,--end-group
      -lgdcmMSFF -lgdcmDSED -lgdcmDICT -lgdcmCommon -lopenvdb -ltbb -lz -lpthread)
g++ "${flags[@]}" "$out/CudaRayCasterEmulated.cpp" tests/cuda/RayCasterCuda_test.cpp "${libs[@]}" -o "$out/test"
g++ "${flags[@]}" "$out/CudaRayCasterEmulated.cpp" bench/cuda/RayCastBench.cpp "${libs[@]}" -o "$out/bench"
"$out/test"
"$out/bench" render --volume ../shared/volumes/engine/engine.json --views 20 --width 48 --height 48 --cpu-views 2
# A 36-view, 64^2 bake of engine: the emulated "GPU" bands must give the CPU path's pack, byte for byte.
python3 - "$out" <<'PY'
import json, os, sys
p = json.load(open("projects/engine-720/project.json"))
p["name"] = "engine-small"; p["image"].update(width=64, height=64)
p["view_set"].update(azimuth_count=12, elevation_count=3)
p["volume"]["path"] = os.path.abspath("../shared/volumes/engine/engine.json")
json.dump(p, open(sys.argv[1] + "/engine-small.json", "w"), indent=2)
PY
"$out/bench" bake "$out/engine-small.json" --device cuda -o "$out/gpu.epk"
"$out/bench" bake "$out/engine-small.json" --device cpu -o "$out/cpu.epk"
cmp "$out/gpu.epk" "$out/cpu.epk" && echo "raycast-emulated: the emulated GPU bake's pack is the CPU bake's"
