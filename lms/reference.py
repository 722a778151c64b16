"""An independent integration path on scipy's `solve_ivp` (the paper used ode45).

It shares nothing with the compiled kernel but the tuned parameters: the
member laws are written again here in rate form, with the history variables
(largest deformation, two-way member force) and each member's work carried
as extra states, and the adaptive Runge-Kutta integrator of scipy steps it.
The tests use it to cross-check the kernel; the benchmark uses it as the
baseline.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from .options import Options
from .tuning import tune

G = 9.80665  # standard gravity [m/s^2]


class _Laws:
    """Vectorized member laws of one design under one set of options."""

    def __init__(self, design, options):
        tuning = tune(design)
        members = design.members
        self.c = np.array([m.clearance_m for m in members])
        self.length = np.array([m.crush_length_m for m in members])
        self.dp = np.array([m.p for m in members]) * self.length
        self.ds = np.array([m.q for m in members]) * self.length
        self.fp, self.fs, self.k = tuning.peak_force_n, tuning.steady_force_n, tuning.stiffness_npm
        self.two_way = np.array([m.two_way for m in members])
        self.options = options
        kappa = options.stiff_factor
        self.beyond_force = np.zeros_like(self.fs) if options.bottoming == "idle" else self.fs
        self.beyond_slope = {"elastic": self.k, "stiff": kappa * self.k}.get(options.bottoming, 0.0 * self.k)
        self.unload_beyond = kappa * self.k if options.bottoming == "stiff" else self.k
        span = np.where(self.ds > self.dp, self.ds - self.dp, 1.0)
        self.z2_slope = np.where(self.ds > self.dp, (self.fs - self.fp) / span, 0.0)

    def envelope(self, d):
        """F_env(d) for every member [N] (0 where d <= 0)."""
        d = np.asarray(d, dtype=float)
        z1 = self.k * d
        z2 = self.fp + self.z2_slope * (d - self.dp)
        beyond = self.beyond_force + self.beyond_slope * (d - self.length)
        return np.select(
            [d <= 0, d <= self.dp, d <= self.ds, d <= self.length],
            [np.zeros_like(d), z1, z2, self.fs],
            default=beyond,
        )

    def envelope_slope(self, d):
        d = np.asarray(d, dtype=float)
        return np.select(
            [d <= 0, d <= self.dp, d <= self.ds, d <= self.length],
            [np.zeros_like(d), self.k, self.z2_slope, np.zeros_like(d)],
            default=self.beyond_slope,
        )

    def force(self, d, rate, dmax, f_two):
        """Member forces [N] from deformation, its rate, and the history states."""
        reach = np.maximum(d, dmax)
        env = self.envelope(d)
        unloading = self.options.unloading
        if unloading == "elastic":
            ku = np.where(reach <= self.length, self.k, self.unload_beyond)
            one_way = np.where(d >= reach, env, np.maximum(0.0, self.envelope(reach) - ku * (reach - d)))
        elif unloading == "rigid":
            yielded = reach > self.dp
            one_way = np.where(d >= reach, env, np.where(yielded, 0.0, np.maximum(0.0, self.k * d)))
        else:
            sat = np.clip(rate / self.options.sign_velocity_mps, -1.0, 1.0)
            one_way = np.where(d <= self.dp, np.maximum(0.0, self.k * d), sat * env)
        upper = np.where(d > 0, env, 0.0)
        lower = np.where(d < 0, -self.envelope(-d), 0.0)
        two_way = np.clip(f_two, lower, upper)
        return np.where(self.two_way, two_way, one_way)

    def two_way_rate(self, d, rate, f_two):
        """d/dt of the two-way members' force state [N/s]."""
        kt = np.where(np.abs(d) <= self.length, self.k, self.unload_beyond)
        elastic = kt * rate
        upper = np.where(d > 0, self.envelope(d), 0.0)
        lower = np.where(d < 0, -self.envelope(-d), 0.0)
        up_rate = np.where(d > 0, self.envelope_slope(d), 0.0) * rate
        lo_rate = np.where(d < 0, self.envelope_slope(-d), 0.0) * rate
        on_upper = (f_two >= upper) & (elastic > up_rate)
        on_lower = (f_two <= lower) & (elastic < lo_rate)
        return np.where(on_upper, up_rate, np.where(on_lower, lo_rate, elastic))


def simulate_reference(design, options=None, *, sample_dt_s=None, rtol=1e-8, max_step_s=1e-4):
    """Integrate a design with `scipy.integrate.solve_ivp` (RK45).

    Parameters
    ----------
    design : lms.Design
    options : lms.Options, optional
        ``dt_s`` is not used for stepping (the integrator adapts its step);
        the history is sampled every `sample_dt_s` (default ``10 * dt_s``).
    sample_dt_s : float, optional
        Sampling interval of the returned history. [s]
    rtol : float
        Relative tolerance of the integrator.
    max_step_s : float
        Largest step the integrator may take, so that no zone is skipped. [s]

    Returns
    -------
    pandas.DataFrame
        Columns ``t_s``, ``x_<mass>_m``, ``v_<mass>_mps``, ``a_<mass>_mps2``,
        ``deformation_<member>_m``, ``force_<member>_N``, ``work_<member>_J``,
        ``kinetic_energy_J`` for the moving masses and every member, and the
        solver's ``attrs["nfev"]``.
    """
    options = Options() if options is None else options
    laws = _Laws(design, options)
    free, rear, front = design.topology()
    mass = np.array([design.masses[i].mass_kg for i in free])
    nf, nm = mass.size, len(design.members)
    # incidence: deformation = B x - c, generalized forces = -B^T F
    B = np.zeros((nm, nf))
    for j in range(nm):
        if rear[j] >= 0:
            B[j, rear[j]] += 1.0
        if front[j] >= 0:
            B[j, front[j]] -= 1.0

    def unpack(y):
        return y[:nf], y[nf:2 * nf], y[2 * nf:2 * nf + nm], y[2 * nf + nm:2 * nf + 2 * nm], y[2 * nf + 2 * nm:]

    def evaluate(y):
        x, v, _, dmax, f_two = unpack(y)
        d = B @ x - laws.c
        rate = B @ v
        force = laws.force(d, rate, dmax, f_two)
        acc = -(B.T @ force) / mass
        return d, rate, force, acc

    def rhs(t, y):
        _, v, _, dmax, f_two = unpack(y)
        d, rate, force, acc = evaluate(y)
        growing = (d >= dmax) & (rate > 0)
        return np.concatenate([v, acc, force * rate, np.where(growing, rate, 0.0),
                               laws.two_way_rate(d, rate, f_two)])

    y0 = np.concatenate([np.zeros(nf), np.full(nf, design.v0_mps), np.zeros(nm), np.zeros(nm), np.zeros(nm)])
    sample = 10 * options.dt_s if sample_dt_s is None else sample_dt_s
    t_eval = np.arange(0.0, options.t_end_s + 0.5 * sample, sample)
    t_eval = t_eval[t_eval <= options.t_end_s]
    atol = np.concatenate([np.full(nf, 1e-9), np.full(nf, 1e-7), np.full(nm, 1e-5), np.full(nm, 1e-9), np.full(nm, 1e-3)])
    solution = solve_ivp(rhs, (0.0, options.t_end_s), y0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol,
                         max_step=max_step_s)
    if not solution.success:
        raise RuntimeError(f"solve_ivp failed: {solution.message}")
    columns = {"t_s": solution.t}
    rows = [evaluate(y) for y in solution.y.T]
    d = np.array([r[0] for r in rows])
    force = np.array([r[2] for r in rows])
    acc = np.array([r[3] for r in rows])
    x, v, work = solution.y[:nf].T, solution.y[nf:2 * nf].T, solution.y[2 * nf:2 * nf + nm].T
    for k, i in enumerate(free):
        mass_id = design.masses[i].id
        columns[f"x_{mass_id}_m"] = x[:, k]
        columns[f"v_{mass_id}_mps"] = v[:, k]
        columns[f"a_{mass_id}_mps2"] = acc[:, k]
    for j, member in enumerate(design.members):
        columns[f"deformation_{member.id}_m"] = d[:, j]
        columns[f"force_{member.id}_N"] = force[:, j]
        columns[f"work_{member.id}_J"] = work[:, j]
    columns["kinetic_energy_J"] = 0.5 * (v**2 * mass).sum(axis=1)
    frame = pd.DataFrame(columns)
    frame.attrs["nfev"] = int(solution.nfev)
    return frame
