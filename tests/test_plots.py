"""Figures a reader can trust: a colour-blind-safe palette, legends off the data, every mark explained."""
import itertools

import matplotlib.colors as mcolors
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
