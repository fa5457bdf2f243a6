import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def pytest_configure(config):
    os.environ.setdefault("OMP_NUM_THREADS", "1")


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT


def run_snakemake(workdir: Path, *extra, check=True):
    """Run the project's Snakefile with ``workdir`` as working directory."""
    command = SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
                           "--cores", "2", *extra]
    return subprocess.run(command, capture_output=True, text=True, check=check)


@pytest.fixture(scope="session")
def test_scene_workdir(tmp_path_factory) -> Path:
    """A working directory in which the tiny `test` scene has run end to end (once per
    session; every test that needs DEM outputs shares it)."""
    workdir = tmp_path_factory.mktemp("campaign")
    shutil.copy(PROJECT / "config.yaml", workdir / "config.yaml")
    result = run_snakemake(workdir, "--config", "scene=test", check=False)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return workdir


def signal_when(process, ready, targets, signum, timeout=300.0, delay=0.0):
    """Send ``signum`` to the PIDs ``targets()`` returns as soon as ``ready()`` holds (polled
    while ``process`` runs, for at most ``timeout`` s, then after ``delay`` s).  Returns the
    ``time.perf_counter()`` of the signal and the PIDs, or (None, []) if it never held."""
    import os  # noqa: PLC0415
    import time  # noqa: PLC0415

    deadline = time.time() + timeout
    while time.time() < deadline and process.poll() is None:
        if ready():
            time.sleep(delay)
            pids = targets()
            sent = time.perf_counter()
            for pid in pids:
                os.kill(pid, signum)
            return sent, pids
        time.sleep(0.05)
    return None, []
