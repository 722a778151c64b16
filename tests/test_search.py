"""The λ search (differential evolution over batches): reproducible, honest, never worse than its start."""
import json

import numpy as np
import pytest

import lms
from lms.cli import main
from lms.search import objective, search_energy_indices

MEMBERS = ["front_frame", "sheet_metal", "torque_box", "transmission_mount"]


@pytest.fixture(scope="module")
def found(dataset):
    return search_energy_indices(dataset.design("normal"), members=MEMBERS, popsize=6, maxiter=12, seed=3)


def test_best_is_never_worse_than_the_paper_and_is_recomputed_honestly(found, dataset):
    assert found.objective <= found.start_objective
    again = lms.simulate(found.design)
    frame = lms.simulate_batch([found.design])
    lam_sum = sum(m.energy_index for m in found.design.members)
    assert found.objective == pytest.approx(objective(frame, [lam_sum], 32.0, 0.65, 0.01, 0.02)[0], rel=1e-12)
    assert found.result.peak_body_decel_g == again.peak_body_decel_g
    for goal, ok in found.satisfied.items():
        if goal.startswith("peak"):
            assert ok == (again.peak_body_decel_g <= 32.0)
        if goal.startswith("front_share"):
            assert ok == (again.front_share >= 0.65)
    untouched = [m for m in dataset.design("normal").member_ids if m not in MEMBERS]
    for member in untouched:
        assert found.design.member(member).energy_index == dataset.design("normal").member(member).energy_index


def test_search_is_reproducible(found, dataset):
    twin = search_energy_indices(dataset.design("normal"), members=MEMBERS, popsize=6, maxiter=12, seed=3)
    assert [m.energy_index for m in twin.design.members] == [m.energy_index for m in found.design.members]
    assert list(found.generations["generation"]) == list(range(1, len(found.generations) + 1))
    assert np.all(np.diff(found.generations["best_objective"]) <= 1e-12)


def test_objective_penalizes_each_goal():
    import pandas as pd

    good = pd.DataFrame({"peak_body_decel_g": [16.0], "front_share": [0.7], "kinetic_energy_fraction_end": [0.0],
                         "body_stop_ms": [80.0]})
    assert objective(good, [1.0], 32.0, 0.65, 0.01, 0.02)[0] == pytest.approx(0.5)
    assert objective(good, [1.5], 32.0, 0.65, 0.01, 0.02)[0] > 100  # λ far from summing to one
    slow = good.assign(kinetic_energy_fraction_end=[0.05])
    assert objective(slow, [1.0], 32.0, 0.65, 0.01, 0.02)[0] == pytest.approx(0.5 + 10 * 4.0)
    creeping = good.assign(body_stop_ms=[float("nan")])
    assert objective(creeping, [1.0], 32.0, 0.65, 0.01, 0.02)[0] == pytest.approx(0.5 + 10 * 1.0)


def test_bad_search_arguments(dataset):
    design = dataset.design("normal")
    with pytest.raises(KeyError, match="unknown member 'spoiler'"):
        search_energy_indices(design, members=["spoiler"], maxiter=1)
    with pytest.raises(ValueError, match="bounds"):
        search_energy_indices(design, bounds=(0.5, 0.2), maxiter=1)


def test_cli_search_writes_a_loadable_dataset(tmp_path, capsys):
    out = tmp_path / "searched"
    assert main(["search", "--mode", "reversed", "--members", "torque_box,sheet_metal", "--maxiter", "3",
                 "--popsize", "4", "--t-end", "0.1", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert "generation   1/3" in captured.err
    loaded = lms.load_dataset(out).design("reversed")
    assert loaded.member("torque_box").energy_index == summary["energy_indices"]["torque_box"]
    assert lms.load_dataset(out).design("normal").member("torque_box").energy_index == 0.2
    assert summary["objective"] <= summary["start_objective"]
