"""Warm start against the paper's heavy-on-top start (issue: speed and scale).

Runs one mixture case twice from the same base and seed, once with the heavy particles on
top (§2) and once with heavy sites drawn from the continuum prediction f(y)
(``initial_arrangement: predicted``), each until the steady-state test of
:mod:`analysis.steady_state` passes (or ``--max-time``), then a production window.  Reports
the simulated time to steady state of both, their ratio ``warm_over_cold`` (goal ≤ 1/5), and
whether both reach the same f(y): every bulk bin within 3 combined standard errors (plus
0.02).  The default is the medium scene's case (10 d × 10 d, H = 25, θ = 25°, m_H = 3,
f_T = 0.5): hours on 2 cores.  ``--length 8 --height 12`` is a smaller demonstration.

    python benchmarks/warm_start.py [--length 10] [--height 25] [--max-time 4000]

Prints a table and, as its last line, a JSON object; writes benchmarks/output/warm_start.csv
and warm_start.png.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from analysis.dem.base import generate_base
from analysis.dem.chute import ChuteCase, ChuteSimulation, Protocol


def run(arrangement: str, args, base_positions):
    protocol = Protocol(spinup_time=args.spinup, segment_time=args.segment, steady_window=8,
                        min_equilibration_time=args.min_time, max_equilibration_time=args.max_time,
                        production_time=args.production, n_blocks=5, sample_interval=0.1,
                        msd_max_lag=2.0, msd_fit_start=0.5, msd_origin_interval=1.0)
    case = ChuteCase(name=f"warm_start_{arrangement}", study="mixture", theta_deg=args.theta,
                     height=args.height, length_x=args.length, length_z=args.length,
                     mass_ratio=args.mass_ratio, heavy_fraction=args.heavy_fraction,
                     protocol=protocol, seed=args.seed, initial_arrangement=arrangement)
    sim = ChuteSimulation(case, base_positions=base_positions)
    try:
        production, equilibration = sim.execute()
        return sim.fields_dataset(production, equilibration)
    finally:
        sim.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=float, default=10.0)
    parser.add_argument("--height", type=float, default=25.0)
    parser.add_argument("--theta", type=float, default=25.0)
    parser.add_argument("--mass-ratio", type=float, default=3.0)
    parser.add_argument("--heavy-fraction", type=float, default=0.5)
    parser.add_argument("--spinup", type=float, default=20.0)
    parser.add_argument("--segment", type=float, default=25.0)
    parser.add_argument("--min-time", type=float, default=100.0)
    parser.add_argument("--max-time", type=float, default=4000.0)
    parser.add_argument("--production", type=float, default=200.0)
    parser.add_argument("--seed", type=int, default=2013)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    base = generate_base(args.length, args.length, seed=args.seed, settle_time=30.0)
    results = {name: run(name, args, base["positions"]) for name in ("heavy_on_top", "predicted")}
    cold, warm = results["heavy_on_top"], results["predicted"]
    n = min(cold.sizes["y"], warm.sizes["y"])
    phi = cold["packing_fraction"].values[:n]
    occupied = np.flatnonzero(phi > 0.4)
    bulk = occupied[2:-2]
    f_cold, f_warm = cold["heavy_fraction"].values[:n], warm["heavy_fraction"].values[:n]
    err = np.hypot(cold["heavy_fraction_stderr"].values[:n], warm["heavy_fraction_stderr"].values[:n])
    same = bool(np.all(np.abs(f_cold[bulk] - f_warm[bulk]) <= 3 * err[bulk] + 0.02))
    t_cold = float(cold.attrs["steady_state_time"])
    t_warm = float(warm.attrs["steady_state_time"])
    result = {
        "case": f"{args.length:g}x{args.length:g} H={args.height:g} theta={args.theta:g} "
                f"m_H={args.mass_ratio:g} f_T={args.heavy_fraction:g}",
        "steady_time_heavy_on_top": t_cold, "steady_time_warm": t_warm,
        "status_heavy_on_top": cold.attrs["steady_state_status"],
        "status_warm": warm.attrs["steady_state_status"],
        "warm_over_cold": t_warm / t_cold if t_cold > 0 else float("nan"),
        "same_steady_profile": same,
        "max_profile_difference": float(np.nanmax(np.abs(f_cold[bulk] - f_warm[bulk]))),
        "wall_seconds": float(cold.attrs["wall_seconds"] + warm.attrs["wall_seconds"]),
    }
    out = Path(__file__).resolve().parent / "output"
    out.mkdir(exist_ok=True)
    y = cold["y"].values[:n]
    np.savetxt(out / "warm_start.csv", np.column_stack([y, f_cold, f_warm, err]), delimiter=",",
               header="y,heavy_fraction_heavy_on_top,heavy_fraction_warm,combined_stderr",
               comments="")
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for ds, label in ((cold, "heavy on top"), (warm, "warm start")):
        energy = ds["equilibration_kinetic_energy"]
        ax1.plot(ds["equilibration_time_axis"], energy, label=label)
        ax2.errorbar(ds["heavy_fraction"], ds["y"], xerr=ds["heavy_fraction_stderr"], label=label)
    ax1.set_xlabel("time since θ was set, (d/g)^½")
    ax1.set_ylabel("kinetic energy per particle, m_L g d")
    ax2.set_xlabel("heavy number fraction f")
    ax2.set_ylabel("y / d")
    ax1.legend()
    ax2.legend()
    fig.tight_layout()
    fig.savefig(out / "warm_start.png", dpi=120)
    print(f"{'start':<14}{'status':<16}{'t_steady':>10}")
    print(f"{'heavy on top':<14}{result['status_heavy_on_top']:<16}{t_cold:>10.0f}")
    print(f"{'warm':<14}{result['status_warm']:<16}{t_warm:>10.0f}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
