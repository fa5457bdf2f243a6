"""The rheology fit (μ(I), φ(I), a; analysis.fits.rheology) and the predictor's fit file.

* synthetic flows with a known law and block noise like the measured one: the fit recovers
  the parameters, and its jackknife errors cover them as often as a 4-degree-of-freedom
  error should;
* the one-law test rejects data that follow one law about as often as its threshold says,
  and rejects a law broken at two inclinations;
* a committed base flow obeys the momentum balance the fit rests on (|τ_xy|/(−σ_yy) = tanθ
  in the bulk, eqs 3.32–3.33);
* the predictor with a table-2 fit file gives today's predictions bit for bit; a fit file
  with a missing, non-numeric or out-of-range parameter is refused with a clear error.
"""

import json
import math
import os
import shutil
import subprocess

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, SNAKEMAKE
from test_drag_study import SCENE as DRAG_SCENE

from analysis.continuum import TABLE2, predict
from analysis.continuum._rheology import RheologyFileError, read_rheology_file
from analysis.fits import rheology as rf

TRUE = {"mu_s": 0.38, "mu_m": 0.80, "I0": 0.50, "phi_max": 0.592, "phi_min": 0.43, "a": 0.09}
#: bulk I of base flows at 21-30 degrees (this DEM's, roughly)
INERTIAL = np.array([0.05, 0.073, 0.11, 0.147, 0.184, 0.237, 0.30, 0.37, 0.44, 0.52])
#: the block scatter measured on the reference base flows (standard deviation of 5 blocks)
SPREAD = {"inertial_number": 0.006, "friction_coefficient": 0.005, "packing_fraction": 0.0015,
          "stress_anisotropy": 0.02}
N_BLOCKS = 5
REFERENCE_BASE = sorted((PROJECT / "reference" / "base").glob("*/fields.nc"))


def synthetic_points(rng, truth=TRUE, inertial=INERTIAL, broken=None):
    """Flows whose blocks scatter about the law ``truth``; ``broken``: {flow index: shift of
    μ} (a second law at those flows)."""
    mu = rf.friction_law(inertial, truth["mu_s"], truth["mu_m"], truth["I0"])
    for index, shift in (broken or {}).items():
        mu = mu.copy()
        mu[index] += shift
    centre = {"inertial_number": inertial, "friction_coefficient": mu,
              "packing_fraction": rf.packing_law(inertial, truth["phi_max"], truth["phi_min"]),
              "stress_anisotropy": np.full(inertial.size, truth["a"])}
    return [rf.FlowPoint(f"flow{i}", 21.0 + i, 20.0, 1.0, 0.0,
                         {k: centre[k][i] + SPREAD[k] * rng.standard_normal(N_BLOCKS)
                          for k in rf.OBSERVABLES})
            for i in range(inertial.size)]


def test_the_fit_recovers_known_parameters_and_its_errors_cover_them():
    rng = np.random.default_rng(7)
    draws = 200
    z = np.array([(fit.values - [TRUE[k] for k in rf.PARAMETERS]) / fit.stderr
                  for fit in (rf.fit_rheology(synthetic_points(rng), draws=0)
                              for _ in range(draws))])
    within1, within2 = np.mean(np.abs(z) < 1, axis=0), np.mean(np.abs(z) < 2, axis=0)
    print(dict(zip(rf.PARAMETERS, within1.round(2))), dict(zip(rf.PARAMETERS, within2.round(2))))
    # a jackknife over 5 blocks has 4 degrees of freedom: Student's t(4) covers 63 % in 1σ,
    # 88 % in 2σ; an error half the true one would cover 38 % and 68 %
    assert np.all((within1 > 0.52) & (within1 < 0.80)), within1
    assert np.all(within2 > 0.80), within2
    assert np.all(np.abs(np.median(z, axis=0)) < 0.3), np.median(z, axis=0)


def test_the_one_law_test_rejects_as_often_as_its_threshold_and_sees_a_broken_law():
    rng = np.random.default_rng(11)
    trials = 30

    def rejected(broken=None):
        return np.mean([not rf.fit_rheology(synthetic_points(rng, broken=broken), draws=40,
                                            seed=int(rng.integers(1 << 31))).one_law("friction")
                        for _ in range(trials)])

    false_rejection = rejected()
    # two flows with μ off by 0.012 (~5 of their errors, in opposite directions)
    power = rejected(broken={3: +0.012, 6: -0.012})
    print(f"one law rejected: {false_rejection:.2f} of true, {power:.2f} of broken laws")
    assert false_rejection <= 0.15  # 0.05 expected: more than 4 of 30 happens in 1.6 % of runs
    assert power >= 0.8


def test_a_base_flow_balances_its_weight_in_the_bulk():
    """|τ_xy|/(−σ_yy) = tanθ (eqs 3.32-3.33), independent of the rheology: the stresses the
    fit uses are the DEM's true ones, within 2 % at the fitted inclinations (21-29°).  At
    27°, 29° and 30° the bulk ratio is 1.9-2.4 % low, 5-6 block errors (while 28° is 0.4 %
    low): docs/known_discrepancies.md."""
    for path in REFERENCE_BASE:
        ds = xr.load_dataset(path)
        if float(ds.attrs["theta_deg"]) > 29.0:
            continue
        mask = rf.bulk_mask(ds, 3.0)
        ratio = np.abs(ds["shear_stress"].values[mask]) / -ds["normal_stress_yy"].values[mask]
        tan = math.tan(math.radians(float(ds.attrs["theta_deg"])))
        assert abs(np.mean(ratio) - tan) < 0.02 * tan, (path.parent.name, np.mean(ratio), tan)


def test_the_measured_points_follow_the_momentum_balance_and_eq_3_40():
    """μ = tanθ/(1 − a tanθ) with each flow's own a (eq. 3.40 from the measured stresses)."""
    for path in REFERENCE_BASE[:2]:
        point = rf.flow_point(xr.load_dataset(path), 3.0)
        tan = math.tan(math.radians(point.theta_deg))
        mu = point.mean("friction_coefficient")
        a = point.mean("stress_anisotropy")
        assert abs(mu - tan / (1 - a * tan)) < 3 * point.stderr("friction_coefficient"), point


def table2_fit_file(path, **changes):
    parameters = {k: {"value": float(getattr(TABLE2, k))} for k in rf.PARAMETERS}
    for name, value in changes.items():
        if value is None:
            parameters.pop(name)
        else:
            parameters[name] = {"value": value}
    path.write_text(json.dumps({"kind": "rheology", "fit_file_version": 1,
                                "parameters": parameters}))
    return path


def test_the_predictor_with_a_table2_fit_file_reproduces_todays_prediction(tmp_path):
    path = table2_fit_file(tmp_path / "rheology.json")
    assert read_rheology_file(path) == TABLE2
    today = predict(25.0, 3.0, 0.5, 25.0, b=0.041, c=3.0)
    from_file = predict(25.0, 3.0, 0.5, 25.0, b=0.041, c=3.0, rheology=str(path))
    for name in today.data_vars:
        np.testing.assert_array_equal(from_file[name].values, today[name].values, err_msg=name)


@pytest.mark.parametrize("changes, message", [
    ({"I0": None}, "missing parameter(s) I0"),
    ({"mu_m": "tan 37.65"}, "parameter mu_m is 'tan 37.65', not a finite number"),
    ({"phi_min": math.nan}, "parameter phi_min is nan"),
    ({"mu_s": 0.9}, "mu_s, mu_m must satisfy 0 < mu_s < mu_m"),
    ({"phi_min": -0.1}, "phi_min must satisfy"),
    ({"phi_max": 0.8}, "densest sphere packing"),
    ({"a": 1.5}, "pressure of eq. 3.33 negative"),
])
def test_a_bad_fit_file_is_refused_with_a_clear_error(tmp_path, changes, message):
    path = table2_fit_file(tmp_path / "rheology.json", **changes)
    with pytest.raises(RheologyFileError, match=None) as error:
        predict(25.0, 3.0, 0.5, 25.0, rheology=str(path))
    assert message in str(error.value) and str(path) in str(error.value)


def test_a_file_that_is_not_a_rheology_fit_is_refused(tmp_path):
    for text, message in (("{", "is not JSON"), ('{"kind": "drag"}', "not a rheology fit file"),
                          ('{"kind": "rheology", "fit_file_version": 9}', "fit_file_version 9")):
        path = tmp_path / "bad.json"
        path.write_text(text)
        with pytest.raises(RheologyFileError, match=message):
            read_rheology_file(path)
    with pytest.raises(RheologyFileError, match="does not exist"):
        read_rheology_file(tmp_path / "absent.json")


def test_the_fit_needs_enough_flows_and_blocks():
    rng = np.random.default_rng(3)
    with pytest.raises(rf.RheologyFitError, match="at least 4 flows"):
        rf.fit_rheology(synthetic_points(rng)[:3], draws=0)
    points = synthetic_points(rng)
    points[0].blocks = {k: v[:3] for k, v in points[0].blocks.items()}
    with pytest.raises(rf.RheologyFitError, match="same number"):
        rf.fit_rheology(points, draws=0)


def test_the_rules_fit_and_draw_the_committed_base_flows(tmp_path):
    """fit_rheology and plot_rheology through Snakemake on the committed reference base
    flows (the scene's DEM rules are not allowed: the fields files are its inputs)."""
    for path in REFERENCE_BASE:
        target = tmp_path / "results" / "reference" / "base" / path.parent.name
        target.mkdir(parents=True)
        shutil.copy(path, target / "fields.nc")
    fit = "results/reference/fits/rheology.json"
    figure = "results/reference/figures/rheology.png"
    thetas = sorted(float(xr.open_dataset(p).attrs["theta_deg"]) for p in REFERENCE_BASE)
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    config["scenes"]["reference"]["studies"]["base"]["sweeps"] = [{"theta_deg": thetas}]
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = subprocess.run(
        SNAKEMAKE + ["-s", str(PROJECT / "Snakefile"), "--directory", str(tmp_path), "--cores",
                     "1", "--allowed-rules", "fit_rheology", "plot_rheology", "--config",
                     "scene=reference", "--", fit, figure],
        capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    document = json.loads((tmp_path / fit).read_text())
    theta_max = config["scenes"]["reference"]["analysis"]["rheology_theta_max"]
    assert [f["theta_deg"] for f in document["flows"]] == [t for t in thetas if t <= theta_max]
    steeper = [t for t in thetas if t > theta_max]  # compared with the law, not fitted
    assert sorted(c["theta_deg"] for c in document["checks"] if c["height"] == 20.0) == steeper
    assert (tmp_path / figure).stat().st_size > 10_000
    rheology = read_rheology_file(tmp_path / fit)
    assert rheology.mu_s < math.tan(math.radians(min(f["theta_deg"] for f in document["flows"])))


def test_the_headline_rows_compare_each_parameter_with_table_2():
    """Each parameter's row agrees with table 2 within twice the combined error and
    disagrees beyond it; a law broken at two inclinations fails its one-law row."""
    from analysis.report.headline import AGREE, DISAGREE, rheology_rows
    from analysis.report.headline.base_flow import _table2_uncertainty

    table2 = {k: float(getattr(TABLE2, k)) for k in rf.PARAMETERS}
    rng = np.random.default_rng(5)
    document = rf.fit_document(rf.fit_rheology(synthetic_points(rng, truth=table2),
                                               exclusion=3.0, draws=100))
    for name, entry in document["parameters"].items():
        sigma = math.hypot(entry["stderr"], _table2_uncertainty(name))
        for offset, expected in ((1.9, AGREE), (-1.9, AGREE), (2.1, DISAGREE), (-2.1, DISAGREE)):
            entry["value"] = table2[name] + offset * sigma
            verdicts = {r["key"]: r["verdict"] for r in rheology_rows(document)}
            assert verdicts[f"rheology/{name}"] == expected, (name, offset)
        entry["value"] = table2[name]
    broken = rf.fit_rheology(synthetic_points(rng, truth=table2, broken={2: 0.03, 7: -0.03}),
                             exclusion=3.0, draws=100)
    verdicts = {r["key"]: r["verdict"] for r in rheology_rows(rf.fit_document(broken))}
    assert verdicts["rheology/one_law/friction"] == DISAGREE  # μ off by ~13 of its errors


#: the drag study's scene, with a mixture study and a rheology fit file instead of its studies
MIXTURE_SCENE = DRAG_SCENE.split("    studies:\n")[0] + """    rheology_from: RHEOLOGY
    studies:
      mixture: {height: 8.0, sweeps: [{theta_deg: [25.0], mass_ratio: [3.0], heavy_fraction: [0.5]}]}
"""


@pytest.mark.parametrize("content, message", [
    (None, "does not exist"),
    ({"kind": "rheology", "fit_file_version": 1, "parameters": {}}, "missing parameter(s)"),
])
def test_rheology_from_is_checked_before_any_job(tmp_path, content, message):
    from analysis.campaign.config import SCHEMA, SceneError, checked_config

    target = tmp_path / "rheology.json"
    if content is not None:
        target.write_text(json.dumps(content))
    relative = os.path.relpath(target, PROJECT)
    text = MIXTURE_SCENE.replace("RHEOLOGY", relative)
    with pytest.raises(SceneError, match="rheology_from") as error:
        checked_config(yaml.safe_load(text), yaml.safe_load(open(SCHEMA)), SCHEMA)
    assert message in str(error.value)
