"""The compiled kernel against the independent solve_ivp path."""
import numpy as np
import pytest

import lms
from lms.reference import simulate_reference


@pytest.mark.parametrize("mode", ["normal", "reversed"])
@pytest.mark.parametrize("unloading,bottoming", [("elastic", "elastic"), ("paper-sign", "stiff"), ("rigid", "hold")])
def test_kernel_matches_solve_ivp(dataset, mode, unloading, bottoming):
    if (mode, unloading) == ("normal", "rigid"):
        pytest.skip("rigid unloading chatters in normal mode; RK45 needs ~3e6 evaluations (minutes) there")
    design = dataset.design(mode)
    options = lms.Options(unloading=unloading, bottoming=bottoming)
    ref = simulate_reference(design, options)
    kern = lms.simulate(design, options).history  # sampled every 10 steps, like ref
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
