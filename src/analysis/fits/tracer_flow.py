"""The state of a tracer case's own flow while its runs were recorded (§2, §4.1; issue 33).

A tracer case continues its base flow from the base flow's steady restart, and its runs
follow each other in one trajectory of hundreds of (d/g)^½.  The drag law (3.28),
(m_H − 1) cos θ = c π η v, is a statement about the disordered dense flow whose η the base
flow measured; a small periodic box can order into sliding planes on that time scale (the
seed-2014 25° m_H = 2 case of 420 runs did, in its last fifth: v_x at y = 15.5 d went from
6.6 to 14.3 (g d)^½ and its binned density oscillated from bin to bin), and then the later
tracers sink through another medium while the fit would use one η for the case.

Two measures of the case's own fields (``fields.nc``, one entry per production block = run):

* **ordering** — the layering amplitude ψ_y of its particles after every run
  (``block_layering_amplitude``, :mod:`analysis.fields.ordering`; recorded for tracer cases
  from 2026-12-24 on).  :func:`disordered_runs` keeps the runs before the ordering onset
  (:func:`analysis.fields.ordering.ordering_status`: the first of :data:`PERSISTENCE`
  consecutive records whose median exceeds ψ_y = 0.35) and rebuilds the case's flow from
  those runs' block means, so η and φ while recorded are those of the disordered flow.  A
  case without the record is ``not_measured`` and is used as it is (the published cases
  before that date; :func:`flow_drift` is their only check).
* **drift** — :func:`flow_drift`: v_x at the tracer height per run, averaged over tenths of
  the runs kept; the largest relative departure of a tenth from the first.  It is reported
  with every case, not used to leave one out: a slow flow wanders by tens of per cent
  (22°: 1.2 → 1.9 (g d)^½) and the viscosity while recorded absorbs that, while an ordered
  flow is another medium.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.fields.ordering import LAYERING_THRESHOLD, NOT_MEASURED, ORDERED, ordering_status
from analysis.fields.profiles import rebuild_fields

#: the tracers.nc attributes that carry the flow state into the drag fit's points
STATE_ATTRIBUTES = ("flow_ordering_status", "flow_ordering_onset_run", "runs_after_ordering",
                    "flow_velocity_drift")


def flow_drift(fields: xr.Dataset, height: float, parts: int = 10) -> dict:
    """How far a tracer case's own flow moved while its runs were recorded: the velocity
    v_x at ``height`` (the bin containing it) per block, averaged over ``parts`` consecutive
    parts of the blocks; the largest relative departure of a part from the first part.  The
    runs of one case follow each other in one trajectory, so a flow that changes state
    (a small box ordering into sliding planes) changes η under the later tracers while the
    fit uses one η for the case."""
    velocity = np.asarray(fields["block_velocity_x"].values, dtype=float)
    y = np.asarray(fields["y"].values, dtype=float)
    column = int(np.argmin(np.abs(y - height)))
    series = velocity[:, column]
    chunks = np.array_split(series, min(parts, series.size))
    means = np.array([float(np.nanmean(c)) for c in chunks])
    departure = (means - means[0]) / means[0]
    worst = int(np.argmax(np.abs(departure)))
    return {"height": float(y[column]), "part_means": means.tolist(),
            "largest_departure": float(departure[worst]), "at_part": worst}


def disordered_runs(tracers: xr.Dataset, flow: xr.Dataset | None):
    """``(tracers, flow)`` restricted to the runs recorded before the case's own flow
    ordered, with the flow state in the tracers' attributes (:data:`STATE_ATTRIBUTES`).

    ``flow`` is the tracer case's fields (None: no check, status ``not_measured``).  Without
    an ordering onset both come back unchanged (apart from the attributes); with one at run
    k, the tracers of runs ≥ k are dropped and the flow is rebuilt from its blocks 0 … k−1
    (:func:`analysis.fields.profiles.rebuild_fields`), or is None when k = 0 (no run left).
    """
    tracers = tracers.copy()
    status, onset = NOT_MEASURED, math.nan
    if flow is not None and "block_layering_amplitude" in flow:
        status, onset = ordering_status(flow["block_layering_amplitude"].values)
    ordered = status == ORDERED
    if ordered and onset > 0 and "block_number_density" not in flow:
        raise ValueError(f"{tracers.attrs.get('case')}: its fields record ordering but no "
                         "block means to rebuild the disordered runs' flow from")
    runs = tracers["block"].values
    kept_blocks = None if flow is None or "block" not in flow.dims else flow.sizes["block"]
    after = 0
    if ordered:
        kept_blocks = int(onset)
        after = int(np.unique(runs[runs >= kept_blocks]).size)
        tracers = tracers.isel(tracer=np.flatnonzero(runs < kept_blocks))
    drift = math.nan
    height = tracers.attrs.get("tracer_height")
    if kept_blocks and "block_velocity_x" in flow and height is not None:
        drift = flow_drift(flow.isel(block=slice(0, kept_blocks)), float(height))["largest_departure"]
    if ordered:
        flow = rebuild_fields(flow, slice(0, kept_blocks)) if kept_blocks else None
    tracers.attrs.update({"flow_ordering_status": status,
                          "flow_ordering_onset_run": -1 if math.isnan(onset) else int(onset),
                          "runs_after_ordering": after, "flow_velocity_drift": drift})
    return tracers, flow


def state_reason(attrs: dict) -> str | None:
    """The reason a tracer case is left out for its flow state (every run after its flow
    ordered), or None."""
    if attrs.get("flow_ordering_status") == ORDERED and attrs.get("flow_ordering_onset_run") == 0:
        return (f"its own flow was ordered from its first run (layering amplitude above "
                f"{LAYERING_THRESHOLD:g}): no disordered run")
    return None


def state_note(attrs: dict) -> str:
    """'runs ≥ k left out: the flow ordered there' for a case that kept its earlier runs."""
    after = int(attrs.get("runs_after_ordering", 0) or 0)
    onset = attrs.get("flow_ordering_onset_run", -1)
    if after and onset and onset > 0:
        return (f"{attrs.get('case')}: its {after} runs from run {onset} on left out (its own "
                f"flow ordered there, layering amplitude above {LAYERING_THRESHOLD:g})")
    return ""
