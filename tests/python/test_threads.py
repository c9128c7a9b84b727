"""The GIL is released while rendering: threads render at once and get the
images they get one after another."""
import threading
import time

import numpy as np

import clrender
from conftest import assert_same_image

SCENES = [dict(azimuth=a, elevation=10 * i, iso=[(3.0 + i, 0.5, "#ff8800")])
          for i, a in enumerate((0, 40, 95, 200))]


def test_four_threads_render_the_sequential_images():
    keys = dict(size=(40, 32))
    sequential = [clrender.render("builtin:coulomb:48", **s, **keys) for s in SCENES]
    results = [None] * 4
    start = threading.Barrier(4)

    def work(i):
        start.wait()
        results[i] = clrender.render("builtin:coulomb:48", **SCENES[i], **keys)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(4):
        assert_same_image(results[i], sequential[i], f"thread {i}")
    assert len({r.tobytes() for r in results}) == 4  # four different pictures


def test_python_runs_while_a_frame_renders():
    # The worker takes t0 and t1 holding the GIL, just around one render
    # call. Had the call kept the GIL, the main thread could not take a
    # single time stamp between them, however long the frame: no other
    # thread runs while a C++ call holds the GIL. Released, the main thread
    # takes one each tenth of a millisecond or so. The test asks for one,
    # not for any frame time (a frame takes what the machine takes).
    renderer = clrender.Renderer("builtin:marschner-lobb:64", size=(256, 256), step=0.05,
                                 no_empty_space_skipping=True)
    renderer.render()  # the program is built
    times = {}

    def work():
        t0 = time.perf_counter()
        renderer.render(azimuth=30)
        times["t1"] = time.perf_counter()
        times["t0"] = t0

    stamps = []
    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        time.sleep(0.0001)
        stamps.append(time.perf_counter())
    t.join()
    t0, t1 = times["t0"], times["t1"]
    inside = sum(t0 < s < t1 for s in stamps)
    print(f"frame {1e3 * (t1 - t0):.0f} ms, {inside} of {len(stamps)} time stamps inside it")
    assert inside >= 1


def test_threads_sharing_one_renderer_take_turns():
    renderer = clrender.Renderer("builtin:sphere:32", iso=[(0.5, 0.6, "#ffffff")], size=(24, 24))
    expected = {a: renderer.render(azimuth=a) for a in (0, 60, 120, 180)}
    got = {}

    def work(a):
        got[a] = renderer.render(azimuth=a)

    threads = [threading.Thread(target=work, args=(a,)) for a in expected]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a in expected:
        assert_same_image(got[a], expected[a], f"azimuth {a}")
    assert renderer.stats["volume_uploads"] == 1
