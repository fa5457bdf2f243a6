"""The species inventory of a running case: how many particles of which type and mass.

A case is defined by its species (§2, table 1): N flowing particles, of which a mixture has
round(f_T N) heavy ones (type 2) of mass m_H and the rest light (type 1) of mass m_L = 1;
the rough base (type 3) has mass 1 and is frozen.  A flowing warm start spins up light only,
so it has no heavy particle before its heavy assignment; a tracer case has none either,
except within a tracer window, when exactly the chosen tracers (light particles by type)
have the mass m_H (:mod:`.tracers`).

:func:`check` compares what LAMMPS holds (every atom's type and mass) with
:func:`expected` and raises :class:`InventoryError` on any difference, naming the case,
the phase and both inventories: a start that lost its heavy particles on a resume (issue
32) stops there, before any segment, fit or publication sees it.  The driver checks at
the start and on every resume, after the spin-up, after the heavy assignment, after the
equilibration, after every production block and on both sides of each tracer window; the
fields file records the inventory (:func:`attributes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.dem.guards import SimulationError
from analysis.dem.layer import BASE, HEAVY, LIGHT, heavy_count

#: relative tolerance of a mass comparison (masses are set exactly; this only absorbs the
#: decimal round trip of an input script)
MASS_RTOL = 1.0e-9


class InventoryError(SimulationError):
    """The species counts or masses of a run are not the configured ones."""


@dataclass(frozen=True)
class Inventory:
    """Counts of base, light, heavy and tracer particles and the masses of the last two."""

    base: int
    light: int
    heavy: int
    heavy_mass: float
    tracers: int = 0
    tracer_mass: float = float("nan")

    def describe(self) -> str:
        text = f"{self.light} light (mass 1), {self.heavy} heavy"
        if self.heavy:
            text += f" (mass {self.heavy_mass:g})"
        if self.tracers:
            text += f", {self.tracers} tracers (mass {self.tracer_mass:g})"
        return f"{text}, {self.base} base"


def expected(case, n_base: int, n_flow: int, heavy_assigned: bool = True,
             tracers: int = 0) -> Inventory:
    """The configured inventory of ``case`` with ``n_flow`` flowing particles: round(f_T N)
    heavy of mass m_H in a mixture once its heavy masses are assigned (``heavy_assigned``),
    else none; ``tracers`` light particles of mass m_H within a tracer window."""
    n_heavy = heavy_count(case, n_flow) if heavy_assigned else 0
    return Inventory(base=n_base, light=n_flow - n_heavy - tracers, heavy=n_heavy,
                     heavy_mass=float(case.mass_ratio) if n_heavy else float("nan"),
                     tracers=tracers,
                     tracer_mass=float(case.mass_ratio) if tracers else float("nan"))


def problems(want: Inventory, types: np.ndarray, masses: np.ndarray) -> list[str]:
    """What differs between ``want`` and the atoms' ``types`` and ``masses`` (empty: none)."""
    types, masses = np.asarray(types), np.asarray(masses, dtype=float)
    found = []

    def is_mass(values, mass):
        return np.isclose(values, mass, rtol=MASS_RTOL, atol=0.0)

    counts = {name: int(np.count_nonzero(types == t))
              for name, t in (("base", BASE), ("light", LIGHT), ("heavy", HEAVY))}
    unknown = int(types.size - sum(counts.values()))
    if unknown:
        found.append(f"{unknown} atoms of a type other than 1, 2, 3")
    if counts["base"] != want.base:
        found.append(f"{counts['base']} base particles, configured {want.base}")
    if not is_mass(masses[types == BASE], 1.0).all():
        found.append("base particles with a mass other than 1")
    if counts["heavy"] != want.heavy:
        found.append(f"{counts['heavy']} heavy particles (type 2), configured {want.heavy}")
    heavy_masses = masses[types == HEAVY]
    if heavy_masses.size and not is_mass(heavy_masses, want.heavy_mass).all():
        found.append(f"heavy masses {np.unique(heavy_masses)}, configured {want.heavy_mass:g}")
    light_masses = masses[types == LIGHT]
    unit = is_mass(light_masses, 1.0)
    n_tracers = int(light_masses.size - np.count_nonzero(unit))
    if n_tracers != want.tracers:
        found.append(f"{n_tracers} light particles (type 1) with a mass other than 1, "
                     f"configured {want.tracers} tracers")
    elif n_tracers and not is_mass(light_masses[~unit], want.tracer_mass).all():
        found.append(f"tracer masses {np.unique(light_masses[~unit])}, configured "
                     f"{want.tracer_mass:g}")
    return found


def check(name: str, where: str, step: int, want: Inventory, types, masses) -> None:
    """Raise :class:`InventoryError` unless the atoms hold the inventory ``want``."""
    found = problems(want, types, masses)
    if found:
        raise InventoryError(f"{name}: the species inventory {where} (step {step}) is not the "
                             f"configured one ({want.describe()}): {'; '.join(found)}. The "
                             "case stops here; its checkpoints are kept")


def attributes(want: Inventory, checks: int, suffix: str = "") -> dict:
    """Fields-file attributes of an inventory that passed ``checks`` checks (``suffix``: a
    bracket start's, e.g. ``_predicted_above``)."""
    return {f"inventory_light_particles{suffix}": int(want.light + want.tracers),
            f"inventory_heavy_particles{suffix}": int(want.heavy),
            f"inventory_heavy_mass{suffix}": float(want.heavy_mass),
            f"inventory_base_particles{suffix}": int(want.base),
            f"inventory_checks{suffix}": int(checks)}
