"""A half-run campaign continues in another checkout (issue 20, point 3): the test scene's
bracketed mixture is stopped by SIGTERM, packed with ``python -m analysis.campaign pack``,
unpacked into a fresh folder, where ``snakemake -n`` schedules only the stopped case and
the rules below it; the resumed case ends with the steps of an uninterrupted run and fields
that agree with it statistically (a resume is not bitwise: docs/known_discrepancies.md)."""

import json
import shutil
import signal
import subprocess
import sys
import time

import pytest
import xarray as xr
from conftest import PROJECT, SNAKEMAKE, assert_checkpoints_after_the_end, signal_when
from test_bracket import starts_alive, two_segments_staged
from test_resume import job_processes

from analysis.campaign.pack import PackError, metadata_name, pack, unpack

pytestmark = pytest.mark.slow
CASE = "theta25_mH3_fT0.5"
FIELDS = f"results/test/mixture/{CASE}/fields.nc"
#: the rules of the test scene that run DEM: none of them may rerun after the unpack but
#: the stopped mixture
DEM_RULES = {"base_packing", "simulate_base", "simulate_tracer", "stability_study"}


def assert_continues(resumed, straight):
    """The resumed mixture is the same flow as the uninterrupted one, within what two
    trajectories of this 8 d layer differ by over 4 (d/g)^½ of production in 2 blocks (too
    few for per-bin errors): the bulk φ within 2 %, the bulk velocity within 30 %, the last
    segment's Δy within 10 %, and the heavy particles' share of the layer exactly f_T."""
    bulk = slice(1.0, 6.0)
    for name, rel in (("packing_fraction", 0.02), ("velocity_x", 0.3)):
        a, b = (float(ds[name].sel(y=bulk).mean()) for ds in (resumed, straight))
        assert a == pytest.approx(b, rel=rel), name
    dy = [float(ds["equilibration_separation"].values[-1]) for ds in (resumed, straight)]
    assert dy[0] == pytest.approx(dy[1], rel=0.1)
    for ds in (resumed, straight):
        heavy = float(ds["block_number_density_heavy"].sum() / ds["block_number_density"].sum())
        assert heavy == pytest.approx(ds.attrs["heavy_fraction_total"], abs=0.01)


def dry_run(workdir) -> dict[str, int]:
    result = subprocess.run(SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory",
                                         str(workdir), "--cores", "2", "-n", "--config",
                                         "scene=test"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    jobs = {}
    for line in (result.stdout + result.stderr).splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit() and parts[0] not in ("total", "job"):
            jobs[parts[0]] = int(parts[1])
    return jobs


@pytest.fixture(scope="module")
def stopped(test_scene_workdir, tmp_path_factory):
    """A copy of the finished test scene whose mixture was rerun and stopped by SIGTERM
    after two equilibration segments of both its starts."""
    workdir = tmp_path_factory.mktemp("first") / "campaign"
    shutil.copytree(test_scene_workdir, workdir, symlinks=True)
    (workdir / FIELDS).unlink()
    checkpoints = workdir / "results/test/checkpoints/mixture" / CASE
    shutil.rmtree(checkpoints, ignore_errors=True)  # an uncertified one kept its cap's: start over
    process = subprocess.Popen(SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory",
                                            str(workdir), "--cores", "2", FIELDS, "--config",
                                            "scene=test"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)

    versions = {start: set() for start in ("predicted_below", "predicted_above")}
    sent, _ = signal_when(process, lambda: two_segments_staged(checkpoints, versions),
                          lambda: job_processes(workdir), signal.SIGTERM, timeout=600.0)
    assert sent is not None, "the mixture finished before it could be stopped"
    process.wait(timeout=120)
    while starts_alive(workdir) and time.perf_counter() - sent < 120:
        time.sleep(0.05)
    assert not (workdir / FIELDS).exists() and checkpoints.is_dir()
    return workdir


def test_a_stopped_case_continues_in_a_fresh_checkout(stopped, test_scene_workdir, tmp_path):
    archive = tmp_path / "campaign.tar.gz"
    result = subprocess.run([sys.executable, "-m", "analysis.campaign", "--config",
                             str(stopped / "config.yaml"), "pack", "--scene", "test", "--to",
                             str(archive), "--workdir", str(stopped)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["checkpointed_cases"] == [f"mixture/{CASE}"]
    assert summary["bytes"] < 20e6
    fresh = tmp_path / "second"
    fresh.mkdir()
    shutil.copy(PROJECT / "config.yaml", fresh / "config.yaml")
    result = subprocess.run([sys.executable, "-m", "analysis.campaign", "unpack", str(archive),
                             "--workdir", str(fresh)], capture_output=True, text=True, cwd=fresh)
    assert result.returncode == 0, result.stderr
    jobs = dry_run(fresh)
    assert jobs.get("simulate_mixture") == 1
    assert not DEM_RULES & set(jobs), jobs  # finished DEM jobs stay finished
    run = subprocess.run(SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(fresh),
                                      "--cores", "2", "--config", "scene=test"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    resumed, straight = xr.load_dataset(fresh / FIELDS), xr.load_dataset(test_scene_workdir / FIELDS)
    assert resumed.attrs["steps"] == straight.attrs["steps"]
    assert resumed.sizes["segment"] == straight.sizes["segment"]
    assert_continues(resumed, straight)
    log = (fresh / f"results/test/logs/mixture/{CASE}.log").read_text()
    assert "resuming from checkpoint" in log
    assert_checkpoints_after_the_end(fresh / "results/test/checkpoints/mixture" / CASE, resumed)


def test_unpack_never_overwrites_a_campaign(stopped, tmp_path):
    archive = tmp_path / "campaign.tar.gz"
    pack(stopped, "test", archive)
    with pytest.raises(PackError, match="exists"):
        unpack(archive, stopped)
    assert metadata_name("results/test/base/theta25_mu0.5/fields.nc").startswith("cmVzdWx0cy")
