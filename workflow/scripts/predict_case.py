"""Snakemake adapter: continuum prediction (§3.3) for one DEM mixture case."""
import logging
import sys

import xarray as xr

from analysis.continuum import predict
from analysis.fields import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
p = snakemake.params  # noqa: F821
with xr.open_dataset(snakemake.input.fields) as dem:  # noqa: F821
    # same particle inventory per area as the DEM layer: H = (∫ φ dy) / φ_model
    solid_height = float((dem["packing_fraction"].fillna(0.0) * dem.attrs["bin_width"]).sum())
first = predict(p.theta_deg, p.mass_ratio, p.heavy_fraction, p.height, b=p.b, c=p.c)
height = solid_height / float(first["packing_fraction"].mean())
prediction = predict(p.theta_deg, p.mass_ratio, p.heavy_fraction, height, b=p.b, c=p.c)
prediction.attrs["height_source"] = "DEM inventory: height = integral(phi dy) / phi_model"
prediction.attrs["dem_solid_height"] = solid_height
prediction.attrs["dem_case"] = p.case
logging.info("prediction for %s: H = %.3f d", p.case, height)
write_netcdf_atomic(prediction, snakemake.output.prediction)  # noqa: F821
