# Configuration checks, case tables and input functions shared by the rule files.
import yaml
from snakemake.utils import validate

from analysis.campaign import SceneError, config_problems, fmt, get_scene, scene_cases

# every problem at once (schema and semantics), before any job is scheduled
with open(workflow.source_path("../schemas/config.schema.yaml")) as _schema:
    _problems = config_problems(config, yaml.safe_load(_schema))
if _problems:
    raise SceneError(_problems)
validate(config, schema="../schemas/config.schema.yaml")  # fills the schema's defaults
SCENE_NAME, SCENE = get_scene(config)
CASES = {study: {case.name: case for case in cases} for study, cases in scene_cases(SCENE).items()}
RESULTS = f"results/{SCENE_NAME}"


wildcard_constraints:
    case=r"theta[0-9.]+_[A-Za-z0-9._]+",


def base_packing_file(wildcards=None):
    box = SCENE["box"]
    thickness = SCENE.get("base_thickness", 1.2)
    return (f"resources/base/base_Lx{fmt(box['length_x'])}_Lz{fmt(box['length_z'])}"
            f"_t{fmt(thickness)}_seed{SCENE['seed']}.npz")


def case_spec(study):
    """Params function: the CaseSpec of a case as a plain dict."""

    def spec(wildcards):
        case = CASES[study][wildcards.case]
        return dict(study=case.study, theta_deg=case.theta_deg, friction=case.friction,
                    mass_ratio=case.mass_ratio, heavy_fraction=case.heavy_fraction,
                    tracer_height=case.tracer_height)

    return spec


def tracer_base_case(wildcards):
    return CASES["tracer"][wildcards.case].base_case


def all_targets():
    targets = []
    for study, cases in CASES.items():
        targets += [f"{RESULTS}/{study}/{name}/fields.nc" for name in cases]
    targets += [f"{RESULTS}/tracer/{name}/tracers.nc" for name in CASES.get("tracer", {})]
    targets += [f"{RESULTS}/continuum/{name}/prediction.nc" for name in CASES.get("mixture", {})]
    if SCENE.get("stability"):
        targets.append(f"{RESULTS}/stability/stability.nc")
    targets += analysis_targets()  # fits, comparison, figures (workflow/rules/analysis_inputs.smk)
    return targets
