"""How the kernels are built: each kernel function compiles one specialisation.

The kernels are built here from their sources with numba's disk cache off (as benchmarks/kernel_ab.py
and benchmarks/lanes_ab.py build them), so that they come from no cache.
"""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import lms
from lms.model import kernel, layout
from lms.model.tables import member_table

pytestmark = pytest.mark.slow  # compiles the kernel again

ROOT = Path(__file__).resolve().parent.parent


def _benchmark(name):
    spec = importlib.util.spec_from_file_location(f"{name}_for_test", ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(module, record):
    """The paper's normal design for 2 ms through module.run_single: summary and history arrays."""
    options = lms.Options(t_end_s=0.002)
    design = lms.load_dataset().design("normal")
    P = member_table(design, options)
    free, rear, front = design.topology()
    inv_mass = 1.0 / np.array([design.masses[i].mass_kg for i in free])
    nm, nf = P.shape[0], inv_mass.shape[0]
    rows = options.n_steps // options.record_every + 1 if record else 0
    history = (np.empty(rows), np.empty((rows, nf)), np.empty((rows, nf)), np.empty((rows, nf)),
               np.empty((rows, nm)), np.empty((rows, nm)), np.empty((rows, nm)), np.empty((rows, nm)),
               np.empty((rows, nm), np.int8), np.empty(rows))
    out = (np.empty(layout.N_SCALARS), np.empty((nm, layout.N_MEMBER_SUMMARY)), np.empty(nf), np.empty(nf))
    module.run_single(P, inv_mass, rear, front, design.v0_mps, design.initial_energy_j, design.contact_loss_j, 0,
                      layout.UNLOADING_CODES[options.unloading], layout.TWO_WAY_CODES[options.two_way],
                      1.0 / options.sign_velocity_mps, options.dt_s, options.n_steps, options.record_every,
                      *history, *out)
    return out + history


def once(module):
    """Every numba function of a module compiled one specialisation, or none."""
    from numba.core.registry import CPUDispatcher

    many = {name: f.signatures for name, f in vars(module).items()
            if isinstance(f, CPUDispatcher) and len(f.signatures) > 1}
    assert not many, many  # e.g. a literal argument (`_record(0, ...)`) compiles a function of its own


def test_each_kernel_function_compiles_once_for_runs_with_and_without_history():
    module = _benchmark("kernel_ab").build("kernel_once", Path(kernel.__file__))
    with_history, without = run(module, True), run(module, False)
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(with_history[:4], without[:4]))
    once(module)
    assert len(module._record.signatures) == 1 and len(module.run_single.signatures) == 1
