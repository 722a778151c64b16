"""The README's Python section runs as written: every ```python block, in a fresh interpreter."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.M | re.S)


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_a_readme_block_runs(k, tmp_path):
    """Each block exits cleanly from an empty folder (no checkout-relative path), matplotlib off screen."""
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])  # this checkout's lms, not another
    done = subprocess.run([sys.executable, "-c", BLOCKS[k]], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600, env={**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": path})
    assert done.returncode == 0, f"README block {k + 1} failed:\n{BLOCKS[k]}\n{done.stderr[-3000:]}"


def test_the_first_block_prints_the_paper_cars_summary(tmp_path):
    # what the quick start prints is the package's own number for the paper's car, not just any output
    import lms

    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, "-c", BLOCKS[0]], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600, env={**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": path})
    assert done.returncode == 0, done.stderr[-3000:]
    peak = re.search(r"^peak_body_decel_g\s+(\S+)$", done.stdout, flags=re.M)
    assert peak, done.stdout[:3000]
    expected = lms.simulate(lms.load_dataset().design("normal")).peak_body_decel_g
    assert float(peak.group(1)) == pytest.approx(expected, rel=1e-5)
