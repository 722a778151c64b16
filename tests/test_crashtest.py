"""Reading real crash tests: NHTSA EV5 + ASCII X-Y, ISO-MME through pyisomme; every bad file named."""
import logging
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lms.crashtests.read import NHTSA_10146, CrashTestError, read_isomme, read_nhtsa

LOADED = [93, 94, 95, 99, 100]


@pytest.fixture(scope="module")
def camry():
    return read_nhtsa(NHTSA_10146)


@pytest.fixture
def folder(tmp_path):
    """A writable copy of NHTSA test 10146."""
    copy = tmp_path / "nhtsa-10146"
    shutil.copytree(NHTSA_10146, copy)
    for path in copy.iterdir():
        path.chmod(0o644)
    return copy


def lines(path):
    return path.read_text().splitlines()


def write_lines(path, rows):
    path.write_text("\n".join(rows) + "\n")


# --- the header -------------------------------------------------------------------------------------------

def test_metadata_of_test_10146(camry):
    assert camry.format == "NHTSA EV5"
    assert camry.test_number == "10146"
    assert camry.title == "NCAP - 2018 TOYOTA CAMRY LE 4-DOOR SEDAN"
    assert (camry.test_type, camry.configuration) == ("NCA", "VTB")
    assert (camry.date, camry.laboratory) == ("03/OCT/2017", "MGA")
    assert camry.impact_speed_kmh == pytest.approx(57.09, abs=1e-12)
    assert camry.impact_speed_mps == pytest.approx(57.09 / 3.6, abs=1e-12)
    assert camry.test_mass_kg == 1719.0
    assert (camry.vehicle_year, camry.vehicle_make, camry.vehicle_model) == (2018, "TOYOTA", "CAMRY LE 4-DOOR SEDAN")
    assert camry.barrier_type == "ADVANCED RESEARCH LOAD CELL BARRIER"
    assert camry.metadata["VEHICLE"]["vin"] == "JTNB11HK8J3028996"
    assert camry.metadata["BARRIER"]["shape"] == "LCB"
    assert (camry.metadata["OCCUPANT"], camry.metadata["RESTRAINT"]) == (2, 6)


def test_channel_table_lists_every_instrument_of_the_header(camry):
    # the TEST record's total number of curves is the INSTRUMENTATION section's row count
    assert camry.metadata["TEST"]["total_curves"] == 634 == len(camry.channels)
    assert list(camry.channels.index[camry.channels["loaded"]]) == LOADED
    row = camry.channels.loc[93]
    assert (row["sensor"], row["location"], row["attachment"], row["axis"]) == ("AC", "NA", "FLLR", "XG")
    assert (row["units"], row["units_code"]) == ("g", "G'S")
    assert row["description"] == "LEFT REAR SEAT CROSSMEMBER X"
    assert (row["file"], row["header_line"], row["channel_status"]) == ("v10146.093", 113, "primary")
    assert (row["n_samples"], row["first_time_s"], row["time_step_s"]) == (3500, -0.05, pytest.approx(1e-4))
    assert camry.channels.loc[99, "channel_status"] == "redundant"
    assert camry.channels.loc[9, "units"] == "N"  # NWT
    assert camry.channels.loc[96, "description"] == "BOTTOM OF ENGINE X: No valid data after 67ms"


def test_samples_on_one_time_index(camry):
    assert list(camry.data.columns) == LOADED
    t = camry.data.index.to_numpy()
    assert camry.data.index.name == "t_s" and t.size == 3500
    assert t[0] == pytest.approx(-0.05, abs=1e-15) and t[-1] == pytest.approx(0.2999, abs=1e-15)
    assert np.allclose(np.diff(t), 1e-4, rtol=0, atol=1e-15)
    assert 0.0 in camry.data.index  # time zero (first contact) is a sample, exactly
    # first and last lines of v10146.093 as printed in the file
    assert camry.data[93].iloc[0] == 0.114681 and camry.data[93].iloc[-1] == -0.204469
    assert camry.data.loc[0.0699, 93] == pytest.approx(-33.2365, abs=0)


def test_signal_by_curve_or_description(camry):
    s = camry.signal(93)
    assert s.name == "LEFT REAR SEAT CROSSMEMBER X" and s.index.name == "t_s"
    assert s.attrs == {"curve": 93, "units": "g", "description": "LEFT REAR SEAT CROSSMEMBER X"}
    pd.testing.assert_series_equal(camry.signal("left rear seat  crossmember x"), s)
    assert camry.signal("top of engine").attrs["curve"] == 95  # part of a description, when unique
    assert camry.signal("right rear seat crossmember xr").attrs["curve"] == 100


def test_ambiguous_description_lists_the_candidates(camry):
    with pytest.raises(KeyError) as error:
        camry.signal("crossmember x")
    message = str(error.value)
    assert "ambiguous" in message
    for curve in (93, 94, 99, 100):
        assert f"{curve} (" in message


def test_unknown_description_and_unread_channel(camry):
    with pytest.raises(KeyError, match="no channel 'steering column' in test 10146"):
        camry.signal("steering column")
    with pytest.raises(KeyError, match=r"close: .*93 \(LEFT REAR SEAT CROSSMEMBER X\)"):
        camry.signal("left rear seat crosmember x")
    with pytest.raises(KeyError, match="its file v10146.001 was not read"):
        camry.signal(1)
    with pytest.raises(KeyError, match="curve 9999 is not in the header"):
        camry.signal(9999)
    with pytest.raises(TypeError):
        camry.signal(9.3)


def test_curves_argument_reads_only_those(folder):
    test = read_nhtsa(folder, curves=[94, 93])
    assert list(test.data.columns) == [93, 94]
    assert list(test.channels.index[test.channels["loaded"]]) == [93, 94]


# --- bad files: one error, naming file and line -----------------------------------------------------------

def test_missing_ev5(folder):
    (folder / "v10146.EV5").unlink()
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert error.value.file == str(folder) and error.value.line is None
    assert "exactly one .EV5 header file" in str(error.value) and "found 'none'" in str(error.value)


def test_missing_folder(tmp_path):
    with pytest.raises(CrashTestError, match="a folder holding an NHTSA .EV5 header"):
        read_nhtsa(tmp_path / "nowhere")


def test_missing_channel_file_listed_in_the_header(folder):
    (folder / "v10146.094").unlink()
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder, curves=[93, 94])
    assert error.value.file.endswith("v10146.094")
    assert "which v10146.EV5 lists on line 114" in str(error.value)


def test_requested_curve_not_in_header(folder):
    with pytest.raises(CrashTestError, match="curve 700 in the INSTRUMENTATION section"):
        read_nhtsa(folder, curves=[700])


def test_channel_file_not_listed_in_header(folder):
    shutil.copy(folder / "v10146.093", folder / "v10146.999")
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert error.value.file.endswith("v10146.999") and "curve 999, which it does not list" in str(error.value)


def test_non_numeric_line(folder):
    path = folder / "v10146.093"
    rows = lines(path)
    rows[1199] = "0.069900\t-33.2X65"
    write_lines(path, rows)
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert (error.value.file, error.value.line) == (str(path), 1200)
    assert error.value.expected == "two numbers: time [s] and value" and error.value.found == "0.069900\t-33.2X65"
    assert f"{path}, line 1200: expected two numbers" in str(error.value)


def test_truncated_channel_file_fewer_samples(folder):
    path = folder / "v10146.095"
    write_lines(path, lines(path)[:3000])
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert (error.value.file, error.value.line) == (str(path), 3001)
    assert "3500 samples (points -500 to 2999, as v10146.EV5 line 115 says)" in error.value.expected
    assert error.value.found == "3000 samples"


def test_truncated_channel_file_last_line_one_column(folder):
    path = folder / "v10146.100"
    rows = lines(path)
    rows[-1] = rows[-1].split()[0]  # the write stopped after the time
    write_lines(path, rows)
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert (error.value.file, error.value.line) == (str(path), 3500)
    assert error.value.expected == "two columns: time [s] and value" and error.value.found == "0.299900"


def test_sample_off_the_header_time_base(folder):
    path = folder / "v10146.093"
    rows = lines(path)
    rows[10] = "-0.048800\t0.1"  # sample 11 is at -0.0490 s
    write_lines(path, rows)
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert error.value.line == 11 and "time -0.049000 s" in error.value.expected


def test_ev5_without_instrumentation_section(folder):
    path = folder / "v10146.EV5"
    rows = lines(path)
    start = rows.index("----- INSTRUMENTATION -----")
    write_lines(path, rows[:start] + ["----- END -----"])
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert error.value.file == str(path) and error.value.line is None
    assert "'----- INSTRUMENTATION -----' section" in str(error.value)
    assert "found 'sections TEST, VEHICLE, BARRIER, OCCUPANT, RESTRAINT'" in str(error.value)


def test_instrumentation_row_with_missing_fields(folder):
    path = folder / "v10146.EV5"
    rows = lines(path)
    rows[113] = "1|94|AC|NA|FLRR"  # line 114
    write_lines(path, rows)
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert error.value.line == 114 and error.value.found == "5 fields"


def test_non_numeric_header_number(folder):
    path = folder / "v10146.EV5"
    rows = lines(path)
    rows[4] = rows[4].replace("|57.09|", "|fast|", 1)  # closing speed of the TEST record, line 5
    write_lines(path, rows)
    with pytest.raises(CrashTestError) as error:
        read_nhtsa(folder)
    assert (error.value.line, error.value.expected, error.value.found) == (5, "a number in field closing_speed_kmh",
                                                                          "fast")


# --- ISO-MME through pyisomme -----------------------------------------------------------------------------

def synthetic_isomme(tmp_path):
    """A one-channel ISO-MME test written by pyisomme: a 30 g half-sine X pulse of 100 ms at 10 kHz."""
    import pyisomme

    t = np.round(np.arange(-100, 1500) * 1e-4, 10)
    pulse = np.where((t >= 0) & (t <= 0.1), -30.0 * np.sin(np.pi * np.clip(t, 0, 0.1) / 0.1), 0.0).round(4)
    channel = pyisomme.Channel("10VEHC000000ACX0", pd.DataFrame({"value": pulse}, index=t), unit="g",
                               info=[("Name of the channel", "Vehicle CG acceleration X"),
                                     # without it pyisomme 1.1 writes no time axis (see README)
                                     ("Reference channel", "implicit")])
    test = pyisomme.Isomme(test_number="SYN001", channels=[channel], test_info=[
        ("Data format edition number", 1.6), ("Laboratory name", "LMS LAB"), ("Title", "Synthetic half-sine"),
        ("Type of the test", "FRONTAL"), ("Number of test objects", 1), ("Name of test object 1", "TEST CAR"),
        ("Velocity test object 1", 15.6), ("Mass test object 1", 1500.0)])
    logging.getLogger("pyisomme").setLevel(logging.ERROR)
    test.write(tmp_path / "SYN001")
    return tmp_path / "SYN001", t, pulse


def test_isomme_written_by_pyisomme_reads_back_equal(tmp_path):
    path, t, pulse = synthetic_isomme(tmp_path)
    test = read_isomme(path)
    assert test.format == "ISO-MME" and test.test_number == "SYN001"
    assert (test.title, test.laboratory, test.test_type) == ("Synthetic half-sine", "LMS LAB", "FRONTAL")
    assert test.impact_speed_kmh == pytest.approx(15.6 * 3.6, abs=1e-12)
    assert test.impact_speed_mps == pytest.approx(15.6, abs=1e-12)
    assert test.test_mass_kg == 1500.0 and test.vehicle_model == "TEST CAR"
    row = test.channels.loc[1]
    assert (row["description"], row["units"], row["units_code"]) == ("Vehicle CG acceleration X", "g",
                                                                   "10VEHC000000ACX0")
    assert (row["sensor"], row["axis"], row["file"]) == ("AC", "X", "Channel/SYN001.001")
    s = test.signal("vehicle cg acceleration x")
    assert np.array_equal(s.to_numpy(), pulse)
    assert np.allclose(s.index.to_numpy(), t, rtol=0, atol=1e-12)
    assert s.min() == -30.0 and s.idxmin() == pytest.approx(0.05, abs=1e-12)


def test_isomme_channel_without_time_axis_is_refused(tmp_path):
    path, _, _ = synthetic_isomme(tmp_path)
    channel = path / "Channel" / "SYN001.001"
    kept = [r for r in lines(channel) if not r.startswith(("Time of first sample", "Sampling interval",
                                                            "Reference channel"))]
    write_lines(channel, kept)
    with pytest.raises(CrashTestError, match="'Time of first sample' and 'Sampling interval'"):
        read_isomme(path)


def test_isomme_missing_path(tmp_path):
    with pytest.raises(CrashTestError, match="no such path"):
        read_isomme(tmp_path / "absent.mme")


def test_import_lms_stays_light():
    # the heavy readers load only when called
    code = ("import sys, lms, lms.crashtests.read, lms.crashtests.pulse, lms.crashtests.rating; "
            "print(sorted(m for m in ('pyisomme', 'objective_rating_metrics', 'crashmetrics', 'dtwalign') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_readme_example_runs_as_written(capsys):
    # the README's crash-test example, executed as a user would paste it
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    start = text.index("```python\nimport pandas as pd\nimport lms\nfrom lms.crashtests.read")
    code = text[start + len("```python\n"):text.index("```", start + 10)]
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "NHTSA 10146" in printed and "CurveRating(" in printed
