"""Run one case of a scene end to end and write its outputs (used by the workflow).

Outputs are written to temporary names and renamed into place, so a crash never leaves a
truncated file under its final name.
"""

from __future__ import annotations

import logging
import os
from dataclasses import fields as dataclass_fields
from pathlib import Path

import numpy as np
import xarray as xr

from ..campaign import CaseSpec, tracers_per_run
from ..contact import ContactModel
from ..netcdf import netcdf_safe, write_netcdf_atomic
from ..variables import describe
from .base import load_base
from .chute import ChuteCase, ChuteSimulation, Protocol, TracerSetup

LOG = logging.getLogger(__name__)


def _pick(cls, values: dict):
    names = {f.name for f in dataclass_fields(cls)}
    return cls(**{k: v for k, v in values.items() if k in names})


def chute_case(scene: dict, spec: CaseSpec) -> ChuteCase:
    """The :class:`ChuteCase` of a case of a scene."""
    contact = _pick(ContactModel, {**scene["contact"], "friction": spec.friction})
    protocol = _pick(Protocol, scene["protocol"])
    studies = scene["studies"]
    tracer = None
    if spec.study == "tracer":
        settings = studies["tracer"]
        tracer = _pick(TracerSetup, {**settings, "height": spec.tracer_height,
                                     "per_run": tracers_per_run(scene)})
        protocol.n_blocks = int(settings["runs"])
        height = studies["base"]["height"]
    else:
        height = studies[spec.study]["height"]
    return ChuteCase(
        name=spec.name, study=spec.study, theta_deg=spec.theta_deg, height=float(height),
        length_x=float(scene["box"]["length_x"]), length_z=float(scene["box"]["length_z"]),
        mass_ratio=spec.mass_ratio, heavy_fraction=spec.heavy_fraction,
        seed=int(scene["seed"]), bin_width=float(scene["bin_width"]), contact=contact,
        protocol=protocol, tracer=tracer,
        initial_arrangement=studies.get("mixture", {}).get("initial_arrangement", "heavy_on_top"))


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


def run_case(scene: dict, spec: dict, base_file: str, fields_out: str,
             restart_in: str | None = None, restart_out: str | None = None,
             tracers_out: str | None = None, base_fields: str | None = None,
             lammps_log: str | None = None, checkpoint_dir: str | None = None,
             checkpoint_seconds: float = 300.0) -> None:
    """Run one case; with ``checkpoint_dir`` it resumes from the latest checkpoint there."""
    spec = CaseSpec(**spec)
    case = chute_case(scene, spec)
    LOG.info("case %s: theta %.2f deg, m_H %g, f_T %g, dt %.4g (t_c/%g)", case.name,
             case.theta_deg, case.mass_ratio, case.heavy_fraction, case.timestep,
             1 / case.contact.timestep_fraction)
    base = load_base(base_file)
    if spec.study == "tracer":
        sim = ChuteSimulation(case, restart_file=restart_in, lammps_log=lammps_log,
                              checkpoint_dir=checkpoint_dir, checkpoint_seconds=checkpoint_seconds)
    else:
        sim = ChuteSimulation(case, base_positions=base["positions"], lammps_log=lammps_log,
                              checkpoint_dir=checkpoint_dir, checkpoint_seconds=checkpoint_seconds)
    try:
        production, equilibration = sim.execute()
        if spec.study == "tracer":
            with xr.open_dataset(base_fields) as base_ds:
                equilibration = {k: base_ds.attrs[k] for k in (
                    "steady_state_status", "steady_state_time", "equilibration_time")
                    if k in base_ds.attrs}
            equilibration["steady_state_source"] = f"base case {spec.base_case}"
        ds = sim.fields_dataset(production, equilibration)
        ds.attrs["base_file"] = os.path.basename(base_file)
        ds.attrs["base_packing_fraction"] = float(base["pile_packing_fraction"])
        if restart_out:
            Path(restart_out).parent.mkdir(parents=True, exist_ok=True)
            tmp = f"{restart_out}.tmp"
            sim.write_restart(tmp)
            if sim.rank == 0:
                os.replace(tmp, restart_out)
        if sim.rank == 0:
            if tracers_out:
                write_netcdf_atomic(tracer_dataset(production["tracers"], case), tracers_out)
            write_netcdf_atomic(ds, fields_out)
        sim.discard_checkpoints()
    finally:
        sim.close()
