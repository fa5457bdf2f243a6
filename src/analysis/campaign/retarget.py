"""A targeted pair that could not straddle its steady state, retargeted from its own record.

``python -m analysis.campaign retarget --scene <scene> --case <case>`` reads the two starts'
last committed checkpoints of a bracketed mixture that is stopped (packed, or stopped on a
signal), writes the record of :func:`analysis.dem.targeted.retarget_record` — the powered
straddle test's verdict, each start's target, first and current Δy/ȳ and offset, its whole
Δy/ȳ series, and the estimate r̂ the pair gives — into the scene's
``bracket.retarget_from`` folder as ``<case>.json`` (commit it: it is an input of the new
pair, and the record of the failed one), and moves the checkpoints aside to
``results/<scene>/abandoned/mixture/<case>/<time>/`` (they were written for the old targets,
which a resumed run would refuse).  The next ``snakemake`` run of the case starts a new
pair aimed at r̂ (1 ± ``target_offset``).  A case retargeted again keeps its earlier
records under ``previous``.  ``--published`` does the same from a case's published,
uncertified fields file (its checkpoints gone): the record takes effect once the case is
named in ``rerun_published``.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from analysis.campaign.adopt import effective_case_configs
from analysis.campaign.config import PROJECT, case_configs
from analysis.dem.bracket import straddle_segments
from analysis.dem.checkpoint import UTC_STAMP, read_committed_state
from analysis.dem.targeted import TargetError, published_retarget_record, retarget_record


class RetargetError(ValueError):
    """A case cannot be retargeted (not a pending bracketed mixture of the scene, no
    ``retarget_from`` folder, or its pair gives no side; see the message)."""


def retarget_case(scene_name: str, scene: dict, case: str, results: Path,
                  root: Path = PROJECT, clock=time.gmtime) -> tuple[Path, Path, dict]:
    """Write the retarget record of ``case`` and move its checkpoints aside; returns (the
    record's path, where the checkpoints went, the record).  ``results`` is the scene's
    results folder (``results/<scene>``)."""
    configs, adopted = effective_case_configs(scene, root=root)
    mixtures = configs.get("mixture", {})
    if case not in mixtures:
        raise RetargetError(f"scene {scene_name} has no mixture {case!r}; its mixtures are "
                            f"{', '.join(mixtures) or '(none)'}")
    if case in adopted.get("mixture", {}):
        raise RetargetError(f"{case} is published and adopted from {adopted['mixture'][case][0]}; "
                            "name it in rerun_published to run it again")
    config = mixtures[case]
    folder = (scene["studies"]["mixture"].get("bracket") or {}).get("retarget_from")
    if not folder:
        raise RetargetError(f"scene {scene_name} sets no studies.mixture.bracket.retarget_from "
                            "(the folder the record goes to, e.g. reference_mixtures/retarget)")
    directory = Path(results) / "checkpoints" / "mixture" / case
    states = {start: read_committed_state(directory / start)
              for start in config["bracket"]["starts"] if (directory / start).is_dir()}
    if (Path(results) / "mixture" / case / "fields.nc").exists():
        raise RetargetError(f"{case} has finished ({results}/mixture/{case}/fields.nc): its "
                            "verdict is in its fields file; nothing to retarget")
    if not directory.is_dir():
        raise RetargetError(f"{case} has no checkpoints under {directory} (is {results} the "
                            f"scene's results folder, results/{scene_name}?); a pair is "
                            "retargeted from the checkpoints of its stopped or unpacked run")
    try:
        record = retarget_record(config, states, straddle_segments(config["bracket"]))
    except TargetError as error:
        raise RetargetError(str(error)) from error
    stamp = time.strftime(UTC_STAMP, clock())
    target = Path(root) / folder / f"{case}.json"
    record["written"] = stamp
    record["equilibration_time"] = (max(s["segments"] for s in record["starts"].values())
                                    * record["segment_time"])
    moved = Path(results) / "abandoned" / "mixture" / case / stamp
    moved.parent.mkdir(parents=True, exist_ok=True)
    partial = _write_record(target, record, target.with_suffix(".json.partial"))
    shutil.move(str(directory), str(moved))
    partial.replace(target)  # the record appears only once the checkpoints are out of the way
    return target, moved, record


def _write_record(target: Path, record: dict, path: Path) -> Path:
    """Write ``record`` (plain JSON) to ``path``, keeping the record already at ``target``, if
    any, and its own earlier ones under ``previous``; returns ``path``."""
    if target.exists():
        earlier = json.loads(target.read_text())
        record["previous"] = earlier.pop("previous", []) + [earlier]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1, allow_nan=False) + "\n")
    return path


def retarget_published(scene_name: str, scene: dict, case: str, root: Path = PROJECT,
                       clock=time.gmtime) -> tuple[Path, dict]:
    """Write the retarget record of ``case`` from its published, uncertified fields file in
    the scene's ``adopt_from`` folder (:func:`analysis.dem.targeted.published_retarget_record`);
    the record takes effect once the case is named in ``rerun_published``."""
    folder = (scene["studies"]["mixture"].get("bracket") or {}).get("retarget_from")
    published = scene.get("adopt_from")
    if not folder or not published:
        raise RetargetError(f"scene {scene_name} needs studies.mixture.bracket.retarget_from and "
                            "adopt_from to retarget a published case")
    configs = case_configs(scene).get("mixture", {})
    if case not in configs:
        raise RetargetError(f"scene {scene_name} has no mixture {case!r}")
    fields = Path(published) / "mixture" / case / "fields.nc"
    try:
        record = published_retarget_record(configs[case], fields)
    except TargetError as error:
        raise RetargetError(str(error)) from error
    record["written"] = time.strftime(UTC_STAMP, clock())
    target = Path(root) / folder / f"{case}.json"
    return _write_record(target, record, target), record


def format_record(record: dict) -> str:
    """A few lines on a retarget record: the verdict, each start and the new estimate."""
    lines = [f"{record['case']}: missing start {record['missing_start']} after "
             f"{record['equilibration_time']:g} (d/g)^½ of equilibration"]
    for start, s in record["starts"].items():
        if "start_offset" not in s:  # a published pair: no powered test
            lines.append(f"  {start}: first {s['first_ratio']:.4f}, last {s['current_ratio']:.4f}")
            continue
        target = "—" if s["target_ratio"] is None else f"{s['target_ratio']:.4f}"
        lines.append(f"  {start}: target {target}, first {s['first_ratio']:.4f}, "
                     f"now {s['current_ratio']:.4f} (offset {s['start_offset']:+.4f} ± "
                     f"{s['start_offset_error']:.4f}, z {s['start_offset_z']:+.2f})")
    if "common_fit" in record:
        fit = record["common_fit"]
        lines.append(f"  common relaxation fit from t = {fit['since']:.0f}: S = "
                     f"{fit['steady']:.4f} ± {fit['steady_error']:.4f}, τ = "
                     f"{fit['relaxation_time']:.0f} ± {fit['relaxation_time_error']:.0f}; bounds "
                     f"{fit['bounds'][0]:.4f} – {fit['bounds'][1]:.4f}")
    lines.append(f"  new estimate of Δy/ȳ: {record['estimate_ratio']:.4f}")
    return "\n".join(lines)
