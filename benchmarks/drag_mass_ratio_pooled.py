"""Does c depend on the tracer mass? The m_H = 2 tracers of independent scenes pooled
(issue 33, point 3; :mod:`analysis.fits.drag_pooling`).

Run:  .venv/bin/python benchmarks/drag_mass_ratio_pooled.py   (the package installed, as the README sets up)

Reads the ``fits/drag.nc`` of the published scenes ``drag_mass_ratio`` (seed 2013, 192 m_H 2
runs per inclination, its first 48 the reference's), ``drag_mass_ratio_seed2014`` (seed
2014, its own base flows) and ``drag_mass_ratio_seed2015`` / ``_seed2016`` (25° only, 210
m_H 2 runs each, with their own flow's ordering recorded: runs after an onset are out of
their fits, :mod:`analysis.fits.tracer_flow`), pools the tracer cases of each (θ, m_H) over the scenes, and tests
the line through the origin of eq. (3.28) that the m_H = 20 tracers set: the m_H 2 excess
Δ ± σ_Δ, the bend's presence Δ/σ_Δ, and the exclusion of the bend the reference's 48 m_H 2
runs first showed (Δ₀ read from reference/fits/drag.nc, the hypothesis; those runs are part of
the seed-2013 scene, which does not matter for a test of Δ = Δ₀).  Also c of each mass ratio
from its own tracers, and each scene's value beside the pool (the seeds must agree).

Prints a Markdown table and writes benchmarks/output/drag_mass_ratio_pooled.json (and, with
``--out``, that path too).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.fits.drag_pooling import bend_verdict, line_excess, pool, used_points
from analysis.fits.tracer_flow import flow_drift

ROOT = Path(__file__).resolve().parents[1]
SCENES = ["reference/measurements/drag_mass_ratio", "reference/measurements/drag_mass_ratio_seed2014",
          "reference/measurements/drag_mass_ratio_seed2015",
          "reference/measurements/drag_mass_ratio_seed2016"]
HYPOTHESIS = "reference/fits/drag.nc"
LIGHT, HEAVY, HEIGHT = 2.0, 20.0, 10.0
#: height (d) of the velocity whose drift over a tracer case's runs is reported: the bulk's
#: top in an H = 20 layer
DRIFT_HEIGHT = 15.5


def mixture_slopes(path: Path) -> dict:
    """Per m_H, the mixtures' segregation-check slope ratio r = fitted / theory slope (eq.
    3.29) weighted over the cases with their statistical errors only (the c(φ) law's error
    is common to every mixture and cancels in a difference of r), and the c it implies,
    c_used / r, with the c(φ) error of the first case added back (the law is one fit)."""
    ds = xr.open_dataset(path)
    out = {}
    for mass in np.unique(ds["mass_ratio"].values):
        pick = ds["mass_ratio"].values == mass
        r = ds["slope_ratio"].values[pick]
        e = ds["slope_ratio_stderr"].values[pick]
        w = 1.0 / e**2
        mean = float(np.sum(w * r) / w.sum())
        stderr = float(1.0 / math.sqrt(w.sum()))
        used = float(np.sum(w * ds["drag_coefficient_used"].values[pick]) / w.sum())
        drag_part = float(np.max(ds["slope_ratio_drag_stderr"].values[pick] / r))  # relative
        c = used / mean
        statuses = ds["steady_state_status"].values[pick]
        out[float(mass)] = {
            "cases": [str(v) for v in ds["case"].values[pick]],
            "certified": int(np.sum(statuses == "steady")), "ratio": mean, "ratio_stderr": stderr,
            "chi2": float(np.sum(w * (r - mean) ** 2)), "dof": int(pick.sum() - 1),
            "c": c, "c_stderr": c * math.hypot(stderr / mean, drag_part)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", nargs="+", default=SCENES,
                        help="published scene folders whose fits/drag.nc are pooled")
    parser.add_argument("--hypothesis", default=HYPOTHESIS,
                        help="fits/drag.nc whose m_H 2 excess is the bend to confirm or exclude")
    parser.add_argument("--mixtures", default="reference_mixtures/fits/segregation_check.nc",
                        help="the mixtures' segregation check (c implied per m_H)")
    parser.add_argument("--exclude", nargs="*", default=[],
                        help="SCENE/CASE tracer cases left out of the pool (say why)")
    parser.add_argument("--results", nargs="*", default=[],
                        help="results folders of the scenes (results/<scene>) whose tracer "
                             "cases' own flow is checked for drift (flow_drift)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args()

    excluded = set(args.exclude)
    by_key: dict[tuple, list[dict]] = {}
    for scene in args.scenes:
        drag = xr.open_dataset(ROOT / scene / "fits" / "drag.nc")
        for p in used_points(drag):
            p["scene"] = Path(scene).name
            if f"{p['scene']}/{p['case']}" in excluded:
                continue
            by_key.setdefault((p["theta_deg"], p["mass_ratio"], p["tracer_height"]), []).append(p)
    drifts = {}
    for results in args.results:  # the tracer cases' own fields (not published: too large)
        for path in sorted(Path(results).glob("tracer/*/fields.nc")):
            drifts[f"{Path(results).name}/{path.parent.name}"] = flow_drift(
                xr.open_dataset(path), DRIFT_HEIGHT)
    if drifts:
        print("| tracer case | v_x at y = 15.5 d per tenth of its runs | largest departure from the first tenth |")
        print("|---|---|---|")
        for name, d in drifts.items():
            print(f"| {name} | {', '.join(f'{v:.2f}' for v in d['part_means'])} "
                  f"| {100 * d['largest_departure']:+.0f} % (tenth {d['at_part'] + 1}) |")
        print()
    hypothesis = {(p["theta_deg"], p["mass_ratio"], p["tracer_height"]): p
                  for p in used_points(xr.open_dataset(ROOT / args.hypothesis))}

    rows = []
    for theta in sorted({k[0] for k in by_key}):
        light_key, heavy_key = (theta, LIGHT, HEIGHT), (theta, HEAVY, HEIGHT)
        if light_key not in by_key or heavy_key not in by_key:
            continue
        light, heavy = pool(by_key[light_key]), pool(by_key[heavy_key])
        result = line_excess(light, heavy)
        first = None
        if light_key in hypothesis and heavy_key in hypothesis:
            first = line_excess(hypothesis[light_key], hypothesis[heavy_key])
        verdict = bend_verdict(result["excess"], result["excess_stderr"],
                               first["excess"] if first else float("nan"))
        per_scene = {p["scene"]: {"n_runs": p["n_runs"], "eta_v": p["eta_v"],
                                  "eta_v_stderr": p["eta_v_stderr"],
                                  "flow_ordering_status": p["flow_ordering_status"],
                                  "runs_after_ordering": p["runs_after_ordering"]}
                     for p in by_key[light_key]}
        rows.append({"theta_deg": theta, "light": light, "heavy": heavy, **result,
                     "first_sample": first, **verdict, "light_per_scene": per_scene})

    print("| θ | m_H 2 runs (per scene) | η v, m_H 2 | χ² between seeds | line from m_H 20 (runs) "
          "| excess Δ | bend present | first sample's Δ₀ (runs) | Δ₀ excluded | verdict "
          "| c, m_H 2 | c, m_H 20 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        split = " + ".join(str(v["n_runs"]) for v in r["light_per_scene"].values())
        first = r["first_sample"]
        first_text = (f"{first['excess']:.3f} ({hypothesis[(r['theta_deg'], LIGHT, HEIGHT)]['n_runs']})"
                      if first else "—")
        print(f"| {r['theta_deg']:g}° | {r['light']['n_runs']} ({split}) "
              f"| {r['light']['eta_v']:.3f} ± {r['light']['eta_v_stderr']:.3f} "
              f"| {r['light']['chi2']:.2f} ({r['light']['dof']} dof) "
              f"| {r['line']:.3f} ± {r['line_stderr']:.3f} ({r['heavy']['n_runs']}) "
              f"| {r['excess']:.3f} ± {r['excess_stderr']:.3f} | {r['present_sigma']:.1f}σ "
              f"| {first_text} | {r['excluded_sigma']:.1f}σ | {r['verdict']} "
              f"| {r['c_light']:.2f} ± {r['c_light_stderr']:.2f} "
              f"| {r['c_heavy']:.2f} ± {r['c_heavy_stderr']:.2f} |")
    print()
    print("| θ | scene | m_H 2 runs used | η v | own flow while recorded | runs after an ordering onset |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        for scene, v in r["light_per_scene"].items():
            print(f"| {r['theta_deg']:g}° | {scene} | {v['n_runs']} | {v['eta_v']:.3f} ± "
                  f"{v['eta_v_stderr']:.3f} | {v['flow_ordering_status']} | {v['runs_after_ordering']} |")
    by_mass = mixture_slopes(ROOT / args.mixtures)
    print()
    print("| mixtures, m_H | cases (certified) | slope ratio r, weighted (statistical error) "
          "| χ² (dof) | c = c_used / r | difference from m_H 3 |")
    print("|---|---|---|---|---|---|")
    reference = by_mass.get(3.0)
    for mass, m in sorted(by_mass.items()):
        difference = ("—" if reference is None or mass == 3.0 else
                      f"{m['ratio'] - reference['ratio']:+.3f} ± "
                      f"{math.hypot(m['ratio_stderr'], reference['ratio_stderr']):.3f} "
                      f"({(m['ratio'] - reference['ratio']) / math.hypot(m['ratio_stderr'], reference['ratio_stderr']):+.1f}σ)")
        print(f"| {mass:g} | {', '.join(m['cases'])} ({m['certified']}) "
              f"| {m['ratio']:.3f} ± {m['ratio_stderr']:.3f} | {m['chi2']:.1f} ({m['dof']}) "
              f"| {m['c']:.2f} ± {m['c_stderr']:.2f} | {difference} |")
    text = json.dumps({"scenes": args.scenes, "hypothesis": args.hypothesis, "rows": rows,
                       "excluded": sorted(excluded), "flow_drift": drifts,
                       "mixtures": {str(k): v for k, v in by_mass.items()}}, indent=1)
    out = ROOT / "benchmarks" / "output" / "drag_mass_ratio_pooled.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
