"""Warm start against the paper's heavy-on-top start.

Runs one mixture case twice from the same base and seed, once with the heavy particles on
top (§2) and once with heavy sites drawn from the continuum prediction f(y)
(``initial_arrangement: predicted``), each until the steady-state test of
:mod:`analysis.fields.steady_state` passes (or ``--max-time``), then a production window.  The two
runs go to two processes (one core each) unless ``--serial``.  Reports

* the simulated time to steady state of both as the campaign's detector records it
  (``steady_state_time`` in the fields file) and their ratio ``warm_over_cold``
  (goal ≤ 1/5);
* a detector-independent time: the first equilibration segment whose f(y) lies within
  twice the segment noise (RMS over the bulk bins) of the pooled steady profile, and the
  ratio ``warm_over_cold_profile``;
* whether both reach the same f(y): every bulk bin within 3 combined standard errors
  (plus 0.02), and the segregation order parameter Δy (light minus heavy centre-of-mass
  height) of the last equilibration segment of each.

The medium scene's mixture (10 d × 10 d, H = 25, θ = 25°, m_H = 3, f_T = 0.5) needs
~5000 (d/g)^½ from heavy-on-top (continuum model, 95 % of the way), many hours on 2 cores;
``--height 10`` (the medium box, a thinner layer: heavy-on-top steady after ~1000 (d/g)^½,
32 min on 2 cores) is the demonstration quoted in the README.

    python benchmarks/warm_start.py [--length 10] [--height 25] [--max-time 4000]
    python benchmarks/warm_start.py --analyse-only   # re-analyse the last runs' files

Prints a table and, as its last line, a JSON object; writes benchmarks/output/warm_start.csv,
warm_start.png and the two runs' fields (warm_start_heavy_on_top.nc, warm_start_predicted.nc)
(``--output DIR`` for another folder, e.g. for a second seed).
"""

from __future__ import annotations

import argparse
import json
import logging
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.continuum._predict import PAPER_B, PAPER_C
from analysis.core.netcdf import write_netcdf_atomic
from analysis.dem.base import generate_base, load_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import simulate
from analysis.fields import steady_state

OUTPUT = Path(__file__).resolve().parent / "output"
ARRANGEMENTS = ("heavy_on_top", "predicted")


def fields_path(arrangement: str, output: Path = OUTPUT) -> Path:
    return Path(output) / f"warm_start_{arrangement}.nc"


def run(arrangement: str, args: argparse.Namespace, base_positions: np.ndarray) -> str:
    """One start to steady state and through production; its fields go to a NetCDF file."""
    logging.basicConfig(level=logging.INFO, format=f"%(asctime)s [{arrangement}] %(message)s")
    protocol = Protocol(spinup_time=args.spinup, segment_time=args.segment,
                        steady_window=args.window, min_equilibration_time=args.min_time,
                        max_equilibration_time=args.max_time, production_time=args.production,
                        n_blocks=5, sample_interval=0.1, msd_max_lag=2.0, msd_fit_start=0.5,
                        msd_origin_interval=1.0)
    case = ChuteCase(name=f"warm_start_{arrangement}", study="mixture", theta_deg=args.theta,
                     height=args.height, length_x=args.length, length_z=args.length,
                     mass_ratio=args.mass_ratio, heavy_fraction=args.heavy_fraction,
                     protocol=protocol, seed=args.seed, initial_arrangement=arrangement,
                     **(dict(warm_start_b=args.b, warm_start_c=args.c)
                        if arrangement == "predicted" else {}))
    ds = simulate(case, base_positions)
    write_netcdf_atomic(ds, fields_path(arrangement, args.output),
                        title=f"Warm-start benchmark: fields of a case started {arrangement}")
    return str(fields_path(arrangement, args.output))


def segment_noise(ds: xr.Dataset, bulk: np.ndarray) -> float:
    """RMS distance of one equilibration segment's f(y) from the true steady profile.

    Estimated from the production blocks (each an independent estimate of the steady
    profile): RMS over blocks of the block's distance from the block mean, corrected for
    the mean's own scatter, scaled from the block duration to the segment duration.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        blocks = (ds["block_number_density_heavy"].values
                  / ds["block_number_density"].values)[:, bulk]
    n = blocks.shape[0]
    distance = steady_state.profile_distance(blocks, blocks.mean(axis=0))
    per_block = float(np.sqrt(np.mean(distance**2) * n / (n - 1)))
    block_duration = float(ds["block_end_time"].values[0])
    segment = float(ds["equilibration_time_axis"].values[0])
    return per_block * np.sqrt(block_duration / segment)


def common_bulk(a: xr.Dataset, b: xr.Dataset):
    """Both fields on their common bins, and the bulk bins of the two (dense, φ > 0.4, two
    bins away from the base and the surface)."""
    n = min(a.sizes["y"], b.sizes["y"])
    a, b = a.isel(y=slice(0, n)), b.isel(y=slice(0, n))
    phi = np.fmin(a["packing_fraction"].values, b["packing_fraction"].values)
    return a, b, np.flatnonzero(phi > 0.4)[2:-2]


def analyse(cold: xr.Dataset, warm: xr.Dataset) -> dict:
    cold, warm, bulk = common_bulk(cold, warm)
    f_cold, f_warm = cold["heavy_fraction"].values, warm["heavy_fraction"].values
    e_cold, e_warm = cold["heavy_fraction_stderr"].values, warm["heavy_fraction_stderr"].values
    err = np.hypot(e_cold, e_warm)
    difference = np.abs(f_cold[bulk] - f_warm[bulk])
    same = bool(np.all(difference <= 3 * err[bulk] + 0.02))
    # pooled steady profile (inverse-variance weights) and the noise of one segment's f(y)
    w_cold, w_warm = 1 / e_cold[bulk] ** 2, 1 / e_warm[bulk] ** 2
    reference = (w_cold * f_cold[bulk] + w_warm * f_warm[bulk]) / (w_cold + w_warm)
    noise = float(np.mean([segment_noise(cold, bulk), segment_noise(warm, bulk)]))
    threshold = 2.0 * noise
    times, distances = {}, {}
    for name, ds in (("heavy_on_top", cold), ("warm", warm)):
        history = ds["equilibration_heavy_fraction"].values[:, bulk]
        t = ds["equilibration_time_axis"].values
        distances[name] = steady_state.profile_distance(history, reference)
        times[name] = steady_state.profile_relaxation_time(t, history, reference, threshold)
    t_cold = float(cold.attrs["steady_state_time"])
    t_warm = float(warm.attrs["steady_state_time"])
    result = {
        "case": f"{cold.attrs['length_x']:g}x{cold.attrs['length_z']:g} "
                f"H={cold.attrs['layer_height_nominal']:g} theta={cold.attrs['theta_deg']:g} "
                f"m_H={cold.attrs['mass_ratio']:g} f_T={cold.attrs['heavy_fraction_total']:g}",
        "steady_time_heavy_on_top": t_cold, "steady_time_warm": t_warm,
        "status_heavy_on_top": cold.attrs["steady_state_status"],
        "status_warm": warm.attrs["steady_state_status"],
        "warm_over_cold": t_warm / t_cold if t_cold > 0 else float("nan"),
        "profile_time_heavy_on_top": times["heavy_on_top"], "profile_time_warm": times["warm"],
        "warm_over_cold_profile": (times["warm"] / times["heavy_on_top"]
                                   if times["heavy_on_top"] > 0 else float("nan")),
        "profile_threshold": threshold,
        "initial_profile_distance_heavy_on_top": float(distances["heavy_on_top"][0]),
        "initial_profile_distance_warm": float(distances["warm"][0]),
        "same_steady_profile": same,
        "steady_separation_heavy_on_top": float(cold["equilibration_separation"].values[-1]),
        "steady_separation_warm": float(warm["equilibration_separation"].values[-1]),
        "max_profile_difference": float(np.nanmax(difference)),
        "bulk_bins": int(bulk.size),
        "wall_seconds_heavy_on_top": float(cold.attrs["wall_seconds"]),
        "wall_seconds_warm": float(warm.attrs["wall_seconds"]),
    }
    return result, {"y": cold["y"].values, "bulk": bulk, "f_cold": f_cold, "f_warm": f_warm,
                    "err": err, "distances": distances, "threshold": threshold}


def write_outputs(cold, warm, result, extra, output: Path = OUTPUT) -> None:
    output.mkdir(parents=True, exist_ok=True)
    n = len(extra["y"])
    np.savetxt(output / "warm_start.csv",
               np.column_stack([extra["y"], extra["f_cold"], extra["f_warm"], extra["err"]]),
               delimiter=",", comments="",
               header="y,heavy_fraction_heavy_on_top,heavy_fraction_warm,combined_stderr")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax4, ax2, ax3) = plt.subplots(1, 4, figsize=(18, 4))
    for ds, label, key in ((cold, "heavy on top", "heavy_on_top"), (warm, "warm start", "warm")):
        t = ds["equilibration_time_axis"].values
        ax1.plot(t, ds["equilibration_kinetic_energy"], label=label)
        ax4.plot(t, ds["equilibration_separation"], label=label)
        ax2.semilogy(t, extra["distances"][key], label=label)
        ds = ds.isel(y=slice(0, n))
        ax3.errorbar(ds["heavy_fraction"], ds["y"], xerr=ds["heavy_fraction_stderr"], label=label)
    ax2.axhline(extra["threshold"], color="grey", ls="--", label="2 × segment noise")
    ax1.set_xlabel("time since θ was set, (d/g)^½")
    ax1.set_ylabel("kinetic energy per particle, m_L g d")
    ax4.set_xlabel("time since θ was set, (d/g)^½")
    ax4.set_ylabel("Δy = ȳ_light − ȳ_heavy, d")
    ax2.set_xlabel("time since θ was set, (d/g)^½")
    ax2.set_ylabel("RMS distance of f(y) from the steady profile")
    ax3.set_xlabel("heavy number fraction f")
    ax3.set_ylabel("y / d")
    for ax in (ax1, ax4, ax2, ax3):
        ax.legend()
    fig.suptitle(result["case"])
    fig.tight_layout()
    fig.savefig(output / "warm_start.png", dpi=120)
    plt.close(fig)


def add_case_arguments(parser, height, spinup, segment, window, min_time, max_time,
                       production) -> None:
    """The mixture case and protocol options of the warm-start and bracket benchmarks."""
    parser.add_argument("--length", type=float, default=10.0)
    parser.add_argument("--height", type=float, default=height)
    parser.add_argument("--theta", type=float, default=25.0)
    parser.add_argument("--mass-ratio", type=float, default=3.0)
    parser.add_argument("--heavy-fraction", type=float, default=0.5)
    parser.add_argument("--spinup", type=float, default=spinup,
                        help="spin-up at 30 degrees, (d/g)^0.5")
    parser.add_argument("--segment", type=float, default=segment)
    parser.add_argument("--window", type=int, default=window, help="(smallest) test window")
    parser.add_argument("--min-time", type=float, default=min_time)
    parser.add_argument("--max-time", type=float, default=max_time)
    parser.add_argument("--production", type=float, default=production)
    parser.add_argument("--seed", type=int, default=2013)
    parser.add_argument("--b", type=float, default=PAPER_B,
                        help="continuum b of the warm start's prediction (paper 0.041)")
    parser.add_argument("--c", type=float, default=PAPER_C,
                        help="continuum c of the warm start's prediction (paper ~3)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_case_arguments(parser, height=25.0, spinup=20.0, segment=20.0, window=8,
                       min_time=100.0, max_time=6000.0, production=150.0)
    parser.add_argument("--serial", action="store_true", help="run the two starts one after "
                        "the other (default: two processes at once)")
    parser.add_argument("--output", type=Path, default=OUTPUT,
                        help="folder of the tables, plot and fields files")
    parser.add_argument("--arrangements", nargs="+", choices=ARRANGEMENTS + ("heavy_on_bottom",),
                        default=ARRANGEMENTS,
                        help="run only these starts (e.g. heavy_on_top for the bracket "
                        "benchmark); the analysis needs both files")
    parser.add_argument("--analyse-only", action="store_true",
                        help="re-analyse the fields files of the last runs")
    parser.add_argument("--base", type=Path, help="a scene's rough base (.npz, e.g. "
                        "resources/base/base_Lx6_Lz6_t1.2_seed2013.npz) instead of a new one")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    args.output.mkdir(parents=True, exist_ok=True)
    if not args.analyse_only:
        base = (load_base(args.base) if args.base
                else generate_base(args.length, args.length, seed=args.seed, settle_time=30.0))
        if args.serial:
            for name in args.arrangements:
                run(name, args, base["positions"])
        else:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
                futures = [pool.submit(run, name, args, base["positions"])
                           for name in args.arrangements]
                for future in futures:
                    future.result()
    if not all(fields_path(name, args.output).exists() for name in ARRANGEMENTS):
        print("fields written:", *(fields_path(n, args.output) for n in args.arrangements))
        return
    cold, warm = (xr.load_dataset(fields_path(name, args.output)) for name in ARRANGEMENTS)
    result, extra = analyse(cold, warm)
    write_outputs(cold, warm, result, extra, args.output)
    print(f"{'start':<14}{'status':<16}{'t_steady':>10}{'t_profile':>11}{'wall s':>9}")
    for label, key in (("heavy on top", "heavy_on_top"), ("warm", "warm")):
        print(f"{label:<14}{result['status_' + key]:<16}{result['steady_time_' + key]:>10.0f}"
              f"{result['profile_time_' + key]:>11.0f}{result['wall_seconds_' + key]:>9.0f}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
