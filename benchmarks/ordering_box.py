"""Ordering of a mixture layer against box size: one H = 25 mixture case, one process,
with the ordering measures recorded after every equilibration segment (issue 20, point 1).

The case is the mixture scene's canonical mixture (scene reference_mixtures: 25°, m_H 3, f_T 0.5,
H = 25; the same case as the reference scene's mixture before the split) run as a single
start (``--start``: ``predicted_flowing`` is the unshifted flowing prediction,
``predicted_below`` / ``predicted_above`` the bracket's shifted starts) in an
``--box`` d × ``--box`` d box with its own rough base (``--seed`` seeds both).  After every
segment the driver stores the flowing particles' positions (``snapshots/seg*.npz``) and the
segment's ordering record (``ordering.json``: Δy, KE/N, the 1 d bin φ variation,
the layering amplitude ψ_y and the Steinhardt q6 of :mod:`analysis.fields.profiles.ordering` where
that module exists, else the copy below).  The run stops after ``--until`` (d/g)^½ of
equilibration like a signalled run: its checkpoint (``checkpoints/``) resumes it with a
larger ``--until``::

    python benchmarks/ordering_box.py --box 6 --start predicted_below --seed 2013 \\
        --until 1000 --out ordering/L6_below_s2013
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from analysis.campaign import config as campaign
from analysis.core.contact import PARTICLE_VOLUME
from analysis.dem import extract, signals
from analysis.dem.base import generate_base, load_base, save_base
from analysis.dem.chute import ChuteSimulation
from analysis.fields import steady_state
from analysis.fields.bulk_region import bulk_bins as bulk_region_bins
from analysis.fields.ordering import ordering_record

LOG = logging.getLogger("ordering_box")


def case_config(box: float, start: str, seed: int) -> dict:
    config = campaign.load_config("config.yaml")
    _, scene = campaign.get_scene(config, "reference_mixtures")
    spec = campaign.scene_cases(scene)["mixture"][0]
    case = campaign.case_config(scene, spec)
    bracket = case.pop("bracket")
    case.pop("certification")
    case["initial_arrangement"] = start
    if start in ("predicted_below", "predicted_above"):
        from analysis.dem.case import start_shift
        case["warm_start_shift"] = start_shift(bracket, start)
    case["box"] = {"length_x": float(box), "length_z": float(box)}
    case["seed"] = int(seed)
    # long enough for any --until: the stop is the driver's, not the protocol's
    case["protocol"]["min_equilibration_time"] = 5000.0
    case["protocol"]["max_equilibration_time"] = 5000.0
    case["name"] = f"order_L{box:g}_{start}_s{seed}"
    return case


def snapshot_record(sim, edges, total_density, length_x, length_z) -> tuple[dict, np.ndarray, np.ndarray]:
    """The ordering record of the current state (:func:`ordering_record`) with the 1 d bin
    φ variation of the segment, and the flowing particles' positions and types."""
    x = extract.gather(sim.lmp, "x", count=3)
    types = extract.gather(sim.lmp, "type", integer=True)
    flow = types != 3
    record = ordering_record(x[flow], length_x, length_z)
    centres = 0.5 * (edges[:-1] + edges[1:])
    phi = np.nan_to_num(np.asarray(total_density, dtype=float)) * PARTICLE_VOLUME
    sel = bulk_region_bins(centres, phi, 3.0)
    record["bulk_phi_variation"] = (float(np.std(phi[sel]) / np.mean(phi[sel])) if sel.sum() > 1
                                    else float("nan"))
    return record, x[flow].astype(np.float32), types[flow].astype(np.int8)


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--box", type=float, required=True)
    p.add_argument("--start", default="predicted_flowing")
    p.add_argument("--seed", type=int, default=2013)
    p.add_argument("--until", type=float, required=True, help="(d/g)^0.5 of equilibration")
    p.add_argument("--out", required=True)
    p.add_argument("--bases", default=None, help="folder of cached rough bases")
    args = p.parse_args(argv)
    out = Path(args.out)
    (out / "snapshots").mkdir(parents=True, exist_ok=True)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s",
                        handlers=[logging.FileHandler(out / "run.log"), logging.StreamHandler()])
    config = case_config(args.box, args.start, args.seed)
    saved = out / "case.json"
    if saved.exists():  # a run resumed (unpacked) elsewhere: its own case, whatever the
        config = json.loads(saved.read_text())  # reference scene of this config.yaml says
        if (config["box"]["length_x"], config["initial_arrangement"], config["seed"]) != (
                args.box, args.start, args.seed):
            p.error(f"{saved} is the case of another run: box {config['box']['length_x']}, "
                    f"{config['initial_arrangement']}, seed {config['seed']}")
    else:
        saved.write_text(json.dumps(config, indent=1))
    bases = Path(args.bases or out.parent / "bases")
    bases.mkdir(parents=True, exist_ok=True)
    base_file = bases / f"base_L{args.box:g}_t{config['base_thickness']:g}_seed{args.seed}.npz"
    if not base_file.exists():
        t0 = time.perf_counter()
        save_base(generate_base(args.box, args.box, args.seed, config["base_thickness"]), base_file)
        LOG.info("base %s in %.0f s", base_file.name, time.perf_counter() - t0)
    base = load_base(base_file)
    from analysis.dem.case import chute_case
    case = chute_case(config)
    signals.install()
    sim = ChuteSimulation(case, base_positions=base["positions"], checkpoint_dir=str(out / "checkpoints"),
                          checkpoint_seconds=300.0, progress_seconds=600.0)
    LOG.info("%s: %d flowing, %d base particles", case.name, sim.n_flow, sim.n_base)
    records_file = out / "ordering.json"
    records = json.loads(records_file.read_text())["segments"] if records_file.exists() else []
    wall0 = time.perf_counter()

    def judge(eq, verdict, final, edges, total):
        n = len(eq["energies"])
        rec, pos, types = snapshot_record(sim, edges, total, case.length_x, case.length_z)
        t = (sim.steps_done - eq["start_step"]) * sim.timestep
        rec.update(segment=n, time=t, kinetic_energy=eq["energies"][-1],
                   separation=eq["separations"][-1], mean_height=eq["mean_heights"][-1],
                   wall_seconds=time.perf_counter() - wall0)
        records[:] = [r for r in records if r["segment"] < n] + [rec]
        np.savez_compressed(out / "snapshots" / f"seg{n:04d}.npz", positions=pos, types=types,
                            time=t)
        tmp = records_file.with_suffix(".tmp")
        tmp.write_text(json.dumps({"case": case.name, "box": args.box, "start": args.start,
                                   "seed": args.seed, "n_flow": sim.n_flow, "n_base": sim.n_base,
                                   "segments": records}, indent=0))
        os.replace(tmp, records_file)
        if n % 5 == 0:
            LOG.info("seg %d t %.0f dy %.2f KE %.1f psi %.3f q6bar %.3f phivar %.3f", n, t,
                     rec["separation"], rec["kinetic_energy"], rec["layering_amplitude"],
                     rec["bond_order"], rec["bulk_phi_variation"])
        if t >= args.until - 1e-6:
            os.kill(os.getpid(), signal.SIGTERM)  # stop like a signalled run: resumable
        return steady_state.SteadyStateVerdict(steady_state.EVOLVING)

    try:
        sim.execute(judge=judge, production=False)
    except signals.StoppedBySignal as stop:
        LOG.info("stopped: %s", stop)
    finally:
        sim.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
