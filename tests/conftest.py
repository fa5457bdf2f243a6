import os
from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT


def pytest_configure(config):
    os.environ.setdefault("OMP_NUM_THREADS", "1")
