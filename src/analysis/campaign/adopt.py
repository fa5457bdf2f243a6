"""Published cases adopted as finished outputs: a published scene grows in a fresh clone.

A scene with ``adopt_from: <folder>`` (a folder it was published to, e.g.
``reference_mixtures``) takes every mixture published there as finished: in a fresh clone,
or after the protocol's own parameters changed, its ``results/<scene>/mixture/<case>/fields.nc``
is a copy of the published ``<folder>/mixture/<case>/fields.nc`` (rule ``adopt_mixture``)
instead of a new DEM run, and the case keeps the configuration it was run with (recorded at
publishing in ``<folder>/cases.json``), so that only a new case and the rules below it run.

The record is checked against each fields file (its case name and point, its seed, its
protocol and, for a bracket, its starts and precisions): a record that does not describe
the file it sits beside is refused before any job is scheduled.
"""

from __future__ import annotations

import filecmp
import json
import math
from pathlib import Path

import xarray as xr

from analysis.campaign.config import PROJECT, case_configs, published_fields

#: the record of the published cases' configurations, in the published folder
CASES_FILE = "cases.json"
#: studies whose published cases are adopted (the expensive ones: hours per mixture)
ADOPTED_STUDIES = ("mixture",)


class AdoptionError(ValueError):
    """A published case cannot be adopted: its record is missing or does not describe it."""


def write_record(folder, configs: dict[str, dict[str, dict]], replace=()) -> Path:
    """``<folder>/cases.json``: the configuration of every case of ``configs`` ({study:
    {case: case_config}}) whose fields file the folder holds, merged into what the record
    already holds (a case published earlier keeps its record, but for the cases named in
    ``replace``: run again, their new configuration replaces the old)."""
    folder = Path(folder)
    path = folder / CASES_FILE
    record = json.loads(path.read_text()) if path.exists() else {}
    for study in ADOPTED_STUDIES:
        for case, config in (configs.get(study) or {}).items():
            if published_fields(folder, study, case).exists():
                if case in replace:
                    record.setdefault(study, {})[case] = config
                else:
                    record.setdefault(study, {}).setdefault(case, config)
    path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    return path


def _close(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return str(a) == str(b)


def record_problems(config: dict, attrs: dict) -> list[str]:
    """Where a recorded case configuration disagrees with its fields file's attributes."""
    point = config["case"]
    expected = {"case": config["name"], "theta_deg": point["theta_deg"],
                "mass_ratio": point.get("mass_ratio", 1.0),
                "heavy_fraction_total": point.get("heavy_fraction", 0.0),
                "seed": config["seed"], "length_x": config["box"]["length_x"],
                "length_z": config["box"]["length_z"], "friction": config["contact"]["friction"],
                **{f"protocol_{k}": v for k, v in config["protocol"].items()}}
    bracket = config.get("bracket") or {}
    if bracket:
        expected.update(bracket_starts=", ".join(bracket["starts"]),
                        bracket_precision=bracket["precision"],
                        bracket_separation_precision=bracket["separation_precision"])
    return [f"{key}: recorded {value!r}, the fields file holds {attrs[key]!r}"
            for key, value in expected.items()
            if key in attrs and not _close(value, attrs[key])] + [
        f"{key}: recorded, but the fields file has no such attribute"
        for key in ("case", "theta_deg", "seed") if key not in attrs]


def adopted_cases(scene: dict, configs: dict[str, dict[str, dict]], root=PROJECT) -> dict:
    """{study: {case: (published fields path, recorded configuration)}} of the scene's cases
    that its ``adopt_from`` folder (from the repository root, like every path of a scene)
    holds; :class:`AdoptionError` for a published case without a record, or one whose record
    does not describe its fields file."""
    folder = scene.get("adopt_from")
    if not folder:
        return {}
    base = Path(root) / folder
    record_path = base / CASES_FILE
    record = json.loads(record_path.read_text()) if record_path.exists() else {}
    adopted, rerun = {}, set(scene.get("rerun_published") or [])
    for study in ADOPTED_STUDIES:
        for case in configs.get(study) or {}:
            fields = published_fields(base, study, case)
            if not fields.exists() or case in rerun:  # rerun_published: runs again
                continue
            config = (record.get(study) or {}).get(case)
            if config is None:
                raise AdoptionError(f"adopt_from: {fields} is published but {record_path} holds "
                                    f"no configuration for {study} case {case}; publish it "
                                    "again (python -m analysis.campaign publish --with-fields)")
            with xr.open_dataset(fields) as ds:
                problems = record_problems(config, dict(ds.attrs))
            if problems:
                raise AdoptionError(f"adopt_from: the record of {study} case {case} in "
                                    f"{record_path} does not describe {fields}: "
                                    + "; ".join(problems))
            adopted.setdefault(study, {})[case] = (str(fields), config)
    return adopted


def runs_again(scene: dict, study: str, case: str, results, root=PROJECT) -> bool:
    """Whether a case named in the scene's ``rerun_published`` still has to run: its fields
    file under ``results`` (``results/<scene>``) is missing or is the adopted copy of the
    published one (byte for byte), which Snakemake replaces once the case is named."""
    if case not in set(scene.get("rerun_published") or []):
        return False
    fields = Path(results) / study / case / "fields.nc"
    published = published_fields(Path(root) / scene.get("adopt_from", ""), study, case)
    return (not fields.exists()
            or (published.exists() and filecmp.cmp(fields, published, shallow=False)))


def effective_case_configs(scene: dict, root=PROJECT) -> tuple[dict, dict]:
    """The scene's case configurations with every adopted case's recorded one in its place,
    and the adopted cases (:func:`adopted_cases`): what the workflow's jobs receive."""
    configs = case_configs(scene)
    adopted = adopted_cases(scene, configs, root=root)
    for study, cases in adopted.items():
        for case, (_, config) in cases.items():
            configs[study][case] = config
    return configs, adopted


def finished_cases(cases: dict, adopted: dict, results) -> dict:
    """``cases`` ({study: {case: spec}}) restricted to those finished: adopted, or with a
    fields file under ``results`` (a scene's ``results/<scene>``); a tracer case also needs
    its base flow finished (``--config finished_only=true``)."""
    done = {study: {name: spec for name, spec in specs.items()
                    if name in adopted.get(study, {})
                    or (Path(results) / study / name / "fields.nc").exists()}
            for study, specs in cases.items()}
    if "tracer" in done:
        done["tracer"] = {name: spec for name, spec in done["tracer"].items()
                          if spec.base_case in done.get("base", {})}
    return done
