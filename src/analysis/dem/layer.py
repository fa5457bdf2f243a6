"""Construction of the flowing layer of a new case (§2) and the heavy masses of a warm start.

A new layer: N = φ_nominal L_x L_z H / V_p flowing particles on a cubic lattice above the
frozen rough base, with small random velocities, in a box whose lid lies far above the
layer.  Which lattice sites hold heavy particles depends on the case's initial arrangement:
the round(f_T N) highest (heavy on top, the paper's start), the lowest, random ones, or
drawn from the continuum prediction f(y) (a warm start, :func:`predicted_order`).  A flowing
warm start spins up light only; :func:`assign_heavy_by_height` then draws the heavy masses by
the particles' heights in the flowing layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.continuum import predict
from analysis.dem.case import ChuteCase, flowing_particle_count
from analysis.dem.extract import gather
from analysis.dem.fragments import render
from analysis.dem.targeted import (
    TARGETED_ARRANGEMENTS,
    case_prediction,
    scaled_separation,
    targeted_heavy,
)

#: side (d) of the cubic lattice of a new layer: just over one diameter, so no two
#: particles touch at the start
LATTICE_SPACING = 1.1
#: height (d) of the lowest lattice row above y = 0 (the highest base-particle centre):
#: one lattice spacing, clear of the base's bumps
FIRST_ROW_HEIGHT = 1.1
#: the box's floor lies this far (d) below the lowest base-particle centre (half a
#: diameter plus a margin, so no base particle touches the fixed boundary)
FLOOR_MARGIN = 0.6
#: the lid (a reflecting wall) lies at this multiple of H, or ...
LID_OVER_HEIGHT = 2.5
#: ... this far (d) above the highest lattice row, whichever is higher: far above the
#: free surface of the flowing layer, which it should never touch
LID_MARGIN = 3.0
#: each velocity component of a new flowing particle is uniform in ±this ((g d)^½): enough
#: to break the lattice's symmetry, small against the flow's velocities
INITIAL_SPEED = 0.5
#: type numbers of the LAMMPS input (chute_box.lmp)
LIGHT, HEAVY, BASE = 1, 2, 3


@dataclass
class Layer:
    """Particle counts and box of the layer in LAMMPS (``lattice_top``: NaN when read)."""

    n_base: int
    n_flow: int
    n_heavy: int
    y_high: float
    lattice_top: float = float("nan")


def lattice_sites(length_x: float, length_z: float, n_atoms: int, y_first: float,
                  rng: np.random.Generator) -> np.ndarray:
    """n_atoms centres on a cubic lattice of side :data:`LATTICE_SPACING`, filled from the
    bottom up; the sites of the last, partly filled row are chosen at random."""
    nx = int(length_x // LATTICE_SPACING)
    nz = int(length_z // LATTICE_SPACING)
    if nx < 1 or nz < 1:
        raise ValueError(f"box {length_x} x {length_z} is too small for a lattice of "
                         f"{LATTICE_SPACING} d")
    per_layer = nx * nz
    n_layers = int(math.ceil(n_atoms / per_layer))
    ix, iz = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    sites = []
    for layer in range(n_layers):
        layer_sites = np.column_stack([
            (ix.ravel() + 0.5) * length_x / nx,
            np.full(per_layer, y_first + layer * LATTICE_SPACING),
            (iz.ravel() + 0.5) * length_z / nz,
        ])
        sites.append(layer_sites)
    sites = np.concatenate(sites)
    last_layer = sites[(n_layers - 1) * per_layer:]
    keep_last = n_atoms - (n_layers - 1) * per_layer
    chosen = rng.choice(per_layer, size=keep_last, replace=False)
    return np.concatenate([sites[: (n_layers - 1) * per_layer], last_layer[np.sort(chosen)]])


def box_top(height: float, lattice_top: float) -> float:
    """Height of the lid (see :data:`LID_OVER_HEIGHT`, :data:`LID_MARGIN`)."""
    return max(LID_OVER_HEIGHT * height, lattice_top + LID_MARGIN)


def heavy_count(case: ChuteCase, n_flow: int) -> int:
    """round(f_T N) heavy particles in a mixture, none otherwise."""
    return int(round(case.heavy_fraction * n_flow)) if case.study == "mixture" else 0


def predicted_order(case: ChuteCase, heights: np.ndarray, n_heavy: int,
                    rng: np.random.Generator) -> np.ndarray:
    """Warm start: heavy particles drawn from the continuum prediction f(y) (§4.3).

    The k-th lowest of N particles sits near height H (k + ½)/N in a layer of uniform
    density (a settled lattice, or a flowing layer), so particle k is heavy with a
    probability proportional to f_pred at that height, shifted down by
    ``case.profile_shift`` (f_pred(y + shift)); exactly n_heavy are drawn (without
    replacement).  Returns the particle order with the heavy ones last.
    """

    n = len(heights)
    if n_heavy == 0 or n_heavy == n:
        return rng.permutation(n)
    prediction = predict(case.theta_deg, case.mass_ratio, case.heavy_fraction, case.height,
                         b=case.warm_start_b, c=case.warm_start_c)
    by_height = np.lexsort((rng.random(n), heights))
    settled = case.height * (np.arange(n) + 0.5) / n + case.profile_shift
    weights = np.interp(settled, prediction["y"].values, prediction["heavy_fraction"].values)
    weights = np.clip(weights, 1e-12, None)
    heavy = rng.choice(n, size=n_heavy, replace=False, p=weights / weights.sum())
    is_heavy = np.zeros(n, dtype=bool)
    is_heavy[by_height[heavy]] = True
    return np.concatenate([np.flatnonzero(~is_heavy), np.flatnonzero(is_heavy)])


def initial_order(case: ChuteCase, heights: np.ndarray, n_heavy: int,
                  rng: np.random.Generator) -> np.ndarray:
    """Order of the lattice sites with the heavy ones last, by the initial arrangement."""
    n_flow = len(heights)
    if case.initial_arrangement == "heavy_on_top":
        return np.lexsort((rng.random(n_flow), heights))  # by height, ties random
    if case.initial_arrangement == "heavy_on_bottom":
        return np.lexsort((rng.random(n_flow), -heights))
    if case.initial_arrangement == "predicted":
        return predicted_order(case, heights, n_heavy, rng)
    # mixed; a flowing start spins up light only (heavy masses come later)
    return rng.permutation(n_flow)


def build_new_layer(lmp, case: ChuteCase, base_positions: np.ndarray,
                    rng: np.random.Generator) -> Layer:
    """Create the box, the base and the flowing particles of a new case in LAMMPS."""
    n_flow = flowing_particle_count(case)
    if n_flow < 1:
        raise ValueError(f"case {case.name}: the layer holds no particles")
    sites = lattice_sites(case.length_x, case.length_z, n_flow, FIRST_ROW_HEIGHT, rng)
    lattice_top = float(sites[:, 1].max())
    n_heavy = heavy_count(case, n_flow)
    order = initial_order(case, sites[:, 1], n_heavy, rng)
    types = np.full(n_flow, LIGHT, dtype=int)
    if n_heavy and not case.flowing_start:
        types[order[n_flow - n_heavy:]] = HEAVY
    y_low = float(base_positions[:, 1].min()) - FLOOR_MARGIN
    y_high = box_top(case.height, lattice_top)
    lmp.commands_string(render("chute_box", length_x=float(case.length_x),
                               length_z=float(case.length_z), y_low=y_low, y_high=y_high))
    n_base = len(base_positions)
    all_x = np.concatenate([base_positions, sites])
    all_types = np.concatenate([np.full(n_base, BASE), types])
    velocities = np.zeros_like(all_x)
    velocities[n_base:] = rng.uniform(-INITIAL_SPEED, INITIAL_SPEED, size=(n_flow, 3))
    ids = np.arange(1, len(all_x) + 1)
    lmp.create_atoms(len(all_x), ids.tolist(), all_types.tolist(),
                     all_x.ravel().tolist(), velocities.ravel().tolist())
    if lmp.get_natoms() != len(all_x):
        raise RuntimeError(f"LAMMPS created {lmp.get_natoms()} of {len(all_x)} atoms: "
                           "some positions lie outside the box")
    lmp.commands_string(render("particle_properties", mass_ratio=case.mass_ratio))
    return Layer(n_base=n_base, n_flow=n_flow, n_heavy=n_heavy, y_high=y_high,
                 lattice_top=lattice_top)


def read_layer(lmp, restart_file: str, case: ChuteCase) -> Layer:
    """Read a saved state (:file:`read_state.lmp`) and count its particles.

    ``n_heavy`` is the *configured* count of ``case`` (:func:`heavy_count`), not the count
    of type-2 atoms in the file: a flowing warm start saved in its light-only spin-up holds
    none yet and must still give round(f_T N) heavy masses after it (issue 32; the driver
    checks the atoms against the configuration, :mod:`.inventory`)."""
    lmp.commands_string(render("read_state", restart_file=restart_file))
    types = gather(lmp, "type", integer=True)
    n_flow = int(np.count_nonzero(types != BASE))
    return Layer(n_base=int(np.count_nonzero(types == BASE)), n_flow=n_flow,
                 n_heavy=heavy_count(case, n_flow), y_high=float(lmp.extract_box()[1][1]))


def flowing_order(case: ChuteCase, heights: np.ndarray, n_heavy: int,
                  rng: np.random.Generator) -> np.ndarray:
    """Order of the flowing particles (by their ``heights`` after the light-only spin-up)
    with the ones that become heavy last: the lowest for ``heavy_on_bottom_flowing`` (ties
    at random), else drawn from the prediction (:func:`predicted_order`)."""
    if case.initial_arrangement == "heavy_on_bottom_flowing":
        return np.lexsort((rng.random(len(heights)), -np.asarray(heights)))
    return predicted_order(case, heights, n_heavy, rng)


def assign_heavy_by_height(lmp, case: ChuteCase, n_heavy: int,
                           rng: np.random.Generator) -> dict:
    """Flowing warm start: after the light-only spin-up, the heavy masses go to the
    particles drawn by height from the prediction (:func:`predicted_order`), for
    ``heavy_on_bottom_flowing`` to the lowest ones (ties at random), and for a targeted
    start (:mod:`analysis.dem.targeted`) to a set drawn so that its Δy/ȳ equals the case's
    ``target_ratio``.  Returns what the assignment placed: ``assigned_ratio`` (Δy/ȳ of the
    particles as assigned) and, for a targeted start, ``target_ratio`` and ``target_shift``."""
    x = gather(lmp, "x", count=3)
    types = gather(lmp, "type", integer=True)
    flow = np.flatnonzero(types != BASE)
    heights = x[flow, 1]
    record = {}
    if case.initial_arrangement in TARGETED_ARRANGEMENTS:
        is_heavy, ratio, shift = targeted_assignment(case, heights, n_heavy, rng)
        record.update(target_ratio=float(case.target_ratio), target_shift=float(shift))
        chosen = np.flatnonzero(is_heavy)
    else:
        order = flowing_order(case, heights, n_heavy, rng)
        chosen = order[len(flow) - n_heavy:]
    is_heavy = np.zeros(len(flow), dtype=bool)
    is_heavy[chosen] = True
    record["assigned_ratio"] = scaled_separation(heights, is_heavy)
    types[flow[chosen]] = HEAVY
    lmp.scatter_atoms("type", 0, 1, np.ctypeslib.as_ctypes(types.astype(np.int32)))
    lmp.commands_string(render("heavy_assignment", mass_ratio=case.mass_ratio))
    return record


def targeted_assignment(case: ChuteCase, heights: np.ndarray, n_heavy: int,
                        rng: np.random.Generator):
    """The heavy set of a targeted start (:func:`analysis.dem.targeted.targeted_heavy`) from
    the case's prediction (its b, c and fitted rheology)."""
    if case.target_ratio is None:
        raise ValueError(f"case {case.name}: a targeted start needs its target_ratio "
                         "(analysis.dem.bracket.side_cases sets it)")
    return targeted_heavy(heights, n_heavy, case_prediction(case), case.target_ratio, rng)
