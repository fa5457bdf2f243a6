"""End to end: the tiny `test` scene through Snakemake, checking every output variable."""

import shutil
import subprocess

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE, run_snakemake

FIELD_VARIABLES = [
    "velocity_x", "velocity_x_heavy", "velocity_x_light", "packing_fraction", "heavy_fraction",
    "shear_stress", "normal_stress_yy", "pressure", "shear_rate", "viscosity",
    "diffusivity_heavy", "diffusivity_light", "granular_temperature", "contact_force_y",
    "contact_force_y_normal", "contact_force_y_tangential",
]
GLOBAL_ATTRIBUTES = [
    "theta_deg", "mass_ratio", "heavy_fraction_total", "length_x", "length_z",
    "layer_height_nominal", "seed", "atoms", "steps", "simulated_time", "wall_seconds",
    "lammps_version", "steady_state_status", "equilibration_time", "timestep",
    "collision_time_lightest_pair", "friction", "restitution_normal", "n_blocks",
]


@pytest.fixture(scope="module")
def test_scene(test_scene_workdir):
    return test_scene_workdir / "results" / "test"


@pytest.mark.slow
def test_every_field_variable_and_attribute(test_scene):
    for study, case in (("base", "theta25_mu0.5"), ("mixture", "theta25_mH3_fT0.5"),
                        ("tracer", "theta25_mH5_y3")):
        with xr.open_dataset(test_scene / study / case / "fields.nc") as ds:
            for name in FIELD_VARIABLES:
                assert name in ds, (study, name)
                assert f"{name}_stderr" in ds, (study, name)
                for key in ("units", "long_name", "ancillary_variables", "cell_methods"):
                    assert ds[name].attrs.get(key), (study, name, key)
                bulk = ds[name].sel(y=slice(1, 4))
                if not (study != "mixture" and name.endswith("_heavy")):
                    assert np.isfinite(bulk).any(), (study, name)
            for key in GLOBAL_ATTRIBUTES:
                assert key in ds.attrs, (study, key)
            assert ds.attrs["study"] == study
            assert ds.attrs["theta_deg"] == 25.0
            assert ds.attrs["lammps_version"] >= 20250722
            assert ds["y"].attrs["units"] == "1" and ds["y"].attrs["reduced_units"] == "d"
            assert np.all(ds["packing_fraction"].sel(y=slice(1, 4)) > 0.4)


@pytest.mark.slow
def test_tracer_outputs(test_scene):
    with xr.open_dataset(test_scene / "tracer" / "theta25_mH5_y3" / "tracers.nc") as ds:
        assert ds.sizes["tracer"] == 2  # 1 per run x 2 runs
        for name in ("sinking_velocity", "contact_force_y_normal", "contact_force_y_tangential"):
            assert ds[name].attrs["units"]
            assert np.all(np.isfinite(ds[name]))
        # tracers start in the slab at y0 = 3 (after the discarded 0.5 (d/g)^0.5)
        assert np.all(np.abs(ds["initial_height"] - 3.0) < 2.0)
        # the contact force carries most of the tracer weight m_H cos(theta) = 4.5
        total = ds["contact_force_y_normal"] + ds["contact_force_y_tangential"]
        assert np.all((total > 1.0) & (total < 9.0))
    # its own flow's ordering after every run (one long trajectory can leave the base flow's
    # disordered state; this layer is too thin for the 3 d windows of the bulk, so NaN), and
    # the drag fit reads it
    with xr.open_dataset(test_scene / "tracer" / "theta25_mH5_y3" / "fields.nc") as ds:
        assert ds["block_layering_amplitude"].shape == (2,)
        assert ds["block_bond_order"].shape == (2,)
        status = ds.attrs["ordering_status"]
    with xr.open_dataset(test_scene / "fits" / "drag.nc") as drag:
        assert str(drag["flow_ordering_status"].sel(tracer_case="theta25_mH5_y3").values) == status


@pytest.mark.slow
def test_continuum_prediction_for_every_mixture(test_scene):
    with xr.open_dataset(test_scene / "continuum" / "theta25_mH3_fT0.5" / "prediction.nc") as ds:
        assert float(ds["heavy_fraction"].integrate("y") / ds["y"].max()) == pytest.approx(0.5, abs=1e-6)
        assert ds.attrs["dem_case"] == "theta25_mH3_fT0.5"


@pytest.mark.slow
def test_rerun_is_a_no_op(test_scene):
    workdir = test_scene.parents[1]
    result = run_snakemake(workdir, "--config", "scene=test", "-n")
    assert "Nothing to be done" in result.stdout + result.stderr


def test_lint_is_clean():
    result = subprocess.run(SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory",
                                         str(PROJECT), "--lint"],
                            capture_output=True, text=True)
    assert "Congratulations" in result.stdout + result.stderr


@pytest.mark.parametrize("scene", ["quick", "reference", "extreme", "paper", "test"])
def test_every_scene_builds_its_dag(tmp_path, scene):
    shutil.copy(PROJECT / "config.yaml", tmp_path / "config.yaml")
    result = run_snakemake(tmp_path, "--config", f"scene={scene}", "-n")
    assert "simulate_base" in result.stdout
    assert not (tmp_path / "results").exists()


def test_the_mixture_scene_takes_c_from_the_committed_reference(tmp_path):
    """reference_mixtures runs mixtures only (here adopted from the published folder); its
    coefficients read the committed reference's drag fit (drag_from), so T_E and the
    predictor use the fitted c(phi)."""
    shutil.copy(PROJECT / "config.yaml", tmp_path / "config.yaml")
    result = run_snakemake(tmp_path, "--config", "scene=reference_mixtures", "-n", "-p",
                           "--forcerun", "coefficients")
    assert "adopt_mixture" in result.stdout
    assert "simulate_base" not in result.stdout and "simulate_tracer" not in result.stdout
    coefficients = result.stdout[result.stdout.index("rule coefficients:"):]
    coefficients = coefficients[:coefficients.index("\n\n")]
    assert str(PROJECT / "reference" / "fits" / "drag.nc") in coefficients


def test_scene_runs_only_the_rules_it_needs(tmp_path):
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    scene = config["scenes"]["test"]
    scene["studies"].pop("mixture")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--config", "scene=test", "-n")
    assert "simulate_tracer" in result.stdout
    assert "simulate_mixture" not in result.stdout
    assert "predict_continuum" not in result.stdout


@pytest.mark.slow
def test_stability_study_outputs(test_scene):
    with xr.open_dataset(test_scene / "stability" / "stability.nc") as ds:
        assert set(ds["normal_stiffness"].values) == {2.0e5, 2.0e6}
        assert ds.attrs["default_is_stable"] == 1
        # the coarser step has the larger restitution error, for every stiffness
        error = np.abs(ds["restitution_error"]).max("pair")
        assert np.all(error.sel(timestep_fraction=0.04) > error.sel(timestep_fraction=0.02))
    assert (test_scene / "stability" / "stability.csv").stat().st_size > 0
    assert (test_scene / "stability" / "stability.png").stat().st_size > 10_000
