"""Figures of design studies: scatter matrix, sensitivity bars, convergence, Morris, Pareto front.

Each function returns a matplotlib Figure; `sensitivity_bars` and `pareto_plot` draw on an Axes
they are given (or make one), so the notebook and the report share them.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import palette
from lms.model.result import resolved

LABELS = {
    "peak_body_decel_g": "peak body decel. [g]",
    "front_share": "front share [-]",
    "body_stop_ms": "body stop [ms]",
    "max_crush_ratio": "max |d|/L [-]",
    "beyond_length_energy_fraction": "beyond L [E0]",
    "kinetic_energy_fraction_end": "KE end [E0]",
}


def _label(name):
    return LABELS.get(name, name)


def _color(parameter, k):
    """A parameter's colour: its member's, else one of the extra colours."""
    return palette.color("member", parameter.split(":")[-1], k)


def _axes(ax, size=(7, 4.5)):
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def _row(axes, n, size):
    """The figure and panels of a multi-panel figure: a new one with `n` panels side by side, or the
    given `axes`, one Axes per panel (the figure is the first one's)."""
    if axes is None:
        fig = Figure(figsize=size, layout="constrained")
        return fig, list(fig.subplots(1, n, squeeze=False)[0])
    axes = list(np.ravel(np.asarray(axes, dtype=object)))
    if len(axes) != n:
        raise ValueError(f"axes: expected {n} Axes, one per panel; got {len(axes)}")
    return axes[0].figure, axes

# Every figure function takes ``ax=None`` (one panel) or ``axes=None`` (one Axes per panel) and
# returns the figure: a new one if none is given, else the given Axes' figure, drawn into.


def scatter_matrix(frame, parameters, outputs, max_points=4000, seed=0, axes=None):
    """Each output against each parameter (rows: outputs, columns: parameters), designs that ran.

    At most `max_points` designs are drawn (a seeded random subset). `axes`: a (n_outputs,
    n_parameters) array of Axes, a new figure (shared axes per row and column) if omitted.
    """
    ran = frame[~frame["failed"]]
    if len(ran) > max_points:
        ran = ran.sample(max_points, random_state=seed)
    if axes is None:
        fig = Figure(figsize=(2.2 * len(parameters) + 1, 1.9 * len(outputs) + 0.8), layout="constrained")
        axes = fig.subplots(len(outputs), len(parameters), squeeze=False, sharex="col", sharey="row")
    axes = np.asarray(axes, dtype=object).reshape(len(outputs), len(parameters))
    fig = axes[0, 0].figure
    for r, output in enumerate(outputs):
        for c, parameter in enumerate(parameters):
            ax = axes[r, c]
            ax.scatter(ran[parameter], ran[output], s=3, alpha=0.35, color=palette.EXTRA[r % len(palette.EXTRA)],
                       linewidths=0)
            ax.grid(True, alpha=0.3)
            if r == len(outputs) - 1:
                ax.set_xlabel(parameter, fontsize="small")
            if c == 0:
                ax.set_ylabel(_label(output), fontsize="small")
            ax.tick_params(labelsize="x-small")
    fig.suptitle(f"Outputs against parameters ({len(ran):,} designs)")
    return fig


def sensitivity_bars(indices, output, ax=None):
    """Sobol' S1 and ST of one output per parameter, with their confidence intervals."""
    fig, ax = _axes(ax)
    part = indices[indices["output"] == output]
    x = np.arange(len(part))
    width = 0.38
    ax.bar(x - width / 2, part["S1"], width, yerr=part["S1_conf"], capsize=3, label="first order S1",
           color=palette.EXTRA[0])
    ax.bar(x + width / 2, part["ST"], width, yerr=part["ST_conf"], capsize=3, label="total ST",
           color=palette.EXTRA[1])
    ax.set_xticks(x, [p.split(":")[-1] for p in part["parameter"]], rotation=30, ha="right", fontsize="small")
    ax.set_ylabel("Sobol' index [-]")
    ax.set_title(_label(output))
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def sensitivity_panel(indices, outputs, title="Sobol' indices", axes=None):
    """`sensitivity_bars` of several outputs side by side (`axes`: one per output)."""
    fig, axes = _row(axes, len(outputs), (4.2 * len(outputs), 4.2))
    for ax, output in zip(axes, outputs):
        sensitivity_bars(indices, output, ax=ax)
    fig.suptitle(title)
    return fig


def convergence_plot(convergence, outputs, index="ST", axes=None):
    """An index of each parameter against the base samples N (doubling), with its interval (`axes`: one
    per output)."""
    fig, axes = _row(axes, len(outputs), (4.2 * len(outputs), 3.8))
    for ax, output in zip(axes, outputs):
        part = convergence[convergence["output"] == output]
        for k, (parameter, rows) in enumerate(part.groupby("parameter", sort=False)):
            color = _color(parameter, k)
            ax.plot(rows["n"], rows[index], "o-", color=color, label=parameter.split(":")[-1], markersize=3)
            ax.fill_between(rows["n"], rows[index] - rows[f"{index}_conf"], rows[index] + rows[f"{index}_conf"],
                            color=color, alpha=0.15)
        ax.set_xscale("log", base=2)
        ax.set_xlabel("base samples N")
        ax.set_ylabel(f"{index} [-]")
        ax.set_title(_label(output))
        ax.grid(True, alpha=0.3)
    axes[-1].legend(fontsize="x-small")
    fig.suptitle(f"Convergence of the Sobol' {index} by doubling N")
    return fig


def morris_plot(table, outputs, axes=None):
    """Morris mu* (with its interval) against sigma, per output (`axes`: one per output)."""
    fig, axes = _row(axes, len(outputs), (4.2 * len(outputs), 3.8))
    for ax, output in zip(axes, outputs):
        part = table[table["output"] == output]
        for k, row in enumerate(part.itertuples()):
            ax.errorbar(row.mu_star, row.sigma, xerr=row.mu_star_conf, fmt="o", capsize=3,
                        color=_color(row.parameter, k), label=row.parameter.split(":")[-1])
        ax.set_xlabel("mu* [output unit per range]")
        ax.set_ylabel("sigma")
        ax.set_title(_label(output))
        ax.grid(True, alpha=0.3)
    axes[-1].legend(fontsize="x-small")
    fig.suptitle("Morris screening")
    return fig


def pareto_plot(feasible, front, x="peak_body_decel_g", y="front_share", color="max_crush_ratio", point=None,
                point_label="search result", ax=None):
    """Designs meeting the constraints (grey), the front (coloured by `color`) and one design (a star)."""
    fig, ax = _axes(ax)

    # drawn as the front is computed (`lms.model.result.resolved`), so that rounding noise of the energy sums
    # (a front share of ±1e-16) is not drawn as a spread
    shown = resolved

    ax.scatter(shown(feasible[x]), shown(feasible[y]), s=4, color="0.75", linewidths=0,
               label=f"meets the constraints ({len(feasible):,})")
    art = ax.scatter(shown(front[x]), shown(front[y]), s=18, c=front[color], cmap="viridis", edgecolors="black",
                     linewidths=0.3, label=f"Pareto front ({len(front):,})")
    if len(front):
        fig.colorbar(art, ax=ax, label=_label(color))
    if point is not None:
        ax.scatter(shown([point[x]]), shown([point[y]]), marker="*", s=220, color="crimson", edgecolors="black",
                   linewidths=0.6, label=point_label, zorder=5)
    labels = {}
    for axis, name in (("x", x), ("y", y)):
        values = np.concatenate([shown(feasible[name]), shown(front[name])]
                                + ([shown([point[name]])] if point is not None else []))
        labels[axis] = _label(name)
        if values.size and np.ptp(values) == 0.0:  # one value for every design: say so, not a flat cloud
            labels[axis] += f" = {values[0]:g} for every design shown"
    ax.set_xlabel(labels["x"])
    ax.set_ylabel(labels["y"])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title("Pareto front")
    return fig
