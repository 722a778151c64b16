"""Fitting the LMS to a crash test: reproducible, honestly re-simulated, inside the members, runnable."""
import dataclasses
import json
import shutil

import numpy as np
import pandas as pd
import pytest

import lms
from lms import cli
from lms.crashtests import fit, predict, pulse
from lms.views import plots
from lms.crashtests.read import NHTSA_10146, CrashTestError, read_nhtsa
from lms.jsonout import rounded
from lms.crashtests.pulse import STANDARD_GRAVITY, cfc_filter, pulse_metrics, rear_seat_pulse
from lms.crashtests.rating import iso18571

T_END = 0.1  # a shortened crash: the measured pulse is over by 95 ms
OPTIONS = lms.Options(t_end_s=T_END)
# a tiny search, held at the test's speed alone: three generations do not find a car that keeps its load
# paths over 30-70 km/h (the range checks have their own tests in test_physical_fit.py)
BUDGET = dict(popsize=2, maxiter=3, speed_range_kmh=None)


@pytest.fixture(scope="module")
def camry():
    return read_nhtsa(NHTSA_10146)


@pytest.fixture(scope="module")
def fitted(camry):
    return fit.fit_test(camry, topology="paper", options=OPTIONS, seed=1, **BUDGET)


def test_the_fit_is_reproducible_for_a_seed(camry, fitted):
    again = fit.fit_test(camry, topology="paper", options=OPTIONS, seed=1, **BUDGET)
    assert again.design == fitted.design
    assert again.objective == fitted.objective
    pd.testing.assert_frame_equal(again.parameters, fitted.parameters)
    pd.testing.assert_frame_equal(again.generations.drop(columns="elapsed_s"),
                                  fitted.generations.drop(columns="elapsed_s"))
    other = fit.fit_test(camry, topology="paper", options=OPTIONS, seed=2, **BUDGET)
    assert other.design != fitted.design  # the seed matters: the test above can fail


def test_the_design_re_simulated_gives_the_scores_and_metrics_it_reports(camry, fitted):
    # the search's own number for the best design equals the single re-simulation's (the batch's runs are
    # bit for bit the single run's; the batch reduces many rows at once, so the last digit may differ)
    assert fitted.search_objective == pytest.approx(fitted.objective, rel=1e-12)
    assert fitted.objective < fitted.start.objective
    # independently: simulate, filter as the test is filtered (zeros before first contact), rate
    result = lms.simulate(fitted.design, fitted.comparison.options)
    h = result.to_pandas()
    t = h["t_s"].to_numpy()
    step = t[1] - t[0]
    lead = int(round(pulse.LEAD_S / step))
    padded_t = np.concatenate([-step * np.arange(lead, 0, -1), t])
    measured = fit.measured_pulses(camry)
    assert measured["body"].equals(rear_seat_pulse(camry))
    for mass in ("body", "engine"):
        decel = -h[f"a_{mass}_mps2"].to_numpy() / STANDARD_GRAVITY
        simulated = cfc_filter(padded_t, np.concatenate([np.zeros(lead), decel]), 60)[lead:]
        np.testing.assert_array_equal(simulated, fitted.comparison.pulses[f"simulated_{mass}_g"])
        rating = iso18571(measured.index, measured[mass], simulated, comparison_t_s=t, t_start_s=0.0, t_end_s=T_END)
        assert rating == fitted.ratings[mass]
        on_t = np.interp(t, measured.index.to_numpy(), measured[mass].to_numpy())
        error = np.sqrt(np.mean((simulated - on_t) ** 2)) / np.abs(on_t).max()
        assert error == pytest.approx(fitted.comparison.errors[mass], rel=1e-12)
        metrics = pulse_metrics(t, simulated, camry.impact_speed_mps)
        assert metrics.to_dict() == fitted.comparison.metrics[mass]["simulated"].to_dict()
        inside = (measured.index >= 0) & (measured.index <= T_END + 1e-12)
        seen = pulse_metrics(measured.index[inside], measured[mass][inside], camry.impact_speed_mps)
        assert seen.to_dict() == fitted.comparison.metrics[mass]["measured"].to_dict()
    # J by hand from its terms: the whole-crash objective's weights, over the terms the test measures
    errors, w = fitted.comparison.errors, fit.OBJECTIVES["whole"]
    # the Camry measures every term (body, engine, crush, rebound) and the residual crush, a target outside J
    assert set(errors) == set(w) | {"residual_crush"} and fitted.comparison.terms.loc["residual_crush", "weight"] == 0
    assert fitted.objective == pytest.approx(sum(w[k] * errors[k] for k in w) / sum(w.values()), rel=1e-12)
    terms = fitted.comparison.terms
    body = fitted.comparison.metrics["body"]
    assert terms.loc["dynamic_crush", "simulated"] == body["simulated"].dynamic_crush_m
    assert terms.loc["rebound", "simulated"] == body["simulated"].rebound_mps
    assert terms.loc["residual_crush", "simulated"] == fit.permanent_set(fitted.comparison.result)[0]
    assert terms.loc["residual_crush", "measured"] == pytest.approx(np.mean([0.380, 0.466, 0.511, 0.518, 0.489, 0.370]))
    assert errors["dynamic_crush"] == pytest.approx(abs(body["simulated"].dynamic_crush_m - body["measured"].dynamic_crush_m)
                                                    / body["measured"].dynamic_crush_m, rel=1e-12)
    assert errors["rebound"] == pytest.approx(abs(body["simulated"].rebound_mps - body["measured"].rebound_mps)
                                              / camry.impact_speed_mps, rel=1e-12)


def test_members_stay_inside_their_lengths(fitted):
    result = lms.simulate(fitted.design, fitted.comparison.options)
    assert (result.members["max_crush_ratio"] <= 1.0).all()
    assert result.beyond_length_energy_fraction <= 0.01
    assert fitted.comparison.feasible and fitted.objective < fit.CONSTRAINT_FLOOR
    # the paper's car at the test's speed and mass is not: its radiator is crushed far past its length
    assert not fitted.start.feasible and fitted.start.objective > fit.CONSTRAINT_FLOOR


def test_a_design_breaking_the_constraints_never_beats_one_that_keeps_them():
    errors = np.array([[fit.CAP * 5, fit.CAP * 5], [1e-9, 1e-9], [0.0, 0.0]])  # worst inside, then two outside
    violations = np.array([[0.0, 0.0], [1e-12, 0.0], [0.0, 1e-6]])
    j = fit._objective(errors, [0.8, 0.2], violations, np.array([False, False, False]))
    assert j[0] == fit.CAP and j[0] < fit.CONSTRAINT_FLOOR <= j[1] < j[2]
    assert fit._objective(errors[:1], [0.8, 0.2], violations[:1], np.array([True]))[0] == fit.NOT_RUN


def test_the_fitted_parameters_are_the_designs(fitted, camry):
    d = fitted.design
    assert d.mode == fit.FITTED_MODE and d.v0_mps == camry.impact_speed_mps
    assert sum(m.energy_index for m in d.members) == pytest.approx(1.0, abs=1e-12)  # eq. 16
    p = fitted.parameters
    assert p.loc[p.parameter == "gamma", "fitted"].item() == d.gamma
    for row in p[p.parameter == "crush_length_m"].itertuples():
        assert row.fitted == d.member(row.member).crush_length_m and row.low <= row.fitted <= row.high
    for row in p[p.parameter == "lambda"].itertuples():
        assert row.fitted == d.member(row.member).energy_index
    bounds = fitted.comparison.bounds.set_index(["parameter", "applies_to"])
    assert bounds.loc[("gamma", "all"), "low"] <= d.gamma <= bounds.loc[("gamma", "all"), "high"]
    for row in p[p.parameter == "p"].itertuples():  # crush members are plastic: p within the bounds file's range
        assert row.fitted == d.member(row.member).p and 0.02 <= row.fitted <= 0.20
        assert d.member(row.member).q >= row.fitted
    for m in ("engine_mount", "transmission_mount"):  # mounts are short
        assert d.member(m).crush_length_m <= 0.10
    for row in bounds.loc["path_length_m"].itertuples():  # every chain within the car's room, from the EV5
        assert row.value <= row.high + 1e-9
    assert bounds.loc[("path_length_m", "body: sheet_metal"), "high"] == pytest.approx(1.365)
    assert bounds.loc[("path_length_m", "engine: radiator"), "high"] == pytest.approx(0.633)
    assert sum(m.mass_kg for m in d.masses) == pytest.approx(camry.test_mass_kg, rel=1e-12)
    assert [m.mass_kg / camry.test_mass_kg for m in d.masses] == pytest.approx([0.75, 0.17, 0.07, 0.01], rel=1e-12)


def test_only_the_members_asked_for_are_fitted(camry):
    start = fit.car_design(camry)
    found = fit.fit_test(camry, topology="paper", options=OPTIONS, members=["sheet_metal", "radiator", "front_frame"],
                         lengths=["radiator"], popsize=2, maxiter=1, seed=0)
    for member in start.members:
        got = found.design.member(member.id)
        if member.id not in ("sheet_metal", "radiator", "front_frame"):
            assert got.energy_index == member.energy_index
        if member.id != "radiator":
            assert got.crush_length_m == member.crush_length_m
    # the fitted λ share what the others leave: Σλ = 1 (eq. 16), whatever the start design's sum (1.018)
    assert sum(m.energy_index for m in found.design.members) == pytest.approx(1.0, abs=1e-12)
    crush = [m.id for m in start.members if not m.two_way]  # p: every one-way member, from the bounds file
    assert list(found.parameters["parameter"]) == ["lambda"] * 3 + ["gamma", "crush_length_m"] + ["p"] * len(crush)


def test_the_fitted_dataset_loads_and_runs_through_the_cli(fitted, tmp_path, capsys):
    overlay = plots.fit_overlays(fitted.comparison)
    written = fit.write_fit(tmp_path / "fitted", fitted, {"overlay.png": overlay})
    assert {p.name for p in written} >= {"masses.csv", "members.csv", "fit.json", "pulses.csv", "overlay.png"}
    assert lms.load_dataset(tmp_path / "fitted").design("fitted") == fitted.design
    assert cli.main(["run", "--dataset", str(tmp_path / "fitted"), "--mode", "fitted", "--t-end", str(T_END),
                     "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["peak_body_decel_g"] == rounded(fitted.result.peak_body_decel_g)
    assert out["options"]["dt_s"] == fitted.comparison.options.dt_s
    assert json.loads((tmp_path / "fitted" / "fit.json").read_text())["iso18571"]["body"]["overall"] == \
        rounded(fitted.ratings["body"].overall)


def test_lms_fit_json_prints_parameters_scores_and_metrics(tmp_path, capsys):
    out_dir = tmp_path / "out"
    assert cli.main(["fit", "--test", str(NHTSA_10146), "--t-end", "0.08", "--popsize", "1", "--maxiter", "1",
                     "--out", str(out_dir), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert set(summary["parameters"]["members"]) == set(fit.start_design().member_ids)  # fwd-transverse
    assert summary["search"]["topology"] == "fwd-transverse" and summary["objective_name"] == "whole"
    assert summary["options"]["unloading"] == "elastic" and summary["options"]["bottoming"] == "elastic"
    assert summary["test"]["vehicle"]["residual_crush_average_m"] == pytest.approx(0.455667, abs=1e-6)
    assert {b["parameter"] for b in summary["bounds"]} == {"gamma", "crush_length_m", "p", "clearance_m",
                                                            "path_length_m"}
    assert all(isinstance(b["active"], bool) for b in summary["bounds"])
    assert {t["target"] for t in summary["targets"]} == {"body ISO/TS 18571 >= 0.80", "dynamic crush within 5 %",
                                                         "rebound within 0.5 m/s", "residual crush within 15 %"}
    assert set(summary["terms"]) == set(fit.OBJECTIVES["whole"]) | {"residual_crush"}  # a target, weight 0
    assert summary["terms"]["residual_crush"]["weight"] == 0
    for values in summary["parameters"]["members"].values():
        assert {"lambda", "crush_length_m", "steady_force_N", "max_crush_ratio"} <= set(values)
    assert isinstance(summary["parameters"]["gamma"], float)
    for mass in ("body", "engine"):
        rating = summary["iso18571"][mass]
        assert {"corridor", "phase", "magnitude", "slope", "overall", "grade"} <= set(rating)
        for side in ("measured", "simulated"):
            assert {"peak_g", "time_to_zero_velocity_s", "dynamic_crush_m", "rebound_mps", "olc_g"} <= \
                set(summary["metrics"][mass][side])
    assert summary["window_s"] == [0.0, 0.08]
    assert f"wrote {out_dir / 'masses.csv'}" in captured.err and f"wrote {out_dir / 'fit.json'}" in captured.err
    laws = ["--unloading", "elastic", "--bottoming", "elastic", "--two-way", "prandtl"]  # the fit's, as its closing line says
    assert f"lms run --dataset {out_dir} --mode fitted {' '.join(laws)}" in captured.err
    assert cli.main(["run", "--dataset", str(out_dir), "--mode", "fitted", "--t-end", "0.08", *laws, "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == summary["result"]  # the fitted car, as `lms run` runs it
    assert cli.main(["fit", "--test", str(NHTSA_10146), "--t-end", "0.08", "--popsize", "1", "--maxiter", "1"]) == 0
    table = capsys.readouterr().out
    assert "ISO 18571" in table and "dynamic crush" in table and "gamma" in table


def test_the_cli_the_pipeline_and_the_notebook_state_the_fits_defaults():
    import importlib.util
    from pathlib import Path

    import nbformat

    parser = cli.build_parser()
    args = parser.parse_args(["fit", "--test", "x"])
    assert int(args.popsize) == fit.POPSIZE and int(args.maxiter) == fit.MAXITER
    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location("reproduce", root / "pipelines" / "reproduce.py")
    pipeline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pipeline)
    assert pipeline.CRASH_TEST_BUDGET == {"popsize": fit.POPSIZE, "maxiter": fit.MAXITER}
    nb = nbformat.read(root / "notebooks" / "crash-test.ipynb", as_version=4)
    parameters = {}
    exec(next(c.source for c in nb.cells if "parameters" in c.metadata.get("tags", [])), parameters)
    assert (parameters["popsize"], parameters["maxiter"], parameters["seed"]) == (fit.POPSIZE, fit.MAXITER, 0)
    assert parameters["speeds_kmh"] == list(fit.PREDICTION_RANGE_KMH)
    assert parameters["topologies"][0] == fit.DEFAULT_TOPOLOGY
    low, high, step = fit.PREDICTION_RANGE_KMH
    assert parser.parse_args(["predict", "--dataset", "x"]).speeds == \
        f"{low:g}:{high:g}:{step:g}"
    text = " ".join(cli.FIT_OBJECTIVE.split())
    w = fit.OBJECTIVES["whole"]
    assert (f"J = ({w['body']:.1f} e_body + {w['engine']:g} e_engine + {w['dynamic_crush']:.1f} e_crush + "
            f"{w['rebound']:.1f} e_rebound)") in text and set(w) == {"body", "engine", "dynamic_crush", "rebound"}
    assert "J = 0.8 e_body + 0.2 e_engine" in text and fit.OBJECTIVES["pulses"] == {"body": 0.8, "engine": 0.2}
    assert f"{fit.CONSTRAINT_FLOOR:g} + {fit.PENALTY:g} * sum(violations)" in text
    from lms.crashtests import bounds

    rows = {(b.parameter, b.applies_to): b for b in bounds.read_bounds("physical").rows}
    length, mount, p = rows[("crush_length_m", "crush")], rows[("crush_length_m", "mount")], rows[("p", "crush")]
    assert (f"lengths {length.low:.2f}-{length.high:.1f} m, mounts {mount.low:.2f}-{mount.high:.2f} m, "
            f"p {p.low:.2f}-{p.high:.2f}") in text
    legacy = {(b.parameter, b.applies_to): b for b in bounds.read_bounds("legacy").rows}
    assert f"lengths {legacy[('crush_length_m', 'all')].low:g}-{legacy[('crush_length_m', 'all')].high:g} m" in text
    assert args.topology == fit.DEFAULT_TOPOLOGY and args.unloading == fit.FIT_OPTIONS.unloading
    assert args.bottoming == fit.FIT_OPTIONS.bottoming and args.bounds == "physical" and args.objective == "whole"


@pytest.fixture
def no_engine(tmp_path):
    copy = tmp_path / "nhtsa-10146"
    shutil.copytree(NHTSA_10146, copy)
    (copy / "v10146.095").unlink()
    return copy


@pytest.fixture
def no_body(tmp_path):
    copy = tmp_path / "nhtsa-10146-no-body"
    shutil.copytree(NHTSA_10146, copy)
    (copy / "v10146.093").unlink()
    return copy


def test_a_test_without_an_engine_channel_fits_the_body_alone(no_engine):
    found = fit.fit_test(no_engine, topology="paper", options=OPTIONS, **BUDGET)
    assert list(found.comparison.ratings) == ["body"] and "engine" not in found.comparison.weights
    assert found.settings["channels"] == {"body": fit.CHANNELS["body"]}


def test_a_test_without_the_body_channels_is_one_clear_error(no_body, capsys, tmp_path):
    with pytest.raises(fit.FitError, match=r"lacks the channel 'LEFT REAR SEAT CROSSMEMBER X' of the body pulse"):
        fit.fit_test(no_body, options=OPTIONS, **BUDGET)
    assert cli.main(["fit", "--test", str(no_body), "--out", str(tmp_path / "never"), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "LEFT REAR SEAT CROSSMEMBER X" in lines[0] and lines[0].startswith("lms: error: ")
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("args, expected", [
    (["--test", "no/such/folder"], "no/such/folder: expected a folder holding an NHTSA .EV5 header"),
    (["--test", str(NHTSA_10146), "--popsize", "0"], "--popsize = 0: expected an integer from 1 to 1,000"),
    (["--test", str(NHTSA_10146), "--popsize", "1000000000"], "--popsize = 1000000000: expected an integer from 1"),
    (["--test", str(NHTSA_10146), "--topology", "tricycle"], "topology = 'tricycle': expected one of"),
    (["--test", str(NHTSA_10146), "--objective", "vibes"], "--objective = vibes: expected one of whole, pulses"),
    (["--test", str(NHTSA_10146), "--mass", "1000"], "--mass: expected only with --pulse"),
    (["--test", str(NHTSA_10146), "--maxiter", "many"], "--maxiter = many: expected an integer"),
    (["--test", str(NHTSA_10146), "--members", "wing"], "--members = wing: expected comma-separated member ids"),
    (["--test", str(NHTSA_10146), "--lengths", "torque_box,spoiler"], "--lengths = torque_box,spoiler: expected"),
    (["--test", str(NHTSA_10146), "--t-end", "0.5"], "--t-end = 0.5: expected at most the test's last sample"),
    (["--test", str(NHTSA_10146), "--unloading", "soft"], "--unloading = soft: expected one of"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, args, expected):
    assert cli.main(["fit", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and expected in captured.err, captured.err


def test_an_output_folder_that_is_a_file_is_refused_before_the_fit(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("mine")
    assert cli.main(["fit", "--test", str(NHTSA_10146), "--out", str(target)]) == 2
    assert "--out = " in capsys.readouterr().err and target.read_text() == "mine"


def test_car_design_scales_the_masses_and_refuses_conflicts(camry):
    car = fit.car_design(camry)
    assert car.v0_mps == camry.impact_speed_mps
    assert [m.mass_kg for m in car.masses] == pytest.approx([1289.25, 292.23, 120.33, 17.19], rel=1e-12)
    given = fit.car_design(camry, masses={"body": 1200.0, "engine": 250.0, "suspension": 100.0, "bumper": 20.0})
    assert given.mass("engine").mass_kg == 250.0
    with pytest.raises(ValueError, match="not both"):
        fit.car_design(camry, masses={"body": 1.0}, mass_fractions={"body": 1.0})
    with pytest.raises(ValueError, match="summing to 1"):
        fit.car_design(camry, mass_fractions={"body": 0.7, "engine": 0.2, "suspension": 0.05, "bumper": 0.01})
    with pytest.raises(KeyError, match="missing bumper"):
        fit.car_design(camry, mass_fractions={"body": 0.76, "engine": 0.17, "suspension": 0.07})
    with pytest.raises(fit.FitError, match="states no impact speed"):
        fit.car_design(dataclasses.replace(camry, impact_speed_kmh=None))


def test_a_missing_test_folder_raises_the_readers_error(tmp_path):
    with pytest.raises(CrashTestError, match="expected a folder"):
        fit.fit_test(tmp_path / "nothing", **BUDGET)


def test_predictions_keep_the_cars_forces_and_grow_with_speed(fitted):
    car = fitted.design
    slow = predict.at_speed(car, 40 / 3.6)
    np.testing.assert_allclose(lms.tune(slow).steady_force_n, lms.tune(car).steady_force_n, rtol=1e-12)
    table = fitted.predictions((64.0, 40.0, 48.0))
    assert list(table["speed_kmh"]) == [40.0, 48.0, 57.09, 64.0]  # with the test's own speed, sorted
    assert list(table["kind"]) == ["prediction", "prediction", "fit", "prediction"]
    assert table["v0_mps"].tolist() == pytest.approx([40 / 3.6, 48 / 3.6, 57.09 / 3.6, 64 / 3.6])
    assert np.all(np.diff(table["dynamic_crush_m"]) > 0)
    again = predict.predict(slow, [40.0], fitted.comparison.options)
    assert again["peak_g"].item() == table["peak_g"].iloc[0]
    at_test = table[table["kind"] == "fit"].iloc[0]  # the fitted run itself, at the test's speed
    assert at_test["peak_g"] == fitted.comparison.metrics["body"]["simulated"].peak_g
    assert at_test["dynamic_crush_m"] == fitted.comparison.metrics["body"]["simulated"].dynamic_crush_m
    assert predict.records(table.assign(olc_g=np.nan))[0]["olc_g"] is None
    with pytest.raises(ValueError, match="expected a finite speed"):
        predict.at_speed(car, 0.0)


def test_filtered_decel_of_a_batch_equals_each_record(fitted):
    p = fitted.comparison.pulses
    t = p["t_s"].to_numpy()
    a = np.stack([np.sin(t * 300.0), np.cos(t * 90.0) * 50.0])
    both = pulse.filtered_decel(t, a)
    np.testing.assert_array_equal(both[0], pulse.filtered_decel(t, a[0]))
    np.testing.assert_array_equal(both[1], pulse.filtered_decel(t, a[1]))


def test_the_report_section_states_the_fit_its_scores_and_predictions(fitted):
    from lms.views import report

    summary = {**fitted.to_dict(), "predictions": predict.records(fitted.predictions())}
    text = report.crash_test_section({"summary": summary, "figures": {"overlay": "figures/crash-test/fit_overlay.png"}})
    body = fitted.ratings["body"]
    assert "## Crash test: the LMS fitted to NHTSA test 10146" in text
    assert f"| body (fitted) | {body.corridor:.3f} | {body.phase:.3f} | {body.magnitude:.3f} | {body.slope:.3f} | " \
           f"{body.overall:.3f} | {body.grade} |" in text
    assert f"γ = {report._num(fitted.design.gamma)}" in text
    assert text.count("**prediction**") == 3 and "fit (the test's speed)" in text
    assert "**What limits the fit.**" in text and fit.limitations(summary)[0] in text
    assert "![overlay](figures/crash-test/fit_overlay.png)" in text
    measured_peak = fitted.comparison.metrics["body"]["measured"].peak_g
    assert f"| peak [g] | {report._num(measured_peak)} |" in text


def test_limitations_are_drawn_from_the_numbers(fitted):
    summary = fitted.to_dict()
    rows = predict.records(fitted.predictions())
    fit_row = next(r for r in rows if r["kind"] == "fit")
    calm = dict(fit_row, kind="prediction", speed_kmh=30.0, v0_mps=30 / 3.6, max_crush_ratio=0.5,
                beyond_length_energy_fraction=0.0)
    crushed = dict(calm, speed_kmh=90.0, v0_mps=25.0, max_crush_ratio=1.3, most_crushed="radiator",
                   beyond_length_energy_fraction=0.04)
    plain = " ".join(fit.limitations({**summary, "predictions": [fit_row, calm]}))
    assert "bottoms out" not in plain and "Predictions over 30–57.09 km/h" in plain
    said = " ".join(fit.limitations({**summary, "predictions": [fit_row, calm, crushed]}))
    assert "From 90 km/h a member bottoms out (at 90 km/h the radiator to 1.30 L, 4.0 % of E0 beyond" in said
    # members ranked by the energy they give back, then every member's share of E0 absorbed
    members = summary["parameters"]["members"]
    first = max(members, key=lambda m: members[m]["returned_energy_fraction"])
    assert (f"Energy returned (a member's largest work less its last, share of E0): {first} "
            f"{100 * members[first]['returned_energy_fraction']:.1f} %") in said
    assert "offset or oblique loading" in said and "strain-rate effects" in said and "the occupant" in said
    body = fitted.ratings["body"]
    lines = fit.limitations(summary)
    assert lines[0].startswith(f"The fitted body pulse rates {body.overall:.3f} ({body.grade})")
    weakest = min(fit.SUBSCORES, key=lambda k: getattr(body, k))
    assert f"Body: its weakest sub-score is {weakest} ({getattr(body, weakest):.3f};" in said
    targets = next(line for line in lines if line.startswith("Targets: "))
    for target in fitted.comparison.targets():
        assert f"{target['target']}: {'met' if target['met'] else 'MISSED'}" in targets
    gamma = next(b for b in summary["bounds"] if b["parameter"] == "gamma")
    at_bound = dict(summary, bounds=[dict(gamma, value=gamma["high"], active=True)])
    assert f"gamma of all = {gamma['high']:.3g} (range {gamma['low']:g}–{gamma['high']:g})" in \
        " ".join(fit.limitations(at_bound))


def test_the_fit_table_says_the_springback_of_a_test_with_a_residual_crush(camry, fitted):
    # `lms fit`'s text: under the targets, where the test's body separates against its residual crush
    whole = fit.fit_test(camry, popsize=1, maxiter=1, speed_range_kmh=None)  # the full 150 ms window
    sb, model = whole.comparison.springback, whole.comparison.metrics["body"]["simulated"]
    text = cli.fit_table(whole)
    line = next(line for line in text.splitlines() if line.startswith("  the test's body separates at"))
    assert (f"at {sb.separation_crush_m:.3f} m of crush (simulated {model.separation_crush_m:.3f} m), "
            f"{100 * (sb.separation_over_residual - 1):.0f} % above its residual crush: "
            f"{sb.after_separation_m:.3f} m of springback came after") in line
    assert text.index("target residual crush") < text.index("the test's body separates at")
    # over a 100 ms window the test's body has not separated yet (at 113 ms): no split is stated
    assert fitted.comparison.metrics["body"]["measured"].separation_time_s is None
    assert fitted.comparison.springback is None and "separates at" not in cli.fit_table(fitted)
