"""Colours, line styles and labels shared by the figures, the explorer and the Rerun timelines.

One colour-blind-safe palette: Paul Tol's "muted" scheme for the eight members (designed so that
its colours stay apart under every common colour-vision deficiency), Okabe & Ito's for the
masses, the structural modes and the load zones. A mode has a colour *and* a line style (and a
marker where lines are coloured by mass or member), so that it is told apart without colour too.
"""
from __future__ import annotations

# Okabe & Ito (2008), "Color Universal Design"
OKABE_ITO = {"black": "#000000", "orange": "#E69F00", "sky_blue": "#56B4E9", "green": "#009E73",
             "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7",
             "grey": "#999999"}
# Paul Tol, "muted" qualitative scheme (personal.sron.nl/~pault), and its pale grey
TOL_MUTED = {"indigo": "#332288", "cyan": "#88CCEE", "teal": "#44AA99", "green": "#117733", "olive": "#999933",
             "sand": "#DDCC77", "rose": "#CC6677", "wine": "#882255", "purple": "#AA4499", "pale_grey": "#DDDDDD"}

# One colour per mass and per member of the paper's car; other ids cycle through EXTRA.
MASS_COLORS = {"body": OKABE_ITO["blue"], "engine": OKABE_ITO["orange"], "suspension": OKABE_ITO["green"],
               "bumper": OKABE_ITO["grey"]}
MEMBER_COLORS = {
    "torque_box": TOL_MUTED["indigo"], "front_frame": TOL_MUTED["cyan"], "drive_line": TOL_MUTED["teal"],
    "sheet_metal": TOL_MUTED["green"], "firewall": TOL_MUTED["olive"], "radiator": TOL_MUTED["rose"],
    "engine_mount": TOL_MUTED["wine"], "transmission_mount": TOL_MUTED["sand"],
}
EXTRA = [TOL_MUTED[k] for k in ("indigo", "cyan", "teal", "green", "olive", "sand", "rose", "wine")]

# Structural modes, and any other overlaid runs (variants), in order: colour, line style, marker.
MODE_COLORS = {"normal": OKABE_ITO["blue"], "reversed": OKABE_ITO["vermillion"]}
RUN_COLORS = [OKABE_ITO["blue"], OKABE_ITO["vermillion"], OKABE_ITO["green"], OKABE_ITO["purple"]]
RUN_STYLES = ["-", "--", ":", "-."]
RUN_MARKERS = [None, "o", "s", "^"]

# Load zones Z0..Z4 (see lms.model.result.ZONE_NAMES): grey, then light to dark as the member is used up
ZONE_COLORS = {0: "#BBBBBB", 1: OKABE_ITO["sky_blue"], 2: OKABE_ITO["yellow"], 3: OKABE_ITO["orange"],
               4: OKABE_ITO["vermillion"]}
# Energy ledger
KINETIC_COLOR = "#F0F0F0"
BEYOND_COLOR = TOL_MUTED["purple"]  # work beyond the crush lengths (zone 4), hatched
CONTACT_COLOR = "#BBBBBB"
LIMIT_COLOR = "#000000"  # a design limit (32 g): black, dash-dotted
LIMIT_STYLE = "-."
NEUTRAL = "#BBBBBB"  # inputs beside results (λ beside absorbed energy)


def color(kind, item_id, index=0):
    """Hex colour of a mass (kind "mass") or member (kind "member")."""
    table = MASS_COLORS if kind == "mass" else MEMBER_COLORS
    return table.get(item_id, EXTRA[index % len(EXTRA)])


def run_style(label, index):
    """``{"color", "linestyle", "marker"}`` of the `index`-th overlaid run (a mode by its name)."""
    return {"color": MODE_COLORS.get(label, RUN_COLORS[index % len(RUN_COLORS)]),
            "linestyle": RUN_STYLES[index % len(RUN_STYLES)], "marker": RUN_MARKERS[index % len(RUN_MARKERS)]}


def rgb(hex_color):
    """(r, g, b) 0-255 of a hex colour."""
    h = hex_color.lstrip("#")
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))
