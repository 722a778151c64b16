"""The integrators' arrays: designs to member tables, masses and step limits, single or stacked.

A member table P (n_members, `layout.N_PARAMS`) encodes each member's tuned envelope and the
bottoming option (`fill`, written once for a design and for a stack of them). A batch
(`Batch`) holds many designs of one topology as arrays, so that a sweep, a search or a fit builds
no `lms.Design` per candidate: `member_tables` tunes and fills their tables at once,
`design_problems` applies the rules of `lms.Mass`, `lms.Member` and `lms.Design` to the arrays,
`law_limits` gives the largest step each explicit law allows. Each batch row equals the table of
its explicit design bit for bit (`tuned` keeps `lms.tune`'s arithmetic: `sequential_sum`,
`python_square`).
"""
from __future__ import annotations

import itertools
import operator
from dataclasses import dataclass

import numpy as np

from . import design as _design
from . import layout
from .tuning import peak_force_and_stiffness, steady_force, tune

# Steps per radian of the fastest solid-stack oscillation that `lms.model.simulate.check_step` asks
# for. A stack rings at several hundred Hz and the phase at which it lets go decides the late
# energies, which converge slowly: at 180 steps per radian every member's energy agrees with the
# RK4 integration of tests/oracle.py at 2 us to 0.005 E0 (tests/test_reference.py), at 25 it does
# not; against a 0.15 us run the end kinetic energy in reversed mode is still 0.006 E0 off.
STACK_STEPS_PER_RADIAN = 180.0


def fill(clearance, length, p, q, fs, fp, k, two, options):
    """Member tables P (..., n_members, N_PARAMS) from the members' arrays (any leading shape).

    Beyond L the envelope is FB + KB (d - L), a member unloading from beyond L does so with slope
    KUB, and under ``bottoming="stack"`` the STACK flag makes the law beyond L elastic both ways.
    two : 1.0 for a two-way member, else 0.0.
    """
    P = np.zeros(np.shape(length) + (layout.N_PARAMS,))
    P[..., layout.C] = clearance
    P[..., layout.DP] = p * length
    P[..., layout.DS] = q * length
    P[..., layout.L] = length
    P[..., layout.FP] = fp
    P[..., layout.FS] = fs
    P[..., layout.K] = k
    P[..., layout.TWO] = two
    bottoming = options.bottoming
    stack = np.full_like(k, options.stack_stiffness_npm)
    P[..., layout.FB] = 0.0 if bottoming == "idle" else fs
    P[..., layout.KB] = {"elastic": k, "stiff": options.stiff_factor * k, "hold": 0.0 * k, "idle": 0.0 * k,
                         "stack": stack}[bottoming]
    P[..., layout.KUB] = {"stiff": options.stiff_factor * k, "stack": stack}.get(bottoming, k)
    P[..., layout.STACK] = 1.0 if bottoming == "stack" else 0.0
    return layout.derive(P)


def member_table(design, options, tuning=None):
    """The kernel's member table P (n_members, N_PARAMS) of one design (`fill`)."""
    tuning = tune(design) if tuning is None else tuning
    members = design.members
    clearance, length, p, q = np.array([(m.clearance_m, m.crush_length_m, m.p, m.q) for m in members],
                                       dtype=float).reshape(-1, 4).T
    two = np.array([1.0 if m.two_way else 0.0 for m in members])
    return fill(clearance, length, p, q, tuning.steady_force_n, tuning.peak_force_n, tuning.stiffness_npm, two,
                options)


def verlet_slopes(P):
    """Each member's steepest slope [N/m] for Verlet's limit (a stack has its own limit); P: one table or a stack."""
    return np.where(P[..., layout.STACK] > 0.0, P[..., layout.K],
                    np.maximum.reduce([P[..., layout.K], P[..., layout.KB], P[..., layout.KUB]]))


# The Member fields the member table is built from, in lms.Member's validation order.
MEMBER_FIELDS = ("crush_length_m", "p", "q", "s", "energy_index", "clearance_m")

# The rule of each of them (lms.model.design's), and each rule applied to an array at once.
MEMBER_RULES = {"crush_length_m": _design.positive, "p": _design.unit_interval_open_left,
                "q": _design.unit_interval_open_left, "s": _design.positive, "energy_index": _design.unit_interval,
                "clearance_m": _design.non_negative}

_VECTOR_RULES = {
    _design.positive: lambda v: np.isfinite(v) & (v > 0),
    _design.non_negative: lambda v: np.isfinite(v) & (v >= 0),
    _design.unit_interval_open_left: lambda v: np.isfinite(v) & (v > 0) & (v <= 1),
    _design.unit_interval: lambda v: np.isfinite(v) & (v >= 0) & (v <= 1),
}


@dataclass
class Batch:
    """Designs of one topology as arrays: what a batch, a sweep or a fit's search runs without a Design each.

    Attributes
    ----------
    members : dict
        ``{field: (n, n_members) array}`` for each of `MEMBER_FIELDS` (units as on `lms.Member`).
    mass : numpy.ndarray
        (n, n_masses) masses, every mass of the design (those at the barrier too). [kg]
    v0 : numpy.ndarray
        (n,) impact speeds. [m/s]
    gamma : numpy.ndarray
        (n,) tolerance factors.
    reasons : list of str
        Per design, the rules it breaks (`design_problems`), "" if none.
    valid : numpy.ndarray
        (n,) True where `reasons` is empty.
    """

    members: dict
    mass: np.ndarray
    v0: np.ndarray
    gamma: np.ndarray
    reasons: list
    valid: np.ndarray

    @classmethod
    def of_designs(cls, designs):
        """Explicit designs of one topology (each valid already) as arrays."""
        # every field of every member in one pass, read straight into one array (nested lists cost more)
        n, nm = len(designs), len(designs[0].members) if designs else 0
        if any(len(d.members) != nm for d in designs):
            raise ValueError(f"designs of one batch need the same members: design 0 has {nm}, others "
                             f"{sorted({len(d.members) for d in designs} - {nm})}")
        fields = operator.attrgetter(*MEMBER_FIELDS)
        table = np.fromiter(itertools.chain.from_iterable(fields(m) for d in designs for m in d.members), float,
                            count=n * nm * len(MEMBER_FIELDS)).reshape(n, nm, len(MEMBER_FIELDS))
        members = {f: np.ascontiguousarray(table[:, :, c]) for c, f in enumerate(MEMBER_FIELDS)}
        mass = np.array([[m.mass_kg for m in d.masses] for d in designs], dtype=float)
        v0 = np.array([d.v0_mps for d in designs], dtype=float)
        gamma = np.array([d.gamma for d in designs], dtype=float)
        return cls(members, mass, v0, gamma, [""] * len(designs), np.ones(len(designs), dtype=bool))


def design_problems(base, members, mass, v0, gamma):
    """Per sample, every rule of lms.Mass, lms.Member and lms.Design it breaks, in their words."""
    n = len(v0)
    reasons = [[] for _ in range(n)]

    def flag(bad, message):
        for i in np.flatnonzero(bad):
            reasons[i].append(message(i))

    for c, m in enumerate(base.masses):
        expected = _design.positive(float("nan"))
        flag(~_VECTOR_RULES[_design.positive](mass[:, c]),
             lambda i, c=c, m=m, e=expected: f"Mass {m.id!r}: mass_kg = {float(mass[i, c])!r}, expected {e}")
    ranges_ok = np.ones((n, len(base.members)), dtype=bool)
    for j, m in enumerate(base.members):
        for field in MEMBER_FIELDS:
            rule = MEMBER_RULES[field]
            good = _VECTOR_RULES[rule](members[field][:, j])
            if field in ("crush_length_m", "p", "q", "s"):
                ranges_ok[:, j] &= good
            flag(~good, lambda i, j=j, m=m, f=field, e=rule(float("nan")):
                 f"Member {m.id!r}: {f} = {float(members[f][i, j])!r}, expected {e}")
        length, p, q, s = (members[f][:, j] for f in ("crush_length_m", "p", "q", "s"))
        with np.errstate(divide="ignore", invalid="ignore"):
            law = (q < p) | ((s < 1) & (q > p) & ((1 - s) / (q - p) > s / p))
        for i in np.flatnonzero(law & ranges_ok[:, j]):
            for name, expected in _design.crush_law_problems(float(length[i]), float(p[i]), float(q[i]), float(s[i])):
                value = float(members[name][i, j])
                reasons[i].append(f"member {m.id!r}: {name} = {value!r}, expected {expected}")
    for field, values in (("v0_mps", v0), ("gamma", gamma)):
        flag(~_VECTOR_RULES[_design.positive](values), lambda i, f=field, v=values:
             f"Design 'Design': {f} = {float(v[i])!r}, expected {_design.positive(float('nan'))}")
    return ["; ".join(r) for r in reasons]


def sequential_sum(columns):
    """Sum of columns left to right from 0, as Python's sum() over one design's values."""
    total = np.zeros(columns.shape[0])
    for c in range(columns.shape[1]):
        total = total + columns[:, c]
    return total


def python_square(values):
    """values**2 as Python computes it on each float (pow, which rounds differently from x*x)."""
    return np.array([v**2 for v in values.tolist()], dtype=float)


def tuned(batch, rows):
    """F_s, F_p, k of the given rows (eqs. 21-22, as lms.tune computes them on one design)."""
    m = {f: a[rows] for f, a in batch.members.items()}
    total = sequential_sum(batch.mass[rows])[:, None]
    gamma = batch.gamma[rows][:, None]
    v0 = batch.v0[rows]
    fs = np.empty_like(m["energy_index"])
    # lms.tune squares a Python float; grouping rows by V0 keeps that exact arithmetic (groups found by one
    # sort, not one pass over the rows for each V0: a swept V0 has as many values as samples)
    values, which = np.unique(v0, return_inverse=True)
    groups = np.split(np.argsort(which, kind="stable"), np.cumsum(np.bincount(which, minlength=len(values)))[:-1])
    for v, same in zip(values, groups):
        fs[same] = steady_force(m["energy_index"][same], m["crush_length_m"][same], m["p"][same], m["q"][same],
                                m["s"][same], total[same], float(v), gamma[same])
    fp, k = peak_force_and_stiffness(fs, m["p"], m["s"], m["crush_length_m"])
    return fs, fp, k


def member_tables(design, batch, rows, options):
    """Stacked member tables P (n_rows, n_members, N_PARAMS), built as `member_table` does.

    design : any design of the batch (gives the two-way flags).
    """
    m = {f: a[rows] for f, a in batch.members.items()}
    fs, fp, k = tuned(batch, rows)
    P = fill(m["clearance_m"], m["crush_length_m"], m["p"], m["q"], fs, fp, k,
             np.array([1.0 if mb.two_way else 0.0 for mb in design.members]), options)
    return P, fs, fp


def inverse_masses(design, batch, rows):
    """1/m_rear + 1/m_front that each member sees (0 for a barrier end), (n_rows, n_members)."""
    free, rear, front = design.topology()
    m = batch.mass[rows][:, free]
    zero = np.zeros((m.shape[0], len(rear)))
    inv_r = np.where(rear >= 0, 1.0 / m[:, np.maximum(rear, 0)], zero)
    inv_f = np.where(front >= 0, 1.0 / m[:, np.maximum(front, 0)], zero)
    return inv_r + inv_f


def law_limits(design, batch, rows, options, P, fs, fp):
    """`lms.model.simulate.step_limits` of the given rows, vectorised: {law: (n_rows,) limit [s]}.

    P, fs, fp : the rows' member tables and forces (`member_tables`).
    """
    inverse = inverse_masses(design, batch, rows)
    with np.errstate(divide="ignore"):
        omega = np.sqrt(np.max(verlet_slopes(P) * inverse, axis=1, initial=0.0))
        limits = {"the stiffest member": np.where(omega > 0.0, 1.0 / omega, np.inf)}
    if options.bottoming == "stack":
        largest = np.where(inverse > 0, inverse, -np.inf).max(axis=1)
        lightest = np.where(largest > 0, 1.0 / np.where(largest > 0, largest, 1.0), np.inf)
        limits["bottoming='stack'"] = np.sqrt(lightest / options.stack_stiffness_npm) / STACK_STEPS_PER_RADIAN
    if options.unloading == "paper-sign":
        force = np.maximum(fp, fs)
        one_way = np.array([not mb.two_way for mb in design.members])
        counts = one_way & (inverse != 0) & (force > 0)
        with np.errstate(over="ignore", divide="ignore"):
            candidate = options.sign_velocity_mps / (inverse * force)
        limits["unloading='paper-sign'"] = np.where(counts, candidate, np.inf).min(axis=1)
    return limits
