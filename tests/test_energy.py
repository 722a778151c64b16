"""Energy ledger, passivity and step convergence in both modes and every option."""
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lms

COMBOS = list(itertools.product(lms.UNLOADING, lms.BOTTOMING))
# The kernel books each step's work exactly on linear branches (see
# kernel.step_work), so a member's work can only dip below zero by rounding:
# allow -1e-12 E0 (0.1 microjoule for the paper's car).
PASSIVE_TOL = 1e-12


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming", COMBOS)
def test_closure_and_passivity(dataset, mode, unloading, bottoming):
    options = lms.Options(unloading=unloading, bottoming=bottoming, record_every=1)
    result = lms.simulate(dataset.design(mode), options)
    h = result.history
    e0 = result.e0_j
    # E0 = kinetic + work of every member + contact loss, at every recorded instant
    work = h[[f"work_{m}_J" for m in result.design.member_ids]].sum(axis=1)
    error = np.abs(e0 - h["kinetic_energy_J"] - work - h["contact_loss_J"]) / e0
    assert error.max() < 1e-4
    assert result.energy_closure_error == pytest.approx(error.max(), rel=1e-6, abs=1e-12)
    for member in result.design.member_ids:
        assert h[f"work_{member}_J"].min() >= -PASSIVE_TOL * e0, member


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming", COMBOS)
def test_halving_the_step_changes_the_peak_by_less_than_0p1_percent(dataset, mode, unloading, bottoming):
    design = dataset.design(mode)
    base = lms.Options(unloading=unloading, bottoming=bottoming)
    coarse = lms.simulate(design, base).peak_body_decel_g
    fine = lms.simulate(design, lms.Options(unloading=unloading, bottoming=bottoming, dt_s=base.dt_s / 2)).peak_body_decel_g
    assert abs(coarse - fine) / fine < 1e-3


@st.composite
def random_designs(draw):
    dataset = lms.load_dataset()
    design = dataset.design(draw(st.sampled_from(["normal", "reversed"])))
    for member in design.member_ids:
        design = design.with_member(member, energy_index=draw(st.floats(0.0, 0.6)))
    for mass in ("body", "engine", "suspension"):
        scale = draw(st.floats(0.5, 2.0))
        design = design.with_mass(mass, mass_kg=design.mass(mass).mass_kg * scale)
    design = design.with_member("radiator", clearance_m=draw(st.floats(0.0, 0.1)))
    from dataclasses import replace
    design = replace(design, v0_mps=draw(st.floats(5.0, 25.0)), gamma=draw(st.floats(0.5, 1.5)))
    unloading, bottoming = draw(st.sampled_from(COMBOS))
    return design, lms.Options(unloading=unloading, bottoming=bottoming, t_end_s=0.1, stiff_factor=draw(st.floats(1.0, 20.0)))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_designs())
def test_closure_on_random_designs(case):
    design, options = case
    try:
        result = lms.simulate(design, options)
    except ValueError as error:  # dt too coarse for paper-sign on this design: refused, not computed
        assert "too coarse" in str(error)
        return
    assert result.energy_closure_error < 1e-4
    assert result.members["min_work_J"].min() >= -PASSIVE_TOL * result.e0_j


def test_batch_equals_single_runs(dataset):
    designs = [dataset.design("normal").with_member("front_frame", energy_index=lam) for lam in (0.3, 0.45, 0.6)]
    designs.append(dataset.design("reversed"))
    options = lms.Options(t_end_s=0.1)
    batch = lms.simulate_batch(designs, options)
    for i, design in enumerate(designs):
        single = lms.simulate(design, options)
        row = batch.iloc[i]
        assert row["peak_body_decel_g"] == single.peak_body_decel_g
        assert row["front_share"] == pytest.approx(single.front_share, rel=1e-12)
        for member in design.member_ids:
            assert row[f"energy_fraction_{member}"] == single.members.loc[member, "energy_fraction"]
            assert row[f"max_deformation_{member}_m"] == single.members.loc[member, "max_deformation_m"]


def test_summary_agrees_with_history(dataset):
    result = lms.simulate(dataset.design("normal"), lms.Options(record_every=1))
    h = result.history
    decel = -h["a_body_mps2"] / 9.80665
    assert result.peak_body_decel_g == decel.max()
    assert result.peak_time_s == h.loc[decel.idxmax(), "t_s"]
    for member in result.design.member_ids:
        d = h[f"deformation_{member}_m"]
        assert result.members.loc[member, "max_deformation_m"] == d.max()
        assert result.members.loc[member, "energy_fraction"] == h[f"work_{member}_J"].iloc[-1] / result.e0_j
        reach = d.abs() if result.design.member(member).two_way else d
        reached = h.loc[reach >= result.design.member(member).crush_length_m, "t_s"]
        consumed = result.members.loc[member, "consumed_ms"]
        if reached.empty:
            assert np.isnan(consumed)
        else:
            assert consumed == pytest.approx(reached.iloc[0] * 1000.0)
    v = h["v_body_mps"].to_numpy()
    k = int(np.argmax(v <= 0))
    assert h["t_s"].iloc[k - 1] < result.body_stop_s <= h["t_s"].iloc[k]
    assert result.kinetic_energy_fraction_end == h["kinetic_energy_J"].iloc[-1] / result.e0_j


def test_batch_rejects_mixed_topologies(dataset):
    design = dataset.design("normal")
    other = lms.Design(masses=design.masses, members=design.members[:-1], v0_mps=14.0)
    with pytest.raises(ValueError, match="another topology"):
        lms.simulate_batch([design, other])
