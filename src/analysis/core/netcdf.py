"""Writing the campaign's NetCDF files: CF-1.8 global attributes and an atomic write.

:func:`write_netcdf_atomic` is the one way an output file is written: it sets the variable
metadata from the catalogue (:func:`analysis.core.variables.describe`), the global attributes
(:func:`cf_global_attributes`: Conventions, title, source, history, references and the
reduced-units convention) and renames a finished temporary file into place.
"""

from __future__ import annotations

import datetime
import os
import re
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from analysis import __version__
from analysis.core.files import atomic_path
from analysis.core.variables import REDUCED_UNITS_CONVENTION, describe

#: the newest CF version that the PyPI CF checker (cfchecker 4.1) implements, so the claim
#: is checked (tests/test_cf_outputs.py); the files use nothing newer
CONVENTIONS = "CF-1.8"
REFERENCES = ("Tripathi, A. & Khakhar, D. V. 2013 Density difference-driven segregation in a "
              "dense granular flow. J. Fluid Mech. 717, 643-669. doi:10.1017/jfm.2012.603")

#: file name -> title, for the outputs that do not set their own
TITLES = {
    "fields.nc": "Time-averaged per-bin fields of a DEM chute-flow case (sections 2, 4)",
    "tracers.nc": "Heavy tracers sinking through a base flow: per-tracer results (section 4.1)",
    "prediction.nc": "Continuum prediction of steady density segregation in an inclined chute flow",
    "comparison.nc": "Continuum prediction against the DEM fields of a mixture case (figs 15-17)",
    "buoyancy.nc": "Buoyancy F_b/cos(theta) and its normal and tangential parts (tables 3-4)",
    "error_against_run_time.nc": "Error of the fields and fitted coefficients against run time",
    "diffusivity.nc": "Diffusivity D = b shear rate fitted on the bulk bins (fig 12)",
    "drag.nc": "Drag on heavy tracers: (m_H - 1) cos(theta) = c pi eta v (eq. 3.28, figs 4-5)",
    "effective_temperature.nc": "Effective and kinetic granular temperatures (figs 9, 11)",
    "segregation_check.nc": "Segregation check: [f(1-f)]^-1 df/dy against 1/T_E (eq. 3.29, figs 13-14)",
    "stability.nc": "Time-step and stiffness stability study of the contact model",
    "transient.nc": "Approach to the segregated state: DEM against the time-dependent model (eq. 3.21)",
}


def netcdf_safe(attrs: dict) -> dict:
    """Attributes NetCDF can store: bools -> int, nested -> str; a setting without a value
    (None, or '' for one that does not apply, e.g. a base case's initial arrangement) is left
    out rather than stored as ''."""
    out = {}
    for key, value in attrs.items():
        if value is None or (isinstance(value, str) and value == ""):
            continue
        if isinstance(value, bool):
            out[key] = int(value)
        elif isinstance(value, (int, float, str, np.integer, np.floating)):
            out[key] = value
        elif isinstance(value, (list, tuple, np.ndarray)) and np.ndim(value) == 1 and all(
                isinstance(v, (int, float, np.integer, np.floating))
                and not isinstance(v, (bool, np.bool_)) for v in value):
            out[key] = np.asarray(value)  # a 1-D numeric attribute (NetCDF stores it as such)
        else:
            out[key] = str(value)
    return out


def lammps_version_text(ds: xr.Dataset | None = None) -> str | None:
    """The LAMMPS version, where known: the one a DEM file records, else that of a LAMMPS
    module this process has imported (it ran LAMMPS); None for an analysis-only step."""
    if ds is not None and "lammps_version" in ds.attrs:
        return f"LAMMPS {int(ds.attrs['lammps_version'])} (GRANULAR package)"
    module = sys.modules.get("lammps")
    version = getattr(module, "__version__", None)
    return f"LAMMPS {version} (GRANULAR package)" if version else None


def program_name() -> str:
    """The running program: a module run with -m, or the script (Snakemake's temporary
    copy ``tmpXXXX.<script>.py`` named by its script)."""
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    if spec is not None and spec.name:
        return spec.name
    name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"
    return re.sub(r"^tmp\w+\.", "", name)


def cf_global_attributes(ds: xr.Dataset, title: str, program: str | None = None) -> xr.Dataset:
    """Set the CF global attributes of ``ds`` (in place; returns ``ds``).

    ``history`` gains one line (UTC time, program) on top of any history ``ds`` carries.
    """
    program = program or program_name()
    source = f"granular-segregation {__version__} (Python package analysis)"
    lammps = lammps_version_text(ds)
    source += f"; {lammps}" if lammps else "; analysis of stored results, no LAMMPS run in this step"
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    line = f"{stamp} written by {program} (granular-segregation {__version__})"
    previous = str(ds.attrs.get("history", "")).strip()
    ds.attrs.update({
        "Conventions": CONVENTIONS,
        "title": title,
        "source": source,
        "history": f"{line}\n{previous}" if previous else line,
        "references": REFERENCES,
        "reduced_units_convention": REDUCED_UNITS_CONVENTION,
    })
    # storable types; a None attribute is left out (an analysis' '' meaning "none" stays)
    safe = netcdf_safe(ds.attrs)
    ds.attrs = {k: safe.get(k, v) for k, v in ds.attrs.items() if k in safe or v == ""}
    return ds


def cf_encoding(ds: xr.Dataset) -> dict:
    """Encodings that keep a file readable by CF tools: strings as char arrays (netCDF
    classic types), no _FillValue on coordinate and cell-bounds variables (CF 5, 7.1)."""
    bounds = {str(v.attrs["bounds"]) for v in ds.variables.values() if "bounds" in v.attrs}
    encoding = {}
    for name, variable in ds.variables.items():
        if variable.dtype.kind in "OUS":
            encoding[name] = {"dtype": "S1"}
        elif name in bounds or name in ds.dims:
            encoding[name] = {"_FillValue": None}
    return encoding


def write_netcdf_atomic(ds: xr.Dataset, path: str | os.PathLike, title: str | None = None) -> None:
    """Write ``ds`` as a CF-1.8 file: catalogue metadata on every variable, the global
    attributes, to a temporary file next to ``path`` renamed into place.

    ``title`` defaults to the dataset's own ``title`` or the one :data:`TITLES` gives the file
    name.
    """
    path = Path(path)
    title = title or ds.attrs.get("title") or TITLES.get(path.name)
    if not title:
        raise ValueError(f"no title for {path.name}: pass title= or add it to analysis.core.netcdf.TITLES")
    describe(ds)
    cf_global_attributes(ds, title)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, encoding=cf_encoding(ds))
