"""Two builds of the lanes' kernel side by side in one process: block size, vector width, or two versions.

`lms/model/lanes.py` is loaded twice as modules of their own (numba's disk cache off, so each compiles
here): build A with `--lanes-a` designs a block, build B with `--lanes-b`, B optionally compiled with
LLVM told to use `--width-b` doubles a vector (`-force-vector-width`; 0 leaves LLVM's choice).
`--source-a FILE` builds A from another version of the file (an older one, from `git show`), with
`--kernel-a FILE` the kernel.py it imports (default: the package's; give the same version's, as
`git show` writes it, when its lanes.py needs that kernel). Each build compiles its own copies of
laws.py, kernel.py and lanes.py (`benchmarks/builds.py`). `--no-inline-a` builds A without numba's
``inline="always"`` (`lms.model.laws.inlined` made plain `jit`): what that inlining is worth. Both
run the same designs in interleaved rounds; the outputs must be equal bit for bit; it prints the
medians and their ratio. The README's block-size comparisons (16, 24, 32, 64 lanes) and its
8-wide-vector figures come from this script.

Usage: python benchmarks/lanes_ab.py [--lanes-a 16] [--lanes-b 32] [--width-b 0] [--source-a FILE] [--kernel-a FILE]
       [--no-inline-a]
       [--designs 512] [--rounds 10] [--unloading elastic] [--bottoming B] [--two-way T] [--json FILE]
"""
import argparse
import dataclasses
import importlib
import statistics
import sys
import time
from pathlib import Path

import llvmlite.binding as ll
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import builds  # noqa: E402
import lms  # noqa: E402
import record  # noqa: E402
from kernel_speed import random_designs  # noqa: E402
from lms.model import layout  # noqa: E402
from lms.model.simulate import largest_step  # noqa: E402


def build(name, lanes, path=ROOT / "lms" / "model" / "lanes.py", kernel=None, inline=True):
    """A lanes.py (lms's, by default) as a module of its own with `lanes` designs a block, compiled here,
    with its own build of kernel.py (the package's, or the one given) and of the package's laws.py."""
    def edit(stem, source):
        if not inline:
            source = builds.without_inline(stem, source)
        if stem != "lanes":
            return source
        marker = "\nLANES = "
        start = source.index(marker) + len(marker)
        return source[:start] + str(lanes) + source[source.index("\n", start):]

    module = builds.build(name, builds.package_sources(lanes=path, kernel=kernel), edit)["lanes"]
    assert module.LANES == lanes, (module.LANES, lanes)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes-a", type=int, default=16)
    parser.add_argument("--lanes-b", type=int, default=32)
    parser.add_argument("--width-b", type=int, default=0, help="doubles a vector for build B (0: LLVM's choice)")
    parser.add_argument("--source-a", type=Path, default=ROOT / "lms" / "model" / "lanes.py",
                        help="the lanes.py build A is made from (default: the package's)")
    parser.add_argument("--kernel-a", type=Path, default=None,
                        help="the kernel.py build A's lanes.py imports (default: the package's)")
    parser.add_argument("--no-inline-a", action="store_true", help="build A without numba's inline=\"always\"")
    parser.add_argument("--designs", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=10)
    # the reading: elastic unloading by default, as benchmarks/kernel_speed.py; the stack and the clipped
    # mounts have the most rare steps (every step on the stack beyond L, a clipped mount along a bound)
    parser.add_argument("--unloading", choices=lms.UNLOADING, default="elastic")
    parser.add_argument("--bottoming", choices=lms.BOTTOMING, default=lms.Options().bottoming)
    parser.add_argument("--two-way", choices=lms.TWO_WAY, default=lms.Options().two_way)
    record.add_argument(parser)
    args = parser.parse_args()
    options = lms.Options(unloading=args.unloading, bottoming=args.bottoming, two_way=args.two_way)
    design = lms.load_dataset().design("normal")
    designs = random_designs(design, args.designs)
    options = dataclasses.replace(options, dt_s=min(largest_step(d, options) for d in [design, *designs]))
    P, _, _ = importlib.import_module("lms.model.simulate")._tables(design, designs, options)
    free, rear, front = design.topology()
    inv_mass = 1.0 / np.array([[m.mass_kg for m in d.masses] for d in designs])[:, free]
    v0, e0, contact = (np.array([getattr(d, a) for d in designs], dtype=float)
                       for a in ("v0_mps", "initial_energy_j", "contact_loss_j"))
    laws = (layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
            1.0 / options.sign_velocity_mps, options.dt_s, options.n_steps, options.record_every)

    def run(module):
        n, nm, nf = P.shape[0], P.shape[1], inv_mass.shape[1]
        out = (np.empty((n, layout.N_SCALARS)), np.empty((n, nm, layout.N_MEMBER_SUMMARY)), np.empty((n, nf)),
               np.empty((n, nf)))
        start = time.perf_counter()
        module.run_lanes(P, inv_mass, rear, front, v0, e0, contact, 0, *laws, np.empty(0, np.int64),
                         np.empty((0, 0, 0)), *out)
        return time.perf_counter() - start, out

    a, b = build("lanes_a", args.lanes_a, args.source_a, args.kernel_a, not args.no_inline_a), build("lanes_b", args.lanes_b)
    run(a)
    if args.width_b:
        ll.set_option("", f"-force-vector-width={args.width_b}")  # LLVM then remarks on every scalar loop
    try:
        run(b)
    finally:
        ll.set_option("", "-force-vector-width=0")
    times = {"a": [], "b": []}
    outputs = {}
    for k in range(args.rounds):
        for key, module in ((("a", a), ("b", b)) if k % 2 == 0 else (("b", b), ("a", a))):  # alternate who goes first
            t, outputs[key] = run(module)
            times[key].append(t)
    out_a, out_b = outputs["a"], outputs["b"]
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(out_a, out_b)), "the builds' outputs differ"
    per = P.shape[0] * options.n_steps
    ta, tb = (statistics.median(times[k]) / per * 1e9 for k in ("a", "b"))
    width = f", {args.width_b} doubles a vector" if args.width_b else ""
    source = "" if args.source_a == ROOT / "lms" / "model" / "lanes.py" else f", from {args.source_a}"
    source += ", without inline" if args.no_inline_a else ""
    print(f"{args.designs} designs x {options.n_steps} steps ({options.unloading}, {options.bottoming}, "
          f"{options.two_way}), medians of {args.rounds} interleaved rounds, wall time "
          f"on {lms.model.kernel.numba_threads()} threads: A ({a.LANES} lanes{source}) {ta:.1f} ns a design-step, "
          f"B ({b.LANES} lanes{width}) {tb:.1f} ns; A / B = {ta / tb:.2f} (outputs equal bit for bit)")
    record.write(args.json, "lanes_ab", {
        "source_a": str(args.source_a.relative_to(ROOT) if args.source_a.is_relative_to(ROOT) else args.source_a),
        "kernel_a": str(args.kernel_a) if args.kernel_a else None, "no_inline_a": args.no_inline_a, "lanes_a": a.LANES, "lanes_b": b.LANES, "width_b": args.width_b, "designs": args.designs,
        "steps": options.n_steps, "rounds": args.rounds, "unloading": options.unloading,
        "bottoming": options.bottoming, "two_way": options.two_way, "threads": lms.model.kernel.numba_threads(),
        "a_ns_per_design_step": ta, "b_ns_per_design_step": tb, "a_over_b": ta / tb,
        "outputs_equal_bit_for_bit": True})


if __name__ == "__main__":
    main()
