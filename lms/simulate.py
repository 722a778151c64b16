"""Simulate a design: one run with its full history, or a batch of summaries."""
from __future__ import annotations

import dataclasses
import operator

import numpy as np

from . import layout
from .options import Options
from .result import CrashResult, Run
from .tuning import tune


def member_table(design, options, tuning=None):
    """The kernel's member parameter table P (n_members, layout.N_PARAMS).

    Encodes the tuned envelope of every member and the bottoming option:
    beyond L the envelope is FB + KB (d - L), a member unloading from
    beyond L does so with slope KUB, and under ``stack`` the STACK flag makes
    the law beyond L elastic both ways.
    """
    tuning = tune(design) if tuning is None else tuning
    members = design.members
    k = tuning.stiffness_npm
    fs = tuning.steady_force_n
    P = np.zeros((len(members), layout.N_PARAMS))
    columns = [(m.clearance_m, m.p * m.crush_length_m, m.q * m.crush_length_m, m.crush_length_m) for m in members]
    P[:, [layout.C, layout.DP, layout.DS, layout.L]] = np.array(columns).reshape(-1, 4)
    P[:, layout.FP] = tuning.peak_force_n
    P[:, layout.FS] = fs
    P[:, layout.K] = k
    P[:, layout.TWO] = [1.0 if m.two_way else 0.0 for m in members]
    bottoming = options.bottoming
    stack = np.full_like(k, options.stack_stiffness_npm)
    P[:, layout.FB] = 0.0 if bottoming == "idle" else fs
    P[:, layout.KB] = {"elastic": k, "stiff": options.stiff_factor * k, "hold": 0.0 * k, "idle": 0.0 * k,
                       "stack": stack}[bottoming]
    P[:, layout.KUB] = {"stiff": options.stiff_factor * k, "stack": stack}.get(bottoming, k)
    P[:, layout.STACK] = 1.0 if bottoming == "stack" else 0.0
    return layout.derive(P)


# Steps per radian of the fastest solid-stack oscillation that `check_step` asks for. A stack rings
# at several hundred Hz and the phase at which it lets go decides the late energies, which converge
# slowly: at 180 steps per radian every member's energy agrees with the RK4 integration of
# tests/oracle.py at 2 us to 0.005 E0 (tests/test_reference.py), at 25 it does not; against a 0.15 us
# run the end kinetic energy in reversed mode is still 0.006 E0 off.
STACK_STEPS_PER_RADIAN = 180.0


def step_limits(design, options, tuning=None, table=None):
    """The largest steps the explicit laws of `options` allow on this design.

    Every law: velocity Verlet is stable for omega dt < 2, omega = sqrt(k / m) of the stiffest
    member (elastic or bottoming slope) on its lightest reduced mass; the limit asks omega dt <= 1.
    The regularized sign of ``paper-sign`` acts as a damper F_env / sign_velocity; explicit
    integration of a damper c on a mass m is stable only for dt < 2 m / c: the limit uses the
    smallest reduced mass any member sees, with a 2x margin. A ``stack`` bottoming rings at
    omega = sqrt(k_stack / m) on the lightest reduced mass; dt must resolve it:
    omega dt <= 1 / `STACK_STEPS_PER_RADIAN`.

    Returns
    -------
    dict
        ``{"the stiffest member": limit [s], "unloading='paper-sign'": limit [s],
        "bottoming='stack'": limit [s]}``, the last two for the laws `options` selects.
    """
    limits = {}
    tuning = tune(design) if tuning is None else tuning
    m, inverse = _reduced(design)
    # velocity Verlet is stable for omega dt < 2; ask for half of that on the stiffest member's lightest
    # reduced mass, its elastic or bottoming slope whichever is steeper (the stack has its own limit)
    P = member_table(design, options, tuning) if table is None else table
    slope = _verlet_slopes(P)
    omega = np.sqrt(np.max(slope * inverse)) if len(inverse) else 0.0
    limits["the stiffest member"] = float(1.0 / omega) if omega > 0.0 else float("inf")
    if options.bottoming == "stack":
        lightest = 1.0 / inverse[inverse > 0].max() if np.any(inverse > 0) else np.inf
        limits["bottoming='stack'"] = float(np.sqrt(lightest / options.stack_stiffness_npm) / STACK_STEPS_PER_RADIAN)
    if options.unloading == "paper-sign":
        limit = np.inf
        for j, member in enumerate(design.members):
            force = max(tuning.peak_force_n[j], tuning.steady_force_n[j])
            if member.two_way or inverse[j] == 0 or force <= 0:
                continue
            with np.errstate(over="ignore"):
                limit = min(limit, options.sign_velocity_mps / (inverse[j] * force))
        limits["unloading='paper-sign'"] = float(limit)
    return limits


def _verlet_slopes(P):
    """Each member's steepest slope [N/m] for Verlet's limit (a stack has its own limit); P: one table or a stack."""
    return np.where(P[..., layout.STACK] > 0.0, P[..., layout.K],
                    np.maximum.reduce([P[..., layout.K], P[..., layout.KB], P[..., layout.KUB]]))


def _reduced(design):
    """The moving masses [kg], and 1/m_rear + 1/m_front each member sees (0 for a barrier end) [1/kg]."""
    free, rear, front = design.topology()
    m = np.array([design.masses[i].mass_kg for i in free])
    return m, np.array([(1.0 / m[r] if r >= 0 else 0.0) + (1.0 / m[f] if f >= 0 else 0.0) for r, f in zip(rear, front)])


def stiffest_member(design, options):
    """The member that sets Verlet's step limit: (member id, its slope [N/m], masses it joins [kg])."""
    free, rear, front = design.topology()
    m, inverse = _reduced(design)
    slope = _verlet_slopes(member_table(design, options, tune(design)))
    j = int(np.argmax(slope * inverse))
    joined = {design.masses[free[i]].id: float(m[i]) for i in (rear[j], front[j]) if i >= 0}
    return design.members[j].id, float(slope[j]), joined


def largest_step(design, options):
    """The largest step [s] `options` allow on this design, at most ``options.dt_s``."""
    return min([options.dt_s, *step_limits(design, options).values()])


def at_its_step(design, options):
    """`options` at the largest step its explicit laws allow on `design`, its history as finely sampled."""
    dt = largest_step(design, options)
    if dt == options.dt_s:
        return options
    every = max(1, int(round(options.record_every * options.dt_s / dt)))
    return dataclasses.replace(options, dt_s=dt, record_every=every)


def too_coarse(options, law, limit):
    """Why ``options.dt_s`` is too coarse for one of the `step_limits` laws, as one sentence."""
    remedies = {"the stiffest member": "velocity Verlet's stability, omega dt <= 1: these masses are too light "
                                       "for these members",
                "unloading='paper-sign'": f"or a larger sign_velocity_mps than {options.sign_velocity_mps:g} m/s",
                "bottoming='stack'": f"or a softer stack than stack_stiffness_npm = {options.stack_stiffness_npm:g} N/m"}
    return f"dt_s = {options.dt_s:g} s is too coarse for {law}: expected dt_s <= {limit:.3g} s ({remedies[law]})"


def check_step(design, options, tuning=None, table=None):
    """Raise ValueError if ``options.dt_s`` is too coarse for an explicit law (see `step_limits`)."""
    for law, limit in step_limits(design, options, tuning, table).items():
        if options.dt_s > limit:
            raise ValueError(too_coarse(options, law, limit))


def _arrays(design, options):
    tuning = tune(design)
    P = member_table(design, options, tuning)
    check_step(design, options, tuning, P)
    free, rear, front = design.topology()
    mass = np.array([design.masses[i].mass_kg for i in free], dtype=float)
    return tuning, P, mass, rear, front


def simulate(design, options=None):
    """Simulate one crash of a design.

    Parameters
    ----------
    design : lms.Design
    options : lms.Options, optional
        Interpretation and integration options; the defaults if omitted.

    Returns
    -------
    CrashResult
        Its summary is ready; its `history`, `members` and `masses` frames are built when first
        read.
    """
    options = Options() if options is None else options
    tuning, P, mass, rear, front = _arrays(design, options)
    n = options.n_steps
    rows = n // options.record_every + 1
    nf, nm = mass.size, P.shape[0]
    t = np.empty(rows)
    x, v, a = (np.empty((rows, nf)) for _ in range(3))
    d, f, w, wb = (np.empty((rows, nm)) for _ in range(4))
    z = np.empty((rows, nm), dtype=np.int8)
    barrier = np.empty(rows)
    scalars = np.empty(layout.N_SCALARS)
    M = np.empty((nm, layout.N_MEMBER_SUMMARY))
    v_min, v_end = np.empty(nf), np.empty(nf)
    e0, contact = design.initial_energy_j, design.contact_loss_j
    from . import kernel  # numba: imported (and compiled) when a crash is first integrated

    kernel.announce_compile(kernel.run_single)
    kernel.run_single(P, 1.0 / mass, rear, front, design.v0_mps, e0, contact, 0,
                      layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
                      1.0 / options.sign_velocity_mps, options.dt_s, n, options.record_every,
                      t, x, v, a, d, f, w, wb, z, barrier, scalars, M, v_min, v_end)
    if not np.isnan(scalars[layout.DIVERGED_T]):
        raise RuntimeError(diverged(scalars, options))
    stop = scalars[layout.STOP_T]
    return CrashResult(
        design=design, options=options, tuning=tuning,
        peak_body_decel_g=float(scalars[layout.PEAK_G]), peak_time_s=float(scalars[layout.PEAK_T]),
        body_stop_s=None if np.isnan(stop) else float(stop),
        energy_closure_error=float(scalars[layout.CLOSURE_MAX]),
        kinetic_energy_fraction_end=float(scalars[layout.KE_END] / e0), e0_j=e0, contact_loss_j=contact,
        run=Run(t, x, v, a, d, f, w, wb, z, barrier, M, v_min, v_end),
    )


def diverged(scalars, options):
    """Why a run was stopped (see `lms.layout.DIVERGED_T`), as one sentence."""
    closure = scalars[layout.CLOSURE_MAX]
    what = ("became non-finite, or a mass carried more than E0" if not np.isfinite(closure)
            else f"is off by {closure:.3g} of E0")
    return (f"the integration failed at t = {scalars[layout.DIVERGED_T] * 1000:.4g} ms: its energy ledger {what} "
            f"(more than {layout.DIVERGED_CLOSURE:g}); the step dt_s = {options.dt_s:g} s is too coarse for these "
            "parameters, or they are not physical")


def simulate_batch(designs, options=None):
    """Simulate many designs of one topology in parallel, keeping summaries only.

    Each row equals the `simulate` of its design with the same options, bit for bit.

    Parameters
    ----------
    designs : sequence of lms.Design
        All with the same masses and members (ids, ends, two-way flags);
        parameters may differ.
    options : lms.Options, optional

    Returns
    -------
    pandas.DataFrame
        One row per design: ``failed`` and ``failure`` (why a design was not run — a step too
        coarse for its explicit laws — or was stopped — its integration diverged; its numbers are
        then NaN), ``peak_body_decel_g``, ``peak_time_ms``,
        ``body_stop_ms``, ``kinetic_energy_fraction_end``,
        ``energy_closure_error``, ``front_share``,
        ``beyond_length_energy_fraction``, ``max_crush_ratio`` (the largest
        over the members), and per member ``energy_fraction_<id>``,
        ``beyond_length_energy_fraction_<id>``, ``max_deformation_<id>_m``,
        ``max_crush_ratio_<id>``, ``consumed_<id>_ms``, ``min_work_<id>_J``;
        per mass ``rebound_<id>_mps``.
    """
    return _batch(designs, options, ())[0]


def simulate_batch_accelerations(designs, masses, options=None):
    """`simulate_batch` that also keeps the acceleration history of some masses: a history-keeping batch.

    Each design's recorded accelerations equal the ``a_<mass>_mps2`` columns of its `simulate`
    history with the same options, bit for bit (the batch runs the single run's recording).

    Parameters
    ----------
    designs : sequence of lms.Design
        One topology (see `simulate_batch`).
    masses : sequence of str
        Ids of moving masses whose acceleration to keep.
    options : lms.Options, optional

    Returns
    -------
    summary : pandas.DataFrame
        The `simulate_batch` frame.
    t_s : numpy.ndarray
        The recorded times, every ``record_every``-th step from 0. [s]
    accelerations : dict
        ``{mass id: (n_designs, n_times) array}``, x positive toward the barrier (a deceleration
        is negative); NaN rows for a design that failed or diverged. [m/s^2]
    """
    return _batch(designs, options, tuple(masses))


def simulate_batch_fields(design, members, gamma, masses, options=None):
    """`simulate_batch_accelerations` of designs that differ from one only in member fields and γ, as arrays.

    For a search that draws thousands of candidates a generation: no `lms.Design` is built for
    each; every row is checked against the rules of `lms.Member` and `lms.Design` at once (a row
    that breaks one is not run and says why). Each row's results equal those of the design it
    stands for, bit for bit (the same tables, the same batch).

    Parameters
    ----------
    design : lms.Design
        The topology, masses, V0 and every member field not given.
    members : dict
        ``{field: (n, n_members) array}`` for fields of ``crush_length_m``, ``p``, ``q``, ``s``,
        ``energy_index``, ``clearance_m`` (units as on `lms.Member`).
    gamma : array_like
        (n,) tolerance factors.
    masses : sequence of str
        Ids of moving masses whose acceleration to keep.
    options : lms.Options, optional

    Returns
    -------
    summary, t_s, accelerations
        As `simulate_batch_accelerations`.
    """
    from .sweep import MEMBER_FIELDS, _Batch, _design_problems

    gamma = np.asarray(gamma, dtype=float)
    n = gamma.size
    fields = {f: np.tile(np.array([getattr(m, f) for m in design.members], dtype=float), (n, 1)) for f in MEMBER_FIELDS}
    for field, values in members.items():
        if field not in fields:
            raise KeyError(f"unknown member field {field!r}; known: {', '.join(MEMBER_FIELDS)}")
        values = np.asarray(values, dtype=float)
        if values.shape != (n, len(design.members)):
            raise ValueError(f"members[{field!r}] has shape {values.shape}, expected {(n, len(design.members))}")
        fields[field] = np.ascontiguousarray(values)
    mass = np.tile(np.array([m.mass_kg for m in design.masses], dtype=float), (n, 1))
    v0 = np.full(n, float(design.v0_mps))
    reasons = _design_problems(design, fields, mass, v0, gamma)
    batch = _Batch(fields, mass, v0, gamma, reasons, np.array([not r for r in reasons], dtype=bool))
    return _run_batch(design, batch, n, np.full(n, design.initial_energy_j), np.full(n, design.contact_loss_j),
                      options, tuple(masses), ["; ".join(r) if r else "" for r in reasons])


def _batch(designs, options, keep):
    designs = list(designs)
    if not designs:
        raise ValueError("simulate_batch needs at least one design")
    first = designs[0]
    signature = _signature(first)
    for i, design in enumerate(designs):
        if _signature(design) != signature:
            raise ValueError(f"design {i} has another topology than design 0: a batch shares masses and members")
    from .sweep import _Batch

    e0, contact = (np.array([getattr(d, a) for d in designs], dtype=float)
                   for a in ("initial_energy_j", "contact_loss_j"))
    return _run_batch(first, _Batch.of_designs(designs), len(designs), e0, contact, options, keep,
                      [""] * len(designs))


def _run_batch(first, batch, n, e0, contact, options, keep, failure):
    """The batch of `n` designs of `first`'s topology given as arrays (`lms.sweep._Batch`)."""
    options = Options() if options is None else options
    free, _, _ = first.topology()
    moving = [first.masses[i].id for i in free]
    for mass_id in keep:
        if mass_id not in moving:
            raise KeyError(f"unknown moving mass {mass_id!r}; known: {', '.join(moving)}")
    P, failure = _tables(first, batch, options, failure)
    mass = batch.mass[:, free]
    ran = np.array([not f for f in failure])
    v0 = batch.v0
    nm, nf = len(first.members), int(sum(not m.at_barrier for m in first.masses))
    rows = options.n_steps // options.record_every + 1
    out = {"scalars": np.full((n, layout.N_SCALARS), np.nan),
           "members": np.full((n, nm, layout.N_MEMBER_SUMMARY), np.nan),
           "v_min": np.full((n, nf), np.nan), "v_end": np.full((n, nf), np.nan)}
    if keep:
        out["accelerations"] = np.full((n, rows, len(keep)), np.nan)
    if ran.any():
        _, rear, front = first.topology()
        done = run_arrays(P[ran], mass[ran], rear, front, v0[ran], e0[ran], contact[ran], options,
                          accelerations=[moving.index(m) for m in keep] if keep else None)
        for key, values in done.items():
            out[key][ran] = values
        for i in np.flatnonzero(ran):  # a run stopped on divergence is flagged, its numbers withheld
            if not np.isnan(out["scalars"][i, layout.DIVERGED_T]):
                failure[i] = diverged(out["scalars"][i], options)
                for key in out:
                    out[key][i] = np.nan
    summary = summary_frame(first, out, P[:, :, layout.L], e0, failure)  # the tables carry the crush lengths
    t = np.arange(rows) * options.record_every * options.dt_s
    return summary, t, {m: out["accelerations"][:, :, k] for k, m in enumerate(keep)}


def _tables(first, batch, options, failure=None):
    """The member tables of a batch of one topology, built at once, and why a design may not run.

    Each table equals `member_table` of its design bit for bit; a design whose step is too coarse
    for an explicit law (`step_limits`, computed for all at once) gets `check_step`'s message.
    Rows that break a rule of the design (`failure` not empty) get a table too, but are not run.
    `batch`: a `lms.sweep._Batch`, or explicit designs.

    Returns
    -------
    P : ndarray
        (n_designs, n_members, layout.N_PARAMS)
    failure : list of str
        Per design, "" or why it is not run.
    """
    from .sweep import _Batch, _law_limits, _member_tables

    if not isinstance(batch, _Batch):  # explicit designs (each valid already)
        batch = _Batch.of_designs(list(batch))
    failure = [""] * len(batch.v0) if failure is None else list(failure)
    rows = np.arange(len(failure))
    with np.errstate(all="ignore"):  # a row that breaks a rule may divide by zero: it is not run
        P, fs, fp = _member_tables(first, batch, rows, options)
        limits = _law_limits(first, batch, rows, options, P, fs, fp)
    for law, limit in limits.items():
        for i in np.flatnonzero(options.dt_s > limit):
            failure[i] = failure[i] or too_coarse(options, law, float(limit[i]))
    return P, failure


def summary_frame(design, out, lengths, e0, failure=None):
    """The batch summary table from `run_arrays` output (the columns of `simulate_batch`).

    Parameters
    ----------
    design : lms.Design
        Any design of the batch (gives the member and mass ids and the front-structure members).
    out : dict
        `run_arrays` output, a leading design axis on every array.
    lengths : ndarray
        (n_designs, n_members) crushable lengths. [m]
    e0 : ndarray
        (n_designs,) initial kinetic energies. [J]
    failure : sequence of str, optional
        Per design, why it was not run ("" if it was); default: every design ran.
    """
    import pandas as pd

    n = len(e0)
    failure = [""] * n if failure is None else list(failure)
    front_cols = [j for j, m in enumerate(design.members) if m.front_structure]
    M = out["members"]
    work = M[:, :, layout.WORK_END]
    beyond = M[:, :, layout.WORK_BEYOND_END]
    ratio = M[:, :, layout.MAX_REACH] / lengths
    frame = {
        "failed": np.array([bool(f) for f in failure]),
        "failure": failure,
        "peak_body_decel_g": out["scalars"][:, layout.PEAK_G],
        "peak_time_ms": out["scalars"][:, layout.PEAK_T] * 1000.0,
        "body_stop_ms": out["scalars"][:, layout.STOP_T] * 1000.0,
        "kinetic_energy_fraction_end": out["scalars"][:, layout.KE_END] / e0,
        "energy_closure_error": out["scalars"][:, layout.CLOSURE_MAX],
        "front_share": work[:, front_cols].sum(axis=1) / e0,
        "beyond_length_energy_fraction": beyond.sum(axis=1) / e0,
        "max_crush_ratio": ratio.max(axis=1),
    }
    for j, member in enumerate(design.members):
        frame[f"energy_fraction_{member.id}"] = work[:, j] / e0
        frame[f"beyond_length_energy_fraction_{member.id}"] = beyond[:, j] / e0
        frame[f"max_deformation_{member.id}_m"] = M[:, j, layout.MAX_D]
        frame[f"max_crush_ratio_{member.id}"] = ratio[:, j]
        frame[f"consumed_{member.id}_ms"] = M[:, j, layout.CONSUMED_T] * 1000.0
        frame[f"min_work_{member.id}_J"] = M[:, j, layout.WORK_MIN]
    free, _, _ = design.topology()
    for k, i in enumerate(free):
        frame[f"rebound_{design.masses[i].id}_mps"] = np.maximum(0.0, -out["v_min"][:, k])
    return pd.DataFrame(frame)


def run_arrays(P, mass, rear, front, v0, e0, contact, options, accelerations=None):
    """Run the batch kernel on prepared arrays.

    P : (n_designs, n_members, layout.N_PARAMS) member tables; mass : (n_designs, n_free);
    v0, e0, contact : (n_designs,). Returns ``{"scalars", "members", "v_min", "v_end"}`` arrays with
    a leading design axis (see `lms.lanes.run_lanes`). With `accelerations` (indices of moving
    masses) the batch keeps their recorded acceleration history too, as ``"accelerations"``:
    (n_designs, n_steps // record_every + 1, len(accelerations)) [m/s^2], NaN after a divergence.
    """
    n_designs, nm = P.shape[0], P.shape[1]
    nf = mass.shape[1]
    out = {
        "scalars": np.empty((n_designs, layout.N_SCALARS)),
        "members": np.empty((n_designs, nm, layout.N_MEMBER_SUMMARY)),
        "v_min": np.empty((n_designs, nf)),
        "v_end": np.empty((n_designs, nf)),
    }
    from . import kernel, lanes

    laws = (layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
            1.0 / options.sign_velocity_mps, options.dt_s, options.n_steps, options.record_every)
    keep = np.asarray([] if accelerations is None else accelerations, dtype=np.int64)
    if keep.size and not ((keep >= 0) & (keep < nf)).all():  # the kernel reads them unchecked
        raise ValueError(f"accelerations = {keep.tolist()}: expected indices of moving masses, 0 to {nf - 1}")
    acc = np.full((n_designs, options.n_steps // options.record_every + 1, keep.size) if keep.size else (0, 0, 0),
                  np.nan)
    kernel.announce_compile(lanes.run_lanes)
    lanes.run_lanes(np.ascontiguousarray(P), np.ascontiguousarray(1.0 / mass), rear, front, v0, e0, contact, 0, *laws,
                    keep, acc, out["scalars"], out["members"], out["v_min"], out["v_end"])
    if accelerations is not None:
        out["accelerations"] = acc if keep.size else np.empty((n_designs, options.n_steps // options.record_every + 1, 0))
    return out


_MASS_KEY = operator.attrgetter("id", "at_barrier")
_MEMBER_KEY = operator.attrgetter("id", "rear", "front", "two_way")


def _signature(design):
    """What designs of one batch share: the masses' ids and which are held, the members' ids, ends and kinds."""
    return tuple(map(_MASS_KEY, design.masses)), tuple(map(_MEMBER_KEY, design.members))
