"""The flow series of a bracket in progress, written out for the mixtures published before
they were recorded (issue 33, point 4).

A mixture run since issue 33 records v_x(y) and the number density n(y) of every 10 (d/g)^½
equilibration segment, and its v_x, γ̇ and φ errors are those of its production mean with
the correlation of those segments (:mod:`analysis.fields.steady_errors`).  The mixtures
published before keep block errors, which understate.  A rerun of such a case records the
series from its first segment; even before it certifies (a bracket at 25° relaxes over
τ ≈ 1300–1700 (d/g)^½) its segments sample the fluctuations of the same flow.  This module
writes the committed segments of each start of a case's bracket, read from its checkpoints,
into one NetCDF file (``start × segment × y``, the bins from the base as the fields'):

    python -m analysis.campaign flow-series --scene reference_mixtures \\
        --case theta25_mH3_fT0.5 --to reference_mixtures/flow_series

and the scene's ``flow_series_from`` folder gives the comparison of a case without series of
its own the error of its production mean from them
(:func:`analysis.fields.steady_errors.with_flow_errors_from`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.core.netcdf import write_netcdf_atomic
from analysis.core.variables import describe
from analysis.dem.case import chute_case, profile_bin_edges
from analysis.dem.checkpoint import STATE_FILE, read_committed_state
from analysis.fields.steady_errors import FLOW_SERIES_CASE_KEYS


class FlowSeriesError(ValueError):
    """A case whose checkpoints cannot give its flow series."""


def flow_series_dataset(config: dict, checkpoints) -> xr.Dataset:
    """The flow series of the bracketed mixture ``config`` (:func:`case_config`) from the
    committed checkpoint of each of its starts under ``checkpoints`` (the case's folder,
    ``results/<scene>/checkpoints/mixture/<case>``): ``equilibration_velocity_x`` and
    ``equilibration_number_density`` (start, segment, y), ``equilibration_kinetic_energy``
    (start, segment), NaN past a start's last segment; the case's attributes.
    :class:`FlowSeriesError` for a case without a bracket, a start without a checkpoint or
    segments, or a checkpoint of another case (θ, m_H, f_T, H, box, friction, bins: the
    attributes :data:`FLOW_SERIES_CASE_KEYS` that the fields it serves must share)."""
    case = chute_case(config)
    starts = list((config.get("bracket") or {}).get("starts") or [])
    if case.study != "mixture" or not starts:
        raise FlowSeriesError(f"{case.name}: not a bracketed mixture; only a bracket's starts "
                              "record flow series")
    expected = {k: v for k, v in case.attributes().items() if k in FLOW_SERIES_CASE_KEYS}
    records, attributes = [], None
    for start in starts:
        folder = Path(checkpoints) / start
        state = read_committed_state(folder)
        if state is None:
            raise FlowSeriesError(f"{case.name}: no committed checkpoint in {folder}")
        # the driver's attributes (with the target it computed), as the checkpoint stores them
        attributes = json.loads((folder / STATE_FILE).read_text()).get("attributes")
        if attributes is None:
            raise FlowSeriesError(f"{case.name}: the checkpoint in {folder} does not store its "
                                  "case's attributes (written before they were): resume it once")
        differ = [f"{k} {attributes.get(k)} against {v}" for k, v in expected.items()
                  if not (isinstance(attributes.get(k), (int, float))
                          and math.isclose(float(attributes[k]), float(v), rel_tol=1e-9))]
        if differ:
            raise FlowSeriesError(f"{case.name}: the checkpoint in {folder} is of another case: "
                                  + "; ".join(differ))
        equilibration = state.get("equilibration") or {}
        velocity = np.asarray(equilibration.get("velocity_profiles", []), dtype=float)
        density = np.asarray(equilibration.get("density_profiles", []), dtype=float)
        energy = np.asarray(equilibration.get("energies", []), dtype=float)
        if velocity.ndim != 2 or velocity.shape != density.shape or len(velocity) == 0:
            raise FlowSeriesError(f"{case.name}: the checkpoint in {folder} holds no flow series "
                                  "(written before they were recorded, or before the first segment)")
        records.append((start, velocity, density, energy[-len(velocity):]))
    n_segments = max(len(r[1]) for r in records)
    n_bins = records[0][1].shape[1]
    edges = profile_bin_edges(case)
    if len(edges) - 1 != n_bins:
        raise FlowSeriesError(f"{case.name}: {n_bins} bins recorded, the case has {len(edges) - 1}")

    def padded(values, shape):
        out = np.full(shape, np.nan)
        out[:len(values)] = values
        return out

    segment_time = float(case.protocol.segment_time)
    ds = xr.Dataset(
        {"equilibration_velocity_x": (("start", "segment", "y"), np.stack(
            [padded(r[1], (n_segments, n_bins)) for r in records])),
         "equilibration_number_density": (("start", "segment", "y"), np.stack(
             [padded(r[2], (n_segments, n_bins)) for r in records])),
         "equilibration_kinetic_energy": (("start", "segment"), np.stack(
             [padded(r[3], (n_segments,)) for r in records])),
         "segments_recorded": ("start", np.array([len(r[1]) for r in records], dtype=np.int64))},
        coords={"start": [r[0] for r in records], "y": 0.5 * (edges[:-1] + edges[1:]),
                "segment": np.arange(n_segments)})
    ds.attrs.update({k: v for k, v in attributes.items()
                     if isinstance(v, (int, float, str)) and not isinstance(v, bool)},
                    equilibration_segment_time=segment_time,
                    flow_series_source=(f"a rerun of {case.name} ({', '.join(f'{r[0]} {len(r[1])}' for r in records)} "
                            f"segments of {segment_time:g} (d/g)^0.5, read from its checkpoints)"))
    return describe(ds)


def write_flow_series(config: dict, checkpoints, folder) -> Path:
    """:func:`flow_series_dataset` written to ``folder/<case>.nc`` (atomically); its path."""
    ds = flow_series_dataset(config, checkpoints)
    path = Path(folder) / f"{config['name']}.nc"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_netcdf_atomic(ds, path, title=f"Equilibration flow series of the bracket of {config['name']}")
    return path
