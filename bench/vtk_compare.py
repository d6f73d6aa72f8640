#!/usr/bin/python3
"""The CPU ray caster against VTK's vtkFixedPointVolumeRayCastMapper at equal settings, in one run
(issue 15 item 6; a benchmark script, not in CI; needs Debian's python3-vtk9, run with Debian's
/usr/bin/python3 and under Xvfb).

  xvfb-run -a -s "-screen 0 1280x800x24" /usr/bin/python3 bench/vtk_compare.py [--bench [NAME=]PATH ...] [--rounds N]

Settings, the same on both sides: engine (256 x 256 x 128, uint8) at 512 x 512, perspective, view
angle 30 degrees, composite (emission-absorption), shading off, trilinear, sample distance 0.5 voxel
(VTK's auto-adjust off, image sample distance 1: one ray per pixel), opacity 0 up to raw 80 rising
to 0.6 at 255 per voxel (VTK's unit distance 1 voxel = our referenceStep), colour black - (0.9, 0.6,
0.3) at 80 - white, two threads (ours: all cores = 2 here).

Equal views. VTK's camera is ResetCamera (the bounding sphere of the point bounds just fills the
view angle), Elevation(20), OrthogonalizeViewUp, then 36 x Azimuth(10): the azimuth turns about the
tilted view-up, so the 36 views lie on a great circle through 20 degrees elevation at azimuth 0 (0 at
90, -20 at 180). Before commit d07d5b7 ours was timed on ONE view (azimuth 30 on the circle of
latitude 20, our own framing: 5 % margin, so the volume covered ~10 % fewer pixels); this script records
VTK's camera of every timed view, maps it into our world (VTK's point i of an axis at i; our voxel
centre i at (i + 0.5 - dims / 2) / 256, the same affine map for all axes), writes the 36 cameras to
a file and times build/bench/RayCaster_bench's `RayCaster/engine512/vtkOrbit/skip/allCores` on
exactly those views (`--cameras=FILE`; without it the bench computes the same orbit itself). Both
sides report the median over the 36 views (ours: the median of 3 repetitions' medians). Our box
is half a voxel larger per side than VTK's point bounds (our edge voxels are cells, clamped); the
difference is in empty space, which both skip.

Equal work, checked: the pixels of the volume (8-bit RGB over black not zero) in VTK's 36 images
(read back untimed, after the timed pass) and in ours, and view 0's mean / max |difference| of the
8-bit images (ours dumped by `--dump-view`): on 2026-12-24, 50,581 pixels per VTK view against
49,759 of ours, view 0 differing by 0.31 per 8-bit channel on average. VTK's per-frame time is the
whole Render() (ray cast + compositing into the window on Mesa); the mapper's own GetTimeToDraw() is
reported too (speedup_mapper_only, the stricter ratio). Figures: docs/benchmarks.md, "CPU ray caster
against VTK (issue 15)".

Output: one JSON line per round and bench (a VTK pass, then that bench; `--rounds` times, default 1)
with both medians, the ratio, the bench's span path ("march": scalar / avx2 / avx512) and the load
average; with several rounds or benches a summary line per bench (medians over the rounds).
Several `--bench` compare builds in one run, e.g. the default -march=native build (AVX-512 here)
against one configured with -DCMAKE_CXX_FLAGS=-mno-avx512f (the AVX2 + FMA path of CPUs without
AVX-512): each bench follows its own VTK pass, the order rotating from round to round.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import vtk
from vtk.util import numpy_support

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VOLUME = os.path.join(ROOT, "..", "shared", "volumes", "engine", "engine.raw")
DIMS = (256, 256, 128)
SIZE, VIEWS, THREADS = 512, 36, 2


def build_pipeline():
    raw = np.fromfile(VOLUME, dtype=np.uint8)
    if raw.size != DIMS[0] * DIMS[1] * DIMS[2]:
        sys.exit(f"vtk_compare: {VOLUME}: {raw.size} voxels, expected 256 x 256 x 128")
    image = vtk.vtkImageData()
    image.SetDimensions(*DIMS)
    image.SetSpacing(1, 1, 1)
    image.GetPointData().SetScalars(numpy_support.numpy_to_vtk(raw, deep=True, array_type=vtk.VTK_UNSIGNED_CHAR))
    opacity = vtk.vtkPiecewiseFunction()
    opacity.AddPoint(0, 0.0)
    opacity.AddPoint(80, 0.0)
    opacity.AddPoint(255, 0.6)
    colour = vtk.vtkColorTransferFunction()
    colour.AddRGBPoint(0, 0, 0, 0)
    colour.AddRGBPoint(80, 0.9, 0.6, 0.3)
    colour.AddRGBPoint(255, 1, 1, 1)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(colour)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    prop.SetScalarOpacityUnitDistance(1.0)
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(image)
    mapper.SetSampleDistance(0.5)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.SetImageSampleDistance(1.0)
    mapper.SetNumberOfThreads(THREADS)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtk.vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(SIZE, SIZE)
    window.AddRenderer(renderer)
    return window, renderer, mapper


def to_ours(p):
    """A VTK world point (point i of an axis at i) in our world units."""
    return [(p[k] + 0.5 - DIMS[k] / 2.0) / 256.0 for k in range(3)]


def start_orbit(renderer):
    camera = renderer.GetActiveCamera()
    camera.SetPosition(0, 0, 1)
    camera.SetFocalPoint(0, 0, 0)
    camera.SetViewUp(0, 1, 0)
    camera.SetViewAngle(30)
    renderer.ResetCamera()
    camera.Elevation(20)
    camera.OrthogonalizeViewUp()
    return camera


def vtk_pass(window, renderer, mapper):
    """Times the 36 views; returns (Render() ms, mapper ms, VTK cameras)."""
    camera = start_orbit(renderer)
    window.Render()  # warm-up: the mapper's tables
    times, mapper_times, cameras = [], [], []
    for _ in range(VIEWS):
        camera.Azimuth(10)
        t0 = time.perf_counter()
        window.Render()
        times.append(time.perf_counter() - t0)
        mapper_times.append(mapper.GetTimeToDraw())
        cameras.append((camera.GetPosition(), camera.GetFocalPoint(), camera.GetViewUp(), camera.GetViewAngle()))
    return [1000.0 * t for t in times], [1000.0 * t for t in mapper_times], cameras


def vtk_images(window, renderer, cameras_vtk):
    """Renders the views again (untimed) and reads them back: 8-bit RGB, top row first."""
    camera = renderer.GetActiveCamera()
    images = []
    for position, focal, up, _ in cameras_vtk:
        camera.SetPosition(*position)
        camera.SetFocalPoint(*focal)
        camera.SetViewUp(*up)
        window.Render()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        out = grab.GetOutput()
        w, h, _ = out.GetDimensions()
        a = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3]
        images.append(a.copy())
    return images


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(maxsplit=4)
    if parts[0] != b"P6":
        sys.exit(f"vtk_compare: {path}: not a binary PPM")
    w, h = int(parts[1]), int(parts[2])
    return np.frombuffer(parts[4][:w * h * 3], dtype=np.uint8).reshape(h, w, 3)


def ours(bench, cameras_path, dump_path):
    out = subprocess.run([bench, "--benchmark_filter=engine512/vtkOrbit/skip/allCores", "--benchmark_repetitions=3",
                          "--benchmark_format=json", f"--cameras={cameras_path}", f"--dump-view={dump_path}"],
                         check=True, capture_output=True, text=True).stdout
    report = json.loads(out)
    rows = [r for r in report["benchmarks"] if r.get("run_type") == "iteration"]
    if not rows:
        sys.exit(f"vtk_compare: {bench}: no vtkOrbit rows in its output")
    # frameMsMedian is per repetition (36 views each); take the median of the repetitions' medians.
    return {"ms_median": statistics.median(r["frameMsMedian"] for r in rows),
            "samples_per_frame": rows[0]["samples/frame"], "covered_pixels": rows[0]["coveredPixels/frame"],
            "box_rays": rows[0]["boxRays/frame"],
            # The span path the binary compiled (older benches do not say).
            "march": report["context"].get("march", "unknown")}


def parse_bench(arg):
    """--bench [NAME=]PATH: NAME labels the output (default: the path)."""
    name, sep, path = arg.partition("=")
    return (name, path) if sep else (arg, arg)


def covered(image):
    return int(np.count_nonzero(image.max(axis=2)))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bench", action="append", metavar="[NAME=]PATH",
                        help="a RayCaster_bench to time (repeat to compare builds in one run; default "
                        "build/bench/RayCaster_bench)")
    parser.add_argument("--rounds", type=int, default=1)
    args = parser.parse_args()
    benches = [parse_bench(b) for b in (args.bench or [os.path.join(ROOT, "build", "bench", "RayCaster_bench")])]
    for _, path in benches:
        if not os.access(path, os.X_OK):
            sys.exit(f"vtk_compare: {path}: no such executable (build the RayCaster_bench target)")
    window, renderer, mapper = build_pipeline()
    results = {name: [] for name, _ in benches}
    with tempfile.TemporaryDirectory() as tmp:
        cameras_path = os.path.join(tmp, "cameras.txt")
        dumps = {name: os.path.join(tmp, f"ours{i}.ppm") for i, (name, _) in enumerate(benches)}
        for round_index in range(args.rounds):
            # Each bench right after its own VTK pass, the order rotating from round to round, so a
            # change of load moves both sides of a ratio and no build always runs first.
            shift = round_index % len(benches)
            for name, path in benches[shift:] + benches[:shift]:
                load = os.getloadavg()[0]
                vtk_ms, vtk_mapper_ms, cameras = vtk_pass(window, renderer, mapper)
                with open(cameras_path, "w") as f:
                    for position, focal, up, angle in cameras:
                        f.write(" ".join(f"{x:.9g}" for x in to_ours(position) + to_ours(focal) + list(up) +
                                         [angle]) + "\n")
                mine = ours(path, cameras_path, dumps[name])
                vtk_med = statistics.median(vtk_ms)
                row = {
                    "bench": "vtk-compare", "ours": name, "march": mine["march"], "round": round_index + 1,
                    "vtk": vtk.vtkVersion.GetVTKVersion(), "size": SIZE, "views": VIEWS, "threads": THREADS,
                    "vtk_ms_per_frame_median": round(vtk_med, 2),
                    "vtk_mapper_ms_median": round(statistics.median(vtk_mapper_ms), 2),
                    "ours_ms_per_frame_median": round(mine["ms_median"], 2),
                    "speedup": round(vtk_med / mine["ms_median"], 2),
                    "speedup_mapper_only": round(statistics.median(vtk_mapper_ms) / mine["ms_median"], 2),
                    "ours_samples_per_frame": round(mine["samples_per_frame"]),
                    "ours_covered_pixels": round(mine["covered_pixels"]), "ours_box_rays": round(mine["box_rays"]),
                    "load_average_before": load, "load_average_after": os.getloadavg()[0]}
                results[name].append(row)
                print(json.dumps(row), flush=True)
        if args.rounds > 1 or len(benches) > 1:
            for name, _ in benches:
                rows = results[name]
                print(json.dumps({
                    "bench": "vtk-compare-summary", "ours": name, "march": rows[0]["march"], "rounds": len(rows),
                    "ours_ms_per_frame_median": round(statistics.median(r["ours_ms_per_frame_median"] for r in rows), 2),
                    "vtk_ms_per_frame_median": round(statistics.median(r["vtk_ms_per_frame_median"] for r in rows), 2),
                    "speedup_median": round(statistics.median(r["speedup"] for r in rows), 2),
                    "speedup_min": min(r["speedup"] for r in rows),
                    "speedup_mapper_only_median": round(statistics.median(r["speedup_mapper_only"] for r in rows),
                                                        2)}), flush=True)
        # Coverage and image check (untimed), once, on the last VTK pass's views (the same cameras
        # every pass); each bench's view 0, and whether it is byte for byte the first bench's.
        images = vtk_images(window, renderer, cameras)
        first = read_ppm(dumps[benches[0][0]])
        for name, _ in benches:
            mine0 = read_ppm(dumps[name])
            diff = np.abs(images[0].astype(np.int16) - mine0.astype(np.int16))
            print(json.dumps({
                "bench": "vtk-compare-coverage", "ours": name,
                "vtk_covered_pixels_mean": round(statistics.mean(covered(i) for i in images)),
                "vtk_covered_pixels_view0": covered(images[0]), "ours_covered_pixels_view0": covered(mine0),
                "view0_mean_abs_diff_8bit": round(float(diff.mean()), 3), "view0_max_abs_diff_8bit": int(diff.max()),
                "view0_pixels_diff_gt_16": int(np.count_nonzero(diff.max(axis=2) > 16)),
                "view0_same_bytes_as_first_bench": bool(np.array_equal(mine0, first))}), flush=True)


if __name__ == "__main__":
    main()
