"""The stability study on a reduced grid: errors fall with dt/t_c and the default is stable."""

import numpy as np
import pytest

from analysis.dem.base import generate_base
from analysis.dem.stability import CRITERIA, elastic_gas_drift, stability_study

#: every test here starts LAMMPS (directly or through a Snakemake run)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study():
    base = generate_base(6.0, 6.0, seed=4, settle_time=15.0)
    return stability_study([2.0e5, 2.0e6], [0.04, 0.02, 0.01], [3.0], base["positions"], 6.0,
                           gas=dict(n_atoms=60, collisions_per_particle=100.0),
                           chute=dict(height=4.0, duration=0.3))


def test_collision_errors_fall_with_the_time_step(study):
    error = np.abs(study["restitution_error"]).max("pair")
    for kn in study["normal_stiffness"].values:
        values = error.sel(normal_stiffness=kn).values  # dt/t_c = 1/25, 1/50, 1/100
        assert values[0] > values[1] > values[2]
    # velocity Verlet on a linear spring: the error is O(dt) from the contact onset
    ratio = error.values[:, 0] / error.values[:, 2]
    assert np.all((ratio > 2.5) & (ratio < 6.0))


def test_default_setting_is_stable(study):
    assert study.attrs["default_is_stable"] == 1
    assert study.attrs["default_criterion_usage"] < 1.0
    default = study.sel(normal_stiffness=2.0e5, timestep_fraction=0.02)
    assert float(np.abs(default["restitution_error"]).max()) <= CRITERIA["restitution_error"]
    assert float(default["chute_max_overlap"]) < CRITERIA["chute_overlap"]


def test_stiffer_particles_overlap_less(study):
    overlap = study["chute_max_overlap"].sel(timestep_fraction=0.02)
    # overlap ~ F / k_n: ten times stiffer, several times less overlap
    assert overlap.sel(normal_stiffness=2.0e6) < overlap.sel(normal_stiffness=2.0e5) / 2


def test_elastic_gas_conserves_energy():
    result = elastic_gas_drift(2.0e5, 0.01, n_atoms=60, collisions_per_particle=100.0)
    assert result["collisions_per_particle"] >= 100.0
    assert abs(result["max_energy_deviation"]) < CRITERIA["energy_drift"]
