#!/usr/bin/env bash
# On the GPU machine, from the repository root (issue 15 item 5, the whole bake on the GPU):
# builds the core-only CUDA configuration, runs the GPU bake's test against the CPU bake
# (bake_cuda_tests), the ray caster's and the reconstruction backends' CUDA tests, then bakes
# projects/engine-720 (900 x 720^2) three ways in one run -- gpu: the whole bake on the device
# (views rendered into the GPU bake, never copied to the host), cuda: the GPU caster's bands
# copied into the CPU PCA, cpu: the CPU caster and the CPU PCA -- first with the project's
# fixed k, then with a byte budget (k_max 48 and the planner). Everything goes to
# ${OUT:-gpu-bake-out}/ (log.txt is the whole run); GPU_BAKE_TESTS_ONLY=1 stops after the tests. Needs .gpu-deps/ with the engine volume
# (scripts/make-raycast-device-deps), carried. GPU_BAKE_PLAN_S (default 540) bounds the run.
set -uo pipefail
out=${OUT:-gpu-bake-out}
mkdir -p "$out"
exec > >(tee "$out/log.txt") 2>&1
set -x
start=$SECONDS
plan=${GPU_BAKE_PLAN_S:-540}
left() { echo $((plan - (SECONDS - start))); }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
nproc
mapfile -t extra < <(scripts/gpu-cmake-args)
timeout 120 cmake -S . -B build-gpu "${extra[@]}" -DCMAKE_BUILD_TYPE=Release -DEIGENPACK_CORE_ONLY=ON \
  -DEIGENPACK_WITH_CUDA=ON -DEIGENPACK_BUILD_TESTS=OFF -DEIGENPACK_BUILD_BENCH=OFF -DEIGENPACK_WITH_OPENCL=OFF \
  -DEIGENPACK_WITH_GUI=OFF -DCMAKE_CUDA_ARCHITECTURES=90 > "$out/build.txt" 2>&1 \
  || { tail -40 "$out/build.txt"; exit 1; }
timeout 300 cmake --build build-gpu -j"$(nproc)" --target bake_cuda_tests raycast_cuda_tests raycast_cuda_bench \
  cuda_tests >> "$out/build.txt" 2>&1 || { tail -60 "$out/build.txt"; exit 1; }
timeout 120 build-gpu/studio/pipeline/cuda/bake_cuda_tests > "$out/bake_cuda_test.txt" 2>&1
bake_rc=$?
cat "$out/bake_cuda_test.txt"
timeout 120 build-gpu/renderer/cuda/raycast_cuda_tests > "$out/raycast_cuda_test.txt" 2>&1
ray_rc=$?
tail -3 "$out/raycast_cuda_test.txt"
timeout 120 build-gpu/core/cuda/cuda_tests > "$out/cuda_test.txt" 2>&1
cuda_rc=$?
tail -3 "$out/cuda_test.txt"
if [ -n "${GPU_BAKE_TESTS_ONLY:-}" ]; then # a short call: the three tests, no bakes
  echo "total ${SECONDS} s, GPU bake test rc ${bake_rc}, ray-caster test rc ${ray_rc}, cuda_tests rc ${cuda_rc}"
  exit 0
fi
bench=build-gpu/studio/pipeline/cuda/raycast_cuda_bench
volume=.gpu-deps/volumes/engine/engine.json
bytes=${GPU_BAKE_BYTES:-18000000}
for dev in gpu cuda; do
  timeout 120 "$bench" bake projects/engine-720/project.json --volume "$volume" --device $dev \
    -o /tmp/engine-720-$dev.epk | tee -a "$out/bake.jsonl"
done
for dev in gpu cuda; do
  timeout 200 "$bench" bake projects/engine-720/project.json --volume "$volume" --device $dev --bytes "$bytes" \
    -o /tmp/engine-720-$dev-rd.epk | tee -a "$out/bake_rd.jsonl"
done
cpu_limit=$(left)
echo "CPU bake limit: ${cpu_limit} s"
if [ "$cpu_limit" -gt 30 ]; then
  timeout "$cpu_limit" "$bench" bake projects/engine-720/project.json --volume "$volume" --device cpu \
    -o /tmp/engine-720-cpu.epk | tee -a "$out/bake.jsonl" \
    || echo "{\"bench\":\"bake\",\"device\":\"cpu\",\"timed_out_after_s\":${cpu_limit}}" | tee -a "$out/bake.jsonl"
fi
echo "total ${SECONDS} s, GPU bake test rc ${bake_rc}, ray-caster test rc ${ray_rc}, cuda_tests rc ${cuda_rc}"
