"""Design studies at scale: a design space as data, sampled, evaluated in chunks, kept as Parquet.

A *design space* is a TOML file (see ``data/spaces/README.md``): the dataset and structural mode
it varies, the options it runs under, and one ``[[parameter]]`` table per swept quantity::

    dataset = "../ofochebe2015"        # relative to this file; default: the paper's dataset
    mode = "normal"

    [options]                          # lms.Options fields, plus the step rule
    t_end_s = 0.15
    step = "flag"                      # or "finest"

    [[parameter]]
    name = "lambda:front_frame"        # lambda, crush_length_m, p, q, s, clearance_m:<member>;
    distribution = "uniform"           # mass_kg:<mass>; v0_mps; gamma
    low = 0.3                          # uniform, log-uniform: low < high (points = K for factorial)
    high = 0.6                         # levels: levels = [a, b, ...]

`load_space` validates every entry and raises one `SpaceError` naming the file, line, table,
key, value and expectation of each bad one. `Space.sample` draws a seeded full factorial, Latin
hypercube or scrambled Sobol' sample (`scipy.stats.qmc`).

`evaluate` simulates samples without building a `lms.Design` per sample: it tiles the base
design's member table, overwrites the swept quantities, re-tunes (eqs. 21-22) and re-derives the
bottoming columns as `lms.simulate.member_table` does, all vectorised, and runs the batch kernel;
each row equals `lms.simulate_batch` of the explicit design bit for bit. A sample the rules of
`lms.Design` reject, or one whose step is too coarse for an explicit law, is a failed row with its
reason, never a crash.

`run_sweep` evaluates a whole sample chunk by chunk, locally on all cores or on a Dask cluster,
and writes a Parquet dataset folder: ``_manifest.json`` (the sweep's definition) and one
``part-NNNNNN.parquet`` per chunk, each written under a temporary name and renamed, so that a
killed sweep resumes where it stopped and gives exactly the rows of an unbroken run.
`read_sweep` reads it back; `pareto_front` keeps its non-dominated designs.
"""
from __future__ import annotations

import contextlib
import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import operator
import os
import re
import sys
import time
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import design as _design
from . import layout
from .dataset import PAPER_DATASET, DatasetError, ProblemsError, load_dataset, read_text
from .options import Options, steps_problem
from .result import resolved
from .simulate import STACK_STEPS_PER_RADIAN, run_arrays, summary_frame, too_coarse
from .tuning import steady_force

# Parameter kinds: what they apply to ("member", "mass" or the "design"), the field of
# lms.Member / lms.Mass / lms.Design they set, the rule of that field, and its unit.
KINDS = {
    "lambda": ("member", "energy_index", _design.unit_interval, "[-]"),
    "crush_length_m": ("member", "crush_length_m", _design.positive, "[m]"),
    "p": ("member", "p", _design.unit_interval_open_left, "[-]"),
    "q": ("member", "q", _design.unit_interval_open_left, "[-]"),
    "s": ("member", "s", _design.positive, "[-]"),
    "clearance_m": ("member", "clearance_m", _design.non_negative, "[m]"),
    "mass_kg": ("mass", "mass_kg", _design.positive, "[kg]"),
    "v0_mps": ("design", "v0_mps", _design.positive, "[m/s]"),
    "gamma": ("design", "gamma", _design.positive, "[-]"),
}
KIND_NAMES = ("lambda:<member>", "crush_length_m:<member>", "p:<member>", "q:<member>", "s:<member>",
              "clearance_m:<member>", "mass_kg:<mass>", "v0_mps", "gamma")
DISTRIBUTIONS = ("uniform", "log-uniform", "levels")
SAMPLERS = ("sobol", "lhs", "factorial")
# "flag": run at options.dt_s and flag a sample whose explicit laws need a finer step as failed
# (as lms.simulate_batch does); "finest": run every sample at the finest step any sample needs.
STEP_RULES = ("flag", "finest")

TOP_KEYS = ("description", "dataset", "mode", "options", "parameter")
PARAMETER_KEYS = ("name", "distribution", "low", "high", "levels", "points")
OPTION_KEYS = tuple(f.name for f in dataclasses.fields(Options)) + ("step",)

# The Member fields the member table is built from, in lms.Member's validation order.
MEMBER_FIELDS = ("crush_length_m", "p", "q", "s", "energy_index", "clearance_m")
MEMBER_RULES = {"crush_length_m": _design.positive, "p": _design.unit_interval_open_left,
                "q": _design.unit_interval_open_left, "s": _design.positive, "energy_index": _design.unit_interval,
                "clearance_m": _design.non_negative}
_VECTOR_RULES = {
    _design.positive: lambda v: np.isfinite(v) & (v > 0),
    _design.non_negative: lambda v: np.isfinite(v) & (v >= 0),
    _design.unit_interval_open_left: lambda v: np.isfinite(v) & (v > 0) & (v <= 1),
    _design.unit_interval: lambda v: np.isfinite(v) & (v >= 0) & (v <= 1),
}

# Chunking: a chunk is one task (Dask) and one part file. Single-thread cost of the batch kernel
# per member and step (lms.lanes: 0.20-0.30 ms a design of 8 members and 15,000 steps on 2 threads,
# benchmarks/kernel_speed.py: about 30 ns a design-step on one thread); every
# task is sized to run at least MIN_TASK_S on one thread, and a sweep is cut into at least
# MIN_CHUNKS chunks (at most MAX_CHUNK designs each, unless the cost rule asks for more).
COST_PER_MEMBER_STEP_S = 3.8e-9
MIN_TASK_S = 0.1
MIN_CHUNKS = 32
MAX_CHUNK = 4096
MANIFEST = "_manifest.json"
FORMAT = "lms-sweep/2"  # 2: every part stamped with its sweep and chunk (1 had no stamps)
# What a resumed sweep must share with the one it resumes; a digest of them stamps every part file.
RESUME_KEYS = ("format", "space_sha256", "design_sha256", "n", "seed", "sampler", "chunk", "options")
PART_KEY = b"lms-sweep"


@dataclass(frozen=True)
class SpaceProblem:
    """One bad entry of a space file: where it is, what it is, what was expected."""

    file: str
    line: int | None
    table: str | None
    key: str | None
    value: object
    expected: str

    def __str__(self):
        where = [self.file]
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.table is not None:
            where.append(self.table)
        if self.key is not None:
            where.append(f"key {self.key!r}")
        value = "" if self.value is None else f": value {self.value!r}"
        return f"{', '.join(where)}{value}: expected {self.expected}"


class SpaceError(ProblemsError):
    """A space file failed validation; `problems` lists every bad entry."""

    kind = "space"

    def __init__(self, path, problems):
        self.path = str(path)
        super().__init__(self.path, problems)


@dataclass(frozen=True)
class Parameter:
    """One swept quantity of a design space.

    Attributes
    ----------
    name : str
        ``<kind>:<member or mass>`` or ``v0_mps`` / ``gamma`` (see `KINDS`).
    kind : str
        Key of `KINDS`.
    target : str or None
        Member or mass id; None for ``v0_mps`` and ``gamma``.
    index : int
        Position of the target among the design's members or masses (-1 for the design).
    distribution : {"uniform", "log-uniform", "levels"}
    low, high : float or None
        Range of a uniform or log-uniform parameter, in its unit (`KINDS`).
    levels : tuple of float or None
        Values of a ``levels`` parameter.
    points : int or None
        Grid points of a uniform or log-uniform parameter in a full factorial.
    line : int or None
        Line of its ``[[parameter]]`` header in the space file.
    """

    name: str
    kind: str
    target: str | None
    index: int
    distribution: str
    low: float | None = None
    high: float | None = None
    levels: tuple | None = None
    points: int | None = None
    line: int | None = None

    @property
    def unit(self):
        """The unit the parameter is given in, as its kind states it (e.g. ``"m"``, ``"-"``)."""
        return KINDS[self.kind][3]

    def from_unit(self, u):
        """Map values u in [0, 1] of the unit interval onto the parameter (its distribution)."""
        u = np.asarray(u, dtype=float)
        if self.distribution == "levels":
            levels = np.asarray(self.levels, dtype=float)
            return levels[np.minimum((u * len(levels)).astype(np.int64), len(levels) - 1)]
        if self.distribution == "uniform":
            return self.low + u * (self.high - self.low)
        log_low, log_high = math.log(self.low), math.log(self.high)
        return np.clip(np.exp(log_low + u * (log_high - log_low)), self.low, self.high)

    def grid(self):
        """The parameter's values in a full factorial (its levels, or `points` values)."""
        if self.distribution == "levels":
            return np.asarray(self.levels, dtype=float)
        if self.distribution == "uniform":
            return np.linspace(self.low, self.high, self.points)
        return np.geomspace(self.low, self.high, self.points)

    def describe(self):
        """The distribution in words, e.g. ``uniform [0.1, 0.3]``."""
        if self.distribution == "levels":
            return "levels {" + ", ".join(f"{v:g}" for v in self.levels) + "}"
        return f"{self.distribution} [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class Space:
    """A validated design space: a base design, the swept parameters and the options.

    Attributes
    ----------
    path : str
        The space file.
    text : str
        Its content (kept in every sweep's manifest).
    design : lms.Design
        The base design (dataset and mode of the file); unswept quantities keep its values.
    parameters : tuple of Parameter
    options : lms.Options
    step : {"flag", "finest"}
        How a sample whose explicit laws need a finer step than ``options.dt_s`` is treated
        (`STEP_RULES`).
    dataset : str
        The dataset folder.
    """

    path: str
    text: str
    design: object
    parameters: tuple
    options: Options
    step: str = "flag"
    dataset: str = str(PAPER_DATASET)

    @property
    def names(self):
        """The parameter names, in file order (the columns of a sample)."""
        return tuple(p.name for p in self.parameters)

    @property
    def mode(self):
        """The structural mode of the design the space varies (the space file's ``mode``)."""
        return self.design.mode

    def base_values(self):
        """The base design's value of each parameter, in its unit (ndarray)."""
        out = []
        for p in self.parameters:
            scope, field, _, _ = KINDS[p.kind]
            if scope == "member":
                out.append(getattr(self.design.members[p.index], field))
            elif scope == "mass":
                out.append(self.design.masses[p.index].mass_kg)
            else:
                out.append(getattr(self.design, field))
        return np.array(out, dtype=float)

    def with_options(self, **changes):
        """A copy with some options changed (``step`` included), validated again."""
        step = changes.pop("step", self.step)
        if step not in STEP_RULES:
            raise ValueError(f"step = {step!r}, expected one of {', '.join(STEP_RULES)}")
        return dataclasses.replace(self, options=dataclasses.replace(self.options, **changes), step=step)

    def from_unit(self, u):
        """Map points of the unit hypercube, (n, n_parameters), onto parameter values."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if u.shape[1] != len(self.parameters):
            raise ValueError(f"unit sample has {u.shape[1]} columns, expected {len(self.parameters)} (one per parameter)")
        return np.column_stack([p.from_unit(u[:, k]) for k, p in enumerate(self.parameters)])

    def sample(self, n=None, sampler="sobol", seed=0):
        """Draw a seeded sample of the space.

        Parameters
        ----------
        n : int, optional
            Number of designs; for ``factorial`` the grid's size (or None).
        sampler : {"sobol", "lhs", "factorial"}
            Scrambled Sobol' (the first n points of the sequence: its balance holds for n a
            power of 2), Latin hypercube, or the full factorial of every parameter's `grid`
            (the first parameter varying slowest).
        seed : int
            Seed of the scrambling or of the Latin hypercube.

        Returns
        -------
        ndarray
            (n, n_parameters) parameter values, in their units.
        """
        if sampler not in SAMPLERS:
            raise ValueError(f"sampler = {sampler!r}, expected one of {', '.join(SAMPLERS)}")
        if sampler == "factorial":
            missing = [p for p in self.parameters if p.distribution != "levels" and p.points is None]
            if missing:
                raise SpaceError(self.path, [SpaceProblem(self.path, p.line, f"[[parameter]] {p.name}", "points", None,
                                                          "points = K (>= 2) for a factorial of a continuous parameter")
                                             for p in missing])
            grids = [p.grid() for p in self.parameters]
            size = math.prod(len(g) for g in grids)
            if n is not None and n != size:
                raise ValueError(f"n = {n!r}: a factorial of {self.path} is a grid of {size} designs; expected n = {size} "
                                 "or no n")
            return np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, len(grids))
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n = {n!r}, expected an integer >= 1")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed = {seed!r}, expected an integer >= 0")
        from scipy.stats import qmc

        d = len(self.parameters)
        engine = qmc.Sobol(d, scramble=True, rng=int(seed)) if sampler == "sobol" else qmc.LatinHypercube(d, rng=int(seed))
        with warnings.catch_warnings():  # the docstring states it: n need not be a power of 2
            warnings.filterwarnings("ignore", message="The balance properties of Sobol' points")
            return self.from_unit(engine.random(int(n)))

    def design_at(self, values):
        """The `lms.Design` of one sample (validated: raises ValueError like `lms.Design`)."""
        values = np.asarray(values, dtype=float)
        changes = {"member": {}, "mass": {}, "design": {}}
        for p, value in zip(self.parameters, values, strict=True):
            scope, field, _, _ = KINDS[p.kind]
            changes[scope].setdefault(p.index, {})[field] = float(value)
        masses = [dataclasses.replace(m, **changes["mass"][i]) if i in changes["mass"] else m
                  for i, m in enumerate(self.design.masses)]
        members = [dataclasses.replace(m, **changes["member"][j]) if j in changes["member"] else m
                   for j, m in enumerate(self.design.members)]
        return dataclasses.replace(self.design, masses=tuple(masses), members=tuple(members),
                                   **changes["design"].get(-1, {}))

    def options_for(self, values):
        """The options a sample runs under: ``options``, at the finest step any sample needs if ``step="finest"``."""
        if self.step != "finest":
            return self.options
        batch = _Batch.of(self, np.asarray(values, dtype=float))
        limit = np.min(_step_limit(self, batch, batch.valid), initial=np.inf)
        if not limit < self.options.dt_s:
            return self.options
        dt = float(limit)
        every = max(1, int(round(self.options.record_every * self.options.dt_s / dt)))
        return dataclasses.replace(self.options, dt_s=dt, record_every=every)


def load_space(path):
    """Load and validate a design-space file (TOML; see the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Space

    A relative ``dataset`` path is resolved from the space file's folder, not from the working
    directory, so that a space file and its dataset can move together.

    Raises
    ------
    SpaceError
        Listing every bad entry with file, line, table, key, value and expectation; a file that
        is not UTF-8 text or not TOML alone; a dataset folder that does not exist or is invalid
        named by the space file's ``dataset`` key, followed by the dataset's own problems.
    """
    path = Path(path)
    name = str(path)
    if not path.is_file():
        raise SpaceError(name, [SpaceProblem(name, None, None, None, None, "a TOML space file")])
    unreadable = []
    text = read_text(path, unreadable)  # UTF-8 (a BOM allowed), else the line of the first byte that is not
    if text is None:
        raise SpaceError(name, unreadable)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SpaceError(name, [SpaceProblem(name, None, None, None, None, f"valid TOML ({error})")]) from None
    lines = _locate(text)
    problems = []
    meant = set()  # (table, index, key) a typo'd key was probably meant as: its absence is not reported again

    def add(table, index, key, value, expected):
        if value is None and (table, index, key) in meant:
            return
        line = lines.get(((table, index), key)) or lines.get(((table, index), None))
        label = None if table is None else (f"[[{table}]] {index + 1}" if index is not None else f"[{table}]")
        problems.append(SpaceProblem(name, line, label, key, value, expected))

    def unknown(table, index, key, value, known, given, what):
        close = difflib.get_close_matches(str(key), [k for k in known if k not in given], n=1)
        if close:
            meant.add((table, index, close[0]))
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        add(table, index, key, value, f"{what}: one of {', '.join(known)}{hint}")

    for key in doc:
        if key not in TOP_KEYS:
            unknown(None, None, key, doc[key], TOP_KEYS, doc, "a known key")
    folder = doc.get("dataset")
    if folder is None:
        folder = PAPER_DATASET
    elif not isinstance(folder, str) or not folder:
        add(None, None, "dataset", folder, "a dataset folder, relative to the space file's folder")
        folder = None
    else:
        folder = (path.parent / folder).resolve()
        if not folder.is_dir():
            add(None, None, "dataset", doc["dataset"], f"a dataset folder, relative to the space file's folder "
                                                       f"({folder} is not a folder)")
    mode = doc.get("mode")
    if not isinstance(mode, str):
        add(None, None, "mode", mode, "the structural mode to vary, e.g. \"normal\"")
    if problems:
        raise SpaceError(name, problems)
    try:
        dataset = load_dataset(folder)
    except DatasetError as error:  # said as the space file's: the folder came from its dataset key
        add(None, None, "dataset", doc.get("dataset", str(folder)),
            f"a valid dataset folder ({folder} has the {len(error.problems)} problem(s) below)")
        raise SpaceError(name, problems + error.problems) from None
    if mode not in dataset.modes:
        add(None, None, "mode", mode, f"a mode of {folder}: one of {', '.join(dataset.modes)}")
        raise SpaceError(name, problems)
    design = dataset.design(mode)

    settings = doc.get("options", {})
    options, step = Options(), "flag"
    if not isinstance(settings, dict):
        add(None, None, "options", settings, "an [options] table")
        settings = {}
    for key in settings:
        if key not in OPTION_KEYS:
            unknown("options", None, key, settings[key], OPTION_KEYS, settings, "an option")
    step = settings.get("step", "flag")
    if step not in STEP_RULES:
        add("options", None, "step", step, f"one of {', '.join(STEP_RULES)}")
    fields = {k: v for k, v in settings.items() if k in OPTION_KEYS and k != "step"}
    try:
        options = Options(**fields)
    except (ValueError, TypeError) as error:
        message = str(error)
        key = message.split(" ", 1)[0] if message.split(" ", 1)[0] in fields else None
        add("options", None, key, fields.get(key), message.split("expected ", 1)[-1] if key else message)
    else:
        too_long = steps_problem(options)  # the size check of lms run, before anything is sampled or written
        if too_long:
            key = "t_end_s" if "t_end_s" in fields else "dt_s" if "dt_s" in fields else None
            add("options", None, key, fields.get(key), too_long)

    entries = doc.get("parameter", [])
    if not isinstance(entries, list) or not entries:
        add(None, None, "parameter", None, "at least one [[parameter]] table")
        entries = []
    parameters, seen = [], set()
    for i, entry in enumerate(entries):
        parameter = _parameter(entry, i, design, add, unknown, lines, problems)
        if parameter is None:
            continue
        if parameter.name in seen:
            add("parameter", i, "name", parameter.name, "each parameter once")
            continue
        seen.add(parameter.name)
        parameters.append(parameter)
    if problems:
        raise SpaceError(name, problems)
    return Space(name, text, design, tuple(parameters), options, step, str(folder))


def _parameter(entry, i, design, add, unknown, lines, problems):
    """One [[parameter]] table as a Parameter, or None after adding its problems (`unknown`: a key it has no use for)."""
    if not isinstance(entry, dict):
        add("parameter", i, None, entry, "a table with name, distribution and low/high or levels")
        return None
    before = len(problems)
    for key in entry:
        if key not in PARAMETER_KEYS:
            unknown("parameter", i, key, entry[key], PARAMETER_KEYS, entry, "a parameter key")
    name = entry.get("name")
    if not isinstance(name, str):
        add("parameter", i, "name", name, f"a parameter name: one of {', '.join(KIND_NAMES)}")
        return None
    kind, _, target = name.partition(":")
    if kind not in KINDS:
        add("parameter", i, "name", name, f"a parameter name: one of {', '.join(KIND_NAMES)}")
        return None
    scope, field, rule, unit = KINDS[kind]
    index = -1
    if scope in ("member", "mass"):
        ids, wanted = ((design.member_ids, f"{kind}:<member> with a member of mode {design.mode!r}") if scope == "member"
                       else (design.mass_ids, "mass_kg:<mass> with a mass of the dataset"))
        if target not in ids:
            add("parameter", i, "name", name, f"{wanted}: one of {', '.join(ids)}")
            return None
        index = ids.index(target)
    elif target:
        add("parameter", i, "name", name, f"{kind} without a member or mass")
        return None
    distribution = entry.get("distribution", "levels" if "levels" in entry else "uniform")
    if distribution not in DISTRIBUTIONS:
        add("parameter", i, "distribution", distribution, f"one of {', '.join(DISTRIBUTIONS)}")
        return None
    expected = f"{rule(float('nan'))} {unit}"
    low = high = levels = points = None
    if distribution == "levels":
        for key in ("low", "high", "points"):
            if key in entry:
                add("parameter", i, key, entry[key], "no low, high or points for a levels parameter (levels = [...])")
        levels = entry.get("levels")
        if not isinstance(levels, list) or not levels:
            add("parameter", i, "levels", levels, "a non-empty list of values")
        else:
            for value in levels:
                if not _number(value) or rule(float(value)) is not None:
                    add("parameter", i, "levels", value, f"each level {expected}")
            if all(_number(v) for v in levels):
                if len(set(float(v) for v in levels)) != len(levels):
                    add("parameter", i, "levels", levels, "distinct levels")
                levels = tuple(float(v) for v in levels)
    else:
        if "levels" in entry:
            add("parameter", i, "levels", entry["levels"], f"no levels for a {distribution} parameter (low, high)")
        for key in ("low", "high"):
            value = entry.get(key)
            if not _number(value) or rule(float(value)) is not None:
                add("parameter", i, key, value, expected)
        low, high = entry.get("low"), entry.get("high")
        if _number(low) and _number(high):
            low, high = float(low), float(high)
            if not low < high:
                add("parameter", i, "high", entry["high"], f"high > low = {low:g}")
            if distribution == "log-uniform" and not low > 0:
                add("parameter", i, "low", entry["low"], "low > 0 for a log-uniform parameter")
        points = entry.get("points")
        if points is not None and (isinstance(points, bool) or not isinstance(points, int) or points < 2):
            add("parameter", i, "points", points, "an integer >= 2 (grid points of a factorial)")
    if len(problems) > before:
        return None
    line = lines.get((("parameter", i), None))
    return Parameter(name, kind, target or None, index, distribution, low, high, levels, points, line)


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


_ARRAY_HEADER = re.compile(r"^\s*\[\[\s*([A-Za-z0-9_-]+)\s*\]\]")
_TABLE_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_-]+)\s*\]")
_KEY = re.compile(r"^\s*([A-Za-z0-9_-]+)\s*=")


def _locate(text):
    """Line numbers of the tables and keys of a TOML text: {((table, index), key or None): line}."""
    lines, table, counters = {}, (None, None), {}
    for number, line in enumerate(text.splitlines(), start=1):
        if match := _ARRAY_HEADER.match(line):
            counters[match[1]] = counters.get(match[1], -1) + 1
            table = (match[1], counters[match[1]])
            lines[(table, None)] = number
        elif match := _TABLE_HEADER.match(line):
            table = (match[1], None)
            lines[(table, None)] = number
        elif match := _KEY.match(line):
            lines.setdefault((table, match[1]), number)
    return lines


# -- evaluation ------------------------------------------------------------------------------------

@dataclass
class _Batch:
    """The swept designs of a sample as arrays: member fields (n, n_members), masses (n, n_masses)."""

    members: dict
    mass: np.ndarray
    v0: np.ndarray
    gamma: np.ndarray
    reasons: list
    valid: np.ndarray

    @classmethod
    def of(cls, space, values):
        base = space.design
        n = len(values)
        members = {f: np.tile(np.array([getattr(m, f) for m in base.members], dtype=float), (n, 1))
                   for f in MEMBER_FIELDS}
        mass = np.tile(np.array([m.mass_kg for m in base.masses], dtype=float), (n, 1))
        v0 = np.full(n, float(base.v0_mps))
        gamma = np.full(n, float(base.gamma))
        for k, p in enumerate(space.parameters):
            scope, field, _, _ = KINDS[p.kind]
            if scope == "member":
                members[field][:, p.index] = values[:, k]
            elif scope == "mass":
                mass[:, p.index] = values[:, k]
            elif field == "v0_mps":
                v0 = values[:, k].copy()
            else:
                gamma = values[:, k].copy()
        reasons = _design_problems(base, members, mass, v0, gamma)
        return cls(members, mass, v0, gamma, reasons, np.array([not r for r in reasons], dtype=bool))

    @classmethod
    def of_designs(cls, designs):
        """Explicit designs of one topology (each valid already) as arrays."""
        # every field of every member in one pass, read straight into one array (nested lists cost more)
        n, nm = len(designs), len(designs[0].members) if designs else 0
        if any(len(d.members) != nm for d in designs):
            raise ValueError(f"designs of one batch need the same members: design 0 has {nm}, others "
                             f"{sorted({len(d.members) for d in designs} - {nm})}")
        fields = operator.attrgetter(*MEMBER_FIELDS)
        table = np.fromiter(itertools.chain.from_iterable(fields(m) for d in designs for m in d.members), float,
                            count=n * nm * len(MEMBER_FIELDS)).reshape(n, nm, len(MEMBER_FIELDS))
        members = {f: np.ascontiguousarray(table[:, :, c]) for c, f in enumerate(MEMBER_FIELDS)}
        mass = np.array([[m.mass_kg for m in d.masses] for d in designs], dtype=float)
        v0 = np.array([d.v0_mps for d in designs], dtype=float)
        gamma = np.array([d.gamma for d in designs], dtype=float)
        return cls(members, mass, v0, gamma, [""] * len(designs), np.ones(len(designs), dtype=bool))


def _design_problems(base, members, mass, v0, gamma):
    """Per sample, every rule of lms.Mass, lms.Member and lms.Design it breaks, in their words."""
    n = len(v0)
    reasons = [[] for _ in range(n)]

    def flag(bad, message):
        for i in np.flatnonzero(bad):
            reasons[i].append(message(i))

    for c, m in enumerate(base.masses):
        expected = _design.positive(float("nan"))
        flag(~_VECTOR_RULES[_design.positive](mass[:, c]),
             lambda i, c=c, m=m, e=expected: f"Mass {m.id!r}: mass_kg = {float(mass[i, c])!r}, expected {e}")
    ranges_ok = np.ones((n, len(base.members)), dtype=bool)
    for j, m in enumerate(base.members):
        for field in MEMBER_FIELDS:
            rule = MEMBER_RULES[field]
            good = _VECTOR_RULES[rule](members[field][:, j])
            if field in ("crush_length_m", "p", "q", "s"):
                ranges_ok[:, j] &= good
            flag(~good, lambda i, j=j, m=m, f=field, e=rule(float("nan")):
                 f"Member {m.id!r}: {f} = {float(members[f][i, j])!r}, expected {e}")
        length, p, q, s = (members[f][:, j] for f in ("crush_length_m", "p", "q", "s"))
        with np.errstate(divide="ignore", invalid="ignore"):
            law = (q < p) | ((s < 1) & (q > p) & ((1 - s) / (q - p) > s / p))
        for i in np.flatnonzero(law & ranges_ok[:, j]):
            for name, expected in _design.crush_law_problems(float(length[i]), float(p[i]), float(q[i]), float(s[i])):
                value = float(members[name][i, j])
                reasons[i].append(f"member {m.id!r}: {name} = {value!r}, expected {expected}")
    for field, values in (("v0_mps", v0), ("gamma", gamma)):
        flag(~_VECTOR_RULES[_design.positive](values), lambda i, f=field, v=values:
             f"Design 'Design': {f} = {float(v[i])!r}, expected {_design.positive(float('nan'))}")
    return ["; ".join(r) for r in reasons]


def _sequential_sum(columns):
    """Sum of columns left to right from 0, as Python's sum() over one design's values."""
    total = np.zeros(columns.shape[0])
    for c in range(columns.shape[1]):
        total = total + columns[:, c]
    return total


def _python_square(values):
    """values**2 as Python computes it on each float (pow, which rounds differently from x*x)."""
    return np.array([v**2 for v in values.tolist()], dtype=float)


def _tuned(batch, rows):
    """F_s, F_p, k of the given rows (eqs. 21-22, as lms.tune computes them on one design)."""
    m = {f: a[rows] for f, a in batch.members.items()}
    total = _sequential_sum(batch.mass[rows])[:, None]
    gamma = batch.gamma[rows][:, None]
    v0 = batch.v0[rows]
    fs = np.empty_like(m["energy_index"])
    # lms.tune squares a Python float; grouping rows by V0 keeps that exact arithmetic (groups found by one
    # sort, not one pass over the rows for each V0: a swept V0 has as many values as samples)
    values, which = np.unique(v0, return_inverse=True)
    groups = np.split(np.argsort(which, kind="stable"), np.cumsum(np.bincount(which, minlength=len(values)))[:-1])
    for v, same in zip(values, groups):
        fs[same] = steady_force(m["energy_index"][same], m["crush_length_m"][same], m["p"][same], m["q"][same],
                                m["s"][same], total[same], float(v), gamma[same])
    fp = m["s"] * fs
    k = fp / (m["p"] * m["crush_length_m"])
    return fs, fp, k


def _member_tables(design, batch, rows, options):
    """Stacked member tables P (n_rows, n_members, N_PARAMS), built as lms.simulate.member_table does.

    design : any design of the batch (gives the two-way flags).
    """
    m = {f: a[rows] for f, a in batch.members.items()}
    fs, fp, k = _tuned(batch, rows)
    length = m["crush_length_m"]
    P = np.zeros(length.shape + (layout.N_PARAMS,))
    P[..., layout.C] = m["clearance_m"]
    P[..., layout.DP] = m["p"] * length
    P[..., layout.DS] = m["q"] * length
    P[..., layout.L] = length
    P[..., layout.FP] = fp
    P[..., layout.FS] = fs
    P[..., layout.K] = k
    P[..., layout.TWO] = np.array([1.0 if mb.two_way else 0.0 for mb in design.members])
    bottoming = options.bottoming
    stack = np.full_like(k, options.stack_stiffness_npm)
    P[..., layout.FB] = 0.0 if bottoming == "idle" else fs
    P[..., layout.KB] = {"elastic": k, "stiff": options.stiff_factor * k, "hold": 0.0 * k, "idle": 0.0 * k,
                         "stack": stack}[bottoming]
    P[..., layout.KUB] = {"stiff": options.stiff_factor * k, "stack": stack}.get(bottoming, k)
    P[..., layout.STACK] = 1.0 if bottoming == "stack" else 0.0
    return layout.derive(P), fs, fp


def _inverse_masses(design, batch, rows):
    """1/m_rear + 1/m_front that each member sees (0 for a barrier end), (n_rows, n_members)."""
    free, rear, front = design.topology()
    m = batch.mass[rows][:, free]
    zero = np.zeros((m.shape[0], len(rear)))
    inv_r = np.where(rear >= 0, 1.0 / m[:, np.maximum(rear, 0)], zero)
    inv_f = np.where(front >= 0, 1.0 / m[:, np.maximum(front, 0)], zero)
    return inv_r + inv_f


def _law_limits(design, batch, rows, options, P, fs, fp):
    """`lms.simulate.step_limits` of the given rows, vectorised: {law: (n_rows,) limit [s]}.

    P, fs, fp : the rows' member tables and forces (`_member_tables`).
    """
    from .simulate import _verlet_slopes

    inverse = _inverse_masses(design, batch, rows)
    with np.errstate(divide="ignore"):
        omega = np.sqrt(np.max(_verlet_slopes(P) * inverse, axis=1, initial=0.0))
        limits = {"the stiffest member": np.where(omega > 0.0, 1.0 / omega, np.inf)}
    if options.bottoming == "stack":
        largest = np.where(inverse > 0, inverse, -np.inf).max(axis=1)
        lightest = np.where(largest > 0, 1.0 / np.where(largest > 0, largest, 1.0), np.inf)
        limits["bottoming='stack'"] = np.sqrt(lightest / options.stack_stiffness_npm) / STACK_STEPS_PER_RADIAN
    if options.unloading == "paper-sign":
        force = np.maximum(fp, fs)
        one_way = np.array([not mb.two_way for mb in design.members])
        counts = one_way & (inverse != 0) & (force > 0)
        with np.errstate(over="ignore", divide="ignore"):
            candidate = options.sign_velocity_mps / (inverse * force)
        limits["unloading='paper-sign'"] = np.where(counts, candidate, np.inf).min(axis=1)
    return limits


def _step_limit(space, batch, rows):
    """The largest step [s] each of the rows allows under the space's options (inf if none limits it)."""
    rows = np.flatnonzero(rows)
    P, fs, fp = _member_tables(space.design, batch, rows, space.options)
    limits = _law_limits(space.design, batch, rows, space.options, P, fs, fp)
    return np.min(np.stack(list(limits.values())), axis=0)


def evaluate(space, values, options=None, *, start=0):
    """Simulate samples of a space, one summary row per sample.

    Builds the stacked member tables directly (no `lms.Design` per sample) and runs the batch
    kernel; each row equals `lms.simulate_batch` of the sample's explicit design
    (`Space.design_at`) bit for bit.

    Parameters
    ----------
    space : Space
    values : ndarray
        (n, n_parameters) parameter values, in their units (`Space.sample`).
    options : lms.Options, optional
        Default `Space.options_for` these values (the step rule applied to them).
    start : int
        Index of the first sample in its sweep (the ``sample`` column).

    Returns
    -------
    pandas.DataFrame
        ``sample``; one column per parameter (its name); ``lambda_sum`` (Σλ over all members);
        then the columns of `lms.simulate_batch`: ``failed`` and ``failure`` (why a sample did
        not run: the rules of `lms.Design` it breaks, in their words, or a step too coarse for
        its explicit laws), peak, stop time, front share, energies, beyond-length energy and
        crush ratios (overall and per member), rebound speeds.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    if values.shape[1] != len(space.parameters):
        raise ValueError(f"values have {values.shape[1]} columns, expected {len(space.parameters)}: "
                         f"{', '.join(space.names)}")
    options = space.options_for(values) if options is None else options
    batch = _Batch.of(space, values)
    n = len(values)
    failure = list(batch.reasons)
    rows = np.flatnonzero(batch.valid)
    P, fs, fp = _member_tables(space.design, batch, rows, options)
    coarse = np.zeros(len(rows), dtype=bool)
    for law, limit in _law_limits(space.design, batch, rows, options, P, fs, fp).items():
        for r in np.flatnonzero((options.dt_s > limit) & ~coarse):
            failure[rows[r]] = too_coarse(options, law, float(limit[r]))
        coarse |= options.dt_s > limit
    total = _sequential_sum(batch.mass)
    barrier = _sequential_sum(batch.mass[:, [i for i, m in enumerate(space.design.masses) if m.at_barrier]])
    v0_squared = _python_square(batch.v0)
    e0 = 0.5 * total * v0_squared
    contact = 0.5 * barrier * v0_squared
    free, rear, front = space.design.topology()
    nm, nf = len(space.design.members), len(free)
    out = {"scalars": np.full((n, layout.N_SCALARS), np.nan),
           "members": np.full((n, nm, layout.N_MEMBER_SUMMARY), np.nan),
           "v_min": np.full((n, nf), np.nan), "v_end": np.full((n, nf), np.nan)}
    run = rows[~coarse]
    if len(run):
        done = run_arrays(P[~coarse], batch.mass[run][:, free], rear, front, batch.v0[run], e0[run], contact[run],
                          options)
        for key, array in done.items():
            out[key][run] = array
    import pandas as pd

    with np.errstate(invalid="ignore", divide="ignore"):
        summary = summary_frame(space.design, out, batch.members["crush_length_m"],
                                np.where(batch.valid, e0, np.nan), failure)
    head = {"sample": np.arange(start, start + n, dtype=np.int64)}
    head.update({name: values[:, k] for k, name in enumerate(space.names)})
    head["lambda_sum"] = _sequential_sum(batch.members["energy_index"])
    return pd.concat([pd.DataFrame(head), summary], axis=1)


def evaluate_chunked(space, values, options=None, *, chunk=MAX_CHUNK):
    """`evaluate` in chunks of `chunk` samples (bounded memory), locally; one frame."""
    import pandas as pd

    values = np.atleast_2d(np.asarray(values, dtype=float))
    options = space.options_for(values) if options is None else options
    parts = [evaluate(space, values[lo:lo + chunk], options, start=lo) for lo in range(0, len(values), chunk)]
    return pd.concat(parts, ignore_index=True)


# -- sweeps: chunks, Parquet parts, resume, backends --------------------------------------------------

@dataclass(frozen=True)
class SweepResult:
    """What `run_sweep` did.

    Attributes
    ----------
    path : pathlib.Path
        The Parquet dataset folder (read it with `read_sweep`).
    manifest : dict
        The sweep's definition (``_manifest.json``).
    chunks_before : int
        Chunks already written when this call started (a resumed sweep).
    chunks_run : int
        Chunks this call evaluated.
    designs_run : int
        Designs this call evaluated.
    elapsed_s : float
        Wall time of this call. [s]
    """

    path: Path
    manifest: dict
    chunks_before: int
    chunks_run: int
    designs_run: int
    elapsed_s: float

    @property
    def designs_per_s(self):
        """Designs this call evaluated per second of wall time. [1/s]"""
        return self.designs_run / self.elapsed_s if self.elapsed_s > 0 else float("nan")

    def frame(self):
        """The whole sweep as one DataFrame (`read_sweep`)."""
        return read_sweep(self.path)


def default_chunk(n, options, n_members):
    """Designs per chunk: each task runs >= `MIN_TASK_S` on one thread, >= `MIN_CHUNKS` chunks if they can.

    At most `n`.
    """
    per_design = options.n_steps * n_members * COST_PER_MEMBER_STEP_S
    chunk = max(math.ceil(MIN_TASK_S / per_design), min(MAX_CHUNK, math.ceil(n / MIN_CHUNKS)))
    return int(min(chunk, n))


def run_sweep(space, out, n=None, *, sampler="sobol", seed=0, chunk=None, scheduler=None, progress=True):
    """Sample a space and evaluate it chunk by chunk into a Parquet dataset folder; resume if started.

    Parameters
    ----------
    space : Space
    out : str or Path
        Folder to write (``results.parquet``): ``_manifest.json`` and ``part-NNNNNN.parquet``, one
        per chunk, each written to a temporary name and renamed. If it holds a started sweep
        with the same definition (space file and base design, n, seed, sampler, chunk, options),
        only its missing chunks are run; a different one raises ValueError.
    n : int, optional
        Designs (for ``factorial``: the grid's size, or None).
    sampler : {"sobol", "lhs", "factorial"}
    seed : int
    chunk : int, optional
        Designs per chunk (one Dask task, one part file). Default `default_chunk`, or the
        chunk of the sweep being resumed.
    scheduler : None, "local", str or distributed.Client
        None: this process on all cores (the numba-parallel batch kernel). ``"local"``: a Dask
        ``LocalCluster`` of one single-threaded worker per core. An address
        (``"tcp://host:8786"``): that Dask scheduler. A ``distributed.Client``: its cluster.
        Each task then runs with as many numba threads as its host has cores per worker
        thread. Every backend gives the same numbers, bit for bit.
    progress : bool or callable
        True: a progress line with designs per second on stderr. A callable is called as
        ``progress(done, total, designs_per_s)`` after each chunk is written.

    Returns
    -------
    SweepResult
    """
    started = time.perf_counter()
    values = space.sample(n, sampler, seed)
    n = len(values)
    options = space.options_for(values)
    too_long = steps_problem(options)  # lms run's size check, before anything is written
    if too_long:
        finest = " (step = \"finest\": the finest any sample needs)" if options.dt_s != space.options.dt_s else ""
        raise ValueError(f"{space.path}: every sample runs at dt_s = {options.dt_s:.3g} s{finest} to t_end_s = "
                         f"{options.t_end_s:g} s: expected {too_long}")
    out = Path(out)
    previous = _read_manifest(out)
    if chunk is None:
        chunk = previous["chunk"] if previous else default_chunk(n, options, len(space.design.members))
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk = {chunk!r}, expected an integer >= 1")
    chunk = int(chunk)
    manifest = _manifest(space, n, seed, sampler, chunk, options)
    if previous is not None:
        for key in RESUME_KEYS:
            if previous.get(key) != manifest[key]:
                raise ValueError(f"{out} holds another sweep ({key} {previous.get(key)!r} there, {manifest[key]!r} now): "
                                 "expected the same space, n, seed, sampler, chunk and options to resume, or another out")
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"{out} exists and is not a sweep (no {MANIFEST}): expected a new or empty folder")
    fingerprint = _fingerprint(manifest)
    n_chunks = manifest["n_chunks"]
    if previous is not None:  # every part found is checked before any work: one from elsewhere is named
        columns = list(evaluate(space, values[:0], options).columns)
        done = {k for k in range(n_chunks) if _part_ok(out, k, chunk, n, fingerprint, columns)}
    else:
        done = set()
    todo = [k for k in range(n_chunks) if k not in done]
    # the cluster is reached before the manifest is written: a bad address leaves nothing behind
    with _cluster(scheduler) as client:
        if previous is None:
            _write_json(out / MANIFEST, manifest)
        for stale in out.glob(".part-*.tmp"):  # a part being written when the sweep was killed
            stale.unlink()
        bar = _Progress(n, sum(_rows(k, chunk, n) for k in done), progress)

        def write(k, frame):
            _write_part(out, k, frame, fingerprint)
            bar.update(len(frame))

        try:
            if client is None:
                for k in todo:
                    lo, hi = k * chunk, min(n, (k + 1) * chunk)
                    write(k, evaluate(space, values[lo:hi], options, start=lo))
            else:
                _run_dask(client, space, values, options, chunk, todo, write)
        finally:
            bar.close()
    designs = sum(_rows(k, chunk, n) for k in todo)
    return SweepResult(out, manifest, len(done), len(todo), designs, time.perf_counter() - started)


def read_sweep(path, columns=None):
    """Read a finished sweep folder as one DataFrame, rows in sample order.

    Raises ValueError if chunks are missing (run the same sweep again to resume it).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    manifest = _read_manifest(path)
    if manifest is None:
        raise ValueError(f"{path}: expected a sweep folder with {MANIFEST}")
    parts = [_part(path, k) for k in range(manifest["n_chunks"])]
    missing = [p.name for p in parts if not p.is_file()]
    if missing:
        raise ValueError(f"sweep {path} is incomplete: {len(missing)} of {len(parts)} chunks missing (first "
                         f"{missing[0]}); expected all, run the same sweep again to resume it")
    fingerprint = _fingerprint(manifest)
    first = None
    for k in range(manifest["n_chunks"]):  # every part of this sweep, all of one schema (the first part's)
        _part_ok(path, k, manifest["chunk"], manifest["n"], fingerprint, first)
        if first is None:
            first = _part_schema(_part(path, k)).names
    tables = []
    for p in parts:
        try:
            tables.append(pq.read_table(p, columns=columns))
        except (pa.ArrowException, OSError) as error:
            raise ValueError(f"{p}: expected a Parquet part of sweep {path} ({' '.join(str(error).split())})") from None
    return pa.concat_tables(tables).to_pandas()


def _manifest(space, n, seed, sampler, chunk, options):
    return {
        "format": FORMAT,
        "space_file": space.path,
        "space_sha256": hashlib.sha256(space.text.encode("utf-8")).hexdigest(),
        "space": space.text,
        "dataset": space.dataset,
        "mode": space.mode,
        "design_sha256": hashlib.sha256(repr(space.design).encode("utf-8")).hexdigest(),
        "parameters": [{"name": p.name, "distribution": p.distribution, "low": p.low, "high": p.high,
                        "levels": None if p.levels is None else list(p.levels), "points": p.points}
                       for p in space.parameters],
        "n": int(n),
        "seed": int(seed),
        "sampler": sampler,
        "chunk": int(chunk),
        "n_chunks": int(math.ceil(n / chunk)),
        "step": space.step,
        "options": options.to_dict(),
    }


def _fingerprint(manifest):
    """What a part must carry to belong to the sweep of `manifest`: a digest of its definition (`RESUME_KEYS`)."""
    definition = json.dumps({key: manifest[key] for key in RESUME_KEYS}, sort_keys=True)
    return hashlib.sha256(definition.encode("utf-8")).hexdigest()


def _read_manifest(out):
    """The manifest of a sweep folder (None if it has none), checked to be one lms sweep wrote."""
    path = Path(out) / MANIFEST
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: expected the JSON manifest lms sweep wrote ({error}); delete the folder or "
                         "choose another out") from None
    required = (*RESUME_KEYS, "n_chunks")
    if isinstance(manifest, dict) and manifest.get("format") == "lms-sweep/1":
        raise ValueError(f"{path}: written by an older lms (format 'lms-sweep/1', whose parts carry no stamp of their "
                         f"sweep): expected format {FORMAT!r}; its parts are intact Parquet files "
                         "(pyarrow.parquet reads them), and the same sweep into a new out resumes nothing but runs "
                         "anew")
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT or any(k not in manifest for k in required):
        found = type(manifest).__name__ if not isinstance(manifest, dict) else (
            f"format {manifest.get('format')!r}, keys {', '.join(sorted(map(str, manifest))) or 'none'}")
        raise ValueError(f"{path}: expected a JSON object of format {FORMAT!r} with {', '.join(required)} (found "
                         f"{found}); delete the folder or choose another out")
    ok = all(isinstance(manifest[k], int) and not isinstance(manifest[k], bool) and manifest[k] >= 1
             for k in ("n", "chunk", "n_chunks")) and manifest["n_chunks"] == math.ceil(manifest["n"] / manifest["chunk"])
    if not ok:
        raise ValueError(f"{path}: expected integers n, chunk >= 1 and n_chunks = ceil(n / chunk) (found n "
                         f"{manifest['n']!r}, chunk {manifest['chunk']!r}, n_chunks {manifest['n_chunks']!r})")
    return manifest


def _write_json(path, data):
    from .files import write_atomic

    write_atomic(path, lambda tmp: Path(tmp).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8"))


def _part(out, k):
    return Path(out) / f"part-{k:06d}.parquet"


def _rows(k, chunk, n):
    return min(n, (k + 1) * chunk) - k * chunk


def _part_schema(path):
    """The Arrow schema of a part file, or ValueError naming it (junk, truncated: not Parquet)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return pq.read_schema(path)
    except (pa.ArrowException, OSError) as error:
        raise ValueError(f"{path}: expected a Parquet part lms sweep wrote ({' '.join(str(error).split())}); delete "
                         "it to run its chunk again") from None


def _part_ok(out, k, chunk, n, fingerprint, columns=None):
    """True if chunk k's part file exists; ValueError naming it unless it is this sweep's (a renamed part is complete).

    A part must be Parquet, carry this sweep's `fingerprint` and chunk number, hold the chunk's
    rows and, if `columns` are given, exactly those columns.
    """
    import pyarrow.parquet as pq

    path = _part(out, k)
    if not path.is_file():
        return False
    schema = _part_schema(path)
    try:
        stamp = json.loads((schema.metadata or {}).get(PART_KEY, b"null"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        stamp = None
    expected = {"fingerprint": fingerprint, "chunk": k}
    if stamp != expected:
        found = "no sweep's stamp" if not isinstance(stamp, dict) else (
            f"chunk {stamp.get('chunk')!r} of sweep {str(stamp.get('fingerprint'))[:12]}")
        raise ValueError(f"{path}: expected chunk {k} of this sweep (fingerprint {fingerprint[:12]}), found {found}: "
                         "a part of another sweep; delete it to run its chunk again")
    if columns is not None and schema.names != list(columns):
        raise ValueError(f"{path}: expected the columns {', '.join(columns)}; found {', '.join(schema.names)}")
    rows = pq.read_metadata(path).num_rows
    if rows != _rows(k, chunk, n):
        raise ValueError(f"{path} has {rows} rows, expected {_rows(k, chunk, n)}: not a part of this sweep")
    return True


def _write_part(out, k, frame, fingerprint):
    """Write chunk k under a temporary name (.part-NNNNNN.parquet.*.tmp) and rename it into place.

    The part carries its sweep's `fingerprint` and its chunk number in the file's metadata
    (`PART_KEY`), so that a resume can tell it from a part of another sweep.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    stamp = json.dumps({"fingerprint": fingerprint, "chunk": k}, sort_keys=True).encode("utf-8")
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), PART_KEY: stamp})
    path = _part(out, k)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _evaluate_task(space, values, options, start, k, threads):
    """One chunk on a Dask worker, with `threads` numba threads."""
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    return k, evaluate(space, values, options, start=start)


def _threads_per_task(client):
    """Numba threads per task: a host's cores over the worker threads it runs (at least 1)."""
    workers = client.scheduler_info(n_workers=-1)["workers"]
    cores = client.run(os.cpu_count)
    per_host = {}
    for address, info in workers.items():
        host = info.get("host", address)
        total, threads = per_host.get(host, (0, 0))
        per_host[host] = (max(total, cores.get(address) or 1), threads + info["nthreads"])
    return max(1, min(total // threads for total, threads in per_host.values())) if per_host else 1


class SchedulerError(ValueError):
    """The Dask scheduler of a sweep cannot be reached (`scheduler`: as given; `reason`: why)."""

    def __init__(self, scheduler, reason):
        self.scheduler, self.reason = scheduler, reason
        super().__init__(f"scheduler = {scheduler!r}: expected None, 'local', the address of a running Dask "
                         f"scheduler (tcp://host:8786) or a distributed.Client ({reason})")


@contextlib.contextmanager
def _cluster(scheduler):
    """The Dask client of `scheduler` (None: this process), connected on entry and closed on exit if opened here."""
    if scheduler is None:
        yield None
        return
    from distributed import Client, LocalCluster

    cluster = None
    if isinstance(scheduler, Client):
        client = scheduler
    elif not isinstance(scheduler, str):
        raise SchedulerError(scheduler, f"a {type(scheduler).__name__}")
    else:
        try:
            if scheduler == "local":
                cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                client = Client(cluster)
            else:
                client = Client(scheduler)
        except (OSError, ValueError, TypeError) as error:  # a malformed address, no scheduler there, a timeout
            if cluster is not None:
                cluster.close()
            raise SchedulerError(scheduler, " ".join(str(error).split()) or type(error).__name__) from None
    try:
        yield client
    finally:
        if cluster is not None:
            client.close()
            cluster.close()


def _run_dask(client, space, values, options, chunk, todo, write):
    """Evaluate the chunks `todo` on the cluster of a Dask `client`, writing each part as it comes back."""
    from distributed import as_completed

    threads = _threads_per_task(client)
    n = len(values)
    in_flight = max(2, 2 * sum(w["nthreads"] for w in client.scheduler_info(n_workers=-1)["workers"].values()))
    pending = list(todo)

    def submit(k):
        lo, hi = k * chunk, min(n, (k + 1) * chunk)
        return client.submit(_evaluate_task, space, values[lo:hi], options, lo, k, threads, pure=False)

    queue = as_completed([submit(pending.pop(0)) for _ in range(min(in_flight, len(pending)))])
    for future in queue:
        k, frame = future.result()
        write(k, frame)
        if pending:
            queue.add(submit(pending.pop(0)))


class _Progress:
    """A progress line on stderr with designs per second, or a callback."""

    def __init__(self, total, done, progress, stream=None):
        self.total, self.done, self.start_done = total, done, done
        self.callback = progress if callable(progress) else None
        self.enabled = bool(progress) and self.callback is None
        self.stream = sys.stderr if stream is None else stream
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.perf_counter()
        self.shown = 0.0
        if self.enabled and done:
            print(f"sweep: resuming, {done:,} of {total:,} designs already done", file=self.stream, flush=True)

    def rate(self):
        elapsed = time.perf_counter() - self.started
        return (self.done - self.start_done) / elapsed if elapsed > 0 else 0.0

    def update(self, k):
        self.done += k
        if self.callback is not None:
            self.callback(self.done, self.total, self.rate())
            return
        now = time.perf_counter()
        if self.enabled and (now - self.shown >= (0.2 if self.tty else 5.0) or self.done == self.total):
            self.shown = now
            rate = self.rate()
            left = (self.total - self.done) / rate if rate > 0 else float("nan")
            line = (f"sweep: {self.done:,}/{self.total:,} designs ({100 * self.done / self.total:.0f} %), "
                    f"{rate:,.0f} designs/s, {left:,.0f} s left")
            print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=self.stream, flush=True)

    def close(self):
        if self.enabled and self.tty:
            print(file=self.stream, flush=True)


# -- Pareto fronts ----------------------------------------------------------------------------------

# Objectives a front can be taken over, and whether each is minimised or maximised.
OBJECTIVE_SENSES = {"peak_body_decel_g": "min", "front_share": "max", "max_crush_ratio": "min",
                    "body_stop_ms": "min", "beyond_length_energy_fraction": "min",
                    "kinetic_energy_fraction_end": "min"}
DEFAULT_OBJECTIVES = ("peak_body_decel_g", "front_share", "max_crush_ratio", "body_stop_ms")


def pareto_front(frame, objectives=DEFAULT_OBJECTIVES, *, limits=None, constrained=True):
    """The non-dominated designs of a sweep for some objectives, under the design constraints.

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows of `evaluate` / `read_sweep` (``lambda_sum`` and the per-member crush ratios).
    objectives : sequence of str
        Keys of `OBJECTIVE_SENSES`: front share is maximised, the others minimised; a body that
        never stops counts as the worst stop time; values closer than `lms.result.RESOLUTION` are equal.
    limits : lms.search.Limits, optional
        The constraints of the λ search (every member's crush ratio <= ``max_crush_ratio``, work
        beyond the crush lengths <= ``beyond_length_max`` of E0), applied through
        `lms.search.violations`; default ``Limits(32, 0.65)`` (its goals play no part here).
    constrained : bool
        False: the front of every design that ran, constraints or not.

    Returns
    -------
    pandas.DataFrame
        The front's rows (a copy), best first by the first objective.
    """
    unknown = [o for o in objectives if o not in OBJECTIVE_SENSES]
    if unknown or not objectives:
        raise ValueError(f"objectives {unknown or list(objectives)!r}: expected some of {', '.join(OBJECTIVE_SENSES)}")
    candidates = frame[~frame["failed"].to_numpy()]
    if constrained:
        candidates = candidates[meets_constraints(candidates, limits).to_numpy()]
    keep = _non_dominated(_minimised(candidates, objectives))
    return candidates.iloc[keep].sort_values(list(objectives), kind="stable").copy()


def meets_constraints(frame, limits=None):
    """Which rows meet the λ search's constraints (`lms.search.violations`): a boolean Series.

    Every member's crush ratio <= ``limits.max_crush_ratio`` and the work beyond the crush
    lengths <= ``limits.beyond_length_max`` of E0; default ``lms.search.Limits(32, 0.65)``. A
    failed row never does.
    """
    import pandas as pd

    from .search import Limits, violations

    limits = Limits(32.0, 0.65) if limits is None else limits
    members = [c[len("max_crush_ratio_"):] for c in frame.columns if c.startswith("max_crush_ratio_")]
    if not len(frame):
        return pd.Series(np.zeros(0, dtype=bool), index=frame.index)
    _, constraints = violations(frame, frame["lambda_sum"].to_numpy(), limits, members)
    ok = (constraints.sum(axis=1) == 0) & ~frame["failed"].to_numpy()
    return pd.Series(ok, index=frame.index)


def dominating(frame, point, objectives=DEFAULT_OBJECTIVES):
    """The rows of `frame` that dominate `point` (a mapping or row with the objectives)."""
    values = _minimised(frame, objectives)
    target = _minimised(point, objectives)[0]
    better = np.all(values <= target, axis=1) & np.any(values < target, axis=1)
    return frame[better]




def _minimised(frame, objectives):
    """Objective matrix to minimise: maximised objectives negated, NaN (never stopped) as +inf,
    rounded to `lms.result.RESOLUTION`."""
    import pandas as pd

    if isinstance(frame, dict):
        frame = pd.DataFrame([frame])
    elif isinstance(frame, pd.Series):
        frame = frame.to_frame().T
    columns = []
    for o in objectives:
        v = frame[o].to_numpy(dtype=float)
        v = resolved(v)
        columns.append(np.where(np.isnan(v), np.inf, -v if OBJECTIVE_SENSES[o] == "max" else v))
    return np.column_stack(columns) if columns else np.empty((len(frame), 0))


def _non_dominated(values):
    """Indices of the rows no other row dominates (minimisation), in input order."""
    if len(values) == 0:
        return np.array([], dtype=np.int64)
    order = np.lexsort(values.T[::-1])
    front = []
    points = np.empty_like(values)
    for i in order:  # a row can only be dominated by rows before it in lexicographic order
        x = values[i]
        if front:
            f = points[:len(front)]
            if np.any(np.all(f <= x, axis=1) & np.any(f < x, axis=1)):
                continue
        points[len(front)] = x
        front.append(i)
    return np.sort(np.array(front, dtype=np.int64))
