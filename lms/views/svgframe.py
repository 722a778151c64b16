"""Fast SVG frames of a matplotlib figure whose data change and whose axes mostly do not.

Matplotlib's SVG backend lays out every tick label and legend entry in Python: about 0.3 s for
the explorer's four panels, too slow for an update. `SvgFrames` splits the figure in two: the
*static* layer (axes, ticks, labels, legends, grid) is rendered by matplotlib once per set of
axis limits and cached, and the *moving* artists (lines, markers, bars) are written straight to
SVG from their transformed, simplified paths on every frame, in milliseconds. The result is one
vector SVG document, sharp at any size.
"""
from __future__ import annotations

import io

import matplotlib
import matplotlib.colors as mcolors
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.path import Path

# matplotlib's dash patterns, in units of the line width
DASHES = {"--": (3.7, 1.6), ":": (1.0, 1.65), "-.": (6.4, 1.6, 1.0, 1.6)}


class SvgFrames:
    """SVG frames of `figure`, whose `moving` artists are redrawn on every `frame`.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        At 72 dpi, so that display units are SVG points.
    moving : sequence of Line2D or Rectangle
        The artists whose data change between frames.
    cache_size : int
        Static layers kept, one per set of axis limits.
    """

    def __init__(self, figure, moving, cache_size=16):
        if figure.dpi != 72:
            raise ValueError(f"figure dpi = {figure.dpi!r}, expected 72 (SVG units are points)")
        self.figure = figure
        self.moving = list(moving)
        self.cache_size = cache_size
        self._static = {}

    def clear(self):
        """Forget the cached static layers (after a change to what they draw, e.g. an added curve)."""
        self._static.clear()

    def static(self, key):
        """The static layer for axis limits `key`: the SVG text up to (not including) ``</svg>``."""
        if key not in self._static:
            for artist in self.moving:
                artist.set_visible(False)
            try:
                buffer = io.StringIO()
                # text as SVG text, not glyph paths: a third smaller, and the browser paints it in
                # half the time (the fonts fall back to any sans-serif where DejaVu Sans is missing)
                with matplotlib.rc_context({"svg.fonttype": "none"}):
                    self.figure.savefig(buffer, format="svg", metadata={"Date": None})
            finally:
                for artist in self.moving:
                    artist.set_visible(True)
            text = buffer.getvalue()
            if len(self._static) >= self.cache_size:
                self._static.pop(next(iter(self._static)))
            self._static[key] = text[:text.rindex("</svg>")]
        return self._static[key]

    def frame(self, key):
        """One SVG document: the static layer of `key` with the moving artists as they are now.

        The figure's layout must not change between frames (set its layout engine to "none" once
        it is laid out): the cached layers and the moving artists share the axes' positions.
        """
        static = self.static(key)  # first: drawing it settles the transforms the moving artists use
        height = self.figure.bbox.height
        clips, body = {}, []
        for artist in self.moving:
            ax = artist.axes
            if ax not in clips:
                x0, y0, x1, y1 = ax.bbox.extents
                clips[ax] = f"lms-clip-{len(clips)}"
                body.append(f'<clipPath id="{clips[ax]}"><rect x="{x0:.2f}" y="{height - y1:.2f}" '
                            f'width="{x1 - x0:.2f}" height="{y1 - y0:.2f}"/></clipPath>')
            clip = f' clip-path="url(#{clips[ax]})"'
            if isinstance(artist, Line2D):
                body.extend(_line(artist, height, clip))
            elif isinstance(artist, Rectangle):
                body.append(_rectangle(artist, height, clip))
        return static + '<g id="lms-moving">' + "".join(body) + "</g></svg>\n"


def _line(line, height, clip):
    out = []
    path = line.get_transform().transform_path(line.get_path())
    color = mcolors.to_hex(line.get_color())
    width = line.get_linewidth()
    if line.get_linestyle() not in ("None", "none", "", " ") and len(path.vertices) > 1:
        cleaned = path.cleaned(simplify=True, remove_nans=True)  # matplotlib's own C++ simplification
        d = _path_data(cleaned, height)
        if d:
            dash = DASHES.get(line.get_linestyle())
            dashes = f' stroke-dasharray="{",".join(f"{v * width:.2f}" for v in dash)}"' if dash else ""
            out.append(f'<path d="{d}" fill="none" stroke="{color}" stroke-width="{width:.2f}" '
                       f'stroke-linejoin="round" stroke-linecap="butt"{dashes}{clip}/>')
    if line.get_marker() not in (None, "None", "none", ""):
        r = line.get_markersize() / 2
        face = mcolors.to_hex(line.get_markerfacecolor())
        for x, y in path.vertices[np.isfinite(path.vertices).all(axis=1)]:
            out.append(f'<circle cx="{x:.2f}" cy="{height - y:.2f}" r="{r:.2f}" fill="{face}"{clip}/>')
    return out


def _path_data(path, height):
    parts = []
    for (x, y), code in zip(path.vertices, path.codes):
        if code == Path.MOVETO:
            parts.append(f"M{x:.2f} {height - y:.2f}")
        elif code == Path.LINETO:
            parts.append(f"L{x:.2f} {height - y:.2f}")
    return "".join(parts) if len(parts) > 1 else ""


def _rectangle(bar, height, clip):
    corners = bar.get_data_transform().transform(
        [(bar.get_x(), bar.get_y()), (bar.get_x() + bar.get_width(), bar.get_y() + bar.get_height())])
    (x0, y0), (x1, y1) = corners
    x, y = min(x0, x1), height - max(y0, y1)
    face = mcolors.to_hex(bar.get_facecolor())
    edge = bar.get_edgecolor()
    stroke = (f' stroke="{mcolors.to_hex(edge)}" stroke-width="{bar.get_linewidth():.2f}"'
              if bar.get_linewidth() > 0 and mcolors.to_rgba(edge)[3] > 0 else "")
    return (f'<rect x="{x:.2f}" y="{y:.2f}" width="{abs(x1 - x0):.2f}" height="{abs(y1 - y0):.2f}" '
            f'fill="{face}"{stroke}{clip}/>')
