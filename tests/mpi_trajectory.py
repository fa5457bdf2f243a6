"""Helper of tests/test_mpi.py, run as ``[mpiexec -n N] python tests/mpi_trajectory.py BASE OUT``:
a small mixture chute through :class:`analysis.dem.chute.ChuteSimulation` on however many
ranks it is started with; after a fixed number of steps rank 0 saves positions, velocities
and the driver's gathered contact-force split (the collective calls of the production
samples) to OUT (.npz)."""

import sys

import numpy as np

from analysis.dem import extract
from analysis.dem.base import load_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import ChuteSimulation

STEPS = (500, 3000)


def main(base_file: str, out: str) -> None:
    base = load_base(base_file)
    case = ChuteCase(name="mpi-trajectory", study="mixture", theta_deg=25.0, height=6.0,
                     length_x=6.0, length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5, seed=7,
                     protocol=Protocol())
    sim = ChuteSimulation(case, base_positions=base["positions"])
    try:
        sim.set_inclination(30.0)
        result, done = {"ranks": 1 if sim.comm is None else sim.comm.Get_size()}, 0
        for steps in STEPS:
            sim.run(steps - done)
            done = steps
            normal, tangential = sim.contact_force_split()
            result.update({f"x{steps}": extract.gather(sim.lmp, "x", count=3),
                           f"v{steps}": extract.gather(sim.lmp, "v", count=3),
                           f"omega{steps}": extract.gather(sim.lmp, "omega", count=3),
                           f"normal{steps}": normal, f"tangential{steps}": tangential,
                           f"overlap{steps}": sim.max_overlap,
                           f"energy{steps}": sim.kinetic_energy_per_particle()})
        if sim.rank == 0:
            np.savez(out, **result)
    finally:
        sim.close()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
