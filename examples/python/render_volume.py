#!/usr/bin/env python3
"""clrender from Python: a numpy volume rendered with isosurfaces, then turned
with a Renderer that keeps the volume on the device.

    PYTHONPATH=build/python python3 examples/python/render_volume.py [OUT.png]

In Jupyter, a returned image shows itself (it is a numpy array with _repr_png_).
"""
import sys

import numpy as np

import clrender

# Any numpy array indexed [z, y, x]: here two blobs on a 96^3 grid.
z, y, x = np.mgrid[-1:1:96j, -1:1:96j, -1:1:96j]
blobs = (np.exp(-5 * ((x - 0.3) ** 2 + y ** 2 + z ** 2))
         + 0.8 * np.exp(-8 * ((x + 0.4) ** 2 + (y - 0.25) ** 2 + z ** 2))).astype(np.float32)

# The five lines: every keyword is a CLI flag ('_' for '-').
image = clrender.render(blobs, iso=[(0.25, 0.3, "#3366ff"), (0.6, 0.7, "#ff5500")],
                        silhouette="exact", shading="phong", azimuth=30, elevation=20,
                        zoom=1.5, size=(320, 240))
out = sys.argv[1] if len(sys.argv) > 1 else "blobs.png"
clrender.save_image(out, image, background=(1, 1, 1))
print(f"{out}: {image.shape[1]}x{image.shape[0]}, coverage {np.mean(image[..., 3] > 0):.2f}")

# Interactive use: the volume is uploaded once; each frame is one launch.
renderer = clrender.Renderer(blobs, iso=[(0.5, 0.5, "#ffaa00")], size=(96, 96))
frames = [renderer.render(azimuth=a) for a in range(0, 360, 45)]
print(f"{len(frames)} frames, {renderer.stats['volume_uploads']} volume upload(s), "
      f"{renderer.stats['table_builds']} table build(s)")
