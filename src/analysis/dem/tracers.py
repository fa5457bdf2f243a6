"""The tracer protocol of the drag study (§2, §4.1).

In each production block of a tracer case (a steady base flow read from its restart file):
after ``separation_time`` of plain flow, ``per_run`` light particles in a slab one diameter
thick at height y0, at least ``min_separation`` apart in the x–z plane (periodic), get the
mass m_H; ``discard_time`` lets them adjust, then for ``record_time`` their sinking velocity
and the normal and tangential contact forces on them are recorded (every
``sample_steps`` steps); then they become light again.  The drag fit
(:mod:`analysis.fits.drag`) reads the records.
"""

from __future__ import annotations

import numpy as np

from analysis.dem.case import TracerSetup
from analysis.dem.extract import gather
from analysis.dem.fragments import render

#: tracers are chosen among the particles within this distance (d) of y0: a slab one
#: diameter thick
SLAB_HALF_THICKNESS = 0.5


def select_tracers(positions: np.ndarray, n_base: int, tracer: TracerSetup,
                   lengths: np.ndarray, n_wanted: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of up to ``n_wanted`` flowing particles in the slab at y0, in random order,
    each at least ``min_separation`` (x–z distance, periodic box ``lengths``) from the
    others."""
    flow_idx = np.flatnonzero(np.arange(len(positions)) >= n_base)
    y = positions[flow_idx, 1]
    candidates = flow_idx[np.abs(y - tracer.height) <= SLAB_HALF_THICKNESS]
    rng.shuffle(candidates)
    chosen = []
    for idx in candidates:
        xz = positions[idx, [0, 2]]
        ok = True
        for other in chosen:
            delta = np.abs(xz - positions[other, [0, 2]])
            delta = np.minimum(delta, lengths - delta)
            if np.hypot(*delta) < tracer.min_separation:
                ok = False
                break
        if ok:
            chosen.append(idx)
        if len(chosen) == n_wanted:
            break
    if not chosen:
        raise RuntimeError(f"no particle found in the tracer slab at y0 = {tracer.height}")
    return np.asarray(chosen)


def set_masses(lmp, atom_ids, mass: float) -> None:
    """Give the atoms ``atom_ids`` the mass ``mass`` (:file:`tracer_mass.lmp`)."""
    for atom_id in atom_ids:
        lmp.commands_string(render("tracer_mass", atom_id=int(atom_id), mass=mass))


def tracer_block(sim, block: int, sample_steps: int, samples_per_block: int, sample, advance) -> dict:
    """One block of the tracer protocol on the driver ``sim`` (a :class:`.chute.ChuteSimulation`).

    ``sample()`` takes the block's regular per-atom sample (mean square displacement,
    fluctuations, contact forces) and returns the positions; ``advance(steps)`` reports
    progress.  Returns the block's tracer records.
    """
    tracer, case = sim.case.tracer, sim.case
    sample_time = sample_steps * sim.timestep
    sep_samples = int(round(tracer.separation_time / sample_time))
    discard_samples = int(round(tracer.discard_time / sample_time))
    record_samples = samples_per_block - sep_samples - discard_samples
    if record_samples < 1:
        raise ValueError(f"{case.name}: tracer record_time is shorter than one sample")

    def run_and_sample():
        sim.run(sample_steps, pre=False)
        advance(sample_steps)
        return sample()

    positions = None
    for _ in range(sep_samples):
        positions = run_and_sample()
    if positions is None:
        positions = gather(sim.lmp, "x", count=3)
    lengths = np.array([case.length_x, case.length_z])
    if tracer.per_run is None:
        raise ValueError(f"{case.name}: the tracer setup has no per_run (the campaign sets the "
                         "paper's dilution for the box; give it when building a TracerSetup)")
    chosen = select_tracers(positions, sim.layer.n_base, tracer, lengths, tracer.per_run,
                            sim.rng)
    chosen_ids = chosen + 1
    set_masses(sim.lmp, chosen_ids, case.mass_ratio)
    sim.run(0)
    # the configured count: fewer chosen (a slab without room for them) is an error too
    sim.check_inventory(f"in the tracer window of block {block}", tracers=tracer.per_run)
    for _ in range(discard_samples):
        positions = run_and_sample()
    start_y = positions[chosen, 1].copy()
    normal_sum = np.zeros(len(chosen))
    tangential_sum = np.zeros(len(chosen))
    velocity_sum = np.zeros(len(chosen))
    n_force = 0
    for _ in range(record_samples):
        remaining = sample_steps
        while remaining > 0:
            n = min(tracer.sample_steps, remaining)
            sim.run(n, pre=False)
            remaining -= n
            normal, tangential = sim.contact_force_split()
            normal_sum += normal[chosen]
            tangential_sum += tangential[chosen]
            velocity_sum += gather(sim.lmp, "v", count=3)[chosen, 1]
            n_force += 1
        advance(sample_steps)
        positions = sample()
    end_y = positions[chosen, 1].copy()
    record_time = record_samples * sample_steps * sim.timestep
    set_masses(sim.lmp, chosen_ids, 1.0)
    sim.run(0)
    sim.check_inventory(f"after the tracer window of block {block}")
    return {
        "block": np.full(len(chosen), block), "atom_id": chosen_ids,
        "initial_height": start_y, "final_height": end_y,
        "sinking_velocity": -(end_y - start_y) / record_time,
        "mean_velocity_y": velocity_sum / n_force,
        "contact_force_y_normal": normal_sum / n_force,
        "contact_force_y_tangential": tangential_sum / n_force,
        "record_time": record_time, "n_force_samples": n_force,
    }
