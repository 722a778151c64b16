"""The compiled integrator: velocity Verlet over piecewise member laws.

Why velocity Verlet: the member laws carry history (largest deformation,
elastic-plastic force) that must be committed once per step, not per
Runge-Kutta stage; Verlet evaluates the forces once per step. It also keeps
the energy ledger honest: with the member work accumulated by the trapezoidal
rule on the same forces the steps use, kinetic energy plus work differs from
E0 only by dt^2/8 sum(m a^2), whatever kinks the laws have.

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
def member_force(d, d_old, rate, f_old, p, dmax, unloading, sign_velocity):
    """Force of one member [N] and its new largest deformation [m].

    d, d_old : deformation now and one step ago [m]; rate : its rate [m/s];
    f_old : force one step ago [N]; dmax : largest deformation so far [m].
    """
    new_dmax = d if d > dmax else dmax
    if p[TWO] > 0.0:
        # Elastic-plastic element bounded by the envelope in both directions.
        mid = 0.5 * (d + d_old)
        kt = p[K] if abs(mid) <= p[L] else p[KUB]
        trial = f_old + kt * (d - d_old)
        upper = envelope(d, p) if d > 0.0 else 0.0
        lower = -envelope(-d, p) if d < 0.0 else 0.0
        return min(max(trial, lower), upper), new_dmax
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
    """Work done on one member over one step [J].

    The trapezoidal rule, except where a one-way member engages or lets go
    within the step on a linear branch: there the force was zero over part of
    the step, and the exact work f^2 / (2 k_branch) is booked instead (the
    trapezoid would over- or under-count it by O(f dd)). A rigid member that
    drops off its envelope keeps the trapezoid: that half-step of force is
    what the velocity update applied, so the ledger books it too.
    """
    if p[TWO] == 0.0 and (f_old == 0.0) != (f_new == 0.0):
        if f_old == 0.0 and d_new > d_old:
            slope = _branch_slope(d_new, p, dmax_old if d_new < dmax_old else d_new, unloading)
            if slope > 0.0:
                return 0.5 * f_new * f_new / slope
        elif f_new == 0.0 and d_new < d_old:
            slope = _branch_slope(d_old, p, dmax_old, unloading)
            if slope > 0.0:
                return -0.5 * f_old * f_old / slope
    return 0.5 * (f_old + f_new) * (d_new - d_old)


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
        dmax_old = dmax[j]
        f_new, dmax[j] = member_force(d_new, d[j], rate, f[j], P[j], dmax_old, unloading, sign_velocity)
        work[j] += step_work(d[j], d_new, f[j], f_new, P[j], dmax_old, unloading)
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
        xr = 0.0
        xf = 0.0
        d[j] = xr - xf - P[j, C]
    barrier = 0.0
    peak = -np.inf
    peak_t = 0.0
    stop_t = np.nan
    closure_max = 0.0
    for j in range(n_members):
        max_d[j] = d[j]
        consumed_t[j] = np.nan
        work_min[j] = 0.0
    for i in range(n_free):
        v_min[i] = v0
    for step in range(n_steps + 1):
        t = step * dt
        if step > 0:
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
        ke = 0.0
        for i in range(n_free):
            ke += 0.5 * mass[i] * v[i] * v[i]
            if v[i] < v_min[i]:
                v_min[i] = v[i]
        total = ke + contact
        for j in range(n_members):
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
        if record_every > 0 and step % record_every == 0:
            row = step // record_every
            t_rec[row] = t
            for i in range(n_free):
                x_rec[row, i] = x[i]
                v_rec[row, i] = v[i]
                a_rec[row, i] = acc[i]
            for j in range(n_members):
                d_rec[row, j] = d[j]
                f_rec[row, j] = f[j]
                w_rec[row, j] = work[j]
                z_rec[row, j] = zone(d[j], P[j])
            b_rec[row] = barrier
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
