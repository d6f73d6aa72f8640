#!/usr/bin/env bash
# On the GPU machine, from the repository root: build the CUDA backends (core only), run the
# CUDA test, the CUDA benchmark and the PyTorch torch.baddbmm comparison. Results go to
# ${OUT:-gpu-check-out}/ (cuda_test.txt, cuda_bench.jsonl, torch_bench.jsonl).
#   scripts/gpu-check.sh            full benchmark
#   scripts/gpu-check.sh --quick    shorter timings, 512-block PCA
# Both end with cuda_sweep_256.jsonl / cuda_sweep_720.jsonl (cuda_bench --sweep, the report's
# CUDA column).
set -uo pipefail
out=${OUT:-gpu-check-out}
mkdir -p "$out"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/gpu.txt"
# A machine without Eigen / nlohmann_json / zlib headers can use a carried copy in .gpu-deps/
# (include/, share/ as under /usr; scripts/make-gpu-deps fills it); nothing else is taken from it.
mapfile -t extra < <(scripts/gpu-cmake-args) # .gpu-deps/ (carried headers) and Ninja when there
cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DEIGENPACK_CORE_ONLY=ON -DEIGENPACK_WITH_CUDA=ON \
  -DEIGENPACK_BUILD_TESTS=OFF -DEIGENPACK_BUILD_BENCH=OFF -DEIGENPACK_WITH_OPENCL=OFF -DEIGENPACK_WITH_GUI=OFF \
  -DCMAKE_CUDA_ARCHITECTURES=90 "${extra[@]}" > "$out/configure.txt" 2>&1 || { tail -30 "$out/configure.txt"; exit 1; }
cmake --build build-gpu -j"$(nproc)" --target cuda_tests cuda_bench > "$out/build.txt" 2>&1 || { tail -40 "$out/build.txt"; exit 1; }
./build-gpu/core/cuda/cuda_tests | tee "$out/cuda_test.txt"
test_rc=${PIPESTATUS[0]}
./build-gpu/core/cuda/cuda_bench "$@" | tee "$out/cuda_bench.jsonl"
if python3 -c "import torch; assert torch.cuda.is_available()" 2>/dev/null; then
  python3 scripts/torch_baddbmm_bench.py | tee "$out/torch_bench.jsonl"
else
  echo "torch with CUDA not available: no baddbmm comparison" | tee "$out/torch_bench.jsonl"
fi
# The speed-against-error report's CUDA column (eigenpack report --speed --cuda-fps): the
# report's view size (256², projects/engine) and the headline 720².
./build-gpu/core/cuda/cuda_bench --sweep 256 256 > "$out/cuda_sweep_256.jsonl"
./build-gpu/core/cuda/cuda_bench --sweep 720 720 > "$out/cuda_sweep_720.jsonl"
echo "sweeps: $(wc -l < "$out/cuda_sweep_256.jsonl") + $(wc -l < "$out/cuda_sweep_720.jsonl") lines"
exit "$test_rc"
