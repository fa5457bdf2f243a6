"""The species inventory guard (analysis.dem.inventory) and the planned faults
(analysis.dem.faults) of issue 32, on synthetic atoms: no LAMMPS."""

import numpy as np
import pytest

from analysis.dem import faults, inventory
from analysis.dem.case import ChuteCase


def mixture(**overrides) -> ChuteCase:
    values = dict(name="m", study="mixture", theta_deg=25.0, height=8.0, length_x=6.0,
                  length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5,
                  initial_arrangement="heavy_on_top", warm_start_b=0.041, warm_start_c=3.0)
    values.update(overrides)
    return ChuteCase(**values)


def atoms(n_base, n_light, n_heavy, heavy_mass, tracers=0, tracer_mass=1.0):
    types = np.array([3] * n_base + [1] * (n_light + tracers) + [2] * n_heavy)
    masses = np.array([1.0] * n_base + [1.0] * n_light + [tracer_mass] * tracers
                      + [heavy_mass] * n_heavy)
    return types, masses


def test_the_configured_mixture_passes_and_records_its_counts():
    want = inventory.expected(mixture(), n_base=50, n_flow=319)
    assert (want.heavy, want.light, want.heavy_mass) == (160, 159, 3.0)  # round(0.5 * 319)
    inventory.check("m", "after the spin-up", 0, want, *atoms(50, 159, 160, 3.0))
    attrs = inventory.attributes(want, checks=4, suffix="_predicted_above")
    assert attrs["inventory_heavy_particles_predicted_above"] == 160
    assert attrs["inventory_checks_predicted_above"] == 4


def test_a_start_that_lost_its_heavy_particles_is_stopped():
    """Issue 32: a flowing warm start resumed in its spin-up assigned 0 heavy masses."""
    want = inventory.expected(mixture(initial_arrangement="predicted_flowing"), 50, 319)
    with pytest.raises(inventory.InventoryError, match=r"0 heavy particles.*configured 160"):
        inventory.check("m", "after the heavy assignment", 30172, want,
                        *atoms(50, 319, 0, 3.0))


@pytest.mark.parametrize("types_masses, message", [
    (atoms(50, 159, 160, 2.0), "heavy masses"),           # the wrong m_H
    (atoms(50, 158, 160, 3.0, tracers=1, tracer_mass=3.0), "tracers"),  # a stray mass
    (atoms(49, 160, 160, 3.0), "base particles"),
])
def test_wrong_masses_or_counts_are_named(types_masses, message):
    want = inventory.expected(mixture(), 50, 319)
    with pytest.raises(inventory.InventoryError, match=message):
        inventory.check("m", "after production block 1", 0, want, *types_masses)


def test_a_flowing_start_has_no_heavy_particle_before_its_assignment():
    want = inventory.expected(mixture(initial_arrangement="predicted_flowing"), 50, 319,
                              heavy_assigned=False)
    assert want.heavy == 0 and want.light == 319
    inventory.check("m", "after the spin-up", 0, want, *atoms(50, 319, 0, 3.0))


def test_a_tracer_window_holds_exactly_its_tracers():
    tracer = ChuteCase(name="t", study="tracer", theta_deg=25.0, height=10.0, length_x=6.0,
                       length_z=6.0, mass_ratio=20.0)
    inside = inventory.expected(tracer, 50, 400, tracers=2)
    inventory.check("t", "in the tracer window of block 0", 0, inside,
                    *atoms(50, 398, 0, 1.0, tracers=2, tracer_mass=20.0))
    with pytest.raises(inventory.InventoryError, match="1 light particles .* configured 2"):
        inventory.check("t", "in the tracer window of block 0", 0, inside,
                        *atoms(50, 399, 0, 1.0, tracers=1, tracer_mass=20.0))
    after = inventory.expected(tracer, 50, 400)
    with pytest.raises(inventory.InventoryError, match="configured 0 tracers"):
        inventory.check("t", "after the tracer window of block 0", 0, after,
                        *atoms(50, 398, 0, 1.0, tracers=2, tracer_mass=20.0))


def test_faults_are_read_per_case_and_start_and_only_ahead_of_the_run():
    spec = {faults.ENVIRONMENT: "c1/predicted_above:stop@100, c1:kill@500,c2:stall@7"}
    assert [f.step for f in faults.planned("c1", "predicted_above", 0, spec)] == [100, 500]
    assert [f.action for f in faults.planned("c1", "predicted_below", 0, spec)] == ["kill"]
    assert faults.planned("c1", "predicted_above", 100, spec)[0].step == 500  # passed: gone
    assert faults.planned("c3", None, 0, spec) == []
    assert faults.planned("c1", None, 0, {}) == []


@pytest.mark.parametrize("text", ["c1:halt@5", "c1:stop@soon", "stop@5", "c1:stop@-1"])
def test_a_bad_fault_is_refused_with_its_entry(text):
    with pytest.raises(faults.FaultSpecError, match="ANALYSIS_DEM_FAULTS"):
        faults.parse(text)
