"""Reading LAMMPS data into numpy: per-atom arrays, fix and compute values, contact forces.

Every function takes the ``lammps`` handle of the driver; on several MPI ranks the gathers
return the whole system on every rank (LAMMPS' ``gather_atoms``, or an ``allgather`` of the
local contact lists).
"""

from __future__ import annotations

import numpy as np

#: LAMMPS' style and type codes of extract_compute / extract_fix
LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL = 0, 2
LMP_TYPE_SCALAR, LMP_TYPE_ARRAY = 0, 2


def gather(lmp, name: str, integer: bool = False, count: int = 1) -> np.ndarray:
    """Per-atom property ``name`` of every atom, ordered by atom ID (shape (N,) or (N, count))."""
    data = lmp.gather_atoms(name, 0 if integer else 1, count)
    array = np.ctypeslib.as_array(data)
    return array.reshape(-1, count) if count > 1 else array.copy()


def global_scalar(lmp, compute_id: str) -> float:
    """Global scalar of a compute."""
    return float(lmp.extract_compute(compute_id, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))


def fix_scalar(lmp, fix_id: str) -> float:
    """Global scalar of a fix (e.g. the last segment mean of fix ave/time)."""
    return float(lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, 0, 0))


def chunk_array(lmp, fix_id: str, n_rows: int, n_cols: int) -> np.ndarray:
    """The global array of a fix ave/chunk (rows: bins; columns: coordinate, count, values)."""
    out = np.empty((n_rows, n_cols))
    for i in range(n_rows):
        for j in range(n_cols):
            out[i, j] = lmp.extract_fix(fix_id, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, i, j)
    return out


def contact_force_split(lmp, comm, n_atoms: int) -> tuple[np.ndarray, np.ndarray, float]:
    """y components of the normal and tangential contact forces on every atom (by ID) and
    the largest overlap (d) of the current contacts.

    Reads the pair/local and property/local computes of ``contact_forces.lmp``: for each
    overlapping pair the normal and tangential force on its first atom; the second atom gets
    the opposite (Newton's third law).  With ``newton off`` a pair across a subdomain
    boundary is listed by both ranks; it is counted once.
    """
    forces = lmp.numpy.extract_compute("pair_forces", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    atoms = lmp.numpy.extract_compute("pair_atoms", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    forces = np.zeros((0, 7)) if forces is None else np.atleast_2d(np.asarray(forces))
    atoms = np.zeros((0, 2)) if atoms is None else np.atleast_2d(np.asarray(atoms))
    if comm is not None:
        forces = np.concatenate(comm.allgather(forces))
        atoms = np.concatenate(comm.allgather(atoms))
    normal = np.zeros(n_atoms + 1)
    tangential = np.zeros(n_atoms + 1)
    max_overlap = 0.0
    if len(atoms):
        ids = atoms.astype(np.int64)
        key = np.minimum(ids[:, 0], ids[:, 1]) * (n_atoms + 1) + np.maximum(ids[:, 0], ids[:, 1])
        _, unique_rows = np.unique(key, return_index=True)
        ids, forces = ids[unique_rows], forces[unique_rows]
        np.add.at(normal, ids[:, 0], forces[:, 1])
        np.add.at(normal, ids[:, 1], -forces[:, 1])
        np.add.at(tangential, ids[:, 0], forces[:, 4])
        np.add.at(tangential, ids[:, 1], -forces[:, 4])
        max_overlap = float(1.0 - forces[:, 6].min())
    return normal[1:], tangential[1:], max_overlap
