"""lms: lumped mass-spring models of vehicle front structures in frontal impact.

Reproduces S. M. Ofochebe, C. G. Ozoegwu, S. O. Enibe, "Performance
evaluation of vehicle front structure in crash energy management using lumped
mass spring system", Adv. Model. Simul. Eng. Sci. 2:2 (2015),
doi:10.1186/s40323-015-0020-1.

>>> import lms
>>> design = lms.load_dataset().design("normal")
>>> result = lms.simulate(design)  # default options: rigid unloading, elastic bottoming, Prandtl mounts
>>> result.peak_body_decel_g  # doctest: +SKIP
"""
from lms.model.dataset import PAPER_DATASET, Dataset, DatasetError, load_dataset
from lms.model.design import BARRIER, Design, Mass, Member
from lms.model.options import BOTTOMING, STEP_RULES, TWO_WAY, UNLOADING, Options
from lms.model.result import ZONE_NAMES, BatchResult, CrashResult
from lms.model.simulate import simulate, simulate_batch
from lms.model.tuning import Tuning, tune
from lms.model import result as _result


def _load_plots():
    """Import the views that draw `CrashResult.plot`'s figures (they register themselves): the package
    stands above the layers, the model below the views imports none of them."""
    from lms.views import plots  # noqa: F401


_result.load_plots = _load_plots

__all__ = [
    "BARRIER", "BOTTOMING", "PAPER_DATASET", "STEP_RULES", "TWO_WAY", "UNLOADING", "ZONE_NAMES", "BatchResult",
    "CrashResult", "Dataset",
    "DatasetError", "Design", "Mass", "Member", "Options", "Tuning", "load_dataset", "simulate",
    "simulate_batch", "tune",
]
