"""Global sensitivity of a design space with SALib: Sobol' indices and Morris screening.

`sobol_indices` draws a Saltelli sample (SALib's scrambled Sobol' design, no second-order
terms: N (d + 2) designs for d parameters), evaluates it through `lms.studies.sweep.evaluation.evaluate` and gives
each output's first-order index S1 (the share of its variance that one parameter explains
alone) and total index ST (with every interaction it takes part in), each with the half-width of
its bootstrap confidence interval; the same at N/2, N/4, ... shows the convergence (the Saltelli
sample of N/2 is the first half of the one of N, so no design is run twice).

`morris_screening` gives the Morris elementary effects: mu* (mean |effect| of moving one
parameter over its whole range, in the output's unit) with its confidence interval, and sigma
(their spread: nonlinearity or interactions).

Both sample the unit hypercube and map it onto each parameter's distribution
(`lms.studies.sweep.space.Space.from_unit`); the indices are those of the space's distributions. A body that
never stops within the crash counts as stopping at its end (``body_stop_ms`` = t_end).
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pandas as pd

from .sweep import evaluate_chunked

# Outputs whose sensitivity is measured, with their meaning and unit.
OUTPUTS = {
    "peak_body_decel_g": "peak body deceleration [g]",
    "front_share": "front-structure share of E0 [-]",
    "body_stop_ms": "body stop time (t_end if it never stops) [ms]",
    "max_crush_ratio": "largest crush ratio |d|max / L over the members [-]",
}


@dataclasses.dataclass(frozen=True)
class SobolResult:
    """Sobol' indices of some outputs of a design space.

    Attributes
    ----------
    indices : pandas.DataFrame
        At the full N: ``output``, ``parameter``, ``S1``, ``S1_conf``, ``ST``, ``ST_conf``
        (``*_conf``: half-width of the `conf_level` bootstrap interval).
    convergence : pandas.DataFrame
        The same columns and ``n`` (base samples), for N / 2^k, ..., N.
    n : int
        Base samples N.
    designs : int
        Designs simulated, N (d + 2).
    conf_level : float
    options : lms.Options
        What the designs ran under.
    """

    indices: pd.DataFrame
    convergence: pd.DataFrame
    n: int
    designs: int
    conf_level: float
    options: object

    def to_pandas(self):
        """The indices at the full N, one row per output and parameter (`indices`)."""
        return self.indices


def _problem(space):
    return {"num_vars": len(space.parameters), "names": list(space.names),
            "bounds": [[0.0, 1.0]] * len(space.parameters)}


def _outputs(space, unit, outputs):
    """Evaluate unit-hypercube points; the output matrix, failures refused."""
    values = space.from_unit(unit)
    options = space.options_for(values)
    frame = evaluate_chunked(space, values, options)
    failed = frame[frame["failed"]]
    if len(failed):
        raise ValueError(f"{len(failed)} of {len(frame)} designs of {space.path} did not run (first: "
                         f"{failed['failure'].iloc[0]}); expected every design to run: narrow the ranges or set "
                         "step = \"finest\" in [options]")
    unknown = [o for o in outputs if o not in frame.columns]
    if unknown:
        raise ValueError(f"outputs {unknown!r}: expected columns of lms.studies.sweep.evaluation.evaluate, e.g. {', '.join(OUTPUTS)}")
    frame["body_stop_ms"] = frame["body_stop_ms"].fillna(options.t_end_s * 1000.0)
    return frame, options


def sobol_indices(space, n=512, *, outputs=tuple(OUTPUTS), doublings=3, seed=0, conf_level=0.95,
                  num_resamples=100):
    """Sobol' first-order and total indices, with confidence intervals and their convergence.

    Parameters
    ----------
    space : lms.studies.sweep.space.Space
    n : int
        Base samples N, a power of 2 (the Sobol' sequence's balance); N (d + 2) designs run.
    outputs : sequence of str
        Summary columns (default `OUTPUTS`).
    doublings : int
        Convergence is shown at N / 2^doublings, ..., N / 2, N.
    seed : int
        Seed of the scrambling (and, plus one, of the bootstrap: SALib reads 0 as no seed).
    conf_level : float
        Level of the bootstrap confidence intervals.
    num_resamples : int
        Bootstrap resamples.

    Returns
    -------
    SobolResult
    """
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as saltelli

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2 or n & (n - 1):
        raise ValueError(f"n = {n!r}, expected a power of 2 >= 2 (base samples of the Sobol' sequence)")
    if not (isinstance(doublings, int) and 0 <= doublings and n >> doublings >= 2):
        raise ValueError(f"doublings = {doublings!r}, expected an integer >= 0 with n / 2^doublings >= 2")
    problem = _problem(space)
    d = problem["num_vars"]
    unit = saltelli.sample(problem, int(n), calc_second_order=False, scramble=True, seed=seed)
    frame, options = _outputs(space, unit, outputs)
    rows = []
    for k in range(doublings, -1, -1):
        m = n >> k
        for output in outputs:
            y = frame[output].to_numpy()[:m * (d + 2)]
            if np.ptp(y) == 0.0:  # a constant output has no variance to share
                s = {name: np.full(d, np.nan) for name in ("S1", "S1_conf", "ST", "ST_conf")}
            else:
                with warnings.catch_warnings():  # an output constant on a bootstrap subset: its CI says so
                    warnings.simplefilter("ignore", RuntimeWarning)
                    warnings.filterwarnings("ignore", message="Constant values encountered")
                    # SALib's Sobol' analysis reads a seed of 0 as "unseeded": its bootstrap gets seed + 1
                    s = analyze.analyze(problem, y, calc_second_order=False, num_resamples=num_resamples,
                                        conf_level=conf_level, seed=seed + 1)
            for j, name in enumerate(space.names):
                rows.append({"n": m, "output": output, "parameter": name, "S1": float(s["S1"][j]),
                             "S1_conf": float(s["S1_conf"][j]), "ST": float(s["ST"][j]),
                             "ST_conf": float(s["ST_conf"][j])})
    convergence = pd.DataFrame(rows)
    indices = convergence[convergence["n"] == n].drop(columns="n").reset_index(drop=True)
    return SobolResult(indices, convergence, int(n), len(unit), conf_level, options)


def morris_screening(space, trajectories=20, *, levels=4, outputs=tuple(OUTPUTS), seed=0, conf_level=0.95,
                     num_resamples=100):
    """Morris elementary effects of each parameter on some outputs.

    Parameters
    ----------
    space : lms.studies.sweep.space.Space
    trajectories : int
        Morris trajectories r; r (d + 1) designs run.
    levels : int
        Grid levels p of the unit range (even).
    outputs, seed, conf_level, num_resamples
        As in `sobol_indices`.

    Returns
    -------
    pandas.DataFrame
        ``output``, ``parameter``, ``mu``, ``mu_star`` (mean |effect| of moving the parameter
        over its whole range, in the output's unit), ``mu_star_conf`` (half-width of its
        interval), ``sigma``; sorted by output, then mu* (largest first).
    """
    from SALib.analyze import morris as analyze
    from SALib.sample import morris as sample

    if isinstance(trajectories, bool) or not isinstance(trajectories, int) or trajectories < 2:
        raise ValueError(f"trajectories = {trajectories!r}, expected an integer >= 2")
    problem = _problem(space)
    unit = sample.sample(problem, trajectories, num_levels=levels, seed=seed)
    frame, _ = _outputs(space, unit, outputs)
    rows = []
    for output in outputs:
        s = analyze.analyze(problem, unit, frame[output].to_numpy(), num_resamples=num_resamples,
                            conf_level=conf_level, num_levels=levels, seed=seed)
        for j, name in enumerate(space.names):
            rows.append({"output": output, "parameter": name, "mu": float(s["mu"][j]),
                         "mu_star": float(s["mu_star"][j]), "mu_star_conf": float(s["mu_star_conf"][j]),
                         "sigma": float(s["sigma"][j])})
    table = pd.DataFrame(rows)
    order = {o: i for i, o in enumerate(outputs)}
    return table.sort_values(["output", "mu_star"], ascending=[True, False], key=lambda c: c.map(order)
                             if c.name == "output" else c, kind="stable").reset_index(drop=True)
