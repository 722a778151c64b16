"""The speed baseline (benchmarks/baseline.py) integrates the same model as the kernel.

Speed ratios are claimed against it, so it must be the model, not a simpler one: its peak body
deceleration agrees with the kernel's in the continuous readings, where RK45 resolves the pulse.
"""
import sys
from pathlib import Path

import pytest

import lms

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from baseline import simulate_baseline  # noqa: E402


@pytest.mark.parametrize("unloading,bottoming,two_way,mode", [
    ("elastic", "elastic", "prandtl", "normal"),
    ("paper-sign", "stiff", "clipped", "normal"),
    ("elastic", "hold", "prandtl", "reversed"),
])
def test_baseline_is_the_same_model(dataset, unloading, bottoming, two_way, mode):
    options = lms.Options(unloading=unloading, bottoming=bottoming, two_way=two_way)
    design = dataset.design(mode)
    peak, calls, seconds = simulate_baseline(design, options)
    kernel = lms.simulate(design, options).peak_body_decel_g
    assert calls > 1000 and seconds > 0.0
    assert peak == pytest.approx(kernel, rel=1e-3)
