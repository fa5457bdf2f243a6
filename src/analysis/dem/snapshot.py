"""The final configuration of a start, gathered from LAMMPS (:mod:`analysis.fields.snapshot`).

Every rank gets the whole system (``gather_atoms``, ordered by atom ID); the box is LAMMPS'
(``extract_box``), the time the start's simulated time; positions are wrapped into the
periodic directions (x, z) of the box.
"""

from __future__ import annotations

import numpy as np

from analysis.dem.extract import gather


def capture(lmp, time: float) -> dict:
    """Species type, position, velocity and radius of every atom (by ID), the box and
    ``time``, as :func:`analysis.fields.snapshot.snapshot_dataset` takes them."""
    box_low, box_high = (np.asarray(corner, dtype=float) for corner in lmp.extract_box()[:2])
    n = int(lmp.get_natoms())
    position = gather(lmp, "x", count=3)
    # LAMMPS wraps atoms into the periodic box only when it rebuilds its neighbour lists:
    # between rebuilds an atom may lie up to half the skin outside; wrap x and z here
    for axis in (0, 2):
        length = box_high[axis] - box_low[axis]
        position[:, axis] = box_low[axis] + np.mod(position[:, axis] - box_low[axis], length)
    return {"ids": np.arange(1, n + 1), "type": gather(lmp, "type", integer=True),
            "position": position, "velocity": gather(lmp, "v", count=3),
            "radius": gather(lmp, "radius"), "time": float(time),
            "box_low": box_low, "box_high": box_high}
