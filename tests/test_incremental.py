"""Sweeps that keep finished work: after a completed run of the `test` scene, an edit of
config.yaml reruns exactly the DEM cases whose own configuration changed (dry runs).

The test scene's mixture is a bracket of two warm starts drawn from the continuum prediction
(``predicted_below``, ``predicted_above``), so its configuration carries the continuum b and
c; the base and tracer cases do not.
"""

import copy
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import PROJECT

from analysis.campaign.config import (
    RUN_ONLY_KEYS,
    CaseSpec,
    case_config,
    case_configs,
    get_scene,
    load_config,
    scene_cases,
)

DEM_RULES = ("simulate_base", "simulate_mixture", "simulate_tracer")
SCENE = load_config(PROJECT / "config.yaml")["scenes"]["test"]


@pytest.fixture(scope="module")
def finished(test_scene_workdir, tmp_path_factory) -> Path:
    """A copy (modification times kept) of the working directory of a completed test run."""
    copy_dir = tmp_path_factory.mktemp("incremental") / "campaign"
    shutil.copytree(test_scene_workdir, copy_dir, symlinks=True)
    return copy_dir


def scheduled(workdir: Path, edit=None, python=sys.executable, extra=()) -> dict[str, int]:
    """Jobs per rule of a dry run after applying ``edit`` to the test scene of config.yaml."""
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    if edit is not None:
        edit(config["scenes"]["test"])
    (workdir / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    result = subprocess.run([python, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"),
                             "--directory", str(workdir), "--cores", "2", "-n",
                             "--config", "scene=test", *extra],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    output = result.stdout + result.stderr
    if "Nothing to be done" in output:
        return {}
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", output, flags=re.MULTILINE)
            if m.group(1) != "total"}


def dem_jobs(jobs: dict[str, int]) -> dict[str, int]:
    return {rule: jobs.get(rule, 0) for rule in DEM_RULES}


NO_DEM = {rule: 0 for rule in DEM_RULES}


@pytest.mark.slow
def test_unchanged_config_runs_nothing(finished):
    assert scheduled(finished) == {}


@pytest.mark.slow
def test_analysis_only_edit_reruns_no_case(finished):
    jobs = scheduled(finished, lambda s: s["analysis"].update(bulk_exclusion=1.5))
    assert dem_jobs(jobs) == NO_DEM
    assert jobs.get("fit_diffusivity") == 1  # the rules that read it do rerun


#: every analysis rule that takes analysis settings, with one output of its job
ANALYSIS_RULE_OUTPUTS = {
    "fit_drag": "fits/drag.nc", "fit_diffusivity": "fits/diffusivity.nc",
    "coefficients": "fits/coefficients.json", "buoyancy": "fits/buoyancy.nc",
    "effective_temperature": "fits/effective_temperature.nc",
    "segregation_check": "fits/segregation_check.nc",
    "error_against_run_time": "fits/error_against_run_time.nc",
    "predict_continuum": "continuum/theta25_mH3_fT0.5/prediction.nc",
    "headline_table": "fits/headline.json",
}


def rules_with_changed_params(workdir: Path, edit) -> set[str]:
    """The analysis rules whose own params change with ``edit``: each rule's output is asked
    for with only that rule allowed to run and only params as a rerun trigger, so that a job
    already due because an input of it will be rewritten cannot hide its params (a dry run
    reports one reason per job)."""
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    edit(config["scenes"]["test"])
    (workdir / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    changed = set()
    for rule, output in ANALYSIS_RULE_OUTPUTS.items():
        result = subprocess.run(
            [sys.executable, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"), "--directory",
             str(workdir), "--cores", "2", "-n", f"results/test/{output}", "--allowed-rules",
             rule, "--rerun-triggers", "params", "--config", "scene=test"],
            capture_output=True, text=True)
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        if re.search(rf"^(?:local)?rule {rule}:", result.stdout + result.stderr, flags=re.MULTILINE):
            changed.add(rule)
    return changed


@pytest.mark.slow
@pytest.mark.parametrize("key, value, readers", [
    # each analysis rule's params are the settings it reads: an edit reruns only those
    ("target_relative_error", 0.05, {"error_against_run_time"}),
    ("heavy_fraction_limit", 0.1, {"fit_diffusivity", "segregation_check",
                                   "error_against_run_time"}),
    ("error_floor", 0.3, {"fit_drag", "fit_diffusivity", "segregation_check",
                          "error_against_run_time"}),
])
def test_an_analysis_key_reruns_only_the_rules_that_read_it(finished, key, value, readers):
    assert rules_with_changed_params(finished, lambda s: s["analysis"].update({key: value})) \
        == readers


@pytest.mark.slow
def test_description_edit_reruns_no_case(finished):
    jobs = scheduled(finished, lambda s: s.update(description="another description"))
    assert dem_jobs(jobs) == NO_DEM


@pytest.mark.slow
def test_stability_edit_reruns_only_the_stability_study(finished):
    jobs = scheduled(finished, lambda s: s["stability"].update(mass_ratios=[3.0, 20.0]))
    assert dem_jobs(jobs) == NO_DEM
    assert jobs.get("stability_study") == 1


@pytest.mark.slow
def test_added_inclination_runs_exactly_one_case(finished):
    jobs = scheduled(finished, lambda s: s["studies"]["base"]["sweeps"][0]["theta_deg"].append(26.0))
    assert dem_jobs(jobs) == {"simulate_base": 1, "simulate_mixture": 0, "simulate_tracer": 0}
    assert jobs.get("fit_diffusivity") == 1


@pytest.mark.slow
def test_removed_sweep_runs_no_case(finished):
    jobs = scheduled(finished, lambda s: s["studies"].pop("tracer"))
    assert dem_jobs(jobs) == NO_DEM


@pytest.mark.slow
def test_changed_friction_reruns_every_case(finished):
    # the test scene's own contact (config.yaml shares one mapping between scenes by an anchor)
    jobs = scheduled(finished, lambda s: s.update(contact={**s["contact"], "friction": 0.6}))
    assert dem_jobs(jobs) == {rule: 1 for rule in DEM_RULES}


@pytest.mark.slow
def test_changed_continuum_b_reruns_exactly_the_warm_started_mixtures(finished):
    mixture = SCENE["studies"]["mixture"]
    assert mixture["certification"] == "bracket"
    assert all(start.startswith("predicted") for start in mixture["bracket"]["starts"])
    jobs = scheduled(finished, lambda s: s["continuum"].update(b=0.05))
    assert dem_jobs(jobs) == {"simulate_base": 0, "simulate_mixture": 1, "simulate_tracer": 0}


@pytest.mark.parametrize("key, value", [("checkpoint_seconds", 17.0), ("progress_seconds", 5.0),
                                        ("mpi_ranks", 2)])
@pytest.mark.slow
def test_how_a_case_runs_reruns_nothing(finished, key, value):
    assert key in RUN_ONLY_KEYS
    assert dem_jobs(scheduled(finished, lambda s: s.update({key: value}))) == NO_DEM


@pytest.mark.slow
def test_interpreter_path_reruns_nothing(finished):
    """The same environment's Python under another name is another interpreter path in the
    command line; the finished cases stay finished."""
    here = Path(sys.executable)
    others = [here.with_name(n) for n in ("python", "python3", f"python3.{sys.version_info[1]}")]
    other = next((p for p in others if p.exists() and p.name != here.name), None)
    if other is None:
        pytest.skip(f"no second name for {here} in its bin/")
    assert scheduled(finished, python=str(other)) == {}


@pytest.mark.slow
def test_recorded_parameters_are_the_case_configuration(finished):
    """Snakemake's record of a finished DEM job holds its case configuration and neither the
    interpreter nor the launcher nor the checkpoint interval."""
    records = []
    for path in (finished / ".snakemake" / "metadata").iterdir():
        record = json.loads(path.read_text())
        if record.get("rule") in DEM_RULES:
            records.append(record)
    assert len(records) >= 3
    for record in records:
        params = " ".join(record["params"])
        assert sys.executable not in params and "mpiexec" not in params
        assert "checkpoint_seconds" not in params
        assert '"protocol"' in params and '"contact"' in params


# --------------------------------------------------------------------- the case configuration
def test_case_configuration_holds_only_what_the_trajectory_depends_on():
    base = case_config(SCENE, CaseSpec("base", 25.0, 0.5))
    mixture = case_config(SCENE, CaseSpec("mixture", 25.0, 0.5, 3.0, 0.5))
    tracer = case_config(SCENE, CaseSpec("tracer", 25.0, 0.5, 5.0, tracer_height=3.0))
    for config in (base, mixture, tracer):
        text = json.dumps(config)
        for key in ("analysis", "description", "stability", "sweeps", *RUN_ONLY_KEYS):
            assert f'"{key}"' not in text, key
        assert config["contact"]["friction"] == 0.5
    assert mixture["continuum"] == {"b": SCENE["continuum"]["b"], "c": SCENE["continuum"]["c"]}
    assert "continuum" not in base and "continuum" not in tracer
    assert tracer["height"] == SCENE["studies"]["base"]["height"]
    assert tracer["tracer"]["per_run"] == 1 and "sweeps" not in tracer["tracer"]


def test_a_case_configuration_does_not_see_other_cases():
    grown = copy.deepcopy(SCENE)
    grown["studies"]["base"]["sweeps"][0]["theta_deg"] = [24.0, 25.0]
    grown["studies"]["mixture"]["sweeps"].append(
        {"theta_deg": [25.0], "mass_ratio": [2.0], "heavy_fraction": [0.5]})
    before, after = case_configs(SCENE), case_configs(grown)
    for study, cases in before.items():
        for name, config in cases.items():
            assert after[study][name] == config
    assert set(after["base"]) - set(before["base"]) == {"theta24_mu0.5"}


def test_the_warm_start_uses_the_configured_coefficients():
    """A predicted start draws its heavy sites from the prediction with the scene's b and c:
    a much smaller b (weaker diffusion against the same segregation flux) puts the heavy
    particles lower.  Runs the driver's own site drawing (no LAMMPS needed)."""
    from analysis.dem.case import chute_case
    from analysis.dem.layer import lattice_sites, predicted_order

    def heavy_height(b):
        scene = copy.deepcopy(SCENE)
        scene["continuum"]["b"] = b
        case = chute_case(case_config(scene, CaseSpec("mixture", 25.0, 0.5, 3.0, 0.5)))
        assert case.warm_start_b == b and case.warm_start_c == SCENE["continuum"]["c"]
        rng = np.random.default_rng(3)
        sites = lattice_sites(20.0, 20.0, 4000, 1.1, rng)
        order = predicted_order(case, sites[:, 1], 2000, rng)
        return float(sites[order[2000:], 1].mean() - sites[:, 1].mean())

    assert heavy_height(0.01) < heavy_height(0.041) - 0.3 < -0.3


# --------------------------------------------------------------------- figures and estimate
def _mixture(theta, m, f):
    import xarray as xr

    return xr.Dataset(attrs={"theta_deg": theta, "mass_ratio": m, "heavy_fraction_total": f,
                             "case": f"theta{theta:g}_mH{m:g}_fT{f:g}"})


def test_figures_group_the_configured_sweeps():
    """Three one-parameter sweeps, around a reference point other than
    the paper's (θ = 27°, m_H = 2), with an unrelated two-parameter block."""
    from analysis.report.sweeps import reference_case, sweep_groups

    sweeps = [{"theta_deg": [23.0, 25.0, 27.0], "mass_ratio": [2.0], "heavy_fraction": [0.5]},
              {"theta_deg": [27.0], "mass_ratio": [1.5, 2.0, 3.0], "heavy_fraction": [0.5]},
              {"theta_deg": [27.0], "mass_ratio": [2.0], "heavy_fraction": [0.25, 0.5]},
              {"theta_deg": [22.0, 24.0], "mass_ratio": [5.0, 6.0], "heavy_fraction": [0.5]}]
    points = {(23, 2, .5), (25, 2, .5), (27, 2, .5), (27, 1.5, .5), (27, 3, .5), (27, 2, .25),
              (22, 5, .5), (22, 6, .5), (24, 5, .5), (24, 6, .5)}
    cases = [_mixture(*p) for p in sorted(points)]
    groups = sweep_groups(cases, sweeps)
    assert [ds.attrs["theta_deg"] for ds in groups["theta_deg"]] == [23, 25, 27]
    assert [ds.attrs["mass_ratio"] for ds in groups["mass_ratio"]] == [1.5, 2, 3]
    assert {ds.attrs["theta_deg"] for ds in groups["mass_ratio"]} == {27}
    assert [ds.attrs["heavy_fraction_total"] for ds in groups["heavy_fraction_total"]] == [.25, .5]
    reference = reference_case(cases, sweeps)
    assert (reference.attrs["theta_deg"], reference.attrs["mass_ratio"]) == (27, 2)


def test_figures_group_sweeps_added_one_point_at_a_time():
    """The reference_mixtures scene lists each mixture as its own block (they are added one at
    a time): each figure shows the line through the paper's centre θ = 25°, m_H = 3,
    f_T = 0.5, not every case (fig 16 without the 28° case, fig 15 without m_H 2)."""
    from analysis.report.sweeps import reference_case, sweep_centre, sweep_groups

    points = [(25.0, 3.0, 0.5), (28.0, 3.0, 0.5), (25.0, 2.0, 0.5), (25.0, 3.0, 0.25)]
    sweeps = [{"theta_deg": [t], "mass_ratio": [m], "heavy_fraction": [f]} for t, m, f in points]
    assert sweep_centre(sweeps) == (25.0, 3.0, 0.5)
    cases = [_mixture(*p) for p in points]
    groups = sweep_groups(cases, sweeps)
    assert [ds.attrs["theta_deg"] for ds in groups["theta_deg"]] == [25, 28]
    assert [ds.attrs["mass_ratio"] for ds in groups["mass_ratio"]] == [2, 3]
    assert {ds.attrs["theta_deg"] for ds in groups["mass_ratio"]} == {25}
    assert [ds.attrs["heavy_fraction_total"] for ds in groups["heavy_fraction_total"]] == [.25, .5]
    assert {ds.attrs["mass_ratio"] for ds in groups["heavy_fraction_total"]} == {3}
    reference = reference_case(cases, sweeps)
    assert reference.attrs["case"] == "theta25_mH3_fT0.5"
    # one point: every figure shows it
    one = sweep_groups(cases[:1], sweeps[:1])
    assert all(len(group) == 1 for group in one.values())


CALIBRATION = {"host": "test", "measured": "now", "seconds_per_step": 1e-5,
               "seconds_per_atom_step": 1e-7, "job_startup_seconds": 1.0,
               "analysis_job_seconds": 1.0, "pile_seconds_per_atom_step": 1e-7,
               "runs": [{"atoms": 100, "steps": 1000, "seconds": 0.02},
                        {"atoms": 1000, "steps": 1000, "seconds": 0.11}]}


@pytest.mark.slow
def test_estimate_counts_the_steps_the_driver_ran(test_scene_workdir, monkeypatch):
    """With the finished test run as 'earlier runs', the expected step budget of every case
    is exactly the number of steps its run took (spin-up + equilibration + production + MSD
    tail), and the upper bound is not below it."""
    import xarray as xr

    from analysis.campaign.cost_estimate import estimate

    monkeypatch.chdir(test_scene_workdir)
    config = load_config(test_scene_workdir / "config.yaml")
    result = estimate(config, "test", 2, calib=CALIBRATION, everything=True)
    _, scene = get_scene(config, "test")
    assert len(result["jobs"]) == sum(len(cases) for cases in scene_cases(scene).values())
    for job in result["jobs"]:
        with xr.open_dataset(Path("results/test") / job.study / job.case / "fields.nc") as ds:
            assert job.steps_expected == int(ds.attrs["steps"]), job
            assert job.steps_max >= job.steps_expected
            assert job.atoms == int(ds.attrs["atoms"])
    pending = estimate(config, "test", 2, calib=CALIBRATION)
    assert pending["jobs"] == [] and pending["total_seconds_max"] == 0.0


def test_campaign_schedule_respects_prerequisites():
    from analysis.campaign.cost_estimate import schedule

    durations = {"base/a": 10.0, "mixture/b": 6.0, "tracer/c": 4.0}
    after = {"tracer/c": "base/a"}
    assert schedule(durations, after, cores=2) == 14.0  # c waits for a although a core is free
    assert schedule(durations, after, cores=1) == 20.0
    assert schedule({"tracer/c": 4.0}, after, cores=2, start=3.0) == 7.0  # base already done


@pytest.mark.slow
def test_a_real_run_logs_the_estimate_and_a_dry_run_does_not(test_scene_workdir, finished):
    logs = "".join(p.read_text() for p in (test_scene_workdir / ".snakemake" / "log").glob("*.log"))
    assert "Cost estimate of scene 'test'" in logs
    assert "campaign wall time on 2 core(s)" in logs
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scenes"]["test"]["studies"]["base"]["sweeps"][0]["theta_deg"].append(26.0)
    (finished / "config.yaml").write_text(yaml.safe_dump(config))
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"),
                             "--directory", str(finished), "-n", "--config", "scene=test"],
                            capture_output=True, text=True)
    assert "simulate_base" in result.stdout and "Cost estimate" not in result.stdout + result.stderr


def test_case_command_prints_what_the_job_receives(tmp_path):
    command = [sys.executable, "-m", "analysis.campaign", "--config", str(PROJECT / "config.yaml"),
               "case", "--scene", "test", "--study", "mixture", "--case", "theta25_mH3_fT0.5"]
    printed = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
    assert printed == case_configs(SCENE)["mixture"]["theta25_mH3_fT0.5"]
    command[-1] = "theta99_mH3_fT0.5"
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 2 and "has no mixture case 'theta99_mH3_fT0.5'" in result.stderr
    bad = subprocess.run([sys.executable, "-m", "analysis.campaign", "--config",
                          str(PROJECT / "config.yaml"), "estimate", "--scene", "nope"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "unknown scene 'nope'" in bad.stderr
    assert not (tmp_path / "results").exists()


def test_a_bracket_takes_two_cores_in_the_schedule():
    from analysis.campaign.cost_estimate import schedule

    durations = {"mixture/m": 10.0, "base/a": 4.0, "base/b": 4.0}
    # the bracket holds both cores; the base flows run after it, side by side
    assert schedule(durations, {}, cores=2, processes={"mixture/m": 2}) == 14.0
    assert schedule(durations, {}, cores=2) == 10.0
