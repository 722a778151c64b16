"""Write requirements-lock.txt: the exact versions of every distribution the project needs.

The lock holds what is installed here — the versions the tests pass with — for the project's
dependencies and its ``test``, ``explorer`` and ``docs`` extras, followed transitively through the
installed metadata (`lms.provenance.dependency_versions`), for this machine's kind (Linux,
CPython 3.11): requirements whose markers are false here are left out. pyproject.toml keeps
lower bounds; the lock pins. Install from it with the README's commands:

    python3 -m pip install -r requirements-lock.txt -e ".[test]"

Usage: python pipelines/lock.py [--check]   (--check: exit 1 if the file is not up to date)
"""
from __future__ import annotations

import argparse
import platform
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the provenance module of this tree, installed or not

from lms.provenance import dependency_versions, project_requirements  # noqa: E402

LOCK = ROOT / "requirements-lock.txt"
EXTRAS = ("test", "explorer", "docs")


def lock_text():
    versions = dependency_versions(project_requirements(EXTRAS))
    header = [
        "# Exact versions the tests pass with: the project's dependencies and its extras "
        f"{', '.join(EXTRAS)}, transitively.",
        f"# Written by pipelines/lock.py on {platform.system()} {platform.machine()}, "
        f"{platform.python_implementation()} {platform.python_version()}; pyproject.toml keeps the lower bounds.",
        '# Install: python3 -m pip install -r requirements-lock.txt -e ".[test]"',
    ]
    return "\n".join(header + [f"{name}=={version}" for name, version in versions.items()]) + "\n"


def pins(text):
    """``{name: version}`` of a lock's text (its comment lines, which name the machine, left out)."""
    return dict(line.split("==", 1) for line in text.splitlines() if line.strip() and not line.startswith("#"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the lock differs from the installed versions")
    args = parser.parse_args(argv)
    text = lock_text()
    if args.check:
        current = LOCK.read_text(encoding="utf-8") if LOCK.is_file() else ""
        if pins(current) != pins(text):
            print(f"{LOCK.name} is not what is installed; run python pipelines/lock.py", file=sys.stderr)
            return 1
        return 0
    LOCK.write_text(text, encoding="utf-8")
    print(f"wrote {LOCK} ({len(text.splitlines()) - 3} distributions)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
