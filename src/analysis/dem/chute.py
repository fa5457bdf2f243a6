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

import logging
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import steady_state
from ..contact import PARTICLE_VOLUME, ContactModel
from ..fields import (ContactForceAccumulator, FluctuationAccumulator, build_fields,
                      trim_empty_bins)
from ..msd import MSDByStartingBin
from ..variables import describe
from . import signals
from .checkpoint import Checkpointer, case_fingerprint
from .lammps_loader import mpi_communicator, new_lammps
from .scripts import render

LOG = logging.getLogger(__name__)
LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL = 0, 2
LMP_TYPE_SCALAR, LMP_TYPE_ARRAY = 0, 2
LATTICE_SPACING = 1.1
#: initial arrangements of a mixture (:class:`ChuteCase`)
FLOWING_ARRANGEMENTS = ("predicted_flowing", "predicted_below", "predicted_above")
ARRANGEMENTS = ("heavy_on_top", "heavy_on_bottom", "mixed", "predicted", *FLOWING_ARRANGEMENTS)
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
    #: mixtures (see :data:`ARRANGEMENTS`): "heavy_on_top" (the paper's start, §2),
    #: "heavy_on_bottom", "mixed" (heavy sites at random), "predicted" (warm start: heavy
    #: lattice sites drawn from the continuum model's f(y)), or a flowing warm start: the
    #: layer spins up light only and heavy masses are then drawn by height from the
    #: prediction ("predicted_flowing"), from it shifted down by ``warm_start_shift``
    #: (heavier below than predicted: "predicted_below") or up ("predicted_above")
    initial_arrangement: str = "heavy_on_top"
    #: continuum coefficients of the warm start's predicted f(y) (``predicted`` only):
    #: D = b γ̇ (eq. 3.31) and the Stokes drag coefficient c (eq. 3.28)
    warm_start_b: float | None = None
    warm_start_c: float | None = None
    #: d by which "predicted_below" / "predicted_above" shift the predicted f(y) down / up
    warm_start_shift: float = 0.0

    def __post_init__(self):
        if self.initial_arrangement not in ARRANGEMENTS:
            raise ValueError(f"case {self.name}: initial_arrangement must be one of "
                             f"{', '.join(ARRANGEMENTS)}, got {self.initial_arrangement!r}")
        if self.warm_started and (self.warm_start_b is None or self.warm_start_c is None):
            raise ValueError(f"case {self.name}: the predicted warm start needs the continuum "
                             f"coefficients b and c (warm_start_b, warm_start_c)")

    @property
    def warm_started(self) -> bool:
        return self.study == "mixture" and self.initial_arrangement.startswith("predicted")

    @property
    def flowing_start(self) -> bool:
        """Heavy masses are assigned after a light-only spin-up (a flowing warm start)."""
        return self.study == "mixture" and self.initial_arrangement in FLOWING_ARRANGEMENTS

    @property
    def profile_shift(self) -> float:
        """d by which the drawn heavy profile lies below (> 0) the predicted one."""
        return {"predicted_below": 1.0, "predicted_above": -1.0}.get(
            self.initial_arrangement, 0.0) * self.warm_start_shift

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
        if self.warm_started:
            attrs.update(warm_start_b=self.warm_start_b, warm_start_c=self.warm_start_c)
        if self.profile_shift:
            attrs.update(warm_start_shift=self.profile_shift)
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


def flowing_particle_count(case: ChuteCase) -> int:
    """N = φ_nominal L_x L_z H / V_p flowing particles of a new layer."""
    return int(round(case.protocol.nominal_packing_fraction * case.length_x * case.length_z
                     * case.height / PARTICLE_VOLUME))


def segment_steps(protocol: Protocol, timestep: float) -> tuple[int, int]:
    """Steps of one equilibration segment (a multiple of the sampling interval) and the
    sampling interval of its averages, in steps."""
    seg_steps = max(1, int(round(protocol.segment_time / timestep)))
    every = max(1, min(protocol.average_every_steps, seg_steps))
    return every * max(1, seg_steps // every), every


def equilibration_segments(protocol: Protocol) -> tuple[int, int]:
    """Segments before the first steady-state test and the most segments run."""
    max_segments = max(protocol.steady_window,
                       int(math.ceil(protocol.max_equilibration_time / protocol.segment_time)))
    return int(math.ceil(protocol.min_equilibration_time / protocol.segment_time)), max_segments


def production_plan(case: ChuteCase, timestep: float) -> dict:
    """Steps per sample and per block, number of blocks, MSD lags (deterministic)."""
    p, tracer = case.protocol, case.tracer
    every = max(1, p.average_every_steps)
    sample_steps = every * max(1, int(round(p.sample_interval / timestep / every)))
    if tracer is not None:
        block_time = tracer.separation_time + tracer.discard_time + tracer.record_time
    else:
        block_time = p.production_time / p.n_blocks
    samples_per_block = max(1, int(round(block_time / (sample_steps * timestep))))
    sample_time = sample_steps * timestep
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


class SimulationError(RuntimeError):
    """The run became unphysical or numerically unstable; no output is written."""


#: Largest time step relative to the collision time of the lightest pair that is accepted.
MAX_TIMESTEP_FRACTION = 1.0 / 20.0
#: Largest overlap (in d) tolerated during a run before it is stopped.
MAX_OVERLAP = 0.05
#: Kinetic energy per flowing particle (m_L g d) above which the run is considered exploded.
MAX_KINETIC_ENERGY = 1.0e3
#: Wall seconds of one chunk of a LAMMPS run: between chunks the driver looks for a stop
#: signal, so a SIGTERM is answered within about this time plus one checkpoint write
#: (SLURM's default grace before SIGKILL is 30 s; the campaign promises 60 s).
CHUNK_SECONDS = 5.0
#: Steps of the first chunk, before the wall time per step has been measured.
FIRST_CHUNK_STEPS = 200
#: Largest growth of the chunk from one to the next (a slow start must not make it huge).
CHUNK_GROWTH = 4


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
    resumes from the latest checkpoint instead of starting over.  On SIGTERM/SIGINT (with
    :func:`signals.install`) it stops at the next chunk boundary of its run, commits the
    checkpoint of the spin-up step or of the start of the segment or block it is in, and
    raises :class:`signals.StoppedBySignal` (see :meth:`run`).
    """

    def __init__(self, case: ChuteCase, base_positions: np.ndarray | None = None,
                 restart_file: str | None = None, lammps_log: str | None = None,
                 checkpoint_dir: str | None = None, checkpoint_seconds: float = math.inf,
                 progress_seconds: float = math.inf):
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
        self.checkpoints = (Checkpointer(checkpoint_dir, case_fingerprint(case), self.comm)
                            if checkpoint_dir else None)
        self.checkpoint_seconds = checkpoint_seconds
        self.progress_seconds = progress_seconds
        self._last_checkpoint = time.perf_counter()
        #: staged checkpoint at the start of the current segment or block (None: the last
        #: committed checkpoint is that start); committed when a signal stops the run
        self._staged = None
        #: True in the spin-up: no averaging in flight, any chunk boundary can be saved
        self._resume_anywhere = False
        self._chunk_steps = FIRST_CHUNK_STEPS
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
        n_flow = flowing_particle_count(case)
        if n_flow < 1:
            raise ValueError(f"case {case.name}: the layer holds no particles")
        sites = lattice_sites(case.length_x, case.length_z, n_flow, 1.1, self.rng)
        self.lattice_top = float(sites[:, 1].max())
        n_heavy = int(round(case.heavy_fraction * n_flow)) if case.study == "mixture" else 0
        if case.initial_arrangement == "heavy_on_top":
            order = np.lexsort((self.rng.random(n_flow), sites[:, 1]))  # by height, ties random
        elif case.initial_arrangement == "heavy_on_bottom":
            order = np.lexsort((self.rng.random(n_flow), -sites[:, 1]))
        elif case.initial_arrangement == "predicted":
            order = self._predicted_order(sites[:, 1], n_heavy)
        else:  # mixed; a flowing start spins up light only (heavy masses come later)
            order = self.rng.permutation(n_flow)
        types = np.ones(n_flow, dtype=int)
        if n_heavy and not case.flowing_start:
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

    def _predicted_order(self, heights: np.ndarray, n_heavy: int) -> np.ndarray:
        """Warm start: heavy particles drawn from the continuum prediction f(y) (§4.3).

        The k-th lowest of N particles sits near height H (k + ½)/N in a layer of uniform
        density (a settled lattice, or a flowing layer), so particle k is heavy with a
        probability proportional to f_pred at that height, shifted down by
        ``case.profile_shift`` (f_pred(y + shift)); exactly n_heavy are drawn (without
        replacement).  Returns the particle order with the heavy ones last.
        """
        from ..continuum import predict  # noqa: PLC0415 - only needed for warm starts

        case = self.case
        n = len(heights)
        if n_heavy == 0 or n_heavy == n:
            return self.rng.permutation(n)
        prediction = predict(case.theta_deg, case.mass_ratio, case.heavy_fraction, case.height,
                             b=case.warm_start_b, c=case.warm_start_c)
        by_height = np.lexsort((self.rng.random(n), heights))
        settled = case.height * (np.arange(n) + 0.5) / n + case.profile_shift
        weights = np.interp(settled, prediction["y"].values, prediction["heavy_fraction"].values)
        weights = np.clip(weights, 1e-12, None)
        heavy = self.rng.choice(n, size=n_heavy, replace=False, p=weights / weights.sum())
        is_heavy = np.zeros(n, dtype=bool)
        is_heavy[by_height[heavy]] = True
        return np.concatenate([np.flatnonzero(~is_heavy), np.flatnonzero(is_heavy)])

    def assign_heavy_by_height(self):
        """Flowing warm start: after the light-only spin-up, the heavy masses go to the
        particles drawn by height from the prediction (:meth:`_predicted_order`)."""
        x = self._gather("x", count=3)
        types = self._gather("type", integer=True)
        flow = np.flatnonzero(types != 3)
        order = self._predicted_order(x[flow, 1], self.n_heavy)
        types[flow[order[len(flow) - self.n_heavy:]]] = 2
        self.lmp.scatter_atoms("type", 0, 1, np.ctypeslib.as_ctypes(types.astype(np.int32)))
        self.lmp.command(f"set type 2 mass {self.case.mass_ratio!r}")
        # the type groups are static: define them again for the new types
        self.lmp.commands_string("group heavy delete\ngroup light delete\n"
                                 "group heavy type 2\ngroup light type 1")
        self.run(0)
        LOG.info("%s: heavy masses assigned to %d particles after the light-only spin-up "
                 "(predicted f(y), shifted %+g d)", self.case.name, self.n_heavy,
                 -self.case.profile_shift)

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
        """Advance ``n_steps`` steps in chunks of about :data:`CHUNK_SECONDS` of wall time.

        The chunks are one LAMMPS run (``run N start S stop E``, ``pre no post no`` after the
        first): forces, contact history and the averaging fixes (keyed to the time step,
        not to the run) evolve exactly as in a single ``run N``.  After each chunk the
        ranks agree on whether a signal asked to stop (:mod:`.signals`); if so the
        checkpoint of the last safe boundary is written and :class:`signals.StoppedBySignal`
        raised.
        """
        if n_steps < 0:
            raise ValueError(f"cannot run {n_steps} steps")
        n_steps = int(n_steps)
        if n_steps == 0:
            self._lammps_run("run 0" + ("" if pre else " pre no post no"))
            return
        first = int(self.lmp.extract_global("ntimestep"))
        done = 0
        while done < n_steps:
            n = min(self._chunk_steps, n_steps - done)
            options = "" if pre and done == 0 else " pre no post no"
            tic = time.perf_counter()
            self._lammps_run(f"run {n} start {first} stop {first + n_steps}{options}")
            done += n
            self.steps_done += n
            signum, seconds = signals.agreed(self.comm, time.perf_counter() - tic)
            if n == self._chunk_steps:  # a full chunk measures the pace
                pace = CHUNK_SECONDS * n / max(seconds, 1e-9)
                self._chunk_steps = max(1, min(int(pace), CHUNK_GROWTH * n))
            if signum:
                self._stop_on_signal(signum)

    def _lammps_run(self, command: str):
        try:
            self.lmp.command(command)
        except Exception as error:  # LAMMPS raises a plain Exception with its message
            if "Lost atoms" in str(error):
                raise SimulationError(f"{self.case.name}: LAMMPS lost atoms at step "
                                      f"{self.steps_done} ({error})") from error
            raise

    def _update_state(self) -> dict:
        """Bring the resumable part of ``self.state`` up to the current step."""
        now = time.perf_counter()
        self.state["steps_done"] = self.steps_done
        self.state["rng"] = self.rng.bit_generator.state
        self.state["wall_seconds"] += now - self.wall_start
        self.wall_start = now
        return self.state

    def _save_checkpoint(self, force: bool = False):
        if self.checkpoints is None:
            return
        if not force and time.perf_counter() - self._last_checkpoint < self.checkpoint_seconds:
            return
        self.checkpoints.save(self.lmp, self._update_state())
        self._staged = None
        self._last_checkpoint = time.perf_counter()

    def _safe_point(self):
        """Start of an equilibration segment or production block: the periodic checkpoint
        when it is due, else a staged one that a stop on a signal commits (the averaging
        fixes cannot be saved part-way, so a stopped segment or block is rerun whole)."""
        if self.checkpoints is None:
            return
        if time.perf_counter() - self._last_checkpoint >= self.checkpoint_seconds:
            self._save_checkpoint(force=True)
        else:
            self._staged = self.checkpoints.stage(self.lmp, self._update_state())

    def _stop_on_signal(self, signum: int):
        name = signals.signal_name(signum)
        if self.checkpoints is None:
            raise signals.StoppedBySignal(signum, f"{self.case.name}: stopped by {name} at "
                                          f"step {self.steps_done}; no checkpoint folder was "
                                          "given, so a rerun starts over")
        if self._resume_anywhere:
            self._save_checkpoint(force=True)
        elif self._staged is not None:
            self.checkpoints.commit(self._staged, self.state)
        saved = self.state.get("generation")
        kept = "the start of the current segment or block" if not self._resume_anywhere \
            else "this step"
        raise signals.StoppedBySignal(signum, (
            f"{self.case.name}: stopped by {name} at step {self.steps_done}; checkpointed on "
            f"the signal: checkpoint {saved} in {self.checkpoints.directory} holds {kept}. "
            "To resume, run the same command again (for the workflow: the same snakemake "
            "command line); the case continues from that checkpoint"))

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
        chunk = max(1, steps // 20)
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

    def _segment_steps(self):
        return segment_steps(self.case.protocol, self.timestep)

    def equilibrate(self, judge=None) -> dict:
        """Run segments until steady (or flagged); the verdict goes to state['equilibration'].

        ``judge(history, verdict, final, edges, total_density)``, when given, is called
        after every segment with the history so far (``energies``, ``profiles``,
        ``separations``), this run's own verdict (:func:`steady_state.assess`, or evolving
        before the first test) and the segment's total number density per bin, and returns
        the verdict that counts (the bracket of :mod:`.bracket`); the run ends on any
        status but ``evolving``."""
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
            energies.append(float(self.lmp.extract_fix("seg_ke", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, 0, 0))
                            / self.n_flow)
            if mixture:
                heavy = self._chunk_array("seg_heavy", n_bins, 3)[:, 2]
                total = self._chunk_array("seg_all", n_bins, 3)[:, 2]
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

    def bin_edges(self) -> np.ndarray:
        w = self.case.bin_width
        top = max(1.6 * self.case.height, 3 * w)
        n_bins = int(math.ceil(top / w))
        return np.arange(n_bins + 1) * w

    def production_plan(self) -> dict:
        return production_plan(self.case, self.timestep)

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
            ds["equilibration_mean_height"] = ("segment", np.asarray(
                equilibration["equilibration_mean_height"]))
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
