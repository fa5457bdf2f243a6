"""Every NetCDF output of the `test` scene read by CF tools: cf-xarray's unit registry through
pint-xarray, and the CF checker (cfchecker, needs the udunits2 system library)."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

cf_units = pytest.importorskip("cf_xarray.units", reason="cf-xarray is a test extra")
pytest.importorskip("pint_xarray", reason="pint-xarray is a test extra")

from analysis.core.netcdf import CONVENTIONS, TITLES, write_netcdf_atomic  # noqa: E402
from analysis.core.variables import CATALOGUE, REDUCED_UNITS_ATTRIBUTE, describe, metadata  # noqa: E402

UREG = cf_units.units
#: one file of each kind the test scene writes
EXPECTED_FILES = set(TITLES)
#: main fields -> their reduced unit (stored with units "1")
MAIN_FIELDS = {
    "fields.nc": {"y": "d", "velocity_x": "(g d)^0.5", "shear_rate": "(g/d)^0.5",
                  "shear_stress": "m_L g / d^2", "pressure": "m_L g / d^2",
                  "viscosity": "m_L (g/d^3)^0.5", "diffusivity_light": "d (g d)^0.5",
                  "granular_temperature": "m_L g d", "packing_fraction": None,
                  "heavy_fraction": None, "lag_time": "(d/g)^0.5", "block_end_time": "(d/g)^0.5"},
    "tracers.nc": {"sinking_velocity": "(g d)^0.5", "contact_force_y": "m_L g"},
    "prediction.nc": {"y": "d", "heavy_fraction": None, "velocity_x": "(g d)^0.5",
                      "effective_temperature": "m_L g d"},
    "comparison.nc": {"dem_velocity_x": "(g d)^0.5", "predicted_heavy_fraction": None},
    "drag.nc": {"sinking_velocity": "(g d)^0.5", "c": None},
    "diffusivity.nc": {"diffusivity": "d (g d)^0.5", "shear_rate": "(g/d)^0.5"},
    "stability.nc": {"normal_stiffness": "m_L g / d", "max_overlap": "d"},
    "error_against_run_time.nc": {"simulated_time": "(d/g)^0.5"},
}
#: wall-clock seconds: a real time dimension
WALL_SECONDS = {"fields.nc": ["block_wall_seconds"], "error_against_run_time.nc": ["wall_seconds",
                                                                        "overhead_wall_seconds"]}
CF_METHODS = {"point", "sum", "maximum", "median", "mid_range", "minimum", "mean", "mode",
              "range", "standard_deviation", "variance"}


def _is_numeric(variable) -> bool:
    return variable.dtype.kind in "biuf"


def _outputs(root: Path):
    return sorted(root.rglob("*.nc"))


@pytest.fixture(scope="module")
def outputs(test_scene_workdir):
    paths = _outputs(test_scene_workdir / "results" / "test")
    assert {p.name for p in paths} >= EXPECTED_FILES, sorted({p.name for p in paths})
    return paths


def test_catalogue_units_parse_and_reduced_quantities_are_pure_numbers():
    for name, entry in CATALOGUE.items():
        if entry.units is None:
            assert entry.reduced_units is None, name
            continue
        unit = UREG.Unit(entry.units)
        if entry.reduced_units is not None:
            assert entry.units == "1", name
        if entry.units == "s":
            assert unit.dimensionality == UREG.second.dimensionality, name
        else:
            assert unit.dimensionless, name
    assert metadata("velocity_x_stderr").reduced_units == "(g d)^0.5"
    assert metadata("dem_shear_rate").long_name == "DEM " + CATALOGUE["shear_rate"].long_name
    with pytest.raises(KeyError, match="not in the catalogue"):
        describe(xr.Dataset({"no_such_quantity": ("x", [1.0])}))


def test_writer_sets_cf_globals_and_leaves_out_none(tmp_path):
    ds = xr.Dataset({"velocity_x": ("y", [0.0, 1.0]), "velocity_x_stderr": ("y", [0.1, 0.1])},
                    coords={"y": ("y", [0.5, 1.5])})
    ds["velocity_x"].attrs["cell_methods"] = "time: mean"
    ds["velocity_x_stderr"].attrs["cell_methods"] = "time: mean"
    ds.attrs.update({"seed": 3, "initial_arrangement": None})
    write_netcdf_atomic(ds, tmp_path / "fields.nc")
    with xr.open_dataset(tmp_path / "fields.nc") as back:
        assert "initial_arrangement" not in back.attrs
        assert back.attrs["Conventions"] == CONVENTIONS
        assert back["velocity_x"].attrs["units"] == "1"
        assert back["velocity_x"].attrs[REDUCED_UNITS_ATTRIBUTE] == "(g d)^0.5"
        assert "cell_methods" not in back["velocity_x_stderr"].attrs
        assert back["velocity_x_stderr"].attrs["long_name"].startswith("standard error of")
    with pytest.raises(ValueError, match="no title"):
        write_netcdf_atomic(ds.drop_attrs() if hasattr(ds, "drop_attrs") else ds, tmp_path / "x.nc")


@pytest.mark.slow
def test_every_output_quantifies_with_the_cf_unit_registry(outputs):
    n_units = 0
    for path in outputs:
        with xr.open_dataset(path) as ds:
            # cell bounds take their parent's units (CF 7.1; xarray writes none on them)
            parents = {str(v.attrs["bounds"]): v for v in ds.variables.values() if "bounds" in v.attrs}
            for name, variable in ds.variables.items():
                attrs = dict(variable.attrs)
                assert attrs.get("long_name"), (path.name, name)
                assert attrs["long_name"] == metadata(str(name)).long_name, (path.name, name)
                if not _is_numeric(variable):
                    continue
                if name in parents:
                    attrs.setdefault("units", parents[name].attrs["units"])
                assert "units" in attrs, (path.name, name)
                n_units += 1
                unit = UREG.Unit(attrs["units"])
                if attrs["units"] == "s":
                    assert unit.dimensionality == UREG.second.dimensionality
                else:
                    assert unit.dimensionless, (path.name, name, attrs["units"])
                if REDUCED_UNITS_ATTRIBUTE in attrs:
                    assert attrs["units"] == "1", (path.name, name)
            quantified = ds.pint.quantify(unit_registry=UREG)
            for name, reduced in MAIN_FIELDS.get(path.name, {}).items():
                if name not in ds.variables:
                    continue
                units = quantified[name].pint.units if name in quantified.data_vars \
                    else UREG.Unit(ds[name].attrs["units"])
                assert units.dimensionless, (path.name, name, units)
                assert ds[name].attrs.get(REDUCED_UNITS_ATTRIBUTE) == reduced, (path.name, name)
            for name in WALL_SECONDS.get(path.name, []):
                assert quantified[name].pint.units.dimensionality == {"[time]": 1}, (path.name, name)
    assert n_units > 300  # the test scene writes ~340 unit attributes


@pytest.mark.slow
def test_every_output_has_the_cf_global_attributes(outputs):
    for path in outputs:
        with xr.open_dataset(path) as ds:
            a = ds.attrs
            assert a["Conventions"] == CONVENTIONS, path
            assert a["title"], path
            assert "granular-segregation" in a["source"], path
            assert a["history"].split(" ")[0].endswith("Z"), path
            assert "10.1017/jfm.2012.603" in a["references"], path
            assert "(d/g)^0.5" in a["reduced_units_convention"], path
            if path.name in ("fields.nc", "tracers.nc"):
                assert re.search(r"LAMMPS 20\d{6}", a["source"]), a["source"]
                # case settings that are None are left out, not stored as ''
                assert not [k for k, v in a.items() if isinstance(v, str) and v == ""], path


@pytest.mark.slow
def test_cell_methods_are_cf_syntax_and_stderr_claims_no_method(outputs):
    seen = 0
    for path in outputs:
        with xr.open_dataset(path) as ds:
            for name, variable in ds.variables.items():
                methods = variable.attrs.get("cell_methods")
                if name.endswith("_stderr"):
                    assert methods is None, (path.name, name, methods)
                if methods is None:
                    continue
                seen += 1
                pairs = re.findall(r"(\w+):\s+(\w+)", methods)
                assert pairs and re.fullmatch(r"(\w+:\s+\w+\s*)+", methods), methods
                for axis, method in pairs:
                    assert method in CF_METHODS, (path.name, name, methods)
                    assert axis in variable.dims or axis == "time", (path.name, name, methods)
    assert seen > 50


def _install_udunits() -> str:
    """Install Debian's libudunits2-0 where it is missing (root and apt-get, as the SLURM
    test installs its daemons); returns what happened, for the skip message."""
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        return "cannot install it here (needs root and apt-get)"
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for command in (["apt-get", "install", "-y", "-qq", "libudunits2-0"],
                    ["apt-get", "update", "-qq"],
                    ["apt-get", "install", "-y", "-qq", "libudunits2-0"]):
        try:
            done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
        except subprocess.TimeoutExpired:
            continue
        if done.returncode == 0 and command[1] == "install":
            return "installed"
    return "apt-get could not install libudunits2-0"


def _cf_checker():
    try:
        from cfchecker.cfchecks import CFChecker
    except Exception as first:  # cfunits loads libudunits2 when imported
        outcome = _install_udunits()
        for name in [m for m in sys.modules if m.startswith(("cfchecker", "cfunits"))]:
            del sys.modules[name]  # a failed import leaves half-imported modules behind
        try:
            from cfchecker.cfchecks import CFChecker
        except Exception as exc:
            pytest.skip(f"CF checker not usable here (cfchecker needs the udunits2 system "
                        f"library, Debian package libudunits2-0; {outcome}): {first}; {exc}")
    return CFChecker


def _offline_tables(folder: Path) -> dict:
    """Tables the checker would fetch from the web (no network here or in CI).  The files use
    no standard names, area types or regions; the only standard name they rely on is `time`
    in cell_methods ("time: mean"), an entry of the CF standard name table."""
    standard = folder / "standard-names.xml"
    standard.write_text('<?xml version="1.0"?><standard_name_table><version_number>0'
                        "</version_number><last_modified>none</last_modified>"
                        '<entry id="time"><canonical_units>s</canonical_units></entry>'
                        "</standard_name_table>")
    area = folder / "area-types.xml"
    area.write_text('<?xml version="1.0"?><area_type_table><version_number>0</version_number>'
                    "<date>none</date></area_type_table>")
    region = folder / "regions.xml"
    region.write_text('<?xml version="1.0"?><standardized_region_list><version_number>0'
                      "</version_number><date>none</date></standardized_region_list>")
    return {"cfStandardNamesXML": str(standard), "cfAreaTypesXML": str(area),
            "cfRegionNamesXML": str(region)}


@pytest.mark.slow
def test_cf_checker_finds_no_errors(outputs, tmp_path):
    checker_class = _cf_checker()
    tables = _offline_tables(tmp_path)
    version = CONVENTIONS.removeprefix("CF-")
    for path in outputs:
        checker = checker_class(version=version, silent=True, **tables)
        checker.checker(str(path))
        counts = checker.get_counts()
        assert counts["FATAL"] == 0 and counts["ERROR"] == 0, (path, checker.results)


def test_cf_checker_catches_a_bad_file(tmp_path):
    """The checker (when usable) does flag what the catalogue prevents: a bad unit."""
    checker_class = _cf_checker()
    path = tmp_path / "bad.nc"
    xr.Dataset({"velocity_x": ("y", np.zeros(2), {"units": "m_L g / d^2"})},
               attrs={"Conventions": CONVENTIONS}).to_netcdf(path)
    checker = checker_class(version=CONVENTIONS.removeprefix("CF-"), silent=True,
                            **_offline_tables(tmp_path))
    checker.checker(str(path))
    assert checker.get_counts()["ERROR"] >= 1
