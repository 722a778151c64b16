"""The explorer in a real browser: the one module that drives Voila and headless Chromium.

`serve_explorer` serves ``notebooks/explorer.ipynb`` with Voila on 127.0.0.1 and
`control_latency` times, in the page, how long a control change takes to show: from the key
press that commits a new λ (the slider's readout, Enter) to the updated plot image decoded and
painted (a MutationObserver on the image, then ``img.decode()`` and the next animation frame).
Used by ``tests/test_explorer_browser.py`` and ``benchmarks/explorer_latency.py``.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]

# Installed in the page: stamps the Enter key press and each plot update once it is painted.
PROBE = """() => {
  if (window.__lmsProbe) return;  // installed once: one observer
  const probe = window.__lmsProbe = {pressed: null, shown: []};
  document.addEventListener('keydown', e => { if (e.key === 'Enter') probe.pressed = performance.now(); }, true);
  const img = document.querySelector('img.lms-plots');
  new MutationObserver(async () => {
    const pressed = probe.pressed;
    try { await img.decode(); } catch (e) {}
    requestAnimationFrame(() => probe.shown.push({pressed, shown: performance.now()}));
  }).observe(img, {attributes: true, attributeFilter: ['src']});
}"""


def ensure_chromium():
    """Install Debian's chromium if it is missing (CI runs as root on Debian); RuntimeError if it cannot."""
    if Path(CHROMIUM).exists():
        return
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        raise RuntimeError("Debian's chromium is needed: apt-get install -y chromium")
    subprocess.run(["apt-get", "update", "-qq"], check=True, timeout=600)
    subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], check=True, timeout=1200,
                   env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def serve_explorer(timeout_s=90):
    """Voila serving the explorer notebook on 127.0.0.1; yields its URL, stops it on exit."""
    port = _free_port()
    with tempfile.TemporaryDirectory() as folder:
        log = open(Path(folder) / "voila.log", "w")
        server = subprocess.Popen(
            [sys.executable, "-m", "voila", str(ROOT / "notebooks" / "explorer.ipynb"), f"--port={port}",
             "--no-browser", "--Voila.ip=127.0.0.1", "--Voila.port_retries=0"],
            stdout=log, stderr=subprocess.STDOUT, cwd=folder,
            # the kernel imports this checkout's lms, whatever else is installed
            env={**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)})
        url = f"http://127.0.0.1:{port}/"
        try:
            deadline = time.monotonic() + timeout_s
            while True:
                try:
                    urllib.request.urlopen(url + "voila/static/", timeout=5)
                    break
                except urllib.error.HTTPError:  # any HTTP answer means the server is up
                    break
                except OSError:
                    if server.poll() is not None or time.monotonic() > deadline:
                        raise RuntimeError(f"voila did not start: {Path(log.name).read_text()[-2000:]}") from None
                    time.sleep(0.5)
            yield url
        finally:
            server.terminate()
            try:
                server.wait(timeout=20)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
            log.close()


@contextlib.contextmanager
def explorer_page(url, timeout_ms=120_000):
    """A headless Chromium page with the explorer loaded (its first plot shown); yields the page."""
    from playwright.sync_api import sync_playwright

    ensure_chromium()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(url, timeout=timeout_ms)
            page.locator(".lms-readout-peak .lms-value").wait_for(timeout=timeout_ms)
            page.locator("img.lms-plots").wait_for(timeout=timeout_ms)
            yield page
        finally:
            browser.close()


def set_lambda(page, member_id, value, timeout_ms=60_000):
    """Type `value` into a member's λ readout and press Enter; return the time to the painted plot [s]."""
    count = page.evaluate("() => window.__lmsProbe.shown.length")
    readout = page.locator(f".lms-lambda-{member_id} .widget-readout")
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(f"{value:.3f}")
    page.keyboard.press("Enter")
    page.wait_for_function(f"() => window.__lmsProbe.shown.length > {count}", timeout=timeout_ms)
    entry = page.evaluate(f"() => window.__lmsProbe.shown[{count}]")
    return (entry["shown"] - entry["pressed"]) / 1000.0


def control_latency(page, values=(0.50, 0.55, 0.60, 0.52, 0.58), member_id="front_frame"):
    """Latencies [s] of λ changes of `member_id` through `values`, in the page, and their median."""
    page.evaluate(PROBE)
    times = [set_lambda(page, member_id, value) for value in values]
    return times, statistics.median(times)
