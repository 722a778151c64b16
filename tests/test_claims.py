"""The paper's claims as data, their evaluation, and the variant study that picks the defaults."""
import csv
import shutil

import numpy as np
import pandas as pd
import pytest

import lms
from lms.studies import claims, study
from lms.model.options import TWO_WAY


@pytest.fixture(scope="module")
def paper_claims(dataset):
    design = dataset.design("normal")
    return claims.load_claims(design=design)


@pytest.fixture(scope="module")
def variant(dataset, paper_claims):
    return study.variant_study(dataset, paper_claims)


def test_default_options_are_the_reading_the_rule_picks(variant):
    defaults = lms.Options()
    assert variant.best == (defaults.unloading, defaults.bottoming, defaults.two_way)
    assert len(variant.table) == len(lms.UNLOADING) * len(lms.BOTTOMING) * len(TWO_WAY)
    assert variant.table["mean_rank"].is_monotonic_increasing


def test_scores_count_the_claims_that_hold(variant, paper_claims):
    for _, row in variant.table.iterrows():
        key = (row["unloading"], row["bottoming"], row["two_way"])
        ev = variant.evaluations[key]
        assert row["held"] == ev["holds"].sum() == variant.holds["/".join(key)].sum()
        assert row["held"] == row["quantitative"] + row["qualitative"]
        assert row["quantitative"] == ev.loc[ev["kind"] == "quantitative", "holds"].sum()
        assert row["distance"] == study.distance(ev)
        assert len(ev) == len(paper_claims)


def test_ranks_follow_each_weighting(variant):
    t = variant.table
    for name, (_, smaller_is_better) in study.WEIGHTINGS.items():
        for _, row in t.iterrows():
            better = (t[name] < row[name]) if smaller_is_better else (t[name] > row[name])
            assert row[f"rank_{name}"] == 1 + better.sum()  # competition rank
    assert np.allclose(t["mean_rank"], t[[f"rank_{w}" for w in study.WEIGHTINGS]].mean(axis=1))
    robust = variant.robustness()
    assert list(robust.index) == [f"without {w}" for w in study.WEIGHTINGS] + \
        [f"intervals x{f:g}" for f in study.INTERVAL_FACTORS]
    assert robust["kept"].dtype == bool
    for w in study.WEIGHTINGS:
        assert robust.loc[f"without {w}", "rank"] == t[f"rank_{w}"].iloc[0]


def test_rescaled_intervals_by_hand():
    ev = pd.DataFrame({"paper": [31.5, 0.0, None], "ours": [30.8, 0.015, 0.5], "low": [30.5, None, None],
                       "high": [32.0, 0.01, 0.2], "kind": ["quantitative"] * 3})
    wide = study.rescaled(ev, 2.0)  # about the paper's value: [29.5, 32.5] and <= 0.02; no paper value: kept
    assert list(wide["low"][:1]) == [29.5] and list(wide["high"]) == [32.5, 0.02, 0.2]
    assert list(wide["holds"]) == [True, True, False]
    narrow = study.rescaled(ev, 0.5)  # [31.0, 31.75], <= 0.005
    assert list(narrow["holds"]) == [False, False, False]


def test_distance_by_hand():
    ev = pd.DataFrame({"paper": [31.5, 0.62, None, 3.0], "ours": [30.5, 0.67, 5.0, float("inf")],
                       "low": [30.5, 0.57, None, 3.0], "high": [32.0, 0.67, 1.0, 3.0]})
    # 1 g off in a half-width of 0.75 g; 0.05 m off in a half-width of 0.05 m; no paper value; never -> cap
    assert study.distance(ev) == round(1.0 / 0.75 + 1.0 + study.DISTANCE_CAP, study.DISTANCE_DIGITS)


def test_one_claim_per_physical_quantity(tmp_path, dataset, paper_claims):
    design = dataset.design("normal")
    keys = [claims.physical_quantity(c, design) for c in paper_claims]
    assert len(keys) == len(set(keys))
    assert all(c.rationale.strip() for c in paper_claims)
    # a second claim on the firewall's compression is the drive-line's again: refused
    path = tmp_path / "paper_claims.csv"
    shutil.copy(claims.CLAIMS_FILE, path)
    with open(path, "a", newline="") as handle:
        csv.writer(handle).writerow(["fw_again", "normal", "qualitative", "Firewall compresses little",
                                     "max_deformation_m:firewall", "", "", "0.1", "m", "Results", "very little"])
    with pytest.raises(lms.DatasetError, match="one claim per physical quantity"):
        claims.load_claims(path, design=design)


def test_claim_values_come_from_the_result(dataset, paper_claims):
    results = study.run_modes(dataset, lms.Options())
    ev = claims.evaluate(paper_claims, results)
    normal, reversed_ = results["normal"], results["reversed"]
    assert ev.loc["peak_normal", "ours"] == normal.peak_body_decel_g
    assert ev.loc["peak_normal", "difference"] == pytest.approx(normal.peak_body_decel_g - 31.5)
    assert ev.loc["peak_normal", "holds"] == (30.5 <= normal.peak_body_decel_g <= 32.0)
    assert ev.loc["table1_ff_normal", "ours"] == normal.members.loc["front_frame", "energy_fraction"]
    assert ev.loc["front_share_normal", "ours"] == pytest.approx(normal.front_share)
    assert ev.loc["zone4_idle_normal", "ours"] == normal.beyond_length_energy_fraction
    ratio = reversed_.members.loc["torque_box", "max_deformation_m"] / normal.members.loc["torque_box", "max_deformation_m"]
    assert ev.loc["tb_more_reversed", "ours"] == pytest.approx(ratio)
    consumed = reversed_.members.loc["front_frame", "consumed_ms"]
    assert ev.loc["ff_consumed_reversed", "ours"] == pytest.approx(consumed)


def test_table1_is_never_reported_as_output(dataset, paper_claims):
    """lambda is an input: a member that absorbs nothing must not 'match' Table 1."""
    results = study.run_modes(dataset, lms.Options())
    ev = claims.evaluate(paper_claims, results)
    tb = results["normal"].members.loc["torque_box"]
    assert ev.loc["table1_tb_normal", "ours"] == tb["energy_fraction"] != tb["lambda"]


def _edit(path, row, column, value):
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    rows[row - 1][column] = value
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


@pytest.mark.parametrize("column,value,expected", [
    ("quantity", "speed_of_light", "one of peak_body_decel_g"),
    ("quantity", "energy_fraction:spoiler", "arguments among the dataset's members and masses"),
    ("quantity", "energy_fraction", "energy_fraction with 1 argument(s)"),
    ("mode", "sideways", "normal, reversed or both"),
    ("low", "abc", "a number or blank"),
    ("high", "1", "a number >= low = 30.5"),
    ("rationale", " ", "the paper's words the interval reads"),
])
def test_bad_claims_are_named(tmp_path, dataset, column, value, expected):
    path = tmp_path / "paper_claims.csv"
    shutil.copy(claims.CLAIMS_FILE, path)
    _edit(path, 1, column, value)
    design = dataset.design("normal")
    with pytest.raises(lms.DatasetError) as info:
        claims.load_claims(path, design=design)
    assert f"paper_claims.csv, row 1, column {column}: value {value!r}: expected {expected}" in str(info.value)


def test_sensitivity_covers_step_and_gamma(dataset):
    table = study.sensitivity(dataset, lms.Options(t_end_s=0.05), gammas=(0.9, 1.0))
    assert set(table["parameter"]) == {"dt_s", "gamma"}
    assert len(table) == 2 * 3 + 2 * 2
    peak = table[(table["parameter"] == "gamma") & (table["value"] == 1.0) & (table["mode"] == "normal")]
    assert peak["peak_body_decel_g"].iloc[0] == lms.simulate(
        dataset.design("normal"), lms.Options(t_end_s=0.05)).peak_body_decel_g


def test_report_names_the_responsible_ambiguity(dataset, paper_claims, variant):
    from lms.views import report

    options = lms.Options()
    evaluation = variant.evaluations[(options.unloading, options.bottoming, options.two_way)]
    assert (~evaluation["holds"]).any()
    for claim_id, c in evaluation[~evaluation["holds"]].iterrows():
        text = report.responsible(claim_id, variant, options)
        holding = variant.holds.loc[claim_id]
        if not holding.any():
            assert text.startswith("holds under no")
        else:
            assert "hinges on" in text and "ambiguity" in text
            for name in holding[holding].index:
                assert f"`{name}`" in text
    # a claim that another bottoming law alone satisfies is put on ambiguity 2
    for cid in evaluation.index[~evaluation["holds"]]:
        if variant.holds.loc[cid, f"{options.unloading}/hold/{options.two_way}"]:
            assert "ambiguity 2" in report.responsible(cid, variant, options)


def test_readme_lists_every_claim_that_fails_under_the_default(dataset, paper_claims, variant):
    from pathlib import Path

    options = lms.Options()
    evaluation = variant.evaluations[(options.unloading, options.bottoming, options.two_way)]
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    misses = readme[readme.index("What the model does not reproduce"):]
    misses = misses[:misses.index("\n## ")]
    failing = set(evaluation.index[~evaluation["holds"]])
    listed = {cid for cid in evaluation.index if f"`{cid}`" in misses}
    assert listed == failing
