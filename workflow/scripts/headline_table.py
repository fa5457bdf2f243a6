"""Snakemake adapter: the headline table (paper against measured) and the case status table."""
import json
import logging
import sys
from pathlib import Path

import xarray as xr

from analysis.core.files import write_json_atomic, write_text_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_cases
from analysis.fits.coefficients import read_coefficients
from analysis.report.headline import (
    beside_reference,
    headline_rows,
    not_measured_line,
    read_references,
    split_measured,
)
from analysis.report.html import case_status_html, headline_html

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, out, p = snakemake.input, snakemake.output, snakemake.params
optional = {name: xr.load_dataset(inp.get(name)) if inp.get(name) else None for name in (
    "buoyancy", "drag", "diffusivity", "temperature", "segregation", "error_against_run_time")}
coefficients = read_coefficients(inp.coefficients)
fields = open_cases(inp.fields)
rows = headline_rows(coefficients, AnalysisSettings.restricted(p.analysis), fields,
                     buoyancy=optional["buoyancy"], drag=optional["drag"],
                     diffusivity=optional["diffusivity"], temperatures=optional["temperature"],
                     segregation=optional["segregation"],
                     comparisons=open_cases(inp.get("comparisons") or []),
                     calibrated_comparisons=open_cases(inp.get("calibrated_comparisons") or []),
                     error_against_run_time=optional["error_against_run_time"],
                     rheology=json.loads(Path(inp.rheology).read_text()) if inp.get("rheology") else None,
                     sweeps=p.sweeps)
reference = read_references(list(inp.get("reference") or []))
rows = beside_reference(rows, reference)
shown, left_out = split_measured(rows)
for row in shown:
    logging.info("%-60s paper %-25s measured %-30s %s", row["quantity"], row["paper"],
                 row["measured"], row["verdict"])
if left_out:
    logging.warning("%s", not_measured_line(left_out))
for path, text in ((out.headline, headline_html(p.scene, rows, coefficients, fields, reference)),
                   (out.cases, case_status_html(fields))):
    write_text_atomic(path, text)
write_json_atomic({"scene": p.scene, "rows": shown, "left_out": left_out,
                   "reference_scene": reference["scene"] if reference else None}, out.rows)
