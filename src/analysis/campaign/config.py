"""Scenes and cases of the campaign: from ``config.yaml`` to the list of DEM cases.

A *scene* (``config["scenes"][name]``) fixes the box, contact model, protocol and the sweeps
of up to three studies (§2):

* ``base``    light particles only, layer height ``height``; sweeps over θ and μp.
* ``mixture`` heavy (m_H) on top of light, number fraction f_T; sweeps over θ, m_H, f_T.
* ``tracer``  from the steady base flow at θ: tracers of mass m_H at height y0.

Each study has ``sweeps``: a list of blocks, each the Cartesian product of its lists; the
cases of a study are the union of its blocks (the paper's sweep is three one-parameter
sweeps through θ = 25°, m_H = 3, f_T = 0.5).  Case names encode the parameters, e.g.
``theta25_mu0.5``, ``theta25_mH3_fT0.5``, ``theta25_mH5_y10``.

:func:`validate_scene` checks everything a JSON schema cannot (ranges that depend on each
other, tracer heights inside the layer, tracer cases having their base flow) and reports
every problem at once.

:func:`case_config` is the one representation of a DEM case from the configuration to the
driver: the slice of the scene that determines the case's trajectory and nothing else (so
that Snakemake reruns a finished case only when its own physics changes).  The simulate
rules pass it as their only physics parameter, ``python -m analysis.dem.cli --case`` reads
it, and :func:`analysis.dem.case.chute_case` turns it into the driver's case.
:func:`load_config` reads and checks ``config.yaml`` and fills the schema's defaults: the
schema is the only home of the configuration's defaults.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path, PurePosixPath

import xarray as xr

from analysis.continuum import RheologyFileError, flowing_range, read_rheology_file
from analysis.core import paper
from analysis.dem.case import start_shift
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel

STUDIES = ("base", "mixture", "tracer")
PROJECT = Path(__file__).resolve().parents[3]
SCHEMA = PROJECT / "workflow" / "schemas" / "config.schema.yaml"
#: Scene keys that change how a case runs, never what it computes: they are not part of a
#: case's configuration (changing them does not rerun a finished case).
RUN_ONLY_KEYS = ("checkpoint_seconds", "progress_seconds", "mpi_ranks")
_RANGE = flowing_range()
#: Inclinations of steady dense flow in the rheology of table 2: μ(θ) = tanθ/(1 − a tanθ)
#: strictly between μs and μm and φ(I) > 0 (about 19.7° to 34.9°).
FLOWING_RANGE_DEG = (round(_RANGE["theta_min"], 2), round(_RANGE["theta_max"], 2))


class SceneError(ValueError):
    """The configuration asks for something the campaign cannot run."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(self.problems))



def repository_relative(path) -> str:
    """``path`` from the repository root where it lies inside it (a file's name in an output
    must not depend on where the clone is), else as given."""
    try:
        return str(Path(path).resolve().relative_to(PROJECT.resolve()))
    except ValueError:
        return str(path)

def fmt(value: float) -> str:
    """Compact number for case names: 25.0 -> '25', 0.5 -> '0.5'."""
    return f"{float(value):g}"


@dataclass(frozen=True)
class CaseSpec:
    study: str
    theta_deg: float
    friction: float
    mass_ratio: float = 1.0
    heavy_fraction: float = 0.0
    tracer_height: float | None = None
    #: a tracer sweep's own recording time (the window check, issue 21) and number of
    #: runs; None: the study's.  Only a recording time changes the name (``_rec4``)
    record_time: float | None = None
    runs: int | None = None

    @property
    def name(self) -> str:
        if self.study == "base":
            return f"theta{fmt(self.theta_deg)}_mu{fmt(self.friction)}"
        if self.study == "mixture":
            return (f"theta{fmt(self.theta_deg)}_mH{fmt(self.mass_ratio)}"
                    f"_fT{fmt(self.heavy_fraction)}")
        return (f"theta{fmt(self.theta_deg)}_mH{fmt(self.mass_ratio)}"
                f"_y{fmt(self.tracer_height)}"
                + (f"_rec{fmt(self.record_time)}" if self.record_time is not None else ""))

    @property
    def base_case(self) -> str:
        """Name of the base case a tracer case starts from."""
        return f"theta{fmt(self.theta_deg)}_mu{fmt(self.friction)}"


def boundary_flow_path(folder: str, spec: CaseSpec) -> str:
    """The base flow of a published scene's ``folder`` (``boundary_layers_from``, from the
    repository root) at the mixture ``spec``'s θ and friction: ``<folder>/<base case>/fields.nc``."""
    return str(Path(folder) / spec.base_case / "fields.nc")


def get_scene(config: dict, name: str | None = None) -> tuple[str, dict]:
    name = name if name is not None else config.get("scene", "quick")
    scenes = config.get("scenes", {})
    if name not in scenes:
        raise SceneError([f"scene: unknown scene '{name}'; defined scenes are "
                          f"{', '.join(sorted(scenes)) or '(none)'}"])
    return name, scenes[name]


def load_config(path="config.yaml", overrides: dict | None = None,
                schema_path=SCHEMA) -> dict:
    """``config.yaml`` read, checked (every problem at once, :class:`SceneError`) and with
    every default of the schema filled in (the workflow does the same in ``common.smk``)."""
    import yaml  # noqa: PLC0415

    with open(path) as handle:
        config = yaml.safe_load(handle)
    config.update(overrides or {})
    with open(schema_path) as handle:
        schema = yaml.safe_load(handle)
    return checked_config(config, schema, schema_path)


def checked_config(config: dict, schema: dict, schema_path) -> dict:
    """``config`` checked against ``schema`` and the physics, with the schema's defaults
    filled in place (Snakemake's validator sets them); raises :class:`SceneError`."""
    from snakemake.utils import validate  # noqa: PLC0415 - only when checking

    problems = config_problems(config, schema)
    if problems:
        raise SceneError(problems)
    validate(config, schema=str(schema_path))
    for scene in config["scenes"].values():  # the paper's b and c: their one home is paper
        continuum = scene.setdefault("continuum", {})
        continuum.setdefault("b", paper.DIFFUSIVITY_SLOPE.value)
        continuum.setdefault("c", paper.DRAG_COEFFICIENT.value)
    return config


def case_config(scene: dict, spec: "CaseSpec") -> dict:
    """The slice of ``scene`` (defaults filled) that determines the trajectory of ``spec``.

    It holds the case's sweep point, the box, base thickness, seed, bins, contact model
    (with the case's μp), protocol, the layer height, the mixture's initial arrangement
    (and the continuum b and c its warm start is drawn from, only when it is ``predicted``)
    and a tracer case's protocol.  Nothing else: analysis settings, descriptions, the
    stability study, other cases and :data:`RUN_ONLY_KEYS` are left out.
    """
    studies = scene["studies"]
    contact = {**scene["contact"], "friction": spec.friction}
    config = {
        "case": {k: v for k, v in asdict(spec).items() if v is not None},
        "name": spec.name,
        "box": dict(scene["box"]),
        "base_thickness": scene["base_thickness"],
        "seed": scene["seed"],
        "bin_width": scene["bin_width"],
        "contact": contact,
        "protocol": dict(scene["protocol"]),
    }
    extended = (scene.get("extend_equilibration") or {}).get(spec.name)
    if extended is not None:  # a continued run (checkpoints resume across the cap)
        config["protocol"]["max_equilibration_time"] = float(extended)
    ended = (scene.get("end_equilibration") or {}).get(spec.name)
    if ended is not None:  # a run ended before the scene's cap (its budget), continuable
        config["protocol"]["max_equilibration_time"] = float(ended)
    if spec.study == "tracer":
        config["height"] = studies["base"]["height"]
        tracer = {k: v for k, v in studies["tracer"].items() if k != "sweeps"}
        tracer["per_run"] = tracers_per_run(scene)
        for key in ("record_time", "runs"):  # the sweep's own, where it gives one
            if getattr(spec, key) is not None:
                tracer[key] = getattr(spec, key)
        config["tracer"] = tracer
    else:
        config["height"] = studies[spec.study]["height"]
    if spec.study == "mixture":
        mixture = studies["mixture"]
        if mixture["certification"] == "bracket":
            config["certification"] = "bracket"
            # an unset optional setting stays out, so that it never reruns a finished case
            config["bracket"] = {k: v for k, v in mixture["bracket"].items()
                                 if v is not None and k != "retarget_from"}
            record = retarget_file(mixture["bracket"], spec.name)
            if record is not None:  # only the case with a record: the others keep their configuration
                config["bracket"]["retarget"] = record
            arrangements = list(mixture["bracket"]["starts"])
        else:
            arrangements = [mixture["initial_arrangement"]]
            config["initial_arrangement"] = arrangements[0]
            if arrangements[0] in ("predicted_below", "predicted_above"):
                config["warm_start_shift"] = start_shift(mixture["bracket"], arrangements[0])
        if any(a.startswith(("predicted", "targeted")) for a in arrangements):
            config["continuum"] = {"b": scene["continuum"]["b"], "c": scene["continuum"]["c"]}
        if any(a.startswith("targeted") for a in arrangements):
            # the targeted starts' prediction (analysis.dem.targeted): the fitted rheology and
            # the c(phi) of the tracer fit the scene takes its c from, where it has them
            if scene.get("rheology_from"):
                config["continuum"]["rheology"] = scene["rheology_from"]
            if scene.get("drag_from"):
                law = drag_law(PROJECT / PurePosixPath(scene["drag_from"]).parent
                               / "coefficients.json")
                if law is not None:
                    config["continuum"]["c_of_phi"] = law
    return copy.deepcopy(config)


def workflow_path(path, workdir=None) -> str:
    """A repository file (``path`` from :data:`PROJECT`, or absolute) as the workflow names a
    job's input: relative to the working directory ``workdir`` (the current one) where it lies
    inside it, so that Snakemake's record of the job's inputs holds in every checkout (a pack
    unpacked into a clone at another path reruns no finished case: with absolute names its
    "set of input files" had changed); absolute where it lies outside (a test's working
    directory)."""
    full = (PROJECT / path).resolve()
    base = Path(workdir if workdir is not None else Path.cwd()).resolve()
    try:
        return str(full.relative_to(base))
    except ValueError:
        return str(full)


def published_fields(folder: Path, study: str, case: str) -> Path:
    """The fields file of ``case`` of ``study`` in a folder a scene was published to."""
    return Path(folder) / study / case / "fields.nc"


def extension_problems(where: str, scene: dict) -> list[str]:
    """What is wrong with ``extend_equilibration`` or ``end_equilibration`` ({case: cap}): a
    case the scene does not have, an extension not above the scene's cap (nothing to
    continue), an end not below it or not past ``protocol.min_equilibration_time``, a case
    in both, or a published case that is adopted, not rerun (its run would never start)."""
    study_of = {c.name: study for study, cases in scene_cases(scene).items() for c in cases}
    names = set(study_of)
    protocol = scene["protocol"]
    cap = float(protocol.get("max_equilibration_time", math.inf))
    least = float(protocol.get("min_equilibration_time", 0.0))
    rerun = set(scene.get("rerun_published") or [])
    problems = []
    extended = scene.get("extend_equilibration") or {}
    ended = scene.get("end_equilibration") or {}
    for both in sorted(set(extended) & set(ended)):
        problems.append(f"{where}: {both} is in both extend_equilibration and "
                        "end_equilibration; give it one cap")
    for setting, caps in (("extend_equilibration", extended), ("end_equilibration", ended)):
        key = f"{where}.{setting}"
        for case, value in sorted(caps.items()):
            if case not in names:
                problems.append(f"{key}: {case} is not among the scene's cases "
                                f"({', '.join(sorted(names))})")
                continue
            if setting == "extend_equilibration" and float(value) <= cap:
                problems.append(f"{key}.{case}: {value:g} (d/g)^0.5 does not raise the scene's "
                                f"cap protocol.max_equilibration_time = {cap:g}; a continued "
                                "run needs a longer one")
            if setting == "end_equilibration" and not least < float(value) < cap:
                problems.append(f"{key}.{case}: {value:g} (d/g)^0.5 is not between the "
                                f"scene's min_equilibration_time {least:g} and its cap "
                                f"{cap:g}; an ended run stops before the cap (to run longer: "
                                "extend_equilibration)")
            if scene.get("adopt_from") and case not in rerun and published_fields(
                    PROJECT / scene["adopt_from"], study_of[case], case).is_file():
                problems.append(f"{key}.{case}: published in {scene['adopt_from']} and "
                                "adopted; name it in rerun_published too, or it never runs again")
    return problems


def retarget_file(bracket: dict, case: str) -> str | None:
    """The retarget record of ``case`` (``<bracket.retarget_from>/<case>.json``, from the
    repository root; :func:`analysis.dem.targeted.retarget_record`) where there is one."""
    folder = bracket.get("retarget_from")
    if not folder:
        return None
    path = PurePosixPath(folder) / f"{case}.json"
    return str(path) if (PROJECT / path).is_file() else None


#: the fields attribute of each sweep variable a bracket's misses may be fitted along
ALONG_ATTRIBUTES = {"theta_deg": "theta_deg", "mass_ratio": "mass_ratio",
                    "heavy_fraction": "heavy_fraction_total"}


def target_along_problems(where: str, bracket: dict) -> list[str]:
    """What is wrong with ``bracket.target_along``: not a sweep variable, or fewer than two
    distinct values of it among the ``target_from`` mixtures (read from their attributes;
    a line through one value is no line)."""
    along = bracket.get("target_along")
    if along is None:
        return []
    key = f"{where}.studies.mixture.bracket.target_along"
    if along not in ALONG_ATTRIBUTES:
        return [f"{key}: {along!r} is not one of {sorted(ALONG_ATTRIBUTES)}"]
    values = set()
    for path in bracket.get("target_from") or []:
        if (PROJECT / path).is_file():
            with xr.open_dataset(PROJECT / path) as ds:
                values.add(float(ds.attrs.get(ALONG_ATTRIBUTES[along], math.nan)))
    if len(values) < 2:
        return [f"{key}: {along}: the mixtures of target_from have {len(values)} distinct "
                f"value(s) {sorted(values)}; a line of the misses needs two (add a certified "
                "mixture at another value, or leave target_along unset for their mean)"]
    return []


def retarget_problems(where: str, bracket: dict, targeted: list, cases: set) -> list[str]:
    """What is wrong with ``bracket.retarget_from``: set without targeted starts, not a
    folder, or a record there that is not JSON or names no mixture of the scene (``cases``)."""
    folder = bracket.get("retarget_from")
    if not folder:
        return []
    key = f"{where}.studies.mixture.bracket.retarget_from"
    if not targeted:
        return [f"{key}: set, but no start is targeted (targeted_over, targeted_under)"]
    path = PROJECT / folder
    if not path.is_dir():
        return [f"{key}: {folder} is not a folder (of retarget records <case>.json, from the "
                "repository root)"]
    problems = []
    for record in sorted(path.glob("*.json")):
        try:
            document = json.loads(record.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            problems.append(f"{key}: {record.name} is not valid JSON ({error})")
            continue
        if record.stem not in cases:
            problems.append(f"{key}: {record.name} is the record of {record.stem}, which is not "
                            "a mixture of this scene")
        elif document.get("case") != record.stem:
            problems.append(f"{key}: {record.name} holds the record of "
                            f"{document.get('case')!r}, not of {record.stem}")
    return problems


def drag_law(coefficients_file) -> dict | None:
    """The fitted c(φ) of a tracer fit's ``coefficients.json`` as plain numbers
    (:meth:`analysis.fits.drag.DragCoefficientModel.law`), None where it is a constant."""
    law = DragCoefficientModel(read_coefficients(coefficients_file)).law()
    return None if law is None else law.as_dict()


def case_configs(scene: dict) -> dict[str, dict[str, dict]]:
    """Every case of the scene: ``{study: {case name: case_config}}``."""
    return {study: {spec.name: case_config(scene, spec) for spec in specs}
            for study, specs in scene_cases(scene).items()}


def _sweep_points(block: dict, keys: tuple[str, ...]):
    lists = [block.get(k) for k in keys]
    return list(itertools.product(*lists))


def scene_cases(scene: dict) -> dict[str, list[CaseSpec]]:
    """Cases of every study of the scene (each list sorted, without duplicates)."""
    friction_default = scene["contact"]["friction"]
    studies = scene.get("studies", {})
    cases: dict[str, list[CaseSpec]] = {}
    if "base" in studies:
        found = {}
        for block in studies["base"]["sweeps"]:
            for theta, mu in _sweep_points({"friction": [friction_default], **block},
                                           ("theta_deg", "friction")):
                spec = CaseSpec("base", float(theta), float(mu))
                found[spec.name] = spec
        cases["base"] = sorted(found.values(), key=lambda c: (c.friction, c.theta_deg))
    if "mixture" in studies:
        found = {}
        for block in studies["mixture"]["sweeps"]:
            for theta, m, f in _sweep_points(block,
                                             ("theta_deg", "mass_ratio", "heavy_fraction")):
                spec = CaseSpec("mixture", float(theta), friction_default, float(m), float(f))
                found[spec.name] = spec
        cases["mixture"] = sorted(found.values(), key=lambda c: (c.theta_deg, c.mass_ratio,
                                                                  c.heavy_fraction))
    if "tracer" in studies:
        found = {}
        for block in studies["tracer"]["sweeps"]:
            record_time, runs = block.get("record_time"), block.get("runs")
            for theta, m, y0 in _sweep_points(block,
                                              ("theta_deg", "mass_ratio", "tracer_height")):
                spec = CaseSpec("tracer", float(theta), friction_default, float(m),
                                tracer_height=float(y0),
                                record_time=None if record_time is None else float(record_time),
                                runs=None if runs is None else int(runs))
                found.setdefault(spec.name, spec)
        cases["tracer"] = sorted(found.values(), key=lambda c: (c.theta_deg, c.mass_ratio,
                                                                 c.tracer_height))
    return cases


def tracers_per_run(scene: dict) -> int:
    """Tracers per run: as dilute as the paper's 16 per 20 d × 20 d unless configured."""
    configured = scene["studies"]["tracer"].get("per_run")
    if configured:
        return int(configured)
    area = scene["box"]["length_x"] * scene["box"]["length_z"]
    return max(1, int(round(paper.TRACERS_PER_AREA.value * area)))


def _schema_problem(error) -> str:
    """One JSON-schema error as 'key: value - what is allowed (description)'."""
    path = ".".join(str(p) for p in error.absolute_path) or "(top level)"
    description = error.schema.get("description") if isinstance(error.schema, dict) else None
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = [k for k in error.instance if k not in error.schema.get("properties", {})]
        return (f"{path}: unknown key(s) {', '.join(map(repr, extra))}; allowed keys are "
                f"{', '.join(allowed)}")
    text = f"{path}: {error.message}"
    if description:
        text += f" ({description})"
    return text


def config_problems(config: dict, schema: dict) -> list[str]:
    """Every problem of a configuration: all schema violations, then, for schema-valid
    scenes, every semantic problem (:func:`validate_scene`), and an unknown scene name."""
    import jsonschema  # noqa: PLC0415 - only needed when validating

    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    problems = [_schema_problem(e) for e in errors]
    broken = {str(e.absolute_path[1]) for e in errors
              if len(e.absolute_path) > 1 and e.absolute_path[0] == "scenes"}
    scenes = config.get("scenes") if isinstance(config.get("scenes"), dict) else {}
    for name, scene in scenes.items():
        if name not in broken and isinstance(scene, dict):
            problems += validate_scene(name, scene)
    name = config.get("scene", "quick")
    if scenes and name not in scenes:
        problems.append(f"scene: unknown scene '{name}'; defined scenes are "
                        f"{', '.join(sorted(scenes))}")
    return problems


def validate_scene(name: str, scene: dict) -> list[str]:
    """Every problem of a scene that the JSON schema cannot express (empty if fine)."""
    problems = []
    where = f"scenes.{name}"
    studies = scene.get("studies") or {}
    if not studies:
        problems.append(f"{where}.studies: the scene runs no study; give at least one of "
                        f"{', '.join(STUDIES)}")
    lo, hi = FLOWING_RANGE_DEG
    for study, spec in studies.items():
        for i, block in enumerate(spec.get("sweeps", [])):
            for key, values in block.items():
                if isinstance(values, list) and len(values) != len(set(values)):
                    problems.append(f"{where}.studies.{study}.sweeps[{i}].{key}: duplicate "
                                    f"values {values}; each case must be listed once")
            for theta in block.get("theta_deg", []):
                if not lo < theta < hi:
                    problems.append(
                        f"{where}.studies.{study}.sweeps[{i}].theta_deg: {theta} is outside "
                        f"the flowing range ({lo}°, {hi}°) of the table-2 rheology "
                        f"(μ(θ) = tanθ/(1 − a tanθ) between μs and μm, φ(I) > 0)")
            for m in block.get("mass_ratio", []):
                if m <= 0:
                    problems.append(f"{where}.studies.{study}.sweeps[{i}].mass_ratio: {m} must "
                                    f"be > 0 (mass of a heavy particle in units of m_L)")
                elif m < 1:
                    problems.append(
                        f"{where}.studies.{study}.sweeps[{i}].mass_ratio: {m} < 1; the 'heavy' "
                        f"species must be the heavier one (m_H >= 1): swap the species and use "
                        f"m_H = {1 / m:g} with f_T -> 1 - f_T")
            for f in block.get("heavy_fraction", []):
                if not 0 <= f <= 1:
                    problems.append(f"{where}.studies.{study}.sweeps[{i}].heavy_fraction: {f} "
                                    f"must lie in [0, 1] (number fraction of heavy particles)")
    window = (scene.get("analysis") or {}).get("msd_strain_window")
    if isinstance(window, list) and len(window) == 2 and all(isinstance(v, (int, float)) for v in window):
        if not window[0] < window[1]:
            problems.append(f"{where}.analysis.msd_strain_window: {window} must be [min, max] with "
                            f"min < max (strains of the MSD fit)")
    protocol = scene.get("protocol", {})
    if protocol:
        if protocol.get("min_equilibration_time", 0) > protocol.get("max_equilibration_time", math.inf):
            problems.append(f"{where}.protocol.min_equilibration_time: "
                            f"{protocol['min_equilibration_time']} exceeds max_equilibration_time "
                            f"{protocol['max_equilibration_time']}")
        block_time = protocol.get("production_time", math.inf) / max(protocol.get("n_blocks", 1), 1)
        if protocol.get("sample_interval", 0) > block_time:
            problems.append(f"{where}.protocol.sample_interval: {protocol['sample_interval']} is "
                            f"longer than one averaging block ({block_time:g} (d/g)^0.5)")
        if protocol.get("msd_fit_start", 0) >= protocol.get("msd_max_lag", math.inf):
            problems.append(f"{where}.protocol.msd_fit_start: {protocol['msd_fit_start']} must be "
                            f"below msd_max_lag {protocol['msd_max_lag']}")
        if protocol.get("msd_max_lag", 0) > block_time:
            problems.append(f"{where}.protocol.msd_max_lag: {protocol['msd_max_lag']} is longer "
                            f"than one averaging block ({block_time:g} (d/g)^0.5)")
    mixture = studies.get("mixture") or {}
    if mixture.get("certification") == "bracket":
        starts = (mixture.get("bracket") or {}).get("starts", ["predicted_below", "predicted_above"])
        if len(set(starts)) != len(starts):
            problems.append(f"{where}.studies.mixture.bracket.starts: {starts} are the same "
                            f"start twice; a bracket needs two different starts")
        bracket = mixture.get("bracket") or {}
        targeted = [s for s in starts if s.startswith("targeted")]
        if targeted and sorted(targeted) != ["targeted_over", "targeted_under"]:
            problems.append(f"{where}.studies.mixture.bracket.starts: {starts}: a targeted start "
                            "needs its partner on the other side (targeted_over with "
                            "targeted_under)")
        for path in bracket.get("target_from") or []:
            if not targeted:
                problems.append(f"{where}.studies.mixture.bracket.target_from: set, but no start "
                                "is targeted (targeted_over, targeted_under)")
                break
            if not (PROJECT / path).is_file():
                problems.append(f"{where}.studies.mixture.bracket.target_from: {path} does not "
                                "exist (the fields.nc of a certified mixture, from the "
                                "repository root)")
        problems += target_along_problems(where, bracket)
        problems += retarget_problems(where, bracket, targeted,
                                      {spec.name for spec in scene_cases(scene).get("mixture", [])}
                                      if bracket.get("retarget_from") else set())
        for i, block in enumerate(mixture.get("sweeps", [])):
            for f in block.get("heavy_fraction", []):
                if f in (0, 1):
                    problems.append(
                        f"{where}.studies.mixture.sweeps[{i}].heavy_fraction: {f} is one "
                        f"species only, which has no segregated state to bracket; use "
                        f"0 < f_T < 1 or certification: one_sided")
    if scene.get("drag_from") is not None:
        if "tracer" in studies:
            problems.append(f"{where}.drag_from: the scene has a tracer study, which fits its own c; "
                            f"drop drag_from or the tracer study")
        elif not (PROJECT / scene["drag_from"]).is_file():
            problems.append(f"{where}.drag_from: {scene['drag_from']} does not exist (a drag fit, "
                            f"fits/drag.nc, of a published scene, from the repository root)")
    if scene.get("rheology_from") is not None:
        path = PROJECT / scene["rheology_from"]
        if not path.is_file():  # (unused, but still checked, in a scene without mixtures)
            problems.append(f"{where}.rheology_from: {scene['rheology_from']} does not exist (a "
                            "rheology fit, fits/rheology.json, of a published scene, from the "
                            "repository root)")
        else:
            try:
                read_rheology_file(path)
            except RheologyFileError as error:
                problems.append(f"{where}.rheology_from: {error}")
    if scene.get("boundary_layers_from") is not None:
        cases = scene_cases(scene)
        own = {(c.theta_deg, c.friction) for c in cases.get("base", [])}
        missing = sorted({boundary_flow_path(scene["boundary_layers_from"], c) for c in cases.get("mixture", [])
                          if (c.theta_deg, c.friction) not in own
                          and not (PROJECT / boundary_flow_path(scene["boundary_layers_from"], c)).is_file()})
        if not (PROJECT / scene["boundary_layers_from"]).is_dir():
            problems.append(f"{where}.boundary_layers_from: {scene['boundary_layers_from']} is not a "
                            "folder (the base flows of a published scene, e.g. reference/base)")
        elif missing:
            problems.append(f"{where}.boundary_layers_from: no base flow at a mixture's inclination and "
                            f"friction: {', '.join(missing)} missing (publish a base flow there, or drop "
                            "the mixture)")
    if scene.get("flow_series_from") is not None \
            and not (PROJECT / scene["flow_series_from"]).is_dir():
        problems.append(f"{where}.flow_series_from: {scene['flow_series_from']} is not a folder "
                        "(the flow series of reruns, python -m analysis.campaign flow-series)")
    rerun = scene.get("rerun_published") or []
    if rerun:
        names = {c.name for cases in scene_cases(scene).values() for c in cases}
        unknown = [c for c in rerun if c not in names]
        if not scene.get("adopt_from"):
            problems.append(f"{where}.rerun_published: set, but the scene adopts nothing "
                            "(no adopt_from)")
        if unknown:
            problems.append(f"{where}.rerun_published: {', '.join(unknown)} not among the "
                            f"scene's cases ({', '.join(sorted(names))})")
    problems += extension_problems(where, scene)
    if "tracer" in studies:
        tracer = studies["tracer"]
        height = studies.get("base", {}).get("height")
        for i, block in enumerate(tracer.get("sweeps", [])):
            for y0 in block.get("tracer_height", []):
                if height is not None and not 1.0 <= y0 <= height - 1.0:
                    problems.append(f"{where}.studies.tracer.sweeps[{i}].tracer_height: {y0} "
                                    f"is outside the layer; it must lie in [1, {height - 1:g}] d "
                                    f"(base height {height:g} d)")
        runs_of: dict[str, set] = {}
        for block in tracer.get("sweeps", []):
            runs = block.get("runs", tracer.get("runs"))
            for theta, m, y0 in _sweep_points(block, ("theta_deg", "mass_ratio", "tracer_height")):
                name = CaseSpec("tracer", float(theta), 0.0, float(m), tracer_height=float(y0),
                                record_time=block.get("record_time")).name
                runs_of.setdefault(name, set()).add(runs)
        for name, runs in sorted(runs_of.items()):
            if len(runs) > 1:
                problems.append(f"{where}.studies.tracer.sweeps: the tracer case {name} is in "
                                f"two sweeps with different runs ({', '.join(map(str, sorted(runs)))}); "
                                f"give it once, or the same runs in both")
        if "base" not in studies:
            problems.append(f"{where}.studies.tracer: tracer cases start from the steady base "
                            f"flow; add a 'base' study with the same inclinations")
        else:
            try:
                cases = scene_cases(scene)
                base_names = {c.name for c in cases["base"]}
                for case in cases["tracer"]:
                    if case.base_case not in base_names:
                        problems.append(
                            f"{where}.studies.tracer: θ = {fmt(case.theta_deg)}° needs the base "
                            f"case {case.base_case} (μp = {fmt(case.friction)}); add θ = "
                            f"{fmt(case.theta_deg)} to the base sweeps")
            except (KeyError, TypeError):
                pass
        if tracer.get("per_run") is None and "box" in scene:
            area = scene["box"]["length_x"] * scene["box"]["length_z"]
            if paper.TRACERS_PER_AREA.value * area < 0.5:
                problems.append(f"{where}.box: {area:g} d² holds less than half a tracer at the "
                                f"paper's dilution; set studies.tracer.per_run explicitly")
    return problems
