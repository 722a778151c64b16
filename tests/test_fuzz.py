"""Property: whatever is wrong with the dataset or the options, `lms run` refuses it cleanly or gives
a valid result — never a traceback, never NaN in the JSON, never a changed earlier output.

Hypothesis corrupts the dataset files (cells replaced by junk, NaN, inf, negative, empty, huge or
wrongly typed values; columns added, dropped or doubled; a byte-order mark, bytes that are not
UTF-8, truncation) and draws option values, then runs the CLI in-process on a 10 ms crash.
"""
import contextlib
import csv
import io
import json
import shutil
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import lms
from lms.cli import main

FILES = ("masses.csv", "members.csv", "crush_properties.csv", "energy_indices.csv", "impact.csv", "criteria.csv")
JUNK = ["", " ", "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "-1", "-0.5", "0", "-0", "1e308", "-1e308", "1e30",
        "1e-30", "1e400", "abc", "true", "false", "yes", "body", "barrier", "engine", "0x10", "1,5", "½", "١٢",
        "1_000", '"', "'", ";", "é", "\t", "NULL", "None", "[]", "1e-5", "0.5", "2", "750"]
EARLIER = "t_s\nearlier output\n"


def cells():
    return st.one_of(st.sampled_from(JUNK), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.integers(min_value=-10**30, max_value=10**30).map(str),
                     st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8))


corruption = st.one_of(
    st.tuples(st.just("cell"), st.sampled_from(FILES), st.integers(1, 12), st.integers(0, 10), cells()),
    st.tuples(st.just("extra_column"), st.sampled_from(FILES), cells()),
    st.tuples(st.just("drop_column"), st.sampled_from(FILES), st.integers(0, 10)),
    st.tuples(st.just("double_column"), st.sampled_from(FILES), st.integers(0, 10)),
    st.tuples(st.just("drop_row"), st.sampled_from(FILES), st.integers(1, 12)),
    st.tuples(st.just("bom"), st.sampled_from(FILES)),
    st.tuples(st.just("bytes"), st.sampled_from(FILES), st.floats(0, 1),
              st.sampled_from([b"\xff", b"\xe9", b"\x96", b"\x00", b"\xc3", b"\xef\xbb\xbf", b"\xfe\xff"])),
    st.tuples(st.just("truncate"), st.sampled_from(FILES), st.floats(0, 1)),
)

OPTION_VALUES = {
    "--dt": ["1e-5", "2e-6", "5e-5", "1e-4", "-1e-5", "0", "nan", "inf", "-inf", "1e-3", "abc", "", "1e400"],
    "--v0": ["14", "2", "30", "1e3", "-14", "0", "nan", "inf", "1e-9", "x"],
    "--gamma": ["1", "0.5", "1.5", "-1", "0", "nan", "1e30"],
    "--stiff-factor": ["10", "1", "0.5", "-3", "inf", "1e12"],
    "--stack-stiffness": ["1e9", "1e6", "-1e9", "0", "nan"],
    "--sign-velocity": ["0.05", "1", "-0.05", "0", "1e-12"],
    "--record-every": ["10", "1", "0", "-3", "2.5", "x", "1000000"],
    "--unloading": ["elastic", "rigid", "paper-sign", "plastic"],
    "--bottoming": ["elastic", "stiff", "hold", "idle", "stack", "soft"],
    "--two-way": ["prandtl", "clipped", "both"],
}
options = st.dictionaries(st.sampled_from(sorted(OPTION_VALUES)), st.integers(0, 100), max_size=4).map(
    lambda chosen: {flag: OPTION_VALUES[flag][k % len(OPTION_VALUES[flag])] for flag, k in chosen.items()})


def _rows(path):
    text = path.read_bytes().decode("utf-8", errors="strict")
    return list(csv.reader(io.StringIO(text, newline="")))


def _write_rows(path, rows):
    with open(path, "w", newline="", encoding="utf-8") as handle:
        csv.writer(handle).writerows(rows)


def corrupt(folder, change):
    kind, name, *args = change
    path = folder / name
    try:
        rows = _rows(path)
    except (UnicodeDecodeError, OSError):
        rows = None  # already not text: only byte-level changes apply
    if kind in ("cell", "extra_column", "drop_column", "double_column", "drop_row") and rows:
        width = len(rows[0])
        if kind == "cell":
            row, column, value = args
            row = row % len(rows)
            if rows[row]:
                rows[row][column % len(rows[row])] = value
        elif kind == "extra_column":
            rows = [r + (["extra"] if k == 0 else [args[0]]) for k, r in enumerate(rows)]
        elif kind == "drop_column":
            rows = [[c for j, c in enumerate(r) if j != args[0] % width] for r in rows]
        elif kind == "double_column":
            j = args[0] % width
            rows = [r + [r[j]] if len(r) > j else r for r in rows]
        elif kind == "drop_row" and len(rows) > 1:
            del rows[1 + (args[0] - 1) % (len(rows) - 1)]
        _write_rows(path, rows)
        return
    data = path.read_bytes()
    if kind == "bom":
        path.write_bytes(b"\xef\xbb\xbf" + data)
    elif kind == "bytes":
        at = int(args[0] * len(data))
        path.write_bytes(data[:at] + args[1] + data[at:])
    elif kind == "truncate":
        path.write_bytes(data[:int(args[0] * len(data))])


def _strict(text):
    def refuse(constant):
        raise ValueError(f"non-finite {constant} in the JSON")
    return json.loads(text, parse_constant=refuse)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=st.lists(corruption, max_size=3), chosen=options)
def test_bad_input_is_refused_cleanly_or_gives_a_valid_result(changes, chosen):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        folder = tmp / "dataset"
        shutil.copytree(lms.PAPER_DATASET, folder)
        for change in changes:
            corrupt(folder, change)
        history = tmp / "out" / "history.csv"
        history.parent.mkdir()
        history.write_text(EARLIER)
        argv = ["run", "--mode", "normal", "--dataset", str(folder), "--t-end", "0.01", "--json",
                "--history", str(history)]
        for flag, value in chosen.items():
            argv += [flag, value]  # '--dt -1e-5' too: a negative number is a value
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exit_:  # argparse's own refusals (an unknown choice)
                code = exit_.code
        out, err = out.getvalue(), err.getvalue()
        assert "Traceback" not in err
        event(f"exit {code}")  # --hypothesis-show-statistics: how many runs gave a result
        if code == 0:
            summary = _strict(out)  # exactly one strict JSON object
            assert summary["mode"] == "normal"
            assert history.read_text() != EARLIER and history.read_text().startswith("t_s,")
            assert err == f"wrote {history}\n"
            return
        assert code == 2, (code, err)
        assert out == "" and err.startswith("lms: error: "), err
        assert history.read_text() == EARLIER and [p.name for p in history.parent.iterdir()] == ["history.csv"]
        named = [name for _, name, *_ in changes] + list(chosen)
        assert (any(name in err for name in named) or ("--dt" in chosen and "--dt = " in err)  # a law's step limit
                or "the run produced a non-finite value" in err), err
        if "is invalid (" in err.splitlines()[0]:  # a dataset's problems, a line each (a one-line error may name it too)
            problems = err.splitlines()[1:]
            assert problems and all(".csv" in p and "expected" in p for p in problems), err
        else:
            assert err.count("\n") == 1 and "expected" in err, err
