"""The rheology of this DEM, fitted: μ(I), φ(I) and a from the bulk of its base flows (§3.3).

The continuum model of §3.3 (Tripathi & Khakhar 2011b) closes the momentum balance with

    I = γ̇ / sqrt(P / ρ_mix),      ρ_mix = (f m_H + 1 − f) / V             (3.36, 3.35)
    μ(I) = |τ_xy| / P = μ_s + (μ_m − μ_s) / (I_0 / I + 1)                 (3.37, 3.38)
    φ(I) = φ_max − (φ_max − φ_min) I                                       (3.34)
    P = cosθ (1 − a tanθ) W,   −σ_yy = cosθ W                              (3.33)

(W the weight above a height, V = π/6 the particle volume; dimensionless, table 1), with
the parameters of table 2 fitted to other simulations.  This module measures them on this
campaign's own base flows, so that the predictor can run with the rheology of the DEM it
is compared with (:mod:`analysis.continuum`, ``rheology_file``).

Measurement.  For each flow and each production block the fields of that block alone
(:func:`analysis.fields.profiles.rebuild_fields`) give, bin by bin, μ = |τ_xy|/P,
I = γ̇ sqrt(ρ_mix/P), φ and a = (1 − P/(−σ_yy)) / tanθ (the ratio of eqs 3.32–3.33; the
weight cancels); their means over the bulk bins (``exclusion`` from the base and from the
free surface, :mod:`analysis.fields.bulk_region`) are the block's values.  A flow is one
point: the mean of its blocks and the block standard error.  Bulk I is nearly uniform in a
steady flow on an incline (μ is fixed by θ, eq. 3.40), so each inclination gives one point.

Fits.  φ(I) is a weighted straight line with effective variance (σ_φ² + slope² σ_I²,
:func:`analysis.fits.regression.fit_line`); μ(I) a weighted non-linear least-squares fit
with effective variance σ_μ² + (dμ/dI)² σ_I², iterated; a a weighted mean (and a line in θ,
to show whether it depends on θ).

Errors.  A grouped delete-one-block jackknife (block j of every flow left out, every
point's mean and error recomputed, everything refitted; as for b and c,
:mod:`analysis.fits.resampling`) gives each parameter's error and their covariance.  μ_m and
I_0 are nearly degenerate over a narrow range of I: their correlation is reported.

One law for every flow?  The fit's χ² against the per-flow errors, and its p-value from a
parametric bootstrap: synthetic blocks drawn about the fitted law with each flow's own block
scatter, their means and errors recomputed and refitted (so the p-value counts that block
errors from few blocks are themselves noisy, and that parameters were fitted).  The verdict
``one_law`` holds when p ≥ :data:`ONE_LAW_P`; on data that do follow one law it is wrong
(rejects) in that fraction of cases, which tests/test_rheology_fit.py measures.

Check points (other heights, the mixtures) are not fitted: each gets its residual from the
fitted law in units of its own error and the law's (the jackknife covariance propagated).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.continuum._rheology import (
    FIT_FILE_VERSION,
    PARTICLE_VOLUME,
    TABLE2,
    Rheology,
    read_rheology_file,
)
from analysis.fields.bulk_region import bulk_mask
from analysis.fields.finished_cases import is_steady, steady_state_status
from analysis.fields.profiles import rebuild_fields
from analysis.fits.regression import fit_line, fit_proportional

#: the observables of a flow point, in the order of :data:`OBSERVABLE_NAMES`
OBSERVABLES = ("inertial_number", "friction_coefficient", "packing_fraction",
               "stress_anisotropy")
#: the fitted parameters, named as :class:`analysis.continuum.Rheology` names them
FRICTION_PARAMETERS = ("mu_s", "mu_m", "I0")
PACKING_PARAMETERS = ("phi_max", "phi_min")
PARAMETERS = FRICTION_PARAMETERS + PACKING_PARAMETERS + ("a",)
#: the scene's analysis settings this fit reads (the rule's params)
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio", "rheology_theta_max")
#: the fewest flows a fit takes (three parameters of μ(I) and one degree of freedom)
MIN_FLOWS = 4
#: p-value below which the flows are said not to follow one law
ONE_LAW_P = 0.05
#: synthetic data sets of the parametric bootstrap
BOOTSTRAP_DRAWS = 400


class RheologyFitError(ValueError):
    """Too few or unusable flows for the fit."""


__all__ = ["FlowPoint", "RheologyFit", "RheologyFitError", "check_points", "fit_rheology",
           "flow_point", "friction_law", "law_band", "packing_law", "read_rheology_file", "write_fit_file"]


@dataclass
class FlowPoint:
    """One flow's bulk values per production block (arrays of shape (n_blocks,))."""

    case: str
    theta_deg: float
    height: float
    mass_ratio: float
    heavy_fraction: float
    blocks: dict = field(default_factory=dict)

    @property
    def n_blocks(self) -> int:
        return len(next(iter(self.blocks.values())))

    def mean(self, name: str, keep=None) -> float:
        values = self.blocks[name] if keep is None else self.blocks[name][keep]
        return float(np.mean(values))

    def stderr(self, name: str, keep=None) -> float:
        values = self.blocks[name] if keep is None else self.blocks[name][keep]
        return float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size > 1 else math.nan

    def summary(self) -> dict:
        row = {"case": self.case, "theta_deg": self.theta_deg, "height": self.height,
               "mass_ratio": self.mass_ratio, "heavy_fraction": self.heavy_fraction,
               "n_blocks": self.n_blocks}
        for name in OBSERVABLES:
            row[name] = self.mean(name)
            row[f"{name}_stderr"] = self.stderr(name)
        return row


def bin_rheology(fields: xr.Dataset, theta_deg: float, mass_ratio: float) -> dict:
    """μ, I, φ and a per bin of one set of fields (eqs 3.33–3.37)."""
    pressure = fields["pressure"].values
    normal_yy = -fields["normal_stress_yy"].values  # compressive > 0
    heavy = np.nan_to_num(fields["heavy_fraction"].values) if mass_ratio != 1.0 else 0.0
    density = (heavy * mass_ratio + 1.0 - heavy) / PARTICLE_VOLUME
    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            "inertial_number": np.abs(fields["shear_rate"].values) * np.sqrt(density / pressure),
            "friction_coefficient": np.abs(fields["shear_stress"].values) / pressure,
            "packing_fraction": fields["packing_fraction"].values,
            "stress_anisotropy": (1.0 - pressure / normal_yy) / math.tan(math.radians(theta_deg)),
        }


def flow_point(ds: xr.Dataset, exclusion: float, surface_ratio: float = 0.5) -> FlowPoint:
    """The bulk values of one flow's fields file per production block."""
    if "block" not in ds.sizes or ds.sizes["block"] < 2:
        raise RheologyFitError(f"{ds.attrs.get('case', '?')}: fewer than two production blocks")
    mask = bulk_mask(ds, exclusion, surface_ratio)
    if not mask.any():
        raise RheologyFitError(f"{ds.attrs.get('case', '?')}: no bulk bins with exclusion "
                               f"{exclusion:g} d")
    theta, mass_ratio = float(ds.attrs["theta_deg"]), float(ds.attrs.get("mass_ratio", 1.0))
    blocks = {name: [] for name in OBSERVABLES}
    for j in range(ds.sizes["block"]):
        per_bin = bin_rheology(rebuild_fields(ds, [j]), theta, mass_ratio)
        for name in OBSERVABLES:
            blocks[name].append(float(np.nanmean(per_bin[name][mask])))
    return FlowPoint(case=str(ds.attrs.get("case", "")), theta_deg=theta,
                     height=float(ds.attrs.get("layer_height_nominal", math.nan)),
                     mass_ratio=mass_ratio,
                     heavy_fraction=float(ds.attrs.get("heavy_fraction_total", 0.0)),
                     blocks={k: np.asarray(v) for k, v in blocks.items()})


# -- the laws ---------------------------------------------------------------------------------


def friction_law(inertial_number, mu_s, mu_m, I0):
    """μ(I) of eq. 3.38."""
    inertial_number = np.asarray(inertial_number, dtype=float)
    return mu_s + (mu_m - mu_s) / (I0 / inertial_number + 1.0)


def friction_law_slope(inertial_number, mu_s, mu_m, I0):
    """dμ/dI of eq. 3.38."""
    inertial_number = np.asarray(inertial_number, dtype=float)
    return (mu_m - mu_s) * I0 / (I0 + inertial_number) ** 2


def packing_law(inertial_number, phi_max, phi_min):
    """φ(I) of eq. 3.34."""
    return phi_max - (phi_max - phi_min) * np.asarray(inertial_number, dtype=float)


def _friction_jacobian(inertial, mu_s, mu_m, I0):
    """∂μ/∂(μ_s, μ_m, I_0) of eq. 3.38, shape (n, 3)."""
    share = 1.0 / (I0 / inertial + 1.0)
    return np.stack([1.0 - share, share, -(mu_m - mu_s) * inertial / (I0 + inertial) ** 2],
                    axis=-1)


def _levenberg_marquardt(inertial, mu, sigma, p, iterations: int = 200):
    """Weighted least squares of eq. 3.38 by Levenberg–Marquardt (I_0 kept > 0)."""
    def cost(q):
        return float(np.sum(((friction_law(inertial, *q) - mu) / sigma) ** 2))

    damping, current = 1e-3, cost(p)
    for _ in range(iterations):
        jac = _friction_jacobian(inertial, *p) / sigma[:, None]
        residual = (friction_law(inertial, *p) - mu) / sigma
        normal, gradient = jac.T @ jac, jac.T @ residual
        while True:
            step = np.linalg.solve(normal + damping * np.diag(np.diag(normal)), -gradient)
            trial = p + step
            if trial[2] > 0 and (new := cost(trial)) <= current:
                break
            damping *= 10.0
            if damping > 1e12:
                return p
        p, damping = trial, max(damping / 10.0, 1e-12)
        done = current - new <= 1e-14 * max(current, 1e-300)
        current = new
        if done and np.all(np.abs(step) <= 1e-12 * (np.abs(p) + 1e-12)):
            break
    return p


def fit_friction(inertial, mu, inertial_err, mu_err, start=None, iterations: int = 20):
    """(μ_s, μ_m, I_0), their covariance and χ² of the weighted fit of eq. 3.38 with
    effective variance σ_μ² + (dμ/dI σ_I)² (iterated to convergence)."""
    inertial, mu, inertial_err, mu_err = (np.asarray(v, dtype=float)
                                          for v in (inertial, mu, inertial_err, mu_err))
    p = np.array(start if start is not None else (TABLE2.mu_s, TABLE2.mu_m, TABLE2.I0), dtype=float)
    sigma = mu_err.copy()
    for _ in range(iterations):
        new = _levenberg_marquardt(inertial, mu, sigma, p)
        sigma = np.sqrt(mu_err**2 + (friction_law_slope(inertial, *new) * inertial_err) ** 2)
        converged = np.allclose(new, p, rtol=1e-9, atol=0.0)
        p = new
        if converged:
            break
    jac = _friction_jacobian(inertial, *p) / sigma[:, None]
    try:
        covariance = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        covariance = np.full((3, 3), np.nan)
    chi2 = float(np.sum(((friction_law(inertial, *p) - mu) / sigma) ** 2))
    return p, covariance, chi2


def fit_packing(inertial, phi, inertial_err, phi_err):
    """(φ_max, φ_min), their covariance and χ² of the straight line of eq. 3.34."""
    line = fit_line(inertial, phi, phi_err, inertial_err)
    phi_max, slope = line.intercept, line.slope
    cov_line = np.array([[line.intercept_stderr_statistical**2, line.covariance],
                         [line.covariance, line.slope_stderr_statistical**2]])
    # the reported covariance is Birge-inflated; undo it for the statistical one
    inflation = max(line.chi2_reduced, 1.0) if math.isfinite(line.chi2_reduced) else 1.0
    cov_line[0, 1] = cov_line[1, 0] = line.covariance / inflation
    # (φ_max, φ_min) = (intercept, intercept + slope): a linear map of the line's parameters
    transform = np.array([[1.0, 0.0], [1.0, 1.0]])
    covariance = transform @ cov_line @ transform.T
    dof = line.n_points - 2
    chi2 = line.chi2_reduced * dof if dof > 0 else math.nan
    return np.array([phi_max, phi_max + slope]), covariance, float(chi2)


def _fit_points(points: list[FlowPoint], keep=None, start=None) -> dict:
    """Every fit on the flows' block means (``keep``: the blocks used), as one dict."""
    def column(name, err=False):
        return np.array([(p.stderr if err else p.mean)(name, keep) for p in points])

    inertial, inertial_err = column("inertial_number"), column("inertial_number", True)
    friction, friction_cov, friction_chi2 = fit_friction(
        inertial, column("friction_coefficient"), inertial_err, column("friction_coefficient", True), start)
    packing, packing_cov, packing_chi2 = fit_packing(
        inertial, column("packing_fraction"), inertial_err, column("packing_fraction", True))
    anisotropy = column("stress_anisotropy")  # a constant: y = a · 1, weighted
    mean = fit_proportional(np.ones_like(anisotropy), anisotropy, column("stress_anisotropy", True))
    a, a_err = mean.slope, mean.slope_stderr_statistical
    a_chi2 = mean.chi2_reduced * (mean.n_points - 1)
    values = np.concatenate([friction, packing, [a]])
    return {"values": values, "friction_covariance": friction_cov,
            "packing_covariance": packing_cov, "a_stderr": a_err,
            "chi2": {"friction": friction_chi2, "packing": packing_chi2, "a": a_chi2}}


@dataclass
class RheologyFit:
    """The fitted parameters (order :data:`PARAMETERS`), their jackknife covariance, the
    statistical errors of the fits and the one-law tests."""

    points: list
    values: np.ndarray
    covariance: np.ndarray
    stderr_statistical: np.ndarray
    chi2: dict
    dof: dict
    p_value: dict
    n_blocks: int
    exclusion: float
    checks: list = field(default_factory=list)

    @property
    def stderr(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))

    def rheology(self) -> Rheology:
        return Rheology(**dict(zip(PARAMETERS, (float(v) for v in self.values))))

    def one_law(self, law: str) -> bool:
        return bool(self.p_value[law] >= ONE_LAW_P)

    def law_error(self, law: str, inertial_number) -> np.ndarray:
        """1σ of the fitted law at I (jackknife covariance propagated)."""
        return law_band(self.values, self.covariance, law, inertial_number)[1]


def law_band(values, covariance, law: str, inertial_number):
    """(the law, its 1σ) at I for parameters ``values`` in :data:`PARAMETERS` order with
    ``covariance``: μ(I) for ``law`` "friction", φ(I) for "packing"."""
    values, covariance = np.asarray(values, dtype=float), np.asarray(covariance, dtype=float)
    inertial = np.atleast_1d(np.asarray(inertial_number, dtype=float))
    if law == "friction":
        centre = friction_law(inertial, *values[:3])
        gradient, block = _friction_jacobian(inertial, *values[:3]), slice(0, 3)
    else:
        centre = packing_law(inertial, *values[3:5])
        gradient, block = np.stack([1.0 - inertial, inertial], axis=-1), slice(3, 5)
    sub = covariance[block, block]
    return centre, np.sqrt(np.einsum("ni,ij,nj->n", gradient, sub, gradient))


def _jackknife_covariance(replicates: np.ndarray) -> np.ndarray:
    n = replicates.shape[0]
    centred = replicates - replicates.mean(axis=0)
    return (n - 1) / n * centred.T @ centred


def _bootstrap_p_values(points, fitted: dict, draws: int, rng) -> dict:
    """p of each law's χ² under the fitted law, with each flow's block scatter."""
    values = fitted["values"]
    exceed = {"friction": 0, "packing": 0, "a": 0}
    spread = {name: np.array([np.std(p.blocks[name], ddof=1) for p in points])
              for name in OBSERVABLES}
    I_true = np.array([p.mean("inertial_number") for p in points])
    truth = {"inertial_number": I_true,
             "friction_coefficient": friction_law(I_true, *values[:3]),
             "packing_fraction": packing_law(I_true, *values[3:5]),
             "stress_anisotropy": np.full(I_true.size, values[5])}
    n_blocks = points[0].n_blocks
    for _ in range(draws):
        synthetic = [FlowPoint(p.case, p.theta_deg, p.height, p.mass_ratio, p.heavy_fraction,
                               {name: truth[name][i] + spread[name][i] * rng.standard_normal(n_blocks)
                                for name in OBSERVABLES})
                     for i, p in enumerate(points)]
        refit = _fit_points(synthetic, start=values[:3])
        for law in exceed:
            exceed[law] += refit["chi2"][law] >= fitted["chi2"][law]
    return {law: (count + 1) / (draws + 1) for law, count in exceed.items()}


def fit_rheology(points: list[FlowPoint], exclusion: float = math.nan,
                 draws: int = BOOTSTRAP_DRAWS, seed: int = 2013) -> RheologyFit:
    """Fit μ(I), φ(I) and a to ``points`` (at least four flows with the same block count)."""
    points = list(points)
    if len(points) < MIN_FLOWS:
        raise RheologyFitError(f"the rheology fit needs at least {MIN_FLOWS} flows (3 parameters of "
                               f"μ(I) and a χ² test), got {len(points)}")
    counts = {p.n_blocks for p in points}
    if len(counts) != 1 or min(counts) < 3:
        raise RheologyFitError(f"every flow needs the same number (≥ 3) of production blocks "
                               f"for the grouped jackknife, got {sorted(counts)}")
    for p in points:
        bad = [name for name in OBSERVABLES if not np.all(np.isfinite(p.blocks[name]))]
        if bad:
            raise RheologyFitError(f"{p.case}: non-finite bulk {', '.join(bad)} (no flow?)")
    n_blocks = counts.pop()
    full = _fit_points(points)
    replicates = np.array([
        _fit_points(points, keep=np.array([i for i in range(n_blocks) if i != j]),
                    start=full["values"][:3])["values"]
        for j in range(n_blocks)])
    statistical = np.concatenate([np.sqrt(np.diag(full["friction_covariance"])),
                                  np.sqrt(np.diag(full["packing_covariance"])),
                                  [full["a_stderr"]]])
    n = len(points)
    dof = {"friction": n - 3, "packing": n - 2, "a": n - 1}
    p_value = _bootstrap_p_values(points, full, draws, np.random.default_rng(seed))
    return RheologyFit(points=points, values=full["values"],
                       covariance=_jackknife_covariance(replicates),
                       stderr_statistical=statistical, chi2=full["chi2"], dof=dof,
                       p_value=p_value, n_blocks=n_blocks, exclusion=exclusion)


def check_points(fit: RheologyFit, points: list[FlowPoint]) -> list[dict]:
    """Residuals of flows that were not fitted, in units of their error and the law's."""
    rows = []
    for p in points:
        inertial, inertial_err = p.mean("inertial_number"), p.stderr("inertial_number")
        row = p.summary()
        for law, name, model, slope in (
                ("friction", "friction_coefficient", friction_law(inertial, *fit.values[:3]),
                 friction_law_slope(inertial, *fit.values[:3])),
                ("packing", "packing_fraction", packing_law(inertial, *fit.values[3:5]),
                 -(fit.values[3] - fit.values[4]))):
            error = math.sqrt(p.stderr(name) ** 2 + (slope * inertial_err) ** 2
                              + float(fit.law_error(law, inertial)[0]) ** 2)
            row[f"{name}_law"] = float(model)
            row[f"{name}_z"] = float((p.mean(name) - model) / error)
        rows.append(row)
    fit.checks = rows
    return rows


# -- the fit file ---------------------------------------------------------------------------


def fit_document(fit: RheologyFit, sources: list[str] | None = None) -> dict:
    """The fit file's content (JSON): parameters with errors against table 2, covariance,
    the one-law tests, the flow points and the check points."""
    table2 = TABLE2
    parameters = {}
    for i, name in enumerate(PARAMETERS):
        paper = float(getattr(table2, name))
        value, error = float(fit.values[i]), float(fit.stderr[i])
        parameters[name] = {"value": value, "stderr": error,
                            "stderr_statistical": float(fit.stderr_statistical[i]),
                            "table2": paper,
                            "z_against_table2": (value - paper) / error if error > 0 else None}
    std = fit.stderr
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = fit.covariance / np.outer(std, std)
    tests = {law: {"chi2": fit.chi2[law], "dof": fit.dof[law], "p_value": fit.p_value[law],
                   "one_law": fit.one_law(law)} for law in fit.chi2}
    return {
        "fit_file_version": FIT_FILE_VERSION,
        "kind": "rheology",
        "description": "mu(I) (eq. 3.38), phi(I) (eq. 3.34) and a (eq. 3.33) fitted to the "
                       "bulk of this campaign's base flows (analysis.fits.rheology)",
        "parameters": parameters,
        "parameter_order": list(PARAMETERS),
        "covariance": fit.covariance.tolist(),
        "correlation": np.where(np.isfinite(correlation), correlation, 0.0).tolist(),
        "error_method": f"grouped delete-one-block jackknife over {fit.n_blocks} blocks",
        "one_law_tests": tests,
        "one_law_p_threshold": ONE_LAW_P,
        "bulk_exclusion": fit.exclusion,
        "flows": [p.summary() for p in fit.points],
        "checks": fit.checks,
        "excluded_flows": [],
        "sources": list(sources or []),
    }


def write_fit_file(document: dict, path) -> dict:
    """Write a fit document (:func:`fit_document`) atomically."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(document, indent=2, allow_nan=True) + "\n")
    tmp.replace(path)
    return document


def fit_rheology_files(fields_files, out, *, exclusion: float, check_files=(),
                       surface_ratio: float = 0.5, theta_max: float = math.inf,
                       draws: int = BOOTSTRAP_DRAWS) -> dict:
    """Fit the flows of ``fields_files`` up to ``theta_max`` degrees, compare the steeper
    ones and the flows of ``check_files`` with the laws, write the fit file ``out`` and
    return its content (the Snakemake rule and the CLI)."""
    datasets = {str(f): xr.load_dataset(f) for f in fields_files}
    # a flow that did not reach a steady state has no rheology to give: left out, and listed
    excluded = [{"case": ds.attrs.get("case", path), "status": steady_state_status(ds)}
                for path, ds in datasets.items() if not is_steady(ds)]
    steady = [ds for ds in datasets.values() if is_steady(ds)]
    steeper = [ds for ds in steady if float(ds.attrs["theta_deg"]) > theta_max]
    points = [flow_point(ds, exclusion, surface_ratio) for ds in steady
              if float(ds.attrs["theta_deg"]) <= theta_max]
    points.sort(key=lambda p: (p.height, p.theta_deg))
    fit = fit_rheology(points, exclusion, draws=draws)
    checks = steeper + [xr.load_dataset(f) for f in check_files]
    check_points(fit, [flow_point(ds, exclusion, surface_ratio) for ds in checks if is_steady(ds)])
    document = fit_document(fit, sources=[str(f) for f in fields_files]
                            + [f"check: {f}" for f in check_files])
    document["excluded_flows"] = excluded
    document["theta_max"] = float(theta_max) if math.isfinite(theta_max) else None
    return write_fit_file(document, out)


def main(argv=None) -> int:
    """``python -m analysis.fits.rheology FIELDS... --out rheology.json``"""
    parser = argparse.ArgumentParser(prog="python -m analysis.fits.rheology",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="+", help="fields.nc of the base flows to fit")
    parser.add_argument("--out", required=True, help="the fit file to write (JSON)")
    parser.add_argument("--exclusion", type=float, required=True,
                        help="bulk exclusion from the base and the free surface, d")
    parser.add_argument("--check", nargs="*", default=[],
                        help="fields.nc of flows to compare with the law, not fitted")
    parser.add_argument("--theta-max", type=float, default=math.inf,
                        help="fit the flows up to this inclination (degrees), compare the rest")
    args = parser.parse_args(argv)
    document = fit_rheology_files(args.fields, args.out, exclusion=args.exclusion,
                                  check_files=args.check, theta_max=args.theta_max)
    for name, entry in document["parameters"].items():
        print(f"{name:8s} {entry['value']:.4f} ± {entry['stderr']:.4f}  (table 2 {entry['table2']:.4f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
