"""Figures a reader can trust: a colour-blind-safe palette, legends off the data, every mark explained."""
import itertools

import matplotlib.colors as mcolors
import matplotlib.figure
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.legend import Legend
from matplotlib.patches import Rectangle
from matplotlib.text import Text

import lms
from lms.views import palette, plots
from lms.studies import study

# Machado, Oliveira & Fernandes (2009), full-severity simulation matrices (linear RGB)
CVD = {
    "normal vision": np.eye(3),
    "protanopia": np.array([[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216],
                            [-0.003882, -0.048116, 1.051998]]),
    "deuteranopia": np.array([[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413],
                              [-0.011820, 0.042940, 0.968881]]),
    "tritanopia": np.array([[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602],
                            [0.004733, 0.691367, 0.303900]]),
}


def _lab(hex_color, matrix):
    srgb = np.array(mcolors.to_rgb(hex_color))
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    linear = np.clip(matrix @ linear, 0, 1)
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]) @ linear
    xyz /= np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _closest(colors):
    """Smallest CIE76 distance between two of `colors`, under each kind of vision: {vision: (dE, pair)}."""
    out = {}
    for vision, matrix in CVD.items():
        out[vision] = min((float(np.linalg.norm(_lab(a, matrix) - _lab(b, matrix))), (na, nb))
                          for (na, a), (nb, b) in itertools.combinations(colors.items(), 2))
    return out


# ~10 is "clearly different at a glance" in CIE76. The palette before had the radiator and the
# beyond-length layer in one colour (0), drive-line and engine mount 3.7 apart under deuteranopia,
# contact loss and engine mount 9.3 apart.
MIN_DELTA_E = 10.0


def test_members_are_told_apart_under_every_colour_vision():
    colors = dict(palette.MEMBER_COLORS, contact_loss=palette.CONTACT_COLOR, beyond=palette.BEYOND_COLOR,
                  kinetic=palette.KINETIC_COLOR)
    for vision, (distance, pair) in _closest(colors).items():
        assert distance >= MIN_DELTA_E, f"{pair} only {distance:.1f} apart under {vision}"


def test_the_pairs_readers_confused_are_far_apart():
    pairs = [(palette.MEMBER_COLORS["front_frame"], palette.MEMBER_COLORS["firewall"]),  # were orange, dark orange
             (palette.CONTACT_COLOR, palette.MEMBER_COLORS["engine_mount"])]  # were two greys
    for a, b in pairs:
        assert min(np.linalg.norm(_lab(a, m) - _lab(b, m)) for m in CVD.values()) >= 3 * MIN_DELTA_E, (a, b)


def test_masses_and_modes_are_told_apart_under_every_colour_vision():
    for colors in (palette.MASS_COLORS, palette.MODE_COLORS, dict(enumerate(palette.RUN_COLORS))):
        for vision, (distance, pair) in _closest(colors).items():
            assert distance >= MIN_DELTA_E, f"{pair} only {distance:.1f} apart under {vision}"


@pytest.fixture(scope="module")
def results(dataset):
    return study.run_modes(dataset, lms.Options(t_end_s=0.15))


def _drawn(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _legends(fig):
    found = [a for ax in fig.axes for a in ax.get_children() if isinstance(a, Legend)] + list(fig.legends)
    return list({id(legend): legend for legend in found}.values())


@pytest.mark.parametrize("name", ["displacement", "velocity", "body_acceleration", "crush_strong", "crush_weak",
                                  "energy", "energy_split"])
def test_legends_sit_off_the_data(results, name):
    fig = plots.FIGURES[name](results)
    renderer = _drawn(fig)
    legends = _legends(fig)
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), f"a legend of {name} covers the axes"
        assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1), "legend cut off"


def test_modes_differ_by_colour_and_style_and_peaks_sit_on_their_own_curves(results):
    fig = plots.body_acceleration(results)
    ax = fig.axes[0]
    curves = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
    assert len(curves) == 2
    normal, reversed_ = curves
    assert normal.get_color() != reversed_.get_color() and normal.get_linestyle() != reversed_.get_linestyle()
    notes = ax.texts
    assert len(notes) == 2
    renderer = _drawn(fig)
    for note, line, (mode, r) in zip(notes, curves, results.items()):
        assert mode in note.get_text()
        assert note.xy == pytest.approx((r.peak_time_s * 1000, r.peak_body_decel_g))  # points at its own peak
        assert mcolors.same_color(note.get_color(), line.get_color())
        box = Text.get_window_extent(note, renderer)  # the text alone, not its arrow
        for other in curves:  # the label covers no curve
            points = ax.transData.transform(np.column_stack([other.get_xdata(), other.get_ydata()]))
            inside = (points[:, 0] > box.x0) & (points[:, 0] < box.x1) & (points[:, 1] > box.y0) & (points[:, 1] < box.y1)
            assert not inside.any(), note.get_text()


def test_mass_and_member_figures_tell_the_mode_by_style_and_marker(results):
    ax = plots.strong_crush(results).axes[0]
    lines = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
    by_mode = {"normal": lines[:4], "reversed": lines[4:]}
    assert {line.get_linestyle() for line in by_mode["normal"]}.isdisjoint(
        {line.get_linestyle() for line in by_mode["reversed"]})
    assert all(line.get_marker() not in (None, "None", "") for line in by_mode["reversed"])
    titles = [legend.get_title().get_text() for legend in _legends(ax.figure)]
    assert titles == ["member", "mode"]


def test_energy_sum_is_visible_over_the_stack(results):
    fig = plots.energy(results["normal"])
    ax = fig.axes[0]
    (total,) = [line for line in ax.get_lines() if line.get_label().startswith("sum")]
    stack_z = max(c.get_zorder() for c in ax.collections)
    assert total.get_zorder() > stack_z and total.get_linestyle() != "-"
    assert mcolors.same_color(total.get_color(), "black")


def test_force_paths_explain_envelope_and_path(results):
    fig = plots.force_paths(results["normal"])
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert any(label.startswith("envelope") for label in labels) and any(label.startswith("path") for label in labels)
    assert all(any(label.startswith(z) for label in labels) for z in ("Z1", "Z2", "Z3", "Z4"))


def test_energy_split_swatches_match_the_bars(results):
    fig = plots.energy_split(results["normal"])
    ax = fig.axes[0]
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    lam, absorbed = bars[:8], bars[8:]
    (legend,) = _legends(fig)
    swatches = legend.get_patches()
    assert mcolors.same_color(swatches[0].get_facecolor(), lam[0].get_facecolor())  # λ: the bars' neutral grey
    member_colours = {mcolors.to_hex(b.get_facecolor()) for b in absorbed}
    assert len(member_colours) == 8  # absorbed: one colour per member ...
    assert mcolors.to_hex(swatches[1].get_facecolor()) not in member_colours  # ... so the swatch shows none
    assert "member's colour" in legend.get_texts()[1].get_text()


def test_variant_heatmap_is_colour_blind_safe_and_explained(dataset):
    from lms.studies import claims

    variant_study = study.variant_study(dataset, claims.load_claims(design=dataset.design("normal")),
                                        lms.Options(t_end_s=0.02))
    fig = plots.variant_holds(variant_study)
    ax = fig.axes[0]
    assert ax.images[0].get_cmap().name == "cividis"
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert {"claim holds", "claim fails"} <= set(labels)
    assert "the rule's pick" in labels and ax.get_xlabel() and ax.get_ylabel()


def test_sensitivity_uses_the_mode_palette(dataset):
    table = study.sensitivity(dataset, lms.Options(t_end_s=0.02))
    fig = plots.sensitivity_plot(table)
    for ax in fig.axes:
        normal, reversed_ = ax.get_lines()
        assert mcolors.same_color(normal.get_color(), palette.MODE_COLORS["normal"])
        assert mcolors.same_color(reversed_.get_color(), palette.MODE_COLORS["reversed"])
        assert normal.get_linestyle() != reversed_.get_linestyle()


# -- every figure draws into the Axes it is given and returns their figure ---------------------------

def _host(n=1):
    """A figure of someone else's, with `n` Axes to draw into."""
    from matplotlib.figure import Figure

    fig = Figure()
    return fig, [fig.add_subplot(1, n, k + 1) for k in range(n)]


@pytest.mark.parametrize("make", [plots.displacements, plots.velocities, plots.body_acceleration, plots.strong_crush,
                                  plots.weak_crush])
def test_one_panel_result_figures_draw_into_a_given_axes(results, make):
    fig, (ax,) = _host()
    assert make(results, ax=ax) is fig
    assert ax.get_lines() and fig.axes == [ax]
    overlay, (ax,) = _host()
    assert plots.variant_overlay(results, "x_body_m", "x [m]", "body", ax=ax) is overlay and ax.get_lines()


def test_multi_panel_result_figures_draw_into_given_axes(results):
    one = results["normal"]
    fig, axes = _host(2)
    assert plots.energy(results, axes=axes) is fig and all(ax.collections for ax in axes)
    fig, axes = _host(2)
    assert plots.energy_split(results, axes=axes) is fig and all(ax.patches for ax in axes)
    fig, axes = _host(len(one.design.members))
    assert plots.force_paths(one, axes=axes) is fig and all(len(ax.get_lines()) == 2 for ax in axes)
    with pytest.raises(ValueError, match="expected 2 Axes, one per panel; got 1"):
        plots.energy(results, axes=axes[:1])


def test_a_result_plots_each_kind_of_figure_by_name(results):
    from lms.views.plots import PLOT_KINDS

    one = results["normal"]
    assert set(PLOT_KINDS) == {"displacements", "velocities", "body_acceleration", "strong_crush", "weak_crush",
                               "energy", "energy_split", "force_paths"}
    for kind in PLOT_KINDS:
        fig = one.plot(kind)
        assert isinstance(fig, matplotlib.figure.Figure) and fig.axes  # a figure of its own
    host, (ax,) = _host()
    assert one.plot("body_acceleration", ax=ax) is host and ax.get_lines()
    with pytest.raises(KeyError, match="plot kind 'crush'; known: displacements"):
        one.plot("crush")


def test_study_figures_draw_into_given_axes(dataset):
    table = study.sensitivity(dataset, lms.Options(t_end_s=0.02), dts=(2e-5, 1e-5), gammas=(1.0,))
    fig, axes = _host(4)
    assert plots.sensitivity_plot(table, axes=axes) is fig and all(ax.get_lines() for ax in axes)


def test_prediction_figure_draws_into_given_axes():
    import pandas as pd

    table = pd.DataFrame({"speed_kmh": [30.0, 50.0], "kind": ["prediction", "fit"], "peak_g": [20.0, 30.0],
                          "dynamic_crush_m": [0.3, 0.5], "rebound_mps": [1.0, 1.5], "restitution": [0.1, 0.12]})
    fig, axes = _host(4)
    assert plots.predictions_plot(table, axes=axes) is fig and all(ax.get_lines() for ax in axes)


def test_sweep_figures_draw_into_given_axes():
    import pandas as pd

    from lms.views import sweep_plots

    indices = pd.DataFrame({"output": ["o"] * 2, "parameter": ["a:p", "b:q"], "S1": [0.1, 0.2], "S1_conf": [0.01] * 2,
                            "ST": [0.2, 0.3], "ST_conf": [0.02] * 2})
    fig, (ax,) = _host()
    assert sweep_plots.sensitivity_bars(indices, "o", ax=ax) is fig and ax.patches
    fig, axes = _host(1)
    assert sweep_plots.sensitivity_panel(indices, ["o"], axes=axes) is fig and axes[0].patches
    convergence = pd.DataFrame({"output": ["o"] * 2, "parameter": ["a:p"] * 2, "n": [8, 16], "ST": [0.1, 0.2],
                                "ST_conf": [0.01] * 2})
    fig, axes = _host(1)
    assert sweep_plots.convergence_plot(convergence, ["o"], axes=axes) is fig and axes[0].get_lines()
    morris = pd.DataFrame({"output": ["o"], "parameter": ["a:p"], "mu_star": [1.0], "mu_star_conf": [0.1],
                           "sigma": [0.5]})
    fig, axes = _host(1)
    assert sweep_plots.morris_plot(morris, ["o"], axes=axes) is fig and axes[0].get_lines()
    frame = pd.DataFrame({"failed": [False] * 4, "p": np.arange(4.0), "o": np.arange(4.0) ** 2})
    fig, axes = _host(1)
    assert sweep_plots.scatter_matrix(frame, ["p"], ["o"], axes=axes) is fig and axes[0].collections
    fig, (ax,) = _host()
    feasible = pd.DataFrame({"peak_body_decel_g": [20.0, 25.0], "front_share": [0.5, 0.6],
                             "max_crush_ratio": [0.5, 0.7]})
    assert sweep_plots.pareto_plot(feasible, feasible, ax=ax) is fig and ax.collections
