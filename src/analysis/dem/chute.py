"""The driver of one chute-flow case (§2): LAMMPS through its Python module, phase by phase.

Protocol (Tripathi & Khakhar 2013, §2):

1. A new layer (:mod:`.layer`) on the frozen rough base (:mod:`.base`), or, for a tracer
   case, the steady state of the base flow at the same θ read from its restart file.
2. Spin-up at θ = 30° (``spinup_time``), then gravity is turned to θ.
3. Equilibration in segments (:mod:`.equilibration`) until
   :func:`analysis.fields.steady_state.assess` (or a bracket's ``judge``, :mod:`.bracket`)
   finds the kinetic energy and the heavy-fraction profile steady, or flags the flow
   jammed / accelerating / not converged within ``max_equilibration_time``; the verdict is
   stored with the fields.
4. Production (:mod:`.production`): ``n_blocks`` blocks of block means from LAMMPS and
   per-atom samples in Python, stopped by its rule; a tracer case runs the tracer protocol
   (:mod:`.tracers`) in each block.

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

from analysis.dem import extract, inventory, layer, output, snapshot
from analysis.dem.case import (
    ChuteCase,
    production_plan,
    profile_bin_edges,
)
from analysis.dem.checkpoint import case_fingerprint, legacy_case_fingerprint
from analysis.dem.equilibration import EquilibrationPhase
from analysis.dem.fragments import render
from analysis.dem.guards import (
    check_kinetic_energy,
    check_overlap,
    check_positions,
    check_timestep,
)
from analysis.dem.lammps_loader import mpi_communicator, new_lammps
from analysis.dem.production import ProductionPhase
from analysis.dem.progress import ProgressReporter
from analysis.dem.resumable import ResumableRun

LOG = logging.getLogger(__name__)
#: neighbour-list skin (d): a tenth of a diameter is ample for the small displacements of a
#: dense flow between list rebuilds (checked every step)
NEIGHBOUR_SKIN = 0.2
#: LAMMPS' own thermo output every this many steps (the driver logs its own progress)
THERMO_EVERY = 10000
#: health checks during the spin-up this many times (the phase has no sampling of its own)
SPINUP_CHECKS = 20
class ChuteSimulation(EquilibrationPhase, ProductionPhase, ResumableRun):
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
                         checkpoint_seconds, start=case.initial_arrangement or None,
                         accepted_fingerprints=(legacy_case_fingerprint(case),),
                         attributes=case.attributes())
        self.progress_seconds = progress_seconds
        saved = self.load_checkpoint()
        if saved is not None:
            self.layer = layer.read_layer(self.lmp, self.checkpoints.restart_path(saved["generation"]),
                                          case)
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
                self.layer = layer.read_layer(self.lmp, restart_file, case)
                self.state["phase"] = "production"
        self.plan_faults()
        self._define_protocol()
        self.check_inventory("on resuming in phase '{}'".format(self.state["phase"])
                             if saved is not None else "at the start")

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
        self.state["assignment"] = layer.assign_heavy_by_height(self.lmp, self.case,
                                                                self.n_heavy, self.rng)
        self.run(0)
        self.state["heavy_assigned"] = True
        self.check_inventory("after the heavy assignment")
        placed = self.state["assignment"]
        how = (f"targeted: Δy/ȳ {placed['assigned_ratio']:.4f} for the target "
               f"{placed['target_ratio']:.4f}" if "target_ratio" in placed else
               f"{self.case.initial_arrangement}, Δy/ȳ {placed['assigned_ratio']:.4f}")
        LOG.info("%s: heavy masses assigned to %d particles after the light-only spin-up "
                 "(%s)", self.case.name, self.n_heavy, how)

    def expected_inventory(self, tracers: int = 0) -> inventory.Inventory:
        """The configured species of this case now (:func:`.inventory.expected`): a flowing
        warm start has no heavy particle before its heavy assignment."""
        assigned = not self.case.flowing_start or self.state.get(
            "heavy_assigned", self.state["phase"] != "spinup")
        return inventory.expected(self.case, self.n_base, self.n_flow, heavy_assigned=assigned,
                                  tracers=tracers)

    def check_inventory(self, where: str, tracers: int = 0) -> None:
        """Stop with :class:`.inventory.InventoryError` unless LAMMPS holds the configured
        species counts and masses (``tracers``: light particles of mass m_H in a tracer
        window); the count of passed checks goes to the fields file."""
        inventory.check(self.case.name, where, self.steps_done,
                        self.expected_inventory(tracers),
                        extract.gather(self.lmp, "type", integer=True),
                        extract.gather(self.lmp, "rmass"))
        self.state["inventory_checks"] = self.state.get("inventory_checks", 0) + 1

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
            self.check_inventory("after the spin-up")
            if self.case.flowing_start:
                self.assign_heavy_by_height()
            self.state["phase"] = "equilibration"
            self._save_checkpoint(force=True)
        if self.state["phase"] == "equilibration":
            self.set_inclination(self.case.theta_deg)
            self.equilibrate(judge)
            self.check_inventory("after the equilibration")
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
            **inventory.attributes(self.expected_inventory(),
                                   self.state.get("inventory_checks", 0)),
            "lammps_version": int(self.lmp.version()),
            "mpi_ranks": 1 if self.comm is None else self.comm.Get_size(),
            # a flowing warm start: Δy/ȳ of its heavy assignment (and a targeted one's aim)
            **{f"assignment_{k}": float(v)
               for k, v in (self.state.get("assignment") or {}).items()},
        }

    def fields_dataset(self, production: dict, equilibration: dict):
        """The fields Dataset of the case (:func:`.output.fields_dataset`)."""
        return output.fields_dataset(self.case, production, equilibration,
                                     self.run_attributes())

    def snapshot(self) -> dict:
        """The layer's configuration now (:func:`.snapshot.capture`)."""
        return snapshot.capture(self.lmp, self.steps_done * self.timestep)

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
