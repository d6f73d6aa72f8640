#!/usr/bin/env python3
"""Cross-check eigenpack's PSNR and SSIM against scikit-image on real images.

Usage: crosscheck.py METRICS_TOOL [--volumes DIR]   (run from the repository root)

Builds reference images from the shared volumes' maximum-intensity projections
(../shared/volumes/*/NAME_mip.png) plus distorted versions (Gaussian blur, Gaussian noise, an
8x8 block-DCT quantisation like JPEG's, a brightness shift), also premultiplied with a soft alpha
and cropped to an odd size, writes each pair as raw float32 RGBA (uint32 width, uint32 height,
then the floats; see metrics_tool.cpp), runs the tool, and compares with
  skimage.metrics.peak_signal_noise_ratio(ref_rgb, test_rgb, data_range=1)
  skimage.metrics.structural_similarity(Y_ref, Y_test, data_range=1)           (uniform 7x7)
  structural_similarity(..., gaussian_weights=True, sigma=1.5, use_sample_covariance=False)
on the same luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of the premultiplied RGB.
Exits 1 (printing the table) if any value differs by more than 1e-6, 77 if no PNG is found.
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import skimage.io
from scipy import fft, ndimage
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

# Both sides use the same float32 luminance and float64 filtering, so they agree to ~1e-11; 1e-6
# (tighter than the 1e-3 the brief asks) still leaves room for summation-order differences.
TOLERANCE = 1e-6


def colourise(grey):
    """A grey MIP in [0, 1] -> opaque RGBA float32 whose channels differ (so the luminance
    weights matter)."""
    rgba = np.empty(grey.shape + (4,), np.float32)
    rgba[..., 0] = grey
    rgba[..., 1] = grey ** 1.5
    rgba[..., 2] = 1.0 - grey
    rgba[..., 3] = 1.0
    return rgba


def with_rgb(rgba, rgb):
    out = rgba.copy()
    out[..., :3] = np.clip(rgb, 0.0, rgba[..., 3:4])  # stay a valid premultiplied image
    return out


def blur(rgba, rng):
    return with_rgb(rgba, ndimage.gaussian_filter(rgba[..., :3], sigma=(1.5, 1.5, 0), mode="nearest"))


def noise(rgba, rng):
    return with_rgb(rgba, rgba[..., :3] + rng.normal(0.0, 0.05, rgba[..., :3].shape))


def block_dct(rgba, rng):
    """JPEG-like: orthonormal 8x8 DCT per block and channel, coefficients quantised with a step
    growing with frequency, inverse DCT."""
    h, w = rgba.shape[:2]
    ph, pw = -h % 8, -w % 8
    rgb = np.pad(rgba[..., :3].astype(np.float64), ((0, ph), (0, pw), (0, 0)), mode="edge")
    u = np.arange(8)
    step = 0.02 * (1 + u[:, None] + u[None, :])
    blocks = rgb.reshape(rgb.shape[0] // 8, 8, rgb.shape[1] // 8, 8, 3).transpose(0, 2, 4, 1, 3)
    coeffs = fft.dctn(blocks, axes=(-2, -1), norm="ortho")
    coeffs = np.round(coeffs / step) * step
    blocks = fft.idctn(coeffs, axes=(-2, -1), norm="ortho")
    rgb = blocks.transpose(0, 3, 1, 4, 2).reshape(rgb.shape)[:h, :w]
    return with_rgb(rgba, rgb)


def brighter(rgba, rng):
    return with_rgb(rgba, rgba[..., :3] + 0.1)


DISTORTIONS = {"blur": blur, "noise": noise, "block-dct": block_dct, "brighter": brighter}


def premultiplied(rgba):
    """Soft radial alpha, RGB multiplied by it: the metrics must use the stored (premultiplied) RGB."""
    h, w = rgba.shape[:2]
    y, x = np.mgrid[0:h, 0:w]
    r = np.hypot((x - w / 2) / (w / 2), (y - h / 2) / (h / 2))
    alpha = np.clip(1.2 - r, 0.0, 1.0).astype(np.float32)
    out = rgba.copy()
    out[..., :3] *= alpha[..., None]
    out[..., 3] = alpha
    return out


def write_raw(path, rgba):
    h, w = rgba.shape[:2]
    with open(path, "wb") as f:
        f.write(np.array([w, h], "<u4").tobytes())
        f.write(np.ascontiguousarray(rgba, "<f4").tobytes())


def luminance(rgba):
    # float32 like eigenpack::luminance, then float64 for skimage
    c = rgba.astype(np.float32)
    y = np.float32(0.2126) * c[..., 0] + np.float32(0.7152) * c[..., 1] + np.float32(0.0722) * c[..., 2]
    return y.astype(np.float64)


def reference(ref, test):
    yr, yt = luminance(ref), luminance(test)
    return {
        "psnr": peak_signal_noise_ratio(ref[..., :3].astype(np.float64), test[..., :3].astype(np.float64),
                                        data_range=1.0),
        "ssim_gaussian": structural_similarity(yr, yt, data_range=1.0, gaussian_weights=True, sigma=1.5,
                                               use_sample_covariance=False),
        "ssim_uniform7": structural_similarity(yr, yt, data_range=1.0),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tool", help="path of the metrics_tool executable")
    parser.add_argument("--volumes", default=os.path.join("..", "shared", "volumes"))
    args = parser.parse_args()

    pngs = sorted(glob.glob(os.path.join(args.volumes, "*", "*_mip.png")))
    if not pngs:
        print(f"no *_mip.png under {args.volumes}: skipped")
        return 77

    rng = np.random.default_rng(2004)
    cases = []
    for png in pngs:
        name = os.path.basename(png)[: -len("_mip.png")]
        grey = skimage.io.imread(png, as_gray=True).astype(np.float64)
        if grey.max() > 1.0:
            grey = grey / 255.0
        ref = colourise(grey.astype(np.float32))
        for dname, distort in DISTORTIONS.items():
            cases.append((f"{name}/{dname}", ref, distort(ref, rng)))
        # Premultiplied with soft alpha, and an odd-sized crop (window crop and window fit).
        pre = premultiplied(ref)
        cases.append((f"{name}/premultiplied-noise", pre, noise(pre, rng)))
        crop = ref[100:123, 200:241]
        cases.append((f"{name}/crop41x23-blur", crop, blur(crop, rng)))

    rows, failures = [], 0
    keys = ("psnr", "ssim_gaussian", "ssim_uniform7")
    with tempfile.TemporaryDirectory() as tmp:
        for label, ref, test in cases:
            ref_path, test_path = os.path.join(tmp, "ref.bin"), os.path.join(tmp, "test.bin")
            write_raw(ref_path, ref)
            write_raw(test_path, test)
            done = subprocess.run([args.tool, ref_path, test_path], capture_output=True, text=True)
            if done.returncode != 0:
                print(f"{label}: metrics_tool failed ({done.returncode}): {done.stderr.strip()}")
                failures += 1
                continue
            ours = json.loads(done.stdout)
            theirs = reference(ref, test)
            diffs = [abs(float("inf") if ours[k] is None else ours[k] - theirs[k]) for k in keys]
            bad = max(diffs) > TOLERANCE or theirs["ssim_gaussian"] > 1 - 1e-6
            failures += bad
            rows.append((label, ours, theirs, max(diffs), bad))

    print(f"{'case':34} {'psnr ours':>10} {'skimage':>10} {'ssimG ours':>11} {'skimage':>9}"
          f" {'ssim7 ours':>11} {'skimage':>9} {'max diff':>9}")
    for label, ours, theirs, diff, bad in rows:
        print(f"{label:34} {ours['psnr']:10.5f} {theirs['psnr']:10.5f} {ours['ssim_gaussian']:11.6f}"
              f" {theirs['ssim_gaussian']:9.6f} {ours['ssim_uniform7']:11.6f} {theirs['ssim_uniform7']:9.6f}"
              f" {diff:9.2e}{'  FAIL' if bad else ''}")
    # The two SSIM variants must actually differ somewhere, or matching both would prove little.
    spread = max((abs(t["ssim_gaussian"] - t["ssim_uniform7"]) for _, _, t, _, _ in rows), default=0.0)
    if spread < 10 * TOLERANCE:
        print(f"Gaussian11 and Uniform7 SSIM never differ by more than {spread:.2e}: cases too weak")
        failures += 1
    print(f"{len(rows)} cases, {failures} failures (tolerance {TOLERANCE})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
