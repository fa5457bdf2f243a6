"""What a scene will cost before it is launched: each pending DEM job's atoms, its step
budget by phase and its wall time, and the campaign's wall time on N cores.

    python -m analysis.campaign estimate --scene paper --cores 2

Model of one DEM job (one MPI rank):

    wall = start-up + steps × (a + b × atoms)

The per-step cost a + b × atoms is calibrated on this machine by timing the project's own
chute driver (equilibration segments and production with every per-atom sample, after an
untimed spin-up in which the lattice collapses into a flowing layer) on two layer heights of a 10 d × 10 d box over a flat frozen base: a few seconds of LAMMPS,
cached per host and LAMMPS version in ``~/.cache/granular-segregation/`` (or
``$XDG_CACHE_HOME``).  The start-up is the measured cost of a Python process that loads
LAMMPS.  Steps by phase follow the driver exactly (:func:`analysis.dem.chute.production_plan`
and friends):

* spin-up: ``spinup_time / dt`` (not for tracer cases, which start from the base flow);
* equilibration: *upper bound* = every segment up to ``max_equilibration_time``; *expected*
  = for a bracketed mixture, the strain to the verdict of the certified mixtures of its
  protocol (starts and stopping rule) over the bulk shear rate at its θ
  (:mod:`analysis.campaign.bracket_cost`); otherwise the median equilibration time of the
  same study's finished cases of the scene (their ``fields.nc``, in ``results/`` and in the
  folder the scene is published to), where there are any, else the upper bound;
* production: ``n_blocks`` blocks (with ``target_error``: up to ``max_blocks``, the upper
  bound) plus the MSD tail; tracer cases: ``runs`` × (separation + discard + record).
* a bracketed mixture runs these steps in each of its two starts at once (two cores; the
  second start stops at the verdict, counted here as running through production).

The rough base (rule ``base_packing``, when its cache file is missing) is its settling pile
(:func:`analysis.dem.base.pile_work`) at the cost per atom-step of a small calibration pile
(its packing is softer and looser than the flow's), the stability study its
gas runs (collision count over the Enskog collision frequency) and chute spin-ups
(:func:`analysis.dem.stability.study_work`).  The analysis and report
rules cost one measured Python start-up with the analysis stack each.  The campaign's wall
time schedules the jobs longest first on ``cores`` slots (a tracer case after its base
flow; everything after the base packing; the analysis at the end).  Several jobs at once
on a shared machine run somewhat slower than one alone (on the 2-core machines of this
project, two at once gave 1.80× the throughput of one), and a fully developed dense flow
costs more per step than the calibration's young one: where finished cases exist under
``results/`` (any scene), the median ratio of their measured to the calibrated wall time
corrects the per-step cost (:func:`throughput_correction`).
"""

from __future__ import annotations

import json
import logging
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.campaign import bracket_cost
from analysis.campaign.adopt import effective_case_configs, runs_again
from analysis.campaign.config import CaseSpec, case_configs, fmt, get_scene, scene_cases
from analysis.core.files import write_text_atomic
from analysis.dem.base import expected_slab_particles, generate_base, load_base, pile_work
from analysis.dem.case import (
    ChuteCase,
    Protocol,
    chute_case,
    equilibration_segments,
    flowing_particle_count,
    production_plan,
    segment_steps,
)
from analysis.dem.chute import ChuteSimulation
from analysis.dem.lammps_loader import new_lammps
from analysis.dem.stability import study_work

LOG = logging.getLogger(__name__)
#: layer heights (d) of the two calibration runs in a 10 d × 10 d box
CALIBRATION_HEIGHTS = (3.0, 10.0)
CALIBRATION_BOX = 10.0
#: protocol of a calibration run: a spin-up long enough for the loose lattice (φ ≈ 0.39) to
#: collapse into a dense flowing layer (not timed: a loose layer has fewer neighbours), then equilibration segments and production with every sample (timed)
CALIBRATION_PROTOCOL = dict(spinup_time=3.5, segment_time=0.2, steady_window=4,
                            min_equilibration_time=0.8, max_equilibration_time=0.8,
                            production_time=0.6, n_blocks=2, sample_interval=0.1,
                            msd_max_lag=0.2, msd_fit_start=0.1, msd_origin_interval=0.2)
#: the settling pile of the rough base (a softer, looser packing than the flow), timed on
#: a small box for a short settling time
PILE_CALIBRATION_BOX, PILE_CALIBRATION_TIME = 4.0, 2.0
CALIBRATION_VERSION = 2
STARTUP_COMMAND = "import analysis.dem.run, analysis.dem.lammps_loader as l; l.new_lammps().close()"
ANALYSIS_STARTUP_COMMAND = "import analysis.report.figures.common, analysis.report.headline, xarray"


def cache_dir() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "granular-segregation"


# ----------------------------------------------------------------------------- calibration
def _flat_base(length: float) -> np.ndarray:
    """A square lattice of touching spheres at y = 0: a frozen floor for the calibration."""
    n = int(length)
    ix, iz = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.column_stack([(ix.ravel() + 0.5) * length / n, np.zeros(n * n),
                            (iz.ravel() + 0.5) * length / n])


def _time_driver(height: float) -> tuple[int, int, float]:
    """(atoms, steps, seconds) of the chute driver's phases for one layer height."""

    case = ChuteCase(name=f"calibration_H{height:g}", study="base", theta_deg=25.0,
                     height=height, length_x=CALIBRATION_BOX, length_z=CALIBRATION_BOX,
                     seed=1, protocol=Protocol(**CALIBRATION_PROTOCOL))
    sim = ChuteSimulation(case, base_positions=_flat_base(CALIBRATION_BOX))
    try:
        sim.spin_up()  # untimed: the loose lattice collapses into a flowing layer
        first = sim.steps_done
        start = time.perf_counter()
        sim.equilibrate()
        sim.set_inclination(case.theta_deg)
        sim.produce()
        seconds = time.perf_counter() - start
        return sim.n_base + sim.n_flow, sim.steps_done - first, seconds
    finally:
        sim.close()


def _process_seconds(code: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    return time.perf_counter() - start


def calibrate() -> dict:
    """Measure the per-step cost line a + b × atoms and the start-up costs on this machine."""

    lmp = new_lammps()
    version = int(lmp.version())
    lmp.close()
    runs = [_time_driver(h) for h in CALIBRATION_HEIGHTS]
    per_step = [seconds / steps for _, steps, seconds in runs]
    atoms = [a for a, _, _ in runs]
    slope = (per_step[1] - per_step[0]) / (atoms[1] - atoms[0])
    intercept = per_step[0] - slope * atoms[0]
    if slope <= 0:  # noise on a loaded machine: fall back to a line through the origin
        slope, intercept = per_step[1] / atoms[1], 0.0
    pile_atoms, pile_steps = pile_work(PILE_CALIBRATION_BOX, PILE_CALIBRATION_BOX,
                                       settle_time=PILE_CALIBRATION_TIME)
    start = time.perf_counter()
    generate_base(PILE_CALIBRATION_BOX, PILE_CALIBRATION_BOX, seed=1,
                  settle_time=PILE_CALIBRATION_TIME)
    pile_seconds = time.perf_counter() - start
    return {
        "version": CALIBRATION_VERSION, "host": platform.node(), "lammps_version": version,
        "pile_seconds_per_atom_step": pile_seconds / (pile_atoms * pile_steps),
        "measured": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "runs": [{"atoms": a, "steps": s, "seconds": t} for a, s, t in runs],
        "seconds_per_step": intercept, "seconds_per_atom_step": slope,
        "job_startup_seconds": _process_seconds(STARTUP_COMMAND),
        "analysis_job_seconds": _process_seconds(ANALYSIS_STARTUP_COMMAND),
    }


def calibration(refresh: bool = False) -> dict:
    """The cached calibration of this host and LAMMPS version (measured when missing)."""
    path = cache_dir() / f"calibration-{platform.node() or 'host'}.json"
    if not refresh and path.exists():
        try:
            cached = json.loads(path.read_text())
            if cached.get("version") == CALIBRATION_VERSION:
                return cached
        except (OSError, ValueError):
            LOG.warning("unreadable calibration %s: measuring again", path)
    LOG.info("calibrating the DEM throughput of this machine (a few seconds of LAMMPS)")
    result = calibrate()
    write_text_atomic(path, json.dumps(result, indent=1))
    return result


def cost_line(calib: dict) -> tuple[float, float]:
    """(seconds per step, seconds per atom-step) of the calibration.

    A negative fixed cost per step is an artefact, not a saving: the thinner calibration
    layer, young and partly dilute after its spin-up, has fewer contacts per atom than a
    dense flow and costs less per atom-step (measured: 64 against 164 ns on this machine,
    while dense flows of 290 to 2900 atoms cost 160-170 ns).  Then the line goes through the
    origin and the thicker run, the one whose contacts are those of a dense flow."""
    fixed, per_atom = calib["seconds_per_step"], calib["seconds_per_atom_step"]
    if fixed >= 0:
        return fixed, per_atom
    thick = max(calib["runs"], key=lambda r: r["atoms"])
    return 0.0, thick["seconds"] / (thick["steps"] * thick["atoms"])


def seconds_for(calib: dict, atoms: int, steps: int) -> float:
    """Wall seconds of ``steps`` steps of ``atoms`` atoms on the calibrated line
    (:func:`cost_line`)."""
    fixed, per_atom = cost_line(calib)
    return steps * (fixed + per_atom * atoms)


# ----------------------------------------------------------------------------- budgets
@dataclass
class JobEstimate:
    study: str
    case: str
    atoms: int
    spinup_steps: int
    equilibration_steps_max: int
    equilibration_steps_expected: int
    production_steps_max: int
    production_steps_expected: int
    wall_max: float = 0.0
    wall_expected: float = 0.0
    after: str | None = None  # the job this one needs first (a tracer's base flow)
    processes: int = 1  # 2 for a bracketed mixture (its two starts at once)
    expected_from: str = "upper bound (no earlier run)"
    notes: list[str] = field(default_factory=list)

    @property
    def steps_max(self):
        return self.spinup_steps + self.equilibration_steps_max + self.production_steps_max

    @property
    def steps_expected(self):
        return self.spinup_steps + self.equilibration_steps_expected + self.production_steps_expected


def finished_equilibration(results: Path, study: str) -> dict[str, float]:
    """Equilibration and production times of the finished cases of ``study``."""

    found = {"equilibration_time": [], "production_time": []}
    for path in sorted((results / study).glob("*/fields.nc")):
        try:
            with xr.open_dataset(path) as ds:
                for key in found:
                    value = float(ds.attrs.get(key, math.nan))
                    if math.isfinite(value):
                        found[key].append(value)
        except (OSError, ValueError):
            continue
    return found


def throughput_correction(results_root: Path, calib: dict) -> tuple[float, int]:
    """Median of measured over calibrated wall time per step of the finished 1-rank DEM
    cases under ``results_root`` (any scene), and their number; (1, 0) without any.

    Finished runs include what the calibration leaves out (a fully developed dense flow,
    other jobs sharing the machine), so they correct it where they exist."""

    ratios = []
    for path in sorted(Path(results_root).glob("*/*/*/fields.nc")):
        try:
            with xr.open_dataset(path) as ds:
                a = ds.attrs
                if int(a.get("mpi_ranks", 1)) != 1 or int(a.get("steps", 0)) <= 0:
                    continue
                predicted = seconds_for(calib, int(a["atoms"]), int(a["steps"]))
                ratios.append(float(a["wall_seconds"]) / predicted)
        except (OSError, ValueError, KeyError):
            continue
    return (float(statistics.median(ratios)), len(ratios)) if ratios else (1.0, 0)


def base_particle_count(scene: dict, base_file: Path) -> int:
    """Particles of the scene's rough base: from its cache file, else at random close packing."""

    if base_file.exists():
        try:
            return len(load_base(base_file)["positions"])
        except (OSError, ValueError, KeyError):
            pass
    box = scene["box"]
    return expected_slab_particles(box["length_x"], box["length_z"], scene["base_thickness"])


def job_budget(config: dict, n_base: int, measured: dict,
               expectation: bracket_cost.Expectation | None = None) -> JobEstimate:
    """Steps by phase of one DEM case (its :func:`analysis.campaign.config.case_config`);
    ``expectation``: its expected equilibration, where known from cases like it."""

    case = chute_case(config)
    dt = case.timestep
    p = case.protocol
    plan = production_plan(case, dt)
    tail = plan["max_lag"] * plan["sample_steps"]
    n_flow = flowing_particle_count(case)
    if case.study == "tracer":
        spinup = eq_max = eq_expected = 0
        production = plan["n_blocks"] * plan["block_steps"] + tail
        production_max = production
        expected_from = "exact (no equilibration)"
    else:
        spinup = int(round(p.spinup_time / dt))
        seg, _ = segment_steps(p, dt)
        first_test, max_segments = equilibration_segments(p)
        eq_max = max_segments * seg
        eq_min = max(first_test, p.steady_window) * seg
        times = measured.get("equilibration_time") or []
        if expectation is not None:
            eq_expected = min(eq_max, max(eq_min, int(round(expectation.time / dt))))
            expected_from = expectation.source
        elif times:
            eq_expected = min(eq_max, max(eq_min, int(round(statistics.median(times) / dt))))
            expected_from = f"median equilibration of {len(times)} finished {case.study} case(s)"
        else:
            eq_expected, expected_from = eq_max, "upper bound (no earlier run)"
        production_max = plan["max_blocks"] * plan["block_steps"] + tail
        production = plan["n_blocks"] * plan["block_steps"] + tail
        if plan["max_blocks"] > plan["n_blocks"] and measured.get("production_time"):
            production = min(production_max, int(round(
                statistics.median(measured["production_time"]) / dt)) + tail)

    after = f"base/{CaseSpec(**config['case']).base_case}" if case.study == "tracer" else None
    processes = 2 if config.get("certification") == "bracket" else 1
    return JobEstimate(case.study, config["name"], n_base + n_flow, spinup, eq_max,
                       eq_expected, production_max, production, after=after,
                       expected_from=expected_from, processes=processes)


def schedule(durations: dict[str, float], after: dict[str, str | None], cores: int,
             start: float = 0.0, processes: dict[str, int] | None = None) -> float:
    """Finish time of jobs run longest first on ``cores`` slots, each after its prerequisite
    (a prerequisite that is not pending counts as done); a job of ``processes[k]`` > 1
    takes that many slots at once."""
    slots = [start] * max(1, cores)
    finish: dict[str, float] = {}
    pending = sorted(durations, key=lambda k: -durations[k])
    while pending:
        ready = [k for k in pending if after.get(k) not in durations or after[k] in finish]
        job = ready[0]
        pending.remove(job)
        width = min(len(slots), (processes or {}).get(job, 1))
        chosen = sorted(range(len(slots)), key=lambda i: slots[i])[:width]
        begin = max(max(slots[i] for i in chosen), finish.get(after.get(job), start))
        finish[job] = begin + durations[job]
        for i in chosen:
            slots[i] = finish[job]
    return max(slots)


def estimate(config: dict, scene_name: str, cores: int, results_root: Path = Path("results"),
             pending: set[str] | None = None, calib: dict | None = None,
             everything: bool = False, published: str | None = None,
             as_configured: bool = False) -> dict:
    """The estimate of a scene: a row per pending DEM job and the campaign totals.

    ``pending``: names ``study/case`` of the DEM jobs that will run (from Snakemake's
    DAG); by default the cases without a ``fields.nc``, and those named in
    ``rerun_published`` whose fields are still the adopted copy (all of them with
    ``everything``).
    ``published``: the folder the scene was published to (its finished cases' times count
    as measured); ``as_configured``: every case as the scene configures it now, the
    adopted ones too (the price of running the whole scene afresh with today's protocol).
    """

    name, scene = get_scene(config, scene_name)
    results = Path(results_root) / name
    calib = calib or calibration()
    box = scene["box"]
    base_file = Path("resources/base") / (
        f"base_Lx{fmt(box['length_x'])}_Lz{fmt(box['length_z'])}"
        f"_t{fmt(scene['base_thickness'])}_seed{scene['seed']}.npz")
    n_base = base_particle_count(scene, base_file)
    factor, n_measured = throughput_correction(results_root, calib)
    fixed, per_atom = cost_line(calib)
    calib = {**calib, "seconds_per_step": fixed * factor,
             "seconds_per_atom_step": per_atom * factor,
             "runs": [{**r, "seconds": r["seconds"] * factor} for r in calib["runs"]]}
    jobs = []
    if as_configured:
        configs, adopted, everything = case_configs(scene), {}, True
    else:
        configs, adopted = effective_case_configs(scene)  # adopted: copied, not run
    folders = bracket_cost.search_folders(scene, results)
    rates = None
    for study, cases in configs.items():
        measured = finished_equilibration(results, study)
        if published is not None:
            for key, values in finished_equilibration(
                    bracket_cost.repository_path(published), study).items():
                measured[key] = measured[key] + values
        for case_name, case in cases.items():
            key = f"{study}/{case_name}"
            if pending is not None:
                if key not in pending:
                    continue
            elif not everything and (case_name in adopted.get(study, {}) or (
                    (results / study / case_name / "fields.nc").exists()
                    and not runs_again(scene, study, case_name, results))):
                continue
            expectation = None
            if case.get("certification") == "bracket":
                rates = bracket_cost.bulk_shear_rates() if rates is None else rates
                expectation = bracket_cost.expected_equilibration(case, folders, rates)
            job = job_budget(case, n_base, measured, expectation)
            job.wall_max = calib["job_startup_seconds"] + seconds_for(calib, job.atoms, job.steps_max)
            job.wall_expected = calib["job_startup_seconds"] + seconds_for(
                calib, job.atoms, job.steps_expected)
            if scene["mpi_ranks"] > 1:
                job.notes.append(f"{scene['mpi_ranks']} MPI ranks: estimated as 1 rank")
            jobs.append(job)
    stability_seconds = 0.0
    wants_stability = (("stability" in pending) if pending is not None else
                       everything or not (results / "stability" / "stability.nc").exists())
    if scene.get("stability") and wants_stability:

        settings = scene["stability"]
        work = study_work(settings["normal_stiffness"], settings["timestep_fraction"],
                          box["length_x"], n_base, settings.get("gas"), settings.get("chute"))
        stability_seconds = calib["job_startup_seconds"] + sum(
            seconds_for(calib, atoms, steps) for atoms, steps in work)
    base_seconds = 0.0
    if not base_file.exists() and (jobs or stability_seconds or everything):
        pile_atoms, pile_steps = pile_work(box["length_x"], box["length_z"])
        base_seconds = (calib["job_startup_seconds"]
                        + calib["pile_seconds_per_atom_step"] * pile_atoms * pile_steps)
    n_analysis = analysis_job_count(scene) if jobs else 0
    analysis_seconds = n_analysis * calib["analysis_job_seconds"]
    keys = [f"{j.study}/{j.case}" for j in jobs]
    after = {k: j.after for k, j in zip(keys, jobs)}
    totals = {}
    for kind in ("max", "expected"):
        durations = {k: getattr(j, f"wall_{kind}") for k, j in zip(keys, jobs)}
        if stability_seconds:
            durations["stability"] = stability_seconds
        dem_end = schedule(durations, after, cores, start=base_seconds,
                           processes={k: j.processes for k, j in zip(keys, jobs)})
        totals[kind] = dem_end + analysis_seconds / max(1, min(cores, 2))
    return {"scene": name, "cores": cores, "jobs": jobs, "base_packing_seconds": base_seconds,
            "stability_seconds": stability_seconds,
            "analysis_jobs": n_analysis, "analysis_seconds": analysis_seconds,
            "total_seconds_max": totals["max"], "total_seconds_expected": totals["expected"],
            "core_seconds_max": (sum(j.wall_max * j.processes for j in jobs) + base_seconds
                                 + stability_seconds + analysis_seconds),
            "calibration": calib, "throughput_correction": factor,
            "corrected_from_cases": n_measured}


#: the scenes whose reports make the paper's figure set (figs 3-18, tables 2-4), in the order
#: they run (the mixtures take c(φ) and the rheology from the reference scene's fits), with
#: the folders they are published to
FIGURE_SET = (("reference", "reference"), ("reference_mixtures", "reference_mixtures"))


def figure_set_estimate(config: dict, cores: list[int], calib: dict | None = None) -> dict:
    """The price of the paper's figure set run afresh with today's protocol: every case of
    the :data:`FIGURE_SET` scenes as configured, each scene after the one before it, on
    each number of ``cores``; {"scenes": {scene: {cores: estimate}}, "totals": {cores:
    (expected, at most) seconds}}."""
    calib = calib or calibration()
    scenes, totals = {}, {}
    for n in cores:
        expected = most = 0.0
        for scene, folder in FIGURE_SET:
            result = estimate(config, scene, n, calib=calib, published=folder,
                              as_configured=True)
            scenes.setdefault(scene, {})[n] = result
            expected += result["total_seconds_expected"]
            most += result["total_seconds_max"]
        totals[n] = (expected, most)
    return {"scenes": scenes, "totals": totals}


def format_figure_set(result: dict) -> str:
    """The figure set's price as a table: scene by scene, then the total, per core count."""
    cores = list(result["totals"])
    header = f"  {'scene':22s} {'DEM jobs':>8s} " + " ".join(
        f"{f'{n} cores: expected / at most':>32s}" for n in cores)
    lines = ["Price of the paper's figure set (every case as configured, today's protocol; "
             "the scenes one after the other):", header, "  " + "-" * (len(header) - 2)]
    for scene, by_cores in result["scenes"].items():
        first = by_cores[cores[0]]
        lines.append(f"  {scene:22s} {len(first['jobs']):8d} " + " ".join(
            f"{_duration(by_cores[n]['total_seconds_expected']) + ' / ' + _duration(by_cores[n]['total_seconds_max']):>32s}"
            for n in cores))
    lines.append(f"  {'total':22s} {'':8s} " + " ".join(
        f"{_duration(result['totals'][n][0]) + ' / ' + _duration(result['totals'][n][1]):>32s}"
        for n in cores))
    for scene, by_cores in result["scenes"].items():
        sources = sorted({j.expected_from for j in by_cores[cores[0]]["jobs"]})
        lines.append(f"  {scene}: expected equilibration from " + "; ".join(sources))
    return "\n".join(lines)


def analysis_job_count(scene: dict) -> int:
    """Jobs after the DEM cases: fits, predictions and figures (as analysis_inputs.smk)."""
    studies = scene["studies"]
    n = 4  # coefficients, error against run time, headline table, error plots
    if "base" in studies:
        n += 2  # buoyancy, base-flow figures
    if "tracer" in studies:
        n += 2  # drag fit and figures
    if "mixture" in studies:

        n += 6 + len(scene_cases(scene)["mixture"])  # b, T_E, check, 2 figure rules + predictions
    if scene.get("stability"):
        n += 1
    return n


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} d"


def format_estimate(result: dict) -> str:
    """The estimate as a table a person reads before launching."""
    calib = result["calibration"]
    lines = [f"Cost estimate of scene '{result['scene']}' on {result['cores']} core(s) "
             f"(per step {calib['seconds_per_step'] * 1e6:.1f} us + "
             f"{calib['seconds_per_atom_step'] * 1e9:.1f} ns x atoms, calibrated on "
             f"{calib['host']} {calib['measured']}"
             + (f", x{result['throughput_correction']:.2f} from {result['corrected_from_cases']} "
                f"finished case(s)" if result["corrected_from_cases"] else "") + "):"]
    jobs = result["jobs"]
    if not jobs:
        lines.append("  no pending DEM job")
    else:
        header = (f"  {'job':34s} {'atoms':>6s} {'spin-up':>9s} {'equil. max':>11s} "
                  f"{'equil. exp':>11s} {'production':>11s} {'wall max':>9s} {'expected':>9s}")
        lines += [header, "  " + "-" * (len(header) - 2)]
        for j in jobs:
            label = j.study + "/" + j.case + (f" (x{j.processes})" if j.processes > 1 else "")
            lines.append(f"  {label:34s} {j.atoms:6d} {j.spinup_steps:9d} "
                         f"{j.equilibration_steps_max:11d} {j.equilibration_steps_expected:11d} "
                         f"{j.production_steps_max:11d} {_duration(j.wall_max):>9s} "
                         f"{_duration(j.wall_expected):>9s}")
        sources = sorted({j.expected_from for j in jobs})
        lines.append("  (steps; expected equilibration: " + "; ".join(sources) + ")")
        for note in sorted({n for j in jobs for n in j.notes}):
            lines.append(f"  note: {note}")
    if result["stability_seconds"]:
        lines.append(f"  stability study: {_duration(result['stability_seconds'])}")
    if result["base_packing_seconds"]:
        lines.append(f"  base packing: {_duration(result['base_packing_seconds'])}")
    lines.append(f"  analysis and report: {result['analysis_jobs']} jobs, "
                 f"{_duration(result['analysis_seconds'])}")
    lines.append(f"  campaign wall time on {result['cores']} core(s): expected "
                 f"{_duration(result['total_seconds_expected'])}, at most "
                 f"{_duration(result['total_seconds_max'])} "
                 f"({_duration(result['core_seconds_max'])} of core time at most)")
    return "\n".join(lines)
