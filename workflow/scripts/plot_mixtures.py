"""Snakemake adapter: figs 6-14 (mixture profiles, MSD, D, T_E, segregation check)."""
import sys

import xarray as xr

from analysis import figures
from analysis.cases import open_cases

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
inp, out, sweeps = snakemake.input, snakemake.output, snakemake.params.sweeps  # noqa: F821
cases = open_cases(inp.fields)
groups = figures.sweep_groups(cases, sweeps)
temperatures = xr.load_dataset(inp.temperature)
check = xr.load_dataset(inp.segregation)
figures.plot_mixture_profiles(groups["theta_deg"], out.fig06_mixture_profiles, "theta_deg")
figures.plot_mean_square_displacement(figures.reference_case(cases, sweeps), out.fig07_mean_square_displacement)
figures.plot_diffusivity_profiles(groups["theta_deg"], out.fig08_diffusivity_profiles, "theta_deg")
figures.plot_effective_temperature(temperatures, groups["theta_deg"],
                                   out.fig09_effective_temperature_inclination, "theta_deg", "9")
figures.plot_mass_ratio_profiles(groups["mass_ratio"], out.fig10_mass_ratio_profiles)
figures.plot_effective_temperature(temperatures, groups["mass_ratio"],
                                   out.fig11_effective_temperature_mass_ratio, "mass_ratio", "11")
figures.plot_diffusivity_shear_rate(xr.load_dataset(inp.diffusivity), out.fig12_diffusivity_shear_rate)
figures.plot_segregation_check(check, groups["theta_deg"], out.fig13_segregation_check_inclination,
                               "theta_deg", "13")
figures.plot_segregation_check(check, groups["mass_ratio"], out.fig14_segregation_check_mass_ratio,
                               "mass_ratio", "14")
