"""The driver of one chute-flow case (§2): LAMMPS through its Python module, phase by phase.

Protocol (Tripathi & Khakhar 2013, §2):

1. A new layer (:mod:`.layer`) on the frozen rough base (:mod:`.base`), or, for a tracer
   case, the steady state of the base flow at the same θ read from its restart file.
2. Spin-up at θ = 30° (``spinup_time``), then gravity is turned to θ.
3. Equilibration in segments until :func:`analysis.steady_state.assess` (or a bracket's
   ``judge``, :mod:`.bracket`) finds the kinetic energy and the heavy-fraction profile
   steady, or flags the flow jammed / accelerating / not converged within
   ``max_equilibration_time``; the verdict is stored with the fields.
4. Production: ``n_blocks`` blocks; LAMMPS' fix ave/chunk gives block means of number
   densities, velocities and stresses per bin; Python samples per-atom arrays every
   ``sample_interval`` for the y mean square displacement by starting bin, the granular
   temperature and the normal/tangential split of contact forces.  A tracer case runs the
   tracer protocol (:mod:`.tracers`) in each block.

The case and its step counts are defined in :mod:`.case`, the LAMMPS input in the fragments
of ``lammps_inputs/`` (:mod:`.fragments`), the chunked, resumable runs in :mod:`.resumable`,
the guards in :mod:`.guards` and the fields file in :mod:`.output`.  The time step is
``timestep_fraction`` × t_c of the lightest pair (never typed in).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .. import steady_state
from ..bulk_region import RUN_CONTROL_EXCLUSION, bulk_bins
from ..contact import PARTICLE_VOLUME
from ..fields import ContactForceAccumulator, FluctuationAccumulator
from ..msd import MSDByStartingBin
from . import extract, layer, output, tracers
from .case import (ChuteCase, equilibration_segments, production_plan, profile_bin_edges,
                   segment_steps)
from .checkpoint import case_fingerprint
from .fragments import render
from .guards import check_kinetic_energy, check_overlap, check_positions, check_timestep
from .lammps_loader import mpi_communicator, new_lammps
from .progress import ProgressReporter
from .resumable import ResumableRun

LOG = logging.getLogger(__name__)
STEADY_STATE_KEYS = ("energy_change", "energy_noise", "profile_change", "profile_noise",
                     "separation_change", "separation_noise")
#: neighbour-list skin (d): a tenth of a diameter is ample for the small displacements of a
#: dense flow between list rebuilds (checked every step)
NEIGHBOUR_SKIN = 0.2
#: LAMMPS' own thermo output every this many steps (the driver logs its own progress)
THERMO_EVERY = 10000
#: health checks during the spin-up this many times (the phase has no sampling of its own)
SPINUP_CHECKS = 20
#: columns of the production fix ave/chunk arrays (chute_averaging.lmp: coordinate, count,
#: then the values in order)
BLOCK_COLUMNS = {"avg_all": 6, "avg_heavy": 4, "avg_light": 4, "avg_stress": 6}


class ChuteSimulation(ResumableRun):
    """Drives one case; every MPI rank runs the same Python, rank 0 writes files.

    With ``checkpoint_dir`` the run writes a LAMMPS restart file (contact history included)
    and the state of the Python-side averaging at the end of the spin-up, of every
    equilibration segment and of every production block (at most every
    ``checkpoint_seconds`` of wall time); a new ``ChuteSimulation`` on the same directory
    resumes from the latest checkpoint instead of starting over.  On SIGTERM/SIGINT (with
    :func:`signals.install`) it stops at the next chunk boundary of its run, commits the
    checkpoint of the spin-up step or of the start of the segment or block it is in, and
    raises :class:`signals.StoppedBySignal` (see :class:`.resumable.ResumableRun`).
    """

    def __init__(self, case: ChuteCase, base_positions: np.ndarray | None = None,
                 restart_file: str | None = None, lammps_log: str | None = None,
                 checkpoint_dir: str | None = None, checkpoint_seconds: float = math.inf,
                 progress_seconds: float = math.inf):
        if (base_positions is None) == (restart_file is None):
            raise ValueError("give either base_positions (new layer) or restart_file (tracer)")
        check_timestep(case.contact, case.masses)
        self.case = case
        rng = np.random.default_rng(case.seed)
        comm = mpi_communicator()
        self.rank = 0 if comm is None else comm.Get_rank()
        lmp = new_lammps(log_file=lammps_log, comm=comm)
        self.timestep = case.timestep
        super().__init__(case.name, lmp, comm, rng, checkpoint_dir, case_fingerprint(case),
                         checkpoint_seconds)
        self.progress_seconds = progress_seconds
        saved = self.load_checkpoint()
        if saved is not None:
            self.layer = layer.read_layer(self.lmp, self.checkpoints.restart_path(saved["generation"]))
            LOG.info("%s: resuming from checkpoint %d in phase '%s' at step %d", case.name,
                     saved["generation"], saved["phase"], self.steps_done)
        else:
            self.state = {"phase": "spinup", "resumes": 0, "wall_seconds": 0.0,
                          "equilibration": None, "production": None}
            if restart_file is None:
                self.layer = layer.build_new_layer(self.lmp, case,
                                                   np.asarray(base_positions, dtype=float),
                                                   self.rng)
            else:
                self.layer = layer.read_layer(self.lmp, restart_file)
                self.state["phase"] = "production"
        self._define_protocol()

    @property
    def n_base(self) -> int:
        return self.layer.n_base

    @property
    def n_flow(self) -> int:
        return self.layer.n_flow

    @property
    def n_heavy(self) -> int:
        return self.layer.n_heavy

    @property
    def mixture(self) -> bool:
        return 0 < self.n_heavy < self.n_flow

    # ----------------------------------------------------------------- set-up
    def _define_protocol(self):
        # After read_restart the pair style must be specified again (the restored one makes
        # no ghost atoms); LAMMPS then re-assigns the stored contact history to the new
        # pair style ("All restart file global fix info was re-assigned").
        self.lmp.commands_string(render("contact_model", **self.case.contact.lammps_variables()))
        self.lmp.commands_string(render("chute_protocol", skin=NEIGHBOUR_SKIN,
                                        timestep=self.timestep, thermo_every=THERMO_EVERY))
        self.lmp.commands_string(render("contact_forces"))

    def set_inclination(self, theta_deg: float):
        """Gravity at inclination ``theta_deg`` (:file:`gravity.lmp`)."""
        theta = math.radians(theta_deg)
        if self._has_fix("gravity"):
            self.lmp.command("unfix gravity")
        self.lmp.commands_string(render("gravity", g_x=math.sin(theta), g_y=-math.cos(theta)))

    def assign_heavy_by_height(self):
        """Flowing warm start: the heavy masses after the light-only spin-up
        (:func:`.layer.assign_heavy_by_height`)."""
        layer.assign_heavy_by_height(self.lmp, self.case, self.n_heavy, self.rng)
        self.run(0)
        LOG.info("%s: heavy masses assigned to %d particles after the light-only spin-up "
                 "(predicted f(y), shifted %+g d)", self.case.name, self.n_heavy,
                 -self.case.profile_shift)

    def _has_fix(self, fix_id: str) -> bool:
        return any(f == fix_id for f in self.lmp.available_ids("fix"))

    # ----------------------------------------------------------------- data access
    def kinetic_energy_per_particle(self) -> float:
        return extract.global_scalar(self.lmp, "kinetic") / self.n_flow

    def contact_force_split(self):
        """Per-atom (by ID) y contact force: normal and tangential parts, all ranks.

        Also records the largest overlap of the current contacts in ``self.max_overlap``.
        """
        normal, tangential, self.max_overlap = extract.contact_force_split(
            self.lmp, self.comm, self.n_base + self.n_flow)
        return normal, tangential

    def check_health(self, where: str, positions: np.ndarray | None = None,
                     overlap_known: bool = False) -> None:
        """Stop with :class:`.guards.SimulationError` on NaN/inf positions, overlaps above
        5 % of d or an exploding kinetic energy (:mod:`.guards`)."""
        x = extract.gather(self.lmp, "x", count=3) if positions is None else positions
        check_positions(self.case.name, where, self.steps_done, x)
        if not overlap_known:
            self.contact_force_split()
        check_overlap(self.case.name, where, self.steps_done, self.max_overlap)
        check_kinetic_energy(self.case.name, where, self.steps_done,
                             self.kinetic_energy_per_particle())

    def bin_edges(self) -> np.ndarray:
        return profile_bin_edges(self.case)

    def production_plan(self) -> dict:
        return production_plan(self.case, self.timestep)

    # ----------------------------------------------------------------- phases
    def execute(self, judge=None, production: bool = True) -> tuple[dict | None, dict]:
        """Run every remaining phase; return (production, equilibration) results.

        ``judge`` (see :meth:`equilibrate`) decides on the equilibration; without
        ``production`` the run ends with the equilibration (production is then None)."""
        if self.state["phase"] == "spinup":
            self.spin_up()
            if self.case.flowing_start:
                self.assign_heavy_by_height()
            self.state["phase"] = "equilibration"
            self._save_checkpoint(force=True)
        if self.state["phase"] == "equilibration":
            self.set_inclination(self.case.theta_deg)
            self.equilibrate(judge)
            self.state["phase"] = "production"
            self.state["production"] = None
            self._save_checkpoint(force=True)
        if not production:
            return None, self.state["equilibration"] or {}
        self.set_inclination(self.case.theta_deg)
        return self.produce(), self.state["equilibration"] or {}

    def spin_up(self):
        p = self.case.protocol
        self.set_inclination(p.spinup_theta_deg)
        steps = int(round(p.spinup_time / self.timestep))
        LOG.info("%s: spin-up at %.1f deg for %d steps", self.case.name, p.spinup_theta_deg, steps)
        reporter = ProgressReporter(f"{self.case.name} spin-up", steps, self.timestep,
                                    self.progress_seconds)
        chunk = max(1, steps // SPINUP_CHECKS)
        done = self.steps_done  # the spin-up is the first phase: > 0 only when resumed
        reporter.advance(done)
        self._resume_anywhere = True  # no averaging in flight: a stop saves where it is
        try:
            while done < steps:
                n = min(chunk - done % chunk, steps - done)
                self.run(n)
                done += n
                reporter.advance(n)
                self.check_health("during the spin-up")
        finally:
            self._resume_anywhere = False
        self.set_inclination(self.case.theta_deg)

    def equilibrate(self, judge=None) -> dict:
        """Run segments until steady (or flagged); the verdict goes to state['equilibration'].

        ``judge(history, verdict, final, edges, total_density)``, when given, is called
        after every segment with the history so far (``energies``, ``profiles``,
        ``separations``), this run's own verdict (:func:`steady_state.assess`, or evolving
        before the first test) and the segment's total number density per bin, and returns
        the verdict that counts (the bracket of :mod:`.bracket`); the run ends on any
        status but ``evolving``."""
        case, p = self.case, self.case.protocol
        seg_steps, every = segment_steps(case.protocol, self.timestep)
        edges = self.bin_edges()
        eq = self.state.get("equilibration")
        if eq and eq.get("status"):  # finished before a checkpoint
            return eq
        if not eq:  # fresh start (a resumed run continues its segment history)
            self.lmp.command("reset_timestep 0")
            eq = {"energies": [], "profiles": [], "start_step": self.steps_done}
            self.state["equilibration"] = eq
        averaging = dict(every=every, repeat=seg_steps // every, segment_steps=seg_steps)
        self.lmp.commands_string(render("equilibration_averaging", bin_width=case.bin_width,
                                        y_bins_top=float(edges[-1]), **averaging))
        mixture = self.mixture
        if mixture:
            self.lmp.commands_string(render("equilibration_species", **averaging))
        self.run(0)
        min_segments, max_segments = equilibration_segments(p)
        energies, profiles = eq["energies"], eq["profiles"]
        separations = eq.setdefault("separations", [])
        heights = eq.setdefault("mean_heights", [])
        centres = 0.5 * (edges[:-1] + edges[1:])
        reporter = ProgressReporter(f"{case.name} equilibration (max)", max_segments * seg_steps,
                                    self.timestep, self.progress_seconds)
        reporter.advance(len(energies) * seg_steps)
        verdict = steady_state.SteadyStateVerdict(steady_state.EVOLVING)
        n_bins = len(edges) - 1
        for segment in range(len(energies), max_segments):
            self._safe_point()
            self.run(seg_steps, pre=False)
            reporter.advance(seg_steps)
            self.check_health("during equilibration")
            energies.append(extract.fix_scalar(self.lmp, "seg_ke") / self.n_flow)
            if mixture:
                heavy = extract.chunk_array(self.lmp, "seg_heavy", n_bins, 3)[:, 2]
                total = extract.chunk_array(self.lmp, "seg_all", n_bins, 3)[:, 2]
                with np.errstate(invalid="ignore", divide="ignore"):
                    profiles.append(np.where(total > 0, heavy / total, np.nan))
                separations.append(float(steady_state.separation(centres, heavy, total)))
                heights.append(float(np.nansum(total * centres) / np.nansum(total)))
            final = segment == max_segments - 1
            if segment + 1 >= min_segments or final:
                verdict = steady_state.assess(
                    energies, profiles if mixture else None, window=p.steady_window,
                    energy_tolerance=p.energy_tolerance, profile_tolerance=p.profile_tolerance,
                    jam_energy=p.jam_energy, final=final,
                    separation=separations if mixture else None,
                    separation_tolerance=p.separation_tolerance)
            if judge is not None:
                verdict = judge(eq, verdict, final, edges,
                                total if mixture else np.full(n_bins, np.nan))
                if verdict.status != steady_state.EVOLVING:
                    break
            elif verdict.status in (steady_state.STEADY, steady_state.JAMMED):
                break
        for fix_id in ("seg_ke", "seg_heavy", "seg_all"):
            if self._has_fix(fix_id):
                self.lmp.command(f"unfix {fix_id}")
        self.lmp.command("uncompute seg_bins")
        equilibration_time = (self.steps_done - eq["start_step"]) * self.timestep
        LOG.info("%s: equilibration ended '%s' after %.1f (d/g)^0.5 (KE/N = %.4g)", case.name,
                 verdict.status, equilibration_time, energies[-1])
        result = {
            "status": verdict.status,
            "steady_state_status": verdict.status,
            "steady_state_time": equilibration_time if verdict.status == steady_state.STEADY else float("nan"),
            "equilibration_time": equilibration_time,
            "equilibration_segment_time": seg_steps * self.timestep,
            "equilibration_kinetic_energy": np.asarray(energies),
            **({"equilibration_heavy_fraction": np.asarray(profiles, dtype=float),
                "equilibration_separation": np.asarray(separations, dtype=float),
                "equilibration_mean_height": np.asarray(heights, dtype=float)}
               if mixture else {}),
            **{f"steady_state_{k}": getattr(verdict, k) for k in STEADY_STATE_KEYS},
            **eq.get("bracket", {}),
        }
        self.state["equilibration"] = result
        return result


    def produce(self) -> dict:
        """Production window: block means from LAMMPS, per-atom samples in Python."""
        case = self.case
        tracer = case.tracer
        edges = self.bin_edges()
        n_bins = len(edges) - 1
        plan = self.production_plan()
        n_blocks, sample_steps = plan["max_blocks"], plan["sample_steps"]
        min_blocks = plan["n_blocks"]
        samples_per_block, block_steps = plan["samples_per_block"], plan["block_steps"]
        max_lag = plan["max_lag"]
        prod = self.state.get("production")
        if prod is None:
            self.lmp.command("reset_timestep 0")
            types = extract.gather(self.lmp, "type", integer=True)
            flow_mask = types != 3
            species = (types[flow_mask] == 2).astype(int)
            prod = {
                "block": 0, "flow_mask": flow_mask, "species": species,
                "msd": MSDByStartingBin(edges, max_lag, plan["origin_every"], n_blocks,
                                        groups=species if tracer is None else np.zeros_like(species),
                                        n_groups=2),
                "fluct": FluctuationAccumulator(edges, n_blocks),
                "forces": ContactForceAccumulator(edges, n_blocks),
                "block_data": {k: np.zeros((n_blocks, n_bins)) for k in (
                    "number_density", "number_density_heavy", "number_density_light",
                    "velocity_x", "velocity_x_heavy", "velocity_x_light")},
                "tracer_records": [], "block_wall": np.zeros(n_blocks),
                "block_samples": np.zeros(n_blocks, dtype=int), "wall_so_far": 0.0,
            }
            prod["block_data"]["stress_sum"] = np.zeros((n_blocks, 4, n_bins))
            self.state["production"] = prod
        profile_bins = max(1, int(round((self.layer.y_high - float(self.lmp.extract_box()[0][1]))
                                        / case.bin_width)))
        self.lmp.commands_string(render(
            "chute_averaging", bin_width=case.bin_width, y_bins_top=float(edges[-1]),
            profile_bins=profile_bins, every=plan["every"], repeat=block_steps // plan["every"],
            block_steps=block_steps))
        self.run(0)
        msd, fluct, forces = prod["msd"], prod["fluct"], prod["forces"]
        flow_mask, species = prod["flow_mask"], prod["species"]
        reporter = ProgressReporter(f"{case.name} production", n_blocks * block_steps,
                                    self.timestep, self.progress_seconds)
        reporter.advance(prod["block"] * block_steps)
        LOG.info("%s: production %s at block %d: %d to %d blocks of %.3g (d/g)^0.5 (%d steps "
                 "each)", case.name, "starts" if prod["block"] == 0 else "resumes",
                 prod["block"], min_blocks, n_blocks, block_steps * self.timestep, block_steps)
        attempt_start = time.perf_counter()
        for block in range(prod["block"], n_blocks):
            self._safe_point()
            if tracer is None:
                for _ in range(samples_per_block):
                    self.run(sample_steps, pre=False)
                    reporter.advance(sample_steps)
                    self._sample(msd, fluct, forces, flow_mask, species, block)
                    prod["block_samples"][block] += 1
            else:
                def sample(block=block):
                    prod["block_samples"][block] += 1
                    return self._sample(msd, fluct, forces, flow_mask, species, block)

                prod["tracer_records"].append(tracers.tracer_block(
                    self, block, sample_steps, samples_per_block, sample, reporter.advance))
            self._read_block(block, prod["block_data"], n_bins)
            prod["block_wall"][block] = prod["wall_so_far"] + time.perf_counter() - attempt_start
            prod["block"] = block + 1
            if block + 1 >= min_blocks:
                if block + 1 == n_blocks:
                    prod["stopped_by"] = "max_blocks" if n_blocks > min_blocks else "n_blocks"
                    break
                error = self._production_error(prod["block_data"], block + 1)
                prod["last_error"] = error
                if case.protocol.target_error is None:
                    prod["stopped_by"] = "n_blocks"
                    break
                if error <= case.protocol.target_error:
                    prod["stopped_by"] = "target_error"
                    LOG.info("%s: target error %.3g reached after %d blocks (error %.3g)",
                             case.name, case.protocol.target_error, block + 1, error)
                    break
            if block < n_blocks - 1:
                prod["wall_so_far"] = prod["block_wall"][block]
                attempt_start = time.perf_counter()
        # close the MSD origins that started in the last block (their lags run past it)
        for _ in range(max_lag):
            self.run(sample_steps, pre=False)
            x = extract.gather(self.lmp, "x", count=3)
            msd.add_sample(x[flow_mask, 1], block=None)
        done = prod["block"]
        block_data = {k: v[:done] for k, v in prod["block_data"].items()}
        fluct.moments = fluct.moments[:done]
        forces.sums, forces.counts = forces.sums[:done], forces.counts[:done]
        msd.sum_sq, msd.count = msd.sum_sq[:done], msd.count[:done]
        fluct_sq, _ = fluct.mean_square_fluctuation()
        normal, tangential = forces.block_means()
        block_data["fluctuation_sq"] = fluct_sq
        block_data["msd"] = msd.msd()
        block_data["contact_force_y_normal"] = normal
        block_data["contact_force_y_tangential"] = tangential
        lag_times = np.arange(max_lag + 1) * sample_steps * self.timestep
        return {"blocks": block_data, "edges": edges, "lag_times": lag_times,
                "block_duration": block_steps * self.timestep, "n_blocks": done,
                "production_steps": done * block_steps, "tracers": prod["tracer_records"],
                "sample_interval": sample_steps * self.timestep,
                "block_wall_seconds": prod["block_wall"][:done],
                "block_samples": prod["block_samples"][:done],
                "samples_per_block": samples_per_block,
                "stopped_by": prod.get("stopped_by", "n_blocks"),
                "production_error": prod.get("last_error", float("nan"))}

    def _production_error(self, block_data: dict, n_done: int) -> float:
        """Error measure of the convergence-aware stop (see :class:`.case.Protocol`) over the
        bulk bins (:func:`analysis.bulk_region.bulk_bins`, run-control exclusion)."""
        density = block_data["number_density"][:n_done]
        phi = density.mean(axis=0) * PARTICLE_VOLUME
        edges = self.bin_edges()
        bulk = np.flatnonzero(bulk_bins(0.5 * (edges[:-1] + edges[1:]), phi,
                                        RUN_CONTROL_EXCLUSION))
        if bulk.size < 1:
            return float("inf")
        velocity = block_data["velocity_x"][:n_done][:, bulk].mean(axis=1)
        error = np.std(velocity, ddof=1) / np.sqrt(n_done) / max(abs(velocity.mean()), 1e-12)
        if self.mixture:
            with np.errstate(invalid="ignore", divide="ignore"):
                f = (block_data["number_density_heavy"][:n_done][:, bulk]
                     / density[:, bulk])
            f_error = np.sqrt(np.nanmean(np.nanvar(f, axis=0, ddof=1) / n_done))
            error = max(error, float(f_error))
        return float(error)

    def _sample(self, msd, fluct, forces, flow_mask, species, block, positions=None):
        x = extract.gather(self.lmp, "x", count=3) if positions is None else positions
        v = extract.gather(self.lmp, "v", count=3)
        y = x[flow_mask, 1]
        msd.add_sample(y, block)
        fluct.add_sample(y, v[flow_mask], species, block)
        normal, tangential = self.contact_force_split()
        forces.add_sample(y, normal[flow_mask], tangential[flow_mask], block)
        self.check_health("during production", positions=x, overlap_known=True)
        return x

    def _read_block(self, block, block_data, n_bins):
        arrays = {fid: extract.chunk_array(self.lmp, fid, n_bins, nc)
                  for fid, nc in BLOCK_COLUMNS.items()}
        # columns: 0 coord, 1 count, then the values in order
        block_data["number_density"][block] = arrays["avg_all"][:, 2]
        block_data["velocity_x"][block] = arrays["avg_all"][:, 3]
        block_data["number_density_heavy"][block] = arrays["avg_heavy"][:, 2]
        block_data["velocity_x_heavy"][block] = arrays["avg_heavy"][:, 3]
        block_data["number_density_light"][block] = arrays["avg_light"][:, 2]
        block_data["velocity_x_light"][block] = arrays["avg_light"][:, 3]
        block_data["stress_sum"][block] = arrays["avg_stress"][:, 2:6].T

    # ----------------------------------------------------------------- results
    # ----------------------------------------------------------------- results
    def run_attributes(self) -> dict:
        """Attributes of the fields file that describe this run (particles, steps, wall
        time, resumes, LAMMPS and MPI)."""
        return {
            "n_base_particles": self.n_base, "n_flowing_particles": self.n_flow,
            "n_heavy_particles": self.n_heavy, "atoms": self.n_base + self.n_flow,
            "steps": self.steps_done, "simulated_time": self.steps_done * self.timestep,
            "wall_seconds": self.state["wall_seconds"] + time.perf_counter() - self.wall_start,
            "resumed_from_checkpoint": int(self.state["resumes"]),
            "lammps_version": int(self.lmp.version()),
            "mpi_ranks": 1 if self.comm is None else self.comm.Get_size(),
        }

    def fields_dataset(self, production: dict, equilibration: dict):
        """The fields Dataset of the case (:func:`.output.fields_dataset`)."""
        return output.fields_dataset(self.case, production, equilibration,
                                     self.run_attributes())

    def write_restart(self, path: str):
        self.lmp.command(f"write_restart {path}")

    def discard_checkpoints(self):
        """Remove the checkpoints once the outputs are written."""
        if self.checkpoints is not None:
            self.checkpoints.clear()

    def close(self):
        self.lmp.close()


def simulate(case: ChuteCase, base_positions: np.ndarray):
    """Run ``case`` on a fresh layer over ``base_positions`` through every phase and
    return its fields Dataset (LAMMPS is closed afterwards, also on error)."""
    sim = ChuteSimulation(case, base_positions=base_positions)
    try:
        production, equilibration = sim.execute()
        return sim.fields_dataset(production, equilibration)
    finally:
        sim.close()
