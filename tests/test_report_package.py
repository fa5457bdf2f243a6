"""The report package: the paper's numbers in one place, the one ± formatter, the headline
verdicts without plotting, and figures that use the scene's free-surface ratio."""

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import is_finite_number, plus_minus
from analysis.report import headline


def _imports_in_fresh_interpreter(statement: str) -> set[str]:
    """The top-level and report modules loaded by ``statement`` in a new interpreter."""
    code = (f"import sys; {statement}; "
            "print(' '.join(m for m in sys.modules if '.' not in m or m.startswith('analysis.')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(result.stdout.split())


# ----------------------------------------------------------------------------- the paper's numbers
def test_every_paper_value_says_where_the_paper_states_it():
    values = paper.all_values()
    assert len(values) >= 30  # tables 3-4 alone hold 21
    for name, entry in values.items():
        assert isinstance(entry, paper.PaperValue), name
        assert any(word in entry.source for word in ("§", "table", "fig", "eq.")), (name, entry.source)
        assert entry.error is None or entry.error >= 0, name
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.DIFFUSIVITY_SLOPE.value = 1.0


def test_paper_values_as_printed():
    assert paper.DIFFUSIVITY_SLOPE.value == 0.041 and paper.DIFFUSIVITY_SLOPE.uncertainty == pytest.approx(0.0005)
    assert paper.DRAG_COEFFICIENT.value == 3.0 and paper.DRAG_COEFFICIENT.uncertainty == pytest.approx(0.5)
    assert paper.MAX_REYNOLDS_NUMBER.value == 0.185
    assert paper.TEMPERATURE_RATIO_RANGE.value == (10.0, 100.0)
    assert paper.TRACERS_PER_AREA.value == pytest.approx(16 / 400)
    # table 4's μp = 0.5 row is table 3's θ = 25° row (μp = 0.5 is the paper's friction, §2)
    assert paper.BUOYANCY_TABLE4[paper.FRICTION.value] == tuple(
        dataclasses.replace(v, source=v.source.replace("table 3, θ = 25°", "table 4, μp = 0.5"))
        for v in paper.BUOYANCY_TABLE3[paper.TABLE4_INCLINATION.value])
    total_23 = paper.BUOYANCY_TABLE3[23.0][0]
    assert (total_23.value, total_23.error, total_23.uncertainty) == (0.99, 0.01, 0.01)


def test_paper_module_is_plain_data():
    """Low-level modules import it: it must not pull in plotting, xarray or the report."""
    loaded = _imports_in_fresh_interpreter("import analysis.core.paper")
    assert not loaded & {"matplotlib", "xarray", "numpy"}, loaded
    assert not {m for m in loaded if m.startswith("analysis.") and m not in
                ("analysis.core", "analysis.core.paper")}


def test_headline_imports_no_plotting():
    loaded = _imports_in_fresh_interpreter("import analysis.report.headline, analysis.report.html")
    assert "matplotlib" not in loaded
    for module in Path(headline.__file__).parent.glob("*.py"):  # the public continuum API only
        assert "_rheology" not in module.read_text(), module.name


def test_headline_rows_take_the_papers_numbers_from_the_paper_module(monkeypatch):
    from analysis.report import headline

    diffusivity = xr.Dataset(attrs={"b": 0.05, "b_stderr": 0.001, "b_n_points": 10, "b_chi2_reduced": 1.0,
                                    "species_ratio": 1.0, "species_ratio_stderr": 0.1,
                                    "species_ratio_n_points": 5})
    b_row = headline.diffusivity_rows(diffusivity)[0]
    assert (b_row["paper"], b_row["verdict"]) == ("0.041", headline.DISAGREE)
    monkeypatch.setattr(paper, "DIFFUSIVITY_SLOPE", paper.PaperValue(0.05, None, "test", printed="0.050"))
    monkeypatch.setattr(paper, "DRAG_COEFFICIENT", paper.PaperValue(7.0, None, "test", printed="7"))
    monkeypatch.setattr(paper, "MAX_REYNOLDS_NUMBER", paper.PaperValue(0.5, None, "test", printed="0.5"))
    b_row = headline.diffusivity_rows(diffusivity)[0]
    assert (b_row["paper"], b_row["verdict"]) == ("0.05", headline.AGREE)
    rows = headline.drag_rows({"c_configured": 3.0, "c_source": "configured"}, None)
    assert rows[0]["paper"] == "≈ 7 (Newtonian value)" and rows[2]["paper"] == "0.5"


# ----------------------------------------------------------------------------- the formatter
def test_plus_minus_is_the_one_formatter():
    assert plus_minus(1.23456, 0.1) == "1.235 ± 0.100"
    assert plus_minus(0.0412, 0.00123, 4) == "0.0412 ± 0.0012"
    assert plus_minus(np.float64(2.5), np.float32(0.25), 2) == "2.50 ± 0.25"
    assert plus_minus(np.array(2.5), np.array(0.5), 1) == "2.5 ± 0.5"
    assert plus_minus(1.0, math.nan) == "1.000 (no error estimate)"
    assert plus_minus(1.0, None, 2) == "1.00 (no error estimate)"
    assert plus_minus(math.nan, 0.1) == plus_minus(None, 0.1) == plus_minus(math.inf, 0.1) == "n/a"
    assert is_finite_number(3) and not is_finite_number("3") and not is_finite_number(None)


def test_html_tables_print_with_the_one_formatter():
    from analysis.report.html import buoyancy_tables_html

    parts = ("total", "normal", "tangential")
    buoyancy = xr.Dataset({"theta_deg": ("base_case", [25.0]), "friction": ("base_case", [0.5]),
                           "steady_state_status": ("base_case", ["steady"]),
                           **{f"buoyancy_{p}_over_cos_theta": ("base_case", [1.0]) for p in parts},
                           **{f"buoyancy_{p}_over_cos_theta_stderr": ("base_case", [math.nan]) for p in parts}})
    page = buoyancy_tables_html(buoyancy)
    assert "<td>1.000 (no error estimate)</td><td>1.04 ± 0.05</td>" in page
    assert page.count("not simulated") == 3 * (len(paper.BUOYANCY_TABLE3) - 1 + len(paper.BUOYANCY_TABLE4) - 1)


# ----------------------------------------------------------------------------- figures: free surface
def _base_flow(y, phi):
    """Fields of a steady base flow whose φ falls off gradually above y = 8."""
    ones = np.ones_like(y)
    variables = {name: ("y", ones * k) for k, name in enumerate(
        ("velocity_x", "shear_stress", "shear_rate", "viscosity"), start=1)}
    return xr.Dataset({"packing_fraction": ("y", phi), **variables}, coords={"y": y},
                      attrs={"study": "base", "theta_deg": 25.0, "friction": 0.5,
                             "steady_state_status": "steady", "case": "theta25_mu0.5"})


def test_profile_figures_use_the_configured_surface_ratio(monkeypatch, tmp_path):
    """Bins above the free surface of the configured ratio are not drawn; with the default ½
    more bins would be."""
    from analysis.fields.bulk_region import free_surface_height
    from analysis.report.figures import base_flow, common

    y = np.arange(0.5, 14.0, 1.0)
    phi = np.clip(0.6 - 0.1 * np.maximum(y - 8.0, 0.0), 0.0, None)  # 0.6 up to y = 8, then falls
    ds = _base_flow(y, phi)
    ratio = 0.8
    surface = free_surface_height(y, phi, ratio)
    assert surface < free_surface_height(y, phi) - 1.0  # the default ½ keeps at least one more bin
    expected = y[y <= surface]
    assert np.array_equal(y[common.below_free_surface(ds, ratio)], expected)
    comparison = ds.rename({"packing_fraction": "dem_packing_fraction"})
    assert np.array_equal(y[common.below_free_surface(comparison, ratio)], expected)

    drawn = []

    def keep_figure(fig, path):
        drawn.append(fig)
        return str(path)

    monkeypatch.setattr(base_flow, "save_figure", keep_figure)
    base_flow.plot_base_flow([ds], tmp_path / "fig03.png", surface_ratio=ratio)
    for ax in drawn[0].axes:
        heights = np.concatenate([line.get_ydata() for line in ax.lines if len(line.get_ydata())])
        assert heights.max() == pytest.approx(expected.max()), ax.get_title()
    with pytest.raises(TypeError):
        base_flow.plot_base_flow([ds], tmp_path / "fig03.png")  # no silent default
