"""Physics of a tiny chute run (§2): momentum balance of the measured stresses and
segregation of the heavy species.  Runs LAMMPS for ~20 s."""

import math

import numpy as np
import pytest

from analysis.dem import extract
from analysis.dem.base import generate_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import simulate

#: every test here starts LAMMPS (directly or through a Snakemake run)
pytestmark = pytest.mark.slow

THETA, MASS_RATIO, HEIGHT = 25.0, 3.0, 8.0


@pytest.fixture(scope="module")
def mixture_fields():
    base = generate_base(6.0, 6.0, seed=5, settle_time=25.0)
    protocol = Protocol(spinup_time=3.0, segment_time=2.0, steady_window=4,
                        min_equilibration_time=10.0, max_equilibration_time=10.0,
                        production_time=36.0, n_blocks=4, sample_interval=0.1,
                        msd_max_lag=1.0, msd_fit_start=0.3, msd_origin_interval=0.5)
    case = ChuteCase(name="tiny", study="mixture", theta_deg=THETA, height=HEIGHT,
                     length_x=6.0, length_z=6.0, mass_ratio=MASS_RATIO, heavy_fraction=0.5,
                     protocol=protocol, seed=3, initial_arrangement="mixed")
    return simulate(case, base["positions"])


def overburden(ds):
    """∫_y^H φ ρ dy from the measured number density and heavy fraction (bin centres)."""
    n = ds["number_density"].fillna(0.0).values
    f = ds["heavy_fraction"].fillna(0.0).values
    mass_density = n * (f * MASS_RATIO + 1.0 - f)
    width = ds.attrs["bin_width"]
    return np.cumsum(mass_density[::-1])[::-1] * width - 0.5 * mass_density * width


def bulk(ds):
    phi = ds["packing_fraction"].values
    top = ds["y"].values[np.flatnonzero(phi > 0.4)[-1]]
    return (ds["y"].values >= 1.5) & (ds["y"].values <= top - 1.0)


def test_stresses_balance_the_weight_of_the_layer(mixture_fields):
    ds = mixture_fields
    weight = overburden(ds)
    theta = math.radians(THETA)
    inside = bulk(ds)
    assert inside.sum() >= 4
    for name, factor in (("shear_stress", -math.sin(theta)), ("normal_stress_yy", -math.cos(theta))):
        predicted = factor * weight[inside]
        measured = ds[name].values[inside]
        error = ds[f"{name}_stderr"].values[inside]
        # per bin: within 3 standard errors plus 5 % (bin discretisation of the overburden
        # integral and the half of each base contact's virial that sits on the base)
        assert np.all(np.abs(measured - predicted) <= 3 * error + 0.05 * np.abs(predicted)), name
        assert abs(np.mean(measured / predicted) - 1.0) < 0.04, name
    # the pressure is close to -sigma_yy (normal stress differences are small)
    np.testing.assert_allclose(ds["pressure"].values[inside],
                               -ds["normal_stress_yy"].values[inside], rtol=0.15)


def test_heavy_particles_sink_below_light_ones(mixture_fields):
    ds = mixture_fields
    n = ds["number_density"].fillna(0.0).values
    f = ds["heavy_fraction"].fillna(0.0).values
    y = ds["y"].values
    heavy_height = np.sum(y * n * f) / np.sum(n * f)
    light_height = np.sum(y * n * (1 - f)) / np.sum(n * (1 - f))
    assert heavy_height < light_height - 0.2


def test_flow_profiles_are_those_of_a_dense_chute_flow(mixture_fields):
    ds = mixture_fields
    inside = bulk(ds)
    velocity = ds["velocity_x"].values
    assert np.all(np.diff(velocity[inside]) > 0)  # velocity grows away from the base
    assert np.all(ds["shear_rate"].values[inside] > 0)
    assert np.all((ds["packing_fraction"].values[inside] > 0.45)
                  & (ds["packing_fraction"].values[inside] < 0.64))
    # heavy and light move together (no slip between species, fig 6a)
    np.testing.assert_allclose(ds["velocity_x_heavy"].values[inside],
                               ds["velocity_x_light"].values[inside], rtol=0.15, atol=0.05)
    # buoyancy: the mean contact force balances the weight of the particles in the bulk
    theta = math.radians(THETA)
    f = ds["heavy_fraction"].values[inside]
    weight = (f * MASS_RATIO + 1 - f) * math.cos(theta)
    np.testing.assert_allclose(ds["contact_force_y"].values[inside], weight, rtol=0.15)
    # diffusivities and temperatures are positive and finite in the bulk
    for name in ("diffusivity_light", "diffusivity_heavy", "granular_temperature", "viscosity"):
        assert np.all(ds[name].values[inside] > 0), name
    assert ds.attrs["steady_state_status"] in ("steady", "not_converged")


def test_normal_and_tangential_parts_add_up_to_the_contact_force_on_each_atom():
    """At one instant of a sheared mixture layer, the per-atom y contact force from the
    normal/tangential split (pair/local) equals LAMMPS' total force on the atom minus its
    weight m g_y = -m cos(theta), for every flowing atom; the tangential part is not
    negligible (friction is mobilised in the flow)."""
    from analysis.dem.chute import ChuteSimulation

    base = generate_base(6.0, 6.0, seed=5, settle_time=15.0)
    case = ChuteCase(name="split", study="mixture", theta_deg=THETA, height=6.0, length_x=6.0,
                     length_z=6.0, mass_ratio=MASS_RATIO, heavy_fraction=0.5, seed=9,
                     protocol=Protocol(spinup_time=5.0), initial_arrangement="mixed")
    sim = ChuteSimulation(case, base_positions=base["positions"])
    try:
        sim.spin_up()  # at 30 degrees, then the gravity is set to theta
        sim.run(2000)
        # pair/local evaluates the contacts with the end-of-step velocities, while the step's
        # forces used the half-step ones (velocity Verlet; measured: 0.3 % apart in the
        # damping-dominated impacts of the spin-up); `run 0` recomputes the forces from the
        # same state (contact histories are not advanced during set-up)
        sim.run(0)
        normal, tangential = sim.contact_force_split()
        force = extract.gather(sim.lmp, "f", count=3)
        types = extract.gather(sim.lmp, "type", integer=True)
    finally:
        sim.close()
    flow = types != 3
    mass = np.where(types == 2, MASS_RATIO, 1.0)
    contact = force[:, 1] + mass * math.cos(math.radians(THETA))
    np.testing.assert_allclose((normal + tangential)[flow], contact[flow], rtol=1e-9, atol=1e-9)
    loaded = flow & (np.abs(contact) > 0.1)
    assert loaded.sum() > 0.25 * flow.sum()  # a non-trivial instant: many atoms in contact
    assert np.median(np.abs(tangential[loaded]) / np.abs(contact[loaded])) > 0.01
