"""Cases a reviewer can check by hand: one mass against the barrier."""
import math

import numpy as np
import pytest

import lms


def one_mass(mass_kg, v0, *, length, p, q=None, s=1.0, energy_index, clearance=0.0, extra_mass=None, gamma=1.0):
    masses = [lms.Mass("body", "Body", mass_kg)]
    if extra_mass is not None:  # a mass held at the barrier, booked as contact loss
        masses.append(lms.Mass("bumper", "Bumper", extra_mass, at_barrier=True))
    member = lms.Member("crusher", "Crusher", rear="body", front="barrier", crush_length_m=length, p=p,
                        q=p if q is None else q, s=s, energy_index=energy_index, clearance_m=clearance)
    return lms.Design(masses=masses, members=[member], v0_mps=v0, gamma=gamma)


@pytest.mark.parametrize("unloading", lms.UNLOADING)
def test_linear_spring(unloading):
    # p = s = 1: F = k d up to L, k = gamma lambda m V0^2 / L^2 by eqs. 21-22. gamma = 2 and
    # lambda = 1 put the largest crush, L / sqrt(gamma lambda), short of L: the member stays in Z1,
    # elastic and reversible under every unloading option.
    m, v0, length, lam, gamma = 100.0, 10.0, 5.0, 1.0, 2.0
    k = gamma * lam * m * v0**2 / length**2
    omega = math.sqrt(k / m)
    design = one_mass(m, v0, length=length, p=1.0, energy_index=lam, gamma=gamma)
    assert lms.tune(design).stiffness_npm[0] == pytest.approx(k, rel=1e-12)
    t_end = 1.2 * math.pi / omega
    result = lms.simulate(design, lms.Options(unloading=unloading, dt_s=1e-5, t_end_s=t_end, record_every=1))
    h = result.history
    i = h["x_body_m"].idxmax()
    assert h["x_body_m"].max() == pytest.approx(v0 / omega, rel=1e-6)
    assert h["x_body_m"].max() < length
    assert h.loc[i, "t_s"] == pytest.approx(0.5 * math.pi / omega, abs=2e-5)
    # the spring lets go at t = pi/omega with the speed it hit with, reversed
    assert result.masses.loc["body", "v_end_mps"] == pytest.approx(-v0, rel=1e-6)
    assert result.masses.loc["body", "rebound_mps"] == pytest.approx(v0, rel=1e-6)
    assert result.body_stop_s == pytest.approx(0.5 * math.pi / omega, rel=1e-5)


def test_constant_force_crusher():
    # p tiny, s = 1: F = F_s almost at once; stop distance m V0^2 / (2F) + dp / 2, stop time ~ m V0 / F.
    # gamma = 1.25 sizes the crusher to stop the mass at 0.8 L, short of bottoming.
    m, v0, length, lam, p, gamma = 500.0, 12.0, 2.0, 1.0, 1e-5, 1.25
    force = gamma * lam * m * v0**2 / (length * (2.0 - p))
    design = one_mass(m, v0, length=length, p=p, energy_index=lam, gamma=gamma)
    assert lms.tune(design).steady_force_n[0] == pytest.approx(force, rel=1e-12)
    dt = 1e-5
    result = lms.simulate(design, lms.Options(dt_s=dt, t_end_s=0.5, record_every=1))
    stop_distance = m * v0**2 / (2 * force) + 0.5 * p * length
    # The whole elastic ramp (dp = 2e-5 m) falls inside the first contact step, so a fixed-step
    # integrator sees the force switch on somewhere within that step: up to V0 dt of extra travel
    # and dt of extra time, and nothing more.
    assert result.history["x_body_m"].max() == pytest.approx(stop_distance, abs=v0 * dt)
    assert result.body_stop_s == pytest.approx(m * v0 / force + p * length / v0, abs=dt)
    assert result.peak_body_decel_g == pytest.approx(force / m / 9.80665, rel=1e-9)


def test_clearance_delays_contact():
    m, v0, clearance = 100.0, 10.0, 0.05
    design = one_mass(m, v0, length=1.0, p=0.5, energy_index=0.1, clearance=clearance)
    dt = 1e-5
    result = lms.simulate(design, lms.Options(dt_s=dt, t_end_s=0.02, record_every=1))
    h = result.history
    first = h.loc[h["force_crusher_N"] > 0, "t_s"].iloc[0]
    assert clearance / v0 <= first <= clearance / v0 + dt
    before = h[h["t_s"] < clearance / v0]
    assert np.all(before["v_body_mps"] == v0)


def test_mass_at_barrier_is_contact_loss():
    design = one_mass(100.0, 10.0, length=1.0, p=0.5, energy_index=0.1, extra_mass=20.0)
    result = lms.simulate(design, lms.Options(t_end_s=0.01))
    assert result.contact_loss_j == pytest.approx(0.5 * 20.0 * 100.0)
    assert result.e0_j == pytest.approx(0.5 * 120.0 * 100.0)
    assert np.all(result.history["x_bumper_m"] == 0.0)
    assert np.allclose(result.history["contact_loss_J"], 1000.0, rtol=1e-12)
