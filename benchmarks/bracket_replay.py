"""Replay the bracket's stopping rules over every committed bracket history (issue 34).

For each fields file (by default every bracketed mixture of ``reference_mixtures/`` and the
validation run of ``reference_mixtures/validation/``), the recorded segment histories of
both starts (``bracket_separation``, ``bracket_mean_height``, ``bracket_heavy_fraction``)
are re-decided after every segment exactly as the driver decides
(:func:`analysis.dem.synthetic_bracket.first_verdict` calls
:func:`analysis.dem.bracket.decide`), under each rule of
:data:`analysis.dem.bracket.RULES`, and the script prints per case and rule the time to the
verdict, the verdict, its Δy (the two window means) against the final one (the mean of both
starts over their last 10 segments) and, for ``power``, the straddle test's z per start.
The ``sign`` rule must reproduce the verdict the case recorded when it was the case's rule
(printed beside it).  The bulk bins are those of the production φ(y) (the driver took them
from its last segment; their count is printed against ``bracket_bulk_bins``).

    python benchmarks/bracket_replay.py [fields.nc ...]

Results: docs/benchmarks.md ("Bracket replay").
"""

import glob
import sys

import numpy as np
import xarray as xr

from analysis.dem.bracket import RULES, bulk_bins
from analysis.dem.synthetic_bracket import first_verdict

DEFAULT = sorted(glob.glob("reference_mixtures/mixture/*/fields.nc")
                 + glob.glob("reference_mixtures/measurements/bracket_validation/mixture/*/fields.nc"))
FINAL_SEGMENTS = 10


def recorded_starts(ds: xr.Dataset) -> list[dict]:
    out = []
    for k in range(ds.sizes["start"]):
        s = ds["bracket_separation"].values[k]
        keep = np.isfinite(s)
        out.append({"separations": s[keep], "heights": ds["bracket_mean_height"].values[k][keep],
                    "profiles": ds["bracket_heavy_fraction"].values[k][keep]})
    return out


def case_rule_inputs(ds: xr.Dataset) -> tuple[dict, dict]:
    a = ds.attrs
    protocol = {"min_equilibration_time": float(a["protocol_min_equilibration_time"]),
                "segment_time": float(a["protocol_segment_time"]),
                "steady_window": int(a["protocol_steady_window"])}
    bracket = {"precision": float(a["bracket_precision"]),
               "separation_precision": float(a["bracket_separation_precision"])}
    return protocol, bracket


def replay_case(path: str, rules=RULES) -> list[dict]:
    ds = xr.open_dataset(path)
    protocol, bracket = case_rule_inputs(ds)
    bounds = ds["y_bounds"].values
    edges = np.append(bounds[:, 0], bounds[-1, 1])
    bulk = bulk_bins(edges, ds["number_density"].values)
    starts = recorded_starts(ds)
    final = np.mean([np.mean(s["separations"][-FINAL_SEGMENTS:]) for s in starts])
    rows = []
    for rule in rules:
        n, status, details = first_verdict(starts, protocol, {**bracket, "rule": rule}, bulk)
        m = details.get("bracket_separation", (np.nan, np.nan))
        rows.append({"case": path.split("/")[-2], "rule": rule, "status": status,
                     "time": n * protocol["segment_time"], "separation": tuple(m),
                     "error": tuple(details.get("bracket_separation_error", (np.nan, np.nan))),
                     "final": float(final), "recorded": ds.attrs.get("steady_state_status"),
                     "recorded_rule": ds.attrs.get("bracket_rule", "sign"),
                     "recorded_time": float(ds.attrs.get("equilibration_time", np.nan)),
                     "z": tuple(details.get("bracket_start_offset_z", (np.nan, np.nan))),
                     "missing": details.get("bracket_missing_start", ""),
                     "bulk_bins": int(bulk.sum()),
                     "recorded_bulk_bins": int(ds.attrs.get("bracket_bulk_bins", -1))})
    return rows


def line(row: dict) -> str:
    m, e = row["separation"], row["error"]
    text = (f"{row['case']:22s} {row['rule']:5s} {row['status']:16s} t = {row['time']:6.0f}  "
            f"Δy {m[0]:.3f} ± {e[0]:.3f} / {m[1]:.3f} ± {e[1]:.3f}  "
            f"(mid − final {0.5 * (m[0] + m[1]) - row['final']:+.3f} d)")
    if row["rule"] == "power":
        text += f"  straddle z {row['z'][0]:+.1f} / {row['z'][1]:+.1f}"
        if row["missing"] not in ("", "none", "not tested"):
            text += f", lacks the start {row['missing']}"
    if row["rule"] == row["recorded_rule"]:
        text += (f"  [recorded: {row['recorded']} at {row['recorded_time']:.0f}; "
                 f"bulk bins {row['bulk_bins']}/{row['recorded_bulk_bins']}]")
    return text


if __name__ == "__main__":
    for path in sys.argv[1:] or DEFAULT:
        for row in replay_case(path):
            print(line(row), flush=True)
