"""The compiled integrator: velocity Verlet over piecewise member laws.

Why velocity Verlet: the member laws carry history (largest deformation,
elastic-plastic force) that must be committed once per step, not per
Runge-Kutta stage; Verlet evaluates the forces once per step. It also keeps
the energy ledger honest: with the member work accumulated by the trapezoidal
rule on the same forces the steps use, kinetic energy plus work differs from
E0 only by dt^2/8 sum(m a^2), whatever kinks the laws have. Where a step
crosses a kink at which the trapezoid would book work a member never did
(engaging, letting go, two-way members), the exact work of that piece is
booked instead, so that work never falls below zero.

Everything here works on plain arrays built by `lms.simulate`; the numba
functions are compiled on first use and cached on disk.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

G = 9.80665  # standard gravity [m/s^2]

# Columns of the member parameter table P[j, :]
C, DP, DS, L, FP, FS, K, FB, KB, KUB, TWO = range(11)
N_PARAMS = 11

# Option codes
ELASTIC, RIGID, PAPER_SIGN = 0, 1, 2
UNLOADING_CODES = {"elastic": ELASTIC, "rigid": RIGID, "paper-sign": PAPER_SIGN}

# Summary layout of the scalar outputs
PEAK_G, PEAK_T, STOP_T, KE_END, CLOSURE_MAX, N_SCALARS = 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def envelope(d, p):
    """Loading envelope F_env(d) of one member for d >= 0 [N]; 0 for d <= 0."""
    if d <= 0.0:
        return 0.0
    if d <= p[DP]:
        return p[K] * d
    if d <= p[DS]:
        return p[FP] + (p[FS] - p[FP]) * (d - p[DP]) / (p[DS] - p[DP])
    if d <= p[L]:
        return p[FS]
    return p[FB] + p[KB] * (d - p[L])


@njit(cache=True, inline="always")
def envelope_work(d, p):
    """Area under the envelope from 0 to d >= 0 [J] (its antiderivative)."""
    if d <= 0.0:
        return 0.0
    a = min(d, p[DP])
    area = 0.5 * p[K] * a * a
    if d > p[DP] and p[DS] > p[DP]:
        a = min(d, p[DS]) - p[DP]
        area += p[FP] * a + 0.5 * (p[FS] - p[FP]) / (p[DS] - p[DP]) * a * a
    if d > p[DS]:
        area += p[FS] * (min(d, p[L]) - p[DS])
    if d > p[L]:
        a = d - p[L]
        area += p[FB] * a + 0.5 * p[KB] * a * a
    return area


@njit(cache=True, inline="always")
def _elastic_force(d, p):
    """G(d): force along a two-way member's elastic line from d = 0 (slope k, KUB beyond L) [N]."""
    a = abs(d)
    g = p[K] * min(a, p[L]) + p[KUB] * max(a - p[L], 0.0)
    return g if d >= 0.0 else -g


@njit(cache=True, inline="always")
def _elastic_energy(d, p):
    """H(d) = integral of G from 0 to d [J]."""
    a = abs(d)
    inside = min(a, p[L])
    outside = max(a - p[L], 0.0)
    return 0.5 * p[K] * inside * inside + p[K] * p[L] * outside + 0.5 * p[KUB] * outside * outside


@njit(cache=True, inline="always")
def two_way_step(d, d_old, f_old, p):
    """Force [N] of a two-way member at d, and its exact work over the step [J].

    Elastic-plastic: the force moves along the elastic line (slope k, the bottoming stiffness
    beyond L) and is clipped to [-F_env(-d), F_env(d)]. The work is exact on every piece of
    that law: elastic moves by the line's energy, moves along a bound by the envelope's area,
    and a pass through zero force by the stored energy returned and taken.
    """
    step = d - d_old
    trial = f_old + _elastic_force(d, p) - _elastic_force(d_old, p)
    upper = envelope(d, p) if d > 0.0 else 0.0
    lower = -envelope(-d, p) if d < 0.0 else 0.0
    force = min(max(trial, lower), upper)
    if lower < trial < upper:
        work = f_old * step + _elastic_energy(d, p) - _elastic_energy(d_old, p) - _elastic_force(d_old, p) * step
    elif trial >= upper > 0.0 and d_old > 0.0 and f_old >= envelope(d_old, p) * (1.0 - 1e-12):
        work = envelope_work(d, p) - envelope_work(d_old, p)
    elif trial <= lower < 0.0 and d_old < 0.0 and f_old <= -envelope(-d_old, p) * (1.0 - 1e-12):
        work = envelope_work(-d, p) - envelope_work(-d_old, p)
    else:
        k_old = p[K] if abs(d_old) <= p[L] else p[KUB]
        k_new = p[K] if abs(d) <= p[L] else p[KUB]
        returning = f_old != 0.0 and step * f_old < 0.0 and force * f_old <= 0.0
        engaging = f_old == 0.0 and force != 0.0 and step * force > 0.0
        if returning or engaging:
            work = -0.5 * f_old * f_old / k_old + 0.5 * force * force / k_new
        else:
            work = 0.5 * (f_old + force) * step
    return force, work


@njit(cache=True, inline="always")
def zone(d, p):
    """Load zone of a deformation: 0 open, 1 elastic, 2 peak-to-steady, 3 steady, 4 beyond L."""
    if p[TWO] > 0.0:
        d = abs(d)
    if d <= 0.0:
        return 0
    if d <= p[DP]:
        return 1
    if d <= p[DS]:
        return 2
    if d <= p[L]:
        return 3
    return 4


@njit(cache=True, inline="always")
def member_force(d, rate, p, dmax, unloading, sign_velocity):
    """Force of one one-way member [N] and its new largest deformation [m].

    d : deformation [m]; rate : its rate [m/s]; dmax : largest deformation so far [m].
    """
    new_dmax = d if d > dmax else dmax
    if unloading == PAPER_SIGN:
        if d <= 0.0:
            return 0.0, new_dmax
        if d <= p[DP]:
            return p[K] * d, new_dmax
        sat = min(1.0, max(-1.0, rate / sign_velocity))
        return sat * envelope(d, p), new_dmax
    if d >= dmax:
        return envelope(d, p), new_dmax
    if unloading == ELASTIC:
        ku = p[K] if dmax <= p[L] else p[KUB]
        return max(0.0, envelope(dmax, p) - ku * (dmax - d)), new_dmax
    # rigid: reversible below delta_p until the first yield, then no force off the envelope
    if dmax <= p[DP]:
        return max(0.0, p[K] * d), new_dmax
    return 0.0, new_dmax


@njit(cache=True, inline="always")
def _branch_slope(d, p, dmax, unloading):
    """Slope of the linear branch through zero force a one-way member is on at d, or 0."""
    if d <= p[DP] and dmax <= p[DP]:
        return p[K]
    if unloading == ELASTIC and d < dmax:
        return p[K] if dmax <= p[L] else p[KUB]
    if unloading == PAPER_SIGN and d <= p[DP]:
        return p[K]
    return 0.0


@njit(cache=True, inline="always")
def step_work(d_old, d_new, f_old, f_new, p, dmax_old, unloading):
    """Work done on one one-way member over one step [J].

    The trapezoidal rule, except where a member engages or lets go
    within the step on a linear branch: there the force was zero over part of
    the step, and the exact work f^2 / (2 k_branch) is booked instead (the
    trapezoid would over- or under-count it by O(f dd)). A rigid member that
    drops off its envelope keeps the trapezoid: that half-step of force is
    what the velocity update applied, so the ledger books it too.
    """
    step = d_new - d_old
    if (f_old == 0.0) != (f_new == 0.0):
        if f_old == 0.0 and d_new > d_old:
            slope = _branch_slope(d_new, p, dmax_old if d_new < dmax_old else d_new, unloading)
            if slope > 0.0:
                return 0.5 * f_new * f_new / slope
        elif f_new == 0.0 and d_new < d_old:
            slope = _branch_slope(d_old, p, dmax_old, unloading)
            if slope > 0.0:
                return -0.5 * f_old * f_old / slope
    return 0.5 * (f_old + f_new) * step


@njit(cache=True, inline="always")
def _forces(x, x_old, dt, P, rear, front, dmax, f, d, work, unloading, sign_velocity, mass, acc):
    """Member forces at x, their work since x_old, and the mass accelerations.

    Updates dmax, f, d and work in place; returns the barrier force [N].
    """
    n_members = P.shape[0]
    acc[:] = 0.0
    barrier = 0.0
    for j in range(n_members):
        xr = x[rear[j]] if rear[j] >= 0 else 0.0
        xf = x[front[j]] if front[j] >= 0 else 0.0
        d_new = xr - xf - P[j, C]
        rate = (d_new - d[j]) / dt
        if P[j, TWO] > 0.0:
            f_new, w = two_way_step(d_new, d[j], f[j], P[j])
            if d_new > dmax[j]:
                dmax[j] = d_new
        else:
            dmax_old = dmax[j]
            f_new, dmax[j] = member_force(d_new, rate, P[j], dmax_old, unloading, sign_velocity)
            w = step_work(d[j], d_new, f[j], f_new, P[j], dmax_old, unloading)
        work[j] += w
        f[j] = f_new
        d[j] = d_new
        if rear[j] >= 0:
            acc[rear[j]] -= f_new / mass[rear[j]]
        else:
            barrier -= f_new
        if front[j] >= 0:
            acc[front[j]] += f_new / mass[front[j]]
        else:
            barrier += f_new
    return barrier


@njit(cache=True, inline="always")
def _summarize(t, x, v, acc, d, work, P, mass, body, e0, contact, max_d, consumed_t, work_min, v_min,
               closure_max, peak, peak_t):
    """Fold the state at time t into the running summary; returns (ke, closure_max, peak, peak_t)."""
    ke = 0.0
    for i in range(mass.shape[0]):
        ke += 0.5 * mass[i] * v[i] * v[i]
        if v[i] < v_min[i]:
            v_min[i] = v[i]
    total = ke + contact
    for j in range(P.shape[0]):
        total += work[j]
        if work[j] < work_min[j]:
            work_min[j] = work[j]
        if d[j] > max_d[j]:
            max_d[j] = d[j]
        reach = abs(d[j]) if P[j, TWO] > 0.0 else d[j]
        if np.isnan(consumed_t[j]) and reach >= P[j, L]:
            consumed_t[j] = t
    err = abs(e0 - total) / e0
    if err > closure_max:
        closure_max = err
    decel = -acc[body] / G
    if decel > peak:
        peak = decel
        peak_t = t
    return ke, closure_max, peak, peak_t


@njit(cache=True)
def _record(row, t, x, v, acc, d, f, work, barrier, P, t_rec, x_rec, v_rec, a_rec, d_rec, f_rec, w_rec, z_rec, b_rec):
    """Write one history row."""
    t_rec[row] = t
    for i in range(x.shape[0]):
        x_rec[row, i] = x[i]
        v_rec[row, i] = v[i]
        a_rec[row, i] = acc[i]
    for j in range(d.shape[0]):
        d_rec[row, j] = d[j]
        f_rec[row, j] = f[j]
        w_rec[row, j] = work[j]
        z_rec[row, j] = zone(d[j], P[j])
    b_rec[row] = barrier


@njit(cache=True, inline="always")
def run(P, mass, rear, front, v0, e0, contact, body, unloading, sign_velocity, dt, n_steps, record_every,
        t_rec, x_rec, v_rec, a_rec, d_rec, f_rec, w_rec, z_rec, b_rec,
        scalars, max_d, consumed_t, work_end, work_min, v_min, v_end):
    """Integrate one design from t = 0 to n_steps * dt.

    With record_every = r > 0, every r-th step (and the first) is written to
    the *_rec arrays (n_steps // r + 1 rows); with 0 they may be empty. The summary arrays are always filled:
    scalars[PEAK_G, PEAK_T, STOP_T, KE_END, CLOSURE_MAX], and per member
    max_d [m], consumed_t [s] (NaN if never), work_end, work_min [J], per
    mass v_min, v_end [m/s].
    """
    n_free = mass.shape[0]
    n_members = P.shape[0]
    x = np.zeros(n_free)
    x_old = np.zeros(n_free)
    v = np.full(n_free, v0)
    acc = np.zeros(n_free)
    dmax = np.zeros(n_members)
    f = np.zeros(n_members)
    d = np.empty(n_members)
    work = np.zeros(n_members)
    for j in range(n_members):
        d[j] = -P[j, C]  # every mass starts at x = 0
        max_d[j] = d[j]
        consumed_t[j] = np.nan
        work_min[j] = 0.0
    for i in range(n_free):
        v_min[i] = v0
    barrier = 0.0
    stop_t = np.nan
    ke, closure_max, peak, peak_t = _summarize(0.0, x, v, acc, d, work, P, mass, body, e0, contact,
                                               max_d, consumed_t, work_min, v_min, 0.0, -np.inf, 0.0)
    if record_every > 0:
        _record(0, 0.0, x, v, acc, d, f, work, barrier, P, t_rec, x_rec, v_rec, a_rec, d_rec, f_rec, w_rec, z_rec,
                b_rec)
    done = 0
    while done < n_steps:
        # Step in chunks between records, so that the hot loop holds no history stores.
        chunk = n_steps - done if record_every <= 0 else min(record_every, n_steps - done)
        for _ in range(chunk):
            done += 1
            t = done * dt
            v_prev_body = v[body]
            for i in range(n_free):
                v[i] += 0.5 * dt * acc[i]
                x_old[i] = x[i]
                x[i] += dt * v[i]
            barrier = _forces(x, x_old, dt, P, rear, front, dmax, f, d, work, unloading, sign_velocity, mass, acc)
            for i in range(n_free):
                v[i] += 0.5 * dt * acc[i]
            if np.isnan(stop_t) and v[body] <= 0.0 < v_prev_body:
                stop_t = t - dt + dt * v_prev_body / (v_prev_body - v[body])
            ke, closure_max, peak, peak_t = _summarize(t, x, v, acc, d, work, P, mass, body, e0, contact, max_d,
                                                       consumed_t, work_min, v_min, closure_max, peak, peak_t)
        if record_every > 0 and done % record_every == 0:
            _record(done // record_every, done * dt, x, v, acc, d, f, work, barrier, P, t_rec, x_rec, v_rec, a_rec,
                    d_rec, f_rec, w_rec, z_rec, b_rec)
    scalars[PEAK_G] = peak
    scalars[PEAK_T] = peak_t
    scalars[STOP_T] = stop_t
    scalars[KE_END] = ke
    scalars[CLOSURE_MAX] = closure_max
    for j in range(n_members):
        work_end[j] = work[j]
    for i in range(n_free):
        v_end[i] = v[i]


@njit(cache=True, parallel=True)
def run_batch(P, mass, rear, front, v0, e0, contact, body, unloading, sign_velocity, dt, n_steps,
              scalars, max_d, consumed_t, work_end, work_min, v_min, v_end):
    """`run` over many designs sharing one topology, in parallel, without history.

    P : (n_designs, n_members, N_PARAMS); mass : (n_designs, n_free);
    v0, e0, contact : (n_designs,); the outputs carry a leading design axis.
    """
    n_designs = P.shape[0]
    empty1 = np.empty(0)
    empty2 = np.empty((0, 0))
    empty_zone = np.empty((0, 0), dtype=np.int8)
    for i in prange(n_designs):
        run(P[i], mass[i], rear, front, v0[i], e0[i], contact[i], body, unloading, sign_velocity, dt, n_steps,
            0, empty1, empty2, empty2, empty2, empty2, empty2, empty2, empty_zone, empty1,
            scalars[i], max_d[i], consumed_t[i], work_end[i], work_min[i], v_min[i], v_end[i])


def numba_threads():
    """Number of threads the parallel batch kernel uses."""
    import numba

    return numba.get_num_threads()


@njit(cache=True, parallel=True)
def run_single(P, mass, rear, front, v0, e0, contact, body, unloading, sign_velocity, dt, n_steps, record_every,
               t_rec, x_rec, v_rec, a_rec, d_rec, f_rec, w_rec, z_rec, b_rec,
               scalars, max_d, consumed_t, work_end, work_min, v_min, v_end):
    """`run` for one design, compiled through numba's parallel pipeline.

    A one-iteration prange looks pointless, but the parallel pipeline compiles its body as a
    gufunc whose array arguments LLVM may treat as not aliasing each other, so the state stays
    in registers: about 3x faster than calling `run` directly (benchmarks/kernel_speed.py).
    """
    for _ in prange(1):
        run(P, mass, rear, front, v0, e0, contact, body, unloading, sign_velocity, dt, n_steps, record_every,
            t_rec, x_rec, v_rec, a_rec, d_rec, f_rec, w_rec, z_rec, b_rec,
            scalars, max_d, consumed_t, work_end, work_min, v_min, v_end)
