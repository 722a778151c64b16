"""Independent integrations of the same model, to cross-check the compiled kernel.

They share nothing with `lms.model.kernel` but the tuned parameters: the member laws are written again
here, vectorized with numpy over members and runs, and integrated by other schemes.

- `simulate_fixed_step` — classical fourth-order Runge-Kutta at a small fixed step, every run of a
  list advanced together. The history variables (largest deformation, a two-way member's force
  and sets) are frozen within a step and committed at its end; each member's work and its work
  beyond the crushable length are integrated as states, dW/dt = F dd/dt. It handles every option,
  rigid unloading's jumps included (to O(dt) at each jump), so it cross-checks the default.
- `simulate_reference` — scipy's adaptive `solve_ivp` (RK45, as the paper used ode45), the laws in
  rate form. It stalls where rigid unloading chatters (millions of evaluations in normal mode), so
  it serves the options where the force is continuous.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from lms.model.options import Options
from lms.model.tuning import tune

G = 9.80665  # standard gravity [m/s^2]


class _Laws:
    """Member laws of several runs of one topology, as (runs, members) arrays."""

    def __init__(self, runs):
        rows = [self._row(design, options) for design, options in runs]
        for name in rows[0]:
            setattr(self, name, np.array([row[name] for row in rows]))
        self.sign_velocity = self.sign_velocity[:, None]
        self.unloading = self.unloading[:, None]
        self.is_prandtl = self.is_prandtl[:, None]

    @staticmethod
    def _row(design, options):
        tuning = tune(design)
        members = design.members
        length = np.array([m.crush_length_m for m in members])
        k, fs, fp = tuning.stiffness_npm, tuning.steady_force_n, tuning.peak_force_n
        dp = np.array([m.p for m in members]) * length
        ds = np.array([m.q for m in members]) * length
        bottoming = options.bottoming
        stack = np.full_like(k, options.stack_stiffness_npm)
        return {
            "c": np.array([m.clearance_m for m in members]), "length": length, "dp": dp, "ds": ds,
            "fp": fp, "fs": fs, "k": k, "two_way": np.array([m.two_way for m in members]),
            "z2_slope": np.where(ds > dp, (fs - fp) / np.where(ds > dp, ds - dp, 1.0), 0.0),
            "beyond_force": np.zeros_like(fs) if bottoming == "idle" else fs,
            "beyond_slope": {"elastic": k, "stiff": options.stiff_factor * k, "stack": stack}.get(bottoming, 0 * k),
            "unload_beyond": {"stiff": options.stiff_factor * k, "stack": stack}.get(bottoming, k),
            "stack": np.full(len(members), bottoming == "stack"),
            "unloading": ("elastic", "rigid", "paper-sign").index(options.unloading),
            "is_prandtl": options.two_way == "prandtl",
            "sign_velocity": options.sign_velocity_mps,
        }

    # -- the envelope ----------------------------------------------------------------------------
    def envelope(self, d):
        """F_env(d) [N] (0 where d <= 0)."""
        beyond = self.beyond_force + self.beyond_slope * (d - self.length)
        env = np.where(d <= self.ds, np.where(d <= self.dp, self.k * d, self.fp + self.z2_slope * (d - self.dp)),
                       np.where(d <= self.length, self.fs, beyond))
        return np.where(d > 0, env, 0.0)

    def envelope_slope(self, d):
        slope = np.where(d <= self.ds, np.where(d <= self.dp, self.k, self.z2_slope),
                         np.where(d <= self.length, 0.0, self.beyond_slope))
        return np.where(d > 0, slope, 0.0)

    # -- one-way members --------------------------------------------------------------------------
    def one_way(self, d, rate, dmax):
        """Force of every member read as one-way [N], given the largest deformation before the step."""
        dmax = np.where(self.stack, np.minimum(dmax, self.length), dmax)
        env = self.envelope(d)
        below = d < dmax
        ku = np.where(dmax <= self.length, self.k, self.unload_beyond)
        elastic = np.where(below, np.maximum(0.0, self.envelope(dmax) - ku * (dmax - d)), env)
        rigid = np.where(below, np.where(dmax <= self.dp, np.maximum(0.0, self.k * d), 0.0), env)
        sat = np.clip(rate / self.sign_velocity, -1.0, 1.0)
        beyond = np.maximum(0.0, self.beyond_force + self.beyond_slope * (d - self.length))  # zone 4: no sign
        sign = np.where(d <= 0, 0.0, np.where(d <= self.dp, self.k * d, np.where(d > self.length, beyond, sat * env)))
        force = np.where(self.unloading == 0, elastic, np.where(self.unloading == 1, rigid, sign))
        return np.where(self.stack & (d > self.length), self.beyond_force + self.beyond_slope * (d - self.length),
                        force)

    # -- two-way members ---------------------------------------------------------------------------
    def _spring_stiffness(self):
        return np.where(self.stack, np.maximum(0.0, self.beyond_slope - self.k), self.beyond_slope)

    def spring(self, d):
        """The Prandtl member's reversible bottoming spring beyond |d| = L [N]."""
        return np.sign(d) * self._spring_stiffness() * np.maximum(np.abs(d) - self.length, 0.0)

    def _bound(self, x):
        inside = np.where(x > 0, self.envelope(np.maximum(x, 0.0)), 0.0)
        past = np.where(self.stack, np.inf, self.beyond_force)
        return np.where(x > self.length, past, inside)

    def prandtl(self, d, d0, f0, zc, zt):
        """Force [N] and sets of Prandtl members stepped from (d0, f0, zc, zt) to d."""
        trial = f0 - self.spring(d0) + self.k * (d - d0)
        upper = self._bound(d - zt)
        lower = -self._bound(zc - d)
        fp = np.clip(trial, lower, upper)
        safe_k = np.where(self.k > 0, self.k, 1.0)
        z = d - fp / safe_k
        return fp + self.spring(d), np.where(trial > upper, z, zc), np.where(trial < lower, z, zt)

    def _line(self, d):
        a = np.abs(d)
        return np.sign(d) * (self.k * np.minimum(a, self.length) + self.unload_beyond * np.maximum(a - self.length, 0))

    def clipped(self, d, d0, f0):
        """Force [N] of clipped members stepped from (d0, f0) to d."""
        trial = f0 + self._line(d) - self._line(d0)
        upper = np.where(d > 0, self.envelope(np.maximum(d, 0.0)), 0.0)
        lower = np.where(d < 0, -self.envelope(np.maximum(-d, 0.0)), 0.0)
        return np.clip(trial, lower, upper)

    def two_way_force(self, d, d0, f0, zc, zt):
        force_p, zc_new, zt_new = self.prandtl(d, d0, f0, zc, zt)
        force = np.where(self.prandtl_mode(), force_p, self.clipped(d, d0, f0))
        return force, np.where(self.prandtl_mode(), zc_new, zc), np.where(self.prandtl_mode(), zt_new, zt)

    def prandtl_mode(self):
        return np.broadcast_to(self.is_prandtl, self.k.shape)

    def force(self, d, rate, dmax, d0, f0, zc, zt):
        """Every member's force [N] at d, from the state at the start of the step."""
        two, zc_new, zt_new = self.two_way_force(d, d0, f0, zc, zt)
        return np.where(self.two_way, two, self.one_way(d, rate, dmax)), zc_new, zt_new

    def reach(self, d):
        """|d| for two-way members, d for one-way members [m]."""
        return np.where(self.two_way, np.abs(d), d)


def _incidence(design):
    """B with deformation = B x - c and generalized forces -B^T F, over the moving masses."""
    free, rear, front = design.topology()
    B = np.zeros((len(design.members), free.size))
    for j in range(len(design.members)):
        if rear[j] >= 0:
            B[j, rear[j]] += 1.0
        if front[j] >= 0:
            B[j, front[j]] -= 1.0
    return free, B


def simulate_fixed_step(runs, *, dt_s=2e-6, sample_every=None):
    """Integrate several runs of one topology together by RK4 at a fixed step.

    Parameters
    ----------
    runs : sequence of (lms.Design, lms.Options)
        Designs sharing masses and members (ids and ends); options may differ, but all runs
        share the first run's ``t_end_s``.
    dt_s : float
        Integration step. [s]
    sample_every : int, optional
        Keep every n-th step in the histories (default: every 0.1 ms).

    Returns
    -------
    list of dict
        Per run: ``peak_body_decel_g``, ``peak_time_ms``, ``body_stop_ms`` (None if the body never
        stops), ``kinetic_energy_fraction_end``, ``energy_fraction`` and
        ``beyond_length_energy_fraction`` ({member: share of E0}), ``max_crush_ratio``
        ({member: largest |d| / L}) and ``history`` (a DataFrame: ``t_s``, ``x_<mass>_m``,
        ``v_<mass>_mps``, ``a_<mass>_mps2``, ``deformation_<member>_m``, ``force_<member>_N``,
        ``work_<member>_J``, ``work_beyond_length_<member>_J``, ``kinetic_energy_J``).
    """
    runs = list(runs)
    design = runs[0][0]
    t_end = runs[0][1].t_end_s
    laws = _Laws(runs)
    free, B = _incidence(design)
    mass = np.array([[d.masses[i].mass_kg for i in free] for d, _ in runs])
    e0 = np.array([d.initial_energy_j for d, _ in runs])
    v0 = np.array([d.v0_mps for d, _ in runs])
    n_runs, n_members = laws.k.shape
    n_steps = int(round(t_end / dt_s))
    every = max(1, int(round(1e-4 / dt_s))) if sample_every is None else sample_every

    x = np.zeros((n_runs, free.size))
    v = np.repeat(v0[:, None], free.size, axis=1)
    work = np.zeros((n_runs, n_members))
    beyond = np.zeros((n_runs, n_members))
    d_start = x @ B.T - laws.c
    f_start = np.zeros((n_runs, n_members))
    dmax = d_start.copy()
    zc = np.zeros((n_runs, n_members))
    zt = np.zeros((n_runs, n_members))
    max_reach = laws.reach(d_start)

    def derivatives(x, v):
        d = x @ B.T - laws.c
        rate = v @ B.T
        force, _, _ = laws.force(d, rate, dmax, d_start, f_start, zc, zt)
        acc = -(force @ B) / mass
        power = force * rate
        return acc, power, np.where(laws.reach(d) > laws.length, power, 0.0), force

    records = []
    peak = np.full(n_runs, -np.inf)
    peak_t = np.zeros(n_runs)
    stop = np.full(n_runs, np.nan)

    def record(step, acc, force):
        d = x @ B.T - laws.c
        records.append((step * dt_s, x.copy(), v.copy(), acc.copy(), d, force, work.copy(), beyond.copy()))

    acc0, _, _, force0 = derivatives(x, v)
    record(0, acc0, force0)
    for step in range(1, n_steps + 1):
        a1, p1, b1, _ = derivatives(x, v)
        a2, p2, b2, _ = derivatives(x + 0.5 * dt_s * v, v + 0.5 * dt_s * a1)
        a3, p3, b3, _ = derivatives(x + 0.5 * dt_s * (v + 0.5 * dt_s * a1), v + 0.5 * dt_s * a2)
        a4, p4, b4, _ = derivatives(x + dt_s * (v + 0.5 * dt_s * a2), v + dt_s * a3)
        x_end = x + dt_s * (v + dt_s / 6 * (a1 + a2 + a3))
        v_end = v + dt_s / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        work += dt_s / 6 * (p1 + 2 * p2 + 2 * p3 + p4)
        beyond += dt_s / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
        v_body_old = v[:, 0].copy()
        x, v = x_end, v_end
        # commit the history variables at the end of the step
        d = x @ B.T - laws.c
        rate = v @ B.T
        force, zc, zt = laws.force(d, rate, dmax, d_start, f_start, zc, zt)
        dmax = np.maximum(dmax, d)
        d_start, f_start = d, force
        max_reach = np.maximum(max_reach, laws.reach(d))
        acc = -(force @ B) / mass
        decel = -acc[:, 0] / G
        t = step * dt_s
        higher = decel > peak
        peak = np.where(higher, decel, peak)
        peak_t = np.where(higher, t, peak_t)
        crossed = np.isnan(stop) & (v[:, 0] <= 0.0) & (v_body_old > 0.0)
        stop = np.where(crossed, t - dt_s + dt_s * v_body_old / np.where(crossed, v_body_old - v[:, 0], 1.0), stop)
        if step % every == 0:
            record(step, acc, force)

    kinetic = 0.5 * (mass * v**2).sum(axis=1)
    out = []
    for r, (run_design, _) in enumerate(runs):
        columns = {"t_s": np.array([rec[0] for rec in records])}
        for k, i in enumerate(free):
            mass_id = run_design.masses[i].id
            for name, slot in (("x_{}_m", 1), ("v_{}_mps", 2), ("a_{}_mps2", 3)):
                columns[name.format(mass_id)] = np.array([rec[slot][r, k] for rec in records])
        for j, member in enumerate(run_design.members):
            for name, slot in (("deformation_{}_m", 4), ("force_{}_N", 5), ("work_{}_J", 6),
                               ("work_beyond_length_{}_J", 7)):
                columns[name.format(member.id)] = np.array([rec[slot][r, j] for rec in records])
        history = pd.DataFrame(columns)
        history["kinetic_energy_J"] = 0.5 * sum(
            run_design.masses[i].mass_kg * history[f"v_{run_design.masses[i].id}_mps"] ** 2 for i in free)
        ids = run_design.member_ids
        out.append({
            "peak_body_decel_g": float(peak[r]), "peak_time_ms": float(peak_t[r] * 1000.0),
            "body_stop_ms": None if np.isnan(stop[r]) else float(stop[r] * 1000.0),
            "kinetic_energy_fraction_end": float(kinetic[r] / e0[r]),
            "energy_fraction": dict(zip(ids, work[r] / e0[r])),
            "beyond_length_energy_fraction": dict(zip(ids, beyond[r] / e0[r])),
            "max_crush_ratio": dict(zip(ids, max_reach[r] / laws.length[r])),
            "history": history,
        })
    return out


def simulate_reference(design, options=None, *, sample_dt_s=None, rtol=1e-8, max_step_s=1e-4):
    """Integrate a design with `scipy.integrate.solve_ivp` (RK45), the laws in rate form.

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
    laws = _Laws([(design, options)])
    free, B = _incidence(design)
    mass = np.array([design.masses[i].mass_kg for i in free])
    nf, nm = mass.size, len(design.members)
    prandtl = bool(laws.is_prandtl[0, 0])
    two = laws.two_way[0]

    def unpack(y):
        # x, v, work, dmax, f (two-way: Prandtl's elastic-plastic part, or the clipped force), zc, zt
        parts = np.split(y, np.cumsum([nf, nf, nm, nm, nm, nm]))
        return parts

    def two_way_force(d, f_state, zc, zt):
        # the state follows the bounds through its rate; clipping keeps a Runge-Kutta stage on them
        if prandtl:
            return np.clip(f_state, -laws._bound((zc - d)[None])[0], laws._bound((d - zt)[None])[0]) + laws.spring(d[None])[0]
        upper = np.where(d > 0, laws.envelope(np.maximum(d, 0)[None])[0], 0.0)
        lower = np.where(d < 0, -laws.envelope(np.maximum(-d, 0)[None])[0], 0.0)
        return np.clip(f_state, lower, upper)

    def evaluate(y):
        x, v, _, dmax, f_state, zc, zt = unpack(y)
        d = B @ x - laws.c[0]
        rate = B @ v
        one = laws.one_way(d[None], rate[None], dmax[None])[0]
        force = np.where(two, two_way_force(d, f_state, zc, zt), one)
        acc = -(B.T @ force) / mass
        return d, rate, force, acc

    def rhs(t, y):
        _, v, _, dmax, f_state, zc, zt = unpack(y)
        d, rate, force, acc = evaluate(y)
        growing = (d >= dmax) & (rate > 0)
        if prandtl:
            k = laws.k[0]
            elastic = k * rate
            up_arg, lo_arg = d - zt, zc - d
            upper = laws._bound(up_arg[None])[0]
            lower = -laws._bound(lo_arg[None])[0]
            up_rate = np.where((up_arg > 0) & (up_arg <= laws.length[0]), laws.envelope_slope(up_arg[None])[0], 0.0) * rate
            lo_rate = np.where((lo_arg > 0) & (lo_arg <= laws.length[0]), laws.envelope_slope(lo_arg[None])[0], 0.0) * rate
            on_upper = (f_state >= upper) & (elastic > up_rate)
            on_lower = (f_state <= lower) & (elastic < lo_rate)
            f_rate = np.where(on_upper, up_rate, np.where(on_lower, lo_rate, elastic))
            safe_k = np.where(k > 0, k, 1.0)
            set_rate = rate - f_rate / safe_k
            zc_rate = np.where(on_upper, set_rate, 0.0)
            zt_rate = np.where(on_lower, set_rate, 0.0)
        else:
            kt = np.where(np.abs(d) <= laws.length[0], laws.k[0], laws.unload_beyond[0])
            elastic = kt * rate
            upper = np.where(d > 0, laws.envelope(np.maximum(d, 0)[None])[0], 0.0)
            lower = np.where(d < 0, -laws.envelope(np.maximum(-d, 0)[None])[0], 0.0)
            up_rate = np.where(d > 0, laws.envelope_slope(np.maximum(d, 0)[None])[0], 0.0) * rate
            lo_rate = np.where(d < 0, laws.envelope_slope(np.maximum(-d, 0)[None])[0], 0.0) * rate
            on_upper = (f_state >= upper) & (elastic > up_rate)
            on_lower = (f_state <= lower) & (elastic < lo_rate)
            f_rate = np.where(on_upper, up_rate, np.where(on_lower, lo_rate, elastic))
            zc_rate = zt_rate = np.zeros(nm)
        return np.concatenate([v, acc, force * rate, np.where(growing, rate, 0.0), np.where(two, f_rate, 0.0),
                               np.where(two, zc_rate, 0.0), np.where(two, zt_rate, 0.0)])

    c = laws.c[0]
    y0 = np.concatenate([np.zeros(nf), np.full(nf, design.v0_mps), np.zeros(nm), -c, np.zeros(3 * nm)])
    sample = 10 * options.dt_s if sample_dt_s is None else sample_dt_s
    t_eval = np.arange(0.0, options.t_end_s + 0.5 * sample, sample)
    t_eval = t_eval[t_eval <= options.t_end_s]
    atol = np.concatenate([np.full(nf, 1e-9), np.full(nf, 1e-7), np.full(nm, 1e-5), np.full(nm, 1e-9),
                           np.full(nm, 1e-3), np.full(2 * nm, 1e-9)])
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
