"""Cases stopped at chosen steps in every phase resume to the uninterrupted run (issue 32).

The stops are planned by step (``ANALYSIS_DEM_FAULTS``, :mod:`analysis.dem.faults`), so
every run stops at the same place on every machine:

* a bracket whose starts are stopped out of phase, the issue's reproduction: one in its
  light-only spin-up, the other in its first equilibration segment; packed, unpacked into a
  fresh folder, resumed there, one start killed with SIGKILL part-way through a later
  segment (the case ends with an error naming it within seconds, the other start stops
  with its checkpoint), resumed again to the end;
* a single flowing warm start stopped in its spin-up, exactly at the end of the spin-up
  (between phases, before its heavy assignment), in an equilibration segment, and killed
  with SIGKILL in a production block, resumed after each.

Each resumed case must end with the uninterrupted case's inventory (round(f_T N) heavy
particles of mass m_H in every start), phase clock (steps, equilibration time and segments,
production blocks) and verdict, and bulk fields within their block errors.  The
protocol here runs exactly six segments (``min_equilibration_time`` = the maximum) with
drift tolerances (0.5) far from the measured drifts, so that each start's own verdict is
``steady`` with a wide margin: the test is about the resume, and a verdict that noise
could flip would make it compare noise (a resume changes the round-off, so the trajectory
parts from the uninterrupted one: docs/known_discrepancies.md).
"""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE, assert_checkpoints_after_the_end
from test_pack import dry_run

from analysis.campaign.config import case_configs, checked_config
from analysis.dem.case import chute_case, production_plan, segment_steps
from analysis.fields import steady_state as ss

pytestmark = pytest.mark.slow
CASE = "theta25_mH3_fT0.5"
FIELDS = f"results/test/mixture/{CASE}/fields.nc"
CHECKPOINTS = f"results/test/checkpoints/mixture/{CASE}"
LOG = f"results/test/logs/mixture/{CASE}.log"
SEGMENTS = 6
#: production blocks of 2 (d/g)^½: enough for a block error of the bulk means
BLOCKS = 4
#: the largest |difference| / combined block error of a bulk mean between the resumed and
#: the uninterrupted run (block errors of 4 blocks have 3 degrees of freedom: a pair of
#: runs exceeds 4 by chance in about 1 % of fields)
FIELD_Z_MAX = 4.0
#: bulk bins (y, d) of the 8 d layer: 1 d of exclusion at the base, the surface near 7 d
BULK = slice(1.0, 6.0)


def scene_config(single: bool) -> dict:
    """The test scene with its mixture study only, six segments exactly, checkpoints at
    every segment and block; ``single``: one flowing warm start instead of the bracket."""
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scene"] = "test"
    scene = config["scenes"]["test"]
    scene["checkpoint_seconds"] = 0.0
    scene["protocol"].update(production_time=float(2 * BLOCKS), n_blocks=BLOCKS,
                             min_equilibration_time=float(SEGMENTS),
                             max_equilibration_time=float(SEGMENTS), energy_tolerance=0.5,
                             profile_tolerance=0.5, separation_tolerance=0.5)
    mixture = scene["studies"]["mixture"]
    if single:
        mixture.update(certification="one_sided", initial_arrangement="predicted_flowing")
    scene["studies"] = {"mixture": mixture}
    return config


def steps_of(config: dict) -> dict:
    """Step counts of the mixture: spin-up, one segment, one production block."""
    import analysis.campaign.config as campaign

    with open(campaign.SCHEMA) as handle:
        checked = checked_config(config, yaml.safe_load(handle), campaign.SCHEMA)
    case = chute_case(case_configs(checked["scenes"]["test"])["mixture"][CASE])
    spinup = int(round(case.protocol.spinup_time / case.timestep))
    segment, _ = segment_steps(case.protocol, case.timestep)
    return {"spinup": spinup, "segment": segment,
            "block": production_plan(case, case.timestep)["block_steps"]}


def prepare(workdir, config, resources):
    workdir.mkdir(parents=True)
    (workdir / "config.yaml").write_text(yaml.safe_dump(config))
    shutil.copytree(resources, workdir / "resources")
    return workdir


def run(workdir, faults: str = "", check: bool = True):
    env = {**os.environ, "ANALYSIS_DEM_FAULTS": faults}
    result = subprocess.run(SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory",
                                         str(workdir), "--cores", "2", FIELDS, "--config",
                                         "scene=test"], capture_output=True, text=True, env=env)
    if check:
        assert result.returncode == 0, result.stderr[-3000:]
    return result


def saved(workdir, start: str = "") -> dict:
    path = workdir / CHECKPOINTS / start / "state.json"
    return json.loads(path.read_text())["state"]


def segments(state: dict) -> int:
    """Equilibration segments recorded in a checkpoint (the history while it runs, the
    result once it has ended)."""
    eq = state.get("equilibration") or {}
    if "equilibration_time" in eq:  # its arrays are in the npz file
        return round(eq["equilibration_time"] / eq["equilibration_segment_time"])
    return len(eq.get("energies", []))


def assert_same_run(resumed, straight, starts):
    """Inventory, phase clock and verdict of the uninterrupted run; fields within errors."""
    for key in ("steps", "simulated_time", "equilibration_time", "production_time",
                "n_heavy_particles", "steady_state_status"):
        assert resumed.attrs[key] == straight.attrs[key], key
    assert resumed.sizes["block"] == straight.sizes["block"]
    assert resumed.attrs["steady_state_status"] in (ss.STEADY, ss.ONE_SIDED)
    for start in starts:
        suffix = f"_{start}" if start else ""
        for key in ("inventory_light_particles", "inventory_heavy_particles",
                    "inventory_heavy_mass", "inventory_base_particles"):
            assert resumed.attrs[key + suffix] == straight.attrs[key + suffix], key + suffix
        # every phase of every run checked its inventory; a resume adds checks
        assert resumed.attrs["inventory_checks" + suffix] > straight.attrs["inventory_checks" + suffix]
    n = resumed.attrs["n_flowing_particles"]
    assert resumed.attrs["inventory_heavy_particles" + (f"_{starts[0]}" if starts[0] else "")] \
        == round(resumed.attrs["heavy_fraction_total"] * n)
    assert resumed.attrs["resumed_from_checkpoint"] >= 1
    assert_fields_agree(resumed, straight)


def bulk_block_means(ds) -> dict:
    """Per production block: the bulk means of φ, v_x and f (from the block variables)."""
    bulk = ds.sel(y=BULK)
    density, heavy = bulk["block_number_density"], bulk["block_number_density_heavy"]
    return {"number_density": density.mean("y").values,
            "velocity_x": bulk["block_velocity_x"].mean("y").values,
            "heavy_fraction": (heavy / density).mean("y").values}


def assert_fields_agree(resumed, straight):
    """Bulk φ, v_x and f of the two runs within :data:`FIELD_Z_MAX` combined block errors;
    the heavy particles' share of the layer exactly f_T in both."""
    for name, (a, b) in {k: (v, bulk_block_means(straight)[k])
                         for k, v in bulk_block_means(resumed).items()}.items():
        error = np.hypot(a.std(ddof=1) / np.sqrt(a.size), b.std(ddof=1) / np.sqrt(b.size))
        z = abs(a.mean() - b.mean()) / error
        print(f"{name}: resumed {a.mean():.4f}, uninterrupted {b.mean():.4f}, z = {z:.2f}")
        assert z <= FIELD_Z_MAX, (name, a, b)
    for ds in (resumed, straight):
        heavy = float(ds["block_number_density_heavy"].sum() / ds["block_number_density"].sum())
        assert heavy == pytest.approx(ds.attrs["heavy_fraction_total"], abs=0.01)


@pytest.fixture(scope="module")
def resources(test_scene_workdir):
    return test_scene_workdir / "resources"


def test_a_bracket_stopped_out_of_phase_resumes_in_a_fresh_checkout(tmp_path, resources):
    config = scene_config(single=False)
    steps = steps_of(config)
    spinup, segment = steps["spinup"], steps["segment"]
    straight = prepare(tmp_path / "straight", config, resources)
    run(straight)
    reference = xr.load_dataset(straight / FIELDS)

    # 1. the stop: predicted_above in its spin-up, predicted_below in segment 1
    first = prepare(tmp_path / "first", config, resources)
    in_spinup, in_segment = spinup // 2 + 7, spinup + segment // 3
    stopped = run(first, f"{CASE}/predicted_above:stop@{in_spinup},"
                         f"{CASE}/predicted_below:stop@{in_segment}", check=False)
    assert stopped.returncode != 0 and not (first / FIELDS).exists()
    above, below = saved(first, "predicted_above"), saved(first, "predicted_below")
    assert (above["phase"], above["steps_done"]) == ("spinup", in_spinup)  # this very step
    assert "heavy_assigned" not in above
    # the start of the segment it was in, the end of its spin-up
    assert (below["phase"], below["steps_done"], segments(below)) == ("equilibration", spinup, 0)

    # 2. packed, unpacked into a fresh folder: only the stopped mixture is scheduled
    archive = tmp_path / "campaign.tar.gz"
    for command in (["pack", "--scene", "test", "--to", str(archive), "--workdir", str(first)],
                    ["unpack", str(archive), "--workdir", str(tmp_path / "second")]):
        (tmp_path / "second").mkdir(exist_ok=True)
        result = subprocess.run([sys.executable, "-m", "analysis.campaign", "--config",
                                 str(first / "config.yaml"), *command], capture_output=True,
                                text=True, cwd=tmp_path / "second")
        assert result.returncode == 0, result.stderr
    second = tmp_path / "second"
    shutil.copy(first / "config.yaml", second / "config.yaml")
    assert dry_run(second).get("simulate_mixture") == 1

    # 3. resumed; predicted_below killed with SIGKILL in its third segment: the case ends
    # with an error naming it, the other start stops with its checkpoint
    killed_at = spinup + 2 * segment + segment // 2
    result = run(second, f"{CASE}/predicted_below:kill@{killed_at}", check=False)
    assert result.returncode != 0 and not (second / FIELDS).exists()
    log = (second / LOG).read_text()
    assert "heavy masses assigned to 160 particles" in log
    assert "start 0 (predicted_below)" in log and "exit code -9" in log
    below = saved(second, "predicted_below")
    # its last complete checkpoint: the start of the segment it was killed in
    assert (below["steps_done"], segments(below)) == (spinup + 2 * segment, 2)
    assert saved(second, "predicted_above")["phase"] == "equilibration"

    # 4. resumed to the end: the uninterrupted run's inventory, clock, verdict and fields
    run(second)
    log = (second / LOG).read_text()
    assert (f"[predicted_below] {CASE}: resuming from checkpoint" in log
            and f"in phase 'equilibration' at step {spinup + 2 * segment}" in log)
    resumed = xr.load_dataset(second / FIELDS)
    assert reference.attrs["bracket_starts"] == resumed.attrs["bracket_starts"]
    assert resumed.sizes["bracket_segment"] == reference.sizes["bracket_segment"] == SEGMENTS
    assert_same_run(resumed, reference, ["predicted_below", "predicted_above"])
    assert_checkpoints_after_the_end(second / CHECKPOINTS, resumed)


def test_a_single_start_stopped_in_every_phase_resumes_to_the_uninterrupted_run(
        tmp_path, resources):
    config = scene_config(single=True)
    steps = steps_of(config)
    spinup, segment, block = steps["spinup"], steps["segment"], steps["block"]
    straight = prepare(tmp_path / "straight", config, resources)
    run(straight)
    reference = xr.load_dataset(straight / FIELDS)
    assert reference.attrs["initial_arrangement"] == "predicted_flowing"

    workdir = prepare(tmp_path / "stopped", config, resources)
    production_start = spinup + SEGMENTS * segment
    # (fault, the checkpoint it leaves: phase, steps, segments, heavy masses assigned)
    plan = [
        (f"stop@{spinup // 3}", ("spinup", spinup // 3, 0, False)),
        (f"stop@{spinup}", ("spinup", spinup, 0, False)),  # between phases, before assignment
        (f"stop@{spinup + 2 * segment + segment // 2}",
         ("equilibration", spinup + 2 * segment, 2, True)),
        (f"kill@{production_start + block + block // 2}",
         ("production", production_start + block, SEGMENTS, True)),
    ]
    logs = []  # each run writes its own log
    for fault, (phase, step, n_segments, assigned) in plan:
        result = run(workdir, f"{CASE}:{fault}", check=False)
        logs.append((workdir / LOG).read_text())
        assert result.returncode != 0 and not (workdir / FIELDS).exists(), fault
        state = saved(workdir)
        assert (state["phase"], state["steps_done"], segments(state)) == (
            phase, step, n_segments), fault
        assert state.get("heavy_assigned", False) == assigned, fault
        if phase == "production":
            assert state["production"]["block"] == 1
    run(workdir)
    logs.append((workdir / LOG).read_text())
    # the heavy masses were assigned once, in the run that resumed at the end of the spin-up
    assert [log.count("heavy masses assigned to 160 particles") for log in logs] == [0, 0, 1, 0, 0]
    assert "resuming from checkpoint" in logs[-1]
    assert f"in phase 'production' at step {production_start + block}" in logs[-1]
    resumed = xr.load_dataset(workdir / FIELDS)
    assert resumed.attrs["resumed_from_checkpoint"] == len(plan)
    assert_same_run(resumed, reference, [""])
