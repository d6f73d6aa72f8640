#!/usr/bin/env bash
# Builds eigenpack_gl_bench (player/gl/tools/GlBench.cpp) with a plain g++ command line -- no CMake
# project, no OpenCV / ImGui / GLFW -- and runs it with the given arguments. For the GPU machine,
# which has a compiler but no GL / EGL development files:
#   - GL, EGL and KHR headers: a carried copy in .gl/include (from this machine's /usr/include);
#   - libEGL.so.1 and libOpenGL.so.0: the carried glvnd .debs in .gl/, unpacked into / before this
#     script runs (`for f in .gl/*.deb; do dpkg -x $f /; done; ldconfig`, docs/player-gl.md);
#   - nlohmann/json_fwd.hpp (core/include's ViewSet.h, pulled in by SyntheticPack's CellGrid):
#     /usr/include or the carried .gpu-deps/include (scripts/make-gpu-deps).
# Compiles player/src/{GpuLayout,RuntimePack,NovelView}.cpp, player/gl/src/*.cpp,
# core/src/{SyntheticPack,CellGrid}.cpp and the tool, with the shader embedded by player/gl/EmbedShaders.cmake as the CMake build does.
#   scripts/gl-bench-device.sh [eigenpack_gl_bench arguments]    (BUILD=dir, default build-glbench)
#   GL_BENCH_BUILD_ONLY=1 ...   build, don't run;   GL_BENCH_RUN_ONLY=1 ...   run the built one
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build-glbench}
# NVIDIA's EGL vendor file when glvnd finds none in its usual folders (device docs).
if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ] && ! ls /usr/share/glvnd/egl_vendor.d/*.json /etc/glvnd/egl_vendor.d/*.json \
  >/dev/null 2>&1 && [ -f /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json ]; then
  export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
fi
if [ "${GL_BENCH_RUN_ONLY:-0}" != 1 ]; then
  mkdir -p "$build/obj" "$build/generated/eigenpack/player/gl"
  cmake -DOUT="$PWD/$build/generated/eigenpack/player/gl/EmbeddedShaders.h" \
    -DSOURCES="$PWD/player/shaders/reconstruct.glsl" -P player/gl/EmbedShaders.cmake

  flags=(-std=c++20 -O2 -march=native -DNDEBUG -Wall -Wno-maybe-uninitialized -pthread -Iplayer/include -Iplayer/gl/include -Iplayer/gl/headless/include
    -Icore/include -I"$build/generated")
  [ -d .gl/include ] && flags+=(-isystem .gl/include)
  [ -d .gpu-deps/include ] && [ ! -f /usr/include/nlohmann/json_fwd.hpp ] && flags+=(-isystem .gpu-deps/include)

  # Only what the bench links: the texture plan, the runtime pack, the CPU reference, GL, the pack.
  sources=(player/src/{GpuLayout,RuntimePack,NovelView}.cpp player/gl/src/*.cpp player/gl/headless/src/*.cpp
    core/src/{SyntheticPack,CellGrid}.cpp player/gl/tools/GlBench.cpp)
  # One object per source, $(nproc) at a time.
  jobs_max=$(nproc)
  objects=()
  pids=()
  for s in "${sources[@]}"; do
    o="$build/obj/$(echo "$s" | tr / _).o"
    objects+=("$o")
    while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do wait -n || true; done
    rm -f "$o"
    g++ "${flags[@]}" -c "$s" -o "$o" &
    pids+=($!)
  done
  failed=0
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
  [ "$failed" = 0 ] || { echo "gl-bench-device: compile failed" >&2; exit 1; }

  # glvnd's runtime libraries (the .debs ship no unversioned .so for -lEGL); libOpenGL exports every
  # GL core entry point, libGL.so.1 is the fallback.
  libs=()
  for l in libEGL.so.1 libOpenGL.so.0; do
    if ldconfig -p | grep "$l" >/dev/null; then libs+=("-l:$l"); fi
  done
  if [ "${#libs[@]}" -lt 2 ]; then
    ldconfig -p | grep libGL.so.1 >/dev/null && libs+=(-l:libGL.so.1)
  fi
  g++ -pthread "${objects[@]}" -o "$build/eigenpack_gl_bench" "${libs[@]}"
fi
[ "${GL_BENCH_BUILD_ONLY:-0}" = 1 ] && exit 0
exec "$build/eigenpack_gl_bench" "$@"
