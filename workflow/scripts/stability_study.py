"""Snakemake adapter: the numerical-stability study (stiffness x time step)."""
import logging
import sys

from analysis.dem.base import load_base
from analysis.dem.stability import stability_study
from analysis.report.stability import write_stability_outputs

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
p = snakemake.params
base = load_base(snakemake.input.base)
study = stability_study(p.settings["normal_stiffness"], p.settings["timestep_fraction"],
                        p.settings["mass_ratios"], base["positions"],
                        p.box_length, gas=p.settings.get("gas"), chute=p.settings.get("chute"),
                        restitution=p.restitution, default_stiffness=p.default_stiffness,
                        default_fraction=p.default_fraction)
write_stability_outputs(study, snakemake.output.data, snakemake.output.table,
                        snakemake.output.figure, snakemake.output.html)
