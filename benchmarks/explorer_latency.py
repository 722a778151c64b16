"""Explorer responsiveness: one control change to updated plots and readouts.

Prints, on the Python side, the median over N changes of the front frame's λ (simulate + SVG
frame + readouts) next to a baseline in the same process (the same update with the whole
figure rendered by matplotlib's SVG backend) and the ratio; then, in a real browser (Voila on
127.0.0.1, headless Chromium, Playwright), the median time from the key press that commits a λ
to the updated plot decoded and painted (`lms.views.browser.control_latency`).

Usage: python benchmarks/explorer_latency.py [--changes N] [--no-browser] [--json FILE]
"""
import argparse
import io
import statistics
import sys
import time
from pathlib import Path

from lms.views.explorer import Explorer

sys.path.insert(0, str(Path(__file__).resolve().parent))
import record  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=40)
    parser.add_argument("--no-browser", action="store_true", help="the Python side only")
    record.add_argument(parser)
    args = parser.parse_args()
    explorer = Explorer()
    values = [0.40, 0.42, 0.44, 0.46, 0.48]

    def change(k):
        start = time.perf_counter()
        explorer.lambdas["front_frame"].value = values[k % len(values)]
        return time.perf_counter() - start

    change(1)  # warm up (compile cache load, first full draw)
    fast = statistics.median(change(k) for k in range(args.changes))

    def plain(k):
        start = time.perf_counter()
        change(k)
        buffer = io.BytesIO()
        explorer._figure.savefig(buffer, format="svg")  # every artist and text laid out and written again
        return time.perf_counter() - start

    baseline = statistics.median(plain(k) for k in range(max(5, args.changes // 4)))
    print(f"explorer update (Python), median of {args.changes} λ changes: {fast * 1000:7.1f} ms")
    print(f"baseline (same update + full matplotlib SVG render):  {baseline * 1000:7.1f} ms   "
          f"ratio {baseline / fast:.1f}x")
    found = {"changes": args.changes, "python_update_ms": fast * 1000, "full_svg_render_ms": baseline * 1000,
             "ratio": baseline / fast}
    if args.no_browser:
        record.write(args.json, "explorer_latency", found)
        return
    from lms.views import browser

    with browser.serve_explorer() as url, browser.explorer_page(url) as page:
        browser.control_latency(page, values=(0.47,))  # warm up
        times, median = browser.control_latency(page, values=(0.50, 0.55, 0.60, 0.52, 0.58, 0.45, 0.62, 0.48))
    print(f"explorer in Chromium, key press to painted plot, median of {len(times)}: {median * 1000:7.1f} ms "
          f"(target <= 300 ms; each: {', '.join(f'{t * 1000:.0f}' for t in times)} ms)")
    found |= {"browser_median_ms": median * 1000, "browser_each_ms": [t * 1000 for t in times],
              "browser_target_ms": 300.0}
    record.write(args.json, "explorer_latency", found)


if __name__ == "__main__":
    main()
