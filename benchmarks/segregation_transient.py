"""The DEM's approach to the segregated state against the time-dependent continuum model.

The paper states only that segregation from heavy-on-top takes ~3000 (d/g)^½ at H = 25; the
model's transport equation (3.21) predicts the whole transient.  For mixture fields files
with an equilibration history (the heavy-on-top runs of ``benchmarks/warm_start.py``, a
bracket of ``benchmarks/bracket.py``, any campaign mixture) this runs
:func:`analysis.comparison.transient.transient_table`: Δy(t) of the DEM and of ``evolve`` from the
DEM's first segment, and the relaxation times τ of both (exponential fits), with b and c as
given (the paper's 0.041 and 3 by default, or a campaign's ``fits/coefficients.json``).

    python benchmarks/segregation_transient.py benchmarks/output/h10_seed2013/warm_start_heavy_on_top.nc [...]

Writes ``<output>/segregation_transient.{nc,png,json}``; prints a line per history and, as
its last line, a JSON object.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import xarray as xr

from analysis.comparison.transient import transient_table
from analysis.core import paper
from analysis.core.netcdf import write_netcdf_atomic
from analysis.report.figures.prediction import plot_transient

OUTPUT = Path(__file__).resolve().parent / "output"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="+", type=Path, help="mixture fields.nc files")
    parser.add_argument("--b", type=float, default=paper.DIFFUSIVITY_SLOPE.value,
                        help=f"D = b shear rate (paper {paper.DIFFUSIVITY_SLOPE.value:g})")
    parser.add_argument("--c", type=float, default=paper.DRAG_COEFFICIENT.value,
                        help=f"Stokes drag coefficient (paper ~{paper.DRAG_COEFFICIENT.value:g})")
    parser.add_argument("--coefficients", type=Path,
                        help="fits/coefficients.json of a campaign: its b_used and c instead")
    parser.add_argument("--output", type=Path, default=OUTPUT)
    args = parser.parse_args(argv)
    b, c, source = args.b, args.c, "given (the paper's values by default)"
    if args.coefficients:
        from analysis.fits.coefficients import read_coefficients
        from analysis.fits.drag import DragCoefficientModel

        doc = read_coefficients(args.coefficients)
        b, c, source = doc["b_used"], DragCoefficientModel(doc), str(args.coefficients)
    cases = [xr.load_dataset(path) for path in args.fields]
    table, rows = transient_table(cases, b, c)
    args.output.mkdir(parents=True, exist_ok=True)
    write_netcdf_atomic(table, args.output / "segregation_transient.nc",
                        title="Approach to the segregated state: DEM against eq. 3.21")
    plot_transient(rows, args.output / "segregation_transient.png")
    for row in rows:
        print(f"{row['case']} {row['start']}: H = {row['height']:.2f}, Δy "
              f"{row['dem_separation'][0]:.2f} → {row['dem_separation'][-1]:.2f} (model → "
              f"{row['model_separation'][-1]:.2f}, steady {row['model_steady_separation']:.2f}); "
              f"tau DEM {row['dem_relaxation_time']:.4g}, model {row['model_relaxation_time']:.4g}, "
              f"ratio {row['relaxation_time_ratio']:.3g}")
    summary = {"b": float(b), "c": str(getattr(c, "description", c)), "coefficients": source,
               "histories": [f"{r['case']} {r['start']}" for r in rows],
               "tau_dem": [r["dem_relaxation_time"] for r in rows],
               "tau_model": [r["model_relaxation_time"] for r in rows],
               "tau_ratio": [r["relaxation_time_ratio"] for r in rows]}
    (args.output / "segregation_transient.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
