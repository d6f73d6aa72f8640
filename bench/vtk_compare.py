#!/usr/bin/python3
"""The CPU ray caster against VTK's vtkFixedPointVolumeRayCastMapper at equal settings, in one run
(issue 15 item 6; a benchmark script, not in CI; needs Debian's python3-vtk9, run with Debian's
/usr/bin/python3 and under Xvfb).

engine (256 x 256 x 128, uint8) at 512 x 512, perspective, 36 views orbiting 10 degrees apart at
20 degrees elevation, composite, shading off, trilinear, sample distance 0.5 voxel (auto-adjust
off), opacity 0 up to raw 80 rising to 0.6 at 255 per voxel (../shared/guides/anchors.md), two
threads. Then build/bench/RayCaster_bench (the same transfer function, step 0.5 voxel, shading
off, all cores) in the same run; prints both medians and the ratio as JSON.

  xvfb-run -a -s "-screen 0 1280x800x24" /usr/bin/python3 bench/vtk_compare.py
"""
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VOLUME = os.path.join(ROOT, "..", "shared", "volumes", "engine", "engine.raw")
SIZE, VIEWS, THREADS = 512, 36, 2


def vtk_frames():
    raw = np.fromfile(VOLUME, dtype=np.uint8)
    if raw.size != 256 * 256 * 128:
        sys.exit(f"vtk_compare: {VOLUME}: {raw.size} voxels, expected 256 x 256 x 128")
    image = vtk.vtkImageData()
    image.SetDimensions(256, 256, 128)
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
    mapper.SetNumberOfThreads(THREADS)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtk.vtkRenderer()
    renderer.AddVolume(volume)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(SIZE, SIZE)
    window.AddRenderer(renderer)
    camera = renderer.GetActiveCamera()
    camera.SetViewAngle(30)
    renderer.ResetCamera()
    camera.Elevation(20)
    camera.OrthogonalizeViewUp()
    window.Render()  # warm-up: the mapper's tables
    times = []
    for _ in range(VIEWS):
        camera.Azimuth(10)
        t0 = time.perf_counter()
        window.Render()
        times.append(time.perf_counter() - t0)
    return times


def ours():
    bench = os.path.join(ROOT, "build", "bench", "RayCaster_bench")
    out = subprocess.run([bench, "--benchmark_filter=engine512/skip/allCores", "--benchmark_repetitions=5",
                          "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                         check=True, capture_output=True, text=True).stdout
    rows = json.loads(out)["benchmarks"]
    median = [r for r in rows if r.get("aggregate_name") == "median"][0]
    return median["real_time"] / 1000.0 if median["time_unit"] == "us" else median["real_time"]


def main():
    load = os.getloadavg()[0]
    vtk_ms = 1000.0 * statistics.median(vtk_frames())
    ours_ms = ours()
    print(json.dumps({"bench": "vtk-compare", "vtk": vtk.vtkVersion.GetVTKVersion(), "size": SIZE,
                      "vtk_threads": THREADS, "vtk_ms_per_frame_median": round(vtk_ms, 2),
                      "ours_ms_per_frame_median": round(ours_ms, 2), "speedup": round(vtk_ms / ours_ms, 2),
                      "load_average": load}))


if __name__ == "__main__":
    main()
