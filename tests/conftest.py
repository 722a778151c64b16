import os
import shutil

import pytest
from hypothesis import settings

import lms

# The same draws on every machine and every run, so that a CI verdict does not rest on a random seed;
# HYPOTHESIS_PROFILE=explore draws afresh (and keeps what it finds in .hypothesis/).
settings.register_profile("fixed", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))


@pytest.fixture(scope="session")
def dataset():
    return lms.load_dataset()


@pytest.fixture
def dataset_copy(tmp_path):
    """A writable copy of the paper's dataset folder."""
    folder = tmp_path / "dataset"
    shutil.copytree(lms.PAPER_DATASET, folder)
    return folder
