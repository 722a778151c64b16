"""A sweep on disk: a Parquet dataset folder that a killed sweep resumes.

``_manifest.json`` holds the sweep's definition and one ``part-NNNNNN.parquet`` file per chunk,
each written under a temporary name and renamed and stamped with its sweep and chunk, so that a
resumed sweep gives exactly the rows of an unbroken run; `read_sweep` reads it back.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path




MANIFEST = "_manifest.json"


FORMAT = "lms-sweep/2"  # 2: every part stamped with its sweep and chunk (1 had no stamps)


# What a resumed sweep must share with the one it resumes; a digest of them stamps every part file.
RESUME_KEYS = ("format", "space_sha256", "design_sha256", "n", "seed", "sampler", "chunk", "options")


PART_KEY = b"lms-sweep"


def read_sweep(path, columns=None):
    """Read a finished sweep folder as one DataFrame, rows in sample order.

    Raises ValueError if chunks are missing (run the same sweep again to resume it).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    manifest = read_manifest(path)
    if manifest is None:
        raise ValueError(f"{path}: expected a sweep folder with {MANIFEST}")
    parts = [part_path(path, k) for k in range(manifest["n_chunks"])]
    missing = [p.name for p in parts if not p.is_file()]
    if missing:
        raise ValueError(f"sweep {path} is incomplete: {len(missing)} of {len(parts)} chunks missing (first "
                         f"{missing[0]}); expected all, run the same sweep again to resume it")
    fingerprint = sweep_fingerprint(manifest)
    first = None
    for k in range(manifest["n_chunks"]):  # every part of this sweep, all of one schema (the first part's)
        part_ok(path, k, manifest["chunk"], manifest["n"], fingerprint, first)
        if first is None:
            first = part_schema(part_path(path, k)).names
    tables = []
    for p in parts:
        try:
            tables.append(pq.read_table(p, columns=columns))
        except (pa.ArrowException, OSError) as error:
            raise ValueError(f"{p}: expected a Parquet part of sweep {path} ({' '.join(str(error).split())})") from None
    return pa.concat_tables(tables).to_pandas()


def new_manifest(space, n, seed, sampler, chunk, options):
    """The definition of a new sweep, as ``_manifest.json`` holds it (`RESUME_KEYS` and what describes it)."""
    return {
        "format": FORMAT,
        "space_file": space.path,
        "space_sha256": hashlib.sha256(space.text.encode("utf-8")).hexdigest(),
        "space": space.text,
        "dataset": space.dataset,
        "mode": space.mode,
        "design_sha256": hashlib.sha256(repr(space.design).encode("utf-8")).hexdigest(),
        "parameters": [{"name": p.name, "distribution": p.distribution, "low": p.low, "high": p.high,
                        "levels": None if p.levels is None else list(p.levels), "points": p.points}
                       for p in space.parameters],
        "n": int(n),
        "seed": int(seed),
        "sampler": sampler,
        "chunk": int(chunk),
        "n_chunks": int(math.ceil(n / chunk)),
        "step": options.step,
        "options": options.to_dict(),
    }


def sweep_fingerprint(manifest):
    """What a part must carry to belong to the sweep of `manifest`: a digest of its definition (`RESUME_KEYS`)."""
    definition = json.dumps({key: manifest[key] for key in RESUME_KEYS}, sort_keys=True)
    return hashlib.sha256(definition.encode("utf-8")).hexdigest()


def read_manifest(out):
    """The manifest of a sweep folder (None if it has none), checked to be one lms sweep wrote."""
    path = Path(out) / MANIFEST
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: expected the JSON manifest lms sweep wrote ({error}); delete the folder or "
                         "choose another out") from None
    required = (*RESUME_KEYS, "n_chunks")
    if isinstance(manifest, dict) and manifest.get("format") == "lms-sweep/1":
        raise ValueError(f"{path}: written by an older lms (format 'lms-sweep/1', whose parts carry no stamp of their "
                         f"sweep): expected format {FORMAT!r}; its parts are intact Parquet files "
                         "(pyarrow.parquet reads them), and the same sweep into a new out resumes nothing but runs "
                         "anew")
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT or any(k not in manifest for k in required):
        found = type(manifest).__name__ if not isinstance(manifest, dict) else (
            f"format {manifest.get('format')!r}, keys {', '.join(sorted(map(str, manifest))) or 'none'}")
        raise ValueError(f"{path}: expected a JSON object of format {FORMAT!r} with {', '.join(required)} (found "
                         f"{found}); delete the folder or choose another out")
    ok = all(isinstance(manifest[k], int) and not isinstance(manifest[k], bool) and manifest[k] >= 1
             for k in ("n", "chunk", "n_chunks")) and manifest["n_chunks"] == math.ceil(manifest["n"] / manifest["chunk"])
    if not ok:
        raise ValueError(f"{path}: expected integers n, chunk >= 1 and n_chunks = ceil(n / chunk) (found n "
                         f"{manifest['n']!r}, chunk {manifest['chunk']!r}, n_chunks {manifest['n_chunks']!r})")
    return manifest


def write_json(path, data):
    """Write `data` as JSON to `path` atomically (a temporary file renamed into place)."""
    from lms.files import write_atomic

    write_atomic(path, lambda tmp: Path(tmp).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8"))


def part_path(out, k):
    """The part file of chunk k in the sweep folder `out`."""
    return Path(out) / f"part-{k:06d}.parquet"


def chunk_rows(k, chunk, n):
    """How many of the `n` samples chunk k of `chunk` holds (the last one may hold fewer)."""
    return min(n, (k + 1) * chunk) - k * chunk


def part_schema(path):
    """The Arrow schema of a part file, or ValueError naming it (junk, truncated: not Parquet)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return pq.read_schema(path)
    except (pa.ArrowException, OSError) as error:
        raise ValueError(f"{path}: expected a Parquet part lms sweep wrote ({' '.join(str(error).split())}); delete "
                         "it to run its chunk again") from None


def part_ok(out, k, chunk, n, fingerprint, columns=None):
    """True if chunk k's part file exists; ValueError naming it unless it is this sweep's (a renamed part is complete).

    A part must be Parquet, carry this sweep's `fingerprint` and chunk number, hold the chunk's
    rows and, if `columns` are given, exactly those columns.
    """
    import pyarrow.parquet as pq

    path = part_path(out, k)
    if not path.is_file():
        return False
    schema = part_schema(path)
    try:
        stamp = json.loads((schema.metadata or {}).get(PART_KEY, b"null"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        stamp = None
    expected = {"fingerprint": fingerprint, "chunk": k}
    if stamp != expected:
        found = "no sweep's stamp" if not isinstance(stamp, dict) else (
            f"chunk {stamp.get('chunk')!r} of sweep {str(stamp.get('fingerprint'))[:12]}")
        raise ValueError(f"{path}: expected chunk {k} of this sweep (fingerprint {fingerprint[:12]}), found {found}: "
                         "a part of another sweep; delete it to run its chunk again")
    if columns is not None and schema.names != list(columns):
        raise ValueError(f"{path}: expected the columns {', '.join(columns)}; found {', '.join(schema.names)}")
    rows = pq.read_metadata(path).num_rows
    if rows != chunk_rows(k, chunk, n):
        raise ValueError(f"{path} has {rows} rows, expected {chunk_rows(k, chunk, n)}: not a part of this sweep")
    return True


def write_part(out, k, frame, fingerprint):
    """Write chunk k under a temporary name (.part-NNNNNN.parquet.*.tmp) and rename it into place.

    The part carries its sweep's `fingerprint` and its chunk number in the file's metadata
    (`PART_KEY`), so that a resume can tell it from a part of another sweep.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    stamp = json.dumps({"fingerprint": fingerprint, "chunk": k}, sort_keys=True).encode("utf-8")
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), PART_KEY: stamp})
    path = part_path(out, k)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
