"""Snakemake adapter: figs 15-17 (predictor lines against DEM symbols)."""
import sys

from analysis.fields.finished_cases import open_cases
from analysis.report.figures.prediction import plot_prediction
from analysis.report.sweeps import sweep_groups

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out, p = snakemake.input, snakemake.output, snakemake.params
cases = open_cases(inp.fields)
predictions = {ds.attrs["dem_case"]: ds for ds in open_cases(inp.predictions)}
comparisons = {ds.attrs["case"]: ds for ds in open_cases(inp.comparisons)}
calibrated = {ds.attrs["dem_case"]: ds for ds in open_cases(inp.get("calibrated") or [])}
groups = sweep_groups(cases, p.sweeps)
for vary, name, number in (("theta_deg", "fig15_prediction_inclination", "15"),
                           ("mass_ratio", "fig16_prediction_mass_ratio", "16"),
                           ("heavy_fraction_total", "fig17_prediction_heavy_fraction", "17")):
    plot_prediction(groups[vary], predictions, comparisons, out[name], vary, number,
                    surface_ratio=p.surface_ratio, calibrated=calibrated)
