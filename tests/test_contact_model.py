"""Two-sphere tests of the project's LAMMPS contact definition (L3 model, §2)."""

import math

import numpy as np
import pytest

from analysis.core.contact import ContactModel, collision_time, maximum_overlap, reduced_mass
from analysis.dem.collisions import head_on_collision, sliding_contact

MODEL = ContactModel()


def test_collision_time_and_timestep_of_the_paper():
    # t_c = sqrt(m_eff/kn) sqrt(pi^2 + ln^2 e) with m_eff = 1/2 for two light particles
    expected = math.sqrt(0.5 / 2e5) * math.sqrt(math.pi**2 + math.log(0.88) ** 2)
    assert MODEL.collision_time(1.0, 1.0) == pytest.approx(expected, rel=1e-12)
    assert MODEL.collision_time(1.0, 1.0) == pytest.approx(4.97e-3, abs=5e-6)
    assert MODEL.timestep((1.0, 3.0)) == pytest.approx(expected / 50, rel=1e-12)
    # the lightest pair sets dt: heavier species never shorten it
    assert MODEL.timestep((1.0, 20.0)) == MODEL.timestep((1.0,))
    assert reduced_mass(1.0, math.inf) == 1.0


@pytest.mark.parametrize("mass_1, mass_2", [(1, 1), (1, 3), (3, 3), (1, 20), (20, 20), (1, math.inf)])
@pytest.mark.slow
def test_restitution_is_the_same_for_every_pair(mass_1, mass_2):
    dt = MODEL.timestep((1.0,))  # the simulation's time step (lightest pair / 50)
    result = head_on_collision(MODEL, mass_1, mass_2, impact_speed=1.0, timestep=dt)
    assert result["restitution"] == pytest.approx(0.88, abs=0.005)
    t_c = collision_time(2e5, 0.88, reduced_mass(mass_1, mass_2))
    assert result["contact_time"] == pytest.approx(t_c, rel=0.05)
    peak = maximum_overlap(2e5, 0.88, reduced_mass(mass_1, mass_2), 1.0)
    assert result["max_overlap"] == pytest.approx(peak, rel=0.03)


@pytest.mark.slow
def test_restitution_converges_with_timestep():
    coarse = head_on_collision(MODEL, 1, 1, timestep=MODEL.collision_time() / 25)
    fine = head_on_collision(MODEL, 1, 1, timestep=MODEL.collision_time() / 200)
    assert abs(fine["restitution"] - 0.88) < abs(coarse["restitution"] - 0.88)
    assert fine["restitution"] == pytest.approx(0.88, abs=0.002)


@pytest.mark.slow
def test_sliding_contact_obeys_coulomb_friction():
    result = sliding_contact(MODEL, normal_load=20.0, tangential_speed=1.0)
    ratio = result["friction_ratio"]
    assert len(ratio) > 100
    # after the tangential spring has yielded (a few steps) |F_t| = mu_p F_n
    np.testing.assert_allclose(ratio[5:], 0.5, atol=2e-3)
    assert np.all(ratio <= 0.5 + 1e-9)


@pytest.mark.slow
def test_friction_coefficient_is_taken_from_the_model():
    result = sliding_contact(ContactModel(friction=1.0), normal_load=20.0)
    np.testing.assert_allclose(result["friction_ratio"][5:], 1.0, atol=4e-3)
