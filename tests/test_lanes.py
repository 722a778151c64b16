"""The batch integrator (`lms.model.lanes`) equals the single run (`lms.model.kernel.run_single`) bit for bit.

On the raw arrays of both: across blocks of `lms.model.lanes.LANES` designs (full blocks and a partial
one, whose empty lanes are filled with copies), in every option, with a design that fails in the
middle of a block, and with the accelerations a history-keeping batch keeps.
"""
import dataclasses
import itertools

import numpy as np
import pytest

import lms
from lms.model import kernel, lanes, layout
from lms.model.options import TWO_WAY
from lms.model.simulate import _tables, largest_step
from lms.model.tables import member_table

COMBOS = list(itertools.product(lms.UNLOADING, lms.BOTTOMING, TWO_WAY))
N_DESIGNS = 2 * lanes.LANES + 3


def random_designs(seed, n=N_DESIGNS):
    rng = np.random.default_rng(seed)
    dataset = lms.load_dataset()
    designs = []
    for _ in range(n):
        design = dataset.design(rng.choice(["normal", "reversed"]))
        for member in design.members:  # every column of every lane differs: a lane-index slip shows
            design = design.with_member(member.id, energy_index=float(rng.uniform(0.0, 0.6)),
                                        crush_length_m=member.crush_length_m * float(rng.uniform(0.7, 1.3)),
                                        clearance_m=member.clearance_m + float(rng.uniform(0.0, 0.03)))
        for mass in design.masses:
            if not mass.at_barrier:
                design = design.with_mass(mass.id, mass_kg=mass.mass_kg * float(rng.uniform(0.8, 1.25)))
        designs.append(dataclasses.replace(design, v0_mps=float(rng.uniform(5.0, 25.0))))
    return designs


def arrays(designs, options):
    first = designs[0]
    P, _, _ = _tables(first, designs, options)
    for i, design in enumerate(designs):  # the tables built at once are each design's own, exactly
        assert np.array_equal(P[i], member_table(design, options)), i
    free, rear, front = first.topology()
    mass = np.array([[m.mass_kg for m in d.masses] for d in designs])[:, free]
    v0, e0, contact = (np.array([getattr(d, a) for d in designs], dtype=float)
                       for a in ("v0_mps", "initial_energy_j", "contact_loss_j"))
    return P, 1.0 / mass, rear, front, v0, e0, contact


def laws(options):
    return (layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
            1.0 / options.sign_velocity_mps, options.dt_s, options.n_steps, options.record_every)


def run_lanes(inputs, options, keep=()):
    P, inv_mass, rear, front, v0, e0, contact = inputs
    n, nm, nf = P.shape[0], P.shape[1], inv_mass.shape[1]
    keep = np.asarray(keep, dtype=np.int64)
    rows = options.n_steps // options.record_every + 1
    acc = np.full((n, rows, keep.size) if keep.size else (0, 0, 0), np.nan)
    out = (np.full((n, layout.N_SCALARS), -1.0), np.full((n, nm, layout.N_MEMBER_SUMMARY), -1.0),
           np.full((n, nf), -1.0), np.full((n, nf), -1.0))
    lanes.run_lanes(P, inv_mass, rear, front, v0, e0, contact, 0, *laws(options), keep, acc, *out)
    return out, acc


def run_single(inputs, options, i):
    P, inv_mass, rear, front, v0, e0, contact = inputs
    nm, nf = P.shape[1], inv_mass.shape[1]
    rows = options.n_steps // options.record_every + 1
    t, b = np.empty(rows), np.empty(rows)
    x, v, a = np.empty((rows, nf)), np.empty((rows, nf)), np.full((rows, nf), np.nan)
    d, f, w, wb = (np.empty((rows, nm)) for _ in range(4))
    z = np.empty((rows, nm), dtype=np.int8)
    out = (np.empty(layout.N_SCALARS), np.empty((nm, layout.N_MEMBER_SUMMARY)), np.empty(nf), np.empty(nf))
    kernel.run_single(P[i], inv_mass[i], rear, front, v0[i], e0[i], contact[i], 0, *laws(options),
                      t, x, v, a, d, f, w, wb, z, b, *out)
    return out, a


def assert_equal_runs(inputs, options, keep=()):
    (scalars, members, v_min, v_end), acc = run_lanes(inputs, options, keep)
    for i in range(inputs[0].shape[0]):
        (s, m, lo, end), a = run_single(inputs, options, i)
        for name, batch, single in (("scalars", scalars[i], s), ("members", members[i], m), ("v_min", v_min[i], lo),
                                    ("v_end", v_end[i], end)):
            assert np.array_equal(batch, single, equal_nan=True), (i, name, batch, single)
        if keep:
            assert np.array_equal(acc[i], a[:, list(keep)], equal_nan=True), i
    return scalars


@pytest.mark.parametrize("unloading,bottoming,two_way", COMBOS)
def test_every_design_of_blocks_equals_its_single_run(unloading, bottoming, two_way):
    options = lms.Options(unloading=unloading, bottoming=bottoming, two_way=two_way, t_end_s=0.04,
                          stack_stiffness_npm=1e8)
    designs = random_designs(COMBOS.index((unloading, bottoming, two_way)))
    options = dataclasses.replace(options, dt_s=min(largest_step(d, options) for d in designs))
    scalars = assert_equal_runs(arrays(designs, options), options)
    assert np.isnan(scalars[:, layout.DIVERGED_T]).all()
    assert (scalars[:, layout.PEAK_G] > 0).all()  # every lane was written, none left at the -1 fill


@pytest.mark.parametrize("two_way", TWO_WAY)
def test_mounts_that_start_beyond_their_length_are_consumed_at_zero_in_both(two_way):
    # a two-way member whose clearance exceeds L starts beyond it: no step crosses L, and both kernels
    # must still report it consumed (at t = 0), alike
    options = lms.Options(two_way=two_way, t_end_s=0.03)
    designs = random_designs(7, n=lanes.LANES + 1)
    mount = designs[0].member_ids.index("engine_mount")
    designs = [d.with_member("engine_mount", clearance_m=1.2 * d.member("engine_mount").crush_length_m) if i % 2
               else d for i, d in enumerate(designs)]
    options = dataclasses.replace(options, dt_s=min(largest_step(d, options) for d in designs))
    inputs = arrays(designs, options)
    assert_equal_runs(inputs, options)
    (_, members, _, _), _ = run_lanes(inputs, options)
    assert (members[1::2, mount, layout.CONSUMED_T] == 0.0).all()
    assert not (members[0::2, mount, layout.CONSUMED_T] == 0.0).any()


def test_a_design_failing_mid_block_stops_alone():
    options = lms.Options(t_end_s=0.03, unloading="elastic")
    designs = random_designs(99, lanes.LANES + 2)
    inputs = list(arrays(designs, options))
    inputs[5] = inputs[5].copy()
    inputs[5][3] = 1e-6  # a ledger that cannot close: E0 of a microjoule against the car's kinetic energy
    scalars = assert_equal_runs(tuple(inputs), options, keep=(0, 1))
    assert scalars[3, layout.DIVERGED_T] == options.record_every * options.dt_s
    assert np.isnan(np.delete(scalars[:, layout.DIVERGED_T], 3)).all()


def test_no_kept_mass_still_gives_an_empty_history():
    from lms.model.simulate import run_arrays

    designs = random_designs(3, 2)
    options = lms.Options(t_end_s=0.01)
    P, inv_mass, rear, front, v0, e0, contact = arrays(designs, options)
    out = run_arrays(P, 1.0 / inv_mass, rear, front, v0, e0, contact, options, accelerations=[])
    assert out["accelerations"].shape == (2, options.n_steps // options.record_every + 1, 0)


def test_kept_accelerations_equal_the_single_run_history():
    options = lms.Options(t_end_s=0.05, two_way="clipped", unloading="paper-sign")
    designs = random_designs(7, lanes.LANES + 1)
    options = dataclasses.replace(options, dt_s=min(largest_step(d, options) for d in designs))
    assert_equal_runs(arrays(designs, options), options, keep=(1, 0))


def test_failures_of_a_finite_ledger_and_of_a_whole_block():
    options = lms.Options(t_end_s=0.03, unloading="rigid")
    designs = random_designs(11, lanes.LANES + 3)
    inputs = list(arrays(designs, options))
    e0 = inputs[5] = inputs[5].copy()
    e0[2] *= 1.05  # off by 5 %: a finite closure error above the 1 % limit, no mass above E0
    e0[lanes.LANES:] *= 1.05  # every design of the second block fails: it stops early
    scalars = assert_equal_runs(tuple(inputs), options, keep=(0,))
    failed = ~np.isnan(scalars[:, layout.DIVERGED_T])
    assert failed.tolist() == [i == 2 or i >= lanes.LANES for i in range(len(designs))]
    assert np.isfinite(scalars[failed, layout.CLOSURE_MAX]).all()
    assert (scalars[failed, layout.CLOSURE_MAX] > layout.DIVERGED_CLOSURE).all()


@pytest.mark.parametrize("unloading,bottoming", [("paper-sign", "elastic"), ("elastic", "stack"), ("rigid", "stiff")])
def test_a_batch_flags_the_designs_a_single_run_refuses(unloading, bottoming):
    from lms.model.simulate import check_step, step_limits

    options = lms.Options(unloading=unloading, bottoming=bottoming, t_end_s=0.002, stack_stiffness_npm=1e8,
                          step="flag")
    designs = random_designs(5, 12)
    limits = sorted(min(step_limits(d, options).values()) for d in designs)
    options = dataclasses.replace(options, dt_s=limits[6])  # at one design's limit: some run, some are refused
    frame = lms.simulate_batch(designs, options).to_pandas()
    for design, (_, row) in zip(designs, frame.iterrows()):
        try:
            check_step(design, options)
            expected = ""
        except ValueError as error:
            expected = str(error)
        assert row["failure"] == expected
    assert 0 < frame["failed"].sum() < len(designs)


def test_kept_accelerations_must_name_moving_masses():
    from lms.model.simulate import run_arrays

    options = lms.Options(t_end_s=0.002)
    designs = random_designs(5, 3)
    P, inv_mass, rear, front, v0, e0, contact = arrays(designs, options)
    for keep in ([inv_mass.shape[1]], [-1]):  # the barrier's slot, and an index before the first mass
        with pytest.raises(ValueError, match="expected indices of moving masses"):
            run_arrays(P, 1.0 / inv_mass, rear, front, v0, e0, contact, options, accelerations=keep)


def test_block_arrays_start_on_a_cache_line():
    for n in (1, 7, 8, 24 * 17, 8 * 16 * lanes.LANES):
        for _ in range(5):  # allocations land at different addresses
            a = lanes._aligned(n)
            assert a.shape == (n,) and a.ctypes.data % 64 == 0 and not a.any()


def test_a_batch_runs_with_numbas_jit_switched_off():
    import subprocess
    import sys

    code = ("import lms; d = lms.load_dataset().design('normal'); o = lms.Options(t_end_s=0.001); "
            "f = lms.simulate_batch([d, d.with_member('radiator', energy_index=0.1)], o).to_pandas(); "
            "print(repr(f['peak_body_decel_g'].tolist()))")
    done = subprocess.run([sys.executable, "-c", code], env={**__import__("os").environ, "NUMBA_DISABLE_JIT": "1"},
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    design = lms.load_dataset().design("normal")
    compiled = lms.simulate_batch([design, design.with_member("radiator", energy_index=0.1)],
                                lms.Options(t_end_s=0.001)).to_pandas()
    assert done.stdout.strip() == repr(compiled["peak_body_decel_g"].tolist())
