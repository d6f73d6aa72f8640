#!/usr/bin/env python3
"""PyTorch baseline for CUDA reconstruction: one view as torch.baddbmm(mean, basis, scores) over
all cells (fp16, as the issue's reference figure), the same sizes as `cuda_bench`'s synthetic pack.
Prints one JSON object per line in the `eigenpack bench --json` schema; the device read bandwidth
is measured in the same run (a sum over a 4 GiB buffer)."""
import json
import sys

import torch


def timed(fn, iters):
    start, stop = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
    for _ in range(10):
        fn()
    best = float("inf")
    for _ in range(5):
        start.record()
        for _ in range(iters):
            fn()
        stop.record()
        torch.cuda.synchronize()
        best = min(best, start.elapsed_time(stop) / 1e3 / iters)
    return best


def main():
    dev = torch.device("cuda")
    buf = torch.ones(4 << 28, dtype=torch.float32, device=dev)  # 4 GiB
    read = timed(lambda: buf.sum(), 5)
    bandwidth = buf.numel() * 4 / read
    print(json.dumps({"backend": "torch-read", "bytes": buf.numel() * 4, "read_bandwidth_gbs": bandwidth / 1e9,
                      "device": torch.cuda.get_device_name()}))
    del buf
    for cell, k, channels in ((10, 13, 4), (20, 25, 4), (10, 13, 3)):
        cells = (720 // cell) ** 2
        values = cell * cell * channels
        basis = torch.randn(cells, values, k, dtype=torch.float16, device=dev) * 0.05
        mean = torch.rand(cells, values, 1, dtype=torch.float16, device=dev)
        scores = torch.randn(16, cells, k, 1, dtype=torch.float16, device=dev)
        out = torch.empty(cells, values, 1, dtype=torch.float16, device=dev)
        view = [0]

        def frame():
            torch.baddbmm(mean, basis, scores[view[0] % 16], out=out)
            view[0] += 1

        t = timed(frame, 200)
        nbytes = basis.numel() * 2 + mean.numel() * 2 + cells * k * 2
        print(json.dumps({"backend": "torch-baddbmm", "width": 720, "height": 720, "cell": cell, "k": k,
                          "channels": channels, "storage": "fp16", "output": "fp16-cells", "fps": 1 / t,
                          "ms_per_frame": t * 1e3, "bytes_per_frame": nbytes,
                          "read_bandwidth_gbs": bandwidth / 1e9, "bandwidth_fraction": nbytes / t / bandwidth}))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
