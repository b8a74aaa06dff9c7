"""End-to-end test of ``usv-mujoco view`` in headless Chromium.

The viewer runs as a subprocess on a free port (``--port 0``; the bound URL
comes back on its ``--json`` stdout) and writes ``--status-file``, the
simulation's own read-out. One headless Chromium (software WebGL through
SwiftShader) is driven over the Chrome DevTools Protocol with the
``websockets`` client that viser already depends on — no node, no npm:

0. from the moment the GUI arrives, several screenshots over the first seconds:
   the panel shows no blank block (rows of its background colour) and its
   status line counts at least one client;
1. the page connects: the server counts the client, and the rendered DOM
   holds the GUI panel, the status line and the vessel's scene nodes
   (``/vessel``, ``/vessel/hull`` … in viser's scene tree);
2. a screenshot shows the hull: the centre of the view (the initial camera
   looks at the boat) changes when "Show vessel" hides it, the rest does not;
3. typing a speed setpoint into the slider's number field engages the
   autopilot and the simulated surge speed rises (status file and DOM); the
   thrust arrows show (red port, green starboard pixels in the view);
4. a click on the water adds a waypoint that the autopilot follows.
"""

from __future__ import annotations

import base64
import io
import json
import math
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

CHROMIUM = Path("/usr/bin/chromium")
if not CHROMIUM.exists():
    pytest.skip(
        "headless Chromium is not installed (/usr/bin/chromium missing; apt-get install chromium)",
        allow_module_level=True,
    )

from PIL import Image  # noqa: E402  (matplotlib's dependency; only needed when Chromium is there)
from websockets.sync.client import connect  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
WINDOW = (1400, 900)  # the panel's first screen must show the status, the autopilot and both plots
SPEED_SETPOINT = 1.5  # [m/s], typed into the speed slider's number field
FIRST_SCREENS = 1  # screenshots of the panel as the page starts (the later ones are checked too)
#: fresh pages shot by Chromium's own --screenshot after this much virtual time [ms]: what a user's first look
#: at the page is (before the fix, 2 of 4 such pictures had a ~400 px blank block in the panel)
FRESH_PAGES = (2000, 5000)


def viewer_command() -> list[str]:
    script = Path(sys.executable).with_name("usv-mujoco")
    return [str(script)] if script.exists() else [sys.executable, "-m", "usv_mujoco"]


def read_json_line(proc: subprocess.Popen, timeout: float) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready and (line := proc.stdout.readline()):
            return json.loads(line)
        if proc.poll() is not None:
            break
    raise AssertionError(f"the viewer did not start (exit {proc.poll()})")


def wait_for(predicate, timeout: float, what: str, every: float = 0.1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


class Browser:
    """Headless Chromium driven over the DevTools protocol (one page)."""

    def __init__(self, profile: Path) -> None:
        profile.mkdir(parents=True, exist_ok=True)
        self.proc = subprocess.Popen(
            [
                str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                "--use-angle=swiftshader", "--no-first-run", "--disable-background-networking",
                f"--user-data-dir={profile}", "--remote-debugging-port=0",
                f"--window-size={WINDOW[0]},{WINDOW[1]}", "about:blank",
            ],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        port_file = profile / "DevToolsActivePort"
        wait_for(lambda: port_file.exists() and len(port_file.read_text().splitlines()) >= 2, 20, "Chromium")
        port = int(port_file.read_text().splitlines()[0])
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10))
        page = next(t for t in targets if t["type"] == "page")
        self.ws = connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=10)
        self._id = 0

    def send(self, method: str, **params):
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:  # skip events until our reply
            msg = json.loads(self.ws.recv(timeout=30))
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def js(self, expression: str):
        result = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self) -> np.ndarray:
        png = base64.b64decode(self.send("Page.captureScreenshot", format="png")["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)

    def press(self, key: str, code: int) -> None:
        for kind in ("keyDown", "keyUp"):
            self.send("Input.dispatchKeyEvent", type=kind, key=key, code=key, windowsVirtualKeyCode=code)

    def close(self) -> None:
        try:
            self.ws.close()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.fixture
def viewer(tmp_path):
    status = tmp_path / "status.json"
    proc = subprocess.Popen(
        [*viewer_command(), "view", "--port", "0", "--json", "--fps", "10", "--status-file", str(status)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )  # fmt: skip
    try:
        serving = read_json_line(proc, 60)
        yield serving["url"], status
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
    assert proc.returncode == 130, proc.stderr.read()  # stopped by SIGINT, as every command


@pytest.fixture
def browser(tmp_path):
    b = Browser(tmp_path / "chromium-profile")
    yield b
    b.close()
    shutil.rmtree(tmp_path / "chromium-profile", ignore_errors=True)


def read_status(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return {}


def settled_screenshot(browser: Browser, timeout: float = 20.0) -> np.ndarray:
    """A screenshot once two in a row agree on the 3D view (its first frames fade in).

    Only the left part of the window is compared: the GUI panel on the right
    updates its status text all the time.
    """
    previous = browser.screenshot()
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        time.sleep(0.5)
        current = browser.screenshot()
        view = (slice(None), slice(0, int(0.6 * current.shape[1])))
        if current.shape == previous.shape and changed(current, previous, view, level=24) < 0.002:
            return current
        previous = current
    raise AssertionError("the rendering did not settle")


def changed(a: np.ndarray, b: np.ndarray, box: tuple[slice, slice], level: int = 40) -> float:
    """Fraction of pixels in ``box`` whose colour differs by more than ``level`` (of 255) between a and b."""
    return float(np.mean(np.abs(a[box] - b[box]).max(axis=2) > level))


def click_label(browser: Browser, text: str) -> None:
    """Click the GUI input whose label starts with ``text``."""
    clicked = browser.js(
        f"""(() => {{
          const label = [...document.querySelectorAll('label')].find(l => l.textContent.startsWith({text!r}));
          const input = label && document.getElementById(label.htmlFor);
          if (!input) return false;
          input.click();
          return true;
        }})()"""
    )
    assert clicked, f"no GUI input labelled {text!r}"


def click_button(browser: Browser, text: str) -> None:
    """Click the GUI button whose text is ``text``."""
    clicked = browser.js(
        f"""(() => {{
          const b = [...document.querySelectorAll('button')].find(x => x.textContent.trim() === {text!r});
          if (!b) return false;
          b.click();
          return true;
        }})()"""
    )
    assert clicked, f"no GUI button {text!r}"


def status_text(browser: Browser) -> str:
    return browser.js("document.body.innerText") or ""


PANEL = """(() => {
  const status = [...document.querySelectorAll('p')].find(p => p.textContent.trim().startsWith('t ='));
  const view = status && status.closest('.mantine-ScrollArea-viewport');
  if (!view) return null;
  const r = view.getBoundingClientRect();
  return {left: r.left, top: r.top, right: r.right, bottom: r.bottom, text: status.textContent};
})()"""


def longest_blank_run(image: np.ndarray, panel: dict, inset: int = 12) -> int:
    """The tallest run of rows [px] of the panel's content area in ``image`` that are blank: the panel's
    background colour across the whole width (``inset`` px in from its sides)."""
    box = image[int(panel["top"]) : int(panel["bottom"]), int(panel["left"]) + inset : int(panel["right"]) - inset]
    background = np.median(box.reshape(-1, 3), axis=0)
    blank = np.mean(np.abs(box - background).max(axis=2) > 12, axis=1) < 0.002
    longest = run = 0
    for row in blank:
        run = run + 1 if row else 0
        longest = max(longest, run)
    return longest


def fresh_page_screenshot(url: str, budget_ms: int, path: Path) -> np.ndarray:
    """A new page of ``url`` shot by Chromium's --screenshot once ``budget_ms`` of virtual time went by."""
    subprocess.run(
        [str(CHROMIUM), "--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
         f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--virtual-time-budget={budget_ms}",
         f"--user-data-dir={path.with_suffix('.profile')}", f"--screenshot={path}", url],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=90, check=False,
    )  # fmt: skip
    shutil.rmtree(path.with_suffix(".profile"), ignore_errors=True)
    assert path.exists(), f"Chromium wrote no screenshot of {url}"
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


def arrow_pixels(image: np.ndarray) -> tuple[int, int]:
    """(red, green) pixels of the 3D view (left of the panel): the port and starboard thrust arrows'."""
    view = image[:, : int(0.7 * image.shape[1])]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    red = (r > 150) & (g < 90) & (b < 90)
    green = (g > 120) & (g > b + 40) & (g > r + 40)
    return int(red.sum()), int(green.sum())


def test_view_in_headless_chromium(viewer, browser, tmp_path):
    url, status_file = viewer
    # new pages shot by Chromium alone (before the page below loads: two rendering pages starve each other)
    fresh = [fresh_page_screenshot(url, budget, tmp_path / f"fresh_{k}.png") for k, budget in enumerate(FRESH_PAGES)]
    browser.send("Page.enable")
    browser.send("Page.navigate", url=url)

    # 0. the panel from the moment its GUI arrives: several screenshots over the first seconds (while software
    # WebGL builds the scene), each with the status line at the top of the panel, no blank block in it, and
    # at least one client counted by the page that shows it
    first = wait_for(lambda: browser.js(PANEL), 30, "the GUI panel")  # the page's first look at its GUI
    status_top = browser.js("[...document.querySelectorAll('p')].find(p => p.textContent.trim().startsWith('t ='))"
                            ".getBoundingClientRect().top")  # fmt: skip
    assert status_top - first["top"] < 60, (status_top, first)  # the status line at the top of the panel
    clients = re.search(r"clients (\d+)", first["text"])
    assert clients and int(clients.group(1)) >= 1, first["text"]
    for k in range(FIRST_SCREENS):
        shot = browser.screenshot()
        panel = browser.js(PANEL)
        Image.fromarray(shot.astype(np.uint8)).save(tmp_path / f"first_{k}.png")
        blank = longest_blank_run(shot, panel)
        assert blank < 100, f"screenshot {k}: a blank block {blank} px tall in the panel ({tmp_path})"
        clients = re.search(r"clients (\d+)", panel["text"])
        assert clients and int(clients.group(1)) >= 1, f"screenshot {k}: {panel['text']!r}"
        time.sleep(0.5)
    for k, shot in enumerate(fresh):  # the new pages, as a user's first look at them
        top = {**panel, "bottom": panel["top"] + 400}  # the panel's upper part: where the blank block was
        blank = longest_blank_run(shot, top)
        assert blank < 100, f"fresh page {k}: a blank block {blank} px tall in the panel ({tmp_path})"

    # 1. connected: the server counts the client; the DOM shows the panel, the status, the scene nodes
    wait_for(lambda: read_status(status_file).get("clients", 0) >= 1, 20, "the server to see the browser")
    wait_for(lambda: browser.js("!!document.querySelector('[data-scene-node=\"/vessel\"]')"), 20, "scene tree")
    wait_for(lambda: re.search(r"u = -?\d+\.\d\d m/s", status_text(browser)), 10, "the status line")
    browser.js("document.querySelector('[data-scene-node=\"/vessel\"]').click()")  # expand /vessel
    wait_for(lambda: browser.js("!!document.querySelector('[data-scene-node=\"/vessel/hull\"]')"), 10, "hull node")
    dom = browser.js("document.documentElement.outerHTML")
    (tmp_path / "dom.html").write_text(dom)
    for node in ("/vessel", "/vessel/hull", "/water", "/trail", "/wind", "/grid"):
        assert f'data-scene-node="{node}"' in dom, node
    text = status_text(browser)
    assert "usv-mujoco" in text and "open loop" in text and "Speed setpoint [m/s]" in text
    assert "Pause" in text and "Reset" in text and "Surge speed" in text and "Thruster commands" in text

    # 1b. the panel's first screen: no blank block above the status line, the plots in view (not cut off),
    # a client counted, the autopilot named in words, no engage button while nothing is engaged to
    layout = wait_for(lambda: browser.js(
        """(() => {
          const find = (text) => [...document.querySelectorAll('*')].find(
              e => e.childElementCount === 0 && e.textContent.trim().startsWith(text));
          const status = [...document.querySelectorAll('p')].find(p => p.textContent.trim().startsWith('t ='));
          const title = find('usv-mujoco'), plot = find('Thruster commands');
          if (!title || !status || !plot) return null;
          const r = (e) => e.getBoundingClientRect();
          return {title: r(title).bottom, status: r(status).top, plot: r(plot).bottom, height: innerHeight};
        })()"""), 20, "the panel's layout")  # fmt: skip
    assert layout["status"] - layout["title"] < 60, layout  # the status right under the title bar
    assert layout["plot"] < layout["height"], layout  # both plots on the first screen
    wait_for(lambda: "clients 1" in status_text(browser), 10, "the status line to count the browser")
    text = status_text(browser)
    assert "Built-in autopilot" in text and "usv_mujoco.controllers" not in text
    assert "Engage autopilot" in text and "Autopilot engaged" not in text  # open loop: the button engages

    # 2. the hull is visible: hiding the vessel changes the centre of the view, not the rest
    # (paused, so that the boat, its trail and the followed world stand still between the two pictures)
    click_button(browser, "Pause")
    wait_for(lambda: read_status(status_file).get("paused") is True, 10, "the simulation to pause")
    with_hull = settled_screenshot(browser)
    Image.fromarray(with_hull.astype(np.uint8)).save(tmp_path / "with_hull.png")
    assert longest_blank_run(with_hull, browser.js(PANEL)) < 100, tmp_path
    click_label(browser, "Show vessel")
    time.sleep(1.0)
    without_hull = settled_screenshot(browser)
    Image.fromarray(without_hull.astype(np.uint8)).save(tmp_path / "without_hull.png")
    click_label(browser, "Show vessel")
    h, w, _ = with_hull.shape
    centre = (slice(int(0.35 * h), int(0.75 * h)), slice(int(0.33 * w), int(0.63 * w)))
    corner = (slice(int(0.75 * h), h - 60), slice(int(0.10 * w), int(0.30 * w)))  # water, left of the axes
    assert changed(with_hull, without_hull, centre) > 0.05, "no hull in the centre of the view"
    assert changed(with_hull, without_hull, corner) < 0.01, "the view changed away from the hull"
    water = np.median(without_hull[centre].reshape(-1, 3), axis=0)
    hull_pixels = np.abs(with_hull[centre] - water).max(axis=2) > 40
    assert hull_pixels.mean() > 0.05  # the hull differs from the water behind it
    click_button(browser, "Resume")
    wait_for(lambda: read_status(status_file).get("paused") is False, 10, "the simulation to resume")

    # 3. the speed setpoint slider drives the simulated boat
    assert read_status(status_file)["mode"] == "open loop"
    u_before = read_status(status_file)["u"]
    focused = browser.js(
        """(() => {
          const label = [...document.querySelectorAll('label')].find(l => l.textContent.startsWith('Speed setpoint'));
          const field = label && document.getElementById(label.htmlFor).parentElement.querySelector('input[type=text]');
          if (!field) return false;
          field.focus();
          field.select();
          return document.activeElement === field;
        })()"""
    )
    assert focused, "speed setpoint field not found"
    browser.send("Input.insertText", text=f"{SPEED_SETPOINT}")
    browser.press("Enter", 13)
    status = wait_for(
        lambda: (s := read_status(status_file)).get("speed_setpoint") == SPEED_SETPOINT and s,
        10,
        "the setpoint to reach the simulation",
    )
    assert status["mode"] == "autopilot"
    status = wait_for(lambda: (s := read_status(status_file))["u"] > 0.8 and s, 20, "the boat to speed up")
    assert status["u"] > u_before + 0.7

    def shown_speed() -> float:
        match = re.search(r"u = (-?\d+\.\d\d) m/s", status_text(browser))
        return float(match.group(1)) if match else 0.0

    wait_for(lambda: shown_speed() > 0.3, 20, "the page's status line to show the boat under way", every=0.3)
    assert "autopilot: speed 1.50 m/s" in status_text(browser)
    wait_for(lambda: "Autopilot engaged" in status_text(browser), 10, "the button to say the autopilot drives")
    under_way = browser.screenshot()  # both engines push: their arrows show over the water behind the boat
    Image.fromarray(under_way.astype(np.uint8)).save(tmp_path / "thrust.png")
    red, green = arrow_pixels(under_way)
    assert longest_blank_run(under_way, browser.js(PANEL)) < 100, tmp_path
    assert red > 20 and green > 20, (red, green, tmp_path)

    # 4. a click on the water adds a waypoint, which the autopilot follows
    assert read_status(status_file)["waypoints"] == []
    width, height = browser.js("[innerWidth, innerHeight]")
    x, y = int(0.25 * width), int(0.85 * height)  # lower left of the view: water near the boat
    for kind in ("mousePressed", "mouseReleased"):
        browser.send("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)
    status = wait_for(lambda: (s := read_status(status_file))["waypoints"] and s, 15, "the clicked waypoint")
    (wx, wy), boat = status["waypoints"][0], (status["x"], status["y"])
    assert 2.0 < math.hypot(wx - boat[0], wy - boat[1]) < 200.0  # on the water, in view of the boat
    assert status["mode"] == "autopilot"
    wait_for(lambda: "LOS to 1 waypoint" in status_text(browser), 10, "the status line to show the waypoint")
    Image.fromarray(browser.screenshot().astype(np.uint8)).save(tmp_path / "under_way.png")
