"""Studies over many runs: the interpretation variant study and sensitivities."""
from __future__ import annotations

import dataclasses
import itertools

import pandas as pd

from .claims import evaluate
from .options import BOTTOMING, UNLOADING, Options
from .simulate import simulate

MODES = ("normal", "reversed")
HEADLINES = ("peak_body_decel_g", "front_share", "kinetic_energy_fraction_end", "body_stop_ms")


def run_modes(dataset, options, *, gamma=None, v0_mps=None):
    """Simulate both structural modes with one set of options: ``{mode: CrashResult}``."""
    return {mode: simulate(dataset.design(mode, gamma=gamma, v0_mps=v0_mps), options) for mode in MODES}


def headline(result):
    """The headline numbers of one run, as a dict."""
    return {
        "peak_body_decel_g": result.peak_body_decel_g,
        "peak_time_ms": result.peak_time_s * 1000.0,
        "front_share": result.front_share,
        "kinetic_energy_fraction_end": result.kinetic_energy_fraction_end,
        "body_stop_ms": None if result.body_stop_s is None else result.body_stop_s * 1000.0,
        "energy_closure_error": result.energy_closure_error,
    }


@dataclasses.dataclass(frozen=True)
class VariantStudy:
    """Every unloading x bottoming reading, scored against the paper's claims.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (unloading, bottoming), best first: ``score`` (claims that hold),
        ``quantitative`` and ``qualitative`` (held, of each kind), ``miss`` (sum over the
        claims that fail of their distance outside the interval, in interval widths; the
        tie-break) and the headline numbers of each mode (``<mode>_<headline>``).
    holds : pandas.DataFrame
        Claims (rows) by variant (columns ``unloading/bottoming``): True where it holds.
    evaluations : dict
        ``{(unloading, bottoming): claims DataFrame}``.
    """

    table: pd.DataFrame
    holds: pd.DataFrame
    evaluations: dict

    @property
    def best(self):
        """(unloading, bottoming) of the top-scored variant."""
        row = self.table.iloc[0]
        return row["unloading"], row["bottoming"]


def variant_study(dataset, claims, base=None):
    """Run every unloading x bottoming combination in both modes and score it.

    Parameters
    ----------
    dataset : lms.Dataset
    claims : sequence of lms.claims.Claim
    base : lms.Options, optional
        Numerics and the other options; unloading and bottoming are varied.
    """
    base = Options() if base is None else base
    rows, evaluations = [], {}
    for unloading, bottoming in itertools.product(UNLOADING, BOTTOMING):
        options = dataclasses.replace(base, unloading=unloading, bottoming=bottoming)
        results = run_modes(dataset, options)
        ev = evaluate(claims, results)
        evaluations[(unloading, bottoming)] = ev
        row = {"unloading": unloading, "bottoming": bottoming, "score": int(ev["holds"].sum()),
               "quantitative": int(ev.loc[ev["kind"] == "quantitative", "holds"].sum()),
               "qualitative": int(ev.loc[ev["kind"] == "qualitative", "holds"].sum()),
               "miss": _miss(ev)}
        for mode, result in results.items():
            for key, value in headline(result).items():
                row[f"{mode}_{key}"] = value
        rows.append(row)
    table = pd.DataFrame(rows).sort_values(["score", "miss"], ascending=[False, True], kind="stable")
    table = table.reset_index(drop=True)
    holds = pd.DataFrame({f"{u}/{b}": ev["holds"] for (u, b), ev in evaluations.items()})
    return VariantStudy(table, holds, evaluations)


def _miss(ev):
    """Distance of the failing claims outside their intervals, in interval widths (1 if open-ended)."""
    total = 0.0
    for _, c in ev[~ev["holds"]].iterrows():
        value = c["ours"]
        low, high = c["low"], c["high"]
        if pd.notna(low) and pd.notna(high) and high > low:
            width = high - low
        else:  # an open or single-point interval: measure in units of its bound
            bound = high if pd.notna(high) else low
            width = max(abs(bound), 1.0)
        if not pd.notna(value) or value in (float("inf"), float("-inf")):
            total += 10.0
        elif pd.notna(low) and value < low:
            total += (low - value) / width
        elif pd.notna(high) and value > high:
            total += (value - high) / width
    return total


def sensitivity(dataset, options, *, dts=None, gammas=(0.8, 0.9, 1.0, 1.1, 1.2)):
    """Headline numbers of both modes against the integration step and the tolerance factor.

    Returns
    -------
    pandas.DataFrame
        Rows ``parameter`` ("dt_s" or "gamma"), ``value``, ``mode`` and the headlines.
    """
    dts = (2 * options.dt_s, options.dt_s, options.dt_s / 2) if dts is None else dts
    rows = []
    for dt in dts:
        varied = dataclasses.replace(options, dt_s=dt, record_every=max(1, int(round(options.record_every * options.dt_s / dt))))
        for mode, result in run_modes(dataset, varied).items():
            rows.append({"parameter": "dt_s", "value": dt, "mode": mode, **headline(result)})
    for gamma in gammas:
        for mode, result in run_modes(dataset, options, gamma=gamma).items():
            rows.append({"parameter": "gamma", "value": gamma, "mode": mode, **headline(result)})
    return pd.DataFrame(rows)
