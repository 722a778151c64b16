"""The compiled kernel against integrations written apart from it (tests/oracle.py).

The fixed-step RK4 integration handles every option, rigid unloading's jumps and the solid stack
included, so the default reading is cross-checked in both modes, and so is every other combination;
nothing is skipped. The adaptive solve_ivp path cross-checks the options whose forces are continuous.
The oracle tunes the members itself, from the energy indices: its tuning agrees with `lms.tune`, and
a wrong reading of eq. 21 planted in `lms.model.tuning` fails the cross-check.
"""
import dataclasses
import importlib
import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lms
from lms.model.options import TWO_WAY
from lms.model.simulate import largest_step
from oracle import simulate_fixed_step, simulate_reference, tuning

MODES = ("normal", "reversed")
COMBOS = list(itertools.product(lms.UNLOADING, lms.BOTTOMING, TWO_WAY))
# RK4 steps: 4 us resolves every law but the stack, whose ringing asks for 2 us (its late energies
# still move by ~0.005 E0 at 0.5 us: the agreement asked below is of two integrations at comparable
# resolution, not of either with the converged answer).
REFERENCE_DT = {"stack": 2e-6}
REFERENCE_DT_DEFAULT = 4e-6
# Agreement asked of the kernel, at its own step (the default, or the finer one a stack needs)
PEAK_REL = 5e-3  # peak body deceleration
ENERGY_ABS = 5e-3  # each member's energy (and beyond-length energy) as a share of E0
STOP_MS = 0.5  # body stop time [ms]


@pytest.fixture(scope="module")
def references(dataset):
    """{(mode, unloading, bottoming, two_way): fixed-step result}, each step size in one batched run."""
    out = {}
    by_dt = {}
    for mode, (unloading, bottoming, two_way) in itertools.product(MODES, COMBOS):
        dt = REFERENCE_DT.get(bottoming, REFERENCE_DT_DEFAULT)
        by_dt.setdefault(dt, []).append((mode, unloading, bottoming, two_way))
    for dt, keys in by_dt.items():
        runs = [(dataset.design(m), lms.Options(unloading=u, bottoming=b, two_way=t)) for m, u, b, t in keys]
        for key, result in zip(keys, simulate_fixed_step(runs, dt_s=dt)):
            out[key] = result
    return out


def kernel_options(design, **laws):
    options = lms.Options(**laws)
    dt = largest_step(design, options)
    return dataclasses.replace(options, dt_s=dt, record_every=max(1, int(round(1e-4 / dt))))


@pytest.mark.slow  # the fixed-step reference integrations take minutes
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("unloading,bottoming,two_way", COMBOS)
def test_kernel_matches_the_fixed_step_integration(dataset, references, mode, unloading, bottoming, two_way):
    design = dataset.design(mode)
    ref = references[(mode, unloading, bottoming, two_way)]
    kern = lms.simulate(design, kernel_options(design, unloading=unloading, bottoming=bottoming, two_way=two_way))
    assert kern.peak_body_decel_g == pytest.approx(ref["peak_body_decel_g"], rel=PEAK_REL)
    for member in design.member_ids:
        row = kern.members.loc[member]
        assert abs(row["energy_fraction"] - ref["energy_fraction"][member]) < ENERGY_ABS, member
        assert abs(row["beyond_length_energy_fraction"] - ref["beyond_length_energy_fraction"][member]) < ENERGY_ABS
        assert row["max_crush_ratio"] == pytest.approx(ref["max_crush_ratio"][member], rel=5e-3, abs=1e-3), member
    if ref["body_stop_ms"] is None:
        assert kern.body_stop_s is None
    else:
        assert abs(kern.body_stop_s * 1000.0 - ref["body_stop_ms"]) < STOP_MS
    assert kern.kinetic_energy_fraction_end == pytest.approx(ref["kinetic_energy_fraction_end"], abs=ENERGY_ABS)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("unloading,bottoming,two_way", [("elastic", "elastic", "prandtl"),
                                                         ("paper-sign", "stiff", "prandtl"),
                                                         ("elastic", "hold", "clipped")])
def test_kernel_matches_solve_ivp(dataset, mode, unloading, bottoming, two_way):
    # RK45 adapts its step to the kinks of continuous laws; rigid unloading's jumps make it chatter
    # (millions of evaluations), which is what the fixed-step path above is for.
    design = dataset.design(mode)
    options = lms.Options(unloading=unloading, bottoming=bottoming, two_way=two_way)
    assert_kernel_matches_solve_ivp(design, options)


def assert_kernel_matches_solve_ivp(design, options):
    ref = simulate_reference(design, options)
    kern = lms.simulate(design, options).to_pandas()  # sampled every 10 steps, like ref
    assert np.allclose(kern["t_s"], ref["t_s"], atol=1e-12)
    for mass in ("body", "engine", "suspension"):
        assert np.abs(kern[f"x_{mass}_m"] - ref[f"x_{mass}_m"]).max() < 1e-3  # [m]
        assert np.abs(kern[f"v_{mass}_mps"] - ref[f"v_{mass}_mps"]).max() < 0.05  # [m/s]
    e0 = design.initial_energy_j
    for member in design.member_ids:
        assert np.abs(kern[f"work_{member}_J"] - ref[f"work_{member}_J"]).max() < 1e-3 * e0
    peak_kernel = (-kern["a_body_mps2"] / 9.80665).max()
    peak_ref = (-ref["a_body_mps2"] / 9.80665).max()
    assert peak_kernel == pytest.approx(peak_ref, rel=2e-3)


def test_the_oracle_imports_nothing_of_lms():
    # it reads a design and options as containers; its tuning, incidence and laws are its own code
    code = "import sys, oracle; print(sorted(m for m in sys.modules if m == 'lms' or m.startswith('lms.')))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=Path(__file__).resolve().parent)
    assert done.stdout.strip() == "[]", done.stdout


@pytest.mark.parametrize("mode", MODES)
def test_the_oracle_tunes_the_members_as_lms_does(dataset, mode):
    # two readings of eqs. 18-22 written apart: lms.model.tuning's closed form of F_s (eq. 21), the
    # oracle's area under the envelope (eq. 19)
    assert_oracle_tunes_as_lms(dataset.design(mode))


def assert_oracle_tunes_as_lms(design):
    mine, theirs = tuning(design), lms.tune(design)
    for key in ("steady_force_n", "peak_force_n", "stiffness_npm", "capacity_j"):
        np.testing.assert_allclose(mine[key], getattr(theirs, key), rtol=1e-12, atol=0, err_msg=key)


# Plausible wrong readings of eq. 21, F_s = gamma lambda m V0^2 / (L [q (s - 1) - p + 2]), each in
# the signature of lms.model.tuning.steady_force
MISREADINGS = {
    # the bracket's -p read as +p
    "bracket_plus_p": lambda lam, length, p, q, s, m, v0, gamma=1.0: gamma * lam * m * v0**2 / (
        length * (q * (s - 1.0) + p + 2.0)),
    # the 1/2 of E = 1/2 gamma m V0^2 taken twice
    "half_taken_twice": lambda lam, length, p, q, s, m, v0, gamma=1.0: 0.5 * gamma * lam * m * v0**2 / (
        length * (q * (s - 1.0) - p + 2.0)),
}


@pytest.mark.parametrize("misreading", sorted(MISREADINGS))
def test_a_wrong_reading_of_the_tuning_fails_the_cross_check(dataset, monkeypatch, misreading):
    # planted in lms.model.tuning, the wrong reading reaches the kernel; the oracle, which tunes the
    # members itself, does not read it, so the kernel no longer matches the oracle
    design = dataset.design("normal")
    options = lms.Options(unloading="elastic", bottoming="elastic", two_way="prandtl")
    monkeypatch.setattr(importlib.import_module("lms.model.tuning"), "steady_force", MISREADINGS[misreading])
    with pytest.raises(AssertionError, match="steady_force_n"):
        assert_oracle_tunes_as_lms(design)
    with pytest.raises(AssertionError):
        assert_kernel_matches_solve_ivp(design, options)
