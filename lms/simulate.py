"""Simulate a design: one run with its full history, or a batch of summaries."""
from __future__ import annotations

import numpy as np
import pandas as pd

from . import kernel
from .options import Options
from .result import CrashResult, history_frame
from .tuning import tune


def member_table(design, options, tuning=None):
    """The kernel's member parameter table P (n_members, kernel.N_PARAMS).

    Encodes the tuned envelope of every member and the bottoming option:
    beyond L the envelope is FB + KB (d - L), and a member unloading from
    beyond L does so with slope KUB.
    """
    tuning = tune(design) if tuning is None else tuning
    members = design.members
    length = np.array([m.crush_length_m for m in members])
    k = tuning.stiffness_npm
    fs = tuning.steady_force_n
    P = np.zeros((len(members), kernel.N_PARAMS))
    P[:, kernel.C] = [m.clearance_m for m in members]
    P[:, kernel.DP] = [m.p * m.crush_length_m for m in members]
    P[:, kernel.DS] = [m.q * m.crush_length_m for m in members]
    P[:, kernel.L] = length
    P[:, kernel.FP] = tuning.peak_force_n
    P[:, kernel.FS] = fs
    P[:, kernel.K] = k
    P[:, kernel.TWO] = [1.0 if m.two_way else 0.0 for m in members]
    bottoming = options.bottoming
    P[:, kernel.FB] = 0.0 if bottoming == "idle" else fs
    P[:, kernel.KB] = {"elastic": k, "stiff": options.stiff_factor * k, "hold": 0.0 * k, "idle": 0.0 * k}[bottoming]
    P[:, kernel.KUB] = options.stiff_factor * k if bottoming == "stiff" else k
    return P


def check_step(design, options, tuning=None):
    """Raise ValueError if dt is too coarse for the explicit paper-sign law.

    The regularized sign acts as a damper F_env / sign_velocity; explicit
    integration of a damper c on a mass m is stable only for dt < 2 m / c.
    The check uses the smallest reduced mass any member sees, with a 2x margin.
    """
    if options.unloading != "paper-sign":
        return
    tuning = tune(design) if tuning is None else tuning
    free, rear, front = design.topology()
    m = np.array([design.masses[i].mass_kg for i in free])
    limit = np.inf
    for j, member in enumerate(design.members):
        if member.two_way or (rear[j] < 0 and front[j] < 0):
            continue
        inverse = (1.0 / m[rear[j]] if rear[j] >= 0 else 0.0) + (1.0 / m[front[j]] if front[j] >= 0 else 0.0)
        force = max(tuning.peak_force_n[j], tuning.steady_force_n[j])
        if force > 0:
            with np.errstate(over="ignore"):
                limit = min(limit, options.sign_velocity_mps / (inverse * force))
    if options.dt_s > limit:
        raise ValueError(
            f"dt_s = {options.dt_s:g} s is too coarse for unloading='paper-sign' with sign_velocity_mps = "
            f"{options.sign_velocity_mps:g}: expected dt_s <= {limit:.3g} s (or a larger sign_velocity_mps)"
        )


def _arrays(design, options):
    tuning = tune(design)
    check_step(design, options, tuning)
    free, rear, front = design.topology()
    mass = np.array([design.masses[i].mass_kg for i in free], dtype=float)
    return tuning, member_table(design, options, tuning), mass, rear, front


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
    """
    options = Options() if options is None else options
    tuning, P, mass, rear, front = _arrays(design, options)
    n = options.n_steps
    rows = n // options.record_every + 1
    nf, nm = mass.size, P.shape[0]
    t = np.empty(rows)
    x, v, a = (np.empty((rows, nf)) for _ in range(3))
    d, f, w = (np.empty((rows, nm)) for _ in range(3))
    z = np.empty((rows, nm), dtype=np.int8)
    barrier = np.empty(rows)
    scalars = np.empty(kernel.N_SCALARS)
    max_d, consumed, work_end, work_min = (np.empty(nm) for _ in range(4))
    v_min, v_end = np.empty(nf), np.empty(nf)
    e0, contact = design.initial_energy_j, design.contact_loss_j
    kernel.run_single(P, mass, rear, front, design.v0_mps, e0, contact, 0, kernel.UNLOADING_CODES[options.unloading],
                      options.sign_velocity_mps, options.dt_s, n, options.record_every, t, x, v, a, d, f, w, z, barrier,
                      scalars, max_d, consumed, work_end, work_min, v_min, v_end)
    history = history_frame(design, t, x, v, a, d, f, w, z, barrier, e0, contact)
    members = pd.DataFrame(
        {
            "name": [m.name for m in design.members],
            "lambda": [m.energy_index for m in design.members],
            "energy_fraction": work_end / e0,
            "difference": work_end / e0 - np.array([m.energy_index for m in design.members]),
            "max_deformation_m": max_d,
            "crush_length_m": [m.crush_length_m for m in design.members],
            "consumed_ms": consumed * 1000.0,
            "min_work_J": work_min,
        },
        index=pd.Index(design.member_ids, name="member_id"),
    )
    free, _, _ = design.topology()
    rebound = np.zeros(len(design.masses))
    v_final = np.zeros(len(design.masses))
    rebound[free] = np.maximum(0.0, -v_min)
    v_final[free] = v_end
    masses = pd.DataFrame(
        {"name": [m.name for m in design.masses], "mass_kg": [m.mass_kg for m in design.masses],
         "rebound_mps": rebound, "v_end_mps": v_final},
        index=pd.Index(design.mass_ids, name="mass_id"),
    )
    stop = scalars[kernel.STOP_T]
    return CrashResult(
        design=design, options=options, tuning=tuning, history=history, members=members, masses=masses,
        peak_body_decel_g=float(scalars[kernel.PEAK_G]), peak_time_s=float(scalars[kernel.PEAK_T]),
        body_stop_s=None if np.isnan(stop) else float(stop),
        energy_closure_error=float(scalars[kernel.CLOSURE_MAX]),
        kinetic_energy_fraction_end=float(scalars[kernel.KE_END] / e0), e0_j=e0, contact_loss_j=contact,
    )


def simulate_batch(designs, options=None):
    """Simulate many designs of one topology in parallel, keeping summaries only.

    Parameters
    ----------
    designs : sequence of lms.Design
        All with the same masses and members (ids, ends, two-way flags);
        parameters may differ.
    options : lms.Options, optional

    Returns
    -------
    pandas.DataFrame
        One row per design: ``peak_body_decel_g``, ``peak_time_ms``,
        ``body_stop_ms``, ``kinetic_energy_fraction_end``,
        ``energy_closure_error``, ``front_share``, and per member
        ``energy_fraction_<id>``, ``max_deformation_<id>_m``,
        ``consumed_<id>_ms``, ``min_work_<id>_J``; per mass
        ``rebound_<id>_mps``.
    """
    options = Options() if options is None else options
    designs = list(designs)
    if not designs:
        raise ValueError("simulate_batch needs at least one design")
    first = designs[0]
    signature = _signature(first)
    tables, masses, v0, e0, contact = [], [], [], [], []
    for i, design in enumerate(designs):
        if _signature(design) != signature:
            raise ValueError(f"design {i} has another topology than design 0: a batch shares masses and members")
        _, P, mass, rear, front = _arrays(design, options)
        tables.append(P)
        masses.append(mass)
        v0.append(design.v0_mps)
        e0.append(design.initial_energy_j)
        contact.append(design.contact_loss_j)
    P = np.ascontiguousarray(np.stack(tables))
    mass = np.ascontiguousarray(np.stack(masses))
    v0, e0, contact = (np.array(a, dtype=float) for a in (v0, e0, contact))
    out = run_arrays(P, mass, rear, front, v0, e0, contact, options)
    front_cols = [j for j, m in enumerate(first.members) if m.front_structure]
    frame = {
        "peak_body_decel_g": out["scalars"][:, kernel.PEAK_G],
        "peak_time_ms": out["scalars"][:, kernel.PEAK_T] * 1000.0,
        "body_stop_ms": out["scalars"][:, kernel.STOP_T] * 1000.0,
        "kinetic_energy_fraction_end": out["scalars"][:, kernel.KE_END] / e0,
        "energy_closure_error": out["scalars"][:, kernel.CLOSURE_MAX],
        "front_share": out["work_end"][:, front_cols].sum(axis=1) / e0,
    }
    for j, member in enumerate(first.members):
        frame[f"energy_fraction_{member.id}"] = out["work_end"][:, j] / e0
        frame[f"max_deformation_{member.id}_m"] = out["max_d"][:, j]
        frame[f"consumed_{member.id}_ms"] = out["consumed_t"][:, j] * 1000.0
        frame[f"min_work_{member.id}_J"] = out["work_min"][:, j]
    free, _, _ = first.topology()
    for k, i in enumerate(free):
        frame[f"rebound_{first.masses[i].id}_mps"] = np.maximum(0.0, -out["v_min"][:, k])
    return pd.DataFrame(frame)


def run_arrays(P, mass, rear, front, v0, e0, contact, options):
    """Run the batch kernel on prepared arrays (see `kernel.run_batch`)."""
    n_designs, nm = P.shape[0], P.shape[1]
    nf = mass.shape[1]
    out = {
        "scalars": np.empty((n_designs, kernel.N_SCALARS)),
        "max_d": np.empty((n_designs, nm)),
        "consumed_t": np.empty((n_designs, nm)),
        "work_end": np.empty((n_designs, nm)),
        "work_min": np.empty((n_designs, nm)),
        "v_min": np.empty((n_designs, nf)),
        "v_end": np.empty((n_designs, nf)),
    }
    kernel.run_batch(P, mass, rear, front, v0, e0, contact, 0, kernel.UNLOADING_CODES[options.unloading],
                     options.sign_velocity_mps, options.dt_s, options.n_steps, out["scalars"], out["max_d"],
                     out["consumed_t"], out["work_end"], out["work_min"], out["v_min"], out["v_end"])
    return out


def _signature(design):
    return (
        tuple((m.id, m.at_barrier) for m in design.masses),
        tuple((m.id, m.rear, m.front, m.two_way) for m in design.members),
    )
