"""The explorer in a real browser: Voila on 127.0.0.1, Debian's headless chromium, Playwright."""
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

import lms

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"


def ensure_chromium():
    """Install Debian's chromium if it is missing (CI runs as root on Debian)."""
    if Path(CHROMIUM).exists():
        return
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        pytest.fail("Debian's chromium is needed: apt-get install -y chromium")
    subprocess.run(["apt-get", "update", "-qq"], check=True, timeout=600)
    subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], check=True, timeout=1200,
                   env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"})


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def voila_url(tmp_path_factory):
    ensure_chromium()
    port = free_port()
    log = open(tmp_path_factory.mktemp("voila") / "voila.log", "w")
    server = subprocess.Popen(
        [sys.executable, "-m", "voila", str(ROOT / "notebooks" / "explorer.ipynb"), f"--port={port}", "--no-browser",
         "--Voila.ip=127.0.0.1", "--Voila.port_retries=0"],
        stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path_factory.mktemp("voila-cwd"))
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 90
    while True:
        try:
            urllib.request.urlopen(url + "voila/static/", timeout=5)
            break
        except urllib.error.HTTPError:  # any HTTP answer means the server is up
            break
        except OSError:
            if server.poll() is not None or time.monotonic() > deadline:
                server.kill()
                pytest.fail(f"voila did not start: {Path(log.name).read_text()[-2000:]}")
            time.sleep(0.5)
    yield url
    server.terminate()
    try:
        server.wait(timeout=20)
    except subprocess.TimeoutExpired:
        server.kill()
    log.close()


def test_lambda_slider_changes_the_peak_readout(voila_url, dataset):
    from playwright.sync_api import sync_playwright

    paper = lms.simulate(dataset.design("normal")).peak_body_decel_g
    changed = lms.simulate(dataset.design("normal").with_member("front_frame", energy_index=0.6)).peak_body_decel_g
    assert f"{paper:.2f}" != f"{changed:.2f}"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
            "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"])
        try:
            page = browser.new_page()
            page.goto(voila_url, timeout=120_000)
            peak = page.locator(".lms-readout-peak .lms-value")
            peak.wait_for(timeout=120_000)
            assert peak.inner_text() == f"{paper:.2f}"
            readout = page.locator(".lms-lambda-front_frame .widget-readout")
            readout.click()
            page.keyboard.press("Control+A")
            page.keyboard.type("0.6")
            page.keyboard.press("Enter")
            page.wait_for_function(
                "expected => document.querySelector('.lms-readout-peak .lms-value').innerText === expected",
                arg=f"{changed:.2f}", timeout=60_000)
            assert peak.inner_text() == f"{changed:.2f}"
        finally:
            browser.close()
