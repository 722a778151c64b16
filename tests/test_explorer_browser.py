"""The explorer in a real browser: Voila on 127.0.0.1, Debian's headless chromium, Playwright."""
import pytest

import lms
from lms.views import browser

pytestmark = [pytest.mark.slow, pytest.mark.browser]



@pytest.fixture(scope="module")
def voila_url():
    try:
        browser.ensure_chromium()
    except RuntimeError as error:
        pytest.fail(str(error))
    with browser.serve_explorer() as url:
        yield url


def test_lambda_slider_changes_the_peak_readout(voila_url, dataset):
    paper = lms.simulate(dataset.design("normal")).peak_body_decel_g
    changed = lms.simulate(dataset.design("normal").with_member("front_frame", energy_index=0.6)).peak_body_decel_g
    assert f"{paper:.2f}" != f"{changed:.2f}"
    with browser.explorer_page(voila_url) as page:
        peak = page.locator(".lms-readout-peak .lms-value")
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


def test_plots_are_vector_and_titled_once(voila_url):
    with browser.explorer_page(voila_url) as page:
        src = page.locator("img.lms-plots").get_attribute("src")
        kind = page.evaluate("async src => (await (await fetch(src)).blob()).type", src)
        assert kind == "image/svg+xml"  # sharp at any size and pixel density, not a bitmap
        assert page.locator("text=lms explorer").count() == 1  # the notebook's heading, once


def test_every_control_change_is_painted(voila_url, capsys):
    # the latency is printed, not asserted (tests never assert on wall time; the figure is
    # benchmarks/explorer_latency.py's): each change must reach a painted plot at all
    with browser.explorer_page(voila_url) as page:
        browser.control_latency(page, values=(0.47,))  # warm up: first messages, caches
        times, median = browser.control_latency(page)
    with capsys.disabled():
        print(f"\nexplorer in Chromium: λ change to painted plot, {len(times)} changes: median {median * 1000:.0f} ms, "
              f"each {', '.join(f'{t * 1000:.0f}' for t in times)} ms")
    assert len(times) == 5 and all(0 < t < float("inf") for t in times), times
