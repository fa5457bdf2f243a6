"""The bracket's coordinator (analysis.dem.bracket.Bracket) against starts that misbehave
(issue 32): out of step after a resume, resumed past the verdict, dead, stalled, signalled.

The starts here are scripted stand-ins (``scripted_start``, spawned like the real ones)
that speak the real protocol through :class:`analysis.dem.bracket._StartLink` over
synthetic histories whose verdicts :func:`analysis.dem.bracket.decide` gives exactly, so
that every outcome is known beforehand and no LAMMPS runs.  Each start writes what it
received to ``<folder>/<index>.json``.
"""

import json
import os
import signal
import threading
import time
from multiprocessing import Pipe

import numpy as np
import pytest

from analysis.dem import bracket as bracket_module
from analysis.dem import signals
from analysis.dem.bracket import Bracket, BracketError, _StartLink, decide
from analysis.fields import steady_state as ss

PROTOCOL = {"min_equilibration_time": 4.0, "segment_time": 1.0, "steady_window": 4}
BRACKET = {"precision": 0.02, "separation_precision": 0.05,
           "starts": ["predicted_below", "predicted_above"]}
#: segments of the synthetic equilibration (the last one is final)
MAX_SEGMENTS = 30
#: a stalled or silent start is declared so after this many seconds
STALL = 3.0


def history(index: int, n: int):
    """The first n segments of start ``index``: Δy and f(y) relaxing from opposite sides
    (start 0 from above, start 1 from below) onto 2.0 and 0.5, with noise of a fixed seed."""
    rng = np.random.default_rng(10 + index)
    sign = 1.0 if index == 0 else -1.0
    t = np.arange(1, MAX_SEGMENTS + 1)
    dy = 2.0 + sign * np.exp(-t / 3.0) + rng.normal(0, 0.005, MAX_SEGMENTS)
    f = 0.5 + 0.1 * sign * np.exp(-t / 3.0)[:, None] + rng.normal(0, 0.005, (MAX_SEGMENTS, 6))
    return dy[:n], f[:n]


def report(index: int, n: int) -> dict:
    dy, f = history(index, n)
    return {"separations": list(dy), "profiles": f.tolist(), "bulk": np.ones(6, dtype=bool),
            "energies": [1.0] * n, "own_status": ss.EVOLVING, "final": n == MAX_SEGMENTS,
            "phase": "equilibration", "step": 100 * n}


def straight_verdict():
    """(segments, status) at which two uninterrupted starts get their joint verdict."""
    for n in range(1, MAX_SEGMENTS + 1):
        status, details = decide([report(0, n), report(1, n)], PROTOCOL, BRACKET)
        if status != ss.EVOLVING:
            return n, status, details
    raise AssertionError("the synthetic bracket never ends")


def scripted_start(index, config, base_file, lammps_log, checkpoint_dir, checkpoint_seconds,
                   progress_seconds, conn, stall):
    """A start that follows ``config['script'][index]``: resume at a segment count (or past
    the verdict), die, stall, run for a while, or break the protocol."""
    from analysis.dem import faults

    signals.install()
    plan = config["script"][index]
    link = _StartLink(conn, config["bracket"]["starts"][index], stall)
    received = []
    out = os.path.join(checkpoint_dir, f"{index}.json")

    def heartbeat_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if signals.pending():
                raise signals.StoppedBySignal(signals.pending(), "stopped while running")
            link.alive()
            time.sleep(0.02)

    link.where = lambda: {"phase": plan.get("phase", "equilibration"), "step": 0}
    try:
        resume = plan.get("resume_at", 0)
        link.send("hello", {"phase": plan.get("phase", "equilibration"), "step": 100 * resume,
                            "segments": resume, "verdict": plan.get("verdict")})
        with open(os.path.join(checkpoint_dir, f"{index}.ready"), "w"):
            pass
        if plan.get("die") or plan.get("stall"):  # once the other start is ready too
            other = os.path.join(checkpoint_dir, f"{1 - index}.ready")
            deadline = time.monotonic() + 60
            while not os.path.exists(other) and time.monotonic() < deadline:
                heartbeat_for(0.05)
            if plan.get("die"):
                os._exit(9)
            faults.stall_forever()
        heartbeat_for(plan.get("run_seconds", 0.0))
        if plan.get("verdict") is None and not plan.get("skip_equilibration"):
            for n in range(resume + 1, MAX_SEGMENTS + 1):
                heartbeat_for(plan.get("segment_seconds", 0.01))
                link.send("segment", report(index, n))
                _, status, details = link.await_reply(f"waiting on segment {n}", checkpoint=False)
                received.append([n, status])
                if status != ss.EVOLVING:
                    break
        link.send("done", {"received": received})
        link.await_reply("waiting for the fields", checkpoint=False)
        outcome = "done"
    except signals.StoppedBySignal as stop:
        link.send_quietly("stopped", {"exit_status": stop.exit_status, "phase": "equilibration",
                                      "step": 0})
        outcome = f"stopped {stop.exit_status}"
    with open(out, "w") as handle:
        json.dump({"received": received, "outcome": outcome}, handle)


def run_bracket(tmp_path, script, signal_after=None):
    config = {"name": "synthetic", "protocol": PROTOCOL, "bracket": BRACKET, "script": script}
    bracket = Bracket(config, "no-base.npz", checkpoint_dir=str(tmp_path), stall=STALL,
                      target=scripted_start)
    timer = None
    if signal_after is not None:
        timer = threading.Timer(signal_after, os.kill, (os.getpid(), signal.SIGTERM))
        timer.start()
    tic = time.monotonic()
    try:
        results, stopped = bracket.run()
        bracket.finish(discard=False)
    finally:
        if timer is not None:
            timer.cancel()
        for start in bracket.starts:  # whatever happened, no start outlives the test
            start.worker.join(timeout=10)
            if start.worker.is_alive():
                start.worker.kill()
    seen = [json.loads((tmp_path / f"{i}.json").read_text()) for i in range(2)]
    return results, stopped, seen, time.monotonic() - tic


def test_two_uninterrupted_starts_get_the_verdict_of_decide(tmp_path):
    n, status, _ = straight_verdict()
    assert status == ss.STEADY and 6 < n < MAX_SEGMENTS  # the synthetic bracket certifies
    results, stopped, seen, _ = run_bracket(tmp_path, [{}, {}])
    assert stopped is None
    for start in seen:
        assert start["outcome"] == "done"
        assert start["received"][-1] == [n, status]
        assert all(s == ss.EVOLVING for _, s in start["received"][:-1])


def test_starts_resumed_out_of_step_reach_the_uninterrupted_verdict(tmp_path):
    """One start resumes in its spin-up (no segment yet, 2.5 stall limits of running first),
    the other three segments in: the one ahead waits (longer than the stall limit, kept
    alive by the coordinator), the one behind catches up, and both get the verdict at the
    segment count of the uninterrupted pair."""
    n, status, _ = straight_verdict()
    _, _, seen, _ = run_bracket(tmp_path, [{"phase": "spinup", "run_seconds": 2.5 * STALL},
                                           {"resume_at": 3}])
    assert seen[0]["received"][-1] == [n, status] == seen[1]["received"][-1]
    assert [k for k, _ in seen[0]["received"]] == list(range(1, n + 1))
    assert [k for k, _ in seen[1]["received"]] == list(range(4, n + 1))


def test_a_start_resumed_past_the_verdict_answers_the_other(tmp_path):
    """The first start stopped after the verdict (it resumes in production); the second was
    killed before it saved its own end of equilibration and reruns its last segments: it
    gets the recorded verdict at that segment, with its details, and nothing hangs."""
    n, status, details = straight_verdict()
    verdict = {"segments": n, "status": status, "details": details}
    _, stopped, seen, _ = run_bracket(tmp_path, [{"phase": "production", "verdict": verdict,
                                                  "run_seconds": 0.5},
                                                 {"resume_at": n - 3}])
    assert stopped is None
    assert seen[1]["received"] == [[n - 2, ss.EVOLVING], [n - 1, ss.EVOLVING], [n, status]]


def test_a_start_that_dies_ends_the_case_within_seconds(tmp_path):
    with pytest.raises(BracketError, match=r"start 1 \(predicted_above\).*exit code 9"):
        run_bracket(tmp_path, [{"run_seconds": 60.0}, {"die": True}])
    # the living start was stopped (SIGTERM) and said so before it exited
    assert json.loads((tmp_path / "0.json").read_text())["outcome"] == "stopped 143"


def test_a_stalled_start_ends_the_case_with_an_error_within_the_timeout(tmp_path):
    """A start that stops answering (SIGTERM blocked, as in a hung collective call) is found
    out after ``stall`` seconds of silence, killed, and the other stopped with its
    checkpoint: an error naming the start and its phase, never a silent hang."""
    tic = time.monotonic()
    with pytest.raises(BracketError, match=r"start 1 \(predicted_above\) in phase "
                                           r"'equilibration'.*stalled"):
        run_bracket(tmp_path, [{"run_seconds": 60.0}, {"stall": True}])
    elapsed = time.monotonic() - tic
    print(f"stalled start found out after {elapsed:.1f} s (limit {STALL} s)")
    assert elapsed < STALL + 15
    assert json.loads((tmp_path / "0.json").read_text())["outcome"] == "stopped 143"


def test_sigterm_ends_a_waiting_case_within_seconds(tmp_path):
    """The hang of issue 32: one start waits for a verdict while the other runs (here: for a
    minute).  SIGTERM to the coordinator, after the wait has lasted longer than the stall
    limit, stops both within seconds: the waiting one by a stop message (it is not taken
    for stalled), the running one by the signal."""
    signal_after = 1.5 * STALL
    results, stopped, seen, elapsed = run_bracket(
        tmp_path, [{"run_seconds": 60.0}, {"resume_at": 2}], signal_after=signal_after)
    assert stopped == 128 + signal.SIGTERM
    assert results == ["stopped", "stopped"]
    assert [s["outcome"] for s in seen] == ["stopped 143", "stopped 143"]
    print(f"SIGTERM to both starts stopped: {elapsed - signal_after:.1f} s")
    assert elapsed - signal_after < 5, elapsed


def test_a_start_done_without_a_verdict_is_a_protocol_error_not_a_hang(tmp_path):
    with pytest.raises(BracketError, match="without a joint verdict"):
        run_bracket(tmp_path, [{"run_seconds": 0.5, "skip_equilibration": True},
                               {"resume_at": 2}])


def test_a_waiting_start_stops_when_its_coordinator_is_gone_or_silent():
    parent, child = Pipe()
    link = _StartLink(child, "predicted_above", stall=0.5)
    tic = time.monotonic()
    with pytest.raises(signals.StoppedBySignal, match="waiting"):
        link.await_reply("waiting for the verdict", checkpoint=False)
    assert 0.5 <= time.monotonic() - tic < 3
    parent.send(("hold",))
    parent.send(("verdict", ss.STEADY, {}))
    assert link.await_reply("waiting", checkpoint=False) == ("verdict", ss.STEADY, {})
    parent.close()
    with pytest.raises(signals.StoppedBySignal):
        link.await_reply("waiting for the verdict", checkpoint=False)


def test_the_stall_limit_comes_from_the_environment(monkeypatch):
    monkeypatch.setenv(bracket_module.STALL_ENVIRONMENT, "7.5")
    assert bracket_module.stall_seconds() == 7.5
    monkeypatch.setenv(bracket_module.STALL_ENVIRONMENT, "soon")
    with pytest.raises(ValueError, match="not a number"):
        bracket_module.stall_seconds()
    monkeypatch.delenv(bracket_module.STALL_ENVIRONMENT)
    assert bracket_module.stall_seconds() == bracket_module.STALL_SECONDS
