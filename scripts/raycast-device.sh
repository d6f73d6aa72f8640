#!/usr/bin/env bash
# On the GPU machine, from the repository root (issue 15, the CUDA ray caster): builds the
# core-only CUDA configuration with the GPU ray caster, runs its test against the CPU caster,
# times 900 views at 720^2 of a 256^3 volume (Shepp-Logan phantom) and of the engine volume,
# bakes projects/engine-720 with the views rendered on the GPU, then the same bake with the CPU
# caster on the machine's CPUs; also runs cuda_tests (the reconstruction backends). Everything
# goes to ${OUT:-raycast-device-out}/ (log.txt is the whole run). Needs .gpu-deps/ (scripts/make-raycast-device-deps, carried). Finishes in < 9 min:
# every step has a timeout, the CPU bake gets what is left (RAYCAST_PLAN_S shortens the plan).
set -uo pipefail
out=${OUT:-raycast-device-out}
mkdir -p "$out"
exec > >(tee "$out/log.txt") 2>&1
set -x
start=$SECONDS
plan=${RAYCAST_PLAN_S:-510} # seconds for the whole script (8.5 minutes unless the caller needs time after it)
left() { echo $((plan - (SECONDS - start))); }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
nproc
mapfile -t extra < <(scripts/gpu-cmake-args) # .gpu-deps/ (carried headers) and Ninja when there
timeout 120 cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DEIGENPACK_CORE_ONLY=ON \
  -DEIGENPACK_WITH_CUDA=ON -DEIGENPACK_BUILD_TESTS=OFF -DEIGENPACK_BUILD_BENCH=OFF -DEIGENPACK_WITH_OPENCL=OFF \
  -DEIGENPACK_WITH_GUI=OFF -DCMAKE_CUDA_ARCHITECTURES=90 "${extra[@]}" > "$out/build.txt" 2>&1 \
  || { tail -40 "$out/build.txt"; exit 1; }
timeout 300 cmake --build build-gpu -j"$(nproc)" --target raycast_cuda_tests raycast_cuda_bench cuda_tests >> "$out/build.txt" 2>&1 \
  || { tail -60 "$out/build.txt"; exit 1; }
bin=build-gpu/renderer/cuda
bench=build-gpu/studio/pipeline/cuda/raycast_cuda_bench # with the GPU bake (it bakes projects)
timeout 120 "$bin/raycast_cuda_tests" > "$out/raycast_cuda_test.txt" 2>&1
test_rc=$?
cat "$out/raycast_cuda_test.txt"
# The reconstruction backends' CUDA test too (scripts/gpu-check.sh runs it with its benchmarks).
timeout 120 build-gpu/core/cuda/cuda_tests > "$out/cuda_test.txt" 2>&1
cuda_rc=$?
tail -3 "$out/cuda_test.txt"
# 900 views at 720^2 (100 azimuths x 9 elevations), shaded, ct-bone: the 256^3 phantom, then engine.
timeout 150 "$bench" render --phantom 256 --views 900 --width 720 --height 720 --tf ct-bone \
  --shading 1 --cpu-views 4 | tee "$out/render_bench.jsonl"
timeout 100 "$bench" render --volume .gpu-deps/volumes/engine/engine.json --views 900 --width 720 \
  --height 720 --tf ct-bone --shading 1 --cpu-views 4 | tee -a "$out/render_bench.jsonl"
# The whole bake of projects/engine-720, views rendered on the GPU (PCA on the CPUs), then the CPU
# path with what is left (its progress lines on stderr, in log.txt, give its pace if cut).
gpu_limit=$(( $(left) > 200 ? 200 : $(left) ))
timeout "$gpu_limit" "$bench" bake projects/engine-720/project.json \
  --volume .gpu-deps/volumes/engine/engine.json --device cuda -o /tmp/engine-720-gpu.epk | tee "$out/bake.jsonl"
cpu_limit=$(left)
echo "CPU bake limit: ${cpu_limit} s"
if [ "$cpu_limit" -gt 30 ]; then
  timeout "$cpu_limit" "$bench" bake projects/engine-720/project.json \
    --volume .gpu-deps/volumes/engine/engine.json --device cpu -o /tmp/engine-720-cpu.epk | tee -a "$out/bake.jsonl" \
    || echo "{\"bench\":\"bake\",\"render_device\":\"cpu\",\"timed_out_after_s\":${cpu_limit}}" | tee -a "$out/bake.jsonl"
fi
echo "total ${SECONDS} s, ray-caster test rc ${test_rc}, cuda_tests rc ${cuda_rc}"
[ "$test_rc" -eq 0 ] && exit "$cuda_rc"
exit "$test_rc"
