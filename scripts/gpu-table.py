#!/usr/bin/env python3
"""Markdown tables from scripts/gpu-check.sh output (cuda_bench.jsonl, torch_bench.jsonl) for
docs/benchmarks-speed.md.   usage: scripts/gpu-table.py DIR"""
import json
import pathlib
import sys


def lines(path):
    if not path.exists():
        return []
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.strip()
        if line.startswith("{"):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError as e:
                sys.exit(f"{path}: line {n} is not JSON: {e}")
    return out


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = pathlib.Path(sys.argv[1])
    cuda = lines(d / "cuda_bench.jsonl")
    torch = lines(d / "torch_bench.jsonl")
    read = next((j for j in cuda if j.get("backend") == "cuda-read"), None)
    if read is None:
        sys.exit(f"{d}/cuda_bench.jsonl: no cuda-read line")
    bw = read["read_bandwidth_gbs"]
    print(f"Device: {read.get('device', '?')}; read bandwidth {bw:,.0f} GB/s (4 GiB buffer).\n")
    print("| backend | case (720²) | basis | output | frames/s | µs / frame | MB / frame | of DRAM read | of same-size re-read |")
    print("|---|---|---|---|---|---|---|---|---|")
    for j in cuda:
        if not j.get("backend", "").startswith("cuda") or j["backend"] == "cuda-read":
            continue
        same = f"{100 * j['same_size_fraction']:.0f} % of {j['same_size_read_gbs']:,.0f} GB/s" if "same_size_fraction" in j else "–"
        print(f"| {j['backend']} | {j['cell']} px, k = {j['k']} | {j['storage']} | {j['output']} | {j['fps']:,.0f} | "
              f"{1000 * j['ms_per_frame']:.1f} | {j['bytes_per_frame'] / 1e6:.1f} | {100 * j['bandwidth_fraction']:.0f} % | {same} |")
    for j in torch:
        if j.get("backend") == "torch-baddbmm":
            print(f"| torch.baddbmm | {j['cell']} px, k = {j['k']}, {j['channels']} ch | {j['storage']} | fp16 cells | "
                  f"{j['fps']:,.0f} | {1000 * j['ms_per_frame']:.1f} | {j['bytes_per_frame'] / 1e6:.1f} | "
                  f"{100 * j['bandwidth_fraction']:.0f} % | – |")
    head = next((j for j in cuda if j.get("backend") == "cuda" and j["cell"] == 10 and j["k"] == 13
                 and j["storage"] == "fp16" and j["output"] == "rgba8"), None)
    base = next((j for j in torch if j.get("backend") == "torch-baddbmm" and j["cell"] == 10 and j["k"] == 13
                 and j["channels"] == 4), None)
    if head:
        basis = 5184 * 14 * 400 * 2  # components + mean rows, fp16 (the target's "basis bytes")
        print(f"\nHeadline (10 px, k = 13, fp16, RGBA8): {head['fps']:,.0f} frames/s; "
              f"basis bytes / DRAM read = {100 * basis * head['fps'] / (bw * 1e9):.0f} %", end="")
        if base:
            print(f"; {head['fps'] / base['fps']:.2f}× torch.baddbmm ({base['fps']:,.0f} frames/s)", end="")
        print(".")
    for j in cuda:
        if j.get("backend") == "bake-cuda":
            print(f"\nGPU PCA: {j['blocks']} blocks of {j['views']} × {j['values']}, k = {j['k']}, {j['iterations']} iterations: "
                  f"{j['pca_seconds']:.3f} s (Gram {j['gram_seconds']:.3f} s at {j['gram_tflops']:.1f} TFLOP/s, "
                  f"eigen {j['eigen_seconds']:.3f} s; download {j['download_seconds']:.3f} s), "
                  f"max relative residual {j['max_relative_residual']:.1e}.")


if __name__ == "__main__":
    main()
