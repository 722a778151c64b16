"""The fair baseline for speed claims: the same model on scipy's solve_ivp (RK45), a plainly
vectorised numpy right-hand side.

The right-hand side is the independent cross-check's rate form (`rate_form` of tests/oracle.py,
without the work states): arrays only — the member laws as `np.where` chains over all members at
once, every envelope a step reads evaluated in one pass, one incidence matrix — so the laws are
written once for the cross-check and for the baseline, apart from `lms`. It carries the state the
laws need: the largest deformation of each member (elastic and rigid unloading) and, for the
two-way members, the force of their elastic-plastic part and its two sets (Prandtl) in rate form.
The tolerances are those the cross-check has used since the start (rtol 1e-6 here, as the issue
asked, max_step 1e-4 s), scipy's default atol. It is what the speed ratios in
benchmarks/kernel_speed.py are measured against.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from oracle import G, rate_form  # noqa: E402


def simulate_baseline(design, options, *, rtol=1e-6, max_step_s=1e-4):
    """Integrate a design with RK45.

    Returns
    -------
    (peak body deceleration [g], number of RHS calls, time of the solve_ivp call alone [s])
    """
    model = rate_form(design, options, work=False)
    calls = [0]

    def rhs(t, y):
        calls[0] += 1
        return model.rhs(t, y)

    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, options.t_end_s), model.y0, method="RK45", rtol=rtol, max_step=max_step_s)
    seconds = time.perf_counter() - start
    if not solution.success:
        raise RuntimeError(f"solve_ivp failed: {solution.message}")
    # the peak is read afterwards, outside the timed integration; the body is the first moving mass
    peak = max(-model.evaluate(y)[2][0] / G for y in solution.y.T)
    return peak, calls[0], seconds
