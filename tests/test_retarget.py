"""Retargeting a targeted pair that could not straddle its steady state
(analysis.dem.targeted.retarget_record, analysis.campaign.retarget): synthetic pairs whose
steady state is known."""

import copy
import json

import numpy as np
import pytest
from conftest import PROJECT

from analysis.campaign.config import case_configs, load_config, validate_scene
from analysis.campaign.retarget import RetargetError, retarget_case
from analysis.dem.bracket import STRADDLE_SEGMENTS, side_cases
from analysis.dem.case import chute_case
from analysis.dem.checkpoint import arrays_file, encode_state
from analysis.dem.targeted import TargetError, estimate, read_retarget, retarget_record
from analysis.fields.steady_state import straddle

SCENE = "reference_mixtures"
#: a mixture of the scene run again (rerun_published in the fixture): not adopted, so its
#: checkpoints are a pending pair's (every sweep point is published since 2026-12-25)
CASE = "theta22_mH3_fT0.5"
STEADY = 0.965  # Δy/ȳ of the synthetic steady state
WINDOW = 6


def relaxing(start, n=94, tau=30.0, noise=0.002, seed=0):
    """Δy/ȳ per segment relaxing from ``start`` to STEADY with time constant ``tau``
    (segments), with white noise."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, n + 1)
    return STEADY + (start - STEADY) * np.exp(-k / tau) + noise * rng.standard_normal(n)


def pair_states(over_start, under_start, seed=0):
    """Committed states of the two starts as the coordinator leaves them: Δy and ȳ per
    segment and the powered straddle verdict on Δy/ȳ (the real test)."""
    ratios = {"targeted_over": relaxing(over_start, seed=seed),
              "targeted_under": relaxing(under_start, seed=seed + 1)}
    verdict = straddle(ratios["targeted_over"], ratios["targeted_under"], WINDOW,
                       STRADDLE_SEGMENTS, inefficiency=1.0)
    details = {"bracket_window": WINDOW,
               **{f"bracket_{k}": v for k, v in verdict.items() if k != "bracketed"}}
    states = {}
    for start, r in ratios.items():
        heights = np.full(r.size, 13.0)
        states[start] = {"equilibration": {"separations": list(r * heights),
                                           "mean_heights": list(heights), "bracket": details},
                         "assignment": {"target_ratio": r[0], "assigned_ratio": r[0]}}
    return states, verdict


@pytest.fixture(scope="module")
def scene():
    """The scene without its own retarget records (the tests write their own)."""
    scene = copy.deepcopy(load_config(PROJECT / "config.yaml")["scenes"][SCENE])
    scene["studies"]["mixture"]["bracket"].pop("retarget_from", None)
    scene["rerun_published"] = [CASE]
    return scene


def case_config(scene, folder=None):
    scene = copy.deepcopy(scene)
    if folder is not None:
        scene["studies"]["mixture"]["bracket"]["retarget_from"] = str(folder)
    return scene, case_configs(scene)["mixture"][CASE]


def test_a_pair_on_one_side_gives_an_estimate_at_the_steady_state(scene):
    """Both starts above the steady state, the under one began at it: the test lacks the
    start below, and the estimate is the under start's value, within its noise of S."""
    _, config = case_config(scene)
    states, verdict = pair_states(0.985, STEADY)
    assert verdict["missing_start"] == "below"
    record = retarget_record(config, states, STRADDLE_SEGMENTS)
    assert record["missing_start"] == "below"
    assert record["estimate_ratio"] == pytest.approx(STEADY, abs=0.002)
    assert record["estimate_ratio"] == record["starts"]["targeted_under"]["current_ratio"]
    # mirrored: both below, the over start began at S
    states, verdict = pair_states(STEADY, 0.945)
    record = retarget_record(config, states, STRADDLE_SEGMENTS)
    assert record["missing_start"] == "above"
    assert record["estimate_ratio"] == pytest.approx(STEADY, abs=0.002)


def test_the_new_targets_straddle_the_steady_state(scene, tmp_path):
    """The new pair aims at r̂ (1 ± offset): one target on each side of S."""
    retarget_scene, _ = case_config(scene, tmp_path)
    states, _ = pair_states(0.985, STEADY)
    record = retarget_record(case_configs(retarget_scene)["mixture"][CASE], states,
                             STRADDLE_SEGMENTS)
    (tmp_path / f"{CASE}.json").write_text(json.dumps(record))
    config = case_configs(retarget_scene)["mixture"][CASE]
    assert config["bracket"]["retarget"] == str(tmp_path / f"{CASE}.json")
    case = chute_case(config)
    found = estimate(case, config["bracket"]["target_from"], retarget=config["bracket"]["retarget"])
    assert found.ratio == pytest.approx(record["estimate_ratio"], rel=1e-12)
    assert found.neighbours == [] and found.attributes()["target_retarget"]
    over, under = (c.target_ratio for c in side_cases(config, found))
    assert under < STEADY < over


def test_only_the_case_with_a_record_changes(scene, tmp_path):
    """Adding retarget_from changes no other case's configuration (no rerun, no adoption
    lost), and the case with a record only by its record."""
    before = case_configs(scene)["mixture"]
    retarget_scene, _ = case_config(scene, tmp_path)
    assert case_configs(retarget_scene)["mixture"] == before  # an empty folder
    states, _ = pair_states(0.985, STEADY)
    record = retarget_record(before[CASE], states, STRADDLE_SEGMENTS)
    (tmp_path / f"{CASE}.json").write_text(json.dumps(record))
    after = case_configs(retarget_scene)["mixture"]
    for name, config in after.items():
        if name == CASE:
            assert {**config, "bracket": {k: v for k, v in config["bracket"].items()
                                          if k != "retarget"}} == before[name]
        else:
            assert config == before[name]


def test_pairs_that_say_nothing_are_refused(scene):
    _, config = case_config(scene)
    straddling, verdict = pair_states(0.985, 0.945)
    assert verdict["missing_start"] == "none"
    with pytest.raises(TargetError, match="straddles"):
        retarget_record(config, straddling, STRADDLE_SEGMENTS)
    flat, verdict = pair_states(STEADY, STEADY)
    assert verdict["missing_start"] == "both"
    with pytest.raises(TargetError, match="neither start has moved"):
        retarget_record(config, flat, STRADDLE_SEGMENTS)
    states, _ = pair_states(0.985, STEADY)
    del states["targeted_under"]["equilibration"]["bracket"]["bracket_missing_start"]
    with pytest.raises(TargetError, match="never judged"):
        retarget_record(config, states, STRADDLE_SEGMENTS)
    states, _ = pair_states(0.985, STEADY)
    with pytest.raises(TargetError, match="no equilibration record"):
        retarget_record(config, {"targeted_over": states["targeted_over"]}, STRADDLE_SEGMENTS)


def test_a_record_of_another_case_is_refused(scene, tmp_path):
    retarget_scene, config = case_config(scene, tmp_path)
    states, _ = pair_states(0.985, STEADY)
    record = retarget_record(config, states, STRADDLE_SEGMENTS)
    path = tmp_path / "record.json"
    path.write_text(json.dumps(dict(record, heavy_fraction=0.25)))
    with pytest.raises(TargetError, match="another case"):
        read_retarget(path, chute_case(config))
    path.write_text(json.dumps(dict(record, format="something else")))
    with pytest.raises(TargetError, match="not a"):
        read_retarget(path, chute_case(config))
    # the scene's check: a record named for no mixture of the scene, a folder that is none
    (tmp_path / "theta99_mH3_fT0.5.json").write_text(json.dumps(record))
    problems = validate_scene(SCENE, retarget_scene)
    assert any("theta99_mH3_fT0.5" in p and "not a mixture of this scene" in p for p in problems)
    missing = copy.deepcopy(retarget_scene)
    missing["studies"]["mixture"]["bracket"]["retarget_from"] = str(tmp_path / "nowhere")
    assert any("is not a folder" in p for p in validate_scene(SCENE, missing))


def write_checkpoint(directory, state):
    """A committed checkpoint as analysis.dem.checkpoint leaves it (state.json and the
    arrays of its generation), enough for read_committed_state."""
    directory.mkdir(parents=True)
    arrays = {}
    document = {"generation": 3, "state": encode_state(state, arrays)}
    (directory / "state.json").write_text(json.dumps(document))
    np.savez(arrays_file(directory, 3), **arrays)


def test_retarget_case_writes_the_record_and_moves_the_checkpoints(scene, tmp_path):
    folder = tmp_path / "retarget"
    retarget_scene, _ = case_config(scene, folder)
    results = tmp_path / "results"
    checkpoints = results / "checkpoints" / "mixture" / CASE
    states, _ = pair_states(0.985, STEADY)
    for start, state in states.items():
        write_checkpoint(checkpoints / start, state)
    path, moved, record = retarget_case(SCENE, retarget_scene, CASE, results)
    assert path == folder / f"{CASE}.json" and json.loads(path.read_text()) == record
    assert not checkpoints.exists() and (moved / "targeted_over" / "state.json").exists()
    assert record["equilibration_time"] == 94 * retarget_scene["protocol"]["segment_time"]
    assert len(record["starts"]["targeted_under"]["ratio_series"]) == 94
    # a second pair that fails the same way: the first record is kept under `previous`
    second, _ = pair_states(0.975, STEADY, seed=7)
    for start, state in second.items():
        write_checkpoint(checkpoints / start, state)
    _, _, again = retarget_case(SCENE, retarget_scene, CASE, results,
                                clock=lambda: (2030, 1, 1, 0, 0, 0, 0, 1, 0))
    assert [p["written"] for p in again["previous"]] == [record["written"]]
    # refused: a published (adopted) mixture, and a scene without retarget_from
    with pytest.raises(RetargetError, match="adopted"):
        retarget_case(SCENE, retarget_scene, "theta25_mH3_fT0.5", results)
    with pytest.raises(RetargetError, match="retarget_from"):
        retarget_case(SCENE, scene, CASE, results)
    # a results folder that is not the scene's (one level too deep or too high) says where it
    # looked, and writes no record
    before = path.read_text()
    with pytest.raises(RetargetError, match=r"no checkpoints under .*checkpoints/mixture/theta22"):
        retarget_case(SCENE, retarget_scene, CASE, results / SCENE)
    assert path.read_text() == before


def test_common_steady_state_recovers_a_known_state_within_its_bounds():
    """Two starts relaxing to S from either side with one τ: the fit finds S within its
    (correlation-widened) error, and the starts' last values bound it."""
    from analysis.fields.bracket_forecast import common_steady_state

    rng = np.random.default_rng(11)
    t = 10.0 * np.arange(1, 321)
    upper = 0.89 + 0.09 * np.exp(-t / 1300) + 0.003 * rng.standard_normal(t.size)
    lower = 0.89 - 0.22 * np.exp(-t / 1300) + 0.003 * rng.standard_normal(t.size)
    fit = common_steady_state(t, upper, lower, since=t[-1] / 3)
    assert fit["within_bounds"] and fit["bounds"][0] < 0.89 < fit["bounds"][1]
    assert abs(fit["steady"] - 0.89) < 3 * fit["steady_error"]
    assert fit["relaxation_time"] == pytest.approx(1300, rel=0.3)
    with pytest.raises(ValueError, match="at least 8"):
        common_steady_state(t[:10], upper[:10], lower[:10], since=t[5])


def published_bracket(tmp_path, status, case=CASE):
    """A fields file of a published bracket that ran to its limit, as analysis.dem.bracket
    writes it (the variables the record reads)."""
    import xarray as xr

    rng = np.random.default_rng(12)
    t = 10.0 * np.arange(1, 321)
    ratios = np.stack([0.965 + 0.02 * np.exp(-t / 1000), 0.965 - 0.04 * np.exp(-t / 1000)])
    ratios += 0.002 * rng.standard_normal(ratios.shape)
    heights = np.full_like(ratios, 13.0)
    ds = xr.Dataset({"bracket_separation": (("start", "segment"), ratios * heights),
                     "bracket_mean_height": (("start", "segment"), heights),
                     "bracket_segment_time": (("segment",), t)},
                    attrs={"certification": "bracket", "steady_state_status": status,
                           "case": case, "bracket_starts": "heavy_on_bottom_flowing, predicted_above"})
    path = tmp_path / f"{status}.nc"
    ds.to_netcdf(path)
    return path


def test_a_published_uncertified_pair_is_retargeted_inside_its_bounds(scene, tmp_path):
    from analysis.dem.targeted import published_retarget_record

    _, config = case_config(scene)
    record = published_retarget_record(config, published_bracket(tmp_path, "steady_one_sided"))
    low, high = record["common_fit"]["bounds"]
    assert low <= record["estimate_ratio"] <= high and low < 0.965 < high
    assert record["estimate_ratio"] == pytest.approx(0.965, abs=0.004)
    json.dumps(record, allow_nan=False)  # a record is plain JSON
    with pytest.raises(TargetError, match="certified"):
        published_retarget_record(config, published_bracket(tmp_path, "steady"))
    with pytest.raises(TargetError, match="not of"):
        published_retarget_record(config, published_bracket(tmp_path, "evolving", case="other"))
