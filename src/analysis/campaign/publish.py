"""Publish a finished scene's small outputs into a folder of the repository (``reference/``).

A run's ``results/<scene>/`` holds restarts, checkpoints and LAMMPS logs (hundreds of MB); what
other scenes, readers and tools need is a few MB: the headline document (``headline.json``,
with the run's provenance added), ``coefficients.json``, the fit and comparison summaries
(NetCDF, CF attributes), the figures and HTML tables, the stability table, each job's
benchmark (wall time) and, optionally, the base flows' and mixtures' fields files and the
tracer cases' tracers files.  :func:`publish` copies
them and writes a ``README.md`` whose table is the headline's: quantity, paper, this
measurement ± error, verdict.

The folder is assembled beside its destination and renamed into place, so an interrupted
publication never leaves a folder that looks complete; a scene without its headline
document (not finished) is refused before anything is copied.

The reference scene's ``headline.json`` is what every other scene's headline table shows
beside its own (:func:`analysis.report.headline.beside_reference`).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from datetime import datetime
from pathlib import Path

from analysis.campaign.adopt import CASES_FILE, write_record
from analysis.report.headline import not_measured_line

#: what is copied, as glob patterns relative to results/<scene>/ (fields only on request)
SMALL_OUTPUTS = ("fits/*.json", "fits/*.nc", "continuum/*/comparison*.nc", "figures/*.png",
                 "figures/*.html", "stability/stability.csv", "benchmarks/**/*.tsv",
                 "layers/*.xyz", "layers/README.md")
#: (a tracer case's own fields.nc, ~1 MB of flow between its runs, stays behind)
FIELDS = ("base/*/fields.nc", "mixture/*/fields.nc", "tracer/*/tracers.nc")
#: a timestamp line of a Snakemake log: [Tue Dec 15 09:58:55 2026]
_STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$")


class PublishError(ValueError):
    """The scene cannot be published (not finished, or the destination is not a folder)."""


#: the folder of a published scene that publishing keeps (and links from the README)
MEASUREMENTS = "measurements"
#: the folder of retarget records (``bracket.retarget_from``, written by ``campaign
#: retarget``): inputs of the cases they name, no rule's output, kept like the measurements
RETARGET = "retarget"
#: the folder of flow series of reruns (``flow_series_from``, written by ``campaign
#: flow-series``): inputs of the comparisons of the cases they name, kept like the records
FLOW_SERIES = "flow_series"
#: every folder a publication keeps as it is
KEPT_FOLDERS = (MEASUREMENTS, RETARGET, FLOW_SERIES)


def snakemake_wall_time(log: Path) -> dict:
    """First and last job timestamp of a Snakemake log and the seconds between them (the
    campaign's wall time as Snakemake saw it)."""
    text = Path(log).read_text()
    stamps = [datetime.strptime(m.group(1), "%a %b %d %H:%M:%S %Y")
              for line in text.splitlines() if (m := _STAMP.match(line.strip()))]
    if len(stamps) < 2:
        raise PublishError(f"{log}: fewer than two job timestamps; not a Snakemake log of a run")
    if "steps (100%) done" not in text:
        raise PublishError(f"{log}: the run did not finish (no '100%) done' line)")
    return {"snakemake_started": stamps[0].isoformat(), "snakemake_finished": stamps[-1].isoformat(),
            "snakemake_wall_seconds": (stamps[-1] - stamps[0]).total_seconds()}


def git_commit(directory: Path) -> str | None:
    """The commit checked out in ``directory`` (None outside a git repository)."""
    try:
        out = subprocess.run(["git", "-C", str(directory), "rev-parse", "HEAD"], capture_output=True,
                             text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip()


def readme_table(doc: dict) -> str:
    """The headline rows as a Markdown table (quantity, paper, measured ± error, verdict),
    then the line of what the scene does not measure."""
    def cell(text):
        return str(text).replace("|", "\\|").replace("\n", " ")

    lines = ["| quantity | paper | this measurement ± error | verdict |", "|---|---|---|---|"]
    lines += [f"| {cell(r['quantity'])} | {cell(r['paper'])} | {cell(r['measured'])} | {cell(r['verdict'])} |"
              for r in doc["rows"]]
    if doc.get("left_out"):
        lines += ["", not_measured_line(doc["left_out"]) + "."]
    return "\n".join(lines) + "\n"


def publish(results: Path, destination: Path, snakemake_log: Path | None = None,
            with_fields: bool = False, notes: str = "", case_configs: dict | None = None,
            replace=()) -> dict:
    """Copy the small outputs of the finished scene in ``results`` (``results/<scene>``) to
    ``destination``, replacing it but for its :data:`KEPT_FOLDERS` (measurements made beside
    the scene, by hand or by benchmark scripts, retarget records and flow series: no rule produces them); return
    the provenance written into its headline.json.  With the fields and ``case_configs``
    (the scene's {study: {case: case_config}}), the published cases' configurations are
    recorded in ``cases.json`` (cases published earlier keep theirs), so that a scene
    adopting the folder (``adopt_from``, :mod:`analysis.campaign.adopt`) never reruns them;
    the cases of ``replace`` (the scene's ``rerun_published``) get their new record."""
    results, destination = Path(results), Path(destination)
    headline = results / "fits" / "headline.json"
    if not headline.is_file():
        raise PublishError(f"{headline} does not exist: the scene has not finished (run Snakemake first)")
    if destination.exists() and not destination.is_dir():
        raise PublishError(f"{destination} exists and is not a folder")
    doc = json.loads(headline.read_text())
    provenance = {"scene": doc["scene"], "commit": git_commit(results),
                  "published": datetime.now().isoformat(timespec="seconds")}
    if snakemake_log is not None:
        provenance.update(snakemake_wall_time(snakemake_log))
    staging = destination.with_name(f".{destination.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    for pattern in SMALL_OUTPUTS + (FIELDS if with_fields else ()):
        for path in sorted(results.glob(pattern)):
            target = staging / path.relative_to(results)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
    if with_fields and case_configs is not None:
        if (destination / CASES_FILE).is_file():
            shutil.copy2(destination / CASES_FILE, staging / CASES_FILE)
        write_record(staging, case_configs, replace=replace)
    if with_fields and destination.is_dir():
        # a published case whose fields the results lack would leave the folder: refuse
        # (a rerun started in this checkout deletes its adopted copy, as Snakemake removes a
        # job's output before it runs; a case the scene no longer has may go)
        cases = {c for study in (case_configs or {}).values() for c in study}
        lost = [path.relative_to(destination) for pattern in FIELDS
                for path in sorted(destination.glob(pattern))
                if not (staging / path.relative_to(destination)).exists()
                and (case_configs is None or path.parent.name in cases)]
        if lost:
            shutil.rmtree(staging, ignore_errors=True)
            raise PublishError(f"{results} lacks {', '.join(map(str, lost))}, published in "
                               f"{destination}: publishing would remove it (a rerun of the case "
                               "running in this checkout deletes its adopted copy); publish once "
                               "it has finished, or from a checkout that adopted it; nothing "
                               "was changed")
    # a case adopted from the destination (copied, not run here) has no job benchmark under
    # results: its published one, the wall time of the run that made it, stays
    for kept_benchmark in sorted(destination.glob("benchmarks/*/*.tsv")):
        target = staging / kept_benchmark.relative_to(destination)
        study, case = kept_benchmark.parent.name, kept_benchmark.stem
        if not target.exists() and (staging / study / case / "fields.nc").exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(kept_benchmark, target)
    for folder in KEPT_FOLDERS:  # what no rule produces (the ordering runs, retarget records)
        kept = destination / folder
        if kept.is_dir():
            shutil.copytree(kept, staging / folder)
    # the headline document the other scenes read sits at the top of the folder
    (staging / "fits" / "headline.json").unlink()
    doc["provenance"] = provenance
    (staging / "headline.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    wall = provenance.get("snakemake_wall_seconds")
    readme = [f"# Results of scene `{doc['scene']}`", "",
              f"Published by `python -m analysis.campaign publish` from commit {provenance['commit']}"
              + (f"; Snakemake wall time {wall / 60:.1f} min ({provenance['snakemake_started']} → "
                 f"{provenance['snakemake_finished']})" if wall is not None else "") + ".", ""]
    if notes:
        readme += [notes.strip(), ""]
    readme += [readme_table(doc), "## Files", "",
               "`headline.json` (the table above, read by every other scene's headline), "
               "`fits/` (coefficients and fit summaries), `continuum/*/comparison.nc` (predictor "
               "against DEM; `comparison_calibrated.nc`: with the rheology fit), `figures/` (the report's figures and tables), `layers/` (each mixture's final "
               "configuration for OVITO), `stability/`, "
               "`benchmarks/` (wall time of every job)"
               + (", and the base flows' and mixtures' `fields.nc`, the tracer cases' `tracers.nc`"
                  if with_fields else "") + ".", ""]
    if (staging / MEASUREMENTS / "README.md").is_file():
        readme += [f"Measured beside the scene and kept across publications: "
                   f"[{MEASUREMENTS}/README.md]({MEASUREMENTS}/README.md).", ""]
    (staging / "README.md").write_text("\n".join(readme))
    if destination.exists():
        old = destination.with_name(f".{destination.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        destination.rename(old)
        staging.rename(destination)
        shutil.rmtree(old)
    else:
        staging.rename(destination)
    return provenance
