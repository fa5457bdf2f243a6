"""Progress of a long LAMMPS run in the log: step, simulated time, % done and ETA."""

from __future__ import annotations

import logging
import time

LOG = logging.getLogger("analysis.dem.chute")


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

