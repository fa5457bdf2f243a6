"""Rough base of the chute (§2): a frozen slice of a random close packing.

:func:`generate_base` pours frictionless, dissipative spheres into a box periodic in x and z
(``lammps_inputs/base_packing.lmp``), lets them settle into a random close packing
(φ ≈ 0.64) and cuts a slab of the requested thickness (1.2 d in the paper) from the middle of
the pile.  The slab is shifted so that the highest centre lies at y = 0; the flowing layer
sits above it and all DEM fields measure y from this plane.  The packing is reproducible for
a given seed and box, and is cached by the workflow as ``resources/base/<box>_seed<seed>.npz``.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np

from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.files import atomic_path
from analysis.dem.fragments import render
from analysis.dem.lammps_loader import new_lammps

RANDOM_CLOSE_PACKING = 0.64
#: what a base file must hold for the cases that read it (see :func:`generate_base`)
BASE_KEYS = ("positions", "pile_packing_fraction")


class BaseCacheError(ValueError):
    """A base-packing file that cannot be read: the message names it and says what to do."""


def packing_fraction_of_slab(y_centres: np.ndarray, y_low: float, y_high: float,
                             area: float) -> float:
    """Number density of centres in [y_low, y_high) times the particle volume (d = 1)."""
    inside = np.count_nonzero((y_centres >= y_low) & (y_centres < y_high))
    return inside * PARTICLE_VOLUME / (area * (y_high - y_low))


#: time step of the settling pile, (d/g)^½ (its particles are softer than the flow's)
PILE_TIMESTEP = 2.0e-4


def pile_work(length_x: float, length_z: float, pile_depth: float = 7.0,
              settle_time: float = 40.0) -> tuple[int, int]:
    """Particles and steps of the settling pile of :func:`generate_base`."""
    n_atoms = int(math.ceil(RANDOM_CLOSE_PACKING * length_x * length_z * pile_depth
                            / PARTICLE_VOLUME))
    return n_atoms, int(settle_time / PILE_TIMESTEP)


def expected_slab_particles(length_x: float, length_z: float, thickness: float) -> int:
    """Particles of a base slab at random close packing (before it is cut)."""
    return int(round(RANDOM_CLOSE_PACKING * length_x * length_z * thickness / PARTICLE_VOLUME))


def generate_base(length_x: float, length_z: float, seed: int, thickness: float = 1.2,
                  pile_depth: float = 7.0, settle_time: float = 40.0) -> dict:
    """Make a random close packing and cut the base slab from it.

    Returns a dict with ``positions`` (N, 3) of the slab (y in [-thickness, 0]),
    ``pile_packing_fraction`` (φ of the pile's bulk, 1.5 d away from floor and top),
    ``slab_packing_fraction``, ``thickness`` and the inputs.
    """
    if length_x <= 2 or length_z <= 2:
        raise ValueError(f"base box must be larger than 2 d, got {length_x} x {length_z}")
    if not 0 < thickness < pile_depth - 3.0:
        raise ValueError(f"thickness must be in (0, pile_depth - 3), got {thickness}")
    area = length_x * length_z
    n_atoms, n_steps = pile_work(length_x, length_z, pile_depth, settle_time)
    pour_height = 0.5 + n_atoms * PARTICLE_VOLUME / (0.2 * area)  # loose: φ ≈ 0.2
    timestep = PILE_TIMESTEP
    lmp = new_lammps()
    try:
        lmp.commands_string(render(
            "base_packing", length_x=float(length_x), length_z=float(length_z),
            box_height=float(pour_height + 2.0), pour_height=float(pour_height),
            n_atoms=n_atoms, seed=int(seed), drag=0.5, timestep=timestep))
        lmp.command(f"run {n_steps}")
        nlocal = lmp.extract_global("nlocal")
        if lmp.get_natoms() != n_atoms or nlocal != n_atoms:
            raise RuntimeError(f"inserted {lmp.get_natoms()} of {n_atoms} base particles")
        positions = lmp.numpy.extract_atom("x")[:nlocal].copy()
        kinetic = lmp.extract_compute("ke", 0, 0) / n_atoms
    finally:
        lmp.close()
    y = positions[:, 1]
    top = float(np.quantile(y, 0.98))
    pile_fraction = packing_fraction_of_slab(y, 1.5, top - 1.5, area)
    middle = 0.5 * top
    slab = positions[(y >= middle - 0.5 * thickness) & (y <= middle + 0.5 * thickness)].copy()
    slab[:, 1] -= slab[:, 1].max()
    # LAMMPS re-wraps periodic coordinates only at re-neighbouring: wrap them here
    slab[:, 0] %= length_x
    slab[:, 2] %= length_z
    return {
        "positions": slab,
        "pile_packing_fraction": pile_fraction,
        "slab_packing_fraction": len(slab) * PARTICLE_VOLUME / (area * thickness),
        "thickness": float(thickness),
        "length_x": float(length_x),
        "length_z": float(length_z),
        "seed": int(seed),
        "final_kinetic_energy_per_particle": float(kinetic),
    }


def save_base(base: dict, path: str | Path) -> None:
    """Write the base to ``path`` (.npz), complete or not at all (:mod:`analysis.core.files`)."""
    with atomic_path(path) as tmp:
        np.savez(tmp, **{k: np.asarray(v) for k, v in base.items()})


def load_base(path: str | Path) -> dict:
    """The base written by :func:`save_base`.

    A damaged file (truncated, overwritten, not an npz of a base) raises
    :class:`BaseCacheError` naming it: the file is an input shared by every case of its
    box and seed, made by its own workflow rule, so a case does not rebuild it behind
    Snakemake's back (other jobs may be reading it); deleting it makes the next run rebuild
    the same packing from the same seed.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise BaseCacheError(_damaged(path, f"unreadable ({error})")) from error
    missing = [k for k in BASE_KEYS if k not in out]
    if missing:
        raise BaseCacheError(_damaged(path, f"no {', '.join(missing)}"))
    positions = out["positions"]
    if positions.ndim != 2 or positions.shape[1] != 3 or not np.all(np.isfinite(positions)):
        raise BaseCacheError(_damaged(path, f"positions of shape {positions.shape} are not "
                                            "finite (N, 3) coordinates"))
    for key in list(out):
        if out[key].ndim == 0:
            out[key] = out[key].item()
    return out


def _damaged(path: Path, reason: str) -> str:
    return (f"base packing {path} is damaged: {reason}. Delete it and run again: the workflow "
            "rebuilds it (the same packing, from the same seed)")
