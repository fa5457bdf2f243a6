"""DEM rule throughput against raw LAMMPS on the same chute input (issue: DEM core).

Builds one chute (default 10 d x 10 d, mixture H = 25, θ = 25°, m_H = 3), spins it up, then
in the same process and from the same state:

* ``raw``  - one plain ``run N`` with no averaging fixes (LAMMPS alone), timed before and
  after the rule leg and averaged;
* ``rule`` - the production loop of the DEM rule (fix ave/chunk, per-atom stress, and the
  Python samples for MSD, granular temperature and contact-force split) over the same N.

Prints a table and, as its last line, a JSON object with atom-steps per second and the ratio
``rule_vs_raw`` (goal >= 0.90).  Writes benchmarks/output/dem_throughput.json.

    python benchmarks/dem_throughput.py [--length 10] [--height 25] [--time 10]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from analysis.dem.base import generate_base
from analysis.dem.chute import ChuteCase, ChuteSimulation, Protocol


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=float, default=10.0, help="box length and width, d")
    parser.add_argument("--height", type=float, default=25.0, help="layer height, d")
    parser.add_argument("--time", type=float, default=10.0, help="simulated time of each leg")
    parser.add_argument("--settle", type=float, default=5.0, help="flow at θ before timing")
    args = parser.parse_args()

    base = generate_base(args.length, args.length, seed=11, settle_time=25.0)
    protocol = Protocol(spinup_time=2.0, production_time=args.time, n_blocks=5,
                        sample_interval=0.1, msd_max_lag=1.0, msd_fit_start=0.3,
                        msd_origin_interval=0.5)
    case = ChuteCase(name="benchmark", study="mixture", theta_deg=25.0, height=args.height,
                     length_x=args.length, length_z=args.length, mass_ratio=3.0,
                     heavy_fraction=0.5, protocol=protocol)
    sim = ChuteSimulation(case, base_positions=base["positions"])
    try:
        sim.spin_up()
        atoms = sim.n_flow + sim.n_base
        n_steps = int(round(args.time / sim.timestep))
        sim.run(int(round(args.settle / sim.timestep)))  # settle at θ before timing
        raw_seconds = []

        def raw_leg():
            sim.run(0)
            start = time.perf_counter()
            sim.run(n_steps, pre=False)
            raw_seconds.append(time.perf_counter() - start)

        raw_leg()

        start = time.perf_counter()
        production = sim.produce()
        rule_seconds = time.perf_counter() - start
        rule_steps = production["production_steps"]
        # produce() also runs max_lag samples past the window to close the last MSD origins
        extra = int(round(protocol.msd_max_lag / production["sample_interval"])) * int(
            round(production["sample_interval"] / sim.timestep))
        rule_steps += extra
        for fix_id in ("avg_all", "avg_heavy", "avg_light", "avg_stress"):
            sim.lmp.command(f"unfix {fix_id}")
        raw_leg()  # raw legs before and after the rule leg: the state drifts slowly
    finally:
        sim.close()
    raw_legs = list(raw_seconds)
    raw_seconds = sum(raw_seconds) / len(raw_seconds)
    raw_rate = atoms * n_steps / raw_seconds
    rule_rate = atoms * rule_steps / rule_seconds
    result = {
        "atoms": atoms, "raw_steps": n_steps, "rule_steps": rule_steps,
        "raw_atom_steps_per_s": raw_rate, "rule_atom_steps_per_s": rule_rate,
        "rule_vs_raw": rule_rate / raw_rate, "raw_leg_seconds": raw_legs,
        "rule_seconds": rule_seconds,
    }
    print(f"{'leg':<6}{'steps':>10}{'seconds':>10}{'Matom-step/s':>14}")
    print(f"{'raw':<6}{n_steps:>10}{raw_seconds:>10.1f}{raw_rate / 1e6:>14.2f}")
    print(f"{'rule':<6}{rule_steps:>10}{rule_seconds:>10.1f}{rule_rate / 1e6:>14.2f}")
    out = Path(__file__).resolve().parent / "output"
    out.mkdir(exist_ok=True)
    (out / "dem_throughput.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
