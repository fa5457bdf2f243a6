"""Has a flowing layer ordered into planes?  A bin-independent measure per snapshot.

A dense layer in a small periodic box can order into close-packed planes parallel to the
base that slide over each other with little exchange (the committed reference's 6 d × 6 d,
H = 25 mixture did: its 1 d bins alias planes about 0.85 d apart into a φ that oscillates
between 0.51 and 0.72 with D/γ̇ five times smaller than in the base flows).  Such a layer is
not the paper's flow (§2: a disordered dense flow), so it is never certified and never
enters a fit.  Two measures of one snapshot, over the bulk (``bulk_exclusion`` from the base
and from the free surface):

* **layering amplitude** ψ_y: the bulk is cut into windows of ``window`` d along y; in
  each, the largest over plane spacings a ∈ [0.70, 1.05] d of the structure factor
  amplitude |(1/N_W) Σ_j exp(2πi y_j / a)|, then the mean over the windows.  For
  disordered centres it is of order 1/√N_W (about 0.1-0.2 for the ~120 centres of a 3 d
  window of a 6 d box); for planes of spacing a with a jitter σ it is
  exp(-(2πσ/a)²/2), about 0.6 for the reference's ordered layer (estimated from the
  modulation of its 1 d bins) and 1 for perfect planes.  No bins: nothing to alias.
* **bond order** q̄6: the mean over the bulk particles of the Lechner-Dellago averaged
  Steinhardt q6 with the 12 nearest neighbours (freud; x and z periodic): about 0.15 in the
  disordered flows measured here, 0.3-0.5 for close-packed crystals.

A case is ``ordered`` when the median ψ_y of :data:`PERSISTENCE` consecutive records (one
per equilibration segment and production block) exceeds :data:`LAYERING_THRESHOLD`
(:func:`ordering_status`); the first record of that run dates the onset.
"""

from __future__ import annotations

import math

import numpy as np

#: ψ_y above which a layer counts as ordered into planes (for the running median of
#: :data:`PERSISTENCE` records): between the disordered layers measured (6 d box, H = 25,
#: 2 x 150 snapshots, benchmarks/ordering_box.py: single snapshots 0.14-0.37, median 0.195,
#: 99th percentile 0.30; running medians of 5 at most 0.25; uniformly random centres
#: 0.14-0.18) and the ≈ 0.6 of the reference's ordered 6 d layer; a synthetic test holds
#: both sides (tests/test_ordering.py)
LAYERING_THRESHOLD = 0.35
#: consecutive records whose median must exceed the threshold: a single snapshot's ψ_y is
#: noisy (a 3 d window of a 6 d box holds ~120 centres), an ordered layer stays ordered
PERSISTENCE = 5
#: width (d) of the windows of the layering amplitude: several planes, few enough particles
#: per window that a slow drift of the plane spacing does not wash the phase out
LAYERING_WINDOW = 3.0
#: plane spacings (d) searched: close-packed planes lie sqrt(2/3) d ≈ 0.82 d apart, square
#: ones 1 d; compressed or dilated layers a little closer or further
PLANE_SPACINGS = np.arange(0.70, 1.0501, 0.005)
#: neighbours of the bond-order parameter (the close-packed coordination)
NEIGHBOURS = 12
#: the statuses of :func:`ordering_status`
ORDERED, DISORDERED, NOT_MEASURED = "ordered", "disordered", "not_measured"


def layering_amplitude(y, window: float = LAYERING_WINDOW,
                       spacings=PLANE_SPACINGS) -> tuple[float, int]:
    """ψ_y of the heights ``y`` (d) of the bulk particles, and the mean number of particles
    per window.  NaN (and 0) when no window holds 10 particles.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> planes = np.repeat(np.arange(3.0, 22.0, 0.82), 40) + rng.normal(0, 0.05, 40 * 24)
    >>> round(layering_amplitude(planes)[0], 1)
    0.9
    >>> layering_amplitude(rng.uniform(3.0, 22.0, 40 * 24))[0] < LAYERING_THRESHOLD
    True
    """
    y = np.sort(np.asarray(y, dtype=float))
    if y.size == 0:
        return math.nan, 0
    wavenumbers = 2 * np.pi / np.asarray(spacings)[:, None]
    amplitudes, counts = [], []
    for start in np.arange(y[0], y[-1] - window + 1e-9, window):
        inside = y[(y >= start) & (y < start + window)]
        if inside.size < 10:
            continue
        phases = np.exp(1j * wavenumbers * inside[None, :])
        amplitudes.append(float(np.abs(phases.mean(axis=1)).max()))
        counts.append(inside.size)
    if not amplitudes:
        return math.nan, 0
    return float(np.mean(amplitudes)), int(round(np.mean(counts)))


def bond_order(positions, length_x: float, length_z: float, select) -> dict:
    """Mean local q6 and averaged q̄6 (:data:`NEIGHBOURS` nearest neighbours) of the
    particles ``select`` (a boolean mask) among ``positions`` (every flowing particle, so
    that the selected ones have their true neighbours); x and z periodic, y open."""
    import freud  # noqa: PLC0415 - a compiled library loaded only where the measure runs

    pos = np.asarray(positions, dtype=float).copy()
    low, high = pos[:, 1].min(), pos[:, 1].max()
    pos[:, 0] = np.mod(pos[:, 0], length_x) - 0.5 * length_x
    pos[:, 2] = np.mod(pos[:, 2], length_z) - 0.5 * length_z
    pos[:, 1] -= 0.5 * (low + high)
    box = freud.box.Box(Lx=length_x, Ly=high - low + 10.0, Lz=length_z)
    box.periodic_y = False
    result = {}
    for name, average in (("q6", False), ("q6_averaged", True)):
        steinhardt = freud.order.Steinhardt(6, average=average)
        steinhardt.compute((box, pos), neighbors={"num_neighbors": NEIGHBOURS})
        values = np.asarray(steinhardt.particle_order)[np.asarray(select, dtype=bool)]
        result[name] = float(np.nanmean(values)) if values.size else math.nan
    return result


def ordering_record(positions, length_x: float, length_z: float,
                    bulk_exclusion: float = 3.0) -> dict:
    """Both measures of one snapshot of the flowing particles (``positions``, (N, 3)); the
    surface is the 99th percentile of their heights."""
    pos = np.asarray(positions, dtype=float)
    y = pos[:, 1]
    surface = float(np.quantile(y, 0.99))
    bulk = (y > bulk_exclusion) & (y < surface - bulk_exclusion)
    amplitude, per_window = layering_amplitude(y[bulk])
    order = bond_order(pos, length_x, length_z, bulk) if bulk.sum() > NEIGHBOURS else \
        {"q6": math.nan, "q6_averaged": math.nan}
    return {"layering_amplitude": amplitude, "layering_window_particles": per_window,
            "bond_order": order["q6_averaged"], "bond_order_local": order["q6"],
            "bulk_particles": int(bulk.sum()), "surface_height": surface}


def ordering_status(amplitudes, times=None, threshold: float = LAYERING_THRESHOLD,
                    persistence: int = PERSISTENCE) -> tuple[str, float]:
    """(status, onset) of a series of ψ_y records: ``ordered`` when the median of some
    ``persistence`` consecutive finite records (of all of them, while fewer) exceeds
    ``threshold`` (onset: the ``times`` entry of the first record of the first such run,
    else its index), ``disordered`` when none does, ``not_measured`` without a finite
    record."""
    values = np.asarray(amplitudes, dtype=float)
    keep = np.flatnonzero(np.isfinite(values))
    if keep.size == 0:
        return NOT_MEASURED, math.nan
    width = min(persistence, keep.size)
    for start in range(keep.size - width + 1):
        if np.median(values[keep[start:start + width]]) > threshold:
            first = int(keep[start])
            return ORDERED, float(times[first]) if times is not None else float(first)
    return DISORDERED, math.nan
