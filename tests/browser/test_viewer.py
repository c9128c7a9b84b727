#!/usr/bin/env python3
"""The viewer in a real headless Chromium (issue 16).

Starts `clrender serve` on a free port, opens the page through chromedriver
and checks what a person would see: a non-blank image; a drag on it turns
the volume (the image changes); dragging a transfer-function point changes
the image; the page's "save scene" file rendered by `clrender --scene`
gives the page's image, pixel for pixel. Takes a screenshot of the page
(the README's docs/images/viewer.png is one).

    test_viewer.py CLRENDER SCREENSHOT.png

Exits 77 (ctest: skipped) with a message when Chromium, chromedriver or
python3-selenium is missing. No timing is asserted: every wait is a bounded
poll for a state the page reports (window.clrenderViewer.settled()).
"""
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77


def skip(why):
    print("SKIPPED: " + why)
    sys.exit(SKIP)


try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.actions.action_builder import ActionBuilder
    from selenium.webdriver.common.by import By
except ImportError:
    skip("python3-selenium is not installed")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver") or (
    "/usr/bin/chromedriver" if os.path.exists("/usr/bin/chromedriver") else None)
if not CHROMIUM or not DRIVER:
    skip("chromium or chromium-driver is not installed")

try:
    import OpenImageIO as oiio
except ImportError:
    oiio = None

WAIT_S = 180  # generous: the first render compiles the kernels on PoCL


def wait_for(what, condition, timeout=WAIT_S):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError("timed out after %d s waiting for %s" % (timeout, what))


def main():
    clrender, screenshot = sys.argv[1], sys.argv[2]
    work = tempfile.mkdtemp(prefix="clrender_viewer_")
    server = subprocess.Popen(
        [clrender, "serve", "--volume", "builtin:coulomb:96", "--size", "320x320",
         "--silhouette", "exact", "--background", "0.12,0.12,0.14",
         "--azimuth", "20", "--elevation", "25", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    driver = None
    try:
        line = server.stdout.readline().strip()
        assert line.startswith("clrender: serving http://"), "first line: %r (stderr: %s)" % (
            line, server.stderr.read() if server.poll() is not None else "")
        url = line[len("clrender: serving "):]
        print("server:", url)

        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    "--window-size=1280,1040", "--user-data-dir=" + os.path.join(work, "profile")):
            options.add_argument(arg)
        options.add_experimental_option("prefs", {
            "download.default_directory": work, "download.prompt_for_download": False})
        driver = webdriver.Chrome(service=Service(DRIVER), options=options)
        driver.get(url)
        js = lambda expr: driver.execute_script("return window.clrenderViewer && (" + expr + ")")

        def settled_hash():
            wait_for("a full-resolution frame at rest", lambda: js("clrenderViewer.settled()"))
            return js("clrenderViewer.frameHash()")

        # 1. A non-blank image.
        h0 = settled_hash()
        covered = js("clrenderViewer.nonBlank()")
        print("first frame", h0, "covering %.3f of the image" % covered)
        assert covered > 0.05, "the image is blank (%.3f of pixels opaque)" % covered
        assert not driver.find_element(By.ID, "message").text, driver.find_element(
            By.ID, "message").text

        # 2. A drag turns the volume: a new camera, a different image.
        canvas = driver.find_element(By.ID, "image")
        r = driver.execute_script("const r = arguments[0].getBoundingClientRect();"
                                  "return [r.left, r.top, r.width, r.height];", canvas)
        cx, cy = int(r[0] + r[2] / 2), int(r[1] + r[3] / 2)
        actions = ActionBuilder(driver)
        actions.pointer_action.move_to_location(cx, cy).pointer_down()
        for k in range(1, 9):
            actions.pointer_action.move_to_location(cx + 10 * k, cy + 3 * k)
        actions.pointer_action.pointer_up()
        actions.perform()
        azimuth = js("clrenderViewer.scene.azimuth")
        assert azimuth != 20, "the drag did not move the camera (azimuth %r)" % azimuth
        h1 = settled_hash()
        print("after the drag: azimuth", azimuth, h1)
        assert h1 != h0, "the image did not change after turning the volume"
        driver.execute_script("window.scrollTo(0, 0)")
        with open(screenshot, "wb") as f:
            f.write(driver.get_screenshot_as_png())

        # 3. Drag the highest attenuation point of the editor down.
        tf = js("clrenderViewer.tf")
        points = tf["attenuation"]
        i = max(range(len(points)), key=lambda k: points[k][1])
        pos = driver.execute_script("""
            const c = document.getElementById('tf'), r = c.getBoundingClientRect();
            const tm = Math.max(1e-6, Number(document.getElementById('taumax').value) || 1);
            const [x, t] = arguments[0];
            // A point on the canvas's edge is grabbed 3 pixels inside it.
            const px = Math.min(c.width - 3, Math.max(3, x * c.width)), py = c.height - Math.min(1, Math.max(0, t / tm)) * c.height;
            return [r.left + px * r.width / c.width, r.top + py * r.height / c.height,
                    r.top + r.height * 0.8];""", points[i])
        before = json.dumps(points)
        actions = ActionBuilder(driver)
        actions.pointer_action.move_to_location(int(pos[0]), int(pos[1])).pointer_down()
        actions.pointer_action.move_to_location(int(pos[0]), int((pos[1] + pos[2]) / 2))
        actions.pointer_action.move_to_location(int(pos[0]), int(pos[2]))
        actions.pointer_action.pointer_up()
        actions.perform()
        after = json.dumps(js("clrenderViewer.tf")["attenuation"])
        print("tf point", i, points[i], "at", pos, "now", after)
        assert after != before, "the drag did not move the transfer-function point"
        assert js("typeof clrenderViewer.scene.tf === 'object'"), "the scene has no inline tf"
        h2 = settled_hash()
        print("after the tf edit:", h2)
        assert h2 != h1, "the image did not change after editing the transfer function"

        # 4. Save the scene through the page's button; render it with the CLI.
        driver.find_element(By.ID, "savescene").click()
        saved = os.path.join(work, "scene.json")
        wait_for("the saved scene file", lambda: os.path.exists(saved) and os.path.getsize(saved) > 0
                 and not os.path.exists(saved + ".crdownload"), timeout=60)
        with open(saved) as f:
            scene = json.load(f)
        assert scene["size"] == "320x320", scene.get("size")
        page_rgba = base64.b64decode(driver.execute_script(
            "const a = clrenderViewer.lastFrame.rgba; let s = '';"
            "for (let i = 0; i < a.length; i += 8192) s += String.fromCharCode.apply(null, a.subarray(i, i + 8192));"
            "return btoa(s);"))
        cli_png = os.path.join(work, "cli.png")
        subprocess.run([clrender, "--scene", saved, "-o", cli_png, "--quiet"], check=True)
        if oiio is None:
            print("note: python3-openimageio missing; the CLI image is not compared")
        else:
            # Straight alpha as stored (OpenImageIO premultiplies by default).
            config = oiio.ImageSpec()
            config.attribute("oiio:UnassociatedAlpha", 1)
            img = oiio.ImageInput.open(cli_png, config)
            spec = img.spec()
            pixels = img.read_image("uint8")
            img.close()
            assert (spec.width, spec.height, spec.nchannels) == (320, 320, 4), (
                spec.width, spec.height, spec.nchannels)
            cli_rgba = pixels.tobytes()
            assert len(cli_rgba) == len(page_rgba)
            diff = sum(1 for a, b in zip(cli_rgba, page_rgba) if a != b)
            print("CLI image vs the page's: %d of %d bytes differ" % (diff, len(cli_rgba)))
            assert diff == 0, "the saved scene renders differently with the CLI"
        print("screenshot:", screenshot)
    finally:
        if driver is not None:
            driver.quit()
        server.terminate()
        try:
            code = server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            code = server.wait()
        shutil.rmtree(work, ignore_errors=True)
    assert code == 0, "clrender serve exited %d on SIGTERM" % code
    print("clrender serve exited 0 on SIGTERM")


if __name__ == "__main__":
    main()
