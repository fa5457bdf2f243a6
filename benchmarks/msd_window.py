"""Is the MSD fit window diffusive?  b of D = b γ̇ per inclination from one run, fitted with
the scene's window of lags and with a window four times longer.

D is ½ the slope of the y mean square displacement against the lag (a line with free
intercept, :func:`analysis.fields.msd.diffusivity_from_msd`) over [fit_start, max_lag]; at a low
shear rate a short window spans a strain γ̇τ well below one and may still hold the
sub-diffusive crossover, biasing D and b.  One base flow per inclination is run once with
lags up to ``factor × max_lag`` (the same trajectory serves both windows), then for each
window D per bin and block, its block mean and error, and b through the origin over the
bulk bins (:mod:`analysis.fits.diffusivity_fit`'s fit) are computed.  Reported per inclination:
b and its error for both windows, their difference in combined errors, and the strain
range γ̇τ of each window at the bulk's median shear rate.

    python benchmarks/msd_window.py --theta 23 25 --height 10 --length 6   # the quick scene's base flows
    python benchmarks/msd_window.py --fields results/reference/base/*/fields.nc --fit-start 0.25 --max-lag 1

With ``--fields`` no DEM is run: the given (finished) fields files are analysed, each with its
own lags (the long window must fit in them).  ``--min-strain`` adds a window set by strain
rather than time: per bin the lags with γ̇τ ≥ min_strain up to the longest lag (bins whose
window holds fewer than ``analysis.fields.msd.MIN_STRAIN_WINDOW_LAGS`` lags are left out).

Writes ``<output>/msd_window.json``; prints a table and, as its last line, the JSON object.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.dem.base import generate_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import simulate
from analysis.fields.block_average import block_mean_and_stderr
from analysis.fields.bulk_region import bulk_limits
from analysis.fields.msd import (
    diffusivity_from_msd,
    diffusivity_in_strain_window,
    strain_window_starts_ends,
)
from analysis.fits.regression import fit_proportional

OUTPUT = Path(__file__).resolve().parent / "output" / "msd_window"
LIGHT = 0  # species index of block_msd (fields.py: light, heavy)


def run(theta: float, args) -> str:
    base = generate_base(args.length, args.length, seed=args.seed, settle_time=30.0)
    protocol = Protocol(spinup_time=5.0, segment_time=5.0, steady_window=6,
                        min_equilibration_time=30.0, max_equilibration_time=args.max_time,
                        production_time=args.production, n_blocks=5, sample_interval=0.1,
                        msd_max_lag=args.factor * args.max_lag, msd_fit_start=args.fit_start,
                        msd_origin_interval=0.5)
    case = ChuteCase(name=f"msd_window_theta{theta:g}", study="base", theta_deg=theta,
                     height=args.height, length_x=args.length, length_z=args.length,
                     protocol=protocol, seed=args.seed)
    ds = simulate(case, base["positions"])
    path = args.output / f"theta{theta:g}.nc"
    ds.to_netcdf(path)
    return str(path)


def b_for_window(ds: xr.Dataset, fit_start: float, max_lag: float, exclusion: float) -> dict:
    lags = ds["lag_time"].values
    keep = lags <= max_lag + 1e-9
    msd = ds["block_msd"].values[:, LIGHT][:, keep]  # (block, lag, y)
    per_block = diffusivity_from_msd(lags[keep], msd, fit_start)  # (block, y)
    d, d_err = block_mean_and_stderr(per_block)
    lower, upper = bulk_limits(ds, exclusion)
    y = ds["y"].values
    bulk = (y >= lower) & (y <= upper) & np.isfinite(d)
    rate, rate_err = ds["shear_rate"].values[bulk], ds["shear_rate_stderr"].values[bulk]
    fit = fit_proportional(rate, d[bulk], d_err[bulk], x_err=rate_err)
    median_rate = float(np.median(rate))
    return {"fit_start": fit_start, "max_lag": max_lag, "b": float(fit.slope),
            "b_stderr": float(fit.slope_stderr), "bulk_bins": int(bulk.sum()),
            "strain_range": [fit_start * median_rate, max_lag * median_rate]}


def b_for_strain_window(ds: xr.Dataset, min_strain: float, exclusion: float,
                        max_strain: float = np.inf) -> dict:
    """b with each bin's MSD fitted over the lags min_strain ≤ γ̇(y) τ ≤ max_strain (up to
    the longest lag)."""
    lags = ds["lag_time"].values
    rate_profile = ds["shear_rate"].values
    lower, upper = bulk_limits(ds, exclusion)
    y = ds["y"].values
    in_bulk = (y >= lower) & (y <= upper)
    per_block = diffusivity_in_strain_window(lags, ds["block_msd"].values[:, LIGHT],
                                             np.where(in_bulk, rate_profile, np.nan),
                                             min_strain, max_strain)  # (block, y)
    starts, _ = strain_window_starts_ends(rate_profile, min_strain, max_strain)
    starts = np.where(np.isfinite(per_block).any(axis=0), starts, np.nan)
    d, d_err = block_mean_and_stderr(per_block)
    bulk = np.isfinite(d)
    result = {"min_strain": min_strain, "max_strain": None if np.isinf(max_strain) else max_strain,
              "max_lag": float(lags[-1]), "bulk_bins": int(bulk.sum())}
    if bulk.sum() < 2:
        return {**result, "b": float("nan"), "b_stderr": float("nan"), "fit_start_range": None}
    fit = fit_proportional(rate_profile[bulk], d[bulk], d_err[bulk], x_err=ds["shear_rate_stderr"].values[bulk])
    return {**result, "b": float(fit.slope), "b_stderr": float(fit.slope_stderr),
            "fit_start_range": [float(np.nanmin(starts)), float(np.nanmax(starts))]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--theta", type=float, nargs="+", default=[23.0, 25.0])
    parser.add_argument("--height", type=float, default=10.0)
    parser.add_argument("--length", type=float, default=6.0)
    parser.add_argument("--seed", type=int, default=2013)
    parser.add_argument("--fit-start", type=float, default=0.5, help="scene's window start")
    parser.add_argument("--max-lag", type=float, default=2.0, help="scene's window end")
    parser.add_argument("--factor", type=float, default=4.0)
    parser.add_argument("--production", type=float, default=60.0)
    parser.add_argument("--max-time", type=float, default=300.0)
    parser.add_argument("--exclusion", type=float, default=1.0, help="bulk exclusion, d")
    parser.add_argument("--output", type=Path, default=OUTPUT)
    parser.add_argument("--analyse-only", action="store_true")
    parser.add_argument("--fields", type=Path, nargs="+",
                        help="analyse these finished fields files instead of running base flows")
    parser.add_argument("--min-strain", type=float, help="also a window set by strain γ̇τ ≥ this")
    parser.add_argument("--max-strain", type=float, default=np.inf, help="... and ≤ this")
    args = parser.parse_args(argv)
    args.output.mkdir(parents=True, exist_ok=True)
    if args.fields:
        files = {float(xr.open_dataset(f).attrs["theta_deg"]): f for f in args.fields}
        args.theta = sorted(files)
    elif not args.analyse_only:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
            list(pool.map(run, args.theta, [args] * len(args.theta)))
    rows = []
    for theta in args.theta:
        ds = xr.load_dataset(files[theta] if args.fields else args.output / f"theta{theta:g}.nc")
        short = b_for_window(ds, args.fit_start, args.max_lag, args.exclusion)
        long = b_for_window(ds, args.factor * args.fit_start, args.factor * args.max_lag,
                            args.exclusion)
        z = (long["b"] - short["b"]) / np.hypot(long["b_stderr"], short["b_stderr"])
        rows.append({"theta_deg": theta, "status": ds.attrs["steady_state_status"],
                     "window": short, "window_x4": long, "change_in_errors": float(z),
                     "relative_change": long["b"] / short["b"] - 1.0})
        print(f"theta {theta:g}: b = {short['b']:.4f} ± {short['b_stderr']:.4f} (lags "
              f"{short['fit_start']:g}-{short['max_lag']:g}, strain {short['strain_range'][0]:.2f}-"
              f"{short['strain_range'][1]:.2f}); x{args.factor:g}: {long['b']:.4f} ± "
              f"{long['b_stderr']:.4f} (strain {long['strain_range'][0]:.2f}-"
              f"{long['strain_range'][1]:.2f}); change {rows[-1]['relative_change']:+.1%} = "
              f"{z:+.1f} errors")
        if args.min_strain is not None:
            strain = b_for_strain_window(ds, args.min_strain, args.exclusion, args.max_strain)
            rows[-1]["strain_window"] = strain
            print(f"theta {theta:g}: strain window {args.min_strain:g} ≤ γ̇τ ≤ {args.max_strain:g}: b = {strain['b']:.4f} ± "
                  f"{strain['b_stderr']:.4f} over {strain['bulk_bins']} bins, fit start "
                  f"{strain['fit_start_range']}")
    result = {"height": args.height, "length": args.length, "seed": args.seed, "rows": rows}
    if args.fields:
        first = xr.open_dataset(args.fields[0]).attrs
        result.update(height=float(first.get("layer_height_nominal", args.height)),
                      length=float(first.get("box_length_x", args.length)),
                      seed=int(first.get("seed", args.seed)), fields=[str(f) for f in args.fields])
    (args.output / "msd_window.json").write_text(json.dumps(result, indent=1))
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
