"""A case killed with SIGKILL part-way resumes from its checkpoint when the same command is
run again: the averaging window is complete, nothing is double-counted, and the result
agrees statistically with an uninterrupted run."""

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

from conftest import PROJECT, SNAKEMAKE

CASE = "theta25_mu0.5"


def scene_config():
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scene"] = "test"
    scene = config["scenes"]["test"]
    scene["checkpoint_seconds"] = 0.0  # checkpoint at every segment and block
    scene["protocol"].update(production_time=16.0, n_blocks=8)
    scene["studies"] = {"base": scene["studies"]["base"]}
    return config


def command(workdir):
    return SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(workdir),
                        "--cores", "1", f"results/test/base/{CASE}/fields.nc"]


def job_processes(workdir):
    """PIDs of the DEM job started from ``workdir``: every process running the entry point
    ``analysis.dem.cli`` (its shell, the MPI launcher and the ranks) with ``workdir`` as its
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
        if "analysis.dem.cli" in cmdline and cwd == os.path.realpath(workdir):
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


def prepare(tmp_path, name):
    workdir = tmp_path / name
    workdir.mkdir()
    (workdir / "config.yaml").write_text(yaml.safe_dump(scene_config()))
    return workdir


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("resume")
    killed = prepare(tmp_path, "killed")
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
    straight = prepare(tmp_path, "straight")
    shutil.copytree(killed / "resources", straight / "resources")  # same base packing
    result = subprocess.run(command(straight), capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    return {"killed_in_block": killed_in, "resumed": xr.load_dataset(fields),
            "straight": xr.load_dataset(straight / "results" / "test" / "base" / CASE / "fields.nc"),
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
    a, b = runs["resumed"], runs["straight"]
    bulk = slice(1.0, 4.0)
    for name in ("packing_fraction", "shear_stress", "normal_stress_yy"):
        diff = a[name].sel(y=bulk) - b[name].sel(y=bulk)
        error = np.hypot(a[f"{name}_stderr"].sel(y=bulk), b[f"{name}_stderr"].sel(y=bulk))
        assert np.all(np.abs(diff) <= 4 * error + 0.02 * np.abs(b[name].sel(y=bulk))), name
    va, vb = float(a["velocity_x"].sel(y=bulk).mean()), float(b["velocity_x"].sel(y=bulk).mean())
    assert va == pytest.approx(vb, rel=0.3)
