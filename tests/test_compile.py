"""How the kernels are built: what LLVM inlines into their step loops, and what compiles once.

The choices are the README's (Speed, First run): the member laws are inlined into the step loops by
LLVM (`lms.model.kernel.inline_into_callers`), not by numba; each kernel function compiles one
specialisation; what only compiled code calls gets no Python entry point (`compiled_only`), so no
Python code may call it. The kernels are built here from their sources with numba's disk cache off
(as benchmarks/kernel_ab.py and benchmarks/lanes_ab.py build them), so that their LLVM IR is at hand
and they come from no cache (the lanes' build calls the package's `member_step`, cached or not).
"""
import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

import lms
from lms.model import kernel, lanes, layout
from lms.model.simulate import _tables, member_table

pytestmark = pytest.mark.slow  # compiles the kernels again, with and without their attributes

ROOT = Path(__file__).resolve().parent.parent
# inlined into run_single's step loop; member_rare (the rare steps' exact work) stays a call
INLINED = ("member_step", "one_way_common", "two_way_common", "prandtl_step", "one_way_force")
# inlined into the batch's block
INLINED_LANES = ("_bases", "_book", "_one_way_lanes", "_prandtl_lanes", "_clipped_lanes")


def _benchmark(name):
    spec = importlib.util.spec_from_file_location(f"{name}_for_test", ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def inlined():
    """The package's kernel.py built uncached, after a run with and one without history."""
    module = _benchmark("kernel_ab").build("kernel_inlined", Path(kernel.__file__))
    run(module, True)
    run(module, False)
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


def calls_in(dispatcher, name):
    """Names of the functions the LLVM function `name` of a compiled dispatcher calls."""
    ir = "\n".join(dispatcher.inspect_llvm().values())
    body = re.search(rf"^define (?![^\n]*cpython)[^\n]*{mangled(name)}[^\n]*\{{(.*?)^\}}", ir, flags=re.S | re.M)
    assert body, f"no LLVM function of {name} found (has numba's name mangling changed?)"
    calls = set(re.findall(r"call [^@\n]*@([\w.$]+)", body.group(1)))
    # the pattern finds calls: each allocates through numba's runtime, which no LLVM can inline
    assert any(c.startswith("NRT_") for c in calls), calls
    return calls


def mangled(name):
    return f"{len(name)}{name}B"  # how numba's (Itanium) mangling spells a function's name


def called(names, calls):
    return [name for name in names if any(mangled(name) in c for c in calls)]


def test_the_member_laws_are_inlined_into_the_step_loop_by_their_attribute(inlined, tmp_path):
    source = Path(kernel.__file__).read_text()
    assert source.count("        inline_into_callers()\n") == len(INLINED)
    plain_file = tmp_path / "kernel_without_inline_attribute.py"
    plain_file.write_text(source.replace("        inline_into_callers()\n", "        pass\n"))
    plain = _benchmark("kernel_ab").build("kernel_plain", plain_file)
    for record in (True, False):  # the same numbers, history included
        assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(run(inlined, record), run(plain, record)))
    calls = calls_in(inlined.run_single, "run_single")
    assert called(INLINED, calls) == [], calls
    if not called(INLINED, calls_in(plain.run_single, "run_single")):  # what the attribute is for
        pytest.skip("LLVM inlines the member laws here unasked: the attribute's need is not shown")


def test_the_lane_laws_are_inlined_into_the_block():
    module = _benchmark("lanes_ab").build("lanes_inlined", lanes.LANES)
    designs = [lms.load_dataset().design("normal")] * 3
    options = lms.Options(t_end_s=0.002)
    P, _, _ = _tables(designs[0], designs, options)
    free, rear, front = designs[0].topology()
    inv_mass = 1.0 / np.array([[m.mass_kg for m in d.masses] for d in designs])[:, free]
    v0, e0, contact = (np.array([getattr(d, a) for d in designs], dtype=float)
                       for a in ("v0_mps", "initial_energy_j", "contact_loss_j"))
    n, nm, nf = P.shape[0], P.shape[1], inv_mass.shape[1]
    out = (np.empty((n, layout.N_SCALARS)), np.empty((n, nm, layout.N_MEMBER_SUMMARY)), np.empty((n, nf)),
           np.empty((n, nf)))
    for keep in (np.empty(0, np.int64), np.zeros(1, np.int64)):  # without and with kept accelerations
        rows = options.n_steps // options.record_every + 1
        acc = np.empty((n, rows, 1)) if keep.size else np.empty((0, 0, 0))
        module.run_lanes(P, inv_mass, rear, front, v0, e0, contact, 0, layout.UNLOADING_CODES[options.unloading],
                         layout.TWO_WAY_CODES[options.two_way], 1.0 / options.sign_velocity_mps, options.dt_s,
                         options.n_steps, options.record_every, keep, acc, *out)
    calls = calls_in(module._block, "_block")
    assert called(INLINED_LANES, calls) == [], calls
    once(module)


def once(module):
    """Every numba function of a module compiled one specialisation, or none."""
    from numba.core.registry import CPUDispatcher

    many = {name: f.signatures for name, f in vars(module).items()
            if isinstance(f, CPUDispatcher) and len(f.signatures) > 1}
    assert not many, many  # e.g. a literal argument (`_record(0, ...)`) compiles a function of its own


def test_each_kernel_function_compiles_once_for_runs_with_and_without_history(inlined):
    once(inlined)
    assert len(inlined._record.signatures) == 1 and len(inlined.run_single.signatures) == 1


def test_no_python_code_calls_a_function_built_without_a_python_entry_point():
    """Called from Python, a function numba built without its CPython wrapper crashes the interpreter."""
    from numba.core.registry import CPUDispatcher

    internal = {name for module in (kernel, lanes) for name, f in vars(module).items()
                if isinstance(f, CPUDispatcher) and f.targetoptions.get("no_cpython_wrapper")}
    assert {"member_step", "member_rare", "_block", "_record"} <= internal
    callers = []
    for path in [*ROOT.glob("lms/*.py"), *ROOT.glob("tests/*.py"), *ROOT.glob("benchmarks/*.py"),
                 *ROOT.glob("pipelines/*.py"), *ROOT.glob("notebooks/*.ipynb")]:
        text = path.read_text()
        own = path.parent.name == "lms" and path.name in ("kernel.py", "lanes.py")  # compiled code calls them
        callers += [(path.name, name) for name in internal if re.search(rf"\.{name}\(", text)
                    or (not own and re.search(rf"^\s*from [\w.]+ import [^\n]*\b{name}\b", text, flags=re.M))]
    assert not callers, callers
