"""Snakemake adapter: generate the rough base (random close packing slice)."""
import logging
import sys

from analysis.dem.base import generate_base, save_base

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
p = snakemake.params
base = generate_base(p.length_x, p.length_z, p.seed, thickness=p.thickness)
logging.info("base: %d particles, pile phi = %.4f, slab phi = %.4f", len(base["positions"]),
             base["pile_packing_fraction"], base["slab_packing_fraction"])
save_base(base, snakemake.output.base)
