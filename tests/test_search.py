"""The λ search (differential evolution over batches): reproducible, honest, inside the members."""
import json

import numpy as np
import pandas as pd
import pytest

import lms
from lms.cli import main
from lms.studies.search import CONSTRAINT_FLOOR, GOALS_TOP, Limits, objective, search_energy_indices

MEMBERS = ["front_frame", "sheet_metal", "torque_box", "transmission_mount", "radiator"]
LIMITS = Limits(peak_limit_g=32.0, share_min=0.65)


@pytest.fixture(scope="module")
def found(dataset):
    return search_energy_indices(dataset.design("normal"), members=MEMBERS, popsize=6, maxiter=8, seed=3)


def test_best_is_never_worse_than_the_paper_and_is_recomputed_honestly(found, dataset):
    assert found.objective <= found.start_objective
    again = lms.simulate(found.design, found.result.options)
    frame = lms.simulate_batch([found.design], found.result.options).to_pandas()
    lam_sum = sum(m.energy_index for m in found.design.members)
    assert found.objective == pytest.approx(objective(frame, [lam_sum], LIMITS, found.design.member_ids)[0], rel=1e-12)
    assert found.result.peak_body_decel_g == again.peak_body_decel_g
    untouched = [m for m in dataset.design("normal").member_ids if m not in MEMBERS]
    for member in untouched:
        assert found.design.member(member).energy_index == dataset.design("normal").member(member).energy_index


def test_every_goal_it_reports_is_met_on_a_fresh_run(found):
    # re-simulate the returned design and check each constraint and goal against its limit by hand
    again = lms.simulate(found.design, found.result.options)
    goals = found.goals.set_index("quantity")
    for member_id, row in again.members.iterrows():
        ratio = goals.loc[f"max_crush_ratio_{member_id}"]
        assert ratio["value"] == row["max_crush_ratio"]
        assert ratio["met"] == (row["max_crush_ratio"] <= 1.0)
    assert goals.loc["beyond_length_energy_fraction", "met"] == (again.beyond_length_energy_fraction <= 0.01)
    assert goals.loc["peak_body_decel_g", "met"] == (again.peak_body_decel_g <= 32.0)
    assert goals.loc["front_share", "met"] == (again.front_share >= 0.65)
    assert goals.loc["kinetic_energy_fraction_end", "met"] == (again.kinetic_energy_fraction_end <= 0.01)
    lam_sum = again.members["lambda"].sum()
    assert goals.loc["abs(sum(lambda) - 1)", "met"] == (abs(lam_sum - 1.0) <= 0.02)
    assert goals.loc["body_stop_ms", "met"] == (again.body_stop_s is not None)
    assert found.feasible == bool(goals["met"].all())


def test_the_search_stays_inside_the_members(found):
    # the paper's own λ crush the radiator far beyond its length; the search result does not
    constraints = found.goals[found.goals["kind"] == "constraint"]
    assert constraints["met"].all(), constraints
    assert found.objective < CONSTRAINT_FLOOR < found.start_objective


def test_objective_tiers():
    ids = ["a", "b"]

    def row(**values):
        base = {"failed": False, "peak_body_decel_g": 16.0, "front_share": 0.7, "kinetic_energy_fraction_end": 0.0,
                "body_stop_ms": 80.0, "beyond_length_energy_fraction": 0.0, "max_crush_ratio_a": 0.5,
                "max_crush_ratio_b": 0.9}
        base.update(values)
        return base

    frame = pd.DataFrame([
        row(),                                             # feasible: J = peak / limit
        row(peak_body_decel_g=30.0),                       # feasible, higher peak
        row(peak_body_decel_g=40.0),                       # a goal fails
        row(kinetic_energy_fraction_end=5.0),              # a goal fails far (capped)
        row(max_crush_ratio_b=1.001, peak_body_decel_g=8.0),  # a constraint fails, however good the rest
        row(beyond_length_energy_fraction=0.02),           # a constraint fails
        row(failed=True),                                  # not run
    ])
    j = objective(frame, [1.0] * len(frame), LIMITS, ids)
    assert j[0] == pytest.approx(0.5) and j[1] == pytest.approx(30 / 32)
    assert j[2] == pytest.approx(1 + 10 * 8 / 32)
    assert 1 < j[3] <= GOALS_TOP
    assert j[4] >= CONSTRAINT_FLOOR and j[5] >= CONSTRAINT_FLOOR
    assert j[6] > j[4]
    assert np.all(j[:2] <= 1) and np.all(j[2:4] > 1)
    assert objective(frame.iloc[:1], [1.5], LIMITS, ids)[0] > 1  # λ far from summing to one is a goal


def test_search_is_reproducible(found, dataset):
    twin = search_energy_indices(dataset.design("normal"), members=MEMBERS, popsize=6, maxiter=8, seed=3)
    assert [m.energy_index for m in twin.design.members] == [m.energy_index for m in found.design.members]
    assert list(found.generations["generation"]) == list(range(1, len(found.generations) + 1))
    assert np.all(np.diff(found.generations["best_objective"]) <= 1e-12)


def test_bad_search_arguments(dataset):
    design = dataset.design("normal")
    with pytest.raises(KeyError, match="unknown member 'spoiler'"):
        search_energy_indices(design, members=["spoiler"], maxiter=1)
    with pytest.raises(ValueError, match="bounds"):
        search_energy_indices(design, bounds=(0.5, 0.2), maxiter=1)
    with pytest.raises(ValueError, match="max_crush_ratio"):
        search_energy_indices(design, max_crush_ratio=0.0, maxiter=1)


def test_cli_search_writes_a_dataset_that_runs_inside_the_members(tmp_path, capsys):
    out = tmp_path / "searched"
    assert main(["search", "--mode", "normal", "--members", ",".join(MEMBERS), "--maxiter", "4", "--popsize", "5",
                 "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "generation   1/4" in captured.err
    goals = {g["quantity"]: g for g in summary["goals"]}
    assert set(goals) >= {f"max_crush_ratio_{m}" for m in summary["energy_indices"]} | {"peak_body_decel_g"}
    assert all({"kind", "value", "limit", "sense", "met"} <= set(g) for g in summary["goals"])
    loaded = lms.load_dataset(out).design("normal")
    assert loaded.member("radiator").energy_index == summary["energy_indices"]["radiator"]
    assert lms.load_dataset(out).design("reversed").member("torque_box").energy_index == 0.43
    # run again with `lms run --dataset` (its own default step): every member within its length
    assert main(["run", "--mode", "normal", "--dataset", str(out), "--json"]) == 0
    rerun = json.loads(capsys.readouterr().out)
    for member_id, values in rerun["members"].items():
        if goals[f"max_crush_ratio_{member_id}"]["met"]:
            assert values["max_crush_ratio"] <= 1.0, member_id
    assert summary["objective"] <= summary["start_objective"]


def test_search_help_defines_the_objective(capsys):
    with pytest.raises(SystemExit):
        main(["search", "--help"])
    text = capsys.readouterr().out
    assert "J = peak / limit" in text and "--max-crush-ratio" in text and "constraints:" in text


def test_a_search_result_gives_its_goals_and_its_row(found):
    assert found.to_pandas() is found.goals
    row = found.summary()
    assert len(row) == 1 and row.loc[0, "objective"] == found.objective
    assert row.loc[0, "feasible"] == found.feasible and row.loc[0, "generations"] == len(found.generations)
