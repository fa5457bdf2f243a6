"""Measurement of the boundary layers of the committed flows (issue 33, point 2): what the
continuum predictor, whose φ is uniform from its no-slip plane y = 0 to its surface, misses
near the base and the free surface.

Run:  .venv/bin/python benchmarks/boundary_layers.py   (the package installed, as the README sets up)

For each committed base flow (reference/base, H = 20, 21–30°) and certified mixture
(reference_mixtures, H = 25), from its fields file:

* φ_b, the bulk packing fraction (3 d from the base and the surface);
* the base deficit D_base = Σ (φ_b − φ(y)) Δy over the bins below the bulk: the height of
  solid the DEM lacks near its base against a uniform φ_b (d; > 0: looser);
* (base flows) the ratio of the DEM's weight above y = 3 d, M(3) = Σ_{y > 3} φ ρ Δy, to the
  uniform layer's of the same inventory, φ_b ρ (H_model − 3), H_model = Σ φ Δy / φ_b: how
  far the model's τ_xy and P are off in the lower bulk because of the layers;
* the slip: v_x in the lowest bin (y = 0.5 d) over v_x at the bulk's top;
* δ, the shift of the calibrated predictor's no-slip plane that best matches the DEM's v_x
  over the bulk (:func:`analysis.comparison.steady.fit_velocity_offset`; > 0: the model's
  plane lies above the DEM's y = 0), and the same for the table-2 predictor.

Then the effect of giving the calibrated predictor these layers (issue 33, point 2;
:mod:`analysis.continuum._boundary`, the shapes of the H = 20 base flow at the mixture's θ):
for each committed mixture, with the committed coefficients and the rheology fit, the
calibrated prediction with a uniform layer and with the layers: RMS/σ of f, v_x, γ̇ and φ over
the bulk, the heavy centre of mass against the DEM's (d, with the combined error), the
no-slip offset δ and the RMS of the weight fraction above at equal heights.

Last, the base layer measured on the mixtures themselves (their local ρ_mix in I): for each
mixture the calibrated prediction with its *own* layers (in sample: what a mixture's base
layer can explain at best) and with the layers of *each other* mixture at its θ (out of
sample, the test of a mixture-measured layer as an input), against the base flow's: RMS/σ of
v_x, γ̇ and f, the heavy centre of mass, and the v_x miss split at the bulk's lowest bin
(:func:`analysis.comparison.flow_misses.velocity_parts`: Δv there, what the base layer hands
up; its change across the bulk, the bulk shear rate's share).

Prints three Markdown tables and writes benchmarks/output/boundary_layers.json.
"""

from __future__ import annotations

import functools
import glob
import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.comparison.flow_misses import velocity_parts
from analysis.comparison.steady import compare, fit_velocity_offset, predict_with_band
from analysis.continuum import BoundaryLayerError, predict, read_rheology_file
from analysis.fields.boundary_layers import measure_boundary_layers
from analysis.fields.bulk_region import bulk_mask, bulk_mean_packing_fraction
from analysis.fields.finished_cases import AnalysisSettings, is_steady, open_fields
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel, drag_model_replicates

ROOT = Path(__file__).resolve().parents[1]

EXCLUSION = 3.0
FIT = str(ROOT / "reference" / "fits" / "rheology.json")
OUT = ROOT / "benchmarks" / "output"


def measure(ds: xr.Dataset) -> dict:
    y = ds["y"].values
    width = float(ds.attrs["bin_width"])
    phi = np.nan_to_num(ds["packing_fraction"].values)
    mass_ratio = float(ds.attrs.get("mass_ratio", 1.0))
    mask = bulk_mask(ds, EXCLUSION)
    phi_b, _ = bulk_mean_packing_fraction(ds, EXCLUSION)
    first_bulk = np.flatnonzero(mask)[0]
    base_deficit = float(np.sum(phi_b - phi[:first_bulk]) * width)
    solid = float(np.sum(phi) * width)
    height_model = solid / phi_b
    above = y > EXCLUSION
    weight_ratio = (float(np.sum(phi[above]) * width / (phi_b * (height_model - EXCLUSION)))
                    if mass_ratio == 1.0 else float("nan"))  # a mixture's ρ varies with f
    v = ds["velocity_x"].values
    top = np.flatnonzero(mask)[-1]
    row = {"case": str(ds.attrs["case"]), "theta_deg": float(ds.attrs["theta_deg"]),
           "height": float(ds.attrs["layer_height_nominal"]), "phi_bulk": phi_b,
           "base_deficit": base_deficit, "weight_ratio_at_3d": weight_ratio,
           "slip_ratio": float(v[0] / v[top])}
    for label, rheology in (("table2", None), ("fitted", FIT)):
        pred = predict(float(ds.attrs["theta_deg"]), mass_ratio,
                       float(ds.attrs.get("heavy_fraction_total", 0.0)), height_model,
                       rheology=rheology)
        delta, error, _ = fit_velocity_offset(y[mask], v[mask], ds["velocity_x_stderr"].values[mask],
                                              pred["y"].values, pred["velocity_x"].values)
        row[f"offset_{label}"], row[f"offset_{label}_stderr"] = delta, error
    return row


SETTINGS = AnalysisSettings.restricted({"bulk_exclusion": EXCLUSION, "surface_ratio": 0.5,
                                        "msd_strain_window": [0.5, 1.5]})


@functools.lru_cache(maxsize=1)
def _inputs():
    """The committed coefficients, drag model and rheology fit (read once)."""
    coefficients = read_coefficients(ROOT / "reference_mixtures" / "fits" / "coefficients.json")
    return coefficients, DragCoefficientModel(coefficients), read_rheology_file(FIT)


def scored(dem: xr.Dataset, layers) -> dict:
    """The calibrated prediction of ``dem`` with ``layers`` (None: a uniform layer), scored."""
    coefficients, drag, rheology = _inputs()
    prediction = predict_with_band(dem, coefficients["b_used"], drag,
                                   SETTINGS, b_replicates=coefficients.get("b_used_replicates") or [],
                                   drag_replicates=drag_model_replicates(coefficients),
                                   rheology=rheology, boundary_layers=layers)
    comparison = compare(dem, prediction, SETTINGS)
    normalised = dict(zip(comparison["variable"].values,
                          comparison["rms_normalised_difference"].values))
    parts = velocity_parts(comparison)
    return {**{k: float(normalised[k]) for k in
               ("heavy_fraction", "velocity_x", "shear_rate", "packing_fraction")},
            "centre_of_mass_difference": float(comparison["difference_heavy_centre_of_mass"]),
            "centre_of_mass_error": math.hypot(float(comparison["dem_heavy_centre_of_mass_stderr"]),
                                               float(comparison["predicted_heavy_centre_of_mass_stderr"])),
            "velocity_offset": float(comparison["velocity_offset"]),
            "weight_above_rms": float(comparison["rms_difference_weight_fraction_above"]),
            "velocity_base_miss": parts.get("base", math.nan),
            "velocity_base_miss_stderr": parts.get("base_stderr", math.nan),
            "velocity_bulk_miss": parts.get("bulk", math.nan),
            "velocity_bulk_miss_stderr": parts.get("bulk_stderr", math.nan)}


def base_flow_layers(dem: xr.Dataset):
    base = ROOT / "reference" / "base" / f"theta{float(dem.attrs['theta_deg']):g}_mu0.5" / "fields.nc"
    return measure_boundary_layers(xr.load_dataset(base), EXCLUSION)


def effect(dem: xr.Dataset) -> dict:
    """The calibrated prediction of the mixture ``dem`` without and with the base flow's layers."""
    return {"case": str(dem.attrs["case"]), "uniform": scored(dem, None),
            "layers": scored(dem, base_flow_layers(dem))}


def mixture_layer_effect(dem: xr.Dataset, mixtures: dict) -> dict:
    """The calibrated prediction of ``dem`` with the base flow's layers, its own (in sample)
    and each other mixture's at its θ (out of sample)."""
    theta = float(dem.attrs["theta_deg"])
    case = str(dem.attrs["case"])
    row = {"case": case, "base_flow": scored(dem, base_flow_layers(dem)), "others": {}}
    try:
        own = measure_boundary_layers(dem, EXCLUSION)
    except BoundaryLayerError as error:  # a layer too thin to show its boundary layers
        row["own_error"] = str(error)
        return row
    row.update(own=scored(dem, own), own_base_inertial=[float(v) for v in own.base_inertial],
               own_slip_length=float(own.slip_length))
    for other, ds in mixtures.items():
        if other != case and float(ds.attrs["theta_deg"]) == theta:
            try:
                row["others"][other] = scored(dem, measure_boundary_layers(ds, EXCLUSION))
            except BoundaryLayerError as error:
                row["others"][other] = {"error": str(error)}
    return row


def velocity_cell(r: dict) -> str:
    return (f"{r['velocity_x']:.2f} | {r['velocity_base_miss']:+.3f} ± {r['velocity_base_miss_stderr']:.3f} | "
            f"{r['velocity_bulk_miss']:+.3f} ± {r['velocity_bulk_miss_stderr']:.3f} | "
            f"{r['shear_rate']:.2f} | {r['heavy_fraction']:.2f} | "
            f"{r['centre_of_mass_difference']:+.3f} ± {r['centre_of_mass_error']:.3f}")


def main() -> int:
    files = sorted(glob.glob(str(ROOT / "reference" / "base" / "*" / "fields.nc")))
    files += sorted(glob.glob(str(ROOT / "reference_mixtures" / "mixture" / "*" / "fields.nc")))
    rows = []
    for path in files:
        ds = xr.load_dataset(path)
        if is_steady(ds):
            rows.append(measure(ds))
    print("| case | H | φ_b | D_base (d) | M(3)/M_uniform(3) | v_x(0.5)/v_x(bulk top) "
          "| δ table 2 (d) | δ fitted (d) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['case']} | {r['height']:g} | {r['phi_bulk']:.4f} | {r['base_deficit']:.3f} | "
              f"{r['weight_ratio_at_3d']:.4f} | {r['slip_ratio']:.3f} | "
              f"{r['offset_table2']:.2f} ± {r['offset_table2_stderr']:.2f} | "
              f"{r['offset_fitted']:.2f} ± {r['offset_fitted_stderr']:.2f} |")
    paths = sorted(glob.glob(str(ROOT / "reference_mixtures" / "mixture" / "*" / "fields.nc")))
    mixtures = {}
    for path in paths:
        dem, = open_fields([path], SETTINGS)
        mixtures[str(dem.attrs["case"])] = dem
    effects = [effect(dem) for dem in mixtures.values()]
    print("\n| mixture | layer | f RMS/σ | v_x RMS/σ | γ̇ RMS/σ | φ RMS/σ | heavy centre of mass, "
          "model − DEM (d) | δ (d) | RMS Δ(M/M0) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for e in effects:
        for label in ("uniform", "layers"):
            r = e[label]
            print(f"| {e['case']} | {label} | {r['heavy_fraction']:.2f} | {r['velocity_x']:.2f} | "
                  f"{r['shear_rate']:.2f} | {r['packing_fraction']:.2f} | "
                  f"{r['centre_of_mass_difference']:+.3f} ± {r['centre_of_mass_error']:.3f} | "
                  f"{r['velocity_offset']:+.2f} | {r['weight_above_rms']:.4f} |")
    mixture_layers = [mixture_layer_effect(dem, mixtures) for dem in mixtures.values()]
    print("\n| mixture | base layer from | v_x RMS/σ | Δv_x at the bulk's foot, DEM − model "
          "| its change across the bulk | γ̇ RMS/σ | f RMS/σ | heavy centre of mass, model − DEM (d) |")
    print("|---|---|---|---|---|---|---|---|")
    for e in mixture_layers:
        print(f"| {e['case']} | the base flow at its θ | {velocity_cell(e['base_flow'])} |")
        if "own" in e:
            print(f"| {e['case']} | itself (in sample) | {velocity_cell(e['own'])} |")
        for other, r in e["others"].items():
            if "error" not in r:
                print(f"| {e['case']} | {other} | {velocity_cell(r)} |")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "boundary_layers.json").write_text(json.dumps(
        {"flows": rows, "effect": effects, "mixture_layers": mixture_layers}, indent=1, default=float))
    print(json.dumps({"cases": len(rows), "mixtures": len(effects)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
