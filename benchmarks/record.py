"""The benchmark scripts' ``--json FILE`` records: what was measured, on which machine, at which commit.

A record is one JSON object::

    {"benchmark": "kernel_speed", "argv": ["benchmarks/kernel_speed.py", ...],
     "created_utc": "...", "git": {"commit": ..., "dirty": ...},
     "machine": {"host", "cpu", "cores", "system", "machine", "python", "numba_threads"},
     "results": {name: value, ...}}

The names in ``results`` carry their units (``_s``, ``_ms``, ``_ns_per_step``, ...). The
documentation's performance page is generated from the records kept in ``benchmarks/runs/``
(``docs/generate.py``); a script writes its record only after it has printed what it printed
before, so the option changes nothing that is measured.
"""
from __future__ import annotations

import json
import os
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def add_argument(parser):
    """Add ``--json FILE`` to a benchmark's argument parser."""
    parser.add_argument("--json", metavar="FILE", type=Path, default=None,
                        help="also write what was measured, with machine, CPU and commit, as one JSON object")


def machine():
    """Host, CPU, cores, OS, Python and numba's thread count of this process."""
    sys.path.insert(0, str(ROOT))
    from lms import provenance

    try:
        import numba

        threads = numba.get_num_threads()
    except Exception:  # noqa: BLE001 - a record without it is still a record
        threads = None
    return {"host": platform.node(), "cpu": provenance.cpu_model(), "cores": os.cpu_count(),
            "system": f"{platform.system()} {platform.release()}", "machine": platform.machine(),
            "python": platform.python_version(), "numba_threads": threads}


def _plain(value):
    """A numpy scalar as the Python number it holds (json cannot write numpy's)."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON: {value!r}")


def write(path, benchmark, results, argv=None):
    """Write the record of one run to `path` (its folder made if needed); return the record."""
    if path is None:
        return None
    sys.path.insert(0, str(ROOT))
    from lms import provenance

    record = {"benchmark": benchmark, "argv": list(sys.argv if argv is None else argv),
              "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
              "git": provenance.git_state(ROOT), "machine": machine(), "results": results}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2, allow_nan=False, default=_plain) + "\n", encoding="utf-8")
    print(f"wrote {path}", file=sys.stderr)
    return record
