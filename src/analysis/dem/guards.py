"""Run guards: refuse a case whose time step is unstable, stop a run that became unphysical.

A run that fails a guard raises :class:`SimulationError` and writes no output, so nothing
partial can look complete.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.core.contact import ContactModel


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


def check_positions(name: str, where: str, step: int, positions: np.ndarray) -> None:
    """Stop with :class:`SimulationError` on NaN or infinite positions."""
    if not np.all(np.isfinite(positions)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(positions), axis=1)))
        raise SimulationError(f"{name}: {bad} particle(s) with NaN or infinite "
                              f"positions {where} (step {step})")


def check_overlap(name: str, where: str, step: int, max_overlap: float) -> None:
    """Stop with :class:`SimulationError` on an overlap above :data:`MAX_OVERLAP`."""
    if max_overlap > MAX_OVERLAP:
        raise SimulationError(f"{name}: overlap {max_overlap:.3g} d exceeds "
                              f"{MAX_OVERLAP:g} d {where} (step {step}); the time "
                              f"step or the stiffness is unsuitable")


def check_kinetic_energy(name: str, where: str, step: int, kinetic_energy: float) -> None:
    """Stop with :class:`SimulationError` on a kinetic energy per flowing particle above
    :data:`MAX_KINETIC_ENERGY` (or not finite).  Lost atoms already stop LAMMPS itself."""
    if not math.isfinite(kinetic_energy) or kinetic_energy > MAX_KINETIC_ENERGY:
        raise SimulationError(f"{name}: kinetic energy per particle {kinetic_energy:.3g} "
                              f"m_L g d exceeds {MAX_KINETIC_ENERGY:g} {where} (step "
                              f"{step}): the run exploded")
