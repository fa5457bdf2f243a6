"""Snakemake adapter: run one DEM case (base, mixture or tracer) through LAMMPS."""
import logging
import sys

from analysis.dem.run import run_case

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO,
                    format="%(asctime)s %(levelname)s %(message)s")
inp, out, params = snakemake.input, snakemake.output, snakemake.params  # noqa: F821
run_case(params.scene, params.case, inp.base, out.fields,
         restart_in=inp.get("restart"), restart_out=out.get("restart"),
         tracers_out=out.get("tracers"), base_fields=inp.get("base_fields"),
         lammps_log=params.lammps_log, checkpoint_dir=params.checkpoint_dir,
         checkpoint_seconds=params.checkpoint_seconds)
