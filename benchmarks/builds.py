"""Builds of the compiled modules from their sources, uncached, for the A/B scripts.

`build(name, sources)` execs each source (laws.py, kernel.py, lanes.py: the ones given, in that
order) as a module of its own with numba's disk cache off, so that everything compiles in this
process. A source's relative import ``from .X import`` reads the module built here from X's source
when one was given, else the package's `lms.model.X`; so a version of kernel.py from before `lms.model.laws`
existed (self-contained) builds as well as the package's, which imports its laws.
"""
import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ORDER = ("laws", "kernel", "lanes")


def package_sources(**paths):
    """The package's laws.py, kernel.py and lanes.py, with any of them replaced by the paths given."""
    return {stem: Path(paths.get(stem) or ROOT / "lms" / "model" / f"{stem}.py") for stem in ORDER}


def build(name, sources, edit=None):
    """The modules built from `sources` ({"laws": path, "kernel": path, ...}), as {stem: module}.

    edit : optional function (stem, source) -> source applied before compiling.
    """
    built = {}
    for stem in ORDER:
        if stem not in sources:
            continue
        source = Path(sources[stem]).read_text().replace("cache=True", "cache=False")
        if edit is not None:
            source = edit(stem, source)

        def relative(match):
            other = match.group(1)
            if other in built:
                alias = f"_{name}_{other}"
                sys.modules[alias] = built[other]
                return f"from {alias} import"
            return f"from lms.model.{other} import"

        source = re.sub(r"^from \.(\w+) import", relative, source, flags=re.M)
        source = source.replace("from . import layout", "from lms.model import layout")
        module = importlib.util.module_from_spec(importlib.util.spec_from_loader(f"{name}_{stem}", loader=None))
        exec(compile(source, f"<{name} {stem}>", "exec"), module.__dict__)
        built[stem] = module
    return built


def without_inline(stem, source):
    """An `edit` for `build`: numba's inline="always" taken out (`lms.model.laws.inlined` made plain `jit`)."""
    edited = source.replace(', inline="always")', ")")
    assert stem != "laws" or edited != source, "no inline=\"always\" found in laws.py"
    return edited
