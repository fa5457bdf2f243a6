"""The final configuration of a start, gathered from LAMMPS (:mod:`analysis.fields.snapshot`).

Every rank gets the whole system (``gather_atoms``, ordered by atom ID); the box is LAMMPS'
(``extract_box``), the time the start's simulated time.
"""

from __future__ import annotations

import numpy as np

from analysis.dem.extract import gather


def capture(lmp, time: float) -> dict:
    """Species type, position, velocity and radius of every atom (by ID), the box and
    ``time``, as :func:`analysis.fields.snapshot.snapshot_dataset` takes them."""
    box_low, box_high = lmp.extract_box()[:2]
    n = int(lmp.get_natoms())
    return {"ids": np.arange(1, n + 1), "type": gather(lmp, "type", integer=True),
            "position": gather(lmp, "x", count=3), "velocity": gather(lmp, "v", count=3),
            "radius": gather(lmp, "radius"), "time": float(time),
            "box_low": np.asarray(box_low, dtype=float),
            "box_high": np.asarray(box_high, dtype=float)}
