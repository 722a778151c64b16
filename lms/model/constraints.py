"""The members' own limits, as violations a search or a fit ranks designs by.

A lumped member is only a model of its part while it stays inside itself: every member's largest
``|d| / L`` at most ``max_crush_ratio`` (1: nothing crushed past its crushable length) and the work
done beyond the crush lengths at most ``beyond_length_max`` of E0. `member_violations` measures
how far each row of a `lms.simulate_batch` frame breaks them; a search
(`lms.studies.search`) and a fit (`lms.crashtests.fit`) weigh them with `PENALTY` and `CAP`.
"""
from __future__ import annotations

import numpy as np

PENALTY = 10.0
CAP = 100.0  # a violation counts at most 100 times its limit
NOT_RUN = 1e12  # J of a design the batch could not run


def member_violations(summary, member_ids, max_crush_ratio=1.0, beyond_length_max=0.01):
    """How far each row of a `simulate_batch` frame breaks the members' own limits (the constraints).

    Parameters
    ----------
    summary : pandas.DataFrame
        `simulate_batch` rows (columns ``max_crush_ratio_<member>`` and
        ``beyond_length_energy_fraction``).
    member_ids : sequence of str
    max_crush_ratio : float
        Largest |d| / L allowed.
    beyond_length_max : float
        Largest share of E0 allowed beyond the crush lengths.

    Returns
    -------
    numpy.ndarray
        (n_rows, n_members + 1): each member's (|d|max / L - max_crush_ratio) / max_crush_ratio,
        then (beyond - beyond_length_max) / beyond_length_max; 0 where the limit is kept (not
        capped).
    """
    ratios = summary[[f"max_crush_ratio_{m}" for m in member_ids]].to_numpy()
    beyond = summary["beyond_length_energy_fraction"].to_numpy()
    return np.concatenate([
        np.maximum(0.0, ratios - max_crush_ratio) / max_crush_ratio,
        (np.maximum(0.0, beyond - beyond_length_max) / beyond_length_max)[:, None],
    ], axis=1)
