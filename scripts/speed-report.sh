#!/usr/bin/env bash
# Regenerates docs/speed-report/ (table + SVG plots of PSNR/SSIM against frames/s per backend and
# against pack bytes) for the engine project at 256^2, cell sizes 5/10/20/30 px.
# Needs a build with the CLI (build/studio/cli/eigenpack); OpenCL columns need PoCL or another ICD.
# The CUDA column comes from docs/speed-gpu/cuda_sweep_256.jsonl when it is there (written on the
# GPU machine by scripts/gpu-check.sh: cuda_bench --sweep 256 256), or from $CUDA_SWEEP.
set -euo pipefail
bin=${EIGENPACK:-build/studio/cli/eigenpack}
sweep=${CUDA_SWEEP:-docs/speed-gpu/cuda_sweep_256.jsonl}
cuda=()
[ -f "$sweep" ] && cuda=(--cuda-fps "$sweep")
"$bin" report projects/engine/project.json -o docs/speed-report --speed --cells 5 10 20 30 \
  --k 1 2 4 8 13 16 32 --variance 0.99 0.995 0.999 --max-k 32 --metric-views 90 "${cuda[@]}"
