"""The explorer headless: readouts equal lms, reset, rejected values, export round trip."""
import numpy as np
import pandas as pd
import pytest

import lms
from lms.views.explorer import Explorer


@pytest.fixture
def explorer():
    return Explorer()


def expected(design, options):
    return lms.simulate(design, options)


def test_readouts_equal_lms(explorer, dataset):
    explorer.lambdas["front_frame"].value = 0.6
    explorer.masses["engine"].value = 200.0
    explorer.v0.value = 12.0
    explorer.bottoming.value = "hold"
    design = dataset.design("normal", v0_mps=12.0).with_member("front_frame", energy_index=0.6).with_mass(
        "engine", mass_kg=200.0)
    result = expected(design, lms.Options(bottoming="hold"))
    values = explorer.readout_values()
    assert values["peak_body_decel_g"] == result.peak_body_decel_g
    assert values["front_share"] == result.front_share
    assert values["energy_closure_error"] == result.energy_closure_error
    assert values["rebound_mps"] == result.masses.loc["body", "rebound_mps"]
    assert f"{result.peak_body_decel_g:.2f}</span> g" in explorer.readouts["peak"].value
    assert f"{100 * result.front_share:.1f}</span> %" in explorer.readouts["front_share"].value
    assert explorer.svg().startswith("<?xml") and "<svg" in explorer.svg()  # vector plots


def test_mode_switch_keeps_each_modes_lambdas(explorer, dataset):
    explorer.lambdas["torque_box"].value = 0.3
    explorer.mode.value = "reversed"
    assert explorer.lambdas["torque_box"].value == dataset.energy_indices["reversed"]["torque_box"]
    assert explorer.result.design.mode == "reversed"
    assert explorer.readout_values()["peak_body_decel_g"] == expected(dataset.design("reversed"), lms.Options()).peak_body_decel_g
    explorer.mode.value = "normal"
    assert explorer.lambdas["torque_box"].value == 0.3


def test_reset_restores_the_dataset(explorer, dataset):
    paper = explorer.readout_values()
    explorer.lambdas["sheet_metal"].value = 0.9
    explorer.gamma.value = 1.3
    explorer.masses["body"].value = 900.0
    explorer.unloading.value = "elastic"
    assert explorer.readout_values() != paper
    explorer.reset_button.click()
    assert explorer.readout_values() == paper
    assert explorer.lambdas["sheet_metal"].value == 0.25 and explorer.masses["body"].value == 750.0
    assert explorer.unloading.value == lms.Options().unloading


def test_rejected_value_warns_and_keeps_the_last_result(explorer):
    good = explorer.result
    explorer.masses["engine"].value = 0.0
    assert explorer.result is good
    assert "Rejected" in explorer.status.value and "mass_kg = 0.0" in explorer.status.value
    explorer.masses["engine"].value = 170.0
    assert explorer.result is not good and "Rejected" not in explorer.status.value
    # the paper's car rests on zone 4: the status says so
    assert all(w in explorer.status.value for w in explorer.result.warnings) and explorer.result.warnings
    explorer.lambdas["radiator"].value = 0.0  # a member with no crush force is crushed through: still said
    assert "Radiator crushed to 8." in explorer.status.value
    assert "absorbed beyond the crush lengths" in explorer.readouts["beyond"].value


def test_lambda_sum_far_above_one_is_flagged(explorer):
    for control in explorer.lambdas.values():
        control.value = 0.5
    assert "far above 1" in explorer.status.value and "4.000" in explorer.status.value
    assert explorer.result.members["lambda"].sum() == pytest.approx(4.0)


def test_export_round_trips_through_the_loader(explorer, tmp_path):
    explorer.lambdas["front_frame"].value = 0.55
    explorer.masses["suspension"].value = 80.0
    explorer.v0.value = 15.0
    explorer.export_folder.value = str(tmp_path / "mine")
    explorer.export_dataset_button.click()
    assert "wrote" in explorer.status.value
    loaded = lms.load_dataset(tmp_path / "mine")
    design = loaded.design("normal")
    assert design.member("front_frame").energy_index == 0.55
    assert design.mass("suspension").mass_kg == 80.0 and design.v0_mps == 15.0
    again = lms.simulate(design, explorer.options())
    assert again.peak_body_decel_g == explorer.readout_values()["peak_body_decel_g"]
    assert loaded.design("reversed").member("front_frame").energy_index == 0.025
    explorer.export_history_button.click()
    history = pd.read_csv(tmp_path / "mine" / "history-normal.csv")
    assert np.allclose(history["v_body_mps"], explorer.result.to_pandas()["v_body_mps"])


def test_plots_are_one_vector_document_with_the_moving_data(explorer):
    import re

    svg = explorer.svg()
    assert "<image" not in svg  # no bitmap anywhere
    moving = svg[svg.index('<g id="lms-moving">'):]
    assert moving.count("<path") == 1 + 8 + 11 + 1  # deceleration, 8 crush lines, 11 energy lines, E0
    assert moving.count("<rect") == 16 + 4  # the bars, and the 4 axes' clip rectangles
    # the peak marker sits where the peak is, in the figure's own coordinates
    (acc, _), _ = explorer._axes
    x, y = acc.transData.transform((explorer.result.peak_time_s * 1000, explorer.result.peak_body_decel_g))
    cx, cy = map(float, re.search(r'<circle cx="([-\d.]+)" cy="([-\d.]+)"', moving).groups())
    assert (cx, cy) == pytest.approx((x, explorer._figure.bbox.height - y), abs=0.01)


def test_axes_are_drawn_once_per_set_of_limits(explorer):
    static = dict(explorer._frames._static)
    explorer.lambdas["front_frame"].value = 0.46  # a small change: same limits, the cached axes
    assert explorer._frames._static == static
    explorer.lambdas["front_frame"].value = 0.45
    assert explorer.svg().count("<svg") == 1


def test_one_title():
    import nbformat

    from lms.views.explorer import Explorer

    nb = nbformat.read(lms.PAPER_DATASET.parent.parent / "notebooks" / "explorer.ipynb", as_version=4)
    headings = [line for c in nb.cells if c.cell_type == "markdown" for line in c.source.splitlines()
                if line.startswith("#")]
    assert headings == ["# lms explorer"]

    import ipywidgets

    def texts(widget):  # the HTML the widget shows
        out = [widget.value] if isinstance(widget, ipywidgets.HTML) else []
        for child in getattr(widget, "children", ()):
            out += texts(child)
        return out
    assert not [t for t in texts(Explorer().widget) if "<h" in t or "explorer" in t.lower()]


def test_a_crash_tests_body_pulse_overlays_the_deceleration_panel():
    from lms.crashtests.read import NHTSA_10146, read_nhtsa
    from lms.crashtests.pulse import filtered_decel
    from lms.crashtests.pulse import rear_seat_pulse

    pulse = rear_seat_pulse(read_nhtsa(NHTSA_10146))
    plain, overlaid = Explorer(), Explorer(test=NHTSA_10146)
    measured, filtered = overlaid._test_lines
    after = pulse.index >= 0
    np.testing.assert_array_equal(measured.get_xdata(), pulse.index[after] * 1000)
    np.testing.assert_array_equal(measured.get_ydata(), pulse[after])
    h = overlaid.result.to_pandas()
    np.testing.assert_array_equal(filtered.get_ydata(), filtered_decel(h["t_s"], h["a_body_mps2"]))
    assert "test 10146, CFC 60" in overlaid.svg() and "test 10146" not in plain.svg()
    (acc, _), _ = overlaid._axes
    assert acc.get_ylim()[1] >= pulse.max()  # the test's 41 g peak is on the panel
    moving = lambda svg: svg[svg.index('<g id="lms-moving">'):].count("<path")  # noqa: E731
    assert moving(overlaid.svg()) == moving(plain.svg()) + 1  # the filtered simulation moves with the controls
    before = filtered.get_ydata().copy()
    overlaid.lambdas["front_frame"].value = 0.6
    assert not np.array_equal(filtered.get_ydata(), before)
    np.testing.assert_array_equal(measured.get_ydata(), pulse[after])  # the measurement stays
    plain.overlay_test(pulse.rename("my test"))  # a pulse of one's own, after the fact
    assert "my test, CFC 60" in plain.svg()
