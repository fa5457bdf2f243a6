"""Snakemake adapter: fit b of D = b shear_rate (§4.2, fig 12)."""
import logging
import sys

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, is_steady, open_fields
from analysis.fits.diffusivity_fit import diffusivity_fit_dataset
from analysis.fits.resampling import leave_one_block_out

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
settings = AnalysisSettings.restricted(snakemake.params.analysis)
cases = open_fields(snakemake.input.fields, settings)
replicates = leave_one_block_out([ds for ds in cases if is_steady(ds)])
fit = diffusivity_fit_dataset(cases, settings, replicates)
logging.info("b = %s +- %s (%s) from %d points (chi2_red %s); D_H/D_L = %s +- %s",
             fit.attrs["b"], fit.attrs["b_stderr"], fit.attrs["b_error_method"], fit.attrs["b_n_points"],
             fit.attrs["b_chi2_reduced"], fit.attrs["species_ratio"], fit.attrs["species_ratio_stderr"])
logging.info("b on the paper's subset (%s) = %s +- %s from %d points of %s",
             fit.attrs["b_paper_subset_description"], fit.attrs["b_paper_subset"],
             fit.attrs["b_paper_subset_stderr"], fit.attrs["b_paper_subset_n_points"],
             fit.attrs["b_paper_subset_cases"] or "no case")
if fit.attrs["excluded_cases"]:
    logging.warning("left out of the b fits: %s", fit.attrs["excluded_cases"])
write_netcdf_atomic(fit, snakemake.output.fit)
