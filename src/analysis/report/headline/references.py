"""The committed reference scenes' headlines, shown beside every other scene's."""

from __future__ import annotations

import json
from pathlib import Path

from analysis.report.headline.common import INSUFFICIENT

#: where the committed results of the reference scene live, relative to the workflow's directory
REFERENCE_HEADLINE = "reference/headline.json"


#: the committed reference scenes' headlines, shown beside every other scene's: the base
#: flows and tracers (``reference``) and the mixtures (``reference_mixtures``)
REFERENCE_HEADLINES = (REFERENCE_HEADLINE, "reference_mixtures/headline.json")


def read_reference(path) -> dict | None:
    """The reference scene's published headline document (``reference/headline.json``: its
    scene name, rows and provenance), or None where there is no such file."""
    if path is None or not Path(path).is_file():
        return None
    doc = json.loads(Path(path).read_text())
    if "rows" not in doc:
        raise ValueError(f"{path}: not a headline document (no 'rows')")
    return doc


def read_references(paths) -> dict | None:
    """The published headlines of ``paths`` (a path or a list; missing files skipped) as
    one document: the scenes' names joined, their rows (the first file's row where two share
    a key), the provenance of each scene, and the files; None where none exists."""
    if paths is None:
        return None
    paths = [paths] if isinstance(paths, (str, Path)) else list(paths)
    found = [(path, read_reference(path)) for path in paths]
    docs = [(path, doc) for path, doc in found if doc is not None]
    if not docs:
        return None
    rows, seen = [], set()
    for _, doc in docs:
        for row in doc["rows"]:
            key = row.get("key", row["quantity"])
            if key not in seen:
                seen.add(key)
                rows.append(row)
    merged = {"scene": " + ".join(doc["scene"] for _, doc in docs), "rows": rows,
              "files": [str(Path(path).relative_to(Path(path).parents[1])) for path, _ in docs]}
    if len(docs) == 1:
        merged["provenance"] = docs[0][1].get("provenance", {})
    else:
        merged["provenance"] = {doc["scene"]: doc.get("provenance", {}).get("commit", "")
                                for _, doc in docs}
    return merged


def beside_reference(rows, reference: dict | None) -> list[dict]:
    """``rows`` with ``"reference"`` added to each: the reference scene's measured value and
    verdict of the row with the same key (``None`` where the reference has no such row, or
    where there is no reference).  Rows without a key match on their quantity."""
    by_key = {r.get("key", r["quantity"]): r for r in (reference or {}).get("rows", [])}
    out = []
    for row in rows:
        ref = by_key.get(row.get("key", row["quantity"]))
        out.append({**row, "reference": None if ref is None else
                    {"measured": ref["measured"], "verdict": ref["verdict"]}})
    return out


def reference_only(rows, reference: dict | None) -> list[dict]:
    """The reference scene's rows (with a verdict) whose quantity this scene does not
    measure: the reference's answer where the scene has none."""
    own = {r.get("key", r["quantity"]) for r in rows if r["verdict"] != INSUFFICIENT}
    return [r for r in (reference or {}).get("rows", []) if r.get("key", r["quantity"]) not in own]
