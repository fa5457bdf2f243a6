"""A LAMMPS run that can be stopped by a signal and resumed from its checkpoint.

:class:`ResumableRun` advances LAMMPS in chunks of a few wall seconds (:meth:`run`): the
chunks are one LAMMPS run, so forces, contact history and the averaging fixes evolve exactly
as in a single ``run N``.  Between chunks the ranks agree on whether a signal asked to stop
(:mod:`.signals`); if so, the checkpoint of the last safe point is committed and
:class:`signals.StoppedBySignal` raised.  Safe points are the start of every equilibration
segment and production block (the averaging fixes cannot be saved part-way) and, in the
spin-up, any chunk boundary.  With a checkpoint folder the run also writes a checkpoint
(:mod:`.checkpoint`) at most every ``checkpoint_seconds`` of wall time.

A chunk also ends exactly at the step of a planned fault (:mod:`.faults`: the resume tests'
stops, kills and stalls at a chosen step), and after every chunk ``heartbeat`` (when set)
is called: a bracket's start tells its coordinator that it is alive (:mod:`.bracket`).
"""

from __future__ import annotations

import math
import signal
import time

from analysis.dem import faults, signals
from analysis.dem.checkpoint import Checkpointer
from analysis.dem.guards import SimulationError

#: Wall seconds of one chunk of a LAMMPS run: between chunks the driver looks for a stop
#: signal, so a SIGTERM is answered within about this time plus one checkpoint write
#: (SLURM's default grace before SIGKILL is 30 s; the campaign promises 60 s).
CHUNK_SECONDS = 5.0
#: Steps of the first chunk, before the wall time per step has been measured.
FIRST_CHUNK_STEPS = 200
#: Largest growth of the chunk from one to the next (a slow start must not make it huge).
CHUNK_GROWTH = 4



class ResumableRun:
    """Chunked LAMMPS runs, checkpoints and the stop on a signal of one case (``name``).

    ``state`` is the resumable state of the driver: what a checkpoint stores besides the
    LAMMPS restart file (``phase``, ``resumes``, ``wall_seconds``, ``steps_done``, the random
    generator's state and whatever the driver adds).
    """

    def __init__(self, name: str, lmp, comm, rng, checkpoint_dir: str | None, fingerprint: str,
                 checkpoint_seconds: float = math.inf, start: str | None = None,
                 accepted_fingerprints=(), attributes=None):
        self.name = name
        #: the start of a bracket this run is (its initial arrangement), for the faults
        self.start = start
        self.lmp, self.comm, self.rng = lmp, comm, rng
        self.steps_done = 0
        self.wall_start = time.perf_counter()
        self.checkpoints = (Checkpointer(checkpoint_dir, fingerprint, comm,
                                         accepted=accepted_fingerprints,
                                         attributes=attributes)
                            if checkpoint_dir else None)
        self.checkpoint_seconds = checkpoint_seconds
        self._last_checkpoint = time.perf_counter()
        #: staged checkpoint at the start of the current segment or block (None: the last
        #: committed checkpoint is that start); committed when a signal stops the run
        self._staged = None
        #: True in the spin-up: no averaging in flight, any chunk boundary can be saved
        self._resume_anywhere = False
        self._chunk_steps = FIRST_CHUNK_STEPS
        self.state = {}
        #: planned faults still ahead (:mod:`.faults`; set once the resumed step is known)
        self.faults: list = []
        #: called after every chunk with the run (a bracket start's sign of life)
        self.heartbeat = None
        #: keep the checkpoint at the equilibration cap of a run that ends there without a
        #: verdict (a bracket start; :meth:`EquilibrationPhase._keep_continuation`)
        self.keep_at_cap = False

    def plan_faults(self) -> None:
        """The faults of ``ANALYSIS_DEM_FAULTS`` still ahead of this run (:mod:`.faults`)."""
        self.faults = faults.planned(self.name, self.start, self.steps_done)

    def load_checkpoint(self) -> dict | None:
        """The saved state of the latest checkpoint (None without one); restores the step
        count and the random generator, not the LAMMPS state (see ``restart_path``)."""
        saved = self.checkpoints.load() if self.checkpoints else None
        if saved is not None:
            self.state = saved
            self.state["resumes"] += 1
            self.steps_done = saved["steps_done"]
            self.rng.bit_generator.state = saved["rng"]
        return saved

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
            if self.faults:  # end the chunk at the fault's step
                n = max(1, min(n, self.faults[0].step - self.steps_done))
            options = "" if pre and done == 0 else " pre no post no"
            tic = time.perf_counter()
            self._lammps_run(f"run {n} start {first} stop {first + n_steps}{options}")
            done += n
            self.steps_done += n
            if self.heartbeat is not None:  # (may note a stop: its coordinator is gone)
                self.heartbeat(self)
            signum, seconds = signals.agreed(self.comm, time.perf_counter() - tic)
            if n == self._chunk_steps:  # a full chunk measures the pace
                pace = CHUNK_SECONDS * n / max(seconds, 1e-9)
                self._chunk_steps = max(1, min(int(pace), CHUNK_GROWTH * n))
            signum = self._fault_due() or signum
            if signum:
                self._stop_on_signal(signum)

    def _fault_due(self) -> int:
        """Fire the planned fault whose step has been reached: a ``stop`` returns SIGTERM's
        number (the caller stops as on the signal); ``kill`` and ``stall`` do not return."""
        if not self.faults or self.steps_done < self.faults[0].step:
            return 0
        fault = self.faults.pop(0)
        if fault.action == "kill":
            faults.kill_self()
        if fault.action == "stall":
            faults.stall_forever()
        return int(signal.SIGTERM)

    def stop_here(self, signum: int, where: str):
        """Stop on ``signum`` at a point where the run is between steps with no averaging
        window open (a bracket start waiting for its verdict at the end of a segment):
        commit a checkpoint of this very state, then raise :class:`signals.StoppedBySignal`."""
        if self.checkpoints is not None:
            self._save_checkpoint(force=True)
        kept = (f"checkpoint {self.state.get('generation')} in {self.checkpoints.directory} "
                "holds this step" if self.checkpoints is not None else
                "no checkpoint folder was given, so a rerun starts over")
        raise signals.StoppedBySignal(signum, (
            f"{self.name}: stopped by {signals.signal_name(signum)} at step {self.steps_done} "
            f"{where}; {kept}. To resume, run the same command again"))

    def _lammps_run(self, command: str):
        try:
            self.lmp.command(command)
        except Exception as error:  # LAMMPS raises a plain Exception with its message
            if "Lost atoms" in str(error):
                raise SimulationError(f"{self.name}: LAMMPS lost atoms at step "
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
            raise signals.StoppedBySignal(signum, f"{self.name}: stopped by {name} at "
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
            f"{self.name}: stopped by {name} at step {self.steps_done}; checkpointed on "
            f"the signal: checkpoint {saved} in {self.checkpoints.directory} holds {kept}. "
            "To resume, run the same command again (for the workflow: the same snakemake "
            "command line); the case continues from that checkpoint"))
