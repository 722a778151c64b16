"""Spring tuning against the worked values of the model notes (gamma = 1)."""
import pytest

import lms

# member: (F_s [N], k [N/m]) per mode, as worked by hand from eqs. 21-22
WORKED = {
    "normal": {
        "torque_box": (65062, 8.675e6), "front_frame": (84526, 3.545e5), "drive_line": (461, 6149),
        "sheet_metal": (13901, 9.267e4), "firewall": (392, 784), "radiator": (26727, 2.430e5),
        "engine_mount": (1782, 1.620e4), "transmission_mount": (134247, 2.486e6),
    },
    "reversed": {
        "torque_box": (80770, 3.387e5), "front_frame": (8133, 1.084e6), "drive_line": (461, 6149),
        "sheet_metal": (27801, 1.853e5), "firewall": (392, 784), "radiator": (17818, 1.620e5),
        "engine_mount": (1782, 1.620e4), "transmission_mount": (67123, 1.243e6),
    },
}


@pytest.mark.parametrize("mode", ["normal", "reversed"])
def test_tuning_matches_worked_values(dataset, mode):
    frame = lms.tune(dataset.design(mode)).to_pandas()
    for member, (fs, k) in WORKED[mode].items():
        # the worked values are rounded to 4-5 significant digits
        assert frame.loc[member, "steady_force_N"] == pytest.approx(fs, rel=1e-3, abs=0.6)
        assert frame.loc[member, "stiffness_N_per_m"] == pytest.approx(k, rel=1e-3, abs=0.6)


@pytest.mark.parametrize("mode", ["normal", "reversed"])
def test_capacity_is_area_under_envelope(dataset, mode):
    """Eq. 19: the envelope's area up to L equals lambda E."""
    design = dataset.design(mode)
    tuning = lms.tune(design)
    for j, m in enumerate(design.members):
        fp, fs = tuning.peak_force_n[j], tuning.steady_force_n[j]
        dp, ds, length = m.p * m.crush_length_m, m.q * m.crush_length_m, m.crush_length_m
        area = 0.5 * fp * dp + 0.5 * (fp + fs) * (ds - dp) + fs * (length - ds)
        assert area == pytest.approx(m.energy_index * design.initial_energy_j, rel=1e-12)
        assert tuning.capacity_j[j] == pytest.approx(area, rel=1e-12)


def test_gamma_and_speed_scale_the_forces(dataset):
    base = lms.tune(dataset.design("normal")).steady_force_n
    scaled = lms.tune(dataset.design("normal", gamma=0.5, v0_mps=28.0)).steady_force_n
    assert scaled == pytest.approx(base * 0.5 * 4.0, rel=1e-12)
