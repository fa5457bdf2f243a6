"""Granular buoyancy on the particles of the base flow (§3.1, §4.1, tables 3–4).

Archimedes' principle with the effective volume V_E = V/φ (3.3) gives a buoyancy equal to
the particle's own weight normal to the chute, in units of m_L g:

    F_b = cos θ                                                                   (3.25)

The DEM measures the mean y component of the contact force per particle, F_b, and its parts
along the contact normals (F_n) and from the tangential (frictional) forces (F_t), per bin
(``contact_force_y``, ``_normal``, ``_tangential`` in the fields).  Here they are averaged
over the particles of the bulk bins (weights: the number density of each bin) and divided by
cosθ; the paper finds F_b/cosθ ≈ 1 with F_t/cosθ ≈ 0.02–0.05 for θ = 23–29° (table 3) and
μp = 0.5–2 (table 4).

Errors: from the block means (``block_contact_force_y_*``) when the fields store them, as
the block-average standard error of the bulk average; otherwise from the per-bin errors as
if the bins were independent.  The paper's ± are probably the scatter over time, not a
standard error of the mean, so its ± are wider than ours.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.variables import describe
from analysis.fields.block_average import block_mean_and_stderr
from analysis.fields.bulk_region import bulk_mask
from analysis.fields.finished_cases import AnalysisSettings, steady_state_status

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: buoyancy_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio")

#: the parts of the buoyancy, in the order of the paper's tables 3–4 (analysis.core.paper)
PARTS = ("total", "normal", "tangential")
_FIELD = {"total": "contact_force_y", "normal": "contact_force_y_normal",
          "tangential": "contact_force_y_tangential"}


def case_buoyancy(ds: xr.Dataset, settings: AnalysisSettings) -> dict:
    """F/cosθ (total, normal, tangential) averaged over the bulk particles of one base case."""
    cos = math.cos(math.radians(float(ds.attrs["theta_deg"])))
    mask = bulk_mask(ds, settings.bulk_exclusion, settings.surface_ratio)
    density = np.nan_to_num(ds["number_density"].values) * mask
    out = {"case": str(ds.attrs.get("case")), "theta_deg": float(ds.attrs["theta_deg"]),
           "friction": float(ds.attrs.get("friction", math.nan)),
           "steady_state_status": steady_state_status(ds), "n_bulk_bins": int(mask.sum())}
    if density.sum() <= 0:
        for part in PARTS:
            out[part], out[f"{part}_stderr"] = math.nan, math.nan
        return out
    have_blocks = "block_contact_force_y_normal" in ds and "block_number_density" in ds
    for part in PARTS:
        if have_blocks:
            n_b = np.nan_to_num(ds["block_number_density"].values) * mask
            if part == "total":
                f_b = (ds["block_contact_force_y_normal"].values
                       + ds["block_contact_force_y_tangential"].values)
            else:
                f_b = ds[f"block_contact_force_y_{part}"].values
            per_block = np.nansum(n_b * np.nan_to_num(f_b), axis=1) / n_b.sum(axis=1)
            mean, err = block_mean_and_stderr(per_block)
            mean, err = float(mean), float(err)
        else:
            f = np.nan_to_num(ds[_FIELD[part]].values)
            e = np.nan_to_num(ds[f"{_FIELD[part]}_stderr"].values)
            w = density / density.sum()
            mean, err = float(np.sum(w * f)), float(np.sqrt(np.sum((w * e) ** 2)))
        out[part], out[f"{part}_stderr"] = mean / cos, err / cos
    out["error_source"] = "block means" if have_blocks else "per-bin errors (bins independent)"
    return out


def buoyancy_dataset(datasets, settings: AnalysisSettings) -> xr.Dataset:
    """Buoyancy of every base case (``fits/buoyancy.nc``; dim ``base_case``)."""
    rows = [case_buoyancy(ds, settings) for ds in datasets]
    ds = xr.Dataset(coords={"base_case": ("base_case", [r["case"] for r in rows])})
    ds["theta_deg"] = ("base_case", [r["theta_deg"] for r in rows])
    ds["friction"] = ("base_case", [r["friction"] for r in rows])
    for part in PARTS:
        var = f"buoyancy_{part}_over_cos_theta"
        ds[var] = ("base_case", [r[part] for r in rows])
        ds[f"{var}_stderr"] = ("base_case", [r[f"{part}_stderr"] for r in rows])
    ds["steady_state_status"] = ("base_case", np.array([r["steady_state_status"] for r in rows], dtype=str))
    ds["n_bulk_bins"] = ("base_case", [r["n_bulk_bins"] for r in rows])
    ds.attrs.update({"title": "Buoyancy F_b/cos(theta) and its normal and tangential parts (tables 3-4)",
                     "theory": "F_b = cos(theta) (eq. 3.25)", "bulk_exclusion": settings.bulk_exclusion,
                     "error_source": "; ".join(sorted({r.get("error_source", "") for r in rows}))})
    return describe(ds)


def reference_friction(frictions) -> float:
    """Friction of table 3: 0.5 (the paper's) if simulated, else the most common value."""
    frictions = [float(f) for f in frictions]
    if paper.FRICTION.value in frictions:
        return paper.FRICTION.value
    values, counts = np.unique(frictions, return_counts=True)
    return float(values[np.argmax(counts)])


def reference_inclination(ds: xr.Dataset) -> float:
    """Inclination of table 4: 25° if it has several μp, else the θ with most μp values."""
    thetas = ds["theta_deg"].values
    counts = {t: len(set(ds["friction"].values[thetas == t])) for t in np.unique(thetas)}
    if counts.get(paper.TABLE4_INCLINATION.value, 0) == max(counts.values()):
        return paper.TABLE4_INCLINATION.value
    return float(max(counts, key=counts.get))
