"""Which case a checkpoint belongs to (no LAMMPS: a stand-in writes the restart file).

A targeted start's Δy/ȳ is computed (continuum predictor, least-squares line), and a new
virtual environment moved θ 22°'s by one ULP on 2026-12-25: the exact hash of the case's
attributes then differed and the 105 segments of its checkpoints were deleted.  Here:

* a checkpoint that stores its case's attributes resumes under the same case with a
  computed float moved by round-off, and is set aside (kept, named in the log, never
  deleted; in a campaign under abandoned/, with its copy at the cap) under a case that
  differs by a real parameter, the parameter named;
* a checkpoint of before, holding only the hash, resumes when one float moved by at most
  ``LEGACY_ULPS`` ULP gives the hash, and is set aside otherwise;
* the cap stays outside the comparison (a run continues past a raised cap).
"""

import dataclasses
import logging
import math
import shutil
from pathlib import Path

import pytest

from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.checkpoint import (
    LEGACY_ULPS,
    SET_ASIDE_SUFFIX,
    Checkpointer,
    case_fingerprint,
    continuation_directory,
    differing_attributes,
    round_off_match,
)

TARGET = 0.9503338054486712


class StandInLammps:
    """What :meth:`Checkpointer.stage` asks of LAMMPS: ``write_restart <file>``."""

    def command(self, text):
        verb, path = text.split()
        assert verb == "write_restart"
        Path(path).write_bytes(b"restart of the stand-in")


def targeted_case(target=TARGET, **changes):
    protocol = Protocol(spinup_time=1.0, segment_time=1.0, steady_window=4,
                        min_equilibration_time=4.0, max_equilibration_time=4.0,
                        production_time=4.0, n_blocks=4)
    case = ChuteCase(name="tiny", study="mixture", theta_deg=22.0, height=5.0, length_x=6.0,
                     length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5, protocol=protocol,
                     seed=3, initial_arrangement="targeted_under", target_ratio=target,
                     warm_start_b=0.041, warm_start_c=3.0)
    return dataclasses.replace(case, **changes)


def ulps_from(value, steps):
    for _ in range(abs(steps)):
        value = math.nextafter(value, math.inf if steps > 0 else -math.inf)
    return value


def write(directory, case, with_attributes=True):
    checkpointer = Checkpointer(directory, case_fingerprint(case),
                                attributes=case.attributes() if with_attributes else None)
    checkpointer.save(StandInLammps(), {"phase": "equilibration", "segments": [1.0, 2.0]})
    return directory


def load(directory, case):
    return Checkpointer(directory, case_fingerprint(case), attributes=case.attributes()).load()


def set_aside(directory):
    return sorted(directory.parent.glob(f"{directory.name}.*{SET_ASIDE_SUFFIX}*"))


def test_round_off_of_a_computed_attribute_resumes(tmp_path, caplog):
    directory = write(tmp_path / "start", targeted_case())
    moved = targeted_case(ulps_from(TARGET, 3))
    assert case_fingerprint(moved) != case_fingerprint(targeted_case())  # the hash alone refuses
    with caplog.at_level(logging.INFO, logger="analysis.dem.checkpoint"):
        state = load(directory, moved)
    assert state is not None and state["segments"] == [1.0, 2.0]
    assert "round-off" in caplog.text and not set_aside(directory)


@pytest.mark.parametrize("changes, named", [
    ({"target": TARGET * (1 + 1e-6)}, "target_ratio_start"),
    ({"seed": 4}, "seed"),
    ({"theta_deg": 22.5}, "theta_deg"),
    ({"target": None}, "target_ratio_start"),  # an untargeted case: the attribute is absent
])
def test_another_case_sets_the_checkpoint_aside_and_names_what_differs(
        tmp_path, caplog, changes, named):
    directory = write(tmp_path / "start", targeted_case())
    files = sorted(p.name for p in directory.iterdir())
    with caplog.at_level(logging.WARNING, logger="analysis.dem.checkpoint"):
        assert load(directory, targeted_case(**changes)) is None
    assert not directory.exists()
    (kept,) = set_aside(directory)
    assert sorted(p.name for p in kept.iterdir()) == files  # nothing deleted
    assert "set aside" in caplog.text and named in caplog.text and str(kept) in caplog.text
    # moved back, it resumes under the case it was written for
    kept.rename(directory)
    assert load(directory, targeted_case()) is not None


def test_a_checkpoint_holding_only_the_hash_resumes_within_a_few_ulps(tmp_path, caplog):
    directory = write(tmp_path / "start", targeted_case(), with_attributes=False)
    with caplog.at_level(logging.INFO, logger="analysis.dem.checkpoint"):
        assert load(directory, targeted_case(ulps_from(TARGET, -LEGACY_ULPS))) is not None
    assert f"target_ratio_start moved by +{LEGACY_ULPS} ULP" in caplog.text


def test_a_checkpoint_holding_only_the_hash_is_set_aside_beyond_them(tmp_path, caplog):
    directory = write(tmp_path / "start", targeted_case(), with_attributes=False)
    with caplog.at_level(logging.WARNING, logger="analysis.dem.checkpoint"):
        assert load(directory, targeted_case(ulps_from(TARGET, LEGACY_ULPS + 1))) is None
    assert len(set_aside(directory)) == 1 and "only their hash" in caplog.text


def test_the_resumed_run_writes_the_attributes_it_compares(tmp_path):
    """After resuming a hash-only checkpoint, the next one stores the attributes, so later
    round-off is compared parameter by parameter."""
    directory = write(tmp_path / "start", targeted_case(), with_attributes=False)
    moved = targeted_case(ulps_from(TARGET, 1))
    checkpointer = Checkpointer(directory, case_fingerprint(moved), attributes=moved.attributes())
    state = checkpointer.load()
    checkpointer.save(StandInLammps(), state)
    assert load(directory, targeted_case(ulps_from(TARGET, 2000))) is not None  # 2.3e-13 relative
    assert load(directory, targeted_case(TARGET * 1.01)) is None


def test_round_off_match_searches_one_float_and_both_fingerprints():
    case = targeted_case()
    attributes = case.attributes()
    assert round_off_match(case_fingerprint(case), attributes) == (None, 0)
    moved = targeted_case(ulps_from(TARGET, 2)).attributes()
    assert round_off_match(case_fingerprint(case), moved) == ("target_ratio_start", -2)
    other = dataclasses.replace(case, seed=9).attributes()
    assert round_off_match(case_fingerprint(case), other) is None


def test_differing_attributes_ignores_the_cap_and_counts_nan_as_equal():
    base = targeted_case().attributes()
    raised = dict(base, protocol_max_equilibration_time=9999.0)
    assert differing_attributes(base, raised) == []
    assert differing_attributes(dict(base, x=math.nan), dict(base, x=math.nan)) == []
    assert differing_attributes(dict(base, x=True), dict(base, x=1)) == ["x"]
    assert differing_attributes(base, {k: v for k, v in base.items() if k != "seed"}) == ["seed"]
    # integers exactly: two seeds 1e-9 apart relative are two cases
    assert differing_attributes(dict(base, seed=2_000_000_000),
                                dict(base, seed=2_000_000_001)) == ["seed"]


def test_in_a_campaign_it_goes_to_abandoned_with_its_copy_at_the_cap(tmp_path):
    """Under results/<scene>/checkpoints/ the set-aside checkpoint leaves checkpoints/ (a
    folder there is a run in progress, for pack and forecast) for abandoned/, beside what
    retarget moves, and takes its copy at the cap along (else the new run, finishing
    uncertified, would restore the other case's state into its folder); two set aside in
    one second do not collide."""
    case_folder = tmp_path / "results" / "s" / "checkpoints" / "mixture" / "tiny"
    for _ in range(2):
        directory = write(case_folder / "targeted_under", targeted_case())
        kept = continuation_directory(directory)
        shutil.copytree(directory, kept)
        assert load(directory, targeted_case(seed=4)) is None
        assert not directory.exists() and not kept.exists()
    aside = sorted((tmp_path / "results" / "s" / "abandoned" / "mixture" / "tiny").iterdir())
    assert len(aside) == 2 and all(SET_ASIDE_SUFFIX in a.name for a in aside)
    for folder in aside:
        assert (folder / "targeted_under" / "state.json").is_file()
        assert (folder / "targeted_under.at_cap" / "state.json").is_file()


# ------------------------------------------- a targeted start keeps the target it was built with
def test_a_started_pair_keeps_its_targets_when_the_estimate_moves(tmp_path, caplog):
    """A mixture of target_from published again moves today's estimate (on 2026-12-25 the
    f_T 0.25 rerun moved 24°'s targets by 0.16 %, and its packed pair at t = 1290 (d/g)^½
    was set aside): the start resumes with the target stored in its checkpoint, which is
    then the case's, and says so; a start without a checkpoint takes today's."""
    from analysis.dem.bracket import kept_target

    directory = write(tmp_path / "targeted_under", targeted_case())
    today = targeted_case(TARGET * 1.0016)
    with caplog.at_level(logging.WARNING, logger="analysis.dem.bracket"):
        kept = kept_target(today, tmp_path)
    assert kept.target_ratio == TARGET and kept.theta_deg == today.theta_deg
    assert "keeps the target" in caplog.text and f"{TARGET * 1.0016:.6g}" in caplog.text
    state = load(directory, kept)
    assert state is not None and state["segments"] == [1.0, 2.0] and not set_aside(directory)
    assert kept_target(today, tmp_path / "elsewhere") is today  # no checkpoint: today's target


@pytest.mark.parametrize("changes", [{"seed": 4}, {"theta_deg": 22.5}])
def test_a_checkpoint_of_another_case_gives_no_target(tmp_path, changes):
    """Another real parameter besides the target: the target is not taken over, and the
    checkpoint is set aside as before."""
    from analysis.dem.bracket import kept_target

    directory = write(tmp_path / "targeted_under", targeted_case())
    other = targeted_case(TARGET * 1.0016, **changes)
    assert kept_target(other, tmp_path) is other
    assert load(directory, other) is None and len(set_aside(directory)) == 1


def test_an_untargeted_start_is_left_alone(tmp_path):
    from analysis.dem.bracket import kept_target

    write(tmp_path / "targeted_under", targeted_case())
    untargeted = targeted_case(None)
    assert kept_target(untargeted, tmp_path) is untargeted
