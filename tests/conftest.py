import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.dem.lammps_loader import FORBID_VARIABLE

PROJECT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def pytest_configure(config):
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if config.option.markexpr == "not slow":  # the fast subset: no LAMMPS anywhere, fixtures
        os.environ[FORBID_VARIABLE] = "1"     # and Snakemake runs included


_DURATIONS = {"fast": [0, 0.0], "slow": [0, 0.0]}


def pytest_runtest_logreport(report):
    kind = "slow" if "slow" in report.keywords else "fast"
    _DURATIONS[kind][1] += report.duration
    if report.when == "call":
        _DURATIONS[kind][0] += 1


def pytest_terminal_summary(terminalreporter):
    """The time of the fast subset (tests not marked slow: no LAMMPS) and of the slow tests,
    setup and teardown included, so that the CI log shows what ``-m "not slow"`` costs."""
    for kind, (count, seconds) in _DURATIONS.items():
        if count:
            terminalreporter.write_line(f"{kind} tests ({'not ' if kind == 'fast' else ''}"
                                        f"marked slow): {count} in {seconds:.1f} s")


@pytest.fixture(autouse=True)
def forbid_lammps_unless_slow(request, monkeypatch):
    """A test not marked ``slow`` cannot start LAMMPS, in its own process or in a Snakemake
    run it starts (the variable is inherited): ``pytest -m "not slow"`` never runs LAMMPS."""
    if "slow" not in request.keywords:
        monkeypatch.setenv(FORBID_VARIABLE, "1")
    else:
        monkeypatch.delenv(FORBID_VARIABLE, raising=False)


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT


def run_snakemake(workdir: Path, *extra, check=True):
    """Run the project's Snakefile with ``workdir`` as working directory."""
    command = SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
                           "--cores", "2", *extra]
    return subprocess.run(command, capture_output=True, text=True, check=check)


def _run_test_scene(workdir: Path) -> None:
    workdir.mkdir(parents=True, exist_ok=True)
    shutil.copy(PROJECT / "config.yaml", workdir / "config.yaml")
    result = run_snakemake(workdir, "--config", "scene=test", check=False)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]


@pytest.fixture(scope="session")
def test_scene_workdir(tmp_path_factory) -> Path:
    """A working directory in which the tiny `test` scene has run end to end (once per
    session; every test that needs DEM outputs shares it).

    Under pytest-xdist the scene runs once for all workers (the first to ask runs it, on
    both cores, while the others wait on a lock) and each worker gets its own copy,
    modification times and Snakemake's records kept, so that no worker sees another's
    edits."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:
        workdir = tmp_path_factory.mktemp("campaign")
        _run_test_scene(workdir)
        return workdir
    import fcntl

    root = tmp_path_factory.getbasetemp().parent  # shared by the workers of this session
    shared, done = root / "test_scene_campaign", root / "test_scene_campaign.done"
    with open(root / "test_scene_campaign.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            shutil.rmtree(shared, ignore_errors=True)  # a failed run of another worker
            _run_test_scene(shared)
            done.touch()
    workdir = tmp_path_factory.mktemp("campaign")
    shutil.copytree(shared, workdir, symlinks=True, dirs_exist_ok=True)
    return workdir


def signal_when(process, ready, targets, signum, timeout=300.0, delay=0.0):
    """Send ``signum`` to the PIDs ``targets()`` returns as soon as ``ready()`` holds (polled
    while ``process`` runs, for at most ``timeout`` s, then after ``delay`` s).  Returns the
    ``time.perf_counter()`` of the signal and the PIDs, or (None, []) if it never held."""
    import os
    import time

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


def assert_checkpoints_after_the_end(case_checkpoints: Path, fields) -> None:
    """What a finished bracket leaves in its checkpoint folder ``case_checkpoints``: nothing
    once certified; else each start's checkpoint at the cap (phase equilibration, the
    fields' segments, no verdict yet), from which the case continues past its cap."""
    from analysis.dem.checkpoint import CONTINUATION_SUFFIX, read_committed_state
    from analysis.fields.steady_state import STEADY

    if fields.attrs["steady_state_status"] == STEADY:
        assert not case_checkpoints.exists() or not any(case_checkpoints.iterdir())
        return
    starts = [s.strip() for s in str(fields.attrs["bracket_starts"]).split(",")]
    assert sorted(p.name for p in case_checkpoints.iterdir()) == sorted(starts)
    assert not any(p.name.endswith(CONTINUATION_SUFFIX) for p in case_checkpoints.iterdir())
    for start in starts:
        state = read_committed_state(case_checkpoints / start)
        assert state["phase"] == "equilibration" and "status" not in state["equilibration"]
        assert len(state["equilibration"]["energies"]) == fields.sizes["bracket_segment"]
