"""Automated search for energy indices: the paper's proposed future work.

The paper tunes λ by hand until "the velocity of the system approaches zero within typical
impact duration" and suggests automating it with a genetic algorithm or differential
evolution. `search_energy_indices` does that with scipy's differential evolution, evaluating
each generation as one `simulate_batch` call. It minimizes

    J = peak / limit + PENALTY * (max(0, share_min - share) / share_min
                                  + max(0, KE_end - ke_end_max) / ke_end_max
                                  + max(0, peak - limit) / limit
                                  + max(0, |sum(lambda) - 1| - tol) / tol
                                  + [the body never stops])

with peak the body's peak deceleration [g], share the front-structure share of E0 and KE_end
the kinetic energy left at the end over E0: the lowest peak among designs that stop, keep
within the 32 g limit, put at least 65 % of the energy in the front structure (limits from
the dataset's criteria), keep the indices summing to about one, as eq. 16 requires (tol =
0.02 by default; the paper's own sum 1.018), and bring the body to rest within the crash. The paper's own λ seed the population, so the result is never worse
than them.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd
from scipy.optimize import differential_evolution

from .options import Options
from .simulate import simulate, simulate_batch

PENALTY = 10.0


@dataclasses.dataclass(frozen=True)
class SearchResult:
    """Outcome of a λ search.

    Attributes
    ----------
    design : lms.Design
        The best design found.
    result : lms.CrashResult
        Its simulation.
    objective : float
        J of the best design.
    start_objective : float
        J of the design the search started from.
    satisfied : dict
        Each goal and whether the best design meets it.
    generations : pandas.DataFrame
        Per generation: ``generation``, ``best_objective``, ``evaluations``.
    evaluations : int
        Designs simulated.
    """

    design: object
    result: object
    objective: float
    start_objective: float
    satisfied: dict
    generations: pd.DataFrame
    evaluations: int


def objective(summary, lambda_sums, peak_limit_g, share_min, ke_end_max, lambda_sum_tolerance):
    """J of each row of a `simulate_batch` frame, with the λ sum of each design (module docstring)."""
    peak = summary["peak_body_decel_g"].to_numpy()
    share = summary["front_share"].to_numpy()
    ke = summary["kinetic_energy_fraction_end"].to_numpy()
    off_sum = np.maximum(0.0, np.abs(np.asarray(lambda_sums) - 1.0) - lambda_sum_tolerance) / lambda_sum_tolerance
    never_stops = np.isnan(summary["body_stop_ms"].to_numpy()).astype(float)
    violation = (np.maximum(0.0, share_min - share) / share_min + np.maximum(0.0, ke - ke_end_max) / ke_end_max
                 + np.maximum(0.0, peak - peak_limit_g) / peak_limit_g + off_sum + never_stops)
    return peak / peak_limit_g + PENALTY * violation


def search_energy_indices(design, options=None, *, members=None, bounds=(0.0, 1.0), ke_end_max=0.01,
                          lambda_sum_tolerance=0.02, popsize=10, maxiter=30, seed=0, progress=None):
    """Search the energy indices of some members by differential evolution.

    Parameters
    ----------
    design : lms.Design
        Start design; its criteria give the peak limit and the front-share minimum.
    options : lms.Options, optional
    members : sequence of str, optional
        Members whose λ is searched (default: every member).
    bounds : (float, float)
        Range of each searched λ, within [0, 1].
    ke_end_max : float
        Largest kinetic energy left at the end, as a share of E0, for a design that "stops".
    lambda_sum_tolerance : float
        How far the sum of all members' λ may stray from 1 without penalty.
    popsize, maxiter, seed : int
        Differential-evolution population multiplier, generations and random seed.
    progress : callable, optional
        Called as ``progress(generation, best_objective, evaluations)`` after each generation.

    Returns
    -------
    SearchResult
    """
    options = Options() if options is None else options
    members = list(design.member_ids if members is None else members)
    for member in members:
        design.member(member)  # KeyError naming the valid ids
    if not members:
        raise ValueError("members: expected at least one member to search")
    low, high = bounds
    if not (0.0 <= low < high <= 1.0):
        raise ValueError(f"bounds = {bounds!r}, expected 0 <= low < high <= 1")
    if not (0.0 < ke_end_max < 1.0):
        raise ValueError(f"ke_end_max = {ke_end_max!r}, expected a number in (0, 1)")
    if not (0.0 < lambda_sum_tolerance < 1.0):
        raise ValueError(f"lambda_sum_tolerance = {lambda_sum_tolerance!r}, expected a number in (0, 1)")
    criteria = dict(design.criteria)
    peak_limit = criteria.get("peak_body_decel_max_g")
    share_min = criteria.get("front_share_min")
    if peak_limit is None or share_min is None:
        raise ValueError("the design needs criteria peak_body_decel_max_g and front_share_min to search against")

    def designs_for(x):
        out = []
        for column in np.asarray(x).reshape(len(members), -1).T:  # DE passes (n_members, n_candidates)
            candidate = design
            for member, value in zip(members, column, strict=True):
                candidate = candidate.with_member(member, energy_index=float(value))
            out.append(candidate)
        return out

    counter = {"evaluations": 0}

    def cost(x):
        candidates = designs_for(x)
        counter["evaluations"] += len(candidates)
        sums = [sum(m.energy_index for m in c.members) for c in candidates]
        return objective(simulate_batch(candidates, options), sums, peak_limit, share_min, ke_end_max,
                         lambda_sum_tolerance)

    generations = []
    start = time.perf_counter()

    def callback(intermediate_result):
        generations.append({"generation": len(generations) + 1, "best_objective": float(intermediate_result.fun),
                            "evaluations": counter["evaluations"], "elapsed_s": time.perf_counter() - start})
        if progress is not None:
            progress(len(generations), float(intermediate_result.fun), counter["evaluations"])

    x0 = np.clip([design.member(m).energy_index for m in members], low, high)
    start_objective = float(cost(np.asarray(x0)[:, None])[0])
    found = differential_evolution(cost, [(low, high)] * len(members), popsize=popsize, maxiter=maxiter, rng=seed,
                                   x0=x0, vectorized=True, updating="deferred", polish=False, callback=callback)
    best = designs_for(found.x)[0]
    result = simulate(best, options)
    satisfied = {
        f"peak_body_decel_g <= {peak_limit:g}": result.peak_body_decel_g <= peak_limit,
        f"front_share >= {share_min:g}": result.front_share >= share_min,
        f"kinetic_energy_fraction_end <= {ke_end_max:g}": result.kinetic_energy_fraction_end <= ke_end_max,
        f"|sum(lambda) - 1| <= {lambda_sum_tolerance:g}":
            abs(sum(m.energy_index for m in best.members) - 1.0) <= lambda_sum_tolerance,
        "body stops within the crash": result.body_stop_s is not None,
    }
    return SearchResult(best, result, float(found.fun), start_objective, satisfied, pd.DataFrame(generations),
                        counter["evaluations"])
