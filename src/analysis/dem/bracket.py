"""A mixture's steady state certified by a bracket: two starts on opposite sides of it.

A single run stopped when its drift falls under a tolerance is biased toward where it
started (a slow drift hides in segment noise).  Here two runs of the same mixture, started
on opposite sides of the steady profile (by default heavy particles below and above the
continuum prediction, :class:`analysis.dem.chute.ChuteCase` arrangements
``predicted_below`` / ``predicted_above``), run at once, one process each, in lockstep: after
every equilibration segment both report their history (kinetic energy, f(y), Δy) and
:func:`analysis.fields.steady_state.certify_bracket` decides, for both, whether to go on.

* ``steady``: the two agree within their errors on the bulk f(y) and on Δy, each precise to
  ``precision`` (RMS standard error of the bulk f) and ``separation_precision`` (d), and
  their starts lie on opposite sides.  The first start then continues into production (the
  certified state); the second stops.
* at the end of the longest equilibration without agreement: ``steady_one_sided`` when
  either start passed its own drift test (:func:`analysis.fields.steady_state.assess`), never
  ``steady``; else the first start's own flag (``accelerating``, ``not_converged``).  Each
  start's checkpoint at that cap is kept once the fields are written
  (:func:`analysis.dem.checkpoint.restore_continuation`), so the uncertified case can be
  packed and continued past its cap with ``extend_equilibration``.
* ``jammed`` as soon as either start jams.

Two starts that bracket by construction: ``heavy_on_bottom_flowing`` (the heavy masses given
to the lowest particles of the spun-up light layer: complete segregation, Δy at its largest,
so on the over-segregated side of any steady state) against a prediction shifted toward the
under-segregated side (``predicted_above``) by more than the prediction's measured miss.
Once the two are within the precision of each other the state, which lies between them, is
certified whatever their errors (:func:`analysis.fields.steady_state.certify_bracket`).

The window errors count the correlation between segments: the statistical inefficiency of
both starts' Δy series (residuals about a line over the last 100 segments,
:func:`analysis.fields.correlation.pooled_inefficiency`) multiplies every window variance.

The test window is sized from the measured noise: the smallest number of segments (at least
``steady_window``) whose mean reaches the precision at the per-segment scatter of the last
``steady_window`` segments.  Both starts' equilibration histories go to the fields file
(``bracket_*`` variables over a ``start`` dimension).  Each start checkpoints into its own
folder and resumes from it; a signal stops both.

The coordinator (:class:`Bracket`) never waits without a bound (issue 32): each running
start gives a sign of life after every chunk of its LAMMPS run, each waiting one hears from
the coordinator every few seconds; a start that dies, fails or is silent for
:data:`STALL_SECONDS` ends the case with a :class:`BracketError` naming it and its phase,
the other start stopped with its checkpoint.  Starts that resume out of step are brought
into step on the segment count, and a verdict reached before a stop answers a start that
reruns its segment (:meth:`Bracket._answer`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import math
import multiprocessing
import os
import shutil
import signal
import threading
import time
from multiprocessing.connection import wait
from pathlib import Path

import numpy as np

from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.variables import describe
from analysis.dem import faults, inventory, signals, targeted
from analysis.dem.base import load_base
from analysis.dem.case import ChuteCase, chute_case, start_shift
from analysis.dem.checkpoint import committed_attributes, differing_attributes, restore_continuation
from analysis.dem.chute import ChuteSimulation
from analysis.fields import steady_state
from analysis.fields.bulk_region import RUN_CONTROL_EXCLUSION
from analysis.fields.bulk_region import bulk_bins as bulk_region_bins
from analysis.fields.correlation import pooled_inefficiency
from analysis.fields.snapshot import snapshot_dataset

LOG = logging.getLogger(__name__)

def side_cases(config: dict, start_estimate: targeted.Estimate | None = None):
    """The two :class:`ChuteCase` of a bracketed mixture configuration; a targeted start
    (:mod:`analysis.dem.targeted`) gets its target Δy/ȳ from ``start_estimate``
    (:func:`start_estimate` of the configuration when not given)."""

    bracket = config["bracket"]
    cases = []
    for start in bracket["starts"]:
        case = dataclasses.replace(chute_case(config), initial_arrangement=start,
                                   warm_start_shift=start_shift(bracket, start))
        if start in targeted.TARGETED_ARRANGEMENTS:
            if start_estimate is None:
                start_estimate = estimate_of(config)
            case = dataclasses.replace(case, target_ratio=start_estimate.target(
                start, target_offset(bracket)))
        cases.append(case)
    return cases


def kept_target(case: ChuteCase, checkpoint_dir) -> ChuteCase:
    """A targeted start with a committed checkpoint keeps the target Δy/ȳ it was built with.

    The target comes from today's estimate (:func:`estimate_of`), which moves when a
    mixture of ``bracket.target_from`` is published again; a start already built and run
    toward its steady state is the same start whatever the estimate says now, so where the
    checkpoint's stored case attributes differ from ``case``'s in ``target_ratio_start``
    alone, ``case`` takes the stored target (and the checkpoint resumes: logged).  Any other
    difference, no checkpoint, or a start that is not targeted: ``case`` unchanged (a
    checkpoint of other parameters is then set aside as before)."""
    if case.target_ratio is None or not checkpoint_dir:
        return case
    stored = committed_attributes(Path(checkpoint_dir) / case.initial_arrangement)
    if stored is None or "target_ratio_start" not in stored:
        return case
    if differing_attributes(stored, case.attributes()) != ["target_ratio_start"]:
        return case
    kept = float(stored["target_ratio_start"])
    LOG.warning("%s %s: keeps the target Δy/ȳ %.6g it was built with (its checkpoint); "
                "today's estimate gives %.6g (a mixture of target_from changed)",
                case.name, case.initial_arrangement, kept, case.target_ratio)
    return dataclasses.replace(case, target_ratio=kept)


def target_offset(bracket: dict) -> float:
    value = bracket.get("target_offset")
    return targeted.DEFAULT_TARGET_OFFSET if value is None else float(value)


def estimate_of(config: dict) -> targeted.Estimate:
    """The estimate of a configuration with targeted starts (:func:`.targeted.estimate`):
    the prediction with its ``continuum`` b, c (or ``drag``) and ``rheology``, corrected by the certified
    mixtures of ``bracket.target_from`` (their mean miss, or their line along
    ``bracket.target_along``), or the case's ``bracket.retarget`` record."""
    return targeted.estimate(chute_case(config),
                             list(config["bracket"].get("target_from") or []),
                             retarget=config["bracket"].get("retarget"),
                             along=config["bracket"].get("target_along"))


def bulk_bins(edges: np.ndarray, total_density: np.ndarray) -> np.ndarray:
    """Bins of the bulk of one segment's number-density profile
    (:data:`analysis.fields.bulk_region.RUN_CONTROL_EXCLUSION` from the base and the surface)."""
    centres = 0.5 * (edges[:-1] + edges[1:])
    phi = np.nan_to_num(np.asarray(total_density, dtype=float)) * PARTICLE_VOLUME
    return bulk_region_bins(centres, phi, RUN_CONTROL_EXCLUSION)


def noise_window(profiles: np.ndarray, minimum: int, precision: float) -> int:
    """Segments whose mean reaches ``precision`` (RMS standard error over the bins) at the
    scatter of the last ``minimum`` segments."""
    _, error = steady_state.window_mean(profiles, minimum)
    rms = float(np.sqrt(np.nanmean(np.asarray(error) ** 2)))
    per_segment = rms * math.sqrt(minimum)
    return max(minimum, int(math.ceil((per_segment / precision) ** 2)))


#: the stopping rules of a bracket (``bracket.rule``): ``sign`` (the first one: the test
#: window sized from the per-segment scatter alone, the straddle a sign test on each start's
#: first segment) and ``power`` (issue 34: the window sized for the correlated error,
#: n = g (σ/p)², and the powered straddle test of
#: :func:`analysis.fields.steady_state.straddle` over each start's first
#: ``straddle_segments`` segments, which the test window may not overlap)
RULES = ("sign", "power")
#: segments of each start's early mean (and at least of its late mean) in the powered
#: straddle test (200 (d/g)^½ at segments of 10): the drift error σ (2g/20)^½ ≈ 0.028 d at
#: σ = 0.03 d, g = 9, against τ ≈ 500–1300 (d/g)^½
STRADDLE_SEGMENTS = 20


def bracket_rule(bracket: dict) -> str:
    rule = bracket.get("rule") or "sign"
    if rule not in RULES:
        raise ValueError(f"bracket.rule must be one of {', '.join(RULES)}, got {rule!r}")
    return rule


def test_window(profiles: list, separations: list, protocol: dict, bracket: dict,
                inefficiency: float, available: int) -> int:
    """Segments of the test window: at least ``steady_window``, as many as reach the
    precisions at the per-segment scatter (``sign``: of the bulk f alone and without the
    correlation; ``power``: of f and Δy, each for the error inflated by √g), at most
    ``available``."""
    minimum = protocol["steady_window"]
    if bracket_rule(bracket) == "sign":
        return min(available, max(noise_window(p, minimum, bracket["precision"])
                                  for p in profiles))
    g = inefficiency if inefficiency == inefficiency and inefficiency > 1 else 1.0
    sizes = [noise_window(p, minimum, bracket["precision"] / math.sqrt(g)) for p in profiles]
    sizes += [noise_window(np.asarray(x, dtype=float)[:, None], minimum,
                           bracket["separation_precision"] / math.sqrt(g))
              for x in separations]
    return min(available, max(sizes))


def straddle_segments(bracket: dict) -> int:
    """The early segments of the powered straddle test of ``bracket``."""
    return int(bracket.get("straddle_segments") or STRADDLE_SEGMENTS)


def decide(reports: list[dict], protocol, bracket: dict) -> tuple[str, dict]:
    """The joint verdict after the same number of segments of both starts."""
    n = len(reports[0]["separations"])
    if any(r["own_status"] == steady_state.JAMMED for r in reports):
        return steady_state.JAMMED, {}
    final = any(r["final"] for r in reports)
    first_test = math.ceil(protocol["min_equilibration_time"] / protocol["segment_time"])
    power = bracket_rule(bracket) == "power"
    early = straddle_segments(bracket) if power else 0
    if (n < max(first_test, max(protocol["steady_window"], early) + early)) and not final:
        return steady_state.EVOLVING, {}
    if n - early < 4:
        return (reports[0]["own_status"] if final else steady_state.EVOLVING), {}
    bulk = reports[0]["bulk"] & reports[1]["bulk"]
    profiles = [np.asarray(r["profiles"], dtype=float)[:, bulk] for r in reports]
    separations = [r["separations"] for r in reports]
    inefficiency = pooled_inefficiency(separations)
    window = max(4, test_window(profiles, separations, protocol, bracket, inefficiency,
                                n - early))
    verdict = steady_state.certify_bracket(
        profiles[0], separations[0], profiles[1], separations[1],
        window=window, precision=bracket["precision"],
        separation_precision=bracket["separation_precision"],
        heights_a=reports[0].get("heights"), heights_b=reports[1].get("heights"),
        inefficiency=inefficiency, straddle_segments=early if power else None,
        straddle_z=float(bracket.get("straddle_z") or steady_state.STRADDLE_Z))
    details = {"bracket_window": window, "bracket_bulk_bins": int(bulk.sum()),
               **{f"bracket_{k}": v for k, v in dataclasses.asdict(verdict).items()
                  if k != "status"}}
    if verdict.status == steady_state.STEADY:
        return steady_state.STEADY, details
    if final:
        if any(r["own_status"] == steady_state.STEADY for r in reports):
            return steady_state.ONE_SIDED, details
        return reports[0]["own_status"], details
    return steady_state.EVOLVING, details


#: wall seconds a start may stay silent (no sign of life, no report) before the coordinator
#: declares it stalled and ends the case; a running start gives a sign of life after every
#: chunk of its LAMMPS run (about :data:`analysis.dem.resumable.CHUNK_SECONDS`) and a waiting
#: one hears from the coordinator every few seconds.  ``ANALYSIS_BRACKET_STALL_SECONDS``
#: overrides it (the tests' stalled start)
STALL_SECONDS = 120.0
STALL_ENVIRONMENT = "ANALYSIS_BRACKET_STALL_SECONDS"
#: wall seconds a start may take to say hello (its interpreter, imports, LAMMPS, reading
#: and checking its checkpoint) when that is longer than the stall limit
STARTUP_SECONDS = 120.0
#: the most wall seconds between two signs of life that a running start sends
HEARTBEAT_SECONDS = 2.0
#: wall seconds between the coordinator's looks at its starts (signals, deaths, silences),
#: and the longest a waiting start blocks before it looks at its own signals
POLL_SECONDS = 0.5
#: wall seconds the starts get to checkpoint and exit once asked to stop (a running start
#: answers at its next chunk boundary, about 5 s, plus one checkpoint write); then SIGKILL
STOP_GRACE_SECONDS = 45.0


def stall_seconds() -> float:
    """:data:`STALL_SECONDS`, or the value of ``ANALYSIS_BRACKET_STALL_SECONDS``."""
    text = os.environ.get(STALL_ENVIRONMENT)
    if text is None:
        return STALL_SECONDS
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{STALL_ENVIRONMENT}={text!r} is not a number of seconds") from None
    if not value > 0:
        raise ValueError(f"{STALL_ENVIRONMENT}={text!r} must be positive")
    return value


class BracketError(RuntimeError):
    """One start of a bracket failed, died or stalled (the other was stopped with its
    checkpoint), or the starts broke the protocol."""


class _StartLink:
    """A start's end of its pipe to the coordinator: messages, signs of life and waits
    that are bounded and honour SIGTERM and SIGINT."""

    def __init__(self, conn, start: str, stall: float):
        self.conn, self.start, self.stall = conn, start, stall
        self.sim = None
        self._last_alive = -math.inf

    def where(self) -> dict:
        if self.sim is None:
            return {"phase": "set-up", "step": 0}
        return {"phase": self.sim.state.get("phase", "set-up"), "step": int(self.sim.steps_done)}

    def send(self, kind: str, payload) -> None:
        self.conn.send((kind, payload))

    def send_quietly(self, kind: str, payload) -> None:
        """Send if the coordinator still listens."""
        try:
            self.send(kind, payload)
        except (OSError, ValueError):
            pass

    def alive(self, _run=None) -> None:
        """A sign of life (at most every :data:`HEARTBEAT_SECONDS`); without a coordinator
        the start stops at this chunk boundary with a checkpoint."""
        now = time.monotonic()
        if now - self._last_alive < min(HEARTBEAT_SECONDS, self.stall / 4):
            return
        self._last_alive = now
        try:
            self.send("alive", self.where())
        except OSError:
            if not signals.pending():
                LOG.error("%s: the coordinator is gone; stopping with a checkpoint", self.start)
                signals.request(signal.SIGTERM)

    def await_reply(self, where: str, checkpoint: bool):
        """The coordinator's next message but its keep-alives.  A stop signal, the
        coordinator's ``stop``, its end or its silence for ``stall`` seconds stop the start
        (with a checkpoint of this very state when ``checkpoint``: it waits at the end of
        a segment, where nothing is being averaged)."""
        deadline = time.monotonic() + self.stall
        while True:
            signum = signals.pending()
            if signum:
                self._stop(signum, where, checkpoint)
            try:
                message = self.conn.recv() if self.conn.poll(POLL_SECONDS) else None
            except (EOFError, OSError):
                LOG.error("%s: the coordinator is gone while %s", self.start, where)
                self._stop(signal.SIGTERM, where, checkpoint)
            if message is None:
                if time.monotonic() > deadline:
                    LOG.error("%s: no word from the coordinator for %g s while %s",
                              self.start, self.stall, where)
                    self._stop(signal.SIGTERM, where, checkpoint)
                continue
            deadline = time.monotonic() + self.stall
            if message[0] == "hold":
                continue
            if message[0] == "stop":
                self._stop(int(message[1]), where, checkpoint)
            return message

    def _stop(self, signum: int, where: str, checkpoint: bool):
        if checkpoint and self.sim is not None:
            self.sim.stop_here(signum, where)
        raise signals.StoppedBySignal(signum, f"{self.start}: stopped by "
                                      f"{signals.signal_name(signum)} while {where}")


def _hello(sim) -> dict:
    """Where a start begins (or resumes): its phase, step, segments and, once its
    equilibration has ended, the joint verdict it ended on."""
    eq = sim.state.get("equilibration") or {}
    hello = {"phase": sim.state["phase"], "step": int(sim.steps_done), "verdict": None,
             "segments": len(eq.get("energies", eq.get("equilibration_kinetic_energy", [])))}
    if eq.get("status"):
        hello["verdict"] = {"segments": hello["segments"], "status": eq["status"],
                            "details": {k: v for k, v in eq.items() if k.startswith("bracket_")}}
    return hello


def _side(index: int, config: dict, base_file: str, lammps_log, checkpoint_dir,
          checkpoint_seconds: float, progress_seconds: float, conn, stall: float) -> None:
    """One start of the bracket, in its own process."""

    case = side_cases(config)[index]
    logging.basicConfig(level=logging.INFO,
                        format=f"%(asctime)s %(levelname)s [{case.initial_arrangement}] %(message)s")
    case = kept_target(case, checkpoint_dir)
    signals.install()
    link = _StartLink(conn, case.initial_arrangement, stall)
    sim = None

    def judge(eq: dict, verdict, final: bool, edges: np.ndarray, total: np.ndarray):
        link.send("segment", {
            "separations": list(eq["separations"]), "profiles": [list(p) for p in eq["profiles"]],
            "heights": list(eq["mean_heights"]),
            "energies": list(eq["energies"]), "bulk": bulk_bins(edges, total),
            "own_status": verdict.status, "final": final, **link.where()})
        kind, status, details = link.await_reply(
            f"waiting for the verdict on segment {len(eq['energies'])}", checkpoint=True)
        eq.setdefault("bracket", {}).update(details)
        return dataclasses.replace(verdict, status=status)

    try:
        sim = ChuteSimulation(
            case, base_positions=load_base(base_file)["positions"],
            lammps_log=f"{lammps_log}.{case.initial_arrangement}" if lammps_log else None,
            checkpoint_dir=(str(Path(checkpoint_dir) / case.initial_arrangement)
                            if checkpoint_dir else None),
            checkpoint_seconds=checkpoint_seconds, progress_seconds=progress_seconds)
        link.sim = sim
        sim.heartbeat = link.alive
        sim.keep_at_cap = True  # an uncertified bracket can be continued past its cap
        link.send("hello", _hello(sim))
        production, equilibration = sim.execute(judge=judge, production=index == 0)
        dataset = sim.fields_dataset(production, equilibration) if index == 0 else None
        link.send("done", {"equilibration": equilibration, "fields": dataset,
                           "steps": sim.steps_done, "timestep": sim.timestep,
                           "wall_seconds": sim.state["wall_seconds"],
                           "inventory": sim.run_attributes(), "snapshot": sim.snapshot()})
        if link.await_reply("waiting for the coordinator to write the fields",
                            checkpoint=False)[0] == "discard":
            sim.discard_checkpoints()
    except signals.StoppedBySignal as stop:
        LOG.error("%s", stop)
        link.send_quietly("stopped", {"exit_status": stop.exit_status, **link.where()})
    except BaseException as error:  # the coordinator reports it and stops the other start
        link.send_quietly("error", {"message": f"{type(error).__name__}: {error}",
                                    **link.where()})
        raise
    finally:
        if sim is not None:
            sim.close()


@dataclasses.dataclass
class _Start:
    """The coordinator's view of one start."""

    index: int
    name: str
    worker: object
    conn: object
    heard: float = 0.0
    phase: str = "starting"
    step: int = 0
    hello: bool = False
    pending: dict | None = None
    result: object = None
    closed: bool = False
    stalled: bool = False
    #: when it was asked to stop (by a stop message or a signal); None: not asked
    asked_to_stop: float | None = None

    def label(self) -> str:
        return f"start {self.index} ({self.name}) in phase '{self.phase}' at step {self.step}"


class Bracket:
    """The two starts of a bracketed mixture, each in a process of its own (spawned), and
    the lockstep between them.  :meth:`run` returns when both have finished their part;
    :meth:`finish` lets them remove their checkpoints once the outputs are written.

    The joint verdict is made after the same number of segments of both starts.  Starts
    that resume out of step (one in its spin-up, the other in equilibration; different
    segment counts) are brought into step: the one ahead waits, the one behind gets
    ``evolving`` until it reaches the same count.  A verdict already reached before a stop
    (read from a start that resumed past its equilibration) answers the other start when it
    reaches that segment.  No wait is unbounded: a start that dies, reports an error or is
    silent for ``stall`` seconds ends the case with a :class:`BracketError` naming it and
    its phase (the other stops with its checkpoint); SIGTERM or SIGINT stop both starts
    within seconds, each with its checkpoint."""

    def __init__(self, config: dict, base_file: str, lammps_log=None, checkpoint_dir=None,
                 checkpoint_seconds: float = math.inf, progress_seconds: float = math.inf,
                 stall: float | None = None, target=None):
        self.config = config
        self.name = config["name"]
        self.checkpoint_dir = checkpoint_dir
        self.stall = stall_seconds() if stall is None else float(stall)
        context = multiprocessing.get_context("spawn")
        pipes = [context.Pipe() for _ in range(2)]
        self.starts = [_Start(i, arrangement, context.Process(
            target=target or _side, name=f"bracket-start-{i}", args=(
                i, config, base_file, lammps_log, checkpoint_dir, checkpoint_seconds,
                progress_seconds, pipes[i][1], self.stall)), pipes[i][0])
            for i, arrangement in enumerate(config["bracket"]["starts"])]
        self._child_ends = [p[1] for p in pipes]
        #: the joint verdict once made: (segments, status, details)
        self.record = None
        self._signal = 0
        self._stop_since = None
        self._stopped_status = None
        self._last_hold = 0.0

    # ----------------------------------------------------------------- the run
    def run(self):
        """(results, signal exit status or None); results[0] holds the first start's fields
        Dataset, both their equilibration results."""
        previous = {s: signal.signal(s, self._note_signal) for s in signals.STOP_SIGNALS}
        # the starts begin with the stop signals blocked (the mask is inherited), so that a
        # signal before they install their handlers waits for them instead of killing them
        # (signals.install unblocks); here it waits until both are started
        signal.pthread_sigmask(signal.SIG_BLOCK, signals.STOP_SIGNALS)
        try:
            for start in self.starts:
                start.worker.start()
                start.heard = time.monotonic()
            for end in self._child_ends:
                end.close()  # the starts hold their ends: an EOF here means a start is gone
            signal.pthread_sigmask(signal.SIG_UNBLOCK, signals.STOP_SIGNALS)
            while any(start.result is None for start in self.starts):
                self._poll()
            return [s.result for s in self.starts], self._stopped_status
        except BaseException as error:  # no start outlives a failed coordinator
            LOG.error("%s: %s: %s", self.name, type(error).__name__, error)
            self._abort()
            raise
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, signals.STOP_SIGNALS)
            for s, handler in previous.items():
                signal.signal(s, handler)

    def _note_signal(self, signum, _frame):
        self._signal = self._signal or signum

    def _poll(self):
        waiting = [s.conn for s in self.starts if s.result is None and not s.closed]
        for conn in wait(waiting, timeout=POLL_SECONDS):
            start = next(s for s in self.starts if s.conn is conn)
            self._read(start)
        if self._signal and self._stop_since is None:
            LOG.warning("%s: %s received: stopping both starts with their checkpoints",
                        self.name, signals.signal_name(self._signal))
            self._stop_all(self._signal, respect_faults=False)
        self._answer()
        self._check_liveness()
        self._hold()

    def _read(self, start: _Start) -> None:
        """Receive and handle one message of ``start`` (its EOF marks it closed)."""
        try:
            kind, payload = start.conn.recv()
        except (EOFError, OSError):
            start.closed = True
            return
        start.heard = time.monotonic()
        self._receive(start, kind, payload)

    def _receive(self, start: _Start, kind: str, payload):
        if isinstance(payload, dict) and "phase" in payload:
            start.phase, start.step = payload["phase"], int(payload.get("step", start.step))
        if kind == "hello":
            start.hello = True
            if payload["verdict"] is not None and self.record is None:
                verdict = payload["verdict"]
                self.record = (verdict["segments"], verdict["status"], verdict["details"])
            LOG.info("%s: %s is ready (%d segments%s)", self.name, start.label(),
                     payload["segments"], "" if payload["verdict"] is None else
                     f", equilibration ended '{payload['verdict']['status']}'")
        elif kind == "segment":
            start.pending = payload
        elif kind == "done":
            start.result = payload
        elif kind == "stopped":
            start.result = "stopped"
            self._stopped_status = self._stopped_status or payload["exit_status"]
            LOG.info("%s: %s stopped with its checkpoint", self.name, start.label())
            self._stop_all(signal.SIGTERM, respect_faults=True)
        elif kind == "error":
            raise BracketError(f"{start.label()} of {self.name} failed: {payload['message']}")

    def _stop_all(self, signum: int, respect_faults: bool):
        """Ask every start still running to stop with its checkpoint: a start waiting for
        its verdict by a ``stop`` message, a running one by ``signum``, except (when
        ``respect_faults``) one that will stop itself at a planned fault (:mod:`.faults`)."""
        if self._stop_since is None:
            self._stop_since = time.monotonic()
        for start in self.starts:
            if start.result is not None or start.closed:
                continue
            if start.pending is not None:
                self._ask_to_stop(start, signum)
            elif respect_faults and any(f.action == "stop" for f in faults.planned(
                    self.name, start.name, start.step)):
                continue  # it stops itself (or within half the grace, _check_liveness)
            else:
                self._ask_to_stop(start, signum)

    def _ask_to_stop(self, start: _Start, signum: int) -> None:
        """A stop message to a waiting start, ``signum`` to a running one (once)."""
        if start.asked_to_stop is not None:
            return
        start.asked_to_stop = time.monotonic()
        if start.pending is not None:
            self._send(start, ("stop", signum))
            start.pending = None
        elif start.worker.is_alive():
            try:
                os.kill(start.worker.pid, signum)
            except ProcessLookupError:
                pass  # it has just exited: _check_liveness reads what it left

    def _answer(self):
        """Reply to the starts whose reports are in: lockstep on the segment count."""
        if not all(s.hello or s.result is not None for s in self.starts):
            return  # a verdict recorded by a start that resumed past it is not known yet
        pending = [s for s in self.starts if s.pending is not None]
        if self._stop_since is not None:
            for start in pending:
                start.asked_to_stop = None  # asked again: it waits now
                self._ask_to_stop(start, signal.SIGTERM)
            return
        if self.record is not None:
            segments, status, details = self.record
            for start in pending:
                count = len(start.pending["separations"])
                if count > segments:
                    raise BracketError(f"{start.label()} reported segment {count} after the "
                                       f"bracket's verdict '{status}' at segment {segments}")
                self._reply(start, (status, details) if count == segments
                            else (steady_state.EVOLVING, {}))
            return
        if len(pending) < 2:
            others = [s for s in self.starts if s.pending is None and s.result is not None]
            if pending and others:
                raise BracketError(f"{others[0].label()} finished its equilibration without a "
                                   f"joint verdict while {pending[0].label()} waits for one")
            return
        counts = [len(s.pending["separations"]) for s in pending]
        if counts[0] != counts[1]:  # after a resume: the start that is behind catches up
            self._reply(pending[int(np.argmin(counts))], (steady_state.EVOLVING, {}))
            return
        status, details = decide([s.pending for s in pending], self.config["protocol"],
                                 self.config["bracket"])
        for start in pending:
            self._reply(start, (status, details))
        if status != steady_state.EVOLVING:
            self.record = (counts[0], status, details)
            LOG.info("%s: bracket verdict '%s' after %d segments: %s", self.name, status,
                     counts[0], json.dumps({k: details[k] for k in (
                         "bracket_window", "bracket_separation", "bracket_separation_z",
                         "bracket_profile_z", "bracket_profile_error", "bracket_bracketed",
                         "bracket_start_offset_z", "bracket_missing_start")
                         if k in details}, default=str))

    def _reply(self, start: _Start, verdict):
        self._send(start, ("verdict", *verdict))
        start.pending = None
        start.heard = time.monotonic()

    def _send(self, start: _Start, message):
        """Send if the start still listens (one that has gone is found by its EOF, after
        whatever it sent last has been read)."""
        try:
            start.conn.send(message)
        except (OSError, ValueError):
            pass

    def _hold(self):
        """Keep-alives to the starts that wait (so that their waits stay bounded)."""
        now = time.monotonic()
        if now - self._last_hold < min(HEARTBEAT_SECONDS, self.stall / 4):
            return
        self._last_hold = now
        for start in self.starts:
            if start.pending is not None or (start.result not in (None, "stopped")):
                self._send(start, ("hold",))

    def _check_liveness(self):
        """A start that died without a result, one silent for ``stall`` seconds, or starts
        that do not stop within :data:`STOP_GRACE_SECONDS` of a stop end the case."""
        now = time.monotonic()
        for start in self.starts:
            if start.result is not None:
                continue
            if start.closed or start.worker.exitcode is not None:
                while not start.closed and start.result is None and start.conn.poll(0):
                    self._read(start)  # what it sent before it exited
                if start.result is not None:
                    continue
                start.worker.join(timeout=5)
                raise BracketError(
                    f"{start.label()} of {self.name} ended without a result (exit code "
                    f"{start.worker.exitcode}); its last committed checkpoint is kept and the "
                    "same command resumes from it")
            limit = self.stall if start.hello else max(self.stall, STARTUP_SECONDS)
            if start.asked_to_stop is not None:
                continue  # it has the stop grace below
            if start.pending is None and now - start.heard > limit:
                start.stalled = True
                raise BracketError(
                    f"{start.label()} of {self.name} sent nothing for {now - start.heard:.0f} s "
                    f"(limit {limit:g} s): stalled; it is killed, the other start stops "
                    "with its checkpoint")
        if self._stop_since is not None and now - self._stop_since > STOP_GRACE_SECONDS / 2:
            for start in self.starts:  # a planned fault that is not coming soon
                if start.result is None and not start.closed:
                    self._ask_to_stop(start, signal.SIGTERM)
        if self._stop_since is not None and now - self._stop_since > STOP_GRACE_SECONDS:
            late = [s.label() for s in self.starts if s.result is None]
            raise BracketError(f"{', '.join(late)} of {self.name} did not stop within "
                               f"{STOP_GRACE_SECONDS:g} s of the stop")

    def _abort(self):
        """After an error: kill a stalled start, stop the others with their checkpoints,
        and wait for them (at most :data:`STOP_GRACE_SECONDS`, then SIGKILL)."""
        for start in self.starts:
            if not start.worker.is_alive():
                continue
            if start.stalled:
                start.worker.kill()
            else:
                self._ask_to_stop(start, signal.SIGTERM)
        self._join_all()

    def _join_all(self) -> None:
        """Wait for every start, :data:`STOP_GRACE_SECONDS` for all of them together, then
        SIGKILL the ones still alive."""
        deadline = time.monotonic() + STOP_GRACE_SECONDS
        for start in self.starts:
            start.worker.join(timeout=max(0.0, deadline - time.monotonic()))
            if start.worker.is_alive():
                start.worker.kill()
                start.worker.join(timeout=5)

    @contextlib.contextmanager
    def keep_alive(self):
        """A context in which a thread keeps the finished starts waiting (their keep-alives)
        while the coordinator writes the outputs."""
        done = threading.Event()

        def hold():
            while not done.wait(min(HEARTBEAT_SECONDS, self.stall / 4)):
                for start in self.starts:
                    if isinstance(start.result, dict):
                        self._send(start, ("hold",))

        thread = threading.Thread(target=hold, name="bracket-keep-alive", daemon=True)
        thread.start()
        try:
            yield
        finally:
            done.set()
            thread.join()

    def finish(self, discard: bool = True) -> None:
        """Let the starts remove (or keep) their checkpoints, and wait for them (at most
        :data:`STOP_GRACE_SECONDS` together, then SIGKILL)."""
        for start in self.starts:
            if isinstance(start.result, dict):
                self._send(start, ("discard" if discard else "keep",))
        self._join_all()
        if discard and self.checkpoint_dir:  # what a start could not remove itself
            for start in self.starts:
                folder = Path(self.checkpoint_dir) / start.name
                shutil.rmtree(folder, ignore_errors=True)
                restore_continuation(folder)  # the state at the cap of an uncertified one


#: the inventory attributes of a start's run (:func:`analysis.dem.inventory.attributes`)
INVENTORY_KEYS = ("inventory_light_particles", "inventory_heavy_particles",
                  "inventory_heavy_mass", "inventory_base_particles", "inventory_checks")


def start_inventories(results: list[dict], config: dict) -> dict:
    """Each start's inventory as attributes (``<key>_<start>``); both starts must hold the
    same, configured species (:class:`analysis.dem.inventory.InventoryError` otherwise)."""
    attrs, held = {}, []
    for start, result in zip(config["bracket"]["starts"], results):
        run = result["inventory"]
        attrs.update({f"{key}_{start}": run[key] for key in INVENTORY_KEYS})
        held.append(tuple(run[key] for key in INVENTORY_KEYS[:3]))
    case = chute_case(config)
    n_flow = int(results[0]["inventory"]["n_flowing_particles"])
    want = inventory.expected(case, int(results[0]["inventory"]["n_base_particles"]), n_flow)
    configured = (want.light, want.heavy, want.heavy_mass)
    for start, have in zip(config["bracket"]["starts"], held):
        if have[:2] != configured[:2] or not math.isclose(have[2], configured[2]):
            raise inventory.InventoryError(
                f"{config['name']}: start {start} ended with {have[0]} light and {have[1]} "
                f"heavy particles of mass {have[2]:g}, configured {configured[0]}, "
                f"{configured[1]} of mass {configured[2]:g}")
    return attrs


def bracket_dataset(results: list[dict], config: dict):
    """The first start's fields with both starts' equilibration histories (``start``
    dimension) and the bracket's verdict."""

    ds = results[0]["fields"]
    starts = list(config["bracket"]["starts"])
    histories = [r["equilibration"] for r in results]
    n_segments = max(len(h.get("equilibration_separation", [])) for h in histories)
    n_bins = ds.sizes["y"]

    def padded(key, shape):
        out = np.full((2, *shape), np.nan)
        for i, h in enumerate(histories):
            values = np.asarray(h.get(key, []), dtype=float)
            if values.size:
                values = values[:, :n_bins] if values.ndim == 2 else values
                out[(i, *(slice(0, n) for n in values.shape))] = values
        return out

    segment_time = float(histories[0]["equilibration_segment_time"])
    ds = ds.assign_coords(start=("start", starts), bracket_segment_time=(
        "bracket_segment", (np.arange(n_segments) + 1) * segment_time))
    for name, key in (("bracket_kinetic_energy", "equilibration_kinetic_energy"),
                      ("bracket_separation", "equilibration_separation"),
                      ("bracket_mean_height", "equilibration_mean_height")):
        ds[name] = (("start", "bracket_segment"), padded(key, (n_segments,)))
    ds["bracket_heavy_fraction"] = (("start", "bracket_segment", "y"), padded(
        "equilibration_heavy_fraction", (n_segments, n_bins)))
    first = histories[0]
    attrs = {"certification": "bracket",
             "bracket_starts": ", ".join(starts),
             "production_start": starts[0],
             "bracket_shift": float(config["bracket"]["shift"]),
             **({"bracket_shift_above": float(config["bracket"]["shift_above"])}
                if config["bracket"].get("shift_above") is not None else {}),
             "bracket_precision": float(config["bracket"]["precision"]),
             "bracket_separation_precision": float(config["bracket"]["separation_precision"]),
             "simulated_time_to_verdict": float(config["protocol"]["spinup_time"]
                                                + first["equilibration_time"]),
             "wall_seconds_partner": float(results[1]["wall_seconds"])}
    attrs.update(start_inventories(results, config))
    for start, result in zip(starts, results):  # where each start was placed
        attrs.update({f"{key}_{start}": value for key, value in result["inventory"].items()
                      if key.startswith("assignment_")})
    if any(s in targeted.TARGETED_ARRANGEMENTS for s in starts):
        attrs.update({f"bracket_{k}": v for k, v in estimate_of(config).attributes().items()})
        attrs["bracket_target_offset"] = target_offset(config["bracket"])
    attrs["bracket_rule"] = bracket_rule(config["bracket"])
    for key, value in first.items():
        if key.startswith("bracket_"):
            attrs[key] = (np.asarray(value, dtype=float) if isinstance(value, (list, tuple))
                          else int(value) if isinstance(value, bool) else value)
    ds.attrs.update(attrs)
    if all(r.get("snapshot") is not None for r in results):  # each start's final layer
        ds = ds.merge(snapshot_dataset([r["snapshot"] for r in results], starts),
                      combine_attrs="override")
    return describe(ds)
