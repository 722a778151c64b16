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
  averaged (`lms.pulse.channel_pulse`): the body is the mean of the left and right rear-seat
  crossmember X accelerometers (`lms.pulse.rear_seat_pulse`), the engine the top-of-engine X
  one. Simulated: each mass's recorded deceleration, preceded by 20 ms of zeros (before first
  contact every mass moves at V0) and filtered by the same CFC 60 filter.
- **The objective** (lower is better), over the window of evaluation (by default from first
  contact to the end of the simulated crash, 0-150 ms), on the simulation's 10 kHz samples::

      e_c = RMS(simulated_c - measured_c) / max |measured_c|      (each channel c, capped at CAP)
      J   = Σ w_c e_c / Σ w_c,  w_body = 0.8, w_engine = 0.2      every member inside itself
      J   = CONSTRAINT_FLOOR + PENALTY Σ v_i + Σ w_c e_c / Σ w_c   a member breaks its limits

  The constraints v_i are those of `lms.search` (`lms.search.member_violations`): every
  member's |δ|max / L <= 1 and the work done beyond the crush lengths <= 1 % of E0, each
  violation past its limit over the limit, capped at `lms.search.CAP`. CONSTRAINT_FLOOR lies
  above every J of a design that keeps them, so a design that breaks them never beats one that
  keeps them. A candidate whose members are too strong for the step (`lms.simulate.step_limits`)
  or whose integration diverges is not run and gets `NOT_RUN`.
- **The search.** scipy's differential evolution, each generation one parallel batch that keeps
  the pulses (`lms.simulate.simulate_batch_accelerations`), seeded with the start design.
- **The verdict.** The best design is simulated again on its own (`compare`): the ISO/TS 18571
  ratings of its body and engine pulses against the measured ones (`lms.rating.iso18571`, over
  the same window), the pulse metrics measured beside simulated (`lms.pulse.pulse_metrics`, on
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

from . import search as _search
from .options import Options
from .pulse import STANDARD_GRAVITY, cfc_filter, channel_pulse, pulse_metrics

# The channels of an NHTSA test that give each mass's pulse, averaged (J211's CFC 60 for structure).
CHANNELS = {"body": ("LEFT REAR SEAT CROSSMEMBER X", "RIGHT REAR SEAT CROSSMEMBER X"), "engine": ("TOP OF ENGINE X",)}
# The objective's weights: the body pulse is what the model is for (the occupant compartment's
# deceleration), the engine's is a check on how the front end loads it.
WEIGHTS = {"body": 0.8, "engine": 0.2}
CFC = 60
GAMMA_BOUNDS = (0.25, 4.0)
LENGTH_BOUNDS = (0.05, 1.5)  # [m]: from a bracket to a whole front end
LEAD_S = 0.020  # zeros before first contact in the simulated pulse, for the filter [s]
FITTED_MODE = "fitted"
POPSIZE = 8
MAXITER = 150
CAP = 100.0  # a channel's error e counts at most this much
PENALTY = _search.PENALTY
CONSTRAINT_FLOOR = CAP + 1.0  # above every J of a design inside its members
NOT_RUN = _search.NOT_RUN
PREDICTION_SPEEDS_KMH = (40.0, 48.0, 64.0)


class FitError(ValueError):
    """A crash test or a fit request the fit cannot use: one message saying what is missing."""


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One design simulated and held against a test's measured pulses.

    Attributes
    ----------
    design : lms.Design
    options : lms.Options
        As simulated (at the step its laws allow, `lms.simulate.at_its_step`).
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
        ``{mass: lms.rating.CurveRating}``, ISO/TS 18571, measured as the reference.
    metrics : dict
        ``{mass: {"measured": PulseMetrics, "simulated": PulseMetrics}}`` of the filtered
        pulses over the window.
    constraints : pandas.DataFrame
        ``quantity``, ``value``, ``limit`` and ``met``: each member's |δ|max / L and the share of
        E0 absorbed beyond the crush lengths.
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

    @property
    def feasible(self):
        """True if every member stays inside its limits."""
        return bool(self.constraints["met"].all())

    def metric_table(self, mass="body"):
        """The metrics of one mass's pulse: one row per metric, columns ``measured`` and ``simulated``."""
        pair = self.metrics[mass]
        return pd.concat([pair["measured"].to_frame("measured"), pair["simulated"].to_frame("simulated")]).T

    def summary(self):
        """JSON-ready: ratings, metrics, errors, objective, constraints."""
        return {
            "objective": self.objective,
            "errors": dict(self.errors),
            "weights": dict(self.weights),
            "window_s": list(self.window_s),
            "iso18571": {m: r.to_dict() for m, r in self.ratings.items()},
            "metrics": {m: {k: v.to_dict() for k, v in pair.items()} for m, pair in self.metrics.items()},
            "constraints": [{"quantity": r.quantity, "value": float(r.value), "limit": float(r.limit),
                             "met": bool(r.met)} for r in self.constraints.itertuples()],
            "feasible": self.feasible,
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
        return self.comparison.ratings

    @property
    def objective(self):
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

    def summary(self):
        """The fit as one JSON-ready dict (``lms fit --json``); the same for the same seed (no wall time in it)."""
        design = self.design
        tuning = self.result.tuning
        members = {}
        for j, member in enumerate(design.members):
            row = self.result.members.loc[member.id]
            members[member.id] = {
                "lambda": member.energy_index, "crush_length_m": member.crush_length_m, "p": member.p,
                "elastic_range_m": member.p * member.crush_length_m,
                "steady_force_N": float(tuning.steady_force_n[j]), "peak_force_N": float(tuning.peak_force_n[j]),
                "max_crush_ratio": float(row["max_crush_ratio"]), "energy_fraction": float(row["energy_fraction"]),
            }
        return {
            "test": {**self.test_info, "source": self.source},
            "design": {"mode": design.mode, "v0_mps": design.v0_mps, "gamma": design.gamma,
                       "masses_kg": {m.id: m.mass_kg for m in design.masses},
                       "mass_fractions": self.settings["mass_fractions"]},
            "options": self.comparison.options.to_dict(),
            "parameters": {"gamma": design.gamma, "members": members},
            **self.comparison.summary(),
            "start": {"objective": self.start.objective, "iso18571": {m: r.to_dict() for m, r in self.start.ratings.items()}},
            "search": {"evaluations": self.evaluations, "not_run": self.not_run,
                       "generations": len(self.generations), "search_objective": self.search_objective,
                       "popsize": self.settings["popsize"], "maxiter": self.settings["maxiter"],
                       "seed": self.settings["seed"], "fitted_lambdas": list(self.settings["members"]),
                       "fitted_lengths": list(self.settings["lengths"]),
                       "gamma_bounds": list(self.settings["gamma_bounds"]),
                       "length_bounds_m": {m: list(b) for m, b in self.settings["length_bounds"].items()}},
            "warnings": self.result.warnings,
            "result": self.result.summary(),
        }


# -- the test's side ------------------------------------------------------------------------------

def load_test(test):
    """A `CrashTest`, or one read from an NHTSA folder (`lms.crashtest.read_nhtsa`)."""
    from .crashtest import CrashTest, read_nhtsa

    if isinstance(test, CrashTest):
        return test
    if isinstance(test, (str, Path)):
        return read_nhtsa(test)
    raise TypeError(f"test = {test!r}: expected a CrashTest or the folder of an NHTSA test")


def measured_pulses(test, channels=None, cfc=CFC):
    """The measured deceleration pulse of each mass the test instruments.

    Parameters
    ----------
    test : lms.crashtest.CrashTest or str or Path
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
    test : lms.crashtest.CrashTest or str or Path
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
        from .dataset import load_dataset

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

def filtered_decel(t_s, acceleration_mps2, cfc=CFC, lead_s=LEAD_S):
    """A simulated deceleration [g], CFC-filtered as a test channel is.

    Parameters
    ----------
    t_s : array_like
        Uniform record times from first contact, t_s[0] = 0. [s]
    acceleration_mps2 : array_like
        One record on `t_s`, or one per row (x positive toward the barrier). [m/s^2]
    cfc : float
        [Hz]
    lead_s : float
        Zeros put before first contact (every mass moves at V0 until then), so that the filter
        sees the true start rather than the reflection of the pulse. [s]

    Returns
    -------
    numpy.ndarray
        Deceleration, positive while slowing down, same shape as the input. [g]
    """
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(acceleration_mps2, dtype=float)
    step = (t[-1] - t[0]) / (t.size - 1)
    lead = int(round(lead_s / step))
    padded_t = np.concatenate((t[0] - step * np.arange(lead, 0, -1), t))
    padded = np.concatenate((np.zeros(a.shape[:-1] + (lead,)), -a / STANDARD_GRAVITY), axis=-1)
    return cfc_filter(padded_t, padded, cfc)[..., lead:]


def simulated_pulses(result, masses, cfc=CFC):
    """The filtered decelerations of some masses of a simulated crash.

    Parameters
    ----------
    result : lms.CrashResult
    masses : sequence of str
    cfc : float
        [Hz]

    Returns
    -------
    pandas.DataFrame
        One column per mass [g], on ``t_s`` [s].
    """
    h = result.history
    t = h["t_s"].to_numpy()
    frame = pd.DataFrame({m: filtered_decel(t, h[f"a_{m}_mps2"].to_numpy(), cfc) for m in masses},
                         index=pd.Index(t, name="t_s"))
    return frame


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
    v = np.minimum(violations, _search.CAP).sum(axis=1)
    j = np.where(v > 0, CONSTRAINT_FLOOR + PENALTY * v + fit, fit)
    return np.where(failed | ~np.isfinite(j), NOT_RUN, j)


def compare(design, measured, options=None, *, weights=None, window_s=None, cfc=CFC, max_crush_ratio=1.0,
            beyond_length_max=0.01):
    """Simulate a design and hold it against a test's measured pulses.

    Parameters
    ----------
    design : lms.Design
    measured : pandas.DataFrame or lms.crashtest.CrashTest or str or Path
        `measured_pulses` (or a test, whose default channels are used).
    options : lms.Options, optional
        Refined to the step the design's laws allow (`lms.simulate.at_its_step`).
    weights : dict, optional
        ``{mass: weight}`` of the objective (default `WEIGHTS` for the masses measured).
    window_s : (float, float or None), optional
        Interval of evaluation (default: 0 to the crash's end). [s]
    cfc : float
        Filter of the simulated pulses (as the measured ones). [Hz]
    max_crush_ratio, beyond_length_max : float
        The members' limits (see `lms.search.member_violations`).

    Returns
    -------
    Comparison
    """
    from .rating import iso18571
    from .simulate import at_its_step, simulate

    if not isinstance(measured, pd.DataFrame):
        measured = measured_pulses(measured, cfc=cfc)
    masses = list(measured.columns)
    weights = _weights(weights, masses)
    options = at_its_step(design, Options() if options is None else options)
    window = _window(window_s, options, measured)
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
        ratings[mass] = iso18571(t_measured, measured[mass].to_numpy(), sim, comparison_t_s=t,
                                 t_start_s=window[0], t_end_s=window[1])
        seen = (t_measured >= window[0] - 1e-12) & (t_measured <= window[1] + 1e-12)
        metrics[mass] = {
            "measured": pulse_metrics(t_measured[seen], measured[mass].to_numpy()[seen], design.v0_mps,
                                      t0_s=window[0]),
            "simulated": pulse_metrics(t[inside], sim[inside], design.v0_mps, t0_s=window[0]),
        }
    frame = pd.DataFrame({"max_crush_ratio_" + m: [float(r)] for m, r in zip(design.member_ids,
                                                                             result.max_crush_ratios)})
    frame["beyond_length_energy_fraction"] = result.beyond_length_energy_fraction
    violations = _search.member_violations(frame, design.member_ids, max_crush_ratio, beyond_length_max)
    objective = float(_objective(np.array([[errors[m] for m in masses]]), [weights[m] for m in masses], violations,
                                 np.array([False]))[0])
    constraints = pd.DataFrame(
        [(f"max_crush_ratio_{m}", float(r), max_crush_ratio) for m, r in zip(design.member_ids, result.max_crush_ratios)]
        + [("beyond_length_energy_fraction", result.beyond_length_energy_fraction, beyond_length_max)],
        columns=["quantity", "value", "limit"])
    constraints["met"] = constraints["value"] <= constraints["limit"]
    return Comparison(design, options, result, pd.DataFrame(pulses), window, errors, weights, objective, ratings,
                      metrics, constraints)


def _weights(weights, masses):
    weights = {m: WEIGHTS.get(m, 1.0) for m in masses} if weights is None else dict(weights)
    unknown = [m for m in weights if m not in masses]
    if unknown or any(m not in weights for m in masses):
        raise KeyError(f"weights: expected one weight for each measured mass ({', '.join(masses)}); "
                       f"got {', '.join(weights) or 'none'}")
    if not all(isinstance(w, (int, float)) and math.isfinite(w) and w >= 0 for w in weights.values()) \
            or sum(weights.values()) <= 0:
        raise ValueError(f"weights = {weights!r}: expected finite weights >= 0, not all 0")
    return {m: float(weights[m]) for m in masses}


# -- the search -----------------------------------------------------------------------------------

def fit_test(test, design=None, *, options=None, channels=None, weights=None, mass_fractions=None, masses=None,
             members=None, lengths=None, gamma_bounds=GAMMA_BOUNDS, length_bounds=LENGTH_BOUNDS, window_s=None,
             cfc=CFC, max_crush_ratio=1.0, beyond_length_max=0.01, popsize=POPSIZE, maxiter=MAXITER, seed=0,
             progress=None):
    """Fit a design's members to a crash test by differential evolution (module docstring).

    Parameters
    ----------
    test : lms.crashtest.CrashTest or str or Path
        The test, or its NHTSA folder.
    design : lms.Design, optional
        Start design (default: the paper's car, normal mode); its masses are scaled to the test
        (`car_design`) and its V0 set to the test's.
    options : lms.Options, optional
        Laws and integration of every run (default `lms.Options()`, 150 ms at 1e-5 s).
    channels : dict, optional
        ``{mass id: channels}`` (default `CHANNELS`: body and engine).
    weights : dict, optional
        ``{mass id: weight}`` of the objective (default `WEIGHTS`: body 0.8, engine 0.2).
    mass_fractions, masses : dict, optional
        See `car_design`.
    members : sequence of str, optional
        Members whose λ is fitted (default: all); the others keep theirs.
    lengths : sequence of str, optional
        Members whose crush length is fitted (default: all; ``()`` for none).
    gamma_bounds : (float, float)
        Range of γ.
    length_bounds : (float, float) or dict
        Range of each fitted crush length, or ``{member: (low, high)}`` per member. [m]
    window_s : (float, float or None), optional
        Interval of evaluation (default: 0 to the crash's end). [s]
    cfc : float
        CFC of the filters. [Hz]
    max_crush_ratio, beyond_length_max : float
        The members' limits: largest |δ| / L, largest share of E0 beyond the crush lengths.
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
    lms.crashtest.CrashTestError
        If the test folder is missing or malformed.
    """
    from scipy.optimize import differential_evolution

    from .simulate import at_its_step, simulate_batch_accelerations

    started = time.perf_counter()
    test = load_test(test)
    options = Options() if options is None else options
    measured = measured_pulses(test, channels, cfc)
    start = car_design(test, design, mass_fractions=mass_fractions, masses=masses)
    masses_measured = list(measured.columns)
    for mass_id in masses_measured:
        if mass_id not in start.mass_ids or start.mass(mass_id).at_barrier:
            raise FitError(f"channels: {mass_id!r} is not a moving mass of the design "
                           f"(moving: {', '.join(m.id for m in start.masses if not m.at_barrier)})")
    weights = _weights(weights, masses_measured)
    window = _window(window_s, options, measured)
    members = list(start.member_ids if members is None else members)
    lengths = list(start.member_ids if lengths is None else lengths)
    for member in members + lengths:
        start.member(member)  # KeyError naming the valid ids
    if not members:
        raise ValueError("members: expected at least one member whose λ to fit")
    if len(set(members)) != len(members) or len(set(lengths)) != len(lengths):
        raise ValueError("members and lengths: expected each member once")
    fixed = sum(m.energy_index for m in start.members if m.id not in members)
    share = 1.0 - fixed
    if not share > 0:
        raise ValueError(f"the members not fitted hold Σλ = {fixed:g}: nothing is left for the fitted ones")
    gamma_bounds = _bounds(gamma_bounds, "gamma_bounds")
    per_length = {m: _bounds(length_bounds[m] if isinstance(length_bounds, dict) else length_bounds,
                             f"length_bounds of {m}") for m in lengths}
    if isinstance(length_bounds, dict) and [m for m in length_bounds if m not in lengths]:
        raise KeyError(f"length_bounds names members whose length is not fitted: "
                       f"{', '.join(m for m in length_bounds if m not in lengths)}")
    for name, value in (("popsize", popsize), ("maxiter", maxiter), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < (0 if name == "seed" else 1):
            raise ValueError(f"{name} = {value!r}: expected an integer >= {0 if name == 'seed' else 1}")

    n_lambda = len(members)
    index = {m: j for j, m in enumerate(start.member_ids)}

    def designs_for(x):
        out = []
        for column in np.asarray(x, dtype=float).reshape(n_lambda + 1 + len(lengths), -1).T:
            u = column[:n_lambda]
            total = u.sum()
            lam = share * (u / total if total > 0 else np.full(n_lambda, 1.0 / n_lambda))
            changes = [{} for _ in start.members]
            for member, value in zip(members, lam):
                changes[index[member]]["energy_index"] = min(1.0, float(value))
            for member, value in zip(lengths, column[n_lambda + 1:]):
                changes[index[member]]["crush_length_m"] = float(value)
            new = tuple(dataclasses.replace(m, **c) if c else m for m, c in zip(start.members, changes))
            out.append(dataclasses.replace(start, members=new, gamma=float(column[n_lambda])))
        return out

    t_measured = measured.index.to_numpy()
    counter = {"evaluations": 0, "not_run": 0}
    reference = {}

    def cost(x):
        candidates = designs_for(x)
        counter["evaluations"] += len(candidates)
        summary, t, acc = simulate_batch_accelerations(candidates, masses_measured, options)
        if "inside" not in reference:
            reference["inside"] = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
            reference["measured"] = {m: np.interp(t, t_measured, measured[m].to_numpy()) for m in masses_measured}
        failed = summary["failed"].to_numpy()
        counter["not_run"] += int(failed.sum())
        errors = np.empty((len(candidates), len(masses_measured)))
        for k, mass in enumerate(masses_measured):
            a = np.where(failed[:, None], 0.0, acc[mass])
            errors[:, k] = _errors(filtered_decel(t, a, cfc), reference["measured"][mass], reference["inside"])
        violations = _search.member_violations(summary, start.member_ids, max_crush_ratio, beyond_length_max)
        return _objective(errors, [weights[m] for m in masses_measured], np.nan_to_num(violations), failed)

    generations = []

    def callback(intermediate_result):
        generations.append({"generation": len(generations) + 1, "best_objective": float(intermediate_result.fun),
                            "evaluations": counter["evaluations"], "elapsed_s": time.perf_counter() - started})
        if progress is not None:
            progress(len(generations), float(intermediate_result.fun), counter["evaluations"])

    lam0 = np.array([start.member(m).energy_index for m in members])
    x0 = np.concatenate([lam0 if lam0.sum() > 0 else np.ones(n_lambda), [np.clip(start.gamma, *gamma_bounds)],
                         [np.clip(start.member(m).crush_length_m, *per_length[m]) for m in lengths]])
    bounds = [(0.0, 1.0)] * n_lambda + [gamma_bounds] + [per_length[m] for m in lengths]
    found = differential_evolution(cost, bounds, popsize=popsize, maxiter=maxiter, rng=seed, x0=x0, vectorized=True,
                                   updating="deferred", polish=False, callback=callback)
    best = designs_for(found.x)[0]
    fitted = compare(best, measured, options, weights=weights, window_s=window, cfc=cfc,
                     max_crush_ratio=max_crush_ratio, beyond_length_max=beyond_length_max)
    initial = compare(start, measured, at_its_step(start, options), weights=weights, window_s=window, cfc=cfc,
                      max_crush_ratio=max_crush_ratio, beyond_length_max=beyond_length_max)
    rows = [("lambda", m, start.member(m).energy_index, best.member(m).energy_index, 0.0, 1.0) for m in members]
    rows.append(("gamma", "", start.gamma, best.gamma, *gamma_bounds))
    rows += [("crush_length_m", m, start.member(m).crush_length_m, best.member(m).crush_length_m, *per_length[m])
             for m in lengths]
    parameters = pd.DataFrame(rows, columns=["parameter", "member", "start", "fitted", "low", "high"])
    settings = {"popsize": int(popsize), "maxiter": int(maxiter), "seed": int(seed), "members": tuple(members),
                "lengths": tuple(lengths), "gamma_bounds": gamma_bounds, "length_bounds": per_length,
                "channels": {m: tuple(CHANNELS[m] if channels is None else channels[m]) for m in masses_measured},
                "cfc": cfc, "mass_fractions": {m.id: m.mass_kg / start.total_mass_kg for m in start.masses}}
    info = {"number": test.test_number, "title": test.title, "impact_speed_kmh": test.impact_speed_kmh,
            "impact_speed_mps": test.impact_speed_mps, "test_mass_kg": test.test_mass_kg}
    return FitResult(test.test_number, test.source, info, fitted, initial, parameters, pd.DataFrame(generations),
                     counter["evaluations"], counter["not_run"], float(found.fun), settings,
                     time.perf_counter() - started)


def _bounds(bounds, name):
    try:
        low, high = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {bounds!r}: expected (low, high)") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
        raise ValueError(f"{name} = {bounds!r}: expected finite 0 < low < high")
    return low, high


# -- predictions ----------------------------------------------------------------------------------

def at_speed(design, v0_mps):
    """The same car at another impact speed: V0 changed, every member's tuned force kept.

    Eq. 21 tunes the forces in proportion to γ V0^2, so γ is scaled by (V_design / V0)^2.

    Parameters
    ----------
    design : lms.Design
    v0_mps : float
        [m/s]

    Returns
    -------
    lms.Design
    """
    if not (isinstance(v0_mps, (int, float)) and math.isfinite(v0_mps) and v0_mps > 0):
        raise ValueError(f"v0_mps = {v0_mps!r}: expected a finite speed > 0 [m/s]")
    return dataclasses.replace(design, v0_mps=float(v0_mps), gamma=design.gamma * (design.v0_mps / v0_mps) ** 2)


def predict(design, speeds_kmh=PREDICTION_SPEEDS_KMH, options=None, *, cfc=CFC, t_end_s=None):
    """What a (fitted) car does at other impact speeds: predictions, not measurements.

    Parameters
    ----------
    design : lms.Design
    speeds_kmh : sequence of float
        Impact speeds. [km/h]
    options : lms.Options, optional
    cfc : float
        Filter of the body pulse whose peak is reported. [Hz]
    t_end_s : float, optional
        Crash duration (default: the options'). [s]

    Returns
    -------
    pandas.DataFrame
        One row per speed: ``speed_kmh``, ``kind`` (``"prediction"``), ``v0_mps``, ``peak_g`` (body, CFC-filtered as a test's),
        ``peak_time_ms``, ``peak_unfiltered_g``, ``dynamic_crush_m`` (the body's largest
        displacement), ``time_to_zero_velocity_ms`` (NaN if it never stops), ``rebound_mps``,
        ``olc_g`` (NaN if not reached), ``max_crush_ratio`` (largest |δ| / L of the members) and
        ``most_crushed`` (that member), ``beyond_length_energy_fraction``,
        ``kinetic_energy_fraction_end`` (kinetic energy left at the end over E0) and ``warnings``
        (how many).
    """
    from .crashtest import KMH_PER_MPS
    from .simulate import at_its_step, simulate

    options = Options() if options is None else options
    if t_end_s is not None:
        options = dataclasses.replace(options, t_end_s=t_end_s)
    body = design.masses[0].id
    rows = []
    for speed in speeds_kmh:
        car = at_speed(design, float(speed) / KMH_PER_MPS)
        result = simulate(car, at_its_step(car, options))
        pulse = simulated_pulses(result, [body], cfc)[body]
        m = pulse_metrics(pulse.index.to_numpy(), pulse.to_numpy(), car.v0_mps)
        rows.append({"speed_kmh": float(speed), "kind": "prediction", "v0_mps": car.v0_mps, "peak_g": m.peak_g,
                     "peak_time_ms": m.peak_time_s * 1000.0, "peak_unfiltered_g": result.peak_body_decel_g,
                     "dynamic_crush_m": m.dynamic_crush_m,
                     "time_to_zero_velocity_ms": np.nan if m.time_to_zero_velocity_s is None
                     else m.time_to_zero_velocity_s * 1000.0,
                     "rebound_mps": m.rebound_mps, "olc_g": np.nan if m.olc_g is None else m.olc_g,
                     "max_crush_ratio": float(np.max(result.max_crush_ratios)),
                     "most_crushed": design.member_ids[int(np.argmax(result.max_crush_ratios))],
                     "beyond_length_energy_fraction": result.beyond_length_energy_fraction,
                     "kinetic_energy_fraction_end": result.kinetic_energy_fraction_end,
                     "warnings": len(result.warnings)})
    return pd.DataFrame(rows)


def records(table):
    """The rows of a table (`predict`'s) as JSON-ready dicts, NaN as None."""
    return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
            for row in table.to_dict(orient="records")]


# -- output ---------------------------------------------------------------------------------------

FIT_FILES = ("fit.json", "pulses.csv", "overlay.png")


def write_fit(folder, fit):
    """Write a fit: the fitted dataset (its mode `FITTED_MODE`), ``fit.json``, ``pulses.csv``, ``overlay.png``.

    ``lms run --dataset FOLDER --mode fitted`` (with the fit's options) runs the fitted car.

    Returns
    -------
    list of Path
        Every file written.
    """
    from . import jsonout, plots
    from .dataset import COLUMNS, write_design
    from .files import write_atomic

    folder = Path(folder)
    text = jsonout.dumps(fit.summary(), indent=2) + "\n"  # refuses non-finite numbers before anything is written
    write_design(folder, fit.design)
    written = [folder / name for name in COLUMNS]
    written.append(write_atomic(folder / "fit.json", lambda tmp: Path(tmp).write_text(text, encoding="utf-8")))
    written.append(write_atomic(folder / "pulses.csv",
                                lambda tmp: fit.comparison.pulses.to_csv(tmp, index=False)))
    figure = plots.fit_overlays(fit.comparison, title=f"NHTSA test {fit.test_number}: measured and fitted pulses")
    written.append(write_atomic(folder / "overlay.png", lambda tmp: figure.savefig(tmp, format="png", dpi=120)))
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


def limitations(summary):
    """What a fit reaches and what limits it, in sentences drawn from its numbers.

    Parameters
    ----------
    summary : dict
        `FitResult.summary` (or the ``fit.json`` written from it).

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
    search = summary["search"]
    at_bound = []
    gamma_low, gamma_high = search["gamma_bounds"]
    gamma = summary["parameters"]["gamma"]
    if min(gamma - gamma_low, gamma_high - gamma) <= NEAR_BOUND * (gamma_high - gamma_low):
        at_bound.append(f"γ = {gamma:.3g} (range {gamma_low:g}–{gamma_high:g})")
    for member, (low, high) in search["length_bounds_m"].items():
        length = summary["parameters"]["members"][member]["crush_length_m"]
        if min(length - low, high - length) <= NEAR_BOUND * (high - low):
            at_bound.append(f"L of {member} = {length:.3g} m (range {low:g}–{high:g} m)")
    out.append("Parameters at a bound of their range, which may hold the fit back: "
               + ("; ".join(at_bound) if at_bound else "none") + ".")
    close = [f"{c['quantity'][len('max_crush_ratio_'):]} at {c['value']:.2f} L" for c in summary["constraints"]
             if c["quantity"].startswith("max_crush_ratio_") and c["value"] >= NEAR_LENGTH]
    beyond = next(c for c in summary["constraints"] if c["quantity"] == "beyond_length_energy_fraction")
    out.append(("Every member stays inside its crush length" if summary["feasible"] else
                "A member breaks its limits (the best design found is not feasible)")
               + f" ({100 * beyond['value']:.2f} % of E0 beyond the lengths); closest to its length: "
               + (", ".join(close) if close else f"none past {NEAR_LENGTH:g} L") + ".")
    predictions = [r for r in summary.get("predictions", ()) if r["kind"] == "prediction"]
    fitted = next((r for r in summary.get("predictions", ()) if r["kind"] == "fit"), None)
    if predictions and fitted is not None:
        e_fit = fitted["rebound_mps"] / fitted["v0_mps"]
        bouncy = [r for r in predictions if r["rebound_mps"] / r["v0_mps"] > max(2 * e_fit, e_fit + 0.1)]
        if bouncy:
            ranges = sorted(summary["parameters"]["members"].items(), key=lambda kv: -kv[1]["elastic_range_m"])
            out.append("Predictions: " + "; ".join(
                f"at {r['speed_kmh']:g} km/h the car rebounds at {r['rebound_mps']:.2f} m/s (e = "
                f"{r['rebound_mps'] / r['v0_mps']:.2f}, {100 * r['kinetic_energy_fraction_end']:.0f} % of E0 still "
                "kinetic at the end)" for r in bouncy)
                + f", against e = {e_fit:.2f} at the test's speed. A member crushed less than its elastic range "
                "δp = pL (the envelope's p times the fitted length; largest: "
                + ", ".join(f"{m} {v['elastic_range_m']:.2f} m" for m, v in ranges[:3])
                + ") returns what it stores, and at lower speeds more of the crush stays within those ranges: one "
                "test at one speed cannot pin down where the members start to yield.")
        past = [r for r in predictions if r["max_crush_ratio"] > 1.0 or r["beyond_length_energy_fraction"] > 0.01]
        if past:
            out.append("Predictions: " + "; ".join(
                f"at {r['speed_kmh']:g} km/h the {r['most_crushed']} is crushed to {r['max_crush_ratio']:.2f} L "
                f"({100 * r['beyond_length_energy_fraction']:.1f} % of E0 beyond the lengths)" for r in past)
                + ": there the prediction rests on the bottoming law, beyond what the fit saw.")
    out.append(f"The search simulated {search['evaluations']} designs in {search['generations']} generations; "
               f"{search['not_run']} ({100 * search['not_run'] / max(1, search['evaluations']):.0f} %) were not run "
               "(members too strong for the step, or a diverging integration).")
    return out
