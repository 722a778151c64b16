"""Fitting the LMS to a crash test: identify a car's members from its measured pulses.

`fit_test(test)` builds a design for the tested car and identifies its members' parameters by
differential evolution, so that the simulated pulses match the measured ones:

- **The car.** The topology, clearances and envelope shapes (p, q, s) of a start design (by
  default the paper's car, normal mode); its masses scaled to the test mass by the start design's
  own mass fractions — for the paper's car those of its Table 3, 750 / 170 / 70 / 10 of 1000 kg:
  body 75 %, engine 17 %, suspension 7 %, bumper 1 % — or given (`mass_fractions`, `masses`);
  V0 the test's impact speed.
- **What is fitted.** Every member's energy index λ (or those of `members`), drawn as shares
  u_j in [0, 1] and normalised, λ_j = (1 - Σλ_fixed) u_j / Σu, so that Σλ = 1 (eq. 16) and the
  tolerance factor γ (within `gamma_bounds`) carries the absolute strength; and the crush
  length L of every member (or of those of `lengths`) within `length_bounds`. (The tuned forces
  depend on γ λ / L only, the lengths also set where each member bottoms out.)
- **The pulses.** Measured: the test's channels, pre-trigger bias removed, CFC 60 (J211-1) and
  averaged (`lms.crashtests.pulse.channel_pulse`): the body is the mean of the left and right rear-seat
  crossmember X accelerometers (`lms.crashtests.pulse.rear_seat_pulse`), the engine the top-of-engine X
  one. Simulated: each mass's recorded deceleration, preceded by 20 ms of zeros (before first
  contact every mass moves at V0) and filtered by the same CFC 60 filter.
- **The objective** (lower is better), over the window of evaluation (by default from first
  contact to the end of the simulated crash, 0-150 ms), on the simulation's 10 kHz samples::

      e_c = RMS(simulated_c - measured_c) / max |measured_c|      (each channel c, capped at CAP)
      J   = Σ w_c e_c / Σ w_c,  w_body = 0.8, w_engine = 0.2      every member inside itself
      J   = CONSTRAINT_FLOOR + PENALTY Σ v_i + Σ w_c e_c / Σ w_c   a member breaks its limits

  The constraints v_i are those of `lms.model.constraints` (`lms.model.constraints.member_violations`): every
  member's |δ|max / L <= 1 and the work done beyond the crush lengths <= 1 % of E0, each
  violation past its limit over the limit, capped at `lms.model.constraints.CAP`. CONSTRAINT_FLOOR lies
  above every J of a design that keeps them, so a design that breaks them never beats one that
  keeps them. A candidate whose members are too strong for the step (`lms.model.simulate.step_limits`)
  or whose integration diverges is not run and gets `NOT_RUN`.
- **The search.** scipy's differential evolution, each generation one parallel batch that keeps
  the pulses (`lms.model.simulate.simulate_batch_accelerations`), seeded with the start design.
- **The verdict.** The best design is simulated again on its own (`compare`): the ISO/TS 18571
  ratings of its body and engine pulses against the measured ones (`lms.crashtests.rating.iso18571`, over
  the same window), the pulse metrics measured beside simulated (`lms.crashtests.pulse.pulse_metrics`, on
  the filtered pulses, over the window), its constraints, and J. Every number `FitResult`
  reports comes from that run.

`at_speed` and `predict` run the fitted car at other impact speeds with its members' forces
unchanged (γ rescaled by (V_fit / V)^2, since eq. 21 scales them with V0^2): predictions, not
fits.
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from lms.model import constraints as _constraints
from lms.model.options import Options
from lms.model.dataset import DATA_DIR, PAPER_DATASET
from .predict import PREDICTION_SPEEDS_KMH, predict, prediction_steps
from .pulse import (CFC, STANDARD_GRAVITY, channel_pulse, filtered_decel, integrate, pulse_metrics, simulated_pulses,
                    springback)

PULSE_CHANNEL = "BODY X"  # the one channel of a pulse file (lms.crashtests.read.read_pulse)
# The channels of an NHTSA test that give each mass's pulse, averaged (J211's CFC 60 for structure).
CHANNELS = {"body": ("LEFT REAR SEAT CROSSMEMBER X", "RIGHT REAR SEAT CROSSMEMBER X"), "engine": ("TOP OF ENGINE X",)}
# The objective's weights per term. "whole": the body pulse is what the model is for (the occupant
# compartment's deceleration), the engine's a check on how the front end loads it; dynamic crush
# and rebound are what a crash engineer reads first and what a prediction must carry to other
# speeds (ΔV is not a term of its own: ΔV = V0 + rebound whenever the car rebounds, so it would count
# the rebound twice; it is reported). The residual crush is a target, not a term: its stand-in in a
# search, the body's displacement where it reaches its rebound speed, is not a permanent set (in free
# flight after the car left the barrier it falls where the window ends), and the model's permanent
# set (`permanent_set`, one elastic slope under p <= 0.2) cannot spring back what a real front end
# does, so a term would trade the rebound for it. The engine's weight, half the body's, was chosen
# among three, each fitted to test 10146 (seed 0, on an AMD EPYC, under the bounds before the one
# behind the engine; the targets of issue 20 are not held out, and a search's path depends on the
# CPU): at 0.25 the engine pulse rated 0.606 (under the pulse-only fit's 0.62) and the predictions'
# restitution rose 0.044 over 31-37 km/h (0.02 allowed);
# at 0.5 body 0.806, engine 0.697, rebound 3.01 m/s against 2.61 (0.40 of the 0.5 allowed) and a rise
# of 0.010; at 0.75 body 0.811, engine 0.744, rebound 2.69, but a rise of 0.022. 0.5 is the one of the
# three that meets every target but the residual crush; the rise does not move steadily with the
# weight, so that pass is fragile (data/fits/README.md). "pulses": the fit before issue 20, pulses alone.
OBJECTIVES = {
    "whole": {"body": 1.0, "engine": 0.5, "dynamic_crush": 1.0, "rebound": 1.0},
    "pulses": {"body": 0.8, "engine": 0.2},
}
WEIGHTS = OBJECTIVES["pulses"]
# How each whole-crash term's error is scaled: by the impact speed, or by its measured value.
TERM_SCALES = {"delta_v": "v0", "dynamic_crush": "measured", "rebound": "v0", "residual_crush": "measured"}
# A mount that absorbs under 0.1 % of E0 and deflects under 1 mm is said to act as a rigid link.
RIGID_ENERGY_FRACTION, RIGID_DEFLECTION_M = 1e-3, 1e-3
# Predicted peaks within 10 % of each other over the range are said not to move with speed.
FLAT_PEAK = 0.10
# What a fitted car is held to (issue 20): body rating at least, crush and residual relative, rebound absolute.
TARGETS = {"body_iso18571": 0.80, "dynamic_crush_relative": 0.05, "rebound_mps": 0.5, "residual_crush_relative": 0.15}
TOPOLOGIES = {"paper": (PAPER_DATASET, "normal"),
              "fwd-transverse": (DATA_DIR / "topologies" / "fwd-transverse", "normal")}
DEFAULT_TOPOLOGY = "fwd-transverse"  # both tests in data/ are of front-wheel-drive cars with transverse engines
# Elastic unloading: a crushed member springs back by its elastic deflection F/k and returns that
# energy (the rebound a test measures); rigid unloading would return none from a plastic member.
# Bottoming stays the package's (elastic: a stiff solid past L). The fit keeps every member inside its
# length, so only predictions at higher speeds rest on it; `lms predict --bottoming hold` shows them
# with a member that goes on crushing at its steady force instead. (The search itself reaches better
# fits of test 10146 with the stiff solid: body ISO 0.812 against 0.766 and 0.777 with "hold", seeds
# 0 and 1, at the default budget.)
FIT_OPTIONS = Options(unloading="elastic")
FITTED_MODE = "fitted"
POPSIZE = 6
MAXITER = 350  # the range runs (`range_violations`) cost a quarter of the search: 350 keeps a fit near a minute
CAP = 100.0  # a channel's error e counts at most this much
PENALTY = _constraints.PENALTY
CONSTRAINT_FLOOR = CAP + 1.0  # above every J of a design inside its members
NOT_RUN = _constraints.NOT_RUN
# Skip the range runs of trials that lose to their rival at the test's speed alone (`fit_test`); False
# runs every trial over the range (the same search, slower: the tests compare the two).
SKIP_LOSERS = True
PREDICTION_RANGE_KMH = (30.0, 70.0, 1.0)  # low, high, step: what `lms predict` and the notebook sweep [km/h]


class FitError(ValueError):
    """A crash test or a fit request the fit cannot use: one message saying what is missing."""


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One design simulated and held against a test's measured pulses.

    Attributes
    ----------
    design : lms.Design
    options : lms.Options
        As simulated (the step resolved by `lms.model.simulate.resolve_step`).
    result : lms.CrashResult
    pulses : pandas.DataFrame
        On the simulation's times ``t_s`` [s]: ``measured_<mass>_g`` and ``simulated_<mass>_g``
        [g], decelerations (positive while slowing down), both CFC-filtered.
    window_s : (float, float)
        Interval of evaluation of the errors, ratings and metrics. [s]
    errors : dict
        ``{mass: e}``: RMS(simulated - measured) / max |measured| over the window.
    weights : dict
        ``{mass: weight}`` of the objective.
    objective : float
        J (module docstring).
    ratings : dict
        ``{mass: lms.crashtests.rating.CurveRating}``, ISO/TS 18571, measured as the reference.
    metrics : dict
        ``{mass: {"measured": PulseMetrics, "simulated": PulseMetrics}}`` of the filtered
        pulses over the window.
    constraints : pandas.DataFrame
        ``quantity``, ``value``, ``limit`` and ``met``: each member's |δ|max / L and the share of
        E0 absorbed beyond the crush lengths.
    terms : pandas.DataFrame
        Indexed by ``term`` (the masses' pulses, ``dynamic_crush`` [m],
        ``rebound`` [m/s], ``residual_crush`` [m]): ``measured``, ``simulated``, ``error`` and
        ``weight`` in J.
    bounds : pandas.DataFrame or None
        `lms.crashtests.bounds.Resolved.to_pandas` of the design: every bound, its value and whether it is active.
    objective_name : str
        ``"whole"`` or ``"pulses"``.
    springback : lms.crashtests.pulse.Springback or None
        The test's springback from its dynamic crush to its residual crush, split where its
        measured body pulse separates (`lms.crashtests.pulse.springback`); None if the test states
        no residual crush or its pulse does not separate within the window.
    """

    design: object
    options: object
    result: object
    pulses: pd.DataFrame
    window_s: tuple
    errors: dict
    weights: dict
    objective: float
    ratings: dict
    metrics: dict
    constraints: pd.DataFrame
    terms: pd.DataFrame = None
    bounds: pd.DataFrame = None
    objective_name: str = "pulses"
    springback: object = None

    @property
    def feasible(self):
        """True if every member stays inside its limits."""
        return bool(self.constraints["met"].all())

    def metric_table(self, mass="body"):
        """The metrics of one mass's pulse: one row per metric, columns ``measured`` and ``simulated``."""
        pair = self.metrics[mass]
        return pd.concat([pair["measured"].summary("measured"), pair["simulated"].summary("simulated")]).T

    def targets(self):
        """Issue 20's targets (`TARGETS`) against this design: one dict per target the test measures."""
        out = []
        if "body" in self.ratings:
            value = self.ratings["body"].overall
            out.append({"target": "body ISO/TS 18571 >= 0.80", "measured": None, "simulated": value,
                        "met": bool(value >= TARGETS["body_iso18571"])})
        terms = self.terms if self.terms is not None else pd.DataFrame()
        for term, label, tolerance, relative in (
                ("dynamic_crush", "dynamic crush within 5 %", TARGETS["dynamic_crush_relative"], True),
                ("rebound", "rebound within 0.5 m/s", TARGETS["rebound_mps"], False),
                ("residual_crush", "residual crush within 15 %", TARGETS["residual_crush_relative"], True)):
            if term in terms.index:
                m, v = float(terms.loc[term, "measured"]), float(terms.loc[term, "simulated"])
                if not math.isfinite(v):  # a permanent set not reached: a member still loaded when the run ends
                    out.append({"target": label, "measured": m, "simulated": None, "off_by": None, "met": False})
                    continue
                off = abs(v - m) / m if relative else abs(v - m)
                out.append({"target": label, "measured": m, "simulated": v, "off_by": off, "met": bool(off <= tolerance)})
        return out

    def to_dict(self):
        """JSON-ready: ratings, metrics, terms, errors, objective, constraints, bounds, targets."""
        terms = {} if self.terms is None else {
            k: {c: (None if v is None or v != v else float(v)) for c, v in row.items()}
            for k, row in self.terms.to_dict(orient="index").items()}
        bounds = [] if self.bounds is None else [
            {k: (None if isinstance(v, float) and v != v else (bool(v) if k == "active" else v)) for k, v in r.items()}
            for r in self.bounds.to_dict(orient="records")]
        return {
            "objective_name": self.objective_name,
            "terms": terms,
            "targets": self.targets(),
            "bounds": bounds,
            "objective": self.objective,
            "errors": {k: (float(v) if math.isfinite(v) else None) for k, v in self.errors.items()},
            "weights": dict(self.weights),
            "window_s": list(self.window_s),
            "iso18571": {m: r.to_dict() for m, r in self.ratings.items()},
            "metrics": {m: {k: v.to_dict() for k, v in pair.items()} for m, pair in self.metrics.items()},
            "constraints": [{"quantity": r.quantity, "value": float(r.value), "limit": float(r.limit),
                             "sense": r.sense, "met": bool(r.met)} for r in self.constraints.itertuples()],
            "feasible": self.feasible,
            "springback": None if self.springback is None else self.springback.to_dict(),
        }


@dataclasses.dataclass(frozen=True)
class FitResult:
    """The outcome of `fit_test`.

    Attributes
    ----------
    test_number : str
    source : str
        The test's folder or file.
    test_info : dict
        ``number``, ``title``, ``impact_speed_kmh`` [km/h], ``impact_speed_mps`` [m/s],
        ``test_mass_kg`` [kg] of the test.
    comparison : Comparison
        The fitted design simulated again and held against the test: every score reported.
    start : Comparison
        The start design (masses scaled, V0 the test's, nothing fitted), for reference.
    parameters : pandas.DataFrame
        One row per fitted parameter: ``parameter`` (``lambda``, ``gamma``, ``crush_length_m``),
        ``member`` ("" for γ), ``start``, ``fitted``, ``low``, ``high`` (the search's bounds; λ
        is drawn as a share, see the module docstring).
    generations : pandas.DataFrame
        Per generation: ``generation``, ``best_objective``, ``evaluations``, ``elapsed_s``.
    evaluations : int
        Designs simulated by the search.
    not_run : int
        Of them, designs not run (too strong for the step) or stopped (diverged).
    search_objective : float
        J of the best design as the search's batch computed it (equal to ``comparison.objective``).
    settings : dict
        popsize, maxiter, seed, members, lengths, bounds, channels, cfc, mass fractions.
    elapsed_s : float
        Wall time of the fit. [s]

    The fitted parameters are `to_pandas`, the fit in one row `summary`, the JSON record `to_dict`.
    """

    test_number: str
    source: str
    test_info: dict
    comparison: Comparison
    start: Comparison
    parameters: pd.DataFrame
    generations: pd.DataFrame
    evaluations: int
    not_run: int
    search_objective: float
    settings: dict
    elapsed_s: float

    @property
    def design(self):
        """The fitted design. (lms.Design)"""
        return self.comparison.design

    @property
    def result(self):
        """Its simulation. (lms.CrashResult)"""
        return self.comparison.result

    @property
    def ratings(self):
        """The fitted pulses' ISO/TS 18571 ratings against the test's, by mass (`Comparison.ratings`)."""
        return self.comparison.ratings

    @property
    def objective(self):
        """The fitted car's objective J (`Comparison.objective`)."""
        return self.comparison.objective

    def predictions(self, speeds_kmh=PREDICTION_SPEEDS_KMH):
        """`predict` of the fitted car at these impact speeds [km/h] and at the test's own, with the fit's options.

        The row at the test's speed has ``kind`` ``"fit"`` (the fitted run, which the test measured); the
        others ``"prediction"``. Rows are sorted by speed.
        """
        speeds = sorted({float(v) for v in speeds_kmh} | {self.test_info["impact_speed_kmh"]})
        table = predict(self.design, speeds, self.comparison.options, cfc=self.settings["cfc"],
                        t_end_s=self.comparison.options.t_end_s)
        table.loc[table["speed_kmh"] == self.test_info["impact_speed_kmh"], "kind"] = "fit"
        return table

    def to_pandas(self):
        """The fitted parameters, one row each: ``parameter`` (``lambda``, ``gamma``,
        ``crush_length_m``, ...), ``member`` ("" for γ), ``start``, ``fitted``, ``low`` and ``high``
        (the search's bounds). The same frame every call: copy it before changing it."""
        return self.parameters

    def summary(self):
        """The fit as one row indexed by the test number: ``objective`` (J), ``iso18571_<mass>``
        (the overall rating of each rated mass), ``start_objective``, ``feasible``,
        ``evaluations``, ``not_run`` and ``elapsed_s`` [s]."""
        row = {"objective": self.objective, **{f"iso18571_{m}": r.overall for m, r in self.ratings.items()},
               "start_objective": self.start.objective, "feasible": self.comparison.feasible,
               "evaluations": self.evaluations, "not_run": self.not_run, "elapsed_s": self.elapsed_s}
        return pd.DataFrame([row], index=pd.Index([self.test_number], name="test"))

    def to_dict(self):
        """The fit as one JSON-ready dict (``lms fit --json``); the same for the same seed (no wall time in it)."""
        design = self.design
        tuning = self.result.tuning
        returned = energy_returned(self.result)
        members = {}
        for j, member in enumerate(design.members):
            row = self.result.members.loc[member.id]
            members[member.id] = {
                "lambda": member.energy_index, "crush_length_m": member.crush_length_m, "p": member.p,
                "q": member.q, "s": member.s, "clearance_m": member.clearance_m, "two_way": member.two_way,
                "elastic_range_m": member.p * member.crush_length_m,
                "steady_force_N": float(tuning.steady_force_n[j]), "peak_force_N": float(tuning.peak_force_n[j]),
                "max_crush_ratio": float(row["max_crush_ratio"]), "energy_fraction": float(row["energy_fraction"]),
                "returned_energy_fraction": float(returned[member.id]),
            }
        return {
            "test": {**self.test_info, "source": self.source},
            "design": {"mode": design.mode, "v0_mps": design.v0_mps, "gamma": design.gamma,
                       "masses_kg": {m.id: m.mass_kg for m in design.masses},
                       "mass_fractions": self.settings["mass_fractions"]},
            "options": self.comparison.options.to_dict(),
            "parameters": {"gamma": design.gamma, "members": members},
            **self.comparison.to_dict(),
            "start": {"objective": self.start.objective, "iso18571": {m: r.to_dict() for m, r in self.start.ratings.items()}},
            "search": {"evaluations": self.evaluations, "not_run": self.not_run,
                       "generations": len(self.generations), "search_objective": self.search_objective,
                       "popsize": self.settings["popsize"], "maxiter": self.settings["maxiter"],
                       "seed": self.settings["seed"], "fitted_lambdas": list(self.settings["members"]),
                       "fitted_lengths": list(self.settings["lengths"]),
                       "fitted_p": list(self.settings.get("p", ())),
                       "bounds_file": self.settings.get("bounds"), "objective": self.settings.get("objective"),
                       "topology": self.settings.get("topology"),
                       "speed_range_kmh": self.settings.get("speed_range_kmh"),
                       "range_checked": self.settings.get("range_checked"),
                       "parameters_per_dof": len(self.parameters) / sum(not m.at_barrier for m in design.masses),
                       "gamma_bounds": list(self.settings["gamma_bounds"]),
                       "length_bounds_m": {m: list(b) for m, b in self.settings["length_bounds"].items()}},
            "warnings": self.result.warnings,
            "result": self.result.to_dict(),
        }


def energy_returned(result):
    """Per member, the share of E0 it gave back for good: its largest work less its work at the end.

    A member that stores energy elastically and releases it (springing back) returns it to the masses as
    rebound; a member that crushes plastically keeps it. A mount that swings hands the same energy back
    and forth: counting every decrease of its work would count each swing again, so what it returned is
    taken net, from its largest work to its last (on the history's samples, every ``record_every``-th
    step; a member still swinging at the end is read where the window ends).

    Parameters
    ----------
    result : lms.CrashResult

    Returns
    -------
    pandas.Series
        Indexed by member id. [-]
    """
    h = result.to_pandas()
    out = {}
    for m in result.design.member_ids:
        work = h[f"work_{m}_J"].to_numpy()
        out[m] = float(max(0.0, work.max() - work[-1]) / result.e0_j)
    return pd.Series(out, name="returned_energy_fraction")


def topology_table(fits):
    """Fits side by side, so that a user sees whether a topology's extra members earn their keep.

    Parameters
    ----------
    fits : dict
        ``{label: FitResult}``, e.g. one per topology and test.

    Returns
    -------
    pandas.DataFrame
        One row per fit, indexed by label: ``test``, ``topology``, ``members``, ``parameters``,
        ``parameters_per_dof`` (fitted parameters per moving mass), ``objective`` (J),
        ``body_iso18571``, ``engine_iso18571`` (NaN without an engine channel), the simulated
        ``delta_v_mps``, ``dynamic_crush_m``, ``rebound_mps``, ``residual_crush_m`` (the
        permanent set, `permanent_set`; NaN without a residual crush to hold it to) with their
        ``*_measured`` beside, and ``targets_met`` ("k of n").
    """
    rows = {}
    for label, found in fits.items():
        c = found.comparison
        body = c.metrics["body"]
        terms = c.terms if c.terms is not None else pd.DataFrame()
        # beside the measured residual crush, the model's permanent set (None: no set yet at the run's end)
        residual, permanent = (terms.loc["residual_crush", ["measured", "simulated"]] if "residual_crush" in terms.index
                               else (np.nan, np.nan))
        targets = c.targets()
        dof = sum(not m.at_barrier for m in found.design.masses)
        rows[label] = {
            "test": found.test_number, "topology": found.settings.get("topology"),
            "members": len(found.design.members), "parameters": len(found.parameters),
            "parameters_per_dof": len(found.parameters) / dof, "objective": c.objective,
            "body_iso18571": c.ratings["body"].overall,
            "engine_iso18571": c.ratings["engine"].overall if "engine" in c.ratings else np.nan,
            "delta_v_mps": body["simulated"].delta_v_mps, "delta_v_mps_measured": body["measured"].delta_v_mps,
            "dynamic_crush_m": body["simulated"].dynamic_crush_m,
            "dynamic_crush_m_measured": body["measured"].dynamic_crush_m,
            "rebound_mps": body["simulated"].rebound_mps, "rebound_mps_measured": body["measured"].rebound_mps,
            "residual_crush_m": np.nan if permanent is None else float(permanent),
            "residual_crush_m_measured": float(residual),
            "targets_met": f"{sum(t['met'] for t in targets)} of {len(targets)}",
        }
    return pd.DataFrame.from_dict(rows, orient="index")


# -- the test's side ------------------------------------------------------------------------------

def load_test(test):
    """A `CrashTest`, or one read from an NHTSA folder (`lms.crashtests.read.read_nhtsa`)."""
    from .read import CrashTest, read_nhtsa

    if isinstance(test, CrashTest):
        return test
    if isinstance(test, (str, Path)):
        return read_nhtsa(test)
    raise TypeError(f"test = {test!r}: expected a CrashTest or the folder of an NHTSA test")


def measured_pulses(test, channels=None, cfc=CFC):
    """The measured deceleration pulse of each mass the test instruments.

    Parameters
    ----------
    test : lms.crashtests.read.CrashTest or str or Path
    channels : dict, optional
        ``{mass id: (channel description or curve, ...)}``: the channels averaged into that
        mass's pulse (default `CHANNELS`: body, engine).
    cfc : float
        Channel frequency class of the filter. [Hz]

    Returns
    -------
    pandas.DataFrame
        One column per mass, deceleration [g] (positive while slowing down), on ``t_s`` [s].

    Raises
    ------
    FitError
        If the test lacks a channel (or its file), naming the test, the mass and the channel.
    """
    test = load_test(test)
    channels = CHANNELS if channels is None else channels
    if not channels:
        raise FitError("channels: expected at least one mass with its channels")
    columns = {}
    for mass_id, keys in channels.items():
        keys = (keys,) if isinstance(keys, (str, int)) else tuple(keys)
        for key in keys:
            try:
                test.signal(key)
            except KeyError as error:
                text = error.args[0] if error.args else str(error)
                raise FitError(f"test {test.test_number} ({test.source}) lacks the channel {key!r} of the {mass_id} "
                               f"pulse the fit compares: {text}") from None
        try:
            columns[mass_id] = channel_pulse(test, *keys, cfc=cfc)
        except ValueError as error:
            raise FitError(f"test {test.test_number} ({test.source}), {mass_id} pulse: {error}") from None
    frame = pd.DataFrame(columns)
    frame.index.name = "t_s"
    return frame


def car_design(test, design=None, *, mass_fractions=None, masses=None, mode=FITTED_MODE):
    """A design for the tested car: masses from the test mass, V0 the test's impact speed.

    Parameters
    ----------
    test : lms.crashtests.read.CrashTest or str or Path
        Gives the test mass [kg] and the impact speed [m/s].
    design : lms.Design, optional
        Topology, clearances, envelope shapes, λ and γ to start from (default: the paper's car,
        normal mode).
    mass_fractions : dict, optional
        ``{mass id: share of the test mass}`` for every mass, summing to 1. Default: the start
        design's own shares (the paper's Table 3: 0.75, 0.17, 0.07, 0.01).
    masses : dict, optional
        ``{mass id: mass [kg]}`` for every mass, instead of fractions.
    mode : str
        The new design's mode label.

    Returns
    -------
    lms.Design
    """
    test = load_test(test)
    if design is None:
        from lms.model.dataset import load_dataset

        design = load_dataset().design("normal")
    if mass_fractions is not None and masses is not None:
        raise ValueError("give mass_fractions or masses, not both")
    speed, total = test.impact_speed_mps, test.test_mass_kg
    if speed is None or not speed > 0:
        raise FitError(f"test {test.test_number} ({test.source}) states no impact speed: the fit needs V0")
    ids = design.mass_ids
    if masses is None:
        if mass_fractions is None:
            mass_fractions = {m.id: m.mass_kg / design.total_mass_kg for m in design.masses}
        _covers(mass_fractions, ids, "mass_fractions")
        shares = [float(mass_fractions[i]) for i in ids]
        if not all(math.isfinite(s) and s > 0 for s in shares) or abs(sum(shares) - 1.0) > 1e-9:
            raise ValueError(f"mass_fractions = {dict(mass_fractions)!r}: expected positive shares summing to 1")
        if total is None or not total > 0:
            raise FitError(f"test {test.test_number} ({test.source}) states no test mass: give the masses in kg")
        kilograms = [s * total for s in shares]
    else:
        _covers(masses, ids, "masses")
        kilograms = [float(masses[i]) for i in ids]
    new = tuple(dataclasses.replace(m, mass_kg=kg) for m, kg in zip(design.masses, kilograms))
    return dataclasses.replace(design, masses=new, v0_mps=float(speed), mode=mode)


def _covers(mapping, ids, name):
    unknown = [k for k in mapping if k not in ids]
    missing = [i for i in ids if i not in mapping]
    if unknown or missing:
        raise KeyError(f"{name}: expected one value for each mass of the design ({', '.join(ids)}); "
                       + (f"unknown {', '.join(map(str, unknown))}" if unknown else f"missing {', '.join(missing)}"))


# -- the simulation's side ------------------------------------------------------------------------

def _window(window_s, options, measured):
    start, end = (0.0, None) if window_s is None else window_s
    end = options.t_end_s if end is None else end
    last = float(measured.index[-1])
    if not (0.0 <= start < end <= options.t_end_s + 1e-12 and end <= last + 1e-12):
        raise ValueError(f"window_s = ({start:g}, {end:g}) s: expected 0 <= start < end <= the crash's end "
                         f"({options.t_end_s:g} s) and the test's last sample ({last:g} s)")
    return float(start), float(end)


def _errors(simulated, measured_on_t, inside):
    """Per channel RMS(simulated - measured) / max |measured| over the samples `inside`; simulated (..., n)."""
    scale = np.max(np.abs(measured_on_t[inside]))
    diff = simulated[..., inside] - measured_on_t[inside]
    return np.sqrt(np.mean(diff * diff, axis=-1)) / scale


def _objective(errors, weights, violations, failed):
    """J from per-channel errors (n, channels), weights (channels,), violations (n, k) and failures (n,)."""
    w = np.asarray(weights, dtype=float)
    fit = (np.minimum(errors, CAP) * w).sum(axis=1) / w.sum()
    v = np.minimum(violations, _constraints.CAP).sum(axis=1)
    j = np.where(v > 0, CONSTRAINT_FLOOR + PENALTY * v + fit, fit)
    return np.where(failed | ~np.isfinite(j), NOT_RUN, j)


def measured_targets(test, measured, v0_mps, window_s):
    """What the whole-crash terms of the objective hold the fit to, measured.

    Parameters
    ----------
    test : lms.crashtests.read.CrashTest or None
        Supplies the residual crush at rest (its vehicle's damage profile), if it states one.
    measured : pandas.DataFrame
        `measured_pulses` (its ``body`` column gives ΔV, dynamic crush and rebound).
    v0_mps : float
        [m/s]
    window_s : (float, float)
        [s]

    Returns
    -------
    dict
        ``{term: value}``: ``dynamic_crush`` [m] and ``rebound`` [m/s] from the body pulse over
        the window (`lms.crashtests.pulse.pulse_metrics`), ``residual_crush`` [m] (the
        average of the test's damage profile DPD1-6) where the test has one.
    """
    out = {}
    if "body" in measured.columns:
        t = measured.index.to_numpy()
        seen = (t >= window_s[0] - 1e-12) & (t <= window_s[1] + 1e-12)
        m = pulse_metrics(t[seen], measured["body"].to_numpy()[seen], v0_mps, t0_s=window_s[0])
        out.update(dynamic_crush=m.dynamic_crush_m, rebound=m.rebound_mps)
    vehicle = getattr(test, "vehicle", None)
    residual = None if vehicle is None else vehicle.residual_crush_average_m
    if residual is not None and residual > 0:
        out["residual_crush"] = float(residual)
    return out


def _term_errors(simulated, targets, v0_mps):
    """Each whole-crash term's error: ΔV and rebound over V0, crush and residual crush relative."""
    out = {}
    for term, target in targets.items():
        scale = v0_mps if TERM_SCALES[term] == "v0" else target
        out[term] = np.abs(np.asarray(simulated[term], dtype=float) - target) / scale
    return out


def _simulated_terms(t, body_g, v0_mps, inside):
    """ΔV, crush and rebound of (rows, n) filtered body pulses over the window."""
    tt = t[inside]
    v, x = integrate(tt, body_g[:, inside] * STANDARD_GRAVITY, v0_mps)
    return {"delta_v": v0_mps - v.min(axis=1), "dynamic_crush": x.max(axis=1),
            "rebound": np.maximum(0.0, -v.min(axis=1))}


# The residual crush a test measures at rest is the front end's permanent set. In the model a one-way
# member keeps the deformation where its unloading force reaches zero (its set); the body's front is
# then as short as its longest chain of set members: its clearances closed (the bumper's travel does
# not come back) plus each member's set. Mounts (two-way) are taken to spring back.
def permanent_set(result):
    """The model's residual crush: the permanent set of the body's front end, and of each member.

    Parameters
    ----------
    result : lms.CrashResult

    Returns
    -------
    residual_m : float
        The largest, over the body's chains to the barrier (`lms.crashtests.bounds.chains`) whose one-way members
        all took load, of Σ (clearance + deformation at release); NaN if a member of such a chain is
        still loaded at the end of the run. [m]
    sets : dict
        ``{member: deformation at release}`` of each one-way member that took load (its first
        recorded deformation at zero force after its largest; NaN if still loaded at the end): the
        member's permanent set, to one record interval of its unloading. [m]
    """
    from .bounds import chains

    design, history = result.design, result.to_pandas()
    sets = {}
    for m in design.members:
        if m.two_way:
            continue
        d = history[f"deformation_{m.id}_m"].to_numpy()
        f = history[f"force_{m.id}_N"].to_numpy()
        peak = int(np.argmax(d))
        if not d[peak] > 0:
            continue  # never took load
        released = np.flatnonzero(f[peak:] == 0.0)
        sets[m.id] = float(d[peak + released[0]]) if released.size else float("nan")
    body = next((m.id for m in design.masses if not m.at_barrier), None)
    totals = []
    for chain in chains(design, body) if body is not None else ():
        one_way = [design.member(i) for i in chain if not design.member(i).two_way]
        if one_way and all(m.id in sets for m in one_way):
            totals.append(sum(m.clearance_m + sets[m.id] for m in one_way))
    return (max(totals) if totals else float("nan")), sets


# The fitted car keeps its load paths over the speeds it is asked to predict (issue 20): a member
# that first takes load, or bottoms out, inside that range makes the predictions jump there (a step
# of 16 % in peak at 37 km/h where the firewall first touched, 23 % at 65 km/h where the subframe's
# mounts bottomed, in the fit without this check). So at the range's lowest speed every plastic member
# is past its peak force (|δ|max / L >= p) and at its highest every member keeps its limits.
def range_violations(design, fields, gamma, options, speeds_kmh, plastic=None, max_crush_ratio=1.0,
                     beyond_length_max=0.01, high_for=None):
    """How far candidates break the load-path checks over a range of impact speeds.

    Parameters
    ----------
    design : lms.Design
        Topology, masses and V0 of the candidates (`lms.model.simulate.simulate_batch_fields`).
    fields : dict
        ``{field: (n, n_members) array}``, including ``p``.
    gamma : numpy.ndarray
        (n,) tolerance factors at the design's V0.
    options : lms.Options
    speeds_kmh : (float, float)
        Lowest and highest speed of the range; the members' forces are kept (`at_speed`). [km/h]
    plastic : sequence of str, optional
        The members that must be past their peak force at the lowest speed (default: the one-way
        ones; a fit passes those whose p its bounds hold, `lms.crashtests.bounds.Resolved.p`).
    max_crush_ratio, beyond_length_max : float
        The members' limits at the highest speed (`lms.model.constraints.member_violations`).
    high_for : callable, optional
        ``high_for(low_violations) -> (n,) bool``: the rows to run at the highest speed once the
        lowest is known (default all); the others count `lms.model.constraints.CAP` in each column there.

    Returns
    -------
    violations : numpy.ndarray
        (n, k): each plastic member's (p - |δ|max / L) / p at the lowest speed (0 if past its peak),
        then `lms.model.constraints.member_violations` at the highest.
    failed : numpy.ndarray
        (n,) bool: a run at either speed did not run or diverged.
    checks : list of (quantity, value, limit, sense)
        The first row's values, for `Comparison.constraints`.
    """
    from .read import KMH_PER_MPS
    from lms.model.simulate import simulate_batch_fields

    low, high = (float(v) for v in speeds_kmh)
    gamma = np.asarray(gamma, dtype=float)
    ids = design.member_ids
    crush = [j for j, m in enumerate(design.members) if (not m.two_way if plastic is None else m.id in plastic)]

    def run(speed, rows):
        v0 = speed / KMH_PER_MPS
        return simulate_batch_fields(dataclasses.replace(design, v0_mps=v0), {k: v[rows] for k, v in fields.items()},
                                     gamma[rows] * (design.v0_mps / v0) ** 2, (), options).to_pandas()

    everyone = np.arange(gamma.size)
    at_low = run(low, everyone)
    ratios_low = at_low[[f"max_crush_ratio_{m}" for m in ids]].to_numpy()[:, crush]
    p = np.asarray(fields["p"], dtype=float)[:, crush]
    engaged = np.maximum(0.0, p - ratios_low) / p
    failed = at_low["failed"].to_numpy().copy()
    rows = everyone if high_for is None else np.flatnonzero(high_for(engaged))
    top = np.full((gamma.size, len(ids) + 1), _constraints.CAP)
    checks = [(f"crush_ratio_at_{low:g}_kmh_{ids[j]}", float(ratios_low[0, i]), float(p[0, i]), ">=")
              for i, j in enumerate(crush)]
    if rows.size:
        at_high = run(high, rows)
        top[rows] = _constraints.member_violations(at_high, ids, max_crush_ratio, beyond_length_max)
        failed[rows] |= at_high["failed"].to_numpy()
        if rows[0] == 0:
            checks += [(f"crush_ratio_at_{high:g}_kmh_{m}", float(at_high[f"max_crush_ratio_{m}"].iloc[0]),
                        max_crush_ratio, "<=") for m in ids]
            checks.append((f"beyond_length_energy_fraction_at_{high:g}_kmh",
                           float(at_high["beyond_length_energy_fraction"].iloc[0]), beyond_length_max, "<="))
    return np.hstack([engaged, top]), failed, checks


def compare(design, measured, options=None, *, weights=None, window_s=None, cfc=CFC, max_crush_ratio=1.0,
            beyond_length_max=0.01, objective="whole", test=None, bounds=None, speed_range_kmh=None):
    """Simulate a design and hold it against a test: its pulses, ΔV, crush, rebound and residual crush.

    Parameters
    ----------
    design : lms.Design
    measured : pandas.DataFrame or lms.crashtests.read.CrashTest or str or Path
        `measured_pulses` (or a test, whose default channels are used).
    options : lms.Options, optional
        Their step rule followed (`lms.Options.step`, `lms.model.simulate.resolve_step`): by default
        refined to the step the design's laws allow.
    weights : dict, optional
        ``{term: weight}`` of the objective (default: the `objective`'s, `OBJECTIVES`, for the
        terms the test measures).
    window_s : (float, float or None), optional
        Interval of evaluation (default: 0 to the crash's end). [s]
    cfc : float
        Filter of the simulated pulses (as the measured ones). [Hz]
    max_crush_ratio, beyond_length_max : float
        The members' limits (see `lms.model.constraints.member_violations`).
    objective : {"whole", "pulses"}
        Which terms J holds (`OBJECTIVES`).
    test : lms.crashtests.read.CrashTest, optional
        Supplies the residual crush (its vehicle) when `measured` is a frame.
    bounds : lms.crashtests.bounds.Resolved, optional
        Reported with the design (each bound and whether it is active).
    speed_range_kmh : (float, float), optional
        Also hold the load paths over this range (`range_violations`). [km/h]

    Returns
    -------
    Comparison
    """
    from .rating import iso18571
    from lms.model.simulate import resolve_step, simulate

    if not isinstance(measured, pd.DataFrame):
        test = load_test(measured) if test is None else test
        measured = measured_pulses(test, cfc=cfc)
    masses = list(measured.columns)
    options = resolve_step(design, Options() if options is None else options)
    window = _window(window_s, options, measured)
    targets = measured_targets(test, measured, design.v0_mps, window) if objective == "whole" else {}
    weights = _weights(weights, masses + list(targets), objective)
    result = simulate(design, options)
    simulated = simulated_pulses(result, masses, cfc)
    t = simulated.index.to_numpy()
    inside = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    t_measured = measured.index.to_numpy()
    pulses = {"t_s": t}
    errors, ratings, metrics = {}, {}, {}
    for mass in masses:
        on_t = np.interp(t, t_measured, measured[mass].to_numpy())
        sim = simulated[mass].to_numpy()
        pulses[f"measured_{mass}_g"] = on_t
        pulses[f"simulated_{mass}_g"] = sim
        errors[mass] = float(_errors(sim, on_t, inside))
        # a step a law made finer need not land on t_end: the last record may fall a step short of it
        ratings[mass] = iso18571(t_measured, measured[mass].to_numpy(), sim, comparison_t_s=t,
                                 t_start_s=window[0], t_end_s=min(window[1], float(t[-1])))
        seen = (t_measured >= window[0] - 1e-12) & (t_measured <= window[1] + 1e-12)
        metrics[mass] = {
            "measured": pulse_metrics(t_measured[seen], measured[mass].to_numpy()[seen], design.v0_mps,
                                      t0_s=window[0]),
            "simulated": pulse_metrics(t[inside], sim[inside], design.v0_mps, t0_s=window[0]),
        }
    body_terms = {}
    if "body" in masses:
        body_terms = {k: float(v[0]) for k, v in
                      _simulated_terms(t, simulated["body"].to_numpy()[None, :], design.v0_mps, inside).items()}
        body_terms["residual_crush"] = permanent_set(result)[0]
    term_errors = {k: float(v) for k, v in _term_errors(body_terms, targets, design.v0_mps).items()}
    errors.update(term_errors)
    frame = pd.DataFrame({"max_crush_ratio_" + m: [float(r)] for m, r in zip(design.member_ids,
                                                                             result.max_crush_ratios)})
    frame["beyond_length_energy_fraction"] = result.beyond_length_energy_fraction
    violations = _constraints.member_violations(frame, design.member_ids, max_crush_ratio, beyond_length_max)
    checks = []
    if bounds is not None:  # the search's own check: fitted clearances and lengths that overfill a chain's room
        excess = bounds.path_excess(design, np.array([[m.crush_length_m for m in design.members]]),
                                    np.array([[m.clearance_m for m in design.members]]))
        violations = np.hstack([violations, excess[:, None]])
        checks.append(("path_excess", float(excess[0]), 0.0, "<="))
    if speed_range_kmh is not None:
        from lms.model.tables import MEMBER_FIELDS

        one = {f: np.array([[getattr(m, f) for m in design.members]], dtype=float) for f in MEMBER_FIELDS}
        plastic = None if bounds is None else list(bounds.p)
        # under the search's step rule (flag), so that J here is the J the search ranked
        flagged = dataclasses.replace(options, step="flag")
        over, _, range_checks = range_violations(design, one, np.array([design.gamma]), flagged, speed_range_kmh,
                                                 plastic, max_crush_ratio, beyond_length_max)
        violations = np.hstack([violations, over])
        checks += range_checks  # after path_excess, as the columns of `violations` run
    order = list(weights)
    J = float(_objective(np.array([[errors[k] for k in order]]), [weights[k] for k in order], violations,
                         np.array([False]))[0])
    constraints = pd.DataFrame(
        [(f"max_crush_ratio_{m}", float(r), max_crush_ratio, "<=")
         for m, r in zip(design.member_ids, result.max_crush_ratios)]
        + [("beyond_length_energy_fraction", result.beyond_length_energy_fraction, beyond_length_max, "<=")] + checks,
        columns=["quantity", "value", "limit", "sense"])
    constraints["met"] = np.where(constraints["sense"] == "<=", constraints["value"] <= constraints["limit"],
                                  constraints["value"] >= constraints["limit"])
    rows = [(m, None, None, errors[m], weights.get(m, 0.0)) for m in masses]
    rows += [(k, targets[k], body_terms[k], errors[k], weights.get(k, 0.0)) for k in targets]
    terms = pd.DataFrame(rows, columns=["term", "measured", "simulated", "error", "weight"]).set_index("term")
    bound_table = None if bounds is None else bounds.to_pandas(design)
    sprung = None
    if "residual_crush" in targets and "body" in metrics:
        body = metrics["body"]["measured"]
        # a pulse that has not separated within the window, or a residual above its crush, has no split to state
        if body.separation_time_s is not None and targets["residual_crush"] <= body.dynamic_crush_m:
            sprung = springback(body, targets["residual_crush"])
    return Comparison(design, options, result, pd.DataFrame(pulses), window, errors, weights, J, ratings,
                      metrics, constraints, terms, bound_table, objective, sprung)


def _weights(weights, terms, objective="whole"):
    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    default = OBJECTIVES[objective]
    if weights is None:
        weights = {k: default[k] for k in terms if k in default}
    weights = dict(weights)
    unknown = [k for k in weights if k not in terms]
    if unknown:
        raise KeyError(f"weights: {', '.join(map(str, unknown))} not among the terms this test measures "
                       f"({', '.join(terms)})")
    if not all(isinstance(w, (int, float)) and math.isfinite(w) and w >= 0 for w in weights.values()) \
            or sum(weights.values()) <= 0:
        raise ValueError(f"weights = {weights!r}: expected finite weights >= 0, not all 0")
    return {k: float(weights[k]) for k in terms if k in weights}


def read_fit_bounds(bounds="physical", topology=DEFAULT_TOPOLOGY):
    """The bounds of a fit: ``"physical"`` (``data/fit/bounds.csv`` with the rows of the topology folder's
    own ``bounds.csv`` added, `lms.crashtests.bounds.for_topology`), ``"legacy"`` or a bounds CSV (`lms.crashtests.bounds.read_bounds`)."""
    from . import bounds as _bounds_module

    if str(bounds) == "physical" and topology is not None:
        return _bounds_module.for_topology(topology_folder(topology))
    return _bounds_module.read_bounds(bounds)


def topology_folder(topology):
    """The dataset folder of a named topology (`TOPOLOGIES`) or of a folder given as such."""
    if isinstance(topology, str) and topology in TOPOLOGIES:
        return TOPOLOGIES[topology][0]
    return Path(topology)


def start_design(topology=DEFAULT_TOPOLOGY):
    """The start design of a fit: a named topology (`TOPOLOGIES`) or a dataset folder (its first mode).

    Parameters
    ----------
    topology : str or Path or lms.Design

    Returns
    -------
    lms.Design
    """
    from lms.model.dataset import load_dataset
    from lms.model.design import Design

    if isinstance(topology, Design):
        return topology
    if isinstance(topology, str) and topology in TOPOLOGIES:
        folder, mode = TOPOLOGIES[topology]
        return load_dataset(folder).design(mode)
    folder = Path(topology)
    if not folder.is_dir():
        raise FitError(f"topology = {str(topology)!r}: expected one of {', '.join(TOPOLOGIES)} or a dataset folder")
    dataset = load_dataset(folder)
    return dataset.design(dataset.modes[0])


# -- the search -----------------------------------------------------------------------------------

def fit_test(test, design=None, *, topology=None, bounds="physical", objective="whole", options=None,
             channels=None, weights=None, mass_fractions=None, masses=None, members=None, lengths=None,
             window_s=None, cfc=CFC, max_crush_ratio=1.0, beyond_length_max=0.01,
             speed_range_kmh=PREDICTION_RANGE_KMH[:2], popsize=POPSIZE, maxiter=MAXITER, seed=0, progress=None):
    """Fit a design's members to a crash test by differential evolution (module docstring).

    Parameters
    ----------
    test : lms.crashtests.read.CrashTest or str or Path
        The test, or its NHTSA folder.
    design : lms.Design, optional
        Start design; default: the `topology`'s. Its masses are scaled to the test
        (`car_design`) and its V0 set to the test's.
    topology : str or Path, optional
        A name of `TOPOLOGIES` (``"paper"``, ``"fwd-transverse"``) or a dataset folder (default
        `DEFAULT_TOPOLOGY`); not with `design`.
    bounds : str or Path or lms.crashtests.bounds.Bounds
        ``"physical"`` (``data/fit/bounds.csv``), ``"legacy"`` (the fit before physical bounds:
        lengths 0.05-1.5 m, p as the start design's, no room limits) or a bounds CSV
        (`lms.crashtests.bounds`).
    objective : {"whole", "pulses"}
        ``"whole"``: the pulses, ΔV, dynamic crush, rebound and residual crush; ``"pulses"``:
        the body and engine pulses alone (the fit before issue 20). Weights: `OBJECTIVES`.
    options : lms.Options, optional
        Laws and integration of every run (default `FIT_OPTIONS`: elastic unloading, 150 ms).
    channels : dict, optional
        ``{mass id: channels}`` (default `CHANNELS`: body and engine, those the test has; a pulse
        file's one channel for the body).
    weights : dict, optional
        ``{term: weight}`` overriding the objective's.
    mass_fractions, masses : dict, optional
        See `car_design`.
    members : sequence of str, optional
        Members whose λ is fitted (default: all); the others keep theirs.
    lengths : sequence of str, optional
        Members whose crush length is fitted (default: those the bounds give a range; ``()``
        for none).
    window_s : (float, float or None), optional
        Interval of evaluation (default: 0 to the crash's end). [s]
    cfc : float
        CFC of the filters. [Hz]
    max_crush_ratio, beyond_length_max : float
        The members' limits: largest |δ| / L, largest share of E0 beyond the crush lengths.
    speed_range_kmh : (float, float) or None
        Speeds the fitted car must carry its load paths over, as constraints (`range_violations`):
        at the lowest every crush member past its peak force, at the highest every member inside
        its limits; default `PREDICTION_RANGE_KMH`'s, so that `predict` over it does not jump.
        ``None``: the test's speed alone. [km/h]
    popsize, maxiter, seed : int
        Differential evolution: population per parameter, generations, random seed.
    progress : callable, optional
        Called as ``progress(generation, best_objective, evaluations)`` after each generation.

    Returns
    -------
    FitResult

    Raises
    ------
    FitError
        If the test lacks a channel, its impact speed or its mass.
    lms.crashtests.read.CrashTestError
        If the test folder is missing or malformed.
    lms.model.dataset.ProblemsError
        If the bounds file is malformed or its rows do not fit the design.
    """
    from scipy.optimize import differential_evolution

    from . import bounds as _bounds_module
    from lms.model.simulate import simulate_batch_fields
    from lms.model.tables import MEMBER_FIELDS

    started = time.perf_counter()
    if design is not None and topology is not None:
        raise ValueError("give a start design or a topology, not both")
    topology = DEFAULT_TOPOLOGY if design is None and topology is None else topology
    test = load_test(test)
    options = FIT_OPTIONS if options is None else options
    # the search runs its candidates at the options' step and counts one too strong for it as not run
    search_options = dataclasses.replace(options, step="flag")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    if channels is None:
        channels = {m: keys for m, keys in CHANNELS.items() if _has_channels(test, keys)}
        if "body" not in channels and _has_channels(test, (PULSE_CHANNEL,)):  # a pulse file (`read_pulse`)
            channels = {"body": (PULSE_CHANNEL,)}
        if "body" not in channels:
            channels = {"body": CHANNELS["body"]}  # measured_pulses names what is missing
    measured = measured_pulses(test, channels, cfc)
    start = car_design(test, start_design(topology) if design is None else design, mass_fractions=mass_fractions,
                       masses=masses)
    masses_measured = list(measured.columns)
    for mass_id in masses_measured:
        if mass_id not in start.mass_ids or start.mass(mass_id).at_barrier:
            raise FitError(f"channels: {mass_id!r} is not a moving mass of the design "
                           f"(moving: {', '.join(m.id for m in start.masses if not m.at_barrier)})")
    window = _window(window_s, options, measured)
    targets = measured_targets(test, measured, start.v0_mps, window) if objective == "whole" else {}
    weights = _weights(weights, masses_measured + list(targets), objective)
    terms = list(weights)
    if not isinstance(bounds, _bounds_module.Bounds):
        bounds = read_fit_bounds(bounds, topology if design is None else None)
    resolved = bounds.resolve(start, getattr(test, "vehicle", None))
    members = list(start.member_ids if members is None else members)
    lengths = [m for m in start.member_ids if m in resolved.lengths] if lengths is None else list(lengths)
    for member in members + lengths:
        start.member(member)  # KeyError naming the valid ids
    missing = [m for m in lengths if m not in resolved.lengths]
    if missing:
        raise FitError(f"lengths: {', '.join(missing)} have no crush_length_m range in {bounds.source}")
    if not members:
        raise ValueError("members: expected at least one member whose λ to fit")
    if len(set(members)) != len(members) or len(set(lengths)) != len(lengths):
        raise ValueError("members and lengths: expected each member once")
    fixed = sum(m.energy_index for m in start.members if m.id not in members)
    share = 1.0 - fixed
    if not share > 0:
        raise ValueError(f"the members not fitted hold Σλ = {fixed:g}: nothing is left for the fitted ones")
    for name, value in (("popsize", popsize), ("maxiter", maxiter), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < (0 if name == "seed" else 1):
            raise ValueError(f"{name} = {value!r}: expected an integer >= {0 if name == 'seed' else 1}")
    if speed_range_kmh is not None:
        low, high = (list(speed_range_kmh) + [None, None])[:2] if len(speed_range_kmh) == 2 else (None, None)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in (low, high)) or not low < high:
            raise ValueError(f"speed_range_kmh = {speed_range_kmh!r}: expected two speeds 0 < low < high [km/h]")
    gamma_bounds = resolved.gamma[:2]
    per_length = {m: resolved.lengths[m][:2] for m in lengths}
    p_fixed = {m: b[0] for m, b in resolved.p.items() if b[0] == b[1]}
    p_fitted = [m for m in start.member_ids if m in resolved.p and m not in p_fixed]
    gaps = [m for m in start.member_ids if m in resolved.clearances]
    # the envelope's q keeps its place after the peak (a blank q, q = p, follows p)
    q_follows = {m.id for m in start.members if m.q == m.p}

    n_lambda = len(members)
    n_x = n_lambda + 1 + len(lengths) + len(p_fitted) + len(gaps)
    ids = start.member_ids
    columns = [[ids.index(m) for m in group] for group in (members, lengths, p_fitted, gaps)]
    base = {f: np.array([getattr(m, f) for m in start.members], dtype=float) for f in MEMBER_FIELDS}
    follows = np.array([m in q_follows for m in ids])
    may_shorten = np.array([m in lengths for m in ids])
    fixed_p = [(ids.index(m), value) for m, value in p_fixed.items()]

    def fields_for(x):
        """The candidates' member fields (n, n_members) and γ (n,) from the search's x (n_x, n)."""
        X = np.asarray(x, dtype=float).reshape(n_x, -1).T
        n = X.shape[0]
        f = {name: np.tile(values, (n, 1)) for name, values in base.items()}
        u = X[:, :n_lambda]
        total = u.sum(axis=1, keepdims=True)
        lam = share * np.where(total > 0, u / np.where(total > 0, total, 1.0), 1.0 / n_lambda)
        f["energy_index"][:, columns[0]] = np.minimum(1.0, lam)
        gamma = X[:, n_lambda].copy()
        k = n_lambda + 1
        f["crush_length_m"][:, columns[1]] = X[:, k:k + len(lengths)]
        k += len(lengths)
        for j, value in fixed_p:
            f["p"][:, j] = value
        f["p"][:, columns[2]] = X[:, k:k + len(p_fitted)]
        k += len(p_fitted)
        f["clearance_m"][:, columns[3]] = X[:, k:]
        # the envelope's q keeps its place after the peak (a blank q, q = p, follows p)
        f["q"] = np.where(follows, f["p"], np.maximum(f["q"], f["p"]))
        f["crush_length_m"] = resolved.fit_path_arrays(start, f["crush_length_m"], f["clearance_m"], may_shorten)
        return f, gamma

    def design_of(f, gamma, row):
        new = tuple(dataclasses.replace(m, **{name: float(f[name][row, j]) for name in MEMBER_FIELDS})
                    for j, m in enumerate(start.members))
        return dataclasses.replace(start, members=new, gamma=float(gamma[row]))

    t_measured = measured.index.to_numpy()
    # columns of `range_violations`: the plastic members at the lowest speed, every member and the share
    # of E0 beyond the lengths at the highest
    n_range = len([m for m in start.member_ids if m in resolved.p]) + len(start.member_ids) + 1
    counter = {"evaluations": 0, "not_run": 0, "range_checked": 0}
    reference = {}

    def cost(x):
        fields, gamma = fields_for(x)
        counter["evaluations"] += len(gamma)
        batch = simulate_batch_fields(start, fields, gamma, masses_measured, search_options)
        summary, t, acc = batch.to_pandas(), batch.t_s, batch.accelerations
        if "inside" not in reference:
            reference["inside"] = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
            reference["measured"] = {m: np.interp(t, t_measured, measured[m].to_numpy()) for m in masses_measured}
        failed = summary["failed"].to_numpy()
        counter["not_run"] += int(failed.sum())
        errors = {}
        pulses = {}
        for mass in masses_measured:
            a = np.where(failed[:, None], 0.0, acc[mass])
            pulses[mass] = filtered_decel(t, a, cfc)
            errors[mass] = _errors(pulses[mass], reference["measured"][mass], reference["inside"])
        if targets:  # the terms of J (the residual crush is a target only: OBJECTIVES)
            errors.update(_term_errors(_simulated_terms(t, pulses["body"], start.v0_mps, reference["inside"]),
                                       {k: v for k, v in targets.items() if k in weights}, start.v0_mps))
        matrix = np.stack([errors[k] for k in terms], axis=1)
        violations = _constraints.member_violations(summary, start.member_ids, max_crush_ratio, beyond_length_max)
        excess = resolved.path_excess(start, fields["crush_length_m"], fields["clearance_m"])[:, None]
        violations = np.nan_to_num(np.hstack([violations, excess]))
        if speed_range_kmh is not None:
            # only candidates that keep their limits at the test's speed are run over the range; the others
            # count as breaking every check there as far as a check counts, so keeping the limits at the
            # test's speed comes first and a candidate cannot dodge the range by breaking them
            keep = ~failed & (violations.sum(axis=1) == 0)
            # A trial competes with the population member in its column (differential evolution's
            # greedy selection) and the range can only raise its J: one whose J at the test's speed is
            # already above that member's loses either way, so its range runs are skipped (it keeps the
            # capped value, losing as it would have). The search is the same; about half the runs go.
            rivals = reference.get("rivals")
            high_for = None
            if SKIP_LOSERS and rivals is not None and rivals.shape == gamma.shape:
                at_test = _objective(matrix, [weights[k] for k in terms], violations, failed)
                keep &= at_test <= rivals
                # likewise at the highest speed: a trial that breaks a check at the lowest is above
                # CONSTRAINT_FLOOR, so it loses to a rival that keeps them all whatever the highest gives
                beaten = rivals[keep] < CONSTRAINT_FLOOR
                high_for = lambda low: ~beaten | (low.sum(axis=1) == 0)  # noqa: E731
            counter["range_checked"] += int(keep.sum())
            over = np.full((len(gamma), n_range), _constraints.CAP)
            if keep.any():
                rows = np.flatnonzero(keep)
                over[rows], failed_over, _ = range_violations(
                    start, {k: v[rows] for k, v in fields.items()}, gamma[rows], search_options, speed_range_kmh,
                    list(resolved.p), max_crush_ratio, beyond_length_max, high_for)
                failed = failed.copy()
                failed[rows] |= failed_over
            violations = np.hstack([violations, np.nan_to_num(over)])
        return _objective(matrix, [weights[k] for k in terms], violations, failed)

    generations = []

    def callback(intermediate_result):
        # the population's J after this generation, slot by slot: the rivals of the next generation's trials
        energies = getattr(intermediate_result, "population_energies", None)
        reference["rivals"] = None if energies is None else np.array(energies, dtype=float)
        generations.append({"generation": len(generations) + 1, "best_objective": float(intermediate_result.fun),
                            "evaluations": counter["evaluations"], "elapsed_s": time.perf_counter() - started})
        if progress is not None:
            progress(len(generations), float(intermediate_result.fun), counter["evaluations"])

    lam0 = np.array([start.member(m).energy_index for m in members])
    x0 = np.concatenate([lam0 if lam0.sum() > 0 else np.ones(n_lambda), [np.clip(start.gamma, *gamma_bounds)],
                         [np.clip(start.member(m).crush_length_m, *per_length[m]) for m in lengths],
                         [np.clip(start.member(m).p, *resolved.p[m][:2]) for m in p_fitted],
                         [np.clip(start.member(m).clearance_m, *resolved.clearances[m][:2]) for m in gaps]])
    x_bounds = ([(0.0, 1.0)] * n_lambda + [gamma_bounds] + [per_length[m] for m in lengths]
                + [resolved.p[m][:2] for m in p_fitted] + [resolved.clearances[m][:2] for m in gaps])
    # tol = atol = 0: run every generation asked for. scipy's relative test (spread of J under 1 % of its
    # mean) would stop a population that is all above CONSTRAINT_FLOOR (J ~ 100-200) as "converged"
    found = differential_evolution(cost, x_bounds, popsize=popsize, maxiter=maxiter, rng=seed, x0=x0, tol=0.0,
                                   atol=0.0, vectorized=True, updating="deferred", polish=False, callback=callback)
    fields, gamma = fields_for(found.x[:, None])
    best = design_of(fields, gamma, 0)
    common = dict(weights=weights, window_s=window, cfc=cfc, max_crush_ratio=max_crush_ratio,
                  beyond_length_max=beyond_length_max, objective=objective, test=test, bounds=resolved,
                  speed_range_kmh=speed_range_kmh)
    fitted = compare(best, measured, options, **common)
    initial = compare(start, measured, options, **common)
    rows = [("lambda", m, start.member(m).energy_index, best.member(m).energy_index, 0.0, 1.0) for m in members]
    rows.append(("gamma", "", start.gamma, best.gamma, *gamma_bounds))
    rows += [("crush_length_m", m, start.member(m).crush_length_m, best.member(m).crush_length_m, *per_length[m])
             for m in lengths]
    rows += [("p", m, start.member(m).p, best.member(m).p, *resolved.p[m][:2]) for m in p_fitted]
    rows += [("clearance_m", m, start.member(m).clearance_m, best.member(m).clearance_m, *resolved.clearances[m][:2])
             for m in gaps]
    parameters = pd.DataFrame(rows, columns=["parameter", "member", "start", "fitted", "low", "high"])
    settings = {"popsize": int(popsize), "maxiter": int(maxiter), "seed": int(seed), "members": tuple(members),
                "lengths": tuple(lengths), "p": tuple(p_fitted), "clearances": tuple(gaps), "gamma_bounds": gamma_bounds,
                "length_bounds": per_length, "bounds": bounds.source, "objective": objective,
                "topology": str(topology) if design is None else "given design",
                "channels": {m: tuple(channels[m]) for m in masses_measured},
                "cfc": cfc, "speed_range_kmh": None if speed_range_kmh is None else list(speed_range_kmh),
                "range_checked": counter["range_checked"],
                "mass_fractions": {m.id: m.mass_kg / start.total_mass_kg for m in start.masses},
                "targets": dict(targets)}
    info = {"number": test.test_number, "title": test.title, "impact_speed_kmh": test.impact_speed_kmh,
            "impact_speed_mps": test.impact_speed_mps, "test_mass_kg": test.test_mass_kg}
    vehicle = getattr(test, "vehicle", None)
    if vehicle is not None:
        info["vehicle"] = vehicle.to_dict()
    if "PULSE" in (test.metadata or {}):  # a pulse file: how its units and sign were read, to be seen with the fit
        info["pulse"] = dict(test.metadata["PULSE"])
    return FitResult(test.test_number, test.source, info, fitted, initial, parameters, pd.DataFrame(generations),
                     counter["evaluations"], counter["not_run"], float(found.fun), settings,
                     time.perf_counter() - started)


def _has_channels(test, keys):
    try:
        for key in keys:
            test.signal(key)
    except KeyError:
        return False
    return True


# -- output ---------------------------------------------------------------------------------------

FIT_FILES = ("fit.json", "pulses.csv", "overlay.png")


def write_fit(folder, fit, figures=None):
    """Write a fit: the fitted dataset (its mode `FITTED_MODE`), ``fit.json``, ``pulses.csv`` and figures.

    ``lms run --dataset FOLDER --mode fitted`` (with the fit's options) runs the fitted car.

    Parameters
    ----------
    folder : path
    fit : FitResult
    figures : dict, optional
        ``{file name: matplotlib Figure}`` saved as PNG beside it (``lms fit --out`` gives
        ``{"overlay.png": lms.views.plots.fit_overlays(...)}``).

    Returns
    -------
    list of Path
        Every file written.
    """
    from lms import jsonout
    from lms.model.dataset import COLUMNS, write_design
    from lms.files import write_atomic

    folder = Path(folder)
    text = jsonout.dumps(fit.to_dict(), indent=2) + "\n"  # refuses non-finite numbers before anything is written
    write_design(folder, fit.design)
    written = [folder / name for name in COLUMNS]
    written.append(write_atomic(folder / "fit.json", lambda tmp: Path(tmp).write_text(text, encoding="utf-8")))
    written.append(write_atomic(folder / "pulses.csv",
                                lambda tmp: fit.comparison.pulses.to_csv(tmp, index=False)))
    for name, figure in (figures or {}).items():
        written.append(write_atomic(folder / name, lambda tmp, f=figure: f.savefig(tmp, format="png", dpi=120)))
    return written


# -- what limits a fit ----------------------------------------------------------------------------

# What each ISO/TS 18571 sub-score measures, for the sentences of `limitations`.
SUBSCORES = {
    "corridor": "how much of the curve stays inside corridors around the measured one (inner ±5 %, outer ±50 % "
                "of its largest value)",
    "phase": "the time shift that best aligns the two curves",
    "magnitude": "the amplitude error once the curves are aligned in time (dynamic time warping)",
    "slope": "the agreement of the curves' derivatives, so ripple in one that the other lacks costs it",
}
NEAR_BOUND = 0.01  # a parameter within 1 % of its range from a bound is "at" it
NEAR_LENGTH = 0.9  # a member crushed past 90 % of its length is close to its limit


def room_left(summary):
    """How much room a fitted car's chains to the body leave each mass they pass, where the bounds
    give the mass no depth (``depth_m``): the model's masses are points.

    Parameters
    ----------
    summary : dict
        `FitResult.to_dict` (or its ``fit.json``), whose ``bounds`` rows carry ``through`` and
        ``behind`` (`lms.crashtests.bounds.Resolved.to_pandas`).

    Returns
    -------
    dict
        ``{mass: (room [m], bounds row)}``: the room of the chain with the least to spare. A chain
        behind the mass (between its front and the end of the body's room) is preferred to a whole
        chain through it, whose room also holds the members ahead of the mass.
    """
    rows = [b for b in summary.get("bounds", ()) if b["parameter"] == "path_length_m"
            and b.get("value") is not None and b["applies_to"].startswith("body:")]
    depths = {b["applies_to"] for b in summary.get("bounds", ()) if b["parameter"] == "depth_m"}
    found = {}
    for behind in (False, True):  # the rows behind a mass replace the whole chains through it
        best = {}
        for b in (b for b in rows if bool(b.get("behind")) == behind):
            for mass in [b["behind"]] if behind else [m for m in (b.get("through") or "").split(", ") if m]:
                room = b["high"] - b["value"]
                if mass not in depths and (mass not in best or room < best[mass][0]):
                    best[mass] = (room, b)
        found.update(best)
    return found


def flat_peak(predictions):
    """Whether predicted peaks (``peak_g`` of `lms.crashtests.predict.predict`) lie within `FLAT_PEAK`
    of each other over their speeds."""
    return bool(predictions["peak_g"].max() <= (1 + FLAT_PEAK) * predictions["peak_g"].min())


def rigid_links(members):
    """The mounts of a fitted car that hardly move: ``{member: (largest deflection [m], stiffness
    [N/m], largest force [N])}`` of the two-way members that absorb under `RIGID_ENERGY_FRACTION`
    of E0 and deflect under `RIGID_DEFLECTION_M` (``members``: ``parameters.members`` of a fit's
    summary). The force is the elastic line's at the largest deflection, at most the peak force."""
    out = {}
    for m, v in members.items():
        deflection = v["max_crush_ratio"] * v["crush_length_m"]
        if v.get("two_way") and v["energy_fraction"] < RIGID_ENERGY_FRACTION and deflection < RIGID_DEFLECTION_M:
            stiffness = v["peak_force_N"] / v["elastic_range_m"]
            out[m] = (deflection, stiffness, min(stiffness * deflection, v["peak_force_N"]))
    return out


def limitations(summary):
    """What a fit reaches and what limits it, in sentences drawn from its numbers.

    Parameters
    ----------
    summary : dict
        `FitResult.summary` (or the ``fit.json`` written from it), optionally with
        ``predictions`` (`records` of `FitResult.predictions`).

    Returns
    -------
    list of str
    """
    out = []
    ratings, metrics = summary["iso18571"], summary["metrics"]
    body = ratings.get("body")
    if body is not None:
        verdict = "above" if body["overall"] > 0.8 else "not above"
        out.append(f"The fitted body pulse rates {body['overall']:.3f} ({body['grade']}) on ISO 18571, {verdict} "
                   "0.8 (\"good\").")
    for mass, rating in ratings.items():
        weakest = min(SUBSCORES, key=lambda k: rating[k])
        measured, simulated = metrics[mass]["measured"], metrics[mass]["simulated"]
        change = 100 * (simulated["peak_g"] / measured["peak_g"] - 1)
        out.append(f"{mass.capitalize()}: its weakest sub-score is {weakest} ({rating[weakest]:.3f}; "
                   f"{SUBSCORES[weakest]}); the simulated peak is {simulated['peak_g']:.1f} g at "
                   f"{1000 * simulated['peak_time_s']:.1f} ms against {measured['peak_g']:.1f} g at "
                   f"{1000 * measured['peak_time_s']:.1f} ms ({change:+.0f} %).")
    missed = [t for t in summary.get("targets", ()) if not t["met"]]
    if summary.get("targets"):
        out.append("Targets: " + "; ".join(
            f"{t['target']}: {'met' if t['met'] else 'MISSED'}"
            + ("" if t.get("measured") is None else f" (not reached within the run, against {t['measured']:.3f})"
               if t["simulated"] is None else f" ({t['simulated']:.3f} against {t['measured']:.3f})")
            for t in summary["targets"]) + ".")
    if any(t["target"].startswith("residual") for t in missed):
        sep = metrics.get("body", {}).get("measured", {}).get("separation_crush_m")
        vehicle = summary.get("test", {}).get("vehicle") or {}
        simulated = next(t["simulated"] for t in missed if t["target"].startswith("residual"))
        if simulated is None:
            out.append("The residual-crush target is not judged: a member of the body's chains still carries load "
                       "when the run ends, so the car has no permanent set yet (a longer t_end would give it).")
    if any(t["target"].startswith("residual") and t["simulated"] is not None for t in missed):
        said = ("The residual-crush target holds the model's permanent set (`permanent_set`: along the body's longest "
                f"chain of set members, its clearances closed plus its members' set, {simulated:.3f} m) to the "
                "average of the six-point damage profile across the front (DPD1-6), which is smallest at the corners "
                "(the lumped model has one axis). It is a target, not a term of J.")
        sprung = summary.get("springback")
        model_sep = metrics.get("body", {}).get("simulated", {}).get("separation_crush_m")
        if sprung is not None:
            said += (f" The test's pulse says why the model cannot reach it: its body reaches its rebound speed at "
                     f"{sprung['separation_crush_m']:.3f} m of crush"
                     + ("" if model_sep is None else f" (the fitted car's at {model_sep:.3f} m)")
                     + f", already {100 * (sprung['separation_over_residual'] - 1):.0f} % above the residual crush "
                     f"({100 * TARGETS['residual_crush_relative']:.0f} % allowed), so the last "
                     f"{sprung['after_separation_m']:.3f} m of its springback came after that, where the body's "
                     "displacement no longer measures the crush. The model's members keep their set once they "
                     f"release (its permanent set, {simulated:.3f} m, is "
                     + ("" if model_sep is None else "above " if simulated >= model_sep else "below ")
                     + ("its separation crush" if model_sep is not None else "what it is")
                     + "); a law springing the front end back after separation would be fitted to the residual crush "
                     "alone.")
        extra = []
        if vehicle.get("length_change_m"):
            shrank = vehicle["length_change_m"]
            extra.append(f"the car's overall length at the centreline shrank by {shrank:.3f} m (BX1 - AX1: the model "
                         f"is {100 * (simulated / shrank - 1):+.0f} % from it"
                         + ("" if sprung is None else f"; against it, {sprung['separation_crush_m'] - shrank:.3f} m "
                            "of springback after separation")
                         + ")")
        if vehicle.get("max_crush_m"):
            extra.append(f"the deepest crush is {vehicle['max_crush_m']:.3f} m (CRHDST)")
        if sep is not None and sprung is None:  # else said above
            extra.append(f"the test's own body pulse reaches its rebound speed at {sep:.3f} m, so the structure "
                         "went on springing back after the body left it")
        out.append(said + (" For comparison: " + "; ".join(extra) + "." if extra else ""))
    members = summary["parameters"]["members"]
    ranked = sorted(members.items(), key=lambda kv: -kv[1].get("returned_energy_fraction", 0.0))
    out.append("Energy returned (a member's largest work less its last, share of E0): "
               + ", ".join(f"{m} {100 * v.get('returned_energy_fraction', 0.0):.1f} %" for m, v in ranked[:4])
               + "; absorbed: " + ", ".join(f"{m} {100 * v['energy_fraction']:.1f} %" for m, v in
                                           sorted(members.items(), key=lambda kv: -kv[1]["energy_fraction"])) + ".")
    left = room_left(summary)
    if left:
        out.append("A chain's room counts its members and clearances; the masses it passes are points: " + "; ".join(
            f"the chain {b['applies_to']} spans {b['value']:.3f} m of {b['high']:.3f} m"
            + (f" ({b['source']})" if b.get("behind") else f", through the {mass}")
            + f", leaving {room:.3f} m for the {mass} itself fore and aft" for mass, (room, b) in left.items())
            + " (a depth_m row of the bounds gives a mass its room, `lms.crashtests.bounds`).")
    # a mount that hardly moves is a rigid link: its two masses move as one, and its parameters are not identified
    rigid = rigid_links(members)
    if rigid:
        out.append("Acting as rigid links: " + "; ".join(
            f"{m} (a mount) deflects at most {1000 * d:.1f} mm (stiffness {k / 1e6:.0f} MN/m: about {f / 1e3:.0f} kN "
            f"at most) and absorbs {100 * members[m]['energy_fraction']:.2f} % of E0" for m, (d, k, f) in rigid.items())
            + ": the masses each joins move as one, so the fit identifies fewer parameters than it counts (parameters "
            "per moving mass overstates it).")
    search = summary["search"]
    at_bound = [f"{b['parameter']} of {b['applies_to']} = {b['value']:.3g} (range "
                f"{'' if b['low'] is None else format(b['low'], 'g')}–{b['high']:g})"
                for b in summary.get("bounds", ()) if b.get("active") and b["low"] != b["high"]]
    out.append("Bounds active at the fitted car, which may hold the fit back: "
               + ("; ".join(at_bound) if at_bound else "none") + ".")
    close = [f"{c['quantity'][len('max_crush_ratio_'):]} at {c['value']:.2f} L" for c in summary["constraints"]
             if c["quantity"].startswith("max_crush_ratio_") and c["value"] >= NEAR_LENGTH]
    beyond = next(c for c in summary["constraints"] if c["quantity"] == "beyond_length_energy_fraction")
    out.append(("Every member stays inside its crush length" if summary["feasible"] else
                "A member breaks its limits (the best design found is not feasible)")
               + f" ({100 * beyond['value']:.2f} % of E0 beyond the lengths); closest to its length: "
               + (", ".join(close) if close else f"none past {NEAR_LENGTH:g} L") + ".")
    predictions = [r for r in summary.get("predictions", ()) if r["kind"] == "prediction"]
    if predictions:
        table = pd.DataFrame(summary["predictions"])
        steps = prediction_steps(table)
        out.append(f"Predictions over {table['speed_kmh'].min():g}–{table['speed_kmh'].max():g} km/h rest on the "
                   "members' forces staying what the test identified (no rate effects) and, past the test's crush, on "
                   f"the bottoming law; largest step between adjacent speeds: peak {100 * steps['peak_relative']:.1f} %, "
                   f"crush {100 * steps['crush_relative']:.1f} %, restitution {steps['restitution']:.3f}, and restitution "
                   f"rises with speed by up to {steps['restitution_rise']:.3f} "
                   + ("(smooth: within 10 %, 10 %, 0.05 and 0.02)" if steps["smooth"] else
                      "(NOT smooth: the criterion is 10 %, 10 %, 0.05 and 0.02)") + ". The restitution is the car's "
                   "centre of mass's: the model has no damping, so after the car leaves the barrier its engine and "
                   "subframe go on vibrating on their mounts and the body's own rebound moves with the phase of that "
                   + (f"vibration (its restitution steps by up to {steps['body_restitution']:.3f} between adjacent "
                      f"speeds)." if "body_restitution" in steps else "vibration."))
        checked = summary.get("search", {}).get("speed_range_kmh")
        peaks = table["peak_g"]
        if checked and flat_peak(table):
            out.append(f"The predicted peak hardly moves with speed ({peaks.min():.1f}–{peaks.max():.1f} g) by "
                       f"construction: the speed-range check holds every crush member past its peak force at "
                       f"{checked[0]:g} km/h, so the peak is the sum of the plateau forces on the body over its mass; "
                       "the late engagement (the engine reaching the firewall) that makes a real car's peak grow with "
                       "speed is not in the fitted car.")
        else:
            low, high = table.loc[table["speed_kmh"].idxmin()], table.loc[table["speed_kmh"].idxmax()]
            out.append(f"The predicted peak goes from {low['peak_g']:.1f} g at {low['speed_kmh']:g} km/h to "
                       f"{high['peak_g']:.1f} g at {high['speed_kmh']:g} km/h ({peaks.min():.1f}–{peaks.max():.1f} g "
                       "over the range).")
        past = [r for r in predictions if r["max_crush_ratio"] > 1.0 or r["beyond_length_energy_fraction"] > 0.01]
        if past:
            lo = min(r["speed_kmh"] for r in past)
            worst = max(past, key=lambda r: r["max_crush_ratio"])
            out.append(f"From {lo:g} km/h a member bottoms out (at {worst['speed_kmh']:g} km/h the "
                       f"{worst['most_crushed']} to {worst['max_crush_ratio']:.2f} L, "
                       f"{100 * worst['beyond_length_energy_fraction']:.1f} % of E0 beyond the lengths): there the "
                       "prediction rests on the bottoming law, beyond what the fit saw.")
    out.append("The model cannot represent offset or oblique loading (one axis, a full-width rigid barrier), "
               "strain-rate effects (forces independent of speed), the occupant and restraints, or the engine and "
               "body deforming in themselves (rigid lumped masses).")
    out.append(f"The search simulated {search['evaluations']} designs in {search['generations']} generations; "
               f"{search['not_run']} ({100 * search['not_run'] / max(1, search['evaluations']):.0f} %) were not run "
               "(members too strong for the step, or a diverging integration).")
    return out
