"""The record of a targeted bracket against the committed one of the same mixture (issue 34).

    python benchmarks/bracket_validation.py VALIDATION_FIELDS [COMMITTED_FIELDS] [--json OUT]

Prints, from the validation run's fields file (scene ``bracket_validation``): each start's
target Δy/ȳ, the Δy/ȳ its heavy assignment placed, its first segment's (the landing offset
is first segment − target), its early drift and z (the powered straddle test), its
relaxation time (a free exponential fitted to its Δy/ȳ from t = 100 (d/g)^½, with the
residuals' correlation in its error); the verdict, the simulated and wall time to it, the
certified Δy (the two window means, errors, the interval
:func:`analysis.dem.synthetic_bracket.certified_interval`); and, against the committed
bracket of the same mixture (default ``reference_mixtures/mixture/theta25_mH3_fT0.5``): its
two window means and whether the two certified intervals overlap.  "How close to the floor":
the verdict's time in relaxation times of the slower start of the committed bracket (the
validation's own histories are too short for a fit) and the wall per (d/g)^½; and the RMS z
of the two production f(y) over the bins both hold.
"""

import argparse
import json
import math

import numpy as np
import xarray as xr

from analysis.dem.synthetic_bracket import certified_interval
from analysis.fields.bracket_forecast import _fit, _free_decay

COMMITTED = "reference_mixtures/mixture/theta25_mH3_fT0.5/fields.nc"
FIT_FROM = 100.0


def start_record(ds, k: int, start: str) -> dict:
    t = ds["bracket_segment_time"].values
    s = ds["bracket_separation"].values[k]
    h = ds["bracket_mean_height"].values[k]
    keep = np.isfinite(s) & np.isfinite(h)
    t, r = t[keep], s[keep] / h[keep]
    a = ds.attrs
    fit = t >= FIT_FROM
    (final, amplitude, tau), (final_error, _, tau_error) = _fit(
        _free_decay, t[fit] - FIT_FROM, r[fit], (float(r[-1]), float(r[fit][0] - r[-1]), 300.0))
    record = {"start": start, "segments": int(keep.sum()),
              "target_ratio": float(a.get(f"assignment_target_ratio_{start}", math.nan)),
              "assigned_ratio": float(a.get(f"assignment_assigned_ratio_{start}", math.nan)),
              "first_segment_ratio": float(r[0]),
              "first_segment_separation": float(s[keep][0]),
              "last_segment_ratio": float(r[-1]),
              "relaxation_time": float(tau), "relaxation_time_error": float(tau_error),
              "fitted_asymptote_ratio": float(final), "fitted_asymptote_error": float(final_error)}
    record["landing_offset"] = record["first_segment_ratio"] - record["target_ratio"]
    for key in ("start_offset", "start_offset_error", "start_offset_z"):
        values = a.get(f"bracket_{key}")
        record[key] = float(np.atleast_1d(values)[k]) if values is not None else math.nan
    return record


def summary(path: str, committed: str = COMMITTED) -> dict:
    ds = xr.open_dataset(path)
    a = ds.attrs
    starts = [s.strip() for s in str(a["bracket_starts"]).split(",")]
    m = np.atleast_1d(a["bracket_separation"]).astype(float)
    e = np.atleast_1d(a["bracket_separation_error"]).astype(float)
    old = xr.open_dataset(committed).attrs
    m_old = np.atleast_1d(old["bracket_separation"]).astype(float)
    e_old = np.atleast_1d(old["bracket_separation_error"]).astype(float)
    low, high = certified_interval(m, e)
    low_old, high_old = certified_interval(m_old, e_old)
    records = [start_record(ds, k, s) for k, s in enumerate(starts)]
    verdict_time = float(a["simulated_time_to_verdict"])
    wall = float(a["wall_seconds"])
    # the relaxation times of the committed bracket (its long histories), in which the
    # verdict's time is counted: the validation's own histories are too short to fit one
    committed_ds = xr.open_dataset(committed)
    committed_taus = [start_record(committed_ds, k, s)["relaxation_time"] for k, s in enumerate(
        s.strip() for s in str(old["bracket_starts"]).split(","))]
    slower = max(committed_taus)
    # the production f(y) of both over the bins where both have it: RMS of the difference
    # in combined errors
    f_new, e_new = ds["heavy_fraction"].values, ds["heavy_fraction_stderr"].values
    f_old = committed_ds["heavy_fraction"].values
    e_old_f = committed_ds["heavy_fraction_stderr"].values
    n = min(len(f_new), len(f_old))
    keep = (np.isfinite(f_new[:n]) & np.isfinite(f_old[:n]) & (np.hypot(e_new[:n], e_old_f[:n]) > 0))
    z_f = (f_new[:n] - f_old[:n])[keep] / np.hypot(e_new[:n], e_old_f[:n])[keep]
    # the mixed zone (0.02 < f < 0.98 in both): the bins near the base, all heavy, carry
    # block errors of 0.001 that a 1-2 % light admixture exceeds by 10 sigma
    mixed = ((f_new[:n] > 0.02) & (f_new[:n] < 0.98) & (f_old[:n] > 0.02) & (f_old[:n] < 0.98))[keep]
    mid, mid_old = float(m.mean()), float(m_old.mean())
    return {
        "fields": path, "status": a["steady_state_status"], "rule": a.get("bracket_rule"),
        "target_offset": float(a.get("bracket_target_offset", math.nan)),
        "estimate_ratio": float(a.get("bracket_target_ratio", math.nan)),
        "estimate_miss": float(a.get("bracket_target_miss", math.nan)),
        "estimate_neighbours": a.get("bracket_target_neighbours", ""),
        "starts": records,
        "simulated_time_to_verdict": verdict_time,
        "equilibration_time": float(a.get("equilibration_time", math.nan)),
        "wall_seconds": wall, "wall_seconds_partner": float(a.get("wall_seconds_partner", math.nan)),
        "wall_per_unit_time": wall / (float(a.get("simulated_time", verdict_time))),
        "committed_relaxation_times": committed_taus,
        "verdict_in_relaxation_times": float(a.get("equilibration_time", math.nan)) / slower,
        "production_profile_rms_z": float(np.sqrt(np.mean(z_f ** 2))),
        "production_profile_bins": int(keep.sum()),
        "production_profile_rms_z_mixed_zone": float(np.sqrt(np.mean(z_f[mixed] ** 2))),
        "production_profile_mixed_zone_bins": int(mixed.sum()),
        "production_profile_max_difference": float(np.max(np.abs((f_new[:n] - f_old[:n])[keep]))),
        "ordering_status": a.get("ordering_status", ""),
        "window": int(a.get("bracket_window", -1)),
        "separation": m.tolist(), "separation_error": e.tolist(),
        "certified_interval": [low, high],
        "committed_separation": m_old.tolist(), "committed_separation_error": e_old.tolist(),
        "committed_interval": [low_old, high_old],
        "midpoint_difference": mid - mid_old,
        "midpoint_difference_error": float(math.hypot(math.hypot(*e) / 2, math.hypot(*e_old) / 2)),
        "intervals_overlap": bool(low <= high_old and low_old <= high),
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("fields")
    parser.add_argument("committed", nargs="?", default=COMMITTED)
    parser.add_argument("--json")
    args = parser.parse_args()
    result = summary(args.fields, args.committed)
    text = json.dumps(result, indent=1, default=float)
    print(text)
    if args.json:
        with open(args.json, "w") as handle:
            handle.write(text + "\n")
