"""The independent cross-check of the compiled kernel: the model read again, apart from `lms`.

Nothing here comes from the package. A design's masses and members and an options object are read
as plain containers (their attributes: a member's ``crush_length_m``, ``p``, ``q``, ``s``,
``energy_index``, ``clearance_m``, ``two_way``, ``rear``, ``front``; a mass's ``id``, ``mass_kg``,
``at_barrier``; the design's ``v0_mps`` and ``gamma``; the options' ``unloading``, ``bottoming``,
``two_way``, ``stiff_factor``, ``stack_stiffness_npm``, ``sign_velocity_mps``, ``t_end_s``,
``dt_s``), and everything else is derived from them here: the members' tuning from the paper's
energy indices (`tuning`), the incidence of the members on the moving masses (`incidence`), and
the laws, vectorised with numpy over members and runs (`Laws`). So a wrong reading in `lms.model.tuning`
or in the kernel's member table shows up as a disagreement, not only a slip in re-typing it.

- `simulate_fixed_step` — classical fourth-order Runge-Kutta at a small fixed step, every run of a
  list advanced together. The history variables (largest deformation, a two-way member's force
  and sets) are frozen within a step and committed at its end; each member's work and its work
  beyond the crushable length are integrated as states, dW/dt = F dd/dt. It handles every option,
  rigid unloading's jumps included (to O(dt) at each jump), so it cross-checks the default.
- `simulate_reference` — scipy's adaptive `solve_ivp` (RK45, as the paper used ode45) on the laws
  in rate form (`rate_form`). It stalls where rigid unloading chatters (millions of evaluations in
  normal mode), so it serves the options where the force is continuous.

`rate_form` is also the speed baseline's right-hand side (benchmarks/baseline.py): the laws are
written once for the cross-check and the baseline.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

G = 9.80665  # standard gravity [m/s^2]
UNLOADING = ("elastic", "rigid", "paper-sign")


def tuning(design):
    """Every member's steady and peak force, stiffness and capacity, from the energy indices.

    The absorbable energy is E = 1/2 gamma m V0^2, m the sum of all masses (eq. 18); a member with
    index lambda absorbs lambda E when crushed to its full length L (eq. 16), and that is the area
    under its envelope (eq. 19). Per unit steady force the envelope runs through the corners
    (0, 0), (p L, s), (q L, 1), (L, 1): its area fixes F_s, then F_p = s F_s and k = F_p / (p L).

    Returns
    -------
    dict of ndarray, in member order
        ``steady_force_n`` [N], ``peak_force_n`` [N], ``stiffness_npm`` [N/m], ``capacity_j`` [J].
    """
    lam, length, p, q, s = np.array([[m.energy_index, m.crush_length_m, m.p, m.q, m.s] for m in design.members],
                                    dtype=float).T
    energy = 0.5 * design.gamma * sum(mass.mass_kg for mass in design.masses) * design.v0_mps**2
    capacity = lam * energy
    one = np.ones_like(p)
    corners_x = length[:, None] * np.stack([0 * p, p, q, one], axis=1)
    corners_f = np.stack([0 * s, s, one, one], axis=1)
    area_per_newton = (0.5 * (corners_f[:, 1:] + corners_f[:, :-1]) * np.diff(corners_x, axis=1)).sum(axis=1)
    steady = capacity / area_per_newton
    peak = s * steady
    return {"steady_force_n": steady, "peak_force_n": peak, "stiffness_npm": peak / (p * length), "capacity_j": capacity}


def incidence(design):
    """The moving masses and B, with deformation = B x - clearance and generalized forces -B^T F.

    Returns
    -------
    moving : list of int
        Indices into ``design.masses`` of the masses not held at the barrier.
    B : ndarray (members, moving masses)
        +1 at a member's rear mass, -1 at its front mass (none where that end is held).
    """
    moving = [i for i, mass in enumerate(design.masses) if not mass.at_barrier]
    column = {design.masses[i].id: c for c, i in enumerate(moving)}
    B = np.zeros((len(design.members), len(moving)))
    for j, member in enumerate(design.members):
        if member.rear in column:
            B[j, column[member.rear]] += 1.0
        if member.front in column:
            B[j, column[member.front]] -= 1.0
    return moving, B


def _law_row(design, options):
    """One run's law parameters and option flags, each an array over the members."""
    tuned = tuning(design)
    members = design.members
    n = len(members)
    length = np.array([m.crush_length_m for m in members])
    k, fs, fp = tuned["stiffness_npm"], tuned["steady_force_n"], tuned["peak_force_n"]
    dp = np.array([m.p for m in members]) * length
    ds = np.array([m.q for m in members]) * length
    bottoming = options.bottoming
    stack = np.full(n, bottoming == "stack")
    solid = np.full_like(k, options.stack_stiffness_npm)
    beyond_slope = {"elastic": k, "stiff": options.stiff_factor * k, "stack": solid}.get(bottoming, 0.0 * k)
    beyond_force = 0.0 * fs if bottoming == "idle" else fs
    unload_beyond = {"stiff": options.stiff_factor * k, "stack": solid}.get(bottoming, k)
    prandtl = options.two_way == "prandtl"
    if prandtl:
        # beyond L the elastic-plastic part holds F_B (on a solid stack it stays elastic, unbounded)
        # and a reversible spring adds what makes the total the envelope F_B + K_B (|d| - L)
        bound_force, bound_slope = np.where(stack, np.inf, beyond_force), 0.0 * k
        spring_slope, mount_slope_beyond = np.where(stack, np.maximum(0.0, beyond_slope - k), beyond_slope), k
    else:
        # clipped: the trial force moves with k (the bottoming unloading slope beyond L), bounded by
        # the envelope itself; no spring
        bound_force, bound_slope, spring_slope, mount_slope_beyond = beyond_force, beyond_slope, 0.0 * k, unload_beyond
    return {
        "c": np.array([m.clearance_m for m in members]), "length": length, "dp": dp, "ds": ds, "fp": fp, "fs": fs,
        "k": k, "k_safe": np.where(k > 0, k, 1.0), "two_way": np.array([m.two_way for m in members]),
        "z2_slope": np.where(ds > dp, (fs - fp) / np.where(ds > dp, ds - dp, 1.0), 0.0),
        "beyond_force": beyond_force, "beyond_slope": beyond_slope, "unload_beyond": unload_beyond, "stack": stack,
        "bound_force": bound_force, "bound_slope": bound_slope, "spring_slope": spring_slope,
        "mount_slope_beyond": mount_slope_beyond,
        "unloading": np.full(n, UNLOADING.index(options.unloading)), "prandtl": np.full(n, prandtl),
        "inv_sign_velocity": np.full(n, 1.0 / options.sign_velocity_mps),
    }


def _envelope(X, dp, ds, length, k, fp, z2_slope, fs, beyond_force, beyond_slope):
    """F(X) [N] and its slope [N/m] of the envelope with these parameters, both 0 where X <= 0."""
    elastic, falling, inside = X <= dp, X <= ds, X <= length
    force = np.where(falling, np.where(elastic, k * X, fp + z2_slope * (X - dp)),
                     np.where(inside, fs, beyond_force + beyond_slope * (X - length)))
    slope = np.where(falling, np.where(elastic, k, z2_slope), np.where(inside, 0.0, beyond_slope))
    loaded = X > 0.0
    return np.where(loaded, force, 0.0), np.where(loaded, slope, 0.0)


class Laws:
    """Member laws of several runs of one topology.

    Each parameter and option flag is an array (runs, members), or (members,) with ``single=True``
    (one run); deformations passed in have that shape.
    """

    def __init__(self, runs, *, single=False):
        rows = [_law_row(design, options) for design, options in runs]
        for name in rows[0]:
            stacked = np.array([row[name] for row in rows])
            setattr(self, name, stacked[0] if single else stacked)
        self.unloading_codes = sorted(set(self.unloading.ravel().tolist()))
        self.has_spring = bool(np.any(self.spring_slope))
        self.has_sets = bool(np.any(self.prandtl))
        # the parameters of the four envelopes `loads` reads, concatenated along the first axis
        # (numpy is several times faster on operands of one shape than when it broadcasts): the
        # envelope at d and at the largest d, then the two bounds of the two-way members
        shape = ("dp", "ds", "length", "k", "fp", "z2_slope", "fs")
        envelope = [getattr(self, name) for name in shape] + [self.beyond_force, self.beyond_slope]
        bound = [getattr(self, name) for name in shape] + [self.bound_force, self.bound_slope]
        self._four = [np.concatenate([e, e, b, b]) for e, b in zip(envelope, bound)]

    def loads(self, d, dmax, zc, zt):
        """What every law reads off the envelopes at d, in one pass over them.

        The envelope at d and at the largest deformation reached (a solid stack's capped at L), and
        the two-way members' bounds with their slopes: F_env(d - z_t) and -F_env(z_c - d), the sets
        z_c, z_t staying 0 under the clipped law, whose bounds are F_env(d) and -F_env(-d).
        """
        reach = np.where(self.stack, np.minimum(dmax, self.length), dmax)
        n = len(d)
        env, slope = _envelope(np.concatenate([d, reach, d - zt, zc - d]), *self._four)
        return SimpleNamespace(reach=reach, env=env[:n], env_reach=env[n:2 * n], upper=env[2 * n:3 * n],
                               lower=-env[3 * n:], upper_slope=slope[2 * n:3 * n], lower_slope=slope[3 * n:])

    # -- one-way members --------------------------------------------------------------------------
    def _elastic(self, d, rate, at):
        ku = np.where(at.reach <= self.length, self.k, self.unload_beyond)
        return np.where(d >= at.reach, at.env, np.maximum(0.0, at.env_reach - ku * (at.reach - d)))

    def _rigid(self, d, rate, at):
        return np.where(d >= at.reach, at.env, np.where(at.reach <= self.dp, np.maximum(self.k * d, 0.0), 0.0))

    def _paper_sign(self, d, rate, at):
        # sat(rate / sign velocity) F_env in Z2 and Z3; elastic below the peak; zone 4 without the sign
        sat = np.clip(rate * self.inv_sign_velocity, -1.0, 1.0)
        return np.where(d <= self.dp, np.maximum(self.k * d, 0.0),
                        np.where(d > self.length, np.maximum(at.env, 0.0), sat * at.env))

    def one_way(self, d, rate, at):
        """Force of every member read as one-way [N], `at` its `loads`."""
        force = None
        for code in self.unloading_codes:
            law = (self._elastic, self._rigid, self._paper_sign)[code](d, rate, at)
            force = law if force is None else np.where(self.unloading == code, law, force)
        stacked = self.stack & (d > self.length)
        return np.where(stacked, self.beyond_force + self.beyond_slope * (d - self.length), force)

    # -- two-way members ---------------------------------------------------------------------------
    def spring(self, d):
        """A Prandtl member's reversible spring beyond |d| = L [N] (none under the clipped law)."""
        if not self.has_spring:
            return 0.0
        return np.sign(d) * self.spring_slope * np.maximum(np.abs(d) - self.length, 0.0)

    def _elastic_line(self, d):
        # what the force state moves by between two deformations while it stays within its bounds
        a = np.abs(d)
        return np.sign(d) * (self.k * np.minimum(a, self.length) + self.mount_slope_beyond * np.maximum(a - self.length, 0))

    def two_way_step(self, d, d0, f0, zc, zt, at):
        """Force [N] and sets of the two-way members stepped from (d0, f0, zc, zt) to d."""
        trial = f0 - self.spring(d0) + self._elastic_line(d) - self._elastic_line(d0)
        part = np.clip(trial, at.lower, at.upper)
        z = d - part / self.k_safe
        zc_new = np.where(self.prandtl & (trial > at.upper), z, zc)
        zt_new = np.where(self.prandtl & (trial < at.lower), z, zt)
        return part + self.spring(d), zc_new, zt_new

    def two_way_rate(self, d, rate, f_state, at):
        """Force [N] of the two-way members and the rates of their force state and sets.

        The state is a Prandtl member's elastic-plastic part, or a clipped member's force; it
        follows a bound through the bound's rate while loading into it, and clipping keeps a
        Runge-Kutta stage on the bounds.
        """
        part = np.clip(f_state, at.lower, at.upper)
        elastic = np.where(np.abs(d) <= self.length, self.k, self.mount_slope_beyond) * rate
        up_rate, lo_rate = at.upper_slope * rate, at.lower_slope * rate
        on_upper = (part >= at.upper) & (elastic > up_rate)
        on_lower = (part <= at.lower) & (elastic < lo_rate)
        f_rate = np.where(on_upper, up_rate, np.where(on_lower, lo_rate, elastic))
        if not self.has_sets:
            return part, f_rate, 0.0 * rate, 0.0 * rate
        set_rate = np.where(self.prandtl, rate - f_rate / self.k_safe, 0.0)
        return part + self.spring(d), f_rate, np.where(on_upper, set_rate, 0.0), np.where(on_lower, set_rate, 0.0)

    def reach(self, d):
        """|d| for two-way members, d for one-way members [m]."""
        return np.where(self.two_way, np.abs(d), d)


def _initial_energy(design):
    return 0.5 * sum(mass.mass_kg for mass in design.masses) * design.v0_mps**2


def simulate_fixed_step(runs, *, dt_s=2e-6, sample_every=None):
    """Integrate several runs of one topology together by RK4 at a fixed step.

    Parameters
    ----------
    runs : sequence of (design, options)
        `lms.Design` and `lms.Options` objects (read as containers) sharing masses and members (ids
        and ends); options may differ, but all runs share the first run's ``t_end_s``.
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
    laws = Laws(runs)
    free, B = incidence(design)
    mass = np.array([[d.masses[i].mass_kg for i in free] for d, _ in runs])
    e0 = np.array([_initial_energy(d) for d, _ in runs])
    v0 = np.array([d.v0_mps for d, _ in runs])
    n_runs, n_members = laws.k.shape
    n_steps = int(round(t_end / dt_s))
    every = max(1, int(round(1e-4 / dt_s))) if sample_every is None else sample_every

    x = np.zeros((n_runs, len(free)))
    v = np.repeat(v0[:, None], len(free), axis=1)
    work = np.zeros((n_runs, n_members))
    beyond = np.zeros((n_runs, n_members))
    d_start = x @ B.T - laws.c
    f_start = np.zeros((n_runs, n_members))
    dmax = d_start.copy()
    zc = np.zeros((n_runs, n_members))
    zt = np.zeros((n_runs, n_members))
    max_reach = laws.reach(d_start)

    def force(d, rate):
        # every member's force at d, and the two-way sets, from the history at the start of the step
        at = laws.loads(d, dmax, zc, zt)
        two, zc_new, zt_new = laws.two_way_step(d, d_start, f_start, zc, zt, at)
        return np.where(laws.two_way, two, laws.one_way(d, rate, at)), zc_new, zt_new

    def derivatives(x, v):
        d = x @ B.T - laws.c
        rate = v @ B.T
        f, _, _ = force(d, rate)
        power = f * rate
        return -(f @ B) / mass, power, np.where(laws.reach(d) > laws.length, power, 0.0), f

    records = []
    peak = np.full(n_runs, -np.inf)
    peak_t = np.zeros(n_runs)
    stop = np.full(n_runs, np.nan)

    def record(step, acc, f):
        d = x @ B.T - laws.c
        records.append((step * dt_s, x.copy(), v.copy(), acc.copy(), d, f, work.copy(), beyond.copy()))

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
        f, zc, zt = force(d, v @ B.T)
        dmax = np.maximum(dmax, d)
        d_start, f_start = d, f
        max_reach = np.maximum(max_reach, laws.reach(d))
        acc = -(f @ B) / mass
        decel = -acc[:, 0] / G
        t = step * dt_s
        higher = decel > peak
        peak = np.where(higher, decel, peak)
        peak_t = np.where(higher, t, peak_t)
        crossed = np.isnan(stop) & (v[:, 0] <= 0.0) & (v_body_old > 0.0)
        stop = np.where(crossed, t - dt_s + dt_s * v_body_old / np.where(crossed, v_body_old - v[:, 0], 1.0), stop)
        if step % every == 0:
            record(step, acc, f)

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
        ids = [member.id for member in run_design.members]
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


def rate_form(design, options, *, work=True):
    """The model of one run as y' = f(t, y), for an adaptive integrator.

    The state is the moving masses' x and v, each member's largest deformation, a two-way member's
    force state and its two sets (Prandtl's z_c, z_t), and with `work` each member's work.

    Returns
    -------
    types.SimpleNamespace
        ``y0``; ``rhs(t, y)``; ``evaluate(y)`` -> (deformation, force, acceleration of the moving
        masses); ``moving`` (indices into ``design.masses``), ``mass`` [kg] and the slices
        ``x``, ``v``, ``work`` of the state.
    """
    laws = Laws([(design, options)], single=True)
    free, B = incidence(design)
    mass = np.array([design.masses[i].mass_kg for i in free])
    Bt_over_m = B.T / mass[:, None]
    nf, nm = mass.size, B.shape[0]
    two = laws.two_way

    def state_rates(y):
        x, v = y[:nf], y[nf:2 * nf]
        dmax, f_state, zc, zt = (y[2 * nf + i * nm:2 * nf + (i + 1) * nm] for i in range(4))
        d = B @ x - laws.c
        rate = B @ v
        at = laws.loads(d, dmax, zc, zt)
        force_two, f_rate, zc_rate, zt_rate = laws.two_way_rate(d, rate, f_state, at)
        force = np.where(two, force_two, laws.one_way(d, rate, at))
        rates = [v, -(Bt_over_m @ force), np.where((d >= dmax) & (rate > 0), rate, 0.0), np.where(two, f_rate, 0.0),
                 np.where(two, zc_rate, 0.0), np.where(two, zt_rate, 0.0)]
        if work:
            rates.append(force * rate)
        return d, force, rates

    def rhs(t, y):
        return np.concatenate(state_rates(y)[2])

    def evaluate(y):
        d, force, rates = state_rates(y)
        return d, force, rates[1]

    y0 = np.concatenate([np.zeros(nf), np.full(nf, design.v0_mps), -laws.c, np.zeros((4 if work else 3) * nm)])
    return SimpleNamespace(y0=y0, rhs=rhs, evaluate=evaluate, moving=free, mass=mass, x=slice(0, nf),
                           v=slice(nf, 2 * nf), work=slice(2 * nf + 4 * nm, 2 * nf + 5 * nm) if work else None)


def simulate_reference(design, options, *, sample_dt_s=None, rtol=1e-8, max_step_s=1e-4):
    """Integrate a design with `scipy.integrate.solve_ivp` (RK45), the laws in rate form.

    Parameters
    ----------
    design : lms.Design
        Read as a container.
    options : lms.Options
        Read as a container; ``dt_s`` is not used for stepping (the integrator adapts its step);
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
    model = rate_form(design, options)
    nf, nm = model.mass.size, len(design.members)
    sample = 10 * options.dt_s if sample_dt_s is None else sample_dt_s
    t_eval = np.arange(0.0, options.t_end_s + 0.5 * sample, sample)
    t_eval = t_eval[t_eval <= options.t_end_s]
    # x, v, largest deformation, force state, the two sets, work
    atol = np.concatenate([np.full(nf, 1e-9), np.full(nf, 1e-7), np.full(nm, 1e-9), np.full(nm, 1e-3),
                           np.full(2 * nm, 1e-9), np.full(nm, 1e-5)])
    solution = solve_ivp(model.rhs, (0.0, options.t_end_s), model.y0, method="RK45", t_eval=t_eval, rtol=rtol,
                         atol=atol, max_step=max_step_s)
    if not solution.success:
        raise RuntimeError(f"solve_ivp failed: {solution.message}")
    rows = [model.evaluate(y) for y in solution.y.T]
    d, force, acc = (np.array([row[i] for row in rows]) for i in range(3))
    x, v, work = solution.y[model.x].T, solution.y[model.v].T, solution.y[model.work].T
    columns = {"t_s": solution.t}
    for k, i in enumerate(model.moving):
        mass_id = design.masses[i].id
        columns[f"x_{mass_id}_m"] = x[:, k]
        columns[f"v_{mass_id}_mps"] = v[:, k]
        columns[f"a_{mass_id}_mps2"] = acc[:, k]
    for j, member in enumerate(design.members):
        columns[f"deformation_{member.id}_m"] = d[:, j]
        columns[f"force_{member.id}_N"] = force[:, j]
        columns[f"work_{member.id}_J"] = work[:, j]
    columns["kinetic_energy_J"] = 0.5 * (v**2 * model.mass).sum(axis=1)
    frame = pd.DataFrame(columns)
    frame.attrs["nfev"] = int(solution.nfev)
    return frame
