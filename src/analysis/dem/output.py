"""The fields file of one DEM case: per-bin block means, equilibration history, attributes.

:func:`fields_dataset` turns the driver's production and equilibration results into the
xarray Dataset of :func:`analysis.fields.profiles.build_fields` (every variable described by the
catalogue of :mod:`analysis.core.variables`), with the case's definition and the run's own
numbers as attributes.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from analysis.core.variables import describe
from analysis.dem.case import ChuteCase
from analysis.fields.ordering import LAYERING_THRESHOLD, ordering_status
from analysis.fields.profiles import build_fields, trim_empty_bins

#: where y = 0 lies (stated in every fields file)
Y_ORIGIN = "plane through the highest base-particle centre"


def _add_ordering(ds: xr.Dataset, production: dict, equilibration: dict) -> None:
    """The ordering measures after every equilibration segment and production block, and
    the case's ordering status (:func:`analysis.fields.ordering.ordering_status`)."""
    amplitudes, times = [], []
    layering = equilibration.get("equilibration_layering_amplitude")
    if layering is not None and np.size(layering) == ds.sizes.get("segment", -1):
        ds["equilibration_layering_amplitude"] = ("segment", np.asarray(layering))
        ds["equilibration_bond_order"] = ("segment", np.asarray(
            equilibration["equilibration_bond_order"]))
        amplitudes += list(layering)
        times += list(ds["equilibration_time_axis"].values)
    records = production.get("ordering") or []
    if len(records) == ds.sizes["block"]:
        ds["block_layering_amplitude"] = ("block", np.array([r["layering_amplitude"] for r in records]))
        ds["block_bond_order"] = ("block", np.array([r["bond_order"] for r in records]))
        end = float(times[-1]) if times else 0.0
        amplitudes += list(ds["block_layering_amplitude"].values)
        times += list(end + ds["block_end_time"].values)
    status, onset = ordering_status(amplitudes, times)
    ds.attrs["ordering_status"] = status
    ds.attrs["ordering_onset_time"] = onset
    ds.attrs["ordering_threshold"] = LAYERING_THRESHOLD
    ds.attrs["layering_amplitude_max"] = float(np.nanmax(amplitudes)) if np.isfinite(
        np.asarray(amplitudes, dtype=float)).any() else float("nan")


def fields_dataset(case: ChuteCase, production: dict, equilibration: dict, run: dict) -> xr.Dataset:
    """The fields Dataset of ``case``.

    ``production``: the driver's production result (block data, edges, lags, block times);
    ``equilibration``: its equilibration result (verdict, histories); ``run``: the run's
    attributes (:meth:`.chute.ChuteSimulation.run_attributes`).
    """
    edges = production["edges"]
    attrs = case.attributes()
    attrs.update({k: v for k, v in equilibration.items()
                  if np.ndim(v) == 0 and k != "status"})
    timestep = case.timestep
    attrs.update({
        **{k: run[k] for k in ("n_base_particles", "n_flowing_particles", "n_heavy_particles",
                               "atoms", "steps", "simulated_time")},
        "production_time": production["production_steps"] * timestep,
        "sample_interval": production["sample_interval"],
        "wall_seconds": run["wall_seconds"],
        "resumed_from_checkpoint": run["resumed_from_checkpoint"],
        "production_samples_per_block": int(production["samples_per_block"]),
        "production_stopped_by": production["stopped_by"],
        "production_error": production["production_error"],
        "production_target_error": (float("nan") if case.protocol.target_error is None
                                    else case.protocol.target_error),
        "lammps_version": run["lammps_version"],
        "mpi_ranks": run["mpi_ranks"],
        **{k: v for k, v in run.items() if k.startswith("inventory_")},
        "y_origin": Y_ORIGIN,
    })
    ds = build_fields(edges, case.length_x * case.length_z * case.bin_width, case.mass_ratio,
                      production["blocks"], lag_times=production["lag_times"],
                      msd_fit_start=case.protocol.msd_fit_start, attrs=attrs,
                      block_duration=production["block_duration"], store_blocks=True)
    n_blocks = production["n_blocks"]
    ds = ds.assign_coords(block=("block", np.arange(n_blocks)))
    ds["block_end_time"] = ("block", (np.arange(n_blocks) + 1) * production["block_duration"])
    ds["block_wall_seconds"] = ("block", production["block_wall_seconds"])
    ds["block_samples"] = ("block", np.asarray(production["block_samples"], dtype=np.int64))
    if "equilibration_kinetic_energy" in equilibration:
        energy = equilibration["equilibration_kinetic_energy"]
        seg = equilibration.get("equilibration_segment_time", case.protocol.segment_time)
        ds = ds.assign_coords(equilibration_time_axis=(
            "segment", (np.arange(len(energy)) + 1) * seg))
        ds["equilibration_kinetic_energy"] = ("segment", energy)
    separation = equilibration.get("equilibration_separation")
    if separation is not None and np.size(separation) == ds.sizes.get("segment", -1):
        ds["equilibration_separation"] = ("segment", np.asarray(separation))
        ds["equilibration_mean_height"] = ("segment", np.asarray(
            equilibration["equilibration_mean_height"]))
    _add_ordering(ds, production, equilibration)
    history = equilibration.get("equilibration_heavy_fraction")
    if history is not None and np.ndim(history) == 2 and np.shape(history)[1] == ds.sizes["y"]:
        ds["equilibration_heavy_fraction"] = (("segment", "y"), np.asarray(history))
        for key in ("equilibration_velocity_x", "equilibration_number_density"):
            series = np.asarray(equilibration.get(key, []), dtype=float)
            if series.ndim == 2 and series.shape[1] == ds.sizes["y"] and 0 < len(series) <= len(history):
                # recorded from a resumption on (an older checkpoint): aligned at the end
                padded = np.full(np.shape(history), np.nan)
                padded[len(history) - len(series):] = series
                ds[key] = (("segment", "y"), padded)
    return describe(trim_empty_bins(ds))
