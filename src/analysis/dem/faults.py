"""Stops, kills and stalls of a DEM case at a chosen step: the resume tests' faults.

A real SIGTERM (a scheduler's time limit) reaches a case at whatever step its wall clock
says; to test that a case resumes from *every* phase, the stop must come at a chosen step,
the same on every machine.  The environment variable ``ANALYSIS_DEM_FAULTS`` names them::

    ANALYSIS_DEM_FAULTS="theta25_mH3_fT0.5/predicted_above:stop@11055,theta25_mu0.5:kill@30000"

Each entry is ``<case>[/<start>]:<action>@<step>``: the case's name, optionally the start of
a bracket (its initial arrangement; without it the entry applies to every start of the
case), the action and the driver's step count (``steps_done``: the steps run since the case
began, spin-up included).  The driver's chunked runs (:class:`.resumable.ResumableRun`) end a
chunk exactly at that step and then

``stop``
    act as if SIGTERM had arrived during that chunk: commit the checkpoint of the last safe
    point and exit with 143 (in the spin-up: this very step; elsewhere the start of the
    segment or block it is in);
``kill``
    SIGKILL the process itself: no clean-up, no checkpoint written (as on a node failure
    or the OOM killer), so the case restarts from its last *committed* checkpoint;
``stall``
    stop answering: block SIGTERM and SIGINT and sleep forever, as a process hung in a
    collective call or on a dead file system does (only SIGKILL ends it).

A fault fires once per process, at the first chunk boundary at or after its step, and only
while the run has not passed that step before the process started (a resumed case does not
stop again at a step it already passed).  Without the variable nothing changes.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass

#: the environment variable that names the faults
ENVIRONMENT = "ANALYSIS_DEM_FAULTS"
ACTIONS = ("stop", "kill", "stall")


@dataclass(frozen=True)
class Fault:
    """One planned fault: ``action`` at step ``step`` of case ``case`` (start ``start``, or
    every start when None)."""

    case: str
    start: str | None
    action: str
    step: int

    def applies_to(self, case: str, start: str | None) -> bool:
        return self.case == case and (self.start is None or self.start == start)


class FaultSpecError(ValueError):
    """An entry of ``ANALYSIS_DEM_FAULTS`` that cannot be read."""


def parse(text: str) -> list[Fault]:
    """The faults of a specification (see the module); empty text gives none."""
    faults = []
    for entry in (e.strip() for e in text.split(",")):
        if not entry:
            continue
        target, sep, what = entry.rpartition(":")
        action, at, step = what.partition("@")
        if not sep or not target or not at or action not in ACTIONS:
            raise FaultSpecError(f"{ENVIRONMENT}: {entry!r} is not <case>[/<start>]:"
                                 f"<{'|'.join(ACTIONS)}>@<step>")
        try:
            step_number = int(step)
        except ValueError:
            raise FaultSpecError(f"{ENVIRONMENT}: step {step!r} of {entry!r} is not an "
                                 "integer") from None
        if step_number < 0:
            raise FaultSpecError(f"{ENVIRONMENT}: step {step_number} of {entry!r} is negative")
        case, _, start = target.partition("/")
        faults.append(Fault(case, start or None, action, step_number))
    return faults


def planned(case: str, start: str | None, steps_done: int,
            environment: dict | None = None) -> list[Fault]:
    """The faults still ahead of a run of ``case`` (start ``start``) that resumes at
    ``steps_done``, in step order."""
    text = (os.environ if environment is None else environment).get(ENVIRONMENT, "")
    return sorted((f for f in parse(text) if f.applies_to(case, start) and f.step > steps_done),
                  key=lambda f: f.step)


def stall_forever() -> None:
    """Stop answering: SIGTERM and SIGINT blocked, sleep until SIGKILL."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM, signal.SIGINT})
    while True:
        time.sleep(3600)


def kill_self() -> None:
    """SIGKILL this process (no handler, no clean-up)."""
    os.kill(os.getpid(), signal.SIGKILL)
