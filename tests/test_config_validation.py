"""Bad configurations stop before any simulation, naming the key and what is allowed."""

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from analysis.campaign.config import (
    SceneError,
    config_problems,
    get_scene,
    scene_cases,
    validate_scene,
)

PROJECT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((PROJECT / "config.yaml").read_text())
SCHEMA = yaml.safe_load((PROJECT / "workflow" / "schemas" / "config.schema.yaml").read_text())


def scene(name="test"):
    return copy.deepcopy(CONFIG["scenes"][name])


def test_shipped_scenes_are_valid():
    assert config_problems(CONFIG, SCHEMA) == []
    for name, spec in CONFIG["scenes"].items():
        assert validate_scene(name, spec) == [], name


def test_case_tables():
    cases = scene_cases(scene("paper"))
    assert len(cases["base"]) == 10
    assert len(cases["mixture"]) == 12  # three one-parameter sweeps through (25, 3, 0.5)
    assert len(cases["tracer"]) == 8 * 4 * 4
    assert {c.name for c in cases["base"]} >= {"theta25_mu0.5", "theta25_mu1", "theta25_mu2"}


def test_unknown_scene():
    with pytest.raises(SceneError, match="unknown scene 'nope'.*reference_mixtures"):
        get_scene(CONFIG, "nope")


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s["studies"]["base"]["sweeps"][0].update(theta_deg=[15.0]), "theta_deg: 15.0 is outside"),
    (lambda s: s["studies"]["mixture"]["sweeps"][0].update(mass_ratio=[-2.0]), "mass_ratio: -2.0 must be > 0"),
    (lambda s: s["studies"]["mixture"]["sweeps"][0].update(mass_ratio=[0.5]), "heavy' species must be the heavier"),
    (lambda s: s["studies"]["mixture"]["sweeps"][0].update(heavy_fraction=[1.5]), "heavy_fraction: 1.5 must lie in"),
    (lambda s: s["studies"]["tracer"]["sweeps"][0].update(tracer_height=[30.0]), "tracer_height: 30.0 is outside the layer"),
    (lambda s: s["studies"]["base"]["sweeps"][0].update(theta_deg=[25.0, 25.0]), "duplicate"),
    (lambda s: s["studies"].clear(), "runs no study"),
    (lambda s: s["protocol"].update(msd_max_lag=100.0), "msd_max_lag"),
    (lambda s: s.setdefault("analysis", {}).update(msd_strain_window=[1.5, 0.5]),
     "analysis.msd_strain_window: [1.5, 0.5] must be [min, max] with min < max"),
    (lambda s: s["studies"]["base"]["sweeps"][0].update(theta_deg=[24.0]), "needs the base case theta25_mu0.5"),
    (lambda s: s.update(extend_equilibration={"nope": 5000.0}),
     "extend_equilibration: nope is not among the scene's cases"),
])
def test_semantic_problems_are_reported(mutate, message):
    spec = scene()
    mutate(spec)
    problems = validate_scene("test", spec)
    assert any(message in p for p in problems), problems


def test_all_problems_are_reported_at_once():
    spec = scene()
    spec["studies"]["mixture"]["sweeps"][0].update(mass_ratio=[-1.0], heavy_fraction=[2.0])
    problems = validate_scene("test", spec)
    assert len(problems) >= 2


def base_sweep(c):
    return c["scenes"]["test"]["studies"]["base"]["sweeps"][0]


def mixture_sweep(c):
    return c["scenes"]["test"]["studies"]["mixture"]["sweeps"][0]


BAD_CONFIGS = {
    "theta_out_of_range": (lambda c: base_sweep(c).update(theta_deg=[15.0]),
                           ["studies.base.sweeps[0].theta_deg: 15.0 is outside the flowing range"]),
    "mass_ratio_negative": (lambda c: mixture_sweep(c).update(mass_ratio=[-2.0]),
                            ["mass_ratio: -2.0 must be > 0"]),
    "mass_ratio_zero": (lambda c: mixture_sweep(c).update(mass_ratio=[0.0]),
                        ["mass_ratio: 0.0 must be > 0"]),
    "mass_ratio_below_one": (lambda c: mixture_sweep(c).update(mass_ratio=[0.5]),
                             ["mass_ratio: 0.5 < 1", "must be the heavier one"]),
    "heavy_fraction_above_one": (lambda c: mixture_sweep(c).update(heavy_fraction=[1.5]),
                                 ["heavy_fraction: 1.5 must lie in [0, 1]"]),
    "heavy_fraction_negative": (lambda c: mixture_sweep(c).update(heavy_fraction=[-0.1]),
                                ["heavy_fraction: -0.1 must lie in [0, 1]"]),
    "height_negative": (lambda c: c["scenes"]["test"]["studies"]["base"].update(height=-3.0),
                        ["studies.base.height", "-3.0 is less than or equal to the minimum of 2"]),
    "box_too_small": (lambda c: c["scenes"]["test"]["box"].update(length_x=0.0),
                      ["box.length_x", "0.0 is less than the minimum of 3"]),
    "bin_width_negative": (lambda c: c["scenes"]["test"].update(bin_width=-1.0),
                           ["bin_width", "-1.0 is less than or equal to the minimum of 0"]),
    "run_length_zero": (lambda c: c["scenes"]["test"]["protocol"].update(production_time=0),
                        ["protocol.production_time", "0 is less than or equal to the minimum of 0"]),
    "window_longer_than_run": (lambda c: c["scenes"]["test"]["protocol"].update(msd_max_lag=100.0),
                               ["protocol.msd_max_lag: 100.0 is longer than one averaging block"]),
    "equilibration_bounds": (lambda c: c["scenes"]["test"]["protocol"].update(min_equilibration_time=50.0),
                             ["min_equilibration_time: 50.0 exceeds max_equilibration_time"]),
    "tracer_outside_layer": (lambda c: c["scenes"]["test"]["studies"]["tracer"]["sweeps"][0].update(tracer_height=[30.0]),
                             ["tracer_height: 30.0 is outside the layer"]),
    "unknown_key": (lambda c: c["scenes"]["test"].update(bin_widht=1.0),
                    ["unknown key(s) 'bin_widht'", "bin_width"]),
    "wrong_type": (lambda c: c["scenes"]["test"]["box"].update(length_x="wide"),
                   ["box.length_x", "'wide' is not of type 'number'"]),
    "empty_sweep": (lambda c: base_sweep(c).update(theta_deg=[]),
                    ["studies.base.sweeps.0.theta_deg"]),
    "duplicate_cases": (lambda c: base_sweep(c).update(theta_deg=[25.0, 25.0]),
                        ["theta_deg: duplicate values [25.0, 25.0]"]),
    "unknown_scene": (lambda c: c.update(scene="nope"), ["unknown scene 'nope'"]),
    "timestep_too_large": (lambda c: c["scenes"]["test"]["contact"].update(timestep_fraction=0.1),
                           ["contact.timestep_fraction", "0.1 is greater than the maximum of 0.05"]),
    "too_few_blocks": (lambda c: c["scenes"]["test"]["protocol"].update(n_blocks=1),
                       ["protocol.n_blocks", "1 is less than the minimum of 2"]),
    "bracket_same_start_twice": (
        lambda c: c["scenes"]["test"]["studies"]["mixture"].update(
            bracket={"starts": ["mixed", "mixed"]}),
        ["bracket.starts", "the same start twice"]),
    "bracket_of_one_species": (lambda c: mixture_sweep(c).update(heavy_fraction=[0.0]),
                               ["heavy_fraction: 0.0 is one species only"]),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_snakemake_stops_with_a_clear_message_and_writes_nothing(tmp_path, case):
    mutate, messages = BAD_CONFIGS[case]
    config = copy.deepcopy(CONFIG)
    config["scene"] = "test"
    mutate(config)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"),
                             "--directory", str(tmp_path), "--cores", "1"],
                            capture_output=True, text=True)
    output = result.stdout + result.stderr
    assert result.returncode != 0
    for message in messages:
        assert message in output, output[-2000:]
    assert not (tmp_path / "results").exists() and not (tmp_path / "resources").exists()


def test_every_problem_is_reported_in_one_run(tmp_path):
    config = copy.deepcopy(CONFIG)
    config["scene"] = "test"
    config["scenes"]["test"].update(bin_widht=1.0)
    mixture_sweep(config).update(mass_ratio=[-1.0], heavy_fraction=[2.0])
    config["scenes"]["quick"]["box"].update(length_z="narrow")
    problems = config_problems(config, SCHEMA)
    text = "\n".join(problems)
    assert "bin_widht" in text and "length_z" in text
    # semantic checks of the schema-broken scene wait for its schema errors to be fixed
    config["scenes"]["test"].pop("bin_widht")
    problems = config_problems(config, SCHEMA)
    text = "\n".join(problems)
    assert "mass_ratio: -1.0" in text and "heavy_fraction: 2.0" in text and "length_z" in text


def test_paths_in_outputs_are_from_the_repository_root():
    from analysis.campaign.config import PROJECT, repository_relative

    assert repository_relative(PROJECT / "reference" / "fits" / "rheology.json") == "reference/fits/rheology.json"
    assert repository_relative("/elsewhere/fit.json") == "/elsewhere/fit.json"


def test_workflow_paths_are_relative_inside_the_working_directory(tmp_path):
    """A job's inputs are named relative to the working directory where they lie inside it
    (Snakemake's record of them then holds in any checkout: a pack unpacked into a clone at
    another path reruns nothing), absolute outside it (a test's working directory)."""
    from analysis.campaign.config import PROJECT, workflow_path
    assert workflow_path("reference/fits/rheology.json", PROJECT) == "reference/fits/rheology.json"
    assert workflow_path(PROJECT / "reference/fits/rheology.json", PROJECT) == \
        "reference/fits/rheology.json"
    outside = workflow_path("reference/fits/rheology.json", tmp_path)
    assert outside == str((PROJECT / "reference/fits/rheology.json").resolve())
