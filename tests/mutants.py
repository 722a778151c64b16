"""Planted law bugs, for tests/test_mutations.py.

Two kinds. `MUTANTS` break the set-up of a law at run time (a pytest plugin, loaded with
``-p mutants`` and the bug named in ``LMS_MUTANT``): a wrong column of the member table, a wrong
option code. `SOURCE_MUTANTS` break the compiled law code itself: each is a one-line edit of
``lms/model/laws.py`` or ``lms/model/kernel.py`` that tests/test_mutations.py applies to a copy of the package. Each is what a
plausible slip would do; the suite is proven only if each of them makes a test fail.
"""
import os

import numpy as np


def _scale_column(column, factor, one_way_only=True):
    def patch():
        import importlib

        from lms.model import kernel

        simulate = importlib.import_module("lms.model.simulate")  # the module, not lms.model.simulate the function
        table = simulate.member_table

        def broken(design, options, tuning=None):
            P = table(design, options, tuning).copy()
            rows = P[:, kernel.TWO] == 0.0 if one_way_only else np.ones(len(P), bool)
            P[rows, column] *= factor
            return P

        simulate.member_table = broken
    return patch


def _code(table, name, other):
    def patch():
        from lms.model import kernel

        getattr(kernel, table)[name] = getattr(kernel, other)
    return patch


def _beyond_column():
    from lms.model import layout

    layout.WORK_BEYOND_END = layout.WORK_END


def _column(name):
    from lms.model import kernel

    return getattr(kernel, name)


MUTANTS = {
    "steady_force_x1.3": lambda: _scale_column(_column("FS"), 1.3)(),
    "elastic_slope_x1.1": lambda: _scale_column(_column("K"), 1.1)(),
    "bottoming_slope_x0.5": lambda: _scale_column(_column("KB"), 0.5, one_way_only=False)(),
    "rigid_reads_elastic": _code("UNLOADING_CODES", "rigid", "ELASTIC"),
    "paper_sign_reads_rigid": _code("UNLOADING_CODES", "paper-sign", "RIGID"),
    "prandtl_reads_clipped": _code("TWO_WAY_CODES", "prandtl", "CLIPPED"),
    "beyond_length_reads_all_work": _beyond_column,
}


def pytest_configure(config):
    name = os.environ.get("LMS_MUTANT")
    if name:
        MUTANTS[name]()


# (what, the file, the line as written there, the slip)
SOURCE_MUTANTS = {
    "unloading_beyond_L_with_k": ("lms/model/laws.py", "    ku = unloading_slope(dmax, p)", "    ku = p[K]"),
    "prandtl_tension_bound_from_zt": ("lms/model/laws.py", "        lo = zc - d", "        lo = zt - d"),
    "stack_energy_without_its_steady_force": (
        "lms/model/kernel.py", "    beyond = p[FB] * (e_new - e_old) + 0.5 * p[KB] * (e_new * e_new - e_old * e_old)",
        "    beyond = 0.5 * p[KB] * (e_new * e_new - e_old * e_old)"),
    # the bottoming line, written once for the envelope, paper-sign and the stack: F_S instead of F_B
    "bottoming_line_from_the_steady_force": (
        "lms/model/laws.py", "    return p[FB] + p[KB] * (d - p[L])", "    return p[FS] + p[KB] * (d - p[L])"),
    "paper_sign_pulls_beyond_L": (
        "lms/model/laws.py", "    sign = max(0.0, beyond_length(d, p)) if d > p[L] else sign",
        "    sign = min(1.0, max(-1.0, rate * inv_vs)) * beyond_length(d, p) if d > p[L] else sign"),
}
