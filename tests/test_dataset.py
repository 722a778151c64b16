"""Loading and validating datasets: every bad value named, nothing computed."""
import csv
import dataclasses

import pytest

import lms


def edit(folder, file, row, column, value):
    """Set one cell (row counted from 1 after the header)."""
    path = folder / file
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
        fieldnames = list(rows[0].keys())
    rows[row - 1][column] = value
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fieldnames)
        writer.writeheader()
        writer.writerows(rows)


def problems_of(folder):
    with pytest.raises(lms.DatasetError) as info:
        lms.load_dataset(folder)
    return info.value, str(info.value)


def test_paper_dataset_loads(dataset):
    assert dataset.modes == ("normal", "reversed")
    design = dataset.design("reversed")
    assert design.member("front_frame").crush_length_m == 0.25
    assert design.member("torque_box").energy_index == 0.43
    assert design.total_mass_kg == 1000.0
    assert design.initial_energy_j == 98000.0
    assert design.contact_loss_j == 980.0
    assert sum(m.energy_index for m in design.members) == pytest.approx(1.018)


CASES = [
    # file, row, column, value, expected text in the message
    ("masses.csv", 3, "mass_kg", "-70", "a finite number > 0 [kg]"),
    ("masses.csv", 2, "mass_kg", "0", "a finite number > 0 [kg]"),
    ("masses.csv", 2, "mass_kg", "heavy", "a finite number > 0 [kg]"),
    ("masses.csv", 2, "mass_kg", "nan", "a finite number > 0 [kg]"),
    ("masses.csv", 2, "mass_id", "body", "a unique id"),
    ("masses.csv", 4, "at_barrier", "maybe", "true or false"),
    ("members.csv", 2, "front", "wheel", "one of body, engine, suspension, bumper, barrier"),
    ("members.csv", 1, "rear", "chassis", "one of body, engine, suspension, bumper"),
    ("members.csv", 3, "front", "body", "a mass other than the rear mass 'body'"),
    ("members.csv", 2, "member_id", "torque_box", "a unique id"),
    ("members.csv", 4, "clearance_m", "-0.01", "a finite number >= 0 [m]"),
    ("crush_properties.csv", 2, "crush_length_m", "0", "a finite number > 0 [m]"),
    ("crush_properties.csv", 2, "crush_length_m", "NaN", "a finite number > 0 [m]"),
    ("crush_properties.csv", 1, "p", "1.5", "a number in (0, 1]"),
    ("crush_properties.csv", 1, "p", "0", "a number in (0, 1]"),
    ("crush_properties.csv", 1, "q", "1.2", "a number in (0, 1]"),
    ("crush_properties.csv", 1, "q", "0.03", "q >= p = 0.06"),
    ("crush_properties.csv", 1, "s", "0", "a finite number > 0"),
    ("crush_properties.csv", 1, "s", "-2", "a finite number > 0"),
    ("crush_properties.csv", 1, "member_id", "spoiler", "one of torque_box, front_frame"),
    ("crush_properties.csv", 2, "member_id", "torque_box", "one row per member in mode 'normal'"),
    ("energy_indices.csv", 1, "lambda", "1.5", "a number in [0, 1]"),
    ("energy_indices.csv", 1, "lambda", "-0.1", "a number in [0, 1]"),
    ("energy_indices.csv", 9, "member_id", "bonnet", "one of torque_box"),
    ("impact.csv", 1, "v0_mps", "-14", "a finite number > 0 [m/s]"),
    ("impact.csv", 1, "gamma", "inf", "a finite number > 0"),
    ("criteria.csv", 1, "criterion", "max_intrusion", "one of peak_body_decel_max_g, front_share_min"),
]


@pytest.mark.parametrize("file,row,column,value,expected", CASES)
def test_bad_value_is_named(dataset_copy, file, row, column, value, expected):
    edit(dataset_copy, file, row, column, value)
    error, message = problems_of(dataset_copy)
    hits = [p for p in error.problems if p.file.endswith(file) and p.row == row and p.column == column]
    assert hits, message
    assert hits[0].value == value
    assert expected in hits[0].expected, message
    assert f"{file}, row {row}, column {column}: value {value!r}: expected" in message


def test_missing_file(dataset_copy):
    (dataset_copy / "energy_indices.csv").unlink()
    error, message = problems_of(dataset_copy)
    assert "energy_indices.csv: expected this file to exist" in message


def test_missing_column(dataset_copy):
    path = dataset_copy / "masses.csv"
    text = path.read_text().replace("mass_kg", "weight")
    path.write_text(text)
    _, message = problems_of(dataset_copy)
    assert "masses.csv, column mass_kg: expected a column 'mass_kg' (header has: mass_id, name, weight, at_barrier)" in message


def drop_rows(folder, file, prefix):
    path = folder / file
    lines = [line for line in path.read_text().splitlines() if not line.startswith(prefix)]
    path.write_text("\n".join(lines) + "\n")


def test_mode_without_energy_indices(dataset_copy):
    drop_rows(dataset_copy, "energy_indices.csv", "reversed")
    _, message = problems_of(dataset_copy)
    assert "energy_indices.csv, column mode: value 'reversed': expected energy indices for mode 'reversed'" in message


def test_member_missing_in_a_mode(dataset_copy):
    drop_rows(dataset_copy, "crush_properties.csv", "reversed,radiator")
    _, message = problems_of(dataset_copy)
    assert "value 'radiator': expected a row for member 'radiator' in mode 'reversed'" in message


def test_every_problem_is_reported_at_once(dataset_copy):
    edit(dataset_copy, "masses.csv", 1, "mass_kg", "-1")
    edit(dataset_copy, "energy_indices.csv", 2, "lambda", "2")
    error, message = problems_of(dataset_copy)
    assert len(error.problems) == 2
    assert message.startswith(f"dataset {dataset_copy} is invalid (2 problem(s)):")


def test_body_must_move(dataset_copy):
    edit(dataset_copy, "masses.csv", 1, "at_barrier", "true")
    _, message = problems_of(dataset_copy)
    assert "masses.csv, row 1, column at_barrier: value 'true': expected false" in message


def test_not_a_folder(tmp_path):
    _, message = problems_of(tmp_path / "nothing")
    assert "expected a folder of CSV files" in message


def test_unknown_mode(dataset):
    with pytest.raises(KeyError, match="unknown mode 'sideways'; known: normal, reversed"):
        dataset.design("sideways")


@pytest.mark.parametrize(
    "change,match",
    [
        (dict(mass_kg=-1.0), "mass_kg = -1.0, expected a finite number > 0"),
        (dict(mass_kg=float("nan")), "mass_kg = nan, expected a finite number > 0"),
    ],
)
def test_design_rejects_bad_mass(dataset, change, match):
    with pytest.raises(ValueError, match=match):
        dataset.design("normal").with_mass("engine", **change)


def test_design_rejects_bad_member(dataset):
    design = dataset.design("normal")
    with pytest.raises(ValueError, match=r"q = 0.01, expected q >= p"):
        design.with_member("torque_box", q=0.01)
    with pytest.raises(ValueError, match=r"energy_index = 1.2, expected a number in \[0, 1\]"):
        design.with_member("torque_box", energy_index=1.2)
    with pytest.raises(ValueError, match="rear 'wheel' is not a mass"):
        design.with_member("torque_box", rear="wheel")
    with pytest.raises(ValueError, match="joins 'body' to itself"):
        design.with_member("torque_box", front="body")
    with pytest.raises(KeyError, match="unknown member 'spoiler'"):
        design.member("spoiler")


def test_options_reject_bad_values():
    with pytest.raises(ValueError, match="unloading = 'plastic', expected one of elastic, rigid, paper-sign"):
        lms.Options(unloading="plastic")
    with pytest.raises(ValueError, match="dt_s = -1"):
        lms.Options(dt_s=-1)
    with pytest.raises(ValueError, match="stiff_factor = 0.5"):
        lms.Options(stiff_factor=0.5)


def test_paper_sign_refuses_a_coarse_step_under_flag_and_refines_it_under_finest(dataset):
    with pytest.raises(ValueError, match="too coarse"):
        lms.simulate(dataset.design("normal"), lms.Options(unloading="paper-sign", dt_s=1e-3, step="flag"))
    finer = lms.simulate(dataset.design("normal"), lms.Options(unloading="paper-sign", dt_s=1e-3, t_end_s=0.01))
    assert finer.options.dt_s < 1e-3 and finer.options.step == "finest"


# -- structural problems of a file: encoding, repeated columns, empty tables --------------------

def test_byte_order_mark_is_accepted(dataset_copy, dataset):
    for path in dataset_copy.glob("*.csv"):  # what spreadsheet programs write as "CSV UTF-8"
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    loaded = lms.load_dataset(dataset_copy)
    assert loaded.design("normal") == dataset.design("normal")


def test_windows_1252_is_refused_naming_file_line_and_encoding(dataset_copy):
    path = dataset_copy / "masses.csv"
    path.write_bytes(path.read_bytes().replace(b"Suspension", "Suspensión".encode("cp1252")))
    error, message = problems_of(dataset_copy)
    assert len(error.problems) == 1, message
    assert f"{path}, line 4: value '0xF3': expected UTF-8 text" in message


@pytest.mark.parametrize("data,expected", [
    (bytes(range(256)) * 4, "expected UTF-8 text"),
    ("mass_id,name,mass_kg,at_barrier\n".encode("utf-16"), "the file is UTF-16"),
    (b"mass_id,name,mass_kg,at_barrier\nbody,Body,750\x00,false\n", "a NUL byte"),
], ids=["garbage", "utf-16", "nul"])
def test_binary_or_other_encodings_are_refused(dataset_copy, data, expected):
    (dataset_copy / "masses.csv").write_bytes(data)
    error, message = problems_of(dataset_copy)
    assert [p.file for p in error.problems] == [str(dataset_copy / "masses.csv")], message
    assert expected in message


def test_repeated_column_is_refused(dataset_copy):
    path = dataset_copy / "members.csv"
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([header + ",clearance_m"] + [row + ",0.5" for row in rows]) + "\n")
    error, message = problems_of(dataset_copy)
    assert len(error.problems) == 1, message
    assert f"{path}, line 1, column clearance_m: expected each column once (the header has 'clearance_m' 2 times)" \
        in message


@pytest.mark.parametrize("file", ["masses.csv", "members.csv", "crush_properties.csv", "energy_indices.csv",
                                  "impact.csv"])
def test_empty_table_is_named_alone(dataset_copy, file):
    path = dataset_copy / file
    path.write_text(path.read_text().splitlines()[0] + "\n")  # the header only
    error, message = problems_of(dataset_copy)
    assert len(error.problems) == 1, message  # not the follow-on problems of the other files
    assert f"{path}: expected at least one row after the header (the table is empty)" in message


def test_empty_file_is_named(dataset_copy):
    (dataset_copy / "impact.csv").write_bytes(b"")
    error, message = problems_of(dataset_copy)
    assert len(error.problems) == 1 and "impact.csv: expected a header line (v0_mps, gamma): the file is empty" \
        in message


def test_claims_file_encodings(tmp_path, dataset):
    from lms.studies import claims

    design = dataset.design("normal")
    data = claims.CLAIMS_FILE.read_bytes()
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + data)
    assert claims.load_claims(bom, design=design) == claims.load_claims(design=design)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(data.replace(b"negligible", "négligible".encode("cp1252"), 1))
    with pytest.raises(lms.DatasetError) as info:
        claims.load_claims(latin, design=design)
    line = data[:data.index(b"negligible")].count(b"\n") + 1
    assert f"{latin}, line {line}: value '0xE9': expected UTF-8 text" in str(info.value)
    empty = tmp_path / "empty.csv"
    empty.write_bytes(data.splitlines(keepends=True)[0])
    with pytest.raises(lms.DatasetError, match="at least one claim after the header"):
        claims.load_claims(empty, design=design)


def test_write_design_writes_every_table_of_one_design(dataset, tmp_path):
    from lms.model.dataset import write_design

    design = dataset.design("reversed").with_member("radiator", crush_length_m=0.3771234567891234, energy_index=0.2)
    write_design(tmp_path / "one", design)
    loaded = lms.load_dataset(tmp_path / "one")
    assert loaded.modes == ("reversed",) and loaded.design("reversed") == design  # every number exact
    with pytest.raises(ValueError, match="design mode = 'not a mode'"):
        write_design(tmp_path / "two", dataclasses.replace(design, mode="not a mode"))
    assert not (tmp_path / "two").exists()
