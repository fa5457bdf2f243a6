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
  ``steady``; else the first start's own flag (``accelerating``, ``not_converged``).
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
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import multiprocessing
import os
import signal
from multiprocessing.connection import wait
from pathlib import Path

import numpy as np

from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.variables import describe
from analysis.dem import signals
from analysis.dem.base import load_base
from analysis.dem.case import chute_case, start_shift
from analysis.dem.chute import ChuteSimulation
from analysis.fields import steady_state
from analysis.fields.bulk_region import RUN_CONTROL_EXCLUSION
from analysis.fields.bulk_region import bulk_bins as bulk_region_bins
from analysis.fields.correlation import pooled_inefficiency

LOG = logging.getLogger(__name__)

def side_cases(config: dict):
    """The two :class:`ChuteCase` of a bracketed mixture configuration."""

    bracket = config["bracket"]
    cases = []
    for start in bracket["starts"]:
        case = chute_case(config)
        cases.append(dataclasses.replace(case, initial_arrangement=start,
                                         warm_start_shift=start_shift(bracket, start)))
    return cases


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


def decide(reports: list[dict], protocol, bracket: dict) -> tuple[str, dict]:
    """The joint verdict after the same number of segments of both starts."""
    n = len(reports[0]["separations"])
    if any(r["own_status"] == steady_state.JAMMED for r in reports):
        return steady_state.JAMMED, {}
    final = any(r["final"] for r in reports)
    first_test = math.ceil(protocol["min_equilibration_time"] / protocol["segment_time"])
    if n < max(first_test, protocol["steady_window"]) and not final:
        return steady_state.EVOLVING, {}
    bulk = reports[0]["bulk"] & reports[1]["bulk"]
    profiles = [np.asarray(r["profiles"], dtype=float)[:, bulk] for r in reports]
    window = min(n, max(noise_window(p, protocol["steady_window"], bracket["precision"])
                        for p in profiles))
    verdict = steady_state.certify_bracket(
        profiles[0], reports[0]["separations"], profiles[1], reports[1]["separations"],
        window=window, precision=bracket["precision"],
        separation_precision=bracket["separation_precision"],
        heights_a=reports[0].get("heights"), heights_b=reports[1].get("heights"),
        inefficiency=pooled_inefficiency([r["separations"] for r in reports]))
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


def _side(index: int, config: dict, base_file: str, lammps_log, checkpoint_dir,
          checkpoint_seconds: float, progress_seconds: float, conn) -> None:
    """One start of the bracket, in its own process."""

    case = side_cases(config)[index]
    logging.basicConfig(level=logging.INFO,
                        format=f"%(asctime)s %(levelname)s [{case.initial_arrangement}] %(message)s")
    signals.install()
    sim = ChuteSimulation(
        case, base_positions=load_base(base_file)["positions"],
        lammps_log=f"{lammps_log}.{case.initial_arrangement}" if lammps_log else None,
        checkpoint_dir=(str(Path(checkpoint_dir) / case.initial_arrangement)
                        if checkpoint_dir else None),
        checkpoint_seconds=checkpoint_seconds, progress_seconds=progress_seconds)

    def judge(eq: dict, verdict, final: bool, edges: np.ndarray, total: np.ndarray):
        conn.send(("segment", {
            "separations": list(eq["separations"]), "profiles": [list(p) for p in eq["profiles"]],
            "heights": list(eq["mean_heights"]),
            "energies": list(eq["energies"]), "bulk": bulk_bins(edges, total),
            "own_status": verdict.status, "final": final}))
        kind, status, details = conn.recv()
        eq.setdefault("bracket", {}).update(details)
        return dataclasses.replace(verdict, status=status)

    try:
        production, equilibration = sim.execute(judge=judge, production=index == 0)
        dataset = sim.fields_dataset(production, equilibration) if index == 0 else None
        conn.send(("done", {"equilibration": equilibration, "fields": dataset,
                            "steps": sim.steps_done, "timestep": sim.timestep,
                            "wall_seconds": sim.state["wall_seconds"]}))
        if conn.recv()[0] == "discard":
            sim.discard_checkpoints()
    except signals.StoppedBySignal as stop:
        LOG.error("%s", stop)
        conn.send(("stopped", stop.exit_status))
    except BaseException as error:  # the coordinator reports it and stops the other start
        conn.send(("error", f"{type(error).__name__}: {error}"))
        raise
    finally:
        sim.close()


class BracketError(RuntimeError):
    """One start of a bracket failed; the other was stopped."""


class Bracket:
    """The two starts of a bracketed mixture, each in a process of its own (spawned), and
    the lockstep between them.  :meth:`run` returns when both have finished their part;
    :meth:`finish` lets them remove their checkpoints once the outputs are written."""

    def __init__(self, config: dict, base_file: str, lammps_log=None, checkpoint_dir=None,
                 checkpoint_seconds: float = math.inf, progress_seconds: float = math.inf):
        self.config = config
        context = multiprocessing.get_context("spawn")
        pipes = [context.Pipe() for _ in range(2)]
        self.conns = [p[0] for p in pipes]
        self.workers = [context.Process(target=_side, name=f"bracket-start-{i}", args=(
            i, config, base_file, lammps_log, checkpoint_dir, checkpoint_seconds,
            progress_seconds, pipes[i][1])) for i in range(2)]

    def run(self):
        """(results, signal exit status or None); results[0] holds the first start's fields
        Dataset, both their equilibration results."""
        name = self.config["name"]
        previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGTERM, signal.SIGINT)}
        for worker in self.workers:
            worker.start()
        for s in previous:  # a signal to this process only reaches the starts too
            signal.signal(s, lambda signum, _frame: self._forward(signum))
        reports, results, stopped = [None, None], [None, None], None
        failed = False
        try:
            while any(r is None for r in results):
                waiting = [c for i, c in enumerate(self.conns) if results[i] is None]
                for conn in wait(waiting):
                    i = self.conns.index(conn)
                    try:
                        kind, payload = conn.recv()
                    except EOFError:
                        failed = True
                        raise BracketError(f"start {i} of {name} ended without a result (exit "
                                           f"code {self.workers[i].exitcode})") from None
                    if kind == "error":
                        failed = True
                        raise BracketError(f"start {i} of {name} failed: {payload}")
                    if kind in ("stopped", "done"):
                        results[i] = payload if kind == "done" else "stopped"
                        if kind == "stopped":
                            stopped = payload
                            self._release(1 - i, reports)
                        continue
                    reports[i] = payload
                    self._answer(reports)
            return results, stopped
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
            for worker in self.workers:
                if failed and worker.is_alive():
                    worker.terminate()
                if stopped is not None:
                    worker.join(timeout=60)

    def _forward(self, signum):
        for worker in self.workers:
            if worker.is_alive():
                os.kill(worker.pid, signum)

    def _release(self, other: int, reports):
        """The other start must stop too: signal it, and free it if it waits for a verdict."""
        if self.workers[other].is_alive():
            os.kill(self.workers[other].pid, signal.SIGTERM)
        if reports[other] is not None:
            self.conns[other].send(("verdict", steady_state.EVOLVING, {}))
            reports[other] = None

    def _answer(self, reports):
        """Reply to the starts whose reports are in: lockstep on the segment count."""
        counts = [None if r is None else len(r["separations"]) for r in reports]
        if None in counts:
            return
        if counts[0] != counts[1]:  # after a resume: the start that is behind catches up
            behind = int(np.argmin(counts))
            self.conns[behind].send(("verdict", steady_state.EVOLVING, {}))
            reports[behind] = None
            return
        status, details = decide(reports, self.config["protocol"], self.config["bracket"])
        for i, conn in enumerate(self.conns):
            conn.send(("verdict", status, details))
            reports[i] = None
        if status != steady_state.EVOLVING:
            LOG.info("%s: bracket verdict '%s' after %d segments: %s", self.config["name"],
                     status, counts[0], json.dumps({k: details[k] for k in (
                         "bracket_window", "bracket_separation", "bracket_separation_z",
                         "bracket_profile_z", "bracket_profile_error", "bracket_bracketed")
                         if k in details}, default=str))

    def finish(self, discard: bool = True) -> None:
        """Let the starts remove (or keep) their checkpoints, and wait for them."""
        for worker, conn in zip(self.workers, self.conns):
            try:
                conn.send(("discard" if discard else "keep",))
            except (BrokenPipeError, OSError):
                pass
            worker.join(timeout=120)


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
    for key, value in first.items():
        if key.startswith("bracket_"):
            attrs[key] = (np.asarray(value, dtype=float) if isinstance(value, (list, tuple))
                          else int(value) if isinstance(value, bool) else value)
    ds.attrs.update(attrs)
    return describe(ds)
