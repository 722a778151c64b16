"""Spring tuning from energy-absorption indices (eqs. 16-22 of the paper).

The absorbable energy is E = 1/2 gamma m V0^2 with m the total mass. A
member with index lambda absorbs E_j = lambda E when crushed to its full
length L; with the shape ratios p, q, s of its envelope this fixes

    F_s = gamma lambda m V0^2 / (L [q (s - 1) - p + 2])     (eq. 21)
    F_p = s F_s,    k = F_p / (p L)                          (eq. 22)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Tuning:
    """Tuned spring parameters of every member of a design, in member order.

    Attributes
    ----------
    member_ids : tuple of str
    steady_force_n : ndarray
        F_s, the steady crush force. [N]
    peak_force_n : ndarray
        F_p = s F_s. [N]
    stiffness_npm : ndarray
        k = F_p / (p L). [N/m]
    capacity_j : ndarray
        Energy under the envelope up to full crush, lambda E. [J]
    """

    member_ids: tuple
    steady_force_n: np.ndarray
    peak_force_n: np.ndarray
    stiffness_npm: np.ndarray
    capacity_j: np.ndarray

    def to_pandas(self):
        """The tuning as a DataFrame indexed by member id."""
        import pandas as pd

        return pd.DataFrame(
            {
                "steady_force_N": self.steady_force_n,
                "peak_force_N": self.peak_force_n,
                "stiffness_N_per_m": self.stiffness_npm,
                "capacity_J": self.capacity_j,
            },
            index=pd.Index(self.member_ids, name="member_id"),
        )


def steady_force(energy_index, crush_length_m, p, q, s, total_mass_kg, v0_mps, gamma=1.0):
    """Steady crush force F_s of eq. 21.

    Parameters
    ----------
    energy_index : float or ndarray
        lambda, share of the absorbable energy at full crush.
    crush_length_m : float or ndarray
        Crushable length L. [m]
    p, q, s : float or ndarray
        Envelope shape ratios.
    total_mass_kg : float
        Sum of all masses. [kg]
    v0_mps : float
        Impact speed. [m/s]
    gamma : float
        Tolerance factor.

    Returns
    -------
    float or ndarray
        F_s. [N]
    """
    shape = np.asarray(q) * (np.asarray(s) - 1.0) - np.asarray(p) + 2.0
    return gamma * np.asarray(energy_index) * total_mass_kg * v0_mps**2 / (np.asarray(crush_length_m) * shape)


def peak_force_and_stiffness(steady_force_n, p, s, crush_length_m):
    """F_p = s F_s and k = F_p / (p L) of eq. 22 [N], [N/m] (floats or arrays alike)."""
    peak = s * steady_force_n
    return peak, peak / (p * crush_length_m)


def tune(design):
    """Tune every member of a `Design` (eqs. 21-22).

    Returns
    -------
    Tuning
    """
    # one array of the members' fields, its columns views (a single run's set-up is a few small arrays)
    lam, length, p, q, s = np.array([(m.energy_index, m.crush_length_m, m.p, m.q, m.s) for m in design.members],
                                    dtype=float).reshape(-1, 5).T
    total = design.total_mass_kg
    fs = steady_force(lam, length, p, q, s, total, design.v0_mps, design.gamma)
    fp, k = peak_force_and_stiffness(fs, p, s, length)
    capacity = lam * 0.5 * design.gamma * total * design.v0_mps**2
    return Tuning(design.member_ids, fs, fp, k, capacity)
