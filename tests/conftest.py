import shutil

import pytest

import lms


@pytest.fixture(scope="session")
def dataset():
    return lms.load_dataset()


@pytest.fixture
def dataset_copy(tmp_path):
    """A writable copy of the paper's dataset folder."""
    folder = tmp_path / "dataset"
    shutil.copytree(lms.PAPER_DATASET, folder)
    return folder
