"""Two builds of the single-run kernel side by side in one process: this version against another.

`lms/model/kernel.py` and another version of it (`--source-a FILE`, an older one from `git show`) are loaded
as modules of their own with the package's `lms/model/laws.py` (numba's disk cache off, so both compile
here: `benchmarks/builds.py`; a version from before `lms.model.laws` is self-contained). `run_single` of each runs
the paper's normal design, summary only, in interleaved rounds (alternating who goes first); the
outputs must be equal bit for bit; it prints the medians in ns a step and A / B (above 1 when B, the
package's, is faster). The README's single-run comparisons come from this script.

`--no-inline-a` builds A from the package's own sources with numba's ``inline="always"`` taken out
(`lms.model.laws.inlined` made plain `jit`): what that inlining is worth, measured.

Usage: python benchmarks/kernel_ab.py (--source-a FILE | --no-inline-a) [--unloading elastic] [--rounds 30]
       [--json FILE]
"""
import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import lms
from lms.model import layout
from lms.model.simulate import member_table

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import builds  # noqa: E402
import record  # noqa: E402


def build(name, path, edit=None):
    """A kernel.py, with the package's laws.py it imports, as modules of their own, compiled in this process."""
    sources = builds.package_sources(kernel=path)
    del sources["lanes"]
    return builds.build(name, sources, edit)["kernel"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--source-a", type=Path, help="the kernel.py build A is made from")
    which.add_argument("--no-inline-a", action="store_true",
                       help="build A from the package's sources without numba's inline=\"always\"")
    parser.add_argument("--unloading", choices=lms.UNLOADING, default="elastic")
    parser.add_argument("--rounds", type=int, default=30)
    record.add_argument(parser)
    args = parser.parse_args()
    options = lms.Options(unloading=args.unloading)
    design = lms.load_dataset().design("normal")
    P = member_table(design, options)
    free, rear, front = design.topology()
    inv_mass = 1.0 / np.array([design.masses[i].mass_kg for i in free])
    nm, nf = P.shape[0], inv_mass.shape[0]
    laws = (layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
            1.0 / options.sign_velocity_mps, options.dt_s, options.n_steps, options.record_every)

    def run(module):
        none1, none_f, none_m = np.empty(0), np.empty((0, nf)), np.empty((0, nm))
        out = (np.empty(layout.N_SCALARS), np.empty((nm, layout.N_MEMBER_SUMMARY)), np.empty(nf), np.empty(nf))
        start = time.perf_counter()
        module.run_single(P, inv_mass, rear, front, design.v0_mps, design.initial_energy_j, design.contact_loss_j, 0,
                          *laws, none1, none_f, none_f, none_f, none_m, none_m, none_m, none_m,
                          np.empty((0, nm), np.int8), none1, *out)
        return time.perf_counter() - start, out

    if args.no_inline_a:
        args.source_a = ROOT / "lms" / "model" / "kernel.py"
    a = build("kernel_a", args.source_a, builds.without_inline if args.no_inline_a else None)
    b = build("kernel_b", ROOT / "lms" / "model" / "kernel.py")
    out_a, out_b = run(a)[1], run(b)[1]
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(out_a, out_b)), "the builds' outputs differ"
    times = {"a": [], "b": []}
    for k in range(args.rounds):
        for key, module in ((("a", a), ("b", b)) if k % 2 == 0 else (("b", b), ("a", a))):
            times[key].append(run(module)[0])
    ta, tb = (statistics.median(times[key]) / options.n_steps * 1e9 for key in ("a", "b"))
    print(f"{options.n_steps} steps ({options.unloading}), medians of {args.rounds} interleaved rounds: "
          f"A (from {args.source_a}{', without inline' if args.no_inline_a else ''}) {ta:.1f} ns a step, B (lms/model/kernel.py) {tb:.1f} ns; A / B = {ta / tb:.2f} "
          "(outputs equal bit for bit)")
    record.write(args.json, "kernel_ab", {
        "source_a": str(args.source_a), "no_inline_a": args.no_inline_a, "unloading": options.unloading, "steps": options.n_steps,
        "rounds": args.rounds, "a_ns_per_step": ta, "b_ns_per_step": tb, "a_over_b": ta / tb,
        "outputs_equal_bit_for_bit": True})


if __name__ == "__main__":
    main()
