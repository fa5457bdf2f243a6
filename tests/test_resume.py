"""A case killed with SIGKILL part-way, or stopped with SIGTERM, resumes from its checkpoint
when the same command is run again: the averaging window is complete, nothing is
double-counted, and the result agrees statistically with an uninterrupted run.

SIGTERM (what SLURM and `kill` send) is sent to the case's Python process only, as SLURM
sends it to the processes of a job step; with periodic checkpoints switched off, the
checkpoint found afterwards can only have been written on the signal.
"""

import json
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE, signal_when

#: every test here starts LAMMPS (directly or through a Snakemake run)
pytestmark = pytest.mark.slow

CASE = "theta25_mu0.5"


#: the SIGTERM'd case must be gone within this many seconds (the driver's promise)
SIGTERM_DEADLINE = 60.0
#: no periodic checkpoint in the SIGTERM run: only the phase ends and the signal write one
NO_PERIODIC_CHECKPOINTS = 1.0e6
#: the SIGTERM is sent once this many production blocks have started ...
SIGTERM_IN_BLOCK = 3
#: ... and this many wall seconds later: part-way through that block
SIGTERM_DELAY = 0.3


def scene_config(checkpoint_seconds=0.0):
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scene"] = "test"
    scene = config["scenes"]["test"]
    scene["checkpoint_seconds"] = checkpoint_seconds  # 0: at every segment and block
    scene["protocol"].update(production_time=16.0, n_blocks=8)
    scene["studies"] = {"base": scene["studies"]["base"]}
    return config


def command(workdir):
    return SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
                        "--cores", "1", f"results/test/base/{CASE}/fields.nc"]


def job_processes(workdir, marker: str = "analysis.dem.cli"):
    """PIDs of the DEM job started from ``workdir``: every process whose command line holds
    ``marker`` (by default the entry point ``analysis.dem.cli``: its shell, the MPI launcher
    and the ranks; ``multiprocessing``: a bracket's spawned starts) with ``workdir`` as its
    working directory."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as handle:
                cmdline = handle.read().decode(errors="replace")
            cwd = os.readlink(f"/proc/{entry}/cwd")
        except OSError:
            continue
        if marker in cmdline and cwd == os.path.realpath(workdir):
            pids.append(int(entry))
    return pids


def checkpointed_block(state):
    """Production block reached by the checkpoint ``state`` (a state.json path), or None."""
    try:
        saved = json.loads(state.read_text())["state"]
    except (OSError, ValueError):
        return None  # not written yet (it is replaced by a rename, never rewritten in place)
    if saved["phase"] == "production" and saved["production"]:
        return saved["production"]["block"]
    return None


def prepare(tmp_path, name, checkpoint_seconds=0.0):
    workdir = tmp_path / name
    workdir.mkdir()
    (workdir / "config.yaml").write_text(yaml.safe_dump(scene_config(checkpoint_seconds)))
    return workdir


def staged_versions(checkpoints, seen):
    """Add to ``seen`` the version (inode, mtime) of the restart file staged at the start of
    each production block, once the end of equilibration has been checkpointed."""
    try:
        saved = json.loads((checkpoints / "state.json").read_text())
        staged = checkpoints / f"state-{saved['generation'] + 1}.restart"
        if saved["state"]["phase"] == "production":
            info = staged.stat()
            seen.add((info.st_ino, info.st_mtime_ns))
    except (OSError, ValueError):
        pass  # not written yet, or being replaced
    return seen


def case_pythons(workdir):
    """The Python process(es) of the case (not its shell or MPI launcher)."""
    found = []
    for pid in job_processes(workdir):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as handle:
                argv0 = handle.read().split(b"\0")[0].decode()
        except OSError:
            continue
        if "python" in os.path.basename(argv0):
            found.append(pid)
    return found


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("straight")
    workdir = prepare(tmp_path, "straight")
    result = subprocess.run(command(workdir), capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    return {"workdir": workdir,
            "fields": xr.load_dataset(workdir / "results" / "test" / "base" / CASE / "fields.nc")}


@pytest.fixture(scope="module")
def terminated(tmp_path_factory, straight):
    tmp_path = tmp_path_factory.mktemp("sigterm")
    workdir = prepare(tmp_path, "terminated", NO_PERIODIC_CHECKPOINTS)
    shutil.copytree(straight["workdir"] / "resources", workdir / "resources")  # same base
    checkpoints = workdir / "results" / "test" / "checkpoints" / "base" / CASE
    log = workdir / "results" / "test" / "logs" / "base" / f"{CASE}.log"
    process = subprocess.Popen(command(workdir), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    staged = set()
    sent_at, pythons = signal_when(
        process, lambda: len(staged_versions(checkpoints, staged)) >= SIGTERM_IN_BLOCK,
        lambda: case_pythons(workdir), signal.SIGTERM, delay=SIGTERM_DELAY)
    assert sent_at is not None and pythons, "the run finished before it could be signalled"
    while case_pythons(workdir) and time.perf_counter() - sent_at < 2 * SIGTERM_DEADLINE:
        time.sleep(0.05)
    exit_seconds = time.perf_counter() - sent_at
    snakemake_status = process.wait(timeout=120)
    saved = json.loads((checkpoints / "state.json").read_text())
    fields = workdir / "results" / "test" / "base" / CASE / "fields.nc"
    stopped = {"exit_seconds": exit_seconds, "snakemake_status": snakemake_status,
               "saved": saved, "log": log.read_text(), "fields_after_stop": fields.exists()}
    resumed = subprocess.run(command(workdir), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    stopped.update(resumed=xr.load_dataset(fields), checkpoints=checkpoints,
                   resumed_log=log.read_text())
    return stopped


def test_sigterm_checkpoints_and_exits_nonzero_within_a_minute(terminated):
    print(f"SIGTERM to exit: {terminated['exit_seconds']:.2f} s")
    assert terminated["exit_seconds"] < SIGTERM_DEADLINE, terminated["exit_seconds"]
    assert terminated["snakemake_status"] != 0  # the job failed: Snakemake reruns it
    assert not terminated["fields_after_stop"]
    saved = terminated["saved"]["state"]
    # with periodic checkpoints off, a production checkpoint past block 0 was written on
    # the signal: the start of the block that was running (a partial block is rerun)
    assert saved["phase"] == "production"
    assert saved["production"]["block"] >= SIGTERM_IN_BLOCK - 1
    log = terminated["log"]
    assert "stopped by SIGTERM" in log and "checkpointed on the signal" in log
    assert "run the same command again" in log


def test_sigterm_run_resumes_to_the_uninterrupted_result(terminated, straight):
    ds, reference = terminated["resumed"], straight["fields"]
    assert ds.attrs["resumed_from_checkpoint"] == 1
    assert "resuming from checkpoint" in terminated["resumed_log"]
    assert ds.attrs["steps"] == reference.attrs["steps"]
    assert ds.sizes["block"] == reference.sizes["block"]
    np.testing.assert_array_equal(ds["block_samples"].values,
                                  ds.attrs["production_samples_per_block"])
    assert_agree(ds, reference)
    assert not terminated["checkpoints"].exists()


@pytest.fixture(scope="module")
def runs(tmp_path_factory, straight):
    tmp_path = tmp_path_factory.mktemp("resume")
    killed = prepare(tmp_path, "killed")
    shutil.copytree(straight["workdir"] / "resources", killed / "resources")  # same base
    state = killed / "results" / "test" / "checkpoints" / "base" / CASE / "state.json"
    process = subprocess.Popen(command(killed), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 300
    killed_in = None
    while time.time() < deadline and process.poll() is None:
        block = checkpointed_block(state)
        if block is not None and block >= 3:
            # the job dies as on a node failure or the OOM killer: SIGKILL, no clean-up
            for pid in job_processes(killed):
                os.kill(pid, signal.SIGKILL)
            killed_in = block
            break
        time.sleep(0.05)
    assert process.wait() != 0  # Snakemake reports the failed job
    assert killed_in is not None, "the run finished before it could be killed"
    fields = killed / "results" / "test" / "base" / CASE / "fields.nc"
    assert not fields.exists()  # nothing under the final name after the kill
    resumed = subprocess.run(command(killed), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    return {"killed_in_block": killed_in, "resumed": xr.load_dataset(fields),
            "straight": straight["fields"],
            "checkpoints": killed / "results" / "test" / "checkpoints" / "base" / CASE}


def test_resumed_run_completes_its_window_once(runs):
    ds = runs["resumed"]
    assert ds.attrs["resumed_from_checkpoint"] == 1
    assert ds.sizes["block"] == 8
    per_block = ds.attrs["production_samples_per_block"]
    np.testing.assert_array_equal(ds["block_samples"].values, per_block)  # no block twice
    np.testing.assert_allclose(np.diff(ds["block_end_time"].values), ds.attrs["block_duration"])
    assert np.all(np.diff(ds["block_wall_seconds"].values) > 0)
    straight = runs["straight"]
    assert ds.attrs["production_time"] == pytest.approx(straight.attrs["production_time"])
    assert ds.attrs["steps"] == straight.attrs["steps"]
    assert not runs["checkpoints"].exists()  # cleared once the outputs were written


def test_resumed_run_agrees_with_an_uninterrupted_one(runs):
    assert_agree(runs["resumed"], runs["straight"])


def assert_agree(a, b):
    """Bulk fields within 4 combined standard errors (+2 %), bulk velocity within 30 %."""
    bulk = slice(1.0, 4.0)
    for name in ("packing_fraction", "shear_stress", "normal_stress_yy"):
        diff = a[name].sel(y=bulk) - b[name].sel(y=bulk)
        error = np.hypot(a[f"{name}_stderr"].sel(y=bulk), b[f"{name}_stderr"].sel(y=bulk))
        assert np.all(np.abs(diff) <= 4 * error + 0.02 * np.abs(b[name].sel(y=bulk))), name
    va, vb = float(a["velocity_x"].sel(y=bulk).mean()), float(b["velocity_x"].sel(y=bulk).mean())
    assert va == pytest.approx(vb, rel=0.3)
