"""The tracer study of figs 4-5 (issue 21): linearity of ηv in (m_H − 1) cosθ, the heights of
the c fit, the window check, φ over the crossed heights and the resolution of dc/dφ.

Synthetic tracer cases obey the granular Stokes law (3.28) with velocity noise (the tracer
builders of test_fits_synthetic); each test can fail: a wrong c, a non-zero intercept, a
window check that changed, a height that leaks into c."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
import yaml
from test_fits_synthetic import base_flow, tracer_case

from analysis.campaign.config import SCHEMA, SceneError, case_config, checked_config, scene_cases
from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.coefficients import coefficients_document
from analysis.fits.drag import crossed_mean, drag_fit_dataset, trend_resolution
from analysis.report.headline import drag_rows

SETTINGS = AnalysisSettings(bulk_exclusion=3.0)


def _offset_case(theta, mass_ratio, height, c, base, rng, offset, runs=8, noise=0.1):
    """Tracers whose ηv is the Stokes law's plus a constant ``offset`` (a law that does not go
    through the origin): v = [(m_H − 1) cosθ / (cπ) + offset] / η."""
    ds = tracer_case(theta, mass_ratio, height, c, base, rng, runs=runs, noise=noise)
    start = 0.5 * (ds["initial_height"].values + ds["final_height"].values)
    eta = np.interp(start, base["y"].values, base["viscosity"].values)
    v = ds["sinking_velocity"].values + offset / eta
    ds["sinking_velocity"] = ("tracer", v)
    ds["initial_height"] = ("tracer", start + v)
    ds["final_height"] = ("tracer", start - v)
    return ds


def _mass_sweep(rng, offset=0.0, masses=(2.0, 10.0, 20.0), heights=(8.0, 12.0), c=3.0, runs=8):
    base = base_flow(25.0, 0.56)
    return [(_offset_case(25.0, m, h, c, base, rng, offset, runs=runs), base)
            for m in masses for h in heights]


def test_a_law_through_the_origin_is_linear_and_gives_c_back():
    rng = np.random.default_rng(21)
    drag = drag_fit_dataset(_mass_sweep(rng), SETTINGS)
    c, err = float(drag["c"].values[0]), float(drag["c_stderr"].values[0])
    assert abs(c - 3.0) < 4 * err and err < 0.1
    a, a_err = (float(drag[k].values[0]) for k in ("free_fit_intercept", "free_fit_intercept_stderr"))
    assert abs(a) < 4 * a_err  # jackknife over 8 runs: |t7| > 4 with probability 0.5 %
    assert int(drag["n_masses"].values[0]) == 3


def test_an_offset_law_is_not_linear_in_the_headline():
    """ηv = k (m_H − 1) cosθ + a with a = 0.05 (about 5 % of the largest ηv): the free fit
    finds the intercept beyond 2σ, and the headline row says 'not linear'."""
    rng = np.random.default_rng(22)
    drag = drag_fit_dataset(_mass_sweep(rng, offset=0.05), SETTINGS)
    a, a_err = (float(drag[k].values[0]) for k in ("free_fit_intercept", "free_fit_intercept_stderr"))
    assert abs(a - 0.05) < 4 * a_err and a > 2 * a_err
    assert str(drag["linearity"].values[0]) == "not linear"
    doc = coefficients_document("synthetic", SETTINGS, drag=drag)
    rows = [r for r in drag_rows(doc, drag) if r["key"].startswith("c/linearity")]
    assert len(rows) == 1 and rows[0]["verdict"] == "disagree" and rows[0]["note"].startswith("not linear")


def test_linearity_is_not_tested_with_fewer_than_three_masses():
    rng = np.random.default_rng(23)
    drag = drag_fit_dataset(_mass_sweep(rng, masses=(10.0, 20.0)), SETTINGS)
    assert math.isnan(float(drag["free_fit_intercept"].values[0]))
    assert str(drag["linearity"].values[0]) == ""
    doc = coefficients_document("synthetic", SETTINGS, drag=drag)
    assert not [r for r in drag_rows(doc, drag) if r["key"].startswith("c/linearity")]


def test_heights_outside_the_c_fit_are_drawn_but_not_fitted():
    """y0 = 6 and 14 with a different law (c = 6 at y0 = 6): with drag_fit_heights [14]
    the fit gives back the c of y0 = 14 only, and the y0 = 6 case keeps its reason."""
    rng = np.random.default_rng(24)
    base = base_flow(25.0, 0.56)
    cases = [(tracer_case(25.0, m, 14.0, 3.0, base, rng, runs=8), base) for m in (5.0, 20.0)]
    cases += [(tracer_case(25.0, m, 6.0, 6.0, base, rng, runs=8), base) for m in (5.0, 20.0)]
    settings = AnalysisSettings(bulk_exclusion=3.0, drag_fit_heights=[14.0])
    drag = drag_fit_dataset(cases, settings)
    c, err = float(drag["c"].values[0]), float(drag["c_stderr"].values[0])
    assert abs(c - 3.0) < 4 * err
    reasons = dict(zip(drag["tracer_case"].values, drag["reason"].values))
    assert "figure 4 only" in reasons["theta25_mH20_y6"] and reasons["theta25_mH20_y14"] == "used"
    # every height in the fit (the default): c lies between the two laws
    both = drag_fit_dataset(cases, SETTINGS)
    assert float(both["c"].values[0]) > c + 4 * err


def _window_case(base, rng, record_time, speed_factor=1.0):
    ds = tracer_case(25.0, 20.0, 10.0, 3.0, base, rng, runs=8)
    v = ds["sinking_velocity"].values * speed_factor
    mid = 0.5 * (ds["initial_height"].values + ds["final_height"].values)
    ds["sinking_velocity"] = ("tracer", v)
    ds["initial_height"] = ("tracer", mid + v * record_time / 2)
    ds["final_height"] = ("tracer", mid - v * record_time / 2)
    ds.attrs.update(record_time=record_time, case=ds.attrs["case"] + ("" if record_time == 2.0 else "_rec4"))
    return ds


def _window_fit(seed, speed_factor):
    rng = np.random.default_rng(seed)
    base = base_flow(25.0, 0.56)
    paper_window = _window_case(base, rng, 2.0)
    doubled = _window_case(base, rng, 4.0, speed_factor)
    return paper_window, base, drag_fit_dataset([(paper_window, base), (doubled, base)], SETTINGS)


def test_the_window_check_stays_out_of_c_and_reaches_the_headline():
    paper_window, base, drag = _window_fit(25, 1.5)
    only = drag_fit_dataset([(paper_window, base)], SETTINGS)
    assert float(drag["c"].values[0]) == pytest.approx(float(only["c"].values[0]))  # not in the fit
    assert str(drag["window_reference_case"].values[0]) == "theta25_mH20_y10"
    assert str(drag["window_verdict"].values[0]) == "changed"
    doc = coefficients_document("synthetic", SETTINGS, drag=drag)
    rows = [r for r in drag_rows(doc, drag) if r["key"].startswith("c/window")]
    assert len(rows) == 1 and rows[0]["verdict"] == "disagree"


def test_the_window_check_says_unchanged_at_its_stated_rate():
    """Same law in both windows: 'unchanged' (|difference| ≤ 2σ, σ from 8 runs each) in
    about 90-95 % of 120 draws; a 1.5 times faster sinking in the long window: 'changed' in
    nearly all."""
    same = [str(_window_fit(s, 1.0)[2]["window_verdict"].values[0]) for s in range(120)]
    faster = [str(_window_fit(1000 + s, 1.5)[2]["window_verdict"].values[0]) for s in range(30)]
    rate = same.count("unchanged") / len(same)
    assert 0.85 <= rate <= 0.99, rate
    assert faster.count("changed") >= 29


def test_phi_of_an_inclination_is_the_mean_over_the_heights_its_tracers_crossed():
    """A quadratic φ(y): the crossed mean (a² + ab + b²)/3 differs from φ at the mid-height."""
    y = np.linspace(0.0, 20.0, 201)
    base = xr.Dataset({"packing_fraction": ("y", 0.5 + 1e-4 * y**2)}, coords={"y": y})
    start, end = np.array([16.0]), np.array([4.0])
    expected = 0.5 + 1e-4 * (16.0**2 + 16.0 * 4.0 + 4.0**2) / 3
    assert crossed_mean(base, "packing_fraction", start, end)[0] == pytest.approx(expected, abs=2e-5)
    assert abs(expected - (0.5 + 1e-4 * 10.0**2)) > 1e-3


def test_the_tracers_needed_to_resolve_the_trend_follow_from_its_scatter():
    """Slope errors of synthetic fits scale as 1/√n: the number trend_resolution gives from a
    fit with n tracers resolves the slope at about 2σ in fits with that many tracers."""
    def slope_fit(runs, seed):
        rng = np.random.default_rng(seed)
        cases = []
        for theta, phi in ((23.0, 0.58), (25.0, 0.56), (27.0, 0.53)):
            base = base_flow(theta, phi)
            cases += [(tracer_case(theta, 20.0, 10.0, 3.0 - 2.0 * (phi - 0.56), base, rng,
                                   runs=runs, noise=0.4), base)]
        drag = drag_fit_dataset(cases, SETTINGS)
        return drag.attrs["c_of_phi_slope_stderr"], drag.attrs["c_of_phi_tracers_per_inclination"]
    errors4 = [slope_fit(4, s)[0] for s in range(25)]
    errors16 = [slope_fit(16, 100 + s)[0] for s in range(25)]
    assert np.median(errors4) / np.median(errors16) == pytest.approx(2.0, rel=0.3)
    err, n = slope_fit(4, 7)
    needed = trend_resolution(-2.0, err, n)["tracers_needed"]
    assert needed == math.ceil(n * (2 * err / 2.0) ** 2)


SCENE = """
scene: s
scenes:
  s:
    box: {length_x: 6.0, length_z: 6.0}
    seed: 1
    bin_width: 1.0
    contact: {normal_stiffness: 200000.0, restitution: 0.88, friction: 0.5, timestep_fraction: 0.02}
    protocol: {spinup_time: 1.0, segment_time: 1.0, steady_window: 4, min_equilibration_time: 4.0,
               max_equilibration_time: 6.0, production_time: 4.0, n_blocks: 2, sample_interval: 0.1,
               msd_max_lag: 1.0, msd_fit_start: 0.3, msd_origin_interval: 0.5}
    studies:
      base: {height: 20.0, sweeps: [{theta_deg: [25.0]}]}
      tracer:
        runs: 8
        sweeps:
          - {theta_deg: [25.0], mass_ratio: [20.0], tracer_height: [10.0]}
          - {theta_deg: [25.0], mass_ratio: [20.0], tracer_height: [10.0], record_time: 4.0, runs: 6}
"""


def _config(text):

    return checked_config(yaml.safe_load(text), yaml.safe_load(SCHEMA.read_text()), SCHEMA)


def test_a_sweep_can_give_its_own_record_time_and_runs():
    config = _config(SCENE)
    scene = config["scenes"]["s"]
    names = [c.name for c in scene_cases(scene)["tracer"]]
    assert names == ["theta25_mH20_y10", "theta25_mH20_y10_rec4"]
    plain, doubled = (case_config(scene, c) for c in scene_cases(scene)["tracer"])
    assert plain["tracer"]["record_time"] == 2.0 and plain["tracer"]["runs"] == 8
    assert doubled["tracer"]["record_time"] == 4.0 and doubled["tracer"]["runs"] == 6
    assert "record_time" not in plain["case"]  # a case without its own window keeps its record


def test_one_tracer_case_with_two_numbers_of_runs_is_refused():
    text = SCENE.replace("record_time: 4.0, runs: 6", "runs: 6")
    with pytest.raises(SceneError, match="different runs"):
        _config(text)


def test_a_scene_without_tracers_takes_c_from_another_scenes_drag_fit():
    """drag_from: the coefficients name the file, the c model is the fitted one, and the
    headline says where c comes from instead of claiming the configured c."""
    rng = np.random.default_rng(26)
    cases = []
    for theta, phi in ((22.0, 0.58), (28.0, 0.53)):
        base = base_flow(theta, phi)
        cases += [(tracer_case(theta, 20.0, 10.0, 3.0, base, rng, runs=8), base)]
    drag = drag_fit_dataset(cases, SETTINGS)
    doc = coefficients_document("mixtures", SETTINGS, drag=drag, drag_from="reference/fits/drag.nc")
    assert doc["c_from"] == "reference/fits/drag.nc" and "reference/fits/drag.nc" in doc["c_source"]
    assert doc["c_model_kind"] == "fitted c(phi)"
    rows = drag_rows(doc, None)
    assert [r["key"] for r in rows] == ["c/used"] and "reference/fits/drag.nc" in rows[0]["note"]


def test_drag_from_is_checked_before_any_job():
    text = SCENE.replace("    studies:\n", "    drag_from: reference/fits/no_such_fit.nc\n    studies:\n")
    with pytest.raises(SceneError, match="drag_from"):
        _config(text)


def test_eta_while_recorded_corrects_a_flow_that_ran_slower_than_its_base():
    """A tracer case whose flow sheared 20 % slower than the base flow's production (a slow
    flow wandering, as at 22°): the same shear stress over a smaller shear rate, so η while
    recorded is 1.25 η_base and the tracers sink by Stokes (3.28) with that η.  With the
    case's own fields, the fit gives c back; with the base flow's η alone it is 25 % high."""
    rng = np.random.default_rng(24)
    base = base_flow(25.0, 0.56)
    base["shear_rate"] = ("y", np.full(base.sizes["y"], 0.4))
    flow = base.assign(shear_rate=("y", np.full(base.sizes["y"], 0.32)))
    slow = flow.assign(viscosity=base["viscosity"] * 1.25)  # the η the tracers feel
    cases = [(tracer_case(25.0, m, h, 3.0, slow, rng, runs=8), base, flow)
             for m in (2.0, 10.0, 20.0) for h in (8.0, 12.0)]
    recorded = drag_fit_dataset(cases, SETTINGS)
    c, err = float(recorded["c"].values[0]), float(recorded["c_stderr"].values[0])
    assert abs(c - 3.0) < 4 * err and err < 0.1
    np.testing.assert_allclose(recorded["viscosity_recorded_over_base"].values, 1.25, rtol=1e-9)
    assert recorded["viscosity_recorded_over_base"].attrs["units"] == "1"
    base_only = drag_fit_dataset([case[:2] for case in cases], SETTINGS)
    c_base, err_base = float(base_only["c"].values[0]), float(base_only["c_stderr"].values[0])
    assert abs(c_base - 3.0 * 1.25) < 4 * err_base and (c_base - 3.0) > 8 * err_base


def test_the_jackknife_deletes_every_run_when_cases_have_different_run_counts():
    """The c cases have 16 runs, a fig-4-only case 4: the delete-one-run jackknife must
    delete each of the 16 (grouped by run index across cases), so its error matches the
    scatter of c over repeated draws; deleting only the runs all cases share (4) would
    understate it by about √(4/16) = 0.5."""
    rng = np.random.default_rng(25)
    settings = AnalysisSettings(bulk_exclusion=3.0, drag_fit_heights=[8.0, 12.0])
    base = base_flow(25.0, 0.56)
    values, errors = [], []
    for _ in range(30):
        cases = [(tracer_case(25.0, m, h, 3.0, base, rng, runs=16, per_run=1, noise=0.4), base)
                 for m in (10.0, 20.0) for h in (8.0, 12.0)]
        cases.append((tracer_case(25.0, 20.0, 16.0, 3.0, base, rng, runs=4, per_run=1), base))
        drag = drag_fit_dataset(cases, settings)
        values.append(float(drag["c"].values[0]))
        errors.append(float(drag["c_stderr"].values[0]))
    ratio = float(np.mean(errors)) / float(np.std(values, ddof=1))
    assert 0.7 < ratio < 1.45, ratio
