"""Command line: ``lms run`` simulates one crash and prints its summary; ``lms search`` and ``lms fit``
search and fit designs.

Every bad argument, dataset or output path ends in one line on stderr naming the option (as
typed on the command line) or the file, and exit status 2; outputs are checked before anything
is simulated and written only once the run has given finite numbers. JSON is strict (no NaN)
and its floats are rounded to 12 significant digits (`lms.jsonout`).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from lms.model import design as _design
from . import jsonout
from lms.model.dataset import COLUMNS, PAPER_DATASET, ProblemsError, load_dataset
from .files import output_problem, write_atomic
from lms.model.options import BOTTOMING, MAX_STEPS, STEP_RULES, TWO_WAY, UNLOADING, Options, steps_problem


SEARCH_OBJECTIVE = """objective J (lower is better), in three tiers:
  J = peak / limit                               every constraint and goal met (J <= 1)
  J = 1 + 10 * sum(goal violations)              only goals fail (1 < J <= 5001)
  J = 10002 + 10 * sum(all violations)           a constraint fails (J >= 10002)
constraints: every member's |d|max / L <= --max-crush-ratio; work beyond the crush lengths
  <= --beyond-length-max of E0
goals: peak body deceleration <= the dataset's limit (32 g); front-structure share >= its
  minimum (65 %); kinetic energy at the end <= --ke-end-max of E0; |sum(lambda) - 1| <=
  --lambda-sum-tolerance (eq. 16); the body stops within the crash
each violation is measured past its limit, over the limit, and counts at most 100."""


# lms.crashtests.fit's objective and default budget, told here so that `lms --help` needs neither pandas nor scipy
# (a test holds them equal to lms.crashtests.fit's)
FIT_OBJECTIVE = """objective J (lower is better), over the window of evaluation (0 to --t-end):
  e_body, e_engine = RMS(simulated - measured) / max|measured| of the CFC 60 decelerations
        (body: mean of the rear-seat crossmembers X, or the --pulse file; engine: top of engine X)
  e_rebound = |rebound_sim - rebound_meas| / V0 (body pulse; delta-V = V0 + rebound, reported)
  e_crush = |C_sim - C_meas| / C_meas, C the body's largest displacement (dynamic crush)
  --objective whole (default): J = (1.0 e_body + 0.5 e_engine + 1.0 e_crush + 1.0 e_rebound)
        / (sum of the weights of the terms the test measures)
  the residual crush is a target, not a term: the test's (average of the EV5's damage profile
        DPD1-6) against the model's permanent set (clearances plus each member's set at release
        along the body's longest chain): set members spring back nothing after they release
  --objective pulses (the fit before physical bounds): J = 0.8 e_body + 0.2 e_engine
  a member breaks its limits: J = 101 + 10 * sum(violations) + the above
constraints: every member's |d|max / L <= 1, work beyond the crush lengths <= 1 % of E0 (each
  violation past its limit over the limit, at most 100); and over 30-70 km/h (--speed-range):
  every crush member past its peak force at the lowest speed, every member inside its limits at
  the highest
fitted: the members' lambda (as shares summing to 1), gamma, the crush lengths and the crush
  members' p within the --bounds file (default data/fit/bounds.csv, physical: lengths
  0.05-1.0 m, mounts 0.01-0.10 m, p 0.02-0.20, no chain of members from the barrier to the body
  longer than the test's front-to-firewall distance, nor to the engine than its room ahead of
  the engine; 'legacy': the fit before them, lengths 0.05-1.5 m, p as the start design's);
  masses: the test mass split by the --topology's own mass shares; V0: the test's impact speed;
  unloading elastic unless --unloading says otherwise.
  The fit before physical bounds: --topology paper --bounds legacy --objective pulses
  --unloading rigid"""
# lms.crashtests.fit's POPSIZE and MAXITER (a test holds them equal), here so that the parser does not import scipy
FIT_POPSIZE = 6
FIT_MAXITER = 350


class CliError(Exception):
    """A bad argument or output: one line on stderr, exit status 2."""


# Negative numbers in every float spelling are values, not options: argparse's own matcher takes
# only -1 and -1.5, so `--dt -1e-5` would read as a missing value (its range check says why).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):  # one line, exit 2
        self.exit(2, f"lms: error: {message}\n")


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows each option's default in --help (not for flags, nor for options whose default is "none")."""

    def _get_help_string(self, action):
        if action.default is None or action.default is False or action.default is argparse.SUPPRESS or action.help is None:
            return action.help
        default = f"{action.default:g}" if isinstance(action.default, float) else str(action.default)
        return f"{action.help} (default: {default.replace('%', '%%')})"


def _version():
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lms")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


# Numeric options: dest -> (CLI name, kind, rule, unit). Each is read as text and judged here, so
# that a bad value is named by its option, with the value as typed.
def _at_least_one(value):
    return None if _design._finite(value) and value >= 1 else "a finite number >= 1"


def _share(value):
    return None if _design._finite(value) and 0 < value < 1 else "a number in (0, 1)"


def _integer_at_least(low):
    def rule(value):
        return None if value >= low else f"an integer >= {low}"
    return rule


def _integer_between(low, high):
    def rule(value):
        return None if low <= value <= high else f"an integer from {low} to {high:,}"
    return rule


RUN_NUMBERS = {
    "stiff_factor": ("--stiff-factor", float, _at_least_one, ""),
    "stack_stiffness": ("--stack-stiffness", float, _design.positive, "[N/m]"),
    "sign_velocity": ("--sign-velocity", float, _design.positive, "[m/s]"),
    "gamma": ("--gamma", float, _design.positive, ""),
    "v0": ("--v0", float, _design.positive, "[m/s]"),
    "t_end": ("--t-end", float, _design.positive, "[s]"),
    "dt": ("--dt", float, _design.positive, "[s]"),
    "record_every": ("--record-every", int, _integer_at_least(1), ""),
}
SEARCH_NUMBERS = {
    "t_end": ("--t-end", float, _design.positive, "[s]"),
    "max_crush_ratio": ("--max-crush-ratio", float, _design.positive, ""),
    "beyond_length_max": ("--beyond-length-max", float, _share, "[share of E0]"),
    "ke_end_max": ("--ke-end-max", float, _share, "[share of E0]"),
    "lambda_sum_tolerance": ("--lambda-sum-tolerance", float, _share, ""),
    # a generation is popsize x members designs held in memory at once: bounded, as lms fit's, before any work
    "popsize": ("--popsize", int, _integer_between(1, 1000), ""),
    "maxiter": ("--maxiter", int, _integer_between(1, 100_000), ""),
    "seed": ("--seed", int, _integer_at_least(0), ""),
}
FIT_NUMBERS = {
    "t_end": ("--t-end", float, _design.positive, "[s]"),
    # a generation is popsize x parameters designs held in memory at once: a bound before any work
    "popsize": ("--popsize", int, _integer_between(1, 1000), ""),
    "maxiter": ("--maxiter", int, _integer_between(1, 100_000), ""),
    "seed": ("--seed", int, _integer_at_least(0), ""),
    "mass": ("--mass", float, _design.positive, "[kg]"),
    "speed": ("--speed", float, _design.positive, "[km/h]"),
}
PREDICT_NUMBERS = {"t_end": ("--t-end", float, _design.positive, "[s]")}
MAX_PREDICT_SPEEDS = 1000
MAX_SWEEP_DESIGNS = 100_000_000  # their samples alone fill gigabytes beyond this
SWEEP_NUMBERS = {
    "n": ("--n", int, _integer_between(1, MAX_SWEEP_DESIGNS), ""),
    "seed": ("--seed", int, _integer_at_least(0), ""),
    "chunk": ("--chunk", int, _integer_at_least(1), ""),
}
# A run larger than this would need gigabytes or hours (lms.model.options.MAX_STEPS steps, this many history rows):
# refused up front, naming the options.
MAX_HISTORY_ROWS = 2_000_000


def _choices(values):
    return "{" + ",".join(values) + "}"


CHOICES = {"unloading": ("--unloading", UNLOADING), "bottoming": ("--bottoming", BOTTOMING),
           "two_way": ("--two-way", TWO_WAY)}


def _choice(args):
    """Check the named choices here rather than in argparse, so that the message has the house form."""
    for dest, (option, allowed) in CHOICES.items():
        if getattr(args, dest) not in allowed:
            raise CliError(f"{option} = {getattr(args, dest)}: expected one of {', '.join(allowed)}")


def _numbers(args, spec):
    """Convert and check the numeric options of `spec` in place; CliError naming the first bad one."""
    for dest, (option, kind, rule, unit) in spec.items():
        text = getattr(args, dest)
        if text is None or not isinstance(text, str):
            continue  # not given: its default is valid
        expected = rule(float("nan"))
        try:
            value = kind(text)
        except ValueError:
            value = None
        if kind is int and value is None:
            expected = rule(-math.inf) if rule(-math.inf) else "an integer"
        if value is None or rule(value) is not None:
            raise CliError(f"{option} = {text}: expected {expected}{' ' + unit if unit else ''}")
        setattr(args, dest, value)


def _outputs(pairs):
    """Check output paths before any work: CliError naming the option and the path."""
    seen = {}
    for option, path, folder in pairs:
        if path is None:
            continue
        problem = output_problem(path, folder=folder)
        if problem is not None:
            raise CliError(f"{option} = {path}: expected {problem}")
        key = os.path.abspath(path)
        if key in seen:
            raise CliError(f"{option} = {path}: expected another file than {seen[key]}'s")
        seen[key] = option


def build_parser():
    """The ``lms`` command's argument parser, one subcommand per task (``lms --help``)."""
    parser = _Parser(prog="lms", description="Lumped mass-spring frontal-crash models (Ofochebe et al. 2015).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = commands.add_parser("run", help="simulate one crash and print its summary",
                              description="Simulate one crash and print its summary: a table, or with --json one "
                                          "JSON object (floats to 12 significant digits).")
    defaults = Options()
    run.add_argument("--dataset", default=str(PAPER_DATASET), help="dataset folder")
    run.add_argument("--mode", required=True, help="structural mode of the dataset, e.g. normal or reversed")
    run.add_argument("--unloading", metavar=_choices(UNLOADING), default=defaults.unloading, help="unloading law of the one-way members")
    run.add_argument("--bottoming", metavar=_choices(BOTTOMING), default=defaults.bottoming, help="law beyond the crush length L")
    run.add_argument("--two-way", metavar=_choices(TWO_WAY), default=defaults.two_way, help="law of the two-way mounts")
    run.add_argument("--stiff-factor", default=defaults.stiff_factor, metavar="K", help="kappa of bottoming=stiff")
    run.add_argument("--stack-stiffness", default=defaults.stack_stiffness_npm, metavar="N_PER_M",
                     help="stiffness of a fully crushed member's solid stack, bottoming=stack [N/m]")
    run.add_argument("--sign-velocity", default=defaults.sign_velocity_mps, metavar="V",
                     help="regularization of unloading=paper-sign [m/s]")
    run.add_argument("--gamma", default=None, metavar="G", help="tolerance factor (default: the dataset's)")
    run.add_argument("--v0", default=None, metavar="V0", help="impact speed [m/s] (default: the dataset's)")
    run.add_argument("--t-end", default=defaults.t_end_s, metavar="S", help="crash duration [s]")
    run.add_argument("--dt", default=None, metavar="S",
                     help=f"integration step [s], refused if an explicit law needs a finer one, unless --step finest "
                          f"(default: the largest step the laws allow, at most {defaults.dt_s:g}: Options(step='finest'))")
    run.add_argument("--step", default=None, metavar=_choices(STEP_RULES),
                     help="finest: the largest step the laws allow, at most --dt; flag: --dt or a refusal "
                          "(default: finest without --dt, flag with it; lms.Options.step)")
    run.add_argument("--record-every", default=defaults.record_every, metavar="N",
                     help="keep every n-th step in the history")
    run.add_argument("--history", metavar="FILE.csv", help="write the time history as CSV")
    run.add_argument("--rerun", metavar="FILE.rrd", help="save a Rerun recording of the run (no viewer needed)")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    search = commands.add_parser(
        "search", help="search energy indices by differential evolution (the paper's future work)",
        description="Search the energy indices λ of some members by differential evolution, each generation one "
                    "parallel batch.",
        epilog=SEARCH_OBJECTIVE)
    search.add_argument("--dataset", default=str(PAPER_DATASET), help="dataset folder")
    search.add_argument("--mode", required=True, help="structural mode to search")
    search.add_argument("--members", help="comma-separated member ids to search (default: all)")
    search.add_argument("--unloading", metavar=_choices(UNLOADING), default=defaults.unloading, help="unloading law of the one-way members")
    search.add_argument("--bottoming", metavar=_choices(BOTTOMING), default=defaults.bottoming, help="law beyond the crush length L")
    search.add_argument("--two-way", metavar=_choices(TWO_WAY), default=defaults.two_way, help="law of the two-way mounts")
    search.add_argument("--t-end", default=defaults.t_end_s, metavar="S", help="crash duration [s]")
    search.add_argument("--max-crush-ratio", default=1.0, metavar="R",
                        help="largest |d| / L any member may reach (constraint; 1: within its length)")
    search.add_argument("--beyond-length-max", default=0.01, metavar="F",
                        help="largest share of E0 absorbed beyond the crush lengths (constraint)")
    search.add_argument("--ke-end-max", default=0.01, metavar="F", help="largest kinetic energy left, share of E0 (goal)")
    search.add_argument("--lambda-sum-tolerance", default=0.02, metavar="F", help="allowed |sum(lambda) - 1| (goal)")
    search.add_argument("--popsize", default=10, metavar="N", help="population per member searched")
    search.add_argument("--maxiter", default=30, metavar="N", help="generations")
    search.add_argument("--seed", default=0, metavar="S", help="seed of the search's random numbers")
    search.add_argument("--out", metavar="FOLDER", help="write the best design as a dataset folder")
    search.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    sweep = commands.add_parser("sweep", help="sample a design space and simulate it into Parquet (resumable)")
    sweep.add_argument("space", metavar="SPACE", help="design-space TOML file (see data/spaces/README.md)")
    sweep.add_argument("--n", default=None, help="designs (factorial: the grid's size, or omit)")
    sweep.add_argument("--out", required=True, metavar="RESULTS.parquet", help="Parquet dataset folder to write")
    sweep.add_argument("--sampler", choices=("sobol", "lhs", "factorial"), default="sobol")
    sweep.add_argument("--seed", default=0)
    sweep.add_argument("--chunk", default=None, help="designs per chunk (default: sized to the crash)")
    sweep.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="Dask scheduler address, or 'local' for a LocalCluster (default: this process, all cores)")
    sweep.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    fit = commands.add_parser(
        "fit", help="fit the LMS to a real crash test (differential evolution over parallel batches)",
        description="Fit a car to a crash test: the paper's four-mass topology, its masses scaled to the test mass "
                    "and V0 the test's, its members' λ, γ and crush lengths identified by differential evolution so "
                    "that the simulated body and engine pulses match the measured ones; prints the fitted "
                    "parameters, the ISO 18571 ratings and the pulse metrics measured beside simulated.",
        epilog=FIT_OBJECTIVE)
    source = fit.add_mutually_exclusive_group(required=True)
    source.add_argument("--test", metavar="FOLDER", help="folder of an NHTSA test (EV5 header and channels)")
    source.add_argument("--pulse", metavar="FILE", help="a body pulse file instead: NHTSA tsv or CSV, time [s] and "
                                                       "X acceleration, with or without a header line (needs --mass "
                                                       "and --speed)")
    fit.add_argument("--mass", metavar="KG", help="test mass of a --pulse fit [kg]")
    fit.add_argument("--speed", metavar="KMH", help="impact speed of a --pulse fit [km/h]")
    fit.add_argument("--channel-units", metavar="{g,m/s2}", help="units of the --pulse file's values (default: from "
                                                                "its header, else inferred from its velocity change)")
    fit.add_argument("--topology", default="fwd-transverse", metavar="NAME|FOLDER",
                     help="start car: fwd-transverse (default: front-wheel drive, transverse engine, six members), "
                          "paper (the paper's four masses and eight members, a rear-wheel-drive drive-line) or a "
                          "dataset folder")
    fit.add_argument("--bounds", default="physical", metavar="FILE|physical|legacy",
                     help="bounds CSV of the fitted parameters (default physical: data/fit/bounds.csv, with the "
                          "rows of the topology folder's own bounds.csv, if it has one, added or replacing)")
    fit.add_argument("--objective", default="whole", metavar="{whole,pulses}",
                     help="whole: the pulses, dynamic crush and rebound (the residual crush a target); pulses: the pulses alone")
    fit.add_argument("--members", help="comma-separated members whose λ is fitted (default: all)")
    fit.add_argument("--lengths", help="comma-separated members whose crush length is fitted (default: those the "
                                       "bounds give a range; 'none' for none)")
    fit.add_argument("--unloading", metavar=_choices(UNLOADING), default="elastic",
                     help="unloading law of the one-way members (default elastic: a crushed member springs back)")
    fit.add_argument("--bottoming", metavar=_choices(BOTTOMING), default=defaults.bottoming, help="law beyond the crush length L")
    fit.add_argument("--two-way", metavar=_choices(TWO_WAY), default=defaults.two_way, help="law of the two-way mounts")
    fit.add_argument("--t-end", default=defaults.t_end_s, metavar="S",
                     help="crash duration and end of the window of evaluation [s]")
    fit.add_argument("--popsize", default=FIT_POPSIZE, metavar="N", help="population per fitted parameter")
    fit.add_argument("--maxiter", default=FIT_MAXITER, metavar="N", help="generations")
    fit.add_argument("--seed", default=0, metavar="S", help="seed of the search's random numbers")
    fit.add_argument("--speed-range", default="30:70", metavar="LOW:HIGH|none",
                     help="speeds the fitted car must keep its load paths over [km/h]: every crush member past its "
                          "peak force at LOW, every member inside its length at HIGH (lms predict's range); none: "
                          "the test's speed alone")
    fit.add_argument("--out", metavar="FOLDER", help="write the fitted dataset (mode 'fitted'), fit.json, pulses.csv "
                                                     "and overlay.png")
    fit.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    predict = commands.add_parser(
        "predict", help="run a (fitted) car at other impact speeds, its members unchanged",
        description="Predictions of a car at other impact speeds: every member's tuned force kept (γ rescaled by "
                    "(V_fit / V)^2), the body pulse CFC 60 filtered as a test's; one row per speed: peak, time of "
                    "peak, delta-V, dynamic crush, rebound, restitution, separation crush, the most crushed member; "
                    "then the largest step between adjacent speeds.")
    predict.add_argument("--dataset", required=True, metavar="FOLDER",
                         help="dataset folder, e.g. the --out of lms fit (its fit.json gives the laws)")
    predict.add_argument("--mode", help="mode of the dataset (default: fitted if it has one, else its first)")
    predict.add_argument("--speeds", default="30:70:1", metavar="LOW:HIGH:STEP|V1,V2,...",
                         help="impact speeds [km/h] (default 30:70:1)")
    predict.add_argument("--t-end", metavar="S", help="crash duration [s] (default: the fit's)")
    predict.add_argument("--bottoming", metavar=_choices(BOTTOMING),
                         help="law beyond the crush length L (default: the fit's); hold: a member past its length "
                              "goes on crushing at its steady force")
    predict.add_argument("--out", metavar="FILE.csv", help="write the table as CSV")
    predict.add_argument("--figure", metavar="FILE.png", help="write the prediction figure")
    predict.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    view = commands.add_parser("view", help="open a Rerun recording in the Rerun viewer")
    view.add_argument("recording", metavar="FILE.rrd")
    view.add_argument("--web", action="store_true", help="serve the web viewer to a browser instead of a native window")
    view.add_argument("--bind", default="127.0.0.1", metavar="ADDRESS",
                      help="address the viewer's servers listen on (default 127.0.0.1; 0.0.0.0: every interface)")
    view.add_argument("--port", type=int, metavar="N", help="port of the viewer's gRPC server (default: a free one)")
    view.add_argument("--web-port", type=int, metavar="N", help="port of the web viewer's page (default: a free one)")
    return parser


def main(argv=None):
    """Run ``lms`` with `argv` (default: the command line); the exit status: 0 done, 2 refused."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return {"view": _view, "search": _search, "run": _run, "sweep": _sweep, "fit": _fit,
                "predict": _predict}[args.command](args)
    except ProblemsError as error:  # a dataset or a space file: every problem on a line of its own
        print(f"lms: error: {error}", file=sys.stderr)
    except (CliError, ValueError, KeyError, RuntimeError) as error:
        text = error.args[0] if isinstance(error, KeyError) and error.args else str(error)
        print(f"lms: error: {' '.join(str(text).split())}", file=sys.stderr)
    except OSError as error:  # a write that failed after the checks (a disk filled up, say)
        where = f"{error.filename}: " if error.filename else ""
        print(f"lms: error: {where}{error.strerror or error}", file=sys.stderr)
    return 2


def _wrote(path):
    print(f"wrote {path}", file=sys.stderr, flush=True)


def _check_step(design, options, automatic=None, given=(), history=True):
    """The run's size and the explicit laws' step limit, named by CLI option.

    `automatic`: where the step was chosen from the design's laws (no --dt), what set the design
    (the dataset folder and the options given), so that a too fine step is blamed on them;
    `given`: those options (--gamma, --v0), named among the remedies too; `history`: False for a
    command that keeps no history and has no --dt (lms search), whose step is its laws'.
    """
    from lms.model.simulate import step_limits, stiffest_member

    remedies = {"unloading='paper-sign'": f"a larger --sign-velocity than {options.sign_velocity_mps:g} m/s",
                "bottoming='stack'": f"a softer --stack-stiffness than {options.stack_stiffness_npm:g} N/m",
                "the stiffest member": "velocity Verlet's stability, omega dt <= 1: these masses are too light for "
                                       "these members"}
    laws = {"unloading='paper-sign'": "--unloading paper-sign", "bottoming='stack'": "--bottoming stack",
            "the stiffest member": "the stiffest member"}
    limits = step_limits(design, options)
    too_long = steps_problem(options)
    # an automatic step a law made finer than --dt's default is to blame on the design; the default itself is not
    if automatic is not None and too_long and min(limits.values()) <= options.dt_s:
        too_many = (f"{automatic}: the largest stable step is {options.dt_s:.3g} s, {options.n_steps:,} steps for "
                    f"--t-end = {options.t_end_s:g}: expected at most {MAX_STEPS:,} steps")
        binding = min(limits, key=limits.get)
        if binding != "the stiffest member":  # an explicit law's own limit, set by its option
            raise CliError(f"{too_many} ({laws[binding]} sets it: {remedies[binding]})")
        member, slope, joined = stiffest_member(design, options)
        masses = ", ".join(f"{mass} {kg:g} kg" for mass, kg in joined.items())
        raise CliError(f"{too_many} (member {member!r} is tuned to {slope:.3g} N/m between {masses}: check masses.csv "
                       f"and members.csv, whose masses and energy indices set it"
                       f"{''.join(f', and {flag}' for flag in given)})")
    if not history:
        if too_long:
            raise CliError(f"--t-end = {options.t_end_s:g}: {options.n_steps:,} steps of {options.dt_s:.3g} s (the "
                           f"step the searched laws allow), expected at most {MAX_STEPS:,} steps")
        return
    if too_long or options.n_steps // options.record_every > MAX_HISTORY_ROWS:
        raise CliError(f"--t-end = {options.t_end_s:g} at --dt = {options.dt_s:g} (every {options.record_every}-th "
                       f"step kept): expected at most {MAX_STEPS:,} steps and {MAX_HISTORY_ROWS:,} history rows")
    for law, limit in limits.items():
        if options.dt_s > limit:
            raise CliError(f"--dt = {options.dt_s:g}: expected at most {limit:.3g} s for {laws[law]} "
                           f"({'or ' if law != 'the stiffest member' else ''}{remedies[law]})")


def _finite_history(history):
    values = history.select_dtypes("number")
    bad = ~np.isfinite(values.to_numpy(dtype=float))
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise CliError(f"history column {values.columns[col]} = {values.iat[row, col]!r} at "
                       f"t = {history['t_s'].iat[row]:g} s: expected a finite number (the run produced a "
                       "non-finite value; nothing was written)")


def _run(args):
    from lms.model.simulate import simulate

    _choice(args)
    _numbers(args, RUN_NUMBERS)
    _outputs([("--history", args.history, False), ("--rerun", args.rerun, False)])
    if args.step is not None and args.step not in STEP_RULES:
        raise CliError(f"--step = {args.step}: expected one of {', '.join(STEP_RULES)}")
    step = args.step or ("finest" if args.dt is None else "flag")
    dt = Options().dt_s if args.dt is None else args.dt
    if args.t_end < dt:
        raise CliError(f"--t-end = {args.t_end:g}: expected at least one step of --dt = {dt:g} s")
    # the one step policy (Options.step): by default, no --dt, the largest step the laws allow; --dt, that step
    # or a refusal
    options = Options(
        unloading=args.unloading, bottoming=args.bottoming, two_way=args.two_way, stiff_factor=args.stiff_factor,
        stack_stiffness_npm=args.stack_stiffness, sign_velocity_mps=args.sign_velocity, dt_s=dt,
        t_end_s=args.t_end, record_every=args.record_every, step=step,
    )
    dataset = load_dataset(args.dataset)
    design = dataset.design(_mode(dataset, args.mode, args.dataset), gamma=args.gamma, v0_mps=args.v0)
    given = [flag for flag, value in (("--gamma", args.gamma), ("--v0", args.v0)) if value is not None]
    if step == "finest":  # the largest step the laws allow, at most dt, the history as finely sampled
        from lms.model.simulate import resolve_step

        options = resolve_step(design, options)
        automatic = f"dataset {args.dataset}, mode {args.mode}" + "".join(f", {flag}" for flag in given)
    else:  # refused below with the CLI's own message (the option named), before simulate would refuse it
        automatic = None
    _check_step(design, options, automatic, given)  # `given` is read only where the step is automatic
    with np.errstate(all="ignore"), warnings.catch_warnings():  # a diverging run is refused below, in one line
        warnings.simplefilter("ignore", RuntimeWarning)
        result = simulate(design, options)
    summary = result.to_dict()
    jsonout.clean(summary)  # a non-finite number is refused here, before anything is written or printed
    text = jsonout.dumps(summary) if args.json else result.to_text()
    if args.history or args.rerun:
        _finite_history(result.to_pandas())
    if args.history:
        _wrote(write_atomic(Path(args.history), lambda path: result.to_pandas().to_csv(path, index=False)))
    if args.rerun:
        from lms.views import timeline

        _wrote(timeline.save_recording(result, args.rerun))
    print(text)
    return 0


def _search(args):
    from lms.model.dataset import write_dataset
    from lms.studies.search import search_energy_indices, search_step

    _choice(args)
    _numbers(args, SEARCH_NUMBERS)
    _outputs([("--out", args.out, True)])
    if args.out:  # the folder may exist; none of the files to write may be a directory
        _outputs([("--out", os.path.join(args.out, name), False) for name in COLUMNS])
    options = Options(unloading=args.unloading, bottoming=args.bottoming, two_way=args.two_way, t_end_s=args.t_end)
    dataset = load_dataset(args.dataset)
    design = dataset.design(_mode(dataset, args.mode, args.dataset))
    members = _member_list(args.members, "--members", design.member_ids)
    # the run's size at the step the search will take, before its first generation
    strongest, at_step = search_step(design, options, design.member_ids if members is None else members)
    _check_step(strongest, at_step, automatic=f"dataset {args.dataset}, mode {args.mode}, every searched λ at 1",
                history=False)

    def progress(generation, best, evaluations):
        print(f"generation {generation:3d}/{args.maxiter}: best J = {best:.4f} ({evaluations} designs simulated)",
              file=sys.stderr, flush=True)

    found = search_energy_indices(design, options, members=members, ke_end_max=args.ke_end_max,
                                  lambda_sum_tolerance=args.lambda_sum_tolerance,
                                  max_crush_ratio=args.max_crush_ratio, beyond_length_max=args.beyond_length_max,
                                  popsize=args.popsize, maxiter=args.maxiter, seed=args.seed, progress=progress)
    # a goal's value is null where it has none (a body that never stops); any other value must be finite
    goals = [{"kind": r.kind, "quantity": r.quantity, "value": r.value if np.isfinite(r.value) else None,
              "limit": r.limit, "sense": r.sense, "met": bool(r.met)} for r in found.goals.itertuples()]
    summary = {"mode": args.mode, "objective": found.objective, "start_objective": found.start_objective,
               "feasible": found.feasible, "evaluations": found.evaluations, "goals": goals,
               "energy_indices": {m.id: m.energy_index for m in found.design.members},
               "result": found.result.to_dict()}
    text = jsonout.dumps(summary) if args.json else None
    jsonout.clean(summary)  # refuse non-finite numbers before anything is written
    if args.out:
        # the λ as the JSON gives them (12 significant digits), so that the file and the output agree
        indices = {args.mode: {m.id: jsonout.rounded(m.energy_index) for m in found.design.members}}
        folder = write_dataset(args.out, dataset, energy_indices=indices)
        for name in COLUMNS:
            _wrote(Path(folder) / name)
    if args.json:
        print(text)
        return 0
    verdict = "every constraint and goal met" if found.feasible else "NOT every constraint and goal met"
    print(f"searched λ ({args.mode}): J {found.start_objective:.4f} -> {found.objective:.4f} "
          f"after {found.evaluations} designs at dt {found.result.options.dt_s:g} s; {verdict}")
    print(f"  {'kind':<11}{'quantity':<38}{'value':>10}  {'limit':>10}  met")
    for r in found.goals.itertuples():
        print(f"  {r.kind:<11}{r.quantity:<38}{r.value:10.4g}  {r.sense} {r.limit:<8g}  {'yes' if r.met else 'NO'}")
    for member in found.design.members:
        print(f"  λ {member.id:<20} {design.member(member.id).energy_index:7.3f} -> {member.energy_index:7.3f}")
    print(found.result.to_text())
    return 0


def _sweep(args):
    from lms.studies.sweep import SchedulerError, load_space, run_sweep

    _numbers(args, SWEEP_NUMBERS)
    if args.n is None and args.sampler != "factorial":
        raise CliError(f"--n is required with --sampler {args.sampler}: expected the number of designs, an integer "
                       f"from 1 to {MAX_SWEEP_DESIGNS:,} (--sampler factorial alone takes it from the space's levels)")
    _outputs([("--out", args.out, True)])
    if args.scheduler is not None:  # an optional extra: named before anything is read or written
        import importlib.util

        if importlib.util.find_spec("distributed") is None:
            raise CliError(f"--scheduler = {args.scheduler}: expected the 'sweep' extra (Dask) installed: "
                           "python3 -m pip install -e '.[sweep]'")
    space = load_space(args.space)
    try:
        done = run_sweep(space, args.out, args.n, sampler=args.sampler, seed=args.seed, chunk=args.chunk,
                         scheduler=args.scheduler, progress=not args.quiet)
    except SchedulerError as error:  # reached before anything is written: named by its option
        raise CliError(f"--scheduler = {args.scheduler}: expected 'local' or the address of a running Dask scheduler, "
                       f"e.g. tcp://host:8786 ({error.reason})") from None
    m = done.manifest
    print(f"wrote {m['n']} designs in {m['n_chunks']} chunks to {done.path} ({done.chunks_before} chunks were done, "
          f"{done.designs_run} designs run now in {done.elapsed_s:.1f} s, {done.designs_per_s:,.0f} designs/s; "
          f"dt {m['options']['dt_s']:g} s)")
    return 0


def _mode(dataset, mode, folder):
    """`mode` if `dataset` has it, else CliError naming --mode, its value and the dataset's modes."""
    if mode not in dataset.modes:
        raise CliError(f"--mode = {mode}: expected one of {', '.join(dataset.modes)} (the modes of {folder})")
    return mode


def _member_list(text, option, known):
    if text is None:
        return None
    if option == "--lengths" and text.strip() == "none":
        return []
    names = [m.strip() for m in text.split(",") if m.strip()]
    unknown = [m for m in names if m not in known]
    if not names or unknown:
        raise CliError(f"{option} = {text}: expected comma-separated member ids of {', '.join(known)}"
                       + (" (or none)" if option == "--lengths" else ""))
    return names


def _fit(args):
    from lms.crashtests import fit as _fitting
    from lms.crashtests.read import read_nhtsa, read_pulse
    from lms.model.dataset import COLUMNS

    _choice(args)
    _numbers(args, FIT_NUMBERS)
    if args.objective not in ("whole", "pulses"):
        raise CliError(f"--objective = {args.objective}: expected one of whole, pulses")
    # named by their options before any file is read (lms.crashtests.fit would name its own argument, or the path alone)
    if args.topology not in _fitting.TOPOLOGIES and not os.path.isdir(args.topology):
        raise CliError(f"--topology = {args.topology!r}: expected one of {', '.join(_fitting.TOPOLOGIES)} or a dataset "
                       "folder")
    speed_range = _speed_range(args.speed_range)
    if args.bounds not in ("physical", "legacy") and not os.path.isfile(args.bounds):
        raise CliError(f"--bounds = {args.bounds}: expected physical, legacy or a bounds CSV file (no such file)")
    if args.pulse is not None:
        for option, value in (("--mass", args.mass), ("--speed", args.speed)):
            if value is None:
                raise CliError(f"{option}: expected a value with --pulse (the file states no {option[2:]})")
        if args.channel_units not in (None, "g", "m/s2"):
            raise CliError(f"--channel-units = {args.channel_units}: expected g or m/s2")
    else:
        for option, value in (("--mass", args.mass), ("--speed", args.speed), ("--channel-units", args.channel_units)):
            if value is not None:
                raise CliError(f"{option}: expected only with --pulse (an NHTSA test states its own)")
    _outputs([("--out", args.out, True)])
    if args.out:  # the folder may exist; none of the files to write may be a directory
        _outputs([("--out", os.path.join(args.out, name), False) for name in (*COLUMNS, *_fitting.FIT_FILES)])
    options = Options(unloading=args.unloading, bottoming=args.bottoming, two_way=args.two_way, t_end_s=args.t_end)
    if args.pulse is not None:
        test = read_pulse(args.pulse, mass_kg=args.mass, speed_kmh=args.speed, units=args.channel_units)
        channels = {"body": ("BODY X",)}
        _stage(pulse_reading(test.metadata["PULSE"]))
    else:
        test = read_nhtsa(args.test)
        channels = None
    last = float(test.data.index[-1]) if len(test.data) else 0.0
    if args.t_end > last:
        raise CliError(f"--t-end = {args.t_end:g}: expected at most the test's last sample, {last:g} s")
    start = _fitting.car_design(test, _fitting.start_design(args.topology))
    members = _member_list(args.members, "--members", start.member_ids)
    lengths = _member_list(args.lengths, "--lengths", start.member_ids)
    bounds = _fitting.read_fit_bounds(args.bounds, args.topology)
    bounds.resolve(start, getattr(test, "vehicle", None))  # a bad row is refused before the search
    _fitting.measured_pulses(test, channels)  # a test without the channels is refused before the search
    _stage(f"searching: {args.maxiter} generations (the first compiles the batch, or loads it from the cache)")

    def progress(generation, best, evaluations):
        if generation % 10 and generation not in (1, args.maxiter):
            return  # a line every 10 generations
        print(f"generation {generation:3d}/{args.maxiter}: best J = {best:.5f} ({evaluations} designs simulated)",
              file=sys.stderr, flush=True)
        if generation == args.maxiter:
            _stage("the verdict: the best car simulated again, rated (ISO/TS 18571) and measured")

    found = _fitting.fit_test(test, topology=args.topology, bounds=bounds, objective=args.objective,
                              options=options, channels=channels, members=members, lengths=lengths,
                              speed_range_kmh=speed_range, popsize=args.popsize, maxiter=args.maxiter,
                              seed=args.seed, progress=progress)
    summary = found.to_dict()
    text = jsonout.dumps(summary)  # refuses non-finite numbers before anything is written
    if args.out:
        from lms.views import plots

        overlay = plots.fit_overlays(found.comparison, title=f"NHTSA test {found.test_number}: measured and fitted pulses")
        for path in _fitting.write_fit(args.out, found, {"overlay.png": overlay}):
            _wrote(path)
        laws = f"--unloading {options.unloading} --bottoming {options.bottoming} --two-way {options.two_way}"
        _stage(f"run the fitted car: lms run --dataset {args.out} --mode fitted {laws}; at other speeds: "
               f"lms predict --dataset {args.out}")
    _stage(f"done in {found.elapsed_s:.1f} s")
    if args.json:
        print(text)
        return 0
    print(fit_table(found))
    return 0


def _stage(text):
    print(f"lms: {text}", file=sys.stderr, flush=True)


def _speed_range(text):
    """--speed-range: 'low:high' [km/h] or 'none'; CliError naming the option."""
    if text.strip().lower() == "none":
        return None
    try:
        low, high = (float(v) for v in text.split(":"))
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high <= 300):
            raise ValueError
    except ValueError:
        raise CliError(f"--speed-range = {text}: expected low:high with 0 < low < high <= 300 [km/h], or none") from None
    return (low, high)


def _speeds(text):
    """--speeds: 'low:high:step' or a comma-separated list [km/h]; CliError naming the option."""
    expected = "low:high:step or a comma-separated list of speeds > 0 [km/h], at most 1000 of them"
    try:
        if ":" in text:
            low, high, step = (float(v) for v in text.split(":"))
            if not (0 < low <= high and step > 0 and (high - low) / step < MAX_PREDICT_SPEEDS):
                raise ValueError
            count = int(math.floor((high - low) / step + 1e-9)) + 1
            speeds = [round(low + k * step, 9) for k in range(count)]
        else:
            speeds = [float(v) for v in text.split(",")]
    except ValueError:
        raise CliError(f"--speeds = {text}: expected {expected}") from None
    if not speeds or len(speeds) > MAX_PREDICT_SPEEDS or not all(math.isfinite(v) and 0 < v <= 300 for v in speeds):
        raise CliError(f"--speeds = {text}: expected {expected} (each at most 300 km/h)")
    return speeds


def _predict(args):
    import json

    from lms.crashtests import fit as _fitting
    from lms.crashtests import predict as _predicting
    from lms.views import plots
    from lms.crashtests.read import KMH_PER_MPS
    from lms.model.simulate import resolve_step

    _numbers(args, PREDICT_NUMBERS)
    # every option is checked before the dataset is read and before any warning about it
    if args.bottoming is not None and args.bottoming not in BOTTOMING:
        raise CliError(f"--bottoming = {args.bottoming}: expected one of {', '.join(BOTTOMING)}")
    speeds = _speeds(args.speeds)
    _outputs([("--out", args.out, False), ("--figure", args.figure, False)])
    dataset = load_dataset(args.dataset)
    mode = _mode(dataset, args.mode or ("fitted" if "fitted" in dataset.modes else dataset.modes[0]), args.dataset)
    design = dataset.design(mode)
    options = _fitting.FIT_OPTIONS
    record = os.path.join(args.dataset, "fit.json")
    if os.path.isfile(record):  # the fit's own laws, so that the prediction runs the car it fitted
        try:
            with open(record, encoding="utf-8") as handle:
                stated = json.load(handle)["options"]
            options = Options(**{k: stated[k] for k in ("unloading", "bottoming", "two_way", "stiff_factor",
                                                         "stack_stiffness_npm", "sign_velocity_mps", "t_end_s")})
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise CliError(f"{record}: expected the fit.json lms fit wrote, with its options ({error})") from None
    if args.t_end is not None:
        if args.t_end < options.dt_s:  # Options would name its own field, not the option
            raise CliError(f"--t-end = {args.t_end:g}: expected at least one step of {options.dt_s:g} s")
        options = dataclasses.replace(options, t_end_s=args.t_end)
    if args.bottoming is not None:
        options = dataclasses.replace(options, bottoming=args.bottoming)
    # each speed runs at its own largest stable step: the finest of them sizes the prediction, before any run
    finest, speed = min((resolve_step(_predicting.at_speed(design, v / KMH_PER_MPS), options).dt_s, v) for v in speeds)
    too_long = steps_problem(dataclasses.replace(options, dt_s=finest))
    if too_long:
        given = f"--t-end = {options.t_end_s:g}" if args.t_end is not None else f"t_end_s = {options.t_end_s:g} of {record}"
        raise CliError(f"{given}: expected {too_long} (at {speed:g} km/h, the speed that needs the finest step)")
    if not os.path.isfile(record):  # said once every option is known to be good
        _stage(f"{args.dataset} has no fit.json: the fit's laws are assumed ({options.unloading} unloading, "
               f"{options.bottoming} bottoming, {options.two_way} mounts)")
    _stage(f"predicting {len(speeds)} speeds, {speeds[0]:g}-{speeds[-1]:g} km/h, of {args.dataset} ({mode})")
    table = _predicting.predict(design, speeds, options)
    steps = _predicting.prediction_steps(table)
    if args.out:
        _wrote(write_atomic(args.out, lambda tmp: table.to_csv(tmp, index=False)))
    if args.figure:
        figure = plots.predictions_plot(table, title=f"{args.dataset} ({mode}): predictions")
        _wrote(write_atomic(args.figure, lambda tmp: figure.savefig(tmp, format="png", dpi=120)))
    if args.json:
        print(jsonout.dumps({"dataset": args.dataset, "mode": mode, "options": options.to_dict(),
                             "predictions": _predicting.records(table), "steps": steps}))
        return 0
    columns = ["speed_kmh", "peak_g", "peak_time_ms", "delta_v_mps", "dynamic_crush_m", "rebound_mps", "car_rebound_mps",
               "restitution", "separation_crush_m", "max_crush_ratio", "most_crushed"]
    print(table[columns].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print("largest step between adjacent speeds: " + ", ".join(f"{k} {v:.3g}" for k, v in steps.items()
                                                              if k != "smooth")
          + ("; smooth" if steps["smooth"] else "; NOT smooth (criterion: peak and crush 10 %, restitution 0.05 "
                                               "a step and no rise over 0.02)")
          + " (restitution: the car's centre of mass; the body's own is reported as body_restitution)")
    return 0


def pulse_reading(pulse):
    """One line on how a pulse file was read: its samples, its units (and whether inferred), its sign."""
    from lms.crashtests.read import KMH_PER_MPS

    units, dv = pulse["units"], pulse["delta_v_mps"]
    how = (f"inferred from its velocity change ({dv[units]:.3g} m/s for an impact speed of "
           f"{pulse['speed_kmh'] / KMH_PER_MPS:.3g} m/s; read as {'m/s2' if units == 'g' else 'g'} it would be "
           f"{dv['m/s2' if units == 'g' else 'g']:.3g} m/s): --channel-units sets them"
           if pulse["units_inferred"] else "as given")
    return (f"read {pulse['file']}: {pulse['n_samples']} samples every {pulse['time_step_s'] * 1e3:.4g} ms; "
            f"units {units}, {how}; {pulse['sign']}")


def fit_table(found):
    """The text summary of `lms fit`: vehicle, parameters, bounds, ratings, terms, targets, metrics, constraints."""
    c = found.comparison
    lines = [f"lms fit: test {found.test_number} ({found.source}); topology {found.settings['topology']}, objective "
             f"{found.settings['objective']}; J {found.start.objective:.4f} (start) -> {c.objective:.4f} after "
             f"{found.evaluations} designs ({found.not_run} not run) in {found.elapsed_s:.0f} s; window "
             f"{c.window_s[0] * 1000:g}-{c.window_s[1] * 1000:g} ms"]
    vehicle = found.test_info.get("vehicle")
    if vehicle:
        def mm(v):
            return "–" if v is None else f"{1000 * v:.0f} mm"

        def kg(v):  # a pulse file gives the test mass alone
            return "–" if v is None else f"{v:.1f} kg"
        lines.append(f"  vehicle: test mass {kg(vehicle['test_mass_kg'])}, curb {kg(vehicle['curb_mass_kg'])}, wheelbase "
                     f"{mm(vehicle['wheelbase_m'])}, length {mm(vehicle['length_m'])}; front to engine "
                     f"{mm(vehicle['front_to_engine_m'])}, to firewall {mm(vehicle['front_to_firewall_m'])}; residual "
                     f"crush {', '.join(f'{1000 * v:.0f}' for v in vehicle['residual_crush_m']) or '–'} mm (average "
                     f"{mm(vehicle['residual_crush_average_m'])}, max {mm(vehicle['residual_crush_max_m'])})")
    if found.test_info.get("pulse"):
        lines.append(f"  pulse: {pulse_reading(found.test_info['pulse'])}")
    lines += [f"  masses [kg]: " + ", ".join(f"{m.id} {m.mass_kg:.1f}" for m in found.design.masses)
              + f"; V0 {found.design.v0_mps:.3f} m/s; gamma {found.design.gamma:.4f}",
              f"  {'member':<20}{'lambda':>8}{'L [m]':>8}{'p':>7}{'F_s [kN]':>10}{'|d|max/L':>10}{'absorbed':>10}"
              f"{'returned':>10}"]
    tuning = found.result.tuning
    from lms.crashtests.fit import energy_returned

    returned = energy_returned(found.result)
    absorbed = found.result.members["energy_fraction"]
    for j, m in enumerate(found.design.members):
        lines.append(f"  {m.id:<20}{m.energy_index:8.4f}{m.crush_length_m:8.3f}{m.p:7.3f}"
                     f"{tuning.steady_force_n[j] / 1000:10.1f}{found.result.max_crush_ratios[j]:10.3f}"
                     f"{100 * absorbed[m.id]:9.1f}%{100 * returned[m.id]:9.1f}%")
    lines.append(f"  beyond the crush lengths: {100 * found.result.beyond_length_energy_fraction:.2f} % of E0; "
                 + ("every member inside itself" if c.feasible else "A MEMBER BREAKS ITS LIMITS"))
    if c.bounds is not None:
        lines.append(f"  bounds ({found.settings['bounds']}):")
        for b in c.bounds.itertuples():
            low = "" if b.low != b.low or b.low is None else f"{b.low:g}"
            lines.append(f"    {b.parameter:<15}{b.applies_to:<45}{low:>6}–{b.high:<7g} value {b.value:8.4g}"
                         f"{'  ACTIVE' if b.active else ''}  ({b.source})")
    lines.append("  ISO 18571 (measured = reference): " + "; ".join(
        f"{mass} {r.overall:.3f} {r.grade} (corridor {r.corridor:.3f}, phase {r.phase:.3f}, magnitude "
        f"{r.magnitude:.3f}, slope {r.slope:.3f})" for mass, r in c.ratings.items()))
    if c.terms is not None:
        lines.append(f"  {'term of J':<18}{'measured':>10}{'simulated':>11}{'error':>9}{'weight':>8}")
        for term, row in c.terms.iterrows():
            cells = ["" if v is None or v != v else f"{v:.3f}" for v in (row["measured"], row["simulated"])]
            lines.append(f"    {term:<16}{cells[0]:>10}{cells[1]:>11}{row['error']:9.4f}{row['weight']:8.2f}")
    for target in c.targets():
        lines.append(f"  target {target['target']}: {'met' if target['met'] else 'MISSED'}")
    if c.springback is not None:  # where the test's pulse separates, against its residual crush
        sb, model = c.springback, c.metrics["body"]["simulated"]
        lines.append(f"  the test's body separates at {sb.separation_crush_m:.3f} m of crush (simulated "
                     f"{model.separation_crush_m:.3f} m), {100 * (sb.separation_over_residual - 1):.0f} % above its "
                     f"residual crush: {sb.after_separation_m:.3f} m of springback came after, unseen by the pulse")
    for mass in c.metrics:
        table = c.metric_table(mass)
        lines.append(f"  {mass} pulse (CFC 60)       measured  simulated")
        for key, label, scale in (("peak_g", "peak [g]", 1.0), ("peak_time_s", "peak time [ms]", 1000.0),
                                  ("time_to_zero_velocity_s", "zero velocity [ms]", 1000.0),
                                  ("delta_v_mps", "delta-V [m/s]", 1.0),
                                  ("dynamic_crush_m", "dynamic crush [m]", 1.0),
                                  ("separation_crush_m", "separation crush [m]", 1.0),
                                  ("rebound_mps", "rebound [m/s]", 1.0), ("olc_g", "OLC [g]", 1.0)):
            values = [table.loc[key, k] for k in ("measured", "simulated")]
            cells = [f"{'–':>10}" if v is None or v != v else f"{v * scale:10.3f}" for v in values]
            lines.append(f"    {label:<22}{cells[0]} {cells[1]}")
    for warning in found.result.warnings:
        lines.append(f"  WARNING: {warning}")
    return "\n".join(lines)


def _view(args):
    from lms.views import timeline

    return timeline.view(args.recording, web=args.web, bind=args.bind, port=args.port, web_port=args.web_port)


if __name__ == "__main__":
    sys.exit(main())
