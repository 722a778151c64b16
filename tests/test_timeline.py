"""Rerun recordings: series equal the history sample for sample, blueprint, `rerun rrd verify`."""
import contextlib
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import lms
from lms.studies import study
from lms.views import timeline
from lms.cli import main as cli_main


@pytest.fixture(scope="module")
def results(dataset):
    return study.run_modes(dataset, lms.Options(t_end_s=0.08))


@pytest.fixture(scope="module")
def recording(results, tmp_path_factory):
    return timeline.save_recording(results, tmp_path_factory.mktemp("rrd") / "both.rrd")


def test_series_equal_history(results, recording):
    series = timeline.read_series(recording)
    for mode, result in results.items():
        h = result.to_pandas()
        t = h["t_s"].to_numpy()
        for mass in result.design.masses:
            for leaf, column, _, scale in timeline.MASS_SERIES:
                times, values = series[f"/{mode}/masses/{mass.id}/{leaf}"]
                assert np.allclose(times, t, rtol=0, atol=1e-9)  # the timeline is in integer nanoseconds
                assert np.array_equal(values, h[column.format(mass.id)].to_numpy() * scale)
        for member in result.design.members:
            for leaf, column, _, scale in timeline.MEMBER_SERIES:
                _, values = series[f"/{mode}/members/{member.id}/{leaf}"]
                assert np.array_equal(values, h[column.format(member.id)].to_numpy() * scale)
        _, decel = series[f"/{mode}/body/deceleration"]
        assert np.array_equal(decel, -h["a_body_mps2"].to_numpy() / lms.model.kernel.G)
        _, kinetic = series[f"/{mode}/energy/kinetic"]
        assert np.array_equal(kinetic, h["kinetic_energy_J"].to_numpy() * 1e-3)
        _, limit = series[f"/{mode}/body/limit"]
        assert np.all(limit == 32.0)


def test_schematic_moves_with_the_masses(results, recording):
    from rerun.chunk import RrdReader

    centers = {}
    for chunk in RrdReader(str(recording)).stream():
        if chunk.entity_path == "/normal/schematic/masses" and "time" in chunk.timeline_names:
            batch = chunk.to_record_batch()
            centers.setdefault("rows", []).extend(batch.column("Boxes2D:centers").to_pylist())
    rows = centers["rows"]
    h = results["normal"].to_pandas()
    assert len(rows) == len(h)
    body_x = np.array([row[0][0] for row in rows])
    x0 = timeline.layout(results["normal"].design)["body"][0]
    assert np.allclose(body_x, x0 + h["x_body_m"].to_numpy(), atol=1e-6)  # stored as float32


def test_recording_holds_a_blueprint(recording):
    assert timeline.has_blueprint(recording)


def test_rerun_rrd_verify_accepts_the_file(recording):
    exe = timeline.rerun_executable()
    assert exe, "the rerun CLI ships with rerun-sdk"
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    subprocess.run([exe, "analytics", "disable"], capture_output=True, env=env, timeout=60)
    done = subprocess.run([exe, "rrd", "verify", str(recording)], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "verified without error" in done.stdout + done.stderr


def test_cli_writes_a_recording(tmp_path, capsys):
    path = tmp_path / "normal.rrd"
    assert cli_main(["run", "--mode", "normal", "--t-end", "0.02", "--rerun", str(path)]) == 0
    assert path.is_file() and timeline.has_blueprint(path)
    assert "/normal/masses/body/velocity" in timeline.read_series(path)
    assert [p.name for p in tmp_path.iterdir()] == ["normal.rrd"]


def test_view_without_display_says_what_to_do(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    path = tmp_path / "r.rrd"
    assert cli_main(["run", "--mode", "normal", "--t-end", "0.01", "--rerun", str(path)]) == 0
    capsys.readouterr()
    assert cli_main(["view", str(path)]) == 2
    assert "lms view --web" in capsys.readouterr().err
    assert cli_main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert "no recording at" in capsys.readouterr().err
    command = timeline.viewer_command(path, web=True)
    assert command[command.index("--bind") + 1] == "127.0.0.1" and command[-1] == str(path)
    ports = [int(command[command.index(flag) + 1]) for flag in ("--port", "--web-viewer-port")]
    assert all(p > 0 for p in ports) and ports[0] != ports[1]
    native = timeline.viewer_command(path, port=5555)
    assert native[native.index("--bind") + 1] == "127.0.0.1" and native[native.index("--port") + 1] == "5555"
    assert "--web-viewer" not in native


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGINT])
def test_web_viewer_listens_on_loopback_and_stops_with_its_children(recording, stop):
    psutil = pytest.importorskip("psutil")  # a test extra
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    viewer = subprocess.Popen([sys.executable, "-m", "lms.cli", "view", "--web", str(recording)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        listening, children = [], []
        while time.monotonic() < deadline and len(listening) < 2:  # the web page and the gRPC proxy
            time.sleep(0.5)
            children = psutil.Process(viewer.pid).children(recursive=True)
            listening = [c for child in children for c in _listening(psutil, child)]
        assert len(listening) >= 2, "the web viewer did not start listening"
        assert {c.laddr.ip for c in listening} == {"127.0.0.1"}
        viewer.send_signal(stop)
        viewer.wait(timeout=30)
        time.sleep(0.5)
        alive = [c.pid for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
        assert not alive, f"viewer processes left running: {alive}"
    finally:  # whatever the outcome, end what this test started
        for process in [*children, viewer]:
            with contextlib.suppress(Exception):
                process.kill()


def _listening(psutil, process):
    try:
        return [c for c in process.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    except psutil.Error:
        return []


def _static(path, entity):
    """The static components of one entity: {component column: first row}."""
    from rerun.chunk import RrdReader

    out = {}
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == entity and not chunk.timeline_names:
            batch = chunk.to_record_batch()
            out.update({name: batch.column(name).to_pylist()[0] for name in batch.schema.names if ":" in name})
    return out


def test_the_modes_body_deceleration_differ_in_colour(recording):
    normal = _static(recording, "/normal/body/deceleration")["SeriesLines:colors"]
    reversed_ = _static(recording, "/reversed/body/deceleration")["SeriesLines:colors"]
    assert normal != reversed_


def test_mass_names_are_point_labels_off_the_boxes_and_the_barrier_name_clear_of_them(results, recording):
    boxes = _static(recording, "/normal/schematic/masses")
    assert "Boxes2D:labels" not in boxes  # a box's label wraps to the box ("Suspensio/n")
    names = _static(recording, "/normal/schematic/mass_names")
    design = results["normal"].design
    assert names["Points2D:labels"] == [m.name for m in design.masses] and names["Points2D:show_labels"]
    barrier = _static(recording, "/normal/schematic/barrier")
    assert "LineStrips2D:labels" not in barrier
    (x, y), = _static(recording, "/normal/schematic/barrier_name")["Points2D:positions"]
    layout = timeline.layout(design)
    for mass, half in zip(design.masses, boxes["Boxes2D:half_sizes"]):
        x0, y0 = layout[mass.id]  # where the boxes start; the bumper never moves
        clear_x = x - 0.25 > x0 + half[0]  # the label (about 0.5 wide) starts right of the box
        clear_y = abs(y - y0) > half[1] + timeline.LABEL_GAP + timeline.LABEL_HEIGHT
        assert clear_x or clear_y, mass.id


def test_a_crash_tests_pulses_share_the_fitted_runs_timeline(results, tmp_path):
    from lms.crashtests.read import NHTSA_10146
    from lms.crashtests.fit import measured_pulses

    pulses = measured_pulses(NHTSA_10146)
    path = timeline.save_recording({"fitted": results["normal"]}, tmp_path / "fit.rrd",
                                   tests={"nhtsa-10146": pulses})
    series = timeline.read_series(path)
    end = results["normal"].to_pandas()["t_s"].iloc[-1]
    inside = (pulses.index >= 0) & (pulses.index <= end + 1e-9)
    for mass in ("body", "engine"):
        times, values = series[f"/test/nhtsa-10146/{mass}_decel"]
        assert np.allclose(times, pulses.index[inside], rtol=0, atol=1e-9)
        assert np.array_equal(values, pulses[mass].to_numpy()[inside])
    sim_t, _ = series["/fitted/body/deceleration"]
    assert times[0] == sim_t[0] == 0.0 and times[-1] == pytest.approx(sim_t[-1], abs=1e-9)  # one time axis
    assert timeline.has_blueprint(path)
    body_only = timeline.save_recording(results["normal"], tmp_path / "body.rrd", tests={"t": pulses["body"]})
    assert "/test/t/body_decel" in timeline.read_series(body_only)
    with pytest.raises(ValueError, match="test name"):
        timeline.save_recording(results["normal"], tmp_path / "bad.rrd", tests={"normal": pulses})
