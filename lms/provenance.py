"""Provenance: what a build ran on, so that its results can be rebuilt bit for bit.

`manifest` describes one build of the reproduction (``results/manifest.json``): the git
commit and whether the work tree was dirty, the exact version of every distribution the
package needs (its requirements followed through `importlib.metadata`), the platform and
Python, the options, the wall time of each step and a sha256 of every output file.
`dependency_versions` of `project_requirements` is also what ``requirements-lock.txt`` is
written from (``pipelines/lock.py``), so the lock and the manifest name the same set.
"""
from __future__ import annotations

import hashlib
import platform
import re
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "lms"
ABSENT = "absent"  # an optional dependency that is not installed, in a manifest


def _canonical(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement(text):
    """(name, extras, marker) of one requirement string; the marker as text or None."""
    from packaging.requirements import Requirement

    requirement = Requirement(text)
    return requirement.name, set(requirement.extras), requirement.marker


def project_requirements(extras=(), pyproject=ROOT / "pyproject.toml"):
    """The requirement strings the project declares: its dependencies and those of `extras`.

    From ``pyproject.toml`` in a source checkout; from the installed distribution's metadata
    otherwise (an installed wheel has no pyproject.toml beside it).
    """
    import tomllib

    if not Path(pyproject).is_file():
        declared = metadata.requires(PACKAGE) or []
        out = [r for r in declared if "extra ==" not in r.replace('"', "'")]
        for extra in extras:
            out += [r.split(";")[0].strip() for r in declared
                    if _requirement(r)[2] is not None and "extra" in str(_requirement(r)[2])
                    and _requirement(r)[2].evaluate({"extra": extra})]
        return out
    project = tomllib.loads(Path(pyproject).read_text(encoding="utf-8"))["project"]
    out = list(project.get("dependencies", []))
    for extra in extras:
        out += project.get("optional-dependencies", {}).get(extra, [])
    return out


def dependency_versions(requirements, absent=None):
    """Installed version of every distribution `requirements` need, followed transitively.

    Requirements whose environment marker is false here (another platform or Python) are
    left out, so the answer is for this machine's kind (Linux, CPython 3.11 for the project).

    Parameters
    ----------
    requirements : sequence of str
        Requirement strings, e.g. `project_requirements(("test",))`.
    absent : str, optional
        Given, a distribution that is not installed is recorded with this value (and its own
        requirements are not followed) instead of raising: for optional extras.

    Returns
    -------
    dict
        ``{canonical name: version}``, sorted by name.

    Raises
    ------
    importlib.metadata.PackageNotFoundError
        If one of the distributions needed is not installed.
    """
    found = {}
    todo = [(text, frozenset()) for text in requirements]
    seen = set()
    while todo:
        text, parent_extras = todo.pop()
        name, extras, marker = _requirement(text)
        if marker is not None and not any(marker.evaluate({"extra": e}) for e in (parent_extras or {""})):
            continue
        key = (_canonical(name), frozenset(extras))
        if key in seen:
            continue
        seen.add(key)
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            if absent is None:
                raise
            found.setdefault(_canonical(name), absent)
            continue
        found[_canonical(dist.metadata["Name"])] = dist.version
        todo += [(dep, frozenset(extras)) for dep in dist.requires or []]
    return dict(sorted(found.items()))


def git_state(root=ROOT):
    """``{"commit": sha or None, "dirty": bool or None}`` of the work tree at `root`.

    Dirty means a tracked file differs from the commit or an untracked file is not ignored.
    """
    def git(*args):
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=60)
        return done.stdout.strip() if done.returncode == 0 else None

    try:
        commit = git("rev-parse", "HEAD")
        status = git("status", "--porcelain")
    except (OSError, subprocess.TimeoutExpired):  # no git on this machine
        commit = status = None
    return {"commit": commit, "dirty": None if status is None else bool(status)}


def cpu_model():
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else `platform.processor`), or None."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def sha256(path):
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def checksums(folder, exclude=()):
    """``{relative posix path: sha256}`` of every file under `folder`, sorted."""
    folder = Path(folder)
    return {p.relative_to(folder).as_posix(): sha256(p) for p in sorted(folder.rglob("*"))
            if p.is_file() and p.relative_to(folder).as_posix() not in exclude}


def manifest(folder, options, steps, *, argv=None, extras=("test", "explorer")):
    """The provenance manifest of a results folder, as a JSON-ready dict.

    Parameters
    ----------
    folder : Path
        The finished results folder (every file in it is checksummed).
    options : lms.Options
    steps : dict
        ``{step name: wall time [s]}``, in the order they ran.
    argv : list of str, optional
        The command line of the build.
    """
    try:
        version = metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:  # a source tree that is not installed
        version = None
    dependencies = dependency_versions(project_requirements(()))  # the core: a build without one cannot exist
    for extra in extras:  # optional: recorded as absent where not installed
        for name, value in dependency_versions(project_requirements((extra,))[len(project_requirements(())):],
                                               absent=ABSENT).items():
            dependencies.setdefault(name, value)
    dependencies = dict(sorted(dependencies.items()))
    return {
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "package": {"name": PACKAGE, "version": version},
        "git": git_state(),
        "python": {"version": platform.python_version(), "implementation": platform.python_implementation(),
                   "executable": sys.executable},
        "platform": {"system": platform.system(), "release": platform.release(), "machine": platform.machine(),
                     "platform": platform.platform(), "cpu": cpu_model()},
        "command": list(sys.argv if argv is None else argv),
        "options": options.to_dict(),
        "wall_time_s": {name: round(seconds, 3) for name, seconds in steps.items()},
        "dependencies": dependencies,
        "outputs": checksums(folder, exclude=("manifest.json",)),
    }
