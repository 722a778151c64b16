"""The interactive explorer: ipywidgets controls, plots and readouts for one design.

``Explorer().widget`` in a notebook (or under Voila) shows controls for the structural mode,
every member's energy index λ, γ, V0, the masses, the interpretation options and the end
time; each change re-simulates and redraws the plots and readouts in place. Values the model
rejects (a mass of zero, say) show a warning in the widget and keep the last good result.
"""
from __future__ import annotations

import contextlib
from pathlib import Path

import ipywidgets as w
import numpy as np
from matplotlib.backends.backend_svg import FigureCanvasSVG
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import palette
from lms.model.dataset import PAPER_DATASET, load_dataset, write_dataset
from lms.files import write_atomic
from lms.model.layout import G
from lms.model.options import BOTTOMING, TWO_WAY, UNLOADING, Options
from .plots import BEYOND_LABEL, energy_layers
from lms.model.simulate import simulate
from .svgframe import SvgFrames

LAMBDA_SUM_WARNING = 1.2  # above this the members could absorb far more than E0: say so


class Explorer:
    """Interactive exploration of one dataset's designs.

    Parameters
    ----------
    dataset_folder : str or Path
        The dataset to start from (the paper's by default); "paper values" resets to it.
    mode : str
        Initial structural mode.
    test : lms.crashtests.read.CrashTest or str or Path or pandas.Series, optional
        A crash test (or its NHTSA folder, or a measured body pulse [g] on ``t_s`` [s]) whose body
        pulse is overlaid on the body deceleration panel (`overlay_test`), e.g. with the dataset
        `lms fit --out` wrote for it.
    """

    def __init__(self, dataset_folder=PAPER_DATASET, mode="normal", test=None):
        self.dataset_folder = Path(dataset_folder)
        self.dataset = load_dataset(self.dataset_folder)
        self.result = None
        self.test_pulse = None  # the overlaid measured body pulse [g] on t_s [s], if any
        self._updating = False
        defaults = Options()
        design = self.dataset.design(mode)
        self._lambdas = {m: {k: v for k, v in self.dataset.energy_indices[m].items()} for m in self.dataset.modes}

        slider = dict(continuous_update=False, style={"description_width": "150px"}, layout=w.Layout(width="470px"))
        self.mode = w.ToggleButtons(options=list(self.dataset.modes), value=mode, description="mode")
        self.lambdas = {
            m.id: w.FloatSlider(value=m.energy_index, min=0.0, max=1.0, step=0.001, readout_format=".3f",
                                description=f"λ {m.name}", **slider)
            for m in design.members
        }
        for member_id, control in self.lambdas.items():
            control.add_class(f"lms-lambda-{member_id}")
        self.gamma = w.FloatSlider(value=self.dataset.gamma, min=0.5, max=1.5, step=0.01, description="γ", **slider)
        self.v0 = w.FloatSlider(value=self.dataset.v0_mps, min=2.0, max=30.0, step=0.1, description="V0 [m/s]",
                                **slider)
        self.masses = {
            m.id: w.FloatText(value=m.mass_kg, description=f"{m.name} [kg]", style={"description_width": "150px"},
                              layout=w.Layout(width="300px"))
            for m in design.masses
        }
        self.unloading = w.Dropdown(options=list(UNLOADING), value=defaults.unloading, description="unloading")
        self.bottoming = w.Dropdown(options=list(BOTTOMING), value=defaults.bottoming, description="bottoming")
        self.two_way = w.Dropdown(options=list(TWO_WAY), value=defaults.two_way, description="two-way")
        self.t_end = w.FloatSlider(value=defaults.t_end_s * 1000, min=20, max=300, step=5, description="end time [ms]",
                                   **slider)
        self.reset_button = w.Button(description="paper values", icon="undo")
        self.export_folder = w.Text(value="explorer-export", description="export to")
        self.export_dataset_button = w.Button(description="export dataset")
        self.export_history_button = w.Button(description="export history")
        self.status = w.HTML()
        self.status.add_class("lms-status")
        self.readouts = {name: w.HTML() for name in ("peak", "front_share", "beyond", "stop", "rebound", "closure")}
        for name, widget in self.readouts.items():
            widget.add_class(f"lms-readout-{name}")
        # vector plots (SVG), sharp at any size and pixel density
        self.image = w.Image(format="svg+xml", layout=w.Layout(width="100%"))
        self.image.add_class("lms-plots")

        self._drawn_limits = None
        self._figure, self._axes = self._make_figure()
        self._frames = SvgFrames(self._figure, self._animated())
        self.reset_button.on_click(lambda _: self.reset())
        self.export_dataset_button.on_click(lambda _: self._export(self.export_dataset))
        self.export_history_button.on_click(lambda _: self._export(self.export_history))
        self.mode.observe(self._on_mode, names="value")
        for control in self._controls():
            control.observe(lambda change: self.update(), names="value")
        self.widget = self._layout()
        if test is not None:
            self._overlay(test)
        self.update()

    # -- a crash test on the body panel -------------------------------------------------------------
    def overlay_test(self, test):
        """Overlay a crash test's body pulse on the body deceleration panel, and redraw.

        The measured pulse (black) is the test's rear-seat crossmember pulse, bias removed, CFC 60
        (`lms.crashtests.pulse.rear_seat_pulse`); beside it the simulated body pulse filtered alike
        (`lms.crashtests.pulse.filtered_decel`, dotted), so that the two compare like for like. The raw
        simulated deceleration stays as it was.

        Parameters
        ----------
        test : lms.crashtests.read.CrashTest or str or Path or pandas.Series
            A test, its NHTSA folder, or a measured body pulse [g] indexed by ``t_s`` [s].
        """
        self._overlay(test)
        if self.result is not None:
            self._draw(self.result)

    def _overlay(self, test):
        import pandas as pd

        from lms.crashtests.pulse import rear_seat_pulse

        if isinstance(test, pd.Series):
            pulse, label = test, test.name or "measured"
        else:
            from lms.crashtests.fit import load_test

            crash = load_test(test)
            pulse, label = rear_seat_pulse(crash), f"test {crash.test_number}"
        self.test_pulse = pulse
        acc = self._axes[0][0]
        if self._test_lines is None:
            body = self.dataset.design(self.mode.value).masses[0]
            measured = acc.plot([], [], color=palette.OKABE_ITO["black"], linewidth=1.3, zorder=3)[0]
            filtered = acc.plot([], [], color=palette.color("mass", body.id), linewidth=1.6, linestyle=":")[0]
            self._test_lines = (measured, filtered)
            self._frames = SvgFrames(self._figure, self._animated())  # the filtered simulation moves
        t = pulse.index.to_numpy()
        keep = t >= 0.0
        self._test_lines[0].set_data(t[keep] * 1000.0, pulse.to_numpy()[keep])
        self._test_label = label
        acc.set_title(self._acc_title(), fontsize="medium")
        self._frames.clear()  # the measured curve is part of the static layer
        self._drawn_limits = None

    # -- state ------------------------------------------------------------------
    def _controls(self):
        return [*self.lambdas.values(), self.gamma, self.v0, *self.masses.values(), self.unloading, self.bottoming,
                self.two_way, self.t_end]

    def options(self):
        """The `Options` the controls describe."""
        return Options(unloading=self.unloading.value, bottoming=self.bottoming.value, two_way=self.two_way.value,
                       t_end_s=self.t_end.value / 1000)

    def design(self):
        """The `Design` the controls describe (raises ValueError for values the model rejects)."""
        design = self.dataset.design(self.mode.value, gamma=self.gamma.value, v0_mps=self.v0.value)
        for member_id, control in self.lambdas.items():
            design = design.with_member(member_id, energy_index=control.value)
        for mass_id, control in self.masses.items():
            design = design.with_mass(mass_id, mass_kg=control.value)
        return design

    def _on_mode(self, change):
        self._lambdas[change["old"]] = {k: c.value for k, c in self.lambdas.items()}
        with self._hold():
            for member_id, value in self._lambdas[change["new"]].items():
                self.lambdas[member_id].value = value
        self.update()

    @contextlib.contextmanager
    def _hold(self):
        """Set several controls without re-simulating after each."""
        self._updating = True
        try:
            yield
        finally:
            self._updating = False

    def reset(self):
        """Restore every control to the dataset's values and the default options."""
        defaults = Options()
        self._lambdas = {m: dict(self.dataset.energy_indices[m]) for m in self.dataset.modes}
        with self._hold():
            for member_id, control in self.lambdas.items():
                control.value = self._lambdas[self.mode.value][member_id]
            self.gamma.value = self.dataset.gamma
            self.v0.value = self.dataset.v0_mps
            for mass in self.dataset.masses:
                self.masses[mass["mass_id"]].value = mass["mass_kg"]
            self.unloading.value = defaults.unloading
            self.bottoming.value = defaults.bottoming
            self.two_way.value = defaults.two_way
            self.t_end.value = defaults.t_end_s * 1000
        self.update()

    # -- simulation ---------------------------------------------------------------
    def update(self):
        """Re-simulate from the controls; on rejected values warn and keep the last result."""
        if self._updating:
            return
        try:
            design = self.design()
            result = simulate(design, self.options())  # a solid stack gets the finer step it needs (Options.step)
        except (ValueError, KeyError) as error:
            self.status.value = f"<b style='color:#c0392b'>Rejected, showing the last good result:</b> {error}"
            return
        notes = []
        total = sum(m.energy_index for m in design.members)
        if total > LAMBDA_SUM_WARNING:
            notes.append(f"λ sum to {total:.3f}, far above 1: the members could absorb {100 * total:.0f} % of E0 "
                         "at full crush, so most will not be consumed.")
        notes += [f"Warning: {warning}." for warning in result.warnings]
        self.result = result
        self.status.value = ("<span style='color:#b9770e'>" + " ".join(notes) + "</span>") if notes else \
            "<span style='color:#1e8449'>ok</span>"
        self._show(result)

    def readout_values(self):
        """The readouts of the current result, as numbers."""
        r = self.result
        return {
            "peak_body_decel_g": r.peak_body_decel_g,
            "front_share": r.front_share,
            "beyond_length_energy_fraction": r.beyond_length_energy_fraction,
            "body_stop_ms": None if r.body_stop_s is None else r.body_stop_s * 1000,
            "rebound_mps": float(r.masses["rebound_mps"].iloc[0]),
            "energy_closure_error": r.energy_closure_error,
        }

    def _show(self, r):
        values = self.readout_values()
        checks = r.checks
        peak_ok = checks.get("peak_body_decel_max_g", (None, None, True))
        share_ok = checks.get("front_share_min", (None, None, True))

        def mark(ok):
            return "<b style='color:#1e8449'>pass</b>" if ok else "<b style='color:#c0392b'>FAIL</b>"

        self.readouts["peak"].value = (f"peak body deceleration <b><span class='lms-value'>"
                                       f"{values['peak_body_decel_g']:.2f}</span> g</b> at {r.peak_time_s * 1000:.1f} ms"
                                       f" — limit {peak_ok[0] if peak_ok[0] is not None else '–'} g: {mark(peak_ok[2])}")
        self.readouts["front_share"].value = (f"front-structure share <b><span class='lms-value'>"
                                              f"{100 * values['front_share']:.1f}</span> %</b> — minimum "
                                              f"{100 * share_ok[0] if share_ok[0] is not None else 0:.0f} %: "
                                              f"{mark(share_ok[2])}")
        self.readouts["beyond"].value = (f"absorbed beyond the crush lengths <b><span class='lms-value'>"
                                         f"{100 * values['beyond_length_energy_fraction']:.1f}</span> %</b> of E0")
        stop = values["body_stop_ms"]
        self.readouts["stop"].value = ("body stops at <b><span class='lms-value'>"
                                       + ("never" if stop is None else f"{stop:.1f}") + "</span> ms</b>")
        self.readouts["rebound"].value = (f"body rebound <b><span class='lms-value'>{values['rebound_mps']:.2f}"
                                          "</span> m/s</b>")
        self.readouts["closure"].value = (f"energy-closure error <span class='lms-value'>"
                                          f"{values['energy_closure_error']:.1e}</span> of E0")
        self._draw(r)

    # -- plots --------------------------------------------------------------------
    # The figure and its artists are made once; an update only moves data and writes the moving
    # artists into the cached SVG of the axes (lms.views.svgframe), so that a control change reaches the
    # screen within 300 ms, sharp. The axis limits move in coarse steps, so that most changes keep
    # the cached axes.
    def _make_figure(self):
        fig = Figure(figsize=(12, 7), dpi=72, layout="constrained")  # 72 dpi: display units are SVG points
        FigureCanvasSVG(fig)
        axes = fig.subplots(2, 2)
        (acc, crush), (energy, bars) = axes
        design = self.dataset.design(self.mode.value)
        body = design.masses[0]
        self._lines = {"decel": acc.plot([], [], color=palette.color("mass", body.id), linewidth=1.6)[0],
                       "peak": acc.plot([], [], "o", color=palette.color("mass", body.id), markersize=7,
                                        markeredgecolor="black")[0]}
        limit = dict(design.criteria).get("peak_body_decel_max_g")
        if limit is not None:
            acc.axhline(limit, color=palette.LIMIT_COLOR, linestyle=palette.LIMIT_STYLE, linewidth=1)
        self._test_lines, self._test_label = None, None
        self._body_name, self._limit = body.name, limit
        acc.set_title(self._acc_title(), fontsize="medium")
        member_colors = [palette.color("member", m.id, j) for j, m in enumerate(design.members)]
        self._crush = [crush.plot([], [], color=c, linewidth=1.5)[0] for c in member_colors]
        crush.set_title("crush δ of each member [m]", fontsize="medium")
        names = ["contact loss"] + [m.name for m in design.members] + [BEYOND_LABEL, "kinetic"]
        colors = [palette.CONTACT_COLOR] + member_colors + \
                 [palette.BEYOND_COLOR, "#555555"]  # a dark kinetic line, not the stacked plots' light fill
        self._stack = [energy.plot([], [], color=c, linewidth=1.5)[0] for c in colors]
        self._e0 = energy.axhline(0.0, color="black", linestyle="--", linewidth=1)
        energy.set_title("energy [kJ], cumulative from contact loss up (dashed: E0)", fontsize="medium")
        x = np.arange(len(design.members))
        self._bars_lambda = bars.bar(x - 0.2, np.zeros(len(x)), width=0.4, color=palette.NEUTRAL, edgecolor="black",
                                     linewidth=0.5)
        self._bars_absorbed = bars.bar(x + 0.2, np.zeros(len(x)), width=0.4, color=member_colors, edgecolor="black",
                                       linewidth=0.5)
        bars.set_xticks(x, [m.name for m in design.members], rotation=30, ha="right", fontsize=8)
        bars.set_title("share of E0 [%]: λ (grey, an input) | absorbed (colour)", fontsize="medium")
        for ax in (acc, crush, energy):
            ax.set_xlabel("t [ms]")
        for ax in axes.flat:
            ax.grid(True, alpha=0.3)
        # one legend for all panels, outside them: the members' colours and the energy ledger's lines
        handles = [Line2D([], [], color=c, linewidth=2.5, label=n) for c, n in zip(colors, names)]
        fig.legend(handles=handles, loc="outside right center", fontsize="small", title="member / layer",
                   title_fontsize="small")
        fig.draw_without_rendering()  # lay out once, then freeze: the cached axes and the moving data must agree
        fig.set_layout_engine("none")
        return fig, axes

    def _acc_title(self):
        parts = [] if self._limit is None else [f"dash-dot: {self._limit:g} g limit"]
        if self._test_label is not None:
            parts.append(f"black: {self._test_label}, CFC 60; dotted: simulated, CFC 60")
        return f"{self._body_name} deceleration [g]" + (f" ({'; '.join(parts)})" if parts else "")

    def _animated(self):
        extra = [] if self._test_lines is None else [self._test_lines[1]]
        return [self._lines["decel"], self._lines["peak"], *extra, *self._crush, *self._stack, self._e0,
                *self._bars_lambda, *self._bars_absorbed]

    def _limits(self, r):
        """Axis limits rounded to coarse steps, so that most updates keep them (and the cached axes)."""
        h = r.to_pandas()
        limit = dict(r.design.criteria).get("peak_body_decel_max_g", 0.0)
        measured = 0.0 if self.test_pulse is None else float(self.test_pulse.max())
        top_g = 20 * np.ceil(max(1.1 * limit, 1.05 * r.peak_body_decel_g, 1.05 * measured, 1.0) / 20)
        low_g = 20 * np.floor(min(0.0, (-h[f"a_{r.design.masses[0].id}_mps2"] / G).min()) / 20)
        crush = [h[f"deformation_{m.id}_m"] for m in r.design.members]
        top_d = 0.5 * np.ceil(max(0.5, max(c.max() for c in crush)) * 1.05 / 0.5)
        low_d = 0.25 * np.floor(min(-0.05, min(c.min() for c in crush)) / 0.25)
        return ((0, r.options.t_end_s * 1000), (low_g, top_g), (low_d, top_d),
                (0, 25 * np.ceil(1.08 * r.e0_j / 1000 / 25)),
                (0.0, 100.0))  # λ and absorbed shares lie in [0, 1]: one scale for every design

    def _draw(self, r):
        h = r.to_pandas()
        t = h["t_s"].to_numpy() * 1000
        (acc, crush), (energy, bars) = self._axes
        body = r.design.masses[0]
        self._lines["decel"].set_data(t, -h[f"a_{body.id}_mps2"].to_numpy() / G)
        self._lines["peak"].set_data([r.peak_time_s * 1000], [r.peak_body_decel_g])
        if self._test_lines is not None:
            from lms.crashtests.pulse import filtered_decel

            self._test_lines[1].set_data(t, filtered_decel(h["t_s"].to_numpy(), h[f"a_{body.id}_mps2"].to_numpy()))
        for line, m in zip(self._crush, r.design.members):
            line.set_data(t, h[f"deformation_{m.id}_m"].to_numpy())
        _, _, layers = energy_layers(r)
        for line, cumulative in zip(self._stack, np.cumsum(layers, axis=0)):
            line.set_data(t, cumulative)
        self._e0.set_ydata([r.e0_j / 1000] * 2)
        for bar, value in zip(self._bars_lambda, r.members["lambda"]):
            bar.set_height(100 * value)
        for bar, value in zip(self._bars_absorbed, r.members["energy_fraction"]):
            bar.set_height(100 * value)
        limits = self._limits(r)
        if limits != self._drawn_limits:  # new ticks: the axes are drawn again (or taken from the cache)
            t_lim, g_lim, d_lim, e_lim, b_lim = limits
            for ax in (acc, crush, energy):
                ax.set_xlim(*t_lim)
            acc.set_ylim(*g_lim)
            crush.set_ylim(*d_lim)
            energy.set_ylim(*e_lim)
            bars.set_ylim(*b_lim)
            self._drawn_limits = limits
        self.image.value = self._frames.frame(limits).encode("utf-8")

    def svg(self):
        """The plots as they are shown: one SVG document (text)."""
        return bytes(self.image.value).decode("utf-8")

    # -- export -------------------------------------------------------------------
    def _export(self, action):
        try:
            path = action(Path(self.export_folder.value))
        except (OSError, ValueError) as error:
            self.status.value = f"<b style='color:#c0392b'>Export failed:</b> {error}"
            return
        self.status.value = f"<span style='color:#1e8449'>wrote {path}</span>"

    def export_dataset(self, folder):
        """Write the current parameters as a dataset folder that `lms.load_dataset` accepts."""
        design = self.design()  # refuse to export values the model rejects
        self._lambdas[self.mode.value] = {k: c.value for k, c in self.lambdas.items()}
        return write_dataset(folder, self.dataset, masses=design.masses, energy_indices=self._lambdas,
                             v0_mps=design.v0_mps, gamma=design.gamma)

    def export_history(self, folder):
        """Write the current result's history as ``<folder>/history-<mode>.csv``."""
        path = Path(folder) / f"history-{self.result.design.mode}.csv"
        return write_atomic(path, lambda tmp: self.result.to_pandas().to_csv(tmp, index=False))

    # -- layout -------------------------------------------------------------------
    def _layout(self):
        # no title of its own: the notebook's heading is the one title (Voila shows both otherwise)
        controls = w.VBox([
            self.mode,
            w.HTML("<b>energy indices λ</b>"), *self.lambdas.values(),
            w.HTML("<b>impact</b>"), self.gamma, self.v0,
            w.HTML("<b>masses</b>"), *self.masses.values(),
            w.HTML("<b>options</b>"), self.unloading, self.bottoming, self.two_way, self.t_end,
            w.HBox([self.reset_button]),
            w.HBox([self.export_folder]), w.HBox([self.export_dataset_button, self.export_history_button]),
        ], layout=w.Layout(width="490px", min_width="490px"))
        readouts = w.VBox([*self.readouts.values(), self.status])
        return w.VBox([w.HBox([controls, w.VBox([readouts, self.image], layout=w.Layout(width="100%"))])])

