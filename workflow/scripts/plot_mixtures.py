"""Snakemake adapter: figs 6-14 (mixture profiles, MSD, D, T_E, segregation check)."""
import sys

import xarray as xr

from analysis.fields.finished_cases import AnalysisSettings, open_fields
from analysis.report.figures import diffusion, mixtures
from analysis.report.sweeps import reference_case, sweep_groups

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out, p = snakemake.input, snakemake.output, snakemake.params
surface = {"surface_ratio": p.surface_ratio}
cases = open_fields(inp.fields, AnalysisSettings(msd_strain_window=p.msd_strain_window))
groups = sweep_groups(cases, p.sweeps)
temperatures = xr.load_dataset(inp.temperature)
check = xr.load_dataset(inp.segregation)
mixtures.plot_mixture_profiles(groups["theta_deg"], out.fig06_mixture_profiles, "theta_deg", **surface)
diffusion.plot_mean_square_displacement(reference_case(cases, p.sweeps), out.fig07_mean_square_displacement)
diffusion.plot_diffusivity_profiles(groups["theta_deg"], out.fig08_diffusivity_profiles, "theta_deg", **surface)
mixtures.plot_effective_temperature(temperatures, groups["theta_deg"],
                                    out.fig09_effective_temperature_inclination, "theta_deg", "9", **surface)
mixtures.plot_mass_ratio_profiles(groups["mass_ratio"], out.fig10_mass_ratio_profiles, **surface)
mixtures.plot_effective_temperature(temperatures, groups["mass_ratio"],
                                    out.fig11_effective_temperature_mass_ratio, "mass_ratio", "11", **surface)
diffusion.plot_diffusivity_shear_rate(xr.load_dataset(inp.diffusivity), out.fig12_diffusivity_shear_rate)
mixtures.plot_segregation_check(check, groups["theta_deg"], out.fig13_segregation_check_inclination,
                                "theta_deg", "13")
mixtures.plot_segregation_check(check, groups["mass_ratio"], out.fig14_segregation_check_mass_ratio,
                                "mass_ratio", "14")
