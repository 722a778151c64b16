"""Every branch of the member laws, against expectations derived by hand.

Each test builds a design small enough to solve on paper (one mass on one or two members into the
barrier), works out what the law must do from eqs. 21-22 and energy or motion balances written out
in the comments, and compares. The expectations never come from the kernel: a law with a wrong
force, slope, branch or sign fails here even though the energy ledger still closes (the ledger is
bookkeeping and holds whatever the force law is). tests/test_mutations.py plants such bugs and
checks that this file catches them.
"""
import math

import numpy as np
import pytest

import lms

G = 9.80665


def member(id_, *, length, p, q=None, s=1.0, energy_index, clearance=0.0, two_way=False, front="barrier"):
    return lms.Member(id_, id_.replace("_", " ").title(), rear="body", front=front, crush_length_m=length, p=p,
                      q=p if q is None else q, s=s, energy_index=energy_index, clearance_m=clearance, two_way=two_way)


def one_mass(mass_kg, v0, members, *, extra_mass=None, gamma=1.0):
    masses = [lms.Mass("body", "Body", mass_kg)]
    if extra_mass is not None:  # a mass held at the barrier, booked as contact loss
        masses.append(lms.Mass("bumper", "Bumper", extra_mass, at_barrier=True))
    return lms.Design(masses=masses, members=members, v0_mps=v0, gamma=gamma)


def hand_tuning(energy_index, length, p, q, s, total_mass, v0, gamma=1.0):
    """Eqs. 21-22 written out: (F_s, F_p, k)."""
    fs = gamma * energy_index * total_mass * v0**2 / (length * (q * (s - 1.0) - p + 2.0))
    fp = s * fs
    return fs, fp, fp / (p * length)


def run(design, dt=1e-5, t_end=0.5, **options):
    return lms.simulate(design, lms.Options(dt_s=dt, t_end_s=t_end, record_every=1, **options))


# -- elastic ranges -----------------------------------------------------------------------------

@pytest.mark.parametrize("unloading", lms.UNLOADING)
def test_linear_spring(unloading):
    # p = s = 1: F = k d up to L, k = gamma lambda m V0^2 / L^2 by eqs. 21-22. gamma = 2 and
    # lambda = 1 put the largest crush, L / sqrt(gamma lambda), short of L: the member stays in Z1,
    # elastic and reversible under every unloading option.
    m, v0, length, lam, gamma = 100.0, 10.0, 5.0, 1.0, 2.0
    k = gamma * lam * m * v0**2 / length**2
    omega = math.sqrt(k / m)
    design = one_mass(m, v0, [member("crusher", length=length, p=1.0, energy_index=lam)], gamma=gamma)
    assert lms.tune(design).stiffness_npm[0] == pytest.approx(k, rel=1e-12)
    result = run(design, t_end=1.2 * math.pi / omega, unloading=unloading)
    h = result.to_pandas()
    i = h["x_body_m"].idxmax()
    assert h["x_body_m"].max() == pytest.approx(v0 / omega, rel=1e-6)
    assert h.loc[i, "t_s"] == pytest.approx(0.5 * math.pi / omega, abs=2e-5)
    # the spring lets go at t = pi/omega with the speed it hit with, reversed
    assert result.masses.loc["body", "v_end_mps"] == pytest.approx(-v0, rel=1e-6)
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(v0, rel=1e-6)
    assert result.body_stop_s == pytest.approx(0.5 * math.pi / omega, rel=1e-5)
    assert result.members.loc["crusher", "beyond_length_energy_fraction"] == 0.0


def test_constant_force_crusher():
    # p tiny, s = 1: F = F_s almost at once; stop distance m V0^2 / (2F) + dp / 2, stop time ~ m V0 / F.
    # gamma = 1.25 sizes the crusher to stop the mass at 0.8 L, short of bottoming.
    m, v0, length, lam, p, gamma = 500.0, 12.0, 2.0, 1.0, 1e-5, 1.25
    force = gamma * lam * m * v0**2 / (length * (2.0 - p))
    design = one_mass(m, v0, [member("crusher", length=length, p=p, energy_index=lam)], gamma=gamma)
    assert lms.tune(design).steady_force_n[0] == pytest.approx(force, rel=1e-12)
    dt = 1e-5
    # rigid unloading: the crusher holds F_s to the very stop (the sign law would fade with the speed)
    result = run(design, dt=dt, unloading="rigid")
    stop_distance = m * v0**2 / (2 * force) + 0.5 * p * length
    # The whole elastic ramp (dp = 2e-5 m) falls inside the first contact step, so a fixed-step
    # integrator sees the force switch on somewhere within that step: up to V0 dt of extra travel
    # and dt of extra time, and nothing more.
    assert result.to_pandas()["x_body_m"].max() == pytest.approx(stop_distance, abs=v0 * dt)
    assert result.body_stop_s == pytest.approx(m * v0 / force + p * length / v0, abs=dt)
    assert result.peak_body_decel_g == pytest.approx(force / m / G, rel=1e-9)


def test_clearance_delays_contact():
    m, v0, clearance = 100.0, 10.0, 0.05
    design = one_mass(m, v0, [member("crusher", length=1.0, p=0.5, energy_index=0.1, clearance=clearance)])
    dt = 1e-5
    h = run(design, dt=dt, t_end=0.02).to_pandas()
    first = h.loc[h["force_crusher_N"] > 0, "t_s"].iloc[0]
    assert clearance / v0 <= first <= clearance / v0 + dt
    before = h[h["t_s"] < clearance / v0]
    assert np.all(before["v_body_mps"] == v0)


def test_mass_at_barrier_is_contact_loss():
    design = one_mass(100.0, 10.0, [member("crusher", length=1.0, p=0.5, energy_index=0.1)], extra_mass=20.0)
    result = lms.simulate(design, lms.Options(t_end_s=0.01))
    assert result.contact_loss_j == pytest.approx(0.5 * 20.0 * 100.0)
    assert result.e0_j == pytest.approx(0.5 * 120.0 * 100.0)
    assert np.all(result.to_pandas()["x_bumper_m"] == 0.0)
    assert np.allclose(result.to_pandas()["contact_loss_J"], 1000.0, rtol=1e-12)


# -- unloading after yield ------------------------------------------------------------------------

# One mass (100 kg, 10 m/s, E0 = 5000 J) on a crusher of L = 1 m with p = 0.2, q = 0.5, s = 1.5 and
# gamma lambda = 1.25, so that its capacity (6250 J) exceeds E0 and it stops in the steady zone.
YIELD = dict(m=100.0, v0=10.0, length=1.0, p=0.2, q=0.5, s=1.5, lam=1.0, gamma=1.25)


def yield_case():
    c = YIELD
    fs, fp, k = hand_tuning(c["lam"], c["length"], c["p"], c["q"], c["s"], c["m"], c["v0"], c["gamma"])
    dp, ds = c["p"] * c["length"], c["q"] * c["length"]
    e0 = 0.5 * c["m"] * c["v0"] ** 2
    # area under the envelope up to delta_s: the elastic triangle and the Z2 trapezoid
    area_to_ds = 0.5 * fp * dp + 0.5 * (fp + fs) * (ds - dp)
    dmax = ds + (e0 - area_to_ds) / fs  # the rest at the steady force F_s
    assert ds < dmax < c["length"]  # the case is in Z3, as designed
    design = one_mass(c["m"], c["v0"], [member("crusher", length=c["length"], p=c["p"], q=c["q"], s=c["s"],
                                               energy_index=c["lam"])], gamma=c["gamma"])
    return design, fs, k, dmax, e0


def test_elastic_unloading_rebounds_with_the_stored_energy():
    # Loading: 1/2 m V0^2 = area under the envelope up to dmax. Unloading: the line of slope k_u = k
    # from F_env(dmax) = F_s returns F_s^2 / (2k), so the mass leaves at v_r = F_s / sqrt(k m).
    design, fs, k, dmax, e0 = yield_case()
    m = YIELD["m"]
    result = run(design, unloading="elastic")
    rebound = fs / math.sqrt(k * m)
    assert result.members.loc["crusher", "max_deformation_m"] == pytest.approx(dmax, rel=1e-5)
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(rebound, rel=1e-4)
    assert result.masses.loc["body", "v_end_mps"] == pytest.approx(-rebound, rel=1e-4)
    assert result.members.loc["crusher", "energy_fraction"] == pytest.approx(1 - 0.5 * m * rebound**2 / e0, rel=1e-5)
    # on the way back the force is F_s - k (dmax - d), down to zero at dmax - F_s / k
    h = result.to_pandas()
    back = h[(h["v_body_mps"] < -0.01) & (h["force_crusher_N"] > 0)]
    expected = fs - k * (dmax - back["deformation_crusher_m"])
    assert np.allclose(back["force_crusher_N"], expected, rtol=0, atol=2e-3 * fs)


def test_rigid_unloading_keeps_all_the_work():
    # Same crush; below dmax the rigid law carries nothing, so the mass stays where it stopped: the
    # only rebound is the last step's, at most a dt = F_s / m dt, and the member keeps E0.
    design, fs, k, dmax, e0 = yield_case()
    m, dt = YIELD["m"], 1e-5
    result = run(design, dt=dt, unloading="rigid")
    assert result.members.loc["crusher", "max_deformation_m"] == pytest.approx(dmax, rel=1e-5)
    assert result.masses.loc["body", "rebound_mps"] <= fs / m * dt
    assert result.members.loc["crusher", "energy_fraction"] == pytest.approx(1.0, abs=(fs / m * dt / YIELD["v0"]) ** 2)
    h = result.to_pandas()
    assert np.all(h.loc[h["t_s"] > result.body_stop_s + 2 * dt, "force_crusher_N"] == 0.0)


def test_paper_sign_pulls_on_rebound_and_dissipates_its_loop():
    # A sign law is dry friction: a crusher A with a flat envelope (p = q = 0.001, s = 1: F = F_A
    # beyond dp) beside a two-way linear spring B (p = 1) that pushes the mass back.
    # Loading: 1/2 m V0^2 = 1/2 kB x1^2 + F_A (x1 - dp/2).
    # Return: A pulls (F = -F_A) while dd/dt < 0, so on the way back to any x its loop integral is
    # W_A(x) = F_A (x1 - dp/2) + F_A (x1 - x), and the speed there follows from
    # 1/2 m v^2 = 1/2 m V0^2 - 1/2 kB x^2 - W_A(x).
    m, v0 = 100.0, 10.0
    e0 = 0.5 * m * v0**2
    a = member("friction", length=2.0, p=0.001, energy_index=1.0)
    b = member("spring", length=2.0, p=1.0, energy_index=1.0, two_way=True)
    design = one_mass(m, v0, [a, b])
    fa, _, _ = hand_tuning(1.0, 2.0, 0.001, 0.001, 1.0, m, v0)
    _, _, kb = hand_tuning(1.0, 2.0, 1.0, 1.0, 1.0, m, v0)
    dp = 0.001 * 2.0
    x1 = (-fa + math.sqrt(fa**2 + 2 * kb * (e0 + fa * dp / 2))) / kb
    x_mid = fa / kb  # halfway back: the equilibrium of the return swing
    assert dp < x_mid < x1 < 2.0
    result = run(design, dt=1e-5, t_end=0.8, unloading="paper-sign")
    h = result.to_pandas()
    x = h["x_body_m"].to_numpy()
    v = h["v_body_mps"].to_numpy()
    first = int(np.argmax(v <= 0))
    assert x[first] == pytest.approx(x1, rel=2e-4)
    mid = first + int(np.argmax(x[first:] <= x_mid))
    assert mid > first
    loop = fa * (x1 - dp / 2) + fa * (x1 - x_mid)
    assert h["work_friction_J"].iloc[mid] == pytest.approx(loop, rel=1e-3)
    speed = math.sqrt(2 * (e0 - 0.5 * kb * x_mid**2 - loop) / m)
    assert -v[mid] == pytest.approx(speed, rel=1e-3)
    returning = (v < -0.1) & (np.arange(len(v)) <= mid)
    assert returning.sum() > 1000
    assert np.allclose(h.loc[returning, "force_friction_N"], -fa, rtol=1e-9)  # it pulls


# -- beyond the crushable length ------------------------------------------------------------------

# One mass (100 kg, 10 m/s, E0 = 5000 J) on a crusher of L = 0.5 m, p = 0.2, q = 0.5, s = 1.5, lambda
# = 0.6: its capacity is 0.6 E0 = 3000 J, so 2000 J must go somewhere beyond L.
BEYOND = dict(m=100.0, v0=10.0, length=0.5, p=0.2, q=0.5, s=1.5, lam=0.6)
STACK_K = 1e6  # a soft stack, so that its compression is large enough to measure


def beyond_case():
    c = BEYOND
    fs, fp, k = hand_tuning(c["lam"], c["length"], c["p"], c["q"], c["s"], c["m"], c["v0"])
    e0 = 0.5 * c["m"] * c["v0"] ** 2
    excess = e0 - c["lam"] * e0
    design = one_mass(c["m"], c["v0"], [member("crusher", length=c["length"], p=c["p"], q=c["q"], s=c["s"],
                                               energy_index=c["lam"])])
    return design, fs, k, e0, excess


def _beyond_travel(fs, slope, excess):
    """e with F_s e + slope e^2 / 2 = excess: how far beyond L the excess energy carries the mass."""
    return excess / fs if slope == 0 else (-fs + math.sqrt(fs**2 + 2 * slope * excess)) / slope


@pytest.mark.parametrize("bottoming,slope_of", [("hold", lambda k: 0.0), ("elastic", lambda k: k),
                                                ("stiff", lambda k: 10.0 * k), ("stack", lambda k: STACK_K)])
def test_bottoming_law_beyond_the_length(bottoming, slope_of):
    # Beyond L the envelope is F_s + K_B (d - L): the excess energy carries the mass to
    # dmax = L + e with F_s e + K_B e^2 / 2 = excess, all of it booked as work beyond L. Under rigid
    # unloading the member then keeps it, except under `stack`, which gives it back.
    design, fs, k, e0, excess = beyond_case()
    slope = slope_of(k)
    e = _beyond_travel(fs, slope, excess)
    length = BEYOND["length"]
    result = run(design, unloading="rigid", bottoming=bottoming, stiff_factor=10.0, stack_stiffness_npm=STACK_K)
    h = result.to_pandas()
    row = result.members.loc["crusher"]
    assert row["max_deformation_m"] == pytest.approx(length + e, rel=1e-4)
    assert row["max_crush_ratio"] == pytest.approx((length + e) / length, rel=1e-4)
    beyond = h["work_beyond_length_crusher_J"]
    assert beyond.max() == pytest.approx(excess, rel=1e-4)
    # the force beyond L follows the law exactly
    past = h[(h["deformation_crusher_m"] > length) & (h["v_body_mps"] > 0)]
    assert np.allclose(past["force_crusher_N"], fs + slope * (past["deformation_crusher_m"] - length), rtol=1e-12)
    # and the work inside L is the capacity lambda E0, nothing more
    inside = h["work_crusher_J"] - beyond
    assert inside.iloc[int(np.argmax(h["v_body_mps"].to_numpy() <= 0))] == pytest.approx(BEYOND["lam"] * e0, rel=1e-4)
    if bottoming == "stack":
        # a solid stack stores the excess and returns it: back at L the mass moves at
        # -sqrt(2 excess / m), and the rigid law below L lets it go
        assert result.members.loc["crusher", "beyond_length_energy_fraction"] == pytest.approx(0.0, abs=1e-6)
        assert result.masses.loc["body", "rebound_mps"] == pytest.approx(math.sqrt(2 * excess / BEYOND["m"]), rel=1e-4)
        assert result.members.loc["crusher", "energy_fraction"] == pytest.approx(BEYOND["lam"], rel=1e-4)
    else:
        assert result.members.loc["crusher", "beyond_length_energy_fraction"] == pytest.approx(excess / e0, rel=1e-4)
        # the last step's push, at most a dt = F(dmax) / m dt
        assert result.masses.loc["body", "rebound_mps"] <= (fs + slope * e) / BEYOND["m"] * 1e-5
    assert result.beyond_length_energy_fraction == result.members["beyond_length_energy_fraction"].sum()


def test_stack_returns_its_energy_under_elastic_unloading_too():
    # Elastic unloading below L from F_s at L (the stack let go there) returns F_s^2 / (2k) more:
    # the mass leaves at -sqrt(2 (excess + F_s^2 / (2k)) / m).
    design, fs, k, e0, excess = beyond_case()
    result = run(design, unloading="elastic", bottoming="stack", stack_stiffness_npm=STACK_K)
    expected = math.sqrt(2 * (excess + fs**2 / (2 * k)) / BEYOND["m"])
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("bottoming,factor", [("elastic", 1.0), ("stiff", 10.0)])
def test_elastic_unloading_from_beyond_the_length(bottoming, factor):
    # Crushed beyond L to dmax = L + e (F_s e + kappa k e^2 / 2 = excess), the member unloads along the
    # bottoming slope kappa k from F(dmax) = F_s + kappa k e down to zero force: it returns
    # F(dmax)^2 / (2 kappa k), so the mass leaves at F(dmax) / sqrt(kappa k m).
    design, fs, k, e0, excess = beyond_case()
    slope = factor * k
    e = _beyond_travel(fs, slope, excess)
    force = fs + slope * e
    result = run(design, unloading="elastic", bottoming=bottoming, stiff_factor=10.0)
    assert result.members.loc["crusher", "max_deformation_m"] == pytest.approx(BEYOND["length"] + e, rel=1e-4)
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(force / math.sqrt(slope * BEYOND["m"]), rel=1e-4)


def test_paper_sign_beyond_the_length_follows_the_bottoming_law_and_never_pulls():
    # eq. 14 gives zone 4 the elastic form of zone 1, the sign law is A3's for Z2 and Z3 only: beyond L
    # the member is the bottoming line F_s + k (d - L) both ways, so it returns what it took there and
    # carries no tension; back inside L the sign law pulls (F = -F_s while drawn apart).
    design, fs, k, e0, excess = beyond_case()
    result = run(design, unloading="paper-sign", bottoming="elastic")
    h = result.to_pandas()
    length = BEYOND["length"]
    past = h[h["deformation_crusher_m"] > length]
    assert len(past) > 100
    assert np.allclose(past["force_crusher_N"], fs + k * (past["deformation_crusher_m"] - length), rtol=1e-12)
    assert past["force_crusher_N"].min() > 0.0
    # leaving zone 4 the mass has got back every joule it put there: at L on the way out it moves at
    # -sqrt(2 excess / m) (to the step: the force at L jumps from F_s to the sign law's -F_s)
    back = h[(h["v_body_mps"] < 0) & (h["deformation_crusher_m"] <= length)]
    first = back.index[0]
    assert -h.loc[first, "v_body_mps"] == pytest.approx(math.sqrt(2 * excess / BEYOND["m"]), rel=2e-3)
    assert h.loc[first, "work_beyond_length_crusher_J"] == pytest.approx(0.0, abs=2e-3 * excess)


def test_idle_bottoming_lets_the_mass_through():
    # "returns to zone Z0": no force beyond L, so the mass crosses L at sqrt(2 excess / m) and
    # keeps that speed; nothing is booked beyond L.
    design, fs, k, e0, excess = beyond_case()
    result = run(design, unloading="rigid", bottoming="idle", t_end=0.3)
    speed = math.sqrt(2 * excess / BEYOND["m"])
    assert result.masses.loc["body", "v_end_mps"] == pytest.approx(speed, rel=2e-3)  # F_s acts for part of a step
    assert result.body_stop_s is None
    assert result.to_pandas()["work_beyond_length_crusher_J"].abs().max() == 0.0
    assert result.members.loc["crusher", "energy_fraction"] == pytest.approx(BEYOND["lam"], rel=2e-3)


def test_warnings_name_the_member_and_the_share():
    design, fs, k, e0, excess = beyond_case()
    result = run(design, unloading="rigid", bottoming="hold")
    ratio = result.members.loc["crusher", "max_crush_ratio"]
    assert ratio > 1.1
    text = " | ".join(result.warnings)
    assert f"Crusher crushed to {ratio:.2f} L" in text
    assert f"{100 * excess / e0:.1f} % of E0 absorbed beyond" in text
    assert result.to_dict()["warnings"] == result.warnings
    inside = run(one_mass(100.0, 10.0, [member("crusher", length=1.0, p=0.2, q=0.5, s=1.5, energy_index=1.0)],
                          gamma=1.25))
    assert inside.warnings == []


# -- two-way members ------------------------------------------------------------------------------

# A flat two-way member A (p = q = 0.001 of L = 5 m, lambda 0.5: F_A = 500.25 N) beside a linear
# two-way spring B (L = 4 m, p = 1, lambda 1: kB = 625 N/m); 100 kg at 10 m/s.
TWO = dict(m=100.0, v0=10.0)


def two_way_case():
    m, v0 = TWO["m"], TWO["v0"]
    a = member("mount", length=5.0, p=0.001, energy_index=0.5, two_way=True)
    b = member("spring", length=4.0, p=1.0, energy_index=1.0, two_way=True)
    fa, _, ka = hand_tuning(0.5, 5.0, 0.001, 0.001, 1.0, m, v0)
    _, _, kb = hand_tuning(1.0, 4.0, 1.0, 1.0, 1.0, m, v0)
    return one_mass(m, v0, [a, b]), fa, ka, kb, 0.001 * 5.0


@pytest.mark.parametrize("two_way", lms.model.options.TWO_WAY)
def test_two_way_member_compression_tension_cycle(two_way):
    # Prandtl: A is elastic-plastic (slope k_A, yield +-F_A), so with B it is a dry-friction
    # oscillator whose turning points follow from the energy balance of each half cycle:
    # x1 from 1/2 m V0^2 = 1/2 kB x1^2 + F_A (x1 - dp / 2), then below. By the third turning point
    # A has dissipated F_A times its plastic travel and stores 1/2 F_A dp: that is its loop area.
    design, fa, ka, kb, dp = two_way_case()
    e0 = 0.5 * TWO["m"] * TWO["v0"] ** 2
    x1 = (-fa + math.sqrt(fa**2 + 2 * kb * (e0 + fa * dp / 2))) / kb
    result = run(design, dt=2e-5, t_end=4.5, two_way=two_way)
    h = result.to_pandas()
    x = h["x_body_m"].to_numpy()
    v = h["v_body_mps"].to_numpy()
    turns = np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0] + 1
    assert x[turns[0]] == pytest.approx(x1, rel=1e-4)
    if two_way == "clipped":
        # the clipped law is slack between its set and d = 0 after the compressive yield: on the way
        # back it carries nothing there
        set_c = x1 - fa / ka
        swing = (np.arange(len(x)) > turns[0]) & (np.arange(len(x)) < turns[1])
        slack = (x > 0.05) & (x < set_c - 0.05) & swing
        assert slack.any() and np.all(h.loc[slack, "force_mount_N"] == 0.0)
        return
    # each half cycle by its own balance: 1/2 kB (x1^2 - x2^2) = F_A (x1 - 2 dp - x2), and
    # 1/2 kB (x2^2 - x3^2) = F_A (x3 - x2 - 2 dp)
    x2 = float(np.roots([0.5 * kb, -fa, -(0.5 * kb * x1**2 - fa * (x1 - 2 * dp))]).min())
    x3 = float(np.roots([0.5 * kb, fa, -(0.5 * kb * x2**2 + fa * (x2 + 2 * dp))]).max())
    assert x2 < 0 < x3 < x1  # through tension and back
    assert x[turns[1]] == pytest.approx(x2, rel=1e-4)
    assert x[turns[2]] == pytest.approx(x3, rel=2e-3)
    # the mount pulls in tension (no slack) and holds -F_A while it flows
    flowing = (v < -0.1) & (x < x1 - 3 * dp) & (np.arange(len(x)) < turns[1])
    assert flowing.sum() > 1000 and np.allclose(h.loc[flowing, "force_mount_N"], -fa, rtol=1e-9)
    plastic = (x1 - dp) + (x1 - 2 * dp - x2) + (x3 - x2 - 2 * dp)
    expected = fa * plastic + 0.5 * fa * dp
    assert h["work_mount_J"].iloc[turns[2]] == pytest.approx(expected, rel=1e-4)
    # the loop area from the recorded path, by the trapezoid, not from the kernel's ledger
    d = h["deformation_mount_m"].to_numpy()[: turns[2] + 1]
    f = h["force_mount_N"].to_numpy()[: turns[2] + 1]
    assert float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(d))) == pytest.approx(expected, rel=1e-4)


def test_prandtl_tension_yield_restarts_the_envelope_from_the_compressive_set():
    # A two-way member with a peak (p = 0.1, q = 0.3, s = 1.5: F_p = 1.5 F_s) crushed onto its steady
    # force F_s at dmax sets at z_c = dmax - F_s / k. Pulled back, it is elastic until its tension
    # bound -F_env(z_c - d) cuts in: the envelope measured from z_c, whose peak -F_p is reached at
    # d = z_c - delta_p. (Measured from d = 0 instead, the peak would come at -delta_p.)
    m, v0, length = 100.0, 10.0, 1.0
    p, q, s_ = 0.1, 0.3, 1.5
    mount = member("mount", length=length, p=p, q=q, s=s_, energy_index=1.0, two_way=True)
    spring = member("spring", length=1.0, p=1.0, energy_index=1.0, two_way=True)  # k = 1e4 N/m: it pulls hard
    design = one_mass(m, v0, [mount, spring], gamma=1.0)
    fs, fp, k = hand_tuning(1.0, length, p, q, s_, m, v0)
    result = run(design, dt=1e-5, t_end=2.0)
    h = result.to_pandas()
    x = h["x_body_m"].to_numpy()
    v = h["v_body_mps"].to_numpy()
    turn = int(np.argmax(v <= 0))
    dmax = x[turn]
    assert p * length < q * length < dmax < length  # it turned on the steady plateau
    z_c = dmax - fs / k
    swing = slice(turn, turn + int(np.argmax(v[turn:] >= 0)))
    f = h["force_mount_N"].to_numpy()[swing]
    i = int(np.argmin(f))
    assert f[i] == pytest.approx(-fp, rel=1e-3)  # the envelope's peak, in tension
    assert x[swing][i] == pytest.approx(z_c - p * length, abs=2e-3)


def test_prandtl_pulls_back_through_zero_at_its_set():
    # One flat two-way member alone: after the compressive yield to dmax it unloads with slope k
    # and reaches zero force at the set dmax - F_s / k with speed F_s / sqrt(k m); then it pulls, and
    # the stored 1/2 F_s dp just reaches the tensile yield: the mass swings elastically between
    # dmax - 2 dp and dmax forever, carrying +-F_s at the ends. The clipped law would fly free.
    m, v0, length, p = 100.0, 10.0, 1.0, 0.2
    design = one_mass(m, v0, [member("mount", length=length, p=p, energy_index=1.0, two_way=True)], gamma=1.25)
    fs, _, k = hand_tuning(1.0, length, p, p, 1.0, m, v0, 1.25)
    dp = p * length
    e0 = 0.5 * m * v0**2
    dmax = dp + (e0 - 0.5 * fs * dp) / fs
    result = run(design, t_end=1.0, two_way="prandtl")
    h = result.to_pandas()
    late = h[h["t_s"] > 0.5]
    assert late["x_body_m"].max() == pytest.approx(dmax, rel=1e-4)
    assert late["x_body_m"].min() == pytest.approx(dmax - 2 * dp, rel=1e-3)
    assert late["force_mount_N"].min() == pytest.approx(-fs, rel=1e-3)
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(fs / math.sqrt(k * m), rel=1e-3)


# -- balances -------------------------------------------------------------------------------------

def test_internal_forces_balance_momentum():
    # Every mass starts at V0, so without a barrier no member ever deforms; with two free masses,
    # one member between them and one to the barrier, the members between masses are internal:
    # the total momentum changes by the barrier's impulse alone. Velocity Verlet applies the mean of
    # the forces at both ends of a step, so P(t) = P(0) - trapezoid of the barrier force, to rounding.
    masses = [lms.Mass("body", "Body", 300.0), lms.Mass("engine", "Engine", 120.0)]
    members = [
        lms.Member("link", "Link", rear="body", front="engine", crush_length_m=0.3, p=0.3, q=0.6, s=1.4,
                   energy_index=0.3),
        lms.Member("mount", "Mount", rear="body", front="engine", crush_length_m=0.1, p=0.5, q=0.5, s=1.0,
                   energy_index=0.05, two_way=True),
        lms.Member("front", "Front", rear="engine", front="barrier", crush_length_m=0.6, p=0.2, q=0.4, s=1.5,
                   energy_index=0.6),
    ]
    design = lms.Design(masses=masses, members=members, v0_mps=12.0)
    for unloading in lms.UNLOADING:
        h = run(design, t_end=0.15, unloading=unloading).to_pandas()
        momentum = 300.0 * h["v_body_mps"] + 120.0 * h["v_engine_mps"]
        impulse = np.concatenate([[0.0], np.cumsum(0.5 * (h["barrier_force_N"].to_numpy()[1:]
                                                          + h["barrier_force_N"].to_numpy()[:-1]) * 1e-5)])
        assert np.abs(momentum - (momentum.iloc[0] - impulse)).max() < 1e-9 * momentum.iloc[0]
        assert h["barrier_force_N"].max() > 1e4  # the balance was tested under load
