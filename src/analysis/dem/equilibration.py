"""The equilibration phase of a chute-flow case (§2, step 3): segments until steady.

The layer runs in segments of ``segment_time``; after each, the segment's mean kinetic
energy per particle and, for a mixture, its heavy-fraction profile f(y), its separation
Δy = ȳ_L - ȳ_H and its mean height are recorded (:file:`equilibration_averaging.lmp`,
:file:`equilibration_species.lmp`).  :func:`analysis.fields.steady_state.assess` then decides
(steady, jammed, accelerating, not converged, or evolving), or a bracket's ``judge``
(:mod:`.bracket`) does; the history and the verdict go to ``state["equilibration"]``, which
a checkpoint stores at the start of every segment.
"""

from __future__ import annotations

import logging

import numpy as np

from analysis.dem import extract
from analysis.dem.case import equilibration_segments, segment_steps
from analysis.dem.fragments import render
from analysis.dem.progress import ProgressReporter
from analysis.fields import steady_state
from analysis.fields.ordering import ordering_record

LOG = logging.getLogger(__name__)
#: the steady-state test's numbers stored with the fields (``steady_state_<key>``)
STEADY_STATE_KEYS = ("energy_change", "energy_noise", "profile_change", "profile_noise",
                     "separation_change", "separation_noise")
#: LAMMPS fixes and compute of the segment averaging (removed when the phase ends)
SEGMENT_FIXES = ("seg_ke", "seg_heavy", "seg_all")


def ordering_history(records: list | None, phase: str) -> dict:
    """``<phase>_layering_amplitude`` and ``<phase>_bond_order`` arrays of a list of
    ordering records (:func:`analysis.fields.ordering.ordering_record`); none without one."""
    if not records:
        return {}
    return {f"{phase}_layering_amplitude": np.array([r["layering_amplitude"] for r in records]),
            f"{phase}_bond_order": np.array([r["bond_order"] for r in records])}


class EquilibrationPhase:
    """The equilibration phase of :class:`analysis.dem.chute.ChuteSimulation` (a mixin)."""

    def equilibrate(self, judge=None) -> dict:
        """Run segments until steady (or flagged); the verdict goes to state['equilibration'].

        ``judge(history, verdict, final, edges, total_density)``, when given, is called
        after every segment with the history so far (``energies``, ``profiles``,
        ``separations``), this run's own verdict (:func:`steady_state.assess`, or evolving
        before the first test) and the segment's total number density per bin, and returns
        the verdict that counts (the bracket of :mod:`.bracket`); the run ends on any
        status but ``evolving``."""
        eq = self.state.get("equilibration")
        if eq and eq.get("status"):  # finished before a checkpoint
            return eq
        seg_steps, every = segment_steps(self.case.protocol, self.timestep)
        edges = self.bin_edges()
        eq = self._start_equilibration(eq, edges, seg_steps, every)
        min_segments, max_segments = equilibration_segments(self.case.protocol)
        reporter = ProgressReporter(f"{self.case.name} equilibration (max)",
                                    max_segments * seg_steps, self.timestep,
                                    self.progress_seconds)
        reporter.advance(len(eq["energies"]) * seg_steps)
        verdict = steady_state.SteadyStateVerdict(steady_state.EVOLVING)
        done = len(eq["energies"])
        if judge is not None and (eq.get("judged", done) < done or done >= max_segments > 0):
            # stopped while the verdict on its last segment was pending, or resumed at (or
            # past) its cap from the checkpoint kept there: ask again first
            verdict = self._judged_verdict(eq, judge, done - 1, min_segments, max_segments,
                                           edges, np.asarray(eq["last_total_density"]))
            if verdict.status != steady_state.EVOLVING:
                return self._end_at(eq, verdict, seg_steps, max_segments)
        for segment in range(done, max_segments):
            self._safe_point()
            total = self._run_segment(eq, edges, seg_steps, reporter)
            if judge is not None:
                eq["last_total_density"] = total
                verdict = self._judged_verdict(eq, judge, segment, min_segments, max_segments,
                                               edges, total)
                if verdict.status != steady_state.EVOLVING:
                    break
                continue
            final = segment == max_segments - 1
            if segment + 1 >= min_segments or final:
                verdict = self._own_verdict(eq, final)
            if verdict.status in (steady_state.STEADY, steady_state.JAMMED):
                break
        return self._end_at(eq, verdict, seg_steps, max_segments)

    def _end_at(self, eq: dict, verdict, seg_steps: int, max_segments: int):
        """End the equilibration with ``verdict``; at (or past) the cap without a verdict
        first keep the checkpoint there — also when the run resumed past its cap (a cap
        lowered by ``end_equilibration``), which asks for the verdict before any segment."""
        if (self.keep_at_cap and len(eq["energies"]) >= max_segments
                and verdict.status not in (steady_state.STEADY, steady_state.JAMMED)):
            self._keep_continuation()
        return self._end_equilibration(eq, verdict, seg_steps)

    def _keep_continuation(self) -> None:
        """At the cap without a verdict: commit a checkpoint of the state after the last
        segment (its history, no verdict yet) and keep a copy of it
        (:meth:`analysis.dem.checkpoint.Checkpointer.keep_continuation`), from which the
        case continues past its cap once the cap is raised (``extend_equilibration``)."""
        if self.checkpoints is None:
            return
        self._save_checkpoint(force=True)
        kept = self.checkpoints.keep_continuation()
        LOG.info("%s: at its equilibration cap without a verdict; its checkpoint there is "
                 "kept (%s) for a continuation past the cap", self.case.name, kept)

    def _judged_verdict(self, eq: dict, judge, segment: int, min_segments: int,
                        max_segments: int, edges, total):
        """The ``judge``'s verdict on segment ``segment`` (0-based) just run; ``eq['judged']``
        counts the segments that have one, so that a run stopped while waiting for it asks
        again on resuming instead of skipping a test."""
        final = segment >= max_segments - 1
        verdict = steady_state.SteadyStateVerdict(steady_state.EVOLVING)
        if segment + 1 >= min_segments or final:
            verdict = self._own_verdict(eq, final)
        verdict = judge(eq, verdict, final, edges, total)
        eq["judged"] = segment + 1
        return verdict

    def _start_equilibration(self, eq: dict | None, edges, seg_steps: int, every: int) -> dict:
        """The history (new, or the one a resumed run continues) and the segment averaging."""
        if not eq:  # fresh start (a resumed run continues its segment history)
            self.lmp.command("reset_timestep 0")
            eq = {"energies": [], "profiles": [], "start_step": self.steps_done, "judged": 0}
            self.state["equilibration"] = eq
        averaging = dict(every=every, repeat=seg_steps // every, segment_steps=seg_steps)
        self.lmp.commands_string(render("equilibration_averaging", bin_width=self.case.bin_width,
                                        y_bins_top=float(edges[-1]), **averaging))
        if self.mixture:
            self.lmp.commands_string(render("equilibration_species", **averaging))
        self.run(0)
        eq.setdefault("separations", [])
        eq.setdefault("mean_heights", [])
        return eq

    def _run_segment(self, eq: dict, edges, seg_steps: int, reporter) -> np.ndarray:
        """One segment and its record; returns its total number density per bin (NaN for
        a one-species layer, whose segments record no profile)."""
        self.run(seg_steps, pre=False)
        reporter.advance(seg_steps)
        self.check_health("during equilibration")
        eq["energies"].append(extract.fix_scalar(self.lmp, "seg_ke") / self.n_flow)
        self._record_ordering(eq.setdefault("ordering", []))
        n_bins = len(edges) - 1
        if not self.mixture:
            return np.full(n_bins, np.nan)
        centres = 0.5 * (edges[:-1] + edges[1:])
        heavy = extract.chunk_array(self.lmp, "seg_heavy", n_bins, 3)[:, 2]
        flowing = extract.chunk_array(self.lmp, "seg_all", n_bins, 4)
        total = flowing[:, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            eq["profiles"].append(np.where(total > 0, heavy / total, np.nan))
        # v_x(y) and the number density of each segment (the correlated errors of the
        # production's v_x, shear rate and φ); a run resumed from a checkpoint written before
        # they were recorded starts their series at its resumption
        eq.setdefault("velocity_profiles", []).append(np.where(total > 0, flowing[:, 3], np.nan))
        eq.setdefault("density_profiles", []).append(np.asarray(total, dtype=float))
        eq["separations"].append(float(steady_state.separation(centres, heavy, total)))
        eq["mean_heights"].append(float(np.nansum(total * centres) / np.nansum(total)))
        return total

    def _record_ordering(self, records: list) -> None:
        """Append the ordering measures of the current state (:mod:`analysis.fields.ordering`):
        a layer that orders into planes is flagged when it does, not only at the end.  A
        tracer case records it too: its runs follow each other in one long trajectory from
        the base flow's steady state, which a small box can leave (analysis.fits.tracer_flow)."""
        x = extract.gather(self.lmp, "x", count=3)
        types = extract.gather(self.lmp, "type", integer=True)
        record = ordering_record(x[types != 3], self.case.length_x, self.case.length_z)
        records.append({"layering_amplitude": record["layering_amplitude"],
                        "bond_order": record["bond_order"]})

    def _own_verdict(self, eq: dict, final: bool):
        """This run's own steady-state test (:func:`steady_state.assess`) of its history."""
        p, mixture = self.case.protocol, self.mixture
        return steady_state.assess(
            eq["energies"], eq["profiles"] if mixture else None, window=p.steady_window,
            energy_tolerance=p.energy_tolerance, profile_tolerance=p.profile_tolerance,
            jam_energy=p.jam_energy, final=final,
            separation=eq["separations"] if mixture else None,
            separation_tolerance=p.separation_tolerance)

    def _end_equilibration(self, eq: dict, verdict, seg_steps: int) -> dict:
        """Remove the segment averaging; the phase's result, also in state['equilibration']."""
        for fix_id in SEGMENT_FIXES:
            if self._has_fix(fix_id):
                self.lmp.command(f"unfix {fix_id}")
        self.lmp.command("uncompute seg_bins")
        energies = eq["energies"]
        equilibration_time = (self.steps_done - eq["start_step"]) * self.timestep
        LOG.info("%s: equilibration ended '%s' after %.1f (d/g)^0.5 (KE/N = %.4g)",
                 self.case.name, verdict.status, equilibration_time, energies[-1])
        steady = verdict.status == steady_state.STEADY
        result = {
            "status": verdict.status,
            "steady_state_status": verdict.status,
            "steady_state_time": equilibration_time if steady else float("nan"),
            "equilibration_time": equilibration_time,
            "equilibration_segment_time": seg_steps * self.timestep,
            "equilibration_kinetic_energy": np.asarray(energies),
            **({"equilibration_heavy_fraction": np.asarray(eq["profiles"], dtype=float),
                "equilibration_velocity_x": np.asarray(eq.get("velocity_profiles", []), dtype=float),
                "equilibration_number_density": np.asarray(eq.get("density_profiles", []), dtype=float),
                "equilibration_separation": np.asarray(eq["separations"], dtype=float),
                "equilibration_mean_height": np.asarray(eq["mean_heights"], dtype=float)}
               if self.mixture else {}),
            **ordering_history(eq.get("ordering"), "equilibration"),
            **{f"steady_state_{k}": getattr(verdict, k) for k in STEADY_STATE_KEYS},
            **eq.get("bracket", {}),
        }
        self.state["equilibration"] = result
        return result
