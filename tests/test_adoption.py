"""A published scene grows in a fresh clone (issue 34, point 5): the mixtures published in
the scene's ``adopt_from`` folder are finished outputs (analysis.campaign.adopt)."""

import copy
import json
import re
import subprocess
import sys

import pytest
import yaml
from conftest import PROJECT

from analysis.campaign.adopt import AdoptionError, adopted_cases, record_problems
from analysis.campaign.config import case_configs, load_config

SCENE = "reference_mixtures"


def _dry_run(tmp_path, edit=None, *extra) -> dict[str, int]:
    """Jobs per rule of a dry run of the scene in a fresh working directory (no results);
    the published folders are the repository's (scene paths are from its root)."""
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    if edit is not None:
        edit(config["scenes"][SCENE])
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"),
                             "--directory", str(tmp_path), "--cores", "2", "-n",
                             "--config", f"scene={SCENE}", *extra], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return {m.group(1): int(m.group(2)) for m in re.finditer(
        r"^(\w+)\s+(\d+)\s*$", result.stdout + result.stderr, flags=re.MULTILINE)
        if m.group(1) != "total"}


def published_mixtures() -> int:
    """The mixtures published in reference_mixtures/ (each with its record)."""
    import json

    record = json.loads((PROJECT / "reference_mixtures" / "cases.json").read_text())
    return len([c for c in record["mixture"]
                if (PROJECT / "reference_mixtures" / "mixture" / c / "fields.nc").exists()])


def _add_mixture(scene):
    scene["studies"]["mixture"]["sweeps"].append(
        {"theta_deg": [27.0], "mass_ratio": [3.0], "heavy_fraction": [0.5]})


@pytest.mark.slow
def test_adding_a_mixture_to_the_published_scene_runs_only_it(tmp_path):
    without = _dry_run(tmp_path / "without")
    jobs = _dry_run(tmp_path / "with", _add_mixture)
    # one more DEM job than the scene as committed (which may hold one unpublished mixture)
    assert jobs.get("simulate_mixture", 0) == without.get("simulate_mixture", 0) + 1
    assert jobs.get("adopt_mixture") == without.get("adopt_mixture") == published_mixtures()


@pytest.mark.slow
def test_a_changed_protocol_reruns_no_published_mixture(tmp_path):
    """The published cases keep the configuration they ran with."""
    def edit(scene):
        _add_mixture(scene)
        scene["protocol"]["max_equilibration_time"] = 2000.0
        scene["studies"]["mixture"]["bracket"]["rule"] = "power"
    without = _dry_run(tmp_path / "without")
    jobs = _dry_run(tmp_path / "with", edit)
    assert jobs.get("simulate_mixture", 0) == without.get("simulate_mixture", 0) + 1
    assert jobs.get("adopt_mixture") == published_mixtures()


def test_every_published_mixture_has_a_record_that_describes_it():
    scene = load_config(PROJECT / "config.yaml")["scenes"][SCENE]
    adopted = adopted_cases(scene, case_configs(scene))
    assert sorted(adopted["mixture"]) == sorted(
        p.parent.name for p in (PROJECT / SCENE / "mixture").glob("*/fields.nc"))


def test_a_record_that_does_not_describe_its_fields_file_is_refused(tmp_path):
    scene = load_config(PROJECT / "config.yaml")["scenes"][SCENE]
    record = json.loads((PROJECT / SCENE / "cases.json").read_text())
    case = "theta25_mH3_fT0.5"
    wrong = copy.deepcopy(record["mixture"][case])
    wrong["seed"] = 7
    import xarray as xr
    with xr.open_dataset(PROJECT / SCENE / "mixture" / case / "fields.nc") as ds:
        attrs = dict(ds.attrs)
    assert record_problems(record["mixture"][case], attrs) == []
    assert any(p.startswith("seed:") for p in record_problems(wrong, attrs))
    # a published case without a record
    (tmp_path / SCENE / "mixture" / case).mkdir(parents=True)
    (tmp_path / SCENE / "mixture" / case / "fields.nc").symlink_to(
        PROJECT / SCENE / "mixture" / case / "fields.nc")
    (tmp_path / SCENE / "cases.json").write_text("{}")
    with pytest.raises(AdoptionError, match="holds no configuration"):
        adopted_cases(scene, case_configs(scene), root=tmp_path)


@pytest.mark.slow
def test_finished_only_analyses_the_published_mixtures_and_runs_no_new_one(tmp_path):
    """`--config finished_only=true`: the scene's analysis over its finished cases (here the
    published ones, adopted), no chute case, whatever the sweeps list besides (a point
    added to the θ sweep: every configured point is published since 2026-12-25)."""
    def added_point(scene):
        scene["studies"]["mixture"]["sweeps"][0]["theta_deg"].append(27.0)

    configured = _dry_run(tmp_path / "all", added_point)
    jobs = _dry_run(tmp_path / "finished", added_point, "finished_only=true")
    assert configured.get("simulate_mixture", 0) > 0
    assert jobs.get("simulate_mixture", 0) == 0
    n = published_mixtures()
    assert jobs.get("adopt_mixture") == n and jobs.get("predict_continuum") == n
    assert jobs.get("headline_table") == 1 and jobs.get("draw_layers") == 1


@pytest.mark.slow
def test_rerun_published_runs_a_published_mixture_again(tmp_path):
    """A published mixture named in rerun_published is not adopted but simulated again."""
    without = _dry_run(tmp_path / "without")
    jobs = _dry_run(tmp_path / "with", lambda scene: scene.update(
        rerun_published=["theta25_mH2_fT0.5"]))
    assert jobs.get("adopt_mixture") == without.get("adopt_mixture") - 1 == published_mixtures() - 1
    assert jobs.get("simulate_mixture", 0) == without.get("simulate_mixture", 0) + 1


def test_rerun_published_names_cases_of_the_scene():
    from analysis.campaign.config import validate_scene

    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    scene = config["scenes"][SCENE]
    scene["rerun_published"] = ["theta25_mH2_fT0.5", "theta99_mH3_fT0.5"]
    problems = validate_scene(SCENE, scene)
    assert any("rerun_published: theta99_mH3_fT0.5 not among the scene's cases" in p
               for p in problems)
    scene["rerun_published"] = ["theta25_mH2_fT0.5"]
    assert not any("rerun_published" in p for p in validate_scene(SCENE, scene))


def test_a_rerun_replaces_its_record_and_the_others_keep_theirs(tmp_path):
    import json

    from analysis.campaign.adopt import CASES_FILE, write_record

    for case in ("a", "b"):
        (tmp_path / "mixture" / case).mkdir(parents=True)
        (tmp_path / "mixture" / case / "fields.nc").write_text("")
    write_record(tmp_path, {"mixture": {"a": {"v": 1}, "b": {"v": 1}}})
    write_record(tmp_path, {"mixture": {"a": {"v": 2}, "b": {"v": 2}}}, replace={"b"})
    record = json.loads((tmp_path / CASES_FILE).read_text())
    assert record["mixture"] == {"a": {"v": 1}, "b": {"v": 2}}


def test_a_rerun_case_runs_again_until_its_fields_are_not_the_adopted_copy(tmp_path):
    """`estimate` prices a case named in rerun_published while its results hold the adopted
    copy (Snakemake replaces it), and stops once the rerun wrote fields of its own."""
    from analysis.campaign.adopt import runs_again

    published = tmp_path / "pub" / "mixture" / "c1" / "fields.nc"
    published.parent.mkdir(parents=True)
    published.write_bytes(b"published fields")
    results = tmp_path / "results"
    scene = {"adopt_from": "pub", "rerun_published": ["c1"]}
    assert runs_again(scene, "mixture", "c1", results, root=tmp_path)  # not run yet
    copy_ = results / "mixture" / "c1" / "fields.nc"
    copy_.parent.mkdir(parents=True)
    copy_.write_bytes(b"published fields")
    assert runs_again(scene, "mixture", "c1", results, root=tmp_path)  # the adopted copy
    copy_.write_bytes(b"the rerun's own fields")
    assert not runs_again(scene, "mixture", "c1", results, root=tmp_path)
    assert not runs_again({**scene, "rerun_published": []}, "mixture", "c1", results,
                          root=tmp_path)
