"""Replay a finished bracket's stopping rule over its recorded segment histories, with the
test window sized as the driver sizes it and sized for the correlated error.

The bracket driver (:func:`analysis.dem.bracket.decide`) sizes its test window from the
per-segment scatter of the bulk f(y) alone (:func:`analysis.dem.bracket.noise_window`:
n = (σ/p)², at least ``steady_window``), while :func:`analysis.fields.steady_state.certify_bracket`
then multiplies the window's errors by √g (g: pooled statistical inefficiency of Δy).  The
window that reaches the precision p at that error is n = g (σ/p)².  This script re-decides
every segment of a finished case under both (rule ``driver`` and rule ``g-sized``), from the
``bracket_*`` histories of its ``fields.nc``, and prints when each would first have
certified.  The driver's rule must reproduce the case's recorded verdict at its last segment
(printed beside it); the bulk bins are those of the production φ(y) (the driver took them
from its last segment), so check that their count matches ``bracket_bulk_bins``.

    python benchmarks/bracket_window_replay.py reference_mixtures/mixture/theta25_mH3_fT0.25/fields.nc

Measured (seventh session, docs/known_discrepancies.md): f_T = 0.25 certified at t = 2429
(d/g)^½ under the driver's rule and would have at 1680 with the g-sized window; the
canonical mixture at 2839 under both; m_H = 2 under neither within 3200.
"""

import math
import sys

import numpy as np
import xarray as xr

from analysis.dem.bracket import bulk_bins, noise_window
from analysis.fields import steady_state
from analysis.fields.correlation import pooled_inefficiency


def replay(ds: xr.Dataset):
    minimum = int(ds.attrs["protocol_steady_window"])
    # the driver's first test (analysis.dem.bracket.decide)
    first = max(minimum, math.ceil(float(ds.attrs["protocol_min_equilibration_time"])
                                   / float(ds.attrs["protocol_segment_time"])))
    precision = float(ds.attrs["bracket_precision"])
    separation_precision = float(ds.attrs["bracket_separation_precision"])
    bounds = ds["y_bounds"].values
    edges = np.append(bounds[:, 0], bounds[-1, 1])
    bulk = bulk_bins(edges, ds["number_density"].values)
    profiles = [ds["bracket_heavy_fraction"].values[k][:, bulk] for k in range(2)]
    separations = [ds["bracket_separation"].values[k] for k in range(2)]
    heights = [ds["bracket_mean_height"].values[k] for k in range(2)]
    n_all = separations[0].size
    firsts, last = {}, {}
    for n in range(first, n_all + 1):
        p = [x[:n] for x in profiles]
        s = [x[:n] for x in separations]
        g = pooled_inefficiency(s)
        inflation = g if g == g and g > 1 else 1.0
        # n = g (σ/p)² is noise_window's (σ/p')² at p' = p/√g
        windows = {rule: min(n, max(noise_window(x, minimum, target) for x in p))
                   for rule, target in (("driver", precision),
                                        ("g-sized", precision / math.sqrt(inflation)))}
        for rule, window in windows.items():
            verdict = steady_state.certify_bracket(
                p[0], s[0], p[1], s[1], window=window, precision=precision,
                separation_precision=separation_precision,
                heights_a=heights[0][:n], heights_b=heights[1][:n], inefficiency=g)
            last[rule] = (n, window, verdict)
            if verdict.status == steady_state.STEADY and rule not in firsts:
                firsts[rule] = (n, window, verdict)
    return int(bulk.sum()), firsts, last


def describe(n, window, v, segment_time):
    return (f"t = {n * segment_time:.0f} (d/g)^½, window {window}, g {v.inefficiency:.1f}: "
            f"Δy {v.separation[0]:.3f} ± {v.separation_error[0]:.3f} / {v.separation[1]:.3f} ± "
            f"{v.separation_error[1]:.3f} d, z {v.separation_z:.2f}, bulk-f errors "
            f"{v.profile_error[0]:.4f} / {v.profile_error[1]:.4f}, f z {v.profile_z:.2f}, {v.status}")


if __name__ == "__main__":
    for path in sys.argv[1:]:
        ds = xr.open_dataset(path)
        segment_time = float(ds.attrs["protocol_segment_time"])
        n_bulk, firsts, last = replay(ds)
        print(f"{path}: {n_bulk} bulk bins (recorded {int(ds.attrs['bracket_bulk_bins'])}); "
              f"recorded verdict z {float(ds.attrs['bracket_separation_z']):.2f}, "
              f"f z {float(ds.attrs['bracket_profile_z']):.2f}")
        for rule in ("driver", "g-sized"):
            print(f"  {rule:8s} last:  {describe(*last[rule], segment_time)}")
            print(f"  {rule:8s} first: " + (describe(*firsts[rule], segment_time)
                                             if rule in firsts else "never steady"))
