"""Kernel speed against solve_ivp (RK45), measured in one process.

Prints, for the paper's normal mode over 150 ms at the default (converged)
step:
  1. the first-call compile (or cache-load) time of the numba kernels;
  2. one run on the kernel (integration alone, and `lms.simulate` with the
     DataFrame it builds) against the same model on `lms.reference`
     (scipy solve_ivp, RK45);
  3. the per-design cost of a 10,000-design batch (`lms.simulate_batch`)
     against the same baseline.

The comparison uses unloading=elastic, bottoming=elastic by default: there RK45 is at its best
(about 1e4 right-hand-side calls). Under the package default (rigid unloading) the members
chatter on and off and RK45 needs about 3e6 calls (minutes) in normal mode, which would
inflate the ratio; pass --unloading rigid to see it.

Usage: python benchmarks/kernel_speed.py [--designs N] [--repeats R] [--unloading U] [--bottoming B]
"""
import argparse
import statistics
import time

import numpy as np

import lms
from lms import kernel
from lms.reference import simulate_reference
from lms.simulate import _arrays, run_arrays


def timed(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--unloading", choices=lms.UNLOADING, default="elastic")
    parser.add_argument("--bottoming", choices=lms.BOTTOMING, default="elastic")
    args = parser.parse_args()

    options = lms.Options(unloading=args.unloading, bottoming=args.bottoming)
    design = lms.load_dataset().design("normal")
    print(f"normal mode, {options.t_end_s * 1e3:g} ms at dt = {options.dt_s:g} s ({options.n_steps} steps), "
          f"unloading={options.unloading}, bottoming={options.bottoming}")

    start = time.perf_counter()
    lms.simulate(design, lms.Options(t_end_s=options.dt_s))
    lms.simulate_batch([design], lms.Options(t_end_s=options.dt_s))  # both kernels: compile or load
    print(f"first call (compile or load from numba's disk cache): {time.perf_counter() - start:.2f} s")

    baseline = timed(lambda: simulate_reference(design, options), 1)
    print(f"baseline solve_ivp RK45, one run:            {baseline * 1e3:10.1f} ms")

    tuning, P, mass, rear, front = _arrays(design, options)
    one = lambda: run_arrays(P[None], mass[None], rear, front, np.array([design.v0_mps]),
                             np.array([design.initial_energy_j]), np.array([design.contact_loss_j]), options)
    integrate = timed(one, args.repeats)
    full = timed(lambda: lms.simulate(design, options), args.repeats)
    print(f"kernel, one run, integration only:           {integrate * 1e3:10.3f} ms   {baseline / integrate:8.0f}x")
    print(f"lms.simulate, one run, with history frame:   {full * 1e3:10.3f} ms   {baseline / full:8.0f}x")

    rng = np.random.default_rng(0)
    designs = []
    for _ in range(args.designs):
        d = design
        for member in design.member_ids:
            d = d.with_member(member, energy_index=float(rng.uniform(0.0, 0.5)))
        designs.append(d)
    start = time.perf_counter()
    batch = lms.simulate_batch(designs, options)
    elapsed = time.perf_counter() - start
    per_design = elapsed / args.designs
    print(f"batch of {args.designs} designs: {elapsed:.2f} s in all (tuning and set-up included), "
          f"{per_design * 1e3:.3f} ms per design   {baseline / per_design:8.0f}x")
    print(f"  batch closure error, worst design: {batch['energy_closure_error'].max():.1e} of E0; numba threads: "
          f"{kernel.numba_threads()}")


if __name__ == "__main__":
    main()
