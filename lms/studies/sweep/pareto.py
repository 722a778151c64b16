"""Pareto fronts of a sweep: the designs no other beats on every objective."""
from __future__ import annotations


import numpy as np

from lms.model.result import resolved


# Objectives a front can be taken over, and whether each is minimised or maximised.
OBJECTIVE_SENSES = {"peak_body_decel_g": "min", "front_share": "max", "max_crush_ratio": "min",
                    "body_stop_ms": "min", "beyond_length_energy_fraction": "min",
                    "kinetic_energy_fraction_end": "min"}


DEFAULT_OBJECTIVES = ("peak_body_decel_g", "front_share", "max_crush_ratio", "body_stop_ms")


def pareto_front(frame, objectives=DEFAULT_OBJECTIVES, *, limits=None, constrained=True):
    """The non-dominated designs of a sweep for some objectives, under the design constraints.

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows of `evaluate` / `read_sweep` (``lambda_sum`` and the per-member crush ratios).
    objectives : sequence of str
        Keys of `OBJECTIVE_SENSES`: front share is maximised, the others minimised; a body that
        never stops counts as the worst stop time; values closer than `lms.model.result.RESOLUTION` are equal.
    limits : lms.studies.search.Limits, optional
        The constraints of the λ search (every member's crush ratio <= ``max_crush_ratio``, work
        beyond the crush lengths <= ``beyond_length_max`` of E0), applied through
        `lms.studies.search.violations`; default ``Limits(32, 0.65)`` (its goals play no part here).
    constrained : bool
        False: the front of every design that ran, constraints or not.

    Returns
    -------
    pandas.DataFrame
        The front's rows (a copy), best first by the first objective.
    """
    unknown = [o for o in objectives if o not in OBJECTIVE_SENSES]
    if unknown or not objectives:
        raise ValueError(f"objectives {unknown or list(objectives)!r}: expected some of {', '.join(OBJECTIVE_SENSES)}")
    candidates = frame[~frame["failed"].to_numpy()]
    if constrained:
        candidates = candidates[meets_constraints(candidates, limits).to_numpy()]
    keep = _non_dominated(_minimised(candidates, objectives))
    return candidates.iloc[keep].sort_values(list(objectives), kind="stable").copy()


def meets_constraints(frame, limits=None):
    """Which rows meet the λ search's constraints (`lms.studies.search.violations`): a boolean Series.

    Every member's crush ratio <= ``limits.max_crush_ratio`` and the work beyond the crush
    lengths <= ``limits.beyond_length_max`` of E0; default ``lms.studies.search.Limits(32, 0.65)``. A
    failed row never does.
    """
    import pandas as pd

    from lms.studies.search import Limits, violations

    limits = Limits(32.0, 0.65) if limits is None else limits
    members = [c[len("max_crush_ratio_"):] for c in frame.columns if c.startswith("max_crush_ratio_")]
    if not len(frame):
        return pd.Series(np.zeros(0, dtype=bool), index=frame.index)
    _, constraints = violations(frame, frame["lambda_sum"].to_numpy(), limits, members)
    ok = (constraints.sum(axis=1) == 0) & ~frame["failed"].to_numpy()
    return pd.Series(ok, index=frame.index)


def dominating(frame, point, objectives=DEFAULT_OBJECTIVES):
    """The rows of `frame` that dominate `point` (a mapping or row with the objectives)."""
    values = _minimised(frame, objectives)
    target = _minimised(point, objectives)[0]
    better = np.all(values <= target, axis=1) & np.any(values < target, axis=1)
    return frame[better]


def _minimised(frame, objectives):
    """Objective matrix to minimise: maximised objectives negated, NaN (never stopped) as +inf,
    rounded to `lms.model.result.RESOLUTION`."""
    import pandas as pd

    if isinstance(frame, dict):
        frame = pd.DataFrame([frame])
    elif isinstance(frame, pd.Series):
        frame = frame.to_frame().T
    columns = []
    for o in objectives:
        v = frame[o].to_numpy(dtype=float)
        v = resolved(v)
        columns.append(np.where(np.isnan(v), np.inf, -v if OBJECTIVE_SENSES[o] == "max" else v))
    return np.column_stack(columns) if columns else np.empty((len(frame), 0))


def _non_dominated(values):
    """Indices of the rows no other row dominates (minimisation), in input order."""
    if len(values) == 0:
        return np.array([], dtype=np.int64)
    order = np.lexsort(values.T[::-1])
    front = []
    points = np.empty_like(values)
    for i in order:  # a row can only be dominated by rows before it in lexicographic order
        x = values[i]
        if front:
            f = points[:len(front)]
            if np.any(np.all(f <= x, axis=1) & np.any(f < x, axis=1)):
                continue
        points[len(front)] = x
        front.append(i)
    return np.sort(np.array(front, dtype=np.int64))
