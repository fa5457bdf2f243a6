"""One home for every default: the configuration schema, and the paper's numbers in
:mod:`analysis.core.paper`.

The driver's and the analysis' dataclasses carry defaults too (so that they can be built
without a configuration); each must equal the schema's.  A key the schema leaves without a
default (so that adding it does not change the recorded parameters of finished DEM cases)
states the value used when it is unset as ``unset: <value>`` in its description, and the
dataclass default must be that value.
"""

import ast
import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from analysis.core import paper
from analysis.core.contact import ContactModel
from analysis.dem.case import Protocol, TracerSetup
from analysis.fields.finished_cases import AnalysisSettings

PROJECT = Path(__file__).resolve().parents[1]
SCENE = yaml.safe_load((PROJECT / "workflow/schemas/config.schema.yaml").read_text())["$defs"][
    "scene"]
SECTIONS = {
    ContactModel: SCENE["properties"]["contact"],
    Protocol: SCENE["properties"]["protocol"],
    TracerSetup: SCENE["properties"]["studies"]["properties"]["tracer"],
    AnalysisSettings: SCENE["properties"]["analysis"],
}
#: fields that the configuration sets elsewhere: the tracer height is a sweep value, b and c
#: of the analysis are the scene's continuum b and c
ELSEWHERE = {(TracerSetup, "height"): "studies.tracer.sweeps[].tracer_height",
             (AnalysisSettings, "drag_coefficient"): "continuum.c",
             (AnalysisSettings, "diffusivity_slope"): "continuum.b"}
UNSET = re.compile(r"unset: ([-+0-9.eE]+)")


def schema_default(section: dict, name: str):
    """(has a default, the value): the schema's default, or the ``unset:`` value."""
    entry = section["properties"][name]
    if "default" in entry:
        return True, entry["default"]
    match = UNSET.search(entry.get("description", ""))
    return (True, float(match.group(1))) if match else (False, None)


@pytest.mark.parametrize("cls", list(SECTIONS), ids=lambda c: c.__name__)
def test_every_field_of_the_dataclass_is_configurable(cls):
    names = set(SECTIONS[cls]["properties"])
    missing = [f.name for f in dataclasses.fields(cls)
               if f.name not in names and (cls, f.name) not in ELSEWHERE]
    assert missing == [], f"{cls.__name__} fields not in the schema: {missing}"


@pytest.mark.parametrize("cls", list(SECTIONS), ids=lambda c: c.__name__)
def test_dataclass_defaults_equal_the_schema(cls):
    section = SECTIONS[cls]
    required = set(section.get("required", ()))
    for f in dataclasses.fields(cls):
        if (cls, f.name) in ELSEWHERE or f.name in required:
            continue
        has, value = schema_default(section, f.name)
        if not has:
            assert f.default is None, (f"{cls.__name__}.{f.name}: the schema has no default, "
                                       f"so the dataclass default must be None (unset)")
            continue
        assert f.default == value, f"{cls.__name__}.{f.name}: {f.default!r} != schema {value!r}"


def test_unset_continuum_coefficients_are_the_papers(tmp_path):
    """b and c have no schema default: an unset one is the paper's, from analysis.core.paper."""
    from analysis.campaign.config import load_config

    config = yaml.safe_load((PROJECT / "config.yaml").read_text())
    scene = config["scenes"]["test"]
    scene.pop("continuum")
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    filled = load_config(path)["scenes"]["test"]["continuum"]
    assert filled == {"b": paper.DIFFUSIVITY_SLOPE.value, "c": paper.DRAG_COEFFICIENT.value}
    assert AnalysisSettings().diffusivity_slope == paper.DIFFUSIVITY_SLOPE.value
    assert AnalysisSettings().drag_coefficient == paper.DRAG_COEFFICIENT.value


def literal_paper_coefficients(path: Path) -> list[str]:
    """Where ``path`` types the paper's b (0.041) or gives c = 3 as a default."""
    found = []
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and node.value == paper.DIFFUSIVITY_SLOPE.value:
            found.append(f"{path.name}:{node.lineno}: b = {node.value}")
        if isinstance(node, ast.arguments):
            named = node.args[-len(node.defaults):] if node.defaults else []
            pairs = list(zip(named, node.defaults)) + list(zip(node.kwonlyargs, node.kw_defaults))
            for arg, default in pairs:
                if arg.arg in ("c", "drag_coefficient") and isinstance(default, ast.Constant) \
                        and default.value == paper.DRAG_COEFFICIENT.value:
                    found.append(f"{path.name}:{default.lineno}: {arg.arg} = {default.value}")
        if isinstance(node, ast.keyword) and node.arg in ("c", "drag_coefficient") \
                and isinstance(node.value, ast.Constant) \
                and node.value.value == paper.DRAG_COEFFICIENT.value:
            found.append(f"{path.name}:{node.lineno}: {node.arg}={node.value.value}")
    return found


def test_the_papers_b_and_c_are_typed_only_in_the_paper_module():
    code = [p for folder in ("src", "workflow", "benchmarks")
            for p in (PROJECT / folder).rglob("*.py") if p.name != "paper.py"]
    found = [hit for p in code for hit in literal_paper_coefficients(p)]
    assert found == []


def test_the_literal_check_sees_a_typed_coefficient(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f(b=0.041, *, c=3.0):\n    return g(c=3.0)\n")
    assert len(literal_paper_coefficients(probe)) == 3
