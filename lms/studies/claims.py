"""What the paper reports, as checkable claims, and how our simulation measures up.

Claims live in ``data/paper_claims.csv``: each names the structural mode it is about
(``normal``, ``reversed`` or ``both`` for a reversed-over-normal ratio), a *quantity* the
simulation can compute (see `QUANTITIES`), the paper's value where it gives one, and the
acceptance interval [low, high] we judge fair (blank = unbounded), and a ``rationale`` that quotes
the paper's words the interval reads. Each physical quantity is claimed once. A claim holds when
our value lies in its interval.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from lms.model.dataset import DATA_DIR, DatasetError, Problem, read_text

CLAIMS_FILE = DATA_DIR / "paper_claims.csv"
CLAIM_COLUMNS = ("claim_id", "mode", "kind", "statement", "quantity", "paper_value", "low", "high", "unit", "source",
                 "rationale")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper; see the module docstring."""

    claim_id: str
    mode: str
    kind: str
    statement: str
    quantity: str
    paper_value: float | None
    low: float | None
    high: float | None
    unit: str
    source: str
    rationale: str


# -- quantities: name -> (function(results, mode, *args) -> float, number of args) --------------

def _result(results, mode):
    return results[mode]


def _zone_at_peak(results, mode, member):
    r = _result(results, mode)
    h = r.to_pandas()
    row = int(np.argmin(np.abs(h["t_s"].to_numpy() - r.peak_time_s)))
    return float(h[f"zone_{member}"].iloc[row])


def _stop_ms(r, mass):
    v = r.to_pandas()[f"v_{mass}_mps"].to_numpy()
    t = r.to_pandas()["t_s"].to_numpy()
    below = np.nonzero(v <= 0.0)[0]
    return float(t[below[0]] * 1000.0) if below.size else math.inf


def _oscillation(r, mass):
    return float(np.abs(np.diff(r.to_pandas()[f"v_{mass}_mps"].to_numpy())).sum())


def _oscillation_rank(results, mode, mass):
    r = _result(results, mode)
    moving = [m.id for m in r.design.masses if not m.at_barrier]
    scores = sorted(((_oscillation(r, m), m) for m in moving), reverse=True)
    return float([m for _, m in scores].index(mass) + 1)


def _body_lead(results, mode):
    r = _result(results, mode)
    moving = [m.id for m in r.design.masses if not m.at_barrier]
    reach = {m: r.to_pandas()[f"x_{m}_m"].max() for m in moving}
    body = moving[0]
    return float(reach[body] - max(v for m, v in reach.items() if m != body))


def _single(name):
    """Quantities of one mode (not ratios), used by `ratio:`."""
    return QUANTITIES[name][0]


QUANTITIES = {
    "peak_body_decel_g": (lambda res, mode: _result(res, mode).peak_body_decel_g, 0),
    "kinetic_energy_fraction_end": (lambda res, mode: _result(res, mode).kinetic_energy_fraction_end, 0),
    "front_share": (lambda res, mode: _result(res, mode).front_share, 0),
    "beyond_length_energy_fraction": (lambda res, mode: _result(res, mode).beyond_length_energy_fraction, 0),
    "body_lead_m": (_body_lead, 0),
    "energy_fraction": (lambda res, mode, m: float(_result(res, mode).members.loc[m, "energy_fraction"]), 1),
    "max_deformation_m": (lambda res, mode, m: float(_result(res, mode).members.loc[m, "max_deformation_m"]), 1),
    "max_abs_deformation_m": (
        lambda res, mode, m: float(_result(res, mode).to_pandas()[f"deformation_{m}_m"].abs().max()), 1),
    "crush_ratio": (lambda res, mode, m: float(_result(res, mode).members.loc[m, "max_deformation_m"]
                                               / _result(res, mode).members.loc[m, "crush_length_m"]), 1),
    "extension_ratio": (lambda res, mode, m: float(max(0.0, -_result(res, mode).to_pandas()[f"deformation_{m}_m"].min())
                                                   / _result(res, mode).members.loc[m, "crush_length_m"]), 1),
    "consumed_ms": (lambda res, mode, m: _nan_to_inf(_result(res, mode).members.loc[m, "consumed_ms"]), 1),
    "zone_at_peak": (_zone_at_peak, 1),
    "rebound_mps": (lambda res, mode, m: float(_result(res, mode).masses.loc[m, "rebound_mps"]), 1),
    "stop_ms": (lambda res, mode, m: _stop_ms(_result(res, mode), m), 1),
    "stop_lead_ms": (lambda res, mode, m: _stop_ms(_result(res, mode), _result(res, mode).design.masses[0].id)
                     - _stop_ms(_result(res, mode), m), 1),
    "max_x_m": (lambda res, mode, m: float(_result(res, mode).to_pandas()[f"x_{m}_m"].max()), 1),
    "oscillation_rank": (_oscillation_rank, 1),
    "crush_gap_m": (lambda res, mode, a, b: float(_result(res, mode).members.loc[a, "max_deformation_m"]
                                                  - _result(res, mode).members.loc[b, "max_deformation_m"]), 2),
}


def _nan_to_inf(value):
    return math.inf if value is None or math.isnan(value) else float(value)


def measure(claim, results):
    """Our value of a claim's quantity, from results ``{mode: CrashResult}``."""
    name, *args = claim.quantity.split(":")
    if name == "ratio":
        inner, *args = args
        fn = _single(inner)
        return float(fn(results, "reversed", *args) / fn(results, "normal", *args))
    fn, _ = QUANTITIES[name]
    return float(fn(results, claim.mode, *args))


def holds(claim, value):
    """Whether our `value` of a claim's quantity lies in its accepted interval (a missing bound is open).

    A value that is None or NaN does not hold.
    """
    if value is None or math.isnan(value):
        return False
    return (claim.low is None or value >= claim.low) and (claim.high is None or value <= claim.high)


def evaluate(claims, results):
    """Every claim beside our value.

    Parameters
    ----------
    claims : sequence of Claim
    results : dict
        ``{"normal": CrashResult, "reversed": CrashResult}``.

    Returns
    -------
    pandas.DataFrame
        Indexed by claim_id: mode, kind, statement, unit, paper, ours, difference
        (ours - paper where the paper gives a number), low, high, holds.
    """
    rows = []
    for c in claims:
        value = measure(c, results)
        diff = value - c.paper_value if c.paper_value is not None and math.isfinite(value) else math.nan
        rows.append({"claim_id": c.claim_id, "mode": c.mode, "kind": c.kind, "statement": c.statement,
                     "unit": c.unit, "paper": c.paper_value, "ours": value, "difference": diff,
                     "low": c.low, "high": c.high, "holds": holds(c, value), "source": c.source,
                     "rationale": c.rationale})
    return pd.DataFrame(rows).set_index("claim_id")


# Quantities that read the same deformation: the largest compression, whether over L, in metres, or,
# for a member against the barrier, as the largest displacement of its mass.
_FAMILY = {"crush_ratio": "largest compression", "max_deformation_m": "largest compression",
           "max_x_m": "largest compression"}


def physical_quantity(claim, design):
    """What a claim measures, as a key that two claims share only if they measure the same thing.

    Members joining the same two masses deform alike (x_rear - x_front, less a clearance), so a
    claim on one of them is a claim on all of them; a mass held at the barrier is the barrier, so a
    member between a mass and it deforms as that mass moves, and a claim on the mass's largest
    displacement is a claim on that member's largest compression.
    """
    name, *args = claim.quantity.split(":")
    ratio = name == "ratio"
    if ratio:
        name, *args = args
    held = {m.id for m in design.masses if m.at_barrier}

    def end(mass_id):
        return "barrier" if mass_id in held else mass_id

    ends = {m.id: (end(m.rear), end(m.front)) for m in design.members}
    ends.update({m.id: (m.id, "barrier") for m in design.masses})  # a mass's displacement: against the barrier
    return (claim.mode, ratio, _FAMILY.get(name, name), tuple(ends.get(a, a) for a in args))


def load_claims(path=CLAIMS_FILE, *, design=None):
    """Load and validate the claims file.

    Parameters
    ----------
    path : str or Path
    design : lms.Design, optional
        Gives the valid member and mass ids for the quantities' arguments, and which members
        measure the same deformation: two claims on one physical quantity are refused.

    Raises
    ------
    DatasetError
        Naming file, row, column, value and what was expected for each bad cell.
    """
    members = None if design is None else design.member_ids
    masses = None if design is None else design.mass_ids
    path = Path(path)
    problems = []
    if not path.is_file():
        raise DatasetError(path.parent, [Problem(str(path), None, None, None, "this file to exist")])
    text = read_text(path, problems)  # UTF-8 (a byte-order mark is fine); any other encoding is refused
    if text is None:
        raise DatasetError(path.parent, problems)
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in reader.fieldnames or []]
        reader.fieldnames = header
        for column in sorted(set(header), key=header.index):
            if column and header.count(column) > 1:
                problems.append(Problem(str(path), None, column, None,
                                        f"each column once (the header has {column!r} {header.count(column)} times)",
                                        line=1))
        for column in CLAIM_COLUMNS:
            if column not in header:
                problems.append(Problem(str(path), None, column, None, f"a column {column!r}"))
        if problems:
            raise DatasetError(path.parent, problems)
        rows = [{k: ("" if v is None else v) for k, v in row.items() if k is not None} for row in reader]
    except csv.Error as error:
        raise DatasetError(path.parent, [Problem(str(path), None, None, None, f"CSV ({error})",
                                                 line=reader.line_num)]) from None
    if not rows:
        raise DatasetError(path.parent, [Problem(str(path), None, None, None,
                                                 "at least one claim after the header (the table is empty)")])
    claims, seen = [], set()
    for r, row in enumerate(rows, start=1):
        def bad(column, expected):
            problems.append(Problem(str(path), r, column, row[column], expected))

        if row["claim_id"] in seen:
            bad("claim_id", "a unique id")
        seen.add(row["claim_id"])
        if row["mode"] not in ("normal", "reversed", "both"):
            bad("mode", "normal, reversed or both")
        if row["kind"] not in ("quantitative", "qualitative"):
            bad("kind", "quantitative or qualitative")
        numbers = {}
        for column in ("paper_value", "low", "high"):
            text = row[column].strip()
            if text == "":
                numbers[column] = None
                continue
            try:
                numbers[column] = float(text)
            except ValueError:
                numbers[column] = None
                bad(column, "a number or blank")
                continue
            if not math.isfinite(numbers[column]):
                bad(column, "a finite number or blank")
        if numbers["low"] is not None and numbers["high"] is not None and numbers["low"] > numbers["high"]:
            bad("high", f"a number >= low = {numbers['low']:g}")
        if numbers["low"] is None and numbers["high"] is None:
            bad("low", "at least one of low and high")
        if not row["rationale"].strip():
            bad("rationale", "the paper's words the interval reads")
        problem = _quantity_problem(row["quantity"], row["mode"], members, masses)
        if problem:
            bad("quantity", problem)
        claims.append(Claim(row["claim_id"], row["mode"], row["kind"], row["statement"], row["quantity"],
                            numbers["paper_value"], numbers["low"], numbers["high"], row["unit"], row["source"],
                            row["rationale"]))
    if design is not None and not problems:
        first = {}
        for r, claim in enumerate(claims, start=1):
            key = physical_quantity(claim, design)
            if key in first:
                problems.append(Problem(str(path), r, "quantity", claim.quantity,
                                        f"a quantity no other claim measures (row {first[key]} does: one claim per "
                                        "physical quantity)"))
            first.setdefault(key, r)
    if problems:
        raise DatasetError(path.parent, problems)
    return tuple(claims)


def _quantity_problem(text, mode, members, masses):
    name, *args = text.split(":")
    if name == "ratio":
        if mode != "both":
            return "a ratio only with mode 'both'"
        if not args:
            return "ratio:<quantity>[:args]"
        name, *args = args
    elif mode == "both":
        return "ratio:<quantity> with mode 'both'"
    if name not in QUANTITIES:
        return f"one of {', '.join(QUANTITIES)} (or ratio:<one of them>)"
    if len(args) != QUANTITIES[name][1]:
        return f"{name} with {QUANTITIES[name][1]} argument(s) after ':'"
    known = set(members or ()) | set(masses or ())
    if (members or masses) and any(a not in known for a in args):
        return f"arguments among the dataset's members and masses ({', '.join(sorted(known))})"
    return None
