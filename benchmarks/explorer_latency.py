"""Explorer responsiveness: one control change to updated plots and readouts.

Prints the median over N changes of the front frame's λ slider (simulate + redraw + PNG), next
to a baseline in the same process: the same update drawn the plain way (the whole figure
redrawn with `savefig`), and the ratio.

Usage: python benchmarks/explorer_latency.py [--changes N]
"""
import argparse
import io
import statistics
import time

from lms.explorer import Explorer


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=40)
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
        explorer._figure.savefig(buffer, format="png")  # full redraw of every artist and text
        return time.perf_counter() - start

    baseline = statistics.median(plain(k) for k in range(args.changes))
    print(f"explorer update, median of {args.changes} λ changes: {fast * 1000:7.1f} ms (target <= 150 ms)")
    print(f"baseline (same update + full savefig redraw):  {baseline * 1000:7.1f} ms   ratio {baseline / fast:.1f}x")


if __name__ == "__main__":
    main()
