"""Sweep speed: a million designs locally and on a Dask LocalCluster, measured on one machine.

Prints, for a design space (default: the paper's eight λ, ``data/spaces/paper-lambdas.toml``,
150 ms at the default step):
  1. the set-up of the member tables, vectorised (`lms.studies.sweep.evaluation.evaluate`'s) against one
     `lms.Design` per sample (`Space.design_at` and `lms.model.simulate`'s `_arrays`), on up to
     20,000 samples;
  2. the whole sweep (`lms.studies.sweep.evaluation.run_sweep`, Parquet parts included) in this process on all
     cores: time and designs per second;
  3. the same sweep on a Dask `LocalCluster` of one single-threaded worker per core (started and
     warmed before the clock starts; its start-up is printed apart): time, designs per second, and
     its overhead against the local run, with the target of at most 10 %;
  4. that both give the same Parquet rows, bit for bit.

The numba kernels are loaded (or compiled) before anything is timed, in this process and in every
worker. The machine is shared: run it when nothing else runs, and read the ratio, not the times.

Usage: python benchmarks/sweep_speed.py [--n 1000000] [--space FILE] [--t-end S] [--chunk N]
                                        [--workers W] [--no-dask] [--no-check] [--keep DIR] [--json FILE]
"""
import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import lms  # noqa: E402
from lms.model import kernel
from lms.model import tables  # noqa: E402
from lms.studies import sweep  # noqa: E402
from lms.model.simulate import _arrays  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import record  # noqa: E402


def _warm(space_path, t_end):
    """Load the numba kernels in a process (a worker's warm-up)."""
    from lms.studies import sweep as s

    space = s.load_space(space_path).with_options(t_end_s=t_end)
    s.evaluate(space, space.sample(16, "sobol", 0))
    return os.getpid()


def setup_cost(space, values):
    """Seconds to build the member tables of `values`: vectorised, and one Design per sample."""
    options = space.options_for(values)
    start = time.perf_counter()
    batch = sweep.batch_of(space, values)
    rows = np.flatnonzero(batch.valid)
    P, fs, fp = tables.member_tables(space.design, batch, rows, options)
    tables.law_limits(space.design, batch, rows, options, P, fs, fp)
    vectorised = time.perf_counter() - start
    start = time.perf_counter()
    for row in values:
        try:
            _arrays(space.design_at(row), options)
        except ValueError:
            pass
    per_design = time.perf_counter() - start
    return vectorised, per_design


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="designs (default 1,000,000)")
    parser.add_argument("--space", default=str(ROOT / "data" / "spaces" / "paper-lambdas.toml"))
    parser.add_argument("--t-end", type=float, default=0.15, help="crash duration [s]")
    parser.add_argument("--chunk", type=int, default=None, help="designs per chunk (default: lms.studies.sweep.evaluation.default_chunk)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="Dask workers (one thread each)")
    parser.add_argument("--no-dask", action="store_true", help="local run only")
    parser.add_argument("--no-check", action="store_true", help="skip the bit-for-bit comparison")
    parser.add_argument("--keep", metavar="DIR", help="keep the Parquet folders in DIR (default: a temporary folder)")
    record.add_argument(parser)
    args = parser.parse_args()

    space = sweep.load_space(args.space).with_options(t_end_s=args.t_end)
    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="sweep-speed-"))
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("local.parquet", "dask.parquet"):
        shutil.rmtree(folder / name, ignore_errors=True)
    print(f"space {args.space}: {len(space.parameters)} parameters, {args.n:,} designs, "
          f"{space.options.t_end_s * 1000:g} ms at dt {space.options.dt_s:g} s, {kernel.numba_threads()} numba "
          f"threads, {os.cpu_count()} cores", flush=True)

    start = time.perf_counter()
    _warm(args.space, args.t_end)
    print(f"kernels loaded in {time.perf_counter() - start:.1f} s", flush=True)

    values = space.sample(min(args.n, 20_000), "sobol", 0)
    vectorised, per_design = setup_cost(space, values)
    print(f"member tables of {len(values):,} samples: vectorised {vectorised * 1e3:.1f} ms, one Design per sample "
          f"{per_design * 1e3:.0f} ms ({per_design / vectorised:.0f}x)", flush=True)

    local = sweep.run_sweep(space, folder / "local.parquet", args.n, chunk=args.chunk, progress=True)
    print(f"local: {args.n:,} designs in {local.elapsed_s:.1f} s = {local.designs_per_s:,.0f} designs/s "
          f"({1e3 / local.designs_per_s:.3f} ms per design; {local.manifest['n_chunks']} chunks of "
          f"{local.manifest['chunk']})", flush=True)
    found = {"space": Path(args.space).name, "designs": args.n, "t_end_s": space.options.t_end_s,
             "setup_samples": len(values), "setup_vectorised_ms": vectorised * 1e3,
             "setup_one_design_each_ms": per_design * 1e3, "setup_ratio": per_design / vectorised,
             "local_s": local.elapsed_s, "local_designs_per_s": local.designs_per_s,
             "chunks": local.manifest["n_chunks"], "chunk": local.manifest["chunk"]}
    if args.no_dask:
        record.write(args.json, "sweep_speed", found)
        return 0

    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.run(_warm, args.space, args.t_end)
        print(f"LocalCluster of {args.workers} workers started and warmed in {time.perf_counter() - start:.1f} s "
              f"({sweep.evaluation.threads_per_task(client)} numba thread(s) per task)", flush=True)
        remote = sweep.run_sweep(space, folder / "dask.parquet", args.n, chunk=args.chunk, scheduler=client,
                                 progress=True)
    ratio = remote.elapsed_s / local.elapsed_s
    print(f"dask:  {args.n:,} designs in {remote.elapsed_s:.1f} s = {remote.designs_per_s:,.0f} designs/s", flush=True)
    print(f"dask / local = {ratio:.3f}: overhead {100 * (ratio - 1):+.1f} % (target <= 10 %: "
          f"{'met' if ratio <= 1.10 else 'NOT met'})", flush=True)
    found |= {"dask_workers": args.workers, "dask_s": remote.elapsed_s, "dask_designs_per_s": remote.designs_per_s,
              "dask_over_local": ratio, "dask_overhead_target": 1.10, "dask_target_met": ratio <= 1.10}
    if not args.no_check:
        same = True
        for k in range(local.manifest["n_chunks"]):
            name = f"part-{k:06d}.parquet"
            a = pd.read_parquet(folder / "local.parquet" / name)
            b = pd.read_parquet(folder / "dask.parquet" / name)
            same &= a.equals(b) and a.shape == b.shape
        print(f"local and dask rows identical bit for bit: {same}", flush=True)
        found["identical_bit_for_bit"] = bool(same)
        if not same:
            record.write(args.json, "sweep_speed", found)
            return 1
    record.write(args.json, "sweep_speed", found)
    if not args.keep:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
