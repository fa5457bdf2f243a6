"""Time to a steady state certified by the bracket against the heavy-on-top start.

One mixture (default the medium box with a 10 d layer: 10 d × 10 d, H = 10, θ = 25°,
m_H = 3, f_T = 0.5, the base of ``benchmarks/warm_start.py`` for the same seed) is run as a
bracket (:mod:`analysis.dem.bracket`): two flowing warm starts, heavy masses drawn from the
continuum prediction shifted down and up by ``--shift``, one process each, compared after
every segment until they agree within their errors.  Reported:

* ``bracket_time``: simulated time from the first step of either start (the light-only
  spin-up included) to the certification (or the end of ``--max-time``), and the status;
* against a heavy-on-top run of the same case (``--heavy-on-top``: its fields file, e.g.
  ``benchmarks/output/h10_seed2013/warm_start_heavy_on_top.nc`` from warm_start.py): its
  time to its own (one-sided) steady state, spin-up included, and ``bracket_over_heavy_on_top``
  (goal ≤ 1/10);
* whether the two reach the same f(y): every bulk bin of the production profiles within 3
  combined standard errors plus 0.02, and their Δy;
* the relaxation time of Δy of every start (and of the heavy-on-top run) against the
  time-dependent model from the same first segment (:mod:`analysis.comparison.transient`);
* how the ratio scales with H in the continuum model (:func:`analysis.continuum.evolve`):
  the time for Δy to come within ``--separation-precision`` of its steady value from the
  sharp heavy-on-top start and (the later of) the two shifted predicted starts, at H = 10
  and H = 25.

    python benchmarks/bracket.py --seed 2013 --heavy-on-top benchmarks/output/h10_seed2013/warm_start_heavy_on_top.nc

Writes ``<output>/bracket.nc`` (the bracket's fields) and ``<output>/bracket.json``; prints
a table and, as its last line, the JSON object.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
from pathlib import Path

import numpy as np
import xarray as xr
from warm_start import add_case_arguments, common_bulk

from analysis.comparison.transient import initial_cells, model_separation, transient_table
from analysis.continuum import evolve, predict
from analysis.dem.base import generate_base, save_base
from analysis.dem.run import run_bracketed_case

OUTPUT = Path(__file__).resolve().parent / "output"


def numbers(value) -> list[float]:
    """A 1-D numeric attribute (files written before it was stored as numbers hold its text,
    e.g. '[4.94 4.85]')."""
    if isinstance(value, str):
        return [float(v) for v in value.strip("[]").split()]
    return [float(v) for v in np.atleast_1d(value)]


def case_configuration(args) -> dict:
    """The case configuration (analysis.campaign.config.case_config format) of the bracket."""
    return {
        "name": f"bracket_H{args.height:g}_seed{args.seed}",
        "case": {"study": "mixture", "theta_deg": args.theta, "friction": 0.5,
                 "mass_ratio": args.mass_ratio, "heavy_fraction": args.heavy_fraction},
        "box": {"length_x": args.length, "length_z": args.length}, "base_thickness": 1.2,
        "seed": args.seed, "bin_width": 1.0, "height": args.height,
        "contact": {"normal_stiffness": 2.0e5, "restitution": 0.88, "friction": 0.5,
                    "tangential_stiffness_ratio": 2.0 / 7.0, "timestep_fraction": 0.02},
        "protocol": {"spinup_time": args.spinup, "segment_time": args.segment,
                     "steady_window": args.window, "min_equilibration_time": args.min_time,
                     "max_equilibration_time": args.max_time,
                     "production_time": args.production, "n_blocks": 5,
                     "sample_interval": 0.1, "msd_max_lag": 2.0, "msd_fit_start": 0.5,
                     "msd_origin_interval": 1.0},
        "certification": "bracket",
        "bracket": {"starts": ["predicted_below", "predicted_above"], "shift": args.shift,
                    "precision": args.precision,
                    "separation_precision": args.separation_precision},
        "continuum": {"b": args.b, "c": args.c},
    }


def shifted_start(theta, m_h, f_t, height, shift, b, c, n_cells=200) -> np.ndarray:
    """Cell values of the prediction shifted down by ``shift`` (up if negative), scaled so
    that the inventory stays f_T (the DEM draws exactly f_T N heavy particles)."""
    p = predict(theta, m_h, f_t, height, b=b, c=c)
    y, f = p["y"].values, p["heavy_fraction"].values
    return initial_cells(np.interp(y + shift, y, f), y, height, f_t, n_cells)


def time_within(ds: xr.Dataset, tolerance: float) -> float:
    """First time from which Δy of ``evolve``'s output stays within ``tolerance`` of steady."""
    y = ds["y"].values
    dy = model_separation(ds["heavy_fraction"].values, y)
    steady = model_separation(ds["steady_heavy_fraction"].values, y)
    outside = np.flatnonzero(np.abs(dy - steady) > tolerance)
    if outside.size and outside[-1] == dy.size - 1:
        return float("nan")
    return float(ds["time"].values[outside[-1] + 1 if outside.size else 0])


def model_times(args, height: float, t_end: float) -> dict:
    kw = dict(b=args.b, c=args.c, n_cells=200, n_output=801)
    hot = evolve(args.theta, args.mass_ratio, args.heavy_fraction, height, t_end,
                 "heavy_on_top", **kw)
    sides = [evolve(args.theta, args.mass_ratio, args.heavy_fraction, height, t_end,
                    shifted_start(args.theta, args.mass_ratio, args.heavy_fraction, height,
                                  s * args.shift, args.b, args.c), **kw) for s in (+1, -1)]
    t_hot = time_within(hot, args.separation_precision)
    t_bracket = max(time_within(s, args.separation_precision) for s in sides)
    return {"height": height, "heavy_on_top": t_hot, "bracket": t_bracket,
            "ratio": t_bracket / t_hot}


def compare_profiles(a: xr.Dataset, b: xr.Dataset) -> dict:
    a, b, bulk = common_bulk(a, b)
    diff = np.abs(a["heavy_fraction"].values - b["heavy_fraction"].values)[bulk]
    err = np.hypot(a["heavy_fraction_stderr"].values, b["heavy_fraction_stderr"].values)[bulk]
    return {"same_steady_profile": bool(np.all(diff <= 3 * err + 0.02)),
            "max_profile_difference": float(np.max(diff)), "bulk_bins": int(bulk.size)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(parser, height=10.0, spinup=15.0, segment=5.0, window=6,
                       min_time=30.0, max_time=600.0, production=100.0)
    parser.add_argument("--shift", type=float, default=2.0, help="d")
    parser.add_argument("--precision", type=float, default=0.02)
    parser.add_argument("--separation-precision", type=float, default=0.05)
    parser.add_argument("--heavy-on-top", type=Path, help="fields.nc of the heavy-on-top run")
    parser.add_argument("--output", type=Path, default=OUTPUT / "bracket")
    parser.add_argument("--analyse-only", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    args.output.mkdir(parents=True, exist_ok=True)
    fields = args.output / "bracket.nc"
    if not args.analyse_only:
        base_file = args.output / "base.npz"
        if not base_file.exists():  # the base of warm_start.py for the same seed
            save_base(generate_base(args.length, args.length, seed=args.seed, settle_time=30.0),
                      base_file)
        run_bracketed_case(case_configuration(args), str(base_file), str(fields),
                           checkpoint_dir=str(args.output / "checkpoints"),
                           progress_seconds=60.0)
    ds = xr.load_dataset(fields)
    result = {"case": ds.attrs["case"], "seed": args.seed, "status": ds.attrs["steady_state_status"],
              "bracket_time": float(ds.attrs["simulated_time_to_verdict"]),
              "bracket_separation": numbers(ds.attrs["bracket_separation"]),
              "bracket_window_segments": int(ds.attrs.get("bracket_window", -1)),
              "wall_seconds_per_start": float(ds.attrs["wall_seconds"])}
    if args.heavy_on_top:
        hot = xr.load_dataset(args.heavy_on_top)
        spinup = float(hot.attrs["protocol_spinup_time"])
        t_hot = float(hot.attrs["steady_state_time"])
        result.update({
            "heavy_on_top_status": hot.attrs["steady_state_status"],
            "heavy_on_top_time": t_hot + spinup, "heavy_on_top_time_after_spinup": t_hot,
            "bracket_over_heavy_on_top": result["bracket_time"] / (t_hot + spinup),
            "heavy_on_top_separation_final": float(hot["equilibration_separation"].values[-1]),
            **compare_profiles(ds, hot)})
    histories = [ds] + ([hot] if args.heavy_on_top else [])
    _, rows = transient_table(histories, args.b, args.c)
    result["transient"] = [{"history": f"{r['case']} {r['start']}",
                            "tau_dem": r["dem_relaxation_time"],
                            "tau_model": r["model_relaxation_time"],
                            "tau_ratio": r["relaxation_time_ratio"]} for r in rows]
    result["model"] = [model_times(args, h, 12000.0) for h in (args.height, 25.0)]
    model_ratio = {m["height"]: m["ratio"] for m in result["model"]}
    if "bracket_over_heavy_on_top" in result and math.isfinite(model_ratio[25.0]):
        result["bracket_over_heavy_on_top_H25_scaled"] = (
            result["bracket_over_heavy_on_top"] * model_ratio[25.0] / model_ratio[args.height])
    (args.output / "bracket.json").write_text(json.dumps(result, indent=1))
    for key, value in result.items():
        print(f"{key:36s} {value}")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
