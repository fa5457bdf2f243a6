"""Throughput of the DEM campaign on one chute input: raw LAMMPS, the DEM rule,
1 against 2 MPI ranks, and ``pair_style granular`` against the legacy ``gran/hooke/history``.

One chute (default 10 d x 10 d, mixture H = 25, theta = 25 deg, m_H = 3, f_T = 0.5, heavy on
top) is built and spun up once and saved as a LAMMPS restart file; every timed leg starts
from that file in a fresh process (``mpiexec -n 2`` for the 2-rank legs, no launcher for 1):

* ``chute`` legs (1 and 2 ranks): raw LAMMPS (a plain ``run N``, no averaging fixes), then
  the production loop of the DEM rule (``ChuteSimulation.produce``: fix ave/chunk, per-atom
  stress, the Python samples for MSD, granular temperature and the contact-force split),
  then raw LAMMPS again; ``rule_vs_raw`` is the rule's rate over the mean of the two raw
  legs (the state drifts slowly, so raw is timed before and after).
  ``speedup_2_ranks`` is the DEM rule's rate on 2 ranks over 1 rank (what a case gains);
  ``speedup_2_ranks_raw`` the same for raw LAMMPS.  The decomposition is the chute-aware
  ``processors * 1 *`` of lammps_inputs/chute_box.lmp (the tall, half-empty y direction is
  not split).
* ``pair`` legs (1 rank): the same raw input with the project's ``pair_style granular``
  (lammps_inputs/contact_model.lmp) or with ``pair_style gran/hooke/history`` with the same
  k_n, k_t = 2k_n/7, mu_p = 0.5, no tangential damping and gamma_n chosen so that e_n = 0.88
  for the light-light pair.  The legacy damping force is m_eff gamma_n v_n with one gamma_n
  for every pair, so its e_n depends on the masses (printed: ~0.86 light-heavy and ~0.80
  heavy-heavy for m_H = 3); ``granular`` with ``damping coeff_restitution`` gives 0.88 for
  every pair.  Legs alternate granular, legacy, granular, legacy.
* ``two_jobs_at_once``: two independent 1-rank granular legs started together;
  ``two_jobs_throughput_ratio`` (their summed rate over one leg alone) is what 2 cores of
  this machine give without any MPI cost, the ceiling of ``speedup_2_ranks``.

The chute legs run in the order 1, 2, 2, 1 ranks and each rate sums both runs.

Timings need an otherwise idle machine: the script waits (``--max-wait``) until the 1-minute
load average is below ``--idle-load`` and records, before every leg, the load average and the
CPU cores kept busy by other processes (from /proc/stat over 2 s, while no leg runs).

Writes benchmarks/output/throughput.{csv,json,png}; prints a table and, as its last line, a
JSON object with ``rule_vs_raw``, ``speedup_2_ranks`` and the rest.

    python benchmarks/throughput.py [--length 10] [--height 25] [--leg-time 2]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "output"
HERE = Path(__file__).resolve()
AVERAGING_FIXES = ("avg_all", "avg_heavy", "avg_light", "avg_stress")


# ----------------------------------------------------------------------------- the case
def benchmark_case(args):
    from analysis.dem.case import ChuteCase, Protocol

    protocol = Protocol(spinup_time=args.spinup, production_time=args.rule_time, n_blocks=3,
                        sample_interval=0.1, msd_max_lag=0.5, msd_fit_start=0.2,
                        msd_origin_interval=0.5)
    return ChuteCase(name="throughput", study="mixture", theta_deg=25.0, height=args.height,
                     length_x=args.length, length_z=args.length, mass_ratio=3.0,
                     heavy_fraction=0.5, seed=11, protocol=protocol)


def legacy_damping(contact, mass_i: float = 1.0, mass_j: float = 1.0) -> float:
    """gamma_n of gran/hooke/history (damping force m_eff gamma_n v_n) giving e_n for the pair
    (m_i, m_j): e = exp(-pi beta / sqrt(w0^2 - beta^2)), beta = gamma_n / 2, w0^2 = k_n/m_eff."""
    m_eff = mass_i * mass_j / (mass_i + mass_j)
    log_e = math.log(contact.restitution)
    return -2.0 * log_e * math.sqrt(contact.normal_stiffness / m_eff) / math.sqrt(
        math.pi**2 + log_e**2)


def legacy_restitution(contact, gamma_n: float, m_eff: float) -> float:
    """e_n of gran/hooke/history with damping gamma_n for a pair of reduced mass m_eff."""
    beta = 0.5 * gamma_n
    omega = math.sqrt(contact.normal_stiffness / m_eff - beta**2)
    return math.exp(-math.pi * beta / omega)


def legacy_pair_commands(contact) -> str:
    """pair_style gran/hooke/history with the L3 parameters (light pair's e_n)."""
    gamma_n = legacy_damping(contact)
    # args: Kn Kt gamma_n gamma_t xmu dampflag (dampflag 0: no tangential damping)
    return (f"pair_style gran/hooke/history {contact.normal_stiffness!r} "
            f"{contact.tangential_stiffness!r} {gamma_n!r} 0.0 {contact.friction!r} 0\n"
            "pair_coeff * *\n")


# ----------------------------------------------------------------------------- workers
def worker_prepare(args):
    """Base, layer, spin-up and settling at theta; write the restart file and the case facts."""
    from analysis.dem import extract
    from analysis.dem.base import generate_base
    from analysis.dem.chute import ChuteSimulation

    case = benchmark_case(args)
    base = generate_base(args.length, args.length, seed=11, settle_time=args.base_settle)
    sim = ChuteSimulation(case, base_positions=base["positions"])
    try:
        sim.spin_up()
        sim.run(int(round(args.settle / sim.timestep)))
        sim.write_restart(args.restart)
        facts = {"atoms": sim.n_base + sim.n_flow, "n_flow": sim.n_flow, "n_heavy": sim.n_heavy,
                 "timestep": sim.timestep, "mean_speed_x": float(
                     extract.gather(sim.lmp, "v", count=3)[sim.n_base:, 0].mean())}
    finally:
        sim.close()
    Path(args.result).write_text(json.dumps(facts))


def worker_chute(args):
    """raw, rule, raw from the restart file on however many ranks this process runs."""
    from analysis.dem.chute import ChuteSimulation

    case = benchmark_case(args)
    sim = ChuteSimulation(case, restart_file=args.restart)
    legs = []
    try:
        sim.set_inclination(case.theta_deg)
        atoms = sim.n_base + sim.n_flow
        n_raw = int(round(args.leg_time / sim.timestep))

        def raw_leg():
            sim.run(0)
            start = time.perf_counter()
            sim.run(n_raw, pre=False)
            legs.append({"leg": "raw", "steps": n_raw, "seconds": time.perf_counter() - start})

        raw_leg()
        start = time.perf_counter()
        production = sim.produce()
        seconds = time.perf_counter() - start
        plan = sim.production_plan()
        # produce() also runs max_lag samples past the window to close the last MSD origins
        steps = production["production_steps"] + plan["max_lag"] * plan["sample_steps"]
        legs.append({"leg": "rule", "steps": steps, "seconds": seconds})
        for fix_id in AVERAGING_FIXES:
            sim.lmp.command(f"unfix {fix_id}")
        raw_leg()
        ranks = 1 if sim.comm is None else sim.comm.Get_size()
    finally:
        sim.close()
    if ranks == 1 or sim.rank == 0:
        Path(args.result).write_text(json.dumps({"ranks": ranks, "atoms": atoms, "legs": legs}))


def worker_pair(args):
    """Raw LAMMPS from the restart file with pair granular or gran/hooke/history (1 rank)."""
    from analysis.core.contact import ContactModel
    from analysis.dem.fragments import render
    from analysis.dem.lammps_loader import new_lammps

    case = benchmark_case(args)
    contact = ContactModel()
    lmp = new_lammps()
    try:
        lmp.command("processors * 1 *")
        lmp.command(f"read_restart {args.restart}")
        if args.style == "granular":
            lmp.commands_string(render("contact_model", **contact.lammps_variables()))
        else:
            lmp.commands_string(legacy_pair_commands(contact) + "comm_modify vel yes\n")
        lmp.commands_string(render("chute_protocol", skin=0.2, timestep=case.timestep,
                                   thermo_every=100000))
        theta = math.radians(case.theta_deg)
        lmp.command(f"fix gravity flow gravity 1.0 vector {math.sin(theta)!r} "
                    f"{-math.cos(theta)!r} 0.0")
        n_steps = int(round(args.leg_time / case.timestep))
        lmp.command("run 0")
        start = time.perf_counter()
        lmp.command(f"run {n_steps} pre no post no")
        seconds = time.perf_counter() - start
        atoms = int(lmp.get_natoms())
        kinetic = float(lmp.extract_compute("kinetic", 0, 0))
    finally:
        lmp.close()
    Path(args.result).write_text(json.dumps({
        "style": args.style, "atoms": atoms, "steps": n_steps, "seconds": seconds,
        "kinetic_energy_per_atom": kinetic / atoms}))


# ----------------------------------------------------------------------------- machine load
def load_average() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def busy_cores(seconds: float = 2.0) -> float:
    """CPU cores kept busy (all processes) over ``seconds``, from /proc/stat."""
    def sample():
        values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:9]]
        return sum(values), values[3] + values[4]

    total0, idle0 = sample()
    time.sleep(seconds)
    total1, idle1 = sample()
    return (os.cpu_count() or 1) * (1.0 - (idle1 - idle0) / max(total1 - total0, 1))


def wait_until_idle(threshold: float, max_wait: float) -> dict:
    start = time.time()
    first = load_average()
    while load_average() > threshold and time.time() - start < max_wait:
        print(f"waiting for an idle machine: 1-min load {load_average():.2f} > {threshold}",
              flush=True)
        time.sleep(15)
    return {"load_at_start": first, "load_when_started": load_average(),
            "waited_seconds": time.time() - start, "idle": load_average() <= threshold}


# ----------------------------------------------------------------------------- driver
def common_arguments(args) -> list[str]:
    return ["--length", repr(args.length), "--height", repr(args.height), "--leg-time",
            repr(args.leg_time), "--rule-time", repr(args.rule_time), "--spinup",
            repr(args.spinup), "--settle", repr(args.settle), "--base-settle",
            repr(args.base_settle), "--restart", args.restart]


def run_worker(args, worker: str, ranks: int, result: Path, extra=()) -> dict:
    mpiexec = str(Path(sys.executable).with_name("mpiexec"))
    launcher = [mpiexec, "-n", str(ranks)] if ranks > 1 else []
    command = launcher + [sys.executable, str(HERE), "--worker", worker, "--result",
                          str(result), *common_arguments(args), *extra]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise RuntimeError(f"worker {worker} on {ranks} rank(s) failed:\n{done.stderr[-3000:]}")
    return json.loads(result.read_text())


def run_concurrently(args, results: list[Path]) -> list[dict]:
    """Independent 1-rank granular pair legs started together (no MPI between them)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    processes = [subprocess.Popen([sys.executable, str(HERE), "--worker", "pair", "--style",
                                   "granular", "--result", str(result), *common_arguments(args)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                  env=env) for result in results]
    for process in processes:
        _, err = process.communicate()
        if process.returncode != 0:
            raise RuntimeError(f"concurrent pair worker failed:\n{err[-3000:]}")
    return [json.loads(result.read_text()) for result in results]


#: the benchmark's numeric options: name, default, help
FLOAT_OPTIONS = (
    ("--length", 10.0, "box length and width, d"),
    ("--height", 25.0, "layer height, d"),
    ("--leg-time", 1.5, "simulated time of each raw and pair leg, (d/g)^0.5"),
    ("--rule-time", 2.0, "production window of the rule leg, (d/g)^0.5"),
    ("--spinup", 2.0, "spin-up at 30 deg"),
    ("--settle", 3.0, "flow at theta before timing"),
    ("--base-settle", 20.0, "base packing settling"),
    ("--idle-load", 0.5, "1-min load average below which the machine counts as idle"),
    ("--max-wait", 600.0, "seconds to wait for an idle machine before measuring anyway"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for option, default, text in FLOAT_OPTIONS:
        parser.add_argument(option, type=float, default=default, help=text)
    parser.add_argument("--worker", choices=("prepare", "chute", "pair"), help=argparse.SUPPRESS)
    parser.add_argument("--style", choices=("granular", "legacy"), help=argparse.SUPPRESS)
    parser.add_argument("--result", help=argparse.SUPPRESS)
    parser.add_argument("--restart", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        {"prepare": worker_prepare, "chute": worker_chute, "pair": worker_pair}[args.worker](args)
        return

    idle = wait_until_idle(args.idle_load, args.max_wait)
    wall_start = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory(prefix="throughput-") as tmp:
        tmp = Path(tmp)
        args.restart = str(tmp / "chute.restart")
        facts = run_worker(args, "prepare", 1, tmp / "prepare.json")

        def leg_load():
            return {"load_1min": load_average(), "busy_cores_before": busy_cores()}

        for ranks in (1, 2, 2, 1):  # symmetric order: slow drifts of the machine cancel
            load = leg_load()
            chute = run_worker(args, "chute", ranks, tmp / f"chute{ranks}.json")
            for i, leg in enumerate(chute["legs"]):
                name = leg["leg"] if leg["leg"] == "rule" else f"raw_{'before' if i == 0 else 'after'}"
                rows.append({**leg, "leg": name, "ranks": ranks, "pair_style": "granular",
                             **load})
        pair = {"granular": [], "legacy": []}
        for style in ("granular", "legacy", "granular", "legacy"):
            load = leg_load()
            res = run_worker(args, "pair", 1, tmp / f"pair_{style}.json", ["--style", style])
            pair[style].append(res)
            rows.append({"leg": f"pair_{style}", "ranks": 1, "pair_style": style,
                         "steps": res["steps"], "seconds": res["seconds"], **load})
        # the machine's own ceiling for 2 cores: two independent 1-rank runs at the same time
        load = leg_load()
        both = run_concurrently(args, [tmp / "alone_a.json", tmp / "alone_b.json"])
        for res in both:
            rows.append({"leg": "two_jobs_at_once", "ranks": 1, "pair_style": "granular",
                         "steps": res["steps"], "seconds": res["seconds"], **load})
    atoms = facts["atoms"]
    for row in rows:
        row["atom_steps_per_s"] = atoms * row["steps"] / row["seconds"]

    def rate(ranks, leg):
        legs = [r for r in rows if r["ranks"] == ranks and r["pair_style"] == "granular"
                and r["leg"].startswith(leg) and not r["leg"].startswith("pair")]
        return atoms * sum(r["steps"] for r in legs) / sum(r["seconds"] for r in legs)

    def pair_rate(style):
        return atoms * sum(r["steps"] for r in pair[style]) / sum(r["seconds"] for r in pair[style])

    from analysis.core.contact import ContactModel

    contact = ContactModel()
    gamma_n = legacy_damping(contact)
    m_h = 3.0
    legacy_e = {name: legacy_restitution(contact, gamma_n, m_eff) for name, m_eff in (
        ("light_light", 0.5), ("light_heavy", m_h / (1 + m_h)), ("heavy_heavy", m_h / 2),
        ("light_base", 1.0), ("heavy_base", m_h))}
    result = {
        "atoms": atoms, "box": [args.length, args.length], "height": args.height,
        "timestep": facts["timestep"],
        "raw_atom_steps_per_s_1_rank": rate(1, "raw"),
        "rule_atom_steps_per_s_1_rank": rate(1, "rule"),
        "raw_atom_steps_per_s_2_ranks": rate(2, "raw"),
        "rule_atom_steps_per_s_2_ranks": rate(2, "rule"),
        "rule_vs_raw": rate(1, "rule") / rate(1, "raw"),
        "rule_vs_raw_2_ranks": rate(2, "rule") / rate(2, "raw"),
        "speedup_2_ranks": rate(2, "rule") / rate(1, "rule"),
        "speedup_2_ranks_raw": rate(2, "raw") / rate(1, "raw"),
        "granular_atom_steps_per_s": pair_rate("granular"),
        "legacy_atom_steps_per_s": pair_rate("legacy"),
        "legacy_over_granular_speed": pair_rate("legacy") / pair_rate("granular"),
        # aggregate rate of two independent 1-rank runs at once over one alone: the most
        # that 2 ranks could gain on this machine (shared caches, memory, hypervisor)
        "two_jobs_throughput_ratio": sum(
            atoms * r["steps"] / r["seconds"] for r in rows if r["leg"] == "two_jobs_at_once")
        / pair_rate("granular"),
        "legacy_gamma_n": gamma_n,
        "legacy_restitution_by_pair": legacy_e,
        "granular_restitution_every_pair": contact.restitution,
        "decomposition": "processors * 1 * (x and z split, y whole)",
        "load": {**idle, "max_load_1min_during": max(r["load_1min"] for r in rows),
                 "max_busy_cores_by_others": max(r["busy_cores_before"] for r in rows)},
        "wall_seconds": time.perf_counter() - wall_start,
    }
    OUT.mkdir(exist_ok=True)
    fields = ["leg", "ranks", "pair_style", "steps", "seconds", "atom_steps_per_s", "load_1min",
              "busy_cores_before"]
    with open(OUT / "throughput.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    (OUT / "throughput.json").write_text(json.dumps({"summary": result, "legs": rows}, indent=2))
    plot(rows, result, OUT / "throughput.png")
    print(f"{'leg':<16}{'ranks':>6}{'steps':>9}{'seconds':>9}{'Matom-step/s':>14}{'load':>7}")
    for r in rows:
        print(f"{r['leg']:<16}{r['ranks']:>6}{r['steps']:>9}{r['seconds']:>9.1f}"
              f"{r['atom_steps_per_s'] / 1e6:>14.2f}{r['load_1min']:>7.2f}")
    print(f"rule_vs_raw {result['rule_vs_raw']:.3f} (goal >= 0.90); speedup_2_ranks (rule) "
          f"{result['speedup_2_ranks']:.2f}, raw {result['speedup_2_ranks_raw']:.2f} (goal >= 1.8); "
          f"(two independent 1-rank runs at once: {result['two_jobs_throughput_ratio']:.2f}x one); "
          f"gran/hooke/history {result['legacy_over_granular_speed']:.2f}x the speed of granular "
          f"(its e_n: " + ", ".join(f"{k} {v:.3f}" for k, v in legacy_e.items()) + ")")
    if not idle["idle"]:
        print(f"WARNING: the machine was not idle (1-min load {idle['load_when_started']:.2f}); "
              "the timings are unreliable")
    print(json.dumps(result))


def plot(rows, result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 4.6), width_ratios=[3, 1.5])
    short = {"raw_before": "raw", "raw_after": "raw", "rule": "rule",
             "pair_granular": "granular", "pair_legacy": "legacy", "two_jobs_at_once": "2 jobs"}
    labels = [f"{short.get(r['leg'], r['leg'])} {r['ranks']}r" for r in rows]
    colours = ["tab:blue" if r["leg"] == "rule" else "tab:gray" if r["leg"].startswith("raw")
               else "tab:cyan" if r["leg"] == "two_jobs_at_once"
               else "tab:orange" if r["pair_style"] == "legacy" else "tab:green" for r in rows]
    left.bar(range(len(rows)), [r["atom_steps_per_s"] / 1e6 for r in rows], color=colours)
    left.set_xticks(range(len(rows)), labels, fontsize=8, rotation=60, ha="right")
    left.set_ylabel("Matom-steps / s")
    left.set_xlabel("legs in the order run (r: MPI ranks; raw legs before and after each rule leg)",
                    fontsize=8)
    left.set_title(f"{result['atoms']} atoms, {result['box'][0]:g} d x {result['box'][1]:g} d, "
                   f"H = {result['height']:g}", fontsize=9)
    names = ["rule/raw", "2 ranks\n(rule)", "2 ranks\n(raw)", "2 jobs\nat once", "legacy/\ngranular"]
    values = [result["rule_vs_raw"], result["speedup_2_ranks"], result["speedup_2_ranks_raw"],
              result["two_jobs_throughput_ratio"], result["legacy_over_granular_speed"]]
    right.bar(range(5), values, color=["tab:blue", "tab:purple", "tab:gray", "tab:cyan",
                                       "tab:orange"])
    for x, goal in ((0, 0.9), (1, 1.8), (2, 1.8)):
        right.hlines(goal, x - 0.4, x + 0.4, colors="k", linestyles="--")
    right.set_xticks(range(5), names, fontsize=7)
    right.set_ylabel("ratio (dashed: goal)")
    load = result["load"]
    fig.suptitle(f"DEM throughput (load: 1-min {load['load_when_started']:.2f} at start, "
                 f"max {load['max_load_1min_during']:.2f})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
