"""The bracket (analysis.dem.bracket): two starts of a mixture on opposite sides of its
steady state, compared after every segment; certified only when they agree."""

import numpy as np
import pytest
import xarray as xr
from conftest import assert_checkpoints_after_the_end

from analysis.dem.bracket import decide, noise_window
from analysis.fields import steady_state as ss

PROTOCOL = {"min_equilibration_time": 4.0, "segment_time": 1.0, "steady_window": 4}
BRACKET = {"precision": 0.02, "separation_precision": 0.05}


def report(separations, profiles, own=ss.EVOLVING, final=False):
    profiles = np.asarray(profiles, dtype=float)
    return {"separations": list(separations), "profiles": profiles.tolist(),
            "bulk": np.ones(profiles.shape[1], dtype=bool), "own_status": own, "final": final}


def histories(n, start, rng, level=2.0, noise=0.005):
    t = np.arange(1, n + 1)
    dy = level + start * np.exp(-t / 3.0) + rng.normal(0, noise, n)
    f = 0.5 + 0.1 * start * np.exp(-t / 3.0)[:, None] + rng.normal(0, noise, (n, 6))
    return dy, f


def test_decide_certifies_only_a_met_bracket_and_reports_one_sided_at_the_end():
    rng = np.random.default_rng(1)
    below, above = histories(30, +1.0, rng), histories(30, -1.0, rng)
    status, details = decide([report(*below), report(*above)], PROTOCOL, BRACKET)
    assert status == ss.STEADY and details["bracket_bracketed"] and details["bracket_agree"]
    # two different end states: never steady; at the end, one-sided if a start passed alone
    other = histories(30, -1.0, rng, level=2.5)
    status, _ = decide([report(*below), report(*other)], PROTOCOL, BRACKET)
    assert status == ss.EVOLVING
    status, details = decide([report(*below, own=ss.STEADY, final=True),
                              report(*other, final=True)], PROTOCOL, BRACKET)
    assert status == ss.ONE_SIDED and not details["bracket_agree"]
    status, _ = decide([report(*below, own=ss.NOT_CONVERGED, final=True),
                        report(*other, own=ss.NOT_CONVERGED, final=True)], PROTOCOL, BRACKET)
    assert status == ss.NOT_CONVERGED
    status, _ = decide([report(*below), report(*above, own=ss.JAMMED)], PROTOCOL, BRACKET)
    assert status == ss.JAMMED


def test_decide_waits_for_the_first_test():
    rng = np.random.default_rng(2)
    below, above = histories(3, +1.0, rng), histories(3, -1.0, rng)
    assert decide([report(*below), report(*above)], PROTOCOL, BRACKET)[0] == ss.EVOLVING


def test_the_test_window_grows_with_the_noise():
    rng = np.random.default_rng(3)
    quiet = rng.normal(0.5, 0.01, (12, 6))
    noisy = rng.normal(0.5, 0.08, (12, 6))
    assert noise_window(quiet, 4, 0.02) == 4
    assert noise_window(noisy, 4, 0.02) >= 10  # (0.08 / 0.02)^2 = 16 segments, within noise


@pytest.fixture(scope="module")
def bracketed(test_scene_workdir):
    path = test_scene_workdir / "results/test/mixture/theta25_mH3_fT0.5/fields.nc"
    with xr.open_dataset(path) as ds:
        return ds.load()


@pytest.mark.slow
def test_the_test_scene_mixture_keeps_both_starts(bracketed, test_scene_workdir):
    ds = bracketed
    assert ds.attrs["certification"] == "bracket"
    assert list(ds["start"].values) == ["predicted_below", "predicted_above"]
    assert ds.attrs["production_start"] == "predicted_below"
    separation = ds["bracket_separation"].values
    # the start drawn from the prediction shifted down is the more segregated one
    assert separation[0, 0] > separation[1, 0] > 0
    # a verdict of steady needs the whole bracket; anything else is never called steady
    met = all(ds.attrs[k] == 1 for k in ("bracket_bracketed", "bracket_precise", "bracket_agree"))
    assert (ds.attrs["steady_state_status"] == ss.STEADY) == met
    assert ds.attrs["steady_state_status"] in (ss.STEADY, ss.ONE_SIDED, ss.NOT_CONVERGED)
    assert_checkpoints_after_the_end(
        test_scene_workdir / "results/test/checkpoints/mixture/theta25_mH3_fT0.5", ds)


# ----------------------------------------------------------------------------- stopped and resumed
def two_segments_staged(checkpoints, versions: dict) -> bool:
    """Whether both starts of a bracket (``checkpoints``/<start>/) have finished two
    equilibration segments: their checkpoint files are staged anew at the start of every
    segment, so the spin-up's and three staged versions (``versions`` collects them between
    calls) mean two segments done.  A condition, not a delay: a loaded machine runs slower."""
    for start, seen in versions.items():
        for path in (checkpoints / start).glob("state-*.npz"):
            try:
                info = path.stat()
            except OSError:
                continue
            seen.add((path.name, info.st_ino, info.st_mtime_ns))
    return all(len(seen) >= 4 for seen in versions.values())


def starts_alive(workdir) -> list[int]:
    """PIDs of the bracket's start processes (spawned by multiprocessing) in ``workdir``."""
    from test_resume import job_processes

    return job_processes(workdir, marker="multiprocessing")


@pytest.mark.slow
def test_a_signalled_bracket_checkpoints_both_starts_and_resumes(tmp_path, test_scene_workdir):
    """SIGTERM to the DEM job of a bracketed mixture (the coordinator only: it forwards the
    signal to its two starts) stops both with a checkpoint within a minute; the same command
    then completes the case with every segment of both starts counted once and the step
    count of an uninterrupted run (equilibration to its fixed maximum)."""
    import json
    import shutil
    import signal
    import subprocess
    import time

    import yaml
    from conftest import PROJECT, SNAKEMAKE, signal_when
    from test_resume import job_processes

    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    scene = config["scenes"]["test"]
    scene["checkpoint_seconds"] = 1.0e9  # no periodic checkpoints: only the signal's
    scene["protocol"].update(min_equilibration_time=16.0, max_equilibration_time=16.0)
    scene["studies"] = {"mixture": scene["studies"]["mixture"]}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    shutil.copytree(test_scene_workdir / "resources", tmp_path / "resources")
    case = "theta25_mH3_fT0.5"
    target = f"results/test/mixture/{case}/fields.nc"
    command = SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(tmp_path),
                           "--cores", "2", target, "--config", "scene=test"]
    checkpoints = tmp_path / "results/test/checkpoints/mixture" / case
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)

    def segments(start):
        try:
            saved = json.loads((checkpoints / start / "state.json").read_text())["state"]
            return len((saved.get("equilibration") or {}).get("energies", []))
        except (OSError, ValueError, KeyError):
            return None

    starts = ("predicted_below", "predicted_above")
    versions = {start: set() for start in starts}
    sent, _ = signal_when(
        process, lambda: two_segments_staged(checkpoints, versions),
        lambda: job_processes(tmp_path), signal.SIGTERM, timeout=600.0)
    if sent is None:  # say why: the job's log and what the poll saw
        log = tmp_path / f"results/test/logs/mixture/{case}.log"
        pytest.fail(f"the case finished before it could be signalled (exit {process.wait()}); "
                    f"checkpoint versions seen {versions}; log: "
                    f"{log.read_text()[-2000:] if log.exists() else 'none'}")
    status = process.wait(timeout=120)
    while starts_alive(tmp_path) and time.perf_counter() - sent < 120:
        time.sleep(0.05)  # the starts commit their checkpoints as they exit
    stopped_after = time.perf_counter() - sent
    assert status != 0 and stopped_after < 60
    assert not (tmp_path / target).exists()
    assert all(segments(s) >= 2 for s in starts)  # both saved, after their second segment
    log = (tmp_path / f"results/test/logs/mixture/{case}.log").read_text()
    assert "stopped by SIGTERM" in log and "run the same command again" in log
    resumed = subprocess.run(command, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    ds = xr.load_dataset(tmp_path / target)
    assert ds.attrs["resumed_from_checkpoint"] == 1
    n_segments = 16  # max_equilibration_time / segment_time
    assert ds.sizes["bracket_segment"] == n_segments
    assert np.isfinite(ds["bracket_separation"].values).all()
    # the steps of an uninterrupted run with the same equilibration (every phase counted once)
    import analysis.campaign.config as campaign
    from analysis.campaign.config import case_configs, checked_config
    from analysis.campaign.cost_estimate import job_budget
    with open(campaign.SCHEMA) as handle:
        checked = checked_config(config, yaml.safe_load(handle), campaign.SCHEMA)
    case_config = case_configs(checked["scenes"]["test"])["mixture"][case]
    budget = job_budget(case_config, int(ds.attrs["n_base_particles"]),
                        {"equilibration_time": [ds.attrs["equilibration_time"]]})
    assert ds.attrs["steps"] == budget.steps_expected
    assert_checkpoints_after_the_end(checkpoints, ds)
