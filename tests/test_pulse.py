"""Pulse metrics: J211 CFC filter, bias removal, and metrics against closed forms and crashmetrics."""
import logging
import math

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq
from scipy.signal import butter

import lms
from lms.crashtests import pulse
from lms.crashtests.read import NHTSA_10146, read_nhtsa
from lms.crashtests.pulse import (
    CFC_CLASSES, OLC_GRAVITY, STANDARD_GRAVITY, cfc_filter, channel_pulse, from_result, j211_coefficients,
    pulse_metrics, rear_seat_pulse, remove_bias, springback,
)

G = STANDARD_GRAVITY


@pytest.fixture(scope="module")
def camry():
    return read_nhtsa(NHTSA_10146)


@pytest.fixture(scope="module")
def body(camry):
    return rear_seat_pulse(camry)


# --- the J211 filter --------------------------------------------------------------------------------------

@pytest.mark.parametrize("fs", [10_000.0, 20_000.0])
@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_j211_section_is_scipys_butterworth_at_2_0775_cfc(cfc, fs):
    # J211-1 Appendix C's a0..b2 are the bilinear (pre-warped) 2-pole Butterworth at 2.0775 CFC
    b, a = j211_coefficients(cfc, 1.0 / fs)
    b_ref, a_ref = butter(2, 2.0775 * cfc, fs=fs)
    assert np.allclose(b, b_ref, rtol=1e-12, atol=0) and np.allclose(a, a_ref, rtol=1e-12, atol=0)


def sine_gain(cfc, fs, f):
    """Gain [dB] and phase [rad] of the filter on a 1 s sine, fitted on its middle half."""
    t = np.arange(0, 1.0, 1.0 / fs)
    out = cfc_filter(t, np.sin(2 * np.pi * f * t), cfc)
    mid = slice(t.size // 4, 3 * t.size // 4)
    basis = np.column_stack((np.sin(2 * np.pi * f * t[mid]), np.cos(2 * np.pi * f * t[mid])))
    s, c = np.linalg.lstsq(basis, out[mid], rcond=None)[0]
    return 20 * np.log10(math.hypot(s, c)), math.atan2(c, s)


@pytest.mark.parametrize("fs", [10_000.0, 100_000.0])
@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_sine_response_is_the_phaseless_4_pole_gain(cfc, fs):
    # forward-backward squares the 2-pole gain and cancels its phase:
    # |H(f)| = 1 / (1 + (tan(pi f T) / tan(pi 2.0775 CFC T))^4)
    for f in (cfc, 5 / 3 * cfc):
        expected = -20 * np.log10(1 + (math.tan(math.pi * f / fs) / math.tan(math.pi * 2.0775 * cfc / fs)) ** 4)
        gain, phase = sine_gain(cfc, fs, f)
        assert gain == pytest.approx(expected, abs=0.01)
        assert abs(phase) < 1e-3


@pytest.mark.parametrize("cfc, f_n", [(60, 100.0), (180, 300.0), (600, 1000.0), (1000, 1650.0)])
def test_minus_3_db_at_j211s_f_n(cfc, f_n):
    # J211's F_N (100, 300, 1000, 1650 Hz) is the -3 dB point; the filter's own is 5/3 CFC (1667 Hz for 1000).
    # Sampled fast enough (100 kHz) for the bilinear warping to vanish; at F_H = CFC the gain is -0.45 dB.
    gain_n, _ = sine_gain(cfc, 100_000.0, f_n)
    assert gain_n == pytest.approx(-3.0, abs=0.1)
    gain_h, _ = sine_gain(cfc, 100_000.0, cfc)
    assert -0.5 < gain_h < -0.4


def test_cfc60_at_10khz_on_nhtsa_rate():
    # the NHTSA channels: 10 kHz, CFC 60: -3.01 dB at 100 Hz
    gain, _ = sine_gain(60, 10_000.0, 100.0)
    assert gain == pytest.approx(-3.01, abs=0.02)


def test_ends_odd_reflection_keeps_a_straight_line():
    # 10 ms of odd reflection at each end: a ramp comes out unchanged up to the ends;
    # the bare record (pad 0, steady-state start) bends at both ends by tens of millis
    t = np.arange(0, 0.1 + 1e-9, 1e-4)
    ramp = 1.0 + 50.0 * t
    assert np.max(np.abs(cfc_filter(t, ramp, 60) - ramp)) < 1e-3
    assert np.max(np.abs(cfc_filter(t, ramp, 60, pad_s=0.0) - ramp)) > 0.05
    flat = np.full_like(t, 3.0)
    assert np.max(np.abs(cfc_filter(t, flat, 60) - 3.0)) < 1e-12


def test_filter_refuses_coarse_or_uneven_sampling():
    t = np.arange(0, 0.1, 1e-3)
    with pytest.raises(ValueError, match="too coarse for CFC 1000"):
        cfc_filter(t, np.sin(t), 1000)
    uneven = np.sort(np.random.default_rng(0).uniform(0, 1, 100))
    with pytest.raises(ValueError, match="uniformly sampled"):
        cfc_filter(uneven, uneven, 60)


def test_filter_against_crashmetrics_and_pyisomme(camry):
    import crashmetrics.signals
    import pyisomme

    s = camry.signal(93)
    t = s.index.to_numpy()
    x = remove_bias(t, s.to_numpy())
    ours = cfc_filter(t, x, 60)
    # crashmetrics: J211 Appendix C with 2.0775, 10 ms odd reflection: the same filter
    theirs = crashmetrics.signals.cfc_filter(t, x, 60)
    assert np.max(np.abs(ours - theirs)) < 1e-9
    # pyisomme's filter uses ISO 6487's design frequency (2.0833 CFC, its "SAE-J211-1" method too):
    # slightly wider, so within a tenth of a g on a 45 g channel
    logging.getLogger("pyisomme").setLevel(logging.ERROR)
    channel = pyisomme.Channel("10VEHC000000ACX0", pd.DataFrame({"x": x}, index=t), unit="g",
                               info=[("Sampling interval", 1e-4)])
    iso = channel.cfc("D", method="ISO-6487").get_data()
    assert np.max(np.abs(ours - iso)) < 0.1
    assert np.max(np.abs(iso)) == pytest.approx(np.max(np.abs(ours)), rel=1e-3)


# --- bias ---------------------------------------------------------------------------------------------------

def test_bias_is_the_mean_of_the_pre_zero_samples():
    t = np.arange(-0.05, 0.1, 1e-4)
    x = np.where(t < 0, 0.3, 5.0) + 0.01 * np.sin(400 * t)
    out = remove_bias(t, x)
    assert np.mean(out[t < 0]) == pytest.approx(0.0, abs=1e-12)
    assert out[-1] == pytest.approx(x[-1] - np.mean(x[t < 0]), abs=1e-12)
    window = remove_bias(t, x, window_s=(-0.02, -0.01))
    inside = (t >= -0.02) & (t < -0.01)
    assert np.mean(window[inside]) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="no sample in the bias window"):
        remove_bias(t, x, window_s=(0.5, 0.6))


# --- metrics against closed forms -------------------------------------------------------------------------

def _square_pulse(a):
    """A deceleration a [m/s^2] from t = 0 to 0.22 s at 10 kHz, the step's sample the mean of both sides."""
    t = np.arange(3001) * 1e-4
    decel = np.where(np.arange(3001) < 2200, a, 0.0)
    decel[2200] = a / 2
    return t, decel


def test_square_pulse_closed_forms():
    # A constant deceleration a = 100 m/s^2 from t = 0 to 0.22 s, V0 = 20 m/s, sampled at 10 kHz.
    # v = V0 - a t reaches zero at T = V0 / a = 0.2 s; the displacement is then largest,
    # C = V0 T / 2 = V0^2 / (2 a) = 2 m; after 0.22 s the vehicle moves back at a 0.02 = 2 m/s:
    # rebound 2 m/s, restitution 0.1, delta-V = V0 + 2 = 22 m/s. ESW = V0^2 / (2 g C) = a / g.
    # OLC: in free flight the occupant gains a t^2 / 2 on the vehicle: t1 = sqrt(2 * 0.065 / a).
    # From t1 it slows uniformly from V0 to v(t2) = V0 - a t2; its extra travel over the vehicle is
    # (a / 2) t1 (t2 - t1) = 0.235, so t2 - t1 = 0.235 t1 / 0.065 (using a t1^2 = 0.13) and
    # OLC = a t2 / (t2 - t1) = a (1 + 0.065 / 0.235) = a * 300 / 235; t2 = 0.166 s < T: still decelerating.
    # The sample on each step carries the mean of both sides, so the trapezoid rule integrates it exactly.
    a, v0 = 100.0, 20.0
    t, decel = _square_pulse(a)
    m = pulse_metrics(t, decel, v0, units="mps2")
    t1 = math.sqrt(2 * 0.065 / a)
    assert m.peak_g == pytest.approx(a / G, rel=1e-12) and m.peak_time_s == 0.0
    assert m.time_to_zero_velocity_s == pytest.approx(0.2, abs=1e-9)
    assert m.dynamic_crush_m == pytest.approx(2.0, abs=1e-9) and m.dynamic_crush_time_s == pytest.approx(0.2)
    assert m.rebound_mps == pytest.approx(2.0, abs=1e-9) and m.restitution == pytest.approx(0.1, abs=1e-10)
    assert m.delta_v_mps == pytest.approx(22.0, abs=1e-9)
    assert m.esw_g == pytest.approx(a / G, rel=1e-9)
    assert m.olc_t1_s == pytest.approx(t1, abs=1e-6)
    assert m.olc_t2_s == pytest.approx(t1 * (1 + 0.235 / 0.065), abs=1e-6)
    assert m.olc_g == pytest.approx(a * 300 / 235 / OLC_GRAVITY, rel=1e-5)
    # the same pulse in g gives the same metrics
    in_g = pulse_metrics(t, decel / G, v0, units="g")
    assert in_g.to_dict() == pytest.approx(m.to_dict(), rel=1e-12)


def test_springback_of_the_square_pulse_by_hand():
    # The square pulse above (a = 100 m/s^2 to 0.22 s, V0 = 20 m/s): deepest crush C = 2 m at 0.2 s; it
    # leaves at 2 m/s from 0.22 s, where x = 20 * 0.22 - 50 * 0.22^2 = 1.98 m, and the first sample at that
    # speed is the next (the one at 0.22 s carries a / 2): S = 1.98 - 2e-4 m (to the trapezoid's 2.5e-7 m
    # over the half-step). Against a residual crush R = 1.5 m: C - S = 0.0202 m before separation,
    # S - R = 0.4798 m after, S / R = 1.9798 / 1.5.
    a, v0 = 100.0, 20.0
    t, decel = _square_pulse(a)
    m = pulse_metrics(t, decel, v0, units="mps2")
    sb = springback(m, 1.5)
    assert sb.dynamic_crush_m == pytest.approx(2.0, abs=1e-9) and sb.separation_crush_m == pytest.approx(1.9798, abs=1e-6)
    assert sb.residual_crush_m == 1.5
    assert sb.before_separation_m == pytest.approx(0.0202, abs=1e-6)
    assert sb.after_separation_m == pytest.approx(0.4798, abs=1e-6)
    assert sb.separation_over_residual == pytest.approx(1.9798 / 1.5, abs=1e-6)
    assert sb.to_dict()["after_separation_m"] == sb.after_separation_m
    # a residual above the separation crush springs back before it: a negative part after
    assert springback(m, 1.99).after_separation_m == pytest.approx(1.9798 - 1.99, abs=1e-6)
    for bad, says in ((0.0, "residual_crush_m = 0.0: expected a positive"), (float("nan"), "residual_crush_m = nan"),
                      (True, "residual_crush_m = True: expected a positive"),
                      (2.5, "residual_crush_m = 2.5: expected at most the pulse's dynamic crush, 2 m")):
        with pytest.raises(ValueError, match=says):
            springback(m, bad)
    # cut at 0.21 s the pulse is still slowing the car back at its last sample: no separation to split at
    cut = pulse_metrics(t[:2101], decel[:2101], v0, units="mps2")
    assert cut.separation_time_s is None
    with pytest.raises(ValueError, match="has not separated within the record"):
        springback(cut, 1.5)


def test_springback_of_test_10146(camry, body):
    # its damage profile averages 0.456 m; its body separates at 0.663 m, 45 % above it
    m = pulse_metrics(body.index.to_numpy(), body.to_numpy(), camry.impact_speed_mps)
    sb = springback(m, camry.vehicle.residual_crush_average_m)
    assert sb.before_separation_m == pytest.approx(0.0833, abs=1e-4)
    assert sb.after_separation_m == pytest.approx(0.2070, abs=1e-4)
    assert sb.separation_over_residual == pytest.approx(1.454, abs=1e-3)


def half_sine(v0, T, dv):
    """Closed forms of a half-sine deceleration A sin(pi t / T), 0 <= t <= T, of velocity change dv."""
    A = math.pi * dv / (2 * T)

    def v(t):
        return v0 - A * T / math.pi * (1 - math.cos(math.pi * t / T)) if t <= T else v0 - dv

    def x(t):
        if t <= T:
            return v0 * t - A * T / math.pi * (t - T / math.pi * math.sin(math.pi * t / T))
        return x(T) + (v0 - dv) * (t - T)

    return A, v, x


def test_half_sine_pulse_closed_forms():
    # a(t) = A sin(pi t / T) for 0 <= t <= T = 0.1 s, with delta-V = 2 A T / pi = 1.15 V0, V0 = 15.6 m/s:
    # v(t) = V0 - (A T / pi)(1 - cos(pi t / T)), x(t) = V0 t - (A T / pi)(t - (T / pi) sin(pi t / T)).
    # Peak A at T / 2. v = 0 at t0 = (T / pi) arccos(1 - pi V0 / (A T)); crush C = x(t0);
    # rebound = delta-V - V0 = 0.15 V0; ESW = V0^2 / (2 g C).
    # OLC: t1 solves V0 t - x(t) = 0.065, t2 solves (V0 + v(t)) / 2 (t - t1) - (x(t) - x(t1)) = 0.235,
    # both on these closed forms (brentq, not the samples); OLC = (V0 - v(t2)) / (t2 - t1).
    v0, T = 15.6, 0.1
    dv = 1.15 * v0
    A, v, x = half_sine(v0, T, dv)
    t = np.arange(3001) * 1e-4
    decel = np.where(t <= T, A * np.sin(np.pi * np.clip(t, 0, T) / T), 0.0)
    m = pulse_metrics(t, decel / G, v0)

    t0 = T / math.pi * math.acos(1 - math.pi * v0 / (A * T))
    crush = x(t0)
    t1 = brentq(lambda s: v0 * s - x(s) - 0.065, 1e-9, T)
    t2 = brentq(lambda s: 0.5 * (v0 + v(s)) * (s - t1) - (x(s) - x(t1)) - 0.235, t1 + 1e-9, 0.3)
    olc = (v0 - v(t2)) / (t2 - t1) / OLC_GRAVITY

    assert m.peak_g == pytest.approx(A / G, rel=1e-9) and m.peak_time_s == pytest.approx(T / 2, abs=1e-9)
    assert m.delta_v_mps == pytest.approx(dv, abs=1e-4)
    assert m.rebound_mps == pytest.approx(0.15 * v0, abs=1e-4)
    assert m.restitution == pytest.approx(0.15, abs=1e-5)
    assert m.time_to_zero_velocity_s == pytest.approx(t0, abs=1e-6)
    assert m.dynamic_crush_m == pytest.approx(crush, abs=1e-5)
    assert m.esw_g == pytest.approx(v0 ** 2 / (2 * G * crush), rel=1e-5)
    assert m.olc_t1_s == pytest.approx(t1, abs=1e-6) and m.olc_t2_s == pytest.approx(t2, abs=1e-6)
    assert m.olc_g == pytest.approx(olc, rel=1e-4)


def test_short_record_has_no_olc():
    # 20 ms of 10 g: the occupant's free flight (65 mm) is not over
    t = np.arange(201) * 1e-4
    m = pulse_metrics(t, np.full(201, 10.0), 15.0)
    assert m.olc_g is None and m.olc_t1_s is None and m.time_to_zero_velocity_s is None


def test_metrics_reject_bad_input():
    t = np.arange(10) * 1e-3
    with pytest.raises(ValueError, match="units"):
        pulse_metrics(t, t, 10.0, units="ft/s2")
    with pytest.raises(ValueError, match="v0_mps"):
        pulse_metrics(t, t, -1.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        pulse_metrics(t[::-1], t, 10.0)
    with pytest.raises(ValueError, match="finite"):
        pulse_metrics(t, np.full(10, np.nan), 10.0)
    with pytest.raises(TypeError):
        pulse_metrics(t, t, 10.0, gravity=9.8)


def test_to_dict_summary_and_to_pandas():
    t = np.arange(3001) * 1e-4
    m = pulse_metrics(t, np.where(t < 0.1, 20.0, 0.0), 15.0)
    d = m.to_dict()
    assert "_history" not in d and d["v0_mps"] == 15.0
    frame = pd.concat([m.summary("a"), m.summary("b")])
    assert list(frame.index) == ["a", "b"] and list(frame.columns) == list(d)
    assert list(m.to_pandas().columns) == ["t_s", "decel_g", "velocity_mps", "displacement_m"]


# --- NHTSA test 10146 against an independent implementation ----------------------------------------------

def test_rear_seat_pulse_is_the_mean_of_both_crossmembers(camry, body):
    t = body.index.to_numpy()
    manual = [cfc_filter(t, camry.signal(c).to_numpy() - camry.signal(c)[t < 0].mean(), 60) for c in (93, 94)]
    assert np.max(np.abs(body.to_numpy() + np.mean(manual, axis=0))) < 1e-12
    assert body.attrs["curves"] == (93, 94) and body.attrs["cfc"] == 60 and body.name == "decel_g"


def test_nhtsa_10146_metrics(camry, body):
    m = pulse_metrics(body.index.to_numpy(), body.to_numpy(), camry.impact_speed_mps)
    assert m.peak_g == pytest.approx(40.94, abs=0.01) and m.peak_time_s == pytest.approx(0.0631, abs=1e-9)
    assert m.delta_v_mps == pytest.approx(18.46, abs=0.01)
    assert m.time_to_zero_velocity_s == pytest.approx(0.07396, abs=1e-5)
    assert m.dynamic_crush_m == pytest.approx(0.746, abs=0.001)
    assert m.rebound_mps == pytest.approx(2.606, abs=0.001) and m.restitution == pytest.approx(0.1643, abs=1e-4)
    assert m.olc_g == pytest.approx(29.41, abs=0.01)
    assert m.olc_t1_s == pytest.approx(0.03608, abs=1e-5) and m.olc_t2_s == pytest.approx(0.09962, abs=1e-5)
    assert m.esw_g == pytest.approx(17.19, abs=0.01)
    engine = channel_pulse(camry, "TOP OF ENGINE X")
    assert engine.max() == pytest.approx(106.9, abs=0.1) and engine.idxmax() == pytest.approx(0.029, abs=1e-9)


def test_nhtsa_10146_against_crashmetrics(camry):
    # crashmetrics (PyPI) conditions and integrates on its own: bias here by numpy, its own CFC filter,
    # its pulse_summary and olc (Euro NCAP, g = 9.81) on the vehicle acceleration in m/s^2 (negative decelerating)
    import crashmetrics.pulse
    import crashmetrics.signals

    t = camry.data.index.to_numpy()
    accel = np.mean([crashmetrics.signals.cfc_filter(t, camry.data[c] - camry.data[c][t < 0].mean(), 60)
                     for c in (93, 94)], axis=0)
    keep = t >= 0
    v0 = camry.impact_speed_mps
    summary = crashmetrics.pulse.pulse_summary(t[keep], accel[keep] * G, v0)
    olc = crashmetrics.pulse.olc(t[keep], accel[keep] * G, v0)
    body = rear_seat_pulse(camry)
    m = pulse_metrics(body.index.to_numpy(), body.to_numpy(), v0)
    assert m.peak_g == pytest.approx(summary.peak_deceleration / G, rel=0.01)
    assert m.time_to_zero_velocity_s == pytest.approx(summary.time_to_zero_velocity, abs=0.5e-3)
    assert m.dynamic_crush_m == pytest.approx(summary.max_displacement, abs=0.005)
    assert m.olc_g == pytest.approx(olc.value, abs=0.5)
    assert m.olc_t1_s == pytest.approx(olc.t1, abs=1e-4) and m.olc_t2_s == pytest.approx(olc.t2, abs=1e-4)
    assert m.rebound_mps == pytest.approx(summary.rebound_velocity, abs=0.01)
    assert m.delta_v_mps == pytest.approx(v0 + summary.rebound_velocity, abs=0.01)


# --- simulated pulses go through the same function ---------------------------------------------------------

@pytest.fixture(scope="module")
def simulated():
    return lms.simulate(lms.load_dataset().design("normal"))


def test_from_result_matches_the_simulation(simulated):
    m = from_result(simulated)
    h = simulated.to_pandas()
    assert m.v0_mps == simulated.design.v0_mps
    # the history keeps every 10th step; the result's summary looks at every step
    assert m.peak_g == pytest.approx(simulated.peak_body_decel_g, rel=5e-3)
    assert m.time_to_zero_velocity_s == pytest.approx(simulated.body_stop_s, abs=1e-4)
    assert m.rebound_mps == pytest.approx(simulated.masses.loc["body", "rebound_mps"], abs=1e-3)
    # our trapezoid integral of the body deceleration against the kernel's own velocity and position
    assert np.max(np.abs(m.to_pandas()["velocity_mps"].to_numpy() - h["v_body_mps"].to_numpy())) < 1e-3
    assert m.dynamic_crush_m == pytest.approx(h["x_body_m"].max(), abs=1e-4)
    direct = pulse_metrics(h["t_s"], -h["a_body_mps2"] / G, simulated.design.v0_mps)
    assert direct.to_dict() == pytest.approx(m.to_dict(), rel=1e-12)


def test_cfc_filter_of_several_records_filters_each_alone():
    t = np.arange(2000) * 1e-4
    rows = np.stack([np.sin(2 * np.pi * 40 * t), np.where(t > 0.05, 30.0, 0.0) + np.cos(2 * np.pi * 400 * t), t * 7])
    both = cfc_filter(t, rows, 60)
    assert both.shape == rows.shape
    for row, filtered in zip(rows, both):
        np.testing.assert_array_equal(filtered, cfc_filter(t, row, 60))
    with pytest.raises(ValueError, match="one length"):
        cfc_filter(t[:-1], rows, 60)


def test_from_result_filters_like_a_test_channel_when_asked(simulated):
    from lms.crashtests import fit

    h = simulated.to_pandas()
    filtered = from_result(simulated, cfc=60)
    expected = pulse_metrics(h["t_s"], pulse.filtered_decel(h["t_s"], h["a_body_mps2"], 60), simulated.design.v0_mps)
    assert filtered.peak_g == pytest.approx(expected.peak_g, rel=1e-12)
    assert filtered.olc_g == pytest.approx(expected.olc_g, rel=1e-12)
    # CFC 60 smooths the simulated ripple: a lower peak than the raw record's
    assert filtered.peak_g < from_result(simulated).peak_g
