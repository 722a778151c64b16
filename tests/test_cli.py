"""The CLI's JSON contract, history file and errors."""
import itertools
import json
import subprocess
import sys

import pandas as pd
import pytest

import lms
from lms.cli import main

MEMBERS = ["torque_box", "front_frame", "drive_line", "sheet_metal", "firewall", "radiator",
           "engine_mount", "transmission_mount"]
MASSES = ["body", "engine", "suspension", "bumper"]


def run_json(capsys, *args):
    assert main(["run", *args, "--json"]) == 0
    out = capsys.readouterr().out
    return json.loads(out)  # exactly one object: json.loads fails on trailing data


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming", list(itertools.product(lms.UNLOADING, lms.BOTTOMING)))
def test_json_contract(capsys, dataset, mode, unloading, bottoming):
    out = run_json(capsys, "--mode", mode, "--unloading", unloading, "--bottoming", bottoming, "--t-end", "0.12")
    assert out["mode"] == mode
    assert out["options"]["unloading"] == unloading and out["options"]["bottoming"] == bottoming
    for key in ("peak_body_decel_g", "peak_time_ms", "energy_closure_error", "kinetic_energy_fraction_end"):
        assert isinstance(out[key], float)
    assert out["body_stop_ms"] is None or isinstance(out["body_stop_ms"], float)
    assert list(out["members"]) == MEMBERS
    design = dataset.design(mode)
    result = lms.simulate(design, lms.Options(unloading=unloading, bottoming=bottoming, t_end_s=0.12))
    assert out["peak_body_decel_g"] == result.peak_body_decel_g
    for member, values in out["members"].items():
        assert set(values) >= {"lambda", "energy_fraction", "max_deformation_m", "consumed_ms"}
        assert values["lambda"] == design.member(member).energy_index
        assert values["energy_fraction"] == result.members.loc[member, "energy_fraction"]


def test_history_csv(tmp_path, capsys):
    path = tmp_path / "out" / "normal.csv"
    assert main(["run", "--mode", "normal", "--t-end", "0.01", "--history", str(path)]) == 0
    assert "peak body deceleration" in capsys.readouterr().out
    frame = pd.read_csv(path)
    assert frame.columns[0] == "t_s"
    for mass in MASSES:
        for column in (f"x_{mass}_m", f"v_{mass}_mps", f"a_{mass}_mps2"):
            assert column in frame
    for member in MEMBERS:
        assert f"deformation_{member}_m" in frame and f"force_{member}_N" in frame
    assert len(frame) == 101  # every 10th step of 1000 by default
    assert [p.name for p in path.parent.iterdir()] == ["normal.csv"]  # no temporary left behind


@pytest.mark.parametrize(
    "args,text",
    [
        (["run", "--mode", "normal", "--unloading", "plastic"], "invalid choice: 'plastic'"),
        (["run", "--mode", "sideways"], "unknown mode 'sideways'"),
        (["run", "--mode", "normal", "--dt", "-1"], "dt_s = -1.0"),
        (["run", "--mode", "normal", "--v0", "abc"], "invalid float value: 'abc'"),
        (["run"], "the following arguments are required: --mode"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(capsys, args, text):
    with pytest.raises(SystemExit) as info:
        code = main(args)
        raise SystemExit(code)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("lms: error: ")
    assert text in err


def test_bad_dataset_exits_2_and_writes_nothing(tmp_path, dataset_copy, capsys):
    path = dataset_copy / "masses.csv"
    path.write_text(path.read_text().replace("750", "-750"))
    history = tmp_path / "h.csv"
    assert main(["run", "--mode", "normal", "--dataset", str(dataset_copy), "--history", str(history)]) == 2
    err = capsys.readouterr().err
    assert "masses.csv, row 1, column mass_kg: value '-750': expected a finite number > 0 [kg]" in err
    assert not history.exists()


def test_console_script_runs():
    done = subprocess.run([sys.executable, "-m", "lms.cli", "run", "--mode", "reversed", "--json", "--t-end", "0.05"],
                          capture_output=True, text=True, check=True)
    assert json.loads(done.stdout)["mode"] == "reversed"
