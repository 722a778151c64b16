"""The paper's claims as data, their evaluation, and the variant study that picks the defaults."""
import csv
import shutil

import pytest

import lms
from lms import claims, study


@pytest.fixture(scope="module")
def paper_claims(dataset):
    design = dataset.design("normal")
    return claims.load_claims(members=design.member_ids, masses=design.mass_ids)


@pytest.fixture(scope="module")
def variant(dataset, paper_claims):
    return study.variant_study(dataset, paper_claims)


def test_default_options_are_the_best_scored_reading(variant):
    defaults = lms.Options()
    assert variant.best == (defaults.unloading, defaults.bottoming)
    assert len(variant.table) == len(lms.UNLOADING) * len(lms.BOTTOMING)
    assert variant.table["score"].is_monotonic_decreasing


def test_scores_count_the_claims_that_hold(variant, paper_claims):
    for _, row in variant.table.iterrows():
        ev = variant.evaluations[(row["unloading"], row["bottoming"])]
        assert row["score"] == ev["holds"].sum() == variant.holds[f"{row['unloading']}/{row['bottoming']}"].sum()
        assert row["score"] == row["quantitative"] + row["qualitative"]
        assert len(ev) == len(paper_claims)


def test_claim_values_come_from_the_result(dataset, paper_claims):
    results = study.run_modes(dataset, lms.Options())
    ev = claims.evaluate(paper_claims, results)
    normal, reversed_ = results["normal"], results["reversed"]
    assert ev.loc["peak_normal", "ours"] == normal.peak_body_decel_g
    assert ev.loc["peak_normal", "difference"] == pytest.approx(normal.peak_body_decel_g - 31.5)
    assert ev.loc["peak_normal", "holds"] == (30.5 <= normal.peak_body_decel_g <= 32.5)
    assert ev.loc["table1_ff_normal", "ours"] == normal.members.loc["front_frame", "energy_fraction"]
    assert ev.loc["front_share_normal", "ours"] == pytest.approx(normal.front_share)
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
])
def test_bad_claims_are_named(tmp_path, dataset, column, value, expected):
    path = tmp_path / "paper_claims.csv"
    shutil.copy(claims.CLAIMS_FILE, path)
    _edit(path, 1, column, value)
    design = dataset.design("normal")
    with pytest.raises(lms.DatasetError) as info:
        claims.load_claims(path, members=design.member_ids, masses=design.mass_ids)
    assert f"paper_claims.csv, row 1, column {column}: value {value!r}: expected {expected}" in str(info.value)


def test_sensitivity_covers_step_and_gamma(dataset):
    table = study.sensitivity(dataset, lms.Options(t_end_s=0.05), gammas=(0.9, 1.0))
    assert set(table["parameter"]) == {"dt_s", "gamma"}
    assert len(table) == 2 * 3 + 2 * 2
    peak = table[(table["parameter"] == "gamma") & (table["value"] == 1.0) & (table["mode"] == "normal")]
    assert peak["peak_body_decel_g"].iloc[0] == lms.simulate(
        dataset.design("normal"), lms.Options(t_end_s=0.05)).peak_body_decel_g


def test_report_names_the_responsible_ambiguity(dataset, paper_claims, variant):
    from lms import report

    options = lms.Options()
    evaluation = variant.evaluations[(options.unloading, options.bottoming)]
    for claim_id, c in evaluation[~evaluation["holds"]].iterrows():
        text = report.responsible(claim_id, variant, options)
        holding = variant.holds.loc[claim_id]
        if not holding.any():
            assert text.startswith("holds under no")
        else:
            assert "hinges on" in text and "ambiguit" in text
            for name in holding[holding].index:
                assert f"`{name}`" in text
    # a claim that only another bottoming law satisfies is put on ambiguity 2
    only_bottoming = [cid for cid in evaluation.index if not evaluation.loc[cid, "holds"]
                      and variant.holds.loc[cid, f"{options.unloading}/hold"]]
    for cid in only_bottoming:
        assert "ambiguity 2" in report.responsible(cid, variant, options)
