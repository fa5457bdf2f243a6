"""Benchmark of analysis.continuum: cost and accuracy of the steady predictor and of evolve().

Run:  PYTHONPATH=src python benchmarks/continuum_predictor.py [--quick]

Measures
  * time per steady prediction (default case θ = 25°, m_H = 3, f_T = 0.5, H = 25, 1001
    output points) and over a sweep of cases, and with this DEM's fitted rheology
    (reference/fits/rheology.json) beside table 2's;
  * error against run time of the predictor itself as the quadrature is refined
    (panel width, Gauss points), against a reference at panel width 1/8 with 16 points;
  * the same for a naive table-5 fixed point on a uniform grid (trapezoid integrals, α by
    bisection) and for the paper's literal algorithm (α += 0.1, ε1 = 1e-3, ε2 = 1e-2);
  * evolve() from heavy-on-top to steady state: run time, time to 95 % (and its sensitivity
    to Δt and to the number of cells), long-time limit against predict().
Writes benchmarks/output/continuum_predictor.csv and .png; the last line printed is JSON.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.special import expit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from analysis.continuum import evolve, predict, read_rheology_file  # noqa: E402
from analysis.continuum._predict import PAPER_B, PAPER_C  # noqa: E402
from analysis.continuum._rheology import TABLE2, flow_constants  # noqa: E402

OUT = ROOT / "benchmarks" / "output"
V = math.pi / 6
CASE = dict(theta_deg=25.0, mass_ratio=3.0, heavy_fraction=0.5, height=25.0)


def timed(fn, repeat):
    fn()  # warm-up
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return out, float(np.median(ts)), float(np.min(ts))


# ----- reference implementations of table 5 ---------------------------------------------
def _flow(theta_deg):
    fc = flow_constants(theta_deg, TABLE2)
    return fc, math.radians(theta_deg)


def _table5_profile(y, f, m, fc, th, b, c):
    rho = (f * m + 1 - f) / V
    M = cumulative_trapezoid((fc.packing_fraction * rho)[::-1], -y[::-1], initial=0.0)[::-1]
    k = np.full(y.size, np.inf)
    k[:-1] = (m - 1) * math.cos(th) / (b * c * math.pi * math.sin(th) * M[:-1])
    K = np.empty(y.size)
    K[:-1] = cumulative_trapezoid(k[:-1], y[:-1], initial=0.0)
    K[-1] = np.inf
    return K


def naive_table5(theta_deg, m, fT, H, n, b=PAPER_B, c=PAPER_C, tol=1e-12):
    """Fixed point on f (steps 4-7 of table 5), α by bisection (not Δα steps)."""
    fc, th = _flow(theta_deg)
    y = np.linspace(0, H, n)
    f = np.full(n, fT)
    for _ in range(500):
        K = _table5_profile(y, f, m, fc, th, b, c)
        lo, hi = -60.0, 60.0 + K[-2]
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if np.trapezoid(expit(mid - K), y) / H < fT:
                lo = mid
            else:
                hi = mid
        fn = expit(0.5 * (lo + hi) - K)
        done = np.max(np.abs(fn - f)) < tol
        f = fn
        if done:
            break
    return y, f


def paper_table5(theta_deg, m, fT, H, n=501, b=PAPER_B, c=PAPER_C, d_alpha=0.1, eps1=1e-3, eps2=1e-2):
    """The algorithm of table 5 as published: α = 1, α += Δα until |∫f/H − f_T| < ε2, with
    the inner fixed point on f iterated until max|f_new − f| < ε1."""
    fc, th = _flow(theta_deg)
    y = np.linspace(0, H, n)
    f = np.full(n, fT)
    alpha = 1.0
    outer = inner = 0
    while True:
        while True:
            inner += 1
            K = _table5_profile(y, f, m, fc, th, b, c)
            fn = alpha * np.exp(-K) / (1 + alpha * np.exp(-K))
            change = np.max(np.abs(fn - f))
            f = fn
            if change <= eps1:
                break
        outer += 1
        if abs(np.trapezoid(f, y) / H - fT) <= eps2 or outer > 100000:
            break
        alpha += d_alpha
    return y, f, outer, inner


# ----- benchmark ---------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args(argv)
    rep = 20 if args.quick else 200
    OUT.mkdir(parents=True, exist_ok=True)
    results: dict = {"machine_cpus": os.cpu_count()}
    rows = []

    # 1. time per steady prediction -----------------------------------------------------
    ds, t_med, t_min = timed(lambda: predict(**CASE), rep)
    results["predict_ms"] = round(1e3 * t_med, 3)
    results["predict_ms_min"] = round(1e3 * t_min, 3)
    # the calibrated predictor (issue 33): this DEM's rheology from its fit file, as an
    # object read once and as a path read on every call, in the same run as table 2's
    fit_file = ROOT / "reference" / "fits" / "rheology.json"
    if fit_file.is_file():
        fitted = read_rheology_file(fit_file)
        _, t_fit, _ = timed(lambda: predict(**CASE, rheology=fitted), rep)
        _, t_path, _ = timed(lambda: predict(**CASE, rheology=str(fit_file)), rep)
        results["predict_ms_fitted_rheology"] = round(1e3 * t_fit, 3)
        results["predict_ms_fitted_rheology_path"] = round(1e3 * t_path, 3)
        print(f"predict with the fitted rheology: {1e3 * t_fit:.3f} ms (object), "
              f"{1e3 * t_path:.3f} ms (path) against {1e3 * t_med:.3f} ms (table 2)")
    results["predict_newton_iterations"] = ds.attrs["solver_newton_iterations"]
    results["predict_inventory_error"] = ds.attrs["inventory_error"]
    sweep = {}
    for th, m, fT in [(25, 1.01, 0.5), (25, 20, 0.5), (25, 100, 0.5), (25, 3, 1e-3), (25, 3, 0.999),
                      (20.0, 3, 0.5), (34.5, 3, 0.5), (25, 0.5, 0.5)]:
        d, tm, _ = timed(lambda: predict(th, m, fT, 25.0), max(5, rep // 10))
        sweep[f"theta={th},m={m},fT={fT}"] = {
            "ms": round(1e3 * tm, 3),
            "inventory_error": d.attrs["inventory_error"],
            "newton": d.attrs["solver_newton_iterations"],
        }
    results["predict_ms_cases"] = sweep
    print(f"predict: {results['predict_ms']:.3f} ms median ({results['predict_ms_min']:.3f} min) "
          f"for 1001 points; cases: " + ", ".join(f"{k}: {v['ms']} ms" for k, v in sweep.items()))

    # 2. predictor error against resolution and run time ---------------------------------
    y_out = np.linspace(0, CASE["height"], 1001)
    ref = predict(**CASE, y=y_out, panel_width=0.125, gauss_points=16)
    f_ref, v_ref = ref.heavy_fraction.values, ref.velocity_x.values
    table = []
    for g in (4, 8):
        for pw in (16.0, 8.0, 4.0, 2.0, 1.0, 0.5):
            d, tm, _ = timed(lambda: predict(**CASE, y=y_out, panel_width=pw, gauss_points=g),
                             max(5, rep // 10))
            err_f = float(np.max(np.abs(d.heavy_fraction.values - f_ref)))
            err_v = float(np.max(np.abs(d.velocity_x.values - v_ref)) / v_ref[-1])
            row = dict(method="predict", resolution=pw, gauss_points=g,
                       panels=d.attrs["solver_quadrature_panels"], max_abs_error_f=err_f,
                       rel_error_v=err_v, inventory_error=d.attrs["inventory_error"],
                       time_ms=1e3 * tm)
            table.append(row)
            print(f"  predict panel_width={pw:5g} gauss={g:2d} panels={row['panels']:4d}: "
                  f"|df|={err_f:.2e} |dv|/v={err_v:.2e} in {1e3 * tm:.2f} ms")
    rows += table
    results["error_vs_grid"] = [
        {k: (round(v, 4) if k == "time_ms" else v) for k, v in r.items() if k != "method"} for r in table
    ]

    naive_rows = []
    for n in ((251, 1001, 4001) if args.quick else (251, 1001, 4001, 16001)):
        t0 = time.perf_counter()
        y, f = naive_table5(CASE["theta_deg"], CASE["mass_ratio"], CASE["heavy_fraction"], CASE["height"], n)
        tm = time.perf_counter() - t0
        fx = predict(**CASE, y=y).heavy_fraction.values
        err = float(np.max(np.abs(f - fx)))
        naive_rows.append(dict(method="naive_table5_bisection", resolution=n, gauss_points=0, panels=0,
                               max_abs_error_f=err, rel_error_v=math.nan, inventory_error=math.nan,
                               time_ms=1e3 * tm))
        print(f"  naive table 5 (fixed point + bisection), {n} points: |df|={err:.2e} in {1e3 * tm:.1f} ms")
    rows += naive_rows
    results["naive_table5_error_vs_grid"] = [
        {"n_points": r["resolution"], "max_abs_error_f": r["max_abs_error_f"], "time_ms": round(r["time_ms"], 2)}
        for r in naive_rows
    ]
    t0 = time.perf_counter()
    y, f, outer, inner = paper_table5(CASE["theta_deg"], CASE["mass_ratio"], CASE["heavy_fraction"], CASE["height"])
    tm = time.perf_counter() - t0
    err = float(np.max(np.abs(f - predict(**CASE, y=y).heavy_fraction.values)))
    rows.append(dict(method="paper_table5_dalpha0.1", resolution=501, gauss_points=0, panels=0,
                     max_abs_error_f=err, rel_error_v=math.nan, inventory_error=math.nan, time_ms=1e3 * tm))
    results["paper_algorithm"] = {"n_points": 501, "alpha_steps": outer, "inner_iterations": inner,
                                  "max_abs_error_f": err, "time_ms": round(1e3 * tm, 1)}
    print(f"  paper's table 5 (alpha += 0.1, eps 1e-3/1e-2), 501 points: {outer} alpha steps, "
          f"{inner} inner iterations, |df|={err:.2e} in {1e3 * tm:.0f} ms")

    # 3. evolve to steady state -----------------------------------------------------------
    t_end = 15000.0
    t0 = time.perf_counter()
    ev = evolve(**CASE, t_end=t_end, n_output=151)
    results["evolve_s"] = round(time.perf_counter() - t0, 3)
    t95 = float(ev.time_to_95_percent)
    results["evolve_t95"] = t95
    results["evolve_steps"] = ev.attrs["n_steps"]
    results["evolve_dt"] = ev.attrs["dt"]
    results["evolve_n_cells"] = ev.attrs["n_cells"]
    results["evolve_inventory_error"] = ev.attrs["inventory_error"]
    ev_half = evolve(**CASE, t_end=t_end, n_output=2, dt=ev.attrs["dt"] / 2)
    ev_fine = evolve(**CASE, t_end=t_end, n_output=2, n_cells=400)
    results["evolve_t95_dt_half"] = float(ev_half.time_to_95_percent)
    results["evolve_t95_400_cells"] = float(ev_fine.time_to_95_percent)
    long = evolve(**CASE, t_end=2e5, dt=2000.0, n_output=2)
    results["evolve_long_time_max_abs_diff_to_predict"] = long.attrs["final_max_abs_difference_to_predict"]
    t0 = time.perf_counter()
    hp = evolve(25.0, 20.0, 0.5, 25.0, t_end=t_end, n_output=2)
    results["evolve_s_m20"] = round(time.perf_counter() - t0, 3)
    results["evolve_t95_m20"] = float(hp.time_to_95_percent)
    t95_by_m = {}
    for m in (1.5, 2.0, 3.0, 20.0):
        e = evolve(25.0, m, 0.5, 25.0, t_end=60000.0, n_output=2, dt=10.0)
        t95_by_m[str(m)] = round(float(e.time_to_95_percent), 1)
    results["evolve_t95_by_mass_ratio_dt10"] = t95_by_m
    print(f"evolve (theta 25, m_H 3, f_T 0.5, H 25, heavy on top -> t = {t_end:g}): "
          f"{results['evolve_s']:.3f} s, {ev.attrs['n_steps']} steps of dt = {ev.attrs['dt']:.3g}, "
          f"{ev.attrs['n_cells']} cells; t95 = {t95:.1f} (d/g)^0.5 "
          f"(dt/2: {results['evolve_t95_dt_half']:.1f}, 400 cells: {results['evolve_t95_400_cells']:.1f}); "
          f"paper's DEM: ~3000")
    print(f"  long-time limit vs predict: {results['evolve_long_time_max_abs_diff_to_predict']:.2e}; "
          f"m_H = 20: {results['evolve_s_m20']:.3f} s, t95 = {results['evolve_t95_m20']:.1f}; "
          f"t95 by m_H: {t95_by_m}")

    # 4. outputs ---------------------------------------------------------------------------
    csv_path = OUT / "continuum_predictor.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow(r)
    results["csv"] = str(csv_path.relative_to(ROOT))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
        for g, mk in ((4, "s-"), (8, "o-")):
            sel = [r for r in table if r["gauss_points"] == g]
            ax[0].loglog([r["time_ms"] for r in sel], [max(r["max_abs_error_f"], 1e-17) for r in sel], mk,
                         label=f"predict, {g}-pt Gauss, panel width 16 -> 0.5")
        ax[0].loglog([r["time_ms"] for r in naive_rows], [r["max_abs_error_f"] for r in naive_rows], "^-",
                     label="naive table 5 (fixed point + bisection)")
        pr = results["paper_algorithm"]
        ax[0].loglog([pr["time_ms"]], [pr["max_abs_error_f"]], "k*", ms=12, label="paper's table 5 (dalpha = 0.1)")
        ax[0].axhline(1e-6, color="grey", ls=":", lw=1)
        ax[0].set_xlabel("run time [ms]")
        ax[0].set_ylabel("max |f - f_ref|")
        ax[0].set_title("steady predictor: error vs cost")
        ax[0].legend(fontsize=7)
        yy = ds.y.values
        ax[1].plot(ds.heavy_fraction.values, yy, label="f (steady)")
        ax[1].plot(ds.velocity_x.values / ds.velocity_x.values[-1], yy, label="v_x / v_x(H)")
        ax[1].plot(ds.shear_stress.values / ds.shear_stress.values[0], yy, label="tau_xy / tau_xy(0)")
        for t_plot in (0.0, 1000.0, 3000.0):
            j = int(np.argmin(np.abs(ev.time.values - t_plot)))
            ax[1].plot(ev.heavy_fraction.values[j], ev.y.values, "--", lw=1, label=f"f, t = {ev.time.values[j]:.0f}")
        ax[1].set_xlabel("value")
        ax[1].set_ylabel("y [d]")
        ax[1].set_title("theta 25, m_H 3, f_T 0.5, H 25")
        ax[1].legend(fontsize=7)
        E = ev.distance_to_steady.values
        ax[2].semilogy(ev.time.values, E / E[0])
        ax[2].axhline(0.05, color="grey", ls=":")
        ax[2].axvline(t95, color="r", ls="--", label=f"t95 = {t95:.0f}")
        ax[2].axvline(3000, color="k", ls=":", label="DEM ~3000 (paper)")
        ax[2].set_xlabel("t [(d/g)^0.5]")
        ax[2].set_ylabel("E(t)/E(0)")
        ax[2].set_title("evolve from heavy on top")
        ax[2].legend(fontsize=8)
        fig.tight_layout()
        png = OUT / "continuum_predictor.png"
        fig.savefig(png, dpi=110)
        results["png"] = str(png.relative_to(ROOT))
    except ImportError:  # pragma: no cover
        results["png"] = ""
    print(json.dumps(results, default=float))


if __name__ == "__main__":
    main()
