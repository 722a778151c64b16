"""Rerun timelines of crashes: the one module that imports ``rerun``.

`save_recording({"normal": r1, "reversed": r2}, "crash.rrd")` writes one recording with each
run under its own root (``/normal``, ``/reversed``) on one shared ``time`` timeline, so one
scrub moves both, and a default blueprint that opens laid out: a moving schematic of the car
per run and time-series views of displacement, velocity, body deceleration (with the limit),
crush and energy. Entity paths::

    /<root>/masses/<mass>/{displacement,velocity,acceleration}
    /<root>/members/<member>/{deformation,force,energy,energy_beyond_length,zone}
    /<root>/energy/{kinetic,contact_loss,beyond_length,total,e0}
    /<root>/warnings                          (a text document: what the run rests on zone 4)
    /<root>/body/{deceleration,limit}
    /<root>/barrier_force
    /<root>/schematic/{masses,mass_names,members,barrier,barrier_name}
    /test/<name>/<mass>_decel                 (a crash test's measured pulses, `save_recording(tests=...)`)

A crash test's measured pulses sit on the same timeline (time zero is first contact in both), so
that a fitted simulation and the test it was fitted to scrub together.

Everything is sent column-wise with `send_columns` on a duration timeline.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

from . import palette
from lms.files import write_atomic
from lms.model.layout import G

TIMELINE = "time"
APPLICATION_ID = "lms"

# series: (entity leaf, history column pattern, label pattern with unit, scale)
MASS_SERIES = (
    ("displacement", "x_{}_m", "{} displacement [m]", 1.0),
    ("velocity", "v_{}_mps", "{} velocity [m/s]", 1.0),
    ("acceleration", "a_{}_mps2", "{} acceleration [m/s²]", 1.0),
)
MEMBER_SERIES = (
    ("deformation", "deformation_{}_m", "{} deformation [m]", 1.0),
    ("force", "force_{}_N", "{} force [kN]", 1e-3),
    ("energy", "work_{}_J", "{} absorbed energy [kJ]", 1e-3),
    ("energy_beyond_length", "work_beyond_length_{}_J", "{} energy beyond L [kJ]", 1e-3),
    ("zone", "zone_{}", "{} load zone [0-4]", 1.0),
)


def _rr():
    import rerun

    return rerun


def layout(design):
    """Reference positions (x0, y0) [m] of each mass for the schematic.

    A mass's column is its number of member hops to the barrier along front links (the bumper
    0, engine and suspension 1, the body 2); masses of one column are spread vertically.
    """
    hops = {m.id: (0 if m.at_barrier else None) for m in design.masses}
    for _ in range(len(design.masses) + 1):
        for member in design.members:
            front = 0 if member.front == "barrier" else hops.get(member.front)
            if front is not None and member.rear in hops and not design.mass(member.rear).at_barrier:
                candidate = front + 1
                if hops[member.rear] is None or candidate > hops[member.rear]:
                    hops[member.rear] = candidate
    depth = max([h for h in hops.values() if h is not None] + [0]) + 1
    hops = {k: (depth if v is None else v) for k, v in hops.items()}
    columns = {}
    for mass in design.masses:
        columns.setdefault(hops[mass.id], []).append(mass.id)
    positions = {}
    for hop, ids in columns.items():
        for k, mass_id in enumerate(ids):
            y = (k - (len(ids) - 1) / 2) * 0.6
            positions[mass_id] = (-0.15 - 0.9 * hop, y)
    return positions


LABEL_GAP = 0.04  # between a mass box and its name [m of the schematic]
LABEL_HEIGHT = 0.12  # a label's height at the default view's zoom [m of the schematic]


def _column_order(design, positions):
    """Each mass's rank from the barrier by its schematic column (0 for the column at the barrier)."""
    columns = sorted({round(x, 6) for x, _ in positions.values()}, reverse=True)
    return [columns.index(round(positions[m.id][0], 6)) for m in design.masses]


def _view_half_height(positions):
    """Half the height of the schematic's view: the masses, their names above, the barrier's below."""
    return max(abs(y) for _, y in positions.values()) + 0.5


def _half_size(mass_kg, heaviest):
    side = 0.08 + 0.22 * np.sqrt(mass_kg / heaviest)
    return side, side * 0.8


def log_result(result, recording, root, index=0):
    """Log one `CrashResult` under `root` (e.g. ``"/normal"``) of a Rerun recording.

    `index` is the run's place among the recording's runs: series that stand for the run (the
    body's deceleration) take its colour (`lms.views.palette.run_style`), so two modes differ.
    """
    rr = _rr()
    h = result.to_pandas()
    design = result.design
    root = "/" + root.strip("/")
    times = rr.TimeColumn(TIMELINE, duration=h["t_s"].to_numpy())

    mode = root.strip("/")

    def series(path, values, label, color):
        recording.log(path, rr.SeriesLines(colors=[palette.rgb(color)], names=[f"{label} ({mode})"]), static=True)
        recording.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values, float)))

    for i, mass in enumerate(design.masses):
        color = palette.color("mass", mass.id, i)
        for leaf, column, label, scale in MASS_SERIES:
            series(f"{root}/masses/{mass.id}/{leaf}", h[column.format(mass.id)] * scale, label.format(mass.name), color)
    for j, member in enumerate(design.members):
        color = palette.color("member", member.id, j)
        for leaf, column, label, scale in MEMBER_SERIES:
            series(f"{root}/members/{member.id}/{leaf}", h[column.format(member.id)] * scale,
                   label.format(member.name), color)
    # reference lines in mid grey, visible on the viewer's light and dark themes alike
    series(f"{root}/energy/kinetic", h["kinetic_energy_J"] * 1e-3, "kinetic energy [kJ]", palette.OKABE_ITO["orange"])
    series(f"{root}/energy/contact_loss", h["contact_loss_J"] * 1e-3, "contact loss [kJ]", palette.CONTACT_COLOR)
    beyond = sum(h[f"work_beyond_length_{m.id}_J"] for m in design.members)
    series(f"{root}/energy/beyond_length", np.asarray(beyond) * 1e-3, "absorbed beyond the crush lengths [kJ]",
           palette.BEYOND_COLOR)
    series(f"{root}/energy/total", h["total_energy_J"] * 1e-3, "kinetic + absorbed + contact [kJ]", "#777777")
    series(f"{root}/energy/e0", np.full(len(h), result.e0_j * 1e-3), "E0 [kJ]", "#AAAAAA")
    body = design.masses[0]
    series(f"{root}/body/deceleration", -h[f"a_{body.id}_mps2"] / G, f"{body.name} deceleration [g]",
           palette.run_style(mode, index)["color"])
    limit = dict(design.criteria).get("peak_body_decel_max_g")
    if limit is not None:
        series(f"{root}/body/limit", np.full(len(h), limit), f"{limit:g} g limit [g]", "#777777")
    series(f"{root}/barrier_force", h["barrier_force_N"] * 1e-3, "barrier force [kN]", "#777777")
    recording.log(f"{root}/warnings", rr.TextDocument(warnings_text(result), media_type=rr.MediaType.MARKDOWN),
                  static=True)
    _log_schematic(result, recording, root, times)


def warnings_text(result):
    """The run's warnings and beyond-length share, as the Markdown of its warnings panel."""
    lines = [f"**{result.design.mode}**: {100 * result.beyond_length_energy_fraction:.1f} % of E0 absorbed beyond "
             f"the crush lengths (bottoming `{result.options.bottoming}`)."]
    lines += [f"- WARNING: {w}" for w in result.warnings] or ["- no warnings"]
    return "\n".join(lines)


def _log_schematic(result, recording, root, times):
    rr = _rr()
    h = result.to_pandas()
    design = result.design
    n = len(h)
    positions = layout(design)
    heaviest = max(m.mass_kg for m in design.masses)
    centers = np.empty((n, len(design.masses), 2))
    for i, mass in enumerate(design.masses):
        x0, y0 = positions[mass.id]
        centers[:, i, 0] = x0 + h[f"x_{mass.id}_m"].to_numpy()
        centers[:, i, 1] = y0
    half = [_half_size(m.mass_kg, heaviest) for m in design.masses]
    colors = [palette.rgb(palette.color("mass", m.id, i)) for i, m in enumerate(design.masses)]
    # the boxes carry no label (Rerun wraps a box's label to the box: "Suspensio/n"); each name is a
    # label of a point just above its box, moving with it, and never wrapped
    recording.log(f"{root}/schematic/masses", rr.Boxes2D.from_fields(half_sizes=half, colors=colors), static=True)
    recording.send_columns(f"{root}/schematic/masses", indexes=[times],
                           columns=rr.Boxes2D.columns(centers=centers.reshape(-1, 2)).partition([len(design.masses)] * n))
    # Rerun's 2D views point y down; neighbours' names go to opposite sides of their boxes, so that
    # two masses crushed together (the suspension onto the bumper) do not stack their names
    # (Rerun draws a point's label just below the point: one above its box needs the label's height more)
    below = [k % 2 == 0 for k in _column_order(design, positions)]
    offset = np.array([hh + LABEL_GAP if low else -(hh + LABEL_GAP + LABEL_HEIGHT) for (_, hh), low in zip(half, below)])
    above = centers.copy()
    above[:, :, 1] += offset[None, :]
    recording.log(f"{root}/schematic/mass_names", rr.Points2D.from_fields(
        labels=[m.name for m in design.masses], colors=colors, radii=[0.004] * len(design.masses),
        show_labels=True), static=True)
    recording.send_columns(f"{root}/schematic/mass_names", indexes=[times],
                           columns=rr.Points2D.columns(positions=above.reshape(-1, 2))
                           .partition([len(design.masses)] * n))

    index = {m.id: i for i, m in enumerate(design.masses)}
    pair_count = {}
    strips = np.empty((n, len(design.members), 2, 2))
    for j, member in enumerate(design.members):
        pair = (member.rear, member.front)
        offset = pair_count.get(pair, 0)
        pair_count[pair] = offset + 1
        dy = 0.05 * ((offset + 1) // 2) * (1 if offset % 2 else -1)
        rear = centers[:, index[member.rear]]
        strips[:, j, 0, 0] = rear[:, 0] + half[index[member.rear]][0]
        strips[:, j, 0, 1] = rear[:, 1] + dy
        if member.front == "barrier":
            strips[:, j, 1, 0] = 0.0
            strips[:, j, 1, 1] = rear[:, 1] + dy
        else:
            front = centers[:, index[member.front]]
            strips[:, j, 1, 0] = front[:, 0] - half[index[member.front]][0]
            strips[:, j, 1, 1] = front[:, 1] + dy
    zones = np.stack([h[f"zone_{m.id}"].to_numpy() for m in design.members], axis=1)
    colors = np.array([palette.rgb(palette.ZONE_COLORS[int(z)]) for z in range(5)], dtype=np.uint8)[zones.reshape(-1)]
    # member names stay off the drawing (they would cover it); the crush views name them
    recording.log(f"{root}/schematic/members", rr.LineStrips2D.from_fields(
        labels=[m.name for m in design.members], show_labels=False, radii=[0.015] * len(design.members)),
        static=True)
    recording.send_columns(f"{root}/schematic/members", indexes=[times],
                           columns=rr.LineStrips2D.columns(strips=list(strips.reshape(-1, 2, 2)), colors=colors)
                           .partition([len(design.members)] * n))
    top = 0.6 * max(1, len(design.masses))
    recording.log(f"{root}/schematic/barrier", rr.LineStrips2D([[[0.02, -top], [0.02, top]]], radii=[0.03],
                                                             colors=[[160, 160, 160]], show_labels=False),
                  static=True)
    # the barrier's name at the bottom of the view, right of the line: clear of the bumper's box and label
    low = -_view_half_height(positions) + 0.12
    recording.log(f"{root}/schematic/barrier_name", rr.Points2D([[0.32, low]], radii=[0.004], colors=[[160, 160, 160]],
                                                                labels=["rigid barrier"], show_labels=True),
                  static=True)


# Colours of the measured pulses (the modes' body decelerations are blue and vermillion, the limit grey)
TEST_COLORS = {"body": palette.OKABE_ITO["purple"], "engine": palette.OKABE_ITO["sky_blue"]}


def log_test(pulses, recording, name, t_end_s=None):
    """Log a crash test's measured pulses under ``/test/<name>/<mass>_decel`` [g].

    Parameters
    ----------
    pulses : pandas.DataFrame or pandas.Series
        Decelerations [g] on ``t_s`` [s] (`lms.crashtests.fit.measured_pulses`: one column per mass), or
        one body pulse (`lms.crashtests.pulse.rear_seat_pulse`).
    recording : rerun.RecordingStream
    name : str
        The test's label, e.g. ``"nhtsa-10146"``.
    t_end_s : float, optional
        Last time logged (default: the record's end); samples before first contact are left out. [s]
    """
    rr = _rr()
    frame = pulses.to_frame("body") if getattr(pulses, "ndim", 2) == 1 else pulses
    t = frame.index.to_numpy(dtype=float)
    keep = (t >= 0.0) & (t <= (np.inf if t_end_s is None else t_end_s + 1e-9))
    times = rr.TimeColumn(TIMELINE, duration=t[keep])
    for k, mass in enumerate(frame.columns):
        path = f"/test/{name}/{mass}_decel"
        color = TEST_COLORS.get(mass, palette.EXTRA[k % len(palette.EXTRA)])
        recording.log(path, rr.SeriesLines(colors=[palette.rgb(color)],
                                           names=[f"{mass} deceleration, measured [g] ({name})"]), static=True)
        recording.send_columns(path, indexes=[times],
                               columns=rr.Scalars.columns(scalars=frame[mass].to_numpy(dtype=float)[keep]))


def blueprint(results, tests=()):
    """The default layout: schematics on the left, time-series tabs on the right.

    `tests` names the crash tests logged with `log_test`: their body pulses join the body
    deceleration tab, and all their pulses a tab of their own.
    """
    import rerun.blueprint as rrb

    roots = [f"/{label}" for label in results]
    first = next(iter(results.values()))
    design = first.design

    def paths(pattern):
        return [pattern.format(root=root) for root in roots]

    def mass_paths(leaf):
        return [f"{root}/masses/{m.id}/{leaf}" for root in roots for m in design.masses]

    def member_paths(leaf):
        return [f"{root}/members/{m.id}/{leaf}" for root in roots for m in design.members]

    positions = layout(design)
    left = min(x for x, _ in positions.values()) - 0.4
    half_height = _view_half_height(positions)
    bounds = rrb.VisualBounds2D(x_range=[left, 0.6], y_range=[-half_height, half_height])
    schematics = [rrb.Spatial2DView(origin=f"{root}/schematic", name=f"{root.strip('/')}: schematic "
                                    "(members coloured by load zone)", visual_bounds=bounds) for root in roots]
    series = rrb.Tabs(
        rrb.TimeSeriesView(name="Displacement [m]", contents=mass_paths("displacement")),
        rrb.TimeSeriesView(name="Velocity [m/s]", contents=mass_paths("velocity")),
        rrb.TimeSeriesView(name="Body deceleration [g]",
                           contents=paths("{root}/body/**") + [f"/test/{name}/body_decel" for name in tests]),
        rrb.TimeSeriesView(name="Crush [m]", contents=member_paths("deformation")),
        rrb.TimeSeriesView(name="Member force [kN]", contents=member_paths("force")),
        rrb.TimeSeriesView(name="Energy [kJ]", contents=paths("{root}/energy/**") + member_paths("energy")),
        *([rrb.TimeSeriesView(name="Measured pulses [g]", contents=["/test/**"] + paths("{root}/body/deceleration"))]
          if tests else []),
        active_tab="Body deceleration [g]",
    )
    notes = [rrb.TextDocumentView(origin=f"{root}/warnings", name=f"{root.strip('/')}: warnings") for root in roots]
    panel = rrb.Vertical(*schematics, rrb.Horizontal(*notes), row_shares=[3] * len(schematics) + [1])
    return rrb.Blueprint(rrb.Horizontal(panel, series, column_shares=[2, 3]), collapse_panels=True)


def save_recording(results, path, tests=None):
    """Write a Rerun recording (.rrd) of one or more runs, with the default blueprint.

    Parameters
    ----------
    results : CrashResult or dict
        One result (logged under its mode) or ``{root label: CrashResult}``.
    path : str or Path
        Output file; written to a temporary file first and moved into place.
    tests : dict, optional
        ``{name: measured pulses}`` of crash tests to show on the same timeline (`log_test`:
        a `lms.crashtests.fit.measured_pulses` frame or a body pulse), up to the runs' end.
    """
    rr = _rr()
    results = dict(results) if isinstance(results, dict) else {results.design.mode: results}
    tests = dict(tests or {})
    for name in tests:
        if not name or "/" in name or name in results or name == "test":
            raise ValueError(f"test name {name!r}: expected a label without '/', other than the runs' "
                             f"({', '.join(results)})")
    t_end = max(float(r.to_pandas()["t_s"].iloc[-1]) for r in results.values())

    def write(tmp):
        recording = rr.RecordingStream(APPLICATION_ID, recording_id=f"lms-{'-'.join(results)}")
        recording.save(tmp, default_blueprint=blueprint(results, tuple(tests)))
        for index, (label, result) in enumerate(results.items()):
            log_result(result, recording, label, index)
        for name, pulses in tests.items():
            log_test(pulses, recording, name, t_end)
        recording.flush()
        recording.disconnect()

    return write_atomic(path, write)


def read_series(path):
    """Read the scalar series of a recording back: ``{entity path: (times [s], values)}``."""
    from rerun.chunk import RrdReader

    out = {}
    for chunk in RrdReader(str(path)).stream():
        if TIMELINE not in chunk.timeline_names:
            continue
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names:
            continue
        t = batch.column(TIMELINE).to_numpy(zero_copy_only=False)
        seconds = t.astype("timedelta64[ns]").astype(np.int64) / 1e9 if t.dtype.kind == "m" else t / 1e9
        values = np.concatenate([np.asarray(v, float) for v in batch.column("Scalars:scalars").to_pylist()])
        old_t, old_v = out.get(chunk.entity_path, (np.empty(0), np.empty(0)))
        out[chunk.entity_path] = (np.concatenate([old_t, seconds]), np.concatenate([old_v, values]))
    return {k: (t[np.argsort(t, kind="stable")], v[np.argsort(t, kind="stable")]) for k, (t, v) in out.items()}


def has_blueprint(path):
    """True if the recording file carries a blueprint."""
    from rerun.chunk import RrdReader

    return bool(RrdReader(str(path)).blueprints())


# An .rrd file opens with rerun's FileHeader: the FourCC b"RRF2", the writer's version and its encoding options,
# 4 bytes each (re_log_encoding); the messages follow.
RRD_MAGIC = b"RRF2"
RRD_HEADER_BYTES = 12


def check_recording(path):
    """Raise ValueError naming `path` unless it is a Rerun recording that decodes to its end.

    Its first bytes must be rerun's header (`RRD_MAGIC`, `RRD_HEADER_BYTES` in all) and its
    messages must decode (`rerun.chunk.RrdReader`), with at least one store: an empty, junk or
    truncated file is refused here rather than served to a viewer that only logs "Not an RRD file".
    """
    import warnings

    from rerun.chunk import RrdReader

    path = Path(path)
    with open(path, "rb") as handle:
        head = handle.read(RRD_HEADER_BYTES)
    if len(head) < RRD_HEADER_BYTES or not head.startswith(RRD_MAGIC):
        found = "an empty file" if not head else f"{len(head)} bytes" if head.startswith(RRD_MAGIC) else (
            f"a file starting {head[:4]!r}")
        raise ValueError(f"{path}: expected a Rerun recording (.rrd, starting with rerun's header {RRD_MAGIC!r}, as "
                         f"lms run --rerun writes); found {found}")
    try:
        with warnings.catch_warnings():  # a recording of an older rerun (no footer) is read by a whole-file scan
            warnings.simplefilter("ignore")
            for _ in RrdReader(str(path)).stream():
                pass
    except (RuntimeError, ValueError, OSError) as error:
        raise ValueError(f"{path}: expected a Rerun recording that decodes to its end ({' '.join(str(error).split())})"
                         ) from None


def free_port(bind="127.0.0.1"):
    """A TCP port free on `bind` now (the system's pick for port 0); a busy default cannot then block a viewer."""
    import socket

    family = socket.AF_INET6 if ":" in str(bind) else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.bind((str(bind), 0))
        return int(probe.getsockname()[1])


def viewer_command(path, web=False, bind="127.0.0.1", port=None, web_port=None):
    """The command that opens a recording in the Rerun viewer (native, or served to a browser).

    Every server the viewer starts listens on `bind` (rerun's own default is every interface,
    0.0.0.0), on `port` (its gRPC server) and, with `web`, `web_port` (the page); each defaults to
    a port free now (`free_port`), not rerun's fixed 9876 and 9090, which another viewer may hold.
    """
    port = free_port(bind) if port is None else int(port)
    command = [sys.executable, "-m", "rerun", "--bind", str(bind), "--port", str(port)]
    if web:
        web_port = free_port(bind) if web_port is None else int(web_port)
        command += ["--web-viewer", "--web-viewer-port", str(web_port)]
    return command + [str(path)]


def view(path, web=False, bind="127.0.0.1", port=None, web_port=None):
    """Open a recording in the Rerun viewer; return its exit status.

    The viewer runs in a process group of its own, which is killed when this call ends, however
    it ends (SIGINT, SIGTERM, an exception): rerun's web viewer spawns servers that would
    otherwise outlive it and keep their ports. `bind`, `port` and `web_port` as in
    `viewer_command`.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a Rerun recording (`check_recording`), before any viewer starts.
    RuntimeError
        If no native viewer can start here (no display) and `web` is false.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no recording at {path}")
    check_recording(path)
    if not web and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError(f"no display for the native Rerun viewer here; use `lms view --web {path}` to serve it "
                           "to a browser, or open the file on a machine with a screen")
    command = viewer_command(path, web, bind, port, web_port)
    if web:
        page = command[command.index("--web-viewer-port") + 1]
        print(f"Rerun web viewer: http://{bind}:{page} (Ctrl-C stops it)", file=sys.stderr)
    child = subprocess.Popen(command, start_new_session=True)

    def stop(signum, frame):
        raise SystemExit(128 + signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return child.wait()
    except SystemExit as exit_:
        return exit_.code
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _kill_group(child)


def _kill_group(child, grace_s=3.0):
    """SIGTERM the child's process group, SIGKILL what is left after `grace_s`."""
    try:
        os.killpg(child.pid, signal.SIGTERM)
    except ProcessLookupError:  # the group is gone already
        child.wait()
        return
    try:
        child.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(child.pid, signal.SIGKILL)  # grandchildren that ignored SIGTERM, and the child itself
    except ProcessLookupError:
        pass
    child.wait()


def rerun_executable():
    """Path of the `rerun` command-line tool shipped with rerun-sdk, if any."""
    return shutil.which("rerun", path=os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")]))
