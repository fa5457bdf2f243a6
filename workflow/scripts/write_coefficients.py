"""Snakemake adapter: coefficients.json from the b and c fits (or the configured values)."""
import logging
import sys

import xarray as xr

from analysis.core.files import write_json_atomic
from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.coefficients import coefficients_document

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, p = snakemake.input, snakemake.params
fits = {name: xr.load_dataset(inp.get(name)) if inp.get(name) else None
        for name in ("diffusivity", "drag")}
doc = coefficients_document(p.scene, AnalysisSettings.restricted(p.analysis), **fits,
                            drag_from=p.drag_from)
logging.info("b = %s (%s); c: %s", doc["b_used"], doc["b_source"], doc["c_model"])
write_json_atomic(doc, snakemake.output.coefficients)
