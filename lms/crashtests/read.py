"""Real crash tests: NHTSA EV5 + ASCII X-Y folders and ISO-MME, read into one `CrashTest`.

NHTSA's ASCII download of a vehicle test is a folder holding ``v<test>.EV5``
(the header) and one ``v<test>.<curve>`` file per channel::

    # Source: NHTSA Vehicle Database - Test Number: 10146
    ----- EV5 -----
    ----- TEST -----
    V5|<title>|<objective>|03/OCT/2017|MGA|...|57.09|0|0|0|634|<commentary>
    ----- VEHICLE -----      ----- BARRIER -----      ----- OCCUPANT -----
    ----- RESTRAINT -----    ----- INSTRUMENTATION -----
    1|93|AC|NA|FLLR|XG|SEC|G'S|2800|<instrument>|...|-500|2999|100|AM|P|LEFT REAR SEAT CROSSMEMBER X
    ----- END -----

Fields are separated by ``|``. Their order is the one of NHTSA's Test
Reference Guide (Version 5, Volume I: Vehicle Tests); the fields this module
names are listed in `TEST_FIELDS`, `VEHICLE_FIELDS`, `BARRIER_FIELDS` and
`INSTRUMENTATION_FIELDS`, each checked against test 10146 itself (e.g. the
instrumentation's first and last point numbers, -500 and 2999 at 100 us,
are exactly the 3500 samples from -0.05 s to 0.2999 s of every channel file;
the 13th field is the channel's largest absolute value in percent of the
instrument range, rounded, as the five channel files of test 10146 show).
Every other field is kept, unnamed, in `CrashTest.records`.

A channel file is NHTSA "ASCII X-Y": one sample a line, time [s] and value,
whitespace-separated. Bad input raises one `CrashTestError` naming the file,
the line and what was expected; nothing is guessed.

The VEHICLE record is read in full (`Vehicle`): masses, dimensions, the
pre- and post-test measurements BX1-BX21 / AX1-AX21 and the residual crush
profile DPD1-DPD6 with its maximum CRHDST. Which field holds which value is
our reading of the guide's field list, checked for consistency against test
10146 (BX1 = VEHLEN; BX2 > BX3 > the door and A-post measurements behind
them; no DPD deeper than CRHDST; AX1 = the length after the test), not a
quotation of the guide. Older EV5 files stop after field 15; their other
values are None.

A single acceleration channel without an EV5 header (a "pulse file": NHTSA's
"tsv" channel download, a CSV, a whitespace-separated table) is read by
`read_pulse`, given the test mass and the impact speed.

ISO-MME folders are read by the maintained ``pyisomme`` package
(`read_isomme`), imported only there.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from lms.model.dataset import DATA_DIR

NHTSA_10146 = DATA_DIR / "nhtsa-10146"
NHTSA_2320 = DATA_DIR / "nhtsa-2320"

KMH_PER_MPS = 3.6

# Section names of an EV5 header, in file order; the required ones must be present.
SECTIONS = ("TEST", "VEHICLE", "BARRIER", "OCCUPANT", "RESTRAINT", "INSTRUMENTATION")
REQUIRED_SECTIONS = ("TEST", "VEHICLE", "INSTRUMENTATION")

# (name, NHTSA field code) in record order; None marks a field kept unnamed.
TEST_FIELDS = (
    ("version", "VERNO"), ("title", "TITLE"), ("objective", "TSTOBJ"), ("date", "TSTDAT"),
    ("laboratory", "TSTPRF"), ("contract", "CONNO"), ("reference", "TSTREF"), ("test_type", "TSTTYP"),
    ("configuration", "TSTCFN"), ("track_surface", "TKSURF"), ("track_condition", "TKCOND"),
    ("temperature_c", "TEMP"), ("recorder", "RECTYP"), ("link", "LINK"), ("closing_speed_kmh", "CLSSPD"),
    ("impact_angle_deg", "IMPANG"), ("offset", "OFFSET"), ("impact_point", "IMPPNT"),
    ("total_curves", "TOTCRV"), ("commentary", "TSTCOM"),
)
N_MEASUREMENTS = 21  # BX1-BX21 before the test, AX1-AX21 after it
N_PROFILE = 6  # DPD1-DPD6 across the front
# Fields 1-15, 16 and 21-78 of the VEHICLE record (numbered from 1); 17-20 are kept unnamed.
VEHICLE_FIELDS = (
    ("vehicle", "VEHNO"), ("make_code", "MAKE"), ("model_code", "MODEL"), ("year", "YEAR"),
    ("nhtsa_number", "NHTSANO"), ("body", "BODY"), ("vin", "VIN"), ("engine", "ENGINE"),
    ("engine_displacement_l", "ENGDSP"), ("transmission", "TRANSM"), ("test_weight_kg", "VEHTWT"),
    ("curb_weight_kg", "CURBWT"), ("wheelbase_mm", "WHLBAS"), ("length_mm", "VEHLEN"), ("width_mm", "VEHWID"),
    ("cg_mm", "VEHCG"), (None, None), (None, None), (None, None), (None, None),
    *((f"bx{i}_mm", f"BX{i}") for i in range(1, N_MEASUREMENTS + 1)),
    ("vehicle_speed_kmh", "VEHSPD"), ("crab_angle_deg", "CRBANG"), ("pdof_deg", "PDOF"),
    ("bumper_engagement", "BMPENG"), ("sill_engagement", "SILENG"), ("a_pillar_engagement", "APLENG"),
    *((f"dpd{i}_mm", f"DPD{i}") for i in range(1, N_PROFILE + 1)),
    ("vdi", "VDI"), ("contact_length_mm", "LENCNT"), ("damage_offset_mm", "DAMDST"), ("max_crush_mm", "CRHDST"),
    *((f"ax{i}_mm", f"AX{i}") for i in range(1, N_MEASUREMENTS + 1)),
)
# The older EV5 VEHICLE record ends after VEHWID.
_VEHICLE_MIN_FIELDS = 15
BARRIER_FIELDS = (
    ("rigidity", "BARRIG"), ("shape", "BARSHP"), ("angle_deg", "BARANG"), ("diameter", "BARDIA"),
    ("commentary", "BARCOM"),
)
INSTRUMENTATION_FIELDS = (
    ("vehicle", "VEHNO"), ("curve", "CURNO"), ("sensor", "SENTYP"), ("location", "SENLOC"),
    ("attachment", "SENATT"), ("axis", "AXIS"), ("x_units", "XUNITS"), ("units_code", "YUNITS"),
    ("prefilter_hz", "PREFIL"), ("instrument", "INSMAN"), ("calibration_date", "CALDAT"),
    ("instrument_range", "INSRAT"), ("percent_of_range", None), ("initial_velocity_kmh", "INIVEL"),
    ("first_point", "NFP"), ("last_point", "NLP"), ("time_step_us", "DELT"), ("data_status", "DASTAT"),
    ("channel_status", "CHSTAT"), ("description", "INSCOM"),
)

# NHTSA unit codes of a channel's values, and their SI-style spelling.
UNITS = {"G'S": "g", "NWT": "N", "NWM": "N*m", "MM": "mm", "DPS": "deg/s", "DEG": "deg", "KPH": "km/h",
         "MPS": "m/s", "SEC": "s", "MSEC": "ms"}
CHANNEL_STATUS = {"P": "primary", "R": "redundant"}

CHANNEL_COLUMNS = ("sensor", "location", "attachment", "axis", "units", "units_code", "description", "file",
                   "loaded", "n_samples", "first_time_s", "time_step_s", "initial_velocity_kmh",
                   "channel_status", "data_status", "header_line")

UTF8_BOM = b"\xef\xbb\xbf"

# Channel file times are printed with 6 decimals: a sample may sit this far from its nominal time.
_TIME_TOLERANCE_S = 1e-6


class CrashTestError(ValueError):
    """A crash-test file is missing, truncated or malformed.

    Attributes
    ----------
    file : str
        The file (or folder) at fault.
    line : int or None
        Line of the file, counted from 1.
    expected : str
        What the reader expected there.
    found : str or None
        What it found.
    """

    def __init__(self, file, line, expected, found=None):
        self.file = str(file)
        self.line = line
        self.expected = expected
        self.found = found
        where = self.file if line is None else f"{self.file}, line {line}"
        tail = "" if found is None else f"; found {found!r}"
        super().__init__(f"{where}: expected {expected}{tail}")


@dataclass(frozen=True)
class Vehicle:
    """The tested vehicle: masses, dimensions, measurements and residual crush, in SI.

    Read from an EV5 VEHICLE record by `read_nhtsa` (fields numbered from 1
    as in NHTSA's Test Reference Guide, Vol. I, v5: 11-15 masses and
    dimensions, 21-41 BX1-BX21, 48-53 DPD1-DPD6, 57 CRHDST, 58-78
    AX1-AX21). A blank or 0 BX, AX or CRHDST means "not measured" and is
    None; a blank DPD is left out of the profile, a 0 DPD is kept (a point
    across the front that was not crushed).

    Attributes
    ----------
    test_mass_kg : float or None
        VEHTWT, the test weight. [kg]
    curb_mass_kg : float or None
        CURBWT, the curb weight. [kg]
    wheelbase_m, length_m, width_m : float or None
        WHLBAS, VEHLEN, VEHWID. [m]
    before_mm : dict
        ``{"BX1": value, ..., "BX21": value}``: the pre-test measurements,
        None where not measured. [mm] BX1 is the overall length; BX2 and
        BX3 are, as we read the guide's list (checked for consistency with
        the door and A-post measurements BX4-BX13 behind them, not quoted),
        the distances from the rear surface of the vehicle to the front of
        the engine and to the firewall.
    after_mm : dict
        ``{"AX1": value, ..., "AX21": value}``: the same measurements after
        the test, None where not measured. [mm]
    residual_crush_m : tuple of float
        DPD1-DPD6, the damage profile distances: the residual (static)
        crush at up to six points across the front, only those given. [m]
    max_crush_m : float or None
        CRHDST, the maximum crush distance. [m]
    """

    test_mass_kg: float | None = None
    curb_mass_kg: float | None = None
    wheelbase_m: float | None = None
    length_m: float | None = None
    width_m: float | None = None
    before_mm: dict = field(default_factory=dict)
    after_mm: dict = field(default_factory=dict)
    residual_crush_m: tuple = ()
    max_crush_m: float | None = None

    def __post_init__(self):
        for name in ("test_mass_kg", "curb_mass_kg", "wheelbase_m", "length_m", "width_m"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _checked_number(name, value, positive=True))
        if self.max_crush_m is not None:
            object.__setattr__(self, "max_crush_m", _checked_number("max_crush_m", self.max_crush_m))
        # copies, so that the frozen record does not share (mutable) dicts with its caller
        for name, prefix in (("before_mm", "BX"), ("after_mm", "AX")):
            given = getattr(self, name)
            if not isinstance(given, dict):
                raise TypeError(f"{name} = {given!r}: expected a dict {{'{prefix}1': value [mm], ...}}")
            known = {f"{prefix}{i}" for i in range(1, N_MEASUREMENTS + 1)}
            unknown = sorted(map(repr, set(given) - known))
            if unknown:
                raise ValueError(f"{name} has key(s) {', '.join(unknown)}: expected "
                                 f"{prefix}1 to {prefix}{N_MEASUREMENTS}")
            object.__setattr__(self, name, {k: None if v is None else _checked_number(f"{name}[{k!r}]", v)
                                            for k, v in given.items()})
        crush = tuple(_checked_number("residual_crush_m", v) for v in self.residual_crush_m)
        if len(crush) > N_PROFILE:
            raise ValueError(f"residual_crush_m has {len(crush)} values: expected at most {N_PROFILE} (DPD1-DPD6)")
        object.__setattr__(self, "residual_crush_m", crush)

    @property
    def residual_crush_average_m(self):
        """Mean of the residual crush profile, None without one. [m]"""
        return sum(self.residual_crush_m) / len(self.residual_crush_m) if self.residual_crush_m else None

    @property
    def residual_crush_max_m(self):
        """Deepest point of the residual crush profile, None without one. [m]"""
        return max(self.residual_crush_m) if self.residual_crush_m else None

    @property
    def front_to_engine_m(self):
        """(BX1 - BX2) / 1000: front of the vehicle to the front of the engine, before the test. [m]"""
        return self._difference_m(self.before_mm, "BX1", self.before_mm, "BX2")

    @property
    def front_to_firewall_m(self):
        """(BX1 - BX3) / 1000: front of the vehicle to the firewall, before the test. [m]"""
        return self._difference_m(self.before_mm, "BX1", self.before_mm, "BX3")

    @property
    def length_change_m(self):
        """(BX1 - AX1) / 1000: how much shorter the vehicle is after the test. [m]"""
        return self._difference_m(self.before_mm, "BX1", self.after_mm, "AX1")

    def to_dict(self):
        """Every attribute and derived value, JSON-ready (floats, None, dicts, lists)."""
        return {
            "test_mass_kg": self.test_mass_kg, "curb_mass_kg": self.curb_mass_kg, "wheelbase_m": self.wheelbase_m,
            "length_m": self.length_m, "width_m": self.width_m, "before_mm": dict(self.before_mm),
            "after_mm": dict(self.after_mm), "residual_crush_m": list(self.residual_crush_m),
            "max_crush_m": self.max_crush_m, "residual_crush_average_m": self.residual_crush_average_m,
            "residual_crush_max_m": self.residual_crush_max_m, "front_to_engine_m": self.front_to_engine_m,
            "front_to_firewall_m": self.front_to_firewall_m, "length_change_m": self.length_change_m,
        }

    @staticmethod
    def _difference_m(first, key_first, second, key_second):
        a, b = first.get(key_first), second.get(key_second)
        return None if a is None or b is None else (a - b) / 1000.0


def _checked_number(name, value, positive=False):
    """`value` as a float, finite and >= 0 (> 0 if `positive`); ValueError naming `name` otherwise."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    number = float(value) if ok else math.nan
    if not (math.isfinite(number) and (number > 0 if positive else number >= 0)):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"{name} = {value!r}: expected a {kind} finite number")
    return number


@dataclass(frozen=True)
class CrashTest:
    """One crash test: what the header says, and the channels' samples on time.

    Attributes
    ----------
    source : str
        Folder or file it was read from.
    format : str
        ``"NHTSA EV5"``, ``"ISO-MME"`` or ``"pulse file"`` (`read_pulse`).
    test_number : str
    title : str or None
    test_type : str or None
        NHTSA's test type code (``"NCA"``: NCAP) or ISO-MME's "Type of the test".
    configuration : str or None
        NHTSA's test configuration code (``"VTB"``: vehicle into barrier).
    date : str or None
        Test date as written in the header.
    laboratory : str or None
    impact_speed_kmh : float or None
        Closing speed of the test. [km/h]
    test_mass_kg : float or None
        Test mass of the vehicle. [kg]
    vehicle_year : int or None
    vehicle_make, vehicle_model : str or None
        NHTSA's EV5 stores make and model as codes (``make_code``,
        ``model_code`` in ``metadata["VEHICLE"]``); the names are read from
        the test title, which NHTSA writes as "<program> - <year> <make>
        <model ...>". None when the title does not follow that form.
    barrier_type : str or None
        NHTSA's barrier commentary (its shape code in ``metadata["BARRIER"]``).
    metadata : dict
        ``{section: {field: value}}`` for the named fields of each section
        (numbers parsed), plus ``{"OCCUPANT": n, "RESTRAINT": n}`` row counts.
    records : dict
        ``{section: tuple of (line, fields)}``: every header record, as read.
    channels : pandas.DataFrame
        One row per channel the header lists, indexed by ``curve``: ``sensor``
        (type code: AC accelerometer, LC load cell, ...), ``location``,
        ``attachment``, ``axis``, ``units`` (``g``, ``N``, ...), ``units_code``
        (as in the header), ``description``, ``file``, ``loaded`` (whether
        its samples were read), ``n_samples``, ``first_time_s`` [s],
        ``time_step_s`` [s], ``initial_velocity_kmh`` [km/h],
        ``channel_status`` (primary / redundant), ``data_status``,
        ``header_line``.
    data : pandas.DataFrame
        Samples of the loaded channels on one time index ``t_s`` [s], one
        column per curve number, in the channel's units (NaN where a channel
        has no sample at that time).
    vehicle : Vehicle or None
        The tested vehicle as the header describes it: the whole EV5
        VEHICLE record, or only the mass (ISO-MME, pulse files); None if
        nothing is known.
    """

    source: str
    format: str
    test_number: str
    title: str | None
    test_type: str | None
    configuration: str | None
    date: str | None
    laboratory: str | None
    impact_speed_kmh: float | None
    test_mass_kg: float | None
    vehicle_year: int | None
    vehicle_make: str | None
    vehicle_model: str | None
    barrier_type: str | None
    metadata: dict = field(repr=False)
    records: dict = field(repr=False)
    channels: pd.DataFrame = field(repr=False)
    data: pd.DataFrame = field(repr=False)
    vehicle: Vehicle | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.vehicle is not None and not isinstance(self.vehicle, Vehicle):
            raise TypeError(f"vehicle = {self.vehicle!r}: expected a Vehicle or None")
        missing = [c for c in CHANNEL_COLUMNS if c not in self.channels.columns]
        if missing:
            raise ValueError(f"channels table lacks column(s) {', '.join(missing)}")
        loaded = list(self.channels.index[self.channels["loaded"]])
        if sorted(loaded) != sorted(self.data.columns):
            raise ValueError(f"data columns {list(self.data.columns)} differ from the loaded channels {loaded}")
        if self.data.index.name != "t_s":
            raise ValueError(f"data index is {self.data.index.name!r}, expected 't_s'")

    @property
    def impact_speed_mps(self):
        """Closing speed of the test. [m/s]"""
        return None if self.impact_speed_kmh is None else self.impact_speed_kmh / KMH_PER_MPS

    def curve(self, key):
        """The curve number of a channel, given its number or its description.

        Parameters
        ----------
        key : int or str
            A curve number, or a description: matched case-insensitively,
            first exactly, then as a part of the description.

        Raises
        ------
        KeyError
            For an unknown curve or description (naming the close ones), or
            a description several channels match (naming them).
        """
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            if int(key) not in self.channels.index:
                raise KeyError(f"curve {key} is not in the header of test {self.test_number}")
            return int(key)
        if not isinstance(key, str):
            raise TypeError(f"key = {key!r}: expected a curve number or a description")
        wanted = " ".join(key.split()).casefold()
        descriptions = {int(c): " ".join(str(d).split()).casefold() for c, d in self.channels["description"].items()}
        exact = [c for c, d in descriptions.items() if d == wanted]
        matches = exact or [c for c, d in descriptions.items() if wanted in d]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise KeyError(f"{key!r} is ambiguous in test {self.test_number}; candidates: {self._named(matches)}")
        close = difflib.get_close_matches(wanted, list(descriptions.values()), n=5, cutoff=0.6)
        near = [c for c, d in descriptions.items() if d in close]
        hint = f"; close: {self._named(near)}" if near else f"; loaded channels: {self._named(self.data.columns)}"
        raise KeyError(f"no channel {key!r} in test {self.test_number}{hint}")

    def signal(self, key):
        """The samples of one channel, on time.

        Parameters
        ----------
        key : int or str
            Curve number or description (see `curve`).

        Returns
        -------
        pandas.Series
            Indexed by ``t_s`` [s], named after the channel's description,
            with ``attrs`` ``curve``, ``units`` and ``description``.

        Raises
        ------
        KeyError
            See `curve`; also for a channel the header lists whose file was
            not read.
        """
        curve = self.curve(key)
        row = self.channels.loc[curve]
        if not row["loaded"]:
            # absent from the folder (a partial download), or left out by read_nhtsa's curves
            where = Path(self.source) / row["file"]
            why = "no such file" if not where.exists() else "not among the curves read"
            raise KeyError(f"curve {curve} ({row['description']}) is listed in the header of test "
                           f"{self.test_number}, but its file {row['file']} was not read: expected {where} "
                           f"read with the test ({why})")
        series = self.data[curve].dropna().rename(row["description"])
        series.attrs.update(curve=curve, units=row["units"], description=row["description"])
        return series

    def _named(self, curves):
        return ", ".join(f"{int(c)} ({self.channels.loc[c, 'description']})" for c in curves)


def read_nhtsa(folder, curves=None):
    """Read an NHTSA vehicle test: its EV5 header and its ASCII X-Y channel files.

    Parameters
    ----------
    folder : str or Path
        Folder holding one ``*.EV5`` header and the channel files
        ``<stem>.<curve>`` (e.g. ``v10146.093``).
    curves : iterable of int, optional
        Channels to read; each must be listed in the header and its file
        must be in the folder. By default every channel file present in the
        folder is read (NHTSA folders are often partial downloads), and each
        must be listed in the header.

    Returns
    -------
    CrashTest

    Raises
    ------
    CrashTestError
        For a missing, truncated or malformed file, naming the file, the
        line and what was expected.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise CrashTestError(folder, None, "a folder holding an NHTSA .EV5 header and its channel files")
    headers = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() == ".ev5")
    if len(headers) != 1:
        found = ", ".join(p.name for p in headers) if headers else "none"
        raise CrashTestError(folder, None, "exactly one .EV5 header file", found)
    header = _read_ev5(headers[0])
    instruments = header["instrumentation"]

    stem = headers[0].stem
    present = {}
    for p in folder.iterdir():
        match = re.fullmatch(re.escape(stem) + r"\.(\d+)", p.name, flags=re.IGNORECASE)
        if p.is_file() and match:
            present[int(match.group(1))] = p
    if curves is None:
        wanted = sorted(present)
        for curve in wanted:
            if curve not in instruments:
                raise CrashTestError(present[curve], None,
                                     f"a channel listed in the INSTRUMENTATION section of {headers[0].name}",
                                     f"curve {curve}, which it does not list")
    else:
        wanted = []
        for curve in curves:
            if curve not in instruments:
                raise CrashTestError(headers[0], None, f"curve {curve} in the INSTRUMENTATION section",
                                     "no such curve")
            if curve not in present:
                raise CrashTestError(folder / f"{stem}.{curve:03d}", None,
                                     f"the channel file of curve {curve}, which {headers[0].name} lists "
                                     f"on line {instruments[curve]['header_line']}", "no such file")
            wanted.append(int(curve))
        wanted = sorted(set(wanted))

    columns = {}
    for curve in wanted:
        columns[curve] = _read_xy(present[curve], instruments[curve], headers[0].name)

    rows = []
    for curve, ins in instruments.items():
        rows.append({
            "curve": curve, "sensor": ins["sensor"], "location": ins["location"], "attachment": ins["attachment"],
            "axis": ins["axis"], "units": UNITS.get(ins["units_code"], ins["units_code"]),
            "units_code": ins["units_code"], "description": ins["description"],
            "file": present[curve].name if curve in present else f"{stem}.{curve:03d}",
            "loaded": curve in columns, "n_samples": ins["last_point"] - ins["first_point"] + 1,
            "first_time_s": ins["first_point"] * ins["time_step_us"] / 1e6,
            "time_step_s": ins["time_step_us"] / 1e6, "initial_velocity_kmh": ins["initial_velocity_kmh"],
            "channel_status": CHANNEL_STATUS.get(ins["channel_status"], ins["channel_status"]),
            "data_status": ins["data_status"], "header_line": ins["header_line"],
        })
    channels = pd.DataFrame(rows).set_index("curve")

    test = header["metadata"]["TEST"]
    vehicle = header["metadata"]["VEHICLE"]
    barrier = header["metadata"].get("BARRIER", {})
    make, model = _make_model(test.get("title"), vehicle.get("year"))
    return CrashTest(
        source=str(folder), format="NHTSA EV5", test_number=header["test_number"] or _digits(stem),
        title=test.get("title"), test_type=test.get("test_type"), configuration=test.get("configuration"),
        date=test.get("date"), laboratory=test.get("laboratory"), impact_speed_kmh=test.get("closing_speed_kmh"),
        test_mass_kg=vehicle.get("test_weight_kg"), vehicle_year=vehicle.get("year"), vehicle_make=make,
        vehicle_model=model, barrier_type=barrier.get("commentary") or barrier.get("shape"),
        metadata=header["metadata"], records=header["records"], channels=channels, data=_on_time(columns),
        vehicle=header["vehicle"],
    )


def _read_ev5(path):
    """Sections, named fields and instrumentation rows of an EV5 header."""
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise CrashTestError(path, None, "a readable EV5 header", str(error)) from None
    # an editor saving "UTF-8 with BOM" puts one before the first line; it is no part of the header
    text = raw.removeprefix(UTF8_BOM).decode("latin-1")
    records = {}
    section = None
    test_number = None
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            found = re.search(r"Test Number:\s*(\d+)", stripped)
            test_number = test_number or (found.group(1) if found else None)
            continue
        marker = re.fullmatch(r"-{3,}\s*([A-Z0-9 ]+?)\s*-{3,}", stripped)
        if marker:
            section = marker.group(1)
            if section in records:
                raise CrashTestError(path, number, f"one {section} section", "a second one")
            if section not in ("EV5", "END"):
                records[section] = []
            continue
        if section is None or section in ("EV5", "END"):
            raise CrashTestError(path, number, "a '----- SECTION -----' line before any record", line[:60])
        records[section].append((number, tuple(f.strip() for f in line.split("|"))))
    for name in REQUIRED_SECTIONS:
        if name not in records:
            raise CrashTestError(path, None, f"a '----- {name} -----' section",
                                 f"sections {', '.join(records) or 'none'}")
        if not records[name]:
            raise CrashTestError(path, None, f"at least one record in the {name} section", "none")

    metadata = {}
    for name, fields, least in (("TEST", TEST_FIELDS, len(TEST_FIELDS)),
                                ("VEHICLE", VEHICLE_FIELDS, _VEHICLE_MIN_FIELDS),
                                ("BARRIER", BARRIER_FIELDS, len(BARRIER_FIELDS))):
        if name not in records:
            continue
        line, values = records[name][0]
        if len(values) < least:
            raise CrashTestError(path, line, f"at least {least} '|'-separated fields in the {name} record",
                                 f"{len(values)} fields")
        # fields a shorter (older) record lacks are None
        values = values + ("",) * (len(fields) - len(values))
        metadata[name] = {key: _field(path, line, key, value, code=code, position=number)
                          for number, ((key, code), value) in enumerate(zip(fields, values), start=1)
                          if key is not None}
    for name in ("OCCUPANT", "RESTRAINT"):
        metadata[name] = len(records.get(name, ()))

    instrumentation = {}
    n_fields = len(INSTRUMENTATION_FIELDS)
    for line, values in records["INSTRUMENTATION"]:
        if len(values) < n_fields:
            raise CrashTestError(path, line, f"{n_fields} '|'-separated fields in an INSTRUMENTATION record",
                                 f"{len(values)} fields")
        # the description is the last field and may itself hold a '|'
        values = values[:n_fields - 1] + ("|".join(values[n_fields - 1:]),)
        row = {key: _field(path, line, key, value) for (key, _), value in zip(INSTRUMENTATION_FIELDS, values)}
        for key in ("curve", "first_point", "last_point", "time_step_us"):
            if not isinstance(row[key], (int, float)):
                raise CrashTestError(path, line, f"a number in field {key} of an INSTRUMENTATION record", row[key])
        row["curve"] = int(row["curve"])
        if row["curve"] in instrumentation:
            raise CrashTestError(path, line, f"curve {row['curve']} listed once",
                                 f"a second row (first on line {instrumentation[row['curve']]['header_line']})")
        if row["last_point"] < row["first_point"] or row["time_step_us"] <= 0:
            raise CrashTestError(path, line, "first point <= last point and a positive time step",
                                 f"{row['first_point']}, {row['last_point']}, {row['time_step_us']} us")
        row["header_line"] = line
        instrumentation[row["curve"]] = row
    metadata["INSTRUMENTATION"] = len(instrumentation)
    vehicle = _nhtsa_vehicle(path, records["VEHICLE"][0][0], metadata["VEHICLE"])
    return {"test_number": test_number, "records": {k: tuple(v) for k, v in records.items()},
            "metadata": metadata, "instrumentation": instrumentation, "vehicle": vehicle}


_INTEGER_FIELDS = {"year", "vehicle", "curve", "first_point", "last_point", "total_curves", "percent_of_range"}
_NUMBER_FIELDS = {"closing_speed_kmh", "impact_angle_deg", "temperature_c", "test_weight_kg", "curb_weight_kg",
                  "wheelbase_mm", "length_mm", "width_mm", "engine_displacement_l", "prefilter_hz",
                  "instrument_range", "initial_velocity_kmh", "time_step_us", "angle_deg", "cg_mm",
                  "vehicle_speed_kmh", "crab_angle_deg", "pdof_deg", "contact_length_mm", "damage_offset_mm"}
# Lengths measured on the vehicle: numbers, never negative. [mm]
_MEASUREMENT_FIELDS = {key for key, _ in VEHICLE_FIELDS if key and key[:2] in ("bx", "ax", "dp")} | {"max_crush_mm"}


def _field(path, line, key, value, code=None, position=None):
    """A header field as text, or as a number for the numeric fields (blank: None)."""
    if value == "":
        return None
    if key in _MEASUREMENT_FIELDS:
        label = f"{key} ({code}, field {position} of the VEHICLE record)"
        try:
            length = float(value)
        except ValueError:
            raise CrashTestError(path, line, f"a number [mm] in field {label}", value) from None
        if not (math.isfinite(length) and length >= 0):
            raise CrashTestError(path, line, f"a finite, non-negative number [mm] in field {label}", value)
        return length
    if key in _INTEGER_FIELDS or key in _NUMBER_FIELDS:
        try:
            number = float(value)
        except ValueError:
            raise CrashTestError(path, line, f"a number in field {key}", value) from None
        if not math.isfinite(number):
            raise CrashTestError(path, line, f"a finite number in field {key}", value)
        if key in _INTEGER_FIELDS:
            if number != int(number):
                raise CrashTestError(path, line, f"a whole number in field {key}", value)
            return int(number)
        return number
    return value


def _nhtsa_vehicle(path, line, fields):
    """The `Vehicle` of an EV5 VEHICLE record's named fields (on `line` of `path`)."""

    def given(key):
        value = fields.get(key)
        if value is not None and value < 0:
            raise CrashTestError(path, line, f"a non-negative number in field {key}", value)
        return value or None  # 0: not given

    def metres(key):
        value = given(key)
        return None if value is None else value / 1000.0

    def measured(prefix):
        # 0 is how the record says "not measured"
        return {f"{prefix.upper()}{i}": fields.get(f"{prefix}{i}_mm") or None for i in range(1, N_MEASUREMENTS + 1)}

    profile = [(i, fields.get(f"dpd{i}_mm")) for i in range(1, N_PROFILE + 1)]
    profile = [(i, value) for i, value in profile if value is not None]
    deepest = fields.get("max_crush_mm") or None  # 0: not measured, nothing to hold the profile against
    if deepest is not None:
        # 1 mm: the profile and CRHDST are whole millimetres, measured separately
        deeper = [f"DPD{i} = {value:g} mm" for i, value in profile if value > deepest + 1.0]
        if deeper:
            raise CrashTestError(path, line, f"damage profile distances DPD1-DPD6 (fields 48-53), none deeper than "
                                 f"CRHDST (field 57: {deepest:g} mm) by more than 1 mm", ", ".join(deeper))
    return Vehicle(
        test_mass_kg=given("test_weight_kg"), curb_mass_kg=given("curb_weight_kg"),
        wheelbase_m=metres("wheelbase_mm"), length_m=metres("length_mm"), width_m=metres("width_mm"),
        before_mm=measured("bx"), after_mm=measured("ax"),
        residual_crush_m=tuple(value / 1000.0 for _, value in profile),
        max_crush_m=None if deepest is None else deepest / 1000.0,
    )


def _read_xy(path, ins, header_name):
    """One ASCII X-Y channel file, checked line by line against its header row."""
    expected_n = ins["last_point"] - ins["first_point"] + 1
    step = ins["time_step_us"] / 1e6
    first = ins["first_point"] * step
    source = f"{header_name} line {ins['header_line']}"
    try:
        lines = path.read_text(encoding="latin-1").splitlines()
    except OSError as error:
        raise CrashTestError(path, None, "a readable channel file", str(error)) from None
    while lines and not lines[-1].strip():  # a trailing newline (or several) is not a sample
        lines.pop()
    times = np.empty(len(lines))
    values = np.empty(len(lines))
    for i, line in enumerate(lines):
        parts = line.split()
        if len(parts) != 2:
            raise CrashTestError(path, i + 1, "two columns: time [s] and value", line)
        try:
            times[i], values[i] = float(parts[0]), float(parts[1])
        except ValueError:
            raise CrashTestError(path, i + 1, "two numbers: time [s] and value", line) from None
        if not (math.isfinite(times[i]) and math.isfinite(values[i])):
            raise CrashTestError(path, i + 1, "finite numbers", line)
        nominal = (ins["first_point"] + i) * step
        if abs(times[i] - nominal) > _TIME_TOLERANCE_S:
            raise CrashTestError(path, i + 1, f"time {nominal:.6f} s (sample {i + 1} from {first:g} s every "
                                 f"{step:g} s, as {source} says)", line)
    if len(lines) != expected_n:
        raise CrashTestError(path, len(lines) + 1 if len(lines) < expected_n else expected_n + 1,
                             f"{expected_n} samples (points {ins['first_point']} to {ins['last_point']}, "
                             f"as {source} says)", f"{len(lines)} samples")
    # the nominal grid (point number x step, so t = 0 is exactly 0), not the 6-decimal print
    points = np.arange(ins["first_point"], ins["last_point"] + 1)
    return pd.Series(values, index=pd.Index(points * step, name="t_s"))


def _on_time(columns):
    if not columns:
        return pd.DataFrame(index=pd.Index([], dtype=float, name="t_s"))
    frame = pd.concat(columns, axis=1).sort_index()
    frame.index.name = "t_s"
    return frame


def _make_model(title, year):
    """Make and model from an NHTSA title such as 'NCAP - 2018 TOYOTA CAMRY LE 4-DOOR SEDAN'."""
    if not title or year is None:
        return None, None
    found = re.search(rf"\b{int(year)}\s+(\S+)\s+(.+)$", title)
    return (found.group(1), found.group(2).strip()) if found else (None, None)


def _digits(text):
    found = re.search(r"\d+", text)
    return found.group(0) if found else text


def read_isomme(path):
    """Read an ISO-MME test (folder, .mme, .zip or .tar) through ``pyisomme``.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    CrashTest
        Curves are numbered as the .chn file numbers the channels
        (``<test>.001`` is curve 1). ``location`` is the channel code's test
        object, position and locations, ``sensor`` its physical dimension,
        ``axis`` its direction; the impact speed is "Velocity test object 1"
        [m/s] and the test mass "Mass test object 1" [kg].

    Raises
    ------
    CrashTestError
        Naming the file at fault: a missing path; what pyisomme cannot parse (its
        ``MalformedFileError`` among them); a header without a finite, positive
        "Velocity test object 1" or "Mass test object 1" (a binary or empty .mme
        has neither); no channel listed; a channel the .chn lists whose file is
        missing; a channel with another number of samples than its "Number of
        samples", a non-finite sample, or no time axis.
    ImportError
        If ``pyisomme`` is not installed (see the README: its pins cannot be
        resolved beside this project's, so it is installed without them).
    """
    import logging

    path = Path(path)
    if not path.exists():
        raise CrashTestError(path, None, "an ISO-MME folder, .mme, .zip or .tar file", "no such path")
    try:
        import pyisomme
    except ImportError as error:
        raise ImportError("lms.crashtests.read.read_isomme needs pyisomme: "
                          "python3 -m pip install --no-deps 'pyisomme>=1.1,<2' (and the project's 'isomme' "
                          "extra for its own dependencies)") from error
    root = _isomme_root(path)
    log = logging.getLogger("pyisomme")
    level = log.level
    log.setLevel(logging.CRITICAL + 1)  # what it logs and carries on from is checked below, and refused in one error
    try:
        iso = pyisomme.Isomme().read(path)
    except (OSError, ValueError, NotImplementedError, pyisomme.PyisommeError) as error:
        raise CrashTestError(_isomme_failed(path, root, error), None, "a readable ISO-MME test",
                             " ".join(str(error).split())) from None
    finally:
        log.setLevel(level)
    _check_isomme(iso, path, root)

    def info(*labels):
        value = iso.get_test_info(*labels)
        return None if value in (None, "NOVALUE") else value

    columns, rows = {}, []
    for number, channel in enumerate(iso.channels, start=1):
        code = str(channel.code)
        description = channel.get_info("Name of the channel") or code
        file = f"Channel/{iso.test_number}.{number:03d}"
        step = dict(channel.info).get("Sampling interval")
        if step is None and channel.get_info("Reference channel") in (None, "implicit"):
            # pyisomme falls back to the sample number as time; a pulse on that axis is meaningless
            raise CrashTestError(_isomme_file(path, root, file), None, "'Time of first sample' and 'Sampling "
                                 "interval' (or an explicit reference channel)", "neither")
        data = channel.data.iloc[:, 0].astype(float)
        t = data.index.to_numpy(dtype=float)
        columns[number] = pd.Series(data.to_numpy(), index=pd.Index(t, name="t_s"))
        units = channel.get_info("Unit")
        rows.append({
            "curve": number, "sensor": code[12:14], "location": code[:12], "attachment": code[2:6],
            "axis": code[14], "units": str(units if isinstance(units, str) else channel.unit), "units_code": code,
            "description": str(description), "file": file, "loaded": True, "n_samples": len(t),
            "first_time_s": float(t[0]), "time_step_s": float(np.mean(np.diff(t))) if len(t) > 1 else math.nan,
            "initial_velocity_kmh": None, "channel_status": None, "data_status": None, "header_line": None,
        })
    channels = pd.DataFrame(rows, columns=("curve",) + CHANNEL_COLUMNS).set_index("curve")
    channels["loaded"] = channels["loaded"].astype(bool)
    speed = info("Velocity test object 1")
    mass = info("Mass test object 1")
    mass = None if mass is None else float(mass)
    return CrashTest(
        source=str(path), format="ISO-MME", test_number=str(iso.test_number), title=info("Title"),
        test_type=info("Type of the test"), configuration=info("Subtype of the test"),
        date=None if info("Date of the test") is None else str(info("Date of the test")),
        laboratory=info("Laboratory name"),
        impact_speed_kmh=None if speed is None else float(speed) * KMH_PER_MPS,
        test_mass_kg=mass, vehicle_year=None,
        vehicle_make=info("Make of test object 1", "Manufacturer of test object 1"),
        vehicle_model=info("Name of test object 1"), barrier_type=info("Name of test object 2"),
        metadata={"TEST": dict(iso.test_info)}, records={}, channels=channels, data=_on_time(columns),
        vehicle=Vehicle(test_mass_kg=mass) if mass is not None and math.isfinite(mass) and mass > 0 else None,
    )


def _isomme_root(path):
    """The folder the names of an ISO-MME test's files are relative to (that of its .mme), or None in an archive."""
    if path.is_dir():
        found = sorted(path.rglob("*.[mM][mM][eE]"))
        if len(found) > 1:  # pyisomme would raise a bare Exception
            raise CrashTestError(path, None, "one .mme file in the folder",
                                 ", ".join(str(p.relative_to(path)) for p in found))
        return found[0].parent if found else path
    if path.suffix.lower() == ".mme":
        return path.parent
    if path.suffix.lower() == ".chn" or re.fullmatch(r"\.\d+", path.suffix):
        return path.parent.parent
    return None


def _isomme_file(path, root, relative):
    """A file of an ISO-MME test as a message names it: its path, or the archive and the member."""
    return str(root / relative) if root is not None else f"{path} ({relative})"


def _isomme_failed(path, root, error):
    """The file a pyisomme error is about: the channel file its '[<channel code>]' names, else `path`."""
    found = re.match(r"\[(\w{16})\]", str(error))
    if not found or root is None:
        return path
    for chn in sorted(root.glob("Channel/*.[cC][hH][nN]")):
        for line in chn.read_bytes().decode("latin-1").splitlines():
            name, _, value = line.partition(":")
            number = re.fullmatch(r"Name of channel (\d+)", name.strip())
            if number and value.split("/")[0].strip() == found[1]:
                return chn.with_name(f"{chn.stem}.{number[1]}")
    return path


def _isomme_line(root, relative, label):
    """The line of `label` in a test's header file (None in an archive, or if it is not there)."""
    if root is None:
        return None
    try:
        text = (root / relative).read_bytes().decode("latin-1")
    except OSError:
        return None
    for number, line in enumerate(text.splitlines(), start=1):
        if line.split(":", 1)[0].strip() == label:
            return number
    return None


def _check_isomme(iso, path, root):
    """Refuse what pyisomme read and carried on from: a CrashTestError naming the file, key or channel."""
    import fnmatch

    mme = f"{iso.test_number}.mme"
    if root is not None:  # the .mme as spelled on disk
        mme = next((p.name for p in sorted(root.glob("*.[mM][mM][eE]"))), mme)
    if not len(iso.test_info):
        raise CrashTestError(_isomme_file(path, root, mme), None, "an ISO-MME header of 'name :value' lines",
                             "none that parse (an empty or binary file)")
    for label, unit in (("Velocity test object 1", "m/s"), ("Mass test object 1", "kg")):
        value = iso.test_info.get(label)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
        if not ok:
            raise CrashTestError(_isomme_file(path, root, mme), _isomme_line(root, mme, label),
                                 f"{label!r}, a finite number > 0 [{unit}]", "none" if value is None else value)
    chn = f"Channel/{iso.test_number}.chn"
    listing = iso.channel_info or {}
    listed = fnmatch.filter(listing.keys(), "Name of channel *")
    if not listed:
        raise CrashTestError(_isomme_file(path, root, chn), None, "at least one channel ('Name of channel 001 "
                             ":<code> / <name>')", "no .chn file" if iso.channel_info is None else "none")
    count = listing.get("Number of channels")
    if count is not None and count != len(listed):
        raise CrashTestError(_isomme_file(path, root, chn), _isomme_line(root, chn, "Number of channels"),
                             f"'Number of channels' equal to the {len(listed)} channel(s) it names", count)
    returned = [str(c.code) for c in iso.channels]
    for key in listed:  # pyisomme skips a listed channel whose file is missing and keeps the others in order
        code = str(listing[key]).split()[0].split("/")[0]
        if returned and returned[0] == code:
            returned.pop(0)
            continue
        number = key.rsplit(" ", 1)[-1]
        raise CrashTestError(_isomme_file(path, root, f"Channel/{iso.test_number}.{number}"), None,
                             f"the channel file of {code}, which {chn} lists as {key!r}", "no such file")
    for number, channel in enumerate(iso.channels, start=1):
        file = _isomme_file(path, root, f"Channel/{iso.test_number}.{number:03d}")
        promised = channel.info.get("Number of samples")
        values = channel.data.iloc[:, 0].to_numpy(dtype=float)
        if promised is not None and (isinstance(promised, bool) or not isinstance(promised, int)):
            raise CrashTestError(file, None, "'Number of samples', an integer", promised)
        if promised is not None and promised != len(values):
            raise CrashTestError(file, None, f"{promised} samples, as its 'Number of samples' says",
                                 f"{len(values)} samples")
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            i = int(bad[0])
            raise CrashTestError(file, None, "finite samples",
                                 f"{values[i]} at sample {i + 1} (t = {float(channel.data.index[i]):g} s)")


# -- pulse files ------------------------------------------------------------------------------------------

# Units a pulse file may be in ("g": standard gravity, 9.80665 m/s^2, as lms.crashtests.pulse).
PULSE_UNITS = ("g", "m/s2")
PULSE_CHANNEL = "BODY X"
# Spellings of the units in a header's value column name (compared lower-case, as whole words).
_G_WORDS = {"g", "gs", "g's", "g’s"}
_MPS2_WORDS = {"m/s2", "m/s^2", "m/s²", "m/s**2", "m/s/s", "mps2", "ms^-2"}
_MS_WORDS = {"ms", "msec"}
# A decimal number as a cell spells it; nan and inf spelled as Python reads them are "not finite".
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_NOT_FINITE = re.compile(r"[+-]?(nan|inf|infinity)", flags=re.IGNORECASE)
# Sampling a pulse file must meet: J211's CFC 60 wants well over 600 Hz, a crash pulse is ~100 ms.
_PULSE_MIN_RATE_HZ = 2000.0
_PULSE_MIN_SAMPLES = 100
_PULSE_TIME_TOLERANCE_S = 1e-6
_PULSE_RELATIVE_TOLERANCE = 1e-3
# |delta-V| / V0 a pulse in the right units gives: 1 + e, e the restitution; loose, as the raw record is biased.
_DELTA_V_RATIO = (0.7, 2.0)


def read_pulse(path, *, mass_kg, speed_kmh, units=None, test_number=None):
    """Read a single acceleration channel (a pulse file) as a one-channel crash test.

    Parameters
    ----------
    path : str or Path
        A text file of two columns, time [s] and acceleration: NHTSA's
        "tsv" channel download (tab-separated, no header), a CSV (``,`` or
        ``;``) or a whitespace-separated table, with at most one header
        line (a line none of whose cells is a number). A header whose value
        column names its units (``accel_g``, ``a [G'S]``, ``a [m/s^2]``,
        ``mps2``, ...) gives them. UTF-8, a byte-order mark allowed.
    mass_kg : float
        Test mass of the vehicle. [kg]
    speed_kmh : float
        Impact speed. [km/h]
    units : {"g", "m/s2"}, optional
        Units of the values. By default the header's; without one, the
        units in which the velocity change -∫ a dt over t >= 0 lies within
        0.7 to 2.0 times the impact speed (a velocity change is V0 plus the
        rebound).
    test_number : str, optional
        Default: the digits of the file name without leading zeros
        (``v02320tsv.078`` is test ``"2320"``), or its stem if it has none.

    Returns
    -------
    CrashTest
        Format ``"pulse file"``: one loaded channel, curve 1, description
        ``"BODY X"`` (sensor ``AC``, axis ``XG``), in g, on ``t_s`` [s]
        (the nominal sample grid, time zero exactly a sample when the file
        has it), with the sign of NHTSA's vehicle X axis (forward positive:
        the crash deceleration is negative). A file whose integral over
        t >= 0 is positive holds the deceleration positive; it is flipped.
        ``metadata["PULSE"]`` says what was read: ``units``,
        ``units_inferred``, ``sign`` (``"X acceleration (NHTSA)"`` or
        ``"deceleration positive (flipped)"``), ``header``,
        ``delimiter``, ``delta_v_mps`` (``{"g": ..., "m/s2": ...}``: the
        velocity change of the raw samples over t >= 0 read in each unit,
        [m/s]). `CrashTest.vehicle` holds the mass alone.

    Raises
    ------
    CrashTestError
        For a missing, empty, binary or malformed file, naming the file, the
        line and what was expected: not two columns, a cell that is not a
        finite number, a second header line, times not strictly increasing,
        not uniformly spaced (1e-6 s or 1e-3 of the step), sampled below
        2 kHz, fewer than 100 samples, a record that does not span time
        zero; or units that cannot be inferred.
    ValueError
        For a mass or speed that is not a positive finite number, or
        unknown `units`.
    """
    from .pulse import STANDARD_GRAVITY  # lms.crashtests.pulse loads scipy: only when a pulse is read

    mass_kg = _positive_argument("mass_kg", mass_kg, "kg")
    speed_kmh = _positive_argument("speed_kmh", speed_kmh, "km/h")
    if units is not None and units not in PULSE_UNITS:
        raise ValueError(f"units = {units!r}: expected one of {', '.join(map(repr, PULSE_UNITS))} or None")
    path = Path(path)
    lines = _text_lines(path)
    delimiter, header, rows = _pulse_rows(path, lines)
    named = None if header is None else _header_units(path, header)
    if named is not None and units is not None and named != units:
        raise CrashTestError(path, header[0], f"a value column in {units!r}, as units={units!r} says", header[2])
    t, x = _pulse_samples(path, rows)
    t = _pulse_grid(path, t, [number for number, _ in rows])

    # the sign: NHTSA's X axis points forward, so a crash into a barrier integrates negative from t = 0
    after = t >= 0.0
    area = float(np.sum(0.5 * (x[after][1:] + x[after][:-1]) * np.diff(t[after])))
    flipped = area > 0
    if flipped:
        x, area = -x, -area
    delta_v = {"g": -area * STANDARD_GRAVITY, "m/s2": -area}  # [m/s]
    v0 = speed_kmh / KMH_PER_MPS
    inferred = units is None and named is None
    if inferred:
        low, high = _DELTA_V_RATIO
        fits = [u for u in PULSE_UNITS if low <= delta_v[u] / v0 <= high]
        if len(fits) != 1:
            raise CrashTestError(path, None, "units that give a velocity change near the impact speed: pass "
                                 "units='g' or 'm/s2' (lms fit --channel-units)",
                                 found=f"a velocity change of {delta_v['g']:.4g} m/s read as g, "
                                 f"{delta_v['m/s2']:.4g} m/s read as m/s2, for an impact speed of {v0:.4g} m/s "
                                 f"(expected {low:g} to {high:g} times it)")
        units = fits[0]
    units = units or named
    low, high = _DELTA_V_RATIO
    if not low <= delta_v[units] / v0 <= high:  # units given (or named in the header) are held to the same check
        raise CrashTestError(path, None, f"values in {units} that give a velocity change near the impact speed "
                             f"({low:g} to {high:g} times {v0:.4g} m/s)",
                             found=f"{delta_v[units]:.4g} m/s read as {units} (as the other unit: "
                             f"{delta_v['m/s2' if units == 'g' else 'g']:.4g} m/s): are the units or the speed wrong?")
    values_g = x if units == "g" else x / STANDARD_GRAVITY

    step = float((t[-1] - t[0]) / (t.size - 1))
    channels = pd.DataFrame([{
        "curve": 1, "sensor": "AC", "location": None, "attachment": None, "axis": "XG", "units": "g",
        "units_code": units, "description": PULSE_CHANNEL, "file": path.name, "loaded": True, "n_samples": int(t.size),
        "first_time_s": float(t[0]), "time_step_s": step, "initial_velocity_kmh": speed_kmh,
        "channel_status": "primary", "data_status": None, "header_line": None if header is None else header[0],
    }]).set_index("curve")
    metadata = {"PULSE": {
        "file": path.name, "units": units, "units_inferred": inferred,
        "sign": "deceleration positive (flipped)" if flipped else "X acceleration (NHTSA)",
        "header": None if header is None else header[3], "delimiter": _DELIMITER_NAMES[delimiter],
        "delta_v_mps": delta_v, "n_samples": int(t.size), "first_time_s": float(t[0]), "time_step_s": step,
        "mass_kg": mass_kg, "speed_kmh": speed_kmh,
    }}
    if test_number is None:
        digits = re.search(r"\d+", path.stem)
        test_number = (digits.group(0).lstrip("0") or "0") if digits else path.stem
    return CrashTest(
        source=str(path), format="pulse file", test_number=str(test_number), title=None, test_type=None,
        configuration=None, date=None, laboratory=None, impact_speed_kmh=speed_kmh, test_mass_kg=mass_kg,
        vehicle_year=None, vehicle_make=None, vehicle_model=None, barrier_type=None, metadata=metadata, records={},
        channels=channels, data=_on_time({1: pd.Series(values_g, index=pd.Index(t, name="t_s"))}),
        vehicle=Vehicle(test_mass_kg=mass_kg),
    )


_DELIMITER_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}


def _positive_argument(name, value, unit):
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (ok and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: expected a positive finite number [{unit}]")
    return float(value)


def _text_lines(path):
    """``[(line number, text)]`` of the non-blank lines of a UTF-8 text file."""
    if not path.exists():
        raise CrashTestError(path, None, "a pulse file: time [s] and acceleration columns", "no such file")
    if not path.is_file():
        raise CrashTestError(path, None, "a pulse file: time [s] and acceleration columns", "a directory"
                             if path.is_dir() else "not a regular file")
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise CrashTestError(path, None, "a readable pulse file", str(error)) from None
    raw = raw.removeprefix(UTF8_BOM)
    if b"\x00" in raw:
        at = raw.index(b"\x00")
        raise CrashTestError(path, raw.count(b"\n", 0, at) + 1, "a text file of time [s] and acceleration",
                             "binary data (a NUL byte)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise CrashTestError(path, raw.count(b"\n", 0, error.start) + 1, "UTF-8 text of time [s] and acceleration",
                             f"byte 0x{raw[error.start]:02x}, which is not UTF-8") from None
    # split on line feeds only, so that line numbers are an editor's
    lines = [(n, line.rstrip("\r")) for n, line in enumerate(text.split("\n"), start=1)]
    lines = [(n, line) for n, line in lines if line.strip()]
    if not lines:
        raise CrashTestError(path, None, "samples: lines of time [s] and acceleration", "an empty file")
    return lines


def _delimiter(text):
    for delimiter in ("\t", ";", ","):
        if delimiter in text:
            return delimiter
    return None


def _cells(text, delimiter, header=False):
    if delimiter is not None:
        return [cell.strip() for cell in text.split(delimiter)]
    if header:
        # names such as "t [s]  a [g]": columns parted by a tab or by two spaces or more
        wide = [cell for cell in re.split(r"\t|\s{2,}", text.strip()) if cell]
        if len(wide) == 2:
            return wide
    return text.split()


def _is_number(cell):
    return bool(_NUMBER.fullmatch(cell) or _NOT_FINITE.fullmatch(cell))


def _pulse_rows(path, lines):
    """Delimiter, header ``(line, time name, value name, text)`` or None, and ``[(line, cells)]`` of the samples."""
    first_number, first = lines[0]
    header = None
    if not any(_is_number(cell) for cell in _cells(first, _delimiter(first), header=True)):
        if len(lines) < 2:
            raise CrashTestError(path, None, "samples after the header line", "a header alone")
        delimiter = _delimiter(lines[1][1])
        names = _cells(first, delimiter, header=True)
        if len(names) != 2:
            raise CrashTestError(path, first_number, f"a header naming two columns, time and acceleration, "
                                 f"separated as the samples are ({_DELIMITER_NAMES[delimiter]})", first)
        header = (first_number, names[0], names[1], first)
        lines = lines[1:]
    else:
        delimiter = _delimiter(first)
    return delimiter, header, [(number, _cells(text, delimiter)) for number, text in lines]


def _header_units(path, header):
    """The units a header names for the values ("g", "m/s2"), or None if it names none."""
    line, time_name, value_name, _ = header

    def words(name):
        return set(re.findall(r"[a-z0-9/^'’²*]+", name.lower()))

    if words(time_name) & _MS_WORDS:
        raise CrashTestError(path, line, "time in seconds in the first column", time_name)
    named = [u for u, spellings in (("g", _G_WORDS), ("m/s2", _MPS2_WORDS)) if words(value_name) & spellings]
    if len(named) > 1:
        raise CrashTestError(path, line, "one unit, g or m/s2, in the name of the value column", value_name)
    return named[0] if named else None


def _pulse_samples(path, rows):
    """Times [s] and values, each line two finite numbers."""
    t = np.empty(len(rows))
    x = np.empty(len(rows))
    for i, (line, cells) in enumerate(rows):
        shown = " | ".join(cells)
        if len(cells) != 2:
            expected = "two columns: time [s] and acceleration"
            if i == 0:
                expected += " (or one header line of column names)"
            raise CrashTestError(path, line, expected, f"{len(cells)} column{'s' * (len(cells) != 1)}: {shown}")
        if not all(_is_number(cell) for cell in cells):
            raise CrashTestError(path, line, "two numbers (with a decimal point): time [s] and acceleration", shown)
        t[i], x[i] = float(cells[0]), float(cells[1])
        if not (math.isfinite(t[i]) and math.isfinite(x[i])):
            raise CrashTestError(path, line, "finite numbers: time [s] and acceleration", shown)
    return t, x


def _pulse_grid(path, t, lines):
    """The nominal sample times of a pulse file, after checking its sampling line by line."""
    n = t.size
    if n < _PULSE_MIN_SAMPLES:
        raise CrashTestError(path, None, f"at least {_PULSE_MIN_SAMPLES} samples", f"{n} samples")
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise CrashTestError(path, lines[k], f"times strictly increasing: after {t[k - 1]:g} s",
                             f"{t[k]:g} s")
    # the mean step, not the most frequent one: times printed rounded alternate between two steps
    step = float((t[-1] - t[0]) / (n - 1))
    tolerance = max(_PULSE_TIME_TOLERANCE_S, _PULSE_RELATIVE_TOLERANCE * step)
    bad = np.flatnonzero(np.abs(steps - step) > tolerance)
    if bad.size:
        k = int(bad[0]) + 1
        raise CrashTestError(path, lines[k], f"uniformly spaced times, {step:g} s apart (within {tolerance:g} s): "
                             f"after {t[k - 1]:g} s", f"{t[k]:g} s")
    # small deviations must not add up to a drift off the grid the samples are put on
    off = np.flatnonzero(np.abs(t - (t[0] + step * np.arange(n))) > tolerance)
    if off.size:
        k = int(off[0])
        raise CrashTestError(path, lines[k], f"time {t[0] + step * k:g} s (sample {k + 1} from {t[0]:g} s every "
                             f"{step:g} s, within {tolerance:g} s)", f"{t[k]:g} s")
    if step > 1.0 / _PULSE_MIN_RATE_HZ * (1 + 1e-9):
        raise CrashTestError(path, lines[1], f"a sampling rate of at least {_PULSE_MIN_RATE_HZ:g} Hz (at most "
                             f"{1e3 / _PULSE_MIN_RATE_HZ:g} ms between samples, times in seconds)",
                             f"{step:g} s between samples")
    if not t[0] < 0:
        raise CrashTestError(path, lines[0], "a first sample before time zero (first contact): the samples "
                             "before it give the bias", f"{t[0]:g} s")
    if not t[-1] > 0:
        raise CrashTestError(path, lines[-1], "samples after time zero (first contact)", f"last at {t[-1]:g} s")
    # on whole multiples of the step when the first time is one, so that t = 0 is exactly a sample
    first = round(t[0] / step)
    if abs(t[0] - first * step) <= tolerance:
        return (first + np.arange(n)) * step
    return t[0] + step * np.arange(n)
