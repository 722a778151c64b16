"""Design studies at scale: space files, samplers, the vectorised evaluation (bit for bit against
explicit designs), Parquet parts that survive SIGKILL, the Dask backend, Pareto fronts, Sobol' and
Morris sensitivity, and the `lms sweep` command."""
import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import lms
from lms.studies import sensitivity, sweep
from lms.cli import main
from lms.model.simulate import largest_step

ROOT = Path(__file__).resolve().parent.parent
DATASET = ROOT / "data" / "ofochebe2015"
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}

# Every kind of parameter, with ranges that let some samples break a crush-law rule (q < p,
# s too small) and some need a finer step than 1e-5 s (paper-sign with a strong, light member).
ALL_KINDS = f"""
dataset = "{DATASET}"
mode = "normal"

[options]
t_end_s = 0.03
unloading = "paper-sign"  # its step limit is what some samples break: the flag and finest paths are tested

[[parameter]]
name = "lambda:front_frame"
low = 0.2
high = 0.7

[[parameter]]
name = "crush_length_m:radiator"
distribution = "log-uniform"
low = 0.08
high = 0.3

[[parameter]]
name = "p:torque_box"
low = 0.03
high = 0.6

[[parameter]]
name = "q:torque_box"
low = 0.3
high = 0.6

[[parameter]]
name = "s:front_frame"
low = 0.5
high = 2.0

[[parameter]]
name = "clearance_m:sheet_metal"
low = 0.0
high = 0.05

[[parameter]]
name = "mass_kg:engine"
low = 120
high = 260

[[parameter]]
name = "mass_kg:bumper"
levels = [5, 10, 20]

[[parameter]]
name = "v0_mps"
low = 10
high = 20

[[parameter]]
name = "gamma"
low = 0.8
high = 1.2
"""

SMALL = f"""
dataset = "{DATASET}"
mode = "normal"

[options]
t_end_s = 0.02

[[parameter]]
name = "lambda:front_frame"
low = 0.3
high = 0.6

[[parameter]]
name = "lambda:torque_box"
low = 0.1
high = 0.3

[[parameter]]
name = "mass_kg:body"
low = 650
high = 850
"""


def _write(tmp_path, text, name="space.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture
def all_kinds(tmp_path):
    return sweep.load_space(_write(tmp_path, ALL_KINDS))


@pytest.fixture
def small(tmp_path):
    return sweep.load_space(_write(tmp_path, SMALL, "small.toml"))


def _explicit_design(space, row):
    """The design of one sample built by hand from lms.Design, lms.Member and lms.Mass."""
    base = space.design
    members = {m.id: {} for m in base.members}
    masses = {m.id: {} for m in base.masses}
    top = {}
    field = {"lambda": "energy_index"}
    for name, value in zip(space.names, row):
        kind, _, target = name.partition(":")
        if kind == "mass_kg":
            masses[target]["mass_kg"] = float(value)
        elif target:
            members[target][field.get(kind, kind)] = float(value)
        else:
            top[kind] = float(value)
    return lms.Design(masses=[dataclasses.replace(m, **masses[m.id]) for m in base.masses],
                      members=[dataclasses.replace(m, **members[m.id]) for m in base.members],
                      v0_mps=top.get("v0_mps", base.v0_mps), gamma=top.get("gamma", base.gamma), mode=base.mode,
                      criteria=base.criteria)


# -- the space file --------------------------------------------------------------------------------

def test_space_file_is_read(all_kinds):
    assert all_kinds.names[0] == "lambda:front_frame" and len(all_kinds.names) == 10
    assert all_kinds.options.t_end_s == 0.03 and all_kinds.options.step == "flag"
    assert all_kinds.parameters[7].levels == (5.0, 10.0, 20.0)
    assert all_kinds.parameters[1].distribution == "log-uniform"
    assert all_kinds.base_values()[0] == 0.45  # the paper's front frame λ
    assert all_kinds.parameters[0].line == 9  # its [[parameter]] header


@pytest.mark.parametrize("entry, line, key, value, expected", [
    ('name = "lambda:bonnet"\nlow = 0.1\nhigh = 0.2', 8, "name", "lambda:bonnet",
     "one of torque_box, front_frame, drive_line"),
    ('name = "mass_kg:wheel"\nlow = 1\nhigh = 2', 8, "name", "mass_kg:wheel", "one of body, engine, suspension, bumper"),
    ('name = "lambda:radiator"\nlow = 0.1\nhigh = 1.5', 10, "high", 1.5, "a number in [0, 1] [-]"),
    ('name = "p:radiator"\nlow = 0.5\nhigh = 0.4', 10, "high", 0.4, "high > low = 0.5"),
    ('name = "crush_length_m:radiator"\ndistribution = "normal"\nlow = 0.1\nhigh = 0.2', 9, "distribution", "normal",
     "one of uniform, log-uniform, levels"),
    ('name = "clearance_m:radiator"\ndistribution = "log-uniform"\nlow = 0\nhigh = 0.1', 10, "low", 0,
     "low > 0 for a log-uniform parameter"),
    ('name = "mass_kg:engine"\nlevels = [150, -1]', 9, "levels", -1, "each level a finite number > 0 [kg]"),
    ('name = "velocity"\nlow = 10\nhigh = 20', 8, "name", "velocity", "one of lambda:<member>"),
    ('name = "gamma"\nlow = 0.9\nhigh = 1.1\nwidth = 3', 11, "width", 3, "a parameter key: one of name"),
])
def test_a_bad_parameter_is_named_with_its_line_key_value_and_expectation(tmp_path, entry, line, key, value,
                                                                           expected):
    text = f'dataset = "{DATASET}"\nmode = "normal"\n\n[options]\nt_end_s = 0.02\n\n[[parameter]]\n{entry}\n'
    path = _write(tmp_path, text)
    with pytest.raises(sweep.SpaceError) as caught:
        sweep.load_space(path)
    (problem,) = caught.value.problems
    assert (problem.file, problem.line, problem.table, problem.key, problem.value) == (
        str(path), line, "[[parameter]] 1", key, value)
    assert expected in problem.expected
    assert f"{path}, line {line}, [[parameter]] 1, key {key!r}: value {value!r}: expected" in str(caught.value)


def test_bad_options_mode_and_toml_are_named(tmp_path):
    path = _write(tmp_path, f'dataset = "{DATASET}"\nmode = "normal"\n[options]\nunloading = "soft"\nstride = 2\n'
                            '[[parameter]]\nname = "gamma"\nlow = 0.9\nhigh = 1.1\n')
    with pytest.raises(sweep.SpaceError) as caught:
        sweep.load_space(path)
    found = {(p.line, p.key): p.expected for p in caught.value.problems}
    assert "one of elastic, rigid, paper-sign" in found[(4, "unloading")]
    assert "an option: one of unloading" in found[(5, "stride")]
    path = _write(tmp_path, f'dataset = "{DATASET}"\nmode = "sideways"\n[[parameter]]\nname = "gamma"\nlow = 1\nhigh = 2\n')
    with pytest.raises(sweep.SpaceError, match=r"line 2, key 'mode': value 'sideways': expected a mode of .*"
                                               r"one of normal, reversed"):
        sweep.load_space(path)
    path = _write(tmp_path, 'mode = "normal"\n[[parameter]\n')
    with pytest.raises(sweep.SpaceError, match=r"expected valid TOML \(.*line 2"):
        sweep.load_space(path)


# -- samplers --------------------------------------------------------------------------------------

@pytest.mark.parametrize("sampler", ["sobol", "lhs"])
def test_samplers_are_seeded_and_stay_in_their_ranges(all_kinds, sampler):
    a = all_kinds.sample(256, sampler, seed=4)
    assert np.array_equal(a, all_kinds.sample(256, sampler, seed=4))
    assert not np.array_equal(a, all_kinds.sample(256, sampler, seed=5))
    for k, p in enumerate(all_kinds.parameters):
        if p.distribution == "levels":
            assert set(np.unique(a[:, k])) == set(p.levels)  # every level drawn
        else:
            assert p.low <= a[:, k].min() and a[:, k].max() <= p.high
            assert a[:, k].min() < p.low + 0.05 * (p.high - p.low) and a[:, k].max() > p.high - 0.05 * (p.high - p.low)
    logs = np.log(a[:, 1])  # log-uniform: uniform in log L
    assert abs(np.median(logs) - 0.5 * (np.log(0.08) + np.log(0.3))) < 0.05


def test_latin_hypercube_puts_one_point_in_each_stratum(small):
    a = small.sample(50, "lhs", seed=1)
    u = (a[:, 0] - 0.3) / 0.3
    assert sorted(np.floor(u * 50).astype(int)) == list(range(50))


def test_factorial_is_the_full_grid_first_parameter_slowest(tmp_path):
    text = SMALL.replace('high = 0.6\n', 'high = 0.6\npoints = 3\n').replace('high = 0.3\n', 'high = 0.3\npoints = 2\n')
    text = text.replace('low = 650\nhigh = 850\n', 'levels = [700, 800]\n')
    space = sweep.load_space(_write(tmp_path, text))
    grid = space.sample(sampler="factorial")
    assert grid.shape == (12, 3)
    assert grid[:4].tolist() == [[0.3, 0.1, 700], [0.3, 0.1, 800], [0.3, 0.3, 700], [0.3, 0.3, 800]]
    assert sorted(set(grid[:, 0])) == np.linspace(0.3, 0.6, 3).tolist()
    with pytest.raises(ValueError, match="a grid of 12 designs; expected n = 12"):
        space.sample(10, "factorial")
    with pytest.raises(sweep.SpaceError, match=r"line 8, \[\[parameter\]\] lambda:front_frame, key 'points'"):
        sweep.load_space(_write(tmp_path, SMALL, "b.toml")).sample(sampler="factorial")


# -- evaluation: bit for bit against explicit designs ------------------------------------------------

def test_sampled_rows_equal_simulate_batch_of_explicit_designs_bit_for_bit(all_kinds):
    values = all_kinds.sample(96, "lhs", seed=1)
    frame = sweep.evaluate(all_kinds, values)
    designs, rows, refused = [], [], 0
    for i, row in enumerate(values):
        try:
            designs.append(_explicit_design(all_kinds, row))
            rows.append(i)
        except ValueError as error:  # lms.Design refuses it: a failed row with that reason, not a crash
            refused += 1
            assert frame.loc[i, "failed"] and str(error) in frame.loc[i, "failure"].split("; ")
            assert np.isnan(frame.loc[i, "peak_body_decel_g"])
    batch = lms.simulate_batch(designs, all_kinds.options).to_pandas()
    ours = frame.iloc[rows].reset_index(drop=True)[batch.columns]
    pd.testing.assert_frame_equal(ours, batch, check_exact=True)
    step_failed = int(batch["failed"].sum())
    assert refused >= 5 and step_failed >= 1 and len(batch) - step_failed >= 30  # every path is exercised
    assert frame["sample"].tolist() == list(range(96))
    assert np.array_equal(frame[list(all_kinds.names)].to_numpy(), values)
    assert frame.loc[rows[0], "lambda_sum"] == sum(m.energy_index for m in designs[0].members)


def test_values_lms_design_rejects_are_failed_rows_naming_each_rule(small):
    good = small.base_values()
    values = np.array([good, [0.5, -0.1, 700.0], [1.5, 0.2, 0.0], [np.nan, 0.2, 700.0]])
    frame = sweep.evaluate(small, values)
    assert frame["failed"].tolist() == [False, True, True, True]
    for i in (1, 2, 3):
        with pytest.raises(ValueError) as caught:
            _explicit_design(small, values[i])
        assert str(caught.value) in frame.loc[i, "failure"]
    assert "Mass 'body': mass_kg = 0.0, expected a finite number > 0" in frame.loc[2, "failure"]
    assert "Member 'front_frame': energy_index = 1.5, expected a number in [0, 1]" in frame.loc[2, "failure"]
    assert frame.loc[0, "peak_body_decel_g"] == lms.simulate(small.design, small.options).peak_body_decel_g


def test_finest_step_runs_every_sample_at_the_finest_step_any_needs(all_kinds):
    space = all_kinds.with_options(step="finest")
    values = space.sample(64, "sobol", seed=2)
    options = space.options_for(values)
    steps = []
    for row in values:
        try:
            steps.append(largest_step(_explicit_design(space, row), space.options))
        except ValueError:
            pass
    assert options.dt_s == min(steps) < space.options.dt_s
    frame = sweep.evaluate(space, values)
    assert not frame["failure"].str.contains("too coarse").any()
    ran = frame[~frame["failed"]]
    assert len(ran) == len(steps)
    explicit = lms.simulate_batch([_explicit_design(space, values[i]) for i in ran.index[:8]], options).to_pandas()
    pd.testing.assert_frame_equal(ran.head(8).reset_index(drop=True)[explicit.columns], explicit, check_exact=True)


# -- Parquet parts, resume after SIGKILL ---------------------------------------------------------------

KILLED_AFTER_THREE = """
import sys, time
from lms.studies import sweep
space = sweep.load_space(sys.argv[1])
def progress(done, total, rate):
    if done >= 3 * 64:
        print("three chunks written", flush=True)
        time.sleep(600)
sweep.run_sweep(space, sys.argv[2], 640, sampler="lhs", seed=7, chunk=64, progress=progress)
"""


def test_a_sweep_killed_with_sigkill_resumes_to_the_unbroken_result(small, tmp_path):
    killed = tmp_path / "killed.parquet"
    child = subprocess.Popen([sys.executable, "-c", KILLED_AFTER_THREE, small.path, str(killed)], env=ENV,
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "three chunks written"
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        child.kill()
    assert child.returncode == -signal.SIGKILL
    assert sorted(p.name for p in killed.glob("part-*")) == [f"part-{k:06d}.parquet" for k in range(3)]
    (killed / ".part-000003.parquet.999.tmp").write_bytes(b"half a part, as a kill mid-write leaves it")
    with pytest.raises(ValueError, match="incomplete: 7 of 10 chunks missing"):
        sweep.read_sweep(killed)
    resumed = sweep.run_sweep(small, killed, 640, sampler="lhs", seed=7, progress=False)  # chunk from the manifest
    assert (resumed.chunks_before, resumed.chunks_run, resumed.designs_run) == (3, 7, 448)
    assert not list(killed.glob(".*.tmp"))
    unbroken = sweep.run_sweep(small, tmp_path / "unbroken.parquet", 640, sampler="lhs", seed=7, chunk=64,
                               progress=False)
    a, b = sweep.read_sweep(killed), sweep.read_sweep(unbroken.path)
    assert len(a) == 640 and a["sample"].tolist() == list(range(640))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    for k in range(10):  # the part files themselves are identical
        name = f"part-{k:06d}.parquet"
        assert (killed / name).read_bytes() == (unbroken.path / name).read_bytes()
    pd.testing.assert_frame_equal(pd.read_parquet(killed), a, check_exact=True)  # any Parquet reader


def test_lms_sweep_killed_anywhere_and_rerun_gives_the_same_parquet(small, tmp_path):
    out = tmp_path / "cli.parquet"
    args = [sys.executable, "-m", "lms.cli", "sweep", small.path, "--n", "1024", "--out", str(out), "--chunk", "32",
            "--seed", "3"]
    child = subprocess.Popen(args, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("part-*.parquet")) and time.monotonic() < deadline and child.poll() is None:
            time.sleep(0.005)
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        child.kill()
    written = len(list(out.glob("part-*.parquet")))
    assert 1 <= written < 32, written  # killed mid-sweep
    assert subprocess.run(args + ["--quiet"], env=ENV, capture_output=True).returncode == 0
    unbroken = sweep.run_sweep(small, tmp_path / "unbroken.parquet", 1024, seed=3, chunk=32, progress=False)
    pd.testing.assert_frame_equal(sweep.read_sweep(out), unbroken.to_pandas(), check_exact=True)


def test_resume_refuses_another_sweep_and_a_foreign_folder(small, tmp_path):
    out = tmp_path / "a.parquet"
    sweep.run_sweep(small, out, 64, seed=1, progress=False)
    with pytest.raises(ValueError, match=r"holds another sweep \(seed 1 there, 2 now\)"):
        sweep.run_sweep(small, out, 64, seed=2, progress=False)
    with pytest.raises(ValueError, match=r"holds another sweep \(options"):
        sweep.run_sweep(small.with_options(t_end_s=0.03), out, 64, seed=1, progress=False)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="is not a sweep"):
        sweep.run_sweep(small, tmp_path / "other", 64, progress=False)


def test_progress_reports_designs_per_second_on_stderr(small, tmp_path, capsys):
    sweep.run_sweep(small, tmp_path / "p.parquet", 96, chunk=32, progress=True)
    err = capsys.readouterr().err
    assert "sweep: 96/96 designs (100 %)" in err and "designs/s" in err


def test_default_chunk_gives_tasks_of_at_least_100_ms_and_many_chunks():
    options = lms.Options(t_end_s=0.15)
    per_design = options.n_steps * 8 * sweep.COST_PER_MEMBER_STEP_S
    assert sweep.default_chunk(1_000_000, options, 8) == 4096
    assert sweep.default_chunk(20_000, options, 8) == 625  # 32 chunks
    short = lms.Options(t_end_s=0.001)
    chunk = sweep.default_chunk(1_000_000, short, 8)
    assert chunk * short.n_steps * 8 * sweep.COST_PER_MEMBER_STEP_S >= sweep.MIN_TASK_S > 4096 * 100 * 8 * sweep.COST_PER_MEMBER_STEP_S
    assert 625 * per_design >= sweep.MIN_TASK_S


# -- Dask -----------------------------------------------------------------------------------------------

def test_a_two_worker_local_cluster_gives_the_local_result_bit_for_bit(all_kinds, tmp_path):
    distributed = pytest.importorskip("distributed")
    space = all_kinds.with_options(t_end_s=0.02)
    local = sweep.run_sweep(space, tmp_path / "local.parquet", 2048, seed=5, chunk=512, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = sweep.run_sweep(space, tmp_path / "dask.parquet", 2048, seed=5, chunk=512, scheduler=client,
                                 progress=False)
        assert sweep.evaluation.threads_per_task(client) == max(1, (os.cpu_count() or 1) // 2)
    assert remote.chunks_run == local.chunks_run >= 4
    a, b = local.to_pandas(), remote.to_pandas()
    assert (~a["failed"]).sum() > 500
    pd.testing.assert_frame_equal(a, b, check_exact=True)


# -- Pareto fronts --------------------------------------------------------------------------------------

def _frame(rows, members=("a",)):
    frame = pd.DataFrame(rows)
    frame["failed"] = frame.get("failed", False)
    frame["lambda_sum"] = 1.0
    frame["beyond_length_energy_fraction"] = frame.get("beyond_length_energy_fraction", 0.0)
    for m in members:
        frame[f"max_crush_ratio_{m}"] = frame["max_crush_ratio"]
    for column in ("kinetic_energy_fraction_end",):
        frame[column] = 0.0
    return frame


def test_pareto_front_keeps_exactly_the_non_dominated_feasible_designs():
    frame = _frame({
        "peak_body_decel_g": [20.0, 30.0, 25.0, 20.0, 10.0, 40.0, 22.0, 10.0],
        "front_share":       [0.5, 0.8, 0.5, 0.6, 0.9, 0.9, 0.7, 0.95],
        "max_crush_ratio":   [0.5, 0.5, 0.5, 0.5, 1.2, 0.4, 0.5, 0.9],
        "body_stop_ms":      [80.0, 70.0, 80.0, 80.0, 60.0, 90.0, np.nan, 60.0],
        "failed": [False, False, False, False, False, False, False, True],
    })
    objectives = ("peak_body_decel_g", "front_share", "max_crush_ratio", "body_stop_ms")
    front = sweep.pareto_front(frame, objectives)
    # 0 is dominated by 3 (same peak, more share); 2 by 3; 4 breaks the crush constraint; 7 failed;
    # 6 (never stops) is kept: nothing beats its 22 g with 0.7 share at 0.5 L
    assert sorted(front.index) == [1, 3, 5, 6]
    assert sorted(sweep.pareto_front(frame, objectives, constrained=False).index) == [1, 3, 4, 5, 6]
    assert sorted(sweep.pareto_front(frame, ("peak_body_decel_g", "front_share")).index) == [1, 3, 5, 6]
    assert list(sweep.dominating(frame.iloc[:7], frame.iloc[0], objectives).index) == [3]
    # on peak and share alone the over-crushed 4 dominates 0 too
    assert list(sweep.dominating(frame.iloc[:7], frame.iloc[0], ("peak_body_decel_g", "front_share")).index) == [3, 4]
    with pytest.raises(ValueError, match="expected some of peak_body_decel_g"):
        sweep.pareto_front(frame, ("peak",))


def test_pareto_front_equals_brute_force_on_random_points():
    rng = np.random.default_rng(0)
    frame = _frame({"peak_body_decel_g": rng.random(400), "front_share": rng.random(400),
                    "max_crush_ratio": rng.random(400), "body_stop_ms": rng.random(400)})
    objectives = ("peak_body_decel_g", "front_share", "body_stop_ms")
    x = frame[list(objectives)].to_numpy() * np.array([1, -1, 1])
    brute = [i for i in range(len(x)) if not any(np.all(x[j] <= x[i]) and np.any(x[j] < x[i]) for j in range(len(x)))]
    assert sorted(sweep.pareto_front(frame, objectives).index) == brute and len(brute) > 5


# -- sensitivity ----------------------------------------------------------------------------------------

SENSITIVITY = f"""
dataset = "{DATASET}"
mode = "normal"

[options]
t_end_s = 0.03

[[parameter]]
name = "lambda:front_frame"
low = 0.3
high = 0.6

[[parameter]]
name = "lambda:radiator"
low = 0.01
high = 0.02

# the firewall (p = q = 1) never reaches its length: its s changes nothing but the last bits of k
[[parameter]]
name = "s:firewall"
low = 1.0
high = 2.0
"""


def test_sobol_indices_rank_the_parameters_and_converge_by_doubling(tmp_path):
    space = sweep.load_space(_write(tmp_path, SENSITIVITY))
    result = sensitivity.sobol_indices(space, 64, doublings=2, outputs=("peak_body_decel_g", "front_share"))
    assert result.designs == 64 * 5 and sorted(result.convergence["n"].unique()) == [16, 32, 64]
    s = result.indices.set_index(["output", "parameter"])
    for output in ("peak_body_decel_g", "front_share"):
        assert s.loc[(output, "lambda:front_frame"), "ST"] > 0.5
        assert s.loc[(output, "lambda:front_frame"), "ST_conf"] > 0
        assert abs(s.loc[(output, "s:firewall"), "ST"]) < 1e-6 and abs(s.loc[(output, "s:firewall"), "S1"]) < 1e-6
    # the N = 32 rows are those of a Saltelli sample of 32 evaluated on its own
    half = sensitivity.sobol_indices(space, 32, doublings=0, outputs=("peak_body_decel_g", "front_share"))
    pd.testing.assert_frame_equal(result.convergence[result.convergence["n"] == 32].drop(columns="n")
                                  .reset_index(drop=True), half.indices, check_exact=True)
    with pytest.raises(ValueError, match="expected a power of 2"):
        sensitivity.sobol_indices(space, 48)


def test_morris_screening_finds_the_inert_parameter(tmp_path):
    space = sweep.load_space(_write(tmp_path, SENSITIVITY))
    m = sensitivity.morris_screening(space, 6, outputs=("peak_body_decel_g",)).set_index("parameter")
    assert m.loc["lambda:front_frame", "mu_star"] > 1.0  # g per range
    assert m.loc["s:firewall", "mu_star"] < 1e-6 < m.loc["lambda:radiator", "mu_star"]
    assert m.index[0] == "lambda:front_frame"


def test_sensitivity_refuses_spaces_whose_designs_fail(all_kinds):
    with pytest.raises(ValueError, match=r"designs of .* did not run \(first: .*\); expected every design to run"):
        sensitivity.sobol_indices(all_kinds.with_options(t_end_s=0.01), 16, doublings=0)


# -- the command line --------------------------------------------------------------------------------------

def test_lms_sweep_writes_the_parquet_and_reports(small, tmp_path, capsys):
    out = tmp_path / "r.parquet"
    assert main(["sweep", small.path, "--n", "64", "--out", str(out), "--sampler", "lhs", "--seed", "2",
                 "--quiet"]) == 0
    assert f"wrote 64 designs in 1 chunks to {out}" in capsys.readouterr().out
    expected = sweep.evaluate(small, small.sample(64, "lhs", 2))
    pd.testing.assert_frame_equal(sweep.read_sweep(out), expected, check_exact=True)


def test_lms_sweep_names_a_bad_space_file_in_one_error(tmp_path, capsys):
    path = _write(tmp_path, SMALL.replace('"lambda:torque_box"', '"lambda:hood"'))
    assert main(["sweep", str(path), "--n", "8", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"lms: error: space {path} is invalid (1 problem(s)):")
    assert "line 14, [[parameter]] 2, key 'name': value 'lambda:hood': expected" in err and "one of torque_box" in err
    assert main(["sweep", str(tmp_path / "space.toml"), "--out", str(tmp_path / "y")]) == 2
    assert "--n is required with --sampler sobol" in capsys.readouterr().err


def test_rounding_noise_in_an_objective_does_not_make_a_design_better():
    # two designs alike but for a front share of 1e-16 against -1e-16 (the noise of the energy sums):
    # neither dominates, while a real difference does
    frame = _frame({"peak_body_decel_g": [100.0, 100.0, 100.0], "front_share": [1e-16, -1e-16, 0.01],
                    "max_crush_ratio": [0.9, 0.9, 0.9], "body_stop_ms": [30.0, 30.0, 31.0]})
    assert sorted(sweep.pareto_front(frame).index) == [0, 1, 2]
    assert sorted(sweep.pareto_front(frame, ("peak_body_decel_g", "front_share")).index) == [2]
    assert sweep.meets_constraints(_frame({"peak_body_decel_g": [1.0, 1.0], "front_share": [0.0, 0.0],
                                           "max_crush_ratio": [1.0, 1.01], "body_stop_ms": [1.0, 1.0]})).tolist() == [
        True, False]


@pytest.mark.parametrize("argv,message", [
    (["--n", "1000000000000"], "--n = 1000000000000: expected an integer from 1 to 100,000,000"),
    (["--n", "0"], "--n = 0: expected an integer from 1"),
    (["--n", "ten"], "--n = ten: expected an integer from 1"),
    (["--n", "8", "--chunk", "0"], "--chunk = 0: expected an integer >= 1"),
    (["--n", "8", "--seed", "-1"], "--seed = -1: expected an integer >= 0"),
    ([], "--n is required with --sampler sobol"),
])
def test_cli_sweep_options_are_named(tmp_path, capsys, argv, message):
    from lms.cli import main

    out = tmp_path / "s.parquet"
    assert main(["sweep", str(ROOT / "data" / "spaces" / "paper-lambdas.toml"), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_cli_sweep_output_under_a_file_is_refused_before_sampling(tmp_path, capsys):
    from lms.cli import main

    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "s.parquet"
    assert main(["sweep", str(ROOT / "data" / "spaces" / "paper-lambdas.toml"), "--n", "8", "--out", str(out)]) == 2
    assert f"--out = {out}: expected a path under a folder" in capsys.readouterr().err
