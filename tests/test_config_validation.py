"""Bad configurations stop before any simulation, naming the key and what is allowed."""

import copy
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from analysis.campaign import SceneError, get_scene, scene_cases, validate_scene

PROJECT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((PROJECT / "config.yaml").read_text())


def scene(name="test"):
    return copy.deepcopy(CONFIG["scenes"][name])


def test_shipped_scenes_are_valid():
    for name, spec in CONFIG["scenes"].items():
        assert validate_scene(name, spec) == [], name


def test_case_tables():
    cases = scene_cases(scene("paper"))
    assert len(cases["base"]) == 10
    assert len(cases["mixture"]) == 12  # three one-parameter sweeps through (25, 3, 0.5)
    assert len(cases["tracer"]) == 8 * 4 * 4
    assert {c.name for c in cases["base"]} >= {"theta25_mu0.5", "theta25_mu1", "theta25_mu2"}


def test_unknown_scene():
    with pytest.raises(SceneError, match="unknown scene 'nope'.*medium"):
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
    (lambda s: s["studies"]["base"]["sweeps"][0].update(theta_deg=[24.0]), "needs the base case theta25_mu0.5"),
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


@pytest.mark.parametrize("mutate, message", [
    (lambda c: c["scenes"]["test"].update(bin_widht=1.0), "Additional properties"),
    (lambda c: c["scenes"]["test"].update(bin_width=-1.0), "bin_width"),
    (lambda c: c["scenes"]["test"]["box"].update(length_x="wide"), "length_x"),
    (lambda c: c["scenes"]["test"]["protocol"].update(production_time=0), "production_time"),
    (lambda c: c.update(scene="nope"), "unknown scene 'nope'"),
    (lambda c: c["scenes"]["test"]["studies"]["mixture"]["sweeps"][0].update(mass_ratio=[0.0]), "mass_ratio"),
])
def test_snakemake_stops_with_a_clear_message_and_writes_nothing(tmp_path, mutate, message):
    config = copy.deepcopy(CONFIG)
    config["scene"] = "test"
    mutate(config)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(PROJECT / "Snakefile"),
                             "--directory", str(tmp_path), "--cores", "1"],
                            capture_output=True, text=True)
    assert result.returncode != 0
    assert message in result.stdout + result.stderr
    assert not (tmp_path / "results").exists() and not (tmp_path / "resources").exists()
