#!/usr/bin/env python3
"""Summary of issue 6's targets over the volumes' comparison CSVs (docs/compression/NAME_compare.csv).

Prints one markdown table: per volume the worst margin of target 1 (best rd-v2 pack of no more
bytes against each ASTC block size and BC1), the worst ratio of target 2 (thesis bytes / v2 bytes
at the thesis point's PSNR, interpolated in log bytes as `eigenpack report --compare` does) and the
gap to per-view WebP (stretch target: best v2 pack of no more bytes minus WebP's PSNR). Files
NAME_*_compare.csv beside NAME_compare.csv (pack points of further runs: a larger k_max, another
cell size) add their rd-v2 points to the volume's curve: the best pack of any of those settings.

    scripts/compare-summary.py [DIR] [NAME ...]     (DIR default docs/compression)
"""
import csv
import glob
import math
import os
import re
import sys

ALL = ["engine", "headsq", "tooth", "stent", "hydrogen", "ironprot"]


def load(path):
    with open(path, newline="") as f:
        return [dict(r, bytes=int(r["bytes"]), psnr_db=float(r["psnr_db"])) for r in csv.DictReader(f)]


def best_within(points, limit):
    best = None
    for p in points:
        if p["method"] == "rd-v2" and p["bytes"] <= limit and (best is None or p["psnr_db"] > best["psnr_db"]):
            best = p
    return best


def bytes_for_psnr(points, psnr):
    curve = sorted((p for p in points if p["method"] == "rd-v2"), key=lambda p: p["bytes"])
    for i, b in enumerate(curve):
        if b["psnr_db"] < psnr:
            continue
        if i == 0:
            return float(b["bytes"])
        a = curve[i - 1]
        if a["psnr_db"] >= psnr:
            return float(a["bytes"])
        t = (psnr - a["psnr_db"]) / (b["psnr_db"] - a["psnr_db"])
        return math.exp(math.log(a["bytes"]) + t * (math.log(b["bytes"]) - math.log(a["bytes"])))
    return None


def blocks(md_path):
    if not os.path.exists(md_path):
        return "?"
    m = re.search(r"(\d+) Empty.*?(\d+) Constant.*?(\d+) Pca", open(md_path).read())
    return f"{m.group(1)} / {m.group(2)} / {m.group(3)}" if m else "?"


def signed(v, digits):
    """+1.23 / −1.23 (a real minus sign, as in the docs)."""
    return f"{v:+.{digits}f}".replace("-", "\u2212")


def label(p):
    return {"astc": "ASTC ", "bc1": "BC1"}.get(p["method"], p["method"]) + (
        p["params"].split()[0].replace("x", "\u00d7") if p["method"] == "astc" else "")


def main(argv):
    folder = argv[0] if argv and os.path.isdir(argv[0]) else "docs/compression"
    names = [a for a in argv if not os.path.isdir(a)] or ALL
    print("| volume | blocks Empty / Constant / Pca | target 1: worst margin over ASTC / BC1 | "
          "target 2: worst thesis ratio | stretch: v2 − WebP at WebP's bytes |")
    print("|---|---|---|---|---|")
    for name in names:
        path = os.path.join(folder, f"{name}_compare.csv")
        if not os.path.exists(path):
            print(f"| {name} | not measured | | | |")
            continue
        points = load(path)
        # Each further run is its own rd-v2 curve: interpolate within a curve, take the best.
        curves = [points]
        for extra in sorted(glob.glob(os.path.join(folder, f"{name}_*_compare.csv"))):
            curves.append([p for p in load(extra) if p["method"] == "rd-v2"])
            points = points + curves[-1]
        margins = []
        for p in points:
            if p["method"] in ("astc", "bc1"):
                b = best_within(points, p["bytes"])
                margins.append(((b["psnr_db"] - p["psnr_db"]) if b else -math.inf, label(p)))
        ratios = []
        for p in points:
            if p["method"] == "thesis":
                found = [b for b in (bytes_for_psnr(c, p["psnr_db"]) for c in curves) if b]
                b = min(found) if found else None
                ratios.append((p["bytes"] / b if b else 0.0, p["params"].split("k=")[1].split()[0]))
        gaps = []
        for p in points:
            if p["method"] == "webp":
                b = best_within(points, p["bytes"])
                gaps.append((b["psnr_db"] - p["psnr_db"]) if b else -math.inf)
        m, who = min(margins)
        r, k = min(ratios)
        t1 = f"{'**' if m >= 3 else ''}{signed(m, 2)} dB ({who}){'**' if m >= 3 else ''}"
        t2 = f"{'**' if r >= 10 else ''}1/{r:.1f} (k = {k}){'**' if r >= 10 else ''}" if r > 0 else "not reached"
        gmin, gmax = min(gaps), max(gaps)
        t3 = f"{signed(gmin, 1)} … {signed(gmax, 1)} dB" + (" (reached)" if gmin >= -1 else "")
        print(f"| {name} | {blocks(os.path.join(folder, f'{name}_compare.md'))} | {t1} | {t2} | {t3} |")


if __name__ == "__main__":
    main(sys.argv[1:])
