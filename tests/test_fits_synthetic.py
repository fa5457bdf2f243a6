"""Fits of b and c on synthetic data with known coefficients and noise.

Each fit must recover the coefficient within its stated error, and the stated error must be
right: over repeated synthetic draws the 1σ interval covers the true value in ~68 % of the
draws (a little more with the Birge inflation, see analysis.fits.regression).
"""

import math

import numpy as np
import pytest
import xarray as xr

from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.coefficients import coefficients_document
from analysis.fits.diffusivity_fit import diffusivity_fit_dataset
from analysis.fits.drag import DragCoefficientModel, drag_fit_dataset, drag_model_replicates
from analysis.fits.regression import fit_line, fit_proportional
from analysis.fits.resampling import jackknife_stderr
from analysis.report.headline import (
    INSUFFICIENT,
    diffusivity_rows,
    drag_rows,
    not_measured_line,
    split_measured,
)

N_DRAWS = 500
# binomial 1σ of a fraction over 500 draws is 0.021: the windows below are ~3σ wide
COVERAGE_WINDOW = (0.62, 0.80)


def naive_weighted_slope(x, y, sigma):
    """Reference: minimise Σ ((y - s x)/σ)² by linear algebra on the scaled system."""
    a = (x / sigma)[:, None]
    solution, *_ = np.linalg.lstsq(a, y / sigma, rcond=None)
    covariance = np.linalg.inv(a.T @ a)
    return float(solution[0]), float(math.sqrt(covariance[0, 0]))


def test_proportional_fit_matches_naive_reference():
    rng = np.random.default_rng(1)
    x = rng.uniform(0.05, 0.4, 30)
    sigma = rng.uniform(0.0003, 0.001, 30)
    y = 0.041 * x + rng.normal(0, sigma)
    fit = fit_proportional(x, y, sigma)
    slope, stderr = naive_weighted_slope(x, y, sigma)
    assert fit.slope == pytest.approx(slope, rel=1e-12)
    assert fit.slope_stderr_statistical == pytest.approx(stderr, rel=1e-12)


def test_line_fit_matches_naive_reference():
    rng = np.random.default_rng(2)
    x = np.linspace(0.5, 0.58, 7)
    sigma = rng.uniform(0.05, 0.15, 7)
    y = 4.5 - 2.5 * x + rng.normal(0, sigma)
    fit = fit_line(x, y, sigma)
    coefficients, covariance = np.polyfit(x, y, 1, w=1 / sigma, cov="unscaled")
    assert fit.slope == pytest.approx(coefficients[0], rel=1e-10)
    assert fit.intercept == pytest.approx(coefficients[1], rel=1e-10)
    assert fit.slope_stderr_statistical == pytest.approx(math.sqrt(covariance[0, 0]), rel=1e-8)
    assert fit.covariance * 0 == 0


def _draw_b(rng, true_b, n=40, noise_scale=1.0, x_sigma=0.004):
    shear_rate = rng.uniform(0.05, 0.4, n)
    sigma_d = rng.uniform(0.0003, 0.0008, n)
    diffusivity = true_b * shear_rate + rng.normal(0, noise_scale * sigma_d)
    measured_rate = shear_rate + rng.normal(0, x_sigma, n)
    return measured_rate, np.full(n, x_sigma), diffusivity, sigma_d


@pytest.mark.parametrize("noise_scale", [1.0, 3.0])
def test_b_coverage_with_right_and_understated_errors(noise_scale):
    """With right point errors the 1σ interval covers b in ~68-72 % of the draws; with point
    errors three times too small the Birge-inflated error still does, the purely statistical
    one does not."""
    rng = np.random.default_rng(7)
    true_b = 0.041
    covered = covered_statistical = 0
    pulls = []
    for _ in range(N_DRAWS):
        x, xe, y, ye = _draw_b(rng, true_b, noise_scale=noise_scale)
        fit = fit_proportional(x, y, ye, x_err=xe)
        covered += abs(fit.slope - true_b) <= fit.slope_stderr
        covered_statistical += abs(fit.slope - true_b) <= fit.slope_stderr_statistical
        pulls.append((fit.slope - true_b) / fit.slope_stderr)
    coverage = covered / N_DRAWS
    assert COVERAGE_WINDOW[0] <= coverage <= COVERAGE_WINDOW[1], coverage
    assert abs(np.mean(pulls)) < 0.15  # unbiased within the noise of 500 draws
    if noise_scale == 1.0:
        assert COVERAGE_WINDOW[0] <= covered_statistical / N_DRAWS <= 0.76
    else:
        assert covered_statistical / N_DRAWS < 0.45


def test_line_fit_coverage():
    rng = np.random.default_rng(11)
    phi = np.linspace(0.50, 0.58, 8)
    true = (4.5, -2.5)
    covered = 0
    for _ in range(N_DRAWS):
        sigma = rng.uniform(0.05, 0.15, phi.size)
        c = true[0] + true[1] * phi + rng.normal(0, sigma)
        fit = fit_line(phi, c, sigma)
        covered += abs(fit.slope - true[1]) <= fit.slope_stderr
        band = fit.value_stderr(0.55)
        assert np.isfinite(band) and band > 0
    assert COVERAGE_WINDOW[0] <= covered / N_DRAWS <= COVERAGE_WINDOW[1]


# ----------------------------------------------------------------------------- b from fields
def synthetic_fields(b, case, rng, status="steady", height=20.0, mass_ratio=3.0, noise=3e-4,
                     n_blocks=8):
    """A fields-like Dataset: linear velocity, f from 1 to 0, D = b γ̇ + noise in the bulk,
    a wrong D near the base (boundary effect) that the bulk exclusion must remove."""
    y = np.arange(0.5, height + 2.5, 1.0)
    phi = np.where(y < height, 0.56, 0.02)
    rate = np.where(y < height, 0.1 + 0.4 * (1 - y / height), np.nan)
    f = np.clip(1.2 - y / (0.6 * height), 0, 1)
    d_light = b * rate + rng.normal(0, noise, y.size)
    d_heavy = b * rate + rng.normal(0, noise, y.size)
    d_light[y < 2] *= 0.2  # the base confines diffusion: must not enter the fit
    d_heavy[y < 2] *= 0.2
    d_heavy[f == 0] = np.nan
    d_light[f == 1] = np.nan
    err = np.full(y.size, noise)
    ds = xr.Dataset({
        "packing_fraction": ("y", phi), "packing_fraction_stderr": ("y", 0.002 + 0 * y),
        "heavy_fraction": ("y", f), "heavy_fraction_stderr": ("y", 0.01 + 0 * y),
        "shear_rate": ("y", rate), "shear_rate_stderr": ("y", 0.002 + 0 * y),
        "diffusivity_light": ("y", d_light), "diffusivity_light_stderr": ("y", err),
        "diffusivity_heavy": ("y", d_heavy), "diffusivity_heavy_stderr": ("y", err),
    }, coords={"y": y})
    ds.attrs.update(case=case, study="mixture", theta_deg=25.0, mass_ratio=mass_ratio,
                    heavy_fraction_total=0.5, steady_state_status=status, bin_width=1.0)
    return ds


def test_b_fit_from_fields_recovers_b_and_excludes_flagged_and_boundary_bins():
    rng = np.random.default_rng(3)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    cases = [synthetic_fields(0.041, f"case{i}", rng) for i in range(3)]
    jammed = synthetic_fields(0.5, "jammed_case", rng, status="jammed")
    fit = diffusivity_fit_dataset(cases + [jammed], settings)
    b, err = fit.attrs["b"], fit.attrs["b_stderr"]
    assert abs(b - 0.041) < 3 * err, (b, err)
    assert err < 0.002
    assert "jammed_case" not in set(fit["case"].values)
    assert "jammed_case" in fit.attrs["excluded_cases"]
    assert fit["y"].min() >= 3.0 and fit["y"].max() <= 20.0 - 3.0 + 0.5
    # the two species diffuse alike: D_H = k D_L with k = 1
    assert abs(fit.attrs["species_ratio"] - 1.0) < 3 * fit.attrs["species_ratio_stderr"]
    # which mixture supplies the bins holding both species: the three steady cases alike,
    # the jammed one none, and the counts add up to the fit's
    per_case = dict(part.split(": ") for part in fit.attrs["species_ratio_bins_per_case"].split(", "))
    assert sorted(per_case) == ["case0", "case1", "case2"]
    assert sum(int(n) for n in per_case.values()) == fit.attrs["species_ratio_n_points"]
    assert len(set(per_case.values())) == 1


def test_b_fit_fails_when_boundary_bins_are_kept():
    """Without the bulk exclusion the confined near-base bins pull b off: the exclusion matters."""
    rng = np.random.default_rng(3)
    cases = [synthetic_fields(0.041, f"case{i}", rng, noise=1e-5) for i in range(3)]
    kept = diffusivity_fit_dataset(cases, AnalysisSettings(bulk_exclusion=0.0))
    excluded = diffusivity_fit_dataset(cases, AnalysisSettings(bulk_exclusion=3.0))
    assert abs(excluded.attrs["b"] - 0.041) < 3 * excluded.attrs["b_stderr"]
    assert abs(kept.attrs["b"] - 0.041) > 3 * kept.attrs["b_stderr"]


# ----------------------------------------------------------------------------- c from tracers
def base_flow(theta, phi=0.56, height=20.0):
    y = np.arange(0.5, height + 2.5, 1.0)
    ds = xr.Dataset({
        "packing_fraction": ("y", np.where(y < height, phi, 0.02)),
        "viscosity": ("y", np.where(y < height, 5.0 + 1.5 * (height - y), np.nan)),
    }, coords={"y": y})
    ds.attrs.update(case=f"theta{theta:g}_mu0.5", study="base", theta_deg=theta,
                    steady_state_status="steady")
    return ds


def tracer_case(theta, mass_ratio, height, c, base, rng, runs=4, per_run=4, noise=0.1):
    """Tracers obeying (m_H - 1) cosθ = cπ η v with multiplicative velocity noise."""
    n = runs * per_run
    start = height + rng.normal(0, 0.3, n)
    eta = np.interp(start, base["y"].values, base["viscosity"].values)
    v = (mass_ratio - 1) * math.cos(math.radians(theta)) / (c * math.pi * eta)
    v = v * (1 + rng.normal(0, noise, n))
    record = 2.0
    ds = xr.Dataset({
        "block": ("tracer", np.repeat(np.arange(runs), per_run)),
        "initial_height": ("tracer", start + v * record / 2),
        "final_height": ("tracer", start - v * record / 2),
        "sinking_velocity": ("tracer", v),
    })
    ds.attrs.update(case=f"theta{theta:g}_mH{mass_ratio:g}_y{height:g}", theta_deg=theta,
                    mass_ratio=mass_ratio, tracer_height=height)
    return ds


def c_true(phi):
    return 6.0 - 5.0 * phi


def _drag_cases(rng, thetas_phi, runs=4):
    cases = []
    for theta, phi in thetas_phi:
        base = base_flow(theta, phi)
        for m in (2.0, 5.0, 10.0):
            for h in (8.0, 12.0):
                cases.append((tracer_case(theta, m, h, c_true(phi), base, rng, runs=runs), base))
    return cases


def test_c_fit_recovers_c_per_inclination_and_its_trend():
    rng = np.random.default_rng(5)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    inclinations = [(23.0, 0.58), (25.0, 0.56), (27.0, 0.53)]
    drag = drag_fit_dataset(_drag_cases(rng, inclinations, runs=8), settings)
    # jackknife errors over 8 runs have 7 degrees of freedom: |t7| > 4 has probability 0.5 %
    for (theta, phi), c, err in zip(inclinations, drag["c"].values, drag["c_stderr"].values):
        assert abs(c - c_true(phi)) < 4 * err, (theta, c, err)
        assert err < 0.1 * c
    slope, slope_err = drag.attrs["c_of_phi_slope"], drag.attrs["c_of_phi_slope_stderr"]
    intercept = drag.attrs["c_of_phi_intercept"]
    assert abs(slope - (-5.0)) < 4 * slope_err
    assert slope + 2 * slope_err < 0  # c falls with φ, as in the paper
    model = DragCoefficientModel({"c": [{"theta_deg": t, "packing_fraction": p, "c": 1.0}
                                        for t, p in inclinations],
                                  "c_of_phi": {"intercept": intercept, "slope": slope}})
    assert model(0.56) == pytest.approx(intercept + slope * 0.56)
    assert model(0.70) == pytest.approx(intercept + slope * 0.58)  # clipped, no extrapolation
    assert 0.0 < drag.attrs["max_reynolds_number"] < 1.0


def test_c_coverage():
    """The jackknife error of c over 8 runs covers the true c in ~65 % of the draws (Student t
    with 7 degrees of freedom); the fit's own error, weighted by per-case errors from the same
    few runs, is too small."""
    rng = np.random.default_rng(9)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    covered = 0
    n = 150
    for _ in range(n):
        drag = drag_fit_dataset(_drag_cases(rng, [(25.0, 0.56)], runs=8), settings)
        error = abs(drag["c"].values[0] - c_true(0.56))
        covered += error <= drag["c_stderr"].values[0]
    # 150 draws: binomial 1σ 0.039; t7 coverage 0.65
    assert 0.53 <= covered / n <= 0.78, covered / n


def test_tracers_near_the_surface_are_left_out():
    rng = np.random.default_rng(4)
    base = base_flow(25.0)
    inside = tracer_case(25.0, 5.0, 10.0, 3.0, base, rng)
    near_surface = tracer_case(25.0, 5.0, 19.0, 30.0, base, rng)
    drag = drag_fit_dataset([(inside, base), (near_surface, base)], AnalysisSettings(bulk_exclusion=3.0))
    used = dict(zip(drag["tracer_case"].values, drag["used"].values))
    assert used["theta25_mH5_y10"] == 1 and used["theta25_mH5_y19"] == 0
    # the near-surface case (c = 30 there) would pull the fit to c ≈ 5; 16 tracers with 10 %
    # velocity noise fix c to ~2.5 %
    assert abs(drag["c"].values[0] - 3.0) < 0.3


# ----------------------------------------------------------------------------- b jackknife
def block_case(b, case, rng, n_blocks=8, height=16.0):
    """Per-block D and γ̇ of a mixture layer, and a function building its fields from any
    subset of blocks (mean and block standard error, as analysis.fields.profiles does)."""
    from analysis.fields.block_average import block_mean_and_stderr

    y = np.arange(0.5, height + 2.5, 1.0)
    inside = y < height
    rate = np.where(inside, 0.1 + 0.3 * (1 - y / height), np.nan)
    f = np.clip(1.2 - y / (0.6 * height), 0, 1)
    noise = 0.0004 * (1 + y / height)  # noisier towards the surface: weights matter
    blocks_rate = rate + rng.normal(0, 0.01, (n_blocks, y.size))
    blocks_light = b * rate + rng.normal(0, noise, (n_blocks, y.size))
    blocks_heavy = b * rate + rng.normal(0, noise, (n_blocks, y.size))

    def fields(selection):
        sel = list(selection)
        out = {}
        for name, values in (("shear_rate", blocks_rate), ("diffusivity_light", blocks_light),
                             ("diffusivity_heavy", blocks_heavy)):
            mean, err = block_mean_and_stderr(values[sel])
            out[name], out[f"{name}_stderr"] = ("y", mean), ("y", err)
        ds = xr.Dataset({**out, "packing_fraction": ("y", np.where(inside, 0.56, 0.02)),
                         "heavy_fraction": ("y", f)}, coords={"y": y})
        ds["diffusivity_heavy"] = ds["diffusivity_heavy"].where(ds["heavy_fraction"] > 0)
        ds["diffusivity_light"] = ds["diffusivity_light"].where(ds["heavy_fraction"] < 1)
        ds.attrs.update(case=case, study="mixture", theta_deg=25.0, mass_ratio=3.0,
                        heavy_fraction_total=0.5, steady_state_status="steady")
        return ds

    return fields


def test_b_jackknife_coverage():
    """b from four cases of 8 blocks: the delete-one-block jackknife error covers the true b
    in ~65 % of the draws (t with 7 degrees of freedom)."""
    rng = np.random.default_rng(21)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    n_blocks, n = 8, 100
    covered = 0
    for _ in range(n):
        builders = [block_case(0.041, f"case{i}", rng, n_blocks) for i in range(4)]
        full = [build(range(n_blocks)) for build in builders]
        replicates = [[build([k for k in range(n_blocks) if k != j]) for build in builders]
                      for j in range(n_blocks)]
        fit = diffusivity_fit_dataset(full, settings, replicates)
        assert fit.attrs["b_error_method"].startswith("delete-one-block jackknife")
        covered += abs(fit.attrs["b"] - 0.041) <= fit.attrs["b_stderr"]
    # 100 draws: binomial 1σ 0.048
    assert 0.50 <= covered / n <= 0.82, covered / n


# ----------------------------------------------------------------------------- b: the paper's subset
def _case_at(b, case, rng, theta=25.0, mass_ratio=3.0, study="mixture", friction=0.5):
    ds = synthetic_fields(b, case, rng, mass_ratio=mass_ratio, noise=1e-4)
    ds.attrs.update(theta_deg=theta, study=study, friction=friction)
    return ds


def test_headline_b_uses_only_the_papers_fig12_cases_and_no_base_flow_of_other_friction():
    """b on the subset ignores an m_H = 5 and a θ = 22° mixture (both with b = 0.08); the pooled
    b takes them (and the μp = 0.5 base flow); a μp = 1 base flow enters neither."""
    rng = np.random.default_rng(11)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    cases = [_case_at(0.041, "theta25_mH3", rng), _case_at(0.041, "theta25_mH1.5", rng, mass_ratio=1.5),
             _case_at(0.08, "theta25_mH5", rng, mass_ratio=5.0), _case_at(0.08, "theta22_mH3", rng, theta=22.0),
             _case_at(0.08, "theta25_mu0.5", rng, study="base"),
             _case_at(0.3, "theta25_mu1", rng, study="base", friction=1.0)]
    fit = diffusivity_fit_dataset(cases, settings)
    a = fit.attrs
    assert abs(a["b_paper_subset"] - 0.041) < 3 * a["b_paper_subset_stderr"]
    assert a["b_paper_subset_cases"] == "theta25_mH1.5; theta25_mH3"
    assert a["b"] > 0.055  # the pooled fit sees the b = 0.08 cases
    assert "theta25_mu1" not in set(fit["case"].values)
    assert "theta25_mu1 (base flow of friction mu_p = 1" in a["excluded_cases"]
    assert "theta25_mH5 (not one of the fig-12 cases)" in a["paper_subset_excluded_cases"]
    doc = coefficients_document("s", settings, diffusivity=fit)
    assert doc["b_used"] == pytest.approx(a["b_paper_subset"]) and doc["b_used_fit"] == "paper_subset"
    assert doc["b_paper_subset"]["n_points"] == int((fit["in_paper_subset"] == 1).sum())
    # without a fig-12 case the predictor falls back to the pooled b
    pooled_only = coefficients_document("s", settings, diffusivity=diffusivity_fit_dataset(cases[2:], settings))
    assert pooled_only["b_paper_subset"] is None and pooled_only["b_used_fit"] == "pooled"
    rows = diffusivity_rows(diffusivity_fit_dataset(cases[2:], settings))
    assert rows[0]["quantity"].startswith("b of D = b γ̇, pooled") and rows[0]["verdict"] != INSUFFICIENT
    assert rows[1]["verdict"] == INSUFFICIENT and "theta25_mu1" in rows[1]["note"]


def test_b_jackknife_replicates_are_kept_and_give_the_error():
    rng = np.random.default_rng(2)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    n_blocks = 6
    builders = [block_case(0.041, f"case{i}", rng, n_blocks) for i in range(3)]
    full = [build(range(n_blocks)) for build in builders]
    replicates = [[build([k for k in range(n_blocks) if k != j]) for build in builders] for j in range(n_blocks)]
    fit = diffusivity_fit_dataset(full, settings, replicates)
    assert fit["b_replicate"].size == n_blocks
    assert jackknife_stderr(fit["b_replicate"].values) == pytest.approx(fit.attrs["b_stderr"])
    # every case is a fig-12 case (θ = 25°, m_H = 3, f_T = 0.5): the subset is the pool
    np.testing.assert_allclose(fit["b_paper_subset_replicate"].values, fit["b_replicate"].values)
    doc = coefficients_document("s", settings, diffusivity=fit)
    assert doc["b_used_replicates"] == pytest.approx(list(fit["b_paper_subset_replicate"].values))


# ----------------------------------------------------------------------------- c: why it is missing
def test_a_left_out_tracer_case_names_its_reason_in_the_note_the_model_and_the_headline():
    """Tracers that sank in a case whose base flow is not converged: c is missing, and the
    note says which case was left out, why, and how fast its tracers sank."""
    rng = np.random.default_rng(8)
    base = base_flow(25.0)
    base.attrs["steady_state_status"] = "not_converged"
    tracers = tracer_case(25.0, 20.0, 10.0, 3.0, base, rng)
    drag = drag_fit_dataset([(tracers, base)], AnalysisSettings(bulk_exclusion=3.0))
    note = str(drag["note"].values[0])
    assert not np.isfinite(drag["c"].values[0])
    assert "no usable tracer case: theta25_mH20_y10 (base flow not_converged; sank at" in note
    assert "16 tracers" in note and "did not sink" not in note
    doc = coefficients_document("s", AnalysisSettings(), drag=drag)
    assert "theta25_mH20_y10 (base flow not_converged" in doc["c_source"]
    assert "theta25_mH20_y10 (base flow not_converged" in doc["c_model"]
    rows = drag_rows(doc, drag)
    _, left_out = split_measured(rows)
    reasons = {r["quantity"]: r["reason"] for r in left_out}
    c_row = next(q for q in reasons if q.startswith("c at θ = 25°"))
    assert "theta25_mH20_y10 (base flow not_converged" in reasons[c_row]
    assert "theta25_mH20_y10 (base flow not_converged" in not_measured_line(left_out)


def test_a_used_case_that_did_not_sink_is_named_with_its_velocity():
    rng = np.random.default_rng(8)
    base = base_flow(25.0)
    rising = tracer_case(25.0, 5.0, 10.0, -3.0, base, rng)  # negative c: the tracers rise
    drag = drag_fit_dataset([(rising, base)], AnalysisSettings(bulk_exclusion=3.0))
    note = str(drag["note"].values[0])
    assert note.startswith("no positive slope: the 1 used tracer case(s) did not sink on average")
    assert "theta25_mH5_y10 v = -" in note


def test_c_jackknife_replicates_are_kept_and_rebuild_the_drag_models():
    rng = np.random.default_rng(5)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    inclinations = [(23.0, 0.58), (27.0, 0.53)]
    drag = drag_fit_dataset(_drag_cases(rng, inclinations, runs=5), settings)
    assert drag["c_replicate"].shape == (5, 2)
    for i in range(2):
        assert jackknife_stderr(drag["c_replicate"].values[:, i]) == pytest.approx(drag["c_stderr"].values[i])
    assert jackknife_stderr(drag["c_of_phi_slope_replicate"].values) == pytest.approx(
        drag.attrs["c_of_phi_slope_stderr"])
    doc = coefficients_document("s", settings, drag=drag)
    models = drag_model_replicates(doc)
    assert len(models) == 5
    j = 2
    fit = doc["c_of_phi"]
    assert models[j](0.55) == pytest.approx(fit["intercept_replicates"][j] + fit["slope_replicates"][j] * 0.55)
    assert drag_model_replicates(coefficients_document("s", settings)) == []  # configured c: none


def test_a_c_without_an_error_says_which_replicates_gave_none():
    """Two runs, one of whose tracers rise: c from both is finite, the replicate keeping the
    rising run has none, so c has no error and the note says why."""
    rng = np.random.default_rng(3)
    base = base_flow(25.0)
    sinking = tracer_case(25.0, 5.0, 10.0, 3.0, base, rng, runs=2, noise=0.01)
    sinking["sinking_velocity"] = sinking["sinking_velocity"].where(sinking["block"] == 0,
                                                                    -0.2 * sinking["sinking_velocity"])
    drag = drag_fit_dataset([(sinking, base)], AnalysisSettings(bulk_exclusion=3.0))
    assert np.isfinite(drag["c"].values[0]) and not np.isfinite(drag["c_stderr"].values[0])
    assert str(drag["note"].values[0]).startswith("no error estimate: 1 of 2 delete-one-run replicates gave no c")
    _, left_out = split_measured(drag_rows(coefficients_document("s", AnalysisSettings(), drag=drag), drag))
    reason = next(r["reason"] for r in left_out if r["quantity"].startswith("c at θ = 25°"))
    assert "no error estimate: 1 of 2" in reason and reason.endswith("not compared")


# ----------------------------------------------------------------------------- one-sided mixtures
def test_a_one_sided_mixture_gives_a_separate_not_certified_b_never_pooled():
    """A fig-12 mixture that ended steady_one_sided (b = 0.06) stays out of the certified
    fits (subset and pooled, from a b = 0.041 base flow); its own subset b is reported apart,
    with the verdict 'not certified' and, in the note, the one it would have."""
    from analysis.report.headline import NOT_CERTIFIED

    rng = np.random.default_rng(5)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    one_sided = synthetic_fields(0.06, "theta25_mH3_fT0.5", rng, status="steady_one_sided", noise=1e-4)
    base = _case_at(0.041, "theta25_mu0.5", rng, study="base")
    a = diffusivity_fit_dataset([one_sided, base], settings).attrs
    assert a["b"] == pytest.approx(0.041, rel=0.02)  # pooled: the base flow only
    assert not np.isfinite(a["b_paper_subset"])
    assert a["b_paper_subset_one_sided"] == pytest.approx(0.06, rel=0.02)
    assert a["b_paper_subset_one_sided_cases"] == "theta25_mH3_fT0.5"
    rows = diffusivity_rows(diffusivity_fit_dataset([one_sided, base], settings))
    assert rows[0]["key"] == "b/paper_subset" and rows[0]["verdict"] == NOT_CERTIFIED
    assert "would be 'disagree'" in rows[0]["note"] and "steady_one_sided" in rows[0]["note"]
    shown, _ = split_measured(rows)
    assert rows[0] in shown  # shown in the table, not left out
    # a certified subset case takes the row back
    certified = synthetic_fields(0.041, "theta25_mH3_fT0.5", rng, noise=1e-4)
    subset_row = diffusivity_rows(diffusivity_fit_dataset([certified, base], settings))[0]
    assert subset_row["verdict"] == "agree"
    assert "left out" not in subset_row["note"]
    # beside a certified subset case, the one-sided one is named as left out, with its own b
    one_sided_mh2 = synthetic_fields(0.06, "theta25_mH2_fT0.5", rng, status="steady_one_sided", noise=1e-4)
    one_sided_mh2.attrs["mass_ratio"] = 2.0
    both = diffusivity_fit_dataset([certified, one_sided_mh2, base], settings)
    assert both.attrs["b_paper_subset"] == pytest.approx(0.041, rel=0.02)
    row = diffusivity_rows(both)[0]
    assert row["verdict"] == "agree"
    assert "left out: theta25_mH2_fT0.5 (steady_one_sided" in row["note"]
    assert "0.06" in row["note"].split("left out:")[1]


def test_predictor_and_segregation_rows_of_a_one_sided_mixture_are_not_certified():
    from analysis.report.headline import NOT_CERTIFIED, comparison_rows, segregation_rows

    def comparison(status, norm):
        return xr.Dataset({"rms_difference": ("variable", [0.05]), "rms_normalised_difference": ("variable", [norm]),
                           "max_abs_difference": ("variable", [0.1])},
                          coords={"variable": ["heavy_fraction"]},
                          attrs={"case": "theta25_mH3_fT0.5", "steady_state_status": status})

    assert [r["verdict"] for r in comparison_rows([comparison("steady", 1.5), comparison("steady", 3.0)])] == [
        "agree", "disagree"]
    row, = comparison_rows([comparison("steady_one_sided", 3.0)])
    assert row["verdict"] == NOT_CERTIFIED and "would be 'disagree'" in row["note"]
    assert comparison_rows([comparison("not_converged", 1.0)])[0]["verdict"] == INSUFFICIENT
    check = xr.Dataset({"slope_ratio": ("case", [1.1, 0.5]), "slope_ratio_stderr": ("case", [0.1, 0.05]),
                        "n_points": ("case", [8, 8]),
                        "steady_state_status": ("case", ["steady_one_sided", "accelerating"])},
                       coords={"case": ["a", "b"]})
    first, second = segregation_rows(check)
    assert first["verdict"] == NOT_CERTIFIED and "would be 'agree'" in first["note"]
    assert second["verdict"] == INSUFFICIENT and "case accelerating" in second["note"]


def test_the_segregation_verdict_counts_the_error_of_c():
    """A slope 3σ from 1 by its fit's error alone but within 2σ once c's error (a common
    factor of every bin) is added is 'agree'; the row states both parts."""
    from analysis.report.headline import segregation_rows
    check = xr.Dataset({"slope_ratio": ("case", [1.15, 1.15]), "slope_ratio_stderr": ("case", [0.05, 0.05]),
                        "slope_ratio_drag_stderr": ("case", [0.06, np.nan]),
                        "slope_ratio_total_stderr": ("case", [np.hypot(0.05, 0.06), np.nan]),
                        "n_points": ("case", [8, 8]), "steady_state_status": ("case", ["steady", "steady"])},
                       coords={"case": ["with_c", "without"]})
    with_c, without = segregation_rows(check)
    assert with_c["verdict"] == "agree" and with_c["measured"] == "1.150 ± 0.078"
    assert "0.050 statistical and 0.060 from c" in with_c["note"]
    assert without["verdict"] == "disagree" and without["measured"] == "1.150 ± 0.050"


def _temperature_fields(case, ratio, status="steady", height=20.0):
    """Fields whose T_E = c π η D over T_K is ``ratio`` in every bin (c = 3, η = 2, D = 0.01)."""
    y = np.arange(0.5, height, 1.0)
    t_e = 3.0 * np.pi * 2.0 * 0.01
    ones = np.ones(y.size)
    ds = xr.Dataset({
        "packing_fraction": ("y", 0.56 * ones), "packing_fraction_stderr": ("y", 0.002 * ones),
        "heavy_fraction": ("y", 0.5 * ones), "heavy_fraction_stderr": ("y", 0.01 * ones),
        "viscosity": ("y", 2.0 * ones), "viscosity_stderr": ("y", 0.02 * ones),
        "diffusivity_heavy": ("y", 0.01 * ones), "diffusivity_heavy_stderr": ("y", 1e-4 * ones),
        "diffusivity_light": ("y", 0.01 * ones), "diffusivity_light_stderr": ("y", 1e-4 * ones),
        "granular_temperature": ("y", t_e / ratio * ones), "granular_temperature_stderr": ("y", 1e-4 * ones),
    }, coords={"y": y})
    ds.attrs.update(case=case, study="mixture", theta_deg=25.0, mass_ratio=3.0,
                    heavy_fraction_total=0.5, steady_state_status=status, bin_width=1.0)
    return ds


def test_the_temperature_ratio_is_reported_per_steady_case():
    from analysis.fits.effective_temperature import temperature_dataset

    def drag(phi):
        return 3.0 + 0.0 * np.asarray(phi, dtype=float)
    drag.description = "c = 3"
    cases = [_temperature_fields("a", 10.0), _temperature_fields("b", 5.0),
             _temperature_fields("c", 100.0, status="not_converged")]
    out = temperature_dataset(cases, drag, AnalysisSettings(bulk_exclusion=3.0))
    per_case = dict(part.rsplit(" (", 1)[0].split(": ") for part in
                    out.attrs["bulk_temperature_ratio_per_case"].split(", "))
    assert {k: float(v) for k, v in per_case.items()} == {"a": pytest.approx(10.0), "b": pytest.approx(5.0)}
    # the pooled median lies between the two steady cases; the unconverged one is left out
    assert 5.0 <= out.attrs["bulk_temperature_ratio_median"] <= 10.0
    assert out.attrs["bulk_temperature_ratio_max"] == pytest.approx(10.0)
    assert "drag_coefficient_replicate" not in out  # no replicates given


def test_the_temperature_file_carries_c_of_each_tracer_replicate():
    """With the jackknife replicates of the tracer fit, c of each replicate per bin and their
    jackknife error; T_E itself is that of the full fit."""
    from analysis.fits.effective_temperature import temperature_dataset

    def constant(value):
        def drag(phi):
            return value + 0.0 * np.asarray(phi, dtype=float)
        drag.description = f"c = {value}"
        return drag
    values = [2.9, 3.0, 3.2, 3.1]
    out = temperature_dataset([_temperature_fields("a", 10.0)], constant(3.0),
                              AnalysisSettings(bulk_exclusion=3.0), [constant(v) for v in values])
    replicates = out["drag_coefficient_replicate"].sel(case="a").values
    assert replicates.shape == (4, out["y"].size) and np.allclose(replicates[:, 0], values)
    n, mean = len(values), np.mean(values)
    expected = np.sqrt((n - 1) / n * np.sum((np.array(values) - mean) ** 2))
    assert np.allclose(out["drag_coefficient_stderr"].sel(case="a").values, expected)
    assert np.allclose(out["effective_temperature"].sel(case="a").values, 3.0 * np.pi * 2.0 * 0.01)
    assert out["drag_coefficient_replicate"].attrs["long_name"].startswith("c of the bin")


def _mass_ratio_check(ratios, errors, statuses, masses=(1.5, 2.0, 3.0)):
    cases = [f"theta25_mH{m:g}_fT0.5" for m in masses]
    n = len(cases)
    return xr.Dataset({"slope_ratio": ("case", list(ratios)), "slope_ratio_stderr": ("case", list(errors)),
                       "n_points": ("case", [8] * n), "steady_state_status": ("case", list(statuses)),
                       "theta_deg": ("case", [25.0] * n), "heavy_fraction_total": ("case", [0.5] * n),
                       "mass_ratio": ("case", list(masses))},
                      coords={"case": cases})


def test_c_independent_of_the_mass_ratio_is_told_from_a_c_that_depends_on_it():
    """The m_H row of the segregation check: ratios equal within their errors at m_H 1.5, 2, 3
    agree (slope ≈ 0); a ratio rising 0.3 per unit of m_H (c falling with m_H) at errors of
    0.03 disagrees, its slope read back; a not-certified m_H is left out and named; one
    certified m_H is not a trend."""
    from analysis.report.headline.mixtures import mass_ratio_rows
    flat, = mass_ratio_rows(_mass_ratio_check([1.02, 0.97, 1.01], [0.05] * 3, ["steady"] * 3))
    assert flat["verdict"] == "agree" and flat["key"].startswith("trend/mass_ratio/segregation_slope_ratio")
    tilted, = mass_ratio_rows(_mass_ratio_check([0.85, 1.0, 1.3], [0.03] * 3, ["steady"] * 3))
    assert tilted["verdict"] == "disagree"
    assert tilted["measured"].startswith("slope 0.30")
    partial, = mass_ratio_rows(_mass_ratio_check([0.6, 1.0, 1.3], [0.03] * 3,
                                                 ["not_converged", "steady", "steady"]))
    assert partial["verdict"] == "disagree" and "left out (not certified): theta25_mH1.5_fT0.5" in partial["note"]
    assert "slope 0.300 ±" in partial["note"]  # through m_H 2 and 3 alone
    single, = mass_ratio_rows(_mass_ratio_check([1.0, 1.0, 1.0], [0.05] * 3,
                                                ["not_converged", "not_converged", "steady"]))
    assert single["verdict"] == "insufficient data"
    from analysis.report.headline import segregation_rows
    assert len(segregation_rows(_mass_ratio_check([1.0] * 3, [0.05] * 3, ["steady"] * 3))) == 4


def test_the_mass_ratio_row_needs_a_finite_error():
    """Ratios without errors (NaN) give no line to judge: insufficient, not a division by zero."""
    from analysis.report.headline.mixtures import mass_ratio_rows
    row, = mass_ratio_rows(_mass_ratio_check([0.9, 1.0, 1.1], [np.nan] * 3, ["steady"] * 3))
    assert row["verdict"] == "insufficient data" and "finite slope ratio and error" in row["note"]
