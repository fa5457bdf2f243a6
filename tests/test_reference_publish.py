"""The reference scene beside every scene's headline, and the publication of a finished
scene's small outputs (``python -m analysis.campaign publish``)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.campaign.publish import PublishError, publish, readme_table, snakemake_wall_time
from analysis.report.headline import (
    AGREE,
    DISAGREE,
    INSUFFICIENT,
    beside_reference,
    diffusivity_rows,
    read_reference,
    read_references,
    reference_only,
)
from analysis.report.html import headline_html

PROJECT = Path(__file__).resolve().parents[1]


def _row(key, measured, verdict, quantity=None):
    return {"quantity": quantity or key, "paper": "p", "measured": measured, "verdict": verdict,
            "note": "", "section": "s", "key": key}


REFERENCE = {"scene": "reference", "provenance": {"commit": "abc", "snakemake_wall_seconds": 5000.0},
             "rows": [_row("c/theta25", "2.9 ± 0.3", AGREE, "c at θ = 25° (φ = 0.571)"),
                      _row("c/theta28", "2.5 ± 0.3", AGREE),
                      _row("b/paper_subset", "0.040 ± 0.002", AGREE)]}


def test_rows_are_matched_to_the_reference_by_key_not_by_wording():
    # the quick scene's c at 25° has another φ in its label: the key matches it all the same
    rows = [_row("c/theta25", "3.8 ± 0.7", AGREE, "c at θ = 25° (φ = 0.561)"),
            _row("buoyancy_total/theta23_mu0.5", "1.03 ± 0.01", DISAGREE),
            _row("b/paper_subset", "n/a", INSUFFICIENT)]
    out = beside_reference(rows, REFERENCE)
    assert out[0]["reference"] == {"measured": "2.9 ± 0.3", "verdict": AGREE}
    assert out[1]["reference"] is None  # the reference has no base flow at 23°
    assert [r["key"] for r in reference_only(out, REFERENCE)] == ["c/theta28", "b/paper_subset"]
    assert all(r["reference"] is None for r in beside_reference(rows, None))


def test_every_headline_row_carries_a_key_independent_of_its_label():
    import xarray as xr

    ds = xr.Dataset(attrs={"b": 0.04, "b_stderr": 0.002, "b_n_points": 9, "b_chi2_reduced": 1.0,
                           "species_ratio": 1.0, "species_ratio_stderr": 0.1, "species_ratio_n_points": 3,
                           "b_paper_subset": 0.039, "b_paper_subset_stderr": 0.002})
    keys = [r["key"] for r in diffusivity_rows(ds)]
    assert keys == ["b/paper_subset", "b/pooled", "diffusivity_species_ratio"]


def test_headline_page_shows_the_reference_column_and_what_only_the_reference_measures():
    rows = beside_reference([_row("c/theta25", "3.8 ± 0.7", AGREE, "c at θ = 25° (φ = 0.561)")], REFERENCE)
    coefficients = {"b_used": 0.041, "b_source": "x", "c_model": "y"}
    page = headline_html("quick", rows, coefficients, [], REFERENCE)
    table = page.split("id='headline-table'")[1].split("</table>")[0]
    assert "reference scene (reference)" in table and "2.9 ± 0.3 (agree)" in table
    only = page.split("id='reference-only'")[1]
    assert "c/theta28" in only and "0.040 ± 0.002" in only and "c at θ = 25°" not in only
    assert "commit: abc" in page
    # the reference scene's own report does not compare it with itself; no reference, no column
    for page in (headline_html("reference", rows, coefficients, [], REFERENCE),
                 headline_html("quick", rows, coefficients, [], None)):
        assert "reference scene" not in page and "reference-only" not in page


def test_read_reference_refuses_a_file_that_is_not_a_headline(tmp_path):
    assert read_reference(tmp_path / "absent.json") is None
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ValueError, match="not a headline document"):
        read_reference(tmp_path / "x.json")


def test_the_committed_reference_is_a_headline_of_the_reference_scene_with_its_wall_time():
    doc = read_reference(PROJECT / "reference" / "headline.json")
    assert doc is not None, "reference/headline.json is missing: publish the reference run"
    assert doc["scene"] == "reference" and doc["rows"]
    assert all("key" in r for r in doc["rows"])
    assert doc["provenance"]["snakemake_wall_seconds"] > 0


# ----------------------------------------------------------------------------- publish
SNAKEMAKE_LOG = """Building DAG of jobs...
[Tue Dec 15 09:58:55 2026]
localrule base_packing:
[Tue Dec 15 10:30:00 2026]
Finished jobid: 2 (Rule: base_packing)
25 of 25 steps (100%) done
[Tue Dec 15 11:40:10 2026]
"""


def _finished_scene(root: Path) -> Path:
    results = root / "results" / "s"
    for name, text in {"fits/headline.json": json.dumps({"scene": "s", "rows": [_row("b|x", "0.04 ± 0.01", AGREE)],
                                                         "left_out": [{"quantity": "φ", "reason": "one θ"}]}),
                       "fits/coefficients.json": "{}", "fits/drag.nc": "nc", "figures/fig04_drag.png": "png",
                       "continuum/theta25_mH3_fT0.5/comparison.nc": "nc",
                       "continuum/theta25_mH3_fT0.5/prediction.nc": "big",
                       "base/theta25_mu0.5/fields.nc": "fields", "base/theta25_mu0.5/steady.restart": "restart",
                       "benchmarks/base/theta25_mu0.5.tsv": "s\n1\n"}.items():
        (results / name).parent.mkdir(parents=True, exist_ok=True)
        (results / name).write_text(text)
    return results


def test_publish_copies_the_small_outputs_with_provenance_and_a_readme_table(tmp_path):
    results = _finished_scene(tmp_path)
    log = tmp_path / "run.snakemake.log"
    log.write_text(SNAKEMAKE_LOG)
    provenance = publish(results, tmp_path / "reference", log)
    assert provenance["snakemake_wall_seconds"] == pytest.approx(6075.0)  # 09:58:55 → 11:40:10
    out = tmp_path / "reference"
    files = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert files == {"headline.json", "README.md", "fits/coefficients.json", "fits/drag.nc",
                     "figures/fig04_drag.png", "continuum/theta25_mH3_fT0.5/comparison.nc",
                     "benchmarks/base/theta25_mu0.5.tsv"}
    doc = json.loads((out / "headline.json").read_text())
    assert doc["provenance"]["snakemake_wall_seconds"] == pytest.approx(6075.0)
    readme = (out / "README.md").read_text()
    assert "| b\\|x | p | 0.04 ± 0.01 | agree |" in readme and "101.2 min" in readme
    assert "Not measured by this scene: φ (one θ)." in readme
    (out / "measurements").mkdir()
    (out / "measurements/README.md").write_text("# ordering against box size\n")
    (out / "retarget").mkdir()  # a stopped pair's record, the input of its case's next pair
    (out / "retarget/theta25_mH3_fT0.75.json").write_text('{"estimate_ratio": 0.9669}\n')
    (out / "figures/fig04_drag.png").write_text("stale")
    publish(results, out, with_fields=True)  # replaces the folder, fields now included
    assert (out / "base/theta25_mu0.5/fields.nc").is_file() and not list(tmp_path.glob(".reference*"))
    assert (out / "figures/fig04_drag.png").read_text() == "png"  # the scene's outputs replaced
    assert (out / "measurements/README.md").read_text() == "# ordering against box size\n"
    assert (out / "retarget/theta25_mH3_fT0.75.json").read_text() == '{"estimate_ratio": 0.9669}\n'
    assert "[measurements/README.md](measurements/README.md)" in (out / "README.md").read_text()


def test_publish_refuses_an_unfinished_scene_or_run_and_leaves_nothing(tmp_path):
    results = _finished_scene(tmp_path)
    (results / "fits/headline.json").unlink()
    with pytest.raises(PublishError, match="has not finished"):
        publish(results, tmp_path / "reference")
    assert not list(tmp_path.glob("*reference*"))
    results = _finished_scene(tmp_path)
    log = tmp_path / "run.log"
    log.write_text(SNAKEMAKE_LOG.replace("25 of 25 steps (100%) done", "3 of 25 steps (12%) done"))
    with pytest.raises(PublishError, match="did not finish"):
        publish(results, tmp_path / "reference", log)
    assert not (tmp_path / "reference").exists()
    with pytest.raises(PublishError, match="fewer than two"):
        snakemake_wall_time(_write(tmp_path / "empty.log", "nothing\n"))


def _write(path, text):
    path.write_text(text)
    return path


def test_publish_from_the_command_line_names_the_problem(tmp_path):
    result = subprocess.run([sys.executable, "-m", "analysis.campaign", "--config", str(PROJECT / "config.yaml"),
                             "publish", "--scene", "test", "--results", str(tmp_path), "--to",
                             str(tmp_path / "out")], capture_output=True, text=True)
    assert result.returncode == 2 and "has not finished" in result.stderr


def test_readme_table_escapes_pipes():
    table = readme_table({"rows": [_row("a|b", "1 | 2", AGREE)]})
    assert "a\\|b" in table and "1 \\| 2" in table


def test_the_two_reference_scenes_are_read_as_one(tmp_path):
    """reference (base flows, tracers) and reference_mixtures: their rows side by side, the
    first file's row where both have a key, each scene's commit, and the files named."""
    for folder, scene, rows in (("reference", "reference", [_row("c/theta25", "2.9 ± 0.3", AGREE)]),
                                ("reference_mixtures", "reference_mixtures",
                                 [_row("b/paper_subset", "0.040 ± 0.002", AGREE),
                                  _row("c/theta25", "3.5 ± 0.3", AGREE)])):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "headline.json").write_text(json.dumps(
            {"scene": scene, "rows": rows, "provenance": {"commit": f"{scene}-commit"}}))
    paths = [tmp_path / "reference" / "headline.json", tmp_path / "reference_mixtures" / "headline.json",
             tmp_path / "missing" / "headline.json"]
    doc = read_references(paths)
    assert doc["scene"] == "reference + reference_mixtures"
    by_key = {r["key"]: r["measured"] for r in doc["rows"]}
    assert by_key == {"c/theta25": "2.9 ± 0.3", "b/paper_subset": "0.040 ± 0.002"}
    assert doc["provenance"] == {"reference": "reference-commit", "reference_mixtures": "reference_mixtures-commit"}
    assert doc["files"] == ["reference/headline.json", "reference_mixtures/headline.json"]
    assert read_references(paths[2:]) is None and read_references([]) is None
    assert read_references(paths[0])["provenance"] == {"commit": "reference-commit"}


def test_republishing_keeps_the_job_benchmarks_of_adopted_cases(tmp_path):
    """A case adopted from the folder (copied into results, not run there) has no job
    benchmark under results: its published one (the run's wall time) stays; a case run here
    gets its new benchmark; a dropped case's benchmark goes with its fields."""
    results = _finished_scene(tmp_path)
    out = tmp_path / "reference"
    publish(results, out, with_fields=True)
    (results / "benchmarks/base/theta25_mu0.5.tsv").unlink()  # as if adopted this time
    (out / "benchmarks/base/theta99_mu0.5.tsv").write_text("gone\n")  # no fields: dropped
    publish(results, out, with_fields=True)
    assert (out / "benchmarks/base/theta25_mu0.5.tsv").read_text() == "s\n1\n"
    assert not (out / "benchmarks/base/theta99_mu0.5.tsv").exists()
    (results / "benchmarks/base/theta25_mu0.5.tsv").write_text("s\n2\n")  # run again here
    publish(results, out, with_fields=True)
    assert (out / "benchmarks/base/theta25_mu0.5.tsv").read_text() == "s\n2\n"


def test_publish_refuses_to_drop_a_published_case_the_results_lack(tmp_path):
    """A rerun started in the publishing checkout deletes the adopted copy of the case's
    fields (Snakemake removes a job's output before it runs): publishing then would remove
    the published fields.  It is refused, naming the file, and the folder is left as it was;
    a case the scene no longer has goes."""
    results = _finished_scene(tmp_path)
    out = tmp_path / "reference"
    configs = {"base": {"theta25_mu0.5": {"name": "theta25_mu0.5"}}}
    publish(results, out, with_fields=True, case_configs=configs)
    before = {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    (results / "base/theta25_mu0.5/fields.nc").unlink()
    with pytest.raises(PublishError, match="base/theta25_mu0.5/fields.nc"):
        publish(results, out, with_fields=True, case_configs=configs)
    assert {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert not list(tmp_path.glob(".reference.partial"))
    publish(results, out, with_fields=True, case_configs={"base": {}})  # no longer a case
    assert not (out / "base/theta25_mu0.5/fields.nc").exists()
