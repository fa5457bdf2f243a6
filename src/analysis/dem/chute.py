"""One chute-flow case of the campaign (§2), run in LAMMPS through its Python module.

Protocol (Tripathi & Khakhar 2013, §2):

1. Box L_x × L_z periodic in x and z on top of the frozen rough base (:mod:`.base`).
   ``study == "base"/"mixture"``: flowing particles start on a cubic lattice of side 1.1 d
   with random velocities; their number is N = φ_nominal L_x L_z H / V_p.  In a mixture the
   round(f_T N) highest lattice sites hold heavy particles (mass m_H): heavy on top.
   ``study == "tracer"``: the steady state of the base flow at the same θ is read from its
   restart file.
2. Spin-up at θ = 30° (``spinup_time``), then gravity is turned to θ.
3. Equilibration in segments until :func:`analysis.steady_state.assess` finds the kinetic
   energy and the heavy-fraction profile steady (or the flow jammed / accelerating / not
   converged within ``max_equilibration_time``; the verdict is stored with the fields).
4. Production: ``n_blocks`` blocks; LAMMPS' fix ave/chunk gives block means of number
   densities, velocities and stresses per bin; Python samples per-atom arrays every
   ``sample_interval`` for the y mean square displacement by starting bin, the granular
   temperature and the normal/tangential split of contact forces.  Tracer cases select,
   in each block, well-separated light particles in a slab of thickness d at height y0,
   give them mass m_H, discard ``discard_time`` and record ``record_time``.

The time step is ``timestep_fraction`` × t_c of the lightest pair (never typed in).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import pickle
import shutil
import time
from pathlib import Path
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import steady_state
from ..contact import PARTICLE_VOLUME, ContactModel
from ..fields import (ContactForceAccumulator, FluctuationAccumulator, build_fields,
                      trim_empty_bins)
from ..msd import MSDByStartingBin
from ..variables import describe
from .lammps_loader import mpi_communicator, new_lammps
from .scripts import render

LOG = logging.getLogger(__name__)
LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL = 0, 2
LMP_TYPE_SCALAR, LMP_TYPE_ARRAY = 0, 2
LATTICE_SPACING = 1.1
STEADY_STATE_KEYS = ("energy_change", "energy_noise", "profile_change", "profile_noise",
                     "separation_change", "separation_noise")


@dataclass
class Protocol:
    """Run-length and averaging settings (times in (d/g)^½)."""

    spinup_theta_deg: float = 30.0
    spinup_time: float = 20.0
    segment_time: float = 5.0
    steady_window: int = 6
    min_equilibration_time: float = 30.0
    max_equilibration_time: float = 300.0
    energy_tolerance: float = 0.03
    profile_tolerance: float = 0.03
    separation_tolerance: float = 0.02
    jam_energy: float = 1.0e-3
    production_time: float = 100.0
    n_blocks: int = 5
    sample_interval: float = 0.1
    average_every_steps: int = 50
    msd_max_lag: float = 3.0
    msd_fit_start: float = 0.5
    msd_origin_interval: float = 1.0
    nominal_packing_fraction: float = 0.58
    progress_seconds: float = 30.0
    #: convergence-aware stopping: after ``n_blocks`` blocks, production goes on block by
    #: block until the relative standard error of the bulk mean velocity (and, in
    #: mixtures, the RMS standard error of f over the bulk bins) is below ``target_error``,
    #: or ``max_blocks`` blocks have run.  None: exactly ``n_blocks`` blocks.
    target_error: float | None = None
    max_blocks: int | None = None


@dataclass
class TracerSetup:
    """Tracer study (§2, §4.1): per block, ``per_run`` tracers at height y0 get mass m_H."""

    height: float = 10.0
    per_run: int = 16
    discard_time: float = 2.0
    record_time: float = 2.0
    separation_time: float = 2.0
    min_separation: float = 3.0
    sample_steps: int = 20


@dataclass
class ChuteCase:
    name: str
    study: str
    theta_deg: float
    height: float
    length_x: float
    length_z: float
    mass_ratio: float = 1.0
    heavy_fraction: float = 0.0
    seed: int = 1
    bin_width: float = 1.0
    contact: ContactModel = field(default_factory=ContactModel)
    protocol: Protocol = field(default_factory=Protocol)
    tracer: TracerSetup | None = None
    #: mixtures: "heavy_on_top" (the paper's start, §2), "mixed" (heavy sites at random) or
    #: "predicted" (warm start: heavy sites drawn from the continuum model's f(y))
    initial_arrangement: str = "heavy_on_top"

    @property
    def masses(self):
        if self.study == "mixture" and self.heavy_fraction > 0:
            return (1.0, self.mass_ratio)
        return (1.0,)

    @property
    def timestep(self) -> float:
        return self.contact.timestep(self.masses)

    def attributes(self) -> dict:
        attrs = {
            "case": self.name, "study": self.study, "theta_deg": self.theta_deg,
            "mass_ratio": self.mass_ratio, "heavy_fraction_total": self.heavy_fraction,
            "layer_height_nominal": self.height, "length_x": self.length_x,
            "length_z": self.length_z, "seed": self.seed, "bin_width": self.bin_width,
            "normal_stiffness": self.contact.normal_stiffness,
            "tangential_stiffness": self.contact.tangential_stiffness,
            "restitution_normal": self.contact.restitution, "restitution_tangential": 1.0,
            "friction": self.contact.friction,
            "collision_time_lightest_pair": self.contact.lightest_pair_collision_time(self.masses),
            "timestep": self.timestep, "timestep_over_collision_time": self.contact.timestep_fraction,
            "initial_arrangement": self.initial_arrangement if self.study == "mixture" else "",
        }
        attrs.update({f"protocol_{k}": v for k, v in asdict(self.protocol).items()})
        if self.tracer is not None:
            attrs.update({f"tracer_{k}": v for k, v in asdict(self.tracer).items()})
        return attrs


class ProgressReporter:
    """Logs step, simulated time, % done and ETA at most every ``interval`` wall seconds."""

    def __init__(self, label: str, total_steps: int, timestep: float, interval: float):
        self.label, self.total, self.timestep, self.interval = label, total_steps, timestep, interval
        self.start = self.last = time.perf_counter()
        self.done = 0

    def advance(self, steps: int, force: bool = False):
        self.done += steps
        now = time.perf_counter()
        if force or now - self.last >= self.interval:
            self.last = now
            fraction = self.done / max(self.total, 1)
            elapsed = now - self.start
            eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
            LOG.info("%s: step %d/%d  t = %.2f (d/g)^0.5  %.1f %%  elapsed %.0f s  ETA %.0f s",
                     self.label, self.done, self.total, self.done * self.timestep,
                     100 * fraction, elapsed, eta)


def lattice_sites(length_x: float, length_z: float, n_atoms: int, y_first: float,
                  rng: np.random.Generator) -> np.ndarray:
    """n_atoms centres on a cubic lattice of side 1.1 d, filled from the bottom up."""
    nx = int(length_x // LATTICE_SPACING)
    nz = int(length_z // LATTICE_SPACING)
    if nx < 1 or nz < 1:
        raise ValueError(f"box {length_x} x {length_z} is too small for a lattice of 1.1 d")
    per_layer = nx * nz
    n_layers = int(math.ceil(n_atoms / per_layer))
    ix, iz = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    sites = []
    for layer in range(n_layers):
        layer_sites = np.column_stack([
            (ix.ravel() + 0.5) * length_x / nx,
            np.full(per_layer, y_first + layer * LATTICE_SPACING),
            (iz.ravel() + 0.5) * length_z / nz,
        ])
        sites.append(layer_sites)
    sites = np.concatenate(sites)
    last_layer = sites[(n_layers - 1) * per_layer:]
    keep_last = n_atoms - (n_layers - 1) * per_layer
    chosen = rng.choice(per_layer, size=keep_last, replace=False)
    return np.concatenate([sites[: (n_layers - 1) * per_layer], last_layer[np.sort(chosen)]])


def case_fingerprint(case: ChuteCase) -> str:
    """Hash of every parameter of a case: a checkpoint only resumes the very same case."""
    text = json.dumps(case.attributes(), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class Checkpointer:
    """Restart file + pickled Python state of a running case, written atomically.

    ``<directory>/state-<generation>.restart`` is LAMMPS' restart file (positions,
    velocities, masses, contact history); ``<directory>/state.pkl`` the driver's state
    naming the generation it belongs to.  The pickle is renamed into place only after the
    restart file exists, so the pair on disk is always consistent.
    """

    def __init__(self, directory, fingerprint: str, rank: int = 0):
        self.directory = Path(directory)
        self.fingerprint = fingerprint
        self.rank = rank

    @property
    def state_file(self) -> Path:
        return self.directory / "state.pkl"

    def restart_path(self, generation: int) -> Path:
        return self.directory / f"state-{generation}.restart"

    def load(self) -> dict | None:
        if not self.state_file.exists():
            return None
        with open(self.state_file, "rb") as handle:
            state = pickle.load(handle)
        if state.get("fingerprint") != self.fingerprint:
            LOG.warning("checkpoint in %s belongs to other case parameters; starting over",
                        self.directory)
            self.clear()
            return None
        if not self.restart_path(state["generation"]).exists():
            LOG.warning("checkpoint restart file missing in %s; starting over", self.directory)
            return None
        return state

    def save(self, lmp, state: dict) -> None:
        generation = state.get("generation", 0) + 1
        if self.rank == 0:
            self.directory.mkdir(parents=True, exist_ok=True)
        path = self.restart_path(generation)
        tmp = path.with_name(path.name + ".tmp")
        lmp.command(f"write_restart {tmp}")
        if self.rank != 0:
            state["generation"] = generation
            return
        os.replace(tmp, path)
        state["generation"] = generation
        state["fingerprint"] = self.fingerprint
        pickled = self.state_file.with_name("state.pkl.tmp")
        with open(pickled, "wb") as handle:
            pickle.dump(state, handle)
        os.replace(pickled, self.state_file)
        for old in self.directory.glob("state-*.restart"):
            if old != path:
                old.unlink()
        LOG.info("checkpoint %d written to %s", generation, self.directory)

    def clear(self) -> None:
        if self.rank == 0 and self.directory.exists():
            shutil.rmtree(self.directory)


class SimulationError(RuntimeError):
    """The run became unphysical or numerically unstable; no output is written."""


#: Largest time step relative to the collision time of the lightest pair that is accepted.
MAX_TIMESTEP_FRACTION = 1.0 / 20.0
#: Largest overlap (in d) tolerated during a run before it is stopped.
MAX_OVERLAP = 0.05
#: Kinetic energy per flowing particle (m_L g d) above which the run is considered exploded.
MAX_KINETIC_ENERGY = 1.0e3


def check_timestep(contact: ContactModel, masses) -> None:
    """Refuse a time step above t_c/20 of the lightest pair."""
    t_c = contact.lightest_pair_collision_time(masses)
    dt = contact.timestep(masses)
    limit = MAX_TIMESTEP_FRACTION * t_c
    if dt > limit * (1 + 1e-12):
        raise ValueError(f"time step dt = {dt:.4g} (d/g)^0.5 exceeds the stability limit "
                         f"t_c/20 = {limit:.4g} of the lightest pair (t_c = {t_c:.4g}); lower "
                         f"contact.timestep_fraction ({contact.timestep_fraction:g}) to at most "
                         f"{MAX_TIMESTEP_FRACTION:g}")


class ChuteSimulation:
    """Drives one case; every MPI rank runs the same Python, rank 0 writes files.

    With ``checkpoint_dir`` the run writes a LAMMPS restart file (contact history included)
    and the state of the Python-side averaging at the end of the spin-up, of every
    equilibration segment and of every production block (at most every
    ``checkpoint_seconds`` of wall time); a new ``ChuteSimulation`` on the same directory
    resumes from the latest checkpoint instead of starting over.
    """

    def __init__(self, case: ChuteCase, base_positions: np.ndarray | None = None,
                 restart_file: str | None = None, lammps_log: str | None = None,
                 checkpoint_dir: str | None = None, checkpoint_seconds: float = 300.0):
        if (base_positions is None) == (restart_file is None):
            raise ValueError("give either base_positions (new layer) or restart_file (tracer)")
        check_timestep(case.contact, case.masses)
        self.case = case
        self.rng = np.random.default_rng(case.seed)
        self.comm = mpi_communicator()
        self.rank = 0 if self.comm is None else self.comm.Get_rank()
        self.lmp = new_lammps(log_file=lammps_log, comm=self.comm)
        self.timestep = case.timestep
        self.steps_done = 0
        self.wall_start = time.perf_counter()
        self.checkpoints = (Checkpointer(checkpoint_dir, case_fingerprint(case), self.rank)
                            if checkpoint_dir else None)
        self.checkpoint_seconds = checkpoint_seconds
        self._last_checkpoint = time.perf_counter()
        saved = self.checkpoints.load() if self.checkpoints else None
        if saved is not None:
            self.state = saved
            self.state["resumes"] += 1
            self.steps_done = saved["steps_done"]
            self.rng.bit_generator.state = saved["rng"]
            self._read_restart(self.checkpoints.restart_path(saved["generation"]))
            LOG.info("%s: resuming from checkpoint %d in phase '%s' at step %d", case.name,
                     saved["generation"], saved["phase"], self.steps_done)
        else:
            self.state = {"phase": "spinup", "resumes": 0, "wall_seconds": 0.0,
                          "equilibration": None, "production": None}
            if restart_file is None:
                self._build_new_layer(np.asarray(base_positions, dtype=float))
            else:
                self._read_restart(restart_file)
                self.state["phase"] = "production"
        self._define_protocol()

    # ----------------------------------------------------------------- set-up
    def _box_top(self) -> float:
        return max(2.5 * self.case.height, self.lattice_top + 3.0)

    def _build_new_layer(self, base_positions):
        case = self.case
        n_flow = int(round(case.protocol.nominal_packing_fraction * case.length_x
                           * case.length_z * case.height / PARTICLE_VOLUME))
        if n_flow < 1:
            raise ValueError(f"case {case.name}: the layer holds no particles")
        sites = lattice_sites(case.length_x, case.length_z, n_flow, 1.1, self.rng)
        self.lattice_top = float(sites[:, 1].max())
        n_heavy = int(round(case.heavy_fraction * n_flow)) if case.study == "mixture" else 0
        if case.initial_arrangement == "heavy_on_top":
            order = np.lexsort((self.rng.random(n_flow), sites[:, 1]))  # by height, ties random
        elif case.initial_arrangement == "mixed":
            order = self.rng.permutation(n_flow)
        elif case.initial_arrangement == "predicted":
            order = self._predicted_order(sites, n_heavy)
        else:
            raise ValueError(f"initial_arrangement must be 'heavy_on_top', 'mixed' or "
                             f"'predicted', got {case.initial_arrangement!r}")
        types = np.ones(n_flow, dtype=int)
        if n_heavy:
            types[order[n_flow - n_heavy:]] = 2
        y_low = float(base_positions[:, 1].min()) - 0.6
        self.y_high = self._box_top()
        self.lmp.commands_string(render("chute_box", length_x=float(case.length_x),
                                        length_z=float(case.length_z), y_low=y_low,
                                        y_high=self.y_high))
        n_base = len(base_positions)
        all_x = np.concatenate([base_positions, sites])
        all_types = np.concatenate([np.full(n_base, 3), types])
        velocities = np.zeros_like(all_x)
        velocities[n_base:] = self.rng.uniform(-0.5, 0.5, size=(n_flow, 3))
        ids = np.arange(1, len(all_x) + 1)
        self.lmp.create_atoms(len(all_x), ids.tolist(), all_types.tolist(),
                              all_x.ravel().tolist(), velocities.ravel().tolist())
        if self.lmp.get_natoms() != len(all_x):
            raise RuntimeError(f"LAMMPS created {self.lmp.get_natoms()} of {len(all_x)} atoms: "
                               "some positions lie outside the box")
        self.lmp.command("set group all diameter 1.0")
        self.lmp.command("set type 1 mass 1.0")
        self.lmp.command(f"set type 2 mass {case.mass_ratio!r}")
        self.lmp.command("set type 3 mass 1.0")
        self.n_base, self.n_flow, self.n_heavy = n_base, n_flow, n_heavy

    def _predicted_order(self, sites: np.ndarray, n_heavy: int) -> np.ndarray:
        """Warm start: heavy sites drawn from the continuum prediction f(y) (§4.3).

        The k-th lowest of N lattice sites ends near height H (k + ½)/N once the loose
        lattice has settled into a layer of uniform density, so site k is heavy with a
        probability proportional to f_pred at that height; exactly n_heavy sites are drawn
        (without replacement).  Returns the site order with the heavy sites last.
        """
        from ..continuum import predict  # noqa: PLC0415 - only needed for warm starts

        case = self.case
        n = len(sites)
        if n_heavy == 0 or n_heavy == n:
            return self.rng.permutation(n)
        prediction = predict(case.theta_deg, case.mass_ratio, case.heavy_fraction, case.height)
        by_height = np.lexsort((self.rng.random(n), sites[:, 1]))
        settled = case.height * (np.arange(n) + 0.5) / n
        weights = np.interp(settled, prediction["y"].values, prediction["heavy_fraction"].values)
        weights = np.clip(weights, 1e-12, None)
        heavy = self.rng.choice(n, size=n_heavy, replace=False, p=weights / weights.sum())
        is_heavy = np.zeros(n, dtype=bool)
        is_heavy[by_height[heavy]] = True
        return np.concatenate([np.flatnonzero(~is_heavy), np.flatnonzero(is_heavy)])

    def _read_restart(self, restart_file):
        self.lmp.command("processors * 1 *")  # chute-aware decomposition, as in chute_box.lmp
        self.lmp.command(f"read_restart {restart_file}")
        types = self._gather("type", integer=True)
        self.n_base = int(np.count_nonzero(types == 3))
        self.n_flow = int(np.count_nonzero(types != 3))
        self.n_heavy = int(np.count_nonzero(types == 2))
        self.y_high = float(self.lmp.extract_box()[1][1])
        self.lattice_top = float("nan")

    def _define_protocol(self):
        case = self.case
        # After read_restart the pair style must be specified again (the restored one makes
        # no ghost atoms); LAMMPS then re-assigns the stored contact history to the new
        # pair style ("All restart file global fix info was re-assigned").
        self.lmp.commands_string(render("contact_model", **case.contact.lammps_variables()))
        self.lmp.commands_string(render("chute_protocol", skin=0.2, timestep=self.timestep,
                                        thermo_every=10000))
        self.lmp.commands_string(render("contact_forces"))

    def set_inclination(self, theta_deg: float):
        theta = math.radians(theta_deg)
        if self._has_fix("gravity"):
            self.lmp.command("unfix gravity")
        self.lmp.command(f"fix gravity flow gravity 1.0 vector {math.sin(theta)!r} "
                         f"{-math.cos(theta)!r} 0.0")
        self.lmp.command("run 0 post no")

    def _has_fix(self, fix_id: str) -> bool:
        return any(f == fix_id for f in self.lmp.available_ids("fix"))

    # ----------------------------------------------------------------- data access
    def _gather(self, name: str, integer: bool = False, count: int = 1) -> np.ndarray:
        data = self.lmp.gather_atoms(name, 0 if integer else 1, count)
        array = np.ctypeslib.as_array(data)
        return array.reshape(-1, count) if count > 1 else array.copy()

    def kinetic_energy_per_particle(self) -> float:
        return float(self.lmp.extract_compute("kinetic", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)) / self.n_flow

    def _chunk_array(self, fix_id: str, n_rows: int, n_cols: int) -> np.ndarray:
        out = np.empty((n_rows, n_cols))
        for i in range(n_rows):
            for j in range(n_cols):
                out[i, j] = self.lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, i, j)
        return out

    def contact_force_split(self):
        """Per-atom (by ID) y contact force: normal and tangential parts, all ranks.

        Also records the largest overlap of the current contacts in ``self.max_overlap``.
        """
        forces = self.lmp.numpy.extract_compute("pair_forces", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        atoms = self.lmp.numpy.extract_compute("pair_atoms", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        forces = np.zeros((0, 7)) if forces is None else np.atleast_2d(np.asarray(forces))
        atoms = np.zeros((0, 2)) if atoms is None else np.atleast_2d(np.asarray(atoms))
        if self.comm is not None:
            forces = np.concatenate(self.comm.allgather(forces))
            atoms = np.concatenate(self.comm.allgather(atoms))
        n_total = self.n_base + self.n_flow
        normal = np.zeros(n_total + 1)
        tangential = np.zeros(n_total + 1)
        self.max_overlap = 0.0
        if len(atoms):
            ids = atoms.astype(np.int64)
            key = np.minimum(ids[:, 0], ids[:, 1]) * (n_total + 1) + np.maximum(ids[:, 0], ids[:, 1])
            _, unique_rows = np.unique(key, return_index=True)  # newton off: ghost pairs twice
            ids, forces = ids[unique_rows], forces[unique_rows]
            np.add.at(normal, ids[:, 0], forces[:, 1])
            np.add.at(normal, ids[:, 1], -forces[:, 1])
            np.add.at(tangential, ids[:, 0], forces[:, 4])
            np.add.at(tangential, ids[:, 1], -forces[:, 4])
            self.max_overlap = float(1.0 - forces[:, 6].min())
        return normal[1:], tangential[1:]

    # ----------------------------------------------------------------- guards
    def check_health(self, where: str, positions: np.ndarray | None = None,
                     overlap_known: bool = False) -> None:
        """Stop with :class:`SimulationError` on NaN/inf positions, overlaps above 5 % of d or
        an exploding kinetic energy (lost atoms already stop LAMMPS itself)."""
        x = self._gather("x", count=3) if positions is None else positions
        if not np.all(np.isfinite(x)):
            bad = int(np.count_nonzero(~np.all(np.isfinite(x), axis=1)))
            raise SimulationError(f"{self.case.name}: {bad} particle(s) with NaN or infinite "
                                  f"positions {where} (step {self.steps_done})")
        if not overlap_known:
            self.contact_force_split()
        if self.max_overlap > MAX_OVERLAP:
            raise SimulationError(f"{self.case.name}: overlap {self.max_overlap:.3g} d exceeds "
                                  f"{MAX_OVERLAP:g} d {where} (step {self.steps_done}); the time "
                                  f"step or the stiffness is unsuitable")
        energy = self.kinetic_energy_per_particle()
        if not math.isfinite(energy) or energy > MAX_KINETIC_ENERGY:
            raise SimulationError(f"{self.case.name}: kinetic energy per particle {energy:.3g} "
                                  f"m_L g d exceeds {MAX_KINETIC_ENERGY:g} {where} (step "
                                  f"{self.steps_done}): the run exploded")

    # ----------------------------------------------------------------- running
    def run(self, n_steps: int, pre: bool = True):
        if n_steps < 0:
            raise ValueError(f"cannot run {n_steps} steps")
        try:
            self.lmp.command(f"run {int(n_steps)}" + ("" if pre else " pre no post no"))
        except Exception as error:  # LAMMPS raises a plain Exception with its message
            if "Lost atoms" in str(error):
                raise SimulationError(f"{self.case.name}: LAMMPS lost atoms at step "
                                      f"{self.steps_done} ({error})") from error
            raise
        self.steps_done += int(n_steps)

    def _save_checkpoint(self, force: bool = False):
        if self.checkpoints is None:
            return
        now = time.perf_counter()
        if not force and now - self._last_checkpoint < self.checkpoint_seconds:
            return
        self.state["steps_done"] = self.steps_done
        self.state["rng"] = self.rng.bit_generator.state
        self.state["wall_seconds"] += now - self.wall_start
        self.wall_start = now
        self.checkpoints.save(self.lmp, self.state)
        self._last_checkpoint = time.perf_counter()

    def execute(self) -> tuple[dict, dict]:
        """Run every remaining phase; return (production, equilibration) results."""
        if self.state["phase"] == "spinup":
            self.spin_up()
            self.state["phase"] = "equilibration"
            self._save_checkpoint(force=True)
        if self.state["phase"] == "equilibration":
            self.set_inclination(self.case.theta_deg)
            self.equilibrate()
            self.state["phase"] = "production"
            self.state["production"] = None
            self._save_checkpoint(force=True)
        self.set_inclination(self.case.theta_deg)
        production = self.produce()
        return production, self.state["equilibration"] or {}

    def spin_up(self):
        p = self.case.protocol
        self.set_inclination(p.spinup_theta_deg)
        steps = int(round(p.spinup_time / self.timestep))
        LOG.info("%s: spin-up at %.1f deg for %d steps", self.case.name, p.spinup_theta_deg, steps)
        reporter = ProgressReporter(f"{self.case.name} spin-up", steps, self.timestep,
                                    p.progress_seconds)
        chunk = max(1, steps // 20)
        done = 0
        while done < steps:
            n = min(chunk, steps - done)
            self.run(n)
            done += n
            reporter.advance(n)
            self.check_health("during the spin-up")
        self.set_inclination(self.case.theta_deg)

    def _segment_steps(self):
        p = self.case.protocol
        seg_steps = max(1, int(round(p.segment_time / self.timestep)))
        every = max(1, min(p.average_every_steps, seg_steps))
        return every * max(1, seg_steps // every), every

    def equilibrate(self) -> dict:
        """Run segments until steady (or flagged); the verdict goes to state['equilibration']."""
        case, p = self.case, self.case.protocol
        seg_steps, every = self._segment_steps()
        edges = self.bin_edges()
        eq = self.state.get("equilibration")
        if eq and eq.get("status"):  # finished before a checkpoint
            return eq
        if not eq:  # fresh start (a resumed run continues its segment history)
            self.lmp.command("reset_timestep 0")
            eq = {"energies": [], "profiles": [], "start_step": self.steps_done}
            self.state["equilibration"] = eq
        self.lmp.command(f"compute seg_bins flow chunk/atom bin/1d y 0.0 {case.bin_width!r} "
                         f"units box bound y 0.0 {float(edges[-1])!r} discard yes")
        self.lmp.command(f"fix seg_ke flow ave/time {every} {seg_steps // every} {seg_steps} c_kinetic")
        mixture = self.n_heavy > 0 and self.n_heavy < self.n_flow
        if mixture:
            self.lmp.command(f"fix seg_heavy heavy ave/chunk {every} {seg_steps // every} "
                             f"{seg_steps} seg_bins density/number")
            self.lmp.command(f"fix seg_all flow ave/chunk {every} {seg_steps // every} "
                             f"{seg_steps} seg_bins density/number")
        self.run(0)
        max_segments = max(p.steady_window, int(math.ceil(p.max_equilibration_time / p.segment_time)))
        min_segments = int(math.ceil(p.min_equilibration_time / p.segment_time))
        energies, profiles = eq["energies"], eq["profiles"]
        separations = eq.setdefault("separations", [])
        centres = 0.5 * (edges[:-1] + edges[1:])
        reporter = ProgressReporter(f"{case.name} equilibration (max)", max_segments * seg_steps,
                                    self.timestep, p.progress_seconds)
        reporter.advance(len(energies) * seg_steps)
        verdict = steady_state.SteadyStateVerdict(steady_state.EVOLVING)
        n_bins = len(edges) - 1
        for segment in range(len(energies), max_segments):
            self.run(seg_steps, pre=False)
            reporter.advance(seg_steps)
            self.check_health("during equilibration")
            energies.append(float(self.lmp.extract_fix("seg_ke", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, 0, 0))
                            / self.n_flow)
            if mixture:
                heavy = self._chunk_array("seg_heavy", n_bins, 3)[:, 2]
                total = self._chunk_array("seg_all", n_bins, 3)[:, 2]
                with np.errstate(invalid="ignore", divide="ignore"):
                    profiles.append(np.where(total > 0, heavy / total, np.nan))
                separations.append(float(steady_state.separation(centres, heavy, total)))
            final = segment == max_segments - 1
            if segment + 1 >= min_segments or final:
                verdict = steady_state.assess(
                    energies, profiles if mixture else None, window=p.steady_window,
                    energy_tolerance=p.energy_tolerance, profile_tolerance=p.profile_tolerance,
                    jam_energy=p.jam_energy, final=final,
                    separation=separations if mixture else None,
                    separation_tolerance=p.separation_tolerance)
                if verdict.status in (steady_state.STEADY, steady_state.JAMMED):
                    break
            if not final:
                self._save_checkpoint()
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
                "equilibration_separation": np.asarray(separations, dtype=float)}
               if mixture else {}),
            **{f"steady_state_{k}": getattr(verdict, k) for k in STEADY_STATE_KEYS},
        }
        self.state["equilibration"] = result
        return result

    def bin_edges(self) -> np.ndarray:
        w = self.case.bin_width
        top = max(1.6 * self.case.height, 3 * w)
        n_bins = int(math.ceil(top / w))
        return np.arange(n_bins + 1) * w

    def production_plan(self) -> dict:
        """Steps per sample and per block, number of blocks, MSD lags (deterministic)."""
        p, tracer = self.case.protocol, self.case.tracer
        every = max(1, p.average_every_steps)
        sample_steps = every * max(1, int(round(p.sample_interval / self.timestep / every)))
        if tracer is not None:
            block_time = tracer.separation_time + tracer.discard_time + tracer.record_time
        else:
            block_time = p.production_time / p.n_blocks
        samples_per_block = max(1, int(round(block_time / (sample_steps * self.timestep))))
        sample_time = sample_steps * self.timestep
        max_blocks = p.n_blocks
        if p.target_error is not None and tracer is None:
            max_blocks = max(p.n_blocks, p.max_blocks or 4 * p.n_blocks)
        return {
            "every": every, "sample_steps": sample_steps, "n_blocks": p.n_blocks,
            "max_blocks": max_blocks,
            "samples_per_block": samples_per_block,
            "block_steps": samples_per_block * sample_steps,
            "max_lag": max(2, int(round(p.msd_max_lag / sample_time))),
            "origin_every": max(1, int(round(p.msd_origin_interval / sample_time))),
        }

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
            types = self._gather("type", integer=True)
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
        profile_bins = max(1, int(round((self.y_high - float(self.lmp.extract_box()[0][1]))
                                        / case.bin_width)))
        self.lmp.commands_string(render(
            "chute_averaging", bin_width=case.bin_width, y_bins_top=float(edges[-1]),
            profile_bins=profile_bins, every=plan["every"], repeat=block_steps // plan["every"],
            block_steps=block_steps))
        self.run(0)
        msd, fluct, forces = prod["msd"], prod["fluct"], prod["forces"]
        flow_mask, species = prod["flow_mask"], prod["species"]
        reporter = ProgressReporter(f"{case.name} production", n_blocks * block_steps,
                                    self.timestep, case.protocol.progress_seconds)
        reporter.advance(prod["block"] * block_steps)
        attempt_start = time.perf_counter()
        for block in range(prod["block"], n_blocks):
            if tracer is None:
                for _ in range(samples_per_block):
                    self.run(sample_steps, pre=False)
                    reporter.advance(sample_steps)
                    self._sample(msd, fluct, forces, flow_mask, species, block)
                    prod["block_samples"][block] += 1
            else:
                prod["tracer_records"].append(self._tracer_block(
                    block, sample_steps, samples_per_block, msd, fluct, forces, flow_mask,
                    species, reporter, prod))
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
                self._save_checkpoint()
        # close the MSD origins that started in the last block (their lags run past it)
        for _ in range(max_lag):
            self.run(sample_steps, pre=False)
            x = self._gather("x", count=3)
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
        """Error measure of the convergence-aware stop (see :class:`Protocol`)."""
        density = block_data["number_density"][:n_done]
        phi = density.mean(axis=0) * PARTICLE_VOLUME
        occupied = np.flatnonzero(phi > 0.4)
        if occupied.size < 5:
            return float("inf")
        bulk = occupied[2:-2]
        velocity = block_data["velocity_x"][:n_done][:, bulk].mean(axis=1)
        error = np.std(velocity, ddof=1) / np.sqrt(n_done) / max(abs(velocity.mean()), 1e-12)
        if 0 < self.n_heavy < self.n_flow:
            with np.errstate(invalid="ignore", divide="ignore"):
                f = (block_data["number_density_heavy"][:n_done][:, bulk]
                     / density[:, bulk])
            f_error = np.sqrt(np.nanmean(np.nanvar(f, axis=0, ddof=1) / n_done))
            error = max(error, float(f_error))
        return float(error)

    def _sample(self, msd, fluct, forces, flow_mask, species, block, positions=None):
        x = self._gather("x", count=3) if positions is None else positions
        v = self._gather("v", count=3)
        y = x[flow_mask, 1]
        msd.add_sample(y, block)
        fluct.add_sample(y, v[flow_mask], species, block)
        normal, tangential = self.contact_force_split()
        forces.add_sample(y, normal[flow_mask], tangential[flow_mask], block)
        self.check_health("during production", positions=x, overlap_known=True)
        return x

    def _read_block(self, block, block_data, n_bins):
        n_cols = {"avg_all": 6, "avg_heavy": 4, "avg_light": 4, "avg_stress": 6}
        arrays = {fid: self._chunk_array(fid, n_bins, nc) for fid, nc in n_cols.items()}
        # columns: 0 coord, 1 count, then the values in order
        block_data["number_density"][block] = arrays["avg_all"][:, 2]
        block_data["velocity_x"][block] = arrays["avg_all"][:, 3]
        block_data["number_density_heavy"][block] = arrays["avg_heavy"][:, 2]
        block_data["velocity_x_heavy"][block] = arrays["avg_heavy"][:, 3]
        block_data["number_density_light"][block] = arrays["avg_light"][:, 2]
        block_data["velocity_x_light"][block] = arrays["avg_light"][:, 3]
        block_data["stress_sum"][block] = arrays["avg_stress"][:, 2:6].T

    # ----------------------------------------------------------------- tracers
    def _select_tracers(self, positions, n_wanted):
        tracer = self.case.tracer
        flow_idx = np.flatnonzero(np.arange(len(positions)) >= self.n_base)
        y = positions[flow_idx, 1]
        candidates = flow_idx[np.abs(y - tracer.height) <= 0.5]
        self.rng.shuffle(candidates)
        chosen = []
        lengths = np.array([self.case.length_x, self.case.length_z])
        for idx in candidates:
            xz = positions[idx, [0, 2]]
            ok = True
            for other in chosen:
                delta = np.abs(xz - positions[other, [0, 2]])
                delta = np.minimum(delta, lengths - delta)
                if np.hypot(*delta) < tracer.min_separation:
                    ok = False
                    break
            if ok:
                chosen.append(idx)
            if len(chosen) == n_wanted:
                break
        if not chosen:
            raise RuntimeError(f"no particle found in the tracer slab at y0 = {tracer.height}")
        return np.asarray(chosen)

    def _tracer_block(self, block, sample_steps, samples_per_block, msd, fluct, forces,
                      flow_mask, species, reporter, prod):
        tracer, case = self.case.tracer, self.case
        sep_samples = int(round(tracer.separation_time / (sample_steps * self.timestep)))
        discard_samples = int(round(tracer.discard_time / (sample_steps * self.timestep)))
        record_samples = samples_per_block - sep_samples - discard_samples
        if record_samples < 1:
            raise ValueError(f"{case.name}: tracer record_time is shorter than one sample")
        positions = None
        for _ in range(sep_samples):
            self.run(sample_steps, pre=False)
            reporter.advance(sample_steps)
            positions = self._sample(msd, fluct, forces, flow_mask, species, block)
            prod["block_samples"][block] += 1
        if positions is None:
            positions = self._gather("x", count=3)
        chosen = self._select_tracers(positions, tracer.per_run)
        chosen_ids = chosen + 1
        for atom_id in chosen_ids:
            self.lmp.command(f"set atom {atom_id} mass {case.mass_ratio!r}")
        self.run(0)
        for _ in range(discard_samples):
            self.run(sample_steps, pre=False)
            reporter.advance(sample_steps)
            positions = self._sample(msd, fluct, forces, flow_mask, species, block)
            prod["block_samples"][block] += 1
        start_y = positions[chosen, 1].copy()
        normal_sum = np.zeros(len(chosen))
        tangential_sum = np.zeros(len(chosen))
        velocity_sum = np.zeros(len(chosen))
        n_force = 0
        for _ in range(record_samples):
            remaining = sample_steps
            while remaining > 0:
                n = min(tracer.sample_steps, remaining)
                self.run(n, pre=False)
                remaining -= n
                normal, tangential = self.contact_force_split()
                normal_sum += normal[chosen]
                tangential_sum += tangential[chosen]
                velocity_sum += self._gather("v", count=3)[chosen, 1]
                n_force += 1
            reporter.advance(sample_steps)
            positions = self._sample(msd, fluct, forces, flow_mask, species, block)
            prod["block_samples"][block] += 1
        end_y = positions[chosen, 1].copy()
        record_time = record_samples * sample_steps * self.timestep
        for atom_id in chosen_ids:
            self.lmp.command("set atom {} mass 1.0".format(atom_id))
        self.run(0)
        return {
            "block": np.full(len(chosen), block), "atom_id": chosen_ids,
            "initial_height": start_y, "final_height": end_y,
            "sinking_velocity": -(end_y - start_y) / record_time,
            "mean_velocity_y": velocity_sum / n_force,
            "contact_force_y_normal": normal_sum / n_force,
            "contact_force_y_tangential": tangential_sum / n_force,
            "record_time": record_time, "n_force_samples": n_force,
        }

    # ----------------------------------------------------------------- results
    def fields_dataset(self, production: dict, equilibration: dict):
        case = self.case
        edges = production["edges"]
        attrs = case.attributes()
        attrs.update({k: v for k, v in equilibration.items()
                      if np.ndim(v) == 0 and k != "status"})
        attrs.update({
            "n_base_particles": self.n_base, "n_flowing_particles": self.n_flow,
            "n_heavy_particles": self.n_heavy, "atoms": self.n_base + self.n_flow,
            "steps": self.steps_done, "simulated_time": self.steps_done * self.timestep,
            "production_time": production["production_steps"] * self.timestep,
            "sample_interval": production["sample_interval"],
            "wall_seconds": self.state["wall_seconds"] + time.perf_counter() - self.wall_start,
            "resumed_from_checkpoint": int(self.state["resumes"]),
            "production_samples_per_block": int(production["samples_per_block"]),
            "production_stopped_by": production["stopped_by"],
            "production_error": production["production_error"],
            "production_target_error": (float("nan") if case.protocol.target_error is None
                                        else case.protocol.target_error),
            "lammps_version": int(self.lmp.version()),
            "mpi_ranks": 1 if self.comm is None else self.comm.Get_size(),
            "y_origin": "plane through the highest base-particle centre",
        })
        ds = build_fields(edges, case.length_x * case.length_z * case.bin_width, case.mass_ratio,
                          production["blocks"], lag_times=production["lag_times"],
                          msd_fit_start=case.protocol.msd_fit_start, attrs=attrs,
                          block_duration=production["block_duration"], store_blocks=True)
        n_blocks = production["n_blocks"]
        # units and long names of every variable: analysis.variables.CATALOGUE
        ds = ds.assign_coords(block=("block", np.arange(n_blocks)))
        ds["block_end_time"] = ("block", (np.arange(n_blocks) + 1) * production["block_duration"])
        ds["block_wall_seconds"] = ("block", production["block_wall_seconds"])
        ds["block_samples"] = ("block", np.asarray(production["block_samples"], dtype=np.int64))
        if "equilibration_kinetic_energy" in equilibration:
            energy = equilibration["equilibration_kinetic_energy"]
            seg = equilibration.get("equilibration_segment_time", case.protocol.segment_time)
            ds = ds.assign_coords(equilibration_time_axis=(
                "segment", (np.arange(len(energy)) + 1) * seg))
            ds["equilibration_kinetic_energy"] = ("segment", energy)
        separation = equilibration.get("equilibration_separation")
        if separation is not None and np.size(separation) == ds.sizes.get("segment", -1):
            ds["equilibration_separation"] = ("segment", np.asarray(separation))
        history = equilibration.get("equilibration_heavy_fraction")
        if history is not None and np.ndim(history) == 2 and np.shape(history)[1] == ds.sizes["y"]:
            ds["equilibration_heavy_fraction"] = (("segment", "y"), np.asarray(history))
        return describe(trim_empty_bins(ds))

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
