"""A DEM case on 2 MPI ranks (scene key `mpi_ranks`, Snakemake resources `tasks` and `mpi`).

* The same physics as 1 rank: from the same start, 2 ranks follow the 1-rank trajectory
  (positions, velocities, spins, contact forces gathered by the driver) to round-off until
  chaos amplifies the round-off of the different summation order (here after ~2-4 10^4
  steps), so the comparison is made after a few thousand steps.
* Through Snakemake: the case runs under mpiexec on 2 ranks, is killed with SIGKILL part-way
  and resumes from its checkpoint on 2 ranks; the averaging window is complete, nothing is
  double-counted, and the case has the atoms and production window of the same case
  on 1 rank.
* SIGTERM to rank 0 alone: both ranks stop at the same step (the decision is collective; a
  rank left behind would wait forever in the next collective call), the checkpoint is
  written, and the case resumes on 2 ranks to the 1-rank case's steps.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE
from test_resume import (
    CASE,
    NO_PERIODIC_CHECKPOINTS,
    SIGTERM_DEADLINE,
    SIGTERM_DELAY,
    SIGTERM_IN_BLOCK,
    case_pythons,
    checkpointed_block,
    job_processes,
    scene_config,
    staged_versions,
)

pytestmark = pytest.mark.slow
FIELDS = f"results/test/base/{CASE}/fields.nc"


def command(workdir):
    return SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
                        "--cores", "2", "-p", FIELDS]


def prepare(tmp_path, name, ranks, checkpoint_seconds=0.0):
    workdir = tmp_path / name
    workdir.mkdir()
    config = scene_config(checkpoint_seconds)
    config["scenes"]["test"]["mpi_ranks"] = ranks
    (workdir / "config.yaml").write_text(yaml.safe_dump(config))
    return workdir


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("mpi")
    two = prepare(tmp_path, "two_ranks", 2)
    state = two / "results" / "test" / "checkpoints" / "base" / CASE / "state.json"
    process = subprocess.Popen(command(two), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, start_new_session=True)
    deadline = time.time() + 300
    killed_in, launched_with = None, []
    while time.time() < deadline and process.poll() is None:
        block = checkpointed_block(state)
        if block is not None and block >= 3:
            pids = job_processes(two)
            for pid in pids:
                try:
                    with open(f"/proc/{pid}/cmdline", "rb") as handle:
                        launched_with.append(handle.read().split(b"\0")[0].decode())
                except OSError:
                    pass
            for pid in pids:  # launcher and ranks die as on a node failure: no clean-up
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            killed_in = block
            break
        time.sleep(0.05)
    output, _ = process.communicate(timeout=120)
    assert process.returncode != 0, output[-3000:]  # Snakemake reports the failed job
    assert killed_in is not None, "the run finished before it could be killed"
    assert not (two / FIELDS).exists()
    resumed = subprocess.run(command(two), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout[-3000:] + resumed.stderr[-3000:]
    one = prepare(tmp_path, "one_rank", 1)
    shutil.copytree(two / "resources", one / "resources")  # same base packing
    straight = subprocess.run(command(one), capture_output=True, text=True, timeout=300)
    assert straight.returncode == 0, straight.stdout[-3000:] + straight.stderr[-3000:]
    return {"workdir": two, "killed_in_block": killed_in, "launched_with": launched_with,
            "shell_two": output + resumed.stdout + resumed.stderr,
            "shell_one": straight.stdout + straight.stderr,
            "two": xr.load_dataset(two / FIELDS), "one": xr.load_dataset(one / FIELDS),
            "checkpoints": two / "results" / "test" / "checkpoints" / "base" / CASE}


def test_two_ranks_are_launched_through_the_mpi_resource(runs):
    assert "-n 2 " in runs["shell_two"] and "mpiexec" in runs["shell_two"]
    assert any(os.path.basename(cmd).startswith("mpiexec") for cmd in runs["launched_with"])
    assert "mpiexec" not in runs["shell_one"]  # one rank runs without a launcher
    assert runs["two"].attrs["mpi_ranks"] == 2
    assert runs["one"].attrs["mpi_ranks"] == 1


def test_resumed_two_rank_run_completes_its_window_once(runs):
    ds, one = runs["two"], runs["one"]
    assert ds.attrs["resumed_from_checkpoint"] == 1
    assert ds.sizes["block"] == 8
    np.testing.assert_array_equal(ds["block_samples"].values,
                                  ds.attrs["production_samples_per_block"])
    np.testing.assert_allclose(np.diff(ds["block_end_time"].values), ds.attrs["block_duration"])
    assert ds.attrs["production_time"] == pytest.approx(one.attrs["production_time"])
    assert ds.attrs["atoms"] == one.attrs["atoms"]
    assert not runs["checkpoints"].exists()


@pytest.fixture(scope="module")
def trajectories(runs, tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("trajectories")
    (base,) = (runs["workdir"] / "resources" / "base").glob("*.npz")
    script = PROJECT / "tests" / "mpi_trajectory.py"
    mpiexec = os.path.join(os.path.dirname(sys.executable), "mpiexec")
    out = {}
    for ranks, launcher in ((1, []), (2, [mpiexec, "-n", "2"])):
        target = tmp_path / f"ranks{ranks}.npz"
        result = subprocess.run(launcher + [sys.executable, str(script), str(base), str(target)],
                                capture_output=True, text=True, timeout=300,
                                env={**os.environ, "OMP_NUM_THREADS": "1"})
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        out[ranks] = dict(np.load(target))
    return out


def test_two_ranks_follow_the_one_rank_trajectory(trajectories):
    one, two = trajectories[1], trajectories[2]
    assert int(one["ranks"]) == 1 and int(two["ranks"]) == 2
    for steps in (500, 3000):
        x1 = one[f"x{steps}"]
        assert np.abs(two[f"x{steps}"] - x1).max() < 1e-8, steps
        assert np.abs(two[f"v{steps}"] - one[f"v{steps}"]).max() < 1e-6, steps
        assert np.abs(two[f"omega{steps}"] - one[f"omega{steps}"]).max() < 1e-5, steps
        for part in ("normal", "tangential"):  # gathered from both ranks' local contacts
            a, b = two[f"{part}{steps}"], one[f"{part}{steps}"]
            assert np.abs(a - b).max() < 1e-6 * max(1.0, np.abs(b).max()), (part, steps)
        assert float(two[f"overlap{steps}"]) == pytest.approx(float(one[f"overlap{steps}"]),
                                                              rel=1e-6)
        assert float(two[f"energy{steps}"]) == pytest.approx(float(one[f"energy{steps}"]),
                                                             rel=1e-9)
    assert np.abs(one["normal3000"]).max() > 1.0  # contacts carry load by then
    # the layer has moved: the comparison is not one of two frozen states
    assert np.abs(one["x3000"] - one["x500"]).max() > 0.05


def mpi_rank(pid):
    """The MPI rank of process ``pid`` (PMI_RANK in its environment), or None."""
    try:
        with open(f"/proc/{pid}/environ", "rb") as handle:
            environ = dict(item.split(b"=", 1) for item in handle.read().split(b"\0") if b"=" in item)
    except OSError:
        return None
    rank = environ.get(b"PMI_RANK")
    return None if rank is None else int(rank)


@pytest.fixture(scope="module")
def terminated(runs, tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("mpi_sigterm")
    two = prepare(tmp_path, "two_ranks", 2, NO_PERIODIC_CHECKPOINTS)
    shutil.copytree(runs["workdir"] / "resources", two / "resources")  # same base packing
    checkpoints = two / "results" / "test" / "checkpoints" / "base" / CASE
    process = subprocess.Popen(command(two), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 300
    sent_at, ranks, staged = None, {}, set()
    while time.time() < deadline and process.poll() is None:
        if len(staged_versions(checkpoints, staged)) >= SIGTERM_IN_BLOCK:
            time.sleep(SIGTERM_DELAY)
            ranks = {mpi_rank(pid): pid for pid in case_pythons(two)}
            sent_at = time.perf_counter()
            os.kill(ranks[0], signal.SIGTERM)  # rank 0 only
            break
        time.sleep(0.05)
    assert sent_at is not None and sorted(ranks) == [0, 1], ranks
    while case_pythons(two) and time.perf_counter() - sent_at < 2 * SIGTERM_DEADLINE:
        time.sleep(0.05)
    exit_seconds = time.perf_counter() - sent_at
    left = case_pythons(two)
    for pid in left:  # a rank left waiting in a collective call: end it, the test fails
        os.kill(pid, signal.SIGKILL)
    status = process.wait(timeout=120)
    saved = json.loads((checkpoints / "state.json").read_text())["state"]
    log = (two / "results" / "test" / "logs" / "base" / f"{CASE}.log").read_text()
    resumed = subprocess.run(command(two), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout[-3000:] + resumed.stderr[-3000:]
    return {"exit_seconds": exit_seconds, "left": left, "status": status, "saved": saved,
            "log": log, "resumed": xr.load_dataset(two / FIELDS)}


def test_sigterm_to_rank_0_stops_both_ranks_with_a_checkpoint(terminated):
    print(f"SIGTERM to rank 0 until both ranks exited: {terminated['exit_seconds']:.2f} s")
    assert not terminated["left"], "a rank did not stop"
    assert terminated["exit_seconds"] < SIGTERM_DEADLINE, terminated["exit_seconds"]
    assert terminated["status"] != 0
    assert terminated["saved"]["phase"] == "production"
    assert terminated["saved"]["production"]["block"] >= SIGTERM_IN_BLOCK - 1
    assert "checkpointed on the signal" in terminated["log"]


def test_sigterm_two_rank_case_resumes_to_the_full_window(terminated, runs):
    ds, one = terminated["resumed"], runs["one"]
    assert ds.attrs["mpi_ranks"] == 2 and ds.attrs["resumed_from_checkpoint"] == 1
    assert ds.attrs["steps"] == one.attrs["steps"]
    np.testing.assert_array_equal(ds["block_samples"].values,
                                  ds.attrs["production_samples_per_block"])
