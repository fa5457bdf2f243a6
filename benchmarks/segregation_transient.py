"""The DEM's approach to the segregated state against the time-dependent continuum model.

The paper states only that segregation from heavy-on-top takes ~3000 (d/g)^½ at H = 25; the
model's transport equation (3.21), :func:`analysis.continuum.evolve`, predicts the whole
transient.  This script compares the two for the heavy-on-top runs of
``benchmarks/warm_start.py`` (or any mixture ``fields.nc`` with an equilibration history):

* Δy(t) = ȳ_light − ȳ_heavy of the DEM's equilibration segments (time since the inclination
  was set; the spin-up at 30° before it is not counted) and of ``evolve`` from its sharp
  heavy-on-top start at the same θ, m_H, f_T and the DEM layer's height (its solid height
  over the model's φ, as the predictor comparison does);
* the relaxation time of each: τ of a least-squares fit Δy(t) = Δy_∞ − A e^{−t/τ} (the same
  fit for both), and t_90, the time at which Δy first reaches 90 % of its rise from the
  first to the final value (DEM: over a running mean of three segments);
* their ratios DEM / model, with b and c as given (the paper's 0.041 and 3 by default, or
  a campaign's ``fits/coefficients.json`` with ``--coefficients``).

    python benchmarks/segregation_transient.py benchmarks/output/h10_seed2013/warm_start_heavy_on_top.nc [...]

Writes benchmarks/output/segregation_transient.{csv,png}; prints a table and, as its last
line, a JSON object.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.optimize import curve_fit

from analysis.continuum import evolve, predict

OUTPUT = Path(__file__).resolve().parent / "output"


def model_separation(ds: xr.Dataset) -> np.ndarray:
    """Δy of evolve's profiles f(y, t) (uniform number density in the model)."""
    f = ds["heavy_fraction"].values
    y = ds["y"].values
    heavy = (f * y).sum(axis=1) / f.sum(axis=1)
    light = ((1 - f) * y).sum(axis=1) / (1 - f).sum(axis=1)
    return light - heavy


def approach(t, final, amplitude, tau):
    return final - amplitude * np.exp(-t / tau)


def relaxation_times(t: np.ndarray, separation: np.ndarray, smooth: int = 1) -> dict:
    """τ of the exponential fit and t_90 of the rise (after a running mean of ``smooth``)."""
    guess = (separation[-1], separation[-1] - separation[0], max(t[-1] / 5, 1e-9))
    (final, amplitude, tau), _ = curve_fit(approach, t, separation, p0=guess, maxfev=20000)
    if smooth > 1:
        kernel = np.ones(smooth) / smooth
        smoothed = np.convolve(separation, kernel, mode="valid")
        t_smoothed = np.convolve(t, kernel, mode="valid")
    else:
        smoothed, t_smoothed = separation, t
    start, end = smoothed[0], smoothed[-1]
    reached = np.flatnonzero((smoothed - start) >= 0.9 * (end - start))
    t90 = float(t_smoothed[reached[0]]) if reached.size else float("nan")
    return {"tau": float(tau), "final": float(final), "t90": t90}


def compare(path: Path, b: float, c: float) -> dict:
    with xr.open_dataset(path) as dem:
        dem = dem.load()
    a = dem.attrs
    theta, m_h, f_t = float(a["theta_deg"]), float(a["mass_ratio"]), float(a["heavy_fraction_total"])
    t_dem = dem["equilibration_time_axis"].values
    dy_dem = dem["equilibration_separation"].values
    solid = float((dem["packing_fraction"].fillna(0.0) * a["bin_width"]).sum())
    height = solid / float(predict(theta, m_h, f_t, a["layer_height_nominal"], b=b,
                                   c=c)["packing_fraction"].mean())
    model = evolve(theta, m_h, f_t, height, float(t_dem[-1]), "heavy_on_top", b=b, c=c,
                   times=np.concatenate([[0.0], t_dem]))
    dy_model = model_separation(model)
    dem_times = relaxation_times(t_dem, dy_dem, smooth=3)
    model_times = relaxation_times(model["time"].values, dy_model)
    return {
        "file": str(path), "theta_deg": theta, "mass_ratio": m_h, "heavy_fraction": f_t,
        "height": height, "b": b, "c": c, "seed": int(a.get("seed", -1)),
        "dem_separation_first": float(dy_dem[0]), "dem_separation_final": float(dy_dem[-1]),
        "model_separation_final": float(dy_model[-1]),
        "dem_tau": dem_times["tau"], "model_tau": model_times["tau"],
        "dem_t90": dem_times["t90"], "model_t90": model_times["t90"],
        "tau_ratio_dem_over_model": dem_times["tau"] / model_times["tau"],
        "t90_ratio_dem_over_model": dem_times["t90"] / model_times["t90"],
        "steady_state_time": float(a.get("steady_state_time", float("nan"))),
        "_curves": (t_dem, dy_dem, model["time"].values, dy_model),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fields", nargs="+", type=Path, help="heavy-on-top fields.nc files")
    parser.add_argument("--b", type=float, default=0.041, help="D = b shear rate (paper 0.041)")
    parser.add_argument("--c", type=float, default=3.0, help="Stokes drag coefficient (paper ~3)")
    parser.add_argument("--coefficients", type=Path,
                        help="fits/coefficients.json of a campaign: its b_used (and c) instead")
    parser.add_argument("--output", type=Path, default=OUTPUT)
    args = parser.parse_args(argv)
    b, c, source = args.b, args.c, "given"
    if args.coefficients:
        doc = json.loads(args.coefficients.read_text())
        b, source = float(doc["b_used"]), f"{args.coefficients} ({doc.get('b_source', '')})"
        c = float(doc.get("c_configured", c))
    rows = [compare(p, b, c) for p in args.fields]
    args.output.mkdir(parents=True, exist_ok=True)
    keys = [k for k in rows[0] if not k.startswith("_")]
    with open(args.output / "segregation_transient.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys)
        writer.writeheader()
        writer.writerows([{k: r[k] for k in keys} for r in rows])
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        t_dem, dy_dem, t_model, dy_model = r["_curves"]
        ax.plot(t_dem, dy_dem, "o", ms=3, label=f"DEM seed {r['seed']}")
        ax.plot(t_model, dy_model, "-", label=f"evolve (b={b:g}, c={c:g}), H={r['height']:.2f}")
    ax.set_xlabel(r"$t$ since the inclination was set [$(d/g)^{1/2}$]")
    ax.set_ylabel(r"$\Delta y = \bar y_L - \bar y_H$ [$d$]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.output / "segregation_transient.png", dpi=150)
    for r in rows:
        print(f"{r['file']}: H = {r['height']:.2f}, Δy {r['dem_separation_first']:.2f} → "
              f"{r['dem_separation_final']:.2f} (model → {r['model_separation_final']:.2f}); "
              f"tau DEM {r['dem_tau']:.0f} model {r['model_tau']:.0f} (ratio "
              f"{r['tau_ratio_dem_over_model']:.2f}); t90 DEM {r['dem_t90']:.0f} model "
              f"{r['model_t90']:.0f} (ratio {r['t90_ratio_dem_over_model']:.2f})")
    summary = {"b": b, "c": c, "coefficients": source,
               "tau_ratio": [r["tau_ratio_dem_over_model"] for r in rows],
               "t90_ratio": [r["t90_ratio_dem_over_model"] for r in rows]}
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
