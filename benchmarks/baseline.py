"""The fair baseline for speed claims: the same model on scipy's solve_ivp (RK45), a plainly
vectorised numpy right-hand side.

Arrays only — one member table, one incidence matrix, the laws as `np.where` chains over all
members at once — and the tolerances `lms.reference.simulate_reference` has used since the start
(rtol 1e-6 here, as the issue asked, max_step 1e-4 s). It carries the state the laws need: the
largest deformation of each member (elastic and rigid unloading) and, for the two-way members,
the force of their elastic-plastic part and its two sets (Prandtl) in rate form. It is what the
speed ratios in benchmarks/kernel_speed.py are measured against; `lms.reference` stays the
independent cross-check and is not tuned for speed.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from lms.model import kernel
from lms.model.tables import member_table

G = 9.80665


def simulate_baseline(design, options, *, rtol=1e-6, max_step_s=1e-4):
    """Integrate a design with RK45.

    Returns
    -------
    (peak body deceleration [g], number of RHS calls, time of the solve_ivp call alone [s])
    """
    P = member_table(design, options)
    free, rear, front = design.topology()
    mass = np.array([design.masses[i].mass_kg for i in free])
    nf, nm = mass.size, P.shape[0]
    B = np.zeros((nm, nf))
    for j in range(nm):
        if rear[j] >= 0:
            B[j, rear[j]] += 1.0
        if front[j] >= 0:
            B[j, front[j]] -= 1.0
    Bt_over_m = B.T / mass[:, None]
    c, dp, ds, L, fp, fs, k, fb, kb, kub, z2, ks, yb = (
        P[:, col] for col in (kernel.C, kernel.DP, kernel.DS, kernel.L, kernel.FP, kernel.FS, kernel.K, kernel.FB,
                              kernel.KB, kernel.KUB, kernel.Z2S, kernel.KS, kernel.YB))
    two = P[:, kernel.TWO] > 0.0
    stack = P[:, kernel.STACK] > 0.0
    unloading = options.unloading
    inv_vs = 1.0 / options.sign_velocity_mps
    prandtl = options.two_way == "prandtl"
    k_safe = np.where(k > 0, k, 1.0)

    # Every envelope and slope a step needs, evaluated in one pass over the members stacked four
    # times: [d, largest d, and the two arguments of the two-way bounds].
    def tile(a):
        return np.tile(a, 4)

    dp4, ds4, L4, fp4, fs4, k4, fb4, kb4, z24 = (tile(a) for a in (dp, ds, L, fp, fs, k, fb, kb, z2))

    def envelope_and_slope(X):
        low, mid, inside, pos = X <= dp4, X <= ds4, X <= L4, X > 0.0
        env = np.where(mid, np.where(low, k4 * X, fp4 + z24 * (X - dp4)), np.where(inside, fs4, fb4 + kb4 * (X - L4)))
        slp = np.where(mid, np.where(low, k4, z24), np.where(inside, 0.0, kb4))
        return np.where(pos, env, 0.0), np.where(pos, slp, 0.0)

    calls = [0]

    def rhs(t, y):
        calls[0] += 1
        x, v = y[:nf], y[nf:2 * nf]
        dmax, fstate, zc, zt = (y[2 * nf + i * nm:2 * nf + (i + 1) * nm] for i in range(4))
        d = B @ x - c
        rate = B @ v
        reach = np.where(stack, np.minimum(dmax, L), dmax)
        a, b = (d - zt, zc - d) if prandtl else (d, -d)
        E, S = envelope_and_slope(np.concatenate([d, reach, a, b]))
        env, env_reach, env_a, env_b = E[:nm], E[nm:2 * nm], E[2 * nm:3 * nm], E[3 * nm:]
        slope_a, slope_b = S[2 * nm:3 * nm], S[3 * nm:]
        if unloading == "paper-sign":
            one = np.where(d <= dp, np.maximum(k * d, 0.0),
                           np.where(d > L, np.maximum(env, 0.0), np.clip(rate * inv_vs, -1.0, 1.0) * env))
        elif unloading == "elastic":
            ku = np.where(reach <= L, k, kub)
            one = np.where(d >= reach, env, np.maximum(0.0, env_reach - ku * (reach - d)))
        else:
            one = np.where(d >= reach, env, np.where(reach <= dp, np.maximum(k * d, 0.0), 0.0))
        one = np.where(stack & (d > L), fb + kb * (d - L), one)
        if prandtl:
            upper, lower = np.where(a > L, yb, env_a), -np.where(b > L, yb, env_b)
            fpart = np.clip(fstate, lower, upper)
            up_rate = np.where(a <= L, slope_a, 0.0) * rate
            lo_rate = np.where(b <= L, slope_b, 0.0) * rate
            force_two = fpart + np.sign(d) * ks * np.maximum(np.abs(d) - L, 0.0)
            elastic = k * rate
        else:
            upper, lower = env_a, -env_b
            fpart = np.clip(fstate, lower, upper)
            up_rate, lo_rate = slope_a * rate, slope_b * rate
            force_two = fpart
            elastic = np.where(np.abs(d) <= L, k, kub) * rate
        on_upper = (fpart >= upper) & (elastic > up_rate)
        on_lower = (fpart <= lower) & (elastic < lo_rate)
        f_rate = np.where(on_upper, up_rate, np.where(on_lower, lo_rate, elastic))
        set_rate = rate - f_rate / k_safe
        force = np.where(two, force_two, one)
        acc = -(Bt_over_m @ force)
        growing = np.where((d >= dmax) & (rate > 0), rate, 0.0)
        return np.concatenate([v, acc, growing, np.where(two, f_rate, 0.0),
                               np.where(two & on_upper & prandtl, set_rate, 0.0),
                               np.where(two & on_lower & prandtl, set_rate, 0.0)])

    y0 = np.concatenate([np.zeros(nf), np.full(nf, design.v0_mps), -c, np.zeros(3 * nm)])
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, options.t_end_s), y0, method="RK45", rtol=rtol, max_step=max_step_s)
    seconds = time.perf_counter() - start
    if not solution.success:
        raise RuntimeError(f"solve_ivp failed: {solution.message}")
    n_calls = calls[0]
    # the peak is read afterwards, outside the timed integration
    peak = max(-rhs(t, y)[nf] / G for t, y in zip(solution.t, solution.y.T))  # body: the first moving mass
    return peak, n_calls, seconds
