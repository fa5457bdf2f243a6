"""The report of the tiny test scene: Snakemake's HTML report holds every figure and the
headline table; the fits and comparison outputs exist with units; scenes build only the
jobs they need."""

import base64
import html
import json
import re
import shutil

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT, run_snakemake

from analysis.report.headline import REFERENCE_HEADLINES

FIGURES = [
    "headline.html", "case_status.html", "fig03_base_flow.png", "tables3_4_buoyancy.png",
    "tables3_4_buoyancy.html", "fig04_drag.png", "fig05_drag_coefficient.png",
    "fig06_mixture_profiles.png", "fig07_mean_square_displacement.png",
    "fig08_diffusivity_profiles.png", "fig09_effective_temperature_inclination.png",
    "fig10_mass_ratio_profiles.png", "fig11_effective_temperature_mass_ratio.png",
    "fig12_diffusivity_shear_rate.png", "fig13_segregation_check_inclination.png",
    "fig14_segregation_check_mass_ratio.png", "fig15_prediction_inclination.png",
    "fig16_prediction_mass_ratio.png", "fig17_prediction_heavy_fraction.png",
    "error_against_simulated_time.png", "error_against_wall_time.png",
    "error_against_wall_time_scenes.png",
]
HEADLINE_QUANTITIES = ["F_b/cosθ at θ = 25°", "c at θ = 25°", "trend of c with φ", "b of D = b γ̇",
                       "bulk φ at θ = 25°", "max Re", "T_E / T_K", "predictor vs DEM f(y)",
                       "wall time to 2 % on b"]


@pytest.fixture(scope="module")
def report(test_scene_workdir):
    path = test_scene_workdir / "results" / "test" / "report.html"
    result = run_snakemake(test_scene_workdir, "--config", "scene=test", "--report", str(path),
                           check=False)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    text = path.read_text()
    match = re.search(r"var results = (\{.*?\});\s*</script>", text, re.S)
    assert match, "no results block in the report"
    results = json.loads(match.group(1))
    return text, {entry["filename"]: entry for entry in results.values()}


def _decode(entry) -> bytes:
    return base64.b64decode(entry["data_uri"].split("base64,", 1)[1])


@pytest.mark.slow
def test_report_holds_every_figure_with_a_caption(report):
    _, results = report
    missing = [name for name in FIGURES if name not in results]
    assert not missing, missing
    for name in FIGURES:
        entry = results[name]
        data = _decode(entry)
        assert entry["caption"].strip(), name
        if name.endswith(".png"):
            assert entry["mime_type"] == "image/png"
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
        else:
            assert entry["mime_type"] == "text/html" and b"<table" in data, name


def _png_dpi(data: bytes) -> float:
    """Horizontal resolution from the PNG's pHYs chunk (pixels per metre -> dpi)."""
    at = data.find(b"pHYs")
    assert at > 0, "PNG without a pHYs chunk"
    per_metre = int.from_bytes(data[at + 4:at + 8], "big")
    return per_metre * 0.0254


@pytest.mark.slow
def test_report_figures_are_sharp_labelled_and_tables_are_html(report):
    _, results = report
    for name, entry in results.items():
        # every item can be filtered by the same label columns
        assert set(entry.get("labels") or {}) == {"paper", "shows", "sweep", "kind"}, name
        if name.endswith(".png"):
            data = _decode(entry)
            assert _png_dpi(data) >= 150, (name, _png_dpi(data))
            width = int.from_bytes(data[16:20], "big")
            # shown about 1100 px wide: wider figures shrink their 9-pt text below ~9 px
            assert width <= 1700, (name, width)
    assert "stability.csv" not in results  # a CSV only downloads
    stability = _decode(results["stability.html"]).decode()
    assert "<table" in stability and "restitution_error" in stability


@pytest.mark.slow
def test_headline_shows_only_measured_rows_and_lists_the_rest_on_one_line(report, test_scene_workdir):
    _, results = report
    headline = _decode(results["headline.html"]).decode()
    doc = json.loads((test_scene_workdir / "results/test/fits/headline.json").read_text())
    rows, left_out = doc["rows"], doc["left_out"]
    assert all(row["verdict"] != "insufficient data" for row in rows)
    assert "insufficient data" not in headline
    by_name = {row["quantity"]: row["reason"] for row in left_out}
    assert by_name["F_b/cosθ at θ = 23°, μp = 0.5"] == "not simulated"  # the test scene runs one inclination
    assert headline.count("Not measured by this scene:") == 1
    for row in left_out:  # each named, with its reason
        assert html.escape(row["quantity"]) in headline and html.escape(row["reason"]) in headline


@pytest.mark.slow
def test_headline_table_lists_the_papers_numbers_with_verdicts(report, test_scene_workdir):
    _, results = report
    headline = _decode(results["headline.html"]).decode()
    assert "headline-table" in headline
    for quantity in HEADLINE_QUANTITIES:
        assert quantity in headline, quantity
    doc = json.loads((test_scene_workdir / "results/test/fits/headline.json").read_text())
    verdicts = {row["verdict"] for row in doc["rows"]}
    assert verdicts <= {"agree", "disagree", "inconclusive", "information", "not certified"}
    # the tiny scene cannot measure most of the paper's numbers: it must say so
    assert doc["left_out"]
    # the test scene's bracketed mixture is too short for its starts to agree
    # (steady_one_sided): its comparison is shown as not certified, with the verdict that its
    # RMS/σ would give (agree within 2σ) in the note
    f_rows = [row for row in doc["rows"] if row["quantity"].startswith("predictor vs DEM f(y)")]
    assert f_rows
    for row in f_rows:
        ratio = float(row["measured"].split("RMS/σ = ")[1])
        assert row["verdict"] == "not certified"
        assert f"would be '{'agree' if ratio <= 2 else 'disagree'}'" in row["note"]


@pytest.mark.slow
def test_fit_outputs_have_units_and_the_documented_keys(test_scene_workdir):
    scene = test_scene_workdir / "results" / "test"
    doc = json.loads((scene / "fits" / "coefficients.json").read_text())
    for key in ("b", "b_stderr", "c", "c_of_phi", "b_used", "c_model", "diffusivity_points", "drag_points"):
        assert key in doc, key
    for row in doc["c"]:
        assert {"theta_deg", "packing_fraction", "c", "c_stderr"} <= set(row)
    assert doc["b_n_points"] == len(doc["diffusivity_points"]) > 0
    assert doc["b_used_fit"] in ("paper_subset", "pooled") and "b_paper_subset" in doc
    for name in ("diffusivity", "drag", "buoyancy", "effective_temperature", "segregation_check",
                 "error_against_run_time"):
        with xr.open_dataset(scene / "fits" / f"{name}.nc") as ds:
            for var in ds.data_vars:
                assert ds[var].attrs.get("long_name"), (name, var)
                if ds[var].dtype.kind == "f":
                    assert "units" in ds[var].attrs, (name, var)
    with xr.open_dataset(scene / "continuum" / "theta25_mH3_fT0.5" / "comparison.nc") as comp:
        assert set(comp["variable"].values) >= {"heavy_fraction", "velocity_x", "shear_rate",
                                                "shear_stress", "packing_fraction"}
        assert np.isfinite(comp["rms_difference"]).all()
        assert comp.attrs["b"] == pytest.approx(doc["b_used"])
        assert comp["velocity_offset"].attrs["long_name"] and "delta =" in comp.attrs["velocity_offset_note"]
        assert (comp["rms_normalised_difference"] <= comp["rms_normalised_difference_dem_only"] + 1e-12).all()
    with xr.open_dataset(scene / "continuum" / "theta25_mH3_fT0.5" / "prediction.nc") as pred:
        assert pred.attrs["b"] == pytest.approx(doc["b_used"])
        assert pred.attrs["c"] == pytest.approx(pred.attrs["c_at_dem_packing_fraction"])
        assert 0.3 < pred.attrs["packing_fraction_dem_bulk"] < 0.7
        for name in ("heavy_fraction", "velocity_x", "effective_temperature"):
            assert (pred[f"{name}_stderr"] >= 0).all() and pred[f"{name}_stderr"].attrs["long_name"]


def _dry_run(tmp_path, drop):
    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    for study in drop:
        config["scenes"]["test"]["studies"].pop(study)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    result = run_snakemake(tmp_path, "--config", "scene=test", "-n")
    return result.stdout


def test_scene_with_base_and_tracers_only_has_no_mixture_or_b_fit_jobs(tmp_path):
    out = _dry_run(tmp_path, ["mixture"])
    for rule in ("fit_drag", "coefficients", "buoyancy", "plot_drag", "headline_table"):
        assert f"rule {rule}:" in out, rule
    for rule in ("simulate_mixture", "fit_diffusivity", "predict_continuum", "effective_temperature",
                 "segregation_check", "plot_mixtures", "plot_prediction"):
        assert f"rule {rule}:" not in out, rule


def test_scene_without_tracers_has_no_drag_jobs(tmp_path):
    out = _dry_run(tmp_path, ["tracer"])
    for rule in ("fit_diffusivity", "coefficients", "predict_continuum", "plot_mixtures"):
        assert f"rule {rule}:" in out, rule
    for rule in ("simulate_tracer", "fit_drag", "plot_drag"):
        assert f"rule {rule}:" not in out, rule


@pytest.mark.slow
def test_other_scenes_results_join_the_scene_comparison(test_scene_workdir, tmp_path):
    """A second scene's error_against_run_time file in the same directory becomes an input of the
    scene comparison plot (checked with a dry run on a copy)."""
    work = tmp_path / "copy"
    shutil.copytree(test_scene_workdir, work, ignore=shutil.ignore_patterns(".snakemake"))
    other = work / "results" / "other" / "fits"
    other.mkdir(parents=True)
    shutil.copy(work / "results/test/fits/error_against_run_time.nc", other / "error_against_run_time.nc")
    out = run_snakemake(work, "--config", "scene=test", "-n", "--rerun-triggers", "mtime").stdout
    assert "results/other/fits/error_against_run_time.nc" in out


@pytest.mark.slow
def test_headline_shows_the_committed_reference_scene_beside_its_own(report, test_scene_workdir):
    _, results = report
    headline = _decode(results["headline.html"]).decode()
    # every committed reference (base flows and tracers; the mixtures once published), the
    # first one's row where two share a key
    published = [json.loads((PROJECT / name).read_text()) for name in REFERENCE_HEADLINES
                 if (PROJECT / name).is_file()]
    assert published[0]["scene"] == "reference"
    scenes = " + ".join(p["scene"] for p in published)
    doc = json.loads((test_scene_workdir / "results/test/fits/headline.json").read_text())
    assert doc["reference_scene"] == scenes
    assert f"reference scene ({scenes})" in headline.split("id='headline-table'")[1].split("</table>")[0]
    by_key = {}
    for reference in published:
        for r in reference["rows"]:
            by_key.setdefault(r["key"], r)
    matched = [r for r in doc["rows"] if r["reference"] is not None]
    assert matched, "no row of the test scene found in the reference (keys changed?)"
    for row in matched:
        assert row["reference"]["measured"] == by_key[row["key"]]["measured"]
    assert "id='reference-only'" in headline  # the reference measures more than the test scene
