#!/usr/bin/env python3
"""Summary of issue 6's targets over the volumes' comparison CSVs (docs/compression/NAME_compare.csv).

Prints one markdown table: per volume the worst margin of target 1 (best rd-v2 pack of no more
bytes against each ASTC block size and BC1), the worst ratio of target 2 (thesis bytes / v2 bytes
at the thesis point's PSNR, interpolated in log bytes as `eigenpack report --compare` does) and the
gap to per-view WebP (stretch target: best v2 pack of no more bytes minus WebP's PSNR). Files
NAME_*_compare.csv beside NAME_compare.csv (pack points of further runs: a larger k_max, another
cell size) add their rd-v2 points to the volume's curve: the best pack of any of those settings.

    scripts/compare-summary.py [DIR] [NAME ...]     (DIR default docs/compression)

With --video (docs/compression-video.md): the video baselines of VDIR/NAME_video.csv (default
docs/compression-video; `eigenpack report --compare --no-packs --no-codecs`) against the packs and
WebP of DIR/NAME_compare.csv: a summary (per video method, the best pack of no more bytes minus
the video point, and AV1 minus WebP at WebP's bytes, AV1's curve interpolated in log bytes) and
one table per volume. VDIR/NAME_*_compare.csv add their rd-v2 points (with player bytes) to the
pack curve.

    scripts/compare-summary.py --video [VDIR] [DIR] [NAME ...]
"""
import csv
import glob
import math
import os
import re
import sys

ALL = ["engine", "headsq", "tooth", "stent", "hydrogen", "ironprot"]


def load(path):
    """Rows of a compare.csv; files before player_bytes / access_frames read 0 and 1 for them."""
    with open(path, newline="") as f:
        return [dict(r, bytes=int(r["bytes"]), psnr_db=float(r["psnr_db"]), ssim=float(r["ssim"]),
                     player_bytes=int(r.get("player_bytes") or 0), access_frames=int(r.get("access_frames") or 1))
                for r in csv.DictReader(f)]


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


VIDEO_CODECS = ("av1", "av1-aom", "hevc", "vp9")


def is_video(method):
    return method.rsplit("-", 1)[0] in VIDEO_CODECS


def mb(b):
    return f"{b / 1e6:.2f} MB" if b >= 1e6 else f"{b / 1e3:.0f} kB"


def psnr_at(points, method, target):
    """PSNR of `method`'s curve at `target` bytes, interpolated in log bytes; None outside it."""
    curve = sorted((p for p in points if p["method"] == method), key=lambda p: p["bytes"])
    for a, b in zip(curve, curve[1:]):
        if a["bytes"] <= target <= b["bytes"]:
            t = (math.log(target) - math.log(a["bytes"])) / (math.log(b["bytes"]) - math.log(a["bytes"]))
            return a["psnr_db"] + t * (b["psnr_db"] - a["psnr_db"])
    return curve[0]["psnr_db"] if len(curve) == 1 and curve[0]["bytes"] == target else None


def access(p):
    """Frames decoded to show one view: worst / mean (rings of 100 views, IPPP: (g + 1) / 2)."""
    if "-gop" not in p["method"]:
        return "1"
    g = int(p["method"].split("-gop")[1])
    if p["method"].startswith("av1-gop"):  # SVT-AV1: hierarchical frames inside each closed GOP
        return f"≤ {p['access_frames']}"
    return f"≤ {p['access_frames']} (mean {(g + 1) / 2:g})"


def video_main(argv):
    vfolder = argv[0] if argv and os.path.isdir(argv[0]) else "docs/compression-video"
    rest = argv[1:] if argv and os.path.isdir(argv[0]) else argv
    folder = rest[0] if rest and os.path.isdir(rest[0]) else "docs/compression"
    names = [a for a in rest if not os.path.isdir(a)] or ALL
    summary, tables = [], []
    for name in names:
        vpath = os.path.join(vfolder, f"{name}_video.csv")
        cpath = os.path.join(folder, f"{name}_compare.csv")
        if not os.path.exists(vpath) or not os.path.exists(cpath):
            summary.append(f"| {name} | not measured | | | | |")
            continue
        video = load(vpath)
        base = load(cpath)
        # Each pack run is its own rd-v2 curve: interpolate within a curve, take the best.
        curves = [[p for p in base if p["method"] == "rd-v2"]]
        for extra in sorted(glob.glob(os.path.join(folder, f"{name}_*_compare.csv")) +
                            glob.glob(os.path.join(vfolder, f"{name}_*_compare.csv"))):
            curves.append([p for p in load(extra) if p["method"] == "rd-v2"])

        def pack_at(target):
            """(PSNR, player bytes) of the best pack curve at `target` bytes, interpolated in log bytes."""
            best = None
            for c in curves:
                q = psnr_at(c, "rd-v2", target)
                if q is not None and (best is None or q > best):
                    best = q
            if best is None:
                return None
            # Player memory: the pack point nearest in bytes that has one, scaled to `target`.
            known = [p for c in curves for p in c if p["player_bytes"]]
            near = min(known, key=lambda p: abs(math.log(p["bytes"] / target))) if known else None
            close = near and abs(math.log(near["bytes"] / target)) < math.log(1.5)
            return best, near["player_bytes"] / near["bytes"] if close else 0
        webp = [p for p in base if p["method"] == "webp"]
        methods = []
        for p in video:
            if p["method"] not in methods:
                methods.append(p["method"])
        cells = []
        for m in methods:
            gaps = []
            for p in video:
                if p["method"] == m:
                    b = pack_at(p["bytes"])
                    if b:
                        gaps.append(b[0] - p["psnr_db"])
            cells.append(f"{m} {signed(min(gaps), 1)} … {signed(max(gaps), 1)}" if gaps else f"{m} outside the packs' bytes")
        av1 = []
        for mode in [m for m in methods if m.startswith("av1")]:
            diffs = []
            for w in webp:
                a = psnr_at(video, mode, w["bytes"])
                if a is not None:
                    diffs.append(f"{w['params']} {signed(a - w['psnr_db'], 1)}")
            av1.append(f"{mode}: " + (", ".join(diffs) if diffs else "outside WebP's bytes"))
        summary.append(f"| {name} | " + "<br>".join(cells) + " | " + "<br>".join(av1) + " |")
        rows = ["| method | mode | params | bytes | PSNR (dB) | SSIM | frames decoded per view | player bytes | "
                "pack at these bytes | pack − it |", "|---|---|---|---|---|---|---|---|---|---|"]
        others = [p for p in base if p["method"] in ("webp", "astc", "bc1")]
        for p in sorted(video, key=lambda p: (p["method"], p["bytes"])) + others:
            b = pack_at(p["bytes"])
            if is_video(p["method"]):
                codec, mode = p["method"].rsplit("-", 1)
            else:
                codec, mode = p["method"], "per view"
            tex = 256 * 256 * 4 if p["method"] in ("webp", "jpg") else 0
            player = p["player_bytes"] or (p["bytes"] + tex if p["method"] in ("webp", "jpg") else
                                           p["bytes"] if p["method"] in ("astc", "bc1") else 0)
            rows.append(f"| {codec} | {mode} | {p['params']} | {mb(p['bytes'])} | {p['psnr_db']:.2f} | "
                        f"{p['ssim']:.4f} | {access(p)} | {mb(player) if player else '–'} | " +
                        (f"{b[0]:.2f} dB" + (f" (player ≈ {mb(b[1] * p['bytes'])})" if b[1] else "") if b else "–") +
                        f" | {signed(b[0] - p['psnr_db'], 2) if b else '–'} |")
        tables.append(f"### {name}\n\n" + "\n".join(rows) + "\n")
    print("| volume | pack − video point at the video's bytes (dB), per method | AV1 − WebP at WebP's bytes (dB) |")
    print("|---|---|---|")
    print("\n".join(summary))
    print()
    print("\n".join(tables))


def main(argv):
    if argv and argv[0] == "--video":
        return video_main(argv[1:])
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
