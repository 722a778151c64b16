"""Kernel speed against the fair baseline, measured in one process, in interleaved rounds.

The baseline is the same model on scipy's solve_ivp (RK45, rtol 1e-6, max_step 1e-4 s) with a
plainly vectorised numpy right-hand side (benchmarks/baseline.py); its right-hand-side calls are
printed, and its peak beside the kernel's to show it is the same model. Each round times, one after
the other, the baseline, `lms.model.simulate` with only its summary read, `lms.model.simulate` with its history
frame read, and a batch (`lms.simulate_batch` of 2,000 designs, set-up included, per design); every
other round the kernels go first. A `simulate` contestant is called again and again over as much
wall time as a baseline call takes (the median of its calls so far, a warm-up call included), and
its mean call counted, so that each spans a like stretch of the host's load (which changes within
seconds here). A ratio is the median over the rounds of the round's baseline over the round's
contestant (each round's pair measured next to each other); the times printed are medians.

Then: the memory of a 10,000-design batch, and how the cost grows with the steps (one run) and
with the designs (a batch).

Usage: python benchmarks/kernel_speed.py [--rounds R] [--designs N] [--unloading U] [--bottoming B]
       [--two-way T] [--no-growth] [--json FILE]
"""
import argparse
import dataclasses
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lms  # noqa: E402
from baseline import simulate_baseline  # noqa: E402
import record  # noqa: E402
from lms.model import kernel  # noqa: E402

TARGETS = {"single": 500, "history": 250, "batch": 3000}


def random_designs(design, n, seed=0):
    """n designs of the paper's topology with random energy indices (0 to 0.3 each)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = design
        for member in design.member_ids:
            d = d.with_member(member, energy_index=float(rng.uniform(0.0, 0.3)))
        out.append(d)
    return out


def clock(fn):
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def spread(fn, budget_s, least=5):
    """Mean time of calls of fn [s], called over budget_s of wall time (at least `least` calls)."""
    start = time.perf_counter()
    n = 0
    while n < least or time.perf_counter() - start < budget_s:
        fn()
        n += 1
    return (time.perf_counter() - start) / n


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--designs", type=int, default=2000, help="designs of each round's batch")
    # the continuous reading by default: there RK45 is at its best, so the ratio is the honest one (under the
    # package's default rigid reading RK45 chatters through ~600,000 calls and the ratio flatters the kernel)
    parser.add_argument("--unloading", choices=lms.UNLOADING, default="elastic")
    parser.add_argument("--bottoming", choices=lms.BOTTOMING, default=lms.Options().bottoming)
    parser.add_argument("--two-way", choices=lms.TWO_WAY, default=lms.Options().two_way)
    parser.add_argument("--no-growth", action="store_true", help="skip the memory and growth measurements")
    record.add_argument(parser)
    args = parser.parse_args()

    options = lms.Options(unloading=args.unloading, bottoming=args.bottoming, two_way=args.two_way)
    design = lms.load_dataset().design("normal")
    print(f"normal mode, {options.t_end_s * 1e3:g} ms at dt = {options.dt_s:g} s ({options.n_steps} steps), "
          f"unloading={options.unloading}, bottoming={options.bottoming}, two_way={options.two_way}; "
          f"numba threads {kernel.numba_threads()}")
    first = clock(lambda: (lms.simulate(design, options), lms.simulate_batch([design], options)))
    print(f"first calls (compile, or load from numba's disk cache): {first:.2f} s")
    found = {"unloading": options.unloading, "bottoming": options.bottoming, "two_way": options.two_way,
             "steps": options.n_steps, "rounds": args.rounds, "batch_designs": args.designs,
             "first_calls_s": first}
    designs = random_designs(design, args.designs)

    times = {"baseline": [], "single": [], "history": [], "batch": []}
    calls = peak = None
    warm = simulate_baseline(design, options)[2]  # scipy's and numpy's first calls are slower
    for k in range(args.rounds):
        # each single-run contestant is called over as much wall time as a baseline call takes (its
        # mean call): both then span a like stretch of the host's load, which here changes within
        # seconds; every other round the kernels go first
        def baseline():
            nonlocal peak, calls
            peak, calls, seconds = simulate_baseline(design, options)
            times["baseline"].append(seconds)

        def kernels():
            budget = statistics.median([warm, *times["baseline"]])
            times["single"].append(spread(lambda: lms.simulate(design, options).peak_body_decel_g, budget))
            times["history"].append(spread(lambda: lms.simulate(design, options).to_pandas(), budget))
            times["batch"].append(clock(lambda: lms.simulate_batch(designs, options)) / len(designs))

        for contestant in ((baseline, kernels) if k % 2 == 0 else (kernels, baseline)):
            contestant()
        print(f"  round {k + 1}: baseline {times['baseline'][-1]:.3f} s, simulate {times['single'][-1] * 1e3:.3f} ms, "
              f"with history {times['history'][-1] * 1e3:.3f} ms, batch {times['batch'][-1] * 1e6:.0f} us/design")
    median = {name: statistics.median(values) for name, values in times.items()}
    kern = lms.simulate(design, options).peak_body_decel_g
    print(f"baseline solve_ivp RK45 (vectorised numpy RHS): {median['baseline'] * 1e3:.1f} ms, {calls} RHS calls "
          f"({median['baseline'] / calls * 1e6:.0f} us a call, solver included), peak {peak:.3f} g (kernel {kern:.3f} g)")
    rows = [("single", "lms.model.simulate, summary only"), ("history", "lms.model.simulate, history frame read"),
            ("batch", f"lms.simulate_batch of {len(designs)}, per design")]
    found |= {"baseline_ms": median["baseline"] * 1e3, "baseline_rhs_calls": calls, "baseline_peak_g": peak,
              "kernel_peak_g": kern}
    for key, text in rows:
        ratio = statistics.median(b / c for b, c in zip(times["baseline"], times[key]))
        print(f"{text:<44} {median[key] * 1e3:10.3f} ms   {ratio:8.0f}x   (target {TARGETS[key]}x: "
              f"{'met' if ratio >= TARGETS[key] else 'NOT met'})")
        found |= {f"{key}_ms": median[key] * 1e3, f"{key}_ratio": ratio, f"{key}_target_ratio": TARGETS[key],
                  f"{key}_target_met": ratio >= TARGETS[key]}

    if args.no_growth:
        record.write(args.json, "kernel_speed", found)
        return
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    big = random_designs(design, 10_000, seed=1)
    frame = lms.simulate_batch(big, options).to_pandas()
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"memory of a 10,000-design batch: peak resident set grew {(after - before) / 1024:.0f} MB "
          f"(its summary frame {frame.memory_usage(deep=True).sum() / 2**20:.1f} MB)")
    found |= {"batch_10000_rss_growth_MB": (after - before) / 1024,
              "batch_10000_summary_MB": frame.memory_usage(deep=True).sum() / 2**20}
    print("cost against steps (one run, summary only):")
    for t_end in (0.05, 0.1, 0.15, 0.3):
        o = dataclasses.replace(options, t_end_s=t_end)
        typical = statistics.median(clock(lambda: lms.simulate(design, o)) for _ in range(10))
        print(f"  {o.n_steps:6d} steps: {typical * 1e3:7.3f} ms = {typical / o.n_steps * 1e9:5.0f} ns a step")
        found[f"single_{o.n_steps}_steps_ms"] = typical * 1e3
    print("cost against designs (a batch, set-up included):")
    for n in (500, 1000, 2000, 4000):
        elapsed = clock(lambda: lms.simulate_batch(big[:n], options))
        print(f"  {n:5d} designs: {elapsed:6.2f} s = {elapsed / n * 1e6:5.0f} us a design")
        found[f"batch_{n}_designs_us_per_design"] = elapsed / n * 1e6
    record.write(args.json, "kernel_speed", found)


if __name__ == "__main__":
    main()
