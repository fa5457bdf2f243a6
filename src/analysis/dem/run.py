"""Run one case of a scene end to end and write its outputs (used by the workflow).

Outputs are written to temporary names and renamed into place, so a crash never leaves a
truncated file under its final name.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.core.files import atomic_path
from analysis.core.netcdf import TITLES, netcdf_safe, write_netcdf_atomic
from analysis.core.variables import describe
from analysis.dem import signals
from analysis.dem.base import load_base
from analysis.dem.bracket import Bracket, bracket_dataset
from analysis.dem.case import ChuteCase, chute_case
from analysis.dem.chute import ChuteSimulation
from analysis.fields.snapshot import snapshot_dataset

LOG = logging.getLogger(__name__)


def tracer_dataset(records: list[dict], case: ChuteCase) -> xr.Dataset:
    """Per-tracer results of a tracer case (§4.1, eq. 3.28)."""
    keys = ("block", "atom_id", "initial_height", "final_height", "sinking_velocity",
            "mean_velocity_y", "contact_force_y_normal", "contact_force_y_tangential")
    data = {k: np.concatenate([r[k] for r in records]) for k in keys}
    ds = xr.Dataset({k: ("tracer", np.asarray(v)) for k, v in data.items()})
    ds["contact_force_y"] = ("tracer", data["contact_force_y_normal"] + data["contact_force_y_tangential"])
    # tracers' forces: time averages over the recording, on the tracer (buoyancy + drag)
    for name in ("contact_force_y", "contact_force_y_normal", "contact_force_y_tangential"):
        ds[name].attrs["cell_methods"] = "time: mean"
    ds["sinking_velocity"].attrs["comment"] = "v = -(y_end - y_start) / t_record"
    ds.attrs.update(netcdf_safe(case.attributes()))
    ds.attrs["record_time"] = float(records[0]["record_time"])
    ds.attrs["n_force_samples_per_tracer"] = int(records[0]["n_force_samples"])
    ds.attrs["net_gravity_force"] = "(m_H - 1) cos(theta) (eq. 3.26) balanced by c pi eta v (eq. 3.28)"
    return describe(ds)


def run_case(config: dict, base_file: str, fields_out: str,
             restart_in: str | None = None, restart_out: str | None = None,
             tracers_out: str | None = None, base_fields: str | None = None,
             lammps_log: str | None = None, checkpoint_dir: str | None = None,
             checkpoint_seconds: float = math.inf, progress_seconds: float = math.inf) -> None:
    """Run one case (``config`` from :func:`analysis.campaign.config.case_config`) and write its
    outputs; with ``checkpoint_dir`` it checkpoints every ``checkpoint_seconds`` of wall
    time and resumes from the latest checkpoint there."""
    if config.get("certification") == "bracket":
        run_bracketed_case(config, base_file, fields_out, lammps_log=lammps_log,
                           checkpoint_dir=checkpoint_dir, checkpoint_seconds=checkpoint_seconds,
                           progress_seconds=progress_seconds)
        return
    case = chute_case(config)
    study = case.study
    LOG.info("case %s: theta %.2f deg, m_H %g, f_T %g, dt %.4g (t_c/%g)", case.name,
             case.theta_deg, case.mass_ratio, case.heavy_fraction, case.timestep,
             1 / case.contact.timestep_fraction)
    base = load_base(base_file)
    start = dict(restart_file=restart_in) if study == "tracer" else dict(
        base_positions=base["positions"])
    sim = ChuteSimulation(case, lammps_log=lammps_log, checkpoint_dir=checkpoint_dir,
                          checkpoint_seconds=checkpoint_seconds,
                          progress_seconds=progress_seconds, **start)
    try:
        production, equilibration = sim.execute()
        if study == "tracer":
            with xr.open_dataset(base_fields) as base_ds:
                equilibration = {k: base_ds.attrs[k] for k in (
                    "steady_state_status", "steady_state_time", "equilibration_time")
                    if k in base_ds.attrs}
            equilibration["steady_state_source"] = f"base case {Path(base_fields).parent.name}"
        ds = sim.fields_dataset(production, equilibration)
        if study == "mixture":  # the layer's final configuration (analysis.fields.snapshot)
            ds = ds.merge(snapshot_dataset([sim.snapshot()], [case.initial_arrangement or "single"]),
                          combine_attrs="override")
        ds.attrs["base_file"] = os.path.basename(base_file)
        ds.attrs["base_packing_fraction"] = float(base["pile_packing_fraction"])
        if restart_out:
            with atomic_path(restart_out, commit=sim.rank == 0, unique=False) as tmp:
                sim.write_restart(str(tmp))  # collective: one name on every rank
        if sim.rank == 0:
            if tracers_out:
                write_netcdf_atomic(tracer_dataset(production["tracers"], case), tracers_out)
            write_netcdf_atomic(ds, fields_out, title=TITLES["fields.nc"])
        sim.discard_checkpoints()
        LOG.info("case %s finished: %s, %.1f (d/g)^0.5 simulated (%.1f of production) in "
                 "%.0f s of wall time; fields in %s", case.name,
                 ds.attrs.get("steady_state_status", "unknown"), ds.attrs["simulated_time"],
                 ds.attrs["production_time"], ds.attrs["wall_seconds"], fields_out)
    finally:
        sim.close()


def run_bracketed_case(config: dict, base_file: str, fields_out: str, lammps_log=None,
                       checkpoint_dir=None, checkpoint_seconds: float = math.inf,
                       progress_seconds: float = math.inf) -> None:
    """A mixture certified by a bracket (:mod:`.bracket`): both starts at once, the first
    one's production, both histories in the fields file."""

    LOG.info("case %s: bracket of the starts %s (one process each)", config["name"],
             " and ".join(config["bracket"]["starts"]))
    bracket = Bracket(config, base_file, lammps_log=lammps_log, checkpoint_dir=checkpoint_dir,
                      checkpoint_seconds=checkpoint_seconds, progress_seconds=progress_seconds)
    results, stopped = bracket.run()
    if stopped is not None:
        bracket.finish(discard=False)
        raise signals.StoppedBySignal(stopped - 128, (
            f"{config['name']}: the bracket's starts stopped on a signal with their "
            f"checkpoints in {checkpoint_dir}; run the same command again to resume"))
    try:
        with bracket.keep_alive():
            ds = bracket_dataset(results, config)
            base = load_base(base_file)
            ds.attrs["base_file"] = os.path.basename(base_file)
            ds.attrs["base_packing_fraction"] = float(base["pile_packing_fraction"])
            write_netcdf_atomic(ds, fields_out, title=TITLES["fields.nc"])
    except BaseException:
        bracket.finish(discard=False)  # the starts exit; their checkpoints stay
        raise
    bracket.finish(discard=True)
    if checkpoint_dir and Path(checkpoint_dir).is_dir() and not any(Path(checkpoint_dir).iterdir()):
        Path(checkpoint_dir).rmdir()
    LOG.info("case %s finished: %s, %.1f (d/g)^0.5 simulated per start (%.1f of production) "
             "in %.0f s of wall time; fields in %s", config["name"],
             ds.attrs.get("steady_state_status", "unknown"), ds.attrs["simulated_time"],
             ds.attrs["production_time"], ds.attrs["wall_seconds"], fields_out)
