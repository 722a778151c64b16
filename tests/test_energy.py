"""The energy ledger, passivity and step convergence in both modes and every option.

The ledger E0 = kinetic + sum of member work + contact loss is bookkeeping: with the work booked by
the trapezoid on the forces the steps use, velocity Verlet satisfies it exactly up to its shadow
term dt^2/8 sum(m a^2), whatever the force law is (tests/test_mutations.py shows a 1.3x force bug
passing it). It catches integration and booking slips, not wrong laws; tests/test_laws.py and
tests/test_reference.py prove the laws.
"""
import dataclasses
import itertools

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lms
from lms.model.options import TWO_WAY
from lms.model.simulate import largest_step

COMBOS = list(itertools.product(lms.UNLOADING, lms.BOTTOMING, TWO_WAY))
# The kernel books each step's work exactly on linear branches (see
# kernel.one_way_work and the two-way steps), so a member's work can only dip below zero by rounding:
# allow -1e-12 E0 (0.1 microjoule for the paper's car). Where a law jumps (rigid unloading dropping
# off the envelope, idle bottoming at L) the step applies half of each side's force, and the ledger
# books what the step applied, so a member can also be short of its exact work by half the jump
# times the step's travel (`jumps`).
PASSIVE_TOL = 1e-12
# Where the kernel books an exact piece instead of the trapezoid (engaging, letting go, crossing a
# kink of a law), the ledger moves off the Verlet identity by at most s dd^2 / 2 in that step, s the
# slope of the piece (`kinks`); what is left is rounding and a Prandtl member's yields away from
# zone boundaries (its work is its stored energy's change plus f dz): 1e-7 E0 bounds it for every
# reading of the paper's car (5e-9 to 7e-9 measured). One exact piece sits on a jump of the law: a
# solid stack crossing L under rigid unloading (F_B + K_B (d - L) beyond, 0 inside once yielded); the
# kernel books the stack's energy exactly there while the step applied half of each side's force, so
# the ledger moves off the identity by up to half the jump times the travel too (`stack_jumps`).
BOOKING_TOL = 1e-7


def options_for(design, record_every=None, **laws):
    """Options with the laws given, at the default step or the finer one an explicit law needs."""
    options = lms.Options(**laws)
    dt = largest_step(design, options)
    every = max(1, int(round(options.record_every * options.dt_s / dt))) if record_every is None else record_every
    return dataclasses.replace(options, dt_s=dt, record_every=every)


def shadow(result):
    """Velocity Verlet's shadow term dt^2/8 sum(m a^2) at every recorded instant, over E0."""
    h = result.to_pandas()
    dt = result.options.dt_s
    total = sum(m.mass_kg * h[f"a_{m.id}_mps2"] ** 2 for m in result.design.masses if not m.at_barrier)
    return dt**2 / 8 * total / result.e0_j


def member_kinks(result, j):
    """Running sum [J] over one member's steps that switch branch of s dd^2 / 2 (see `kinks`)."""
    from lms.model import kernel
    from lms.model.tables import member_table

    h = result.to_pandas()
    P = member_table(result.design, result.options)
    member = result.design.members[j]
    d = h[f"deformation_{member.id}_m"].to_numpy()
    f = h[f"force_{member.id}_N"].to_numpy()
    z = h[f"zone_{member.id}"].to_numpy()
    switch = ((f[1:] == 0) != (f[:-1] == 0)) | (z[1:] != z[:-1])
    stack = P[j, kernel.STACK] > 0.0
    inside = max(P[j, kernel.K], P[j, kernel.KUB]) if stack else max(P[j, kernel.K], P[j, kernel.KB], P[j, kernel.KUB])
    crossing = (np.minimum(z[1:], z[:-1]) < 4) & (np.maximum(z[1:], z[:-1]) == 4)
    slope = np.where(stack & crossing, max(P[j, kernel.KB], inside), inside)
    return np.concatenate([[0.0], np.cumsum(np.where(switch, 0.5 * slope * np.diff(d) ** 2, 0.0))])


def kinks(result):
    """Running sum over the steps in which a member switches branch of s dd^2 / 2, over E0.

    A branch switch is a force going to or from zero or a change of load zone, charged at the
    member's steepest slope inside L (k and the unloading slope; the bottoming slope too, but on a
    solid stack); a stack's crossing of L is charged at the steeper of the stack's stiffness and
    those. There the kernel books an exact piece, or the trapezoid misses the kink, by at most that
    much (a jump of the law at the crossing aside: `stack_jumps`).
    """
    return sum(member_kinks(result, j) for j in range(len(result.design.members))) / result.e0_j


def stack_jumps(result):
    """Running sum over E0 of |jump| |dd| / 2 on the steps a solid stack crosses L (see BOOKING_TOL).

    The jump is the law's own at L on that step: the stack's force just beyond L, F_B, against the
    member's force just inside it with the largest deformation and rate of the step (0 under rigid
    unloading once yielded; F_S = F_B, no jump, under elastic unloading).
    """
    from lms.model import kernel, laws
    from lms.model.layout import UNLOADING_CODES
    from lms.model.tables import member_table

    h = result.to_pandas()
    P = member_table(result.design, result.options)
    code = UNLOADING_CODES[result.options.unloading]
    inv_vs = 1.0 / result.options.sign_velocity_mps
    total = np.zeros(len(h))
    for j, member in enumerate(result.design.members):
        if not P[j, kernel.STACK] > 0.0:
            continue
        p = kernel.params(P, j)
        z = h[f"zone_{member.id}"].to_numpy()
        d = h[f"deformation_{member.id}_m"].to_numpy()
        dmax = np.maximum.accumulate(d)  # the largest deformation up to each step (d starts at -clearance)
        jump = np.zeros(len(d) - 1)
        for i in np.nonzero((np.minimum(z[1:], z[:-1]) < 4) & (np.maximum(z[1:], z[:-1]) == 4))[0]:
            rate = (d[i + 1] - d[i]) / result.options.dt_s
            inner = laws.one_way_force(p[kernel.L] * (1.0 - 1e-12), rate, p, dmax[i], code, inv_vs)
            outer = laws.one_way_force(p[kernel.L] * (1.0 + 1e-12), rate, p, dmax[i], code, inv_vs)
            jump[i] = 0.5 * abs(outer - inner) * abs(d[i + 1] - d[i])
        total += np.concatenate([[0.0], np.cumsum(jump)])
    return total / result.e0_j


def jumps(result, member_id):
    """Cumulative sum of |jump| |dd| / 2 over the steps of one member [J], at every recorded step.

    The jump of a step is the part of its force change that the member's steepest slope cannot
    explain: max(0, |df| - s |dd|).
    """
    from lms.model import kernel
    from lms.model.tables import member_table

    h = result.to_pandas()
    j = result.design.member_ids.index(member_id)
    P = member_table(result.design, result.options)
    slope = max(P[j, kernel.K], P[j, kernel.KB], P[j, kernel.KUB])
    dd = np.abs(np.diff(h[f"deformation_{member_id}_m"].to_numpy()))
    df = np.abs(np.diff(h[f"force_{member_id}_N"].to_numpy()))
    return np.concatenate([[0.0], np.cumsum(0.5 * np.maximum(0.0, df - slope * dd) * dd)])


def assert_passive(result):
    """No member's work below zero beyond rounding, the half-steps of its law's jumps and its kinks."""
    h = result.to_pandas()
    for j, member_id in enumerate(result.design.member_ids):
        slack = PASSIVE_TOL * result.e0_j + jumps(result, member_id) + member_kinks(result, j)
        assert np.all(h[f"work_{member_id}_J"].to_numpy() >= -slack), member_id


def assert_ledger(result):
    """Velocity Verlet's energy identity, E0 - kinetic - work - contact loss = -dt^2/8 sum(m a^2), at every step.

    Signed: what is left is the exact pieces the kernel books where a member switches branch
    (`kinks`), and rounding.
    """
    assert result.options.record_every == 1
    h = result.to_pandas()
    e0 = result.e0_j
    work = h[[f"work_{m}_J" for m in result.design.member_ids]].sum(axis=1)
    signed = (e0 - h["kinetic_energy_J"] - work - h["contact_loss_J"]) / e0
    assert np.all(np.abs(signed + shadow(result)) <= BOOKING_TOL + kinks(result) + stack_jumps(result))
    assert result.energy_closure_error == pytest.approx(signed.abs().max(), rel=1e-6, abs=1e-12)
    assert_passive(result)


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming,two_way", COMBOS)
def test_closure_and_passivity(dataset, mode, unloading, bottoming, two_way):
    design = dataset.design(mode)
    options = options_for(design, record_every=1, unloading=unloading, bottoming=bottoming, two_way=two_way)
    result = lms.simulate(design, options)
    assert_ledger(result)
    h = result.to_pandas()
    e0 = result.e0_j
    for member in result.design.member_ids:
        if jumps(result, member)[-1] == 0.0:  # a law without jumps: no slack beyond rounding
            assert h[f"work_{member}_J"].min() >= -PASSIVE_TOL * e0, member
        # the beyond-length work is a part of the member's work, booked only while |d| > L
        beyond = h[f"work_beyond_length_{member}_J"].to_numpy()
        reach = h[f"deformation_{member}_m"].abs() if design.member(member).two_way else h[f"deformation_{member}_m"]
        inside = (reach <= design.member(member).crush_length_m).to_numpy()
        steady = inside[1:] & inside[:-1]
        assert np.all(np.diff(beyond)[steady] == 0.0), member


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming,two_way", COMBOS)
def test_halving_the_step_changes_the_peak_by_less_than_0p1_percent(dataset, mode, unloading, bottoming, two_way):
    design = dataset.design(mode)
    base = options_for(design, unloading=unloading, bottoming=bottoming, two_way=two_way)
    coarse = lms.simulate(design, base).peak_body_decel_g
    fine = lms.simulate(design, dataclasses.replace(base, dt_s=base.dt_s / 2, record_every=2 * base.record_every))
    assert abs(coarse - fine.peak_body_decel_g) / fine.peak_body_decel_g < 1e-3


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
    design = dataclasses.replace(design, v0_mps=draw(st.floats(5.0, 25.0)), gamma=draw(st.floats(0.5, 1.5)))
    unloading, bottoming, two_way = draw(st.sampled_from(COMBOS))
    options = lms.Options(unloading=unloading, bottoming=bottoming, two_way=two_way, t_end_s=0.1,
                          stiff_factor=draw(st.floats(1.0, 20.0)), stack_stiffness_npm=draw(st.floats(1e7, 1e9)))
    return design, dataclasses.replace(options, dt_s=largest_step(design, options), record_every=1)


def test_closure_across_a_stack_released_into_rigid_unloading(dataset):
    # hypothesis found it: the torque box comes back inside L off its solid stack, where rigid
    # unloading holds no force; the step applies half of 92.8 kN over 97 um, the stack returns its
    # 6.65 J exactly: 2.15 J (1.9e-5 E0) off the Verlet identity, more than kinks alone allow
    design = dataset.design("normal")
    for member in design.member_ids:
        design = design.with_member(member, energy_index=0.0)
    design = design.with_member("torque_box", energy_index=0.25).with_member("front_frame", energy_index=0.5)
    design = design.with_mass("body", mass_kg=1500.0).with_mass("engine", mass_kg=255.0)
    design = dataclasses.replace(design.with_member("radiator", clearance_m=0.0), v0_mps=11.0, gamma=1.0)
    options = lms.Options(unloading="rigid", bottoming="stack", two_way="prandtl", stack_stiffness_npm=1e7, t_end_s=0.1,
                          dt_s=1e-5, record_every=1)
    result = lms.simulate(design, options)
    h = result.to_pandas()
    work = h[[f"work_{m}_J" for m in design.member_ids]].sum(axis=1)
    off = np.abs((result.e0_j - h["kinetic_energy_J"] - work - h["contact_loss_J"]) / result.e0_j + shadow(result))
    assert (off - BOOKING_TOL - kinks(result)).max() > 5e-6  # kinks alone do not cover the jump: fails by 6e-6 E0
    assert_ledger(result)  # and within half the jump times the travel
    # the step that comes back inside L: the ledger moves by exactly the trapezoid the step applied
    # less the stack energy booked
    d, f = h["deformation_torque_box_m"].to_numpy(), h["force_torque_box_N"].to_numpy()
    w = h["work_torque_box_J"].to_numpy()
    i = int(np.nonzero((d[:-1] > 0.25) & (d[1:] <= 0.25))[0][0]) + 1
    assert f[i - 1] > 9e4 and f[i] == 0.0
    trapezoid, booked = 0.5 * (f[i - 1] + f[i]) * (d[i] - d[i - 1]), w[i] - w[i - 1]
    signed = (result.e0_j - h["kinetic_energy_J"] - work - h["contact_loss_J"]) + shadow(result) * result.e0_j
    assert abs(signed[i] - signed[i - 1] - (trapezoid - booked)) < 1e-6
    assert 2.0 < trapezoid - booked <= (stack_jumps(result)[i] - stack_jumps(result)[i - 1]) * result.e0_j


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_designs())
def test_closure_on_random_designs(case):
    design, options = case
    assert_ledger(lms.simulate(design, options))


def test_batch_equals_single_runs(dataset):
    designs = [dataset.design("normal").with_member("front_frame", energy_index=lam) for lam in (0.3, 0.45, 0.6)]
    designs.append(dataset.design("reversed"))
    options = lms.Options(t_end_s=0.1)
    assert_batch_equals_single(designs, options)


def test_history_keeping_batch_equals_single_runs(dataset):
    from lms.model.simulate import simulate_batch_accelerations

    designs = [dataset.design("normal"), dataset.design("reversed").with_member("radiator", crush_length_m=0.4),
               dataset.design("normal", v0_mps=9.0).with_mass("engine", mass_kg=250.0)]
    options = lms.Options(t_end_s=0.1)
    batch = simulate_batch_accelerations(designs, ["engine", "body"], options)
    assert isinstance(batch, lms.BatchResult) and len(batch) == len(designs)
    pd.testing.assert_frame_equal(batch.to_pandas(), lms.simulate_batch(designs, options).to_pandas())
    for i, design in enumerate(designs):
        single = lms.simulate(design, options)
        np.testing.assert_array_equal(batch.t_s, single.to_pandas()["t_s"].to_numpy())
        # the one-row summary of a single run is its row of the batch, bit for bit
        pd.testing.assert_frame_equal(single.summary(), batch.to_pandas().iloc[[i]].reset_index(drop=True),
                                      check_exact=True)
        for mass in ("body", "engine"):
            np.testing.assert_array_equal(batch.accelerations[mass][i], single.to_pandas()[f"a_{mass}_mps2"].to_numpy())
            # the labelled frame of a kept mass: one column per design, indexed by time
            frame = batch.acceleration(mass)
            assert frame.index.name == "t_s" and frame.columns.name == "design"
            np.testing.assert_array_equal(frame[i].to_numpy(), batch.accelerations[mass][i])
    with pytest.raises(KeyError, match="'bumper' was not kept"):
        batch.acceleration("bumper")
    with pytest.raises(KeyError, match="unknown moving mass 'bumper'"):
        simulate_batch_accelerations(designs, ["bumper"], options)


def assert_batch_equals_single(designs, options):
    """Every number of a batch row equals the single run of its design with the same options, exactly."""
    batch = lms.simulate_batch(designs, options).to_pandas()
    for i, design in enumerate(designs):
        row = batch.iloc[i]
        assert not row["failed"]
        single = lms.simulate(design, options)
        assert row["peak_body_decel_g"] == single.peak_body_decel_g
        assert row["peak_time_ms"] == single.peak_time_s * 1000.0
        assert (np.isnan(row["body_stop_ms"]) and single.body_stop_s is None) or \
            row["body_stop_ms"] == single.body_stop_s * 1000.0
        assert row["kinetic_energy_fraction_end"] == single.kinetic_energy_fraction_end
        assert row["energy_closure_error"] == single.energy_closure_error
        assert row["front_share"] == single.front_share
        assert row["beyond_length_energy_fraction"] == single.beyond_length_energy_fraction
        m = single.members
        for member in design.member_ids:
            for column, name in (("energy_fraction", "energy_fraction_{}"),
                                 ("beyond_length_energy_fraction", "beyond_length_energy_fraction_{}"),
                                 ("max_deformation_m", "max_deformation_{}_m"), ("max_crush_ratio", "max_crush_ratio_{}"),
                                 ("min_work_J", "min_work_{}_J")):
                assert row[name.format(member)] == m.loc[member, column], (member, column)
            assert np.array_equal(row[f"consumed_{member}_ms"], m.loc[member, "consumed_ms"], equal_nan=True)
        for mass_id, rebound in single.rebound_mps.items():
            if f"rebound_{mass_id}_mps" in row:
                assert row[f"rebound_{mass_id}_mps"] == rebound


@st.composite
def random_batches(draw):
    """A few random designs of the paper's topology and one set of options, at a step they allow."""
    dataset = lms.load_dataset()
    unloading, bottoming, two_way = draw(st.sampled_from(COMBOS))
    options = lms.Options(unloading=unloading, bottoming=bottoming, two_way=two_way, t_end_s=0.08,
                          stiff_factor=draw(st.floats(1.0, 20.0)), stack_stiffness_npm=draw(st.floats(1e7, 1e9)))
    designs = []
    for _ in range(draw(st.integers(1, 4))):
        design = dataset.design(draw(st.sampled_from(["normal", "reversed"])))
        for member in design.member_ids:
            design = design.with_member(member, energy_index=draw(st.floats(0.0, 0.6)))
        design = design.with_mass("engine", mass_kg=draw(st.floats(80.0, 300.0)))
        designs.append(dataclasses.replace(design, v0_mps=draw(st.floats(5.0, 25.0))))
    dt = min(largest_step(d, options) for d in designs)
    return designs, dataclasses.replace(options, dt_s=dt)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_batches())
def test_batch_equals_single_runs_on_random_designs_in_every_option(case):
    designs, options = case
    assert_batch_equals_single(designs, options)


def _with_start_beyond_length(design):
    """The engine mount's clearance above its crush length: a two-way member that starts beyond L."""
    mount = design.member("engine_mount")
    return design.with_member("engine_mount", clearance_m=1.5 * mount.crush_length_m)


# the summary's every-step folds (peak, largest deformations, reach, consumption) against the full
# history: normal mode, reversed mode (two-way mounts crushed, in tension too) with either two-way
# law, a solid stack, and a two-way member that starts beyond its length
@pytest.mark.parametrize("mode, options, start_beyond", [
    ("normal", {}, False),
    ("reversed", {"two_way": "prandtl"}, False),
    ("reversed", {"two_way": "clipped"}, False),
    ("reversed", {"bottoming": "stack", "dt_s": 1.2e-6, "t_end_s": 0.1}, False),
    ("normal", {"two_way": "prandtl"}, True),
    ("normal", {"two_way": "clipped"}, True),
])
def test_summary_agrees_with_history(dataset, mode, options, start_beyond):
    design = dataset.design(mode)
    design = _with_start_beyond_length(design) if start_beyond else design
    result = lms.simulate(design, lms.Options(record_every=1, **options))
    h = result.to_pandas()
    decel = -h["a_body_mps2"] / 9.80665
    assert result.peak_body_decel_g == decel.max()
    assert result.peak_time_s == h.loc[decel.idxmax(), "t_s"]
    for member in result.design.member_ids:
        d = h[f"deformation_{member}_m"]
        assert result.members.loc[member, "max_deformation_m"] == d.max()
        assert result.members.loc[member, "energy_fraction"] == h[f"work_{member}_J"].iloc[-1] / result.e0_j
        reach = d.abs() if result.design.member(member).two_way else d
        length = result.design.member(member).crush_length_m
        assert result.members.loc[member, "max_crush_ratio"] == reach.max() / length
        assert result.members.loc[member, "beyond_length_energy_fraction"] == \
            h[f"work_beyond_length_{member}_J"].iloc[-1] / result.e0_j
        reached = h.loc[reach > length, "t_s"]
        consumed = result.members.loc[member, "consumed_ms"]
        if reached.empty:
            assert np.isnan(consumed)
        else:
            assert consumed == pytest.approx(reached.iloc[0] * 1000.0)
    if start_beyond:  # the case is what it claims: the mount is beyond L from t = 0
        assert result.members.loc["engine_mount", "consumed_ms"] == 0.0
    v = h["v_body_mps"].to_numpy()
    k = int(np.argmax(v <= 0))
    assert h["t_s"].iloc[k - 1] < result.body_stop_s <= h["t_s"].iloc[k]
    # the kernel sums v^2 / (2 (1/m)), the frame m v^2 / 2: the same sum, equal to rounding
    assert result.kinetic_energy_fraction_end == pytest.approx(h["kinetic_energy_J"].iloc[-1] / result.e0_j,
                                                               rel=1e-12)


def test_batch_rejects_mixed_topologies(dataset):
    design = dataset.design("normal")
    other = lms.Design(masses=design.masses, members=design.members[:-1], v0_mps=14.0)
    with pytest.raises(ValueError, match="another topology"):
        lms.simulate_batch([design, other])


def test_one_step_policy_finest_equals_flag_at_the_same_step_and_flag_refuses_a_coarser_one(dataset):
    from lms.model.simulate import resolve_step, step_limits

    design = dataset.design("normal")
    options = lms.Options(bottoming="stack", t_end_s=0.01)  # a solid stack needs a finer step than 1e-5 s
    limit = min(step_limits(design, options).values())
    assert options.step == "finest" and limit < options.dt_s
    finest = lms.simulate(design, options)
    assert finest.options == resolve_step(design, options) and finest.options.dt_s == limit
    assert finest.options.record_every == round(options.record_every * options.dt_s / limit)
    flagged = lms.simulate(design, dataclasses.replace(finest.options, step="flag"))
    pd.testing.assert_frame_equal(finest.to_pandas(), flagged.to_pandas(), check_exact=True)
    with pytest.raises(ValueError, match="dt_s = 1e-05 s is too coarse for bottoming='stack'"):
        lms.simulate(design, dataclasses.replace(options, step="flag"))
    # a batch: "finest" runs every design at the finest step any needs; "flag" marks the too coarse failed
    batch = lms.simulate_batch([design, design], options)
    assert batch.options.dt_s == limit and not batch.to_pandas()["failed"].any()
    flagged = lms.simulate_batch([design], dataclasses.replace(options, step="flag")).to_pandas()
    assert flagged["failed"].all() and "too coarse" in flagged["failure"][0]
    with pytest.raises(ValueError, match="step = 'auto', expected one of finest, flag"):
        lms.Options(step="auto")
