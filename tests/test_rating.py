"""ISO/TS 18571 rating through objective-rating-metrics: identical, scaled, offset and shifted curves."""
import numpy as np
import pytest

from lms.crashtests.read import NHTSA_10146, read_nhtsa
from lms.crashtests.pulse import channel_pulse
from lms.crashtests.rating import RATING_DT_S, grade, iso18571

T = np.arange(1501) * RATING_DT_S  # 0 to 0.15 s at 10 kHz: N = 1501 samples
M = 30.0


def pulse(t, start=0.02, width=0.08, peak=M):
    u = (np.asarray(t) - start) / width
    return np.where((u >= 0) & (u <= 1), peak * np.sin(np.pi * np.clip(u, 0, 1)), 0.0)


def test_identical_curves_rate_one_excellent():
    r = iso18571(T, pulse(T), pulse(T))
    assert (r.corridor, r.phase, r.magnitude, r.slope, r.overall) == (1.0, 1.0, 1.0, 1.0, 1.0)
    assert r.grade == "excellent"
    assert (r.t_start_s, r.t_end_s, r.n_samples) == (0.0, pytest.approx(0.15), 1501)


def test_scaled_curve_loses_magnitude_and_slope_not_phase():
    # 1.2 x the reference: correlation is blind to scale, so no time shift (phase 1);
    # the slope error is |1.2 y' - y'| / |y'| = 0.2 exactly, so slope = (2 - 0.2) / 2 = 0.9
    r = iso18571(T, pulse(T), 1.2 * pulse(T))
    assert r.phase == 1.0
    assert r.slope == pytest.approx(0.9, abs=1e-9)
    assert 0.5 < r.magnitude < 0.99 and 0.5 < r.corridor < 0.99
    assert r.overall == pytest.approx(0.4 * r.corridor + 0.2 * (r.phase + r.magnitude + r.slope), abs=1e-12)
    assert r.overall < 0.94 and r.grade == "good"


def test_offset_curve_corridor_by_hand():
    # a constant offset of 0.2 M puts every sample between the inner (0.05 M) and outer (0.5 M)
    # corridor: each scores ((0.5 - 0.2) / (0.5 - 0.05))^2 = 4/9, and so does their mean.
    # An offset changes neither the correlation (phase 1) nor the slopes (slope 1).
    r = iso18571(T, pulse(T), pulse(T) + 0.2 * M)
    assert r.corridor == pytest.approx(4 / 9, abs=1e-9)
    assert r.phase == 1.0 and r.slope == pytest.approx(1.0, abs=1e-9)


def test_shifted_curve_loses_phase_by_hand():
    # 5 ms late = 50 samples; the largest allowed shift is 20 % of N = 300.2 samples,
    # so phase = (300.2 - 50) / 300.2; once shifted back the curves coincide (magnitude, slope 1)
    r = iso18571(T, pulse(T), pulse(T, start=0.025))
    assert r.phase == pytest.approx((300.2 - 50) / 300.2, abs=1e-9)
    assert r.magnitude == pytest.approx(1.0, abs=1e-9) and r.slope == pytest.approx(1.0, abs=1e-9)
    assert r.corridor < 1.0


def test_common_time_base_and_interval():
    # a simulation at 20 kHz over 0..0.12 s rated against the 10 kHz reference over 0..0.15 s:
    # both interpolated on the overlap, 0..0.12 s at 10 kHz
    t_sim = np.arange(2401) * 0.5e-4
    r = iso18571(T, pulse(T), pulse(t_sim), comparison_t_s=t_sim)
    assert (r.t_start_s, r.n_samples) == (0.0, 1201) and r.t_end_s == pytest.approx(0.12)
    assert r.overall == pytest.approx(1.0, abs=1e-9)
    narrowed = iso18571(T, pulse(T), pulse(T), t_start_s=0.01, t_end_s=0.11)
    assert narrowed.n_samples == 1001 and narrowed.t_start_s == pytest.approx(0.01)
    with pytest.raises(ValueError, match="outside the span"):
        iso18571(T, pulse(T), pulse(t_sim), comparison_t_s=t_sim, t_end_s=0.14)
    with pytest.raises(ValueError, match="constant"):
        iso18571(T, np.zeros_like(T), pulse(T))


def test_grades():
    assert [grade(x) for x in (1.0, 0.941, 0.94, 0.81, 0.8, 0.59, 0.58, 0.0)] == [
        "excellent", "excellent", "good", "good", "fair", "fair", "poor", "poor"]
    with pytest.raises(ValueError):
        grade(1.5)


def test_left_and_right_crossmember_of_test_10146_agree():
    # two sensors on one rear-seat crossmember see nearly one pulse (CFC 60, 0..150 ms)
    camry = read_nhtsa(NHTSA_10146)
    left, right = channel_pulse(camry, 93), channel_pulse(camry, 94)
    t = left.index.to_numpy()
    r = iso18571(t, left.to_numpy(), right.to_numpy(), t_start_s=0.0, t_end_s=0.15)
    assert r.n_samples == 1501
    assert r.overall == pytest.approx(0.927, abs=0.005) and r.grade == "good"
    assert r.phase == 1.0 and r.corridor > 0.95
