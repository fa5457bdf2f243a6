# Input functions and targets of the analysis stages (fits, comparison, report): which files
# each scene needs.  A scene without mixtures has no b fit, effective temperature, segregation
# check or comparison; a scene without tracers has no drag fit (c comes from continuum.c).
import glob as _glob

from analysis.campaign import config as _config
from analysis.comparison import steady as _comparison
from analysis.fields.finished_cases import OPEN_FIELDS_SETTINGS, AnalysisSettings
from analysis.fits import buoyancy as _buoyancy
from analysis.fits import coefficients as _coefficients
from analysis.fits import diffusivity_fit as _diffusivity_fit
from analysis.fits import drag as _drag
from analysis.fits import effective_temperature as _effective_temperature
from analysis.fits import error_against_run_time as _error_against_run_time
from analysis.fits import rheology as _rheology
from analysis.fits import segregation_check as _segregation_check
from analysis.report import headline as _headline
from analysis.report.headline import REFERENCE_HEADLINES, read_reference

_ANALYSIS = AnalysisSettings.from_scene(SCENE)
#: each analysis rule's params: only the analysis settings it reads (its module's
#: ANALYSIS_SETTINGS, plus those of open_fields where its script opens fields with them), so
#: that editing one key reruns only the rules that read it (tests/test_incremental.py)
ANALYSIS = {
    "fit_drag": _ANALYSIS.keys_for(_drag.ANALYSIS_SETTINGS),
    "fit_diffusivity": _ANALYSIS.keys_for(_diffusivity_fit.ANALYSIS_SETTINGS + OPEN_FIELDS_SETTINGS),
    "coefficients": _ANALYSIS.keys_for(_coefficients.ANALYSIS_SETTINGS),
    "buoyancy": _ANALYSIS.keys_for(_buoyancy.ANALYSIS_SETTINGS),
    "effective_temperature": _ANALYSIS.keys_for(
        _effective_temperature.ANALYSIS_SETTINGS + OPEN_FIELDS_SETTINGS),
    "segregation_check": _ANALYSIS.keys_for(_segregation_check.ANALYSIS_SETTINGS),
    "error_against_run_time": _ANALYSIS.keys_for(
        _error_against_run_time.ANALYSIS_SETTINGS + OPEN_FIELDS_SETTINGS),
    "predict_continuum": _ANALYSIS.keys_for(_comparison.ANALYSIS_SETTINGS + OPEN_FIELDS_SETTINGS),
    "headline": _ANALYSIS.keys_for(_headline.ANALYSIS_SETTINGS),
    "fit_rheology": _ANALYSIS.keys_for(_rheology.ANALYSIS_SETTINGS),
}
FITS = f"{RESULTS}/fits"
FIGURES = f"{RESULTS}/figures"
HAS = {study: bool(CASES.get(study)) for study in ("base", "mixture", "tracer")}
#: the committed results of the reference scene (beside every other scene's headline), if any
#: the committed reference scenes' headlines other than this scene's own (a list, maybe empty)
REFERENCE = [path for path in (_config.workflow_path(name) for name in REFERENCE_HEADLINES)
             if (read_reference(path) or {}).get("scene") not in (None, SCENE_NAME)]


def rheology_flows():
    """The base flows of the rheology fit: those with the scene's contact friction (other
    frictions are another material), at least four of them, else none (no fit)."""
    friction = float(SCENE["contact"]["friction"])
    flows = {f"{RESULTS}/base/{name}/fields.nc": case for name, case in CASES.get("base", {}).items()
             if case.friction == friction}
    fitted = [case for case in flows.values() if case.theta_deg <= _ANALYSIS.rheology_theta_max]
    return list(flows) if len(fitted) >= _rheology.MIN_FLOWS else []


def rheology_file():
    """The rheology fit the calibrated predictor reads: the scene's own fit, else the
    committed fit of ``rheology_from``, else None (the predictor runs with table 2 only)."""
    if rheology_flows():
        if SCENE.get("rheology_from"):
            raise ValueError(f"scene {SCENE_NAME}: rheology_from is set but the scene fits its "
                             "own rheology (four or more base flows); drop rheology_from")
        return f"{FITS}/rheology.json"
    if SCENE.get("rheology_from") and CASES.get("mixture"):
        return _config.workflow_path(SCENE["rheology_from"])
    return None


def boundary_flow_file(case_name):
    """The single-species flow whose boundary layers the calibrated predictor takes for the
    mixture ``case_name`` (analysis.fields.boundary_layers): the scene's own base flow at the
    case's θ and friction, else the committed one of ``boundary_layers_from``, else none."""
    case = CASES["mixture"][case_name]
    for name, base in CASES.get("base", {}).items():
        if base.theta_deg == case.theta_deg and base.friction == case.friction:
            return f"{RESULTS}/base/{name}/fields.nc"
    if SCENE.get("boundary_layers_from"):
        return _config.workflow_path(_config.boundary_flow_path(SCENE["boundary_layers_from"], case))
    return None


def flow_series_file(case_name):
    """The flow series of another run of the mixture ``case_name`` in the scene's
    ``flow_series_from`` folder (analysis.campaign.flow_series), where one is there: its
    comparison takes the v_x, γ̇ and φ errors from it when the fields hold no series."""
    folder = SCENE.get("flow_series_from")
    if folder and (_config.PROJECT / folder / f"{case_name}.nc").is_file():
        return _config.workflow_path(f"{folder}/{case_name}.nc")
    return None


def fields_files(*studies):
    return [f"{RESULTS}/{study}/{name}/fields.nc" for study in studies
            for name in CASES.get(study, {})]


def tracer_files(kind):
    """Aligned lists over the tracer cases: tracers.nc, their fields.nc, their base fields."""
    cases = CASES.get("tracer", {})
    if kind == "tracers":
        return [f"{RESULTS}/tracer/{name}/tracers.nc" for name in cases]
    if kind == "fields":
        return [f"{RESULTS}/tracer/{name}/fields.nc" for name in cases]
    return [f"{RESULTS}/base/{case.base_case}/fields.nc" for case in cases.values()]


def fit_files():
    """The fit outputs the coefficients document is built from."""
    files = {}
    if HAS["mixture"]:
        files["diffusivity"] = f"{FITS}/diffusivity.nc"
    if HAS["tracer"]:
        files["drag"] = f"{FITS}/drag.nc"
    elif SCENE.get("drag_from"):  # c(phi) of another scene's tracer study (a committed file)
        files["drag"] = _config.workflow_path(SCENE["drag_from"])
    return files


def comparison_files():
    return [f"{RESULTS}/continuum/{name}/comparison.nc" for name in CASES.get("mixture", {})]


def prediction_files():
    return [f"{RESULTS}/continuum/{name}/prediction.nc" for name in CASES.get("mixture", {})]


def calibrated_files(kind):
    """The calibrated predictor's prediction or comparison files (none without a fit)."""
    if rheology_file() is None:
        return []
    return [f"{RESULTS}/continuum/{name}/{kind}_calibrated.nc" for name in CASES.get("mixture", {})]


def headline_inputs(wildcards=None):
    files = {"coefficients": f"{FITS}/coefficients.json", "error_against_run_time": f"{FITS}/error_against_run_time.nc",
             "fields": fields_files("base", "mixture", "tracer")}
    if HAS["base"]:
        files["buoyancy"] = f"{FITS}/buoyancy.nc"
    if rheology_flows():
        files["rheology"] = f"{FITS}/rheology.json"
    if HAS["mixture"]:
        files.update(diffusivity=f"{FITS}/diffusivity.nc",
                     temperature=f"{FITS}/effective_temperature.nc",
                     segregation=f"{FITS}/segregation_check.nc",
                     comparisons=comparison_files(),
                     calibrated_comparisons=calibrated_files("comparison"))
    if HAS["tracer"]:
        files["drag"] = f"{FITS}/drag.nc"
    if REFERENCE:
        files["reference"] = REFERENCE
    return files


def other_scene_error_against_run_time(wildcards=None):
    """Error-against-run-time files of the other scenes that have been run in this directory."""
    own = f"{FITS}/error_against_run_time.nc"
    return sorted(p for p in _glob.glob("results/*/fits/error_against_run_time.nc") if p != own)


def figure_files():
    """Every figure and table of the report of this scene."""
    files = [f"{FIGURES}/headline.html", f"{FIGURES}/case_status.html",
             f"{FIGURES}/error_against_simulated_time.png", f"{FIGURES}/error_against_wall_time.png",
             f"{FIGURES}/error_against_wall_time_scenes.png"]
    if HAS["base"]:
        files += [f"{FIGURES}/fig03_base_flow.png", f"{FIGURES}/tables3_4_buoyancy.png",
                  f"{FIGURES}/tables3_4_buoyancy.html"]
    if rheology_flows():
        files.append(f"{FIGURES}/rheology.png")
    if HAS["tracer"]:
        files += [f"{FIGURES}/fig04_drag.png", f"{FIGURES}/fig05_drag_coefficient.png"]
    if HAS["mixture"]:
        files += [f"{FIGURES}/{name}.png" for name in MIXTURE_FIGURES]
        files += [f"{FIGURES}/{name}.png" for name in PREDICTION_FIGURES]
        files += [f"{FIGURES}/fig18_segregation_transient.png", f"{FIGURES}/mixture_layers.png"]
    return files


MIXTURE_FIGURES = ("fig06_mixture_profiles", "fig07_mean_square_displacement",
                   "fig08_diffusivity_profiles", "fig09_effective_temperature_inclination",
                   "fig10_mass_ratio_profiles", "fig11_effective_temperature_mass_ratio",
                   "fig12_diffusivity_shear_rate", "fig13_segregation_check_inclination",
                   "fig14_segregation_check_mass_ratio")
PREDICTION_FIGURES = ("fig15_prediction_inclination", "fig16_prediction_mass_ratio",
                      "fig17_prediction_heavy_fraction")


def analysis_targets():
    targets = [f"{FITS}/coefficients.json", f"{FITS}/error_against_run_time.nc"]
    if HAS["base"]:
        targets.append(f"{FITS}/buoyancy.nc")
    if rheology_flows():
        targets.append(f"{FITS}/rheology.json")
    if HAS["mixture"]:
        targets += [f"{FITS}/effective_temperature.nc", f"{FITS}/segregation_check.nc",
                    f"{FITS}/transient.nc"]
        targets += comparison_files() + calibrated_files("comparison")
    return targets + figure_files()
