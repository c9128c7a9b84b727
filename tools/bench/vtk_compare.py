#!/usr/bin/python3
"""Frame time of VTK 9.1's CPU ray caster on clrender's comparison scene.

The scene of `clrender_bench --benchmark_filter=BM_VtkScene`: Marschner-Lobb
on a 128^3 uint16 grid over [-1, 1]^3, a narrow opacity shell around the
normalised value 0.5, a 512x512 image, sample distance half a voxel, VTK's
default camera (ResetCamera, looking down -z like clrender's default), no
shading. vtkFixedPointVolumeRayCastMapper with 2 threads; auto-adjusted
sample distances off so every frame is full quality. Prints JSON.

Needs Debian's python3-vtk9 and python3-numpy, and an X display:
    xvfb-run -a /usr/bin/python3 tools/bench/vtk_compare.py [--frames N]
"""
import argparse
import json
import statistics
import time

import numpy as np
import vtk
from vtk.util import numpy_support

parser = argparse.ArgumentParser()
parser.add_argument("--frames", type=int, default=10)
parser.add_argument("--threads", type=int, default=2)
parser.add_argument("--size", type=int, default=512)
parser.add_argument("-n", type=int, default=128)
args = parser.parse_args()

# Marschner-Lobb (fm = 6, alpha = 0.25), as host/core/field.cpp.
n = args.n
c = np.linspace(-1.0, 1.0, n)
z, y, x = np.meshgrid(c, c, c, indexing="ij")  # x varies fastest in memory
r = np.sqrt(x * x + y * y)
rho = np.cos(2 * np.pi * 6.0 * np.cos(np.pi * r / 2))
s = (1 - np.sin(np.pi * z / 2) + 0.25 * (1 + rho)) / (2 * 1.25)
lo, hi = s.min(), s.max()
q = ((s - lo) / (hi - lo) * 65535 + 0.5).astype(np.uint16)

image = vtk.vtkImageData()
image.SetDimensions(n, n, n)
image.SetSpacing(2.0 / (n - 1), 2.0 / (n - 1), 2.0 / (n - 1))
image.SetOrigin(-1.0, -1.0, -1.0)
image.GetPointData().SetScalars(
    numpy_support.numpy_to_vtk(q.ravel(), deep=True, array_type=vtk.VTK_UNSIGNED_SHORT))

def at(t):  # normalised value -> stored value
    return t * 65535.0

opacity = vtk.vtkPiecewiseFunction()
for t, a in [(0.0, 0.0), (0.4, 0.0), (0.5, 0.6), (0.6, 0.0), (1.0, 0.0)]:
    opacity.AddPoint(at(t), a)
color = vtk.vtkColorTransferFunction()
color.AddRGBPoint(at(0.0), 0.9, 0.9, 0.9)
color.AddRGBPoint(at(1.0), 1.0, 0.5, 0.2)
prop = vtk.vtkVolumeProperty()
prop.SetScalarOpacity(opacity)
prop.SetColor(color)
prop.SetInterpolationTypeToLinear()
prop.ShadeOff()

mapper = vtk.vtkFixedPointVolumeRayCastMapper()
mapper.SetInputData(image)
mapper.SetNumberOfThreads(args.threads)
mapper.AutoAdjustSampleDistancesOff()
mapper.SetSampleDistance(0.5 * 2.0 / (n - 1))
mapper.SetImageSampleDistance(1.0)
volume = vtk.vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(prop)

renderer = vtk.vtkRenderer()
renderer.AddVolume(volume)
renderer.ResetCamera()
window = vtk.vtkRenderWindow()
window.SetOffScreenRendering(1)
window.SetSize(args.size, args.size)
window.AddRenderer(renderer)
window.Render()  # warm-up

ms = []
for _ in range(args.frames):
    volume.Modified()
    t0 = time.perf_counter()
    window.Render()
    ms.append((time.perf_counter() - t0) * 1e3)
print(json.dumps({"renderer": "vtkFixedPointVolumeRayCastMapper", "vtk": vtk.vtkVersion.GetVTKVersion(),
                  "threads": args.threads, "size": args.size, "n": n, "frames": args.frames,
                  "median_ms": statistics.median(ms), "min_ms": min(ms)}))
