"""A run continued past its equilibration cap (``extend_equilibration``): the checkpoint's
fingerprint leaves the cap out, so a run stopped before its cap resumes under a raised one and
goes on, the cap changing where it stops and nothing before.  Checkpoints
written before the cap left the fingerprint (the packs of that time) still resume at their own
cap.  In-process on a tiny mixture case (~2 s of LAMMPS per run)."""

import copy
import dataclasses
import json
import shutil

import numpy as np
import pytest
from conftest import PROJECT

from analysis.campaign.config import case_configs, extension_problems, load_config
from analysis.campaign.progress import format_forecasts
from analysis.dem import signals
from analysis.dem.base import generate_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.checkpoint import (
    SET_ASIDE_SUFFIX,
    STATE_FILE,
    Checkpointer,
    case_fingerprint,
    continuation_directory,
    legacy_case_fingerprint,
    restore_continuation,
)
from analysis.dem.chute import ChuteSimulation
from analysis.fields import steady_state
from analysis.fields.bracket_forecast import CLOSING, BracketForecast

#: the segment after which the test's signal arrives (the stopped run's checkpoint holds
#: this many segments)
STOPPED_AFTER = 2
#: segments of the scene's cap and of the raised one
CAP, RAISED = 4, 7
SCENE = "reference_mixtures"
#: the equilibration result's kinetic energy per segment
ENERGY = "equilibration_kinetic_energy"


def tiny_case(cap: float = CAP, seed: int = 3) -> ChuteCase:
    """A tiny mixture whose equilibration runs to its cap (with :func:`never_before_cap`)."""
    protocol = Protocol(spinup_time=1.0, segment_time=1.0, steady_window=4,
                        min_equilibration_time=4.0, max_equilibration_time=float(cap),
                        production_time=2.0, n_blocks=2, sample_interval=0.1, msd_max_lag=0.5,
                        msd_fit_start=0.2, msd_origin_interval=0.5)
    return ChuteCase(name="tiny", study="mixture", theta_deg=25.0, height=5.0, length_x=6.0,
                     length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5, protocol=protocol,
                     seed=seed, initial_arrangement="mixed")


def never_before_cap(eq, verdict, final, edges, total):
    """A judge (as a bracket's coordinator is) that lets no segment but the cap's end the
    equilibration: the cap alone decides how many segments a run has."""
    return verdict if final else dataclasses.replace(verdict, status=steady_state.EVOLVING)


@pytest.fixture(scope="module")
def base():
    return generate_base(6.0, 6.0, seed=5, settle_time=15.0)["positions"]


def run(case, base, directory):
    """(equilibration history, fields, resumes) of ``case`` run to the end."""
    sim = ChuteSimulation(case, base_positions=base, checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    try:
        production, equilibration = sim.execute(judge=never_before_cap)
        ds = sim.fields_dataset(production, equilibration).drop_vars("block_wall_seconds")
        return equilibration, ds, sim.state["resumes"]
    finally:
        sim.close()


@pytest.fixture(scope="module")
def stopped(base, tmp_path_factory):
    """The folder of a run at the scene's cap stopped by a (simulated) SIGTERM after segment
    STOPPED_AFTER of its equilibration, before its cap."""
    directory = tmp_path_factory.mktemp("stopped") / "checkpoints"
    sim = ChuteSimulation(tiny_case(), base_positions=base, checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    run_segment = sim._run_segment

    def signal_after(eq, *args):
        total = run_segment(eq, *args)
        if len(eq["energies"]) == STOPPED_AFTER:
            signals._note(15, None)  # what the installed SIGTERM handler does
        return total

    sim._run_segment = signal_after
    try:
        with pytest.raises(signals.StoppedBySignal):
            sim.execute(judge=never_before_cap)
    finally:
        signals._received.clear()
        sim.close()
    return directory


def copy_of(directory, tmp_path, name):
    target = tmp_path / name
    shutil.copytree(directory, target)
    return target


def test_the_fingerprint_leaves_out_the_cap_and_nothing_else():
    assert case_fingerprint(tiny_case(CAP)) == case_fingerprint(tiny_case(RAISED))
    assert case_fingerprint(tiny_case(seed=3)) != case_fingerprint(tiny_case(seed=4))
    other = tiny_case()
    other = dataclasses.replace(other, protocol=dataclasses.replace(other.protocol,
                                                                    segment_time=2.0))
    assert case_fingerprint(other) != case_fingerprint(tiny_case())
    # the fingerprint of the packs written before: every parameter, the cap included
    assert legacy_case_fingerprint(tiny_case(CAP)) != legacy_case_fingerprint(tiny_case(RAISED))
    assert legacy_case_fingerprint(tiny_case()) != case_fingerprint(tiny_case())


@pytest.mark.slow
def test_a_run_stopped_before_its_cap_continues_past_it(base, stopped, tmp_path):
    """Resumed under the raised cap, the stopped run resumes (a fingerprint that held the
    cap would discard the checkpoint and start over: resumes 0), keeps the segments it had
    (those of an uninterrupted run, bit for bit) and runs on to RAISED segments, the steps
    of the uninterrupted run with the raised cap.  Under its own cap the same checkpoint
    ends at CAP, and its segments are the continued run's first CAP ones bit for bit: the
    cap changes where the run stops, nothing before it.  (A resumed run is not the
    uninterrupted one past its resumption: LAMMPS' restart reorders the atoms and the
    chaotic flow amplifies the round-off; two resumes of one checkpoint are identical.)"""
    saved = Checkpointer(stopped, case_fingerprint(tiny_case())).load()
    assert saved["phase"] == "equilibration"
    assert len(saved["equilibration"]["energies"]) == STOPPED_AFTER
    eq, fields, resumes = run(tiny_case(RAISED), base, copy_of(stopped, tmp_path, "continued"))
    assert resumes == 1
    assert len(eq[ENERGY]) == RAISED
    straight_eq, straight, _ = run(tiny_case(RAISED), base, tmp_path / "straight")
    np.testing.assert_array_equal(eq[ENERGY][:STOPPED_AFTER], straight_eq[ENERGY][:STOPPED_AFTER])
    assert fields.attrs["steps"] == straight.attrs["steps"]
    assert fields.attrs["protocol_max_equilibration_time"] == RAISED
    eq_cap, capped, resumes_cap = run(tiny_case(CAP), base, copy_of(stopped, tmp_path, "capped"))
    assert (len(eq_cap[ENERGY]), resumes_cap) == (CAP, 1)
    np.testing.assert_array_equal(eq_cap[ENERGY], eq[ENERGY][:CAP])
    np.testing.assert_array_equal(eq_cap["equilibration_separation"],
                                  eq["equilibration_separation"][:CAP])
    assert capped.attrs["steps"] < fields.attrs["steps"]


def ending_at_cap(status):
    """A bracket coordinator's judge that keeps the run going until its cap and gives it
    ``status`` there."""
    def judge(eq, verdict, final, edges, total):
        return dataclasses.replace(verdict, status=status if final else steady_state.EVOLVING)
    return judge


def run_to_the_end(case, base, directory, status):
    """(equilibration, fields, steps) of ``case`` run as a bracket start is, its verdict at
    the cap ``status``; its checkpoints then removed as the coordinator removes them once the
    fields are written (and the one kept at the cap restored)."""
    sim = ChuteSimulation(case, base_positions=base, checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    sim.keep_at_cap = True
    try:
        production, equilibration = sim.execute(judge=ending_at_cap(status))
        ds = sim.fields_dataset(production, equilibration)
        steps = sim.steps_done
        sim.discard_checkpoints()
    finally:
        sim.close()
    restore_continuation(directory)
    return equilibration, ds, steps


@pytest.mark.slow
def test_an_uncertified_bracket_start_keeps_its_checkpoint_at_the_cap(base, tmp_path):
    """A start that ends at its cap without a verdict keeps the checkpoint of its cap, after
    the production and the removal of its checkpoints: the state after its last segment,
    with its history and no verdict.  Resumed under the same cap it asks for the verdict on
    its last segment again and ends at once with the same history and steps; under a raised
    cap it goes on from the cap.  A certified one keeps nothing."""
    directory = tmp_path / "capped"
    eq, _, steps = run_to_the_end(tiny_case(), base, directory, steady_state.NOT_CONVERGED)
    assert eq["status"] == steady_state.NOT_CONVERGED
    assert not continuation_directory(directory).exists()
    kept = Checkpointer(copy_of(directory, tmp_path, "read"), case_fingerprint(tiny_case())).load()
    assert kept["phase"] == "equilibration" and "status" not in kept["equilibration"]
    np.testing.assert_array_equal(kept["equilibration"]["energies"], eq[ENERGY])
    assert len(eq[ENERGY]) == CAP

    again, _, steps_again = run_to_the_end(tiny_case(), base, copy_of(directory, tmp_path, "same"),
                                           steady_state.NOT_CONVERGED)
    np.testing.assert_array_equal(again[ENERGY], eq[ENERGY])
    assert again["status"] == steady_state.NOT_CONVERGED and steps_again == steps

    raised_dir = copy_of(directory, tmp_path, "raised")
    more, fields, _ = run_to_the_end(tiny_case(RAISED), base, raised_dir, steady_state.NOT_CONVERGED)
    assert len(more[ENERGY]) == RAISED and fields.attrs["resumed_from_checkpoint"] == 1
    np.testing.assert_array_equal(more[ENERGY][:CAP], eq[ENERGY])
    assert len(Checkpointer(raised_dir, case_fingerprint(tiny_case())).load()
               ["equilibration"]["energies"]) == RAISED  # kept anew at the raised cap

    certified = tmp_path / "certified"
    run_to_the_end(tiny_case(), base, certified, steady_state.STEADY)
    assert not certified.exists() and not continuation_directory(certified).exists()


@pytest.mark.slow
def test_a_run_resumed_past_a_lowered_cap_ends_at_once_and_keeps_its_checkpoint(base, tmp_path):
    """end_equilibration lowers a packed run's cap below the segments it has (θ 22°: packed
    at 105 segments, ended at 105): resumed, it asks for the verdict at once, runs no
    segment, and keeps the checkpoint it resumed from at the cap, so that removing the end
    continues it.  (Before the fix the early verdict returned without keeping it, and the
    production's checkpoints replaced the only state of the equilibration.)"""
    directory = tmp_path / "packed"
    eq, _, _ = run_to_the_end(tiny_case(RAISED), base, directory, steady_state.NOT_CONVERGED)
    assert len(eq[ENERGY]) == RAISED
    lowered = tiny_case(CAP)
    ended, fields, _ = run_to_the_end(lowered, base, copy_of(directory, tmp_path, "ended"),
                                      steady_state.NOT_CONVERGED)
    np.testing.assert_array_equal(ended[ENERGY], eq[ENERGY])  # no segment run, none dropped
    assert ended["status"] == steady_state.NOT_CONVERGED
    assert fields.attrs["resumed_from_checkpoint"] == 1
    kept = Checkpointer(tmp_path / "ended", case_fingerprint(lowered)).load()
    assert kept["phase"] == "equilibration" and "status" not in kept["equilibration"]
    assert len(kept["equilibration"]["energies"]) == RAISED


@pytest.mark.slow
def test_a_checkpoint_of_the_old_fingerprint_resumes_at_its_own_cap(stopped, tmp_path):
    """A pack written before the cap left the fingerprint (its state.json carries the hash
    of every parameter, the cap included) loads for the case it was written for, is refused
    (and the run starts over) for another seed, and the next checkpoint carries the new
    fingerprint."""
    old = copy_of(stopped, tmp_path, "old")
    document = json.loads((old / STATE_FILE).read_text())
    document["fingerprint"] = legacy_case_fingerprint(tiny_case())
    (old / STATE_FILE).write_text(json.dumps(document))
    case = tiny_case()
    loaded = Checkpointer(copy_of(old, tmp_path, "a"), case_fingerprint(case),
                          accepted=(legacy_case_fingerprint(case),)).load()
    assert loaded is not None and len(loaded["equilibration"]["energies"]) == STOPPED_AFTER
    other = tiny_case(seed=4)
    refused = copy_of(old, tmp_path, "b")
    assert Checkpointer(refused, case_fingerprint(other),
                        accepted=(legacy_case_fingerprint(other),)).load() is None
    assert not refused.exists()  # set aside (kept beside it): the case starts over
    (aside,) = refused.parent.glob(f"{refused.name}.*{SET_ASIDE_SUFFIX}")
    assert (aside / STATE_FILE).is_file()
    # the driver accepts it and writes the new fingerprint from then on
    directory = copy_of(old, tmp_path, "driver")
    sim = ChuteSimulation(case, base_positions=np.zeros((0, 3)), checkpoint_dir=directory,
                          checkpoint_seconds=1e9)
    try:
        assert sim.state["resumes"] == 1
        sim._save_checkpoint(force=True)
    finally:
        sim.close()
    assert json.loads((directory / STATE_FILE).read_text())["fingerprint"] == \
        case_fingerprint(case)


@pytest.fixture(scope="module")
def scene():
    return copy.deepcopy(load_config(PROJECT / "config.yaml")["scenes"][SCENE])


def test_only_the_named_case_gets_the_raised_cap(scene):
    """m_H 1.5 as packs/README.md continues it: published, so rerun as well as extended."""
    case = "theta25_mH1.5_fT0.5"
    scene = copy.deepcopy(scene)
    scene["rerun_published"] = [case]
    extended = copy.deepcopy(scene)
    cap = float(scene["protocol"]["max_equilibration_time"])
    extended["extend_equilibration"] = {case: cap + 1600.0}
    assert extension_problems("s", extended) == []
    before, after = case_configs(scene)["mixture"], case_configs(extended)["mixture"]
    assert after[case]["protocol"]["max_equilibration_time"] == cap + 1600.0
    assert before[case]["protocol"]["max_equilibration_time"] == cap
    for name in before:
        if name != case:
            assert after[name] == before[name]
    after[case]["protocol"]["max_equilibration_time"] = cap
    assert after[case] == before[case]  # nothing else of the case changed


def test_a_wrong_extension_is_refused_before_any_run(scene):
    cap = float(scene["protocol"]["max_equilibration_time"])
    bad = copy.deepcopy(scene)
    bad["extend_equilibration"] = {"theta25_mH9_fT0.5": cap + 100.0,
                                   "theta25_mH1.5_fT0.5": cap}
    problems = extension_problems("s", bad)
    assert any("theta25_mH9_fT0.5 is not among the scene's cases" in p for p in problems)
    assert any("does not raise the scene's cap" in p for p in problems)
    # a published case is adopted unless it is rerun: its extension alone would never run
    published = copy.deepcopy(scene)
    published["extend_equilibration"] = {"theta25_mH2_fT0.5": cap + 1600.0}
    published.pop("rerun_published", None)
    (problem,) = extension_problems("s", published)
    assert "rerun_published" in problem
    published["rerun_published"] = ["theta25_mH2_fT0.5"]
    assert extension_problems("s", published) == []


def test_an_ended_case_gets_the_lowered_cap_and_nothing_else(scene):
    """end_equilibration (θ 22°, whose forecast did not fit its budget): the named case's
    cap is lowered, every other case and every other setting of it stay as they were, so
    its checkpoint resumes (the fingerprint leaves the cap out) and ends there."""
    case = "theta22_mH3_fT0.5"
    scene = copy.deepcopy(scene)
    scene["rerun_published"] = [case]  # published since (not certified): run again
    ended = copy.deepcopy(scene)
    ended["end_equilibration"] = {case: 1250.0}
    assert extension_problems("s", ended) == []
    before, after = case_configs(scene)["mixture"], case_configs(ended)["mixture"]
    assert after[case]["protocol"]["max_equilibration_time"] == 1250.0
    for name in before:
        if name != case:
            assert after[name] == before[name]
    after[case]["protocol"]["max_equilibration_time"] = before[case]["protocol"][
        "max_equilibration_time"]
    assert after[case] == before[case]


def test_a_wrong_end_is_refused_before_any_run(scene):
    cap = float(scene["protocol"]["max_equilibration_time"])
    least = float(scene["protocol"]["min_equilibration_time"])
    case = "theta22_mH3_fT0.5"
    scene = copy.deepcopy(scene)
    scene["rerun_published"] = [case]
    for value, message in ((cap, "is not between"), (cap + 10.0, "is not between"),
                           (least, "is not between")):
        bad = copy.deepcopy(scene)
        bad["end_equilibration"] = {case: value}
        (problem,) = extension_problems("s", bad)
        assert message in problem and "end_equilibration" in problem
    both = copy.deepcopy(scene)
    both["end_equilibration"] = {case: 1200.0}
    both["extend_equilibration"] = {case: cap + 100.0}
    assert any("in both" in p for p in extension_problems("s", both))
    unknown = copy.deepcopy(scene)
    unknown["end_equilibration"] = {"theta25_mH9_fT0.5": 1200.0}
    assert any("not among the scene's cases" in p for p in extension_problems("s", unknown))
    # a published, adopted case is not run again by an end alone
    published = copy.deepcopy(scene)
    published["end_equilibration"] = {"theta25_mH3_fT0.5": 1200.0}
    published.pop("rerun_published", None)
    (problem,) = extension_problems("s", published)
    assert "rerun_published" in problem


def forecast_ending_at(total: float) -> BracketForecast:
    """A closing bracket at t = 1000 whose relaxation agrees at t = ``total``."""
    return BracketForecast(time=1000.0, segments=100, upper=0, gap=0.3, gap_error=0.03,
                           noise_floor=(0.03, 0.03), inefficiency=20.0, threshold=0.12,
                           closing_rate=2e-4, closing_rate_error=5e-5,
                           time_at_present_rate=900.0, relaxation_time=800.0,
                           relaxation_time_error=100.0, time_to_agree=total - 1000.0,
                           free_asymptote=0.0, free_asymptote_error=0.05, outlook=CLOSING)


def test_the_forecast_says_how_to_go_on_past_the_cap():
    """Where the relaxation agrees beyond the cap, the forecast names the way to continue;
    within it, it says nothing of the kind."""
    beyond = format_forecasts({"m2": (forecast_ending_at(4000.0), 3200.0, {}, {})})
    assert "beyond its 3200" in beyond and "extend_equilibration: {m2: <time>}" in beyond
    within = format_forecasts({"m2": (forecast_ending_at(2000.0), 3200.0, {}, {})})
    assert "within its 3200" in within and "extend_equilibration" not in within
