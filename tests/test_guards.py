"""Guards during a run: refused time steps, NaN positions, overlaps, exploding energy and
lost atoms stop the run with a clear error and leave no output behind."""

import math

import numpy as np
import pytest
from conftest import PROJECT

from analysis.campaign.config import CaseSpec, case_config, load_config
from analysis.core.contact import ContactModel
from analysis.dem import extract
from analysis.dem.base import generate_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import ChuteSimulation
from analysis.dem.guards import SimulationError
from analysis.dem.run import run_case

#: every test here starts LAMMPS (directly or through a Snakemake run)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def base_positions():
    return generate_base(6.0, 6.0, seed=2, settle_time=15.0)["positions"]


def small_case(**contact):
    return ChuteCase(name="guard", study="base", theta_deg=25.0, height=4.0, length_x=6.0,
                     length_z=6.0, contact=ContactModel(**contact),
                     protocol=Protocol(spinup_time=0.2))


def test_time_step_above_a_twentieth_of_the_collision_time_is_refused(base_positions):
    with pytest.raises(ValueError) as error:
        ChuteSimulation(small_case(timestep_fraction=0.1), base_positions=base_positions)
    message = str(error.value)
    t_c = ContactModel().collision_time(1.0, 1.0)
    assert "t_c/20" in message and f"{t_c:.4g}" in message and f"{0.1 * t_c:.4g}" in message


@pytest.fixture
def simulation(base_positions):
    sim = ChuteSimulation(small_case(), base_positions=base_positions)
    sim.set_inclination(25.0)
    sim.run(10)
    yield sim
    sim.close()


def test_healthy_state_passes(simulation):
    simulation.check_health("in the test")


def test_overlap_above_five_percent_stops_the_run(simulation):
    first_id = simulation.n_base + 1  # first flowing particle (arrays are ordered by ID)
    x = extract.gather(simulation.lmp, "x", count=3)
    target = [float(v) for v in x[first_id - 1]]
    # put the next flowing particle 0.9 d from it, in the x direction
    simulation.lmp.command(f"set atom {first_id + 1} x {target[0] + 0.9!r} y {target[1]!r} "
                           f"z {target[2]!r}")
    simulation.run(0)
    with pytest.raises(SimulationError, match=r"overlap 0\.[1-9][0-9]* d exceeds 0.05 d"):
        simulation.check_health("in the test")


def test_exploding_kinetic_energy_stops_the_run(simulation):
    simulation.lmp.command(f"set atom {simulation.n_base + 1} vx 1.0e3")
    simulation.run(0)
    with pytest.raises(SimulationError, match="kinetic energy .* exploded"):
        simulation.check_health("in the test")


def test_nan_positions_stop_the_run(simulation):
    x = extract.gather(simulation.lmp, "x", count=3)
    x[simulation.n_base + 3, 1] = math.nan
    simulation.lmp.scatter_atoms("x", 1, 3, np.ctypeslib.as_ctypes(x.ravel()))
    with pytest.raises(SimulationError, match="NaN or infinite positions"):
        simulation.check_health("in the test")


def test_lost_atoms_stop_the_run(simulation):
    simulation.lmp.command(f"set atom {simulation.n_base + 1} y -50.0")
    with pytest.raises(SimulationError, match="lost atoms"):
        simulation.run(100)


def test_too_soft_particles_fail_without_output(tmp_path, base_positions):
    scene = load_config(PROJECT / "config.yaml")["scenes"]["test"]
    scene["contact"]["normal_stiffness"] = 50.0  # overlaps of ~0.1 d under the layer's weight
    base_file = tmp_path / "base.npz"
    from analysis.dem.base import save_base
    save_base({"positions": base_positions, "pile_packing_fraction": 0.63}, base_file)
    fields = tmp_path / "out" / "fields.nc"
    case = case_config(scene, CaseSpec("base", theta_deg=25.0, friction=0.5))
    with pytest.raises(SimulationError, match="overlap"):
        run_case(case, str(base_file), str(fields),
                 restart_out=str(tmp_path / "out" / "steady.restart"))
    assert not fields.exists()
    assert not (tmp_path / "out" / "steady.restart").exists()
