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

Prints a Markdown table and writes benchmarks/output/boundary_layers.json.
"""

from __future__ import annotations

import glob
import json
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.comparison.steady import fit_velocity_offset
from analysis.continuum import predict
from analysis.fields.bulk_region import bulk_mask, bulk_mean_packing_fraction
from analysis.fields.finished_cases import is_steady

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
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "boundary_layers.json").write_text(json.dumps(rows, indent=1, default=float))
    print(json.dumps({"cases": len(rows)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
